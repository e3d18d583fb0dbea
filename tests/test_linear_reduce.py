"""The exact linear reduction (compiler/linear_reduce.py): hidden constraints and singular rows.

Each model below is structurally regular, so only the numbers in its equations reveal the
constraint or the dependency; the expected results are derived by hand in each docstring.
"""

from __future__ import annotations

from fractions import Fraction

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.compiler.frontend.alias import eliminate_aliases
from acausal.compiler.structure.graph import build_graph
from acausal.compiler.structure.linear_reduce import (
    ALGEBRAIC,
    DERIVATIVE,
    STATE,
    ReducedOrigin,
    reduce_linear,
    variable_categories,
)
from acausal.errors import StructurallySingularError
from acausal.library.demos import RC
from acausal.library.electrical import (
    Capacitor,
    ConstantCurrent,
    Ground,
    Resistor,
)


class HiddenOffset(Model):
    """``x = a - b`` and ``y = a - b + 1`` hide ``y = x + 1``.

    Structurally the two equations determine a and b; numerically their difference holds
    states only. With it, ``der(y) = der(x)`` gives ``-b = a``, so ``a = x/2`` and
    ``x' = x/2``: one state, ``x = exp(t/2)``.
    """

    x = Variable(start=1.0, fixed=True)
    y = Variable()
    a = Variable()
    b = Variable()

    def equations(self):
        yield der(self.x) == self.a
        yield self.x == self.a - self.b
        yield self.y == self.a - self.b + 1
        yield der(self.y) == -self.b


class CancelledOccurrence(Model):
    """``x - u - y + u = 0`` is ``x = y`` (CasADi keeps the cancelled u in the expression).

    Differentiated, ``u = der(y) = -x``, so ``x' = -x``: one state, ``x = 2 exp(-t)``.
    """

    x = Variable(start=2.0, fixed=True)
    y = Variable()
    u = Variable()

    def equations(self):
        yield der(self.x) == self.u
        yield der(self.y) == -self.x
        yield self.x - self.u - self.y + self.u == 0


class Redundant(Model):
    """``x + y = s`` twice over (once scaled by 2): one equation too few."""

    s = Variable(start=1.0, fixed=True)
    x = Variable()
    y = Variable()

    def equations(self):
        yield der(self.s) == -self.s + self.x
        yield self.x + self.y == self.s
        yield 2 * self.x + 2 * self.y == 2 * self.s


