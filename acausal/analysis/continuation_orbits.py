"""Natural-parameter continuation of an attracting cycle with Newton-Picard orbits.

:func:`acausal.analysis.continuation` follows orbits by pseudo-arclength with exact
sensitivities of the flow: one sensitivity run in ``n_x + 2`` directions per corrector
iteration, which on the two-valve case (80 states) is half an hour. The Newton-Picard
orbits of :func:`~acausal.analysis.periodic_orbit` (``method="newton_picard"``) cost about
85 plain returns to the section instead, but they give no tangent of the branch (only
the dominant multipliers), so the pseudo-arclength engine cannot use them. This module
follows such a branch in the parameter itself:

* a **secant predictor**: the next start state and period extrapolated linearly from the
  last two orbits (from one orbit: the orbit itself) to the next parameter value;
* the **corrector** is ``periodic_orbit(..., method="newton_picard")`` at that value, on a
  Poincaré section kept fixed while it cuts the middle of the last orbit;
* **step halving**: a corrector that fails (``OrbitError``), or an orbit whose period
  jumps by more than ``max_period_jump`` (another branch), halves the step, down to
  ``min_step``; there the branch is taken to end, with the last failure's message.

A natural-parameter continuation cannot pass a fold of cycles: the end of the branch is
read from the multipliers at the last points (a real one approaching +1 besides the trivial
one: a fold of cycles; the amplitude going to zero: a Hopf point), see
:func:`classify_multipliers` for telling the slow modes of a large model apart.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acausal.analysis.orbit_sensitivities import peak_to_peak
from acausal.analysis.orbits import PeriodicOrbit, periodic_orbit
from acausal.analysis.sensitivities import as_problem
from acausal.errors import OptionError, OrbitError, ParameterError, close_names, did_you_mean

__all__ = ["OrbitBranch", "OrbitBranchPoint", "classify_multipliers",
           "follow_orbit_newton_picard"]


@dataclass
class OrbitBranchPoint:
    """One converged orbit of :func:`follow_orbit_newton_picard`.

    ``modes`` lists the dominant nontrivial multipliers with the states that carry their
    eigenvectors (see :func:`classify_multipliers`).
    """

    value: float
    period: float
    amplitude: float
    multipliers: np.ndarray
    modes: list[dict[str, Any]]
    stable: bool
    residual: float
    iterations: int
    returns: int
    wall_time: float
    orbit: PeriodicOrbit = field(repr=False)


@dataclass
class OrbitBranch:
    """A branch of cycles in one parameter (or a group moved together)."""

    parameters: list[str]
    signal: str
    points: list[OrbitBranchPoint]
    failures: list[tuple[float, str]]
    message: str

    @property
    def values(self) -> np.ndarray:
        """The parameter's values along the branch."""
        return np.array([p.value for p in self.points])

    def to_pandas(self) -> Any:
        """One row per orbit: value, period, amplitude, the largest non-slow multiplier."""
        import pandas as pd

        rows = []
        for p in self.points:
            other = [m for m in p.modes if m["kind"] != "slow"]
            lead = other[0]["multiplier"] if other else complex("nan")
            rows.append({"value": p.value, "period": p.period, "amplitude": p.amplitude,
                         "stable": p.stable, "leading_multiplier": lead,
                         "residual": p.residual, "returns": p.returns,
                         "wall_time": p.wall_time})
        return pd.DataFrame(rows)


