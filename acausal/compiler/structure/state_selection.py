"""State selection after Pantelides: Mattsson–Söderlind dummy derivatives.

The dummy-derivative method (Mattsson & Söderlind 1993) turns some derivatives of the index
reduction's result (:mod:`acausal.compiler.structure.index_reduction`) into plain algebraic
unknowns so that the differentiated equations and the originals together form an index-1
DAE with exactly as many states as the system has degrees of freedom. The choice follows
the ``state_select`` priorities across the whole system (one prioritised matching per
constraint level), is checked numerically at the start point, and reports the hints it
cannot honour (:func:`hint_conflicts`); :func:`constraint_levels` and
:func:`admissible_sets` give the alternatives to the dynamic state selection.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acausal.compiler.gc_pause import gc_paused
from acausal.compiler.structure.bipartite import UNMATCHED, Structure
from acausal.compiler.structure.blt import strong_components
from acausal.compiler.structure.diagnostics import (
    join_names,
    named_equations,
    named_variables,
)
from acausal.compiler.structure.index_reduction import PantelidesResult
from acausal.compiler.structure.matching import augment, dulmage_mendelsohn, maximum_matching
from acausal.errors import IndexReductionError

__all__ = [
    "StateSelection",
    "ConstraintLevel",
    "HintConflict",
    "dummy_derivatives",
    "constraint_levels",
    "admissible_sets",
    "hint_conflicts",
]



@dataclass
class ConstraintLevel:
    """One level of one connected part of the differentiated constraints (dummy derivatives).

    Mattsson–Söderlind's selection works level by level: at the top the highest-order
    equations that are derivatives of other equations, with the highest derivatives as
    candidates; one level down the antiderivatives of those equations that are derivatives
    themselves, with the antiderivatives of the dummies chosen above as candidates. Each
    level is split into connected parts (equations sharing a candidate), which are
    independent choices: this record is one part.

    Attributes
    ----------
    order : int
        0 for the highest derivatives, 1 one differentiation below, ...
    eqs : list[int]
        The differentiated equations ``g`` of the part (ascending).
    candidates : list[int]
        Derivative variables that may become dummy derivatives, in order of preference *as
        dummies* (first: lowest state priority; ties: later BLT block of the highest-order
        system, higher derivative order, later declaration).
    chosen : list[int]
        The dummy derivatives chosen (``len(eqs)`` of the candidates, in candidate order):
        the columns of ``d eqs / d chosen`` are nonsingular.
    structural : list[int]
        The structural choice (greedy in candidate order); equal to ``chosen`` unless the
        numeric check at the start point replaced it.
    reason : str
        Why ``chosen`` differs from ``structural`` (empty when it does not).
    parent : int
        Index (in :attr:`StateSelection.levels`) of the part one level up, -1 at the top.
    checked : bool
        Whether the numeric check ran (a ``jacobian`` was given and was finite at the start
        point).
    """

    order: int
    eqs: list[int]
    candidates: list[int]
    chosen: list[int]
    structural: list[int] = field(default_factory=list)
    reason: str = ""
    parent: int = -1
    checked: bool = False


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
    levels : list[ConstraintLevel]
        Every constraint level part with its candidates and choice, parents before children
        (see :func:`constraint_levels` and :func:`admissible_sets`).
    warnings : list[str]
        State-selection hints that could not be honoured (``state_select="never"`` variables
        that must be states), in words; filled by
        :func:`~acausal.compiler.structure.causal.reduce_index`, which also issues them as
        :class:`~acausal.errors.CompilerWarning`.
    notes : list[str]
        Which dummy derivatives the numeric check at the start point chose instead of the
        structural ones, and why; filled by
        :func:`~acausal.compiler.structure.causal.reduce_index`.
    """

    states: list[int] = field(default_factory=list)
    dummy_derivatives: list[int] = field(default_factory=list)
    dummy_states: list[int] = field(default_factory=list)
    unused: list[int] = field(default_factory=list)
    levels: list[ConstraintLevel] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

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


