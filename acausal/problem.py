"""The plain problem object that the compiler's code generator hands to the solvers.

A :class:`DAEProblem` is a semi-explicit index-1 DAE in CasADi SX expressions together with
the names, start values and initial conditions the solvers need. It is deliberately a plain
data object: the code generator fills it, a test can build one by hand, and every solver
entry point (:func:`~acausal.solvers.simulate`, :func:`~acausal.solvers.initialize`,
:func:`~acausal.solvers.linearize`, :func:`~acausal.solvers.sweep`) takes it.

It lives in neither package on purpose: the compiler's back end
(:mod:`acausal.compiler.backend.codegen`) produces it and the solvers consume it, so both
import this module and it imports neither (only :mod:`acausal.errors` and
:mod:`acausal.units`). The compiler thus
never imports the solvers, which sit above it in the layer order, and a problem written by
hand (:mod:`acausal.solvers.reference_problems`) needs no compilation.

Compiled CasADi functions and integrators are cached on the object itself (attribute
``_cache``), so a problem compiles once however many times it is simulated, and the cache
dies with the problem. Pickling ships the expressions as one serialized CasADi function
(shared sub-expressions are kept) and drops the cache.
"""

from __future__ import annotations

import hashlib
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from acausal.errors import ParameterError, close_names, did_you_mean
from acausal.units import convert_value

__all__ = ["DAEProblem", "EventData", "ScalarOutputs", "StateSetData", "StructureConditions"]


@dataclass(eq=False, repr=False)
class EventData:
    """The discrete part of a hybrid DAE (Modelica's hybrid DAE semantics, spec appendix B).

    During integration the discrete entries ``p[d_offset:d_offset + n_d]`` of the parameter
    vector are constants, so the integrator sees a smooth DAE; the zero-crossing functions
    ``zero`` are watched by its root finder. At an event the solvers run the event iteration:
    with the parameter vector holding the *pre* values of the discrete entries, one step
    ``update_d`` gives their new values (and ``update_x`` the states after ``reinit``); the
    step is repeated with the new values as pre values until nothing changes. Every
    expression is one of the problem's ``(t, x, z, p)`` and, for the update, ``flags``.

    Attributes
    ----------
    d_names : list of str
        The discrete entries: discrete variables, then the frozen relation values
        (conditions, named after the relation as written).
    d_start : numpy.ndarray
        Their values before the start event.
    d_offset : int
        Position of the first discrete entry in ``p``.
    flags : casadi.SX
        Column of flag symbols (``initial()``, ``terminal()``, one per ``sample``): 1 in the
        first iteration of their event, else 0.
    flag_names : list of str
        Names of the flags (``"initial()"``, ``"terminal()"``, ``"sample(0, 0.1)"``).
    zero : casadi.SX
        Zero-crossing functions, one per state-event relation: the relation ``a < b`` (or
        ``<=``, ``>``, ``>=``) changes value where ``a - b`` crosses 0.
    zero_names : list of str
        The relations as written, with component and source line.
    zero_condition : list of int
        Index into ``d_names`` of the condition each crossing freezes.
    samples : list of (float, float, int)
        ``(start, interval, flag index)`` of each ``sample``: time events at start + k·interval.
    time_events : list of (float, str)
        Fixed instants (relations such as ``time >= t0``) and their names.
    update_d : casadi.SX
        New discrete entries after one event-iteration step, function of
        ``(t, x, z, p, flags)`` with ``p`` holding the pre values.
    update_x : casadi.SX
        The states after the ``reinit`` of this step (``x`` itself where nothing reinits).
    terminate : casadi.SX
        Column: > 0.5 where a ``terminate()`` fired in this step.
    terminate_messages : list of str
    asserts : casadi.SX
        Column of assert conditions (> 0.5: holds), function of ``(t, x, z, p)``.
    assert_messages, assert_levels : list of str
        Message (with component and source line) and level (``"error"`` or ``"warning"``).
    time_instants : casadi.SX
        Column of the instants of ``time_events`` as expressions of the parameters ``p``
        (empty: the numbers in ``time_events`` hold), so that a run with other parameter
        values schedules them where they are for that run.
    n_conditions : int
        The last ``n_conditions`` discrete entries are frozen relation values (conditions);
        the start event sets them to their literal values before it runs, so that a when
        clause whose condition already holds at the start does not fire (Modelica: a when
        clause acts on a rising edge; use ``initial()`` to act at the start).
    """

    d_names: list[str]
    d_start: np.ndarray
    d_offset: int
    flags: ca.SX
    flag_names: list[str]
    zero: ca.SX
    zero_names: list[str]
    zero_condition: list[int]
    samples: list[tuple[float, float, int]]
    time_events: list[tuple[float, str]]
    update_d: ca.SX
    update_x: ca.SX
    terminate: ca.SX = field(default_factory=lambda: _empty())
    terminate_messages: list[str] = field(default_factory=list)
    asserts: ca.SX = field(default_factory=lambda: _empty())
    assert_messages: list[str] = field(default_factory=list)
    assert_levels: list[str] = field(default_factory=list)
    n_conditions: int = 0
    time_instants: ca.SX = field(default_factory=lambda: _empty())

    @property
    def n_d(self) -> int:
        """Number of discrete entries."""
        return len(self.d_names)

    def expressions(self) -> list[ca.SX]:
        """The symbolic parts, in the order :meth:`with_expressions` takes them back."""
        return [self.flags, self.zero, self.update_d, self.update_x, self.terminate,
                self.asserts, self.time_instants]

    def with_expressions(self, exprs: list[ca.SX]) -> EventData:
        """The same data over other expressions (after pickling)."""
        new = object.__new__(EventData)
        new.__dict__.update(self.__dict__)
        (new.flags, new.zero, new.update_d, new.update_x, new.terminate,
         new.asserts, new.time_instants) = exprs
        return new


