"""Equation collection: what a model's ``equations()`` returns or yields, as flat records.

:func:`collect_equations` runs a model instance's ``equations()`` (or
``initial_equations()``) while its recorder is active and turns every item into scalar
:class:`RawEquation` records with the component path, class and source line that produced
it (the innermost generator frame, so ``yield from super().equations()`` names the base
class); :func:`collect_items` also keeps the hybrid items apart (discrete equations, when
clauses with their checked bodies, asserts). Part of elaboration
(:mod:`acausal.compiler.frontend.elaborate`).

Two Python mistakes are caught while ``equations()`` runs and named with the component and
the line (issue 15): a Python ``if``/``and``/``or``/``not``/``bool()`` on a symbolic
expression (explains ``if_else``), and a function of Python's ``math`` module on one (CasADi
would silently return NaN: ``SX.__float__`` is guarded during collection on the collecting
thread only, see :func:`_guarded_float`).
"""

from __future__ import annotations

import inspect
import linecache
import os
import re
import threading
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any

import casadi as ca
import numpy as np

import acausal.math as acmath
from acausal.compiler.frontend.fast_sx import EQ_SIDES
from acausal.compiler.frontend.flat import FlatAssert, FlatWhen, FlatWhenBranch
from acausal.errors import (
    ModelDefinitionError,
    ParameterError,
)
from acausal.lang.components import Model
from acausal.lang.declarations import (
    Equation,
)
from acausal.lang.events import Assert, Reinit, Terminate, When
from acausal.lang.recording import Connection, Recorder, recording

# --------------------------------------------------------------------------------------
# Python operations that do not work on symbolic values
# --------------------------------------------------------------------------------------

#: Per thread: how many ``equations()`` collections are running (the patched ``SX.__float__``
#: raises only inside one, so CasADi behaves as before everywhere else).
_collecting = threading.local()

_sx_float = ca.SX.__float__


class _SymbolicToFloat(TypeError):
    """``float()`` of a symbolic expression, as Python's ``math`` functions call it."""


def _guarded_float(self: ca.SX) -> float:
    """``SX.__float__`` that refuses a symbolic expression while equations are collected.

    CasADi returns NaN for ``float(x)`` of a symbol, so ``math.sin(time)`` silently becomes a
    NaN constant in the equation and fails only at simulation time; raising here lets
    :func:`_collect` name the call and its line.
    """
    if getattr(_collecting, "depth", 0) > 0 and not self.is_constant():
        raise _SymbolicToFloat("float() of a symbolic expression")
    return _sx_float(self)


ca.SX.__float__ = _guarded_float

_TRUTH_VALUE = "Cannot compute the truth value"
_CASADI_DIR = os.path.dirname(ca.__file__)


def _user_line(tb: TracebackType | None) -> tuple[str, str]:
    """``(file:line, source text)`` of the innermost frame outside CasADi and this module."""
    where, text = "", ""
    while tb is not None:
        code = tb.tb_frame.f_code
        if not code.co_filename.startswith(_CASADI_DIR) and code.co_filename != __file__:
            where = f"{code.co_filename}:{tb.tb_lineno}"
            text = linecache.getline(code.co_filename, tb.tb_lineno).strip()
        tb = tb.tb_next
    return where, text


