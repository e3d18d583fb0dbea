"""Variable-volume actuator chambers (the paper's Listing 1).

Reference: the paper's Section 2.3.2, Equation 4 and Listing 1; srpv-physics.md §2.4
(chamber volumes and balances) and §2.7 (position-dependent wall conductance).
"""

from __future__ import annotations

from collections.abc import Iterator

from acausal.components.srpv.medium import Air
from acausal.connectors import FluidPort, HeatPort, TranslationalFlange
from acausal.errors import ParameterError
from acausal.lang import (
    Equation,
    Model,
    Parameter,
    StructuralParameter,
    Variable,
    actualStream,
    der,
)
from acausal.math import pi

__all__ = ["Chamber"]


class Chamber(Model):
    """Gas volume closed by a moving piston: mass and energy balance of Listing 1.

    Equations (the paper's Listing 1 and Eq. 4; srpv-physics.md §2.4)::

        V = V0 + orientation·A·(flange.s − s_ref)
        der(V·ρ)   = Σ ports.m_flow
        der(V·ρ·u) = Σ ports.m_flow·actualStream(ports.h_outflow) − p·der(V)
                     + heat.Q_flow + wall.Q_flow
        flange.f   = −orientation·p·A          (Listing 1: medium.p = −flange.f/area)
        wall.Q_flow = h_wall·(π·d·x + A)·(wall.T − T),   x = V/A (wetted length)

    with ``ρ = medium.rho(p, T)``, ``u = medium.u(T)``, and ``h_outflow = medium.h(T)`` at
    every port. ``orientation = +1`` is the lower chamber (volume grows when the piston moves
    up, ``s_ref = s_min``), ``−1`` the upper chamber (``V = V0 + A·(s_max − s)`` with
    ``s_ref = s_max``). The gas pushes the piston with ``orientation·p·A``.

    The balances are written on ``V·ρ`` and ``V·ρ·u`` with ``der()`` of the expressions (chain
    rule); the volume is a variable tied to the flange position, so ``der(V)`` is found by
    index reduction. States: ``p`` and ``T`` (2 per chamber, srpv-physics.md §2.8). Both
    balances contain ``der(p)`` and ``der(T)``, so the compiler solves them as a linear
    system of size 2 (torn to 1).

    Connectors
        ``flange``: :class:`TranslationalFlange` to the piston (position ``s``, force).
        ``ports[i]``, ``i < n_ports``: :class:`FluidPort` (pressure, mass flow into the
        chamber, specific enthalpy).
        ``heat``: :class:`HeatPort`, heat flow straight into the gas (e.g. from the piston
        through a :class:`~acausal.components.srpv.thermal.ThermalConductor` of ``h·A_p``).
        ``wall``: :class:`HeatPort` to the cylinder wall, through the wetted-area
        conductance above (§2.7). Unconnected, it carries no heat (``wall.T = T``).
    States
        ``p`` [Pa] (start 2e5), ``T`` [K] (start 293.15); both fixed start values, change
        them with ``Chamber(p=1.5e5, T=300.0)``.
    Parameters
        ``V0`` [m³]: dead volume at ``s = s_ref`` (§3: 1.5e-4).
        ``A`` [m²]: piston area acting on the gas (§3: lower 3.848e-3, upper annulus
        3.534e-3).
        ``s_ref`` [m]: reference position (``s_min`` = −0.0242 for the lower, ``s_max`` =
        0.0253 for the upper chamber).
        ``d`` [m]: cylinder bore for the wetted wall area (§3: 0.07).
        ``h_wall`` [W/(m² K)]: heat-transfer coefficient to the wall (§3: 30).
    Structural parameters
        ``n_ports`` (int, default 1), ``orientation`` (+1 or −1, default +1).
    Replaceable
        ``medium`` (default :data:`~acausal.components.srpv.medium.Air`).
    """

    medium = Air
    n_ports = StructuralParameter(1, type=int, description="number of fluid ports")
    orientation = StructuralParameter(1, type=int, description="+1 lower, -1 upper chamber")

    V0 = Parameter(1.5e-4, unit="m3", min=0.0, description="dead volume")
    A = Parameter(3.848e-3, unit="m2", min=0.0, description="piston area")
    s_ref = Parameter(-0.0242, unit="m", description="position where V = V0")
    d = Parameter(0.07, unit="m", min=0.0, description="bore (wetted wall)")
    h_wall = Parameter(30.0, unit="W/(m2.K)", min=0.0, description="wall heat transfer coeff.")

    flange = TranslationalFlange()
    heat = HeatPort()
    wall = HeatPort()

    p = Variable(start=2e5, fixed=True, unit="Pa", nominal=1e5, min=0.0,
                 state_select="prefer", description="pressure")
    T = Variable(start=293.15, fixed=True, unit="K", nominal=300.0, min=0.0,
                 state_select="prefer", description="temperature")
    V = Variable(start=2e-4, unit="m3", nominal=1e-4, description="volume")
    m = Variable(start=5e-4, unit="kg", nominal=1e-3, description="gas mass")

    def setup(self) -> None:
        if self.orientation not in (1, -1):
            raise ParameterError(f"{self._qual('orientation')}: expected +1 (lower) or -1 "
                                 f"(upper), got {self.orientation!r}",
                                 path=self._qual("orientation"), value=self.orientation)
        self.declare("ports", FluidPort[self.n_ports])

    def equations(self) -> Iterator[Equation]:
        md = self.medium
        rho = md.rho(self.p, self.T)
        sign = float(self.orientation)
        m_flows = [port.m_flow for port in self.ports]
        h_in = [port.m_flow * actualStream(port.h_outflow) for port in self.ports]
        # translational mechanics interface
        yield self.V == self.V0 + sign * self.A * (self.flange.s - self.s_ref)
        yield self.flange.f == -sign * self.p * self.A
        # mass balance
        yield self.m == self.V * rho
        yield der(self.V * rho) == sum(m_flows)
        # energy balance (dU = dQ + dW)
        yield der(self.V * rho * md.u(self.T)) == (sum(h_in) - self.p * der(self.V)
                                                    + self.heat.Q_flow + self.wall.Q_flow)
        # ports
        for port in self.ports:
            yield port.p == self.p
            yield port.h_outflow == md.h(self.T)
        yield self.heat.T == self.T
        x_wet = self.V / self.A
        yield self.wall.Q_flow == self.h_wall * (pi * self.d * x_wet + self.A) * (
            self.wall.T - self.T)
