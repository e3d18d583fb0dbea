"""Time simulation of a :class:`~acausal.solvers.DAEProblem`.

Solvers
-------
``"idas"``
    SUNDIALS IDAS through CasADi on the DAE form (consistent ``z0`` from the
    initialization; every parameter, including top-level inputs, is passed as ``p`` because
    IDAS's initial-condition calculation ignores ``u``).
``"cvodes"``
    SUNDIALS CVODES through CasADi on the ODE form (z eliminated by a rootfinder). Newton
    starts from the z of the chunk start (the consistent z0 for a short run): when the
    algebraic variables move far from it (a linkage turning through large angles), IDAS,
    which carries z as an unknown, is the robust choice. Where a torn block has no solution
    the right-hand side is NaN, which CVODES treats as a recoverable failure (smaller step).
``"BDF"``, ``"Radau"``, ``"LSODA"``, ``"RK45"``, ``"DOP853"``
    scipy's ``solve_ivp`` methods, stepped here one step at a time on the ODE form, with the
    exact CasADi Jacobian for the implicit methods.

Hybrid models
-------------
A problem with ``events`` (:class:`~acausal.problem.EventData`) runs through
:mod:`~acausal.solvers.simulation.events` instead: the same solver names, but IDAS and
CVODES are SUNDIALS's IDA and CVODE driven from C (:mod:`~acausal.solvers.simulation.native`;
scikit-sundae's callbacks without a C compiler), whose root finder locates the
zero crossings in both directions (CasADi 3.8's integrators ignore them under IDAS and fire
in one direction only under CVODES), and the scipy methods use ``solve_ivp``'s ``events``.
Time events are reached exactly as segment ends. The result has two rows (left and right
limit) at each event and ``result.events``. Event-free problems never enter this path.

Chunks and Ctrl-C
-----------------
CasADi integrators run in C++; on Ctrl-C CasADi aborts the call and its outputs are lost.
Long CasADi runs are therefore split into *chunks* of output points of roughly
``chunk_wall_time`` seconds each: a Ctrl-C returns a :class:`~acausal.solvers.Result` with
``interrupted=True`` holding every finished chunk. Whether a run is long is learned from
the previous run of the same problem and solver settings; the first run measures a short
probe (1/16 of the grid), which is discarded when the whole run is predicted to be short,
so short runs are always one integrator call and give identical numbers every time.
Every chunk boundary restarts the integrator (small differences, within the tolerances,
against an unchunked run); ``chunk_wall_time=None`` gives a single call. scipy methods are
stepped in Python and keep every finished output point.

Caching
-------
CasADi functions are built once per problem (and ``codegen``/rootfinder choice); integrator
objects once per solver, options and number of output intervals per chunk. The oracles run
in normalized time ``t = t_offset + h * tau`` with the chunk's start time and the output
interval as parameters, so changing parameters, the start or stop time or the output
interval builds nothing new as long as the number of output points stays the same.
:data:`~acausal.solvers.counters.BUILD_COUNTS` counts the builds.

Failures
--------
A failure is reported where the integrator stopped (from SUNDIALS's own message, captured
per thread; its ``tcur`` statistic can be stale), with the result up to the last output
point before it. Failures caused by NaN or infinity raise
:class:`~acausal.errors.EvaluationError` naming the outputs that are not finite at the state
extrapolated from the last output point; every solver counts as NaN-caused a failure after
a non-finite right-hand side (the scipy methods would otherwise only say that the step size
became too small). Torn blocks that have no solution there, or whose Jacobian with respect
to their tearing variables is singular where the run stopped, are named with their
residual equations in a :class:`~acausal.errors.SolverError`.
Runs that stop making progress end promptly: CVODES has a step-size floor of 1e-12 output
intervals, scipy methods stop after 20 steps that do not advance time (LSODA would go on
with h = 0), and ``max_steps``/``max_wall_time`` bound everything else.

Modules
-------
One module per job, each importing only the ones listed before it:

:mod:`~acausal.solvers.simulation.interrupt`
    the Ctrl-C watch;
:mod:`~acausal.solvers.simulation.grid`
    the output grid and the trajectory of a run;
:mod:`~acausal.solvers.simulation.diagnose`
    what the runners raise on failure, what a failed run points at, SUNDIALS's flags;
:mod:`~acausal.solvers.simulation.stderr`
    per-thread capture of the messages CasADi prints;
:mod:`~acausal.solvers.simulation.casadi_runner`
    IDAS and CVODES in chunks;
:mod:`~acausal.solvers.simulation.scipy_runner`
    scipy's methods stepped in Python;
:mod:`~acausal.solvers.simulation.segments`
    the segment interface (``Segment``, ``Rows``) and the model functions all segment
    backends evaluate (``hybrid_forms``);
:mod:`~acausal.solvers.simulation.scipy_segments`
    the segment backends on scipy's ``solve_ivp`` and for problems without states;
:mod:`~acausal.solvers.simulation.sundae_runner`
    the SUNDIALS IDA and CVODE segment backends with root finding, ``make_backend``;
:mod:`~acausal.solvers.simulation.native`
    IDA and CVODE in C for those segments (``native_segments.c``, built once per machine);
:mod:`~acausal.solvers.simulation.events`
    the event iteration and the driver of hybrid runs;
:mod:`~acausal.solvers.simulation.inputs`
    top-level inputs given as time series: the derived problem, the segments between the
    data times (``docs/inputs.md``);
:mod:`~acausal.solvers.simulation.driver`
    :func:`simulate` itself and :data:`SOLVERS`.

A new solver is a runner module and one branch in the driver (and its name in
:data:`SOLVERS`).
"""

from acausal.solvers.simulation.driver import SOLVERS, simulate

__all__ = ["simulate", "SOLVERS"]
