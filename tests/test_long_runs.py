"""Long runs (issue 6): a closed pneumatic subsystem conserves mass and energy over 1000 s."""

from __future__ import annotations

import numpy as np
import pytest
from test_srpv_components import ChamberPair  # noqa: E402

import acausal
from acausal.components.srpv.medium import Air


@pytest.mark.slow
def test_closed_pneumatic_subsystem_conserves_mass_and_energy_over_1000_s():
    m = acausal.compile(ChamberPair)
    res = m.simulate(1000.0, solver="idas", rtol=1e-9, atol=1e-11, n_points=2001)
    assert res.time[-1] == pytest.approx(1000.0)
    s, v = res["piston.s"], res["piston.v"]
    mass = res["lower.m"] + res["upper.m"]
    energy = (Air.cv * (res["lower.m"] * res["lower.T"] + res["upper.m"] * res["upper.T"])
              + 0.5 * 0.5 * v**2 + 250.0 * res["piston_mass.T"] + 1000.0 * res["wall_mass.T"]
              + 1e5 * 3.1416e-4 * s)
    assert np.max(np.abs(mass / mass[0] - 1.0)) < 1e-6
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-6
    # the system comes to rest: the piston stops and the temperatures equalise
    assert abs(v[-1]) < 1e-6
    assert abs(res["lower.T"][-1] - res["wall_mass.T"][-1]) < 1.0
