"""Parameter estimation from measured trajectories: weighted least squares with exact
Jacobians, standard errors and correlations from the Fisher information.

:func:`estimate` fits parameters so that the model's outputs match a pandas DataFrame of
measurements (single shooting: one simulation from the start time per iterate). The
residuals are ``r = sqrt(w) (y_model(t_i) - y_data(t_i))`` over every sample of every
measured output; their Jacobian is the forward sensitivities of
:mod:`acausal.analysis.sensitivities` at the sample times, so that each iteration of
``scipy.optimize.least_squares`` (trust-region reflective, with the parameters' bounds)
gets exact derivatives from one integration with sensitivities, where finite differences
of ``simulate()`` drown in the integrator's error (the start guess stays where it is).
``method="multiple_shooting"`` splits the record into segments whose start states are extra
unknowns (:mod:`acausal.analysis.multiple_shooting`); ``inputs=`` names data columns that
drive top-level inputs of the model (:mod:`acausal.analysis.estimation_inputs`).

Statistics at the optimum, the usual linearized theory: with ``J`` the weighted residual
Jacobian, ``F = J^T J`` the Fisher information, ``s^2 = sum r^2 / (N - n)`` the residual
variance, the covariance of the estimates is ``s^2 F^-1``, the standard errors its
diagonal's square roots, the correlations its normalized entries.

Identifiability criterion: ``F`` is scaled to unit diagonal (``F_ij / sqrt(F_ii F_jj)``,
the information of the parameters measured in their own standard deviations); where its
smallest eigenvalue is below ``identifiability_tol`` (default 1e-8) times its largest, the
data cannot tell the parameters apart along that eigenvector (two parameters that enter
only as a product give an eigenvalue of the order of the integrator's error squared). The
parameters with a share of at least 0.1 in such an eigenvector, and those the outputs do not
depend on at all, are named in an :class:`~acausal.errors.IdentifiabilityWarning`; their
standard errors are infinite.
"""

from __future__ import annotations

import time as _time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.analysis.sensitivities import (
    _check_hybrid,
    as_problem,
    check_outputs,
    check_parameters,
    output_sensitivities,
    trajectory_sensitivities,
)
from acausal.errors import (
    IdentifiabilityWarning,
    OptionError,
    ParameterError,
    SolverError,
    optional_import,
)

if TYPE_CHECKING:
    import pandas as pd

    from acausal.problem import DAEProblem

__all__ = ["estimate", "EstimationResult", "ESTIMATION_METHODS"]

ESTIMATION_METHODS = ("single_shooting", "multiple_shooting")


