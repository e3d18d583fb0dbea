"""Solver and tolerance sensitivity of the two-valve test case (the paper's Figure 11).

For IDAS, CVODES and scipy's BDF, LSODA and Radau the relative tolerance is swept from
coarse to fine (atol = rtol·1e-2, per unit of each state's nominal value; ``NAME-atolX``
fixes atol = X); the amplitude (peak-to-peak) and frequency of valve1's outlet pressure
at the end of the run are plotted against the tolerance, and each solver's *required
tolerance* is reported: the largest tolerance from which on (down to the finest) amplitude and
frequency match the finest IDAS run within 1 %, with the wall time of that run. The explicit
RK45 and DOP853 are tried with a ``max_wall_time`` guard: they fail on this stiff model
(pipe acoustics, LuGre bristles with σ0 = 2.5e6 N/m), the error message says how.

Run::

    python examples/solver_sensitivity.py [--quick] [--out DIR] [--scheduler tcp://...]

Writes ``solver_sensitivity.csv``, ``amplitude_vs_tol.png`` and ``frequency_vs_tol.png``
into ``--out`` (default ``out/solver_sensitivity``). ``--quick``: 5 cells, 10 s (amplitude
over the last 5 s, the first slips; too short for a frequency), IDAS and CVODES at rtol
1e-4 and 1e-5, RK45 with a 10 s guard (CVODES costs ~3 s of wall time per
simulated second here, ~10x IDAS, so the quick form cannot afford more).

Finding (CVODES): with one absolute tolerance for all states (atol = rtol·1e-2 ≥ 1e-8)
CVODES's error test did not control the small states (bristle deflection ~1e-5 m, piston
position and velocity) and the trajectory left for another, larger cycle (atol ≈ 1e-10 was
needed). With the absolute tolerance scaled by the states' nominal values (``simulate``'s
``atol``) it gives the IDAS cycle at atol = rtol·1e-2.

Result (10 cells, ``--stop-time 25``, the paper's metric): required tolerance IDAS 1e-5
(4.4 s), CVODES 1e-5 (106 s), LSODA 1e-5 (99 s), BDF 1e-4 (49 s), Radau 1e-3 (52 s); RK45
runs out of its 60-s guard at t = 6.2 s, DOP853's step size collapses at t = 4.9 s.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import _paper_common as pc  # noqa: I001  (puts this folder on sys.path)

pc.by_value(sys.modules[__name__])

SOLVERS = ["idas", "cvodes", "BDF", "LSODA", "Radau"]
RTOLS = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7]
EXPLICIT = ["RK45", "DOP853"]
SOLVERS_QUICK = ["idas", "cvodes"]
RTOLS_QUICK = [1e-4, 1e-5]
EXPLICIT_QUICK = ["RK45"]
MATCH = 0.01


def metric_for(stop: float) -> pc.CycleMetric:
    """The cycle metric for a run of ``stop`` seconds: at 25 s the paper's (amplitude over
    the last 10 s, period over the last 20 s, as ``oscillation_test_case.py`` reports it);
    from 45 s the sweeps' (last 30 s, periods after 15 s); shorter runs: the second half."""
    if stop >= 45.0:
        return pc.CycleMetric(window=30.0, settle=15.0)
    if stop >= 20.0:
        return pc.CycleMetric(window=10.0, settle=stop - 20.0)
    return pc.CycleMetric(window=stop / 2, settle=stop / 2)


@dataclass
class SolverRun:
    """Point function of the sweep: simulate ``problem`` with ``solver`` at ``rtol``.

    ``solver`` is a solver name, optionally ``NAME-atolX`` for a fixed atol ``X``; otherwise
    atol = rtol·``atol_factor``."""

    problem: object
    stop_time: float
    atol_factor: float = 1e-2
    max_wall_time: float | None = None
    output_interval: float = 0.01

    def __call__(self, solver: str, rtol: float):
        from acausal.solvers import simulate

        name, _, atol = solver.partition("-atol")
        atol = float(atol) if atol else rtol * self.atol_factor
        return simulate(self.problem, self.stop_time, solver=name, rtol=rtol, atol=atol,
                        output_interval=self.output_interval, chunk_wall_time=None,
                        max_wall_time=self.max_wall_time)


