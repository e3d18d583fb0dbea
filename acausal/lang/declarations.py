"""Declarations: what a class body of a model or connector may contain.

``Parameter``, ``Variable`` (and its connector kinds ``Potential``, ``Flow``, ``Stream``,
``Input``, ``Output``), ``Constant``, ``StructuralParameter`` and arrays of components
(``ArrayDecl``, written ``Pin[3]``) only *describe* members: each remembers its order and the
source line it was written on, so that elaboration (:mod:`acausal.compiler.frontend.elaborate`)
can create the members in declaration order and messages can point at the line. Equations
written explicitly (``Eq(lhs, rhs, name=...)``) are :class:`Equation` records.
"""

from __future__ import annotations

import itertools
import numbers
import sys
from dataclasses import dataclass
from typing import Any

from acausal.errors import ModelDefinitionError, UnknownNameError

#: Declaration order shared by declarations and component instances (elaboration sorts by it).
_order = itertools.count()

#: ``state_select`` names and their numeric state priority (Modelica's ``stateSelect``).
STATE_SELECT = {"never": -100.0, "avoid": -1.0, "default": 0.0, "prefer": 1.0, "always": 100.0}


def _caller_source(depth: int = 2) -> str:
    """``file:line`` of the frame ``depth`` levels up (where a declaration was written)."""
    f = sys._getframe(depth)
    return f"{f.f_code.co_filename}:{f.f_lineno}"


def _shape(shape: int | tuple[int, ...] | None) -> tuple[int, ...]:
    """Normalise a declared shape: ``None``/``()`` scalar, ``3`` vector, ``(3, 3)`` matrix."""
    if shape is None or shape == ():
        return ()
    if isinstance(shape, numbers.Integral):
        return (int(shape),)
    shape = tuple(int(s) for s in shape)
    if len(shape) > 2:
        raise ModelDefinitionError(f"shape {shape}: at most 2 dimensions are supported")
    return shape



class Declaration:
    """Base of everything declared in a class body; remembers its order and source line."""

    def __init__(self) -> None:
        self._order = next(_order)
        self._source = _caller_source(3)
        self.name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name


class Variable(Declaration):
    """A time-varying unknown.

    Parameters
    ----------
    start : float or array, optional
        Start value: a guess for the solver unless ``fixed`` is true.
    fixed : bool, optional
        If true, ``start`` is an initial condition.
    nominal, unit, min, max, description :
        Metadata; ``min``/``max`` are bounds that ``simulate`` enforces: a start value
        outside them, or an initial value, raises ``InitialBoundsError``; the solution is
        checked at every output point (``simulate(..., bounds="error" | "warn" | "off")``,
        see ``acausal.solvers.bounds``).
    shape : int or tuple
        Vector or matrix variable; flattens to indexed scalars (``r[0]``, ``R[1,2]``).
    state_select : str
        ``"never"``, ``"avoid"``, ``"default"``, ``"prefer"`` or ``"always"``: a hint for
        dummy-derivative state selection (Modelica's ``stateSelect``).
    state_priority : float, optional
        Numeric form of the same hint (higher = prefer as state); overrides ``state_select``.
    """

    kind = "variable"

    def __init__(self, start: Any = None, *, fixed: bool | None = None,
                 nominal: float | None = None, unit: str = "", min: float | None = None,
                 max: float | None = None, shape: int | tuple[int, ...] | None = None,
                 state_select: str = "default", state_priority: float | None = None,
                 description: str = "") -> None:
        super().__init__()
        if state_select not in STATE_SELECT:
            raise ModelDefinitionError(
                f"state_select={state_select!r}: expected one of {sorted(STATE_SELECT)}")
        self.start = start
        self.fixed = fixed
        self.nominal = nominal
        self.unit = unit
        self.min = min
        self.max = max
        self.shape = _shape(shape)
        self.state_priority = (STATE_SELECT[state_select] if state_priority is None
                               else float(state_priority))
        self.description = description

    def copy_with(self, **attrs: Any) -> Variable:
        """A copy of this declaration with some attributes changed (used by modifications)."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        for k, v in attrs.items():
            if k == "state_select":
                new.state_priority = STATE_SELECT[v]
                continue
            if k not in ("start", "fixed", "nominal", "unit", "min", "max", "state_priority",
                         "description"):
                raise UnknownNameError(f"variable attribute {k!r} does not exist", name=k,
                                       candidates=["start", "fixed", "nominal", "unit", "min",
                                                   "max", "state_select", "state_priority"])
            setattr(new, k, v)
        return new


class Potential(Variable):
    """Connector variable set equal across a connection (voltage, pressure, position)."""

    kind = "potential"


class Flow(Variable):
    """Connector variable summed to zero across a connection (current, mass flow, force)."""

    kind = "flow"


class Stream(Variable):
    """Connector stream variable (specific enthalpy leaving the component at the port)."""

    kind = "stream"


class Input(Variable):
    """Signal input: determined from outside the component."""

    kind = "input"


class Output(Variable):
    """Signal output: determined by the component."""

    kind = "output"


class Parameter(Declaration):
    """A constant-in-time value that can be changed without recompiling.

    Parameters are CasADi symbols in the equations and inputs of the generated functions, so
    simulations and sweeps over them never recompile.
    """

    def __init__(self, default: Any = None, *, unit: str = "", min: float | None = None,
                 max: float | None = None, shape: int | tuple[int, ...] | None = None,
                 description: str = "") -> None:
        super().__init__()
        self.default = default
        self.unit = unit
        self.min = min
        self.max = max
        self.shape = _shape(shape)
        self.description = description


class Constant(Declaration):
    """A literal constant, substituted into the equations as a number.

    A scalar constant with a ``unit`` keeps its unit through the unit check (it is a symbol
    until then, and its value afterwards): ``unit_force = Constant(1.0, unit="N")`` is how a
    model writes an equation whose sides mix dimensions on purpose, as the Modelica
    Standard Library does with its ``unitForce``/``unitCurrent`` constants (a bare number
    has an unknown unit, see :mod:`acausal.compiler.frontend.unit_check`).
    """

    def __init__(self, value: Any, *, unit: str = "", description: str = "") -> None:
        super().__init__()
        self.value = value
        self.unit = unit
        self.description = description


class StructuralParameter(Declaration):
    """A Python value fixed at instantiation (array sizes, switches); not a symbol."""

    def __init__(self, default: Any, *, description: str = "", type: type | None = None) -> None:
        super().__init__()
        self.default = default
        self.description = description
        self.type = type


@dataclass
class ArrayDecl:
    """Declaration of an array of connectors or components: ``FluidPort[3]``."""

    template: Any
    size: int | str
    _order: int = 0
    _source: str = ""
    name: str = ""

    def __post_init__(self) -> None:
        self._order = next(_order)
        self._source = _caller_source(4)

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name


@dataclass
class Equation:
    """An explicitly constructed equation ``lhs == rhs`` (``Eq(lhs, rhs, name=...)``)."""

    lhs: Any
    rhs: Any
    name: str = ""


def Eq(lhs: Any, rhs: Any, name: str = "") -> Equation:  # noqa: N802 - reads like math
    """Build an equation explicitly, optionally with a name shown in reports."""
    return Equation(lhs, rhs, name)
