"""The structural compiler's last passes and its result in plain data.

:func:`reduce_index` (Pantelides and dummy derivatives on a graph), :func:`sort_blocks`
(the regularity check after state selection and BLT sorting) and :func:`causal_plan` (each
block an assignment or a torn algebraic system) are functions of their inputs; the driver
:mod:`acausal.compiler.pipeline` composes them with the earlier passes and keeps every
intermediate on :class:`CausalSystem`, which the back end (code generation, statistics,
report) reads.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from acausal.compiler.frontend.alias import AliasResult
from acausal.compiler.frontend.events import EventSystem
from acausal.compiler.frontend.flat import FlatSystem, FlatVariable
from acausal.compiler.structure.bipartite import UNMATCHED, Structure
from acausal.compiler.structure.blt import Block, blt
from acausal.compiler.structure.diagnostics import require_regular
from acausal.compiler.structure.graph import SymbolicGraph, singular_context, with_origins
from acausal.compiler.structure.index_reduction import (
    PantelidesResult,
    StateSelection,
    dummy_derivatives,
    pantelides,
)
from acausal.compiler.structure.linear_reduce import LinearReduction
from acausal.compiler.structure.tearing import TornBlock, tear
from acausal.compiler.symbolic.solve import LINEAR_VARIABLE
from acausal.errors import ParameterError, StructurallySingularError


@dataclass
class CompileOptions:
    """Switches of the structural compiler.

    solvability : ``"permissive"`` (default) lets an equation be solved for a variable whose
        coefficient depends on other variables; ``"conservative"`` only allows constant or
        parameter coefficients (ModelingToolkit's rule). See
        :mod:`acausal.compiler.symbolic.solve`.
    alias : run alias elimination.
    tearing : tear algebraic loops (otherwise every loop variable is an iteration variable).
    index_reduction : run Pantelides and dummy derivatives.
    linear_reduce : find constraints hidden in linear combinations of the constant-coefficient
        equations (see :mod:`acausal.compiler.structure.linear_reduce`).
    """

    solvability: str = "permissive"
    alias: bool = True
    tearing: bool = True
    index_reduction: bool = True
    linear_reduce: bool = True

    def check(self) -> None:
        """Raise :class:`~acausal.errors.ParameterError` for an unknown solvability rule."""
        if self.solvability not in ("permissive", "conservative"):
            raise ParameterError(f"solvability={self.solvability!r}: expected 'permissive' "
                                 "or 'conservative'", path="solvability")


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
    """Everything the structural compiler decided, in plain data, with every intermediate.

    ``graph`` is the final (index-reduced) graph the plan refers to; ``built`` the graph as
    built from the alias-reduced system, ``linear`` what the hidden-constraint pass found
    (``linear.graph`` the graph it returned), ``blocks`` the BLT blocks before tearing,
    ``events`` the discrete part (conditions, zero crossings, the event-iteration step).
    """

    flat: FlatSystem
    reduced: AliasResult
    graph: SymbolicGraph
    pantelides: PantelidesResult | None
    selection: StateSelection
    steps: list[Step]
    states: list[int]
    timings: dict[str, float] = field(default_factory=dict)
    options: CompileOptions = field(default_factory=CompileOptions)
    built: SymbolicGraph | None = None
    linear: LinearReduction | None = None
    blocks: list[Block] = field(default_factory=list)
    events: EventSystem | None = None

    @property
    def structure(self) -> Structure:
        return self.graph.structure

    def __str__(self) -> str:
        g = self.graph
        n_sys = sum(1 for st in self.steps if st.kind == "system")
        lines = [f"CausalSystem {self.flat.name}: {len(self.states)} states, "
                 f"{len(self.steps)} steps ({n_sys} algebraic systems)",
                 "  states: " + ", ".join(g.variables[v].name for v in self.states)]
        for k, st in enumerate(self.steps):
            names = ", ".join(g.variables[v].name for v in st.vars)
            if st.kind == "assign":
                lines.append(f"  {k:4d} assign {names} from {g.structure.eq_names[st.eqs[0]]}")
            else:
                tv = ", ".join(g.variables[v].name for v in st.torn.tearing_vars)
                lines.append(f"  {k:4d} {'linear' if st.linear else 'nonlinear'} system of "
                             f"{st.size} in {names}; iteration variables: {tv}")
        return "\n".join(lines)


def reduce_index(g: SymbolicGraph, options: CompileOptions
                 ) -> tuple[SymbolicGraph, PantelidesResult | None, StateSelection]:
    """Pantelides and dummy derivatives on ``g``: the index-reduced graph (a new one; ``g`` is
    unchanged), Pantelides' result and the state selection. With index reduction off, every
    variable with a derivative is a state and ``g`` is returned as it is."""
    if not options.index_reduction:
        s = g.structure
        return g, None, StateSelection(states=[v for v in range(s.n_vars)
                                               if s.var_to_diff[v] != UNMATCHED])
    work = g.differentiator()
    try:
        pres = pantelides(g.structure, differentiate=work.differentiate)
    except StructurallySingularError as exc:
        raise with_origins(exc, work) from None
    reduced = work.with_structure(pres.structure)
    sel = dummy_derivatives(pres, priority=[v.state_priority for v in reduced.variables])
    return reduced, pres, sel


def sort_blocks(g: SymbolicGraph, flat: FlatSystem, sel: StateSelection,
                options: CompileOptions) -> list[Block]:
    """Match the unknowns left by the state selection (raising a located diagnosis if the
    selection left no regular assignment) and sort them into BLT blocks."""
    s = g.structure
    unknown = sel.unknown_mask(s.n_vars)
    stage = (" after index reduction (the state selection left no regular assignment)"
             if options.index_reduction else
             " with index reduction off (every variable with a derivative is a state; a "
             "higher-index model needs index_reduction=True)")
    eq_match, _ = require_regular(s.incidence, s.n_vars, singular_context(g, flat, stage=stage),
                                  var_allowed=unknown)
    return blt(s.incidence, eq_match, list(range(s.n_eqs)), unknown)


def causal_plan(g: SymbolicGraph, blocks: list[Block], options: CompileOptions
                ) -> list[Step]:
    """Each block an explicit assignment (one equation solvable for its variable) or an
    algebraic system, torn when ``options.tearing``."""
    s = g.structure
    priority = [_tearing_priority(v) for v in g.variables]
    steps: list[Step] = []
    for b in blocks:
        if len(b.eqs) == 1 and b.vars[0] in s.solvable[b.eqs[0]]:
            steps.append(Step("assign", list(b.eqs), list(b.vars),
                              solve_kind=g.solvability(b.eqs[0], b.vars[0]) or ""))
            continue
        linear = g.is_linear_block(b.eqs, b.vars)
        if options.tearing and len(b.eqs) > 1:
            torn = _tear_preferring_safe(g, b.eqs, b.vars, priority)
        else:
            torn = TornBlock(list(b.eqs), list(b.vars), list(b.vars), list(b.eqs), [])
        steps.append(Step("system", list(b.eqs), list(b.vars), torn, linear))
    return steps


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
    safe = {e: [v for v in s.solvable[e] if g.solvability(e, v) != LINEAR_VARIABLE]
            for e in eqs}
    if all(len(safe[e]) == len(s.solvable[e]) for e in eqs):
        return torn
    torn_safe = tear(eqs, vars_, s.incidence, safe, priority=priority)
    return torn if torn.n_tearing < torn_safe.n_tearing else torn_safe


def _tearing_priority(v: FlatVariable) -> float:
    """Prefer iteration variables with a user-given start value (a good Newton guess)."""
    return (1.0 if v.start_given else 0.0) + (0.5 if v.kind != "derivative" else 0.0)
