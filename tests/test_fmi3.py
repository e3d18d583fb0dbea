"""FMI 3.0 Model Exchange export (acausal.fmi, ``fmi_version="3.0"``): FMUs round-tripped
through FMPy's FMI 3.0 support (issue 17, the stretch item).

The FMUs are built once per module in a temporary folder. References: closed forms,
acausal's own simulation (IDAS on the DAE form, rtol 1e-10: an integrator independent of
the FMU's C code and of FMPy's CVODE), the equations of the models (directional
derivatives, dependencies) and the FMI 3.0 XML schemas shipped with FMPy
(``fmpy/schema/fmi3``). The models are those of the FMI 2.0 tests, imported from there.
"""

from __future__ import annotations

import ctypes
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

import acausal as ac  # noqa: E402
from acausal.errors import OptionError  # noqa: E402
from acausal.fmi import export_fmu  # noqa: E402
from acausal.library.demos import RC, BouncingBall  # noqa: E402
from tests.test_fmi import DrivenMSD, TornLoop, _compare_all, msd_closed_form  # noqa: E402
from tests.test_fmi_hybrid import H0, E, G, _compare_with_acausal, ball_height  # noqa: E402


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu3")
    out = {}
    for key, cls in (("rc", RC), ("msd", DrivenMSD), ("loop", TornLoop),
                     ("ball", BouncingBall)):
        model = ac.compile(cls)
        out[key] = (model, export_fmu(model, folder / f"{key}.fmu", fmi_version="3.0"))
    return out


def _xml(fmu: Path, name: str = "modelDescription.xml") -> bytes:
    with zipfile.ZipFile(fmu) as zf:
        return zf.read(name)


def _schema_errors(text: bytes, schema_file: str) -> list[str]:
    """Problems of `text` against one of FMPy's FMI 3.0 XML schemas (lxml)."""
    from lxml import etree

    folder = Path(fmpy.__file__).resolve().parent / "schema" / "fmi3"
    schema = etree.XMLSchema(file=str(folder / schema_file))
    doc = etree.fromstring(text)
    return [] if schema.validate(doc) else [str(e) for e in schema.error_log]


def _vr(fmu: Path) -> dict[str, int]:
    md = fmpy.read_model_description(str(fmu))
    return {v.name: v.valueReference for v in md.modelVariables}


def _instance(fmu: Path, tmp_path: Path, log=None, start: dict | None = None):
    """An FMI 3.0 Model Exchange instance of `fmu` after its initialization (FMPy's
    low-level API); `log` receives (status, category, message)."""
    from fmpy.fmi3 import FMU3Model

    md = fmpy.read_model_description(str(fmu))
    m = FMU3Model(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu), str(tmp_path / "u")),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="fmi3")
    sink = log if log is not None else (lambda *a: None)
    # the callback object is kept by the FMU3Model (m.logMessage) for the instance's life
    m.instantiate(logMessage=lambda env, status, cat, msg: sink(status, cat.decode(),
                                                                msg.decode()))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    for name, value in (start or {}).items():
        m.setFloat64([vr[name]], [value])
    m.enterInitializationMode(startTime=0.0)
    m.exitInitializationMode()
    return m, vr


@pytest.mark.parametrize("key", ["rc", "msd", "loop", "ball"])
def test_fmpy_validation_and_the_fmi3_schemas_report_no_problem(build, key):
    fmu = build[key][1]
    assert validate_fmu(str(fmu)) == []
    assert _schema_errors(_xml(fmu), "fmi3ModelDescription.xsd") == []
    assert _schema_errors(_xml(fmu, "sources/buildDescription.xml"),
                          "fmi3BuildDescription.xsd") == []
    assert fmpy.read_model_description(str(fmu)).fmiVersion == "3.0"


def test_rc_model_exchange_matches_closed_form_and_acausal(build):
    model, fmu = build["rc"]
    res = _compare_all(model, fmu, 1.0, {}, "ModelExchange")
    t = res["time"]
    # 2 V through 10 Ohm into 0.1 F from 0 V: tau = 1 s
    assert np.allclose(res["c.v"], 2.0 * (1 - np.exp(-t)), rtol=1e-4, atol=1e-7)
    assert np.allclose(res["r.i"], 0.2 * np.exp(-t), rtol=1e-4, atol=1e-8)


def test_rc_parameter_set_through_fmi3(build):
    res = fmpy.simulate_fmu(str(build["rc"][1]), stop_time=1.0, output_interval=0.05,
                            relative_tolerance=1e-9, start_values={"r.R": 5.0},
                            output=["c.v"])
    t = res["time"]
    assert np.allclose(res["c.v"], 2.0 * (1 - np.exp(-t / 0.5)), rtol=1e-4, atol=1e-7)


