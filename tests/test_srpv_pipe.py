"""Tests of the gas-dynamics pipe, its stencil connector and the gas boundaries (issue 5).

srpv-physics.md §2.1 (Euler finite volumes with Roe fluxes, boundaries, test-case pipes) and
§2.2 (valve-pipe coupling). Includes an exact Riemann solver (Toro, "Riemann Solvers and
Numerical Methods for Fluid Dynamics", ch. 4) for the Sod shock tube.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import acausal
from acausal import Model, connect
from acausal.components.srpv import (
    Air,
    FixedTemperature,
    GasReservoir,
    Pipe,
    PrescribedAngle,
    PressureBoundary,
    QuadraticOutlet,
    Valve,
    laws,
)
from acausal.components.srpv.valve import FLOW_CHARACTERISTIC
from acausal.errors import ParameterError

KAPPA, R = Air.kappa, Air.R
AREA = math.pi * 0.1**2 / 4.0


def cells(res, name: str, n: int, k: int = -1) -> np.ndarray:
    """The per-cell variable ``name[i]`` at output index ``k`` as an array."""
    return np.array([res[f"{name}[{i}]"][k] for i in range(n)])


# ---------------------------------------------------------------------------------------------
# Exact Riemann solver (Toro 1999, §4.2-4.5), for the Sod test
# ---------------------------------------------------------------------------------------------


def _pressure_function(p: float, rho: float, pk: float, c: float, g: float) -> tuple[float,
                                                                                      float]:
    if p > pk:  # shock
        a = 2.0 / ((g + 1.0) * rho)
        b = (g - 1.0) / (g + 1.0) * pk
        q = math.sqrt(a / (p + b))
        return (p - pk) * q, q * (1.0 - 0.5 * (p - pk) / (b + p))
    # rarefaction
    ratio = p / pk
    f = 2.0 * c / (g - 1.0) * (ratio ** ((g - 1.0) / (2.0 * g)) - 1.0)
    return f, ratio ** (-(g + 1.0) / (2.0 * g)) / (rho * c)


def exact_riemann(left: tuple[float, float, float], right: tuple[float, float, float],
                  xi: np.ndarray, g: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact solution ``(rho, u, p)`` of the Riemann problem at ``xi = (x - x0)/t``."""
    rl, ul, pl = left
    rr, ur, pr = right
    cl, cr = math.sqrt(g * pl / rl), math.sqrt(g * pr / rr)
    p = 0.5 * (pl + pr)
    for _ in range(100):  # Newton on f_L(p) + f_R(p) + Δu = 0
        fl, dl = _pressure_function(p, rl, pl, cl, g)
        fr, dr = _pressure_function(p, rr, pr, cr, g)
        step = (fl + fr + ur - ul) / (dl + dr)
        p = max(p - step, 1e-8 * p)
        if abs(step) < 1e-14 * p:
            break
    fl, _ = _pressure_function(p, rl, pl, cl, g)
    fr, _ = _pressure_function(p, rr, pr, cr, g)
    u = 0.5 * (ul + ur) + 0.5 * (fr - fl)
    gm = (g - 1.0) / (g + 1.0)
    out = np.zeros((3, xi.size))
    for j, s in enumerate(xi):
        if s <= u:
            rho_k, u_k, p_k, c_k, sgn = rl, ul, pl, cl, 1.0
        else:
            rho_k, u_k, p_k, c_k, sgn = rr, ur, pr, cr, -1.0
        # mirror the right side onto the left one
        s_m, u_m, ustar = sgn * s, sgn * u_k, sgn * u
        if p > p_k:  # shock
            shock = u_m - c_k * math.sqrt((g + 1.0) / (2.0 * g) * p / p_k + (g - 1.0) / (2.0 * g))
            if s_m <= shock:
                w = (rho_k, u_m, p_k)
            else:
                w = (rho_k * (p / p_k + gm) / (gm * p / p_k + 1.0), ustar, p)
        else:  # rarefaction
            head = u_m - c_k
            tail = ustar - c_k * (p / p_k) ** ((g - 1.0) / (2.0 * g))
            if s_m <= head:
                w = (rho_k, u_m, p_k)
            elif s_m > tail:
                w = (rho_k * (p / p_k) ** (1.0 / g), ustar, p)
            else:
                uf = 2.0 / (g + 1.0) * (c_k + 0.5 * (g - 1.0) * u_m + s_m)
                cf = 2.0 / (g + 1.0) * (c_k + 0.5 * (g - 1.0) * (u_m - s_m))
                w = (rho_k * (cf / c_k) ** (2.0 / (g - 1.0)), uf,
                     p_k * (cf / c_k) ** (2.0 * g / (g - 1.0)))
        out[:, j] = (w[0], sgn * w[1], w[2])
    return out[0], out[1], out[2]


