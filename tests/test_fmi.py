"""FMI 2.0 export (acausal.fmi): FMUs round-tripped through FMPy (issue 17).

Each FMU is built once per module (fixtures of module scope) in a temporary folder. The
references are closed forms and acausal's own simulation (an independent integrator, IDAS
on the DAE form, tight tolerances); ``fmpy.validation.validate_fmu`` is FMPy's checker of
the model description (schema, names, ModelStructure, start values, units).
"""

from __future__ import annotations

import ctypes
import subprocess
import zipfile
from collections import deque
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

import acausal as ac  # noqa: E402
from acausal import Model, Parameter, Variable, connect, der  # noqa: E402
from acausal.connectors import RealInput, RealOutput  # noqa: E402
from acausal.errors import FMUExportError, OptionError  # noqa: E402
from acausal.fmi import export_fmu  # noqa: E402
from acausal.fmi.import_ import fmpy_logger_callbacks  # noqa: E402
from acausal.library.demos import RC, Pendulum  # noqa: E402
from acausal.library.translational import Damper, Fixed, Force, Mass, Spring  # noqa: E402


class DrivenMSD(Model):
    """Mass 1 kg on a 4 N/m spring and a 0.4 N.s/m damper, pushed by the input force u."""

    u = RealInput()
    y = RealOutput()
    m = Mass(m=1.0, s={"start": 1.0, "fixed": True}, v={"start": 0.0, "fixed": True})
    k = Spring(c=4.0)
    d = Damper(d=0.4)
    f = Fixed()
    force = Force()

    def equations(self):
        connect(self.f.flange, self.k.flange_a)
        connect(self.k.flange_b, self.m.flange_a)
        connect(self.f.flange, self.d.flange_a)
        connect(self.d.flange_b, self.m.flange_a)
        connect(self.u, self.force.f)
        connect(self.force.flange, self.m.flange_b)
        yield self.y.u == self.m.s


class TornLoop(Model):
    """``der(v) = -z`` with ``z^3 + z = v^3 + v`` (a nonlinear torn block whose solution is
    ``z = v``) and the initial equation ``v = 2 a``: ``v = 2 a exp(-t)``."""

    a = Parameter(1.5)
    v = Variable(start=1.0)
    z = Variable(start=0.5)

    def equations(self):
        yield der(self.v) == -self.z
        yield self.z ** 3 + self.z == self.v ** 3 + self.v

    def initial_equations(self):
        yield self.v == 2 * self.a


def msd_closed_form(t: np.ndarray, F: float, m=1.0, c=0.4, k=4.0, s0=1.0, v0=0.0):
    """``m s'' + c s' + k s = F`` from ``s0, v0`` (underdamped)."""
    w = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    wd = w * np.sqrt(1 - zeta ** 2)
    e0 = s0 - F / k
    return F / k + np.exp(-zeta * w * t) * (e0 * np.cos(wd * t)
                                            + (v0 + zeta * w * e0) / wd * np.sin(wd * t))


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu")
    rc = ac.compile(RC)
    msd = ac.compile(DrivenMSD)
    loop = ac.compile(TornLoop)
    return {
        "rc": (rc, rc.export_fmu(folder / "RC.fmu")),                      # method, ME
        "msd": (msd, export_fmu(msd, folder / "MSD.fmu", kind="both")),
        "loop": (loop, export_fmu(loop, folder / "Loop.fmu", kind="both")),
    }


def _computed_names(model) -> list[str]:
    P = model.problem
    return [n for n in P.outputs if n not in set(P.p_names)]


def _compare_all(model, fmu: Path, stop: float, params: dict, fmi_type: str,
                 start_values: dict | None = None, inp=None) -> dict:
    """Every variable of the FMU against acausal's own run on the same grid (1e-4 relative,
    absolute floor 1e-4 of the variable's largest magnitude); returns the FMU's result."""
    names = _computed_names(model)
    res = fmpy.simulate_fmu(str(fmu), stop_time=stop, output_interval=0.01,
                            relative_tolerance=1e-9, fmi_type=fmi_type, output=names,
                            start_values=start_values or {}, input=inp)
    ref = model.simulate(stop, params=params, output_interval=0.01, rtol=1e-10, atol=1e-12)
    assert np.allclose(res["time"], ref.time, atol=1e-9)
    for n in names:
        a, b = np.asarray(res[n]), np.asarray(ref[n])
        scale = max(float(np.max(np.abs(b))), 1e-12)
        assert np.allclose(a, b, rtol=1e-4, atol=1e-4 * scale), (fmi_type, n)
    return res


