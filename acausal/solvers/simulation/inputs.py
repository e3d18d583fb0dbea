"""Top-level inputs given as time series: ``simulate(..., inputs={"u": (t, values)})``.

A top-level input (an ``Input`` of the top model left unconnected) is an entry of the
parameter vector (:attr:`DAEProblem.inputs <acausal.problem.DAEProblem>`): held constant
unless it is given here as data. How a data series enters the integration:

* **Piecewise polynomials.** Between two consecutive breakpoints (the data times of every
  given input, merged) each input is one polynomial of time,
  ``u(t) = c0 + c1 s + c2 s^2 + c3 s^3`` with ``s = t - t_k`` (``"hold"``: ``c0`` only;
  ``"linear"``: up to ``c1``; ``"cubic"``: scipy's not-a-knot ``CubicSpline``). A derived
  problem (:func:`input_problem`) replaces each given input of the equations by that
  polynomial, with ``t_k, c0 .. c3`` as five new parameters per input. It depends only
  on which inputs are given: one derived problem, and so one set of CasADi functions and
  integrators, serves any data, any number of samples and every interpolation, for
  repeated runs and sweeps alike (cached on the original problem).
* **Segments.** The run is integrated segment by segment between the breakpoints inside
  ``(start_time, stop_time)`` (:func:`run_segments`); each segment is a fresh integrator
  start with that segment's coefficients. Inside a segment the input is a polynomial, so
  the integrator never meets a kink or a jump: even an internal step that overshoots the
  segment end (IDAS and CVODES interpolate back to it) only sees the smooth continuation
  of that polynomial, and the next segment restarts from the state reached there (the
  algebraic variables re-solved with the new input values). The accuracy is the
  integrator's ``rtol`` in every segment, wherever the data times fall.
* **Outside the data** each input holds its first and last value.
* **Results.** The :class:`~acausal.solvers.Result` is one of the original problem, with
  one parameter vector per output row that holds the input values at that time
  (``result["u"]`` is the interpolated input). At a data time the row holds the value
  from the right (``"hold"``: the new sample), and the algebraic variables consistent
  with it.

* **Hybrid models** (``problem.events``): the derived problem carries the events too, the
  input replaced by its polynomial in the zero crossings, the updates and the assertions.
  The hybrid driver (:func:`~acausal.solvers.simulation.events.run_hybrid`) stops at every
  data time as at a time event and restarts there with the next coefficients; the event
  iteration runs there only if its first step changes something (an input jump across a
  relation, e.g. a relay on the input), and only then is the data time an event with
  left and right limits (see ``docs/inputs.md``). Dynamic state selection
  (``problem.state_sets``) does not take input series (OptionError).
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.errors import OptionError, close_names, did_you_mean
from acausal.solvers.simulation.diagnose import Failure
from acausal.solvers.simulation.grid import Grid, Run

if TYPE_CHECKING:
    from acausal.problem import DAEProblem
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["INTERPOLATIONS", "InputSeries", "InputSchedule", "parse_inputs", "input_problem",
           "run_segments", "read_inputs_csv"]

#: The interpolations of ``simulate(input_interpolation=...)``.
INTERPOLATIONS = ("linear", "hold", "cubic")

#: Coefficients per input in the derived problem: the segment origin ``t_k`` and c0 .. c3.
N_COEF = 5


@dataclass
class InputSeries:
    """The samples of one input and how they are interpolated."""

    name: str
    t: np.ndarray
    v: np.ndarray
    interpolation: str

    def __post_init__(self) -> None:
        self._spline = None
        if self.interpolation == "cubic" and len(self.t) > 2:
            from scipy.interpolate import CubicSpline

            self._spline = CubicSpline(self.t, self.v)  # not-a-knot ends

    def coefficients(self, t_mid: float) -> np.ndarray:
        """``(t_k, c0, c1, c2, c3)`` of the polynomial that holds around `t_mid` (a time
        strictly between two breakpoints)."""
        t, v = self.t, self.v
        k = int(np.searchsorted(t, t_mid, side="right")) - 1
        if k < 0:
            return np.array([t[0], v[0], 0.0, 0.0, 0.0])
        if k >= len(t) - 1:
            return np.array([t[-1], v[-1], 0.0, 0.0, 0.0])
        if self.interpolation == "hold":
            return np.array([t[k], v[k], 0.0, 0.0, 0.0])
        if self._spline is None:  # linear (and a cubic through two points)
            return np.array([t[k], v[k], (v[k + 1] - v[k]) / (t[k + 1] - t[k]), 0.0, 0.0])
        c = self._spline.c[:, k]  # highest power first, in s = t - t[k]
        return np.array([t[k], c[3], c[2], c[1], c[0]])

    def values(self, time: np.ndarray) -> np.ndarray:
        """The input at `time` (from the right at a data time; end values outside)."""
        time = np.asarray(time, float)
        t, v = self.t, self.v
        if self.interpolation == "hold":
            k = np.clip(np.searchsorted(t, time, side="right") - 1, 0, len(t) - 1)
            return v[k]
        if self._spline is None:
            return np.interp(time, t, v)
        return np.asarray(self._spline(np.clip(time, t[0], t[-1])), float)


def _as_pair(name: str, data: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(times, values)`` of one input given as a pair of sequences or a pandas Series."""
    if hasattr(data, "index") and hasattr(data, "to_numpy") and not hasattr(data, "columns"):
        t_raw, v_raw = data.index.to_numpy(), data.to_numpy()
    elif isinstance(data, (tuple, list)) and len(data) == 2:
        t_raw, v_raw = data
    else:
        raise OptionError(f"input {name!r}: give (times, values) or a pandas Series indexed "
                          f"by time, got {type(data).__name__}")
    try:
        t = np.asarray(t_raw, dtype=float)
        v = np.asarray(v_raw, dtype=float)
    except (TypeError, ValueError):
        raise OptionError(f"input {name!r}: times and values must be real numbers") from None
    if t.ndim != 1 or v.ndim != 1:
        raise OptionError(f"input {name!r}: times and values must be one-dimensional, got "
                          f"shapes {t.shape} and {v.shape}")
    if len(t) != len(v):
        raise OptionError(f"input {name!r}: {len(t)} times but {len(v)} values")
    if len(t) == 0:
        raise OptionError(f"input {name!r}: no samples")
    for what, arr in (("times", t), ("values", v)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise OptionError(f"input {name!r}: {what} contain NaN or infinity (sample "
                              f"{int(bad[0])} of {len(arr)})")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise OptionError(f"input {name!r}: times must be strictly increasing, but sample "
                          f"{k + 1} (t = {t[k + 1]:g}) follows t = {t[k]:g}")
    return t, v


def parse_inputs(problem: DAEProblem, inputs: Any, interpolation: str = "linear",
                 params: Mapping[str, Any] | None = None) -> list[InputSeries]:
    """Check `inputs` (a mapping of input name to ``(times, values)`` or pandas Series,
    a pandas DataFrame indexed by time with one column per input, or one Series named
    after its input) against `problem`.

    Raises
    ------
    OptionError
        An unknown interpolation, an unknown name (with close matches), a parameter that is
        not a top-level input, a name also given in `params`, non-increasing times, NaN
        data, or times and values of different lengths; each naming the input.
    """
    kind = str(interpolation).lower()
    if kind not in INTERPOLATIONS:
        raise OptionError(f"unknown input_interpolation {interpolation!r} (one of "
                          f"{', '.join(INTERPOLATIONS)})")
    if hasattr(inputs, "columns") and hasattr(inputs, "index"):  # a pandas DataFrame
        items = [(str(c), inputs[c]) for c in inputs.columns]
    elif hasattr(inputs, "index") and hasattr(inputs, "to_numpy"):  # a named pandas Series
        if getattr(inputs, "name", None) is None:
            raise OptionError("a pandas Series given as inputs= needs a name: the input it "
                              "drives (or pass {name: series})")
        items = [(str(inputs.name), inputs)]
    elif isinstance(inputs, Mapping):
        items = [(str(k), d) for k, d in inputs.items()]
    else:
        raise OptionError("inputs must be a dict of input name to (times, values) or pandas "
                          f"Series, or a pandas DataFrame indexed by time; got "
                          f"{type(inputs).__name__}")
    out = []
    for name, data in items:
        if name not in problem.inputs:
            if name in problem.p_names:
                raise OptionError(f"{name!r} is a parameter of {problem.name}, not a top-level "
                                  "input: set it with params=, or give one of the inputs "
                                  f"({', '.join(problem.inputs) or 'none'})")
            close = close_names(name, problem.inputs)
            hint = f"; {did_you_mean(close)}" if close else ""
            raise OptionError(f"{problem.name} has no top-level input {name!r}{hint} (inputs: "
                              f"{', '.join(problem.inputs) or 'none'})")
        if params and name in params:
            raise OptionError(f"input {name!r} is given both in params= (a constant) and in "
                              "inputs= (a time series): give it once")
        t, v = _as_pair(name, data)
        out.append(InputSeries(name, t, v, kind))
    return out


def input_problem(problem: DAEProblem, names: list[str]) -> DAEProblem:
    """The problem with the inputs `names` replaced by piecewise polynomials of time whose
    coefficients are new parameters (see the module docstring); cached on `problem`."""
    from acausal.problem import DAEProblem

    key = ("input_problem", tuple(names))
    with problem._lock:
        derived = problem._cache.get(key)
    if derived is not None:
        return derived
    P = problem
    coef = ca.SX.sym("input_coefficients", N_COEF * len(names))
    olds, news, new_names = [], [], []
    for i, name in enumerate(names):
        s, c0, c1, c2, c3 = (coef[N_COEF * i + j] for j in range(N_COEF))
        tau = P.t - s
        olds.append(P.p[P.p_names.index(name)])
        news.append(c0 + tau * (c1 + tau * (c2 + tau * c3)))
        new_names += [f"{name}#t_k", f"{name}#c0", f"{name}#c1", f"{name}#c2", f"{name}#c3"]
    old, new = ca.vertcat(*olds), ca.vertcat(*news)
    keys = list(P.outputs)
    outs = ca.vertcat(*P.outputs.values()) if keys else ca.SX(0, 1)
    ode, alg, ie, outs = ca.substitute([P.ode, P.alg, P.initial_equations, outs], [old], [new])
    events = None
    if P.events is not None:  # the same discrete part, seeing the input polynomials
        exprs = P.events.expressions()
        events = P.events.with_expressions(
            [exprs[0], *ca.substitute([ca.SX(e) for e in exprs[1:]], [old], [new])])
    n_new = N_COEF * len(names)
    derived = DAEProblem(
        t=P.t, x=P.x, z=P.z, p=ca.vertcat(P.p, coef), ode=ode, alg=alg,
        x_names=P.x_names, z_names=P.z_names, p_names=P.p_names + new_names,
        p_values=np.concatenate([P.p_values, np.zeros(n_new)]), x_start=P.x_start,
        z_start=P.z_start, outputs={k: outs[j] for j, k in enumerate(keys)}, fixed=P.fixed,
        initial_equations=ie, xdot=P.xdot, guesses=P.guesses,
        inputs=[n for n in P.inputs if n not in names], residual_names=P.residual_names,
        block_of_z=P.block_of_z, initial_equation_names=P.initial_equation_names,
        name=P.name, p_min=np.concatenate([P.p_min, np.full(n_new, -np.inf)]),
        p_max=np.concatenate([P.p_max, np.full(n_new, np.inf)]), x_nominal=P.x_nominal,
        units=P.units, bounds=P.bounds, events=events)
    with problem._lock:
        return problem._cache.setdefault(key, derived)


class InputSchedule:
    """The segments of one run with input series and the parameters of each.

    Parameters
    ----------
    problem : DAEProblem
        The original problem (continuous or hybrid; not with ``state_sets``).
    series : list of InputSeries
        From :func:`parse_inputs`.
    grid : Grid
        The output grid of the run: breakpoints within ``1e-9`` output intervals of an
        output time are moved onto it, and of each other merged (no segments of
        rounding-error length).
    """

    def __init__(self, problem: DAEProblem, series: list[InputSeries], grid: Grid) -> None:
        if problem.state_sets is not None:
            raise OptionError(f"{problem.name} uses dynamic state selection (alternative "
                              "state sets): input time series (inputs=) are not supported "
                              "with it; give the inputs as constants with params=, or drive "
                              "the model with a signal source component")
        self.original = problem
        self.series = series
        self.problem = input_problem(problem, [s.name for s in series])
        self.index = [problem.p_names.index(s.name) for s in series]
        t0, t1 = float(grid.t[0]), float(grid.t[-1])
        tol = 1e-9 * grid.dt
        data = np.unique(np.concatenate([s.t for s in series]))
        data = data[(data > t0 + tol) & (data < t1 - tol)]
        j = np.clip(np.searchsorted(grid.t, data), 1, len(grid.t) - 1)
        for jj in (j - 1, j):  # snap onto output times close by
            near = np.abs(grid.t[jj] - data) <= tol
            data[near] = grid.t[jj][near]
        edges = np.unique(np.concatenate([[t0], data, [t1]]))
        # data times of several inputs within rounding of each other: one segment edge
        keep = np.concatenate([[True], np.diff(edges) > tol])
        self._tol = tol
        #: segment edges: start, breakpoints, stop
        self.edges = edges[keep]

    @property
    def data_times(self) -> np.ndarray:
        """The breakpoints strictly inside the run (the edges without start and stop)."""
        return self.edges[1:-1]

    def names_at(self, t: float) -> list[str]:
        """The inputs with a sample at the breakpoint `t` (within the merging tolerance
        of :attr:`edges`; a breakpoint snapped onto an output time still names them)."""
        tol = self._tol + 8 * np.spacing(abs(t) + 1.0)
        return [s.name for s in self.series if np.any(np.abs(s.t - t) <= tol)]

    def original_rows(self, time: np.ndarray, P: np.ndarray) -> np.ndarray:
        """The original problem's parameter vectors of rows `P` of the derived problem's
        (shape ``(len(time), n_p + 5 n_inputs)``): each input its polynomial at that row's
        time with that row's coefficients (at an event the left limit holds the previous
        piece, the right limit the next)."""
        n_p = len(self.original.p_values)
        P = np.asarray(P, float).reshape(len(time), -1)
        rows = P[:, :n_p].copy()
        tau0 = np.asarray(time, float)
        for i, k in enumerate(self.index):
            c = P[:, n_p + N_COEF * i:n_p + N_COEF * (i + 1)]
            tau = tau0 - c[:, 0]
            rows[:, k] = c[:, 1] + tau * (c[:, 2] + tau * (c[:, 3] + tau * c[:, 4]))
        return rows

    def segment_p(self, p: np.ndarray, a: float, b: float) -> np.ndarray:
        """The derived problem's parameter vector on the segment ``[a, b]`` (`p`: the
        original problem's)."""
        mid = 0.5 * (a + b)
        coef = [s.coefficients(mid) for s in self.series]
        return np.concatenate([p, *coef])

    def start_p(self, p: np.ndarray) -> np.ndarray:
        """The derived parameter vector of the first segment (for the initialization;
        also :attr:`last_p` until the first segment runs)."""
        self.last_p = self.segment_p(p, float(self.edges[0]), float(self.edges[1]))
        return self.last_p

    def p_rows(self, p: np.ndarray, time: np.ndarray) -> np.ndarray:
        """The original parameter vector at every output time, shape ``(len(time), n_p)``,
        with the inputs' values there."""
        rows = np.repeat(np.asarray(p, float).reshape(1, -1), len(time), axis=0)
        for k, s in zip(self.index, self.series):
            rows[:, k] = s.values(time)
        return rows


def _pieces(sub: np.ndarray, i0: int, grid: Grid, split: bool) -> list[Grid]:
    """The sub-grids of one segment (times `sub`, whose first output time has index `i0`
    in `grid` where `sub` starts before it). With `split`, the segment is cut at its first
    and last output time, so that every piece is a uniform grid (a CasADi integrator of
    one interval, or of the output interval, serves all segments instead of one built per
    segment)."""
    if not split or len(sub) <= 3:
        if split:
            return [Grid(sub[k:k + 2].copy(), float(sub[k + 1] - sub[k]), 1)
                    for k in range(len(sub) - 1)]
        return [Grid(sub, float(sub[-1] - sub[0]) / max(1, len(sub) - 1), 0)]
    inner = sub[1:-1]
    n_uni = max(0, min(len(inner) - 1, grid.n_uniform - i0))
    out = [Grid(sub[:2].copy(), float(sub[1] - sub[0]), 1),
           Grid(inner.copy(), grid.dt, n_uni),
           Grid(sub[-2:].copy(), float(sub[-1] - sub[-2]), 1)]
    return out


def run_segments(schedule: InputSchedule, fns: ProblemFunctions, grid: Grid,
                 x0: np.ndarray, z0: np.ndarray, p: np.ndarray, run: Run,
                 integrate: Callable[[Grid, np.ndarray, np.ndarray, np.ndarray, Run], None],
                 split: bool) -> None:
    """Integrate segment by segment between the breakpoints of `schedule`, filling `run`.

    `integrate(grid, x0, z0, p, run)` is the runner of one piece (for the derived
    problem, whose functions are `fns`; `p` the original parameter vector). At each
    breakpoint the algebraic variables are re-solved with the next segment's input values
    (a Failure if they have no solution there). ``schedule.last_p`` is the parameter vector
    of the segment reached last (for the diagnosis of a failure).
    """
    tg = grid.t
    edges = schedule.edges
    x, z = np.asarray(x0, float).copy(), np.asarray(z0, float).copy()
    for a, b in zip(edges[:-1], edges[1:]):
        pa = schedule.segment_p(p, float(a), float(b))
        schedule.last_p = pa
        if a > edges[0] and fns.nz:  # consistent z with the new input values
            with np.errstate(all="ignore"):
                znew = np.asarray(fns.z_solver(z, float(a), x, pa)).ravel()
            if not np.all(np.isfinite(znew)):
                raise Failure(float(a), "no consistent algebraic variables after the input "
                              f"data point at t = {a:g}", torn=True)
            z = znew
            ja = int(np.searchsorted(tg, a))
            if ja < len(tg) and tg[ja] == a and run.Z is not None:
                run.Z[ja] = z  # the row at a data time: from the right
        lo, hi = int(np.searchsorted(tg, a, "right")), int(np.searchsorted(tg, b, "left"))
        sub = np.concatenate([[a], tg[lo:hi], [b]])
        for g in _pieces(sub, lo, grid, split):
            piece = Run(fns, g, x, z, run.Z is not None)
            try:
                integrate(g, x, z, pa, piece)
            finally:
                _merge(run, piece, g, tg)
            x = piece.X[-1].copy()
            if piece.Z is not None:
                z = piece.Z[-1].copy()
            elif fns.nz:  # ODE forms: a fresh guess of z for the next piece
                with np.errstate(all="ignore"):
                    znew = np.asarray(fns.z_solver(z, float(g.t[-1]), x, pa)).ravel()
                if np.all(np.isfinite(znew)):
                    z = znew


def _merge(run: Run, piece: Run, g: Grid, tg: np.ndarray) -> None:
    """Copy the rows of `piece` that are output times of the run, and its statistics."""
    n = piece.reached
    if n:
        t = g.t[1:n + 1]
        j = np.searchsorted(tg, t)
        ok = (j < len(tg)) & (tg[np.minimum(j, len(tg) - 1)] == t)
        run.X[j[ok]] = piece.X[1:n + 1][ok]
        if run.Z is not None and piece.Z is not None:
            run.Z[j[ok]] = piece.Z[1:n + 1][ok]
        if ok.any():
            run.reached = max(run.reached, int(j[ok][-1]))
    for k, v in piece.stats.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            run.stats[k] = run.stats.get(k, 0) + v


def polish_rows(fns: ProblemFunctions, time: np.ndarray, X: np.ndarray, P: np.ndarray,
                Z: np.ndarray) -> np.ndarray:
    """:meth:`ProblemFunctions.polish_z` with one parameter vector per row (`P`, shape
    ``(n, n_p)``, original problem): z re-solved at every output point from `Z`."""
    return fns.polish_z(time, X, P, Z)


def z_rows(fns: ProblemFunctions, time: np.ndarray, X: np.ndarray, P: np.ndarray,
           z0: np.ndarray) -> np.ndarray:
    """z along the trajectory with one parameter vector per row, each point solved from
    the previous solution (NaN where there is none)."""
    n = len(time)
    out = np.full((n, fns.nz), np.nan)
    guess = np.asarray(z0, float)
    for j in range(n):
        with np.errstate(all="ignore"):
            zj = np.asarray(fns.z_solver(guess, float(time[j]), X[j], P[j])).ravel()
        out[j] = zj
        if np.all(np.isfinite(zj)):
            guess = zj
    return out


def read_inputs_csv(path: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Input series from a CSV file: a header row, the first column time, every other
    column one input named by its header (``acausal simulate --inputs``).

    Raises
    ------
    OptionError
        A missing file, no header or no input column, a cell that is not a number (named
        by row and column).
    """
    path = Path(path)
    try:
        with path.open(newline="") as fh:
            rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
    except OSError as err:
        raise OptionError(f"--inputs {str(path)!r}: cannot read it ({err.strerror})") from None
    if len(rows) < 2 or len(rows[0]) < 2:
        raise OptionError(f"--inputs {str(path)!r}: needs a header row (time, then one "
                          "column per input) and at least one data row")
    header = [h.strip() for h in rows[0]]
    data = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise OptionError(f"--inputs {str(path)!r}: line {i} has {len(row)} cells, the "
                              f"header {len(header)}")
        for j, cell in enumerate(row):
            try:
                data[i - 2, j] = float(cell)
            except ValueError:
                raise OptionError(f"--inputs {str(path)!r}: line {i}, column {header[j]!r}: "
                                  f"{cell!r} is not a number") from None
    return {name: (data[:, 0].copy(), data[:, j].copy())
            for j, name in enumerate(header) if j > 0}
