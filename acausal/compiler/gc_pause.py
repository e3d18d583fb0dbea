"""``gc_paused``: run a compiler pass with the cyclic garbage collector paused."""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable
from typing import ParamSpec, TypeVar

_P = ParamSpec("_P")
_R = TypeVar("_R")

#: Net count of new tracked objects of a paused pass from which its survivors are moved to
#: the collector's oldest generation when it ends (see :func:`gc_paused`).
PROMOTE_AFTER = 100_000


def gc_paused(func: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run ``func`` with the cyclic garbage collector paused (restored afterwards).

    The passes allocate millions of small lists that are never part of reference cycles;
    CPython's generational collector would otherwise rescan them repeatedly, which doubles
    the run time of BLT sorting and tearing at 10^5 equations.  Reference counting still
    frees memory as usual.

    When the pass leaves many new objects alive (a flat system, a causal plan: 1.4 million
    at 10^4 ladder stages), they are moved straight to the oldest generation
    (``gc.freeze(); gc.unfreeze()``, two list splices). Otherwise the collector would scan
    them all once as young and once as middle-aged objects right after the pass, for
    nothing (they are long-lived; 1.3 s of a 10-s compile at 10^4 stages); in the oldest
    generation they are scanned, and their garbage collected, by full collections only, as
    any long-lived data. Not after a pass that raised: what it leaves is garbage.
    """

    @functools.wraps(func)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        was_enabled = gc.isenabled()
        gc.disable()
        try:
            out = func(*args, **kwargs)
        except BaseException:
            if was_enabled:  # what a failed pass leaves is garbage: collected as usual
                gc.enable()
            raise
        if was_enabled:
            if gc.get_count()[0] > PROMOTE_AFTER:
                gc.freeze()
                gc.unfreeze()
            gc.enable()
        return out

    return wrapper
