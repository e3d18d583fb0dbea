"""Analysis on top of simulation: forward sensitivities and parameter estimation.

* :func:`~acausal.analysis.sensitivities.sensitivities` - ``d(output)/d(parameter)``
  trajectories from the integrators' forward sensitivities -> :class:`SensitivityResult`
* :func:`~acausal.analysis.estimation.estimate` - least-squares fit of parameters to
  measured trajectories with exact Jacobians -> :class:`EstimationResult`
* :func:`~acausal.analysis.orbits.periodic_orbit` - limit cycles as periodic orbits by
  (multiple) shooting, with Floquet multipliers -> :class:`PeriodicOrbit`

See ``docs/analysis.md``. Continuation (the rest of issue 18) is not here yet.
"""

from __future__ import annotations

from acausal.analysis.estimation import EstimationResult, estimate
from acausal.analysis.orbits import PeriodicOrbit, periodic_orbit
from acausal.analysis.sensitivities import SensitivityResult, sensitivities

__all__ = ["sensitivities", "SensitivityResult", "estimate", "EstimationResult",
           "periodic_orbit", "PeriodicOrbit"]
