"""simulate(): accuracy against analytic solutions, every solver, failures, caching, Ctrl-C."""

from __future__ import annotations

import re
import shutil
import signal
import sys
import threading
import time

import casadi as ca
import numpy as np
import pytest

from acausal.errors import EvaluationError, ParameterError, SolverError, UnknownNameError
from acausal.solvers import SOLVERS, DAEProblem, Result, simulate
from acausal.solvers import reference_problems as ex
from acausal.solvers.counters import BUILD_COUNTS

E = ca.SX(0, 1)


def msd_exact(t, m=1.0, c=0.4, k=4.0, s0=1.0, v0=0.0):
    """Position of the underdamped ``m s'' + c s' + k s = 0`` from ``s(0) = s0, v(0) = v0``."""
    w = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    wd = w * np.sqrt(1 - zeta**2)
    a = zeta * w
    return np.exp(-a * t) * (s0 * np.cos(wd * t) + (v0 + a * s0) / wd * np.sin(wd * t))


# ---------------------------------------------------------------------- accuracy
@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_rc_charging_matches_the_analytic_solution_tightly(solver):
    P = ex.rc_circuit(V=1.0, R=2.0, C=0.5)  # tau = R C = 1
    res = simulate(P, 5.0, solver, rtol=1e-10, atol=1e-12)
    exact = 1.0 - np.exp(-res.time)
    assert res.time[0] == 0.0 and res.time[-1] == 5.0 and len(res.time) == 500
    assert np.max(np.abs(res["C.v"] - exact)) < 2e-9
    assert np.max(np.abs(res["R.i"] - (1.0 - exact) / 2.0)) < 2e-9
    assert np.max(np.abs(res["der(C.v)"] - np.exp(-res.time))) < 5e-9


def test_mass_spring_damper_matches_the_analytic_solution_and_loses_energy():
    P = ex.mass_spring_damper()
    for solver in ("idas", "cvodes", "LSODA", "DOP853"):
        res = simulate(P, 10.0, solver, rtol=1e-9, atol=1e-11, n_points=401)
        s_exact = msd_exact(res.time)
        assert np.max(np.abs(res["mass.s"] - s_exact)) < 1e-6, solver
        energy = res["energy"]
        assert np.all(np.diff(energy) <= 1e-9), solver  # damping only removes energy
        np.testing.assert_allclose(res["der(mass.s)"], res["mass.v"], atol=1e-12)
        np.testing.assert_allclose(res["spring.f"], -4.0 * res["mass.s"], atol=1e-12)


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_dae_with_an_algebraic_current(solver):
    P = ex.rc_circuit(algebraic_current=True, V=1.0, R=2.0, C=0.5)
    res = simulate(P, 4.0, solver, rtol=1e-9, atol=1e-11)
    exact = 1.0 - np.exp(-res.time)
    assert np.max(np.abs(res["C.v"] - exact)) < 1e-7
    # z is consistent everywhere: on IDAS from the integrator, on CVODES re-solved.
    np.testing.assert_allclose(res["R.i"], (1.0 - res["C.v"]) / 2.0, atol=1e-9)
    np.testing.assert_allclose(res["C.i"], res["R.i"], atol=0)
    assert res.z.shape == (500, 1)
    assert res.initialization.method == "newton"
    assert res.z[0, 0] == pytest.approx(0.5, abs=1e-12)


def test_idas_starts_a_dae_whose_algebraic_variable_moves_at_t0_with_tight_tolerances():
    # Two unit inductors in series driven by sin(2 pi t): z = l1.v = -sin(2 pi t) / 2 has
    # dz/dt != 0 at t = 0, which IDAS's error test on z could not accept at atol = 1e-12.
    t, i, v = ca.SX.sym("time"), ca.SX.sym("l1.i"), ca.SX.sym("l1.v")
    P = DAEProblem(t=t, x=i, z=v, p=E, ode=v, alg=-(v + v + ca.sin(2 * np.pi * t)),
                   x_names=["l1.i"], z_names=["l1.v"], p_names=[], p_values=[],
                   x_start=[0.0], z_start=[0.0], outputs={}, fixed={"l1.i": 0.0})
    res = simulate(P, 2.0, "idas", rtol=1e-10, atol=1e-12, n_points=41)
    exact = (np.cos(2 * np.pi * res.time) - 1) / (4 * np.pi)
    assert np.max(np.abs(res["l1.i"] - exact)) < 1e-8
    np.testing.assert_allclose(res["l1.v"], -np.sin(2 * np.pi * res.time) / 2, atol=1e-9)


