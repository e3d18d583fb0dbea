"""Code generation, problem set-up and statistics without repeated per-element work (issue 16).

The faster forms are checked against the definitions they replace, written out here
independently: the greedy colouring of the assignment equations, the extension of state
priorities along derivative chains, the residuals sliced from alias elimination's column
(and the equations that must not be), the check for symbols left free, the default outputs
of a problem built by hand, and the statistics of a subtree.
"""

from __future__ import annotations

import random
import types

import casadi as ca
import numpy as np
import pytest

import acausal
from acausal.compiler.backend.codegen import (
    _alias_unknowns,
    _check_free,
    _colour_classes,
    _residual_column,
    _symbol_column,
)
from acausal.compiler.backend.statistics import compute
from acausal.compiler.pipeline import compile_structure
from acausal.compiler.structure.state_selection import _chain_priority
from acausal.errors import ModelDefinitionError
from acausal.library.demos import RLC
from acausal.problem import DAEProblem
from benchmarks.structural_scaling import ladder


def _greedy_reference(n: int, pairs: list[tuple[int, int]]) -> list[list[int]]:
    """Greedy colouring by its definition: row i takes the smallest colour that no row j
    sharing an off-diagonal entry (i, j) or (j, i) with it has taken before it."""
    edges = {(i, j) for i, j in pairs if i != j}
    colour: list[int] = []
    for i in range(n):
        used = {colour[j] for j in range(i) if (i, j) in edges or (j, i) in edges}
        c = 0
        while c in used:
            c += 1
        colour.append(c)
    classes: list[list[int]] = [[] for _ in range(max(colour) + 1)] if colour else []
    for i, c in enumerate(colour):
        classes[c].append(i)
    return classes


@pytest.mark.parametrize("seed", range(6))
def test_colour_classes_are_the_greedy_colouring(seed: int):
    """Random square patterns (with and without diagonal, repeated edges, empty rows): the
    classes are those of the definition, and no row of a class uses another row's column."""
    rng = random.Random(seed)
    n = rng.randint(1, 40)
    pairs = [(rng.randrange(n), rng.randrange(n)) for _ in range(rng.randint(0, 3 * n))]
    pairs += [(i, i) for i in range(n) if rng.random() < 0.5]
    rows, cols = zip(*pairs) if pairs else ((), ())
    sp = ca.Sparsity.triplet(n, n, list(rows), list(cols))
    classes = _colour_classes(sp)
    assert classes == _greedy_reference(n, pairs)
    off = {(i, j) for i, j in pairs if i != j}
    for cl in classes:
        assert not any((i, j) in off for i in cl for j in cl)


def test_colour_classes_of_an_empty_pattern():
    assert _colour_classes(ca.Sparsity(0, 0)) == []


def _chain_reference(n: int, priority: list[float], roots: list[int]) -> list[float]:
    """Per variable: over the variables of its chain (same root) that carry a priority
    (index below len(priority)), the minimum if it is negative, else the maximum; 0 when
    none of the chain carries one."""
    out = []
    for v in range(n):
        vals = [priority[u] for u in range(min(n, len(priority))) if roots[u] == roots[v]]
        out.append(0.0 if not vals else min(vals) if min(vals) < 0 else max(vals))
    return out