def test_exact_riemann_solver_reproduces_sod():
    """Toro's Table 4.3 values for Sod's test (p* = 0.30313, u* = 0.92745)."""
    rho, u, p = exact_riemann((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), np.array([0.5]), 1.4)
    assert p[0] == pytest.approx(0.30313, abs=1e-5)
    assert u[0] == pytest.approx(0.92745, abs=1e-5)
    assert rho[0] == pytest.approx(0.42632, abs=1e-5)  # between contact and shock
    rho, _, _ = exact_riemann((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), np.array([0.0, 1.0]), 1.4)
    assert rho[1] == pytest.approx(0.26557, abs=1e-5)  # left of the contact


# ---------------------------------------------------------------------------------------------
# Closed pipe: conservation
# ---------------------------------------------------------------------------------------------

N_CLOSED = 20
_x = (np.arange(N_CLOSED) + 0.5) / N_CLOSED
P_BUMP = 1e5 + 3e4 * np.exp(-((_x - 0.3) ** 2) / 0.005)


class ClosedPipe(Model):
    """A pipe with both ends closed (unconnected volume ends are walls), a pressure bump."""

    pipe = Pipe(n=N_CLOSED, L=1.0, f_D=0.0, p_start=list(P_BUMP), T_start=300.0)


def test_closed_pipe_conserves_mass_and_energy():
    m = acausal.compile(ClosedPipe)
    assert m.statistics.states == 3 * N_CLOSED
    assert m.statistics.nonlinear_systems == [] and m.statistics.linear_systems == []
    res = m.simulate(0.02, solver="cvodes", rtol=1e-8, atol=1e-8, n_points=2001)
    n = N_CLOSED
    dx_a = AREA * 1.0 / n
    mass = sum(res[f"pipe.rho[{i}]"] for i in range(n)) * dx_a
    energy = sum(res[f"pipe.rhoE[{i}]"] for i in range(n)) * dx_a
    momentum = sum(res[f"pipe.mom[{i}]"] for i in range(n)) * dx_a
    assert np.max(np.abs(mass / mass[0] - 1.0)) < 1e-12
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-12
    # the waves really travel and reflect (several transits of 1 m at ~350 m/s)
    assert np.ptp(res[f"pipe.p[{n - 1}]"]) > 5e3
    # momentum changes only by the wall pressure forces: A (p_first - p_last)
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(res.time) * (
        (res["pipe.p[0]"] - res[f"pipe.p[{n - 1}]"])[1:]
        + (res["pipe.p[0]"] - res[f"pipe.p[{n - 1}]"])[:-1]))]) * AREA
    assert np.max(np.abs(momentum - momentum[0] - impulse)) < 1e-3 * np.max(np.abs(impulse))
    # the end faces are walls: no mass and energy flow through the ports
    for port in ("port_a", "port_b"):
        assert np.all(res[f"pipe.{port}.m_flow"] == 0.0)


def test_pipe_structural_parameters_are_checked():
    with pytest.raises(ParameterError, match="port_a_type"):
        acausal.compile(ClosedPipe, {"pipe.port_a_type": "wall"})
    with pytest.raises(ParameterError, match="p_start"):
        acausal.compile(ClosedPipe, {"pipe.p_start": [1e5, 2e5]})


# ---------------------------------------------------------------------------------------------
# Sod shock tube, and two joined pipes = one pipe
# ---------------------------------------------------------------------------------------------

N_SOD = 100
SOD_LEFT = (1.0, 0.0, 1e5)  # rho [kg/m3], u [m/s], p [Pa]
SOD_RIGHT = (0.125, 0.0, 1e4)
T_SOD = 0.2 / math.sqrt(1e5)  # Sod's t = 0.2 in units of the left sound-speed scale
_xs = (np.arange(N_SOD) + 0.5) / N_SOD
_left = _xs < 0.5


