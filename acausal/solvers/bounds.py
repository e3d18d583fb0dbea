"""Run-time checks of the ``min``/``max`` of variables (Modelica's bounds as assertions).

A variable declared ``Variable(min=lo, max=hi)`` must stay in ``[lo, hi]``. The bounds of
every variable that declares one are in :attr:`DAEProblem.bounds
<acausal.problem.DAEProblem>` (states, algebraic variables, aliases and the other outputs,
by their declared names); :func:`~acausal.solvers.simulate` checks them

* on the start values given in the model (``fixed`` start values and guesses), before the
  initialization: :func:`check_start_values`;
* at the initial point the initialization computed: :func:`check_initial_point`;
* at every row of the result (every output point, and both limits at each event of a hybrid
  run), vectorized over the rows: :func:`check_result`; also on the partial result of a
  run that failed (:func:`raise_if_out_of_bounds`), because a run that leaves a bound often fails
  later (``sqrt`` of a negative pressure) and the bound is the cause worth reporting.

Start values and the initial point raise :class:`~acausal.errors.InitialBoundsError` (an
``InitializationError``: no run took place, nothing partial to return, and the fix is in
the start values or initial equations, like any other initialization failure). The
solution raises :class:`~acausal.errors.BoundsError` (a ``SolverError`` with the partial
result up to the last output point before the first violation) with ``bounds="error"``,
issues one :class:`~acausal.errors.BoundsWarning` listing every violation with
``bounds="warn"``, and is not checked with ``bounds="off"``.

Tolerance
---------
A computed value is not exact: the integrator keeps the local error of state ``i`` below
``rtol*|x_i| + atol*nominal_i`` (the weights of its error test; ``atol`` alone for the
algebraic variables, as IDAS is given), and the error accumulated over many steps can be a
multiple of that. A solution that approaches a bound (a tank that empties exponentially)
crosses it by that much without being wrong: measured on ``der(x) = -x`` (bound 0) and
``der(x) = -(x - 1e5)`` (bound 1e5, nominal 1e5) over 60 time constants at three tolerance
pairs, six of the seven solvers cross the bound by at most 0.8 times ``rtol*|b| +
atol*nominal``, DOP853 by up to 22 times. So a value ``y`` violates its bound ``b`` when it
lies beyond it by more than

    ``tol = SAFETY * (rtol*|b| + atol*s_y)``,  ``s_y = sum_i |dy/dx_i|*nominal_i + sum_j |dy/dz_j|``

at that row: the integrator's tolerance at the bound, with the absolute part propagated to
first order into ``y`` (``s_y`` is ``nominal_i`` for state ``i``, 1 for an algebraic
variable, the state's nominal for an alias ``a = -x``, the sum of both nominals for a
difference ``p1 - p2``). The relative part is taken at the bound, not at the value: a value
far past its bound must not widen its own tolerance (``rtol*|y|`` would, and never flag
anything once ``SAFETY*rtol >= 1``). :data:`SAFETY` = 100 leaves a margin of about 5 over the
worst measured crossing and stays far below a physically meaningful one at the default
tolerances (0.1 Pa on a pressure of nominal 1e5 Pa bounded at 0, a relative 1e-4 at a
nonzero bound); loose tolerances loosen the check in proportion (``rtol = 1e-3``: 10 % of a
nonzero bound). Not covered: the relative error of a difference of large values bounded
near 0 (only its absolute part is). Values that depend on parameters and discrete
variables only are compared without the absolute part; a value exactly at its bound always
passes.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from acausal.errors import (
    BoundsError,
    BoundsWarning,
    EvaluationError,
    InitialBoundsError,
    OptionError,
    SolverError,
    close_names,
    did_you_mean,
)
from acausal.solvers.mapped import PointMap
from acausal.solvers.result import Result

if TYPE_CHECKING:
    from acausal.problem import DAEProblem
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["MODES", "SAFETY", "Violation", "check_mode", "check_start_values",
           "check_initial_point", "violations", "check_result", "raise_if_out_of_bounds",
           "truncate"]

#: The values of ``simulate(..., bounds=...)``.
MODES = ("error", "warn", "off")
#: Factor on the integrator's propagated tolerance (see the module docstring).
SAFETY = 100.0


@dataclass(frozen=True)
class Violation:
    """A variable past one of its bounds, at the first output row where it is.

    ``row`` indexes the result's rows (``time == result.time[row]``); ``side`` is ``"min"``
    or ``"max"``; ``tolerance`` the allowance it exceeded there.
    """

    variable: str
    side: str
    bound: float
    value: float
    time: float
    row: int
    tolerance: float

    def describe(self, units: dict[str, str] | None = None) -> str:
        """``"tank.p = -3.1e+04 Pa below its min = 0 at t = 1.5"``."""
        unit = f" {units[self.variable]}" if units and self.variable in units else ""
        where = "below its min" if self.side == "min" else "above its max"
        return (f"{self.variable} = {self.value:.6g}{unit} {where} = {self.bound:.6g} at "
                f"t = {self.time:.6g}")


def check_mode(bounds: str) -> str:
    """`bounds` if it is one of :data:`MODES`, else an OptionError naming the option."""
    if isinstance(bounds, str) and bounds in MODES:
        return bounds
    close = close_names(str(bounds), MODES, n=1, cutoff=0.5)
    hint = f"; {did_you_mean(close)}" if close else ""
    raise OptionError(f"bounds must be one of {', '.join(repr(m) for m in MODES)}, got "
                      f"{bounds!r}{hint}")


def _outside(value: float, lo: float, hi: float) -> tuple[str, float] | None:
    """``("min", lo)`` or ``("max", hi)`` when `value` is outside ``[lo, hi]`` (no tolerance:
    start values are exact numbers)."""
    if value < lo:
        return "min", lo
    if value > hi:
        return "max", hi
    return None


def check_start_values(problem: DAEProblem) -> None:
    """InitialBoundsError for a start value given in the model (``fixed`` or a guess)
    outside the variable's bounds: the model contradicts itself, whatever the solver does."""
    if not problem.bounds:
        return
    for kind, values in (("fixed start value", problem.fixed), ("start value", problem.guesses)):
        for name, value in values.items():
            b = problem.bounds.get(name)
            hit = None if b is None else _outside(float(value), *b)
            if hit is not None:
                side, bound = hit
                raise InitialBoundsError(
                    f"{problem.name}: the {kind} of {name} is {value:.6g}"
                    f"{_unit(problem, name)}, outside its {side} = {bound:.6g} "
                    f"(declared {_declared(problem, name)})", variable=name, bound=bound,
                    side=side, value=float(value), kind=kind)


