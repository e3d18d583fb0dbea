"""Code generation on whole vectors (issue 16): the assignments are solved in a few CasADi
calls, not one substitution and one division per equation, and the problem set-up does not
index or convert its outputs one by one.

The expressions are checked against closed forms (a two-equation system solved by hand)
and against the per-equation solution :meth:`SymbolicGraph.solve_for`, an implementation
the vectorised code does not call for affine equations; the call counts against the
ladder's size (the same count for 20 and 40 stages: no work per equation).
"""

from __future__ import annotations

import types

import casadi as ca
import numpy as np
import pytest

from acausal.compiler.backend.codegen import _colour_classes, generate_problem, solve_assignments
from acausal.compiler.pipeline import compile_structure
from acausal.compiler.symbolic.solve import LINEAR_CONSTANT, LINEAR_PARAMETER
from acausal.problem import DAEProblem
from benchmarks.structural_scaling import ladder


def _assignments(cs) -> list[tuple[int, int]]:
    out = []
    for step in cs.steps:
        if step.kind == "assign":
            out.append((step.eqs[0], step.vars[0]))
        else:
            out.extend(step.torn.inner)
    return out


def test_each_equation_keeps_the_other_assigned_variables():
    """0 = x0 + 2 x1 - 1 solved for x0 and 0 = 3 x1 - x0 - k solved for x1: each solution is
    in terms of the other unknown (x0 = 1 - 2 x1, x1 = (x0 + k) / 3). Zeroing both unknowns
    in both equations at once, the naive vectorisation, would give x0 = 1 and x1 = k / 3."""
    x0, x1, k = ca.SX.sym("x0"), ca.SX.sym("x1"), ca.SX.sym("k")
    coef = {(0, 0): ca.SX(1), (1, 1): ca.SX(3)}
    g = types.SimpleNamespace(
        residuals=[x0 + 2 * x1 - 1, 3 * x1 - x0 - k], symbols=[x0, x1],
        kinds={(0, 0): LINEAR_CONSTANT, (1, 1): LINEAR_PARAMETER},
        coef=coef, coefficient_column=lambda keys: ca.vertcat(*[coef[q] for q in keys]),
        solve_for=lambda e, v: pytest.fail("affine equations are not solved one by one"))
    sol = solve_assignments(g, [(0, 0), (1, 1)])
    f = ca.Function("f", [x0, x1, k], sol)
    a, b = f(0.7, 5.0, 2.0)
    assert float(a) == pytest.approx(1 - 2 * 5.0)
    assert float(b) == pytest.approx((0.7 + 2.0) / 3)


def test_nonlinear_assignments_go_through_solve_for():
    """An assignment of another kind (an inverted equation) is left to ``solve_for``, in its
    place among the others."""
    x0, x1 = ca.SX.sym("x0"), ca.SX.sym("x1")
    coef = {(0, 0): ca.SX(1)}
    g = types.SimpleNamespace(
        residuals=[x0 - 4, ca.exp(x1) - x0], symbols=[x0, x1],
        kinds={(0, 0): LINEAR_CONSTANT, (1, 1): "invertible"},
        coef=coef, coefficient_column=lambda keys: ca.vertcat(*[coef[q] for q in keys]),
        solve_for=lambda e, v: ca.log(x0))
    sol = solve_assignments(g, [(0, 0), (1, 1)])
    assert float(ca.evalf(sol[0])) == 4.0
    assert ca.is_equal(sol[1], ca.log(x0), 2)


def test_colour_classes_have_no_dependency_inside():
    """Rows 0..4 with row i depending on column i+1 (a chain) and row 4 on column 0: every
    class is free of dependencies between its rows, and the chain needs 3 colours (odd
    cycle), greedy in row order: {0, 2}, {1, 3}, {4}."""
    rows, cols = [0, 1, 2, 3, 4] + [0, 1, 2, 3, 4], [1, 2, 3, 4, 0] + [0, 1, 2, 3, 4]
    sp = ca.Sparsity.triplet(5, 5, rows, cols)
    classes = _colour_classes(sp)
    assert classes == [[0, 2], [1, 3], [4]]
    deps = set(zip(rows, cols))
    for cls in classes:
        assert not any((i, j) in deps for i in cls for j in cls if i != j)


@pytest.mark.parametrize("n", [3, 12])
def test_same_solutions_as_one_by_one(n):
    """Every assignment of the RC ladder equals (same CasADi expression, compared node by
    node) the per-equation ``solve_for`` of the graph."""
    cs = compile_structure(ladder(n), {})
    pairs = _assignments(cs)
    new = solve_assignments(cs.graph, pairs)
    old = [cs.graph.solve_for(e, v) for e, v in pairs]
    assert len(new) == len(old) >= 4 * n
    assert all(ca.is_equal(a, b, 10_000) for a, b in zip(new, old))


