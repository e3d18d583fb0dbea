"""The two-valve oscillation test case's limit cycle computed directly as a periodic orbit.

What the script shows (5 cells per pipe, 80 states; ``docs/analysis.md``, "The two-valve
oscillation case"):

1. **At the reference parameters the 9-s oscillation is a long transient.** A 240-s
   simulation (IDAS, generated C code) has the 60-s simulation's period (upward crossings of
   valve1's mean-removed outlet pressure between 30 and 60 s), but the returns to the
   Poincaré section ``valve1.actuator.piston.s = its mean`` (crossed upwards) drift: valve2's
   piston stops lower by a growing amount each period (ratio about 1.12 per period, the
   signature of leaving a saddle cycle along its unstable direction), and near 80 s the
   oscillation stops on a stuck equilibrium. There is no attracting cycle to compute there.
2. **With more friction (``--fric``, default 1.25 times Fs and Fc of both pistons) the case
   has a sustained cycle** (period 5.58 s, the peak-to-peak of the outlet pressure above
   1 bar). A simulation to ``--transient`` seconds (default 120) ends on it; from there
   :func:`acausal.analysis.periodic_orbit` with ``method="newton_picard"`` finds the fixed
   point of the return map, its period (compared with the simulation's over its last 30 s)
   and the dominant Floquet multipliers.
3. ``--sensitivities``: d(period) and d(amplitude of valve1's outlet pressure) with respect
   to the friction scale (Fs and Fc), Fv and the dead volumes (V0_l and V0_u) of both
   actuators, from converged orbits at ``(1 ± h)`` times each
   (:func:`acausal.analysis.orbit_sensitivities`), against the sweep's finite differences
   (two simulations per parameter, the paper's metric over their last 30 s).

Run::

    python examples/oscillation_orbit.py [--fric F] [--sensitivities] [--out DIR]

It writes ``orbit.json`` (and ``sensitivities.json``) into ``--out`` (default
``out/oscillation_orbit``) and the figure ``oscillation_orbit.png`` into ``--figures``
(default ``docs/figures``). It exits with status 1 when no orbit is found or its period
differs from the simulation's by more than 1 %.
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
from acausal.analysis import orbit_sensitivities, periodic_orbit
from acausal.analysis.orbit_sensitivities import peak_to_peak
from acausal.errors import OrbitError

SIGNAL = "valve1.port_b.p"
SECTION = "valve1.actuator.piston.s"
VALVES = ("valve1", "valve2")
V0_REF = 1.5e-4


def upward_crossings(t: np.ndarray, y: np.ndarray, level: float) -> np.ndarray:
    """Times where `y` crosses `level` upwards (linear interpolation)."""
    d = y - level
    i = np.nonzero((d[:-1] < 0.0) & (d[1:] >= 0.0))[0]
    return t[i] - d[i] * (t[i + 1] - t[i]) / (d[i + 1] - d[i])


def period_between(res, t0: float, t1: float) -> tuple[float, list[float]]:
    """Mean period of valve1's outlet pressure between `t0` and `t1` (upward crossings of its
    mean there), as the 60-s simulation's metric."""
    sel = (res.time >= t0) & (res.time <= t1)
    y = res[SIGNAL][sel]
    periods = list(np.diff(upward_crossings(res.time[sel], y, float(np.mean(y)))))
    return (float(np.mean(periods)) if periods else float("nan")), periods


def friction(model, scale: float) -> dict[str, float]:
    return {f"{v}.actuator.piston.fric_scale": scale for v in VALVES}


