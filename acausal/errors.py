"""The one exceptions module of acausal.

Every error a user can provoke is raised as a subclass of :class:`AcausalError`, with a
message that names the component path and the offending variable, equation or parameter.
Structured data sits on the exception as attributes so that tests and tools need not parse
the text.

It also holds the one rule of the "did you mean" hints (:func:`close_names`, worded by
:func:`did_you_mean`), used by :class:`UnknownNameError`, by the parameter names of
:class:`~acausal.problem.DAEProblem` and by the solver names of
:func:`~acausal.solvers.simulate`, so that every message suggests names the same way.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from difflib import get_close_matches
from typing import Any


def close_names(name: str, candidates: Iterable[str], n: int = 3, *, cutoff: float = 0.6,
                ignore_case: bool = True) -> list[str]:
    """The candidates closest to `name`, best first: the one rule of "did you mean" hints.

    Closeness is difflib's similarity ratio (at least `cutoff`, at most `n` names). With
    `ignore_case` (the default) the ratio is taken on lower-case text and a candidate that
    differs from `name` only in case comes first, so that a user who typed ``"r"`` is shown
    ``"R"``; the suggestions keep the candidates' own spelling. ``ignore_case=False``
    compares the names as written (what :class:`UnknownNameError` does by default).

    Examples
    --------
    >>> close_names("r", ["R", "C"])
    ['R']
    >>> close_names("r", ["R", "C"], ignore_case=False)
    []
    >>> close_names("idass", ["idas", "cvodes"], n=2, cutoff=0.4)
    ['idas']
    """
    unique = list(dict.fromkeys(candidates))
    if not ignore_case:
        return get_close_matches(name, unique, n=n, cutoff=cutoff)
    lower = {c.lower(): c for c in reversed(unique)}  # the first spelling of each name
    same_case = [c for c in unique if c.lower() == name.lower()]
    fuzzy = [lower[c] for c in get_close_matches(name.lower(), list(lower), n=n, cutoff=cutoff)]
    return list(dict.fromkeys(same_case + fuzzy))[:n]


def did_you_mean(suggestions: Sequence[str]) -> str:
    """``"did you mean 'a', 'b'?"`` for an error message; ``""`` without suggestions."""
    if not suggestions:
        return ""
    return f"did you mean {', '.join(repr(s) for s in suggestions)}?"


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
        Close matches among the known names (at most three, see :func:`close_names`), also
        quoted in the message. `candidates` are compared as written; with
        ``ignore_case=True`` (the solvers, for the names of a compiled model) a difference
        in case counts as close.
    """

    def __init__(self, message: str, *, path: str = "", name: str = "",
                 candidates: list[str] | None = None, ignore_case: bool = False) -> None:
        suggestions = (close_names(name, candidates or [], ignore_case=ignore_case)
                       if name else [])
        if suggestions:
            message += f" ({did_you_mean(suggestions)})"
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


class NoReferenceError(StructurallySingularError):
    """The system is singular because a network of potentials has no reference: a circuit
    without a ground, a chain of flanges without a fixed one (the equations fix only
    differences of its potentials).

    Attributes
    ----------
    networks : list[list[str]]
        Per network without a reference, its connectors (the members of its connection
        sets, then its unconnected connectors), as the model names them. The structural
        attributes of :class:`StructurallySingularError` are those of the failed check.
    """

    def __init__(self, message: str, *, networks: list[list[str]] | None = None,
                 **kwargs: Any) -> None:
        self.networks = networks or []
        super().__init__(message, **kwargs)


class AssumedStartWarning(UserWarning):
    """Initialization used start values that are not ``fixed`` as initial conditions (the
    states that nothing else determines, as Modelica tools do), named in the message.

    Issued once per ``initialize``/``simulate`` call that assumes any (Python shows an
    identical repeat once). Silence it by fixing those start values (``fixed=True``) or
    adding initial equations, per call with ``initialize(..., warn_assumed=False)``, or for
    the session with ``warnings.filterwarnings("ignore", category=AssumedStartWarning)``.
    """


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


class OrbitError(SolverError):
    """Newton's method on a periodic orbit diverged or did not converge
    (:func:`acausal.analysis.periodic_orbit`); ``residual``, ``period`` and ``iterations``
    are those of the last iterate."""

    def __init__(self, message: str, *, residual: float = float("nan"),
                 period: float = float("nan"), iterations: int = 0, **kw: Any) -> None:
        self.residual = residual
        self.period = period
        self.iterations = iterations
        super().__init__(message, **kw)


class ContinuationError(SolverError):
    """A continuation (:func:`acausal.analysis.continuation`) could not start or go on: the
    start is no equilibrium or orbit and Newton fails there; ``parameter`` is where."""

    def __init__(self, message: str, *, parameter: float = float("nan"), **kw: Any) -> None:
        self.parameter = parameter
        super().__init__(message, **kw)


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


