"""Mistakes in writing models: connect(), equations, der(), names, declarations."""

from __future__ import annotations

import acausal as ac
from acausal import Model, StructuralParameter, Variable, connect, der, inStream
from acausal.connectors import Pin
from acausal.errors import (
    ConnectError,
    ModelDefinitionError,
    PartialModelError,
    UnknownNameError,
)
from acausal.library.electrical import Ground, OnePort, Resistor
from acausal.library.thermal import HeatCapacitor
from tests.bad_models import Case, class_line, eq_line


class UsesPartialComponent(Model):
    o = OnePort()
    g = Ground()

    def equations(self):
        connect(self.o.n, self.g.p)


class ConnectIncompatible(Model):
    r = Resistor()
    h = HeatCapacitor()
    g = Ground()

    def equations(self):
        connect(self.r.p, self.h.port)
        connect(self.r.n, self.g.p)


class ConnectComponent(Model):
    r = Resistor()
    g = Ground()

    def equations(self):
        connect(self.r, self.g.p)


class ConnectVariable(Model):
    r = Resistor()
    g = Ground()

    def equations(self):
        connect(self.r.v, self.g.p)


class ConnectToItself(Model):
    r = Resistor()
    g = Ground()

    def equations(self):
        connect(self.r.p, self.r.p)


class ConnectArraysOfDifferentLength(Model):
    a = Resistor[2]
    b = Resistor[3]

    def equations(self):
        connect(self.a, self.b)


class ReachesIntoSibling(Model):
    """A component that connects its pin to a connector of a sibling component."""

    p = Pin()

    def equations(self):
        connect(self.p, self._parent.other.p)


class ConnectAcrossLevels(Model):
    a = ReachesIntoSibling()
    other = Ground()


class AttributeTypo(Model):
    r = Resistor()
    g = Ground()

    def equations(self):
        connect(self.r.p, self.g.p)
        connect(self.r.nn, self.g.p)


class ExpressionNotEquation(Model):
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) + self.x


class InequalityNotEquation(Model):
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) < self.x


class StringNotEquation(Model):
    x = Variable(start=1.0)

    def equations(self):
        yield "der(x) == -x"


class Tautology(Model):
    x = Variable(start=1.0)
    y = Variable()

    def equations(self):
        yield der(self.x) == -self.x
        yield self.y == self.y


class NumericEquation(Model):
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == -self.x
        yield 1 == 1


class PythonErrorInEquations(Model):
    n = StructuralParameter(0)
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == -self.x * (1 / self.n)


class DerOfParameter(Model):
    k = ac.Parameter(1.0)
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == der(self.k)


class Holder(Model):
    k = ac.Parameter(1.0)


class DerOfSubcomponentParameter(Model):
    s = Holder()
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == -self.x + der(self.s.k)


class DerOfParameterExpression(Model):
    k = ac.Parameter(1.0)
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == der(2 * self.k)


class DerOfNumber(Model):
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == der(2.0)


class InStreamOfNonStream(Model):
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == inStream(self.x)


class StartValueOfWrongShape(Model):
    pos = Variable(start=[1.0, 2.0], shape=3)

    def equations(self):
        yield der(self.pos) == -self.pos


class ArrayIndexOutOfRange(Model):
    rs = Resistor[2]
    g = Ground()

    def equations(self):
        connect(self.rs[0].p, self.g.p)
        connect(self.rs[5].n, self.g.p)


class ArraySizeNotStructural(Model):
    rs = Resistor["m"]


def _der_outside_equations():
    return der(ac.time)


def _invalid_state_select():
    return Variable(state_select="sometimes")


MDE = ModelDefinitionError

