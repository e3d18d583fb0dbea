"""Tests of the SRPV constitutive laws (acausal.components.srpv.laws) and the medium.

Each law is checked against its defining physics (srpv-physics.md): closed-form values,
limits, symmetries, continuity and finite derivatives where the laws are regularised, an
exact Riemann solution for the Roe flux, and the steady-state, sticking and hysteresis
behaviour of LuGre friction.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from acausal.components.srpv.laws import (
    critical_pressure_ratio,
    euler_flux,
    lugre_force,
    lugre_friction,
    lugre_zdot,
    mechanism_phi,
    mechanism_s,
    psi,
    psi_choked,
    quadratic_resistance_pressure,
    reducer_opening,
    reducer_openings,
    roe_flux,
    sensing_line_flow,
    sensing_line_resistances,
    stribeck,
    transmission_ratio,
    valve_mass_flow,
)
from acausal.components.srpv.medium import Air, IdealGas
from acausal.errors import ParameterError

KAPPA = 1.4
T0 = 293.15

# LuGre reference set of srpv-physics.md §3
FS, FC, VS, FV, SIGMA0, SIGMA1 = 40.0, 15.0, 0.002, 200.0, 2.5e6, 1000.0


def jacobian_at(fun, point: list[float], wrt: list[int] | None = None) -> np.ndarray:
    """CasADi AD jacobian of a scalar law at ``point`` with respect to arguments ``wrt``."""
    syms = [ca.SX.sym(f"a{i}") for i in range(len(point))]
    wrt = list(range(len(point))) if wrt is None else wrt
    expr = fun(*syms)
    jac = ca.jacobian(expr, ca.vertcat(*[syms[i] for i in wrt]))
    return np.asarray(ca.Function("j", syms, [jac])(*point)).ravel()


def psi_closed_form(r: float, kappa: float = KAPPA) -> float:
    """Eq. 1 (corrected) written out independently with plain math."""
    r_crit = (2.0 / (kappa + 1.0)) ** (kappa / (kappa - 1.0))
    if r <= r_crit:
        return (2.0 / (kappa + 1.0)) ** (1.0 / (kappa - 1.0)) * math.sqrt(kappa / (kappa + 1.0))
    return math.sqrt(kappa / (kappa - 1.0) * r ** (1.0 / kappa) * (r ** (1.0 / kappa) - r))


def eq1_unregularised(p_a, p_b, rho_a, rho_b, area, kappa=KAPPA) -> float:
    p_max, p_min = max(p_a, p_b), min(p_a, p_b)
    rho_hi = rho_a if p_a >= p_b else rho_b
    return (math.copysign(1.0, p_a - p_b) * area * psi_closed_form(p_min / p_max, kappa)
            * math.sqrt(2.0 * rho_hi * p_max))


# ---------------------------------------------------------------------------------------------
# Flow function ψ
# ---------------------------------------------------------------------------------------------


def test_psi_closed_form_values() -> None:
    assert critical_pressure_ratio(KAPPA) == pytest.approx(0.5283, abs=5e-5)
    assert psi_choked(KAPPA) == pytest.approx(0.4842, abs=5e-5)
    for r in [0.0, 0.1, 0.3, 0.5, 0.5283, 0.55, 0.7, 0.9, 0.99, 0.9999, 1.0]:
        # both forms lose about log10(1/(1 − r)) digits to cancellation near r = 1
        assert psi(r, KAPPA) == pytest.approx(psi_closed_form(r), rel=1e-11, abs=1e-15)
    assert psi(1.0, KAPPA) == 0.0
    for kappa in (1.3, 1.4, 5.0 / 3.0):
        r = np.linspace(0.0, 1.0, 101)
        expected = [psi_closed_form(float(v), kappa) for v in r]
        np.testing.assert_allclose(psi(r, kappa), expected, rtol=1e-11, atol=1e-15)


def test_psi_is_c1_at_the_critical_ratio_and_maximal_there() -> None:
    rc = critical_pressure_ratio(KAPPA)
    assert psi(rc * (1 - 1e-12), KAPPA) == pytest.approx(psi(rc * (1 + 1e-12), KAPPA), abs=1e-13)
    for r in (rc - 1e-6, rc + 1e-6):
        assert abs(jacobian_at(psi, [r, KAPPA], [0])[0]) < 1e-5
    r_sub = np.linspace(rc, 1.0, 500)[1:]
    assert np.all(psi(r_sub, KAPPA) < psi_choked(KAPPA))
    assert np.all(np.diff(psi(r_sub, KAPPA)) < 0.0)


def test_psi_incompressible_limit_and_symbolic_kappa() -> None:
    for eps in (1e-4, 1e-6):
        assert psi(1.0 - eps, KAPPA) == pytest.approx(math.sqrt(eps), rel=1e-3)
    r, k = ca.SX.sym("r"), ca.SX.sym("k")
    f = ca.Function("f", [r, k], [psi(r, k)])
    for kappa in (1.3, 1.4, 1.67):
        for rv in (0.2, 0.8):
            assert float(f(rv, kappa)) == pytest.approx(psi_closed_form(rv, kappa), rel=1e-13)


# ---------------------------------------------------------------------------------------------
# Valve mass flow
# ---------------------------------------------------------------------------------------------

AREA = 7.854e-3 * 0.02


def mdot_ideal_gas(p_a, p_b, area=AREA, dp_lin=200.0):
    return valve_mass_flow(p_a, p_b, Air.rho(p_a, T0), Air.rho(p_b, T0), area, KAPPA,
                           dp_lin=dp_lin)


def test_valve_flow_is_eq1_outside_the_linear_zone() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        p_a, p_b = rng.uniform(0.5e5, 4e5, 2)
        if abs(p_a - p_b) < 200.0:
            continue
        rho_a, rho_b = rng.uniform(0.5, 5.0, 2)
        got = valve_mass_flow(p_a, p_b, rho_a, rho_b, AREA, KAPPA)
        assert got == pytest.approx(eq1_unregularised(p_a, p_b, rho_a, rho_b, AREA), rel=1e-12)


def test_valve_flow_zero_at_equal_pressures() -> None:
    for p in (1e3, 1e5, 3e5):
        assert valve_mass_flow(p, p, 1.2, 3.5, AREA, KAPPA) == 0.0
        assert mdot_ideal_gas(p, p) == 0.0


def test_valve_flow_antisymmetric() -> None:
    rng = np.random.default_rng(2)
    p_a = rng.uniform(0.8e5, 3e5, 200)
    p_b = p_a + rng.choice([-1.0, 1.0], 200) * rng.uniform(0.0, 1e3, 200) ** 1.5
    rho_a, rho_b = rng.uniform(0.8, 4.0, (2, 200))
    fwd = valve_mass_flow(p_a, p_b, rho_a, rho_b, AREA, KAPPA)
    bwd = valve_mass_flow(p_b, p_a, rho_b, rho_a, AREA, KAPPA)
    np.testing.assert_allclose(fwd, -bwd, rtol=1e-14, atol=1e-18)


def test_choked_flow_independent_of_downstream_pressure() -> None:
    p_a, rho_a = 3e5, Air.rho(3e5, T0)
    p_b = np.linspace(0.1e5, critical_pressure_ratio(KAPPA) * p_a, 50)
    m = valve_mass_flow(p_a, p_b, rho_a, Air.rho(p_b, T0), AREA, KAPPA)
    expected = AREA * psi_choked(KAPPA) * math.sqrt(2.0 * rho_a * p_a)
    np.testing.assert_allclose(m, expected, rtol=1e-13)
    # and sub-critical flow does depend on it
    assert mdot_ideal_gas(p_a, 0.8 * p_a) < 0.95 * expected


def test_valve_flow_linear_zone_is_continuous_and_linear() -> None:
    p_mean, rho, dp_lin = 2e5, 2.4, 200.0

    def m(dp):
        return valve_mass_flow(p_mean + dp / 2, p_mean - dp / 2, rho, rho, AREA, KAPPA)

    edge = m(dp_lin)
    assert m(dp_lin * (1 - 1e-9)) == pytest.approx(edge, rel=1e-8)
    assert m(dp_lin * (1 + 1e-9)) == pytest.approx(edge, rel=1e-8)
    for frac in (-0.7, 0.01, 0.5):
        assert m(frac * dp_lin) == pytest.approx(frac * edge, rel=1e-12)
    # the regularised zone is small: the incompressible law holds just outside it
    assert m(1000.0) == pytest.approx(AREA * math.sqrt(2 * rho * 1000.0), rel=5e-3)


def test_valve_flow_finite_smooth_derivatives_at_equal_pressures() -> None:
    for rho_a, rho_b in [(2.4, 2.4), (2.4, 1.2)]:
        point = [2e5, 2e5, rho_a, rho_b, AREA, KAPPA]
        jac = jacobian_at(valve_mass_flow, point, [0, 1, 2, 3, 4])
        assert np.all(np.isfinite(jac))
        assert jac[0] > 0.0 and jac[0] == pytest.approx(-jac[1], rel=1e-12)
        # no kink at Δp = 0: one-sided slopes agree with the slope at 0
        for h in (-1e-3, 1e-3):
            side = jacobian_at(valve_mass_flow, [2e5 + h, 2e5, rho_a, rho_b, AREA, KAPPA], [0])
            assert side[0] == pytest.approx(jac[0], rel=1e-4)
    # second derivatives are finite too (Newton on the sensitivity equations)
    x = ca.SX.sym("x", 2)
    expr = valve_mass_flow(x[0], x[1], 2.4, 1.2, AREA, KAPPA)
    hess = ca.Function("h", [x], [ca.hessian(expr, x)[0]])(ca.DM([2e5, 2e5]))
    assert np.all(np.isfinite(np.asarray(hess)))


def test_valve_flow_monotone_in_pressure_difference() -> None:
    p_b = 2e5
    # from just above reverse choking (p_a = r_crit p_b) across Δp = 0 to forward choking
    p_a = np.unique(np.concatenate([np.linspace(1.06e5, 1.98e5, 400),
                                    np.linspace(1.98e5, 2.02e5, 801),
                                    np.linspace(2.02e5, 6e5, 400)]))
    m = mdot_ideal_gas(p_a, p_b)
    assert np.all(np.diff(m) > 0.0)
    # reverse choked flow does not depend on p_a (now the downstream pressure)
    m_rev = mdot_ideal_gas(np.linspace(0.2e5, 1.05e5, 50), p_b)
    np.testing.assert_allclose(m_rev, m_rev[0], rtol=1e-13)
    # also monotone in the downstream pressure (fixed upstream), non-increasing when choked
    p_b2 = np.linspace(0.2e5, 3.2e5, 3001)
    m2 = mdot_ideal_gas(3e5, p_b2)
    assert np.all(np.diff(m2) <= 1e-15)


def test_valve_flow_symbolic_equals_numeric() -> None:
    syms = [ca.SX.sym(n) for n in ("pa", "pb", "ra", "rb", "A")]
    f = ca.Function("m", syms, [valve_mass_flow(*syms, KAPPA)])
    mx = [ca.MX.sym(n) for n in ("pa", "pb", "ra", "rb", "A")]
    g = ca.Function("m", mx, [valve_mass_flow(*mx, KAPPA)])
    for pa, pb in [(3e5, 1e5), (2e5 + 50, 2e5), (1e5, 1.5e5)]:
        args = (pa, pb, Air.rho(pa, T0), Air.rho(pb, T0), AREA)
        assert float(f(*args)) == pytest.approx(valve_mass_flow(*args, KAPPA), rel=1e-14)
        assert float(g(*args)) == pytest.approx(valve_mass_flow(*args, KAPPA), rel=1e-14)


# ---------------------------------------------------------------------------------------------
# Roe flux
# ---------------------------------------------------------------------------------------------


def random_states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(0.1, 5.0, n), rng.uniform(-400.0, 400.0, n), rng.uniform(1e4, 5e5, n)


@pytest.mark.parametrize("fix", [0.0, 0.1])
def test_roe_consistency(fix: float) -> None:
    rho, u, p = random_states(100, seed=3)
    got = roe_flux(rho, u, p, rho, u, p, KAPPA, entropy_fix=fix)
    for g, e in zip(got, euler_flux(rho, u, p, KAPPA)):
        np.testing.assert_allclose(g, e, rtol=1e-12, atol=1e-9)


def test_roe_supersonic_upwinding() -> None:
    rng = np.random.default_rng(4)
    rhoL, pL = rng.uniform(0.5, 3.0, 50), rng.uniform(0.5e5, 3e5, 50)
    rhoR, pR = rhoL * rng.uniform(0.7, 1.3, 50), pL * rng.uniform(0.7, 1.3, 50)
    # velocities far above any sound speed of these states: all three waves move right
    uL = 1500.0 + rng.uniform(0.0, 100.0, 50)
    uR = uL + rng.uniform(-50.0, 50.0, 50)
    got = roe_flux(rhoL, uL, pL, rhoR, uR, pR, KAPPA)
    for g, e in zip(got, euler_flux(rhoL, uL, pL, KAPPA)):
        np.testing.assert_allclose(g, e, rtol=1e-11)
    got = roe_flux(rhoL, -uR, pL, rhoR, -uL, pR, KAPPA)  # all waves move left
    for g, e in zip(got, euler_flux(rhoR, -uL, pR, KAPPA)):
        np.testing.assert_allclose(g, e, rtol=1e-11)


def test_roe_mirror_symmetry() -> None:
    rhoL, uL, pL = random_states(60, seed=5)
    rhoR, uR, pR = random_states(60, seed=6)
    f = roe_flux(rhoL, uL, pL, rhoR, uR, pR, KAPPA)
    g = roe_flux(rhoR, -uR, pR, rhoL, -uL, pL, KAPPA)
    np.testing.assert_allclose(f[0], -g[0], rtol=1e-11, atol=1e-8)
    np.testing.assert_allclose(f[1], g[1], rtol=1e-11)
    np.testing.assert_allclose(f[2], -g[2], rtol=1e-11, atol=1e-3)


def test_harten_entropy_fix_on_a_stationary_contact() -> None:
    # Δp = Δu = 0, u = 0: only the contact wave (λ₂ = 0) has strength α₂ = Δρ.
    rhoL, rhoR, p = 1.0, 0.5, 1e5
    plain = roe_flux(rhoL, 0.0, p, rhoR, 0.0, p, KAPPA, entropy_fix=0.0)
    assert plain[0] == pytest.approx(0.0, abs=1e-12)  # plain Roe resolves it exactly
    fixed = roe_flux(rhoL, 0.0, p, rhoR, 0.0, p, KAPPA, entropy_fix=0.1)
    h_t = (math.sqrt(rhoL) * (KAPPA / (KAPPA - 1) * p / rhoL)
           + math.sqrt(rhoR) * (KAPPA / (KAPPA - 1) * p / rhoR)) / (math.sqrt(rhoL)
                                                                   + math.sqrt(rhoR))
    eps = 0.1 * math.sqrt((KAPPA - 1) * h_t)
    # |λ₂| → (0 + ε²)/(2ε) = ε/2, so F_mass = −½ (ε/2) Δρ
    assert fixed[0] == pytest.approx(-0.25 * eps * (rhoR - rhoL), rel=1e-12)
    assert fixed[1] == pytest.approx(p, rel=1e-12)


def test_roe_flux_derivatives_finite_at_equal_and_sonic_states() -> None:
    c = math.sqrt(KAPPA * 1e5 / 1.2)
    for state in ([1.2, 0.0, 1e5, 1.2, 0.0, 1e5], [1.2, c, 1e5, 1.2, c, 1e5],
                  [1.2, 0.1 * c, 1e5, 1.2, 0.1 * c, 1e5]):
        for k in range(3):
            jac = jacobian_at(lambda *a, k=k: roe_flux(*a, KAPPA)[k], state)
            assert np.all(np.isfinite(jac))


def test_roe_symbolic_equals_numeric() -> None:
    syms = [ca.SX.sym(f"s{i}") for i in range(6)]
    f = ca.Function("F", syms, list(roe_flux(*syms, KAPPA)))
    rhoL, uL, pL = random_states(5, seed=7)
    rhoR, uR, pR = random_states(5, seed=8)
    for i in range(5):
        args = (rhoL[i], uL[i], pL[i], rhoR[i], uR[i], pR[i])
        for a, b in zip(f(*args), roe_flux(*args, KAPPA)):
            assert float(a) == pytest.approx(b, rel=1e-13, abs=1e-10)


def exact_riemann(left, right, gamma, xi):
    """Exact Riemann solution (Toro, ch. 4): iterative star pressure, then sampling at
    ``xi = x/t``. Returns (rho, u, p) arrays and (p_star, u_star)."""
    rl, ul, pl = left
    rr, ur, pr = right
    cl, cr = math.sqrt(gamma * pl / rl), math.sqrt(gamma * pr / rr)
    g1, g2 = (gamma - 1) / (2 * gamma), (gamma + 1) / (2 * gamma)

    def f_k(p, rk, pk, ck):
        if p > pk:  # shock
            a, b = 2 / ((gamma + 1) * rk), (gamma - 1) / (gamma + 1) * pk
            q = math.sqrt(a / (p + b))
            return (p - pk) * q, q * (1 - (p - pk) / (2 * (b + p)))
        return (2 * ck / (gamma - 1) * ((p / pk) ** g1 - 1),  # rarefaction
                (p / pk) ** (-g2) / (rk * ck))

    p = max(1e-12, 0.5 * (pl + pr) - 0.125 * (ur - ul) * (rl + rr) * (cl + cr))
    for _ in range(100):
        (fl, dl), (fr, dr) = f_k(p, rl, pl, cl), f_k(p, rr, pr, cr)
        p_new = max(1e-12, p - (fl + fr + ur - ul) / (dl + dr))
        done = abs(p_new - p) < 1e-15 * (p_new + p)
        p = p_new
        if done:
            break
    fl, fr = f_k(p, rl, pl, cl)[0], f_k(p, rr, pr, cr)[0]
    u = 0.5 * (ul + ur) + 0.5 * (fr - fl)
    gm = (gamma - 1) / (gamma + 1)

    def sample(s):
        if s <= u:  # left of the contact
            if p > pl:
                if s <= ul - cl * math.sqrt(g2 * p / pl + g1):
                    return rl, ul, pl
                return rl * (p / pl + gm) / (gm * p / pl + 1), u, p
            if s <= ul - cl:
                return rl, ul, pl
            if s > u - cl * (p / pl) ** g1:
                return rl * (p / pl) ** (1 / gamma), u, p
            k = 2 / (gamma + 1) + gm / cl * (ul - s)
            return rl * k ** (2 / (gamma - 1)), 2 / (gamma + 1) * (cl + (gamma - 1) / 2 * ul + s), \
                pl * k ** (2 * gamma / (gamma - 1))
        if p > pr:  # right of the contact
            if s >= ur + cr * math.sqrt(g2 * p / pr + g1):
                return rr, ur, pr
            return rr * (p / pr + gm) / (gm * p / pr + 1), u, p
        if s >= ur + cr:
            return rr, ur, pr
        if s <= u + cr * (p / pr) ** g1:
            return rr * (p / pr) ** (1 / gamma), u, p
        k = 2 / (gamma + 1) - gm / cr * (ur - s)
        return rr * k ** (2 / (gamma - 1)), 2 / (gamma + 1) * (-cr + (gamma - 1) / 2 * ur + s), \
            pr * k ** (2 * gamma / (gamma - 1))

    out = np.array([sample(float(s)) for s in np.atleast_1d(xi)]).T
    return out, (p, u)


def test_exact_riemann_solver_reproduces_toro_sod_values() -> None:
    (rho, _, _), (p_star, u_star) = exact_riemann((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4,
                                                  [0.5, 1.2])
    assert p_star == pytest.approx(0.30313, abs=1e-5)
    assert u_star == pytest.approx(0.92745, abs=1e-5)
    assert rho[0] == pytest.approx(0.42632, abs=1e-5)  # left star density
    assert rho[1] == pytest.approx(0.26557, abs=1e-5)  # right star density (behind shock)


def test_sod_shock_tube_matches_exact_solution() -> None:
    gamma, n, t_end = 1.4, 200, 0.2
    dx = 1.0 / n
    x = (np.arange(n) + 0.5) * dx
    rho = np.where(x < 0.5, 1.0, 0.125)
    p = np.where(x < 0.5, 1.0, 0.1)
    U = np.array([rho, 0.0 * rho, p / (gamma - 1)])

    def primitive(U):
        r = U[0]
        v = U[1] / r
        return r, v, (gamma - 1) * (U[2] - 0.5 * r * v * v)

    def rate(U):
        r, v, pp = (np.concatenate([[q[0]], q, [q[-1]]]) for q in primitive(U))  # transmissive
        F = np.array(roe_flux(r[:-1], v[:-1], pp[:-1], r[1:], v[1:], pp[1:], gamma))
        return -(F[:, 1:] - F[:, :-1]) / dx

    t = 0.0
    while t < t_end - 1e-12:
        r, v, pp = primitive(U)
        dt = min(0.8 * dx / np.max(np.abs(v) + np.sqrt(gamma * pp / r)), t_end - t)
        U1 = U + dt * rate(U)  # Heun's RK2 (SSP)
        U = 0.5 * (U + U1 + dt * rate(U1))
        t += dt

    (rho_ex, u_ex, p_ex), _ = exact_riemann((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), gamma,
                                            (x - 0.5) / t_end)
    r, v, pp = primitive(U)
    l1 = np.sum(np.abs(r - rho_ex)) / np.sum(np.abs(rho_ex))
    # first order on 200 cells: 2.3 % (smeared contact and shock); 0.9 % with 800 cells
    assert l1 < 0.03
    assert np.sum(np.abs(pp - p_ex)) / np.sum(p_ex) < 0.03
    assert np.sum(np.abs(v - u_ex)) * dx < 0.03
    # conservation: no flux through the (untouched) far boundaries
    assert np.sum(r) * dx == pytest.approx(0.5625, rel=1e-12)
    # first-order upwind schemes are monotone: no new extrema
    assert r.min() >= 0.125 - 1e-9 and r.max() <= 1.0 + 1e-9


# ---------------------------------------------------------------------------------------------
# LuGre friction
# ---------------------------------------------------------------------------------------------

LUGRE = {"Fs": FS, "Fc": FC, "vs": VS, "sigma0": SIGMA0}


def test_stribeck_curve_values() -> None:
    assert stribeck(0.0, FS, FC, VS, FV) == 0.0
    assert stribeck(1e-9, FS, FC, VS, FV) == pytest.approx(FS, rel=1e-6)
    assert stribeck(-1e-9, FS, FC, VS, FV) == pytest.approx(-FS, rel=1e-6)
    assert stribeck(1.0, FS, FC, VS, FV) == pytest.approx(FC + FV, rel=1e-12)
    v = np.linspace(0.0, 0.05, 101)[1:]
    np.testing.assert_allclose(stribeck(-v, FS, FC, VS, FV), -stribeck(v, FS, FC, VS, FV))


@pytest.mark.parametrize("v", [-0.05, -0.003, -2e-4, 1e-4, 1e-3, 2e-3, 5e-3, 0.02, 0.1])
def test_lugre_steady_sliding_equals_stribeck(v: float) -> None:
    def rhs(_t, y):
        return [lugre_zdot(v, y[0], **LUGRE)]

    def jac(_t, _y):
        return [[-SIGMA0 * abs(v) / (FC + (FS - FC) * math.exp(-(v / VS) ** 2))]]

    tau = FS / (SIGMA0 * abs(v))  # slowest bristle time constant
    sol = solve_ivp(rhs, (0.0, 40.0 * tau), [0.0], method="Radau", jac=jac, rtol=1e-9,
                    atol=1e-14)
    z = sol.y[0, -1]
    zdot = lugre_zdot(v, z, **LUGRE)
    force = lugre_force(v, z, zdot, SIGMA0, SIGMA1, FV)
    assert force == pytest.approx(stribeck(v, FS, FC, VS, FV), rel=1e-7)
    assert lugre_friction(v, z, FS, FC, VS, SIGMA0, SIGMA1, FV) == pytest.approx((zdot, force))


def push_mass(peak_force: float, mass: float = 0.5, t_ramp: float = 0.5,
              t_end: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A mass on a LuGre contact, pushed by a force ramp to ``peak_force`` then held.

    The right-hand side and its exact jacobian come from the symbolic path (CasADi SX).
    """
    y, f_ext = ca.SX.sym("y", 3), ca.SX.sym("f")
    zdot, friction = lugre_friction(y[1], y[2], FS, FC, VS, SIGMA0, SIGMA1, FV)
    ode = ca.vertcat(y[1], (f_ext - friction) / mass, zdot)
    fun = ca.Function("ode", [y, f_ext], [ode, ca.jacobian(ode, y)])

    def force(t):
        return peak_force * min(t / t_ramp, 1.0)

    def rhs(t, yv):
        return np.asarray(fun(yv, force(t))[0]).ravel()

    def jac(t, yv):
        return np.asarray(fun(yv, force(t))[1])

    sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0, 0.0], method="Radau", jac=jac, rtol=1e-8,
                    atol=[1e-12, 1e-10, 1e-12], max_step=0.01)
    assert sol.success
    return sol.t, sol.y


