"""Sensing line: the small pipe from the downstream main pipe to the lower chamber.

Reference: the paper's Section 2.1 ("the hydraulic resistance of this pipe dominates the time
constant of the valve dynamics"); srpv-physics.md §2.5 (capillary with laminar and turbulent
parts) and §3 (d_s = 1.2 mm, L_s = 1 m, ζ_s = 1.5). The law is
:func:`~acausal.components.srpv.laws.sensing_line_flow`.
"""

from __future__ import annotations

from collections.abc import Iterator

from acausal.components.srpv import laws
from acausal.components.srpv.medium import Air
from acausal.connectors import FluidPort
from acausal.lang import Equation, Model, Parameter, Variable, inStream

__all__ = ["SensingLine"]


class SensingLine(Model):
    """Capillary resistance without volume: ``Δp = R_lam·ṁ + R_t·ṁ|ṁ|`` (§2.5).

    ``R_lam = 128 μ L/(π d⁴ ρ)``, ``R_t = ζ/(2ρA²)``, solved explicitly for ``ṁ`` by
    :func:`~acausal.components.srpv.laws.sensing_line_flow` (odd in ``Δp``, C¹ at zero flow). The
    density is taken at the mean pressure and the mean temperature of the gas arriving at
    the two ends (``inStream``). The line is adiabatic and isenthalpic
    (``port_a.h_outflow = inStream(port_b.h_outflow)`` and vice versa) and stores no mass,
    so it adds no state (a lumped line volume would add two, srpv-physics.md §2.8).

    Connectors
        ``port_a``, ``port_b``: :class:`FluidPort` (``port_a`` at the main-pipe tap,
        ``port_b`` at the lower chamber); ``m_flow`` is positive from ``a`` to ``b``.
    States
        none.
    Parameters
        ``d`` [m] (1.2e-3), ``L`` [m] (1.0), ``zeta`` [-] (1.5); the viscosity is
        ``medium.mu``.
    Replaceable
        ``medium`` (default Air).
    """

    medium = Air
    d = Parameter(1.2e-3, unit="m", min=0.0, description="inner diameter")
    L = Parameter(1.0, unit="m", min=0.0, description="length")
    zeta = Parameter(1.5, unit="1", min=0.0, description="turbulent loss coefficient")

    port_a = FluidPort()
    port_b = FluidPort()
    m_flow = Variable(unit="kg/s", nominal=1e-5, description="mass flow rate from a to b")
    rho = Variable(unit="kg/m3", nominal=2.0, description="density of the line gas")

    def equations(self) -> Iterator[Equation]:
        md = self.medium
        a, b = self.port_a, self.port_b
        T_mean = 0.5 * (md.T_from_h(inStream(a.h_outflow)) + md.T_from_h(inStream(b.h_outflow)))
        yield self.rho == md.rho(0.5 * (a.p + b.p), T_mean)
        yield self.m_flow == laws.sensing_line_flow(a.p - b.p, self.rho, md.mu, self.d,
                                                    self.L, self.zeta)
        yield a.m_flow == self.m_flow
        yield a.m_flow + b.m_flow == 0.0
        yield a.h_outflow == inStream(b.h_outflow)
        yield b.h_outflow == inStream(a.h_outflow)
