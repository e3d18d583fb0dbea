"""Boundary conditions of the SRPV library: pressure sources, outlet resistance, ambient.

Reference: srpv-physics.md §2.1 (inlet reservoir as a ghost cell, outlet "quadratic
resistance normalised to 10 m/s at 1 bar"), §3 (test-case values) and §5 (harmonic and chirp
inlet pressures of the paper's Figures 17–19); the paper's Section 3.

Gas-dynamics boundaries connect to a :class:`~acausal.components.srpv.connectors.GasPort`:

* :class:`GasReservoir` plays the *volume* role (it sets the port state), for a pipe's
  ``"face"`` end or a valve port;
* :class:`PressureBoundary` and :class:`QuadraticOutlet` play the *flux* role (they set the
  three face flows from the boundary cell's state), for a pipe's ``"volume"`` end.

:class:`FluidReservoir`, :class:`Ambient` and :class:`MassFlowSource` are boundaries for
:class:`~acausal.connectors.FluidPort` (actuator chambers, reducers, sensing lines).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from acausal.components.srpv import laws
from acausal.components.srpv.connectors import GasPort
from acausal.components.srpv.medium import Air
from acausal.connectors import FluidPort, RealInput
from acausal.errors import ParameterError
from acausal.functions import elementwise
from acausal.lang import Equation, Model, Parameter, StructuralParameter, time
from acausal.math import max, min, pi, sin, sqrt

__all__ = [
    "waveform", "SignalSource", "GasReservoir", "PressureBoundary", "QuadraticOutlet",
    "FluidReservoir", "Ambient", "MassFlowSource",
]


@elementwise
def waveform(t: Any, f_start: Any, f_end: Any, t_sweep: Any, t_on: Any) -> Any:
    """Unit sine whose frequency sweeps linearly from ``f_start`` to ``f_end`` (a chirp).

    Zero before ``t_on``; from ``t_on`` the instantaneous frequency rises linearly from
    ``f_start`` to ``f_end`` over ``t_sweep`` seconds and stays at ``f_end`` afterwards. The
    phase is continuous: ``φ(τ) = 2π(f_start·τ_c + ½·(f_end − f_start)/t_sweep·τ_c² +
    f_end·(τ − τ_c))`` with ``τ = max(t − t_on, 0)``, ``τ_c = min(τ, t_sweep)``. With
    ``f_end = f_start`` it is a harmonic ``sin(2π f (t − t_on))``.

    Accepts CasADi expressions (in model equations) as well as floats and numpy arrays
    (:func:`~acausal.functions.elementwise`).

    Parameters
    ----------
    t : casadi.SX, float or array_like
        Time [s].
    f_start, f_end : casadi.SX or float
        Start and end frequency [Hz].
    t_sweep : casadi.SX or float
        Duration of the sweep [s], > 0.
    t_on : casadi.SX or float
        Start of the oscillation [s].

    Returns
    -------
    casadi.SX, float or numpy.ndarray
        The signal in ``[−1, 1]``.
    """
    tau = max(t - t_on, 0.0)
    tc = min(tau, t_sweep)
    phase = 2.0 * pi * (f_start * tc + 0.5 * (f_end - f_start) / t_sweep * tc * tc
                        + f_end * (tau - tc))
    return sin(phase)


class SignalSource(Model, partial=True):
    """Partial model: a pressure and a temperature that are constant, harmonic or a chirp.

    ``p(t) = p0 + p_amp·w(t)`` and ``T(t) = T0 + T_amp·w(t)`` with the :func:`waveform`
    ``w`` (constant for zero amplitudes; harmonic for ``f_end = f_start``; a linear chirp
    otherwise; starting at ``t_on``). A :class:`~acausal.functions.Table1D` of time given as
    ``p_table`` (or ``T_table``) replaces the formula: ``p(t) = p_table(t)``.

    Parameters
        ``p0`` [Pa], ``p_amp`` [Pa], ``T0`` [K], ``T_amp`` [K], ``f_start`` [Hz],
        ``f_end`` [Hz], ``t_sweep`` [s], ``t_on`` [s].
    Replaceable
        ``medium`` (default Air), ``p_table``, ``T_table`` (default None).
    """

    medium = Air
    p_table = None
    T_table = None

    p0 = Parameter(1e5, unit="Pa", min=0.0, description="mean pressure")
    p_amp = Parameter(0.0, unit="Pa", description="pressure amplitude")
    T0 = Parameter(293.15, unit="K", min=0.0, description="mean temperature")
    T_amp = Parameter(0.0, unit="K", description="temperature amplitude")
    f_start = Parameter(1.0, unit="Hz", min=0.0, description="frequency at t_on")
    f_end = Parameter(1.0, unit="Hz", min=0.0, description="frequency after the sweep")
    t_sweep = Parameter(1.0, unit="s", min=0.0, description="duration of the sweep")
    t_on = Parameter(0.0, unit="s", description="start of the oscillation")

    def p_signal(self) -> Any:
        """The source pressure as an expression of time [Pa]."""
        if self.p_table is not None:
            return self.p_table(time)
        return self.p0 + self.p_amp * waveform(time, self.f_start, self.f_end, self.t_sweep,
                                               self.t_on)

    def T_signal(self) -> Any:  # noqa: N802 - physics name
        """The source temperature as an expression of time [K]."""
        if self.T_table is not None:
            return self.T_table(time)
        return self.T0 + self.T_amp * waveform(time, self.f_start, self.f_end, self.t_sweep,
                                               self.t_on)


class GasReservoir(SignalSource):
    """Large vessel at rest: the *volume* role of a :class:`GasPort` (state provider).

    ``port.p = p(t)``, ``port.T = T(t)``, ``port.u = 0`` (stagnation state); the reservoir
    absorbs whatever fluxes the connected component sets. Connect it to a pipe end of type
    ``"face"`` (the pipe computes the Roe flux between the reservoir at rest and its first
    cell) or directly to a :class:`~acausal.components.srpv.valve.Valve` port.

    Connectors
        ``port``: :class:`GasPort`.
    States
        none.
    Parameters
        As :class:`SignalSource`.
    """

    port = GasPort()

    def equations(self) -> Iterator[Equation]:
        yield self.port.p == self.p_signal()
        yield self.port.T == self.T_signal()
        yield self.port.u == 0.0


def _side_sign(path: str, side: str) -> float:
    if side not in ("a", "b"):
        raise ParameterError(f"{path}: side must be 'a' (the boundary is at a pipe's port_a) "
                             f"or 'b', got {side!r}", path=path, value=side)
    return 1.0 if side == "b" else -1.0


class PressureBoundary(SignalSource):
    """Pressure/temperature boundary of a pipe's ``"volume"`` end, as a Roe ghost cell.

    The ghost cell has ``(p(t), T(t), u = u_cell)`` (srpv-physics.md §2.1: the inlet
    reservoir, u extrapolated from the boundary cell); the face flux is
    :func:`~acausal.components.srpv.laws.roe_flux` between the ghost and the boundary cell
    (``side="a"``: ghost on the left of the pipe's ``port_a``; ``side="b"``: ghost on the
    right of ``port_b``). Used as the 3-bar inlet of the test case and as an ambient
    boundary. ``D`` must be the diameter of the connected pipe.

    Connectors
        ``port``: :class:`GasPort` (flux role).
    States
        none.
    Parameters
        As :class:`SignalSource`, and ``D`` [m] (pipe diameter, §3: 0.1),
        ``entropy_fix`` [-] (0.1).
    Structural parameters
        ``side``: ``"a"`` (default, inlet at a pipe's ``port_a``) or ``"b"``.
    """

    side = StructuralParameter("a", type=str, description="pipe end: 'a' or 'b'")
    D = Parameter(0.1, unit="m", min=0.0, description="pipe diameter")
    entropy_fix = Parameter(0.1, unit="1", min=0.0, description="Harten entropy fix")
    port = GasPort()

    def equations(self) -> Iterator[Equation]:
        md = self.medium
        sign = _side_sign(self._qual("side"), self.side)
        area = pi * self.D**2 / 4.0
        pc, Tc, uc = self.port.p, self.port.T, self.port.u
        cell = (md.rho(pc, Tc), uc, pc)
        p_g, T_g = self.p_signal(), self.T_signal()
        ghost = (md.rho(p_g, T_g), uc, p_g)
        left, right = (ghost, cell) if self.side == "a" else (cell, ghost)
        fm, fmom, fe = laws.roe_flux(*left, *right, md.kappa, self.entropy_fix)
        yield self.port.m_flow == sign * area * fm
        yield self.port.I_flow == sign * area * (fmom - pc)
        yield self.port.E_flow == sign * area * fe


class QuadraticOutlet(Model):
    """Outlet through a quadratic resistance normalised to ``u_nom`` at ``p_nom`` (§2.1).

    The law of the paper's test case, "a quadratic resistance, normalised to a fluid velocity
    of 10 m/s at a pressure of 1 bar", read as in srpv-physics.md §2.1 with an absolute
    reference: ``p = p_nom·(u/u_nom)·|u/u_nom|``
    (:func:`~acausal.components.srpv.laws.quadratic_resistance_pressure`). It is imposed at the end
    face: the face has the pressure, temperature and density of the boundary cell and the
    outflow velocity ``u_f = u_nom·sqrt(p_cell/p_nom)`` (the exact inverse of the law for
    ``p > 0``), and the flux through it is the Euler flux of that face state
    (:func:`~acausal.components.srpv.laws.euler_flux`). In steady flow ``u_cell = u_f``, i.e. the
    cell obeys the law (1 bar ↔ 10 m/s, 0.0934 kg/s for D = 0.1 m at 293 K). Imposing the law
    through a ghost cell of pressure ``p_nom·ξ|ξ|`` would be the same in steady state but
    starts from a vacuum ghost (``u = 0`` ↔ ``p = 0``), where the Roe flux breaks down.

    Connectors
        ``port``: :class:`GasPort` (flux role) at a pipe's ``"volume"`` end.
    States
        none.
    Parameters
        ``p_nom`` [Pa] (1e5), ``u_nom`` [m/s] (10), ``D`` [m] (pipe diameter, 0.1).
    Structural parameters
        ``side``: ``"b"`` (default, at a pipe's ``port_b``) or ``"a"``.
    Replaceable
        ``medium`` (default Air).
    """

    medium = Air
    side = StructuralParameter("b", type=str, description="pipe end: 'a' or 'b'")
    p_nom = Parameter(1e5, unit="Pa", min=0.0, description="pressure at u_nom")
    u_nom = Parameter(10.0, unit="m/s", min=0.0, description="nominal outflow velocity")
    D = Parameter(0.1, unit="m", min=0.0, description="pipe diameter")
    port = GasPort()

    def equations(self) -> Iterator[Equation]:
        md = self.medium
        sign = _side_sign(self._qual("side"), self.side)
        area = pi * self.D**2 / 4.0
        pc, Tc = self.port.p, self.port.T
        u_out = self.u_nom * sqrt(max(pc, 0.0) / self.p_nom)
        fm, fmom, fe = laws.euler_flux(md.rho(pc, Tc), sign * u_out, pc, md.kappa)
        yield self.port.m_flow == sign * area * fm
        yield self.port.I_flow == sign * area * (fmom - pc)
        yield self.port.E_flow == sign * area * fe

    @staticmethod
    def outflow_velocity(p: float, p_nom: float = 1e5, u_nom: float = 10.0) -> float:
        """Outflow velocity [m/s] at the pressure ``p`` [Pa] (for tests)."""
        return u_nom * (p / p_nom) ** 0.5


class FluidReservoir(SignalSource):
    """Pressure/temperature boundary for a :class:`FluidPort` (vessel, supply, ambient).

    ``port.p = p(t)``, ``port.h_outflow = medium.h(T(t))``; any mass flow is absorbed.

    Connectors
        ``port``: :class:`FluidPort`.
    States
        none.
    Parameters
        As :class:`SignalSource`.
    """

    port = FluidPort()

    def equations(self) -> Iterator[Equation]:
        yield self.port.p == self.p_signal()
        yield self.port.h_outflow == self.medium.h(self.T_signal())


class Ambient(Model):
    """The ambient: constant pressure and temperature for a :class:`FluidPort` (the vents).

    Connectors
        ``port``: :class:`FluidPort`.
    States
        none.
    Parameters
        ``p`` [Pa] (§3: p_amb = 1e5), ``T`` [K] (§3: T_amb = 293.15).
    Replaceable
        ``medium`` (default Air).
    """

    medium = Air
    p = Parameter(1e5, unit="Pa", min=0.0, description="ambient pressure")
    T = Parameter(293.15, unit="K", min=0.0, description="ambient temperature")
    port = FluidPort()

    def equations(self) -> Iterator[Equation]:
        yield self.port.p == self.p
        yield self.port.h_outflow == self.medium.h(self.T)


class MassFlowSource(Model):
    """Imposed mass flow rate into the connected component (electro-pneumatic actuator, §2.5).

    ``port.m_flow = −m_flow`` (so ``m_flow`` enters the connected component) at the
    temperature ``T`` (``h_outflow = medium.h(T)``). With ``use_input=True`` the rate comes
    from the signal input ``m_flow_in`` (e.g. a PID controller), else from the parameter.

    Connectors
        ``port``: :class:`FluidPort`; ``m_flow_in``: :class:`RealInput` (with ``use_input``).
    States
        none.
    Parameters
        ``m_flow`` [kg/s] (without ``use_input``), ``T`` [K].
    Structural parameters
        ``use_input`` (bool, default False).
    Replaceable
        ``medium`` (default Air).
    """

    medium = Air
    use_input = StructuralParameter(False, type=bool, description="rate from m_flow_in")
    T = Parameter(293.15, unit="K", min=0.0, description="temperature of the inflow")
    port = FluidPort()

    def setup(self) -> None:
        if self.use_input:
            self.declare("m_flow_in", RealInput())
        else:
            self.declare("m_flow", Parameter(0.0, unit="kg/s", description="mass flow rate"))

    def equations(self) -> Iterator[Equation]:
        rate = self.m_flow_in.u if self.use_input else self.m_flow
        yield self.port.m_flow == -rate
        yield self.port.h_outflow == self.medium.h(self.T)
