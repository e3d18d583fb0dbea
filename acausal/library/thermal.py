"""Lumped heat transfer (after Modelica.Thermal.HeatTransfer)."""

from __future__ import annotations

from acausal.connectors import HeatPort
from acausal.core import Model, Parameter, Variable, der


class HeatCapacitor(Model):
    """Thermal mass ``C dT/dt = Q_flow``; state T. Parameter C [J/K]."""

    C = Parameter(1.0, unit="J/K", min=0.0)
    port = HeatPort()
    T = Variable(unit="K", start=293.15, state_select="prefer")

    def equations(self):
        yield self.T == self.port.T
        yield self.C * der(self.T) == self.port.Q_flow


class ThermalConductor(Model):
    """``Q_flow = G (T_a - T_b)``. Parameter G [W/K]."""

    G = Parameter(1.0, unit="W/K", min=0.0)
    port_a = HeatPort()
    port_b = HeatPort()
    Q_flow = Variable(unit="W")

    def equations(self):
        yield self.Q_flow == self.G * (self.port_a.T - self.port_b.T)
        yield self.port_a.Q_flow == self.Q_flow
        yield self.port_b.Q_flow == -self.Q_flow


class FixedTemperature(Model):
    """Boundary at temperature T [K]."""

    T = Parameter(293.15, unit="K", min=0.0)
    port = HeatPort()

    def equations(self):
        yield self.port.T == self.T


class FixedHeatFlow(Model):
    """Boundary injecting Q_flow [W] into the connected component."""

    Q_flow = Parameter(0.0, unit="W")
    port = HeatPort()

    def equations(self):
        yield self.port.Q_flow == -self.Q_flow
