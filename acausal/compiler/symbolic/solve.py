"""Causal solve: the one solvability rule, and explicit solutions of single equations.

:func:`linear_kinds` (linear occurrences, from their coefficients) and :func:`invert` (single
nonlinear occurrences) decide whether an equation can be solved explicitly for a variable; the
graph builder records the result on every edge, and tearing and the code generator read it
from there, so the torn sizes and the generated code always agree.

The rule
--------
An equation ``r(v, ...) = 0`` is solvable for ``v`` when

1. it is **linear** (affine) in ``v`` and the coefficient ``∂r/∂v`` is not identically zero:
   a nonzero constant, a parameter expression (nonzero at the default values), or an
   expression of *other* variables (``m*cv*der(T) = ...`` is solved for ``der(T)``; every
   variable of the coefficient is in the equation's incidence, so BLT and tearing guarantee it
   is computed first). Variable coefficients are reported in the statistics; set
   ``variable_coefficients=False`` (``compile(..., solvability="conservative")``) for the
   ModelingToolkit rule (constants and parameters only); or
2. ``v`` occurs **once**, and every operation on the path from the root to ``v`` has a unique
   inverse: ``+ - * /``, ``exp``, ``log``, ``sqrt``, ``sinh``, ``asinh``, ``tanh``, ``atanh``,
   ``atan``, powers with odd integer or non-integer constant exponents. Functions with several
   branches (``sin``, ``cos``, ``tan``, even powers, ``abs``, ``if_else``, ``min``/``max``) are
   never inverted: a silently wrong branch is worse than a residual.

The nonlinear inversion walks the CasADi expression tree directly (it needs no algebra beyond
inverting one operation at a time, so a sympy round trip would add cost and nothing else).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

LINEAR_CONSTANT = "constant"
LINEAR_PARAMETER = "parameter"
LINEAR_VARIABLE = "variable"
INVERTIBLE = "invertible"

_INVERSE_UNARY = {
    ca.OP_EXP: ca.log,
    ca.OP_LOG: ca.exp,
    ca.OP_SQRT: lambda y: y * y,
    ca.OP_SINH: ca.asinh,
    ca.OP_ASINH: ca.sinh,
    ca.OP_TANH: ca.atanh,
    ca.OP_ATANH: ca.tanh,
    ca.OP_ATAN: ca.tan,
}


def linear_kinds(coef_is_const: np.ndarray, coef_value: np.ndarray,
                 coef_has_dep: np.ndarray, *, variable_coefficients: bool = True
                 ) -> np.ndarray:
    """Solvability kinds (object array, None: not solvable) of *linear* occurrences.

    Vectorised form of rule 1 for a whole set of coefficients: ``coef_is_const`` and
    ``coef_value`` give the constant ones (solvable when nonzero), ``coef_has_dep`` whether a
    non-constant coefficient depends on other unknowns (a variable coefficient) rather than
    only on parameters. Parameter coefficients that vanish at the parameter values are
    excluded by the caller, which has the values.
    """
    coef_is_const = np.asarray(coef_is_const, dtype=bool)
    coef_has_dep = np.asarray(coef_has_dep, dtype=bool)
    kinds = np.full(len(coef_is_const), None, dtype=object)
    kinds[coef_is_const & (np.asarray(coef_value) != 0.0)] = LINEAR_CONSTANT
    kinds[~coef_is_const & ~coef_has_dep] = LINEAR_PARAMETER
    if variable_coefficients:
        kinds[~coef_is_const & coef_has_dep] = LINEAR_VARIABLE
    return kinds


def solve_linear(residual: ca.SX, v: ca.SX, coef: ca.SX) -> ca.SX:
    """Explicit solution of an equation affine in ``v`` with coefficient ``coef``."""
    return -ca.substitute(residual, v, ca.SX(0)) / coef


def invert(residual: ca.SX, v: ca.SX) -> ca.SX | None:
    """Solve ``residual = 0`` for ``v`` along unique inverses; None if not possible."""
    node = residual
    target = ca.SX(0)
    for _ in range(10_000):
        if node.is_symbolic():
            return target if ca.is_equal(node, v) else None
        if node.is_constant():
            return None
        op = node.op()
        n = node.n_dep()
        if n == 1:
            a = node.dep(0)
            if op == ca.OP_NEG:
                target = -target
            elif op == ca.OP_TWICE:
                target = target / 2
            elif op in _INVERSE_UNARY:
                target = _INVERSE_UNARY[op](target)
            else:
                return None
            node = a
            continue
        if n != 2:
            return None
        a, b = node.dep(0), node.dep(1)
        in_a, in_b = ca.depends_on(a, v), ca.depends_on(b, v)
        if in_a and in_b:
            base = _cube_base(node)
            if base is None:
                return None
            # CasADi writes x**3 as x*sq(x): an odd power, uniquely invertible
            target = ca.sign(target) * ca.fabs(target) ** (1.0 / 3.0)
            node = base
            continue
        if not (in_a or in_b):
            return None
        if op == ca.OP_ADD:
            target, node = (target - b, a) if in_a else (target - a, b)
        elif op == ca.OP_SUB:
            target, node = (target + b, a) if in_a else (a - target, b)
        elif op == ca.OP_MUL:
            target, node = (target / b, a) if in_a else (target / a, b)
        elif op == ca.OP_DIV:
            target, node = (target * b, a) if in_a else (a / target, b)
        elif op in (ca.OP_POW, ca.OP_CONSTPOW) and in_a and b.is_constant():
            k = float(b)
            if k == 0:
                return None
            if float(k).is_integer():
                if int(k) % 2 == 0:
                    return None  # even power: two branches
                target = ca.sign(target) * ca.fabs(target) ** (1.0 / k)
            else:
                target = target ** (1.0 / k)  # real power: argument >= 0, unique
            node = a
        else:
            return None
    return None



def _cube_base(node: ca.SX) -> ca.SX | None:
    """``a`` if ``node`` is ``a*sq(a)`` or ``sq(a)*a`` (CasADi's form of ``a**3``)."""
    if node.op() != ca.OP_MUL:
        return None
    a, b = node.dep(0), node.dep(1)
    for p, q in ((a, b), (b, a)):
        if not q.is_symbolic() and not q.is_constant() and q.op() == ca.OP_SQ and \
                ca.is_equal(q.dep(0), p, 2):
            return p
    return None
