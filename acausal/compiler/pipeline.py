"""The compiler driver: flatten → aliases → graph → check → Pantelides → dummy derivatives →
matching → BLT → tearing → causal plan. Each stage is a separate module; this file only
chains them and turns failures into errors that name equations and variables.
"""

from __future__ import annotations

import time as _time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca

from ..errors import Located, StructurallySingularError
from .alias import AliasResult, eliminate_aliases
from .blt import blt
from .flatten import FlatSystem, _short, flatten, paused_gc
from .graph import (
    SymbolicGraph,
    build_graph,
    differentiate_equation,
    ensure_symbols,
    parameter_zero_test,
)
from .index_reduction import PantelidesResult, StateSelection, dummy_derivatives, pantelides
from .linear_reduce import reduce_linear
from .matching import dulmage_mendelsohn, maximum_matching
from .solve import LINEAR_VARIABLE
from .structure import UNMATCHED, Structure
from .tearing import TornBlock, tear


@dataclass
class CompileOptions:
    """Switches of the structural compiler.

    solvability : ``"permissive"`` (default) lets an equation be solved for a variable whose
        coefficient depends on other variables; ``"conservative"`` only allows constant or
        parameter coefficients (ModelingToolkit's rule). See :mod:`acausal.compiler.solve`.
    alias : run alias elimination.
    tearing : tear algebraic loops (otherwise every loop variable is an iteration variable).
    index_reduction : run Pantelides and dummy derivatives.
    linear_reduce : find constraints hidden in linear combinations of the constant-coefficient
        equations (see :mod:`acausal.compiler.linear_reduce`).
    """

    solvability: str = "permissive"
    alias: bool = True
    tearing: bool = True
    index_reduction: bool = True
    linear_reduce: bool = True


@dataclass
class Step:
    """One step of the causal plan: an assignment or an algebraic system."""

    kind: str                    # "assign" or "system"
    eqs: list[int]
    vars: list[int]
    torn: TornBlock | None = None
    linear: bool = True
    solve_kind: str = ""         # for assignments: the solvability kind used

    @property
    def size(self) -> int:
        return len(self.eqs)

    @property
    def size_torn(self) -> int:
        return len(self.torn.tearing_vars) if self.torn is not None else len(self.eqs)


@dataclass
class CausalSystem:
    """Everything the structural compiler decided, in plain data."""

    flat: FlatSystem
    reduced: AliasResult
    graph: SymbolicGraph
    pantelides: PantelidesResult | None
    selection: StateSelection
    steps: list[Step]
    states: list[int]
    timings: dict[str, float] = field(default_factory=dict)
    options: CompileOptions = field(default_factory=CompileOptions)

    @property
    def structure(self) -> Structure:
        return self.graph.structure


def _located_eq(g: SymbolicGraph, e: int) -> Located:
    o = g.origins[e]
    text = g.structure.eq_names[e] if e < len(g.structure.eq_names) else f"{o.lhs} == {o.rhs}"
    if o.kind == "differentiated" and not text.startswith("der("):
        text = f"der({text})"
    return Located(text, o.component, _short(o.source))


def _located_var(g: SymbolicGraph, v: int) -> Located:
    var = g.variables[v]
    return Located(var.name, var.component, _short(var.source))


def _fmt(items: list[Located], limit: int = 12) -> str:
    s = "\n".join(f"    {i}" for i in items[:limit])
    if len(items) > limit:
        s += f"\n    ... and {len(items) - limit} more"
    return s


