"""The systems and the pseudo-arclength engine of :func:`acausal.analysis.continuation`.

Engine (:func:`follow`): tangent predictor, Newton corrector on the bordered system,
step-size control, detection of special points between consecutive points and their
location by the secant method (see :mod:`acausal.analysis.continuation`).

Equilibria (:class:`EquilibriumSystem`): ``G = [ode / x_nominal; alg]`` in
``u = [x / x_nominal, z, lambda / lambda_scale]`` (the DAE form at ``t = 0``, torn blocks as
ordinary unknowns), Jacobians by CasADi's AD, eigenvalues of the ODE Jacobian
``A = f_x - f_z alg_z^-1 alg_x``.

Periodic orbits (:class:`OrbitSystem`), single or multiple shooting with ``m`` segments:
the unknowns are ``u = [X_0 / x_nominal, ..., X_{m-1} / x_nominal, T / T_ref,
lambda / lambda_scale]``: the segments' start states, the period and the continued
parameter, all scaled to order one. The conditions are

* continuity ``(phi(X_j, T / m, lambda) - X_{j+1}) / x_nominal = 0`` with ``X_m = X_0``
  (CasADi's IDAS or CVODES on the model's DAE or ODE form, as in
  :mod:`acausal.analysis.orbits`);
* a phase condition on ``X_0``: the hyperplane through the predicted start state, normal
  to the vector field there (renewed at every continuation step, so it always cuts the
  orbit transversally).

The pseudo-arclength equation is added by the continuation engine. The Jacobian is exact:
per segment, the integrator's forward sensitivities in the ``n_x`` state directions, the
segment's duration (a parameter of the normalized-time oracle) and the continued
parameter, in one call.

The Floquet multipliers are the eigenvalues of the monodromy matrix ``M_{m-1} ... M_0``;
the trivial one (1 in exact arithmetic) is the one closest to 1. Test functions of the
branch (the engine detects sign or count changes between consecutive points and locates
them by the secant method):

* period doubling: a real nontrivial multiplier crosses -1 (the number of real ones below
  -1 changes; located on ``mu + 1`` of the real multiplier nearest -1);
* Neimark-Sacker: a complex pair crosses the unit circle (the count of complex nontrivial
  multipliers outside changes; located on ``|mu| - 1`` of the pair nearest the circle);
* fold of cycles: the parameter component of the tangent changes sign (done by the engine).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.analysis.orbits import IDAS_FIRST_TIME
from acausal.solvers.problem_functions import freeze
from acausal.solvers.simulation.casadi_runner import casadi_options

if TYPE_CHECKING:
    from acausal.problem import DAEProblem
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["OrbitSystem", "EquilibriumSystem", "follow", "correct", "tangent", "Point",
           "nontrivial", "IM_TOL", "MAX_TURN", "MAX_CORRECTOR"]

#: Largest angle (radians) between consecutive tangents of an accepted step.
MAX_TURN = 0.5

#: Corrector iterations before a step counts as failed.
MAX_CORRECTOR = 8

#: A sign change of the tangent's parameter component counts as a fold only where that
#: component exceeds this at one of the two points: on a vertical branch (a family of
#: cycles at one parameter value, as at a linear centre) it is noise around zero.
FOLD_TOL = 1e-6

#: A multiplier or eigenvalue whose imaginary part is below this (relative to its modulus
#: plus one) counts as real.
IM_TOL = 1e-7

#: The cycle is taken to have shrunk to an equilibrium (a Hopf point ends the branch) when
#: its amplitude in nominal units falls below this.
MIN_AMPLITUDE = 1e-7

#: The branch ends when the period grows beyond this many times the first one (a cycle
#: approaching a homoclinic orbit or an equilibrium on the cycle).
MAX_PERIOD_FACTOR = 50.0


def nontrivial(mu: np.ndarray) -> np.ndarray:
    """The multipliers without the one closest to 1 (the trivial multiplier)."""
    if not mu.size:
        return mu
    return np.delete(mu, int(np.argmin(np.abs(mu - 1.0))))


def _is_complex(v: np.ndarray) -> np.ndarray:
    return np.abs(v.imag) > IM_TOL * (1.0 + np.abs(v))


def hopf_test(ev: np.ndarray) -> tuple[int, float]:
    """``(parity, tau)`` of the Hopf test. The parity is the sign of the bialternate
    product ``psi = prod_{i<j} (l_i + l_j)`` (0 positive, 1 negative), which changes where
    a complex pair crosses the imaginary axis (``l + conj(l) = 0``) or at a neutral saddle
    (real ``l``, ``-l``), not where a pair turns real: its complex factors come in
    conjugate pairs, so only the real ones, ``l_i + l_j`` of real eigenvalues and ``2 Re l``
    of each pair, count. ``tau`` is the real part of the complex eigenvalue nearest the
    imaginary axis (NaN without one): it locates a Hopf point, and does not change sign at
    a neutral saddle, which is therefore not reported."""
    cplx = _is_complex(ev)
    real = ev[~cplx].real
    upper = ev[cplx & (ev.imag > 0)]
    sums = real[:, None] + real[None, :]
    negative = int(np.sum(np.triu(sums, 1) < 0)) + int(np.sum(upper.real < 0))
    if upper.size:
        tau = float(upper[int(np.argmin(np.abs(upper.real)))].real)
    else:
        tau = math.nan
    return negative % 2, tau


def orbit_tests(mu: np.ndarray) -> dict[str, tuple[int, float]]:
    """``{kind: (count, tau)}`` of the period-doubling and Neimark-Sacker test functions:
    a change of ``count`` between two points is a crossing, ``tau`` changes sign there."""
    other = nontrivial(mu)
    cplx = _is_complex(other)
    real = other[~cplx].real
    tests: dict[str, tuple[int, float]] = {}
    if real.size:
        near = real[int(np.argmin(np.abs(real + 1.0)))]
        tests["period_doubling"] = (int(np.sum(real < -1.0)), float(near + 1.0))
    else:
        tests["period_doubling"] = (0, math.nan)
    if np.any(cplx):
        c = other[cplx]
        near = c[int(np.argmin(np.abs(np.abs(c) - 1.0)))]
        tests["neimark_sacker"] = (int(np.sum(np.abs(c) > 1.0)), float(abs(near) - 1.0))
    else:
        tests["neimark_sacker"] = (0, math.nan)
    return tests


class OrbitSystem:
    """Residual, exact Jacobian and stability of periodic orbits along a parameter.

    Parameters
    ----------
    fns : ProblemFunctions
    k : int
        Index of the continued parameter in ``problem.p``.
    p : numpy.ndarray
        The other parameters.
    lam_scale : float
        Scale of the parameter in the unknowns.
    T_ref : float
        Scale of the period (the first orbit's).
    solver, rtol, atol, solver_options
        The integrator.
    n_points : int
        Points per period of the trajectory from which minima and maxima are read.
    n_segments : int
        Multiple shooting: the period split into this many integrations, each from its own
        start state (unknowns ``X_0 .. X_{m-1}``), joined by continuity conditions; the
        monodromy matrix is the product of the segments'.
    """

    kind = "orbit"

    def __init__(self, fns: ProblemFunctions, k: int, p: np.ndarray, lam_scale: float,
                 T_ref: float, solver: str, rtol: float, atol: float,
                 solver_options: dict[str, Any] | None, n_points: int,
                 n_segments: int = 1) -> None:
        P = fns.problem
        self.fns, self.P, self.k, self.p = fns, P, k, np.array(p, float)
        self.nx, self.nz = P.n_x, P.n_z
        self.m = int(n_segments)
        self.n = self.m * self.nx + 2
        self.sx = P.x_nominal
        self.lam_scale, self.T_ref = float(lam_scale), float(T_ref)
        self.solver, self.n_points = solver, int(n_points)
        opts = casadi_options(solver, rtol, atol, None, None, None, 1.0)
        if solver == "idas":
            opts["first_time"] = IDAS_FIRST_TIME
        opts.update(solver_options or {})
        self.opts = opts
        self.zg = np.asarray(P.z_start, float).copy() if self.nz else np.zeros(0)
        self.zgs = [self.zg.copy() for _ in range(self.m)]
        self.x_ref = np.zeros(self.nx)
        self.normal = np.zeros(self.nx)
        self.calls = 0
        cache = P._cache.setdefault("analysis_continuation", {})
        key = (solver, fns.codegen, freeze(opts), k)
        if key not in cache:
            if len(cache) > 8:
                cache.clear()
            cache[key] = self._build()
        self.value_fn, self.jac_fn = cache[key]

    # ------------------------------------------------------------------ CasADi functions
    def _build(self) -> tuple[ca.Function, ca.Function]:
        fns, P, solver = self.fns, self.P, self.solver
        nx, nz = self.nx, self.nz
        torn_ode = solver == "cvodes" and nz > 0
        integ = fns.integrator(solver, np.array([1.0]), ("continuation", 1), self.opts)
        x0, h, dp = ca.MX.sym("x0", nx), ca.MX.sym("h"), ca.MX.sym("dp")
        pm, zg = ca.MX.sym("p", P.n_p), ca.MX.sym("z_guess", nz)
        e = np.zeros(P.n_p)
        e[self.k] = 1.0
        p_in = pm + ca.DM(e) * dp
        scale = ca.DM(self.sx)
        pe = [p_in, ca.MX(0.0), h, scale]
        args: dict[str, Any] = {"x0": x0 / scale}
        if torn_ode:
            pe.append(zg)
        elif nz:
            args["z0"] = fns.z_solver(zg, 0.0, x0, p_in)
        args["p"] = ca.vertcat(*pe)
        res = integ(**args)
        x = res["xf"] * scale
        z = fns.z_solver(zg, 0.0, x, p_in) if torn_ode else (res["zf"] if nz else zg)
        J = ca.jacobian(x, ca.vertcat(x0, h, dp))
        ins = [x0, h, pm, dp, zg]
        return (ca.Function("acausal_continuation_flow", ins, [x, z]),
                ca.Function("acausal_continuation_flow_jac", ins, [x, z, J]))

    # ------------------------------------------------------------------ unknowns
    def unpack(self, u: np.ndarray) -> tuple[np.ndarray, float, float]:
        """``(X_0, T, lambda)`` of the scaled unknowns."""
        return (u[:self.nx] * self.sx, float(u[-2]) * self.T_ref,
                float(u[-1]) * self.lam_scale)

    def segments(self, u: np.ndarray) -> list[np.ndarray]:
        """The segments' start states ``X_0 .. X_{m-1}``."""
        nx = self.nx
        return [u[j * nx:(j + 1) * nx] * self.sx for j in range(self.m)]

    def pack(self, xs: np.ndarray | list[np.ndarray], T: float, lam: float) -> np.ndarray:
        """The scaled unknowns; `xs` is one start state per segment, or one state for all."""
        xs = list(xs) if isinstance(xs, list) else [np.asarray(xs, float)] * self.m
        return np.concatenate([np.asarray(x, float) / self.sx for x in xs]
                              + [[T / self.T_ref], [lam / self.lam_scale]])

    def pack_orbit(self, x0: np.ndarray, T: float, lam: float) -> np.ndarray:
        """The unknowns of an orbit through `x0` with period `T`: the segments' start
        states by integrating from `x0` (RuntimeError where that fails)."""
        xs = [np.asarray(x0, float)]
        for j in range(self.m - 1):
            xf, zf = self.value_fn(xs[-1], T / self.m, self.params(lam), 0.0, self.zgs[j])
            xs.append(np.asarray(xf.full()).ravel())
        return self.pack(xs, T, lam)

    def hopf_tangent(self, v: np.ndarray, omega: float, T: float) -> np.ndarray:
        """The direction of the small cycles at a Hopf point in the unknowns: the segments'
        starts on ``Re(v exp(i omega t))`` (``v`` in nominal units, its phase turned so
        that real and imaginary parts are orthogonal and the real one the longer)."""
        vs = v / self.sx
        vs = vs * np.exp(-0.5j * np.angle(vs @ vs))
        if np.linalg.norm(vs.imag) > np.linalg.norm(vs.real):
            vs = vs * -1j
        t = np.zeros(self.n)
        for j in range(self.m):
            t[j * self.nx:(j + 1) * self.nx] = (vs * np.exp(1j * omega * T * j / self.m)).real
        return t / np.linalg.norm(t)

    def params(self, lam: float) -> np.ndarray:
        p = self.p.copy()
        p[self.k] = lam
        return p

    def rhs(self, x: np.ndarray, lam: float) -> np.ndarray:
        """The vector field at `x`."""
        with np.errstate(all="ignore"):
            return np.asarray(self.fns.rhs(0.0, x, self.params(lam), self.zg)[0]).ravel()

    def prepare(self, u_pred: np.ndarray) -> None:
        """The phase condition for the next corrector: the hyperplane through the
        predicted start state, normal to the vector field there (nominal units)."""
        x, _T, lam = self.unpack(u_pred)
        f = self.rhs(x, lam) / self.sx
        norm = float(np.linalg.norm(f))
        if norm > 0 and math.isfinite(norm):
            self.x_ref, self.normal = x.copy(), f / norm

    # ------------------------------------------------------------------ residual
    def evaluate(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, Any] | None:
        """Residual ``G(u)`` (``m n_x + 1``), its Jacobian ``(m n_x + 1, m n_x + 2)`` and
        the segments' monodromy matrices; None where an integration fails or the period is
        not positive."""
        _x, T, lam = self.unpack(u)
        if not (T > 0 and math.isfinite(T)) or not np.all(np.isfinite(u)):
            return None
        nx, sx, m = self.nx, self.sx, self.m
        X = self.segments(u)
        G = np.zeros(m * nx + 1)
        A = np.zeros((m * nx + 1, m * nx + 2))
        Ms = []
        for j in range(m):
            self.calls += 1
            try:
                with np.errstate(all="ignore"):
                    xf, zf, J = self.jac_fn(X[j], T / m, self.params(lam), 0.0, self.zgs[j])
            except RuntimeError:
                return None
            xf = np.asarray(xf.full()).ravel()
            J = np.asarray(J.full())
            if not (np.all(np.isfinite(xf)) and np.all(np.isfinite(J))):
                return None
            zf = np.asarray(zf.full()).ravel()
            k = (j + 1) % m
            if self.nz and np.all(np.isfinite(zf)):
                self.zgs[k] = zf
            rows = slice(j * nx, (j + 1) * nx)
            Ms.append(J[:, :nx])
            G[rows] = (xf - X[k]) / sx
            A[rows, j * nx:(j + 1) * nx] += (J[:, :nx] * sx[None, :]) / sx[:, None]
            A[rows, k * nx:(k + 1) * nx] -= np.eye(nx)
            A[rows, -2] = J[:, nx] * self.T_ref / (m * sx)
            A[rows, -1] = J[:, nx + 1] * self.lam_scale / sx
        self.zg = self.zgs[0]
        G[-1] = self.normal @ ((X[0] - self.x_ref) / sx)
        A[-1, :nx] = self.normal
        return G, A, Ms

    # ------------------------------------------------------------------ stability
    def analyse(self, u: np.ndarray, Ms: list[np.ndarray]) -> dict[str, Any]:
        """Multipliers (by decreasing modulus), stability and the test functions."""
        M = Ms[0]
        for Mj in Ms[1:]:
            M = Mj @ M
        mu = np.linalg.eigvals(M)
        mu = mu[np.argsort(-np.abs(mu), kind="stable")]
        other = nontrivial(mu)
        return {"multipliers": mu, "stable": bool(np.all(np.abs(other) < 1.0)),
                "tests": orbit_tests(mu)}

    def trajectory(self, u: np.ndarray) -> np.ndarray:
        """The states over one period, each segment integrated from its own start
        (``n_points / m`` points each), ``(m ceil(n_points / m) + 1, n_x)``."""
        _x, T, lam = self.unpack(u)
        m = self.m
        N = max(2, math.ceil(self.n_points / m))
        integ = self.fns.integrator(self.solver, np.arange(1, N + 1, dtype=float) / N,
                                    ("continuation_trajectory", N), self.opts)
        torn_ode = self.solver == "cvodes" and self.nz
        p = self.params(lam)
        rows = [self.segments(u)[0][None, :]]
        for j, x in enumerate(self.segments(u)):
            zg = self.zgs[j]
            pe = [p, [0.0, T / m], self.sx] + ([zg] if torn_ode else [])
            args: dict[str, Any] = {"x0": x / self.sx, "p": np.concatenate(pe)}
            if self.nz and not torn_ode:
                with np.errstate(all="ignore"):
                    z0 = np.asarray(self.fns.z_solver(zg, 0.0, x, p)).ravel()
                args["z0"] = z0 if np.all(np.isfinite(z0)) else zg
            rows.append((np.asarray(integ(**args)["xf"].full()) * self.sx[:, None]).T)
        return np.vstack(rows)

    def extremes(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Minimum and maximum of each state over the period (the sampled extreme refined
        by a parabola through it and its neighbours)."""
        X = self.trajectory(u)[:-1]  # periodic: the last point is the first one
        N = len(X)
        lo, hi = np.empty(self.nx), np.empty(self.nx)
        for i in range(self.nx):
            for sign, out in ((1.0, hi), (-1.0, lo)):
                y = sign * X[:, i]
                j = int(np.argmax(y))
                a, b, c = y[(j - 1) % N], y[j], y[(j + 1) % N]
                den = a - 2 * b + c
                peak = b - (a - c) ** 2 / (8 * den) if den < 0 else b
                out[i] = sign * peak
        return lo, hi

    def stop_reason(self, u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> str:
        """Why the branch ends at `u` ("" when it goes on)."""
        _x, T, lam = self.unpack(u)
        amp = float(np.max((hi - lo) / (2 * self.sx)))
        if amp < MIN_AMPLITUDE:
            return (f"the cycle shrank to an equilibrium at {lam:.6g} (amplitude "
                    f"{amp:.2g} in nominal units: a Hopf point)")
        if T > MAX_PERIOD_FACTOR * self.T_ref:
            return (f"the period grew to {T:.6g} at {lam:.6g} ({MAX_PERIOD_FACTOR:g} times "
                    "the first one: a homoclinic orbit or an equilibrium on the cycle)")
        return ""

    def finish(self, pt: Any) -> str:
        """Minimum and maximum over the period into ``pt.info`` of an accepted point; why
        the branch ends there ("" when it goes on)."""
        try:
            lo, hi = self.extremes(pt.u)
        except RuntimeError as err:
            pt.info["minimum"] = pt.info["maximum"] = np.full(self.nx, np.nan)
            return f"the integration over the period failed: {str(err).splitlines()[-1]}"
        pt.info["minimum"], pt.info["maximum"] = lo, hi
        return self.stop_reason(pt.u, lo, hi)


# ---------------------------------------------------------------------- equilibria
class EquilibriumSystem:
    """``G(u) = [ode / x_nominal; alg]`` at ``t = 0`` in ``u = [x / x_nominal, z,
    lambda / lambda_scale]`` with its Jacobian by CasADi's AD."""

    kind = "equilibrium"

    def __init__(self, P: DAEProblem, k: int, p: np.ndarray, lam_scale: float) -> None:
        self.P, self.k, self.p = P, k, np.array(p, float)
        self.nx, self.nz = P.n_x, P.n_z
        self.n = self.nx + self.nz + 1
        self.sx, self.lam_scale = P.x_nominal, float(lam_scale)
        cache = P._cache.setdefault("analysis_continuation", {})
        key = ("equilibrium", k)
        if key not in cache:
            G = ca.vertcat(P.ode, P.alg)
            G = ca.substitute(G, P.t, ca.SX(0.0)) if isinstance(G, ca.SX) else G
            w = ca.vertcat(P.x, P.z)
            cache[key] = ca.Function("acausal_continuation_equilibrium", [P.x, P.z, P.p],
                                     [G, ca.jacobian(G, w), ca.jacobian(G, P.p[k])])
        self.fn = cache[key]
        self.rs = np.concatenate([1.0 / self.sx, np.ones(self.nz)])
        self.ws = np.concatenate([self.sx, np.ones(self.nz)])

    def unpack(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        return (u[:self.nx] * self.sx, u[self.nx:self.nx + self.nz],
                float(u[-1]) * self.lam_scale)

    def pack(self, x: np.ndarray, z: np.ndarray, lam: float) -> np.ndarray:
        return np.concatenate([np.asarray(x, float) / self.sx, np.asarray(z, float),
                               [lam / self.lam_scale]])

    def params(self, lam: float) -> np.ndarray:
        p = self.p.copy()
        p[self.k] = lam
        return p

    def prepare(self, u_pred: np.ndarray) -> None:
        return None

    def evaluate(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, Any] | None:
        x, z, lam = self.unpack(u)
        with np.errstate(all="ignore"):
            G, Jw, Jl = (np.asarray(m.full()) for m in self.fn(x, z, self.params(lam)))
        G = G.ravel()
        J = np.hstack([Jw * self.ws[None, :], Jl * self.lam_scale]) * self.rs[:, None]
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(J))):
            return None
        return G * self.rs, J, Jw

    def ode_jacobian(self, Jw: np.ndarray) -> np.ndarray:
        nx = self.nx
        A = Jw[:nx, :nx]
        if self.nz:
            A = A - Jw[:nx, nx:] @ np.linalg.solve(Jw[nx:, nx:], Jw[nx:, :nx])
        return A

    def analyse(self, u: np.ndarray, Jw: np.ndarray) -> dict[str, Any]:
        """Eigenvalues of the ODE Jacobian, stability and the Hopf test function."""
        try:
            ev = np.linalg.eigvals(self.ode_jacobian(Jw))
        except np.linalg.LinAlgError:
            ev = np.full(self.nx, np.nan + 0j)
        ev = ev[np.argsort(-ev.real, kind="stable")]
        return {"eigenvalues": ev, "stable": bool(np.all(ev.real < 0)),
                "tests": {"hopf": hopf_test(ev)}}


# ---------------------------------------------------------------------- the engine
@dataclass
class Point:
    u: np.ndarray
    t: np.ndarray
    data: Any
    info: dict[str, Any]


def tangent(J: np.ndarray, orient: np.ndarray) -> np.ndarray:
    """The unit tangent ``G_u t = 0`` with ``orient . t > 0``."""
    e = np.zeros(J.shape[0] + 1)
    e[-1] = 1.0
    t = np.linalg.solve(np.vstack([J, orient]), e)
    return t / np.linalg.norm(t)


def correct(system: Any, u_pred: np.ndarray, t: np.ndarray, tol: float,
            max_iter: int = MAX_CORRECTOR) -> tuple[np.ndarray, np.ndarray, Any, int] | None:
    """Newton on ``[G(u); t . (u - u_pred)] = 0`` from `u_pred` (None: no convergence in
    `max_iter` iterations, an evaluation failed or the matrix is singular)."""
    system.prepare(u_pred)
    u = u_pred.copy()
    for it in range(max_iter + 1):
        ev = system.evaluate(u)
        if ev is None:
            return None
        G, J, data = ev
        r = np.append(G, t @ (u - u_pred))
        if float(np.max(np.abs(r))) <= tol:
            return u, J, data, it
        if it == max_iter:
            return None
        try:
            du = np.linalg.solve(np.vstack([J, t]), -r)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(du)):
            return None
        u = u + du
    return None


