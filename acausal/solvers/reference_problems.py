"""Reference problems: small hand-written :class:`~acausal.problem.DAEProblem` s with known
solutions.

They are what the compiler's code generator would produce for tiny models, written
directly in CasADi SX: used by the solver tests and benchmarks, and as reference points for
checking generated problems. Each docstring gives the analytic solution where there is one.
They exercise the solvers without the compiler; example models of the language are in
:mod:`acausal.library.demos` and example scripts in ``examples/``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from acausal.problem import DAEProblem

__all__ = ["rc_circuit", "mass_spring_damper", "pendulum", "blow_up", "spring_chain",
           "nan_at_start", "algebraic_only"]

_E = ca.SX(0, 1)


def rc_circuit(algebraic_current: bool = False, *, V: float = 1.0, R: float = 2.0,
               C: float = 0.5, v0: float = 0.0, fixed: bool = True) -> DAEProblem:
    """A voltage source ``V`` charging capacitor ``C`` through resistor ``R``.

    ``C.v(t) = V + (v0 - V) exp(-t / (R C))``, ``R.i = (V - C.v) / R``. With
    ``algebraic_current`` the current ``R.i`` is an algebraic variable with the residual
    ``R * R.i - (V - C.v) = 0`` (the DAE form); otherwise it is an explicit output. ``V`` is
    a top-level input.
    """
    t = ca.SX.sym("time")
    v = ca.SX.sym("C.v")
    p = ca.SX.sym("p", 3)
    Vp, Rp, Cp = p[0], p[1], p[2]
    common = dict(t=t, x=v, p=p, x_names=["C.v"], p_names=["V", "R", "C"],
                  p_values=np.array([V, R, C]), x_start=np.array([v0]),
                  fixed={"C.v": v0} if fixed else {}, inputs=["V"], name="RC")
    if algebraic_current:
        i = ca.SX.sym("R.i")
        return DAEProblem(z=i, ode=i / Cp, alg=Rp * i - (Vp - v), z_names=["R.i"],
                          z_start=np.array([0.0]),
                          outputs={"R.v": Vp - v, "C.i": i, "source.v": Vp},
                          residual_names=["Ohm's law in R"],
                          block_of_z={"R.i": "linear system of size 1 in R"}, **common)
    current = (Vp - v) / Rp
    return DAEProblem(z=_E, ode=current / Cp, alg=_E, z_names=[], z_start=np.zeros(0),
                      outputs={"R.i": current, "R.v": Vp - v, "C.i": current, "source.v": Vp},
                      **common)


def mass_spring_damper(*, m: float = 1.0, c: float = 0.4, k: float = 4.0, s0: float = 1.0,
                       v0: float = 0.0) -> DAEProblem:
    """``m s'' + c s' + k s = F``: a damped oscillator with force input ``F`` (default 0).

    Underdamped solution for ``F = 0``: ``s = e^{-zeta w t} (s0 cos(wd t) + (v0 + zeta w s0)
    / wd sin(wd t))`` with ``w = sqrt(k/m)``, ``zeta = c / (2 sqrt(k m))``,
    ``wd = w sqrt(1 - zeta^2)``.
    """
    t = ca.SX.sym("time")
    s, v = ca.SX.sym("mass.s"), ca.SX.sym("mass.v")
    p = ca.SX.sym("p", 4)
    mp_, cp, kp, F = p[0], p[1], p[2], p[3]
    spring_f = -kp * s
    damper_f = -cp * v
    acc = (spring_f + damper_f + F) / mp_
    return DAEProblem(
        t=t, x=ca.vertcat(s, v), z=_E, p=p, ode=ca.vertcat(v, acc), alg=_E,
        x_names=["mass.s", "mass.v"], z_names=[], p_names=["m", "c", "k", "F"],
        p_values=np.array([m, c, k, 0.0]), x_start=np.array([s0, v0]), z_start=np.zeros(0),
        outputs={"mass.a": acc, "spring.f": spring_f, "damper.f": damper_f,
                 "energy": 0.5 * mp_ * v**2 + 0.5 * kp * s**2},
        fixed={"mass.s": s0, "mass.v": v0}, inputs=["F"], name="MassSpringDamper")


def pendulum(*, L: float = 1.0, g: float = 9.81, m: float = 1.0, d: float = 0.0,
             phi0: float = 0.5) -> DAEProblem:
    """Pendulum ``m L^2 phi'' = -m g L sin(phi) - d phi' + tau`` with torque input ``tau``.

    Linearized at ``phi``: ``A = [[0, 1], [-g/L cos(phi), -d/(m L^2)]]``.
    """
    t = ca.SX.sym("time")
    phi, w = ca.SX.sym("pendulum.phi"), ca.SX.sym("pendulum.w")
    p = ca.SX.sym("p", 5)
    Lp, gp, mp_, dp, tau = (p[i] for i in range(5))
    acc = (-mp_ * gp * Lp * ca.sin(phi) - dp * w + tau) / (mp_ * Lp**2)
    return DAEProblem(
        t=t, x=ca.vertcat(phi, w), z=_E, p=p, ode=ca.vertcat(w, acc), alg=_E,
        x_names=["pendulum.phi", "pendulum.w"], z_names=[],
        p_names=["L", "g", "m", "d", "tau"], p_values=np.array([L, g, m, d, 0.0]),
        x_start=np.array([phi0, 0.0]), z_start=np.zeros(0),
        outputs={"pendulum.x": Lp * ca.sin(phi), "pendulum.y": -Lp * ca.cos(phi)},
        fixed={"pendulum.phi": phi0, "pendulum.w": 0.0}, inputs=["tau"], name="Pendulum")


def blow_up(x0: float = 1.0) -> DAEProblem:
    """``x' = x^2``: ``x = x0 / (1 - x0 t)`` escapes to infinity at ``t = 1/x0``."""
    t, x = ca.SX.sym("time"), ca.SX.sym("x")
    return DAEProblem(t=t, x=x, z=_E, p=_E, ode=x**2, alg=_E, x_names=["x"], z_names=[],
                      p_names=[], p_values=np.zeros(0), x_start=np.array([x0]),
                      z_start=np.zeros(0), outputs={}, fixed={"x": x0}, name="BlowUp")


