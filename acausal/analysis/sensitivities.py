"""Forward sensitivities of a model's trajectories: ``d(output)/d(parameter)`` over time.

:func:`sensitivities` integrates the model once with CasADi's IDAS or CVODES and asks the
integrator for its forward sensitivities: a CasADi ``integrator`` is a differentiable
Function, so the Jacobian of its outputs with respect to the parameters and the initial
state is computed by SUNDIALS's staggered forward-sensitivity method on the same steps,
not by finite differences. The ODE form that CVODES integrates eliminates the torn blocks
with a rootfinder, whose derivatives CasADi takes by the implicit-function theorem, so torn
blocks are exact too.

What is differentiated (the "directions" ``theta``):

* parameters by name: they enter the right-hand side, and through the initialization the
  initial state (an initial equation ``x = x0`` with a parameter ``x0``);
* start values of variables whose start value is an initial condition (``fixed=True`` or
  a state's start value that the initialization assumed fixed), written ``"x.start"``.

The initial point's dependence on them is the implicit-function theorem applied to the
initialization's conditions (algebraic equations, initial equations, fixed start values,
assumed start values; :mod:`acausal.solvers.initialization`): ``dw0/dtheta = -G_w^+
G_theta`` with ``w = [x; z]``. Outputs that are not states (algebraic variables, aliases,
derivatives, the other expressions of ``problem.outputs``) follow by the chain rule at each
output time, with ``dz/dtheta = -alg_z^-1 (alg_x dx/dtheta + alg_p dp/dtheta)``.

Hybrid models (events) are not supported yet: their sensitivities jump at the events (the
saltation matrices of the event iteration), which the integrator alone does not provide.
"""

from __future__ import annotations

import time as _time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.errors import (
    AssumedStartWarning,
    OptionError,
    ParameterError,
    UnknownNameError,
    close_names,
    did_you_mean,
)
from acausal.solvers.initialization import assumed_start_message, initialize
from acausal.solvers.mapped import PointMap
from acausal.solvers.problem_functions import freeze, get_functions
from acausal.solvers.result import ResultBase
from acausal.solvers.simulation.casadi_runner import casadi_options
from acausal.solvers.simulation.grid import Grid

if TYPE_CHECKING:
    from acausal.problem import DAEProblem
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["sensitivities", "SensitivityResult", "as_problem", "sensitivity_name",
           "integrate_sensitivities", "consistent_start", "SENSITIVITY_SOLVERS"]

#: The integrators whose forward sensitivities are used.
SENSITIVITY_SOLVERS = ("idas", "cvodes")

#: Output intervals per integrator call of CVODES on a model with torn blocks: the
#: rootfinder starts from the z of the call's start, refreshed between calls (as in
#: :mod:`~acausal.solvers.simulation.casadi_runner`).
CVODES_TORN_CHUNK = 16


def as_problem(model: Any) -> DAEProblem:
    """The :class:`~acausal.problem.DAEProblem` of a compiled model (or the problem itself)."""
    problem = getattr(model, "problem", model)
    if not hasattr(problem, "p_names") or not hasattr(problem, "ode"):
        raise OptionError(f"expected a compiled model or a DAEProblem, got {type(model).__name__}")
    return problem


def final_states(P: DAEProblem, start: ResultBase, who: str) -> np.ndarray:
    """The states of `P` at the last point of the result `start` (a start point taken from
    a simulation); `who` names the caller in the errors (a result with no points, or
    without one of the states: a result of another model)."""
    if not len(start.time):
        raise OptionError(f"{who} of {P.name}: the start result has no points")
    missing = [n for n in P.x_names if n not in start]
    if missing:
        raise OptionError(f"{who} of {P.name}: the start result has no state "
                          f"{missing[0]!r} (a result of another model?)")
    return np.array([start[n][-1] for n in P.x_names], float)


def sensitivity_name(output: str, direction: str) -> str:
    """``"d(output)/d(direction)"``: the name of one sensitivity trajectory."""
    return f"d({output})/d({direction})"


def _unit_ratio(num: str, den: str) -> str:
    if not den:
        return num
    den_text = den if den.replace("_", "").isalnum() else f"({den})"
    return f"{num or '1'}/{den_text}"


