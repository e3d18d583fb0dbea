"""The discrete part of a hybrid model: conditions, zero crossings, time events, event updates.

Modelica's hybrid DAE (specification, appendix B) has three parts: conditions
``c := relation(v)``, discrete updates ``m := f_m(v, c, pre(m))`` and the continuous residual
``0 = f_x(v, c, m)``. Elaboration turns every relation it meets outside ``noEvent`` into a
condition symbol (:class:`~acausal.compiler.frontend.flat.FlatCondition`); this pass, a
function of the flat system, splits the model along those lines:

* each condition whose relation ``a < b`` (or ``<=``) depends on unknowns is a *state event*
  with the zero-crossing function ``a - b``; one that is affine in time and free of unknowns
  (``time >= t0``) is a *time event* at its root; one of parameters only is no event at all
  (its relation is put back literally);
* the discrete equations (outside ``when``) and the when clauses are ordered into one
  event-iteration step: every discrete variable's new value is an expression of the
  unknowns, the new condition values, the pre values and the flags (``initial()``,
  ``terminal()``, ``sample``), sorted so that each uses only values computed before it
  (an algebraic loop through discrete variables is an error that names them);
* ``reinit`` targets, ``terminate`` and ``assert`` are collected with their sources.

The continuous equations keep the condition and discrete-variable symbols: during integration
they are known quantities, appended to the parameters of the generated functions by the back
end (:mod:`acausal.compiler.backend.events`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from acausal.compiler.frontend.flat import (
    FlatAssert,
    FlatCondition,
    FlatFlag,
    FlatSystem,
    FlatVariable,
    FlatWhen,
    _short,
)
from acausal.compiler.symbolic.linear import column, depends
from acausal.errors import ModelDefinitionError
from acausal.math import rewrite_relations


@dataclass
class DiscreteAssignment:
    """The new value of a discrete variable in one event-iteration step."""

    variable: FlatVariable
    expr: ca.SX            # of unknowns, conditions (new values), discrete (new), pre, flags
    origin: str            # "when in comp [file.py:12]" or the discrete equation as written


@dataclass
class Reinit:
    """``reinit(variable, expr)`` of one when branch, fired with ``fire``."""

    variable: str
    expr: ca.SX
    fire: ca.SX
    source: str
    component: str


@dataclass
class EventSystem:
    """The discrete part of a flat model (what :func:`extract_events` found).

    Attributes
    ----------
    state_conditions : conditions whose crossing depends on unknowns (zero crossings).
    time_conditions : ``(condition, t0)`` of conditions affine in time (time events).
    discrete : discrete variables, in the order of their update.
    assignments : the sorted event-iteration step, one per discrete variable.
    whens : the when clauses as flattened; ``fires`` holds each branch's firing expression.
    reinits, terminates : what the when branches do besides assigning.
    asserts : ``(condition, message, level, where)``; inside a when, the condition holds
        unless the branch fires.
    flags : initial(), terminal() and sample flags.
    known : every symbol that is constant between events (discrete variables, then
        conditions): the structural passes treat them as inputs, code generation appends
        them to the parameters.
    """

    state_conditions: list[FlatCondition] = field(default_factory=list)
    time_conditions: list[tuple[FlatCondition, float]] = field(default_factory=list)
    discrete: list[FlatVariable] = field(default_factory=list)
    assignments: list[DiscreteAssignment] = field(default_factory=list)
    whens: list[FlatWhen] = field(default_factory=list)
    fires: list[list[ca.SX]] = field(default_factory=list)
    reinits: list[Reinit] = field(default_factory=list)
    terminates: list[tuple[ca.SX, str]] = field(default_factory=list)
    asserts: list[tuple[ca.SX, str, str]] = field(default_factory=list)
    flags: list[FlatFlag] = field(default_factory=list)
    pre_symbols: dict[str, ca.SX] = field(default_factory=dict)
    _new_values: tuple[ca.SX, ca.SX] | None = None

    def new_discrete_values(self) -> ca.SX:
        """Column of every discrete variable's value after one step (its held value where
        nothing assigns it), in the order of :attr:`discrete`."""
        if self._new_values is None:
            return column([v.symbol for v in self.discrete])
        return self._new_values[1]

    @property
    def conditions(self) -> list[FlatCondition]:
        """State-event conditions, then time-event conditions (their order in ``known``)."""
        return self.state_conditions + [c for c, _ in self.time_conditions]

    @property
    def known(self) -> list[ca.SX]:
        return [v.symbol for v in self.discrete] + [c.symbol for c in self.conditions]

    @property
    def empty(self) -> bool:
        return not (self.discrete or self.conditions or self.whens or self.flags or
                    self.asserts)

    @property
    def n_zero_crossings(self) -> int:
        return len(self.state_conditions)

    @property
    def n_time_events(self) -> int:
        """Fixed instants plus ``sample`` clocks."""
        return len(self.time_conditions) + sum(1 for f in self.flags if f.kind == "sample")


def relation(op: int, lhs: ca.SX, rhs: ca.SX) -> ca.SX:
    """The literal relation ``lhs < rhs`` (``OP_LT``) or ``lhs <= rhs`` (``OP_LE``)."""
    return ca.SX.binary(op, ca.SX(lhs), ca.SX(rhs))


def condition_name(c: FlatCondition) -> str:
    """The relation as written, with its component and source line."""
    where = c.component or "<top>"
    src = f" [{_short(c.source)}]" if c.source else ""
    return f"{c.name} in {where}{src}"


def _classify(flat: FlatSystem) -> tuple[list[FlatCondition], list[tuple[FlatCondition, float]],
                                         list[FlatCondition]]:
    """State, time and static conditions.

    A state condition's crossing depends on unknowns; a time condition's is affine in time
    and free of unknowns and of discrete values (its root is computed at the parameters'
    values); a static one depends on neither unknowns nor time (parameters, discrete values:
    constant between events, so it is evaluated where it stands).
    """
    conds = list(flat.conditions)
    if not conds:
        return [], [], []
    # top-level inputs vary in time (simulate(inputs=...)): relations on them are crossings
    unknowns = column([v.symbol for v in flat.variables] + [u.symbol for u in flat.inputs])
    held = column([v.symbol for v in flat.discrete] + list(flat.pre_symbols.values()) +
                   [f.symbol for f in flat.flags] + [c.symbol for c in conds])
    crossing = column([c.lhs - c.rhs for c in conds])
    on_unknowns = depends(crossing, unknowns)
    on_held = depends(crossing, held)
    on_time = depends(crossing, flat.time)
    state, timed, static = [], [], []
    t_only = [k for k in range(len(conds))
              if on_time[k] and not on_unknowns[k] and not on_held[k]]
    roots: dict[int, float] = {}
    if t_only:
        g = column([crossing[k] for k in t_only])
        slope = ca.jacobian(g, flat.time)
        affine = ~depends(slope, ca.vertcat(flat.time, unknowns))
        p_syms = column([q.symbol for q in flat.parameters])
        p_vals = np.array([q.value for q in flat.parameters], float)
        f = ca.Function("time_roots", [p_syms, flat.time], [g, slope])
        g0, dg = (np.asarray(a, float).ravel() for a in f(p_vals, 0.0))
        for j, k in enumerate(t_only):
            if affine[j] and dg[j] != 0.0:
                roots[k] = float(-g0[j] / dg[j])
    for k, c in enumerate(conds):
        if k in roots:
            timed.append((c, roots[k]))
        elif on_unknowns[k] or on_time[k]:
            state.append(c)  # nonlinear in time only: located by the root finder
        else:
            static.append(c)
    return state, timed, static


def _literal(c: FlatCondition) -> ca.SX:
    return relation(c.op, c.lhs, c.rhs)


def extract_events(flat: FlatSystem) -> tuple[FlatSystem, EventSystem]:
    """Split ``flat`` into its continuous part and its :class:`EventSystem`.

    The returned flat system is ``flat`` itself when the model has no discrete part;
    otherwise a copy whose equations have the parameter-only conditions put back literally.
    ``flat`` is not changed.

    Raises
    ------
    ModelDefinitionError
        For an algebraic loop through discrete variables (naming them), a flag
        (``initial()``, ``sample``) used outside a when condition, or a discrete variable
        assigned both by a when clause and by a discrete equation.
    """
    flat = conditions_of_relations(flat)
    ev = EventSystem(discrete=list(flat.discrete), whens=list(flat.whens),
                     flags=list(flat.flags), pre_symbols=dict(flat.pre_symbols))
    if not (flat.conditions or flat.discrete or flat.whens or flat.flags or flat.asserts
            or flat.discrete_equations):
        return flat, ev
    state, timed, static = _classify(flat)
    ev.state_conditions, ev.time_conditions = state, timed
    out = flat
    if static:
        syms = column([c.symbol for c in static])
        lits = column([_literal(c) for c in static])
        out = _substituted(flat, syms, lits)
        ev.state_conditions = [_subst_condition(c, syms, lits) for c in state]
        ev.time_conditions = [(_subst_condition(c, syms, lits), t0) for c, t0 in timed]
    _check_flags_only_in_whens(out, ev)
    _build_step(out, ev, static)
    return out, ev


def conditions_of_relations(flat: FlatSystem) -> FlatSystem:
    """``flat`` with every relation node (``OP_LT``/``OP_LE``) of its continuous equations,
    discrete equations and when conditions replaced by a condition symbol
    (:attr:`FlatSystem.conditions`); ``flat`` itself when there is none.

    Only equations that CasADi does not find smooth are walked (one C++ test each), so a
    model without relations pays nothing; ``noEvent`` has already rewritten the relations it
    covers into a relation-free form.
    """
    eqs = flat.equations
    col = flat.residuals()
    cand = [] if col.is_smooth() else _non_smooth_rows(col)  # C++ walks, not one per equation
    dcand = [k for k, e in enumerate(flat.discrete_equations) if not e.rhs.is_smooth()]
    wconds = [(i, j, k) for i, w in enumerate(flat.whens) for j, br in enumerate(w.branches)
              for k, c in enumerate(br.conditions) if not ca.SX(c).is_smooth()]
    if not (cand or dcand or wconds):
        return flat
    conds: list[FlatCondition] = list(flat.conditions)
    seen: dict[tuple[int, int, int], ca.SX] = {}
    where = {"component": "", "source": ""}

    def make(op: int, a: ca.SX, b: ca.SX) -> ca.SX:
        key = (op, a.element_hash(), b.element_hash())
        sym = seen.get(key)
        if sym is None:
            text = f"{a} {'<' if op == ca.OP_LT else '<='} {b}"
            sym = ca.SX.sym(f"c{len(conds) + 1}({text})")
            seen[key] = sym
            conds.append(FlatCondition(text, sym, op, a, b, where["component"],
                                       where["source"]))
        return sym

    from dataclasses import replace

    from acausal.compiler.frontend.flat import FlatEquation

    def fixed(e: FlatEquation) -> FlatEquation:
        where["component"], where["source"] = e.component, e.source
        lhs, rhs = ca.vertsplit(rewrite_relations(ca.densify(ca.vertcat(e.lhs, e.rhs)), make))
        return FlatEquation(lhs, rhs, e.component, e.source, e.cls, e.kind, e.label)

    new_eqs = list(eqs)
    for k in cand:
        new_eqs[k] = fixed(eqs[k])
    new_deqs = list(flat.discrete_equations)
    for k in dcand:
        new_deqs[k] = fixed(new_deqs[k])
    whens = flat.whens
    if wconds:
        whens = [replace(w, branches=[replace(b, conditions=list(b.conditions))
                                      for b in w.branches]) for w in flat.whens]
        for i, j, k in wconds:
            w = whens[i]
            where["component"], where["source"] = w.component, w.source
            c = ca.densify(ca.SX(w.branches[j].conditions[k]))
            w.branches[j].conditions[k] = rewrite_relations(c, make)
    return replace(flat, equations=new_eqs, discrete_equations=new_deqs, whens=whens,
                   conditions=conds)


def _non_smooth_rows(col: ca.SX, lo: int = 0, hi: int | None = None) -> list[int]:
    """The rows of the residual column ``col`` (``lhs - rhs``, smooth exactly when both
    sides are) in ``lo:hi`` that CasADi does not find smooth, ascending: halves are tested
    whole and only a non-smooth half is split again, so a model with a few relations costs
    a few dozen C++ walks instead of two CasADi calls per equation."""
    hi = col.numel() if hi is None else hi
    if hi - lo <= 16:
        return [k for k in range(lo, hi) if not col[k].is_smooth()]
    mid = (lo + hi) // 2
    out = []
    for a, b in ((lo, mid), (mid, hi)):
        if not col[a:b].is_smooth():
            out += _non_smooth_rows(col, a, b)
    return out


def _subst_condition(c: FlatCondition, syms: ca.SX, lits: ca.SX) -> FlatCondition:
    lhs, rhs = ca.substitute([c.lhs, c.rhs], [syms], [lits])
    return FlatCondition(c.name, c.symbol, c.op, lhs, rhs, c.component, c.source)


def _substituted(flat: FlatSystem, syms: ca.SX, lits: ca.SX) -> FlatSystem:
    """A copy of ``flat`` with the symbols ``syms`` replaced by ``lits`` in its equations."""
    from dataclasses import replace

    from acausal.compiler.frontend.flat import FlatEquation

    def fix(eqs: list[FlatEquation]) -> list[FlatEquation]:
        if not eqs:
            return eqs
        lhs = ca.substitute(column([e.lhs for e in eqs]), syms, lits)
        rhs = ca.substitute(column([e.rhs for e in eqs]), syms, lits)
        return [FlatEquation(a, b, e.component, e.source, e.cls, e.kind, e.label)
                for a, b, e in zip(ca.vertsplit(lhs), ca.vertsplit(rhs), eqs)]

    return replace(flat, equations=fix(flat.equations),
                   initial_equations=fix(flat.initial_equations),
                   discrete_equations=fix(flat.discrete_equations))


def _check_flags_only_in_whens(flat: FlatSystem, ev: EventSystem) -> None:
    if not ev.flags:
        return
    flags = column([f.symbol for f in ev.flags])
    cont = column([e.lhs - e.rhs for e in flat.equations])
    used = depends(cont, flags) if cont.numel() else []
    for e, u in zip(flat.equations, used):
        if u:
            names = [f.name for f in ev.flags
                     if ca.depends_on(e.lhs - e.rhs, f.symbol)]
            raise ModelDefinitionError(
                f"{', '.join(names)} in the equation {e.written()}: initial(), terminal() and "
                "sample() are event conditions; use them in a when condition (a continuous "
                "equation cannot depend on them)")


def _rising(cond: ca.SX, now: tuple[ca.SX, ca.SX], pre: tuple[ca.SX, ca.SX]) -> ca.SX:
    """``cond and not pre(cond)``: ``now``/``pre`` substitute the symbols that change."""
    c_now = ca.substitute(cond, now[0], now[1])
    c_pre = ca.substitute(cond, pre[0], pre[1])
    return ca.logic_and(c_now, ca.logic_not(c_pre))


def _build_step(flat: FlatSystem, ev: EventSystem, static: list[FlatCondition]) -> None:
    """Order the discrete updates into one event-iteration step (in flat symbols).

    In the step, a discrete variable ``d`` stands for its new value, ``pre(d)`` for the value
    held during integration (the parameter entry ``d`` of the generated functions), a
    condition for its relation evaluated literally, a continuous ``pre(x)`` for ``x`` (the
    left limit of a continuous variable is its value). ``static`` conditions (free of
    unknowns and time, e.g. on discrete variables) are relations evaluated where they stand.
    """
    conds = ev.conditions + static
    c_syms = column([c.symbol for c in conds])
    c_new = column([_literal(c) for c in conds])
    flags = column([f.symbol for f in ev.flags])
    by_name = {v.name: v for v in ev.discrete}
    held = {n: ca.SX.sym(f"held({n})") for n in by_name}
    cont = {v.name: v.symbol for v in flat.variables}
    missing = [n for n in ev.pre_symbols if n not in by_name and n not in cont]
    if missing:
        raise ModelDefinitionError(f"pre({missing[0]}): {missing[0]} is not a variable of "
                                   f"{flat.name}")
    pre_from = column(list(ev.pre_symbols.values()))
    pre_to = column([held[n] if n in by_name else cont[n] for n in ev.pre_symbols])
    d_syms = column([v.symbol for v in ev.discrete])
    h_syms = column([held[v.name] for v in ev.discrete])

    def now_value(expr: ca.SX) -> ca.SX:
        e = ca.substitute(ca.SX(expr), pre_from, pre_to)
        return ca.substitute(e, c_syms, c_new)

    s_syms = column([c.symbol for c in static])
    s_lit = column([_literal(c) for c in static])

    def pre_value(expr: ca.SX) -> ca.SX:
        e = ca.substitute(ca.substitute(ca.SX(expr), s_syms, s_lit), pre_from, pre_to)
        e = ca.substitute(e, d_syms, h_syms)
        return ca.substitute(e, flags, ca.SX.zeros(flags.numel())) if flags.numel() else e

    defs: dict[str, tuple[ca.SX, str]] = {}
    for e in flat.discrete_equations:
        name = e.lhs.name() if e.lhs.is_symbolic() else ""
        where = e.written()
        if name not in by_name:
            raise ModelDefinitionError(f"discrete equation {where}: the left-hand side must be "
                                       "a Discrete variable")
        if name in defs:
            raise ModelDefinitionError(f"{name} is assigned twice: by {defs[name][1]} and by "
                                       f"{where}")
        defs[name] = (now_value(e.rhs), where)
    for w in ev.whens:
        where = f"when in {w.component or '<top>'} [{_short(w.source)}]"
        fires: list[ca.SX] = []
        earlier = ca.SX(0)
        for br in w.branches:
            rising = ca.SX(0)
            for c in br.conditions:
                rising = ca.logic_or(rising, ca.logic_and(now_value(c),
                                                          ca.logic_not(pre_value(c))))
            fires.append(ca.logic_and(rising, ca.logic_not(earlier)))
            earlier = ca.logic_or(earlier, rising)
        ev.fires.append(fires)
        for k, br in enumerate(w.branches):
            for n, _, src in br.assignments:
                if n not in by_name:
                    raise ModelDefinitionError(
                        f"{where}, line {_short(src)}: {n} is not a Discrete variable; "
                        "when-equations assign discrete variables")
            for n, expr, src in br.reinits:
                ev.reinits.append(Reinit(n, now_value(expr), fires[k], src, w.component))
            for msg, src in br.terminates:
                ev.terminates.append((fires[k], f"{msg} (terminate in "
                                                f"{w.component or '<top>'} [{_short(src)}])"))
            for a in br.asserts:
                ev.asserts.append((ca.logic_or(ca.logic_not(fires[k]), now_value(a.condition)),
                                   _assert_message(a), a.level))
        names = sorted({n for br in w.branches for n, _, _ in br.assignments})
        for n in names:
            if n in defs:
                raise ModelDefinitionError(f"{n} is assigned twice: by {defs[n][1]} and by "
                                           f"{where}")
            expr = held[n]  # no branch fires: the variable keeps its value
            for k in reversed(range(len(w.branches))):
                val = next((now_value(e) for m, e, _ in w.branches[k].assignments if m == n),
                           None)
                if val is not None:
                    expr = ca.if_else(fires[k], val, expr)
            defs[n] = (expr, where)
    for a in flat.asserts:
        ev.asserts.append((now_value(a.condition), _assert_message(a), a.level))
    ev.assignments = _sorted_assignments(ev, defs)
    # what the reinits, terminates, asserts and firing conditions read of a discrete
    # variable is its new value of this step; then the held values are the parameter
    # entries themselves
    new = column([_new_value(ev, v) for v in ev.discrete])

    def final(e: ca.SX) -> ca.SX:
        return ca.substitute(ca.substitute(e, d_syms, new), h_syms, d_syms)

    for a in ev.assignments:
        a.expr = ca.substitute(a.expr, h_syms, d_syms)
    for r in ev.reinits:
        r.expr, r.fire = final(r.expr), final(r.fire)
    ev.terminates = [(final(f), m) for f, m in ev.terminates]
    ev.asserts = [(final(c), m, lv) for c, m, lv in ev.asserts]
    ev.fires = [[final(f) for f in fs] for fs in ev.fires]
    ev._new_values = (d_syms, column([_new_value(ev, v) for v in ev.discrete]))


def _new_value(ev: EventSystem, v: FlatVariable) -> ca.SX:
    for a in ev.assignments:
        if a.variable is v:
            return a.expr
    return v.symbol


def _assert_message(a: FlatAssert) -> str:
    return f"{a.message} (assert in {a.component or '<top>'} [{_short(a.source)}])"


def _sorted_assignments(ev: EventSystem, defs: dict[str, tuple[ca.SX, str]]
                        ) -> list[DiscreteAssignment]:
    """Topological order of the discrete updates, each with the new values it uses
    substituted (an algebraic loop through discrete variables is an error naming them)."""
    index = {v.name: i for i, v in enumerate(ev.discrete)}

    def sym(name: str) -> ca.SX:
        return ev.discrete[index[name]].symbol

    deps = {n: [m for m in defs if m != n and ca.depends_on(expr, sym(m))]
            for n, (expr, _) in defs.items()}
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(n: str, path: list[str]) -> None:
        if state.get(n) == 2:
            return
        if state.get(n) == 1:
            loop = path[path.index(n):] + [n]
            raise ModelDefinitionError(
                "algebraic loop through discrete variables: " + " -> ".join(loop) +
                " (each is computed from the next in the same event iteration; break the "
                "loop with pre() of one of them). Assigned by: " +
                "; ".join(defs[m][1] for m in dict.fromkeys(loop)))
        state[n] = 1
        for m in deps[n]:
            visit(m, path + [n])
        state[n] = 2
        order.append(n)

    for n in sorted(defs, key=index.__getitem__):
        visit(n, [])
    out = []
    new: dict[str, ca.SX] = {}
    for n in order:
        expr, origin = defs[n]
        used = deps[n]
        if used:
            expr = ca.substitute(expr, column([sym(m) for m in used]),
                                 column([new[m] for m in used]))
        new[n] = expr
        out.append(DiscreteAssignment(ev.discrete[index[n]], expr, origin))
    return out