@pytest.mark.parametrize("key", ["rc", "msd", "loop"])
def test_fmpy_validation_reports_no_problem(build, key):
    assert validate_fmu(str(build[key][1])) == []


def test_rc_model_exchange_matches_closed_form_and_acausal(build):
    model, fmu = build["rc"]
    res = _compare_all(model, fmu, 1.0, {}, "ModelExchange")
    t = res["time"]
    # 2 V through 10 Ohm into 0.1 F from 0 V: tau = 1 s
    assert np.allclose(res["c.v"], 2.0 * (1 - np.exp(-t)), rtol=1e-4, atol=1e-7)
    assert np.allclose(res["r.i"], 0.2 * np.exp(-t), rtol=1e-4, atol=1e-8)


def test_rc_parameter_set_through_fmi(build):
    _, fmu = build["rc"]
    res = fmpy.simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.05,
                            relative_tolerance=1e-9, start_values={"r.R": 5.0},
                            output=["c.v"])
    t = res["time"]
    assert np.allclose(res["c.v"], 2.0 * (1 - np.exp(-t / 0.5)), rtol=1e-4, atol=1e-7)


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_driven_msd_matches_closed_form_and_acausal(build, fmi_type):
    model, fmu = build["msd"]
    inp = np.array([(0.0, 2.0), (5.0, 2.0)], dtype=[("time", float), ("u.u", float)])
    res = _compare_all(model, fmu, 5.0, {"u.u": 2.0}, fmi_type, inp=inp)
    exact = msd_closed_form(res["time"], 2.0)
    assert np.allclose(res["m.s"], exact, rtol=1e-4, atol=1e-6)
    assert np.allclose(res["y.u"], exact, rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_torn_block_and_initial_equation_honour_a_changed_parameter(build, fmi_type):
    # a = 0.4: the FMU's initialization solves v = 2 a (not the exported default 2 * 1.5)
    model, fmu = build["loop"]
    res = _compare_all(model, fmu, 1.0, {"a": 0.4}, fmi_type, start_values={"a": 0.4})
    exact = 0.8 * np.exp(-res["time"])
    assert np.allclose(res["v"], exact, rtol=1e-4, atol=1e-7)
    assert np.allclose(res["z"], exact, rtol=1e-4, atol=1e-7)


def test_model_description_layout(build):
    md = fmpy.read_model_description(str(build["msd"][1]))
    v = {sv.name: sv for sv in md.modelVariables}
    assert (v["u.u"].causality, v["u.u"].variability) == ("input", "continuous")
    assert (v["k.c"].causality, v["k.c"].variability, v["k.c"].initial) == (
        "parameter", "tunable", "exact")
    assert float(v["k.c"].start) == 4.0
    assert v["y.u"].causality == "output"
    for s in ("m.s", "m.v"):
        assert v[s].causality == "output" and v[s].initial == "exact"
        assert v[f"der({s})"].derivative is v[s]
    assert [d.variable.name for d in md.derivatives] == ["der(m.s)", "der(m.v)"]
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.derivatives}
    assert deps == {"der(m.s)": ["m.v"], "der(m.v)": ["m.s", "m.v", "u.u"]}
    # units: N = kg m s-2 (FMI BaseUnit exponents)
    units = {u.name: u for u in md.unitDefinitions}
    n = units[v["m.flange_a.f"].unit].baseUnit
    assert (n.kg, n.m, n.s) == (1, 1, -2)
    assert v["m.v"].unit == "m/s" and (units["m/s"].baseUnit.m,
                                      units["m/s"].baseUnit.s) == (1, -1)
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.numberOfEventIndicators == 0


def test_fmu_holds_sources_that_rebuild(build, tmp_path):
    fmu = build["rc"][1]
    with zipfile.ZipFile(fmu) as zf:
        names = set(zf.namelist())
        zf.extractall(tmp_path)
    assert "binaries/linux64/RC.so" in names
    assert {"sources/fmu.c", "sources/acfmu_ode.c", "sources/fmi2Functions.h"} <= names
    # the files modelDescription.xml lists under SourceFiles build the binary on their own
    md = fmpy.read_model_description(str(fmu))
    files = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert "fmu.c" in files and all(f"sources/{f}" in names for f in files)
    lib = tmp_path / "rebuilt.so"
    src = tmp_path / "sources"
    subprocess.run(["gcc", "-shared", "-fPIC", "-I", str(src), *[str(src / f) for f in files],
                    "-o", str(lib), "-lm"], check=True, capture_output=True)
    dll = ctypes.CDLL(str(lib))
    dll.fmi2GetVersion.restype = ctypes.c_char_p
    assert dll.fmi2GetVersion() == b"2.0"