#: ``jacobian(eqs, vars)``: the numeric Jacobian of the equations ``eqs`` with respect to the
#: variables ``vars`` at the start point, a dense ``(len(eqs), len(vars))`` array or a scipy
#: sparse matrix (see :meth:`~acausal.compiler.structure.graph.SymbolicGraph.jacobian_at`).
Jacobian = Callable[[list[int], list[int]], Any]

#: Smallest ratio of the extreme singular values (rows and columns scaled to a largest entry
#: of one) of a constraint Jacobian that counts as regular.
RCOND = 1e-10


def _chain_priority(struct: Structure, priority: Sequence[float] | None,
                    roots: list[int]) -> list[float]:
    """Extend priorities along derivative chains (a negative value wins, else the maximum).

    The chain of a variable is the set of variables with its root; only the first
    ``len(priority)`` variables carry a priority, and a chain without any gets 0. The
    minimum and maximum of each chain are two numpy reductions by root."""
    n = struct.n_vars
    if priority is None:
        return [0.0] * n
    root = np.asarray(roots[:n], dtype=np.int64)
    m = min(len(priority), n)
    given = np.asarray([float(p) for p in priority[:m]], dtype=float)
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    np.minimum.at(lo, root[:m], given)
    np.maximum.at(hi, root[:m], given)
    has = np.zeros(n, dtype=bool)
    has[root[:m]] = True
    chain = np.where(lo < 0, lo, hi)
    return np.where(has[root], chain[root], 0.0).tolist()