def _symbolic_misuse(exc: Exception, inst: Model, method: str) -> ModelDefinitionError | None:
    """A clear error for a Python operation applied to a symbolic value, else None.

    Two mistakes are recognised: a function of Python's ``math`` module (or ``float()``) on a
    symbolic expression, and a Python ``if``/``and``/``or``/``not``/``bool()`` on one (CasADi's
    "Cannot compute the truth value" error). Both name the component, the method and the line.
    """
    symbolic_float = isinstance(exc, _SymbolicToFloat)
    if not symbolic_float and not (isinstance(exc, RuntimeError) and _TRUTH_VALUE in str(exc)):
        return None
    where, text = _user_line(exc.__traceback__)
    head = (f"{type(inst).__name__}.{method}() of {inst._path or '<top>'}"
            f"{' at ' + where if where else ''}{': `' + text + '`' if text else ''}: ")
    if symbolic_float:
        called = re.search(r"\bmath\.(\w+)\s*\(", text)
        fn = called.group(1) if called else ""
        use = (f"use acausal.math.{fn}" if fn and hasattr(acmath, fn) else
               "use the functions of acausal.math (sin, exp, sqrt, ...)")
        what = f"math.{fn}()" if fn else "a function of Python's math module or float()"
        return ModelDefinitionError(
            head + f"{what} applied to a symbolic expression: Python's math module works on "
            f"numbers only (CasADi turns the expression into NaN); {use} (acausal.math "
            "accepts symbolic expressions and numbers alike)")
    return ModelDefinitionError(
        head + "a Python if, and, or, not or bool() needs a number, but the condition is a "
        "symbolic expression (its value is known only during the simulation). Write the "
        "conditional as an expression: if_else(cond, a, b) (acausal.math.if_else), combine "
        "conditions with casadi.logic_and / logic_or / logic_not, and wrap a condition in "
        "noEvent(...) if it must not generate events")


# --------------------------------------------------------------------------------------
# Equation collection
# --------------------------------------------------------------------------------------


@dataclass
class RawEquation:
    """An equation as collected from a component, before flattening bookkeeping."""

    lhs: ca.SX
    rhs: ca.SX
    component: str
    cls: str
    source: str
    name: str = ""


def _class_of(qualname: str) -> str:
    """``f.<locals>.Valve.equations`` -> ``Valve``."""
    parts = qualname.split(".")
    return parts[-2] if len(parts) >= 2 else parts[0]


@dataclass
class CollectedItems:
    """What one model's ``equations()`` produced: continuous equations, discrete equations
    (``d == expr`` with a discrete ``d`` on the left), when clauses and asserts."""

    equations: list[RawEquation] = field(default_factory=list)
    discrete_equations: list[RawEquation] = field(default_factory=list)
    whens: list[FlatWhen] = field(default_factory=list)
    asserts: list[FlatAssert] = field(default_factory=list)


def collect_equations(inst: Model, method: str, recorder: Recorder) -> list[RawEquation]:
    """Run ``inst.equations()`` (or ``initial_equations``) and turn its items into equations.

    ``recorder`` (the one ``inst`` was elaborated with) is active meanwhile, with ``inst`` as
    its current component, so that ``der()``, ``connect()`` and ``inStream()`` record in it.
    The continuous equations only; :func:`collect_items` also returns the hybrid items.
    """
    return collect_items(inst, method, recorder).equations


def collect_items(inst: Model, method: str, recorder: Recorder) -> CollectedItems:
    """Like :func:`collect_equations`, with the discrete equations, when clauses and
    asserts of ``inst`` (when clauses checked by :func:`_flat_when`)."""
    with recording(recorder):
        return _collect(inst, method, recorder)


def collect_active(inst: Model, method: str, recorder: Recorder) -> CollectedItems:
    """:func:`collect_items` for a caller that has entered ``recording(recorder)`` already
    (elaboration collects every model of a tree inside one)."""
    return _collect(inst, method, recorder)


_C = getattr(ca, "_casadi", None)
#: ``SX.op`` without its Python wrapper.
_op = getattr(_C, "SX_op", None) or ca.SX.op


#: ``(code, instruction offset) -> (file:line, class)`` of the yield statements met so far
#: (a code object and an offset in it always mean the same line; kept for the process).
_SOURCES: dict[tuple[Any, int], tuple[str, str]] = {}


def _default_source(inst: Model, method: str) -> tuple[str, Any]:
    """``file:line`` of the definition of ``inst``'s ``method`` and its code object."""
    code = getattr(type(inst), method).__code__
    return f"{code.co_filename}:{code.co_firstlineno}", code


