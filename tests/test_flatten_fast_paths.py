"""The fast paths of flattening added for issue 16 (compile speed) give what the general
paths give.

- the fast SX operators of elaboration (numbers as cached constants, ``==`` remembering its
  two sides) build the same expressions as CasADi's own operators, and the sides collect
  takes from them are the ``dep()`` of the equation;
- unmodified scalar variables and parameters (created inline) and modified ones (the
  general path) register the same records;
- a partial component is still reported, the first in tree order;
- ``connect()`` of connectors whose members were modified does not use the signature of
  their class;
- connection sets of alike connectors skip the unit comparison, and a set whose members'
  units differ by modification is still reported (as by the check without the tree);
- the sum of flows of a connection set starts from its first term: the same expression as
  ``0 + a + b + ...``;
- the instance list elaboration keeps (for ``walk``, the connection sets and the unit
  check) is the depth-first traversal of the tree.

Expected values come from CasADi itself outside the fast operators, from the general path
the fast one replaces, or from the declarations; none is recorded model output.
"""

from __future__ import annotations

import math
import warnings

import casadi as ca
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, connect
from acausal.compiler.frontend.elaborate import elaborate_model, fast_sx_operators
from acausal.compiler.frontend.fast_sx import EQ_SIDES
from acausal.compiler.frontend.flatten import flatten
from acausal.connectors import Pin
from acausal.errors import ConnectError, PartialModelError
from acausal.lang import Flow
from acausal.library.electrical import Ground, Resistor


def _serialized(exprs: list[ca.SX], x: ca.SX, y: ca.SX) -> str:
    return ca.Function("f", [x, y], exprs).serialize()


@pytest.mark.parametrize("value", [0, 0.0, -0.0, 1, 1.0, 2, -1, 2.5, 1e300, 2 ** 60, 2 ** 70,
                                   math.inf, math.nan])
def test_fast_operators_with_a_number_build_casadis_own_expressions(value: float) -> None:
    """Each operator with a number on either side: the same function as CasADi's own
    operators build outside elaboration (huge ints keep SWIG's own conversion)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")

    def build() -> list[ca.SX]:
        return [x + value, value + x, x - value, value - x, x * value, value * x,
                x / value if value != 0 else x, value / x, x == value, value == x,
                (x + y) * value + y]

    expected = _serialized(build(), x, y)
    with fast_sx_operators():
        got = _serialized(build(), x, y)
    assert got == expected


def test_equation_sides_remembered_by_eq_are_the_dependencies() -> None:
    """``a == b`` inside elaboration remembers (a == b, a, b), a number as its constant;
    the remembered sides are the two dependencies CasADi gives."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    with fast_sx_operators():
        cases = [x == y, x == 0, 0 == x + y, x * 2.0 == y - 1]
        entries = [EQ_SIDES.get(id(e)) for e in cases]
    for e, entry in zip(cases, entries):
        assert entry is not None and entry[0] is e
        assert ca.is_equal(entry[1], e.dep(0), 0) and ca.is_equal(entry[2], e.dep(1), 0)
    assert not EQ_SIDES  # cleared once the last elaboration leaves


class _Sides(Model):
    x = Variable(start=1.0)
    y = Variable()
    v = Variable(shape=2)

    def equations(self):
        yield self.x == 0.5
        yield 0 == self.x + self.y
        yield self.v == ca.vertcat(self.x, 2.0)  # a vector: the general path


def test_collected_equations_are_the_sides_of_what_equations_yields() -> None:
    """The sides of each collected equation are those CasADi reads off the yielded
    expression (dep(0), dep(1)), the vector one split per element."""
    el = elaborate_model(_Sides)
    x, y = (el.recorder.by_name[n]["symbol"] for n in ("x", "y"))
    v0, v1 = (el.recorder.by_name[f"v[{k}]"]["symbol"] for k in (0, 1))
    want = [(x, ca.SX(0.5)), (x + y, ca.SX(0)), (v0, x), (v1, ca.SX(2.0))]
    assert len(el.equations) == len(want)
    for e, (lhs, rhs) in zip(el.equations, want):
        assert ca.is_equal(e.lhs, lhs, 2) and ca.is_equal(e.rhs, rhs, 2), (e.lhs, e.rhs)
        assert e.component == "" and e.cls == "_Sides"


class _Leaf(Model):
    k = Parameter(2.0, unit="V", min=0.0)
    n = Parameter(3, unit="A/V")  # an int default
    u = Variable(start=1.5, unit="V", fixed=True)
    w = Variable(unit="A", nominal=2.0)

    def equations(self):
        yield self.u == self.k
        yield self.w == self.n * self.u


class _TwoLeaves(Model):
    plain = _Leaf()
    modified = _Leaf(u={"unit": "V"}, k=2.0, n=3, w={"nominal": 2.0})


def test_inline_members_register_what_the_general_path_registers() -> None:
    """The unmodified leaf (inline path) and the leaf modified to the same values (general
    path) register the same records, name for name."""
    rec = elaborate_model(_TwoLeaves).recorder
    keys = ("role", "kind", "component", "decl", "name", "start", "source", "member",
            "connector", "value")
    for member in ("k", "n", "u", "w"):
        a, b = rec.by_name[f"plain.{member}"], rec.by_name[f"modified.{member}"]
        assert set(a) == set(b), member
        for key in keys:
            if key in a and key not in ("component", "name", "decl"):
                assert a[key] == b[key], (member, key)
        assert a["symbol"].name() == f"plain.{member}"
    flat = flatten(_TwoLeaves)
    params = {p.name: p for p in flat.parameters}
    assert params["plain.n"].value == 3.0 and type(params["plain.n"].value) is float
    assert params["plain.k"].value == params["modified.k"].value == 2.0
    fixed = {v.name: (v.start, v.fixed, v.unit, v.nominal) for v in flat.variables}
    assert fixed["plain.u"] == fixed["modified.u"] == (1.5, True, "V", None)
    assert fixed["plain.w"] == fixed["modified.w"] == (None, False, "A", 2.0)


