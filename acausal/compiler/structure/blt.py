"""Block-lower-triangular (BLT) sorting of a matched square system.

With every equation matched to the unknown it determines, "equation i uses the unknown of
equation j" is a dependency j -> i.  The strongly connected components of that graph are the
algebraic loops (blocks); a topological order of the components is an evaluation order in
which each block only needs unknowns of earlier blocks or of itself.

The graph work is done on index arrays (numpy) with scipy's strongly connected components
for :func:`blt` (plain lists and an iterative Tarjan SCC for :func:`strong_components`) and
a heap-based Kahn sort: this gives exactly the blocks and order of ``nx.condensation`` +
``nx.lexicographical_topological_sort`` (the tests cross-check against networkx) but many
times faster, which matters at 10^5 equations.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from acausal.compiler.gc_pause import gc_paused
from acausal.compiler.structure.bipartite import UNMATCHED

if TYPE_CHECKING:  # networkx only for inspection: imported when first asked for (0.2 s)
    import networkx as nx

__all__ = ["Block", "blt", "dependency_graph", "strong_components"]


@dataclass
class Block:
    """One strongly connected component of the sorted system.

    Attributes
    ----------
    eqs : list[int]
        Equations of the block, ascending.
    vars : list[int]
        ``vars[i]`` is the unknown matched to ``eqs[i]``.
    """

    eqs: list[int]
    vars: list[int]

    def __len__(self) -> int:
        return len(self.eqs)


def dependency_graph(
    incidence: Sequence[Sequence[int]],
    eq_match: Sequence[int],
    eqs: Sequence[int],
    unknown: Sequence[bool],
) -> nx.DiGraph:
    """Return the equation dependency digraph: edge ``j -> i`` when ``i`` uses ``j``'s unknown.

    For inspection and cross-checks (``nx.condensation`` of it gives the same blocks as
    :func:`blt`).  Unknowns matched to no equation of ``eqs`` are treated as inputs.
    """
    import networkx as nx

    eq_list = sorted(set(eqs))
    deps = _dependencies(incidence, eq_match, eq_list, unknown)
    g = nx.DiGraph()
    g.add_nodes_from(eq_list)
    g.add_edges_from((eq_list[j], eq_list[i]) for i, row in enumerate(deps) for j in row)
    return g


def _dependencies(
    incidence: Sequence[Sequence[int]],
    eq_match: Sequence[int],
    eq_list: list[int],
    unknown: Sequence[bool],
) -> list[list[int]]:
    """deps[i] = local indices of the equations whose unknowns equation eq_list[i] uses."""
    solver_of: dict[int, int] = {}
    for i, e in enumerate(eq_list):
        v = eq_match[e]
        if v == UNMATCHED:
            raise ValueError(f"equation {e} is not matched; BLT needs a matched system")
        solver_of[v] = i
    deps: list[list[int]] = []
    get = solver_of.get
    for e in eq_list:
        own = eq_match[e]
        row = []
        for v in incidence[e]:
            if v != own and unknown[v]:
                j = get(v)
                if j is not None:
                    row.append(j)
        deps.append(row)
    return deps


def _tarjan(adj: list[list[int]]) -> tuple[list[int], int]:
    """Iterative Tarjan SCC: component id of every vertex (no recursion, linear time)."""
    n = len(adj)
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    comp = [-1] * n
    stack: list[int] = []
    counter = 0
    n_comp = 0
    for root in range(n):
        if index[root] != -1:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        work_v = [root]
        work_p = [0]
        while work_v:
            v = work_v[-1]
            p = work_p[-1]
            row = adj[v]
            if p < len(row):
                work_p[-1] = p + 1
                w = row[p]
                if index[w] == -1:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = True
                    work_v.append(w)
                    work_p.append(0)
                elif on_stack[w] and index[w] < low[v]:
                    low[v] = index[w]
                continue
            work_v.pop()
            work_p.pop()
            if work_v:
                u = work_v[-1]
                if low[v] < low[u]:
                    low[u] = low[v]
            if low[v] == index[v]:
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp[w] = n_comp
                    if w == v:
                        break
                n_comp += 1
    return comp, n_comp


@gc_paused
def strong_components(
    incidence: Sequence[Sequence[int]],
    eq_match: Sequence[int],
    eqs: Sequence[int],
    unknown: Sequence[bool],
) -> list[Block]:
    """The blocks of :func:`blt` without sorting them (cheaper when the order is not needed).

    Blocks come in an arbitrary but deterministic order; each block's equations ascend.
    """
    eq_list = sorted(set(eqs))
    if not eq_list:
        return []
    deps = _dependencies(incidence, eq_match, eq_list, unknown)
    comp, n_comp = _tarjan(deps)
    members: list[list[int]] = [[] for _ in range(n_comp)]
    for i, c in enumerate(comp):
        members[c].append(eq_list[i])
    return [Block(eqs=m, vars=[eq_match[e] for e in m]) for m in members]


@gc_paused
def blt(
    incidence: Sequence[Sequence[int]],
    eq_match: Sequence[int],
    eqs: Sequence[int],
    unknown: Sequence[bool],
) -> list[Block]:
    """Sort a matched square system into strongly connected blocks in evaluation order.

    Parameters
    ----------
    incidence : sequence of sequences of int
        Equation -> variables.
    eq_match : sequence of int
        Equation -> matched unknown (every equation of ``eqs`` must be matched).
    eqs : sequence of int
        Equations of the system.
    unknown : sequence of bool
        ``unknown[v]`` True when ``v`` is solved for by the system; other variables (states,
        parameters, inputs) are known and create no dependency.  Unknowns matched to no
        equation of ``eqs`` are treated as known as well.

    Returns
    -------
    list[Block]
        Blocks such that each block only uses unknowns of earlier blocks or of itself.  Among
        the valid orders the one is chosen that always emits next the ready block with the
        smallest equation index (deterministic, and close to declaration order).

    Raises
    ------
    ValueError
        If an equation of ``eqs`` is unmatched.
    """
    eq_list = sorted(set(eqs))
    n = len(eq_list)
    if n == 0:
        return []
    user, used = _dependency_arrays(incidence, eq_match, eq_list, unknown)
    # the components, numbered in any order: the order of the result depends only on the
    # condensation and on the smallest equation of each block (the heap key below)
    n_comp, comp = connected_components(
        csr_matrix((np.ones(len(user), dtype=np.int32), (user, used)), shape=(n, n)),
        directed=True, connection="strong")
    by_comp = np.argsort(comp, kind="stable")  # ascending within a component
    starts = np.searchsorted(comp[by_comp], np.arange(n_comp + 1)).tolist()
    order = by_comp.tolist()
    # component k is order[starts[k]:starts[k + 1]]; its smallest equation comes first
    first = [order[a] for a in starts[:-1]]
    # Kahn's algorithm on the condensation, heap keyed by the smallest equation of a block
    # (the same order as nx.lexicographical_topological_sort on nx.condensation).
    ci, cj = comp[user], comp[used]
    cross = ci != cj
    ci, cj = ci[cross], cj[cross]   # block ci uses block cj (repeats counted in indeg too)
    indeg = np.bincount(ci, minlength=n_comp).tolist()
    by_src = np.argsort(cj, kind="stable")
    succ = ci[by_src].tolist()
    sptr = np.searchsorted(cj[by_src], np.arange(n_comp + 1)).tolist()
    heap = [(first[k], k) for k in range(n_comp) if indeg[k] == 0]
    heapq.heapify(heap)
    heappop, heappush = heapq.heappop, heapq.heappush
    out: list[Block] = []
    append = out.append
    for_all = eq_list[0] == 0 and eq_list[-1] == n - 1   # eq_list is range(n)
    while heap:
        _, k = heappop(heap)
        a, b = starts[k], starts[k + 1]
        if b - a == 1:   # most blocks: one equation (no lists built to be copied)
            e = order[a] if for_all else eq_list[order[a]]
            append(Block([e], [eq_match[e]]))
        else:
            blk = [eq_list[i] for i in order[a:b]]
            append(Block(blk, [eq_match[e] for e in blk]))
        for k2 in succ[sptr[k]:sptr[k + 1]]:
            indeg[k2] -= 1
            if indeg[k2] == 0:
                heappush(heap, (first[k2], k2))
    return out


def _dependency_arrays(
    incidence: Sequence[Sequence[int]],
    eq_match: Sequence[int],
    eq_list: list[int],
    unknown: Sequence[bool],
) -> tuple[np.ndarray, np.ndarray]:
    """The dependencies of :func:`_dependencies` as two index arrays (local equation
    indices): equation ``eq_list[user[k]]`` uses the unknown of ``eq_list[used[k]]``. Built
    with numpy from the flattened incidence rows instead of a lookup per entry."""
    n = len(eq_list)
    rows = (incidence if n == len(incidence) else list(map(incidence.__getitem__, eq_list)))
    own = np.fromiter(map(eq_match.__getitem__, eq_list), dtype=np.int64, count=n)
    if (own == UNMATCHED).any():
        e = eq_list[int(np.flatnonzero(own == UNMATCHED)[0])]
        raise ValueError(f"equation {e} is not matched; BLT needs a matched system")
    lens = np.fromiter(map(len, rows), dtype=np.int64, count=n)
    var = np.fromiter(itertools.chain.from_iterable(rows), dtype=np.int64,
                      count=int(lens.sum()))
    user = np.repeat(np.arange(n), lens)
    n_vars = max(len(unknown), int(var.max()) + 1 if var.size else 0, int(own.max()) + 1)
    solver = np.full(n_vars, -1, dtype=np.int64)
    solver[own] = np.arange(n)
    is_unknown = np.zeros(n_vars, dtype=bool)
    is_unknown[:len(unknown)] = np.asarray(unknown, dtype=bool)
    keep = (var != own[user]) & is_unknown[var] & (solver[var] >= 0)
    return user[keep], solver[var[keep]]