def check_structure(g: SymbolicGraph, flat: FlatSystem, system: str = "model") -> None:
    """Raise :class:`StructurallySingularError` unless the system is structurally regular.

    Each variable is identified with its derivatives (Pantelides' criterion), so a high-index
    but regular system passes; the message names the over-determined equations and the
    under-determined variables with their components and source lines.
    """
    s = g.structure
    roots = s.roots()
    chain_inc = [sorted({roots[v] for v in row}) for row in s.incidence]
    allowed = [roots[v] == v for v in range(s.n_vars)]
    n_chains = sum(allowed)
    eq_match, var_match = maximum_matching(chain_inc, s.n_vars, var_allowed=allowed)
    ok_eqs = all(m != UNMATCHED for m in eq_match)
    ok_vars = all(var_match[v] != UNMATCHED for v in range(s.n_vars) if allowed[v])
    if ok_eqs and ok_vars:
        return
    dm = dulmage_mendelsohn(chain_inc, s.n_vars, eq_match, var_match, var_allowed=allowed)
    extra = [_located_eq(g, e) for e in dm.overdetermined_eqs]
    hidden = [Located(f"{o.lhs} == {o.rhs}", o.component, _short(o.source))
              for o in g.alias_sources(dm.overdetermined_eqs)]
    under = [_located_var(g, v) for v in dm.underdetermined_vars]
    n_eq = s.n_eqs
    lines = [f"The {system} is structurally singular: {len(flat.equations)} equations for "
             f"{sum(1 for v in flat.variables if v.kind != 'derivative')} unknowns (each "
             f"variable counted together with its derivatives; {n_eq} equations for "
             f"{n_chains} unknowns after alias elimination)."]
    if n_eq > n_chains:
        lines[0] += f" There are {n_eq - n_chains} equation(s) too many."
    elif n_eq < n_chains:
        lines[0] += f" There are {n_chains - n_eq} equation(s) missing."
    if extra:
        lines.append("Over-determined: these equations cannot all hold for their variables "
                     "(one is redundant or conflicting; which one is a best guess):")
        lines.append(_fmt(extra))
        if dm.overdetermined_vars:
            lines.append("  ...for the variables: " + ", ".join(
                g.variables[v].name for v in dm.overdetermined_vars[:12]))
        if hidden:
            lines.append("  ...after alias elimination substituted these equations into them "
                         "(the conflict may be among them):")
            lines.append(_fmt(hidden))
            extra = extra + hidden
    if under:
        lines.append("Under-determined: no equation determines these variables "
                     "(best guess):")
        lines.append(_fmt(under))
    unconnected = [c for c in flat.unconnected]
    if unconnected and under:
        lines.append("Unconnected connectors (their flows were set to zero): " +
                     ", ".join(unconnected[:12]))
    bad = [b for b in flat.balance if not b["balanced"] and not b["exempt"]]
    for b in bad[:3]:
        lines.append(f"Component {b['component'] or '<top>'} (class {b['cls']}, "
                     f"{_short(b['source'])}) has {b['n_equations']} equations for "
                     f"{b['n_unknowns']} unknowns by Modelica's local balance rule.")
    raise StructurallySingularError("\n".join(lines), system=system, n_equations=n_eq,
                                    n_unknowns=n_chains, extra_equations=extra,
                                    underdetermined_variables=under,
                                    unconnected=list(flat.unconnected))


def _is_linear_block(g: SymbolicGraph, eqs: list[int], vars_: list[int]) -> bool:
    R = ca.vertcat(*[g.residuals[e] for e in eqs])
    V = ca.vertcat(*[g.symbols[v] for v in vars_])
    J = ca.jacobian(R, V)
    if J.nnz() == 0:
        return True
    return ca.jacobian(ca.vertcat(*J.nonzeros()), V).nnz() == 0


@paused_gc()
def analyse_structure(flat: FlatSystem, options: CompileOptions | None = None
                      ) -> CausalSystem:
    """Run every structural pass on a flat system and return the causal plan."""
    opts = options or CompileOptions()
    if opts.solvability not in ("permissive", "conservative"):
        from ..errors import ParameterError

        raise ParameterError(f"solvability={opts.solvability!r}: expected 'permissive' or "
                             "'conservative'", path="solvability")
    timings: dict[str, float] = {}
    t0 = _time.perf_counter()
    reduced = eliminate_aliases(flat, enabled=opts.alias)
    timings["alias"] = _time.perf_counter() - t0

    t0 = _time.perf_counter()
    g = build_graph(reduced, flat.time,
                    variable_coefficients=opts.solvability == "permissive",
                    param_zero=parameter_zero_test([q.symbol for q in flat.parameters],
                                                   [q.value for q in flat.parameters],
                                                   flat.time,
                                                   [u.symbol for u in flat.inputs]))
    timings["graph"] = _time.perf_counter() - t0

    t0 = _time.perf_counter()
    if opts.linear_reduce:
        reduce_linear(g, flat)
    timings["linear_reduce"] = _time.perf_counter() - t0

    t0 = _time.perf_counter()
    check_structure(g, flat)
    timings["matching"] = _time.perf_counter() - t0

    t0 = _time.perf_counter()
    pres = None
    if opts.index_reduction:
        try:
            pres = pantelides(g.structure,
                              differentiate=lambda s, e: differentiate_equation(g, s, e))
        except StructurallySingularError as exc:
            raise _with_origins(exc, g) from None
        g.structure = pres.structure
        ensure_symbols(g)
        priority = [v.state_priority for v in g.variables]
        sel = dummy_derivatives(pres, priority=priority)
    else:
        s = g.structure
        sel = StateSelection(states=[v for v in range(s.n_vars)
                                     if s.var_to_diff[v] != UNMATCHED])
    timings["index_reduction"] = _time.perf_counter() - t0

    s = g.structure
    t0 = _time.perf_counter()
    unknown = sel.unknown_mask(s.n_vars)
    eq_match, var_match = maximum_matching(s.incidence, s.n_vars, var_allowed=unknown)
    if any(m == UNMATCHED for m in eq_match) or any(
            var_match[v] == UNMATCHED for v in range(s.n_vars) if unknown[v]):
        dm = dulmage_mendelsohn(s.incidence, s.n_vars, eq_match, var_match,
                                var_allowed=unknown)
        extra = [_located_eq(g, e) for e in dm.overdetermined_eqs]
        under = [_located_var(g, v) for v in dm.underdetermined_vars]
        raise StructurallySingularError(
            "After index reduction the system is structurally singular (the state selection "
            "left no regular assignment).\nOver-determined:\n" + _fmt(extra) +
            "\nUnder-determined:\n" + _fmt(under), system="model",
            n_equations=s.n_eqs, n_unknowns=sum(unknown), extra_equations=extra,
            underdetermined_variables=under)
    blocks = blt(s.incidence, eq_match, list(range(s.n_eqs)), unknown)
    timings["blt"] = _time.perf_counter() - t0

    t0 = _time.perf_counter()
    priority = [_tearing_priority(v) for v in g.variables]
    steps: list[Step] = []
    for b in blocks:
        if len(b.eqs) == 1 and b.vars[0] in s.solvable[b.eqs[0]]:
            steps.append(Step("assign", list(b.eqs), list(b.vars),
                              solve_kind=g.kinds.get((b.eqs[0], b.vars[0]), "")))
            continue
        linear = _is_linear_block(g, b.eqs, b.vars)
        if opts.tearing and len(b.eqs) > 1:
            torn = _tear_preferring_safe(g, b.eqs, b.vars, priority)
        else:
            torn = TornBlock(list(b.eqs), list(b.vars), list(b.vars), list(b.eqs), [])
        steps.append(Step("system", list(b.eqs), list(b.vars), torn, linear))
    timings["tearing"] = _time.perf_counter() - t0
    return CausalSystem(flat, reduced, g, pres, sel, steps, sorted(sel.states), timings, opts)


