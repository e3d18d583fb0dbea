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
from acausal.connectors import RealInput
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
    with pytest.raises(OptionError, match="unknown method 'multi'.*multiple_shooting"):
        estimate(rig, data, GUESS, method="multi")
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


# ---------------------------------------------------------------------- multiple shooting
def test_multiple_shooting_reaches_the_single_shooting_optimum(rig, clean):
    """Same data and guess: multiple shooting then its polish end at the least-squares
    optimum that single shooting finds (to 1e-6), the truth within 3 standard errors; the
    multiple-shooting stage alone leaves defects that the penalty weight bounds."""
    data = noisy(clean, seed=7)
    single = estimate(rig, data, GUESS)
    multi = estimate(rig, data, GUESS, method="multiple_shooting", segments=10)
    assert multi.method == "multiple_shooting" and multi.success
    assert multi.shooting["segments"] == 10 and multi.shooting["success"]
    np.testing.assert_allclose(multi.shooting["segment_starts"], clean.time[::15][:10])
    for name in TRUTH:
        assert multi.estimates[name] == pytest.approx(single.estimates[name], rel=1e-6)
        assert multi.standard_errors[name] == pytest.approx(single.standard_errors[name],
                                                            rel=1e-4)
        assert abs(multi.estimates[name] - TRUTH[name]) <= 3 * multi.standard_errors[name]
    assert multi.shooting["largest_defect"] < 5e-3
    raw = estimate(rig, data, GUESS, method="multiple_shooting", segments=10,
                   continuity_weight=1e4, polish=False)
    assert raw.nfev == 0 and raw.shooting["largest_defect"] < 5e-4
    for name in TRUTH:  # the penalty optimum is within a fraction of a standard error
        assert abs(raw.estimates[name] - single.estimates[name]) < 0.5 * single.standard_errors[name]


def test_multiple_shooting_converges_where_single_shooting_does_not(rig):
    """A lightly damped record of ten periods (d = 0.3 fixed), stiffness guessed at 60 and
    at 15 for a truth of 35: single shooting stops in a local minimum of the cost (the
    simulated oscillation is out of phase with the data after a few periods); multiple
    shooting from the same guesses, its segment starts taken from the measured position,
    finds the truth. (From a guess of 100 both fail; docs/estimation.md.)"""
    params = {"damper.d": 0.3}
    run = rig.simulate(10.0, n_points=201, params={**TRUTH, **params}, rtol=1e-10,
                       atol=1e-12)
    data = noisy(run, seed=4)
    for guess in (60.0, 15.0):
        spec = {"spring.c": (guess, 1.0, 1000.0)}
        single = estimate(rig, data, spec, params=params, max_nfev=40)
        assert abs(single.estimates["spring.c"] - 35.0) > 10.0, single  # (also at 100)
        multi = estimate(rig, data, spec, method="multiple_shooting", segments=10,
                         params=params)
        assert abs(multi.estimates["spring.c"] - 35.0) < 3 * multi.standard_errors["spring.c"]
        assert multi.cost < 1e-2 * single.cost
        assert multi.nfev + multi.shooting["nfev"] < 40


class CubicSpring(Model):
    """Mass on a hardening spring whose force w solves ``w^3/c^2 + w = c s`` (a nonlinear
    algebraic variable, so the segment starts re-solve it), with a damper."""

    c = Parameter(35.0)
    d = Parameter(6.0)
    s = Variable(start=0.1, fixed=True)
    v = Variable(start=0.0, fixed=True)
    w = Variable(start=3.0)

    def equations(self):
        yield der(self.s) == self.v
        yield der(self.v) == -self.w - self.d * self.v
        yield self.w**3 / self.c**2 + self.w == self.c * self.s


