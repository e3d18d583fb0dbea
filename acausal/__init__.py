"""acausal: an acausal, equation-based modelling language embedded in Python.

Write components the Modelica way (connectors with potential, flow and stream variables,
equations with ``der()``, inheritance, ``connect()``); :func:`flatten` builds the flat system
and :func:`compile` runs the structural compiler (alias elimination, matching, index
reduction, BLT, tearing) and generates CasADi functions for simulation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from acausal import connectors, errors
from acausal.lang import (
    Connector,
    Constant,
    Discrete,
    Eq,
    Flow,
    Input,
    Model,
    Output,
    Parameter,
    Potential,
    Stream,
    StructuralParameter,
    Variable,
    actualStream,
    assert_,
    change,
    connect,
    der,
    edge,
    if_equation,
    initial,
    inStream,
    partial,
    pre,
    reinit,
    sample,
    terminal,
    terminate,
    time,
    when,
)
from acausal.math import (
    abs,
    acos,
    asin,
    atan,
    atan2,
    cos,
    cosh,
    cross,
    dot,
    exp,
    if_else,
    log,
    max,
    min,
    noEvent,
    norm,
    pi,
    sign,
    sin,
    sinh,
    skew,
    smooth,
    sqrt,
    tan,
    tanh,
    transpose,
)

__version__ = "0.1.0"

__all__ = [
    "Connector", "Constant", "Eq", "Flow", "Input", "Model", "Output", "Parameter",
    "Potential", "Stream", "StructuralParameter", "Variable", "actualStream", "connect", "der",
    "inStream", "partial", "time", "FlatSystem", "flatten", "connectors", "errors",
    "abs", "acos", "asin", "atan", "atan2", "cos", "cosh", "cross", "dot", "exp", "if_else",
    "log", "max", "min", "noEvent", "norm", "pi", "sign", "sin", "sinh", "skew", "smooth",
    "sqrt", "tan", "tanh", "transpose",
    "Discrete", "pre", "edge", "change", "initial", "terminal", "sample", "when", "reinit",
    "assert_", "terminate", "if_equation",
]

if TYPE_CHECKING:
    import control
    import pandas

    from acausal.analysis import (
        ContinuationResult,
        EstimationResult,
        PeriodicOrbit,
        SensitivityResult,
        continuation,
        estimate,
        periodic_orbit,
        sensitivities,
    )
    from acausal.compiled import CompiledModel, compile
    from acausal.compiler.frontend.flat import FlatSystem
    from acausal.compiler.frontend.flatten import flatten
    from acausal.compiler.structure.causal import CompileOptions
    from acausal.solvers import DAEProblem

__all__ += ["CompiledModel", "compile", "CompileOptions"]
#: Names of :mod:`acausal.analysis` (sensitivities, estimation, periodic orbits), lazy too.
_ANALYSIS = ("sensitivities", "SensitivityResult", "estimate", "EstimationResult",
             "periodic_orbit", "PeriodicOrbit", "continuation", "ContinuationResult")
__all__ += ["sensitivities", "SensitivityResult", "estimate", "EstimationResult",
            "periodic_orbit", "PeriodicOrbit", "continuation", "ContinuationResult"]


def __getattr__(name: str) -> Any:
    """The compiler's entry points, imported when first used (PEP 562).

    ``import acausal`` loads the language (CasADi symbols) only; networkx, SciPy and the
    compiler load on the first ``acausal.compile`` (or ``from acausal import compile``), the
    solvers on the first simulation. Each name is bound in the module afterwards, so this
    runs once per name.
    """
    if name in ("CompiledModel", "compile"):
        from acausal.compiled import CompiledModel, compile
        value = {"CompiledModel": CompiledModel, "compile": compile}[name]
    elif name == "CompileOptions":
        from acausal.compiler.structure.causal import CompileOptions as value
    elif name == "flatten":
        from acausal.compiler.frontend.flatten import flatten as value
    elif name == "FlatSystem":
        from acausal.compiler.frontend.flat import FlatSystem as value
    elif name in _ANALYSIS:
        from acausal import analysis

        value = getattr(analysis, name)
    else:
        raise AttributeError(f"module 'acausal' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """Every public name, the lazy ones included (for completion in a notebook)."""
    return sorted(set(globals()) | set(__all__))


def sweep(model: CompiledModel | DAEProblem | Any, *args: Any, **kwargs: Any
          ) -> pandas.DataFrame:
    """Simulate ``model`` (a CompiledModel, a DAEProblem or a point function) at every point
    of a grid, one row per point.

    Compiles nothing: the compiled functions are shipped once to the workers. A compiled
    model stands for its ``problem``; every other argument (grid, metric, stop time,
    executor, progress, retries, ...) and its default is that of
    :func:`acausal.solvers.sweep`, passed through unchanged.
    """
    from acausal.compiled import CompiledModel
    from acausal.solvers import sweep as _sweep

    target = model.problem if isinstance(model, CompiledModel) else model
    return _sweep(target, *args, **kwargs)


def linearize(model: CompiledModel | DAEProblem, *args: Any, **kwargs: Any
              ) -> control.StateSpace:
    """Linearize ``model`` (a CompiledModel or DAEProblem) into a named ``control.StateSpace``.

    A compiled model stands for its ``problem``; every other argument, and its default, is
    that of :func:`acausal.solvers.linearize` (passed through unchanged, so the two cannot
    disagree on what an omitted ``inputs`` or ``outputs`` means).
    """
    from acausal.compiled import CompiledModel
    from acausal.solvers import linearize as _linearize

    target = model.problem if isinstance(model, CompiledModel) else model
    return _linearize(target, *args, **kwargs)


def simulate(model: CompiledModel | DAEProblem, stop_time: float, **kwargs: Any) -> Any:
    """Simulate ``model`` (a CompiledModel or DAEProblem) to ``stop_time``; a
    :class:`~acausal.solvers.Result`.

    A compiled model stands for its ``problem``; every other argument, and its default, is
    that of :func:`acausal.solvers.simulate` (passed through unchanged).
    """
    from acausal.compiled import CompiledModel
    from acausal.solvers import simulate as _simulate

    target = model.problem if isinstance(model, CompiledModel) else model
    return _simulate(target, stop_time, **kwargs)


__all__ += ["sweep", "linearize", "simulate"]
