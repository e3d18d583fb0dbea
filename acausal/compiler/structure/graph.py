"""The bipartite equation/variable graph of a reduced system, built from its expressions.

This is the bridge between the symbolic world (CasADi residuals) and the index-based
:class:`~acausal.compiler.structure.Structure` used by every structural pass. It owns the
symbol list aligned with the structure's variables, so passes that add variables (Pantelides)
get symbols for them, and it records the solvability kind of every edge for the statistics.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from acausal.compiler.frontend.alias import AliasResult
from acausal.compiler.frontend.flatten import FlatEquation, FlatSystem, FlatVariable, _short
from acausal.compiler.structure.bipartite import UNMATCHED, Structure
from acausal.compiler.structure.index_reduction import SingularContext, check_pantelides_regular
from acausal.compiler.structure.index_reduction import _fmt as _fmt
from acausal.compiler.symbolic.linear import LinearInfo, analyse, depends, take
from acausal.compiler.symbolic.solve import (
    INVERTIBLE,
    LINEAR_PARAMETER,
    LINEAR_VARIABLE,
    invert,
    linear_kinds,
)
from acausal.errors import Located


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

    def kind_counts(self) -> dict[str, int]:
        """How many (equation, variable) edges are solvable by each rule."""
        return dict(Counter(self.kinds.values()))

    def index_of(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.structure.var_names)}


def _edges(info: LinearInfo, residuals: list[ca.SX], symbols: list[ca.SX],
           var_of_col: np.ndarray, variable_coefficients: bool, param_zero=None):
    """Incidence, solvable variables, coefficients and solvability kinds of every equation.

    The rule is :mod:`.solve`'s, applied to the whole coefficient vector at once; only the
    nonlinear occurrences are examined one by one (for a unique inverse).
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
    ok = kinds != None  # noqa: E711 - elementwise on an object array
    gl = gvar.tolist()
    pl = p.tolist()
    inc = [gl[pl[e]:pl[e + 1]] for e in range(n_eq)]
    solv = [[] for _ in range(n_eq)]
    sk = np.flatnonzero(ok)
    for e, v in zip(row[sk].tolist(), gvar[sk].tolist()):
        solv[e].append(v)
    keys = list(zip(row[sk].tolist(), gvar[sk].tolist()))
    kind_of = dict(zip(keys, kinds[sk].tolist()))
    coefs = dict(zip(keys, ca.vertsplit(take(info.coef_vec, sk)) if len(sk) else []))
    return inc, solv, coefs, kind_of


def parameter_zero_test(p_syms: list[ca.SX], p_values: list[float], t: ca.SX,
                        inputs: list[ca.SX] = ()):
    """A function classifying non-constant coefficients free of unknowns.

    It takes a list of scalar expressions or one column of them and returns two boolean
    arrays: ``zero`` (vanishes at the parameter values, t = 0 and zero inputs) and
    ``varying`` (depends on time or on a top-level input: the coefficient changes during a
    run, so it counts as a variable coefficient, not a parameter one).
    """
    P = ca.vertcat(*p_syms) if p_syms else ca.SX(0, 1)
    U = ca.vertcat(*inputs) if len(inputs) else ca.SX(0, 1)
    T = ca.vertcat(t, U)

    def classify(exprs: list[ca.SX] | ca.SX) -> tuple[np.ndarray, np.ndarray]:
        col = exprs if isinstance(exprs, ca.SX) else ca.vertcat(*exprs)
        f = ca.Function("coef", [P, U, t], [col], {"allow_free": True})
        vals = np.asarray(f(p_values, np.zeros(U.numel()), 0.0)).ravel()
        zero = (np.abs(vals) < 1e-300) | ~np.isfinite(vals)
        varying = depends(col, T)
        return zero, varying

    return classify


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
    U = ca.vertcat(*symbols) if symbols else ca.SX(0, 1)
    R = reduced.residual_vector()
    info = analyse(R, U, t)
    inc, solv, coefs, kinds = _edges(info, residuals, symbols, np.arange(len(symbols)),
                                     variable_coefficients, param_zero)
    eq_names = [_eq_name(o) for o in origins]
    struct = Structure(len(variables), inc, solv, var_to_diff, [UNMATCHED] * len(residuals),
                       names, eq_names)
    g = SymbolicGraph(struct, symbols, variables, residuals, origins, coefs, kinds, t,
                      variable_coefficients)
    g.param_zero = param_zero
    g.reduced = reduced
    return g