def test_driven_msd_with_input_matches_closed_form_and_acausal(build):
    model, fmu = build["msd"]
    inp = np.array([(0.0, 2.0), (5.0, 2.0)], dtype=[("time", float), ("u.u", float)])
    res = _compare_all(model, fmu, 5.0, {"u.u": 2.0}, "ModelExchange", inp=inp)
    exact = msd_closed_form(res["time"], 2.0)
    assert np.allclose(res["m.s"], exact, rtol=1e-4, atol=1e-6)
    assert np.allclose(res["y.u"], exact, rtol=1e-4, atol=1e-6)


def test_torn_block_and_initial_equation_honour_a_changed_parameter(build):
    # a = 0.4: the FMU's initialization solves v = 2 a (not the exported default 2 * 1.5)
    model, fmu = build["loop"]
    res = _compare_all(model, fmu, 1.0, {"a": 0.4}, "ModelExchange", start_values={"a": 0.4})
    exact = 0.8 * np.exp(-res["time"])
    assert np.allclose(res["v"], exact, rtol=1e-4, atol=1e-7)
    assert np.allclose(res["z"], exact, rtol=1e-4, atol=1e-7)


def test_model_description_is_in_the_fmi3_format(build):
    """Float64 variables with causality/variability/initial, ``derivative=`` as the state's
    value reference, the independent variable ``time``, units with SI base exponents, and
    ModelStructure with Output, ContinuousStateDerivative and InitialUnknown elements whose
    dependencies (value references) are those of ``m s'' = -c (s - s_rel0 - s0) - d s' + u``
    and ``y = s``."""
    root = ET.fromstring(_xml(build["msd"][1]))
    assert root.get("fmiVersion") == "3.0" and root.get("instantiationToken")
    me = root.find("ModelExchange")
    assert me.get("providesDirectionalDerivatives") == "true"
    assert me.get("canGetAndSetFMUState") == "true" and root.find("CoSimulation") is None
    mv = root.find("ModelVariables")
    assert {el.tag for el in mv} == {"Float64"}
    v = {el.get("name"): el.attrib for el in mv}
    assert (v["time"]["causality"], v["time"]["variability"]) == ("independent", "continuous")
    assert (v["u.u"]["causality"], v["u.u"]["variability"], float(v["u.u"]["start"])) == (
        "input", "continuous", 0.0)
    assert (v["k.c"]["causality"], v["k.c"]["variability"], v["k.c"]["initial"],
            float(v["k.c"]["start"])) == ("parameter", "tunable", "exact", 4.0)
    assert v["y.u"]["causality"] == "output" and v["y.u"]["initial"] == "calculated"
    for s in ("m.s", "m.v"):
        assert (v[s]["causality"], v[s]["initial"]) == ("output", "exact")
        assert v[f"der({s})"]["derivative"] == v[s]["valueReference"]
        assert "start" not in v[f"der({s})"]
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.find("UnitDefinitions")}
    n = units[v["m.flange_a.f"]["unit"]]
    assert (n["kg"], n["m"], n["s"]) == ("1", "1", "-2")
    assert (units["m/s"]["m"], units["m/s"]["s"]) == ("1", "-1") and units["s"] == {"s": "1"}
    name_of = {int(a["valueReference"]): name for name, a in v.items()}
    ms = root.find("ModelStructure")
    tags = [el.tag for el in ms]
    assert tags == sorted(tags, key=["Output", "ContinuousStateDerivative",
                                     "InitialUnknown"].index)   # the schema's order

    def deps(tag):
        return {name_of[int(el.get("valueReference"))]:
                sorted(name_of[int(d)] for d in el.get("dependencies", "").split())
                for el in ms.findall(tag)}
    assert deps("Output") == {"m.s": ["m.s"], "m.v": ["m.v"], "y.u": ["m.s"]}
    assert deps("ContinuousStateDerivative") == {"der(m.s)": ["m.v"],
                                                 "der(m.v)": ["m.s", "m.v", "u.u"]}
    assert deps("InitialUnknown") == {
        "der(m.s)": ["m.v"], "y.u": ["m.s"],
        "der(m.v)": sorted(["m.m", "k.c", "k.s_rel0", "d.d", "f.s0", "u.u", "m.s", "m.v"])}


