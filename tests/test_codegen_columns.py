"""Code generation in columns (issue 16): the assignments, the substitution and the outputs
travel as CasADi columns, and the problem takes the code generator's output column as it is
(:class:`acausal.problem.ScalarOutputs`) instead of concatenating and re-checking every
output.

The expressions are checked against closed forms (the RC demo's current and capacitor
voltage, a two-equation system solved by hand); the set-up against a count of CasADi
concatenations (before: one ``horzcat`` and one ``vertcat`` of all outputs in the problem's
construction); a mapping that is not the code generator's is still checked entry by entry.
"""

from __future__ import annotations

import types

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal.compiler.backend.codegen import assignment_column, generate_problem
from acausal.compiler.pipeline import compile_structure
from acausal.compiler.symbolic.solve import LINEAR_CONSTANT
from acausal.library.demos import RC
from acausal.problem import DAEProblem, ScalarOutputs
from benchmarks.structural_scaling import ladder


def test_rc_outputs_match_the_closed_form():
    """RC demo (V = 2, R = 10): r.i = (V - c.v) / R and der(c.v) = r.i / C at any c.v."""
    prob = ac.compile(RC).problem
    f = ca.Function("f", [prob.x, prob.p],
                    [prob.outputs["r.i"], prob.outputs["der(c.v)"], prob.outputs["c.p.v"]],
                    {"allow_free": True})
    assert prob.x_names == ["c.v"]
    i, dv, pv = (float(v) for v in f(0.5, prob.p_values))
    assert i == pytest.approx((2.0 - 0.5) / 10.0)
    assert dv == pytest.approx((2.0 - 0.5) / 10.0 / 0.1)
    assert pv == pytest.approx(0.5)


def test_problem_set_up_takes_the_output_column(monkeypatch):
    """The problem of a 20-stage ladder is built with no ``horzcat`` and without splitting
    its outputs again (before: ``_scalar_outputs`` concatenated all of them twice and split
    them once); every output is still there, a scalar."""
    cs = compile_structure(ladder(20), {})
    calls = {"horzcat": 0, "vertsplit_big": 0}
    horzcat, vertsplit = ca.horzcat, ca.vertsplit
    import acausal.problem as problem_mod

    def counted_horzcat(*args, **kwargs):
        calls["horzcat"] += 1
        return horzcat(*args, **kwargs)

    def counted_vertsplit(x, *args, **kwargs):
        if x.numel() > 100:
            calls["vertsplit_big"] += 1
        return vertsplit(x, *args, **kwargs)

    original_init = DAEProblem.__post_init__

    def init(self):
        monkeypatch.setattr(problem_mod.ca, "horzcat", counted_horzcat)
        monkeypatch.setattr(problem_mod.ca, "vertsplit", counted_vertsplit)
        try:
            original_init(self)
        finally:
            monkeypatch.setattr(problem_mod.ca, "horzcat", horzcat)
            monkeypatch.setattr(problem_mod.ca, "vertsplit", vertsplit)

    monkeypatch.setattr(DAEProblem, "__post_init__", init)
    prob = generate_problem(cs)
    assert calls == {"horzcat": 0, "vertsplit_big": 0}
    assert prob.n_x == 20 and len(prob.outputs) > 200
    assert all(v.shape == (1, 1) for v in prob.outputs.values())


def test_a_mapping_not_from_the_code_generator_is_checked():
    """``ScalarOutputs`` without a column, or with a column of another length, is checked
    like a dict: a non-scalar value is reported by its key, a good one kept."""
    t, x = ca.SX.sym("t"), ca.SX.sym("x")
    base = dict(t=t, x=x, z=ca.SX(0, 1), p=ca.SX(0, 1), ode=-x, alg=ca.SX(0, 1),
                x_names=["x"], z_names=[], p_names=[], p_values=[], x_start=[1.0],
                z_start=[])
    bad = ScalarOutputs(y=ca.vertcat(x, x))
    with pytest.raises(ValueError, match=r"outputs\['y'\] must be scalar"):
        DAEProblem(**base, outputs=bad)
    wrong = ScalarOutputs(y=2 * x, w=3 * x)
    wrong.column = ca.vertcat(2 * x)          # one entry for two keys: not taken
    prob = DAEProblem(**base, outputs=wrong)
    f = ca.Function("f", [x], [prob.outputs["y"], prob.outputs["w"]])
    assert [float(v) for v in f(2.0)] == [4.0, 6.0]


def test_assignment_column_keeps_the_order_of_mixed_kinds():
    """A nonlinear assignment before an affine one: x1 from exp(x1) = x0 (log x0) first,
    then x0 = 4 (by hand); the column is in the order of the assignments."""
    x0, x1 = ca.SX.sym("x0"), ca.SX.sym("x1")
    coef = {(1, 0): ca.SX(1)}
    g = types.SimpleNamespace(
        residuals=[ca.exp(x1) - x0, x0 - 4], symbols=[x0, x1],
        kinds={(1, 0): LINEAR_CONSTANT, (0, 1): "invertible"},
        coef=coef, coefficient_column=lambda keys: ca.vertcat(*[coef[k] for k in keys]),
        solve_for=lambda e, v: ca.log(x0))
    col = assignment_column(g, [(0, 1), (1, 0)])
    assert col.shape == (2, 1)
    f = ca.Function("f", [x0], [col])
    assert np.asarray(f(3.0)).ravel() == pytest.approx([np.log(3.0), 4.0])
    assert assignment_column(g, []).shape == (0, 1)


def test_ladder_uid_unchanged():
    """Regression guard: the content hash of the 3-stage ladder's problem, recorded from
    commit c1911bc (before the column code generation and the spanning-forest alias
    grouping); the generated functions must stay the same."""
    assert ac.compile(ladder(3)).problem.uid == "5f3993add1b85c75e843ce3d2fd84f8f"
