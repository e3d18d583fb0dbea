"""Tearing of algebraic loops: few iteration variables, everything else solved explicitly.

Heuristic
---------
A greedy causalization in the spirit of Carpanzano (2000, algorithm A1) with Cellier's
"most occurrences" rule as the last resort, extended with a look-ahead score.  All variables
of the block start *open*; the loop repeats, in this order of preference:

1. **Forced tear.**  A variable that no equation of the block can be solved for explicitly
   can never be computed by assignment, so it is torn first (this costs nothing extra: it
   would have to be torn anyway, and knowing it early enables more assignments).
2. **Assignment.**  An open equation with exactly one open variable, solvable for it, solves
   it explicitly ("inner" equation).  Equations are taken first-come-first-served, seeded in
   equation index order, so the result is deterministic.
3. **Heuristic tear.**  Otherwise one open variable is torn, the one with the largest key
   ``(enables, priority, occurrences, -index)``:

   * ``enables``: number of open equations with exactly two open variables in which this
     variable occurs and the *other* one is solvable, i.e. how many assignments tearing it
     makes possible immediately (Carpanzano: tear in the equations with the fewest unknowns);
   * ``priority``: the caller's preference (e.g. a variable with a good start value);
   * ``occurrences``: number of block equations containing it (Cellier's rule);
   * remaining ties: the variable listed first in ``vars``.

An equation whose open variables all get torn or assigned without it being used becomes a
*residual* equation.  Because the block is square, ``len(tearing_vars) == len(residual_eqs)``
always.  Each step is ``O(log n)`` amortized per incidence (lazy max-heap), so blocks of
thousands of equations tear in milliseconds.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

from acausal.compiler.gc_pause import gc_paused

__all__ = ["TornBlock", "tear", "check_torn_block"]


@dataclass
class TornBlock:
    """Result of tearing one algebraic loop.

    Attributes
    ----------
    eqs, vars : list[int]
        The block (global indices), as given.
    tearing_vars : list[int]
        Iteration variables, in the order they were chosen.
    residual_eqs : list[int]
        Equations left as residuals ``0 = r(tearing_vars)``, ascending.
    inner : list[tuple[int, int]]
        ``(eq, var)`` pairs solved explicitly, in evaluation order: equation ``eq`` solved for
        ``var`` only needs tearing variables, earlier inner variables and known quantities.
    """

    eqs: list[int]
    vars: list[int]
    tearing_vars: list[int] = field(default_factory=list)
    residual_eqs: list[int] = field(default_factory=list)
    inner: list[tuple[int, int]] = field(default_factory=list)

    @property
    def n_tearing(self) -> int:
        """Number of iteration variables (size of the torn nonlinear system)."""
        return len(self.tearing_vars)


@gc_paused
def tear(
    eqs: Sequence[int],
    vars: Sequence[int],
    incidence: Sequence[Sequence[int]],
    solvable: Sequence[Sequence[int]],
    *,
    priority: Sequence[float] | None = None,
) -> TornBlock:
    """Tear one algebraic loop (see the module docstring for the heuristic and tie-breaks).

    Parameters
    ----------
    eqs, vars : sequence of int
        The block's equations and unknowns (same length).  Variables of an equation outside
        ``vars`` are known and ignored.
    incidence, solvable : sequence of sequences of int
        Global equation -> variables, and the subset each equation is explicitly solvable for.
    priority : sequence of float, optional
        ``priority[v]`` (global index) higher = preferred tearing variable; default 0.

    Returns
    -------
    TornBlock

    Raises
    ------
    ValueError
        If ``eqs`` and ``vars`` differ in length or contain duplicates.
    """
    eq_list = list(eqs)
    var_list = list(vars)
    n = len(eq_list)
    if len(var_list) != n:
        raise ValueError(f"tear needs a square block, got {n} equations and {len(var_list)} vars")
    local = {v: k for k, v in enumerate(var_list)}
    if len(local) != n or len(set(eq_list)) != n:
        raise ValueError("duplicate equations or variables in the block")

    # Local adjacency (only block variables), plus solvability flags aligned with it.
    e_vars: list[list[int]] = []
    e_solv: list[list[bool]] = []
    v_eqs: list[list[int]] = [[] for _ in range(n)]
    for i, e in enumerate(eq_list):
        srow = set(solvable[e])
        row: list[int] = []
        srow_flags: list[bool] = []
        for v in incidence[e]:
            k = local.get(v)
            if k is not None:
                row.append(k)
                srow_flags.append(v in srow)
                v_eqs[k].append(i)
        e_vars.append(row)
        e_solv.append(srow_flags)

    prio = [0.0] * n if priority is None else [float(priority[v]) for v in var_list]

    # An equation stays open until all its block variables are known, so the number of
    # (open) equations containing an open variable never changes: both counts are static.
    occ = [len(r) for r in v_eqs]
    solv_count = [0] * n
    for i in range(n):
        for k, s in zip(e_vars[i], e_solv[i]):
            if s:
                solv_count[k] += 1

    open_count = [len(r) for r in e_vars]      # open variables per equation
    eq_open = [True] * n
    var_open = [True] * n
    enables = [0] * n
    credited: list[tuple[int, ...]] = [()] * n  # equations with 2 open vars: whom they credit
    # Lazy max-heap of tearing candidates, built on first use (many blocks never need it);
    # stale entries are skipped when popped.
    heap: list[tuple[int, float, int, int]] = []
    heap_built = False

    def push(k: int) -> None:
        if heap_built:
            heapq.heappush(heap, (-enables[k], -prio[k], -occ[k], k))

    def open_vars(i: int) -> list[tuple[int, bool]]:
        return [(k, s) for k, s in zip(e_vars[i], e_solv[i]) if var_open[k]]

    def credit_pair(i: int) -> None:
        # Equation i has exactly two open variables a, b: tearing a lets i be solved for b
        # if i is solvable for b, and vice versa.
        (a, sa), (b, sb) = open_vars(i)
        credit = (a,) * sb + (b,) * sa
        credited[i] = credit
        for k in credit:
            enables[k] += 1
            push(k)

    def uncredit(i: int) -> None:
        for k in credited[i]:
            enables[k] -= 1
            if var_open[k]:
                push(k)
        credited[i] = ()

    ready: deque[int] = deque()   # equations with one open variable, solvable for it
    residual: list[int] = []
    tearing: list[int] = []
    inner: list[tuple[int, int]] = []

    def close_var(k: int) -> None:
        var_open[k] = False
        for i in v_eqs[k]:
            if not eq_open[i]:
                continue
            c = open_count[i] - 1
            open_count[i] = c
            if c == 2:
                credit_pair(i)
            elif c == 1:
                if credited[i]:
                    uncredit(i)
                ((_, s2),) = open_vars(i)
                if s2:
                    ready.append(i)
            elif c == 0:
                eq_open[i] = False   # all its variables known without using it
                residual.append(i)

    for i in range(n):
        c = open_count[i]
        if c == 2:
            credit_pair(i)
        elif c == 1 and e_solv[i][0]:
            ready.append(i)
        elif c == 0:
            eq_open[i] = False
            residual.append(i)
    # Forced tears: no equation of the block can be solved for these variables.
    forced = deque(k for k in range(n) if solv_count[k] == 0)

    n_open = n
    while n_open:
        if forced:
            k = forced.popleft()
            tearing.append(k)
        elif ready:
            i = ready.popleft()
            if not eq_open[i]:
                continue  # its last variable was determined elsewhere: it became a residual
            ((k, _),) = open_vars(i)
            eq_open[i] = False
            inner.append((i, k))
        else:
            if not heap_built:
                heap = [(-enables[k], -prio[k], -occ[k], k) for k in range(n) if var_open[k]]
                heapq.heapify(heap)
                heap_built = True
            while True:
                ne, _, _, k = heapq.heappop(heap)
                if var_open[k] and -ne == enables[k]:
                    break
            tearing.append(k)
        close_var(k)
        n_open -= 1

    return TornBlock(
        eqs=eq_list,
        vars=var_list,
        tearing_vars=[var_list[k] for k in tearing],
        residual_eqs=sorted(eq_list[i] for i in residual),
        inner=[(eq_list[i], var_list[k]) for i, k in inner],
    )


def check_torn_block(
    block: TornBlock, incidence: Sequence[Sequence[int]], solvable: Sequence[Sequence[int]]
) -> None:
    """Raise ``ValueError`` unless ``block`` is a valid torn form of its equations and vars.

    Valid means: tearing variables and inner variables partition ``vars``; residual and inner
    equations partition ``eqs``; each inner equation is solvable for its variable and uses,
    among the block's variables, only tearing variables, earlier inner variables and its own.
    Used by the tests and handy when debugging generated code.
    """
    block_vars = set(block.vars)
    inner_eqs = [e for e, _ in block.inner]
    inner_vars = [v for _, v in block.inner]
    if len(block.tearing_vars) != len(block.residual_eqs):
        raise ValueError("number of tearing variables differs from number of residuals")
    if sorted(block.tearing_vars + inner_vars) != sorted(block.vars):
        raise ValueError("tearing and inner variables do not partition the block variables")
    if sorted(block.residual_eqs + inner_eqs) != sorted(block.eqs):
        raise ValueError("residual and inner equations do not partition the block equations")
    known = set(block.tearing_vars)
    for e, v in block.inner:
        if v not in solvable[e]:
            raise ValueError(f"inner equation {e} is not solvable for variable {v}")
        for w in incidence[e]:
            if w in block_vars and w != v and w not in known:
                raise ValueError(f"inner equation {e} uses variable {w} before it is computed")
        known.add(v)
