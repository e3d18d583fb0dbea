"""Friction identification on an SRPV actuator test rig (issue 18).

The bench: the SRPV actuator's piston (:class:`~acausal.components.srpv.Piston`, LuGre
friction, the paper's §3 geometry) between its two chambers. The upper chamber is closed (a
gas spring); the lower chamber is filled and emptied by a supply whose mass flow is a slow
sine, so that its pressure rises and falls and the piston sticks at every reversal, breaks
away and slides (stick-slip and sliding phases in every period). Measured at 1 kHz: the
piston position (an optical encoder, noise 2 µm) and both chamber pressures (transducers,
noise 100 Pa).

The "measurements" are a simulation with the true LuGre constants plus seeded Gaussian
noise; the estimator sees only the data and starts from guesses 25-50 % off. It fits the six
constants ``Fs, Fc, Fv, vs, sigma0, sigma1`` with :func:`acausal.estimate` (exact Jacobians
from the forward sensitivities; weights one over the noise variances), prints the table
(estimate, standard error, 95 % interval, error against the truth) and the correlations,
and draws the fit and the correlation matrix into ``docs/figures/``.

Run ``python examples/friction_identification.py [--quick] [--method multiple_shooting]``.
``docs/estimation.md`` discusses the results.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import acausal as ac
from acausal import Model, connect
from acausal.analysis import EstimationResult, estimate
from acausal.components.srpv import Chamber, MassFlowSource, Piston
from acausal.library.blocks.sources import Sine
from acausal.library.thermal import FixedTemperature

FIGURES = Path(__file__).resolve().parents[1] / "docs" / "figures"

#: The six LuGre constants of the piston seal (srpv-physics.md §3), the data's truth.
TRUTH = {"piston.Fs": 40.0, "piston.Fc": 15.0, "piston.Fv": 200.0, "piston.vs": 0.002,
         "piston.sigma0": 2.5e6, "piston.sigma1": 1000.0}

#: Start guesses (25-50 % off the truth) and bounds of the estimator.
GUESS = {"piston.Fs": (30.0, 1.0, 500.0), "piston.Fc": (20.0, 1.0, 500.0),
         "piston.Fv": (150.0, 1.0, 5000.0), "piston.vs": (0.003, 1e-4, 0.1),
         "piston.sigma0": (1.5e6, 1e4, 1e9), "piston.sigma1": (1500.0, 1.0, 1e6)}

#: Sensor noise (standard deviations): encoder 2 µm, pressure transducers 100 Pa.
NOISE = {"piston.s": 2e-6, "lower.p": 100.0, "upper.p": 100.0}

#: The excitation: supply mass flow ``amplitude·sin(2π f t)`` [kg/s].
EXCITATION = {"rate.amplitude": 6e-4, "rate.f": 1.0}


class FrictionBench(Model):
    """SRPV actuator on a bench: piston between a closed upper chamber and a lower chamber
    fed by a sinusoidal supply mass flow; the piston's friction heat goes to a fixed
    temperature. Starts at rest at mid-stroke with the pressure forces balanced (upper
    pressure ``(p_l A_l - p_amb A_rod) / A_u``). 7 states: ``s, v, z`` and ``p, T`` of each
    chamber (adiabatic)."""

    lower = Chamber(orientation=1, s_ref=-0.0242, A=3.848e-3, p=2e5)
    upper = Chamber(orientation=-1, s_ref=0.0253, A=3.534e-3, p=2.0889e5)
    piston = Piston()
    supply = MassFlowSource(use_input=True)
    rate = Sine(amplitude=6e-4, f=1.0)
    env = FixedTemperature()

    def equations(self):
        yield connect(self.lower.flange, self.piston.flange_l)
        yield connect(self.upper.flange, self.piston.flange_u)
        yield connect(self.piston.heat, self.env.port)
        yield connect(self.rate.y, self.supply.m_flow_in)
        yield connect(self.supply.port, self.lower.ports[0])


def bench() -> ac.CompiledModel:
    """The compiled rig."""
    return ac.compile(FrictionBench)


def measurements(model: ac.CompiledModel, duration: float = 3.0, rate: float = 1000.0,
                 seed: int = 2026) -> tuple[pd.DataFrame, Any]:
    """The "measured" record: a tight-tolerance simulation with :data:`TRUTH` sampled at
    `rate` [Hz] plus seeded Gaussian noise of :data:`NOISE`; and the clean result."""
    n = int(round(duration * rate)) + 1
    clean = model.simulate(duration, n_points=n, rtol=1e-10, atol=1e-12,
                           params={**TRUTH, **EXCITATION})
    rng = np.random.default_rng(seed)
    data = pd.DataFrame({name: clean[name] + sigma * rng.standard_normal(n)
                         for name, sigma in NOISE.items()},
                        index=pd.Index(clean.time, name="time"))
    return data, clean


def identify(model: ac.CompiledModel, data: pd.DataFrame, method: str = "single_shooting",
             **options: Any) -> EstimationResult:
    """The six LuGre constants from `data`, weighted by one over the noise variances."""
    return estimate(model, data, GUESS, weights={n: 1.0 / s**2 for n, s in NOISE.items()},
                    method=method, params=EXCITATION, rtol=1e-8, atol=1e-10, **options)


def table(est: EstimationResult) -> pd.DataFrame:
    """Estimates, standard errors, 95 % intervals and the error against the truth."""
    out = est.to_pandas()
    out["truth"] = [TRUTH[n] for n in out.index]
    out["error_%"] = 100 * (out["estimate"] / out["truth"] - 1)
    out["covers"] = (out["ci95_low"] <= out["truth"]) & (out["truth"] <= out["ci95_high"])
    return out


def information_spectrum(est: EstimationResult) -> pd.DataFrame:
    """Eigenvalues of the scaled Fisher information (unit diagonal; the criterion of the
    IdentifiabilityWarning is smallest/largest < 1e-8), relative to the largest, with their
    eigenvectors: the weakest directions first."""
    F = est.information
    d = np.sqrt(np.diag(F))
    lam, vec = np.linalg.eigh(F / np.outer(d, d))
    out = pd.DataFrame(vec.T, columns=[n.split(".")[-1] for n in est.names])
    out.insert(0, "eigenvalue/largest", lam / lam[-1])
    return out


def plot_fit(est: EstimationResult, data: pd.DataFrame, path: Path) -> None:
    """Data and fitted model: position and pressures over time, and the friction force
    against velocity (the stick-slip hysteresis)."""
    import matplotlib.pyplot as plt

    fit = est._fit
    res = ac.simulate(fit["problem"], float(data.index[-1]), params=fit["params"],
                      n_points=len(data), rtol=1e-8, atol=1e-10)
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 9.0))
    for ax, name, scale, unit in ((axes[0], "piston.s", 1e3, "mm"),
                                  (axes[1], "lower.p", 1e-5, "bar"),
                                  (axes[2], "upper.p", 1e-5, "bar")):
        ax.plot(data.index, data[name] * scale, ".", ms=1.5, color="0.6", label="data")
        ax.plot(res.time, res[name] * scale, "-", lw=1.0, color="C0", label="fit")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.legend(loc="upper right", fontsize=8)
    axes[2].set_xlabel("time [s]")
    axes[3].plot(res["piston.v"], res["piston.F_fric"], lw=0.8)
    axes[3].set_xlabel("piston.v [m/s]")
    axes[3].set_ylabel("F_fric (fit) [N]")
    fig.suptitle("SRPV friction rig: data and LuGre fit")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_correlation(est: EstimationResult, path: Path) -> None:
    """The correlation matrix of the estimates."""
    import matplotlib.pyplot as plt

    labels = [n.split(".")[-1] for n in est.names]
    fig, ax = plt.subplots(figsize=(5.2, 4.4))
    im = ax.imshow(est.correlation, vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(len(labels)), labels)
    ax.set_yticks(range(len(labels)), labels)
    for i in range(len(labels)):
        for j in range(len(labels)):
            ax.text(j, i, f"{est.correlation[i, j]:+.2f}", ha="center", va="center",
                    fontsize=7)
    fig.colorbar(im, ax=ax)
    ax.set_title("correlation of the LuGre estimates")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Generate the data, fit, print the table and draw the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 s at 250 Hz (the test's)")
    parser.add_argument("--method", default="single_shooting",
                        choices=["single_shooting", "multiple_shooting"])
    parser.add_argument("--no-plots", action="store_true")
    args = parser.parse_args(argv)
    model = bench()
    duration, rate = (2.0, 250.0) if args.quick else (3.0, 1000.0)
    data, clean = measurements(model, duration, rate)
    stick = float(np.mean(np.abs(clean["piston.v"]) < 1e-4))
    print(f"record: {duration:g} s at {rate:g} Hz, {len(data)} samples x {len(NOISE)} "
          f"outputs; piston at rest (|v| < 0.1 mm/s) {100 * stick:.0f} % of the time, "
          f"largest speed {np.abs(clean['piston.v']).max():.3f} m/s")
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        est = identify(model, data, args.method)
    print(est)
    for w in caught:
        if issubclass(w.category, ac.errors.IdentifiabilityWarning):
            print(f"IdentifiabilityWarning: {w.message}")
    print(f"wall time {time.perf_counter() - t0:.1f} s, {est.nfev} evaluations"
          + (f" (+{est.shooting['nfev']} multiple shooting)" if est.shooting else ""))
    with pd.option_context("display.width", 140, "display.float_format", "{:.5g}".format):
        print(table(est))
        labels = [n.split(".")[-1] for n in est.names]
        print(pd.DataFrame(est.correlation, index=labels, columns=labels).round(3))
        print("scaled Fisher information, weakest directions first:")
        print(information_spectrum(est).round(3))
    if not args.no_plots:
        import matplotlib

        matplotlib.use("Agg")
        FIGURES.mkdir(parents=True, exist_ok=True)
        plot_fit(est, data, FIGURES / "friction_identification_fit.png")
        plot_correlation(est, FIGURES / "friction_identification_correlation.png")
        print(f"figures: {FIGURES}/friction_identification_{{fit,correlation}}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
