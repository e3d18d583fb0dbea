"""Alias elimination: remove ``a = b``, ``a = -b``, ``a = constant`` and parameter-only equations.

Each round takes one sparsity pattern of the equations the previous round changed, and the
coefficients and offsets of those with one or two unknowns from one vectorised Jacobian (see
:mod:`.linear`); the alias rows form groups as a spanning forest taken in row order (what a
union-find over the rows in order builds, in two ``scipy.sparse.csgraph`` calls instead of a
Python loop per row), each group keeps one representative, and the other members are
replaced by ``±representative`` in one ``substitute`` call over the residual vector. A
variable determined by a parameter-only equation (``x = 2*p``) becomes that expression.
Eliminations can enable further ones (``r.v = r.p.v - r.n.v`` becomes an alias once
``r.n.v = 0`` is known), so rounds repeat until nothing changes. The residuals stay one
CasADi column throughout: a Python-level CasADi call per equation would cost more than all
the symbolic work.

Error messages need to know which equations elimination made disappear into a remaining one
(two parallel voltage sources leave only ``0 = V1 - V2``): :class:`Provenance` records the
equation of each union and each constant, and :meth:`AliasResult.sources` traces them back.

Equations involving derivatives ``der(x)`` are never used as aliases: ``der(s) = v`` stays an
equation so that ``v`` can remain a state under its own name. Every eliminated name stays
readable: :attr:`AliasResult.eliminated` maps it to its expression.

Representative choice, deterministic: a variable whose derivative appears, then one with a
fixed start value, then one with a given start value, then a declared model variable over a
connector variable, then the shorter path, then declaration order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import repeat

import casadi as ca
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

from acausal.compiler.frontend.flat import FlatEquation, FlatSystem, FlatVariable
from acausal.compiler.symbolic.linear import (
    LinearInfo,
    analyse,
    column,
    constant_values,
    sparsity,
    take,
    unique,
)


class _Entries:
    """A column whose entries are made separate SX objects on first request, all at once
    (one ``vertsplit``): the eliminated expressions are mostly used as the whole column
    (:meth:`AliasResult.eliminated_vector`), and splitting 10^5 of them costs a tenth of a
    second that only a report reading one of them needs."""

    __slots__ = ("column", "_split")

    def __init__(self, column: ca.SX) -> None:
        self.column = column
        self._split: list[ca.SX] | None = None

    def entry(self, k: int) -> ca.SX:
        if self._split is None:
            self._split = ca.vertsplit(self.column) if self.column.numel() else []
        return self._split[k]


class Eliminated:
    """An eliminated variable: its expression in the remaining unknowns and parameters.

    ``Eliminated(variable, expr, kind, equation=None)``; ``kind`` is one of ``alias``,
    ``negated_alias``, ``constant``, ``parameter``. The elimination makes its entries
    from the column of its expressions (``expr`` is read from that column when first
    asked for); assigning ``expr`` detaches an entry from it.
    """

    __slots__ = ("variable", "_expr", "kind", "equation", "_column", "_k")

    def __init__(self, variable: FlatVariable, expr: ca.SX | None, kind: str,
                 equation: FlatEquation | None = None, _column: _Entries | None = None,
                 _k: int = -1) -> None:
        self.variable = variable
        self._expr = expr
        self.kind = kind
        self.equation = equation
        self._column = _column
        self._k = _k

    @property
    def expr(self) -> ca.SX:
        """The expression of the variable in the remaining unknowns and parameters."""
        if self._expr is None and self._column is not None:
            self._expr = self._column.entry(self._k)
        return self._expr

    @expr.setter
    def expr(self, value: ca.SX) -> None:
        self._expr = value
        self._column = None

    @property
    def from_column(self) -> bool:
        """Whether ``expr`` is still the entry of the elimination's column."""
        return self._column is not None

    def __repr__(self) -> str:
        return (f"Eliminated(variable={self.variable!r}, expr={self.expr!r}, "
                f"kind={self.kind!r}, equation={self.equation!r})")


@dataclass
class ReducedEquation:
    """An equation of the reduced system: its residual after substitution and its origin."""

    residual: ca.SX
    origin: FlatEquation


