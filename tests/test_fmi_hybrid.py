"""FMU export of hybrid models (issue 17): event indicators and event iteration in Model
Exchange, events inside the Co-Simulation solver, round-tripped through FMPy.

References: closed forms (the bouncing ball's impact times ``sqrt(2 h / g)`` and
restitution, a relay's triangle wave, a thermostat's exponential switching times, a sampled
decay ``0.9^k``) and acausal's own hybrid simulation (IDA with its root finder and event
iteration, an implementation independent of the FMU's C code), compared at the output
points away from the events. ``fmpy.validation.validate_fmu`` checks each model description.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

import acausal as ac  # noqa: E402
from acausal import Discrete, Model, Variable, der, if_else, sample, terminate, when  # noqa: E402
from acausal.fmi import export_fmu  # noqa: E402
from acausal.library.demos import BouncingBall  # noqa: E402
from tests.test_library_hybrid import HalfWaveRectifier, Sampled, Thermostat  # noqa: E402

H0, G, E = 1.0, 9.81, 0.8


class Relay(Model):
    """``der(x) = +1`` while on, ``-1`` while off; off when x rises above 1, on again when it
    falls below -1: from x = 0 the triangle wave of period 4 (x = 1 at t = 1, -1 at t = 3)."""

    x = Variable(start=0.0, fixed=True)
    on = Discrete(True, kind="boolean")

    def equations(self):
        yield der(self.x) == if_else(self.on, 1.0, -1.0)
        yield when(self.x > 1.0, self.on == 0.0).elsewhen(self.x < -1.0, self.on == 1.0)


class SampledDecay(Model):
    """``der(x) = -u`` with ``u`` the value of ``x`` sampled every 0.1 s: over each interval
    ``x`` falls by ``0.1 x_k``, so ``x(0.1 k) = 0.9^k`` (time events only); a step of ``y``
    at ``t = 0.25`` (a fixed time event)."""

    x = Variable(start=1.0, fixed=True)
    u = Discrete(0.0)
    y = Variable()

    def equations(self):
        yield der(self.x) == -self.u
        yield when(sample(0.0, 0.1), self.u == self.x)
        yield self.y == if_else(ac.time >= 0.25, 2.0, 0.5)


class Stop(Model):
    """``der(x) = 1`` from 0 with ``terminate`` when x passes 0.5: the run ends at t = 0.5."""

    x = Variable(start=0.0, fixed=True)

    def equations(self):
        yield der(self.x) == 1.0
        yield when(self.x > 0.5, terminate("x passed 0.5"))


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu_hybrid")
    out = {}
    for key, cls in (("ball", BouncingBall), ("relay", Relay), ("sampled", SampledDecay),
                     ("thermostat", Thermostat), ("stop", Stop),
                     ("rectifier", HalfWaveRectifier), ("blocks", Sampled)):
        model = ac.compile(cls)
        out[key] = (model, export_fmu(model, folder / f"{key}.fmu", kind="both"))
    return out


def ball_height(t: np.ndarray, n_bounces: int = 20) -> np.ndarray:
    """The bouncing ball's height in closed form: a free fall from H0, then parabolas
    between the impacts ``t_1 = sqrt(2 H0 / G)``, ``t_{k+1} = t_k + 2 v_k / G`` with the
    rebound speeds ``v_k = E^k G t_1``."""
    t1 = np.sqrt(2 * H0 / G)
    h = H0 - 0.5 * G * t ** 2
    tk, vk = t1, E * G * t1
    for _ in range(n_bounces):
        seg = t >= tk
        h = np.where(seg, vk * (t - tk) - 0.5 * G * (t - tk) ** 2, h)
        tk, vk = tk + 2 * vk / G, E * vk
    return h


def _fmu_run(fmu, stop, fmi_type, names, **kw):
    return fmpy.simulate_fmu(str(fmu), stop_time=stop, output_interval=0.01,
                             relative_tolerance=1e-9, fmi_type=fmi_type, output=names, **kw)


def _compare_with_acausal(model, res, stop: float, names: list[str]) -> None:
    """Every named variable of the FMU's run against acausal's (right limits at an event
    time; output points within 1e-6 s of an event are skipped), 1e-4 relative with an
    absolute floor of 1e-4 of the variable's largest magnitude."""
    ref = model.simulate(stop, output_interval=0.01, rtol=1e-10, atol=1e-12)
    ev_times = np.array([e.time for e in ref.events if e.kind != "initial"])
    t = np.asarray(res["time"])
    idx = np.searchsorted(ref.time, t + 1e-12, "right") - 1   # the last row at that time
    assert np.allclose(ref.time[idx], t, atol=1e-9)
    keep = np.array([not np.any(np.abs(ev_times - tk) < 1e-6) or np.any(ev_times == tk)
                     for tk in t]) if len(ev_times) else np.ones(len(t), bool)
    assert keep.sum() > 0.9 * len(t)
    for n in names:
        a, b = np.asarray(res[n], float)[keep], np.asarray(ref[n], float)[idx][keep]
        scale = max(float(np.max(np.abs(b))), 1e-12)
        np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-4 * scale, err_msg=n)


