"""Structural compiler on known models: states, index, blocks, tearing, errors, determinism."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, connect, der
from acausal.compiler.frontend.alias import eliminate_aliases
from acausal.compiler.symbolic.solve import INVERTIBLE, invert
from acausal.errors import StructurallySingularError
from acausal.library.demos import RLC, Pendulum
from acausal.library.electrical import (
    Capacitor,
    Ground,
    Resistor,
    SineVoltage,
)
from acausal.library.translational import Damper, Fixed, Mass, Spring  # noqa: F401


class Pendulum2(Model):
    """Second-order form: m x'' = -F x, m y'' = -F y - m g, x² + y² = L²."""

    L = Parameter(1.0)
    g = Parameter(9.81)
    x = Variable(start=0.6)
    y = Variable(start=-0.8)
    F = Variable()

    def equations(self):
        yield der(der(self.x)) == -self.F * self.x
        yield der(der(self.y)) == -self.F * self.y - self.g
        yield self.x ** 2 + self.y ** 2 == self.L ** 2


def test_pendulum_index3_two_states():
    m = ac.compile(Pendulum)
    st = m.statistics
    assert st.states == 2
    assert st.index == 3
    cs = m.causal
    constraint = 4
    assert cs.pantelides.differentiated[constraint] == 2
    assert st.differentiated_equations == 4
    assert m.states == ["x", "vx"]  # structural choice (the same with y, vy fixed instead)
    assert len(m.problem.x_names) == 2


def test_pendulum_second_order_form_two_states():
    m = ac.compile(Pendulum2)
    assert m.statistics.states == 2
    assert m.statistics.index == 3
    assert m.causal.pantelides.differentiated[2] == 2


class PMass(Model):
    """Point mass with position and velocity: m v' = f."""

    m = Parameter(1.0)
    s = Variable(start=0.0)
    v = Variable(start=0.0)
    f = ac.Input()

    def equations(self):
        yield der(self.s) == self.v
        yield self.m * der(self.v) == self.f


class VMass(Model):
    """Mass described by its velocity only: m v' = f."""

    m = Parameter(1.0)
    v = Variable(start=0.0)
    f = ac.Input()

    def equations(self):
        yield self.m * der(self.v) == self.f


def test_rigidly_coupled_masses_position_constraint():
    class Rigid(Model):
        a = PMass(m=1.0)
        b = PMass(m=2.0)
        k = Parameter(10.0)

        def equations(self):
            yield self.b.s == self.a.s + 1.0          # position constraint
            yield self.a.f + self.b.f == -self.k * self.a.s

    m = ac.compile(Rigid)
    assert m.statistics.states == 2
    assert m.statistics.index == 3


def test_rigidly_coupled_masses_velocity_constraint():
    class Coupled(Model):
        a = VMass(m=1.0)
        b = VMass(m=2.0)
        d = Parameter(1.0)

        def equations(self):
            yield self.b.v == self.a.v                 # velocity constraint
            yield self.a.f + self.b.f == -self.d * self.a.v

    m = ac.compile(Coupled)
    assert m.statistics.states == 1
    # alias elimination already merges b.v with a.v (and their derivatives)
    assert m.statistics.alias >= 1


class CapAcrossSource(Model):
    src = SineVoltage(V=1.0, f=1.0)
    c1 = Capacitor(C=1.0)
    r = Resistor(R=1.0)
    c2 = Capacitor(C=2.0)
    g = Ground()

    def equations(self):
        connect(self.src.p, self.c1.p)
        connect(self.src.p, self.r.p)
        connect(self.r.n, self.c2.p)
        for pin in (self.src.n, self.c1.n, self.c2.n):
            connect(pin, self.g.p)
        return []


def test_capacitor_across_source_loses_a_state():
    m = ac.compile(CapAcrossSource)
    assert m.statistics.states == 1
    assert m.states == ["c2.v"]


class CapLoop(Model):
    c1 = Capacitor(C=1.0)
    c2 = Capacitor(C=2.0)
    c3 = Capacitor(C=3.0)
    r = Resistor(R=1.0)
    g = Ground()

    def equations(self):
        connect(self.c1.n, self.c2.p)
        connect(self.c2.n, self.c3.p)
        connect(self.c3.n, self.c1.p)  # loop of three capacitors
        connect(self.c1.p, self.r.p)
        connect(self.r.n, self.g.p)
        return []


def test_capacitor_loop_loses_one_state():
    m = ac.compile(CapLoop)
    assert m.statistics.states == 2
    assert m.statistics.dummy_derivatives


