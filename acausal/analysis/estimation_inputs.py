"""Measured inputs in :func:`~acausal.analysis.estimation.estimate`: columns of the data that
drive top-level inputs of the model instead of being fitted.

The inputs enter as in ``simulate(inputs=...)`` (:mod:`acausal.solvers.simulation.inputs`):
the model is integrated on the derived problem in which each input is a polynomial of time
per data interval, with the coefficients as parameters
(:func:`~acausal.solvers.simulation.inputs.input_problem`). The inputs' samples are the
data's, so every sample interval is one piece: the trajectory and its forward sensitivities
are integrated interval by interval, each with its own coefficients, the state and its
sensitivities carried across, and the algebraic variables (and their sensitivities)
re-solved at each interval start with the new input value (a jump for ``"hold"``). The
outputs at each sample are evaluated with the input's value there (from the right).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.analysis.sensitivities import (
    consistent_start,
    integrate_sensitivities,
    trajectory_sensitivities,
)
from acausal.errors import OptionError
from acausal.solvers.simulation.inputs import input_problem, parse_inputs

if TYPE_CHECKING:
    from acausal.problem import DAEProblem

__all__ = ["DrivenTrajectory"]


class DrivenTrajectory:
    """The model driven by measured input columns of the data, on the grid `times`."""

    def __init__(self, problem: DAEProblem, data: Any, inputs: Sequence[str],
                 interpolation: str, params: Mapping[str, Any] | None,
                 times: np.ndarray) -> None:
        t = np.asarray(data.index, float)
        pairs = {}
        for name in inputs:
            v = np.asarray(data[name], float)
            if not np.all(np.isfinite(v)):
                raise OptionError(f"estimate: the measured input {name!r} has missing (NaN) "
                                  "samples; fill or drop them")
            pairs[name] = (t, v)
        self.series = parse_inputs(problem, pairs, interpolation, params)
        self.problem = problem
        self.derived = input_problem(problem, [s.name for s in self.series])
        self.index = [problem.p_names.index(s.name) for s in self.series]
        self.times = times

    def simulate_inputs(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The series as ``simulate(inputs=...)`` takes them."""
        return {s.name: (s.t, s.v) for s in self.series}

    def _piece(self, p: np.ndarray, a: float, b: float) -> np.ndarray:
        mid = 0.5 * (a + b)
        return np.concatenate([p, *[s.coefficients(mid) for s in self.series]])

    def sensitivities(self, p: np.ndarray, p_index: list[int], *, solver: str, rtol: float,
                      atol: float, warn_assumed: bool = True
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``X, Z, SX, SZ`` at the grid (directions: the parameters `p_index`) and the
        original problem's parameter vector per row (the inputs' values there)."""
        D, P, t = self.derived, self.problem, self.times
        N, n = len(t), len(p_index)
        Sp = np.zeros((D.n_p, n))
        Sp[p_index, np.arange(n)] = 1.0
        X, Z = np.empty((N, P.n_x)), np.empty((N, P.n_z))
        SX, SZ = np.zeros((N, P.n_x, n)), np.zeros((N, P.n_z, n))
        p_rows = np.repeat(np.asarray(p, float).reshape(1, -1), N, axis=0)
        for k, s in zip(self.index, self.series):
            p_rows[:, k] = s.values(t)
        for i in range(N - 1):
            pk = self._piece(p, float(t[i]), float(t[i + 1]))
            pair = t[i:i + 2]
            if i == 0:
                with warnings.catch_warnings():
                    if not warn_assumed:
                        warnings.simplefilter("ignore")
                    Xi, Zi, SXi, SZi, _ = trajectory_sensitivities(
                        D, pair, pk, p_index, (), solver=solver, rtol=rtol, atol=atol,
                        warn_assumed=warn_assumed)
                X[0], Z[0], SX[0], SZ[0] = Xi[0], Zi[0], SXi[0], SZi[0]
            else:
                Z[i], SZ[i] = consistent_start(D, float(t[i]), X[i], pk, SX[i], Sp, Z[i])
                Xi, Zi, SXi, SZi, _ = integrate_sensitivities(
                    D, pair, pk, X[i], Z[i], SX[i], SZ[i], Sp, solver=solver, rtol=rtol,
                    atol=atol)
            X[i + 1], Z[i + 1], SX[i + 1], SZ[i + 1] = Xi[1], Zi[1], SXi[1], SZi[1]
        if P.n_z and N > 1:  # the last sample with the input's value there
            Sp0 = Sp[:P.n_p]
            Z[-1], SZ[-1] = consistent_start(P, float(t[-1]), X[-1], p_rows[-1], SX[-1], Sp0,
                                             Z[-1])
        return X, Z, SX, SZ, p_rows
