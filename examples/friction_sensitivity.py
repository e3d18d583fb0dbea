"""One-at-a-time sensitivity of the limit cycle to the LuGre parameters (the paper's Fig. 12).

Fs, Fc, vs, Fv, σ0 and σ1 (``valveK.actuator.piston.*``, set on both valves together) are
varied one by one by the factors ``--factors`` around the reference values (40 N, 15 N,
0.002 m/s, 200 N s/m, 2.5e6 N/m, 1000 N s/m); amplitude (peak-to-peak of valve1's outlet
pressure over the last 30 s of 60 s) and frequency (zero crossings after 15 s) are plotted
against each. The script prints the thresholds it finds: the smallest vs above the reference
without oscillation (the paper: vanishes for vs > 0.0038 m/s) and the largest Fv below the
reference without oscillation (the paper: vanishes for Fv < 90 N s/m).

Run::

    python examples/friction_sensitivity.py [--quick] [--out DIR] [--scheduler tcp://...]

Writes ``friction_sensitivity.csv`` and ``friction_sensitivity.png`` into ``--out`` (default
``out/friction_sensitivity``). ``--quick``: 5 cells, 40 s, the reference, Fs ×0.9 and ×1.2,
vs ×1.5 and ×3, Fv ×0.25 (6 points).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import _paper_common as pc  # noqa: I001  (puts this folder on sys.path)

pc.by_value(sys.modules[__name__])

FACTORS = [0.25, 0.5, 0.75, 0.9, 1.1, 1.25, 1.5, 2.0, 3.0]
QUICK = [("Fs", 0.9), ("Fs", 1.2), ("vs", 1.5), ("vs", 3.0), ("Fv", 0.25)]
LABELS = {"Fs": "Fs [N]", "Fc": "Fc [N]", "vs": "vs [m/s]", "Fv": "Fv [N s/m]",
          "sigma0": "σ0 [N/m]", "sigma1": "σ1 [N s/m]"}


def main(argv: list[str] | None = None) -> int:
    import pandas as pd

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    pc.add_common_args(ap, "out/friction_sensitivity")
    ap.add_argument("--stop-time", type=float, default=None, help="60 s (--quick 40 s)")
    ap.add_argument("--factors", type=float, nargs="+", default=None, help=f"{FACTORS}")
    ap.add_argument("--params", nargs="+", default=None, help=f"subset of {pc.FRICTION}")
    args = ap.parse_args(argv)
    quick = args.quick
    cells = args.cells or (5 if quick else 10)
    stop = args.stop_time or (40.0 if quick else 60.0)
    metric = pc.CycleMetric(window=15.0 if quick else 30.0, settle=10.0 if quick else 15.0)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    m = pc.compile_model(cells)
    print(f"compiled in {time.perf_counter() - t0:.1f} s")
    ref = {p: float(m.parameters[pc.piston("valve1", p)]) for p in pc.FRICTION}
    print("reference LuGre parameters: " + ", ".join(f"{k} = {v:g}" for k, v in ref.items()))
    if quick and args.factors is None and args.params is None:
        cases = [("reference", 1.0)] + QUICK
    else:
        names = args.params or list(pc.FRICTION)
        cases = [("reference", 1.0)] + [(p, f) for p in names
                                        for f in (args.factors or FACTORS) if f != 1.0]
    grid = []
    for name, f in cases:
        pt = {pc.piston(v, p): ref[p] for v in pc.VALVES for p in pc.FRICTION}
        if name != "reference":
            pt.update(pc.both(lambda v, name=name: pc.piston(v, name), ref[name] * f))
        grid.append(pt)
    print(f"{len(cases)} points: {cells} cells, {stop:g} s")
    executor, close = pc.executor_of(args)
    t0 = time.perf_counter()
    try:
        raw = pc.sweep(m.problem, grid, metric, stop_time=stop, executor=executor,
                       solver="idas", rtol=1e-5, atol=1e-6, output_interval=0.01,
                       **pc.sweep_kwargs(args))
    finally:
        close()
    print(f"sweep: {len(raw)} points in {time.perf_counter() - t0:.1f} s wall time")
    df = raw.reset_index(drop=True)
    df.insert(0, "value", [ref[n] * f if n != "reference" else math.nan for n, f in cases])
    df.insert(0, "factor", [f for _, f in cases])
    df.insert(0, "param", [n for n, _ in cases])
    df.to_csv(out / "friction_sensitivity.csv", index=False)
    for line in pc.errors_summary(df.set_index(["param", "factor"])):
        print(line)
    cols = ["param", "factor", "value", "status", "rel_amplitude", "amplitude", "frequency",
            "period", "oscillating", "wall_time"]
    print("\n" + df[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))

    refrow = df.iloc[0]
    thresholds = {}
    for name, direction in (("vs", "above"), ("Fv", "below")):
        # the threshold: beyond it no point of the sweep oscillates (the map is scattered,
        # so the first non-oscillating point alone is not enough)
        sub = df[df["param"] == name]
        f0 = pc.vanishing_threshold(sub["factor"], sub["oscillating"] != 1, 1.0, direction)
        thresholds[name] = None if f0 is None else ref[name] * f0
        if f0 is None:
            print(f"{name}: the oscillation does not vanish {direction} the reference in the "
                  f"sweep")
        else:
            print(f"{name}: no oscillation {direction} {name} = {ref[name] * f0:.4g} (factor "
                  f"{f0:g}) in the sweep (paper: vanishes for vs > 0.0038 m/s, Fv < 90 N s/m)")
    print(f"reference: amplitude {refrow['amplitude']:.0f} Pa "
          f"({100 * refrow['rel_amplitude']:.1f} %), frequency {refrow['frequency']:.4f} Hz")

    plt = pc.pyplot()
    params = [p for p in pc.FRICTION if (df["param"] == p).any()]
    fig, axes = plt.subplots(2, max(len(params), 1), figsize=(3.2 * max(len(params), 1), 6),
                             squeeze=False)
    for j, p in enumerate(params):
        sub = pd.concat([df[df["param"] == p], df.iloc[[0]]]).sort_values("factor")
        x = ref[p] * sub["factor"]
        axes[0, j].plot(x, 1e-5 * sub["amplitude"], "o-")
        axes[1, j].plot(x, sub["frequency"], "o-")
        for a in axes[:, j]:
            a.axvline(ref[p], color="r", lw=0.8, ls="--")
            a.grid(alpha=0.3)
        axes[1, j].set_xlabel(LABELS[p])
    axes[0, 0].set_ylabel("peak-to-peak [bar]")
    axes[1, 0].set_ylabel("frequency [Hz]")
    fig.suptitle("valve1 outlet pressure vs LuGre parameters (both valves; red: reference)")
    fig.tight_layout()
    fig.savefig(out / "friction_sensitivity.png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {out / 'friction_sensitivity.csv'}, {out / 'friction_sensitivity.png'}")
    main.result = {"df": df, "thresholds": thresholds}
    return 0


if __name__ == "__main__":
    sys.exit(main())
