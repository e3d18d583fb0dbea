"""Linearization of a :class:`~acausal.solvers.DAEProblem` into a ``control.StateSpace``.

At an operating point ``(t, x, z, p)`` with ``alg = 0``, the algebraic variables are
eliminated by the implicit function theorem, ``dz/dx = -alg_z^-1 alg_x`` and
``dz/du = -alg_z^-1 alg_u``, so that

    A = f_x + f_z dz/dx,   B = f_u + f_z dz/du,
    C = h_x + h_z dz/dx,   D = h_u + h_z dz/du,

with ``f`` the ODE right-hand side, ``h`` the requested outputs and ``u`` the input
parameters. The partial derivatives are exact (CasADi AD); the Jacobian function is built
once per choice of inputs and outputs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.compiler.backend.events import condition_values
from acausal.errors import SolverError, UnknownNameError, optional_import
from acausal.solvers.counters import BUILD_COUNTS
from acausal.solvers.initialization import initialize
from acausal.solvers.problem_functions import get_functions
from acausal.solvers.result import Result
from acausal.solvers.simulation.state_sets import state_set_at

if TYPE_CHECKING:
    import control

    from acausal.problem import DAEProblem

__all__ = ["linearize", "signal_name"]


def signal_name(name: str) -> str:
    """python-control's name for a model variable: ``.`` (reserved there) becomes ``_``."""
    return name.replace(".", "_")


def _signal_names(names: Sequence[str], what: str) -> list[str]:
    mangled = [signal_name(n) for n in names]
    if len(set(mangled)) != len(mangled):
        dup = sorted({n for n, m in zip(names, mangled) if mangled.count(m) > 1})
        raise ValueError(f"{what} names {dup} coincide once '.' is replaced by '_' "
                         "(python-control does not allow '.' in signal names)")
    return mangled


def _operating_point(problem: DAEProblem, at: Any, params: Mapping[str, float] | None,
                     t: float | None) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    P = problem
    if isinstance(at, Result):
        if at.problem is not P:
            raise ValueError("the Result passed as `at` belongs to another problem")
        if not len(at.time):
            raise ValueError("the Result passed as `at` has no time points")
        last = at.p if at._p_rows is None else at._p_rows[-1]  # hybrid: the final row's
        p = last.copy()                                          # discrete entries
        if params is not None:
            p = P.parameter_vector({**P.parameter_dict(last), **params})
        t_op = float(at.time[-1]) if t is None else float(t)
        x = at.x[-1]
        z = at.z[-1] if P.n_z else np.zeros(0)
        if params is not None or t is not None:
            z = _solve_z(P, t_op, x, z, p)
        return t_op, x, z, p
    p = _with_discrete_start(P, params)
    if at is None:
        t_op = 0.0 if t is None else float(t)
        x, z = initialize(P, p, t_op)
        return t_op, x, z, p
    if not isinstance(at, Mapping):
        raise TypeError(f"`at` must be a Result, a dict of names to values or None, not "
                        f"{type(at).__name__}")
    x, z = P.x_start.copy(), P.z_start.copy()
    xi = {n: i for i, n in enumerate(P.x_names)}
    zi = {n: j for j, n in enumerate(P.z_names)}
    t_op = 0.0 if t is None else float(t)
    overrides: dict[str, float] = {}
    for name, value in at.items():
        if name in xi:
            x[xi[name]] = float(value)
        elif name in zi:
            z[zi[name]] = float(value)  # a guess; z is solved below
        elif name in P._p_index:
            overrides[name] = float(value)
        elif name == "time":
            t_op = float(value)
        else:
            raise UnknownNameError(
                f"operating point names {name!r}, which is not a state, algebraic variable "
                f"or parameter of {P.name}", path=P.name, name=name,
                candidates=P.x_names + P.z_names + P.p_names, ignore_case=True)
    if overrides:
        p = p.copy()
        for name, value in overrides.items():
            p[P._p_index[name]] = value
    z = _solve_z(P, t_op, x, z, p)
    return t_op, x, z, p


