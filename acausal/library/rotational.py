"""1-D rotational mechanics (after Modelica.Mechanics.Rotational)."""

from __future__ import annotations

from acausal.connectors import RotationalFlange as Flange
from acausal.lang import Model, Parameter, Variable, der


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
