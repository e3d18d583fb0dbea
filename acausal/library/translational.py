"""1-D translational mechanics (after Modelica.Mechanics.Translational)."""

from __future__ import annotations

from acausal.connectors import RealInput
from acausal.connectors import TranslationalFlange as Flange
from acausal.lang import Model, Parameter, Variable, der
from acausal.library.hybrid import PartialFriction


class Mass(Model):
    """Sliding mass ``m a = f_a + f_b``; states s and v. Parameter m [kg]."""

    m = Parameter(1.0, unit="kg", min=0.0)
    flange_a = Flange()
    flange_b = Flange()
    s = Variable(unit="m", state_select="prefer")
    v = Variable(unit="m/s", state_select="prefer")

    def equations(self):
        yield self.flange_a.s == self.s
        yield self.flange_b.s == self.s
        yield der(self.s) == self.v
        yield self.m * der(self.v) == self.flange_a.f + self.flange_b.f


class Spring(Model):
    """Linear spring ``f = c (s_rel - s_rel0)``. Parameters c [N/m], s_rel0 [m]."""

    c = Parameter(1.0, unit="N/m", min=0.0)
    s_rel0 = Parameter(0.0, unit="m")
    flange_a = Flange()
    flange_b = Flange()
    f = Variable(unit="N")

    def equations(self):
        yield self.f == self.c * (self.flange_b.s - self.flange_a.s - self.s_rel0)
        yield self.flange_b.f == self.f
        yield self.flange_a.f == -self.f


class Damper(Model):
    """Linear damper ``f = d dv_rel``. Parameter d [N s/m]."""

    d = Parameter(1.0, unit="N.s/m", min=0.0)
    flange_a = Flange()
    flange_b = Flange()
    f = Variable(unit="N")

    def equations(self):
        yield self.f == self.d * der(self.flange_b.s - self.flange_a.s)
        yield self.flange_b.f == self.f
        yield self.flange_a.f == -self.f


class Fixed(Model):
    """Flange fixed at position s0 [m]."""

    s0 = Parameter(0.0, unit="m")
    flange = Flange()

    def equations(self):
        yield self.flange.s == self.s0


class ConstantForce(Model):
    """Force F [N] acting on the flange (pushing in the positive direction)."""

    F = Parameter(1.0, unit="N")
    flange = Flange()

    def equations(self):
        yield self.flange.f == -self.F


class RigidRod(Model):
    """Massless rigid connection ``s_b = s_a + L``."""

    L = Parameter(0.0, unit="m")
    flange_a = Flange()
    flange_b = Flange()

    def equations(self):
        yield self.flange_b.s == self.flange_a.s + self.L
        yield self.flange_a.f + self.flange_b.f == 0


class Force(Model):
    """Force given by the signal ``f.u`` [N] acting on the flange (positive direction)."""

    f = RealInput()
    flange = Flange()

    def equations(self):
        yield self.flange.f == -self.f.u


class MassWithFriction(PartialFriction):
    """Sliding mass with Coulomb friction and stiction against its (fixed) support.

    After Modelica's ``MassWithStopAndFriction`` without the stops; the mode logic is
    :class:`~acausal.library.hybrid.PartialFriction`. The friction force is ``f = F_prop·v
    ± F_Coulomb`` while sliding and anything in ``[-F_Stiction, F_Stiction]`` while stuck:
    the mass sticks while the applied force stays within the stiction limit and slides
    otherwise, until its velocity returns to zero. ``v`` is a state in every mode (while
    stuck the acceleration is zero).

    Connectors
        ``flange_a``, ``flange_b``: :class:`TranslationalFlange` (rigidly attached).
    States
        ``s`` [m], ``v`` [m/s].
    Parameters
        ``m`` [kg] (1), ``F_prop`` [N.s/m] (viscous, 0), ``F_Coulomb`` [N] (1),
        ``F_Stiction`` [N] (1; must be at least ``F_Coulomb``).
    """

    m = Parameter(1.0, unit="kg", min=0.0)
    F_prop = Parameter(0.0, unit="N.s/m", min=0.0, description="velocity dependent friction")
    F_Coulomb = Parameter(1.0, unit="N", min=0.0, description="Coulomb friction force")
    F_Stiction = Parameter(1.0, unit="N", min=0.0, description="maximum static friction force")
    flange_a = Flange()
    flange_b = Flange()
    s = Variable(unit="m", state_select="prefer")
    v = Variable(unit="m/s", state_select="prefer")
    a = Variable(unit="m/s2")
    f = Variable(unit="N", description="friction force (positive against v)")

    def equations(self):
        yield self.flange_a.s == self.s
        yield self.flange_b.s == self.s
        yield der(self.s) == self.v
        yield der(self.v) == self.a
        yield self.m * self.a == self.flange_a.f + self.flange_b.f - self.f
        yield from self.friction_equations(self.v, self.a, self.F_Stiction)
        yield self.f == self.friction_force(self.F_prop * self.v + self.F_Coulomb,
                                            self.F_prop * self.v - self.F_Coulomb)