@gc_paused
def dummy_derivatives(
    result: PantelidesResult,
    *,
    priority: Sequence[float] | None = None,
    select: Callable[[list[int], list[int]], list[int]] | None = None,
    jacobian: Jacobian | None = None,
    rcond: float = RCOND,
) -> StateSelection:
    """Mattsson–Söderlind dummy-derivative selection on a Pantelides result.

    Level by level from the highest derivative down, over the whole system: take the
    highest-order equations that are derivatives of other equations (``g``) and the candidate
    derivative variables (``z``; at the top level the highest derivatives in them, below that
    the antiderivatives of the previous level's choice), and pick ``len(g)`` candidates whose
    columns of ``dg/dz`` are nonsingular: those become dummy derivatives.  Then step down to
    the antiderivatives of ``g`` that are themselves derivatives, until none are left.

    The choice is a prioritised maximum matching (the greedy basis of the transversal matroid
    of ``dg/dz``, in order of preference as dummies), so the state priorities decide which
    variables stay states wherever the matching allows it, across the blocks of the
    highest-order system: lexicographically no other admissible set keeps more
    higher-priority variables as states.  Among equal priorities a candidate of a later BLT
    block of the highest-order system goes first; this gives exactly the block-by-block
    choice of Mattsson and Söderlind (the system is block triangular), so priorities change
    the choice only where they must.  Each level is split into connected parts, each a
    :class:`ConstraintLevel`; a part costs a few augmenting-path searches per candidate.

    With ``jacobian``, every part's choice is checked numerically (the columns of
    ``dg/dz`` at the start point, rows and columns scaled, smallest to largest singular value
    at least ``rcond``).  If the structural choice is singular or badly conditioned there,
    the part is chosen again greedily in the same order with numeric independence instead of
    structural independence: the admissible set that is regular and honours the priorities
    best (:attr:`ConstraintLevel.reason` says which and why).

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
        columns are nonsingular, per part (replacing the structural choice and the numeric
        check).  Candidates come in order of preference as dummies (see
        :attr:`ConstraintLevel.candidates`).  Default: the greedy structural choice in that
        order (augmenting paths), which picks the first candidates that keep full
        structural rank.
    jacobian : callable, optional
        ``jacobian(eqs, vars)`` -> the numeric Jacobian at the start point (see
        :data:`Jacobian`); called once per level.  Default: no numeric check.
    rcond : float
        Regularity threshold of the numeric check (see :data:`RCOND`).

    Returns
    -------
    StateSelection

    Raises
    ------
    IndexReductionError
        If a level's equations have a structurally rank-deficient Jacobian in the candidates,
        or (with ``jacobian``) one that is singular at the start point for every admissible
        choice; ``extra_equations`` names the equations.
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

    dummies: list[int] = []
    levels: list[ConstraintLevel] = []
    g0 = [e for e in heqs if diff_to_eq[e] != UNMATCHED]
    if g0:
        order = [0] * s.n_vars  # derivative order within the chain: der(der(x)) -> 2
        for v in range(s.n_vars):
            if diff_to_var[v] == UNMATCHED:
                d, k = s.var_to_diff[v], 1
                while d != UNMATCHED:
                    order[d] = k
                    d, k = s.var_to_diff[d], k + 1
        # evaluation-order position of each highest unknown's block (strong_components gives
        # the blocks dependencies first); lower levels inherit it from the derivative above
        pos: dict[int, int] = {}
        for k, block in enumerate(strong_components(s.incidence, result.eq_match, heqs,
                                                    allowed)):
            for v in block.vars:
                pos[v] = k

        # a candidate whose antiderivative carries the hint itself (a declared ``w`` with
        # ``der(phi) = w``) stays a state before one whose antiderivative inherits it along
        # its chain (``der(phi)``)
        own = [0.0] * s.n_vars
        if priority is not None:
            for v, p in enumerate(priority[:s.n_vars]):
                d = s.var_to_diff[v]
                if d != UNMATCHED:
                    own[d] = float(p)

        def preference(v: int) -> tuple[float, float, int, int, int]:
            return (eff[v], own[v], -pos.get(v, -1), -order[v], -roots[v])

        z0 = sorted({v for e in g0 for v in s.incidence[e]
                     if allowed[v] and diff_to_var[v] != UNMATCHED})
        wave: list[tuple[int, list[int], list[int]]] = [(-1, g0, z0)]
        depth = 0
        while wave:
            parts = [(parent, pg, pz) for parent, g, z in wave
                     for pg, pz in _parts(s, g, z)]
            J = None
            if jacobian is not None and select is None:
                all_g = sorted({e for _, pg, _ in parts for e in pg})
                all_z = sorted({v for _, _, pz in parts for v in pz})
                J = _NumericLevel(jacobian(all_g, all_z), all_g, all_z)
            nxt: list[tuple[int, list[int], list[int]]] = []
            for parent, g, z in parts:
                z.sort(key=preference)
                chosen = _choose(s, g, z, select)
                level = ConstraintLevel(depth, g, z, chosen, list(chosen), parent=parent)
                if J is not None:
                    _check_numerically(s, level, J, rcond)
                levels.append(level)
                dummies.extend(level.chosen)
                g2 = [diff_to_eq[e] for e in g if diff_to_eq[diff_to_eq[e]] != UNMATCHED]
                if g2:
                    z2 = [diff_to_var[v] for v in level.chosen
                          if diff_to_var[diff_to_var[v]] != UNMATCHED]
                    for v in z2:
                        pos[v] = pos.get(s.var_to_diff[v], -1)
                    nxt.append((len(levels) - 1, g2, z2))
            wave = nxt
            depth += 1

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
        levels=levels,
    )


def _parts(s: Structure, g: list[int], z: list[int]) -> list[tuple[list[int], list[int]]]:
    """Connected parts of the level ``g`` x ``z`` (equations sharing a candidate), each with
    its equations ascending and its candidates; in order of their first equation."""
    zset = set(z)
    parent = {e: e for e in g}

    def find(e: int) -> int:
        while parent[e] != e:
            parent[e] = parent[parent[e]]
            e = parent[e]
        return e

    first_eq: dict[int, int] = {}
    for e in g:
        for v in s.incidence[e]:
            if v in zset:
                f = first_eq.setdefault(v, e)
                a, b = find(f), find(e)
                if a != b:
                    parent[max(a, b)] = min(a, b)
    eqs_of: dict[int, list[int]] = {}
    for e in sorted(g):
        eqs_of.setdefault(find(e), []).append(e)
    vars_of: dict[int, list[int]] = {r: [] for r in eqs_of}
    for v in sorted(first_eq):
        vars_of[find(first_eq[v])].append(v)
    return [(eqs_of[r], vars_of[r]) for r in sorted(eqs_of)]


def _choose(s: Structure, g: list[int], z: list[int],
            select: Callable[[list[int], list[int]], list[int]] | None) -> list[int]:
    """The structural choice of one part: ``select``'s, or the greedy one (in ``z``'s order)."""
    if select is not None:
        chosen = list(select(list(g), list(z)))
        zset = set(z)
        if len(chosen) != len(g) or len(set(chosen)) != len(g) or not set(chosen) <= zset:
            raise ValueError(f"select() must return {len(g)} distinct candidates out of "
                             f"{[s.var_names[v] for v in z]}, got {chosen}")
        return chosen
    chosen = _greedy_columns(s, g, z)
    if len(chosen) < len(g):
        eqs_l = named_equations(s, g)
        raise IndexReductionError(
            f"Dummy-derivative selection failed: the equations {join_names(eqs_l)} "
            f"are structurally singular in the candidate derivatives "
            f"{join_names(named_variables(s, z))}",
            system="model", n_equations=len(g), n_unknowns=len(z),
            extra_equations=eqs_l)
    return chosen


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


# ------------------------------------------------------------------------------------------
# the numeric check at the start point


class _NumericLevel:
    """A level's Jacobian at the start point, sliced per part (dense blocks on demand)."""

    def __init__(self, J: Any, eqs: list[int], vars_: list[int]) -> None:
        self.sparse = hasattr(J, "tocsr")  # a scipy sparse matrix, else dense
        self.J = J.tocsr() if self.sparse else np.asarray(J, dtype=float)
        self.row = {e: i for i, e in enumerate(eqs)}
        self.col = {v: j for j, v in enumerate(vars_)}

    def block(self, eqs: Sequence[int], vars_: Sequence[int]) -> np.ndarray:
        r = [self.row[e] for e in eqs]
        c = [self.col[v] for v in vars_]
        if self.sparse:
            return np.asarray(self.J[r][:, c].toarray(), dtype=float)
        return self.J[np.ix_(r, c)]


