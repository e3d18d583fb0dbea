"""The bipartite equation/variable graph of a reduced system, built from its expressions.

This is the bridge between the symbolic world (CasADi residuals) and the index-based
:class:`~acausal.compiler.structure.bipartite.Structure` used by every structural pass. It
owns the symbol list aligned with the structure's variables, records the solvability kind,
the coefficient and the coefficient's dependencies of every edge (one linear analysis,
:func:`acausal.compiler.symbolic.linear.analyse`, read by every later question), and
implements :class:`~acausal.compiler.structure.interface.SymbolicHooks` for the passes.

A graph is a value: :func:`build_graph` makes one, and a pass that changes equations
(:func:`~acausal.compiler.structure.linear_reduce.reduce_linear`, index reduction through
:meth:`SymbolicGraph.differentiator`) returns a new graph and leaves its input as it was.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
from scipy import sparse

from acausal.compiler.frontend.alias import AliasResult
from acausal.compiler.frontend.flat import FlatEquation, FlatSystem, FlatVariable, _short
from acausal.compiler.structure.bipartite import UNMATCHED, Structure
from acausal.compiler.structure.diagnostics import SingularContext, check_pantelides_regular
from acausal.compiler.structure.references import floating_message, floating_networks
from acausal.compiler.symbolic.linear import LinearInfo, analyse, column, depends, take
from acausal.compiler.symbolic.solve import (
    INVERTIBLE,
    LINEAR_CONSTANT,
    LINEAR_PARAMETER,
    LINEAR_VARIABLE,
    VANISHING_OPS,
    invert,
    linear_kinds,
    may_vanish,
    solve_linear,
)
from acausal.errors import (
    Located,
    ModelDefinitionError,
    NoReferenceError,
    StructurallySingularError,
)


class _CoefficientColumn:
    """The coefficient column of a graph's linear analysis, its keys ``(eq, var)`` in its
    order and the entries split from it (what :attr:`SymbolicGraph.coef` holds for those
    keys until a pass replaces one)."""

    __slots__ = ("column", "keys", "entries", "_at")

    def __init__(self, column: ca.SX, keys: list[tuple[int, int]], entries: list[ca.SX]
                 ) -> None:
        self.column = column
        self.keys = keys
        self.entries = entries
        self._at: dict[tuple[int, int], int] | None = None

    def positions(self, coef: dict[tuple[int, int], ca.SX],
                  keys: Sequence[tuple[int, int]]) -> list[int] | None:
        """The positions of ``keys`` in the column, or None if one of them is not in it or
        ``coef`` holds another expression for it now."""
        if self._at is None:
            self._at = dict(zip(self.keys, range(len(self.keys))))
        at = self._at
        entries = self.entries
        out = []
        for k in keys:
            i = at.get(k)
            if i is None or coef.get(k) is not entries[i]:
                return None
            out.append(i)
        return out


@dataclass
class SymbolicGraph:
    """A :class:`Structure` plus the expressions behind it."""

    structure: Structure
    symbols: list[ca.SX]              # per variable
    variables: list[FlatVariable]     # per variable (derivatives created later get one too)
    residuals: list[ca.SX]            # per equation
    origins: list[FlatEquation]       # per equation (a differentiated eq keeps its source's)
    coef: dict[tuple[int, int], ca.SX] = field(default_factory=dict)
    kinds: dict[tuple[int, int], str] = field(default_factory=dict)
    t: ca.SX | None = None
    variable_coefficients: bool = True
    param_zero: object = None
    reduced: AliasResult | None = None   # for the provenance of equations in messages
    #: unknowns each coefficient depends on, for the edges whose coefficient depends on any
    coef_deps: dict[tuple[int, int], list[int]] = field(default_factory=dict)
    #: the column the linear analysis split :attr:`coef` from (see :meth:`coefficient_column`)
    coef_source: _CoefficientColumn | None = field(default=None, repr=False, compare=False)

    def copy(self) -> SymbolicGraph:
        """A graph that can be changed without changing this one (expressions are shared:
        CasADi expressions are immutable)."""
        return SymbolicGraph(self.structure.copy(), list(self.symbols), list(self.variables),
                             list(self.residuals), list(self.origins), dict(self.coef),
                             dict(self.kinds), self.t, self.variable_coefficients,
                             self.param_zero, self.reduced, dict(self.coef_deps),
                             self.coef_source)

    def coefficient_column(self, keys: Sequence[tuple[int, int]]) -> ca.SX:
        """The coefficients ``coef[(eq, var)]`` of ``keys`` as one column: one indexing of
        the column the graph's linear analysis split them from while each is still the entry
        it made (a pass may have replaced some since), instead of a conversion of every
        scalar into CasADi; else joined from :attr:`coef`."""
        src = self.coef_source
        if src is not None and len(keys):
            at = src.positions(self.coef, keys)
            if at is not None:
                return take(src.column, at)
        return column([self.coef[k] for k in keys])

    # -- SymbolicHooks --------------------------------------------------------------------

    def solvability(self, eq: int, var: int) -> str | None:
        """The solvability kind of ``var`` in ``eq`` (None: not solvable)."""
        return self.kinds.get((eq, var))

    def coefficient(self, eq: int, var: int) -> float | None:
        """The constant coefficient of ``var`` in ``eq``, or None if it is not constant."""
        if self.kinds.get((eq, var)) != LINEAR_CONSTANT:
            return None
        return float(self.coef[(eq, var)])

    def solve_for(self, eq: int, var: int) -> ca.SX:
        """The explicit solution of equation ``eq`` for ``var`` (an edge the solvability rule
        allows): by its linear coefficient, or by the unique inverse."""
        r = self.residuals[eq]
        sym = self.symbols[var]
        kind = self.kinds.get((eq, var))
        if kind in (LINEAR_CONSTANT, LINEAR_PARAMETER, LINEAR_VARIABLE):
            return solve_linear(r, sym, self.coef[(eq, var)])
        sol = invert(r, sym)
        if sol is None:  # pragma: no cover - the solvable relation promised a solution
            raise ModelDefinitionError(f"internal: equation {self.structure.eq_names[eq]} "
                                       f"could not be solved for {self.variables[var].name}")
        return sol

    def is_linear_block(self, eqs: Sequence[int], vars_: Sequence[int]) -> bool:
        """Whether no coefficient of a block variable depends on a block variable (read from
        the graph's one linear analysis: no further Jacobian)."""
        block = set(vars_)
        deps = self.coef_deps
        for e in eqs:
            for v in self.structure.incidence[e]:
                if v in block and any(w in block for w in deps.get((e, v), ())):
                    return False
        return True

    def differentiate(self, structure: Structure, eq: int) -> tuple[list[int], list[int]]:
        """Append the time derivative of equation ``eq`` (chain rule through ``der``) to this
        graph, under the index ``structure.n_eqs``. Only :meth:`differentiator`'s working copy
        is given to Pantelides as this hook; see there."""
        self.structure = structure
        r = self.residuals[eq]
        vs = structure.incidence[eq]
        dvs = [structure.diff_var(v) for v in vs]
        self._ensure_symbols()
        dr = ca.jacobian(r, self.t)
        if vs:
            dr = dr + ca.jtimes(r, ca.vertcat(*[self.symbols[v] for v in vs]),
                                ca.vertcat(*[self.symbols[d] for d in dvs]))
        new_index = len(self.residuals)
        self.residuals.append(dr)
        o = self.origins[eq]
        self.origins.append(FlatEquation(o.lhs, o.rhs, o.component, o.source, o.cls,
                                         "differentiated", f"der({o.label or 'eq'})"))
        cand = sorted(set(vs) | set(dvs))
        U = ca.vertcat(*[self.symbols[v] for v in cand])
        info = analyse(dr, U, self.t)
        inc, solv, coefs, kinds, deps, _ = _edges(info, [dr], self.symbols,
                                               np.array(cand, dtype=np.int64),
                                               self.variable_coefficients, self.param_zero,
                                               _start_values([self.variables[v]
                                                              for v in cand]), U)
        for (le, v), c in coefs.items():
            self.coef[(new_index, v)] = c
            self.kinds[(new_index, v)] = kinds[(le, v)]
        for (_, v), d in deps.items():
            self.coef_deps[(new_index, v)] = d
        return inc[0], solv[0]

    def differentiator(self) -> SymbolicGraph:
        """A working copy whose :meth:`differentiate` is Pantelides' hook; after Pantelides,
        :meth:`with_structure` of it with the extended structure is the index-reduced graph
        (this graph is left as it was)."""
        return self.copy()

    def with_structure(self, structure: Structure) -> SymbolicGraph:
        """A new graph on ``structure`` (which extends this graph's: same first indices),
        with symbols for the variables a pass added."""
        g = replace(self, structure=structure)
        if len(g.symbols) < structure.n_vars:
            g.symbols, g.variables = list(g.symbols), list(g.variables)
            g._ensure_symbols()
        return g

    def _ensure_symbols(self) -> None:
        """Create symbols (and FlatVariables) for variables added to the structure."""
        s = self.structure
        if len(self.symbols) >= s.n_vars:
            return
        diff_to_var = s.diff_to_var()
        while len(self.symbols) < s.n_vars:
            i = len(self.symbols)
            name = s.var_names[i]
            base = diff_to_var[i]
            parent = self.variables[base] if base != UNMATCHED else None
            self.symbols.append(ca.SX.sym(name))
            self.variables.append(FlatVariable(name, self.symbols[-1], "derivative",
                                               parent.component if parent else "",
                                               parent.source if parent else "",
                                               derivative_of=parent.name if parent else None))

    def alias_sources(self, eqs: list[int]) -> list[FlatEquation]:
        """The original equations that alias elimination substituted into the equations
        ``eqs`` (graph indices), nearest first, without those equations themselves: the
        rest of an over-determined set that elimination made disappear."""
        if self.reduced is None:
            return []
        own = {id(self.origins[e]) for e in eqs}
        out: list[FlatEquation] = []
        for e in eqs:
            for o in self.reduced.sources(self.origins[e]):
                if id(o) not in own:
                    own.add(id(o))
                    out.append(o)
        return out

    def __str__(self) -> str:
        s = self.structure
        n_der = sum(1 for d in s.var_to_diff if d != UNMATCHED)
        kinds = ", ".join(f"{n} {k}" for k, n in sorted(self.kind_counts().items()))
        lines = [f"SymbolicGraph: {s.n_eqs} equations, {s.n_vars} variables ({n_der} with a "
                 f"derivative), {sum(map(len, s.incidence))} occurrences; solvable: "
                 f"{kinds or 'none'}"]
        for e in range(min(s.n_eqs, 40)):
            names = ", ".join(s.var_names[v] + ("*" if v in s.solvable[e] else "")
                              for v in s.incidence[e])
            lines.append(f"  {e:4d} {s.eq_names[e]}   [{names}]")
        if s.n_eqs > 40:
            lines.append(f"  ... and {s.n_eqs - 40} more")
        return "\n".join(lines)

    def kind_counts(self) -> dict[str, int]:
        """How many (equation, variable) edges are solvable by each rule."""
        return dict(Counter(self.kinds.values()))

    def index_of(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.structure.var_names)}

    def jacobian_at(self, eqs: Sequence[int], vars_: Sequence[int],
                    known: Sequence[tuple[ca.SX, float]] = ()) -> sparse.csc_matrix:
        """The Jacobian of the residuals of ``eqs`` with respect to the variables ``vars_``
        at the start point, as a sparse ``(len(eqs), len(vars_))`` matrix.

        The start point is the one initialization starts from: ``known`` gives symbols that
        are not variables of the graph (parameters, inputs, time, discrete values) with
        their values, every variable of the graph is at its start value (else its nominal
        value, else 0, as in the generated problem) and any other symbol is 0. Used by the
        numeric check of the state selection (one call per constraint level).
        """
        if not eqs or not vars_:
            return sparse.csc_matrix((len(eqs), len(vars_)))
        J = ca.jacobian(ca.vertcat(*[self.residuals[e] for e in eqs]),
                        ca.vertcat(*[self.symbols[v] for v in vars_]))
        free = ca.symvar(J)
        if free:
            value = {sym.element_hash(): float(x) for sym, x in known}
            for sym, var in zip(self.symbols, self.variables):
                value.setdefault(sym.element_hash(), start_value(var))
            f = ca.Function("acausal_jacobian_at", [ca.vertcat(*free)], [J])
            with np.errstate(all="ignore"):
                Jn = f([value.get(sym.element_hash(), 0.0) for sym in free])
        else:
            Jn = ca.evalf(J)
        rows, cols = Jn.sparsity().get_triplet()
        return sparse.csc_matrix((np.asarray(Jn.nonzeros(), dtype=float), (rows, cols)),
                                 shape=(len(eqs), len(vars_)))