def transient_evidence(model, sim: dict) -> dict:
    """The reference parameters over 240 s: the 60-s period, the returns to the section and
    where the oscillation stops."""
    res = model.simulate(240.0, **sim)
    T60, periods = period_between(res, 30.0, 60.0)
    s = res[SECTION]
    level = float(np.mean(s[(res.time >= 30) & (res.time <= 60)]))
    tc = upward_crossings(res.time, s, level)
    tc = tc[tc > 10.0]
    s2 = res["valve2.actuator.piston.s"]
    lows = [float(np.min(s2[(res.time >= a) & (res.time < b)])) for a, b in zip(tc, tc[1:])]
    steps = np.diff(lows)
    late = res.time >= 200.0
    out = {"period_60s": T60, "periods_30_60": periods, "section_level": level,
           "returns": tc.tolist(), "return_times": np.diff(tc).tolist(),
           "valve2_low_per_period_mm": [1e3 * v for v in lows],
           "growth_of_the_drift": (steps[1:] / steps[:-1]).tolist() if len(steps) > 1 else [],
           "last_return": float(tc[-1]) if len(tc) else None,
           "p1_peak_to_peak_200_240_bar": float(np.ptp(res[SIGNAL][late]) / 1e5)}
    print(f"reference parameters: the 60-s simulation's period {T60:.4f} s; upward returns "
          f"to {SECTION} = {level:.6g} at {np.round(tc, 2).tolist()} s")
    lows_mm = np.round(out["valve2_low_per_period_mm"], 4).tolist()
    print(f"  valve2's lowest piston position per period [mm]: {lows_mm}")
    print(f"  its drift grows by {np.round(out['growth_of_the_drift'], 3).tolist()} per period; "
          f"no return after {out['last_return']:.1f} s, peak-to-peak of the outlet pressure "
          f"over 200-240 s {out['p1_peak_to_peak_200_240_bar']:.2e} bar: a transient")
    return out | {"_res": res}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, default=5, help="cells per pipe (5)")
    ap.add_argument("--fric", type=float, default=1.25, help="friction scale of the cycle")
    ap.add_argument("--transient", type=float, default=120.0, help="transient [s] (120)")
    ap.add_argument("--rtol", type=float, default=1e-8, help="orbit's rtol = atol (1e-8)")
    ap.add_argument("--tol", type=float, default=1e-5, help="accepted residual (1e-5)")
    ap.add_argument("--subspace", type=int, default=8, help="Newton-Picard subspace (8)")
    ap.add_argument("--sensitivities", action="store_true", help="design sensitivities")
    ap.add_argument("--rel-step", type=float, default=0.02, help="their relative step")
    ap.add_argument("--skip-reference", action="store_true",
                    help="skip the 240-s run at the reference parameters")
    ap.add_argument("--out", default="out/oscillation_orbit")
    ap.add_argument("--figures", default="docs/figures")
    args = ap.parse_args(argv)
    out, figs = Path(args.out), Path(args.figures)
    out.mkdir(parents=True, exist_ok=True)
    figs.mkdir(parents=True, exist_ok=True)
    model = acausal.compile(OscillationTestCase, {"n_cells": args.cells})
    P = model.problem
    print(f"{args.cells} cells per pipe: {P.n_x} states, {P.n_z} algebraic variables")
    sim = {"rtol": 1e-5, "atol": 1e-6, "output_interval": 0.01, "chunk_wall_time": None,
           "codegen": True}
    meta: dict = {"cells": args.cells, "n_x": P.n_x}
    ref = None
    if not args.skip_reference:
        t0 = time.perf_counter()
        ev = transient_evidence(model, sim)
        ref = ev.pop("_res")
        meta["reference"] = ev
        print(f"  ({time.perf_counter() - t0:.0f} s)")

    # the sustained cycle at more friction
    params = friction(model, args.fric)
    t0 = time.perf_counter()
    run = model.simulate(args.transient, params=params, **sim)
    T_sim, periods = period_between(run, args.transient - 30.0, args.transient)
    level = float(np.mean(run[SECTION][run.time >= args.transient - 30.0]))
    print(f"\nfriction x{args.fric:g}: simulated period {T_sim:.4f} s over the last 30 s of "
          f"{args.transient:g} s ({time.perf_counter() - t0:.0f} s)")
    t0 = time.perf_counter()
    try:
        po = periodic_orbit(model, T_sim, run, params=params, method="newton_picard",
                            section=(SECTION, level), rtol=args.rtol, atol=args.rtol,
                            tol=args.tol, codegen=True, fd_step=1e-3,
                            n_subspace=args.subspace, n_points=1201, progress=True)
    except OrbitError as err:
        print(f"\nno orbit: {err}")
        return 1
    wall = time.perf_counter() - t0
    mu = po.nontrivial_multipliers
    diff = po.period / T_sim - 1
    print(f"\n{po}\nwall time {wall:.0f} s, {po.stats['returns']} returns")
    print(f"period {po.period:.5f} s against the simulation's {T_sim:.5f} s ({100 * diff:+.3f} %)")
    print("dominant nontrivial Floquet multipliers: " + ", ".join(
        f"{m.real:.4f}{m.imag:+.4f}j" for m in mu))
    amp = peak_to_peak(po.time, po[SIGNAL])
    last = run.time >= run.time[-1] - 30.0
    meta["cycle"] = {
        "fric_scale": args.fric, "simulated_period": T_sim, "simulated_periods": periods,
        "orbit_period": po.period, "relative_difference": diff,
        "multipliers": [[float(m.real), float(m.imag)] for m in mu],
        "stable": po.stable, "iterations": po.iterations, "residual": po.residual,
        "history": po.history, "wall_time": wall, "returns": po.stats["returns"],
        "steps": po.stats["steps"], "orbit_p1_peak_to_peak": amp,
        "sim_p1_peak_to_peak_last_30s": float(np.ptp(run[SIGNAL][last]))}
    figure(ref, run, po, T_sim, args, figs / "oscillation_orbit.png")

    if args.sensitivities:
        meta["sensitivities"] = sensitivities(model, po, params, args, sim)
        (out / "sensitivities.json").write_text(json.dumps(meta["sensitivities"], indent=1))
    (out / "orbit.json").write_text(json.dumps(meta, indent=1, default=float))
    print(f"wrote {out / 'orbit.json'} and {figs / 'oscillation_orbit.png'}")
    return 0 if abs(diff) <= 0.01 else 1


