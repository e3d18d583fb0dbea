"""Parameter sweeps: many simulations of one problem, in parallel, without recompiling.

The problem is shipped to each worker process once (pickled as one serialized CasADi
function, see :class:`~acausal.solvers.DAEProblem`) together with the metric and the
simulation settings, and kept in a per-process cache keyed by the problem's content hash:
each worker builds the CasADi functions once and reuses them (and the compiled library of
``codegen=True``, cached on disk) for all its points, also across sweeps.

Executors
---------
``None`` (default)
    a local process pool (``concurrent.futures.ProcessPoolExecutor``, ``n_workers``
    processes, forkserver start method where available). A worker that dies breaks the
    pool; the unfinished points are run again in a fresh pool, at most ``retries`` more
    times each.
``"serial"``
    in this process, in order (no pickling).
``dask.distributed.Client``
    ``client.submit(..., retries=retries)`` per point; the payload is scattered to every
    worker once. The scheduler reschedules the points of a worker that dies; points lost
    with the whole cluster (every worker holding the payload died) are submitted again
    with a fresh scatter, at most ``retries`` more times.
any ``concurrent.futures.Executor``
    each task carries the payload; workers still cache by content.

With ``codegen=True`` the C libraries are built (or found in the disk cache) in the calling
process before anything is shipped, so that the workers only load them; every point records
what its process built while running it (the counters of
:mod:`acausal.solvers.counters`), summed in ``df.attrs["builds"]``: a sweep whose workers
reused the compiled model shows ``"compile": 0`` and at most one ``"functions"`` and one
``"integrator"`` per worker process.

Failures are reported per point (``status == "error"`` and the message in ``error``), never
dropped. Ctrl-C returns the frame of the finished points, the others marked
``status == "interrupted"`` (and ``df.attrs["interrupted"] = True``).

Process pools and dask start Python processes that import the main module: in a script,
call ``sweep`` under ``if __name__ == "__main__":`` (the usual multiprocessing rule).
"""

from __future__ import annotations

import inspect
import itertools
import math
import multiprocessing as mp
import os
import pickle
import signal
import threading
import time as _time
import uuid
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import numpy as np

from acausal.cache import cache_dir
from acausal.errors import OptionError, optional_import
from acausal.problem import DAEProblem
from acausal.solvers.counters import BUILD_COUNTS
from acausal.solvers.problem_functions import get_functions
from acausal.solvers.result import Result
from acausal.solvers.simulation import simulate
from acausal.solvers.simulation.inputs import parse_inputs

__all__ = ["sweep"]

_PROBLEMS: dict[str, DAEProblem] = {}
_PAYLOADS: OrderedDict[str, tuple[Any, ...]] = OrderedDict()
_LOCK = threading.Lock()
_MAX_PAYLOADS = 8
#: Key of a point's own input series (``sweep(inputs=[...])``) in the task sent to a worker.
_CASE_INPUTS = "__acausal_inputs__"


# ---------------------------------------------------------------------- worker side
def _load(token: str, blob: bytes | None) -> tuple[Any, ...]:
    """The unpickled payload of sweep `token`, once per process."""
    with _LOCK:
        payload = _PAYLOADS.get(token)
        if payload is not None:
            _PAYLOADS.move_to_end(token)
            return payload
        if blob is None:
            raise RuntimeError(f"sweep payload {token} is not loaded in process {os.getpid()}")
        target, metric, metric_name, stop_time, kwargs = pickle.loads(blob)
        if isinstance(target, DAEProblem):
            # Keep one problem object per content hash, so its compiled functions survive.
            target = _PROBLEMS.setdefault(target.uid, target)
        payload = (target, metric, metric_name, stop_time, kwargs)
        _PAYLOADS[token] = payload
        while len(_PAYLOADS) > _MAX_PAYLOADS:
            _PAYLOADS.popitem(last=False)
        return payload


def _init_worker(token: str, blob: bytes, cache: str | None = None) -> None:
    # Ctrl-C is handled by the parent, which cancels and terminates the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if cache is not None:
        # The parent's cache directory, where _prebuild put the C libraries: the fork
        # server may have been started before the parent's $ACAUSAL_CACHE_DIR changed.
        os.environ["ACAUSAL_CACHE_DIR"] = cache
    _load(token, blob)