def _edges(info: LinearInfo, residuals: list[ca.SX], symbols: list[ca.SX],
           var_of_col: np.ndarray, variable_coefficients: bool, param_zero=None,
           start: np.ndarray | None = None, unknowns: ca.SX | None = None):
    """Incidence, solvable variables, coefficients and solvability kinds of every equation.

    The rule is :mod:`.solve`'s, applied to the whole coefficient vector at once; only the
    nonlinear occurrences are examined one by one (for a unique inverse). ``start`` holds
    the start values of the unknowns of the analysis (aligned with ``var_of_col``), at
    which a variable coefficient must not vanish; ``unknowns`` their symbols as one column,
    when the caller has it. Also returns the column the coefficients were split from
    (:class:`_CoefficientColumn`).
    """
    p = info.indptr
    n_eq = len(p) - 1
    gvar = var_of_col[info.cols]
    row = np.repeat(np.arange(n_eq), np.diff(p))
    dep_row = np.repeat(np.arange(len(gvar)), np.diff(info.dep_indptr))
    self_dep = np.zeros(len(gvar), dtype=bool)
    self_dep[dep_row[info.dep_cols == info.cols[dep_row]]] = True
    kinds = linear_kinds(info.coef_is_const, info.coef_value,
                         np.diff(info.dep_indptr) > 0,
                         variable_coefficients=variable_coefficients)
    for k in np.flatnonzero(self_dep).tolist():
        kinds[k] = INVERTIBLE if invert(residuals[row[k]], symbols[gvar[k]]) is not None \
            else None
    if param_zero is not None:
        # a parameter coefficient that is zero at the parameter values is not solvable; one
        # that varies with time or an input is a variable coefficient
        pending = np.flatnonzero(kinds == LINEAR_PARAMETER)
        if len(pending):
            zero, varying = param_zero(take(info.coef_vec, pending))
            kinds[pending[zero & ~varying]] = None
            kinds[pending[varying]] = LINEAR_VARIABLE if variable_coefficients else None
    # a variable coefficient that can be exactly zero (in a whole branch, or at the start
    # point) is never divided by: the equation is solved inside its block instead
    pending = np.flatnonzero(kinds == LINEAR_VARIABLE)
    if len(pending):
        col = take(info.coef_vec, pending)
        if param_zero is not None:
            cols = var_of_col.tolist()
            U = unknowns if unknowns is not None else ca.vertcat(*[symbols[v] for v in cols])
            x0 = np.zeros(len(cols)) if start is None else np.asarray(start, float)
            kinds[pending[param_zero.vanishing(col, U, x0)]] = None
        else:
            kinds[pending[_structurally_vanishing(col)]] = None
    ok = kinds != None  # noqa: E711 - elementwise on an object array
    gl = gvar.tolist()
    pl = p.tolist()
    inc = [gl[pl[e]:pl[e + 1]] for e in range(n_eq)]
    sk = np.flatnonzero(ok)
    sv = gvar[sk].tolist()                  # the solvable edges, by row (sk is ascending)
    sp = np.concatenate(([0], np.cumsum(np.bincount(row[sk], minlength=n_eq)))).tolist()
    solv = [sv[sp[e]:sp[e + 1]] for e in range(n_eq)]
    keys = list(zip(row[sk].tolist(), gvar[sk].tolist()))
    kind_of = dict(zip(keys, kinds[sk].tolist()))
    col = take(info.coef_vec, sk) if len(sk) else ca.SX(0, 1)
    entries = ca.vertsplit(col) if len(sk) else []
    coefs = dict(zip(keys, entries))
    source = _CoefficientColumn(col, keys, entries) if len(coefs) == len(keys) else None
    # which unknowns each coefficient depends on (every edge, solvable or not): the block
    # linearity of the causal plan is read from these
    deps: dict[tuple[int, int], list[int]] = {}
    dp = info.dep_indptr
    dep_var = var_of_col[info.dep_cols].tolist()
    rl, gvl = row.tolist(), gl
    for k in np.flatnonzero(np.diff(dp) > 0).tolist():
        deps[(rl[k], gvl[k])] = dep_var[dp[k]:dp[k + 1]]
    return inc, solv, coefs, kind_of, deps, source


