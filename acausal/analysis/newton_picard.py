"""Newton-Picard on the Poincaré return map: periodic orbits of large, strongly attracting
cycles (``periodic_orbit(..., method="newton_picard")``).

A return map ``u -> P(u)`` takes a point on a section ``c(u) = 0`` (crossed in the upward
direction, ``c`` increasing) to the next upward crossing, and gives the return time
``T(u)``. A periodic orbit is a fixed point ``P(u) = u``; its period is ``T(u)``. Unlike the
flow over a fixed time, the return map has no phase to drift: a point late or early on the
cycle returns to the same section. The eigenvalues of ``dP/du`` are the nontrivial Floquet
multipliers and one zero (the direction across the section).

For an attracting cycle most multipliers are small: plain returns (Picard steps
``u <- P(u)``) contract those directions by themselves. Newton-Picard (after Lust, Roose,
Spence & Champneys, "An adaptive Newton-Picard algorithm with subspace iteration for
computing periodic solutions", SIAM J. Sci. Comput. 19, 1998) splits the state space into
the span of ``V``, an orthonormal basis of the few dominant directions (found by subspace
iteration, ``V <- orth(dP V)``), and its orthogonal complement:

* in the complement, one Picard step, ``dq = Q r`` with ``r = P(u) - u``,
  ``Q = I - V V^T``;
* in the subspace, Newton: ``(S - I) dp = -V^T r - V^T dP dq`` with ``S = V^T dP V``, whose
  eigenvalues (Ritz values) approximate the dominant multipliers.

``dP V`` and ``dP dq`` are directional derivatives by forward differences of the return map
(``n_subspace + 1`` extra returns per iteration): for a model with 80 states that is a few
integrations instead of the 80 sensitivity directions of the full monodromy matrix.

Everything here is in nominal units ``u = x / x_nominal``; this module only needs a
callable return map, so it depends on nothing else of the package.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ReturnPoint", "NewtonPicardResult", "newton_picard", "NO_RETURN"]

#: Message of a return map that found no crossing (a ValueError raised by the map).
NO_RETURN = "no return to the section"


@dataclass
class ReturnPoint:
    """One evaluation of the return map: the next crossing ``u`` (nominal units), the time
    ``T`` it took, and whatever the map wants to keep (the algebraic variables there)."""

    u: np.ndarray
    T: float
    extra: object = None


@dataclass
class NewtonPicardResult:
    """The fixed point and what it cost.

    ``u`` is the point on the section, ``T`` the return time (the period), ``ritz`` the
    eigenvalues of ``S`` (the dominant nontrivial Floquet multipliers, by decreasing
    modulus), ``V`` the subspace basis and ``S`` the return map's Jacobian in it.
    ``history`` is the residual ``max |P(u) - u|`` at each iterate, ``returns`` the number
    of return-map evaluations.
    """

    u: np.ndarray
    T: float
    extra: object
    residual: float
    ritz: np.ndarray
    V: np.ndarray
    S: np.ndarray
    iterations: int
    returns: int
    history: list[float] = field(default_factory=list)
    steps: list[str] = field(default_factory=list)


class NewtonPicardFailure(Exception):
    """Raised by :func:`newton_picard` with the last iterate; the caller turns it into an
    OrbitError with the model's name."""

    def __init__(self, text: str, residual: float, T: float, iterations: int) -> None:
        self.residual, self.T, self.iterations = residual, T, iterations
        super().__init__(text)


def _orth(W: np.ndarray) -> np.ndarray:
    q, _r = np.linalg.qr(W)
    return q


