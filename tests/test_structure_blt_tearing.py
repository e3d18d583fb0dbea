"""Tests of BLT sorting and tearing on hand-built structures."""

from __future__ import annotations

import time

import networkx as nx
import pytest

from acausal.compiler.structure.blt import Block, blt, dependency_graph
from acausal.compiler.structure.matching import maximum_matching
from acausal.compiler.structure.tearing import TornBlock, check_torn_block, tear


def assert_blt_valid(incidence, eq_match, eqs, unknown, blocks: list[Block]) -> None:
    """Each block uses only unknowns of earlier blocks or itself; blocks partition eqs."""
    assert sorted(e for b in blocks for e in b.eqs) == sorted(eqs)
    solved_by_block = {}
    for k, b in enumerate(blocks):
        assert b.vars == [eq_match[e] for e in b.eqs]
        for v in b.vars:
            solved_by_block[v] = k
    for k, b in enumerate(blocks):
        for e in b.eqs:
            for v in incidence[e]:
                if unknown[v] and v in solved_by_block:
                    assert solved_by_block[v] <= k, f"block {k} uses {v} of later block"


def test_blt_chain_and_loop():
    # e0: x0 ; e1: x0, x1, x2 ; e2: x1, x2 ; e3: x2, x3  -> [e0], [e1, e2], [e3]
    inc = [[0], [0, 1, 2], [1, 2], [2, 3]]
    em, _ = maximum_matching(inc, 4)
    blocks = blt(inc, em, range(4), [True] * 4)
    assert [b.eqs for b in blocks] == [[0], [1, 2], [3]]
    assert_blt_valid(inc, em, range(4), [True] * 4, blocks)


def test_blt_reverse_dependency_order():
    # e0 needs the unknown of e1: e1 must come first although it has the larger index.
    inc = [[0, 1], [1]]
    em = [0, 1]
    assert [b.eqs for b in blt(inc, em, [0, 1], [True, True])] == [[1], [0]]


def test_blt_known_variables_create_no_dependency():
    # x1 is a state (known): e0 and e1 are independent, sorted by index.
    inc = [[0, 1], [1, 2]]
    em = [0, 2]
    blocks = blt(inc, em, [0, 1], [True, False, True])
    assert [b.eqs for b in blocks] == [[0], [1]]
    # with x1 unknown but matched nowhere it is an input as well
    assert [b.eqs for b in blt(inc, em, [0, 1], [True, True, True])] == [[0], [1]]


def test_blt_independent_blocks_in_index_order():
    inc = [[2], [1], [0]]
    em = [2, 1, 0]
    assert [b.eqs for b in blt(inc, em, [2, 0, 1], [True] * 3)] == [[0], [1], [2]]


def test_blt_matches_networkx_condensation_and_is_deterministic():
    inc = [[0, 5], [0, 1], [1, 2], [2, 0], [3, 4], [4, 3, 2], [5, 3, 6]]
    em, _ = maximum_matching(inc, 7)
    assert -1 not in em
    eqs = list(range(7))
    blocks = blt(inc, em, eqs, [True] * 7)
    assert blocks == blt(inc, em, eqs, [True] * 7)
    assert len(blocks) < 7  # there are loops
    g = dependency_graph(inc, em, eqs, [True] * 7)
    expected = {frozenset(c) for c in nx.strongly_connected_components(g)}
    assert {frozenset(b.eqs) for b in blocks} == expected
    assert_blt_valid(inc, em, eqs, [True] * 7, blocks)


def test_blt_rejects_unmatched_equation():
    with pytest.raises(ValueError, match="not matched"):
        blt([[0], [0]], [0, -1], [0, 1], [True])


def test_blt_long_chain_no_recursion():
    n = 100_000
    inc = [[i - 1, i] if i else [0] for i in range(n)]
    em = list(range(n))
    blocks = blt(inc, em, range(n), [True] * n)
    assert len(blocks) == n and blocks[0].eqs == [0] and blocks[-1].eqs == [n - 1]


# --------------------------------------------------------------------------------------------
# tearing


def ring(n: int):
    """e_i: f(x_i, x_{i+1 mod n}) = 0, explicitly solvable for x_{i+1}."""
    inc = [sorted({i, (i + 1) % n}) for i in range(n)]
    solv = [[(i + 1) % n] for i in range(n)]
    return inc, solv


