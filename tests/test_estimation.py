"""Parameter estimation (acausal.analysis.estimation) on data generated with known truth.

The references are independent of the estimator: the truth the seeded noisy data were
generated with; the linearized theory of least squares, ``Cov = sigma^2 (J^T J)^-1`` with the
known noise sigma and J from central finite differences of simulate() at the truth (tight
tolerances); and the scatter of a small Monte Carlo of fits to independent noise draws.
"""

from __future__ import annotations

import sys
import warnings

import matplotlib
import numpy as np
import pandas as pd
import pytest
from scipy.optimize import least_squares

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.analysis import EstimationResult, estimate
from acausal.errors import (
    IdentifiabilityWarning,
    MissingDependencyError,
    OptionError,
    ParameterError,
    UnknownNameError,
)
from acausal.math import sin, tanh
from acausal.solvers.reference_problems import bouncing_ball
from tests.analysis_models import Rig

matplotlib.use("Agg")

TRUTH = {"spring.c": 35.0, "damper.d": 6.0}
SIGMA = 0.002
T_END, N = 3.0, 151


class FrictionOscillator(Model):
    """The issue's case: two parameters (stiffness 35, friction 6) of a forced oscillator
    with a steep smooth Coulomb friction ``d tanh(v / 0.01)``, whose simulate() output is
    not smooth enough in the parameters at the 1e-8 scale of default finite differences."""

    k = Parameter(35.0)
    d = Parameter(6.0)
    w = Parameter(3.0, unit="rad/s")
    s = Variable(start=0.1, fixed=True)
    v = Variable(start=0.0, fixed=True)

    def equations(self):
        yield der(self.s) == self.v
        yield der(self.v) == (-self.k * self.s - self.d * tanh(self.v / 0.01)
                              + 5 * sin(self.w * ac.time))


class ProductDecay(Model):
    """``der(x) = -a b x``: a and b enter only as their product; c not at all."""

    a = Parameter(1.0)
    b = Parameter(2.0)
    c = Parameter(1.0)
    x = Variable(start=1.0, fixed=True)
    y = Variable()

    def equations(self):
        yield der(self.x) == -self.a * self.b * self.x
        yield self.y == 2 * self.x


@pytest.fixture(scope="module")
def rig():
    return ac.compile(Rig)


@pytest.fixture(scope="module")
def clean(rig):
    return rig.simulate(T_END, n_points=N, rtol=1e-10, atol=1e-12)


def noisy(clean, seed: int, names=("mass.s",), sigma: float = SIGMA) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    return pd.DataFrame({n: clean[n] + sigma * rng.standard_normal(len(clean.time))
                         for n in names}, index=pd.Index(clean.time, name="time"))


def fd_jacobian(rig, point: dict[str, float]) -> np.ndarray:
    """d(mass.s)/d(parameters) at the samples by central differences of simulate()."""
    cols = []
    for name, value in point.items():
        h = 1e-4 * value
        runs = [rig.simulate(T_END, n_points=N, params={**point, name: value + sign * h},
                             rtol=1e-10, atol=1e-12)["mass.s"] for sign in (1, -1)]
        cols.append((runs[0] - runs[1]) / (2 * h))
    return np.column_stack(cols)


def fd_theory_standard_errors(rig) -> np.ndarray:
    """sigma sqrt(diag((J^T J)^-1)), J by central differences of simulate() at the truth."""
    J = fd_jacobian(rig, TRUTH)
    return SIGMA * np.sqrt(np.diag(np.linalg.inv(J.T @ J)))


GUESS = {"spring.c": (15.0, 1.0, 200.0), "damper.d": (2.0, 0.01, 50.0)}


def test_estimates_within_three_standard_errors_and_errors_match_theory(rig, clean):
    theory = fd_theory_standard_errors(rig)
    est = estimate(rig, noisy(clean, seed=7), GUESS)
    assert isinstance(est, EstimationResult) and est.success
    assert est.not_identifiable == []
    se = np.array([est.standard_errors[n] for n in TRUTH])
    for j, name in enumerate(TRUTH):
        assert abs(est.estimates[name] - TRUTH[name]) <= 3 * se[j], (name, est)
    # the estimated residual variance replaces sigma (6 % scatter of s at N = 151), and J
    # is taken at the estimate, not at the truth
    np.testing.assert_allclose(se, theory, rtol=0.2)
    # exactly: s sqrt(diag((J^T J)^-1)) with the finite-difference J at the estimate and s
    # from the residuals (unweighted: one output, so the default weight cancels)
    J = fd_jacobian(rig, est.estimates)
    s = np.sqrt(np.nansum(est.residuals.to_numpy() ** 2) / (N - 2))
    np.testing.assert_allclose(se, s * np.sqrt(np.diag(np.linalg.inv(J.T @ J))), rtol=1e-4)
    assert est.correlation[0, 1] == pytest.approx(est.correlation[1, 0])
    assert abs(est.correlation[0, 1]) < 1 and est.correlation[0, 0] == pytest.approx(1.0)


def test_monte_carlo_scatter_matches_the_linearized_standard_errors(rig, clean):
    theory = fd_theory_standard_errors(rig)
    fits = np.array([[estimate(rig, noisy(clean, seed=100 + i), GUESS).estimates[n]
                      for n in TRUTH] for i in range(20)])
    scatter = fits.std(axis=0, ddof=1)
    # the standard deviation of 20 draws scatters by ~16 %: a factor 1.6 is > 3 of those
    assert np.all(scatter > theory / 1.6) and np.all(scatter < theory * 1.6), (scatter, theory)
    bias = fits.mean(axis=0) - np.array(list(TRUTH.values()))
    assert np.all(np.abs(bias) < 3 * theory / np.sqrt(20)), bias