def _locate(system: Any, a: Point, b: Point, tau: Any, tol: float) -> tuple[Point, bool]:
    """The point between `a` and `b` where ``tau(point)`` vanishes (Illinois secant on the
    arclength from `a`); `b` and False when it does not converge."""
    sb = float(a.t @ (b.u - a.u))
    flo, fhi = tau(a), tau(b)
    if not (flo * fhi < 0) or not sb > 0:  # also NaN
        return b, False
    lo, hi, side, best = 0.0, sb, 0, None
    for _ in range(60):
        s = (lo * fhi - hi * flo) / (fhi - flo)
        if not lo < s < hi:
            s = 0.5 * (lo + hi)
        res = correct(system, a.u + s * a.t, a.t, tol)
        if res is None:
            return (best or b), False
        u, J, data, _ = res
        pt = Point(u, tangent(J, a.t), data, system.analyse(u, data))
        f = tau(pt)
        best = pt
        if f == 0 or hi - lo <= 1e-10 * max(1.0, sb):
            return pt, True
        if f * flo > 0:
            lo, flo = s, f
            if side == -1:
                fhi /= 2
            side = -1
        else:
            hi, fhi = s, f
            if side == 1:
                flo /= 2
            side = 1
        if hi - lo <= 1e-10 * max(1.0, sb) or abs(f) <= 1e-13:
            return pt, True
    return best, True