def required_tolerance(df, solver: str, ref_amp: float, ref_freq: float):
    """Largest rtol from which on (to the finest) the solver matches the reference (amplitude
    and, when the reference has one, frequency within 1 %)."""
    sub = df[df["solver"] == solver].sort_values("rtol")
    req = None
    use_freq = math.isfinite(ref_freq)         # a short run has no frequency: amplitude only
    for _, row in sub.iterrows():             # finest first
        ok = (row["status"] == "ok" and abs(row["amplitude"] / ref_amp - 1) <= MATCH
              and (not use_freq or abs(row["frequency"] / ref_freq - 1) <= MATCH))
        if not ok:
            break
        req = row
    return req


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    pc.add_common_args(ap, "out/solver_sensitivity")
    ap.add_argument("--stop-time", type=float, default=None, help="60 s (--quick 10 s)")
    ap.add_argument("--solvers", nargs="+", default=None, help=f"implicit solvers {SOLVERS}")
    ap.add_argument("--rtols", type=float, nargs="+", default=None, help=f"{RTOLS}")
    ap.add_argument("--explicit", nargs="*", default=None, help=f"explicit solvers {EXPLICIT}")
    ap.add_argument("--max-wall-time", type=float, default=None,
                    help="guard per run [s] (implicit 600, explicit 60; --quick 120/10)")
    args = ap.parse_args(argv)
    quick = args.quick
    cells = args.cells or (5 if quick else 10)
    stop = args.stop_time or (10.0 if quick else 60.0)
    solvers = args.solvers or (SOLVERS_QUICK if quick else SOLVERS)
    rtols = sorted(args.rtols or (RTOLS_QUICK if quick else RTOLS), reverse=True)
    explicit = args.explicit if args.explicit is not None else (
        EXPLICIT_QUICK if quick else EXPLICIT)
    guard = args.max_wall_time or (120.0 if quick else 600.0)
    guard_explicit = args.max_wall_time or (10.0 if quick else 60.0)
    metric = metric_for(stop)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    print(f"Solver sensitivity: {cells} cells, {stop:g} s; solvers {solvers} at rtol {rtols} "
          f"(atol = rtol*1e-2 unless -atolX); explicit {explicit} at rtol {rtols[0]:g} with "
          f"max_wall_time {guard_explicit:g} s")
    t0 = time.perf_counter()
    m = pc.compile_model(cells)
    print(f"compiled in {time.perf_counter() - t0:.1f} s")
    executor, close = pc.executor_of(args)
    try:
        t0 = time.perf_counter()
        imp = pc.sweep(SolverRun(m.problem, stop, max_wall_time=guard),
                       {"solver": solvers, "rtol": rtols}, metric, stop_time=stop,
                       executor=executor, **pc.sweep_kwargs(args)).reset_index()
        print(f"implicit sweep: {len(imp)} runs in {time.perf_counter() - t0:.1f} s")
        exp = None
        if explicit:
            exp = pc.sweep(SolverRun(m.problem, stop, max_wall_time=guard_explicit),
                           {"solver": explicit, "rtol": [rtols[0]]}, metric, stop_time=stop,
                           executor=executor, **pc.sweep_kwargs(args)).reset_index()
    finally:
        close()
    # wall_time of a point includes the metric (negligible) and, for the first point of a
    # worker, building the CasADi functions
    df = imp if exp is None else __import__("pandas").concat([imp, exp], ignore_index=True)
    df.to_csv(out / "solver_sensitivity.csv", index=False)
    cols = ["solver", "rtol", "status", "amplitude", "frequency", "rel_amplitude", "wall_time",
            "steps"]
    print("\n" + df[[c for c in cols if c in df]].to_string(index=False,
                                                           float_format=lambda x: f"{x:.5g}"))

    ref_rows = imp[(imp["solver"] == "idas") & (imp["status"] == "ok")].sort_values("rtol")
    result = {"df": df, "required": {}}
    if ref_rows.empty:
        print("no IDAS reference run succeeded")
        main.result = result
        return 1
    ref = ref_rows.iloc[0]
    print(f"\nreference (finest IDAS, rtol {ref['rtol']:g}): amplitude {ref['amplitude']:.1f} Pa, "
          f"frequency {ref['frequency']:.5f} Hz")
    print("required tolerance (amplitude and frequency within 1 % of the reference):")
    for s in solvers:
        req = required_tolerance(imp, s, ref["amplitude"], ref["frequency"])
        result["required"][s] = None if req is None else (float(req["rtol"]),
                                                          float(req["wall_time"]))
        if req is None:
            print(f"  {s:18s} none of {rtols} matches")
        else:
            print(f"  {s:18s} rtol {req['rtol']:g}, wall time {req['wall_time']:.1f} s")
    if exp is not None:
        print("explicit solvers:")
        for _, row in exp.iterrows():
            msg = row["error"] if row["status"] != "ok" else (
                f"finished: amplitude {row['amplitude']:.1f} Pa, frequency "
                f"{row['frequency']:.5f} Hz")
            print(f"  {row['solver']} rtol {row['rtol']:g}: {row['status']} after "
                  f"{row['wall_time']:.1f} s: {str(msg)[:300]}")

    plt = pc.pyplot()
    for col, label, fname in (("amplitude", "peak-to-peak [bar]", "amplitude_vs_tol.png"),
                              ("frequency", "frequency [Hz]", "frequency_vs_tol.png")):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for s in solvers:
            sub = imp[(imp["solver"] == s) & (imp["status"] == "ok")].sort_values("rtol")
            scale = 1e-5 if col == "amplitude" else 1.0
            ax.semilogx(sub["rtol"], sub[col] * scale, "o-", label=s)
        ref_v = ref[col] * (1e-5 if col == "amplitude" else 1.0)
        ax.axhspan(ref_v * (1 - MATCH), ref_v * (1 + MATCH), color="0.85", label="IDAS ±1 %")
        ax.invert_xaxis()
        ax.set(xlabel="rtol (atol = rtol·1e-2 unless fixed)", ylabel=label,
               title=f"valve1 outlet pressure: {col} vs tolerance")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        fig.savefig(out / fname, dpi=110, bbox_inches="tight")
        plt.close(fig)
    print(f"wrote {out / 'solver_sensitivity.csv'}, {out / 'amplitude_vs_tol.png'}, "
          f"{out / 'frequency_vs_tol.png'}")
    main.result = result
    return 0


if __name__ == "__main__":
    sys.exit(main())
