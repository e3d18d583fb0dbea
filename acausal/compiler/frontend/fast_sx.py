"""Fast CasADi operators, installed while models are elaborated (issue 16, compile speed).

:func:`fast_sx_operators` routes the arithmetic operators of ``casadi.SX`` straight to
``SX.binary`` for SX and number operands (a number as a cached SX constant), and makes
``a == b`` remember its two sides in :data:`EQ_SIDES`, which
:mod:`~acausal.compiler.frontend.collect` reads instead of taking the equation apart with
``dep()``. Elaboration (:mod:`~acausal.compiler.frontend.elaborate`) and the connection
equations (:mod:`~acausal.compiler.frontend.flatten`) build their expressions inside it.
The expressions are those CasADi's own operators build: the same C++ operations on the same
constant nodes.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from typing import Any

import casadi as ca

#: ``id(a == b) -> (a == b, a, b)`` of the equations built with the fast SX operators, a
#: number side as its SX constant: the two sides of a yielded equation without two ``dep()``
#: calls (~2 µs each through SWIG). The entry keeps ``a == b`` alive, so an id found here
#: is that object's; :mod:`~acausal.compiler.frontend.collect` removes the entries it uses,
#: and the last elaboration to leave :func:`fast_sx_operators` clears the rest.
EQ_SIDES: dict[int, tuple[ca.SX, ca.SX, ca.SX]] = {}

_BINARY = {"__add__": (ca.OP_ADD, False), "__radd__": (ca.OP_ADD, True),
           "__sub__": (ca.OP_SUB, False), "__rsub__": (ca.OP_SUB, True),
           "__mul__": (ca.OP_MUL, False), "__rmul__": (ca.OP_MUL, True),
           "__truediv__": (ca.OP_DIV, False), "__rtruediv__": (ca.OP_DIV, True),
           "__eq__": (ca.OP_EQ, False)}


class _FastOperators:
    """How many elaborations use the fast operators now, and the operators they replaced."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.depth = 0
        self.saved: dict[str, Any] = {}


_fast = _FastOperators()


#: ``SX(value)`` of the numbers met as operands (an SX operand is converted by SWIG half as
#: fast as a number: ``SX.binary(op, x, 2.0)`` costs twice ``SX.binary(op, x, two)``; the
#: same constant node results either way). Bounded: cleared when it grows large.
_CONSTANTS: dict[Any, ca.SX] = {}


def _constant(value: float | int) -> ca.SX | None:
    """The cached ``SX(value)`` of a float or a moderate int (None for a huge int, which
    keeps SWIG's own conversion)."""
    c = _CONSTANTS.get(value)
    if c is None:
        if type(value) is int and not -2 ** 53 < value < 2 ** 53:
            return None
        if len(_CONSTANTS) > 10000:
            _CONSTANTS.clear()
        c = _CONSTANTS[value] = ca.SX(value)
    return c


def _operand(other: Any, _sx: type = ca.SX) -> ca.SX | None:
    """``other`` as an SX operand of the fast operators: itself, or the cached constant of
    a number; None for anything else (and huge ints), which the original operator takes."""
    t = type(other)
    if t is _sx:
        return other
    if t is float or t is int:
        return _constant(other)
    return None


def _fast_method(name: str, op: int, swap: bool) -> Any:
    """``SX.<name>`` that calls ``SX.binary(op, ...)`` for SX/float/int operands (a number
    as its cached constant); ``==`` of two SX also remembers its two sides for
    :mod:`~acausal.compiler.frontend.collect` (:data:`EQ_SIDES`), which then needs no
    ``dep()`` to take the equation apart."""
    original = getattr(ca.SX, name)
    # SWIG's own entry point when there is one (ca.SX.binary only forwards to it: one Python
    # frame less per operation)
    binary = getattr(getattr(ca, "_casadi", None), "SX_binary", None) or ca.SX.binary
    operand = _operand

    if op == ca.OP_EQ:
        sides = EQ_SIDES

        def method(self: ca.SX, other: Any) -> Any:
            o = operand(other)
            if o is None:
                return original(self, other)
            res = binary(op, self, o)
            if len(sides) > 200000:
                sides.clear()
            sides[id(res)] = (res, self, o)  # res kept: its id stays unique meanwhile
            return res
    else:
        def method(self: ca.SX, other: Any) -> Any:
            o = operand(other)
            if o is None:
                return original(self, other)
            return binary(op, o, self) if swap else binary(op, self, o)

    method.__name__ = name
    return method


@contextlib.contextmanager
def fast_sx_operators() -> Iterator[None]:
    """Route the arithmetic operators of ``casadi.SX`` straight to ``SX.binary`` while models
    are elaborated.

    SWIG's overload resolution makes ``a + b`` or ``a == b`` on two SX cost about 30 µs, six
    times the operation itself; the equations of a large model are built from hundreds of
    thousands of them. Only SX, float and int operands take the direct route (the same
    C++ operation, with the same results and errors); everything else goes to CasADi's own
    operator.

    Scope: the operators are class attributes of ``casadi.SX``, so while they are installed
    every thread sees them (with the same results). They are installed when the first
    elaboration enters this context and the originals are restored when the last one leaves;
    nothing is installed at import. Re-entrant, and thread-safe: a lock guards the count of
    elaborations inside, so that two threads elaborating at once neither install the fast
    operators twice (saving the fast ones as "originals") nor restore them while the other is
    still inside.
    """
    with _fast.lock:
        if _fast.depth == 0:
            _fast.saved = {}
            for name, (op, swap) in _BINARY.items():
                _fast.saved[name] = ca.SX.__dict__.get(name)  # None: inherited from a base
                setattr(ca.SX, name, _fast_method(name, op, swap))
        _fast.depth += 1
    try:
        yield
    finally:
        with _fast.lock:
            _fast.depth -= 1
            if _fast.depth == 0:
                for name, method in _fast.saved.items():
                    if method is None:
                        delattr(ca.SX, name)
                    else:
                        setattr(ca.SX, name, method)
                _fast.saved = {}
                EQ_SIDES.clear()
