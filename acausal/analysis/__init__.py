"""Analysis on top of simulation: forward sensitivities and parameter estimation.

* :func:`~acausal.analysis.sensitivities.sensitivities` - ``d(output)/d(parameter)``
  trajectories from the integrators' forward sensitivities -> :class:`SensitivityResult`
* :func:`~acausal.analysis.estimation.estimate` - least-squares fit of parameters to
  measured trajectories with exact Jacobians -> :class:`EstimationResult`
* :func:`~acausal.analysis.orbits.periodic_orbit` - limit cycles as periodic orbits by
  (multiple) shooting or Newton-Picard, with Floquet multipliers -> :class:`PeriodicOrbit`
* :func:`~acausal.analysis.orbit_sensitivities.orbit_sensitivities` - d(period) and
  d(amplitude) of a cycle by parameter -> :class:`OrbitSensitivities`
* :func:`~acausal.analysis.continuation.continuation` - branches of equilibria and
  periodic orbits in one parameter, with folds, Hopf points, period doubling ->
  :class:`ContinuationResult` (``docs/continuation.md``)

See ``docs/analysis.md``.
"""

from __future__ import annotations

from acausal.analysis.continuation import ContinuationResult, SpecialPoint, continuation
from acausal.analysis.estimation import EstimationResult, estimate
from acausal.analysis.orbit_sensitivities import OrbitSensitivities, orbit_sensitivities
from acausal.analysis.orbits import PeriodicOrbit, periodic_orbit
from acausal.analysis.sensitivities import SensitivityResult, sensitivities

__all__ = ["sensitivities", "SensitivityResult", "estimate", "EstimationResult",
           "periodic_orbit", "PeriodicOrbit", "orbit_sensitivities", "OrbitSensitivities",
           "continuation", "ContinuationResult", "SpecialPoint"]
