"""Flattening: a model becomes a :class:`~acausal.compiler.frontend.flat.FlatSystem`.

:func:`flatten` elaborates the model (:mod:`acausal.compiler.frontend.elaborate`: instance tree,
symbols, the equations each model writes), adds the connection equations
(:mod:`acausal.compiler.frontend.connections`, following the Modelica specification), lists
every scalar unknown with its kind, start value and origin and every parameter with its value,
and checks every component for local balance. The hybrid part (issue 12) goes to its own fields
of the flat system: discrete variables (not in ``variables``), discrete equations (not in
``equations``), when clauses, asserts, event flags and ``pre()`` symbols.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca

from acausal.compiler.frontend.collect import RawEquation
from acausal.compiler.frontend.connections import connection_equations
from acausal.compiler.frontend.elaborate import elaborate_model, walk
from acausal.compiler.frontend.fast_sx import fast_sx_operators
from acausal.compiler.frontend.flat import (
    FlatEquation,
    FlatFlag,
    FlatParameter,
    FlatSystem,
    FlatVariable,
    _short,
)
from acausal.compiler.frontend.unit_check import (
    check_units,
    substitute_constants,
    tree_units,
)
from acausal.compiler.gc_pause import gc_paused
from acausal.errors import BalanceError
from acausal.lang.components import Component, Connector, Model
from acausal.lang.declarations import Input
from acausal.lang.operators import time
from acausal.lang.recording import Recorder


@gc_paused
def flatten(model: Component | type, overrides: Mapping[str, Any] | None = None, *,
            check_balance: bool = True, units: str = "error") -> FlatSystem:
    """Flatten a model into a :class:`FlatSystem`.

    Parameters
    ----------
    model : Model subclass or instance
        The model to flatten; an instance carries its own modifications (``Valve(D=0.1)``).
    overrides : mapping, optional
        Dotted-path modifications applied on top (``{"valve1.D": 0.1}``).
    check_balance : bool
        Check every component below the top for local balance (Modelica's rule) and raise
        :class:`~acausal.errors.BalanceError` naming the class if one is unbalanced.
    units : {"error", "warn", "off"}
        The unit check (:func:`~acausal.compiler.frontend.unit_check.check_units`), run before the
        constants with units are replaced by their values.
    """
    with fast_sx_operators():  # the equations are built here: elaboration and connections
        el = elaborate_model(model, overrides)
        conn = connection_equations(el.top, el.recorder)
    fe = FlatEquation  # the continuous equations inline: one call each, not two
    raw = [fe(e.lhs, e.rhs, e.component, e.source, e.cls, "equation", e.name)
           for e in el.equations]
    raw_init = [_flat_equation(e, "initial") for e in el.initial_equations]
    top, rec = el.top, el.recorder

    equations = raw + conn.equations
    name = type(top).__name__
    variables, parameters, inputs, bound = _collect_symbols(rec, conn.top_inputs)
    flat = FlatSystem(name=name, time=time, variables=variables, equations=equations,
                      parameters=parameters, initial_equations=raw_init, inputs=inputs,
                      bound_parameters=bound, unconnected=conn.unconnected,
                      connection_sets=conn.sets, discrete=_discrete_variables(rec),
                      pre_symbols=dict(rec.pres), flags=_flags(rec), whens=list(el.whens),
                      discrete_equations=[_flat_equation(e, "discrete")
                                          for e in el.discrete_equations],
                      asserts=list(el.asserts))
    constants = [(i["symbol"], i["value"], i["decl"].unit, n, i.get("source", ""))
                 for n, i in rec.by_name.items() if i["role"] == "constant"]
    check_units(flat, units, constants, tree_units(top) if units != "off" else None)
    if constants:
        substitute_constants(flat, [c[0] for c in constants], [c[1] for c in constants])
    flat.balance = local_balance(top, el.per_component, conn.per_level_count)
    if check_balance:
        bad = [b for b in flat.balance if not b["balanced"] and b["component"] != ""
               and not b["exempt"]]
        if bad:
            raise _balance_error(bad, flat)
    _release(rec)
    return flat


def _release(rec: Recorder) -> None:
    """Empty the elaborated instances (made by :func:`elaborate_model`, never the user's
    objects; nothing in the flat system refers to them) so that reference counting frees
    them now: each points to its parent, which points back, and left to the cyclic garbage
    collector the 40,000 instances of a 10,000-stage ladder (640,000 objects with their
    dicts and lists) cost a collection of 0.5-0.85 s."""
    for inst in rec.instances:
        inst.__dict__.clear()
    rec.instances.clear()


def _flat_equation(e: RawEquation, kind: str) -> FlatEquation:
    """The flat equation of a collected one (``kind``: "equation", "initial" or
    "discrete")."""
    return FlatEquation(e.lhs, e.rhs, e.component, e.source, e.cls, kind, e.name)


def _discrete_variables(rec: Recorder) -> list[FlatVariable]:
    """The discrete variables of ``rec`` (kind "discrete"), in registration order; their
    start (0.0 if not given) is their value before the first event."""
    if not rec.discrete:
        return []
    out = []
    for name in rec.discrete:
        info = rec.by_name[name]
        d = info["decl"]
        start = info["start"]
        out.append(FlatVariable(
            name, info["symbol"], "discrete", info["component"], info.get("source", ""),
            start=float(start) if start is not None and not isinstance(start, ca.SX) else 0.0,
            fixed=bool(d.fixed), unit=d.unit, start_given=True,
            discrete_kind=getattr(d, "discrete_kind", "real")))
    order = {n: k for k, n in enumerate(rec.by_name)}
    out.sort(key=lambda v: order[v.name])
    return out


def _flags(rec: Recorder) -> list[FlatFlag]:
    """The event flags (``initial()``, ``terminal()``, samples) the model uses."""
    return [FlatFlag(f["name"], f["symbol"], f["kind"], f.get("start"), f.get("interval"),
                     f.get("component", ""), f.get("source", ""), f.get("start_expr"),
                     f.get("interval_expr")) for f in rec.flags.values()]


def _collect_symbols(rec: Recorder, top_inputs: set[str]
                     ) -> tuple[list[FlatVariable], list[FlatParameter], list[FlatVariable],
                                dict[str, ca.SX]]:
    """The flat variables, parameters, top-level inputs and bound parameters of the symbols
    in ``rec``, in registration order."""
    variables: list[FlatVariable] = []
    parameters: list[FlatParameter] = []
    inputs: list[FlatVariable] = []
    bound: dict[str, ca.SX] = {}
    fvar, sx = FlatVariable, ca.SX
    add_variable = variables.append
    for name, info in rec.by_name.items():
        role = info["role"]
        if role == "variable":  # the most common first
            d = info["decl"]
            start = info["start"]
            fv = fvar(  # positional: the dataclass's field order
                name, info["symbol"], d.kind, info["component"], info.get("source", ""),
                start if start is None or type(start) is float
                or not isinstance(start, sx) else None,
                bool(d.fixed), d.nominal, d.unit, d.min, d.max, d.state_priority, None,
                start is not None)
            if top_inputs and name in top_inputs:
                inputs.append(fv)
            else:
                add_variable(fv)
        elif role == "parameter":
            d = info["decl"]
            parameters.append(FlatParameter(name, info["symbol"], info["value"],
                                            info["component"], d.unit, d.min, d.max,
                                            info.get("source", "")))
        elif role == "bound_parameter":
            bound[name] = info["binding"]
        elif role in ("derivative", "instream"):
            d = info.get("decl")
            if role == "derivative":
                fv = FlatVariable(name, info["symbol"], "derivative", info["component"],
                                  info.get("source", ""), derivative_of=info["of"],
                                  unit=(d.unit + "/s") if d is not None and d.unit else "")
            else:
                fv = FlatVariable(name, info["symbol"], "instream", info["component"],
                                  info.get("source", ""))
            variables.append(fv)
    return variables, parameters, inputs, bound


def local_balance(top: Model, per_comp_eqs: dict[str, int],
                  per_level_count: dict[str, int]) -> list[dict[str, Any]]:
    """Modelica's local balance rule for every model instance.

    A component must have as many equations (its own — a discrete equation counting one and a
    when clause one per discrete variable it assigns —, plus those generated by connections at
    its level, plus zero-flow equations for unconnected connectors of its sub-components) as
    unknowns: its own variables (discrete ones included), plus the variables of its own
    connectors minus their flow variables and inputs, plus the flow variables and inputs of
    its sub-components' connectors (which it must determine through connections).
    """
    out = []
    counts: dict[int, tuple[int, int, bool]] = {}  # per connector (each is met twice)
    classes: dict[type, tuple[str, str]] = {}  # name and source line per class
    # per connect() signature object: elaboration gives the connectors whose members are
    # their class's declarations one object per class (see connect_signature), so equal
    # counts; any other connector has an object of its own
    by_signature: dict[int, tuple[int, int, bool]] = {}

    def conn_counts(ch: Connector) -> tuple[int, int, bool]:
        d = ch.__dict__
        sig = (None if ch._children or "_overdetermined" in d
               else d.get("_connect_signature"))
        hit = by_signature.get(id(sig)) if sig is not None else None
        if hit is None:
            hit = (*_connector_counts(ch), bool(getattr(ch, "_overdetermined", False)))
            if sig is not None:
                by_signature[id(sig)] = hit
        counts[id(ch)] = hit
        return hit

    for c in walk(top):
        if not isinstance(c, Model):
            continue
        own_vars = len(c._own_vars)
        own_conn = sub_fi = own_fi = 0
        exempt = False
        for ch in c._children:
            if isinstance(ch, Connector):
                n_all, n_fi, over = counts.get(id(ch)) or conn_counts(ch)
                own_conn += n_all
                own_fi += n_fi
                exempt |= over
            else:
                for g in ch._children:
                    if isinstance(g, Connector):
                        _, n_fi, over = counts.get(id(g)) or conn_counts(g)
                        sub_fi += n_fi
                        exempt |= over
                # a sub-component's own Input variables are determined at this level
                n_in = ch.__dict__.get("_n_input_vars")
                sub_fi += n_in if n_in is not None else _n_inputs(ch)
        # own Input variables declared directly in the model are given from outside
        n_inputs_own = _n_inputs(c)
        path = c._path
        own_eqs = per_comp_eqs.get(path, 0)
        conn_eqs = per_level_count.get(path, 0)
        n_eq = own_eqs + conn_eqs
        n_unknown = own_vars - n_inputs_own + own_conn - own_fi + sub_fi
        cls = type(c)
        named = classes.get(cls)
        if named is None:
            named = classes[cls] = (cls.__name__, cls._class_source)
        out.append({"component": path, "cls": named[0],
                    "source": named[1], "n_equations": n_eq,
                    "n_unknowns": n_unknown, "balanced": n_eq == n_unknown, "exempt": exempt,
                    "own_equations": own_eqs,
                    "connection_equations": conn_eqs,
                    "own_variables": own_vars})
    return out


def _n_inputs(c: Model) -> int:
    """How many of ``c``'s own scalar variables are declared ``Input`` (counted by
    elaboration; found from the names for an instance it did not count)."""
    n = c.__dict__.get("_n_input_vars")
    if n is not None or "_unit_members" in c.__dict__:
        return n or 0
    return sum(1 for n in c._own_vars if _is_input_var(c, n))


def _is_input_var(c: Model, name: str) -> bool:
    member = name.rsplit(".", 1)[-1].split("[")[0]
    d = type(c)._declarations.get(member) or c.__dict__.get("_extra_decls", {}).get(member)
    return isinstance(d, Input)


def _connector_counts(conn: Connector) -> tuple[int, int]:
    n_all = n_fi = 0
    for m in conn._conn_members.values():
        k = m["decl"].kind
        n = len(m["symbols"])
        n_all += n
        if k in ("flow", "input"):
            n_fi += n
    for ch in conn._children:  # hierarchical connectors
        a, f = _connector_counts(ch)
        n_all += a
        n_fi += f
    return n_all, n_fi


def _balance_error(bad: list[dict[str, Any]], flat: FlatSystem) -> BalanceError:
    lines = []
    for b in bad[:5]:
        diff = b["n_equations"] - b["n_unknowns"]
        what = (f"{diff} equation(s) too many" if diff > 0 else f"{-diff} equation(s) missing")
        lines.append(
            f"component {b['component']} (class {b['cls']}, {_short(b['source'])}) is not "
            f"locally balanced: {b['n_equations']} equations ({b['own_equations']} own, "
            f"{b['connection_equations']} from connections) for {b['n_unknowns']} unknowns "
            f"— {what}")
        own = [e for e in flat.equations if e.component == b["component"] and
               e.kind == "equation"]
        if own:
            lines.append("    equations declared there:")
            lines.extend(f"      {e.text(flat=True)}  [{_short(e.source)}]" for e in own[:12])
        vs = [v.name for v in flat.variables if v.component == b["component"]
              and v.kind not in ("derivative", "instream")]
        if vs:
            lines.append("    variables declared there: " + ", ".join(vs[:20]))
    b = bad[0]
    return BalanceError("\n".join(lines), component=b["component"], cls=b["cls"],
                        n_equations=b["n_equations"], n_unknowns=b["n_unknowns"])