class Provenance:
    """Which original equations alias elimination substituted into an equation.

    Recorded cheaply while eliminating (the equation of every union, the equation fixing
    every constant group, the round of every eliminated variable); the explanation itself is
    only worked out when an error message needs it (:meth:`sources`).
    """

    def __init__(self, equations: list[FlatEquation], variables: list[FlatVariable]) -> None:
        self.equations = equations
        self.variables = variables
        self.round_of: dict[int, int] = {}          # eliminated variable -> round
        self.edges: list[list[tuple[int, int, int]]] = []  # per round: (a, b, equation)
        self.const_eq: list[dict[int, int]] = []    # per round: variable -> equation fixing it
        self.der_base: dict[int, int] = {}          # eliminated der(m) -> m
        self._adjacency: dict[int, dict[int, list[tuple[int, int]]]] = {}
        self._var_index: dict[str, int] | None = None
        self._eq_index: dict[int, int] | None = None

    def _vars_of(self, e: int) -> list[int]:
        if self._var_index is None:
            self._var_index = {v.name: i for i, v in enumerate(self.variables)}
        names = (s.name() for s in ca.symvar(self.equations[e].residual))
        return [self._var_index[n] for n in names if n in self._var_index]

    def _path(self, x: int, r: int) -> tuple[list[int], int | None]:
        """Equations linking ``x`` to its representative in round ``r`` (breadth first over
        that round's alias equations), and the representative (None: a constant group)."""
        adj = self._adjacency.get(r)
        if adj is None:
            adj = self._adjacency[r] = {}
            for a, b, e in self.edges[r]:
                adj.setdefault(a, []).append((b, e))
                adj.setdefault(b, []).append((a, e))
        const = self.const_eq[r]
        parent: dict[int, tuple[int, int] | None] = {x: None}
        queue = [x]
        for y in queue:
            if y in const or self.round_of.get(y) != r:
                path = [const[y]] if y in const else []
                z = y
                while parent[z] is not None:
                    z, e = parent[z]
                    path.append(e)
                return path, (None if y in const else y)
            for z, e in adj.get(y, ()):
                if z not in parent:
                    parent[z] = (y, e)
                    queue.append(z)
        return [], None

    def sources(self, eq: FlatEquation) -> list[FlatEquation]:
        """The original equations substituted (directly or through others) into ``eq``,
        nearest first; empty if ``eq`` did not come through alias elimination."""
        if self._eq_index is None:
            self._eq_index = {id(o): i for i, o in enumerate(self.equations)}
        start = self._eq_index.get(id(eq))
        if start is None:
            return []
        seen_eq = {start}
        seen_var: set[int] = set()
        order: list[int] = []
        queue: list[tuple[int, int | None]] = [(start, None)]
        for e, bound in queue:
            for x in self._vars_of(e):
                while x in self.round_of and x not in seen_var:
                    r = self.round_of[x]
                    if bound is not None and r >= bound:
                        break
                    seen_var.add(x)
                    if x in self.der_base:
                        x = self.der_base[x]
                        continue
                    path, rep = self._path(x, r)
                    for e2 in path:
                        if e2 not in seen_eq:
                            seen_eq.add(e2)
                            order.append(e2)
                            queue.append((e2, r))
                    if rep is None:
                        break
                    x = rep
        order.sort(key=lambda i: self.equations[i].kind != "equation")
        return [self.equations[i] for i in order]


