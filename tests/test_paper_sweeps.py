"""The --quick forms of the paper's sweep scripts (Figures 9, 11 and 12) and their shapes.

Each test imports the script's ``main(argv)`` and runs it on the default local pool of two
workers (the metric and point functions are shipped by value, see examples/_paper_common.py).
"""

from __future__ import annotations

import math

import pytest
from example_scripts import load

# the sweeps start and stop process pools (the fixture is in conftest.py)
pytestmark = pytest.mark.usefixtures("_no_resource_warnings")


def test_friction_volume_sweep_quick(tmp_path, capsys):
    mod = load("friction_volume_sweep")
    assert mod.main(["--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    df = mod.main.result
    assert (df["status"] == "ok").all(), df["error"].tolist()
    amp = df["rel_amplitude"]
    assert amp.loc[(1.0, 1.0)] > 0.05                      # the reference cycle
    assert math.isfinite(df["period"].loc[(1.0, 1.0)])
    assert 8.0 < df["period"].loc[(1.0, 1.0)] < 14.0
    for low in [(0.5, 0.5), (0.5, 1.0), (1.0, 0.5)]:       # below either threshold: none
        assert amp.loc[low] < 0.01, (low, amp.loc[low])
        assert df["oscillating"].loc[low] == 0.0
    for f in ("friction_volume.csv", "amplitude.png", "period.png"):
        assert (tmp_path / f).stat().st_size > 0
    assert "friction threshold" in capsys.readouterr().out


def test_solver_sensitivity_quick(tmp_path, capsys):
    mod = load("solver_sensitivity")
    assert mod.main(["--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    df = mod.main.result["df"]
    imp = df[df["solver"].isin(["idas", "cvodes"])]
    assert (imp["status"] == "ok").all(), imp["error"].tolist()
    finest = imp[imp["rtol"] == imp["rtol"].min()].set_index("solver")["amplitude"]
    assert finest["idas"] > 0.05 * 2e5                     # the slips have begun
    assert finest["cvodes"] == pytest.approx(finest["idas"], rel=0.03)
    exp = df[df["solver"] == "RK45"].iloc[0]
    assert exp["status"] == "error"
    assert exp["error"].startswith("SolverError")           # acausal.errors.SolverError
    assert "max_wall_time" in exp["error"] or "failed" in exp["error"]
    for f in ("solver_sensitivity.csv", "amplitude_vs_tol.png", "frequency_vs_tol.png"):
        assert (tmp_path / f).stat().st_size > 0
    out = capsys.readouterr().out
    assert "required tolerance" in out and "explicit solvers" in out


def test_friction_sensitivity_quick(tmp_path, capsys):
    mod = load("friction_sensitivity")
    assert mod.main(["--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    res = mod.main.result
    df = res["df"]
    assert (df["status"] == "ok").all(), df["error"].tolist()
    ref = df[df["param"] == "reference"].iloc[0]
    assert ref["rel_amplitude"] > 0.05 and ref["oscillating"] == 1.0
    vs3 = df[(df["param"] == "vs") & (df["factor"] == 3.0)].iloc[0]
    assert vs3["rel_amplitude"] < 0.01                     # vanishes above a vs threshold
    assert res["thresholds"]["vs"] is not None and res["thresholds"]["vs"] <= 0.006 + 1e-12
    assert (tmp_path / "friction_sensitivity.png").stat().st_size > 0
    assert "no oscillation above vs" in capsys.readouterr().out