def _ms_fit(model, data, spec, segments):
    from acausal.analysis.estimation import _parse_data, _parse_parameters
    from acausal.analysis.multiple_shooting import MultipleShootingFit, segment_layout
    from acausal.analysis.sensitivities import check_parameters

    P = model.problem
    names, guess, _, _ = _parse_parameters(P, spec)
    outputs, times, Y, sqw, mask, first = _parse_data(P, data, None, None, None)
    ms = MultipleShootingFit(P, P.parameter_vector(None), check_parameters(P, names),
                             outputs, times, Y, sqw, mask, first,
                             segment_layout(times, segments, P.n_x), 100.0, "idas", 1e-10,
                             1e-12)
    return ms, guess


def _check_against_central_differences(ms, u):
    _, J, _ = ms.evaluate(u)
    fd = np.empty_like(J)
    for k in range(u.size):
        h = 1e-4 * max(1.0, abs(u[k]))  # (at 1e-6 the integrator error shows)
        up, um = u.copy(), u.copy()
        up[k] += h
        um[k] -= h
        fd[:, k] = (ms.fun(up) - ms.fun(um)) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=1e-6 * np.abs(fd).max())


def test_multiple_shooting_jacobian_with_an_algebraic_variable():
    """Segment starts of a model with a nonlinear algebraic variable: the start's w is
    re-solved from the state and its sensitivities enter the outputs' Jacobian."""
    model = ac.compile(CubicSpring)
    assert model.problem.n_z == 1
    run = model.simulate(2.0, n_points=41, rtol=1e-10, atol=1e-12)
    data = pd.DataFrame({"w": run["w"] + 0.01 * np.random.default_rng(9).standard_normal(41),
                         "s": run["s"]}, index=run.time)
    ms, guess = _ms_fit(model, data, {"c": (20.0, 1.0, 100.0), "d": (3.0, 0.1, 20.0)}, 3)
    _check_against_central_differences(ms, ms.start_values(guess) + 0.01)
    est = estimate(model, data, {"c": (20.0, 1.0, 100.0), "d": (3.0, 0.1, 20.0)},
                   method="multiple_shooting", segments=3)
    single = estimate(model, data, {"c": (20.0, 1.0, 100.0), "d": (3.0, 0.1, 20.0)})
    for name in ("c", "d"):
        assert est.estimates[name] == pytest.approx(single.estimates[name], rel=1e-6)


def test_multiple_shooting_jacobian_matches_finite_differences(rig, clean):
    """The exact Jacobian of the multiple-shooting residuals (data and continuity rows,
    parameter and start-state columns) against central differences of the residuals."""
    P = rig.problem
    data = noisy(clean, seed=3, names=("mass.s", "mass.v"))
    ms, guess = _ms_fit(rig, data, GUESS, 5)
    u = ms.start_values(guess)
    assert u.size == 2 + 4 * P.n_x
    # the measured states start the segments: mass.s and mass.v at the segment starts
    theta, starts = ms.split(u)
    np.testing.assert_allclose(starts[:, P.x_names.index("mass.s")],
                               data["mass.s"].to_numpy()[[30, 60, 90, 120]])
    _check_against_central_differences(ms, u + 0.01)




def test_multiple_shooting_bad_input_is_named(rig, clean):
    data = noisy(clean, seed=1)
    with pytest.raises(OptionError, match="segments must be >= 1"):
        estimate(rig, data, GUESS, method="multiple_shooting", segments=0)
    with pytest.raises(OptionError, match="fewer than two samples per segment"):
        estimate(rig, data, GUESS, method="multiple_shooting", segments=100)
    with pytest.raises(OptionError, match=r"segment start times must lie in \[0, 3\)"):
        estimate(rig, data, GUESS, method="multiple_shooting", segments=[0.5, 4.0])
    with pytest.raises(OptionError, match="less than two samples apart"):
        estimate(rig, data, GUESS, method="multiple_shooting", segments=[1.0, 1.02])
    with pytest.raises(OptionError, match="continuity_weight must be a positive"):
        estimate(rig, data, GUESS, method="multiple_shooting", continuity_weight=-1.0)