@dataclass
class EstimationResult:
    """What :func:`estimate` found.

    Attributes
    ----------
    names : list of str
        The estimated parameters, in the order of the arrays below.
    estimates, standard_errors : dict of str to float
        Estimates and their standard errors (``inf`` for a parameter that is not
        identifiable).
    covariance, correlation : numpy.ndarray
        ``s^2 F^-1`` and its normalized form (NaN rows for parameters that are not
        identifiable).
    information : numpy.ndarray
        The Fisher information ``J^T W J`` at the estimates (not scaled by ``s^2``).
    residual_variance : float
        ``s^2 = sum w r^2 / (N - n)`` (weighted residuals).
    residuals : pandas.DataFrame
        ``model - data`` at the samples (unweighted), like `data`.
    not_identifiable : list of str
        Parameters named in the IdentifiabilityWarning (empty when all are identifiable).
    cost : float
        ``0.5 sum w r^2`` at the estimates.
    n_data : int
        Samples used (NaN samples of the data are skipped).
    success : bool
    message : str
        scipy's.
    nfev, njev : int
        Residual and Jacobian evaluations (each one integration).
    wall_time : float
    method : str
        ``"single_shooting"`` or ``"multiple_shooting"``.
    shooting : dict
        Multiple shooting only (else empty): ``segments``, ``segment_starts``, ``nfev``,
        ``njev``, ``success``, ``message`` and ``largest_defect`` (the largest continuity
        defect in nominal units) of the multiple-shooting stage, and ``parameters``, where
        it ended; ``nfev``/``njev`` of the result count the single-shooting polish.
    """

    names: list[str]
    estimates: dict[str, float]
    standard_errors: dict[str, float]
    covariance: np.ndarray
    correlation: np.ndarray
    information: np.ndarray
    residual_variance: float
    residuals: Any
    not_identifiable: list[str]
    cost: float
    n_data: int
    success: bool
    message: str
    nfev: int
    njev: int
    wall_time: float
    method: str = "single_shooting"
    shooting: dict[str, Any] = field(default_factory=dict)
    _fit: dict[str, Any] = field(default_factory=dict, repr=False)

    def confidence_intervals(self, level: float = 0.95) -> dict[str, tuple[float, float]]:
        """``estimate -/+ t_(1+level)/2, N-n * standard error`` per parameter (Student's t
        with the residual degrees of freedom)."""
        from scipy.stats import t as student_t

        dof = max(self.n_data - len(self.names), 1)
        q = float(student_t.ppf(0.5 + level / 2, dof))
        return {n: (self.estimates[n] - q * self.standard_errors[n],
                    self.estimates[n] + q * self.standard_errors[n]) for n in self.names}

    def to_pandas(self) -> pd.DataFrame:
        """One row per parameter: estimate, standard error, relative error, 95 % interval."""
        pd = optional_import("pandas", "data", "EstimationResult.to_pandas()")
        ci = self.confidence_intervals()
        return pd.DataFrame(
            {"estimate": [self.estimates[n] for n in self.names],
             "std_error": [self.standard_errors[n] for n in self.names],
             "rel_error": [self.standard_errors[n] / abs(self.estimates[n])
                           if self.estimates[n] else np.inf for n in self.names],
             "ci95_low": [ci[n][0] for n in self.names],
             "ci95_high": [ci[n][1] for n in self.names]},
            index=pd.Index(self.names, name="parameter"))

    def plot(self, n_points: int = 400) -> Any:
        """The data (markers) and the model at the estimates (line), one axis per output;
        returns the list of axes."""
        plt = optional_import("matplotlib.pyplot", "plot", "EstimationResult.plot()")
        from acausal.solvers.simulation import simulate

        fit = self._fit
        data, outputs = fit["data"], fit["outputs"]
        extra = ({"inputs": fit["inputs"], "input_interpolation": fit["input_interpolation"]}
                 if "inputs" in fit else {})
        params = {k: v for k, v in fit["params"].items() if k not in fit.get("inputs", {})}
        res = simulate(fit["problem"], float(fit["time"][-1]), params=params,
                       start_time=float(fit["time"][0]), n_points=n_points,
                       rtol=fit["rtol"], atol=fit["atol"], **extra)
        _, grid = plt.subplots(len(outputs), 1, sharex=True, squeeze=False,
                               figsize=(6.4, 1.0 + 2.4 * len(outputs)))
        axes = list(grid[:, 0])
        for ax, name in zip(axes, outputs):
            ax.plot(data.index, data[name], ".", ms=3, label=f"{name} (data)")
            ax.plot(res.time, res[name], "-", label=f"{name} (fit)")
            unit = fit["problem"].units.get(name, "")
            ax.set_ylabel(f"{name} [{unit}]" if unit else name)
            ax.legend()
        axes[-1].set_xlabel("time [s]")
        return axes

    def __str__(self) -> str:
        stage = (f"multiple shooting, {self.shooting['segments']} segments: "
                 f"{self.shooting['nfev']} evaluations, then "
                 if self.shooting else "")
        lines = [f"estimate ({'converged' if self.success else 'NOT converged'}: "
                 f"{self.message}; {stage}{self.nfev} evaluations, {self.n_data} samples, "
                 f"weighted residual s = {np.sqrt(self.residual_variance):.4g})"]
        for n in self.names:
            lines.append(f"  {n} = {self.estimates[n]:.6g} +/- {self.standard_errors[n]:.3g}")
        if self.not_identifiable:
            lines.append(f"  not identifiable: {', '.join(self.not_identifiable)}")
        return "\n".join(lines)


