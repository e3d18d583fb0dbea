"""Shared helpers of the paper's sweep scripts (Figures 9, 11, 12 and 13-16).

The scripts ``friction_volume_sweep.py``, ``solver_sensitivity.py``,
``friction_sensitivity.py`` and ``aero_flow_sweeps.py`` compile :class:`OscillationTestCase`
once, run :func:`acausal.sweep` over a grid (a local process pool by default, a
dask.distributed cluster with ``--scheduler tcp://...``, in this process with ``--serial``)
and apply :class:`CycleMetric` (the cycle analysis of ``oscillation_test_case.py``) to
valve1's outlet pressure ``valve1.port_b.p``.

The metric objects are shipped to the workers by value (``cloudpickle``), so the workers need
not import this folder: ``register_pickle_by_value`` is called for this module and for
``oscillation_test_case`` at import.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import cloudpickle  # noqa: E402
import oscillation_test_case as otc  # noqa: E402
from _plotting import pyplot as pyplot  # noqa: E402  (re-exported: pc.pyplot())

cloudpickle.register_pickle_by_value(otc)
cloudpickle.register_pickle_by_value(sys.modules[__name__])

VALVES = otc.VALVES
SIGNAL = "valve1.port_b.p"
V0_REF = 1.5e-4                    # dead volume of each chamber [m³] (srpv-physics.md §3)
OSC_THRESHOLD = 0.01               # relative peak-to-peak above which a point "oscillates"
FRICTION = ("Fs", "Fc", "vs", "Fv", "sigma0", "sigma1")


def by_value(module) -> None:
    """Ship the functions and classes of ``module`` to the workers by value (for scripts
    imported under their own name, e.g. by the tests, which the workers cannot import)."""
    if module.__name__ != "__main__":
        cloudpickle.register_pickle_by_value(module)


def piston(valve: str, name: str) -> str:
    return f"{valve}.actuator.piston.{name}"


def both(name_of_valve, value) -> dict[str, float]:
    """The same value for both valves: ``both(lambda v: piston(v, 'Fs'), 40.0)``."""
    return {name_of_valve(v): value for v in VALVES}


@dataclass
class CycleMetric:
    """Amplitude and period of valve1's outlet pressure at the end of a run.

    Amplitude (peak-to-peak, and relative to the mean) over the last ``window`` seconds; the
    period from like (upward and downward) zero crossings after ``settle`` seconds
    (``cycle_metrics`` of ``oscillation_test_case.py``). ``oscillating`` is 1.0 when the
    relative amplitude exceeds 1 % and at least two periods were found. Non-oscillating
    points get period NaN.
    """

    window: float = 30.0
    settle: float = 15.0

    def __call__(self, res) -> dict[str, float]:
        t = res.time
        y = res[SIGNAL]
        w = min(self.window, 0.5 * (t[-1] - t[0]))
        m = otc.cycle_metrics(t, y, w, t[-1] - min(self.settle, t[-1] - w))
        osc = m.relative_amplitude > OSC_THRESHOLD and len(m.periods) >= 2
        return {"amplitude": m.peak_to_peak, "rel_amplitude": m.relative_amplitude,
                "mean": m.mean, "period": m.period if osc else math.nan,
                "frequency": m.frequency if osc else math.nan,
                "n_periods": float(len(m.periods)), "oscillating": float(osc),
                "steps": float(res.stats.get("steps", math.nan) or math.nan)}


def sweep(*args, **kwargs):
    """``acausal.sweep``: compile once, simulate every point (pool, dask or serial)."""
    import acausal

    return acausal.sweep(*args, **kwargs)


def compile_model(cells: int):
    import acausal

    return acausal.compile(otc.OscillationTestCase, {"n_cells": cells})


def add_common_args(ap: argparse.ArgumentParser, out: str) -> None:
    ap.add_argument("--quick", action="store_true", help="short form (n_cells=5, few points)")
    ap.add_argument("--out", default=out, help=f"output folder ({out})")
    ap.add_argument("--scheduler", default=None,
                    help="dask.distributed scheduler address (tcp://host:port)")
    ap.add_argument("--serial", action="store_true", help="run in this process")
    ap.add_argument("--workers", type=int, default=2, help="local pool size (2)")
    ap.add_argument("--cells", type=int, default=None, help="cells per pipe (10; --quick 5)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")


def executor_of(args):
    """(executor, closer): serial, a dask Client for --scheduler, or None (local pool)."""
    if args.serial:
        return "serial", lambda: None
    if args.scheduler:
        from dask.distributed import Client

        client = Client(args.scheduler)
        print(f"dask scheduler {args.scheduler}: {client}")
        return client, client.close
    return None, lambda: None


def sweep_kwargs(args) -> dict:
    return {"progress": not args.no_progress, "n_workers": args.workers}


def errors_summary(df) -> list[str]:
    bad = df[df["status"] != "ok"]
    return [f"  {idx}: {row['status']}: {str(row['error'])[:160]}" for idx, row in bad.iterrows()]


# ---- helpers added for aero_flow_sweeps.py (Figures 13-16); usable by the other scripts ----


def body(valve: str, name: str) -> str:
    """Dotted path of a valve-body parameter: ``body("valve1", "aero_scale")``."""
    return f"{valve}.body.{name}"


def default_metric(quick: bool) -> CycleMetric:
    """The sweeps' metric: last 30 s, periods after 15 s (``--quick``: 15 s and 10 s)."""
    return CycleMetric(window=15.0 if quick else 30.0, settle=10.0 if quick else 15.0)


def run_sweep(problem, grid: list[dict[str, float]], metric, stop_time: float, args,
              **simulate_kwargs):
    """:func:`sweep` of ``grid`` on the executor chosen by ``args`` (IDAS, rtol 1e-5,
    atol 1e-6, output every 10 ms unless overridden), closing a dask client afterwards and
    printing the wall time. Returns the frame with a plain 0..n-1 index (point order)."""
    opts = {"solver": "idas", "rtol": 1e-5, "atol": 1e-6, "output_interval": 0.01}
    opts.update(simulate_kwargs)
    executor, close = executor_of(args)
    t0 = time.perf_counter()
    try:
        raw = sweep(problem, grid, metric, stop_time=stop_time, executor=executor,
                    **opts, **sweep_kwargs(args))
    finally:
        close()
    print(f"sweep: {len(raw)} points in {time.perf_counter() - t0:.1f} s wall time")
    return raw.reset_index(drop=True)


def vanishing_threshold(values, quiet, ref: float, direction: str) -> float | None:
    """Where the oscillation vanishes on one side of the reference value ``ref``.

    ``quiet[k]`` tells whether the point at ``values[k]`` shows no oscillation (see
    :func:`is_quiet`); ``direction`` is ``"above"`` or ``"below"``. Returns the value nearest
    to ``ref`` on that side such that it and every swept value further away are quiet (the
    maps are scattered, so the first quiet point alone is not enough), or None when the
    farthest point still oscillates.
    """
    if direction not in ("above", "below"):
        raise ValueError(f"direction must be 'above' or 'below', got {direction!r}")
    pairs = [(float(v), bool(q)) for v, q in zip(values, quiet)
             if (v > ref if direction == "above" else v < ref)]
    pairs.sort(key=lambda p: abs(p[0] - ref), reverse=True)      # far end first
    found = None
    for v, q in pairs:
        if not q:
            break
        found = v
    return found


def is_quiet(rel_amplitudes) -> list[bool]:
    """Relative amplitude below :data:`OSC_THRESHOLD` (a failed point, NaN, is not quiet)."""
    return [bool(float(a) < OSC_THRESHOLD) for a in rel_amplitudes]
