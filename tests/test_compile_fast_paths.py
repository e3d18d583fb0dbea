"""The per-instance fast paths of flattening (issue 16, compile speed) give what the general
paths give.

- the unit check's signatures and symbol units taken from the instance tree
  (:func:`~acausal.compiler.frontend.unit_check.tree_units`) find the same problems as the
  loop over every variable (the check without a tree), on the library's models, the RC
  ladder and models with unit errors in repeated components;
- the declaration plan elaboration keeps per class still sees declarations added in
  ``setup()`` and those of subclasses;
- the scalar fast path of parameter values keeps every check of the declaration
  (finite, min/max, a number);
- source lines of yielded equations (kept per yield statement) are the lines of the
  ``yield`` statements, read from the file here;
- ``der()`` of an expression still follows the chain rule;
- the benchmark runs pymoca through another interpreter (``--pymoca-python``).

Expected values come from the declarations and the source file themselves, or from the
general path the fast one replaces; none is recorded model output.
"""

from __future__ import annotations

import inspect
import sys
import textwrap
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.compiler.frontend.elaborate import elaborate_model
from acausal.compiler.frontend.flatten import flatten
from acausal.compiler.frontend.unit_check import check_units, tree_units
from acausal.errors import ParameterError, UnitError
from acausal.library.electrical import Capacitor, Ground, Resistor
from benchmarks.structural_scaling import ladder


class _BadStage(Model):
    """A stage whose law adds volts to amperes (one unit problem per distinct stage)."""

    v = Variable(unit="V", start=0.0)
    i = Variable(unit="A")

    def equations(self):
        yield self.v == 1.0
        yield self.i == self.v + self.i  # V + A: a dimension error


class _ThreeBad(Model):
    a = _BadStage()
    b = _BadStage()
    c = _BadStage(i={"unit": "V"})  # modified: its own signature, and consistent: v + i in V


def _problems(model: type, overrides: dict | None = None, tree: bool = True) -> list[str]:
    """The unit problems of ``model`` (warn mode, silenced): through the instance tree, or
    (``tree=False``) through the loop over every variable."""
    from acausal.compiler.frontend import flatten as flatten_mod

    seen: list[list[str]] = []
    original = flatten_mod.check_units

    def capture(flat, mode, constants, tree_arg):
        seen.append(original(flat, mode, constants, tree_arg if tree else None))
        return seen[-1]

    flatten_mod.check_units = capture
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            flatten(model, overrides, check_balance=False, units="warn")
    finally:
        flatten_mod.check_units = original
    return seen[0]


def test_repeated_components_are_checked_once_by_their_tree_signature() -> None:
    """a and b are alike (one problem, named at a); c has a modified unit, so its own
    signature; its law is then dimensionally consistent (V + V), so no problem."""
    problems = _problems(_ThreeBad)
    assert len(problems) == 1, problems
    assert " in a " in problems[0] or "in a [" in problems[0], problems
    assert problems == _problems(_ThreeBad, tree=False)
    with pytest.raises(UnitError, match="1 unit problem"):
        ac.compile(_ThreeBad)


def test_tree_signatures_follow_class_units_and_children() -> None:
    """Equal exactly for instances of one class with the same member units and children."""
    el = elaborate_model(_ThreeBad)
    sig = tree_units(el.top).signature
    assert sig["a"] == sig["b"]
    assert sig["a"] != sig["c"]
    assert sig[""] not in (sig["a"], sig["c"])
    el2 = elaborate_model(ladder(4))
    t2 = tree_units(el2.top)
    assert len({t2.signature[f"rs[{k}]"] for k in range(4)}) == 1
    assert len({t2.signature[f"cs[{k}]"] for k in range(4)}) == 1
    assert t2.signature["rs[0]"] != t2.signature["cs[0]"]
    # the pins of a resistor and a capacitor are alike; the connector suffixes are its members
    assert t2.signature["rs[0].p"] == t2.signature["cs[2].n"]
    assert sorted(t2.suffixes["rs[0].p"]) == [".i", ".v"]
    assert {"V", "A", "Ohm", "F"} <= t2.units


