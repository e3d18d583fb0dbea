"""Limit cycles computed directly as periodic orbits: shooting with exact derivatives.

:func:`periodic_orbit` finds a periodic solution ``x(T) = x(0)`` of an autonomous model by
Newton's method on the start state and the period, with the phase fixed by a Poincaré
section. The derivatives are exact: the integrator (CasADi's IDAS or CVODES, as in
:mod:`acausal.analysis.sensitivities`) is a differentiable Function, so the monodromy
matrix ``M = d x(T) / d x(0)`` is its forward sensitivity, and ``d x(T) / dT`` is the vector
field at the end point ``f(x(T))`` (the model is autonomous).

Unknowns and conditions (``m`` segments; single shooting is ``m = 1``):

* start states ``X_0 .. X_{m-1}`` of the segments and the period ``T``;
* continuity ``phi(X_j, T/m) - X_{j+1} = 0`` (``X_m = X_0``), each segment integrated from
  its own start, so that an unstable or stiff cycle is split into short, well-conditioned
  integrations;
* the phase condition ``s(X_0) = 0``: by default the hyperplane through the start point
  normal to the vector field there, or ``x_k = value`` for a named state.

Everything is measured in the states' ``nominal`` units (``x / x_nominal``), like the
integrators' absolute tolerances, so that pressures of 1e5 Pa and bristle deflections of
1e-5 m count alike. The Newton steps are damped (halved until the residual decreases).
At the solution, the Floquet multipliers are the eigenvalues of
``M = M_{m-1} ... M_1 M_0``. One of them is 1 (the "trivial" multiplier: a shift along the
orbit is again a periodic solution); the cycle is stable when all the others lie inside the
unit circle. Only the states are periodic conditions: the algebraic variables (torn blocks)
follow from them, and every model variable is evaluated along the orbit by the returned
:class:`~acausal.solvers.Result`.

``method="newton_picard"`` (:mod:`.newton_picard`): the return map, for large attracting
cycles. No hybrid models (the monodromy matrix jumps at events by saltation matrices).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.analysis.newton_picard import NewtonPicardFailure, ReturnMap, newton_picard
from acausal.analysis.sensitivities import (
    SENSITIVITY_SOLVERS,
    _check_hybrid,
    as_problem,
    final_states,
)
from acausal.errors import (
    OptionError,
    OrbitError,
    UnknownNameError,
    close_names,
    did_you_mean,
)
from acausal.solvers.initialization import initialize
from acausal.solvers.problem_functions import freeze, get_functions
from acausal.solvers.result import Result, ResultBase
from acausal.solvers.simulation.casadi_runner import casadi_options

if TYPE_CHECKING:
    import pandas as pd

    from acausal.problem import DAEProblem
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["periodic_orbit", "PeriodicOrbit", "ORBIT_METHODS", "DEFAULT_SEGMENTS",
           "JACOBIAN_METHODS"]

#: Shooting on the flow, Newton-Picard on the return map (:mod:`.newton_picard`).
ORBIT_METHODS = ("shooting", "multiple_shooting", "newton_picard")

#: IDAS's ``first_time`` (where IDACalcIC aims) in the segments' normalized time.
IDAS_FIRST_TIME = 1e-3

#: How the monodromy matrix is computed.
JACOBIAN_METHODS = ("exact", "central_differences")

#: Segments of ``method="multiple_shooting"`` unless ``n_segments`` says otherwise.
DEFAULT_SEGMENTS = 8

#: Newton's period must stay within the guess divided and multiplied by this; beyond, it
#: is taken to diverge (towards the trivial solution ``T = 0``, where ``x(T) = x(0)`` for
#: any start, or away from any cycle).
PERIOD_RANGE = 10.0

#: CVODES on a model with torn blocks: integrator calls per period, shared among the
#: segments (the rootfinder inside the right-hand side starts from the algebraic variables
#: of the call's start, refreshed between calls), and output intervals per call of the
#: orbit's trajectory.
CVODES_TORN_CALLS = 8
TRAJECTORY_CHUNK = 16


@dataclass(repr=False)
class PeriodicOrbit:
    """A periodic orbit found by :func:`periodic_orbit`.

    Reads like its :attr:`orbit` (a :class:`~acausal.solvers.Result` over one period from
    the point on the section): ``po["x"]``, :meth:`to_pandas`, :meth:`plot`, :attr:`time`.

    Attributes
    ----------
    orbit : Result
        Every model variable over one period, ``time`` from 0 to ``period`` (the last point
        is the first one again, to the integration's accuracy).
    period : float
    floquet_multipliers : numpy.ndarray
        Eigenvalues of the monodromy matrix (complex), by decreasing modulus.
    trivial_multiplier : complex
        The multiplier closest to 1 (1 in exact arithmetic).
    stable : bool
        All multipliers but the trivial one inside the unit circle.
    monodromy : numpy.ndarray
        ``d x(T) / d x(0)`` at the solution, ``(n_x, n_x)``, in the model's units.
    x0 : dict of str to float
        The states at the start of the orbit (on the section).
    iterations : int
        Newton iterations (Jacobian evaluations).
    residual : float
        Largest continuity or section residual at the solution, in nominal units.
    history : list of float
        That residual at each iterate.
    method : str
    n_segments : int
    section : str
        The phase condition, in words.
    wall_time : float
    """

    orbit: Result
    period: float
    floquet_multipliers: np.ndarray
    trivial_multiplier: complex
    stable: bool
    monodromy: np.ndarray
    x0: dict[str, float]
    iterations: int
    residual: float
    history: list[float]
    method: str
    n_segments: int
    section: str
    wall_time: float
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def time(self) -> np.ndarray:
        """Times of the orbit's points, 0 to :attr:`period`."""
        return self.orbit.time

    @property
    def names(self) -> list[str]:
        """Every readable name (the model's variables)."""
        return self.orbit.names

    @property
    def nontrivial_multipliers(self) -> np.ndarray:
        """The Floquet multipliers without the trivial one."""
        k = int(np.argmin(np.abs(self.floquet_multipliers - 1.0)))
        return np.delete(self.floquet_multipliers, k)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.orbit[name]

    def __contains__(self, name: object) -> bool:
        return name in self.orbit

    def to_pandas(self, names: Any = None) -> pd.DataFrame:
        """The orbit as a DataFrame indexed by time (see ``Result.to_pandas``)."""
        return self.orbit.to_pandas(names)

    def plot(self, names: Any = None, **kw: Any) -> Any:
        """Plot the orbit over one period (see ``Result.plot``)."""
        return self.orbit.plot(names, **kw)

    def __repr__(self) -> str:
        mods = np.abs(self.nontrivial_multipliers)
        largest = f", largest other |multiplier| {mods.max():.4g}" if mods.size else ""
        return (f"<PeriodicOrbit of {self.orbit.model_name}: period {self.period:.10g}, "
                f"{'stable' if self.stable else 'unstable'}{largest}, "
                f"{self.iterations} iterations, residual {self.residual:.2e}>")


# ---------------------------------------------------------------------- checks and inputs
def _check_autonomous(P: DAEProblem, p: np.ndarray) -> None:
    """OptionError unless the equations are time-invariant at the parameter values `p` (a
    source whose amplitude parameter is zero is; CasADi folds ``0 * sin(time)`` away)."""
    parts = [e for e in (P.ode, P.alg) if e.numel()]
    if not any(ca.depends_on(e, P.t) for e in parts):
        return
    if P.n_p:
        parts = [ca.substitute(e, P.p, ca.DM(p)) for e in parts]
    if any(ca.depends_on(e, P.t) for e in parts):
        raise OptionError(
            f"periodic_orbit of {P.name}: the equations depend on time (a source or a "
            "time-dependent input) at these parameter values; a free-running periodic "
            "orbit needs an autonomous model")


def _state_index(P: DAEProblem, name: str, what: str) -> int:
    """Index of state `name`; UnknownNameError (close states) or OptionError (not a state)."""
    if name in P.x_names:
        return P.x_names.index(name)
    if name in P.outputs:
        raise OptionError(
            f"periodic_orbit of {P.name}: {name!r} ({what}) is not a state; the states are "
            f"{', '.join(P.x_names[:12])}{' ...' if P.n_x > 12 else ''}")
    raise UnknownNameError(f"{P.name} has no state {name!r} ({what})", path=P.name,
                           name=str(name), candidates=list(P.x_names), ignore_case=True)


def _start_point(P: DAEProblem, fns: ProblemFunctions, start: Any, p: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The start state and a guess of the algebraic variables there."""
    if isinstance(start, ResultBase):
        x = final_states(P, start, "periodic_orbit")
        zg = None
        if isinstance(start, Result) and start.problem.n_z == P.n_z and P.n_z:
            zg = start.z[-1]
        if zg is None:
            zg = initialize(P, p, 0.0, warn_assumed=False)[1] if P.n_z else np.zeros(0)
    else:
        x, zg = initialize(P, p, 0.0, warn_assumed=False)
        x = np.array(x, float)
        if start is not None:
            if not isinstance(start, Mapping):
                raise OptionError(f"periodic_orbit of {P.name}: start must be a dict of "
                                  f"state values or a Result, got {type(start).__name__}")
            for name, value in start.items():
                x[_state_index(P, str(name), "start")] = float(value)
    if P.n_z:
        with np.errstate(all="ignore"):
            z = np.asarray(fns.z_solver(zg, 0.0, x, p)).ravel()
        if not np.all(np.isfinite(z)):
            raise OrbitError(f"periodic_orbit of {P.name}: the algebraic equations have no "
                             "solution at the start point", solver="rootfinder")
        zg = z
    if not np.all(np.isfinite(x)):
        raise OptionError(f"periodic_orbit of {P.name}: the start point is not finite")
    return x, np.asarray(zg, float)


class _Section:
    """The phase condition ``c(x) = 0`` in nominal units, and its gradient there."""

    def __init__(self, P: DAEProblem, section: Any, xs: np.ndarray, fs: np.ndarray,
                 scale: np.ndarray) -> None:
        self.scale = scale
        if section is None:
            w = fs / scale
            norm = float(np.linalg.norm(w))
            if not norm > 0 or not math.isfinite(norm):
                raise OrbitError(f"periodic_orbit of {P.name}: the start point is an "
                                 "equilibrium (the vector field is zero there); start from a "
                                 "point on or near the cycle", residual=0.0)
            self.grad = w / norm
            self.x_ref = xs.copy()
            self.text = "hyperplane through the start point normal to the vector field"
            return
        if isinstance(section, Mapping) and len(section) == 1:
            section = next(iter(section.items()))
        if not (isinstance(section, tuple) and len(section) == 2):
            raise OptionError(f"periodic_orbit of {P.name}: section must be (state name, "
                              f"value) or {{name: value}}, got {section!r}")
        name, value = section
        k = _state_index(P, str(name), "section")
        self.grad = np.zeros(P.n_x)
        self.grad[k] = 1.0
        self.x_ref = np.zeros(P.n_x)
        self.x_ref[k] = float(value)
        self.text = f"{name} = {float(value):g}"

    def value(self, x: np.ndarray) -> float:
        return float(self.grad @ ((x - self.x_ref) / self.scale))


# ---------------------------------------------------------------------- integration
class _Flow:
    """``phi(x, h)``: the states and algebraic variables after time `h` from `x`, and
    ``d phi / d x`` by the integrator's forward sensitivities (CasADi Functions, cached on
    the problem)."""

    def __init__(self, fns: ProblemFunctions, solver: str, opts: dict[str, Any],
                 p: np.ndarray, n_segments: int, fd_step: float | None = None) -> None:
        P = fns.problem
        self.fns, self.solver, self.opts, self.p = fns, solver, opts, p
        self.scale = P.x_nominal
        self.calls = 0
        self.fd_step = fd_step
        self.n_calls = (math.ceil(CVODES_TORN_CALLS / n_segments)
                        if solver == "cvodes" and fns.nz else 1)
        cache = P._cache.setdefault("analysis_orbits", {})
        key = (solver, fns.codegen, freeze(opts), self.n_calls)
        if key not in cache:
            if len(cache) > 8:
                cache.clear()
            cache[key] = list(self._build())
        self._entry = cache[key]
        self.value_fn = self._entry[0]

    @property
    def jac_fn(self) -> ca.Function:
        """The flow with its forward sensitivities, built on first use (a C build of the
        model, ``codegen=True``, has no derivatives of its own: OptionError)."""
        if self._entry[1] is None:
            try:
                self._entry[1] = self._entry[2]()
            except RuntimeError as err:
                if "has_derivative" not in str(err) and "Derivatives cannot" not in str(err):
                    raise
                raise OptionError(
                    f"periodic_orbit of {self.fns.problem.name}: codegen=True has no exact "
                    "sensitivities; use jacobian='central_differences' or "
                    "method='newton_picard'") from None
        return self._entry[1]

    def _build(self) -> tuple[ca.Function, None, Any]:
        fns, solver = self.fns, self.solver
        P = fns.problem
        nx, nz = fns.nx, fns.nz
        torn_ode = solver == "cvodes" and nz > 0
        calls = self.n_calls
        integ = fns.integrator(solver, np.array([1.0]), ("orbit", 1), self.opts)
        x0, h = ca.MX.sym("x0", nx), ca.MX.sym("h")
        pm, zg = ca.MX.sym("p", P.n_p), ca.MX.sym("z_guess", nz)
        scale = ca.DM(self.scale)
        x, z = x0, zg
        for _ in range(calls):
            pe = [pm, ca.MX(0.0), h / calls, scale]
            args: dict[str, Any] = {"x0": x / scale}
            if torn_ode:
                pe.append(z)
            elif nz:
                z = fns.z_solver(z, 0.0, x, pm)
                args["z0"] = z
            args["p"] = ca.vertcat(*pe)
            res = integ(**args)
            x = res["xf"] * scale
            z = fns.z_solver(z, 0.0, x, pm) if torn_ode else (res["zf"] if nz else z)
        value = ca.Function("acausal_orbit_flow", [x0, h, pm, zg], [x, z])
        return value, None, lambda: ca.Function(
            "acausal_orbit_flow_jac", [x0, h, pm, zg], [x, z, ca.jtimes(x, x0, ca.DM.eye(nx))])

    def __call__(self, x: np.ndarray, h: float, zg: np.ndarray, jacobian: bool
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        self.calls += 1
        with np.errstate(all="ignore"):
            if jacobian and self.fd_step is None:
                xf, zf, J = self.jac_fn(x, h, self.p, zg)
                J = np.asarray(J.full())
            else:
                xf, zf = self.value_fn(x, h, self.p, zg)
                J = self._central_differences(x, h, zg) if jacobian else None
        return np.asarray(xf.full()).ravel(), np.asarray(zf.full()).ravel(), J

    def _central_differences(self, x: np.ndarray, h: float, zg: np.ndarray) -> np.ndarray:
        """``d phi / d x`` by central differences of plain integrations, step
        ``fd_step * nominal`` per state (``jacobian="central_differences"``)."""
        n = len(x)
        J = np.empty((n, n))
        for i in range(n):
            d = self.fd_step * self.scale[i]
            xp, xm = x.copy(), x.copy()
            xp[i] += d
            xm[i] -= d
            self.calls += 2
            fp = np.asarray(self.value_fn(xp, h, self.p, zg)[0].full()).ravel()
            fm = np.asarray(self.value_fn(xm, h, self.p, zg)[0].full()).ravel()
            J[:, i] = (fp - fm) / (2 * d)
        return J

    def rhs(self, x: np.ndarray, zg: np.ndarray) -> np.ndarray:
        """The vector field ``f(x)`` (the torn blocks solved from the guess `zg`)."""
        with np.errstate(all="ignore"):
            return np.asarray(self.fns.rhs(0.0, x, self.p, zg)[0]).ravel()


@dataclass
class _Iterate:
    X: list[np.ndarray]            # segment start states
    Zg: list[np.ndarray]           # algebraic guesses there
    T: float
    r: np.ndarray                  # residual (nominal units)
    ends: list[np.ndarray]         # segment end states
    zends: list[np.ndarray]
    M: list[np.ndarray] | None = None

    @property
    def norm(self) -> float:
        return float(np.max(np.abs(self.r))) if self.r.size else 0.0


def _evaluate(flow: _Flow, sec: _Section, X: list[np.ndarray], Zg: list[np.ndarray],
              T: float, jacobian: bool) -> _Iterate | None:
    """The residual at ``(X, T)`` (None where an integration fails or is not finite)."""
    m = len(X)
    ends, zends, Ms, parts = [], [], [], []
    for j in range(m):
        try:
            xf, zf, J = flow(X[j], T / m, Zg[j], jacobian)
        except RuntimeError:
            return None
        if not np.all(np.isfinite(xf)) or (J is not None and not np.all(np.isfinite(J))):
            return None
        ends.append(xf)
        zends.append(zf if np.all(np.isfinite(zf)) else Zg[(j + 1) % m])
        Ms.append(J)
        parts.append((xf - X[(j + 1) % m]) / flow.scale)
    r = np.concatenate(parts + [[sec.value(X[0])]])
    return _Iterate(list(X), list(Zg), T, r, ends, zends, Ms if jacobian else None)


def _newton_matrix(flow: _Flow, sec: _Section, it: _Iterate) -> np.ndarray:
    """The Jacobian of the residual in the unknowns ``[X_0/s, ..., X_{m-1}/s, T]``."""
    m, n, s = len(it.X), len(flow.scale), flow.scale
    A = np.zeros((m * n + 1, m * n + 1))
    for j in range(m):
        rows = slice(j * n, (j + 1) * n)
        k = (j + 1) % m
        A[rows, j * n:(j + 1) * n] += (it.M[j] * s[None, :]) / s[:, None]
        A[rows, k * n:(k + 1) * n] -= np.eye(n)
        f_end = flow.rhs(it.ends[j], it.zends[j])
        A[rows, -1] = f_end / (m * s)
    A[-1, :n] = sec.grad
    return A


def _multipliers(Ms: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    M = Ms[0]
    for Mj in Ms[1:]:
        M = Mj @ M
    mu = np.linalg.eigvals(M)
    order = np.argsort(-np.abs(mu), kind="stable")
    return M, mu[order]


def _trajectory(flow: _Flow, it: _Iterate, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Times and states over one period: per segment, integrator calls on its grid (CVODES
    on a model with torn blocks: chunks of :data:`TRAJECTORY_CHUNK` output intervals, the
    guess of the algebraic variables refreshed between them)."""
    fns, P = flow.fns, flow.fns.problem
    m = len(it.X)
    k = max(1, math.ceil((n_points - 1) / m))
    h = it.T / m
    torn_ode = flow.solver == "cvodes" and P.n_z > 0
    chunk = TRAJECTORY_CHUNK if torn_ode else k
    times, xs = [np.zeros(1)], [it.X[0][None, :]]
    for j in range(m):
        x, zg, rows, done = it.X[j], it.Zg[j], [], 0
        while done < k:
            c = min(chunk, k - done)
            integ = fns.integrator(flow.solver, np.arange(1, c + 1, dtype=float),
                                   ("orbit", c), flow.opts)
            pe = [flow.p, [0.0, h / k], flow.scale] + ([zg] if torn_ode else [])
            args: dict[str, Any] = {"x0": x / flow.scale, "p": np.concatenate(pe)}
            if P.n_z and not torn_ode:
                args["z0"] = zg
            Xc = (np.asarray(integ(**args)["xf"].full()) * flow.scale[:, None]).T
            rows.append(Xc)
            x, done = Xc[-1], done + c
            if torn_ode:
                zg = _z_guess(fns, x, flow.p, zg)
        times.append(j * h + h * np.arange(1, k + 1) / k)
        xs.append(np.concatenate(rows))
    return np.concatenate(times), np.concatenate(xs)


def _z_guess(fns: ProblemFunctions, x: np.ndarray, p: np.ndarray, zg: np.ndarray
             ) -> np.ndarray:
    with np.errstate(all="ignore"):
        z = np.asarray(fns.z_solver(zg, 0.0, x, p)).ravel()
    return z if np.all(np.isfinite(z)) else zg


def _line_search(flow: _Flow, sec: _Section, it: _Iterate, du: np.ndarray
                 ) -> _Iterate | None:
    """The Newton step `du`, halved until the residual decreases (None: no such step)."""
    n, m = len(flow.scale), len(it.X)
    lam = 1.0
    while lam >= 1.0 / 64:
        Tn = it.T + lam * du[-1]
        if Tn > 0:
            Xn = [it.X[j] + lam * du[j * n:(j + 1) * n] * flow.scale for j in range(m)]
            trial = _evaluate(flow, sec, Xn, it.zends[-1:] + it.zends[:-1], Tn, False)
            if trial is not None and (np.linalg.norm(trial.r)
                                      <= (1 - 1e-4 * lam) * np.linalg.norm(it.r)):
                return trial
        lam /= 2
    return None


def _orbit_result(flow: _Flow, it: _Iterate, n_points: int) -> Result:
    """The model's variables over one period from the iterate's start."""
    fns, P = flow.fns, flow.fns.problem
    t, Xt = _trajectory(flow, it, n_points)
    Z = fns.z_trajectory(t, Xt, flow.p, it.Zg[0]) if P.n_z else None
    stats = {"solver": flow.solver, "rtol": flow.opts["reltol"], "atol": flow.opts["abstol"]}
    return Result(P, fns, t, Xt, Z, flow.p, stats=stats)


def _newton_picard_orbit(flow: _Flow, sec: _Section, xs: np.ndarray, zs: np.ndarray,
                         T: float, tol: float, max_iter: int, n_points: int,
                         fd_step: float, n_subspace: int, progress: bool, t_call: float
                         ) -> PeriodicOrbit:
    """``method="newton_picard"``: the fixed point of the return map to `sec`."""
    P = flow.fns.problem
    rmap = ReturnMap(flow, sec, T, zs)

    def show(k: int, res: float, period: float, kind: str) -> None:
        print(f"periodic_orbit {P.name}: iteration {k} ({kind}): residual {res:.3e}, "
              f"period {period:.10g}", flush=True)
    try:
        # onto the section first: the first upward crossing from the start, at any time
        rmap.min_fraction, u0 = 0.0, rmap(xs / flow.scale).u
        rmap.min_fraction, rmap.T = 0.4, T
        sol = newton_picard(rmap, u0, n_subspace=n_subspace, tol=tol,
                            max_iter=max_iter, fd_step=fd_step,
                            progress=show if progress else None)
    except (NewtonPicardFailure, ValueError, RuntimeError) as err:
        res, per = getattr(err, "residual", float("nan")), getattr(err, "T", rmap.T)
        raise OrbitError(
            f"periodic_orbit of {P.name} (newton_picard, section {sec.text}): {err} "
            f"(residual {res:.3g} in nominal units, period {per:.6g}). Start from a point "
            "on the attractor (the last point of a simulation past the transient) with the "
            "period measured there, and a section that the cycle crosses once per period",
            residual=res, period=per, iterations=getattr(err, "iterations", 0),
            solver=flow.solver) from None
    x0, s, z0 = sol.u * flow.scale, flow.scale, np.asarray(sol.extra, float)
    if float(np.max(np.abs(flow.rhs(x0, z0) / s))) * sol.T <= tol:
        raise OrbitError(f"periodic_orbit of {P.name}: converged to an equilibrium",
                         residual=sol.residual, period=sol.T, iterations=sol.iterations)
    mu = np.concatenate([[1.0 + 0j], sol.ritz.astype(complex)])
    it = _Iterate([x0], [z0], sol.T, np.zeros(0), [x0], [z0])
    return PeriodicOrbit(
        orbit=_orbit_result(flow, it, n_points), period=sol.T,
        floquet_multipliers=mu[np.argsort(-np.abs(mu), kind="stable")],
        trivial_multiplier=1.0 + 0j, stable=bool(np.all(np.abs(sol.ritz) < 1.0)),
        monodromy=(sol.V @ sol.S @ sol.V.T) * s[:, None] / s[None, :],
        x0=dict(zip(P.x_names, map(float, x0))), iterations=sol.iterations,
        residual=sol.residual, history=sol.history, method="newton_picard", n_segments=1,
        section=sec.text + " (crossed upwards)", wall_time=_time.perf_counter() - t_call,
        stats={"solver": flow.solver, "rtol": flow.opts["reltol"],
               "atol": flow.opts["abstol"], "tol": tol, "returns": sol.returns,
               "integrator_calls": rmap.integrations, "steps": sol.steps,
               "n_subspace": sol.V.shape[1], "codegen": flow.fns.codegen})


# ---------------------------------------------------------------------- the entry point
def periodic_orbit(model: Any, period_guess: float, start: Any = None, *,
                   params: Mapping[str, float] | None = None, section: Any = None,
                   method: str = "shooting", n_segments: int | None = None,
                   solver: str = "idas", rtol: float = 1e-8, atol: float = 1e-10,
                   tol: float | None = None, max_iter: int = 30, n_points: int = 201,
                   reuse_jacobian: bool = False, jacobian: str = "exact",
                   fd_step: float = 1e-4,
                   solver_options: Mapping[str, Any] | None = None,
                   progress: bool = False, codegen: bool = False,
                   n_subspace: int = 4) -> PeriodicOrbit:
    """Find a periodic orbit ``x(T) = x(0)`` by Newton's method on the start state and the
    period, with exact derivatives of the integrator.

    Parameters
    ----------
    model : CompiledModel or DAEProblem
        An autonomous, continuous model (no events, no time-dependent sources).
    period_guess : float
        A guess of the period (from a simulation: the time between zero crossings).
    start : dict or Result, optional
        A point on or near the cycle: a dict of state values (the other states from the
        initialization), or a Result, whose last point is taken (a point on the attractor
        after a transient simulation). Default: the model's initial point.
    params : dict, optional
        Parameter values (overrides by name). Default: those of a `start` Result, else the
        model's.
    section : (str, float) or {str: float}, optional
        The Poincaré section fixing the phase: ``("x", 0.0)`` is the hyperplane
        ``x = 0`` of a state. Default: the hyperplane through the start point normal to the
        vector field there.
    method : {"shooting", "multiple_shooting", "newton_picard"}
        Single shooting (one integration over the period) or multiple shooting
        (`n_segments` integrations, each from its own start, joined by continuity
        conditions; for stiff or unstable cycles); or Newton-Picard on the return map to
        the section, crossed upwards (a state increasing through its value; the default
        hyperplane in the direction of the flow): plain returns contract the stable
        directions, Newton works in the `n_subspace` dominant ones found by subspace
        iteration with directional derivatives by forward differences of step `fd_step`
        (for large attracting cycles; see :mod:`acausal.analysis.newton_picard`). Its
        ``floquet_multipliers`` are the trivial 1 and the `n_subspace` dominant ones
        (Ritz values), its ``monodromy`` the return map's Jacobian in that subspace.
    n_segments : int, optional
        Segments of multiple shooting (default :data:`DEFAULT_SEGMENTS`).
    solver : {"idas", "cvodes"}
    rtol, atol : float
        Integrator tolerances (``atol`` per unit of each state's nominal value).
    tol : float, optional
        Accepted residual (largest continuity mismatch in nominal units), default
        ``100 * rtol``.
    max_iter : int
        Newton iterations before giving up.
    n_points : int
        Points of the returned orbit over one period.
    reuse_jacobian : bool
        Keep the Newton matrix while each step reduces the residual at least threefold
        (chord steps, one integration each) and compute the monodromy matrix once more at
        the solution: for large models, whose forward sensitivities in all ``n_x``
        directions cost far more than an integration.
    jacobian : {"exact", "central_differences"}
        The monodromy matrix from the integrator's forward sensitivities (default), or from
        central differences of ``2 n_x`` plain integrations with the step ``fd_step``
        times each state's nominal value: an approximation (relative error about
        ``rtol / fd_step``), for large models whose forward sensitivities cost far more
        per direction than an integration (tighten `rtol` with it).
    fd_step : float
        The relative step of ``jacobian="central_differences"`` and of Newton-Picard's
        differences (in nominal units).
    solver_options : dict, optional
        Options of the CasADi integrator.
    progress : bool
        Print the residual and period at each iteration.
    codegen : bool
        Integrate with the model functions generated as C and compiled (as
        ``simulate(codegen=True)``; the first build takes a minute on a large model).
    n_subspace : int
        Newton-Picard's subspace dimension.

    Returns
    -------
    PeriodicOrbit
        ``period``, ``floquet_multipliers``, ``stable``, ``orbit`` (a Result), ...

    Raises
    ------
    OrbitError
        Newton diverged (no damped step reduces the residual, the period left (0, inf), an
        integration failed) or did not converge in `max_iter` iterations, or converged to
        an equilibrium; with the last residual and period.
    UnknownNameError
        A start or section name that is not a state (with close names).
    ParameterError
        An unknown parameter in `params`.
    OptionError
        A hybrid or non-autonomous model, a bad option.
    """
    t_call = _time.perf_counter()
    P = as_problem(model)
    _check_hybrid(P, "periodic_orbit")
    if P.n_x == 0:
        raise OptionError(f"periodic_orbit of {P.name}: the model has no states")
    method, solver = str(method).lower(), str(solver).lower()
    for what, value, allowed in (("method", method, ORBIT_METHODS),
                                 ("solver", solver, SENSITIVITY_SOLVERS)):
        if value not in allowed:
            close = close_names(value, allowed, n=1, cutoff=0.4)
            hint = f"; {did_you_mean(close)}" if close else ""
            raise OptionError(f"periodic_orbit: unknown {what} {value!r}{hint} (one of "
                              f"{', '.join(allowed)})")
    if method != "multiple_shooting":
        if n_segments not in (None, 1):
            raise OptionError("periodic_orbit: n_segments needs method='multiple_shooting'")
        m = 1
    else:
        m = DEFAULT_SEGMENTS if n_segments is None else int(n_segments)
        if m < 1:
            raise OptionError(f"periodic_orbit: n_segments must be at least 1, got {m}")
    T = float(period_guess)
    if not (T > 0 and math.isfinite(T)):
        raise OptionError(f"periodic_orbit: period_guess must be positive, got {period_guess}")
    tol = 100.0 * rtol if tol is None else float(tol)
    if params is None and isinstance(start, Result) and start.problem is P:
        p = start.p
    else:
        p = P.parameter_vector(params)
    P.check_structure(p, "periodic_orbit")
    _check_autonomous(P, p)
    fns = get_functions(P, codegen=bool(codegen))
    xs, zs = _start_point(P, fns, start, p)
    opts = casadi_options(solver, rtol, atol, None, None, None, 1.0)
    if solver == "idas":
        # IDACalcIC aims at first_time, one whole segment in the normalized time here: its
        # line search fails over a long segment (the two-valve case over 9 s)
        opts["first_time"] = IDAS_FIRST_TIME
    opts.update(solver_options or {})
    if jacobian not in JACOBIAN_METHODS:
        raise OptionError(f"periodic_orbit: unknown jacobian {jacobian!r} (one of "
                          f"{', '.join(JACOBIAN_METHODS)})")
    flow = _Flow(fns, solver, opts, p, m,
                 None if jacobian == "exact" else float(fd_step))
    sec = _Section(P, section, xs, flow.rhs(xs, zs), flow.scale)
    call = dict(section=section, method=method, n_segments=n_segments, solver=solver,
                rtol=rtol, atol=atol, tol=tol, max_iter=max_iter, n_points=n_points,
                reuse_jacobian=reuse_jacobian, jacobian=jacobian, fd_step=fd_step,
                solver_options=dict(solver_options or {}), codegen=bool(codegen),
                n_subspace=n_subspace)  # the options, for orbit_sensitivities
    if method == "newton_picard":
        po = _newton_picard_orbit(flow, sec, xs, zs, T, tol, max_iter, n_points, fd_step,
                                  n_subspace, progress, t_call)
        po.stats["options"] = call
        return po

    # start states of the segments: one integration from the start over the guess
    X, Zg = [xs], [zs]
    for _ in range(m - 1):
        try:
            x, z, _J = flow(X[-1], T / m, Zg[-1], False)
        except RuntimeError as err:
            raise OrbitError(f"periodic_orbit of {P.name}: the integration from the start "
                             f"point failed: {str(err).splitlines()[-1]}", period=T,
                             solver=solver, solver_message=str(err)) from None
        X.append(x)
        Zg.append(z)

    def fail(text: str, it: _Iterate | None, k: int) -> OrbitError:
        res = it.norm if it is not None else float("nan")
        return OrbitError(
            f"periodic_orbit of {P.name}: {text} (iteration {k}, residual {res:.3g} in "
            f"nominal units, period {it.T if it else T:.6g}; period guess "
            f"{float(period_guess):g}). Start from a point on the attractor (the last point "
            "of a simulation past the transient) with the period measured there"
            + ("" if m > 1 else ", or try method='multiple_shooting'"),
            residual=res, period=it.T if it else T, iterations=k, solver=solver)

    T_range = (T / PERIOD_RANGE, T * PERIOD_RANGE)
    it = _evaluate(flow, sec, X, Zg, T, True)
    if it is None:
        raise fail("the integration over the first period guess failed", None, 0)
    history = [it.norm]
    jac_evals = 1
    A = None
    k = 0
    while True:
        k += 1
        if progress:
            print(f"periodic_orbit {P.name}: iteration {k - 1}: residual {it.norm:.3e}, "
                  f"period {it.T:.10g}", flush=True)
        if it.norm <= tol:
            break
        if k > max_iter:
            raise fail(f"no convergence in {max_iter} iterations", it, k - 1)
        if it.M is None and A is None:
            it = _evaluate(flow, sec, it.X, it.Zg, it.T, True)
            jac_evals += 1
            if it is None:
                raise fail("an integration failed at the accepted step", None, k - 1)
        fresh = it.M is not None
        if fresh:
            A = _newton_matrix(flow, sec, it)
        if not np.all(np.isfinite(A)):
            raise fail("the vector field is not finite at a segment's end", it, k - 1)
        du = -np.linalg.lstsq(A, it.r, rcond=None)[0]
        trial = _line_search(flow, sec, it, du)
        if trial is None:
            if not fresh:  # a Jacobian of an earlier iterate: renew it and try again
                A = None
                k -= 1
                continue
            if it.norm <= 10 * tol:  # at the integrator's noise floor
                break
            raise fail("Newton diverged: no damped step reduces the residual", it, k - 1)
        if not T_range[0] <= trial.T <= T_range[1]:
            raise fail(f"the period left [{T_range[0]:.3g}, {T_range[1]:.3g}] (a tenth to "
                       "ten times the guess): Newton drifts towards the trivial "
                       "solution T = 0 or away from any cycle", trial, k)
        if reuse_jacobian and trial.norm <= 0.3 * it.norm:
            it = trial  # the Jacobian still serves (a chord step)
        else:
            it = _evaluate(flow, sec, trial.X, trial.Zg, trial.T, True)
            jac_evals += 1
            A = None
            if it is None:
                raise fail("an integration failed at the accepted step", trial, k)
        history.append(it.norm)
    if it.M is None:  # the monodromy at the solution
        it = _evaluate(flow, sec, it.X, it.Zg, it.T, True)
        jac_evals += 1
        if it is None:
            raise fail("the integration with derivatives failed at the solution", None, k)

    amplitude = max(float(np.max(np.abs((e - x) / flow.scale)))
                    for e, x in zip(it.ends, it.X))
    f0 = flow.rhs(it.X[0], it.Zg[0])
    if m > 1 and amplitude <= tol or float(np.max(np.abs(f0 / flow.scale))) * it.T <= tol:
        raise fail("converged to an equilibrium (the vector field vanishes on the orbit)",
                   it, k - 1)
    M, mu = _multipliers(it.M)
    trivial_k = int(np.argmin(np.abs(mu - 1.0)))
    others = np.delete(mu, trivial_k)
    stable = bool(np.all(np.abs(others) < 1.0))
    return PeriodicOrbit(
        orbit=_orbit_result(flow, it, n_points), period=float(it.T), floquet_multipliers=mu,
        trivial_multiplier=complex(mu[trivial_k]), stable=stable, monodromy=M,
        x0=dict(zip(P.x_names, map(float, it.X[0]))), iterations=k - 1,
        residual=it.norm, history=history, method=method, n_segments=m,
        section=sec.text, wall_time=_time.perf_counter() - t_call,
        stats={"solver": solver, "rtol": rtol, "atol": atol, "tol": tol,
               "integrator_calls": flow.calls, "jacobian_evaluations": jac_evals,
               "jacobian": jacobian, "options": call})
