"""The dimensional check of a flat system, and the constants with units.

:func:`check_units` applies Modelica's rules, as OpenModelica's unit checker does (units
parsed by :mod:`acausal.units`):

- a variable or parameter without a unit is unknown and takes whatever its equations need;
- a number has an unknown unit, as in OpenModelica's unit checker: it takes the unit of the
  other side in a sum or a comparison (``x + 1``), and a product with a number is unknown
  (``cp*T`` with ``cp`` a Python float: the number may carry any unit, or be a conversion);
  a product or quotient of quantities with units has their combined unit;
- the two sides of an equation, the terms of a sum, the operands of ``min``/``max``/``atan2``,
  a comparison and both branches of ``if_else`` have the same dimension; where both scales
  are known they agree as well (``p_bar + p_Pa`` is an error);
- ``exp``, ``log``, the trigonometric and hyperbolic functions take dimensionless
  arguments (``rad`` is dimensionless); a power with a constant exponent scales the
  dimension, any other power needs dimensionless base and exponent;
- ``der(x)`` has the unit of ``x`` over ``s``; ``time`` is in ``s``;
- members of one connection set have the same dimension.

Each finding names the equation as written (label, source line's text), its component and
source line, and the dimensions at odds. ``CompileOptions(units="error")`` (the default)
raises :class:`~acausal.errors.UnitError` listing them, ``"warn"`` issues a
:class:`~acausal.errors.UnitWarning`, ``"off"`` checks nothing. Equations of components of
one class with the same variables and units are checked once (the first instance), so a
ladder of 10,000 identical stages costs as much as one.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable
from typing import Any

import casadi as ca

from acausal.compiler.frontend.flat import _short, short_expression, source_text
from acausal.errors import UnitError, UnitWarning
from acausal.lang.components import Component, Connector
from acausal.units import ZERO, format_dims, parse_unit

__all__ = ["check_units", "substitute_constants", "tree_units", "TreeUnits", "UNIT_MODES"]

UNIT_MODES = ("error", "warn", "off")
_TIME = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
_MISSING = object()


def _ancestors(component: str, owners: set[str]) -> list[str]:
    """``component`` and its enclosing components that own equations (``a.b.c`` ->
    ``a.b.c``, ``a.b``, ``a`` among ``owners``)."""
    out = []
    path = component
    while path:
        if path in owners:
            out.append(path)
        path = path.rpartition(".")[0]
    return out


def substitute_constants(flat: Any, symbols: list[Any], values: list[float]) -> None:
    """Replace the constant symbols by their values in every expression of ``flat`` (in
    place, in one vectorized substitution)."""
    exprs: list[Any] = []
    setters: list[Any] = []

    def take(expr: Any, put: Any) -> None:
        exprs.append(ca.SX(expr))
        setters.append(put)

    for eq in list(flat.equations) + list(flat.initial_equations) + \
            list(flat.discrete_equations):
        take(eq.lhs, lambda v, e=eq: setattr(e, "lhs", v))
        take(eq.rhs, lambda v, e=eq: setattr(e, "rhs", v))
    asserts = list(flat.asserts)
    for w in flat.whens:
        for b in w.branches:
            for k, c in enumerate(b.conditions):
                take(c, lambda v, b=b, k=k: b.conditions.__setitem__(k, v))
            for lst in (b.assignments, b.reinits):
                for k, (n, x, src) in enumerate(lst):
                    take(x, lambda v, lst=lst, k=k, n=n, src=src: lst.__setitem__(k, (n, v, src)))
            asserts += b.asserts
    for a in asserts:
        take(a.condition, lambda v, a=a: setattr(a, "condition", v))
    for name, x in list(flat.bound_parameters.items()):
        take(x, lambda v, name=name: flat.bound_parameters.__setitem__(name, v))
    scalar = [k for k, x in enumerate(exprs) if x.shape == (1, 1)]
    if not scalar:
        return
    col = ca.substitute(ca.vertcat(*[exprs[k] for k in scalar]), ca.vertcat(*symbols),
                        ca.DM(values))
    for k, v in zip(scalar, ca.vertsplit(col)):
        setters[k](v)
    for k, x in enumerate(exprs):  # a matrix binding: its own substitution
        if x.shape != (1, 1):
            setters[k](ca.substitute(x, ca.vertcat(*symbols), ca.DM(values)))


# --------------------------------------------------------------------------------- checking

# A value of the walk: None (unknown: a unit-less variable or an unknown operation), _LIT (a
# number), or (dims, scale) with scale None where it is not known.
_LIT = "literal"


class TreeUnits:
    """What the instance tree says about units, per instance rather than per scalar.

    ``signature``: per instance path, an integer equal for two instances exactly when they
    are of one class, their own members have the same units and shapes in the same order
    and their children have equal signatures (so their subtrees declare the same units);
    ``suffixes``: per connector path, its members' scalar name suffixes (``.v``, ``.h[0]``);
    ``units``: every unit string declared in the tree. Built by :func:`tree_units` from the
    ``_unit_members`` elaboration leaves on each instance.
    """

    def __init__(self, signature: dict[str, int], suffixes: dict[str, list[str]],
                 units: set[str]) -> None:
        self.signature = signature
        self.suffixes = suffixes
        self.units = units


def tree_units(top: Component) -> TreeUnits:
    """The :class:`TreeUnits` of the elaborated instance tree rooted at ``top`` (one visit
    per instance, children before parents; equal subtrees are numbered through one
    dictionary, and connectors alike share one suffix list)."""
    keys: dict[tuple, int] = {}
    signature: dict[str, int] = {}
    suffixes: dict[str, list[str]] = {}
    members: dict[tuple, int] = {}
    shared: dict[tuple, list[str]] = {}
    units: set[str] = set()
    order = top.__dict__.get("_instances")  # the tree depth first, kept by elaboration
    if order is None:
        order = [top]
        i = 0
        while i < len(order):  # breadth first: every parent before its children
            order.extend(order[i]._children)
            i += 1
    sig_of: dict[int, int] = {}
    for c in reversed(order):  # children before their parent
        own = c.__dict__.get("_unit_members", ())
        m = members.get(own)
        if m is None:
            m = members[own] = len(members)
            units.update(u for u, _ in own if u)
        children = c._children
        key = (type(c), m, tuple([sig_of[id(ch)] for ch in children]) if children else ())
        s = keys.get(key)
        if s is None:
            s = keys[key] = len(keys)
        sig_of[id(c)] = signature[c._path] = s
        if isinstance(c, Connector):
            skey = (type(c), m) if "_extra_decls" not in c.__dict__ else None
            sfx = shared.get(skey) if skey is not None else None
            if sfx is None:
                sfx = [f".{e}" for name, mm in c._conn_members.items()
                       for e in _scalar_names(name, mm["decl"].shape)]
                if skey is not None:
                    shared[skey] = sfx
            suffixes[c._path] = sfx
    return TreeUnits(signature, suffixes, units)


def _scalar_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """The scalar names of a member as elaboration makes them (``x``, ``r[0]``,
    ``R[1,2]``)."""
    if shape == ():
        return [name]
    if len(shape) == 1:
        return [f"{name}[{i}]" for i in range(shape[0])]
    return [f"{name}[{i},{j}]" for i in range(shape[0]) for j in range(shape[1])]


class _Lazy(dict):
    """A table filled on first look-up by ``fill(key)`` (``get`` included)."""

    def __init__(self, fill: Any, initial: dict[str, Any]) -> None:
        super().__init__(initial)
        self._fill = fill

    def __missing__(self, key: str) -> Any:
        value = self[key] = self._fill(key)
        return value

    def get(self, key: str, default: Any = None) -> Any:
        value = self[key]
        return default if value is None else value


def check_units(flat: Any, mode: str = "error",
                constants: Iterable[tuple[Any, float, str, str, str]] = (),
                tree: TreeUnits | None = None) -> list[str]:
    """Check the units and dimensions of a flat system (see the module docstring).

    ``constants``: ``(symbol, value, unit, name, source)`` of the constants with units
    (still symbols in ``flat``; :func:`substitute_constants` replaces them afterwards).
    ``tree``: the instance tree's units (:func:`tree_units`); with it, the units of the
    symbols are looked up when an equation needs them instead of for every variable.

    Returns the findings (one line each); raises :class:`~acausal.errors.UnitError` when
    ``mode`` is ``"error"`` and there are any, warns with
    :class:`~acausal.errors.UnitWarning` when ``"warn"``; ``"off"`` returns ``[]``.
    """
    if mode not in UNIT_MODES:
        raise UnitError(f"units={mode!r}: expected one of {', '.join(UNIT_MODES)}")
    if mode == "off":
        return []
    checker = _Checker(flat, constants, tree)
    problems = checker.run()
    if problems and mode == "error":
        shown = problems[:12]
        more = f"\n  ... and {len(problems) - 12} more" if len(problems) > 12 else ""
        raise UnitError(f"{flat.name}: {len(problems)} unit problem(s) "
                        "(CompileOptions(units='warn') to go on):\n  " +
                        "\n  ".join(shown) + more, problems)
    for p in problems:
        warnings.warn(f"{flat.name}: {p}", UnitWarning, stacklevel=4)
    return problems


def _where(component: str, source: str) -> str:
    return f"in {component or '<top>'}" + (f" [{_short(source)}]" if source else "")


class _Checker:
    """One unit check of a flat system: the units of its symbols, then every walk."""

    def __init__(self, flat: Any, constants: Iterable[tuple[Any, float, str, str, str]] = (),
                 tree: TreeUnits | None = None) -> None:
        self.flat = flat
        self.problems: list[str] = []
        #: the member suffixes of each connector, from the tree (None without one)
        self._alike: dict[str, list[str]] | None = None
        self._parsed: dict[str, Any] = {}
        self._memo: dict[int, Any] = {}  # unit value of each walked node, by element hash
        if tree is not None and self._all_parse(tree.units):
            self._tree_units(flat, tree)
        else:  # no tree, or a unit to report for each declaration using it
            self._declared_units(flat)
        for symbol, _, unit, name, source in constants:
            self.by_name[symbol.name()] = self._parse(unit, f"constant {name}", source)

    # -- symbols ---------------------------------------------------------------------
    def _parse(self, text: str, who: str, source: str) -> Any:
        """(dims, scale) of a unit string, or None (no unit; an unparsable one is
        reported, once per declaration)."""
        if not text:
            return None
        hit = self._parsed.get(text)
        if hit is not None:
            return hit
        try:
            u = parse_unit(text)
        except ValueError as exc:
            where = f" [{_short(source)}]" if source else ""
            self.problems.append(f"{who}{where}: unit {exc}")
            return None
        val = self._parsed[text] = (u.dims, u.scale)
        return val

    def _all_parse(self, units: Iterable[str]) -> bool:
        """Whether every unit string in ``units`` parses (kept parsed)."""
        for text in units:
            if text not in self._parsed:
                try:
                    u = parse_unit(text)
                except ValueError:
                    return False
                self._parsed[text] = (u.dims, u.scale)
        return True

    def _tree_units(self, flat: Any, tree: TreeUnits) -> None:
        """What :meth:`_declared_units` makes, from the instance tree: signatures and
        connector suffixes per instance, and the symbols' units by name on first look-up."""
        records: dict[str, Any] = dict(flat._par_by_name)
        records.update((v.name, v) for v in list(flat.inputs) + list(flat.discrete))
        records.update(flat._by_name)
        pre = flat.pre_symbols

        def unit_value(name: str) -> Any:
            v = records.get(name)
            if v is None:
                if name.startswith("pre(") and name[4:-1] in pre:
                    return self.by_name.get(name[4:-1])
                return None
            if getattr(v, "kind", "") == "derivative":
                base = self.by_name.get(v.derivative_of or "")
                return None if base is None else (_sub(base[0], _TIME), base[1])
            if not v.unit:
                return None
            hit = self._parsed.get(v.unit)
            return hit if hit is not None else self._parse(v.unit, f"variable {name}", v.source)

        def unit_string(name: str) -> str:
            v = records.get(name)
            return "" if v is None or getattr(v, "kind", "") == "derivative" else v.unit

        self.by_name = _Lazy(unit_value, {"time": (_TIME, 1.0)})
        self.unit_of = _Lazy(unit_string, {})
        self.members_of = tree.suffixes  # looked up for the connectors of the sets only
        self.signature = tree.signature
        self._alike = tree.suffixes
        self.by_hash = {x.symbol.element_hash(): _LIT for x in list(flat.flags) +
                        list(flat.conditions)}

    def _declared_units(self, flat: Any) -> None:
        """The unit value of every symbol by name (variables, derivatives, parameters,
        pre(), time) or by hash (event flags, frozen relations); per component that owns
        equations, the units of its subtree in order (its signature, see
        :meth:`_representatives`); per connector, its member suffixes."""
        by_name: dict[str, Any] = {"time": (_TIME, 1.0)}
        self.unit_of: dict[str, str] = {}
        owners = {eq.component for eq in flat.equations if eq.component}
        connectors = {c for members in flat.connection_sets for c in members}
        chains: dict[str, list[str]] = {}
        sig: dict[str, list[str]] = {}
        self.members_of: dict[str, list[str]] = {}
        derivs = []
        parsed = self._parsed
        unit_of = self.unit_of
        for group in (flat.variables, flat.inputs, flat.discrete, flat.parameters):
            for v in group:
                if getattr(v, "kind", "") == "derivative":
                    derivs.append(v)
                    continue
                unit = v.unit
                name = v.name
                val = parsed.get(unit, _MISSING) if unit else None
                if val is _MISSING:
                    what = "parameter" if group is flat.parameters else "variable"
                    val = self._parse(unit, f"{what} {name}", v.source)
                by_name[name] = val
                unit_of[name] = unit
                comp = v.component
                chain = chains.get(comp)
                if chain is None:
                    chain = chains[comp] = _ancestors(comp, owners)
                for anc in chain:
                    sig.setdefault(anc, []).append(unit)
                if comp in connectors:
                    self.members_of.setdefault(comp, []).append(v.name[len(comp):])
        for v in derivs:
            base = by_name.get(v.derivative_of or "")
            by_name[v.name] = None if base is None else (_sub(base[0], _TIME), base[1])
        for name in flat.pre_symbols:
            by_name[f"pre({name})"] = by_name.get(name)
        self.by_hash = {x.symbol.element_hash(): _LIT for x in list(flat.flags) +
                        list(flat.conditions)}
        self.by_name = by_name
        self.signature = {c: tuple(u) for c, u in sig.items()}

    # -- the whole system ------------------------------------------------------------
    def run(self) -> list[str]:
        flat = self.flat
        self._connection_sets()
        for eq in self._representatives(flat.equations):
            self._equation(eq)
        for eq in list(flat.initial_equations) + list(flat.discrete_equations):
            self._equation(eq)
        for w in flat.whens:
            for b in w.branches:
                for name, expr, src in b.assignments + b.reinits:
                    self._pair(self.by_name.get(name), expr, f"{name} := ...",
                               w.component, src or w.source)
                for c in b.conditions:
                    self._value(c, f"when condition {source_text(w.source)}", w.component,
                                w.source)
        for c in flat.conditions:
            self._pair_values(c.lhs, c.rhs, f"relation {c.name}", c.component, c.source)
        for a in flat.asserts:
            self._value(a.condition, f"assert {a.message!r}", a.component, a.source)
        return self.problems

    def _representatives(self, equations: Iterable[Any]) -> list[Any]:
        """The equations to walk: the connection equations are covered by the connection
        sets; of the components of one class whose subtree declares the same names and
        units, only the first instance."""
        sig = self.signature
        seen: dict[tuple, str] = {}
        out = []
        for eq in equations:
            if eq.kind != "equation" and eq.kind != "initial":
                continue
            comp = eq.component
            key = (eq.cls, eq.source, sig.get(comp, ()))
            first = seen.setdefault(key, comp)
            if first == comp or not comp:
                out.append(eq)
        return out

    def _connection_sets(self) -> None:
        """Members of one connection set agree in dimension and scale, variable by variable
        (the sets list connectors; their variables are found by name)."""
        sets = self.flat.connection_sets
        members_of, unit_of = self.members_of, self.unit_of
        alike = self._alike
        for members in sets:
            if alike is not None:
                # connectors sharing one suffix list (tree_units shares it between those of
                # one class with the same member units in the same order, no declare())
                # have one unit string per member: nothing to compare
                first = alike.get(members[0])
                if first is not None and all(alike.get(c) is first for c in members):
                    continue
            for suffix in members_of.get(members[0], ()):
                names = [c + suffix for c in members]
                if len({unit_of.get(n, "") for n in names} - {""}) < 2:
                    continue  # one unit string (or none): nothing to compare
                known = [(n, self.by_name.get(n)) for n in names]
                known = [(m, v) for m, v in known if isinstance(v, tuple)]
                if len(known) < 2:
                    continue
                m0, first = known[0]
                d0, s0 = first
                for m, val in known[1:]:
                    if val == first:
                        continue
                    d, s = val
                    if not _same(d, d0) or not math.isclose(s, s0, rel_tol=1e-9):
                        self.problems.append(
                            f"connection set {{{', '.join(members)}}}: {m0} is in "
                            f"{self.unit_of.get(m0)} ({format_dims(d0)}) but {m} in "
                            f"{self.unit_of.get(m)} ({format_dims(d)})")
                        break

    # -- one equation ----------------------------------------------------------------
    def _report(self, head: str, errs: list[str], a: Any, b: Any,
                sides: tuple[str, str]) -> None:
        """Record the first contradiction inside the walked expressions, else a mismatch of
        the two values ``a`` and ``b`` (named by ``sides``)."""
        if errs:
            self.problems.append(f"{head}: {errs[0]}")
            return
        msg = _mismatch(a, b)
        if msg:
            self.problems.append(f"{head}: {sides[0]} is in {msg[0]}, {sides[1]} in {msg[1]}")

    def _equation(self, eq: Any) -> None:
        errs: list[str] = []
        lv, rv = self._walk(eq.lhs, errs), self._walk(eq.rhs, errs)
        self._report(f"equation {eq.written()}", errs, lv, rv,
                     ("the left side", "the right side"))

    def _pair(self, target: Any, expr: Any, what: str, component: str, source: str) -> None:
        errs: list[str] = []
        val = self._walk(expr, errs)
        self._report(f"{what} {_where(component, source)}", errs, target, val,
                     ("the variable", "the value"))

    def _pair_values(self, a: Any, b: Any, what: str, component: str, source: str) -> None:
        errs: list[str] = []
        va, vb = self._walk(a, errs), self._walk(b, errs)
        self._report(f"{what} {_where(component, source)}", errs, va, vb,
                     ("one side", "the other"))

    def _value(self, expr: Any, what: str, component: str, source: str) -> None:
        errs: list[str] = []
        self._walk(expr, errs)
        if errs:
            self.problems.append(f"{what} {_where(component, source)}: {errs[0]}")

    def _walk(self, expr: Any, errs: list[str]) -> Any:
        """The unit value of a scalar SX expression: iterative, each node once for the whole
        check (equations share subexpressions: the medium's functions of one temperature);
        a contradiction inside a shared node is reported with the first equation using it."""
        sx = expr if type(expr) is ca.SX else ca.SX(expr)
        if sx.numel() != 1:
            return None
        memo, by_hash, by_name = self._memo, self.by_hash, self.by_name
        root = sx.element_hash()
        stack = [(sx, root)]
        while stack:
            node, h = stack[-1]
            if h in memo:
                stack.pop()
                continue
            op = node.op()
            if op == _OP_CONST:
                memo[h] = _LIT
                stack.pop()
                continue
            if op == _OP_SYMBOL:
                memo[h] = by_hash[h] if h in by_hash else by_name.get(node.name())
                stack.pop()
                continue
            deps = [node.dep(i) for i in range(node.n_dep())]
            hashes = [d.element_hash() for d in deps]
            pending = [(d, dh) for d, dh in zip(deps, hashes) if dh not in memo]
            if pending:
                stack.extend(pending)
                continue
            stack.pop()
            memo[h] = _combine(op, [memo[dh] for dh in hashes], deps, errs)
        return memo[root]


