"""The component language: declarations, connectors, models and their elaboration.

A model is a Python class whose class attributes are *declarations* (``Parameter``,
``Variable``, connectors, sub-components) and whose ``equations()`` method returns or yields
equations written as ``lhs == rhs`` on CasADi SX expressions. Instantiating a class
(``Valve(D=0.1)``) only records modifications; :func:`acausal.flatten` *elaborates* the tree:
it creates one symbol per scalar variable with its hierarchical dotted name, applies
modifications, and collects the equations with their origin (component path and source line).
"""

from __future__ import annotations

import contextlib
import inspect
import itertools
import numbers
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from acausal.errors import (
    ConnectError,
    ModelDefinitionError,
    ParameterError,
    PartialModelError,
    UnknownNameError,
)

_order = itertools.count()
_MISSING = object()

#: The independent variable, usable in any equation.
time = ca.SX.sym("time")

STATE_SELECT = {"never": -100.0, "avoid": -1.0, "default": 0.0, "prefer": 1.0, "always": 100.0}


def _caller_source(depth: int = 2) -> str:
    f = sys._getframe(depth)
    return f"{f.f_code.co_filename}:{f.f_lineno}"


def _shape(shape: int | tuple[int, ...] | None) -> tuple[int, ...]:
    if shape is None or shape == ():
        return ()
    if isinstance(shape, numbers.Integral):
        return (int(shape),)
    shape = tuple(int(s) for s in shape)
    if len(shape) > 2:
        raise ModelDefinitionError(f"shape {shape}: at most 2 dimensions are supported")
    return shape


def _element_names(name: str, shape: tuple[int, ...]) -> list[tuple[str, tuple[int, ...]]]:
    if shape == ():
        return [(name, ())]
    if len(shape) == 1:
        return [(f"{name}[{i}]", (i,)) for i in range(shape[0])]
    return [(f"{name}[{i},{j}]", (i, j)) for i in range(shape[0]) for j in range(shape[1])]


def _broadcast(value: Any, shape: tuple[int, ...], index: tuple[int, ...]) -> Any:
    if value is None or shape == ():
        return value
    arr = np.asarray(value, dtype=object)
    if arr.ndim == 0:
        return value
    try:
        return arr[index].item() if hasattr(arr[index], "item") else arr[index]
    except IndexError as exc:
        raise ModelDefinitionError(f"value {value!r} does not fit shape {shape}") from exc


# --------------------------------------------------------------------------------------
# Declarations
# --------------------------------------------------------------------------------------


class Declaration:
    """Base of everything declared in a class body; remembers its order and source line."""

    def __init__(self) -> None:
        self._order = next(_order)
        self._source = _caller_source(3)
        self.name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name


