"""Overhead of ``simulate(DAEProblem)`` against a hand-written CasADi integrator.

The model is a chain of N masses between springs and dampers, the first mass driven by a
sinusoidal force, written once directly as a CasADi integrator and once as a
:class:`~acausal.solvers.DAEProblem`. Both integrate the same time grid with the same
tolerances; the hand-written integrator is built once and called repeatedly, and
``simulate`` is called repeatedly with changing parameters (so its caches are what is
measured, not its first build). Also printed: what the first call costs (building the
functions and integrators) and that changing parameters or the stop time builds nothing.

Run: ``.venv/bin/python benchmarks/simulate_overhead.py [--masses 50] [--repeat 30]``.
Targets: ratio <= 1.3 with SX functions, <= 1.1 with ``codegen=True``. The hand-written
integrator is called without converting its output to numpy; ``simulate`` returns a full
:class:`~acausal.solvers.Result` (states as numpy arrays, outputs readable by name).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).absolute().parents[1]))

from acausal.solvers import simulate  # noqa: E402
from acausal.solvers.counters import BUILD_COUNTS  # noqa: E402
from acausal.solvers.reference_problems import spring_chain  # noqa: E402


def interleaved_times(fns: list, repeat: int) -> list[tuple[float, float]]:
    """(median, best) wall time of each function, calls interleaved so that load on the
    machine affects all alike; the best of N is the least disturbed by that load."""
    for fn in fns:
        fn()
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, ts in zip(fns, times):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
    return [(statistics.median(ts), min(ts)) for ts in times]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--masses", type=int, default=50)
    ap.add_argument("--stop", type=float, default=50.0)
    ap.add_argument("--points", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=30)
    args = ap.parse_args()
    n, stop, n_points = args.masses, args.stop, args.points
    rtol, atol = 1e-6, 1e-8
    grid = np.linspace(0.0, stop, n_points)
    P, sym = spring_chain(n)
    x0 = P.x_start
    params = [np.array([1.0, 0.1, 1.0, 1.0]), np.array([1.2, 0.1, 1.0, 1.0])]

    print(f"mass-spring chain: {n} masses, {2 * n} states, t = 0..{stop:g}, {n_points} "
          f"output points, rtol={rtol:g}, atol={atol:g}, median of {args.repeat} runs\n")
    print(f"{'solver':8s} {'functions':9s} {'hand-written [ms]':>18s} {'simulate [ms]':>14s} "
          f"{'ratio':>6s} {'best-of-N ratio':>16s} {'first call [ms]':>16s}")
    for solver in ("cvodes", "idas"):
        F = ca.integrator("hand", solver, dict(sym), 0.0, list(grid[1:]),
                          {"abstol": atol, "reltol": rtol})
        for codegen in (False, True):
            t0 = time.perf_counter()
            simulate(P, stop, solver, rtol=rtol, atol=atol, n_points=n_points,
                     codegen=codegen)
            t_first = time.perf_counter() - t0
            # One counter each: both sides see the same sequence of parameter values.
            count_hand, count_ours = iter(range(10**9)), iter(range(10**9))

            def hand(F=F, count=count_hand) -> None:  # noqa: ANN001 - bound loop variables
                F(x0=x0, p=params[next(count) % 2])

            def ours(solver=solver, codegen=codegen, count=count_ours) -> None:  # noqa: ANN001
                k = next(count) % 2
                simulate(P, stop, solver, rtol=rtol, atol=atol, n_points=n_points,
                         codegen=codegen, params={"k": float(params[k][0])})

            (t_hand, b_hand), (t_ours, b_ours) = interleaved_times([hand, ours], args.repeat)
            label = "C code" if codegen else "SX"
            print(f"{solver:8s} {label:9s} {1e3 * t_hand:18.2f} {1e3 * t_ours:14.2f} "
                  f"{t_ours / t_hand:6.2f} {b_ours / b_hand:16.2f} {1e3 * t_first:16.1f}")

    before = dict(BUILD_COUNTS)
    simulate(P, stop, "cvodes", params={"k": 3.0, "d": 0.2})
    simulate(P, 2 * stop, "cvodes", params={"k": 3.0})
    simulate(P, stop, "cvodes", start_time=1.0, output_interval=0.05)
    after = dict(BUILD_COUNTS)
    new = {k: after.get(k, 0) - before.get(k, 0) for k in after if after.get(k, 0) !=
           before.get(k, 0)}
    print(f"\nbuilds caused by new params, a doubled stop time and another output interval: "
          f"{new or 'none'}")


if __name__ == "__main__":
    main()