_OP_CONST, _OP_SYMBOL = ca.OP_CONST, ca.OP_PARAMETER


def _add(a: tuple, b: tuple) -> tuple:
    return tuple(x + y for x, y in zip(a, b))


def _sub(a: tuple, b: tuple) -> tuple:
    return tuple(x - y for x, y in zip(a, b))


def _mul(a: tuple, k: float) -> tuple:
    return tuple(x * k for x in a)


def _same(a: tuple, b: tuple) -> bool:
    return all(abs(x - y) < 1e-9 for x, y in zip(a, b))


def _text(v: Any) -> str:
    if v is None or v is _LIT:
        return "a number"
    dims, scale = v
    unit = format_dims(dims)
    if scale is not None and not math.isclose(scale, 1.0, rel_tol=1e-12):
        unit += f" scaled by {scale:g}"
    return unit


def _mismatch(a: Any, b: Any) -> tuple[str, str] | None:
    """None if ``a`` and ``b`` may be the same quantity, else their readable units."""
    if not isinstance(a, tuple) or not isinstance(b, tuple):
        return None
    if not _same(a[0], b[0]):
        return _text(a), _text(b)
    if a[1] is not None and b[1] is not None and not math.isclose(a[1], b[1], rel_tol=1e-9):
        return _text(a), _text(b)
    return None


