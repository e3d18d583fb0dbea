"""Alias elimination: remove ``a = b``, ``a = -b``, ``a = constant`` and parameter-only equations.

Each round takes one sparsity pattern of the equations the previous round changed, and the
coefficients and offsets of those with one or two unknowns from one vectorised Jacobian (see
:mod:`.linear`); groups of aliases are merged with a signed union-find, each group keeps one
representative, and the other members are replaced by ``±representative`` in one
``substitute`` call over the residual vector. A variable determined by a parameter-only
equation (``x = 2*p``) becomes that expression. Eliminations can enable further ones
(``r.v = r.p.v - r.n.v`` becomes an alias once ``r.n.v = 0`` is known), so rounds repeat until
nothing changes. The residuals stay one CasADi column throughout: a Python-level CasADi call
per equation would cost more than all the symbolic work.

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

import casadi as ca
import numpy as np

from acausal.compiler.frontend.flat import FlatEquation, FlatSystem, FlatVariable
from acausal.compiler.symbolic.linear import LinearInfo, analyse, constant_values, sparsity, take


@dataclass
class Eliminated:
    """An eliminated variable: its expression in the remaining unknowns and parameters."""

    variable: FlatVariable
    expr: ca.SX
    kind: str  # alias, negated_alias, constant, parameter
    equation: FlatEquation | None = None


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
        return (ca.vertcat(*[e.residual for e in self.equations]) if self.equations
                else ca.SX(0, 1))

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


class _SignedUF:
    """Union-find with signs on sparse integer keys: ``x_i = sign_i * x_parent(i)``."""

    def __init__(self) -> None:
        self.parent: dict[int, int] = {}
        self.sign: dict[int, float] = {}

    def find(self, i: int) -> tuple[int, float]:
        parent = self.parent
        if i not in parent:
            return i, 1.0
        path = []
        s = 1.0
        while parent.get(i, i) != i:
            path.append(i)
            s *= self.sign[i]
            i = parent[i]
        root = i
        # path compression
        acc = s
        for j in path:
            sj = self.sign[j]
            self.sign[j] = acc
            parent[j] = root
            acc *= sj  # remaining sign from next node to root
        return root, s

    def union(self, a: int, b: int, s: float) -> bool:
        """Record a = s*b; False if already in one group (equation is then kept)."""
        ra, sa = self.find(a)
        rb, sb = self.find(b)
        if ra == rb:
            return False
        # a = sa*ra, b = sb*rb, a = s*b  => ra = (s*sb/sa) * rb
        self.parent.setdefault(rb, rb)
        self.parent[ra] = rb
        self.sign[ra] = s * sb / sa
        return True


def _rep_key(v: FlatVariable, has_der: bool, order: int) -> tuple:
    return (0 if has_der else 1, 0 if v.fixed else 1, 0 if v.start_given else 1,
            0 if v.kind == "variable" else 1, v.name.count("."), order)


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
    U_all = ca.vertcat(*[v.symbol for v in variables]) if variables else ca.SX(0, 1)
    n_e = len(origins)
    alive_v = [True] * len(variables)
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
    while enabled and len(dirty) and len(vidx):
        rounds += 1
        eidx = dirty
        U = take(U_all, vidx)
        Rd = take(R, eidx)
        indptr, cols = sparsity(Rd, U)
        deg = np.diff(indptr)
        keep = ~np.isin(inc_e, eidx)
        inc_e = np.concatenate((inc_e[keep], np.repeat(eidx, deg)))
        inc_v = np.concatenate((inc_v[keep], vidx[cols]))
        small = (deg == 1) | (deg == 2)
        cand = np.flatnonzero(small)
        if not len(cand):
            break
        in_cand = np.repeat(small, deg)
        ccols = np.unique(cols[in_cand])
        # the candidates' incidence is a part of the one just computed
        cpat = (np.concatenate(([0], np.cumsum(deg[cand]))).astype(np.int64),
                np.searchsorted(ccols, cols[in_cand]).astype(np.int64))
        info = analyse(take(Rd, cand), take(U, ccols), t, pattern=cpat)
        gvar = vidx[ccols[info.cols]]           # global variable of each candidate nonzero
        geq = eidx[cand]                          # global equation of each candidate row
        uf, used_eq, const_eq, values = _classify(info, gvar, is_der)
        p = info.indptr
        r_now = len(rounds_done)
        prov.edges.append([(int(gvar[p[le]]), int(gvar[p[le] + 1]), int(geq[le]))
                           for le in used_eq])
        prov.const_eq.append({})
        # resolve groups (members in variable order, groups by their first member)
        root = {a: uf.find(a) for a in sorted(set(uf.parent) | set(const_eq))}
        groups: dict[int, list[int]] = {}
        for a, (r, _) in root.items():
            groups.setdefault(r, []).append(a)
        new_var: list[int] = []                   # eliminated variables, in order
        new_kind: list[str] = []
        new_eq: list[int | None] = []             # candidate row that defined it, if any
        from_val: list[tuple[int, int, float]] = []   # (position, index in values, sign)
        from_var: list[tuple[int, int, float]] = []   # (position, variable, sign)
        zero: list[int] = []                           # positions eliminated as 0
        for members in groups.values():
            const_members = [m for m in members if m in const_eq]
            if len(members) == 1 and not const_members:
                continue
            if const_members:
                m0 = const_members[0]
                le0, j0 = const_eq[m0]
                used_eq[le0] = "constant"
                prov.const_eq[r_now][m0] = int(geq[le0])
                s0 = root[m0][1]
                for m in members:
                    from_val.append((len(new_var), j0, root[m][1] * s0))  # m = sm*root
                    new_var.append(m)
                    new_kind.append("")
                    new_eq.append(le0 if m == m0 else None)
                continue
            rep = min(members, key=lambda m: _rep_key(
                variables[m], variables[m].name in der_of, m))
            srep = root[rep][1]
            for m in members:
                if m == rep:
                    continue
                s = root[m][1] / srep  # m = sm*root, rep = srep*root
                from_var.append((len(new_var), rep, 1.0 if s > 0 else -1.0))
                new_var.append(m)
                new_kind.append("alias" if s > 0 else "negated_alias")
                new_eq.append(None)
                _merge_start(variables[rep], variables[m], s)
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
        alias_of = {pos: (rep, s) for pos, rep, s in from_var}
        created: list[ca.SX] = []
        for pos in range(len(new_var)):
            dname = der_of.get(variables[new_var[pos]].name)
            if dname is None or not alive_v[by_name[dname]]:
                continue
            prov.der_base[by_name[dname]] = new_var[pos]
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
                    alive_v.append(True)
                    is_der.append(True)
                    by_name[dv.name] = len(variables) - 1
                    der_of[rep_name] = dv.name
                    created.append(dv.symbol)
                from_var.append((len(new_var), by_name[der_of[rep_name]], s))
                new_kind.append("alias" if s > 0 else "negated_alias")
            new_var.append(by_name[dname])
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
        for a in new_var:
            alive_v[a] = False
            prov.round_of[a] = r_now
        if used_eq:
            alive_e[geq[np.fromiter(used_eq, dtype=np.int64, count=len(used_eq))]] = False
        # substitute into the remaining equations that contain an eliminated variable; only
        # these can have become simple, and only their unknowns need to be looked at next
        gone = np.zeros(len(variables), dtype=bool)
        gone[new_var] = True
        dirty = np.unique(inc_e[gone[inc_v] & alive_e[inc_e]])
        if len(dirty):
            idx = dirty.tolist()
            R[idx, 0] = ca.substitute(take(R, idx), take(U_all, new_var), exprs)
            old = inc_v[np.isin(inc_e, dirty)]
            vidx = np.unique(np.concatenate((old[~gone[old]],
                                             np.array([v for _, v, _ in from_var],
                                                      dtype=np.int64))))
        if rounds > 50:
            break
    eliminated = _resolve_chains(rounds_done, variables, origins, U_all)
    rem_vars = [v for v, a in zip(variables, alive_v) if a]
    alive = np.flatnonzero(alive_e).tolist()
    R_rem = take(R, alive) if alive else ca.SX(0, 1)
    rem_eqs = [ReducedEquation(r, origins[i])
               for r, i in zip(ca.vertsplit(R_rem) if alive else [], alive)]
    init = _substitute_initial(flat, rounds_done, U_all)
    if rounds_done:
        del prov.edges[len(rounds_done):], prov.const_eq[len(rounds_done):]
    return AliasResult(rem_vars, rem_eqs, eliminated, init, rounds, R_rem, prov)


def _classify(info: LinearInfo, gvar: np.ndarray, is_der: list[bool]
              ) -> tuple[_SignedUF, dict[int, str], dict[int, tuple[int, int]], ca.SX | None]:
    """Alias and constant equations among rows of one or two unknowns.

    Returns the signed union-find of the aliases ``a = ±b`` (zero offset, constant
    coefficients of equal magnitude, no derivatives), the rows used for them, and for each
    variable fixed by a one-unknown row (coefficient free of unknowns and time, offset free
    of time) its first such row and the index of its value ``-offset/coef`` in ``values``.
    """
    uf = _SignedUF()
    used_eq: dict[int, str] = {}
    p = info.indptr
    deg = info.degree
    cst = info.coef_is_const
    cval = info.coef_value
    two = np.flatnonzero(deg == 2)
    k0, k1 = p[two], p[two] + 1
    with np.errstate(invalid="ignore"):
        ok = (info.offset_is_const[two] & (info.offset_value[two] == 0.0) & cst[k0] &
              cst[k1] & (cval[k0] != 0) & (cval[k1] != 0) &
              ~(np.abs(np.abs(cval[k0]) - np.abs(cval[k1])) > 1e-14 * np.abs(cval[k0])))
    for le, a, b, ca_, cb_ in zip(two[ok].tolist(), gvar[k0[ok]].tolist(),
                                  gvar[k1[ok]].tolist(), cval[k0[ok]].tolist(),
                                  cval[k1[ok]].tolist()):
        if is_der[a] or is_der[b]:
            continue
        if uf.union(a, b, -cb_ / ca_):
            used_eq[le] = "alias"
    one = np.flatnonzero(deg == 1)
    k = p[one]
    ok = (np.diff(info.dep_indptr)[k] == 0) & ~info.coef_time[k] & ~info.offset_time[one]
    ok &= ~(cst[k] & (cval[k] == 0.0))
    one, k = one[ok], k[ok]
    values = -take(info.offset, one) / take(info.coef_vec, k) if len(one) else None
    const_eq: dict[int, tuple[int, int]] = {}
    for j, (le, a) in enumerate(zip(one.tolist(), gvar[k].tolist())):
        if not is_der[a] and a not in const_eq:
            const_eq[a] = (le, j)
    return uf, used_eq, const_eq, values


def _merge_start(rep: FlatVariable, m: FlatVariable, s: float) -> None:
    """The representative inherits a start value (as a guess) from an alias member."""
    if not rep.start_given and m.start_given and m.start is not None:
        rep.start = s * m.start
        rep.start_given = True


def _resolve_chains(rounds: list[_Round], variables: list[FlatVariable],
                    origins: list[FlatEquation], U_all: ca.SX) -> dict[str, Eliminated]:
    """Make every eliminated expression refer only to remaining unknowns (later rounds may
    eliminate a representative chosen earlier), and return them by name in elimination order.
    """
    later_syms: list[ca.SX] = []
    later_exprs: list[ca.SX] = []
    for r in reversed(rounds):
        if later_syms:
            r.exprs = ca.substitute(r.exprs, ca.vertcat(*later_syms), ca.vertcat(*later_exprs))
        later_syms.insert(0, take(U_all, r.var))
        later_exprs.insert(0, r.exprs)
    eliminated: dict[str, Eliminated] = {}
    for r in rounds:
        for a, kind, e, expr in zip(r.var, r.kind, r.eq, ca.vertsplit(r.exprs)):
            v = variables[a]
            eliminated[v.name] = Eliminated(v, expr, kind, origins[e] if e is not None else None)
    return eliminated


def _substitute_initial(flat: FlatSystem, rounds: list[_Round], U_all: ca.SX
                        ) -> list[ReducedEquation]:
    if not flat.initial_equations:
        return []
    R = ca.vertcat(*[e.residual for e in flat.initial_equations])
    if rounds:
        R = ca.substitute(R, ca.vertcat(*[take(U_all, r.var) for r in rounds]),
                          ca.vertcat(*[r.exprs for r in rounds]))
    return [ReducedEquation(r, e) for r, e in zip(ca.vertsplit(R), flat.initial_equations)]
