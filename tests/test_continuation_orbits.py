"""Natural-parameter continuation of cycles with Newton-Picard orbits
(:mod:`acausal.analysis.continuation_orbits`), against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

import acausal as ac
from acausal import Parameter, Variable
from acausal.analysis import periodic_orbit
from acausal.analysis.continuation_orbits import classify_multipliers, follow_orbit_newton_picard
from acausal.errors import OptionError, ParameterError
from tests.test_continuation import Bautin as BautinForm


class Bautin(BautinForm):
    """``r' = r (mu + 2 r^2 - r^4)``, ``theta' = w`` (the form of tests/test_continuation.py)
    started on the outer cycle's side: the outer cycle ``r^2 = 1 + sqrt(1 + mu)`` is stable
    and meets the inner one in a fold of cycles at ``mu = -1``, ``r = 1``."""

    mu = Parameter(0.1)
    x = Variable(start=1.0)


OPTS = {"rtol": 1e-10, "atol": 1e-12, "tol": 1e-8, "fd_step": 1e-3, "n_subspace": 1,
        "max_iter": 15}


def outer(mu: float) -> tuple[float, float]:
    """Radius and nontrivial multiplier of the outer cycle (``w = 1``): the radial rate
    ``mu + 6 r^2 - 5 r^4 = 4 r^2 (1 - r^2)`` on the cycle, over the period ``2 pi``."""
    r2 = 1.0 + math.sqrt(1.0 + mu)
    return math.sqrt(r2), math.exp(4 * r2 * (1 - r2) * 2 * math.pi)


@pytest.fixture(scope="module")
def branch():
    m = ac.compile(Bautin)
    r0, _ = outer(0.1)
    po = periodic_orbit(m, 2 * math.pi, {"x": r0, "y": 0.0}, params={"mu": 0.1},
                        method="newton_picard", section=("y", 0.0), **OPTS)
    br = follow_orbit_newton_picard(m, "mu", -1.5, po, signal="x", section=("y", 0.0),
                                    params={"mu": 0.1}, step=0.35, max_points=8, **OPTS)
    return m, br


def test_branch_follows_the_closed_form_up_to_the_fold(branch):
    """Every orbit on the outer cycle (amplitude 2r, period 2 pi, multiplier
    exp(4 r^2 (1 - r^2) 2 pi)), the multiplier rising towards +1 as mu nears the fold at
    -1, and no orbit past the fold: the branch ends there with failed correctors."""
    _m, br = branch
    vals = br.values
    assert vals[0] == pytest.approx(0.1)
    assert len(vals) >= 4
    assert np.all(np.diff(vals) < 0)
    assert vals[-1] > -1.0 and vals[-1] < -0.9
    for p in br.points:
        r, mu_closed = outer(p.value)
        assert p.amplitude == pytest.approx(2 * r, rel=1e-6)
        assert p.period == pytest.approx(2 * math.pi, rel=1e-7)
        assert p.stable
        assert abs(p.multipliers[0] - mu_closed) <= 2e-3 * max(mu_closed, 1e-3) + 1e-6
    # above the Ritz values' noise floor (about 1e-7 here) the multiplier rises to the fold
    mods = [abs(p.multipliers[0]) for p in br.points if outer(p.value)[1] > 1e-5]
    assert len(mods) >= 2 and np.all(np.diff(mods) > 0)
    assert br.failures and all(v < vals[-1] for v, _ in br.failures)
    assert "no orbit past" in br.message
    df = br.to_pandas()
    assert list(df["value"]) == list(vals)


def test_modes_name_the_states(branch):
    """The eigenvector of the radial multiplier lies in the (x, y) plane: both states are
    named, the mode is real, and a slow pattern matching the leading state marks it."""
    _m, br = branch
    po = br.points[-1].orbit
    (mode,) = classify_multipliers(po)
    assert mode["kind"] == "real"
    assert set(mode["states"]) == {"x", "y"}
    (slow,) = classify_multipliers(po, slow_patterns=(mode["states"][0],))
    assert slow["kind"] == "slow"


def test_bad_input(branch):
    m, br = branch
    po = br.points[0].orbit
    with pytest.raises(ParameterError, match="unknown parameter 'muu'"):
        follow_orbit_newton_picard(m, "muu", -1.0, po, signal="x", section=("y", 0.0),
                                   step=0.1)
    with pytest.raises(OptionError, match="step must be nonzero"):
        follow_orbit_newton_picard(m, "mu", -1.0, po, signal="x", section=("y", 0.0),
                                   params={"mu": 0.1}, step=0.0)
