"""The back end's faster paths (issue 16) against independent references.

- The dependency pattern of the assignment equations read from alias elimination's
  incidence equals CasADi's own sparsity sweep of the same residuals in the same symbols
  (and is not used where it cannot hold: variables added by index reduction).
- The assignment column solves its equations: substituted into the residuals it gives
  zero, numerically, at random values of the other unknowns and parameters.
- The declared start values, units and bounds read in one pass equal those of the
  definition (a dict of the variables by name, flat ones first) written out here.
- Free symbols left in the generated equations are still named as the compiler bug they
  are, now that the problem's own function is the check.
- The maximum matching with variables excluded (matched to a stand-in equation, not
  filtered out of the rows) is a valid maximum matching: its size is SciPy's, every pair
  is an edge between a selected equation and an allowed variable.
"""

from __future__ import annotations

import random
import types

import casadi as ca
import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

from acausal.compiler.backend import codegen
from acausal.compiler.frontend.flat import FlatVariable
from acausal.compiler.pipeline import compile_structure
from acausal.compiler.structure.bipartite import UNMATCHED
from acausal.compiler.structure.matching import maximum_matching
from acausal.compiler.symbolic.linear import stack
from acausal.errors import ModelDefinitionError
from acausal.library.demos import RLC, MassSpringDamper, Pendulum
from benchmarks.structural_scaling import ladder


def _linear_assignments(cs) -> tuple[list[int], list[int]]:
    """Equations and variables of the plan's affine assignments (those codegen colours)."""
    g = cs.graph
    pairs = []
    for step in cs.steps:
        pairs += [(step.eqs[0], step.vars[0])] if step.kind == "assign" else list(step.torn.inner)
    pairs = [(e, v) for e, v in pairs if g.kinds.get((e, v)) in codegen._LINEAR]
    return [e for e, _ in pairs], [v for _, v in pairs]


@pytest.mark.parametrize("model", [ladder(4), ladder(40), RLC, MassSpringDamper])
def test_kept_pattern_is_casadis_sweep(model):
    """Row i, column j where residual ``eqs[i]`` depends on the symbol of ``vs[j]``: the
    same entries as ``casadi.jacobian_sparsity`` of the residuals in those symbols."""
    cs = compile_structure(model)
    g = cs.graph
    eqs, vs = _linear_assignments(cs)
    assert eqs
    got = codegen._kept_pattern(g, eqs, vs)
    assert got is not None  # no index reduction: the alias incidence holds
    res = ca.vertcat(*[g.residuals[e] for e in eqs])
    var = ca.vertcat(*[g.symbols[v] for v in vs])
    rows, cols = ca.jacobian_sparsity(res, var).get_triplet()
    assert sorted(zip(got[0].tolist(), got[1].tolist())) == sorted(zip(rows, cols))


def test_kept_pattern_is_not_used_for_variables_index_reduction_added():
    """The pendulum's index reduction adds variables after alias elimination's unknowns:
    their dependency is not in its incidence, so the pattern is swept instead."""
    cs = compile_structure(Pendulum)
    g = cs.graph
    n = len(g.reduced.variables)
    assert len(g.symbols) > n
    eqs = [e for e in range(len(g.reduced.equations))
           if g.residuals[e] is g.reduced.equations[e].residual][:2]
    assert codegen._kept_pattern(g, eqs, [0, len(g.symbols) - 1]) is None
    # a stand-in graph without alias elimination has no incidence to read
    assert codegen._kept_pattern(types.SimpleNamespace(reduced=None), [0], [0]) is None


