"""linearize(): exact matrices of linear models, elimination of algebraic variables, and
operating points that take effect."""

from __future__ import annotations

import control
import numpy as np
import pytest

from acausal.errors import UnknownNameError
from acausal.solvers import linearize, simulate
from acausal.solvers import reference_problems as ex
from acausal.solvers.counters import BUILD_COUNTS


def test_linear_model_gives_the_hand_derived_matrices():
    m, c, k = 2.0, 0.6, 8.0
    P = ex.mass_spring_damper(m=m, c=c, k=k)
    sys = linearize(P, inputs=["F"], outputs=["mass.s", "spring.f", "mass.a"])
    assert isinstance(sys, control.StateSpace)
    np.testing.assert_allclose(sys.A, [[0, 1], [-k / m, -c / m]], atol=1e-14)
    np.testing.assert_allclose(sys.B, [[0], [1 / m]], atol=1e-14)
    np.testing.assert_allclose(sys.C, [[1, 0], [-k, 0], [-k / m, -c / m]], atol=1e-14)
    np.testing.assert_allclose(sys.D, [[0], [0], [1 / m]], atol=1e-14)
    assert sys.state_labels == ["mass.s", "mass.v"]
    assert sys.input_labels == ["F"]
    assert sys.output_labels == ["mass_s", "spring_f", "mass_a"]  # '.' is reserved there
    # the poles are those of m s^2 + c s + k
    np.testing.assert_allclose(sorted(np.linalg.eigvals(sys.A), key=np.imag),
                               sorted(np.roots([m, c, k]), key=np.imag), atol=1e-12)


def test_defaults_are_problem_inputs_and_states():
    sys = linearize(ex.mass_spring_damper())
    assert sys.input_labels == ["F"] and sys.output_labels == ["mass_s", "mass_v"]
    np.testing.assert_allclose(sys.C, np.eye(2))


def test_algebraic_variables_are_eliminated_by_the_implicit_function_theorem():
    V, R, C = 1.0, 2.0, 0.5
    P = ex.rc_circuit(algebraic_current=True, V=V, R=R, C=C)
    sys = linearize(P, inputs=["V"], outputs=["R.i", "C.v"])
    np.testing.assert_allclose(sys.A, [[-1 / (R * C)]], atol=1e-14)
    np.testing.assert_allclose(sys.B, [[1 / (R * C)]], atol=1e-14)
    np.testing.assert_allclose(sys.C, [[-1 / R], [1]], atol=1e-14)
    np.testing.assert_allclose(sys.D, [[1 / R], [0]], atol=1e-14)
    # same as the explicit formulation
    sys2 = linearize(ex.rc_circuit(V=V, R=R, C=C), inputs=["V"], outputs=["R.i", "C.v"])
    for a, b in ((sys.A, sys2.A), (sys.B, sys2.B), (sys.C, sys2.C), (sys.D, sys2.D)):
        np.testing.assert_allclose(a, b, atol=1e-14)


def test_no_inputs_give_the_autonomous_system():
    # with the algebraic current eliminated: C.v' = -C.v / (R C), C.i = (V - C.v) / R
    R, C = 2.0, 0.5
    sys = linearize(ex.rc_circuit(algebraic_current=True, R=R, C=C), inputs=[],
                    outputs=["C.i", "C.v"])
    assert sys.ninputs == 0 and sys.B.shape == (1, 0) and sys.D.shape == (2, 0)
    np.testing.assert_allclose(sys.A, [[-1 / (R * C)]], atol=1e-14)
    np.testing.assert_allclose(sys.C, [[-1 / R], [1]], atol=1e-14)
    assert sys.output_labels == ["C_i", "C_v"]
    # one state: built around python-control 0.10.2's (1, 0) bug, and still usable there
    np.testing.assert_allclose(sys.poles(), [-1 / (R * C)], atol=1e-14)
    T = np.linspace(0.0, 1.0, 11)
    resp = control.initial_response(sys, T=T, X0=[1.0])
    np.testing.assert_allclose(resp.outputs[1], np.exp(-T / (R * C)), rtol=1e-6)
    np.testing.assert_allclose(resp.outputs[0], -np.exp(-T / (R * C)) / R, rtol=1e-6)
    # a linear model: the free response of its linearization is the simulation (F = 0)
    P = ex.mass_spring_damper(s0=1.0, v0=0.5)
    free = linearize(P, inputs=[], outputs=["mass.s", "spring.f"])
    assert free.B.shape == (2, 0) and free.D.shape == (2, 0)
    res = simulate(P, 4.0, "idas", rtol=1e-10, atol=1e-12)
    resp = control.initial_response(free, T=res.time, X0=[1.0, 0.5])
    np.testing.assert_allclose(resp.outputs[0], res["mass.s"], atol=1e-6)
    np.testing.assert_allclose(resp.outputs[1], res["spring.f"], atol=1e-5)


