"""Models that compile but fail numerically: initialization, NaN/division, solver failure."""

from __future__ import annotations

import math
import re

import numpy as np

import acausal as ac
from acausal import Eq, Model, Parameter, Variable, connect, der, inStream
from acausal.connectors import FluidPort
from acausal.errors import (
    EvaluationError,
    InitializationError,
    SolverError,
    StructurallySingularError,
)
from acausal.library.demos import RC
from acausal.library.electrical import Capacitor, Ground, Resistor
from tests.bad_models import Case, decl_line, eq_line

# --------------------------------------------------------------------------- initialization


class FixedValuesContradict(Model):
    """x = 1 and y = 3 are both fixed, but y = 2 x."""

    x = Variable(start=1.0, fixed=True)
    y = Variable(start=3.0, fixed=True)

    def equations(self):
        yield der(self.x) == -self.x
        yield self.y == 2 * self.x


class ParallelCapacitorsFixed(Model):
    """Two capacitors in parallel with different fixed voltages."""

    r = Resistor(R=10.0)
    c1 = Capacitor(C=0.1, v={"start": 1.0, "fixed": True})
    c2 = Capacitor(C=0.1, v={"start": 2.0, "fixed": True})
    g = Ground()

    def equations(self):
        connect(self.c1.p, self.c2.p)
        connect(self.c1.p, self.r.p)
        connect(self.c1.n, self.g.p)
        connect(self.c2.n, self.g.p)
        connect(self.r.n, self.g.p)


class NoRealSolution(Model):
    """y^2 = -1 - x^2 has no real solution."""

    x = Variable(start=1.0, fixed=True)
    y = Variable(start=0.5)

    def equations(self):
        yield der(self.x) == -self.x + self.y
        yield Eq(self.y ** 2, -1.0 - self.x ** 2, name="impossible")


# --------------------------------------------------------------------------- evaluation


class DivisionByZeroAtStart(Model):
    x = Variable(start=0.0, fixed=True)
    y = Variable()

    def equations(self):
        yield der(self.x) == 1.0 + self.y
        yield self.y == 1.0 / self.x


class DivisionByTimeAtStart(Model):
    x = Variable(start=1.0, fixed=True)
    y = Variable()

    def equations(self):
        yield der(self.x) == -self.y
        yield self.y == 1.0 / ac.time


class Volume(Model):
    V = Parameter(1.0)
    port = FluidPort()
    p = Variable(start=1.0, fixed=True)

    def equations(self):
        yield self.port.p == self.p
        yield self.V * der(self.p) == self.port.m_flow
        yield self.port.h_outflow == 3e5


class Orifice(Model):
    """m_flow = k sqrt(dp): NaN as soon as the pressure difference is negative."""

    k = Parameter(1.0)
    port_a = FluidPort()
    port_b = FluidPort()
    m_flow = Variable()
    dp = Variable()

    def equations(self):
        yield self.dp == self.port_a.p - self.port_b.p
        yield self.m_flow == self.k * ac.sqrt(self.dp)
        yield self.port_a.m_flow == self.m_flow
        yield self.port_b.m_flow == -self.m_flow
        yield self.port_a.h_outflow == inStream(self.port_b.h_outflow)
        yield self.port_b.h_outflow == inStream(self.port_a.h_outflow)


class Sink(Model):
    p0 = Parameter(0.0)
    port = FluidPort()

    def equations(self):
        yield self.port.p == self.p0
        yield self.port.h_outflow == 3e5


class Pump(Model):
    m_flow = Parameter(2.0)
    port = FluidPort()

    def equations(self):
        yield self.port.m_flow == self.m_flow
        yield self.port.h_outflow == 3e5


class DrainedTank(Model):
    """A pump empties the tank; its pressure reaches 0 at t = 2 - 4 ln 1.5 = 0.3781."""

    tank = Volume()
    orifice = Orifice()
    pump = Pump()
    sink = Sink()

    def equations(self):
        connect(self.tank.port, self.orifice.port_a)
        connect(self.tank.port, self.pump.port)
        connect(self.orifice.port_b, self.sink.port)


T_EMPTY = 2.0 - 4.0 * math.log(1.5)

# --------------------------------------------------------------------------- solver failures


class BlowUp(Model):
    """der(x) = x^2, x(0) = 1: x = 1/(1 - t) blows up at t = 1."""

    x = Variable(start=1.0, fixed=True)

    def equations(self):
        yield der(self.x) == self.x ** 2


