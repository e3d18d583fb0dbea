"""Solvers of acausal: simulation, initialization, linearization and parameter sweeps.

Everything works on a plain :class:`DAEProblem` (a semi-explicit index-1 DAE in CasADi SX
with names and initial conditions) as produced by the compiler's code generator.

* :func:`simulate` - IDAS, CVODES or scipy's ``solve_ivp`` methods -> :class:`Result`
* :func:`initialize` - consistent initial values (fixed start values, initial equations,
  steady state)
* :func:`linearize` - ``control.StateSpace`` at an operating point
* :func:`sweep` - many simulations on a process pool or a dask cluster -> DataFrame

Modules: :mod:`~acausal.solvers.simulation` (a package: the Ctrl-C watch, failure
diagnosis, one runner per backend, the driver), :mod:`~acausal.solvers.initialization`,
:mod:`~acausal.solvers.linearization`, :mod:`~acausal.solvers.sweeps`,
:mod:`~acausal.solvers.result`; below them :mod:`~acausal.solvers.problem_functions` (the
CasADi functions of a problem, built once and cached on it), :mod:`~acausal.solvers.c_build`
(their C builds for ``codegen=True``) and :mod:`~acausal.solvers.counters` (build counters
that prove the caching). :mod:`~acausal.solvers.reference_problems` holds small
hand-written problems with known solutions for tests and benchmarks, and
:mod:`~acausal.solvers.lti` post-processes linearized models (reduction, scaling, step
metrics) with python-control. The problem type itself lives in :mod:`acausal.problem`,
shared with the compiler, which never imports this package.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from acausal.problem import DAEProblem

if TYPE_CHECKING:
    from acausal.solvers.initialization import InitializationInfo, initialize
    from acausal.solvers.linearization import linearize
    from acausal.solvers.result import Result
    from acausal.solvers.simulation import SOLVERS, simulate
    from acausal.solvers.sweeps import sweep

__all__ = ["DAEProblem", "simulate", "initialize", "Result", "linearize", "sweep",
           "InitializationInfo", "SOLVERS"]


def __getattr__(name: str) -> Any:
    """The solvers' entry points, each imported when first used (PEP 562), so that importing
    one submodule (``acausal.solvers.c_build``, ``acausal.solvers.result``) does not load
    SciPy's optimizers, the integrators' runners and the sweep machinery with it."""
    if name in ("InitializationInfo", "initialize"):
        from acausal.solvers import initialization as module
    elif name == "linearize":
        from acausal.solvers import linearization as module
    elif name == "Result":
        from acausal.solvers import result as module
    elif name in ("SOLVERS", "simulate"):
        from acausal.solvers import simulation as module
    elif name == "sweep":
        from acausal.solvers import sweeps as module
    else:
        raise AttributeError(f"module 'acausal.solvers' has no attribute {name!r}")
    value = getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """Every public name, the lazy ones included."""
    return sorted(set(globals()) | set(__all__))