def _badly_scaled(nominal: bool) -> DAEProblem:
    """A pressure p' = -(p - 2e5), p(0) = 3e5 Pa, next to an oscillator of amplitude 1e-5 m
    (z'' = -(2 pi)^2 z): ten orders of magnitude apart, exact solutions known."""
    t = ca.SX.sym("time")
    p, z, v = (ca.SX.sym(n) for n in ("tank.p", "piston.z", "piston.v"))
    return DAEProblem(t=t, x=ca.vertcat(p, z, v), z=E, p=E,
                      ode=ca.vertcat(-(p - 2e5), v, -(2 * np.pi) ** 2 * z), alg=E,
                      x_names=["tank.p", "piston.z", "piston.v"], z_names=[], p_names=[],
                      p_values=[], x_start=[3e5, 1e-5, 0.0], z_start=[], outputs={},
                      x_nominal=[1e5, 1e-5, 1e-4] if nominal else None)


@pytest.mark.parametrize("solver", SOLVERS)
def test_nominal_values_scale_the_absolute_tolerance_of_each_state(solver):
    """atol = 1e-6 suits the pressure but is a tenth of the oscillator's amplitude: unscaled
    the oscillator is not controlled at all (errors of 5-190 % of its amplitude); with the
    nominal values its absolute tolerance is 1e-11 m and it is accurate."""

    def errors(res):
        z = 1e-5 * np.cos(2 * np.pi * res.time)
        p = 2e5 + 1e5 * np.exp(-res.time)
        return (np.max(np.abs(res["piston.z"] - z)) / 1e-5,
                np.max(np.abs(res["tank.p"] - p)) / 1e5)

    kw = dict(rtol=1e-6, atol=1e-6, n_points=201)
    ez_scalar, _ = errors(simulate(_badly_scaled(False), 10.0, solver, **kw))
    ez, ep = errors(simulate(_badly_scaled(True), 10.0, solver, **kw))
    assert ez_scalar > 2e-2
    assert ez < 1e-3 and ep < 1e-6


def test_every_solver_agrees_on_a_smooth_nonlinear_model():
    P = ex.pendulum(phi0=1.0, d=0.3)
    ref = simulate(P, 3.0, "idas", rtol=1e-11, atol=1e-13, n_points=61)
    for solver in SOLVERS:
        res = simulate(P, 3.0, solver, rtol=1e-8, atol=1e-10, n_points=61)
        assert res.stats["solver"] == solver
        err = np.max(np.abs(res["pendulum.phi"] - ref["pendulum.phi"]))
        assert err < 1e-5, (solver, err)


def test_solver_names_are_case_insensitive_and_checked():
    res = simulate(ex.rc_circuit(), 1.0, "rk45", n_points=11)
    assert res.stats["solver"] == "RK45"
    with pytest.raises(ValueError, match="unknown solver 'ida'.*'idas'"):
        simulate(ex.rc_circuit(), 1.0, "ida")


def test_algebraic_only_problem_is_solved_pointwise():
    P = ex.algebraic_only(a=2.0)
    res = simulate(P, 1.0, n_points=11)
    q = res["valve.q"]
    np.testing.assert_allclose(q**3 + q, 2.0 * (1.0 + res.time), atol=1e-9)
    np.testing.assert_allclose(res["valve.q2"], 2 * q)


# ---------------------------------------------------------------------- result API
def test_result_names_pandas_final_and_unknown_names():
    P = ex.mass_spring_damper()
    res = simulate(P, 2.0, "cvodes", n_points=21)
    assert isinstance(res, Result) and len(res) == 21 and not res.interrupted
    assert set(res.names) >= {"mass.s", "mass.v", "der(mass.v)", "energy", "k", "F"}
    np.testing.assert_array_equal(res["k"], np.full(21, 4.0))
    df = res.to_pandas(["mass.s", "energy"])
    assert list(df.columns) == ["mass.s", "energy"] and df.index.name == "time"
    np.testing.assert_array_equal(df.index.to_numpy(), res.time)
    assert set(res.to_pandas().columns) == set(res.names)
    assert res.final("mass.s") == res["mass.s"][-1]
    res["mass.s"][:] = 0.0  # a copy: the result is not modified
    assert res["mass.s"][0] == 1.0
    with pytest.raises(UnknownNameError, match=r"'mass.S'.*did you mean .*'mass.s'") as err:
        res["mass.S"]
    assert isinstance(err.value, AttributeError)
    assert "mass.s" in err.value.suggestions
    stats = res.stats
    for key in ("steps", "rhs_evaluations", "jacobian_evaluations", "wall_time", "solver",
                "rtol", "atol", "n_chunks"):
        assert key in stats
    assert stats["steps"] > 0 and stats["rhs_evaluations"] > 0 and stats["rtol"] == 1e-6