def test_ring_tears_to_one():
    inc, solv = ring(6)
    tb = tear(range(6), range(6), inc, solv)
    assert tb.n_tearing == 1 and len(tb.residual_eqs) == 1
    assert len(tb.inner) == 5
    check_torn_block(tb, inc, solv)


def test_nothing_solvable_tears_everything():
    inc = [[0, 1, 2]] * 3
    solv = [[]] * 3
    tb = tear([0, 1, 2], [0, 1, 2], inc, solv)
    assert sorted(tb.tearing_vars) == [0, 1, 2] and tb.residual_eqs == [0, 1, 2]
    assert tb.inner == []
    check_torn_block(tb, inc, solv)


def test_resistive_node_loop_tears_to_one():
    # Resistor node u between sources v1, v2 (known) and ground:
    #   ia = (v1 - u)/R1, ib = (u - v2)/R2, ic = u/R3, ia = ib + ic.
    # unknowns: u=0, ia=1, ib=2, ic=3 ; known v1=4, v2=5
    inc = [[0, 1, 4], [0, 2, 5], [0, 3], [1, 2, 3]]
    solv = [[0, 1], [0, 2], [0, 3], [1, 2, 3]]
    tb = tear(range(4), [1, 2, 3, 0], inc, solv)
    assert tb.n_tearing == 1
    check_torn_block(tb, inc, solv)
    # The inner equations form a valid order using only tearing and earlier inner vars.
    known = set(tb.tearing_vars)
    for e, v in tb.inner:
        assert set(inc[e]) & {0, 1, 2, 3} <= known | {v}
        known.add(v)


def test_partially_solvable_block():
    # e0: x0 + x1 = 0 (solvable both); e1: x0*x1 = 1 (solvable neither):
    # tear one variable, solve e0 for the other, e1 is the residual.
    inc = [[0, 1], [0, 1]]
    solv = [[0, 1], []]
    tb = tear([0, 1], [0, 1], inc, solv)
    assert tb.n_tearing == 1 and tb.residual_eqs == [1] and tb.inner[0][0] == 0
    check_torn_block(tb, inc, solv)


def test_single_equation_blocks():
    tb = tear([0], [0], [[0, 7]], [[0]])
    assert tb.inner == [(0, 0)] and tb.tearing_vars == []
    tb = tear([0], [0], [[0]], [[]])
    assert tb.tearing_vars == [0] and tb.residual_eqs == [0]


def test_priority_picks_preferred_tearing_variable():
    inc, solv = ring(5)
    prio = [0.0] * 5
    prio[3] = 1.0
    tb = tear(range(5), range(5), inc, solv, priority=prio)
    assert tb.tearing_vars == [3]
    check_torn_block(tb, inc, solv)
    # default tie-break: first variable of the block
    assert tear(range(5), range(5), inc, solv).tearing_vars == [0]


def test_tearing_is_deterministic():
    inc = [[0, 1, 2], [1, 2, 3], [2, 3, 0], [3, 0, 1]]
    solv = [[1], [2, 3], [0], [0, 1]]
    a = tear(range(4), range(4), inc, solv)
    assert a == tear(range(4), range(4), inc, solv)
    check_torn_block(a, inc, solv)


def test_tear_rejects_non_square():
    with pytest.raises(ValueError, match="square"):
        tear([0, 1], [0], [[0], [0]], [[0], [0]])


def test_check_torn_block_detects_bad_order():
    inc, solv = ring(3)
    bad = TornBlock(eqs=[0, 1, 2], vars=[0, 1, 2], tearing_vars=[0], residual_eqs=[2],
                    inner=[(1, 2), (0, 1)])
    with pytest.raises(ValueError, match="before it is computed"):
        check_torn_block(bad, inc, solv)


def test_large_ring_and_ladder_are_fast():
    n = 5000
    inc, solv = ring(n)
    t0 = time.perf_counter()
    tb = tear(range(n), range(n), inc, solv)
    assert tb.n_tearing == 1
    # a ladder of coupled rings: each "rung" equation links two rings
    inc2 = [sorted({i, (i + 1) % n, (i + n // 2) % n}) for i in range(n)]
    solv2 = [[(i + 1) % n] for i in range(n)]
    tb2 = tear(range(n), range(n), inc2, solv2)
    assert time.perf_counter() - t0 < 2.0
    check_torn_block(tb, inc, solv)
    check_torn_block(tb2, inc2, solv2)
    assert tb2.n_tearing < n // 4
