"""The CasADi runner: SUNDIALS IDAS (DAE form) and CVODES (ODE form), in chunks.

:func:`run_casadi` integrates chunks of output intervals of roughly ``chunk_wall_time``
seconds each (learned from the previous run of the same problem and settings, see
:mod:`acausal.solvers.simulation`), so that a Ctrl-C keeps every finished chunk. When an
integrator call fails, the failure time is taken from SUNDIALS's captured message, the
output points before it are salvaged by repeating the chunk up to there, and a
:class:`~acausal.solvers.simulation.diagnose.Failure` is raised.
"""

from __future__ import annotations

import io
import re
import time as _time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.solvers.problem_functions import freeze
from acausal.solvers.simulation.diagnose import Failure, Guard, flag_message
from acausal.solvers.simulation.stderr import NOISE, capture_stderr, pass_on

if TYPE_CHECKING:
    from acausal.solvers.problem_functions import ProblemFunctions
    from acausal.solvers.simulation.grid import Grid, Run
    from acausal.solvers.simulation.interrupt import InterruptWatch

__all__ = ["casadi_options", "run_casadi"]


def casadi_options(solver: str, rtol: float, atol: float, max_step: float | None,
                   max_steps: int | None, extra: Mapping[str, Any] | None,
                   dt: float, *, linear_solver: str = "csparse") -> dict[str, Any]:
    """The options of a CasADi integrator (`solver` ``"idas"`` or ``"cvodes"``) in the
    normalized time of the oracles, where one output interval `dt` is one time unit;
    `extra` (the user's ``solver_options``) overrides them. `linear_solver` is IDAS's
    (:attr:`ProblemFunctions.idas_linear_solver
    <acausal.solvers.problem_functions.ProblemFunctions.idas_linear_solver>` chooses it for
    a problem)."""
    # CVODES with disable_internal_warnings also drops its error messages ("At t = ...",
    # where it stopped), so only IDAS gets it; the noise is filtered in pass_on instead.
    opts: dict[str, Any] = {"abstol": float(atol), "reltol": float(rtol),
                            "show_eval_warnings": False,
                            "disable_internal_warnings": solver == "idas"}
    if solver == "idas":
        # Sparse LU by default: as fast as CasADi's QR on small models, about ten times
        # faster on DAEs with many algebraic variables (1000 torn springs: 0.08 s against
        # 0.7 s). solver_options={"linear_solver": "auto"} takes the problem's choice (QR
        # where it does not fill in); it is not the default because it changes IDAS's
        # rounding, and the two-valve cycle's period moves by 0.1-1 % with it.
        opts["linear_solver"] = linear_solver
        # Error test on the states only. For an index-1 DAE z follows from x; IDAS starts
        # with dz/dt = 0, and with tight tolerances the error test on z then fails at t0
        # for every step size (two inductors in series driven by a sine, rtol = 1e-10).
        opts["suppress_algebraic"] = True
        # IDACalcIC aims at CasADi's first_time, by default the end of the run: over a long
        # run its line search can fail at t = 0 (IDA_LINESEARCH_FAIL, the regulated pipe of
        # examples/_transient_common.py at 500 K over 60 s). Aim at the first output point
        # (the integrator's time counts output intervals).
        opts["first_time"] = 1.0
    else:
        # Steps below 1e-12 output intervals (the time here is normalized) mean no progress;
        # without a floor CVODES crawls towards a point where the model has no solution
        # (a torn block reaching a fold) for max_steps steps before giving up.
        opts["min_step_size"] = 1e-12
    if max_step is not None:
        opts["max_step_size"] = float(max_step) / dt  # in normalized time
    if max_steps is not None:
        opts["max_num_steps"] = int(max_steps)
    opts.update(extra or {})
    return opts


_NUMBER = r"([-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)"


def _model_times(text: str, t_offset: float, dt: float) -> str:
    """Rewrite the times ``t = tau`` and steps ``h = ...`` that SUNDIALS quotes in the
    integrator's normalized time ``t = t_offset + dt * tau`` into model time."""
    text = re.sub(r"\bt = " + _NUMBER,
                  lambda m: f"t = {t_offset + dt * float(m.group(1)):.6g}", text)
    return re.sub(r"\bh = " + _NUMBER, lambda m: f"h = {dt * float(m.group(1)):.3g}", text)