def _with_discrete_start(P: DAEProblem, params: Mapping[str, float] | None) -> np.ndarray:
    """The parameter vector with the discrete entries of a hybrid problem at their start
    values and its frozen relations at their values for these parameters and inputs (those
    named in `params` keep the given value)."""
    p = P.parameter_vector(params)
    ev = P.events
    if ev is not None:
        given = set(params or ())
        for i, name in enumerate(P.p_names[ev.d_offset:ev.d_offset + ev.n_d]):
            if name not in given:
                p[ev.d_offset + i] = ev.d_start[i]
        # the relations on the parameters and inputs as they are at this point (a relation
        # on an input given in `params` takes the branch of that value)
        n = ev.n_conditions
        cond = condition_values(P, p)
        first = ev.d_offset + ev.n_d - n
        for k, name in enumerate(P.p_names[first:first + n]):
            if name not in given and np.isfinite(cond[k]):
                p[first + k] = cond[k]
    return p


def _solve_z(P: DAEProblem, t: float, x: np.ndarray, guess: np.ndarray,
             p: np.ndarray) -> np.ndarray:
    if P.n_z == 0:
        return np.zeros(0)
    fns = get_functions(P)
    with np.errstate(all="ignore"):
        z = np.asarray(fns.z_solver(guess, t, x, p)).ravel()
        res = np.asarray(fns.alg_of_z(z, t, x, p)).ravel()
    if not (np.all(np.isfinite(z)) and np.max(np.abs(res)) <= 1e-8 * (1 + np.max(np.abs(z)))):
        raise SolverError(f"linearize: the algebraic equations of {P.name} have no solution "
                          "near the given operating point", time=t, solver="rootfinder")
    return z


def _jacobian_function(P: DAEProblem, inputs: tuple[str, ...],
                       outputs: tuple[str, ...]) -> ca.Function:
    key = ("linearization", inputs, outputs)
    with P._lock:
        f = P._cache.get(key)
        if f is None:
            BUILD_COUNTS["linearization"] += 1
            u = ca.vertcat(*[P.p[P._p_index[n]] for n in inputs]) if inputs else ca.SX(0, 1)
            h = ca.vertcat(*[P.outputs[n] for n in outputs]) if outputs else ca.SX(0, 1)
            # Sparse blocks: densifying SX Jacobians of large models costs seconds.
            blocks = [ca.jacobian(expr, var) for expr in (P.ode, P.alg, h)
                      for var in (P.x, P.z, u)]
            f = ca.Function("acausal_linearization", [P.t, P.x, P.z, P.p], blocks)
            P._cache[key] = f
    return f


def _to_scipy(m: ca.DM) -> Any:
    """A CasADi DM as a scipy CSC matrix (no dense detour for large sparse blocks)."""
    from scipy import sparse

    if m.nnz() == 0:
        return sparse.csc_matrix(m.shape)
    return sparse.csc_matrix(m.sparse())


def _eliminate(gz: Any, rhs: np.ndarray, P: DAEProblem, t: float) -> np.ndarray:
    """``-gz^-1 rhs``; SolverError if d(alg)/dz is singular (the DAE is not index 1)."""
    from scipy.sparse.linalg import splu

    try:
        if gz.shape[0] <= 200:
            dense = gz.toarray()
            cond = np.linalg.cond(dense)
            if not np.isfinite(cond) or cond > 1e14:
                raise np.linalg.LinAlgError
            return -np.linalg.solve(dense, rhs)
        sol = -splu(gz.tocsc()).solve(rhs)
        if not np.all(np.isfinite(sol)):
            raise np.linalg.LinAlgError
        return sol
    except (np.linalg.LinAlgError, RuntimeError):
        raise SolverError(f"linearize: d(alg)/dz of {P.name} is singular at the operating "
                          "point (the DAE is not index 1 there)", time=t,
                          solver="linearize") from None