def _collect(inst: Model, method: str, recorder: Recorder) -> CollectedItems:
    out = CollectedItems()
    prev = recorder.current
    recorder.current = inst
    ctx = _Context(inst, recorder, method)
    _collecting.depth = getattr(_collecting, "depth", 0) + 1
    try:
        result = getattr(inst, method)()
        if inspect.isgenerator(result):
            gen = result
            path = inst._path
            equations = out.equations
            # no discrete variable in the model: every equation is a continuous one
            continuous = method != "equations" or not recorder.discrete
            sides, sx, eq_op = EQ_SIDES, ca.SX, ca.OP_EQ
            for item in gen:
                frame = gen.gi_frame
                sub = gen.gi_yieldfrom
                while sub is not None:  # the innermost generator of a yield-from chain
                    f = getattr(sub, "gi_frame", None)
                    if f is None:
                        break
                    frame = f
                    sub = getattr(sub, "gi_yieldfrom", None)
                if frame is not None:
                    # one line-table decode and one string per yield statement, not per item
                    key = (frame.f_code, frame.f_lasti)
                    hit = _SOURCES.get(key)
                    if hit is None:
                        if len(_SOURCES) > 50000:
                            _SOURCES.clear()
                        hit = _SOURCES[key] = (f"{frame.f_code.co_filename}:{frame.f_lineno}",
                                               _class_of(frame.f_code.co_qualname))
                    src, cls = hit
                else:
                    src, cls = _default_source(inst, method)[0], type(inst).__name__
                if type(item) is sx:
                    # the common case: ``a == b`` of scalars, its sides as the fast
                    # operators recorded them
                    m = sides.pop(id(item), None)
                    if m is not None and m[0] is item:
                        try:  # SX.op() asserts a scalar: one call, not is_scalar() too
                            is_eq = _op(item) == eq_op
                        except RuntimeError:
                            is_eq = False
                    else:
                        is_eq = False
                    if is_eq:
                        eq = RawEquation(m[1], m[2], path, cls, src)
                        if continuous:
                            equations.append(eq)
                        else:
                            _append(out, eq, ctx)
                        continue
                _add_items(out, item, ctx, cls, src)
        elif result is None:
            pass
        else:
            default_src, code = _default_source(inst, method)
            _add_items(out, result, ctx, _class_of(code.co_qualname), default_src)
    except (ModelDefinitionError, ParameterError):
        raise
    except Exception as exc:
        clear = _symbolic_misuse(exc, inst, method)
        if clear is not None:
            raise clear from None
        raise ModelDefinitionError(
            f"error while evaluating {type(inst).__name__}.{method}() of "
            f"{inst._path or '<top>'}: {type(exc).__name__}: {exc}") from exc
    finally:
        _collecting.depth -= 1
        recorder.current = prev
    return out


@dataclass
class _Context:
    """The model whose items are collected, its recorder and the method (``equations`` or
    ``initial_equations``)."""

    inst: Model
    rec: Recorder
    method: str

    def is_discrete(self, lhs: ca.SX) -> bool:
        """Whether ``lhs`` is a discrete variable (the equation is a discrete equation)."""
        return bool(self.rec.discrete) and lhs.is_symbolic() and lhs.name() in self.rec.discrete


