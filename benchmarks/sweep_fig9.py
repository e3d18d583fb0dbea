"""End-to-end time of the paper's Fig. 9 sweep (friction x dead volume, 56 points of 60 s).

What ``examples/friction_volume_sweep.py`` runs: the two-valve case with 10 cells per pipe,
IDAS at rtol 1e-5 / atol 1e-6, output every 10 ms, the cycle metric of the script, on a
local pool of ``--workers`` processes, with the model's functions as C code (built once in
this process before the pool starts, or found in the disk cache). In the same run, for
reference, one serial ``simulate`` plus the metric of the reference point (both scales 1):
cold (building the functions and loading the library) and warm.

Printed: the compile time, the serial times, the sweep's wall time, the per-point times the
workers measured (mean, min, max) against the warm serial run, the ideal wall time of the
grid on the workers (sum of per-point times / workers), what the workers built
(``df.attrs["builds"]``: ``compile`` must be 0, ``functions`` and ``integrator`` at most one
per worker), and the period of the reference point (8.98 s).

Run: ``nice -n 5 .venv/bin/python benchmarks/sweep_fig9.py [--workers 2] [--fric 0.5 1]
[--vol 0.5 1] [--no-codegen]`` (without ``--fric``/``--vol`` the full 8 x 7 grid).
Target (issue 16): the full grid under 150 s on 2 local workers.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).absolute().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "examples"))

import _paper_common as pc  # noqa: E402
import friction_volume_sweep as fig9  # noqa: E402

from acausal.solvers import simulate, sweep  # noqa: E402

SETTINGS = {"solver": "idas", "rtol": 1e-5, "atol": 1e-6, "output_interval": 0.01}
STOP = 60.0


class WithCpu:
    """The script's metric plus the worker's process id and CPU seconds so far: the machine
    is shared, so wall times depend on the load and CPU times say what the sweep costs."""

    def __init__(self, metric: pc.CycleMetric) -> None:
        self.metric = metric

    def __call__(self, res) -> dict[str, float]:  # noqa: ANN001 - a Result
        return {**self.metric(res), "pid": float(os.getpid()), "cpu": time.process_time()}


def worker_cpu(df) -> tuple[float, list[float]]:  # noqa: ANN001 - the sweep's frame
    """Total CPU seconds of the workers (at their last point) and the CPU of each point
    after a worker's first (the first also holds the worker's start)."""
    total, per = 0.0, []
    for _, rows in df[df["status"] == "ok"].groupby("pid"):
        cpu = sorted(rows["cpu"])
        total += cpu[-1]
        per += [b - a for a, b in zip(cpu, cpu[1:])]
    return total, per


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fric", type=float, nargs="+", default=fig9.FRIC)
    ap.add_argument("--vol", type=float, nargs="+", default=fig9.VOL)
    ap.add_argument("--no-codegen", action="store_true")
    args = ap.parse_args()
    codegen = not args.no_codegen
    metric = pc.CycleMetric(window=30.0, settle=15.0)

    t0 = time.perf_counter()
    model = pc.compile_model(10)
    P = model.problem
    print(f"compiled in {time.perf_counter() - t0:.1f} s; codegen={codegen}")

    serial = []
    for label in ("cold", "warm"):
        t0, c0 = time.perf_counter(), time.process_time()
        res = simulate(P, STOP, params=fig9.point(1.0, 1.0), codegen=codegen,
                       chunk_wall_time=None, **SETTINGS)
        ref = metric(res)
        serial.append(time.perf_counter() - t0)
        extra = f" ({res.stats['c_code']})" if codegen else ""
        print(f"serial simulate + metric of the reference point, {label}: {serial[-1]:.2f} s"
              f" wall, {time.process_time() - c0:.2f} s CPU{extra}; period "
              f"{ref['period']:.3f} s")

    pairs = [(f, v) for f in args.fric for v in args.vol]
    grid = [fig9.point(f, v) for f, v in pairs]
    t0 = time.perf_counter()
    c0 = time.process_time()
    df = sweep(P, grid, WithCpu(metric), STOP, n_workers=args.workers, progress=False,
               codegen=codegen, **SETTINGS)
    c_parent = time.process_time() - c0
    wall = time.perf_counter() - t0
    ok = df["status"] == "ok"
    per = df["wall_time"][ok]
    print(f"\nsweep of {len(pairs)} points on {args.workers} workers: {wall:.1f} s wall "
          f"({ok.sum()} ok)")
    if len(per):
        print(f"per point (measured in the workers): mean {per.mean():.2f} s, min "
              f"{per.min():.2f}, max {per.max():.2f}; mean / warm serial "
              f"{per.mean() / serial[1]:.2f}; median {statistics.median(per):.2f} s")
        ideal = per.sum() / args.workers
        print(f"sum of per-point times / workers {ideal:.1f} s: the pool's own cost is "
              f"{wall - ideal:+.1f} s")
        total, cpu = worker_cpu(df)
        print(f"CPU: workers {total:.1f} s in all ({total / args.workers:.1f} s per worker), "
              f"this process {c_parent:.1f} s; per point after a worker's first: "
              + (f"mean {statistics.mean(cpu):.2f} s" if cpu else "-"))
    print(f"built by the workers' processes while running the points: "
          f"{df.attrs.get('builds') or 'nothing'}")
    for (f, v), (_, row) in zip(pairs, df.iterrows()):
        if (f, v) == (1.0, 1.0):
            print(f"reference point in the sweep: period {row['period']:.3f} s (serial "
                  f"{ref['period']:.3f} s)")
    for line in pc.errors_summary(df):
        print(line)


if __name__ == "__main__":
    main()
