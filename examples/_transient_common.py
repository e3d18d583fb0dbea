"""The pressure-regulated pipe of the paper's Sections 6.1 and 6.2 (Figures 17–19).

Shared by ``aero_torque_transient.py`` (Figs. 17/18) and ``oscillatory_heating.py``
(Fig. 19): one self-regulating valve between two pipes, an inlet reservoir whose pressure is
constant, harmonic or a chirp from a switch-on time
(:class:`~acausal.components.srpv.PressureBoundary`
with the :func:`~acausal.components.srpv.waveform` signal), and the quadratic outlet of the
test case.

``source → P1 → valve → P2 → outlet``; the valve's reducers are supplied from P1's last cell
and its sensing line taps P2's first cell, as in the two-valve test case
(``oscillation_test_case.py``). Pipes of 20 m and Ø0.1 m (srpv-physics.md §3).

Pressure level. The reference parameter set (srpv-physics.md §3) has a Ø70 mm actuator that
produces ≈ 385 N per bar of chamber pressure; at the paper's Fig. 19 amplitude of 20 bar the
aerodynamic closing torque (≈ 600–900 N at the piston) would overwhelm it (srpv-physics.md
§5, notes on Figs. 17–19). We keep the actuator of the reference set — the one whose
friction, volumes and reducers were tuned and checked — and scale the pressure level
instead: mean inlet 4 bar, regulated to 2 bar, inlet amplitude 1 bar for the chirp and
2 bar (the paper's 20 bar scaled by 1/10) for the heating case. A Ø150 mm actuator would
need new set pressures, volumes, friction and reducer sizes, i.e. a new, unchecked
parameter set; the scaled pressure keeps every actuator parameter as checked.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from acausal import Model, StructuralParameter, connect
from acausal.components.srpv import (
    FLOW_CHARACTERISTIC,
    Air,
    Pipe,
    PressureBoundary,
    QuadraticOutlet,
    SelfRegulatingValve,
    design_set_pressure,
    laws,
    waveform,
)

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from _plotting import pyplot as pyplot  # noqa: E402  (re-exported: tc.pyplot())

PIPE_LENGTH, PIPE_DIAMETER, DARCY = 20.0, 0.1, 0.02
P_MEAN, P_TARGET = 4e5, 2e5           # inlet mean pressure, regulated pressure [Pa]
T_REF = 293.15                        # default inlet and environment temperature [K]
OUTLET_P_NOM, OUTLET_U_NOM = 1e5, 10.0
ALPHA_OFFSET = 0.0                    # start at the design angle
N_CELLS = 10


@dataclass(frozen=True)
class DesignPoint:
    """Steady operating point of the regulated pipe at the mean inlet pressure."""

    p_in: float       # inlet pressure [Pa]
    p_target: float   # regulated pressure downstream of the valve [Pa]
    T_in: float       # inlet temperature [K]  # noqa: N815
    m_flow: float     # mass flow rate [kg/s]
    f_alpha: float    # area factor f(α*) [-]
    alpha_deg: float  # design angle α* [deg]
    p_set: float      # reducer set pressure from the force balance at α* [Pa]


def design_point(p_in: float = P_MEAN, p_target: float = P_TARGET, T_in: float = T_REF,  # noqa: N803
                 D: float = PIPE_DIAMETER, aero_scale: float = 1.0) -> DesignPoint:  # noqa: N803
    """Valve angle and reducer set pressure at which ``p_in`` is regulated to ``p_target``.

    The flow is that of the quadratic outlet at ``p_target`` (pipe friction neglected:
    ≈ 1 kPa over 20 m), ``ṁ = ρ(p, T)·A·u_nom·sqrt(p/p_nom)``; the valve's area factor follows
    from the flow function (:func:`~acausal.components.srpv.laws.valve_mass_flow`) and the angle
    from
    the monotone characteristic ``f(α)``; the set pressure from
    :func:`~acausal.components.srpv.design_set_pressure` (force balance with the aerodynamic torque,
    times ``aero_scale``, at ``α*`` and the pressure drop ``p_in − p_target``). The valve is
    isenthalpic, so the gas downstream has the inlet temperature.
    """
    area = math.pi * D**2 / 4.0
    rho_out = p_target / (Air.R * T_in)
    m_flow = rho_out * area * OUTLET_U_NOM * math.sqrt(p_target / OUTLET_P_NOM)
    rho_in = p_in / (Air.R * T_in)
    per_area = float(laws.valve_mass_flow(p_in, p_target, rho_in, rho_out, area, Air.kappa))
    f_alpha = m_flow / per_area
    alpha = brentq(lambda a: float(FLOW_CHARACTERISTIC(a)) - f_alpha, 0.0, 90.0, xtol=1e-10)
    p_set = design_set_pressure(p_target, alpha, aero_scale * (p_in - p_target), D=D)
    return DesignPoint(p_in, p_target, T_in, m_flow, f_alpha, alpha, p_set)


def equilibrium(p_set: float, aero_scale: float, p_in: float = P_MEAN,
                T_in: float = T_REF, D: float = PIPE_DIAMETER) -> DesignPoint:  # noqa: N803
    """The steady state that the set pressure ``p_set`` regulates to with ``aero_scale``.

    The inverse of :func:`design_point`: the regulated pressure ``p`` at which the force
    balance of the design holds, ``design_point(p_in, p, T_in, D, aero_scale).p_set =
    p_set``. Without aerodynamic torque the same set pressure holds a higher pressure (the
    closing torque is missing), e.g. 2.24 bar instead of 2 bar at the reference point.
    """
    p = brentq(lambda pt: design_point(p_in, pt, T_in, D, aero_scale).p_set - p_set,
               0.3 * p_in, 0.95 * p_in, xtol=1e-3)
    return design_point(p_in, p, T_in, D, aero_scale)


def regulated_pipe_overrides(design: DesignPoint, *, T_env: float = T_REF,  # noqa: N803
                             n_cells: int = N_CELLS,
                             alpha_offset: float = ALPHA_OFFSET) -> dict[str, float]:
    """Structural overrides of :class:`RegulatedPipe` for ``design`` (initial state, p_set)."""
    area = math.pi * PIPE_DIAMETER**2 / 4.0
    u_in = design.m_flow / (design.p_in / (Air.R * design.T_in) * area)
    u_out = design.m_flow / (design.p_target / (Air.R * design.T_in) * area)
    return {"n_cells": n_cells, "p_in_start": design.p_in, "p_out_start": design.p_target,
            "u_in_start": u_in, "u_out_start": u_out,
            "T_gas_start": design.T_in, "T_actuator_start": T_env,
            "alpha_start": design.alpha_deg + alpha_offset, "p_set_start": design.p_set}


class RegulatedPipe(Model):
    """One SRPV regulating a pipe fed by a signal-driven inlet (the paper's Figure 17).

    ``source → P1 → valve → P2 → outlet``. The inlet ``source`` is a
    :class:`~acausal.components.srpv.PressureBoundary`: ``p(t) = p0 + p_amp·w(t)`` with the chirp
    ``w`` of :func:`~acausal.components.srpv.waveform` (``f_start``, ``f_end``, ``t_sweep``,
    ``t_on``),
    temperature ``T0``. The valve regulates ``valve.port_b.p`` (P2's first cell) with its
    reducers supplied from P1's last cell. The environment of the actuator is at
    ``valve.actuator.T_amb``.

    Results: ``source.port.p`` is not the inlet pressure (it is P1's first cell); the
    prescribed inlet pressure is recomputed by :func:`inlet_pressure`. ``valve.body.alpha_deg``
    the disc angle, ``valve.port_a.p``/``valve.port_b.p`` the pressures up- and downstream,
    ``valve.actuator.lower.T``/``upper.T`` the chamber gas temperatures.

    Structural parameters (the initial state; :func:`regulated_pipe_overrides`)
        ``n_cells``: cells per pipe (10). ``p_in_start``, ``p_out_start`` [Pa]: pipe
        pressures up- and downstream, ``u_in_start``, ``u_out_start`` [m/s] their
        velocities (the design flow). ``T_gas_start`` [K]: pipe gas temperature.
        ``T_actuator_start`` [K]: chambers, piston and wall. ``alpha_start`` [deg]: valve
        angle. ``p_set_start`` [Pa]: upper chamber and pilot pressure.
    """

    n_cells = StructuralParameter(N_CELLS, type=int, description="cells per pipe")
    p_in_start = StructuralParameter(P_MEAN, type=float, description="P1 start pressure [Pa]")
    p_out_start = StructuralParameter(P_TARGET, type=float, description="P2 start pressure [Pa]")
    u_in_start = StructuralParameter(0.0, type=float, description="P1 start velocity [m/s]")
    u_out_start = StructuralParameter(0.0, type=float, description="P2 start velocity [m/s]")
    T_gas_start = StructuralParameter(T_REF, type=float, description="pipe start T [K]")
    T_actuator_start = StructuralParameter(T_REF, type=float, description="actuator start T [K]")
    alpha_start = StructuralParameter(25.0, type=float, description="valve start angle [deg]")
    p_set_start = StructuralParameter(2.2e5, type=float, description="upper start p [Pa]")

    source = PressureBoundary(p0=P_MEAN, T0=T_REF, D=PIPE_DIAMETER)
    P1 = Pipe(n=lambda m: m.n_cells, L=PIPE_LENGTH, D=PIPE_DIAMETER, f_D=DARCY,
              p_start=lambda m: m.p_in_start, u_start=lambda m: m.u_in_start,
              T_start=lambda m: m.T_gas_start)
    valve = SelfRegulatingValve(
        p_target=P_TARGET, alpha_start=lambda m: m.alpha_start,
        p_lower_start=lambda m: m.p_out_start, p_upper_start=lambda m: m.p_set_start,
        T_start=lambda m: m.T_actuator_start, body={"D": PIPE_DIAMETER})
    P2 = Pipe(n=lambda m: m.n_cells, L=PIPE_LENGTH, D=PIPE_DIAMETER, f_D=DARCY,
              p_start=lambda m: m.p_out_start, u_start=lambda m: m.u_out_start,
              T_start=lambda m: m.T_gas_start)
    outlet = QuadraticOutlet(p_nom=OUTLET_P_NOM, u_nom=OUTLET_U_NOM, D=PIPE_DIAMETER)

    def equations(self):
        yield connect(self.source.port, self.P1.port_a)
        yield connect(self.P1.port_b, self.valve.port_a)
        yield connect(self.valve.port_b, self.P2.port_a)
        yield connect(self.P2.port_b, self.outlet.port)
        yield connect(self.P1.tap_b, self.valve.supply)
        yield connect(self.P2.tap_a, self.valve.sensing)


def inlet_pressure(t: np.ndarray, params: dict[str, float]) -> np.ndarray:
    """The prescribed inlet pressure [Pa] at the times ``t`` (the source's own formula)."""
    return params["source.p0"] + params["source.p_amp"] * waveform(
        np.asarray(t, float), params["source.f_start"], params["source.f_end"],
        params["source.t_sweep"], params["source.t_on"])


def window_stats(t: np.ndarray, y: np.ndarray, window: tuple[float, float]) -> dict[str, float]:
    """Time mean (trapezoidal), minimum and maximum of ``y`` over ``window``."""
    sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    ts, ys = t[sel], y[sel]
    return {"mean": float(np.trapezoid(ys, ts) / (ts[-1] - ts[0])), "min": float(ys.min()),
            "max": float(ys.max())}


# ---- command line and figures shared by the two scripts ----


def add_output_args(ap: argparse.ArgumentParser, out: str, quick_help: str) -> None:
    """``--out`` (default ``out``), ``--quick`` and ``--cells``."""
    ap.add_argument("--out", default=out, help="output folder")
    ap.add_argument("--quick", action="store_true", help=quick_help)
    ap.add_argument("--cells", type=int, default=None, help="cells per pipe (10; --quick 5)")


def add_solver_args(ap: argparse.ArgumentParser) -> None:
    """``--solver`` (idas), ``--rtol`` (1e-5) and ``--atol`` (1e-6)."""
    ap.add_argument("--solver", default="idas")
    ap.add_argument("--rtol", type=float, default=1e-5)
    ap.add_argument("--atol", type=float, default=1e-6)


def cells_of(args: argparse.Namespace) -> int:
    """``--cells``, else 5 for ``--quick``, else :data:`N_CELLS`."""
    return args.cells if args.cells is not None else (5 if args.quick else N_CELLS)


def save_figure(fig, path: Path) -> Path:
    """Write ``fig`` as PNG (110 dpi, tight), close it and return ``path``."""
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