def test_lugre_sticks_below_breakaway_force() -> None:
    _, y = push_mass(0.9 * FS)
    x = y[0]
    # Quasi-static pre-sliding: dz/dx = 1 − σ0 z/Fs while v ≈ 0, so at F = σ0 z the
    # displacement is −(Fs/σ0)·ln(1 − F/Fs) = 2.3·Fs/σ0 ≈ 37 µm for F = 0.9 Fs.
    pre_sliding = -(FS / SIGMA0) * math.log(1.0 - 0.9)
    assert x[-1] == pytest.approx(pre_sliding, rel=0.05)
    assert np.max(np.abs(x)) < 1.1 * pre_sliding
    assert y[2, -1] == pytest.approx(0.9 * FS / SIGMA0, rel=1e-3)  # bristles carry the load
    assert abs(y[1, -1]) < 1e-6  # at rest at the end of the hold


def test_lugre_slides_above_breakaway_force() -> None:
    _, y = push_mass(1.1 * FS)
    assert y[0, -1] > 5e-3  # millimetres, not micrometres
    assert y[1, -1] > 0.05


def hysteresis_gap(freq: float, v0: float = 2 * VS, va: float = 1.5 * VS,
                   periods: int = 6) -> tuple[float, float]:
    """Friction at v = v0 while accelerating and while decelerating (v = v0 + va sin ωt)."""
    omega = 2.0 * math.pi * freq

    def rhs(t, y):
        return [lugre_zdot(v0 + va * math.sin(omega * t), y[0], **LUGRE)]

    def jac(t, _y):
        v = v0 + va * math.sin(omega * t)
        return [[-SIGMA0 * abs(v) / (FC + (FS - FC) * math.exp(-(v / VS) ** 2))]]

    t_acc, t_dec = (periods - 1) / freq, (periods - 0.5) / freq
    sol = solve_ivp(rhs, (0.0, periods / freq), [0.0], method="Radau", jac=jac, rtol=1e-6,
                    atol=1e-12, t_eval=[t_acc, t_dec])
    forces = []
    for t, z in zip(sol.t, sol.y[0]):
        v = v0 + va * math.sin(omega * t)
        forces.append(lugre_force(v, z, lugre_zdot(v, z, **LUGRE), SIGMA0, SIGMA1, FV))
    return forces[0], forces[1]


