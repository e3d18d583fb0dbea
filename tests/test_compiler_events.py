"""The discrete part in the compiler: conditions, zero crossings, time events, the sorted
event-iteration step and its errors (acausal.compiler.frontend.events, backend.events)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import acausal as ac
from acausal.compiler.frontend.events import extract_events
from acausal.errors import ModelDefinitionError
from acausal.lang import Model, Parameter, Variable, der, time
from acausal.lang.events import Discrete, pre, reinit, sample, when
from acausal.library.demos import RC
from acausal.math import if_else, noEvent, sin


class Thermostat(Model):
    """Heater on below T_on, off above T_off (hysteresis through a discrete state)."""

    C = Parameter(100.0)
    G = Parameter(2.0)
    P = Parameter(300.0)
    T_amb = Parameter(280.0)
    T = Variable(start=290.0, fixed=True)
    on = Discrete(start=1.0, kind="boolean")

    def equations(self):
        yield self.C * der(self.T) == self.P * self.on - self.G * (self.T - self.T_amb)
        yield when(self.T > 300.0, self.on == 0.0).elsewhen(self.T < 295.0, self.on == 1.0)


class Switched(Model):
    """A relation in a continuous equation, one of time and one of parameters only."""
    omega = ac.Constant(1.0, unit="rad/s")  # sin(omega*time): dimensionless

    a = Parameter(2.0)
    x = Variable(start=0.0, fixed=True)
    y = Variable()

    def equations(self):
        yield der(self.x) == if_else(self.x < 1.0, 1.0, 0.5) + if_else(self.a > 1.0, 0.0, 5.0)
        yield self.y == if_else(time >= 0.25, 1.0, 0.0) + if_else(sin(self.omega * time) > 0.5, 1.0, 0.0)


def test_a_continuous_model_has_no_discrete_part_and_keeps_its_flat_system():
    flat = ac.flatten(RC)
    out, ev = extract_events(flat)
    assert out is flat and ev.empty and ac.compile(RC).problem.events is None


def test_conditions_are_classified_as_state_time_or_static():
    m = ac.compile(Switched)
    ev = m.causal.events
    assert sorted(c.name for c in ev.state_conditions) == ["0.5 < sin(time)", "x < 1"]
    [(timed, t0)] = ev.time_conditions
    assert timed.name == "0.25 <= time" and t0 == 0.25
    st = m.statistics
    assert (st.zero_crossings, st.time_events) == (2, 1)
    # the parameter-only relation a > 1 is no event: evaluated where it stands
    d = m.problem.events
    [(t_event, name)] = d.time_events
    assert t_event == 0.25 and name.startswith("0.25 <= time in <top> [test_compiler_events.py:")
    # the parameter-only relation is evaluated where it stands: der(x) = 1 + 0 for x < 1
    r = m.simulate(0.5, solver="cvodes")
    assert r.final("x") == pytest.approx(0.5, rel=1e-6)
    text = m.report()
    assert "Zero crossings (state events):" in text and "x < 1 in <top>" in text


def test_the_thermostat_switches_at_its_analytic_times():
    m = ac.compile(Thermostat)
    st = m.statistics
    assert (st.zero_crossings, st.discrete_variables, st.when_clauses) == (2, 1, 1)
    r = m.simulate(200.0, solver="idas", rtol=1e-10, atol=1e-10)
    # heating from 290 K: T(t) = T_inf + (T0 - T_inf) exp(-G t / C), T_inf = T_amb + P/G
    C, G, P, Ta = 100.0, 2.0, 300.0, 280.0
    T_heat, T_cool = Ta + P / G, Ta
    t1 = -C / G * math.log((300.0 - T_heat) / (290.0 - T_heat))
    t2 = t1 - C / G * math.log((295.0 - T_cool) / (300.0 - T_cool))
    times = [e.time for e in r.events if e.kind == "state" and "on" in e.changes]
    assert times[0] == pytest.approx(t1, rel=1e-6)
    assert times[1] == pytest.approx(t2, rel=1e-6)
    assert r["T"].max() <= 300.0 + 1e-6 and r["T"][-1] > 294.0


def test_an_algebraic_loop_through_discrete_variables_is_named():
    class Loop(Model):
        x = Variable(start=0.0, fixed=True)
        a = Discrete(start=0.0)
        b = Discrete(start=0.0)

        def equations(self):
            yield der(self.x) == 1.0
            yield when(self.x > 1.0, self.a == self.b + 1.0)
            yield when(self.x > 2.0, self.b == self.a + 1.0)

    with pytest.raises(ModelDefinitionError, match=r"algebraic loop through discrete "
                                                   r"variables: a -> b -> a"):
        ac.compile(Loop)


def test_reinit_of_a_variable_that_is_not_a_state_is_named():
    class Bad(Model):
        x = Variable(start=0.0, fixed=True)
        y = Variable()

        def equations(self):
            yield der(self.x) == 1.0
            yield self.y == 2.0 * self.x
            yield when(self.x > 1.0, reinit(self.y, 0.0))

    with pytest.raises(ModelDefinitionError, match=r"reinit\(y, \.\.\.\) in <top> "
                                                   r"\[test_compiler_events.py:\d+\]: y is not "
                                                   r"a state"):
        ac.compile(Bad)


def test_noevent_relations_generate_no_zero_crossing():
    class Smooth(Model):
        x = Variable(start=0.0, fixed=True)

        def equations(self):
            yield der(self.x) == noEvent(if_else(self.x < 1.0, 1.0, 0.5))

    m = ac.compile(Smooth)
    assert m.problem.events is None and m.statistics.zero_crossings == 0


def test_sample_is_a_time_event_and_discrete_updates_are_sorted():
    class Counter(Model):
        x = Variable(start=0.0, fixed=True)
        n = Discrete(start=0.0, kind="integer")
        m2 = Discrete(start=0.0)

        def equations(self):
            yield der(self.x) == 1.0
            yield self.m2 == 2.0 * self.n      # discrete equation, uses the new n
            yield when(sample(0.0, 0.1), self.n == pre(self.n) + 1.0)

    m = ac.compile(Counter)
    ev = m.causal.events
    assert [a.variable.name for a in ev.assignments] == ["n", "m2"]
    assert m.statistics.time_events == 1 and m.statistics.zero_crossings == 0
    r = m.simulate(0.35, solver="cvodes")
    # samples at 0, 0.1, 0.2, 0.3: four increments
    assert r.final("n") == 4.0 and r.final("m2") == 8.0
    sample_times = sorted({e.time for e in r.events if e.kind == "time"})
    assert np.allclose(sample_times, [0.1, 0.2, 0.3], atol=1e-12)


def test_a_when_condition_that_holds_from_the_start_does_not_fire():
    class Held(Model):
        x = Variable(start=1.0, fixed=True)
        d = Discrete(start=0.0)

        def equations(self):
            yield der(self.x) == -1.0
            yield when(self.x > 0.5, self.d == 1.0)   # true from t = 0: no rising edge

    r = ac.compile(Held).simulate(0.2, solver="cvodes")
    assert r.final("d") == 0.0 and [e.kind for e in r.events][0] == "initial"
    assert r.events[0].changes == {}


def test_time_events_move_with_their_parameters_at_simulate_time():
    class Late(Model):
        x = Variable(start=0.0, fixed=True)
        t0 = Parameter(1.0)

        def equations(self):
            yield der(self.x) == if_else(time < self.t0, 0.0, 1.0)

    m = ac.compile(Late)
    for solver in ("idas", "cvodes", "BDF"):
        r = m.simulate(2.0, solver=solver, params={"t0": 0.5})
        assert r.final("x") == pytest.approx(1.5, rel=1e-9)
        assert [e.time for e in r.events if e.kind == "time"] == [0.5]
