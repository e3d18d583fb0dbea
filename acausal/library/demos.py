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
  ``m s'' + d s' + c s = 0`` from ``s(0) = 1``, ``v(0) = 0``;
* :class:`BouncingBall`: a ball dropped from ``h0`` bouncing with restitution ``e``
  (``reinit`` at each impact), held at rest once the bounces have died out (a hybrid model;
  impact ``n`` at ``t_n = t_1 (1 + 2 e (1 - e^(n-1)) / (1 - e))``, ``t_1 = sqrt(2 h0 / g)``).
"""

from __future__ import annotations

import casadi as ca

from acausal.lang import Model, Parameter, Variable, connect, der
from acausal.lang.events import Discrete, pre, reinit, when
from acausal.library.electrical import Capacitor, ConstantVoltage, Ground, Inductor, Resistor
from acausal.library.translational import Damper, Fixed, Mass, Spring
from acausal.math import if_else

__all__ = ["Pendulum", "RC", "RLC", "MassSpringDamper", "BouncingBall"]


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


class BouncingBall(Model):
    """A ball dropped from ``h`` = 1 m, bouncing on the ground with restitution ``e``.

    The formulation of the Modelica specification's bouncing ball: at an impact (``h``
    falls to 0) the velocity is reinitialised to ``-e·pre(v)``; the ``flying`` flag, cleared
    when an impact finds the ball on the ground without rebound (``h <= 0 and v <= 0``, or
    a rebound slower than ``v_min``), switches gravity off so the ball at rest is held at
    ``v = 0`` instead of chattering through infinitely many ever smaller bounces (the
    impacts accumulate at ``t_1 (1 + e) / (1 - e)``, ``t_1 = sqrt(2 h0 / g)``).

    States
        ``h`` [m] (start 1, fixed), ``v`` [m/s] (start 0, fixed).
    Discrete variables
        ``flying`` (boolean, start true), ``impact`` (boolean: ``h <= 0``), ``v_new``
        [m/s] (the velocity after the last impact).
    Parameters
        ``e`` (0.8), ``g`` [m/s2] (9.81), ``v_min`` [m/s] (1e-4: a rebound slower than this
        ends the flight; 0 gives the specification's model, which comes to rest at the
        accumulation point, when the bounces become too small for the root finder to
        separate and an impact finds ``v <= 0`` on the ground).
    """

    e = Parameter(0.8, unit="1", min=0.0, max=1.0, description="coefficient of restitution")
    g = Parameter(9.81, unit="m/s2", description="gravity")
    v_min = Parameter(1e-4, unit="m/s", min=0.0, description="slowest rebound")
    h = Variable(start=1.0, fixed=True, unit="m")
    v = Variable(start=0.0, fixed=True, unit="m/s")
    flying = Discrete(True, kind="boolean", description="in flight")
    impact = Discrete(False, kind="boolean", description="on or below the ground")
    v_new = Discrete(0.0, unit="m/s", description="velocity after the last impact")

    def equations(self):
        yield der(self.h) == self.v
        yield der(self.v) == if_else(self.flying, -self.g, 0.0)
        yield self.impact == (self.h <= 0.0)
        rebound = -self.e * pre(self.v)
        # the clause fires only with impact true, so edge(impact) is not pre(impact) there
        rising = ca.logic_not(pre(self.impact))
        v_new = if_else(ca.logic_and(rising, rebound > self.v_min), rebound, 0.0)
        yield when([ca.logic_and(self.h <= 0.0, self.v <= 0.0), self.impact],
                   self.v_new == v_new,
                   self.flying == (v_new > 0.0),
                   reinit(self.v, v_new))
