"""Compiled models simulated against analytic solutions (issue 4's must-holds, end to end)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import acausal as ac
from acausal import Model, connect
from acausal.library.demos import RC
from acausal.library.demos import MassSpringDamper as MSD
from acausal.library.thermal import HeatCapacitor, ThermalConductor


class TwoMass(Model):
    a = HeatCapacitor(C=1.0, T={"start": 400.0, "fixed": True})
    b = HeatCapacitor(C=3.0, T={"start": 300.0, "fixed": True})
    g = ThermalConductor(G=0.5)

    def equations(self):
        connect(self.a.port, self.g.port_a)
        connect(self.g.port_b, self.b.port)
        return []


@pytest.mark.parametrize("solver", ["idas", "cvodes", "BDF"])
def test_rc_charging(solver):
    res = ac.compile(RC).simulate(3.0, solver=solver, rtol=1e-9, atol=1e-11)
    tau = 10.0 * 0.1
    expected = 2.0 * (1 - np.exp(-res.time / tau))
    assert np.max(np.abs(res["c.v"] - expected)) < 1e-6
    assert res["r.i"][0] == pytest.approx(0.2, rel=1e-6)  # eliminated variable by name


def test_mass_spring_damper():
    res = ac.compile(MSD).simulate(10.0, rtol=1e-10, atol=1e-12)
    wn, zeta = 2.0, 0.4 / (2 * 2.0)
    wd = wn * math.sqrt(1 - zeta ** 2)
    t = res.time
    x = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    assert np.max(np.abs(res["m.s"] - x)) < 1e-6


def test_thermal_two_mass_exchange():
    res = ac.compile(TwoMass).simulate(20.0, rtol=1e-10, atol=1e-10)
    Tm = (400 * 1 + 300 * 3) / 4
    k = 0.5 * (1 / 1 + 1 / 3)
    expected = Tm + (400 - Tm) * np.exp(-k * res.time)
    assert np.max(np.abs(res["a.T"] - expected)) < 1e-5
    assert np.allclose(res["a.T"] * 1 + res["b.T"] * 3, 1300.0, atol=1e-5)


def test_pendulum_period_and_constraint_drift():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "demo", Path(__file__).resolve().parents[1] / "examples/pendulum_demo.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    theta0 = 0.02
    m = ac.compile(mod.Pendulum, {"x": {"start": math.sin(theta0), "fixed": True},
                                  "y": {"start": -math.cos(theta0)}})
    assert m.statistics.states == 2
    T0 = 2 * math.pi * math.sqrt(1.0 / 9.81)
    res = m.simulate(10 * T0, rtol=1e-10, atol=1e-12, n_points=4001)
    x = res["x"]
    crossings = [res.time[i] - x[i] * (res.time[i + 1] - res.time[i]) / (x[i + 1] - x[i])
                 for i in range(len(x) - 1) if x[i] > 0 >= x[i + 1]]
    period = np.mean(np.diff(crossings))
    assert period == pytest.approx(T0 * (1 + theta0 ** 2 / 16), rel=1e-4)
    drift = np.max(np.abs(res["x"] ** 2 + res["y"] ** 2 - 1.0))
    assert drift < 1e-6


def test_all_solvers_agree_on_smooth_model():
    m = ac.compile(MSD)
    ref = m.simulate(3.0, solver="idas", rtol=1e-10, atol=1e-12, n_points=31)
    for solver in ["cvodes", "BDF", "Radau", "LSODA", "RK45", "DOP853"]:
        res = m.simulate(3.0, solver=solver, rtol=1e-8, atol=1e-10, n_points=31)
        assert np.max(np.abs(res["m.s"] - ref["m.s"])) < 1e-5, solver


def test_params_change_without_recompiling():
    m = ac.compile(RC)
    a = m.simulate(1.0, params={"r.R": 10.0})
    b = m.simulate(1.0, params={"r.R": 5.0})
    assert b["c.v"][-1] > a["c.v"][-1]
    # c.v(1) = V (1 - exp(-1 / (R C))), V = 2, C = 0.1
    assert a["c.v"][-1] == pytest.approx(2.0 * (1.0 - math.exp(-1.0)), rel=1e-5)
    assert b["c.v"][-1] == pytest.approx(2.0 * (1.0 - math.exp(-2.0)), rel=1e-5)
    with pytest.raises(ac.errors.ParameterError):
        m.simulate(1.0, params={"r.RR": 1.0})


def test_top_level_sweep_and_linearize_accept_a_compiled_model():
    class Osc(Model):
        u = ac.connectors.RealInput()
        x = ac.Variable(start=1.0, fixed=True)
        v = ac.Variable(start=0.0, fixed=True)

        def equations(self):
            yield ac.der(self.x) == self.v
            yield ac.der(self.v) == -4.0 * self.x - 0.4 * self.v + self.u.u

    m = ac.compile(Osc)
    ss = ac.linearize(m, inputs=["u.u"], outputs=["x"])
    assert np.allclose(ss.A, [[0, 1], [-4.0, -0.4]]) and np.allclose(ss.B, [[0], [1]])
    # no inputs: the autonomous system, poles those of s^2 + 0.4 s + 4
    free = ac.linearize(m, inputs=[], outputs=["x"])
    assert free.B.shape == (2, 0) and free.D.shape == (1, 0) and np.allclose(free.C, [[1, 0]])
    assert np.allclose(sorted(np.linalg.eigvals(free.A), key=np.imag),
                       sorted(np.roots([1.0, 0.4, 4.0]), key=np.imag), atol=1e-10)
    df = ac.sweep(m, {"u.u": [0.0, 1.0]}, _final_position, stop_time=1.0, executor="serial",
                  progress=False)
    assert len(df) == 2 and df["error"].isna().all()
    assert df["s_end"].iloc[1] > df["s_end"].iloc[0]
    # x'' + 0.4 x' + 4 x = u from x = 1, v = 0: the free response plus, for u = 1, the step
    a, wd = 0.2, math.sqrt(4.0 - 0.2 ** 2)
    free = math.exp(-a) * (math.cos(wd) + a / wd * math.sin(wd))
    assert df["s_end"].tolist() == pytest.approx([free, free + (1.0 - free) / 4.0], abs=1e-5)


def _final_position(res):
    return {"s_end": float(res["x"][-1])}
