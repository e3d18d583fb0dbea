"""The incidence and unknown column that alias elimination hands to the graph (issue 16),
the split sparsity of large systems, and the representative keys kept as one table.

Checked against CasADi's own ``jacobian_sparsity`` of the same expressions (computed here,
in one call, without the code under test), against incidence patterns known by
construction, against :func:`build_graph` run without the kept columns (the path that
computes everything afresh), and against the rule :func:`_rep_key` applied per variable.
"""

from __future__ import annotations

import inspect
import os
import sys
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.compiler.frontend.alias import _rep_key, _RepKeys, eliminate_aliases
from acausal.compiler.frontend.events import extract_events
from acausal.compiler.frontend.flat import FlatVariable
from acausal.compiler.frontend.flatten import flatten
from acausal.compiler.structure.graph import build_graph
from acausal.compiler.symbolic import linear
from acausal.library import demos

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "benchmarks"))
from structural_scaling import ladder  # noqa: E402


def _casadi_pattern(r: ca.SX, u: ca.SX) -> tuple[list[int], list[int]]:
    """Reference: CasADi's pattern of the whole Jacobian in one call, as CSR lists."""
    sp = ca.jacobian_sparsity(r, u).T
    return list(sp.colind()), list(sp.row())


class Chained(Model):
    """Aliases over several rounds, a negated alias of a state (a derivative is created for
    the representative), a constant and a parameter expression."""

    k = Parameter(2.0)
    x = Variable(start=1.0, fixed=True)
    y = Variable()
    z = Variable(start=0.5)
    w = Variable()
    c = Variable()
    p = Variable()
    q = Variable()

    def equations(self):
        yield der(self.x) == -self.x + self.q
        yield self.y == -self.x
        yield self.z == self.y
        yield self.w == self.z - self.c
        yield self.c == 0
        yield self.p == 2 * self.k
        yield self.q == self.p * self.w


def _models() -> list:
    ms = [v for v in vars(demos).values() if inspect.isclass(v) and issubclass(v, ac.Model)
          and v.__module__ == demos.__name__]
    return ms + [Chained, ladder(3), ladder(40)]


def _reduced(model):
    flat, _ = extract_events(flatten(model))
    return flat, eliminate_aliases(flat)


@pytest.mark.parametrize("model", _models(), ids=lambda m: getattr(m, "__name__", "ladder"))
def test_alias_incidence_is_the_pattern_of_the_remaining_system(model):
    """The incidence alias elimination keeps is CasADi's pattern of the reduced residuals
    in the reduced unknowns, and the unknown column holds the remaining symbols in order."""
    _, red = _reduced(model)
    u = red.unknown_vector()
    assert u.numel() == len(red.variables)
    assert all(ca.is_equal(u[i], v.symbol) for i, v in enumerate(red.variables))
    inc = red.incidence()
    assert inc is not None
    ref = _casadi_pattern(red.residual_vector(), u)
    assert inc[0].tolist() == ref[0] and inc[1].tolist() == ref[1]


def test_incidence_is_dropped_when_the_system_changes_or_was_not_analysed():
    flat, red = _reduced(Chained)
    assert red.incidence() is not None
    red.equations.pop()
    assert red.incidence() is None
    assert eliminate_aliases(flat, enabled=False).incidence() is None


@pytest.mark.parametrize("model", [Chained, ladder(25)], ids=["Chained", "ladder"])
def test_graph_from_the_kept_columns_equals_the_graph_built_afresh(model):
    """build_graph with the kept incidence/column and with neither (the fallback computes
    both itself): the same incidence, solvability, kinds and coefficient expressions."""
    flat, red = _reduced(model)
    fresh = replace(red, _unknowns=None, _incidence=None)
    assert fresh.incidence() is None
    a, b = build_graph(red, flat.time), build_graph(fresh, flat.time)
    assert a.structure.incidence == b.structure.incidence
    assert a.structure.solvable == b.structure.solvable
    assert a.kinds == b.kinds
    assert {k: str(c) for k, c in a.coef.items()} == {k: str(c) for k, c in b.coef.items()}


def _dense_system(n: int) -> tuple[ca.SX, ca.SX, list[list[int]]]:
    """Rows ``x_i - x_{i+1}``, ``x_i * g`` (g: a dense column), one dense row ``sum x``
    and one row free of unknowns; returns residuals, unknowns and each row's columns."""
    x = ca.SX.sym("x", n)
    g = ca.SX.sym("g")
    p = ca.SX.sym("p")
    rows, cols = [], []
    for i in range(n - 1):
        rows.append(x[i] - x[i + 1])
        cols.append([i, i + 1])
        rows.append(x[i] * g + p)
        cols.append([i, n])
    rows.append(ca.sum1(x))
    cols.append(list(range(n)))
    rows.append(p * 3)
    cols.append([])
    return ca.vertcat(*rows), ca.vertcat(x, g), cols


@pytest.mark.parametrize("n", [5, 70, 300])
def test_split_sparsity_is_the_pattern_known_by_construction(monkeypatch, n):
    """The split path (forced from the first row) gives the incidence each row was built
    with, and CasADi's pattern of the whole."""
    monkeypatch.setattr(linear, "_SPLIT_ROWS", 1)
    r, u, cols = _dense_system(n)
    indptr, got = linear.sparsity(r, u)
    assert np.diff(indptr).tolist() == [len(c) for c in cols]
    assert got.tolist() == [c for cs in cols for c in cs]
    ref = _casadi_pattern(r, u)
    assert indptr.tolist() == ref[0] and got.tolist() == ref[1]


def test_split_sparsity_of_a_ladder_is_casadis_pattern(monkeypatch):
    flat = flatten(ladder(60))
    r = flat.residuals()
    u = ca.vertcat(*[v.symbol for v in flat.variables])
    ref = _casadi_pattern(r, u)
    monkeypatch.setattr(linear, "_SPLIT_ROWS", 1)
    indptr, cols = linear.sparsity(r, u)
    assert indptr.tolist() == ref[0] and cols.tolist() == ref[1]


def test_rep_key_table_follows_the_rule_as_variables_change():
    """The table equals :func:`_rep_key` of every variable, also after a derivative is
    created (and its base gains one) and a representative inherits a start value."""
    flat = flatten(Chained)
    variables = list(flat.variables)
    der_of = {v.derivative_of: v.name for v in variables
              if v.kind == "derivative" and v.derivative_of}
    keys = _RepKeys(variables, der_of)

    def rule() -> np.ndarray:
        return np.array([_rep_key(v, v.name in der_of, i)[:5]
                         for i, v in enumerate(variables)], dtype=np.int64)

    assert (keys.table == rule()).all()
    base = next(i for i, v in enumerate(variables) if v.name.endswith("y"))
    dv = FlatVariable(f"der({variables[base].name})", ca.SX.sym("d"), "derivative", "", "",
                      derivative_of=variables[base].name)
    variables.append(dv)
    keys.append(dv, dv.name in der_of)
    der_of[variables[base].name] = dv.name
    keys.has_derivative(base)
    w = next(i for i, v in enumerate(variables) if v.name.endswith("w"))
    assert not variables[w].start_given
    variables[w].start_given = True
    keys.start_given(w)
    assert (keys.table == rule()).all()
