"""Post-processing of linearized models (acausal.solvers.lti) on hand-made systems.

The step-response metric is checked against the analytic second-order response; pruning,
scaling and the reduction against systems whose answer is known by construction.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from acausal.solvers.lti import (
    band_error,
    choose_order,
    drop_unused_states,
    marginal_order,
    pole_list,
    reduce_model,
    scale_system,
    step_metrics,
)


def test_step_metrics_of_a_second_order_response():
    zeta, wn = 0.5, 2.0
    t = np.linspace(0.0, 20.0, 20001)
    y = control.step_response(control.tf([wn**2], [1, 2 * zeta * wn, wn**2]), t).outputs
    m = step_metrics(t, np.ravel(y), 0.0, 0.0, 1.0)
    assert m["overshoot_pct"] == pytest.approx(100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)),
                                               rel=1e-3)
    assert 3.0 / (zeta * wn) * 0.8 < m["settling_time"] < 3.0 / (zeta * wn) * 1.2


def _plant() -> control.StateSpace:
    """An integrator ``x`` driven by a lag ``v``, a fast mode ``f`` and a state ``z`` that
    integrates ``v`` but feeds nothing (like a frictionless piston's bristle deflection)."""
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [0.0, -1.0, 0.0, 0.0],
                  [0.0, 0.0, -100.0, 0.0],
                  [0.0, 1.0, 0.0, 0.0]])
    B = np.array([[0.0], [1.0], [1.0], [0.0]])
    C = np.array([[1.0, 0.0, 0.01, 0.0], [0.0, 1.0, 0.0, 0.0]])
    return control.ss(A, B, C, np.zeros((2, 1)), states=["x", "v", "f", "z"], inputs=["u"],
                      outputs=["y", "w"], name="plant")


def test_drop_unused_states_keeps_the_response():
    sys = _plant()
    small, dropped = drop_unused_states(sys)
    assert dropped == ["z"]
    assert list(small.state_labels) == ["x", "v", "f"]
    assert list(small.output_labels) == ["y", "w"] and list(small.input_labels) == ["u"]
    s = 0.3j
    assert np.allclose(small(s), sys(s))


def test_scale_system_changes_units_only():
    sys, _ = drop_unused_states(_plant())
    sx, su, sy = np.array([2.0, 3.0, 5.0]), np.array([7.0]), np.array([11.0, 13.0])
    scaled = scale_system(sys, sx, su, sy)
    s = 0.7j
    assert np.allclose(scaled(s), sys(s) * su[None, :] / sy[:, None])
    assert list(scaled.state_labels) == list(sys.state_labels)


def test_marginal_order_counts_integrators():
    sys = control.ss(np.diag([0.0, -1.0, -1e-8, 2.0]), np.ones((4, 1)), np.ones((1, 4)), 0.0)
    assert marginal_order(sys) == 3
    assert marginal_order(sys, tol=1e-9) == 2


def test_reduce_model_keeps_the_integrator_and_truncates_the_fast_mode():
    sys = _plant()
    scaled, reduced, summary = reduce_model(sys, np.ones(4), 1, u_scale=[1.0],
                                            y_scale=[1.0, 1.0])
    assert summary.full_order == 4 and summary.dropped_states == ["z"]
    assert summary.marginal_order == 1 and summary.stable_order == 2
    assert summary.reduced_order == reduced.nstates == 2
    # lim s·G(s): the integrator reaches y with gain 1 and w not at all
    assert summary.integrator_gain == pytest.approx([1.0, 0.0], abs=1e-4)
    assert summary.fit_error < 1e-3
    assert max(band_error(scaled, reduced, (1e-2, 10.0))) < 0.05
    assert choose_order(sys, np.ones(4), [1.0], [1.0, 1.0], max_error=0.05) == 1


def test_reduce_model_wants_a_single_input():
    sys = control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="single-input"):
        reduce_model(sys, np.ones(2), 1, u_scale=[1.0, 1.0], y_scale=[1.0, 1.0])


def test_pole_list_sorts_by_real_then_imaginary_part():
    assert pole_list(np.array([-1 + 2j, -3.0, -1 - 2j])) == [[-3.0, 0.0], [-1.0, -2.0],
                                                             [-1.0, 2.0]]