def _tear_preferring_safe(g: SymbolicGraph, eqs: list[int], vars_: list[int],
                          priority: list[float]) -> TornBlock:
    """Tear a block, avoiding divisions by variable coefficients when they buy nothing.

    With the permissive rule the block is torn twice: once with only the safe solutions
    (constant or parameter coefficient, unique inverse) and once with all. The safe tearing
    is kept unless the permissive one needs fewer tearing variables: a variable coefficient
    can reach zero during a run (a planar four-bar's joint solved for a force through a
    rotation entry that is 0 in the plane), and the tearing heuristic does not always profit
    from the extra freedom (the four-bar's 100-equation block: 7 tearing variables with safe
    solutions only, 17 with all).
    """
    s = g.structure
    torn = tear(eqs, vars_, s.incidence, s.solvable, priority=priority)
    if not g.variable_coefficients:
        return torn
    safe = dict(enumerate(s.solvable))
    risky = False
    for e in eqs:
        row = [v for v in s.solvable[e] if g.kinds.get((e, v)) != LINEAR_VARIABLE]
        risky |= len(row) != len(s.solvable[e])
        safe[e] = row
    if not risky:
        return torn
    torn_safe = tear(eqs, vars_, s.incidence, safe, priority=priority)
    return torn if torn.n_tearing < torn_safe.n_tearing else torn_safe


def _with_origins(exc: StructurallySingularError, g: SymbolicGraph
                  ) -> StructurallySingularError:
    """The same error with component paths and source lines for the equations it names
    (the index-based passes only know equation names)."""
    index = {}
    for i, name in enumerate(g.structure.eq_names):
        index.setdefault(name, i)
    located = []
    for loc in exc.extra_equations:
        i = index.get(loc.name)
        located.append(_located_eq(g, i) if i is not None and i < len(g.origins) else loc)
    where = "; ".join(f"{loc}" for loc in located[:6])
    msg = str(exc) + (f"\nEquations involved: {where}" if where else "")
    new = type(exc)(msg, system=exc.system, n_equations=exc.n_equations,
                    n_unknowns=exc.n_unknowns, extra_equations=located,
                    underdetermined_variables=exc.underdetermined_variables,
                    unconnected=exc.unconnected)
    return new


def _tearing_priority(v) -> float:
    """Prefer iteration variables with a user-given start value (a good Newton guess)."""
    return (1.0 if v.start_given else 0.0) + (0.5 if v.kind != "derivative" else 0.0)


def compile_structure(model: Any, overrides: Mapping[str, Any] | None = None,
                      options: CompileOptions | None = None) -> CausalSystem:
    """Flatten and analyse ``model``: the structural half of :func:`acausal.compile`."""
    t0 = _time.perf_counter()
    flat = flatten(model, overrides)
    t_flat = _time.perf_counter() - t0
    cs = analyse_structure(flat, options)
    cs.timings = {"flatten": t_flat, **cs.timings}
    return cs
