"""Design sensitivities of a limit cycle: d(period)/d(parameter), d(amplitude)/d(parameter).

:func:`orbit_sensitivities` takes a converged :class:`~acausal.analysis.orbits.PeriodicOrbit`
and, per parameter (or group of parameters moved together), converges the orbit again at
the parameter values ``(1 ± h)`` times the nominal ones, from the nominal orbit's start
point and period, with the nominal orbit's options (method, section, tolerances). The
derivatives are the central differences of the converged orbits' period, peak-to-peak
amplitude and mean of each output.

Why differences of converged orbits rather than the implicit-function theorem on the
periodic-orbit equations: the theorem needs the flow's derivatives in the parameters and,
for the amplitude, the trajectory's sensitivity at its extrema; on a large model (the
two-valve case, 80 states) these are forward sensitivities that cost ten to forty times an
integration per direction, whereas a perturbed orbit converges from the nominal one in one
or two Newton-Picard iterations. Unlike differences of simulations, nothing here depends on
where a transient ends: each evaluation is a periodic solution to the solver's tolerance, so
the step can be small (``1e-3`` relative by default; the error is ``O(h^2)`` plus the orbit's
tolerance divided by ``h``).

Amplitudes are measured on the orbit's points with the extrema refined by a parabola
through the extreme point and its neighbours (error of third order in the spacing).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.analysis.orbits import PeriodicOrbit, periodic_orbit
from acausal.analysis.sensitivities import as_problem
from acausal.errors import (
    OptionError,
    ParameterError,
    UnknownNameError,
    close_names,
    did_you_mean,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["orbit_sensitivities", "OrbitSensitivities", "peak_to_peak"]


def peak_to_peak(t: np.ndarray, y: np.ndarray) -> float:
    """Peak-to-peak of a periodic sample `y` (last point = first point) with each extremum
    refined by the vertex of the parabola through it and its two neighbours (cyclically)."""
    y = np.asarray(y, float)[:-1] if len(y) > 3 else np.asarray(y, float)
    n = len(y)

    def vertex(k: int, sign: float) -> float:
        a, b, c = y[(k - 1) % n], y[k], y[(k + 1) % n]
        den = a - 2 * b + c
        if den * sign >= 0:  # not a strict extremum of the parabola
            return float(b)
        return float(b - 0.125 * (c - a) ** 2 / den)

    return vertex(int(np.argmax(y)), 1.0) - vertex(int(np.argmin(y)), -1.0)


@dataclass(repr=False)
class OrbitSensitivities:
    """Derivatives of a cycle's period, and of each output's peak-to-peak amplitude and
    mean, with respect to parameters (central differences of converged orbits).

    ``d_period[label]``, ``d_amplitude[output][label]`` and ``d_mean[output][label]`` are
    per unit of the parameter (of the group's first member for a group, whose members
    are all scaled by the same factor). ``to_pandas()`` gives one row per parameter with
    the derivatives and the relative (logarithmic) ones, ``(p / y) dy/dp``.
    """

    parameters: dict[str, list[str]]
    values: dict[str, float]
    period: float
    amplitude: dict[str, float]
    mean: dict[str, float]
    d_period: dict[str, float]
    d_amplitude: dict[str, dict[str, float]]
    d_mean: dict[str, dict[str, float]]
    rel_step: float
    orbits: dict[str, tuple[PeriodicOrbit, PeriodicOrbit]] = field(default_factory=dict)

    def to_pandas(self) -> pd.DataFrame:
        import pandas as pd

        rows = []
        for lab in self.parameters:
            v = self.values[lab]
            row = {"parameter": lab, "value": v, "d(period)": self.d_period[lab],
                   "rel d(period)": v / self.period * self.d_period[lab]}
            for out in self.amplitude:
                da = self.d_amplitude[out][lab]
                row[f"d(amplitude {out})"] = da
                row[f"rel d(amplitude {out})"] = (v / self.amplitude[out] * da
                                                  if self.amplitude[out] else np.nan)
                row[f"d(mean {out})"] = self.d_mean[out][lab]
            rows.append(row)
        return pd.DataFrame(rows).set_index("parameter")

    def __repr__(self) -> str:
        return (f"<OrbitSensitivities: period {self.period:.6g}, parameters "
                f"{', '.join(self.parameters)}, outputs {', '.join(self.amplitude)}>")


def _groups(P: Any, parameters: Any) -> dict[str, list[str]]:
    if isinstance(parameters, str):
        parameters = [parameters]
    if isinstance(parameters, Mapping):
        items = [(str(k), [v] if isinstance(v, str) else list(v))
                 for k, v in parameters.items()]
    else:
        items = []
        for entry in parameters:
            names = [entry] if isinstance(entry, str) else list(entry)
            items.append((" + ".join(names), names))
    if not items:
        raise OptionError("orbit_sensitivities: no parameters given")
    for label, names in items:
        if not names:
            raise OptionError(f"orbit_sensitivities: the group {label!r} is empty")
        for n in names:
            if n not in P.p_names:
                close = close_names(n, P.p_names, n=3)
                hint = f"; {did_you_mean(close)}" if close else ""
                raise ParameterError(f"orbit_sensitivities: {P.name} has no parameter "
                                     f"{n!r}{hint}")
    return dict(items)


def _mean(t: np.ndarray, y: np.ndarray) -> float:
    return float(np.trapezoid(y, t) / (t[-1] - t[0]))


def orbit_sensitivities(model: Any, orbit: PeriodicOrbit,
                        parameters: Sequence[str | Sequence[str]] | Mapping[str, Any],
                        outputs: Sequence[str] | None = None, *, rel_step: float = 1e-3,
                        progress: bool = False, **options: Any) -> OrbitSensitivities:
    """d(period)/d(parameter) and d(amplitude)/d(parameter) of a limit cycle.

    Parameters
    ----------
    model : CompiledModel or DAEProblem
        The model `orbit` was computed for.
    orbit : PeriodicOrbit
        The nominal cycle (from :func:`~acausal.analysis.periodic_orbit`).
    parameters : list or dict
        Parameter names; a tuple of names (or ``{label: [names]}``) is a group whose
        members are all multiplied by the same factor (the friction scale of both
        pistons), differentiated per unit of its first member.
    outputs : list of str, optional
        Variables whose peak-to-peak amplitude and mean over the cycle are differentiated
        (default: the states, which is many on a large model).
    rel_step : float
        The relative step ``h``: orbits at ``(1 ± h) p``.
    progress : bool
        Print each perturbed orbit's period.
    **options
        Overrides of the nominal orbit's options (``rtol``, ``tol``, ``method``, ...).

    Raises
    ------
    ParameterError
        An unknown parameter, or one whose nominal value is zero (no relative step).
    UnknownNameError
        An unknown output.
    OrbitError
        A perturbed orbit did not converge.
    """
    P = as_problem(model)
    groups = _groups(P, parameters)
    outs = list(P.x_names) if outputs is None else [str(o) for o in outputs]
    for o in outs:
        if o not in orbit:
            raise UnknownNameError(f"{P.name} has no variable {o!r} (output)", path=P.name,
                                   name=o, candidates=list(orbit.names), ignore_case=True)
    if not 0 < rel_step < 0.5:
        raise OptionError(f"orbit_sensitivities: rel_step must be in (0, 0.5), got {rel_step}")
    opts = dict(orbit.stats.get("options", {}))
    opts.update(options)
    p0 = np.asarray(orbit.orbit.p, float)
    amp0 = {o: peak_to_peak(orbit.time, orbit[o]) for o in outs}
    mean0 = {o: _mean(orbit.time, orbit[o]) for o in outs}
    d_period: dict[str, float] = {}
    d_amp: dict[str, dict[str, float]] = {o: {} for o in outs}
    d_mean: dict[str, dict[str, float]] = {o: {} for o in outs}
    values: dict[str, float] = {}
    pairs: dict[str, tuple[PeriodicOrbit, PeriodicOrbit]] = {}
    for label, names in groups.items():
        idx = [P.p_names.index(n) for n in names]
        v = float(p0[idx[0]])
        if v == 0.0:
            raise ParameterError(f"orbit_sensitivities: {names[0]!r} is zero; a relative "
                                 "step needs a nonzero nominal value")
        values[label] = v
        found = []
        for sign in (1.0, -1.0):
            p = p0.copy()
            p[idx] *= 1.0 + sign * rel_step
            po = periodic_orbit(model, orbit.period, dict(orbit.x0), params=p, **opts)
            if progress:
                print(f"orbit_sensitivities: {label} x (1 {'+' if sign > 0 else '-'} "
                      f"{rel_step:g}): period {po.period:.8g}", flush=True)
            found.append(po)
        hi, lo = found
        dv = 2.0 * rel_step * v
        d_period[label] = (hi.period - lo.period) / dv
        for o in outs:
            d_amp[o][label] = (peak_to_peak(hi.time, hi[o]) - peak_to_peak(lo.time, lo[o])) / dv
            d_mean[o][label] = (_mean(hi.time, hi[o]) - _mean(lo.time, lo[o])) / dv
        pairs[label] = (hi, lo)
    return OrbitSensitivities(parameters=groups, values=values, period=orbit.period,
                              amplitude=amp0, mean=mean0, d_period=d_period,
                              d_amplitude=d_amp, d_mean=d_mean, rel_step=rel_step,
                              orbits=pairs)
