"""PointMap: a CasADi function at many points through zero-copy buffers, against CasADi's own
mapped call on DM (an independent path through the SWIG conversions) and against numpy."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from acausal.solvers.mapped import PointMap


def _function() -> ca.Function:
    """(t, x[3], p[2]) -> (y[2], J = dy/dx, a sparse 2x3 matrix)."""
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    y = ca.vertcat(p[0] * ca.sin(x[0]) + t, p[1] * x[2] ** 2)
    return ca.Function("f", [t, x, p], [y, ca.jacobian(y, x)], ["t", "x", "p"], ["y", "J"])


def test_values_match_casadis_mapped_call_with_shared_and_per_point_inputs() -> None:
    f = _function()
    rng = np.random.default_rng(1)
    n = 7
    t = rng.normal(size=(1, n))
    X = np.asfortranarray(rng.normal(size=(3, n)))
    p = rng.normal(size=2)
    y, J = PointMap(f)(n, t, X, p)
    ref_y, ref_J = (np.asarray(v) for v in f.map(n)(ca.DM(t), ca.DM(X), ca.DM(p)))
    np.testing.assert_array_equal(y, ref_y)
    np.testing.assert_array_equal(J, ref_J)  # sparse output, densified like DM.full()
    # the closed form, point by point
    np.testing.assert_allclose(y[0], p[0] * np.sin(X[0]) + t[0], rtol=1e-15)
    np.testing.assert_allclose(J[0, 0::3], p[0] * np.cos(X[0]), rtol=1e-15)
    np.testing.assert_allclose(J[1, 2::3], 2 * p[1] * X[2], rtol=1e-15)
    assert not J[0, 1::3].any() and not J[1, 0::3].any()


def test_parameters_per_point_c_ordered_input_and_one_point() -> None:
    f = _function()
    rng = np.random.default_rng(2)
    n = 5
    rows = rng.normal(size=(n, 3))  # C-ordered (points x states): its transpose is passed
    P = rng.normal(size=(2, n))
    y, _ = PointMap(f)(n, np.arange(n, dtype=float)[None, :], rows.T, np.ascontiguousarray(P))
    np.testing.assert_allclose(y[0], P[0] * np.sin(rows[:, 0]) + np.arange(n), rtol=1e-15)
    np.testing.assert_allclose(y[1], P[1] * rows[:, 2] ** 2, rtol=1e-15)
    y1, _ = PointMap(f)(1, [[0.5]], rows[:1].T, P[:, :1])
    np.testing.assert_allclose(y1[:, 0], y[:, 0] + [0.5, 0.0], rtol=1e-15)


def test_nan_passes_through_as_in_casadi() -> None:
    f = _function()
    X = np.array([[np.nan, 0.0], [0.0, 0.0], [1.0, np.inf]])
    y, _ = PointMap(f)(2, np.zeros((1, 2)), X, np.ones(2))
    assert np.isnan(y[0, 0]) and y[1, 1] == np.inf


def test_wrong_shapes_and_matrix_inputs_are_named_errors() -> None:
    f = _function()
    pm = PointMap(f)
    with pytest.raises(ValueError, match=r"input 'x' has shape \(3, 4\), expected \(3, 5\)"):
        pm(5, np.zeros((1, 5)), np.zeros((3, 4)), np.zeros(2))
    with pytest.raises(ValueError, match="input 'p' has 3 values for all points, expected 2"):
        pm(5, np.zeros((1, 5)), np.zeros((3, 5)), np.zeros(3))
    with pytest.raises(TypeError, match="takes 3 inputs, got 2"):
        pm(5, np.zeros((1, 5)), np.zeros((3, 5)))
    A = ca.SX.sym("A", 2, 2)
    with pytest.raises(ValueError, match="input 'i0' is not a dense column"):
        PointMap(ca.Function("g", [A], [ca.trace(A)]))
