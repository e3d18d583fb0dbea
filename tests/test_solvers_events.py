"""Hybrid simulation (issue 12) against closed forms, on hand-made problems with events."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest

from acausal.errors import SolverError
from acausal.solvers.linearization import linearize
from acausal.solvers.reference_problems import (
    bouncing_ball,
    free_fall,
    sampled_hold,
    thermostat,
)
from acausal.solvers.simulation import simulate
from acausal.solvers.sweeps import sweep

G, E, H0 = 9.81, 0.8, 1.0
SUNDIALS = ["idas", "cvodes"]


def _impacts(n: int) -> np.ndarray:
    t1 = np.sqrt(2 * H0 / G)
    v1 = G * t1
    out = [t1]
    for k in range(1, n):
        out.append(out[-1] + 2 * E**k * v1 / G)
    return np.array(out)


def _switches(n: int) -> np.ndarray:
    tau, t_inf = 10.0, 320.0
    out = [tau * np.log((t_inf - 290) / (t_inf - 305))]
    for k in range(1, n):
        if k % 2:
            out.append(out[-1] + tau * np.log((305 - 290) / (295 - 290)))
        else:
            out.append(out[-1] + tau * np.log((t_inf - 295) / (t_inf - 305)))
    return np.array(out)


@pytest.mark.parametrize("solver", SUNDIALS + ["BDF", "Radau", "LSODA", "DOP853"])
def test_bouncing_ball_impacts_and_rest(solver: str) -> None:
    res = simulate(bouncing_ball(), 12.0, solver, rtol=1e-10, atol=1e-12)
    impacts = np.array([e.time for e in res.events if e.kind == "state" and "v" in e.changes
                        and e.changes["v"][1] > 0])
    np.testing.assert_allclose(impacts[:6], _impacts(6), rtol=1e-8)
    assert res["h"].min() >= -1e-6  # an ignored impact would let the ball fall through
    assert res.final("flying") == 0.0 and res.final("v") == 0.0  # at rest, held
    # left and right limits: two rows at each event time, v reversed between them
    i = int(np.flatnonzero(res.time == impacts[0])[0])
    assert res.time[i + 1] == impacts[0]
    assert res["v"][i] < 0 < res["v"][i + 1]
    df = res.to_pandas(["h", "v", "flying"])
    assert len(df) == len(res.time) and not df.index.is_unique


@pytest.mark.parametrize("solver", SUNDIALS + ["BDF", "Radau", "LSODA", "RK45"])
def test_sample_instants_exact(solver: str) -> None:
    res = simulate(sampled_hold(), 1.0, solver, n_points=11)
    times = [e.time for e in res.events if e.kind in ("time", "initial")]
    # the instant at the stop time is an event too
    np.testing.assert_allclose(times, 0.1 * np.arange(11), rtol=0, atol=1e-12)
    assert res.final("n") == 11.0
    held = res["y"]
    t = res.time
    assert held[np.flatnonzero(t == times[3])[-1]] == pytest.approx(np.sin(times[3]), abs=1e-15)
    q_exact = sum(0.1 * np.sin(tk) for tk in times[:10])
    assert res.final("q") == pytest.approx(q_exact, rel=1e-5)


@pytest.mark.parametrize("solver", SUNDIALS + ["BDF", "Radau", "LSODA", "DOP853"])
@pytest.mark.parametrize("dae", [False, True])
def test_thermostat_switching_times(solver: str, dae: bool) -> None:
    res = simulate(thermostat(dae=dae), 60.0, solver, rtol=1e-10, atol=1e-10)
    sw = np.array([e.time for e in res.events if "on" in e.changes and e.kind == "state"])
    np.testing.assert_allclose(sw[:4], _switches(4), rtol=1e-6)
    if dae:
        on = res["on"]
        np.testing.assert_allclose(res["Q"], 30.0 * on, atol=1e-6)


@pytest.mark.parametrize("solver", SUNDIALS + ["BDF"])
def test_chattering_is_named(solver: str) -> None:
    with pytest.raises(SolverError, match="chattering at t = 1.823.*T < T_low in thermostat"):
        simulate(thermostat(hysteresis=False), 20.0, solver)


def test_terminate_ends_cleanly() -> None:
    res = simulate(free_fall(), 5.0, "cvodes", rtol=1e-10, atol=1e-12)
    assert res.status == "terminated" and res.message == "the ball hit the ground"
    assert res.time[-1] == pytest.approx(np.sqrt(2 / G), rel=1e-8)


def test_assert_levels() -> None:
    with pytest.raises(SolverError, match="faster than 2 m/s"):
        simulate(free_fall(terminate=False, v_max=2.0), 1.0, "idas")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = simulate(free_fall(terminate=False, v_max=2.0, level="warning"), 1.0, "idas")
    assert res.status == "success"
    assert sum("faster than 2 m/s" in str(w.message) for w in caught) == 1


def test_pickled_hybrid_problem_simulates_the_same() -> None:
    prob = thermostat()
    again = pickle.loads(pickle.dumps(prob))
    a = simulate(prob, 30.0, "cvodes", rtol=1e-8)
    b = simulate(again, 30.0, "cvodes", rtol=1e-8)
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_array_equal(a["T"], b["T"])


def test_event_free_problem_has_no_events() -> None:
    from acausal.solvers.reference_problems import rc_circuit

    res = simulate(rc_circuit(), 1.0, "idas", n_points=11)
    assert res.events == [] and res.stats["integrators_built"] in (0, 1)
    assert len(np.unique(res.time)) == len(res.time)


def test_sweep_of_a_hybrid_problem() -> None:
    df = sweep(thermostat(), {"T_high": [300.0, 305.0]},
               lambda r: float(r.events[2].time), 30.0, executor="serial", progress=False,
               rtol=1e-10, atol=1e-10)
    tau, t_inf = 10.0, 320.0
    expected = [tau * np.log((t_inf - 290) / (t_inf - th)) for th in (300.0, 305.0)]
    np.testing.assert_allclose(df.iloc[:, 0].to_numpy(), expected, rtol=1e-6)


def test_linearize_hybrid_uses_the_current_discrete_values() -> None:
    prob = thermostat()
    # start values: heater off (on = 0), A = -k/C; B from the input-free model is empty
    sys0 = linearize(prob, inputs=[])
    np.testing.assert_allclose(sys0.A, [[-0.1]])
    res = simulate(prob, 3.0, "cvodes")  # heating: on = 1 at the end
    assert res.final("on") == 1.0
    sys1 = linearize(prob, res, inputs=["P"])
    np.testing.assert_allclose(sys1.B, [[0.1]])  # d der(T) / dP = on / C
    np.testing.assert_allclose(linearize(prob, inputs=["P"]).B, [[0.0]])


def test_plot_of_a_hybrid_result() -> None:
    import matplotlib

    matplotlib.use("Agg")
    res = simulate(bouncing_ball(), 2.0, "cvodes")
    ax = res.plot(["h", "flying"])
    assert len(ax.lines) == 2 and len(ax.lines[0].get_xdata()) == len(res.time)


@pytest.mark.parametrize("solver", SUNDIALS + ["Radau"])
def test_fixed_time_event(solver: str) -> None:
    import casadi as ca

    from acausal.problem import DAEProblem, EventData

    t, x, d = ca.SX.sym("time"), ca.SX.sym("x"), ca.SX.sym("d")
    events = EventData(
        d_names=["d"], d_start=np.zeros(1), d_offset=0, flags=ca.SX(0, 1), flag_names=[],
        zero=ca.SX(0, 1), zero_names=[], zero_condition=[], samples=[],
        time_events=[(0.5, "time >= 0.5 in step")], update_d=ca.if_else(t >= 0.5, 1, 0),
        update_x=x)
    prob = DAEProblem(t=t, x=x, z=ca.SX(0, 1), p=d, ode=d, alg=ca.SX(0, 1), x_names=["x"],
                      z_names=[], p_names=["d"], p_values=np.zeros(1), x_start=np.zeros(1),
                      z_start=np.zeros(0), outputs={}, fixed={"x": 0.0}, events=events)
    res = simulate(prob, 1.0, solver, n_points=3)  # 0.5 is also an output time
    ev = [e for e in res.events if e.kind == "time"]
    assert [e.time for e in ev] == [0.5] and ev[0].changes == {"d": (0.0, 1.0)}
    assert list(res.time) == [0.0, 0.5, 0.5, 1.0]
    assert res.final("x") == pytest.approx(0.5, rel=1e-6)


def test_progress_bar_of_a_hybrid_run_reaches_the_stop_time(capsys):
    """``progress=True`` showed nothing for hybrid runs; the bar now follows the simulated
    time through the events to the stop time."""
    import acausal as ac
    from acausal.library.demos import BouncingBall

    res = ac.compile(BouncingBall).simulate(2.0, progress=True)
    assert len(res.events) > 1
    err = capsys.readouterr().err
    assert "simulate BouncingBall" in err and "100%" in err
