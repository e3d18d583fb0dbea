"""Overrides and parameter values: unknown paths, wrong types, shapes and bounds."""

from __future__ import annotations

import acausal as ac
from acausal import Constant, Model, Parameter, StructuralParameter, Variable, connect, der
from acausal.errors import ParameterError, UnknownNameError
from acausal.library.demos import RC
from acausal.library.electrical import Ground, Resistor
from tests.bad_models import Case


class Bounded(Model):
    k = Parameter(1.0, min=0.0, max=10.0, unit="1/s")
    x = Variable(start=1.0, fixed=True)

    def equations(self):
        yield der(self.x) == -self.k * self.x


class VectorParameter(Model):
    a = Parameter([1.0, 2.0, 3.0], shape=3)
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == -(self.a[0] + self.a[1] + self.a[2]) * self.x


class NoValue(Model):
    k = Parameter()
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == -self.k * self.x


class WithConstant(Model):
    k = Constant(2.0)
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == -self.k * self.x


class Sized(Model):
    n = StructuralParameter(2, type=int)
    rs = Resistor["n"]
    g = Ground()

    def equations(self):
        for r in self.rs:
            connect(r.p, self.g.p)
            connect(r.n, self.g.p)


def _path_is(path):
    def check(exc):
        assert exc.path == path, exc.path
    return check


PE = ParameterError

CASES = [
    Case("override_unknown_parameter", RC, "compile", UnknownNameError,
         overrides={"r.RR": 3.0}, contains=("'r.RR'", "'RR'", "did you mean 'R'"),
         check=_path_is("r.RR"), tags=frozenset({"unknown_override"})),
    Case("override_unknown_component", RC, "compile", UnknownNameError,
         overrides={"rr.R": 3.0}, contains=("'rr'", "did you mean 'r'"),
         tags=frozenset({"unknown_override"})),
    Case("parameter_of_wrong_type", RC, "compile", PE, overrides={"r.R": "ten"},
         contains=("r.R", "'ten'", "number"), check=_path_is("r.R"),
         tags=frozenset({"parameter_type"})),
    Case("parameter_given_a_bool", RC, "compile", PE, overrides={"r.R": True},
         contains=("r.R", "True"), tags=frozenset({"parameter_type"})),
    Case("parameter_below_min", RC, "compile", PE, overrides={"r.R": -1.0},
         contains=("r.R", "-1.0", "minimum 0.0", "Ohm"), check=_path_is("r.R"),
         tags=frozenset({"parameter_bounds"})),
    Case("parameter_above_max", Bounded, "compile", PE, overrides={"k": 11.0},
         contains=("k", "11.0", "maximum 10.0"), tags=frozenset({"parameter_bounds"})),
    Case("parameter_not_finite", Bounded, "compile", PE, overrides={"k": float("nan")},
         contains=("k", "nan", "not finite"), tags=frozenset({"parameter_bounds"})),
    Case("parameter_without_value", NoValue, "compile", PE,
         contains=("parameter k", "no value", "NoValue(k=...)")),
    Case("vector_parameter_of_wrong_shape", VectorParameter, "compile", PE,
         overrides={"a": [1.0, 2.0]}, contains=("parameter a", "(3,)", "(2,)"),
         tags=frozenset({"parameter_type"})),
    Case("scalar_parameter_given_a_vector", Bounded, "compile", PE,
         overrides={"k": [1.0, 2.0]}, contains=("parameter k", "scalar", "(2,)"),
         tags=frozenset({"parameter_type"})),
    Case("constant_modified", WithConstant, "compile", PE, overrides={"k": 3.0},
         contains=("k", "Constant")),
    Case("structural_parameter_of_wrong_type", Sized, "compile", PE, overrides={"n": 2.5},
         contains=("n", "int", "2.5")),
    Case("variable_attribute_typo", RC, "compile", UnknownNameError,
         overrides={"c.v": {"strat": 1.0}}, contains=("c.v", "'strat'", "did you mean 'start'")),
    Case("start_value_not_a_number", RC, "compile", PE, overrides={"c.v": {"start": "one"}},
         contains=("c.v", "'one'")),
    Case("unknown_solvability_rule", RC, "compile", PE,
         kwargs={"options": ac.CompileOptions(solvability="liberal")},
         contains=("'liberal'", "permissive")),
    Case("simulate_unknown_parameter", Bounded, "simulate", PE, stop_time=0.1,
         kwargs={"params": {"kk": 1.0}}, contains=("'kk'", "did you mean 'k'"),
         tags=frozenset({"unknown_override"})),
    Case("simulate_parameter_of_wrong_type", Bounded, "simulate", PE, stop_time=0.1,
         kwargs={"params": {"k": "a"}}, contains=("'k'", "'a'", "real number"),
         tags=frozenset({"parameter_type"})),
    Case("simulate_parameter_above_max", Bounded, "simulate", PE, stop_time=0.1,
         kwargs={"params": {"k": 11.0}}, contains=("'k'", "11", "bounds [0, 10]"),
         tags=frozenset({"parameter_bounds"})),
    Case("simulate_parameter_vector_of_wrong_length", Bounded, "simulate", PE,
         stop_time=0.1, kwargs={"params": [1.0, 2.0]}, contains=("1 entries", "got 2")),
    Case("initialize_unknown_parameter", RC, "initialize", PE,
         kwargs={"params": {"r.RR": 1.0}}, contains=("'r.RR'", "did you mean 'r.R'")),
]
