"""``gc_paused``: run a compiler pass with the cyclic garbage collector paused."""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable
from typing import ParamSpec, TypeVar

_P = ParamSpec("_P")
_R = TypeVar("_R")


def gc_paused(func: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run ``func`` with the cyclic garbage collector paused (restored afterwards).

    The passes allocate millions of small lists that are never part of reference cycles;
    CPython's generational collector would otherwise rescan them repeatedly, which doubles
    the run time of BLT sorting and tearing at 10^5 equations.  Reference counting still
    frees memory as usual.
    """

    @functools.wraps(func)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        was_enabled = gc.isenabled()
        gc.disable()
        try:
            return func(*args, **kwargs)
        finally:
            if was_enabled:
                gc.enable()

    return wrapper
