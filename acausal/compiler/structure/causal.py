"""The structural compiler's result in plain data: options, the causal plan and its steps.

:class:`CausalSystem` is what the structural passes decided (aliases, states, blocks,
tearing); the back end (code generation, statistics, report) reads it, and the driver in
:mod:`acausal.compiler.pipeline` builds it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from acausal.compiler.frontend.alias import AliasResult
from acausal.compiler.frontend.flatten import FlatSystem
from acausal.compiler.structure.bipartite import Structure
from acausal.compiler.structure.graph import SymbolicGraph
from acausal.compiler.structure.index_reduction import PantelidesResult, StateSelection
from acausal.compiler.structure.tearing import TornBlock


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
