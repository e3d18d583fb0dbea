"""Time simulation of a :class:`~acausal.solvers.DAEProblem`.

Solvers
-------
``"idas"``
    SUNDIALS IDAS through CasADi on the DAE form (consistent ``z0`` from the
    initialization; every parameter, including top-level inputs, is passed as ``p`` because
    IDAS's initial-condition calculation ignores ``u``).
``"cvodes"``
    SUNDIALS CVODES through CasADi on the ODE form (z eliminated by a rootfinder). Newton
    starts from the z of the chunk start (the consistent z0 for a short run): when the
    algebraic variables move far from it (a linkage turning through large angles), IDAS,
    which carries z as an unknown, is the robust choice. Where a torn block has no solution
    the right-hand side is NaN, which CVODES treats as a recoverable failure (smaller step).
``"BDF"``, ``"Radau"``, ``"LSODA"``, ``"RK45"``, ``"DOP853"``
    scipy's ``solve_ivp`` methods, stepped here one step at a time on the ODE form, with the
    exact CasADi Jacobian for the implicit methods.

Chunks and Ctrl-C
-----------------
CasADi integrators run in C++; on Ctrl-C CasADi aborts the call and its outputs are lost.
Long CasADi runs are therefore split into *chunks* of output points of roughly
``chunk_wall_time`` seconds each: a Ctrl-C returns a :class:`~acausal.solvers.Result` with
``interrupted=True`` holding every finished chunk. Whether a run is long is learned from
the previous run of the same problem and solver settings; the first run measures a short
probe (1/16 of the grid), which is discarded when the whole run is predicted to be short,
so short runs are always one integrator call and give identical numbers every time.
Every chunk boundary restarts the integrator (small differences, within the tolerances,
against an unchunked run); ``chunk_wall_time=None`` gives a single call. scipy methods are
stepped in Python and keep every finished output point.

Caching
-------
CasADi functions are built once per problem (and ``codegen``/rootfinder choice); integrator
objects once per solver, options and number of output intervals per chunk. The oracles run
in normalized time ``t = t_offset + h * tau`` with the chunk's start time and the output
interval as parameters, so changing parameters, the start or stop time or the output
interval builds nothing new as long as the number of output points stays the same.
:data:`~acausal.solvers.counters.BUILD_COUNTS` counts the builds.

Failures
--------
A failure is reported where the integrator stopped (from SUNDIALS's own message, captured
per thread; its ``tcur`` statistic can be stale), with the result up to the last output
point before it. Failures caused by NaN or infinity raise
:class:`~acausal.errors.EvaluationError` naming the outputs that are not finite at the state
extrapolated from the last output point; every solver counts as NaN-caused a failure after
a non-finite right-hand side (the scipy methods would otherwise only say that the step size
became too small). Torn blocks that have no solution there, or whose Jacobian with respect
to their tearing variables is singular where the run stopped, are named with their
residual equations in a :class:`~acausal.errors.SolverError`.
Runs that stop making progress end promptly: CVODES has a step-size floor of 1e-12 output
intervals, scipy methods stop after 20 steps that do not advance time (LSODA would go on
with h = 0), and ``max_steps``/``max_wall_time`` bound everything else.
"""

from __future__ import annotations

import contextlib
import io
import re
import signal
import sys
import threading
import time as _time
from collections.abc import Mapping
from dataclasses import dataclass
from difflib import get_close_matches
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.errors import EvaluationError, OptionError, SolverError
from acausal.solvers.counters import BUILD_COUNTS
from acausal.solvers.initialization import initialize, nonfinite_outputs
from acausal.solvers.problem_functions import ProblemFunctions, freeze, get_functions
from acausal.solvers.result import Result

if TYPE_CHECKING:
    from acausal.problem import DAEProblem

__all__ = ["simulate", "SOLVERS"]

SOLVERS = ("idas", "cvodes", "BDF", "Radau", "LSODA", "RK45", "DOP853")
_SCIPY_IMPLICIT = ("BDF", "Radau", "LSODA")
_DEFAULT_SCIPY_MAX_STEPS = 200_000

