"""Alias elimination's groups as a spanning forest (issue 16): the rows kept as aliases are
those a union-find taking the rows in order accepts, and the sign of every member follows
the signs along its group's tree.

Checked against an independent union-find written here (random edge lists with repeated and
reversed pairs), and against the closed form of small models: a chain of signed aliases
resolved by hand, a constant group, and a cycle whose closing equation must stay.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal import Model, Variable, der
from acausal.compiler.frontend.alias import _spanning_rows, eliminate_aliases


def _union_find_accepts(a: list[int], b: list[int]) -> list[bool]:
    """Reference: plain union-find over the edges in order; True where an edge joined two
    groups (written for the test, shares nothing with the code under test)."""
    parent: dict[int, int] = {}

    def find(i: int) -> int:
        while parent.get(i, i) != i:
            i = parent[i]
        return i

    out = []
    for x, y in zip(a, b):
        rx, ry = find(x), find(y)
        out.append(rx != ry)
        if rx != ry:
            parent[rx] = ry
    return out


@pytest.mark.parametrize("seed", range(6))
def test_spanning_rows_are_what_a_union_find_in_order_accepts(seed):
    """Random sparse graphs (isolated vertices, repeated and reversed pairs, cycles): the
    same accepted edges as the reference union-find."""
    rng = np.random.default_rng(seed)
    n_v, n_e = int(rng.integers(5, 60)), int(rng.integers(1, 120))
    a = rng.integers(0, n_v, n_e) * 7 + 3          # sparse, unsorted variable numbers
    b = rng.integers(0, n_v, n_e) * 7 + 3
    keep = a != b
    a, b = a[keep], b[keep]
    rev = rng.random(len(a)) < 0.3
    a[rev], b[rev] = b[rev], a[rev].copy()
    got = _spanning_rows(a, b)
    assert got.tolist() == _union_find_accepts(a.tolist(), b.tolist())


def test_spanning_rows_of_no_edges():
    assert _spanning_rows(np.zeros(0, np.int64), np.zeros(0, np.int64)).tolist() == []


class SignChain(Model):
    """x' = -a with a = -b, b = c, c = -d, d = x: every one of a..d is ±x (x has a
    derivative, so it is the representative); e = 3 and f = -e are constants."""

    x = Variable(start=1.0, fixed=True)
    a = Variable()
    b = Variable()
    c = Variable()
    d = Variable()
    e = Variable()
    f = Variable()

    def equations(self):
        yield der(self.x) == -self.a
        yield self.a == -self.b
        yield self.b == self.c
        yield self.c + self.d == 0
        yield self.d == self.x
        yield self.e == 3.0
        yield self.f == -self.e


def test_signs_along_a_chain_and_a_constant_group():
    """By hand: d = x, c = -d = -x, b = c = -x, a = -b = x; e = 3, f = -3."""
    flat = ac.flatten(SignChain)
    red = eliminate_aliases(flat)
    x = flat.variable("x").symbol
    want = {"a": (1, "alias"), "b": (-1, "negated_alias"), "c": (-1, "negated_alias"),
            "d": (1, "alias")}
    for name, (sign, kind) in want.items():
        el = red.eliminated[name]
        assert el.kind == kind, name
        assert ca.is_equal(ca.simplify(el.expr - sign * x), ca.SX(0), 2), name
    assert red.eliminated["e"].kind == "constant"
    assert float(ca.evalf(red.eliminated["e"].expr)) == 3.0
    assert float(ca.evalf(red.eliminated["f"].expr)) == -3.0
    assert [v.name for v in red.variables if v.kind != "derivative"] == ["x"]
    # and the compiled model: x' = -x from x(0) = 1
    m = ac.compile(SignChain)
    res = m.simulate(1.0, n_points=11)
    assert res["x"][-1] == pytest.approx(np.exp(-1.0), rel=1e-4)
    assert res["b"][-1] == pytest.approx(-np.exp(-1.0), rel=1e-4)


class AliasCycle(Model):
    """a = b, b = -c, a = -c: the third closes a cycle (consistent), so it stays as an
    equation, and the first two eliminate b and c."""

    a = Variable()
    b = Variable()
    c = Variable()

    def equations(self):
        yield self.a == self.b
        yield self.b == -self.c
        yield self.a == -self.c


def test_the_row_closing_a_cycle_stays_an_equation():
    flat = ac.flatten(AliasCycle)
    red = eliminate_aliases(flat)
    assert sorted(red.eliminated) == ["b", "c"]
    assert len(red.equations) == 1
    assert red.equations[0].origin is flat.equations[2]
    a = flat.variable("a").symbol
    r = ca.Function("r", [a], [red.equations[0].residual], {"allow_free": True})
    assert float(r(1.7)) == 0.0            # a + c with c = -a: holds for every a
    assert ca.is_equal(ca.simplify(red.eliminated["c"].expr + a), ca.SX(0), 2)
    assert ca.is_equal(red.eliminated["b"].expr, a, 2)


def test_eliminated_vector_is_the_eliminated_expressions_in_order():
    """The column handed to code generation holds the eliminated expressions in the order of
    ``eliminated`` (a = x, b = -x, e = 3 at x = 0.25, by hand); after an entry is replaced it
    is rebuilt from the dict, not taken from the elimination."""
    from acausal.compiler.frontend.alias import Eliminated

    flat = ac.flatten(SignChain)
    red = eliminate_aliases(flat)
    x = flat.variable("x").symbol
    names = list(red.eliminated)
    f = ca.Function("f", [x], [red.eliminated_vector()], {"allow_free": True})
    got = dict(zip(names, np.asarray(f(0.25)).ravel()))
    assert got["a"] == 0.25 and got["b"] == -0.25 and got["e"] == 3.0
    old = red.eliminated["a"]
    red.eliminated["a"] = Eliminated(old.variable, 7 * x, "alias")
    f = ca.Function("f", [x], [red.eliminated_vector()], {"allow_free": True})
    assert dict(zip(names, np.asarray(f(0.25)).ravel()))["a"] == 1.75