def test_rlc_and_chain_states_and_no_loops():
    st = ac.compile(RLC).statistics
    assert st.states == 2
    assert st.linear_systems == [] and st.nonlinear_systems == []

    n = 5

    class Chain(Model):
        ms = Mass[n]
        ks = Spring[n]
        ds = Damper[n]
        f = Fixed()

        def equations(self):
            connect(self.f.flange, self.ks[0].flange_a)
            connect(self.f.flange, self.ds[0].flange_a)
            for i in range(n):
                connect(self.ks[i].flange_b, self.ms[i].flange_a)
                connect(self.ds[i].flange_b, self.ms[i].flange_a)
                if i + 1 < n:
                    connect(self.ms[i].flange_b, self.ks[i + 1].flange_a)
                    connect(self.ms[i].flange_b, self.ds[i + 1].flange_a)
            return []

    st = ac.compile(Chain).statistics
    assert st.states == 2 * n
    assert st.linear_systems == [] and st.nonlinear_systems == []


class Loop3(Model):
    """x = exp(-y), y = z + 1, z = x/2: a nonlinear loop where every equation is solvable
    for the next variable: tears to one iteration variable."""

    x = Variable(start=0.5)
    y = Variable()
    z = Variable()

    def equations(self):
        yield self.x == ac.exp(-self.y) + 0 * ac.time
        yield self.y == self.z + 1
        yield self.z == self.x / 2


def test_nonlinear_loop_tears_to_one():
    st = ac.compile(Loop3).statistics
    assert st.nonlinear_systems == [3]
    assert st.nonlinear_systems_torn == [1]


def test_nothing_solvable_stays_whole():
    class Tri(Model):
        a = Variable(start=0.1)
        b = Variable(start=0.2)
        c = Variable(start=0.3)

        def equations(self):
            yield ac.sin(self.a + self.b) == 0.1 * ac.time + 0.2
            yield ac.cos(self.b + self.c) == 0.5
            yield ac.sin(self.c * self.a) == 0.1

    st = ac.compile(Tri).statistics
    assert st.nonlinear_systems == [3] and st.nonlinear_systems_torn == [3]


def test_solvability_rule_branches():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    assert invert(ca.exp(x) - y, x) is not None
    assert invert(ca.log(2 * x + 1) - y, x) is not None
    assert invert(x ** 3 - y, x) is not None
    assert invert(x ** 2 - y, x) is None       # even power: two branches
    assert invert(ca.sin(x) - y, x) is None    # several branches
    assert invert(x * ca.exp(x) - y, x) is None  # x twice
    sol = invert(ca.exp(2 * x) - y, x)
    f = ca.Function("f", [y], [sol])
    assert float(f(3.0)) == pytest.approx(np.log(3.0) / 2)
    assert INVERTIBLE == "invertible"


def test_conservative_rule_keeps_variable_coefficients_as_residuals():
    class VC(Model):
        a = Variable(start=2.0)
        b = Variable()

        def equations(self):
            yield self.a == 2 + ac.time
            yield self.a * self.b == 1

    st_p = ac.compile(VC).statistics
    st_c = ac.compile(VC, options=ac.CompileOptions(solvability="conservative")).statistics
    # permissive: b := 1/a is an assignment; conservative: a linear system of size 1
    assert st_p.linear_systems == [] and st_p.solvability.get("variable") == 1
    assert st_c.linear_systems == [1] and st_c.solvability.get("variable") is None


def _casadi_index(n_x, res_fn, n_z):
    xi = ca.SX.sym("x", n_x)
    dxi = ca.SX.sym("dx", n_x)
    z = ca.SX.sym("z", n_z)
    _, stats = ca.dae_reduce_index({"x_impl": xi, "dx_impl": dxi, "z": z,
                                    "alg": res_fn(xi, dxi, z)})
    return int(stats["index"])


def test_index_reduction_matches_casadi_dae_reduce_index():
    # index-3 pendulum in implicit form
    def pend(x, dx, z):
        return ca.vertcat(dx[0] - x[2], dx[1] - x[3], dx[2] + z * x[0],
                          dx[3] + z * x[1] + 9.81, x[0] ** 2 + x[1] ** 2 - 1)

    ours = ac.compile(Pendulum).statistics
    assert _casadi_index(4, pend, 1) == ours.index == 3
    # 4 differential variables minus the 2 differentiated constraints = 2 states
    assert ours.states == 4 - 2

    # index-2: x' = -x + z, y' = z, x + y = 1
    def i2(x, dx, z):
        return ca.vertcat(dx[0] + x[0] - z, dx[1] - z, x[0] + x[1] - 1)

    class I2(Model):
        x = Variable(start=0.5)
        y = Variable(start=0.5)
        z = Variable()

        def equations(self):
            yield der(self.x) == -self.x + self.z
            yield der(self.y) == self.z
            yield self.x + self.y == 1 + 0 * ac.time

    st = ac.compile(I2).statistics
    assert _casadi_index(2, i2, 1) == st.index == 2
    assert st.states == 2 - 1


