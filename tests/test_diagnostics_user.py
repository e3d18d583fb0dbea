"""Diagnostics a new user meets (issue 15, "early, clear errors"): the legal side and the
pieces behind the messages.

The illegal side (circuits without ground, massless chains without a fixed flange, a
grounded circuit singular for another reason, an SRPV chamber left loose) is the corpus
``tests/bad_models/references.py``. Here:

* equations as written: :meth:`FlatEquation.written` reads the statement back from this
  file (its text is compared with the lines of this file, found by ``inspect``, not with
  the library's output), a statement over several lines becomes one line without its
  comment, generated equations are their label, and a flattened form full of CasADi's
  ``@n=`` shared subexpressions never reaches a message (an SRPV chamber's energy balance,
  whose raw print is shown to contain ``@1=`` so that the check means something);
* no reference potential: the check of :mod:`acausal.compiler.structure.references` finds
  nothing in grounded circuits, in a free two-inertia chain (the angles are states; the
  chain simulates, checked against the closed-form oscillation of the relative angle) and
  in two heat capacities joined by a conductor (closed-form equalization), and finds the
  three connection sets of conductors between two heat flows;
* start values assumed fixed: :class:`~acausal.errors.AssumedStartWarning` once per
  ``simulate``/``initialize`` call (counted under ``always`` filters), naming the states
  and start values, absent when the values are fixed or an initial equation determines
  them, silenced by ``warn_assumed=False``; ``report()`` lists the same states, from a
  structural computation of its own (compared with the hand-derived lists).
"""

from __future__ import annotations

import inspect
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import acausal as ac
from acausal import Eq, Model, Variable, connect, der
from acausal.compiler.frontend.flat import FlatEquation, short_expression, source_text
from acausal.compiler.frontend.flatten import flatten
from acausal.compiler.structure.references import floating_networks
from acausal.components.srpv.chambers import Chamber
from acausal.errors import AssumedStartWarning, NoReferenceError
from acausal.library import rotational as rot
from acausal.library.electrical import Capacitor, ConstantVoltage, Ground, Resistor
from acausal.library.thermal import FixedHeatFlow, HeatCapacitor, ThermalConductor

HERE = Path(__file__).name


def _line_of(obj, text: str) -> int:
    """Line number (in this file) of the first source line of ``obj`` containing ``text``."""
    lines, start = inspect.getsourcelines(obj)
    for k, line in enumerate(lines):
        if text in line:
            return start + k
    raise LookupError(text)


# ---- equations as written ---------------------------------------------------------------

class Written(Model):
    k = ac.Parameter(2.0)
    x = Variable(start=1.0, fixed=True)
    y = Variable()
    z = Variable()

    def equations(self):
        yield der(self.x) == -self.k * self.x
        yield Eq(self.y,
                 self.x * 3.0  # a comment that must not show
                 + 1.0, name="affine")
        yield self.z == self.y - self.x


def test_written_is_the_source_line_with_component_and_place():
    flat = flatten(Written)
    by_label = {e.label: e for e in flat.equations}
    first = next(e for e in flat.equations if "der(" in source_text(e.source))
    line = _line_of(Written, "yield der(self.x)")
    assert first.written() == f"der(self.x) == -self.k * self.x in <top> [{HERE}:{line}]"
    # a statement over three lines: one line, the comment dropped, the label kept
    eq = by_label["affine"]
    start = _line_of(Written, "yield Eq(self.y,")
    assert eq.source.endswith(f":{start}")
    assert eq.text() == ("Eq(self.y, self.x * 3.0 + 1.0, name=\"affine\") 'affine'")
    assert eq.written().endswith(f" in <top> [{HERE}:{start}]")
    # describe() adds the flattened form when short: it names the instances
    third = next(e for e in flat.equations if "self.z ==" in source_text(e.source))
    assert third.describe().startswith("self.z == self.y - self.x | flat: z == (y-x) in <top>")


def test_generated_equations_are_their_label():
    class Loop(Model):
        r = Resistor(R=1.0)
        c = Capacitor(C=1.0)
        g = Ground()

        def equations(self):
            connect(self.r.p, self.c.p)
            connect(self.r.n, self.c.n)
            connect(self.c.n, self.g.p)

    flat = flatten(Loop)
    texts = {e.text() for e in flat.equations if e.kind == "connect"}
    assert "sum of flows i at r.p + c.p" in texts
    assert "connect r.p = c.p" in texts
    assert not any("connect(self." in t for t in texts)


