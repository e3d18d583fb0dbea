"""Elaboration: from a model template to an instance tree with symbols and equations.

A model written in :mod:`acausal.lang` is a class; ``Valve(D=0.1)`` is a *template* that only
records modifications. Elaboration is the compiler's first pass:

1. :func:`instantiate` (through :func:`elaborate`, recursively) creates the *instance tree*:
   one elaborated instance per component and connector, each with its dotted path, one CasADi
   symbol per scalar parameter and variable, the modifications resolved (an outer
   modification wins over an inner one, ``lambda parent: ...`` bindings are evaluated on the
   parent), structural parameters set before ``setup()`` runs;
2. :func:`~acausal.compiler.frontend.collect.collect_equations` runs every model's
   ``equations()`` and ``initial_equations()``
   and turns what they return or yield into scalar :class:`RawEquation` records with the
   component path, class and source line that produced each; the hybrid items (issue 12:
   discrete equations, when clauses, asserts) are checked and kept apart
   (:func:`collect_items`), and ``pre()`` of a continuous variable outside a when body and a
   discrete variable assigned twice are reported with the component and line.

:func:`elaborate_model` does both and returns an :class:`Elaboration`. All symbols and the
``der()``/``inStream()``/``connect()`` records go to one :class:`~acausal.lang.Recorder`,
which is active (:func:`~acausal.lang.recording`) while the user's code runs.

While models are elaborated, CasADi's ``SX`` arithmetic takes a fast path
(:func:`~acausal.compiler.frontend.fast_sx.fast_sx_operators`); it is installed for the
duration of an elaboration only.
"""

from __future__ import annotations

import contextlib
import inspect
import math
import numbers
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from acausal.compiler.frontend.collect import RawEquation, collect_active
from acausal.compiler.frontend.fast_sx import fast_sx_operators
from acausal.compiler.frontend.flat import FlatAssert, FlatWhen
from acausal.errors import (
    ModelDefinitionError,
    ParameterError,
    PartialModelError,
    UnknownNameError,
)
from acausal.lang.components import Component, ComponentArray, Connector, Model
from acausal.lang.declarations import (
    ArrayDecl,
    Constant,
    Input,
    Parameter,
    StructuralParameter,
    Variable,
)
from acausal.lang.operators import connect_signature
from acausal.lang.recording import Recorder, recording
from acausal.units import convert_value

_MISSING = object()

#: The modifications of an instance that has none (read only: never written to).
_NO_MODS: dict[str, Any] = {}

#: ``casadi.SX.sym`` without its Python wrapper (one frame less per symbol).
_sym = getattr(getattr(ca, "_casadi", None), "GenSX_sym", None) or ca.SX.sym


# --------------------------------------------------------------------------------------
# Instantiation and modifications
# --------------------------------------------------------------------------------------


def elaborate(template: Component, path: str, parent: Component | None, recorder: Recorder,
              outer_mods: dict[str, Any]) -> Component:
    """The elaborated instance of ``template`` at ``path`` below ``parent``.

    Creates a new instance of the template's class (the template itself is not changed, so
    one template can be elaborated several times), applies the template's modifications and
    ``outer_mods`` on top of them, and creates its members (symbols registered in
    ``recorder``) and, recursively, its sub-components and connectors.
    """
    cls = type(template)
    inst = object.__new__(cls)
    inst.__dict__.update({"_modifications": {}, "_elaborated": True, "_path": path,
                          "_parent": parent, "_order": template._order,
                          "_source": template._source, "_children": [],
                          "_conn_members": {}, "_own_vars": []})
    recorder.instances.append(inst)
    if cls._partial:  # reported once the whole tree exists (_check_no_partial)
        recorder.partial_instances.append(inst)
    # dict modifications are expanded to dotted paths first, so that an outer
    # modification of ``a.b.k`` wins over an inner ``a=Mid(b={"k": ...})``
    inner = template._modifications
    mods = _expand_mods(inner) if inner else {}
    if outer_mods:
        mods.update(_expand_mods(outer_mods))  # modifications from outside win
    _elaborate_members(inst, recorder, mods)
    return inst


