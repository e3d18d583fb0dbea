"""Generated CasADi functions against a direct evaluation of the flat equations (issue 6).

For each model: draw seeded random points (states near a consistent point, parameters
within 20 % of their defaults, a random time), solve the generated algebraic part
``alg(t, x, z, p) = 0`` for ``z`` with scipy (not with the solvers of acausal), evaluate the
generated ``outputs``, and read from them the value of every variable of the *flat* system
(before alias elimination, index reduction and tearing). Then every flat equation
``lhs == rhs`` must hold at those values, the outputs of the states must be the states, and
the outputs ``der(x)`` must be the generated right-hand sides. The comparison is numeric;
no expression is compared as a string.
"""

from __future__ import annotations

import zlib

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import root

import acausal as ac
from acausal import Model, Parameter, Variable, connect, der, inStream
from acausal.connectors import FluidPort
from acausal.library.blocks import FirstOrder, Gain
from acausal.library.demos import Pendulum
from acausal.library.electrical import Capacitor, Ground, Inductor, Resistor, SineVoltage
from acausal.library.thermal import (
    FixedHeatFlow,
    FixedTemperature,
    HeatCapacitor,
    ThermalConductor,
)
from acausal.library.translational import Damper, Fixed, Mass, RigidRod, Spring

N_POINTS = 12


class RLC(Model):
    src = SineVoltage(V=2.0, f=0.7, offset=0.3)
    r = Resistor(R=3.0)
    l = Inductor(L=0.5)
    c = Capacitor(C=0.2)
    g = Ground()

    def equations(self):
        connect(self.src.p, self.r.p)
        connect(self.r.n, self.l.p)
        connect(self.l.n, self.c.p)
        connect(self.c.n, self.g.p)
        connect(self.src.n, self.g.p)


class ThermalNetwork(Model):
    a = HeatCapacitor(C=2.0, T={"start": 350.0})
    b = HeatCapacitor(C=1.0, T={"start": 300.0})
    c = HeatCapacitor(C=3.0, T={"start": 320.0})
    gab = ThermalConductor(G=0.5)
    gbc = ThermalConductor(G=0.8)
    gca = ThermalConductor(G=0.3)
    gamb = ThermalConductor(G=0.2)
    amb = FixedTemperature(T=290.0)
    heater = FixedHeatFlow(Q_flow=5.0)

    def equations(self):
        connect(self.a.port, self.gab.port_a)
        connect(self.gab.port_b, self.b.port)
        connect(self.b.port, self.gbc.port_a)
        connect(self.gbc.port_b, self.c.port)
        connect(self.c.port, self.gca.port_a)
        connect(self.gca.port_b, self.a.port)
        connect(self.c.port, self.gamb.port_a)
        connect(self.gamb.port_b, self.amb.port)
        connect(self.heater.port, self.a.port)