@dataclass
class _Run:
    points: list[Point]
    special: list[tuple[str, Point, bool]]
    message: str
    steps: int


def follow(system: Any, start: Point | None, u0: np.ndarray, t0: np.ndarray, keep: bool, *,
            bounds: tuple[float, float], step: float, min_step: float, max_step: float,
            max_steps: int, tol: float, progress: bool, label: str,
            describe: Any) -> _Run:
    """Pseudo-arclength steps from ``u0`` along ``t0`` until the parameter leaves `bounds`
    (scaled), `max_steps` steps, or the step size falls below `min_step`. `start` is the
    solution at ``u0`` (None: ``u0`` is no solution, as at a Hopf point); `keep` says
    whether it is the run's first point (a second direction from the same start does not
    repeat it, but detects crossings from it)."""
    fold_kind = "fold" if system.kind == "equilibrium" else "fold_of_cycles"
    points = [start] if start is not None and keep else []
    last = start
    special: list[tuple[str, Point, bool]] = []
    u, t, h = u0, t0, step
    message, n = f"max_steps ({max_steps}) reached", 0
    lo_b, hi_b = bounds
    while n < max_steps:
        res = correct(system, u + h * t, t, tol)
        new = None
        if res is not None:
            un, J, data, its = res
            try:
                tn = tangent(J, t)
            except np.linalg.LinAlgError:
                tn = None
            if tn is not None and np.all(np.isfinite(tn)) and \
                    float(np.clip(tn @ t, -1, 1)) >= math.cos(MAX_TURN):
                new = Point(un, tn, data, system.analyse(un, data))
        if new is None:
            h /= 2
            if h < min_step:
                message = (f"the corrector fails with the step below min_step at "
                           f"{describe(u)} (a singular point or the end of the branch)")
                break
            continue
        n += 1
        stop = system.finish(new) if hasattr(system, "finish") else ""
        if stop:
            message = stop
            break
        lam_new = float(new.u[-1])
        outside = not lo_b <= lam_new <= hi_b
        if outside and last is None:  # the first cycle from a Hopf point
            message = f"the first point lies outside the range, at {describe(new.u)}"
            break
        if outside:
            bound = hi_b if lam_new > hi_b else lo_b
            prev = last
            frac = (bound - prev.u[-1]) / (lam_new - prev.u[-1])
            guess = prev.u + frac * (new.u - prev.u)
            e = np.zeros_like(guess)
            e[-1] = 1.0
            guess[-1] = bound
            end = correct(system, guess, e, tol)
            if end is not None:
                ue, Je, de, _ = end
                new = Point(ue, tangent(Je, new.t), de, system.analyse(ue, de))
                if hasattr(system, "finish"):
                    system.finish(new)
        if last is not None:
            prev = last
            if np.sign(prev.t[-1]) != np.sign(new.t[-1]) and prev.t[-1] != 0 and \
                    max(abs(prev.t[-1]), abs(new.t[-1])) > FOLD_TOL:
                pt, ok = _locate(system, prev, new, lambda q: q.t[-1], tol)
                special.append((fold_kind, pt, ok))
            for kind, (count, _tau) in new.info["tests"].items():
                if count != prev.info["tests"][kind][0]:
                    pt, ok = _locate(system, prev, new,
                                     lambda q, kind=kind: q.info["tests"][kind][1], tol)
                    if ok:  # not located: no crossing (a pair turned real, a neutral saddle)
                        special.append((kind, pt, ok))
        points.append(new)
        last = new
        u, t = new.u, new.t
        if progress:
            print(f"continuation {label}: step {n}: {describe(new.u)}, "
                  f"{'stable' if new.info['stable'] else 'unstable'}, step size {h:.3g}",
                  flush=True)
        if outside:
            message = f"reached the end of the range at {describe(new.u)}"
            break
        h = min(h * 1.5, max_step) if its <= 3 else max(h * 0.6, min_step)
    special = [s for s in special if lo_b - 1e-12 <= s[1].u[-1] <= hi_b + 1e-12]
    return _Run(points, special, message, n)