def test_lugre_hysteresis_loop_under_sinusoidal_velocity() -> None:
    f_acc, f_dec = hysteresis_gap(25.0)
    f_ss = stribeck(2 * VS, FS, FC, VS, FV)
    # friction is higher while the velocity increases than while it decreases (Canudas de
    # Wit et al. 1995, Fig. 4): the loop has a clear width ...
    assert f_acc - f_dec > 1.0
    assert f_acc > f_ss > f_dec
    # ... which vanishes in the quasi-static limit, where LuGre follows the Stribeck curve
    slow_acc, slow_dec = hysteresis_gap(0.5, periods=2)
    assert abs(slow_acc - slow_dec) < 0.05 * (f_acc - f_dec)
    assert slow_acc == pytest.approx(f_ss, abs=0.1)


def test_lugre_derivatives_finite_at_zero_velocity() -> None:
    jac = jacobian_at(lambda v, z: lugre_zdot(v, z, **LUGRE), [0.0, 1e-5])
    assert np.all(np.isfinite(jac))
    assert jac[0] == pytest.approx(1.0) and jac[1] == 0.0


# ---------------------------------------------------------------------------------------------
# Outlet, sensing line, reducers
# ---------------------------------------------------------------------------------------------


def test_quadratic_resistance_pressure() -> None:
    assert quadratic_resistance_pressure(10.0, 1e5, 10.0) == pytest.approx(1e5, rel=1e-6)
    u = np.array([-20.0, -5.0, 2.0, 10.0, 30.0])
    # smoothing error p_nom·eps²/2 = 0.05 Pa at most
    np.testing.assert_allclose(quadratic_resistance_pressure(u, 1e5, 10.0),
                               1e5 * (u / 10) * np.abs(u / 10), rtol=0, atol=0.0501)
    np.testing.assert_allclose(quadratic_resistance_pressure(-u, 1e5, 10.0),
                               -quadratic_resistance_pressure(u, 1e5, 10.0))
    slope0 = jacobian_at(quadratic_resistance_pressure, [0.0, 1e5, 10.0], [0])[0]
    assert slope0 == pytest.approx(1e5 * 1e-3 / 10.0)