def _parse_parameters(problem: DAEProblem, parameters: Mapping[str, Sequence[float]]
                      ) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    if not isinstance(parameters, Mapping) or not parameters:
        raise OptionError("estimate: parameters must be a dict {name: (guess, lower, upper)}")
    names = list(parameters)
    check_parameters(problem, names)
    guess, lower, upper = (np.empty(len(names)) for _ in range(3))
    for j, name in enumerate(names):
        spec = parameters[name]
        try:
            g, lo, hi = (float(v) for v in spec)
        except (TypeError, ValueError):
            raise ParameterError(f"estimate: parameters[{name!r}] must be (guess, lower, "
                                 f"upper), got {spec!r}", path=name, value=spec) from None
        if not lo < hi:
            raise ParameterError(f"estimate: bounds of {name!r} are empty: lower {lo:g} is not"
                                 f" below upper {hi:g}", path=name, value=spec)
        if not lo <= g <= hi:
            raise ParameterError(f"estimate: the guess of {name!r} = {g:g} is outside its "
                                 f"bounds [{lo:g}, {hi:g}]", path=name, value=g)
        k = problem.p_names.index(name)  # the declared min/max bound the search too
        guess[j], lower[j], upper[j] = g, max(lo, problem.p_min[k]), min(hi, problem.p_max[k])
    problem.parameter_vector(dict(zip(names, guess)))  # a guess outside min/max: named
    if not np.all(lower < upper):
        j = int(np.flatnonzero(~(lower < upper))[0])
        raise ParameterError(f"estimate: the bounds of {names[j]!r} do not meet its declared "
                             "min/max", path=names[j])
    return names, guess, lower, upper


def _parse_data(problem: DAEProblem, data: Any, outputs: Sequence[str] | str | None,
                weights: Mapping[str, Any] | None, start_time: float | None,
                inputs: Sequence[str] = ()
                ) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Outputs, the integration times, the measured matrix (samples x outputs), the
    weights' square roots, the mask of used samples, and the row of the first sample."""
    pd = optional_import("pandas", "data", "estimate()")
    if not isinstance(data, pd.DataFrame):
        raise OptionError(f"estimate: data must be a pandas DataFrame indexed by time, got "
                          f"{type(data).__name__}")
    columns = [str(c) for c in data.columns]
    missing = [i for i in inputs if i not in columns]
    if missing:
        raise OptionError(f"estimate: the data have no column for the input(s) "
                          f"{', '.join(repr(m) for m in missing)} (columns: "
                          f"{', '.join(columns) or '-'})")
    if outputs is None:
        outputs = [c for c in columns if c not in inputs]
    outputs = check_outputs(problem, outputs, "measured output")
    both = [o for o in outputs if o in inputs]
    if both:
        raise OptionError(f"estimate: {', '.join(repr(b) for b in both)} given both as a "
                          "measured output and as an input")
    missing = [o for o in outputs if o not in columns]
    if missing:
        raise OptionError(f"estimate: the data have no column for the output(s) "
                          f"{', '.join(repr(m) for m in missing)} (columns: "
                          f"{', '.join(columns) or '-'})")
    if not outputs:
        raise OptionError("estimate: no measured outputs (data without columns)")
    t = np.asarray(data.index, dtype=float)
    if t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise OptionError("estimate: the data's index must be at least two strictly "
                          "increasing, finite times")
    t0 = float(t[0]) if start_time is None else float(start_time)
    if t0 > t[0]:
        raise OptionError(f"estimate: start_time {t0:g} is after the first sample {t[0]:g}")
    Y = np.column_stack([np.asarray(data[o], dtype=float) for o in outputs])
    mask = np.isfinite(Y)
    W = np.ones_like(Y)
    for j, o in enumerate(outputs):
        given = None if weights is None else weights.get(o)
        if given is None:
            spread = float(np.nanstd(Y[:, j])) if mask[:, j].sum() > 1 else 0.0
            W[:, j] = 1.0 / spread**2 if spread > 0 else 1.0
        else:
            w = np.broadcast_to(np.asarray(given, dtype=float), (len(t),))
            if not np.all(np.isfinite(w)) or np.any(w < 0):
                raise OptionError(f"estimate: weights[{o!r}] must be finite and >= 0")
            W[:, j] = w
    if weights is not None:
        unknown = [k for k in weights if k not in outputs]
        if unknown:
            raise OptionError(f"estimate: weights for outputs that are not fitted: {unknown}")
    first = 1 if t0 < t[0] else 0
    times = np.concatenate([[t0], t]) if first else t
    return outputs, times, Y, np.sqrt(W), mask, first


