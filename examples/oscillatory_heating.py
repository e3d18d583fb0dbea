"""Oscillatory heating of the SRPV paper (Section 6.2, Figure 19).

The pressure-regulated pipe of Figure 17 (:class:`~_transient_common.RegulatedPipe`, shared
with ``aero_torque_transient.py``) is fed with air at 500 K; the actuator's environment is at
370 K. The inlet pressure is constant for the first 100 s, then oscillates harmonically.
While the valve rests, the gas in the actuator chambers sits at the temperature of the
cylinder wall, which the environment holds at 370 K. Once the inlet oscillates, the valve
moves, the lower chamber breathes hot gas through the sensing line and the upper chamber
through the supply reducer, and the chamber temperatures rise; the wall and the piston
follow slowly (1000 J/K against 1 W/K to the environment).

Pressure level — scaled, not a larger actuator. With the reference actuator (Ø70 mm,
≈ 385 N per bar of chamber pressure) the aerodynamic torque at the paper's 20-bar amplitude
(≈ 600–900 N at the piston) would overwhelm it (srpv-physics.md §5). We chose to scale the
pressure level by 1/10 instead of enlarging the actuator: mean inlet 4 bar, amplitude 2 bar
(the paper's 20 bar ÷ 10), regulated to 2 bar. The reason: the actuator parameters (dead
volumes, friction, reducer orifices and band, sensing line) are the ones tuned and checked in
srpv-physics.md §4; a Ø150 mm actuator would need all of them re-derived (gas-spring
stiffness, sensing time constant, friction relative to the pressure forces) and would be an
unchecked parameter set. The inlet at 2–6 bar still swings the valve over ≈ 30°.

Run::

    python examples/oscillatory_heating.py [--out DIR] [--quick] [--cells N] [--control]
                                           [--t-on T] [--stop-time T] [--frequency F]

Prints the design point and, for the chamber gas temperatures (``valve.actuator.lower.T``,
``valve.actuator.upper.T``) and the piston and wall temperatures, the mean over the 20 s
before the oscillation starts and over the last 20 s, and the rise; the valve-angle range in
both windows; and checks that the valve moves only after the switch-on and that both chamber
temperatures rise by more than 5 K (exit status 1 otherwise). Writes
``oscillatory_heating.csv``, ``metrics.json`` and the PNG plots ``gas_temperatures.png``,
``solid_temperatures.png`` and ``valve_and_inlet.png`` into ``--out`` (default
``out/oscillatory_heating``). Defaults: 0.5 Hz, switch-on at 100 s, 300 s in all, 10 cells;
``--quick``: 5 cells, switch-on at 20 s, 60 s. ``--control`` repeats the run with the inlet
air at the environment temperature, which leaves only the heating by throttling and
compression.

Result (10 cells, IDAS rtol 1e-5, atol 1e-6): before the switch-on the chamber gas is at
370.0 K and the valve rests at its design angle, 19.3°. With the oscillation the valve swings
over 5–38° and the downstream pressure over 1.4–3.1 bar; the mean gas temperatures jump by
≈ 14–15 K within a few periods (384.7 and 383.7 K over 104–124 s) and then creep up with the
wall: over 280–300 s lower chamber 387.2 K (+17.2 K, peaks 408 K), upper chamber 385.9 K
(+15.9 K), piston and wall +2.6 K. With the inlet air at 370 K (``--control``) the same
motion warms the lower chamber by only 4.9 K and cools the upper one by 1.0 K: the rise is
the hot gas the moving valve exchanges. CPU ≈ 30 s per run (≈ 8 s for ``--quick``).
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

T_IN, T_ENV = 500.0, 370.0      # inlet air and environment [K] (the paper's Section 6.2)
AMPLITUDE = 2e5                 # the paper's 20 bar, scaled by 1/10 [Pa]
FREQUENCY = 0.5                 # inlet oscillation [Hz]
T_ON, STOP_TIME = 100.0, 300.0  # switch-on and end [s]
WINDOW = 20.0                   # averaging window before the switch-on and at the end [s]
MIN_RISE = 5.0                  # smallest chamber-temperature rise that counts [K]
TEMPERATURES = {"lower chamber gas": "valve.actuator.lower.T",
                "upper chamber gas": "valve.actuator.upper.T",
                "piston": "valve.actuator.piston_mass.T",
                "cylinder wall": "valve.actuator.wall_mass.T"}
CHAMBERS = ("lower chamber gas", "upper chamber gas")
SIGNALS = {"alpha_deg": "valve.body.alpha_deg", "p_up": "valve.port_a.p",
           "p_down": "valve.port_b.p", "m_flow": "valve.body.m_flow",
           "p_lower": "valve.actuator.lower.p", "p_upper": "valve.actuator.upper.p",
           "m_sensing": "valve.actuator.sensing.port_a.m_flow",
           **{f"T_{k.split()[0]}": v for k, v in TEMPERATURES.items()}}


def source_params(T_in: float = T_IN, T_env: float = T_ENV, amplitude: float = AMPLITUDE,  # noqa: N803
                  frequency: float = FREQUENCY, t_on: float = T_ON) -> dict[str, float]:
    """Parameters of the inlet (harmonic from ``t_on``) and of the actuator's environment."""
    return {"source.p0": tc.P_MEAN, "source.T0": T_in, "source.p_amp": amplitude,
            "source.f_start": frequency, "source.f_end": frequency, "source.t_sweep": 1.0,
            "source.t_on": t_on, "valve.actuator.T_amb": T_env}


