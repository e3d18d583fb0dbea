"""Aerodynamic-torque transient of the SRPV paper (Section 6.1, Figures 17 and 18).

A pressure-regulated pipe (:class:`~_transient_common.RegulatedPipe`: inlet reservoir → 20 m
pipe → SRPV → 20 m pipe → quadratic outlet) is driven by a harmonic inlet pressure of
increasing frequency (a linear chirp, :func:`~acausal.components.srpv.waveform`) and simulated
twice,
with the aerodynamic torque of the valve disc (``valve.body.aero_scale = 1``) and without it
(``aero_scale = 0``). Everything else, including the reducer set pressure (designed with the
torque at the mean inlet pressure), is the same in both runs; each starts at rest in its own
steady state at the mean inlet pressure.

Pressure level: mean inlet 4 bar, amplitude 1 bar, regulated to 2 bar, with the actuator of
the reference parameter set (srpv-physics.md §3 and §5; see ``_transient_common.py`` for why
the pressure level was scaled rather than the actuator enlarged). The chirp sweeps 0 → 4 Hz
over 20 s, so the 10–15 s window of the paper holds 2–3 Hz; the quarter-wave resonance of the
20 m inlet pipe is ≈ 4.3 Hz.

Run::

    python examples/aero_torque_transient.py [--out DIR] [--quick] [--cells N]
                                             [--stop-time T] [--f-end F] [--amplitude PA]

Prints the design point, then the mean, minimum and maximum valve opening of both runs in
the windows 0–5, 5–10, 10–15 and 15–20 s and checks that the opening in the 10–15 s window is
smaller with torque (mean and minimum; exit status 1 otherwise). Writes
``aero_torque_transient.csv`` (inlet pressure and, per run, the valve angle, the pressures up-
and downstream of the valve, the mass flow and the aerodynamic torque), ``metrics.json``, and
the PNG plots ``valve_angle.png``, ``pressures.png`` and ``inlet_pressure.png`` (both runs
overlaid) into ``--out`` (default ``out/aero_torque_transient``). ``--quick`` uses 5 cells per
pipe instead of 10 (same 20 s).

Result (10 cells, IDAS rtol 1e-5, atol 1e-6). Both runs start at rest in their own steady
state: the same set pressure holds 2 bar at 21.3° with torque and 2.24 bar at 22.9° without
(the closing torque is missing). At low frequency (0–9 s, up to ≈ 1.8 Hz) the valve follows
the inlet pressure in both runs, and the mean opening is ≈ 1° smaller with torque. From
≈ 9.5 s (≈ 1.9 Hz) the regulation no longer follows: the valve without torque sticks at
22.3–22.4° (friction), while with torque the oscillating pressure drop acts on the disc
directly and keeps it swinging over 16.4–26.4°. In 10–15 s the mean opening is 21.3° with
torque against 22.4° without, the minimum 16.4° against 22.3°. The downstream pressure is
held closer to its target with torque (the torque acts as a feed-forward of the inlet
pressure); the upstream pressure grows towards the quarter-wave resonance of the inlet pipe
(±2.3 bar at 4 Hz) in both runs alike.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import _transient_common as tc  # noqa: E402

import acausal  # noqa: E402

AMPLITUDE = 1e5             # inlet pressure amplitude [Pa]
F_START, F_END = 0.0, 4.0   # chirp frequencies [Hz]
STOP_TIME = 20.0
WINDOWS = ((0.0, 5.0), (5.0, 10.0), (10.0, 15.0), (15.0, 20.0))
CHECK_WINDOW = (10.0, 15.0)
RUNS = {"with torque": 1.0, "without torque": 0.0}
SIGNALS = {"alpha_deg": "valve.body.alpha_deg", "p_up": "valve.port_a.p",
           "p_down": "valve.port_b.p", "m_flow": "valve.body.m_flow",
           "T_aero": "valve.body.T_aero", "s_piston": "valve.actuator.piston.s"}


def chirp_params(amplitude: float = AMPLITUDE, f_start: float = F_START, f_end: float = F_END,
                 t_sweep: float = STOP_TIME, t_on: float = 0.0) -> dict[str, float]:
    """Parameter values of the inlet ``source`` for the chirp (mean pressure ``P_MEAN``)."""
    return {"source.p0": tc.P_MEAN, "source.p_amp": amplitude, "source.f_start": f_start,
            "source.f_end": f_end, "source.t_sweep": t_sweep, "source.t_on": t_on}


def run(cells: int = tc.N_CELLS, stop: float = STOP_TIME, amplitude: float = AMPLITUDE,
        f_end: float = F_END, solver: str = "idas", rtol: float = 1e-5,
        atol: float = 1e-6) -> dict:
    """Simulate the regulated pipe with and without aerodynamic torque.

    Both runs use the reducer set pressure designed with the torque (:func:`design_point`)
    and start at rest in their own steady state at the mean inlet pressure
    (:func:`~_transient_common.equilibrium`: 2 bar and 21.3° with torque, 2.24 bar and 22.9°
    without), so the chirp alone drives them. The start state is structural, so each run is
    compiled once. Returns the design point, the equilibria, the chirp parameters, the
    results per run (``RUNS`` keys) and the CPU times.
    """
    design = tc.design_point()
    chirp = chirp_params(amplitude, F_START, f_end, t_sweep=STOP_TIME)
    results, cpu, start = {}, {}, {}
    for label, aero in RUNS.items():
        t0 = time.process_time()
        start[label] = eq = tc.equilibrium(design.p_set, aero)
        model = acausal.compile(tc.RegulatedPipe, tc.regulated_pipe_overrides(eq, n_cells=cells))
        results[label] = model.simulate(
            stop, solver=solver, rtol=rtol, atol=atol, output_interval=0.01,
            chunk_wall_time=None,
            params={"valve.p_set": design.p_set, "valve.body.aero_scale": aero, **chirp})
        cpu[label] = time.process_time() - t0
    return {"design": design, "start": start, "chirp": chirp, "results": results,
            "cpu": cpu, "cells": cells}


def analyse(results: dict, windows=WINDOWS) -> dict[str, dict[str, dict[str, float]]]:
    """Valve-opening statistics (:func:`~_transient_common.window_stats`) per run and
    window (``"a-b"`` keys)."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for label, res in results.items():
        t = res.time
        out[label] = {f"{a:g}-{b:g}": tc.window_stats(t, res[SIGNALS["alpha_deg"]], (a, b))
                      for a, b in windows if t[-1] >= b - 1e-9}
    return out


