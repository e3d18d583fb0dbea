"""Run-time checks of ``min``/``max`` (acausal.solvers.bounds) and the tolerance options.

Every expected time and value is a closed form of the model (a tank emptied at a constant
rate crosses ``p = 0`` at ``p0/k``; ``y**3 + y = t`` reaches ``y = 1`` at ``t = 2``), or a
number the test sets itself; nothing is recorded from a previous run.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.cli import main
from acausal.errors import (
    BoundsError,
    BoundsWarning,
    InitialBoundsError,
    InitializationError,
    OptionError,
    SolverError,
)
from acausal.lang import pre, reinit, when
from acausal.lang.declarations import Variable as DeclaredVariable
from acausal.library.demos import Pendulum
from acausal.math import sqrt
from acausal.solvers import simulate
from acausal.solvers.bounds import SAFETY, _first_violations, truncate

P0, K = 2e5, 3e4  # start pressure [Pa], emptying rate [Pa/s]
T_CROSS = P0 / K  # closed form: p(t) = P0 - K t = 0


class Vessel(Model):
    """A tank emptied at a constant rate (the issue's tank without the orifice law)."""

    k = Parameter(K, unit="Pa/s")
    p = Variable(start=P0, fixed=True, min=0.0, unit="Pa", nominal=1e5)

    def equations(self):
        yield der(self.p) == -self.k


class Plant(Model):
    tank = Vessel()

    def equations(self):
        return []


class Loop(Model):
    """A torn algebraic variable, an alias and an explicitly solved variable with bounds."""

    x = Variable(start=0.0, fixed=True)
    y = Variable(start=0.5, max=1.0)  # y**3 + y = x = t: y = 1 at t = 2
    a = Variable(min=-1.5)  # a = -t: -1.5 at t = 1.5
    v = Variable(max=4.0)  # v = 2t + 1: 4 at t = 1.5

    def equations(self):
        yield der(self.x) == 1.0
        yield self.y**3 + self.y == self.x
        yield self.a == -self.x
        yield self.v == 2 * self.x + 1


@pytest.fixture(scope="module")
def plant():
    return ac.compile(Plant)


@pytest.fixture(scope="module")
def loop():
    return ac.compile(Loop)


# -- the tank of the issue -------------------------------------------------------------------
@pytest.mark.parametrize("solver", ["idas", "cvodes", "BDF", "RK45"])
def test_tank_below_min_stops_at_the_crossing(plant, solver):
    dt = 0.1
    with pytest.raises(BoundsError) as info:
        plant.simulate(10.0, solver=solver, output_interval=dt)
    err = info.value
    assert isinstance(err, SolverError)
    assert err.variable == "tank.p" and err.side == "min" and err.bound == 0.0
    assert T_CROSS < err.time <= T_CROSS + dt + 1e-12  # the first output point past it
    assert err.value == pytest.approx(P0 - K * err.time, rel=1e-6)
    assert err.variables == ["tank.p"] and err.solver == solver
    for words in ("tank.p", "min = 0", "Pa", f"t = {err.time:.6g}"):
        assert words in str(err), str(err)
    partial = err.partial_result
    assert partial.time[-1] < T_CROSS and partial.time[-1] == pytest.approx(err.time - dt)
    assert len(partial) == int(round(err.time / dt))
    np.testing.assert_allclose(partial["tank.p"], P0 - K * partial.time, rtol=1e-6, atol=1e-3)
    assert np.all(partial["tank.p"] >= 0)
    assert partial.status == "failed" and "tank.p" in partial.message


def test_warn_returns_the_full_result(plant):
    with pytest.warns(BoundsWarning, match=r"tank\.p = .* below its min = 0 at t = 6\.7"):
        res = plant.simulate(10.0, output_interval=0.1, bounds="warn")
    assert res.time[-1] == 10.0 and res.status == "success"
    assert res.final("tank.p") == pytest.approx(P0 - K * 10.0, rel=1e-6)


def test_off_checks_nothing(plant):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = plant.simulate(10.0, output_interval=0.1, bounds="off")
    assert res.final("tank.p") == pytest.approx(P0 - K * 10.0, rel=1e-6)


def test_within_bounds_is_untouched(plant):
    res = plant.simulate(6.0, n_points=61)  # p(6) = 2e4 > 0
    assert res.status == "success" and res.final("tank.p") == pytest.approx(P0 - 6 * K)


# -- start values and the initial point ----------------------------------------------------
def test_fixed_start_value_outside_bounds():
    m = ac.compile(Plant, {"tank.p": -1e5})  # the issue: min=0 started at -1e5 Pa
    with pytest.raises(InitialBoundsError) as info:
        m.simulate(1.0)
    err = info.value
    assert isinstance(err, InitializationError)
    assert (err.variable, err.value, err.bound, err.side, err.kind) == (
        "tank.p", -1e5, 0.0, "min", "fixed start value")
    assert err.variables == ["tank.p"]
    for words in ("tank.p", "-100000", "Pa", "min = 0"):
        assert words in str(err), str(err)


class Guess(Model):
    x = Variable(start=0.0, fixed=True)
    y = Variable(start=3.0, max=2.0)  # a guess outside its own bound

    def equations(self):
        yield der(self.x) == 1.0
        yield self.y**3 + self.y == self.x


class BadInitial(Model):
    x = Variable(start=1.0, fixed=True)
    y = Variable(min=0.0)  # y = x - 5 = -4 at the start

    def equations(self):
        yield der(self.x) == 1.0
        yield self.y == self.x - 5


def test_guess_outside_bounds():
    with pytest.raises(InitialBoundsError, match=r"start value of y is 3, outside its max = 2"
                       ) as info:
        ac.compile(Guess).simulate(1.0)
    assert info.value.kind == "start value" and info.value.time is None


def test_initial_value_outside_bounds():
    with pytest.raises(InitialBoundsError, match=r"initialization gives y = -4 below its "
                       r"min = 0 at t = 0\.5") as info:
        ac.compile(BadInitial).simulate(2.0, start_time=0.5)
    err = info.value
    assert (err.variable, err.value, err.kind, err.time) == ("y", -4.0, "initial value", 0.5)


# -- bounds on algebraic, alias and solved variables ----------------------------------------
@pytest.mark.parametrize("solver", ["idas", "cvodes", "Radau"])
def test_bound_on_algebraic_alias_and_solved_variables(loop, solver):
    assert loop.problem.z_names == ["y"]  # the torn algebraic variable
    with pytest.raises(BoundsError) as info:
        loop.simulate(3.0, solver=solver, output_interval=0.1)
    err = info.value
    # a = -t and v = 2t + 1 reach their bounds at t = 1.5 exactly (a row: within tolerance)
    assert err.variable == "a" and err.time == pytest.approx(1.6)
    assert err.value == pytest.approx(-1.6, rel=1e-6)
    found = {v.variable: v for v in err.violations}
    assert set(found) == {"a", "v", "y"}
    assert found["v"].time == pytest.approx(1.6) and found["v"].side == "max"
    assert found["v"].value == pytest.approx(4.2, rel=1e-6)
    assert found["y"].time == pytest.approx(2.1)  # y = 1 at t = 2 exactly, past it after
    assert found["y"].value == pytest.approx(np.roots([1, 0, 1, -2.1]).real.max(), rel=1e-5)
    assert err.partial_result.time[-1] == pytest.approx(1.5)


# -- hybrid runs -----------------------------------------------------------------------------
class Jump(Model):
    """``der(x) = 1``; at ``x = 1`` a reinit puts x at 5, above its max: the right limit of
    the event is the first row past the bound."""

    x = Variable(start=0.0, fixed=True, max=2.0)

    def equations(self):
        yield der(self.x) == 1.0
        yield when(self.x > 1.0, reinit(self.x, 5.0))


class Ball(Model):
    """The bouncing ball: h reaches 0 at each bounce (the event rows), never below."""

    h = Variable(start=1.0, fixed=True, min=0.0)
    v = Variable(start=0.0, fixed=True)

    def equations(self):
        yield der(self.h) == self.v
        yield der(self.v) == -9.81
        yield when(self.h < 0, reinit(self.v, -0.8 * pre(self.v)))


@pytest.mark.parametrize("solver", ["idas", "cvodes", "BDF"])
def test_hybrid_reinit_out_of_bounds(solver):
    with pytest.raises(BoundsError) as info:
        ac.compile(Jump).simulate(3.0, solver=solver, output_interval=0.25)
    err = info.value
    assert err.variable == "x" and err.value == 5.0 and err.side == "max"
    assert err.time == pytest.approx(1.0, abs=1e-6)  # the event time, right limit
    partial = err.partial_result
    assert partial.time[-1] == pytest.approx(1.0, abs=1e-6)  # ends with the left limit
    assert partial.final("x") == pytest.approx(1.0, abs=1e-6)
    assert [e.kind for e in partial.events] == ["initial"]  # the cut event is left out


def test_hybrid_bounce_rows_at_the_bound_pass():
    # closed form: the first bounce at sqrt(2/9.81), where h = 0 up to the root finder's
    # tolerance, in the left and the right limit
    res = ac.compile(Ball).simulate(1.5, n_points=31)
    t1 = np.sqrt(2 / 9.81)
    assert res.events[1].time == pytest.approx(t1, rel=1e-6)
    at = np.flatnonzero(res.time == res.events[1].time)
    assert len(at) == 2 and np.all(np.abs(res["h"][at]) < 1e-6)


def test_dynamic_state_selection_result_is_cut_too():
    # the library pendulum released at rest at 2 rad swings through the horizontal (x = 1):
    # x = sin(theta) passes its max 0.95 when theta'' = -g sin(theta), integrated by scipy
    # (an independent reference), reaches pi - asin(0.95)
    m = ac.compile(Pendulum, {"x": {"start": np.sin(2.0), "fixed": True, "max": 0.95},
                              "y": {"start": -np.cos(2.0)}})
    assert m.problem.state_sets is not None

    def past(t, s):
        return np.sin(s[0]) - 0.95
    past.terminal = True
    ref = solve_ivp(lambda t, s: [s[1], -9.81 * np.sin(s[0])], (0, 3), [2.0, 0.0],
                    events=past, rtol=1e-10, atol=1e-12)
    t_ref = float(ref.t_events[0][0])
    dt = 0.01
    with pytest.raises(BoundsError) as info:
        m.simulate(3.0, output_interval=dt)
    err = info.value
    assert err.variable == "x" and t_ref < err.time <= t_ref + dt + 1e-9
    partial = err.partial_result
    assert len(partial.state_set) == len(partial) == round(err.time / dt)
    assert partial["x"].max() <= 0.95


# -- a failed run that had left a bound before -----------------------------------------------
class Draining(Vessel):
    """The tank, plus a state driven by a sqrt that is NaN once p < -1e4 Pa (at t = 7 s,
    after p crossed 0 at 6.67 s): the integrator fails there."""

    s = Variable(start=0.0, fixed=True)

    def equations(self):
        yield from super().equations()
        yield der(self.s) == sqrt(self.p + 1e4)


def test_failure_after_leaving_a_bound_reports_the_bound():
    m = ac.compile(Draining)
    with pytest.raises(SolverError) as unchecked:  # what the run does unchecked
        m.simulate(10.0, output_interval=0.1, bounds="off")
    assert not isinstance(unchecked.value, BoundsError)
    assert unchecked.value.time == pytest.approx((P0 + 1e4) / K, abs=1e-3)
    with pytest.raises(BoundsError) as info:
        m.simulate(10.0, output_interval=0.1)
    err = info.value
    assert type(err.__cause__) is type(unchecked.value)  # the solver failure, chained
    assert err.variable == "p" and T_CROSS < err.time <= T_CROSS + 0.1 + 1e-12
    assert "then failed" in str(err) and err.partial_result.time[-1] < T_CROSS
    with pytest.warns(BoundsWarning, match="below its min"), \
            pytest.raises(SolverError) as warned:
        m.simulate(10.0, output_interval=0.1, bounds="warn")
    assert not isinstance(warned.value, BoundsError)


# -- the tolerance ---------------------------------------------------------------------------
def test_value_exactly_at_the_bound_passes():
    names, lo, hi = ["p", "q"], np.array([0.0, -np.inf]), np.array([np.inf, 2.0])
    Y = np.array([[1.0, 1.0], [0.0, 2.0], [0.5, 1.0]])
    zero = np.zeros_like(Y)
    assert _first_violations(names, lo, hi, Y, zero, np.arange(3.0), 1e-6, 1e-8) == []
    Y[2] = [-1e-300, 2.0 + 4.5e-16]  # the next floats past the bounds, with no tolerance
    found = _first_violations(names, lo, hi, Y, zero, np.arange(3.0), 0.0, 0.0)
    assert [(v.variable, v.side, v.row) for v in found] == [("p", "min", 2), ("q", "max", 2)]


def test_the_tank_emptied_exactly_at_the_stop_time_passes(plant):
    # p(T_CROSS) = 0 in exact arithmetic; the integrated value is 0 up to rounding
    res = plant.simulate(T_CROSS, n_points=11)
    assert abs(res.final("tank.p")) < 1e-6 * P0


class Gauge(Model):
    """The tank's pressure as a gauge pressure (solved) and negated (an alias)."""

    k = Parameter(K, unit="Pa/s")
    p = Variable(start=P0, fixed=True, unit="Pa", nominal=1e5)
    g = Variable(unit="Pa", min=-1e5)  # g = p - 1e5: min at p = 0
    n = Variable(unit="Pa", max=0.0)  # n = -p

    def equations(self):
        yield der(self.p) == -self.k
        yield self.g == self.p - 1e5
        yield self.n == -self.p


def test_tolerance_is_the_integrators_at_the_bound():
    # SAFETY * (rtol*|b| + atol*s), s = |dy/dp| * nominal(p) = 1e5 for both outputs
    m = ac.compile(Gauge)
    rtol, atol = 1e-6, 1e-8
    with pytest.raises(BoundsError) as info:
        m.simulate(10.0, output_interval=0.1, rtol=rtol, atol=atol)
    found = {v.variable: v for v in info.value.violations}
    assert found["g"].tolerance == pytest.approx(SAFETY * (rtol * 1e5 + atol * 1e5))
    assert found["n"].tolerance == pytest.approx(SAFETY * atol * 1e5)
    assert found["g"].time == found["n"].time == info.value.time == pytest.approx(6.7)


def test_loose_tolerances_still_catch_the_tank(plant):
    # rtol = 1e-2: a tolerance relative to the value (SAFETY * rtol * |p| = |p|) would never
    # flag; at the bound it is SAFETY * atol * nominal = 2e3 Pa: p < -2e3 Pa after 6.73 s
    dt = 0.1
    with pytest.raises(BoundsError) as info:
        plant.simulate(10.0, output_interval=dt, rtol=1e-2, atol=2e-4)
    t_tol = (P0 + SAFETY * 2e-4 * 1e5) / K
    assert t_tol < info.value.time <= t_tol + dt + 1e-9


class Settle(Model):
    """``der(x) = -(x - x_inf)`` from 1: x approaches x_inf = -eps, just below its min 0."""

    eps = Parameter(1e-5)
    x = Variable(start=1.0, fixed=True, min=0.0)

    def equations(self):
        yield der(self.x) == -(self.x + self.eps)


@pytest.mark.parametrize("solver", ["cvodes", "DOP853"])
def test_tolerance_follows_atol(solver):
    m = ac.compile(Settle)
    # x(40) = -eps (1 - e^-40) - ...: the excursion past 0 is eps = 1e-5 at the end
    strict = 1e-9  # SAFETY * atol * nominal = 1e-7 < 1e-5: a real violation
    with pytest.raises(BoundsError) as info:
        m.simulate(40.0, solver=solver, atol=strict, rtol=1e-8)
    t_cross = np.log(1 / 1e-5 + 1)  # closed form: x(t) = (1 + eps) e^-t - eps = 0
    assert t_cross < info.value.time < t_cross + 2 * 40 / 499
    assert info.value.violations[0].tolerance < 1e-6
    loose = 1e-6  # SAFETY * 1e-6 = 1e-4 > 1e-5: within what atol allows
    assert SAFETY * loose > 1e-5 > SAFETY * strict
    res = m.simulate(40.0, solver=solver, atol=loose, rtol=1e-6)
    assert res.final("x") == pytest.approx(-1e-5, abs=5e-6)


class Decay(Model):
    x = Variable(start=1.0, fixed=True, min=0.0)

    def equations(self):
        yield der(self.x) == -self.x


def test_decay_to_the_bound_passes_on_every_solver():
    # der(x) = -x to 60 time constants undershoots 0 by up to ~20 atol (DOP853): no error
    m = ac.compile(Decay)
    for solver in ("idas", "cvodes", "BDF", "Radau", "LSODA", "RK45", "DOP853"):
        res = m.simulate(60.0, solver=solver)
        assert res.final("x") == pytest.approx(0.0, abs=1e-5)


def test_truncate_keeps_rows_and_lazy_z(loop):
    res = loop.simulate(1.0, solver="cvodes", n_points=11)  # z computed on demand
    part = truncate(res, 4)
    np.testing.assert_allclose(part.time, np.linspace(0, 0.3, 4))
    np.testing.assert_allclose(part["x"], part.time, atol=1e-6)
    y = part["y"]
    np.testing.assert_allclose(y**3 + y, part.time, atol=1e-6)
    assert len(res) == 11


# -- the promise of the Variable docstring ---------------------------------------------------
def test_variable_docstring_promise_holds():
    doc = " ".join(DeclaredVariable.__doc__.split())
    assert "a start value outside them, or an initial value, raises ``InitialBoundsError``" \
        in doc and "checked at every output point" in doc
    with pytest.raises(InitialBoundsError):  # start values
        ac.compile(Plant, {"tank.p": -1.0}).simulate(1.0)
    with pytest.raises(InitialBoundsError):  # initial values
        ac.compile(BadInitial).simulate(1.0)
    with pytest.raises(BoundsError):  # every output point
        ac.compile(Plant).simulate(10.0)


# -- options ---------------------------------------------------------------------------------
@pytest.mark.parametrize("option, value", [
    ("rtol", -1.0), ("rtol", 0.0), ("rtol", float("nan")), ("atol", float("inf")),
    ("atol", "1e-8"), ("rtol", True), ("atol", None),
])
def test_tolerances_are_positive_finite_numbers(plant, option, value):
    with pytest.raises(OptionError, match=rf"^{option} must be a positive finite number, "
                       rf"got {re.escape(repr(value))}$"):
        simulate(plant.problem, 1.0, **{option: value})


def test_bounds_option_is_checked(plant):
    with pytest.raises(OptionError, match=r"bounds must be one of 'error', 'warn', 'off', got "
                       r"'warning'; did you mean 'warn'\?"):
        plant.simulate(1.0, bounds="warning")


def test_cli_uses_the_same_check_and_exit_code(capsys):
    rc = main(["simulate", f"{__name__}:Plant", "--stop-time", "1", "--atol=-1e-8"])
    err = capsys.readouterr().err
    assert rc == 2 and "OptionError: --atol must be a positive finite number, got -1e-08" in err
    rc = main(["simulate", f"{__name__}:Plant", "--stop-time", "10"])
    err = capsys.readouterr().err
    assert rc == 2 and "BoundsError" in err and "tank.p" in err
