"""Analog electrical components (after Modelica.Electrical.Analog: Basic, Ideal, Sources,
Sensors).

Conventions as in the Modelica Standard Library: a two-pin component's voltage is
``v = p.v - n.v`` and its current ``i`` flows from ``p`` through the component to ``n``;
currents of :class:`~acausal.connectors.Pin` are positive into the component. A source's
``v`` (``i``) is the voltage (current) it imposes in that sense.

Conditional connectors are written with a structural parameter and ``setup()``: the
resistors' ``useHeatPort=True`` adds a :class:`~acausal.connectors.HeatPort` ``heatPort``
(the loss power flows out of it, the resistance follows its temperature), and
:class:`RotationalEMF`'s ``useSupport=True`` adds the support flange (otherwise the housing
is fixed, as MSL's implicitly grounded support).

The ideal diode and switches (:class:`IdealDiode`, :class:`IdealClosingSwitch`,
:class:`IdealOpeningSwitch`) are hybrid: they switch at events (see ``docs/events.md``), as do
the step, ramp and pulse sources (time events).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from acausal.connectors import HeatPort, Pin, RealInput, RealOutput
from acausal.connectors import RotationalFlange as Flange
from acausal.lang import (
    Constant,
    Equation,
    Model,
    Parameter,
    StructuralParameter,
    Variable,
    der,
    time,
)
from acausal.lang.events import Discrete, sample, when
from acausal.math import if_else, pi, sin

__all__ = [
    "OnePort", "TwoPort", "ConditionalHeatPort", "Resistor", "Conductor", "VariableResistor",
    "Capacitor", "Inductor", "RotationalEMF", "EMF", "Transformer", "Gyrator", "Ground",
    "IdealOpAmpLimited", "ConstantVoltage", "StepVoltage", "RampVoltage", "SineVoltage",
    "PulseVoltage", "SignalVoltage", "ConstantCurrent", "StepCurrent", "RampCurrent",
    "SineCurrent", "PulseCurrent", "SignalCurrent", "PotentialSensor", "VoltageSensor",
    "CurrentSensor", "PowerSensor", "IdealSemiconductor", "IdealDiode", "IdealClosingSwitch",
    "IdealOpeningSwitch"
]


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


class TwoPort(Model, partial=True):
    """Two ports ``(p1, n1)`` and ``(p2, n2)`` with voltages ``v1``, ``v2`` and currents
    ``i1``, ``i2``.

    After MSL's ``TwoPort``: ``v1 = p1.v - n1.v``, ``i1 = p1.i`` (into ``p1``, out of
    ``n1``), and the same for port 2.
    """

    p1 = Pin()
    n1 = Pin()
    p2 = Pin()
    n2 = Pin()
    v1 = Variable(unit="V", description="voltage of port 1")
    v2 = Variable(unit="V", description="voltage of port 2")
    i1 = Variable(unit="A", start=0.0, description="current into p1")
    i2 = Variable(unit="A", start=0.0, description="current into p2")

    def equations(self) -> Iterator[Equation]:
        yield self.v1 == self.p1.v - self.n1.v
        yield self.v2 == self.p2.v - self.n2.v
        yield 0 == self.p1.i + self.n1.i
        yield 0 == self.p2.i + self.n2.i
        yield self.i1 == self.p1.i
        yield self.i2 == self.p2.i


class ConditionalHeatPort(Model, partial=True):
    """The optional heat port and temperature dependence of MSL's ``ConditionalHeatPort``.

    ``useHeatPort=True`` (structural) declares ``heatPort`` (a
    :class:`~acausal.connectors.HeatPort`), the parameters ``T_ref`` [K] (300.15, reference
    temperature) and ``alpha`` [1/K] (0, temperature coefficient) and the variable
    ``LossPower`` [W]: the device temperature is ``heatPort.T`` and the dissipated power
    leaves through the port (``heatPort.Q_flow = -LossPower``). With ``useHeatPort=False``
    (default) the device is at its reference temperature: no heat port and no temperature
    parameters, so the component is exactly the plain one. (MSL has a parameter ``T``, the
    fixed device temperature, in that case; connect a
    :class:`~acausal.library.thermal.FixedTemperature` to ``heatPort`` for the same.)
    """

    useHeatPort = StructuralParameter(False, type=bool, description="enable heatPort")

    def setup(self) -> None:
        if self.useHeatPort:
            self.declare("T_ref", Parameter(300.15, unit="K", min=0.0,
                                            description="reference temperature"))
            self.declare("alpha", Parameter(0.0, unit="1/K",
                                            description="linear temperature coefficient"))
            self.declare("heatPort", HeatPort())
            self.declare("LossPower", Variable(unit="W", description="loss power"))

    def temperature_factor(self) -> Any:
        """``1 + alpha (heatPort.T - T_ref)`` with a heat port, else 1."""
        if self.useHeatPort:
            return 1 + self.alpha * (self.heatPort.T - self.T_ref)
        return 1

    def heat_equations(self, power: Any) -> Iterator[Equation]:
        """With a heat port: ``LossPower = power`` leaves through it."""
        if self.useHeatPort:
            yield self.LossPower == power
            yield self.heatPort.Q_flow == -self.LossPower


class Resistor(OnePort, ConditionalHeatPort):
    """Linear resistor ``v = R i``; with a heat port ``R_actual = R (1 + alpha (T - T_ref))``.

    After Modelica.Electrical.Analog.Basic.Resistor. With ``useHeatPort=True`` the
    resistance follows the temperature ``T = heatPort.T`` and the loss ``v i`` flows out of
    ``heatPort`` (see :class:`ConditionalHeatPort`). MSL asserts ``1 + alpha (T - T_ref) >
    0`` at run time; this model does not check it.

    Connectors
        ``p``, ``n``: :class:`Pin`; ``heatPort``: :class:`HeatPort` if ``useHeatPort``.
    Parameters
        ``R`` [Ohm] (1, >= 0; resistance at ``T_ref``); with ``useHeatPort``: ``T_ref`` [K]
        (300.15), ``alpha`` [1/K] (0).
    Structural parameters
        ``useHeatPort`` (False).
    """

    R = Parameter(1.0, unit="Ohm", min=0.0, description="resistance at T_ref")

    def equations(self):
        yield from super().equations()
        yield self.v == self.R * self.temperature_factor() * self.i
        yield from self.heat_equations(self.v * self.i)


class Conductor(OnePort, ConditionalHeatPort):
    """Linear conductor ``i = G v``, temperature dependent with the optional heat port.

    ``G_actual = G / (1 + alpha (T - T_ref))`` with a heat port. After
    Modelica.Electrical.Analog.Basic.Conductor; the optional heat port as for
    :class:`Resistor`.

    Connectors
        ``p``, ``n``: :class:`Pin`; ``heatPort`` if ``useHeatPort``.
    Parameters
        ``G`` [S] (1; conductance at ``T_ref``); with ``useHeatPort``: ``T_ref`` [K]
        (300.15), ``alpha`` [1/K] (0).
    Structural parameters
        ``useHeatPort`` (False).
    """

    G = Parameter(1.0, unit="S", description="conductance at T_ref")

    def equations(self):
        yield from super().equations()
        yield self.i == self.G / self.temperature_factor() * self.v
        yield from self.heat_equations(self.v * self.i)


class VariableResistor(OnePort, ConditionalHeatPort):
    """Resistor with the resistance given by a signal: ``v = R.u i``.

    ``R_actual = R.u``, times ``1 + alpha (T - T_ref)`` with a heat port. After
    Modelica.Electrical.Analog.Basic.VariableResistor (the signal should not cross zero).
    Optional heat port as for :class:`Resistor`.

    Connectors
        ``p``, ``n``: :class:`Pin`; ``R``: :class:`RealInput` [Ohm]; ``heatPort`` if
        ``useHeatPort``.
    Parameters
        with ``useHeatPort``: ``T_ref`` [K] (300.15), ``alpha`` [1/K] (0).
    Structural parameters
        ``useHeatPort`` (False).
    """

    R = RealInput()
    R_actual = Variable(unit="Ohm", description="actual resistance")

    def equations(self):
        yield from super().equations()
        yield self.R_actual == self.R.u * self.temperature_factor()
        yield self.v == self.R_actual * self.i
        yield from self.heat_equations(self.v * self.i)


class Capacitor(OnePort):
    """``C dv/dt = i``. Parameter C [F]; state v."""

    C = Parameter(1.0, unit="F", min=0.0, description="capacitance")

    def equations(self):
        yield from super().equations()
        yield self.C * der(self.v) == self.i


class Inductor(OnePort):
    """``L di/dt = v``. Parameter L [H]; state i."""

    L = Parameter(1.0, unit="H", min=0.0, description="inductance")

    def equations(self):
        yield from super().equations()
        yield self.L * der(self.i) == self.v


class ConstantVoltage(OnePort):
    """Ideal voltage source ``v = V``. Parameter V [V]."""

    V = Parameter(1.0, unit="V", description="source voltage")

    def equations(self):
        yield from super().equations()
        yield self.v == self.V


class SineVoltage(OnePort):
    """``v = offset + V sin(2π f t)``. Parameters V [V], f [Hz], offset [V]."""

    V = Parameter(1.0, unit="V", description="voltage amplitude")
    f = Parameter(1.0, unit="Hz", min=0.0, description="frequency")
    offset = Parameter(0.0, unit="V", description="voltage offset")

    def equations(self):
        yield from super().equations()
        yield self.v == self.offset + self.V * sin(2 * pi * self.f * time)


class ConstantCurrent(OnePort):
    """Ideal current source ``i = I``. Parameter I [A]."""

    I = Parameter(1.0, unit="A", description="source current")  # noqa: E741

    def equations(self):
        yield from super().equations()
        yield self.i == self.I


class Ground(Model):
    """Reference potential ``p.v = 0``."""

    p = Pin()

    def equations(self):
        yield self.p.v == 0


class RotationalEMF(Model):
    """Electromotive force: the ideal electro-mechanical transformer of a DC machine.

    After Modelica.Electrical.Analog.Basic.RotationalEMF: ``v = k w``, ``tau = -k i`` with
    ``w`` the speed of ``flange`` relative to the support, ``tau`` the torque on the flange
    (``flange.tau = tau``: a positive current drives the flange forward). With
    ``useSupport=False`` (default) the support is fixed internally (MSL: implicitly
    grounded); ``useSupport=True`` adds the flange ``support``, which takes the reaction
    torque ``-tau``.

    Connectors
        ``p``, ``n``: :class:`Pin`; ``flange``: :class:`RotationalFlange`; ``support`` if
        ``useSupport``.
    Parameters
        ``k`` [N.m/A] (1): transformation coefficient (torque constant = back-EMF
        constant in V.s/rad).
    Structural parameters
        ``useSupport`` (False).
    """

    useSupport = StructuralParameter(False, type=bool, description="enable support flange")
    k = Parameter(1.0, unit="N.m/A", description="transformation coefficient")
    p = Pin()
    n = Pin()
    flange = Flange()
    v = Variable(unit="V", description="voltage drop p - n")
    i = Variable(unit="A", description="current from p to n")
    phi = Variable(unit="rad", description="flange angle relative to the support")
    w = Variable(unit="rad/s", description="flange speed relative to the support")
    tau = Variable(unit="N.m", description="torque on the flange")
    tauElectrical = Variable(unit="N.m", description="electrical torque (= -tau)")

    def setup(self) -> None:
        if self.useSupport:
            self.declare("support", Flange())

    def equations(self) -> Iterator[Equation]:
        yield self.v == self.p.v - self.n.v
        yield 0 == self.p.i + self.n.i
        yield self.i == self.p.i
        if self.useSupport:
            yield self.phi == self.flange.phi - self.support.phi
            yield self.support.tau == -self.tau
        else:
            yield self.phi == self.flange.phi
        yield self.w == der(self.phi)
        yield self.k * self.w == self.v
        yield self.tau == -self.k * self.i
        yield self.tauElectrical == -self.tau
        yield self.tau == self.flange.tau


#: The older MSL name of :class:`RotationalEMF`.
EMF = RotationalEMF


class Transformer(TwoPort):
    """Two coupled inductors: ``v1 = L1 di1/dt + M di2/dt``, ``v2 = M di1/dt + L2 di2/dt``.

    After Modelica.Electrical.Analog.Basic.Transformer (currents into ``p1`` and ``p2``).
    ``M**2 < L1 L2`` keeps two states ``i1``, ``i2``; perfect coupling (``M**2 = L1 L2``)
    leaves one, which the index reduction finds.

    Connectors
        ``p1``, ``n1``, ``p2``, ``n2``: :class:`Pin`.
    Parameters
        ``L1`` [H] (1), ``L2`` [H] (1): primary and secondary inductances; ``M`` [H] (1):
        coupling inductance.
    """

    L1 = Parameter(1.0, unit="H", description="primary inductance")
    L2 = Parameter(1.0, unit="H", description="secondary inductance")
    M = Parameter(1.0, unit="H", description="coupling inductance")

    def equations(self) -> Iterator[Equation]:
        yield from super().equations()
        yield self.v1 == self.L1 * der(self.i1) + self.M * der(self.i2)
        yield self.v2 == self.M * der(self.i1) + self.L2 * der(self.i2)


class Gyrator(TwoPort):
    """Gyrator ``i1 = G2 v2``, ``i2 = -G1 v1``: it inverts impedances.

    After Modelica.Electrical.Analog.Basic.Gyrator: a load impedance ``Z`` on port 2 is
    seen at port 1 as ``1/(G1 G2 Z)`` (a capacitor becomes an inductor).

    Connectors
        ``p1``, ``n1``, ``p2``, ``n2``: :class:`Pin`.
    Parameters
        ``G1`` [S] (1), ``G2`` [S] (1): gyration conductances.
    """

    G1 = Parameter(1.0, unit="S", description="primary gyration conductance")
    G2 = Parameter(1.0, unit="S", description="secondary gyration conductance")

    def equations(self) -> Iterator[Equation]:
        yield from super().equations()
        yield self.i1 == self.G2 * self.v2
        yield self.i2 == -self.G1 * self.v1


class IdealOpAmpLimited(Model):
    """Ideal operational amplifier with the output limited to the supply pins' voltages.

    After Modelica.Electrical.Analog.Ideal.IdealOpAmpLimited: no current into any input or
    supply pin, infinite gain inside the limits (``in_p.v = in_n.v``, the virtual short of
    negative feedback), ``out.v = VMax.v`` or ``VMin.v`` outside. Written, as in MSL, with
    a path parameter ``s``: ``in_p.v - in_n.v = s + 1`` for ``s < -1``, ``s - 1`` for ``s >
    1``, else 0; ``out.v = VMin.v`` for ``s < -1``, ``VMax.v`` for ``s > 1``, else
    ``(VMax.v - VMin.v) s/2 + (VMax.v + VMin.v)/2``. The relations on ``s`` are zero
    crossings: the amplifier enters and leaves saturation at state events, and within each
    mode the equations are linear (no Newton iteration across the corners).

    Connectors
        ``in_p``, ``in_n``: :class:`Pin` (inputs); ``out``: :class:`Pin` (output, the current
        comes from outside the circuit); ``VMax``, ``VMin``: :class:`Pin` (the limits;
        connect voltage sources).
    """

    in_p = Pin()
    in_n = Pin()
    out = Pin()
    VMax = Pin()
    VMin = Pin()
    vin = Variable(unit="V", description="input voltage in_p.v - in_n.v")
    s = Variable(unit="1", start=0.0, description="path parameter of the characteristic")
    unit_voltage = Constant(1.0, unit="V", description="1 V: voltage of the path parameter")

    def equations(self) -> Iterator[Equation]:
        yield self.in_p.i == 0
        yield self.in_n.i == 0
        yield self.VMax.i == 0
        yield self.VMin.i == 0
        yield self.vin == self.in_p.v - self.in_n.v
        s, lo, hi = self.s, self.s < -1, self.s > 1
        yield self.vin == if_else(lo, s + 1, if_else(hi, s - 1, 0.0)) * self.unit_voltage
        linear = (self.VMax.v - self.VMin.v) * s / 2 + (self.VMax.v + self.VMin.v) / 2
        yield self.out.v == if_else(lo, self.VMin.v, if_else(hi, self.VMax.v, linear))


# --------------------------------------------------------------------------------------
# sources (after Modelica.Electrical.Analog.Sources)
# --------------------------------------------------------------------------------------


def _step(height: Any, start: Any) -> Any:
    """``0`` before ``start``, ``height`` from then on (a time event at ``start``)."""
    return if_else(time < start, 0.0, height)


def _ramp(height: Any, duration: Any, start: Any) -> Any:
    """MSL's ``Ramp`` without offset: 0, a linear rise over ``duration``, ``height``."""
    rising = (time - start) * height / duration
    return if_else(time < start, 0.0, if_else(time < start + duration, rising, height))