def _add_items(out: CollectedItems, item: Any, ctx: _Context, cls: str, src: str) -> None:
    """Append the scalar equations of one item returned or yielded by ``equations()``
    (an equation, an ``Eq``, a list of them, a when clause, an assert; ``connect()`` results
    and None are skipped)."""
    inst = ctx.inst
    if type(item) is ca.SX and item.is_scalar() and item.op() == ca.OP_EQ:
        _append(out, RawEquation(item.dep(0), item.dep(1), inst._path, cls, src), ctx)
        return  # the common case: ``a == b`` of scalars
    if isinstance(item, Connection) or item is None:
        return
    if isinstance(item, (list, tuple)):
        for i in item:
            _add_items(out, i, ctx, cls, src)
        return
    if isinstance(item, (When, Reinit, Terminate, Assert)):
        _add_hybrid(out, item, ctx, cls, src)
        return
    if isinstance(item, Equation):
        lhs, rhs = _as_sx(item.lhs), _as_sx(item.rhs)
        if lhs.is_scalar() and rhs.is_scalar():
            _append(out, RawEquation(lhs, rhs, inst._path, cls, src, item.name), ctx)
            return
        if lhs.shape != rhs.shape and not (lhs.is_scalar() or rhs.is_scalar()):
            raise ModelDefinitionError(f"equation {item.name or ''} in {inst._path or '<top>'} "
                                       f"at {src}: shapes {lhs.shape} and {rhs.shape} differ")
        diff = lhs - rhs
        n = diff.numel()
        lhs = ca.repmat(lhs, *diff.shape) if lhs.is_scalar() and n > 1 else lhs
        rhs = ca.repmat(rhs, *diff.shape) if rhs.is_scalar() and n > 1 else rhs
        for k in range(n):
            nm = item.name if n == 1 else f"{item.name}[{k}]" if item.name else ""
            eq = RawEquation(ca.vec(lhs)[k], ca.vec(rhs)[k], inst._path, cls, src, nm)
            _append(out, eq, ctx)
        return
    if isinstance(item, bool) or isinstance(item, (np.bool_,)):
        raise ModelDefinitionError(
            f"equation in {inst._path or '<top>'} ({cls}) at {src} evaluated to the constant "
            f"{bool(item)}: both sides are numbers or identical expressions, so it determines "
            "nothing. Use Eq(lhs, rhs) if a side is a plain number.")
    if isinstance(item, (ca.SX, ca.DM)):
        item = item if isinstance(item, ca.SX) else ca.SX(item)
        elems = [item] if item.is_scalar() else ca.vertsplit(ca.vec(item))
        for e in elems:
            if e.op() == ca.OP_EQ:  # the common case first: one CasADi call
                _append(out, RawEquation(e.dep(0), e.dep(1), inst._path, cls, src), ctx)
                continue
            if e.is_constant():
                raise ModelDefinitionError(
                    f"equation in {inst._path or '<top>'} ({cls}) at {src} simplified to the "
                    f"constant {float(e)}: both sides are identical or numeric.")
            if e.op() != ca.OP_EQ:
                raise ModelDefinitionError(
                    f"item in {inst._path or '<top>'} ({cls}) at {src} is not an equation: "
                    f"{e} (write lhs == rhs)")
            _append(out, RawEquation(e.dep(0), e.dep(1), inst._path, cls, src), ctx)
        return
    raise ModelDefinitionError(
        f"{type(inst).__name__}.equations() of {inst._path or '<top>'} at {src} produced "
        f"{item!r} ({type(item).__name__}), which is not an equation or connect()")


def _as_sx(x: Any) -> ca.SX:
    """``x`` as an SX (an SX itself is returned: ``ca.SX(sx)`` costs ~80 µs in SWIG)."""
    return x if type(x) is ca.SX else ca.SX(x)


def _append(out: CollectedItems, eq: RawEquation, ctx: _Context) -> None:
    """A continuous equation, or a discrete one if its left-hand side is a discrete
    variable (in ``equations()``; in ``initial_equations()`` every equation is initial)."""
    if ctx.method == "equations" and ctx.is_discrete(eq.lhs):
        out.discrete_equations.append(eq)
    else:
        out.equations.append(eq)


def _in(ctx: _Context, cls: str) -> str:
    return f"{ctx.inst._path or '<top>'} ({cls})"


