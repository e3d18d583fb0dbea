"""Causalization statistics in the style of a Modelica tool's translation log.

Definitions (also in the README):

* ``states``: continuous-time states after index reduction and dummy-derivative selection.
* ``time_varying``: unknowns left after alias elimination that are neither states nor
  derivative variables (Dymola's "time-varying variables" with states excluded).
* ``alias``: variables eliminated as ``a = ±b``; ``constant_variables``: variables eliminated
  as constants or parameter expressions (``a = 0``, ``a = 2*p``).
* ``linear_systems`` / ``nonlinear_systems``: sizes of the algebraic loops (BLT blocks with
  more than one equation, or one equation that cannot be solved explicitly), classified by
  whether the residuals are linear in the block's unknowns; ``*_torn``: the number of
  iteration variables of each after tearing.
* ``warnings``: what the compiler could not do as the model asked (a ``state_select="never"``
  variable that is a state), with the variable and the equations that prevent it;
  ``state_selection``: where the numeric check at the start point replaced the structural
  choice of dummy derivatives, and why. Both are shown only when not empty.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

from acausal.compiler.structure.causal import CausalSystem


def in_subtree(path: str, prefix: str) -> bool:
    """Whether the component ``path`` is ``prefix`` or inside it (``prefix`` empty: all)."""
    return prefix == "" or path == prefix or path.startswith(prefix + ".") or \
        path.startswith(prefix + "[")


@dataclass
class Statistics:
    """Counts of what the structural compiler did, for the whole model or one subtree."""

    component: str
    states: int
    time_varying: int
    alias: int
    constant_variables: int
    parameters: int
    equations: int
    linear_systems: list[int]
    linear_systems_torn: list[int]
    nonlinear_systems: list[int]
    nonlinear_systems_torn: list[int]
    assignments: int
    state_names: list[str] = field(default_factory=list)
    dummy_derivatives: list[str] = field(default_factory=list)
    differentiated_equations: int = 0
    index: int = 0
    solvability: dict[str, int] = field(default_factory=dict)
    solvability_rule: str = "permissive"
    zero_crossings: int = 0
    time_events: int = 0
    discrete_variables: int = 0
    when_clauses: int = 0
    discrete_assignments: int = 0
    dynamic_state_sets: int = 0
    timings: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    state_selection: list[str] = field(default_factory=list)
    _cs: CausalSystem | None = field(default=None, repr=False, compare=False)

    def for_component(self, path: str, exclude: list[str] | tuple[str, ...] = ()
                      ) -> Statistics:
        """The same figures restricted to states, variables and blocks of the subtree ``path``.

        A block belongs to the subtree when all its equations originate there. ``exclude``
        removes sub-trees (``for_component("valve1", exclude=["valve1.actuator"])``).
        """
        self.check_component(path)
        return compute(self._cs, path, tuple(exclude))

    def check_component(self, path: str) -> None:
        """Raise :class:`~acausal.errors.UnknownNameError` (with close matches) unless ``path``
        is ``""`` or a component of the model; cheap, for callers that need only the check."""
        from acausal.errors import DetachedModelError, UnknownNameError

        if self._cs is None:  # a CompiledModel loaded from a pickle: the figures only
            raise DetachedModelError(
                f"statistics.for_component({path!r}) needs the structural analysis, which a "
                "compiled model loaded from a pickle (CompiledModel.load, a worker process) "
                "does not keep: its statistics are the figures of the whole model only; "
                "compile the model again with acausal.compile() for those of a component")

        comps = {v.component for v in self._cs.flat.variables} | \
            {p.component for p in self._cs.flat.parameters}
        if path and not any(in_subtree(c, path) for c in comps):
            raise UnknownNameError(f"no component {path!r} in {self._cs.flat.name}",
                                   name=path, candidates=sorted(c for c in comps if c))

    def __str__(self) -> str:
        where = f" of {self.component}" if self.component else ""
        lines = [
            f"Statistics{where}:",
            f"  Continuous time states: {self.states}"
            + (f"  ({', '.join(self.state_names[:12])}"
               f"{', ...' if len(self.state_names) > 12 else ''})" if self.state_names else ""),
            f"  Time-varying variables: {self.time_varying}",
            f"  Alias variables: {self.alias}",
            f"  Constant / parameter-expression variables: {self.constant_variables}",
            f"  Parameters: {self.parameters}",
            f"  Equations after alias elimination: {self.equations}",
            f"  Explicit assignments: {self.assignments}",
            f"  Sizes of linear systems of equations: {self.linear_systems}",
            f"  Sizes after manipulation of the linear systems: {self.linear_systems_torn}",
            f"  Sizes of nonlinear systems of equations: {self.nonlinear_systems}",
            f"  Sizes after manipulation of the nonlinear systems: "
            f"{self.nonlinear_systems_torn}",
        ]
        if self.dummy_derivatives or self.differentiated_equations:
            dd = ", ".join(self.dummy_derivatives[:6])
            if len(self.dummy_derivatives) > 6:
                dd += f", ... ({len(self.dummy_derivatives)} in all; see report())"
            lines.append(f"  Index reduction: index {self.index}, "
                         f"{self.differentiated_equations} differentiated equations, "
                         f"dummy derivatives: {dd or 'none'}")
        if self.dynamic_state_sets:
            lines.append(f"  Dynamic state sets: {self.dynamic_state_sets} (see report())")
        if self.solvability:
            lines.append(f"  Solvability rule '{self.solvability_rule}': " + ", ".join(
                f"{k} {v}" for k, v in sorted(self.solvability.items())))
        if self.zero_crossings or self.time_events or self.discrete_variables:
            lines += [f"  Number of zero crossings: {self.zero_crossings}",
                      f"  Number of time events: {self.time_events}",
                      f"  Discrete variables: {self.discrete_variables} ("
                      f"{self.discrete_assignments} assigned at events, in "
                      f"{self.when_clauses} when clauses and the discrete equations)"]
        lines += [f"  State selection: {n}" for n in self.state_selection]
        lines += [f"  Warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        """Jupyter's rich display: the lines of ``str(self)`` as a two-column table (one
        source for the wording), every cell escaped."""
        import html

        title, *lines = str(self).splitlines()
        cells = []
        for line in lines:
            key, _, value = line.strip().partition(": ")
            cells.append(f"<tr><td>{html.escape(key)}</td><td>{html.escape(value)}</td></tr>")
        return (f"<table><caption>{html.escape(title.rstrip(':'))}</caption>"
                + "".join(cells) + "</table>")

    def as_dict(self) -> dict:
        """Plain-dict form (for JSON/CSV output)."""
        return {k: v for k, v in self.__dict__.items() if not k.startswith("_")}


def compute(cs: CausalSystem, path: str = "", exclude: tuple[str, ...] = ()) -> Statistics:
    """Statistics of the causal system ``cs``, restricted to the subtree ``path``."""

    inside = _subtree_test(path, exclude)
    whole = not path and not exclude   # every test below is true: skipped in the big loops
    g = cs.graph
    s = g.structure
    state_set = set(cs.states)
    state_names = [g.variables[v].name for v in cs.states if inside(g.variables[v].component, path)]
    tv = sum(1 for v, var in enumerate(g.variables[:s.n_vars])
             if v not in state_set and var.kind not in ("derivative", "instream")
             and (whole or inside(var.component, path)))
    elim = Counter(e.kind for e in cs.reduced.eliminated.values()
                   if e.variable.kind not in ("derivative", "instream")
                   and (whole or inside(e.variable.component, path)))
    alias = elim["alias"] + elim["negated_alias"]
    const = elim["constant"] + elim["parameter"]
    params = len(cs.flat.parameters) if whole else sum(
        1 for p in cs.flat.parameters if inside(p.component, path))
    lin, lin_t, nl, nl_t = [], [], [], []
    n_assign = 0
    kinds: dict[str, int] = {}
    for step in cs.steps:
        if not whole and not all(inside(g.origins[e].component, path) for e in step.eqs):
            continue
        if step.kind == "assign":
            n_assign += 1
            kinds[step.solve_kind] = kinds.get(step.solve_kind, 0) + 1
            continue
        for e, v in step.torn.inner:
            k = g.kinds.get((e, v), "")
            kinds[k] = kinds.get(k, 0) + 1
        if step.linear:
            lin.append(step.size)
            lin_t.append(step.size_torn)
        else:
            nl.append(step.size)
            nl_t.append(step.size_torn)
    n_eq = len(g.origins) if whole else sum(1 for o in g.origins if inside(o.component, path))
    dummies = [g.variables[v].name for v in cs.selection.dummy_derivatives
               if inside(g.variables[v].component, path)]
    pres = cs.pantelides
    diffs = {e: n for e, n in (pres.differentiated.items() if pres else ())
             if inside(g.origins[e].component, path)}
    index = (1 + max(diffs.values())) if diffs else (pres.index if pres and not path else
                                                      min(pres.index, 1) if pres else 0)
    ev = cs.events
    zc = te = nd = nw = na = 0
    if ev is not None:
        zc = sum(1 for c in ev.state_conditions if inside(c.component, path))
        te = (sum(1 for c, _ in ev.time_conditions if inside(c.component, path)) +
              sum(1 for f in ev.flags if f.kind == "sample" and inside(f.component, path)))
        nd = sum(1 for v in ev.discrete if inside(v.component, path))
        nw = sum(1 for w in ev.whens if inside(w.component, path))
        na = sum(1 for a in ev.assignments if inside(a.variable.component, path))
    return Statistics(
        component=path, states=len(state_names), time_varying=tv, alias=alias,
        constant_variables=const, parameters=params, equations=n_eq,
        linear_systems=lin, linear_systems_torn=lin_t, nonlinear_systems=nl,
        nonlinear_systems_torn=nl_t, assignments=n_assign, state_names=state_names,
        dummy_derivatives=dummies,
        differentiated_equations=sum(diffs.values()),
        index=index, solvability=kinds,
        solvability_rule=cs.options.solvability, zero_crossings=zc, time_events=te,
        discrete_variables=nd, when_clauses=nw, discrete_assignments=na,
        dynamic_state_sets=(cs.state_sets.count(cs.graph, lambda c: in_subtree(c, path))
                            if cs.state_sets is not None else 0),
        timings=dict(cs.timings), warnings=_mentioning(cs.selection.warnings, path),
        state_selection=_mentioning(cs.selection.notes, path), _cs=cs)


def _subtree_test(path: str, exclude: tuple[str, ...]) -> Callable[[str, str], bool]:
    """``inside(component, path)``: whether ``component`` is in the subtree ``path`` and in
    none of ``exclude``. The test of one component is computed once (a model has far fewer
    components than variables and equations), and for the whole model (``path`` empty, no
    exclusions) it is true without a test."""
    if not path and not exclude:
        return lambda c, p: True
    known: dict[str, bool] = {}

    def inside(c: str, p: str) -> bool:
        ok = known.get(c)
        if ok is None:
            ok = known[c] = in_subtree(c, p) and not any(in_subtree(c, e) for e in exclude)
        return ok

    return inside


def _mentioning(messages: list[str], path: str) -> list[str]:
    """The messages of the whole model, or those naming something of the subtree ``path``."""
    return list(messages) if not path else [m for m in messages if path in m]
