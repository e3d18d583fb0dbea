"""The simulation driver: :func:`simulate` and the names of the :data:`SOLVERS`.

:func:`simulate` checks the options, initializes, picks the runner (the hybrid driver of
:mod:`~acausal.solvers.simulation.events` for problems with events, the algebraic loop
below for problems without states, :mod:`~acausal.solvers.simulation.casadi_runner` or
:mod:`~acausal.solvers.simulation.scipy_runner`), watches for Ctrl-C, and turns what the
runner reports into a :class:`~acausal.solvers.Result` or, with the findings of
:mod:`~acausal.solvers.simulation.diagnose`, into the error of a failed run.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping
from numbers import Real
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.errors import EvaluationError, OptionError, SolverError, close_names, did_you_mean
from acausal.solvers.bounds import (
    check_initial_point,
    check_mode,
    check_result,
    check_start_values,
    raise_if_out_of_bounds,
)
from acausal.solvers.c_build import BUILD_LOG, summary
from acausal.solvers.counters import BUILD_COUNTS
from acausal.solvers.initialization import initialize
from acausal.solvers.problem_functions import get_functions
from acausal.solvers.result import Result
from acausal.solvers.simulation.casadi_runner import casadi_options, run_casadi
from acausal.solvers.simulation.diagnose import Failure, Guard, check_start, diagnose
from acausal.solvers.simulation.events import run_hybrid
from acausal.solvers.simulation.grid import Grid, Run
from acausal.solvers.simulation.inputs import (
    InputSchedule,
    parse_inputs,
    polish_rows,
    run_segments,
    z_rows,
)
from acausal.solvers.simulation.interrupt import InterruptWatch
from acausal.solvers.simulation.scipy_runner import run_scipy

if TYPE_CHECKING:
    from acausal.problem import DAEProblem
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["simulate", "SOLVERS", "check_number"]

SOLVERS = ("idas", "cvodes", "BDF", "Radau", "LSODA", "RK45", "DOP853")


def _canonical_solver(solver: str) -> str:
    """The entry of SOLVERS that `solver` names (case-insensitive), or an OptionError with
    the two closest names (a looser cutoff than for model names: solver names are short)."""
    for s in SOLVERS:
        if s.lower() == str(solver).lower():
            return s
    close = close_names(str(solver), SOLVERS, n=2, cutoff=0.4)
    hint = f"; {did_you_mean(close)}" if close else ""
    raise OptionError(f"unknown solver {solver!r}{hint} (one of {', '.join(SOLVERS)})")


def check_number(option: str, value: object, *, positive: bool = True) -> float:
    """`value` as a float if it is a finite (and, with `positive`, positive) real number,
    else an OptionError naming `option` as the caller knows it (``"rtol"`` in
    :func:`simulate`, ``"--rtol"`` on the command line): the one check of both."""
    if isinstance(value, Real) and not isinstance(value, bool):
        number = float(value)
        if math.isfinite(number) and (number > 0 or not positive):
            return number
    raise OptionError(f"{option} must be a {'positive ' if positive else ''}finite number, "
                      f"got {value!r}")


def _run_algebraic(fns: ProblemFunctions, grid: Grid, z0: np.ndarray, p: np.ndarray,
                   run: Run, bar: Any, watch: InterruptWatch) -> None:
    """No states: solve ``alg = 0`` at every output time, each from the previous solution."""
    if fns.nz == 0:
        run.reached = len(grid.t) - 1
        return
    zs = z0.copy()
    empty = np.zeros(0)
    for j in range(1, len(grid.t)):
        watch.check()
        t = float(grid.t[j])
        with np.errstate(all="ignore"):
            znew = np.asarray(fns.z_solver(zs, t, empty, p)).ravel()
        if not np.all(np.isfinite(znew)):
            raise Failure(t, "the algebraic system has no solution near the previous one",
                          torn=True)
        run.Z[j] = zs = znew
        run.reached = j
        if bar is not None:
            bar.update(float(grid.t[j] - grid.t[j - 1]))


def simulate(problem: DAEProblem, stop_time: float, solver: str = "idas", *,
             rtol: float = 1e-6, atol: float = 1e-8, output_interval: float | None = None,
             n_points: int | None = None, params: Mapping[str, float] | None = None,
             start_time: float = 0.0, steady_state_init: bool = False,
             max_step: float | None = None, progress: bool = False, codegen: bool = False,
             max_wall_time: float | None = None, max_steps: int | None = None,
             bounds: str = "error",
             chunk_wall_time: float | None = 1.0, rootfinder: str = "newton",
             rootfinder_options: Mapping[str, Any] | None = None,
             solver_options: Mapping[str, Any] | None = None, inputs: Any = None,
             input_interpolation: str = "linear") -> Result:
    """Simulate `problem` from `start_time` to `stop_time`.

    Parameters
    ----------
    problem : DAEProblem
        The model.
    stop_time : float
        End of the simulation.
    solver : {"idas", "cvodes", "BDF", "Radau", "LSODA", "RK45", "DOP853"}
        Integration method (case-insensitive); see the module docstring.
    rtol, atol : float
        Relative and absolute tolerances of the integrator. The absolute tolerance is per
        unit of nominal value: state ``i`` is integrated with ``atol * nominal_i``
        (:attr:`DAEProblem.x_nominal <acausal.solvers.DAEProblem>`, from the ``nominal=``
        of the variables, 1 where none is given), so that one `atol` suits states of very
        different scales (pressures of 1e5 Pa next to positions of 1e-2 m). Every solver
        applies it: the scipy methods take the vector, IDAS and CVODES integrate the
        states divided by their nominal values. Algebraic variables are not in the error
        test (IDAS's ``suppress_algebraic``; the ODE form eliminates them).
    output_interval : float, optional
        Spacing of the output times (the stop time is always included).
    n_points : int, optional
        Number of equally spaced output times (default 500). Not together with
        `output_interval`.
    params : dict of str to float, optional
        Parameter overrides by name; nothing is recompiled (values that would change the
        structure the model was compiled with raise ``ParameterError``; see
        :meth:`~acausal.problem.DAEProblem.check_structure`).
    start_time : float
        Start of the simulation.
    steady_state_init : bool
        Initialize at steady state (``der(x) = 0``) instead of the start values.
    max_step : float, optional
        Largest internal step.
    progress : bool
        Show a tqdm progress bar over simulated time.
    codegen : bool
        Generate C code for the model functions, compile it (cached on disk) and use it.
    max_wall_time : float, optional
        Stop with :class:`~acausal.errors.SolverError` (with the partial result) after this
        many seconds. CasADi solvers check it between chunks, scipy solvers after each step.
    max_steps : int, optional
        SUNDIALS: internal steps per output interval (CasADi's default 10000); scipy: total
        steps (default 200000). Exceeding it raises SolverError.
    chunk_wall_time : float or None
        Target wall time of one chunk of a CasADi integration (Ctrl-C keeps the finished
        chunks); None integrates in one call.
    rootfinder : {"newton", "kinsol"}
        Rootfinder that eliminates the algebraic variables in the ODE form.
    rootfinder_options, solver_options : dict, optional
        Extra options of the CasADi rootfinder, and of the CasADi integrator or the scipy
        ``OdeSolver``.
    inputs : dict or pandas.DataFrame, optional
        Top-level inputs (:attr:`DAEProblem.inputs <acausal.problem.DAEProblem>`) as time
        series: input name -> ``(times, values)`` or a pandas Series indexed by time, or a
        DataFrame indexed by time with one column per input. Times strictly increasing;
        outside them an input holds its first / last value. Inputs not given keep their
        parameter value (constant). The run is integrated segment by segment between the
        data times, each input a polynomial of time within a segment, so no step crosses
        a kink or a jump (see :mod:`~acausal.solvers.simulation.inputs`); ``result[name]``
        is the interpolated input, taken from the right at a data time. Hybrid models
        restart at every data time (an event there only if a relation or discrete
        variable depends on the jump; see :mod:`~acausal.solvers.simulation.events`).
    input_interpolation : {"linear", "hold", "cubic"}
        Between samples: piecewise linear, zero-order hold (the previous sample holds
        until the next), or scipy's not-a-knot cubic spline.
    bounds : {"error", "warn", "off"}
        The run-time check of the variables' ``min``/``max`` (:mod:`acausal.solvers.bounds`)
        at every row of the result, with a tolerance from `rtol` and `atol`: ``"error"``
        raises BoundsError at the first output point past a bound, ``"warn"`` issues a
        BoundsWarning listing every violation and returns the full result. Start values
        and the initial point are checked whatever the mode.

    Returns
    -------
    Result
        Hybrid problems (``problem.events`` not None, see
        :mod:`~acausal.solvers.simulation.events`): two rows at each event time (left and
        right limit), ``result.events``, ``status == "terminated"`` after a
        ``terminate()``, and the extra ``stats`` keys ``state_events``, ``time_events``
        and ``events``; ``steps`` counts SUNDIALS's internal steps (the right-hand-side
        evaluations for the scipy methods, whose ``solve_ivp`` does not report steps);
        ``chunk_wall_time``, ``codegen`` and ``rootfinder`` options other than the
        defaults do not apply there.
        With ``stats`` keys ``solver``, ``rtol``, ``atol``, ``steps``, ``rhs_evaluations``,
        ``jacobian_evaluations`` (linear-solver setups for SUNDIALS), ``error_test_failures``,
        ``nonlinear_iterations``, ``n_chunks``, ``wall_time``, ``initialization_time``,
        ``integration_time``, ``integrators_built``, and with `codegen` ``c_code`` (``"C code:
        built in 12 s"``, ``"C code: cached"`` or ``"C code: loaded in this process"``).
        ``result.interrupted`` is True (and
        ``status == "interrupted"``) when Ctrl-C stopped the run; it then holds every
        finished output point.

    Raises
    ------
    ParameterError
        Unknown parameter names (with close matches), values outside their bounds.
    InitializationError
        From the initialization (see :func:`~acausal.solvers.initialize`);
        :class:`~acausal.errors.InitialBoundsError` for a start value or an initial value
        outside its variable's ``min``/``max``.
    BoundsError
        ``bounds="error"``: the solution left a variable's ``min``/``max``; names the
        variable, the bound, the value and the first output time past it, with
        ``partial_result`` up to the output point before. Also raised (caused by the solver
        failure) when a run that failed had left a bound before.
    EvaluationError
        The model is NaN or infinite at the initial point, or the integrator failed because
        an evaluation became NaN/infinite (e.g. ``sqrt`` of a pressure that went negative):
        ``variables`` names the outputs that are not finite there (at the state extrapolated
        from the last output point), ``time`` is where the integrator stopped; mid-run it
        also carries ``partial_result`` and ``solver``.
    SolverError
        The integrator failed otherwise, or a guard stopped it; carries ``time`` (where the
        integrator stopped), ``solver_message`` (flag, its meaning and SUNDIALS's words),
        ``variables`` (states with the largest or NaN values, then the tearing variables of
        a torn block without solution or with a singular Jacobian), ``block`` (the
        descriptions of those blocks), ``equations`` (their residual equations) and
        ``partial_result`` (the Result up to the last output point reached).
    OptionError
        Invalid options (unknown solver with close matches, time grid, limits, input
        series: unknown input names, bad data, dynamic state selection); an
        :class:`~acausal.errors.OptionError` is also a ValueError.

    Examples
    --------
    >>> res = simulate(problem, 10.0, "cvodes", params={"R": 2.0}, n_points=201)  # doctest: +SKIP
    >>> res["C.v"][-1]  # doctest: +SKIP
    """
    t_start = _time.perf_counter()
    solver = _canonical_solver(solver)
    rtol, atol = check_number("rtol", rtol), check_number("atol", atol)
    bounds = check_mode(bounds)
    for name, value in (("chunk_wall_time", chunk_wall_time), ("max_wall_time", max_wall_time),
                        ("max_step", max_step)):
        if value is not None and not value > 0:
            raise OptionError(f"{name} must be positive or None, got {value!r}")
    p = problem.parameter_vector(params)
    problem.check_structure(p)  # values the structure was decided with
    if problem.events is not None:  # discrete entries start at their start values
        ev = problem.events
        p[ev.d_offset:ev.d_offset + ev.n_d] = ev.d_start
    grid = Grid.make(start_time, stop_time, output_interval, n_points)
    schedule = None  # input time series: the derived problem and its segments
    if inputs is not None:
        schedule = InputSchedule(
            problem, parse_inputs(problem, inputs, input_interpolation, params), grid)
    built0, builds0 = BUILD_COUNTS["integrator"], len(BUILD_LOG)
    fns = get_functions(problem if schedule is None else schedule.problem, codegen=codegen,
                        rootfinder=rootfinder,
                        rootfinder_options=dict(rootfinder_options or {}))
    t0 = float(grid.t[0])
    p_init = p if schedule is None else schedule.start_p(p)
    check_start_values(problem)
    x0, z0, info = initialize(fns.problem, p_init, t0, steady_state_init, full_output=True)
    check_start(fns, t0, x0, z0, p_init)
    check_initial_point(fns.problem, fns, t0, x0, z0, p_init, rtol, atol)
    t_init = _time.perf_counter()
    if problem.events is not None:
        try:
            result = run_hybrid(problem, fns, solver, grid, x0, z0, p, rtol, atol, max_step,
                                max_steps, max_wall_time, solver_options, info, t_start,
                                t_init, InterruptWatch(raise_now=False), schedule=schedule,
                                progress=progress)
        except (SolverError, EvaluationError) as exc:
            raise_if_out_of_bounds(exc, bounds, rtol, atol)
            raise
        return check_result(result, bounds, rtol, atol, solver)

    store_z = solver == "idas" or problem.n_x == 0
    run = Run(fns, grid, x0, z0, store_z)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=float(grid.t[-1] - t0), desc=f"simulate {problem.name}", unit="s",
                   unit_scale=True)
    status, message, failure = "success", "", None
    watch = InterruptWatch(raise_now=solver in ("idas", "cvodes") and problem.n_x > 0)

    def integrate(g: Grid, xs: np.ndarray, zs: np.ndarray, pv: np.ndarray, r: Run) -> None:
        if problem.n_x == 0:
            _run_algebraic(fns, g, zs, pv, r, bar, watch)
        elif solver in ("idas", "cvodes"):
            extra = dict(solver_options or {})
            if extra.get("linear_solver") == "auto":  # the problem's choice, opt-in
                extra["linear_solver"] = (fns.idas_linear_solver if solver == "idas"
                                          else "csparse")
            opts = casadi_options(solver, rtol, atol, max_step, max_steps, extra, g.dt)
            run_casadi(fns, solver, g, xs, zs, pv, problem.x_nominal, opts, r,
                       chunk_wall_time, max_wall_time, bar, t_start, watch)
        else:
            run_scipy(fns, solver, g, xs, zs, pv, rtol, atol * problem.x_nominal,
                      max_step, max_steps, max_wall_time, solver_options, r, bar,
                      t_start, watch)

    try:
        with watch:
            if schedule is None:
                integrate(grid, x0, z0, p, run)
            else:
                run_segments(schedule, fns, grid, x0, z0, p, run, integrate,
                             split=solver in ("idas", "cvodes"))
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user (Ctrl-C)"
    except Failure as exc:
        status, message, failure = "failed", str(exc), exc
    except Guard as exc:
        status, message, failure = "failed", str(exc), Failure(exc.t, str(exc))
    except Exception:
        if not watch.hit:
            raise
        # a Ctrl-C that surfaced as another exception (e.g. SystemError from C code)
        status, message = "interrupted", "interrupted by the user (Ctrl-C)"
    finally:
        if bar is not None:
            bar.close()
    t_end = _time.perf_counter()

    n = run.reached + 1
    time = grid.t[:n].copy()
    X = run.X[:n]
    Z = run.Z[:n] if run.Z is not None else None
    fns_run, p_run, p_rows = fns, p, None
    if schedule is not None:  # the Result is one of the original problem
        p_run, p_rows = schedule.last_p, schedule.p_rows(p, time)
        fns = get_functions(problem, codegen=codegen, rootfinder=rootfinder,
                            rootfinder_options=dict(rootfinder_options or {}))
        if Z is not None and problem.n_z and n:
            Z = polish_rows(fns, time, X, p_rows, Z)
    elif Z is not None and problem.n_z and n:
        Z = fns.polish_z(time, X, p, Z)
    stats = dict(run.stats, solver=solver, rtol=rtol, atol=atol, wall_time=t_end - t_start,
                 initialization_time=t_init - t_start, integration_time=t_end - t_init,
                 integrators_built=BUILD_COUNTS["integrator"] - built0, status=status)
    if codegen:  # "C code: built in 12 s" / "cached" (on disk) / loaded in this process
        builds = BUILD_LOG[builds0:]
        stats["c_code"] = summary(builds) if builds else "C code: loaded in this process"
    provider = None
    if Z is None and problem.n_z:
        def provider() -> np.ndarray:
            if p_rows is not None:
                return z_rows(fns, time, X, p_rows, z0)
            return fns.z_trajectory(time, X, p, z0)
    result = Result(problem, fns, time, X, Z, p, stats=stats, initialization=info,
                    status=status, message=message, z_provider=provider, p_rows=p_rows)
    if failure is not None:
        t_fail = float(failure.t)
        zl = Z[-1] if Z is not None else None
        after = grid.t[grid.t > t_fail]
        probes = (t_fail, failure.t_trial) + ((float(after[0]),) if after.size else ())
        diag = diagnose(fns_run, float(time[-1]), X[-1], zl, p_run, probes, failure.torn)
        partial = (f"The partial result up to t = {time[-1]:.6g} is in "
                   "err.partial_result.")
        if failure.nan and diag.nan_outputs and not diag.block:
            err = EvaluationError(
                f"{solver}: {problem.name} produced NaN or infinity at t = {t_fail:.6g} in "
                f"{', '.join(diag.nan_outputs)} ({message}). {partial}", time=t_fail,
                variables=diag.nan_outputs,
                equations=[nm for nm in diag.nan_outputs if nm.startswith("der(")])
            err.partial_result = result  # the same attribute as on SolverError
            err.solver = solver
            raise_if_out_of_bounds(err, bounds, rtol, atol)
            raise err
        where = diag.block_text(float(time[-1]))
        failed = SolverError(
            f"{solver} failed at t = {t_fail:.6g} while simulating {problem.name} from "
            f"{t0:g} to {grid.t[-1]:g}: {message}. Suspect variables: "
            f"{', '.join(diag.variables) or '-'}{where}. {partial}",
            time=t_fail, solver=solver, solver_message=message, variables=diag.variables,
            block=diag.block, partial_result=result, equations=diag.equations)
        raise_if_out_of_bounds(failed, bounds, rtol, atol)
        raise failed
    return check_result(result, bounds, rtol, atol, solver)
