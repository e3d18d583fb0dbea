"""Butterfly valve of the SRPV: compressible flow function, S-shaped characteristic, torque.

Reference: the paper's Section 2.2, Equations 1 and 2 and Figure 2; srpv-physics.md §1.3
(correction of Eq. 1 and its regularisation), §1.2 (torque coefficient and flow
characteristic data), §2.2 (valve–pipe coupling) and §3 (tables). The flow law is
:func:`~acausal.components.srpv.laws.valve_mass_flow`.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from acausal.components.srpv import laws
from acausal.components.srpv.connectors import GasPort
from acausal.components.srpv.medium import Air
from acausal.connectors import RotationalFlange
from acausal.functions import spline
from acausal.lang import Equation, Model, Parameter, Variable
from acausal.math import Expr, abs, if_else, noEvent, pi, sin

__all__ = ["Valve", "FLOW_CHARACTERISTIC", "TORQUE_COEFFICIENT", "shape_deviation",
           "piston_aero_force"]

#: S-shaped area factor f(α) of the butterfly valve, α in degrees from closed
#: (srpv-physics.md §3, monotone PCHIP).
FLOW_CHARACTERISTIC = spline(
    [0.0, 5.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0],
    [1e-4, 6e-4, 3e-3, 0.012, 0.03, 0.08, 0.16, 0.28, 0.45, 0.66, 0.87, 1.0],
    name="valve flow characteristic f(alpha)")

#: Dynamic torque coefficient K(α) = T/(Δp·D³), α in degrees from closed (vendor Ct table,
#: srpv-physics.md §1.2, PCHIP).
TORQUE_COEFFICIENT = spline(
    [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0],
    [0.0, 0.007, 0.014, 0.022, 0.033, 0.050, 0.087, 0.143, 0.215, 0.0],
    name="valve torque coefficient K(alpha)")


def shape_deviation(alpha_deg: Expr | np.ndarray, shape: Expr) -> Expr | np.ndarray:
    """The paper's angle-dependent deviation factor ``1 + shape·sin(α_deg·3π/90)``.

    Sections 5.5 and 5.6 (Figure 14) multiply K(α) and f(α) by it: it is 1 at 0, 30, 60 and
    90° and ``1 ± shape`` at 15, 45 and 75°. ``alpha_deg`` may be an expression, a number or
    a numpy array (then the result is an array).
    """
    arg = alpha_deg * (3.0 * pi / 90.0)
    return 1.0 + shape * (np.sin(arg) if isinstance(arg, np.ndarray) else sin(arg))


def piston_aero_force(alpha_deg: Any, dp: Any, D: Any, ratio: Any) -> Any:  # noqa: N803
    """Aerodynamic force at the piston, ``K(α)·|Δp|·D³·dφ/ds`` (srpv-physics.md §2.5).

    The closing torque of the disc (the paper's Eq. 2 with the reference table
    :data:`TORQUE_COEFFICIENT`, no scale or shape deviation) carried through the linkage by
    virtual work. One formula for the set-pressure design
    (:func:`~acausal.components.srpv.actuator.design_set_pressure`) and for model-based estimators
    that rebuild the piston force balance from measured signals.

    Parameters
    ----------
    alpha_deg : float or casadi.SX
        Disc angle from closed [deg].
    dp : float or casadi.SX
        Pressure difference across the valve [Pa]; the torque closes the valve for both flow
        directions, so only ``|dp|`` counts.
    D : float or casadi.SX
        Nominal diameter [m].
    ratio : float or casadi.SX
        Transmission ratio ``dφ/ds`` [rad/m] at the piston position of ``alpha_deg``
        (:func:`~acausal.components.srpv.laws.transmission_ratio`).

    Returns
    -------
    float or casadi.SX
        Force on the piston [N], positive in the closing direction.
    """
    return TORQUE_COEFFICIENT(alpha_deg) * abs(dp) * D**3 * ratio


class Valve(Model):
    """Butterfly valve between two pipe cells: zero volume, no states.

    Mass flow (the paper's Eq. 1 with the correction of srpv-physics.md §1.3)::

        ṁ = sgn(p_a − p_b)·f(α)·A_ref·ψ(p_min/p_max)·sqrt(2·ρ_hi·p_max)

    through :func:`~acausal.components.srpv.laws.valve_mass_flow`: choked for
    ``p_min/p_max ≤ r_crit``, symmetric in the flow direction (``ρ_hi`` on the high-pressure
    side), linear for ``|Δp| < dp_lin``. ``A_ref = π D²/4``; ``f(α)`` is the S-shaped
    characteristic ``f_table`` (PCHIP of the §3 table) with the dimension and shape
    deviations of the paper's Section 5.6 (Figure 16), in the form the paper gives for the
    torque (Section 5.5: the same "schema")::

        f(α) = flow_scale·f_table(α_deg)·(1 + flow_shape·sin(α_deg·3π/90))

    (:func:`shape_deviation`: no deviation at 0, 30, 60 and 90°); ``|flow_shape| < 1`` keeps
    ``f > 0``.

    The valve is a zero-volume interface between the last upstream and the first downstream
    cell (§2.2): the mass flux is ``ṁ`` at both faces, the momentum flows are ``ṁ·u_a + p_a·A``
    and ``ṁ·u_b + p_b·A`` (the difference is the axial force on the valve body) and the energy
    flow is ``ṁ·h₀`` at both faces with the stagnation enthalpy ``h₀ = c_p T + u²/2`` of the
    donor cell, so the valve is isenthalpic.

    Aerodynamic torque (the paper's Eq. 2)::

        T_aero = aero_scale·K(α)·(1 + aero_shape·sin(α_deg·3π/90))·|p_a − p_b|·D³

    with ``K`` the PCHIP table ``K_table``; it acts in the closing direction for both flow
    directions (symmetric disc, §1.2), so the connected mechanism receives ``−T_aero``
    (``flange.tau = T_aero``, the torque the disc takes from the mechanism). The scale and
    shape factors are the sensitivity knobs of the paper's Figures 13–16 (§3).

    Connectors
        ``port_a``, ``port_b``: :class:`~acausal.components.srpv.connectors.GasPort` (flux role),
        to the ``"volume"`` ends of the upstream pipe (its ``port_b``) and the downstream
        pipe (its ``port_a``).
        ``flange``: :class:`RotationalFlange`, disc angle ``phi = α`` [rad] (0 closed,
        π/2 open) from the mechanism.
    States
        none (the disc inertia belongs to the actuator's mechanism, §2.2).
    Parameters
        ``D`` [m]: nominal diameter (§3: 0.1). ``dp_lin`` [Pa]: linear zone (§3: 200).
        ``flow_scale``, ``flow_shape``, ``aero_scale``, ``aero_shape`` [-]: sensitivity
        knobs (1, 0, 1, 0).
    Replaceable
        ``medium`` (Air), ``f_table``, ``K_table`` (tables of α in degrees).
    """

    medium = Air
    f_table = FLOW_CHARACTERISTIC
    K_table = TORQUE_COEFFICIENT

    D = Parameter(0.1, unit="m", min=0.0, description="nominal diameter")
    dp_lin = Parameter(200.0, unit="Pa", min=0.0, description="linear zone of the flow law")
    flow_scale = Parameter(1.0, unit="1", min=0.0, description="scale of f(alpha)")
    flow_shape = Parameter(0.0, unit="1", min=-1.0, max=1.0,
                           description="shape deviation of f(alpha)")
    aero_scale = Parameter(1.0, unit="1", description="scale of the aerodynamic torque")
    aero_shape = Parameter(0.0, unit="1", description="shape deviation of K(alpha)")

    port_a = GasPort()
    port_b = GasPort()
    flange = RotationalFlange()

    m_flow = Variable(unit="kg/s", nominal=0.1, description="mass flow rate from a to b")
    alpha_deg = Variable(unit="deg", nominal=45.0, description="disc angle from closed")
    f_alpha = Variable(unit="1", nominal=0.1, description="area factor f(alpha)")
    K_alpha = Variable(unit="1", nominal=0.05, description="torque coefficient K(alpha)")
    dp = Variable(unit="Pa", nominal=1e5, description="pressure difference p_a - p_b")
    h0 = Variable(unit="J/kg", nominal=3e5, description="stagnation enthalpy of the donor")
    T_aero = Variable(unit="N.m", nominal=10.0, description="aerodynamic closing torque")

    def equations(self) -> Iterator[Equation]:
        md = self.medium
        a, b = self.port_a, self.port_b
        area = pi * self.D**2 / 4.0
        yield self.alpha_deg == self.flange.phi * (180.0 / pi)
        yield self.f_alpha == (self.flow_scale * self.f_table(self.alpha_deg)
                               * shape_deviation(self.alpha_deg, self.flow_shape))
        yield self.K_alpha == self.K_table(self.alpha_deg)
        yield self.dp == a.p - b.p
        yield self.m_flow == laws.valve_mass_flow(a.p, b.p, md.rho(a.p, a.T), md.rho(b.p, b.T),
                                                  self.f_alpha * area, md.kappa, self.dp_lin)
        # noEvent: the upwind choice of h0 follows the flow direction of a smooth flow law (a
        # modelling choice: the switch at zero flow generates no state event).
        yield self.h0 == if_else(noEvent(self.m_flow >= 0.0), md.h(a.T) + 0.5 * a.u**2,
                                 md.h(b.T) + 0.5 * b.u**2)
        shape = shape_deviation(self.alpha_deg, self.aero_shape)
        yield self.T_aero == (self.aero_scale * self.K_alpha * shape * abs(self.dp)
                              * self.D**3)
        # fluxes through the two faces (positive into the valve)
        yield a.m_flow == self.m_flow
        yield a.I_flow == self.m_flow * a.u
        yield a.E_flow == self.m_flow * self.h0
        yield b.m_flow == -self.m_flow
        yield b.I_flow == -self.m_flow * b.u
        yield b.E_flow == -self.m_flow * self.h0
        yield self.flange.tau == self.T_aero
