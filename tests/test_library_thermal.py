"""The thermal parts of acausal.library.thermal, and the SRPV network built from them.

A heat capacitor cooling through a conductor to a fixed temperature follows
``T(t) = T_amb + (T0 − T_amb)·exp(−G t / C)``; a fixed heat flow shifts the equilibrium by
``Q/G``. The SRPV's thermal parts are the library's (one definition each): ``ThermalMass`` is
a ``HeatCapacitor`` whose start temperature is an initial condition.
"""

from __future__ import annotations

import math

import pytest

import acausal
from acausal import Model, connect
from acausal.components import srpv
from acausal.library import thermal


class Cooling(Model):
    """Capacitor (350 K, fixed) → conductor → environment at 300 K, heated with 5 W."""

    mass = thermal.HeatCapacitor(C=2.0, T={"start": 350.0, "fixed": True})
    g = thermal.ThermalConductor(G=0.5)
    env = thermal.FixedTemperature(T=300.0)
    heater = thermal.FixedHeatFlow(Q_flow=5.0)

    def equations(self):
        connect(self.mass.port, self.g.port_a)
        connect(self.g.port_b, self.env.port)
        connect(self.heater.port, self.mass.port)


def test_heat_capacitor_cools_to_the_equilibrium():
    m = acausal.compile(Cooling)
    assert m.states == ["mass.T"]
    res = m.simulate(8.0, output_interval=0.5, rtol=1e-8, atol=1e-8)
    t_eq = 300.0 + 5.0 / 0.5
    expected = [t_eq + (350.0 - t_eq) * math.exp(-0.5 * t / 2.0) for t in res.time]
    assert list(res["mass.T"]) == pytest.approx(expected, rel=1e-6)
    assert list(res["g.Q_flow"]) == pytest.approx([(T - 300.0) * 0.5 for T in expected],
                                                  rel=1e-5)


def _mass(part: type[Model]) -> tuple:
    """Flattened ``T`` and ``C`` of ``part`` with its defaults, cooled to a fixed temperature."""

    class Bench(Model):
        mass = part()
        g = thermal.ThermalConductor()
        env = thermal.FixedTemperature()

        def equations(self):
            connect(self.mass.port, self.g.port_a)
            connect(self.g.port_b, self.env.port)

    flat = acausal.flatten(Bench)
    T = next(v for v in flat.variables if v.name == "mass.T")
    C = next(p for p in flat.parameters if p.name == "mass.C")
    return T, C


def test_srpv_thermal_parts_are_the_library_ones():
    assert srpv.ThermalConductor is thermal.ThermalConductor
    assert srpv.FixedTemperature is thermal.FixedTemperature
    assert srpv.PrescribedHeatFlow is thermal.FixedHeatFlow
    assert issubclass(srpv.ThermalMass, thermal.HeatCapacitor)
    assert srpv.ThermalMass.equations is thermal.HeatCapacitor.equations
    # the SRPV's defaults: 1000 J/K (cylinder wall), start temperature fixed, nominal 300 K
    T, C = _mass(srpv.ThermalMass)
    assert C.value == 1000.0
    assert T.fixed and T.start == 293.15 and T.nominal == 300.0
    # the library's heat capacitor keeps its own: 1 J/K, the start value a guess
    T, C = _mass(thermal.HeatCapacitor)
    assert C.value == 1.0
    assert not T.fixed and T.start == 293.15 and T.nominal is None