@dataclass(eq=False, repr=False)
class StateSetData:
    """Dynamic state selection: the alternative index-1 problems of one model.

    The problem holding this is alternative 0; ``variants`` are the others, with the same
    names (outputs, parameters, discrete entries), other states and algebraic variables.
    Each alternative ``k`` ends its zero crossings and its discrete entries with
    ``len(targets[k])`` switching functions ``|det J_k| - threshold |det J_j|`` (``j`` =
    ``targets[k][i]``) and their conditions; when one becomes true the hybrid driver
    continues with the best-conditioned alternative
    (:mod:`acausal.solvers.simulation.state_sets`).

    Attributes
    ----------
    variants : list of DAEProblem
        Alternatives 1, 2, ... (alternative 0 is the problem itself).
    states : list of list of str
        The states of every alternative, 0 first.
    targets : list of list of int
        Per alternative, the alternative each switching function compares with.
    threshold : float
        The switching factor (hysteresis: switching back needs the same factor).
    """

    variants: list[DAEProblem]
    states: list[list[str]]
    targets: list[list[int]]
    threshold: float


@dataclass(eq=False, repr=False)
class StructureConditions:
    """The parameter values the compiler's structural decisions rest on.

    The linear reduction treats parameter coefficients by their values (Dymola's evaluation
    of parameters): which equations combine into a constraint, and so the number of states,
    depends on them. Condition ``k`` holds for a parameter vector ``p`` when the output
    ``lhs[k]`` of ``function(p)`` is nonzero (``kinds[k] == "nonzero"``: a pivot) or equals
    ``rhs[k]`` to a relative 1e-9 (``"equal"``: terms that cancelled). A run with values
    that break one is a model of another structure; :meth:`DAEProblem.check_structure`
    rejects it.

    Attributes
    ----------
    function : casadi.Function
        ``p -> (lhs, rhs)``, two columns with one entry per condition.
    kinds : list of str
    descriptions : list of str
        What each condition is about (the variable and the equations, as the user wrote
        them).
    parameters : list of list of str
        The parameters each condition depends on.
    values : dict of str to float
        The values the structure was decided with, of every parameter named above.
    """

    function: ca.Function
    kinds: list[str]
    descriptions: list[str]
    parameters: list[list[str]]
    values: dict[str, float]


def _empty() -> ca.SX:
    return ca.SX(0, 1)


