"""The paper's dynamic interactions (Section 6): aero-torque transient and oscillatory heating.

``examples/aero_torque_transient.py`` (Figs. 17/18) and ``examples/oscillatory_heating.py``
(Fig. 19) in their ``--quick`` forms (5 cells per pipe), with the qualitative results of the
paper asserted, plus the design-point helpers of ``examples/_transient_common.py`` against
the closed-form force balance and against the simulated steady state.
"""

from __future__ import annotations

import contextlib
import io
import math

import numpy as np
import pandas as pd
import pytest
from example_scripts import load as _load


def load(name: str):
    return _load(name, reuse=True)


# --------------------------------------------------------------------------------------------
# design point and equilibrium (no simulation)
# --------------------------------------------------------------------------------------------


def test_design_point_closes_the_force_balance():
    tc = load("_transient_common")
    d = tc.design_point()
    # the outlet law at 2 bar and 293.15 K: rho A u_nom sqrt(2)
    rho = 2e5 / (287.0 * 293.15)
    assert d.m_flow == pytest.approx(rho * math.pi * 0.05**2 * 10.0 * math.sqrt(2.0), rel=1e-3)
    assert 15.0 < d.alpha_deg < 25.0
    # hotter gas is lighter: less mass flow, the valve closes a little
    hot = tc.design_point(T_in=500.0)
    assert hot.m_flow < d.m_flow and hot.alpha_deg < d.alpha_deg
    # the same set pressure regulates back to the same target with torque ...
    assert tc.equilibrium(d.p_set, 1.0).p_target == pytest.approx(2e5, abs=1.0)
    # ... and, without torque, to the closed-form balance p_l A_l = p_u A_u + p_amb A_rod
    a_l, a_rod = math.pi * 0.07**2 / 4.0, math.pi * 0.02**2 / 4.0
    expected = (d.p_set * (a_l - a_rod) + 1e5 * a_rod) / a_l
    assert tc.equilibrium(d.p_set, 0.0).p_target == pytest.approx(expected, abs=1.0)
    assert expected > 2.2e5                                  # the missing closing torque


def test_inlet_pressure_is_the_waveform():
    tc = load("_transient_common")
    par = {"source.p0": 4e5, "source.p_amp": 1e5, "source.f_start": 2.0, "source.f_end": 2.0,
           "source.t_sweep": 1.0, "source.t_on": 1.0}
    t = np.array([0.0, 0.5, 1.0, 1.125, 1.25, 1.375])
    np.testing.assert_allclose(tc.inlet_pressure(t, par),
                               [4e5, 4e5, 4e5, 5e5, 4e5, 3e5], atol=1e-6)


def test_window_stats_of_a_ramp():
    tc = load("_transient_common")
    t = np.linspace(0.0, 10.0, 1001)
    s = tc.window_stats(t, 2.0 * t, (2.0, 6.0))
    assert s["mean"] == pytest.approx(8.0) and s["min"] == pytest.approx(4.0)
    assert s["max"] == pytest.approx(12.0)


def test_cycle_mean_removes_the_oscillation():
    mod = load("oscillatory_heating")
    t = np.arange(0.0, 10.0 + 1e-9, 0.05)
    m = mod.cycle_mean(t, 3.0 + 0.1 * t + np.sin(2.0 * np.pi * 0.5 * t), 2.0)
    inner = ~np.isnan(m)
    assert np.isnan(m[:20]).all() and inner.sum() == t.size - 39
    # a whole period averages the sine away and leaves the ramp (shifted by half a step)
    np.testing.assert_allclose(m[inner], 3.0 + 0.1 * (t[inner] - 0.025), atol=1e-12)


# --------------------------------------------------------------------------------------------
# Figures 17/18
# --------------------------------------------------------------------------------------------