def estimate(model: Any, data: pd.DataFrame, parameters: Mapping[str, Sequence[float]],
             outputs: Sequence[str] | str | None = None,
             weights: Mapping[str, Any] | None = None, method: str = "single_shooting", *,
             segments: int | Sequence[float] = 10, continuity_weight: float = 100.0,
             polish: bool = True, inputs: Sequence[str] | str = (),
             input_interpolation: str = "linear", start_time: float | None = None,
             solver: str = "idas",
             params: Mapping[str, float] | None = None, rtol: float = 1e-8,
             atol: float = 1e-10, max_nfev: int = 100, identifiability_tol: float = 1e-8,
             least_squares_options: Mapping[str, Any] | None = None,
             verbose: bool = False) -> EstimationResult:
    """Fit `parameters` of `model` to measured trajectories by weighted least squares.

    Parameters
    ----------
    model : CompiledModel or DAEProblem
    data : pandas.DataFrame
        Indexed by time (strictly increasing), one column per measured output named as the
        model variable (``"mass.s"``); NaN marks a missing sample.
    parameters : dict of str to (guess, lower, upper)
        The parameters to estimate, each with its start guess and bounds (``-numpy.inf``/
        ``numpy.inf`` for none); the parameter's declared ``min``/``max`` narrow them.
    outputs : list of str, optional
        The columns to fit (default: every column of `data`).
    weights : dict of str to float or array, optional
        Per output, a weight (``1 / sigma^2`` of its noise) or one per sample. Default: one
        over the variance of the output's samples, so that each output counts equally
        whatever its unit (for one output this does not change the estimates or the
        standard errors).
    method : {"single_shooting", "multiple_shooting"}
        ``"single_shooting"``: one simulation from the start per iterate.
        ``"multiple_shooting"``: the record split into `segments` whose start states are
        extra unknowns, with weighted continuity residuals
        (:mod:`acausal.analysis.multiple_shooting`); more robust from a poor guess.
    segments : int or list of float
        Multiple shooting: the number of segments (equal numbers of samples), or their
        start times (rounded to sample times).
    continuity_weight : float
        Multiple shooting: weight of the continuity residuals relative to the data (see
        :mod:`acausal.analysis.multiple_shooting`).
    polish : bool
        Multiple shooting: continue by single shooting from where multiple shooting ended
        (closes the continuity defects exactly). The statistics are always those of the
        continuous (single-shooting) trajectory at the estimates.
    inputs : list of str
        Columns of `data` that are measured inputs: top-level inputs of the model
        (``"u.u"``), driven by those samples as ``simulate(inputs=...)`` is (not fitted;
        single shooting only). The other columns are the measured outputs.
    input_interpolation : {"linear", "hold", "cubic"}
        How the input samples are interpolated (:mod:`acausal.solvers.simulation.inputs`).
    start_time : float, optional
        Start of the experiment (default the first sample time); the initial state is the
        model's initialization there.
    solver, rtol, atol
        Integrator and tolerances of the sensitivity runs
        (:func:`~acausal.analysis.sensitivities.sensitivities`).
    params : dict, optional
        Values of the other parameters (overrides by name).
    max_nfev : int
        Largest number of residual evaluations of ``least_squares``.
    identifiability_tol : float
        The criterion of the module docstring: smallest/largest eigenvalue of the scaled
        Fisher information.
    least_squares_options : dict, optional
        Passed to ``scipy.optimize.least_squares`` (``xtol``, ``ftol``, ...).
    verbose : bool
        Print one line per iterate (progress of a long fit).

    Returns
    -------
    EstimationResult

    Raises
    ------
    ParameterError
        An unknown parameter (with close names), a guess outside its bounds, empty bounds.
    UnknownNameError
        An output that is no model variable.
    OptionError
        Data without a column of an output, a bad time index, a hybrid model, an unknown
        method.

    Warns
    -----
    IdentifiabilityWarning
        Parameters that the data cannot determine (see the module docstring), named.
    """
    from scipy.optimize import least_squares

    t_call = _time.perf_counter()
    problem = as_problem(model)
    _check_hybrid(problem, "estimate")
    if method not in ESTIMATION_METHODS:
        raise OptionError(f"estimate: unknown method {method!r}; one of "
                          f"{', '.join(ESTIMATION_METHODS)}")
    names, guess, lower, upper = _parse_parameters(problem, parameters)
    inputs = [inputs] if isinstance(inputs, str) else list(inputs)
    outputs, times, Y, sqw, mask, first = _parse_data(problem, data, outputs, weights,
                                                      start_time, inputs)
    driven = None
    if inputs:
        if method != "single_shooting":
            raise OptionError("estimate: measured inputs are supported with "
                              "method='single_shooting' only")
        from acausal.analysis.estimation_inputs import DrivenTrajectory

        driven = DrivenTrajectory(problem, data, inputs, input_interpolation, params,
                                  times)
    p_index = check_parameters(problem, names)
    p_base = problem.parameter_vector(params)
    Sp = np.zeros((problem.n_p, len(names)))
    for j, k in enumerate(p_index):
        Sp[k, j] = 1.0
    memo: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    counts = {"runs": 0}

    def evaluate(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Weighted residuals, their Jacobian, and the model's outputs at the samples."""
        key = np.asarray(theta, float).tobytes()
        if key in memo:
            return memo[key]
        p = p_base.copy()
        p[p_index] = theta
        problem.check_structure(p, "estimate")
        if driven is None:
            X, Z, SX, SZ, _ = trajectory_sensitivities(
                problem, times, p, p_index, (), solver=solver, rtol=rtol, atol=atol,
                warn_assumed=counts["runs"] == 0)
            p_out = p
        else:
            X, Z, SX, SZ, p_out = driven.sensitivities(
                p, p_index, solver=solver, rtol=rtol, atol=atol,
                warn_assumed=counts["runs"] == 0)
        counts["runs"] += 1
        values, jac = output_sensitivities(problem, outputs, times, X, Z, p_out, SX, SZ, Sp)
        values, jac = values[first:], jac[first:]
        res = ((values - np.nan_to_num(Y)) * sqw)[mask]
        J = (jac * sqw[:, :, None])[mask]
        if verbose:
            shown = ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, theta))
            print(f"estimate: {shown}: cost {0.5 * float(res @ res):.6g}")
        memo.clear()
        memo[key] = (res, J, values)
        return memo[key]

    def fun(theta: np.ndarray) -> np.ndarray:
        try:
            return evaluate(theta)[0]
        except SolverError:
            # a trial point where the model cannot be integrated: a large residual makes
            # the trust region shrink back towards the last good point
            return np.full(int(mask.sum()), 1e10)

    def jac(theta: np.ndarray) -> np.ndarray:
        return evaluate(theta)[1]

    options = {"xtol": 1e-10, "ftol": 1e-10, "gtol": 1e-10, "x_scale": "jac"}
    options.update(least_squares_options or {})
    shooting: dict[str, Any] = {}
    start = guess
    if method == "multiple_shooting":
        from acausal.analysis.multiple_shooting import (
            MultipleShootingFit,
            fit_multiple_shooting,
            segment_layout,
        )

        layout = segment_layout(times, segments, problem.n_x)
        ms = MultipleShootingFit(
            problem, p_base, p_index, outputs, times, Y, sqw, mask, first, layout,
            float(continuity_weight), solver, rtol, atol,
            progress=(lambda text: print(f"estimate (multiple shooting): {text}"))
            if verbose else None)
        _, shooting = fit_multiple_shooting(ms, guess, lower, upper, max_nfev, options)
        start = np.clip(shooting["parameters"], lower, upper)
        counts["runs"] = 1  # the assumed-start warning was given by the first segment
    if method == "single_shooting" or polish:
        sol = least_squares(fun, start, jac=jac, bounds=(lower, upper), method="trf",
                            max_nfev=max_nfev, **options)
        theta = sol.x
    else:
        theta = start
        sol = _Unpolished(shooting)
    res, J, values = evaluate(theta)
    result = _statistics(problem, names, theta, res, J, sol, outputs, data, times,
                         values - Y, p_base, p_index, identifiability_tol, rtol, atol, t_call,
                         method, shooting)
    if driven is not None:
        result._fit["inputs"] = driven.simulate_inputs()
        result._fit["input_interpolation"] = input_interpolation
    return result


