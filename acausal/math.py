"""Mathematical operators usable in equations.

Every function accepts CasADi SX expressions and plain numbers. ``abs``, ``sign``, ``min`` and
``max`` are CasADi's ``fabs``/``sign``/``fmin``/``fmax``: continuous-time expressions that never
generate events (a documented deviation from Modelica: their kinks are mild enough for the
integrator). A *relation* (``a < b``, ``a <= b``, ``a > b``, ``a >= b``: CasADi's ``OP_LT`` and
``OP_LE`` nodes) in an equation or an ``if_else`` condition generates a state event, unless it
is under :func:`noEvent` (or :func:`smooth`), which rewrites every relation into its
*relation-free form* (:func:`lt_noevent`, :func:`le_noevent`): the same 0/1 value built from
``sign`` and ``fmax``, which the compiler does not see as a relation. The helpers of
:mod:`acausal.functions`, the stream mixing of connections and ``actualStream`` build their
relations in that form, so they never generate events (Modelica 8.5: relations inside functions
do not).
"""

from __future__ import annotations

import builtins
import math as _pymath
from collections.abc import Callable

import casadi as ca

Expr = ca.SX | float | int

pi = _pymath.pi
e = _pymath.e


def _is_num(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _unary(ca_fn, py_fn):
    def f(x):
        if _is_num(x):
            return py_fn(x)
        return ca_fn(x)

    f.__name__ = py_fn.__name__
    f.__doc__ = f"Elementwise {py_fn.__name__} of an expression or number."
    return f


sqrt = _unary(ca.sqrt, _pymath.sqrt)
exp = _unary(ca.exp, _pymath.exp)
log = _unary(ca.log, _pymath.log)
log10 = _unary(ca.log10, _pymath.log10)
sin = _unary(ca.sin, _pymath.sin)
cos = _unary(ca.cos, _pymath.cos)
tan = _unary(ca.tan, _pymath.tan)
asin = _unary(ca.asin, _pymath.asin)
acos = _unary(ca.acos, _pymath.acos)
atan = _unary(ca.atan, _pymath.atan)
sinh = _unary(ca.sinh, _pymath.sinh)
cosh = _unary(ca.cosh, _pymath.cosh)
tanh = _unary(ca.tanh, _pymath.tanh)
floor = _unary(ca.floor, _pymath.floor)
ceil = _unary(ca.ceil, _pymath.ceil)


def atan2(y: Expr, x: Expr) -> Expr:
    """Four-quadrant arc tangent."""
    if _is_num(y) and _is_num(x):
        return _pymath.atan2(y, x)
    return ca.atan2(y, x)


def abs(x: Expr) -> Expr:  # noqa: A001 - Modelica name
    """Absolute value (continuous, kink at zero)."""
    if _is_num(x):
        return builtins.abs(x)
    return ca.fabs(x)


def sign(x: Expr) -> Expr:
    """Sign function: -1, 0 or 1."""
    if _is_num(x):
        return float((x > 0) - (x < 0))
    return ca.sign(x)


def min(a: Expr, b: Expr) -> Expr:  # noqa: A001 - Modelica name
    """Elementwise minimum of two expressions."""
    if _is_num(a) and _is_num(b):
        return builtins.min(a, b)
    return ca.fmin(a, b)


def max(a: Expr, b: Expr) -> Expr:  # noqa: A001 - Modelica name
    """Elementwise maximum of two expressions."""
    if _is_num(a) and _is_num(b):
        return builtins.max(a, b)
    return ca.fmax(a, b)


def if_else(cond: Expr, a: Expr, b: Expr) -> Expr:
    """``a`` where ``cond`` is true, else ``b`` (both branches evaluated, no event)."""
    if _is_num(cond) or isinstance(cond, bool):
        return a if cond else b
    return ca.if_else(cond, a, b, True)


def lt_noevent(a: Expr, b: Expr) -> Expr:
    """``a < b`` as 1.0/0.0 without a relation node: ``fmax(sign(b - a), 0)``.

    Equal to the relation for every pair of floats (``b - a > 0`` exactly when ``a < b``,
    thanks to gradual underflow), with a zero derivative; the compiler, which finds event
    relations by the CasADi opcodes ``OP_LT``/``OP_LE``, does not see it, so it never
    generates an event. Numbers give a float.
    """
    if _is_num(a) and _is_num(b):
        return float(a < b)
    return ca.fmax(ca.sign(b - a), 0.0)


def le_noevent(a: Expr, b: Expr) -> Expr:
    """``a <= b`` as 1.0/0.0 without a relation node: ``1 - fmax(sign(a - b), 0)``
    (see :func:`lt_noevent`)."""
    if _is_num(a) and _is_num(b):
        return float(a <= b)
    return 1.0 - ca.fmax(ca.sign(a - b), 0.0)


def _has_relation(f: ca.Function) -> bool:
    """Whether the SX function ``f`` evaluates a relation (``OP_LT``/``OP_LE``)."""
    return any(f.instruction_id(k) in (ca.OP_LT, ca.OP_LE) for k in range(f.n_instructions()))


def rewrite_relations(x: ca.SX, build: Callable[[int, ca.SX, ca.SX], ca.SX]) -> ca.SX:
    """``x`` with every relation node ``a < b`` (``OP_LT``) / ``a <= b`` (``OP_LE``) replaced
    by ``build(op, a, b)``; the rest of the expression graph is rebuilt operation by operation
    (shared subexpressions stay shared). ``x`` itself if it has no relation.

    The one walker behind :func:`noEvent` (relation-free forms) and the compiler's event
    pass (condition symbols, :mod:`acausal.compiler.frontend.events`).
    """
    x = ca.SX(x)
    if x.is_smooth():  # CasADi's own walk (C++): no relation, no if_else, no sign
        return x
    if x.is_scalar() and x.op() in (ca.OP_LT, ca.OP_LE) and x.dep(0).is_smooth() \
            and x.dep(1).is_smooth():  # a single relation of smooth operands: no walk
        return build(x.op(), x.dep(0), x.dep(1))
    syms = ca.symvar(x)
    f = ca.Function("relations", syms, [x], {"allow_free": True}) if syms else \
        ca.Function("relations", [], [x])
    if not _has_relation(f):
        return x
    work: dict[int, ca.SX] = {}
    out = [ca.SX(0)] * x.nnz()
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        res = f.instruction_output(k)
        arg = f.instruction_input(k)
        if op == ca.OP_INPUT:
            work[res[0]] = syms[arg[0]]
        elif op == ca.OP_OUTPUT:
            out[res[1]] = work[arg[0]]
        elif op == ca.OP_CONST:
            work[res[0]] = ca.SX(f.instruction_constant(k))
        elif op in (ca.OP_LT, ca.OP_LE):
            work[res[0]] = build(op, work[arg[0]], work[arg[1]])
        elif len(arg) == 1:
            work[res[0]] = ca.SX.unary(op, work[arg[0]])
        else:
            work[res[0]] = ca.SX.binary(op, work[arg[0]], work[arg[1]])
    sp = x.sparsity()
    return ca.SX(sp, ca.vertcat(*out)) if out else ca.SX(sp)


def _noevent_form(op: int, a: ca.SX, b: ca.SX) -> ca.SX:
    return lt_noevent(a, b) if op == ca.OP_LT else le_noevent(a, b)


def relation_free(x: ca.SX) -> ca.SX:
    """``x`` with every relation node replaced by its relation-free form (:func:`lt_noevent`,
    :func:`le_noevent`), see :func:`rewrite_relations`."""
    return rewrite_relations(x, _noevent_form)


def noEvent(x: Expr) -> Expr:  # noqa: N802 - Modelica name
    """Modelica's ``noEvent(expr)``: the relations in ``expr`` generate no events.

    Every relation node of ``expr`` is rewritten into its relation-free form (same value,
    see :func:`relation_free`), so the mark survives any later substitution. Numbers are
    returned unchanged.
    """
    if isinstance(x, (ca.SX, ca.DM)):
        return relation_free(x) if isinstance(x, ca.SX) else x
    return x


def smooth(order: int, x: Expr) -> Expr:
    """Modelica's ``smooth(order, expr)``: a promise that ``expr`` is ``order`` times
    continuously differentiable. Modelica permits evaluating it literally; acausal treats it
    like :func:`noEvent` (its relations generate no events)."""
    return noEvent(x)


def cross(a: ca.SX, b: ca.SX) -> ca.SX:
    """Cross product of two 3-vectors."""
    return ca.cross(ca.SX(a), ca.SX(b))


def dot(a: ca.SX, b: ca.SX) -> ca.SX:
    """Inner product of two vectors."""
    return ca.dot(ca.SX(a), ca.SX(b))


def norm(a: ca.SX) -> ca.SX:
    """Euclidean norm of a vector."""
    return ca.norm_2(ca.SX(a))


def transpose(a: ca.SX) -> ca.SX:
    """Matrix transpose."""
    return ca.SX(a).T


def matmul(a: ca.SX, b: ca.SX) -> ca.SX:
    """Matrix product (also available as ``a @ b``)."""
    return ca.mtimes(ca.SX(a), ca.SX(b))


def skew(a: ca.SX) -> ca.SX:
    """Skew-symmetric matrix of a 3-vector, so that ``skew(a) @ b == cross(a, b)``."""
    a = ca.SX(a)
    return ca.vertcat(
        ca.horzcat(0, -a[2], a[1]),
        ca.horzcat(a[2], 0, -a[0]),
        ca.horzcat(-a[1], a[0], 0),
    )


def vector(*items: Expr) -> ca.SX:
    """Column vector from scalar expressions."""
    return ca.vertcat(*[ca.SX(i) for i in items])


def zeros(n: int, m: int = 1) -> ca.SX:
    """Zero matrix of the given shape."""
    return ca.SX.zeros(n, m)


def identity(n: int) -> ca.SX:
    """Identity matrix."""
    return ca.SX.eye(n)


def sum_(items) -> Expr:
    """Sum of an iterable of expressions (0 for an empty one)."""
    total: Expr = 0
    for i in items:
        total = total + i
    return total


__all__ = [
    "pi", "e", "sqrt", "exp", "log", "log10", "sin", "cos", "tan", "asin", "acos", "atan",
    "atan2", "sinh", "cosh", "tanh", "floor", "ceil", "abs", "sign", "min", "max", "if_else",
    "noEvent", "smooth", "lt_noevent", "le_noevent", "relation_free", "cross", "dot", "norm",
    "transpose", "matmul", "skew", "vector", "zeros", "identity", "sum_",
]
