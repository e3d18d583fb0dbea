"""Polishing the algebraic variables at the output points (``ProblemFunctions.polish_z``):
one Newton and one chord step from the integrator's value, the rootfinder where that does
not pass the step test, the integrator's value where there is no solution.

The reference is a cubic solved independently with numpy: ``x' = -x`` (so ``x = x0 e^-t``)
and an algebraic ``z`` with ``z^3 + a z - x = 0`` that does not feed back into the state, the
case where IDAS's error test (``suppress_algebraic``) leaves z loosest.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from acausal.problem import DAEProblem
from acausal.solvers import simulate
from acausal.solvers.problem_functions import get_functions


def cubic_problem(a: float = 0.5, x0: float = 2.0) -> DAEProblem:
    t, x, z, p = ca.SX.sym("time"), ca.SX.sym("x"), ca.SX.sym("z"), ca.SX.sym("a")
    return DAEProblem(t=t, x=x, z=z, p=p, ode=-x, alg=z**3 + p * z - x, x_names=["x"],
                      z_names=["z"], p_names=["a"], p_values=np.array([a]),
                      x_start=np.array([x0]), z_start=np.array([1.0]), fixed={"x": x0},
                      outputs={"y": z}, name="Cubic")


def real_root(a: float, x: float) -> float:
    """The one real root of ``z^3 + a z - x`` (a > 0), by numpy."""
    roots = np.roots([1.0, 0.0, a, -x])
    return float(roots[np.argmin(np.abs(roots.imag))].real)


def test_z_at_the_output_points_solves_the_residual():
    P = cubic_problem()
    res = simulate(P, 3.0, rtol=1e-4, atol=1e-6, n_points=61)
    expected = [real_root(0.5, xv) for xv in res["x"]]
    np.testing.assert_allclose(res["y"], expected, rtol=1e-9)  # Z_STEP_TOL 1e-8
    np.testing.assert_allclose(res["x"], 2.0 * np.exp(-res.time), rtol=1e-3)


def test_far_guesses_fall_back_to_the_rootfinder_and_no_solution_keeps_the_guess():
    P = cubic_problem()
    fns = get_functions(P)
    time = np.array([0.0, 1.0, 2.0, 3.0])
    X = np.array([[2.0], [1.0], [0.5], [5.0]])
    # close guesses (Newton + chord pass), a far one (the rootfinder), a NaN one (no
    # solution from there: kept)
    truth = np.array([real_root(0.5, xv) for xv in X[:, 0]])
    Z = np.array([[truth[0] * (1 + 1e-6)], [truth[1] - 1e-5], [40.0], [np.nan]])
    out = fns.polish_z(time, X, np.array([0.5]), Z)
    np.testing.assert_allclose(out[:3, 0], truth[:3], rtol=1e-12)
    assert np.isnan(out[3, 0])


def test_one_parameter_vector_per_row():
    P = cubic_problem()
    fns = get_functions(P)
    a = np.array([0.5, 1.0, 2.0])
    X = np.array([[1.0], [1.0], [1.0]])
    out = fns.polish_z(np.zeros(3), X, a[:, None], np.full((3, 1), 0.6))
    np.testing.assert_allclose(out[:, 0], [real_root(av, 1.0) for av in a], rtol=1e-12)