class LosesItsSolution(Model):
    """y^2 + y = 1 - x with x = t: the torn block has no real root after t = 1.25."""

    x = Variable(start=0.0, fixed=True)
    y = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == 1.0
        yield self.y ** 2 + self.y == 1.0 - self.x


class FastOscillator(Model):
    x = Variable(start=1.0, fixed=True)
    v = Variable(start=0.0, fixed=True)
    w = Parameter(1e4)

    def equations(self):
        yield der(self.x) == self.v
        yield der(self.v) == -self.w ** 2 * self.x


def _blow_up_in_a_worker_thread():
    """The same failure inside a worker thread (thread pools, notebooks, threaded
    schedulers)."""
    import threading

    box = {}

    def run():
        try:
            ac.compile(BlowUp).simulate(2.0, n_points=11)
        except Exception as exc:  # noqa: BLE001 - handed back to the caller
            box["exc"] = exc

    th = threading.Thread(target=run)
    th.start()
    th.join()
    if "exc" in box:
        raise box["exc"]


class NumericallySingularLoop(Model):
    """x + y = s twice over (once scaled): structurally regular, numerically singular."""

    s = Variable(start=1.0, fixed=True)
    x = Variable(start=0.5)
    y = Variable(start=0.5)

    def equations(self):
        yield der(self.s) == -self.s + self.x
        yield self.x + self.y == self.s
        yield 2 * self.x + 2 * self.y == 2 * self.s


class InconsistentLinearEquations(Model):
    """x + y = s and 2x + 2y = 2s + 1: structurally regular, contradicting."""

    s = Variable(start=1.0, fixed=True)
    x = Variable(start=0.5)
    y = Variable(start=0.5)

    def equations(self):
        yield der(self.s) == -self.s + self.x
        yield self.x + self.y == self.s
        yield 2 * self.x + 2 * self.y == 2 * self.s + 1


# --------------------------------------------------------------------------- checks


def _variables_are(*names):
    def check(exc):
        assert sorted(exc.variables) == sorted(names), exc.variables
    return check


def _near(t, tol, *names):
    """The error happens within ``tol`` of time ``t`` and names each of ``names``."""
    def check(exc):
        assert exc.time is not None and abs(exc.time - t) < tol, exc.time
        for n in names:
            assert n in exc.variables, exc.variables
    return check


def _evaluation_at(t, *names):
    return _near(t, 1e-12, *names)


def _fails_near(t, tol, *names):
    near = _near(t, tol, *names)

    def check(exc):
        near(exc)
        assert exc.partial_result is not None
        assert exc.partial_result.time[-1] <= exc.time + 1e-12
    return check


def _blow_up_kept(n_points):
    """Faults lose nothing: the partial result holds every output point before the failure
    and they are accurate (x = 1 / (1 - t))."""
    def check(exc):
        _fails_near(1.0, 0.005, "x")(exc)
        res = exc.partial_result
        grid = np.linspace(0.0, 2.0, n_points)
        dt = grid[1] - grid[0]
        expected = grid[grid < exc.time - dt]
        assert len(res.time) >= len(expected), (len(res.time), len(expected))
        assert np.allclose(res.time[:len(expected)], expected, rtol=0, atol=1e-12)
        t, x = res.time, res["x"]
        away = t <= 0.95  # near the singularity the error of any solver grows without bound
        assert np.allclose(x[away], 1.0 / (1.0 - t[away]), rtol=1e-3), x[away][-3:]
        assert res.status == "failed"
    return check


def _times_within(start, stop):
    """Every ``t = ...`` quoted in the message lies in the simulated interval."""
    def check(exc):
        times = [float(x) for x in re.findall(r"\bt = ([-+]?[0-9.]+(?:e[-+]?[0-9]+)?)",
                                              str(exc))]
        assert times and all(start <= t <= stop for t in times), times
    return check


def _names_word(*words):
    """The message names each of `words` as a variable (not as part of another word)."""
    def check(exc):
        for w in words:
            assert re.search(rf"(?<![\w.]){re.escape(w)}(?![\w(])", str(exc)), w
    return check


def _all(*checks):
    def check(exc):
        for c in checks:
            assert c(exc) is not False
    return check


IE, EE, SE = InitializationError, EvaluationError, SolverError