class _Pulsed(Model, partial=True):
    """The timing of MSL's ``Pulse`` (``width`` percent of each ``period`` from
    ``startTime``), written as :class:`~acausal.library.blocks.sources.Pulse` with two ``sample``
    clocks; fixed at flattening."""

    width = Parameter(50.0, unit="1", min=0.0, max=100.0, description="percent of the period")
    period = Parameter(1.0, unit="s", min=0.0, description="time for one period")
    offset = Parameter(0.0, description="value before and between pulses")
    startTime = Parameter(0.0, unit="s", description="time of the first pulse")
    on = Discrete(False, kind="boolean", description="inside a pulse")

    def pulse(self) -> Iterator[Any]:
        """The when clause that switches ``on`` at the pulse edges."""
        fall = self.startTime + self.width / 100.0 * self.period
        yield when(sample(self.startTime, self.period), self.on == 1).elsewhen(
            sample(fall, self.period), self.on == 0)

    def level(self, amplitude: Any) -> Any:
        """``offset + amplitude`` inside a pulse, ``offset`` outside."""
        return self.offset + if_else(self.on, amplitude, 0.0)


class StepVoltage(OnePort):
    """Step voltage source: ``offset`` before ``startTime``, ``offset + V`` from then on.

    The step is a time event. Parameters ``V`` [V] (1), ``offset`` [V] (0), ``startTime``
    [s] (0).
    """

    V = Parameter(1.0, unit="V", description="height of step")
    offset = Parameter(0.0, unit="V", description="voltage offset")
    startTime = Parameter(0.0, unit="s", description="time of the step")

    def equations(self):
        yield from super().equations()
        yield self.v == self.offset + _step(self.V, self.startTime)


