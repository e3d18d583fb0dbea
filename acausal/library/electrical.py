"""Analog electrical components (after Modelica.Electrical.Analog.Basic and .Ideal).

The ideal diode and switches (:class:`IdealDiode`, :class:`IdealClosingSwitch`,
:class:`IdealOpeningSwitch`) are hybrid: they switch at events (see ``docs/events.md``).
"""

from __future__ import annotations

from acausal.connectors import Pin, RealInput
from acausal.lang import Model, Parameter, Variable, der
from acausal.lang.events import Discrete
from acausal.math import if_else, pi, sin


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


class IdealSemiconductor(OnePort, partial=True):
    """The Modelica "ideal" formulation of a switching two-pole, with a path parameter.

    ``v = s·(1 if off else Ron) + Vknee``, ``i = s·(Goff if off else 1) + Goff·Vknee``: the
    characteristic is two straight lines (conducting with resistance ``Ron``, blocking with
    conductance ``Goff``) parametrised by ``s``, so only coefficients change between the
    modes and the structure of the equations (matching, BLT) is the same in both. A subclass
    yields the discrete equation of ``off``.

    Discrete variables
        ``off`` (boolean, start true): blocking.
    Parameters
        ``Ron`` [Ohm] (1e-5), ``Goff`` [S] (1e-5), ``Vknee`` [V] (0): forward resistance,
        backward conductance, forward threshold voltage.
    """

    Ron = Parameter(1e-5, unit="Ohm", min=0.0, description="forward state-on resistance")
    Goff = Parameter(1e-5, unit="S", min=0.0, description="backward state-off conductance")
    Vknee = Parameter(0.0, unit="V", min=0.0, description="forward threshold voltage")
    s = Variable(unit="1", description="path parameter of the characteristic")
    off = Discrete(True, kind="boolean", description="blocking")

    def equations(self):
        yield from super().equations()
        yield self.v == self.s * if_else(self.off, 1.0, self.Ron) + self.Vknee
        yield self.i == self.s * if_else(self.off, self.Goff, 1.0) + self.Goff * self.Vknee


class IdealDiode(IdealSemiconductor):
    """Ideal diode (Modelica.Electrical.Analog.Ideal.IdealDiode): ``off = s < 0``.

    Conducting (``v = Ron·i + Vknee`` roughly) while ``s >= 0``, blocking (``i = Goff·v``)
    while ``s < 0``; the relation ``s < 0`` is a zero crossing, so the diode switches at a
    state event. See :class:`IdealSemiconductor` for the parameters.
    """

    def equations(self):
        yield from super().equations()
        yield self.off == (self.s < 0)


class IdealClosingSwitch(IdealSemiconductor):
    """Ideal switch closed while its control signal is above 0.5 (a Boolean signal 0/1).

    After Modelica.Electrical.Analog.Ideal.IdealClosingSwitch (``Vknee`` should stay 0).
    The relation ``control.u > 0.5`` generates an event where the control signal crosses
    0.5, so a discrete control (a :class:`~acausal.library.signals.Pulse`, a relay) switches
    it at that event. See :class:`IdealSemiconductor` for the parameters.

    Connectors
        ``p``, ``n``: :class:`Pin`; ``control``: :class:`RealInput` (closed above 0.5).
    """

    control = RealInput()

    def equations(self):
        yield from super().equations()
        yield self.off == (self.control.u <= 0.5)


class IdealOpeningSwitch(IdealSemiconductor):
    """Ideal switch open while its control signal is above 0.5 (a Boolean signal 0/1).

    After Modelica.Electrical.Analog.Ideal.IdealOpeningSwitch; otherwise as
    :class:`IdealClosingSwitch`.
    """

    control = RealInput()

    def equations(self):
        yield from super().equations()
        yield self.off == (self.control.u > 0.5)