def test_weights_one_over_sigma_squared_give_unit_residual_variance(rig, clean):
    data = noisy(clean, seed=11, names=("mass.s", "mass.v"), sigma=SIGMA)
    est = estimate(rig, data, GUESS, weights={"mass.s": 1 / SIGMA**2, "mass.v": 1 / SIGMA**2})
    assert est.residual_variance == pytest.approx(1.0, rel=0.2)
    assert est.n_data == 2 * N
    assert np.std(est.residuals.to_numpy()) == pytest.approx(SIGMA, rel=0.2)
    for name in TRUTH:
        lo, hi = est.confidence_intervals(0.999)[name]
        assert lo < TRUTH[name] < hi


def test_issue_example_converges_where_finite_differences_stall():
    model = ac.compile(FrictionOscillator)
    clean = model.simulate(5.0, n_points=501, rtol=1e-10, atol=1e-12)
    rng = np.random.default_rng(3)
    data = pd.DataFrame({"s": clean["s"] + SIGMA * rng.standard_normal(501)},
                        index=pd.Index(clean.time, name="time"))
    guess = np.array([10.0, 1.0])

    def residuals(theta):
        run = model.simulate(5.0, n_points=501, params={"k": theta[0], "d": theta[1]})
        return run["s"] - data["s"].to_numpy()

    plain = least_squares(residuals, guess, bounds=([1, 0.01], [200, 50]))
    assert np.allclose(plain.x, guess, rtol=1e-3), plain.x  # stalls at the start guess
    est = estimate(model, data, {"k": (10.0, 1, 200), "d": (1.0, 0.01, 50)})
    assert est.estimates["k"] == pytest.approx(35.0, rel=0.01)
    assert est.estimates["d"] == pytest.approx(6.0, rel=0.01)
    for name, truth in (("k", 35.0), ("d", 6.0)):
        assert abs(est.estimates[name] - truth) <= 3 * est.standard_errors[name]


def test_parameters_entering_as_a_product_are_named_not_identifiable():
    model = ac.compile(ProductDecay)
    clean = model.simulate(2.0, n_points=41, rtol=1e-10, atol=1e-12)
    data = pd.DataFrame({"y": clean["y"] + 0.01 * np.random.default_rng(0).standard_normal(41)},
                        index=clean.time)
    with pytest.warns(IdentifiabilityWarning, match=r"not identifiable.*: a, b \(") as rec:
        est = estimate(model, data, {"a": (0.5, 0.01, 10), "b": (1.0, 0.01, 10)})
    assert len(rec) == 1
    assert est.not_identifiable == ["a", "b"]
    assert np.isinf(est.standard_errors["a"]) and np.isinf(est.standard_errors["b"])
    assert est.estimates["a"] * est.estimates["b"] == pytest.approx(2.0, rel=0.02)
    with pytest.warns(IdentifiabilityWarning, match="do not depend on c"):
        est = estimate(model, data, {"a": (0.5, 0.01, 10), "c": (1.0, 0.01, 10)})
    assert est.not_identifiable == ["c"]
    assert np.isfinite(est.standard_errors["a"])


def test_result_api_and_missing_samples(rig, clean):
    data = noisy(clean, seed=5)
    data.iloc[10:20, 0] = np.nan
    est = estimate(rig, data, GUESS)
    assert est.n_data == N - 10
    assert list(est.residuals.columns) == ["mass.s"]
    assert est.residuals.index.equals(data.index)
    assert np.isnan(est.residuals.iloc[12, 0])
    table = est.to_pandas()
    assert list(table.index) == list(TRUTH) and "std_error" in table.columns
    assert "spring.c = " in str(est)
    axes = est.plot(n_points=50)
    assert len(axes) == 1 and axes[0].get_ylabel() == "mass.s [m]"


def test_bad_input_is_named(rig, clean):
    data = noisy(clean, seed=1)
    with pytest.raises(OptionError, match=r"no column for the output\(s\) 'mass.v'"):
        estimate(rig, data, GUESS, outputs=["mass.s", "mass.v"])
    with pytest.raises(ParameterError, match=r"no parameter 'spring.k'.*'spring.c'"):
        estimate(rig, data, {"spring.k": (1.0, 0.0, 10.0)})
    with pytest.raises(ParameterError, match=r"guess of 'damper.d' = 80 is outside its bounds"):
        estimate(rig, data, {"damper.d": (80.0, 0.0, 50.0)})
    with pytest.raises(UnknownNameError, match=r"'mass.x'"):
        estimate(rig, data.rename(columns={"mass.s": "mass.x"}), GUESS)
    with pytest.raises(OptionError, match="multiple shooting is not built yet"):
        estimate(rig, data, GUESS, method="multiple_shooting")
    with pytest.raises(OptionError, match="not supported yet"):
        estimate(bouncing_ball(), pd.DataFrame({"h": [1.0, 0.9]}, index=[0.0, 0.1]),
                 {"e": (0.8, 0.1, 1.0)})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(OptionError, match="strictly increasing"):
            estimate(rig, data.iloc[::-1], GUESS)


def test_declared_bounds_narrow_the_search_and_bound_the_guess(rig, clean):
    data = noisy(clean, seed=2)
    with pytest.raises(ParameterError, match=r"'spring.c' .* outside its bounds \[0, inf\]"):
        estimate(rig, data, {"spring.c": (-5.0, -10.0, 100.0)})
    est = estimate(rig, data, {"spring.c": (20.0, -10.0, 100.0)})
    assert est.estimates["spring.c"] == pytest.approx(35.0, rel=0.05)


def test_without_pandas_the_extra_is_named(rig, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(MissingDependencyError, match=r"acausal\[data\]"):
        estimate(rig, {"mass.s": [0.1, 0.09]}, GUESS)