class CoefficientTest:
    """The one test of whether a coefficient may be divided by (see :mod:`.solve`'s rule).

    Calling it on non-constant coefficients free of unknowns (a list of scalar expressions
    or one column of them) returns two boolean arrays: ``zero`` (vanishes at the parameter
    values, t = 0 and zero inputs, or depends on a ``discrete`` entry: a mode-dependent
    coefficient such as ``if locked then 1 else 0`` may be exactly zero in a whole mode, so
    it is never divided by) and ``varying`` (depends on time or on a top-level input: the
    coefficient changes during a run, so it counts as a variable coefficient, not a
    parameter one). :meth:`vanishing` is the same test for coefficients that depend on
    unknowns.
    """

    def __init__(self, p_syms: list[ca.SX], p_values: list[float], t: ca.SX,
                 inputs: Sequence[ca.SX] = (), discrete: Sequence[ca.SX] = ()) -> None:
        self.P = column(p_syms)
        self.p_values = list(p_values)
        self.U = ca.vertcat(*inputs, *discrete) if len(inputs) or len(discrete) \
            else ca.SX(0, 1)
        self.D = ca.vertcat(*discrete) if len(discrete) else ca.SX(0, 1)
        self.t = t
        self.modal = frozenset(d.element_hash() for d in discrete)

    def __call__(self, exprs: list[ca.SX] | ca.SX) -> tuple[np.ndarray, np.ndarray]:
        col = exprs if isinstance(exprs, ca.SX) else ca.vertcat(*exprs)
        f = ca.Function("coef", [self.P, self.U, self.t], [col], {"allow_free": True})
        vals = np.asarray(f(self.p_values, np.zeros(self.U.numel()), 0.0)).ravel()
        zero = (np.abs(vals) < 1e-300) | ~np.isfinite(vals)
        varying = depends(col, ca.vertcat(self.t, self.U))
        if self.D.numel():
            modal = depends(col, self.D)
            zero |= modal
            varying &= ~modal
        return zero, varying

    @cached_property
    def parameter_hashes(self) -> frozenset[int]:
        """Element hashes of the parameter symbols (computed once)."""
        return frozenset(self.P[k].element_hash() for k in range(self.P.numel()))

    def values(self, col: ca.SX) -> np.ndarray:
        """The values of a column of parameter expressions (coefficients free of unknowns,
        time and inputs) at the parameter values: what a linear reduction that evaluates
        parameters (Dymola's evaluation) computes with."""
        if col.numel() == 0:
            return np.zeros(0)
        f = ca.Function("coef", [self.P, self.U, self.t], [col], {"allow_free": True})
        with np.errstate(all="ignore"):
            return np.asarray(f(self.p_values, np.zeros(self.U.numel()), 0.0),
                              dtype=float).ravel()

    def vanishing(self, col: ca.SX, unknowns: ca.SX, start: np.ndarray) -> np.ndarray:
        """Which coefficients of ``col`` (a column of expressions of ``unknowns``, whose start
        values are ``start``) must not be divided by: those that can be exactly zero on a
        region (:func:`~acausal.compiler.symbolic.solve.may_vanish`, a discrete entry
        counting as zero in a whole mode) and those that are exactly zero at the start
        point (start values, parameter values, t = 0, zero inputs and discrete entries)."""
        n = col.numel()
        if n == 0:
            return np.zeros(0, dtype=bool)
        inputs = [unknowns, self.P, self.U, self.t]
        f = ca.Function("coef", inputs, [col], {"allow_free": True})
        if f.has_free():  # symbols of none of these kinds count as 0
            inputs.append(column(f.free_sx()))
            f = ca.Function("coef", inputs, [col])
        args = [start, self.p_values, np.zeros(self.U.numel()), 0.0,
                np.zeros(inputs[-1].numel())][:len(inputs)]
        with np.errstate(all="ignore"):
            vals = np.asarray(f(*args)).ravel()
        out = vals == 0.0
        return out | _structurally_vanishing(col, self.modal)