def classify_multipliers(po: PeriodicOrbit, slow_patterns: Sequence[str] = (),
                         n_top: int = 3) -> list[dict[str, Any]]:
    """The dominant nontrivial multipliers of a Newton-Picard orbit and their eigenvectors.

    The eigenvectors of the return map's Jacobian (``po.monodromy``, in the subspace) are
    measured in the states' nominal units; ``states`` are the `n_top` states with the
    largest components. A mode whose largest component is a state whose name contains one
    of `slow_patterns` (e.g. the wall and piston-mass temperatures of the actuators) is of
    kind ``"slow"``, else ``"real"`` or ``"complex"``: a fold of cycles shows as a ``"real"``
    multiplier approaching +1, not as one of the slow modes that stay near 1 everywhere.
    """
    P = po.orbit.problem
    s = np.asarray(P.x_nominal, float)
    M = po.monodromy / s[:, None] * s[None, :]   # nominal units
    w, V = np.linalg.eig(M)
    order = np.argsort(-np.abs(w), kind="stable")
    n = len(po.nontrivial_multipliers)
    modes = []
    for k in order[:n]:
        v = np.abs(V[:, k])
        top = np.argsort(-v)[:n_top]
        names = [P.x_names[i] for i in top]
        mu = complex(w[k])
        if any(pat in names[0] for pat in slow_patterns):
            kind = "slow"
        else:
            kind = "complex" if abs(mu.imag) > 1e-8 * max(1.0, abs(mu)) else "real"
        modes.append({"multiplier": mu, "kind": kind, "states": names,
                      "weights": [float(v[i] / v[top[0]]) for i in top]})
    return modes


