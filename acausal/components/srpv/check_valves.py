"""Check valve and pressure-relief valve: poppet valves that switch with hysteresis.

Both are orifices between two :class:`~acausal.connectors.FluidPort` s with the compressible
flow law of the paper's Eq. 1 (:func:`~acausal.components.srpv.laws.valve_mass_flow`, the law of
the reducer orifices), whose area is switched by a discrete state: the poppet is either seated
(closed, leakage area only) or lifted (open). It lifts when the pressure difference across it
rises to the *cracking* pressure and reseats when it falls to the lower *reseat* pressure; the
band between the two is the hysteresis (a real poppet's spring preload against the seat area
versus the larger lifted area, and its friction). Both switchings are state events: their
instants are located by the integrator's root finder, not by the output grid.

:class:`CheckValve`
    Lets gas pass from ``port_a`` to ``port_b`` once ``p_a − p_b`` reaches ``dp_crack``
    (a small pressure), and closes against reverse flow when it falls below ``dp_reseat``.
:class:`ReliefValve`
    Protects a volume at ``port_a`` against over-pressure: vents into ``port_b`` (usually an
    :class:`~acausal.components.srpv.boundaries.Ambient`) when the gauge pressure
    ``p_a − p_b`` reaches the set (cracking) pressure ``p_crack`` and recloses at
    ``p_reseat`` (the blowdown ``p_crack − p_reseat``).

The poppet's travel and mass are not modelled: it opens and closes instantaneously.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from acausal.components.srpv import laws
from acausal.components.srpv.medium import Air
from acausal.connectors import FluidPort
from acausal.lang import Discrete, Model, Parameter, Variable, initial, inStream, pre, when
from acausal.math import if_else, noEvent

__all__ = ["HysteresisValve", "CheckValve", "ReliefValve"]


class HysteresisValve(Model, partial=True):
    """A poppet valve with a discrete open state switched with hysteresis (partial).

    With ``dp = p_a − p_b`` and the thresholds ``dp_open > dp_close`` of the subclass::

        when initial():          open = 1 if dp > dp_open, 0 if dp < dp_close, else pre(open)
        elsewhen dp > dp_open:   open = 1
        elsewhen dp < dp_close:  open = 0
        A = A_leak + (A_open − A_leak)·open
        ṁ = valve_mass_flow(p_a, p_b, ρ_a, ρ_b, A, κ, dp_lin)     (positive from a to b)

    Isenthalpic, no volume, as the reducer orifices. At the start the poppet is lifted above
    the cracking and seated below the reseat pressure difference; in the band between them
    it is as the start value of ``open`` says (0, closed; ``open={"start": 1.0}`` for open).

    Connectors
        ``port_a`` (inlet, the protected side), ``port_b`` (outlet): :class:`FluidPort`.
    States
        none; the discrete variable ``open`` (boolean).
    Parameters
        ``A_open`` [m²]: flow area when open; ``A_leak`` [m²] (0): leakage area when closed;
        ``dp_lin`` [Pa] (200): linear zone of the flow law. The thresholds: see subclasses.
    Replaceable
        ``medium`` (default Air).
    """

    medium = Air
    A_open = Parameter(1e-5, unit="m2", min=0.0, description="flow area when open")
    A_leak = Parameter(0.0, unit="m2", min=0.0, description="leakage area when closed")
    dp_lin = Parameter(200.0, unit="Pa", min=0.0, description="linear zone of the flow law")

    port_a = FluidPort()
    port_b = FluidPort()
    open = Discrete(0.0, kind="boolean", description="poppet lifted (1) or seated (0)")
    dp = Variable(unit="Pa", nominal=1e5, description="pressure difference p_a - p_b")
    m_flow = Variable(unit="kg/s", nominal=1e-4, description="mass flow rate from a to b")

    def thresholds(self) -> tuple[Any, Any]:
        """``(dp_open, dp_close)``: the pressure differences at which the valve opens and
        closes (expressions of the subclass's parameters)."""
        raise NotImplementedError

    def equations(self) -> Iterator[Any]:
        md = self.medium
        a, b = self.port_a, self.port_b
        dp_open, dp_close = self.thresholds()
        yield self.dp == a.p - b.p
        # noEvent: evaluated at the start event only
        at_start = if_else(noEvent(self.dp > dp_open), 1.0,
                           if_else(noEvent(self.dp < dp_close), 0.0, pre(self.open)))
        yield (when(initial(), self.open == at_start)
               .elsewhen(self.dp > dp_open, self.open == 1.0)
               .elsewhen(self.dp < dp_close, self.open == 0.0))
        area = self.A_leak + (self.A_open - self.A_leak) * self.open
        rho_a = md.rho(a.p, md.T_from_h(inStream(a.h_outflow)))
        rho_b = md.rho(b.p, md.T_from_h(inStream(b.h_outflow)))
        yield self.m_flow == laws.valve_mass_flow(a.p, b.p, rho_a, rho_b, area, md.kappa,
                                                  self.dp_lin)
        yield a.m_flow == self.m_flow
        yield a.m_flow + b.m_flow == 0.0
        yield a.h_outflow == inStream(b.h_outflow)
        yield b.h_outflow == inStream(a.h_outflow)


class CheckValve(HysteresisValve):
    """Non-return valve: opens from ``a`` to ``b`` at ``dp_crack``, closes at ``dp_reseat``.

    See :class:`HysteresisValve` for the equations. Closed (and without leakage, the
    default ``A_leak = 0``) it blocks the flow in both directions; it reseats before the
    flow reverses as long as ``dp_reseat >= 0``.

    Parameters
        ``dp_crack`` [Pa] (2e4): cracking pressure difference; ``dp_reseat`` [Pa] (5e3):
        reseat pressure difference, below ``dp_crack``; ``A_open`` [m²] (1e-5),
        ``A_leak`` [m²] (0), ``dp_lin`` [Pa] (200).
    """

    dp_crack = Parameter(2e4, unit="Pa", description="cracking pressure difference")
    dp_reseat = Parameter(5e3, unit="Pa", description="reseat pressure difference")

    def thresholds(self) -> tuple[Any, Any]:
        return self.dp_crack, self.dp_reseat


class ReliefValve(HysteresisValve):
    """Pressure-relief valve: vents ``a`` into ``b`` above the set pressure ``p_crack``.

    The set and reseat pressures are gauge pressures, ``p_a − p_b`` (the outlet is usually
    the ambient). See :class:`HysteresisValve` for the equations.

    Parameters
        ``p_crack`` [Pa] (2e5): set (cracking) gauge pressure; ``p_reseat`` [Pa] (1.8e5):
        reseat gauge pressure, below ``p_crack`` (10 % blowdown); ``A_open`` [m²] (2e-6),
        ``A_leak`` [m²] (0), ``dp_lin`` [Pa] (200).
    """

    A_open = Parameter(2e-6, unit="m2", min=0.0, description="flow area when open")
    p_crack = Parameter(2e5, unit="Pa", description="set (cracking) gauge pressure")
    p_reseat = Parameter(1.8e5, unit="Pa", description="reseat gauge pressure")

    def thresholds(self) -> tuple[Any, Any]:
        return self.p_crack, self.p_reseat
