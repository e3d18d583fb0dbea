"""Solvers of acausal: simulation, initialization, linearization and parameter sweeps.

Everything works on a plain :class:`DAEProblem` (a semi-explicit index-1 DAE in CasADi SX
with names and initial conditions) as produced by the compiler's code generator.

* :func:`simulate` - IDAS, CVODES or scipy's ``solve_ivp`` methods -> :class:`Result`
* :func:`initialize` - consistent initial values (fixed start values, initial equations,
  steady state)
* :func:`linearize` - ``control.StateSpace`` at an operating point
* :func:`sweep` - many simulations on a process pool or a dask cluster -> DataFrame
"""

from acausal.problem import DAEProblem
from acausal.solvers.initialization import InitializationInfo, initialize
from acausal.solvers.linearization import linearize
from acausal.solvers.result import Result
from acausal.solvers.simulation import SOLVERS, simulate
from acausal.solvers.sweeps import sweep

__all__ = ["DAEProblem", "simulate", "initialize", "Result", "linearize", "sweep",
           "InitializationInfo", "SOLVERS"]
