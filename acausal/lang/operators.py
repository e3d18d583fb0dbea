"""Operators of the language: ``time``, ``connect``, ``der``, ``inStream``, ``actualStream``.

They are called inside a model's ``equations()`` and record what they create in the active
:class:`~acausal.lang.recording.Recorder` (derivative and ``inStream`` symbols, ``connect()``
statements); outside of an elaboration they raise
:class:`~acausal.errors.ModelDefinitionError`.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from acausal.errors import ConnectError, ModelDefinitionError
from acausal.lang.components import ComponentArray, Connector
from acausal.lang.declarations import _caller_source
from acausal.lang.recording import Connection, Recorder, active_recorder
from acausal.math import lt_noevent

#: The independent variable, usable in any equation.
time = ca.SX.sym("time")

# CasADi's SX methods without their Python wrappers (one frame less per call; der() is
# called once per state of a model)
_C = getattr(ca, "_casadi", None)
_is_symbolic = getattr(_C, "SX_is_symbolic", None) or ca.SX.is_symbolic
_is_scalar = getattr(_C, "GenSX_is_scalar", None) or ca.SX.is_scalar
_name = getattr(_C, "SX_name", None) or ca.SX.name
_sym = getattr(_C, "GenSX_sym", None) or ca.SX.sym


def connect(a: Any, b: Any) -> Connection | list[Connection]:
    """Join two connectors (or two equally long arrays of connectors).

    Potentials become equal, flows sum to zero and stream variables mix, following the
    Modelica specification (chapters 9 and 15).
    """
    rec = active_recorder()
    src = _caller_source(2)
    level = rec.current._path if rec.current is not None else ""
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
    sig_a, signal = connect_signature(a)
    if sig_a != connect_signature(b)[0]:
        raise ConnectError(
            f"connect({a._path}, {b._path}) in {level or '<top>'} at {src}: incompatible "
            f"connectors {type(a).__name__} and {type(b).__name__} "
            f"({a._describe()} vs {b._describe()})")
    if level:
        prefix = level + "."
        for side in (a, b):
            if not side._path.startswith(prefix):
                raise ConnectError(
                    f"connect({a._path}, {b._path}) in {level} at {src}: {side._path} is not "
                    f"a connector of {level} or of one of its components")
    if signal:
        _check_causality(a, b, level, src)
    c = Connection(a, b, level, src)
    rec.connections.append(c)
    return c


def connect_signature(c: Connector) -> tuple[tuple, bool]:
    """``c._signature()`` (what two connected connectors must share) and whether ``c`` has
    a signal (input or output) member: what :func:`connect` checks. Kept on the instance
    (``_connect_signature``) once worked out (a ground pin may be connected thousands of
    times; its members do not change once elaborated); elaboration sets it for connectors
    whose members are their class's declarations, from one instance of the class."""
    hit = c.__dict__.get("_connect_signature")
    if hit is None:
        hit = c.__dict__["_connect_signature"] = (
            c._signature(), any(m["decl"].kind in ("input", "output")
                                for m in c._conn_members.values()))
    return hit


def _drives(c: Connector, kind: str, level: str) -> bool:
    """Whether the signal member (``kind`` input or output) of ``c`` is a source in a
    ``connect()`` at ``level``: an output of a sub-component, or an input of the component
    whose equations make the connection (an *outside* connector, Modelica §9.1), which the
    enclosing model drives."""
    outside = c._parent is not None and c._parent._path == level
    return (kind == "input") == outside


def _check_causality(a: Connector, b: Connector, level: str, src: str) -> None:
    """Reject a ``connect()`` of two signal sources (two outputs) or two sinks (two inputs).

    A signal needs exactly one source: connecting two outputs over-determines it and two
    inputs leave it undetermined, which otherwise surfaces much later as a "structurally
    singular" system. An outside connector (of the component making the connection, or of
    the top model) counts with the opposite direction, so ``connect(u, sub.u)`` from an
    input ``u`` of the enclosing model and ``connect(sub.y, y)`` to its output are legal.
    """
    for name, ma in a._conn_members.items():
        ka, kb = ma["decl"].kind, b._conn_members[name]["decl"].kind
        if ka not in ("input", "output") or kb not in ("input", "output"):
            continue
        da, db = _drives(a, ka, level), _drives(b, kb, level)
        if da != db:
            continue

        def what(c: Connector, kind: str) -> str:
            out = c._parent is not None and c._parent._path == level
            role = (f"an {kind} of {level or 'the top model'} itself (an outside connector, "
                    f"which acts as {'a source' if kind == 'input' else 'a sink'} inside it)"
                    if out else f"an {kind}")
            return f"{c._path} ({type(c).__name__}) is {role}"

        problem = ("two sources would drive the same signal; a signal has exactly one "
                   "source" if da else
                   "neither drives the signal; connect each of them to the source that drives "
                   "it (an output, or an input of the enclosing model)")
        raise ConnectError(
            f"connect({a._path}, {b._path}) in {level or '<top>'} at {src}: "
            f"{what(a, ka)} and {what(b, kb)}: {problem}. An output is connected to inputs, "
            "not to another output, and an input not to another input.")