def _pow2_floor(n: float) -> int:
    return 1 if n < 2 else 1 << (int(n).bit_length() - 1)


def run_casadi(fns: ProblemFunctions, solver: str, grid: Grid, x0: np.ndarray,
               z0: np.ndarray, p: np.ndarray, scale: np.ndarray, opts: dict[str, Any],
               run: Run, chunk_wall_time: float | None, max_wall_time: float | None,
               bar: Any, t_start: float, watch: InterruptWatch) -> None:
    """Integrate with a CasADi integrator in chunks; fills `run`, raises Failure.

    The integrator works on ``x / scale``, so that its scalar ``abstol`` is the absolute
    tolerance ``abstol * scale_i`` of state i."""
    P = fns.problem
    idas = solver == "idas"
    n_int = len(grid.t) - 1
    history: dict[Any, float] = P._cache.setdefault("chunk_rate", {})
    config = (solver, fns.codegen, freeze(opts))
    if max_wall_time is not None:
        chunk_wall_time = min(chunk_wall_time or np.inf, max_wall_time / 4)
    horizon = grid.t[-1] - grid.t[0]

    def plan(i: int, rate: float) -> int:
        remaining = n_int - i
        if chunk_wall_time is None or rate * (grid.t[-1] - grid.t[i]) <= chunk_wall_time:
            return remaining
        per_chunk = chunk_wall_time / max(rate, 1e-300) / grid.dt
        return min(remaining, _pow2_floor(per_chunk))

    rate = history.get(config)
    probing = chunk_wall_time is not None and rate is None and n_int >= 32
    k = _pow2_floor(n_int / 16) if probing else plan(0, rate or 0.0)
    i = 0
    xs, zs = x0.copy(), z0.copy()

    def call(i: int, k: int, xs: np.ndarray, zs: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray | None, dict[str, Any], float]:
        """Integrate intervals i .. i+k-1: x and z there (k rows), stats, wall time."""
        rel, key = grid.chunk(i, k)
        F = fns.integrator(solver, rel, key, opts)
        pe = np.concatenate([p, [grid.t[i], grid.dt], scale, [] if idas else zs])
        x_in = np.ascontiguousarray(xs / scale, dtype=float)
        z_in = np.ascontiguousarray(zs, dtype=float)
        xf = np.empty((k, fns.nx))
        zf = np.empty((k, fns.nz)) if idas else None
        # The buffer interface writes straight into numpy arrays: converting a large DM
        # result to numpy would cost as much as a short integration.
        buf, evaluate = F.buffer()
        buf.set_arg(0, memoryview(x_in))
        if idas and fns.nz:
            buf.set_arg(1, memoryview(z_in))
        buf.set_arg(2, memoryview(pe))
        buf.set_res(0, memoryview(xf))
        if zf is not None and fns.nz:
            buf.set_res(1, memoryview(zf))
        t_call = _time.perf_counter()
        # SUNDIALS reports where it stopped ("At t = ...") only in a message that CasADi
        # writes to sys.stderr (its statistic tcur can be stale after a failure): capture it,
        # and pass it on unchanged when the call succeeds.
        captured = io.StringIO()
        try:
            with capture_stderr(captured):
                evaluate()
        except RuntimeError as err:
            raise _CallFailed(str(err), F, x_in, z_in, pe, captured.getvalue()) from None
        pass_on(captured.getvalue())
        xf *= scale
        return xf, zf, buf.stats(), _time.perf_counter() - t_call

    while i < n_int:
        k = min(k, n_int - i)
        try:
            X, Zc, st, elapsed = call(i, k, xs, zs)
        except _CallFailed as err:
            if watch.hit or "KeyboardInterrupt" in err.text:
                raise KeyboardInterrupt from None
            _casadi_failure(fns, solver, grid, run, i, k, call, err, xs, zs, watch)
        if probing:
            probing = False
            rate = elapsed / (k * grid.dt)
            history[config] = rate
            if rate * horizon <= (chunk_wall_time or np.inf):
                k = plan(0, rate)  # short run: discard the probe, integrate in one call
                continue
        run.X[i + 1:i + k + 1] = X
        if Zc is not None and run.Z is not None:
            run.Z[i + 1:i + k + 1] = Zc
        for key, name in (("nsteps", "steps"), ("nfevals", "rhs_evaluations"),
                          ("nlinsetups", "jacobian_evaluations"),
                          ("netfails", "error_test_failures"),
                          ("nniters", "nonlinear_iterations")):
            run.stats[name] += int(st.get(key, 0))
        run.stats["n_chunks"] += 1
        i += k
        run.reached = i
        xs = run.X[i].copy()
        if idas and run.Z is not None:
            zs = run.Z[i].copy()
        elif fns.nz:  # fresh guess of z for the rootfinder in the next chunk
            try:
                with np.errstate(all="ignore"):
                    znew = np.asarray(fns.z_solver(zs, grid.t[i], xs, p)).ravel()
                if np.all(np.isfinite(znew)):
                    zs = znew
            except RuntimeError:
                pass  # keep the previous guess; the integrator reports real trouble
        if bar is not None:
            bar.update(float(grid.t[i] - grid.t[i - k]))
        rate = elapsed / (k * grid.dt)
        history[config] = rate
        if max_wall_time is not None and _time.perf_counter() - t_start > max_wall_time:
            raise Guard(f"max_wall_time = {max_wall_time:g} s exceeded", grid.t[i])
        k = plan(i, rate)


