"""Connection semantics of the Modelica specification (chapters 9 and 15).

Connectors joined by ``connect()`` form *connection sets*; a connector is an element of a set
either as an *inside* connector (a connector of a sub-component) or as an *outside* connector
(a connector of the component in whose equations the ``connect`` appears). Per set:

* potentials are equal;
* flows sum to zero, inside flows counted positive and outside flows negative;
* for stream variables, the value leaving through each outside connector and the value
  ``inStream`` seen by each inside connector follow the mixing rule of §15.2, weighted by the
  flows entering the set, with the two-connector simplifications and a regularised positive
  part so that the rule is defined at zero flow (§15.3).

A connector that is not connected as an inside connector anywhere forms a set of its own: its
flows are zero and ``inStream`` of its stream variables is its own outflow value.

No connection equation contains a relation (the positive part is ``smooth_max``), so
connections never generate events (issue 12).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from acausal.compiler.frontend.flat import FlatEquation
from acausal.errors import ModelDefinitionError
from acausal.functions import smooth_max
from acausal.lang.components import Component, Connector
from acausal.lang.operators import inStream
from acausal.lang.recording import Recorder, recording

#: Flow below which the stream mixing rule is regularised (kg/s for fluid ports).
STREAM_FLOW_EPS = 1e-10


_ZERO = ca.SX(0)  # the right-hand side of every sum of flows (SX(0) costs ~10 µs each)

#: ``SX.binary`` without its Python wrapper (what ``a + b`` of two SX calls).
_add = getattr(getattr(ca, "_casadi", None), "SX_binary", None) or ca.SX.binary


def _sx(x) -> ca.SX:
    if type(x) is ca.SX:
        return x
    return _ZERO if type(x) is int and x == 0 else ca.SX(x)


def positive_part(x: ca.SX, eps: float = STREAM_FLOW_EPS) -> ca.SX:
    """Smooth ``max(x, 0)`` with a corner of width ``eps`` (so that 0/0 cannot occur).

    Equals ``max(x, 0)`` to within ``eps/2``; strictly positive, so the mixing denominators
    never vanish.
    """
    return smooth_max(x, 0.0, eps)


@dataclass
class ConnectionResult:
    """Equations generated from the connection sets, with bookkeeping for diagnostics."""

    equations: list = field(default_factory=list)
    unconnected: list[str] = field(default_factory=list)
    sets: list[list[str]] = field(default_factory=list)
    per_level_count: dict[str, int] = field(default_factory=dict)
    top_inputs: set[str] = field(default_factory=set)


class _UnionFind:
    """Union-find over connection elements: ``parent`` links and the order of first
    appearance (the older root wins a union). :func:`_connection_equations` adds elements
    and unites them inline, in its loop over every connection (a method call per element
    is a measurable share of flattening at 10^5 connections); :meth:`find` compresses."""

    def __init__(self) -> None:
        self.parent: dict = {}
        self.order: dict = {}

    def find(self, x):
        root = x
        while self.parent[root] != root:
            root = self.parent[root]
        while self.parent[x] != root:
            self.parent[x], x = root, self.parent[x]
        return root


def _all_connectors(top: Component) -> list[Connector]:
    """The connectors of the tree rooted at ``top``, depth first in declaration order."""
    order = top.__dict__.get("_instances")  # the tree in that order, kept by elaboration
    if order is not None:
        return [c for c in order if isinstance(c, Connector)]
    out: list[Connector] = []
    stack = [top]
    while stack:
        c = stack.pop()
        if isinstance(c, Connector):
            out.append(c)
        stack.extend(reversed(c._children))
    return out


def connection_equations(top: Component, recorder: Recorder) -> ConnectionResult:
    """Build every connection-set equation of the instance tree rooted at ``top``.

    ``recorder`` is the one the tree was elaborated with: its ``connect()`` statements give the
    sets, and the ``inStream()`` symbols it holds (and those the mixing rule asks for, which
    are recorded in it) get their defining equations.
    """
    with recording(recorder):
        return _connection_equations(top, recorder)


def _connection_equations(top: Component, rec: Recorder) -> ConnectionResult:
    flat_eq = FlatEquation

    def make(lhs, rhs, component, source, kind, label):
        return flat_eq(_sx(lhs), _sx(rhs), component or "", source, "", kind, label)

    res = ConnectionResult()
    uf = _UnionFind()
    parent, order = uf.parent, uf.order
    by_key: dict[tuple[str, str], Connector] = {}
    level_of: dict[tuple[str, str], str] = {}
    source_of: dict[tuple[str, str], str] = {}

    for conn in rec.connections:
        level = conn.level
        roots = []
        for c in (conn.a, conn.b):  # the two elements, added to the union-find
            owner = c._parent
            key = (c._path, "outside" if owner is not None and owner._path == level
                   else "inside")
            by_key[key] = c
            level_of[key] = level
            if key not in parent:
                parent[key] = key
                order[key] = len(order)
                source_of[key] = conn.source
            root = parent[key]
            roots.append(key if root is key else uf.find(key))
        ra, rb = roots
        if ra != rb:
            if order[ra] > order[rb]:
                ra, rb = rb, ra
            parent[rb] = ra

    groups: dict[tuple[str, str], list[tuple[str, str]]] = {}
    find = uf.find
    for key, up in parent.items():
        root = key if up is key else find(key)
        g = groups.get(root)
        if g is None:
            groups[root] = [key]
        else:
            g.append(key)
    # a group lists its keys in the order they were added; its root is its first key
    sets = list(groups.values())
    sets.sort(key=lambda g: order[g[0]])

    # connectors never connected as inside connectors form singleton sets
    for c in _all_connectors(top):
        key = (c._path, "inside")
        if key in parent:
            continue
        by_key[key] = c
        owner = c._parent
        grand = owner._parent if owner is not None else None
        level_of[key] = grand._path if grand is not None else None
        sets.append([key])
        members = c._conn_members.values()
        is_signal_input = any(m["decl"].kind == "input" for m in members)
        if grand is None and is_signal_input:
            for m in members:
                if m["decl"].kind == "input":
                    res.top_inputs.update(s.name() for s in m["symbols"])
        elif is_signal_input or any(m["decl"].kind == "flow" for m in members):
            res.unconnected.append(c._path)

    inside_set: dict[str, list[tuple[str, str]]] = {}
    for s in sets:
        for key in s:
            if key[1] == "inside":
                inside_set[key[0]] = s

    per_level = res.per_level_count
    equations = res.equations
    for s in sets:
        conns = [by_key[k] for k in s]
        level = level_of[s[0]]
        src = source_of.get(s[0], "")
        comp = level or ""
        multi = len(s) > 1
        if multi:
            res.sets.append([k[0] if k[1] == "inside" else k[0] + " (outside)" for k in s])
        first = conns[0]
        n_eq = 0
        for name, m in first._conn_members.items():
            kind = m["decl"].kind
            if kind in ("potential", "input", "output"):
                if not multi:
                    continue
                syms0 = m["symbols"]
                for other in conns[1:]:
                    label = f"connect {first._path} = {other._path}"
                    for a, b in zip(syms0, other._conn_members[name]["symbols"]):
                        equations.append(flat_eq(a, b, comp, src, "", "connect", label))
                        n_eq += 1
            elif kind == "flow":
                syms = [c._conn_members[name]["symbols"] for c in conns]
                if multi:
                    fcomp, fkind = comp, "connect"
                    label = f"sum of flows {name} at {' + '.join([c._path for c in conns])}"
                else:
                    owner = first._parent
                    fcomp, fkind = (owner._path if owner else ""), "flow_zero"
                    label = f"{first._path} unconnected: {name} = 0"
                inside = [key[1] == "inside" for key in s]
                for k in range(len(syms[0])):
                    # the sum of the signed flows, as 0 + a + b + ... builds it (0 + a is
                    # a in CasADi: start from the first term)
                    terms = [sy[k] if ins else -sy[k] for ins, sy in zip(inside, syms)]
                    total = terms[0]
                    for term in terms[1:]:
                        total = _add(ca.OP_ADD, total, term)
                    equations.append(flat_eq(total, _ZERO, fcomp, src, "", fkind, label))
                    n_eq += 1
            elif kind == "stream":
                for key, c in zip(s, conns):
                    if key[1] != "outside":
                        continue
                    label = f"stream {name} out of {c._path}"
                    for k, sym in enumerate(c._conn_members[name]["symbols"]):
                        mix = _mix(rec, s, by_key, name, k, exclude=key)
                        equations.append(make(sym, mix, level, src, "stream", label))
                        n_eq += 1
        if n_eq and level is not None:
            per_level[level] = per_level.get(level, 0) + n_eq

    # inStream definitions; defining one may request another (outside connectors), so iterate
    done: set[str] = set()
    while True:
        todo = [n for n in rec.instreams if n not in done]
        if not todo:
            break
        for name in todo:
            done.add(name)
            info = rec.by_name[name]
            conn: Connector = info["connector"]
            member = info["member"]
            k = _element_index(conn, member, name)
            s = inside_set[conn._path]
            mix = _mix(rec, s, by_key, member, k, exclude=(conn._path, "inside"))
            comp = conn._parent._path if conn._parent is not None else ""
            res.equations.append(make(rec.instreams[name], mix, comp, info.get("source", ""),
                                      "instream", f"inStream({name})"))
    return res


def _element_index(conn: Connector, member: str, name: str) -> int:
    syms = conn._conn_members[member]["symbols"]
    for k, s in enumerate(syms):
        if s.name() == name:
            return k
    return 0


def _mix(rec: Recorder, s: list[tuple[str, str]], by_key: dict, member: str, k: int,
         exclude: tuple[str, str]) -> ca.SX:
    """Mixing rule of Modelica §15.2 for the stream ``member`` (element k) of set ``s``.

    The result is the flow-weighted mean of the stream values *entering* the set from every
    element except ``exclude``: inside element j contributes ``h_outflow_j`` weighted by
    ``max(-m_j, 0)``; outside element k contributes ``inStream(h_k)`` weighted by
    ``max(m_k, 0)``.
    """
    sources = [key for key in s if key != exclude]
    if not sources:
        # unconnected: inStream(h) = h_outflow of the same connector
        c = by_key[exclude]
        return c._conn_members[member]["symbols"][k]
    values, weights = [], []
    for key in sources:
        c: Connector = by_key[key]
        flows = c._flow_symbols()
        if len(flows) != 1:
            raise_stream_error(c)
        h = c._conn_members[member]["symbols"][k]
        if key[1] == "inside":
            values.append(h)
            weights.append(positive_part(-flows[0]))
        else:
            values.append(inStream(h))
            weights.append(positive_part(flows[0]))
    if len(values) == 1:
        return values[0]
    num = 0
    den = 0
    for v, w in zip(values, weights):
        num = num + w * v
        den = den + w
    return num / den


def raise_stream_error(c: Connector) -> None:
    """Stream connectors need exactly one flow variable to weight the mixing rule."""
    raise ModelDefinitionError(f"connector {c._path} ({type(c).__name__}) has stream variables "
                               "but not exactly one flow variable")
