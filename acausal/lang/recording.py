"""Recording: where ``der()``, ``connect()``, ``inStream()``, ``actualStream()`` and the
event operators (``pre()``, ``initial()``, ``sample()``, ...) put what they create.

The operators of the language do not compute anything on their own: ``der(x)`` needs the
symbol ``der(x)`` of *this* model, ``connect(a, b)`` must be remembered until the connection
equations are generated. A :class:`Recorder` holds that state for one elaboration: the
registry of every symbol by its dotted name, the derivative and ``inStream`` symbols created
so far, the ``connect()`` statements (:class:`Connection`), and the component whose equations
are being evaluated.

The operators write to the *active* recorder, the innermost one entered with
:func:`recording`. The stack of active recorders is per thread, so two threads elaborating two
models at the same time each see their own.

Example (what :func:`acausal.flatten` does around a model's ``equations()``)::

    rec = Recorder()
    with recording(rec):
        ...  # der(), connect(), inStream() write to rec
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca

from acausal.errors import ModelDefinitionError

if TYPE_CHECKING:
    from acausal.lang.components import Component, Connector


@dataclass
class Connection:
    """One ``connect(a, b)`` statement, recorded with the level and source line."""

    a: Connector
    b: Connector
    level: str
    source: str


class Recorder:
    """State of one elaboration: the symbol registry and what the operators recorded.

    Attributes
    ----------
    by_name : dict
        Every symbol of the model by its dotted name, with what elaboration knows of it
        (``role``: parameter, bound_parameter, variable, derivative or instream; its
        component, declaration, source line, value or start).
    derivatives : dict
        ``der()`` symbols created so far, by the name of the differentiated variable.
    instreams : dict
        ``inStream()`` symbols created so far, by the name of the stream variable.
    connections : list of Connection
        The ``connect()`` statements, in the order they were executed.
    current : Component or None
        The component whose ``equations()`` are being evaluated (``connect()`` checks its
        arguments against it).
    discrete : set of str
        Names of the discrete variables (role ``discrete``).
    pres : dict
        ``pre()`` symbols created so far, by the name of the variable (role ``pre``).
    flags : dict
        The event flags created so far (``initial()``, ``terminal()``, ``sample()``) by name:
        their symbol (role ``flag``), kind, and for samples start and interval.
    """

    def __init__(self) -> None:
        self.by_name: dict[str, dict[str, Any]] = {}
        self.derivatives: dict[str, ca.SX] = {}
        self.instreams: dict[str, ca.SX] = {}
        self.connections: list[Connection] = []
        self.current: Component | None = None
        self.pres: dict[str, ca.SX] = {}
        self.discrete: set[str] = set()
        self.flags: dict[str, dict[str, Any]] = {}
        #: The instances of partial classes met while elaborating (an error once the tree
        #: exists, if one is a model).
        self.partial_instances: list[Component] = []
        #: Every instance elaborated, in the order they were created (depth first, in
        #: declaration order).
        self.instances: list[Component] = []

    def register(self, name: str, sym: ca.SX, info: dict[str, Any]) -> None:
        """Add the symbol ``sym`` called ``name``; a name can be registered only once."""
        if name in self.by_name:
            raise ModelDefinitionError(f"duplicate name {name!r}")
        info["symbol"] = sym
        self.by_name[name] = info


class _ActiveRecorders(threading.local):
    """The per-thread stack of recorders entered with :func:`recording`."""

    def __init__(self) -> None:
        self.stack: list[Recorder] = []


_active = _ActiveRecorders()


@contextlib.contextmanager
def recording(recorder: Recorder) -> Iterator[Recorder]:
    """Make ``recorder`` the active recorder of this thread inside the ``with`` block.

    Re-entrant: entering the same or another recorder again nests, and leaving restores the
    previous one.
    """
    stack = _active.stack
    stack.append(recorder)
    try:
        yield recorder
    finally:
        stack.pop()


def active_recorder() -> Recorder:
    """The innermost recorder entered with :func:`recording` in this thread.

    Raises :class:`~acausal.errors.ModelDefinitionError` outside of one: the operators are
    meaningful only while a model is elaborated.
    """
    stack = _active.stack
    if not stack:
        raise ModelDefinitionError(
            "der(), connect(), inStream() and actualStream() can only be used inside a "
            "model's equations() while it is flattened (acausal.flatten / acausal.compile)")
    return stack[-1]
