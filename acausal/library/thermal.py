"""Lumped heat transfer (after Modelica.Thermal.HeatTransfer).

The one home of the generic thermal parts: heat capacity, conductance and the two
boundaries. Domain libraries use these classes (the SRPV actuator's thermal network of
:mod:`acausal.components.srpv.thermal` does) instead of writing their own.

All heat flow rates ``Q_flow`` of :class:`~acausal.connectors.HeatPort` are positive into the
component.
"""

from __future__ import annotations

from collections.abc import Iterator

from acausal.connectors import HeatPort, RealInput, RealOutput
from acausal.lang import Equation, Model, Parameter, Variable, der

__all__ = ["HeatCapacitor", "ThermalConductor", "FixedTemperature", "FixedHeatFlow",
           "PrescribedHeatFlow", "TemperatureSensor"]


class HeatCapacitor(Model):
    """Lumped heat capacity at uniform temperature: ``C·dT/dt = Q_flow``.

    Connectors
        ``port``: :class:`HeatPort` (temperature ``T``, heat flow into the mass).
    States
        ``T`` [K] (start 293.15 K, a guess; ``HeatCapacitor(T={"start": ..., "fixed": True})``
        makes it an initial condition).
    Parameters
        ``C`` [J/K]: heat capacity (1).
    """

    C = Parameter(1.0, unit="J/K", min=0.0, description="heat capacity")
    port = HeatPort()
    T = Variable(unit="K", start=293.15, state_select="prefer")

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
        ``G`` [W/K]: conductance (1).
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
    """Boundary at a fixed temperature: any heat flow is absorbed.

    Connectors
        ``port``: :class:`HeatPort`.
    States
        none.
    Parameters
        ``T`` [K]: temperature (293.15).
    """

    T = Parameter(293.15, unit="K", min=0.0, description="fixed temperature")
    port = HeatPort()

    def equations(self) -> Iterator[Equation]:
        yield self.port.T == self.T


class FixedHeatFlow(Model):
    """Heat source with a constant rate ``Q_flow`` into the connected component.

    Connectors
        ``port``: :class:`HeatPort`.
    States
        none.
    Parameters
        ``Q_flow`` [W]: heat flow rate delivered through ``port`` (out of this source; 0).
    """

    Q_flow = Parameter(0.0, unit="W", description="heat flow rate delivered")
    port = HeatPort()

    def equations(self) -> Iterator[Equation]:
        yield self.port.Q_flow == -self.Q_flow


class PrescribedHeatFlow(Model):
    """Heat source with the rate given by a signal: ``Q_flow.u`` [W] into the connected part.

    Connectors
        ``port``: :class:`HeatPort`; ``Q_flow``: :class:`RealInput` (a relay's output, ...).
    States
        none.
    """

    Q_flow = RealInput()
    port = HeatPort()

    def equations(self) -> Iterator[Equation]:
        yield self.port.Q_flow == -self.Q_flow.u


class TemperatureSensor(Model):
    """Ideal temperature sensor: ``T.u`` is the port temperature [K]; no heat flows.

    Connectors
        ``port``: :class:`HeatPort`; ``T``: :class:`RealOutput`.
    States
        none.
    """

    port = HeatPort()
    T = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.T.u == self.port.T
        yield self.port.Q_flow == 0