def test_the_first_partial_component_in_tree_order_is_reported() -> None:
    class Half(Model, partial=True):
        x = Variable()

    class Inner(Model):
        deep = Half()

    class Top(Model):
        a = Resistor()
        b = Inner()
        c = Half()

    with pytest.raises(PartialModelError, match=r"component b\.deep "):
        ac.flatten(Top)


def test_connect_of_a_connector_with_a_modified_member_kind_is_refused() -> None:
    """``Pin(v=Flow())`` is not a Pin any more for connect(); an unmodified pin connected to
    another still is (the class's signature is only used for unmodified connectors)."""

    class Bad(Model):
        a = Pin()
        b = Pin(v=Flow(unit="V"))
        g = Ground()

        def equations(self):
            connect(self.a, self.g.p)
            connect(self.a, self.b)
            return []

    with pytest.raises(ConnectError, match="incompatible connectors"):
        elaborate_model(Bad)


class _MixedUnits(Model):
    """Two pins of one class in one connection set, one with its potential in A."""

    r1 = Resistor()
    r2 = Resistor(p={"v": {"unit": "A"}})
    g = Ground()

    def equations(self):
        connect(self.r1.p, self.r2.p)
        connect(self.r1.n, self.g.p)
        connect(self.r2.n, self.g.p)
        return []


def test_a_connection_set_whose_units_differ_by_modification_is_reported() -> None:
    """Found through the tree as without it (the loop over every variable)."""
    from acausal.compiler.frontend import flatten as flatten_mod

    seen: list[list[str]] = []
    original = flatten_mod.check_units

    def both(flat, mode, constants, tree):
        seen.append(original(flat, mode, constants, tree))
        seen.append(original(flat, mode, constants, None))
        return seen[-1]

    flatten_mod.check_units = both
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            flatten(_MixedUnits, check_balance=False, units="warn")
    finally:
        flatten_mod.check_units = original
    with_tree, without = seen
    sets = [p for p in with_tree if p.startswith("connection set")]
    assert sets and "r2.p.v" in sets[0] and "r1.p.v" in sets[0], with_tree
    assert sets == [p for p in without if p.startswith("connection set")]


def test_sum_of_flows_is_the_sum_from_zero() -> None:
    """The flow equation of a three-pin set is ``0 + a.i + b.i + c.i`` as CasADi builds it
    (the leading zero vanishes), inside flows positive; the outside one enters negated."""

    class Node(Model):
        p = Pin()
        r = Resistor[3]

        def equations(self):
            for k in range(3):
                connect(self.r[k].p, self.p)
            return []

    class Top(Model):
        node = Node()
        g = Ground()

        def equations(self):
            connect(self.node.p, self.g.p)
            for k in range(3):
                connect(self.node.r[k].n, self.g.p)
            return []

    flat = flatten(Top, check_balance=False)
    sym = {v.name: v.symbol for v in flat.variables}
    sums = [e for e in flat.equations if e.kind == "connect" and e.label.startswith(
        "sum of flows i at node.r[0].p")]
    assert len(sums) == 1
    eq = sums[0]
    # the set's members in its order, as the label lists them; node.p is the outside one
    members = eq.label.split(" at ", 1)[1].split(" + ")
    assert sorted(members) == ["node.p", "node.r[0].p", "node.r[1].p", "node.r[2].p"]
    expected = 0
    for m in members:
        expected = expected + (-sym[m + ".i"] if m == "node.p" else sym[m + ".i"])
    assert ca.is_equal(eq.lhs, expected, 10), (eq.lhs, expected)
    assert ca.is_equal(eq.rhs, ca.SX(0), 1)
    values = {"node.r[0].p.i": 1.0, "node.r[1].p.i": 2.0, "node.r[2].p.i": 4.0,
              "node.p.i": 8.0}
    f = ca.Function("f", [sym[n] for n in values], [eq.lhs])
    assert float(f(*values.values())) == 1.0 + 2.0 + 4.0 - 8.0


def _canonical(labels: dict[str, int]) -> dict[str, int]:
    """The partition ``labels`` makes of its keys, numbered in key order (so that two
    numberings of one partition compare equal)."""
    first: dict[int, int] = {}
    return {k: first.setdefault(v, len(first)) for k, v in sorted(labels.items())}


def test_walk_and_tree_units_through_the_kept_order_match_the_traversals() -> None:
    """The instance list elaboration keeps for the top is the depth-first traversal of the
    tree (children in declaration order), and the unit check's signatures and connector
    suffixes found through it partition the tree as those of the breadth-first traversal."""
    from acausal.compiler.frontend.elaborate import _walk, walk
    from acausal.compiler.frontend.unit_check import tree_units
    from benchmarks.structural_scaling import ladder
    from examples.oscillation_test_case import OscillationTestCase

    for model in (ladder(3), OscillationTestCase, _TwoLeaves):
        top = elaborate_model(model).top
        kept = list(walk(top))
        assert len(kept) == len(list(_walk(top)))
        assert all(a is b for a, b in zip(kept, _walk(top)))
        fast = tree_units(top)
        order = top.__dict__.pop("_instances")
        try:
            slow = tree_units(top)
        finally:
            top.__dict__["_instances"] = order
        assert _canonical(fast.signature) == _canonical(slow.signature)
        assert fast.suffixes == slow.suffixes and fast.units == slow.units
