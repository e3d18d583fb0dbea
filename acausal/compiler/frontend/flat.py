"""The flat system: what flattening produces and every later pass reads.

A :class:`FlatSystem` lists every scalar unknown (:class:`FlatVariable`) with its kind, start
value and origin, every scalar equation (:class:`FlatEquation`) as ``lhs == rhs`` with the
component path and source line that produced it, and the parameters (:class:`FlatParameter`)
with their values, and the hybrid part (discrete variables, event flags, when clauses,
discrete equations, asserts: :class:`FlatFlag`, :class:`FlatWhen`, :class:`FlatAssert`). These
are plain records: built by :mod:`acausal.compiler.frontend.flatten`
(and :mod:`~acausal.compiler.frontend.connections` for the connection equations), read by
alias elimination and the structural passes.
"""

from __future__ import annotations

import io
import linecache
import tokenize
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import casadi as ca

from acausal.errors import UnknownNameError


@dataclass
class FlatVariable:
    """One scalar unknown of the flat system."""

    name: str
    symbol: ca.SX
    kind: str  # variable, potential, flow, stream, input, output, derivative, instream, discrete
    component: str
    source: str = ""
    start: float | None = None
    fixed: bool = False
    nominal: float | None = None
    unit: str = ""
    min: float | None = None
    max: float | None = None
    state_priority: float = 0.0
    derivative_of: str | None = None
    start_given: bool = False
    discrete_kind: str = ""  # kind "discrete": "real", "integer" or "boolean"


@dataclass
class FlatParameter:
    """One scalar parameter with its value (or its binding to other parameters)."""

    name: str
    symbol: ca.SX
    value: float
    component: str
    unit: str = ""
    min: float | None = None
    max: float | None = None
    source: str = ""


@dataclass
class FlatEquation:
    """One scalar equation ``lhs == rhs``, stored as the residual ``lhs - rhs``."""

    lhs: ca.SX
    rhs: ca.SX
    component: str
    source: str
    cls: str = ""
    kind: str = "equation"  # equation, connect, flow_zero, stream, instream, initial
    label: str = ""

    @property
    def residual(self) -> ca.SX:
        """``lhs - rhs``, built once (CasADi node construction is not free)."""
        r = self.__dict__.get("_residual")
        if r is None:
            r = self.__dict__["_residual"] = self.lhs - self.rhs
        return r

    def written(self) -> str:
        """The equation as the user wrote it: ``<source text> 'label' in component
        [file.py:line]`` (:meth:`text` with the place it was written)."""
        where = self.component or "<top>"
        src = f" [{_short(self.source)}]" if self.source else ""
        return f"{self.text()} in {where}{src}"

    def text(self, flat: bool = False) -> str:
        """The equation's text as written, without its place: the source statement read
        back from the file (:func:`source_text`, without a leading ``yield``) and the label
        when there is one. Equations the compiler generated (connection sets, unconnected
        flows, streams) are shown by their label, which says what they are (``sum of flows
        i at r.n + c.p``; their line is only one ``connect()`` of the set). Without a
        readable source line the CasADi form is used when it is short and has no ``@n``
        shared-subexpression prints (:func:`short_expression`), else ``<equation>``. A
        differentiated equation (index reduction) is ``der(<its original>)``. Every message
        that shows an equation goes through this (or :meth:`written`, :meth:`describe`).
        With `flat`,
        the flattened form follows as ``| flat: lhs == rhs`` when it is short and readable
        (it names the instances: ``r.p.i`` where the source says ``self.p.i``).
        """
        text = self._text()
        if flat:
            form = self.expression()
            k = self._der_depth()[0]
            if form and k:
                form = "der(" * k + form + ")" * k
            if form and form not in text:
                return f"{text} | flat: {form}"
        return text

    def _der_depth(self) -> tuple[int, str]:
        """How often a differentiated equation was differentiated (0 for others) and the
        label of the original (``""`` if it had none)."""
        if self.kind != "differentiated":
            return 0, self.label
        label, k = self.label, 0
        while label.startswith("der(") and label.endswith(")"):
            label, k = label[4:-1], k + 1
        return max(k, 1), "" if label == "eq" else label

    def _text(self) -> str:
        if self.kind in _GENERATED and self.label:
            # the label says what the equation is; the line (one connect() of the set, the
            # declaration of a stream) would say something else
            return self.label
        k, label = self._der_depth()  # a differentiated one's label: der(...(<label>)...)
        if k and (label.startswith(_GENERATED_LABELS) or " unconnected: " in label):
            return "der(" * k + label + ")" * k
        text = source_text(self.source)
        if text.startswith("yield ") and not text.startswith("yield from"):
            text = text[len("yield "):]
        if not text:
            text = self.expression() or "<equation>"
        text = "der(" * k + text + ")" * k
        return f"{text} '{label}'" if label else text

    def expression(self, limit: int = 100) -> str:
        """``lhs == rhs`` in CasADi's print when it is short (at most `limit` characters)
        and free of ``@n`` shared subexpressions, else ``""``."""
        return short_expression(f"{self.lhs} == {self.rhs}", limit)

    def describe(self) -> str:
        """``<text as written> 'label' | flat: lhs == rhs in component [file.py:line]``:
        :meth:`written` with the flattened form when that is short and readable, for
        messages and listings."""
        where = self.component or "<top>"
        src = f" [{_short(self.source)}]" if self.source else ""
        return f"{self.text(flat=True)} in {where}{src}"