def check_initial_point(problem: DAEProblem, fns: ProblemFunctions, t0: float,
                        x0: np.ndarray, z0: np.ndarray, p: np.ndarray, rtol: float = 0.0,
                        atol: float = 0.0) -> None:
    """InitialBoundsError for a variable outside its bounds at the consistent initial point
    ``(t0, x0, z0, p)`` (with the tolerance of the run, see the module docstring: the
    initialization solves to a tolerance as well)."""
    if not problem.bounds:
        return
    names, lo, hi, pm = _bounded(problem)
    y, scale = (np.asarray(v, float).ravel() for v in pm.function(t0, x0, z0, p))
    v = _first_violations(names, lo, hi, y[None, :], scale[None, :], np.array([t0]), rtol,
                          atol)
    if v:
        w = v[0]
        raise InitialBoundsError(
            f"{problem.name}: the initialization gives {w.describe(problem.units)} (declared "
            f"{_declared(problem, w.variable)}); check its start value, the fixed start "
            "values and initial equations that determine it", variable=w.variable,
            bound=w.bound, side=w.side, value=w.value, kind="initial value", time=t0)


def violations(result: Result, rtol: float, atol: float) -> list[Violation]:
    """The first violation of each bounded variable over all rows of `result`, earliest
    first (by row).

    A value within its bound passes whatever its tolerance, so the tolerances (one mapped
    CasADi call) are computed only at the rows where some value lies beyond its bound: none
    in a run that keeps its bounds, which then costs one comparison of the values.
    """
    problem = result.problem
    n = len(result.time)
    if not problem.bounds or n == 0:
        return []
    names, lo, hi, pm = _bounded(problem)
    Y = np.column_stack([result[nm] for nm in names])
    with np.errstate(invalid="ignore"):
        rows = np.flatnonzero(((Y < lo) | (Y > hi)).any(axis=1))
    if rows.size == 0:
        return []
    m = len(rows)
    p_rows = getattr(result, "_p_rows", None)
    P = result._p if p_rows is None else p_rows[rows].T
    needs_z = problem.n_z > 0 and _depends_on_z(problem)
    Z = result._zarr()[rows].T if needs_z else np.zeros((problem.n_z, m))
    with np.errstate(all="ignore"):
        scale = pm(m, result.time[rows][None, :], result._x[rows].T, Z, P)[1]
    found = _first_violations(names, lo, hi, Y[rows], scale.reshape(len(names), m).T,
                              result.time[rows], rtol, atol)
    return [replace(v, row=int(rows[v.row])) for v in found]