def _add_hybrid(out: CollectedItems, item: Any, ctx: _Context, cls: str, src: str) -> None:
    """A when clause, or an ``assert_``; a bare ``reinit``/``terminate`` is an error (they
    are when-body items only)."""
    if ctx.method != "equations":
        raise ModelDefinitionError(
            f"{type(item).__name__.lower()} in {_in(ctx, cls)} at {src}: when clauses, "
            "reinit, terminate and assert_ belong in equations(), not in "
            f"{ctx.method}()")
    if isinstance(item, Assert):
        out.asserts.append(_flat_assert(item, ctx))
    elif isinstance(item, Reinit):
        raise ModelDefinitionError(
            f"reinit({_label(item.target)}, ...) in {_in(ctx, cls)} at {item.source}: reinit is "
            "only allowed inside a when clause (yield when(condition, reinit(x, expr)))")
    elif isinstance(item, Terminate):
        raise ModelDefinitionError(
            f"terminate({item.message!r}) in {_in(ctx, cls)} at {item.source}: terminate is "
            "only allowed inside a when clause (yield when(condition, terminate(message)))")
    else:
        out.whens.append(_flat_when(item, ctx, cls, src))


def _label(x: Any) -> str:
    try:
        return str(ca.SX(x))
    except Exception:  # noqa: BLE001 - only for a message
        return repr(x)


def _flat_assert(a: Assert, ctx: _Context) -> FlatAssert:
    return FlatAssert(ca.SX(a.condition), a.message, a.level, ctx.inst._path, a.source)


def _flat_when(w: When, ctx: _Context, cls: str, src: str) -> FlatWhen:
    """Check a when clause and turn it into its flat record.

    Every body item must be an assignment ``d == expr`` to a discrete variable ``d``, a
    ``reinit`` of a continuous variable, a ``terminate`` or an ``assert_``; a branch assigns
    a variable at most once, and every branch assigns the same variables (Modelica).
    """
    rec = ctx.rec
    where = _in(ctx, cls)
    branches = []
    for br in w.branches:
        at = br.source or src
        conds = []
        for c in br.conditions:
            if isinstance(c, (When, Reinit, Terminate, Assert, Equation, Connection)):
                raise ModelDefinitionError(f"when clause in {where} at {at}: the condition "
                                           f"{c!r} is not a Boolean expression")
            conds.append(ca.SX(c))
        if not conds:
            raise ModelDefinitionError(f"when clause in {where} at {at}: no condition (when "
                                       "needs a condition or a list of conditions)")
        fb = FlatWhenBranch(conds)
        for item in br.body:
            if isinstance(item, Reinit):
                fb.reinits.extend(_reinits(item, rec, where))
            elif isinstance(item, Terminate):
                fb.terminates.append((item.message, item.source))
            elif isinstance(item, Assert):
                fb.asserts.append(_flat_assert(item, ctx))
            elif isinstance(item, When):
                raise ModelDefinitionError(f"when clause in {where} at {item.source}: when "
                                           "clauses cannot be nested")
            elif isinstance(item, (Equation, ca.SX)) and not isinstance(item, bool):
                for lhs, rhs in _when_equations(item, where, at):
                    _check_assignment(lhs, rec, where, at)
                    name = lhs.name()
                    if any(a[0] == name for a in fb.assignments):
                        raise ModelDefinitionError(
                            f"when clause in {where} at {at}: {name} is assigned twice in the "
                            "same branch (a when branch assigns each discrete variable once)")
                    fb.assignments.append((name, rhs, at))
            else:
                raise ModelDefinitionError(
                    f"when clause in {where} at {at}: {item!r} ({type(item).__name__}) is not "
                    "a when-equation; a when body holds assignments d == expr to discrete "
                    "variables, reinit(x, expr), terminate(message) and assert_(...)")
        branches.append(fb)
    first = sorted(a[0] for a in branches[0].assignments)
    for k, b in enumerate(branches[1:], start=2):
        if sorted(a[0] for a in b.assignments) != first:
            raise ModelDefinitionError(
                f"when clause in {where} at {w.branches[k - 1].source or src}: every branch "
                "of a when clause must assign the same discrete variables; the when branch "
                f"assigns {', '.join(first) or 'none'}, elsewhen branch {k - 1} assigns "
                f"{', '.join(sorted(a[0] for a in b.assignments)) or 'none'}")
    return FlatWhen(branches, ctx.inst._path, cls, w.source or src)