class Contradicting(Model):
    """``x + y = s`` and ``2x + 2y = 2s + A sin(t)``: 0 = A sin(t) after elimination."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    A = Parameter(1.0)
    s = Variable(start=1.0, fixed=True)
    x = Variable()
    y = Variable()

    def equations(self):
        yield der(self.s) == -self.s + self.x
        yield self.x + self.y == self.s
        yield 2 * self.x + 2 * self.y == 2 * self.s + self.A * ac.sin(self.omega * ac.time)


class FloatingTriangle(Model):
    """Three capacitors in a triangle whose nodes reach ground only through resistors,
    driven by a current source: the capacitor voltages sum to zero (two states, not three)."""

    src = ConstantCurrent(I=1.0)
    g = Ground()
    c1 = Capacitor(C=1.0)
    c2 = Capacitor(C=2.0)
    c3 = Capacitor(C=3.0)
    r1 = Resistor(R=1.0)
    r2 = Resistor(R=2.0)
    r3 = Resistor(R=3.0)

    def equations(self):
        c = ac.connect
        c(self.src.n, self.g.p)
        c(self.src.p, self.c1.p)
        c(self.c1.n, self.c2.p)
        c(self.c2.n, self.c3.p)
        c(self.c3.n, self.c1.p)
        c(self.c1.p, self.r1.p)
        c(self.c2.p, self.r2.p)
        c(self.c3.p, self.r3.p)
        c(self.r1.n, self.g.p)
        c(self.r2.n, self.g.p)
        c(self.r3.n, self.g.p)
        return []


def _graph(model: type):
    flat = ac.flatten(model)
    reduced = eliminate_aliases(flat)
    return build_graph(reduced, flat.time), flat


def _names(g, vs):
    return sorted(g.variables[v].name for v in vs)


def test_the_pass_returns_a_new_graph_and_leaves_its_input_unchanged():
    g, flat = _graph(HiddenOffset)
    before = ([list(r) for r in g.structure.incidence], list(g.structure.eq_names),
              [str(r) for r in g.residuals], dict(g.kinds))
    res = reduce_linear(g, flat)
    assert res.graph is not g and len(res.hidden) == 1
    assert before == ([list(r) for r in g.structure.incidence], list(g.structure.eq_names),
                      [str(r) for r in g.residuals], dict(g.kinds))
    assert res.graph.structure.eq_names[2] != g.structure.eq_names[2]


def test_categories_follow_the_derivative_links():
    # x -> der(x) -> der(der(x)); y -> der(y); z algebraic
    var_to_diff = [1, 2, -1, 4, -1, -1]
    assert variable_categories(var_to_diff) == [STATE, STATE, DERIVATIVE, STATE, DERIVATIVE,
                                                ALGEBRAIC]


def test_hidden_constraint_replaces_an_equation_with_provenance():
    g, flat = _graph(HiddenOffset)
    replaced_origin = g.origins[2]
    res = reduce_linear(g, flat)
    g = res.graph
    assert len(res.hidden) == 1
    h = res.hidden[0]
    assert h.equation == 2 and _names(g, h.variables) == ["x", "y"]
    # x - y + 1 = 0 is (x - a + b) - (y - a + b - 1): factors +1 and -1
    assert h.combination == {1: Fraction(1), 2: Fraction(-1)}
    assert g.structure.eq_names[2] == "(x-y) == -1"
    assert _names(g, g.structure.incidence[2]) == ["x", "y"]
    assert g.structure.solvable[2] == g.structure.incidence[2]
    o = g.origins[2]
    assert isinstance(o, ReducedOrigin) and o.kind == "reduced"
    assert o.source == replaced_origin.source  # the line of the equation it replaced
    assert [(f.source, k) for f, k in o.combination] == [(g.origins[1].source, 1.0),
                                                         (replaced_origin.source, -1.0)]
    # the new residual is the combination, evaluated at a point
    f = ca.Function("r", [ca.vertcat(*g.symbols)], [g.residuals[2]])
    point = np.arange(1.0, len(g.symbols) + 1.0)
    sym = [s.name() for s in g.symbols]
    assert float(f(point)) == pytest.approx(point[sym.index("x")] - point[sym.index("y")] + 1)


def test_hidden_constraint_compiles_and_matches_the_analytic_solution():
    m = ac.compile(HiddenOffset)
    assert m.statistics.states == 1
    assert m.statistics.index == 2
    t = np.linspace(0.0, 1.0, 11)
    r = m.simulate(1.0, n_points=11, rtol=1e-10, atol=1e-12)
    assert np.allclose(r["x"], np.exp(t / 2), rtol=1e-7)
    assert np.allclose(r["y"] - r["x"], 1.0, atol=1e-9)
    assert np.allclose(r["a"], r["x"] / 2, atol=1e-8)
    assert np.allclose(r["b"], -r["x"] / 2, atol=1e-8)


def test_switching_the_pass_off_keeps_the_structural_answer():
    opts = ac.CompileOptions(linear_reduce=False)
    m = ac.compile(HiddenOffset, options=opts)
    assert m.statistics.states == 2  # x and y: the hidden constraint is missed
    assert all(o.kind != "reduced" for o in m.causal.graph.origins)
    assert "linear_reduce" in ac.compile(HiddenOffset).causal.timings


def test_cancelled_occurrence_is_dropped():
    g, flat = _graph(CancelledOccurrence)
    assert _names(g, g.structure.incidence[2]) == ["u", "x", "y"]  # structurally
    res = reduce_linear(g, flat)
    g = res.graph
    assert res.cleaned == [2] and res.hidden == []
    assert _names(g, g.structure.incidence[2]) == ["x", "y"]
    m = ac.compile(CancelledOccurrence)
    assert m.statistics.states == 1
    t = np.linspace(0.0, 1.0, 6)
    r = m.simulate(1.0, n_points=6, rtol=1e-10, atol=1e-12)
    assert np.allclose(r["x"], 2 * np.exp(-t), rtol=1e-7)
    assert np.allclose(r["y"], r["x"], atol=1e-9)
    assert np.allclose(r["u"], -r["x"], atol=1e-8)


def test_floating_capacitor_triangle():
    g, flat = _graph(FloatingTriangle)
    res = reduce_linear(g, flat)
    g = res.graph
    assert len(res.hidden) == 1
    assert _names(g, res.hidden[0].variables) == ["c1.v", "c2.v", "c3.v"]
    assert sorted(abs(c) for c in res.hidden[0].combination.values()) == [1, 1, 1]
    m = ac.compile(FloatingTriangle)
    assert m.statistics.states == 2
    r = m.simulate(1.0, n_points=5)
    assert np.allclose(r["c1.v"] + r["c2.v"] + r["c3.v"], 0.0, atol=1e-8)


def test_redundant_equations_are_named():
    with pytest.raises(StructurallySingularError) as info:
        ac.compile(Redundant)
    e = info.value
    msg = str(e)
    assert "linearly dependent" in msg and "0 = 0" in msg and "redundant" in msg
    assert [loc.name for loc in e.extra_equations] == [  # as written, then the flat form
        "self.x + self.y == self.s | flat: (x+y) == s",
        "2 * self.x + 2 * self.y == 2 * self.s | flat: ((2.*x)+(2.*y)) == (2.*s)"]
    lines = [loc.source for loc in e.extra_equations]
    assert lines[0].startswith("test_linear_reduce.py:") and lines[0] != lines[1]
    for loc in e.extra_equations:
        assert loc.source in msg
    assert [v.name for v in e.underdetermined_variables] == ["x", "y"]  # s is a state
    assert "-2·[1] + 1·[2]" in msg


def test_contradicting_equations_are_named():
    with pytest.raises(StructurallySingularError) as info:
        ac.compile(Contradicting)
    msg = str(info.value)
    assert "inconsistent" in msg and "contradict" in msg
    assert "0 = (-(A*sin(time)))" in msg
    assert len(info.value.extra_equations) == 2
    assert [v.name for v in info.value.underdetermined_variables] == ["x", "y"]


def test_structural_diagnosis_takes_precedence():
    class Singular(Model):
        """Structurally singular (z in no equation) and with a hidden row (y = 2x = 3x)."""

        x = Variable(start=1.0)
        y = Variable()
        z = Variable()

        def equations(self):
            yield der(self.x) == -self.x
            yield self.y == 2 * self.x
            yield self.y == 3 * self.x

    with pytest.raises(StructurallySingularError) as info:
        ac.compile(Singular)
    assert "structurally singular" in str(info.value)
    assert [v.name for v in info.value.underdetermined_variables] == ["z"]
    assert "y == (3*x)" in str(info.value)  # the equation as written, not reduced


def test_deterministic():
    runs = []
    for _ in range(3):
        g, flat = _graph(FloatingTriangle)
        res = reduce_linear(g, flat)
        g = res.graph
        runs.append(([(h.equation, h.combination, h.variables) for h in res.hidden],
                     list(g.structure.eq_names), [list(r) for r in g.structure.incidence]))
    assert runs[0] == runs[1] == runs[2]


def test_nothing_changes_without_hidden_constraints():
    g, flat = _graph(RC)
    before = ([list(r) for r in g.structure.incidence], list(g.structure.eq_names),
              [str(r) for r in g.residuals])
    res = reduce_linear(g, flat)
    g = res.graph
    assert res.hidden == [] and res.cleaned == [] and res.n_core == 0
    # only r.v = r.p.v - r.n.v: the others have parameter coefficients (r.R, c.C)
    assert res.n_linear == 1
    assert before == ([list(r) for r in g.structure.incidence], list(g.structure.eq_names),
                      [str(r) for r in g.residuals])


def test_non_smooth_equations_are_not_linear():
    class Jump(Model):
        """``2x + 2y + floor(x)`` has constant derivatives almost everywhere but is not
        affine: taken for linear, twice ``x + y = s`` minus it would be a false ``0 = 0``."""

        s = Variable(start=1.0, fixed=True)
        x = Variable(start=0.5)
        y = Variable(start=0.5)

        def equations(self):
            yield der(self.s) == -self.s + self.x
            yield self.x + self.y == self.s
            yield 2 * self.x + 2 * self.y + ca.floor(self.x) == 2 * self.s

    g, flat = _graph(Jump)
    before = [str(r) for r in g.residuals]
    res = reduce_linear(g, flat)  # no error
    g = res.graph
    assert res.hidden == [] and res.cleaned == [] and res.n_core == 1
    assert [str(r) for r in g.residuals] == before


def test_decimal_literals_cancel():
    class Decimals(Model):
        """``0.1 x + 0.2 y = 0.3 s`` is ``x + 2 y = 3 s`` divided by ten, although 0.3 is not
        3 * 0.1 in binary: a dependency, not a constraint ``1e-17 s = 0``."""

        s = Variable(start=1.0, fixed=True)
        x = Variable()
        y = Variable()

        def equations(self):
            yield der(self.s) == -self.s + self.x
            yield 0.1 * self.x + 0.2 * self.y == 0.3 * self.s
            yield self.x + 2 * self.y == 3 * self.s

    with pytest.raises(StructurallySingularError, match="linearly dependent"):
        ac.compile(Decimals)