def _ritz(S: np.ndarray) -> np.ndarray:
    mu = np.linalg.eigvals(S)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def newton_picard(P: Callable[[np.ndarray], ReturnPoint], u0: np.ndarray, *,
                  n_subspace: int = 4, max_subspace: int = 8, rho: float = 0.5,
                  tol: float = 1e-6, max_iter: int = 30, warmup: int = 2,
                  fd_step: float = 1e-4, ritz_tol: float = 1e-3, max_ritz_iter: int = 8,
                  seed: int = 0, progress: Callable[[int, float, float, str], None] | None
                  = None) -> NewtonPicardResult:
    """The fixed point of the return map `P` by Newton-Picard.

    Parameters
    ----------
    P : callable
        ``u -> ReturnPoint`` (nominal units); raises ValueError (or RuntimeError) where
        no return is found or an integration fails.
    u0 : numpy.ndarray
        The start point (nominal units; on or near the section: its first return is).
    n_subspace, max_subspace : int
        Dimension of the Newton subspace at the start (capped at ``len(u) - 1``), and the
        most it grows to: where the residual's part outside the subspace shrinks by less
        than the factor `rho` in an iteration, a multiplier above `rho` is missing from
        the subspace and that part is added to the basis (the adaptive subspace of Lust
        et al.: the plain returns then converge at least at the rate `rho`).
    tol : float
        Accepted residual ``max |P(u) - u|``.
    warmup : int
        Subspace iterations at the start point before the first Newton step (and, where a
        step finds no decrease, two more at that point before it is retried).
    fd_step : float
        Step of the forward differences, in nominal units (the directions are unit vectors).
    ritz_tol, max_ritz_iter : float, int
        At the solution, further subspace iterations (central differences) until the Ritz
        values change by less than `ritz_tol` (relative to the largest), at most
        `max_ritz_iter`.
    progress : callable, optional
        Called as ``progress(iteration, residual, T, step kind)``.
    """
    u = np.asarray(u0, float)
    n = u.size
    p = max(1, min(int(n_subspace), n - 1)) if n > 1 else 1
    rng = np.random.default_rng(seed)
    V = _orth(rng.standard_normal((n, p)))
    count = [0]

    def call(x: np.ndarray) -> ReturnPoint:
        count[0] += 1
        return P(x)

    def derivatives(base: ReturnPoint, u0: np.ndarray, D: np.ndarray,
                    central: bool = False) -> np.ndarray:
        """``dP D`` by forward (or central) differences, columns of `D` of any length."""
        out = np.zeros_like(D)
        for j in range(D.shape[1]):
            norm = float(np.linalg.norm(D[:, j]))
            if norm == 0.0:
                continue
            d = fd_step * D[:, j] / norm
            y = call(u0 + d)
            if central:
                out[:, j] = (y.u - call(u0 - d).u) * (norm / (2 * fd_step))
            else:
                out[:, j] = (y.u - base.u) * (norm / fd_step)
        return out

    def attempt(cur: ReturnPoint, u: np.ndarray, r: np.ndarray, norm: float,
                V: np.ndarray) -> tuple[tuple | None, np.ndarray | None]:
        """The damped Newton-Picard step in the subspace `V` (None: no decrease)."""
        try:
            W = derivatives(cur, u, V)
            S = V.T @ W
            dq = r - V @ (V.T @ r)
            rhs = -V.T @ r
            if np.linalg.norm(dq) > 0:
                rhs -= V.T @ derivatives(cur, u, dq[:, None])[:, 0]
            dp = np.linalg.solve(S - np.eye(V.shape[1]), rhs)
        except (ValueError, RuntimeError, np.linalg.LinAlgError):
            return None, None
        if not np.all(np.isfinite(dp)):
            return None, W
        step = dq + V @ dp
        lam = 1.0
        while lam >= 1.0 / 16:
            try:
                trial_u = u + lam * step
                trial = call(trial_u)
            except (ValueError, RuntimeError):
                trial = None
            if trial is not None and np.max(np.abs(trial.u - trial_u)) < norm:
                return (trial_u, trial, "newton-picard" if lam == 1 else
                        f"newton-picard x{lam:g}"), W
            lam /= 2
        return None, W

    cur = call(u)  # the first return from the start point itself
    for _ in range(warmup):  # subspace iterations before the first Newton step
        V = _orth(derivatives(cur, u, V))
    history: list[float] = []
    steps: list[str] = []
    S = np.zeros((p, p))
    p_max = min(n - 1, max(p, int(max_subspace))) if n > 1 else 1
    q_prev: float | None = None
    k = 0
    while True:
        r = cur.u - u
        norm = float(np.max(np.abs(r)))
        history.append(norm)
        if progress is not None:
            progress(k, norm, cur.T, steps[-1] if steps else "start")
        if norm <= tol:
            break
        if k >= max_iter:
            raise NewtonPicardFailure(f"no convergence in {max_iter} iterations", norm,
                                      cur.T, k)
        k += 1

        accepted, W = attempt(cur, u, r, norm, V)
        if accepted is None and W is not None:
            # the subspace may not have converged to the dominant directions yet (an
            # unstable multiplier among several close to 1): iterate it here and retry
            for _ in range(2):
                V = _orth(derivatives(cur, u, V))
            accepted, W = attempt(cur, u, r, norm, V)
            if accepted is not None:
                accepted = (*accepted[:2], accepted[2] + " (subspace renewed)")
        if accepted is None:  # a plain return: contracts an attracting cycle
            try:
                nxt = call(cur.u)
            except (ValueError, RuntimeError) as err:
                raise NewtonPicardFailure(f"the return map failed: {err}", norm, cur.T,
                                          k) from None
            accepted = (cur.u, nxt, "picard")
        u, cur, kind = accepted
        steps.append(kind)
        if W is not None:
            V = _orth(W)
        # adaptive subspace: where the complement contracts slower than `rho`, a dominant
        # direction is missing; add the new complement residual to the basis
        r_new = cur.u - u
        q_new = r_new - V @ (V.T @ r_new)
        q_norm = float(np.linalg.norm(q_new))
        if (q_prev is not None and q_norm > rho * q_prev and V.shape[1] < p_max
                and q_norm > tol):
            V = _orth(np.column_stack([V, q_new / q_norm]))
            steps[-1] += f" (subspace {V.shape[1]})"
        q_prev = q_norm

    # converge the Ritz values: subspace iterations at the solution
    ritz = None
    for i in range(max(1, max_ritz_iter)):
        W = derivatives(cur, u, V, central=True)
        S = V.T @ W
        new = _ritz(S)
        done = ritz is not None and (np.max(np.abs(new - ritz))
                                     <= ritz_tol * max(1e-12, float(np.max(np.abs(new)))))
        ritz = new
        if done or i == max(1, max_ritz_iter) - 1:
            break
        V = _orth(W)
    return NewtonPicardResult(u=u, T=float(cur.T), extra=cur.extra, residual=history[-1],
                              ritz=ritz, V=V, S=S, iterations=k, returns=count[0],
                              history=history, steps=steps)