class SodTube(Model):
    """Sod's shock tube in one pipe of 100 cells (1 m, initial jump at 0.5 m)."""

    pipe = Pipe(n=N_SOD, L=1.0, f_D=0.0,
                p_start=list(np.where(_left, SOD_LEFT[2], SOD_RIGHT[2])),
                T_start=list(np.where(_left, SOD_LEFT[2] / (R * SOD_LEFT[0]),
                                      SOD_RIGHT[2] / (R * SOD_RIGHT[0]))))


class JoinedSodTube(Model):
    """The same tube as two pipes of 50 cells joined by one stencil connection."""

    left = Pipe(n=N_SOD // 2, L=0.5, f_D=0.0, p_start=SOD_LEFT[2],
                T_start=SOD_LEFT[2] / (R * SOD_LEFT[0]))
    right = Pipe(n=N_SOD // 2, L=0.5, f_D=0.0, port_a_type="face", p_start=SOD_RIGHT[2],
                 T_start=SOD_RIGHT[2] / (R * SOD_RIGHT[0]))

    def equations(self):
        yield connect(self.left.port_b, self.right.port_a)


def _cell_averages(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    k = 32  # exact solution averaged over each cell
    x = (np.arange(N_SOD * k) + 0.5) / (N_SOD * k)
    rho, u, p = exact_riemann(SOD_LEFT, SOD_RIGHT, (x - 0.5) / t, KAPPA)
    return tuple(a.reshape(N_SOD, k).mean(axis=1) for a in (rho, u, p))


@pytest.fixture(scope="module")
def sod_single():
    m = acausal.compile(SodTube)
    return m, m.simulate(T_SOD, solver="RK45", rtol=1e-7, atol=1e-7, n_points=3)


@pytest.fixture(scope="module")
def sod_joined():
    m = acausal.compile(JoinedSodTube)
    return m, m.simulate(T_SOD, solver="RK45", rtol=1e-7, atol=1e-7, n_points=3)


def test_sod_shock_tube_matches_the_exact_solution(sod_single):
    m, res = sod_single
    assert m.statistics.states == 3 * N_SOD
    rho = cells(res, "pipe.rho", N_SOD)
    u = cells(res, "pipe.u", N_SOD)
    p = cells(res, "pipe.p", N_SOD)
    rho_ex, u_ex, p_ex = _cell_averages(T_SOD)

    def l1(num: np.ndarray, ex: np.ndarray, scale: float) -> float:
        return float(np.mean(np.abs(num - ex)) / scale)

    # first-order Roe at 100 cells: a few percent (smeared contact and shock)
    errors = (l1(rho, rho_ex, np.mean(np.abs(rho_ex))), l1(p, p_ex, np.mean(np.abs(p_ex))),
              l1(u, u_ex, np.max(np.abs(u_ex))))
    assert max(errors) < 0.05, errors
    # the plateaus: p* and u* of the star region (Toro: 0.30313 p_L, 0.92745 sqrt(p_L/rho_L))
    star = (_xs > 0.62) & (_xs < 0.72)
    assert np.median(p[star]) == pytest.approx(0.30313e5, rel=0.01)
    assert np.median(u[star]) == pytest.approx(0.92745 * math.sqrt(1e5), rel=0.01)
    # ... and the scheme is really resolving waves: far from the exact solution at t = 0
    assert l1(cells(res, "pipe.rho", N_SOD, 0), rho_ex, np.mean(rho_ex)) > 0.1


def test_two_joined_pipes_behave_as_one(sod_single, sod_joined):
    m2, joined = sod_joined
    _, single = sod_single
    assert m2.statistics.states == 3 * N_SOD
    assert m2.statistics.for_component("right").states == 3 * N_SOD // 2
    h = N_SOD // 2
    for var in ("rho", "mom", "rhoE", "p"):
        one = cells(single, f"pipe.{var}", N_SOD)
        two = np.concatenate([cells(joined, f"left.{var}", h), cells(joined, f"right.{var}", h)])
        assert np.allclose(two, one, rtol=1e-5, atol=1e-5 * np.max(np.abs(one)))
    # the joining face carries the flux of an interior face: mass is conserved across it
    assert joined["left.port_b.m_flow"][-1] == pytest.approx(-joined["right.port_a.m_flow"][-1])
    assert joined["right.port_a.m_flow"][-1] > 0.1  # gas flows from left to right


# ---------------------------------------------------------------------------------------------
# Steady flow: pipe friction, outlet resistance, valve
# ---------------------------------------------------------------------------------------------


class FlowingPipe(Model):
    """Inlet reservoir -> 20 m pipe -> quadratic outlet resistance (10 m/s at 1 bar)."""

    inlet = PressureBoundary(p0=1.003e5, T0=293.15)
    pipe = Pipe(n=10, L=20.0, D=0.1, f_D=0.02, p_start=1e5, u_start=10.0)
    outlet = QuadraticOutlet(p_nom=1e5, u_nom=10.0)

    def equations(self):
        yield connect(self.inlet.port, self.pipe.port_a)
        yield connect(self.pipe.port_b, self.outlet.port)


@pytest.fixture(scope="module")
def flowing() -> acausal.CompiledModel:
    return acausal.compile(FlowingPipe)


@pytest.mark.parametrize("f_D", [0.02, 0.0])
def test_steady_pipe_flow_gives_the_darcy_pressure_drop(flowing, f_D):
    res = flowing.simulate(6.0, solver="cvodes", rtol=1e-9, atol=1e-9, n_points=61,
                           params={"pipe.f_D": f_D})
    n = 10
    p = cells(res, "pipe.p", n)
    u = cells(res, "pipe.u", n)
    rho = cells(res, "pipe.rho", n)
    assert np.max(np.abs(p - cells(res, "pipe.p", n, -11))) < 0.05  # steady
    # steady: the same mass flow through inlet and outlet, and in every cell (up to the
    # numerical dissipation of the first-order Roe flux: ~ Δp_cell/(2c) in the interior, and
    # the boundary cell, whose velocity differs from the imposed face velocity, < 1 %)
    m_flow = res["outlet.port.m_flow"][-1]
    assert -res["inlet.port.m_flow"][-1] == pytest.approx(m_flow, rel=1e-5)
    assert np.allclose(AREA * rho * u, m_flow, rtol=1e-2)
    # ... and the same total enthalpy (adiabatic pipe)
    assert res["outlet.port.E_flow"][-1] / m_flow == pytest.approx(
        res["inlet.port.E_flow"][-1] / res["inlet.port.m_flow"][-1], rel=1e-5)
    # the outlet law at the end face: 1 bar at 10 m/s, quadratic
    u_face = m_flow / (AREA * rho[-1])
    assert p[-1] == pytest.approx(1e5 * (u_face / 10.0) ** 2, rel=1e-9)
    assert u[-1] == pytest.approx(u_face, rel=1e-2)
    assert 9.0 < u.mean() < 12.0
    # pressure drop along the interior cells (centres 0 … 8, 16 m apart); the last cell has the
    # pressure of the end face (the outlet law holds at x = L), half a cell further on
    dp = p[0] - p[-2]
    u_flux = m_flow / (AREA * rho[:-1])
    darcy = 0.02 * (16.0 / 0.1) * np.mean(0.5 * rho[:-1] * u_flux**2)
    if f_D > 0:
        assert dp == pytest.approx(darcy, rel=0.02)  # ~ 190 Pa: small, as expected
        assert dp < 1e-2 * p.mean()
        assert p[-2] - p[-1] == pytest.approx(1.5 * darcy / 8, rel=0.02)
    else:
        assert abs(p[0] - p[-1]) < 0.02 * darcy  # frictionless: (almost) no drop at all


class ValveLine(Model):
    """Inlet (3 bar) -> pipe -> valve at a fixed angle -> pipe -> outlet resistance."""

    inlet = PressureBoundary(p0=3e5, T0=293.15)
    up = Pipe(n=4, L=2.0, p_start=3e5)
    valve = Valve()
    down = Pipe(n=4, L=2.0, p_start=1.5e5)
    outlet = QuadraticOutlet()
    angle = PrescribedAngle(phi=math.radians(20.0))

    def equations(self):
        yield connect(self.inlet.port, self.up.port_a)
        yield connect(self.up.port_b, self.valve.port_a)
        yield connect(self.valve.port_b, self.down.port_a)
        yield connect(self.down.port_b, self.outlet.port)
        yield connect(self.angle.flange, self.valve.flange)


def _expected_valve_flow(alpha_deg: float, p_up: float = 3e5, T: float = 293.15) -> tuple[
        float, float]:
    """Flow and downstream pressure from Eq. 1 and the outlet law (pipes neglected)."""
    area = FLOW_CHARACTERISTIC(alpha_deg) * AREA

    def mismatch(p_d: float) -> float:
        valve = laws.valve_mass_flow(p_up, p_d, p_up / (R * T), p_d / (R * T), area, KAPPA)
        outlet = p_d / (R * T) * AREA * 10.0 * math.sqrt(p_d / 1e5)
        return valve - outlet

    p_d = brentq(mismatch, 1e3, p_up - 1.0, xtol=1e-6)
    return p_d / (R * T) * AREA * 10.0 * math.sqrt(p_d / 1e5), p_d


@pytest.fixture(scope="module")
def valve_line() -> acausal.CompiledModel:
    return acausal.compile(ValveLine)


@pytest.mark.parametrize("alpha", [20.0, 35.0])
def test_valve_line_steady_state_flow(valve_line, alpha):
    st = valve_line.statistics
    assert st.for_component("valve").states == 0
    assert st.states == 3 * 4 * 2
    assert st.nonlinear_systems == []
    res = valve_line.simulate(3.0, solver="cvodes", rtol=1e-9, atol=1e-9, n_points=31,
                              params={"angle.phi": math.radians(alpha)})
    m_flow, p_d = _expected_valve_flow(alpha)
    assert res["valve.m_flow"][-1] == pytest.approx(m_flow, rel=5e-3)
    assert res["down.p[0]"][-1] == pytest.approx(p_d, rel=5e-3)
    # steady: the same flow at the inlet, through the valve and out of the outlet
    assert res["inlet.port.m_flow"][-1] == pytest.approx(-m_flow, rel=5e-3)
    assert res["outlet.port.m_flow"][-1] == pytest.approx(res["valve.m_flow"][-1], rel=1e-6)
    choked = p_d / 3e5 < laws.critical_pressure_ratio(KAPPA)
    assert choked == (alpha == 20.0)  # one case on each side of the critical ratio
    # isenthalpic valve, adiabatic pipes: the same total enthalpy at inlet and outlet
    h_in = res["inlet.port.E_flow"][-1] / res["inlet.port.m_flow"][-1]
    assert res["outlet.port.E_flow"][-1] / res["outlet.port.m_flow"][-1] == pytest.approx(
        h_in, rel=1e-8)
    assert res["valve.h0"][-1] == pytest.approx(h_in, rel=1e-8)
    assert abs(res["down.T[0]"][-1] - 293.15) < 0.5  # a throttled ideal gas keeps T


class FilledPipe(Model):
    """A reservoir at 2 bar feeding a closed pipe through a face end."""

    source = GasReservoir(p0=2e5, T0=293.15)
    pipe = Pipe(n=5, L=1.0, f_D=0.02, port_a_type="face", p_start=1e5)

    def equations(self):
        yield connect(self.source.port, self.pipe.port_a)


def test_reservoir_fills_a_pipe_through_a_face_end():
    res = acausal.compile(FilledPipe).simulate(1.0, solver="cvodes", rtol=1e-8, atol=1e-8,
                                               n_points=11)
    p = cells(res, "pipe.p", 5)
    assert np.allclose(p, 2e5, rtol=2e-3)
    assert res["pipe.port_a.m_flow"][1] > 0.0 or res["pipe.port_a.m_flow"][0] > 0.0


class ReversedLine(Model):
    """Flow against the axis: a pressure boundary at port_b, the outlet at port_a."""

    outlet = QuadraticOutlet(side="a")
    pipe = Pipe(n=5, L=5.0, f_D=0.02, p_start=1e5)
    inlet = PressureBoundary(side="b", p0=1.5e5, T0=320.0)

    def equations(self):
        yield connect(self.outlet.port, self.pipe.port_a)
        yield connect(self.pipe.port_b, self.inlet.port)


def test_boundaries_work_at_either_end():
    res = acausal.compile(ReversedLine).simulate(3.0, solver="cvodes", rtol=1e-9, atol=1e-9,
                                                 n_points=31)
    u = cells(res, "pipe.u", 5)
    p = cells(res, "pipe.p", 5)
    assert np.all(u < -5.0)  # flowing from port_b to port_a
    assert p[0] < p[-1] < 1.5e5
    m_flow = res["outlet.port.m_flow"][-1]  # into the outlet
    assert m_flow > 0.0
    assert res["inlet.port.m_flow"][-1] == pytest.approx(-m_flow, rel=1e-5)
    assert m_flow == pytest.approx(p[0] / (R * res["pipe.T[0]"][-1]) * AREA * 10.0
                                   * math.sqrt(p[0] / 1e5), rel=1e-9)
    assert res["pipe.T[0]"][-1] == pytest.approx(320.0, abs=0.5)  # the inflow temperature


class HeatedPipe(Model):
    """A closed pipe exchanging heat with a fixed-temperature wall."""

    pipe = Pipe(n=4, L=1.0, f_D=0.0, use_heat_transfer=True, p_start=1e5, T_start=293.15,
                alpha=50.0)
    wall = FixedTemperature(T=350.0)

    def equations(self):
        yield connect(self.pipe.heat, self.wall.port)


def test_pipe_wall_heat_transfer():
    res = acausal.compile(HeatedPipe).simulate(4.0, solver="cvodes", rtol=1e-10, atol=1e-9,
                                               n_points=4001)
    energy = sum(res[f"pipe.rhoE[{i}]"] for i in range(4)) * AREA * 0.25
    heat = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(res.time) * (
        res["pipe.heat.Q_flow"][1:] + res["pipe.heat.Q_flow"][:-1]))])
    assert np.allclose(energy - energy[0], heat, atol=1e-5 * np.max(heat))
    T = res["pipe.T[0]"]
    # isochoric heating: rho cv V dT/dt = alpha pi D L (T_w - T) -> time constant
    tau = (1e5 / (R * 293.15)) * Air.cv * (0.1 / 4.0) / 50.0
    k = np.searchsorted(res.time, tau)
    assert (350.0 - T[k]) / (350.0 - 293.15) == pytest.approx(math.exp(-1.0), rel=0.02)
    assert res["pipe.p[0]"][-1] > 1e5 * 340.0 / 293.15


