"""The two-valve oscillation test case of the SRPV paper (Section 3, Figures 7 and 8).

Inlet reservoir at 3 bar → pipe P1 → ``valve1`` (regulating to 2 bar) → P2 → P3 → ``valve2``
(regulating to 1 bar) → P4 → quadratic outlet resistance normalised to 10 m/s at 1 bar.
Four pipes of 20 m and Ø0.1 m (0.63 m³ in all), 10 finite volumes each (Roe fluxes). Each
valve is a :class:`~acausal.components.srpv.SelfRegulatingValve` with a pneumatic actuator: its
reducers are supplied from the last cell of the upstream pipe (``tap_b``) and its sensing
line taps the first cell of the downstream pipe (``tap_a``). Parameters and the initial
state are those of srpv-physics.md §3: pipes at the stage pressures (3, 2, 2, 1 bar) at
rest, lower chambers at the targets, upper chambers and pilots at the set pressures
(2.194 and 1.116 bar, from the force balance at the design angles 16.9° and 18.8°), both
valves 3° more open than the design angle.

Run::

    python examples/oscillation_test_case.py [--out DIR] [--stop-time T] [--quick]
                                             [--solver S] [--cells N]

It compiles once, prints the statistics of the whole system, of each valve body and of each
actuator, simulates (default 60 s, IDAS, rtol 1e-5, atol 1e-6, output every 10 ms), and
reports the final frequency and amplitude of valve1's outlet pressure (the paper's metric:
peak-to-peak amplitude, mean and period over the last 30 s; the periods are the intervals
between like zero crossings, upward and downward, of the mean-removed signal), the same
metric at 25 s, the mean outlet pressures, and how long each piston sticks at its outermost
deflections in each period. It writes
``oscillation.csv``, ``metrics.json`` and the PNG plots ``pressures.png``, ``pistons.png``,
``valve_angles.png`` and ``friction.png`` into ``--out`` (default ``out/oscillation``).

``--quick`` uses 5 cells per pipe instead of 10 (same 60 s; the reference found the same
cycle with 5, 10 and 20 cells within ±2 %, here the period agrees to 0.1 %). The whole
script then takes about 10-15 s; the full form about 15-25 s.

Result with the reference parameters (10 cells, IDAS): a stick-slip oscillation of both
valves (over the 60 s run; it is a long transient that dies out near 100 s, see
docs/analysis.md) with period 8.98 s (five periods over the last 30 s within 3.7 %), valve1 outlet
1.81-2.18 bar (peak-to-peak 0.36 bar, mean 2.019 bar), valve2 mean 0.992 bar, valve1 disc
14.7-18.7°, valve2 disc 17.3-20.0°, friction swinging ±39 N, both pistons stuck for 35-55 %
of each period at each extreme (srpv-physics.md §4: period ≈ 8.8 s, 1.82-2.18 bar,
14.9-18.9° and 17.4-20.3°). The reducers' pilot lag is 1 ms here (``TAU_PILOT``): the
checked set had none, and the library's 20 ms lengthens the period to 11.2 s.

Solvers: IDAS converges at rtol 1e-5/atol 1e-6 (at 1e-7/1e-9 the period and amplitude
agree to 0.1 %).
Absolute tolerances are per unit of each state's ``nominal`` (pressures 1e5 Pa, bristle
deflection 1e-5 m, ...). Before that scaling CVODES needed ``--atol 1e-10``: one absolute
tolerance for all states left the small ones (bristle, piston position and velocity)
uncontrolled and the trajectory left for another attractor after about 5 s. With it, CVODES
matches the IDAS cycle at atol = rtol·1e-2 (``examples/solver_sensitivity.py``), at about
24 times the cost of IDAS; scipy's BDF, LSODA and Radau match it too, at 11-23 times.

The model is also available to the command line tools::

    acausal stats examples/oscillation_test_case.py:OscillationTestCase \\
        --component valve1.actuator
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

import acausal
from acausal import Model, StructuralParameter, connect
from acausal.components.srpv import (
    Pipe,
    PressureBoundary,
    QuadraticOutlet,
    SelfRegulatingValve,
    design_set_pressure,
    laws,
)

# --------------------------------------------------------------------------------------------
# parameters (srpv-physics.md §3)
# --------------------------------------------------------------------------------------------

P_IN, T_IN = 3e5, 293.15                 # inlet reservoir
P_TARGET1, P_TARGET2 = 2e5, 1e5          # regulated downstream pressures
ALPHA_DESIGN1, ALPHA_DESIGN2 = 16.9, 18.8  # design angles α* [deg] at 0.0934 kg/s
ALPHA_OFFSET = 3.0                       # initial state: 3° more open than α*
P_SET1 = design_set_pressure(P_TARGET1, ALPHA_DESIGN1, P_IN - P_TARGET1)  # 2.194e5 Pa
P_SET2 = design_set_pressure(P_TARGET2, ALPHA_DESIGN2, P_TARGET1 - P_TARGET2)  # 1.116e5 Pa
PIPE_LENGTH, PIPE_DIAMETER, DARCY = 20.0, 0.1, 0.02
# pilot lag of the reducers (the tenth actuator state): 1 ms, the no-lag limit of the checked
# set (srpv-physics.md §4 simulated without it). The library default of 20 ms [E] lengthens
# the cycle to 11.2 s (period 9.12 s at 0.1 ms and 1 ms, 9.5 s at 5 ms).
TAU_PILOT = 1e-3
N_CELLS = 10

VALVES = ("valve1", "valve2")
TARGETS = {"valve1": P_TARGET1, "valve2": P_TARGET2}


class OscillationTestCase(Model):
    """Two SRPVs in line (the paper's Figure 7, topology of srpv-physics.md §2.1).

    ``source → P1 → valve1 → P2 → P3 → valve2 → P4 → outlet``; P2 and P3 are joined directly
    (P3 starts with a ``"face"`` end), so 40 m of pipe lie between the valves. ``valve1``
    takes its reducer supply from P1's last cell and senses P2's first cell; ``valve2``
    likewise with P3 and P4.

    Results: ``valve1.port_b.p`` and ``valve2.port_b.p`` are the outlet pressures,
    ``valveK.actuator.piston.s``/``.v`` the piston positions and velocities,
    ``valveK.body.alpha_deg`` the disc angles.

    Structural parameters
        ``n_cells`` (10): finite volumes per pipe.
    """

    n_cells = StructuralParameter(N_CELLS, type=int, description="cells per pipe")

    source = PressureBoundary(p0=P_IN, T0=T_IN, D=PIPE_DIAMETER)
    P1 = Pipe(n=lambda m: m.n_cells, L=PIPE_LENGTH, D=PIPE_DIAMETER, f_D=DARCY, p_start=3e5)
    valve1 = SelfRegulatingValve(
        p_target=P_TARGET1, p_set=P_SET1, alpha_start=ALPHA_DESIGN1 + ALPHA_OFFSET,
        p_lower_start=P_TARGET1, p_upper_start=P_SET1, body={"D": PIPE_DIAMETER},
        actuator={"reducers": {"tau": TAU_PILOT}})
    P2 = Pipe(n=lambda m: m.n_cells, L=PIPE_LENGTH, D=PIPE_DIAMETER, f_D=DARCY, p_start=2e5)
    P3 = Pipe(n=lambda m: m.n_cells, L=PIPE_LENGTH, D=PIPE_DIAMETER, f_D=DARCY, p_start=2e5,
              port_a_type="face")
    valve2 = SelfRegulatingValve(
        p_target=P_TARGET2, p_set=P_SET2, alpha_start=ALPHA_DESIGN2 + ALPHA_OFFSET,
        p_lower_start=P_TARGET2, p_upper_start=P_SET2, body={"D": PIPE_DIAMETER},
        actuator={"reducers": {"tau": TAU_PILOT}})
    P4 = Pipe(n=lambda m: m.n_cells, L=PIPE_LENGTH, D=PIPE_DIAMETER, f_D=DARCY, p_start=1e5)
    outlet = QuadraticOutlet(p_nom=1e5, u_nom=10.0, D=PIPE_DIAMETER)

    def equations(self):
        yield connect(self.source.port, self.P1.port_a)
        yield connect(self.P1.port_b, self.valve1.port_a)
        yield connect(self.valve1.port_b, self.P2.port_a)
        yield connect(self.P2.port_b, self.P3.port_a)
        yield connect(self.P3.port_b, self.valve2.port_a)
        yield connect(self.valve2.port_b, self.P4.port_a)
        yield connect(self.P4.port_b, self.outlet.port)
        yield connect(self.P1.tap_b, self.valve1.supply)
        yield connect(self.P2.tap_a, self.valve1.sensing)
        yield connect(self.P3.tap_b, self.valve2.supply)
        yield connect(self.P4.tap_a, self.valve2.sensing)


# --------------------------------------------------------------------------------------------
# analysis of the cycle
# --------------------------------------------------------------------------------------------


@dataclass
class CycleMetrics:
    """Amplitude (over one window) and period (over another) at the end of a signal."""

    window: tuple[float, float]                # amplitude and mean window [s]
    period_window: tuple[float, float]         # window of the zero crossings [s]
    mean: float
    peak_to_peak: float
    relative_amplitude: float                  # peak-to-peak / mean
    periods: list[float] = field(default_factory=list)
    period: float = math.nan                   # mean of `periods`
    frequency: float = math.nan                # 1 / period
    period_spread: float = math.nan            # (max - min) / mean of `periods`


def _crossings(t: np.ndarray, d: np.ndarray, rising: bool) -> np.ndarray:
    """Times where ``d`` crosses zero upwards (or downwards), linearly interpolated;
    crossings closer than a tenth of the median interval are merged (noise at the mean)."""
    i = np.nonzero((d[:-1] < 0.0) & (d[1:] >= 0.0) if rising else
                   (d[:-1] > 0.0) & (d[1:] <= 0.0))[0]
    c = t[i] - d[i] * (t[i + 1] - t[i]) / (d[i + 1] - d[i])
    if c.size > 2:
        gaps = np.diff(c)
        c = c[np.concatenate([[True], gaps > 0.1 * np.median(gaps)])]
    return c


def cycle_metrics(t: np.ndarray, y: np.ndarray, window: float,
                  period_window: float | None = None) -> CycleMetrics:
    """Peak-to-peak amplitude of ``y`` over the last ``window`` seconds, and its period.

    The periods are the intervals between successive upward and between successive
    downward zero crossings of the mean-removed signal (each a whole period; the mean is
    that of the amplitude window), taken over the last ``period_window`` seconds (default:
    ``window``) and listed in the order they end. Using both kinds of crossing, a window of
    3.3 periods always holds at least three measured periods, whatever the phase.
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    sel = t >= t[-1] - window
    ts, ys = t[sel], y[sel]
    mean = float(np.mean(ys)) if ts.size < 2 else float(np.trapezoid(ys, ts) / (ts[-1] - ts[0]))
    ptp = float(np.ptp(ys))
    psel = t >= t[-1] - (window if period_window is None else period_window)
    tp, d = t[psel], y[psel] - mean
    ends = []
    for rising in (True, False):
        c = _crossings(tp, d, rising)
        ends += [(float(b), float(b - a)) for a, b in zip(c[:-1], c[1:])]
    periods = [p for _, p in sorted(ends)]
    m = CycleMetrics(window=(float(ts[0]), float(ts[-1])),
                     period_window=(float(tp[0]), float(tp[-1])), mean=mean, peak_to_peak=ptp,
                     relative_amplitude=ptp / abs(mean) if mean else math.nan, periods=periods)
    if periods:
        m.period = float(np.mean(periods))
        m.frequency = 1.0 / m.period
        m.period_spread = float((max(periods) - min(periods)) / m.period)
    return m


def sticking_fractions(t: np.ndarray, s: np.ndarray, v: np.ndarray, window: float,
                       v_stick: float = 2e-4, edge: float = 0.2) -> dict[str, float]:
    """How long the piston rests near its outermost deflections, over the last ``window``.

    A sample counts as *stuck at an extreme* when ``|v| < v_stick`` and the position lies in
    the outer ``edge`` fraction of the range swept in the window (at its top or bottom).
    Returns the fractions of time stuck at the top, at the bottom, and stuck anywhere.
    """
    sel = t >= t[-1] - window
    ts, ss, vs = t[sel], s[sel], v[sel]
    lo, hi = float(np.min(ss)), float(np.max(ss))
    span = max(hi - lo, 1e-12)
    still = np.abs(vs) < v_stick
    top = still & (ss > hi - edge * span)
    bottom = still & (ss < lo + edge * span)
    dt = np.gradient(ts)
    total = float(np.sum(dt))
    return {"top": float(np.sum(dt[top]) / total), "bottom": float(np.sum(dt[bottom]) / total),
            "still": float(np.sum(dt[still]) / total), "stroke_mm": 1e3 * span}


def stuck_in_each_period(t: np.ndarray, s: np.ndarray, v: np.ndarray, window: float,
                         period: float, v_stick: float = 2e-4, edge: float = 0.2
                         ) -> list[tuple[float, float]]:
    """Per period of the last ``window``: fraction of time stuck at the top and bottom."""
    out = []
    t_end = t[-1]
    k = int(window // period)
    for j in range(k):
        a, b = t_end - (j + 1) * period, t_end - j * period
        sel = (t >= a) & (t <= b)
        if np.count_nonzero(sel) < 10:
            continue
        f = sticking_fractions(t[sel], s[sel], v[sel], b - a, v_stick, edge)
        out.append((f["top"], f["bottom"]))
    return out[::-1]


# --------------------------------------------------------------------------------------------
# the script
# --------------------------------------------------------------------------------------------

PLOT_SIGNALS = {
    "pressures": ["valve1.port_a.p", "valve1.port_b.p", "valve2.port_a.p", "valve2.port_b.p"],
    "pistons": ["valve1.actuator.piston.s", "valve2.actuator.piston.s",
                "valve1.actuator.piston.v", "valve2.actuator.piston.v"],
    "valve_angles": ["valve1.body.alpha_deg", "valve2.body.alpha_deg"],
}


def print_statistics(m: acausal.CompiledModel) -> dict[str, dict]:
    """Print the statistics of the whole system and per valve body and actuator."""
    st = m.statistics
    print(st)
    out = {"system": _stat_summary(st)}
    for valve in VALVES:
        for part in ("body", "actuator"):
            sub = st.for_component(f"{valve}.{part}")
            out[f"{valve}.{part}"] = _stat_summary(sub)
            print(f"\n{valve}.{part}: {sub.states} states, {sub.time_varying} time-varying "
                  f"variables, nonlinear systems {sub.nonlinear_systems} -> torn "
                  f"{sub.nonlinear_systems_torn}, linear systems {sub.linear_systems} -> "
                  f"torn {sub.linear_systems_torn}")
            if part == "actuator":
                print(f"  states: {', '.join(n.split('.actuator.')[1] for n in sub.state_names)}")
    print("\n(paper, per valve: 0 states and 21 time-varying variables; per actuator: 10 "
          "states, 161 time-varying variables, one nonlinear system of size 3)")
    return out


def _stat_summary(st) -> dict:
    return {"states": st.states, "time_varying": st.time_varying,
            "nonlinear_systems": st.nonlinear_systems,
            "nonlinear_systems_torn": st.nonlinear_systems_torn,
            "linear_systems": st.linear_systems, "linear_systems_torn": st.linear_systems_torn}


def write_plots(res, out: Path, t0: float = 0.0) -> list[Path]:
    """PNG plots: pressures, piston positions and velocities, valve angles, friction."""
    from _plotting import pyplot

    plt = pyplot()

    t = res.time
    files = []
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for name, label in zip(PLOT_SIGNALS["pressures"],
                           ["valve1 inlet", "valve1 outlet", "valve2 inlet", "valve2 outlet"]):
        ax.plot(t, res[name] / 1e5, label=label)
    for p in (P_TARGET1, P_TARGET2):
        ax.axhline(p / 1e5, color="0.6", lw=0.8, ls="--")
    ax.set(xlabel="time [s]", ylabel="pressure [bar]", title="Pressures up- and downstream")
    ax.legend(ncol=2, fontsize=8)
    ax.grid(alpha=0.3)
    files.append(out / "pressures.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for valve in VALVES:
        a1.plot(t, 1e3 * res[f"{valve}.actuator.piston.s"], label=valve)
        a2.plot(t, 1e3 * res[f"{valve}.actuator.piston.v"], label=valve)
    a1.set(ylabel="piston position s [mm]", title="Pistons (s up = closing)")
    a2.set(xlabel="time [s]", ylabel="piston velocity v [mm/s]")
    for a in (a1, a2):
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    files.append(out / "pistons.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 4))
    for valve in VALVES:
        ax.plot(t, res[f"{valve}.body.alpha_deg"], label=valve)
    ax.set(xlabel="time [s]", ylabel="disc angle α [deg] (0 = closed)", title="Valve angles")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    files.append(out / "valve_angles.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    sel = t >= t0
    for ax, valve in zip(axes, VALVES):
        v = res[f"{valve}.actuator.piston.v"][sel]
        f = res[f"{valve}.actuator.piston.F_fric"][sel]
        ax.plot(1e3 * v, f, lw=0.8, marker=".", ms=2, label=f"trajectory after {t0:g} s")
        vv = np.linspace(-1.1, 1.1, 441) * max(np.max(np.abs(v)), 1e-3)
        par = {k.rsplit(".", 1)[1]: val for k, val in res.params.items()
               if k.startswith(f"{valve}.actuator.piston.")}
        fs, fc = par["fric_scale"] * par["Fs"], par["fric_scale"] * par["Fc"]
        vs, fv = par["vs"], par["Fv"]
        ax.plot(1e3 * vv, laws.stribeck(vv, fs, fc, vs, fv), "k--", lw=0.8,
                label="Stribeck curve (steady sliding)")
        ax.set(xlabel="piston velocity [mm/s]", title=f"{valve}: LuGre friction")
        ax.legend(fontsize=7, loc="lower right")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("friction force [N]")
    files.append(out / "friction.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return files


def analyse(res, window: float, settle: float, metric_time: float | None = 25.0) -> dict:
    """Cycle metrics of both valves: amplitude over the last ``window`` seconds, periods and
    sticking over the established cycle (after ``settle`` seconds), and the paper's metric at
    ``metric_time`` (amplitude over the 10 s and period over the 20 s before it)."""
    t = res.time
    period_window = t[-1] - settle
    report: dict = {"window": window, "settle": settle}
    for valve in VALVES:
        p = res[f"{valve}.port_b.p"]
        m = cycle_metrics(t, p, window, period_window)
        s, v = res[f"{valve}.actuator.piston.s"], res[f"{valve}.actuator.piston.v"]
        stick = sticking_fractions(t, s, v, period_window)
        per = (stuck_in_each_period(t, s, v, period_window, m.period)
               if math.isfinite(m.period) else [])
        alpha = res[f"{valve}.body.alpha_deg"][t >= t[-1] - window]
        report[valve] = {"outlet": asdict(m), "sticking": stick, "stuck_per_period": per,
                         "alpha_range_deg": [float(alpha.min()), float(alpha.max())],
                         "target": TARGETS[valve]}
    if metric_time is not None and t[-1] >= metric_time - 1e-9:
        k = t <= metric_time + 1e-9
        m25 = cycle_metrics(t[k], res["valve1.port_b.p"][k], 10.0, 20.0)
        report["metric_at_25s"] = asdict(m25)
    return report


def print_analysis(rep: dict) -> None:
    """Print what :func:`analyse` found."""
    w = rep["window"]
    for valve in VALVES:
        r = rep[valve]
        m = r["outlet"]
        lo, hi = r["alpha_range_deg"]
        print(f"{valve} outlet pressure over the last {w:g} s: mean {m['mean'] / 1e5:.4f} bar "
              f"(target {r['target'] / 1e5:g} bar, {100 * (m['mean'] / r['target'] - 1):+.1f} %), "
              f"peak-to-peak {m['peak_to_peak'] / 1e5:.4f} bar "
              f"({100 * m['relative_amplitude']:.1f} % of the mean)")
        a, b = m["period_window"]
        if math.isfinite(m["period"]):
            print(f"  period {m['period']:.3f} s (frequency {m['frequency']:.4f} Hz) from "
                  f"{len(m['periods'])} periods in {a:.0f}-{b:.0f} s "
                  f"{[round(p, 3) for p in m['periods']]}, spread {100 * m['period_spread']:.1f} %")
        else:
            print(f"  no period found in {a:.0f}-{b:.0f} s (no oscillation)")
        st = r["sticking"]
        print(f"  disc angle {lo:.2f} … {hi:.2f} deg; piston stroke {st['stroke_mm']:.2f} mm, "
              f"stuck (|v| < 0.2 mm/s) at the top {100 * st['top']:.0f} % and at the bottom "
              f"{100 * st['bottom']:.0f} % of the time after {rep['settle']:g} s")
        per = r["stuck_per_period"]
        if per:
            print("  stuck per period (top/bottom): " + ", ".join(
                f"{100 * x:.0f}/{100 * y:.0f} %" for x, y in per))
    if "metric_at_25s" in rep:
        m = rep["metric_at_25s"]
        print(f"paper metric at 25 s (valve1 outlet): amplitude (peak-to-peak over "
              f"{m['window'][0]:.0f}-{m['window'][1]:.0f} s) {m['peak_to_peak'] / 1e5:.4f} bar, "
              f"frequency {m['frequency']:.4f} Hz (period {m['period']:.2f} s, zero crossings "
              f"in {m['period_window'][0]:.0f}-{m['period_window'][1]:.0f} s)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/oscillation", help="output folder")
    ap.add_argument("--stop-time", type=float, default=60.0, help="simulated time [s] (60)")
    ap.add_argument("--quick", action="store_true", help="short form: 5 cells per pipe")
    ap.add_argument("--solver", default="idas",
                    help="idas (default), cvodes, BDF, Radau, LSODA")
    ap.add_argument("--cells", type=int, default=None, help="cells per pipe (10; --quick 5)")
    ap.add_argument("--rtol", type=float, default=1e-5)
    ap.add_argument("--atol", type=float, default=1e-6)
    ap.add_argument("--window", type=float, default=30.0,
                    help="amplitude window at the end [s] (30)")
    ap.add_argument("--settle", type=float, default=30.0,
                    help="the cycle is judged (periods, sticking) after this time [s] (30)")
    args = ap.parse_args(argv)
    stop = args.stop_time
    cells = args.cells if args.cells is not None else (5 if args.quick else N_CELLS)
    window = min(args.window, stop / 2)
    settle = min(args.settle, stop / 2)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    print(f"Oscillation test case: {cells} cells per pipe, {stop:g} s, solver {args.solver}, "
          f"rtol {args.rtol:g}, atol {args.atol:g}")
    print(f"set pressures: valve1 {P_SET1:.0f} Pa, valve2 {P_SET2:.0f} Pa")
    t0 = time.perf_counter()
    model = acausal.compile(OscillationTestCase, {"n_cells": cells})
    t_compile = time.perf_counter() - t0
    print(f"compiled in {t_compile:.1f} s\n")
    stats = print_statistics(model)

    t0 = time.perf_counter()
    # one integrator call (chunk_wall_time=None): chunk boundaries restart the integrator
    # at wall-time-dependent points, and this stick-slip cycle is sensitive to them
    res = model.simulate(stop, solver=args.solver, rtol=args.rtol, atol=args.atol,
                         output_interval=0.01, chunk_wall_time=None)
    t_sim = time.perf_counter() - t0
    print(f"\nsimulated {stop:g} s in {t_sim:.1f} s wall time ({res.stats.get('steps')} steps)")

    rep = analyse(res, window, settle)
    print_analysis(rep)
    m1 = rep["valve1"]["outlet"]
    print(f"\nFINAL valve1 outlet: frequency {m1['frequency']:.4f} Hz, amplitude "
          f"(peak-to-peak) {m1['peak_to_peak']:.0f} Pa, mean {m1['mean']:.0f} Pa; valve2 mean "
          f"{rep['valve2']['outlet']['mean']:.0f} Pa")

    names = sorted({n for group in PLOT_SIGNALS.values() for n in group} | {
        f"{v}.actuator.{k}" for v in VALVES for k in (
            "piston.F_fric", "piston.z", "lower.p", "upper.p", "lower.T", "upper.T",
            "reducers.pilot.p_pilot", "piston_mass.T", "wall_mass.T")} | {
        f"{v}.body.m_flow" for v in VALVES})
    res.to_pandas(names).to_csv(out / "oscillation.csv")
    files = [out / "oscillation.csv"] + write_plots(res, out, t0=settle)
    meta = {"cells": cells, "stop_time": stop, "solver": args.solver, "rtol": args.rtol,
            "atol": args.atol, "compile_time": t_compile, "simulation_time": t_sim,
            "solver_stats": {k: v for k, v in res.stats.items()
                             if isinstance(v, (int, float, str))},
            "statistics": stats, "analysis": rep}
    (out / "metrics.json").write_text(json.dumps(meta, indent=1, default=float))
    files.append(out / "metrics.json")
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
