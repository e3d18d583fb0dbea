"""The structural compiler's last passes and its result in plain data.

:func:`reduce_index` (Pantelides and dummy derivatives on a graph), :func:`sort_blocks`
(the regularity check after state selection and BLT sorting) and :func:`causal_plan` (each
block an assignment or a torn algebraic system) are functions of their inputs; the driver
:mod:`acausal.compiler.pipeline` composes them with the earlier passes and keeps every
intermediate on :class:`CausalSystem`, which the back end (code generation, statistics,
report) reads.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

from acausal.compiler.frontend.alias import AliasResult
from acausal.compiler.frontend.events import EventSystem
from acausal.compiler.frontend.flat import FlatSystem, FlatVariable
from acausal.compiler.structure.bipartite import UNMATCHED, Structure
from acausal.compiler.structure.blt import Block, blt
from acausal.compiler.structure.diagnostics import (
    constraint_names,
    require_regular,
    state_selection_messages,
)
from acausal.compiler.structure.graph import (
    SymbolicGraph,
    located_equation,
    located_variable,
    singular_context,
    with_origins,
)
from acausal.compiler.structure.index_reduction import PantelidesResult, pantelides
from acausal.compiler.structure.linear_reduce import LinearReduction
from acausal.compiler.structure.state_selection import (
    StateSelection,
    dummy_derivatives,
    hint_conflicts,
)
from acausal.compiler.structure.state_sets import StateSets
from acausal.compiler.structure.tearing import TornBlock, tear
from acausal.compiler.symbolic.solve import LINEAR_VARIABLE
from acausal.errors import (
    CompilerWarning,
    IndexReductionError,
    Located,
    ParameterError,
    StructurallySingularError,
)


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
    state_check : check the chosen dummy derivatives numerically at the start point (the
        Jacobian of each constraint level with respect to them, at the start values and
        parameter values) and choose another admissible set where they are singular there
        (see :func:`~acausal.compiler.structure.state_selection.dummy_derivatives`).
    dynamic_state_selection : ``"auto"`` (default) selects states at run time in the
        constraint blocks whose candidates carry no ``state_select`` hint and whose
        dummy-derivative Jacobian depends on the unknowns; ``"off"`` keeps the static
        selection everywhere (see :mod:`acausal.compiler.structure.state_sets`).
    """

    solvability: str = "permissive"
    alias: bool = True
    tearing: bool = True
    index_reduction: bool = True
    linear_reduce: bool = True
    state_check: bool = True
    dynamic_state_selection: str = "auto"
    units: str = "error"

    def check(self) -> None:
        """Raise :class:`~acausal.errors.ParameterError` for an unknown solvability rule."""
        if self.solvability not in ("permissive", "conservative"):
            raise ParameterError(f"solvability={self.solvability!r}: expected 'permissive' "
                                 "or 'conservative'", path="solvability")
        if self.dynamic_state_selection not in ("auto", "off"):
            raise ParameterError(f"dynamic_state_selection={self.dynamic_state_selection!r}: "
                                 "expected 'auto' or 'off'", path="dynamic_state_selection")
        if self.units not in ("error", "warn", "off"):
            raise ParameterError(f"units={self.units!r}: expected 'error', 'warn' or 'off'",
                                 path="units")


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
    state_sets: StateSets | None = None   # dynamic state selection: the alternatives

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


def reduce_index(g: SymbolicGraph, options: CompileOptions, flat: FlatSystem | None = None,
                 events: EventSystem | None = None
                 ) -> tuple[SymbolicGraph, PantelidesResult | None, StateSelection]:
    """Pantelides and dummy derivatives on ``g``: the index-reduced graph (a new one; ``g`` is
    unchanged), Pantelides' result and the state selection. With index reduction off, every
    variable with a derivative is a state and ``g`` is returned as it is.

    The state priorities (``state_select``) decide the dummy derivatives across the whole
    system. With ``options.state_check`` and ``flat`` (for the parameter values; ``events``
    for the discrete start values) the choice is checked at the start point and replaced
    where it is singular there; ``selection.notes`` says where and why. A
    ``state_select="never"`` variable that must be a state is a
    :class:`~acausal.errors.CompilerWarning` (also in ``selection.warnings``), an
    ``"always"`` one that cannot be a state an :class:`~acausal.errors.IndexReductionError`;
    both name the constraint equations that decide it, as written, with component and
    source line.
    """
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
    priority = [v.state_priority for v in reduced.variables]
    jacobian = None
    if options.state_check and flat is not None:
        known = [(q.symbol, float(q.value)) for q in flat.parameters]
        known += [(u.symbol, float(u.start or 0.0)) for u in flat.inputs]
        known += [(d.symbol, float(d.start or 0.0)) for d in (events.discrete if events else [])]
        known.append((flat.time, 0.0))

        def jacobian(eqs: list[int], vars_: list[int]) -> Any:
            return reduced.jacobian_at(eqs, vars_, known)
    try:
        sel = dummy_derivatives(pres, priority=priority, jacobian=jacobian)
    except StructurallySingularError as exc:
        raise with_origins(exc, reduced) from None
    names = reduced.structure.var_names
    antider = reduced.structure.diff_to_eq()

    def locate_eq(e: int) -> Located:
        return located_equation(reduced, e)

    if any(lv.chosen != lv.structural for lv in sel.levels):
        plain = dummy_derivatives(pres, priority=priority)
        inc = reduced.structure.incidence
        for lv in sel.levels:
            if lv.chosen != lv.structural:
                swapped = set(lv.chosen) ^ set(lv.structural)
                near = sorted(lv.eqs, key=lambda e: not swapped & set(inc[e]))
                sel.notes.append(f"{lv.reason}; in the constraints "
                                 f"{constraint_names(near, locate_eq, antider, 3)}")
        sel.notes.append(f"States chosen: {', '.join(names[v] for v in sel.states)} "
                         f"(structurally: {', '.join(names[v] for v in plain.states)})")
    conflicts = hint_conflicts(pres, sel, priority)
    errors, warns = state_selection_messages(
        conflicts, names, locate_eq, lambda v: located_variable(reduced, v), antider)
    for msg in warns:
        sel.warnings.append(msg)
        warnings.warn(msg, CompilerWarning, stacklevel=2)
    if errors:
        raise IndexReductionError(
            "State selection cannot honour state_select=\"always\":\n  " + "\n  ".join(errors),
            system="model", n_equations=len(sel.dummy_derivatives), n_unknowns=0,
            extra_equations=[located_equation(reduced, e) for c in conflicts
                             if c.hint == "always" for e in c.eqs])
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