class TwoValveLine(Model):
    """The §3 test case with both valve angles prescribed at the design angles α*.

    source → P1 → V1 → P2 → P3 → V2 → P4 → outlet, 4 × 20 m × Ø0.1 m, 10 cells each; P2 and
    P3 are joined directly (volume end to face end).
    """

    source = PressureBoundary(p0=3e5)
    p1 = Pipe(n=10, p_start=3e5)
    v1 = Valve()
    p2 = Pipe(n=10, p_start=2e5)
    p3 = Pipe(n=10, p_start=2e5, port_a_type="face")
    v2 = Valve()
    p4 = Pipe(n=10, p_start=1e5)
    outlet = QuadraticOutlet()
    angle1 = PrescribedAngle(phi=math.radians(16.9))
    angle2 = PrescribedAngle(phi=math.radians(18.8))

    def equations(self):
        yield connect(self.source.port, self.p1.port_a)
        yield connect(self.p1.port_b, self.v1.port_a)
        yield connect(self.v1.port_b, self.p2.port_a)
        yield connect(self.p2.port_b, self.p3.port_a)
        yield connect(self.p3.port_b, self.v2.port_a)
        yield connect(self.v2.port_b, self.p4.port_a)
        yield connect(self.p4.port_b, self.outlet.port)
        yield connect(self.angle1.flange, self.v1.flange)
        yield connect(self.angle2.flange, self.v2.flange)