def follow_orbit_newton_picard(model: Any, parameters: str | Sequence[str], stop: float,
                               orbit: PeriodicOrbit, *, signal: str, section: tuple[str, float],
                               params: Mapping[str, float] | None = None, step: float,
                               min_step: float | None = None, max_points: int = 10,
                               max_period_jump: float = 0.2,
                               slow_patterns: Sequence[str] = (),
                               progress: bool = False, **orbit_options: Any) -> OrbitBranch:
    """Follow the cycle `orbit` in `parameters` (all set to one value) towards `stop`.

    Parameters
    ----------
    model : CompiledModel or DAEProblem
    parameters : str or sequence of str
        The continuation parameter; a group is set to one common value (the static
        friction of both pistons).
    stop : float
        The value to continue towards (the branch ends there, or where it fails).
    orbit : PeriodicOrbit
        A converged orbit at the start value (``params`` with the group's value).
    signal : str
        The variable whose peak-to-peak over the orbit is the amplitude.
    section : (str, float)
        The Poincaré section of the orbits (a state crossed upwards at a value); it is
        moved to the middle of the last orbit when that orbit's range no longer has it in
        its middle 80 %.
    params : dict, optional
        The other parameter overrides, and the group's start value.
    step : float
        The first step in the parameter (its sign is taken from ``stop``).
    min_step : float, optional
        The smallest step before the branch is taken to end (default ``step / 8``).
    max_points : int
        Orbits after the start one.
    max_period_jump : float
        A relative change of the period per step beyond which a converged orbit is taken
        to lie on another branch (the step is halved).
    slow_patterns : sequence of str
        Name fragments of the slow states (see :func:`classify_multipliers`).
    progress : bool
        One line per orbit (and the orbits' own progress with ``progress=True`` in
        `orbit_options`).
    **orbit_options
        Passed to :func:`periodic_orbit` (``rtol``, ``atol``, ``tol``, ``fd_step``,
        ``n_subspace``, ``codegen``, ``n_points``, ...).

    Returns
    -------
    OrbitBranch

    Raises
    ------
    ParameterError
        An unknown parameter (with close names).
    OptionError
        An orbit that is not a Newton-Picard one, a zero step.
    """
    P = as_problem(model)
    names = [parameters] if isinstance(parameters, str) else list(parameters)
    for n in names:
        if n not in P.p_names:
            close = close_names(n, P.p_names, n=3)
            hint = f"; {did_you_mean(close)}" if close else ""
            raise ParameterError(f"follow_orbit_newton_picard: unknown parameter {n!r}{hint}",
                                 path=n)
    if orbit.method != "newton_picard":
        raise OptionError("follow_orbit_newton_picard: the start orbit must come from "
                          "periodic_orbit(method='newton_picard')")
    base = dict(params or {})
    lam0 = float(base.get(names[0], P.parameter_vector(base)[P.p_names.index(names[0])]))
    if not step or not math.isfinite(step):
        raise OptionError(f"follow_orbit_newton_picard: step must be nonzero, got {step}")
    h = math.copysign(abs(float(step)), float(stop) - lam0)
    h_min = abs(h) / 8 if min_step is None else abs(float(min_step))
    opts = dict(orbit_options)
    sec = (str(section[0]), float(section[1]))

    def point(lam: float, po: PeriodicOrbit, wall: float) -> OrbitBranchPoint:
        return OrbitBranchPoint(
            value=lam, period=po.period, amplitude=peak_to_peak(po.time, po[signal]),
            multipliers=po.nontrivial_multipliers,
            modes=classify_multipliers(po, slow_patterns), stable=po.stable,
            residual=po.residual, iterations=po.iterations,
            returns=int(po.stats.get("returns", 0)), wall_time=wall, orbit=po)

    pts = [point(lam0, orbit, orbit.wall_time)]
    xs = [np.array([orbit.x0[n] for n in P.x_names])]
    failures: list[tuple[float, str]] = []
    message = f"reached {stop:g}"
    h_prev = None
    while len(pts) <= max_points:
        last = pts[-1]
        if (last.value - stop) * h >= 0:
            break
        lam = last.value + h
        if (lam - stop) * h > 0:
            lam = float(stop)
        hh = lam - last.value
        x_pred, T_pred = xs[-1], last.period
        if len(pts) > 1 and h_prev:
            a = hh / h_prev
            x_pred = xs[-1] + a * (xs[-1] - xs[-2])
            T_pred = last.period + a * (last.period - pts[-2].period)
        y = last.orbit[sec[0]]
        lo, hi = float(np.min(y)), float(np.max(y))
        if not lo + 0.1 * (hi - lo) <= sec[1] <= hi - 0.1 * (hi - lo):
            sec = (sec[0], float(np.mean(y)))
        p = base | {n: lam for n in names}
        t0 = _time.perf_counter()
        err = ""
        try:
            po = periodic_orbit(model, T_pred, dict(zip(P.x_names, map(float, x_pred))),
                                params=p, method="newton_picard", section=sec, **opts)
            if abs(po.period / last.period - 1.0) > max_period_jump:
                err = (f"the period jumped from {last.period:.5g} to {po.period:.5g} s "
                       "(another branch)")
        except OrbitError as e:
            err = str(e)
        wall = _time.perf_counter() - t0
        if err:
            failures.append((lam, err))
            if progress:
                print(f"orbit branch: {names[0]} = {lam:.6g} failed ({wall:.0f} s): "
                      f"{err[:160]}", flush=True)
            h /= 2
            if abs(h) < h_min:
                message = (f"no orbit past {last.value:.6g}: the corrector fails with the "
                           f"step below {h_min:.3g} (the end of the branch: a fold of "
                           f"cycles or a Hopf point nearby); last failure: {err[:300]}")
                break
            continue
        pts.append(point(lam, po, wall))
        xs.append(np.array([po.x0[n] for n in P.x_names]))
        h_prev = hh
        if progress:
            q = pts[-1]
            lead = [m for m in q.modes if m["kind"] != "slow"]
            mu = f"{lead[0]['multiplier']:.4f}" if lead else "-"
            print(f"orbit branch: {names[0]} = {lam:.6g}: period {q.period:.5f} s, "
                  f"amplitude {q.amplitude:.6g}, leading non-slow multiplier {mu}, "
                  f"{'stable' if q.stable else 'unstable'} ({wall:.0f} s, {q.returns} "
                  "returns)", flush=True)
    else:
        message = f"max_points ({max_points}) reached at {pts[-1].value:.6g}"
    return OrbitBranch(names, signal, pts, failures, message)