class ReturnMap:
    """The Poincaré return map of a model's flow to the section ``c(u) = 0``, crossed
    upwards (``c`` increasing).

    `flow` is the shooting flow of :mod:`acausal.analysis.orbits` (duck-typed: ``fns``,
    ``solver``, ``opts``, ``p``, ``scale``, ``value_fn``, ``rhs``); `section` has
    ``value(x)`` and ``grad`` (nominal units). From a point the map integrates in chunks of
    ``chunk`` output intervals of ``T / n_grid`` (T the last return time) until the
    section is crossed upwards after at least ``min_fraction * T``, then finds the
    crossing time by Newton's method on ``c`` with short integrations from the last grid
    point before it (``dc/dt = grad . f / scale``), to ``1e-12`` in ``c``.
    """

    def __init__(self, flow: object, section: object, T_guess: float, zg: np.ndarray, *,
                 n_grid: int = 200, chunk: int = 25, min_fraction: float = 0.4,
                 max_fraction: float = 3.0) -> None:
        self.flow, self.section = flow, section
        self.T, self.zg = float(T_guess), np.asarray(zg, float)
        self.n_grid, self.chunk = int(n_grid), int(chunk)
        self.min_fraction, self.max_fraction = min_fraction, max_fraction
        self.integrations = 0

    def _grid_chunk(self, x: np.ndarray, zg: np.ndarray, dt: float, c: int
                    ) -> np.ndarray:
        """The states at ``dt, 2 dt, ..., c dt`` from `x` (rows)."""
        flow = self.flow
        fns = flow.fns
        torn_ode = flow.solver == "cvodes" and fns.nz > 0
        integ = fns.integrator(flow.solver, np.arange(1, c + 1, dtype=float),
                               ("orbit", c), flow.opts)
        pe = [flow.p, [0.0, dt], flow.scale] + ([zg] if torn_ode else [])
        args: dict = {"x0": x / flow.scale, "p": np.concatenate(pe)}
        if fns.nz and not torn_ode:
            args["z0"] = zg
        self.integrations += 1
        with np.errstate(all="ignore"):
            out = integ(**args)["xf"].full()
        return (np.asarray(out) * flow.scale[:, None]).T

    def _z(self, x: np.ndarray, zg: np.ndarray) -> np.ndarray:
        fns = self.flow.fns
        if not fns.nz:
            return zg
        with np.errstate(all="ignore"):
            z = np.asarray(fns.z_solver(zg, 0.0, x, self.flow.p)).ravel()
        return z if np.all(np.isfinite(z)) else zg

    def _c(self, x: np.ndarray) -> float:
        return self.section.value(x)

    def __call__(self, u: np.ndarray) -> ReturnPoint:
        flow = self.flow
        x = np.asarray(u, float) * flow.scale
        zg = self._z(x, self.zg)
        dt = self.T / self.n_grid
        t, c_prev = 0.0, self._c(x)
        while t < self.max_fraction * self.T:
            rows = self._grid_chunk(x, zg, dt, self.chunk)
            if not np.all(np.isfinite(rows)):
                raise ValueError(f"{NO_RETURN}: the integration failed at t = {t:.6g}")
            cs = np.array([self._c(r) for r in rows])
            prev = np.concatenate([[c_prev], cs[:-1]])
            times = t + dt * np.arange(1, len(rows) + 1)
            hits = np.nonzero((prev < 0.0) & (cs >= 0.0)
                              & (times - dt >= self.min_fraction * self.T))[0]
            if hits.size:
                j = int(hits[0])
                base = x if j == 0 else rows[j - 1]
                t_base = t + j * dt
                zb = self._z(base, zg)
                return self._refine(base, zb, t_base, dt, prev[j], cs[j])
            x, zg, t, c_prev = rows[-1], self._z(rows[-1], zg), times[-1], cs[-1]
        raise ValueError(f"{NO_RETURN} within {self.max_fraction:g} times the last "
                         f"return time {self.T:.6g}")

    def _refine(self, x: np.ndarray, zg: np.ndarray, t0: float, dt: float, c0: float,
                c1: float) -> ReturnPoint:
        """The crossing between `x` (time `t0`, ``c = c0 < 0``) and ``t0 + dt``."""
        flow, sec = self.flow, self.section
        tau = dt * c0 / (c0 - c1)
        lo, hi = 0.0, dt
        xe, ze = x, zg
        for _ in range(12):
            with np.errstate(all="ignore"):
                xf, zf = flow.value_fn(x, tau, flow.p, zg)
            self.integrations += 1
            xe, ze = np.asarray(xf.full()).ravel(), np.asarray(zf.full()).ravel()
            c = self._c(xe)
            if c < 0:
                lo = tau
            else:
                hi = tau
            rate = float(sec.grad @ (flow.rhs(xe, ze) / flow.scale))
            if abs(c) <= 1e-12:
                break
            new = tau - c / rate if rate > 0 and np.isfinite(rate) else np.nan
            if not lo < new < hi:
                new = 0.5 * (lo + hi)
            if abs(new - tau) <= 1e-14 * max(1.0, self.T):
                tau = new
                break
            tau = new
        if not np.all(np.isfinite(ze)):
            ze = zg
        T = t0 + tau
        self.T, self.zg = T, ze
        return ReturnPoint(xe / flow.scale, T, ze)