def _operand(dep: Any) -> str:
    text = short_expression(str(dep), 60)
    return f"'{text}'" if text else "a sub-expression"


_SAME = {getattr(ca, f"OP_{n}"): t for n, t in (
    ("ADD", "+"), ("SUB", "-"), ("FMIN", "min"), ("FMAX", "max"), ("FMOD", "mod"),
    ("REMAINDER", "remainder"), ("LT", "<"), ("LE", "<="), ("EQ", "=="), ("NE", "!="),
    ("ATAN2", "atan2"), ("HYPOT", "hypot"), ("COPYSIGN", "copysign")) if hasattr(ca, f"OP_{n}")}
_RELATION = {ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE}
_KEEP = {ca.OP_NEG, ca.OP_FABS, ca.OP_FLOOR, ca.OP_CEIL}
_DIMLESS = {getattr(ca, f"OP_{n}") for n in (
    "EXP", "LOG", "SIN", "COS", "TAN", "ASIN", "ACOS", "ATAN", "SINH", "COSH", "TANH",
    "ASINH", "ACOSH", "ATANH", "ERF", "ERFINV", "LOG1P", "EXPM1") if hasattr(ca, f"OP_{n}")}
_NAMES = {getattr(ca, f"OP_{n}"): n.lower() for n in (
    "EXP", "LOG", "SIN", "COS", "TAN", "ASIN", "ACOS", "ATAN", "SINH", "COSH", "TANH",
    "ASINH", "ACOSH", "ATANH", "ERF", "ERFINV", "LOG1P", "EXPM1") if hasattr(ca, f"OP_{n}")}
