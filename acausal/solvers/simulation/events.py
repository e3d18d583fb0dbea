"""Simulation of hybrid DAEs: the event iteration and the driver of a run with events.

Semantics (Modelica's hybrid DAE, see ``docs/events.md``): during integration the discrete
entries ``p[d_offset:d_offset + n_d]`` (discrete variables and frozen relations) are
constants; the integrator's root finder watches the zero-crossing functions in both
directions (:mod:`~acausal.solvers.simulation.sundae_runner`); time events (``sample``,
``time >= t0``) are segment ends reached exactly, never searched for. At every event:

1. the left limit is written as a result row;
2. the event iteration: with ``p`` holding the *pre* values, ``update_d`` gives the new
   discrete entries and ``update_x`` the states after ``reinit``; the algebraic variables
   are re-solved with the states fixed (the torn-block Newton solve of
   :attr:`ProblemFunctions.z_solver <acausal.solvers.problem_functions.ProblemFunctions>`);
   the flags (``initial()``, ``terminal()``, ``sample``) are 1 in the first iteration only;
   repeated until nothing changes, at most :data:`MAX_EVENT_ITERATIONS` times (then a
   :class:`~acausal.errors.SolverError` names the entries that keep changing);
3. the right limit is written as a second row with the same time, the event is recorded
   in ``result.events``, and the integrator restarts.

The run starts with the *initial event* (``initial()`` = 1, discrete entries at their start
values before it; only its right limit is written) and ends with the *terminal event*
(``terminal()`` = 1; a row is added only if it changes something). ``terminate()`` ends the
run after its event iteration (``result.status == "terminated"``, the message in
``result.message``). Assertions are checked at every output row and event: level
``"error"`` raises SolverError with the assertion's message and the time, ``"warning"``
issues one Python warning per assertion.

Input time series (``simulate(inputs=...)``, :mod:`~acausal.solvers.simulation.inputs`):
the run is one of the derived problem, whose inputs are polynomials of time with
coefficients in ``p``. Each data time inside the run is a segment end reached exactly, as a
time event, where the coefficients switch to the next piece and the algebraic variables
are re-solved with the new input values. The event iteration then runs with no flag set;
if it changes nothing (its first step is a fixed point: no relation, discrete variable or
``reinit`` depends on the jump), the data time is a plain restart, with no event record
and one row if it is an output time; if it does (an input step across a relay's
threshold), it is a time event named after the inputs, with the left limit (the previous
piece) and the right limit rows. A data time that coincides with a state or time event is
handled in that event: the left limit with the previous piece, the iteration with the next.

Chattering: when :data:`CHATTER_EVENTS` state events fall within
``CHATTER_WINDOW * (1 + |t|)`` seconds, the run stops with a SolverError that names the zero
crossing that fired most often and the time (Zeno behaviour, or a switch without hysteresis).
A model that must come to rest (the bouncing ball) says so with a discrete mode variable.
"""

from __future__ import annotations

import time as _time
import warnings
from collections import Counter, deque
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.errors import SolverError
from acausal.solvers.problem_functions import get_functions
from acausal.solvers.result import EventRecord, Result
from acausal.solvers.simulation.diagnose import Failure, Guard
from acausal.solvers.simulation.segments import Buffered, Rows
from acausal.solvers.simulation.state_sets import StateSetRun
from acausal.solvers.simulation.sundae_runner import make_backend

if TYPE_CHECKING:
    from collections.abc import Mapping

    from acausal.problem import DAEProblem
    from acausal.solvers.initialization import InitializationInfo
    from acausal.solvers.problem_functions import ProblemFunctions
    from acausal.solvers.simulation.grid import Grid
    from acausal.solvers.simulation.inputs import InputSchedule
    from acausal.solvers.simulation.interrupt import InterruptWatch

__all__ = ["run_hybrid", "MAX_EVENT_ITERATIONS", "CHATTER_EVENTS", "CHATTER_WINDOW"]

#: Event iterations at one instant before the run stops (Modelica tools use similar limits).
MAX_EVENT_ITERATIONS = 20
#: Number of state events ...
CHATTER_EVENTS = 100
#: ... within ``CHATTER_WINDOW * (1 + |t|)`` seconds that count as chattering.
CHATTER_WINDOW = 1e-9


