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
from acausal.lang.recording import Connection, Recorder, recording

#: Flow below which the stream mixing rule is regularised (kg/s for fluid ports).
STREAM_FLOW_EPS = 1e-10


_ZERO = ca.SX(0)  # the right-hand side of every sum of flows (SX(0) costs ~10 µs each)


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
    def __init__(self) -> None:
        self.parent: dict = {}
        self.order: dict = {}

    def add(self, x) -> None:
        if x not in self.parent:
            self.parent[x] = x
            self.order[x] = len(self.order)

    def find(self, x):
        root = x
        while self.parent[root] != root:
            root = self.parent[root]
        while self.parent[x] != root:
            self.parent[x], x = root, self.parent[x]
        return root

    def union(self, a, b) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return
        if self.order[ra] > self.order[rb]:
            ra, rb = rb, ra
        self.parent[rb] = ra


def _owner(c: Connector) -> Component | None:
    return c._parent


def _all_connectors(top: Component) -> list[Connector]:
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
    def make(lhs, rhs, component, source, kind, label):
        return FlatEquation(_sx(lhs), _sx(rhs), component or "", source, "", kind, label)

    res = ConnectionResult()
    uf = _UnionFind()
    by_key: dict[tuple[str, str], Connector] = {}
    level_of: dict[tuple[str, str], str] = {}
    source_of: dict[tuple[str, str], str] = {}

    def element(c: Connector, conn: Connection) -> tuple[str, str]:
        owner = _owner(c)
        side = "outside" if owner is not None and owner._path == conn.level else "inside"
        key = (c._path, side)
        by_key[key] = c
        level_of[key] = conn.level
        source_of.setdefault(key, conn.source)
        uf.add(key)
        return key

    for conn in rec.connections:
        uf.union(element(conn.a, conn), element(conn.b, conn))

    groups: dict[tuple[str, str], list[tuple[str, str]]] = {}
    for key in uf.parent:
        groups.setdefault(uf.find(key), []).append(key)
    sets = [sorted(g, key=lambda k: uf.order[k]) for g in groups.values()]
    sets.sort(key=lambda g: uf.order[g[0]])

    # connectors never connected as inside connectors form singleton sets
    for c in _all_connectors(top):
        key = (c._path, "inside")
        if key in uf.parent:
            continue
        by_key[key] = c
        owner = _owner(c)
        grand = owner._parent if owner is not None else None
        level_of[key] = grand._path if grand is not None else None
        sets.append([key])
        is_signal_input = any(m["decl"].kind == "input" for m in c._conn_members.values())
        if grand is None and is_signal_input:
            for m in c._conn_members.values():
                if m["decl"].kind == "input":
                    res.top_inputs.update(s.name() for s in m["symbols"])
        elif c._flow_symbols() or is_signal_input:
            res.unconnected.append(c._path)

    inside_set: dict[str, list[tuple[str, str]]] = {}
    for s in sets:
        for key in s:
            if key[1] == "inside":
                inside_set[key[0]] = s

    def count(level: str | None, n: int) -> None:
        if level is not None:
            res.per_level_count[level] = res.per_level_count.get(level, 0) + n

    for s in sets:
        conns = [by_key[k] for k in s]
        level = level_of[s[0]]
        src = source_of.get(s[0], "")
        if len(s) > 1:
            res.sets.append([f"{k[0]}{'' if k[1] == 'inside' else ' (outside)'}" for k in s])
        first = conns[0]
        for name, m in first._conn_members.items():
            kind = m["decl"].kind
            syms = [c._conn_members[name]["symbols"] for c in conns]
            if kind in ("potential", "input", "output"):
                for other in range(1, len(conns)):
                    for a, b in zip(syms[0], syms[other]):
                        res.equations.append(make(a, b, level, src, "connect",
                                                  f"connect {conns[0]._path} = "
                                                  f"{conns[other]._path}"))
                        count(level, 1)
            elif kind == "flow":
                for k in range(len(syms[0])):
                    total = 0
                    for key, sy in zip(s, syms):
                        total = total + (sy[k] if key[1] == "inside" else -sy[k])
                    res.equations.append(make(total, 0, level if len(s) > 1 else
                                              (by_key[s[0]]._parent._path
                                               if by_key[s[0]]._parent else ""),
                                              src, "connect" if len(s) > 1 else "flow_zero",
                                              f"sum of flows {name} at "
                                              f"{' + '.join(c._path for c in conns)}"
                                              if len(s) > 1 else
                                              f"{conns[0]._path} unconnected: {name} = 0"))
                    count(level, 1)
            elif kind == "stream":
                for key, c in zip(s, conns):
                    if key[1] != "outside":
                        continue
                    for k, sym in enumerate(c._conn_members[name]["symbols"]):
                        mix = _mix(rec, s, by_key, name, k, exclude=key)
                        res.equations.append(make(sym, mix, level, src, "stream",
                                                  f"stream {name} out of {c._path}"))
                        count(level, 1)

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
