"""Consistent initialization: find ``x0, z0`` that satisfy every initial condition.

The unknowns are all states and algebraic variables. The *hard* conditions are

* the algebraic equations ``alg = 0``;
* the initial equations (``der(x)`` replaced by the ODE right-hand side);
* one equation ``output(name) = value`` per ``fixed`` start value;
* with ``steady_state=True``: ``der(x) = 0`` for every state, replacing fixed start values of
  states.

If they do not determine every unknown, start values of states are added as *assumed*
conditions, chosen structurally: a maximum matching of the hard conditions to the unknowns
is extended by augmenting paths from the conditions ``x_i = start_i`` in state order, so
exactly the states that nothing else determines are assumed fixed (earlier states first when
there is a choice). They are reported in :attr:`InitializationInfo.assumed_fixed`. Unknowns
that stay unmatched make the problem under-determined; hard conditions that stay unmatched
make it over-determined and it is solved in the least-squares sense, accepted when the
residual vanishes (consistent redundancy) and otherwise reported as a conflict that names
the equations of the over-determined part (Dulmage-Mendelsohn) whose residual stays large.

The square case is solved with CasADi's Newton rootfinder from the guesses, falling back to
``scipy.optimize.least_squares`` (trust-region reflective, exact CasADi Jacobian) when Newton
fails. Least squares uses scipy on every machine, also where IPOPT is available, so that the
results do not depend on the installation. The structural analysis and the CasADi functions
are built once per problem and kind of initialization; parameters, start values and fixed
values are inputs of those functions.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from scipy.optimize import least_squares

from acausal.compiler.structure.matching import augment, dulmage_mendelsohn, maximum_matching
from acausal.errors import (
    AssumedStartWarning,
    EvaluationError,
    InitializationError,
    UnknownNameError,
)
from acausal.solvers.counters import BUILD_COUNTS

if TYPE_CHECKING:
    from collections.abc import Mapping

    from acausal.problem import DAEProblem

__all__ = ["initialize", "InitializationInfo", "nonfinite_outputs", "assumed_start_message"]


@dataclass
class InitializationInfo:
    """What the initialization did.

    Attributes
    ----------
    method : str
        ``"explicit"`` (start values only), ``"newton"`` or ``"least_squares"``.
    assumed_fixed : list of str
        States whose start value was used as an initial condition although it was not fixed.
    n_unknowns, n_equations : int
        Unknowns (states and algebraics) and hard conditions.
    redundant : list of str
        Conditions beyond the square system that turned out to be consistent.
    residual : float
        Largest absolute residual of the conditions at the solution.
    steady_state : bool
        Whether ``der(x) = 0`` replaced the state conditions.
    conditions : list of str
        Names of all conditions used (hard ones, then the assumed start values).
    """

    method: str
    assumed_fixed: list[str] = field(default_factory=list)
    n_unknowns: int = 0
    n_equations: int = 0
    redundant: list[str] = field(default_factory=list)
    residual: float = 0.0
    steady_state: bool = False
    conditions: list[str] = field(default_factory=list)


# ---------------------------------------------------------------------- structural part
def _is_state_symbol(problem: DAEProblem, name: str) -> int | None:
    where = problem.symbol_of(name)
    return where[1] if where is not None and where[0] == "x" else None


def _unknown_index(problem: DAEProblem, name: str) -> int | None:
    """Index into ``[x; z]`` of an output that is a plain state or algebraic symbol."""
    where = problem.symbol_of(name)
    if where is None or where[0] == "p":
        return None
    return where[1] if where[0] == "x" else problem.n_x + where[1]


class _InitSystem:
    """Structure and CasADi functions of one kind of initialization of one problem."""

    def __init__(self, problem: DAEProblem, steady_state: bool) -> None:
        BUILD_COUNTS["initialization"] += 1
        P = problem
        self.problem = P
        self.steady_state = steady_state
        nx, nz = P.n_x, P.n_z
        self.n = nx + nz
        w = ca.vertcat(P.x, P.z)
        self.unknown_names = P.x_names + P.z_names

        for name in P.fixed:
            if name not in P.outputs:
                raise UnknownNameError(
                    f"fixed start value for unknown variable {name!r} in {P.name}",
                    path=P.name, name=name, candidates=list(P.outputs), ignore_case=True)
        self.fixed_items = [(n, v) for n, v in P.fixed.items()
                            if not (steady_state and _is_state_symbol(P, n) is not None)]
        nf = len(self.fixed_items)
        self.vfix = ca.SX.sym("fixed_value", nf)
        self.start = ca.SX.sym("start", nx)

        parts: list[ca.SX] = [P.alg]
        names = list(P.residual_names)
        self.fixed_rows: dict[int, str] = {}
        ie = P.initial_equations
        if ie.numel() and P.xdot.numel():
            ie = ca.substitute(ie, P.xdot, P.ode)
        parts.append(ie)
        names += P.initial_equation_names
        if self.fixed_items:  # one vectorized SX operation, not one per fixed value
            parts.append(ca.vertcat(*[P.outputs[n] for n, _ in self.fixed_items]) - self.vfix)
        for name, value in self.fixed_items:
            self.fixed_rows[len(names)] = name
            names.append(f"{name} = {value:g} (fixed start value)")
        if steady_state:
            parts.append(P.ode)
            names += [f"der({n}) = 0 (steady state)" for n in P.x_names]
        H = ca.vertcat(*parts) if parts else ca.SX(0, 1)
        H = ca.vec(H) if H.numel() else ca.SX(0, 1)
        self.hard_names = names
        m = H.numel()
        self.m = m

        # --- matching: hard conditions first, then start values of states in order
        rowptr, cols = ca.jacobian_sparsity(H, w).get_crs() if m and self.n else ([0] * (m + 1),
                                                                                  [])
        adj = [list(cols[rowptr[r]:rowptr[r + 1]]) for r in range(m)]
        adj += [[i] for i in range(nx)]  # soft condition x_i = start_i
        # the compiler's matching: maximum on the hard conditions, then the soft ones in order
        hard_eq, hard_var = maximum_matching(adj, self.n, eqs=range(m))
        match_eq = list(hard_eq[:m]) + [-1] * nx
        match_var = list(hard_var)
        for i in range(nx):
            augment(adj, m + i, match_eq, match_var)
        self.assumed = [i for i in range(nx) if match_eq[m + i] >= 0]
        # The compiler's Dulmage-Mendelsohn split, rooted at the unmatched hard conditions
        # and the unmatched unknowns. The soft conditions are left out of the selection:
        # every state is matched after the augmentation above, so they add no unknown to
        # the under-determined part, and an unassumed start value is no over-determination.
        # Alternating paths still pass through the soft conditions that are matched.
        dm = dulmage_mendelsohn(adj, self.n, match_eq, match_var, eqs=range(m))
        free_vars = dm.unmatched_vars
        over_eqs = dm.unmatched_eqs
        self.undetermined = dm.underdetermined_vars
        self.free_vars = free_vars
        self.over_eqs = over_eqs
        self.over_block = [e for e in dm.overdetermined_eqs if e < m]

        # --- functions
        soft = (P.x[self.assumed] - self.start[self.assumed]) if self.assumed else ca.SX(0, 1)
        square_rows = [e for e in range(m) if match_eq[e] >= 0]
        all_res = ca.vertcat(H, soft)
        sq_res = ca.vertcat(H[square_rows] if square_rows else ca.SX(0, 1), soft)
        args = [w, P.t, P.p, self.vfix, self.start]
        arg_names = ["w", "t", "p", "fixed", "start"]
        self.all_names = names + [f"{P.x_names[i]} = start value (assumed fixed)"
                                  for i in self.assumed]
        self.res_all = ca.Function("acausal_init_residual", args, [all_res], arg_names,
                                   ["res"])
        self.jac_all = ca.Function("acausal_init_jacobian", args,
                                   [ca.jacobian(all_res, w)], arg_names, ["jac"])
        self.square = len(square_rows) + len(self.assumed) == self.n and not free_vars
        self.newton = None
        if self.square and self.n:
            g = ca.Function("acausal_init_square", args, [sq_res], arg_names, ["res"])
            self.newton = ca.rootfinder(
                "acausal_init_newton", "newton", g,
                {"abstol": 1e-12, "max_iter": 100, "error_on_fail": False,
                 "show_eval_warnings": False})
        # Fast path: nothing but start values and fixed values of states.
        self.fixed_state = {n: _is_state_symbol(P, n) for n, _ in self.fixed_items}
        self.explicit = (nz == 0 and P.initial_equations.numel() == 0 and not steady_state
                         and all(i is not None for i in self.fixed_state.values()))

    # ------------------------------------------------------------------ numeric part
    def solve(self, p: np.ndarray, t0: float, tol: float
              ) -> tuple[np.ndarray, np.ndarray, InitializationInfo]:
        P = self.problem
        nx = P.n_x
        info = InitializationInfo(
            method="explicit", assumed_fixed=[P.x_names[i] for i in self.assumed],
            n_unknowns=self.n, n_equations=self.m, steady_state=self.steady_state,
            conditions=list(self.all_names))
        vfix = np.array([v for _, v in self.fixed_items], dtype=float)
        start = P.x_start.copy()
        if self.explicit:
            x0 = start.copy()
            for name, value in self.fixed_items:
                x0[self.fixed_state[name]] = value
            return x0, np.zeros(0), info

        if self.undetermined:
            names = [self.unknown_names[v] for v in self.undetermined]
            raise InitializationError(
                f"initialization of {P.name} is under-determined: {self.n} unknowns, "
                f"{self.m} conditions plus {len(self.assumed)} start values of states; "
                f"{len(self.free_vars)} unknown(s) not determined by any condition, among: "
                f"{', '.join(names)} (best guess). Fix start values or add initial equations.",
                variables=names)

        w0 = np.concatenate([P.x_start, P.z_start])
        for name, value in P.guesses.items():
            idx = _unknown_index(P, name)
            if idx is not None:
                w0[idx] = value
        for name, value in self.fixed_items:
            idx = _unknown_index(P, name)
            if idx is not None:
                w0[idx] = value
        args = (t0, p, vfix, start)

        r0 = np.asarray(self.res_all(w0, *args)).ravel()
        if not np.all(np.isfinite(r0)) or not np.all(np.isfinite(p)):
            bad_eq = [self.all_names[i] for i in np.flatnonzero(~np.isfinite(r0))]
            bad = nonfinite_outputs(P, t0, w0[:nx], w0[nx:], p)
            raise EvaluationError(
                f"initialization of {P.name}: NaN or infinite values at the start point "
                f"(t = {t0:g}) in {', '.join(bad) or 'the parameters'}; conditions "
                f"affected: {', '.join(bad_eq) or '-'}. Check start values and parameters.",
                time=t0, variables=bad, equations=bad_eq)

        def accept(w: np.ndarray) -> tuple[bool, np.ndarray]:
            r = np.asarray(self.res_all(w, *args)).ravel()
            scale = max(1.0, float(np.max(np.abs(w)))) if w.size else 1.0
            ok = bool(np.all(np.isfinite(w)) and np.all(np.isfinite(r))
                      and (r.size == 0 or np.max(np.abs(r)) <= tol * scale))
            return ok, r

        w = w0
        if self.n == 0:
            ok, r = accept(w)
        else:
            ok, r = False, r0
            if self.newton is not None:
                w_n = np.asarray(self.newton(w0, *args)).ravel()
                ok, r_n = accept(w_n)
                if ok:
                    w, r = w_n, r_n
                    info.method = "newton"
            if not ok:
                w, r = self._least_squares(w0, args)
                ok, r = accept(w)
                info.method = "least_squares"
        info.residual = float(np.max(np.abs(r))) if r.size else 0.0
        info.redundant = [self.hard_names[e] for e in self.over_eqs]
        if not ok:
            self._fail(w, r, tol)
        return w[:nx].copy(), w[nx:].copy(), info

    def _least_squares(self, w0: np.ndarray, args: tuple[Any, ...]
                       ) -> tuple[np.ndarray, np.ndarray]:
        sparse = self.n > 200

        def fun(w: np.ndarray) -> np.ndarray:
            return np.asarray(self.res_all(w, *args)).ravel()

        def jac(w: np.ndarray) -> Any:
            J = self.jac_all(w, *args)
            return J.sparse() if sparse else np.asarray(J.full())

        if self.res_all.size1_out(0) == 0:
            return w0, np.zeros(0)
        try:
            sol = least_squares(fun, w0, jac=jac, method="trf", xtol=1e-15, ftol=1e-15,
                                gtol=1e-15, max_nfev=200 + 20 * self.n)
        except ValueError:  # non-finite residuals along the way
            return w0, fun(w0)
        return sol.x, sol.fun

    def _fail(self, w: np.ndarray, r: np.ndarray, tol: float) -> None:
        P = self.problem
        scale = max(1.0, float(np.max(np.abs(w)))) if w.size else 1.0
        big = [i for i in np.argsort(-np.abs(np.nan_to_num(r, nan=np.inf)))
               if not abs(r[i]) <= tol * scale]
        if self.over_eqs:
            block = set(self.over_block)
            in_conflict = [i for i in big if i in block] or sorted(block)
            eqs = [self.all_names[i] for i in in_conflict]
            variables = [self.fixed_rows[i] for i in in_conflict if i in self.fixed_rows]
            raise InitializationError(
                f"initialization of {P.name} is over-determined and inconsistent: "
                f"{self.n} unknowns, {self.m} conditions; these conditions cannot hold "
                f"together: {'; '.join(eqs)} (largest residual {np.max(np.abs(r)):.3g})",
                variables=variables, equations=eqs)
        eqs = [self.all_names[i] for i in big[:10]]
        raise InitializationError(
            f"initialization of {P.name} did not converge (Newton and least squares) from "
            f"the start values; largest residuals in: {'; '.join(eqs)}. Better start values "
            "(guesses) of the variables in these equations usually help.",
            variables=[self.fixed_rows[i] for i in big[:10] if i in self.fixed_rows],
            equations=eqs)


def nonfinite_outputs(problem: DAEProblem, t: float, x: np.ndarray, z: np.ndarray,
                      p: np.ndarray) -> list[str]:
    """Names of the outputs that are NaN or infinite at one point (for error messages)."""
    P = problem
    if not P.outputs:
        return []
    f = ca.Function("acausal_outputs_check", [P.t, P.x, P.z, P.p],
                    [ca.vertcat(*P.outputs.values())])
    with np.errstate(all="ignore"):
        vals = np.asarray(f(t, x, z, p)).ravel()
    names = list(P.outputs)
    return [names[i] for i in np.flatnonzero(~np.isfinite(vals))]


def initialize(problem: DAEProblem, params: Mapping[str, float] | np.ndarray | None = None,
               t0: float = 0.0, steady_state: bool = False, *, full_output: bool = False,
               tol: float = 1e-8, warn_assumed: bool = True) -> Any:
    """Find consistent initial values of the states and algebraic variables.

    Parameters
    ----------
    problem : DAEProblem
    params : dict or array, optional
        Parameter overrides by name, or a full parameter vector.
    t0 : float
        Start time at which the conditions must hold.
    steady_state : bool
        Replace the state conditions by ``der(x) = 0`` (fixed start values of states are
        dropped; fixed values of other variables stay).
    full_output : bool
        Also return an :class:`InitializationInfo` (assumed-fixed states, method, residual).
    tol : float
        Accepted residual, relative to ``max(1, max|w|)``.
    warn_assumed : bool
        Warn (:class:`~acausal.errors.AssumedStartWarning`, once per call) when start values
        that are not fixed were used as initial conditions, naming those states and values.
        Python shows a repeated identical warning once (a sweep of one model: once); the
        ``warnings`` filters silence it (``warnings.filterwarnings("ignore",
        category=AssumedStartWarning)``), as do ``fixed=True`` or initial equations.

    Returns
    -------
    x0, z0 : numpy.ndarray
        Consistent initial states and algebraic variables.
    info : InitializationInfo
        Only with ``full_output=True``.

    Raises
    ------
    InitializationError
        Under-determined (names the undetermined variables), inconsistent (names the
        conflicting conditions and fixed values) or not converged.
    EvaluationError
        NaN or infinity at the start point; names the outputs that are not finite.
    ParameterError
        Unknown parameter names.

    Examples
    --------
    >>> x0, z0, info = initialize(problem, {"R": 2.0}, full_output=True)  # doctest: +SKIP
    >>> info.assumed_fixed                                              # doctest: +SKIP
    ['C1.v']
    """
    p = problem.parameter_vector(params)
    key = ("initialization", bool(steady_state), tuple(problem.fixed))
    with problem._lock:
        system = problem._cache.get(key)
        if system is None:
            system = _InitSystem(problem, bool(steady_state))
            problem._cache[key] = system
    x0, z0, info = system.solve(p, float(t0), tol)
    if warn_assumed and info.assumed_fixed:
        warnings.warn(AssumedStartWarning(assumed_start_message(problem, info.assumed_fixed)),
                      stacklevel=2)
    return (x0, z0, info) if full_output else (x0, z0)


def assumed_start_message(problem: DAEProblem, names: list[str], limit: int = 10) -> str:
    """The text of :class:`~acausal.errors.AssumedStartWarning`: which states' start values
    (with the values) initialization took as initial conditions, and how to say so."""
    start = dict(zip(problem.x_names, problem.x_start))
    shown = ", ".join(f"{n} = {start[n]:g}" if n in start else n for n in names[:limit])
    more = f", ... ({len(names) - limit} more)" if len(names) > limit else ""
    return (f"initialization of {problem.name}: the start values of {len(names)} state(s) "
            f"are not fixed and no initial equation determines them, so they were assumed "
            f"fixed: {shown}{more}. Declare them with fixed=True (or write initial equations) "
            f"to say so; warnings.filterwarnings('ignore', category=AssumedStartWarning) "
            f"silences this.")