CASES = [
    Case("partial_model_compiled", OnePort, "compile", PartialModelError,
         contains=("OnePort", "partial", class_line(OnePort)), tags=frozenset({"partial"})),
    Case("partial_model_flattened", OnePort, "flatten", PartialModelError,
         contains=("OnePort", "partial"), tags=frozenset({"partial"})),
    Case("partial_component", UsesPartialComponent, "compile", PartialModelError,
         contains=("component o", "OnePort"), tags=frozenset({"partial"})),
    Case("connect_incompatible_connectors", ConnectIncompatible, "flatten", ConnectError,
         contains=("r.p", "h.port", "Pin", "HeatPort",
                   eq_line(ConnectIncompatible, "connect(self.r.p, self.h.port)"))),
    Case("connect_a_component", ConnectComponent, "flatten", ConnectError,
         contains=("not a connector", "r ", eq_line(ConnectComponent, "connect(self.r,"))),
    Case("connect_a_variable", ConnectVariable, "flatten", ConnectError,
         contains=("not a connector", "r.v", eq_line(ConnectVariable, "connect(self.r.v"))),
    Case("connect_to_itself", ConnectToItself, "flatten", ConnectError,
         contains=("r.p", "itself", eq_line(ConnectToItself, "connect(self.r.p"))),
    Case("connect_arrays_of_different_length", ConnectArraysOfDifferentLength, "flatten",
         ConnectError, contains=("connect(a, b)", "2 and 3",
                                 eq_line(ConnectArraysOfDifferentLength, "connect(self.a"))),
    Case("connect_across_hierarchy_levels", ConnectAcrossLevels, "flatten", ConnectError,
         contains=("other.p", "not a connector of a",
                   eq_line(ReachesIntoSibling, "connect(self.p"))),
    Case("attribute_typo_with_suggestion", AttributeTypo, "flatten", UnknownNameError,
         contains=("'r'", "'nn'", "did you mean 'n'"), not_contains=("'n', 'n'",),
         check=lambda e: e.path == "r.nn"),
    Case("expression_is_not_an_equation", ExpressionNotEquation, "flatten", MDE,
         contains=("not an equation", "(der(x)+x)",
                   eq_line(ExpressionNotEquation, "der(self.x) + self.x"))),
    Case("inequality_is_not_an_equation", InequalityNotEquation, "flatten", MDE,
         contains=("not an equation", "<", eq_line(InequalityNotEquation, "der(self.x) <"))),
    Case("string_is_not_an_equation", StringNotEquation, "flatten", MDE,
         contains=("str", "not an equation", eq_line(StringNotEquation, 'yield "der'))),
    Case("x_equals_x", Tautology, "flatten", MDE,
         contains=("identical", eq_line(Tautology, "self.y == self.y"))),
    Case("number_equals_number", NumericEquation, "flatten", MDE,
         contains=("constant True", eq_line(NumericEquation, "1 == 1"))),
    Case("python_error_in_equations", PythonErrorInEquations, "flatten", MDE,
         contains=("PythonErrorInEquations.equations()", "<top>", "ZeroDivisionError")),
    Case("der_of_parameter", DerOfParameter, "flatten", MDE,
         contains=("der(k)", "k is a parameter", "Variable"),
         tags=frozenset({"der_of_parameter"})),
    Case("der_of_subcomponent_parameter", DerOfSubcomponentParameter, "flatten", MDE,
         contains=("der(s.k)", "s.k is a parameter"), tags=frozenset({"der_of_parameter"})),
    Case("der_of_parameter_expression", DerOfParameterExpression, "flatten", MDE,
         contains=("der((2.*k))", "parameters or constants", "in <top>"),
         not_contains=(" in :",),
         tags=frozenset({"der_of_parameter"})),
    Case("der_of_a_number", DerOfNumber, "flatten", MDE, contains=("der(2.0)", "number")),
    Case("der_outside_equations", None, "call", MDE, call=_der_outside_equations,
         contains=("equations()", "der()")),
    Case("instream_of_non_stream_variable", InStreamOfNonStream, "flatten", MDE,
         contains=("inStream(x)", "not a stream variable")),
    Case("invalid_state_select", None, "call", MDE, call=_invalid_state_select,
         contains=("'sometimes'", "prefer")),
    Case("start_value_of_wrong_shape", StartValueOfWrongShape, "flatten", MDE,
         contains=("pos", "(3,)")),
    Case("array_index_out_of_range", ArrayIndexOutOfRange, "flatten", UnknownNameError,
         contains=("rs[5]", "size 2")),
    Case("array_size_not_a_structural_parameter", ArraySizeNotStructural, "flatten", MDE,
         contains=("rs", "'m'", "ArraySizeNotStructural")),
    Case("compile_a_connector", Pin, "compile", MDE, contains=("Pin", "not a Model")),
    Case("compile_a_number", 42, "compile", MDE, contains=("42", "Model class")),
]
