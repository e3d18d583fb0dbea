"""Code generation of the discrete part: :class:`~acausal.problem.EventData` of a hybrid model.

The :class:`~acausal.compiler.frontend.events.EventSystem` is written in the flat model's
symbols; the continuous code generator resolves every flat symbol to an expression of
``(t, x, z, p)`` in one forward substitution, and the event expressions join that
substitution (:func:`event_expressions` before, :func:`event_data` after), so they cost
one pass and share its sub-expressions.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from acausal.compiler.frontend.events import EventSystem, condition_name
from acausal.compiler.frontend.flat import FlatParameter, _short
from acausal.errors import ModelDefinitionError
from acausal.problem import DAEProblem, EventData


def _column(exprs: list[ca.SX]) -> ca.SX:
    return ca.vertcat(*exprs) if exprs else ca.SX(0, 1)


@dataclass
class _Layout:
    n_zero: int
    n_d: int
    n_reinit: int
    n_term: int
    n_assert: int
    n_instants: int


def known_parameters(ev: EventSystem) -> list[FlatParameter]:
    """The discrete entries as parameters of the generated functions (after the real
    parameters and inputs): discrete variables at their start values, then the conditions
    (0 until the start event evaluates them)."""
    out = [FlatParameter(v.name, v.symbol, float(v.start or 0.0), v.component,
                         source=v.source) for v in ev.discrete]
    out += [FlatParameter(c.symbol.name(), c.symbol, 0.0, c.component, source=c.source)
            for c in ev.conditions]
    return out


def event_expressions(ev: EventSystem) -> tuple[list[ca.SX], _Layout]:
    """The event expressions in flat symbols, flattened to one list (see :func:`event_data`)."""
    zero = [c.lhs - c.rhs for c in ev.state_conditions]
    new_d = ca.vertsplit(ev.new_discrete_values()) if ev.discrete else []
    new_c = [ca.SX.binary(c.op, c.lhs, c.rhs) for c in ev.conditions]
    reinit = []
    for r in ev.reinits:
        reinit += [r.expr, r.fire]
    term = [f for f, _ in ev.terminates]
    asserts = [c for c, _, _ in ev.asserts]
    # the root of an affine crossing g(t) = g(0) + t g'(0): an expression of the parameters
    instants = []
    for c, _ in ev.time_conditions:
        g = c.lhs - c.rhs
        t = ca.symvar(g)
        tsym = next(s for s in t if s.name() == "time")
        g0 = ca.substitute(g, tsym, ca.SX(0.0))
        instants.append(-g0 / ca.jacobian(g, tsym))
    exprs = zero + new_d + new_c + reinit + term + asserts + instants
    return exprs, _Layout(len(zero), len(new_d) + len(new_c), len(ev.reinits), len(term),
                          len(asserts), len(instants))


def event_data(ev: EventSystem, resolved: list[ca.SX], layout: _Layout, x: ca.SX,
               x_names: list[str], d_offset: int) -> EventData:
    """The :class:`EventData` from the event expressions resolved to ``(t, x, z, p)``."""
    k = 0

    def take(n: int) -> list[ca.SX]:
        nonlocal k
        part = resolved[k:k + n]
        k += n
        return part

    zero = take(layout.n_zero)
    update_d = take(layout.n_d)
    reinit = take(2 * layout.n_reinit)
    term = take(layout.n_term)
    asserts = take(layout.n_assert)
    instants = take(layout.n_instants)
    x_index = {n: i for i, n in enumerate(x_names)}
    new_x = ca.vertsplit(x) if x.numel() else []
    for j in reversed(range(layout.n_reinit)):
        r = ev.reinits[j]
        i = x_index.get(r.variable)
        if i is None:
            raise ModelDefinitionError(
                f"reinit({r.variable}, ...) in {r.component or '<top>'} [{_short(r.source)}]: "
                f"{r.variable} is not a state of the model after index reduction (states: "
                f"{', '.join(x_names[:12]) or 'none'}); reinit can only set a continuous "
                "state. Give it state_select='always' if it should be one.")
        new_x[i] = ca.if_else(reinit[2 * j + 1], reinit[2 * j], new_x[i])
    flags = _column([f.symbol for f in ev.flags])
    samples = [(float(f.start or 0.0), float(f.interval), i)
               for i, f in enumerate(ev.flags) if f.kind == "sample"]
    return EventData(
        d_names=[v.name for v in ev.discrete] + [c.symbol.name() for c in ev.conditions],
        d_start=np.array([float(v.start or 0.0) for v in ev.discrete] +
                         [0.0] * len(ev.conditions), float),
        d_offset=d_offset,
        flags=flags, flag_names=[f.name for f in ev.flags],
        zero=_column(zero), zero_names=[condition_name(c) for c in ev.state_conditions],
        zero_condition=[len(ev.discrete) + i for i in range(len(ev.state_conditions))],
        samples=samples,
        time_events=[(t0, condition_name(c)) for c, t0 in ev.time_conditions],
        update_d=_column(update_d), update_x=_column(new_x),
        terminate=_column(term), terminate_messages=[m for _, m in ev.terminates],
        asserts=_column(asserts), assert_messages=[m for _, m, _ in ev.asserts],
        assert_levels=[lv for _, _, lv in ev.asserts], n_conditions=len(ev.conditions),
        time_instants=_column(instants))


def condition_values(problem: DAEProblem, p: np.ndarray, t: float = 0.0) -> np.ndarray:
    """The values (1 holds, 0 not; NaN where not finite) of the problem's frozen relations
    at time `t`, the start values of the states and algebraic variables and the parameter
    vector `p` (inputs included): the branches that hold there."""
    ev = problem.events
    n = ev.n_conditions if ev is not None else 0
    if not n:
        return np.zeros(0)
    res = problem._events_packed(t, problem.x_start, problem.z_start, p,
                                 np.zeros(len(ev.flag_names)))
    with np.errstate(all="ignore"):
        new = np.asarray(res[1], float).ravel()[-n:]
    new[~np.isfinite(new)] = np.nan
    return new


def start_conditions(problem: DAEProblem) -> None:
    """Set the start values of the conditions to their relations at the start values of
    the problem (so that the initialization sees the branches that hold there)."""
    ev = problem.events
    n = ev.n_conditions if ev is not None else 0
    if not n:
        return
    new = condition_values(problem, problem.p_values)
    ok = np.isfinite(new)
    ev.d_start[-n:][ok] = new[ok]
    problem.p_values[ev.d_offset + ev.n_d - n:ev.d_offset + ev.n_d][ok] = new[ok]