@pytest.mark.parametrize("overrides", [None, {"rs[2].i": {"unit": "V"}},
                                       {"cs[1].v": {"unit": "A"}}])
def test_tree_path_finds_what_the_variable_loop_finds_on_the_ladder(overrides) -> None:
    assert _problems(ladder(5), overrides) == _problems(ladder(5), overrides, tree=False)


def test_tree_path_matches_the_variable_loop_on_the_library() -> None:
    """Every complete model of the library: the same problems (none) both ways."""
    from tests.test_units import _library_models

    compared = 0
    for cls in _library_models():
        try:
            a = _problems(cls)
        except Exception:  # partial or needs arguments: not a complete model
            continue
        assert a == _problems(cls, tree=False), cls.__name__
        compared += 1
    assert compared > 30


def test_unparsable_unit_falls_back_to_one_report_per_variable() -> None:
    class Odd(Model):
        x = Variable(unit="furlongs_per_bogon", shape=2, start=0.0)

        def equations(self):
            yield der(self.x[0]) == 0
            yield der(self.x[1]) == 0

    a = _problems(Odd)
    assert a == _problems(Odd, tree=False)
    assert len(a) == 2 and all("furlongs_per_bogon" in p for p in a), a


def test_check_units_without_a_tree_is_the_reference_loop() -> None:
    """check_units(flat) alone (no tree) still works: the variable loop."""
    flat = flatten(ladder(3), units="off")
    assert check_units(flat, "error") == []


# ------------------------------------------------------------------ elaboration plans


def test_declarations_added_in_setup_and_by_subclasses_are_elaborated() -> None:
    class Base(Model):
        k = Parameter(2.0)
        x = Variable(start=1.0)

        def equations(self):
            yield der(self.x) == -self.k * self.x

    class WithExtra(Base):
        def setup(self):
            self.declare("y", Variable(start=0.0))

        def equations(self):
            yield from super().equations()
            yield self.y == 2 * self.x

    class Sub(Base):
        m = Parameter(3.0)

        def equations(self):
            yield der(self.x) == -self.k * self.m * self.x

    class Top(Model):
        b1 = Base()
        e = WithExtra()
        b2 = Base()
        s = Sub()

    flat = flatten(Top)
    names = {v.name for v in flat.variables}
    assert {"b1.x", "e.x", "e.y", "b2.x", "s.x"} <= names
    assert "b1.y" not in names and "b2.y" not in names
    params = {p.name: p.value for p in flat.parameters}
    assert params == {"b1.k": 2.0, "e.k": 2.0, "b2.k": 2.0, "s.k": 2.0, "s.m": 3.0}
    # creation order: parameters, then variables, then components (declaration order)
    order = [v.name for v in flat.variables if v.kind != "derivative"]
    assert order.index("e.x") < order.index("e.y")


@pytest.mark.parametrize("value, match", [
    (float("nan"), "not finite"), (float("inf"), "not finite"), (-1.0, "below its minimum"),
    (11, "above its maximum"), (True, "expected a number"), ("abc", "parameter R"),
])
def test_scalar_parameter_values_are_checked_against_the_declaration(value, match) -> None:
    class P(Model):
        R = Parameter(1.0, min=0.0, max=10.0)
        x = Variable(start=0.0)

        def equations(self):
            yield der(self.x) == -self.R * self.x

    with pytest.raises(ParameterError, match=match):
        flatten(P, {"R": value})
    assert flatten(P, {"R": 10}).parameters[0].value == 10.0
    assert type(flatten(P, {"R": 4}).parameters[0].value) is float


# ------------------------------------------------------------------ source lines, der


class _Lines(Model):
    x = Variable(shape=3, start=0.0)

    def equations(self):
        for k in range(3):
            yield der(self.x[k]) == -self.x[k]  # one yield statement, three equations


class _LinesSub(_Lines):
    y = Variable(start=0.0)

    def equations(self):
        yield from super().equations()
        yield der(self.y) == 1.0


