"""Friction × dead-volume sweep of the two-valve test case (the paper's Figure 9).

A 2-D grid of a friction scale (``fric_scale`` of both pistons: multiplies Fs and Fc; Fv, σ0
and σ1 stay) and a dead-volume scale (``V0_l`` and ``V0_u`` of both actuators, reference
1.5e-4 m³), the quasi-steady amplitude (peak-to-peak of valve1's outlet pressure over the
last 30 s of 60 s) and period (like up- and downward zero crossings after 15 s) at each
point, as two heat maps. Shape: no oscillation below a threshold of either factor, whatever
the other.

Run::

    python examples/friction_volume_sweep.py [--quick] [--out DIR] [--scheduler tcp://...]

Compiles once and runs :func:`acausal.sweep` (local pool of ``--workers`` processes; a
dask.distributed cluster with ``--scheduler``). The full grid runs the model's functions as
C code (``codegen=True``; ``--no-codegen`` for SX functions, ``--codegen`` also for
``--quick``): the library is built once, before the workers start (about a minute the first
time on this machine, then cached on disk), and every worker loads it. Writes
``friction_volume.csv``, ``amplitude.png`` and ``period.png`` into ``--out`` (default
``out/friction_volume``).
``--quick``: 5 cells, 40 s, friction and volume scales {0.5, 1} (4 points, ~30 s on one
core).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import _paper_common as pc  # noqa: I001  (puts this folder on sys.path)
import numpy as np

pc.by_value(sys.modules[__name__])

FRIC = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0]
VOL = [0.25, 0.5, 0.75, 1.0, 1.33, 1.67, 2.0]
FRIC_QUICK = [0.5, 1.0]
VOL_QUICK = [0.5, 1.0]


def point(fric: float, vol: float) -> dict[str, float]:
    pt = pc.both(lambda v: pc.piston(v, "fric_scale"), float(fric))
    for v in pc.VALVES:
        pt[f"{v}.actuator.V0_l"] = pt[f"{v}.actuator.V0_u"] = pc.V0_REF * float(vol)
    return pt


def run(args) -> object:
    import pandas as pd

    quick = args.quick
    cells = args.cells or (5 if quick else 10)
    fric = args.fric or (FRIC_QUICK if quick else FRIC)
    vol = args.vol or (VOL_QUICK if quick else VOL)
    stop = args.stop_time or (40.0 if quick else 60.0)
    metric = pc.CycleMetric(window=15.0 if quick else 30.0, settle=10.0 if quick else 15.0)
    print(f"Friction x volume sweep: {cells} cells, {stop:g} s, friction scales {fric}, "
          f"volume scales {vol} ({len(fric) * len(vol)} points)")
    t0 = time.perf_counter()
    m = pc.compile_model(cells)
    print(f"compiled in {time.perf_counter() - t0:.1f} s")
    pairs = [(f, v) for f in fric for v in vol]
    grid = [point(f, v) for f, v in pairs]
    executor, close = pc.executor_of(args)
    t0 = time.perf_counter()
    try:
        raw = pc.sweep(m.problem, grid, metric, stop_time=stop, executor=executor,
                            solver="idas", rtol=1e-5, atol=1e-6, output_interval=0.01,
                            codegen=not quick if args.codegen is None else args.codegen,
                            **pc.sweep_kwargs(args))
    finally:
        close()
    wall = time.perf_counter() - t0
    df = raw.reset_index(drop=True)
    df.insert(0, "vol_scale", [v for _, v in pairs])
    df.insert(0, "fric_scale", [f for f, _ in pairs])
    df = df.set_index(["fric_scale", "vol_scale"])
    print(f"sweep: {len(df)} points in {wall:.1f} s wall time; built by the workers: "
          f"{raw.attrs.get('builds') or 'nothing'}")
    for line in pc.errors_summary(df):
        print(line)
    return df, pd


def report(df, out: Path) -> None:
    fric = sorted(set(df.index.get_level_values(0)))
    vol = sorted(set(df.index.get_level_values(1)))
    amp = df["rel_amplitude"].unstack("vol_scale").reindex(index=fric, columns=vol)
    per = df["period"].unstack("vol_scale").reindex(index=fric, columns=vol)
    print("\nrelative peak-to-peak amplitude of valve1's outlet pressure [% of mean] "
          "(rows: friction scale, columns: volume scale)")
    print((100 * amp).round(2).to_string())
    print("\nperiod [s] (NaN: no oscillation)")
    print(per.round(2).to_string())
    print("\nthresholds (smallest factor that oscillates, > 1 % peak-to-peak):")
    for v in vol:
        osc = [f for f in fric if amp.loc[f, v] > pc.OSC_THRESHOLD and math.isfinite(per.loc[f, v])]
        print(f"  volume x{v:g}: friction threshold {min(osc) if osc else 'none'}")
    for f in fric:
        osc = [v for v in vol if amp.loc[f, v] > pc.OSC_THRESHOLD and math.isfinite(per.loc[f, v])]
        print(f"  friction x{f:g}: volume threshold {min(osc) if osc else 'none'}")

    plt = pc.pyplot()
    for name, data, label, cmap in (("amplitude", 100 * amp, "peak-to-peak [% of mean]",
                                     "viridis"),
                                    ("period", per, "period [s]", "magma")):
        fig, ax = plt.subplots(figsize=(6.5, 5))
        arr = np.asarray(data, float)
        im = ax.imshow(np.ma.masked_invalid(arr), origin="lower", aspect="auto", cmap=cmap)
        ax.set_xticks(range(len(vol)), [f"{v:g}" for v in vol])
        ax.set_yticks(range(len(fric)), [f"{f:g}" for f in fric])
        for i in range(len(fric)):
            for j in range(len(vol)):
                if math.isfinite(arr[i, j]):
                    ax.text(j, i, f"{arr[i, j]:.1f}", ha="center", va="center", fontsize=7,
                            color="w")
        ax.set(xlabel="dead-volume scale (V0_l, V0_u)", ylabel="friction scale (Fs, Fc)",
               title=f"valve1 outlet pressure: {name}")
        fig.colorbar(im, ax=ax, label=label)
        fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
        plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    pc.add_common_args(ap, "out/friction_volume")
    ap.add_argument("--stop-time", type=float, default=None, help="60 s (--quick 40 s)")
    ap.add_argument("--fric", type=float, nargs="+", default=None, help="friction scales")
    ap.add_argument("--vol", type=float, nargs="+", default=None, help="volume scales")
    ap.add_argument("--codegen", action=argparse.BooleanOptionalAction, default=None,
                    help="C code of the model functions (default: on, off with --quick)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    df, _ = run(args)
    df.to_csv(out / "friction_volume.csv")
    report(df, out)
    print(f"wrote {out / 'friction_volume.csv'}, {out / 'amplitude.png'}, {out / 'period.png'}")
    main.result = df
    return 0


if __name__ == "__main__":
    sys.exit(main())