def _structurally_vanishing(col: ca.SX, modal: frozenset[int] = frozenset()) -> np.ndarray:
    """:func:`may_vanish` of every entry of ``col`` (one scan of the whole column first: a
    column without any operation that can vanish on a region, and without a ``modal``
    symbol, needs no walk of its entries)."""
    n = col.numel()
    out = np.zeros(n, dtype=bool)
    if n == 0:
        return out
    f = ca.Function("coef_ops", [], [col], {"allow_free": True})
    ops = {f.instruction_id(k) for k in range(f.n_instructions())}
    free = f.free_sx() if f.has_free() else []
    if not (ops & VANISHING_OPS or any(s.element_hash() in modal for s in free)):
        return out
    entries = ca.vertsplit(col)
    for k in range(n):
        out[k] = may_vanish(entries[k], modal)
    return out


def parameter_zero_test(p_syms: list[ca.SX], p_values: list[float], t: ca.SX,
                        inputs: Sequence[ca.SX] = (), discrete: Sequence[ca.SX] = ()
                        ) -> CoefficientTest:
    """The :class:`CoefficientTest` of a flat system's parameters, inputs and discrete
    entries."""
    return CoefficientTest(p_syms, p_values, t, inputs, discrete)


def build_graph(reduced: AliasResult, t: ca.SX, *, variable_coefficients: bool = True,
                param_zero=None) -> SymbolicGraph:
    """Structure with incidence, solvability and derivative links of the reduced system."""
    variables = list(reduced.variables)
    symbols = [v.symbol for v in variables]
    names = [v.name for v in variables]
    index = {n: i for i, n in enumerate(names)}
    var_to_diff = [UNMATCHED] * len(variables)
    for i, v in enumerate(variables):
        if v.kind == "derivative" and v.derivative_of in index:
            var_to_diff[index[v.derivative_of]] = i
    residuals = [e.residual for e in reduced.equations]
    origins = [e.origin for e in reduced.equations]
    # the columns and the incidence alias elimination had (a vertcat of every symbol and a
    # sparsity sweep of the whole system each cost as much as the rest of this)
    U = reduced.unknown_vector()
    R = reduced.residual_vector()
    info = analyse(R, U, t, pattern=reduced.incidence())
    inc, solv, coefs, kinds, deps, source = _edges(info, residuals, symbols,
                                           np.arange(len(symbols)), variable_coefficients,
                                           param_zero, _start_values(variables), U)
    eq_names = EquationNames(origins)
    struct = Structure(len(variables), inc, solv, var_to_diff, [UNMATCHED] * len(residuals),
                       names, eq_names)
    return SymbolicGraph(struct, symbols, variables, residuals, origins, coefs, kinds, t,
                         variable_coefficients, param_zero, reduced, deps, source)