@pytest.mark.parametrize("seed", range(5))
def test_chain_priority_is_the_chain_minimum_or_maximum(seed: int):
    rng = random.Random(seed)
    n = rng.randint(1, 30)
    roots = [rng.randrange(v + 1) for v in range(n)]   # each variable's chain bottom
    m = rng.choice([n, n // 2, n + 3])                  # shorter and longer priority lists
    priority = [rng.choice([-1.0, 0.0, 0.5, 1.0, 2.0]) for _ in range(m)]
    got = _chain_priority(types.SimpleNamespace(n_vars=n), priority, roots)
    assert got == _chain_reference(n, priority, roots)
    assert all(type(x) is float for x in got)
    assert _chain_priority(types.SimpleNamespace(n_vars=n), None, roots) == [0.0] * n


def test_residuals_are_sliced_from_the_alias_column_unless_rewritten():
    """The residuals of the graph's equations come from alias elimination's column while
    they are still its entries; a residual rewritten afterwards (as the linear reduction and
    index reduction do) is taken as it now is, not as the column kept it."""
    cs = compile_structure(ladder(3))
    g = cs.graph
    eqs = list(range(len(g.residuals)))[::-1]
    col = _residual_column(g, eqs)
    assert col.shape == (len(eqs), 1)
    for k, e in enumerate(eqs):
        assert ca.is_equal(col[k], g.residuals[e], 10)
    g.residuals[eqs[1]] = 2 * g.residuals[eqs[1]] + 1  # rewritten after alias elimination
    col2 = _residual_column(g, eqs)
    assert ca.is_equal(col2[1], g.residuals[eqs[1]], 10)
    assert not ca.is_equal(col2[1], col[1], 10)
    assert _residual_column(g, []).shape == (0, 1)


def test_symbols_come_from_the_alias_column_only_while_they_are_its_unknowns():
    """The graph's symbols are taken from alias elimination's column of its unknowns when
    the graph's first variables are exactly those unknowns (the ones index reduction adds
    appended), and concatenated otherwise: a replaced symbol or a stale column."""
    def _column_of(g):   # as generate_problem calls it
        return _symbol_column(g, _alias_unknowns(g))

    a, b, c = (ca.SX.sym(n) for n in "abc")
    calls: list[int] = []
    column = ca.vertcat(a, b)
    red = types.SimpleNamespace(variables=[types.SimpleNamespace(symbol=a),
                                           types.SimpleNamespace(symbol=b)],
                                unknown_vector=lambda: calls.append(1) or column)
    got = _column_of(types.SimpleNamespace(symbols=[a, b, c], reduced=red))
    assert calls == [1] and ca.is_equal(got, ca.vertcat(a, b, c))
    got = _column_of(types.SimpleNamespace(symbols=[a, c], reduced=red))
    assert calls == [1] and ca.is_equal(got, ca.vertcat(a, c))
    column = ca.vertcat(a)   # stale: another length than the unknowns
    got = _column_of(types.SimpleNamespace(symbols=[a, b], reduced=red))
    assert calls == [1, 1] and ca.is_equal(got, ca.vertcat(a, b))
    assert _column_of(types.SimpleNamespace(symbols=[a, b])).shape == (2, 1)


def test_check_free_names_a_symbol_left_unresolved():
    x, z, p, t, f, stray = (ca.SX.sym(n) for n in ("x", "z", "p", "time", "flag", "stray"))
    _check_free([x * z + p * t], x, z, p, t, "the generated equations")
    _check_free([x * f], x, z, p, t, "the event equations", extra=f)
    with pytest.raises(ModelDefinitionError, match=r"the generated equations .*'stray'"):
        _check_free([x + stray], x, z, p, t, "the generated equations")
    with pytest.raises(ModelDefinitionError, match="flag"):
        _check_free([x * f], x, z, p, t, "the event equations")


def test_problem_adds_the_missing_default_outputs_in_order():
    """Outputs not named by the caller are added in the documented order (each state, then
    its derivative, then algebraics, then parameters), with their expressions; names given
    are kept as given."""
    t = ca.SX.sym("t")
    a, b, w, k = (ca.SX.sym(n) for n in ("a", "b", "w", "k"))
    P = DAEProblem(t=t, x=ca.vertcat(a, b), z=w, p=k, ode=ca.vertcat(-k * a, a - b),
                   alg=w - 2 * a, x_names=["a", "b"], z_names=["w"], p_names=["k"],
                   p_values=[3.0], x_start=[1.0, 0.0], z_start=[2.0],
                   outputs={"a": a, "der(b)": a - b, "y": a + w})
    assert list(P.outputs) == ["a", "der(b)", "y", "der(a)", "b", "w", "k"]
    f = ca.Function("f", [P.x, P.z, P.p], [ca.vertcat(*P.outputs.values())])
    got = np.asarray(f([1.5, 0.25], 4.0, 3.0)).ravel()
    np.testing.assert_allclose(got, [1.5, 1.25, 5.5, -4.5, 0.25, 4.0, 3.0])
    complete = DAEProblem(t=t, x=a, z=ca.SX(0, 1), p=k, ode=-k * a, alg=ca.SX(0, 1),
                          x_names=["a"], z_names=[], p_names=["k"], p_values=[1.0],
                          x_start=[1.0], z_start=[], outputs={"k": k, "der(a)": -k * a, "a": a})
    assert list(complete.outputs) == ["k", "der(a)", "a"]


def test_problem_still_rejects_outputs_that_use_xdot():
    t, a, k, ad = ca.SX.sym("t"), ca.SX.sym("a"), ca.SX.sym("k"), ca.SX.sym("ad")
    with pytest.raises(ValueError, match="outputs must not depend on xdot"):
        DAEProblem(t=t, x=a, z=ca.SX(0, 1), p=k, ode=-k * a, alg=ca.SX(0, 1),
                   x_names=["a"], z_names=[], p_names=["k"], p_values=[1.0], x_start=[1.0],
                   z_start=[], outputs={"y": ad}, xdot=ad, initial_equations=ad + k * a)


def test_subtree_statistics_agree_with_the_whole_model_counts():
    """The statistics of the whole model (which skip the subtree test) equal those of the
    generic path (forced by excluding a component that does not exist), and the subtrees
    of a partition add up to the whole."""
    m = acausal.compile(RLC)
    cs = m.causal
    whole = compute(cs)
    generic = compute(cs, "", ("no_such_component",))
    for key in ("states", "time_varying", "alias", "constant_variables", "parameters",
                "equations", "assignments", "linear_systems", "nonlinear_systems",
                "solvability", "state_names"):
        assert getattr(whole, key) == getattr(generic, key), key
    comps = sorted({o.component for o in cs.graph.origins})
    parts = [compute(cs, c) for c in comps if c]
    top = compute(cs, "", tuple(c for c in comps if c))
    assert sum(p.equations for p in parts) + top.equations == whole.equations
    assert sum(p.states for p in parts) + top.states == whole.states


@pytest.mark.parametrize("seed", range(8))
def test_blt_order_is_the_lexicographic_order_of_the_condensation(seed: int):
    """Random matched systems, with a subset of the equations, known variables and repeated
    incidence entries: the blocks and their order are those of networkx's condensation
    sorted lexicographically by the smallest equation of each block."""
    import networkx as nx

    from acausal.compiler.structure.blt import blt, dependency_graph
    from acausal.compiler.structure.matching import maximum_matching

    rng = random.Random(seed)
    n = rng.randint(2, 60)
    inc = [[e] + [rng.randrange(n + 3) for _ in range(rng.randint(0, 3))] for e in range(n)]
    inc = [row + row[:1] if rng.random() < 0.2 else row for row in inc]  # repeats
    unknown = [rng.random() < 0.9 for _ in range(n + 3)]
    for e in range(n):
        unknown[e] = True   # each equation keeps its own unknown
    eqs = sorted(rng.sample(range(n), rng.randint(1, n)))
    em, _ = maximum_matching(inc, n + 3, eqs=eqs, var_allowed=unknown)
    eqs = [e for e in eqs if em[e] != -1]
    blocks = blt(inc, em, eqs, unknown)
    c = nx.condensation(dependency_graph(inc, em, eqs, unknown))
    order = nx.lexicographical_topological_sort(c, key=lambda k: min(c.nodes[k]["members"]))
    assert [b.eqs for b in blocks] == [sorted(c.nodes[k]["members"]) for k in order]
    assert all(b.vars == [em[e] for e in b.eqs] for b in blocks)


@pytest.mark.parametrize("dense", [2, 8])
def test_assignment_pattern_by_row_groups_gives_the_same_problem(monkeypatch, dense: int):
    """The dependency pattern of the assignments is swept in two row groups (equations with
    many unknowns apart; forced here on a small ladder by lowering the threshold: to the
    equations with three unknowns and the ground's, or to the ground's balance of the 30
    capacitor currents alone): the colour classes, and so the generated functions, are those of CasADi's
    one-piece pattern. (The ladder's pattern is otherwise read from alias elimination's
    incidence, with no sweep: that shortcut is switched off here.)"""
    from acausal.compiler.backend import codegen

    cs = compile_structure(ladder(30))
    plain = codegen.generate_problem(cs).uid
    monkeypatch.setattr(codegen, "_DENSE_ROW", dense)
    monkeypatch.setattr(codegen, "_kept_pattern", lambda *a, **k: None)
    calls = []
    original = ca.jacobian_sparsity
    monkeypatch.setattr(ca, "jacobian_sparsity", lambda *a: calls.append(1) or original(*a))
    assert codegen.generate_problem(cs).uid == plain
    assert len(calls) == 2  # the two row groups
