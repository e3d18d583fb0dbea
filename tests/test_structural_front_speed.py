"""The cheaper forms of the structural front (issue 16: events, alias elimination, linear
analysis, graph) give what the plain forms give.

Each helper is checked against an independent reference computed here: ``vertcat`` and
``np.unique`` themselves, element-by-element CasADi calls (``is_constant``, ``depends_on``,
``substitute`` of one expression), numbers worked out by hand. The alias elimination's
lazily split expressions are checked against the column they come from and against values
by hand.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.compiler.frontend.alias import Eliminated, eliminate_aliases
from acausal.compiler.symbolic import linear


def _same_nodes(a: ca.SX, b: ca.SX) -> bool:
    """Same shape, same sparsity and the very same expression nodes entry by entry."""
    if a.shape != b.shape or a.sparsity() != b.sparsity():
        return False
    return all(x.element_hash() == y.element_hash()
               for x, y in zip(a.nonzeros(), b.nonzeros()))


# --- column, take, unique -------------------------------------------------------------

def test_column_is_vertcat_of_scalars_node_for_node():
    x = ca.SX.sym("x", 4)
    scalars = [x[0], 2 * x[1], ca.SX(1, 1), ca.SX(3.5), ca.sin(x[3]), x[0]]
    got = linear.column(scalars)
    assert _same_nodes(got, ca.vertcat(*scalars))
    assert got.shape == (6, 1) and got.nnz() == 5     # the structural zero kept


def test_column_of_columns_and_of_nothing_is_vertcat():
    x = ca.SX.sym("x", 3)
    parts = [x, x[1], ca.SX.sym("y", 2)]
    assert _same_nodes(linear.column(parts), ca.vertcat(*parts))
    assert linear.column([]).shape == (0, 1)
    assert _same_nodes(linear.column([x[2]]), ca.vertcat(x[2]))


@pytest.mark.parametrize("idx", [[3, 0, 3, 5], [2], [], list(range(6))])
def test_take_of_a_dense_column_is_its_elements(idx):
    x = ca.SX.sym("x", 6)
    col = ca.vertcat(*[(k + 1) * x[k] for k in range(6)])
    ref = ca.vertcat(*[col[k] for k in idx]) if idx else ca.SX(0, 1)
    got = linear.take(col, np.array(idx, dtype=np.int64))
    assert got.shape == (len(idx), 1)
    assert _same_nodes(got, ref)


def test_take_of_a_sparse_column_and_of_a_scalar_keeps_rows():
    x = ca.SX.sym("x", 2)
    sparse = ca.vertcat(x[0], ca.SX(1, 1), x[1])          # row 1 a structural zero
    got = linear.take(sparse, [2, 1, 0])
    assert got.shape == (3, 1) and got.nnz() == 2
    assert _same_nodes(got[0], x[1]) and _same_nodes(got[2], x[0])
    s = ca.SX.sym("s")
    assert linear.take(s, [0, 0]).shape == (2, 1)         # not a row


@pytest.mark.parametrize("seed", range(5))
def test_unique_is_numpy_unique(seed):
    rng = np.random.default_rng(seed)
    for size in (0, 1, 2, 17, 3000):
        x = rng.integers(-50, 50 if seed % 2 else 10**6, size)
        got = linear.unique(x)
        assert got.tolist() == sorted(set(x.tolist()))
        assert got.dtype == np.unique(x).dtype


# --- constant_values ------------------------------------------------------------------

def test_constant_values_against_one_test_per_element():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    exprs = [ca.SX(2.0), x * 0 + 3, p, ca.sin(p) * 0, ca.SX(1) / 0, x < 1, -p + p,
             ca.SX(-1.5), ca.cos(ca.SX(0.0)), p * x]
    is_const, values = linear.constant_values(ca.vertcat(*exprs))
    for e, c, v in zip(exprs, is_const.tolist(), values.tolist()):
        ref = bool(ca.SX(e).is_constant())
        assert c == ref
        if ref:
            assert v == float(ca.evalf(e)) or (np.isinf(v) and np.isinf(float(ca.evalf(e))))
        else:
            assert np.isnan(v)


def test_constant_values_of_constants_only():
    is_const, values = linear.constant_values(ca.vertcat(ca.SX(2), ca.SX(-5.0)))
    assert is_const.tolist() == [True, True] and values.tolist() == [2.0, -5.0]
    is_const, values = linear.constant_values(ca.SX(0, 1))
    assert len(is_const) == 0 and len(values) == 0


# --- LinearInfo: coefficients' dependencies, offsets on demand ------------------------

def _system():
    u = ca.SX.sym("u", 5)
    p, t = ca.SX.sym("p"), ca.SX.sym("t")
    r = ca.vertcat(u[0] - 2 * u[1] + p,           # constant coefficients, parameter offset
                   u[1] * u[2] - t,                # coefficients depend on the other unknown
                   p * u[3] + ca.sin(t),           # parameter coefficient, offset in time
                   u[4] - u[0] + 3,                # constant offset
                   u[2] ** 2 + u[3] * p * u[4],    # nonlinear in several unknowns
                   (u[0] + p) - p)                 # offset vanishes only once u is zero
    return r, u, p, t


def test_coefficient_dependencies_are_the_unknowns_each_coefficient_contains():
    r, u, p, t = _system()
    info = linear.analyse(r, u, t)
    J = ca.jacobian(r, u)
    for e in range(r.numel()):
        for k in range(info.indptr[e], info.indptr[e + 1]):
            v = int(info.cols[k])
            coef = J[e, v]
            ref = [j for j in range(u.numel()) if ca.depends_on(coef, u[j])]
            got = info.dep_cols[info.dep_indptr[k]:info.dep_indptr[k + 1]].tolist()
            assert got == ref, (e, v)
            assert bool(info.coef_time[k]) == bool(ca.depends_on(coef, t))


def test_offsets_are_the_residuals_at_zero_unknowns_computed_when_asked():
    r, u, p, t = _system()
    info = linear.analyse(r, u, t)
    assert "_offsets" not in info.__dict__              # not computed by the analysis
    ref = [ca.substitute(r[e], u, ca.DM.zeros(5)) for e in range(r.numel())]
    f = ca.Function("f", [p, t], [info.offset])
    g = ca.Function("g", [p, t], [ca.vertcat(*ref)])
    for pv, tv in ((0.3, 1.1), (-2.0, 0.25)):
        assert np.allclose(np.asarray(f(pv, tv)).ravel(), np.asarray(g(pv, tv)).ravel())
    assert info.offset_is_const.tolist() == [bool(x.is_constant()) for x in ref]
    assert info.offset_time.tolist() == [bool(ca.depends_on(x, t)) for x in ref]
    # by hand: the last row's offset is (0 + p) - p = 0, a constant; the fourth's is 3
    assert info.offset_value[3] == 3.0 and info.offset_value[5] == 0.0
    assert np.isnan(info.offset_value[0]) and np.isnan(info.offset_value[2])


@pytest.mark.parametrize("rows", [[0, 3, 5], [2], [], [1, 4]])
def test_offsets_of_some_rows_are_those_of_all_rows(rows):
    r, u, p, t = _system()
    full = linear.analyse(r, u, t)
    some = linear.analyse(r, u, t)
    off, is_const, value, on_time = some.offsets(np.array(rows, dtype=np.int64))
    assert "_offsets" not in some.__dict__
    assert off.numel() == len(rows)
    assert is_const.tolist() == full.offset_is_const[rows].tolist()
    assert np.array_equal(value, full.offset_value[rows], equal_nan=True)
    assert on_time.tolist() == full.offset_time[rows].tolist()
    if rows:
        f = ca.Function("f", [p, t], [off])
        g = ca.Function("g", [p, t], [linear.take(full.offset, rows)])
        assert np.allclose(np.asarray(f(0.7, 0.4)).ravel(), np.asarray(g(0.7, 0.4)).ravel())
    # once all offsets are known, a part of them is read from them
    cached = full.offsets(np.array(rows, dtype=np.int64))
    assert cached[1].tolist() == is_const.tolist()


# --- alias elimination: expressions split on demand ------------------------------------

class Chain(Model):
    """``a = x``, ``b = -a``, ``c = 2 k`` and ``der(x) = -x + b``: by hand, with x = 0.5 and
    k = 3, a = 0.5, b = -0.5, c = 6."""

    k = Parameter(3.0)
    x = Variable(start=1.0, fixed=True)
    a = Variable()
    b = Variable()
    c = Variable()

    def equations(self):
        yield der(self.x) == -self.x + self.b + self.c
        yield self.a == self.x
        yield self.b == -self.a
        yield self.c == 2 * self.k


def test_eliminated_expressions_are_the_entries_of_the_eliminated_column():
    flat = ac.flatten(Chain)
    red = eliminate_aliases(flat)
    x, k = flat.variable("x").symbol, flat.parameter("k").symbol
    by_hand = {"a": 0.5, "b": -0.5, "c": 6.0}
    col = red.eliminated_vector()
    f = ca.Function("f", [x, k], [col], {"allow_free": True})
    vals = dict(zip(red.eliminated, np.asarray(f(0.5, 3.0)).ravel().tolist()))
    for name, want in by_hand.items():
        assert vals[name] == want
        e = red.eliminated[name]
        g = ca.Function("g", [x, k], [e.expr], {"allow_free": True})
        assert float(g(0.5, 3.0)) == want
    assert red.eliminated_vector() is col               # reading entries keeps the column


def test_assigning_an_eliminated_expression_rebuilds_the_column():
    flat = ac.flatten(Chain)
    red = eliminate_aliases(flat)
    x, k = flat.variable("x").symbol, flat.parameter("k").symbol
    red.eliminated["a"].expr = 4 * x
    f = ca.Function("f", [x, k], [red.eliminated_vector()], {"allow_free": True})
    vals = dict(zip(red.eliminated, np.asarray(f(0.5, 3.0)).ravel().tolist()))
    assert vals == {"a": 2.0, "b": -0.5, "c": 6.0}
    e = Eliminated(red.eliminated["c"].variable, 5 * k, "parameter")
    assert e.from_column is False and float(ca.evalf(ca.substitute(e.expr, k, 2))) == 10.0
    assert repr(e) == (f"Eliminated(variable={e.variable!r}, expr={5 * k!r}, "
                       "kind='parameter', equation=None)")


# --- the graph's coefficient column -----------------------------------------------------

def test_coefficient_column_is_the_coefficients_of_the_keys():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from structural_scaling import ladder

    from acausal.compiler.structure.graph import build_graph

    flat = ac.flatten(ladder(4))
    g = build_graph(eliminate_aliases(flat), flat.time)
    keys = sorted(g.coef)[::-1][:7] + sorted(g.coef)[:2]
    got = g.coefficient_column(keys)
    assert _same_nodes(got, ca.vertcat(*[g.coef[k] for k in keys]))
    # a coefficient replaced since (as a pass may do): that one is read from the dict
    h = g.copy()
    h.coef[keys[0]] = ca.SX(42.0)
    got = h.coefficient_column(keys)
    assert float(ca.evalf(got[0])) == 42.0
    assert _same_nodes(got[1:], ca.vertcat(*[g.coef[k] for k in keys[1:]]))
    assert g.coefficient_column([]).shape == (0, 1)