def _scale(M: np.ndarray) -> np.ndarray:
    """Rows, then columns, scaled to a largest entry of one (zero rows/columns stay zero):
    regularity then does not depend on the units of equations and variables."""
    M = M.copy()
    r = np.max(np.abs(M), axis=1, initial=0.0)
    M[r > 0] /= r[r > 0, None]
    c = np.max(np.abs(M), axis=0, initial=0.0)
    M[:, c > 0] /= c[c > 0]
    return M


def _rcond(M: np.ndarray) -> float:
    """Smallest over largest singular value of ``M`` (0 for an empty or zero matrix)."""
    if M.size == 0:
        return 1.0
    sv = np.linalg.svd(M, compute_uv=False)
    return float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0


def _independent_columns(M: np.ndarray, n: int, rcond: float) -> list[int]:
    """Greedy in column order: keep a column if it is numerically independent of those
    kept (its part orthogonal to them, by modified Gram–Schmidt applied twice, is at least
    ``sqrt(rcond)`` of its norm), until ``n`` are kept. ``O(rows * n)`` per column."""
    tol = np.sqrt(rcond)
    Q = np.zeros((M.shape[0], 0))
    kept: list[int] = []
    for k in range(M.shape[1]):
        c = M[:, k]
        norm = float(np.linalg.norm(c))
        if norm == 0.0:
            continue
        r = c.copy()
        for _ in range(2):
            r -= Q @ (Q.T @ r)
        rn = float(np.linalg.norm(r))
        if rn > tol * norm:
            Q = np.column_stack([Q, r / rn])
            kept.append(k)
            if len(kept) == n:
                break
    return kept