class _Terminated(Exception):
    """Internal: a terminate() fired."""


class _Events:
    """The event iteration of one problem and parameter vector."""

    def __init__(self, problem: DAEProblem, fns: ProblemFunctions) -> None:
        self.problem = problem
        self.fns = fns
        ev = problem.events
        self.ev = ev
        self.D = slice(ev.d_offset, ev.d_offset + ev.n_d)
        self._f = Buffered(problem._events_packed)  # ~1 us a call instead of ~50 us
        self.nf = len(ev.flag_names)
        self.i_initial = ev.flag_names.index("initial()") if "initial()" in ev.flag_names \
            else None
        self.i_terminal = ev.flag_names.index("terminal()") if "terminal()" in \
            ev.flag_names else None
        self.warned: set[int] = set()
        self.time_instants = [t_ev for t_ev, _ in ev.time_events]

    def schedule(self, t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray) -> None:
        """Evaluate the instants of the fixed time events at this run's parameters."""
        if self.ev.time_events and ca.SX(self.ev.time_instants).numel():
            out = self.f(t, x, z, p, np.zeros(self.nf))
            self.time_instants = [float(v) for v in np.asarray(out[5], float).ravel()]

    def _eval(self, t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray,
              flags: np.ndarray) -> list[np.ndarray]:
        """``(zero, update_d, update_x, terminate, asserts, time_instants)`` at one point,
        as views of the buffers (overwritten by the next call)."""
        fb = self._f
        fb.args[0][0] = t
        fb.args[1][:] = x
        fb.args[2][:] = z
        fb.args[3][:] = p
        fb.args[4][:] = flags
        fb()
        return fb.res

    def f(self, t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray, flags: np.ndarray
          ) -> list[np.ndarray]:
        """:meth:`_eval` as copies."""
        return [r.copy() for r in self._eval(t, x, z, p, flags)]

    def literal_conditions(self, t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray]:
        """``p`` with the conditions set to their relations at this point: before the start
        event, so that a condition that holds from the start has no rising edge; and ``z``
        consistent with them (re-solved when a condition changed: the initialization froze
        the conditions at the start values, e.g. a flow direction at a zero start flow)."""
        n = self.ev.n_conditions
        if not n:
            return p, z
        out = self.f(t, x, z, p, np.zeros(self.nf))
        p_new = p.copy()
        p_new[self.D.stop - n:self.D.stop] = np.asarray(out[1], float).ravel()[-n:]
        if self.problem.n_z and not np.array_equal(p_new, p):
            with np.errstate(all="ignore"):
                z_new = np.asarray(self.fns.z_solver(z, t, x, p_new)).ravel()
            if np.all(np.isfinite(z_new)):
                z = z_new
        return p_new, z

    def flags(self, which: list[int]) -> np.ndarray:
        out = np.zeros(self.nf)
        out[[i for i in which if i is not None]] = 1.0
        return out

    def iterate(self, t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray,
                flags: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                            dict[str, tuple[float, float]], str | None]:
        """Run the event iteration at `t`; returns the new ``x, z, p``, what changed
        (name -> (before, after)) and the message of a terminate() that fired (or None)."""
        P, ev, D = self.problem, self.ev, self.D
        x0, d0 = x.copy(), p[D].copy()
        p = p.copy()
        message = None
        changing: tuple[np.ndarray, np.ndarray] = (np.zeros(0, bool), np.zeros(0, bool))
        for _ in range(MAX_EVENT_ITERATIONS):
            _, d_new, x_new, term = self._eval(t, x, z, p, flags)[:4]  # views: used at once
            if message is None and term.size and (term > 0.5).any():
                message = ev.terminate_messages[int(np.flatnonzero(term > 0.5)[0])]
            ne_d, ne_x = ~(d_new == p[D]), ~(x_new == x)  # NaN counts as a change
            if not ne_d.any() and not ne_x.any():
                break
            changing = (ne_d, ne_x)  # named only if the iteration does not converge
            p[D] = d_new
            x = x_new.copy()
            if P.n_z:
                with np.errstate(all="ignore"):
                    z_new = np.asarray(self.fns.z_solver(z, t, x, p)).ravel()
                if not np.all(np.isfinite(z_new)):
                    raise Failure(t, "no consistent algebraic variables after the event "
                                  f"(changed: {', '.join(self._names(*changing))})",
                                  torn=True)
                z = z_new
            flags = np.zeros(self.nf)
        else:
            names = self._names(*changing)
            raise SolverError(
                f"event iteration at t = {t:.12g} in {P.name} did not converge in "
                f"{MAX_EVENT_ITERATIONS} iterations; these keep changing: "
                f"{', '.join(names)}", time=t, variables=names)
        d1 = p[D]
        changes = {ev.d_names[i]: (float(d0[i]), float(d1[i]))
                   for i, c in enumerate((~(d1 == d0)).tolist()) if c}
        changes.update({P.x_names[i]: (float(x0[i]), float(x[i]))
                        for i, c in enumerate((~(x == x0)).tolist()) if c})
        return x, z, p, changes, message

    def _names(self, d_mask: np.ndarray, x_mask: np.ndarray) -> list[str]:
        """Names of the discrete entries and states that masks mark."""
        return ([self.ev.d_names[i] for i in np.flatnonzero(d_mask)]
                + [self.problem.x_names[i] for i in np.flatnonzero(x_mask)])

    def check_asserts(self, t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray) -> None:
        """Error-level assertions raise SolverError, warnings warn once each."""
        ev = self.ev
        if not ev.assert_messages:
            return
        vals = np.asarray(self.f(t, x, z, p, np.zeros(self.nf))[4], float).ravel()
        for i in np.flatnonzero(~(vals > 0.5)):
            msg = ev.assert_messages[i]
            if ev.assert_levels[i] == "error":
                raise SolverError(f"assertion failed at t = {t:.12g} in "
                                  f"{self.problem.name}: {msg}", time=t)
            if i not in self.warned:
                self.warned.add(int(i))
                warnings.warn(f"assertion (warning level) failed at t = {t:.12g} in "
                              f"{self.problem.name}: {msg}", RuntimeWarning, stacklevel=4)

    def next_time_event(self, t: float, t0: float) -> tuple[float, list[int], list[str]]:
        """The first time event after `t` (inf if none): time, sample flags, names."""
        ev = self.ev
        eps = 8 * np.spacing(abs(t) + 1.0)
        best, flags, names = np.inf, [], []
        cands: list[tuple[float, int | None, str]] = []
        for start, interval, fi in ev.samples:
            k = max(0, int(np.ceil((t - start) / interval)))
            tk = start + k * interval
            while tk <= t + eps:
                k += 1
                tk = start + k * interval
            cands.append((tk, fi, ev.flag_names[fi]))
        for t_ev, name in zip(self.time_instants, (n for _, n in ev.time_events)):
            if t_ev > t + eps:
                cands.append((float(t_ev), None, name))
        if cands:
            best = min(c[0] for c in cands)
            tol = 8 * np.spacing(abs(best) + 1.0)
            for tk, fi, name in cands:
                if abs(tk - best) <= tol:
                    if fi is not None:
                        flags.append(fi)
                    names.append(name)
        return best, flags, names

    def samples_at(self, t: float) -> list[int]:
        """Sample flags whose instants include `t` (the start event)."""
        out = []
        for start, interval, fi in self.ev.samples:
            k = round((t - start) / interval)
            if k >= 0 and abs(start + k * interval - t) <= 8 * np.spacing(abs(t) + 1.0):
                out.append(fi)
        return out