def test_two_valve_line_design_point():
    """At the design angles the line carries ≈ 0.0934 kg/s at 2 and 1 bar (srpv-physics.md §3)."""
    m = acausal.compile(TwoValveLine)
    st = m.statistics
    assert st.states == 4 * 30
    assert st.nonlinear_systems == [] and st.linear_systems == []
    for valve in ("v1", "v2"):
        assert st.for_component(valve).states == 0
    res = m.simulate(1.0, solver="cvodes", rtol=1e-8, atol=1e-8, n_points=11,
                     steady_state_init=True)
    assert np.ptp(res["v1.m_flow"]) < 1e-9  # it is a steady state
    assert res["v1.m_flow"][-1] == pytest.approx(res["v2.m_flow"][-1], rel=1e-9)
    assert res["v1.m_flow"][-1] == pytest.approx(0.0934, rel=0.015)
    assert res["p2.p[0]"][-1] == pytest.approx(2e5, rel=0.015)
    assert res["p4.p[0]"][-1] == pytest.approx(1e5, rel=0.015)
    # V2 is choked at the design point (r ≈ 0.5), V1 is not
    r_crit = laws.critical_pressure_ratio(KAPPA)
    assert res["p4.p[0]"][-1] / res["p3.p[9]"][-1] < r_crit < (
        res["p2.p[0]"][-1] / res["p1.p[9]"][-1])