def test_sensing_line_inverse_is_exact() -> None:
    rho, mu, d, length, zeta = 2.38, 1.8e-5, 1.2e-3, 1.0, 1.5
    r_lam, r_t = sensing_line_resistances(rho, mu, d, length, zeta)
    assert r_lam == pytest.approx(128 * mu * length / (math.pi * d**4 * rho), rel=1e-14)
    assert r_t == pytest.approx(zeta / (2 * rho * (math.pi * d**2 / 4) ** 2), rel=1e-14)
    dp = np.concatenate([-np.logspace(5.5, -3, 60), [0.0], np.logspace(-3, 5.5, 60)])
    m = sensing_line_flow(dp, rho, mu, d, length, zeta)
    np.testing.assert_allclose(r_lam * m + r_t * m * np.abs(m), dp, rtol=1e-13, atol=1e-15)
    assert np.all(np.diff(m) > 0.0)
    # limits: laminar for zeta = 0; slope 1/R_lam at 0 (finite)
    np.testing.assert_allclose(sensing_line_flow(dp, rho, mu, d, length, 0.0), dp / r_lam,
                               rtol=1e-14)
    slope = jacobian_at(sensing_line_flow, [0.0, rho, mu, d, length, zeta], [0])[0]
    assert slope == pytest.approx(1.0 / r_lam, rel=1e-12)