class RampVoltage(OnePort):
    """Ramp voltage source: ``offset``, rising by ``V`` over ``duration`` from ``startTime``.

    Time events at both corners. Parameters ``V`` [V] (1), ``duration`` [s] (2, > 0),
    ``offset`` [V] (0), ``startTime`` [s] (0).
    """

    V = Parameter(1.0, unit="V", description="height of ramp")
    duration = Parameter(2.0, unit="s", min=1e-60, description="duration of ramp")
    offset = Parameter(0.0, unit="V", description="voltage offset")
    startTime = Parameter(0.0, unit="s", description="start of the ramp")

    def equations(self):
        yield from super().equations()
        yield self.v == self.offset + _ramp(self.V, self.duration, self.startTime)


class PulseVoltage(OnePort, _Pulsed):
    """Pulse voltage source: ``offset + V`` for ``width`` percent of each ``period``.

    From ``startTime`` on, else ``offset``; both edges are time events, the timing is fixed
    at flattening.

    Parameters
        ``V`` [V] (1), ``width`` [%] (50), ``period`` [s] (1), ``offset`` [V] (0),
        ``startTime`` [s] (0).
    Discrete variables
        ``on`` (boolean): inside a pulse.
    """

    V = Parameter(1.0, unit="V", description="amplitude of pulse")
    offset = Parameter(0.0, unit="V", description="voltage before and between pulses")

    def equations(self):
        yield from super().equations()
        yield from self.pulse()
        yield self.v == self.level(self.V)


