"""Fixtures shared by several test files.

``_no_resource_warnings``
    for tests that start and stop process pools (the paper sweep scripts).
``ctrl_c``
    presses Ctrl-C (a real SIGINT to this process) through the ``progress`` hook of
    :func:`~acausal.solvers.simulate` and :func:`~acausal.solvers.sweep`, at a set amount of
    finished work instead of after a wall-clock time, so that the interrupt tests do not
    depend on the load of the machine.
"""

from __future__ import annotations

import os
import signal
import threading
import warnings
from collections.abc import Callable, Iterator

import pytest


@pytest.fixture
def _no_resource_warnings() -> Iterator[None]:
    """Let warnings about leaked resources pass instead of failing the test (the suite runs
    with ``filterwarnings = error``): multiprocessing's resource tracker may warn about
    semaphores when a pool shuts down, which says nothing about the code under test.
    Use it with ``pytestmark = pytest.mark.usefixtures("_no_resource_warnings")``."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=ResourceWarning)
        warnings.filterwarnings("ignore", message=r".*resource_tracker", category=UserWarning)
        yield


class CtrlCBar:
    """Stands in for a ``tqdm`` progress bar and presses Ctrl-C in the ``update()`` that
    brings the progress to at least `after` (simulated seconds in ``simulate``, points in
    ``sweep``).

    With ``delay=None`` the SIGINT is sent from within that ``update()``, i.e. between two
    pieces of work; with a delay it is sent that many seconds later from a timer thread,
    which normally lands inside the next integrator call (the path where CasADi turns the
    signal into a failed right-hand side). ``pressed_at`` is the progress when Ctrl-C was
    pressed, ``late`` the updates that came after it (none when the run stops at once).
    """

    def __init__(self, after: float, delay: float | None = None, total: float | None = None
                 ) -> None:
        self.after = after
        self.delay = delay
        self.total = total
        self.n = 0.0
        self.pressed_at: float | None = None
        self.late: list[float] = []
        self.closed = False
        self._timer: threading.Timer | None = None

    def update(self, n: float = 1) -> None:
        self.n += n
        if self.pressed_at is not None:
            self.late.append(n)
            return
        if self.n >= self.after:
            self.pressed_at = self.n
            if self.delay is None:
                os.kill(os.getpid(), signal.SIGINT)
            else:
                self._timer = threading.Timer(self.delay, os.kill, (os.getpid(), signal.SIGINT))
                self._timer.start()

    def close(self) -> None:
        self.closed = True
        self.cancel()

    def cancel(self) -> None:
        """Stop a timer that has not fired yet (a SIGINT after the run would stop pytest)."""
        if self._timer is not None:
            self._timer.cancel()
            self._timer.join()


@pytest.fixture
def ctrl_c(monkeypatch: pytest.MonkeyPatch
           ) -> Iterator[Callable[..., list[CtrlCBar]]]:
    """``ctrl_c(after, delay=None)`` replaces ``tqdm.tqdm`` by :class:`CtrlCBar` (call the
    code under test with ``progress=True``) and returns the list the bars it makes go to."""
    import tqdm

    bars: list[CtrlCBar] = []

    def arm(after: float, delay: float | None = None) -> list[CtrlCBar]:
        def make(*args: object, total: float | None = None, **kwargs: object) -> CtrlCBar:
            bars.append(CtrlCBar(after, delay, total))
            return bars[-1]

        monkeypatch.setattr(tqdm, "tqdm", make)
        return bars

    yield arm
    for bar in bars:
        bar.cancel()