def _split_mods(inst: Component, mods: dict[str, Any]) -> tuple[dict[str, Any], dict[str, dict]]:
    """Split dotted modifications into those of ``inst``'s own members (``local``) and those
    of its sub-components (``nested``, by the sub-component's name)."""
    local: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for key, value in mods.items():
        if not isinstance(key, str) or not key:
            raise ParameterError(f"modification key {key!r} in {inst._path or '<top>'} "
                                 "must be a non-empty string", path=str(key))
        head, _, rest = key.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            local[head] = value
    return local, nested


def _member_plan(decls: dict[str, Any]) -> list[tuple[str, Any, int, Any]]:
    """The members of ``decls`` in creation order, each with its kind: 0 parameter, 1
    constant, 2 variable, 3 component or array (structural parameters and other entries are
    left out; they are set before ``setup()``). Parameters and constants come first, then
    variables, then the rest, each in declaration order.

    Kinds 4 (a scalar continuous variable, not an ``Input``), 5 (a scalar parameter) and 6
    (a component, not an array) may take the fast paths of :func:`_elaborate_members` when
    unmodified; the fourth entry of a kind 4 or 5 is its registry record less what differs
    per instance (copied for each)."""
    ordered = sorted(decls.items(), key=lambda kv: kv[1]._order)
    phase = {Parameter: 0, Constant: 0, Variable: 1}
    ordered.sort(key=lambda kv: next((p for t, p in phase.items() if isinstance(kv[1], t)), 2))
    plan = []
    for name, d in ordered:
        if isinstance(d, StructuralParameter):
            continue
        kind = (0 if isinstance(d, Parameter) else 1 if isinstance(d, Constant) else
                2 if isinstance(d, Variable) else
                3 if isinstance(d, (Component, ArrayDecl)) else -1)
        record = None
        if kind == 2 and d.shape == () and d.kind != "discrete" and not isinstance(d, Input):
            kind = 4
            record = {"role": "variable", "kind": d.kind, "component": "", "decl": d,
                      "name": "", "start": None, "source": d._source, "member": name,
                      "connector": None}
        elif kind == 0 and d.shape == ():
            kind = 5
            record = {"role": "parameter", "component": "", "decl": d, "value": 0.0,
                      "name": "", "source": d._source}
        elif kind == 3 and isinstance(d, Component):
            kind = 6
        if kind >= 0:
            plan.append((name, d, kind, record))
    return plan


def _plain_value(d: Variable | Parameter, kind: int) -> bool:
    """Whether the value of an unmodified member of kind 4 or 5 lets it take the fast
    path: no start or a float one for a variable (nothing to convert), a finite float or
    int within the bounds for a parameter (what :func:`_check_param_value` accepts
    as is). Read at each elaboration: a declaration's start or default may be changed."""
    if kind == 4:
        v = d.start
        return v is None or type(v) is float
    v = d.default
    return (type(v) in (float, int) and math.isfinite(v)
            and (d.min is None or v >= d.min) and (d.max is None or v <= d.max))


def _class_plan(cls: type) -> tuple[list[tuple[str, Any]], list[tuple[str, Any, int, Any]]]:
    """The structural parameters and the :func:`_member_plan` of ``cls``'s class-level
    declarations, worked out once per class (kept on the class: elaborating a model with
    thousands of instances of one class sorts its declarations once, not per instance)."""
    cached = cls.__dict__.get("_elaboration_plan")
    if cached is not None and cached[0] is cls._declarations:
        return cached[1], cached[2]
    decls = cls._declarations
    structural = [(n, d) for n, d in decls.items() if isinstance(d, StructuralParameter)]
    plan = _member_plan(decls)
    type.__setattr__(cls, "_elaboration_plan", (decls, structural, plan))
    return structural, plan


#: Per connector class: its member plan and the :func:`~acausal.lang.operators.connect_signature`
#: of an instance whose members are the plan's declarations unmodified.
_CONNECT_SIGNATURES: dict[type, tuple[list, tuple]] = {}


