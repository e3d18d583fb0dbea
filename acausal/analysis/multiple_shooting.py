"""Multiple shooting for :func:`~acausal.analysis.estimation.estimate`.

The record is split into segments at sample times ``t_0 < t_1 < ... < t_M``. Segment 0
starts from the model's initialization with the parameters ``theta`` (as in single
shooting); segment ``k >= 1`` starts at ``t_k`` from a free state ``s_k``, an extra unknown
of the fit. The residual vector stacks

* the data residuals ``sqrt(w) (y_model(t_i) - y_data(t_i))`` of every sample, each taken
  from the segment that contains it (a sample at a segment boundary belongs to the segment
  that starts there), and
* the continuity residuals ``sqrt(c_k) (x_k(t_(k+1); theta, s_k) - s_(k+1)) / x_nominal``: the
  defect between the end state of one segment and the start state of the next, in units of
  each state's nominal value.

Their Jacobian is exact: one integration per segment with forward sensitivities seeded by
the parameters and by an identity block for the segment's start state
(:func:`~acausal.analysis.sensitivities.integrate_sensitivities`); the algebraic variables
at a segment start follow from the state (:func:`~acausal.analysis.sensitivities.
consistent_start`). The Jacobian is block-sparse (each segment touches ``theta``, its own
start state and the next one) and small enough here to be handled dense.

Why: single shooting integrates the whole record from the start for every iterate, so a
poor guess (a wrong frequency, a friction level that sticks where the data slide) gives a
trajectory that has left the data after a few periods, and the cost function is full of
local minima. With segments, each trajectory only has to follow the data for one segment,
the start states are taken from the measurements where states are measured, and the
continuity defects are closed as the fit converges (Bock's multiple shooting for parameter
estimation).

The weight of the continuity residuals ``c_k = continuity_weight * c_0 * n_k``: ``n_k`` the
samples of segment ``k``, ``c_0`` the mean over the outputs of ``weight * variance`` of the
data (1 with the default weights), so that a defect of one nominal value costs as much as a
model that misses the data by their spread over the whole segment. The penalty leaves small
defects at its optimum; :func:`~acausal.analysis.estimation.estimate` therefore finishes by
single shooting from the multiple-shooting parameters (``polish``), which closes them
exactly, and takes its statistics from the single-shooting Jacobian (the covariance of the
parameters when the trajectory is continuous).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.analysis.sensitivities import (
    consistent_start,
    integrate_sensitivities,
    output_sensitivities,
    trajectory_sensitivities,
)
from acausal.errors import OptionError, SolverError

if TYPE_CHECKING:
    from acausal.problem import DAEProblem

__all__ = ["Segments", "segment_layout", "measured_states", "MultipleShootingFit"]


@dataclass
class Segments:
    """Where the segments start and end, as row indices of the integration grid ``times``
    (``bounds[0] = 0``, ``bounds[-1] = len(times) - 1``)."""

    bounds: np.ndarray

    @property
    def count(self) -> int:
        """Number of segments."""
        return len(self.bounds) - 1


def segment_layout(times: np.ndarray, segments: int | Sequence[float], nx: int) -> Segments:
    """Segments of the grid `times`: ``segments`` of them with equal numbers of samples
    (the rest in the last one), or starting at the given times (each rounded to the nearest
    sample time; the first segment always starts at ``times[0]``)."""
    n = len(times) - 1
    if isinstance(segments, (int, np.integer)) and not isinstance(segments, bool):
        m = int(segments)
        if m < 1:
            raise OptionError(f"estimate: segments must be >= 1, got {m}")
        if m > n // 2:
            raise OptionError(f"estimate: {m} segments of {n + 1} samples leave fewer than "
                              "two samples per segment")
        step = n // m
        bounds = np.array([k * step for k in range(m)] + [n])
    else:
        try:
            starts = np.asarray([float(t) for t in segments])
        except (TypeError, ValueError):
            raise OptionError("estimate: segments must be a number of segments or a list of "
                              f"segment start times, got {segments!r}") from None
        if starts.size and (starts.min() < times[0] or starts.max() >= times[-1]):
            raise OptionError(f"estimate: segment start times must lie in [{times[0]:g}, "
                              f"{times[-1]:g}), got {starts.min():g} .. {starts.max():g}")
        rows = sorted(int(np.argmin(np.abs(times - t))) for t in starts)
        bounds = np.array(sorted(set(rows) | {0}) + [n])
        if len(set(rows)) < len(rows) or np.any(np.diff(bounds) < 2):
            raise OptionError("estimate: two segment starts (or a start and an end of the "
                              "record) are less than two samples apart")
    if nx == 0 and len(bounds) > 2:
        raise OptionError("estimate: multiple shooting needs a model with states")
    return Segments(bounds)


def measured_states(problem: DAEProblem, outputs: Sequence[str]) -> dict[int, int]:
    """``{state index: output column}`` for the measured outputs that are states (their
    expression is the state itself): their data start the segments."""
    out: dict[int, int] = {}
    for j, name in enumerate(outputs):
        expr = problem.outputs[name]
        for k in range(problem.n_x):
            if ca.is_equal(expr, problem.x[k]):
                out.setdefault(k, j)
                break
    return out


class MultipleShootingFit:
    """Residuals and exact Jacobian of the multiple-shooting problem of the module docstring
    for ``scipy.optimize.least_squares``.

    The unknowns are ``u = [theta, sigma_1, ..., sigma_(M-1)]`` with the start states scaled
    by the states' nominal values (``s_k = x_nominal * sigma_k``)."""

    def __init__(self, problem: DAEProblem, p_base: np.ndarray, p_index: list[int],
                 outputs: list[str], times: np.ndarray, Y: np.ndarray, sqw: np.ndarray,
                 mask: np.ndarray, first: int, layout: Segments, continuity_weight: float,
                 solver: str, rtol: float, atol: float,
                 progress: Callable[[str], None] | None = None) -> None:
        if not continuity_weight > 0 or not np.isfinite(continuity_weight):
            raise OptionError(f"estimate: continuity_weight must be a positive number, got "
                              f"{continuity_weight!r}")
        self.P, self.p_base, self.p_index = problem, p_base, p_index
        self.outputs, self.times, self.Y, self.sqw = outputs, times, Y, sqw
        self.mask, self.first, self.layout = mask, first, layout
        self.solver, self.rtol, self.atol = solver, rtol, atol
        self.progress = progress
        self.n = len(p_index)
        self.nx = problem.n_x
        self.scale = np.asarray(problem.x_nominal, float)
        self.n_cont = (layout.count - 1) * self.nx
        spread = np.array([np.nanvar(Y[:, j]) if mask[:, j].sum() > 1 else 1.0
                           for j in range(Y.shape[1])])
        c0 = float(np.mean(sqw[0] ** 2 * np.where(spread > 0, spread, 1.0)))
        counts = np.diff(layout.bounds)
        self.sqc = np.sqrt(continuity_weight * c0 * counts[:-1])  # per boundary 1..M-1
        self.runs = 0
        self._memo: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._z_guess: dict[int, np.ndarray] = {}

    @property
    def size(self) -> int:
        """Number of unknowns."""
        return self.n + self.n_cont

    def start_values(self, theta: np.ndarray, data_starts: bool = True) -> np.ndarray:
        """The unknowns' start: `theta`, and the segment start states from one simulation
        at `theta`, replaced by the data where a state is measured (and the sample is)."""
        P, b = self.P, self.layout.bounds
        p = self.p_base.copy()
        p[self.p_index] = theta
        if self.layout.count == 1:
            return np.asarray(theta, float).copy()
        X, Z, _, _, _ = trajectory_sensitivities(P, self.times[b], p, [], (),
                                                 solver=self.solver, rtol=self.rtol,
                                                 atol=self.atol, warn_assumed=False)
        starts = X[1:-1].copy()
        if data_starts:
            for k, j in measured_states(P, self.outputs).items():
                rows = b[1:-1] - self.first
                ok = (rows >= 0) & self.mask[np.clip(rows, 0, None), j]
                starts[ok, k] = self.Y[rows[ok], j]
        for m in range(1, self.layout.count):
            self._z_guess[m] = Z[m]
        return np.concatenate([theta, (starts / self.scale).ravel()])

    def split(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``theta`` and the start states ``(M - 1, nx)`` (unscaled) of the unknowns `u`."""
        theta = np.asarray(u[:self.n], float)
        states = np.asarray(u[self.n:], float).reshape(-1, self.nx) * self.scale
        return theta, states

    def evaluate(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Residuals (data rows, then continuity rows), their Jacobian, and the continuity
        defects ``(M - 1, nx)`` in nominal units."""
        key = np.asarray(u, float).tobytes()
        if key in self._memo:
            return self._memo[key]
        P, b, n, nx = self.P, self.layout.bounds, self.n, self.nx
        theta, starts = self.split(u)
        p = self.p_base.copy()
        p[self.p_index] = theta
        P.check_structure(p, "estimate")
        n_out = len(self.outputs)
        n_rows = len(self.Y)
        values = np.empty((n_rows, n_out))
        jac = np.zeros((n_rows, n_out, self.size))
        defects = np.zeros((self.layout.count - 1, nx))
        cont_jac = np.zeros((self.n_cont, self.size))
        for m in range(self.layout.count):
            lo, hi = int(b[m]), int(b[m + 1])
            t_seg = self.times[lo:hi + 1]
            if m == 0:
                X, Z, SX, SZ, _ = trajectory_sensitivities(
                    P, t_seg, p, self.p_index, (), solver=self.solver, rtol=self.rtol,
                    atol=self.atol, warn_assumed=self.runs == 0)
                Sp = np.zeros((P.n_p, n))
                Sp[self.p_index, np.arange(n)] = 1.0
                cols = np.arange(n)
            else:
                nth = n + nx
                Sp = np.zeros((P.n_p, nth))
                Sp[self.p_index, np.arange(n)] = 1.0
                Sx0 = np.zeros((nx, nth))
                Sx0[:, n:] = np.diag(self.scale)  # d s_k / d sigma_k
                x0 = starts[m - 1]
                z0, Sz0 = consistent_start(P, float(t_seg[0]), x0, p, Sx0, Sp,
                                           self._z_guess.get(m))
                X, Z, SX, SZ, _ = integrate_sensitivities(
                    P, t_seg, p, x0, z0, Sx0, Sz0, Sp, solver=self.solver, rtol=self.rtol,
                    atol=self.atol)
                self._z_guess[m] = z0
                c0 = n + (m - 1) * nx
                cols = np.concatenate([np.arange(n), np.arange(c0, c0 + nx)])
            vals, dy = output_sensitivities(P, self.outputs, t_seg, X, Z, p, SX, SZ, Sp)
            # data rows of this segment: grid rows lo .. hi-1 (hi too for the last one)
            last = hi + 1 if m == self.layout.count - 1 else hi
            g = np.arange(lo, last)
            keep = g >= self.first
            rows = g[keep] - self.first
            values[rows] = vals[:len(g)][keep]
            jac[np.ix_(rows, np.arange(n_out), cols)] = dy[:len(g)][keep]
            if m < self.layout.count - 1:
                r0 = m * nx
                defects[m] = (X[-1] - starts[m]) / self.scale
                block = SX[-1] / self.scale[:, None] * self.sqc[m]
                cont_jac[r0:r0 + nx, cols] += block
                idx = np.arange(nx)
                cont_jac[r0 + idx, n + m * nx + idx] -= self.sqc[m]
        self.runs += 1
        res_data = ((values - np.nan_to_num(self.Y)) * self.sqw)[self.mask]
        J_data = (jac * self.sqw[:, :, None])[self.mask]
        res = np.concatenate([res_data, (defects * self.sqc[:, None]).ravel()])
        J = np.vstack([J_data, cont_jac])
        if self.progress is not None:
            self.progress(f"cost {0.5 * float(res @ res):.6g}, largest continuity defect "
                          f"{float(np.abs(defects).max()) if defects.size else 0.0:.3g}")
        self._memo.clear()
        self._memo[key] = (res, J, defects)
        return self._memo[key]

    def fun(self, u: np.ndarray) -> np.ndarray:
        """The residuals (a large constant where a segment cannot be integrated, so that
        the trust region shrinks back)."""
        try:
            return self.evaluate(u)[0]
        except SolverError:
            return np.full(int(self.mask.sum()) + self.n_cont, 1e10)

    def jac(self, u: np.ndarray) -> np.ndarray:
        """The exact Jacobian of :meth:`fun`."""
        return self.evaluate(u)[1]


def fit_multiple_shooting(ms: MultipleShootingFit, guess: np.ndarray, lower: np.ndarray,
                          upper: np.ndarray, max_nfev: int, options: dict[str, Any]
                          ) -> tuple[Any, dict[str, Any]]:
    """``least_squares`` on the multiple-shooting residuals from `guess`; the scipy result
    and a summary (segments, evaluations, largest defect at the end)."""
    from scipy.optimize import least_squares

    u0 = ms.start_values(guess)
    lo = np.concatenate([lower, np.full(ms.n_cont, -np.inf)])
    hi = np.concatenate([upper, np.full(ms.n_cont, np.inf)])
    u0[:ms.n] = np.clip(u0[:ms.n], lower, upper)
    sol = least_squares(ms.fun, u0, jac=ms.jac, bounds=(lo, hi), method="trf",
                        max_nfev=max_nfev, **options)
    try:
        defects = ms.evaluate(sol.x)[2]
        largest = float(np.abs(defects).max()) if defects.size else 0.0
    except SolverError:
        largest = float("nan")
    info = {"segments": ms.layout.count, "segment_starts": ms.times[ms.layout.bounds[:-1]],
            "nfev": int(sol.nfev), "njev": int(sol.njev or 0), "success": bool(sol.success),
            "message": str(sol.message), "largest_defect": largest,
            "parameters": np.asarray(sol.x[:ms.n], float)}
    return sol, info