def test_get_real_of_unknown_value_reference_is_an_error_with_a_message(build, tmp_path):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Model, fmi2OK

    fmu = build["rc"][1]
    md = fmpy.read_model_description(str(fmu))
    unzipped = fmpy.extract(str(fmu), unzipdir=str(tmp_path / "x"))
    messages: deque[str] = deque()
    # FMPy's logger proxy keeps one process-wide logger: acausal's, which outlives the test
    callbacks = fmpy_logger_callbacks(messages)
    m = FMU2Model(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="rc")
    m.instantiate(callbacks=callbacks)
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.exitInitializationMode()
    vr = (ctypes.c_uint32 * 1)(12345)
    value = (ctypes.c_double * 1)()
    with pytest.raises(FMICallException) as info:  # FMPy's wrapper raises on fmi2Error
        m.fmi2GetReal(m.component, vr, 1, value)
    assert info.value.status == 3  # fmi2Error, not a crash
    assert any("value reference 12345" in msg for msg in messages), messages
    # a known one still works: c.v at t = 0 is the fixed start value 0
    cv = next(v.valueReference for v in md.modelVariables if v.name == "c.v")
    assert m.fmi2GetReal(m.component, (ctypes.c_uint32 * 1)(cv), 1, value) == fmi2OK
    assert value[0] == 0.0
    m.terminate()
    m.freeInstance()


def test_dynamic_state_selection_is_not_supported_yet(tmp_path):
    with pytest.raises(FMUExportError, match="Pendulum uses dynamic state selection"):
        export_fmu(ac.compile(Pendulum), tmp_path / "pendulum.fmu")


def test_missing_c_compiler_is_named(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "no-such-compiler-acausal")
    with pytest.raises(FMUExportError, match="C compiler.*no-such-compiler-acausal"):
        export_fmu(ac.compile(RC), tmp_path / "rc.fmu")


def test_unsupported_options_are_option_errors(tmp_path):
    model = ac.compile(RC)
    with pytest.raises(OptionError, match="use '2.0' or '3.0'"):   # FMI 3.0: test_fmi3.py
        export_fmu(model, tmp_path / "rc.fmu", fmi_version="1.0")
    with pytest.raises(OptionError, match="kind='xx'"):
        export_fmu(model, tmp_path / "rc.fmu", kind="xx")


def _instance(fmu: Path, tmp_path: Path, start: dict | None = None):
    """An initialized Model Exchange instance of `fmu` (FMPy's low-level API)."""
    from fmpy.fmi2 import FMU2Model

    md = fmpy.read_model_description(str(fmu))
    m = FMU2Model(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu), str(tmp_path / "u")),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="dd")
    m.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    for name, value in (start or {}).items():
        m.setReal([vr[name]], [value])
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.exitInitializationMode()
    return m, vr


def test_directional_derivatives_match_the_equations(build, tmp_path):
    # m s'' = -k s - d s' + u with m = 1, k = 4, d = 0.4
    m, vr = _instance(build["msd"][1], tmp_path)
    rows = [vr["der(m.s)"], vr["der(m.v)"], vr["y.u"]]
    for known, column in (("m.s", [0.0, -4.0, 1.0]), ("m.v", [1.0, -0.4, 0.0]),
                          ("u.u", [0.0, 1.0, 0.0]), ("k.c", [0.0, -1.0, 0.0])):
        got = m.getDirectionalDerivative(rows, [vr[known]], [1.0])
        assert np.allclose(got, column, rtol=1e-12, atol=1e-12), known
    m.terminate()
    m.freeInstance()