class TornLoop(Model):
    """A state driving a nonlinear algebraic loop that tears to one iteration variable."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    k = Parameter(0.5)
    s = Variable(start=0.4)
    x = Variable(start=0.5)
    y = Variable(start=1.2)
    w = Variable(start=0.2)

    def equations(self):
        yield der(self.s) == -self.s + self.x
        yield self.x == ac.exp(-self.y) + 0.1 * self.s
        yield self.y == self.w + 1 + ac.sin(self.omega * ac.time)
        yield self.w == self.k * self.x * self.x + self.s


class NonlinearBlock(Model):
    """Two equations that are solvable for nothing: a block that stays whole."""

    a = Variable(start=0.3)
    b = Variable(start=0.4)
    q = Variable(start=0.5)

    def equations(self):
        yield der(self.q) == -self.q + self.a * self.b
        yield ac.sin(self.a + self.b) == 0.3 * self.q + 0.2
        yield ac.cos(self.a - self.b) == 0.9 + 0.05 * self.q


class RigidMasses(Model):
    """Two masses joined by a rod, a spring and a damper to a wall: index reduction and
    dummy derivatives."""

    wall = Fixed(s0=0.0)
    k = Spring(c=4.0, s_rel0=0.5)
    d = Damper(d=0.3)
    m1 = Mass(m=1.0, s={"start": 0.6})
    rod = RigidRod(L=0.4)
    m2 = Mass(m=2.0)

    def equations(self):
        connect(self.wall.flange, self.k.flange_a)
        connect(self.wall.flange, self.d.flange_a)
        connect(self.k.flange_b, self.m1.flange_a)
        connect(self.d.flange_b, self.m1.flange_a)
        connect(self.m1.flange_b, self.rod.flange_a)
        connect(self.rod.flange_b, self.m2.flange_a)


class Volume(Model):
    V = Parameter(1.0)
    port_a = FluidPort()
    port_b = FluidPort()
    p = Variable(start=2.0)
    h = Variable(start=3e5)

    def equations(self):
        yield self.port_a.p == self.p
        yield self.port_b.p == self.p
        yield self.V * der(self.p) == self.port_a.m_flow + self.port_b.m_flow
        yield self.port_a.h_outflow == self.h
        yield self.port_b.h_outflow == self.h
        yield self.V * der(self.h) == (self.port_a.m_flow * (inStream(self.port_a.h_outflow)
                                                             - self.h))


class Source(Model):
    m_flow = Parameter(0.5)
    h = Parameter(4e5)
    port = FluidPort()

    def equations(self):
        yield self.port.m_flow == -self.m_flow
        yield self.port.h_outflow == self.h


class Outlet(Model):
    """Linear flow resistance to a pressure boundary."""

    k = Parameter(0.4)
    p0 = Parameter(1.0)
    port = FluidPort()

    def equations(self):
        yield self.port.m_flow == self.k * (self.port.p - self.p0)
        yield self.port.h_outflow == 1e5


class FluidLine(Model):
    src = Source()
    vol = Volume()
    out = Outlet()

    def equations(self):
        connect(self.src.port, self.vol.port_a)
        connect(self.vol.port_b, self.out.port)


class SignalChain(Model):
    """Signal blocks: an input-free chain with a first-order lag."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    lag = FirstOrder(k=2.0, T=0.5)
    gain = Gain(k=-0.5)
    u = Variable()

    def equations(self):
        yield self.u == ac.sin(self.omega * ac.time) + self.gain.y.u
        connect(self.lag.y, self.gain.u)
        yield self.lag.u.u == self.u


MODELS = [RLC, Pendulum, ThermalNetwork, TornLoop, NonlinearBlock, RigidMasses, FluidLine,
          SignalChain]


def _functions(P):
    args = [P.t, P.x, P.z, P.p]
    alg = ca.Function("g_alg", args, [P.alg])
    jac = ca.Function("g_alg_z", args, [ca.jacobian(P.alg, P.z)])
    ode = ca.Function("g_ode", args, [P.ode])
    names = list(P.outputs)
    out = ca.Function("g_out", args, [ca.vertcat(*P.outputs.values())])
    return alg, jac, ode, out, names


def _solve_alg(alg, jac, t, x, p, z0):
    """z with alg(t, x, z, p) = 0 by scipy's hybrid Powell method, None if not found."""
    def res(z):
        return np.asarray(alg(t, x, z, p)).ravel()

    sol = root(res, z0, jac=lambda z: np.asarray(jac(t, x, z, p)), method="hybr",
               options={"xtol": 1e-13})
    ok = np.all(np.abs(res(sol.x)) < 1e-10 * (1 + np.abs(sol.x).max()))
    return sol.x if ok else None


