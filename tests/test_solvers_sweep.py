"""sweep(): serial, process pool and dask paths, per-point errors, retries after a killed
worker, Ctrl-C."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
from pathlib import Path

import cloudpickle
import numpy as np
import pandas as pd
import pytest

from acausal.errors import ParameterError
from acausal.solvers import reference_problems as ex
from acausal.solvers import sweep

# Metrics below are shipped to worker processes by value, so the workers need not import
# this test module.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

GRID = {"R": [1.0, 2.0], "C": [0.25, 0.5]}


def final_voltage(res):
    return res.final("C.v")


def voltage_and_current(res):
    return {"v_end": res.final("C.v"), "i_start": res["R.i"][0]}


def expected_final(R, C, t=1.0):
    return 1.0 - np.exp(-t / (R * C))


def fails_for_small_R(res):
    if res.params["R"] < 1.5:
        raise ValueError("metric refuses R < 1.5")
    return res.final("C.v")


class KillOnce:
    """Kills the worker process the first time it sees the point R = 2, C = 0.25 (an
    atomically created marker file makes every later attempt survive)."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __call__(self, res):
        if res.params["R"] == 2.0 and res.params["C"] == 0.25:
            try:
                os.close(os.open(self.marker, os.O_CREAT | os.O_EXCL))
            except FileExistsError:
                pass
            else:
                os.kill(os.getpid(), signal.SIGKILL)
        return res.final("C.v")


class KillEveryWorkerOnce(KillOnce):
    """Kills each dask worker once (by name, a restarted worker keeps its name), on its
    first point: all workers die at about the same time."""

    def __call__(self, res):
        from distributed import get_worker

        marker = f"{self.marker}.{get_worker().name}"
        try:
            os.close(os.open(marker, os.O_CREAT | os.O_EXCL))
        except FileExistsError:
            pass
        else:
            os.kill(os.getpid(), signal.SIGKILL)
        return res.final("C.v")


def _check_grid_frame(df):
    assert list(df.index.names) == ["R", "C"]
    assert list(df.columns) == ["final_voltage", "error", "wall_time", "status"]
    assert (df["status"] == "ok").all() and df["error"].isna().all()
    for (R, C), v in df["final_voltage"].items():
        assert v == pytest.approx(expected_final(R, C), abs=1e-5)
    assert (df["wall_time"] > 0).all()


def test_serial_sweep_over_a_cartesian_grid():
    df = sweep(ex.rc_circuit(), GRID, final_voltage, 1.0, executor="serial", progress=False)
    assert len(df) == 4 and df.attrs["interrupted"] is False
    assert list(df.index) == [(1.0, 0.25), (1.0, 0.5), (2.0, 0.25), (2.0, 0.5)]
    _check_grid_frame(df)


def test_list_of_points_and_dict_metrics():
    points = [{"R": 1.0}, {"R": 4.0}]
    df = sweep(ex.rc_circuit(), points, voltage_and_current, 2.0, executor="serial",
               progress=False, solver="cvodes")
    assert df.index.name == "R" and list(df.index) == [1.0, 4.0]
    assert list(df.columns[:2]) == ["v_end", "i_start"]
    np.testing.assert_allclose(df["i_start"], [1.0, 0.25])
    assert df.loc[1.0, "v_end"] > df.loc[4.0, "v_end"]  # larger R charges slower
    for R in (1.0, 4.0):
        assert df.loc[R, "v_end"] == pytest.approx(expected_final(R, 0.5, t=2.0), abs=1e-5)


def test_a_failing_point_is_reported_and_the_others_return():
    P = ex.rc_circuit()
    df = sweep(P, {"R": [0.0, 1.0, 2.0]}, final_voltage, 1.0, executor="serial",
               progress=False)
    assert list(df["status"]) == ["error", "ok", "ok"]
    assert df.loc[0.0, "error"].startswith("EvaluationError")  # der(C.v) = inf at R = 0
    assert np.isnan(df.loc[0.0, "final_voltage"])
    assert df.loc[2.0, "final_voltage"] == pytest.approx(expected_final(2.0, 0.5), abs=1e-5)
    df = sweep(P, {"R": [1.0, 2.0]}, fails_for_small_R, 1.0, executor="serial",
               progress=False)
    assert list(df["status"]) == ["error", "ok"]
    assert "metric refuses R < 1.5" in df.loc[1.0, "error"]


def test_unknown_parameter_names_fail_before_anything_runs():
    with pytest.raises(ParameterError, match="did you mean 'R'"):
        sweep(ex.rc_circuit(), {"r": [1.0]}, final_voltage, 1.0, executor="serial",
              progress=False)


def test_callable_building_a_problem_per_point():
    df = sweep(lambda V: ex.rc_circuit(V=V), {"V": [1.0, 3.0]}, lambda r: r.final("C.v"),
               1.0, executor="serial", progress=False)
    assert list(df.columns[:1]) == ["metric"]
    np.testing.assert_allclose(df["metric"], np.array([1.0, 3.0]) * expected_final(2.0, 0.5),
                               atol=1e-5)


def test_ctrl_c_keeps_the_finished_points():
    calls = []

    def metric(res):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return res.final("C.v")

    df = sweep(ex.rc_circuit(), GRID, metric, 1.0, executor="serial", progress=False)
    assert df.attrs["interrupted"] is True
    assert list(df["status"]) == ["ok", "ok", "interrupted", "interrupted"]
    assert df["metric"].notna().sum() == 2
    for (R, C), v in df["metric"].iloc[:2].items():
        assert v == pytest.approx(expected_final(R, C), abs=1e-5)


