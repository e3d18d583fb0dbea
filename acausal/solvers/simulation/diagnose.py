"""What a failed simulation points at, and how the runners report a failure.

The runners raise :class:`Failure` (a solver stopped: where, and what it said) or
:class:`Guard` (a wall-time or step limit stopped the run); the driver turns them into
:class:`~acausal.errors.SolverError` or :class:`~acausal.errors.EvaluationError` with the
findings of :func:`diagnose`: suspect states, torn blocks without solution or with a
singular Jacobian (:func:`singular_blocks`) and their residual equations, outputs that
turn NaN. :func:`flag_message` says what a SUNDIALS return flag means for a modeller, and
:func:`check_start` rejects a model that is NaN at its initial point before any
integrator is built.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.errors import EvaluationError
from acausal.solvers.initialization import nonfinite_outputs

if TYPE_CHECKING:
    from acausal.problem import DAEProblem
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["Failure", "Guard", "nan_caused", "flag_message", "check_start", "Diagnosis",
           "singular_blocks", "diagnose"]


# What SUNDIALS return flags mean for a modeller.
_FLAG_HINTS = {
    "TOO_MUCH_WORK": "too many internal steps within one output interval (max_steps); the "
                     "solution may be blowing up, or the problem is very stiff",
    "TOO_MUCH_ACC": "the requested accuracy cannot be reached (tolerances too tight)",
    "ERR_FAIL": "the error test failed repeatedly: step size became too small (blow-up, "
                "discontinuity or singularity)",
    "ERR_FAILURE": "the error test failed repeatedly: step size became too small (blow-up, "
                   "discontinuity or singularity)",
    "CONV_FAIL": "the Newton iteration failed repeatedly (singular or badly scaled Jacobian, "
                 "or a torn block that does not converge)",
    "CONV_FAILURE": "the Newton iteration failed repeatedly (singular or badly scaled "
                    "Jacobian, or a torn block that does not converge)",
    "REP_RES_ERR": "the residual evaluation failed repeatedly (NaN or infinity)",
    "REP_RHSFUNC_ERR": "the right-hand side failed repeatedly (NaN or infinity)",
    "REPTD_RHSFUNC_ERR": "the right-hand side failed repeatedly (NaN, infinity or a torn "
                         "block without solution)",
    "RHSFUNC_FAIL": "the right-hand side failed (NaN, infinity or a torn block that does not "
                    "converge)",
    "RES_FAIL": "the residual failed (NaN, infinity)",
    "LSETUP_FAIL": "the linear solver setup failed (singular, NaN or infinite Jacobian)",
    "LSOLVE_FAIL": "the linear solve failed (singular, NaN or infinite Jacobian)",
    "FIRST_RES_FAIL": "the first residual evaluation failed",
    "FIRST_RHSFUNC_ERR": "the first right-hand side evaluation failed",
}


def flag_message(text: str) -> str:
    """The SUNDIALS return flag quoted in a CasADi error `text`, with its meaning for a
    modeller (:data:`_FLAG_HINTS`); the last line of `text` when it quotes no flag."""
    m = re.search(r'returned "([A-Z_0-9]+)"', text)
    if not m:
        lines = [ln for ln in text.strip().splitlines() if ln.strip()]
        return lines[-1] if lines else text
    flag = m.group(1)
    for key in sorted(_FLAG_HINTS, key=len, reverse=True):  # FIRST_RES_FAIL before RES_FAIL
        if flag.endswith(key):
            return f"{flag}: {_FLAG_HINTS[key]}"
    return flag


def check_start(fns: ProblemFunctions, t0: float, x0: np.ndarray, z0: np.ndarray,
                p: np.ndarray) -> None:
    """EvaluationError naming the non-finite outputs if the model is NaN at the start."""
    ode, alg = np.empty(fns.nx), np.empty(fns.nz)
    args = [np.array([t0], float), np.ascontiguousarray(x0, float),
            np.ascontiguousarray(z0, float), np.ascontiguousarray(p, float)]
    buf, evaluate = fns.dae.buffer()  # no DM round trip: this runs on every simulate()
    for k, a in enumerate(args):
        if a.size:
            buf.set_arg(k, memoryview(a))
    for k, r in enumerate((ode, alg)):
        if r.size:
            buf.set_res(k, memoryview(r))
    with np.errstate(all="ignore"):
        evaluate()
    if np.all(np.isfinite(ode)) and np.all(np.isfinite(alg)):
        return
    P = fns.problem
    bad = nonfinite_outputs(P, t0, x0, z0, p)
    eqs = ([f"der({P.x_names[i]})" for i in np.flatnonzero(~np.isfinite(ode))]
           + [P.residual_names[i] for i in np.flatnonzero(~np.isfinite(alg))])
    raise EvaluationError(
        f"{P.name}: NaN or infinite values at the initial point t = {t0:g} in "
        f"{', '.join(bad) or ', '.join(eqs)}", time=t0, variables=bad, equations=eqs)


@dataclass
class Diagnosis:
    """What a failed run points at: suspects, torn blocks (with their tearing variables,
    residual equations, and whether their Jacobian is singular), outputs that become NaN."""

    variables: list[str]
    blocks: dict[str, list[str]]
    nan_outputs: list[str]
    equations: list[str]
    singular: list[str]

    @property
    def block(self) -> str:
        """The descriptions of the torn blocks, ``; ``-separated."""
        return "; ".join(self.blocks)

    def block_text(self, t: float) -> str:
        """The torn blocks for a message: descriptions, singularity, residual equations."""
        if not self.blocks:
            return ""
        parts = []
        for desc, tearing in self.blocks.items():
            if desc in self.singular:
                desc += (f" (its Jacobian with respect to {', '.join(tearing)} is singular "
                         f"at t = {t:.6g})")
            parts.append(desc)
        shown = self.equations[:_MAX_EQUATIONS_SHOWN]
        more = len(self.equations) - len(shown)
        return (f"; torn block: {'; '.join(parts)}; residual equations: {'; '.join(shown)}"
                + (f" and {more} more" if more > 0 else ""))


_MAX_EQUATIONS_SHOWN = 6


def _block_of(P: DAEProblem, name: str) -> str:
    """Description of the torn block that solves algebraic variable `name`."""
    return P.block_of_z.get(name, f"algebraic system of {name}")


def singular_blocks(fns: ProblemFunctions, t: float, x: np.ndarray, z: np.ndarray,
                    p: np.ndarray) -> list[str]:
    """Tearing variables of the torn blocks whose Jacobian ``d residuals / d tearing
    variables`` is singular (or not finite) at one point.

    The code generator lists a block's residuals at the positions of its tearing
    variables, so a block is the square sub-matrix on the indices of its variables.
    """
    P = fns.problem
    if not P.n_z:
        return []
    try:
        with np.errstate(all="ignore"):
            J = np.asarray(fns.alg_jac_z(z, t, x, p).full(), float)
    except RuntimeError:
        return []
    groups: dict[str, list[int]] = {}
    for j, n in enumerate(P.z_names):
        groups.setdefault(_block_of(P, n), []).append(j)
    bad: list[str] = []
    for idx in groups.values():
        sub = J[np.ix_(idx, idx)]
        if np.all(np.isfinite(sub)):
            sv = np.linalg.svd(sub, compute_uv=False)
            if sv[-1] > 1e-12 * sv[0] and sv[0] > 0:
                continue
        bad += [P.z_names[j] for j in idx]
    return bad


def _values(f: Any, n: int, *args: Any) -> np.ndarray:
    """``f(*args)`` as a flat array, NaN (length `n`) where the CasADi evaluation fails: a
    rootfinder whose linear solver meets a singular matrix raises instead of returning.
    The diagnosis of a failure must not fail itself."""
    try:
        with np.errstate(all="ignore"):
            return np.asarray(f(*args), float).ravel()
    except RuntimeError:
        return np.full(n, np.nan)


def diagnose(fns: ProblemFunctions, t_last: float, x: np.ndarray, z: np.ndarray | None,
             p: np.ndarray, probes: tuple[float, ...], torn: bool) -> Diagnosis:
    """Look at the model around a failure.

    Suspect states: the NaN ones, else the three largest relative to their start values,
    at the last stored point ``(t_last, x, z)``. The state is then extrapolated linearly
    (``x + (t - t_last) der(x)``) to each probe time (the time reached, where the failing
    step aimed, the next output time): if the torn blocks have no solution there, their
    residual rows name the tearing variables (the code generator lists a block's residuals
    at the positions of its tearing variables) and so the blocks; otherwise the outputs
    that are NaN there are the variables that broke the evaluation. If a rootfinder
    reported the failure (`torn`) but no row can be blamed, every torn block is listed.
    """
    P = fns.problem
    suspects: list[str] = [P.x_names[i] for i in np.flatnonzero(~np.isfinite(x))]
    if not suspects and P.n_x:
        scale = np.maximum(np.abs(P.x_start), 1.0)
        order = np.argsort(-np.abs(x) / scale, kind="stable")
        suspects = [P.x_names[i] for i in order[:3]]
    xs = np.where(np.isfinite(x), x, P.x_start)
    nz = P.n_z
    if nz:
        zl = z if z is not None and np.all(np.isfinite(z)) else \
            _values(fns.z_solver, nz, P.z_start, t_last, xs, p)
        if not np.all(np.isfinite(zl)):
            zl = P.z_start.copy()
    else:
        zl = np.zeros(0)
    xdot = _values(lambda *a: fns.dae(*a)[0], P.n_x, t_last, xs, zl, p)
    if not np.all(np.isfinite(xdot)):
        xdot = np.zeros_like(xs)
    bad_z: list[str] = []
    nan_outputs: list[str] = []
    names = list(P.outputs)
    out_all = fns.outputs_all() if names else None
    for t in sorted({float(tp) for tp in probes if tp >= t_last}):
        xe = xs + (t - t_last) * xdot
        if nz:
            ze = _values(fns.z_solver, nz, zl, t, xe, p)
            if not np.all(np.isfinite(ze)):
                zi = _values(fns._rootfinder, nz, zl, t, xe, p)
                r = _values(fns.alg_of_z, nz, zi, t, xe, p)
                with np.errstate(invalid="ignore"):
                    rows = np.flatnonzero(~(np.abs(r) <= 1e-6 * (1 + np.abs(zi))))
                bad_z = [P.z_names[j] for j in (rows if rows.size else range(nz))]
                break
        else:
            ze = np.zeros(0)
        if out_all is not None:
            vals = _values(out_all, len(names), t, xe, ze, p)
            nan_outputs = [names[i] for i in np.flatnonzero(~np.isfinite(vals))]
            if nan_outputs:
                break
    # A torn block that is singular where the run stopped: the Newton iteration (IDAS,
    # CVODES) or the implicit-function derivative (the Jacobians of the ODE form) fails.
    singular = singular_blocks(fns, t_last, xs, zl, p) if P.n_z and not nan_outputs else []
    if not bad_z:
        bad_z = singular or (list(P.z_names) if torn else [])
    block_of = {n: _block_of(P, n) for n in P.z_names}
    blocks: dict[str, list[str]] = {}
    for n in bad_z:
        blocks.setdefault(block_of[n], [])
    for n in P.z_names:
        if block_of[n] in blocks:
            blocks[block_of[n]].append(n)
    equations = [P.residual_names[j] for j, n in enumerate(P.z_names) if block_of[n] in blocks]
    singular_descs = list(dict.fromkeys(block_of[n] for n in singular if n in bad_z))
    return Diagnosis(suspects + [n for n in bad_z if n not in suspects], blocks,
                     nan_outputs, equations, singular_descs)


class Guard(Exception):
    """Internal: a wall-time or step guard stopped the run."""

    def __init__(self, message: str, t: float) -> None:
        super().__init__(message)
        self.t = t


class Failure(Exception):
    """Internal: solver failure with what is known; turned into SolverError by simulate.

    `t_trial` is where the failing step was heading, `torn` whether a rootfinder (torn
    block) reported the failure.
    """

    def __init__(self, t: float, message: str, *, t_trial: float | None = None,
                 torn: bool = False) -> None:
        super().__init__(message)
        self.t = t
        self.t_trial = t if t_trial is None else t_trial
        self.torn = torn
        self.nan = nan_caused(message)


_NAN_MARKERS = ("RES_ERR", "RES_FAIL", "RHSFUNC", "LSETUP_FAIL", "infs or NaNs", "NaN",
                "not finite")


def nan_caused(message: str) -> bool:
    """Whether a solver message says that an evaluation produced NaN or infinity."""
    return any(m in message for m in _NAN_MARKERS)