def _evaluate(target: Any, metric: Callable[[Result], Any], metric_name: str,
              stop_time: float, kwargs: dict[str, Any], point: dict[str, Any]
              ) -> dict[str, Any]:
    """Simulate one point and apply the metric; every exception becomes an error record
    (with ``builds``: what this process built for the point, see the module docstring)."""
    before = dict(BUILD_COUNTS)
    record = _evaluate_point(target, metric, metric_name, stop_time, kwargs, point)
    record["builds"] = {k: v - before.get(k, 0) for k, v in BUILD_COUNTS.items()
                        if v != before.get(k, 0)}
    return record


def _evaluate_point(target: Any, metric: Callable[[Result], Any], metric_name: str,
                    stop_time: float, kwargs: dict[str, Any], point: dict[str, Any]
                    ) -> dict[str, Any]:
    t0 = _time.perf_counter()
    if _CASE_INPUTS in point:  # this point's own input series
        point = dict(point)
        kwargs = {**kwargs, "inputs": point.pop(_CASE_INPUTS)}
    try:
        if isinstance(target, DAEProblem):
            kw = dict(kwargs)
            params = {**(kw.pop("params", None) or {}), **point}
            res = simulate(target, stop_time, params=params, **kw)
        else:
            out = target(**point)
            res = simulate(out, stop_time, **kwargs) if isinstance(out, DAEProblem) else out
        if isinstance(res, Result) and res.interrupted:
            return {"status": "interrupted", "error": "interrupted", "metrics": {},
                    "wall_time": _time.perf_counter() - t0}
        value = metric(res)
        metrics = dict(value) if isinstance(value, Mapping) else {metric_name: value}
        return {"status": "ok", "error": None, "metrics": metrics,
                "wall_time": _time.perf_counter() - t0}
    except Exception as exc:
        return {"status": "error", "error": f"{type(exc).__name__}: {exc}", "metrics": {},
                "wall_time": _time.perf_counter() - t0}


def _task(token: str, blob: bytes | None, point: dict[str, Any]) -> dict[str, Any]:
    target, metric, metric_name, stop_time, kwargs = _load(token, blob)
    return _evaluate(target, metric, metric_name, stop_time, kwargs, point)


# ---------------------------------------------------------------------- parent side
def _points(grid: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]]
            ) -> tuple[list[str], list[dict[str, Any]]]:
    if isinstance(grid, Mapping):
        keys = [str(k) for k in grid]
        values = [list(v) if not isinstance(v, (str, bytes)) and np.ndim(v) else [v]
                  for v in grid.values()]
        return keys, [dict(zip(keys, combo)) for combo in itertools.product(*values)]
    points = [dict(pt) for pt in grid]
    keys = list(points[0]) if points else []
    for pt in points:
        if set(pt) != set(keys):
            raise ValueError(f"every point of a sweep must set the same names; {sorted(pt)} "
                             f"differs from {sorted(keys)}")
    return keys, points


def _metric_name(metric: Callable[..., Any]) -> str:
    name = getattr(metric, "__name__", "metric")
    return "metric" if not name.isidentifier() else name


def _is_dask_client(executor: Any) -> bool:
    return type(executor).__module__.split(".")[0] == "distributed" and \
        hasattr(executor, "scatter")


def _mp_context() -> Any:
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        # Preload the solvers in the fork server: workers then start in milliseconds.
        ctx.set_forkserver_preload(["acausal.solvers"])
        return ctx
    return mp.get_context("spawn")


def _error(message: str) -> dict[str, Any]:
    return {"status": "error", "error": message, "metrics": {}, "wall_time": math.nan,
            "builds": {}}


