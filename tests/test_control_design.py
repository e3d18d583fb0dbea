"""The control-design workflow (paper Section 4, Figure 10): examples/control_design.py.

The ``--quick`` run is checked against the qualitative results of the workflow (the model
reduction itself is python-control's ``balred``). The step-response metric and the other
linear-model helpers the workflow uses are tested in ``test_lti.py``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import control_design as cd  # noqa: E402


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("control_design")
    assert cd.main(["--quick", "--out", str(out)]) == 0
    return out, json.loads((out / "metrics.json").read_text())


def test_quick_run_writes_its_files(quick):
    out, _ = quick
    for name in ("control_design.csv", "metrics.json", "reduction.png", "step_frictionless.png",
                 "friction_estimate.png", "compensation.png"):
        assert (out / name).stat().st_size > 0, name
    df = pd.read_csv(out / "control_design.csv")
    assert set(df["run"]) == {"step_frictionless", "uncompensated", "compensated"}
    assert {"time", "p", "s", "m_flow", "F_fric", "F_est"} <= set(df.columns)


def test_linear_model_is_stable_with_the_right_gain_signs(quick):
    _, rep = quick
    red = rep["reduction"]
    # without friction the bristle state is dropped; what remains is stable apart from the
    # one integrator of the upper-chamber mass
    assert red["dropped_states"] == ["valve.actuator.piston.z"]
    assert red["marginal_order"] == 1
    assert red["poles_full_max_real"] < 1e-6
    assert all(re < 1e-6 for re, _ in red["reduced_poles"])
    # more gas into the upper chamber pushes the piston down (s falls), which opens the
    # valve, so the downstream pressure rises
    assert red["integrator_gain"][0] > 0 and red["integrator_gain"][1] < 0
    # a low-order model that fits where the controller acts
    assert red["reduced_order"] <= 8 < red["full_order"]
    assert max(red["band_error"]) < 0.1


def test_lqg_tracks_a_step_on_the_frictionless_detailed_model(quick):
    _, rep = quick
    lqg = rep["lqg"]
    assert lqg["closed_loop_max_real_full"] < 0
    step = rep["frictionless_step"]
    assert abs(step["final_error_pct"]) < 1.0
    assert step["overshoot_pct"] < 10.0
    assert 0.0 < step["settling_time"] < 6.0
    # the nonlinear model settles like the linear design predicts (within 30 %)
    assert step["settling_time"] == pytest.approx(lqg["linear_step_full"]["settling_time"],
                                                  rel=0.3)


def test_friction_estimate_follows_the_model_friction(quick):
    _, rep = quick
    est = rep["estimator"]
    assert est["true_peak_to_peak"] > 40.0        # a stick-slip cycle around ±Fs
    assert est["correlation"] > 0.98
    assert est["rms_error"] < 0.05 * est["true_peak_to_peak"]


def test_compensation_removes_the_limit_cycle(quick):
    _, rep = quick
    lc = rep["limit_cycle"]
    unc, comp = lc["uncompensated"], lc["compensated"]
    # with friction the LQG loop hunts around the new set point (stick-slip limit cycle) ...
    assert unc["oscillates"] and unc["p_peak_to_peak"] > 500.0
    assert unc["s_peak_to_peak_mm"] > 0.3 and 0.3 < unc["period"] < 3.0
    # ... and with the friction compensator it settles there: the amplitude is a small
    # fraction of the uncompensated one, with no pressure offset
    assert not comp["oscillates"]
    assert lc["ratio_p"] < 0.2 and lc["ratio_s"] < 0.1
    assert abs(comp["p_mean_error"]) < 0.01 * rep["frictionless_step"]["step_Pa"] + 100.0