def test_get_float64_of_an_unknown_value_reference_is_an_error_with_a_message(build,
                                                                              tmp_path):
    from fmpy.fmi1 import FMICallException

    messages: list[tuple[int, str, str]] = []
    m, vr = _instance(build["rc"][1], tmp_path, log=lambda *a: messages.append(a))
    with pytest.raises(FMICallException) as info:   # FMPy raises on fmi3Error
        m.getFloat64([12345])
    assert info.value.status == 3                    # fmi3Error, not a crash
    assert any(s == 3 and cat == "logStatusError" and "fmi3GetFloat64" in msg
               and "value reference 12345" in msg for s, cat, msg in messages), messages
    # time is a variable of its own, read-only
    assert m.getFloat64([vr["time"]]) == [0.0]
    with pytest.raises(FMICallException):
        m.setFloat64([vr["time"]], [1.0])
    assert "independent variable time" in messages[-1][2]
    # a computed variable cannot be set: the core's message names the fmi3 function
    with pytest.raises(FMICallException):
        m.setFloat64([vr["r.i"]], [1.0])
    assert messages[-1][2].startswith("fmi3SetFloat64: variable r.i"), messages[-1]
    # known ones still work: c.v at t = 0 is its fixed start 0, r.i = 2 V / 10 Ohm
    assert m.getFloat64([vr["c.v"], vr["r.i"]]) == [0.0, pytest.approx(0.2, rel=1e-12)]
    m.terminate()
    m.freeInstance()


def test_wrong_instantiation_token_is_refused_with_a_message(build, tmp_path):
    from fmpy.fmi3 import FMU3Model

    fmu = build["rc"][1]
    md = fmpy.read_model_description(str(fmu))
    messages: list[bytes] = []
    m = FMU3Model(guid="{not-this-one}", unzipDirectory=fmpy.extract(str(fmu), str(tmp_path)),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="token")
    with pytest.raises(Exception, match="Failed to instantiate"):
        m.instantiate(logMessage=lambda env, status, cat, msg: messages.append(msg))
    assert any(b"wrong GUID {not-this-one}" in msg and md.guid.encode() in msg
               for msg in messages), messages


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


def test_continuous_states_derivatives_and_fmu_state(build, tmp_path):
    """The Model Exchange calls on the driven mass-spring-damper (s = 1, v = 0, u = 2 set
    before the initialization): der = (v, u - 4 s - 0.4 v) = (0, -2); then the FMU state
    saved, the states changed, the state set again (directly and after serialization)
    restores them and their derivatives."""
    m, vr = _instance(build["msd"][1], tmp_path, start={"u.u": 2.0})
    n = ctypes.c_size_t()
    m.fmi3GetNumberOfContinuousStates(m.component, ctypes.byref(n))
    assert n.value == 2
    m.fmi3GetNumberOfEventIndicators(m.component, ctypes.byref(n))
    assert n.value == 0
    m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    x, dx = (ctypes.c_double * 2)(), (ctypes.c_double * 2)()
    m.getContinuousStates(x, 2)
    m.getContinuousStateDerivatives(dx, 2)
    assert list(x) == [1.0, 0.0] and np.allclose(list(dx), [0.0, -2.0], rtol=1e-14)
    state = m.getFMUState()
    blob = m.serializeFMUState(state)
    m.setTime(0.5)
    m.setContinuousStates((ctypes.c_double * 2)(0.5, 1.0), 2)
    m.getContinuousStateDerivatives(dx, 2)
    assert np.allclose(list(dx), [1.0, 2.0 - 2.0 - 0.4], rtol=1e-14)
    for restored in (state, m.deserializeFMUState(blob)):
        m.setFMUState(restored)
        m.getContinuousStates(x, 2)
        m.getContinuousStateDerivatives(dx, 2)
        assert list(x) == [1.0, 0.0] and np.allclose(list(dx), [0.0, -2.0], rtol=1e-14)
        assert m.getFloat64([vr["time"]]) == [0.0]
        m.freeFMUState(restored)
    m.terminate()
    m.freeInstance()