def _prebuild(problem: DAEProblem, kwargs: Mapping[str, Any]) -> None:
    """With ``codegen=True``: the compiled functions the points' runs load, built here (or
    found in the disk cache), so that parallel workers find the libraries on disk instead of
    compiling the same code side by side. IDAS loads the DAE oracle and the residual
    functions of the algebraic variables; the other solvers the ODE form."""
    if not kwargs.get("codegen"):
        return
    fns = get_functions(problem, codegen=True, rootfinder=kwargs.get("rootfinder", "newton"),
                        rootfinder_options=dict(kwargs.get("rootfinder_options") or {}))
    if problem.events is not None:
        return  # hybrid runs evaluate their own (uncompiled) forms
    if str(kwargs.get("solver", "idas")).lower() == "idas":
        _ = fns.idas_oracle
    else:
        _ = fns.rhs
    if fns.nz:
        _ = fns.alg_of_z, fns.alg_jac_z


def _run_pool(token: str, blob: bytes, points: list[dict[str, Any]], n_workers: int,
              retries: int, records: list[dict[str, Any] | None], bar: Any) -> bool:
    """Local process pool with restarts after a worker death. Returns True if interrupted."""
    pending = list(range(len(points)))
    attempts = [0] * len(points)
    ctx = _mp_context()
    while pending:
        pool = ProcessPoolExecutor(max_workers=max(1, min(n_workers, len(pending))),
                                   mp_context=ctx, initializer=_init_worker,
                                   initargs=(token, blob, str(cache_dir())))
        futures = {pool.submit(_task, token, None, points[i]): i for i in pending}
        pending = []
        try:
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    records[i] = fut.result()
                except BrokenProcessPool:
                    attempts[i] += 1
                    if attempts[i] <= retries:
                        pending.append(i)
                        continue
                    records[i] = _error(f"worker process died {attempts[i]} time(s) "
                                        "(BrokenProcessPool)")
                except Exception as exc:  # pickling problems and the like
                    records[i] = _error(f"{type(exc).__name__}: {exc}")
                bar.update(1)
        except KeyboardInterrupt:
            _terminate(pool)
            return True
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        pending.sort()
    return False


