"""Signal blocks (after Modelica.Blocks): sources, gains, linear blocks and the limited PID.

Hybrid blocks (see ``docs/events.md``): the sources :class:`Step` and :class:`Pulse`
switch at time events; :class:`Hysteresis` (a relay) at state events; :class:`Sampler`,
:class:`ZeroOrderHold`, :class:`DiscretePI` and :class:`DiscreteStateSpace` are sampled
with ``sample(startTime, samplePeriod)``. Sample instants are fixed when the model is
flattened: ``startTime``, ``samplePeriod`` (and the :class:`Pulse` timing) are read at their
values then, so change them as modifications (``Sampler(samplePeriod=0.1)``), not as run-time
parameters.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import casadi as ca
import numpy as np

from acausal.connectors import RealInput, RealOutput
from acausal.errors import ParameterError
from acausal.lang import Equation, Model, Parameter, StructuralParameter, Variable, der, time
from acausal.lang.events import Discrete, pre, sample, when
from acausal.math import if_else, pi, sin
from acausal.math import max as ac_max
from acausal.math import min as ac_min


class Constant(Model):
    """Output ``y.u = k``."""

    k = Parameter(1.0)
    y = RealOutput()

    def equations(self):
        yield self.y.u == self.k


class Gain(Model):
    """``y = k u``."""

    k = Parameter(1.0)
    u = RealInput()
    y = RealOutput()

    def equations(self):
        yield self.y.u == self.k * self.u.u


class FirstOrder(Model):
    """``T dy/dt = k u - y``; state y. Parameters k, T [s]."""

    k = Parameter(1.0)
    T = Parameter(1.0, unit="s", min=0.0)
    u = RealInput()
    y = RealOutput()
    x = Variable(start=0.0, state_select="prefer")

    def equations(self):
        yield self.T * der(self.x) == self.k * self.u.u - self.x
        yield self.y.u == self.x


class StateSpace(Model):
    """Linear time-invariant block ``der(x) = A x + B u``, ``y = C x + D u``.

    After Modelica.Blocks.Continuous.StateSpace: a controller or filter designed with
    python-control (LQG, H∞, a reduced plant model) runs inside an acausal model.
    :meth:`from_system` builds one from a ``control.StateSpace``. The matrices are ordinary
    parameters (``A[i,j]``, …), so a retuned controller of the same size needs no recompile.

    Connectors
        ``u[k]``, ``k < nu``: :class:`RealInput`; ``y[i]``, ``i < ny``: :class:`RealOutput`.
    States
        ``x[0]`` … ``x[nx-1]``, started at ``x_start`` (fixed).
    Parameters
        ``A`` (nx × nx), ``B`` (nx × nu), ``C`` (ny × nx), ``D`` (ny × nu); zeros by default.
    Structural parameters
        ``nx``, ``nu``, ``ny`` (≥ 1 each): numbers of states, inputs and outputs;
        ``x_start``: initial state (a number or ``nx`` numbers, default 0).
    """

    nx = StructuralParameter(1, type=int, description="number of states")
    nu = StructuralParameter(1, type=int, description="number of inputs")
    ny = StructuralParameter(1, type=int, description="number of outputs")
    x_start = StructuralParameter(0.0, description="initial state (number or nx numbers)")

    def setup(self) -> None:
        _check_lti_sizes(self)
        start = np.asarray(self.x_start, dtype=float)
        nx, nu, ny = self.nx, self.nu, self.ny
        for name, shape in (("A", (nx, nx)), ("B", (nx, nu)), ("C", (ny, nx)), ("D", (ny, nu))):
            self.declare(name, Parameter(np.zeros(shape), shape=shape,
                                         description=f"{name} matrix"))
        self.declare("u", RealInput[nu])
        self.declare("y", RealOutput[ny])
        self.declare("x", Variable(shape=nx, start=np.broadcast_to(start, (nx,)).tolist(),
                                   fixed=True, state_select="prefer", description="state"))

    def equations(self) -> Iterator[Equation]:
        u = [self.u[k].u for k in range(self.nu)]
        x = [self.x[i] for i in range(self.nx)]
        for i in range(self.nx):
            yield der(x[i]) == (sum(self.A[i, j] * x[j] for j in range(self.nx))
                                + sum(self.B[i, k] * u[k] for k in range(self.nu)))
        for i in range(self.ny):
            yield self.y[i].u == (sum(self.C[i, j] * x[j] for j in range(self.nx))
                                  + sum(self.D[i, k] * u[k] for k in range(self.nu)))

    @classmethod
    def from_system(cls, sys: Any, **modifications: Any) -> StateSpace | DiscreteStateSpace:
        """A block with the matrices and sizes of ``sys`` (a ``control.StateSpace``).

        A continuous-time system (``sys.dt == 0`` or ``None``) gives this block; a
        discrete-time system with a sampling time ``sys.dt > 0`` gives a
        :class:`DiscreteStateSpace` sampled at ``dt`` (``x[k+1] = A x[k] + B u[k]`` with the
        output held between samples), never a continuous block with the discrete matrices.
        A discrete-time system without a sampling time (``dt=True``) is rejected. Further
        ``modifications`` (``x_start=...``, ``startTime=...``) are passed on. A static
        system (no states) is not supported: use :class:`Gain` blocks.
        """
        A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in
                      (sys.A, sys.B, sys.C, sys.D))
        if A.size == 0:
            raise ParameterError("StateSpace.from_system: the system has no states; use Gain "
                                 "blocks for a static gain", path="StateSpace")
        dt = getattr(sys, "dt", 0)
        sizes = dict(nx=A.shape[0], nu=B.shape[1], ny=C.shape[0], A=A, B=B, C=C, D=D)
        if dt is None or (dt is not True and float(dt) == 0.0):
            return cls(**sizes, **modifications)
        if dt is True or not float(dt) > 0.0:
            raise ParameterError(f"StateSpace.from_system: the discrete-time system has no "
                                 f"sampling time (dt={dt!r}); give it one, e.g. "
                                 "control.ss(A, B, C, D, 0.01)", path="StateSpace")
        return DiscreteStateSpace(**sizes, samplePeriod=float(dt), **modifications)


class LimPID(Model):
    """Limited PID controller: filtered derivative, symmetric output limits, anti-windup.

    With ``e = u_s.u − u_m.u``::

        der(x_i) = (e + N_i·(y − v)/k)/T_i                (integral, back-calculation)
        der(x_d) = (e − x_d)·N_d/T_d                       (derivative filter)
        v = k·(e + x_i + N_d·(e − x_d)),   y = min(max(v, −y_max), y_max)

    i.e. ``k·(1 + 1/(T_i s) + T_d s/(1 + T_d s/N_d))`` inside the limits (after Modelica's
    ``LimPID``). ``controller="PI"`` drops the derivative and its state.

    Connectors
        ``u_s``, ``u_m``: :class:`RealInput` (set point, measurement); ``y``:
        :class:`RealOutput`.
    States
        ``x_i`` (start 0, fixed), and ``x_d`` (PID only; starts at the initial error, so
        the derivative is zero at t = 0).
    Parameters
        ``k`` [output/input] (gain), ``Ti`` [s], ``Td`` [s], ``Nd`` [-] (derivative filter,
        10), ``Ni`` [-] (anti-windup, 0.9), ``y_max`` (limit, symmetric).
    Structural parameters
        ``controller``: ``"PID"`` (default) or ``"PI"``.
    """

    controller = StructuralParameter("PID", type=str, description="'PID' or 'PI'")
    k = Parameter(1.0, description="gain")
    Ti = Parameter(1.0, unit="s", min=0.0, description="integral time")
    Td = Parameter(0.1, unit="s", min=0.0, description="derivative time")
    Nd = Parameter(10.0, unit="1", min=0.0, description="derivative filter ratio")
    Ni = Parameter(0.9, unit="1", min=0.0, description="anti-windup gain")
    y_max = Parameter(1.0, min=0.0, description="output limit (symmetric)")

    u_s = RealInput()
    u_m = RealInput()
    y = RealOutput()
    x_i = Variable(start=0.0, fixed=True, nominal=1e3, state_select="prefer",
                   description="integral state (error units)")
    v = Variable(description="output before the limiter")

    def setup(self) -> None:
        if self.controller not in ("PID", "PI"):
            raise ParameterError(f"{self._qual('controller')}: expected 'PID' or 'PI', got "
                                 f"{self.controller!r}", path=self._qual("controller"),
                                 value=self.controller)
        if self.controller == "PID":
            self.declare("x_d", Variable(start=0.0, nominal=1e3, state_select="prefer",
                                         description="derivative filter state"))

    def equations(self) -> Iterator[Equation]:
        e = self.u_s.u - self.u_m.u
        p_part = e + self.x_i
        if self.controller == "PID":
            yield der(self.x_d) == (e - self.x_d) * self.Nd / self.Td
            p_part = p_part + self.Nd * (e - self.x_d)
        yield self.v == self.k * p_part
        yield self.y.u == ac_min(ac_max(self.v, -self.y_max), self.y_max)
        yield der(self.x_i) == (e + self.Ni * (self.y.u - self.v) / self.k) / self.Ti

    def initial_equations(self) -> Iterator[Equation]:
        if self.controller == "PID":
            yield self.x_d == self.u_s.u - self.u_m.u


# --------------------------------------------------------------------------------------
# sources that switch at events
# --------------------------------------------------------------------------------------


class Sine(Model):
    """``y = offset + amplitude·sin(2π f t + phase)`` (continuous, no events)."""

    amplitude = Parameter(1.0)
    f = Parameter(1.0, unit="Hz", min=0.0)
    phase = Parameter(0.0, unit="rad")
    offset = Parameter(0.0)
    y = RealOutput()

    def equations(self):
        yield self.y.u == self.offset + self.amplitude * sin(2 * pi * self.f * time + self.phase)


class Step(Model):
    """``y = offset`` before ``startTime``, ``offset + height`` from then on.

    The relation ``time < startTime`` is a time event: the step is taken exactly at
    ``startTime`` (two result rows there, the left and the right limit).
    """

    height = Parameter(1.0)
    offset = Parameter(0.0)
    startTime = Parameter(0.0, unit="s")
    y = RealOutput()

    def equations(self):
        yield self.y.u == self.offset + if_else(time < self.startTime, 0.0, self.height)


class Pulse(Model):
    """Rectangular pulses: ``offset + amplitude`` for ``width`` percent of each ``period``
    from ``startTime`` on, else ``offset`` (after Modelica.Blocks.Sources.Pulse).

    Both edges are time events (two ``sample`` clocks), taken exactly. ``0 < width < 100``.
    The timing (``width``, ``period``, ``startTime``) is fixed when the model is flattened.

    Discrete variables
        ``on`` (boolean): inside a pulse.
    """

    amplitude = Parameter(1.0)
    width = Parameter(50.0, unit="1", min=0.0, max=100.0, description="percent of the period")
    period = Parameter(1.0, unit="s", min=0.0)
    offset = Parameter(0.0)
    startTime = Parameter(0.0, unit="s")
    y = RealOutput()
    on = Discrete(False, kind="boolean", description="inside a pulse")

    def equations(self):
        fall = self.startTime + self.width / 100.0 * self.period
        yield when(sample(self.startTime, self.period), self.on == 1).elsewhen(
            sample(fall, self.period), self.on == 0)
        yield self.y.u == self.offset + if_else(self.on, self.amplitude, 0.0)


# --------------------------------------------------------------------------------------
# relay and sampled blocks
# --------------------------------------------------------------------------------------


class Hysteresis(Model):
    """Relay with hysteresis (after Modelica.Blocks.Logical.Hysteresis): the relay switches
    on when ``u`` rises above ``uHigh`` and off when it falls below ``uLow``; in between it
    keeps its state.

    ``on = (not pre(on) and u > uHigh) or (pre(on) and u >= uLow)``; the output is
    ``y_on`` while on, else ``y_off``. The relations are zero crossings: the relay switches
    at state events. Start on with ``Hysteresis(on={"start": 1})``.

    Connectors
        ``u``: :class:`RealInput`; ``y``: :class:`RealOutput`.
    Discrete variables
        ``on`` (boolean, start false).
    Parameters
        ``uLow`` (0), ``uHigh`` (1; above ``uLow``), ``y_on`` (1), ``y_off`` (0).
    """

    uLow = Parameter(0.0, description="the relay switches off below uLow")
    uHigh = Parameter(1.0, description="the relay switches on above uHigh")
    y_on = Parameter(1.0, description="output while on")
    y_off = Parameter(0.0, description="output while off")
    u = RealInput()
    y = RealOutput()
    on = Discrete(False, kind="boolean", description="relay on")

    def equations(self):
        u, on = self.u.u, self.on
        yield on == ca.logic_or(ca.logic_and(ca.logic_not(pre(on)), u > self.uHigh),
                                ca.logic_and(pre(on), u >= self.uLow))
        yield self.y.u == if_else(on, self.y_on, self.y_off)


class Sampler(Model):
    """Ideal sampler: ``y`` is ``u`` taken at ``startTime + k·samplePeriod`` and held.

    Connectors
        ``u``: :class:`RealInput`; ``y``: :class:`RealOutput`.
    Discrete variables
        ``y_sample``: the last sample (its start value is the output before the first
        sample, 0).
    Parameters
        ``samplePeriod`` [s] (0.1), ``startTime`` [s] (0); fixed at flattening.
    """

    samplePeriod = Parameter(0.1, unit="s", min=0.0)
    startTime = Parameter(0.0, unit="s")
    u = RealInput()
    y = RealOutput()
    y_sample = Discrete(0.0, description="the last sample")

    def equations(self):
        yield when(sample(self.startTime, self.samplePeriod), self.y_sample == self.u.u)
        yield self.y.u == self.y_sample


class ZeroOrderHold(Sampler):
    """Zero-order hold: the output is the input at the last sample instant, constant until
    the next one (after Modelica.Blocks.Discrete.ZeroOrderHold). In acausal the same block
    as :class:`Sampler` (a sampled value is always held between samples); the two names
    say which role it plays in a sampled-data loop (after an A/D converter, before a D/A
    converter)."""


class DiscretePI(Model):
    """Sampled PI controller, forward-Euler integral, period ``samplePeriod`` = T.

    At each sample ``k`` (at ``startTime + k·T``), with the error ``e[k] = u_s − u_m``::

        y[k]   = k·(e[k] + x[k])
        x[k+1] = x[k] + (T/Ti)·e[k]

    and ``y`` held until the next sample: the controller as it runs on a digital
    controller, ``k·(1 + T/(Ti (z − 1)))``.

    Connectors
        ``u_s``, ``u_m``: :class:`RealInput` (set point, measurement); ``y``:
        :class:`RealOutput`.
    Discrete variables
        ``x`` (integral state, start 0), ``y_d`` (held output, start 0).
    Parameters
        ``k`` (1), ``Ti`` [s] (1), ``samplePeriod`` [s] (0.01), ``startTime`` [s] (0).
    """

    k = Parameter(1.0, description="gain")
    Ti = Parameter(1.0, unit="s", min=0.0, description="integral time")
    samplePeriod = Parameter(0.01, unit="s", min=0.0)
    startTime = Parameter(0.0, unit="s")
    u_s = RealInput()
    u_m = RealInput()
    y = RealOutput()
    x = Discrete(0.0, description="integral state (error units)")
    y_d = Discrete(0.0, description="held output")

    def equations(self):
        e = self.u_s.u - self.u_m.u
        yield when(sample(self.startTime, self.samplePeriod),
                   self.y_d == self.k * (e + pre(self.x)),
                   self.x == pre(self.x) + self.samplePeriod / self.Ti * e)
        yield self.y.u == self.y_d


class DiscreteStateSpace(Model):
    """Sampled linear block ``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]``.

    After Modelica.Blocks.Discrete.StateSpace: at each sample ``k`` (at ``startTime +
    k·samplePeriod``) the input is sampled, the output ``y[k]`` computed from the state
    before the sample and held until the next sample (zero-order hold), and the state
    advanced. This is python-control's discrete-time ``StateSpace`` with ``dt =
    samplePeriod``; :meth:`StateSpace.from_system` builds this block for such a system.

    Connectors
        ``u[k]``: :class:`RealInput`; ``y[i]``: :class:`RealOutput`.
    Discrete variables
        ``x[0]`` … ``x[nx-1]`` (the state, started at ``x_start``), ``y_d[i]`` (held output,
        start 0 before the first sample).
    Parameters
        ``A``, ``B``, ``C``, ``D`` (zeros), ``samplePeriod`` [s] (0.01), ``startTime`` [s]
        (0; fixed at flattening).
    Structural parameters
        ``nx``, ``nu``, ``ny``, ``x_start``: as for :class:`StateSpace`.
    """

    nx = StructuralParameter(1, type=int, description="number of states")
    nu = StructuralParameter(1, type=int, description="number of inputs")
    ny = StructuralParameter(1, type=int, description="number of outputs")
    x_start = StructuralParameter(0.0, description="initial state (number or nx numbers)")
    samplePeriod = Parameter(0.01, unit="s", min=0.0, description="sampling time")
    startTime = Parameter(0.0, unit="s", description="first sample")

    def setup(self) -> None:
        _check_lti_sizes(self)
        nx, nu, ny = self.nx, self.nu, self.ny
        for name, shape in (("A", (nx, nx)), ("B", (nx, nu)), ("C", (ny, nx)), ("D", (ny, nu))):
            self.declare(name, Parameter(np.zeros(shape), shape=shape,
                                         description=f"{name} matrix"))
        self.declare("u", RealInput[nu])
        self.declare("y", RealOutput[ny])
        start = np.broadcast_to(np.asarray(self.x_start, dtype=float), (nx,)).tolist()
        self.declare("x", Discrete(start, shape=nx, description="state"))
        self.declare("y_d", Discrete(0.0, shape=ny, description="held output"))

    def equations(self) -> Iterator[Any]:
        u = [self.u[k].u for k in range(self.nu)]
        xp = [pre(self.x[i]) for i in range(self.nx)]
        body = []
        for i in range(self.nx):
            body.append(self.x[i] == (sum(self.A[i, j] * xp[j] for j in range(self.nx))
                                      + sum(self.B[i, k] * u[k] for k in range(self.nu))))
        for i in range(self.ny):
            body.append(self.y_d[i] == (sum(self.C[i, j] * xp[j] for j in range(self.nx))
                                        + sum(self.D[i, k] * u[k] for k in range(self.nu))))
        yield when(sample(self.startTime, self.samplePeriod), body)
        for i in range(self.ny):
            yield self.y[i].u == self.y_d[i]


def _check_lti_sizes(block: Any) -> None:
    """The size checks of :class:`StateSpace` and :class:`DiscreteStateSpace`."""
    for name in ("nx", "nu", "ny"):
        size = getattr(block, name)
        if size < 1:
            raise ParameterError(f"{block._qual(name)}: expected at least 1, got {size}",
                                 path=block._qual(name), value=size)
    start = np.asarray(block.x_start, dtype=float)
    if start.ndim > 1 or (start.ndim == 1 and start.shape != (block.nx,)):
        raise ParameterError(f"{block._qual('x_start')}: expected a number or {block.nx} "
                             f"numbers, got shape {start.shape}", path=block._qual("x_start"),
                             value=block.x_start)