@pytest.mark.parametrize("key", ["ball", "relay", "sampled", "thermostat", "stop",
                                 "rectifier", "blocks"])
def test_fmpy_validation_reports_no_problem(build, key):
    assert validate_fmu(str(build[key][1])) == []


def test_model_description_of_a_hybrid_model(build):
    md = fmpy.read_model_description(str(build["ball"][1]))
    assert md.numberOfEventIndicators == 2          # h <= 0 and v <= 0
    v = {sv.name: sv for sv in md.modelVariables}
    for name in ("flying", "impact", "v_new"):
        assert (v[name].variability, v[name].causality, v[name].initial) == (
            "discrete", "local", "calculated")
    assert not [n for n in v if n.startswith("c1(") or n.startswith("c2(")]  # conditions
    assert (v["e"].causality, v["e"].variability) == ("parameter", "tunable")
    assert md.variableNamingConvention == "structured"


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_bouncing_ball_matches_the_closed_form_and_acausal(build, fmi_type):
    model, fmu = build["ball"]
    names = ["h", "v", "der(h)", "der(v)", "flying", "impact", "v_new"]
    res = _fmu_run(fmu, 2.5, fmi_type, names, record_events=False)
    np.testing.assert_allclose(res["h"], ball_height(res["time"]), rtol=0, atol=1e-6)
    _compare_with_acausal(model, res, 2.5, names)


def test_bouncing_ball_first_impact_time_and_restitution_in_model_exchange(build):
    # FMPy records the left and right limits at an event: two rows with the same time
    res = _fmu_run(build["ball"][1], 1.0, "ModelExchange", ["h", "v"], record_events=True)
    t = np.asarray(res["time"])
    k = int(np.flatnonzero(np.diff(t) == 0)[0])
    t1 = np.sqrt(2 * H0 / G)
    assert t[k] == pytest.approx(t1, abs=1e-7)
    assert res["v"][k] == pytest.approx(-G * t1, rel=1e-6)      # falling at impact
    assert res["v"][k + 1] == pytest.approx(E * G * t1, rel=1e-6)  # v = -e pre(v)


def test_parameter_of_a_hybrid_model_set_through_fmi(build):
    # restitution 0.5: the second impact comes at t1 + 2 (0.5 G t1) / G = 2 t1
    res = _fmu_run(build["ball"][1], 1.2, "CoSimulation", ["v"], start_values={"e": 0.5},
                   record_events=False)
    t1 = np.sqrt(2 * H0 / G)
    t = np.asarray(res["time"])
    after = (t > t1 + 1e-3) & (t < 2 * t1 - 1e-3)
    np.testing.assert_allclose(res["v"][after], 0.5 * G * t1 - G * (t[after] - t1),
                               rtol=1e-7, atol=1e-7)


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_relay_gives_the_triangle_wave(build, fmi_type):
    model, fmu = build["relay"]
    res = _fmu_run(fmu, 9.0, fmi_type, ["x", "on"], record_events=False)
    t = np.asarray(res["time"])
    tri = np.abs(np.mod(t - 1.0, 4.0) - 2.0) - 1.0   # x = t up to 1, then period 4
    np.testing.assert_allclose(res["x"], tri, rtol=0, atol=1e-6)
    _compare_with_acausal(model, res, 9.0, ["x", "on"])


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_sampled_decay_and_time_event(build, fmi_type):
    model, fmu = build["sampled"]
    res = _fmu_run(fmu, 1.0, fmi_type, ["x", "u", "y"], record_events=False)
    t = np.asarray(res["time"])
    k = np.floor(t / 0.1 + 1e-9)
    exact = 0.9 ** k * (1.0 - (t - 0.1 * k))        # x_k (1 - (t - t_k)) in interval k
    np.testing.assert_allclose(res["x"], exact, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res["u"], 0.9 ** k, rtol=1e-9)   # the right limit at t_k
    np.testing.assert_array_equal(res["y"], np.where(t >= 0.25 - 1e-12, 2.0, 0.5))
    _compare_with_acausal(model, res, 1.0, ["x", "u", "y"])


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_thermostat_switching_times_and_acausal(build, fmi_type):
    C, Gw, Ta, P, T0, T_low, T_high = 10.0, 1.0, 280.0, 40.0, 290.0, 295.0, 305.0
    model, fmu = build["thermostat"]
    names = ["room.T", "relay.on", "heater.Q_flow.u"]
    res = _fmu_run(fmu, 40.0, fmi_type, names, record_events=False)
    _compare_with_acausal(model, res, 40.0, names)
    # the heater is switched off when T reaches T_high, first at tau ln((T0 - 320)/(305 - 320))
    first = C / Gw * np.log((T0 - Ta - P / Gw) / (T_high - Ta - P / Gw))
    t, on = np.asarray(res["time"]), np.asarray(res["relay.on"])
    k = int(np.flatnonzero(np.diff(on) != 0)[0])
    assert t[k] < first <= t[k + 1]
    assert T_low - 1e-6 < res["room.T"][t > first].min()
    assert res["room.T"][t > first].max() < T_high + 1e-6


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_terminate_ends_the_run(build, fmi_type):
    res = _fmu_run(build["stop"][1], 2.0, fmi_type, ["x"], record_events=False)
    assert res["time"][-1] == pytest.approx(0.5, abs=1e-6)
    assert res["x"][-1] == pytest.approx(0.5, abs=1e-6)


