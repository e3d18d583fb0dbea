"""Gas-dynamics pipe: 1-D Euler equations on a finite-volume grid with Roe fluxes.

Reference: srpv-physics.md §2.1 (semi-discrete cell equations, Roe flux with Harten's entropy
fix, stencil connector, friction source); the paper's Section 2.2 and Figure 3 (stencil
connectors after Sielemann) and Section 3 (the test-case pipes). The interface flux is
:func:`~acausal.components.srpv.laws.roe_flux`.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from acausal.components.srpv import laws
from acausal.components.srpv.connectors import GasPort
from acausal.components.srpv.medium import Air
from acausal.connectors import FluidPort, HeatPort
from acausal.errors import ParameterError
from acausal.lang import (
    Equation,
    Model,
    Parameter,
    StructuralParameter,
    Variable,
    actualStream,
    der,
)
from acausal.math import abs, min, pi

__all__ = ["Pipe", "PORT_TYPES"]

#: The two roles of a pipe end (see :class:`~acausal.components.srpv.connectors.GasPort`).
PORT_TYPES = ("volume", "face")


def _per_cell(path: str, value: Any, n: int) -> np.ndarray:
    """A start value given as a number or one value per cell, as an array of length n."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{path}: expected a number or {n} numbers, got {value!r}",
                             path=path, value=value) from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ParameterError(f"{path}: expected a finite number or {n} finite numbers (one "
                             f"per cell), got shape {arr.shape}", path=path, value=value)
    return arr


