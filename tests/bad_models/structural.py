"""Structurally broken models: wrong equation counts, singular connections, index problems."""

from __future__ import annotations

import acausal as ac
from acausal import Model, Variable, connect, der
from acausal.connectors import Pin
from acausal.errors import BalanceError, IndexReductionError, StructurallySingularError
from acausal.library.electrical import (
    ConstantCurrent,
    ConstantVoltage,
    Ground,
    OnePort,
    Resistor,
)
from acausal.library.translational import Fixed, Mass, RigidRod
from tests.bad_models import Case, class_line, decl_line, eq_line


class TooManyEquations(Model):
    """x is given by its ODE and, in addition, set to a constant."""

    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == -self.x
        yield self.x == 2.0


class TooFewEquations(Model):
    """y appears, but nothing determines it."""

    x = Variable(start=1.0)
    y = Variable()

    def equations(self):
        yield der(self.x) == -self.x * self.y


class VariableInNoEquation(Model):
    """unused is declared and never used."""

    x = Variable(start=1.0)
    z = Variable()
    unused = Variable()

    def equations(self):
        yield der(self.x) == -self.x
        yield self.z == 2 * self.x


class TwoEquationsSameVariable(Model):
    """Counts balance, but y has two equations and orphan none."""

    x = Variable(start=1.0)
    y = Variable()
    orphan = Variable()

    def equations(self):
        yield der(self.x) == -self.x
        yield self.y == 2 * self.x
        yield self.y == 3 * self.x


class DanglingCurrentSource(Model):
    """The source's n pin is unconnected: its current is forced to zero and to I."""

    s = ConstantCurrent(I=1.0)
    r = Resistor()
    g = Ground()

    def equations(self):
        connect(self.s.p, self.r.p)
        connect(self.r.n, self.g.p)


class ParallelVoltageSources(Model):
    """Two ideal voltage sources forcing 1 V and 2 V across the same pins."""

    s1 = ConstantVoltage(V=1.0)
    s2 = ConstantVoltage(V=2.0)
    g = Ground()

    def equations(self):
        connect(self.s1.p, self.s2.p)
        connect(self.s1.n, self.s2.n)
        connect(self.s1.n, self.g.p)


class TwoFixedRigidlyCoupled(Model):
    """Positions forced by two Fixed flanges and a rigid rod (0 + 0.5 != 1)."""

    a = Fixed(s0=0.0)
    b = Fixed(s0=1.0)
    rod = RigidRod(L=0.5)
    m = Mass()

    def equations(self):
        connect(self.a.flange, self.rod.flange_a)
        connect(self.rod.flange_b, self.m.flange_a)
        connect(self.m.flange_b, self.b.flange)


class FloatingCircuit(Model):
    """No ground: the absolute potentials are undetermined."""

    s = ConstantVoltage(V=1.0)
    r = Resistor()

    def equations(self):
        connect(self.s.p, self.r.p)
        connect(self.s.n, self.r.n)


class ExtraEquationComponent(Model):
    """A one-port with a fifth equation (locally unbalanced)."""

    p = Pin()
    n = Pin()
    v = Variable()
    i = Variable()

    def equations(self):
        yield self.v == self.p.v - self.n.v
        yield 0 == self.p.i + self.n.i
        yield self.i == self.p.i
        yield self.v == 2 * self.i
        yield self.i == 1.0


class UsesExtraEquationComponent(Model):
    e = ExtraEquationComponent()
    g = Ground()

    def equations(self):
        connect(self.e.p, self.g.p)
        connect(self.e.n, self.g.p)


class MissingEquationComponent(OnePort):
    """A one-port that forgot its constitutive law."""


class UsesMissingEquationComponent(Model):
    e = MissingEquationComponent()
    g = Ground()

    def equations(self):
        connect(self.e.p, self.g.p)
        connect(self.e.n, self.g.p)


class SignConstraint(Model):
    """Index 2 in structure, but d/dt sign(x) = 0: nothing to differentiate toward."""

    x = Variable(start=1.0)
    y = Variable()

    def equations(self):
        yield der(self.x) == self.y
        yield ac.sign(self.x) == 1.0