def start_value(var: FlatVariable) -> float:
    """The value a variable starts from: its start value, else its nominal value, else 0
    (Modelica's default). The one rule: the generated problem's start values, the numeric
    checks of the compiler at the start point (tearing, state selection) all use it."""
    if var.start is not None:
        return float(var.start)
    if var.nominal is not None:
        return float(var.nominal)
    return 0.0


def _start_values(variables: Sequence[FlatVariable]) -> np.ndarray:
    """:func:`start_value` of every variable."""
    return np.array([start_value(v) for v in variables])


def _eq_name(o: FlatEquation) -> str:
    return f"{o.lhs} == {o.rhs}"


class EquationNames:
    """The names of a graph's equations (``lhs == rhs`` as CasADi prints them), each
    printed when it is first read: the passes name equations only in messages, and printing
    every one costs two CasADi prints per equation (seconds at 10^5 equations). A list of
    strings otherwise (index, slice, iterate, assign, append, copy); pickles as one."""

    __slots__ = ("_origins", "_names")

    def __init__(self, origins: Sequence[FlatEquation], names: list[str | None] | None = None
                 ) -> None:
        self._origins = origins
        self._names: list[str | None] = [None] * len(origins) if names is None else names

    def _name(self, i: int) -> str:
        name = self._names[i]
        if name is None:
            name = self._names[i] = _eq_name(self._origins[i])
        return name

    def __len__(self) -> int:
        return len(self._names)

    def __getitem__(self, i: int | slice) -> Any:
        if isinstance(i, slice):
            return [self._name(k) for k in range(len(self._names))[i]]
        n = len(self._names)
        if not -n <= i < n:
            raise IndexError("equation name index out of range")
        return self._name(i + n if i < 0 else i)

    def __setitem__(self, i: int, name: str) -> None:
        self._names[i] = name

    def __iter__(self) -> Iterator[str]:
        return (self._name(k) for k in range(len(self._names)))

    def __eq__(self, other: object) -> bool:
        return list(self) == list(other) if isinstance(other, (list, EquationNames)) else \
            NotImplemented

    __hash__ = None  # type: ignore[assignment]  # mutable, like a list

    def append(self, name: str) -> None:
        self._names.append(name)

    def copy(self) -> EquationNames:
        return EquationNames(self._origins, list(self._names))

    def __reduce__(self) -> tuple[Any, ...]:
        return (list, (list(self),))

    def __repr__(self) -> str:
        return repr(list(self))


