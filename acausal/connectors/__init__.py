"""Standard connectors of the physical domains (after the Modelica Standard Library).

Each connector pairs potential variables (equal across a connection) with flow variables
(summed to zero); fluid ports also carry a stream variable. Flows are positive *into* the
component, as in Modelica.
"""

from __future__ import annotations

from acausal.lang import Connector, Flow, Input, Output, Potential, Stream, StructuralParameter


class Pin(Connector):
    """Electrical pin: potential ``v`` [V], current ``i`` [A] into the component."""

    v = Potential(unit="V")
    i = Flow(unit="A")


class TranslationalFlange(Connector):
    """1-D translational flange: position ``s`` [m], cut force ``f`` [N]."""

    s = Potential(unit="m")
    f = Flow(unit="N")


class RotationalFlange(Connector):
    """1-D rotational flange: angle ``phi`` [rad], cut torque ``tau`` [N m]."""

    phi = Potential(unit="rad")
    tau = Flow(unit="N.m")


class HeatPort(Connector):
    """Thermal port: temperature ``T`` [K], heat flow rate ``Q_flow`` [W] into the component."""

    T = Potential(unit="K", start=293.15, nominal=300.0)
    Q_flow = Flow(unit="W")


class FluidPort(Connector):
    """Fluid port with stream enthalpy (Modelica.Fluid convention).

    ``p`` [Pa] potential, ``m_flow`` [kg/s] flow into the component, ``h_outflow`` [J/kg]
    the specific enthalpy that leaves the component through this port when it flows out.
    The value flowing in is ``inStream(port.h_outflow)``.
    """

    p = Potential(unit="Pa", start=1e5, nominal=1e5)
    m_flow = Flow(unit="kg/s")
    h_outflow = Stream(unit="J/kg", start=3e5, nominal=3e5)


class FluidPortXi(FluidPort):
    """Fluid port that also carries ``nXi`` independent mass fractions as stream variables."""

    nXi = StructuralParameter(1, type=int)

    def setup(self) -> None:
        self.declare("Xi_outflow", Stream(shape=self.nXi, unit="1", start=0.0))


class Frame(Connector):
    """Multibody frame: position ``r_0`` [m] and orientation ``R`` (3×3, world → frame) as
    potentials, cut force ``f`` [N] and cut torque ``t`` [N m] (resolved in the frame) as flows.

    Like Modelica's ``Frame`` this connector is overdetermined (9 orientation potentials for
    3 rotational degrees of freedom): kinematic loops must be cut by a joint that does not
    transmit orientation (a spherical joint), and components using it are exempt from the
    local balance check (the global structural check still applies).
    """

    _overdetermined = True
    r_0 = Potential(shape=3, unit="m", start=0.0)
    R = Potential(shape=(3, 3), unit="1", start=[[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    f = Flow(shape=3, unit="N")
    t = Flow(shape=3, unit="N.m")


class RealInput(Connector):
    """Signal input ``u``."""

    u = Input()


class RealOutput(Connector):
    """Signal output ``u`` (named like the input so that either side reads ``.u``)."""

    u = Output()


#: Namespaced aliases matching the Modelica library structure.
class electrical:  # noqa: N801 - namespace
    Pin = Pin


class translational:  # noqa: N801
    Flange = TranslationalFlange


class rotational:  # noqa: N801
    Flange = RotationalFlange


class thermal:  # noqa: N801
    HeatPort = HeatPort


class fluid:  # noqa: N801
    FluidPort = FluidPort
    FluidPortXi = FluidPortXi


class multibody:  # noqa: N801
    Frame = Frame


class signals:  # noqa: N801
    RealInput = RealInput
    RealOutput = RealOutput


__all__ = [
    "Pin", "TranslationalFlange", "RotationalFlange", "HeatPort", "FluidPort", "FluidPortXi",
    "Frame", "RealInput", "RealOutput", "electrical", "translational", "rotational", "thermal",
    "fluid", "multibody", "signals",
]