def nan_at_start() -> DAEProblem:
    """``h' = -sqrt(h)`` with ``h(0) = -1``: NaN at the start (the square root of -1)."""
    t, x = ca.SX.sym("time"), ca.SX.sym("tank.h")
    flow = ca.sqrt(x)
    return DAEProblem(t=t, x=x, z=_E, p=_E, ode=-flow, alg=_E, x_names=["tank.h"],
                      z_names=[], p_names=[], p_values=np.zeros(0), x_start=np.array([-1.0]),
                      z_start=np.zeros(0), outputs={"valve.q": flow, "tank.ok": 2 * x},
                      fixed={"tank.h": -1.0}, name="Tank")


def algebraic_only(*, a: float = 1.0) -> DAEProblem:
    """No states: ``z^3 + z = a * (1 + t)`` solved at every time (a quasi-static valve)."""
    t, z, p = ca.SX.sym("time"), ca.SX.sym("valve.q"), ca.SX.sym("a")
    return DAEProblem(t=t, x=_E, z=z, p=p, ode=_E, alg=z**3 + z - p * (1 + t), x_names=[],
                      z_names=["valve.q"], p_names=["a"], p_values=np.array([a]),
                      x_start=np.zeros(0), z_start=np.array([0.0]),
                      outputs={"valve.q2": 2 * z}, name="Valve")


def spring_chain(n: int = 50, *, k: float = 1.0, d: float = 0.1, m: float = 1.0,
                 F: float = 1.0) -> tuple[DAEProblem, dict[str, ca.SX]]:
    """Chain of `n` masses between springs and dampers, the first mass driven by
    ``F sin(2 t)``; the last mass starts displaced by 0.1.

    Returns the problem and its raw symbols ``{"t", "x", "p", "ode"}`` for writing the
    same model directly as a CasADi integrator (benchmarks).
    """
    t = ca.SX.sym("time")
    pos, vel = ca.SX.sym("s", n), ca.SX.sym("v", n)
    p = ca.SX.sym("p", 4)
    kp, dp, mp_, amp = p[0], p[1], p[2], p[3]
    acc = []
    for i in range(n):
        left = pos[i] - (pos[i - 1] if i > 0 else 0)
        force = -kp * left - dp * vel[i] + (amp * ca.sin(2 * t) if i == 0 else 0)
        if i < n - 1:
            force += -kp * (pos[i] - pos[i + 1])
        acc.append(force / mp_)
    x, ode = ca.vertcat(pos, vel), ca.vertcat(vel, *acc)
    names = [f"mass{i + 1}.s" for i in range(n)] + [f"mass{i + 1}.v" for i in range(n)]
    x0 = np.zeros(2 * n)
    x0[n - 1] = 0.1
    prob = DAEProblem(t=t, x=x, z=_E, p=p, ode=ode, alg=_E, x_names=names, z_names=[],
                      p_names=["k", "d", "m", "F"], p_values=np.array([k, d, m, F]),
                      x_start=x0, z_start=np.zeros(0), outputs={},
                      fixed={nm: float(v) for nm, v in zip(names, x0)}, name="chain")
    return prob, {"t": t, "x": x, "p": p, "ode": ode}