def check_result(result: Result, mode: str, rtol: float, atol: float,
                 solver: str = "") -> Result:
    """`result` if it stays within the bounds (or `mode` is ``"off"``); otherwise
    BoundsError (``"error"``) or a BoundsWarning and `result` (``"warn"``)."""
    if mode == "off" or not result.problem.bounds:
        return result
    found = violations(result, rtol, atol)
    if not found:
        return result
    if mode == "warn":
        _warn(result, found)
        return result
    raise _error(result, found, solver)


def raise_if_out_of_bounds(exc: SolverError | EvaluationError, mode: str, rtol: float,
                           atol: float) -> None:
    """For a failed run: raise a BoundsError caused by `exc` when its partial result already
    left a bound (the bound is the likelier cause of the failure, e.g. ``sqrt`` of a
    pressure that went negative); with ``mode="warn"`` issue the BoundsWarning instead.
    Returns when there is nothing to report (the caller then raises `exc`)."""
    partial = getattr(exc, "partial_result", None)
    if (mode == "off" or isinstance(exc, BoundsError) or not isinstance(partial, Result)
            or not partial.problem.bounds):
        return
    found = violations(partial, rtol, atol)
    if not found:
        return
    if mode == "warn":
        _warn(partial, found)
        return
    raise _error(partial, found, getattr(exc, "solver", ""), f" The run then failed: {exc}") \
        from exc


def truncate(result: Result, n: int) -> Result:
    """A copy of `result` with its first `n` rows and the events whose rows it keeps.

    Shallow: the arrays are slices, the problem and functions shared. Subclasses (the
    result of a run with dynamic state selection) keep their per-row data sliced too.
    """
    out = copy.copy(result)
    out.time = result.time[:n].copy()
    out._x = result._x[:n]
    if result._z is not None:
        out._z = result._z[:n]
    elif result._z_provider is not None and result.problem.n_z:
        out._z_provider = lambda: result._zarr()[:n]
    if result._p_rows is not None:
        out._p_rows = result._p_rows[:n]
    out._values = {k: v[:n] for k, v in result._values.items()}
    if hasattr(result, "state_set"):
        out.state_set = result.state_set[:n]
    # an event is kept when its rows are: the first row left out (a right limit at an event
    # time, the left limit of the next event, or any later row) bounds the events kept
    cut = result.time[n] if n < len(result.time) else np.inf
    out.events = [e for e in result.events if e.time < cut]
    out.stats = dict(result.stats)
    return out


# ---------------------------------------------------------------------- helpers
def _unit(problem: DAEProblem, name: str) -> str:
    unit = problem.units.get(name)
    return f" {unit}" if unit else ""


def _declared(problem: DAEProblem, name: str) -> str:
    lo, hi = problem.bounds[name]
    parts = ([f"min={lo:g}"] if lo > -np.inf else []) + ([f"max={hi:g}"] if hi < np.inf else [])
    return ", ".join(parts)


