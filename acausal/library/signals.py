"""Signal blocks (after Modelica.Blocks): sources, gains, linear blocks and the limited PID."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from acausal.connectors import RealInput, RealOutput
from acausal.errors import ParameterError
from acausal.lang import Equation, Model, Parameter, StructuralParameter, Variable, der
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
        for name in ("nx", "nu", "ny"):
            size = getattr(self, name)
            if size < 1:
                raise ParameterError(f"{self._qual(name)}: expected at least 1, got {size}",
                                     path=self._qual(name), value=size)
        start = np.asarray(self.x_start, dtype=float)
        if start.ndim > 1 or (start.ndim == 1 and start.shape != (self.nx,)):
            raise ParameterError(f"{self._qual('x_start')}: expected a number or {self.nx} "
                                 f"numbers, got shape {start.shape}", path=self._qual("x_start"),
                                 value=self.x_start)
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
    def from_system(cls, sys: Any, **modifications: Any) -> StateSpace:
        """A block with the matrices and sizes of ``sys`` (a ``control.StateSpace``).

        Further ``modifications`` (``x_start=...``) are passed on. A static system (no
        states) is not supported: use :class:`Gain` blocks.
        """
        A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in
                      (sys.A, sys.B, sys.C, sys.D))
        if A.size == 0:
            raise ParameterError("StateSpace.from_system: the system has no states; use Gain "
                                 "blocks for a static gain", path="StateSpace")
        return cls(nx=A.shape[0], nu=B.shape[1], ny=C.shape[0], A=A, B=B, C=C, D=D,
                   **modifications)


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
