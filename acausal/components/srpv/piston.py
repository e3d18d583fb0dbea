"""Actuator piston: force balance of the paper's Equation 3 with LuGre friction.

Reference: the paper's Section 2.3.1 and Equation 3; srpv-physics.md §2.3 (force balance,
end stops) and §2.6 (LuGre friction, translational). The friction laws are
:func:`~acausal.components.srpv.lugre_zdot` and :func:`~acausal.components.srpv.lugre_force`.

The end stops are the paper's stiff penalty springs by default; ``end_stops="hard"`` selects
rigid stops with a coefficient of restitution instead (a hybrid model: ``when`` clauses,
``reinit`` of the velocity, a discrete contact state; see :class:`Piston`).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import casadi as ca

from acausal.components.srpv import laws
from acausal.connectors import HeatPort, TranslationalFlange
from acausal.errors import ParameterError
from acausal.lang import (
    Discrete,
    Equation,
    Model,
    Parameter,
    StructuralParameter,
    Variable,
    der,
    pre,
    reinit,
    when,
)
from acausal.math import if_else, max, noEvent

__all__ = ["Piston", "END_STOPS"]


#: Friction floor [N]: keeps the LuGre law defined when friction is scaled to zero.
F_EPS = 1e-3

#: The two end-stop models of :class:`Piston`: penalty springs (the paper's) or hard stops.
END_STOPS = ("spring", "hard")

#: Net pull [N] away from a hard stop that releases a held piston. Not zero, so that the
#: release condition ``contact·F_net < −F_RELEASE`` of a free piston (``contact = 0``) is a
#: constant, not a zero-crossing function that is identically zero.
F_RELEASE = 1e-6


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

    Hard end stops (``end_stops="hard"``). Instead of the springs, the stops are rigid and
    the impact is instantaneous (Newton's law of restitution). With ``F_net`` the sum of all
    forces but the stop's::

        when s > s_max (moving up):   reinit(v, −e·pre(v))  or hold,
        elsewhen s < s_min (down):    reinit(v, −e·pre(v))  or hold,
        elsewhen contact·F_net < 0:   release (contact = 0),
        m·der(v) = (1 − |contact|)·F_net,   F_es = −|contact|·F_net

    The piston is *held* at the stop (``reinit(v, 0)``, ``contact = ±1``) when the rebound
    speed ``e·|pre(v)|`` is at most ``v_stick`` and ``F_net`` pushes it into the stop; so a
    piston pressed against a stop comes to rest after a finite number of bounces instead of
    an infinite sequence that accumulates in time (Zeno). While held, ``der(v) = 0`` exactly
    and the stop carries ``F_net`` (``F_es``, positive up, is its reaction; zero while the
    piston is free); the piston is released when ``F_net`` pulls it away (by more than
    :data:`F_RELEASE`).
    The relations in the when bodies are evaluated at the event only (``noEvent``).
    With ``e = 1`` the stop is elastic, as the undamped spring is: the spring piston leaves
    the stop with the same speed, one contact duration later (about
    ``2.80·(3 m v²/(2 k_es))^(1/3)/v`` for the quadratic spring at the impact speed ``v``).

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
        With ``end_stops="hard"`` (``k_es`` unused): ``e_stop`` [-] (0.5), the coefficient
        of restitution, and ``v_stick`` [m/s] (1e-3), the rebound speed below which the
        piston is held.
    Discrete variables (``end_stops="hard"``)
        ``contact``: 0 free, +1 held at the upper stop, −1 held at the lower stop.
    Structural parameters
        ``end_stops``: ``"spring"`` (default, the paper's penalty springs) or ``"hard"``.
    """

    end_stops = StructuralParameter("spring", type=str,
                                    description="end-stop model: 'spring' or 'hard'")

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

    def setup(self) -> None:
        if self.end_stops not in END_STOPS:
            raise ParameterError(f"{self._qual('end_stops')}: expected one of {END_STOPS}, got "
                                 f"{self.end_stops!r}", path=self._qual("end_stops"),
                                 value=self.end_stops)
        if self.end_stops == "hard":
            self.declare("e_stop", Parameter(0.5, unit="1", min=0.0, max=1.0,
                                             description="coefficient of restitution"))
            self.declare("v_stick", Parameter(1e-3, unit="m/s", min=0.0,
                                              description="rebound speed held at a stop"))
            self.declare("contact", Discrete(0.0, kind="integer",
                                             description="0 free, +1/-1 held at upper/lower"))

    def equations(self) -> Iterator[Equation]:
        # F_EPS keeps the bristle law defined when friction is scaled to zero (g(v) > 0):
        fs = ca.fmax(self.fric_scale * self.Fs, F_EPS)
        fc = ca.fmax(self.fric_scale * self.Fc, F_EPS)
        yield self.flange_l.s == self.s
        yield self.flange_u.s == self.s
        yield self.flange_joint.s == self.s
        yield self.v == der(self.s)
        if self.end_stops == "hard":
            yield from self._hard_stops()
        else:  # the paper's penalty springs (equations in the order of the original model)
            yield self.F_es == self.k_es * (max(self.s_min - self.s, 0.0) ** 2
                                            - max(self.s - self.s_max, 0.0) ** 2)
        yield der(self.z) == laws.lugre_zdot(self.v, self.z, fs, fc, self.vs, self.sigma0)
        yield self.F_fric == laws.lugre_force(self.v, self.z, der(self.z), self.sigma0,
                                              self.sigma1, self.Fv)
        if self.end_stops != "hard":
            yield self.m * der(self.v) == (self.flange_l.f + self.flange_u.f
                                           + self.flange_joint.f - self.p_amb * self.A_rod
                                           + self.F_es - self.F_fric)
        yield self.heat.Q_flow == -self.F_fric * self.v

    def _hard_stops(self) -> Iterator[Any]:
        """Newton's law, the stop reaction and the impact / hold / release clauses of the
        hard stops. While held (``|contact| = 1``) the acceleration is exactly zero, not the
        difference of two equal forces, so that the held piston does not creep by rounding."""
        f_net = (self.flange_l.f + self.flange_u.f + self.flange_joint.f
                 - self.p_amb * self.A_rod - self.F_fric)
        held = ca.fabs(self.contact)
        yield self.m * der(self.v) == (1.0 - held) * f_net
        yield self.F_es == -held * f_net
        e, v_pre = self.e_stop, pre(self.v)
        # evaluated at the impact only: slow enough to stay, and pressed into the stop
        hold_u = noEvent(ca.logic_and(e * v_pre <= self.v_stick, f_net >= 0.0))
        hold_l = noEvent(ca.logic_and(-e * v_pre <= self.v_stick, f_net <= 0.0))
        yield (when(self.s > self.s_max,
                    self.contact == if_else(hold_u, 1.0, 0.0),
                    reinit(self.v, if_else(hold_u, 0.0, -e * v_pre)))
               .elsewhen(self.s < self.s_min,
                         self.contact == if_else(hold_l, -1.0, 0.0),
                         reinit(self.v, if_else(hold_l, 0.0, -e * v_pre)))
               .elsewhen(self.contact * f_net < -F_RELEASE,
                         self.contact == 0.0))