def _when_equations(item: Any, where: str, at: str) -> list[tuple[ca.SX, ca.SX]]:
    """The scalar ``(lhs, rhs)`` pairs of an equation in a when body."""
    if isinstance(item, Equation):
        lhs, rhs = ca.SX(item.lhs), ca.SX(item.rhs)
        if not rhs.is_scalar() and lhs.shape != rhs.shape:
            raise ModelDefinitionError(f"when clause in {where} at {at}: shapes {lhs.shape} "
                                       f"and {rhs.shape} differ")
        rhs = ca.repmat(rhs, *lhs.shape) if rhs.is_scalar() else rhs
        return list(zip(ca.vertsplit(ca.vec(lhs)), ca.vertsplit(ca.vec(rhs))))
    out = []
    for e in ([item] if item.is_scalar() else ca.vertsplit(ca.vec(item))):
        if e.op() != ca.OP_EQ:
            raise ModelDefinitionError(
                f"when clause in {where} at {at}: {e} is not a when-equation; a when body "
                "holds assignments d == expr to discrete variables, reinit(x, expr), "
                "terminate(message) and assert_(...)")
        out.append((e.dep(0), e.dep(1)))
    return out


def _check_assignment(lhs: ca.SX, rec: Recorder, where: str, at: str) -> None:
    """The left-hand side of a when-equation must be a discrete variable."""
    info = rec.by_name.get(lhs.name()) if lhs.is_symbolic() else None
    if info is None:
        raise ModelDefinitionError(
            f"when clause in {where} at {at}: the left-hand side {lhs} of a when-equation "
            "must be a discrete variable (when-equations assign discrete variables: d == expr)")
    if info["role"] == "discrete":
        return
    name = lhs.name()
    if info["role"] == "variable":
        raise ModelDefinitionError(
            f"when clause in {where} at {at}: when-equations assign discrete variables; "
            f"{name} is a continuous variable (declared at {info.get('source', '')}). "
            f"Declare it Discrete(...) to assign it at events, or use reinit({name}, expr) to "
            "make a state jump")
    raise ModelDefinitionError(
        f"when clause in {where} at {at}: when-equations assign discrete variables; {name} is "
        f"a {info['role'].replace('_', ' ')}")


def _reinits(item: Reinit, rec: Recorder, where: str) -> list[tuple[str, ca.SX, str]]:
    """The scalar ``(name, expr, source)`` of a ``reinit``: its target must be a continuous
    variable (whether it is a state is decided after index reduction)."""
    target = ca.SX(item.target)
    expr = ca.SX(item.expr)
    if not expr.is_scalar() and expr.shape != target.shape:
        raise ModelDefinitionError(f"reinit({target}, ...) in {where} at {item.source}: shapes "
                                   f"{target.shape} and {expr.shape} differ")
    expr = ca.repmat(expr, *target.shape) if expr.is_scalar() else expr
    out = []
    for t, e in zip(ca.vertsplit(ca.vec(target)), ca.vertsplit(ca.vec(expr))):
        info = rec.by_name.get(t.name()) if t.is_symbolic() else None
        if info is None or info["role"] != "variable":
            what = ("a discrete variable: assign it with d == expr instead"
                    if info is not None and info["role"] == "discrete" else
                    "not a continuous variable (reinit changes a state at an event)")
            raise ModelDefinitionError(
                f"reinit({t}, ...) in {where} at {item.source}: {t} is {what}")
        out.append((t.name(), e, item.source))
    return out