def test_reducer_openings() -> None:
    assert reducer_opening(0.3) == pytest.approx(0.3**2 * (3 - 0.6))
    p_set, delta, band = 2.194e5, 3000.0, 5000.0
    p = np.linspace(p_set - 2e4, p_set + 2e4, 4001)
    y_sup, y_vent = reducer_openings(p, p_set, delta, band)
    assert np.all(y_sup * y_vent == 0.0)  # never both open
    inside = np.abs(p - p_set) <= delta
    assert np.all(y_sup[inside] == 0.0) and np.all(y_vent[inside] == 0.0)
    assert y_sup[0] == 1.0 and y_vent[-1] == 1.0
    assert np.all(np.diff(y_sup) <= 0.0) and np.all(np.diff(y_vent) >= 0.0)


# ---------------------------------------------------------------------------------------------
# Mechanism closed forms
# ---------------------------------------------------------------------------------------------

R_LEVER, L_ROD = 0.035, 0.10


def test_mechanism_closed_form_satisfies_loop_closure() -> None:
    s = np.linspace(-0.024, 0.025, 99)
    phi = mechanism_phi(s, R_LEVER, L_ROD)
    c = L_ROD - s
    residual = (R_LEVER * np.cos(phi) - R_LEVER) ** 2 + (R_LEVER * np.sin(phi) + c) ** 2 - L_ROD**2
    np.testing.assert_allclose(residual, 0.0, atol=1e-15)
    np.testing.assert_allclose(mechanism_s(phi, R_LEVER, L_ROD), s, atol=1e-14)
    assert np.all(np.diff(phi) > 0.0)  # piston up → φ up → valve closes (α = 45° − φ)


