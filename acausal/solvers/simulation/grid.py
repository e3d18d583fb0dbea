"""The output grid of a simulation and the trajectory filled in on it.

:class:`Grid` holds the output times (checked against the options that make them) and
hands the integrators the normalized times of one chunk; :class:`Run` is the mutable state
of one run that the runners fill in: states and algebraic variables at the output points
reached so far, and the solver statistics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.errors import OptionError

if TYPE_CHECKING:
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["Grid", "Run"]


@dataclass
class Grid:
    """Output times; the first ``n_uniform`` intervals have exactly the length ``dt``."""

    t: np.ndarray
    dt: float
    n_uniform: int

    @classmethod
    def make(cls, start: float, stop: float, output_interval: float | None,
             n_points: int | None) -> Grid:
        """The output times from `start` to `stop` (always included), spaced by
        `output_interval` or `n_points` equally spaced (default 500); OptionError for
        invalid combinations."""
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


class Run:
    """Mutable state of one simulation: the trajectory so far and the statistics."""

    def __init__(self, fns: ProblemFunctions, grid: Grid, x0: np.ndarray, z0: np.ndarray,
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