def opening_smaller_with_torque(stats: dict, window: tuple[float, float] = CHECK_WINDOW
                                ) -> bool:
    """True when the mean and the minimum valve opening in ``window`` are smaller with
    torque than without."""
    key = f"{window[0]:g}-{window[1]:g}"
    w, wo = stats["with torque"][key], stats["without torque"][key]
    return w["mean"] < wo["mean"] and w["min"] < wo["min"]


def write_csv(run_out: dict, path: Path) -> None:
    """Inlet pressure and the signals of both runs on the common output grid."""
    import pandas as pd

    res = run_out["results"]
    t = res["with torque"].time
    cols = {"time": t, "p_inlet": tc.inlet_pressure(t, run_out["chirp"])}
    for label, r in res.items():
        if r.time.shape != t.shape or not np.allclose(r.time, t):
            raise RuntimeError("the two runs have different output grids")
        suffix = "aero1" if label == "with torque" else "aero0"
        for short, name in SIGNALS.items():
            cols[f"{short}_{suffix}"] = r[name]
    pd.DataFrame(cols).to_csv(path, index=False)


def write_plots(run_out: dict, out: Path) -> list[Path]:
    """Valve angle, valve pressures and inlet pressure over time, both runs overlaid."""
    plt = tc.pyplot()
    res = run_out["results"]
    style = {"with torque": {"color": "C3", "lw": 0.9},
             "without torque": {"color": "C0", "lw": 0.9, "ls": "--"}}
    files = []

    def shade(ax):
        ax.axvspan(*CHECK_WINDOW, color="0.9", zorder=0)
        ax.grid(alpha=0.3)

    fig, ax = plt.subplots(figsize=(9, 4))
    for label, r in res.items():
        ax.plot(r.time, r[SIGNALS["alpha_deg"]], label=label, **style[label])
    ax.set(xlabel="time [s]", ylabel="disc angle α [deg] (0 = closed)",
           title="Valve opening under a chirp inlet pressure (shaded: 10–15 s)")
    ax.legend(fontsize=8)
    shade(ax)
    files.append(tc.save_figure(fig, out / "valve_angle.png"))

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for label, r in res.items():
        a1.plot(r.time, r[SIGNALS["p_up"]] / 1e5, label=label, **style[label])
        a2.plot(r.time, r[SIGNALS["p_down"]] / 1e5, label=label, **style[label])
    a2.axhline(tc.P_TARGET / 1e5, color="0.5", lw=0.8, ls=":")
    a1.set(ylabel="upstream of the valve [bar]", title="Pressures at the valve")
    a2.set(xlabel="time [s]", ylabel="downstream (regulated) [bar]")
    for a in (a1, a2):
        a.legend(fontsize=8)
        shade(a)
    files.append(tc.save_figure(fig, out / "pressures.png"))

    fig, ax = plt.subplots(figsize=(9, 3.5))
    t = res["with torque"].time
    ax.plot(t, tc.inlet_pressure(t, run_out["chirp"]) / 1e5, color="k", lw=0.7,
            label="prescribed (both runs)")
    ax.set(xlabel="time [s]", ylabel="inlet pressure [bar]",
           title=f"Chirp inlet pressure, {F_START:g} → {run_out['chirp']['source.f_end']:g} Hz "
                 f"over {STOP_TIME:g} s")
    ax.legend(fontsize=8)
    shade(ax)
    files.append(tc.save_figure(fig, out / "inlet_pressure.png"))
    return files


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    tc.add_output_args(ap, "out/aero_torque_transient", "short form: 5 cells per pipe")
    ap.add_argument("--stop-time", type=float, default=STOP_TIME, help="simulated time [s]")
    ap.add_argument("--f-end", type=float, default=F_END, help="chirp end frequency [Hz] (4)")
    ap.add_argument("--amplitude", type=float, default=AMPLITUDE,
                    help="inlet pressure amplitude [Pa] (1e5)")
    tc.add_solver_args(ap)
    args = ap.parse_args(argv)
    cells = tc.cells_of(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    d = tc.design_point()
    print(f"Aerodynamic-torque transient: {cells} cells per pipe, {args.stop_time:g} s, "
          f"solver {args.solver}, rtol {args.rtol:g}, atol {args.atol:g}")
    print(f"design point: inlet {d.p_in / 1e5:g} bar at {d.T_in:g} K regulated to "
          f"{d.p_target / 1e5:g} bar, {d.m_flow:.4f} kg/s, angle {d.alpha_deg:.2f} deg "
          f"(f = {d.f_alpha:.4f}), reducer set pressure {d.p_set:.0f} Pa")
    print(f"inlet: {tc.P_MEAN / 1e5:g} bar ± {args.amplitude / 1e5:g} bar, chirp "
          f"{F_START:g} -> {args.f_end:g} Hz over {STOP_TIME:g} s")
    r = run(cells, args.stop_time, args.amplitude, args.f_end, args.solver, args.rtol,
            args.atol)
    for label, eq in r["start"].items():
        print(f"{label}: starts at its steady state {eq.p_target / 1e5:.4f} bar, "
              f"{eq.alpha_deg:.2f} deg, {eq.m_flow:.4f} kg/s; compiled and simulated in "
              f"{r['cpu'][label]:.1f} s CPU")
    stats = analyse(r["results"])
    print("\nvalve opening [deg]   " + "".join(f"{k:>26s}" for k in RUNS))
    for key in stats["with torque"]:
        print(f"  {key:>5s} s   mean/min/max" + "".join(
            "      {mean:6.2f} {min:6.2f} {max:6.2f}".format(**stats[k][key]) for k in RUNS))
    key = f"{CHECK_WINDOW[0]:g}-{CHECK_WINDOW[1]:g}"
    ok = key in stats["with torque"] and opening_smaller_with_torque(stats)
    if key in stats["with torque"]:
        w, wo = stats["with torque"][key], stats["without torque"][key]
        print(f"\n{key} s window: mean opening {w['mean']:.2f} deg with torque vs "
              f"{wo['mean']:.2f} deg without ({w['mean'] - wo['mean']:+.2f}); minimum "
              f"{w['min']:.2f} vs {wo['min']:.2f} deg ({w['min'] - wo['min']:+.2f})")
    else:
        print(f"\nno {key} s window: the stop time is shorter than {CHECK_WINDOW[1]:g} s")
    print("RESULT: the valve opening is " + ("smaller" if ok else "NOT smaller")
          + " with aerodynamic torque in the 10-15 s window")

    write_csv(r, out / "aero_torque_transient.csv")
    files = [out / "aero_torque_transient.csv"] + write_plots(r, out)
    meta = {"cells": cells, "stop_time": args.stop_time, "solver": args.solver,
            "rtol": args.rtol, "atol": args.atol, "design": asdict(d), "chirp": r["chirp"],
            "start": {k: asdict(v) for k, v in r["start"].items()}, "cpu": r["cpu"],
            "opening_deg": stats, "smaller_with_torque": ok}
    (out / "metrics.json").write_text(json.dumps(meta, indent=1))
    files.append(out / "metrics.json")
    print("wrote " + ", ".join(str(f) for f in files))
    main.result = {"stats": stats, "ok": ok, "design": d}
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
