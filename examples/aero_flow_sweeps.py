"""Aerodynamic-torque and flow-characteristic sensitivities (the paper's Figures 13–16).

One-at-a-time sweeps of the butterfly valve's sensitivity knobs (``valveK.body.*`` of
``acausal/components/srpv/valve.py``, set on both valves together), each around the reference (the
others at 1, 0, 1, 0)::

    T_aero = aero_scale·K(α)·(1 + aero_shape·sin(α_deg·3π/90))·|Δp|·D³
    f(α)   = flow_scale·f_table(α)·(1 + flow_shape·sin(α_deg·3π/90))

* Fig. 13: ``aero_scale`` (a dimension deviation of the aerodynamic torque);
* Fig. 14: the torque characteristic K(α)·(1 + scaleaero·sin(α_deg·3π/90)) itself for
  scaleaero = −0.2, 0 (black), +0.2 (no simulation; zeros of the deviation at 0, 30, 60 and
  90°), next to the same deviation of the flow characteristic f(α);
* Fig. 15: ``aero_shape`` (the paper's *scaleaero*);
* Fig. 16: ``flow_scale`` and ``flow_shape`` (dimension and shape deviations of the
  mass-flow characteristic; the paper gives the form only for the torque and applies "the
  same schema" to the flow).

Everything else stays at the reference, in particular the reducer set pressures (designed
with the reference K at the reference design angles) and the initial state (valves 3° more
open than the reference design angles): the question is how much a model with a wrong
characteristic differs from the reference. Metric as in the other sweeps: peak-to-peak
amplitude of valve1's outlet pressure over the last 30 s of 60 s and the period from the
upward zero crossings after 15 s (:class:`_paper_common.CycleMetric`). The script prints,
for each knob and each side of the reference, where the oscillation vanishes (relative
amplitude below 1 % at that value and at every value further away).

Run::

    python examples/aero_flow_sweeps.py [--quick] [--figures 13 14 15 16] [--out DIR]
                                        [--scheduler tcp://...] [--serial] [--workers N]

Compiles once and runs :func:`acausal.sweep` over the points of all selected figures
together. Writes ``aero_flow.csv`` (one row per point: knob, value, metric),
``fig14_curves.csv`` and ``fig13_aero_scale.png``, ``fig14_torque_shape.png``,
``fig15_aero_shape.png``, ``fig16_flow.png`` into ``--out`` (default ``out/aero_flow``).
``--quick``: 5 cells, 40 s, the reference, aero_scale 0.25 and 3, aero_shape ±0.2,
flow_scale 0.95 and 1.05, flow_shape −0.1 and +0.05 (9 points, about 70 s CPU).

Result of the full sweep (10 cells, 60 s, IDAS; reference cycle 0.36 bar peak-to-peak,
9.0 s): far-off torque scales change the dynamics markedly (×0–×0.5: a faster, larger
cycle, 0.99 bar, 4.6–4.9 s; ×3: a 1.41 bar, 9.8 s cycle), but near the reference the map is
patchy (×0.75 keeps the reference cycle, ×0.9–×2 settle): the system is multistable. The
shape term is ≈ 1 + 0.98·scaleaero at the design angles (16.9°, 18.8°), so it acts mostly
like a scale: −0.3…+0.1 keep the reference cycle, +0.2 and +0.3 give a large, fast one
(1.24 bar, 5.7 s), ±0.5 settle. The flow characteristic shows the paper's threshold: a few
% less f(α) at the operating point and the oscillation vanishes (flow_scale 0.98 oscillates,
≤ 0.95 does not; flow_shape −0.02 oscillates, ≤ −0.05 does not), while 1–20 % more keeps
an oscillation (the reference cycle up to +2 %, a faster 0.45 bar, 5.6 s one at +10 %,
smaller ones at +5 % and +20 %).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import _paper_common as pc  # noqa: I001  (puts this folder on sys.path)
import numpy as np

from acausal.components.srpv.valve import FLOW_CHARACTERISTIC, TORQUE_COEFFICIENT, shape_deviation

pc.by_value(sys.modules[__name__])

REFERENCE = {"aero_scale": 1.0, "aero_shape": 0.0, "flow_scale": 1.0, "flow_shape": 0.0}
KNOBS = tuple(REFERENCE)
#: the knobs each simulated figure sweeps
FIGURE_KNOBS = {13: ("aero_scale",), 15: ("aero_shape",), 16: ("flow_scale", "flow_shape")}
VALUES = {
    "aero_scale": [0.0, 0.25, 0.5, 0.75, 0.9, 1.1, 1.25, 1.5, 2.0, 3.0],
    "aero_shape": [-0.5, -0.3, -0.2, -0.1, -0.05, 0.05, 0.1, 0.2, 0.3, 0.5],
    "flow_scale": [0.8, 0.9, 0.95, 0.98, 0.99, 1.01, 1.02, 1.05, 1.1, 1.2],
    "flow_shape": [-0.2, -0.1, -0.05, -0.02, -0.01, 0.01, 0.02, 0.05, 0.1, 0.2],
}
QUICK = {"aero_scale": [0.25, 3.0], "aero_shape": [-0.2, 0.2], "flow_scale": [0.95, 1.05],
         "flow_shape": [-0.1, 0.05]}
SHAPES_FIG14 = (-0.2, 0.0, 0.2)                # the paper's Figure 14 curves
DESIGN_ANGLES = (16.9, 18.8)                   # α* of valve1 and valve2 [deg]
LABELS = {"aero_scale": "aero_scale (torque scale)",
          "aero_shape": "aero_shape (the paper's scaleaero)",
          "flow_scale": "flow_scale (scale of f(α))", "flow_shape": "flow_shape (shape of f(α))"}


def point(knob: str | None = None, value: float = math.nan) -> dict[str, float]:
    """All four knobs of both valves at the reference, ``knob`` (if given) at ``value``."""
    knobs = dict(REFERENCE)
    if knob is not None:
        knobs[knob] = float(value)
    pt: dict[str, float] = {}
    for name, x in knobs.items():
        pt.update(pc.both(lambda v, name=name: pc.body(v, name), x))
    return pt


def characteristic_curves(shapes=SHAPES_FIG14, n: int = 181):
    """Figure 14's data: K(α) and f(α) times the shape deviation for each shape value.

    Columns ``alpha_deg``, ``K_<s>`` and ``f_<s>`` (``s`` formatted with ``:+g``) over
    ``n`` angles from 0 to 90°, and ``deviation_<s>`` (the factor itself).
    """
    import pandas as pd

    alpha = np.linspace(0.0, 90.0, n)
    cols = {"alpha_deg": alpha}
    K = np.asarray(TORQUE_COEFFICIENT(alpha), float)  # noqa: N806 - the paper's symbol
    f = np.asarray(FLOW_CHARACTERISTIC(alpha), float)
    for s in shapes:
        dev = shape_deviation(alpha, float(s))
        cols[f"deviation_{s:+g}"] = dev
        cols[f"K_{s:+g}"] = K * dev
        cols[f"f_{s:+g}"] = f * dev
    return pd.DataFrame(cols)


def cases_of(args) -> list[tuple[str, float]]:
    """(knob, value) of every simulated point: the reference first, then each knob's values
    (the reference value itself is skipped)."""
    figs = [f for f in args.figures if f in FIGURE_KNOBS]
    if not figs:
        return []
    table = QUICK if args.quick else VALUES
    cases = [("reference", math.nan)]
    for fig in figs:
        for knob in FIGURE_KNOBS[fig]:
            given = getattr(args, knob)
            for x in (given if given is not None else table[knob]):
                if x != REFERENCE[knob]:
                    cases.append((knob, float(x)))
    return cases


def run(args, cases: list[tuple[str, float]]):
    """Compile once and simulate every case; the metric frame with ``param`` and ``value``."""
    quick = args.quick
    cells = args.cells or (5 if quick else 10)
    stop = args.stop_time or (40.0 if quick else 60.0)
    print(f"{len(cases)} points: {cells} cells, {stop:g} s")
    t0 = time.perf_counter()
    m = pc.compile_model(cells)
    print(f"compiled in {time.perf_counter() - t0:.1f} s")
    grid = [point(None if k == "reference" else k, x) for k, x in cases]
    df = pc.run_sweep(m.problem, grid, pc.default_metric(quick), stop, args)
    df.insert(0, "value", [x for _, x in cases])
    df.insert(0, "param", [k for k, _ in cases])
    return df


def thresholds_of(df) -> dict[tuple[str, str], float | None]:
    """For each swept knob and side of the reference: where the oscillation vanishes
    (:func:`_paper_common.vanishing_threshold`; the reference row is not part of it)."""
    out = {}
    for knob in KNOBS:
        sub = df[df["param"] == knob]
        if sub.empty:
            continue
        for side in ("below", "above"):
            out[(knob, side)] = pc.vanishing_threshold(
                sub["value"], pc.is_quiet(sub["rel_amplitude"]), REFERENCE[knob], side)
    return out


def report(df, thresholds) -> None:
    cols = ["param", "value", "status", "rel_amplitude", "amplitude", "mean", "period",
            "n_periods", "oscillating", "wall_time"]
    print("\n" + df[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    for line in pc.errors_summary(df.set_index(["param", "value"])):
        print(line)
    ref = df[df["param"] == "reference"].iloc[0]
    print(f"\nreference: amplitude {ref['amplitude']:.0f} Pa "
          f"({100 * ref['rel_amplitude']:.1f} % of the mean), period {ref['period']:.2f} s")
    for (knob, side), x in thresholds.items():
        if x is None:
            print(f"{knob}: oscillation does not vanish {side} the reference in the sweep")
        else:
            print(f"{knob}: no oscillation {side} {knob} = {x:g} in the sweep (relative "
                  f"amplitude < {100 * pc.OSC_THRESHOLD:g} % there and further away)")


def plot_knobs(df, knobs: tuple[str, ...], path: Path, title: str) -> None:
    """Amplitude and period against each knob (one column per knob), reference in red."""
    import pandas as pd

    plt = pc.pyplot()
    fig, axes = plt.subplots(2, len(knobs), figsize=(max(4.2 * len(knobs), 6.5), 6),
                             squeeze=False, sharex="col")
    ref = df[df["param"] == "reference"].assign(value=math.nan)
    for j, knob in enumerate(knobs):
        sub = pd.concat([df[df["param"] == knob], ref.assign(value=REFERENCE[knob])])
        sub = sub.sort_values("value")
        quiet = sub["rel_amplitude"] < pc.OSC_THRESHOLD
        axes[0, j].plot(sub["value"], 1e-5 * sub["amplitude"], "o-")
        axes[0, j].plot(sub["value"][quiet], 1e-5 * sub["amplitude"][quiet], "o", mfc="w",
                        color="C0", label="no oscillation (< 1 %)")
        axes[1, j].plot(sub["value"], sub["period"], "o-", color="C1")
        for a in axes[:, j]:
            a.axvline(REFERENCE[knob], color="r", lw=0.8, ls="--")
            a.grid(alpha=0.3)
        axes[0, j].legend(fontsize=7)
        axes[1, j].set_xlabel(LABELS[knob])
    axes[0, 0].set_ylabel("peak-to-peak [bar]")
    axes[1, 0].set_ylabel("period [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def plot_curves(curves, path: Path) -> None:
    """Figure 14: K(α) with the shape deviations (left) and the same for f(α) (right)."""
    plt = pc.pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    alpha = curves["alpha_deg"]
    colors = {-0.2: "C0", 0.0: "k", 0.2: "C3"}
    for s in SHAPES_FIG14:
        c = colors.get(s)
        a1.plot(alpha, curves[f"K_{s:+g}"], color=c, label=f"scaleaero = {s:g}")
        a2.semilogy(alpha, curves[f"f_{s:+g}"], color=c, label=f"flow_shape = {s:g}")
    for a in (a1, a2):
        for z in (0, 30, 60, 90):
            a.axvline(z, color="0.7", lw=0.6, ls=":")
        for d in DESIGN_ANGLES:
            a.axvline(d, color="g", lw=0.8, ls="--")
        a.set_xlabel("valve angle α [deg] (0 = closed; green: design angles)")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    a1.set(ylabel="K(α)·(1 + scaleaero·sin(α·3π/90))", title="aerodynamic torque coefficient")
    a2.set(ylabel="f(α)·(1 + flow_shape·sin(α·3π/90))", title="flow characteristic")
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


FILES = {13: "fig13_aero_scale.png", 14: "fig14_torque_shape.png", 15: "fig15_aero_shape.png",
         16: "fig16_flow.png"}
TITLES = {13: "Fig. 13: valve1 outlet pressure vs aerodynamic-torque scale (both valves)",
          15: "Fig. 15: valve1 outlet pressure vs torque shape deviation scaleaero",
          16: "Fig. 16: valve1 outlet pressure vs flow-characteristic scale and shape"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    pc.add_common_args(ap, "out/aero_flow")
    ap.add_argument("--stop-time", type=float, default=None, help="60 s (--quick 40 s)")
    ap.add_argument("--figures", type=int, nargs="+", default=[13, 14, 15, 16],
                    choices=[13, 14, 15, 16], help="figures to make (all)")
    for knob in KNOBS:
        ap.add_argument("--" + knob.replace("_", "-"), type=float, nargs="+", default=None,
                        help=f"values of {knob} ({VALUES[knob]})")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    result: dict = {"df": None, "curves": None, "thresholds": {}}

    if 14 in args.figures:
        curves = characteristic_curves()
        curves.to_csv(out / "fig14_curves.csv", index=False)
        plot_curves(curves, out / FILES[14])
        written += [out / "fig14_curves.csv", out / FILES[14]]
        result["curves"] = curves
        k = curves.set_index("alpha_deg")
        print("Fig. 14: K(α)·(1 + scaleaero·sin(α·3π/90)); deviation from K at "
              + ", ".join(f"{a:g}°: {100 * (k.loc[a, 'deviation_+0.2'] - 1):+.0f} %"
                          for a in (0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0))
              + " for scaleaero = 0.2; at the design angles "
              + ", ".join(f"{d:g}°: {100 * (float(shape_deviation(d, 0.2)) - 1):+.1f} %"
                          for d in DESIGN_ANGLES))

    cases = cases_of(args)
    if cases:
        df = run(args, cases)
        df.to_csv(out / "aero_flow.csv", index=False)
        written.append(out / "aero_flow.csv")
        thresholds = thresholds_of(df)
        report(df, thresholds)
        for fig in sorted(set(args.figures) & set(FIGURE_KNOBS)):
            knobs = tuple(k for k in FIGURE_KNOBS[fig] if (df["param"] == k).any())
            if knobs:
                plot_knobs(df, knobs, out / FILES[fig], TITLES[fig])
                written.append(out / FILES[fig])
        result.update(df=df, thresholds=thresholds)
    print("wrote " + ", ".join(str(p) for p in written))
    main.result = result
    return 0


if __name__ == "__main__":
    sys.exit(main())