class SignalVoltage(Model):
    """Voltage source driven by a signal: ``p.v - n.v = v.u``.

    After Modelica.Electrical.Analog.Sources.SignalVoltage (the input is named ``v`` as in
    MSL, so the branch voltage is only ``v.u``).

    Connectors
        ``p``, ``n``: :class:`Pin`; ``v``: :class:`RealInput` [V].
    """

    p = Pin()
    n = Pin()
    v = RealInput()
    i = Variable(unit="A", description="current from p to n through the source")

    def equations(self) -> Iterator[Equation]:
        yield self.v.u == self.p.v - self.n.v
        yield 0 == self.p.i + self.n.i
        yield self.i == self.p.i


class StepCurrent(OnePort):
    """Step current source: ``offset`` before ``startTime``, ``offset + I`` from then on.

    The step is a time event. Parameters ``I`` [A] (1), ``offset`` [A] (0), ``startTime``
    [s] (0).
    """

    I = Parameter(1.0, unit="A", description="height of step")  # noqa: E741
    offset = Parameter(0.0, unit="A", description="current offset")
    startTime = Parameter(0.0, unit="s", description="time of the step")

    def equations(self):
        yield from super().equations()
        yield self.i == self.offset + _step(self.I, self.startTime)


class RampCurrent(OnePort):
    """Ramp current source: ``offset``, rising by ``I`` over ``duration`` from ``startTime``.

    As :class:`RampVoltage`. Parameters ``I`` [A] (1), ``duration`` [s] (2, > 0),
    ``offset`` [A] (0), ``startTime`` [s] (0).
    """

    I = Parameter(1.0, unit="A", description="height of ramp")  # noqa: E741
    duration = Parameter(2.0, unit="s", min=1e-60, description="duration of ramp")
    offset = Parameter(0.0, unit="A", description="current offset")
    startTime = Parameter(0.0, unit="s", description="start of the ramp")

    def equations(self):
        yield from super().equations()
        yield self.i == self.offset + _ramp(self.I, self.duration, self.startTime)