def run_hybrid(problem: DAEProblem, fns: ProblemFunctions, solver: str, grid: Grid,
               x0: np.ndarray, z0: np.ndarray, p: np.ndarray, rtol: float, atol: float,
               max_step: float | None, max_steps: int | None, max_wall_time: float | None,
               solver_options: Mapping[str, Any] | None, info: InitializationInfo | None,
               t_start: float, t_init: float, watch: InterruptWatch,
               schedule: InputSchedule | None = None, progress: bool = False) -> Result:
    """Simulate a problem with events (``problem.events`` is not None) on `grid`.

    Arguments as in :func:`~acausal.solvers.simulate`, after the initialization (`p` holds
    the discrete start values). With input series, `schedule` holds them: `fns` are then
    the functions of ``schedule.problem`` (the derived problem, `x0`, `z0` its initial
    point), `p` the original parameter vector, and the Result is one of `problem` with the
    inputs' values in its parameter rows. `progress`: a tqdm bar over simulated time,
    advanced at every segment end and every chunk of output points. Returns the Result with
    ``events``; raises SolverError (with ``partial_result``) on failure.
    """
    original = problem
    data = np.zeros(0)  # input data times inside the run, and the next one's index
    j_data = n_restarts = 0
    if schedule is not None:
        problem, p = schedule.problem, schedule.start_p(p)
        data = schedule.data_times
    hy = _Events(problem, fns)
    ev, D = problem.events, hy.D
    C = slice(len(original.p_values), len(p))  # the input coefficients (empty without)
    t0, t_stop = float(grid.t[0]), float(grid.t[-1])
    # Blocks of rows (one per event point or segment), concatenated at the end.
    rows_t: list[np.ndarray] = []
    rows_x: list[np.ndarray] = []
    rows_z: list[np.ndarray] = []
    rows_d: list[np.ndarray] = []
    rows_c: list[np.ndarray] = []  # input coefficients of each block
    rows_k: list[int] = []  # dynamic state selection: the alternative active in each block
    records: list[EventRecord] = []
    sets = StateSetRun(problem, fns) if problem.state_sets is not None else None

    def row(t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray) -> None:
        rows_t.append(np.array([t], float))
        rows_x.append(np.asarray(x, float).reshape(1, -1))
        rows_z.append(np.asarray(z, float).reshape(1, -1))
        rows_d.append(p[D].reshape(1, -1).copy())
        rows_c.append(p[C].reshape(1, -1).copy())
        rows_k.append(sets.active if sets is not None else 0)

    def block(rows: Rows, p: np.ndarray) -> None:
        if len(rows):
            rows_t.append(rows.t)
            rows_x.append(rows.x)
            rows_z.append(rows.z)
            rows_d.append(np.repeat(p[D].reshape(1, -1), len(rows), axis=0))
            rows_c.append(np.repeat(p[C].reshape(1, -1), len(rows), axis=0))
            rows_k.append(sets.active if sets is not None else 0)

    def new_backend(fns: ProblemFunctions) -> Any:
        return make_backend(fns, solver, p, rtol, atol * fns.problem.x_nominal, max_step,
                            max_steps, dict(solver_options or {}), atol_z=atol)

    backend = new_backend(fns)
    steps_before = 0  # steps of the backends of earlier state sets

    def switch_state_set(t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Dynamic state selection (acausal.solvers.simulation.state_sets): after the event
        # iteration, continue with the best-conditioned alternative if the active one is
        # ill-conditioned, with its own event iteration and segment backend.
        nonlocal hy, ev, problem, fns, backend, steps_before
        while sets is not None and sets.ill_conditioned(p):
            k = sets.active
            j = sets.best(hy.f(t, x, z, p, np.zeros(hy.nf))[0])
            x, z = sets.switch(t, x, z, p, j)
            problem, fns = sets.problem, sets.functions(j)
            hy, ev = _Events(problem, fns), problem.events
            p, z = hy.literal_conditions(t, x, z, p)
            steps_before += int(backend.steps)
            backend = new_backend(fns)
            backend.check = guard
            sets.record(k, j, t, records)
        return x, z, p

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=t_stop - t0, desc=f"simulate {original.name}", unit="s",
                   unit_scale=True)

    def guard() -> None:
        watch.check()
        if bar is not None and rows_t:
            bar.update(float(rows_t[-1][-1]) - t0 - bar.n)
        if max_wall_time is not None and _time.perf_counter() - t_start > max_wall_time:
            raise Guard(f"max_wall_time = {max_wall_time:g} s exceeded",
                        float(rows_t[-1][-1]))

    backend.check = guard
    status, message, failure = "success", "", None
    recent: deque[tuple[float, list[int]]] = deque(maxlen=CHATTER_EVENTS)
    n_state = n_time = 0
    x, z = np.asarray(x0, float), np.asarray(z0, float)
    p = p.copy()
    try:
        with watch:
            flags = hy.flags([hy.i_initial, *hy.samples_at(t0)])
            hy.schedule(t0, x, z, p)
            p, z = hy.literal_conditions(t0, x, z, p)
            x, z, p, changes, term = hy.iterate(t0, x, z, p, flags)
            records.append(EventRecord(t0, "initial", "initial()", changes))
            x, z, p = switch_state_set(t0, x, z, p)
            row(t0, x, z, p)
            hy.check_asserts(t0, x, z, p)
            if term is not None:
                raise _Terminated(term)
            t = t0
            backend.restart(t, x, z, p)
            while t < t_stop:
                guard()
                t_next, sflags, tnames = hy.next_time_event(t, t0)
                t_data = float(data[j_data]) if j_data < len(data) else np.inf
                t_end = min(t_next, t_data, t_stop)
                outs = grid.t[np.searchsorted(grid.t, t, "right"):
                              np.searchsorted(grid.t, t_end, "left")]
                seg = backend.advance(t_end, outs)
                block(seg.rows, p)
                if hy.ev.assert_messages:
                    for tr, xr, zr in zip(seg.rows.t, seg.rows.x, seg.rows.z):
                        hy.check_asserts(float(tr), xr, zr, p)
                t, x, z = seg.t, seg.x, seg.z
                eps = 8 * np.spacing(abs(t) + 1.0)
                at_data = j_data < len(data) and t >= data[j_data] - eps
                pending = None  # the data point's iteration, already run
                if at_data:  # the next piece of the inputs from here on
                    while j_data + 1 < len(data) and t >= data[j_data + 1] - eps:
                        j_data += 1  # (only past a state event's few ulps)
                    p_in, z_in = _next_piece(schedule, fns, j_data, t, x, z, p)
                    j_data += 1
                    n_restarts += 1
                if seg.fired:
                    kind = "state"
                    name = "; ".join(ev.zero_names[k] for k in seg.fired)
                    flags = np.zeros(hy.nf)
                    n_state += 1
                elif t_end == t_next or (at_data and t_next <= t + eps):
                    kind, name = "time", "; ".join(tnames)
                    flags = hy.flags(sflags)
                    n_time += 1
                elif at_data:
                    pending = hy.iterate(t, x, z_in, p_in, np.zeros(hy.nf))
                    if not pending[3] and pending[4] is None:
                        # a restart: nothing discrete depends on this data point
                        p, z = p_in, z_in
                        if t in grid.t:  # an output time: its row, from the right
                            row(t, x, z, p)
                        hy.check_asserts(t, x, z, p)
                        backend.restart(t, x, z, p)
                        continue
                    kind = "time"
                    name = f"input data ({', '.join(schedule.names_at(float(t)))})"
                    n_time += 1
                else:
                    break
                row(t, x, z, p)  # left limit
                hy.check_asserts(t, x, z, p)
                if pending is not None:
                    x, z, p, changes, term = pending
                else:
                    if at_data:
                        p, z = p_in, z_in
                    x, z, p, changes, term = hy.iterate(t, x, z, p, flags)
                records.append(EventRecord(t, kind, name, changes))
                x, z, p = switch_state_set(t, x, z, p)
                row(t, x, z, p)  # right limit
                hy.check_asserts(t, x, z, p)
                if term is not None:
                    raise _Terminated(term)
                if kind == "state":
                    recent.append((t, seg.fired))
                    _check_chattering(problem, recent, t)
                backend.restart(t, x, z, p)
            if not rows_t or rows_t[-1][-1] != t_stop:
                row(t_stop, x, z, p)
            if hy.i_terminal is not None:
                x2, z2, p2, changes, term = hy.iterate(t_stop, x, z, p,
                                                       hy.flags([hy.i_terminal]))
                records.append(EventRecord(t_stop, "terminal", "terminal()", changes))
                if changes:
                    row(t_stop, x2, z2, p2)
                if term is not None:
                    raise _Terminated(term)
    except _Terminated as exc:
        status, message = "terminated", str(exc)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user (Ctrl-C)"
    except Failure as exc:
        status, message, failure = "failed", str(exc), exc
    except Guard as exc:
        status, message, failure = "failed", str(exc), Failure(exc.t, str(exc))
    finally:
        if bar is not None:
            if rows_t:
                bar.update(float(rows_t[-1][-1]) - t0 - bar.n)
            bar.close()
    t_end_wall = _time.perf_counter()
    T = np.concatenate(rows_t) if rows_t else np.zeros(0)
    n = len(T)
    P = np.repeat(p.reshape(1, -1), n, axis=0)
    if n:
        P[:, D] = np.vstack(rows_d).reshape(n, ev.n_d)
    stats = {"steps": int(backend.steps) + steps_before,
             "rhs_evaluations": int(getattr(backend, "nfev", 0)),
             "jacobian_evaluations": 0, "error_test_failures": 0, "nonlinear_iterations": 0}
    stats.update(backend.counters() if hasattr(backend, "counters") else {})
    stats |= {"n_chunks": 0, "solver": solver, "rtol": rtol, "atol": atol,
             "wall_time": t_end_wall - t_start, "initialization_time": t_init - t_start,
             "integration_time": t_end_wall - t_init, "integrators_built": 0,
             "status": status, "state_events": n_state, "time_events": n_time,
             "events": len(records)}
    if n and rows_c and C.stop > C.start:
        P[:, C] = np.vstack(rows_c).reshape(n, C.stop - C.start)
    base = p.copy()
    base[D] = ev.d_start
    if schedule is not None:  # the Result is one of the original problem
        stats["input_restarts"] = n_restarts
        schedule.last_p = p.copy()
        problem, fns = original, get_functions(original)
        P, base = schedule.original_rows(T, P), base[:C.start]
    if sets is not None:  # rows in the layouts of several alternatives
        stats["state_set_switches"] = sets.switches
        result = sets.result(T, rows_x, rows_z, rows_k, P, base, stats=stats,
                             initialization=info, status=status, message=message,
                             events=records)
    else:
        X = np.vstack(rows_x).reshape(n, problem.n_x) if rows_t else np.zeros((0, problem.n_x))
        Z = np.vstack(rows_z).reshape(n, problem.n_z) if rows_t else np.zeros((0, problem.n_z))
        result = Result(problem, fns, T, X, Z, base, stats=stats,
                        initialization=info, status=status, message=message, p_rows=P,
                        events=records)
    if failure is not None:
        t_fail = float(failure.t)
        raise SolverError(
            f"{solver} failed at t = {t_fail:.6g} while simulating {problem.name} from "
            f"{t0:g} to {t_stop:g}: {message}. The partial result up to t = "
            f"{T[-1] if n else t0:.6g} is in err.partial_result.", time=t_fail,
            solver=solver, solver_message=message, partial_result=result)
    return result