#: Equation kinds generated by the compiler rather than written by the user.
_GENERATED = frozenset({"connect", "flow_zero", "stream", "instream"})
#: How the labels of generated equations begin (see connections.py).
_GENERATED_LABELS = ("connect ", "sum of flows ", "stream ", "inStream(")


def short_expression(text: str, limit: int = 100) -> str:
    """`text` (a printed CasADi expression) if it is at most `limit` characters and has no
    ``@n=`` shared-subexpression definitions, else ``""``: long or ``@``-laden prints
    are unreadable in a message, where the source text says more."""
    if len(text) > limit or "@" in text:
        return ""
    return text


@lru_cache(maxsize=8192)
def source_text(source: str, limit: int = 200) -> str:
    """The Python statement at ``source`` (``"path/file.py:line"``) as one line of text.

    Read with :mod:`linecache`; a statement that continues over several lines (open
    brackets) is joined into one line (at most 12 lines), comments dropped, and the result
    cut at `limit` characters (ending ``...``). ``""`` when the file cannot be read (code
    built from a string) or the line is a ``def`` (the equations were returned as a list,
    not yielded one by one, so the line says nothing about the equation).
    """
    path, _, line = source.rpartition(":")
    if not path or not line.isdigit():
        return ""
    n = int(line)
    lines: list[str] = []
    for k in range(n, n + 12):
        nxt = linecache.getline(path, k)
        if not nxt:
            break
        lines.append(nxt if nxt.endswith("\n") else nxt + "\n")
        joined = _without_comments(lines)
        if joined is not None:
            break
    else:
        joined = None
    if not lines:
        return ""
    if joined is None:  # not a complete statement: the first line as it stands
        joined = lines[0].strip()
    if not joined or joined.startswith(("def ", "async def ", "@", "class ")):
        return ""
    if len(joined) > limit:
        joined = joined[:limit - 3].rstrip() + "..."
    return joined


def _without_comments(lines: list[str]) -> str | None:
    """`lines` joined into one line without comments, or None if they do not end a
    statement (an open bracket or string continues on the next line)."""
    text = "".join(lines)
    cut: dict[int, int] = {}
    try:
        for tok in tokenize.generate_tokens(io.StringIO(text).readline):
            if tok.type == tokenize.COMMENT:
                cut[tok.start[0] - 1] = tok.start[1]
    except (tokenize.TokenError, IndentationError, SyntaxError):
        return None
    parts = [ln[:cut[i]] if i in cut else ln for i, ln in enumerate(text.splitlines())]
    return " ".join(p.strip() for p in parts if p.strip())


