"""Reports of a causal system for people: text, and a picture of the sorted incidence matrix."""

from __future__ import annotations

from typing import Any

import casadi as ca

from acausal.compiler.backend.statistics import compute, in_subtree
from acausal.compiler.frontend.flat import _short
from acausal.compiler.structure.causal import CausalSystem
from acausal.compiler.structure.matching import augment, maximum_matching
from acausal.errors import optional_import


def report(cs: CausalSystem, component: str = "") -> str:
    """States, dummy derivatives, and every block with its equations, variables and origins
    (after the statistics, which end with the state-selection notes and the warnings)."""
    g = cs.graph
    st = compute(cs, component)
    out = [str(st), ""]
    out.append("States: " + (", ".join(st.state_names) or "none"))
    assumed = [n for n in assumed_start_states(cs)
               if in_subtree(_component_of(cs, n), component)]
    if assumed:
        out.append("Start values not fixed and determined by no initial equation (will be "
                   "assumed fixed at initialization): " + ", ".join(assumed))
    if st.dummy_derivatives:
        out.append("Dummy derivatives: " + ", ".join(st.dummy_derivatives))
    if st.dynamic_state_sets:
        out.append(f"Dynamic state selection (switched when |det| < {cs.state_sets.threshold:g}"
                   " |det| of another): " + " | ".join(
                       f"({a})" for a in cs.state_sets.describe(g)))
    if cs.pantelides and cs.pantelides.differentiated:
        out.append("Differentiated equations:")
        for e, n in sorted(cs.pantelides.differentiated.items()):
            o = g.origins[e]
            if in_subtree(o.component, component):
                out.append(f"  {_eq(g, e)}  ×{n}  ({o.component or '<top>'}, "
                           f"{_short(o.source)})")
    out.append("")
    out.append("Sorted equations (BLT order):")
    for k, step in enumerate(cs.steps):
        if not all(in_subtree(g.origins[e].component, component) for e in step.eqs):
            continue
        if step.kind == "assign":
            e, v = step.eqs[0], step.vars[0]
            o = g.origins[e]
            out.append(f"  [{k}] {g.variables[v].name} := from {_eq(g, e)}   "
                       f"({o.component or '<top>'}, {_short(o.source)}; {step.solve_kind})")
            continue
        kind = "linear" if step.linear else "nonlinear"
        comps = sorted({g.origins[e].component or "<top>" for e in step.eqs})
        out.append(f"  [{k}] {kind} system of size {step.size}, torn to {step.size_torn} "
                   f"(components: {', '.join(comps)})")
        t = step.torn
        out.append("      iteration variables: " +
                   ", ".join(g.variables[v].name for v in t.tearing_vars))
        for e in t.residual_eqs:
            o = g.origins[e]
            out.append(f"      residual: {_eq(g, e)}   ({o.component or '<top>'}, "
                       f"{_short(o.source)})")
        for e, v in t.inner:
            out.append(f"      inner: {g.variables[v].name} := from {_eq(g, e)}")
    out += _events_report(cs, component)
    return "\n".join(out)


def assumed_start_states(cs: CausalSystem) -> list[str]:
    """The states whose start value initialization will take as an initial condition
    although it is not ``fixed``: those that no initial equation or fixed start value
    determines, computed structurally as initialization does
    (:mod:`acausal.solvers.initialization`): a maximum matching of the model equations,
    the initial equations and the fixed start values (alias-eliminated variables through
    their expressions) to the unknowns of the final graph, extended by the conditions
    ``state = start`` in state order; the states whose condition is matched are assumed.
    Where there is a choice the solver's matching (on the generated problem) may pick
    other states of the same group; the number is the same."""
    g = cs.graph
    n = len(g.variables)
    if not cs.states or not n:
        return []
    adj: list[list[int]] = [list(row) for row in g.structure.incidence]
    extra: list[ca.SX] = [r.residual for r in cs.reduced.initial_equations]
    index = {v.name: i for i, v in enumerate(g.variables)}
    for var in cs.flat.variables:
        if not (var.fixed and var.start_given and var.start is not None):
            continue
        if var.name in index:
            adj.append([index[var.name]])
        elif var.name in cs.reduced.eliminated:
            extra.append(cs.reduced.eliminated[var.name].expr)
    if extra:
        rowptr, cols = ca.jacobian_sparsity(ca.vertcat(*extra),
                                            ca.vertcat(*g.symbols)).get_crs()
        adj += [list(cols[rowptr[r]:rowptr[r + 1]]) for r in range(len(extra))]
    m = len(adj)
    adj += [[v] for v in cs.states]
    hard_eq, hard_var = maximum_matching(adj, n, eqs=range(m))
    match_eq = list(hard_eq[:m]) + [-1] * len(cs.states)
    match_var = list(hard_var)
    for k in range(len(cs.states)):
        augment(adj, m + k, match_eq, match_var)
    return [g.variables[v].name for k, v in enumerate(cs.states) if match_eq[m + k] >= 0]