@dataclass
class AliasResult:
    """The system after alias elimination."""

    variables: list[FlatVariable]
    equations: list[ReducedEquation]
    eliminated: dict[str, Eliminated] = field(default_factory=dict)
    initial_equations: list[ReducedEquation] = field(default_factory=list)
    rounds: int = 0
    _vector: ca.SX | None = field(default=None, repr=False, compare=False)
    provenance: Provenance | None = field(default=None, repr=False, compare=False)
    _eliminated_vector: tuple[ca.SX, list[Eliminated]] | None = field(default=None,
                                                                      repr=False,
                                                                      compare=False)
    _unknowns: ca.SX | None = field(default=None, repr=False, compare=False)
    _incidence: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False,
                                                            compare=False)

    def eliminated_vector(self) -> ca.SX:
        """The expressions of :attr:`eliminated` as one column, in its order: the column the
        elimination built them from (one object instead of a conversion of every entry
        between Python and CasADi), unless the entries were changed since."""
        kept = self._eliminated_vector
        values = list(self.eliminated.values())
        if kept is not None and len(kept[1]) == len(values) and all(
                e is x and x.from_column for e, x in zip(values, kept[1])):
            return kept[0]
        return column([e.expr for e in values])

    def sources(self, eq: FlatEquation) -> list[FlatEquation]:
        """The original equations alias elimination substituted into the equation ``eq``
        (an origin of :attr:`equations`), for error messages; see :class:`Provenance`."""
        return self.provenance.sources(eq) if self.provenance is not None else []

    def residual_vector(self) -> ca.SX:
        """The residuals of :attr:`equations` as one column (kept from the elimination,
        which had them in that form, unless the equation list was changed since)."""
        v = self._vector
        if v is not None and v.numel() == len(self.equations):
            return v
        return column([e.residual for e in self.equations])

    def unknown_vector(self) -> ca.SX:
        """The symbols of :attr:`variables` as one column (taken from the column the
        elimination worked on: a ``vertcat`` of every symbol costs microseconds each)."""
        u = self._unknowns
        if u is not None and u.numel() == len(self.variables):
            return u
        return column([v.symbol for v in self.variables])

    def incidence(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The CSR incidence (row pointer, columns) of :meth:`residual_vector` in
        :meth:`unknown_vector`, what :func:`~acausal.compiler.symbolic.linear.sparsity`
        would compute, as the elimination last computed it; None when it has none that is
        current (or the equations or variables were changed since)."""
        inc = self._incidence
        if (inc is None or self._vector is None or len(inc[0]) != len(self.equations) + 1
                or self._vector.numel() != len(self.equations)
                or self._unknowns is None or self._unknowns.numel() != len(self.variables)):
            return None
        return inc

    @property
    def n_alias(self) -> int:
        return len(self.eliminated)

    def __str__(self) -> str:
        lines = [f"AliasResult: {len(self.variables)} unknowns, {len(self.equations)} "
                 f"equations, {self.n_alias} eliminated in {self.rounds} round(s)"]
        lines += [f"  {name} = {e.expr}" for name, e in list(self.eliminated.items())[:40]]
        if self.n_alias > 40:
            lines.append(f"  ... and {self.n_alias - 40} more")
        return "\n".join(lines)


def _rep_key(v: FlatVariable, has_der: bool, order: int) -> tuple:
    """The representative order of a variable (smallest first): derivative appears, fixed
    start, given start, declared model variable, fewer dots, declaration order."""
    return (0 if has_der else 1, 0 if v.fixed else 1, 0 if v.start_given else 1,
            0 if v.kind == "variable" else 1, v.name.count("."), order)


class _RepKeys:
    """:func:`_rep_key` (without the order) of every variable as rows of one integer array,
    read once per variable instead of once per group member and round, and kept current
    as elimination creates derivatives and representatives inherit start values."""

    def __init__(self, variables: list[FlatVariable], der_of: dict[str, str]) -> None:
        n = len(variables)
        self.table = np.ones((n, 5), dtype=np.int64)
        self.table[:, 0] = [0 if v.name in der_of else 1 for v in variables]
        self.table[:, 1] = [0 if v.fixed else 1 for v in variables]
        self.table[:, 2] = [0 if v.start_given else 1 for v in variables]
        self.table[:, 3] = [0 if v.kind == "variable" else 1 for v in variables]
        self.table[:, 4] = [v.name.count(".") for v in variables]

    def append(self, v: FlatVariable, has_der: bool) -> None:
        row = np.array([_rep_key(v, has_der, 0)[:5]], dtype=np.int64)
        self.table = np.concatenate((self.table, row))

    def has_derivative(self, i: int) -> None:
        self.table[i, 0] = 0

    def start_given(self, i: int) -> None:
        self.table[i, 2] = 0


@dataclass
class _Round:
    """What one round eliminated: global variable indices, kinds, source equations and the
    expressions (one SX column, resolved to remaining unknowns at the end)."""

    var: list[int]
    kind: list[str]
    eq: list[int | None]
    exprs: ca.SX


def eliminate_aliases(flat: FlatSystem, *, enabled: bool = True) -> AliasResult:
    """Run alias elimination on a flat system (``enabled=False`` only copies it).

    Each round analyses only the equations that the previous round changed, w.r.t. only the
    unknowns they can contain: one sparsity pattern, coefficients and offsets of the rows of
    one or two unknowns, and one vectorised ``substitute`` of the eliminated variables.
    """
    variables = list(flat.variables)
    by_name = {v.name: i for i, v in enumerate(variables)}
    der_of: dict[str, str] = {v.derivative_of: v.name for v in variables
                              if v.kind == "derivative" and v.derivative_of}
    origins = list(flat.equations)
    R = flat.residuals() if origins else ca.SX(0, 1)
    U_all = column([v.symbol for v in variables])
    n_e = len(origins)
    alive_v = np.ones(len(variables), dtype=bool)
    # the derivative variable of each variable (-1: none), for the propagation to der()
    der_ix = np.full(len(variables), -1, dtype=np.int64)
    for base, dname in der_of.items():
        if base in by_name:
            der_ix[by_name[base]] = by_name[dname]
    alive_e = np.ones(n_e, dtype=bool)
    is_der = [v.kind == "derivative" for v in variables]
    rounds_done: list[_Round] = []
    rounds = 0
    t = flat.time
    # last known incidence (COO) of every analysed equation: only equations touched by the
    # last round's substitutions can have become simple, and only those are re-analysed
    inc_e = np.zeros(0, dtype=np.int64)
    inc_v = np.zeros(0, dtype=np.int64)
    dirty = np.arange(n_e)
    vidx = np.arange(len(variables))
    prov = Provenance(origins, variables)
    keys = _RepKeys(variables, der_of)
    current = False   # whether inc_e/inc_v is the incidence of the equations as they are
    while enabled and len(dirty) and len(vidx):
        rounds += 1
        eidx = dirty
        # the first round looks at everything: the columns themselves, not copies
        U = U_all if len(vidx) == U_all.numel() else take(U_all, vidx)
        Rd = R if len(eidx) == n_e else take(R, eidx)
        indptr, cols = sparsity(Rd, U)
        deg = np.diff(indptr)
        keep = ~_mask(eidx, n_e)[inc_e]
        inc_e = np.concatenate((inc_e[keep], np.repeat(eidx, deg)))
        inc_v = np.concatenate((inc_v[keep], vidx[cols]))
        current = True
        small = (deg == 1) | (deg == 2)
        cand = np.flatnonzero(small)
        if not len(cand):
            break
        in_cand = np.repeat(small, deg)
        # the candidates' incidence is a part of the one just computed (in the columns of
        # U: the unknowns of each chunk of their Jacobian are taken from it alike)
        cpat = (np.concatenate(([0], np.cumsum(deg[cand]))).astype(np.int64),
                cols[in_cand].astype(np.int64))
        info = analyse(take(Rd, cand), U, t, pattern=cpat)
        gvar = vidx[info.cols]                  # global variable of each candidate nonzero
        geq = eidx[cand]                          # global equation of each candidate row
        alias_rows, const_eq, values = _classify(info, gvar, np.array(is_der, dtype=bool))
        r_now = len(rounds_done)
        prov.const_eq.append({})
        used_eq, new_var, new_kind, new_eq, from_val, from_var = _groups(
            alias_rows, const_eq, variables, keys, geq, prov.const_eq[r_now])
        u = alias_rows[4]
        prov.edges.append(list(zip(alias_rows[1][u].tolist(), alias_rows[2][u].tolist(),
                                   geq[alias_rows[0][u]].tolist())))
        p = info.indptr
        zero: list[int] = []                           # positions eliminated as 0
        if not new_var:
            break
        # keep the equation origin of each alias for reports
        eq_for_var: dict[int, int] = {}
        if used_eq:  # the first used row (in row order) of each variable, vectorised
            rows = np.array(sorted(used_eq), dtype=np.int64)
            lens = p[rows + 1] - p[rows]
            starts = np.repeat(p[rows] - np.cumsum(lens) + lens, lens)
            nz = starts + np.arange(int(lens.sum()))
            row_of = np.repeat(rows, lens)
            var_of = gvar[nz]
            _, first = np.unique(var_of, return_index=True)
            eq_for_var = dict(zip(var_of[first].tolist(), row_of[first].tolist()))
        src = [int(geq[le]) if le is not None else
               (int(geq[eq_for_var[a]]) if a in eq_for_var else None)
               for a, le in zip(new_var, new_eq)]
        # derivative propagation: der(m) = s * der(rep) (created if missing), or 0 for constants
        d_of = der_ix[np.asarray(new_var, dtype=np.int64)]
        hits = np.flatnonzero(d_of >= 0)
        hits = hits[alive_v[d_of[hits]]].tolist()   # members whose derivative remains
        alias_of = {pos: (rep, s) for pos, rep, s in from_var} if hits else {}
        created: list[ca.SX] = []
        for pos in hits:
            d = int(d_of[pos])
            prov.der_base[d] = new_var[pos]
            if pos not in alias_of:
                zero.append(len(new_var))
                new_kind.append("constant")
            else:
                rep, s = alias_of[pos]
                rep_name = variables[rep].name
                if rep_name not in der_of:
                    rv = variables[rep]
                    dv = FlatVariable(f"der({rep_name})", ca.SX.sym(f"der({rep_name})"),
                                      "derivative", rv.component, rv.source,
                                      derivative_of=rep_name)
                    variables.append(dv)
                    alive_v = np.append(alive_v, True)
                    der_ix = np.append(der_ix, -1)
                    der_ix[rep] = len(variables) - 1
                    is_der.append(True)
                    by_name[dv.name] = len(variables) - 1
                    keys.append(dv, dv.name in der_of)
                    der_of[rep_name] = dv.name
                    keys.has_derivative(rep)
                    created.append(dv.symbol)
                from_var.append((len(new_var), by_name[der_of[rep_name]], s))
                new_kind.append("alias" if s > 0 else "negated_alias")
            new_var.append(d)
            src.append(None)
        if created:
            U_all = ca.vertcat(U_all, *created)
        # the eliminated expressions as one column, in the order of new_var
        parts, order = [], []
        if from_val:
            pos_, j_, s_ = zip(*from_val)
            cvals = ca.DM(s_) * take(values, j_)
            for q, c in zip(pos_, constant_values(cvals)[0].tolist()):
                new_kind[q] = "constant" if c else "parameter"
            parts.append(cvals)
            order.extend(pos_)
        if from_var:
            pos_, v_, s_ = zip(*from_var)
            parts.append(ca.DM(s_) * take(U_all, v_))
            order.extend(pos_)
        if zero:
            parts.append(ca.SX(ca.DM.zeros(len(zero), 1)))
            order.extend(zero)
        at = np.empty(len(new_var), dtype=np.int64)
        at[order] = np.arange(len(order))
        exprs = take(ca.vertcat(*parts), at)
        rounds_done.append(_Round(new_var, new_kind, src, exprs))
        alive_v[new_var] = False
        prov.round_of.update(dict.fromkeys(new_var, r_now))
        if used_eq:
            alive_e[geq[np.fromiter(used_eq, dtype=np.int64, count=len(used_eq))]] = False
        # substitute into the remaining equations that contain an eliminated variable; only
        # these can have become simple, and only their unknowns need to be looked at next
        gone = np.zeros(len(variables), dtype=bool)
        gone[new_var] = True
        dirty = np.flatnonzero(_mask(inc_e[gone[inc_v] & alive_e[inc_e]], n_e))
        if len(dirty):
            idx = dirty.tolist()
            R[idx, 0] = ca.substitute(take(R, idx), take(U_all, new_var), exprs)
            current = False
            old = inc_v[_mask(dirty, n_e)[inc_e]]
            vidx = np.flatnonzero(_mask(np.concatenate((
                old[~gone[old]], np.array([v for _, v, _ in from_var], dtype=np.int64))),
                len(variables)))
        if rounds > 50:
            break
    eliminated, elim_vector = _resolve_chains(rounds_done, variables, origins, U_all)
    rem_vars = [v for v, a in zip(variables, alive_v) if a]
    alive_var = np.flatnonzero(alive_v)
    U_rem = take(U_all, alive_var) if len(alive_var) else ca.SX(0, 1)
    incidence = (_remaining_incidence(inc_e, inc_v, alive_e, alive_v)
                 if current or (enabled and not rounds) else None)
    alive = np.flatnonzero(alive_e).tolist()
    R_rem = take(R, alive) if alive else ca.SX(0, 1)
    rem_eqs = [ReducedEquation(r, origins[i])
               for r, i in zip(ca.vertsplit(R_rem) if alive else [], alive)]
    init = _substitute_initial(flat, rounds_done, U_all)
    if rounds_done:
        del prov.edges[len(rounds_done):], prov.const_eq[len(rounds_done):]
    return AliasResult(rem_vars, rem_eqs, eliminated, init, rounds, R_rem, prov, elim_vector,
                       U_rem, incidence)


def _mask(idx: np.ndarray, n: int) -> np.ndarray:
    """The boolean mask of the indices ``idx`` among ``range(n)`` (its ``flatnonzero`` is
    ``np.unique(idx)``, its lookup ``np.isin(x, idx)``, both without sorting)."""
    m = np.zeros(n, dtype=bool)
    m[idx] = True
    return m


def _remaining_incidence(inc_e: np.ndarray, inc_v: np.ndarray, alive_e: np.ndarray,
                         alive_v: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The CSR incidence of the remaining equations in the remaining unknowns (both in
    their order), from the incidence of every analysed equation (COO, current); None if it
    names an eliminated unknown (not expected: such an equation was substituted)."""
    sel = alive_e[inc_e]
    e, v = inc_e[sel], inc_v[sel]
    if not alive_v[v].all():
        return None
    row = (np.cumsum(alive_e) - 1)[e]
    col = (np.cumsum(alive_v) - 1)[v]
    order = np.lexsort((col, row))
    counts = np.bincount(row, minlength=int(alive_e.sum()))
    return (np.concatenate(([0], np.cumsum(counts))).astype(np.int64),
            col[order].astype(np.int64))


def _classify(info: LinearInfo, gvar: np.ndarray, is_der: np.ndarray
              ) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...], ca.SX | None]:
    """Alias and constant equations among rows of one or two unknowns.

    Returns the alias rows ``a = s b`` (zero offset, constant coefficients of equal
    magnitude, no derivatives) as arrays ``(row, a, b, s, used)``, ``used`` marking the
    rows of a spanning forest taken in row order (:func:`_spanning_rows`: the others close a
    cycle and stay equations); the variables fixed by a one-unknown row (coefficient free
    of unknowns and time, offset free of time) as arrays ``(variable, row, j)``, sorted by
    variable, with its first such row and the index ``j`` of its value ``-offset/coef`` in
    ``values``.
    """
    p = info.indptr
    deg = info.degree
    cst = info.coef_is_const
    cval = info.coef_value
    two = np.flatnonzero(deg == 2)
    k0, k1 = p[two], p[two] + 1
    with np.errstate(invalid="ignore"):
        ok2 = (cst[k0] & cst[k1] & (cval[k0] != 0) & (cval[k1] != 0) &
               ~(np.abs(np.abs(cval[k0]) - np.abs(cval[k1])) > 1e-14 * np.abs(cval[k0])))
    ok2 &= ~(is_der[gvar[k0]] | is_der[gvar[k1]])
    one = np.flatnonzero(deg == 1)
    k = p[one]
    ok1 = (np.diff(info.dep_indptr)[k] == 0) & ~info.coef_time[k]
    ok1 &= ~(cst[k] & (cval[k] == 0.0))
    # the offsets of the rows their coefficients leave in question only
    need = np.flatnonzero(_mask(np.concatenate((two[ok2], one[ok1])), info.n_eq))
    at = np.full(info.n_eq, -1, dtype=np.int64)
    at[need] = np.arange(len(need))
    off, off_const, off_value, off_time = info.offsets(need)
    i2 = at[two[ok2]]
    ok2[ok2] = off_const[i2] & (off_value[i2] == 0.0)
    k0, k1 = k0[ok2], k1[ok2]
    rows, a, b = two[ok2], gvar[k0], gvar[k1]
    s = -cval[k1] / cval[k0]
    alias_rows = (rows, a, b, s, _spanning_rows(a, b))
    ok1[ok1] = ~off_time[at[one[ok1]]]
    one, k = one[ok1], k[ok1]
    values = -take(off, at[one]) / take(info.coef_vec, k) if len(one) else None
    var = gvar[k]
    j = np.flatnonzero(~is_der[var])
    cvar, first = np.unique(var[j], return_index=True)   # the first row of each variable
    j = j[first]
    return alias_rows, (cvar, one[j], j), values