def test_bouncing_ball_events_in_fmi3_model_exchange(build, tmp_path):
    """A hybrid model: the event indicators are Float64 variables named by EventIndicator
    elements (at the start h = 1, v = 0: the indicator of ``h <= 0`` is -|h| = -1, that of
    ``v <= 0`` positive, the relation holding); FMPy's FMI 3.0 run matches the closed form
    of the parabolas (1e-6 m), the first impact at sqrt(2 h / g) with the rebound -e
    pre(v), and acausal's own run."""
    from fmpy.fmi1 import FMICallException

    model, fmu = build["ball"]
    md = fmpy.read_model_description(str(fmu))
    assert md.numberOfEventIndicators == 2 and len(md.eventIndicators) == 2
    assert all(e.variable.name.startswith("_event_indicator_") for e in md.eventIndicators)
    m, vr = _instance(fmu, tmp_path)
    ind = [e.variable.valueReference for e in md.eventIndicators]
    got = m.getFloat64(ind)
    g = (ctypes.c_double * 2)()
    m.getEventIndicators(g, 2)
    assert got == list(g) and got[0] == -1.0 and got[1] > 0.0
    with pytest.raises(FMICallException):
        m.setFloat64(ind[:1], [0.0])
    m.terminate()
    m.freeInstance()
    names = ["h", "v", "der(h)", "der(v)", "flying", "impact", "v_new"]
    res = fmpy.simulate_fmu(str(fmu), stop_time=2.5, output_interval=0.01,
                            relative_tolerance=1e-9, output=names, record_events=False)
    np.testing.assert_allclose(res["h"], ball_height(res["time"]), rtol=0, atol=1e-6)
    _compare_with_acausal(model, res, 2.5, names)
    res = fmpy.simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.01,
                            relative_tolerance=1e-9, output=["v"], record_events=True)
    t = np.asarray(res["time"])
    k = int(np.flatnonzero(np.diff(t) == 0)[0])
    t1 = np.sqrt(2 * H0 / G)
    assert t[k] == pytest.approx(t1, abs=1e-7)
    assert res["v"][k + 1] == pytest.approx(E * G * t1, rel=1e-6)


def test_sources_rebuild_from_the_build_description(build, tmp_path):
    """The files ``sources/buildDescription.xml`` lists build the binary on their own; the
    FMU's binary exports the fmi3 functions only (the core's fmi2 entry points are
    internal)."""
    fmu = build["rc"][1]
    with zipfile.ZipFile(fmu) as zf:
        names = set(zf.namelist())
        zf.extractall(tmp_path)
    assert "binaries/x86_64-linux/RC.so" in names or "binaries/aarch64-linux/RC.so" in names
    files = [el.get("name") for el in
             ET.fromstring(_xml(fmu, "sources/buildDescription.xml")).iter("SourceFile")]
    assert {"fmu.c", "fmu3.c"} <= set(files) and all(f"sources/{f}" in names for f in files)
    assert {"sources/fmi3Functions.h", "sources/fmi3PlatformTypes.h"} <= names
    src, lib = tmp_path / "sources", tmp_path / "rebuilt.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-I", str(src), *[str(src / f) for f in files],
                    "-o", str(lib), "-lm"], check=True, capture_output=True)
    dll = ctypes.CDLL(str(lib))
    dll.fmi3GetVersion.restype = ctypes.c_char_p
    assert dll.fmi3GetVersion() == b"3.0"
    shipped = ctypes.CDLL(str(next(tmp_path.glob("binaries/*/RC.so"))))
    assert hasattr(shipped, "fmi3GetFloat64")
    if sys.platform.startswith("linux"):   # the linker version script (GNU ld)
        assert not hasattr(shipped, "fmi2GetReal")


def test_fmi3_co_simulation_and_unknown_versions_are_option_errors(tmp_path):
    model = ac.compile(RC)
    for kind in ("cs", "both"):
        with pytest.raises(OptionError, match="FMI 3.0 Co-Simulation is not supported yet"):
            export_fmu(model, tmp_path / "rc.fmu", kind=kind, fmi_version="3.0")
    with pytest.raises(OptionError, match=r"fmi_version='1.0': use '2.0' or '3.0'"):
        export_fmu(model, tmp_path / "rc.fmu", fmi_version="1.0")
    assert not (tmp_path / "rc.fmu").exists()


def test_cli_fmu_command_writes_an_fmi3_fmu(tmp_path):
    """``acausal fmu MODULE:CLASS -o file --fmi 3 --param r.R=5``: a valid FMI 3.0 FMU whose
    default time constant is 0.5 s."""
    from acausal.cli import main

    out = tmp_path / "rc3_cli.fmu"
    assert main(["fmu", "acausal.library.demos:RC", "-o", str(out), "--fmi", "3",
                 "--param", "r.R=5"]) == 0
    assert validate_fmu(str(out)) == []
    assert fmpy.read_model_description(str(out)).fmiVersion == "3.0"
    res = fmpy.simulate_fmu(str(out), stop_time=1.0, output=["c.v"], relative_tolerance=1e-9)
    np.testing.assert_allclose(res["c.v"][-1], 2.0 * (1.0 - np.exp(-1.0 / 0.5)), rtol=1e-5)