def test_directional_derivatives_through_a_torn_block(build, tmp_path):
    # z^3 + z = v^3 + v: dz/dv = (3 v^2 + 1) / (3 z^2 + 1) = 1 at z = v; der(v) = -z
    m, vr = _instance(build["loop"][1], tmp_path, {"a": 0.7})
    got = m.getDirectionalDerivative([vr["z"], vr["der(v)"]], [vr["v"]], [2.0])
    assert np.allclose(got, [2.0, -2.0], rtol=1e-9)
    assert m.getReal([vr["v"]])[0] == pytest.approx(1.4, rel=1e-12)
    m.terminate()
    m.freeInstance()


def test_problem_written_by_hand_exports(tmp_path):
    # a DAEProblem (no compiled model): the RC circuit with the current as an algebraic
    # variable and V as a top-level input; C.v = V (1 - exp(-t / (R C))) with R C = 1
    from acausal.solvers.reference_problems import rc_circuit

    fmu = export_fmu(rc_circuit(algebraic_current=True), tmp_path / "rc.fmu")
    assert validate_fmu(str(fmu)) == []
    inp = np.array([(0.0, 3.0), (2.0, 3.0)], dtype=[("time", float), ("V", float)])
    res = fmpy.simulate_fmu(str(fmu), stop_time=2.0, output_interval=0.05, input=inp,
                            relative_tolerance=1e-9, output=["C.v", "R.i"])
    t = res["time"]
    assert np.allclose(res["C.v"], 3.0 * (1 - np.exp(-t)), rtol=1e-4, atol=1e-7)
    assert np.allclose(res["R.i"], 1.5 * np.exp(-t), rtol=1e-4, atol=1e-7)


def test_cli_fmu_command_writes_a_valid_fmu_with_the_given_parameter(tmp_path):
    """``acausal fmu MODULE:CLASS -o file --param ...``: the FMU validates and its default
    parameter value is the one given (RC time constant 0.5 with r.R = 5)."""
    from acausal.cli import main

    out = tmp_path / "rc_cli.fmu"
    assert main(["fmu", "acausal.library.demos:RC", "-o", str(out), "--param", "r.R=5"]) == 0
    assert validate_fmu(str(out)) == []
    res = fmpy.simulate_fmu(str(out), stop_time=1.0, output=["c.v"], relative_tolerance=1e-9)
    v = res["c.v"]
    np.testing.assert_allclose(v[-1], 2.0 * (1.0 - np.exp(-1.0 / 0.5)), rtol=1e-5)


def test_initial_unknowns_list_their_dependencies(build):
    """InitialUnknowns' dependencies, from the initialization's sparsity: on the parameters,
    the inputs and the states with fixed start values (``initial="exact"``), read off the
    equations. ``m s'' = -c (s - s_rel0 - s0) - d s' + u``: ``der(m.v)`` depends on every
    parameter of that line, on the input and on both states; ``y = s``."""
    md = fmpy.read_model_description(str(build["msd"][1]))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.initialUnknowns}
    assert deps == {"der(m.s)": ["m.v"], "y.u": ["m.s"],
                    "der(m.v)": sorted(["m.m", "k.c", "k.s_rel0", "d.d", "f.s0", "u.u", "m.s",
                                        "m.v"])}
    # TornLoop: v comes from the initial equation v = 2 a, so v and der(v) = -z(v) depend
    # on a only (v's start value is not a condition: initial="approx", an unknown)
    md = fmpy.read_model_description(str(build["loop"][1]))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.initialUnknowns}
    assert deps == {"v": ["a"], "der(v)": ["a"]}


def test_fmu_state_get_set_and_serialize(build, tmp_path):
    """Co-Simulation: the state saved at t = 0.5 and set again (directly, and after a
    serialization round trip) gives the uninterrupted run's value at t = 1 exactly, and that
    value is the driven mass-spring-damper's closed form."""
    from fmpy.fmi2 import FMU2Slave

    fmu = build["msd"][1]
    md = fmpy.read_model_description(str(fmu))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu), str(tmp_path / "u")),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="state")
    s.instantiate()
    s.setupExperiment(tolerance=1e-9, startTime=0.0)
    s.setReal([vr["u.u"]], [2.0])
    s.enterInitializationMode()
    s.exitInitializationMode()

    def run(t0: float, n: int) -> float:
        for k in range(n):
            s.doStep(currentCommunicationPoint=t0 + 0.05 * k, communicationStepSize=0.05)
        return s.getReal([vr["m.s"]])[0]

    run(0.0, 10)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    first = run(0.5, 10)
    s.setFMUstate(state)
    assert run(0.5, 10) == first
    restored = s.deSerializeFMUstate(blob)
    s.setFMUstate(restored)
    assert run(0.5, 10) == first
    assert first == pytest.approx(float(msd_closed_form(np.array(1.0), 2.0)), rel=1e-7)
    s.freeFMUstate(state)
    s.freeFMUstate(restored)
    s.terminate()
    s.freeInstance()


