"""Input time series driving hybrid models (acausal/solvers/simulation/inputs.py, events.py).

Every run is compared with a closed form computed here from the data alone: the times where
a piecewise linear or held series crosses a relay's thresholds (state events, or events at
the data times for held data), the integral of the relay output, the sampled values of a
ramp seen by a ``sample()`` clock, the impact of a ball whose gravity steps, and the root of
a cubic algebraic equation on each held piece. IDA and CVODE run on the native segments
(checked), scipy's BDF on ``solve_ivp``.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import acausal as ac
from acausal import Model, Variable, der
from acausal.connectors import RealInput
from acausal.errors import DetachedModelError
from acausal.lang import Discrete, sample, when
from acausal.solvers import simulate
from acausal.solvers.simulation import native
from tests.test_inputs import Ball  # a bouncing ball whose gravity is reduced by u

SOLVERS = ["idas", "cvodes", "BDF"]
HI, LO = 0.5, 0.2  # the relay's thresholds


class Relay(Model):
    """Relay with hysteresis on the input: on when u rises above HI, off when it falls
    below LO; x integrates the output."""

    u = RealInput()
    on = Discrete(start=0.0)
    x = Variable(start=0.0, fixed=True)

    def equations(self):
        yield when(self.u.u > HI, self.on == 1.0).elsewhen(self.u.u < LO, self.on == 0.0)
        yield der(self.x) == self.on


class CubicRelay(Model):
    """An algebraic variable w (w^3 + w = u) and a relay on it: on while w > HI."""

    u = RealInput()
    on = Discrete(start=0.0)
    w = Variable(start=0.0)
    x = Variable(start=0.0, fixed=True)

    def equations(self):
        yield self.w ** 3 + self.w == self.u.u
        yield when(self.w > HI, self.on == 1.0).elsewhen(self.w < HI, self.on == 0.0)
        yield der(self.x) == self.w + self.on


class Sampled(Model):
    """A sampled controller reading the input every 0.1 s; x integrates the held sample."""

    u = RealInput()
    uk = Discrete(start=0.0)
    x = Variable(start=0.0, fixed=True)

    def equations(self):
        yield when(sample(0.0, 0.1), self.uk == self.u.u)
        yield der(self.x) == self.uk


# data off the output grid (0.1 s), one time on it (2.4), ending before the stop time
TD = np.array([0.0, 0.37, 0.81, 1.3, 1.72, 2.4, 2.95, 3.6])
VD = np.array([0.1, 0.9, 0.35, 0.05, 0.7, 0.6, 0.1, 0.8])
STOP = 4.0


@pytest.fixture(scope="module")
def relay():
    return ac.compile(Relay).problem


def _native_used(res, solver: str) -> None:
    """IDA and CVODE ran on the native segments (their counters reach the statistics)."""
    if solver in ("idas", "cvodes") and native.native_available() is None:
        assert "linear_solver_setups" in res.stats


def linear_crossings(td, vd, level):
    """(time, +1 up / -1 down) where the piecewise linear series crosses `level`."""
    out = []
    for k in range(len(td) - 1):
        a, b = vd[k] - level, vd[k + 1] - level
        if a * b < 0:
            out.append((td[k] + (td[k + 1] - td[k]) * (-a) / (b - a), 1 if b > 0 else -1))
    return out


def hold_flips(td, vd, level, above):
    """The data times where the held relation (u > level if `above`, else u < level)
    changes value, with +1 where it becomes true."""
    rel = (vd > level) if above else (vd < level)
    return [(td[k], 1 if rel[k] else -1) for k in range(1, len(td)) if rel[k] != rel[k - 1]]


def relay_switches(hi_edges, lo_edges):
    """Switch times of the relay: on at the rising edges of u > HI, off at those of u < LO."""
    sw = [(t, 1.0) for t, d in hi_edges if d > 0] + [(t, 0.0) for t, d in lo_edges if d > 0]
    return sorted(sw)


def integral_of(switches, t, start=0.0):
    """x(t) = the integral of the relay output from 0 (value `start`) over the switches."""
    out = []
    for ti in np.atleast_1d(t):
        x, level, last = 0.0, start, 0.0
        for ts, val in switches:
            if ts >= ti:
                break
            x += level * (ts - last)
            level, last = val, ts
        out.append(x + level * (ti - last))
    return np.array(out)


# -------------------------------------------------------------------------- relay
@pytest.mark.parametrize("solver", SOLVERS)
def test_relay_on_linear_data_switches_at_the_interpolated_crossings(relay, solver):
    # u < LO from the start (that relation starts true: no edge at t = 0)
    hi = [(t, d) for t, d in linear_crossings(TD, VD, HI)]
    lo = [(t, -d) for t, d in linear_crossings(TD, VD, LO)]  # u < LO becomes true falling
    res = simulate(relay, STOP, solver, inputs={"u.u": (TD, VD)}, n_points=41)
    _native_used(res, solver)
    # every relation flip is a state event, at the crossing computed from the data
    state = [e.time for e in res.events if e.kind == "state"]
    np.testing.assert_allclose(state, sorted(t for t, _ in hi + lo), atol=1e-9)
    # the data times are restarts, not events: the event list holds no data time
    assert [e.kind for e in res.events] == ["initial"] + ["state"] * len(state)
    assert res.stats["input_restarts"] == len(TD) - 1
    sw = relay_switches(hi, lo)
    on_events = [e.time for e in res.events if "on" in e.changes]
    np.testing.assert_allclose(on_events, [t for t, _ in sw], atol=1e-9)
    grid = np.unique(res.time)
    np.testing.assert_allclose(res.final("x"), integral_of(sw, STOP)[0], atol=1e-7)
    rows = np.searchsorted(res.time, grid, side="right") - 1  # the last row at each time
    np.testing.assert_allclose(res["x"][rows], integral_of(sw, grid), atol=1e-7)
    assert np.count_nonzero(np.abs(res.time - 2.4) < 1e-12) == 1  # on the grid: one row


@pytest.mark.parametrize("solver", SOLVERS)
def test_relay_on_held_data_switches_at_the_data_times(relay, solver):
    hi, lo = hold_flips(TD, VD, HI, True), hold_flips(TD, VD, LO, False)
    res = simulate(relay, STOP, solver, inputs={"u.u": (TD, VD)},
                   input_interpolation="hold", n_points=41)
    _native_used(res, solver)
    # a data time where a relation flips is a time event named after the input; the
    # others (2.4: 0.7 -> 0.6) are plain restarts
    flips = sorted({t for t, _ in hi + lo})
    ev = [e for e in res.events if e.kind != "initial"]
    assert [e.time for e in ev] == pytest.approx(flips, abs=1e-12)
    assert all(e.kind == "time" and e.name == "input data (u.u)" for e in ev)
    assert 2.4 not in [e.time for e in ev]
    assert res.stats["state_events"] == 0 and res.stats["input_restarts"] == len(TD) - 1
    sw = relay_switches(hi, lo)
    grid = np.unique(res.time)
    rows = np.searchsorted(res.time, grid, side="right") - 1
    np.testing.assert_allclose(res["x"][rows], integral_of(sw, grid), atol=1e-8)
    # at an event: the left limit holds the previous sample, the right limit the new one
    for k, t in enumerate(TD[1:], start=1):
        at = np.flatnonzero(np.abs(res.time - t) <= 1e-12)
        if t in flips:
            assert len(at) == 2
            assert res["u.u"][at].tolist() == [VD[k - 1], VD[k]]


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_threshold_reached_exactly_at_a_data_time_fires_once(relay, solver):
    # u: 0.3 -> 0.5 on [0, 1], 0.5 -> 1 on [1, 2]: u > HI becomes true just after t = 1
    res = simulate(relay, 2.0, solver, inputs={"u.u": ([0.0, 1.0, 2.0], [0.3, 0.5, 1.0])})
    on = [e for e in res.events if "on" in e.changes]
    assert len(on) == 1 and on[0].time == pytest.approx(1.0, abs=1e-12)
    assert res.final("x") == pytest.approx(1.0, abs=1e-12)
    held = simulate(relay, 2.0, solver, inputs={"u.u": ([0.0, 1.0, 2.0], [0.3, 0.5, 1.0])},
                    input_interpolation="hold")  # 0.5 is not above HI; 1.0 only at stop
    assert [e.kind for e in held.events] == ["initial"] and held.final("x") == 0.0


def test_a_relation_on_a_constant_input_is_a_crossing_that_never_fires(relay):
    # with params= the input is a constant: its relations start at their literal values
    # and never change (a when clause acts on a rising edge only)
    assert ac.compile(Relay).statistics.zero_crossings == 2
    res = simulate(relay, 1.0, params={"u.u": 0.7})
    assert [e.kind for e in res.events] == ["initial"] and res.final("x") == 0.0


# -------------------------------------------------------------------------- algebraic
def _cubic_root(v: float) -> float:
    """The real root of w^3 + w = v (Cardano)."""
    q = np.sqrt(v * v / 4 + 1 / 27)
    return float(np.cbrt(v / 2 + q) + np.cbrt(v / 2 - q))


@pytest.mark.parametrize("solver", SOLVERS)
def test_algebraic_variables_and_relations_follow_the_held_input(solver):
    P = ac.compile(CubicRelay).problem
    td, vd = np.array([0.0, 0.45, 1.15, 1.6]), np.array([0.3, 1.2, 0.4, 2.0])
    res = simulate(P, 2.0, solver, inputs={"u.u": (td, vd)}, input_interpolation="hold",
                   n_points=21, rtol=1e-9, atol=1e-11)
    _native_used(res, solver)
    w = np.array([_cubic_root(v) for v in vd])
    # on while w > HI: w(0.3) < HI, w(1.2) > HI, w(0.4) < HI, w(2.0) = 1 > HI
    assert [e.time for e in res.events if "on" in e.changes] == pytest.approx(
        [0.45, 1.15, 1.6], abs=1e-12)
    k = np.clip(np.searchsorted(td, res.time, side="right") - 1, 0, len(td) - 1)
    right = np.r_[res.time[1:] != res.time[:-1], True]  # drop the left limits
    np.testing.assert_allclose(res["w"][right], w[k][right], atol=1e-8)
    for j, t in enumerate(td[1:], start=1):  # both limits of w at each data time
        at = np.flatnonzero(np.abs(res.time - t) <= 1e-12)
        np.testing.assert_allclose(res["w"][at], [w[j - 1], w[j]], atol=1e-8)
    on = (w > HI).astype(float)
    xs = np.concatenate([[0.0], np.cumsum((w + on)[:-1] * np.diff(td))])
    np.testing.assert_allclose(res.final("x"), xs[-1] + (w[-1] + on[-1]) * (2.0 - td[-1]),
                               atol=1e-7)


# -------------------------------------------------------------------------- sample()
@pytest.mark.parametrize("interpolation", ["hold", "linear"])
@pytest.mark.parametrize("solver", SOLVERS)
def test_sampled_controller_reads_the_series_at_its_clock(solver, interpolation):
    P = ac.compile(Sampled).problem
    # 0.3 is a sample instant (as 3 * 0.1 within rounding) and a data time at once: the
    # sample reads the new piece there (the value from the right)
    td, vd = np.array([0.0, 0.3, 0.55, 1.0]), np.array([1.0, 2.0, -1.0, 3.0])
    res = simulate(P, 1.0, solver, inputs={"u.u": (td, vd)},
                   input_interpolation=interpolation, n_points=11)
    _native_used(res, solver)
    clock = 0.1 * np.arange(10)
    if interpolation == "hold":
        uk = vd[np.searchsorted(td, clock + 1e-12, side="right") - 1]
    else:
        uk = np.interp(clock, td, vd)
    got = {round(e.time, 9): e.changes.get("uk", (None, None))[1] for e in res.events}
    seen = [uk[0]]
    for t in clock[1:]:
        new = got.get(round(t, 9))
        seen.append(seen[-1] if new is None else new)
    np.testing.assert_allclose(seen, uk, atol=1e-12)
    np.testing.assert_allclose(res.final("x"), 0.1 * uk.sum(), atol=1e-9)
    assert res.stats["input_restarts"] == 2  # 0.3 (with the sample) and 0.55
    assert res.stats["time_events"] == 10  # the clock (0.1 .. 1.0) only: not 0.55


# -------------------------------------------------------------------------- ball
@pytest.mark.parametrize("solver", SOLVERS)
def test_ball_with_a_gravity_step_lands_at_the_closed_form_time(solver):
    P = ac.compile(Ball).problem
    res = simulate(P, 0.8, solver, inputs={"u.u": ([0.0, 0.2], [0.0, 4.81])},
                   input_interpolation="hold", rtol=1e-10, atol=1e-12)
    _native_used(res, solver)
    h1, v1 = 1.0 - 9.81 * 0.2 ** 2 / 2, -9.81 * 0.2  # free fall until the step
    s = (v1 + np.sqrt(v1 ** 2 + 2 * 5.0 * h1)) / 5.0  # then gravity 5: h1 + v1 s - 2.5 s^2
    impact = [e for e in res.events if "v" in e.changes]
    assert len(impact) == 1
    assert impact[0].time == pytest.approx(0.2 + s, abs=1e-8)
    before, after = impact[0].changes["v"]
    assert before == pytest.approx(v1 - 5.0 * s, rel=1e-7)
    assert after == pytest.approx(-0.8 * before, rel=1e-12)
    # the step at 0.2 is a restart (no relation depends on u), not an event
    assert all(abs(e.time - 0.2) > 1e-9 for e in res.events)


# -------------------------------------------------------------------------- statistics
def test_for_component_on_a_loaded_model_says_to_recompile():
    m = ac.compile(Relay)
    clone = pickle.loads(pickle.dumps(m))
    with pytest.raises(DetachedModelError, match=r"statistics\.for_component\(''\) needs "
                                                 r"the structural analysis.*acausal\.compile"):
        clone.statistics.for_component("")
    assert m.statistics.for_component("").states == 1  # the compiled model still has it
