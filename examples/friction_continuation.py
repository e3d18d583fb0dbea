"""Fig. 12's static-friction sweep redone as a continuation of the two-valve cycle (issue 18).

The two-valve test case (5 cells per pipe, 80 states, as ``examples/oscillation_orbit.py``)
with the static friction ``Fs`` of both pistons set to one value (``Fc`` and the rest at the
reference; ``fric_scale`` 1):

1. **Cycle branch.** At ``Fs = --start`` (default 50 N, 1.25 times the reference 40 N) a
   120-s simulation ends on a sustained cycle; :func:`acausal.analysis.periodic_orbit`
   (``method="newton_picard"``, section ``valve1.actuator.piston.s`` = its mean over the
   last 30 s, crossed upwards) converges it, and
   :func:`acausal.analysis.continuation_orbits.follow_orbit_newton_picard` follows it down
   towards ``--stop`` (default 30 N, below the reference 40 N) with a secant predictor and
   step halving (first step ``--step``, default 2.5 N; smallest ``--step / 8``). Each orbit records
   the period, the amplitude (peak-to-peak of valve1's outlet pressure) and the dominant
   Floquet multipliers with the states carrying their eigenvectors (the four slow thermal
   modes near 0.99 on the piston-mass and wall-mass temperatures are told apart that way).
2. **Equilibrium branch.** The rest state of a run that comes to a stop (the reference
   parameters, ``--rest`` 200 s: the 9-s oscillation dies out near 80 s) is a *stuck*
   equilibrium: both pistons at rest, the bristles carrying the net force. It is corrected by
   Gauss-Newton at each ``Fs`` of the branch, with its eigenvalues on both sides of the
   ``|v|`` kink (each piston's velocity at +-1e-12 m/s), and
   ``acausal.continuation(kind="equilibrium")`` is tried on ``valve1.actuator.piston.Fs``
   from it (see ``docs/continuation.md``, "Fig. 12 as a continuation", for what that
   shows: LuGre's stuck equilibria are not isolated, and ``Fs`` enters neither them nor
   their linearization; they hold while the bristle force is below the breakaway force).

Run::

    python examples/friction_continuation.py [--start 50] [--stop 30] [--step 2.5]
                                             [--max-points 10] [--out DIR] [--figures DIR]

Writes ``continuation.json`` into ``--out`` (default ``out/friction_continuation``) and the
figure ``fig12_continuation.png`` into ``--figures`` (default ``docs/figures``). Each orbit
costs 1-4 minutes (80-290 returns of about half a second each), the whole run 9-11 minutes
(measured: the branch is stable to a period doubling near 42.2 N, unstable below, and ends
abruptly between 39.4 and 39.7 N; docs/continuation.md). There is no quick form: one orbit of
this model takes longer than a test may (the method's test is the Bautin model's fold of
cycles in tests/test_continuation_orbits.py). ``--replot`` redraws the
figure from ``continuation.json``.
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
from acausal.analysis.continuation_orbits import follow_orbit_newton_picard
from acausal.errors import AcausalError

SIGNAL = "valve1.port_b.p"
SECTION = "valve1.actuator.piston.s"
VALVES = ("valve1", "valve2")
FS = [f"{v}.actuator.piston.Fs" for v in VALVES]
SLOW = ("piston_mass.T", "wall_mass.T")
SIM = {"rtol": 1e-5, "atol": 1e-6, "output_interval": 0.01, "chunk_wall_time": None,
       "codegen": True}


def cplx(m: complex) -> list[float]:
    return [float(np.real(m)), float(np.imag(m))]


def cycle_branch(model, args) -> dict:
    """The start orbit at ``--start`` and its branch towards ``--stop``."""
    params = {n: args.start for n in FS}
    t0 = time.perf_counter()
    run = model.simulate(args.transient, params=params, **SIM)
    last = run.time >= args.transient - 30.0
    level = float(np.mean(run[SECTION][last]))
    y = run[SIGNAL][last] - np.mean(run[SIGNAL][last])
    t = run.time[last]
    i = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    T_sim = float(np.mean(np.diff(t[i])))
    print(f"Fs = {args.start:g} N: simulated period {T_sim:.4f} s, peak-to-peak "
          f"{np.ptp(run[SIGNAL][last]) / 1e5:.4f} bar over the last 30 s of "
          f"{args.transient:g} s ({time.perf_counter() - t0:.0f} s)", flush=True)
    opts = {"rtol": 1e-8, "atol": 1e-8, "tol": 1e-5, "fd_step": 1e-3, "n_subspace": 8,
            "codegen": True, "n_points": 1201}
    po = periodic_orbit(model, T_sim, run, params=params, method="newton_picard",
                        section=(SECTION, level), max_iter=12, **opts)
    print(f"start orbit: {po}", flush=True)
    br = follow_orbit_newton_picard(
        model, FS, args.stop, po, signal=SIGNAL, section=(SECTION, level), params=params,
        step=args.step, max_points=args.max_points, slow_patterns=SLOW, progress=True,
        max_iter=args.max_iter, **opts)
    print(f"branch: {br.message}", flush=True)
    return {
        "start": args.start, "stop": args.stop, "step": args.step, "section": [SECTION, level],
        "simulated_period": T_sim, "orbit_options": opts | {"max_iter": args.max_iter},
        "message": br.message,
        "failures": [{"Fs": v, "error": e[:400]} for v, e in br.failures],
        "points": [{"Fs": q.value, "period": q.period, "amplitude_Pa": q.amplitude,
                    "stable": q.stable, "residual": q.residual, "iterations": q.iterations,
                    "returns": q.returns, "wall_time": q.wall_time, "x0": q.orbit.x0,
                    "multipliers": [cplx(m) for m in q.multipliers],
                    "modes": [{"multiplier": cplx(m["multiplier"]), "kind": m["kind"],
                               "states": m["states"], "weights": m["weights"]}
                              for m in q.modes]} for q in br.points]}


def equilibrium_branch(model, values: list[float], args) -> dict:
    """The stuck rest state of the reference run, corrected and analysed at each Fs."""
    from acausal.analysis.continuation_engine import EquilibriumSystem

    P = model.problem
    t0 = time.perf_counter()
    run = model.simulate(args.rest, **SIM)
    late = run.time >= args.rest - 20.0
    ptp_late = float(np.ptp(run[SIGNAL][late]))
    print(f"reference run: peak-to-peak over the last 20 s {ptp_late:.3g} Pa "
          f"({time.perf_counter() - t0:.0f} s)", flush=True)
    x = np.array([run[n][-1] for n in P.x_names])
    z = np.array([run[n][-1] for n in P.z_names]) if P.n_z else np.zeros(0)
    k = P.p_names.index(FS[0])
    out: dict = {"reference_run_ptp_last_20s_Pa": ptp_late, "rest_run": args.rest,
                 "points": []}
    start40 = run
    for fs in values:
        sysm = EquilibriumSystem(P, k, P.parameter_vector({n: fs for n in FS}), 1.0)
        u = sysm.pack(x, z, fs)
        for _ in range(30):   # Gauss-Newton (lstsq: the stuck equilibria are a family)
            ev = sysm.evaluate(u)
            G, J, Jw = ev
            if np.max(np.abs(G)) < 1e-10:
                break
            du = np.linalg.lstsq(J[:, :-1], -G, rcond=1e-12)[0]
            u[:-1] += du
        G, J, Jw = sysm.evaluate(u)
        xe, ze, _ = sysm.unpack(u)
        rank = int(np.linalg.matrix_rank(J[:, :-1], tol=1e-9 * np.max(np.abs(J))))
        # |v| has a kink at the stuck state: linearize on each side of it (each piston's
        # velocity at +-1e-12 m/s, which changes the residual by nothing)
        iv = [P.x_names.index(f"{v}.actuator.piston.v") for v in VALVES]
        sides = {}
        for s1 in (1.0, -1.0):
            for s2 in (1.0, -1.0):
                xs = xe.copy()
                xs[iv[0]], xs[iv[1]] = s1 * 1e-12, s2 * 1e-12
                _G, _J, Jws = sysm.evaluate(sysm.pack(xs, ze, fs))
                eig = np.linalg.eigvals(sysm.ode_jacobian(Jws))
                big = eig[np.abs(eig) > 1e-6]
                sides[f"{s1:+.0f}{s2:+.0f}"] = float(np.max(big.real))
        loads = {}
        for v in VALVES:
            zb = xe[P.x_names.index(f"{v}.actuator.piston.z")]
            s0 = float(model.parameters[f"{v}.actuator.piston.sigma0"])
            loads[v] = {"bristle_force_N": float(s0 * zb), "margin": float(abs(s0 * zb) / fs),
                        "s_mm": 1e3 * float(xe[P.x_names.index(f"{v}.actuator.piston.s")])}
        row = {"Fs": fs, "residual": float(np.max(np.abs(G))),
               "rank_deficiency": int(J.shape[0] - rank),
               "max_real_eig_by_side": sides, "max_real_eig": max(sides.values()),
               "loads": loads, "p1_bar_at_rest": float(run[SIGNAL][-1] / 1e5)}
        if fs == 40.0:
            start40 = dict(zip(P.x_names + P.z_names, map(float, np.r_[xe, ze])))
        out["points"].append(row)
        print(f"equilibrium at Fs = {fs:g}: residual {row['residual']:.2e}, rank deficiency "
              f"{row['rank_deficiency']}, largest real part of the nonzero eigenvalues by "
              f"side of the kink {sides} 1/s, bristle loads "
              + ", ".join(f"{v} {d['bristle_force_N']:.1f} N ({d['margin']:.2f} Fs)"
                          for v, d in loads.items()), flush=True)
    try:
        r = acausal.continuation(model, FS[0], (min(values), max(values)), start=start40,
                                 kind="equilibrium", params={FS[1]: 40.0}, max_steps=40)
        out["engine"] = {"points": len(r), "message": r.message,
                         "stable": [bool(s) for s in r.stable]}
    except AcausalError as err:
        out["engine"] = {"error": f"{type(err).__name__}: {err}"[:600]}
    print(f"acausal.continuation(kind='equilibrium'): {out['engine']}", flush=True)
    return out


def leading(p: dict) -> complex:
    """The largest non-slow multiplier of a branch point (json form)."""
    other = [m for m in p["modes"] if m["kind"] != "slow"]
    return complex(*other[0]["multiplier"]) if other else complex("nan")


def period_doubling(data: dict) -> float | None:
    """Fs where the leading real multiplier crosses -1 between two branch points (linear
    interpolation in Fs; None without a crossing)."""
    pts = data["cycle"]["points"]
    for a, b in zip(pts, pts[1:]):
        ma, mb = leading(a).real, leading(b).real
        if (ma + 1) * (mb + 1) < 0:
            return a["Fs"] + (b["Fs"] - a["Fs"]) * (-1 - ma) / (mb - ma)
    return None


def figure(data: dict, path: Path) -> None:
    try:
        from _plotting import pyplot
    except ImportError:
        return
    plt = pyplot()
    cyc, eq = data["cycle"], data["equilibrium"]
    pts = cyc["points"]
    fs = np.array([p["Fs"] for p in pts])
    amp = np.array([p["amplitude_Pa"] for p in pts]) / 1e5
    per = np.array([p["period"] for p in pts])
    stab = np.array([p["stable"] for p in pts])
    lead = np.array([leading(p) for p in pts])
    efs = np.array([p["Fs"] for p in eq["points"]])
    # the bristle loads do not depend on Fs: the stuck state holds above the largest one
    load = max(abs(d["bristle_force_N"]) for p in eq["points"] for d in p["loads"].values())
    stable_eq = [p["Fs"] for p in eq["points"] if p.get("max_real_eig", 0.0) < 0]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3))
    a0, a1, a2 = axes
    a0.plot(fs[stab], amp[stab], "o-", color="C0", label="stable cycle (Newton-Picard)")
    if np.any(~stab):
        a0.plot(fs[~stab], amp[~stab], "o--", color="C0", mfc="none",
                label="unstable cycle (multiplier < -1)")
    a0.plot([load, efs.max()], [0, 0], "-", color="k", lw=3,
            label=f"stuck equilibrium, bristle load {load:.1f} N < Fs")
    a0.plot([efs.min(), load], [0, 0], ":", color="k", lw=2,
            label="the same state beyond breakaway")
    a0.plot(stable_eq, [0] * len(stable_eq), "k^", ms=5,
            label="eigenvalues (both sides of |v|): stable")
    for f in cyc["failures"]:
        a0.axvline(f["Fs"], color="C3", lw=0.8, alpha=0.6)
    a0.plot([], [], color="C3", lw=0.8, label="no orbit (corrector failed)")
    a0.set(xlabel="Fs of both pistons [N]", ylabel="valve1 outlet peak-to-peak [bar]",
           title="cycle and equilibrium branches")
    if period_doubling(data) is None:
        a0.legend(fontsize=7, loc="center left")
    a1.plot(fs, per, "o-")
    a1.set(xlabel="Fs [N]", ylabel="period [s]", title="period of the cycle")
    a2.plot(fs, lead.real, "o-", color="C3", label="leading non-thermal multiplier (real part)")
    for p in pts:
        slow = [m["multiplier"][0] for m in p["modes"] if m["kind"] == "slow"]
        a2.plot([p["Fs"]] * len(slow), slow, "_", color="0.5", ms=10)
    a2.plot([], [], "_", color="0.5", label="slow thermal modes")
    pd = period_doubling(data)
    if pd is not None:
        for ax in (a0, a2):
            ax.axvline(pd, color="C2", lw=1, ls="-.")
        a2.text(pd, -1.45, f" flip ≈ {pd:.1f} N", color="C2", fontsize=8, va="bottom")
        a0.plot([], [], color="C2", ls="-.", label="period doubling (multiplier -1)")
        a0.legend(fontsize=7, loc="center left")
    a2.axhline(1.0, color="k", lw=0.6)
    a2.axhline(-1.0, color="k", lw=0.6)
    a2.set(xlabel="Fs [N]", ylabel="Floquet multiplier", title="dominant multipliers",
           ylim=(-1.5, 1.1))
    a2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--start", type=float, default=50.0, help="Fs of the start orbit [N]")
    ap.add_argument("--stop", type=float, default=30.0, help="Fs to continue towards [N]")
    ap.add_argument("--step", type=float, default=2.5, help="first step in Fs [N]")
    ap.add_argument("--max-points", type=int, default=10, help="orbits after the first")
    ap.add_argument("--max-iter", type=int, default=8, help="Newton-Picard iterations")
    ap.add_argument("--transient", type=float, default=120.0, help="simulations [s]")
    ap.add_argument("--rest", type=float, default=200.0, help="the reference run [s]")
    ap.add_argument("--skip-cycle", action="store_true", help="reuse the json's cycle")
    ap.add_argument("--replot", action="store_true", help="figure from the json only")
    ap.add_argument("--out", default="out/friction_continuation")
    ap.add_argument("--figures", default="docs/figures")
    args = ap.parse_args(argv)
    out, figs = Path(args.out), Path(args.figures)
    out.mkdir(parents=True, exist_ok=True)
    figs.mkdir(parents=True, exist_ok=True)
    jpath = out / "continuation.json"
    if args.replot:
        figure(json.loads(jpath.read_text()), figs / "fig12_continuation.png")
        return 0
    model = acausal.compile(OscillationTestCase, {"n_cells": 5})
    data = json.loads(jpath.read_text()) if args.skip_cycle else {}
    if not args.skip_cycle:
        data["cycle"] = cycle_branch(model, args)
        jpath.write_text(json.dumps(data, indent=1))
    values = sorted({p["Fs"] for p in data["cycle"]["points"]}
                    | {args.stop, 30.0, 35.0, args.start + 5.0})
    data["period_doubling_estimate"] = period_doubling(data)
    data["equilibrium"] = equilibrium_branch(model, values, args)
    jpath.write_text(json.dumps(data, indent=1))
    figure(data, figs / "fig12_continuation.png")
    print(f"wrote {jpath} and {figs / 'fig12_continuation.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
