"""The symbolic hooks the structural passes need, named once.

The structural passes (matching, Pantelides, dummy derivatives, BLT, tearing) work on plain
integer indices (:class:`~acausal.compiler.structure.bipartite.Structure`); the few
questions only the equations' expressions can answer go through this protocol, as
StateSelection.jl's ``interface.jl`` does for ModelingToolkit. The implementation over
CasADi residuals is :class:`~acausal.compiler.structure.graph.SymbolicGraph`; a test can feed
a pass a hand-made implementation (or none: :func:`~acausal.compiler.structure.index_reduction.
pantelides` differentiates structurally by default).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

from acausal.compiler.structure.bipartite import Structure


@runtime_checkable
class SymbolicHooks(Protocol):
    """What a structural pass may ask of the equations behind the indices."""

    def differentiate(self, structure: Structure, eq: int) -> tuple[list[int], list[int]]:
        """Differentiate equation ``eq`` of ``structure`` in time (Pantelides' callback).

        ``structure`` already holds the derivative variables the result may contain; the
        hook records the new equation under the index ``structure.n_eqs`` and returns its
        incidence and its solvable variables (sorted).
        """
        ...

    def solvability(self, eq: int, var: int) -> str | None:
        """How equation ``eq`` can be solved for variable ``var``: a kind of
        :mod:`acausal.compiler.symbolic.solve` (constant, parameter or variable coefficient,
        unique inverse), or None when it cannot."""
        ...

    def coefficient(self, eq: int, var: int) -> float | None:
        """The constant linear coefficient of ``var`` in ``eq``, or None if it is not one."""
        ...

    def is_linear_block(self, eqs: Sequence[int], vars_: Sequence[int]) -> bool:
        """Whether the equations ``eqs`` are linear in the unknowns ``vars_`` (no coefficient
        of one of them depends on one of them)."""
        ...
