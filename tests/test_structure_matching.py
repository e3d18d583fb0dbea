"""Tests of the structure vocabulary and of bipartite matching / Dulmage–Mendelsohn."""

from __future__ import annotations

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acausal.compiler.structure.bipartite import Structure
from acausal.compiler.structure.matching import (
    UNMATCHED,
    augment,
    dulmage_mendelsohn,
    maximum_matching,
    structural_rank,
)


def matching_size(eq_match: list[int]) -> int:
    return sum(1 for v in eq_match if v != UNMATCHED)


def assert_valid_matching(incidence, eq_match, var_match, var_allowed=None, eqs=None):
    selected = set(range(len(incidence)) if eqs is None else eqs)
    for e, v in enumerate(eq_match):
        if v == UNMATCHED:
            continue
        assert e in selected
        assert v in incidence[e], f"eq {e} matched to {v} which it does not contain"
        assert var_match[v] == e
        if var_allowed is not None:
            assert var_allowed[v]
    for v, e in enumerate(var_match):
        if e != UNMATCHED:
            assert eq_match[e] == v


def nx_matching_size(incidence, n_vars, var_allowed=None, eqs=None):
    g = nx.Graph()
    eq_list = range(len(incidence)) if eqs is None else eqs
    top = [("e", i) for i in eq_list]
    g.add_nodes_from(top)
    g.add_nodes_from(("v", j) for j in range(n_vars))
    for i in eq_list:
        for v in incidence[i]:
            if var_allowed is None or var_allowed[v]:
                g.add_edge(("e", i), ("v", v))
    m = nx.bipartite.hopcroft_karp_matching(g, top_nodes=top)
    return len(m) // 2


# --------------------------------------------------------------------------------------------
# Structure


def test_structure_building_and_derivatives():
    s = Structure.empty()
    x = s.add_variable("x")
    y = s.add_variable("y")
    dx = s.diff_var(x)
    assert s.diff_var(x) == dx  # not created twice
    ddx = s.diff_var(dx)
    assert ddx == 3 and s.var_to_diff[dx] == ddx
    e0 = s.add_equation("ode", [dx, y, x, dx], [dx])
    e1 = s.add_equation("alg", [y, x], [y])
    assert s.n_vars == 4 and s.n_eqs == 2
    assert s.var_names == ["x", "y", "der(x)", "der(der(x))"]
    assert s.incidence[e0] == [x, y, dx]  # sorted, de-duplicated
    assert s.var_incidence() == [[e0, e1], [e0, e1], [e0], []]
    assert s.diff_to_var() == [-1, -1, x, dx]
    assert s.roots() == [x, y, x, x]
    assert s.highest_vars() == [False, True, False, True]
    s.validate()
    c = s.copy()
    c.incidence[0].append(3)
    c.add_variable("z")
    assert s.incidence[0] == [x, y, dx] and s.n_vars == 4


def test_structure_validate_rejects_bad_input():
    with pytest.raises(ValueError, match="solvable"):
        Structure.from_lists([[0]], 1, solvable=[[1]])
    with pytest.raises(ValueError, match="out of range"):
        Structure.from_lists([[3]], 1)
    with pytest.raises(ValueError, match="cycle"):
        Structure.from_lists([[0, 1]], 2, var_to_diff=[1, 0])


def test_to_networkx():
    s = Structure.from_lists([[0, 1], [1]], 2, solvable=[[0], [1]])
    g = s.to_networkx()
    assert nx.is_bipartite(g)
    assert g.nodes[("e", 0)]["bipartite"] == 0 and g.nodes[("v", 1)]["bipartite"] == 1
    assert g.edges[("e", 0), ("v", 0)]["solvable"] is True
    assert g.edges[("e", 0), ("v", 1)]["solvable"] is False
    assert g.number_of_edges() == 3


# --------------------------------------------------------------------------------------------
# maximum matching


def test_matching_needs_augmenting_path():
    # Greedy gives e0->v0 and leaves e1 unmatched; the augmenting path fixes it.
    inc = [[0, 1], [0]]
    eq_match, var_match = maximum_matching(inc, 2)
    assert eq_match == [1, 0] and var_match == [1, 0]


def test_matching_known_graph_deficient():
    # Three equations over two variables: size 2, one equation left.
    inc = [[0], [0, 1], [1]]
    eq_match, var_match = maximum_matching(inc, 2)
    assert matching_size(eq_match) == 2
    assert_valid_matching(inc, eq_match, var_match)


def test_matching_long_augmenting_chain():
    # Greedy matches e_i -> v_i, leaving the last equation with a path of length n.
    n = 50
    inc = [[i, i + 1] for i in range(n)] + [[0]]
    eq_match, var_match = maximum_matching(inc, n + 1)
    assert matching_size(eq_match) == n + 1
    assert_valid_matching(inc, eq_match, var_match)


def test_matching_respects_filters():
    inc = [[0, 1], [1, 2], [2]]
    eq_match, var_match = maximum_matching(inc, 3, var_allowed=[True, False, True])
    assert_valid_matching(inc, eq_match, var_match, [True, False, True])
    assert matching_size(eq_match) == 2 and var_match[1] == UNMATCHED
    eq_match, var_match = maximum_matching(inc, 3, eqs=[1, 2])
    assert eq_match[0] == UNMATCHED and matching_size(eq_match) == 2