def test_plot_draws_into_given_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = simulate(ex.rc_circuit(), 1.0, n_points=11)
    fig, ax = plt.subplots()
    assert res.plot(["C.v", "R.i"], ax=ax) is ax
    assert [ln.get_label() for ln in ax.get_lines()] == ["C.v", "R.i"]
    with pytest.raises(UnknownNameError):
        res.plot("nope", ax=ax)
    plt.close(fig)


def test_output_grid_options():
    P = ex.rc_circuit()
    res = simulate(P, 1.0, output_interval=0.3, start_time=0.1)
    np.testing.assert_allclose(res.time, [0.1, 0.4, 0.7, 1.0])
    res = simulate(P, 1.0, output_interval=0.3)
    np.testing.assert_allclose(res.time, [0.0, 0.3, 0.6, 0.9, 1.0])
    np.testing.assert_allclose(res["C.v"], 1 - np.exp(-res.time), atol=1e-5)
    with pytest.raises(ValueError, match="not both"):
        simulate(P, 1.0, output_interval=0.1, n_points=5)
    with pytest.raises(ValueError, match="after start_time"):
        simulate(P, 0.0)


def test_unknown_parameter_names_are_reported_with_close_matches():
    with pytest.raises(ParameterError, match="did you mean 'R'"):
        simulate(ex.rc_circuit(), 1.0, params={"r": 3.0})


def test_unknown_keyword_arguments_are_rejected():
    with pytest.raises(TypeError):
        simulate(ex.rc_circuit(), 1.0, reltol=1e-3)


# ---------------------------------------------------------------------- failures
@pytest.mark.parametrize("solver", ["idas", "cvodes", "BDF", "RK45", "LSODA"])
def test_blow_up_raises_solver_error_with_the_time_reached(solver):
    t0 = time.perf_counter()
    with pytest.raises(SolverError) as info:
        simulate(ex.blow_up(), 2.0, solver)
    assert time.perf_counter() - t0 < 10.0
    err = info.value
    assert 0.9 < err.time <= 1.0 + 1e-6  # x = 1 / (1 - t) escapes at t = 1
    assert err.solver == solver and err.solver_message
    assert err.variables == ["x"]
    part = err.partial_result
    assert isinstance(part, Result) and part.status == "failed"
    assert 0.9 < part.time[-1] < 1.0
    early = part.time < 0.5  # near the singularity the error grows like 1 / (1 - t)^2
    np.testing.assert_allclose(part["x"][early], 1.0 / (1.0 - part.time[early]), rtol=1e-4)
    assert f"t = {err.time:.6g}" in str(err)


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_failure_time_is_where_the_integrator_stopped_not_the_last_output(solver):
    with pytest.raises(SolverError) as info:
        simulate(ex.blow_up(), 2.0, solver, n_points=11)
    assert abs(info.value.time - 1.0) < 0.01
    assert info.value.partial_result.time[-1] == pytest.approx(0.8)


def _draining_tank() -> DAEProblem:
    """p' = -(sqrt(p) + 1), p(0) = 1: the pressure reaches 0 at t = 2 - 2 ln 2, where the
    orifice flow sqrt(p) turns NaN."""
    t, p = ca.SX.sym("time"), ca.SX.sym("tank.p")
    q = ca.sqrt(p)
    return DAEProblem(t=t, x=p, z=E, p=E, ode=-(q + 1.0), alg=E, x_names=["tank.p"],
                      z_names=[], p_names=[], p_values=[], x_start=[1.0], z_start=[],
                      outputs={"orifice.q": q, "pump.q": ca.SX(1.0)}, fixed={"tank.p": 1.0},
                      name="Tank")