def _eq_name(o: FlatEquation) -> str:
    return f"{o.lhs} == {o.rhs}"


def ensure_symbols(g: SymbolicGraph) -> None:
    """Create symbols (and FlatVariables) for variables a pass has added to the structure."""
    s = g.structure
    diff_to_var = s.diff_to_var()
    while len(g.symbols) < s.n_vars:
        i = len(g.symbols)
        name = s.var_names[i]
        base = diff_to_var[i]
        parent = g.variables[base] if base != UNMATCHED else None
        g.symbols.append(ca.SX.sym(name))
        g.variables.append(FlatVariable(name, g.symbols[-1], "derivative",
                                        parent.component if parent else "",
                                        parent.source if parent else "",
                                        derivative_of=parent.name if parent else None))


def differentiate_equation(g: SymbolicGraph, struct: Structure, eq: int
                           ) -> tuple[list[int], list[int]]:
    """Symbolic time derivative of equation ``eq`` (chain rule through ``der``).

    Used as the ``differentiate`` callback of Pantelides: appends the new residual to the
    graph, so that its index equals the equation index the structure will give it.
    """
    g.structure = struct
    r = g.residuals[eq]
    vs = struct.incidence[eq]
    dvs = [struct.diff_var(v) for v in vs]
    ensure_symbols(g)
    dr = ca.jacobian(r, g.t)
    if vs:
        dr = dr + ca.jtimes(r, ca.vertcat(*[g.symbols[v] for v in vs]),
                            ca.vertcat(*[g.symbols[d] for d in dvs]))
    new_index = len(g.residuals)
    g.residuals.append(dr)
    o = g.origins[eq]
    g.origins.append(FlatEquation(o.lhs, o.rhs, o.component, o.source, o.cls,
                                  "differentiated", f"der({o.label or 'eq'})"))
    cand = sorted(set(vs) | set(dvs))
    U = ca.vertcat(*[g.symbols[v] for v in cand])
    info = analyse(dr, U, g.t)
    inc, solv, coefs, kinds = _edges(info, [dr], g.symbols, np.array(cand, dtype=np.int64),
                                     g.variable_coefficients, g.param_zero)
    for (le, v), c in coefs.items():
        g.coef[(new_index, v)] = c
        g.kinds[(new_index, v)] = kinds[(le, v)]
    return inc[0], solv[0]


def _located_eq(g: SymbolicGraph, e: int) -> Located:
    o = g.origins[e]
    text = g.structure.eq_names[e] if e < len(g.structure.eq_names) else f"{o.lhs} == {o.rhs}"
    if o.kind == "differentiated" and not text.startswith("der("):
        text = f"der({text})"
    return Located(text, o.component, _short(o.source))


def _located_var(g: SymbolicGraph, v: int) -> Located:
    var = g.variables[v]
    return Located(var.name, var.component, _short(var.source))


def singular_context(g: SymbolicGraph, flat: FlatSystem | None = None, **wording: Any
                     ) -> SingularContext:
    """The context of a structural error on ``g``: equations and variables with component
    and source line, the equations alias elimination hid in an over-determined part and,
    with ``flat``, the unconnected connectors and the locally unbalanced components (their
    likeliest causes). ``wording`` sets ``system``, ``stage`` or ``counts``."""
    def behind(eqs: list[int]) -> list[Located]:
        return [Located(f"{o.lhs} == {o.rhs}", o.component, _short(o.source))
                for o in g.alias_sources(eqs)]

    def unbalanced() -> list[str]:
        bad = [b for b in flat.balance if not b["balanced"] and not b["exempt"]]
        return [f"Component {b['component'] or '<top>'} (class {b['cls']}, "
                f"{_short(b['source'])}) has {b['n_equations']} equations for "
                f"{b['n_unknowns']} unknowns by Modelica's local balance rule."
                for b in bad[:3]]

    return SingularContext(lambda e: _located_eq(g, e), lambda v: _located_var(g, v),
                           behind=behind,
                           unconnected=list(flat.unconnected) if flat is not None else (),
                           notes=unbalanced if flat is not None else None, **wording)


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
