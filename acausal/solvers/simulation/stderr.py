"""Per-thread capture of what CasADi writes to ``sys.stderr``.

SUNDIALS says where an integrator stopped ("At t = ...") only in a message that CasADi
prints to ``sys.stderr``. :func:`capture_stderr` collects that text for the calling thread
alone, so that simulations on several threads do not mix their messages, and
:func:`pass_on` writes the text of a successful call on without SUNDIALS's repetitive
"t + h = t" warnings (:data:`NOISE`).
"""

from __future__ import annotations

import contextlib
import io
import re
import sys
import threading
from typing import Any

__all__ = ["ThreadStderr", "capture_stderr", "NOISE", "pass_on"]


class ThreadStderr:
    """A stand-in for sys.stderr that sends the writes of registered threads to their own
    buffers and everything else to the stream it replaced.

    CasADi prints SUNDIALS's messages through ``sys.stderr`` of the calling thread's
    interpreter, and sys.stderr is global: swapping it per call (``redirect_stderr``) would
    race with other threads. One shared proxy with per-thread buffers does not.
    """

    def __init__(self, target: Any) -> None:
        self.target = target
        self.buffers: dict[int, io.StringIO] = {}

    def write(self, text: str) -> int:
        buf = self.buffers.get(threading.get_ident())
        return (buf if buf is not None else self.target).write(text)

    def flush(self) -> None:
        if threading.get_ident() not in self.buffers:
            self.target.flush()

    def __getattr__(self, name: str) -> Any:  # encoding, isatty, fileno ... of the target
        return getattr(self.target, name)


_STDERR_LOCK = threading.Lock()


@contextlib.contextmanager
def capture_stderr(buffer: io.StringIO) -> Any:
    """Collect what the current thread writes to sys.stderr in `buffer` (other threads'
    output goes on to the real stderr), on any thread."""
    with _STDERR_LOCK:
        proxy = sys.stderr
        if not isinstance(proxy, ThreadStderr):
            proxy = ThreadStderr(sys.stderr)
            sys.stderr = proxy
        me = threading.get_ident()
        outer = proxy.buffers.get(me)
        proxy.buffers[me] = buffer
    try:
        yield buffer
    finally:
        with _STDERR_LOCK:
            if outer is not None:
                proxy.buffers[me] = outer
            else:
                proxy.buffers.pop(me, None)
            if not proxy.buffers and sys.stderr is proxy:
                sys.stderr = proxy.target


NOISE = re.compile(r"^(Internal t = .* are such that t \+ h = t|The above warning has been "
                    r"issued mxhnil times)")


def pass_on(text: str) -> None:
    """Write captured solver output to stderr, without SUNDIALS's "t + h = t" warnings."""
    kept = [ln for ln in text.splitlines(keepends=True) if not NOISE.match(ln)]
    if kept:
        sys.stderr.write("".join(kept))