def _count_calls(monkeypatch, owner, name: str) -> list[int]:
    count = [0]
    original = getattr(owner, name)

    def counted(*args, **kwargs):
        count[0] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, counted)
    return count


def test_code_generation_does_not_substitute_per_equation(monkeypatch):
    """The number of ``casadi.substitute`` calls of code generation does not grow with the
    ladder (before: one per assignment, about 4 per stage)."""
    structures = {n: compile_structure(ladder(n), {}) for n in (20, 40)}
    counts = {}
    for n, cs in structures.items():
        count = _count_calls(monkeypatch, ca, "substitute")
        problem = generate_problem(cs)
        counts[n] = count[0]
        monkeypatch.undo()
        assert problem.n_x == n
    assert counts[20] == counts[40] < 10


def test_problem_set_up_does_not_index_per_output(monkeypatch):
    """``DAEProblem`` construction takes the states, derivatives and parameters apart in one
    call each (before: one ``SX.__getitem__`` per state, derivative and parameter)."""
    cs = compile_structure(ladder(30), {})
    problem = generate_problem(cs)
    count = _count_calls(monkeypatch, ca.SX, "__getitem__")
    DAEProblem(t=problem.t, x=problem.x, z=problem.z, p=problem.p, ode=problem.ode,
               alg=problem.alg, x_names=problem.x_names, z_names=problem.z_names,
               p_names=problem.p_names, p_values=problem.p_values, x_start=problem.x_start,
               z_start=problem.z_start, outputs={})
    assert count[0] == 0


def test_outputs_defaults_and_order():
    """Given outputs first, in their order, then each state and its derivative, the
    algebraic variables and the parameters not already named; the values evaluate to the
    given expressions."""
    t, x, z, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("z"), ca.SX.sym("p")
    P = DAEProblem(t=t, x=x, z=z, p=p, ode=ca.vertcat(-p * x[0], x[0] - x[1]),
                   alg=z - x[1], x_names=["a", "b"], z_names=["w"], p_names=["k"],
                   p_values=[2.0], x_start=[0.0, 0.0], z_start=[0.0], outputs={"y": x[0] + z, "b": 3 * x[1], "c": 1.5})
    assert list(P.outputs) == ["y", "b", "c", "a", "der(a)", "der(b)", "w", "k"]
    f = ca.Function("f", [t, x, z, p], list(P.outputs.values()))
    vals = [float(v) for v in f(0.0, [1.0, 2.0], 4.0, 2.0)]
    assert vals == [5.0, 6.0, 1.5, 1.0, -2.0, -1.0, 4.0, 2.0]
    out = P._packed(0.0, [1.0, 2.0], 4.0, 2.0, ca.DM(0, 1))[3]
    assert np.asarray(out).ravel().tolist() == vals


@pytest.mark.parametrize("given, first_bad", [
    ({"ok": "2x", "two": "v2", "none": "empty"}, "two"),
    ({"two": "v2", "none": "empty"}, "two"),
    ({"ok": "2x", "none": "empty"}, "none"),
    ({"ok": "2x", "row": "row2"}, "row")])
def test_non_scalar_output_is_named(given, first_bad):
    """A 2-vector, a row or an empty output among scalar SX outputs is reported by its key,
    also where the sizes add up to one entry per output (2 + 0 entries for 2 outputs)."""
    t, x = ca.SX.sym("t"), ca.SX.sym("x")
    make = {"2x": lambda: 2 * x, "v2": lambda: ca.SX.sym("v", 2), "empty": lambda: ca.SX(0, 1),
            "row2": lambda: ca.SX.sym("r", 1, 2)}
    with pytest.raises(ValueError, match=rf"outputs\['{first_bad}'\] must be scalar"):
        DAEProblem(t=t, x=x, z=ca.SX(0, 1), p=ca.SX(0, 1), ode=-x, alg=ca.SX(0, 1),
                   x_names=["x"], z_names=[], p_names=[], p_values=[], x_start=[0.0],
                   z_start=[], outputs={k: make[v]() for k, v in given.items()})


def test_outputs_are_copies_of_the_given_expressions():
    """Changing a given SX in place after construction does not change the problem's
    output (the values are new objects, as the one-by-one conversion made them)."""
    t, x = ca.SX.sym("t"), ca.SX.sym("x")
    y = 2 * x
    P = DAEProblem(t=t, x=x, z=ca.SX(0, 1), p=ca.SX(0, 1), ode=-x, alg=ca.SX(0, 1),
                   x_names=["x"], z_names=[], p_names=[], p_values=[], x_start=[0.0],
                   z_start=[], outputs={"y": y})
    y[0] = 5.0
    f = ca.Function("f", [x], [P.outputs["y"]])
    assert float(f(3.0)) == 6.0