def _short(source: str) -> str:
    """``/long/path/file.py:12`` -> ``file.py:12`` for readable messages."""
    if not source:
        return ""
    path, _, line = source.rpartition(":")
    return f"{path.rsplit('/', 1)[-1]}:{line}"


@dataclass
class FlatFlag:
    """An event flag: ``initial()``, ``terminal()`` or one ``sample(start, interval)``.

    A flag is 1 only in the first iteration of its event (the start event, the final event,
    each sample instant ``start + k*interval``), else 0. ``start``/``interval`` are numbers
    (parameters evaluated at their values when the model was flattened); ``start_expr``/
    ``interval_expr`` the expressions of parameters they came from (the code generator
    records them as conditions on the parameter vector).
    """

    name: str
    symbol: ca.SX
    kind: str  # "initial" | "terminal" | "sample"
    start: float | None = None
    interval: float | None = None
    component: str = ""
    source: str = ""
    start_expr: ca.SX | None = None
    interval_expr: ca.SX | None = None


@dataclass
class FlatCondition:
    """A relation ``lhs < rhs`` (``op`` OP_LT) or ``lhs <= rhs`` (OP_LE) written outside
    ``noEvent``: frozen as ``symbol`` between events (a state or time event where it changes).

    ``name`` is the relation as written (``a > b`` is kept as ``b < a`` in ``lhs``/``rhs``).
    """

    name: str
    symbol: ca.SX
    op: int
    lhs: ca.SX
    rhs: ca.SX
    component: str = ""
    source: str = ""


@dataclass
class FlatAssert:
    """``assert_(condition, message, level)``: ``condition`` (1 = holds) must hold."""

    condition: ca.SX
    message: str
    level: str  # "error" | "warning"
    component: str
    source: str


@dataclass
class FlatWhenBranch:
    """One branch (``when`` or ``elsewhen``) of a when clause.

    ``conditions``: the branch fires when any of them becomes true (``when [c1, c2]``);
    ``assignments`` and ``reinits``: ``(variable name, expression, source line)``;
    ``terminates``: ``(message, source line)``.
    """

    conditions: list[ca.SX]
    assignments: list[tuple[str, ca.SX, str]] = field(default_factory=list)
    reinits: list[tuple[str, ca.SX, str]] = field(default_factory=list)
    terminates: list[tuple[str, str]] = field(default_factory=list)
    asserts: list[FlatAssert] = field(default_factory=list)


@dataclass
class FlatWhen:
    """A when clause: its branches (when, elsewhen, ...), of which only the first whose
    condition rises fires; written in ``component`` (class ``cls``) at ``source``."""

    branches: list[FlatWhenBranch]
    component: str
    cls: str
    source: str

    def assigned(self) -> list[str]:
        """The discrete variables the clause assigns (the same in every branch)."""
        return [a[0] for a in self.branches[0].assignments] if self.branches else []