class SineCurrent(OnePort):
    """Sine current source ``i = offset + I sin(2π f t + phase)``.

    Continuous, no events (MSL's ``startTime`` is left out, as for :class:`SineVoltage`).

    Parameters ``I`` [A] (1), ``f`` [Hz] (1), ``phase`` [rad] (0), ``offset`` [A] (0).
    """

    I = Parameter(1.0, unit="A", description="amplitude")  # noqa: E741
    f = Parameter(1.0, unit="Hz", min=0.0, description="frequency")
    phase = Parameter(0.0, unit="rad", description="phase")
    offset = Parameter(0.0, unit="A", description="current offset")

    def equations(self):
        yield from super().equations()
        yield self.i == self.offset + self.I * sin(2 * pi * self.f * time + self.phase)


class PulseCurrent(OnePort, _Pulsed):
    """Pulse current source: ``offset + I`` for ``width`` percent of each ``period``.

    As :class:`PulseVoltage`. Parameters ``I`` [A] (1), ``width`` [%] (50), ``period`` [s]
    (1), ``offset`` [A] (0), ``startTime`` [s] (0).
    """

    I = Parameter(1.0, unit="A", description="amplitude of pulse")  # noqa: E741
    offset = Parameter(0.0, unit="A", description="current before and between pulses")

    def equations(self):
        yield from super().equations()
        yield from self.pulse()
        yield self.i == self.level(self.I)