def _as_column(value: Any, what: str) -> ca.SX:
    """Coerce an SX/DM/number/sequence to an SX column (``vec`` of a matrix)."""
    if isinstance(value, ca.MX):
        raise TypeError(f"DAEProblem.{what} must be casadi SX, not MX")
    if isinstance(value, (list, tuple)):
        value = ca.vertcat(*[ca.SX(v) for v in value]) if value else _empty()
    sx = ca.SX(value)
    if sx.numel() == 0:
        return _empty()
    return ca.vec(sx)


def _split(column: ca.SX) -> list[ca.SX]:
    """The entries of an SX column as scalars (one call, not one indexing per entry)."""
    return ca.vertsplit(column) if column.numel() else []


class ScalarOutputs(dict):
    """``DAEProblem.outputs`` as the code generator builds it: str keys, and values that
    are the scalar entries of the column ``column``, in order (its ``vertsplit``, and the
    parameter symbols it ends with). :class:`DAEProblem` then takes the column as it is,
    instead of concatenating the values again to check them (three conversions of every
    output between Python and CasADi, a second at 10^5 outputs). ``column`` None (or not of one
    entry per key): checked like any other mapping."""

    column: ca.SX | None = None


def _scalar_outputs(given: dict[Any, Any]) -> tuple[dict[str, ca.SX], ca.SX]:
    """``DAEProblem.outputs`` with str keys and scalar SX values, checked, and the column
    of their values (what the packed function evaluates).

    The common case, every value a scalar SX already (as the code generator gives them), is
    checked with two concatenations of all values (a column of ``n`` entries and a row of
    ``n`` entries hold ``n`` scalars and nothing else) and split back into new objects (as
    the conversion one by one copies: changing a given SX in place later does not change
    the problem); anything else is converted and checked one by one, and a non-scalar is
    reported by its key."""
    values = list(given.values())
    n = len(values)
    if values and all(type(v) is ca.SX for v in values):
        try:
            column, row = ca.vertcat(*values), ca.horzcat(*values)
        except RuntimeError:  # sizes that do not concatenate: reported below, by key
            column = row = None
        keys = [str(k) for k in given]
        if (column is not None and column.shape == (n, 1) and row.shape == (1, n)
                and len(set(keys)) == n):
            return dict(zip(keys, ca.vertsplit(column))), column
    outputs: dict[str, ca.SX] = {}
    for key, expr in given.items():
        sx = ca.SX(expr)
        if sx.shape != (1, 1):
            raise ValueError(f"DAEProblem.outputs[{key!r}] must be scalar, got {sx.shape}")
        outputs[str(key)] = sx
    return outputs, (ca.vertcat(*outputs.values()) if outputs else _empty())


def _as_array(value: Any, n: int, what: str) -> np.ndarray:
    arr = np.asarray(value if value is not None else [], dtype=float).ravel()
    if arr.size != n:
        raise ValueError(f"DAEProblem.{what} has {arr.size} entries, expected {n}")
    return arr