class Variable(Declaration):
    """A time-varying unknown.

    Parameters
    ----------
    start : float or array, optional
        Start value: a guess for the solver unless ``fixed`` is true.
    fixed : bool, optional
        If true, ``start`` is an initial condition.
    nominal, unit, min, max, description :
        Metadata; ``min``/``max`` are checked on start values and reported.
    shape : int or tuple
        Vector or matrix variable; flattens to indexed scalars (``r[0]``, ``R[1,2]``).
    state_select : str
        ``"never"``, ``"avoid"``, ``"default"``, ``"prefer"`` or ``"always"``: a hint for
        dummy-derivative state selection (Modelica's ``stateSelect``).
    state_priority : float, optional
        Numeric form of the same hint (higher = prefer as state); overrides ``state_select``.
    """

    kind = "variable"

    def __init__(self, start: Any = None, *, fixed: bool | None = None,
                 nominal: float | None = None, unit: str = "", min: float | None = None,
                 max: float | None = None, shape: int | tuple[int, ...] | None = None,
                 state_select: str = "default", state_priority: float | None = None,
                 description: str = "") -> None:
        super().__init__()
        if state_select not in STATE_SELECT:
            raise ModelDefinitionError(
                f"state_select={state_select!r}: expected one of {sorted(STATE_SELECT)}")
        self.start = start
        self.fixed = fixed
        self.nominal = nominal
        self.unit = unit
        self.min = min
        self.max = max
        self.shape = _shape(shape)
        self.state_priority = (STATE_SELECT[state_select] if state_priority is None
                               else float(state_priority))
        self.description = description

    def copy_with(self, **attrs: Any) -> Variable:
        """A copy of this declaration with some attributes changed (used by modifications)."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        for k, v in attrs.items():
            if k == "state_select":
                new.state_priority = STATE_SELECT[v]
                continue
            if k not in ("start", "fixed", "nominal", "unit", "min", "max", "state_priority",
                         "description"):
                raise UnknownNameError(f"variable attribute {k!r} does not exist", name=k,
                                       candidates=["start", "fixed", "nominal", "unit", "min",
                                                   "max", "state_select", "state_priority"])
            setattr(new, k, v)
        return new


class Potential(Variable):
    """Connector variable set equal across a connection (voltage, pressure, position)."""

    kind = "potential"


class Flow(Variable):
    """Connector variable summed to zero across a connection (current, mass flow, force)."""

    kind = "flow"


class Stream(Variable):
    """Connector stream variable (specific enthalpy leaving the component at the port)."""

    kind = "stream"


class Input(Variable):
    """Signal input: determined from outside the component."""

    kind = "input"


class Output(Variable):
    """Signal output: determined by the component."""

    kind = "output"


class Parameter(Declaration):
    """A constant-in-time value that can be changed without recompiling.

    Parameters are CasADi symbols in the equations and inputs of the generated functions, so
    simulations and sweeps over them never recompile.
    """

    def __init__(self, default: Any = None, *, unit: str = "", min: float | None = None,
                 max: float | None = None, shape: int | tuple[int, ...] | None = None,
                 description: str = "") -> None:
        super().__init__()
        self.default = default
        self.unit = unit
        self.min = min
        self.max = max
        self.shape = _shape(shape)
        self.description = description


class Constant(Declaration):
    """A literal constant, substituted into the equations as a number."""

    def __init__(self, value: Any, *, unit: str = "", description: str = "") -> None:
        super().__init__()
        self.value = value
        self.unit = unit
        self.description = description


class StructuralParameter(Declaration):
    """A Python value fixed at instantiation (array sizes, switches); not a symbol."""

    def __init__(self, default: Any, *, description: str = "", type: type | None = None) -> None:
        super().__init__()
        self.default = default
        self.description = description
        self.type = type


@dataclass
class ArrayDecl:
    """Declaration of an array of connectors or components: ``FluidPort[3]``."""

    template: Any
    size: int | str
    _order: int = 0
    _source: str = ""
    name: str = ""

    def __post_init__(self) -> None:
        self._order = next(_order)
        self._source = _caller_source(4)

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name


# --------------------------------------------------------------------------------------
# Equations and connections
# --------------------------------------------------------------------------------------


@dataclass
class Equation:
    """An explicitly constructed equation ``lhs == rhs`` (``Eq(lhs, rhs, name=...)``)."""

    lhs: Any
    rhs: Any
    name: str = ""


def Eq(lhs: Any, rhs: Any, name: str = "") -> Equation:  # noqa: N802 - reads like math
    """Build an equation explicitly, optionally with a name shown in reports."""
    return Equation(lhs, rhs, name)


@dataclass
class Connection:
    """One ``connect(a, b)`` statement, recorded with the level and source line."""

    a: Connector
    b: Connector
    level: str
    source: str


class _Context:
    """State of one elaboration (flatten) run: registries of symbols and collected items."""

    def __init__(self) -> None:
        self.by_name: dict[str, dict[str, Any]] = {}
        self.derivatives: dict[str, ca.SX] = {}
        self.instreams: dict[str, ca.SX] = {}
        self.connections: list[Connection] = []
        self.current: Model | None = None

    def register(self, name: str, sym: ca.SX, info: dict[str, Any]) -> None:
        if name in self.by_name:
            raise ModelDefinitionError(f"duplicate name {name!r}")
        info["symbol"] = sym
        self.by_name[name] = info


_ctx_stack: list[_Context] = []


def _ctx() -> _Context:
    if not _ctx_stack:
        raise ModelDefinitionError(
            "der(), connect(), inStream() and actualStream() can only be used inside a "
            "model's equations() while it is flattened (acausal.flatten / acausal.compile)")
    return _ctx_stack[-1]


def connect(a: Any, b: Any) -> Connection | list[Connection]:
    """Join two connectors (or two equally long arrays of connectors).

    Potentials become equal, flows sum to zero and stream variables mix, following the
    Modelica specification (chapters 9 and 15).
    """
    ctx = _ctx()
    src = _caller_source(2)
    level = ctx.current._path if ctx.current is not None else ""
    if isinstance(a, ComponentArray) and isinstance(b, ComponentArray):
        if len(a) != len(b):
            raise ConnectError(f"connect({a._path}, {b._path}) at {src}: arrays of different "
                               f"length {len(a)} and {len(b)}")
        return [connect(x, y) for x, y in zip(a, b)]
    for side in (a, b):
        if not isinstance(side, Connector) or not side._elaborated:
            what = getattr(side, "_path", None) or repr(side)
            raise ConnectError(
                f"connect() in {level or '<top>'} at {src}: {what} is not a connector "
                f"(connect joins connectors such as Pin, Flange or FluidPort)")
    if a is b:
        raise ConnectError(f"connect({a._path}, {b._path}) in {level or '<top>'} at {src}: "
                           "a connector connected to itself")
    if a._signature() != b._signature():
        raise ConnectError(
            f"connect({a._path}, {b._path}) in {level or '<top>'} at {src}: incompatible "
            f"connectors {type(a).__name__} and {type(b).__name__} "
            f"({a._describe()} vs {b._describe()})")
    for side in (a, b):
        if not (side._path.startswith(level + ".") or level == ""):
            raise ConnectError(
                f"connect({a._path}, {b._path}) in {level} at {src}: {side._path} is not a "
                f"connector of {level} or of one of its components")
    c = Connection(a, b, level, src)
    ctx.connections.append(c)
    return c


def der(x: Any) -> Any:
    """Time derivative of a variable or of an expression (chain rule).

    ``der(x)`` of a variable is the symbol ``der(x)``; of an expression it is
    ``∂e/∂v · der(v)`` summed over the time-varying variables ``v`` in it, plus ``∂e/∂time``.
    """
    ctx = _ctx()
    if isinstance(x, (int, float)):
        raise ModelDefinitionError(f"der({x!r}): the argument is a number, not a variable")
    x = ca.SX(x)
    if x.is_symbolic() and x.is_scalar():
        return _der_symbol(ctx, x)
    syms = ca.symvar(x)
    vars_, dvars = [], []
    for s in syms:
        info = ctx.by_name.get(s.name())
        if info is None and s.name() != "time":
            raise ModelDefinitionError(f"der(): unknown symbol {s.name()!r} in {x}")
        if info is not None and info["role"] in ("variable", "derivative", "instream"):
            vars_.append(s)
            dvars.append(_der_symbol(ctx, s))
    depends_on_time = any(s.name() == "time" for s in syms)
    if not vars_ and not depends_on_time:
        names = ", ".join(s.name() for s in syms) or str(x)
        raise ModelDefinitionError(
            f"der({x}) in {(ctx.current._path if ctx.current else '') or '<top>'}: the argument "
            f"depends only on parameters or constants ({names}); its derivative is zero. "
            "Use a Variable if it changes in time.")
    out = ca.SX.zeros(x.shape)
    if vars_:
        v = ca.vertcat(*vars_)
        dv = ca.vertcat(*dvars)
        out = ca.reshape(ca.jtimes(ca.vec(x), v, dv), x.shape[0], x.shape[1])
    if depends_on_time:
        out = out + ca.reshape(ca.jacobian(ca.vec(x), time), x.shape[0], x.shape[1])
    return out


def _der_symbol(ctx: _Context, s: ca.SX) -> ca.SX:
    name = s.name()
    info = ctx.by_name.get(name)
    if info is None:
        if name == "time":
            return ca.SX(1)
        raise ModelDefinitionError(f"der({name}): {name} is not a variable of the model")
    if info["role"] == "parameter":
        raise ModelDefinitionError(
            f"der({name}): {name} is a parameter (in {info['component'] or '<top>'}); "
            "parameters do not change in time. Declare it as a Variable if it should.")
    if info["role"] not in ("variable", "derivative", "instream"):
        raise ModelDefinitionError(f"der({name}): cannot differentiate a {info['role']}")
    if name in ctx.derivatives:
        return ctx.derivatives[name]
    dname = f"der({name})"
    d = ca.SX.sym(dname)
    ctx.derivatives[name] = d
    ctx.register(dname, d, {"role": "derivative", "of": name, "component": info["component"],
                            "decl": info.get("decl"), "source": info.get("source", "")})
    return d


def _stream_info(ctx: _Context, x: Any, op: str) -> dict[str, Any]:
    x = ca.SX(x)
    if not (x.is_symbolic() and x.is_scalar()):
        raise ModelDefinitionError(f"{op}({x}): the argument must be a stream variable of a "
                                   "connector (such as port.h_outflow)")
    info = ctx.by_name.get(x.name())
    if info is None or info.get("kind") != "stream":
        raise ModelDefinitionError(f"{op}({x.name()}): {x.name()} is not a stream variable "
                                   "of a connector")
    return info


def inStream(x: Any) -> ca.SX:  # noqa: N802 - Modelica name
    """The stream value that flows *into* the component at this port (Modelica 15.2)."""
    ctx = _ctx()
    info = _stream_info(ctx, x, "inStream")
    name = info["name"]
    if name not in ctx.instreams:
        sym = ca.SX.sym(f"inStream({name})")
        ctx.instreams[name] = sym
        ctx.register(f"inStream({name})", sym, {"role": "instream", "of": name,
                                                "component": info["component"],
                                                "source": info.get("source", "")})
    return ctx.instreams[name]


def actualStream(x: Any) -> ca.SX:  # noqa: N802 - Modelica name
    """``inStream(x)`` where the flow enters the component, else the outflow value ``x``."""
    ctx = _ctx()
    info = _stream_info(ctx, x, "actualStream")
    conn: Connector = info["connector"]
    flows = conn._flow_symbols()
    if len(flows) != 1:
        raise ModelDefinitionError(f"actualStream({info['name']}): connector {conn._path} must "
                                   f"have exactly one flow variable, has {len(flows)}")
    return ca.if_else(flows[0] > 0, inStream(x), ca.SX(x), True)


# --------------------------------------------------------------------------------------
# Components: connectors and models
# --------------------------------------------------------------------------------------


@contextlib.contextmanager
def _modifying(full: str) -> Iterator[None]:
    """Re-raise an unknown name met while applying a modification of variable ``full`` as one
    that names the variable (``modification of m.s: variable attribute 'startt' ...``)."""
    try:
        yield
    except UnknownNameError as exc:
        err = UnknownNameError(f"modification of {full}: {exc}", path=full, name=exc.name)
        err.suggestions = exc.suggestions  # already quoted in the inner message
        raise err from None


def _collect_declarations(cls: type) -> dict[str, Any]:
    decls: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):
        for name, value in vars(klass).items():
            if name.startswith("_"):
                continue
            if isinstance(value, (Declaration, ArrayDecl, Component)):
                decls.pop(name, None)
                decls[name] = value
            elif name in decls:
                decls.pop(name)  # overridden by a plain attribute
    return decls


class Component:
    """Common base of :class:`Connector` and :class:`Model`: modifications and elaboration."""

    _partial = False

    def __init_subclass__(cls, partial: bool = False, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        cls._partial = partial
        cls._declarations = _collect_declarations(cls)
        try:
            cls._class_source = f"{inspect.getsourcefile(cls)}:{inspect.getsourcelines(cls)[1]}"
        except (OSError, TypeError):
            cls._class_source = ""

    def __init__(self, **modifications: Any) -> None:
        self._modifications = dict(modifications)
        self._elaborated = False
        self._order = next(_order)
        self._source = _caller_source(2)
        self._path = ""

    def __class_getitem__(cls, size: int | str) -> ArrayDecl:
        return ArrayDecl(cls(), size)

    def __set_name__(self, owner: type, name: str) -> None:
        self._decl_name = name

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)  # private names: cheap, no suggestions
        path = self.__dict__.get("_path", "")
        known = list(type(self)._declarations) + [
            k for k in self.__dict__ if not k.startswith("_")]
        where = path or type(self).__name__
        raise UnknownNameError(
            f"{type(self).__name__} {where!r} has no member {name!r}",
            path=f"{path}.{name}" if path else name, name=name, candidates=known)

    def __repr__(self) -> str:
        if self._elaborated:
            return f"<{type(self).__name__} {self._path}>"
        mods = ", ".join(f"{k}={v!r}" for k, v in self._modifications.items())
        return f"{type(self).__name__}({mods})"

    # -- elaboration ---------------------------------------------------------------

    def _instantiate(self, path: str, parent: Component | None, ctx: _Context,
                     outer_mods: dict[str, Any]) -> Component:
        inst = object.__new__(type(self))
        inst.__dict__["_modifications"] = {}
        inst._elaborated = True
        inst._path = path
        inst._parent = parent
        inst._order = self._order
        inst._source = self._source
        inst._children: list[Component] = []
        inst._conn_members: dict[str, dict[str, Any]] = {}
        inst._own_vars: list[str] = []
        # dict modifications are expanded to dotted paths first, so that an outer
        # modification of ``a.b.k`` wins over an inner ``a=Mid(b={"k": ...})``
        mods = _expand_mods(self._modifications)
        mods.update(_expand_mods(outer_mods))  # modifications from outside win
        inst._elaborate(ctx, mods)
        return inst

    def _split_mods(self, mods: dict[str, Any]) -> tuple[dict[str, Any], dict[str, dict]]:
        local: dict[str, Any] = {}
        nested: dict[str, dict[str, Any]] = {}
        for key, value in mods.items():
            if not isinstance(key, str) or not key:
                raise ParameterError(f"modification key {key!r} in {self._path or '<top>'} "
                                     "must be a non-empty string", path=str(key))
            head, _, rest = key.partition(".")
            if rest:
                nested.setdefault(head, {})[rest] = value
            else:
                local[head] = value
        return local, nested

    def _elaborate(self, ctx: _Context, mods: dict[str, Any]) -> None:
        cls = type(self)
        local, nested = self._split_mods(mods)
        decls = dict(cls._declarations)
        used: set[str] = set()
        # plain (non-declaration) class attributes may be replaced, e.g. a medium object
        for key in list(local):
            if key in decls:
                continue
            attr = inspect.getattr_static(cls, key, _MISSING)
            if attr is _MISSING or inspect.isfunction(attr) or isinstance(
                    attr, (property, staticmethod, classmethod)):
                continue
            self.__dict__[key] = self._resolve_binding(local[key])
            used.add(key)
        # structural parameters first: they may size arrays
        for name, d in decls.items():
            if isinstance(d, StructuralParameter):
                value = local.get(name, d.default)
                if name in local:
                    used.add(name)
                    value = self._resolve_binding(value)
                if d.type is not None and not isinstance(value, d.type):
                    raise ParameterError(
                        f"{self._qual(name)}: expected {d.type.__name__}, got {value!r}",
                        path=self._qual(name), value=value)
                self.__dict__[name] = value
        self.setup()
        decls.update({k: v for k, v in self.__dict__.get("_extra_decls", {}).items()})
        ordered = sorted(decls.items(), key=lambda kv: kv[1]._order)
        phase = {Parameter: 0, Constant: 0, Variable: 1}
        ordered.sort(key=lambda kv: next((p for t, p in phase.items() if isinstance(kv[1], t)), 2))
        for name, d in ordered:
            if isinstance(d, StructuralParameter):
                continue
            if isinstance(d, Parameter):
                self._make_parameter(ctx, name, d, local, used)
            elif isinstance(d, Constant):
                if name in local:
                    raise ParameterError(f"{self._qual(name)} is a Constant and cannot be "
                                         "modified", path=self._qual(name))
                self.__dict__[name] = d.value
            elif isinstance(d, Variable):
                self._make_variable(ctx, name, d, local, used, nested)
            elif isinstance(d, (Component, ArrayDecl)):
                self._make_child(ctx, name, d, local, nested, used)
        unknown = [k for k in local if k not in used]
        unknown += [k for k in nested if k not in used]
        if unknown:
            key = unknown[0]
            full = self._qual(key)
            raise UnknownNameError(
                f"modification {full!r}: {type(self).__name__} {self._path or '<top>'!r} has "
                f"no parameter, variable or component {key!r}", path=full, name=key,
                candidates=list(decls))

    def setup(self) -> None:
        """Hook run after structural parameters are set: add declarations with ``declare``."""

    def declare(self, name: str, decl: Any) -> None:
        """Add a declaration from ``setup()`` (for sizes known only at instantiation)."""
        if name in type(self)._declarations or name in self.__dict__.get("_extra_decls", {}):
            raise ModelDefinitionError(f"{self._qual(name)}: duplicate declaration")
        if isinstance(decl, (Declaration, ArrayDecl)):
            decl.name = name
        self.__dict__.setdefault("_extra_decls", {})[name] = decl

    def _qual(self, name: str) -> str:
        return f"{self._path}.{name}" if self._path else name

    def _resolve_binding(self, value: Any) -> Any:
        """A plain function or lambda as a modification is evaluated on the parent instance,
        so that ``Piston(m=lambda parent: parent.m_piston)`` binds to the parent's parameter."""
        if inspect.isfunction(value) or inspect.ismethod(value):
            return value(self._parent)
        return value

    def _make_parameter(self, ctx: _Context, name: str, d: Parameter, local: dict,
                        used: set[str]) -> None:
        full = self._qual(name)
        value = d.default
        if name in local:
            used.add(name)
            value = self._resolve_binding(local[name])
        if value is None:
            raise ParameterError(f"parameter {full} has no value: give a default or set it "
                                 f"({type(self).__name__}({name}=...))", path=full)
        if isinstance(value, ca.SX):
            # binding to an expression of other parameters (e.g. the parent's)
            if value.shape != ((1, 1) if d.shape == () else
                               (d.shape + (1,))[:2]):
                raise ParameterError(f"parameter {full}: bound expression has shape "
                                     f"{value.shape}, expected {d.shape or 'scalar'}", path=full)
            self.__dict__[name] = value
            ctx.register(full, value, {"role": "bound_parameter", "component": self._path,
                                       "decl": d, "name": full, "binding": value})
            return
        arr = _check_param_value(full, value, d)
        if d.shape == ():
            sym = ca.SX.sym(full)
            ctx.register(full, sym, {"role": "parameter", "component": self._path, "decl": d,
                                     "value": float(arr), "name": full, "source": d._source})
            self.__dict__[name] = sym
            return
        syms = []
        for ename, idx in _element_names(full, d.shape):
            s = ca.SX.sym(ename)
            ctx.register(ename, s, {"role": "parameter", "component": self._path, "decl": d,
                                    "value": float(arr[idx]), "name": ename,
                                    "source": d._source})
            syms.append(s)
        self.__dict__[name] = _assemble(syms, d.shape)

    def _make_variable(self, ctx: _Context, name: str, d: Variable, local: dict,
                       used: set[str], nested: dict | None = None) -> None:
        full = self._qual(name)
        if nested and name in nested:
            used.add(name)
            with _modifying(full):
                d = d.copy_with(**{k: self._resolve_binding(v)
                                   for k, v in nested[name].items()})
        if name in local:
            used.add(name)
            m = self._resolve_binding(local[name])
            with _modifying(full):
                if isinstance(m, dict):
                    d = d.copy_with(**m)
                elif isinstance(m, Variable):
                    d = m
                else:
                    d = d.copy_with(start=m)
        syms = []
        for ename, idx in _element_names(full, d.shape):
            s = ca.SX.sym(ename)
            try:
                start = _broadcast(d.start, d.shape, idx)
            except ModelDefinitionError as exc:
                raise ModelDefinitionError(f"start value of {full}: {exc}") from None
            if start is not None and not isinstance(start, (ca.SX,)):
                try:
                    start = float(start)
                except (TypeError, ValueError) as exc:
                    raise ParameterError(f"{ename}: start value {start!r} is not a number",
                                         path=ename, value=start) from exc
            info = {"role": "variable", "kind": d.kind, "component": self._path, "decl": d,
                    "name": ename, "start": start, "source": d._source, "member": name,
                    "connector": self if isinstance(self, Connector) else None}
            ctx.register(ename, s, info)
            syms.append(s)
            if isinstance(self, Connector):
                self._conn_members.setdefault(name, {"decl": d, "symbols": []})
                self._conn_members[name]["symbols"].append(s)
            else:
                self._own_vars.append(ename)
        self.__dict__[name] = _assemble(syms, d.shape)

    def _make_child(self, ctx: _Context, name: str, d: Any, local: dict, nested: dict,
                    used: set[str]) -> None:
        full = self._qual(name)
        child_mods = dict(nested.get(name, {}))
        if name in nested:
            used.add(name)
        if name in local:
            used.add(name)
            v = local[name]
            if isinstance(v, dict):
                child_mods.update(v)
            elif isinstance(v, Component) and not v._elaborated:
                d = v  # redeclaration with another template
            else:
                raise ParameterError(f"modification of component {full} must be a dict of "
                                     f"modifications or a component, got {v!r}", path=full)
        if isinstance(d, ArrayDecl):
            size = d.size
            if isinstance(size, str):
                if size not in self.__dict__:
                    raise ModelDefinitionError(f"{full}: array size {size!r} is not a "
                                               f"structural parameter of {type(self).__name__}")
                size = self.__dict__[size]
            if not isinstance(size, numbers.Integral) or size < 0:
                raise ParameterError(f"{full}: array size must be a non-negative integer, "
                                     f"got {size!r}", path=full)
            # "ports.p" modifies every element, "ports[1].p" one of them
            elems = []
            for i in range(int(size)):
                emods = dict(child_mods)
                key = f"{name}[{i}]"
                if key in nested:
                    emods.update(nested[key])
                    used.add(key)
                if key in local and isinstance(local[key], dict):
                    emods.update(local[key])
                    used.add(key)
                e = d.template._instantiate(f"{full}[{i}]", self, ctx, emods)
                elems.append(e)
                self._children.append(e)
            arr = ComponentArray(full, elems)
            self.__dict__[name] = arr
            return
        if d._elaborated:
            raise ModelDefinitionError(f"{full}: a component instance can only be declared once")
        child = d._instantiate(full, self, ctx, child_mods)
        self.__dict__[name] = child
        self._children.append(child)


