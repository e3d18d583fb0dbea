"""Code generation: the causal plan as a semi-explicit DAE of CasADi expressions.

States ``x`` are the selected states, algebraic unknowns ``z`` the iteration variables of torn
blocks (and the unknowns of blocks that stay implicit); every other variable is an explicit
assignment, inlined into the right-hand sides. All assignments are solved from their own
equation in terms of the raw symbols and resolved in one forward substitution
(``casadi.substitute_inplace``), which keeps shared subexpressions shared and the cost linear.
The affine assignments are solved together (:func:`solve_assignments`: a few substitutions
and one element-wise division for all of them, not one of each per equation), so the number
of CasADi calls does not grow with the model. The expressions travel as columns (the
assignments, the substitution, the outputs handed to the problem as
:class:`~acausal.problem.ScalarOutputs`): a Python list of CasADi scalars costs a conversion
of every entry each time it crosses into CasADi or back, seconds at 10^5 outputs.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import casadi as ca
import numpy as np

from acausal.compiler.backend.events import (
    event_data,
    event_expressions,
    known_parameters,
    start_conditions,
)
from acausal.compiler.frontend.flat import FlatParameter, FlatSystem, FlatVariable
from acausal.compiler.gc_pause import gc_paused
from acausal.compiler.structure.causal import CausalSystem
from acausal.compiler.structure.graph import SymbolicGraph, located_equation, start_value
from acausal.compiler.symbolic.external import substitute_forward
from acausal.compiler.symbolic.linear import column, stack, take
from acausal.compiler.symbolic.solve import LINEAR_CONSTANT, LINEAR_PARAMETER, LINEAR_VARIABLE
from acausal.errors import ModelDefinitionError
from acausal.problem import DAEProblem, ScalarOutputs, StructureConditions

_LINEAR = (LINEAR_CONSTANT, LINEAR_PARAMETER, LINEAR_VARIABLE)


@gc_paused
def generate_problem(cs: CausalSystem) -> DAEProblem:
    """Build the :class:`~acausal.problem.DAEProblem` of a causal system (with the cyclic
    garbage collector paused, as in the structural passes: the tens of thousands of SX
    objects made here hold no cycles, and rescanning them was a third of the time)."""
    g = cs.graph
    s = g.structure
    flat = cs.flat
    states = list(cs.states)
    z_idx: list[int] = []
    alg: list[int] = []   # the residual equations of the torn blocks
    residual_names: list[str] = []
    block_of_z: dict[str, str] = {}
    assignments: list[tuple[int, int]] = []   # (equation, variable), in evaluation order
    for k, step in enumerate(cs.steps):
        if step.kind == "assign":
            assignments.append((step.eqs[0], step.vars[0]))
            continue
        torn = step.torn
        desc = (f"{'linear' if step.linear else 'nonlinear'} system #{k} of size {step.size} "
                f"(torn {step.size_torn}) in " +
                ", ".join(sorted({g.origins[e].component or '<top>' for e in step.eqs})))
        for v in torn.tearing_vars:
            z_idx.append(v)
            block_of_z[g.variables[v].name] = desc
        assignments.extend(torn.inner)
        for e in torn.residual_eqs:
            alg.append(e)
            o = g.origins[e]
            residual_names.append(o.describe())  # as written (FlatEquation.describe)
    # every variable's symbol as one column, sliced below: a list of scalars costs microseconds
    # per element each time it is concatenated, a slice of a column a fraction of one
    unknowns = _alias_unknowns(g)
    sym_col = _symbol_column(g, unknowns)
    assigned_defs = assignment_column(g, assignments, sym_col,
                                      unknowns.numel() if unknowns is not None else 0)

    x = take(sym_col, states) if states else ca.SX(0, 1)
    z = take(sym_col, z_idx) if z_idx else ca.SX(0, 1)
    params = list(flat.parameters)
    n_params = len(params)
    p_syms, p_names, p_values, p_lo, p_hi, p_units = _parameter_fields(params)
    p_syms += [i.symbol for i in flat.inputs]
    p_names += [i.name for i in flat.inputs]
    p_values += [i.start if i.start is not None else 0.0 for i in flat.inputs]
    ev = cs.events
    known = known_parameters(ev) if ev is not None else []
    d_offset = len(p_syms)
    p_syms += [k.symbol for k in known]
    p_names += [k.name for k in known]
    p_values = np.array(p_values + [k.value for k in known], float)
    p = ca.vertcat(*p_syms) if p_syms else ca.SX(0, 1)

    ode = [s.var_to_diff[v] for v in states]   # the derivatives' variables

    # outputs: every variable of the graph, every eliminated alias, every parameter
    out_names = [g.variables[v].name for v in range(s.n_vars)] + list(cs.reduced.eliminated)
    eliminated = cs.reduced.eliminated_vector()
    init_res = [r.residual for r in cs.reduced.initial_equations]
    ev_exprs, layout = event_expressions(ev) if ev is not None else ([], None)
    if ev_exprs and cs.reduced.eliminated:
        # the event expressions are in flat symbols: eliminated variables first
        names = list(cs.reduced.eliminated)
        ev_exprs = ca.vertsplit(ca.substitute(
            ca.vertcat(*ev_exprs),
            ca.vertcat(*[cs.reduced.eliminated[n].variable.symbol for n in names]),
            eliminated))

    # the parameters, discrete values and inputs that are outputs too (those not already
    # named), as entries of p in the order they are added: appended to the output column
    # before the substitution (which leaves them as they are), not concatenated after it
    named = set(out_names)
    extra: list[tuple[str, ca.SX, int]] = []
    for j, k in enumerate(known[:len(ev.discrete) if ev is not None else 0]):
        extra.append((k.name, k.symbol, d_offset + j))
    extra += zip(p_names[:n_params], p_syms[:n_params], range(n_params))
    extra += [(i.name, i.symbol, n_params + j) for j, i in enumerate(flat.inputs)]
    added = []
    for name, sym, at in extra:
        if name not in named:
            named.add(name)
            added.append((name, sym, at))
    all_syms = sym_col if len(g.symbols) == s.n_vars else sym_col[:s.n_vars, 0]
    p_at = [at for _, _, at in added]
    # (all of p in order, the common case: p itself, not a slice of every entry)
    p_out = (p if p_at == list(range(len(p_syms))) else take(p, p_at) if p_at
             else ca.SX(0, 1))
    # the parts travel as columns, each one object through the substitution: a Python list
    # of CasADi scalars costs a conversion per element each way (seconds at 10^5 outputs)
    if assignments:
        # Only what the substitution changes goes through it: the assigned symbols (which
        # come back as their resolved definitions) and the expressions. The variables'
        # outputs are then their symbols with the assigned ones replaced, the derivatives
        # of the states taken from them: the same entries as substituting every output,
        # without the states and parameters passing through the substitution's function
        # (most of its cost is building that function, per output). (Assigned variables
        # and derivatives are variables of the structure: indices below ``s.n_vars``.)
        assigned_vars = [v for _, v in assignments]
        asg = take(sym_col, assigned_vars)
        asg_c, alg_c, el_c, init_c, ev_c = substitute_forward(
            [asg], [assigned_defs],
            [asg, _residual_column(g, alg), eliminated, column(init_res), column(ev_exprs)])
        vars_c = ca.SX(all_syms)   # a copy: all_syms may be alias elimination's column
        vars_c.nz[assigned_vars] = asg_c
        ode_c = take(vars_c, ode) if ode else ca.SX(0, 1)
        out_c = stack([vars_c, el_c, p_out])
    else:
        ode_c = take(sym_col, ode) if ode else ca.SX(0, 1)
        alg_c, init_c, ev_c = _residual_column(g, alg), column(init_res), column(ev_exprs)
        out_c = stack([all_syms, eliminated, p_out])
    ev_e = _split(ev_c)
    outputs = ScalarOutputs(zip(out_names + [name for name, _, _ in added], _split(out_c)))
    if len(outputs) == out_c.numel():  # else a name given twice: DAEProblem checks
        outputs.column = out_c

    start_of = start_value
    fixed, guesses, units, bounds = _declared(flat.variables, g.variables)

    x_names = [g.variables[v].name for v in states]
    events = (event_data(ev, ev_e, layout, x, x_names, d_offset)
              if ev is not None and not ev.empty else None)
    if events is not None:
        _check_free(list(ev_e), x, z, p, flat.time, "the event equations",
                    extra=events.flags)
    n_known = len(known)
    try:
        problem = DAEProblem(
            t=flat.time, x=x, z=z, p=p,
            ode=ode_c, alg=alg_c,
            x_names=x_names,
            z_names=[g.variables[v].name for v in z_idx],
            p_names=p_names, p_values=p_values,
            x_start=np.array([start_of(g.variables[v]) for v in states], float),
            x_nominal=np.array([np.nan if g.variables[v].nominal is None else g.variables[v].nominal
                                for v in states], float),
            z_start=np.array([start_of(g.variables[v]) for v in z_idx], float),
            outputs=outputs, fixed=fixed,
            initial_equations=init_c,
            xdot=ca.SX(0, 1), guesses=guesses,
            inputs=[i.name for i in flat.inputs],
            residual_names=residual_names, block_of_z=block_of_z,
            name=flat.name,
            # (None: NaN, no bound for the problem)
            p_min=np.array(p_lo + [-np.inf] * (len(flat.inputs) + n_known), float),
            p_max=np.array(p_hi + [np.inf] * (len(flat.inputs) + n_known), float),
            events=events,
            structure=_structure_conditions(cs, p, p_names, p_values),
            initial_equation_names=[r.origin.describe() for r in cs.reduced.initial_equations],
            units=_units(units, flat, p_units),
            bounds=bounds,
        )
    except ValueError:
        # the problem's packed function rejects free symbols; in the generated equations
        # they are a compiler bug, named by this check (run only then: it would build a
        # second function of the whole problem)
        _check_free([ode_c, alg_c], x, z, p, flat.time, "the generated equations")
        raise
    start_conditions(problem)
    return problem


def _declared(flat_vars: Sequence[FlatVariable], graph_vars: Sequence[FlatVariable]
              ) -> tuple[dict[str, float], dict[str, float], dict[str, str],
                         dict[str, tuple[float, float]]]:
    """The fixed start values, the guesses, the units and the bounds declared by the
    variables: every flat variable, then those of the graph that are not (the ones index
    reduction adds), each name once (in the order of its first variable, with the values of
    the last flat variable of a name given twice, as a dict of them by name would keep).

    One pass over the variables reads all four: at 10^5 variables each pass over them
    costs tens of milliseconds, more per variable the larger the model (they are spread
    over the whole heap)."""
    fixed: dict[str, float] = {}
    guesses: dict[str, float] = {}
    units: dict[str, str] = {}
    bounds: dict[str, tuple[float, float]] = {}
    seen: set[str] = set()

    def read(variables: Iterable[FlatVariable]) -> None:
        for var in variables:
            name = var.name
            seen.add(name)
            if var.unit:
                units[name] = var.unit
            if var.min is not None or var.max is not None:
                bounds[name] = (-np.inf if var.min is None else var.min,
                                np.inf if var.max is None else var.max)
            if var.start is None or not var.start_given:
                continue
            if var.fixed:
                fixed[name] = float(var.start)
            else:
                guesses[name] = float(var.start)

    read(flat_vars)
    if len(seen) != len(flat_vars):   # a name given twice: read again, once per name
        for d in (fixed, guesses, units, bounds):
            d.clear()
        read({v.name: v for v in flat_vars}.values())
    extra: list[FlatVariable] = []
    for v in graph_vars:
        if v.name not in seen:
            seen.add(v.name)
            extra.append(v)
    read(extra)
    return fixed, guesses, units, bounds


def solve_assignments(g: SymbolicGraph, assignments: Sequence[tuple[int, int]]
                      ) -> list[ca.SX]:
    """The explicit solution of every assignment ``(equation, variable)`` of the plan, one
    expression each: the entries of :func:`assignment_column`."""
    return _split(assignment_column(g, assignments))


def assignment_column(g: SymbolicGraph, assignments: Sequence[tuple[int, int]],
                      symbols: ca.SX | None = None, kept: int | None = None) -> ca.SX:
    """The explicit solution of every assignment ``(equation, variable)`` of the plan, as
    one column in the order of ``assignments``: the same expressions as
    :meth:`SymbolicGraph.solve_for` one by one, built in a few vectorised CasADi calls
    instead of one substitution and one division per equation.

    An equation affine in its variable is solved as ``-r(v = 0) / coefficient``. Setting
    ``v = 0`` in one equation must not touch the other assigned variables it contains, so
    the equations are coloured: two share a colour only when neither contains the other's
    variable (the sparsity of one Jacobian of all residuals with respect to all assigned
    variables), and each colour is one substitution of its variables by zero in its
    residuals, which is exactly the per-equation substitution for each of them. The
    divisions are one element-wise operation. Nonlinear (inverted) assignments keep
    :meth:`~SymbolicGraph.solve_for`. The parts stay columns (put in order by one indexing),
    never lists of scalars: each scalar crossing into or out of CasADi costs microseconds.
    ``symbols``, when the caller has it, is the column of all of ``g.symbols`` (the assigned
    variables are then sliced from it instead of concatenated again), ``kept`` the number
    of alias unknowns the graph starts with (the size of :func:`_alias_unknowns`, 0 for
    none; None: looked up here).

    The dependency pattern is read from alias elimination's incidence where it holds (the
    equations still its residuals, the variables still its unknowns: :func:`_kept_pattern`),
    instead of another sparsity sweep of the whole graph, which costs more per equation the
    larger the model is.
    """
    linear: list[int] = []
    other: list[int] = []
    for k, (e, v) in enumerate(assignments):
        (linear if g.kinds.get((e, v)) in _LINEAR else other).append(k)
    parts: list[ca.SX] = []
    if linear:
        eqs = [assignments[k][0] for k in linear]
        vs = [assignments[k][1] for k in linear]
        res, sliced = _residuals(g, eqs)
        var = (take(symbols, vs) if symbols is not None
               else ca.vertcat(*[g.symbols[v] for v in vs]))
        keys = [assignments[k] for k in linear]
        # one indexing of the column the graph split its coefficients from, where it keeps
        # it (SymbolicGraph.coefficient_column), instead of a conversion of every scalar
        coef = g.coefficient_column(keys)
        pattern = _kept_pattern(g, eqs, vs, kept) if sliced else None
        classes = _colour_pattern(len(linear), *(
            pattern if pattern is not None else _dependency_pattern(g, eqs, res, var)))
        zeroed = stack([ca.substitute(take(res, rows), take(var, rows), ca.SX.zeros(len(rows)))
                         for rows in classes])
        if len(classes) > 1:  # back to the order of ``linear``
            zeroed = take(zeroed, np.argsort(np.concatenate(classes), kind="stable"))
        parts.append(-zeroed / coef)
    if other:
        parts.append(ca.vertcat(*[g.solve_for(*assignments[k]) for k in other]))
    if not parts:
        return ca.SX(0, 1)
    col = stack(parts)
    if linear and other:  # entry i of col is assignment (linear + other)[i]
        col = take(col, np.argsort(np.array(linear + other), kind="stable"))
    return col


#: Equations with more unknowns than this are differentiated apart in
#: :func:`_dependency_pattern`.
_DENSE_ROW = 64


def _kept_pattern(g: SymbolicGraph, eqs: list[int], variables: list[int],
                  kept: int | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`_dependency_pattern` of the residuals of ``eqs`` in the symbols of
    ``variables``, read from the incidence alias elimination computed
    (``AliasResult.incidence``: the exact dependency pattern of its residual column in its
    unknown column) instead of a sweep: row ``i`` depends on column ``j`` where the unknown
    of ``variables[j]`` is in that incidence of ``eqs[i]``. The caller has checked that the
    residuals of ``eqs`` are the entries of that column; None (sweep instead) when there is
    no current incidence or a variable is not one of its unknowns (one index reduction
    added, or the graph's symbols no longer the alias unknowns). ``kept``: the size of
    :func:`_alias_unknowns` of ``g`` (0: none) when the caller has it."""
    red = getattr(g, "reduced", None)
    inc = red.incidence() if red is not None else None
    if inc is None:
        return None
    if kept is None:
        col = _alias_unknowns(g)
        kept = col.numel() if col is not None else 0
    n = kept
    vs = np.asarray(variables, dtype=np.int64)
    if not n or (len(vs) and int(vs.max()) >= n):
        return None
    indptr, cols = inc
    e = np.asarray(eqs, dtype=np.int64)
    start, count = indptr[e], indptr[e + 1] - indptr[e]
    rows = np.repeat(np.arange(len(e), dtype=np.int64), count)
    # the positions of row i's entries in ``cols``: start[i], start[i] + 1, ...
    at = np.arange(len(rows), dtype=np.int64) - np.repeat(np.cumsum(count) - count, count) \
        + np.repeat(start, count)
    position = np.full(n, -1, dtype=np.int64)
    position[vs] = np.arange(len(vs), dtype=np.int64)
    col = position[cols[at]]
    hit = col >= 0
    return rows[hit], col[hit]


