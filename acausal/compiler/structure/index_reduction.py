"""Structural index reduction: Pantelides' algorithm and Mattsson–Söderlind dummy derivatives.

Pantelides (1988) finds which equations must be differentiated (and how often) so that the
highest-derivative variables can be matched to the highest-order equations; the dummy-derivative
method (Mattsson & Söderlind 1993) then turns some derivatives into plain algebraic unknowns
so that the differentiated equations and the originals together form an index-1 DAE with
exactly as many states as the system has degrees of freedom.

Only indices are handled here; differentiating an equation symbolically is delegated to a
callback supplied by the symbolic layer (the ``differentiate`` hook of
:class:`~acausal.compiler.structure.interface.SymbolicHooks`); the regularity checks and their
messages are in :mod:`acausal.compiler.structure.diagnostics`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from acausal.compiler.gc_pause import gc_paused
from acausal.compiler.structure.bipartite import UNMATCHED, Structure
from acausal.compiler.structure.blt import strong_components
from acausal.compiler.structure.diagnostics import (
    by_name_context,
    check_pantelides_regular,
    join_names,
    named_equations,
    named_variables,
    require_regular,
)
from acausal.compiler.structure.matching import augment, maximum_matching
from acausal.errors import IndexReductionError

__all__ = [
    "PantelidesResult",
    "pantelides",
    "StateSelection",
    "dummy_derivatives",
]

Differentiate = Callable[[Structure, int], tuple[list[int], list[int]]]


@dataclass
class PantelidesResult:
    """Output of :func:`pantelides`.

    Attributes
    ----------
    structure : Structure
        The extended structure: the input's variables and equations first (same indices), then
        the derivative variables and differentiated equations appended by the algorithm.
    eq_match, var_match : list[int]
        Matching of the highest-order equations (``eq_to_diff == -1``) to the highest-derivative
        variables (``highest``; normally those with ``var_to_diff == -1``); every other entry
        is ``UNMATCHED``.  All highest-order equations are matched.
    differentiated : dict[int, int]
        Input equation index -> number of times Pantelides differentiated it (only > 0).
    index : int
        Structural differential-index estimate: ``1 + max(differentiated.values())`` when
        something was differentiated; otherwise 1 if the system mixes derivative and
        algebraic unknowns (semi-explicit index-1 DAE), and 0 if it has no algebraic unknowns
        (an ODE) or no derivatives at all (a purely algebraic system, nothing to integrate).
    highest : list[bool]
        Mask of the unknowns of the highest-order system: per derivative chain, the highest
        member occurring in an equation (see :meth:`Structure.effective_highest_vars`).
    """

    structure: Structure
    eq_match: list[int]
    var_match: list[int]
    differentiated: dict[int, int]
    index: int
    highest: list[bool] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.highest:
            self.highest = self.structure.effective_highest_vars()

    @property
    def n_differentiated_eqs(self) -> int:
        """Number of equations Pantelides appended (sum of ``differentiated``)."""
        return sum(self.differentiated.values())


def _structural_derivative(struct: Structure, eq: int) -> tuple[list[int], list[int]]:
    """Default differentiation: d/dt f(v...) involves every v and every der(v).

    The derivative is linear in the derivatives, with the same coefficient as the original
    has for v, so der(v) is solvable exactly where v was.
    """
    inc = struct.incidence[eq]
    ders = [struct.diff_var(v) for v in inc]
    solv = [struct.var_to_diff[v] for v in struct.solvable[eq]]
    return inc + ders, solv


@gc_paused
def pantelides(
    struct: Structure,
    *,
    max_iterations: int | None = None,
    differentiate: Differentiate | None = None,
) -> PantelidesResult:
    """Pantelides' algorithm on a copy of ``struct``.

    Highest-derivative variables (``var_to_diff == -1``) are the unknowns; lower ones are
    treated as known states.  (If a derivative variable occurs in no equation, the highest
    member of its chain that does occur is the unknown instead, see
    :meth:`Structure.effective_highest_vars`.)  Each highest-order equation
    (``eq_to_diff == -1``) is matched by an iterative augmenting-path search.  When the
    search from an equation fails, the visited ("colored") equations form a minimal
    structurally singular subset: every colored variable gets a derivative, every colored
    equation is differentiated (named ``der(<name>)``), the matching is moved up to the
    derivatives and the search continues from the derivative of the equation.  A greedy
    matching first matches the easy equations, so large index-1 models cost about one pass
    over the incidence.

    Parameters
    ----------
    struct : Structure
        Input structure; not modified.
    max_iterations : int, optional
        Maximum number of differentiation rounds while matching one equation (default:
        number of equations + 1; the structural check below makes this a safety net).
    differentiate : callable, optional
        ``differentiate(structure, eq) -> (incidence, solvable)`` of ``der(eq)`` on the
        extended structure; it may call ``structure.diff_var`` for variables of ``eq`` and
        their derivatives.  Default: the structural derivative (each ``v`` and ``der(v)``,
        ``der(v)`` solvable where ``v`` was).

    Returns
    -------
    PantelidesResult

    Raises
    ------
    StructurallySingularError
        More highest-order equations than highest-derivative unknowns, or equations that
        over-determine their variables even counting derivatives (Pantelides would never
        terminate); ``extra_equations`` names them.
    IndexReductionError
        ``max_iterations`` exhausted, or the ``differentiate`` callback produced an equation
        that does not help (``extra_equations`` names the equations involved).

    Examples
    --------
    Index-2: ``der(x) = -x + y``, ``x = 1`` differentiates the constraint once.

    >>> s = Structure.from_lists([[0, 1, 2], [0]], 3, var_to_diff={0: 1},
    ...                          var_names=["x", "der(x)", "y"], eq_names=["ode", "con"])
    >>> r = pantelides(s)
    >>> r.differentiated, r.index, r.structure.eq_names[-1]
    ({1: 1}, 2, 'der(con)')
    """
    if len(struct.var_to_diff) != struct.n_vars or len(struct.eq_to_diff) != struct.n_eqs:
        raise ValueError("inconsistent Structure: var_to_diff/eq_to_diff lengths differ from "
                         "n_vars/n_eqs (Structure.validate() gives details)")
    s = struct.copy()
    n_eqs0 = s.n_eqs
    diff = differentiate or _structural_derivative
    max_it = max_iterations if max_iterations is not None else n_eqs0 + 1

    heqs = s.highest_eqs()
    allowed = s.effective_highest_vars()
    occurs = [False] * s.n_vars
    for e in heqs:
        for v in s.incidence[e]:
            occurs[v] = True
    unknown = [a and o for a, o in zip(allowed, occurs)]
    n_unknowns = sum(unknown)
    if len(heqs) > n_unknowns:
        # more equations than highest derivatives: name the surplus on the graph itself,
        # a sharper guess than the chain graph of check_pantelides_regular
        require_regular(s.incidence, s.n_vars, by_name_context(s, counts=lambda n, m: (
            f"more equations ({n}) than highest-derivative unknowns ({m})"),
            underdetermined=False),
            eqs=heqs, var_allowed=unknown, every_var=False)
    eq_match, var_match = maximum_matching(s.incidence, s.n_vars, eqs=heqs, var_allowed=allowed)
    if any(eq_match[e] == UNMATCHED for e in heqs):
        # Index > 1: make sure differentiating will terminate before starting.
        check_pantelides_regular(s, eq_match, var_match)
        eq_match, var_match, allowed = _pantelides_core(s, allowed, max_it, diff,
                                                        eq_match, var_match)

    differentiated: dict[int, int] = {}
    for e in range(n_eqs0):
        if struct.eq_to_diff[e] != UNMATCHED:
            continue
        k, d = 0, s.eq_to_diff[e]
        while d != UNMATCHED:
            k += 1
            d = s.eq_to_diff[d]
        if k:
            differentiated[e] = k

    if differentiated:
        index = 1 + max(differentiated.values())
    else:
        inv = s.diff_to_var()
        has_alg = has_der = False
        for e in s.highest_eqs():
            for v in s.incidence[e]:
                if allowed[v]:
                    if inv[v] == UNMATCHED:
                        has_alg = True
                    else:
                        has_der = True
        index = 1 if (has_alg and has_der) else 0
    return PantelidesResult(s, eq_match, var_match, differentiated, index, allowed)


def _pantelides_core(
    s: Structure,
    allowed: list[bool],
    max_it: int,
    diff: Differentiate,
    eq_match: list[int] | None = None,
    var_match: list[int] | None = None,
) -> tuple[list[int], list[int], list[bool]]:
    """The matching/differentiation loop of Pantelides' algorithm, modifying ``s`` in place.

    ``allowed`` is the highest-derivative mask (kept in sync as variables are added).
    Separate from :func:`pantelides` so tests can run it without the termination check.
    """
    heqs = s.highest_eqs()
    n_unknowns = sum(allowed)
    antider = s.diff_to_var()  # kept in sync as variables are added

    def track_new_vars(n_before: int, near: Sequence[int]) -> None:
        # Record antiderivatives of variables created since n_before (by diff_var calls in
        # the callback) and keep `allowed` on the highest occurring member of each chain.
        n_new = s.n_vars - n_before
        if n_new:
            allowed.extend([False] * n_new)
            antider.extend([UNMATCHED] * n_new)
            found = 0
            for u in near:
                d = s.var_to_diff[u]
                while d != UNMATCHED and d >= n_before and antider[d] == UNMATCHED:
                    antider[d] = u
                    found += 1
                    u, d = d, s.var_to_diff[d]
            if found < n_new:  # a derivative of something not in the equation: rescan
                for u in range(s.n_vars):
                    d = s.var_to_diff[u]
                    if d != UNMATCHED:
                        antider[d] = u

    def promote(w: int) -> None:
        # w occurs in a new equation: if the chain's allowed member is below w, move it up.
        if allowed[w]:
            return
        a = antider[w]
        while a != UNMATCHED and not allowed[a]:
            a = antider[a]
        if a != UNMATCHED:
            allowed[a] = False
            allowed[w] = True
            q = var_match[a]
            if q != UNMATCHED:  # only with unusual callbacks: rematch q later
                var_match[a] = UNMATCHED
                eq_match[q] = UNMATCHED
                pending.append(q)

    if eq_match is None or var_match is None:
        eq_match, var_match = maximum_matching(s.incidence, s.n_vars, eqs=heqs,
                                               var_allowed=allowed)
    pending = deque(e for e in heqs if eq_match[e] == UNMATCHED)
    while pending:
        e0 = pending.popleft()
        if eq_match[e0] != UNMATCHED or s.eq_to_diff[e0] != UNMATCHED:
            continue
        e = e0
        rounds = 0
        while True:
            ce: set[int] = set()
            cv: set[int] = set()
            if augment(s.incidence, e, eq_match, var_match, allowed, ce, cv):
                break
            rounds += 1
            if rounds > max_it:
                extra = named_equations(s, sorted(ce))
                raise IndexReductionError(
                    f"Index reduction did not converge after {max_it} differentiations of "
                    f"{s.eq_names[e0]!r}; equations involved: {join_names(extra)}",
                    system="model", n_equations=len(heqs), n_unknowns=n_unknowns,
                    extra_equations=extra)
            # Colored variables get derivatives (new, or an existing unused one).
            c_vars = sorted(cv)
            for v in c_vars:
                n_before = s.n_vars
                d = s.diff_var(v)
                if d >= n_before:
                    allowed.append(True)
                    antider.append(v)
                else:
                    allowed[d] = True
                allowed[v] = False
            new_of: dict[int, int] = {}
            for l in sorted(ce):
                n_before = s.n_vars
                inc, solv = diff(s, l)
                d_eq = s.add_equation(f"der({s.eq_names[l]})", inc, solv)
                s.eq_to_diff[l] = d_eq
                new_of[l] = d_eq
                eq_match.append(UNMATCHED)
                track_new_vars(n_before, s.incidence[l] + s.incidence[d_eq])
                for w in s.incidence[d_eq]:
                    promote(w)
            var_match.extend([UNMATCHED] * (s.n_vars - len(var_match)))
            # Move the matching up to the derivatives.
            for v in c_vars:
                l = var_match[v]
                dv, dl = s.var_to_diff[v], new_of[l]
                var_match[v] = UNMATCHED
                eq_match[l] = UNMATCHED
                var_match[dv] = dl
                eq_match[dl] = dv
            e = new_of[e]
            # an equation whose variables have derivatives can be differentiated again (the
            # second-order form x'' = ... needs two rounds); only an equation with no
            # unknowns at all can never reach a highest derivative
            if not s.incidence[e]:
                raise IndexReductionError(
                    f"Differentiating {s.eq_names[e0]!r} gives an equation with no unknown "
                    f"derivative in it; the constraint cannot be reduced",
                    system="model", n_equations=len(heqs), n_unknowns=n_unknowns,
                    extra_equations=named_equations(s, [e0]))

    return eq_match, var_match, allowed


# ------------------------------------------------------------------------------------------
# dummy derivatives


@dataclass
class StateSelection:
    """Output of :func:`dummy_derivatives`.

    Attributes
    ----------
    states : list[int]
        Variables integrated as states: ``var_to_diff[v] != -1`` and ``der(v)`` is not a dummy
        derivative.  In a chain ``x, der(x), der(der(x))`` both ``x`` and ``der(x)`` can be
        states.
    dummy_derivatives : list[int]
        Derivative variables turned into ordinary algebraic unknowns.
    dummy_states : list[int]
        Antiderivatives of the dummy derivatives (algebraic, not integrated).
    unused : list[int]
        Derivative variables above the highest occurring member of their chain (they occur in
        no equation; normally empty).  Neither states nor unknowns.
    """

    states: list[int] = field(default_factory=list)
    dummy_derivatives: list[int] = field(default_factory=list)
    dummy_states: list[int] = field(default_factory=list)
    unused: list[int] = field(default_factory=list)

    def unknown_mask(self, n_vars: int) -> list[bool]:
        """Unknowns of the index-1 system (all equations): every variable except the states
        (and the unused derivatives).  Variables occurring in no equation are the caller's
        business (they stay True here)."""
        mask = [True] * n_vars
        for v in self.states:
            mask[v] = False
        for v in self.unused:
            mask[v] = False
        return mask


def _chain_priority(struct: Structure, priority: Sequence[float] | None,
                    roots: list[int]) -> list[float]:
    """Extend priorities along derivative chains (a negative value wins, else the maximum)."""
    n = struct.n_vars
    if priority is None:
        return [0.0] * n
    lo: dict[int, float] = {}
    hi: dict[int, float] = {}
    for v, p in enumerate(priority[:n]):
        r = roots[v]
        p = float(p)
        lo[r] = min(lo.get(r, p), p)
        hi[r] = max(hi.get(r, p), p)
    out = [0.0] * n
    for v in range(n):
        r = roots[v]
        if r in lo:
            out[v] = lo[r] if lo[r] < 0 else hi[r]
    return out


@gc_paused
def dummy_derivatives(
    result: PantelidesResult,
    *,
    priority: Sequence[float] | None = None,
    select: Callable[[list[int], list[int]], list[int]] | None = None,
) -> StateSelection:
    """Mattsson–Söderlind dummy-derivative selection on a Pantelides result.

    The highest-order system is BLT-sorted with the Pantelides matching.  In each block, level
    by level from the highest derivative down: take the block's equations that are
    derivatives of other equations (``g``) and the candidate derivative variables (``z``; at
    the top level the block's unknowns that are derivatives, below that the antiderivatives of
    the previous level's choice), and pick ``len(g)`` candidates whose columns of ``dg/dz``
    are nonsingular: those become dummy derivatives.  Then step down to the antiderivatives of
    ``g`` that are themselves derivatives, until none are left.

    Parameters
    ----------
    result : PantelidesResult
        Output of :func:`pantelides`.
    priority : sequence of float, optional
        ``priority[v]`` higher = prefer ``v`` as a state (default 0; may be shorter than the
        extended structure: missing entries count as 0 before chain extension).  Priorities
        are extended along derivative chains: a negative value anywhere in the chain wins,
        otherwise the chain's maximum.
    select : callable, optional
        ``select(eqs, candidate_vars) -> chosen`` picks ``len(eqs)`` candidates whose Jacobian
        columns are nonsingular (e.g. numerically).  Candidates come in order of preference
        as dummies: lowest priority first; ties go to the higher derivative order (so a
        declared velocity ``v`` is preferred as a state over ``der(x)``), then to the chain
        whose base variable has the higher index (so earlier-declared variables are
        preferred as states).  Default: the greedy structural choice in that order
        (augmenting paths), which picks the first candidates that keep full structural rank.

    Returns
    -------
    StateSelection

    Raises
    ------
    IndexReductionError
        If a level's equations have structurally rank-deficient Jacobian in the candidates.
    ValueError
        If ``select`` returns the wrong number of variables or a non-candidate.
    """
    s = result.structure
    roots = s.roots()
    eff = _chain_priority(s, priority, roots)
    diff_to_var = s.diff_to_var()
    diff_to_eq = s.diff_to_eq()
    heqs = s.highest_eqs()
    allowed = result.highest

    order = [0] * s.n_vars  # derivative order within the chain: der(der(x)) -> 2
    for v in range(s.n_vars):
        if diff_to_var[v] == UNMATCHED:
            d, k = s.var_to_diff[v], 1
            while d != UNMATCHED:
                order[d] = k
                d, k = s.var_to_diff[d], k + 1

    def preference(v: int) -> tuple[float, int, int]:
        return (eff[v], -order[v], -roots[v])

    dummies: list[int] = []
    # Blocks are independent here, so their order does not matter.
    blocks = strong_components(s.incidence, result.eq_match, heqs, allowed)
    blocks.sort(key=lambda b: b.eqs[0])
    for block in blocks:
        g = [e for e in block.eqs if diff_to_eq[e] != UNMATCHED]
        if not g:
            continue
        z = [v for v in block.vars if diff_to_var[v] != UNMATCHED]
        while g:
            z.sort(key=preference)
            if select is not None:
                chosen = list(select(list(g), list(z)))
                zset = set(z)
                if len(chosen) != len(g) or len(set(chosen)) != len(g) or not set(chosen) <= zset:
                    raise ValueError(f"select() must return {len(g)} distinct candidates out of "
                                     f"{[s.var_names[v] for v in z]}, got {chosen}")
            else:
                chosen = _greedy_columns(s, g, z)
                if len(chosen) < len(g):
                    eqs_l = named_equations(s, g)
                    raise IndexReductionError(
                        f"Dummy-derivative selection failed: the equations {join_names(eqs_l)} "
                        f"are structurally singular in the candidate derivatives "
                        f"{join_names(named_variables(s, z))}",
                        system="model", n_equations=len(g), n_unknowns=len(z),
                        extra_equations=eqs_l)
            dummies.extend(chosen)
            g = [diff_to_eq[e] for e in g if diff_to_eq[diff_to_eq[e]] != UNMATCHED]
            # Next level: antiderivatives of the choice that are derivatives themselves.
            z = [diff_to_var[v] for v in chosen if diff_to_var[diff_to_var[v]] != UNMATCHED]

    # Members of a chain below its highest unknown are states unless their derivative is a
    # dummy; members above it occur nowhere.
    below = [False] * s.n_vars
    unused: list[int] = []
    var_to_diff = s.var_to_diff
    for v in range(s.n_vars):
        if diff_to_var[v] != UNMATCHED or var_to_diff[v] == UNMATCHED:
            continue  # not the bottom of a chain, or an algebraic variable
        w = v
        while not allowed[w] and var_to_diff[w] != UNMATCHED:
            below[w] = True
            w = var_to_diff[w]
        w = var_to_diff[w]
        while w != UNMATCHED:
            unused.append(w)
            w = var_to_diff[w]
    dummy_set = set(dummies)
    states = [v for v in range(s.n_vars) if below[v] and s.var_to_diff[v] not in dummy_set]
    return StateSelection(
        states=states,
        dummy_derivatives=sorted(dummies),
        dummy_states=sorted(diff_to_var[d] for d in dummies),
        unused=sorted(unused),
    )


def _greedy_columns(s: Structure, g: list[int], z: list[int]) -> list[int]:
    """Greedy maximum-rank column choice: try candidates in order, keep those that augment."""
    # variable (local, in preference order) -> local equations of g containing it
    zset = {v: k for k, v in enumerate(z)}
    var_adj: list[list[int]] = [[] for _ in z]
    for i, e in enumerate(g):
        for v in s.incidence[e]:
            k = zset.get(v)
            if k is not None:
                var_adj[k].append(i)
    # Roles swapped: "equations" of augment are the candidate variables here.
    z_match = [UNMATCHED] * len(z)
    g_match = [UNMATCHED] * len(g)
    chosen: list[int] = []
    for k in range(len(z)):
        if augment(var_adj, k, z_match, g_match):
            chosen.append(z[k])
            if len(chosen) == len(g):
                break
    return chosen
