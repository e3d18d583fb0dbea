"""Exact elimination on the constant-coefficient linear equations: hidden constraints.

A structural analysis sees which variables occur in which equations, not the values of the
coefficients, so it misses constraints that only appear in a *linear combination* of
equations: two capacitors in parallel between floating nodes (``c1.v = e1 - e2`` and
``c2.v = e1 - e2`` hide ``c1.v = c2.v``), an inductor cut set behind internal currents, or
``x + y = s`` written twice. In the spirit of ModelingToolkit's Bareiss step this pass

1. collects the equations that are linear with *constant or parameter* coefficients in the
   unknowns (every occurrence solvable with a constant coefficient, or a parameter one that is
   constant during a run, in the graph; rows whose only other occurrences have an
   exactly-zero coefficient, such as ``(a - b) - a`` that CasADi did not simplify, are
   re-analysed and cleaned of those occurrences);
2. peels, without arithmetic, every equation holding a non-state variable that no other such
   equation contains (it can take part in no combination that cancels that variable), which
   leaves a small core on the models seen so far (empty on an RC ladder);
3. eliminates exactly (``fractions.Fraction`` of the float coefficients; a difference below
   1e-12 of its terms counts as a cancellation, so that ``0.1 x + 0.2 y = 0.3 s`` and
   ``x + 2 y = 3 s`` are found dependent) on the core, pivoting on algebraic variables
   first, then on derivative variables, choosing among them the column with the fewest
   occurrences (little fill-in) with ties broken by variable index, the shortest row by row
   index. State variables (those whose derivative occurs) are never pivots of this phase, so
   the rows left are exactly the combinations that involve states only;
4. replaces each such row that changed by its reduced form (an invertible, unit-triangular
   row operation, so the system is equivalent) for Pantelides to see and differentiate, and
   eliminates on the states to find rows that vanish: ``0 = 0`` (a redundant equation: one
   equation too few) or ``0 = c`` (contradicting equations) raise
   :class:`~acausal.errors.StructurallySingularError` naming the equations combined and the
   variables they fail to determine.

Every reduced equation records which original equations it combines, with which factors
(:class:`ReducedOrigin`). Nothing changes unless some combination involves states only or an
occurrence has a zero coefficient (the SRPV models have neither).

Parameter coefficients are treated by their values (Dymola's evaluation of parameters), so the
number of states does not depend on whether a coefficient was written as a number or as a
parameter: ``C*der(v1) - C*der(v3) = i`` and ``-C*der(v1) + C*der(v3) = -v3/R`` hide
``v3/R = i`` for every ``C``. The pivots and the cancellations are decided on the values; the
rows put into the graph are built from the expressions (a pivot ``C`` divides as the
parameter ``C``), so they stay right for other values as long as the decisions hold. Those
decisions are recorded (:attr:`LinearReduction.conditions`: a pivot that must not vanish, a
cancellation that must stay one), the code generator hands them to the problem, and a
simulation with parameter values that break one raises an error naming the parameters
(:meth:`acausal.problem.DAEProblem.check_structure`) instead of silently running a model
of another structure.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass, field
from fractions import Fraction
from math import gcd, lcm

import casadi as ca
import numpy as np

from acausal.compiler.frontend.flat import FlatEquation, FlatSystem
from acausal.compiler.gc_pause import gc_paused
from acausal.compiler.structure.bipartite import UNMATCHED
from acausal.compiler.structure.diagnostics import format_located
from acausal.compiler.structure.graph import (
    SymbolicGraph,
    check_structure,
    located_equation,
    located_variable,
)
from acausal.compiler.structure.matching import structural_rank
from acausal.compiler.symbolic.linear import analyse, depends, take
from acausal.compiler.symbolic.solve import LINEAR_CONSTANT, LINEAR_PARAMETER
from acausal.errors import Located, StructurallySingularError

ALGEBRAIC, DERIVATIVE, STATE = 0, 1, 2
_MAX_DENOMINATOR = 10**6  # reduced rows are scaled to integers when this suffices
#: Relative size below which a difference of coefficients counts as an exact cancellation:
#: coefficients are the exact rationals of floats, and decimal literals such as 0.1 and 0.3
#: are not exact multiples of each other in binary.
_CANCEL = Fraction(1, 10**12)


@dataclass
class ReducedOrigin(FlatEquation):
    """Origin of an equation replaced by a linear combination of equations.

    ``combination`` lists ``(origin, factor)`` of the original equations: the reduced residual
    is ``sum(factor * residual(origin))`` with the cancelled occurrences removed. The
    component and source line are those of the equation it replaces.
    """

    combination: tuple[tuple[FlatEquation, float], ...] = ()


@dataclass
class HiddenConstraint:
    """A combination of equations that involves state variables only.

    ``equation`` is the graph index of the equation it replaced, ``combination`` maps graph
    equation indices to their factors, ``variables`` are the states it relates.
    """

    equation: int
    combination: dict[int, Fraction]
    variables: list[int]


@dataclass
class ParameterCondition:
    """A decision of the reduction taken on parameter values: it holds for other values
    only while ``lhs`` stays nonzero (``kind == "nonzero"``: a pivot) or ``lhs`` stays equal
    to ``rhs`` (``kind == "equal"``: two terms that cancelled). ``lhs`` and ``rhs`` are
    expressions of the parameters; ``equations`` (graph indices) are the equations whose
    combination it concerns, ``variable`` the variable whose coefficient it is."""

    kind: str
    lhs: ca.SX
    rhs: ca.SX
    equations: list[int]
    variable: int


@dataclass
class LinearReduction:
    """What the pass found (for tests and reports).

    ``graph``: the graph with the hidden constraints in it (the input graph itself when
    nothing changed; the input is never changed); ``n_linear``: linear equations with
    constant or parameter coefficients; ``n_core``: those left after peeling; ``hidden``: the
    hidden constraints put into the graph; ``cleaned``: equations whose zero-coefficient
    occurrences were removed; ``conditions``: the decisions taken on parameter values that
    the graph relies on (empty when no parameter coefficient took part).
    """

    graph: SymbolicGraph | None = None
    n_linear: int = 0
    n_core: int = 0
    hidden: list[HiddenConstraint] = field(default_factory=list)
    cleaned: list[int] = field(default_factory=list)
    conditions: list[ParameterCondition] = field(default_factory=list)


def variable_categories(var_to_diff: list[int]) -> list[int]:
    """``STATE`` for variables whose derivative occurs, ``DERIVATIVE`` for derivatives that are
    not differentiated themselves, ``ALGEBRAIC`` otherwise (the pivot order of the pass)."""
    cat = [ALGEBRAIC] * len(var_to_diff)
    for d in var_to_diff:
        if d != UNMATCHED:
            cat[d] = DERIVATIVE
    for v, d in enumerate(var_to_diff):
        if d != UNMATCHED:
            cat[v] = STATE
    return cat


def _linear_rows(g: SymbolicGraph, parameters: bool = False
                 ) -> tuple[tuple[dict[int, list[int]], dict[int, list[int]]], ...]:
    """Rows with constant coefficients (graph index -> variables) and the rows whose
    occurrences are constant except for some that may have an exactly-zero coefficient;
    with ``parameters`` also the same two for constant *or parameter* coefficients (one scan
    for both).

    Parameter coefficients count only when the graph can evaluate them (its coefficient test
    knows the parameter values) and they are constant during a run (the graph builder made
    the ones that vary with time, an input or a mode variable coefficients)."""
    s = g.structure
    kinds_of = g.kinds
    linear: dict[int, list[int]] = {}
    suspect: dict[int, list[int]] = {}
    linear_p: dict[int, list[int]] = {}
    suspect_p: dict[int, list[int]] = {}
    for e in range(s.n_eqs):
        row, solv = s.incidence[e], s.solvable[e]
        kinds = [kinds_of.get((e, v)) for v in solv]
        n_const = kinds.count(LINEAR_CONSTANT)
        if n_const == len(kinds):
            if len(solv) == len(row):
                linear[e] = row
            else:
                suspect[e] = row
        if parameters and n_const + kinds.count(LINEAR_PARAMETER) == len(kinds):
            if len(solv) == len(row):
                linear_p[e] = row
            else:
                suspect_p[e] = row
    if parameters:
        return (linear, suspect), (linear_p, suspect_p)
    return ((linear, suspect),)


def _evaluates(g: SymbolicGraph) -> bool:
    """Whether ``g`` can evaluate its parameter coefficients (built with the parameter
    values, as the compiler's driver builds it)."""
    return callable(getattr(g.param_zero, "values", None))


def _parameter_coefficients(g: SymbolicGraph, core: list[int], linear: dict[int, list[int]]
                            ) -> dict[tuple[int, int], float]:
    """The values of the parameter coefficients of the ``core`` rows, from one evaluation."""
    keys = [(e, v) for e in core for v in linear[e]
            if g.solvability(e, v) == LINEAR_PARAMETER]
    if not keys:
        return {}
    vals = g.param_zero.values(ca.vertcat(*[g.coef[k] for k in keys]))
    return dict(zip(keys, vals.tolist()))


def _clean(g: SymbolicGraph, suspect: dict[int, list[int]], linear: dict[int, list[int]],
           conditions: list[ParameterCondition] | None = None
           ) -> dict[int, tuple[ca.SX, dict[int, float], dict[int, ca.SX]]]:
    """Re-analyse the suspect rows that are affine in form; those whose only other occurrences
    have a zero coefficient join ``linear``, without them. Returns their new residuals, their
    (nonzero) coefficients and, for the parameter ones, the coefficient expressions.

    A parameter coefficient (constant during a run) counts by its value when the graph can
    evaluate it: ``C*der(v)`` with ``C = 0`` is no occurrence, and the condition that ``C``
    stays zero goes to ``conditions``."""
    if not suspect:
        return {}
    # a factor that is a parameter symbol keeps a row affine
    known = g.param_zero.parameter_hashes if conditions is not None else None
    eqs = [e for e in sorted(suspect)
           if _affine(g.residuals[e], 8 * len(suspect[e]) + 32, known)]
    if not eqs:
        return {}
    cols = sorted({v for e in eqs for v in suspect[e]})
    R = ca.vertcat(*[g.residuals[e] for e in eqs])
    U = ca.vertcat(*[g.symbols[v] for v in cols])
    info = analyse(R, U, g.t)
    values = list(info.coef_const)
    exprs: dict[int, ca.SX] = {}
    if conditions is not None:
        test = g.param_zero
        cand = np.flatnonzero(~info.coef_is_const & (np.diff(info.dep_indptr) == 0) &
                              ~info.coef_time)
        if len(cand):
            col = take(info.coef_vec, cand)
            _, varying = test(col)
            modal = depends(col, test.D) if test.D.numel() else np.zeros(len(cand), bool)
            vals = test.values(col)
            for k, c, val, var, mod in zip(cand.tolist(), ca.vertsplit(col), vals.tolist(),
                                           varying.tolist(), modal.tolist()):
                if not (var or mod) and np.isfinite(val):
                    values[k] = float(val)
                    exprs[k] = c
    cleaned: dict[int, tuple[ca.SX, dict[int, float], dict[int, ca.SX]]] = {}
    for le, e in enumerate(eqs):
        row = info.rows[le]
        consts = [values[k] for _, k in row]
        if any(c is None for c in consts):
            continue
        keep = {cols[c]: val for (c, _), val in zip(row, consts) if val != 0.0}
        zero = [g.symbols[cols[c]] for (c, _), val in zip(row, consts) if val == 0.0]
        for (c, k), val in zip(row, consts):
            if val == 0.0 and k in exprs and conditions is not None:
                conditions.append(ParameterCondition("equal", exprs[k], ca.SX(0), [e],
                                                     cols[c]))
        linear[e] = list(keep)
        cleaned[e] = (ca.substitute(g.residuals[e], ca.vertcat(*zero), ca.DM.zeros(len(zero))),
                      keep, {cols[c]: exprs[k] for c, k in row
                             if k in exprs and values[k] != 0.0})
    return cleaned


def _affine(expr: ca.SX, budget: int, known: set[int] | None = None) -> bool:
    """Whether ``expr`` is built from sums, differences, negations and products or quotients
    by constants only (then a zero derivative means independence, unlike ``sign(x)``), or by
    the parameter symbols whose element hashes are in ``known``.

    A cheap test before re-analysing a row: it stops at the first other operation, or after
    ``budget`` nodes, so a long nonlinear equation costs a few node visits.
    """
    stack = [expr]
    while stack:
        budget -= 1
        if budget < 0:
            return False
        x = stack.pop()
        if x.is_symbolic() or x.is_constant():
            continue
        op = x.op()
        if op in (ca.OP_ADD, ca.OP_SUB):
            stack += [x.dep(0), x.dep(1)]
        elif op in (ca.OP_NEG, ca.OP_TWICE):
            stack.append(x.dep(0))
        elif op == ca.OP_MUL and _factor(x.dep(0), known):
            stack.append(x.dep(1))
        elif op in (ca.OP_MUL, ca.OP_DIV) and _factor(x.dep(1), known):
            stack.append(x.dep(0))
        else:
            return False
    return True


def _factor(x: ca.SX, known: set[int] | None) -> bool:
    """A constant, or a parameter symbol of ``known``."""
    return x.is_constant() or (known is not None and x.is_symbolic() and
                               x.element_hash() in known)


def _peel(linear: dict[int, list[int]], cat: list[int]) -> list[int]:
    """Drop, repeatedly, each row holding a non-state variable that no other remaining row
    holds: no combination containing it can cancel that variable. Returns the core rows.

    Each non-state variable keeps the number of remaining rows holding it and the sum of
    their indices, built with numpy from the rows at once: when the number falls to one,
    the sum is that row (a set of rows per variable, a Python object per occurrence, cost
    most of this). The variables are peeled in the same order as with the sets (a stack
    started from the variables held once, in ascending order). A row holds a variable
    once (the rows are incidence rows)."""
    if not linear:
        return []
    eqs = list(linear)
    lens = np.fromiter(map(len, linear.values()), dtype=np.int64, count=len(eqs))
    var = np.fromiter(itertools.chain.from_iterable(linear.values()), dtype=np.int64,
                      count=int(lens.sum()))
    row = np.repeat(np.asarray(eqs, dtype=np.int64), lens)
    n = len(cat)
    keep = np.asarray(cat, dtype=np.int64)[var] != STATE if len(var) else np.zeros(0, bool)
    count_a = np.bincount(var[keep], minlength=n)
    sum_a = np.bincount(var[keep], weights=row[keep], minlength=n)   # exact below 2**53
    count = count_a.tolist()
    total = sum_a.astype(np.int64).tolist()
    stack = np.flatnonzero(count_a == 1).tolist()
    removed: set[int] = set()
    while stack:
        v = stack.pop()
        if count[v] != 1:
            continue
        e = total[v]
        count[v] = 0
        total[v] = 0
        removed.add(e)
        for u in linear[e]:
            if u != v and cat[u] != STATE:
                count[u] -= 1
                total[u] -= e
                if count[u] == 1:
                    stack.append(u)
    return sorted(e for e in eqs if e not in removed)


class _Elimination:
    """Sparse exact Gaussian elimination over rows ``{variable: Fraction}`` that keeps, for
    every row, its combination of the original rows.

    ``syms`` gives, for the entries whose coefficient is a parameter expression, that
    expression (the Fraction is its value): the elimination decides on the values and
    carries the expressions along (``self.syms``, ``self.comb_syms``; an entry without one is
    its number), recording in ``self.conditions`` each decision a parameter took part in."""

    def __init__(self, rows: dict[int, dict[int, Fraction]],
                 syms: dict[int, dict[int, ca.SX]] | None = None) -> None:
        self.rows = rows
        self.comb: dict[int, dict[int, Fraction]] = {e: {e: Fraction(1)} for e in rows}
        self.syms: dict[int, dict[int, ca.SX]] = {e: dict((syms or {}).get(e, {}))
                                                  for e in rows}
        self.comb_syms: dict[int, dict[int, ca.SX]] = {e: {} for e in rows}
        self.conditions: list[ParameterCondition] = []
        self.col: dict[int, set[int]] = {}
        for e, row in rows.items():
            for v in row:
                self.col.setdefault(v, set()).add(e)
        self.zero = sorted(e for e, row in rows.items() if not row)  # vanished rows
        for e in self.zero:
            del self.rows[e]

    def run(self, pivot_vars: set[int], key: list[int], jordan: bool = False) -> list[int]:
        """Eliminate the columns in ``pivot_vars`` (fewest occurrences first within the same
        ``key``); returns the pivot rows, which are retired from the active set. With
        ``jordan`` the pivot rows stay and are reduced by the later pivots as well
        (Gauss-Jordan: the rows end in reduced row-echelon form)."""
        heap = [(key[v], len(self.col[v]), v) for v in sorted(pivot_vars) if v in self.col]
        heapq.heapify(heap)
        pivots: list[int] = []
        pivoted: set[int] = set()
        while heap:
            k, n, v = heapq.heappop(heap)
            rows = self.col.get(v, set())
            cand = rows - pivoted
            if not cand:
                continue
            if len(rows) != n:
                heapq.heappush(heap, (k, len(rows), v))
                continue
            p = min(cand, key=lambda e: (len(self.rows[e]), e))
            prow, pcomb = self.rows[p], self.comb[p]
            psym, pcsym = self.syms[p], self.comb_syms[p]
            if v in psym:
                self.conditions.append(ParameterCondition("nonzero", psym[v], ca.SX(0),
                                                          sorted(pcomb), v))
            touched: set[int] = set(prow)
            for r in sorted(rows - {p}):
                row, comb = self.rows[r], self.comb[r]
                rsym, rcsym = self.syms[r], self.comb_syms[r]
                f = row[v] / prow[v]
                fs = _sym(rsym, row, v) / _sym(psym, prow, v) \
                    if v in rsym or v in psym else None
                for u, a in prow.items():
                    old = row.get(u, 0)
                    c = old - f * a
                    if c and abs(c) <= _CANCEL * abs(old):
                        c = 0  # what is left of 0.3 - 3 * 0.1: the literals meant zero
                    cs = None
                    if fs is not None or u in psym or u in rsym:
                        lhs = _sym(rsym, row, u)
                        rhs = (fs if fs is not None else ca.SX(float(f))) * _sym(psym, prow, u)
                        cs = lhs - rhs
                        if not c and not cs.is_zero():  # cancelled on the values
                            self.conditions.append(ParameterCondition(
                                "equal", lhs, rhs, sorted(set(comb) | set(pcomb)), u))
                    if c:
                        if u not in row:
                            self.col[u].add(r)
                        row[u] = c
                        if cs is not None:
                            rsym[u] = cs
                        else:
                            rsym.pop(u, None)
                    else:
                        del row[u]
                        rsym.pop(u, None)
                        self.col[u].discard(r)
                for i, a in pcomb.items():
                    c = comb.get(i, 0) - f * a
                    if fs is not None or i in pcsym or i in rcsym:
                        cs = _sym(rcsym, comb, i) - (fs if fs is not None else
                                                     ca.SX(float(f))) * _sym(pcsym, pcomb, i)
                    else:
                        cs = None
                    if c:
                        comb[i] = c
                        if cs is not None:
                            rcsym[i] = cs
                        else:
                            rcsym.pop(i, None)
                    else:
                        del comb[i]
                        rcsym.pop(i, None)
                if not row:
                    self.zero.append(r)
                    del self.rows[r]
            pivots.append(p)
            if jordan:
                pivoted.add(p)
                continue
            for u in prow:
                self.col[u].discard(p)
            del self.rows[p]
            for u in touched:
                if u in pivot_vars and u != v and self.col[u]:
                    heapq.heappush(heap, (key[u], len(self.col[u]), u))
        return pivots


def _sym(syms: dict[int, ca.SX], row: dict[int, Fraction], k: int) -> ca.SX:
    """Entry ``k`` of a row as an expression: its parameter expression, or its number."""
    s = syms.get(k)
    return s if s is not None else ca.SX(float(row.get(k, 0)))


def _primitive(row: dict[int, Fraction], comb: dict[int, Fraction]
               ) -> tuple[dict[int, Fraction], dict[int, Fraction]]:
    """Scale a reduced row (and its combination) to coprime integers when the denominators
    are small, with a positive first coefficient, so that printed equations read well."""
    den = 1
    for c in row.values():
        den = lcm(den, c.denominator)
        if den > _MAX_DENOMINATOR:
            return row, comb
    num = 0
    for c in row.values():
        num = gcd(num, (c * den).numerator)
    scale = Fraction(den, num or 1)
    if row[min(row)] < 0:
        scale = -scale
    return ({v: c * scale for v, c in row.items()}, {e: c * scale for e, c in comb.items()})


def _offsets(g: SymbolicGraph, eqs: list[int]) -> dict[int, ca.SX]:
    """The residuals of ``eqs`` at zero unknowns (what is left of parameters and time), from
    one substitution for all of them."""
    if not eqs:
        return {}
    vs = sorted({v for e in eqs for v in g.structure.incidence[e]})
    R = ca.vertcat(*[g.residuals[e] for e in eqs])
    if vs:
        R = ca.substitute(R, ca.vertcat(*[g.symbols[v] for v in vs]), ca.DM.zeros(len(vs)))
    return dict(zip(eqs, ca.vertsplit(R)))


def _combine(comb: dict[int, Fraction], offsets: dict[int, ca.SX]) -> ca.SX:
    """``sum(factor * offset)`` over a combination, skipping zero offsets."""
    off = ca.SX(0)
    for e in sorted(comb):
        o = offsets[e]
        if not (o.is_constant() and float(o) == 0.0):
            off = off + float(comb[e]) * o
    return off


def _pass(g: SymbolicGraph, cat: list[int], parameters: bool,
          rows: tuple[dict[int, list[int]], dict[int, list[int]]]):
    """One elimination: on the constant-coefficient rows, or with ``parameters`` on the rows
    with constant or parameter coefficients (by their values). Returns the linear rows, the
    cleaned rows, the core, the rows to replace (and their parameter expressions), the rows
    that vanished, the elimination and whether the values hide a singularity (the numerical
    rank of the core in its non-state variables is below the structural rank)."""
    s = g.structure
    linear, suspect = dict(rows[0]), rows[1]
    conditions: list[ParameterCondition] = []
    cleaned = _clean(g, suspect, linear, conditions if parameters else None)
    # a constant Jacobian makes a row affine only without jumps (x + floor(x) is not)
    core = [e for e in _peel(linear, cat) if e in cleaned or g.residuals[e].is_smooth()]
    replace: dict[int, tuple[dict[int, Fraction], dict[int, Fraction]]] = {}
    exprs: dict[int, tuple[dict[int, ca.SX], dict[int, ca.SX]]] = {}
    zero: list[int] = []
    elim = _Elimination({})
    hidden = False
    if core:
        pvals = _parameter_coefficients(g, core, linear) if parameters else {}
        rows = {e: {v: Fraction(pvals[(e, v)] if (e, v) in pvals else
                                _coef(g, e, v, cleaned)) for v in linear[e]} for e in core}
        syms: dict[int, dict[int, ca.SX]] = {}
        for (e, v) in pvals:
            syms.setdefault(e, {})[v] = g.coef[(e, v)]
        for e in core:
            if e in cleaned and cleaned[e][2]:
                syms.setdefault(e, {}).update(cleaned[e][2])
        elim = _Elimination(rows, syms)
        non_state = {v for e in core for v in linear[e] if cat[v] != STATE}
        pivots = elim.run(non_state, cat)
        if parameters:
            col = {v: k for k, v in enumerate(sorted({v for e in core for v in
                                                      s.incidence[e] if cat[v] != STATE}))}
            rank = structural_rank([[col[v] for v in s.incidence[e] if v in col]
                                    for e in core], len(col))
            hidden = len(pivots) < rank
        zero += elim.zero
        # the state-only rows in reduced row-echelon form: rows that vanish show a rank
        # defect, and the structure of the others tells state selection which states are
        # really independent (x1 + x2 = 0, x0 - x1 - x2 = 0 becomes x0 = 0: x0 cannot be
        # a state although a structural matching would let it be one)
        elim.zero = []
        elim.run({v for row in elim.rows.values() for v in row}, [0] * s.n_vars, jordan=True)
        zero += elim.zero
        for e in sorted(elim.rows):
            if len(elim.comb[e]) > 1:  # changed by the elimination: only states are left
                if elim.syms[e] or elim.comb_syms[e]:  # parameter expressions: as they are
                    replace[e] = (dict(elim.rows[e]), dict(elim.comb[e]))
                    exprs[e] = (dict(elim.syms[e]), dict(elim.comb_syms[e]))
                else:
                    replace[e] = _primitive(dict(elim.rows[e]), dict(elim.comb[e]))
    elim.conditions = conditions + _relevant(elim.conditions, replace, zero)
    return linear, cleaned, core, replace, exprs, zero, elim, hidden


@gc_paused
def reduce_linear(g: SymbolicGraph, flat: FlatSystem) -> LinearReduction:
    """Find hidden linear constraints; return them with a new graph that holds them
    (``result.graph``; ``g`` is left as it was).

    Raises
    ------
    StructurallySingularError
        When a combination of equations reduces to ``0 = 0`` or ``0 = c``. Before changing
        anything the structural check runs: a structurally singular system gets its
        diagnosis, on the equations as written (it runs only when there is something to do).
    """
    s = g.structure
    cat = variable_categories(s.var_to_diff)
    # constant coefficients only, then (when the graph can evaluate them) parameter
    # coefficients by their values: the second pass is kept only where the values hide a
    # singularity the structure does not show, so a model whose parameter coefficients hide
    # nothing keeps the graph of the constant pass, blocks and all
    scanned = _linear_rows(g, _evaluates(g))
    linear, cleaned, core, replace, exprs, zero, elim, _ = _pass(g, cat, False, scanned[0])
    conditions: list[ParameterCondition] = []
    if len(scanned) > 1 and (len(scanned[1][0]) > len(scanned[0][0]) or
                             len(scanned[1][1]) > len(scanned[0][1])):
        with_params = _pass(g, cat, True, scanned[1])
        if with_params[7]:
            linear, cleaned, core, replace, exprs, zero, elim, _ = with_params
            conditions = elim.conditions
    result = LinearReduction(graph=g, n_linear=len(linear), cleaned=sorted(cleaned),
                             n_core=len(core), conditions=conditions)
    if zero or replace or cleaned:
        # a structurally singular system gets the structural diagnosis, on its own equations
        check_structure(g, flat)
    if zero:
        _raise_dependent(g, flat, elim.comb[zero[0]], linear)
    if not (replace or cleaned):
        return result
    g = result.graph = g.copy()
    _replace_all(g, replace, exprs)
    result.hidden = [HiddenConstraint(e, replace[e][1], sorted(replace[e][0]))
                     for e in sorted(replace)]
    for e in sorted(cleaned):  # cleaned rows change even when they take part in no combination
        if e not in replace:
            _set_row(g, e, cleaned[e][0], g.origins[e], cleaned[e][1], cleaned[e][2])
    return result


def _coef(g: SymbolicGraph, e: int, v: int,
          cleaned: dict[int, tuple[ca.SX, dict[int, float]]]) -> float:
    if e in cleaned:
        return cleaned[e][1][v]
    return g.coefficient(e, v)


def _set_row(g: SymbolicGraph, e: int, residual: ca.SX, origin: FlatEquation,
             coefs: dict[int, float], exprs: dict[int, ca.SX] | None = None) -> None:
    """Put a linear row into ``g`` (the pass's own copy) and its structure: constant
    coefficients ``coefs``, or for the variables in ``exprs`` a parameter coefficient."""
    s = g.structure
    for v in s.incidence[e]:
        g.coef.pop((e, v), None)
        g.kinds.pop((e, v), None)
        g.coef_deps.pop((e, v), None)
    vs = sorted(coefs)
    s.incidence[e] = vs
    s.solvable[e] = list(vs)
    for v in vs:
        if exprs and v in exprs:
            g.coef[(e, v)] = exprs[v]
            g.kinds[(e, v)] = LINEAR_PARAMETER
        else:
            g.coef[(e, v)] = ca.SX(coefs[v])
            g.kinds[(e, v)] = LINEAR_CONSTANT
    g.residuals[e] = residual
    g.origins[e] = origin
    s.eq_names[e] = f"{origin.lhs} == {origin.rhs}"


def _replace_all(g: SymbolicGraph,
                 replace: dict[int, tuple[dict[int, Fraction], dict[int, Fraction]]],
                 exprs: dict[int, tuple[dict[int, ca.SX], dict[int, ca.SX]]] | None = None
                 ) -> None:
    """Replace each equation ``e`` of ``replace`` by its combination of equations (reduced to
    its row), all in two sparse products (CasADi's per-operation cost is high); the rows with
    parameter expressions (``exprs``) are summed term by term from those expressions."""
    exprs = exprs or {}
    eqs = sorted(replace)
    if not eqs:
        return
    used = sorted({i for e in eqs for i in replace[e][1]})
    # offsets from the unmodified residuals (a combination reads its pivot rows)
    off = _offsets(g, used)
    for e in [e for e in eqs if e in exprs]:
        row, comb = replace[e]
        rsym, csym = exprs[e]
        lhs = ca.SX(0)
        for v in sorted(row):
            lhs = lhs + _sym(rsym, row, v) * g.symbols[v]
        rhs = ca.SX(0)
        for i in sorted(comb):
            rhs = rhs - _sym(csym, comb, i) * off[i]
        o = g.origins[e]
        origin = ReducedOrigin(lhs, rhs, o.component, o.source, o.cls, "reduced",
                               f"combination of {len(comb)} equations",
                               tuple((g.origins[i], float(comb[i])) for i in sorted(comb)))
        _set_row(g, e, lhs - rhs, origin, {v: float(c) for v, c in row.items()}, rsym)
    eqs = [e for e in eqs if e not in exprs]
    if not eqs:
        return
    vs = sorted({v for e in eqs for v in replace[e][0]})
    col_v = {v: k for k, v in enumerate(vs)}
    col_i = {i: k for k, i in enumerate(used)}
    rr, rc, rv, cr, cc, cv = [], [], [], [], [], []
    for k, e in enumerate(eqs):
        row, comb = replace[e]
        for v, c in row.items():
            rr.append(k)
            rc.append(col_v[v])
            rv.append(float(c))
        for i, c in comb.items():
            cr.append(k)
            cc.append(col_i[i])
            cv.append(float(c))
    A = ca.DM.triplet(rr, rc, ca.DM(rv), len(eqs), len(vs))
    C = ca.DM.triplet(cr, cc, ca.DM(cv), len(eqs), len(used))
    lhs = ca.vertsplit(ca.mtimes(A, ca.vertcat(*[g.symbols[v] for v in vs])))
    rhs = ca.vertsplit(-ca.mtimes(C, ca.vertcat(*[off[i] for i in used])))
    for k, e in enumerate(eqs):
        row, comb = replace[e]
        o = g.origins[e]
        origin = ReducedOrigin(lhs[k], rhs[k], o.component, o.source, o.cls, "reduced",
                               f"combination of {len(comb)} equations",
                               tuple((g.origins[i], float(comb[i])) for i in sorted(comb)))
        _set_row(g, e, lhs[k] - rhs[k], origin, {v: float(c) for v, c in row.items()})


def _relevant(conditions: list[ParameterCondition],
              replace: dict[int, tuple[dict[int, Fraction], dict[int, Fraction]]],
              zero: list[int]) -> list[ParameterCondition]:
    """The conditions the result depends on: only when the reduction changes the graph (a
    reduced row replaced, or a dependency found) do its decisions matter."""
    if not (replace or zero):
        return []
    return [c for c in conditions if not (c.lhs.is_constant() and c.rhs.is_constant())]


def _raise_dependent(g: SymbolicGraph, flat: FlatSystem, comb: dict[int, Fraction],
                     linear: dict[int, list[int]]) -> None:
    """Report equations whose combination ``comb`` vanishes: redundant or contradicting."""
    s = g.structure
    eqs = sorted(comb)
    off = ca.simplify(_combine(comb, _offsets(g, sorted(comb))))
    cat = variable_categories(s.var_to_diff)
    vars_ = sorted({v for i in eqs for v in linear[i]})
    under = [v for v in vars_ if cat[v] != STATE] or vars_
    extra: list[Located] = [located_equation(g, i) for i in eqs]
    factors = " + ".join(f"{_num(comb[i])}·[{k + 1}]" for k, i in enumerate(eqs))
    numbered = [Located(f"[{k + 1}] {loc.name}", loc.component, loc.source)
                for k, loc in enumerate(extra)]
    if off.is_zero():
        head = (f"The model is singular although structurally regular: {len(eqs)} equations "
                f"are linearly dependent ({factors} reduces to 0 = 0), so one of them is "
                "redundant and one equation is missing.")
        lines = [head, "Redundant: one of these equations is a linear combination of the "
                 "others:", format_located(numbered, 24),
                 "Under-determined: they fail to determine one of these variables:",
                 format_located([located_variable(g, v) for v in under], 24)]
    else:
        head = (f"The model is singular although structurally regular: {len(eqs)} equations "
                f"are inconsistent ({factors} reduces to 0 = {off}, which is not zero), so "
                "they contradict each other.")
        lines = [head, "Conflicting equations:", format_located(numbered, 24),
                 "They are meant to determine one of these variables:",
                 format_located([located_variable(g, v) for v in under], 24)]
    raise StructurallySingularError(
        "\n".join(lines), system="model", n_equations=s.n_eqs,
        n_unknowns=sum(1 for v, r in enumerate(s.roots()) if r == v), extra_equations=extra,
        underdetermined_variables=[located_variable(g, v) for v in under],
        unconnected=list(flat.unconnected))


def _num(c: Fraction) -> str:
    return str(c.numerator) if c.denominator == 1 else f"({c})"
