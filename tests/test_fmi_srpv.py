"""FMU round trips of the SRPV models in quick form, in ``make test`` (issue 17).

The two-valve oscillation test case (``examples/oscillation_test_case.py``) and the
electro-pneumatic valve line of the control-design example (``examples/control_design.py``
``Plant``) with the fewest cells per pipe that work (:data:`CELLS`, :data:`PLANT_CELLS`) and
over a short horizon, exported as FMUs in a temporary folder and simulated by
``fmpy.simulate_fmu``. The reference is acausal's own simulation (IDAS on the DAE form at
tight tolerances, an integrator independent of the FMU's: FMPy's CVODE on the FMU's ODE
form in Model Exchange, the FMU's RODAS4 in Co-Simulation); ``fmpy.validation.validate_fmu``
is FMPy's checker of the model description. The full-size oscillation case over 10 s is
``tests/test_fmi.py::test_oscillation_case_co_simulation_matches_acausal`` (slow).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402
from test_fmi import _computed_names  # noqa: E402

import acausal as ac  # noqa: E402
from acausal.fmi import export_fmu  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CELLS = 1
"""Cells per pipe of the oscillation case: the fewest the pipe model allows (``n >= 1``)."""
PLANT_CELLS = 2
"""Cells per pipe of the valve line. With one cell FMPy's CVODE stops at t = 0.03 s (error
test failures down to h = 4e-10), while acausal's CVODES on the same ODE form and its IDAS
run through at rtol 1e-9; with two it runs (not diagnosed further)."""
STOP = 1.0
"""The horizon [s] of the quick round trips."""


def _examples_on_path() -> None:
    """Make the example scripts importable (as ``tests/test_fmi.py`` loads
    ``oscillation_test_case``)."""
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))


def _round_trip(model, fmu: Path, fmi_type: str, rtol: float, params: dict | None = None,
                fmu_rtol: float = 1e-9) -> tuple[dict, float]:
    """Every variable of the FMU (FMPy, ``relative_tolerance=fmu_rtol``) against acausal's IDAS
    (rtol 1e-10, atol 1e-12) on the same grid over :data:`STOP`, within `rtol` relative
    with an absolute floor of `rtol` times the variable's largest magnitude, and 1e-12 for
    a variable that is zero up to roundoff (as the slow oscillation test of
    ``tests/test_fmi.py``; its ``_compare_all`` has no such floor). Returns the FMU's result
    and the largest error as a fraction of the tolerance."""
    names = _computed_names(model)
    res = fmpy.simulate_fmu(str(fmu), stop_time=STOP, output_interval=0.01,
                            relative_tolerance=fmu_rtol, fmi_type=fmi_type, output=names,
                            start_values=params or {})
    ref = model.simulate(STOP, params=params or {}, output_interval=0.01, rtol=1e-10,
                         atol=1e-12)
    np.testing.assert_allclose(res["time"], ref.time, rtol=0, atol=1e-9)
    worst = 0.0
    for n in names:
        a, b = np.asarray(res[n]), np.asarray(ref[n])
        floor = max(rtol * float(np.max(np.abs(b))), 1e-12)
        np.testing.assert_allclose(a, b, rtol=rtol, atol=floor, err_msg=f"{fmi_type} {n}")
        worst = max(worst, float(np.max(np.abs(a - b) / (floor + rtol * np.abs(b)))))
    return res, worst


@pytest.fixture(scope="module")
def oscillation(tmp_path_factory):
    """The two-valve oscillation case with one cell per pipe, one FMU for ME and CS."""
    _examples_on_path()
    from oscillation_test_case import OscillationTestCase

    model = ac.compile(OscillationTestCase, {"n_cells": CELLS})
    fmu = export_fmu(model, tmp_path_factory.mktemp("osc") / "osc.fmu", kind="both")
    return model, fmu


@pytest.fixture(scope="module")
def plant(tmp_path_factory):
    """The control-design valve line (``Plant``, input flow ``rate.k``) as an ME FMU."""
    _examples_on_path()
    from control_design import Plant

    model = ac.compile(Plant, {"n_cells": PLANT_CELLS})
    fmu = export_fmu(model, tmp_path_factory.mktemp("plant") / "plant.fmu", kind="me")
    return model, fmu


def test_oscillation_case_fmu_validates(oscillation):
    assert validate_fmu(str(oscillation[1])) == []


@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_oscillation_case_round_trip_matches_acausal(oscillation, fmi_type):
    """Every output (the states) and every other variable of the model within 1e-4
    relative of acausal's IDAS over 1 s (:func:`_round_trip`), ten times tighter than the
    1e-3 of issue 17."""
    model, fmu = oscillation
    md = fmpy.read_model_description(str(fmu))
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert len(outputs) == model.problem.n_x > 0  # the states are the outputs
    assert outputs <= set(_computed_names(model))
    _, worst = _round_trip(model, fmu, fmi_type, 1e-4)
    print(f"{fmi_type}: worst {worst:.3g} of the tolerance")


def test_control_design_plant_fmu_validates(plant):
    assert validate_fmu(str(plant[1])) == []


def test_control_design_plant_model_exchange_matches_acausal(plant):
    """Every variable of the valve line within 1e-4 relative of acausal's IDAS over 1 s,
    with the input flow ``rate.k`` set to 0.02 g/s through FMI (a tunable parameter): the
    upper chamber fills, the piston moves (40 um), FMPy's CVODE at relative tolerance
    1e-10 (measured: 0.17 of the tolerance; at 1e-9, 111 times it on a second derivative of
    the linkage). With 0.2 g/s the LuGre bristle rate ``der(piston.z)``, a small difference
    of large terms through stick-slip, is off by 22 times the tolerance at 1e-10, and so is
    acausal's own CVODES against its IDAS (35 times): a limit of the integrators, not of
    the FMU."""
    model, fmu = plant
    params = {"rate.k": 2e-5}
    res, worst = _round_trip(model, fmu, "ModelExchange", 1e-4, params, fmu_rtol=1e-10)
    print(f"Plant ME: worst {worst:.3g} of the tolerance")
    s = np.asarray(res["valve.actuator.piston.s"])
    assert np.ptp(s) > 0  # the input moves the valve: the comparison is not of a rest state


def test_fmu_build_takes_the_flags_of_acausals_c_builds(tmp_path, monkeypatch):
    """The FMU's files are compiled with :mod:`acausal.solvers.c_build`'s flags: ``-O1`` for
    the wrapper and the functions evaluated while integrating, ``-O0`` for the long files
    the integrators do not evaluate (every one counts as long with
    ``SMALL_UNIT = 0``), and for the Co-Simulation Jacobians of a Model Exchange FMU (never
    called) whatever their length; ``$ACAUSAL_FMU_CFLAGS`` replaces the first. The FMU
    built from objects of both levels still gives the RC closed form."""
    import subprocess

    from acausal.library.demos import RC
    from acausal.solvers import c_build

    monkeypatch.setattr(c_build, "SMALL_UNIT", 0)
    for var in ("ACAUSAL_FMU_CFLAGS", "ACAUSAL_FMU_CFLAGS_DERIVATIVES"):
        monkeypatch.delenv(var, raising=False)
    commands: list[list[str]] = []
    run = subprocess.run

    def spy(cmd, *args, **kwargs):
        commands.append(list(cmd))
        return run(cmd, *args, **kwargs)

    monkeypatch.setattr(subprocess, "run", spy)
    model = ac.compile(RC)
    fmu = export_fmu(model, tmp_path / "rc.fmu", kind="both")
    # a compile is ``cc <flags> -c ... <source> -o <object>``
    flags = {Path(c[c.index("-o") - 1]).name: c[1] for c in commands if "-c" in c}
    # the initialization and the directional derivatives are not evaluated while
    # integrating; the CS Jacobians are, once per RODAS4 step
    cold = {"acfmu_init_res.c", "acfmu_init_jac.c", "acfmu_alg_fwd.c", "acfmu_out_fwd.c"}
    hot = {"fmu.c", "acfmu_cs.c", "acfmu_events.c", "acfmu_state.c", "acfmu_ev.c",
           "acfmu_alg.c", "acfmu_alg_z.c", "acfmu_ode.c", "acfmu_out.c", "acfmu_jac.c"}
    assert set(flags) == cold | hot
    assert {f: flags[f] for f in cold} == dict.fromkeys(cold, "-O0")
    assert {f: flags[f] for f in hot} == dict.fromkeys(hot, "-O1")
    res = fmpy.simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.05,
                            relative_tolerance=1e-9, output=["c.v"])
    # 2 V through 10 Ohm into 0.1 F from 0 V: tau = 1 s
    np.testing.assert_allclose(res["c.v"], 2.0 * (1 - np.exp(-res["time"])), rtol=1e-4,
                               atol=1e-7)
    # a Model Exchange FMU never calls the CS Jacobians (all zeros): -O0 however short;
    # every other file of the RC circuit is short and takes $ACAUSAL_FMU_CFLAGS
    commands.clear()
    monkeypatch.setattr(c_build, "SMALL_UNIT", 256_000)
    monkeypatch.setenv("ACAUSAL_FMU_CFLAGS", "-O2")
    export_fmu(model, tmp_path / "rc2.fmu", kind="me")
    flags = {Path(c[c.index("-o") - 1]).name: c[1] for c in commands if "-c" in c}
    assert flags.pop("acfmu_jac.c") == "-O0"
    assert set(flags.values()) == {"-O2"} and len(flags) == len(cold | hot) - 1