def test_the_operating_point_takes_effect_on_a_nonlinear_model():
    g, L = 9.81, 1.0
    P = ex.pendulum(g=g, L=L)
    down = linearize(P, at={"pendulum.phi": 0.0})
    up = linearize(P, at={"pendulum.phi": np.pi})
    assert down.A[1, 0] == pytest.approx(-g / L)
    assert up.A[1, 0] == pytest.approx(g / L)
    assert not np.allclose(down.A, up.A)
    # None: the initialization point (phi0 = 0.5)
    init = linearize(P)
    assert init.A[1, 0] == pytest.approx(-g / L * np.cos(0.5))
    # a Result: its final point
    res = simulate(P, 1.3, "idas", rtol=1e-9, atol=1e-11)
    at_end = linearize(P, at=res)
    assert at_end.A[1, 0] == pytest.approx(-g / L * np.cos(res.final("pendulum.phi")),
                                           rel=1e-9)
    # parameters take effect too, and nothing is rebuilt for them
    built = BUILD_COUNTS["linearization"]
    longer = linearize(P, at={"pendulum.phi": 0.0}, params={"L": 4.0})
    assert longer.A[1, 0] == pytest.approx(-g / 4.0)
    assert linearize(P, at={"pendulum.phi": 0.0, "g": 1.0}).A[1, 0] == pytest.approx(-1.0)
    assert BUILD_COUNTS["linearization"] == built


def test_operating_point_of_a_dae_solves_the_algebraic_variables():
    P = ex.rc_circuit(algebraic_current=True)
    sys = linearize(P, at={"C.v": 0.7, "R.i": 123.0}, outputs=["R.i"])  # R.i only a guess
    np.testing.assert_allclose(sys.C, [[-0.5]])


def test_unknown_names_are_rejected_with_suggestions():
    P = ex.mass_spring_damper()
    with pytest.raises(UnknownNameError, match="did you mean 'F'"):
        linearize(P, inputs=["f"])
    with pytest.raises(UnknownNameError, match="mass.s"):
        linearize(P, outputs=["mass.S"])
    with pytest.raises(UnknownNameError, match="mass.v"):
        linearize(P, at={"mass.vv": 1.0})


def test_a_relation_on_an_input_takes_the_branch_of_the_given_input_value():
    """der(x) = (u if u < 1 else 1) - x: B = 1 below the switch, 0 above it (the relation
    is a zero crossing since inputs vary in time; linearize must evaluate it at the given
    input, not keep its value at the default input)."""
    import acausal as ac
    from acausal.connectors import RealInput

    class Saturated(ac.Model):
        u = RealInput()
        x = ac.Variable(start=0.0, fixed=True)

        def equations(self):
            yield ac.der(self.x) == ac.if_else(self.u.u < 1, self.u.u, 1.0) - self.x

    P = ac.compile(Saturated).problem
    below = linearize(P, params={"u.u": 0.5})
    above = linearize(P, params={"u.u": 2.0})
    np.testing.assert_allclose(below.A, [[-1.0]])
    np.testing.assert_allclose(below.B, [[1.0]])
    np.testing.assert_allclose(above.B, [[0.0]])