def test_unbalanced_models_name_equations_and_variables():
    class TooMany(Model):
        x = Variable()
        y = Variable()

        def equations(self):
            yield self.x == 1 + ac.time
            yield self.y == self.x + 1
            yield self.y == 2 * self.x

    with pytest.raises(StructurallySingularError) as ei:
        ac.compile(TooMany)
    e = ei.value
    assert e.system == "model" and (e.n_equations, e.n_unknowns) == (3, 2)
    assert "1 equation(s) too many" in str(e)
    assert any("test_compiler.py" in loc.source for loc in e.extra_equations)
    assert len(e.extra_equations) >= 2

    class TooFew(Model):
        x = Variable()
        y = Variable()

        def equations(self):
            yield self.x + self.y == ac.time

    with pytest.raises(StructurallySingularError) as ei:
        ac.compile(TooFew)
    names = {v.name for v in ei.value.underdetermined_variables}
    assert names & {"x", "y"}
    assert "missing" in str(ei.value)

    class Unused(Model):
        x = Variable()
        w = Variable()

        def equations(self):
            yield self.x == ac.time

    with pytest.raises(StructurallySingularError) as ei:
        ac.compile(Unused)
    assert [v.name for v in ei.value.underdetermined_variables] == ["w"]

    class SameVar(Model):
        omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless
        x = Variable()
        y = Variable()

        def equations(self):
            yield self.x == ac.sin(self.omega * ac.time)
            yield 2 * self.x == ac.cos(self.omega * ac.time)
            yield self.y + self.x == 0 * ac.time + self.y * 0 + self.y * 1 + self.x * 1 + \
                self.y * 2

    with pytest.raises(StructurallySingularError) as ei:
        ac.compile(SameVar)
    extra = " ".join(loc.name for loc in ei.value.extra_equations)
    assert "sin(time)" in extra and "cos(time)" in extra