class ConstrainedBody(Model):
    """The same constraint inside a component."""

    x = Variable(start=1.0)
    y = Variable()

    def equations(self):
        yield der(self.x) == self.y
        yield ac.sign(self.x) == 1.0


class UsesConstrainedBody(Model):
    body = ConstrainedBody()


class OverconstrainedOscillator(Model):
    """x follows its ODE and is also prescribed as sin(t)."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    x = Variable(start=0.0)
    y = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == self.y
        yield der(self.y) == -self.x
        yield self.x == ac.sin(self.omega * ac.time)


def _has_unconnected(name):
    def check(exc):
        assert name in exc.unconnected, exc.unconnected
    return check


def _both_parts(under_contains):
    def check(exc):
        assert exc.extra_equations, "no over-determined equations reported"
        names = [v.name for v in exc.underdetermined_variables]
        assert any(under_contains in n for n in names), names
    return check


def _headline_says(text):
    def check(exc):
        headline = str(exc).splitlines()[0]
        assert text in headline, headline
    return check


def _extra_from(*components):
    def check(exc):
        have = {e.component for e in exc.extra_equations}
        assert set(components) <= have, exc.extra_equations
    return check


def _extra_named(text):
    def check(exc):
        assert any(text in e.name for e in exc.extra_equations), exc.extra_equations
    return check


SSE = StructurallySingularError


class AlwaysRigidPair(Model):
    """Two masses joined by a rod (one degree of freedom) with all four coordinates
    ``state_select="always"``: two of them cannot be states."""

    d = ac.Parameter(0.2)
    x1 = Variable(start=0.0, state_select="always")
    v1 = Variable(start=0.0, state_select="always")
    x2 = Variable(start=-0.2, state_select="always")
    v2 = Variable(start=0.0, state_select="always")
    f = Variable()

    def equations(self):
        yield der(self.x1) == self.v1
        yield der(self.x2) == self.v2
        yield der(self.v1) == -self.x1 - self.f
        yield der(self.v2) == self.f
        yield self.x1 - self.x2 == self.d


class RodAtTheOrigin(Model):
    """A Cartesian pendulum whose start values put the mass on the pivot: the rod's
    gradient (2x, 2y) vanishes there, so no choice of states is regular at the start."""

    L = ac.Parameter(1.0)
    x = Variable(start=0.0)
    y = Variable(start=0.0)
    vx = Variable(start=0.0)
    vy = Variable()
    F = Variable()

    def equations(self):
        yield der(self.x) == self.vx
        yield der(self.y) == self.vy
        yield der(self.vx) == -self.F * self.x
        yield der(self.vy) == -self.F * self.y - 9.81
        yield self.x ** 2 + self.y ** 2 == self.L ** 2


CASES = [
    Case("too_many_equations", TooManyEquations, "compile", SSE,
         contains=("too many", "der(x)", class_line(TooManyEquations)),
         check=lambda e: e.extra_equations, tags=frozenset({"too_many_equations"})),
    Case("too_many_equations_counts_match_the_model", TooManyEquations, "compile", SSE,
         contains=("too many",), check=_headline_says("2 equations for 1 unknown"),
         tags=frozenset({"too_many_equations"})),
    Case("too_few_equations", TooFewEquations, "compile", SSE,
         contains=("missing", "y", decl_line(TooFewEquations, "y"),
                   class_line(TooFewEquations)),
         tags=frozenset({"too_few_equations"})),
    Case("variable_in_no_equation", VariableInNoEquation, "compile", SSE,
         contains=("Under-determined", "unused", decl_line(VariableInNoEquation, "unused")),
         check=lambda e: [v.name for v in e.underdetermined_variables] == ["unused"],
         tags=frozenset({"variable_in_no_equation"})),
    Case("two_equations_same_variable", TwoEquationsSameVariable, "compile", SSE,
         contains=("Over-determined", eq_line(TwoEquationsSameVariable, "self.y == 2"),
                   eq_line(TwoEquationsSameVariable, "self.y == 3"), "orphan",
                   decl_line(TwoEquationsSameVariable, "orphan")),
         check=lambda e: [v.name for v in e.underdetermined_variables] == ["orphan"],
         tags=frozenset({"two_equations_same_variable"})),
    Case("unconnected_flow_makes_system_singular", DanglingCurrentSource, "compile", SSE,
         contains=("Unconnected", "s.n", "s.v", decl_line(ConstantCurrent, "v")),
         check=_has_unconnected("s.n"), tags=frozenset({"unconnected_flow"})),
    Case("parallel_voltage_sources", ParallelVoltageSources, "compile", SSE,
         contains=("structurally singular", "Over-determined", "Under-determined", "s1",
                   "s2", "electrical.py:"),
         check=_both_parts(".i"), tags=frozenset({"inconsistent_potentials"})),
    Case("parallel_voltage_sources_names_both_sources", ParallelVoltageSources, "compile",
         SSE, contains=("s1", "s2", eq_line(ConstantVoltage, "self.v == self.V")),
         check=_extra_from("s1", "s2"),
         tags=frozenset({"inconsistent_potentials"})),
    Case("two_fixed_flanges_names_both_flanges", TwoFixedRigidlyCoupled, "compile", SSE,
         contains=("a.flange", "b.flange", eq_line(Fixed, "self.flange.s == self.s0")),
         check=_extra_from("a", "b"),
         tags=frozenset({"inconsistent_potentials"})),
    Case("two_fixed_flanges_rigidly_coupled", TwoFixedRigidlyCoupled, "compile", SSE,
         contains=("structurally singular", "rod", eq_line(RigidRod, "flange_b.s ==")),
         check=lambda e: e.extra_equations and e.underdetermined_variables,
         tags=frozenset({"inconsistent_potentials"})),
    Case("floating_circuit_without_ground", FloatingCircuit, "compile", SSE,
         contains=("Under-determined", "s.p.v", "s.n.v")),
    Case("component_with_an_extra_equation", UsesExtraEquationComponent, "compile",
         BalanceError,
         contains=("component e", "ExtraEquationComponent",
                   class_line(ExtraEquationComponent), "1 equation(s) too many",
                   eq_line(ExtraEquationComponent, "self.i == 1.0")),
         check=lambda e: (e.component, e.n_equations, e.n_unknowns) == ("e", 5, 4),
         tags=frozenset({"too_many_equations"})),
    Case("component_with_a_missing_equation", UsesMissingEquationComponent, "compile",
         BalanceError,
         contains=("component e", "MissingEquationComponent",
                   class_line(MissingEquationComponent), "1 equation(s) missing", "e.v",
                   "e.i"),
         tags=frozenset({"too_few_equations"})),
    Case("index_not_reducible", SignConstraint, "compile", IndexReductionError,
         contains=("sign(x)", "cannot be reduced"),
         check=_extra_named("sign(x)"), tags=frozenset({"index_not_reducible"})),
    Case("index_not_reducible_names_the_source_line", UsesConstrainedBody, "compile",
         IndexReductionError,
         contains=("sign(body.x)", "body", eq_line(ConstrainedBody, "ac.sign(self.x)")),
         tags=frozenset({"index_not_reducible"})),
    Case("always_state_select_cannot_hold", AlwaysRigidPair, "compile", IndexReductionError,
         contains=('state_select="always"', "(x1-x2) == d",
                   eq_line(AlwaysRigidPair, "self.x1 - self.x2 == self.d")),
         check=_extra_named("x1"), tags=frozenset({"index_not_reducible"})),
    Case("no_regular_state_set_at_the_start_values", RodAtTheOrigin, "compile",
         IndexReductionError,
         contains=("no choice of dummy derivatives is regular", "start values",
                   eq_line(RodAtTheOrigin, "self.x ** 2 + self.y ** 2")),
         check=_extra_named("sq(L)"), tags=frozenset({"index_not_reducible"})),
    Case("overconstrained_state", OverconstrainedOscillator, "compile", SSE,
         contains=("too many", "x == sin(time)",
                   eq_line(OverconstrainedOscillator, "ac.sin(self.omega * ac.time)")),
         tags=frozenset({"too_many_equations"})),
]