def der(x: Any) -> Any:
    """Time derivative of a variable or of an expression (chain rule).

    ``der(x)`` of a variable is the symbol ``der(x)``; of an expression it is
    ``∂e/∂v · der(v)`` summed over the time-varying variables ``v`` in it, plus ``∂e/∂time``.
    """
    rec = active_recorder()
    if isinstance(x, (int, float)):
        raise ModelDefinitionError(f"der({x!r}): the argument is a number, not a variable")
    if type(x) is not ca.SX:  # SX(SX) through SWIG's overloads costs ~80 µs: only convert
        x = ca.SX(x)
    if _is_symbolic(x) and _is_scalar(x):
        return _der_symbol(rec, x)
    syms = ca.symvar(x)
    vars_, dvars = [], []
    for s in syms:
        info = rec.by_name.get(s.name())
        if info is None and s.name() != "time":
            raise ModelDefinitionError(f"der(): unknown symbol {s.name()!r} in {x}")
        if info is not None and info["role"] in ("variable", "derivative", "instream"):
            vars_.append(s)
            dvars.append(_der_symbol(rec, s))
    depends_on_time = any(s.name() == "time" for s in syms)
    if not vars_ and not depends_on_time:
        names = ", ".join(s.name() for s in syms) or str(x)
        raise ModelDefinitionError(
            f"der({x}) in {(rec.current._path if rec.current else '') or '<top>'}: the argument "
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


def _der_symbol(rec: Recorder, s: ca.SX) -> ca.SX:
    """The symbol ``der(s)`` of the variable ``s``, created and registered on first use."""
    name = _name(s)
    info = rec.by_name.get(name)
    if info is None:
        if name == "time":
            return ca.SX(1)
        raise ModelDefinitionError(f"der({name}): {name} is not a variable of the model")
    if info["role"] == "parameter":
        raise ModelDefinitionError(
            f"der({name}): {name} is a parameter (in {info['component'] or '<top>'}); "
            "parameters do not change in time. Declare it as a Variable if it should.")
    if info["role"] == "discrete":
        cur = rec.current
        raise ModelDefinitionError(
            f"der({name}) in {(cur._path if cur else '') or '<top>'}"
            f"{' (' + type(cur).__name__ + ')' if cur else ''} at {_caller_source(3)}: "
            f"{name} is a Discrete variable (declared at {info.get('source', '')}); it is "
            "constant between events and has no derivative. Declare it as a Variable if it "
            "changes continuously.")
    if info["role"] not in ("variable", "derivative", "instream"):
        raise ModelDefinitionError(f"der({name}): cannot differentiate a {info['role']}")
    if name in rec.derivatives:
        return rec.derivatives[name]
    dname = f"der({name})"
    d = _sym(dname)
    rec.derivatives[name] = d
    rec.register(dname, d, {"role": "derivative", "of": name, "component": info["component"],
                            "decl": info.get("decl"), "source": info.get("source", "")})
    return d


def _stream_info(rec: Recorder, x: Any, op: str) -> dict[str, Any]:
    """The registry entry of the stream variable ``x`` (the argument of ``op``)."""
    x = ca.SX(x)
    if not (x.is_symbolic() and x.is_scalar()):
        raise ModelDefinitionError(f"{op}({x}): the argument must be a stream variable of a "
                                   "connector (such as port.h_outflow)")
    info = rec.by_name.get(x.name())
    if info is None or info.get("kind") != "stream":
        raise ModelDefinitionError(f"{op}({x.name()}): {x.name()} is not a stream variable "
                                   "of a connector")
    return info


def inStream(x: Any) -> ca.SX:  # noqa: N802 - Modelica name
    """The stream value that flows *into* the component at this port (Modelica 15.2)."""
    rec = active_recorder()
    info = _stream_info(rec, x, "inStream")
    name = info["name"]
    if name not in rec.instreams:
        sym = ca.SX.sym(f"inStream({name})")
        rec.instreams[name] = sym
        rec.register(f"inStream({name})", sym, {"role": "instream", "of": name,
                                                "component": info["component"],
                                                "source": info.get("source", "")})
    return rec.instreams[name]


def actualStream(x: Any) -> ca.SX:  # noqa: N802 - Modelica name
    """``inStream(x)`` where the flow enters the component, else the outflow value ``x``.

    The flow-direction test is relation-free (``noEvent``): it generates no state event.
    """
    rec = active_recorder()
    info = _stream_info(rec, x, "actualStream")
    conn: Connector = info["connector"]
    flows = conn._flow_symbols()
    if len(flows) != 1:
        raise ModelDefinitionError(f"actualStream({info['name']}): connector {conn._path} must "
                                   f"have exactly one flow variable, has {len(flows)}")
    # relation-free (noEvent): the flow direction of actualStream never generates an event
    return ca.if_else(lt_noevent(0.0, flows[0]), inStream(x), ca.SX(x), True)