def _next_piece(schedule: InputSchedule, fns: ProblemFunctions, j: int, t: float,
                x: np.ndarray, z: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The parameter vector of the input piece that starts at the data time
    ``schedule.data_times[j]`` (reached at `t`; the discrete entries of `p` kept) and the
    algebraic variables consistent with it at ``(t, x)``, re-solved from `z`."""
    e = schedule.edges
    n_p = len(schedule.original.p_values)
    p_new = schedule.segment_p(p[:n_p], float(e[j + 1]), float(e[j + 2]))
    if not fns.nz:
        return p_new, z
    with np.errstate(all="ignore"):
        z_new = np.asarray(fns.z_solver(z, float(t), x, p_new)).ravel()
    if not np.all(np.isfinite(z_new)):
        names = ", ".join(schedule.names_at(float(e[j + 1]))) or "an input"
        raise Failure(float(t), "no consistent algebraic variables after the data point of "
                      f"{names} at t = {float(e[j + 1]):g}", torn=True)
    return p_new, z_new


def _check_chattering(problem: DAEProblem, recent: deque[tuple[float, list[int]]],
                      t: float) -> None:
    """SolverError when the last CHATTER_EVENTS state events lie within the window."""
    if len(recent) < CHATTER_EVENTS or t - recent[0][0] > CHATTER_WINDOW * (1 + abs(t)):
        return
    counts = Counter(k for _, fired in recent for k in fired)
    k = counts.most_common(1)[0][0]
    name = problem.events.zero_names[k]
    raise SolverError(
        f"chattering at t = {t:.12g} in {problem.name}: {CHATTER_EVENTS} state events "
        f"within {t - recent[0][0]:.3g} s, zero crossing {name!r} fires repeatedly (Zeno "
        "behaviour or a switch without hysteresis; add hysteresis or a mode that holds)",
        time=t, variables=[name])
