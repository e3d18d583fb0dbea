"""Demo models: small complete models with known solutions, used in the docs and the tests.

Each is a whole system built from the library's components (like the models of Modelica's
``Examples`` packages), not a component to reuse, and not one of the example *scripts* of
``examples/``. One definition of each serves the demo script ``examples/pendulum_demo.py``,
the README, ``docs/`` and the tests (which vary start values and parameters through
overrides, e.g. ``ac.compile(Pendulum, {"vx.start": 0.3})``):

* :class:`Pendulum`: a point mass on a rigid massless rod in Cartesian coordinates, the
  classic index-3 DAE (Pantelides differentiates the constraint twice, 2 states remain);
* :class:`RC`: a constant voltage charging a capacitor through a resistor,
  ``c.v(t) = V (1 - exp(-t / (R C)))`` from ``c.v(0) = 0``;
* :class:`RLC`: a series RLC circuit driven by a constant voltage (2 states);
* :class:`MassSpringDamper`: a mass on a spring and a damper to a fixed point,
  ``m s'' + d s' + c s = 0`` from ``s(0) = 1``, ``v(0) = 0``.
"""

from __future__ import annotations

from acausal.lang import Model, Parameter, Variable, connect, der
from acausal.library.electrical import Capacitor, ConstantVoltage, Ground, Inductor, Resistor
from acausal.library.translational import Damper, Fixed, Mass, Spring

__all__ = ["Pendulum", "RC", "RLC", "MassSpringDamper"]


class Pendulum(Model):
    """Point mass on a rigid massless rod, in Cartesian coordinates (index 3).

    ``x`` and ``vx`` are fixed at the start; ``y``, ``vy`` and the rod force per length ``F``
    follow from the constraint ``x² + y² = L²`` and its derivatives.
    """

    L = Parameter(1.0, unit="m", min=0.0, description="rod length")
    m = Parameter(1.0, unit="kg", min=0.0, description="mass")
    g = Parameter(9.81, unit="m/s2", description="gravity")
    x = Variable(start=0.3, fixed=True, unit="m")
    y = Variable(start=-0.95, unit="m")
    vx = Variable(start=0.0, fixed=True, unit="m/s")
    vy = Variable(unit="m/s")
    F = Variable(unit="N/m", description="rod force per unit length")

    def equations(self):
        yield der(self.x) == self.vx
        yield der(self.y) == self.vy
        yield self.m * der(self.vx) == -self.F * self.x
        yield self.m * der(self.vy) == -self.F * self.y - self.m * self.g
        yield self.x ** 2 + self.y ** 2 == self.L ** 2


class RC(Model):
    """A constant voltage ``src.V`` charging ``c`` through ``r`` from ``c.v = 0``."""

    src = ConstantVoltage(V=2.0)
    r = Resistor(R=10.0)
    c = Capacitor(C=0.1, v={"start": 0.0, "fixed": True})
    g = Ground()

    def equations(self):
        connect(self.src.p, self.r.p)
        connect(self.r.n, self.c.p)
        connect(self.c.n, self.g.p)
        connect(self.src.n, self.g.p)
        return []


class RLC(Model):
    """Series RLC circuit driven by a constant voltage: states ``l.i`` and ``c.v``."""

    src = ConstantVoltage(V=1.0)
    r = Resistor(R=0.5)
    l = Inductor(L=1.0)  # noqa: E741
    c = Capacitor(C=1.0)
    g = Ground()

    def equations(self):
        connect(self.src.p, self.r.p)
        connect(self.r.n, self.l.p)
        connect(self.l.n, self.c.p)
        connect(self.c.n, self.g.p)
        connect(self.src.n, self.g.p)
        return []


class MassSpringDamper(Model):
    """Mass ``m`` on spring ``k`` and damper ``d`` to a fixed point, released from s = 1."""

    m = Mass(m=1.0, s={"start": 1.0, "fixed": True}, v={"start": 0.0, "fixed": True})
    k = Spring(c=4.0)
    d = Damper(d=0.4)
    f = Fixed()

    def equations(self):
        connect(self.f.flange, self.k.flange_a)
        connect(self.k.flange_b, self.m.flange_a)
        connect(self.f.flange, self.d.flange_a)
        connect(self.d.flange_b, self.m.flange_a)
        return []