def _first_violations(names: Sequence[str], lo: np.ndarray, hi: np.ndarray, Y: np.ndarray,
                      scale: np.ndarray, time: np.ndarray, rtol: float, atol: float
                      ) -> list[Violation]:
    """First row of each column of `Y` (rows x names) beyond its bound by more than the
    tolerance (module docstring; `scale` is ``s_y`` at each row)."""
    scale = np.where(np.isfinite(scale), scale, 0.0)  # an infinite slope (sqrt at 0)
    with np.errstate(invalid="ignore"):
        tol_lo = SAFETY * (rtol * np.abs(lo) + atol * scale)
        tol_hi = SAFETY * (rtol * np.abs(hi) + atol * scale)
        below = Y < lo - tol_lo
        above = Y > hi + tol_hi
    out = []
    for j in np.flatnonzero(below.any(axis=0) | above.any(axis=0)):
        bad = below[:, j] | above[:, j]
        i = int(np.argmax(bad))
        side, bound, tol = (("min", lo[j], tol_lo[i, j]) if below[i, j]
                            else ("max", hi[j], tol_hi[i, j]))
        out.append(Violation(names[j], side, float(bound), float(Y[i, j]), float(time[i]),
                             i, float(tol)))
    out.sort(key=lambda v: (v.row, v.variable))
    return out


def _warn(result: Result, found: list[Violation]) -> None:
    units = result.problem.units
    lines = "; ".join(v.describe(units) for v in found)
    warnings.warn(BoundsWarning(
        f"{result.problem.name}: {len(found)} variable(s) left their bounds (first output "
        f"point past each): {lines}"), stacklevel=4)


def _error(result: Result, found: list[Violation], solver: str, extra: str = ""
           ) -> BoundsError:
    first = found[0]
    partial = truncate(result, first.row)
    partial.status = partial.stats["status"] = "failed"
    partial.message = f"stopped before {first.describe(result.problem.units)}"
    prev = (f"; the crossing lies after t = {result.time[first.row - 1]:.6g}, the last output "
            "point within the bound" if first.row > 0 else "")
    others = (f" Also out of bounds: {', '.join(v.variable for v in found[1:])}."
              if len(found) > 1 else "")
    solver = solver or str(result.stats.get("solver", ""))
    return BoundsError(
        f"{result.problem.name}: {first.describe(result.problem.units)} (declared "
        f"{_declared(result.problem, first.variable)}){prev}.{others} The partial result "
        f"up to that point is in err.partial_result; simulate(..., bounds='warn') runs on."
        f"{extra}", variable=first.variable, bound=first.bound, side=first.side,
        value=first.value, time=first.time, partial_result=partial, violations=found,
        solver=solver)


def _bounded(problem: DAEProblem) -> tuple[list[str], np.ndarray, np.ndarray, PointMap]:
    """Bounded names, their bounds, and ``(t, x, z, p) -> (y, s)`` at many points (cached
    on the problem): the values of the bounded outputs and the scales ``s_y`` of their
    absolute tolerance."""
    cached = problem._cache.get("bounds_check")
    if cached is not None:
        return cached
    names = [n for n in problem.bounds if n in problem.outputs]
    lo = np.array([problem.bounds[n][0] for n in names], float)
    hi = np.array([problem.bounds[n][1] for n in names], float)
    y = ca.vertcat(*[problem.outputs[n] for n in names]) if names else ca.SX(0, 1)
    # atol * nominal_i for the states, atol for the algebraic variables, propagated into y
    nominal = ca.DM(problem.x_nominal) if problem.n_x else ca.DM(0, 1)
    scale = (ca.mtimes(ca.fabs(ca.jacobian(y, problem.x)), nominal)
             + ca.mtimes(ca.fabs(ca.jacobian(y, problem.z)), ca.DM.ones(problem.n_z, 1)))
    f = ca.Function("acausal_bounds", [problem.t, problem.x, problem.z, problem.p],
                    [y, scale], ["t", "x", "z", "p"], ["y", "scale"])
    cached = (names, lo, hi, PointMap(f))
    problem._cache["bounds_check"] = cached
    return cached


def _depends_on_z(problem: DAEProblem) -> bool:
    """Whether a bounded output depends on the algebraic variables (else a result of an
    ODE-form solver need not compute them for the check)."""
    key = "bounds_depend_on_z"
    if key not in problem._cache:
        names = _bounded(problem)[0]
        problem._cache[key] = bool(names) and bool(ca.depends_on(
            ca.vertcat(*[problem.outputs[n] for n in names]), problem.z))
    return problem._cache[key]