def run(cells: int = tc.N_CELLS, t_on: float = T_ON, stop: float = STOP_TIME,
        frequency: float = FREQUENCY, amplitude: float = AMPLITUDE, T_in: float = T_IN,  # noqa: N803
        T_env: float = T_ENV, solver: str = "idas", rtol: float = 1e-5,  # noqa: N803
        atol: float = 1e-6) -> dict:
    """Compile the regulated pipe for ``T_in``/``T_env`` and simulate it.

    The start is the steady state at the mean inlet pressure
    (:func:`~_transient_common.design_point`), with the pipes at ``T_in`` and the chambers,
    piston and wall at ``T_env``. Returns the design point, the parameters, the result and
    the CPU time.
    """
    design = tc.design_point(T_in=T_in)
    t0 = time.process_time()
    model = acausal.compile(tc.RegulatedPipe,
                            tc.regulated_pipe_overrides(design, T_env=T_env, n_cells=cells))
    params = {"valve.p_set": design.p_set,
              **source_params(T_in, T_env, amplitude, frequency, t_on)}
    res = model.simulate(stop, solver=solver, rtol=rtol, atol=atol, output_interval=0.05,
                         chunk_wall_time=None,
                         params=params)
    return {"design": design, "params": params, "result": res,
            "cpu": time.process_time() - t0, "t_on": t_on, "cells": cells}


def analyse(res, t_on: float, window: float = WINDOW) -> dict:
    """Means of every temperature before the switch-on and at the end, and the valve motion.

    ``before``: the ``window`` seconds before ``t_on``; ``after``: the last ``window``
    seconds. For the valve angle the range (min, max) in both windows.
    """
    t = res.time
    before = (max(t_on - window, 0.0), t_on)
    after = (t[-1] - window, t[-1])
    out: dict = {"before": before, "after": after, "temperatures": {}}
    for label, name in TEMPERATURES.items():
        b, a = tc.window_stats(t, res[name], before), tc.window_stats(t, res[name], after)
        out["temperatures"][label] = {"before": b, "after": a, "rise": a["mean"] - b["mean"]}
    alpha = res[SIGNALS["alpha_deg"]]
    out["alpha_before"] = tc.window_stats(t, alpha, before)
    out["alpha_after"] = tc.window_stats(t, alpha, after)
    return out