def _dependency_pattern(g: SymbolicGraph, eqs: list[int], res: ca.SX, var: ca.SX
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the nonzeros of ``d res / d var`` (``res`` the residuals of the
    equations ``eqs`` of ``g``): CasADi's sparsity sweep, with the equations that have many
    unknowns in the graph (a ground node's balance of all the flows meeting there) swept
    apart from the others. One sweep of both grows with the square of the size past some
    10^5 rows (7.5 s of the 23 s of code generation at 400k assignments); the pattern is
    the same, row by row."""
    inc = getattr(getattr(g, "structure", None), "incidence", None)
    dense = (np.flatnonzero(np.fromiter((len(inc[e]) for e in eqs), dtype=np.int64,
                                        count=len(eqs)) > _DENSE_ROW)
             if inc is not None else np.zeros(0, dtype=np.int64))
    if not len(dense) or len(dense) == len(eqs):
        rows, cols = ca.jacobian_sparsity(res, var).get_triplet()
        return np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
    rows_all, cols_all = [], []
    for part in (np.setdiff1d(np.arange(len(eqs)), dense), dense):
        r, c = ca.jacobian_sparsity(take(res, part), var).get_triplet()
        rows_all.append(part[np.asarray(r, dtype=np.int64)])
        cols_all.append(np.asarray(c, dtype=np.int64))
    return np.concatenate(rows_all), np.concatenate(cols_all)


def _alias_unknowns(g: SymbolicGraph) -> ca.SX | None:
    """The column alias elimination kept of its unknowns (``AliasResult.unknown_vector``,
    of which ``AliasResult.incidence`` gives the pattern) when the first symbols of ``g``
    are, in order, those unknowns (index reduction appends the ones it adds); else None."""
    red = getattr(g, "reduced", None)   # (None too for a stand-in graph of a test)
    if red is None:
        return None
    kept = red.variables
    n = len(kept)
    if 0 < n <= len(g.symbols) and all(a is v.symbol for a, v in zip(g.symbols, kept)):
        col = red.unknown_vector()
        if col.shape == (n, 1):
            return col
    return None


def _symbol_column(g: SymbolicGraph, unknowns: ca.SX | None) -> ca.SX:
    """Every variable's symbol of ``g`` as one column: the column alias elimination kept of
    its unknowns (:func:`_alias_unknowns`, where it has one) for the variables that are
    still its variables, in its order (those added by index reduction after them
    concatenated), else a concatenation of all. ``unknowns``: :func:`_alias_unknowns` of
    ``g`` (the caller reads its size too)."""
    col = unknowns
    if col is not None:
        n = col.numel()
        return col if n == len(g.symbols) else stack([col, column(g.symbols[n:])])
    return column(g.symbols)


def _residual_column(g: SymbolicGraph, eqs: list[int]) -> ca.SX:
    """The residuals of the equations ``eqs`` of ``g`` as a column: sliced from the column
    alias elimination kept of them (:meth:`AliasResult.residual_vector`, whose entries the
    graph's residuals are) when every one of them is still that residual (not one added or
    rewritten by the structural passes: a differentiated or combined equation), else
    concatenated."""
    return _residuals(g, eqs)[0]


def _residuals(g: SymbolicGraph, eqs: list[int]) -> tuple[ca.SX, bool]:
    """:func:`_residual_column` of ``eqs``, and whether it was sliced from alias
    elimination's column (every one of the equations is still the residual it kept)."""
    red = getattr(g, "reduced", None)   # (None too for a stand-in graph of a test)
    if red is not None and eqs:
        kept = red.equations
        n = len(kept)
        if all(e < n and g.residuals[e] is kept[e].residual for e in eqs):
            col = red.residual_vector()
            if col.numel() == n:
                return take(col, eqs), True
    return column([g.residuals[e] for e in eqs]), False


def _split(col: ca.SX) -> list[ca.SX]:
    """The entries of a column (none for an empty one)."""
    return ca.vertsplit(col) if col.numel() else []


def _colour_classes(sp: ca.Sparsity) -> list[list[int]]:
    """Rows of a square dependency pattern (row i depends on column j) in classes such that
    no row of a class depends on the column of another row of the same class (greedy
    colouring in row order; the diagonal is ignored).

    In row order only the neighbours before a row are coloured when it is, so each row
    looks at those alone: the edges are put in that form (lower end by higher end) with
    numpy, and a row without any takes colour 0 without a lookup."""
    rows, cols = sp.get_triplet()
    return _colour_pattern(sp.size1(), np.asarray(rows, dtype=np.int64),
                           np.asarray(cols, dtype=np.int64))


def _colour_pattern(n: int, rows: np.ndarray, cols: np.ndarray) -> list[list[int]]:
    """:func:`_colour_classes` of the ``n`` x ``n`` pattern with entries ``(rows[k],
    cols[k])``."""
    off = rows != cols
    hi, lo = np.maximum(rows[off], cols[off]), np.minimum(rows[off], cols[off])
    order = np.argsort(hi, kind="stable")
    lower = lo[order].tolist()
    ptr = np.searchsorted(hi[order], np.arange(n + 1)).tolist()
    colour = [0] * n
    classes: list[list[int]] = [[]]
    for i in range(n):
        a, b = ptr[i], ptr[i + 1]
        c = 0
        if a != b:
            taken = {colour[j] for j in lower[a:b]}
            while c in taken:
                c += 1
            if c == len(classes):
                classes.append([])
        colour[i] = c
        classes[c].append(i)
    return classes if n else []


def _units(units: dict[str, str], flat: FlatSystem,
           parameter_units: list[tuple[str, str]] | None = None) -> dict[str, str]:
    """Declared unit by name: ``units`` (those of the variables and derivatives, ``"der(x)"``
    carrying the unit of x over s) and those of the top-level inputs and parameters
    (``parameter_units``: the ``(name, unit)`` of those that have one, when the caller read
    them already)."""
    units.update({u.name: u.unit for u in flat.inputs if u.unit})
    units.update(parameter_units if parameter_units is not None else
                 {q.name: q.unit for q in flat.parameters if q.unit})
    return units


def _parameter_fields(params: Sequence[FlatParameter]
                      ) -> tuple[list[ca.SX], list[str], list[float], list[float | None],
                                 list[float | None], list[tuple[str, str]]]:
    """Symbols, names, values, lower and upper bounds (None: none) of the parameters, and
    the ``(name, unit)`` of those with a unit: one pass over them instead of one per field
    (at 10^4 parameters and more, reading the objects again costs more than the lists)."""
    syms: list[ca.SX] = []
    names: list[str] = []
    values: list[float] = []
    lo: list[float | None] = []
    hi: list[float | None] = []
    units: list[tuple[str, str]] = []
    for q in params:
        syms.append(q.symbol)
        names.append(q.name)
        values.append(q.value)
        lo.append(q.min)
        hi.append(q.max)
        if q.unit:
            units.append((q.name, q.unit))
    return syms, names, values, lo, hi, units


def _structure_conditions(cs: CausalSystem, p: ca.SX, p_names: list[str],
                          p_values: np.ndarray) -> StructureConditions | None:
    """The decisions taken on parameter values, as conditions on the problem's parameter
    vector (None when there are none): those of the linear reduction, and the instants of
    each ``sample(start, interval)`` whose arguments are expressions of parameters."""
    conds = cs.linear.conditions if cs.linear is not None else []
    flags = cs.events.flags if cs.events is not None else []
    if not conds and not any(f.kind == "sample" for f in flags):
        return None
    p_split = ca.vertsplit(p) if p.numel() else []
    name_of = {sym.element_hash(): n for sym, n in zip(p_split, p_names)}
    value_of = dict(zip(p_names, p_values.tolist()))
    kinds, lhs, rhs = [c.kind for c in conds], [c.lhs for c in conds], [c.rhs for c in conds]
    descriptions, parameters = [], []
    samples = []
    for f in flags:
        if f.kind != "sample":
            continue
        for what, expr, value in (("start", f.start_expr, f.start),
                                  ("interval", f.interval_expr, f.interval)):
            names = [] if expr is None else sorted(
                {name_of[sv.element_hash()] for sv in ca.symvar(expr)
                 if sv.element_hash() in name_of})
            if names and len(names) == len(ca.symvar(expr)):
                samples.append((f"the {what} of {f.name.split('#')[0]} in "
                                f"{f.component or '<top>'} [{f.source}] was fixed at "
                                f"{value:g} when the model was compiled", names, expr, value))
    if not conds and not samples:
        return None
    g = cs.built if cs.built is not None else cs.graph
    for c in conds:
        var = g.variables[c.variable].name
        eqs = "; ".join(str(located_equation(g, e)) for e in c.equations[:4])
        more = f" and {len(c.equations) - 4} more" if len(c.equations) > 4 else ""
        if c.kind == "nonzero":
            descriptions.append(f"the pivot {c.lhs} (the coefficient of {var} in a "
                                f"combination of {eqs}{more}) is zero")
        else:
            descriptions.append(f"the terms {c.lhs} and {c.rhs} of {var} in a combination "
                                f"of {eqs}{more} no longer cancel")
        syms = ca.symvar(ca.vertcat(c.lhs, c.rhs))
        parameters.append(sorted({name_of[s.element_hash()] for s in syms
                                  if s.element_hash() in name_of}))
    for text, names, expr, value in samples:
        kinds.append("equal")
        lhs.append(expr)
        rhs.append(ca.SX(value))
        descriptions.append(text)
        parameters.append(names)
    fn = ca.Function("structure", [p], [ca.vertcat(*lhs), ca.vertcat(*rhs)])
    return StructureConditions(fn, kinds, descriptions, parameters,
                               {n: value_of[n] for names in parameters for n in names})


def _check_free(exprs: list[ca.SX], x, z, p, t, what: str, extra: ca.SX | None = None
                ) -> None:
    """Raise (a compiler bug, never a user error) if ``exprs`` contain symbols other than
    those of ``x``, ``z``, ``p``, ``t`` and ``extra``: one CasADi function over them with
    free symbols allowed says which are left, instead of a name lookup per symbol."""
    if not exprs:
        return
    inputs = [x, z, p, t] + ([extra] if extra is not None and extra.numel() else [])
    f = ca.Function("check_free", inputs, [column(exprs)], {"allow_free": True})
    if f.has_free():  # pragma: no cover - a compiler bug, never a user error
        free = [str(s) for s in f.free_sx()]
        raise ModelDefinitionError(f"internal: {what} still contain unresolved symbols "
                                   f"{free[:10]}")
