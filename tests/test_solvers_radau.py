"""The torn blocks' linear algebra in the ODE form (found through Radau on the SRPV case).

Radau and BDF stopped on the SRPV two-valve oscillation case at t = 1.037 s with a NaN
Jacobian ("array must not contain infs or NaNs", or SuperLU's "Factor is exactly singular"
on the sparse path): CasADi's sparse ``"qr"`` linear solver, then used for the torn blocks,
returns NaN for a well-conditioned block Jacobian with entries near 1e-150, which a pin
angle driven to exactly zero by Newton produces. The models here reproduce that with a
coupling coefficient of 1e-160.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np
import pytest

import acausal.solvers.problem_functions as functions
from acausal.errors import SolverError
from acausal.solvers import SOLVERS, DAEProblem, simulate
from acausal.solvers.problem_functions import ProblemFunctions

E = ca.SX(0, 1)
A0 = 0.6823278038280193  # the real root of a + a^3 = 1


def _tiny_coupling() -> DAEProblem:
    """x' = -a with the torn block a + a^3 = x, b + b^3 = eps a (eps = 1e-160): its
    Jacobian has the column [1 + 3 a^2, -eps]; b does not act back on a or x."""
    t, x = ca.SX.sym("time"), ca.SX.sym("x")
    a, b, eps = ca.SX.sym("a"), ca.SX.sym("b"), ca.SX.sym("eps")
    return DAEProblem(t=t, x=x, z=ca.vertcat(a, b), p=eps, ode=-a,
                      alg=ca.vertcat(a + a**3 - x, b + b**3 - eps * a), x_names=["x"],
                      z_names=["a", "b"], p_names=["eps"], p_values=[1e-160], x_start=[1.0],
                      z_start=[A0, 1e-160 * A0], outputs={}, fixed={"x": 1.0},
                      name="TinyCoupling")


def _time_of(a: np.ndarray) -> np.ndarray:
    """Exact time at which the tiny-coupling model has `a`: (1 + 3 a^2) a' = -a gives
    t = ln(a0 / a) + 1.5 (a0^2 - a^2)."""
    return np.log(A0 / a) + 1.5 * (A0**2 - a**2)


@pytest.mark.parametrize("solver", SOLVERS)
def test_tiny_entries_in_a_torn_block_jacobian_break_no_solver(solver: str) -> None:
    res = simulate(_tiny_coupling(), 2.0, solver, n_points=21)
    assert res.status == "success" and res.time[-1] == 2.0
    a = res["a"]
    assert np.max(np.abs(_time_of(a) - res.time)) < 1e-3  # the analytic solution
    assert np.allclose(res["b"], 1e-160 * a, rtol=1e-6, atol=0.0)
    # without the coupling the states are the same: the tiny entry changes nothing
    ref = simulate(_tiny_coupling(), 2.0, solver, n_points=21, params={"eps": 0.0})
    assert np.allclose(res["x"], ref["x"], rtol=1e-12, atol=1e-14)


def test_rhs_jacobian_through_the_torn_block_is_finite_and_exact() -> None:
    P = _tiny_coupling()
    fns = ProblemFunctions(P)
    p, x, guess = np.array([1e-160]), np.array([0.9]), np.array(P.z_start)
    xd, z = (np.asarray(v).ravel() for v in fns.rhs(0.0, x, p, guess))
    assert np.isfinite(xd).all() and abs(z[0] + z[0]**3 - 0.9) < 1e-14  # Newton ran
    J = float(fns.rhs_jac(0.0, x, p, guess))
    assert J == pytest.approx(-1.0 / (1.0 + 3.0 * z[0]**2), rel=1e-12)  # -da/dx


def _one_block(f: Callable[[ca.SX], ca.SX], z_start: float) -> ProblemFunctions:
    """The functions of ``x' = -a`` with the torn block ``f(a) = x`` (x starts at 1)."""
    t, x, a = ca.SX.sym("time"), ca.SX.sym("x"), ca.SX.sym("a")
    P = DAEProblem(t=t, x=x, z=a, p=E, ode=-a, alg=f(a) - x, x_names=["x"], z_names=["a"],
                   p_names=[], p_values=[], x_start=[1.0], z_start=[z_start], outputs={})
    return ProblemFunctions(P)


def test_a_nan_newton_step_does_not_pass_for_a_solution() -> None:
    """a + 0.1 a^1.5 = x from the guess a = 0, where d/da is 0 * inf = NaN: the Newton step
    is NaN and the rootfinder hands back its guess. CasADi's norm_inf skips NaN, so the
    step test must not rely on it alone: z is NaN there, not the unsolved a = 0."""
    fns = _one_block(lambda a: a + 0.1 * a * ca.sqrt(a), z_start=0.92)
    none = np.zeros(0)
    assert np.isnan(float(fns.alg_jac_z(0.0, 0.0, 0.5, none)))  # the premise
    assert np.isnan(float(fns.z_solver(0.0, 0.0, 0.5, none)))
    assert np.isnan(float(fns.rhs(0.0, 0.5, none, 0.0)[0]))
    # from a guess where Newton works the same block is solved
    z = float(fns.z_solver(0.4, 0.0, 0.5, none))
    assert z + 0.1 * z**1.5 == pytest.approx(0.5, abs=1e-12)


def test_an_infinite_block_jacobian_does_not_pass_for_a_solution() -> None:
    """a + 0.1 sqrt(a) = x from the guess a = 0, where d/da is infinite: the Newton step
    J^-1 r is 0 whatever the residual, so the step test alone would accept the unsolved
    guess; z is NaN there, and from a guess where Newton works the block is solved."""
    fns = _one_block(lambda a: a + 0.1 * ca.sqrt(a), z_start=0.9)
    none = np.zeros(0)
    assert np.isinf(float(fns.alg_jac_z(0.0, 0.0, 0.5, none)))  # the premise
    assert np.isnan(float(fns.z_solver(0.0, 0.0, 0.5, none)))
    z = float(fns.z_solver(0.4, 0.0, 0.5, none))
    assert z + 0.1 * np.sqrt(z) == pytest.approx(0.5, abs=1e-12)


def test_casadis_sparse_qr_is_why_the_torn_blocks_use_lapack(monkeypatch) -> None:
    """With CasADi's sparse "qr" for the torn blocks, the tiny coupling stops Radau at the
    start (NaN Jacobian); the step test rejects the guess that Newton could not move, so
    no solver gets a wrong answer instead (LSODA used to return x(2) = -0.36, x' frozen)."""
    if np.isfinite(np.asarray(ca.solve(ca.DM([[1.0, 0.0], [1e-160, 1.0]]), ca.DM([1.0, 1.0]),
                                       "qr"))).all():
        pytest.skip("this CasADi's sparse qr handles tiny entries")
    monkeypatch.setattr(functions, "Z_LINEAR_SOLVER", "qr")
    with pytest.raises(SolverError) as info:
        simulate(_tiny_coupling(), 2.0, "Radau", rootfinder_options={"linear_solver": "qr"})
    assert info.value.time == 0.0
    with pytest.raises(SolverError):  # was a "success" with a wrong result
        simulate(_tiny_coupling(), 2.0, "LSODA", rootfinder_options={"linear_solver": "qr"})
