"""Language core and flattening: equations, connection sets, streams, inheritance, errors."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal import Flow, Model, Parameter, Potential, Variable, connect, der, inStream
from acausal.connectors import FluidPort, Frame, HeatPort, Pin, TranslationalFlange
from acausal.errors import (
    BalanceError,
    ConnectError,
    ModelDefinitionError,
    ParameterError,
    PartialModelError,
    UnknownNameError,
)
from acausal.library.demos import RC
from acausal.library.electrical import Ground, Resistor
from acausal.library.thermal import FixedTemperature, HeatCapacitor, ThermalConductor
from acausal.library.translational import Fixed, Mass, Spring

RNG = np.random.default_rng(1234)


def residual_fn(flat: ac.FlatSystem, kinds: tuple[str, ...] | None = None):
    eqs = [e for e in flat.equations if kinds is None or e.kind in kinds]
    syms = ca.vertcat(*[v.symbol for v in flat.variables])
    pars = ca.vertcat(*[p.symbol for p in flat.parameters])
    R = ca.vertcat(*[e.residual for e in eqs])
    return ca.Function("r", [syms, pars, flat.time], [R]), eqs


def values(flat, **fixed):
    x = RNG.normal(size=len(flat.variables))
    for i, v in enumerate(flat.variables):
        if v.name in fixed:
            x[i] = fixed[v.name]
    return x


def test_rc_flattening_counts_and_names():
    flat = ac.flatten(RC)
    names = [v.name for v in flat.variables]
    assert names[:6] == ["src.v", "src.i", "src.p.v", "src.p.i", "src.n.v", "src.n.i"]
    assert "der(c.v)" in names
    # 4 components: 4+4+4+1 own equations, 7 connection equations
    assert sum(e.kind == "equation" for e in flat.equations) == 13
    assert sum(e.kind == "connect" for e in flat.equations) == 7
    assert len(flat.equations) == len(flat.variables) - 1  # one state
    assert {p.name: p.value for p in flat.parameters} == {"src.V": 2.0, "r.R": 10.0,
                                                           "c.C": 0.1}
    assert "RC" in str(flat) and "connect" in str(flat)


def test_connection_equations_numerically():
    flat = ac.flatten(RC)
    f, eqs = residual_fn(flat, ("connect",))
    x = values(flat)
    idx = {v.name: i for i, v in enumerate(flat.variables)}
    got = np.asarray(f(x, [2.0, 10.0, 0.1], 0.0)).ravel()
    X = {n: x[i] for n, i in idx.items()}
    expected = sorted([
        X["src.p.v"] - X["r.p.v"], X["src.p.i"] + X["r.p.i"],
        X["r.n.v"] - X["c.p.v"], X["r.n.i"] + X["c.p.i"],
        X["c.n.v"] - X["g.p.v"], X["c.n.v"] - X["src.n.v"],
        X["c.n.i"] + X["g.p.i"] + X["src.n.i"]])
    assert np.allclose(sorted(got), expected)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_connection_sets_of_n_ports(n):
    class Node(Model):
        rs = Resistor[n]
        g = Ground()

        def equations(self):
            for k in range(1, n):
                connect(self.rs[0].p, self.rs[k].p)
            for k in range(n):
                connect(self.rs[k].n, self.g.p)
            return []

    flat = ac.flatten(Node, check_balance=False)
    conn = [e for e in flat.equations if e.kind == "connect"]
    # node of p pins: n-1 potential + 1 flow; node of n pins + ground: n potential + 1 flow
    assert len(conn) == (n - 1 + 1) + (n + 1)
    # the residuals are linear: their coefficient rows must span exactly the Modelica
    # connection equations (equal potentials, zero flow sum) of both nodes
    f, eqs = residual_fn(flat, ("connect",))
    idx = {v.name: i for i, v in enumerate(flat.variables)}
    nx, pars = len(flat.variables), np.ones(len(flat.parameters))
    zero = np.asarray(f(np.zeros(nx), pars, 0.0)).ravel()
    assert np.allclose(zero, 0.0)
    got = np.column_stack([np.asarray(f(np.eye(nx)[i], pars, 0.0)).ravel()
                           for i in range(nx)])

    def unit(*terms):
        r = np.zeros(nx)
        for name, c in terms:
            r[idx[name]] += c
        return r

    expected = [unit(("rs[0].p.v", 1), (f"rs[{k}].p.v", -1)) for k in range(1, n)]
    expected.append(unit(*[(f"rs[{k}].p.i", 1) for k in range(n)]))
    expected += [unit(("g.p.v", 1), (f"rs[{k}].n.v", -1)) for k in range(n)]
    expected.append(unit(("g.p.i", 1), *[(f"rs[{k}].n.i", 1) for k in range(n)]))
    E = np.array(expected)
    rank = np.linalg.matrix_rank
    assert rank(got) == rank(E) == len(conn) == rank(np.vstack([got, E]))


def test_unconnected_flow_is_zero():
    class Open(Model):
        r = Resistor()
        g = Ground()

        def equations(self):
            connect(self.r.n, self.g.p)
            return []

    flat = ac.flatten(Open)
    zero = [e for e in flat.equations if e.kind == "flow_zero"]
    assert [str(e.lhs) for e in zero] == ["r.p.i"]
    assert "r.p" in flat.unconnected


class Src(Model):
    """Fluid boundary with fixed outflow enthalpy h."""

    h = Parameter(1.0)
    p0 = Parameter(1e5)
    port = FluidPort()

    def equations(self):
        yield self.port.h_outflow == self.h
        yield self.port.p == self.p0


def test_stream_mixing_three_ports_matches_specification():
    class Probe(Model):
        port = FluidPort()
        h_in = Variable()
        h = Parameter(0.0)

        def equations(self):
            yield self.h_in == inStream(self.port.h_outflow)
            yield self.port.h_outflow == self.h

    class Mix(Model):
        a = Probe()
        b = Probe()
        c = Probe()

        def equations(self):
            connect(self.a.port, self.b.port)
            connect(self.a.port, self.c.port)
            return []

    flat = ac.flatten(Mix, check_balance=False)
    inst = {e.label: e for e in flat.equations if e.kind == "instream"}
    assert set(inst) == {f"inStream({k}.port.h_outflow)" for k in "abc"}
    syms = [v.symbol for v in flat.variables]
    idx = {v.name: i for i, v in enumerate(flat.variables)}
    ea = inst["inStream(a.port.h_outflow)"]
    f = ca.Function("f", [ca.vertcat(*syms)], [ea.rhs])
    for _ in range(20):
        x = RNG.normal(size=len(syms))
        m = {k: x[idx[f"{k}.port.m_flow"]] for k in "abc"}
        h = {k: x[idx[f"{k}.port.h_outflow"]] for k in "abc"}
        wb, wc = max(-m["b"], 0), max(-m["c"], 0)
        if wb + wc < 1e-3:
            continue
        expected = (wb * h["b"] + wc * h["c"]) / (wb + wc)
        assert float(f(x)) == pytest.approx(expected, rel=1e-8, abs=1e-8)
    # zero flow everywhere: regularised rule gives the mean, not 0/0
    x = RNG.normal(size=len(syms))
    for k in "abc":
        x[idx[f"{k}.port.m_flow"]] = 0.0
    val = float(f(x))
    hb, hc = x[idx["b.port.h_outflow"]], x[idx["c.port.h_outflow"]]
    assert np.isfinite(val) and val == pytest.approx((hb + hc) / 2)


def test_stream_two_ports_is_simplified_and_outside_connector_gets_equation():
    class Pass(Model):
        """Composite: an outside port connected to an inside port."""

        port = FluidPort()
        inner = Src()

        def equations(self):
            connect(self.port, self.inner.port)
            return []

    flat = ac.flatten(Pass)
    stream = [e for e in flat.equations if e.kind == "stream"]
    assert len(stream) == 1
    assert str(stream[0].lhs) == "port.h_outflow" and str(stream[0].rhs) == \
        "inner.port.h_outflow"


def test_translational_and_thermal_circuits():
    class MS(Model):
        m = Mass(m=2.0)
        k = Spring(c=3.0)
        f = Fixed()

        def equations(self):
            connect(self.f.flange, self.k.flange_a)
            connect(self.k.flange_b, self.m.flange_a)
            return []

    flat = ac.flatten(MS)
    assert len(flat.equations) == len(flat.variables) - 2

    class Th(Model):
        c1 = HeatCapacitor(C=1.0)
        c2 = HeatCapacitor(C=2.0)
        g = ThermalConductor(G=0.5)
        amb = FixedTemperature(T=300.0)
        g2 = ThermalConductor(G=0.1)

        def equations(self):
            connect(self.c1.port, self.g.port_a)
            connect(self.g.port_b, self.c2.port)
            connect(self.c2.port, self.g2.port_a)
            connect(self.g2.port_b, self.amb.port)
            return []

    flat = ac.flatten(Th)
    conn = [e for e in flat.equations if e.kind == "connect"]
    assert len(conn) == 2 + 3 + 2  # 2-set, 3-set, 2-set
    assert len(flat.equations) == len(flat.variables) - 2


def test_inheritance_overrides_and_bindings():
    class Base(Model, partial=True):
        k = Parameter(1.0, min=0.0)
        x = Variable(start=1.0, fixed=True)

        def equations(self):
            yield der(self.x) == -self.k * self.x

    class Child(Base):
        y = Variable()

        def equations(self):
            yield from super().equations()
            yield self.y == 2 * self.x

    class Top(Model):
        a = Parameter(5.0)
        c = Child(k=lambda parent: parent.a * 2)
        d = Child(k=3.0)

    flat = ac.flatten(Top, {"d.k": 4.0, "a": 7.0})
    pars = {p.name: p.value for p in flat.parameters}
    assert pars == {"a": 7.0, "d.k": 4.0}  # c.k is bound to 2*a, not a parameter of its own
    eq = [e for e in flat.equations if e.component == "c"][0]
    assert "a" in str(eq.rhs)
    srcs = [e.source for e in flat.equations if e.component == "d"]
    assert srcs[0] != srcs[1] and all("test_language.py" in s for s in srcs)
    with pytest.raises(PartialModelError, match="Base"):
        ac.flatten(Base)
    # variable modifications: start and fixed
    flat = ac.flatten(Child(x={"start": 3.0}))
    assert flat.variable("x").start == 3.0 and flat.variable("x").fixed


def test_vector_variables_and_mechanics_operations():
    class Vec(Model):
        r = Variable(shape=3)
        v = Variable(shape=3)
        R = Variable(shape=(3, 3))
        w = Parameter(shape=3, default=[0.0, 0.0, 1.0])

        def equations(self):
            yield der(self.r) == self.v
            yield self.v == ac.cross(self.w, self.r)
            yield self.R == ca.SX.eye(3) + ac.skew(self.r) @ ac.transpose(ac.skew(self.r))

    flat = ac.flatten(Vec)
    names = [v.name for v in flat.variables]
    assert "r[2]" in names and "R[1,2]" in names and "der(r[0])" in names
    assert len(flat.equations) == 3 + 3 + 9
    assert [p.name for p in flat.parameters] == ["w[0]", "w[1]", "w[2]"]


def test_der_of_expression_uses_chain_rule():
    class Chain(Model):
        omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless
        V = Variable()
        rho = Variable()
        q = Variable()
        c = Parameter(2.0)

        def equations(self):
            yield der(self.V * self.rho * self.c) == self.q
            yield self.V == 1 + ac.time
            yield self.rho == 2 + ac.time ** 2
            yield self.q == ac.sin(self.omega * ac.time) + self.V * 0

    flat = ac.flatten(Chain)
    e = flat.equations[0]
    syms = {v.name: v.symbol for v in flat.variables}
    f = ca.Function("f", [syms["V"], syms["rho"], syms["der(V)"], syms["der(rho)"],
                          flat.parameters[0].symbol], [e.lhs])
    V, rho, dV, drho, c = 1.3, 0.7, 0.2, -0.4, 2.0
    assert float(f(V, rho, dV, drho, c)) == pytest.approx(c * (dV * rho + V * drho))


def test_frame_connector_and_signals():
    flat_names = [n for n, _ in Frame._declarations.items()]
    assert flat_names == ["r_0", "R", "f", "t"]

    class G(Model):
        u = ac.connectors.RealInput()
        y = ac.connectors.RealOutput()

        def equations(self):
            yield self.y.u == 2 * self.u.u

    flat = ac.flatten(G)
    assert [i.name for i in flat.inputs] == ["u.u"]


# --------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------


def test_unknown_attribute_names_component_and_suggests():
    class Bad(Model):
        x = Variable()

        def equations(self):
            yield self.xx == 1

    with pytest.raises(UnknownNameError) as ei:
        ac.flatten(Bad)
    assert "xx" in str(ei.value) and "'x'" in str(ei.value)


def test_connect_errors():
    class NotConn(Model):
        r = Resistor()
        g = Ground()

        def equations(self):
            connect(self.r, self.g.p)
            return []

    with pytest.raises(ConnectError, match="r is not a connector"):
        ac.flatten(NotConn)

    class Incompatible(Model):
        r = Resistor()
        h = HeatCapacitor()

        def equations(self):
            connect(self.r.p, self.h.port)
            return []

    with pytest.raises(ConnectError) as ei:
        ac.flatten(Incompatible)
    assert "r.p" in str(ei.value) and "h.port" in str(ei.value)
    assert "Pin" in str(ei.value) and "HeatPort" in str(ei.value)


def test_override_errors():
    with pytest.raises(UnknownNameError, match="r.RR"):
        ac.flatten(RC, {"r.RR": 1.0})
    with pytest.raises(UnknownNameError, match="rr"):
        ac.flatten(RC, {"rr.R": 1.0})
    with pytest.raises(ParameterError, match="r.R"):
        ac.flatten(RC, {"r.R": "ten"})
    with pytest.raises(ParameterError, match="below its minimum"):
        ac.flatten(RC, {"r.R": -1.0})
    with pytest.raises(ParameterError, match="expected a number"):
        ac.flatten(RC, {"c.C": True})


def test_duplicate_and_non_equation_items():
    class NotEq(Model):
        x = Variable()

        def equations(self):
            yield self.x + 1

    with pytest.raises(ModelDefinitionError, match="not an equation"):
        ac.flatten(NotEq)

    class Trivial(Model):
        x = Variable()

        def equations(self):
            yield self.x == self.x

    with pytest.raises(ModelDefinitionError, match="constant"):
        ac.flatten(Trivial)

    class DerParam(Model):
        p = Parameter(1.0)
        x = Variable()

        def equations(self):
            yield der(self.p) == self.x

    with pytest.raises(ModelDefinitionError, match="parameter"):
        ac.flatten(DerParam)


def test_unbalanced_component_names_class_and_counts():
    class TooMany(Model):
        p = Pin()
        n = Pin()
        v = Variable()

        def equations(self):
            yield self.v == self.p.v - self.n.v
            yield self.p.i + self.n.i == 0
            yield self.v == 1
            yield self.p.i == 2

    class Circuit(Model):
        bad = TooMany()
        g = Ground()

        def equations(self):
            connect(self.bad.n, self.g.p)
            connect(self.bad.p, self.g.p)
            return []

    with pytest.raises(BalanceError) as ei:
        ac.flatten(Circuit)
    err = ei.value
    assert err.cls == "TooMany" and err.component == "bad"
    assert (err.n_equations, err.n_unknowns) == (4, 3)
    assert "p.i == 2" in str(err) or "(bad.p.i==2)" in str(err) or "bad.p.i == 2" in str(err)


def test_partial_component_inside_model():
    class P(Model, partial=True):
        x = Variable()

    class Top(Model):
        p = P()

    with pytest.raises(PartialModelError, match="p"):
        ac.flatten(Top)


def test_connector_declarations_custom():
    class Hyd(ac.Connector):
        p = Potential(unit="Pa")
        q = Flow(unit="m3/s")

    assert [d.kind for d in Hyd._declarations.values()] == ["potential", "flow"]
    assert TranslationalFlange._declarations["f"].kind == "flow"
    assert HeatPort._declarations["T"].kind == "potential"


def test_outer_dotted_modification_wins_over_inner_dict():
    class Leaf(Model):
        k = Parameter(1.0)
        x = Variable(start=0.0, fixed=True)

        def equations(self):
            yield der(self.x) == self.k

    class Mid(Model):
        leaf = Leaf()

    class Top(Model):
        mid = Mid(leaf={"k": 2.0, "x": {"start": 1.0}})

    val = {p.name: p.value for p in ac.flatten(Top, {"mid.leaf.k": 5.0}).parameters}
    assert val["mid.leaf.k"] == 5.0
    assert {p.name: p.value for p in ac.flatten(Top).parameters}["mid.leaf.k"] == 2.0
    flat = ac.flatten(Top, {"mid.leaf.x.start": 3.0})
    assert flat.variable("mid.leaf.x").start == 3.0 and flat.variable("mid.leaf.x").fixed