class SensitivityResult(ResultBase):
    """Nominal outputs and their sensitivities at the output times.

    Reads like a :class:`~acausal.solvers.Result`: ``r["mass.s"]`` is the nominal
    trajectory, ``r["d(mass.s)/d(k)"]`` its sensitivity to ``k``; :meth:`to_pandas` and
    :meth:`plot` (default: every sensitivity) come from
    :class:`~acausal.solvers.result.ResultBase`.

    Attributes
    ----------
    time : numpy.ndarray
        Output times (the first is the start time).
    outputs : list of str
        The differentiated outputs.
    directions : list of str
        What they are differentiated by: parameter names, then ``"name.start"`` of the
        initial values.
    jacobian : numpy.ndarray
        ``(len(time), len(outputs), len(directions))``: ``jacobian[j, i, k]`` is
        ``d outputs[i] / d directions[k]`` at ``time[j]``.
    values : numpy.ndarray
        ``(len(time), len(outputs))``: the nominal outputs.
    p : numpy.ndarray
        The parameter vector of the run.
    stats : dict
        ``solver``, ``rtol``, ``atol``, ``wall_time``, ``integrator_calls``.
    """

    def __init__(self, problem: DAEProblem, time: np.ndarray, outputs: list[str],
                 directions: list[str], values: np.ndarray, jacobian: np.ndarray,
                 p: np.ndarray, stats: dict[str, Any]) -> None:
        self._problem = problem
        self.time = np.asarray(time, float)
        self.outputs = list(outputs)
        self.directions = list(directions)
        self.values = values
        self.jacobian = jacobian
        self.p = p
        self.stats = stats
        self.status = "success"
        self.events = []
        self._index = {o: i for i, o in enumerate(self.outputs)}
        self._sens = {sensitivity_name(o, d): (i, k) for i, o in enumerate(self.outputs)
                      for k, d in enumerate(self.directions)}

    @property
    def names(self) -> list[str]:
        """The outputs, then every ``d(output)/d(direction)``."""
        return self.outputs + list(self._sens)

    @property
    def states(self) -> list[str]:
        """What :meth:`plot` draws by default: the sensitivity trajectories."""
        return list(self._sens)

    @property
    def params(self) -> dict[str, float]:
        return self._problem.parameter_dict(self.p)

    @property
    def units(self) -> dict[str, str]:
        units = self._problem.units
        out = {o: units[o] for o in self.outputs if o in units}
        for name, (i, k) in self._sens.items():
            d = self.directions[k]
            den = units.get(d[:-len(".start")] if d.endswith(".start") else d, "")
            ratio = _unit_ratio(units.get(self.outputs[i], ""), den)
            if ratio:
                out[name] = ratio
        return out

    @property
    def model_name(self) -> str:
        return self._problem.name

    def _evaluate(self, name: str) -> np.ndarray:
        if name in self._index:
            return self.values[:, self._index[name]]
        where = self._sens.get(name)
        if where is None:
            raise UnknownNameError(
                f"the sensitivity result of {self.model_name} has no {name!r}",
                path=self.model_name, name=name, candidates=self.names, ignore_case=True)
        return self.jacobian[:, where[0], where[1]]

    def sensitivity(self, output: str, direction: str) -> np.ndarray:
        """``d(output)/d(direction)`` over time (a copy)."""
        return self[sensitivity_name(output, direction)]

    def matrix(self, output: str) -> np.ndarray:
        """``(len(time), len(directions))``: the sensitivities of one output."""
        if output not in self._index:
            self._evaluate(output)  # raises with close names
        return self.jacobian[:, self._index[output], :].copy()

    def __repr__(self) -> str:
        return (f"<SensitivityResult of {self.model_name}: {len(self.outputs)} outputs x "
                f"{len(self.directions)} directions, {len(self.time)} points>")


# ---------------------------------------------------------------------- checks of names
def _check_hybrid(problem: DAEProblem, what: str) -> None:
    if problem.events is not None or problem.state_sets is not None:
        raise OptionError(
            f"{what} of {problem.name}: hybrid models (events, when clauses, dynamic state "
            "selection) are not supported yet; the sensitivities jump at events and the "
            "integrator alone does not give those jumps")