# What SUNDIALS return flags mean for a modeller.
_FLAG_HINTS = {
    "TOO_MUCH_WORK": "too many internal steps within one output interval (max_steps); the "
                     "solution may be blowing up, or the problem is very stiff",
    "TOO_MUCH_ACC": "the requested accuracy cannot be reached (tolerances too tight)",
    "ERR_FAIL": "the error test failed repeatedly: step size became too small (blow-up, "
                "discontinuity or singularity)",
    "ERR_FAILURE": "the error test failed repeatedly: step size became too small (blow-up, "
                   "discontinuity or singularity)",
    "CONV_FAIL": "the Newton iteration failed repeatedly (singular or badly scaled Jacobian, "
                 "or a torn block that does not converge)",
    "CONV_FAILURE": "the Newton iteration failed repeatedly (singular or badly scaled "
                    "Jacobian, or a torn block that does not converge)",
    "REP_RES_ERR": "the residual evaluation failed repeatedly (NaN or infinity)",
    "REP_RHSFUNC_ERR": "the right-hand side failed repeatedly (NaN or infinity)",
    "REPTD_RHSFUNC_ERR": "the right-hand side failed repeatedly (NaN, infinity or a torn "
                         "block without solution)",
    "RHSFUNC_FAIL": "the right-hand side failed (NaN, infinity or a torn block that does not "
                    "converge)",
    "RES_FAIL": "the residual failed (NaN, infinity)",
    "LSETUP_FAIL": "the linear solver setup failed (singular, NaN or infinite Jacobian)",
    "LSOLVE_FAIL": "the linear solve failed (singular, NaN or infinite Jacobian)",
    "FIRST_RES_FAIL": "the first residual evaluation failed",
    "FIRST_RHSFUNC_ERR": "the first right-hand side evaluation failed",
}


try:  # the C function: signal.signal wraps it in enum conversions costing ~40 us a call
    from _signal import signal as _raw_signal
except ImportError:  # pragma: no cover - other Python implementations
    _raw_signal = signal.signal