_LOGIC = {ca.OP_NOT, ca.OP_AND, ca.OP_OR, ca.OP_SIGN}


def _combine(op: int, vals: list[Any], deps: list[Any], errs: list[str]) -> Any:
    """The unit value of an operation from those of its operands; a contradiction is
    appended to ``errs`` (the first one is reported) and gives "unknown"."""
    if op in _SAME:
        a, b = vals[0], vals[1]
        bad = _mismatch(a, b)
        if bad:
            errs.append(f"{_operand(deps[0])} is in {bad[0]} but {_operand(deps[1])} in "
                        f"{bad[1]} (operands of {_SAME[op]})")
            return None
        if op in _RELATION:
            return _LIT
        known = a if isinstance(a, tuple) else b
        if op in (ca.OP_ATAN2, ):
            return (ZERO, 1.0) if isinstance(known, tuple) else _LIT
        if op == ca.OP_COPYSIGN:
            return a
        if a is None or b is None:
            return known if isinstance(known, tuple) else None
        if isinstance(a, tuple) and isinstance(b, tuple):
            scale = a[1] if a[1] is not None else b[1]
            return (a[0], scale)
        return known
    if op in (ca.OP_MUL, ca.OP_DIV):
        a, b = vals
        if a is _LIT and b is _LIT:
            return _LIT
        if not isinstance(a, tuple) or not isinstance(b, tuple):
            return None  # a number or an unknown factor: the product is unknown
        dims = _add(a[0], b[0]) if op == ca.OP_MUL else _sub(a[0], b[0])
        scale = (None if a[1] is None or b[1] is None else
                 a[1] * b[1] if op == ca.OP_MUL else a[1] / b[1])
        return (dims, scale)
    if op in _KEEP:
        return vals[0]
    if op == ca.OP_TWICE:  # CasADi's 2*x (also x + x): a product with a number
        return vals[0] if vals[0] is _LIT else None
    if op == ca.OP_INV:
        a = vals[0]
        return a if not isinstance(a, tuple) else (
            _mul(a[0], -1.0), None if a[1] is None else 1.0 / a[1])
    if op in (ca.OP_SQ, ca.OP_SQRT):
        a = vals[0]
        k = 2.0 if op == ca.OP_SQ else 0.5
        return a if not isinstance(a, tuple) else (
            _mul(a[0], k), None if a[1] is None else a[1] ** k)
    if op in (ca.OP_POW, ca.OP_CONSTPOW):
        a, b = vals
        if deps[1].is_constant():
            k = float(deps[1])
            return a if not isinstance(a, tuple) else (
                _mul(a[0], k), None if a[1] is None else abs(a[1]) ** k)
        for v, d in ((a, deps[0]), (b, deps[1])):
            if isinstance(v, tuple) and not _same(v[0], ZERO):
                errs.append(f"{_operand(d)} is in {_text(v)}: a power with a variable "
                            "exponent needs a dimensionless base and exponent")
                return None
        return (ZERO, 1.0) if isinstance(a, tuple) or isinstance(b, tuple) else a
    if op in _DIMLESS:
        a = vals[0]
        if isinstance(a, tuple):
            if not _same(a[0], ZERO):
                hint = (" (write it as omega*time with omega = Constant(1.0, unit='rad/s') "
                        "or a frequency parameter)" if _same(a[0], _TIME) else "")
                errs.append(f"the argument {_operand(deps[0])} of {_NAMES[op]} is in "
                            f"{_text(a)}: it must be dimensionless{hint}")
                return None
            return (ZERO, 1.0)
        return a
    if op in _LOGIC:
        return _LIT
    if op == ca.OP_IF_ELSE_ZERO:
        return vals[1]
    return None  # an operation without a unit rule (a call, a lookup): unknown