class SignalCurrent(Model):
    """Current source driven by a signal ``i.u``.

    The current flows from ``p`` through the source to ``n`` (after
    Modelica.Electrical.Analog.Sources.SignalCurrent).

    Connectors
        ``p``, ``n``: :class:`Pin`; ``i``: :class:`RealInput` [A].
    """

    p = Pin()
    n = Pin()
    i = RealInput()
    v = Variable(unit="V", description="voltage p - n")

    def equations(self) -> Iterator[Equation]:
        yield self.v == self.p.v - self.n.v
        yield 0 == self.p.i + self.n.i
        yield self.i.u == self.p.i


# --------------------------------------------------------------------------------------
# sensors (after Modelica.Electrical.Analog.Sensors)
# --------------------------------------------------------------------------------------


class PotentialSensor(Model):
    """Ideal potential sensor: ``phi.u = p.v`` [V], no current."""

    p = Pin()
    phi = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.p.i == 0
        yield self.phi.u == self.p.v


class VoltageSensor(Model):
    """Ideal voltage sensor: ``v.u = p.v - n.v`` [V], no current through it.

    Connectors
        ``p``, ``n``: :class:`Pin`; ``v``: :class:`RealOutput`.
    """

    p = Pin()
    n = Pin()
    v = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.p.i == 0
        yield self.n.i == 0
        yield self.v.u == self.p.v - self.n.v