def _flat_function(flat):
    syms = ca.vertcat(*[v.symbol for v in flat.variables])
    pars = ca.vertcat(*[p.symbol for p in flat.parameters] + [i.symbol for i in flat.inputs])
    lhs = ca.vertcat(*[e.lhs for e in flat.equations])
    rhs = ca.vertcat(*[e.rhs for e in flat.equations])
    return ca.Function("flat", [syms, pars, flat.time], [lhs, rhs])


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.__name__)
def test_generated_functions_satisfy_the_flat_equations(model):
    m = ac.compile(model)
    P, flat = m.problem, m.flat
    alg, jac, ode, out, names = _functions(P)
    F = _flat_function(flat)
    pos = {n: k for k, n in enumerate(names)}
    missing = [v.name for v in flat.variables if v.name not in pos]
    assert not missing, f"flat variables without an output: {missing}"
    p_index = {n: k for k, n in enumerate(P.p_names)}
    par_names = [p.name for p in flat.parameters] + [i.name for i in flat.inputs]
    # (dynamic state selection adds its switching conditions as discrete entries)
    assert sorted(par_names) == sorted(n for n in P.p_names
                                       if not n.startswith("state_set.switch["))

    x0, z0 = m.initialize()
    rng = np.random.default_rng(zlib.crc32(model.__name__.encode()))
    checked = 0
    for _ in range(N_POINTS):
        x = x0 * (1 + 0.05 * rng.uniform(-1, 1, size=x0.size)) + 0.01 * rng.normal(
            size=x0.size)
        p = P.p_values * (1 + 0.2 * rng.uniform(-1, 1, size=P.p_values.size))
        t = float(rng.uniform(0.0, 2.0))
        z = _solve_alg(alg, jac, t, x, p, z0) if P.n_z else np.zeros(0)
        if z is None:
            continue
        r_alg = np.asarray(alg(t, x, z, p)).ravel()
        assert np.all(np.abs(r_alg) < 1e-9 * (1 + np.abs(z).max(initial=0))), r_alg
        values = np.asarray(out(t, x, z, p)).ravel()
        assert np.all(np.isfinite(values))
        # states and their derivatives
        xd = np.asarray(ode(t, x, z, p)).ravel()
        for i, n in enumerate(P.x_names):
            assert values[pos[n]] == pytest.approx(x[i], rel=1e-12, abs=1e-12)
            assert values[pos[f"der({n})"]] == pytest.approx(xd[i], rel=1e-10, abs=1e-10)
        for j, n in enumerate(P.z_names):
            assert values[pos[n]] == pytest.approx(z[j], rel=1e-12, abs=1e-12)
        # every flat equation, with every flat variable read from the outputs
        v_flat = np.array([values[pos[v.name]] for v in flat.variables])
        p_flat = np.array([p[p_index[n]] for n in par_names])
        lhs, rhs = (np.asarray(a).ravel() for a in F(v_flat, p_flat, t))
        err = np.abs(lhs - rhs)
        tol = 1e-8 * (1 + np.abs(lhs) + np.abs(rhs))
        bad = [f"{flat.equations[i].describe()}: {lhs[i]:.12g} vs {rhs[i]:.12g}"
               for i in np.flatnonzero(err > tol)]
        assert not bad, "flat equations violated by the generated code:\n" + "\n".join(bad)
        checked += 1
    assert checked >= N_POINTS // 2, f"only {checked} points had a solution of alg = 0"


def test_the_check_detects_a_wrong_output():
    # the comparison is not vacuous: corrupting one output breaks a flat equation
    m = ac.compile(RLC)
    P, flat = m.problem, m.flat
    alg, jac, ode, out, names = _functions(P)
    F = _flat_function(flat)
    pos = {n: k for k, n in enumerate(names)}
    x0, z0 = m.initialize()
    values = np.asarray(out(0.3, x0, z0, P.p_values)).ravel()
    values[pos["r.v"]] += 1e-3
    v_flat = np.array([values[pos[v.name]] for v in flat.variables])
    p_flat = np.array([P.p_values[P.p_names.index(p.name)] for p in flat.parameters])
    lhs, rhs = (np.asarray(a).ravel() for a in F(v_flat, p_flat, 0.3))
    assert np.max(np.abs(lhs - rhs)) > 1e-4


def test_torn_and_reduced_models_really_are_torn_and_reduced():
    # the models above exercise what they claim to
    assert ac.compile(TornLoop).statistics.nonlinear_systems_torn == [1]
    assert ac.compile(NonlinearBlock).statistics.nonlinear_systems == [2]
    st = ac.compile(Pendulum).statistics
    assert st.index == 3 and st.states == 2
    st = ac.compile(RigidMasses).statistics
    assert st.states == 2 and st.dummy_derivatives