def _elaborate_members(inst: Component, rec: Recorder, mods: dict[str, Any]) -> None:
    """Create the members of ``inst`` in declaration order: replaced plain attributes and
    structural parameters first, then ``setup()``, parameters and constants, variables, and
    sub-components; a modification that names nothing is an error."""
    cls = type(inst)
    local, nested = _split_mods(inst, mods) if mods else (_NO_MODS, _NO_MODS)
    decls = cls._declarations
    cached = cls.__dict__.get("_elaboration_plan")
    if cached is not None and cached[0] is decls:
        structural, plan = cached[1], cached[2]
    else:
        structural, plan = _class_plan(cls)
    used: set[str] = set()
    # plain (non-declaration) class attributes may be replaced, e.g. a medium object
    for key in list(local) if local else ():
        if key in decls:
            continue
        attr = inspect.getattr_static(cls, key, _MISSING)
        if attr is _MISSING or inspect.isfunction(attr) or isinstance(
                attr, (property, staticmethod, classmethod)):
            continue
        inst.__dict__[key] = _resolve_binding(inst, local[key])
        used.add(key)
    # structural parameters first: they may size arrays
    for name, d in structural:
        value = local.get(name, d.default)
        if name in local:
            used.add(name)
            value = _resolve_binding(inst, value)
        if d.type is not None and not isinstance(value, d.type):
            raise ParameterError(
                f"{inst._qual(name)}: expected {d.type.__name__}, got {value!r}",
                path=inst._qual(name), value=value)
        inst.__dict__[name] = value
    inst.setup()
    extra = inst.__dict__.get("_extra_decls")
    if extra:
        decls = dict(decls)
        decls.update(extra)
        plan = _member_plan(decls)
    units: list[tuple[str, Any]] = []  # (unit, shape) of each member: see below
    path = inst._path
    is_conn = isinstance(inst, Connector)
    by_name = rec.by_name
    inst_dict = inst.__dict__
    plain = not extra  # every variable of the class plan takes the fast path
    for name, d, kind, record in plan:
        if ((kind == 4 or kind == 5) and name not in local and name not in nested
                and _plain_value(d, kind)):
            # the common case inlined: an unmodified scalar variable or parameter (what
            # _make_variable / _make_parameter do for it, without their checks)
            full = f"{path}.{name}" if path else name
            if full in by_name:
                raise ModelDefinitionError(f"duplicate name {full!r}")
            s = _sym(full)
            info = record.copy()  # the keys in the order of the general path's record
            info["component"] = path
            info["name"] = full
            if kind == 4:
                info["start"] = d.start
                if is_conn:
                    info["connector"] = inst
                    inst._conn_members[name] = {"decl": d, "symbols": [s]}
                else:
                    inst._own_vars.append(full)
            else:
                info["value"] = float(d.default)
            info["symbol"] = s
            by_name[full] = info
            inst_dict[name] = s
            units.append((d.unit, ()))
        elif kind == 0 or kind == 5:
            _make_parameter(inst, rec, name, d, local, used)
            units.append((d.unit, d.shape))
        elif kind == 1:
            if name in local:
                raise ParameterError(f"{inst._qual(name)} is a Constant and cannot be "
                                     "modified", path=inst._qual(name))
            inst.__dict__[name] = _make_constant(inst, rec, name, d)
            units.append((getattr(d, "unit", ""), ()))
        elif kind == 2 or kind == 4:
            plain = False
            d = _make_variable(inst, rec, name, d, local, used, nested)
            units.append((d.unit, d.shape))
        elif (kind == 6 and name not in local and name not in nested
              and not d._elaborated):
            # an unmodified sub-component or connector (what _make_child does for it)
            child = elaborate(d, f"{path}.{name}" if path else name, inst, rec, {})
            inst_dict[name] = child
            inst._children.append(child)
        else:
            _make_child(inst, rec, name, d, local, nested, used)
    # the units of the instance's own members, in order: with its class and its children's,
    # the unit check's signature of the instance (components alike in it are checked once)
    inst._unit_members = tuple(units)
    if plain and is_conn:
        # the members are the class's declarations: the connect() signature is the class's
        hit = _CONNECT_SIGNATURES.get(cls)
        if hit is None or hit[0] is not plan:
            hit = _CONNECT_SIGNATURES[cls] = (plan, connect_signature(inst))
        inst_dict["_connect_signature"] = hit[1]
    if not local and not nested:
        return
    unknown = [k for k in local if k not in used]
    unknown += [k for k in nested if k not in used]
    if unknown:
        key = unknown[0]
        full = inst._qual(key)
        raise UnknownNameError(
            f"modification {full!r}: {type(inst).__name__} {inst._path or '<top>'!r} has "
            f"no parameter, variable or component {key!r}", path=full, name=key,
            candidates=list(decls))