def test_multiple_shooting_at_given_segment_times(rig, clean):
    data = noisy(clean, seed=8)
    est = estimate(rig, data, GUESS, method="multiple_shooting", segments=[1.0, 2.02])
    np.testing.assert_allclose(est.shooting["segment_starts"], [0.0, 1.0, 2.02])
    single = estimate(rig, data, GUESS)
    for name in TRUTH:
        assert est.estimates[name] == pytest.approx(single.estimates[name], rel=1e-6)


# ---------------------------------------------------------------------- measured inputs
class DrivenOscillator(Model):
    """Mass (1 kg) on a spring c and a damper d, driven by a top-level force input."""

    c = Parameter(35.0)
    d = Parameter(6.0)
    u = RealInput()
    s = Variable(start=0.0, fixed=True)
    v = Variable(start=0.0, fixed=True)
    a = Variable()

    def equations(self):
        yield der(self.s) == self.v
        yield der(self.v) == self.a
        yield self.a == self.u.u - self.c * self.s - self.d * self.v


@pytest.fixture(scope="module")
def driven_record():
    """The measured force (random levels every 0.2 s, sampled at 25 Hz) and the position
    from scipy's exact response of the linear system to the linearly interpolated input
    (``scipy.signal.lsim``), plus seeded noise."""
    from scipy.signal import lsim

    t = np.linspace(0.0, 4.0, 101)
    rng = np.random.default_rng(21)
    force = np.repeat(rng.uniform(-5.0, 5.0, 21), 5)[:101]
    c, d = TRUTH["spring.c"], TRUTH["damper.d"]
    A = np.array([[0.0, 1.0], [-c, -d]])
    _, y, _ = lsim((A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))),
                   force, t, X0=[0.0, 0.0], interp=True)
    data = pd.DataFrame({"u.u": force, "s": y + SIGMA * rng.standard_normal(t.size)},
                        index=pd.Index(t, name="time"))
    return data, y


def test_measured_inputs_drive_the_model(driven_record):
    data, exact = driven_record
    model = ac.compile(DrivenOscillator)
    spec = {"c": (15.0, 1.0, 200.0), "d": (2.0, 0.01, 50.0)}
    est = estimate(model, data, spec, inputs=["u.u"], rtol=1e-10, atol=1e-12)
    assert list(est.residuals.columns) == ["s"]  # the input column is not fitted
    for name, truth in (("c", 35.0), ("d", 6.0)):
        assert abs(est.estimates[name] - truth) <= 3 * est.standard_errors[name], est
    assert est.residual_variance == pytest.approx(
        np.var(data["s"] - exact) / np.var(data["s"]), rel=0.25)
    # at the truth the driven trajectory is scipy's exact response
    at_truth = estimate(model, data, {"c": (35.0, 34.999, 35.001)}, inputs="u.u",
                        params={"d": 6.0}, rtol=1e-10, atol=1e-12, max_nfev=1)
    model_s = data["s"].to_numpy() + at_truth.residuals["s"].to_numpy()
    np.testing.assert_allclose(model_s, exact, atol=1e-7)
    axes = est.plot(n_points=50)
    assert axes[0].get_ylabel() == "s"
    # the same data without the input: the force is held at 0, the model stays at rest
    # and its output does not depend on c and d
    with pytest.warns(IdentifiabilityWarning, match="do not depend on c, d"):
        free = estimate(model, data[["s"]], spec, rtol=1e-8)
    assert free.cost > 100 * est.cost


def test_measured_inputs_bad_input_is_named(driven_record):
    data, _ = driven_record
    model = ac.compile(DrivenOscillator)
    spec = {"c": (15.0, 1.0, 200.0)}
    with pytest.raises(OptionError, match=r"no column for the input\(s\) 'w.u'"):
        estimate(model, data, spec, inputs=["w.u"])
    with pytest.raises(OptionError, match="'d' is a parameter of DrivenOscillator"):
        estimate(model, data.assign(d=1.0), spec, outputs=["s"], inputs=["d"])
    with pytest.raises(OptionError, match="single_shooting' only"):
        estimate(model, data, spec, inputs=["u.u"], method="multiple_shooting")
    with pytest.raises(OptionError, match="both as a measured output and as an input"):
        estimate(model, data, spec, outputs=["s", "u.u"], inputs=["u.u"])
    gap = data.copy()
    gap.iloc[5, 0] = np.nan
    with pytest.raises(OptionError, match="'u.u' has missing"):
        estimate(model, gap, spec, inputs=["u.u"])