class Pipe(Model):
    """Straight pipe of ``n`` finite volumes for compressible flow (1-D Euler equations).

    Cell equations (srpv-physics.md §2.1), ``i = 0 … n−1``, ``Δx = L/n``,
    ``A = π D²/4``::

        dU_i/dt = −(F_{i+½} − F_{i−½})/Δx + S_i,    U = (ρ, ρu, ρE)
        p = (κ−1)(ρE − ½ρu²),  T = p/(ρR),  S_i = (0, −f_D/(2D)·ρu|u|, q_i)

    Wall friction does no work, so it has no energy source. The interior fluxes are Roe's
    approximate Riemann solver with Harten's entropy fix
    (:func:`~acausal.components.srpv.laws.roe_flux`, ``ε = entropy_fix·c̃``), first order.

    Ends. Each end is a :class:`~acausal.components.srpv.connectors.GasPort` of one of two kinds
    (structural parameters ``port_a_type`` and ``port_b_type``):

    * ``"volume"`` (default): the port carries the state ``(p, T, u)`` of the boundary cell
      (the paper's stencil connector, one cell deep), and the connected component delivers
      the fluxes through the end face: a :class:`~acausal.components.srpv.valve.Valve`, a boundary
      such as :class:`~acausal.components.srpv.boundaries.PressureBoundary` or
      :class:`~acausal.components.srpv.boundaries.QuadraticOutlet`, or a ``"face"`` end of another
      pipe. Left unconnected, a volume end is a closed, reflecting wall.
    * ``"face"``: the port reads the state of the neighbouring cell (another pipe's volume
      end, or a :class:`~acausal.components.srpv.boundaries.GasReservoir`) and this pipe computes
      the Roe flux of the end face from it and its own boundary cell.

    So ``connect(p1.port_b, p2.port_a)`` with ``p1`` ending in a volume and ``p2`` starting
    with a face computes the joining face exactly like an interior face: two joined pipes
    behave as one pipe of the summed length (same ``D``). Connect ``port_b`` to ``port_a``:
    the velocity is counted from ``port_a`` to ``port_b``.

    Side taps ``tap_a`` and ``tap_b`` (:class:`FluidPort`) exchange mass with the first and
    the last cell (a sensing line, a pressure-reducer supply): mass and energy source
    ``ṁ·actualStream(h)`` with ``h_outflow = c_p T + u²/2`` (stagnation enthalpy), and the
    axial momentum ``min(ṁ, 0)·u`` of the gas leaving. Unconnected, they carry no flow.

    Optional heat transfer (``use_heat_transfer=True``): a :class:`HeatPort` ``heat`` at the
    wall temperature, ``q_i = α·πDΔx·(heat.T − T_i)`` per cell, ``heat.Q_flow = Σ q_i``.

    Connectors
        ``port_a``, ``port_b``: :class:`GasPort`; ``tap_a``, ``tap_b``: :class:`FluidPort`;
        ``heat``: :class:`HeatPort` (only with heat transfer).
    States
        ``rho[i]`` [kg/m³], ``mom[i]`` = ρu [kg/(m² s)], ``rhoE[i]`` [J/m³]: ``3n`` states.
        Also ``p[i]``, ``T[i]``, ``u[i]`` (algebraic, explicit).
    Parameters
        ``L`` [m]: length (§3: 20). ``D`` [m]: diameter (§3: 0.1).
        ``f_D`` [-]: Darcy friction factor (§3: 0.02; 0 switches friction off).
        ``entropy_fix`` [-]: Harten's ε relative to the Roe speed of sound (§2.1: 0.1).
        ``alpha`` [W/(m² K)]: wall heat-transfer coefficient (only with heat transfer).
    Structural parameters
        ``n`` (cells, default 10), ``port_a_type``, ``port_b_type`` (``"volume"`` or
        ``"face"``), ``p_start`` [Pa], ``T_start`` [K], ``u_start`` [m/s] (a number or one
        value per cell; they fix the initial conserved state), ``use_heat_transfer``.
    Replaceable
        ``medium`` (default :data:`~acausal.components.srpv.medium.Air`; an ideal gas with numeric
        ``R`` and ``kappa``).
    """

    medium = Air
    n = StructuralParameter(10, type=int, description="number of cells")
    port_a_type = StructuralParameter("volume", type=str, description="'volume' or 'face'")
    port_b_type = StructuralParameter("volume", type=str, description="'volume' or 'face'")
    p_start = StructuralParameter(1e5, description="initial pressure [Pa], scalar or per cell")
    T_start = StructuralParameter(293.15, description="initial temperature [K]")
    u_start = StructuralParameter(0.0, description="initial velocity [m/s]")
    use_heat_transfer = StructuralParameter(False, type=bool, description="wall heat port")

    L = Parameter(20.0, unit="m", min=0.0, description="length")
    D = Parameter(0.1, unit="m", min=0.0, description="diameter")
    f_D = Parameter(0.02, unit="1", min=0.0, description="Darcy friction factor")
    entropy_fix = Parameter(0.1, unit="1", min=0.0, description="Harten entropy fix")

    port_a = GasPort()
    port_b = GasPort()
    tap_a = FluidPort()
    tap_b = FluidPort()

    def setup(self) -> None:
        n = self.n
        if n < 1:
            raise ParameterError(f"{self._qual('n')}: at least one cell is needed, got {n}",
                                 path=self._qual("n"), value=n)
        for name in ("port_a_type", "port_b_type"):
            if getattr(self, name) not in PORT_TYPES:
                raise ParameterError(f"{self._qual(name)}: expected one of {PORT_TYPES}, got "
                                     f"{getattr(self, name)!r}", path=self._qual(name),
                                     value=getattr(self, name))
        md = self.medium
        p0 = _per_cell(self._qual("p_start"), self.p_start, n)
        T0 = _per_cell(self._qual("T_start"), self.T_start, n)
        u0 = _per_cell(self._qual("u_start"), self.u_start, n)
        if np.any(p0 <= 0) or np.any(T0 <= 0):
            raise ParameterError(f"{self._path}: start pressures and temperatures must be "
                                 "positive", path=self._qual("p_start"))
        rho0 = p0 / (float(md.R) * T0)
        rhoE0 = p0 / (float(md.kappa) - 1.0) + 0.5 * rho0 * u0**2
        self.declare("rho", Variable(shape=n, start=rho0, fixed=True, unit="kg/m3",
                                     nominal=1.0, min=0.0, description="density"))
        self.declare("mom", Variable(shape=n, start=rho0 * u0, fixed=True, unit="kg/(m2.s)",
                                     nominal=10.0, description="momentum density"))
        self.declare("rhoE", Variable(shape=n, start=rhoE0, fixed=True, unit="J/m3",
                                      nominal=2.5e5, description="total energy density"))
        self.declare("p", Variable(shape=n, start=p0, unit="Pa", nominal=1e5,
                                   description="pressure"))
        self.declare("T", Variable(shape=n, start=T0, unit="K", nominal=300.0,
                                   description="temperature"))
        self.declare("u", Variable(shape=n, start=u0, unit="m/s", nominal=10.0,
                                   description="velocity"))
        if self.use_heat_transfer:
            self.declare("heat", HeatPort())
            self.declare("alpha", Parameter(20.0, unit="W/(m2.K)", min=0.0,
                                            description="wall heat-transfer coefficient"))

    # -- helpers ------------------------------------------------------------------------

    def _cell(self, i: int) -> tuple[Any, Any, Any]:
        return self.rho[i], self.u[i], self.p[i]

    def _roe(self, left: Sequence[Any], right: Sequence[Any]) -> tuple[Any, Any, Any]:
        return laws.roe_flux(*left, *right, self.medium.kappa, self.entropy_fix)

    def equations(self) -> Iterator[Equation]:
        md = self.medium
        n = self.n
        kappa = md.kappa
        area = pi * self.D**2 / 4.0
        dx = self.L / n
        vol = area * dx

        # state relations
        for i in range(n):
            yield self.u[i] == self.mom[i] / self.rho[i]
            yield self.p[i] == (kappa - 1.0) * (self.rhoE[i] - 0.5 * self.mom[i] * self.u[i])
            yield self.T[i] == md.T(self.p[i], self.rho[i])

        # face fluxes per unit area, faces 0 … n (face k is left of cell k)
        faces: list[tuple[Any, Any, Any]] = [(0, 0, 0)] * (n + 1)
        for k in range(1, n):
            faces[k] = self._roe(self._cell(k - 1), self._cell(k))
        pa, pb = self.port_a, self.port_b
        if self.port_a_type == "face":
            faces[0] = self._roe((md.rho(pa.p, pa.T), pa.u, pa.p), self._cell(0))
            yield pa.m_flow == area * faces[0][0]
            yield pa.I_flow == area * (faces[0][1] - pa.p)
            yield pa.E_flow == area * faces[0][2]
        else:
            yield pa.p == self.p[0]
            yield pa.T == self.T[0]
            yield pa.u == self.u[0]
            faces[0] = (pa.m_flow / area, pa.I_flow / area + pa.p, pa.E_flow / area)
        if self.port_b_type == "face":
            faces[n] = self._roe(self._cell(n - 1), (md.rho(pb.p, pb.T), pb.u, pb.p))
            yield pb.m_flow == -area * faces[n][0]
            yield pb.I_flow == area * (pb.p - faces[n][1])
            yield pb.E_flow == -area * faces[n][2]
        else:
            yield pb.p == self.p[n - 1]
            yield pb.T == self.T[n - 1]
            yield pb.u == self.u[n - 1]
            faces[n] = (-pb.m_flow / area, pb.p - pb.I_flow / area, -pb.E_flow / area)

        # side taps on the first and the last cell
        sources: list[list[Any]] = [[0, 0, 0] for _ in range(n)]
        for tap, i in ((self.tap_a, 0), (self.tap_b, n - 1)):
            yield tap.p == self.p[i]
            yield tap.h_outflow == md.h(self.T[i]) + 0.5 * self.u[i] ** 2
            sources[i][0] = sources[i][0] + tap.m_flow / vol
            sources[i][1] = sources[i][1] + min(tap.m_flow, 0.0) * self.u[i] / vol
            sources[i][2] = sources[i][2] + tap.m_flow * actualStream(tap.h_outflow) / vol

        # wall heat transfer
        if self.use_heat_transfer:
            q = [self.alpha * pi * self.D * dx * (self.heat.T - self.T[i]) for i in range(n)]
            yield self.heat.Q_flow == sum(q)
            for i in range(n):
                sources[i][2] = sources[i][2] + q[i] / vol

        # cell balances
        friction = self.f_D / (2.0 * self.D)
        for i in range(n):
            left, right = faces[i], faces[i + 1]
            yield der(self.rho[i]) == (left[0] - right[0]) / dx + sources[i][0]
            yield der(self.mom[i]) == ((left[1] - right[1]) / dx + sources[i][1]
                                       - friction * self.rho[i] * self.u[i] * abs(self.u[i]))
            yield der(self.rhoE[i]) == (left[2] - right[2]) / dx + sources[i][2]
