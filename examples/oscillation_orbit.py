"""The two-valve oscillation test case's limit cycle computed directly as a periodic orbit.

A transient simulation of ``OscillationTestCase`` (``examples/oscillation_test_case.py``)
to ``--transient`` seconds (default 40), continued to the quietest point of the following
period (the smallest rate of change of the states: pistons stuck, the pipes' pressure
waves decayed), ends on or near the stick-slip cycle. From its last point
:func:`acausal.analysis.periodic_orbit` finds the periodic orbit by shooting (Newton on the
start state and the period, the phase fixed by the hyperplane normal to the vector field
at the start). The period guess and the reference are the period of a 60-s simulation
measured from the upward zero crossings of valve1's mean-removed outlet pressure over its
last 30 s.

Run::

    python examples/oscillation_orbit.py [--cells N] [--transient T] [--rtol R] [--out DIR]

It prints the simulated and the orbit's period, their difference, the leading Floquet
multipliers and whether the cycle is stable, and writes ``orbit.png`` (valve1's outlet
pressure and piston position over one period, the orbit over the simulation's last
period) and ``orbit.json`` into ``--out`` (default ``out/oscillation_orbit``).

Cost: the exact monodromy matrix needs forward sensitivities in all ``n_x`` directions (80
states with ``--cells 5``), each ten to forty times the cost of the integration itself
(half an hour per matrix over one period on a shared core), so the script uses central
differences of plain integrations by default (``--jacobian exact`` for the sensitivities)
and ``reuse_jacobian=True`` (chord steps while they converge, one more monodromy matrix at
the solution). Status: Newton does not converge on this case yet (it reduces the residual
from 0.134 to 0.049 nominal units, then finds no descent step); the measurements are in
``docs/analysis.md``, "Periodic orbits". The script exits with status 1 and the error's
last residual when no orbit is found.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from oscillation_test_case import OscillationTestCase  # noqa: I001  (this folder)

import acausal
from acausal.analysis import periodic_orbit
from acausal.errors import OrbitError


def upward_crossing_period(t: np.ndarray, y: np.ndarray, since: float) -> tuple[float, list]:
    """Mean period between upward crossings of the mean of `y` after time `since`
    (linear interpolation between output points), and the periods themselves."""
    sel = t >= since
    t, d = t[sel], y[sel] - np.mean(y[sel])
    i = np.nonzero((d[:-1] < 0.0) & (d[1:] >= 0.0))[0]
    tc = t[i] - d[i] * (t[i + 1] - t[i]) / (d[i + 1] - d[i])
    periods = list(np.diff(tc))
    return (float(np.mean(periods)) if periods else float("nan")), periods


def quiet_start(model, ref, transient: float, period: float, sim_opts: dict):
    """A simulation that ends at the quietest point of the period after `transient` in the
    result `ref` (the smallest largest rate of change of the states in nominal units: the
    pistons stuck, the pipes' pressure waves decayed). There the distance to the orbit is
    not inflated by a phase error, as it is in the middle of a slip with its pressure
    waves (a residual of 0.87 nominal units at 40 s against 0.07 in a quiet phase)."""
    nominal = model.problem.x_nominal
    sel = np.nonzero((ref.time >= transient) & (ref.time <= transient + period))[0]
    rate = np.max(np.abs(np.diff(ref.x[sel[0]:sel[-1] + 2], axis=0)) / nominal, axis=1)
    t_start = float(ref.time[sel[0] + int(np.argmin(rate[:len(sel)]))])
    return model.simulate(t_start, **sim_opts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, default=5, help="cells per pipe (5)")
    ap.add_argument("--transient", type=float, default=40.0, help="transient [s] (40)")
    ap.add_argument("--rtol", type=float, default=1e-7, help="orbit's rtol = atol (1e-7)")
    ap.add_argument("--jacobian", default="central_differences",
                    help="central_differences (default) or exact")
    ap.add_argument("--fd-step", type=float, default=1e-3,
                    help="relative step of the central differences (1e-3)")
    ap.add_argument("--tol", type=float, default=1e-4,
                    help="accepted residual in nominal units (1e-4)")
    ap.add_argument("--method", default="shooting", help="shooting or multiple_shooting")
    ap.add_argument("--segments", type=int, default=None, help="segments of multiple shooting")
    ap.add_argument("--out", default="out/oscillation_orbit")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    model = acausal.compile(OscillationTestCase, {"n_cells": args.cells})
    print(f"{args.cells} cells per pipe: {model.problem.n_x} states, "
          f"{model.problem.n_z} algebraic variables")
    sim_opts = {"rtol": 1e-5, "atol": 1e-6, "output_interval": 0.01, "chunk_wall_time": None}
    t0 = time.perf_counter()
    ref = model.simulate(60.0, **sim_opts)
    T_sim, periods = upward_crossing_period(ref.time, ref["valve1.port_b.p"], 30.0)
    print(f"60-s simulation ({time.perf_counter() - t0:.1f} s): period {T_sim:.4f} s from "
          f"{len(periods)} upward crossings after 30 s {[round(p, 3) for p in periods]}")
    start = quiet_start(model, ref, args.transient, T_sim, sim_opts)
    t_start = float(start.time[-1])
    print(f"start: the simulated state at {t_start:.2f} s (quietest point after "
          f"{args.transient:g} s)")

    t0 = time.perf_counter()
    try:
        po = periodic_orbit(model, T_sim, start, rtol=args.rtol, atol=args.rtol, tol=args.tol,
                            method=args.method, n_segments=args.segments, reuse_jacobian=True,
                            jacobian=args.jacobian, fd_step=args.fd_step,
                            progress=True)
    except OrbitError as err:
        print(f"\nno orbit: {err}\n(last residual {err.residual:.3g} in nominal units after "
              f"{err.iterations} iterations, {time.perf_counter() - t0:.0f} s)")
        return 1
    wall = time.perf_counter() - t0
    mu = po.floquet_multipliers
    print(f"\n{po}\nwall time {wall:.0f} s, {po.stats}")
    print(f"period {po.period:.4f} s against the simulation's {T_sim:.4f} s "
          f"({100 * (po.period / T_sim - 1):+.2f} %)")
    print("leading Floquet multipliers: " + ", ".join(
        f"{m.real:.4g}{m.imag:+.3g}j (|{abs(m):.4g}|)" for m in mu[:6]))
    print(f"trivial multiplier {po.trivial_multiplier:.6g}; "
          f"{'stable' if po.stable else 'unstable'}")

    p_orbit = po["valve1.port_b.p"]
    last = ref.time >= ref.time[-1] - po.period
    meta = {"cells": args.cells, "n_x": model.problem.n_x, "transient": args.transient,
            "simulated_period": T_sim, "simulated_periods": periods,
            "orbit_period": po.period, "relative_difference": po.period / T_sim - 1,
            "multipliers_abs": [float(abs(m)) for m in mu[:10]],
            "multipliers": [[float(m.real), float(m.imag)] for m in mu[:10]],
            "trivial_multiplier": [po.trivial_multiplier.real, po.trivial_multiplier.imag],
            "stable": po.stable, "iterations": po.iterations, "residual": po.residual,
            "history": po.history, "wall_time": wall, "stats": po.stats,
            "orbit_p1_range": [float(p_orbit.min()), float(p_orbit.max())],
            "sim_p1_range_last_period": [float(ref["valve1.port_b.p"][last].min()),
                                         float(ref["valve1.port_b.p"][last].max())]}
    (out / "orbit.json").write_text(json.dumps(meta, indent=1))
    try:
        from _plotting import pyplot

        plt = pyplot()
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        ts = ref.time[last] - ref.time[last][0]
        a1.plot(ts, ref["valve1.port_b.p"][last] / 1e5, lw=2.5, alpha=0.5,
                label="simulation, last period")
        a1.plot(po.time, p_orbit / 1e5, "k--", lw=1, label="periodic orbit")
        a2.plot(ts, 1e3 * ref["valve1.actuator.piston.s"][last], lw=2.5, alpha=0.5)
        a2.plot(po.time, 1e3 * po["valve1.actuator.piston.s"], "k--", lw=1)
        a1.set(ylabel="valve1 outlet [bar]", title=f"Limit cycle, period {po.period:.3f} s")
        a2.set(xlabel="time in the period [s] (phases not aligned)",
               ylabel="valve1 piston s [mm]")
        a1.legend(fontsize=8)
        fig.savefig(out / "orbit.png", dpi=110, bbox_inches="tight")
        plt.close(fig)
    except ImportError:
        pass
    print(f"wrote {out / 'orbit.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