def _check_numerically(s: Structure, level: ConstraintLevel, J: _NumericLevel,
                       rcond: float) -> None:
    """Replace a part's structural choice by the best regular one if it is singular (or badly
    conditioned) at the start point; raise if every admissible choice is."""
    M = J.block(level.eqs, level.candidates)
    if not np.all(np.isfinite(M)):
        return  # not evaluable at the start point: the structural choice stands
    level.checked = True
    M = _scale(M)
    k_of = {v: k for k, v in enumerate(level.candidates)}
    first = _rcond(M[:, [k_of[v] for v in level.chosen]])
    if first >= rcond:
        return
    chosen = [level.candidates[k] for k in _independent_columns(M, len(level.eqs), rcond)]
    names = s.var_names
    if len(chosen) < len(level.eqs):
        eqs_l = named_equations(s, level.eqs)
        rank = int(np.linalg.matrix_rank(M, tol=rcond * max(1.0, float(np.max(np.abs(M))))))
        raise IndexReductionError(
            f"Dummy-derivative selection failed at the start point: the Jacobian of the "
            f"constraint equations {join_names(eqs_l)} with respect to the candidate "
            f"derivatives {join_names(named_variables(s, level.candidates))} has rank {rank} "
            f"< {len(level.eqs)} at the start values, so no choice of dummy derivatives is "
            f"regular there. Check the start values of the variables in these equations.",
            system="model", n_equations=len(level.eqs), n_unknowns=len(level.candidates),
            extra_equations=eqs_l)
    level.chosen = [v for v in level.candidates if v in set(chosen)]
    added = [names[v] for v in level.chosen if v not in set(level.structural)]
    removed = [names[v] for v in level.structural if v not in set(level.chosen)]
    level.reason = (
        f"dummy derivatives {', '.join(added)} instead of {', '.join(removed)}: the "
        f"structural choice is "
        f"{'singular' if first == 0.0 else f'badly conditioned (rcond {first:.1e})'} at the "
        f"start point, this one regular there "
        f"(rcond {_rcond(M[:, [k_of[v] for v in level.chosen]]):.1e})")


# ------------------------------------------------------------------------------------------
# what the choice leaves: the levels, their alternatives, the hints it could not honour


def constraint_levels(selection: StateSelection, order: int | None = None
                      ) -> list[ConstraintLevel]:
    """The constraint level parts of a selection, for a pass that re-chooses dummies.

    Each :class:`ConstraintLevel` gives the differentiated equations of one connected part
    of one level (``eqs``), its candidate derivative variables in order of preference as
    dummies (``candidates``), the dummy derivatives chosen (``chosen``) and the part one
    level up (``parent``, an index into the returned list when ``order`` is None). A
    part with more candidates than equations has structurally equivalent alternatives
    (:func:`admissible_sets`); choosing another set at the top level changes the candidates
    of the parts below it, which must then be chosen again (their candidates are the
    antiderivatives of the new choice).

    Parameters
    ----------
    selection : StateSelection
        Output of :func:`dummy_derivatives`.
    order : int, optional
        Only the parts of this level (0: highest derivatives); default all, parents first.
    """
    if order is None:
        return list(selection.levels)
    return [lv for lv in selection.levels if lv.order == order]