def _terminate(pool: ProcessPoolExecutor, timeout: float = 10.0) -> None:
    """Stop the pool's workers now (Ctrl-C) and wait for them, so that none outlives the
    sweep that returns."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for proc in processes:
        try:
            proc.terminate()
        except Exception:  # pragma: no cover - already gone
            pass
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        proc.join(timeout)


def _run_executor(executor: Executor, token: str, blob: bytes, points: list[dict[str, Any]],
                  records: list[dict[str, Any] | None], bar: Any) -> bool:
    futures: dict[Future[Any], int] = {executor.submit(_task, token, blob, pt): i
                                       for i, pt in enumerate(points)}
    try:
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                records[i] = fut.result()
            except Exception as exc:
                records[i] = _error(f"{type(exc).__name__}: {exc}")
            bar.update(1)
    except KeyboardInterrupt:
        for fut in futures:
            fut.cancel()
        return True
    return False


def _run_dask(client: Any, token: str, blob: bytes, points: list[dict[str, Any]],
              retries: int, records: list[dict[str, Any] | None], bar: Any) -> bool:
    """Points as dask tasks. Returns True if interrupted.

    The task function never raises (every model or metric error becomes a record), so a
    task that errs on the cluster met the infrastructure: a killed worker (rescheduled by
    the scheduler, and retried ``retries`` times by ``submit``), or the loss of the scattered
    payload when every worker holding it died at once. Such points are submitted again
    with a fresh scatter, for at most ``retries`` further rounds.
    """
    from distributed import as_completed as dask_as_completed

    pending = list(range(len(points)))
    for attempt in range(retries + 1):
        blob_future = client.scatter(blob, broadcast=True, hash=False)
        futures = [client.submit(_task, token, blob_future, points[i], retries=retries,
                                 pure=False, key=f"acausal-sweep-{token[:12]}-{attempt}-{i}")
                   for i in pending]
        index = {fut.key: i for fut, i in zip(futures, pending)}
        lost: list[int] = []
        try:
            for fut in dask_as_completed(futures):
                i = index[fut.key]
                try:
                    records[i] = fut.result()
                except Exception as exc:  # killed workers, lost data, cancellation
                    if attempt < retries:
                        lost.append(i)
                        continue
                    records[i] = _error(f"{type(exc).__name__} on the cluster after "
                                        f"{attempt + 1} attempt(s): {exc}")
                bar.update(1)
        except KeyboardInterrupt:
            client.cancel([f for f in futures if not f.done()])
            return True
        finally:
            del blob_future
        if not lost:
            break
        pending = sorted(lost)
    return False


def _case_inputs(target: Any, points: list[dict[str, Any]], kwargs: dict[str, Any]
                 ) -> list[dict[str, Any]]:
    """The tasks of the points: a list of ``inputs`` (one per point) is taken out of
    `kwargs` (in place) and put into each point under :data:`_CASE_INPUTS`. With a
    problem, the inputs are checked here, before anything is shipped."""
    inputs = kwargs.get("inputs")
    per_case = isinstance(inputs, (list, tuple))
    if per_case:
        if len(inputs) != len(points):
            raise OptionError(f"sweep: inputs= is a list of {len(inputs)} input sets, but "
                              f"there are {len(points)} points (give one per point, or one "
                              "dict for all)")
        del kwargs["inputs"]
    if isinstance(target, DAEProblem) and inputs is not None:
        interpolation = kwargs.get("input_interpolation", "linear")
        for i, inp in enumerate(inputs if per_case else [inputs]):
            params = {**(kwargs.get("params") or {}), **points[i]} if per_case else None
            parse_inputs(target, inp, interpolation, params)
    if not per_case:
        return points
    return [{**pt, _CASE_INPUTS: inp} for pt, inp in zip(points, inputs)]


def sweep(problem_or_callable: DAEProblem | Callable[..., Any],
          grid: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]],
          metric: Callable[[Result], float | Mapping[str, Any]], stop_time: float, *,
          executor: Any = None, progress: bool = True, retries: int = 1, n_workers: int = 2,
          **simulate_kwargs: Any) -> Any:
    """Simulate many parameter points and tabulate a metric of each result.

    Parameters
    ----------
    problem_or_callable : DAEProblem or callable
        A problem (each point overrides its parameters), or a function called with the
        point as keyword arguments that returns a DAEProblem (simulated with the
        settings) or a Result. It must be picklable with cloudpickle for parallel
        executors.
    grid : dict of str to sequence, or list of dict
        A dict gives the cartesian product of its value lists (in key order); a list gives
        the points themselves (all with the same names).
    metric : callable
        ``metric(result) -> float`` (column named after the function, ``metric`` for a
        lambda) or ``-> dict`` (one column per key).
    stop_time : float
        Stop time of every simulation.
    executor : None, "serial", dask.distributed.Client or concurrent.futures.Executor
        Where to run (see the module docstring). Default: a local pool of `n_workers`
        processes.
    progress : bool
        Show a tqdm progress bar over points.
    retries : int
        How often a point is run again after its worker died (errors of the model or the
        metric are not retried: they are reported).
    n_workers : int
        Size of the default process pool.
    **simulate_kwargs
        Passed to :func:`~acausal.solvers.simulate` (default ``chunk_wall_time=None``:
        every point is one integrator call, so results do not depend on timing). A
        ``params`` dict sets parameters common to all points; the point overrides it.
        ``inputs`` (input time series, see :func:`~acausal.solvers.simulate`) is either
        one dict (or DataFrame) for every point, or a list with one per point, in point
        order.

    Returns
    -------
    pandas.DataFrame
        Indexed by the swept names (a MultiIndex for several), in point order; columns:
        the metric values, ``error`` (message or None), ``wall_time`` (s), ``status``
        (``"ok"``, ``"error"``, ``"interrupted"``). ``df.attrs["interrupted"]`` tells
        whether Ctrl-C stopped the sweep; ``df.attrs["builds"]`` sums what the processes
        built while running the points (:data:`~acausal.solvers.counters.BUILD_COUNTS`
        kinds: ``"compile"`` for C compilations, ``"functions"``, ``"integrator"``, ...).

    Raises
    ------
    ParameterError
        A point names a parameter the problem does not have, or gives values that change
        the structure the problem was compiled with (both checked before anything runs).
    TypeError
        Unknown keyword arguments (checked before anything runs).
    OptionError
        Invalid ``inputs`` (see :func:`~acausal.solvers.simulate`), or a list of them
        whose length is not the number of points (checked before anything runs).

    Examples
    --------
    >>> df = sweep(problem, {"R": [1, 2], "C": [0.1, 0.2]},
    ...            lambda r: r.final("C.v"), stop_time=5.0)  # doctest: +SKIP
    """
    pd = optional_import("pandas", "sweeps", "sweep()")
    from tqdm import tqdm

    keys, points = _points(grid)
    allowed = set(inspect.signature(simulate).parameters) - {"problem", "stop_time"}
    unknown = sorted(set(simulate_kwargs) - allowed)
    if unknown:
        raise TypeError(f"sweep() got unexpected keyword argument(s) {unknown}: neither its "
                        "own nor simulate()'s")
    if isinstance(problem_or_callable, DAEProblem):
        base = dict(simulate_kwargs.get("params") or {})
        for pt in points:  # fail early, before any work is shipped
            problem_or_callable.check_structure(
                problem_or_callable.parameter_vector({**base, **pt}), "sweep")
    elif not callable(problem_or_callable):
        raise TypeError("sweep needs a DAEProblem or a callable returning one")
    kwargs = {"chunk_wall_time": None, **simulate_kwargs}
    tasks = _case_inputs(problem_or_callable, points, kwargs)
    name = _metric_name(metric)
    records: list[dict[str, Any] | None] = [None] * len(points)
    interrupted = False
    bar = tqdm(total=len(points), desc="sweep", disable=not progress)
    try:
        if executor == "serial" or not points:
            for i, pt in enumerate(tasks):
                try:
                    records[i] = _evaluate(problem_or_callable, metric, name, stop_time, kwargs,
                                           pt)
                except KeyboardInterrupt:
                    interrupted = True
                    break
                bar.update(1)
                if records[i]["status"] == "interrupted":
                    interrupted = True
                    break
        else:
            import cloudpickle

            token = uuid.uuid4().hex
            if isinstance(problem_or_callable, DAEProblem):
                _ = problem_or_callable.uid  # computed once here, shipped with the problem
                _prebuild(problem_or_callable, kwargs)
            blob = cloudpickle.dumps((problem_or_callable, metric, name, float(stop_time),
                                      kwargs))
            if executor is None or executor == "processes":
                interrupted = _run_pool(token, blob, tasks, n_workers, retries, records, bar)
            elif _is_dask_client(executor):
                interrupted = _run_dask(executor, token, blob, tasks, retries, records, bar)
            elif isinstance(executor, Executor):
                interrupted = _run_executor(executor, token, blob, tasks, records, bar)
            else:
                raise TypeError(f"unsupported executor {executor!r}: use None, 'serial', a "
                                "dask.distributed.Client or a concurrent.futures.Executor")
    finally:
        bar.close()

    final = [rec if rec is not None else {"status": "interrupted", "error": "interrupted",
                                          "metrics": {}, "wall_time": math.nan, "builds": {}}
             for rec in records]
    metric_cols: list[str] = []
    for rec in final:
        for col in rec["metrics"]:
            if col not in metric_cols:
                metric_cols.append(col)
    data: dict[str, list[Any]] = {c: [rec["metrics"].get(c, np.nan) for rec in final]
                                  for c in metric_cols}
    data["error"] = [rec["error"] for rec in final]
    data["wall_time"] = [rec["wall_time"] for rec in final]
    data["status"] = [rec["status"] for rec in final]
    if len(keys) > 1:
        index = pd.MultiIndex.from_tuples([tuple(pt[k] for k in keys) for pt in points],
                                          names=keys)
    else:
        index = pd.Index([pt[keys[0]] for pt in points] if keys else [],
                         name=keys[0] if keys else None)
    df = pd.DataFrame(data, index=index)
    df.attrs["interrupted"] = bool(interrupted)
    builds: dict[str, int] = {}
    for rec in final:
        for kind, count in rec.get("builds", {}).items():
            builds[kind] = builds.get(kind, 0) + count
    df.attrs["builds"] = builds
    return df