def test_without_source_line_a_short_flat_form_or_a_placeholder():
    import casadi as ca

    x = ca.SX.sym("x")
    short = FlatEquation(x, ca.SX(1.0), "comp", "")
    assert short.written() == "x == 1 in comp"
    big = x
    for _ in range(6):
        big = ca.sin(big) * big + big  # shared subexpressions: printed with @n=
    assert "@1=" in str(big)
    eq = FlatEquation(big, ca.SX(0.0), "comp", "<string>:3", label="law")
    assert eq.written() == "<equation> 'law' in comp [<string>:3]"
    assert short_expression(str(big)) == ""
    assert source_text("/no/such/file.py:3") == ""


def test_srpv_energy_balance_is_printed_as_written_not_as_casadi():
    flat = flatten(type("OneChamber", (Model,), {"tank": Chamber()}))
    energy = next(e for e in flat.equations
                  if "md.u(self.T)" in source_text(e.source))
    assert "@1=" in f"{energy.lhs} == {energy.rhs}"  # what messages used to print
    for text in (energy.written(), energy.describe(), energy.text(flat=True)):
        assert "@" not in text
        assert text.startswith("der(self.V * rho * md.u(self.T)) == (sum(h_in)")
    line = _line_of(Chamber, "yield der(self.V * rho * md.u(self.T))")
    assert energy.written().endswith(f"in tank [chambers.py:{line}]")


# ---- no reference potential: what must not be flagged -----------------------------------

class GroundedRC(Model):
    r = Resistor(R=2.0)
    c = Capacitor(C=0.5)
    src = ConstantVoltage(V=1.0)
    gnd = Ground()

    def equations(self):
        connect(self.src.p, self.r.p)
        connect(self.r.n, self.c.p)
        connect(self.c.n, self.src.n)
        connect(self.src.n, self.gnd.p)


class FreeTwoInertias(Model):
    """Two inertias joined by a torsion spring, no Fixed flange: a free body; the angles
    are states, so the level of the angles is their initial value."""

    j1 = rot.Inertia(J=1.0)
    j2 = rot.Inertia(J=3.0)
    spring = rot.Spring(c=12.0)

    def equations(self):
        connect(self.j1.flange_b, self.spring.flange_a)
        connect(self.spring.flange_b, self.j2.flange_a)


def test_grounded_circuit_has_no_floating_network_and_compiles():
    assert floating_networks(flatten(GroundedRC)) == []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AssumedStartWarning)
        res = ac.compile(GroundedRC).simulate(1.0)
    # v_C = V (1 - exp(-t / RC)), RC = 1
    assert abs(res.final("c.v") - (1.0 - math.exp(-1.0))) < 1e-5


def test_free_rotational_chain_is_not_flagged_and_oscillates_as_the_closed_form():
    assert floating_networks(flatten(FreeTwoInertias)) == []
    # twist the spring by 0.1 rad at rest: phi_rel = 0.1 cos(omega t),
    # omega^2 = c (J1 + J2) / (J1 J2) = 12 * 4 / 3 = 16
    m = ac.compile(_twisted())
    with warnings.catch_warnings():
        warnings.simplefilter("error", AssumedStartWarning)  # initial equations fix all
        res = m.simulate(2.0, rtol=1e-9, atol=1e-12)
    t = np.asarray(res.time)
    rel = np.asarray(res["j2.phi"]) - np.asarray(res["j1.phi"])
    assert np.max(np.abs(rel - 0.1 * np.cos(4.0 * t))) < 1e-5
    # no torque from outside: the angular momentum J1 w1 + J2 w2 stays 0
    assert np.max(np.abs(np.asarray(res["j1.w"]) + 3.0 * np.asarray(res["j2.w"]))) < 1e-7


def _twisted() -> Model:
    class Twisted(FreeTwoInertias):
        def initial_equations(self):
            yield self.j1.phi == 0.0
            yield self.j2.phi == 0.1
            yield self.j1.w == 0.0
            yield self.j2.w == 0.0

    return Twisted()


class TwoMassesThroughConductor(Model):
    """Two heat capacities exchanging heat, nothing at a fixed temperature: their
    temperatures are states, so the network is not floating (T_a + T_b is conserved)."""

    a = HeatCapacitor(C=1.0, T=400.0)
    b = HeatCapacitor(C=1.0, T=300.0)
    g = ThermalConductor(G=2.0)

    def equations(self):
        connect(self.a.port, self.g.port_a)
        connect(self.g.port_b, self.b.port)


class ConductorsBetweenHeatFlows(Model):
    """Two conductors in series between heat flows in and out: no capacity, no fixed
    temperature, so the temperatures are fixed only up to a constant."""

    q_in = FixedHeatFlow(Q_flow=1.0)
    q_out = FixedHeatFlow(Q_flow=-1.0)
    g1 = ThermalConductor(G=1.0)
    g2 = ThermalConductor(G=2.0)

    def equations(self):
        connect(self.q_in.port, self.g1.port_a)
        connect(self.g1.port_b, self.g2.port_a)
        connect(self.g2.port_b, self.q_out.port)


