"""Actuator piston: force balance of the paper's Equation 3 with LuGre friction.

Reference: the paper's Section 2.3.1 and Equation 3; srpv-physics.md §2.3 (force balance,
end stops) and §2.6 (LuGre friction, translational). The friction laws are
:func:`~acausal.components.srpv.lugre_zdot` and :func:`~acausal.components.srpv.lugre_force`.
"""

from __future__ import annotations

from collections.abc import Iterator

import casadi as ca

from acausal.components.srpv import laws
from acausal.connectors import HeatPort, TranslationalFlange
from acausal.lang import Equation, Model, Parameter, Variable, der
from acausal.math import max

__all__ = ["Piston"]


#: Friction floor [N]: keeps the LuGre law defined when friction is scaled to zero.
F_EPS = 1e-3

class Piston(Model):
    """Rigid piston and rod with end stops, LuGre friction and friction heating.

    Force balance (Eq. 3 written as Newton's law, srpv-physics.md §2.3)::

        m·der(v) = flange_l.f + flange_u.f + flange_joint.f − p_amb·A_rod + F_es − F_fric
        v = der(s)
        F_es = k_es·max(s_min − s, 0)² − k_es·max(s − s_max, 0)²
        der(z) = v − σ0·|v|·z/g(v),   g(v) = Fc + (Fs − Fc)·exp(−(v/vs)²)
        F_fric = σ0·z + σ1·der(z) + Fv·v
        heat.Q_flow = −F_fric·v

    The flange forces are the pressure forces of the two chambers (``flange_l`` to the
    lower, ``flange_u`` to the upper :class:`~acausal.components.srpv.chambers.Chamber`) and the
    joint force of the mechanism (``flange_joint``); ``m·der(v)`` is the d'Alembert force.
    The rod leaves the cylinder through the upper chamber and its end sees the ambient
    pressure (``p_amb·A_rod``, §2.3; set ``A_rod = 0`` to drop it). The end stops are stiff
    quadratic springs without damping, active beyond ``[s_min, s_max]``. LuGre friction
    (Canudas de Wit et al. 1995, srpv-physics.md §2.6) has the bristle deflection ``z`` as
    state and the six constants ``Fs, Fc, vs, Fv, σ0, σ1``; ``F_fric`` acts against the
    motion. The dissipated power ``F_fric·v`` leaves through ``heat`` into the piston's
    thermal mass (the paper's Section 2.3.3), so ``heat`` must be connected (to a
    :class:`~acausal.components.srpv.thermal.ThermalMass` or a fixed temperature).

    Connectors
        ``flange_l``, ``flange_u``, ``flange_joint``: :class:`TranslationalFlange`, all at
        the piston position ``s`` (positive up, i.e. closing the valve).
        ``heat``: :class:`HeatPort` (friction power out of the piston, ``Q_flow = −F·v``).
    States
        ``s`` [m] (start 0, fixed), ``v`` [m/s] (start 0, fixed), ``z`` [m] (start 0, fixed).
    Parameters
        ``m`` [kg]: piston and rod mass (§3: 0.5).
        ``s_min``, ``s_max`` [m]: stroke limits (§2.3: −0.0242, 0.0253).
        ``k_es`` [N/m²]: end-stop stiffness (§3: 1e9, i.e. 1000 N at 1 mm).
        ``A_rod`` [m²]: rod cross-section (§3: d_rod = 0.02 m → 3.1416e-4).
        ``p_amb`` [Pa]: ambient pressure on the rod end (§3: 1e5).
        ``Fs``, ``Fc`` [N]: static and Coulomb friction (§3: 40, 15).
        ``vs`` [m/s]: Stribeck velocity (§3: 0.002).
        ``Fv`` [N s/m]: viscous friction (§3: 200).
        ``sigma0`` [N/m]: bristle stiffness (§3: 2.5e6).
        ``sigma1`` [N s/m]: bristle damping (§3: 1000).
        ``fric_scale`` [-]: multiplies ``Fs`` and ``Fc`` (the Fig. 9 sweep knob, §3).
    """

    m = Parameter(0.5, unit="kg", min=0.0, description="piston and rod mass")
    s_min = Parameter(-0.0242, unit="m", description="lower end of stroke")
    s_max = Parameter(0.0253, unit="m", description="upper end of stroke")
    k_es = Parameter(1e9, unit="N/m2", min=0.0, description="end-stop stiffness")
    A_rod = Parameter(3.1416e-4, unit="m2", min=0.0, description="rod cross-section")
    p_amb = Parameter(1e5, unit="Pa", min=0.0, description="ambient pressure on the rod")
    Fs = Parameter(40.0, unit="N", min=0.0, description="static (breakaway) friction")
    Fc = Parameter(15.0, unit="N", min=0.0, description="Coulomb friction")
    vs = Parameter(0.002, unit="m/s", min=0.0, description="Stribeck velocity")
    Fv = Parameter(200.0, unit="N.s/m", min=0.0, description="viscous friction")
    sigma0 = Parameter(2.5e6, unit="N/m", min=0.0, description="bristle stiffness")
    sigma1 = Parameter(1000.0, unit="N.s/m", min=0.0, description="bristle damping")
    fric_scale = Parameter(1.0, unit="1", min=0.0, description="scale of Fs and Fc")

    flange_l = TranslationalFlange()
    flange_u = TranslationalFlange()
    flange_joint = TranslationalFlange()
    heat = HeatPort()

    s = Variable(start=0.0, fixed=True, unit="m", nominal=0.01, state_select="prefer",
                 description="piston position (up = closing)")
    v = Variable(start=0.0, fixed=True, unit="m/s", nominal=0.01, state_select="prefer",
                 description="piston velocity")
    z = Variable(start=0.0, fixed=True, unit="m", nominal=1e-5, description="bristle deflection")
    F_fric = Variable(unit="N", nominal=10.0, description="friction force (against v)")
    F_es = Variable(unit="N", nominal=100.0, description="end-stop force")

    def equations(self) -> Iterator[Equation]:
        # F_EPS keeps the bristle law defined when friction is scaled to zero (g(v) > 0):
        fs = ca.fmax(self.fric_scale * self.Fs, F_EPS)
        fc = ca.fmax(self.fric_scale * self.Fc, F_EPS)
        yield self.flange_l.s == self.s
        yield self.flange_u.s == self.s
        yield self.flange_joint.s == self.s
        yield self.v == der(self.s)
        yield self.F_es == self.k_es * (max(self.s_min - self.s, 0.0) ** 2
                                        - max(self.s - self.s_max, 0.0) ** 2)
        yield der(self.z) == laws.lugre_zdot(self.v, self.z, fs, fc, self.vs, self.sigma0)
        yield self.F_fric == laws.lugre_force(self.v, self.z, der(self.z), self.sigma0,
                                              self.sigma1, self.Fv)
        yield self.m * der(self.v) == (self.flange_l.f + self.flange_u.f + self.flange_joint.f
                                       - self.p_amb * self.A_rod + self.F_es - self.F_fric)
        yield self.heat.Q_flow == -self.F_fric * self.v
