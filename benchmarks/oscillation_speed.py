"""Simulation speed of the two-valve oscillation case against hand-written CasADi IDAS.

The model is :class:`OscillationTestCase` of ``examples/oscillation_test_case.py`` (10 cells
per pipe: 140 states, 28 algebraic variables), simulated as ``make demo`` does: IDAS, rtol
1e-5, atol 1e-6, output every 10 ms, one integrator call (``chunk_wall_time=None``), the
default run-time bounds check. In the same run, interleaved, it is integrated by hand:

``hand SX``
    ``ca.integrator("idas", {"x": ..., "z": ..., "ode": ..., "alg": ...})`` built from the
    problem's SX expressions ``P.ode`` and ``P.alg`` with the states divided by their nominal
    values (what acausal integrates, so that the error test is the same), CasADi's default
    options plus the tolerances, ``suppress_algebraic`` and the output grid, one call;
``hand C``
    the same integration over the compiled C library of the problem's DAE oracle (the
    function ``simulate(codegen=True)`` loads), again with CasADi's default options: what
    is left of ``simulate`` beyond it is acausal's own cost.

Also timed: ``simulate`` with C code and its default ``chunk_wall_time=1.0`` (several
integrator calls, each a restart of IDAS). Printed: CPU and wall seconds (median of
``--repeat``; the machine is shared, so CPU time is the steadier figure), the ratios
``simulate / hand``, SUNDIALS's counters, where the time of ``simulate`` goes (the
integrator call, polishing z at the output points, the bounds check, Python per output
point), and the paper's metric of the result (valve1 period
8.978 s, outlet mean 2.02 bar from ``make demo``).

Run: ``.venv/bin/python benchmarks/oscillation_speed.py [--stop 60] [--repeat 3]``.
Targets (issue 16): 60 s simulated under 3 s wall with C code and under 6 s with SX
functions; ``simulate`` with C code at most 1.1 times the hand-written integration.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).absolute().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "examples"))

import acausal  # noqa: E402
from acausal.solvers import simulate  # noqa: E402
from acausal.solvers.bounds import check_result  # noqa: E402
from acausal.solvers.counters import BUILD_COUNTS  # noqa: E402
from acausal.solvers.initialization import initialize  # noqa: E402
from acausal.solvers.problem_functions import get_functions  # noqa: E402

RTOL, ATOL, DT = 1e-5, 1e-6, 0.01


def timed(fn, *args: object) -> tuple[float, float]:  # noqa: ANN001 - any callable
    """(CPU, wall) seconds of one call ``fn(*args)``."""
    c0, w0 = time.process_time(), time.perf_counter()
    fn(*args)
    return time.process_time() - c0, time.perf_counter() - w0


def hand_integrators(P, stop: float, linear_solver: str) -> dict[str, tuple]:  # noqa: ANN001
    """The hand-written integrations of DAEProblem `P`: name -> (integrator, x0, z0, p), one
    call each, with IDAS's `linear_solver` (the one ``simulate`` uses)."""
    p = P.parameter_vector(None)
    x0, z0 = initialize(P, p, 0.0)[:2]
    scale = np.asarray(P.x_nominal, float)
    n = int(round(stop / DT))
    opts = {"abstol": ATOL, "reltol": RTOL, "suppress_algebraic": True,
            "show_eval_warnings": False, "linear_solver": linear_solver}
    xs = ca.SX.sym("xs", P.n_x)
    ode, alg = ca.substitute([P.ode, P.alg], [P.x], [scale * xs])
    dae = {"t": P.t, "x": xs, "z": P.z, "p": P.p, "ode": ode / scale, "alg": alg}
    sx = ca.integrator("hand_sx", "idas", dae, 0.0, [DT * k for k in range(1, n + 1)],
                       {**opts, "first_time": DT})
    # The compiled oracle works in the time of output intervals (t = t0 + DT * tau) and
    # takes [p; t0; DT; scale] as its parameters (see acausal.solvers.problem_functions).
    oracle = get_functions(P, codegen=True).idas_oracle
    c = ca.integrator("hand_c", "idas", oracle, 0.0, [float(k) for k in range(1, n + 1)],
                      {**opts, "first_time": 1.0})
    pc = np.concatenate([p, [0.0, DT], scale])
    return {"hand SX": (sx, x0 / scale, z0, p), "hand C": (c, x0 / scale, z0, pc)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cells", type=int, default=10)
    ap.add_argument("--linear-solver", default="csparse", choices=("csparse", "qr", "auto"),
                    help="IDAS's linear solver, for simulate and the hand-written runs "
                    "(auto: the problem's choice, solver_options={'linear_solver': 'auto'})")
    args = ap.parse_args()
    from oscillation_test_case import OscillationTestCase, analyse

    t0 = time.perf_counter()
    model = acausal.compile(OscillationTestCase, {"n_cells": args.cells})
    P = model.problem
    print(f"OscillationTestCase, {args.cells} cells: {P.n_x} states, {P.n_z} algebraic "
          f"variables, compiled in {time.perf_counter() - t0:.1f} s; {args.stop:g} s "
          f"simulated, output every {DT:g} s, rtol {RTOL:g}, atol {ATOL:g}")
    kw = {"solver": "idas", "rtol": RTOL, "atol": ATOL, "output_interval": DT,
          "chunk_wall_time": None, "solver_options": {"linear_solver": args.linear_solver}}
    linear_solver = (get_functions(P).idas_linear_solver if args.linear_solver == "auto"
                     else args.linear_solver)
    print(f"IDAS linear solver: {linear_solver}")
    for codegen in (False, True):  # first builds (and the C library) outside the timing
        t0 = time.perf_counter()
        res = simulate(P, 0.1, codegen=codegen, **kw)
        print(f"first call, codegen={codegen}: {time.perf_counter() - t0:.1f} s"
              + (f" ({res.stats['c_code']})" if codegen else ""))
    hands = hand_integrators(P, args.stop, linear_solver)
    results: dict[str, object] = {}

    def ours(codegen: bool, chunked: bool = False):  # noqa: ANN202
        def run() -> None:
            if chunked:  # simulate's default: integrator calls of about 1 s of wall time
                results["chunked"] = simulate(P, args.stop, codegen=codegen,
                                              **{**kw, "chunk_wall_time": 1.0})
            else:
                results[codegen] = simulate(P, args.stop, codegen=codegen, **kw)
        return run

    def hand(name: str):  # noqa: ANN202
        F, x0, z0, p = hands[name]

        def run() -> None:
            results[name] = F(x0=x0, z0=z0, p=p)
        return run

    cases = {"simulate SX": ours(False), "hand SX": hand("hand SX"),
             "simulate C": ours(True), "hand C": hand("hand C"),
             "simulate C, 1-s chunks": ours(True, chunked=True)}
    builds0 = dict(BUILD_COUNTS)
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in cases}
    for _ in range(args.repeat):
        for name, fn in cases.items():
            times[name].append(timed(fn))
    built = {k: BUILD_COUNTS[k] - builds0.get(k, 0) for k in BUILD_COUNTS
             if BUILD_COUNTS[k] != builds0.get(k, 0)}
    med = {k: (statistics.median(c for c, _ in v), statistics.median(w for _, w in v))
           for k, v in times.items()}
    print(f"\nmedian of {args.repeat} interleaved runs   CPU [s]  wall [s]")
    for name, (c, w) in med.items():
        print(f"  {name:26s} {c:8.2f} {w:9.2f}")
    for label, a, b in (("C code", "simulate C", "hand C"), ("SX", "simulate SX", "hand SX"),
                        ("C code vs hand SX", "simulate C", "hand SX")):
        print(f"ratio simulate/hand, {label:18s}: CPU {med[a][0] / med[b][0]:.2f}, "
              f"wall {med[a][1] / med[b][1]:.2f}")
    print(f"builds during the timed runs: {built or 'none'}")

    ch = results["chunked"].stats
    print(f"simulate C in chunks of about 1 s (the default chunk_wall_time): "
          f"{ch['n_chunks']} integrator calls, {ch['steps']} steps")
    n_out = int(round(args.stop / DT))
    for codegen, hand_name in ((False, "hand SX"), (True, "hand C")):
        res = results[codegen]
        st = res.stats
        F = hands[hand_name][0]
        hs = F.stats()
        fns = get_functions(P, codegen=codegen)
        p = P.parameter_vector(None)
        raw = np.asarray(res._z)
        c_polish, _ = timed(fns.polish_z, res.time, res._x, p, raw)
        c_bounds, _ = timed(check_result, res, "error", RTOL, ATOL, "idas")
        other = med[f"simulate {'C' if codegen else 'SX'}"][0] - med[hand_name][0]
        print(f"\n{'C code' if codegen else 'SX functions'}: simulate {st['steps']} steps, "
              f"{st['rhs_evaluations']} residual evaluations, {st['jacobian_evaluations']} "
              f"Jacobian evaluations (linear-solver setups), {st['error_test_failures']} "
              f"error-test failures; hand {hs['nsteps']} steps, {hs['nfevals']} residuals, "
              f"{hs['nlinsetups']} Jacobians")
        print(f"  simulate: integrator call {st['integration_time']:.2f} s wall, "
              f"polishing z at {n_out} output points {c_polish:.2f} s CPU "
              f"({1e6 * c_polish / n_out:.0f} us each), bounds check {c_bounds:.2f} s CPU; "
              f"beyond the hand-written call: {other:+.2f} s CPU "
              f"({1e6 * other / n_out:+.0f} us per output point)")
        rep = analyse(res, 30.0, 30.0)["valve1"]["outlet"]
        print(f"  valve1 period {rep['period']:.3f} s (make demo: 8.978), outlet mean "
              f"{rep['mean'] / 1e5:.3f} bar (2.02)")


if __name__ == "__main__":
    main()
