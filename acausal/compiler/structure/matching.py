"""Bipartite matching between equations and variables, and the Dulmage–Mendelsohn split.

Everything here is iterative (explicit stacks and queues), because models with 10^5 equations
produce augmenting paths far longer than Python's recursion limit.  Every loop visits vertices
in index order, so the same input always gives the same matching.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from acausal.compiler.gc_pause import gc_paused
from acausal.compiler.structure.bipartite import UNMATCHED

__all__ = [
    "UNMATCHED",
    "maximum_matching",
    "augment",
    "DMDecomposition",
    "dulmage_mendelsohn",
    "structural_rank",
]


def _selected_eqs(n_eqs: int, eqs: Sequence[int] | None) -> list[int]:
    return list(range(n_eqs)) if eqs is None else sorted(set(eqs))


@gc_paused
def maximum_matching(
    incidence: Sequence[Sequence[int]],
    n_vars: int,
    *,
    eqs: Sequence[int] | None = None,
    var_allowed: Sequence[bool] | None = None,
    initial: tuple[Sequence[int], Sequence[int]] | None = None,
) -> tuple[list[int], list[int]]:
    """Maximum bipartite matching of equations to variables (Hopcroft–Karp, iterative).

    A cheap greedy matching (first free variable of each equation, in index order) is followed
    by Hopcroft–Karp phases: a breadth-first layering from all free equations and iterative
    depth-first searches for vertex-disjoint shortest augmenting paths.  This is
    ``O(E sqrt(V))`` and needs no recursion.

    Parameters
    ----------
    incidence : sequence of sequences of int
        ``incidence[eq]`` lists the variables of equation ``eq``.
    n_vars : int
        Number of variables.
    eqs : sequence of int, optional
        Equations taking part (default: all).  Others stay unmatched.
    var_allowed : sequence of bool, optional
        ``var_allowed[v]`` False excludes variable ``v`` (default: all allowed).
    initial : (eq_match, var_match), optional
        A valid (partial) matching on the same selection to start from instead of the greedy
        one; it is copied, not modified.

    Returns
    -------
    eq_match, var_match : list[int]
        ``eq_match[eq]`` is the matched variable or ``UNMATCHED``; ``var_match[v]`` the matched
        equation or ``UNMATCHED``.  Lengths are ``len(incidence)`` and ``n_vars``.

    Examples
    --------
    >>> maximum_matching([[0, 1], [0]], 2)
    ([1, 0], [1, 0])
    """
    n_eqs = len(incidence)
    if initial is None:
        eq_match = [UNMATCHED] * n_eqs
        var_match = [UNMATCHED] * n_vars
    else:
        eq_match = list(initial[0])
        var_match = list(initial[1])
    eq_list = _selected_eqs(n_eqs, eqs)
    adj: Sequence[Sequence[int]]
    if eqs is None or len(eq_list) == n_eqs:   # every equation takes part
        adj = incidence
    else:
        empty: list[int] = []
        rows: list[Sequence[int]] = [empty] * n_eqs
        for e in eq_list:
            rows[e] = incidence[e]
        adj = rows
    # The variables not allowed are not filtered out of the rows (a copy of every row):
    # they are matched to a stand-in equation ``blocked`` for the search, which no equation
    # can take them from (its layer is never the next one), and given back their own
    # matching at the end. The search sees exactly the allowed variables, in row order.
    blocked = n_eqs
    held: list[tuple[int, int]] = []
    if var_allowed is not None:
        held = [(v, var_match[v]) for v in range(n_vars) if not var_allowed[v]]
        for v, _ in held:
            var_match[v] = blocked

    # Greedy warm start: usually matches almost everything of a physical model.
    free: list[int] = []
    for e in eq_list:
        if eq_match[e] != UNMATCHED:
            continue
        for v in adj[e]:
            if var_match[v] == UNMATCHED:
                var_match[v] = e
                eq_match[e] = v
                break
        else:
            if adj[e] and (not held or any(var_allowed[v] for v in adj[e])):
                free.append(e)
    if not free:
        for v, m in held:
            var_match[v] = m
        return eq_match, var_match

    inf = n_eqs + 1
    dist = [inf] * n_eqs + [-1]   # (the stand-in's layer: never reached, never next)
    ptr = [0] * n_eqs
    while free:
        # BFS layering from the free equations, stopping at the first layer with a free var.
        touched = list(free)
        for e in free:
            dist[e] = 0
        queue = list(free)
        limit = inf
        head = 0
        while head < len(queue):
            e = queue[head]
            head += 1
            de = dist[e]
            if de >= limit:
                break
            for v in adj[e]:
                e2 = var_match[v]
                if e2 == UNMATCHED:
                    if limit == inf:
                        limit = de + 1
                elif dist[e2] == inf:
                    dist[e2] = de + 1
                    touched.append(e2)
                    queue.append(e2)
        if limit == inf:
            for e in touched:
                dist[e] = inf
            break
        for e in touched:
            ptr[e] = 0
        # Iterative DFS along the layers for each free equation.
        augmented_any = False
        for root in free:
            stack = [root]
            while stack:
                e = stack[-1]
                row = adj[e]
                de = dist[e]
                pushed = False
                found = UNMATCHED
                while ptr[e] < len(row):
                    v = row[ptr[e]]
                    ptr[e] += 1
                    e2 = var_match[v]
                    if e2 == UNMATCHED:
                        if de + 1 == limit:
                            found = v
                            break
                    elif dist[e2] == de + 1 and de + 1 < limit:
                        stack.append(e2)
                        pushed = True
                        break
                if found != UNMATCHED:
                    # Flip the path: each stacked equation takes the variable it descended by.
                    v = found
                    for k in range(len(stack) - 1, -1, -1):
                        ek = stack[k]
                        prev = eq_match[ek]
                        eq_match[ek] = v
                        var_match[v] = ek
                        v = prev
                    for ek in stack:
                        dist[ek] = inf  # vertex-disjoint paths within a phase
                    augmented_any = True
                    break
                if not pushed:
                    dist[e] = inf  # dead end for this phase
                    stack.pop()
        for e in touched:
            dist[e] = inf
        if not augmented_any:
            break
        free = [e for e in free if eq_match[e] == UNMATCHED]
    for v, m in held:
        var_match[v] = m
    return eq_match, var_match


def augment(
    incidence: Sequence[Sequence[int]],
    eq: int,
    eq_match: list[int],
    var_match: list[int],
    var_allowed: Sequence[bool] | None = None,
    colored_eqs: set[int] | None = None,
    colored_vars: set[int] | None = None,
) -> bool:
    """Search one augmenting path from the unmatched equation ``eq`` and flip it if found.

    An iterative depth-first search with look-ahead (each visited equation first checks for a
    free allowed variable, as in MC21).  Every visited equation and variable is added to
    ``colored_eqs`` / ``colored_vars``; after a failed search these are exactly the
    alternating-reachable sets Pantelides' algorithm differentiates.

    Parameters
    ----------
    incidence : sequence of sequences of int
        Equation -> variables.
    eq : int
        Start equation (if already matched, nothing is done and True returned).
    eq_match, var_match : list[int]
        Current matching, updated in place on success.
    var_allowed : sequence of bool, optional
        Variables allowed to be matched (default: all).
    colored_eqs, colored_vars : set of int, optional
        Sets receiving the visited vertices (created internally when omitted).

    Returns
    -------
    bool
        True if ``eq`` is matched afterwards.
    """
    if eq_match[eq] != UNMATCHED:
        return True
    ce = colored_eqs if colored_eqs is not None else set()
    cv = colored_vars if colored_vars is not None else set()
    ce.add(eq)
    stack_eq = [eq]
    stack_var: list[int] = []  # variable by which stack_eq[k+1] was reached from stack_eq[k]
    stack_pos = [0]
    looked = False  # whether the top equation has done its look-ahead
    while stack_eq:
        e = stack_eq[-1]
        row = incidence[e]
        if not looked:
            looked = True
            for v in row:
                if var_match[v] == UNMATCHED and (var_allowed is None or var_allowed[v]):
                    # Found: flip the alternating path.
                    cv.add(v)
                    for k in range(len(stack_eq) - 1, -1, -1):
                        ek = stack_eq[k]
                        eq_match[ek] = v
                        var_match[v] = ek
                        if k:
                            v = stack_var[k - 1]
                    return True
        pos = stack_pos[-1]
        pushed = False
        while pos < len(row):
            v = row[pos]
            pos += 1
            if v in cv or (var_allowed is not None and not var_allowed[v]):
                continue
            cv.add(v)
            e2 = var_match[v]
            if e2 == UNMATCHED or e2 in ce:
                continue  # free vars were handled by the look-ahead
            ce.add(e2)
            stack_pos[-1] = pos
            stack_eq.append(e2)
            stack_var.append(v)
            stack_pos.append(0)
            looked = False
            pushed = True
            break
        if not pushed:
            stack_eq.pop()
            stack_pos.pop()
            if stack_var:
                stack_var.pop()
    return False


def structural_rank(incidence: Sequence[Sequence[int]], n_vars: int) -> int:
    """Size of a maximum matching: the structural (generic) rank of the incidence matrix."""
    eq_match, _ = maximum_matching(incidence, n_vars)
    return sum(1 for v in eq_match if v != UNMATCHED)


@dataclass
class DMDecomposition:
    """Coarse Dulmage–Mendelsohn decomposition of an equation/variable graph.

    Attributes
    ----------
    overdetermined_eqs, overdetermined_vars : list[int]
        Equations reachable by alternating paths from an unmatched equation, and their
        variables: too many equations for these variables (one of them is redundant or
        conflicting; which one is a guess).
    underdetermined_eqs, underdetermined_vars : list[int]
        Variables reachable by alternating paths from an unmatched variable, and the equations
        on those paths: too few equations for these variables.
    unmatched_eqs, unmatched_vars : list[int]
        The unmatched vertices themselves (the roots of the two searches).
    """

    overdetermined_eqs: list[int]
    overdetermined_vars: list[int]
    underdetermined_eqs: list[int]
    underdetermined_vars: list[int]
    unmatched_eqs: list[int]
    unmatched_vars: list[int]

    @property
    def is_regular(self) -> bool:
        """True when the matching is perfect (no over- or under-determined part)."""
        return not self.unmatched_eqs and not self.unmatched_vars


@gc_paused
def dulmage_mendelsohn(
    incidence: Sequence[Sequence[int]],
    n_vars: int,
    eq_match: Sequence[int],
    var_match: Sequence[int],
    *,
    eqs: Sequence[int] | None = None,
    var_allowed: Sequence[bool] | None = None,
) -> DMDecomposition:
    """Coarse Dulmage–Mendelsohn decomposition from a maximum matching.

    The over-determined part is every equation reachable by alternating paths (eq -> var in
    it -> var's matched eq -> ...) from an unmatched equation, with the variables on the way;
    the under-determined part is every variable reachable from an unmatched variable (var ->
    eq containing it -> eq's matched var -> ...), with the equations on the way.  Both are
    independent of which maximum matching was used, which makes them good diagnostics.

    Parameters
    ----------
    incidence, n_vars
        The graph, as for :func:`maximum_matching`.
    eq_match, var_match
        A *maximum* matching on the same ``eqs`` / ``var_allowed`` selection.
    eqs, var_allowed
        The selection (defaults: all).  Allowed variables occurring in no selected equation
        count as unmatched (free) variables.

    Returns
    -------
    DMDecomposition
        All lists sorted.
    """
    eq_list = _selected_eqs(len(incidence), eqs)
    allowed = (lambda v: True) if var_allowed is None else (lambda v: bool(var_allowed[v]))

    # Over-determined part: BFS from unmatched equations.
    unmatched_eqs = [e for e in eq_list if eq_match[e] == UNMATCHED]
    od_eqs = set(unmatched_eqs)
    od_vars: set[int] = set()
    queue = list(unmatched_eqs)
    head = 0
    while head < len(queue):
        e = queue[head]
        head += 1
        for v in incidence[e]:
            if v in od_vars or not allowed(v):
                continue
            od_vars.add(v)
            e2 = var_match[v]
            if e2 != UNMATCHED and e2 not in od_eqs:
                od_eqs.add(e2)
                queue.append(e2)

    # Under-determined part: BFS from unmatched allowed variables over the transposed graph.
    var_adj: list[list[int]] = [[] for _ in range(n_vars)]
    for e in eq_list:
        for v in incidence[e]:
            var_adj[v].append(e)
    unmatched_vars = [v for v in range(n_vars) if allowed(v) and var_match[v] == UNMATCHED]
    ud_vars = set(unmatched_vars)
    ud_eqs: set[int] = set()
    queue = list(unmatched_vars)
    head = 0
    while head < len(queue):
        v = queue[head]
        head += 1
        for e in var_adj[v]:
            if e in ud_eqs:
                continue
            ud_eqs.add(e)
            v2 = eq_match[e]
            if v2 != UNMATCHED and v2 not in ud_vars:
                ud_vars.add(v2)
                queue.append(v2)

    return DMDecomposition(
        overdetermined_eqs=sorted(od_eqs),
        overdetermined_vars=sorted(od_vars),
        underdetermined_eqs=sorted(ud_eqs),
        underdetermined_vars=sorted(ud_vars),
        unmatched_eqs=unmatched_eqs,
        unmatched_vars=unmatched_vars,
    )