class _Unpolished:
    """What ``_statistics`` reads of a scipy result, for a multiple-shooting fit that is
    not polished: the multiple-shooting stage's success and message, no evaluation."""

    def __init__(self, shooting: Mapping[str, Any]) -> None:
        self.success = shooting.get("success", False)
        self.message = shooting.get("message", "")
        self.nfev = 0
        self.njev = 0


def _statistics(problem: DAEProblem, names: list[str], theta: np.ndarray, res: np.ndarray,
                J: np.ndarray, sol: Any, outputs: list[str], data: Any, times: np.ndarray,
                resid: np.ndarray, p_base: np.ndarray, p_index: list[int],
                tol: float, rtol: float, atol: float, t_call: float,
                method: str = "single_shooting", shooting: dict[str, Any] | None = None
                ) -> EstimationResult:
    """Covariance, correlation and identifiability at the optimum (module docstring)."""
    pd = optional_import("pandas", "data", "estimate()")
    n, N = len(names), int(res.size)
    F = J.T @ J
    s2 = float(res @ res) / max(N - n, 1)
    d = np.sqrt(np.diag(F))
    flat = d <= 1e-300 + 1e-12 * (float(d.max()) if d.size else 0.0)
    bad = set(np.flatnonzero(flat).tolist())
    keep = np.flatnonzero(~flat)
    Fn = F[np.ix_(keep, keep)] / np.outer(d[keep], d[keep]) if keep.size else np.zeros((0, 0))
    if keep.size:
        lam, vec = np.linalg.eigh(Fn)
        small = lam < tol * max(float(lam[-1]), 1e-300)
        for col in np.flatnonzero(small):
            bad.update(int(keep[i]) for i in np.flatnonzero(np.abs(vec[:, col]) >= 0.1))
        inv_n = np.linalg.pinv(Fn, rcond=tol, hermitian=True)
    cov = np.full((n, n), np.nan)
    if keep.size:
        cov[np.ix_(keep, keep)] = s2 * inv_n / np.outer(d[keep], d[keep])
    se = np.sqrt(np.abs(np.diag(cov)))
    for i in bad:
        se[i] = np.inf
        cov[i, :] = cov[:, i] = np.nan
        cov[i, i] = np.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    for i in bad:
        corr[i, :] = corr[:, i] = np.nan
    not_ident = [names[i] for i in sorted(bad)]
    if not_ident:
        pairs = []
        good = [i for i in range(n) if i not in bad]
        for a in good:
            for b in good:
                if a < b and abs(corr[a, b]) > 0.99:
                    pairs.append(f"{names[a]}/{names[b]} {corr[a, b]:+.3f}")
        zero = [names[i] for i in np.flatnonzero(flat)]
        why = (f"; the fitted outputs do not depend on {', '.join(zero)}" if zero else "")
        warnings.warn(IdentifiabilityWarning(
            f"estimate of {problem.name}: not identifiable from these data: "
            f"{', '.join(not_ident)} (the scaled Fisher information has an eigenvalue below "
            f"{tol:g} times its largest: the data determine only a combination of them, e.g. "
            f"a product{why}); their standard errors are infinite. Fix some of them, or "
            "measure what tells them apart."
            + (f" Strong correlations: {', '.join(pairs)}." if pairs else "")), stacklevel=3)
    p_est = p_base.copy()
    p_est[p_index] = theta
    residuals = pd.DataFrame(resid, index=data.index, columns=outputs)
    return EstimationResult(
        names=names, estimates={nm: float(v) for nm, v in zip(names, theta)},
        standard_errors={nm: float(v) for nm, v in zip(names, se)}, covariance=cov,
        correlation=corr, information=F, residual_variance=s2, residuals=residuals,
        not_identifiable=not_ident, cost=0.5 * float(res @ res), n_data=N,
        success=bool(sol.success), message=str(sol.message), nfev=int(sol.nfev),
        njev=int(sol.njev or 0), wall_time=_time.perf_counter() - t_call, method=method,
        shooting=dict(shooting or {}),
        _fit={"problem": problem, "data": data, "outputs": outputs, "time": times,
              "params": problem.parameter_dict(p_est), "rtol": rtol, "atol": atol})