def test_ctrl_c_stops_the_process_pool_and_keeps_the_finished_points(ctrl_c):
    # A real SIGINT once the first point is in (conftest.py's ctrl_c presses it from the
    # progress bar's update): the pool is terminated, the other points are marked.
    children = set(mp.active_children())
    bars = ctrl_c(after=1)
    grid = {"R": [1.0, 2.0, 4.0], "C": [0.25, 0.5]}
    df = sweep(ex.rc_circuit(), grid, final_voltage, 1.0, progress=True)
    (bar,) = bars
    assert bar.closed and not bar.late
    assert df.attrs["interrupted"] is True
    done = df[df["status"] == "ok"]
    assert len(done) == 1 and (df["status"] != "error").all()
    assert (df.loc[df["status"] == "interrupted", "error"] == "interrupted").all()
    assert df["final_voltage"].notna().sum() == 1
    (R, C), v = next(iter(done["final_voltage"].items()))
    assert v == pytest.approx(expected_final(R, C), abs=1e-5)
    # No worker left running when sweep returns: they are terminated and waited for.
    assert not [p for p in set(mp.active_children()) - children if p.is_alive()]


def test_process_pool_matches_serial_and_reports_errors():
    P = ex.rc_circuit()
    grid = {"R": [0.0, 1.0, 2.0], "C": [0.25, 0.5]}
    serial = sweep(P, grid, final_voltage, 1.0, executor="serial", progress=False)
    pooled = sweep(P, grid, final_voltage, 1.0, progress=True)  # default: 2 processes
    pd.testing.assert_frame_equal(pooled.drop(columns="wall_time"),
                                  serial.drop(columns="wall_time"))
    assert (pooled.loc[0.0, "status"] == "error").all()


def test_process_pool_retries_the_points_of_a_killed_worker(tmp_path):
    df = sweep(ex.rc_circuit(), GRID, KillOnce(tmp_path / "killed"), 1.0, progress=False,
               retries=1)
    assert (tmp_path / "killed").exists()  # a worker really died
    assert (df["status"] == "ok").all(), df
    for (R, C), v in df["metric"].items():  # an instance has no __name__: "metric"
        assert v == pytest.approx(expected_final(R, C), abs=1e-5)


def test_pool_workers_load_the_c_library_the_sweep_built_once(tmp_path, monkeypatch):
    """codegen=True on a pool of 2 workers with an empty cache: the C code is compiled
    once, in the calling process, and no worker compiles (the counters of each point's
    process, summed in df.attrs["builds"]); each worker builds the functions and the
    integrator once, not per point."""
    from acausal.solvers.counters import BUILD_COUNTS

    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(tmp_path))
    compiles = BUILD_COUNTS["compile"]
    grid = {"R": [1.0, 2.0, 3.0], "C": [0.25, 0.5]}
    df = sweep(ex.rc_circuit(), grid, final_voltage, 1.0, progress=False, codegen=True)
    assert (df["status"] == "ok").all(), df
    for (R, C), v in df["final_voltage"].items():
        assert v == pytest.approx(expected_final(R, C), abs=1e-5)
    assert BUILD_COUNTS["compile"] - compiles >= 1  # built here, into tmp_path
    assert list(tmp_path.glob("acausal_dae_oracle_*.so"))
    builds = df.attrs["builds"]
    assert builds.get("compile", 0) == 0, builds
    assert 1 <= builds.get("functions", 0) <= 2 and 1 <= builds.get("integrator", 0) <= 2


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=50)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def worker_function_builds():
    from acausal.solvers.counters import BUILD_COUNTS  # the worker's own counter

    return BUILD_COUNTS["functions"]


def test_dask_cluster_runs_the_points(dask_client):
    df = sweep(ex.rc_circuit(), GRID, final_voltage, 1.0, executor=dask_client,
               progress=False)
    _check_grid_frame(df)
    builds = dask_client.run(worker_function_builds)
    assert 1 <= sum(builds.values()) <= 2  # once per worker process, not per point
    # A second sweep of an equal problem reuses what the workers built.
    df = sweep(ex.rc_circuit(), {"R": [3.0, 4.0, 5.0]}, final_voltage, 1.0,
               executor=dask_client, progress=False)
    assert df.loc[3.0, "final_voltage"] == pytest.approx(expected_final(3.0, 0.5), abs=1e-5)
    assert dask_client.run(worker_function_builds) == builds


def test_dask_retries_the_points_of_a_killed_worker(dask_client, tmp_path):
    df = sweep(ex.rc_circuit(), GRID, KillOnce(tmp_path / "killed"), 1.0,
               executor=dask_client, progress=False, retries=2)
    assert (tmp_path / "killed").exists()
    assert (df["status"] == "ok").all(), df
    assert len(df) == 4


def test_dask_survives_losing_every_worker_at_once(dask_client, tmp_path):
    # Every worker dies on its first point, also the ones holding the scattered problem.
    df = sweep(ex.rc_circuit(), GRID, KillEveryWorkerOnce(tmp_path / "killed"), 1.0,
               executor=dask_client, progress=False, retries=2)
    assert len(list(tmp_path.glob("killed.*"))) >= 2
    assert (df["status"] == "ok").all(), df
    for (R, C), v in df["metric"].items():
        assert v == pytest.approx(expected_final(R, C), abs=1e-5)