def linearize(problem: DAEProblem, at: Result | Mapping[str, float] | None = None,
              inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None,
              params: Mapping[str, float] | None = None, *, t: float | None = None,
              name: str | None = None) -> control.StateSpace:
    """Linearize `problem` at an operating point into a named ``control.StateSpace``.

    Parameters
    ----------
    problem : DAEProblem
    at : Result, dict or None
        Operating point. A :class:`Result`: its final point (time, states, algebraics and
        parameters). A dict: values of states (the others keep their start values), of
        parameters, optionally ``"time"``, and guesses of algebraic variables, which are
        then solved from ``alg = 0``. None: the initialization point at ``t`` (default 0).
    inputs : list of str, optional
        Parameters that act as inputs (default: ``problem.inputs``). May be empty: a model
        without inputs gives its autonomous system (``B`` and ``D`` with no columns). With
        one state or one output such a system is analysable (poles, responses), but
        python-control 0.10.2 cannot copy or transform it (its issue #1176).
    outputs : list of str, optional
        Model variables to output (default: the states).
    params : dict, optional
        Parameter overrides (applied on top of a Result's parameters).
    t : float, optional
        Time of the operating point (matters for time-varying models).
    name : str, optional
        System name (default: the problem's name).

    Notes
    -----
    A hybrid problem (``problem.events``) is linearized in its continuous part, between
    events: the discrete entries (discrete variables and frozen relations) are constants
    at their current values, those of the final row of a Result given as `at`, otherwise
    their start values (``problem.events.d_start``) unless `params` or `at` name them.
    Zero crossings and time events play no part; a point on a switching surface gives
    the linearization of the mode the discrete entries select.

    Returns
    -------
    control.StateSpace
        States named like the model's states; inputs and outputs named like the model
        variables with ``.`` replaced by ``_`` (python-control reserves ``.``), see
        :func:`signal_name`.

    Raises
    ------
    UnknownNameError
        Unknown input, output or operating-point names (with close matches).
    SolverError
        The algebraic equations are singular or have no solution at the operating point.

    Examples
    --------
    >>> sys = linearize(problem, at=res, inputs=["u"], outputs=["y"])  # doctest: +SKIP
    >>> sys.A                                                           # doctest: +SKIP
    """
    control = optional_import("control", "control", "linearize()")

    P = problem
    inputs = tuple(P.inputs if inputs is None else inputs)
    outputs = tuple(P.x_names if outputs is None else outputs)
    for n in inputs:
        if n not in P._p_index:
            raise UnknownNameError(f"input {n!r} is not a parameter of {P.name}",
                                   path=P.name, name=n, candidates=P.p_names, ignore_case=True)
    for n in outputs:
        if n not in P.outputs:
            raise UnknownNameError(f"output {n!r} is not a variable of {P.name}",
                                   path=P.name, name=n, candidates=list(P.outputs),
                                   ignore_case=True)
    t_op, x, z, p = _operating_point(P, at, params, t)
    P, x, z = state_set_at(P, at, t_op, x, z, p)  # dynamic state selection: the active set
    f = _jacobian_function(P, inputs, outputs)
    with np.errstate(all="ignore"):
        fx, fz, fu, gx, gz, gu, hx, hz, hu = (
            _to_scipy(m) for m in f(t_op, x, z, p))
    A, B, C, D = (m.toarray() for m in (fx, fu, hx, hu))
    if P.n_z:
        dz = _eliminate(gz, np.hstack([gx.toarray(), gu.toarray()]), P, t_op)
        dzdx, dzdu = dz[:, :P.n_x], dz[:, P.n_x:]
        A, B = A + fz @ dzdx, B + fz @ dzdu
        C, D = C + hz @ dzdx, D + hz @ dzdu
    for label, m in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(m)):
            raise SolverError(f"linearize: the {label} matrix of {P.name} is not finite at the"
                              " operating point", time=t_op, solver="linearize")
    # CasADi gives (0, 0) for empty Jacobians; python-control needs the exact shapes.
    # No inputs is allowed: the result is the autonomous system (B, D without columns).
    n_x, n_u, n_y = P.n_x, len(inputs), len(outputs)
    A, B = A.reshape(n_x, n_x), B.reshape(n_x, n_u)
    C, D = C.reshape(n_y, n_x), D.reshape(n_y, n_u)
    labels = dict(states=list(P.x_names), outputs=_signal_names(outputs, "output"),
                  name=signal_name(name or P.name))
    try:
        return control.ss(A, B, C, D, inputs=_signal_names(inputs, "input"), **labels)
    except control.ControlDimension:
        if n_u:
            raise
        return _autonomous_ss(A, B, C, D, labels)


def _autonomous_ss(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                   labels: dict[str, Any]) -> control.StateSpace:
    """``control.ss`` of a system without inputs whose B or D has exactly one row.

    python-control 0.10.2 reads a (1, 0) matrix as (0, 0) and then rejects its shape
    (python-control issue #1176), so one state or one output without inputs cannot be
    built directly. Build it with one placeholder input, then drop that input through
    the public ``set_inputs`` and the public B and D attributes.
    """
    control = optional_import("control", "control", "linearize()")

    n_x, n_y = B.shape[0], D.shape[0]
    sys = control.ss(A, np.zeros((n_x, 1)), C, np.zeros((n_y, 1)), inputs=["placeholder"],
                     **labels)
    sys.set_inputs([])
    sys.B, sys.D = B, D
    return sys