@pytest.mark.parametrize("model", [ladder(30), RLC, MassSpringDamper, Pendulum])
def test_assignment_column_solves_its_equations(model):
    """Every assigned variable replaced by its entry of the column (the other unknowns and
    the parameters at random values), each equation's residual vanishes."""
    cs = compile_structure(model)
    g = cs.graph
    pairs = [(s.eqs[0], s.vars[0]) for s in cs.steps if s.kind == "assign"]
    col = codegen.assignment_column(g, pairs)
    assigned = ca.vertcat(*[g.symbols[v] for _, v in pairs])
    res = ca.vertcat(*[g.residuals[e] for e, _ in pairs])
    # each residual with its own variable replaced (the others stay symbols): zero
    solved = ca.vertcat(*[ca.substitute(res[k], assigned[k], col[k]) for k in range(len(pairs))])
    free = ca.symvar(ca.vertcat(solved, col))
    f = ca.Function("f", [ca.vertcat(*free)], [solved])
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = rng.uniform(0.5, 2.0, len(free))
        assert np.max(np.abs(np.asarray(f(x)).ravel())) < 1e-9


def _declared_reference(flat_vars, graph_vars):
    """The definition: every variable by name (a flat one of a name given twice: the last),
    the graph's ones not in the flat system after them, and what each declares."""
    all_vars = {v.name: v for v in flat_vars}
    for v in graph_vars:
        all_vars.setdefault(v.name, v)
    fixed, guesses, units, bounds = {}, {}, {}, {}
    for name, var in all_vars.items():
        if var.unit:
            units[name] = var.unit
        if var.min is not None or var.max is not None:
            bounds[name] = (-np.inf if var.min is None else var.min,
                            np.inf if var.max is None else var.max)
        if var.start is not None and var.start_given:
            (fixed if var.fixed else guesses)[name] = float(var.start)
    return fixed, guesses, units, bounds


@pytest.mark.parametrize("seed", range(6))
def test_declared_values_are_those_of_the_variables_by_name(seed: int):
    rng = random.Random(seed)

    def var(name: str) -> FlatVariable:
        return FlatVariable(name, ca.SX.sym(name), "variable", "",
                            start=rng.choice([None, 0.0, 1.5]), fixed=rng.random() < 0.5,
                            unit=rng.choice(["", "V", "A"]),
                            min=rng.choice([None, -1.0]), max=rng.choice([None, 2.0]),
                            start_given=rng.random() < 0.7)

    names = [f"v{k}" for k in range(12)]
    flat_vars = [var(rng.choice(names) if seed % 2 else n) for n in names]  # odd: repeats
    graph_vars = [rng.choice(flat_vars) for _ in range(4)] + [var(f"der(w{k})") for k in range(3)]
    graph_vars.append(var("der(w0)"))   # a name given twice among the graph's own
    got = codegen._declared(flat_vars, graph_vars)
    want = _declared_reference(flat_vars, graph_vars)
    for a, b in zip(got, want):
        assert list(a.items()) == list(b.items())   # the same entries, in the same order


def test_free_symbols_in_the_generated_equations_are_named(monkeypatch):
    """A symbol left in the right-hand sides (a compiler bug) raises the internal error
    naming it, not the problem's generic message."""
    cs = compile_structure(RLC)
    stray = ca.SX.sym("stray_symbol")
    original = codegen.substitute_forward

    def leaky(syms, defs, exprs):
        out = original(syms, defs, exprs)
        out[0] = out[0] + stray
        return out

    monkeypatch.setattr(codegen, "substitute_forward", leaky)
    with pytest.raises(ModelDefinitionError, match="stray_symbol"):
        codegen.generate_problem(cs)


def _check_matching(inc, n_vars, eqs, allowed, em, vm):
    """Consistent pairs, on edges of selected equations and allowed variables."""
    sel = set(range(len(inc))) if eqs is None else set(eqs)
    for e, v in enumerate(em):
        if v == UNMATCHED:
            continue
        assert e in sel and v in inc[e] and vm[v] == e
        assert allowed is None or allowed[v]
    assert sum(1 for v in vm if v != UNMATCHED) == sum(1 for v in em if v != UNMATCHED)