def test_discrete_variable_cannot_be_set(build, tmp_path):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Model

    fmu = build["ball"][1]
    md = fmpy.read_model_description(str(fmu))
    m = FMU2Model(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu), str(tmp_path / "u")),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="ball")
    m.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with pytest.raises(FMICallException):
        m.setReal([vr["flying"]], [0.0])
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.exitInitializationMode()
    assert m.getReal([vr["flying"], vr["h"]]) == [1.0, 1.0]
    ind = (ctypes.c_double * 2)()
    m.fmi2GetEventIndicators(m.component, ind, 2)
    # |h - 0|, |v - 0|, negative where the relation does not hold: h <= 0 does not at
    # h = 1; v <= 0 does at v = 0 (there the indicator is the smallest positive double)
    assert ind[0] == -1.0 and 0.0 < ind[1] < 1e-300
    m.terminate()
    m.freeInstance()


def _all_names(model) -> list[str]:
    """Every computed variable and every discrete variable of a hybrid model."""
    P, ev = model.problem, model.problem.events
    return ([n for n in P.outputs if n not in set(P.p_names)]
            + ev.d_names[:ev.n_d - ev.n_conditions])


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_ideal_diode_without_states_matches_the_closed_form_and_acausal(build, fmi_type):
    """The half-wave rectifier of the library tests: no states, one torn block and a state
    event (the diode's ``s < 0``), so the CS solver steps the time alone. The current
    between the switches is the closed form of the two straight lines of the diode."""
    V, w, R, Vknee, Ron, Goff = 10.0, 2 * np.pi, 10.0, 0.6, 1e-5, 1e-5
    model, fmu = build["rectifier"]
    names = _all_names(model)
    res = _fmu_run(fmu, 2.0, fmi_type, names, record_events=False)
    _compare_with_acausal(model, res, 2.0, names)
    t = np.asarray(res["time"])
    u = V * np.sin(w * t) - Vknee * (1 + R * Goff)
    exact = Goff * Vknee + np.where(u >= 0, u / (Ron + R), Goff * u / (1 + R * Goff))
    away = np.abs(u) > 1e-3
    np.testing.assert_allclose(res["r.i"][away], exact[away], rtol=0, atol=1e-9)


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_sampler_hold_pulse_and_step_match_acausal(build, fmi_type):
    """Four sample clocks (sampler, zero-order hold, pulse, step) of the library tests:
    every variable against acausal, and the sampler's output the sine at the last instant
    0.1 k (time events only, reached exactly)."""
    model, fmu = build["blocks"]
    names = _all_names(model)
    res = _fmu_run(fmu, 1.0, fmi_type, names, record_events=False)
    _compare_with_acausal(model, res, 1.0, names)
    t = np.asarray(res["time"])
    held = np.sin(2 * np.pi * 0.1 * np.floor(t / 0.1 + 1e-9))
    np.testing.assert_allclose(res["sampler.y.u"], held, atol=1e-12)


def test_fmu_state_of_a_hybrid_model(build, tmp_path):
    """Co-Simulation of the bouncing ball: the state saved at t = 0.3 (before the first
    impact) and set again gives the same height and discrete values at t = 1 (after it)
    as the uninterrupted run, and the height is the closed form's."""
    from fmpy.fmi2 import FMU2Slave

    fmu = build["ball"][1]
    md = fmpy.read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu), str(tmp_path / "u")),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ball")
    s.instantiate()
    s.setupExperiment(tolerance=1e-9, startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    watch = [vr["h"], vr["v"], vr["impact"], vr["v_new"]]

    def run(t0: float, n: int) -> list[float]:
        for k in range(n):
            s.doStep(currentCommunicationPoint=t0 + 0.1 * k, communicationStepSize=0.1)
        return s.getReal(watch)

    run(0.0, 3)
    state = s.getFMUstate()
    first = run(0.3, 7)
    s.setFMUstate(state)
    assert run(0.3, 7) == first
    assert first[0] == pytest.approx(float(ball_height(np.array([1.0]))[0]), abs=1e-7)
    assert first[3] == pytest.approx(E * G * np.sqrt(2 * H0 / G), rel=1e-7)
    s.freeFMUstate(state)
    s.terminate()
    s.freeInstance()