@dataclass(eq=False, repr=False)
class DAEProblem:
    """Semi-explicit index-1 DAE ``dx/dt = ode(t,x,z,p)``, ``0 = alg(t,x,z,p)``, with named outputs.

    Parameters
    ----------
    t : casadi.SX
        Scalar time symbol.
    x, z, p : casadi.SX
        Columns of state, algebraic and parameter symbols (each may be empty, 0x1).
    ode : casadi.SX
        Right-hand sides of the states, same length as `x`.
    alg : casadi.SX
        Algebraic residuals, same length as `z`; ``d alg / d z`` must be regular (index 1).
    x_names, z_names, p_names : list of str
        Dotted model names of the symbols, in the same order.
    p_values : numpy.ndarray
        Default parameter values.
    x_start, z_start : numpy.ndarray
        Start values: initial conditions of states unless something else determines them,
        and guesses for the algebraic variables.
    outputs : dict of str to casadi.SX
        Every model variable name (states, algebraics, ``"der(name)"``, aliases, explicitly
        solved variables) mapped to a scalar expression of ``(t, x, z, p)``. Names of states,
        algebraics, their derivatives and parameters that are missing are added.
    fixed : dict of str to float
        Hard initial conditions ``output(name) = value`` (``fixed=True`` start values).
    initial_equations : casadi.SX
        Extra residuals that must vanish at the start time; may use the symbols `xdot`.
    xdot : casadi.SX
        Symbols for ``der(x)`` used by `initial_equations`; replaced by `ode` before solving.
        Empty, or the same length as `x`.
    guesses : dict of str to float
        Start values of non-fixed variables; hints for the initialization only.
    inputs : list of str
        Names in `p_names` that are top-level inputs (default inputs of ``linearize``).
    residual_names : list of str
        Names of the `alg` residuals (equation names) for error messages.
    block_of_z : dict of str to str
        Tearing variable -> description of its torn block, for error messages.
    initial_equation_names : list of str
        Names of the `initial_equations` for error messages.
    name : str
        Name of the model, used in messages.
    p_min, p_max : numpy.ndarray, optional
        Bounds of the parameters (``min=``/``max=`` of their declarations; -inf/inf or NaN
        for none). Values outside them are rejected by :meth:`parameter_vector`.
    x_nominal : numpy.ndarray, optional
        Nominal magnitudes of the states (``nominal=`` of their declarations; 1 where NaN
        or not given; the sign is ignored, 0 is rejected). The integrators use
        ``atol * x_nominal[i]`` as the absolute tolerance of state ``i``. No default is
        derived from the start values: a start value is often 0 or an arbitrary guess,
        and a small one would tighten the tolerance without reason.
    events : EventData, optional
        The discrete part of a hybrid model (zero crossings, time events, the event
        iteration's update); None for a purely continuous model.
    state_sets : StateSetData, optional
        Dynamic state selection: the alternative problems of the model (this one is
        alternative 0) and how their switching functions compare them.
    structure : StructureConditions, optional
        The parameter values the structure was decided with and the conditions on them
        (None: the structure depends on no parameter value); see :meth:`check_structure`.
    units : dict of str to str
        Declared unit of each output or parameter name that has one (``"der(x)"`` carries
        the unit of ``x`` over ``s``); names without a unit are absent.
    bounds : dict of str to (float, float)
        ``min``/``max`` of the variables that declare one (``-inf``/``inf`` for the side not
        given), checked on the start values and the solution.

    Notes
    -----
    The object is compared by identity (``eq=False``): CasADi expressions have no boolean
    equality, and the solver caches are keyed by the object.
    """

    t: ca.SX
    x: ca.SX
    z: ca.SX
    p: ca.SX
    ode: ca.SX
    alg: ca.SX
    x_names: list[str]
    z_names: list[str]
    p_names: list[str]
    p_values: np.ndarray
    x_start: np.ndarray
    z_start: np.ndarray
    outputs: dict[str, ca.SX]
    fixed: dict[str, float] = field(default_factory=dict)
    initial_equations: ca.SX = field(default_factory=_empty)
    xdot: ca.SX = field(default_factory=_empty)
    guesses: dict[str, float] = field(default_factory=dict)
    inputs: list[str] = field(default_factory=list)
    residual_names: list[str] = field(default_factory=list)
    block_of_z: dict[str, str] = field(default_factory=dict)
    initial_equation_names: list[str] = field(default_factory=list)
    name: str = "model"
    p_min: np.ndarray | None = None
    p_max: np.ndarray | None = None
    x_nominal: np.ndarray | None = None
    events: EventData | None = None
    state_sets: StateSetData | None = None
    structure: StructureConditions | None = None
    units: dict[str, str] = field(default_factory=dict)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)

    # ------------------------------------------------------------------ construction
    def __post_init__(self) -> None:
        self.t = ca.SX(self.t)
        if self.t.shape != (1, 1) or not self.t.is_symbolic():
            raise ValueError("DAEProblem.t must be a scalar SX symbol")
        for what in ("x", "z", "p", "ode", "alg", "initial_equations", "xdot"):
            setattr(self, what, _as_column(getattr(self, what), what))
        for what in ("x", "z", "p", "xdot"):
            sym = getattr(self, what)
            if sym.numel() and not sym.is_valid_input():
                raise ValueError(f"DAEProblem.{what} must contain distinct SX symbols only")
        nx, nz, n_p = self.x.numel(), self.z.numel(), self.p.numel()
        if self.ode.numel() != nx:
            raise ValueError(f"DAEProblem.ode has {self.ode.numel()} entries, x has {nx}")
        if self.alg.numel() != nz:
            raise ValueError(f"DAEProblem.alg has {self.alg.numel()} entries, z has {nz}")
        if self.xdot.numel() not in (0, nx):
            raise ValueError(f"DAEProblem.xdot has {self.xdot.numel()} entries, x has {nx}")
        self.x_names, self.z_names, self.p_names = (
            list(self.x_names), list(self.z_names), list(self.p_names))
        for what, names, n in (("x_names", self.x_names, nx), ("z_names", self.z_names, nz),
                               ("p_names", self.p_names, n_p)):
            if len(names) != n:
                raise ValueError(f"DAEProblem.{what} has {len(names)} names, expected {n}")
        all_names = self.x_names + self.z_names + self.p_names
        if len(set(all_names)) != len(all_names):
            dup = sorted({n for n in all_names if all_names.count(n) > 1})
            raise ValueError(f"DAEProblem: names used twice among x, z, p: {dup}")
        self.p_values = _as_array(self.p_values, n_p, "p_values")
        for what, default in (("p_min", -np.inf), ("p_max", np.inf)):
            given = getattr(self, what)
            bound = (np.full(n_p, default) if given is None
                     else _as_array(given, n_p, what).copy())
            bound[np.isnan(bound)] = default
            setattr(self, what, bound)
        self.x_start = _as_array(self.x_start, nx, "x_start")
        nominal = (np.ones(nx) if self.x_nominal is None
                   else _as_array(self.x_nominal, nx, "x_nominal").copy())
        nominal[np.isnan(nominal)] = 1.0
        nominal = np.abs(nominal)
        if not np.all((nominal > 0) & np.isfinite(nominal)):
            bad = [n for n, v in zip(self.x_names, nominal) if not 0 < v < np.inf]
            raise ValueError(f"DAEProblem.x_nominal must be positive and finite: {bad}")
        self.x_nominal = nominal
        self.z_start = _as_array(self.z_start, nz, "z_start")

        given = self.outputs
        column = given.column if type(given) is ScalarOutputs else None
        if (column is not None and type(column) is ca.SX and column.shape == (len(given), 1)
                and set(map(type, given)) <= {str}):
            outputs = dict(given)
        else:
            outputs, column = _scalar_outputs(dict(given))
        extra: list[ca.SX] = []   # the defaults, in the order they are added
        # (a column is split only when one of its names is missing: the code generator
        # names them all, and splitting costs a conversion per entry)
        if any(n not in outputs or f"der({n})" not in outputs for n in self.x_names):
            for n, xi, di in zip(self.x_names, _split(self.x), _split(self.ode)):
                for key, expr in ((n, xi), (f"der({n})", di)):
                    if key not in outputs:
                        outputs[key] = expr
                        extra.append(expr)
        for names, syms in ((self.z_names, self.z), (self.p_names, self.p)):
            if all(n in outputs for n in names):
                continue
            for n, sym in zip(names, _split(syms)):
                if n not in outputs:
                    outputs[n] = sym
                    extra.append(sym)
        self.outputs = outputs

        self.fixed = {str(k): float(v) for k, v in dict(self.fixed).items()}
        self.guesses = {str(k): float(v) for k, v in dict(self.guesses).items()}
        self.inputs = list(self.inputs)
        unknown_inputs = [n for n in self.inputs if n not in self.p_names]
        if unknown_inputs:
            raise ValueError(f"DAEProblem.inputs not among p_names: {unknown_inputs}")
        n_ie = self.initial_equations.numel()
        self.residual_names = list(self.residual_names) or [f"alg[{i}]" for i in range(nz)]
        if len(self.residual_names) != nz:
            raise ValueError(f"DAEProblem.residual_names has {len(self.residual_names)} names, "
                             f"alg has {nz} residuals")
        self.initial_equation_names = (list(self.initial_equation_names)
                                       or [f"initial equation {i}" for i in range(n_ie)])
        if len(self.initial_equation_names) != n_ie:
            raise ValueError("DAEProblem.initial_equation_names does not match "
                             "initial_equations")
        self.block_of_z = dict(self.block_of_z)
        units = self.units
        if (type(units) is dict and set(map(type, units)) <= {str}
                and set(map(type, units.values())) <= {str} and all(units.values())):
            self.units = dict(units)  # (as the code generator gives them: no conversion)
        else:
            self.units = {str(k): str(v) for k, v in dict(units).items() if v}
        self.bounds = {str(k): (float(lo), float(hi)) for k, (lo, hi) in dict(self.bounds).items()}
        self._finish(ca.vertcat(column, *extra) if extra else column)

    def _finish(self, out_column: ca.SX | None = None) -> None:
        """The packed function (and the derived members) from the checked fields;
        ``out_column`` is ``vertcat`` of the outputs' values when the caller has it."""
        # The packed function checks that every expression depends on t, x, z, p (and xdot)
        # only, and is what pickling ships.
        if out_column is None:
            out_column = ca.vertcat(*self.outputs.values()) if self.outputs else _empty()
        try:
            self._packed = ca.Function(
                "acausal_problem", [self.t, self.x, self.z, self.p, self.xdot],
                [self.ode, self.alg, self.initial_equations, out_column],
                ["t", "x", "z", "p", "xdot"], ["ode", "alg", "initial_equations", "outputs"])
        except RuntimeError as err:
            raise ValueError(
                "DAEProblem expressions depend on symbols other than t, x, z, p (and xdot in "
                f"initial_equations): {err}") from None
        if self.xdot.numel():  # the outputs' expressions (``sx_out`` would be placeholders)
            for what, expr in (("ode", self.ode), ("alg", self.alg), ("outputs", out_column)):
                if ca.depends_on(ca.SX(expr), self.xdot):
                    raise ValueError(f"DAEProblem.{what} must not depend on xdot")
        if self.events is not None:
            self._check_events()
        # Sizes as plain ints: SX.numel() goes through SWIG and is slow in hot paths.
        self._sizes = (self.x.numel(), self.z.numel(), self.p.numel())
        self._cache: dict[Any, Any] = {}
        self._lock = threading.RLock()
        self._uid: str | None = None
        self._p_index = {n: k for k, n in enumerate(self.p_names)}

    def _check_events(self) -> None:
        ev = self.events
        ev.flags = ca.SX(ev.flags)
        if ev.flags.numel() and not ev.flags.is_valid_input():
            raise ValueError("EventData.flags must be a column of symbols")
        ev.d_start = np.asarray(ev.d_start, dtype=float).ravel()
        n_p = self.p.numel()
        if len(ev.d_start) != ev.n_d or not 0 <= ev.d_offset <= n_p - ev.n_d:
            raise ValueError(f"EventData: {ev.n_d} discrete entries at offset {ev.d_offset} "
                             f"do not fit the {n_p} parameters (or d_start has another length)")
        checks = (("zero", ev.zero, len(ev.zero_names)), ("update_d", ev.update_d, ev.n_d),
                  ("update_x", ev.update_x, self.x.numel()),
                  ("terminate", ev.terminate, len(ev.terminate_messages)),
                  ("asserts", ev.asserts, len(ev.assert_messages)),
                  ("flags", ev.flags, len(ev.flag_names)))
        if ca.SX(ev.time_instants).numel():
            checks += (("time_instants", ev.time_instants, len(ev.time_events)),)
        for what, expr, n in checks:
            if ca.SX(expr).numel() != n:
                raise ValueError(f"EventData.{what} has {ca.SX(expr).numel()} entries, its "
                                 f"names {n}")
        if len(ev.zero_condition) != len(ev.zero_names) or len(ev.assert_levels) != len(
                ev.assert_messages):
            raise ValueError("EventData.zero_condition / assert_levels do not match their names")
        try:
            self._events_packed = ca.Function(
                "acausal_events", [self.t, self.x, self.z, self.p, ev.flags],
                [ca.SX(e) for e in ev.expressions()[1:]],
                ["t", "x", "z", "p", "flags"],
                ["zero", "update_d", "update_x", "terminate", "asserts", "time_instants"])
        except RuntimeError as err:
            raise ValueError("EventData expressions depend on symbols other than t, x, z, p "
                             f"and flags: {err}") from None

    # ------------------------------------------------------------------ sizes and names
    @property
    def n_x(self) -> int:
        """Number of states."""
        return self._sizes[0]

    @property
    def n_z(self) -> int:
        """Number of algebraic variables."""
        return self._sizes[1]

    @property
    def n_p(self) -> int:
        """Number of parameters."""
        return self._sizes[2]

    def symbol_of(self, name: str) -> tuple[str, int] | None:
        """``("x"|"z"|"p", index)`` if output `name` is a plain state, algebraic or parameter
        symbol, else None (built once: one hash lookup per name)."""
        index = self._cache.get("symbol_index")
        if index is None:
            lookup: dict[int, tuple[str, int]] = {}
            for kind, sym in (("x", self.x), ("z", self.z), ("p", self.p)):
                for i in range(sym.numel()):
                    lookup[sym[i].element_hash()] = (kind, i)
            index = {n: (lookup.get(e.element_hash()) if e.is_symbolic() else None)
                     for n, e in self.outputs.items()}
            self._cache["symbol_index"] = index
        return index.get(name)

    @property
    def uid(self) -> str:
        """Content hash of the problem, stable across processes (used to cache per worker)."""
        if self._uid is None:
            h = hashlib.sha256(self._packed.serialize().encode())
            if self.events is not None:
                h.update(self._events_packed.serialize().encode())
                h.update(repr((self.events.d_names, self.events.d_start.tobytes(),
                               self.events.samples, self.events.time_events)).encode())
            for arr in (self.p_values, self.x_start, self.z_start, self.x_nominal):
                h.update(arr.tobytes())
            h.update(repr((self.x_names, self.z_names, self.p_names, list(self.outputs),
                           sorted(self.fixed.items()), sorted(self.guesses.items()),
                           self.inputs, self.name)).encode())
            self._uid = h.hexdigest()[:32]
        return self._uid

    def parameter_vector(self, params: Mapping[str, float] | np.ndarray | None = None
                         ) -> np.ndarray:
        """Return the parameter vector with `params` overriding the defaults.

        Parameters
        ----------
        params : dict of str to float, array or None
            Overrides by parameter name, or a full vector of length ``n_p``. A value may be
            a string with a unit (``"2 bar"``), converted to the parameter's declared unit
            (:func:`acausal.units.convert_value`).

        Returns
        -------
        numpy.ndarray
            A fresh copy; the problem's defaults are never modified.

        Raises
        ------
        ParameterError
            An unknown name (with the closest names), a value that is not a real number, or
            a vector of the wrong length.
        """
        values = self.p_values.copy()
        if params is None:
            return values
        if not isinstance(params, Mapping):
            arr = np.asarray(params, dtype=float).ravel()
            if arr.size != values.size:
                raise ParameterError(f"parameter vector of {self.name} has {values.size} "
                                     f"entries, got {arr.size}", value=params)
            outside = np.flatnonzero(~((self.p_min <= arr) & (arr <= self.p_max)))
            if outside.size:
                k = int(outside[0])
                raise self._outside_bounds(k, self.p_names[k], arr[k], float(arr[k]))
            return arr.copy()
        for key, value in params.items():
            k = self._p_index.get(key)
            if k is None:
                close = close_names(str(key), self.p_names)
                hint = f"; {did_you_mean(close)}" if close else ""
                raise ParameterError(f"{self.name} has no parameter {key!r}{hint}",
                                     path=str(key), value=value)
            quantity = False
            try:
                quantity = isinstance(value, str) and value.strip()[:1] in "+-.0123456789"
                values[k] = (convert_value(value, self.units.get(key, ""), f"parameter {key}")
                             if quantity else float(value))
            except ValueError as exc:
                if quantity:
                    raise ParameterError(str(exc), path=str(key), value=value) from None
                raise ParameterError(f"parameter {key!r} of {self.name} must be a real number,"
                                     f" got {value!r}", path=str(key), value=value) from None
            except TypeError:
                raise ParameterError(f"parameter {key!r} of {self.name} must be a real number,"
                                     f" got {value!r}", path=str(key), value=value) from None
            if not self.p_min[k] <= values[k] <= self.p_max[k]:
                raise self._outside_bounds(k, key, values[k], value)
        return values

    def _outside_bounds(self, k: int, key: str, v: float, value: Any) -> ParameterError:
        return ParameterError(
            f"parameter {key!r} of {self.name} = {v:g} is outside its bounds "
            f"[{self.p_min[k]:g}, {self.p_max[k]:g}]", path=str(key), value=value)

    def check_structure(self, p: np.ndarray, caller: str = "simulate") -> None:
        """Raise :class:`ParameterError` if the parameter vector ``p`` breaks a structural
        decision the compiler took on the parameter values (see :class:`StructureConditions`):
        the compiled states and blocks would then not be those of the model with these values,
        and running it would silently solve another model. Values that keep every decision
        pass. ``caller`` names the entry point in the message."""
        st = self.structure
        if st is None or not st.kinds:
            return
        lhs, rhs = (np.asarray(v, dtype=float).ravel() for v in st.function(p))
        broken = []
        for k, kind in enumerate(st.kinds):
            a, b = lhs[k], rhs[k]
            if kind == "nonzero":
                ok = a != 0.0 and np.isfinite(a)
            else:
                ok = abs(a - b) <= 1e-9 * max(abs(a), abs(b)) and np.isfinite(a - b)
            if not ok:
                broken.append(k)
        if not broken:
            return
        index = self._p_index
        names = [n for k in broken for n in st.parameters[k]]
        names = [n for i, n in enumerate(names) if n not in names[:i]]
        changed = [n for n in names if p[index[n]] != st.values[n]] or names
        new = ", ".join(f"{n} = {p[index[n]]:g}" for n in changed)
        old = ", ".join(f"{n} = {st.values[n]:g}" for n in changed)
        override = ", ".join(f"{n!r}: {float(p[index[n]])!r}" for n in changed)
        raise ParameterError(
            f"{caller}() with {new} changes the structure of {self.name}: the compiler "
            f"decided on {old} (it evaluates such parameters, as Dymola does), and with the "
            f"new value {st.descriptions[broken[0]]}, so the compiled model does not hold "
            "for it. Recompile with the new value as an override: "
            f"acausal.compile(model, {{{override}}}).",
            path=changed[0], value=float(p[index[changed[0]]]))

    def parameter_dict(self, p: np.ndarray | None = None) -> dict[str, float]:
        """Name -> value of a parameter vector (the defaults when `p` is None)."""
        vec = self.p_values if p is None else np.asarray(p, dtype=float)
        return {n: float(v) for n, v in zip(self.p_names, vec)}

    # ------------------------------------------------------------------ pickling, repr
    def __getstate__(self) -> dict[str, Any]:
        state = {k: getattr(self, k) for k in (
            "x_names", "z_names", "p_names", "p_values", "x_start", "z_start", "fixed",
            "guesses", "inputs", "residual_names", "block_of_z", "initial_equation_names",
            "name", "p_min", "p_max", "x_nominal", "state_sets", "structure", "units",
            "bounds")}
        state["_packed_text"] = self._packed.serialize()
        state["_output_names"] = list(self.outputs)
        state["_uid"] = self._uid
        state["events"] = None
        if self.events is not None:
            meta = {k: v for k, v in self.events.__dict__.items()
                    if not isinstance(v, ca.SX)}
            state["_events"] = (meta, self._events_packed.serialize())
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        packed = ca.Function.deserialize(state.pop("_packed_text"))
        names = state.pop("_output_names")
        uid = state.pop("_uid")
        events = state.pop("_events", None)
        self.__dict__.update(state)
        self.t, self.x, self.z, self.p, self.xdot = packed.sx_in()
        self.ode, self.alg, self.initial_equations, out = packed.call(
            [self.t, self.x, self.z, self.p, self.xdot])
        self.outputs = dict(zip(names, _split(out)))
        if events is not None:
            meta, text = events
            f = ca.Function.deserialize(text)
            flags = f.sx_in()[4]
            exprs = f.call([self.t, self.x, self.z, self.p, flags])
            ev = object.__new__(EventData)
            ev.__dict__.update(meta)
            self.events = ev.with_expressions([flags, *exprs])
        self._finish(out)
        self._uid = uid

    def __repr__(self) -> str:
        if not hasattr(self, "_sizes"):  # construction failed half-way
            return f"<DAEProblem {getattr(self, 'name', '?')!r} (invalid)>"
        return (f"DAEProblem({self.name!r}, states={self.n_x}, algebraics={self.n_z}, "
                f"parameters={self.n_p}, outputs={len(self.outputs)}, fixed={len(self.fixed)}, "
                f"initial_equations={self.initial_equations.numel()})")