def _component_of(cs: CausalSystem, name: str) -> str:
    for v in cs.graph.variables:
        if v.name == name:
            return v.component
    return ""


def _eq(g: Any, e: int) -> str:
    """Graph equation ``e`` as the user wrote it (source text, label, the flat form when
    short): :meth:`~acausal.compiler.frontend.flat.FlatEquation.text`."""
    return g.origins[e].text(flat=True)


def _events_report(cs: CausalSystem, component: str) -> list[str]:
    """Zero crossings, time events and the sorted event-iteration step (nothing for a
    continuous model)."""
    from acausal.compiler.frontend.events import condition_name

    ev = cs.events
    if ev is None or ev.empty:
        return []
    out = ["", "Zero crossings (state events):"]
    out += [f"  {condition_name(c)}" for c in ev.state_conditions
            if in_subtree(c.component, component)] or ["  none"]
    out.append("Time events:")
    times = [f"  at t = {t0:g}: {condition_name(c)}" for c, t0 in ev.time_conditions
             if in_subtree(c.component, component)]
    times += [f"  {f.name} (every {f.interval:g} from {f.start or 0.0:g}; "
              f"{f.component or '<top>'}, {_short(f.source)})" for f in ev.flags
              if f.kind == "sample" and in_subtree(f.component, component)]
    out += times or ["  none"]
    out.append("Discrete updates at events (sorted):")
    out += [f"  {a.variable.name} := from {a.origin}" for a in ev.assignments
            if in_subtree(a.variable.component, component)] or ["  none"]
    if ev.reinits:
        out.append("Reinit:")
        out += [f"  reinit({r.variable}) ({r.component or '<top>'}, {_short(r.source)})"
                for r in ev.reinits if in_subtree(r.component, component)]
    return out


def plot_incidence(cs: CausalSystem, ax: Any = None, component: str = ""):
    """Spy plot of the incidence matrix with rows and columns in BLT order."""
    plt = optional_import("matplotlib.pyplot", "plot", "plot_incidence()")

    g = cs.graph
    s = g.structure
    eqs, vars_ = [], []
    blocks = []
    for step in cs.steps:
        if not all(in_subtree(g.origins[e].component, component) for e in step.eqs):
            continue
        start = len(eqs)
        eqs.extend(step.eqs)
        vars_.extend(step.vars)
        blocks.append((start, len(step.eqs), step.kind != "assign"))
    col = {v: i for i, v in enumerate(vars_)}
    xs, ys = [], []
    for r, e in enumerate(eqs):
        for v in s.incidence[e]:
            if v in col:
                xs.append(col[v])
                ys.append(r)
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    ax.scatter(xs, ys, s=max(1.0, 2000.0 / max(1, len(eqs))), marker="s", color="k")
    for start, n, is_loop in blocks:
        if is_loop:
            ax.add_patch(plt.Rectangle((start - 0.5, start - 0.5), n, n, fill=False,
                                       edgecolor="tab:red", linewidth=1.5))
    ax.set_xlim(-0.5, len(vars_) - 0.5)
    ax.set_ylim(len(eqs) - 0.5, -0.5)
    ax.set_xlabel("unknowns (BLT order)")
    ax.set_ylabel("equations (BLT order)")
    ax.set_title(f"Sorted incidence of {cs.flat.name}{' / ' + component if component else ''}"
                 f" ({len(eqs)} equations; red: algebraic loops)")
    return ax