@dataclass
class FlatSystem:
    """The flattened model: scalar variables, equations, parameters, and their origins."""

    name: str
    time: ca.SX
    variables: list[FlatVariable]
    equations: list[FlatEquation]
    parameters: list[FlatParameter]
    initial_equations: list[FlatEquation] = field(default_factory=list)
    inputs: list[FlatVariable] = field(default_factory=list)
    bound_parameters: dict[str, ca.SX] = field(default_factory=dict)
    unconnected: list[str] = field(default_factory=list)
    connection_sets: list[list[str]] = field(default_factory=list)
    balance: list[dict[str, Any]] = field(default_factory=list)
    # hybrid part (issue 12): discrete variables (kind "discrete", not in ``variables``), the
    # pre() symbols by variable name, event flags, when clauses, discrete equations (lhs a
    # discrete variable, outside when; kind "discrete", not in ``equations``) and asserts
    discrete: list[FlatVariable] = field(default_factory=list)
    pre_symbols: dict[str, ca.SX] = field(default_factory=dict)
    flags: list[FlatFlag] = field(default_factory=list)
    whens: list[FlatWhen] = field(default_factory=list)
    discrete_equations: list[FlatEquation] = field(default_factory=list)
    asserts: list[FlatAssert] = field(default_factory=list)
    conditions: list[FlatCondition] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._by_name = {v.name: v for v in self.variables}
        self._par_by_name = {p.name: p for p in self.parameters}

    def variable(self, name: str) -> FlatVariable:
        """The variable called ``name`` (dotted path)."""
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownNameError(f"{self.name} has no variable {name!r}", name=name,
                                   candidates=list(self._by_name)) from None

    def parameter(self, name: str) -> FlatParameter:
        """The parameter called ``name`` (dotted path)."""
        try:
            return self._par_by_name[name]
        except KeyError:
            raise UnknownNameError(f"{self.name} has no parameter {name!r}", name=name,
                                   candidates=list(self._par_by_name)) from None

    def residuals(self) -> ca.SX:
        """All equation residuals ``lhs - rhs`` as one column, in one vectorised subtraction
        (no per-equation CasADi call); built once (the event pass and alias elimination both
        read it; a pass that changes equations makes a new FlatSystem)."""
        cached = self.__dict__.get("_residual_column")
        if cached is not None and cached[0] == len(self.equations):
            return cached[1]
        if not self.equations:
            return ca.SX(0, 1)
        from acausal.compiler.symbolic.linear import column

        col = column([e.lhs for e in self.equations]) - column([e.rhs for e in self.equations])
        self.__dict__["_residual_column"] = (len(self.equations), col)
        return col

    def residual_list(self) -> list[ca.SX]:
        """Residuals of all equations, built in one vectorised subtraction and cached."""
        missing = [e for e in self.equations if "_residual" not in e.__dict__]
        if missing:
            from acausal.compiler.symbolic.linear import column

            diff = column([e.lhs for e in missing]) - column([e.rhs for e in missing])
            for e, r in zip(missing, ca.vertsplit(diff)):
                e.__dict__["_residual"] = r
        return [e.residual for e in self.equations]

    def __str__(self) -> str:
        lines = [f"FlatSystem {self.name}: {len(self.variables)} variables, "
                 f"{len(self.equations)} equations, {len(self.parameters)} parameters"]
        lines.append("variables:")
        for v in self.variables:
            extra = f" start={v.start:g}" if v.start is not None else ""
            extra += " fixed" if v.fixed else ""
            unit = f" [{v.unit}]" if v.unit else ""
            lines.append(f"  {v.kind:10s} {v.name}{unit}{extra}")
        lines.append("parameters:")
        for p in self.parameters:
            lines.append(f"  {p.name} = {p.value:g}{' ' + p.unit if p.unit else ''}")
        lines.append("equations:")
        for i, e in enumerate(self.equations):
            lines.append(f"  {i:4d} [{e.kind}] {e.describe()}")
        if self.initial_equations:
            lines.append("initial equations:")
            for e in self.initial_equations:
                lines.append(f"  {e.describe()}")
        if self.discrete:
            lines.append("discrete variables:")
            for v in self.discrete:
                lines.append(f"  {v.discrete_kind:10s} {v.name} start={v.start:g}")
        if self.discrete_equations:
            lines.append("discrete equations:")
            for e in self.discrete_equations:
                lines.append(f"  {e.describe()}")
        for w in self.whens:
            lines.append(f"when clause in {w.component or '<top>'} [{_short(w.source)}]:")
            for i, b in enumerate(w.branches):
                head = "when" if i == 0 else "elsewhen"
                lines.append(f"  {head} {', '.join(str(c) for c in b.conditions)}:")
                lines.extend(f"    {n} := {x}" for n, x, _ in b.assignments)
                lines.extend(f"    reinit({n}, {x})" for n, x, _ in b.reinits)
                lines.extend(f"    terminate({m!r})" for m, _ in b.terminates)
                lines.extend(f"    assert({a.condition}, {a.message!r})" for a in b.asserts)
        return "\n".join(lines)