@pytest.mark.parametrize("solver", SOLVERS)
def test_nan_produced_mid_run_raises_evaluation_error_naming_the_variable(solver):
    with pytest.raises(EvaluationError) as info:
        simulate(_draining_tank(), 1.0, solver)
    err = info.value
    assert abs(err.time - (2 - 2 * np.log(2))) < 0.01
    assert "orifice.q" in err.variables and "pump.q" not in err.variables
    assert "der(tank.p)" in err.equations
    assert err.partial_result.status == "failed" and err.partial_result.time[-1] < err.time


def _vanishing_root() -> DAEProblem:
    """x' = z with z^2 = 1 - t: the torn block loses its (real) solution at t = 1."""
    t, x, z = ca.SX.sym("time"), ca.SX.sym("tank.m"), ca.SX.sym("orifice.q")
    return DAEProblem(t=t, x=x, z=z, p=E, ode=z, alg=z**2 - (1 - t), x_names=["tank.m"],
                      z_names=["orifice.q"], p_names=[], p_values=[], x_start=[0.0],
                      z_start=[1.0], outputs={}, residual_names=["orifice law"],
                      block_of_z={"orifice.q": "nonlinear system of size 1 in orifice"})


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("feeds_the_ode", [True, False])
def test_a_torn_block_without_solution_is_named_in_the_solver_error(solver, feeds_the_ode):
    P = _vanishing_root()
    if not feeds_the_ode:  # x' = 1: the ODE form would not even notice that z is gone
        P = DAEProblem(t=P.t, x=P.x, z=P.z, p=E, ode=ca.SX(1.0), alg=P.alg,
                       x_names=P.x_names, z_names=P.z_names, p_names=[], p_values=[],
                       x_start=[0.0], z_start=[1.0], outputs={}, block_of_z=P.block_of_z)
    t0 = time.process_time()  # CPU time: the machine may be loaded
    with pytest.raises(SolverError) as info:
        simulate(P, 2.0, solver)
    assert time.process_time() - t0 < 5.0
    err = info.value
    assert 0.95 < err.time < 1.05
    assert "nonlinear system of size 1 in orifice" in err.block
    assert "orifice.q" in err.variables
    assert err.partial_result.time[-1] < 1.0
    assert "casadi" not in str(err).lower()  # no CasADi internals in the message
    quoted = [float(x) for x in re.findall(r"\bt = ([-+]?[0-9.]+(?:e[-+]?[0-9]+)?)",
                                           str(err))]
    assert quoted and all(0.0 <= q <= 2.0 for q in quoted)  # model times, not normalized


def _fold_at_start() -> DAEProblem:
    """x' = 1, v' = q with q^2 = x, x(0) = 0: the torn block sits on its fold at the start
    (d(q^2 - x)/dq = 0), where neither Newton nor the implicit-function derivative works."""
    t, x, v, q = (ca.SX.sym(n) for n in ("time", "x", "v", "valve.q"))
    return DAEProblem(t=t, x=ca.vertcat(x, v), z=q, p=E, ode=ca.vertcat(1.0, q),
                      alg=q**2 - x, x_names=["x", "v"], z_names=["valve.q"], p_names=[],
                      p_values=[], x_start=[0.0, 0.0], z_start=[0.0], outputs={},
                      fixed={"x": 0.0, "v": 0.0}, residual_names=["valve law"],
                      block_of_z={"valve.q": "nonlinear system of size 1 in valve"})


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_singular_torn_block_at_the_start_is_named_with_its_equations(solver):
    with pytest.raises(SolverError) as info:
        simulate(_fold_at_start(), 1.0, solver)
    err = info.value
    assert err.time == 0.0 and "valve.q" in err.variables
    assert err.block == "nonlinear system of size 1 in valve"
    assert err.equations == ["valve law"]
    assert "its Jacobian with respect to valve.q is singular at t = 0" in str(err)
    assert "residual equations: valve law" in str(err)
    assert "casadi" not in str(err).lower() and ".cpp" not in str(err)