def located_origin(o: FlatEquation, text: str = "") -> Located:
    """An equation as the user wrote it (:meth:`FlatEquation.text`, or ``text``), with its
    component and source line: the one place equation locations are made."""
    return Located(text or o.text(flat=True), o.component, _short(o.source))


def located_equation(g: SymbolicGraph, e: int) -> Located:
    """Graph equation ``e`` located as written (a differentiated one shown as
    ``der(...)``)."""
    o = g.origins[e]
    return located_origin(o)


def located_variable(g: SymbolicGraph, v: int) -> Located:
    """Graph variable ``v`` with the component and source line that declared it."""
    var = g.variables[v]
    return Located(var.name, var.component, _short(var.source))


def with_origins(exc: StructurallySingularError, g: SymbolicGraph
                 ) -> StructurallySingularError:
    """The same error with component paths and source lines for the equations it names
    (the index-based passes only know equation names)."""
    index: dict[str, int] = {}
    for i, name in enumerate(g.structure.eq_names):
        index.setdefault(name, i)
    located = []
    for loc in exc.extra_equations:
        i = index.get(loc.name)
        located.append(located_equation(g, i) if i is not None and i < len(g.origins)
                       else loc)
    where = "; ".join(f"{loc}" for loc in located[:6])
    msg = _as_written(str(exc), g) + (f"\nEquations involved: {where}" if where else "")
    extra: dict[str, Any] = ({"networks": exc.networks} if isinstance(exc, NoReferenceError)
                             else {})
    return type(exc)(msg, system=exc.system, n_equations=exc.n_equations,
                     n_unknowns=exc.n_unknowns, extra_equations=located,
                     underdetermined_variables=exc.underdetermined_variables,
                     unconnected=exc.unconnected, **extra)