def _spanning_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Which edges ``(a[i], b[i])``, taken in order, join two groups not yet joined (what a
    union-find over them in order would accept; the others close a cycle).

    That is the minimum spanning forest with the position as weight (distinct weights: the
    forest is unique, and Kruskal's algorithm builds it by taking the edges in that order),
    one call of :func:`scipy.sparse.csgraph.minimum_spanning_tree`; a repeated pair keeps
    its first position (the later ones always close a cycle)."""
    used = np.zeros(len(a), dtype=bool)
    if not len(a):
        return used
    verts, inv = np.unique(np.concatenate((a, b)), return_inverse=True)
    n = len(verts)
    ia, ib = inv[:len(a)], inv[len(a):]
    lo, hi = np.minimum(ia, ib), np.maximum(ia, ib)
    _, first = np.unique(lo * n + hi, return_index=True)
    graph = csr_matrix((first + 1.0, (lo[first], hi[first])), shape=(n, n))
    forest = minimum_spanning_tree(graph)
    used[np.rint(forest.data).astype(np.int64) - 1] = True
    return used


def _groups(alias_rows: tuple[np.ndarray, ...], const_eq: tuple[np.ndarray, ...],
            variables: list[FlatVariable], rep_keys: _RepKeys, geq: np.ndarray,
            const_src: dict[int, int]) -> tuple[dict[int, str], list[int], list[str],
                                                list[int | None], list[tuple[int, int, float]],
                                                list[tuple[int, int, float]]]:
    """The groups of one round and what each eliminates, in a deterministic order: groups
    by their first variable, members in variable order.

    A group is a tree of the spanning alias rows (the sign of each member relative to the
    others is the product of the signs along the tree, read from the connected components
    of the doubled graph: ``a = +b`` joins ``(a, +)`` to ``(b, +)`` and ``(a, -)`` to
    ``(b, -)``, ``a = -b`` crosses), or a variable fixed by a constant row alone. A group
    with a constant member is that constant (all members from its first constant member's
    value, times their signs); any other keeps its representative (:func:`_rep_key`) and
    makes the others ``±representative`` (which inherits a start value, :func:`_merge_start`).

    The signs are exactly ±1: an alias row has coefficients of equal magnitude (to a relative
    1e-14), and a ratio within that tolerance of ±1 is taken as ±1 (a union-find carrying
    the ratios would multiply such deviations into the constants and start values).

    Returns the used rows (row -> ``"alias"`` or ``"constant"``), the eliminated variables,
    their kinds (``""`` for constants, classified later), defining rows, and the
    ``(position, index in values, sign)`` / ``(position, variable, sign)`` of each
    constant / alias member. ``const_src`` receives the equation fixing each constant
    group (its first constant member -> equation).
    """
    rows, a, b, s, used = alias_rows
    cvar, crow, cj = const_eq
    used_eq: dict[int, str] = dict.fromkeys(rows[used].tolist(), "alias")
    ua, ub, us = a[used], b[used], s[used] > 0
    verts = unique(np.concatenate((ua, ub, cvar)))
    n = len(verts)
    if not n:
        return used_eq, [], [], [], [], []
    ia, ib = np.searchsorted(verts, ua), np.searchsorted(verts, ub)
    src = np.concatenate((ia, ia + n))
    dst = np.concatenate((np.where(us, ib, ib + n), np.where(us, ib + n, ib)))
    _, lab = connected_components(
        csr_matrix((np.ones(len(src)), (src, dst)), shape=(2 * n, 2 * n)), directed=False)
    label = np.minimum(lab[:n], lab[n:])
    sign = np.where(lab[:n] == label, 1.0, -1.0)
    # groups ranked by their first (smallest) variable; members in variable order
    _, first, ginv = np.unique(label, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    grank = rank[ginv]
    order = np.argsort(grank, kind="stable")
    verts, sign, grank = verts[order], sign[order], grank[order]
    n_groups = len(first)
    vl = verts.tolist()
    is_c = _mask(cvar, len(variables))[verts]
    const_group = np.zeros(n_groups, dtype=bool)
    const_group[grank[is_c]] = True
    # the first constant member of each constant group
    m0_at = np.full(n_groups, -1, dtype=np.int64)
    at_c = np.flatnonzero(is_c)
    g_c, f_c = np.unique(grank[at_c], return_index=True)
    m0_at[g_c] = at_c[f_c]
    # the representative of each other group: the smallest _rep_key
    keys = rep_keys.table[verts]
    by_key = np.lexsort((verts, keys[:, 4], keys[:, 3], keys[:, 2], keys[:, 1], keys[:, 0],
                         grank))
    g_r, f_r = np.unique(grank[by_key], return_index=True)
    rep_at = np.full(n_groups, -1, dtype=np.int64)
    rep_at[g_r] = by_key[f_r]
    member = np.arange(n)
    cg = const_group[grank]
    out = cg | (member != rep_at[grank])
    ref = np.where(cg, m0_at[grank], rep_at[grank])      # member the signs refer to
    rel = sign * sign[ref]
    new_var = verts[out].tolist()
    m_at = member[out]
    new_kind: list[str] = []
    new_eq: list[int | None] = []
    from_val: list[tuple[int, int, float]] = []
    from_var: list[tuple[int, int, float]] = []
    j_of = dict(zip(cvar.tolist(), cj.tolist()))
    row_of = dict(zip(cvar.tolist(), crow.tolist()))
    for gi in np.flatnonzero(const_group).tolist():     # the rows fixing constant groups
        m0 = vl[m0_at[gi]]
        used_eq[row_of[m0]] = "constant"
        const_src[m0] = int(geq[row_of[m0]])
    for pos, (i, c, r, sg) in enumerate(zip(m_at.tolist(), cg[out].tolist(),
                                            ref[out].tolist(), rel[out].tolist())):
        if c:
            m0 = vl[r]
            from_val.append((pos, j_of[m0], sg))
            new_kind.append("")
            new_eq.append(row_of[m0] if i == r else None)
        else:
            from_var.append((pos, vl[r], 1.0 if sg > 0 else -1.0))
            new_kind.append("alias" if sg > 0 else "negated_alias")
            new_eq.append(None)
    # start values: a representative without one inherits its first member's that has one
    needs = ~cg & (member != rep_at[grank]) & (keys[:, 2] == 0)
    needs &= keys[rep_at[grank], 2] == 1
    for i in np.flatnonzero(needs).tolist():
        r = vl[rep_at[grank[i]]]
        if _merge_start(variables[r], variables[vl[i]], float(rel[i])):
            rep_keys.start_given(r)
    return used_eq, new_var, new_kind, new_eq, from_val, from_var


def _merge_start(rep: FlatVariable, m: FlatVariable, s: float) -> bool:
    """The representative inherits a start value (as a guess) from an alias member
    (returns whether it did)."""
    if not rep.start_given and m.start_given and m.start is not None:
        rep.start = s * m.start
        rep.start_given = True
        return True
    return False


def _resolve_chains(rounds: list[_Round], variables: list[FlatVariable],
                    origins: list[FlatEquation], U_all: ca.SX
                    ) -> tuple[dict[str, Eliminated], tuple[ca.SX, list[Eliminated]] | None]:
    """Make every eliminated expression refer only to remaining unknowns (later rounds may
    eliminate a representative chosen earlier), and return them by name in elimination order,
    with their column and the entries made from it, in its order (None when a name came
    twice: not one entry each). The entries read their expressions from the column of their
    round when first asked (:class:`_Entries`).
    """
    later_syms: list[ca.SX] = []
    later_exprs: list[ca.SX] = []
    for r in reversed(rounds):
        if later_syms:
            r.exprs = ca.substitute(r.exprs, ca.vertcat(*later_syms), ca.vertcat(*later_exprs))
        later_syms.insert(0, take(U_all, r.var))
        later_exprs.insert(0, r.exprs)
    eliminated: dict[str, Eliminated] = {}
    entries: list[Eliminated] = []
    for r in rounds:
        vs = [variables[a] for a in r.var]
        eqs = [origins[e] if e is not None else None for e in r.eq]
        made = list(map(Eliminated, vs, repeat(None), r.kind, eqs, repeat(_Entries(r.exprs)),
                        range(len(vs))))
        entries += made
        eliminated.update(zip([v.name for v in vs], made))
    if not rounds:
        return eliminated, None
    col = ca.vertcat(*[r.exprs for r in rounds])
    return eliminated, ((col, entries) if len(entries) == len(eliminated) else None)


def _substitute_initial(flat: FlatSystem, rounds: list[_Round], U_all: ca.SX
                        ) -> list[ReducedEquation]:
    if not flat.initial_equations:
        return []
    R = column([e.residual for e in flat.initial_equations])
    if rounds:
        R = ca.substitute(R, ca.vertcat(*[take(U_all, r.var) for r in rounds]),
                          ca.vertcat(*[r.exprs for r in rounds]))
    return [ReducedEquation(r, e) for r, e in zip(ca.vertsplit(R), flat.initial_equations)]