def test_aero_torque_transient_quick(tmp_path, capsys):
    mod = load("aero_torque_transient")
    assert mod.main(["--quick", "--out", str(tmp_path)]) == 0
    stats = mod.main.result["stats"]
    w, wo = stats["with torque"]["10-15"], stats["without torque"]["10-15"]
    # the paper: the opening is smaller with aerodynamic torque, most visibly in 10-15 s
    assert w["mean"] < wo["mean"] - 0.5
    assert w["min"] < wo["min"] - 3.0
    # there, the torque keeps the disc swinging while the valve without it sticks
    assert w["max"] - w["min"] > 5.0
    assert wo["max"] - wo["min"] < 0.5 * (w["max"] - w["min"])
    # the mean opening is smaller with torque in every window (the closing torque)
    for key in stats["with torque"]:
        assert stats["with torque"][key]["mean"] < stats["without torque"][key]["mean"], key
    df = pd.read_csv(tmp_path / "aero_torque_transient.csv")
    assert {"time", "p_inlet", "alpha_deg_aero1", "alpha_deg_aero0", "p_up_aero1",
            "p_down_aero0"} <= set(df.columns)
    assert df["p_inlet"].min() == pytest.approx(3e5, rel=1e-3)
    assert df["p_inlet"].max() == pytest.approx(5e5, rel=1e-3)
    for f in ("valve_angle.png", "pressures.png", "inlet_pressure.png", "metrics.json"):
        assert (tmp_path / f).stat().st_size > 0
    assert "RESULT: the valve opening is smaller" in capsys.readouterr().out


# --------------------------------------------------------------------------------------------
# Figure 19
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def heating(tmp_path_factory):
    """The quick form of oscillatory_heating.py, run once: (module, result, output, stdout)."""
    mod = load("oscillatory_heating")
    out = tmp_path_factory.mktemp("oscillatory_heating")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = mod.main(["--quick", "--out", str(out)])
    assert code == 0, buf.getvalue()
    return mod, mod.main.result, out, buf.getvalue()


def test_oscillatory_heating_quick(heating):
    mod, result, tmp_path, stdout = heating
    rep = result["analysis"]
    design = result["design"]
    temps = rep["temperatures"]
    # at rest, the chamber gas sits at the environment temperature
    for k in mod.CHAMBERS:
        assert temps[k]["before"]["mean"] == pytest.approx(370.0, abs=0.5)
        assert temps[k]["rise"] > 5.0, (k, temps[k])
    # the solids follow slowly (1000 J/K, 250 J/K) but in the same direction
    for k in ("piston", "cylinder wall"):
        assert 0.0 < temps[k]["rise"] < temps["upper chamber gas"]["rise"]
    # the valve rests at the design angle, then swings
    assert rep["alpha_before"]["mean"] == pytest.approx(design.alpha_deg, abs=0.2)
    assert rep["alpha_after"]["max"] - rep["alpha_after"]["min"] > 10.0
    df = pd.read_csv(tmp_path / "oscillatory_heating.csv")
    before = df[(df["time"] > 10.0) & (df["time"] < 20.0)]
    # the simulated steady state is the hand-computed design point (pipe friction ~1 kPa)
    assert before["p_down"].mean() == pytest.approx(2e5, rel=0.01)
    assert before["p_inlet"].eq(4e5).all()
    for f in ("gas_temperatures.png", "solid_temperatures.png", "valve_and_inlet.png"):
        assert (tmp_path / f).stat().st_size > 0
    assert "RESULT: the chamber air temperatures rise" in stdout


def test_heating_comes_from_the_hot_gas(heating):
    """Same run with the inlet air at the environment temperature: the valve swings alike,
    but the chambers warm far less (only throttling and compression, the upper chamber even
    cools by venting), so the rise of the quick form is the exchange of hot gas."""
    mod, result, _, _ = heating
    hot = result["analysis"]
    cold = mod.analyse(mod.run(cells=5, t_on=20.0, stop=60.0, T_in=370.0)["result"], 20.0)
    assert cold["alpha_after"]["max"] - cold["alpha_after"]["min"] > 10.0
    for k in mod.CHAMBERS:
        assert hot["temperatures"][k]["rise"] > cold["temperatures"][k]["rise"] + 5.0, k