class Index2(Model):
    """x is prescribed, so der(x) = y needs the derivative of the constraint."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    x = Variable(start=0.0)
    y = Variable()

    def equations(self):
        yield der(self.x) == self.y
        yield self.x == ac.sin(self.omega * ac.time)


def test_state_selection_check_names_the_constraint():
    assert ac.compile(Index2).statistics.states == 0
    # without index reduction x is a state and the constraint has no unknown left
    with pytest.raises(StructurallySingularError) as ei:
        ac.compile(Index2, options=ac.CompileOptions(index_reduction=False))
    e = ei.value
    assert "with index reduction off" in str(e).splitlines()[0]
    assert [(loc.name, loc.source.split(":")[0]) for loc in e.extra_equations] == [
        ("self.x == ac.sin(self.omega * ac.time) | flat: x == sin(time)", "test_compiler.py")]
    assert {v.name for v in e.underdetermined_variables} == {"y", "der(x)"}
    assert (e.system, e.n_equations, e.n_unknowns) == ("model", 2, 2)


def test_determinism():
    a = ac.compile(CapLoop)
    b = ac.compile(CapLoop)
    assert a.statistics.as_dict() | {"timings": None} == b.statistics.as_dict() | \
        {"timings": None}
    assert a.states == b.states
    assert a.report() == b.report()


def test_per_component_statistics_and_report():
    m = ac.compile(RLC)
    st = m.statistics.for_component("c")
    assert st.states == 1 and st.state_names == ["c.v"]
    assert m.statistics.for_component("r").states == 0
    assert m.statistics.for_component("", exclude=["c"]).states == 1  # l.i only
    with pytest.raises(ac.errors.UnknownNameError):
        m.statistics.for_component("nope")
    text = m.report()
    assert "States: " in text and "c.v" in text and ":=" in text
    s = str(m.statistics)
    assert "Continuous time states: 2" in s and "Sizes of nonlinear systems" in s


def test_alias_elimination_keeps_names():
    flat = ac.flatten(RLC)
    red = eliminate_aliases(flat)
    assert red.eliminated["r.p.v"].kind in ("parameter", "alias")
    assert red.eliminated["g.p.v"].kind == "constant"
    names = {v.name for v in red.variables}
    assert "c.v" in names and "l.i" in names
    m = ac.compile(RLC)
    assert "r.p.i" in m.problem.outputs and "g.p.v" in m.problem.outputs


def test_cli_stats(capsys, tmp_path):
    from acausal.cli import main

    f = tmp_path / "mymodel.py"
    f.write_text(
        "from acausal.library.electrical import *\n"
        "import acausal as ac\n"
        "class RC(ac.Model):\n"
        "    src = ConstantVoltage(V=1.0); r = Resistor(R=1.0); c = Capacitor(C=1.0)\n"
        "    g = Ground()\n"
        "    def equations(self):\n"
        "        ac.connect(self.src.p, self.r.p); ac.connect(self.r.n, self.c.p)\n"
        "        ac.connect(self.c.n, self.g.p); ac.connect(self.src.n, self.g.p)\n"
        "        return []\n")
    assert main(["stats", f"{f}:RC"]) == 0
    out = capsys.readouterr().out
    assert "Continuous time states: 1" in out
    assert main(["stats", f"{f}:RC", "--component", "c", "--param", "r.R=2"]) == 0
    assert main(["stats", f"{f}:Nope"]) == 2
    assert "has no class" in capsys.readouterr().err


def test_parameter_coefficient_zero_at_its_value_is_not_solved_for():
    class M(Model):
        n = Parameter([0.0, 1.0], shape=2)
        x = Variable()
        y = Variable()
        z = Variable()

        def equations(self):
            yield self.n[0] * self.x + self.y == 0.0 * ac.time
            yield self.x + self.z == 1.0
            yield self.y + self.z == 2.0

    m = ac.compile(M)
    res = m.simulate(0.1, n_points=3)
    # y = 0 (n[0] = 0), z = 2, x = -1: finite, not a division by n[0]
    assert res["x"][-1] == pytest.approx(-1.0) and res["z"][-1] == pytest.approx(2.0)


def test_fast_sx_operators_match_casadi_and_are_restored():
    # flattening routes SX arithmetic straight to SX.binary: same expressions as CasADi's
    # own operators for every operand type, and the originals come back afterwards
    import operator

    from acausal.compiler.frontend.elaborate import fast_sx_operators

    x, v = ca.SX.sym("x"), ca.SX.sym("v", 3)
    operands = [x, v, ca.SX(2.5), 3, 1.5, ca.DM(4.0), np.array([1.0, 2.0, 3.0]),
                np.float64(0.5), True]
    ops = [operator.add, operator.sub, operator.mul, operator.truediv, operator.eq]
    saved = {n: ca.SX.__dict__.get(n) for n in ("__add__", "__radd__", "__eq__")}

    def results():
        out = []
        for op in ops:
            for a in (x, v):
                for b in operands:
                    for lhs, rhs in ((a, b), (b, a)):
                        try:
                            r = op(lhs, rhs)
                        except Exception as exc:  # noqa: BLE001 - compared by type
                            out.append(type(exc).__name__)
                            continue
                        out.append(str(r) if isinstance(r, ca.SX) else repr(type(r)))
        return out

    plain = results()
    with fast_sx_operators():
        assert ca.SX.__add__ is not saved["__add__"]
        fast = results()
    assert fast == plain
    assert {n: ca.SX.__dict__.get(n) for n in saved} == saved


def test_coefficients_varying_with_inputs_or_time_are_variable_coefficients():
    # a coefficient with a top-level input or time in it changes during a run: it is a
    # variable coefficient (permissive rule: solved by division; conservative: a residual)
    from scipy.integrate import quad

    from acausal.connectors import RealInput

    class WithInput(Model):
        u = RealInput()
        x = Variable(start=0.0, fixed=True)

        def equations(self):
            yield (1.0 + self.u.u) * der(self.x) == 1.0

    m = ac.compile(WithInput)
    assert m.statistics.solvability == {"variable": 1}
    assert m.simulate(1.0, params={"u.u": 1.0})["x"][-1] == pytest.approx(0.5, rel=1e-6)

    class WithTime(Model):
        omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless
        x = Variable(start=0.0, fixed=True)

        def equations(self):
            yield (2.0 + ac.sin(self.omega * ac.time)) * der(self.x) == 1.0

    exact = quad(lambda t: 1.0 / (2.0 + np.sin(t)), 0.0, 2.0)[0]
    for rule, stats in (("permissive", ([], {"variable": 1})), ("conservative", ([1], {}))):
        m = ac.compile(WithTime, options=ac.CompileOptions(solvability=rule))
        assert (m.statistics.linear_systems, m.statistics.solvability) == stats
        x_end = m.simulate(2.0, rtol=1e-10, atol=1e-12)["x"][-1]
        assert x_end == pytest.approx(exact, rel=1e-7)