def test_yielded_equations_carry_the_line_of_their_yield_statement() -> None:
    lines, first = inspect.getsourcelines(_Lines.equations)
    want_base = first + next(i for i, t in enumerate(lines) if "yield der(self.x[k])" in t)
    lines2, first2 = inspect.getsourcelines(_LinesSub.equations)
    want_sub = first2 + next(i for i, t in enumerate(lines2) if "yield der(self.y)" in t)
    for _ in range(2):  # the second elaboration reads the kept lines
        flat = flatten(_LinesSub)
        got = [(e.cls, int(e.source.rsplit(":", 1)[1])) for e in flat.equations]
        assert got == [("_Lines", want_base)] * 3 + [("_LinesSub", want_sub)]
        assert all(e.source.startswith(__file__) for e in flat.equations)


def test_der_of_an_expression_is_the_chain_rule() -> None:
    class Chain(Model):
        a = Parameter(2.0)
        x = Variable(start=1.0)
        y = Variable(start=0.0)

        def equations(self):
            yield der(self.x) == -self.x
            yield der(self.a * self.x * self.x) == self.y  # 2 a x der(x)

    flat = flatten(Chain)
    e = flat.equations[1]
    x = flat.variable("x").symbol
    dx = flat.variable("der(x)").symbol
    a = flat.parameter("a").symbol
    f = ca.Function("f", [x, dx, a], [e.lhs])
    assert float(f(3.0, 5.0, 2.0)) == pytest.approx(2 * 2.0 * 3.0 * 5.0)


# ------------------------------------------------------------------ the benchmark


def test_benchmark_runs_pymoca_through_another_interpreter(tmp_path: Path, monkeypatch) -> None:
    """A stand-in pymoca package on the other interpreter's path: the benchmark gets the
    time measured there (the stand-in sleeps 0.05 s per compile, the minimum of the repeats
    is kept), passes the Modelica text, asks for a parse that bypasses pymoca's cache, and
    refuses a model without the ladder's N states."""
    pkg = tmp_path / "pymoca"
    (pkg / "backends" / "casadi").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "backends" / "__init__.py").write_text("")
    (pkg / "backends" / "casadi" / "__init__.py").write_text("")
    (pkg / "parser.py").write_text("def parse(src, bypass_cache=False):\n"
                                   "    assert 'model Ladder' in src and bypass_cache\n"
                                   "    return src\n")
    (pkg / "backends" / "casadi" / "generator.py").write_text(textwrap.dedent("""
        import time, types
        def generate(tree, name):
            assert name == "Ladder" and "connect(r2.n, c2.p)" in tree
            time.sleep(0.05)
            return types.SimpleNamespace(states=["x"] * tree.count(" Capacitor c"))
    """))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    try:
        import compile_scaling
    finally:
        sys.path.pop(0)
    t = compile_scaling.pymoca_time(3, sys.executable, repeat=2)
    assert t is not None and 0.05 <= t < 5.0
    assert compile_scaling.pymoca_time(3, str(tmp_path / "no-such-python")) is None
    (pkg / "backends" / "casadi" / "generator.py").write_text(
        "import types\ndef generate(tree, name):\n    return types.SimpleNamespace(states=[])\n")
    assert compile_scaling.pymoca_time(3, sys.executable) is None