def _make_constant(inst: Component, rec: Recorder, name: str, d: Constant) -> Any:
    """The value of constant ``name``: the number itself, or for a scalar constant with a
    unit a symbol (role "constant") that flattening replaces by the number after the unit
    check."""
    if not d.unit or isinstance(d.value, (bool, str)) or np.ndim(d.value) != 0:
        return d.value
    try:
        value = float(d.value)
    except (TypeError, ValueError):
        return d.value
    full = inst._qual(name)
    sym = ca.SX.sym(full)
    rec.register(full, sym, {"role": "constant", "component": inst._path, "decl": d,
                             "value": value, "name": full, "source": d._source})
    return sym


def _resolve_binding(inst: Component, value: Any) -> Any:
    """A plain function or lambda as a modification is evaluated on the parent instance,
    so that ``Piston(m=lambda parent: parent.m_piston)`` binds to the parent's parameter."""
    if inspect.isfunction(value) or inspect.ismethod(value):
        return value(inst._parent)
    return value


def _make_parameter(inst: Component, rec: Recorder, name: str, d: Parameter, local: dict,
                    used: set[str]) -> None:
    """Create the parameter ``name`` of ``inst``: one symbol per element with its checked
    value, or a binding to an expression of other parameters."""
    full = inst._qual(name)
    value = d.default
    if name in local:
        used.add(name)
        value = _resolve_binding(inst, local[name])
    if value is None:
        raise ParameterError(f"parameter {full} has no value: give a default or set it "
                             f"({type(inst).__name__}({name}=...))", path=full)
    if isinstance(value, ca.SX):
        # binding to an expression of other parameters (e.g. the parent's)
        if value.shape != ((1, 1) if d.shape == () else
                           (d.shape + (1,))[:2]):
            raise ParameterError(f"parameter {full}: bound expression has shape "
                                 f"{value.shape}, expected {d.shape or 'scalar'}", path=full)
        inst.__dict__[name] = value
        rec.register(full, value, {"role": "bound_parameter", "component": inst._path,
                                   "decl": d, "name": full, "binding": value})
        return
    arr = _check_param_value(full, value, d)
    if d.shape == ():
        sym = ca.SX.sym(full)
        rec.register(full, sym, {"role": "parameter", "component": inst._path, "decl": d,
                                 "value": float(arr), "name": full, "source": d._source})
        inst.__dict__[name] = sym
        return
    syms = []
    for ename, idx in _element_names(full, d.shape):
        s = ca.SX.sym(ename)
        rec.register(ename, s, {"role": "parameter", "component": inst._path, "decl": d,
                                "value": float(arr[idx]), "name": ename,
                                "source": d._source})
        syms.append(s)
    inst.__dict__[name] = _assemble(syms, d.shape)