class _CallFailed(Exception):
    """Internal: a CasADi integrator call raised; keeps the integrator for its stats."""

    def __init__(self, text: str, integrator: Any, x0: np.ndarray, z0: np.ndarray,
                 p: np.ndarray, printed: str = "") -> None:
        super().__init__(text)
        self.text = text
        self.printed = printed
        self.integrator = integrator
        self.call_args = {"x0": x0, "z0": z0, "p": p} if z0.size else {"x0": x0, "p": p}


def _casadi_failure(fns: ProblemFunctions, solver: str, grid: Grid, run: Run, i: int,
                    k: int, call: Any, err: _CallFailed, xs: np.ndarray,
                    zs: np.ndarray, watch: InterruptWatch) -> None:
    """Record the failure time and salvage the output points before it, then raise."""
    # The buffer interface keeps no statistics of a failed call: repeat it through the
    # ordinary interface to learn where the integrator stopped.
    tcur, hcur, text, printed = np.nan, 0.0, err.text, err.printed
    if not re.search(r"[Aa]t t = ", printed):
        # No message: repeat the call through the ordinary interface for its statistics.
        captured = io.StringIO()
        with capture_stderr(captured):
            try:
                err.integrator(**err.call_args)
            except RuntimeError as again:
                text = str(again)
                try:
                    st = err.integrator.stats()
                    tcur, hcur = float(st.get("tcur", np.nan)), float(st.get("hcur", 0.0))
                except RuntimeError:
                    pass
        printed += captured.getvalue()
    if watch.hit or "KeyboardInterrupt" in text + printed:
        raise KeyboardInterrupt
    said = re.findall(r"[Aa]t t = ([-+0-9.eE]+)", printed + text)
    if said:
        tcur = max(float(said[-1]), tcur if np.isfinite(tcur) else -np.inf)
    h_said = re.findall(r"and h = ([-+0-9.eE]+)", printed)
    if h_said:
        hcur = float(h_said[-1])
    if not np.isfinite(tcur):
        tcur = 0.0
    # SUNDIALS's own words, its times (normalized in the chunk) converted to model time
    sundials = [_model_times(ln.strip(), float(grid.t[i]), grid.dt)
                for ln in printed.splitlines() if ln.strip() and not NOISE.match(ln)]
    t_fail = float(grid.t[i] + grid.dt * tcur)
    # Re-run up to the last output point before the failure: the internal steps are the
    # same, so this call succeeds and the partial result ends close to the failure.
    j = int(np.searchsorted(grid.t, t_fail, side="left")) - 1 - i
    if 0 < j < k:
        try:
            X, Zc, _, _ = call(i, j, xs, zs)
            run.X[i + 1:i + j + 1] = X
            if run.Z is not None and Zc is not None:
                run.Z[i + 1:i + j + 1] = Zc
            run.reached = i + j
        except _CallFailed:
            pass
    h = grid.dt * hcur if np.isfinite(hcur) else 0.0
    message = flag_message(text)
    if sundials:
        message += f" (SUNDIALS: {sundials[-1]})"
    raise Failure(t_fail, message, t_trial=t_fail + h, torn="rootfinder" in text)
