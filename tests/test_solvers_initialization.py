"""initialize(): fixed start values, initial equations, steady state, structural choices and
the errors that name what is wrong."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from acausal.errors import EvaluationError, InitializationError, UnknownNameError
from acausal.solvers import DAEProblem, initialize, simulate
from acausal.solvers import reference_problems as ex
from acausal.solvers.counters import BUILD_COUNTS

E = ca.SX(0, 1)


def _two_tanks(init=None, fixed=None, names=None) -> DAEProblem:
    """Two states h1, h2 draining into each other; start values 0.3 and 0.7.

    `init(h)` returns the initial equations in terms of the state symbols.
    """
    t, h = ca.SX.sym("time"), ca.SX.sym("h", 2)
    q = h[0] - h[1]
    return DAEProblem(
        t=t, x=h, z=E, p=E, ode=ca.vertcat(-q, q), alg=E, x_names=["tank1.h", "tank2.h"],
        z_names=[], p_names=[], p_values=[], x_start=[0.3, 0.7], z_start=[],
        outputs={"pipe.q": q}, fixed=fixed or {},
        initial_equations=E if init is None else init(h), initial_equation_names=names or [])


def test_fixed_start_values_are_taken_directly():
    x0, z0, info = initialize(ex.mass_spring_damper(s0=0.25, v0=-1.0), full_output=True)
    np.testing.assert_array_equal(x0, [0.25, -1.0])
    assert z0.size == 0 and info.method == "explicit" and info.assumed_fixed == []


def test_start_values_of_undetermined_states_are_assumed_fixed_and_reported():
    P = ex.rc_circuit(algebraic_current=True, v0=0.2, fixed=False)
    x0, z0, info = initialize(P, full_output=True)
    assert info.assumed_fixed == ["C.v"]
    np.testing.assert_allclose(x0, [0.2])
    np.testing.assert_allclose(z0, [(1.0 - 0.2) / 2.0])
    assert "C.v = start value (assumed fixed)" in info.conditions


def test_initial_equation_with_a_derivative_determines_the_state():
    # der(C.v) = 0.25  ->  (V - v) / (R C) = 0.25  ->  v = 1 - 0.25 = 0.75
    P0 = ex.rc_circuit(algebraic_current=True, fixed=False)
    dv = ca.SX.sym("der(C.v)")
    P = DAEProblem(t=P0.t, x=P0.x, z=P0.z, p=P0.p, ode=P0.ode, alg=P0.alg,
                   x_names=P0.x_names, z_names=P0.z_names, p_names=P0.p_names,
                   p_values=P0.p_values, x_start=P0.x_start, z_start=P0.z_start,
                   outputs=P0.outputs, initial_equations=dv - 0.25, xdot=dv,
                   initial_equation_names=["der(C.v) = 0.25 in init"])
    x0, z0, info = initialize(P, full_output=True)
    assert info.assumed_fixed == [] and info.method == "newton"
    np.testing.assert_allclose(x0, [0.75], atol=1e-12)
    np.testing.assert_allclose(z0, [0.125], atol=1e-12)
    res = simulate(P, 1.0, "idas")
    assert res["der(C.v)"][0] == pytest.approx(0.25, abs=1e-9)


def test_structural_choice_assumes_the_first_free_state():
    # one initial equation tank1.h + tank2.h = 2 for two states: tank1.h is assumed fixed
    P = _two_tanks(init=lambda h: h[0] + h[1] - 2.0, names=["total volume"])
    x0, _, info = initialize(P, full_output=True)
    assert info.assumed_fixed == ["tank1.h"]
    np.testing.assert_allclose(x0, [0.3, 1.7])


def test_fixed_values_of_algebraics_and_aliases_determine_states():
    P0 = ex.rc_circuit(algebraic_current=True, fixed=False)
    for name, value, v_expected in (("R.i", 0.25, 0.5), ("R.v", 0.2, 0.8)):
        P0.fixed = {name: value}
        P = DAEProblem(t=P0.t, x=P0.x, z=P0.z, p=P0.p, ode=P0.ode, alg=P0.alg,
                       x_names=P0.x_names, z_names=P0.z_names, p_names=P0.p_names,
                       p_values=P0.p_values, x_start=P0.x_start, z_start=P0.z_start,
                       outputs=P0.outputs, fixed={name: value})
        x0, _, info = initialize(P, full_output=True)
        assert info.assumed_fixed == []
        np.testing.assert_allclose(x0, [v_expected], atol=1e-12)


def test_steady_state_initialization_with_parameters_and_no_rebuild():
    P = ex.mass_spring_damper()
    x0, _ = initialize(P, {"F": 2.0}, steady_state=True)
    np.testing.assert_allclose(x0, [0.5, 0.0], atol=1e-12)  # s = F / k
    built = BUILD_COUNTS["initialization"]
    x0, _ = initialize(P, {"F": 8.0, "k": 2.0}, steady_state=True)
    np.testing.assert_allclose(x0, [4.0, 0.0], atol=1e-12)
    assert BUILD_COUNTS["initialization"] == built
    res = simulate(P, 5.0, params={"F": 2.0}, steady_state_init=True)
    np.testing.assert_allclose(res["mass.s"], 0.5, atol=1e-9)


def _free_mass() -> DAEProblem:
    t, s, v, p = ca.SX.sym("time"), ca.SX.sym("s"), ca.SX.sym("v"), ca.SX.sym("p", 2)
    return DAEProblem(t=t, x=ca.vertcat(s, v), z=E, p=p, ode=ca.vertcat(v, p[1] - p[0] * v),
                      alg=E, x_names=["mass.s", "mass.v"], z_names=[], p_names=["d", "F"],
                      p_values=[0.5, 0.0], x_start=[3.0, 1.0], z_start=[], outputs={})


def test_steady_state_of_a_free_mass_keeps_the_position_start_value():
    # der(s) = v, der(v) = F - d v: steady state determines v twice and s not at all
    P = _free_mass()
    x0, _, info = initialize(P, steady_state=True, full_output=True)
    np.testing.assert_allclose(x0, [3.0, 0.0], atol=1e-12)
    assert info.assumed_fixed == ["mass.s"]
    assert info.redundant == ["der(mass.v) = 0 (steady state)"]
    with pytest.raises(InitializationError) as err:
        initialize(P, {"F": 1.0}, steady_state=True)  # v = 0 and v = F / d conflict
    assert set(err.value.equations) == {"der(mass.s) = 0 (steady state)",
                                        "der(mass.v) = 0 (steady state)"}


def test_conflicting_fixed_value_and_initial_equation_are_both_named():
    P = _two_tanks(init=lambda h: h[0] - 0.5, names=["level of tank 1"],
                   fixed={"tank1.h": 0.3})
    with pytest.raises(InitializationError) as info:
        initialize(P)
    err = info.value
    assert err.variables == ["tank1.h"]
    assert set(err.equations) == {"tank1.h = 0.3 (fixed start value)", "level of tank 1"}
    assert "over-determined" in str(err) and "level of tank 1" in str(err)
    with pytest.raises(InitializationError):
        simulate(P, 1.0)


def test_consistent_redundant_conditions_are_accepted():
    P = _two_tanks(init=lambda h: h[0] - 0.3, names=["level of tank 1"],
                   fixed={"tank1.h": 0.3})
    x0, _, info = initialize(P, full_output=True)
    np.testing.assert_allclose(x0, [0.3, 0.7])
    # initial equations are matched before fixed values, so the fixed value is the extra one
    assert info.redundant == ["tank1.h = 0.3 (fixed start value)"] and info.residual < 1e-12


def test_structurally_underdetermined_algebraics_are_named():
    t, x, z = ca.SX.sym("time"), ca.SX.sym("x"), ca.SX.sym("z", 2)
    P = DAEProblem(t=t, x=x, z=z, p=E, ode=-x, alg=ca.vertcat(z[0] - x, z[0] - 2 * x),
                   x_names=["x"], z_names=["a.y", "b.w"], p_names=[], p_values=[],
                   x_start=[1.0], z_start=[0.0, 0.0], outputs={},
                   residual_names=["eq1 in a", "eq2 in a"])
    with pytest.raises(InitializationError) as info:
        initialize(P)
    assert info.value.variables == ["b.w"]
    assert "under-determined" in str(info.value) and "b.w" in str(info.value)


def _atan_problem() -> DAEProblem:
    t, x, z = ca.SX.sym("time"), ca.SX.sym("x"), ca.SX.sym("z")
    return DAEProblem(t=t, x=x, z=z, p=E, ode=-x, alg=ca.atan(z) - x, x_names=["x"],
                      z_names=["z"], p_names=[], p_values=[], x_start=[0.5], z_start=[10.0],
                      outputs={}, fixed={"x": 0.5}, residual_names=["atan law"])


def test_newton_failure_falls_back_to_least_squares():
    P = _atan_problem()
    x0, z0, info = initialize(P, full_output=True)
    assert info.method == "newton"
    np.testing.assert_allclose(z0, [np.tan(0.5)], rtol=1e-9)
    system = next(v for k, v in P._cache.items() if k[0] == "initialization")
    system.newton = lambda *args: np.full(2, np.nan)  # a Newton that fails
    x0, z0, info = initialize(P, full_output=True)
    assert info.method == "least_squares"
    np.testing.assert_allclose(z0, [np.tan(0.5)], rtol=1e-9)


def test_no_solution_is_reported_with_the_equations_left_unsatisfied():
    t, x, z = ca.SX.sym("time"), ca.SX.sym("x"), ca.SX.sym("z")
    P = DAEProblem(t=t, x=x, z=z, p=E, ode=-x, alg=z**2 + 1 + x**2, x_names=["x"],
                   z_names=["z"], p_names=[], p_values=[], x_start=[0.0], z_start=[1.0],
                   outputs={}, residual_names=["impossible law in pipe"])
    with pytest.raises(InitializationError, match="did not converge") as info:
        initialize(P)
    assert info.value.equations[0] == "impossible law in pipe"


def test_nan_at_the_start_point_names_the_outputs():
    with pytest.raises(EvaluationError) as info:
        initialize(ex.nan_at_start(), steady_state=True)
    assert "valve.q" in info.value.variables and "der(tank.h)" in info.value.variables
    assert info.value.equations == ["der(tank.h) = 0 (steady state)"]


def test_fixed_value_of_an_unknown_name_is_rejected():
    P = ex.rc_circuit()
    P.fixed = {"C.vv": 1.0}
    with pytest.raises(UnknownNameError, match="did you mean 'C.v'"):
        initialize(P)