class _InterruptWatch:
    """Remember a Ctrl-C while it is active (main thread only).

    CasADi turns a SIGINT inside its C++ callbacks into a generic "right-hand side failed";
    this handler records that the signal came, then behaves like the previous handler (by
    default: raise KeyboardInterrupt), which is what makes CasADi abort. With
    ``raise_now=False`` (solvers stepped in Python) it only records it, and the stepping loop
    stops after the current step: an exception raised at an arbitrary point, e.g. inside a
    conversion that numpy's C code calls back, would come out as a SystemError.
    """

    def __init__(self, raise_now: bool = True) -> None:
        self.hit = False
        self.raise_now = raise_now
        self._previous: Any = None

    def __enter__(self) -> _InterruptWatch:
        if threading.current_thread() is threading.main_thread():
            try:
                self._previous = _raw_signal(signal.SIGINT, self._handler)
            except ValueError:  # pragma: no cover - not in the main interpreter
                self._previous = None
        return self

    def _handler(self, signum: int, frame: Any) -> None:
        self.hit = True
        if not self.raise_now:
            return
        if callable(self._previous) and self._previous is not signal.default_int_handler:
            self._previous(signum, frame)
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt if a Ctrl-C came (for loops stepping in Python)."""
        if self.hit:
            raise KeyboardInterrupt

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            _raw_signal(signal.SIGINT, self._previous)


@dataclass
class _Grid:
    """Output times; the first ``n_uniform`` intervals have exactly the length ``dt``."""

    t: np.ndarray
    dt: float
    n_uniform: int

    @classmethod
    def make(cls, start: float, stop: float, output_interval: float | None,
             n_points: int | None) -> _Grid:
        start, stop = float(start), float(stop)
        if not np.isfinite(start) or not np.isfinite(stop) or not stop > start:
            raise OptionError(f"stop_time ({stop:g}) must be finite and after start_time "
                              f"({start:g})")
        if output_interval is not None and n_points is not None:
            raise OptionError("give output_interval or n_points, not both")
        if output_interval is not None:
            dt = float(output_interval)
            if not dt > 0:
                raise OptionError("output_interval must be positive")
            n = int(np.floor((stop - start) / dt * (1 + 1e-12)))
            if n == 0:
                return cls(np.array([start, stop]), stop - start, 1)
            t = start + dt * np.arange(n + 1)
            if stop - t[-1] > 1e-9 * dt:
                return cls(np.append(t, stop), dt, n)
            t[-1] = stop
            return cls(t, dt, n)
        n_points = 500 if n_points is None else int(n_points)
        if n_points < 2:
            raise OptionError("n_points must be at least 2")
        dt = (stop - start) / (n_points - 1)
        t = start + dt * np.arange(n_points)
        t[-1] = stop
        return cls(t, dt, n_points - 1)

    def chunk(self, i: int, k: int) -> tuple[np.ndarray, Any]:
        """Normalized output times ``(t - t[i]) / dt`` of intervals ``i .. i+k-1``, and a
        cache key for them: ``1, 2, ..., k`` except in a shorter last interval."""
        if i + k <= self.n_uniform:
            return np.arange(1.0, k + 1), ("uniform", k)
        rel = (self.t[i + 1:i + k + 1] - self.t[i]) / self.dt
        return rel, ("grid", rel.tobytes())


def _canonical_solver(solver: str) -> str:
    for s in SOLVERS:
        if s.lower() == str(solver).lower():
            return s
    close = get_close_matches(str(solver).lower(), [s.lower() for s in SOLVERS], n=2,
                              cutoff=0.4)
    close = [s for c in close for s in SOLVERS if s.lower() == c]
    hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
    raise OptionError(f"unknown solver {solver!r}{hint} (one of {', '.join(SOLVERS)})")


def _flag_message(text: str) -> str:
    m = re.search(r'returned "([A-Z_0-9]+)"', text)
    if not m:
        lines = [ln for ln in text.strip().splitlines() if ln.strip()]
        return lines[-1] if lines else text
    flag = m.group(1)
    for key in sorted(_FLAG_HINTS, key=len, reverse=True):  # FIRST_RES_FAIL before RES_FAIL
        if flag.endswith(key):
            return f"{flag}: {_FLAG_HINTS[key]}"
    return flag


def _check_start(fns: ProblemFunctions, t0: float, x0: np.ndarray, z0: np.ndarray,
                 p: np.ndarray) -> None:
    """EvaluationError naming the non-finite outputs if the model is NaN at the start."""
    ode, alg = np.empty(fns.nx), np.empty(fns.nz)
    args = [np.array([t0], float), np.ascontiguousarray(x0, float),
            np.ascontiguousarray(z0, float), np.ascontiguousarray(p, float)]
    buf, evaluate = fns.dae.buffer()  # no DM round trip: this runs on every simulate()
    for k, a in enumerate(args):
        if a.size:
            buf.set_arg(k, memoryview(a))
    for k, r in enumerate((ode, alg)):
        if r.size:
            buf.set_res(k, memoryview(r))
    with np.errstate(all="ignore"):
        evaluate()
    if np.all(np.isfinite(ode)) and np.all(np.isfinite(alg)):
        return
    P = fns.problem
    bad = nonfinite_outputs(P, t0, x0, z0, p)
    eqs = ([f"der({P.x_names[i]})" for i in np.flatnonzero(~np.isfinite(ode))]
           + [P.residual_names[i] for i in np.flatnonzero(~np.isfinite(alg))])
    raise EvaluationError(
        f"{P.name}: NaN or infinite values at the initial point t = {t0:g} in "
        f"{', '.join(bad) or ', '.join(eqs)}", time=t0, variables=bad, equations=eqs)


@dataclass
class _Diagnosis:
    """What a failed run points at: suspects, torn blocks (with their tearing variables,
    residual equations, and whether their Jacobian is singular), outputs that become NaN."""

    variables: list[str]
    blocks: dict[str, list[str]]
    nan_outputs: list[str]
    equations: list[str]
    singular: list[str]

    @property
    def block(self) -> str:
        """The descriptions of the torn blocks, ``; ``-separated."""
        return "; ".join(self.blocks)

    def block_text(self, t: float) -> str:
        """The torn blocks for a message: descriptions, singularity, residual equations."""
        if not self.blocks:
            return ""
        parts = []
        for desc, tearing in self.blocks.items():
            if desc in self.singular:
                desc += (f" (its Jacobian with respect to {', '.join(tearing)} is singular "
                         f"at t = {t:.6g})")
            parts.append(desc)
        shown = self.equations[:_MAX_EQUATIONS_SHOWN]
        more = len(self.equations) - len(shown)
        return (f"; torn block: {'; '.join(parts)}; residual equations: {'; '.join(shown)}"
                + (f" and {more} more" if more > 0 else ""))


_MAX_EQUATIONS_SHOWN = 6


def _block_of(P: DAEProblem, name: str) -> str:
    """Description of the torn block that solves algebraic variable `name`."""
    return P.block_of_z.get(name, f"algebraic system of {name}")


def _singular_blocks(fns: ProblemFunctions, t: float, x: np.ndarray, z: np.ndarray,
                     p: np.ndarray) -> list[str]:
    """Tearing variables of the torn blocks whose Jacobian ``d residuals / d tearing
    variables`` is singular (or not finite) at one point.

    The code generator lists a block's residuals at the positions of its tearing
    variables, so a block is the square sub-matrix on the indices of its variables.
    """
    P = fns.problem
    if not P.n_z:
        return []
    try:
        with np.errstate(all="ignore"):
            J = np.asarray(fns.alg_jac_z(z, t, x, p).full(), float)
    except RuntimeError:
        return []
    groups: dict[str, list[int]] = {}
    for j, n in enumerate(P.z_names):
        groups.setdefault(_block_of(P, n), []).append(j)
    bad: list[str] = []
    for idx in groups.values():
        sub = J[np.ix_(idx, idx)]
        if np.all(np.isfinite(sub)):
            sv = np.linalg.svd(sub, compute_uv=False)
            if sv[-1] > 1e-12 * sv[0] and sv[0] > 0:
                continue
        bad += [P.z_names[j] for j in idx]
    return bad


def _values(f: Any, n: int, *args: Any) -> np.ndarray:
    """``f(*args)`` as a flat array, NaN (length `n`) where the CasADi evaluation fails: a
    rootfinder whose linear solver meets a singular matrix raises instead of returning.
    The diagnosis of a failure must not fail itself."""
    try:
        with np.errstate(all="ignore"):
            return np.asarray(f(*args), float).ravel()
    except RuntimeError:
        return np.full(n, np.nan)


def _diagnose(fns: ProblemFunctions, t_last: float, x: np.ndarray, z: np.ndarray | None,
              p: np.ndarray, probes: tuple[float, ...], torn: bool) -> _Diagnosis:
    """Look at the model around a failure.

    Suspect states: the NaN ones, else the three largest relative to their start values,
    at the last stored point ``(t_last, x, z)``. The state is then extrapolated linearly
    (``x + (t - t_last) der(x)``) to each probe time (the time reached, where the failing
    step aimed, the next output time): if the torn blocks have no solution there, their
    residual rows name the tearing variables (the code generator lists a block's residuals
    at the positions of its tearing variables) and so the blocks; otherwise the outputs
    that are NaN there are the variables that broke the evaluation. If a rootfinder
    reported the failure (`torn`) but no row can be blamed, every torn block is listed.
    """
    P = fns.problem
    suspects: list[str] = [P.x_names[i] for i in np.flatnonzero(~np.isfinite(x))]
    if not suspects and P.n_x:
        scale = np.maximum(np.abs(P.x_start), 1.0)
        order = np.argsort(-np.abs(x) / scale, kind="stable")
        suspects = [P.x_names[i] for i in order[:3]]
    xs = np.where(np.isfinite(x), x, P.x_start)
    nz = P.n_z
    if nz:
        zl = z if z is not None and np.all(np.isfinite(z)) else \
            _values(fns.z_solver, nz, P.z_start, t_last, xs, p)
        if not np.all(np.isfinite(zl)):
            zl = P.z_start.copy()
    else:
        zl = np.zeros(0)
    xdot = _values(lambda *a: fns.dae(*a)[0], P.n_x, t_last, xs, zl, p)
    if not np.all(np.isfinite(xdot)):
        xdot = np.zeros_like(xs)
    bad_z: list[str] = []
    nan_outputs: list[str] = []
    names = list(P.outputs)
    out_all = fns.outputs_all() if names else None
    for t in sorted({float(tp) for tp in probes if tp >= t_last}):
        xe = xs + (t - t_last) * xdot
        if nz:
            ze = _values(fns.z_solver, nz, zl, t, xe, p)
            if not np.all(np.isfinite(ze)):
                zi = _values(fns._rootfinder, nz, zl, t, xe, p)
                r = _values(fns.alg_of_z, nz, zi, t, xe, p)
                with np.errstate(invalid="ignore"):
                    rows = np.flatnonzero(~(np.abs(r) <= 1e-6 * (1 + np.abs(zi))))
                bad_z = [P.z_names[j] for j in (rows if rows.size else range(nz))]
                break
        else:
            ze = np.zeros(0)
        if out_all is not None:
            vals = _values(out_all, len(names), t, xe, ze, p)
            nan_outputs = [names[i] for i in np.flatnonzero(~np.isfinite(vals))]
            if nan_outputs:
                break
    # A torn block that is singular where the run stopped: the Newton iteration (IDAS,
    # CVODES) or the implicit-function derivative (the Jacobians of the ODE form) fails.
    singular = _singular_blocks(fns, t_last, xs, zl, p) if P.n_z and not nan_outputs else []
    if not bad_z:
        bad_z = singular or (list(P.z_names) if torn else [])
    block_of = {n: _block_of(P, n) for n in P.z_names}
    blocks: dict[str, list[str]] = {}
    for n in bad_z:
        blocks.setdefault(block_of[n], [])
    for n in P.z_names:
        if block_of[n] in blocks:
            blocks[block_of[n]].append(n)
    equations = [P.residual_names[j] for j, n in enumerate(P.z_names) if block_of[n] in blocks]
    singular_blocks = list(dict.fromkeys(block_of[n] for n in singular if n in bad_z))
    return _Diagnosis(suspects + [n for n in bad_z if n not in suspects], blocks,
                      nan_outputs, equations, singular_blocks)


class _Run:
    """Mutable state of one simulation: the trajectory so far and the statistics."""

    def __init__(self, fns: ProblemFunctions, grid: _Grid, x0: np.ndarray, z0: np.ndarray,
                 store_z: bool) -> None:
        n = len(grid.t)
        self.X = np.full((n, fns.nx), np.nan)
        self.Z = np.full((n, fns.nz), np.nan) if store_z else None
        self.X[0] = x0
        if self.Z is not None:
            self.Z[0] = z0
        self.reached = 0  # index of the last output point stored
        self.stats: dict[str, Any] = {"steps": 0, "rhs_evaluations": 0,
                                      "jacobian_evaluations": 0, "error_test_failures": 0,
                                      "nonlinear_iterations": 0, "n_chunks": 0}


def _casadi_options(solver: str, rtol: float, atol: float, max_step: float | None,
                    max_steps: int | None, extra: Mapping[str, Any] | None,
                    dt: float) -> dict[str, Any]:
    # CVODES with disable_internal_warnings also drops its error messages ("At t = ...",
    # where it stopped), so only IDAS gets it; the noise is filtered in _pass_on instead.
    opts: dict[str, Any] = {"abstol": float(atol), "reltol": float(rtol),
                            "show_eval_warnings": False,
                            "disable_internal_warnings": solver == "idas"}
    if solver == "idas":
        # Sparse LU: as fast as CasADi's default QR on small models, about ten times faster
        # on DAEs with many algebraic variables (1000 torn springs: 0.08 s against 0.7 s).
        opts["linear_solver"] = "csparse"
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


class _ThreadStderr:
    """A stand-in for sys.stderr that sends the writes of registered threads to their own
    buffers and everything else to the stream it replaced.

    CasADi prints SUNDIALS's messages through ``sys.stderr`` of the calling thread's
    interpreter, and sys.stderr is global: swapping it per call (``redirect_stderr``) would
    race with other threads. One shared proxy with per-thread buffers does not.
    """

    def __init__(self, target: Any) -> None:
        self.target = target
        self.buffers: dict[int, io.StringIO] = {}

    def write(self, text: str) -> int:
        buf = self.buffers.get(threading.get_ident())
        return (buf if buf is not None else self.target).write(text)

    def flush(self) -> None:
        if threading.get_ident() not in self.buffers:
            self.target.flush()

    def __getattr__(self, name: str) -> Any:  # encoding, isatty, fileno ... of the target
        return getattr(self.target, name)


_STDERR_LOCK = threading.Lock()


@contextlib.contextmanager
def _capture_stderr(buffer: io.StringIO) -> Any:
    """Collect what the current thread writes to sys.stderr in `buffer` (other threads'
    output goes on to the real stderr), on any thread."""
    with _STDERR_LOCK:
        proxy = sys.stderr
        if not isinstance(proxy, _ThreadStderr):
            proxy = _ThreadStderr(sys.stderr)
            sys.stderr = proxy
        me = threading.get_ident()
        outer = proxy.buffers.get(me)
        proxy.buffers[me] = buffer
    try:
        yield buffer
    finally:
        with _STDERR_LOCK:
            if outer is not None:
                proxy.buffers[me] = outer
            else:
                proxy.buffers.pop(me, None)
            if not proxy.buffers and sys.stderr is proxy:
                sys.stderr = proxy.target


_NOISE = re.compile(r"^(Internal t = .* are such that t \+ h = t|The above warning has been "
                    r"issued mxhnil times)")


def _pass_on(text: str) -> None:
    """Write captured solver output to stderr, without SUNDIALS's "t + h = t" warnings."""
    kept = [ln for ln in text.splitlines(keepends=True) if not _NOISE.match(ln)]
    if kept:
        sys.stderr.write("".join(kept))


