"""The linear reduction treats parameter coefficients by their values (issue 13, item 4).

``C*der(v1) - C*der(v3) - i = 0``, ``-C*der(v1) + C*der(v3) + v3/R = 0``, ``-i = sin(t)``:
the sum of the first two equations is ``v3/R = i``, so ``v3 = -R sin t`` is algebraic and
only ``v1`` is a state, for every nonzero ``C`` (by hand: ``der(v1) = der(v3) + i/C =
-R cos t - sin(t)/C``, ``v1 = -R sin t + (cos t - 1)/C`` from ``v1(0) = 0``). The structure
rests on ``C`` being nonzero; a run with ``C = 0`` is another model and must be recompiled.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.errors import ParameterError, StructurallySingularError
from acausal.library.demos import RC
from acausal.solvers import sweep


class HiddenByParameters(Model):
    """The issue's system with parameter coefficients."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    C = Parameter(1e-3)
    R = Parameter(10.0)
    v1 = Variable(start=0.0, fixed=True)
    v3 = Variable(start=0.0)
    i = Variable()

    def equations(self):
        yield self.C * der(self.v1) - self.C * der(self.v3) - self.i == 0
        yield -self.C * der(self.v1) + self.C * der(self.v3) + self.v3 / self.R == 0
        yield -self.i == ac.sin(self.omega * ac.time)


class HiddenByNumbers(Model):
    """The same system with ``1e-3`` written instead of ``C``."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    R = Parameter(10.0)
    v1 = Variable(start=0.0, fixed=True)
    v3 = Variable(start=0.0)
    i = Variable()

    def equations(self):
        yield 1e-3 * der(self.v1) - 1e-3 * der(self.v3) - self.i == 0
        yield -1e-3 * der(self.v1) + 1e-3 * der(self.v3) + self.v3 / self.R == 0
        yield -self.i == ac.sin(self.omega * ac.time)


class CancelledByEqualValues(Model):
    """Three capacitances; the rows combine into a state-only row only while ``C2 = C3``
    (the ``der(v3)`` terms cancel on the values, not on the expressions). Then, by hand,
    ``der(v1) - der(v3) = i/C1`` and ``v3/R = C2 (der(v1) - der(v3))``: ``v3 = -R (C2/C1)
    sin t``."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    C1 = Parameter(1e-3)
    C2 = Parameter(2e-3)
    C3 = Parameter(2e-3)
    R = Parameter(10.0)
    v1 = Variable(start=0.0, fixed=True)
    v3 = Variable(start=0.0)
    i = Variable()

    def equations(self):
        yield self.C1 * der(self.v1) - self.C1 * der(self.v3) - self.i == 0
        yield -self.C2 * der(self.v1) + self.C3 * der(self.v3) + self.v3 / self.R == 0
        yield -self.i == ac.sin(self.omega * ac.time)


def _closed_form(t: np.ndarray, R: float, C: float) -> tuple[np.ndarray, np.ndarray]:
    return -R * np.sin(t), -R * np.sin(t) + (np.cos(t) - 1) / C


def test_the_number_of_states_does_not_depend_on_writing_a_parameter():
    by_parameter = ac.compile(HiddenByParameters)
    by_number = ac.compile(HiddenByNumbers)
    assert by_parameter.states == by_number.states == ["v1"]
    assert by_parameter.statistics.states == 1


def test_the_reduced_model_matches_the_closed_form():
    res = ac.compile(HiddenByParameters).simulate(3.0, n_points=31, rtol=1e-10, atol=1e-10)
    t = np.asarray(res.time)
    v3, v1 = _closed_form(t, 10.0, 1e-3)
    np.testing.assert_allclose(res["v3"], v3, atol=1e-9)
    np.testing.assert_allclose(res["v1"], v1, rtol=1e-6, atol=1e-6)


def test_values_that_keep_the_rank_run_and_match_the_closed_form():
    model = ac.compile(HiddenByParameters)
    res = model.simulate(3.0, n_points=31, params={"R": 20.0, "C": 5e-3}, rtol=1e-10,
                         atol=1e-10)
    t = np.asarray(res.time)
    v3, v1 = _closed_form(t, 20.0, 5e-3)
    np.testing.assert_allclose(res["v3"], v3, atol=1e-9)
    np.testing.assert_allclose(res["v1"], v1, rtol=1e-6, atol=1e-6)


def test_a_value_that_changes_the_rank_raises_naming_the_parameter():
    model = ac.compile(HiddenByParameters)
    with pytest.raises(ParameterError) as err:
        model.simulate(1.0, params={"C": 0.0})
    msg = str(err.value)
    assert err.value.path == "C"
    assert "C = 0" in msg and "C = 0.001" in msg
    assert "acausal.compile(model, {'C': 0.0})" in msg   # what to do instead
    # the problem keeps the check through pickling (sweep workers get it pickled)
    again = pickle.loads(pickle.dumps(model.problem))
    with pytest.raises(ParameterError):
        again.check_structure(again.parameter_vector({"C": 0.0}))
    again.check_structure(again.parameter_vector({"C": 2e-3}))   # keeps the rank


def test_sweep_checks_every_point_before_running():
    model = ac.compile(HiddenByParameters)
    with pytest.raises(ParameterError, match="structure of HiddenByParameters"):
        sweep(model.problem, {"C": [1e-3, 0.0]}, lambda r: r.final("v3"), stop_time=1.0,
              executor="serial")
    df = sweep(model.problem, {"R": [5.0, 20.0]}, lambda r: r.final("v3"), stop_time=1.0,
               executor="serial")
    np.testing.assert_allclose(df["metric"],
                               [-5.0 * np.sin(1.0), -20.0 * np.sin(1.0)], rtol=1e-6)


def test_recompiling_with_the_new_value_diagnoses_the_model_it_gives():
    # with C = 0 the first and the last equation contradict each other (i = 0 and
    # -i = sin t): the recompiled model says so, the way the message advises
    with pytest.raises(StructurallySingularError, match="inconsistent"):
        ac.compile(HiddenByParameters, {"C": 0.0})


def test_a_cancellation_on_equal_values_is_a_condition_on_them():
    model = ac.compile(CancelledByEqualValues)
    assert model.states == ["v1"]
    res = model.simulate(1.0, n_points=11, params={"C1": 4e-3, "C2": 3e-3, "C3": 3e-3},
                         rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(res["v3"], -10.0 * 0.75 * np.sin(np.asarray(res.time)),
                               atol=1e-9)
    with pytest.raises(ParameterError) as err:
        model.simulate(1.0, params={"C3": 3e-3})
    assert err.value.path == "C3" and "no longer cancel" in str(err.value)


def test_a_model_whose_parameters_hide_nothing_depends_on_no_value():
    model = ac.compile(RC)
    assert model.causal.linear.conditions == [] and model.problem.structure is None
    model.simulate(0.1, params={"r.R": 0.0 + 2.0})
