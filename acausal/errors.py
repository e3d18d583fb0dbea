"""The one exceptions module of acausal.

Every error a user can provoke is raised as a subclass of :class:`AcausalError`, with a
message that names the component path and the offending variable, equation or parameter.
Structured data sits on the exception as attributes so that tests and tools need not parse
the text.
"""

from __future__ import annotations

from dataclasses import dataclass
from difflib import get_close_matches


class AcausalError(Exception):
    """Base class of all errors raised by acausal."""


class ModelDefinitionError(AcausalError):
    """A model or connector class is written incorrectly (bad declaration, bad equation)."""


class UnknownNameError(ModelDefinitionError, AttributeError):
    """A name (attribute, parameter path, variable) that does not exist was used.

    Also an :class:`AttributeError`, so that ``hasattr`` and ``getattr(..., default)`` keep
    working on components.

    Attributes
    ----------
    name : str
        The unknown name as the user wrote it (``"cc"`` in the modification ``k.cc``).
    path : str
        The dotted path the error is about: the full path of the unknown name in a model
        modification (``"k.cc"``), the modified variable when one of its attributes is
        unknown (``"m.s"``), or the model's name for names passed to the solvers.
    suggestions : list[str]
        Close matches among the known names (at most three), also quoted in the message.
    """

    def __init__(self, message: str, *, path: str = "", name: str = "",
                 candidates: list[str] | None = None) -> None:
        unique = list(dict.fromkeys(candidates or []))
        suggestions = get_close_matches(name, unique, n=3, cutoff=0.6) if name else []
        if suggestions:
            message += f" (did you mean {', '.join(repr(s) for s in suggestions)}?)"
        super().__init__(message)
        # after super().__init__: AttributeError.__init__ resets `name` to None
        self.path = path
        self.name = name
        self.suggestions = suggestions


class ConnectError(ModelDefinitionError):
    """A ``connect()`` between incompatible or non-connector objects."""


class PartialModelError(ModelDefinitionError):
    """A partial model was instantiated as the top of a compilation."""


class ParameterError(AcausalError):
    """A parameter value has the wrong type, is outside min/max, or the path is unknown."""

    def __init__(self, message: str, *, path: str = "", value: object = None) -> None:
        self.path = path
        self.value = value
        super().__init__(message)


@dataclass
class Located:
    """A name with its origin, used in structural diagnostics."""

    name: str
    component: str
    source: str  # "file.py:123" of the declaring class, or "" when unknown

    def __str__(self) -> str:
        where = f" [{self.source}]" if self.source else ""
        comp = f" in {self.component or '<top>'}"
        return f"{self.name}{comp}{where}"


class BalanceError(ModelDefinitionError):
    """A component class has a different number of equations and unknowns (local balance)."""

    def __init__(self, message: str, *, component: str = "", cls: str = "",
                 n_equations: int = 0, n_unknowns: int = 0) -> None:
        self.component = component
        self.cls = cls
        self.n_equations = n_equations
        self.n_unknowns = n_unknowns
        super().__init__(message)


class StructurallySingularError(AcausalError):
    """The equation system (model or initialization) is not structurally regular.

    Attributes
    ----------
    system : str
        ``"model"`` or ``"initialization"``: which system is at fault.
    n_equations, n_unknowns : int
        Counts of the system analysed.
    extra_equations : list[Located]
        Over-determined part (equations that cannot all be satisfied by their variables).
    underdetermined_variables : list[Located]
        Under-determined part (variables that no equation determines).
    unconnected : list[str]
        Connectors whose flow was set to zero because nothing was connected (often the cause).
    """

    def __init__(self, message: str, *, system: str = "model", n_equations: int = 0,
                 n_unknowns: int = 0, extra_equations: list[Located] | None = None,
                 underdetermined_variables: list[Located] | None = None,
                 unconnected: list[str] | None = None) -> None:
        self.system = system
        self.n_equations = n_equations
        self.n_unknowns = n_unknowns
        self.extra_equations = extra_equations or []
        self.underdetermined_variables = underdetermined_variables or []
        self.unconnected = unconnected or []
        super().__init__(message)


class IndexReductionError(StructurallySingularError):
    """Pantelides' algorithm could not reduce the index (nothing left to differentiate)."""


class InitializationError(AcausalError):
    """The initialization problem is inconsistent, under-specified or failed to converge."""

    def __init__(self, message: str, *, variables: list[str] | None = None,
                 equations: list[str] | None = None) -> None:
        self.variables = variables or []
        self.equations = equations or []
        super().__init__(message)


class SolverError(AcausalError):
    """A numerical solver failed; carries the time reached and what is known about why."""

    def __init__(self, message: str, *, time: float | None = None, solver: str = "",
                 solver_message: str = "", variables: list[str] | None = None,
                 block: str = "", partial_result: object = None,
                 equations: list[str] | None = None) -> None:
        self.time = time
        self.solver = solver
        self.solver_message = solver_message
        self.variables = variables or []
        self.block = block
        self.equations = equations or []
        self.partial_result = partial_result
        super().__init__(message)


class EvaluationError(AcausalError):
    """A NaN, infinity or division by zero was produced when evaluating the model."""

    def __init__(self, message: str, *, time: float | None = None,
                 variables: list[str] | None = None,
                 equations: list[str] | None = None, solver: str = "",
                 partial_result: object = None) -> None:
        self.time = time
        self.variables = variables or []
        self.equations = equations or []
        self.solver = solver
        self.partial_result = partial_result
        super().__init__(message)


class OptionError(AcausalError, ValueError):
    """An invalid option of a function (unknown solver name, bad time grid, ...)."""


__all__ = [
    "AcausalError", "ModelDefinitionError", "UnknownNameError", "ConnectError",
    "PartialModelError", "ParameterError", "Located", "BalanceError",
    "StructurallySingularError", "IndexReductionError", "InitializationError", "SolverError",
    "EvaluationError", "OptionError",
]