def test_failure_time_is_exact_on_worker_threads_running_at_once():
    """SUNDIALS's "At t = ..." is captured per thread: two runs failing concurrently each
    get their own failure time, and sys.stderr is restored afterwards."""
    stderr = sys.stderr
    errors: dict[str, BaseException] = {}
    barrier = threading.Barrier(2)

    def run(solver: str) -> None:
        barrier.wait()
        try:
            simulate(ex.blow_up(), 2.0, solver, n_points=11)
        except SolverError as exc:
            errors[solver] = exc

    threads = [threading.Thread(target=run, args=(s,)) for s in ("idas", "cvodes")]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert sorted(errors) == ["cvodes", "idas"]
    for err in errors.values():
        assert abs(err.time - 1.0) < 0.01, err.time  # not the last output point, 0.8
        assert err.partial_result.time[-1] == pytest.approx(0.8)
    assert sys.stderr is stderr


def test_nan_at_the_start_raises_evaluation_error_naming_the_variables():
    with pytest.raises(EvaluationError) as info:
        simulate(ex.nan_at_start(), 1.0)
    err = info.value
    assert err.time == 0.0
    assert "valve.q" in err.variables and "der(tank.h)" in err.variables
    assert "tank.ok" not in err.variables and "tank.h" not in err.variables
    assert "valve.q" in str(err)


def _stiff() -> DAEProblem:
    t, x = ca.SX.sym("time"), ca.SX.sym("x")
    return DAEProblem(t=t, x=x, z=E, p=E, ode=-1e6 * (x - ca.cos(t)), alg=E, x_names=["x"],
                      z_names=[], p_names=[], p_values=[], x_start=[1.0], z_start=[],
                      outputs={})


def test_explicit_solver_on_a_stiff_problem_stops_at_the_wall_time_guard():
    t0 = time.perf_counter()
    with pytest.raises(SolverError, match="max_wall_time") as info:
        simulate(_stiff(), 100.0, "RK45", max_wall_time=0.3)
    assert time.perf_counter() - t0 < 5.0
    part = info.value.partial_result
    assert part.time[-1] < 100.0 and np.all(np.isfinite(part["x"]))
    # A stiff solver has no trouble with it.
    res = simulate(_stiff(), 100.0, "BDF", n_points=11)
    np.testing.assert_allclose(res["x"], np.cos(res.time), atol=1e-4)


def test_step_limits_are_enforced():
    with pytest.raises(SolverError, match="TOO_MUCH_WORK") as info:
        simulate(ex.mass_spring_damper(), 10.0, "cvodes", max_steps=3, n_points=3)
    assert info.value.time < 10.0
    with pytest.raises(SolverError, match="max_steps = 50"):
        simulate(_stiff(), 1.0, "RK45", max_steps=50)


# ---------------------------------------------------------------------- caching
def test_changing_parameters_or_times_does_not_rebuild_anything():
    P = ex.rc_circuit(algebraic_current=True)
    for solver in ("idas", "cvodes"):
        simulate(P, 1.0, solver)
    before = dict(BUILD_COUNTS)
    finals = []
    for solver in ("idas", "cvodes"):
        for R in (1.0, 2.0, 4.0):
            finals.append(simulate(P, 1.0, solver, params={"R": R}).final("C.v"))
        simulate(P, 7.5, solver, start_time=0.5)  # other start and stop, same n_points
        simulate(P, 3.0, solver, params={"C": 2.0, "V": 3.0})
    assert dict(BUILD_COUNTS) == before
    # larger resistance -> slower charging, on both solvers
    assert finals[0] > finals[1] > finals[2] and finals[3] > finals[4] > finals[5]
    exact = 1.0 - np.exp(-1.0 / (np.array([1.0, 2.0, 4.0]) * 0.5))
    np.testing.assert_allclose(finals[:3], exact, rtol=1e-5)
    np.testing.assert_allclose(finals[3:], exact, rtol=1e-5)
    # Another number of output points needs one new integrator object, no new functions.
    simulate(P, 1.0, "idas", n_points=50)
    assert BUILD_COUNTS["functions"] == before["functions"]
    assert BUILD_COUNTS["initialization"] == before["initialization"]
    assert BUILD_COUNTS["integrator"] - before["integrator"] <= 2


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
def test_codegen_matches_sx_and_compiles_once_per_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(tmp_path))
    P = ex.rc_circuit(algebraic_current=True)
    compiled0 = BUILD_COUNTS["compile"]
    for solver in ("idas", "cvodes"):
        ref = simulate(P, 2.0, solver, rtol=1e-9, atol=1e-11)
        res = simulate(P, 2.0, solver, rtol=1e-9, atol=1e-11, codegen=True)
        np.testing.assert_allclose(res["R.i"], ref["R.i"], atol=1e-12)
    n_compiled = BUILD_COUNTS["compile"] - compiled0
    assert n_compiled == 4  # DAE oracle; alg(z), d alg/dz and ode(z) around the rootfinder
    assert len(list(tmp_path.glob("*.so"))) == 4
    # A new problem object with the same content loads the libraries from disk.
    Q = ex.rc_circuit(algebraic_current=True)
    simulate(Q, 2.0, "idas", codegen=True)
    simulate(Q, 2.0, "cvodes", codegen=True)
    assert BUILD_COUNTS["compile"] - compiled0 == n_compiled


