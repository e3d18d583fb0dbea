"""The scipy runner: ``solve_ivp``'s methods stepped one step at a time on the ODE form.

:func:`run_scipy` drives a scipy ``OdeSolver`` (BDF, Radau, LSODA with the exact CasADi
Jacobian; RK45, DOP853) step by step, interpolating onto the output grid, so that a
Ctrl-C, ``max_steps`` or ``max_wall_time`` keeps every finished output point. It turns
what goes wrong inside scipy (a CasADi evaluation error, a non-finite right-hand side, a
step size that stops advancing time) into a
:class:`~acausal.solvers.simulation.diagnose.Failure` at the time where it happened.
"""

from __future__ import annotations

import re
import time as _time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.solvers.simulation.diagnose import Failure, Guard

if TYPE_CHECKING:
    from acausal.solvers.problem_functions import ProblemFunctions
    from acausal.solvers.simulation.grid import Grid, Run
    from acausal.solvers.simulation.interrupt import InterruptWatch

__all__ = ["run_scipy"]

_SCIPY_IMPLICIT = ("BDF", "Radau", "LSODA")
_DEFAULT_SCIPY_MAX_STEPS = 200_000


def run_scipy(fns: ProblemFunctions, method: str, grid: Grid, x0: np.ndarray,
              z0: np.ndarray, p: np.ndarray, rtol: float, atol: np.ndarray,
              max_step: float | None, max_steps: int | None, max_wall_time: float | None,
              extra: Mapping[str, Any] | None, run: Run, bar: Any, t_start: float,
              watch: InterruptWatch) -> None:
    """Step a scipy OdeSolver on the ODE form, interpolating onto the output grid (`atol`:
    one absolute tolerance per state)."""
    from scipy import integrate

    cls = getattr(integrate, method)
    rhs, rhs_jac = fns.rhs, fns.rhs_jac
    guess = [z0.copy()]
    nx = fns.nx
    dense_jac = method == "LSODA" or nx <= 100

    # Whether the right-hand side was NaN/infinite since the last accepted step: explicit
    # methods and Radau answer a NaN by shrinking the step until "Required step size is
    # less than spacing between numbers", which hides that an evaluation broke.
    nonfinite = [False]

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        xd, zz = rhs(t, y, p, guess[0])
        zz = np.asarray(zz).ravel()
        if zz.size and np.isfinite(zz).all():  # ndarray.all: a third of np.all's overhead
            guess[0] = zz
        xd = np.asarray(xd).ravel()
        if not np.isfinite(xd).all():
            nonfinite[0] = True
        return xd

    def jac(t: float, y: np.ndarray) -> Any:
        J = rhs_jac(t, y, p, guess[0])
        return np.asarray(J.full()) if dense_jac else J.sparse()

    kwargs: dict[str, Any] = {"rtol": rtol, "atol": atol,
                              "max_step": np.inf if max_step is None else float(max_step)}
    if method in _SCIPY_IMPLICIT:
        kwargs["jac"] = jac
    kwargs.update(extra or {})
    limit = _DEFAULT_SCIPY_MAX_STEPS if max_steps is None else int(max_steps)
    t_grid = grid.t
    with np.errstate(all="ignore"):
        try:  # the implicit methods evaluate the Jacobian here already
            solver = cls(fun, float(t_grid[0]), np.asarray(x0, float), float(t_grid[-1]),
                         **kwargs)
        except _STEP_ERRORS as err:
            raise _step_failure(method, err, float(t_grid[0]), 0.0, fns.nz, watch) from None
        j, steps, stalled, t_prev = 1, 0, 0, float(t_grid[0])
        y_prev = np.asarray(x0, float).copy()
        while j < len(t_grid):
            nonfinite[0] = False
            try:
                message = solver.step()
            except _STEP_ERRORS as err:
                raise _step_failure(method, err, float(solver.t),
                                    float(solver.step_size or 0.0), fns.nz, watch) from None
            steps += 1
            run.stats["steps"] = steps
            watch.check()
            if solver.status == "failed" or not np.all(np.isfinite(solver.y)):
                text = str(message or "solution is not finite")
                if nonfinite[0]:
                    text = text.rstrip(".") + " (the right-hand side was NaN or infinite)"
                t_fail = float(solver.t)
                if not np.all(np.isfinite(solver.y)) and np.all(np.isfinite(y_prev)):
                    # LSODA can accept a long step that ends where the model has no
                    # solution: locate the failure inside it.
                    t_fail = _first_nonfinite(fun, t_prev, y_prev, t_fail)
                raise Failure(t_fail, text,
                              t_trial=float(solver.t) + float(solver.step_size or 0.0))
            t_now = float(solver.t)
            # No progress: LSODA, for one, keeps "stepping" with h = 0 near a singularity.
            stalled = stalled + 1 if t_now - t_prev <= 4 * np.spacing(abs(t_now)) else 0
            if stalled >= 20:
                raise Failure(t_now, "the step size fell to the resolution of t (no "
                              "progress): the solution blows up or is singular here")
            if t_grid[j] <= t_now:
                dense = solver.dense_output()
                while j < len(t_grid) and t_grid[j] <= t_now:
                    run.X[j] = solver.y if t_grid[j] == t_now else dense(t_grid[j])
                    run.reached = j
                    j += 1
            if bar is not None:
                bar.update(t_now - t_prev)
            t_prev, y_prev = t_now, np.array(solver.y, float)
            if solver.status == "finished":
                break
            if steps >= limit:
                raise Guard(f"max_steps = {limit} steps taken", t_now)
            if max_wall_time is not None and _time.perf_counter() - t_start > max_wall_time:
                raise Guard(f"max_wall_time = {max_wall_time:g} s exceeded", t_now)
    run.stats["rhs_evaluations"] = int(solver.nfev)
    run.stats["jacobian_evaluations"] = int(getattr(solver, "njev", 0))
    run.stats["lu_decompositions"] = int(getattr(solver, "nlu", 0))


