"""Lumped thermal network of the SRPV actuator (after Modelica.Thermal.HeatTransfer).

Reference: srpv-physics.md §2.7 (thermal masses of piston and cylinder wall, constant
conductances fluid ↔ piston and wall ↔ environment, fixed-temperature environment) and the
paper's Section 2.3.3 and Figure 6. The position-dependent fluid ↔ wall conductance is part
of :class:`~acausal.components.srpv.chambers.Chamber` (its ``wall`` port).

The parts are the generic ones of :mod:`acausal.library.thermal`, re-exported under the
names the SRPV models use:

* :class:`ThermalMass`: :class:`~acausal.library.thermal.HeatCapacitor` with the SRPV's
  defaults (the only SRPV-specific part here);
* :class:`ThermalConductor`, :class:`FixedTemperature`: the library's classes (§2.7:
  fluid ↔ piston ``h·A_p``, wall ↔ environment ``G_env`` = 1 W/K; the environment at
  ``T_amb`` = 293.15 K, the paper's Fig. 19: 370 K);
* :data:`PrescribedHeatFlow`: the library's constant source
  :class:`~acausal.library.thermal.FixedHeatFlow` (a parameter ``Q_flow``, not a signal).

All heat flow rates ``Q_flow`` of :class:`~acausal.connectors.HeatPort` are positive into the
component.
"""

from __future__ import annotations

from acausal.lang import Parameter, Variable
from acausal.library.thermal import FixedHeatFlow, FixedTemperature, HeatCapacitor, ThermalConductor

__all__ = ["ThermalMass", "ThermalConductor", "FixedTemperature", "PrescribedHeatFlow"]


class ThermalMass(HeatCapacitor):
    """Thermal mass of the actuator: a :class:`~acausal.library.thermal.HeatCapacitor`
    (``C·dT/dt = Q_flow``) whose start temperature is an initial condition.

    Connectors
        ``port``: :class:`HeatPort` (temperature ``T``, heat flow into the mass).
    States
        ``T`` [K] (start 293.15 K, fixed; change with ``ThermalMass(T=...)``; nominal 300 K).
    Parameters
        ``C`` [J/K]: heat capacity (§3: 1000 J/K cylinder wall, the default; 250 J/K piston).
    """

    C = Parameter(1000.0, unit="J/K", min=0.0, description="heat capacity")
    T = Variable(start=293.15, fixed=True, unit="K", nominal=300.0, state_select="prefer")


#: Constant heat source: the library's ``FixedHeatFlow`` (Modelica's name for a constant rate)
#: under the SRPV library's name.
PrescribedHeatFlow = FixedHeatFlow