def heating_found(rep: dict, min_rise: float = MIN_RISE) -> bool:
    """True when the valve rests before the switch-on (range < 0.5°), swings after it
    (range > 5°), and both chamber gas temperatures rise by more than ``min_rise``."""
    ab, aa = rep["alpha_before"], rep["alpha_after"]
    moves = (ab["max"] - ab["min"]) < 0.5 and (aa["max"] - aa["min"]) > 5.0
    return moves and all(rep["temperatures"][k]["rise"] > min_rise for k in CHAMBERS)


def cycle_mean(t: np.ndarray, y: np.ndarray, period: float) -> np.ndarray:
    """Centred running mean of ``y`` over one ``period`` (uniform grid ``t``), NaN within
    half a period of either end, to show the trend of a temperature under the oscillation."""
    n = max(int(round(period / (t[1] - t[0]))), 1)
    out = np.full(y.shape, np.nan)
    if y.size >= n:
        c = np.concatenate([[0.0], np.cumsum(y)])
        lo = n // 2
        out[lo:lo + y.size - n + 1] = (c[n:] - c[:-n]) / n
    return out


def write_csv(run_out: dict, path: Path) -> None:
    """Inlet pressure and the signals of the run on its output grid."""
    import pandas as pd

    res = run_out["result"]
    cols = {"time": res.time, "p_inlet": tc.inlet_pressure(res.time, run_out["params"])}
    cols.update({short: res[name] for short, name in SIGNALS.items()})
    pd.DataFrame(cols).to_csv(path, index=False)