def _pow2_floor(n: float) -> int:
    return 1 if n < 2 else 1 << (int(n).bit_length() - 1)


def _run_casadi(fns: ProblemFunctions, solver: str, grid: _Grid, x0: np.ndarray,
                z0: np.ndarray, p: np.ndarray, scale: np.ndarray, opts: dict[str, Any],
                run: _Run, chunk_wall_time: float | None, max_wall_time: float | None,
                bar: Any, t_start: float, watch: _InterruptWatch) -> None:
    """Integrate with a CasADi integrator in chunks; fills `run`, raises _Failure.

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
            with _capture_stderr(captured):
                evaluate()
        except RuntimeError as err:
            raise _CallFailed(str(err), F, x_in, z_in, pe, captured.getvalue()) from None
        _pass_on(captured.getvalue())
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
            raise _Guard(f"max_wall_time = {max_wall_time:g} s exceeded", grid.t[i])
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


class _Guard(Exception):
    """Internal: a wall-time or step guard stopped the run."""

    def __init__(self, message: str, t: float) -> None:
        super().__init__(message)
        self.t = t


class _Failure(Exception):
    """Internal: solver failure with what is known; turned into SolverError by simulate.

    `t_trial` is where the failing step was heading, `torn` whether a rootfinder (torn
    block) reported the failure.
    """

    def __init__(self, t: float, message: str, *, t_trial: float | None = None,
                 torn: bool = False) -> None:
        super().__init__(message)
        self.t = t
        self.t_trial = t if t_trial is None else t_trial
        self.torn = torn
        self.nan = _nan_caused(message)


_NAN_MARKERS = ("RES_ERR", "RES_FAIL", "RHSFUNC", "LSETUP_FAIL", "infs or NaNs", "NaN",
                "not finite")


def _nan_caused(message: str) -> bool:
    """Whether a solver message says that an evaluation produced NaN or infinity."""
    return any(m in message for m in _NAN_MARKERS)


def _casadi_failure(fns: ProblemFunctions, solver: str, grid: _Grid, run: _Run, i: int,
                    k: int, call: Any, err: _CallFailed, xs: np.ndarray,
                    zs: np.ndarray, watch: _InterruptWatch) -> None:
    """Record the failure time and salvage the output points before it, then raise."""
    # The buffer interface keeps no statistics of a failed call: repeat it through the
    # ordinary interface to learn where the integrator stopped.
    tcur, hcur, text, printed = np.nan, 0.0, err.text, err.printed
    if not re.search(r"[Aa]t t = ", printed):
        # No message: repeat the call through the ordinary interface for its statistics.
        captured = io.StringIO()
        with _capture_stderr(captured):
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
                for ln in printed.splitlines() if ln.strip() and not _NOISE.match(ln)]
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
    message = _flag_message(text)
    if sundials:
        message += f" (SUNDIALS: {sundials[-1]})"
    raise _Failure(t_fail, message, t_trial=t_fail + h, torn="rootfinder" in text)


def _run_scipy(fns: ProblemFunctions, method: str, grid: _Grid, x0: np.ndarray,
               z0: np.ndarray, p: np.ndarray, rtol: float, atol: np.ndarray,
               max_step: float | None, max_steps: int | None, max_wall_time: float | None,
               extra: Mapping[str, Any] | None, run: _Run, bar: Any, t_start: float,
               watch: _InterruptWatch) -> None:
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
                raise _Failure(t_fail, text,
                               t_trial=float(solver.t) + float(solver.step_size or 0.0))
            t_now = float(solver.t)
            # No progress: LSODA, for one, keeps "stepping" with h = 0 near a singularity.
            stalled = stalled + 1 if t_now - t_prev <= 4 * np.spacing(abs(t_now)) else 0
            if stalled >= 20:
                raise _Failure(t_now, "the step size fell to the resolution of t (no "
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
                raise _Guard(f"max_steps = {limit} steps taken", t_now)
            if max_wall_time is not None and _time.perf_counter() - t_start > max_wall_time:
                raise _Guard(f"max_wall_time = {max_wall_time:g} s exceeded", t_now)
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
                  watch: _InterruptWatch) -> _Failure:
    """The _Failure of an exception raised inside a scipy solver (or a Ctrl-C)."""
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
        return _Failure(t, f"{method}: {text}", t_trial=t + h, torn=nz > 0)
    text = raw.strip().splitlines()[-1] if raw.strip() else repr(err)
    return _Failure(t, f"{method}: {text}", t_trial=t + h, torn="rootfinder" in raw)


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


def _run_algebraic(fns: ProblemFunctions, grid: _Grid, z0: np.ndarray, p: np.ndarray,
                   run: _Run, bar: Any, watch: _InterruptWatch) -> None:
    """No states: solve ``alg = 0`` at every output time, each from the previous solution."""
    if fns.nz == 0:
        run.reached = len(grid.t) - 1
        return
    zs = z0.copy()
    empty = np.zeros(0)
    for j in range(1, len(grid.t)):
        watch.check()
        t = float(grid.t[j])
        with np.errstate(all="ignore"):
            znew = np.asarray(fns.z_solver(zs, t, empty, p)).ravel()
        if not np.all(np.isfinite(znew)):
            raise _Failure(t, "the algebraic system has no solution near the previous one",
                           torn=True)
        run.Z[j] = zs = znew
        run.reached = j
        if bar is not None:
            bar.update(float(grid.t[j] - grid.t[j - 1]))


def simulate(problem: DAEProblem, stop_time: float, solver: str = "idas", *,
             rtol: float = 1e-6, atol: float = 1e-8, output_interval: float | None = None,
             n_points: int | None = None, params: Mapping[str, float] | None = None,
             start_time: float = 0.0, steady_state_init: bool = False,
             max_step: float | None = None, progress: bool = False, codegen: bool = False,
             max_wall_time: float | None = None, max_steps: int | None = None,
             chunk_wall_time: float | None = 1.0, rootfinder: str = "newton",
             rootfinder_options: Mapping[str, Any] | None = None,
             solver_options: Mapping[str, Any] | None = None) -> Result:
    """Simulate `problem` from `start_time` to `stop_time`.

    Parameters
    ----------
    problem : DAEProblem
        The model.
    stop_time : float
        End of the simulation.
    solver : {"idas", "cvodes", "BDF", "Radau", "LSODA", "RK45", "DOP853"}
        Integration method (case-insensitive); see the module docstring.
    rtol, atol : float
        Relative and absolute tolerances of the integrator. The absolute tolerance is per
        unit of nominal value: state ``i`` is integrated with ``atol * nominal_i``
        (:attr:`DAEProblem.x_nominal <acausal.solvers.DAEProblem>`, from the ``nominal=``
        of the variables, 1 where none is given), so that one `atol` suits states of very
        different scales (pressures of 1e5 Pa next to positions of 1e-2 m). Every solver
        applies it: the scipy methods take the vector, IDAS and CVODES integrate the
        states divided by their nominal values. Algebraic variables are not in the error
        test (IDAS's ``suppress_algebraic``; the ODE form eliminates them).
    output_interval : float, optional
        Spacing of the output times (the stop time is always included).
    n_points : int, optional
        Number of equally spaced output times (default 500). Not together with
        `output_interval`.
    params : dict of str to float, optional
        Parameter overrides by name; nothing is recompiled.
    start_time : float
        Start of the simulation.
    steady_state_init : bool
        Initialize at steady state (``der(x) = 0``) instead of the start values.
    max_step : float, optional
        Largest internal step.
    progress : bool
        Show a tqdm progress bar over simulated time.
    codegen : bool
        Generate C code for the model functions, compile it (cached on disk) and use it.
    max_wall_time : float, optional
        Stop with :class:`~acausal.errors.SolverError` (with the partial result) after this
        many seconds. CasADi solvers check it between chunks, scipy solvers after each step.
    max_steps : int, optional
        SUNDIALS: internal steps per output interval (CasADi's default 10000); scipy: total
        steps (default 200000). Exceeding it raises SolverError.
    chunk_wall_time : float or None
        Target wall time of one chunk of a CasADi integration (Ctrl-C keeps the finished
        chunks); None integrates in one call.
    rootfinder : {"newton", "kinsol"}
        Rootfinder that eliminates the algebraic variables in the ODE form.
    rootfinder_options, solver_options : dict, optional
        Extra options of the CasADi rootfinder, and of the CasADi integrator or the scipy
        ``OdeSolver``.

    Returns
    -------
    Result
        With ``stats`` keys ``solver``, ``rtol``, ``atol``, ``steps``, ``rhs_evaluations``,
        ``jacobian_evaluations`` (linear-solver setups for SUNDIALS), ``error_test_failures``,
        ``nonlinear_iterations``, ``n_chunks``, ``wall_time``, ``initialization_time``,
        ``integration_time``, ``integrators_built``. ``result.interrupted`` is True (and
        ``status == "interrupted"``) when Ctrl-C stopped the run; it then holds every
        finished output point.

    Raises
    ------
    ParameterError
        Unknown parameter names (with close matches), values outside their bounds.
    InitializationError
        From the initialization (see :func:`~acausal.solvers.initialize`).
    EvaluationError
        The model is NaN or infinite at the initial point, or the integrator failed because
        an evaluation became NaN/infinite (e.g. ``sqrt`` of a pressure that went negative):
        ``variables`` names the outputs that are not finite there (at the state extrapolated
        from the last output point), ``time`` is where the integrator stopped; mid-run it
        also carries ``partial_result`` and ``solver``.
    SolverError
        The integrator failed otherwise, or a guard stopped it; carries ``time`` (where the
        integrator stopped), ``solver_message`` (flag, its meaning and SUNDIALS's words),
        ``variables`` (states with the largest or NaN values, then the tearing variables of
        a torn block without solution or with a singular Jacobian), ``block`` (the
        descriptions of those blocks), ``equations`` (their residual equations) and
        ``partial_result`` (the Result up to the last output point reached).
    OptionError
        Invalid options (unknown solver with close matches, time grid, limits); an
        :class:`~acausal.errors.OptionError` is also a ValueError.

    Examples
    --------
    >>> res = simulate(problem, 10.0, "cvodes", params={"R": 2.0}, n_points=201)  # doctest: +SKIP
    >>> res["C.v"][-1]  # doctest: +SKIP
    """
    t_start = _time.perf_counter()
    solver = _canonical_solver(solver)
    for name, value in (("chunk_wall_time", chunk_wall_time), ("max_wall_time", max_wall_time),
                        ("max_step", max_step)):
        if value is not None and not value > 0:
            raise OptionError(f"{name} must be positive or None, got {value!r}")
    p = problem.parameter_vector(params)
    grid = _Grid.make(start_time, stop_time, output_interval, n_points)
    built0 = BUILD_COUNTS["integrator"]
    fns = get_functions(problem, codegen=codegen, rootfinder=rootfinder,
                        rootfinder_options=dict(rootfinder_options or {}))
    t0 = float(grid.t[0])
    x0, z0, info = initialize(problem, p, t0, steady_state_init, full_output=True)
    _check_start(fns, t0, x0, z0, p)
    t_init = _time.perf_counter()

    store_z = solver == "idas" or problem.n_x == 0
    run = _Run(fns, grid, x0, z0, store_z)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=float(grid.t[-1] - t0), desc=f"simulate {problem.name}", unit="s",
                   unit_scale=True)
    status, message, failure = "success", "", None
    watch = _InterruptWatch(raise_now=solver in ("idas", "cvodes") and problem.n_x > 0)
    try:
        with watch:
            if problem.n_x == 0:
                _run_algebraic(fns, grid, z0, p, run, bar, watch)
            elif solver in ("idas", "cvodes"):
                opts = _casadi_options(solver, rtol, atol, max_step, max_steps,
                                       solver_options, grid.dt)
                _run_casadi(fns, solver, grid, x0, z0, p, problem.x_nominal, opts, run,
                            chunk_wall_time, max_wall_time, bar, t_start, watch)
            else:
                _run_scipy(fns, solver, grid, x0, z0, p, rtol, atol * problem.x_nominal,
                           max_step, max_steps, max_wall_time, solver_options, run, bar,
                           t_start, watch)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user (Ctrl-C)"
    except _Failure as exc:
        status, message, failure = "failed", str(exc), exc
    except _Guard as exc:
        status, message, failure = "failed", str(exc), _Failure(exc.t, str(exc))
    except Exception:
        if not watch.hit:
            raise
        # a Ctrl-C that surfaced as another exception (e.g. SystemError from C code)
        status, message = "interrupted", "interrupted by the user (Ctrl-C)"
    finally:
        if bar is not None:
            bar.close()
    t_end = _time.perf_counter()

    n = run.reached + 1
    time = grid.t[:n].copy()
    X = run.X[:n]
    Z = run.Z[:n] if run.Z is not None else None
    if Z is not None and problem.n_z and n:
        Z = fns.polish_z(time, X, p, Z)
    stats = dict(run.stats, solver=solver, rtol=rtol, atol=atol, wall_time=t_end - t_start,
                 initialization_time=t_init - t_start, integration_time=t_end - t_init,
                 integrators_built=BUILD_COUNTS["integrator"] - built0, status=status)
    provider = None
    if Z is None and problem.n_z:
        def provider() -> np.ndarray:
            return fns.z_trajectory(time, X, p, z0)
    result = Result(problem, fns, time, X, Z, p, stats=stats, initialization=info,
                    status=status, message=message, z_provider=provider)
    if failure is not None:
        t_fail = float(failure.t)
        zl = Z[-1] if Z is not None else None
        after = grid.t[grid.t > t_fail]
        probes = (t_fail, failure.t_trial) + ((float(after[0]),) if after.size else ())
        diag = _diagnose(fns, float(time[-1]), X[-1], zl, p, probes, failure.torn)
        partial = (f"The partial result up to t = {time[-1]:.6g} is in "
                   "err.partial_result.")
        if failure.nan and diag.nan_outputs and not diag.block:
            err = EvaluationError(
                f"{solver}: {problem.name} produced NaN or infinity at t = {t_fail:.6g} in "
                f"{', '.join(diag.nan_outputs)} ({message}). {partial}", time=t_fail,
                variables=diag.nan_outputs,
                equations=[nm for nm in diag.nan_outputs if nm.startswith("der(")])
            err.partial_result = result  # the same attribute as on SolverError
            err.solver = solver
            raise err
        where = diag.block_text(float(time[-1]))
        raise SolverError(
            f"{solver} failed at t = {t_fail:.6g} while simulating {problem.name} from "
            f"{t0:g} to {grid.t[-1]:g}: {message}. Suspect variables: "
            f"{', '.join(diag.variables) or '-'}{where}. {partial}",
            time=t_fail, solver=solver, solver_message=message, variables=diag.variables,
            block=diag.block, partial_result=result, equations=diag.equations)
    return result
