"""DAEProblem: validation, completion of outputs, parameters, pickling."""

from __future__ import annotations

import pickle

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal.errors import ParameterError
from acausal.solvers import DAEProblem, simulate
from acausal.solvers import reference_problems as ex


def _tiny(**over):
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x"), ca.SX.sym("a")
    kw = dict(t=t, x=x, z=ca.SX(0, 1), p=p, ode=-p * x, alg=ca.SX(0, 1), x_names=["x"],
              z_names=[], p_names=["a"], p_values=[2.0], x_start=[1.0], z_start=[],
              outputs={"y": 3 * x})
    kw.update(over)
    return DAEProblem(**kw)


def test_outputs_are_completed_with_states_derivatives_and_parameters():
    P = _tiny()
    assert list(P.outputs) == ["y", "x", "der(x)", "a"]
    assert P.n_x == 1 and P.n_z == 0 and P.n_p == 1
    assert P.residual_names == [] and P.initial_equation_names == []
    assert "states=1" in repr(P)


def test_given_output_names_win_over_completion():
    t, x = ca.SX.sym("t"), ca.SX.sym("x")
    P = _tiny(t=t, x=x, ode=-x, outputs={"der(x)": -x, "x": x})
    assert list(P.outputs)[:2] == ["der(x)", "x"]


@pytest.mark.parametrize("over, match", [
    ({"ode": ca.SX(0, 1)}, "ode has 0 entries"),
    ({"x_names": ["x", "y"]}, "x_names has 2 names"),
    ({"p_values": [1.0, 2.0]}, "p_values has 2 entries"),
    ({"x": 2 * ca.SX.sym("q")}, "distinct SX symbols"),
    ({"outputs": {"y": ca.SX.sym("free")}}, "other than t, x, z, p"),
    ({"inputs": ["nope"]}, "inputs not among p_names"),
    ({"p_names": ["x"]}, "names used twice"),
    ({"x_nominal": [0.0]}, r"x_nominal must be positive and finite: \['x'\]"),
    ({"x_nominal": [1.0, 2.0]}, "x_nominal has 2 entries"),
])
def test_invalid_problems_are_rejected_with_a_reason(over, match):
    with pytest.raises(ValueError, match=match):
        _tiny(**over)


def test_parameter_vector_overrides_and_rejects_unknown_names_with_suggestions():
    P = ex.rc_circuit()
    np.testing.assert_array_equal(P.parameter_vector({"R": 5}), [1.0, 5.0, 0.5])
    np.testing.assert_array_equal(P.p_values, [1.0, 2.0, 0.5])  # defaults untouched
    with pytest.raises(ParameterError, match=r"no parameter 'RR'.*did you mean 'R'") as err:
        P.parameter_vector({"RR": 1.0})
    assert err.value.path == "RR"
    with pytest.raises(ParameterError, match="must be a real number"):
        P.parameter_vector({"R": "big"})
    with pytest.raises(ParameterError, match="has 3 entries"):
        P.parameter_vector(np.ones(2))


def test_pickle_roundtrip_keeps_the_model_and_drops_the_cache():
    P = ex.rc_circuit(algebraic_current=True)
    res = simulate(P, 2.0, "idas")
    assert P._cache
    uid = P.uid
    Q = pickle.loads(pickle.dumps(P))
    assert Q._cache == {}
    assert Q.uid == uid
    assert list(Q.outputs) == list(P.outputs)
    assert Q.block_of_z == P.block_of_z and Q.residual_names == P.residual_names
    res_q = simulate(Q, 2.0, "idas")
    np.testing.assert_allclose(res_q["R.v"], res["R.v"], rtol=0, atol=1e-12)


def test_uid_is_a_content_hash():
    assert ex.rc_circuit().uid == ex.rc_circuit().uid
    assert ex.rc_circuit().uid != ex.rc_circuit(R=3.0).uid


def test_parameter_bounds_are_enforced():
    P = _tiny(p_min=[0.0], p_max=[10.0])
    assert P.parameter_vector({"a": 10.0})[0] == 10.0
    with pytest.raises(ParameterError, match=r"'a'.*= 11 is outside its bounds \[0, 10\]"):
        P.parameter_vector({"a": 11.0})
    with pytest.raises(ParameterError, match="outside its bounds"):
        P.parameter_vector(np.array([-1.0]))
    with pytest.raises(ParameterError, match="outside its bounds"):
        simulate(P, 1.0, params={"a": -2.0})
    unbounded = _tiny(p_min=[np.nan])
    assert unbounded.parameter_vector({"a": -5.0})[0] == -5.0


def test_nominal_values_default_to_one_and_come_from_the_declarations():
    np.testing.assert_array_equal(_tiny().x_nominal, [1.0])
    np.testing.assert_array_equal(_tiny(x_nominal=[np.nan]).x_nominal, [1.0])
    np.testing.assert_array_equal(_tiny(x_nominal=[-1e5]).x_nominal, [1e5])
    P = _tiny(x_nominal=[1e-3])
    Q = pickle.loads(pickle.dumps(P))
    np.testing.assert_array_equal(Q.x_nominal, [1e-3])
    assert Q.uid == P.uid != _tiny().uid  # the tolerances, and so the results, differ

    class Scaled(ac.Model):
        p = ac.Variable(start=3e5, fixed=True, nominal=1e5)
        z = ac.Variable(start=1e-5, fixed=True, nominal=1e-5)
        w = ac.Variable(start=0.0, fixed=True)  # no nominal: 1

        def equations(self):
            yield ac.der(self.p) == -(self.p - 2e5)
            yield ac.der(self.z) == -self.z
            yield ac.der(self.w) == self.z

    m = ac.compile(Scaled)
    nominal = dict(zip(m.problem.x_names, m.problem.x_nominal))
    assert nominal == {"p": 1e5, "z": 1e-5, "w": 1.0}
