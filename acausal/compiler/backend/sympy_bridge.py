"""CasADi SX expressions as sympy expressions, through CasADi's own evaluation algorithm.

The translation reads CasADi's own evaluation algorithm of the expressions (a
``casadi.Function`` built over them lists one instruction per operation, in an order where
every operand comes first) and applies the sympy counterpart of each operation, so shared
subexpressions are translated once and the result means exactly what CasADi evaluates. An
operation without a counterpart here raises :class:`NotImplementedError` naming the CasADi
opcode: never a silently different expression.

Two value worlds meet in an expression: CasADi treats a comparison as the number 1 or 0,
sympy as a truth value. A comparison stays a sympy ``Boolean`` while it is used as a
condition (``if_else``, ``and``, ``not``) and becomes ``Piecewise((1, c), (0, True))`` where
it is used as a number; a number used as a condition becomes ``Ne(x, 0)``, CasADi's reading.
``if_else(c, a, b)``, which CasADi stores as ``if_else_zero(c, a) + if_else_zero(!c, b)``, is
folded back into one ``Piecewise((a, c), (b, True))``.

:func:`to_sympy_shared` also names the subexpressions the CasADi graph shares (``@1``,
``@2``, as CasADi prints them), so that people read a repeated density once.

Symbols are named exactly as the flat system names them (``valve1.port_a.p``, ``der(x)``,
``inStream(h)``), with ``real=True``; :mod:`acausal.compiler.backend.latex` sets them in
LaTeX.

``fmod`` and ``copysign`` have no exact sympy counterpart and stay named functions (undefined
sympy functions); :data:`NUMPY_FUNCTIONS` gives their numpy implementations for
:func:`sympy.lambdify`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp

__all__ = ["NUMPY_FUNCTIONS", "OPCODE_NAMES", "lambdify_modules", "to_sympy", "to_sympy_shared"]

#: CasADi opcode number -> its ``OP_`` name, for messages.
OPCODE_NAMES: dict[int, str] = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}

fmod = sp.Function("fmod")
copysign = sp.Function("copysign")

#: numpy implementations of the named functions the translation leaves undefined in sympy.
NUMPY_FUNCTIONS: dict[str, Any] = {"fmod": np.fmod, "copysign": np.copysign}


def lambdify_modules() -> list[Any]:
    """``modules`` argument for :func:`sympy.lambdify` that evaluates every translated
    expression the way CasADi does (named functions first, then scipy for ``erf``, numpy)."""
    return [NUMPY_FUNCTIONS, "scipy", "numpy"]


# -- numbers and truth values -------------------------------------------------------------

_PI_MULTIPLES = {k * math.pi: k for k in (1, 2, 4, 0.5, 0.25)}


def _const(v: float) -> sp.Expr:
    """A CasADi constant: an exact integer when it is one (``2`` not ``2.0``), ``pi`` (or
    2, 4, 1/2, 1/4 times it) when it is that double exactly, else a Float."""
    if np.isfinite(v) and float(v).is_integer() and abs(v) < 1e15:
        return sp.Integer(int(v))
    k = _PI_MULTIPLES.get(abs(v))
    if k is not None:
        return sp.Rational(k) * sp.pi * (1 if v > 0 else -1)
    if np.isnan(v):
        return sp.nan
    if np.isinf(v):
        return sp.oo if v > 0 else -sp.oo
    return sp.Float(float(v))


_TRUTH = (sp.core.relational.Relational, sp.logic.boolalg.BooleanFunction,
          sp.logic.boolalg.BooleanAtom)   # not Boolean itself: every Symbol is one


def _num(v: Any) -> sp.Expr:
    """``v`` as a number: a truth value becomes 1 or 0, as CasADi computes it."""
    if isinstance(v, _TRUTH):
        if v is sp.true:
            return sp.Integer(1)
        if v is sp.false:
            return sp.Integer(0)
        return sp.Piecewise((1, v), (0, True), evaluate=False)
    return v


def _cond(v: Any) -> Any:
    """``v`` as a truth value: a number is true when it is nonzero, as CasADi reads it."""
    if isinstance(v, _TRUTH):
        return v
    return sp.Ne(v, 0, evaluate=False)


def _if_else_zero(c: Any, a: Any) -> sp.Expr:
    c = _cond(c)
    if c is sp.true:
        return _num(a)
    if c is sp.false:
        return sp.Integer(0)
    return sp.Piecewise((_num(a), c), (0, True), evaluate=False)


def _half(p: Any) -> tuple[Any, Any] | None:
    """(value, condition) of ``Piecewise((value, condition), (0, True))``, else None."""
    if isinstance(p, sp.Piecewise) and len(p.args) == 2 and p.args[1].cond is sp.true \
            and p.args[1].expr == 0:
        return p.args[0].expr, p.args[0].cond
    return None


def _fold_if_else(a: Any, b: Any) -> sp.Expr | None:
    """``if_else_zero(c, x) + if_else_zero(!c, y)`` as one ``Piecewise``, else None."""
    ha, hb = _half(a), _half(b)
    if ha is not None and hb is not None:
        (x, c), (y, d) = ha, hb
        if d == sp.Not(c):
            return sp.Piecewise((x, c), (y, True), evaluate=False)
        if c == sp.Not(d):
            return sp.Piecewise((y, d), (x, True), evaluate=False)
    return None


def _operations(ev: bool) -> tuple[dict[int, Any], dict[int, Any]]:
    """The unary and binary operations, evaluated by sympy's rules (``ev``) or kept as
    CasADi wrote them. Functions whose evaluation asks sympy's assumption system about
    their arguments (``Abs``, ``sign``, ``Min``, ``Max``, comparisons, ``Piecewise``) are
    never evaluated: on the long expressions of a flux function that costs seconds and
    simplifies nothing a reader needs."""

    def fn(f: Any) -> Any:
        return lambda *args: f(*map(_num, args), evaluate=ev)

    def add(a: Any, b: Any) -> sp.Expr:
        a, b = _num(a), _num(b)
        folded = _fold_if_else(a, b)
        if folded is not None:
            return folded
        if ev:
            return sp.Add(a, b)
        # as written: one flat sum (no brackets around its first terms), in CasADi's order
        return sp.Add(*sp.Add.make_args(a), *sp.Add.make_args(b), evaluate=False)

    def mul(a: Any, b: Any) -> sp.Expr:
        if ev:
            return sp.Mul(a, b)
        # as written, with neighbouring equal factors as a power (CasADi's x**3 is x*sq(x))
        factors: list[Any] = []
        for x in (*sp.Mul.make_args(a), *sp.Mul.make_args(b)):
            if factors:
                y = factors[-1]
                base, n = (y.base, y.exp) if isinstance(y, sp.Pow) else (y, sp.Integer(1))
                if n.is_Integer and n > 0 and base == x and not x.is_Number:
                    factors[-1] = sp.Pow(x, n + 1, evaluate=False)
                    continue
            factors.append(x)
        if len(factors) == 1:
            return factors[0]
        return sp.Mul(*factors, evaluate=False)

    def neg(a: Any) -> sp.Expr:
        return sp.Mul(sp.S.NegativeOne, a, evaluate=ev)

    def power(a: Any, b: Any) -> sp.Expr:
        return sp.Pow(a, b, evaluate=ev)

    def never(f: Any) -> Any:
        return lambda *args: f(*map(_num, args), evaluate=False)

    unary: dict[int, Any] = {
        ca.OP_ASSIGN: lambda a: a,
        ca.OP_NEG: lambda a: neg(_num(a)),
        ca.OP_SQ: lambda a: power(_num(a), sp.Integer(2)),
        ca.OP_TWICE: lambda a: mul(sp.Integer(2), _num(a)),
        ca.OP_INV: lambda a: power(_num(a), sp.S.NegativeOne),
        ca.OP_SQRT: lambda a: power(_num(a), sp.S.Half),
        ca.OP_EXP: fn(sp.exp),
        ca.OP_LOG: fn(sp.log),
        ca.OP_SIN: fn(sp.sin),
        ca.OP_COS: fn(sp.cos),
        ca.OP_TAN: fn(sp.tan),
        ca.OP_ASIN: fn(sp.asin),
        ca.OP_ACOS: fn(sp.acos),
        ca.OP_ATAN: fn(sp.atan),
        ca.OP_SINH: fn(sp.sinh),
        ca.OP_COSH: fn(sp.cosh),
        ca.OP_TANH: fn(sp.tanh),
        ca.OP_ASINH: fn(sp.asinh),
        ca.OP_ACOSH: fn(sp.acosh),
        ca.OP_ATANH: fn(sp.atanh),
        ca.OP_FLOOR: fn(sp.floor),
        ca.OP_CEIL: fn(sp.ceiling),
        ca.OP_ERF: fn(sp.erf),
        ca.OP_ERFINV: fn(sp.erfinv),
        ca.OP_FABS: never(sp.Abs),
        ca.OP_SIGN: never(sp.sign),
        ca.OP_LOG1P: lambda a: sp.log(add(sp.Integer(1), a), evaluate=ev),
        ca.OP_EXPM1: lambda a: add(sp.exp(_num(a), evaluate=ev), sp.S.NegativeOne),
        ca.OP_NOT: lambda a: sp.Not(_cond(a)),
    }
    binary: dict[int, Any] = {
        ca.OP_ADD: add,
        ca.OP_SUB: lambda a, b: add(a, neg(_num(b))),
        ca.OP_MUL: lambda a, b: mul(_num(a), _num(b)),
        ca.OP_DIV: lambda a, b: mul(_num(a), power(_num(b), sp.S.NegativeOne)),
        ca.OP_POW: lambda a, b: power(_num(a), _num(b)),
        ca.OP_CONSTPOW: lambda a, b: power(_num(a), _num(b)),
        ca.OP_ATAN2: fn(sp.atan2),
        ca.OP_HYPOT: lambda a, b: power(add(power(_num(a), sp.Integer(2)),
                                            power(_num(b), sp.Integer(2))), sp.S.Half),
        ca.OP_FMIN: never(sp.Min),
        ca.OP_FMAX: never(sp.Max),
        ca.OP_FMOD: fn(fmod),
        ca.OP_COPYSIGN: fn(copysign),
        ca.OP_LT: never(sp.Lt),
        ca.OP_LE: never(sp.Le),
        ca.OP_EQ: never(sp.Eq),
        ca.OP_NE: never(sp.Ne),
        ca.OP_AND: lambda a, b: sp.And(_cond(a), _cond(b)),
        ca.OP_OR: lambda a, b: sp.Or(_cond(a), _cond(b)),
        ca.OP_IF_ELSE_ZERO: _if_else_zero,
    }
    return unary, binary


_OPERATIONS = {True: _operations(True), False: _operations(False)}


# -- the translation ----------------------------------------------------------------------

def to_sympy(exprs: ca.SX | Sequence[ca.SX],
             symbols: Mapping[str, sp.Symbol] | None = None, *,
             evaluate: bool = True) -> list[sp.Expr]:
    """Translate CasADi SX expressions into sympy expressions, one per scalar.

    Parameters
    ----------
    exprs : SX or sequence of SX
        Scalars (or columns, read element by element). All are translated in one pass, so
        subexpressions they share are translated once.
    symbols : mapping, optional
        sympy symbol to use for a CasADi symbol of that name; other names get
        ``sympy.Symbol(name, real=True)``.
    evaluate : bool
        Let sympy apply its automatic simplifications to sums, products and powers (sorted
        terms, ``x*x`` as ``x**2``, constants folded). ``False`` keeps every operation and
        operand order as CasADi holds them, which is the equation as written in the model
        (print it with ``order="none"``).

    Returns
    -------
    list of sympy expressions, one per scalar of ``exprs`` in order (column by column). Each
    is a number, as the CasADi expression is: a whole expression that is a comparison is
    ``Piecewise((1, c), (0, True))``.

    Raises
    ------
    NotImplementedError
        For an operation without a sympy counterpart, naming its CasADi opcode.
    """
    return _translate(exprs, symbols, evaluate, 0, 1)[0]


def to_sympy_shared(exprs: ca.SX | Sequence[ca.SX],
                    symbols: Mapping[str, sp.Symbol] | None = None, *,
                    evaluate: bool = True, min_size: int = 8, first: int = 1
                    ) -> tuple[list[sp.Expr], list[tuple[sp.Symbol, sp.Expr]]]:
    """:func:`to_sympy` with the shared subexpressions named, for people to read.

    Every numeric subexpression that CasADi's graph uses more than once and whose tree has
    at least ``min_size`` operations becomes a symbol ``@first``, ``@first+1``, ... (what
    CasADi's own printing calls ``@1``, ``@2``): a flux function that repeats a density
    twenty times is then read once. Substituting the definitions back, last first, gives
    :func:`to_sympy`'s expressions.

    Returns
    -------
    (expressions, definitions)
        ``definitions`` lists ``(symbol, expression)`` in an order where every definition
        uses only the ones before it.
    """
    return _translate(exprs, symbols, evaluate, max(1, int(min_size)), first)


_TRUTH_OPS = {ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR}


def _translate(exprs: ca.SX | Sequence[ca.SX], symbols: Mapping[str, sp.Symbol] | None,
               evaluate: bool, min_size: int, first: int
               ) -> tuple[list[sp.Expr], list[tuple[sp.Symbol, sp.Expr]]]:
    """The one walk over CasADi's algorithm; ``min_size`` 0: name nothing."""
    items = [exprs] if isinstance(exprs, ca.SX) else [ca.SX(e) for e in exprs]
    if not items:
        return [], []
    out = ca.vertcat(*[ca.vec(e) for e in items])
    n_out = out.numel()
    if n_out == 0:
        return [], []
    inputs = ca.symvar(out)
    names = symbols or {}
    syms = [names.get(s.name()) or sp.Symbol(s.name(), real=True) for s in inputs]
    f = ca.Function("to_sympy", [ca.vertcat(*inputs)] if inputs else [], [out])
    rows = f.sparsity_out(0).row()
    unary, binary = _OPERATIONS[bool(evaluate)]
    n_ins = f.n_instructions()
    named = _shared_instructions(f, min_size) if min_size else set()
    defs: list[tuple[sp.Symbol, sp.Expr]] = []
    result: list[Any] = [sp.Integer(0)] * n_out   # structural zeros stay zero
    work: dict[int, Any] = {}
    for k in range(n_ins):
        op = f.instruction_id(k)
        if op == ca.OP_CONST:
            work[f.instruction_output(k)[0]] = _const(f.instruction_constant(k))
            continue
        if op == ca.OP_INPUT:
            work[f.instruction_output(k)[0]] = syms[f.instruction_input(k)[1]]
            continue
        if op == ca.OP_OUTPUT:
            result[rows[f.instruction_output(k)[1]]] = work[f.instruction_input(k)[0]]
            continue
        if op in binary:
            i = f.instruction_input(k)
            value = binary[op](work[i[0]], work[i[1]])
        elif op in unary:
            value = unary[op](work[f.instruction_input(k)[0]])
        else:
            name = OPCODE_NAMES.get(op, "an unknown opcode")
            raise NotImplementedError(f"cannot translate the CasADi operation {name} (opcode "
                                      f"{op}) to sympy")
        if k in named:
            aux = sp.Symbol(f"@{first + len(defs)}", real=True)
            defs.append((aux, _num(value)))
            value = aux
        work[f.instruction_output(k)[0]] = value
    return [_num(r) for r in result], defs


def _shared_instructions(f: ca.Function, min_size: int) -> set[int]:
    """Instructions whose numeric result is used more than once and whose expression tree
    has at least ``min_size`` operations."""
    writer: dict[int, int] = {}
    uses: dict[int, int] = {}
    size: dict[int, int] = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op in (ca.OP_CONST, ca.OP_INPUT):
            writer[f.instruction_output(k)[0]] = k
            size[k] = 0
            continue
        deps = [writer[i] for i in f.instruction_input(k)]
        for d in deps:
            uses[d] = uses.get(d, 0) + 1
        if op == ca.OP_OUTPUT:
            continue
        size[k] = min(1 + sum(size[d] for d in deps), 1 << 30)
        writer[f.instruction_output(k)[0]] = k
    return {k for k, n in uses.items()
            if n > 1 and size[k] >= min_size and f.instruction_id(k) not in _TRUTH_OPS}