def _make_variable(inst: Component, rec: Recorder, name: str, d: Variable, local: dict,
                   used: set[str], nested: dict | None = None) -> Variable:
    """Create the variable ``name`` of ``inst`` (one symbol per element) with its
    modified attributes; a connector's variables become its connection members. Returns
    the declaration as modified."""
    full = inst._qual(name)
    declared_input = isinstance(d, Input)  # as declared: what the local balance counts
    if nested and name in nested:
        used.add(name)
        with _modifying(full):
            d = d.copy_with(**{k: _resolve_binding(inst, v)
                               for k, v in nested[name].items()})
    if name in local:
        used.add(name)
        m = _resolve_binding(inst, local[name])
        with _modifying(full):
            if isinstance(m, dict):
                d = d.copy_with(**m)
            elif isinstance(m, Variable):
                d = m
            else:
                d = d.copy_with(start=m)
    discrete = d.kind == "discrete"
    is_conn = isinstance(inst, Connector)
    if discrete and is_conn:
        raise ModelDefinitionError(f"{full} at {d._source}: a Discrete variable cannot be "
                                   "a connector member")
    syms = []
    shape = d.shape
    for ename, idx in ([(full, ())] if shape == () else _element_names(full, shape)):
        s = ca.SX.sym(ename)
        if shape == ():
            start = d.start
        else:
            try:
                start = _broadcast(d.start, shape, idx)
            except ModelDefinitionError as exc:
                raise ModelDefinitionError(f"start value of {full}: {exc}") from None
        if start is not None and type(start) is not float and not isinstance(start, ca.SX):
            try:
                start = float(start)
            except (TypeError, ValueError) as exc:
                raise ParameterError(f"{ename}: start value {start!r} is not a number",
                                     path=ename, value=start) from exc
        if discrete and start is None:
            start = 0.0
        info = {"role": "discrete" if discrete else "variable", "kind": d.kind,
                "component": inst._path, "decl": d,
                "name": ename, "start": start, "source": d._source, "member": name,
                "connector": inst if is_conn else None}
        rec.register(ename, s, info)
        if discrete:
            rec.discrete.add(ename)
        syms.append(s)
        if not is_conn:
            inst._own_vars.append(ename)
    if is_conn and syms:
        inst._conn_members[name] = {"decl": d, "symbols": list(syms)}
    inst.__dict__[name] = _assemble(syms, shape)
    if declared_input and not is_conn:
        inst._n_input_vars = inst.__dict__.get("_n_input_vars", 0) + len(syms)
    return d


def _make_child(inst: Component, rec: Recorder, name: str, d: Any, local: dict, nested: dict,
                used: set[str]) -> None:
    """Elaborate the sub-component (or array of them) ``name`` of ``inst`` with the
    modifications addressed to it; a component given as modification redeclares it."""
    full = inst._qual(name)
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
            if size not in inst.__dict__:
                raise ModelDefinitionError(f"{full}: array size {size!r} is not a "
                                           f"structural parameter of {type(inst).__name__}")
            size = inst.__dict__[size]
        if not isinstance(size, numbers.Integral) or size < 0:
            raise ParameterError(f"{full}: array size must be a non-negative integer, "
                                 f"got {size!r}", path=full)
        # "ports.p" modifies every element, "ports[1].p" one of them
        elems = []
        if not child_mods and not nested and not local:  # no modification of any element
            tmpl, children = d.template, inst._children
            for i in range(int(size)):
                e = elaborate(tmpl, f"{full}[{i}]", inst, rec, _NO_MODS)
                elems.append(e)
                children.append(e)
            inst.__dict__[name] = ComponentArray(full, elems)
            return
        for i in range(int(size)):
            emods = dict(child_mods)
            key = f"{name}[{i}]"
            if key in nested:
                emods.update(nested[key])
                used.add(key)
            if key in local and isinstance(local[key], dict):
                emods.update(local[key])
                used.add(key)
            e = elaborate(d.template, f"{full}[{i}]", inst, rec, emods)
            elems.append(e)
            inst._children.append(e)
        arr = ComponentArray(full, elems)
        inst.__dict__[name] = arr
        return
    if d._elaborated:
        raise ModelDefinitionError(f"{full}: a component instance can only be declared once")
    child = elaborate(d, full, inst, rec, child_mods)
    inst.__dict__[name] = child
    inst._children.append(child)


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
    """The scalar symbols of a member as one SX of its declared shape."""
    if shape == ():
        return syms[0]
    if len(shape) == 1:
        return ca.vertcat(*syms)
    rows = [ca.horzcat(*syms[i * shape[1]:(i + 1) * shape[1]]) for i in range(shape[0])]
    return ca.vertcat(*rows)


def _check_param_value(full: str, value: Any, d: Parameter) -> np.ndarray:
    """The value of parameter ``full`` as a float array of its shape, checked against the
    declaration (a finite number, the right shape, within ``min``/``max``)."""
    if isinstance(value, str) and d.shape == ():  # "2 bar": converted to the declared unit
        try:
            value = convert_value(value, d.unit, f"parameter {full}")
        except ValueError as exc:
            raise ParameterError(str(exc), path=full, value=value) from None
    if d.shape == () and type(value) in (float, int) and math.isfinite(value) and (
            d.min is None or value >= d.min) and (d.max is None or value <= d.max):
        return np.float64(value)  # the common case, without numpy's checks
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