def test_benchmark_gives_pymoca_the_same_ladder() -> None:
    """The Modelica text pymoca compiles has the components and connections of
    ``structural_scaling.ladder``: one resistor and one capacitor per stage, and the same
    number of ``connect`` statements (counted on the acausal model's connection sets: every
    stage joins its resistor's n, its capacitor's p and the next resistor's p, and the
    capacitor's n with the ground)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    try:
        import compile_scaling
    finally:
        sys.path.pop(0)
    n = 7
    text = compile_scaling._modelica_ladder(n)
    assert text.count(" Resistor r") == n and text.count(" Capacitor c") == n
    model = ladder(n)
    top = elaborate_model(model).top
    calls = []
    original = ac.connect
    try:
        ac.connect = lambda a, b: calls.append((str(a), str(b)))
        model.equations(top)
    finally:
        ac.connect = original
    assert text.count("connect(") == len(calls) == 3 * n + 1
    assert ("<Pin rs[2].n>", "<Pin cs[2].p>") in calls and "connect(r2.n, c2.p)" in text


def test_rc_ladder_components_used() -> None:
    """The ladder is built from the library's Resistor/Capacitor/Ground (what the
    signatures above assume)."""
    el = elaborate_model(ladder(2))
    kinds = {type(c) for c in el.top._children}
    assert {Resistor, Capacitor, Ground} <= kinds


def test_non_smooth_rows_are_those_a_per_row_test_finds() -> None:
    """The event pass bisects the residual column; the rows it finds are exactly those the
    per-equation test finds (relations at known rows, none, all)."""
    from acausal.compiler.frontend.events import _non_smooth_rows

    x = ca.SX.sym("x", 300)
    for every in (0, 1, 7, 97, 301):
        rows = [ca.if_else(x[k] < 1, x[k], 2 * x[k]) if every and k % every == 3 % every
                else x[k] * 2 + 1 for k in range(300)]
        col = ca.vertcat(*rows)
        want = [k for k in range(300) if not col[k].is_smooth()]
        assert _non_smooth_rows(col) == want
        assert (len(want) > 0) == (every != 0)


def test_relations_of_a_large_model_still_become_conditions() -> None:
    """One relation among many smooth equations: found and turned into a condition."""

    class Relay(Model):
        x = Variable(start=0.0)
        y = Variable(start=0.0)

        def equations(self):
            yield der(self.x) == 1.0
            yield self.y == ac.math.if_else(self.x < 0.5, 0.0, 1.0)

    class Many(Model):
        rs = Relay[40]

    from acausal.compiler.frontend.events import conditions_of_relations

    flat = conditions_of_relations(flatten(Many))
    assert len(flat.conditions) == 40
    assert sorted({c.component for c in flat.conditions}) == sorted(f"rs[{k}]" for k in range(40))


def test_local_balance_counts_declared_inputs_of_components() -> None:
    """Modelica's rule, counted by hand: a block with an Input vector u (2) and a state x
    has 1 equation for 1 unknown (x); its parent determines u with 2 equations."""

    class Block(Model):
        u = ac.Input(shape=2)
        x = Variable(start=0.0)

        def equations(self):
            yield der(self.x) == self.u[0] - self.u[1] - self.x

    class Top(Model):
        b = Block()
        c = Block(u={"start": 1.0})  # modified: still an Input as declared

        def equations(self):
            yield self.b.u[0] == 1.0
            yield self.b.u[1] == 0.5
            yield self.c.u[0] == 2.0
            yield self.c.u[1] == 0.0

    flat = flatten(Top)
    rows = {b["component"]: b for b in flat.balance}
    for name in ("b", "c"):
        assert (rows[name]["n_equations"], rows[name]["n_unknowns"]) == (1, 1)
    assert (rows[""]["n_equations"], rows[""]["n_unknowns"]) == (4, 4)


def _casadi_pattern(R: ca.SX, U: ca.SX) -> tuple[list[int], list[int]]:
    sp = ca.jacobian_sparsity(R, U).T
    return list(sp.colind()), list(sp.row())


@pytest.mark.parametrize("model", ["ladder", "oscillation"])
def test_split_incidence_is_casadis_pattern(model: str, monkeypatch) -> None:
    """The incidence computed in two parts (dense rows apart) is CasADi's own pattern of
    the whole column, on the ladder (a dense ground row and column) and on the two-valve
    case (long medium expressions)."""
    from acausal.compiler.symbolic import linear

    if model == "ladder":
        flat = flatten(ladder(300))
    else:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
        try:
            from oscillation_test_case import OscillationTestCase
        finally:
            sys.path.pop(0)
        flat = flatten(OscillationTestCase)
    R = flat.residuals()
    U = ca.vertcat(*[v.symbol for v in flat.variables])
    want = _casadi_pattern(R, U)
    monkeypatch.setattr(linear, "_SPLIT_ROWS", 10)
    indptr, cols = linear.sparsity(R, U)
    assert (indptr.tolist(), cols.tolist()) == want
    assert max(np.diff(indptr)) > 16 or model != "ladder"  # the dense row was there