CASES = [
    Case("inconsistent_initialization", FixedValuesContradict, "simulate", IE,
         stop_time=0.1, contains=("over-determined", "x = 1", "y = 3", "fixed start value"),
         check=_variables_are("x", "y"), tags=frozenset({"inconsistent_initialization"})),
    Case("inconsistent_initialization_names_the_model", FixedValuesContradict, "initialize",
         IE, contains=("FixedValuesContradict",), tags=frozenset({"inconsistent_initialization"})),
    Case("parallel_capacitors_with_different_fixed_voltages", ParallelCapacitorsFixed,
         "initialize", IE, contains=("c1.v = 1", "c2.v = 2", "cannot hold together"),
         check=_variables_are("c1.v", "c2.v"),
         tags=frozenset({"inconsistent_initialization"})),
    # RC: the resistor current fixed to 5 A, the capacitor voltage to 0 (0.2 A)
    Case("fixed_current_contradicts_fixed_voltage", RC, "initialize", IE,
         overrides={"r.i": {"start": 5.0, "fixed": True}},
         contains=("r.i = 5", "c.v = 0"), check=_variables_are("r.i", "c.v"),
         tags=frozenset({"inconsistent_initialization"})),
    Case("initialization_without_real_solution", NoRealSolution, "initialize", IE,
         contains=("did not converge", "sq(y)", "<top>")),
    Case("initialization_failure_names_the_named_equation", NoRealSolution, "initialize",
         IE, contains=("impossible",)),
    Case("division_by_zero_at_start", DivisionByZeroAtStart, "simulate", EE, stop_time=0.1,
         contains=("t = 0", "y"), check=_evaluation_at(0.0, "y"),
         tags=frozenset({"division_by_zero"})),
    Case("division_by_time_at_start", DivisionByTimeAtStart, "simulate", EE, stop_time=0.1,
         contains=("t = 0", "y"), check=_evaluation_at(0.0, "y"),
         tags=frozenset({"division_by_zero"})),
    Case("negative_pressure_at_start", DrainedTank, "simulate", EE, stop_time=0.1,
         overrides={"tank.p": {"start": -1.0, "fixed": True}},
         contains=("orifice.m_flow",), check=_evaluation_at(0.0, "orifice.m_flow"),
         tags=frozenset({"nan"})),
    Case("negative_pressure_mid_run_idas", DrainedTank, "simulate", EE, stop_time=1.0,
         contains=("orifice.m_flow", "NaN"),
         check=_near(T_EMPTY, 0.01, "orifice.m_flow"), tags=frozenset({"nan"})),
    Case("negative_pressure_mid_run_cvodes", DrainedTank, "simulate", EE, stop_time=1.0,
         kwargs={"solver": "cvodes"}, contains=("orifice.m_flow", "NaN"),
         check=_near(T_EMPTY, 0.01, "orifice.m_flow"), tags=frozenset({"nan"})),
    Case("negative_pressure_mid_run_bdf", DrainedTank, "simulate", EE, stop_time=1.0,
         kwargs={"solver": "BDF"}, contains=("orifice.m_flow", "NaN"),
         check=_near(T_EMPTY, 0.01, "orifice.m_flow"), tags=frozenset({"nan"})),
    Case("negative_pressure_mid_run_radau", DrainedTank, "simulate", EE, stop_time=1.0,
         kwargs={"solver": "Radau"}, contains=("orifice.m_flow", "NaN"),
         check=_near(T_EMPTY, 0.01, "orifice.m_flow"), tags=frozenset({"nan"})),
    Case("negative_pressure_mid_run_rk45", DrainedTank, "simulate", EE, stop_time=1.0,
         kwargs={"solver": "RK45"}, contains=("orifice.m_flow", "NaN"),
         check=_near(T_EMPTY, 0.01, "orifice.m_flow"), tags=frozenset({"nan"})),
    Case("diverging_solution_idas", BlowUp, "simulate", SE, stop_time=2.0,
         contains=("idas failed", "x", "TOO_MUCH_WORK"), check=_blow_up_kept(500),
         tags=frozenset({"solver_failure"})),
    Case("diverging_solution_cvodes", BlowUp, "simulate", SE, stop_time=2.0,
         kwargs={"solver": "cvodes"}, contains=("cvodes failed", "x"),
         check=_blow_up_kept(500), tags=frozenset({"solver_failure"})),
    Case("diverging_solution_bdf", BlowUp, "simulate", SE, stop_time=2.0,
         kwargs={"solver": "BDF", "n_points": 21}, contains=("BDF failed", "x"),
         check=_blow_up_kept(21), tags=frozenset({"solver_failure"})),
    Case("diverging_solution_idas_coarse_output", BlowUp, "simulate", SE, stop_time=2.0,
         kwargs={"n_points": 11}, contains=("idas failed",),
         check=_blow_up_kept(11), tags=frozenset({"solver_failure"})),
    Case("diverging_solution_in_a_worker_thread", None, "call", SE,
         call=_blow_up_in_a_worker_thread, contains=("idas failed",),
         check=_fails_near(1.0, 0.01, "x"), tags=frozenset({"solver_failure"})),
    Case("diverging_solution_lsoda_does_not_hang", BlowUp, "simulate", SE, stop_time=2.0,
         kwargs={"solver": "LSODA", "n_points": 21}, contains=("LSODA failed",),
         check=_fails_near(1.0, 0.005, "x"), timeout=30.0, isolate=True,
         tags=frozenset({"solver_failure"})),
    Case("torn_block_loses_its_solution_idas", LosesItsSolution, "simulate", SE,
         stop_time=2.0, contains=("idas failed", "y", "torn block"),
         check=_all(_fails_near(1.25, 0.01, "y"), _times_within(0.0, 2.0)),
         tags=frozenset({"solver_failure"})),
    Case("torn_block_loses_its_solution_cvodes", LosesItsSolution, "simulate", SE,
         stop_time=2.0, kwargs={"solver": "cvodes"}, contains=("cvodes failed", "y"),
         check=_fails_near(1.25, 0.01, "y"), tags=frozenset({"solver_failure"})),
    Case("cvodes_failure_quotes_only_model_times", LosesItsSolution, "simulate", SE,
         stop_time=2.0, kwargs={"solver": "cvodes"}, contains=("cvodes failed",),
         check=_times_within(0.0, 2.0), tags=frozenset({"solver_failure"})),
    Case("torn_block_loses_its_solution_bdf", LosesItsSolution, "simulate", SE,
         stop_time=2.0, kwargs={"solver": "BDF"}, contains=("BDF failed", "y"),
         check=_fails_near(1.25, 0.01, "y"), tags=frozenset({"solver_failure"})),
    # found when compiling by the exact elimination of compiler/linear_reduce.py
    Case("numerically_singular_loop", NumericallySingularLoop, "compile",
         StructurallySingularError,
         contains=("singular although structurally regular", "linearly dependent", "0 = 0",
                   eq_line(NumericallySingularLoop, "self.x + self.y == self.s"),
                   eq_line(NumericallySingularLoop, "2 * self.x + 2 * self.y"),
                   decl_line(NumericallySingularLoop, "x"),
                   decl_line(NumericallySingularLoop, "y")),
         check=_all(_names_word("x", "y"),
                    lambda e: [v.name for v in e.underdetermined_variables] == ["x", "y"],
                    lambda e: [loc.source for loc in e.extra_equations] == [
                        eq_line(NumericallySingularLoop, "self.x + self.y == self.s"),
                        eq_line(NumericallySingularLoop, "2 * self.x + 2 * self.y")]),
         tags=frozenset({"too_few_equations"})),
    Case("inconsistent_linear_equations", InconsistentLinearEquations, "compile",
         StructurallySingularError,
         contains=("singular although structurally regular", "inconsistent", "0 = -1",
                   "contradict", eq_line(InconsistentLinearEquations, "self.x + self.y == "),
                   eq_line(InconsistentLinearEquations, "2 * self.x + 2 * self.y")),
         check=_all(_names_word("x", "y"), lambda e: len(e.extra_equations) == 2),
         tags=frozenset({"too_many_equations"})),
    Case("wall_time_guard", FastOscillator, "simulate", SE, stop_time=100.0,
         kwargs={"solver": "RK45", "max_wall_time": 0.3}, contains=("max_wall_time",),
         check=lambda e: e.partial_result is not None, tags=frozenset({"solver_failure"})),
    Case("max_steps_guard", FastOscillator, "simulate", SE, stop_time=100.0,
         kwargs={"solver": "cvodes", "max_steps": 50, "n_points": 3},
         contains=("TOO_MUCH_WORK", "max_steps"), tags=frozenset({"solver_failure"})),
]