def _element_names(name: str, shape: tuple[int, ...]) -> list[tuple[str, tuple[int, ...]]]:
    """The scalar names and indices of a member: ``r[0]``, ``R[1,2]`` (``x`` if scalar)."""
    if shape == ():
        return [(name, ())]
    if len(shape) == 1:
        return [(f"{name}[{i}]", (i,)) for i in range(shape[0])]
    return [(f"{name}[{i},{j}]", (i, j)) for i in range(shape[0]) for j in range(shape[1])]


def _broadcast(value: Any, shape: tuple[int, ...], index: tuple[int, ...]) -> Any:
    """Element ``index`` of ``value`` for a member of ``shape`` (a scalar applies to all)."""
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
# The elaboration pass
# --------------------------------------------------------------------------------------


def instantiate(model: Component | type, overrides: Mapping[str, Any] | None = None
                ) -> tuple[Model, Recorder]:
    """Elaborate ``model`` (a class or a configured instance) with dotted-path overrides.

    Returns the top instance of the instance tree and the recorder holding its symbols.
    """
    if isinstance(model, type):
        if not issubclass(model, Model):
            raise ModelDefinitionError(f"{model.__name__} is not a Model subclass")
        if model._partial:
            raise PartialModelError(
                f"{model.__name__} is a partial model and cannot be compiled or flattened; "
                f"extend it and complete it first ({model._class_source})")
        template = model()
    elif isinstance(model, Model):
        template = model
        if type(model)._partial:
            raise PartialModelError(
                f"{type(model).__name__} is a partial model and cannot be compiled or "
                f"flattened; extend it and complete it first ({type(model)._class_source})")
    else:
        raise ModelDefinitionError(f"cannot flatten {model!r}: expected a Model class or instance")
    if template._elaborated:
        raise ModelDefinitionError("this model instance is already elaborated")
    rec = Recorder()
    with fast_sx_operators(), recording(rec):
        top = elaborate(template, "", None, rec, dict(overrides or {}))
    _check_no_partial(rec.partial_instances)
    top.__dict__["_instances"] = rec.instances  # the tree in walk() order
    return top, rec


def _check_no_partial(found: list[Component]) -> None:
    """Raise :class:`PartialModelError` for the first model instance of the tree (in the
    order of :func:`walk`, which is the order :func:`elaborate` creates them in) whose class
    is partial; ``found`` lists the instances of partial classes, as created."""
    for c in found:
        if isinstance(c, Model):
            raise PartialModelError(
                f"component {c._path} is an instance of the partial model "
                f"{type(c).__name__}; use a complete model that extends it")


def walk(inst: Component) -> Iterator[Component]:
    """Every instance of the tree rooted at ``inst``, depth first in declaration order.

    For the top of a tree :func:`instantiate` made, the list of its instances in the order
    :func:`elaborate` created them, which is this order (each instance is created before
    its members' instances, those in declaration order)."""
    order = inst.__dict__.get("_instances")
    if order is not None:
        return iter(order)
    return _walk(inst)


def _walk(inst: Component) -> Iterator[Component]:
    stack = [inst]
    while stack:
        c = stack.pop()
        yield c
        stack.extend(reversed(c._children))


@dataclass
class Elaboration:
    """What elaboration produces: the instance tree, its symbols and its equations.

    ``equations`` and ``initial_equations`` are in instance-tree order (:func:`walk`), each
    model's in the order it wrote them; ``per_component`` counts each model's own equations
    (the local balance check compares them with its unknowns; a discrete equation counts one,
    a when clause one per discrete variable it assigns). ``discrete_equations``, ``whens``
    and ``asserts`` are the hybrid items (not in ``equations``). The connection equations are
    not here: :mod:`acausal.compiler.frontend.connections` builds them from
    ``recorder.connections``.
    """

    top: Model
    recorder: Recorder
    equations: list[RawEquation] = field(default_factory=list)
    initial_equations: list[RawEquation] = field(default_factory=list)
    per_component: dict[str, int] = field(default_factory=dict)
    discrete_equations: list[RawEquation] = field(default_factory=list)
    whens: list[FlatWhen] = field(default_factory=list)
    asserts: list[FlatAssert] = field(default_factory=list)


