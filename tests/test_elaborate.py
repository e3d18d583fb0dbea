"""Elaboration as a compiler pass: the recorder of the language, the elaboration result, and
the fast CasADi operators scoped to elaboration (thread-safe, restored afterwards)."""

from __future__ import annotations

import threading

import casadi as ca
import pytest

import acausal as ac
from acausal.compiler.frontend.elaborate import elaborate_model, fast_sx_operators
from acausal.errors import ModelDefinitionError
from acausal.lang import Model, Parameter, Recorder, Variable, der, recording
from acausal.library.demos import RC

_OPS = ("__add__", "__radd__", "__sub__", "__rsub__", "__mul__", "__rmul__", "__truediv__",
        "__rtruediv__", "__eq__")


def _sx_operators() -> dict[str, object]:
    return {n: ca.SX.__dict__.get(n) for n in _OPS}


def test_recording_makes_the_operators_usable_outside_a_compiler_run():
    x = ca.SX.sym("x")
    rec = Recorder()
    rec.register("x", x, {"role": "variable", "component": "", "decl": None})
    with recording(rec) as active:
        assert active is rec
        dx = der(3 * x)
    assert str(dx) == "(3*der(x))"
    assert list(rec.derivatives) == ["x"] and "der(x)" in rec.by_name
    with pytest.raises(ModelDefinitionError, match="can only be used inside a model's"):
        der(x)


def test_active_recorder_is_per_thread():
    # a recorder entered in one thread is not seen by another
    x = ca.SX.sym("x")
    rec = Recorder()
    rec.register("x", x, {"role": "variable", "component": "", "decl": None})
    errors: list[str] = []

    def other() -> None:
        try:
            der(x)
        except ModelDefinitionError as exc:
            errors.append(str(exc))

    with recording(rec):
        t = threading.Thread(target=other)
        t.start()
        t.join()
    assert len(errors) == 1 and "can only be used inside" in errors[0]


def test_elaborate_model_returns_the_tree_the_symbols_and_each_models_equations():
    class Decay(Model):
        k = Parameter(2.0)
        x = Variable(start=1.0, fixed=True)

        def equations(self):
            yield der(self.x) == -self.k * self.x

    el = elaborate_model(Decay)
    assert el.top._path == "" and el.per_component == {"": 1}
    assert [str(e.lhs) for e in el.equations] == ["der(x)"]
    assert set(el.recorder.by_name) == {"k", "x", "der(x)"}


def test_fast_operators_are_installed_only_while_elaborating():
    original = _sx_operators()
    ac.flatten(RC)
    assert _sx_operators() == original
    with fast_sx_operators():
        with fast_sx_operators():  # re-entrant
            assert ca.SX.__dict__.get("__add__") is not original["__add__"]
        assert ca.SX.__dict__.get("__add__") is not original["__add__"]
    assert _sx_operators() == original


def test_threads_flattening_at_once_get_the_same_result_and_restore_the_operators():
    original = _sx_operators()
    expected = str(ac.flatten(RC))
    results: list[str] = []
    failures: list[BaseException] = []
    start = threading.Barrier(4)

    def work() -> None:
        try:
            start.wait()
            for _ in range(5):
                results.append(str(ac.flatten(RC)))
        except BaseException as exc:  # noqa: BLE001 - reported below
            failures.append(exc)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not failures
    assert results == [expected] * 20
    assert _sx_operators() == original
