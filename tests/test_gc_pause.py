"""gc_paused: the collector is paused during a pass and restored after; the survivors of a
pass that allocated many objects go to the oldest generation, where full collections still
free their garbage; a pass that raised promotes nothing. Checked with CPython's own view of
its generations (gc.get_objects(generation=...))."""

from __future__ import annotations

import gc
import weakref

import pytest

from acausal.compiler import gc_pause
from acausal.compiler.gc_pause import gc_paused


class _Node:
    def __init__(self) -> None:
        self.other: _Node | None = None


def _in_generation(obj: object, generation: int) -> bool:
    return any(o is obj for o in gc.get_objects(generation=generation))


@pytest.fixture(autouse=True)
def _gc_enabled():
    was = gc.isenabled()
    gc.enable()
    yield
    if not was:
        gc.disable()


def test_a_large_pass_leaves_its_survivors_in_the_oldest_generation() -> None:
    @gc_paused
    def big_pass() -> list[list[int]]:
        assert not gc.isenabled()
        return [[k] for k in range(gc_pause.PROMOTE_AFTER + 10)]

    out = big_pass()
    assert gc.isenabled()
    assert gc.get_count()[0] < 1000  # no young generation left to scan
    assert _in_generation(out[-1], 2) and not _in_generation(out[-1], 0)


def test_a_small_pass_promotes_nothing() -> None:
    @gc_paused
    def small_pass() -> list[int]:
        return [1, 2, 3]

    out = small_pass()
    assert gc.isenabled() and not _in_generation(out, 2)


def test_garbage_among_promoted_objects_is_freed_by_a_full_collection() -> None:
    @gc_paused
    def big_pass_with_a_cycle() -> tuple[list[list[int]], _Node]:
        a, b = _Node(), _Node()
        a.other, b.other = b, a
        return [[k] for k in range(gc_pause.PROMOTE_AFTER + 10)], a

    out, a = big_pass_with_a_cycle()
    assert _in_generation(a, 2)
    ref = weakref.ref(a)
    del a, out
    assert ref() is not None  # a cycle: reference counting alone does not free it
    gc.collect()
    assert ref() is None


def test_a_pass_that_raised_promotes_nothing_and_restores_the_collector() -> None:
    kept: list[list[list[int]]] = []

    @gc_paused
    def failing_pass() -> None:
        kept.append([[k] for k in range(gc_pause.PROMOTE_AFTER + 10)])
        raise ValueError("bad model")

    with pytest.raises(ValueError, match="bad model"):
        failing_pass()
    assert gc.isenabled()
    assert not _in_generation(kept[0][-1], 2)


def test_a_pass_called_with_the_collector_off_leaves_it_off_and_promotes_nothing() -> None:
    @gc_paused
    def big_pass() -> list[list[int]]:
        return [[k] for k in range(gc_pause.PROMOTE_AFTER + 10)]

    gc.disable()
    try:
        out = big_pass()
        assert not gc.isenabled()
        assert not _in_generation(out[-1], 2)
    finally:
        gc.enable()