def test_progress_bar_runs_without_warnings(capsys):
    res = simulate(ex.rc_circuit(), 1.0, "cvodes", progress=True)
    assert res.status == "success"
    res = simulate(ex.rc_circuit(), 1.0, "RK45", progress=True)
    assert "simulate RC" in capsys.readouterr().err


# ---------------------------------------------------------------------- Ctrl-C
# Ctrl-C is pressed through the progress hook (the ``ctrl_c`` fixture of conftest.py) once a
# set part of the run is finished, not after a wall-clock time, which on a loaded machine
# can come before the first chunk is done.
def _fast_oscillator(w: float) -> DAEProblem:
    t, s, v = ca.SX.sym("time"), ca.SX.sym("s"), ca.SX.sym("v")
    return DAEProblem(t=t, x=ca.vertcat(s, v), z=E, p=E, ode=ca.vertcat(v, -w**2 * s), alg=E,
                      x_names=["s", "v"], z_names=[], p_names=[], p_values=[],
                      x_start=[1.0, 0.0], z_start=[], outputs={}, name="fast")


def _simulate_until_ctrl_c(P: DAEProblem, horizon: float, solver: str) -> Result:
    """A run far longer than the test (about a minute uninterrupted); max_wall_time makes
    an ignored Ctrl-C fail the test instead of stalling it."""
    handler, stderr = signal.getsignal(signal.SIGINT), sys.stderr
    res = simulate(P, horizon, solver, rtol=1e-8, atol=1e-10, chunk_wall_time=0.1,
                   max_wall_time=120.0, progress=True)
    # the interrupt went no further: handler and stderr are restored
    assert signal.getsignal(signal.SIGINT) is handler and sys.stderr is stderr
    assert res.interrupted and res.status == "interrupted", res
    assert "Ctrl-C" in res.message
    assert res.time[-1] < horizon
    np.testing.assert_allclose(res["s"], np.cos(20.0 * res.time), atol=1e-3)
    return res


@pytest.mark.parametrize("solver, horizon", [("cvodes", 2000.0), ("RK45", 400.0)])
def test_ctrl_c_returns_the_finished_part(solver, horizon, ctrl_c):
    dt = horizon / 499  # 500 output points
    P = _fast_oscillator(20.0)
    bars = ctrl_c(after=3 * dt)  # SIGINT once three output intervals are done
    res = _simulate_until_ctrl_c(P, horizon, solver)
    (bar,) = bars
    assert bar.closed and not bar.late  # the run stopped at the Ctrl-C
    # Every output point reached before Ctrl-C is kept, and none after it: CVODES stops
    # at the end of its chunk, RK45 after the step in which the SIGINT came.
    assert len(res.time) >= 4
    assert res.time[-1] <= bar.pressed_at * (1 + 1e-12) and bar.pressed_at < res.time[-1] + dt
    if solver == "cvodes":
        assert res.time[-1] == pytest.approx(bar.pressed_at, rel=1e-12)
        assert res.stats["n_chunks"] >= 1
    assert simulate(P, 1.0, solver).status == "success"  # nothing left behind


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_ctrl_c_inside_an_integrator_call_keeps_the_finished_chunks(solver, ctrl_c):
    # The SIGINT comes 20 ms after the first chunk, normally inside the next integrator
    # call (where CasADi reports it as a failed right-hand side); on a loaded machine it may
    # come later or between chunks, which changes nothing below.
    bars = ctrl_c(after=0.0, delay=0.02)
    res = _simulate_until_ctrl_c(_fast_oscillator(20.0), 2000.0, solver)
    (bar,) = bars
    assert bar.pressed_at > 0.0 and bar.closed
    assert res.time[-1] >= bar.pressed_at * (1 - 1e-12)  # the first chunk is kept
    assert res.stats["n_chunks"] >= 1
