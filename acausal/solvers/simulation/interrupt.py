"""The Ctrl-C watch of a simulation.

CasADi integrators run in C++: a SIGINT inside them becomes a generic "right-hand side
failed" unless Python notices it. :class:`InterruptWatch` records that a Ctrl-C came, so
that the driver can return the finished part of the run as an interrupted
:class:`~acausal.solvers.Result` instead of reporting a solver failure.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

__all__ = ["InterruptWatch"]


try:  # the C function: signal.signal wraps it in enum conversions costing ~40 us a call
    from _signal import signal as _raw_signal
except ImportError:  # pragma: no cover - other Python implementations
    _raw_signal = signal.signal


class InterruptWatch:
    """Remember a Ctrl-C while it is active (main thread only).

    CasADi turns a SIGINT inside its C++ callbacks into a generic "right-hand side failed";
    this handler records that the signal came, then behaves like the previous handler (by
    default: raise KeyboardInterrupt), which is what makes CasADi abort. With
    ``raise_now=False`` (solvers stepped in Python) it only records it, and the stepping loop
    stops after the current step: an exception raised at an arbitrary point, e.g. inside a
    conversion that numpy's C code calls back, would come out as a SystemError.
    """

    def __init__(self, raise_now: bool = True) -> None:
        self.hit = False
        self.raise_now = raise_now
        self._previous: Any = None

    def __enter__(self) -> InterruptWatch:
        if threading.current_thread() is threading.main_thread():
            try:
                self._previous = _raw_signal(signal.SIGINT, self._handler)
            except ValueError:  # pragma: no cover - not in the main interpreter
                self._previous = None
        return self

    def _handler(self, signum: int, frame: Any) -> None:
        self.hit = True
        if not self.raise_now:
            return
        if callable(self._previous) and self._previous is not signal.default_int_handler:
            self._previous(signum, frame)
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt if a Ctrl-C came (for loops stepping in Python)."""
        if self.hit:
            raise KeyboardInterrupt

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            _raw_signal(signal.SIGINT, self._previous)