def check_parameters(problem: DAEProblem, names: Iterable[str]) -> list[int]:
    """Indices of the parameters `names` in ``problem.p``; ParameterError with close names
    for an unknown one."""
    index = {n: k for k, n in enumerate(problem.p_names)}
    out = []
    for name in names:
        if name not in index:
            close = close_names(str(name), problem.p_names)
            hint = f"; {did_you_mean(close)}" if close else ""
            raise ParameterError(f"{problem.name} has no parameter {name!r}{hint}",
                                 path=str(name))
        out.append(index[name])
    if len(set(out)) != len(out):
        raise OptionError(f"a parameter is named twice in {list(names)}")
    return out


def check_outputs(problem: DAEProblem, names: Iterable[str], what: str = "output") -> list[str]:
    """`names` as a list, UnknownNameError with close names for one that is not a model
    variable of `problem`."""
    names = [names] if isinstance(names, str) else list(names)
    for name in names:
        if name not in problem.outputs:
            raise UnknownNameError(f"{problem.name} has no variable {name!r} ({what})",
                                   path=problem.name, name=str(name),
                                   candidates=list(problem.outputs), ignore_case=True)
    return names


def _initial_conditions(problem: DAEProblem, names: Sequence[str], assumed: list[str]
                        ) -> list[tuple[str, str, int]]:
    """For each name of `initial`: ``(name, "fixed"|"start", index)`` of the condition its
    start value sets (a fixed start value, or a state's start value the initialization
    assumed fixed)."""
    fixed = list(problem.fixed)
    out = []
    for name in names:
        if name in problem.fixed:
            out.append((name, "fixed", fixed.index(name)))
        elif name in assumed:
            out.append((name, "start", problem.x_names.index(name)))
        elif name in problem.outputs:
            raise OptionError(
                f"sensitivities of {problem.name}: the start value of {name!r} is no initial "
                "condition (it is neither fixed=True nor a state's start value the "
                "initialization used; an initial equation or the other conditions "
                "determine it), so there is no sensitivity to it; fixed start values: "
                f"{', '.join(fixed) or '-'}")
        else:
            candidates = fixed + assumed
            raise UnknownNameError(
                f"{problem.name} has no variable {name!r} (initial)", path=problem.name,
                name=str(name), candidates=candidates or list(problem.outputs),
                ignore_case=True)
    return out


# ---------------------------------------------------------------------- initial point
def _initial_sensitivity(problem: DAEProblem, t0: float, x0: np.ndarray, z0: np.ndarray,
                         p: np.ndarray, p_index: list[int],
                         conditions: list[tuple[str, str, int]], assumed: list[str]
                         ) -> tuple[np.ndarray, np.ndarray]:
    """``dx0/dtheta, dz0/dtheta`` by the implicit-function theorem on the initialization's
    conditions ``G(w, p, fixed values, start values) = 0``."""
    P = problem
    nx, nz = P.n_x, P.n_z
    nth = len(p_index) + len(conditions)
    fixed_names = list(P.fixed)
    cache = P._cache.setdefault("analysis_jacobians", {})
    key = ("initial", tuple(fixed_names), tuple(assumed))
    f = cache.get(key)
    if f is None:
        vfix = ca.SX.sym("fixed_value", len(fixed_names))
        start = ca.SX.sym("start", nx)
        parts = [P.alg]
        ie = P.initial_equations
        if ie.numel() and P.xdot.numel():
            ie = ca.substitute(ie, P.xdot, P.ode)
        parts.append(ie)
        if fixed_names:
            parts.append(ca.vertcat(*[P.outputs[n] for n in fixed_names]) - vfix)
        rows = [P.x_names.index(n) for n in assumed]
        if rows:
            parts.append(P.x[rows] - start[rows])
        G = ca.vertcat(*parts)
        w = ca.vertcat(P.x, P.z)
        f = ca.Function("acausal_init_sens", [w, P.t, P.p, vfix, start],
                        [ca.jacobian(G, w), ca.jacobian(G, P.p), ca.jacobian(G, vfix),
                         ca.jacobian(G, start)])
        cache[key] = f
    if f.size1_out(0) == 0 or nx + nz == 0:
        return np.zeros((nx, nth)), np.zeros((nz, nth))
    vf = np.array([P.fixed[n] for n in fixed_names], float)
    Gw, Gp, Gf, Gs = (np.asarray(m.full()) for m in f(np.concatenate([x0, z0]), t0, p, vf,
                                                        P.x_start))
    Gth = np.zeros((Gw.shape[0], nth))
    Gth[:, :len(p_index)] = Gp[:, p_index]
    for j, (_, kind, k) in enumerate(conditions):
        Gth[:, len(p_index) + j] = (Gf if kind == "fixed" else Gs)[:, k]
    dw = -np.linalg.lstsq(Gw, Gth, rcond=None)[0]
    return dw[:nx], dw[nx:]