class StiffPair(Model):
    """``der(a) = -1e4 (a - b)``, ``der(b) = -b`` (eigenvalues -1e4 and -1) from a = 0,
    b = 1: ``a = C e^-t - C e^(-1e4 t)`` with ``C = 1e4 / (1e4 - 1)``."""

    a = Variable(start=0.0, fixed=True)
    b = Variable(start=1.0, fixed=True)

    def equations(self):
        yield der(self.a) == -1e4 * (self.a - self.b)
        yield der(self.b) == -self.b


def test_co_simulation_solver_is_stiff_and_of_order_four(tmp_path):
    """The CS solver (RODAS4) on a stiff pair over 10 s with communication steps of 0.1 s:
    the error of ``a`` against the closed form stays below rtol / 10, the steps do not
    follow the stiffness (an explicit method needs > 5e4 for stability alone) and grow by
    about 100^(1/4) = 3.2 from rtol 1e-8 to 1e-10, as an order-4 method's do (the order-2
    Rosenbrock solver before it: 2088 steps at 1e-8, and 4.6 times as many at 1e-10)."""
    fmu = export_fmu(ac.compile(StiffPair), tmp_path / "stiff.fmu", kind="cs")
    C = 1e4 / (1e4 - 1)
    steps = {}
    for rtol in (1e-8, 1e-10):
        messages: list[bytes] = []
        res = fmpy.simulate_fmu(str(fmu), stop_time=10.0, output_interval=0.1,
                                relative_tolerance=rtol, output=["a"], debug_logging=True,
                                logger=lambda *args, into=messages: into.append(args[-1]))
        t = res["time"]
        exact = C * np.exp(-t) - C * np.exp(-1e4 * t)
        assert np.max(np.abs(res["a"] - exact)) < 0.1 * rtol
        fmpy_logger_callbacks()  # simulate_fmu freed its logger, FMPy's proxy still uses it
        found = [m for m in messages if b"steps" in m]
        steps[rtol] = int(found[0].split(b":")[1].split()[0])
    assert steps[1e-8] < 500
    assert 2.5 < steps[1e-10] / steps[1e-8] < 3.7


@pytest.mark.slow
def test_oscillation_case_co_simulation_matches_acausal(tmp_path):
    """The two-valve oscillation case (140 states, stick-slip oscillation) over 10 s: the
    Co-Simulation FMU (RODAS4 at rtol 1e-6) against acausal's IDAS (rtol 1e-9) within 1e-3
    relative (absolute floor 1e-3 of the largest magnitude, 1e-12 for a variable that is
    zero up to roundoff) on every output (the states), their derivatives and the linkage's
    accelerations, the most sensitive variables of the model (measured: 0.44 of the
    tolerance on all 1719 variables, docs/fmi.md). The whole test takes about 50 s, most of
    it the FMU's C build (make test-slow; the quick form is tests/test_fmi_srpv.py)."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    from oscillation_test_case import OscillationTestCase

    model = ac.compile(OscillationTestCase)
    fmu = export_fmu(model, tmp_path / "osc.fmu", kind="cs")
    assert validate_fmu(str(fmu)) == []
    md = fmpy.read_model_description(str(fmu))
    names = [v.name for v in md.modelVariables
             if v.causality == "output" or v.derivative is not None]
    names += [f"der(der(valve1.actuator.mechanism.rod_end.frame_b.R[{i},{j}]))"
              for i in (0, 1) for j in (0, 1)]
    res = fmpy.simulate_fmu(str(fmu), stop_time=10.0, output_interval=0.01,
                            relative_tolerance=1e-6, output=names)
    ref = model.simulate(10.0, output_interval=0.01, rtol=1e-9, atol=1e-9)
    assert np.allclose(res["time"], ref.time, atol=1e-9)
    for n in names:
        a, b = np.asarray(res[n]), np.asarray(ref[n])
        floor = max(1e-3 * float(np.max(np.abs(b))), 1e-12)
        np.testing.assert_allclose(a, b, rtol=1e-3, atol=floor, err_msg=n)
