"""Events in the SRPV library (issue 12): hard piston end stops, check and relief valves,
and the sampled (100 Hz) LQG controller of the control-design workflow.

The switching times are checked against closed forms written here (free flight under a
constant force, the contact time of the quadratic penalty spring, a linear pressure ramp), not
against the model's own output; the two end-stop models against each other with a tolerance
that follows from the spring stiffness; the sampled controller against its zero-order-hold
discretization and the continuous controller.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

import acausal
from acausal import Model, Parameter, Variable, connect, der
from acausal.components.srpv import (
    Air,
    Ambient,
    CheckValve,
    FixedTemperature,
    MassFlowSource,
    Piston,
    PrescribedForce,
    ReliefValve,
    stroke_limits,
)
from acausal.connectors import FluidPort, TranslationalFlange
from acausal.errors import ParameterError
from acausal.lang import time
from acausal.math import abs as ac_abs
from acausal.math import if_else

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import control_design as cd  # noqa: E402

# ---------------------------------------------------------------------------------------------
# Piston end stops: penalty spring and hard stop
# ---------------------------------------------------------------------------------------------

M, F0, S_MAX, K_ES = 0.5, 10.0, 0.0253, 1e9
A0 = F0 / M                       # acceleration of the free piston [m/s²]
T1 = math.sqrt(2.0 * S_MAX / A0)  # first arrival at the upper stop from s = 0 at rest
V1 = A0 * T1                      # impact speed


class ReversingForce(Model):
    """``F0`` pushing the connected flange up until ``t_rev``, then ``−F0`` (a time event)."""

    F0 = Parameter(F0, unit="N")
    t_rev = Parameter(10.0, unit="s")
    flange = TranslationalFlange()

    def equations(self):
        yield self.flange.f == -self.F0 * if_else(time < self.t_rev, 1.0, -1.0)


class PushedPiston(Model):
    """A frictionless piston (no rod force) pushed up into its upper end stop."""

    piston = Piston(A_rod=0.0, fric_scale=0.0, sigma0=0.0, sigma1=0.0, Fv=0.0, m=M,
                    k_es=K_ES, s_max=S_MAX)
    push = ReversingForce()
    env = FixedTemperature()

    def equations(self):
        yield connect(self.piston.flange_joint, self.push.flange)
        yield connect(self.piston.heat, self.env.port)


def spring_contact_time(v: float, k: float = K_ES, m: float = M, f: float = F0) -> float:
    """Duration of one contact with the quadratic penalty spring at the impact speed ``v``
    under the constant push ``f``: ``m δ'' = f − k δ²`` from ``δ = 0, δ' = v`` until the
    piston leaves (δ = 0 again). By energy, ``δ'² = v² + 2fδ/m − 2kδ³/(3m)``; the time is
    twice the integral of ``dδ/δ'`` up to the largest penetration ``δ_m``, written with
    ``δ = δ_m (1 − u²)`` so that the integrand has no singularity at ``δ_m``."""
    roots = np.roots([-2.0 * k / (3.0 * m), 0.0, 2.0 * f / m, v * v])
    dm = max(r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0)

    def integrand(u: float) -> float:
        d = dm * (1.0 - u * u)
        rate = v * v + 2.0 * f * d / m - 2.0 * k * d**3 / (3.0 * m)   # ~ u² near u = 0
        return 2.0 * dm * u / math.sqrt(rate) if rate > 0.0 else 0.0

    val, _ = quad(integrand, 0.0, 1.0, limit=200)
    return 2.0 * val


def crossings(t: np.ndarray, s: np.ndarray, v: np.ndarray, level: float,
              upward: bool) -> np.ndarray:
    """Times where ``s`` crosses ``level`` (upward or downward) on the output grid, refined
    with one Newton step on the sample after the crossing (``ds/dt = v``)."""
    above = s > level
    idx = np.flatnonzero(above[1:] & ~above[:-1] if upward else ~above[1:] & above[:-1]) + 1
    return t[idx] - (s[idx] - level) / v[idx]


def test_default_piston_is_unchanged_and_event_free():
    flat = acausal.flatten(PushedPiston)
    assert flat.discrete == [] and flat.whens == []
    st = acausal.compile(PushedPiston).statistics.for_component("piston")
    assert st.states == 3
    assert (st.zero_crossings, st.discrete_variables, st.when_clauses) == (0, 0, 0)


def test_end_stop_choice_is_checked():
    with pytest.raises(ParameterError, match="piston.end_stops"):
        acausal.compile(PushedPiston, {"piston.end_stops": "rubber"})


def test_hard_stop_declares_its_discrete_contact_state():
    flat = acausal.flatten(PushedPiston, {"piston.end_stops": "hard"})
    assert [d.name for d in flat.discrete] == ["piston.contact"]
    assert len(flat.whens) == 1 and len(flat.whens[0].branches) == 3
    st = acausal.compile(PushedPiston, {"piston.end_stops": "hard"}).statistics
    piston = st.for_component("piston")
    # impact at either stop and the release: three zero crossings, one discrete variable
    assert (piston.zero_crossings, piston.discrete_variables, piston.when_clauses) == (3, 1, 1)
    assert st.states == 3


@pytest.fixture(scope="module")
def elastic_runs():
    """The same push into the stop: penalty spring, and a hard stop with e = 1."""
    t_stop = 6.5 * T1
    spring = acausal.compile(PushedPiston).simulate(
        t_stop, solver="idas", rtol=1e-10, atol=1e-12, output_interval=2e-5)
    hard = acausal.compile(PushedPiston, {"piston.end_stops": "hard"}).simulate(
        t_stop, solver="idas", rtol=1e-10, atol=1e-12, output_interval=1e-3,
        params={"piston.e_stop": 1.0, "piston.v_stick": 0.0})
    return spring, hard


def test_hard_and_spring_stops_hit_at_the_same_times_up_to_the_contact_time(elastic_runs):
    spring, hard = elastic_runs
    # hard stop, e = 1: the piston bounces back with the impact speed and returns after
    # 2·V1/A0 = 2·T1, so the impacts are at T1, 3 T1, 5 T1 (closed form)
    impacts = [ev for ev in hard.events if "piston.v" in ev.changes]
    t_hard = np.array([ev.time for ev in impacts])
    np.testing.assert_allclose(t_hard, [T1, 3 * T1, 5 * T1], rtol=1e-8)
    for ev in impacts:
        v_before, v_after = ev.changes["piston.v"]
        assert v_before == pytest.approx(V1, rel=1e-7) and v_after == pytest.approx(-v_before)
    assert hard["piston.s"].max() <= S_MAX + 1e-9       # never inside the stop
    assert np.all(hard["piston.contact"] == 0.0)        # never held with v_stick = 0
    # penalty spring: the same flights, but each contact lasts Tc instead of 0, so the k-th
    # arrival at the stop is (k − 1)·Tc later. Tc follows from the stiffness,
    # Tc ≈ 2.80·δm/V1 with δm = (3 m V1²/(2 k_es))^(1/3) (1 % longer with the push): 2.5 ms
    # at k_es = 1e9 N/m² (it scales with k_es^(-1/3)). So the stop times of the two models
    # agree within k·Tc, and exactly once the contact time is accounted for.
    tc = spring_contact_time(V1)
    dm = (3.0 * M * V1**2 / (2.0 * K_ES)) ** (1.0 / 3.0)
    assert tc == pytest.approx(2.0 * dm / V1 * 1.40218, rel=0.02)
    t, s, v = spring.time, spring["piston.s"], spring["piston.v"]
    t_in = crossings(t, s, v, S_MAX, upward=True)
    t_out = crossings(t, s, v, S_MAX, upward=False)
    assert len(t_in) == 3 and len(t_out) == 3
    np.testing.assert_allclose(t_in - t_hard, [0.0, tc, 2 * tc], atol=1e-3 * tc)
    np.testing.assert_allclose(t_out - t_in, tc, rtol=1e-3)
    assert np.all(np.abs(t_in - t_hard) <= np.arange(3) * tc * 1.001 + 1e-9)
    # the spring gives the speed back (elastic, like e = 1)
    out_idx = np.searchsorted(t, t_out)
    np.testing.assert_allclose(v[out_idx], -V1, rtol=1e-3)


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_hard_stop_bounces_then_holds_then_releases(solver):
    e, v_stick, t_rev, t_stop = 0.5, 0.05, 0.3, 0.35
    # t_rev is set when compiling: the instant of a time event is fixed then
    model = acausal.compile(PushedPiston, {"piston.end_stops": "hard", "push.t_rev": t_rev})
    res = model.simulate(t_stop, solver=solver, rtol=1e-9, atol=1e-11, output_interval=1e-3,
                         params={"piston.e_stop": e, "piston.v_stick": v_stick})
    # closed form: impact k at speed v_k = e^(k-1)·V1, next one 2·e·v_k/A0 later; held at the
    # first impact whose rebound speed e·v_k is below v_stick (the fifth: 0.031 m/s)
    t_exp, v_exp, tk, vk = [], [], T1, V1
    while True:
        t_exp.append(tk)
        v_exp.append(vk)
        if e * vk <= v_stick:
            break
        tk, vk = tk + 2.0 * e * vk / A0, e * vk
    assert len(t_exp) == 5
    impacts = [ev for ev in res.events if "piston.v" in ev.changes]
    np.testing.assert_allclose([ev.time for ev in impacts], t_exp, rtol=1e-7)
    np.testing.assert_allclose([ev.changes["piston.v"][0] for ev in impacts], v_exp, rtol=1e-6)
    assert [ev.changes["piston.v"][1] for ev in impacts][-1] == 0.0
    hold = impacts[-1].changes["piston.contact"]
    assert hold == (0.0, 1.0)
    # held at the stop while the force pushes it there: at rest, the stop carries the push
    held = (res.time > t_exp[-1]) & (res.time < t_rev)
    assert held.sum() > 100
    assert np.all(res["piston.contact"][held] == 1.0)
    assert np.all(res["piston.v"][held] == 0.0)
    np.testing.assert_allclose(res["piston.s"][held], S_MAX, atol=1e-9)
    np.testing.assert_allclose(res["piston.F_es"][held], -F0, rtol=1e-9)
    # released when the force reverses (the time event at t_rev), then free fall downwards
    release = [ev for ev in res.events if "piston.contact" in ev.changes
               and ev.changes["piston.contact"] == (1.0, 0.0)]
    assert len(release) == 1 and release[0].time == pytest.approx(t_rev, abs=1e-9)
    s_end = res.final("piston.s")
    assert s_end == pytest.approx(S_MAX - 0.5 * A0 * (t_stop - t_rev) ** 2, abs=1e-6)
    assert res.final("piston.F_es") == 0.0


class PulledPiston(Model):
    """The piston with its LuGre friction pulled into the upper stop by a ramped force."""

    piston = Piston(A_rod=0.0)
    pull = PrescribedForce(F=44.0, t_ramp=1.0)   # above the 40 N breakaway force
    env = FixedTemperature()

    def equations(self):
        yield connect(self.piston.flange_joint, self.pull.flange)
        yield connect(self.piston.heat, self.env.port)


def test_pulled_piston_with_friction_comes_to_rest_at_the_stop_in_both_variants():
    runs = {es: acausal.compile(PulledPiston, {"piston.end_stops": es}).simulate(
        2.0, solver="idas", rtol=1e-8, atol=1e-12, output_interval=1e-3)
        for es in ("spring", "hard")}
    spring, hard = runs["spring"], runs["hard"]
    impacts = [ev for ev in hard.events if "piston.v" in ev.changes]
    # the same motion up to the first contact, so the same arrival time at the stop
    t_in = crossings(spring.time, spring["piston.s"], spring["piston.v"], S_MAX, upward=True)
    assert t_in[0] == pytest.approx(impacts[0].time, abs=1e-6)
    # the hard stop: a few bounces (e = 0.5), then held at s_max, at rest (and no more
    # events: the held piston does not creep off the stop)
    assert impacts[-1].changes["piston.contact"] == (0.0, 1.0)
    assert 2 <= len(impacts) < 20 and impacts[-1].time < 1.2
    assert [ev for ev in hard.events if ev.kind == "state" and ev.time > impacts[-1].time] == []
    assert hard.final("piston.s") == pytest.approx(S_MAX, abs=1e-9)
    assert hard.final("piston.v") == 0.0
    # the spring: at rest inside the stop by the penetration that carries the force,
    # sqrt(|F_es|/k_es) (0.23 mm); so both end positions agree to within sqrt(F/k_es) with
    # F <= 44 N + 40 N of pull and friction: 0.29 mm at k_es = 1e9 N/m²
    depth = spring.final("piston.s") - S_MAX
    assert depth == pytest.approx(math.sqrt(-spring.final("piston.F_es") / K_ES), rel=1e-6)
    assert 0.0 < depth < math.sqrt(84.0 / K_ES)
    assert abs(spring.final("piston.v")) < 1e-9
    # in both, the stop carries the pull less the friction (statically indeterminate: the
    # bristle deflection at rest depends on the history of the contact)
    for res in (spring, hard):
        assert res.final("piston.F_es") == pytest.approx(
            -44.0 + res.final("piston.F_fric"), abs=1e-6)


def test_the_valve_actuator_runs_into_its_lower_stop_in_both_variants():
    """The electro-pneumatic SRPV of the control-design workflow (4 cells per pipe), the
    upper chamber filled at the servo valve's largest flow: the piston is pushed down into
    the lower stop (valve fully open) and pressed there by a growing force."""
    s_min = stroke_limits()[0]
    params = {**cd.FRICTIONLESS, "rate.k": cd.M_FLOW_MAX}
    runs = {es: acausal.compile(cd.Plant, {"n_cells": cd.N_CELLS_QUICK,
                                           f"{cd.PISTON}.end_stops": es}).simulate(
        2.5, rtol=1e-6, atol=1e-8, output_interval=2e-3, params=params, chunk_wall_time=None)
        for es in ("spring", "hard")}
    spring, hard = runs["spring"], runs["hard"]
    s_name, v_name = cd.Y_POSITION, f"{cd.PISTON}.v"
    impacts = [ev for ev in hard.events if v_name in ev.changes]
    t_in = crossings(spring.time, -spring[s_name], -spring[v_name], -s_min, upward=True)
    # the same motion until the piston arrives at the stop: the same arrival time (the
    # Newton step on the 2 ms grid is accurate to ~1e-5 s at this speed and acceleration)
    assert len(impacts) >= 2 and t_in[0] == pytest.approx(impacts[0].time, abs=1e-4)
    # hard stop: bounces, then held there for the rest of the run
    assert impacts[-1].changes[f"{cd.PISTON}.contact"] == (0.0, -1.0)
    assert hard.final(f"{cd.PISTON}.contact") == -1.0
    assert hard.final(s_name) == pytest.approx(s_min, abs=1e-9)
    # spring: inside the stop by the penetration that carries the stop force,
    # sqrt(F_es/k_es) (under 1 mm for the ~800 N of the chamber pressure at k_es = 1e9)
    depth = s_min - spring.final(s_name)
    assert depth == pytest.approx(math.sqrt(spring.final(f"{cd.PISTON}.F_es") / K_ES), rel=1e-4)
    assert 0.0 < depth < 1e-3
    # both carry the same chamber force at the stop, within what the different piston
    # positions (the spring's depth) change in the chamber volumes
    assert hard.final(f"{cd.PISTON}.F_es") == pytest.approx(
        spring.final(f"{cd.PISTON}.F_es"), rel=0.05)


# ---------------------------------------------------------------------------------------------
# Check valve and relief valve: switching pressures with hysteresis
# ---------------------------------------------------------------------------------------------

P_AMB, T_GAS = 1e5, 293.15


class RampReservoir(Model):
    """Pressure ``p0 + rate·(t_peak − |t − t_peak|)``: up, then down at the same rate."""

    p0 = Parameter(P_AMB, unit="Pa")
    rate = Parameter(1e5, unit="Pa/s")
    t_peak = Parameter(0.5, unit="s")
    port = FluidPort()

    def equations(self):
        yield self.port.p == self.p0 + self.rate * (self.t_peak - ac_abs(time - self.t_peak))
        yield self.port.h_outflow == Air.h(T_GAS)


class CheckValveRig(Model):
    """Ramped pressure → check valve → ambient; ``passed`` counts the mass through it."""

    source = RampReservoir()
    valve = CheckValve()
    ambient = Ambient(p=P_AMB, T=T_GAS)
    passed = Variable(start=0.0, fixed=True, unit="kg", description="mass through the valve")

    def equations(self):
        yield connect(self.source.port, self.valve.port_a)
        yield connect(self.valve.port_b, self.ambient.port)
        yield der(self.passed) == self.valve.m_flow


def switchings(res, name: str) -> tuple[list[float], list[float]]:
    """The times where the discrete ``name`` goes 0 → 1 and 1 → 0."""
    ups = [ev.time for ev in res.events if ev.changes.get(name) == (0.0, 1.0)]
    downs = [ev.time for ev in res.events if ev.changes.get(name) == (1.0, 0.0)]
    return ups, downs


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_check_valve_opens_at_cracking_and_recloses_at_reseat_pressure(solver):
    model = acausal.compile(CheckValveRig)
    rate, t_peak, dp_crack, dp_reseat = 1e5, 0.5, 2e4, 5e3
    res = model.simulate(1.0, solver=solver, rtol=1e-8, atol=1e-10, output_interval=0.01,
                         params={"valve.dp_crack": dp_crack, "valve.dp_reseat": dp_reseat})
    ups, downs = switchings(res, "valve.open")
    # the ramp crosses the cracking pressure on the way up and the (lower) reseat pressure on
    # the way down: dp(t) = rate·t for t <= t_peak, rate·(2 t_peak − t) after
    assert ups == pytest.approx([dp_crack / rate], abs=1e-7)
    assert downs == pytest.approx([2.0 * t_peak - dp_reseat / rate], abs=1e-7)
    # the hysteresis: between the reseat and the cracking pressure the state depends on the
    # history: closed on the way up, open on the way down
    dp, is_open = res["valve.dp"], res["valve.open"]
    band = (dp > dp_reseat + 100.0) & (dp < dp_crack - 100.0)
    rising = res.time < t_peak
    assert np.all(is_open[band & rising] == 0.0) and np.all(is_open[band & ~rising] == 1.0)
    # no flow while closed (no leakage), forward flow while open
    assert np.all(res["valve.m_flow"][is_open == 0.0] == 0.0)
    assert np.all(res["valve.m_flow"][is_open == 1.0] > 0.0)
    assert res.final("passed") > 0.0


@pytest.mark.parametrize(("dp0", "open_start", "open_at_start"), [
    (3e4, 0.0, 1.0),    # above the cracking pressure: lifted
    (0.0, 1.0, 0.0),    # below the reseat pressure: seated
    (1e4, 0.0, 0.0),    # in the band: as its start value says
    (1e4, 1.0, 1.0)])
def test_check_valve_state_at_the_start(dp0, open_start, open_at_start):
    class Rig(CheckValveRig):
        valve = CheckValve(open={"start": open_start})

    res = acausal.compile(Rig).simulate(0.05, output_interval=0.01,
                                        params={"source.p0": P_AMB + dp0})
    assert np.all(res["valve.open"] == open_at_start)


class IsothermalVessel(Model):
    """A rigid vessel of volume ``V`` at the constant temperature ``T_GAS``: state ``p``;
    an inlet and an outlet port (two-port connections, no stream mixing)."""

    V = Parameter(1e-4, unit="m3")
    inlet = FluidPort()
    outlet = FluidPort()
    p = Variable(start=P_AMB, fixed=True, unit="Pa", nominal=1e5, state_select="prefer")

    def equations(self):
        for port in (self.inlet, self.outlet):
            yield port.p == self.p
            yield port.h_outflow == Air.h(T_GAS)
        yield self.V / (Air.R * T_GAS) * der(self.p) == self.inlet.m_flow + self.outlet.m_flow


class ReliefRig(Model):
    """The vessel filled at a constant rate (1e4 Pa/s while closed), with a relief valve."""

    vessel = IsothermalVessel()
    fill = MassFlowSource(m_flow=1e4 * 1e-4 / (287.0 * T_GAS), T=T_GAS)
    valve = ReliefValve(p_crack=2e4, p_reseat=1.5e4)
    ambient = Ambient(p=P_AMB, T=T_GAS)

    def equations(self):
        yield connect(self.fill.port, self.vessel.inlet)
        yield connect(self.vessel.outlet, self.valve.port_a)
        yield connect(self.valve.port_b, self.ambient.port)


def test_relief_valve_cycles_between_set_and_reseat_pressure():
    model = acausal.compile(ReliefRig)
    res = model.simulate(3.2, rtol=1e-8, atol=1e-6, output_interval=0.01)
    ups, downs = switchings(res, "valve.open")
    rate, p_crack, p_reseat = 1e4, 2e4, 1.5e4
    # closed, the vessel pressure rises linearly at `rate`: it reaches the set pressure at
    # p_crack/rate, and after each reseat it needs (p_crack − p_reseat)/rate to open again
    assert len(ups) >= 3 and len(downs) >= 2
    assert ups[0] == pytest.approx(p_crack / rate, abs=1e-6)
    closed = np.array(ups[1:]) - np.array(downs[: len(ups) - 1])
    np.testing.assert_allclose(closed, (p_crack - p_reseat) / rate, atol=1e-6)
    # the valve switches exactly at its set and reseat pressures (event rows)
    for t_ev, p_set in [(t, p_crack) for t in ups] + [(t, p_reseat) for t in downs]:
        rows = np.flatnonzero(res.time == t_ev)
        assert len(rows) == 2  # left and right limit
        assert res["vessel.p"][rows[0]] - P_AMB == pytest.approx(p_set, abs=0.05)
    # it protects the vessel: never above the set pressure
    assert res["vessel.p"].max() - P_AMB <= p_crack + 0.05


# ---------------------------------------------------------------------------------------------
# The control-design workflow with the LQG as a sampled (100 Hz) controller
# ---------------------------------------------------------------------------------------------



@pytest.fixture(scope="module")
def lqg_steps():
    """Steps 1-6b of the workflow at the quick size, with a short comparison window: the
    frictionless plant at its steady state, linearized and reduced, the LQG design, and a
    set-point step on the detailed model with the continuous and with the sampled LQG."""
    st = cd.Settings(n_cells=cd.N_CELLS_QUICK, settle_time=20.0, sampled_window=2.0)
    plant = acausal.compile(cd.Plant, {"n_cells": st.n_cells})
    ol = plant.simulate(st.settle_time, rtol=cd.RTOL, atol=cd.ATOL, output_interval=0.05,
                        params=cd.FRICTIONLESS, chunk_wall_time=None)
    lin = acausal.linearize(plant, at=ol, inputs=[cd.INPUT],
                            outputs=[cd.Y_PRESSURE, cd.Y_POSITION])
    order = cd.choose_order(lin, ol.x[-1], **cd.REDUCTION)
    _, reduced, _ = cd.reduce_model(lin, ol.x[-1], order, **cd.REDUCTION)
    ctrl, _ = cd.design_lqg(reduced, cd.LQGDesign())
    op = {"p0": ol.final(cd.Y_PRESSURE), "s0": ol.final(cd.Y_POSITION)}
    model = acausal.compile(cd.closed_loop_model(ctrl), {"n_cells": st.n_cells})
    runs, info = cd.sampled_step(ctrl, model, st, op)
    return st, ctrl, runs, info


def test_sampled_controller_is_the_zero_order_hold_discretization(lqg_steps):
    import control
    from scipy.linalg import expm

    _, ctrl, _, _ = lqg_steps
    ctrl_d = acausal.components.srpv.sampled_controller(ctrl)
    assert ctrl_d.dt == pytest.approx(0.01) and ctrl_d.nstates == ctrl.nstates
    assert ctrl_d.input_labels == ctrl.input_labels
    # ZOH: A_d = exp(A·T), B_d = ∫₀ᵀ exp(A·τ) dτ · B: the blocks of the exponential of the
    # augmented matrix [[A, B], [0, 0]]·T
    n, m = ctrl.nstates, ctrl.ninputs
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = ctrl.A * 0.01, ctrl.B * 0.01
    e = expm(big)
    np.testing.assert_allclose(ctrl_d.A, e[:n, :n], atol=1e-12)
    np.testing.assert_allclose(ctrl_d.B, e[:n, n:], atol=1e-12)
    with pytest.raises(ValueError, match="continuous-time"):
        acausal.components.srpv.sampled_controller(control.c2d(ctrl, 0.01))


def test_sampled_lqg_differs_little_but_measurably_from_the_continuous_one(lqg_steps):
    st, _, runs, info = lqg_steps
    sampled = runs["sampled"]
    # the sampled controller really runs at 100 Hz: one time event per sample, exactly
    sample_times = np.array([ev.time for ev in sampled.events if ev.kind == "time"])
    assert len(sample_times) == info["samples"] >= 100 * (info["t_step"] + st.sampled_window)
    np.testing.assert_allclose(np.diff(sample_times), 0.01, atol=1e-9)
    # its output is held between the samples: the flow command (the compensator is off) is
    # the same from the right limit of one sample to the left limit of the next, and jumps
    # at the samples
    rows = [np.flatnonzero(sampled.time == t) for t in sample_times]
    m_flow = sampled["m_flow"]
    held = [(m_flow[a[-1]], m_flow[b[0]]) for a, b in zip(rows[:-1], rows[1:])
            if len(a) == 2 and len(b) == 2]
    assert len(held) > 100
    np.testing.assert_allclose([h[0] for h in held], [h[1] for h in held], rtol=1e-9,
                               atol=1e-15)
    assert max(abs(m_flow[a[1]] - m_flow[a[0]]) for a in rows if len(a) == 2) > 0.0
    # the difference to the continuous LQG: not zero (a sampled controller is not the
    # continuous one: the hold delays its action by half a sample on average), but small:
    # 100 Hz is far above the loop's bandwidth (it settles in seconds)
    assert info["max_difference_Pa"] > 1.0                 # far above the solver tolerance
    assert info["relative_difference"] < 0.02              # below 2 % of the 10 kPa step
    assert info["overshoot_pct"] < 10.0