# ---------------------------------------------------------------------- the integration
def _chunk_function(fns: ProblemFunctions, solver: str, tout: np.ndarray, key: Any,
                    opts: dict[str, Any], nth: int) -> ca.Function:
    """``(theta, x_start, z_start, S_x, S_z, p_ext, S_p) -> (X, Z, dX/dtheta)`` of one
    integrator call over the normalized times `tout` (cached on the problem).

    The start state is ``x_start + S_x theta`` and the parameters ``p + S_p theta``; the
    Jacobian at ``theta = 0`` is what the integrator's forward sensitivities give, seeded
    with the columns of ``S_x`` and ``S_p``."""
    P = fns.problem
    cache = P._cache.setdefault("analysis_sensitivity", {})
    ckey = (solver, fns.codegen, key, freeze(opts), nth)
    F = cache.get(ckey)
    if F is not None:
        return F
    nx, nz, n_p = fns.nx, fns.nz, fns.np
    integ = fns.integrator(solver, tout, key, opts)
    n_ext = integ.size1_in(2)
    th = ca.MX.sym("theta", nth)
    xs, zs = ca.MX.sym("x_start", nx), ca.MX.sym("z_start", nz)
    Sx, Sz = ca.MX.sym("S_x", nx, nth), ca.MX.sym("S_z", nz, nth)
    pe, Sp = ca.MX.sym("p_ext", n_ext), ca.MX.sym("S_p", n_p, nth)
    scale = pe[n_p + 2:n_p + 2 + nx]
    p_in = ca.vertcat(pe[:n_p] + ca.mtimes(Sp, th), pe[n_p:])
    args = {"x0": (xs + ca.mtimes(Sx, th)) / scale, "p": p_in}
    if solver == "idas" and nz:
        args["z0"] = zs + ca.mtimes(Sz, th)
    res = integ(**args)
    X = res["xf"] * ca.repmat(scale, 1, len(tout))
    Z = res["zf"] if solver == "idas" and nz else ca.MX(nz, len(tout))
    J = ca.jacobian(ca.vec(X), th)
    F = ca.Function("acausal_sensitivity_chunk", [th, xs, zs, Sx, Sz, pe, Sp], [X, Z, J])
    if len(cache) > 32:
        cache.clear()
    cache[ckey] = F
    return F