class BoundsError(SolverError):
    """The solution left the ``min``/``max`` of a variable (Modelica's run-time check of the
    bounds, see :mod:`acausal.solvers.bounds`).

    Attributes
    ----------
    variable : str
        The variable's name as declared (``"tank.p"``).
    bound : float
        The bound it crossed; `side` says which (``"min"`` or ``"max"``).
    value : float
        Its value at `time`, the first output point past the bound.
    time : float
        That output point (the crossing lies between it and the output point before).
    partial_result : Result
        The result up to the last output point before `time`.
    violations : list
        Every variable that left its bounds, each at its first output point past them
        (:class:`acausal.solvers.bounds.Violation`), earliest first.
    """

    def __init__(self, message: str, *, variable: str = "", bound: float = float("nan"),
                 side: str = "", value: float = float("nan"), time: float | None = None,
                 partial_result: object = None, violations: list[Any] | None = None,
                 solver: str = "") -> None:
        super().__init__(message, time=time, solver=solver, variables=[variable],
                         partial_result=partial_result)
        self.variable = variable
        self.bound = bound
        self.side = side
        self.value = value
        self.violations = list(violations or [])


class InitialBoundsError(InitializationError):
    """A start value or the initial point lies outside a variable's ``min``/``max``.

    Attributes
    ----------
    variable : str
        The variable's name as declared.
    bound : float
        The bound; `side` is ``"min"`` or ``"max"``.
    value : float
        The offending value; `kind` says what it is: ``"fixed start value"`` or ``"start
        value"`` (a guess) as given in the model, or ``"initial value"`` (what the
        initialization computed).
    time : float or None
        The start time (None for a start value checked before the initialization).
    """

    def __init__(self, message: str, *, variable: str = "", bound: float = float("nan"),
                 side: str = "", value: float = float("nan"), kind: str = "",
                 time: float | None = None) -> None:
        super().__init__(message, variables=[variable])
        self.variable = variable
        self.bound = bound
        self.side = side
        self.value = value
        self.kind = kind
        self.time = time


class BoundsWarning(UserWarning):
    """``simulate(..., bounds="warn")``: the solution left the ``min``/``max`` of variables
    (the message lists each with its first output point past the bound)."""


class IdentifiabilityWarning(UserWarning):
    """:func:`~acausal.analysis.estimation.estimate`: the data cannot determine some
    parameters (near-singular Fisher information; the message names them and the
    criterion)."""


class OptionError(AcausalError, ValueError):
    """An invalid option of a function (unknown solver name, bad time grid, ...)."""


class FileFormatError(AcausalError, ValueError):
    """A file given to a ``load`` (``Result.load``, ``CompiledModel.load``) is not in the
    layout it reads; the message names the file and what is missing."""


class DetachedModelError(AcausalError, RuntimeError):
    """A :class:`~acausal.compiled.CompiledModel` loaded from a pickle keeps what simulating
    needs, not the structural analysis; the message names the method that needs it."""


class CompilerWarning(UserWarning):
    """The compiler could not do what the model asked for but could go on (e.g. a
    ``state_select="never"`` variable that must be a state); the message names the variable
    and the equations that prevent it. The compiler also lists it in its statistics and
    ``report()``."""


class UnitError(ModelDefinitionError):
    """A unit that cannot be parsed, or an equation, connection or parameter value whose
    dimensions do not agree. ``problems`` lists every finding (one line each, naming the
    equation as written, its component and source line, and the dimensions at odds)."""

    def __init__(self, message: str, problems: list[str] | None = None) -> None:
        super().__init__(message)
        self.problems = list(problems or [])


class UnitWarning(CompilerWarning):
    """A dimensional inconsistency found with ``CompileOptions(units="warn")``."""


class MissingDependencyError(AcausalError, ImportError):
    """A feature needs a package of an optional extra that is not installed."""


class FMUExportError(AcausalError):
    """An FMU cannot be exported: a model the export does not support yet (hybrid, dynamic
    state selection), no C compiler, or a build that failed (the message names the cause)."""


class FMUImportError(AcausalError):
    """An FMU cannot be imported as a component (:func:`acausal.fmi.fmu_component`): not an
    FMU, FMI 3.0 or Co-Simulation only, no binary for this platform, events, or an unknown
    variable name; the message names the file and the variable."""


#: The optional extras of ``pyproject.toml`` and the packages each brings.
EXTRAS = {"data": ("pandas",), "plot": ("matplotlib",), "control": ("control", "slycot"),
          "sweeps": ("pandas", "dask"), "fmi": ("fmpy",),
          "files": ("pandas", "pyarrow", "tables")}


def optional_import(module: str, extra: str, feature: str) -> Any:
    """Import `module` for `feature`, or raise :class:`MissingDependencyError` saying which
    extra to install (``pip install 'acausal[extra]'``)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(
            f"{feature} needs {module.split('.')[0]}, which is not installed: "
            f"pip install 'acausal[{extra}]' (or 'acausal[all]')") from exc


__all__ = [
    "close_names", "did_you_mean", "AcausalError", "ModelDefinitionError", "UnknownNameError",
    "ConnectError", "PartialModelError", "ParameterError", "Located", "BalanceError",
    "StructurallySingularError", "NoReferenceError", "AssumedStartWarning",
    "IndexReductionError", "InitializationError", "SolverError",
    "EvaluationError", "BoundsError", "InitialBoundsError", "BoundsWarning", "OptionError",
    "IdentifiabilityWarning", "OrbitError", "FileFormatError", "DetachedModelError",
    "UnitError", "UnitWarning", "ContinuationError",
    "CompilerWarning", "MissingDependencyError", "FMUExportError", "FMUImportError",
    "optional_import", "EXTRAS",
]
