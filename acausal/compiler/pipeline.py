"""The compiler driver: flatten (with the unit check) → events → aliases → graph → hidden
constraints → check → index reduction → BLT → tearing → causal plan (→ the alternatives of
dynamic state selection).

Each stage is a function of its input in its own module; this file only composes them, times
them and keeps every intermediate on the :class:`~acausal.compiler.structure.causal.
CausalSystem` it returns, so that a user can stop after any stage and look.
"""

from __future__ import annotations

import contextlib
import time as _time
from collections.abc import Iterator, Mapping
from typing import Any

from acausal.compiler.frontend.alias import eliminate_aliases
from acausal.compiler.frontend.events import extract_events
from acausal.compiler.frontend.flat import FlatSystem
from acausal.compiler.frontend.flatten import flatten
from acausal.compiler.gc_pause import gc_paused
from acausal.compiler.structure.blt import Block
from acausal.compiler.structure.causal import (
    CausalSystem,
    CompileOptions,
    Step,
    causal_plan,
    reduce_index,
    sort_blocks,
)
from acausal.compiler.structure.graph import (
    SymbolicGraph,
    build_graph,
    check_structure,
    parameter_zero_test,
)
from acausal.compiler.structure.index_reduction import PantelidesResult
from acausal.compiler.structure.linear_reduce import reduce_linear
from acausal.compiler.structure.state_selection import StateSelection
from acausal.compiler.structure.state_sets import StateSets, state_set_alternatives
from acausal.errors import StructurallySingularError


@contextlib.contextmanager
def _timed(timings: dict[str, float], stage: str) -> Iterator[None]:
    t0 = _time.perf_counter()
    try:
        yield
    finally:
        timings[stage] = _time.perf_counter() - t0


@gc_paused
def analyse_structure(flat: FlatSystem, options: CompileOptions | None = None
                      ) -> CausalSystem:
    """Run every structural pass on a flat system and return the causal plan."""
    opts = options or CompileOptions()
    opts.check()
    timings: dict[str, float] = {}
    with _timed(timings, "events"):
        flat, events = extract_events(flat)
    with _timed(timings, "alias"):
        reduced = eliminate_aliases(flat, enabled=opts.alias)
    with _timed(timings, "graph"):
        built = build_graph(reduced, flat.time,
                            variable_coefficients=opts.solvability == "permissive",
                            param_zero=parameter_zero_test([q.symbol for q in flat.parameters],
                                                           [q.value for q in flat.parameters],
                                                           flat.time,
                                                           [u.symbol for u in flat.inputs],
                                                           events.known))
    with _timed(timings, "linear_reduce"):
        linear = reduce_linear(built, flat) if opts.linear_reduce else None
        g = linear.graph if linear is not None else built
    with _timed(timings, "matching"):
        check_structure(g, flat)
    with _timed(timings, "index_reduction"):
        g, pres, sel = reduce_index(g, opts, flat, events)
    with _timed(timings, "blt"):
        blocks = sort_blocks(g, flat, sel, opts)
    with _timed(timings, "tearing"):
        steps = causal_plan(g, blocks, opts)
    sets = None
    if pres is not None and opts.dynamic_state_selection != "off":
        with _timed(timings, "state_sets"):
            sets = _state_sets(g, flat, pres, sel, blocks, steps, opts)
    return CausalSystem(flat, reduced, g, pres, sel, steps, sorted(sel.states), timings, opts,
                        built=built, linear=linear, blocks=blocks, events=events,
                        state_sets=sets)


def _state_sets(g: SymbolicGraph, flat: FlatSystem, pres: PantelidesResult,
                sel: StateSelection, blocks: list[Block], steps: list[Step],
                opts: CompileOptions) -> StateSets | None:
    """The alternatives of dynamic state selection, each with its BLT blocks and causal plan
    (the first is the static selection with ``blocks`` and ``steps``); alternatives that
    leave no regular assignment are dropped. None: the static selection is the only one."""
    sets = state_set_alternatives(g, pres, sel, [v.state_priority for v in g.variables],
                                  g.symbols, opts.dynamic_state_selection)
    if sets is None:
        return None
    kept = []
    for k, alt in enumerate(sets.alternatives):
        if k == 0:
            alt.blocks, alt.steps = blocks, steps
        else:
            try:
                alt.blocks = sort_blocks(g, flat, alt.selection, opts)
            except StructurallySingularError:
                continue
            alt.steps = causal_plan(g, alt.blocks, opts)
        kept.append(alt)
    if len(kept) < 2:
        return None
    sets.alternatives = kept
    return sets


def compile_structure(model: Any, overrides: Mapping[str, Any] | None = None,
                      options: CompileOptions | None = None) -> CausalSystem:
    """Flatten and analyse ``model``: the structural half of :func:`acausal.compile`."""
    opts = options or CompileOptions()
    opts.check()
    t0 = _time.perf_counter()
    flat = flatten(model, overrides, units=opts.units)
    t_flat = _time.perf_counter() - t0
    cs = analyse_structure(flat, opts)
    cs.timings = {"flatten": t_flat, **cs.timings}
    return cs