def trajectory_sensitivities(problem: DAEProblem, time: np.ndarray, p: np.ndarray,
                             p_index: list[int], initial: Sequence[str] = (), *,
                             solver: str = "idas", rtol: float = 1e-8, atol: float = 1e-10,
                             max_step: float | None = None,
                             solver_options: Mapping[str, Any] | None = None,
                             warn_assumed: bool = True
                             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """The states and algebraic variables at `time` (the first entry the start time) and
    their sensitivities: ``X (N, nx)``, ``Z (N, nz)``, ``SX (N, nx, nth)``, ``SZ (N, nz,
    nth)`` and the number of integrator calls; the directions are the parameters
    ``p_index``, then the start values `initial` (see the module docstring)."""
    P = problem
    t0 = float(time[0])
    x0, z0, info = initialize(P, p, t0, full_output=True, warn_assumed=False)
    if warn_assumed and info.assumed_fixed:
        warnings.warn(AssumedStartWarning(assumed_start_message(P, info.assumed_fixed)),
                      stacklevel=3)
    conditions = _initial_conditions(P, initial, info.assumed_fixed)
    nth = len(p_index) + len(conditions)
    Sx0, Sz0 = _initial_sensitivity(P, t0, x0, z0, p, p_index, conditions,
                                    info.assumed_fixed)
    Sp = np.zeros((P.n_p, nth))
    for j, k in enumerate(p_index):
        Sp[k, j] = 1.0
    return integrate_sensitivities(P, time, p, x0, z0, Sx0, Sz0, Sp, solver=solver,
                                   rtol=rtol, atol=atol, max_step=max_step,
                                   solver_options=solver_options)


def integrate_sensitivities(problem: DAEProblem, time: np.ndarray, p: np.ndarray,
                            x0: np.ndarray, z0: np.ndarray, Sx0: np.ndarray, Sz0: np.ndarray,
                            Sp: np.ndarray, *, solver: str = "idas", rtol: float = 1e-8,
                            atol: float = 1e-10, max_step: float | None = None,
                            solver_options: Mapping[str, Any] | None = None
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Integrate from the consistent point ``(x0, z0)`` at ``time[0]`` with the seeds
    ``dx0/dtheta = Sx0``, ``dz0/dtheta = Sz0``, ``dp/dtheta = Sp``: the states and algebraic
    variables at `time` and their sensitivities, as :func:`trajectory_sensitivities` returns
    them. The directions ``theta`` are whatever the seeds say: parameters, start states of a
    shooting segment (``Sx0`` an identity block), or both."""
    P = problem
    fns = get_functions(P)
    nth = Sp.shape[1]
    N = len(time)
    X, Z = np.empty((N, P.n_x)), np.empty((N, P.n_z))
    SX, SZ = np.zeros((N, P.n_x, nth)), np.zeros((N, P.n_z, nth))
    X[0], Z[0], SX[0] = x0, z0, Sx0
    calls = 0
    if P.n_x and N > 1:
        dt = float(np.min(np.diff(time)))
        opts = casadi_options(solver, rtol, atol, max_step, None, solver_options, dt)
        if solver == "cvodes" and P.n_z:
            chunk = CVODES_TORN_CHUNK
        else:
            chunk = N - 1
        i, xs, zs, Sx, Sz = 0, x0, z0, Sx0, Sz0
        while i < N - 1:
            k = min(chunk, N - 1 - i)
            tout = (time[i + 1:i + k + 1] - time[i]) / dt
            key = ("sensitivity", tout.tobytes())
            F = _chunk_function(fns, solver, tout, key, opts, nth)
            pe = np.concatenate([p, [time[i], dt], P.x_nominal,
                                 zs if (solver == "cvodes" and P.n_z) else []])
            try:
                Xc, Zc, Jc = F(np.zeros(nth), xs, zs, Sx, Sz, pe, Sp)
            except RuntimeError as err:
                from acausal.errors import SolverError

                raise SolverError(
                    f"sensitivities of {P.name}: {solver} failed between t = {time[i]:g} "
                    f"and {time[i + k]:g}: {str(err).splitlines()[-1]}", time=float(time[i]),
                    solver=solver, solver_message=str(err)) from None
            calls += 1
            X[i + 1:i + k + 1] = np.asarray(Xc.full()).T
            SX[i + 1:i + k + 1] = np.asarray(Jc.full()).reshape(k, P.n_x, nth)
            if solver == "idas" and P.n_z:
                Z[i + 1:i + k + 1] = np.asarray(Zc.full()).T
            i += k
            xs, Sx = X[i], SX[i]
            if P.n_z:
                zs = _z_at(fns, float(time[i]), xs, p, Z[i] if solver == "idas" else zs)
                Sz = _dz(fns, float(time[i]), xs, zs, p, Sx, Sp)
    if P.n_z and N > 1:
        if solver == "idas" and P.n_x:
            Z[1:] = fns.polish_z(time[1:], X[1:], p, Z[1:])
        else:
            Z[:] = fns.z_trajectory(time, X, p, z0)
        for j in range(1, N):
            SZ[j] = _dz(fns, float(time[j]), X[j], Z[j], p, SX[j], Sp)
    SZ[0] = Sz0
    return X, Z, SX, SZ, calls


def consistent_start(problem: DAEProblem, t: float, x: np.ndarray, p: np.ndarray,
                     Sx: np.ndarray, Sp: np.ndarray, z_guess: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The algebraic variables consistent with the state `x` at `t` (Newton from
    `z_guess`, default the start values) and their seeds ``dz/dtheta`` for the state and
    parameter seeds `Sx`, `Sp`: the start of a shooting segment whose state is free."""
    P = problem
    if not P.n_z:
        return np.zeros(0), np.zeros((0, Sp.shape[1]))
    fns = get_functions(P)
    guess = P.z_start if z_guess is None else z_guess
    z = _z_at(fns, float(t), x, p, np.asarray(guess, float))
    return z, _dz(fns, float(t), x, z, p, Sx, Sp)


def _z_at(fns: ProblemFunctions, t: float, x: np.ndarray, p: np.ndarray,
          guess: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        z = np.asarray(fns.z_solver(guess, t, x, p)).ravel()
    return z if np.all(np.isfinite(z)) else guess


def _alg_jacobians(fns: ProblemFunctions) -> ca.Function:
    P = fns.problem
    cache = P._cache.setdefault("analysis_jacobians", {})
    f = cache.get("alg")
    if f is None:
        f = ca.Function("acausal_alg_jacobians", [P.t, P.x, P.z, P.p],
                        [ca.jacobian(P.alg, P.x), ca.jacobian(P.alg, P.z),
                         ca.jacobian(P.alg, P.p)])
        cache["alg"] = f
    return f


def _dz(fns: ProblemFunctions, t: float, x: np.ndarray, z: np.ndarray, p: np.ndarray,
        Sx: np.ndarray, Sp: np.ndarray) -> np.ndarray:
    """``dz/dtheta = -alg_z^-1 (alg_x S_x + alg_p S_p)`` at one point."""
    ax, az, ap = (np.asarray(m.full()) for m in _alg_jacobians(fns)(t, x, z, p))
    return -np.linalg.solve(az, ax @ Sx + ap @ Sp)


def output_sensitivities(problem: DAEProblem, outputs: Sequence[str], time: np.ndarray,
                         X: np.ndarray, Z: np.ndarray, p: np.ndarray, SX: np.ndarray,
                         SZ: np.ndarray, Sp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The outputs' values ``(N, n_out)`` and sensitivities ``(N, n_out, nth)`` by the chain
    rule ``dy = y_x SX + y_z SZ + y_p S_p`` through ``problem.outputs``; `p` is one
    parameter vector, or one per time ``(N, n_p)`` (inputs given as data)."""
    P = problem
    N = len(time)
    cache = P._cache.setdefault("analysis_jacobians", {})
    key = ("outputs", tuple(outputs))
    pm = cache.get(key)
    if pm is None:
        y = ca.vertcat(*[P.outputs[n] for n in outputs])
        pm = PointMap(ca.Function(
            "acausal_output_jacobians", [P.t, P.x, P.z, P.p],
            [y, ca.jacobian(y, P.x), ca.jacobian(y, P.z), ca.jacobian(y, P.p)]))
        if len(cache) > 32:
            cache.clear()
        cache[key] = pm
    p_cols = np.asarray(p, float).T if np.ndim(p) == 2 else np.asarray(p, float)
    vals, yx, yz, yp = pm(N, time[None, :], X.T, Z.T, p_cols)
    n_out = len(outputs)
    values = vals.T.reshape(N, n_out)
    yx = yx.reshape(n_out, N, P.n_x).transpose(1, 0, 2) if P.n_x else np.zeros((N, n_out, 0))
    yz = yz.reshape(n_out, N, P.n_z).transpose(1, 0, 2) if P.n_z else np.zeros((N, n_out, 0))
    yp = yp.reshape(n_out, N, P.n_p).transpose(1, 0, 2) if P.n_p else np.zeros((N, n_out, 0))
    jac = yx @ SX + yz @ SZ + yp @ Sp[None, :, :]
    return values, jac


def sensitivities(model: Any, stop_time: float, parameters: Sequence[str] | str = (),
                  outputs: Sequence[str] | str | None = None, *,
                  initial: Sequence[str] | str = (), n_points: int | None = None,
                  output_interval: float | None = None, start_time: float = 0.0,
                  solver: str = "idas", params: Mapping[str, float] | None = None,
                  rtol: float = 1e-8, atol: float = 1e-10, max_step: float | None = None,
                  solver_options: Mapping[str, Any] | None = None) -> SensitivityResult:
    """Trajectories of ``d(output)/d(parameter)`` from the integrator's forward sensitivities.

    Parameters
    ----------
    model : CompiledModel or DAEProblem
    stop_time : float
        End of the run (from `start_time`).
    parameters : list of str
        Parameters to differentiate by (names as in ``model.parameters``).
    outputs : list of str, optional
        Model variables to differentiate (default: the states). Any name of the model:
        states, algebraic variables, aliases, ``der(x)``, outputs.
    initial : list of str
        Variables whose start value (an initial condition: ``fixed=True``, or a state's
        start value the initialization assumed fixed) to differentiate by; the direction
        is named ``"name.start"``.
    n_points, output_interval, start_time
        The output grid, as in :func:`~acausal.solvers.simulate` (default 101 points).
    solver : {"idas", "cvodes"}
        IDAS on the DAE form or CVODES on the ODE form (torn blocks eliminated by a
        rootfinder; its derivatives by the implicit-function theorem).
    params : dict, optional
        Parameter values of the run (overrides by name).
    rtol, atol : float
        Tolerances of the integrator (the sensitivities are in its error test); tighter
        than :func:`simulate`'s defaults, as derivatives need them.
    max_step, solver_options
        As in :func:`simulate`.

    Returns
    -------
    SensitivityResult
        ``r["d(x)/d(k)"]``, the nominal ``r["x"]``, ``r.jacobian``, ``to_pandas``, ``plot``.

    Raises
    ------
    ParameterError
        An unknown parameter (with close names) or a value outside its bounds.
    UnknownNameError
        An unknown output or initial variable (with close names).
    OptionError
        A hybrid model, another solver, no direction, a start value that is no initial
        condition.
    """
    t_call = _time.perf_counter()
    problem = as_problem(model)
    _check_hybrid(problem, "sensitivities")
    solver = str(solver).lower()
    if solver not in SENSITIVITY_SOLVERS:
        close = close_names(solver, SENSITIVITY_SOLVERS, n=1, cutoff=0.4)
        hint = f"; {did_you_mean(close)}" if close else ""
        raise OptionError(f"sensitivities: unknown solver {solver!r}{hint} (one of "
                          f"{', '.join(SENSITIVITY_SOLVERS)})")
    parameters = [parameters] if isinstance(parameters, str) else list(parameters)
    initial = [initial] if isinstance(initial, str) else list(initial)
    p_index = check_parameters(problem, parameters)
    outputs = check_outputs(problem, problem.x_names if outputs is None else outputs)
    if not parameters and not initial:
        raise OptionError(f"sensitivities of {problem.name}: name parameters= and/or "
                          "initial= (what to differentiate by)")
    p = problem.parameter_vector(params)
    problem.check_structure(p, "sensitivities")
    grid = Grid.make(start_time, stop_time, output_interval,
                     101 if n_points is None and output_interval is None else n_points)
    time = grid.t
    X, Z, SX, SZ, calls = trajectory_sensitivities(
        problem, time, p, p_index, initial, solver=solver, rtol=rtol, atol=atol,
        max_step=max_step, solver_options=solver_options)
    nth = SX.shape[2]
    Sp = np.zeros((problem.n_p, nth))
    for j, k in enumerate(p_index):
        Sp[k, j] = 1.0
    values, jac = output_sensitivities(problem, outputs, time, X, Z, p, SX, SZ, Sp)
    directions = parameters + [f"{n}.start" for n in initial]
    stats = {"solver": solver, "rtol": rtol, "atol": atol, "integrator_calls": calls,
             "wall_time": _time.perf_counter() - t_call}
    return SensitivityResult(problem, time, outputs, directions, values, jac, p, stats)
