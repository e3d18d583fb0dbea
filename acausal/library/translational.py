"""1-D translational mechanics (after Modelica.Mechanics.Translational)."""

from __future__ import annotations

from acausal.connectors import TranslationalFlange as Flange
from acausal.lang import Model, Parameter, Variable, der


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