def write_plots(run_out: dict, out: Path) -> list[Path]:
    """Gas temperatures, piston and wall temperatures, valve angle and inlet pressure."""
    plt = tc.pyplot()
    res, t_on = run_out["result"], run_out["t_on"]
    t = res.time
    files = []

    def mark(ax):
        ax.axvline(t_on, color="0.5", lw=0.8, ls=":")
        ax.grid(alpha=0.3)

    fig, ax = plt.subplots(figsize=(9, 4))
    freq = run_out["params"]["source.f_start"]
    for i, label in enumerate(CHAMBERS):
        y = res[TEMPERATURES[label]]
        ax.plot(t, y, lw=0.4, color=f"C{i}", alpha=0.45, label=label)
        ax.plot(t, cycle_mean(t, y, 1.0 / freq), lw=1.6, color=f"C{i}",
                label=f"{label}, mean over one period")
    ax.axhline(run_out["params"]["valve.actuator.T_amb"], color="k", lw=0.8, ls="--",
               label="environment")
    ax.set(xlabel="time [s]", ylabel="temperature [K]",
           title=f"Chamber air temperatures (inlet air {run_out['params']['source.T0']:g} K; "
                 f"oscillation from {t_on:g} s)")
    ax.legend(fontsize=8)
    mark(ax)
    files.append(tc.save_figure(fig, out / "gas_temperatures.png"))

    fig, ax = plt.subplots(figsize=(9, 3.5))
    for label in ("piston", "cylinder wall"):
        ax.plot(t, res[TEMPERATURES[label]], label=label)
    ax.set(xlabel="time [s]", ylabel="temperature [K]", title="Piston and cylinder wall")
    ax.legend(fontsize=8)
    mark(ax)
    files.append(tc.save_figure(fig, out / "solid_temperatures.png"))

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    a1.plot(t, tc.inlet_pressure(t, run_out["params"]) / 1e5, color="k", lw=0.5, label="inlet")
    a1.plot(t, res[SIGNALS["p_down"]] / 1e5, color="C0", lw=0.5, label="downstream of valve")
    a1.set(ylabel="pressure [bar]", title="Inlet pressure and valve opening")
    a1.legend(fontsize=8, loc="upper left")
    a2.plot(t, res[SIGNALS["alpha_deg"]], color="C3", lw=0.5)
    a2.set(xlabel="time [s]", ylabel="disc angle α [deg]")
    for a in (a1, a2):
        mark(a)
    files.append(tc.save_figure(fig, out / "valve_and_inlet.png"))
    return files


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    tc.add_output_args(ap, "out/oscillatory_heating",
                       "short form: 5 cells, switch-on at 20 s, 60 s")
    ap.add_argument("--t-on", type=float, default=None, help="switch-on [s] (100; quick 20)")
    ap.add_argument("--stop-time", type=float, default=None, help="end [s] (300; quick 60)")
    ap.add_argument("--frequency", type=float, default=FREQUENCY, help="inlet [Hz] (0.5)")
    ap.add_argument("--amplitude", type=float, default=AMPLITUDE, help="inlet [Pa] (2e5)")
    ap.add_argument("--control", action="store_true",
                    help="also run with the inlet air at the environment temperature")
    tc.add_solver_args(ap)
    args = ap.parse_args(argv)
    cells = tc.cells_of(args)
    t_on = args.t_on if args.t_on is not None else (20.0 if args.quick else T_ON)
    stop = args.stop_time if args.stop_time is not None else (60.0 if args.quick else STOP_TIME)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    d = tc.design_point(T_in=T_IN)
    print(f"Oscillatory heating: {cells} cells per pipe, {stop:g} s, solver {args.solver}, "
          f"rtol {args.rtol:g}, atol {args.atol:g}")
    print(f"inlet air {T_IN:g} K, environment {T_ENV:g} K; inlet {tc.P_MEAN / 1e5:g} bar "
          f"constant until {t_on:g} s, then ± {args.amplitude / 1e5:g} bar at "
          f"{args.frequency:g} Hz (the paper's 20 bar scaled by 1/10, see the docstring)")
    print(f"design point: regulated to {d.p_target / 1e5:g} bar, {d.m_flow:.4f} kg/s, angle "
          f"{d.alpha_deg:.2f} deg, reducer set pressure {d.p_set:.0f} Pa")
    r = run(cells, t_on, stop, args.frequency, args.amplitude, solver=args.solver,
            rtol=args.rtol, atol=args.atol)
    res = r["result"]
    print(f"compiled and simulated in {r['cpu']:.1f} s CPU ({res.stats.get('steps')} steps)")
    rep = analyse(res, t_on)
    (b0, b1), (a0, a1) = rep["before"], rep["after"]
    print(f"\nmean temperature [K]   before ({b0:g}-{b1:g} s)   after ({a0:g}-{a1:g} s)   rise")
    for label, v in rep["temperatures"].items():
        print(f"  {label:18s}  {v['before']['mean']:12.2f}  {v['after']['mean']:17.2f}  "
              f"{v['rise']:+8.2f}   (max after {v['after']['max']:.1f})")
    for key, name in (("alpha_before", "before"), ("alpha_after", "after")):
        a = rep[key]
        print(f"valve angle {name}: {a['min']:.2f} … {a['max']:.2f} deg (mean {a['mean']:.2f})")
    ok = heating_found(rep)
    control = None
    if args.control:
        c = run(cells, t_on, stop, args.frequency, args.amplitude, T_in=T_ENV,
                solver=args.solver, rtol=args.rtol, atol=args.atol)
        control = analyse(c["result"], t_on)
        print(f"control, inlet air at {T_ENV:g} K (throttling and compression only): rise "
              + ", ".join(f"{k} {control['temperatures'][k]['rise']:+.2f} K"
                          for k in TEMPERATURES))
    print("RESULT: " + ("the chamber air temperatures rise once the valve moves" if ok else
                        f"NO heating found (valve must rest, then move; rise > {MIN_RISE:g} K)"))

    write_csv(r, out / "oscillatory_heating.csv")
    files = [out / "oscillatory_heating.csv"] + write_plots(r, out)
    meta = {"cells": cells, "t_on": t_on, "stop_time": stop, "solver": args.solver,
            "rtol": args.rtol, "atol": args.atol, "design": asdict(d), "params": r["params"],
            "cpu": r["cpu"], "analysis": rep, "heating_found": ok, "control": control}
    (out / "metrics.json").write_text(json.dumps(meta, indent=1))
    files.append(out / "metrics.json")
    print("wrote " + ", ".join(str(f) for f in files))
    main.result = {"analysis": rep, "ok": ok, "design": d}
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