def _as_written(msg: str, g: SymbolicGraph) -> str:
    """``msg`` (of an index-level pass, which names equations by their CasADi print) with
    every equation named as written (:meth:`FlatEquation.text`), longest names first so
    that a name inside another is not replaced in it."""
    names = g.structure.eq_names[:len(g.origins)]
    hits = sorted((i for i, n in enumerate(names) if n and n in msg),
                  key=lambda i: -len(names[i]))
    done: set[str] = set()
    for i in hits:
        if names[i] not in done:
            done.add(names[i])
            msg = msg.replace(names[i], g.origins[i].text(flat=True))
    return msg


def singular_context(g: SymbolicGraph, flat: FlatSystem | None = None, **wording: Any
                     ) -> SingularContext:
    """The context of a structural error on ``g``: equations and variables with component
    and source line, the equations alias elimination hid in an over-determined part and,
    with ``flat``, the unconnected connectors and the locally unbalanced components (their
    likeliest causes). ``wording`` sets ``system``, ``stage`` or ``counts``."""
    def behind(eqs: list[int]) -> list[Located]:
        return [located_origin(o) for o in g.alias_sources(eqs)]

    def unbalanced() -> list[str]:
        bad = [b for b in flat.balance if not b["balanced"] and not b["exempt"]]
        return [f"Component {b['component'] or '<top>'} (class {b['cls']}, "
                f"{_short(b['source'])}) has {b['n_equations']} equations for "
                f"{b['n_unknowns']} unknowns by Modelica's local balance rule."
                for b in bad[:3]]

    def no_reference() -> tuple[list[str], list[list[str]]]:
        try:
            networks = floating_networks(flat)
        except Exception:  # noqa: BLE001 - a hint only: never hide the structural error
            return [], []
        return ([floating_message(networks)] if networks else [],
                [net.members() for net in networks])

    return SingularContext(lambda e: located_equation(g, e), lambda v: located_variable(g, v),
                           behind=behind,
                           unconnected=list(flat.unconnected) if flat is not None else (),
                           notes=unbalanced if flat is not None else None,
                           cause=no_reference if flat is not None else None, **wording)


def check_structure(g: SymbolicGraph, flat: FlatSystem, system: str = "model") -> None:
    """Raise :class:`StructurallySingularError` unless the system is structurally regular.

    Each variable is identified with its derivatives (Pantelides' criterion, and every chain
    must be determined), so a high-index but regular system passes; the message names the
    over-determined equations and the under-determined variables with their components and
    source lines.
    """
    def counts(n_eq: int, n_chains: int) -> str:
        n_unknowns = sum(1 for v in flat.variables if v.kind != "derivative")
        return (f"{len(flat.equations)} equations for {n_unknowns} unknowns (each variable "
                f"counted together with its derivatives; {n_eq} equations for {n_chains} "
                f"unknowns after alias elimination)")

    check_pantelides_regular(g.structure, every_chain=True,
                             context=singular_context(g, flat, system=system, counts=counts))