def test_mechanism_stroke_matches_reference_geometry() -> None:
    s_open = mechanism_s(math.radians(45.0 - 90.0), R_LEVER, L_ROD)
    s_closed = mechanism_s(math.radians(45.0), R_LEVER, L_ROD)
    assert s_open == pytest.approx(-0.0242, abs=1e-4)
    assert s_closed == pytest.approx(0.0253, abs=1e-4)


def test_transmission_ratio_is_the_derivative() -> None:
    for s in (-0.02, -0.005, 0.0, 0.01, 0.024):
        ad = jacobian_at(mechanism_phi, [s, R_LEVER, L_ROD], [0])[0]
        assert transmission_ratio(s, R_LEVER, L_ROD) == pytest.approx(ad, rel=1e-12)
    assert transmission_ratio(0.0, R_LEVER, L_ROD) == pytest.approx(1.0 / R_LEVER, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Medium
# ---------------------------------------------------------------------------------------------


def test_air_properties() -> None:
    assert Air.R == 287.0 and Air.kappa == 1.4 and Air.mu == 1.8e-5
    assert Air.cp == pytest.approx(1004.5) and Air.cv == pytest.approx(717.5)
    assert Air.cp - Air.cv == pytest.approx(Air.R)
    assert Air.rho(1e5, T0) == pytest.approx(1.1886, abs=1e-4)
    assert Air.a(T0) == pytest.approx(343.2, abs=0.1)
    assert Air.p(Air.rho(2e5, 310.0), 310.0) == pytest.approx(2e5, rel=1e-14)
    assert Air.T(2e5, Air.rho(2e5, 310.0)) == pytest.approx(310.0, rel=1e-14)
    assert Air.T_from_h(Air.h(500.0)) == pytest.approx(500.0, rel=1e-14)
    assert Air.T_from_u(Air.u(500.0)) == pytest.approx(500.0, rel=1e-14)
    np.testing.assert_allclose(Air.a(np.array([T0, 4 * T0])), [343.2, 686.4], atol=0.2)


def test_medium_symbolic_and_validation() -> None:
    T = ca.SX.sym("T")
    f = ca.Function("a", [T], [Air.a(T), ca.jacobian(Air.h(T), T)])
    a, dh = f(T0)
    assert float(a) == pytest.approx(Air.a(T0)) and float(dh) == pytest.approx(Air.cp)
    kappa = ca.SX.sym("kappa")
    gas = IdealGas(R=287.0, kappa=kappa)  # symbolic properties are allowed (parameters)
    assert isinstance(gas.cp, ca.SX)
    with pytest.raises(ParameterError, match="kappa must be > 1"):
        IdealGas(R=287.0, kappa=1.0)
    with pytest.raises(ParameterError, match="R must be > 0"):
        IdealGas(R=-1.0, kappa=1.4)
    with pytest.raises(dataclasses.FrozenInstanceError):
        Air.R = 300.0  # type: ignore[misc]