@pytest.mark.parametrize("seed", range(40))
def test_matching_with_excluded_variables_is_maximum(seed: int):
    rng = random.Random(seed)
    m, n = rng.randint(1, 25), rng.randint(1, 25)
    inc = [rng.sample(range(n), rng.randint(0, min(n, 4))) for _ in range(m)]
    eqs = None if seed % 3 == 0 else sorted(rng.sample(range(m), rng.randint(0, m)))
    allowed = [rng.random() < 0.7 for _ in range(n)]
    em, vm = maximum_matching(inc, n, eqs=eqs, var_allowed=allowed)
    _check_matching(inc, n, eqs, allowed, em, vm)
    sel = range(m) if eqs is None else eqs
    rows = [e for e in sel for v in inc[e] if allowed[v]]
    cols = [v for e in sel for v in inc[e] if allowed[v]]
    size = 0
    if rows:
        graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(m, n))
        size = int(np.sum(maximum_bipartite_matching(graph, perm_type="column") >= 0))
    assert sum(1 for v in em if v != UNMATCHED) == size
    # a warm start on the same selection, excluded variables included, is kept valid
    half = [v if (v != UNMATCHED and rng.random() < 0.5) else UNMATCHED for v in em]
    vm0 = [UNMATCHED] * n
    for e, v in enumerate(half):
        if v != UNMATCHED:
            vm0[v] = e
    em2, vm2 = maximum_matching(inc, n, eqs=eqs, var_allowed=allowed, initial=(half, vm0))
    _check_matching(inc, n, eqs, allowed, em2, vm2)
    assert sum(1 for v in em2 if v != UNMATCHED) == size


def _peel_reference(linear: dict[int, list[int]], cat: list[int]) -> list[int]:
    """The peeling by its definition, with a set of rows per variable."""
    from acausal.compiler.structure.linear_reduce import STATE

    col: dict[int, set[int]] = {}
    for e, row in linear.items():
        for v in row:
            if cat[v] != STATE:
                col.setdefault(v, set()).add(e)
    alive = set(linear)
    stack = sorted(v for v, rows in col.items() if len(rows) == 1)
    while stack:
        v = stack.pop()
        if len(col[v]) != 1:
            continue
        e = col[v].pop()
        alive.discard(e)
        for u in linear[e]:
            if u != v and cat[u] != STATE:
                col[u].discard(e)
                if len(col[u]) == 1:
                    stack.append(u)
    return sorted(alive)


@pytest.mark.parametrize("seed", range(30))
def test_peel_drops_the_rows_of_the_definition(seed: int):
    from acausal.compiler.structure.linear_reduce import _peel

    rng = random.Random(seed)
    n = rng.randint(1, 30)
    cat = [rng.choice([0, 1, 2]) for _ in range(n)]
    eqs = rng.sample(range(3 * n), rng.randint(0, 2 * n))
    linear = {e: rng.sample(range(n), rng.randint(1, min(n, 5))) for e in eqs}
    assert _peel(linear, cat) == _peel_reference(linear, cat)


def test_stack_is_casadis_vertcat():
    """The column written by slices of its nonzeros holds the very entries of ``vertcat``
    (the same nodes, compared at depth 0), with the same pattern; a part that is not a
    dense column (a structural zero) is left to CasADi. (``take``, which reads dense
    columns by their nonzeros, is tested in test_structural_front_speed.py.)"""
    a, b = ca.SX.sym("a", 4), ca.SX.sym("b", 3)
    parts = [a * 2 + b[0], ca.SX(0, 1), ca.sin(b), a[1:3]]
    got, want = stack(parts), ca.vertcat(*parts)
    assert got.sparsity() == want.sparsity() and ca.is_equal(got, want, 0)
    sparse = [a, ca.SX(1, 1), b]   # a structurally zero entry
    got = stack(sparse)
    assert got.sparsity() == ca.vertcat(*sparse).sparsity()
    assert stack([]).shape == (0, 1)
    assert ca.is_equal(stack([b]), b, 0)