class CurrentSensor(Model):
    """Ideal current sensor in series: ``i.u`` [A] is the current from ``p`` to ``n``.

    No voltage drop across it.

    Connectors
        ``p``, ``n``: :class:`Pin`; ``i``: :class:`RealOutput`.
    """

    p = Pin()
    n = Pin()
    i = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.p.v == self.n.v
        yield 0 == self.p.i + self.n.i
        yield self.i.u == self.p.i


class PowerSensor(Model):
    """Ideal sensor of the instantaneous electrical power ``power.u = (pv.v - nv.v)·i`` [W].

    ``i`` is the current through the current path ``pc`` → ``nc`` (no drop), the voltage is
    taken across ``pv``, ``nv`` (no current); after
    Modelica.Electrical.Analog.Sensors.PowerSensor.

    Connectors
        ``pc``, ``nc``, ``pv``, ``nv``: :class:`Pin`; ``power``: :class:`RealOutput`.
    """

    pc = Pin()
    nc = Pin()
    pv = Pin()
    nv = Pin()
    power = RealOutput()

    def equations(self) -> Iterator[Equation]:
        yield self.pc.v == self.nc.v
        yield 0 == self.pc.i + self.nc.i
        yield self.pv.i == 0
        yield self.nv.i == 0
        yield self.power.u == (self.pv.v - self.nv.v) * self.pc.i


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
    # Modelica's unitCurrent/unitVoltage: s is dimensionless, converted explicitly
    unit_current = Constant(1.0, unit="A", description="1 A: current of the path parameter")
    unit_voltage = Constant(1.0, unit="V", description="1 V: voltage of the path parameter")

    def equations(self):
        yield from super().equations()
        yield self.v == (self.s * self.unit_current) * if_else(self.off, 1.0, self.Ron) + \
            self.Vknee
        yield self.i == (self.s * if_else(self.off, self.Goff, 1.0)) * self.unit_voltage + \
            self.Goff * self.Vknee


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
    0.5, so a discrete control (a :class:`~acausal.library.blocks.sources.Pulse`, a relay) switches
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
