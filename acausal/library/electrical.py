"""Analog electrical components (after Modelica.Electrical.Analog.Basic)."""

from __future__ import annotations

from acausal.connectors import Pin
from acausal.lang import Model, Parameter, Variable, der
from acausal.math import pi, sin


class OnePort(Model, partial=True):
    """Two pins ``p`` and ``n``; voltage ``v = p.v - n.v`` and current ``i`` from p to n."""

    p = Pin()
    n = Pin()
    v = Variable(unit="V")
    i = Variable(unit="A")

    def equations(self):
        yield self.v == self.p.v - self.n.v
        yield 0 == self.p.i + self.n.i
        yield self.i == self.p.i


class Resistor(OnePort):
    """Ohm's law ``v = R i``. Parameter R [Ohm]."""

    R = Parameter(1.0, unit="Ohm", min=0.0)

    def equations(self):
        yield from super().equations()
        yield self.v == self.R * self.i


class Capacitor(OnePort):
    """``C dv/dt = i``. Parameter C [F]; state v."""

    C = Parameter(1.0, unit="F", min=0.0)

    def equations(self):
        yield from super().equations()
        yield self.C * der(self.v) == self.i


class Inductor(OnePort):
    """``L di/dt = v``. Parameter L [H]; state i."""

    L = Parameter(1.0, unit="H", min=0.0)

    def equations(self):
        yield from super().equations()
        yield self.L * der(self.i) == self.v


class ConstantVoltage(OnePort):
    """Ideal voltage source ``v = V``. Parameter V [V]."""

    V = Parameter(1.0, unit="V")

    def equations(self):
        yield from super().equations()
        yield self.v == self.V


class SineVoltage(OnePort):
    """``v = offset + V sin(2π f t)``. Parameters V [V], f [Hz], offset [V]."""

    V = Parameter(1.0, unit="V")
    f = Parameter(1.0, unit="Hz", min=0.0)
    offset = Parameter(0.0, unit="V")

    def equations(self):
        from acausal.lang import time

        yield from super().equations()
        yield self.v == self.offset + self.V * sin(2 * pi * self.f * time)


class ConstantCurrent(OnePort):
    """Ideal current source ``i = I``. Parameter I [A]."""

    I = Parameter(1.0, unit="A")  # noqa: E741

    def equations(self):
        yield from super().equations()
        yield self.i == self.I


class Ground(Model):
    """Reference potential ``p.v = 0``."""

    p = Pin()

    def equations(self):
        yield self.p.v == 0
