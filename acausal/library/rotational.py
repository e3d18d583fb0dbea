"""1-D rotational mechanics (after Modelica.Mechanics.Rotational)."""

from __future__ import annotations

from acausal.connectors import RealInput
from acausal.connectors import RotationalFlange as Flange
from acausal.lang import Model, Parameter, Variable, der
from acausal.lang.events import Discrete
from acausal.library.hybrid import PartialFriction


class Inertia(Model):
    """Rotating inertia ``J dw/dt = tau_a + tau_b``; states phi, w. Parameter J [kg m2]."""

    J = Parameter(1.0, unit="kg.m2", min=0.0)
    flange_a = Flange()
    flange_b = Flange()
    phi = Variable(unit="rad", state_select="prefer")
    w = Variable(unit="rad/s", state_select="prefer")

    def equations(self):
        yield self.flange_a.phi == self.phi
        yield self.flange_b.phi == self.phi
        yield der(self.phi) == self.w
        yield self.J * der(self.w) == self.flange_a.tau + self.flange_b.tau


class Spring(Model):
    """Torsion spring ``tau = c (phi_rel - phi_rel0)``. Parameter c [N m/rad]."""

    c = Parameter(1.0, unit="N.m/rad", min=0.0)
    phi_rel0 = Parameter(0.0, unit="rad")
    flange_a = Flange()
    flange_b = Flange()
    tau = Variable(unit="N.m")

    def equations(self):
        yield self.tau == self.c * (self.flange_b.phi - self.flange_a.phi - self.phi_rel0)
        yield self.flange_b.tau == self.tau
        yield self.flange_a.tau == -self.tau


class Fixed(Model):
    """Flange fixed at angle phi0 [rad]."""

    phi0 = Parameter(0.0, unit="rad")
    flange = Flange()

    def equations(self):
        yield self.flange.phi == self.phi0


class Torque(Model):
    """Torque given by the signal ``tau.u`` [N m] acting on the flange (positive direction)."""

    tau = RealInput()
    flange = Flange()

    def equations(self):
        yield self.flange.tau == -self.tau.u


class BearingFriction(PartialFriction):
    """Coulomb friction with stiction in a bearing (after Modelica's ``BearingFriction``).

    The two flanges are rigidly connected; the friction torque ``tau = tau_prop·w ±
    tau_Coulomb`` while sliding, within ``[-tau_Stiction, tau_Stiction]`` while stuck,
    acts against the support (fixed). Mode logic: :class:`~acausal.library.hybrid.
    PartialFriction`.

    Connectors
        ``flange_a``, ``flange_b``: :class:`RotationalFlange`.
    Parameters
        ``tau_prop`` [N.m.s/rad] (0), ``tau_Coulomb`` [N.m] (1), ``tau_Stiction`` [N.m] (1;
        at least ``tau_Coulomb``).
    """

    tau_prop = Parameter(0.0, unit="N.m.s/rad", min=0.0)
    tau_Coulomb = Parameter(1.0, unit="N.m", min=0.0)
    tau_Stiction = Parameter(1.0, unit="N.m", min=0.0)
    flange_a = Flange()
    flange_b = Flange()
    phi = Variable(unit="rad")
    w = Variable(unit="rad/s", description="angular velocity")
    a = Variable(unit="rad/s2", description="angular acceleration")
    tau = Variable(unit="N.m", description="friction torque (positive against w)")

    def equations(self):
        yield self.flange_a.phi == self.phi
        yield self.flange_b.phi == self.phi
        yield self.w == der(self.phi)
        yield self.a == der(self.w)
        yield 0 == self.flange_a.tau + self.flange_b.tau - self.tau
        yield from self.friction_equations(self.w, self.a, self.tau_Stiction)
        yield self.tau == self.friction_force(self.tau_prop * self.w + self.tau_Coulomb,
                                              self.tau_prop * self.w - self.tau_Coulomb)


class Clutch(PartialFriction):
    """Dry clutch engaged by a normal force signal (after Modelica's ``Clutch``).

    ``fn = fn_max·f_normalized.u``; with ``fn > 0`` the transmitted torque is
    ``cgeo·fn·mu`` against the relative angular velocity ``w_rel`` while slipping and at
    most ``peak·cgeo·fn·mu`` while stuck; with ``fn <= 0`` the clutch is free (``free``,
    no torque). Mode logic: :class:`~acausal.library.hybrid.PartialFriction`.

    Connectors
        ``flange_a``, ``flange_b``: :class:`RotationalFlange`; ``f_normalized``:
        :class:`RealInput` (normal force over ``fn_max``, 0..1).
    States
        ``phi_rel`` [rad], ``w_rel`` [rad/s] (preferred): angle and angular velocity of
        ``flange_b`` relative to ``flange_a``.
    Parameters
        ``mu`` [1] (Coulomb friction coefficient, 0.5), ``peak`` [1] (stiction over Coulomb
        friction, >= 1, 1), ``cgeo`` [m] (geometry constant, 1), ``fn_max`` [N] (1).
    """

    mu = Parameter(0.5, unit="1", min=0.0, description="friction coefficient")
    peak = Parameter(1.0, unit="1", min=1.0, description="stiction / Coulomb friction")
    cgeo = Parameter(1.0, unit="m", min=0.0, description="geometry constant")
    fn_max = Parameter(1.0, unit="N", min=0.0, description="maximum normal force")
    flange_a = Flange()
    flange_b = Flange()
    f_normalized = RealInput()
    phi_rel = Variable(unit="rad", start=0.0, state_select="prefer")
    w_rel = Variable(unit="rad/s", start=0.0, state_select="prefer")
    a_rel = Variable(unit="rad/s2")
    tau = Variable(unit="N.m", description="transmitted torque")
    fn = Variable(unit="N", description="normal force")
    free = Discrete(False, kind="boolean", description="not engaged (fn <= 0)")

    def equations(self):
        yield self.phi_rel == self.flange_b.phi - self.flange_a.phi
        yield self.w_rel == der(self.phi_rel)
        yield self.a_rel == der(self.w_rel)
        yield self.flange_b.tau == self.tau
        yield self.flange_a.tau == -self.tau
        yield self.fn == self.fn_max * self.f_normalized.u
        yield self.free == (self.fn <= 0)
        f0 = self.mu * self.cgeo * self.fn
        yield from self.friction_equations(self.w_rel, self.a_rel, self.peak * f0, self.free)
        yield self.tau == self.friction_force(f0, -f0)