class ComponentArray:
    """An elaborated array of connectors or components (``ports[0]``, ``len(ports)``)."""

    def __init__(self, path: str, items: list[Component]) -> None:
        self._path = path
        self._items = items

    def __getitem__(self, i: int) -> Component:
        try:
            return self._items[i]
        except IndexError:
            raise UnknownNameError(f"{self._path}[{i}]: index out of range (size "
                                   f"{len(self._items)})", path=f"{self._path}[{i}]") from None

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator[Component]:
        return iter(self._items)

    def __repr__(self) -> str:
        return f"<array {self._path} of {len(self._items)}>"


def _expand_mods(mods: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}`` (component instances and other values kept)."""
    out: dict[str, Any] = {}
    for key, value in mods.items():
        full = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and value and all(isinstance(k, str) for k in value):
            out.update(_expand_mods(value, full))
        else:
            out[full] = value
    return out


def _assemble(syms: list[ca.SX], shape: tuple[int, ...]) -> ca.SX:
    if shape == ():
        return syms[0]
    if len(shape) == 1:
        return ca.vertcat(*syms)
    rows = [ca.horzcat(*syms[i * shape[1]:(i + 1) * shape[1]]) for i in range(shape[0])]
    return ca.vertcat(*rows)


def _check_param_value(full: str, value: Any, d: Parameter) -> np.ndarray:
    if isinstance(value, bool) or isinstance(value, (str, bytes)) or value is None:
        raise ParameterError(f"parameter {full}: expected a number, got {value!r} "
                             f"({type(value).__name__})", path=full, value=value)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"parameter {full}: expected a number, got {value!r} "
                             f"({type(value).__name__})", path=full, value=value) from None
    want = d.shape
    if want == () and arr.ndim != 0:
        raise ParameterError(f"parameter {full}: expected a scalar, got shape {arr.shape}",
                             path=full, value=value)
    if want != () and arr.ndim != 0 and arr.shape != want:
        raise ParameterError(f"parameter {full}: expected shape {want}, got {arr.shape}",
                             path=full, value=value)
    if want != () and arr.ndim == 0:
        arr = np.full(want, float(arr))
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"parameter {full}: value {value!r} is not finite", path=full,
                             value=value)
    if d.min is not None and np.any(arr < d.min):
        raise ParameterError(f"parameter {full} = {value!r} is below its minimum {d.min}"
                             f"{' ' + d.unit if d.unit else ''}", path=full, value=value)
    if d.max is not None and np.any(arr > d.max):
        raise ParameterError(f"parameter {full} = {value!r} is above its maximum {d.max}"
                             f"{' ' + d.unit if d.unit else ''}", path=full, value=value)
    return arr


class Connector(Component):
    """Base class of connectors: declare ``Potential``, ``Flow`` and ``Stream`` members."""

    def _signature(self) -> tuple:
        return tuple((n, m["decl"].kind if m["decl"].kind not in ("input", "output") else "signal",
                      m["decl"].shape) for n, m in self._conn_members.items())

    def _describe(self) -> str:
        return ", ".join(f"{k} {n}" for n, k, _ in self._signature())

    def _flow_symbols(self) -> list[ca.SX]:
        return [s for m in self._conn_members.values() if m["decl"].kind == "flow"
                for s in m["symbols"]]

    def _members(self, kind: str) -> list[tuple[str, list[ca.SX]]]:
        return [(n, m["symbols"]) for n, m in self._conn_members.items()
                if m["decl"].kind == kind]


class Model(Component):
    """Base class of models: declare parameters, variables, connectors and components.

    Subclasses write ``equations(self)`` returning or yielding ``lhs == rhs`` equations and
    ``connect(a, b)`` statements. A class declared ``class X(Model, partial=True)`` is partial:
    it can be extended but not compiled.
    """

    def equations(self) -> Iterable[Any]:
        """The equations of this component (none by default)."""
        return []

    def initial_equations(self) -> Iterable[Any]:
        """Equations that hold at the start time only (none by default)."""
        return []


def partial(cls: type) -> type:
    """Class decorator marking a model as partial (equivalent to ``partial=True``)."""
    cls._partial = True
    return cls


def check_instantiable(model: Component) -> None:
    """Raise :class:`PartialModelError` if ``model`` (or any component in it) is partial."""
    if type(model)._partial:
        raise PartialModelError(
            f"{type(model).__name__} is a partial model and cannot be compiled; compile a "
            f"model that extends it ({type(model)._class_source})")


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


def _innermost_frame(gen: Any):
    frame = gen.gi_frame
    sub = getattr(gen, "gi_yieldfrom", None)
    while sub is not None and hasattr(sub, "gi_frame") and sub.gi_frame is not None:
        frame = sub.gi_frame
        sub = getattr(sub, "gi_yieldfrom", None)
    return frame


def collect_equations(inst: Model, method: str, ctx: _Context) -> list[RawEquation]:
    """Run ``inst.equations()`` (or ``initial_equations``) and turn its items into equations."""
    out: list[RawEquation] = []
    fn = getattr(type(inst), method)
    code = fn.__code__
    default_src = f"{code.co_filename}:{code.co_firstlineno}"
    prev = ctx.current
    ctx.current = inst
    try:
        result = getattr(inst, method)()
        if inspect.isgenerator(result):
            gen = result
            while True:
                try:
                    item = next(gen)
                except StopIteration:
                    break
                frame = _innermost_frame(gen)
                if frame is not None:
                    src = f"{frame.f_code.co_filename}:{frame.f_lineno}"
                    cls = _class_of(frame.f_code.co_qualname)
                else:
                    src, cls = default_src, type(inst).__name__
                _add_items(out, item, inst, cls, src)
        elif result is None:
            pass
        else:
            _add_items(out, result, inst, _class_of(code.co_qualname), default_src)
    except (ModelDefinitionError, ParameterError):
        raise
    except Exception as exc:
        raise ModelDefinitionError(
            f"error while evaluating {type(inst).__name__}.{method}() of "
            f"{inst._path or '<top>'}: {type(exc).__name__}: {exc}") from exc
    finally:
        ctx.current = prev
    return out


def _add_items(out: list[RawEquation], item: Any, inst: Model, cls: str, src: str) -> None:
    if isinstance(item, Connection) or item is None:
        return
    if isinstance(item, (list, tuple)):
        for i in item:
            _add_items(out, i, inst, cls, src)
        return
    if isinstance(item, Equation):
        lhs, rhs = ca.SX(item.lhs), ca.SX(item.rhs)
        if lhs.shape != rhs.shape and not (lhs.is_scalar() or rhs.is_scalar()):
            raise ModelDefinitionError(f"equation {item.name or ''} in {inst._path or '<top>'} "
                                       f"at {src}: shapes {lhs.shape} and {rhs.shape} differ")
        diff = lhs - rhs
        n = diff.numel()
        lhs = ca.repmat(lhs, *diff.shape) if lhs.is_scalar() and n > 1 else lhs
        rhs = ca.repmat(rhs, *diff.shape) if rhs.is_scalar() and n > 1 else rhs
        for k in range(n):
            nm = item.name if n == 1 else f"{item.name}[{k}]" if item.name else ""
            out.append(RawEquation(ca.vec(lhs)[k], ca.vec(rhs)[k], inst._path, cls, src, nm))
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
            if e.is_constant():
                raise ModelDefinitionError(
                    f"equation in {inst._path or '<top>'} ({cls}) at {src} simplified to the "
                    f"constant {float(e)}: both sides are identical or numeric.")
            if e.op() != ca.OP_EQ:
                raise ModelDefinitionError(
                    f"item in {inst._path or '<top>'} ({cls}) at {src} is not an equation: "
                    f"{e} (write lhs == rhs)")
            out.append(RawEquation(e.dep(0), e.dep(1), inst._path, cls, src))
        return
    raise ModelDefinitionError(
        f"{type(inst).__name__}.equations() of {inst._path or '<top>'} at {src} produced "
        f"{item!r} ({type(item).__name__}), which is not an equation or connect()")


__all__ = [
    "time", "Variable", "Potential", "Flow", "Stream", "Input", "Output", "Parameter",
    "Constant", "StructuralParameter", "Connector", "Model", "partial", "connect", "der",
    "inStream", "actualStream", "Eq", "Equation", "ComponentArray",
]

