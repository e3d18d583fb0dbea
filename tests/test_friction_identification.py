"""Friction identification on the SRPV actuator test rig (issue 18), the quick form of
``examples/friction_identification.py``: 1.25 s at 250 Hz instead of 3 s at 1 kHz.

The references are independent of the estimator: the LuGre constants the data were
generated with (``TRUTH``, which the estimator does not see: it starts from guesses 25-50 %
off), and the known sensor noise (with weights ``1/sigma^2`` the residual variance of a
correct fit is 1).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from acausal.errors import AssumedStartWarning
from tests.example_scripts import load

fi = load("friction_identification", reuse=True)

DURATION, RATE = 1.25, 250.0
#: Looser stopping than the example's (the cost is flat to 1e-6 here at rtol 1e-7).
QUICK = {"rtol": 1e-7, "atol": 1e-9,
         "least_squares_options": {"xtol": 1e-5, "ftol": 1e-6}}


@pytest.fixture(scope="module")
def rig():
    return fi.bench()


@pytest.fixture(scope="module")
def record(rig):
    return fi.measurements(rig, DURATION, RATE)


@pytest.fixture(scope="module")
def fit(rig, record):
    data, _ = record
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an IdentifiabilityWarning would fail here
        warnings.simplefilter("ignore", AssumedStartWarning)
        est = fi.estimate(rig, data, fi.GUESS,
                          weights={n: 1.0 / s**2 for n, s in fi.NOISE.items()},
                          params=fi.EXCITATION, **QUICK)
    return est


def test_the_excitation_has_stick_slip_and_sliding_phases(record):
    """The design of the experiment: the truth's piston sticks (|v| < 0.1 mm/s) and slides
    well above the Stribeck velocity (|v| > 5 vs) in the record, in both directions."""
    _, clean = record
    v = clean["piston.v"]
    assert np.mean(np.abs(v) < 1e-4) > 0.05
    vs = fi.TRUTH["piston.vs"]
    assert np.mean(v > 5 * vs) > 0.2 and np.mean(v < -5 * vs) > 0.1
    # stick-slip: the friction force while stuck exceeds the Coulomb level (breakaway)
    assert np.max(np.abs(clean["piston.F_fric"])) > 1.5 * fi.TRUTH["piston.Fc"]


def test_identifiable_constants_within_5_percent_intervals_cover_the_truth(fit):
    assert fit.success and fit.not_identifiable == []
    table = fi.table(fit)
    assert table["covers"].all(), table
    for name in ("piston.Fs", "piston.Fc", "piston.Fv", "piston.vs", "piston.sigma0"):
        assert abs(table.loc[name, "error_%"]) < 5.0, table
        assert table.loc[name, "rel_error"] < 0.05
        # the fit moved from its guess (25-50 % off) to the truth
        assert abs(fi.GUESS[name][0] / fi.TRUTH[name] - 1) > 0.2


def test_sigma1_is_the_poorly_identifiable_one(fit):
    """The micro-damping acts only while the bristles move relative to the piston
    (breakaway and the stick phases): its relative standard error is the largest by far,
    and it is correlated with the Stribeck velocity."""
    rel = fi.table(fit)["rel_error"]
    assert rel.idxmax() == "piston.sigma1"
    assert rel["piston.sigma1"] > 3 * rel.drop("piston.sigma1").max()
    names = fit.names
    i, j = names.index("piston.sigma1"), names.index("piston.vs")
    assert abs(fit.correlation[i, j]) > 0.6


def test_residuals_match_the_sensor_noise(fit, record):
    """Weights 1/sigma^2 of the known noise: the residual variance is 1 and the residuals'
    spread per output is the noise's."""
    assert fit.residual_variance == pytest.approx(1.0, rel=0.1)
    for name, sigma in fi.NOISE.items():
        assert np.std(fit.residuals[name]) == pytest.approx(sigma, rel=0.1)


def test_sensitivities_of_the_srpv_actuator_match_central_differences(rig):
    """Issue 18: the forward sensitivities on the SRPV actuator (LuGre piston between two
    chambers) against central differences of two tight simulations per parameter, over the
    first stick-slip cycle (0.6 s: break-away, sliding, re-stick). The differences' own error
    (step 1e-4 relative, rtol 1e-10) bounds the agreement."""
    from acausal.analysis import sensitivities

    params = {**fi.TRUTH, **fi.EXCITATION}
    names = ["piston.Fs", "piston.Fc", "piston.Fv"]
    outputs = ["piston.s", "lower.p"]
    tight = {"n_points": 61, "rtol": 1e-10, "atol": 1e-12}
    r = sensitivities(rig, 0.6, names, outputs=outputs, params=params, **tight)
    for name in names:
        h = 1e-4 * params[name]
        up = rig.simulate(0.6, params={**params, name: params[name] + h}, **tight)
        down = rig.simulate(0.6, params={**params, name: params[name] - h}, **tight)
        for out in outputs:
            fd = (up[out] - down[out]) / (2 * h)
            scale = np.max(np.abs(fd))
            assert scale > 0, (name, out)
            err = np.max(np.abs(r.sensitivity(out, name) - fd))
            assert err <= 2e-4 * scale, (name, out, err, scale)  # measured: 1.5e-6 to 2.7e-5
