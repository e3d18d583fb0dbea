"""Issue 7 case 5: aerodynamic-torque and flow-characteristic sensitivities (Figures 13–16).

The shape deviation of the paper's Section 5.5 (Figure 14) against its analytic values, the
valve's ``flow_shape`` knob in the compiled flow law, and the ``--quick`` form of
``examples/aero_flow_sweeps.py`` with the qualitative results it shows: the reference cycle,
a far-off torque scale that removes or greatly enlarges it, and the threshold of the flow
characteristic (the oscillation vanishes for small deviations in one direction).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from example_scripts import load

import acausal
from acausal import Model, connect
from acausal.components.srpv import GasReservoir, PrescribedAngle, Valve
from acausal.components.srpv.valve import FLOW_CHARACTERISTIC, TORQUE_COEFFICIENT, shape_deviation
from acausal.errors import ParameterError

# the sweeps start and stop process pools (the fixture is in conftest.py)
pytestmark = pytest.mark.usefixtures("_no_resource_warnings")


# ---------------------------------------------------------------------------------------------
# Figure 14: the shape deviation of the characteristics
# ---------------------------------------------------------------------------------------------


def test_shape_deviation_zeros_and_extremes():
    alpha = np.linspace(0.0, 90.0, 901)
    for s in (-0.2, 0.2, 0.5):
        dev = shape_deviation(alpha, s)
        assert isinstance(dev, np.ndarray) and dev.shape == alpha.shape
        # no deviation at 0, 30, 60 and 90°, extremes 1 ± s at 15, 45, 75°
        for a, expected in ((0.0, 1.0), (30.0, 1.0), (60.0, 1.0), (90.0, 1.0),
                            (15.0, 1.0 + s), (45.0, 1.0 - s), (75.0, 1.0 + s)):
            assert float(shape_deviation(a, s)) == pytest.approx(expected, abs=1e-12)
        assert np.max(np.abs(dev - 1.0)) == pytest.approx(abs(s), rel=1e-6)
        # sin(α·3π/90) changes sign exactly at 30° and 60°
        inner = (alpha > 0.0) & (alpha < 90.0) & ~np.isin(alpha, [30.0, 60.0])
        sign = np.sign((dev[inner] - 1.0) / s)
        a_in = alpha[inner]
        assert np.all(sign[a_in < 30.0] == 1) and np.all(sign[(a_in > 30) & (a_in < 60)] == -1)
        assert np.all(sign[a_in > 60.0] == 1)


def test_fig14_curves(tmp_path, capsys):
    mod = load("aero_flow_sweeps")
    assert mod.main(["--figures", "14", "--out", str(tmp_path)]) == 0
    res = mod.main.result
    assert res["df"] is None                               # Figure 14 needs no simulation
    c = res["curves"].set_index("alpha_deg")
    # the black reference curve is the vendor table (srpv-physics.md §1.2)
    for a, k in ((0.0, 0.0), (30.0, 0.022), (60.0, 0.087), (80.0, 0.215), (90.0, 0.0)):
        assert c.loc[a, "K_+0"] == pytest.approx(k, abs=1e-12)
    for a in (30.0, 60.0):                                 # the three curves cross here
        assert c.loc[a, "K_-0.2"] == pytest.approx(c.loc[a, "K_+0"], rel=1e-12)
        assert c.loc[a, "K_+0.2"] == pytest.approx(c.loc[a, "K_+0"], rel=1e-12)
    k15 = float(TORQUE_COEFFICIENT(15.0))
    assert c.loc[15.0, "K_+0.2"] == pytest.approx(1.2 * k15, rel=1e-12)
    assert c.loc[15.0, "K_-0.2"] == pytest.approx(0.8 * k15, rel=1e-12)
    assert c.loc[45.0, "K_+0.2"] == pytest.approx(0.8 * float(TORQUE_COEFFICIENT(45.0)),
                                                  rel=1e-12)
    assert c.loc[45.0, "f_-0.2"] == pytest.approx(1.2 * float(FLOW_CHARACTERISTIC(45.0)),
                                                  rel=1e-12)
    ratio = c["K_+0.2"][c["K_+0"] > 0] / c["K_+0"][c["K_+0"] > 0]
    assert ratio.max() == pytest.approx(1.2, rel=1e-6) and ratio.min() == pytest.approx(0.8,
                                                                                       rel=1e-6)
    for f in ("fig14_torque_shape.png", "fig14_curves.csv"):
        assert (tmp_path / f).stat().st_size > 0
    assert not (tmp_path / "aero_flow.csv").exists()
    assert "15°: +20 %" in capsys.readouterr().out


def test_vanishing_threshold_needs_quiet_points_all_the_way_out():
    pc = load("aero_flow_sweeps").pc
    values = [0.8, 0.9, 0.95, 0.98, 1.02, 1.05, 1.1]
    amps = [0.0, 0.005, 0.2, 0.0, 0.15, 0.001, 0.3]   # scattered: 0.98 quiet, 0.95 not
    quiet = pc.is_quiet(amps)
    assert pc.vanishing_threshold(values, quiet, 1.0, "below") == 0.9
    assert pc.vanishing_threshold(values, quiet, 1.0, "above") is None   # 1.1 oscillates
    assert pc.vanishing_threshold(values, [True] * 7, 1.0, "above") == 1.02
    nan = [0.0, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0]    # a failed point is not quiet
    assert pc.vanishing_threshold(values, pc.is_quiet(nan), 1.0, "below") == 0.8
    with pytest.raises(ValueError, match="'above' or 'below'"):
        pc.vanishing_threshold(values, quiet, 1.0, "left")


# ---------------------------------------------------------------------------------------------
# the valve's flow_shape knob
# ---------------------------------------------------------------------------------------------


class ChokedBench(Model):
    """The valve between 3 bar and 1 bar (choked: ṁ ∝ f(α)) at a prescribed angle."""

    a = GasReservoir(p0=3e5, T0=293.15)
    b = GasReservoir(p0=1e5, T0=293.15)
    valve = Valve()
    angle = PrescribedAngle(phi=math.radians(15.0))

    def equations(self):
        yield connect(self.a.port, self.valve.port_a)
        yield connect(self.valve.port_b, self.b.port)
        yield connect(self.angle.flange, self.valve.flange)


def test_valve_flow_shape_scales_the_choked_flow():
    m = acausal.compile(ChokedBench)

    def flow(**params: float) -> float:
        return float(m.simulate(0.01, params=params)["valve.m_flow"][-1])

    for deg, factor in ((15.0, 1.3), (30.0, 1.0), (45.0, 0.7), (60.0, 1.0), (75.0, 1.3)):
        phi = math.radians(deg)
        plain = flow(**{"angle.phi": phi})
        assert flow(**{"angle.phi": phi, "valve.flow_shape": 0.3}) == pytest.approx(
            factor * plain, rel=1e-10), deg
        # the scale multiplies on top of the shape; the torque does not see either
        both = m.simulate(0.01, params={"angle.phi": phi, "valve.flow_shape": 0.3,
                                        "valve.flow_scale": 0.5})
        assert float(both["valve.m_flow"][-1]) == pytest.approx(0.5 * factor * plain,
                                                                rel=1e-10)
        ref = m.simulate(0.01, params={"angle.phi": phi})
        assert float(both["valve.T_aero"][-1]) == pytest.approx(float(ref["valve.T_aero"][-1]),
                                                                rel=1e-12)
    with pytest.raises(ParameterError, match=r"valve\.flow_shape"):
        m.simulate(0.01, params={"valve.flow_shape": 1.5})


# ---------------------------------------------------------------------------------------------
# the --quick sweep (Figures 13, 15, 16)
# ---------------------------------------------------------------------------------------------


def test_aero_flow_sweeps_quick(tmp_path, capsys):
    mod = load("aero_flow_sweeps")
    assert mod.main(["--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    res = mod.main.result
    df = res["df"]
    assert (df["status"] == "ok").all(), df["error"].tolist()
    row = {(p, v if p != "reference" else None): r
           for (p, v), r in zip(zip(df["param"], df["value"]), df.to_dict("records"))}
    ref = row[("reference", None)]
    assert ref["rel_amplitude"] > 0.05 and ref["oscillating"] == 1.0
    assert 8.0 < ref["period"] < 14.0
    # Fig. 13: far-off torque scales change the cycle markedly: a quarter of the torque
    # gives a cycle twice as fast and more than twice as large, three times the torque one
    # several times larger
    quarter = row[("aero_scale", 0.25)]
    assert quarter["period"] < 0.7 * ref["period"]
    assert quarter["amplitude"] > 2.0 * ref["amplitude"]
    assert row[("aero_scale", 3.0)]["amplitude"] > 3.0 * ref["amplitude"]
    # Fig. 15: +20 % shape deviation (≈ +20 % torque at the design angles, Fig. 14) gives a
    # faster, larger cycle. (−20 % is not asserted: the system is multistable there, and
    # round-off-level changes of the generated code move it between the reference cycle
    # and a decaying one.)
    plus = row[("aero_shape", 0.2)]
    assert plus["amplitude"] > 2.0 * ref["amplitude"]
    assert plus["period"] < 0.7 * ref["period"]
    # Fig. 16: threshold effect of the flow characteristic: 5-10 % less flow area at the
    # design angles (scale, or shape: its factor is 1 + 0.98·flow_shape there) and the
    # oscillation is gone; 5 % more and it is still there
    for knob, low, high in (("flow_scale", 0.95, 1.05), ("flow_shape", -0.1, 0.05)):
        assert row[(knob, low)]["rel_amplitude"] < 0.01, knob
        assert row[(knob, low)]["oscillating"] == 0.0
        assert row[(knob, high)]["oscillating"] == 1.0, knob
        assert row[(knob, high)]["rel_amplitude"] > 0.05, knob
        assert res["thresholds"][(knob, "below")] == low
        assert res["thresholds"][(knob, "above")] is None
    for f in ("aero_flow.csv", "fig13_aero_scale.png", "fig14_torque_shape.png",
              "fig15_aero_shape.png", "fig16_flow.png"):
        assert (tmp_path / f).stat().st_size > 0
    out = capsys.readouterr().out
    assert "no oscillation below flow_scale = 0.95" in out
