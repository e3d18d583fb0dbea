"""Lumped thermal network of the SRPV actuator (after Modelica.Thermal.HeatTransfer).

Reference: srpv-physics.md §2.7 (thermal masses of piston and cylinder wall, constant
conductances fluid ↔ piston and wall ↔ environment, fixed-temperature environment) and the
paper's Section 2.3.3 and Figure 6. The position-dependent fluid ↔ wall conductance is part
of :class:`~acausal.components.srpv.chambers.Chamber` (its ``wall`` port).

All heat flow rates ``Q_flow`` of :class:`~acausal.connectors.HeatPort` are positive into the
component.
"""

from __future__ import annotations

from collections.abc import Iterator

from acausal.connectors import HeatPort
from acausal.core import Equation, Model, Parameter, Variable, der

__all__ = ["ThermalMass", "ThermalConductor", "FixedTemperature", "PrescribedHeatFlow"]


class ThermalMass(Model):
    """Lumped heat capacity at uniform temperature: ``C·dT/dt = Q_flow``.

    Connectors
        ``port``: :class:`HeatPort` (temperature ``T``, heat flow into the mass).
    States
        ``T`` [K] (start 293.15 K, fixed; change with ``ThermalMass(T=...)``).
    Parameters
        ``C`` [J/K]: heat capacity (§3: 1000 J/K cylinder wall, 250 J/K piston).
    """

    C = Parameter(1000.0, unit="J/K", min=0.0, description="heat capacity")
    port = HeatPort()
    T = Variable(start=293.15, fixed=True, unit="K", nominal=300.0, state_select="prefer")

    def equations(self) -> Iterator[Equation]:
        yield self.port.T == self.T
        yield self.C * der(self.T) == self.port.Q_flow


class ThermalConductor(Model):
    """Constant thermal conductance: ``Q_flow = G·(T_a − T_b)`` from ``port_a`` to ``port_b``.

    Connectors
        ``port_a``, ``port_b``: :class:`HeatPort`.
    States
        none.
    Parameters
        ``G`` [W/K]: conductance (§2.7: fluid ↔ piston ``h·A_p``; wall ↔ environment
        ``G_env`` = 1 W/K).
    """

    G = Parameter(1.0, unit="W/K", min=0.0, description="thermal conductance")
    port_a = HeatPort()
    port_b = HeatPort()
    Q_flow = Variable(unit="W", description="heat flow rate from port_a to port_b")

    def equations(self) -> Iterator[Equation]:
        yield self.Q_flow == self.G * (self.port_a.T - self.port_b.T)
        yield self.port_a.Q_flow == self.Q_flow
        yield self.port_b.Q_flow == -self.Q_flow


class FixedTemperature(Model):
    """Boundary at a fixed temperature (the environment of §2.7).

    Connectors
        ``port``: :class:`HeatPort`; any heat flow is absorbed.
    States
        none.
    Parameters
        ``T`` [K]: temperature (§3: ``T_amb`` = 293.15 K; the paper's Fig. 19: 370 K).
    """

    T = Parameter(293.15, unit="K", min=0.0, description="fixed temperature")
    port = HeatPort()

    def equations(self) -> Iterator[Equation]:
        yield self.port.T == self.T


class PrescribedHeatFlow(Model):
    """Heat source with a constant rate ``Q_flow`` into the connected component.

    Connectors
        ``port``: :class:`HeatPort`.
    States
        none.
    Parameters
        ``Q_flow`` [W]: heat flow rate delivered through ``port`` (out of this source).
    """

    Q_flow = Parameter(0.0, unit="W", description="heat flow rate delivered")
    port = HeatPort()

    def equations(self) -> Iterator[Equation]:
        yield self.port.Q_flow == -self.Q_flow