# CasADi errors in the rhs or its Jacobian, scipy's LU meeting NaN/inf ("array must not
# contain infs or NaNs").
_STEP_ERRORS = (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError, SystemError)

# CasADi functions of the ODE form, as a modeller would call them.
_FUNCTION_ROLES = {"acausal_rhs": "right-hand side",
                   "acausal_rhs_jac": "Jacobian of the right-hand side"}


def _step_failure(method: str, err: Exception, t: float, h: float, nz: int,
                  watch: InterruptWatch) -> Failure:
    """The Failure of an exception raised inside a scipy solver (or a Ctrl-C)."""
    raw = str(err)
    if watch.hit or "KeyboardInterrupt" in raw:
        raise KeyboardInterrupt from None
    m = re.search(r"Function::call for '(\w+)'", raw)
    if m:
        # CasADi's own text is a C++ source location; what failed is the model function.
        # With torn blocks, its rootfinder or the implicit-function derivative through it
        # (a singular block) is what fails.
        text = (f"evaluating the {_FUNCTION_ROLES.get(m.group(1), m.group(1))} failed"
                + (" (in the torn blocks)" if nz else ""))
        return Failure(t, f"{method}: {text}", t_trial=t + h, torn=nz > 0)
    text = raw.strip().splitlines()[-1] if raw.strip() else repr(err)
    return Failure(t, f"{method}: {text}", t_trial=t + h, torn="rootfinder" in raw)


def _first_nonfinite(fun: Any, t0: float, y0: np.ndarray, t1: float) -> float:
    """Earliest time in ``(t0, t1]`` where `fun` turns NaN or infinite along the tangent
    ``y0 + (t - t0) fun(t0, y0)``, by bisection (`t1` if it cannot be located)."""
    with np.errstate(all="ignore"):
        slope = np.asarray(fun(t0, y0), float)
        if not np.all(np.isfinite(slope)):
            return t0

        def bad(t: float) -> bool:
            return not np.all(np.isfinite(fun(t, y0 + (t - t0) * slope)))

        if not bad(t1):
            return t1
        lo, hi = t0, t1
        for _ in range(60):
            if hi - lo <= 4 * np.spacing(abs(hi)):
                break
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if bad(mid) else (mid, hi)
    return hi