def elaborate_model(model: Component | type, overrides: Mapping[str, Any] | None = None
                    ) -> Elaboration:
    """Instantiate ``model`` and collect the equations and initial equations of every model
    instance in it, in the order of :func:`walk` (with the fast SX operators installed)."""
    with fast_sx_operators():
        top, rec = instantiate(model, overrides)
        out = Elaboration(top, rec)
        with recording(rec):
            _collect_tree(out, top, rec)
        _check_pre_outside_when(out, rec)
        _check_single_assignment(out)
    return out


def _collect_tree(out: Elaboration, top: Model, rec: Recorder) -> None:
    """Collect into ``out`` the equations and initial equations of every model instance of
    the tree rooted at ``top``, in the order of :func:`walk` (``rec`` active)."""
    no_initial = Model.initial_equations
    per_component = out.per_component
    for c in walk(top):
        if not isinstance(c, Model):
            continue
        items = collect_active(c, "equations", rec)
        equations = items.equations
        out.equations.extend(equations)
        if items.discrete_equations or items.whens or items.asserts:
            out.discrete_equations.extend(items.discrete_equations)
            out.whens.extend(items.whens)
            out.asserts.extend(items.asserts)
            # Modelica's count: a discrete equation is one equation, a when clause one per
            # variable it assigns
            per_component[c._path] = (len(equations) + len(items.discrete_equations)
                                      + sum(len(w.assigned()) for w in items.whens))
        else:
            per_component[c._path] = len(equations)
        if type(c).initial_equations is not no_initial:  # the default has none
            out.initial_equations.extend(collect_active(c, "initial_equations", rec).equations)


def _check_single_assignment(el: Elaboration) -> None:
    """Each discrete variable is assigned by at most one when clause or discrete equation
    (Modelica's single-assignment rule): raise naming both places otherwise."""
    seen: dict[str, str] = {}

    def place(comp: str, cls: str, src: str, what: str) -> str:
        return f"{what} in {comp or '<top>'} ({cls}) at {src}"

    items = [(e.lhs.name(), place(e.component, e.cls, e.source, "a discrete equation"))
             for e in el.discrete_equations]
    items += [(n, place(w.component, w.cls, w.source, "a when clause"))
              for w in el.whens for n in w.assigned()]
    for name, where in items:
        if name in seen:
            raise ModelDefinitionError(
                f"the discrete variable {name} is assigned twice: by {seen[name]} and by "
                f"{where} (a discrete variable is assigned by one when clause or one "
                "discrete equation)")
        seen[name] = where


def _check_pre_outside_when(el: Elaboration, rec: Recorder) -> None:
    """``pre()`` of a continuous variable is allowed only in when bodies: raise
    :class:`ModelDefinitionError` naming the variable, component and line where it is used
    elsewhere (an equation, a discrete equation, an assert or a when condition)."""
    cont = {f"pre({n})": n for n in rec.pres if rec.by_name[f"pre({n})"]["continuous"]}
    if not cont:
        return
    syms = ca.vertcat(*[rec.by_name[p]["symbol"] for p in cont])
    where: list[tuple[Any, str, str, str]] = []
    where += [(e.rhs - e.lhs, e.component, e.cls, e.source)
              for e in el.equations + el.discrete_equations + el.initial_equations]
    where += [(a.condition, a.component, "", a.source) for a in el.asserts]
    where += [(c, w.component, w.cls, w.source) for w in el.whens for b in w.branches
              for c in b.conditions]
    for expr, comp, cls, src in where:
        expr = ca.SX(expr)
        if not ca.depends_on(expr, syms):
            continue
        name = next(cont[s.name()] for s in ca.symvar(expr) if s.name() in cont)
        in_cls = f" ({cls})" if cls else ""
        raise ModelDefinitionError(
            f"equation in {comp or '<top>'}{in_cls} at {src}: pre({name}) of the continuous "
            f"variable {name} is only allowed inside when (in the body of a when clause); "
            f"outside, use {name} itself, or declare {name} Discrete(...)")


def check_instantiable(model: Component) -> None:
    """Raise :class:`PartialModelError` if ``model`` (or any component in it) is partial."""
    if type(model)._partial:
        raise PartialModelError(
            f"{type(model).__name__} is a partial model and cannot be compiled; compile a "
            f"model that extends it ({type(model)._class_source})")