def test_measured_inputs_held_match_the_zero_order_hold_response(driven_record):
    """``input_interpolation="hold"``: the driven trajectory at the truth is scipy's exact
    zero-order-hold response (``lsim(interp=False)``), and the acceleration at each sample
    is computed with the input's value there."""
    from scipy.signal import lsim

    data, _ = driven_record
    model = ac.compile(DrivenOscillator)
    t, force = data.index.to_numpy(), data["u.u"].to_numpy()
    c, d = TRUTH["spring.c"], TRUTH["damper.d"]
    _, exact, states = lsim((np.array([[0.0, 1.0], [-c, -d]]), np.array([[0.0], [1.0]]),
                             np.array([[1.0, 0.0]]), np.zeros((1, 1))), force, t,
                            X0=[0.0, 0.0], interp=False)
    est = estimate(model, data.assign(a=0.0), {"c": (35.0, 34.999, 35.001)},
                   outputs=["s", "a"], weights={"s": 1.0, "a": 1.0}, inputs=["u.u"],
                   input_interpolation="hold", params={"d": 6.0}, rtol=1e-10, atol=1e-12,
                   max_nfev=1)
    model_s = data["s"].to_numpy() + est.residuals["s"].to_numpy()
    np.testing.assert_allclose(model_s, exact, atol=1e-7)
    # a = u - c s - d v at every sample, with the input's held value there (from the
    # right: the new level at a step)
    accel = est.residuals["a"].to_numpy()
    np.testing.assert_allclose(accel, force - c * states[:, 0] - d * states[:, 1], atol=1e-6)


class DrivenCubicSpring(CubicSpring):
    """:class:`CubicSpring` pulled by a top-level force input through its algebraic
    spring law: ``w^3/c^2 + w = c s - u``."""

    u = RealInput()

    def equations(self):
        yield der(self.s) == self.v
        yield der(self.v) == -self.w - self.d * self.v
        yield self.w**3 / self.c**2 + self.w == self.c * self.s - self.u.u


def test_measured_inputs_with_an_algebraic_variable(driven_record):
    """The input enters a nonlinear algebraic equation: w is re-solved with the input's
    value at each sample; the trajectory against scipy's solve_ivp (Radau, w by a cubic
    root) with the same linearly interpolated input."""
    from scipy.integrate import solve_ivp

    data, _ = driven_record
    model = ac.compile(DrivenCubicSpring)
    assert model.problem.n_z == 1
    t, force = data.index.to_numpy(), data["u.u"].to_numpy()
    c, d = 35.0, 6.0

    def spring(s, u):
        roots = np.roots([1.0 / c**2, 0.0, 1.0, -(c * s - u)])
        return float(roots[np.argmin(np.abs(roots.imag))].real)

    def rhs(time, y):
        w = spring(y[0], np.interp(time, t, force))
        return [y[1], -w - d * y[1]]

    ref = solve_ivp(rhs, (t[0], t[-1]), [0.1, 0.0], method="Radau", t_eval=t, rtol=1e-11,
                    atol=1e-13, max_step=0.04)
    w_ref = np.array([spring(s, u) for s, u in zip(ref.y[0], force)])
    frame = data.assign(w=0.0, s=0.0)
    est = estimate(model, frame, {"c": (35.0, 34.999, 35.001)}, outputs=["s", "w"],
                   weights={"s": 1.0, "w": 1.0}, inputs=["u.u"], params={"d": 6.0},
                   rtol=1e-10, atol=1e-12, max_nfev=1)
    np.testing.assert_allclose(est.residuals["s"], ref.y[0], atol=1e-6)
    np.testing.assert_allclose(est.residuals["w"], w_ref, atol=1e-5)