def admissible_sets(structure: Structure, level: ConstraintLevel, limit: int = 64
                    ) -> list[list[int]]:
    """Structurally admissible dummy sets of one part: every ``len(level.eqs)``-subset of
    the candidates whose columns of ``d eqs / d candidates`` have full structural rank, in
    the order of preference (lexicographic in :attr:`ConstraintLevel.candidates`, so the
    first is the structural choice), at most ``limit`` of them."""
    g, z = level.eqs, level.candidates
    out: list[list[int]] = []
    for combo in itertools.combinations(z, len(g)):
        if len(_greedy_columns(structure, g, list(combo))) == len(g):
            out.append(list(combo))
            if len(out) >= limit:
                break
    return out


@dataclass
class HintConflict:
    """A ``state_select`` hint the selection could not honour (see :func:`hint_conflicts`).

    Attributes
    ----------
    var : int
        The variable with the hint.
    hint : str
        ``"always"`` (the variable is not a state) or ``"never"`` (it is one).
    eqs : list[int]
        The differentiated constraint equations that prevent the hint (empty: no constraint
        involves the variable's derivative, so it must be integrated).
    level : int
        Index in :attr:`StateSelection.levels` of the part concerned (-1: none).
    numeric : bool
        True when only the numeric check at the start point forced the choice.
    """

    var: int
    hint: str
    eqs: list[int]
    level: int = -1
    numeric: bool = False


#: ``state_priority`` from which a hint is absolute (``"always"`` 100, ``"never"`` -100)
ABSOLUTE_PRIORITY = 100.0


def hint_conflicts(result: PantelidesResult, selection: StateSelection,
                   priority: Sequence[float]) -> list[HintConflict]:
    """The absolute ``state_select`` hints a selection does not honour.

    ``"prefer"`` and ``"avoid"`` are relative and the selection honours them by construction
    (no admissible set keeps more higher-priority variables as states); ``"always"`` (a
    variable with a derivative that is not a state) and ``"never"`` (a state) can fail.  For
    an ``"always"`` variable the constraint named is the over-determined part of the level's
    equations matched to the candidates of lower priority only (the equations that need the
    variable's derivative as a dummy); for a ``"never"`` variable the equations of the part
    whose candidates it was.  ``priority`` is the declared one (``state_priority``), not
    extended along chains.
    """
    s = result.structure
    states = set(selection.states)
    chosen_in: dict[int, int] = {}
    cand_in: dict[int, int] = {}
    for i, lv in enumerate(selection.levels):
        for v in lv.chosen:
            chosen_in.setdefault(v, i)
        for v in lv.candidates:
            cand_in.setdefault(v, i)
    roots = s.roots()
    eff = _chain_priority(s, priority, roots)
    out: list[HintConflict] = []
    for v in range(min(len(priority), s.n_vars)):
        p = float(priority[v])
        d = s.var_to_diff[v]
        if abs(p) < ABSOLUTE_PRIORITY or d == UNMATCHED:
            continue  # relative hint, or no derivative: nothing to decide
        if p >= ABSOLUTE_PRIORITY and v not in states and d in chosen_in:
            i = chosen_in[d]
            lv = selection.levels[i]
            weaker = [c for c in lv.candidates if eff[c] < p]
            eqs = _overdetermined(s, lv.eqs, weaker)
            numeric = not eqs
            out.append(HintConflict(v, "always", eqs or list(lv.eqs), i, numeric))
        elif p <= -ABSOLUTE_PRIORITY and v in states:
            i = cand_in.get(d, -1)
            lv = selection.levels[i] if i >= 0 else None
            out.append(HintConflict(v, "never", list(lv.eqs) if lv else [], i,
                                    bool(lv and lv.reason)))
    return out


def _overdetermined(s: Structure, g: list[int], z: list[int]) -> list[int]:
    """Equations of ``g`` in the over-determined part of ``g`` x ``z`` (Dulmage–Mendelsohn)."""
    zset = set(z)
    inc = [[v for v in s.incidence[e] if v in zset] for e in g]
    em, vm = maximum_matching(inc, s.n_vars)
    return [g[i] for i in dulmage_mendelsohn(inc, s.n_vars, em, vm).overdetermined_eqs]