def test_thermal_network_of_capacities_is_not_flagged_and_equalizes():
    assert floating_networks(flatten(TwoMassesThroughConductor)) == []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AssumedStartWarning)
        res = ac.compile(TwoMassesThroughConductor).simulate(1.0, rtol=1e-9, atol=1e-9)
    # d(Ta - Tb)/dt = -2 G/C (Ta - Tb): difference 100 exp(-4 t), sum 700
    ta, tb = res.final("a.T"), res.final("b.T")
    assert abs((ta - tb) - 100.0 * math.exp(-4.0)) < 1e-4 and abs(ta + tb - 700.0) < 1e-6


def test_thermal_network_of_conductors_only_is_flagged_with_its_sets():
    nets = floating_networks(flatten(ConductorsBetweenHeatFlows))
    assert len(nets) == 1
    assert sorted(map(sorted, nets[0].sets)) == [["g1.port_a", "q_in.port"],
                                                 ["g1.port_b", "g2.port_a"],
                                                 ["g2.port_b", "q_out.port"]]
    with pytest.raises(NoReferenceError, match="fixed temperature"):
        ac.compile(ConductorsBetweenHeatFlows)


# ---- start values assumed fixed ---------------------------------------------------------

class Decay(Model):
    x = Variable(start=2.0)
    y = Variable(start=1.0, fixed=True)

    def equations(self):
        yield der(self.x) == -self.x
        yield der(self.y) == -2.0 * self.y


class DecayWithInitialEquation(Decay):
    def initial_equations(self):
        yield der(self.x) == -0.5


def _caught(fn):
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        out = fn()
    return out, [w for w in got if issubclass(w.category, AssumedStartWarning)]


def test_assumed_start_value_is_warned_once_per_simulate_call_with_name_and_value():
    m = ac.compile(Decay)
    res, got = _caught(lambda: m.simulate(1.0))
    assert len(got) == 1  # one per call, not one per step
    msg = str(got[0].message)
    assert "x = 2" in msg and "Decay" in msg and "fixed=True" in msg
    assert "y = " not in msg  # y is fixed
    assert res.initialization.assumed_fixed == ["x"]
    _, again = _caught(lambda: m.simulate(0.5))
    assert len(again) == 1
    # the values: x(1) = 2 exp(-1), y(1) = exp(-2)
    assert abs(res.final("x") - 2.0 * math.exp(-1.0)) < 1e-5


def test_assumed_start_value_warning_is_shown_once_for_repeated_identical_runs():
    """Python's default filter shows a repeated identical warning once: a loop (or a
    serial sweep) over one model is not flooded."""
    m = ac.compile(Decay)
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("default")
        for _ in range(4):
            m.simulate(0.1)
    assert sum(issubclass(w.category, AssumedStartWarning) for w in got) == 1


def test_no_warning_when_fixed_or_determined_by_an_initial_equation():
    with warnings.catch_warnings():
        warnings.simplefilter("error", AssumedStartWarning)
        res = ac.compile(DecayWithInitialEquation).simulate(1.0)
        # der(x) = -x = -0.5 at the start: x(0) = 0.5
        assert abs(res.final("x") - 0.5 * math.exp(-1.0)) < 1e-5
        m = ac.compile(Decay)
        x0, _ = m.initialize(warn_assumed=False)  # assumed, but silenced for this call
        assert dict(zip(m.problem.x_names, x0.tolist())) == {"x": 2.0, "y": 1.0}


def test_initialize_warns_too():
    _, got = _caught(lambda: ac.compile(Decay).initialize())
    assert len(got) == 1 and "x = 2" in str(got[0].message)


def test_report_lists_the_start_values_that_will_be_assumed():
    assert ("will be assumed fixed at initialization): x"
            in ac.compile(Decay).report())
    assert "will be assumed fixed" not in ac.compile(DecayWithInitialEquation).report()
    # the grounded RC: the capacitor voltage (start 0, not fixed) is the one state
    rc = ac.compile(GroundedRC).report()
    assert "will be assumed fixed at initialization): c.v" in rc


@pytest.mark.parametrize("model, expected", [(Decay, ["x"]), (DecayWithInitialEquation, []),
                                             (GroundedRC, ["c.v"])])
def test_report_and_initialization_agree_on_the_assumed_states(model, expected):
    from acausal.compiler.backend.report import assumed_start_states

    m = ac.compile(model)
    structural = assumed_start_states(m._structure("test"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AssumedStartWarning)
        _, _, info = m.initialize(full_output=True)
    assert structural == info.assumed_fixed == expected