def test_matching_is_deterministic():
    inc = [[0, 1, 2], [0, 1], [1, 2], [0, 2]]
    assert maximum_matching(inc, 3) == maximum_matching(inc, 3)


def test_no_recursion_error_on_200k_chain():
    n = 200_000
    # e0: v0 ; e_i: v_{i-1}, v_i  -> reversed order forces one long augmenting path for the
    # equation processed last by the greedy phase.
    inc = [[i - 1, i] if i else [0] for i in range(n)]
    inc = inc[1:] + inc[:1]  # e_{n-1} = [0] comes last; greedy matches the chain to v_{i-1}
    eq_match, var_match = maximum_matching(inc, n)
    assert matching_size(eq_match) == n
    # augment() on the same chain from scratch.
    em = [UNMATCHED] * n
    vm = [UNMATCHED] * n
    for e in range(n - 1):
        em[e], vm[e] = e, e  # e_i (=[i, i+1]) matched to v_i
    assert augment(inc, n - 1, em, vm)
    assert matching_size(em) == n
    assert_valid_matching(inc, em, vm)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_matching_size_equals_hopcroft_karp(data):
    n_eqs = data.draw(st.integers(0, 25))
    n_vars = data.draw(st.integers(1, 25))
    inc = [sorted(data.draw(st.sets(st.integers(0, n_vars - 1), max_size=4)))
           for _ in range(n_eqs)]
    allowed = data.draw(st.lists(st.booleans(), min_size=n_vars, max_size=n_vars))
    eq_match, var_match = maximum_matching(inc, n_vars, var_allowed=allowed)
    assert_valid_matching(inc, eq_match, var_match, allowed)
    assert matching_size(eq_match) == nx_matching_size(inc, n_vars, allowed)


def test_augment_colors_the_singular_set():
    # e0 and e1 both only contain v0: augmenting from e1 fails and colors {e0, e1}, {v0}.
    inc = [[0], [0], [1]]
    em, vm = maximum_matching(inc, 2, eqs=[0, 2])
    ce: set[int] = set()
    cv: set[int] = set()
    assert not augment(inc, 1, em, vm, None, ce, cv)
    assert ce == {0, 1} and cv == {0}
    assert em == [0, UNMATCHED, 1]  # unchanged on failure


def test_structural_rank():
    assert structural_rank([[0, 1], [0, 1], [0, 1]], 2) == 2
    assert structural_rank([], 3) == 0


# --------------------------------------------------------------------------------------------
# Dulmage–Mendelsohn


def dm_of(inc, n_vars):
    em, vm = maximum_matching(inc, n_vars)
    return dulmage_mendelsohn(inc, n_vars, em, vm)


def test_dm_one_equation_too_many():
    # e0(x, y), e1(x), e2(x): e1, e2 compete for x; e0 is fine with y.
    dm = dm_of([[0, 1], [0], [0]], 2)
    assert dm.overdetermined_eqs == [1, 2]
    assert dm.overdetermined_vars == [0]
    assert dm.underdetermined_vars == [] and len(dm.unmatched_eqs) == 1
    assert not dm.is_regular


def test_dm_two_equations_for_the_same_variable():
    # x determined twice (e0, e1), y by nothing: both parts appear.
    dm = dm_of([[0], [0], [1, 2]], 3)
    assert dm.overdetermined_eqs == [0, 1] and dm.overdetermined_vars == [0]
    assert dm.underdetermined_vars == [1, 2] and dm.underdetermined_eqs == [2]


def test_dm_one_equation_too_few():
    # e0(x, y), e1(y, z): three variables, two equations: all three are under-determined.
    dm = dm_of([[0, 1], [1, 2]], 3)
    assert dm.overdetermined_eqs == []
    assert dm.underdetermined_vars == [0, 1, 2]
    assert dm.underdetermined_eqs == [0, 1]
    assert len(dm.unmatched_vars) == 1


def test_dm_variable_in_no_equation():
    dm = dm_of([[0], [1]], 3)
    assert dm.unmatched_vars == [2]
    assert dm.underdetermined_vars == [2] and dm.underdetermined_eqs == []
    assert dm.overdetermined_eqs == []


def test_dm_regular_system():
    dm = dm_of([[0, 1], [1]], 2)
    assert dm.is_regular
    assert dm.overdetermined_eqs == dm.underdetermined_vars == []


def test_dm_independent_of_matching():
    # Two different maximum matchings give the same parts.
    inc = [[0, 1], [0, 1], [0, 1], [2, 3]]
    em1, vm1 = maximum_matching(inc, 4)
    dm1 = dulmage_mendelsohn(inc, 4, em1, vm1)
    em2 = [1, UNMATCHED, 0, 3]
    vm2 = [2, 0, UNMATCHED, 3]
    dm2 = dulmage_mendelsohn(inc, 4, em2, vm2)
    assert dm1.overdetermined_eqs == dm2.overdetermined_eqs == [0, 1, 2]
    assert dm1.underdetermined_vars == dm2.underdetermined_vars == [2, 3]