def groups(P) -> dict[str, list[str]]:
    """The parameters of Fig. 9 (friction scale, dead volumes) and Fv, each for both valves."""
    return {"fric_scale": [f"{v}.actuator.piston.fric_scale" for v in VALVES],
            "Fv": [f"{v}.actuator.piston.Fv" for v in VALVES],
            "V0": [f"{v}.actuator.V0_{c}" for v in VALVES for c in "lu"]}


def sensitivities(model, po, params: dict, args, sim: dict) -> dict:
    """Orbit sensitivities against differences of two simulations per parameter."""
    P = model.problem
    g = groups(P)
    t0 = time.perf_counter()
    s = orbit_sensitivities(model, po, g, [SIGNAL], rel_step=args.rel_step, progress=True,
                            n_points=1201)
    wall = time.perf_counter() - t0
    print(f"\norbit sensitivities ({wall:.0f} s):\n{s.to_pandas().T}")
    base = P.parameter_vector(params)
    result: dict = {"rel_step": args.rel_step, "orbit_wall_time": wall, "parameters": {}}
    stop, window = args.transient, 30.0
    for label, names in g.items():
        idx = [P.p_names.index(n) for n in names]
        v = float(base[idx[0]])
        metrics = []
        for sign in (1.0, -1.0):
            p = base.copy()
            p[idx] *= 1.0 + sign * args.rel_step
            res = model.simulate(stop, params=dict(zip(P.p_names, p)), **sim)
            last = res.time >= stop - window
            metrics.append((period_between(res, stop - window, stop)[0],
                            float(np.ptp(res[SIGNAL][last]))))
        dv = 2 * args.rel_step * v
        sim_dT = (metrics[0][0] - metrics[1][0]) / dv
        sim_dA = (metrics[0][1] - metrics[1][1]) / dv
        result["parameters"][label] = {
            "names": names, "value": v,
            "orbit_d_period": s.d_period[label], "sweep_d_period": sim_dT,
            "orbit_d_amplitude": s.d_amplitude[SIGNAL][label], "sweep_d_amplitude": sim_dA,
            "orbit_rel_d_amplitude": v / s.amplitude[SIGNAL] * s.d_amplitude[SIGNAL][label],
            "orbit_rel_d_period": v / s.period * s.d_period[label]}
        print(f"{label} ({v:g}): d(period) orbit {s.d_period[label]:.4g}, sweep {sim_dT:.4g}; "
              f"d(amplitude) orbit {s.d_amplitude[SIGNAL][label]:.4g}, sweep {sim_dA:.4g} "
              "Pa per unit")
    return result


def figure(ref, run, po, T_sim: float, args, path: Path) -> None:
    try:
        from _plotting import pyplot
    except ImportError:
        return
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    a0, a1, a2, a3 = axes.ravel()
    if ref is not None:
        a0.plot(ref.time, ref[SIGNAL] / 1e5, lw=0.8)
        a0.axvspan(30, 60, color="0.9", label="the 60-s run's window")
        a0.set(xlabel="time [s]", ylabel="valve1 outlet [bar]",
               title="reference parameters: a transient that stops")
        a0.legend(fontsize=8)
    # the simulation's last period from its last upward crossing of the section level
    level = po.orbit[SECTION][0]
    tc = upward_crossings(run.time, run[SECTION], level)
    t_a = tc[-2] if len(tc) > 1 else run.time[-1] - po.period
    sel = (run.time >= t_a) & (run.time <= t_a + po.period)
    for ax, name, k, unit in ((a1, SIGNAL, 1e-5, "valve1 outlet [bar]"),
                              (a2, SECTION, 1e3, "valve1 piston s [mm]")):
        ax.plot(run.time[sel] - t_a, k * run[name][sel], lw=3, alpha=0.45,
                label=f"simulation, friction x{args.fric:g} (period {T_sim:.3f} s)")
        ax.plot(po.time, k * po[name], "k--", lw=1,
                label=f"periodic orbit (period {po.period:.3f} s)")
        ax.set(xlabel="time from the section crossing [s]", ylabel=unit)
    a1.legend(fontsize=8)
    a1.set_title("the cycle: orbit over the simulated period")
    mu = po.nontrivial_multipliers
    th = np.linspace(0, 2 * np.pi, 200)
    a3.plot(np.cos(th), np.sin(th), "0.6", lw=0.8)
    a3.plot(mu.real, mu.imag, "o", color="C3", ms=6, mfc="none", zorder=3,
            label="dominant nontrivial (4 thermal modes near 1)")
    a3.plot([1.0], [0.0], "k+", ms=10, label="trivial")
    a3.set(aspect="equal", xlabel="Re", ylabel="Im", xlim=(-1.15, 1.15), ylim=(-1.15, 1.15),
           title="Floquet multipliers (unit circle)")
    a3.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
