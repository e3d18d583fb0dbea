"""Signal blocks (after Modelica.Blocks)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from acausal.connectors import RealInput, RealOutput
from acausal.core import Equation, Model, Parameter, StructuralParameter, Variable, der
from acausal.errors import ParameterError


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
