"""Tests of the SRPV pneumatic, thermal and fluid components (issue 5).

Chamber (Listing 1), piston with LuGre friction (Eq. 3), thermal network, valve (Eqs. 1-2),
sensing line and pressure reducers, each compiled and simulated through acausal. Reference:
srpv-physics.md (sections cited per test).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import acausal
from acausal import Model, connect, time
from acausal.components.srpv import (
    Air,
    Ambient,
    Chamber,
    FixedPosition,
    FixedTemperature,
    FluidReservoir,
    GasReservoir,
    MassFlowSource,
    Piston,
    PrescribedAngle,
    PrescribedForce,
    PrescribedMotion,
    PressureReducers,
    SensingLine,
    ThermalConductor,
    ThermalMass,
    Valve,
    laws,
    waveform,
)
from acausal.components.srpv.valve import FLOW_CHARACTERISTIC, TORQUE_COEFFICIENT, piston_aero_force
from acausal.connectors import RealOutput
from acausal.errors import BalanceError, ParameterError
from acausal.functions import Table1D

KAPPA, R, CV = Air.kappa, Air.R, Air.cv
FS, FC, VS, FV = 40.0, 15.0, 0.002, 200.0  # srpv-physics.md §3


def outputs_function(m: acausal.CompiledModel, names: list[str]) -> ca.Function:
    """``(t, x, z, p) -> outputs`` of a compiled model, for evaluating algebraic models."""
    pr = m.problem
    return ca.Function("out", [pr.t, pr.x, pr.z, pr.p], [ca.vertcat(*[pr.outputs[n]
                                                                      for n in names])])


# ---------------------------------------------------------------------------------------------
# Chamber (Listing 1, srpv-physics.md §2.4)
# ---------------------------------------------------------------------------------------------


class Compression(Model):
    """A chamber compressed and expanded by a prescribed piston stroke (adiabatic)."""

    chamber = Chamber(s_ref=0.0, V0=1e-4, A=3.848e-3)
    drive = PrescribedMotion(a=0.02, f=2.0)
    wall = FixedTemperature(T=293.15)
    link = ThermalConductor(G=0.0)

    def equations(self):
        yield connect(self.chamber.flange, self.drive.flange)
        yield connect(self.chamber.wall, self.link.port_a)
        yield connect(self.link.port_b, self.wall.port)


@pytest.fixture(scope="module")
def compression() -> acausal.CompiledModel:
    return acausal.compile(Compression)


def test_chamber_statistics(compression):
    st = compression.statistics.for_component("chamber")
    assert st.states == 2
    assert sorted(st.state_names) == ["chamber.T", "chamber.p"]
    assert st.nonlinear_systems == []


def test_adiabatic_compression_follows_isentrope(compression):
    res = compression.simulate(1.0, solver="idas", rtol=1e-9, atol=1e-10, n_points=401)
    p, V, T = res["chamber.p"], res["chamber.V"], res["chamber.T"]
    assert V.max() / V.min() > 7.0  # a real compression: 1e-4 ± 7.7e-5 m³
    assert p.max() / p.min() > 15.0
    pv = p * V**KAPPA
    tv = T * V ** (KAPPA - 1.0)
    assert np.max(np.abs(pv / pv[0] - 1.0)) < 1e-6
    assert np.max(np.abs(tv / tv[0] - 1.0)) < 1e-6
    # the flange force is the pressure force (Listing 1: p = -flange.f/area)
    assert np.allclose(res["drive.flange.f"], p * 3.848e-3, rtol=1e-12)


def test_compression_with_wall_heat_is_not_isentropic(compression):
    """The same stroke with the wetted-wall conductance on leaves the isentrope."""
    res = compression.simulate(1.0, solver="idas", rtol=1e-9, atol=1e-10, n_points=401,
                               params={"link.G": 1e3})
    pv = res["chamber.p"] * res["chamber.V"] ** KAPPA
    assert np.max(np.abs(pv / pv[0] - 1.0)) > 1e-2


def test_chamber_orientation_is_checked():
    with pytest.raises(ParameterError, match="orientation"):
        acausal.compile(Compression, {"chamber.orientation": 0})


class ChamberPair(Model):
    """Closed lower and upper chamber with the piston between them and a thermal network."""

    lower = Chamber(orientation=1, s_ref=-0.0242, A=3.848e-3, p=3e5, T=300.0)
    upper = Chamber(orientation=-1, s_ref=0.0253, A=3.534e-3, p=1.5e5, T=320.0)
    piston = Piston()
    piston_mass = ThermalMass(C=250.0, T=293.15)
    wall_mass = ThermalMass(C=1000.0, T=280.0)
    g_lower = ThermalConductor(G=0.5)
    g_upper = ThermalConductor(G=0.5)

    def equations(self):
        yield connect(self.lower.flange, self.piston.flange_l)
        yield connect(self.upper.flange, self.piston.flange_u)
        yield connect(self.piston.heat, self.piston_mass.port)
        yield connect(self.piston_mass.port, self.g_lower.port_a)
        yield connect(self.g_lower.port_b, self.lower.heat)
        yield connect(self.piston_mass.port, self.g_upper.port_a)
        yield connect(self.g_upper.port_b, self.upper.heat)
        yield connect(self.lower.wall, self.wall_mass.port)
        yield connect(self.upper.wall, self.wall_mass.port)


def test_chamber_pair_conserves_mass_and_energy():
    m = acausal.compile(ChamberPair)
    st = m.statistics
    # s, v, z, two per chamber, two thermal masses
    assert st.states == 9
    assert st.nonlinear_systems == []
    res = m.simulate(2.0, solver="idas", rtol=1e-9, atol=1e-11, n_points=801)
    s, v = res["piston.s"], res["piston.v"]
    assert s.max() > 0.01 and np.abs(v).max() > 0.5  # the piston really moves (and stops)
    assert s.max() < 0.0253  # ... without touching the end stops (no spring energy)
    mass = res["lower.m"] + res["upper.m"]
    energy = (CV * (res["lower.m"] * res["lower.T"] + res["upper.m"] * res["upper.T"])
              + 0.5 * 0.5 * v**2 + 250.0 * res["piston_mass.T"] + 1000.0 * res["wall_mass.T"]
              + 1e5 * 3.1416e-4 * s)  # work against the ambient pressure on the rod
    assert np.max(np.abs(mass / mass[0] - 1.0)) < 1e-7
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-8
    # friction heats the piston (the dissipated work leaves through its heat port) and heat
    # flows from the warmer gas into the cold wall
    friction_heat = np.trapezoid(-res["piston.heat.Q_flow"], res.time)
    assert friction_heat == pytest.approx(np.trapezoid(res["piston.F_fric"] * v, res.time))
    assert friction_heat > 0.1
    assert res["wall_mass.T"][-1] > 280.0 + 0.01


def test_missing_equation_names_the_class():
    class Broken(Chamber):
        def equations(self):
            for eq in super().equations():
                if "heat.T" not in str(eq):
                    yield eq

    class Box(Model):
        c = Broken()
        hold = FixedPosition()

        def equations(self):
            yield connect(self.c.flange, self.hold.flange)

    with pytest.raises(BalanceError, match="Broken"):
        acausal.compile(Box)


# ---------------------------------------------------------------------------------------------
# Piston and LuGre friction (Eq. 3, srpv-physics.md §2.3, §2.6)
# ---------------------------------------------------------------------------------------------


class PulledPiston(Model):
    """The piston pulled by a ramped force (no chambers)."""

    piston = Piston(A_rod=0.0)
    pull = PrescribedForce(F=30.0, t_ramp=1.0)
    env = FixedTemperature()

    def equations(self):
        yield connect(self.piston.flange_joint, self.pull.flange)
        yield connect(self.piston.heat, self.env.port)


class DrivenPiston(Model):
    """The piston moved along a prescribed trajectory: friction is an output."""

    piston = Piston(A_rod=0.0, s={"fixed": False}, v={"fixed": False})
    drive = PrescribedMotion()
    env = FixedTemperature()

    def equations(self):
        yield connect(self.piston.flange_joint, self.drive.flange)
        yield connect(self.piston.heat, self.env.port)


@pytest.fixture(scope="module")
def pulled() -> acausal.CompiledModel:
    return acausal.compile(PulledPiston)


@pytest.fixture(scope="module")
def driven() -> acausal.CompiledModel:
    return acausal.compile(DrivenPiston)


def test_piston_statistics(pulled, driven):
    st = pulled.statistics.for_component("piston")
    assert st.states == 3
    assert sorted(st.state_names) == ["piston.s", "piston.v", "piston.z"]
    # with the motion prescribed only the bristle state is left
    assert driven.statistics.state_names == ["piston.z"]


@pytest.mark.parametrize("force", [0.5 * FS, 0.9 * FS])
def test_lugre_sticks_below_breakaway(pulled, force):
    res = pulled.simulate(2.0, solver="cvodes", rtol=1e-8, atol=1e-12, n_points=201,
                          params={"pull.F": force})
    s, v = res["piston.s"], res["piston.v"]
    # pre-sliding only: tens of micrometres, then at rest, friction balancing the force
    assert np.abs(s).max() < 1e-4
    assert abs(v[-1]) < 1e-6
    assert res["piston.F_fric"][-1] == pytest.approx(force, rel=1e-5)
    assert res["piston.z"][-1] == pytest.approx(force / 2.5e6, rel=1e-5)


def test_lugre_slides_above_breakaway(pulled):
    res = pulled.simulate(2.0, solver="cvodes", rtol=1e-8, atol=1e-12, n_points=201,
                          params={"pull.F": 1.1 * FS})
    s, v = res["piston.s"], res["piston.v"]
    assert s[-1] > 0.0253  # slid over the whole stroke into the upper end stop
    assert v.max() > 0.1  # sliding at (F - Fc)/Fv ≈ 0.15 m/s
    assert abs(v[-1]) < 1e-6  # and held there by the stop (and friction)
    assert res["piston.F_es"][-1] < -1.1 * FS + FS


@pytest.mark.parametrize("velocity", [1e-4, 5e-4, 1e-3, 2e-3, 4e-3, 1e-2, 5e-2])
def test_lugre_steady_sliding_follows_stribeck(driven, velocity):
    stop = 0.5 if velocity >= 1e-3 else 4.0
    res = driven.simulate(stop, solver="cvodes", rtol=1e-9, atol=1e-13, n_points=11,
                          params={"drive.v0": velocity})
    expected = FC + (FS - FC) * math.exp(-(velocity / VS) ** 2) + FV * velocity
    assert res["piston.F_fric"][-1] == pytest.approx(expected, rel=1e-6)
    assert laws.stribeck(velocity, FS, FC, VS, FV) == pytest.approx(expected, rel=1e-12)
    # friction power goes to the thermal port
    assert res["env.port.Q_flow"][-1] == pytest.approx(expected * velocity, rel=1e-6)


def _loop(driven, f: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v0, va = 0.002, 0.0018
    n = 400
    res = driven.simulate(3.0 / f, solver="cvodes", rtol=1e-9, atol=1e-13, n_points=3 * n + 1,
                          params={"drive.v0": v0, "drive.a": va / (2 * np.pi * f),
                                  "drive.f": f})
    sl = slice(2 * n, 3 * n + 1)  # the third period (periodic by then)
    return res.time[sl], res["piston.v"][sl], res["piston.F_fric"][sl]


def test_lugre_hysteresis_loop(driven):
    """Friction vs a velocity oscillating around vs: a loop around the Stribeck curve
    (Canudas de Wit et al. 1995, Fig. 3; the paper's Fig. 5) that opens with frequency."""
    _, v_slow, f_slow = _loop(driven, 0.2)
    t, v, force = _loop(driven, 10.0)
    stribeck = laws.stribeck(v_slow, FS, FC, VS, FV)
    assert np.max(np.abs(f_slow - stribeck)) < 0.5  # quasi-static: on the curve
    area_slow = abs(np.trapezoid(f_slow, v_slow))
    area = abs(np.trapezoid(force, v))
    assert area > 10.0 * area_slow
    # friction lags: higher while the velocity rises than while it falls, at the same v
    rising = np.gradient(v, t) > 0
    mid = np.abs(v - 0.002) < 2e-4
    assert force[rising & mid].mean() - force[~rising & mid].mean() > 5.0
    assert np.max(np.abs(force - laws.stribeck(v, FS, FC, VS, FV))) > 5.0


# ---------------------------------------------------------------------------------------------
# Valve (Eqs. 1 and 2, srpv-physics.md §1.3, §2.2)
# ---------------------------------------------------------------------------------------------


class ValveBench(Model):
    """The valve between two reservoirs at a prescribed angle: no states at all."""

    a = GasReservoir(p0=3e5, T0=293.15)
    b = GasReservoir(p0=1e5, T0=293.15)
    valve = Valve()
    angle = PrescribedAngle(phi=math.radians(30.0))

    def equations(self):
        yield connect(self.a.port, self.valve.port_a)
        yield connect(self.valve.port_b, self.b.port)
        yield connect(self.angle.flange, self.valve.flange)


@pytest.fixture(scope="module")
def bench():
    m = acausal.compile(ValveBench)
    names = ["valve.m_flow", "valve.T_aero", "angle.flange.tau", "a.port.m_flow",
             "b.port.m_flow", "a.port.E_flow", "a.port.I_flow"]
    fn = outputs_function(m, names)
    pr = m.problem

    def evaluate(**params: float) -> dict[str, float]:
        out = fn(0.0, pr.x_start, pr.z_start, pr.parameter_vector(params))
        return dict(zip(names, np.asarray(out).ravel()))

    return m, evaluate


def _psi_flow(f: float, p_hi: float, T_hi: float) -> float:
    area = math.pi * 0.1**2 / 4.0
    return f * area * laws.psi_choked(KAPPA) * math.sqrt(2.0 * p_hi / (R * T_hi) * p_hi)


def test_valve_has_no_states(bench):
    m, _ = bench
    st = m.statistics.for_component("valve")
    assert st.states == 0
    assert m.statistics.states == 0
    assert st.nonlinear_systems == [] and st.linear_systems == []


def test_valve_choked_flow_is_independent_of_downstream_pressure(bench):
    _, ev = bench
    flows = [ev(**{"b.p0": r * 3e5})["valve.m_flow"] for r in (0.05, 0.2, 0.4, 0.5, 0.528)]
    expected = _psi_flow(FLOW_CHARACTERISTIC(30.0), 3e5, 293.15)
    assert np.allclose(flows, expected, rtol=1e-12)
    # unchoked flow does depend on it, and decreases towards equal pressures
    sub = [ev(**{"b.p0": r * 3e5})["valve.m_flow"] for r in (0.6, 0.8, 0.95)]
    assert expected > sub[0] > sub[1] > sub[2] > 0.0


def test_valve_flow_is_continuous_at_the_critical_ratio(bench):
    _, ev = bench
    r_crit = laws.critical_pressure_ratio(KAPPA)
    below = ev(**{"b.p0": (r_crit - 1e-7) * 3e5})["valve.m_flow"]
    above = ev(**{"b.p0": (r_crit + 1e-7) * 3e5})["valve.m_flow"]
    assert abs(above - below) / below < 1e-9
    # and C¹: the slope vanishes on both sides (the printed Eq. 1 would jump by a factor 4)
    step = 1e-4
    slope = (ev(**{"b.p0": (r_crit + step) * 3e5})["valve.m_flow"] - above) / step
    assert abs(slope) / below < 1e-3


def test_valve_flow_zero_and_symmetric(bench):
    _, ev = bench
    assert ev(**{"b.p0": 3e5})["valve.m_flow"] == 0.0
    for p_b, T_b in ((1e5, 280.0), (2.5e5, 350.0), (3e5 - 100.0, 300.0)):
        fwd = ev(**{"b.p0": p_b, "b.T0": T_b, "a.T0": 293.15})
        rev = ev(**{"a.p0": p_b, "a.T0": T_b, "b.p0": 3e5, "b.T0": 293.15})
        assert rev["valve.m_flow"] == pytest.approx(-fwd["valve.m_flow"], rel=1e-12)
        assert rev["valve.T_aero"] == pytest.approx(fwd["valve.T_aero"], rel=1e-12)
    # reverse flow at a choked ratio uses the density of the high-pressure side (b)
    rev = ev(**{"a.p0": 1e5, "b.p0": 3e5, "b.T0": 350.0})
    assert rev["valve.m_flow"] == pytest.approx(-_psi_flow(FLOW_CHARACTERISTIC(30.0), 3e5,
                                                           350.0), rel=1e-12)
    # the mass flux through both faces is the same, and the energy flux is isenthalpic
    out = ev()
    assert out["a.port.m_flow"] == pytest.approx(-out["valve.m_flow"], rel=1e-14)
    assert out["b.port.m_flow"] == pytest.approx(out["valve.m_flow"], rel=1e-14)
    assert out["a.port.E_flow"] == pytest.approx(-out["valve.m_flow"] * Air.cp * 293.15)


def test_valve_characteristic_and_closing_torque(bench):
    _, ev = bench
    angles = [0.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0, 75.0, 90.0]
    flows = [ev(**{"angle.phi": math.radians(a), "b.p0": 2.8e5})["valve.m_flow"]
             for a in angles]
    assert np.all(np.diff(flows) > 0)  # opening the disc increases the flow
    # S shape: slow start, steep middle, flattening near fully open
    f = FLOW_CHARACTERISTIC(np.linspace(0.0, 90.0, 91))
    slope = np.diff(f)
    assert slope[:10].mean() < slope[45:65].mean() > slope[82:].mean()
    for p_b in (1e5, 5e5):
        out = ev(**{"b.p0": p_b})
        expected = TORQUE_COEFFICIENT(30.0) * abs(3e5 - p_b) * 0.1**3
        assert out["valve.T_aero"] == pytest.approx(expected, rel=1e-12)
        # the mechanism is driven towards closing for both flow directions
        assert out["angle.flange.tau"] == pytest.approx(-expected, rel=1e-12)
        # the force at the piston used by the set-pressure design: the same torque through
        # the linkage ratio dφ/ds
        assert piston_aero_force(30.0, 3e5 - p_b, 0.1, 28.0) == pytest.approx(
            out["valve.T_aero"] * 28.0, rel=1e-12)
    shaped = ev(**{"valve.aero_shape": 0.2, "angle.phi": math.radians(15.0)})
    plain = ev(**{"angle.phi": math.radians(15.0)})
    assert shaped["valve.T_aero"] == pytest.approx(plain["valve.T_aero"] * 1.2, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Sensing line and pressure reducers (srpv-physics.md §2.5, §2.8)
# ---------------------------------------------------------------------------------------------


class SensedChamber(Model):
    """A rigid chamber filled from a reservoir through the sensing line."""

    source = FluidReservoir(p0=2e5 + 200.0)
    line = SensingLine()
    chamber = Chamber(V0=1.5e-4, s_ref=0.0, p=2e5)
    hold = FixedPosition(s0=0.0)

    def equations(self):
        yield connect(self.source.port, self.line.port_a)
        yield connect(self.line.port_b, self.chamber.ports[0])
        yield connect(self.hold.flange, self.chamber.flange)


def test_sensing_line_sets_the_chamber_time_constant():
    m = acausal.compile(SensedChamber)
    assert m.statistics.for_component("line").states == 0
    res = m.simulate(1.0, solver="cvodes", rtol=1e-10, atol=1e-10, n_points=2001)
    dp = 2e5 + 200.0 - res["chamber.p"]
    r_lam, _ = laws.sensing_line_resistances(2e5 / (R * 293.15), Air.mu, 1.2e-3, 1.0, 1.5)
    tau = r_lam * 1.5e-4 / (KAPPA * R * 293.15)  # adiabatic filling of a rigid volume
    assert 0.15 < tau < 0.25
    tau_sim = np.interp(np.exp(-1.0), dp[::-1] / 200.0, res.time[::-1])
    assert tau_sim == pytest.approx(tau, rel=0.02)
    # the flow is the law of the line at every instant
    rho = res["line.rho"]
    assert np.allclose(res["line.m_flow"], laws.sensing_line_flow(
        res["source.port.p"] - res["chamber.p"], rho, Air.mu, 1.2e-3, 1.0, 1.5), rtol=1e-9,
        atol=1e-15)


class ReducedChamber(Model):
    """The upper chamber (held) kept in its band by the reducer pair."""

    supply = FluidReservoir(p0=3e5)
    reducers = PressureReducers(p_set=2.194e5)
    chamber = Chamber(V0=2.5e-4, s_ref=0.0, orientation=-1, n_ports=2, p=1.8e5)
    hold = FixedPosition(s0=0.0)
    ambient = Ambient()

    def equations(self):
        yield connect(self.supply.port, self.reducers.supply)
        yield connect(self.reducers.chamber_supply, self.chamber.ports[0])
        yield connect(self.reducers.chamber_vent, self.chamber.ports[1])
        yield connect(self.reducers.vent, self.ambient.port)
        yield connect(self.hold.flange, self.chamber.flange)


@pytest.mark.parametrize("p0", [1.8e5, 2.6e5])
def test_reducers_bring_the_chamber_into_the_band(p0):
    m = acausal.compile(ReducedChamber, {"chamber.p": p0, "reducers.pilot.p_pilot": p0})
    st = m.statistics.for_component("reducers")
    assert st.states == 1 and st.state_names == ["reducers.pilot.p_pilot"]
    assert m.statistics.nonlinear_systems == []
    res = m.simulate(2.0, solver="cvodes", rtol=1e-8, atol=1e-9, n_points=201)
    p = res["chamber.p"]
    p_set, delta = 2.194e5, 3000.0
    assert p_set - delta - 500.0 < p[-1] < p_set + delta + 500.0
    assert abs(p[-1] - p[-50]) < 50.0  # at rest: both orifices (nearly) closed
    assert res["reducers.supply_valve.opening"][-1] < 1e-3
    assert res["reducers.vent_valve.opening"][-1] < 1e-3
    if p0 < p_set:
        assert res["reducers.supply_valve.opening"][0] == 1.0
        assert res["chamber.ports[0].m_flow"][1] > 0.0  # filled from the supply
    else:
        assert res["reducers.vent_valve.opening"][0] == 1.0
        assert res["chamber.ports[1].m_flow"][1] < 0.0  # vented to the ambient
    # the pilot lags the chamber pressure by tau = 20 ms
    k = np.searchsorted(res.time, 0.01)
    assert abs(res["reducers.pilot.p_pilot"][k] - p0) < abs(p[k] - p0)


def test_mass_flow_source_fills_a_chamber():
    class Filled(Model):
        source = MassFlowSource(m_flow=1e-4, T=293.15)
        chamber = Chamber(V0=1.5e-4, s_ref=0.0, p=2e5, T=293.15)
        hold = FixedPosition(s0=0.0)

        def equations(self):
            yield connect(self.source.port, self.chamber.ports[0])
            yield connect(self.hold.flange, self.chamber.flange)

    res = acausal.compile(Filled).simulate(0.5, solver="cvodes", rtol=1e-9, atol=1e-12,
                                           n_points=11)
    assert res["chamber.m"][-1] - res["chamber.m"][0] == pytest.approx(0.5e-4, rel=1e-6)


def test_mass_flow_source_from_a_signal_input():
    class Rate(Model):
        y = RealOutput()

        def equations(self):
            yield self.y.u == 2e-4 * time

    class Driven(Model):
        rate = Rate()
        source = MassFlowSource(use_input=True)
        chamber = Chamber(V0=1.5e-4, s_ref=0.0)
        hold = FixedPosition(s0=0.0)

        def equations(self):
            yield connect(self.rate.y, self.source.m_flow_in)
            yield connect(self.source.port, self.chamber.ports[0])
            yield connect(self.hold.flange, self.chamber.flange)

    res = acausal.compile(Driven).simulate(1.0, solver="cvodes", rtol=1e-9, atol=1e-12,
                                           n_points=11)
    assert res["chamber.m"][-1] - res["chamber.m"][0] == pytest.approx(1e-4, rel=1e-6)


# ---------------------------------------------------------------------------------------------
# The pneumatic parts of an actuator together (srpv-physics.md §2.8)
# ---------------------------------------------------------------------------------------------


class PneumaticParts(Model):
    """Everything of the pneumatic actuator of Fig. 4 except the mechanism (joint flange free).

    Chambers, piston, thermal network (Fig. 6), reducers and sensing line between an upstream
    and a downstream reservoir.
    """

    lower = Chamber(orientation=1, s_ref=-0.0242, A=3.848e-3, p=2e5)
    upper = Chamber(orientation=-1, s_ref=0.0253, A=3.534e-3, p=2.194e5, n_ports=2)
    piston = Piston()
    piston_mass = ThermalMass(C=250.0)
    wall_mass = ThermalMass(C=1000.0)
    g_lower = ThermalConductor(G=30.0 * 3.848e-3)
    g_upper = ThermalConductor(G=30.0 * 3.534e-3)
    g_env = ThermalConductor(G=1.0)
    environment = FixedTemperature()
    reducers = PressureReducers()
    sensing = SensingLine()
    ambient = Ambient()
    upstream = FluidReservoir(p0=3e5)
    downstream = FluidReservoir(p0=2.3e5)

    def equations(self):
        yield connect(self.lower.flange, self.piston.flange_l)
        yield connect(self.upper.flange, self.piston.flange_u)
        yield connect(self.piston.heat, self.piston_mass.port)
        yield connect(self.piston_mass.port, self.g_lower.port_a)
        yield connect(self.g_lower.port_b, self.lower.heat)
        yield connect(self.piston_mass.port, self.g_upper.port_a)
        yield connect(self.g_upper.port_b, self.upper.heat)
        yield connect(self.lower.wall, self.wall_mass.port)
        yield connect(self.upper.wall, self.wall_mass.port)
        yield connect(self.wall_mass.port, self.g_env.port_a)
        yield connect(self.g_env.port_b, self.environment.port)
        yield connect(self.upstream.port, self.reducers.supply)
        yield connect(self.reducers.chamber_supply, self.upper.ports[0])
        yield connect(self.reducers.chamber_vent, self.upper.ports[1])
        yield connect(self.reducers.vent, self.ambient.port)
        yield connect(self.downstream.port, self.sensing.port_a)
        yield connect(self.sensing.port_b, self.lower.ports[0])


def test_pneumatic_parts_of_an_actuator_have_ten_states():
    m = acausal.compile(PneumaticParts, {"reducers.pilot.p_pilot": 2.194e5})
    st = m.statistics
    assert sorted(st.state_names) == sorted([
        "piston.s", "piston.v", "piston.z", "lower.p", "lower.T", "upper.p", "upper.T",
        "piston_mass.T", "wall_mass.T", "reducers.pilot.p_pilot"])
    assert st.nonlinear_systems == []  # the size-3 system is the mechanism's alone
    assert st.linear_systems == [2, 2]  # der(p), der(T) of each chamber
    res = m.simulate(3.0, solver="cvodes", rtol=1e-7, atol=1e-9, n_points=31)
    # the higher downstream pressure reaches the lower chamber through the sensing line and
    # lifts the piston against the upper gas spring; at the top of the band the vent opens
    # and the piston creeps up (the integral action of srpv-physics.md §2.5, §4)
    assert 2.1e5 < res["lower.p"][-1] < 2.3e5
    assert res["upper.p"][-1] > 2.194e5 + 3000.0
    assert res["reducers.vent_valve.opening"][-1] > 0.01
    assert res["piston.s"][-1] > 0.01
    assert res["piston.F_fric"][-1] == pytest.approx(FC + FV * res["piston.v"][-1], rel=0.05)


# ---------------------------------------------------------------------------------------------
# Signals
# ---------------------------------------------------------------------------------------------


def test_reservoir_pressure_from_a_table():
    class Tabled(Model):
        a = GasReservoir(p_table=Table1D([0.0, 1.0, 2.0], [3e5, 2e5, 2e5], method="linear"))
        b = GasReservoir(p0=1e5, p_amp=2e4, f_start=1.0, f_end=1.0)
        valve = Valve()
        angle = PrescribedAngle(phi=math.radians(30.0))

        def equations(self):
            yield connect(self.a.port, self.valve.port_a)
            yield connect(self.valve.port_b, self.b.port)
            yield connect(self.angle.flange, self.valve.flange)

    m = acausal.compile(Tabled)
    fn = outputs_function(m, ["a.port.p", "b.port.p"])
    pr = m.problem
    for t, pa, pb in ((0.25, 2.75e5, 1e5 + 2e4), (1.75, 2e5, 1e5 - 2e4)):
        out = np.asarray(fn(t, pr.x_start, pr.z_start, pr.p_values)).ravel()
        assert out == pytest.approx([pa, pb], rel=1e-12)



def test_waveform_constant_harmonic_and_chirp():
    t = np.linspace(0.0, 10.0, 100001)
    assert np.all(waveform(t, 2.0, 2.0, 1.0, 20.0) == 0.0)  # not started yet
    harmonic = waveform(t, 2.0, 2.0, 1.0, 1.0)
    assert np.allclose(harmonic, np.where(t > 1.0, np.sin(2 * np.pi * 2.0 * (t - 1.0)), 0.0),
                       atol=1e-12)
    chirp = waveform(t, 1.0, 5.0, 8.0, 0.0)
    k = (5.0 - 1.0) / 8.0  # linear sweep rate [Hz/s]
    phase = np.where(t < 8.0, t + 0.5 * k * t**2, 8.0 + 0.5 * k * 64.0 + 5.0 * (t - 8.0))
    assert np.allclose(chirp, np.sin(2 * np.pi * phase), atol=1e-9)
    zeros = t[1:][np.diff(np.sign(chirp)) != 0]
    assert 2.0 * (zeros[-1] - zeros[-2]) == pytest.approx(0.2, rel=0.01)  # 5 Hz at the end
    assert np.max(np.abs(np.diff(chirp))) < 2 * np.pi * 5.0 * 1e-4 * 1.01  # phase continuous
