"""The compiler driver: flatten → aliases → graph → check → Pantelides → dummy derivatives →
matching → BLT → tearing → causal plan. Each stage is a separate module; this file only
chains them and turns failures into errors that name equations and variables.
"""

from __future__ import annotations

import time as _time
from collections.abc import Mapping
from typing import Any

import casadi as ca

from acausal.compiler.frontend.alias import eliminate_aliases
from acausal.compiler.frontend.flatten import FlatSystem, flatten
from acausal.compiler.gc_pause import gc_paused
from acausal.compiler.structure.bipartite import UNMATCHED
from acausal.compiler.structure.blt import blt
from acausal.compiler.structure.causal import CausalSystem, CompileOptions, Step
from acausal.compiler.structure.graph import (
    SymbolicGraph,
    _located_eq,
    build_graph,
    check_structure,
    differentiate_equation,
    ensure_symbols,
    parameter_zero_test,
    singular_context,
)
from acausal.compiler.structure.index_reduction import (
    StateSelection,
    dummy_derivatives,
    pantelides,
    require_regular,
)
from acausal.compiler.structure.linear_reduce import reduce_linear
from acausal.compiler.structure.tearing import TornBlock, tear
from acausal.compiler.symbolic.solve import LINEAR_VARIABLE
from acausal.errors import StructurallySingularError


def _is_linear_block(g: SymbolicGraph, eqs: list[int], vars_: list[int]) -> bool:
    R = ca.vertcat(*[g.residuals[e] for e in eqs])
    V = ca.vertcat(*[g.symbols[v] for v in vars_])
    J = ca.jacobian(R, V)
    if J.nnz() == 0:
        return True
    return ca.jacobian(ca.vertcat(*J.nonzeros()), V).nnz() == 0


@gc_paused
def analyse_structure(flat: FlatSystem, options: CompileOptions | None = None
                      ) -> CausalSystem:
    """Run every structural pass on a flat system and return the causal plan."""
    opts = options or CompileOptions()
    if opts.solvability not in ("permissive", "conservative"):
        from acausal.errors import ParameterError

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
    stage = (" after index reduction (the state selection left no regular assignment)"
             if opts.index_reduction else
             " with index reduction off (every variable with a derivative is a state; a "
             "higher-index model needs index_reduction=True)")
    eq_match, _ = require_regular(s.incidence, s.n_vars, singular_context(g, flat, stage=stage),
                                  var_allowed=unknown)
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
    # ``tear`` reads ``solvable`` only for the block's equations: build just those rows.
    safe = {e: [v for v in s.solvable[e] if g.kinds.get((e, v)) != LINEAR_VARIABLE]
            for e in eqs}
    if all(len(safe[e]) == len(s.solvable[e]) for e in eqs):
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
