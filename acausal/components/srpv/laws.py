"""Constitutive laws of the self-regulating pneumatic valve (SRPV) library.

Each law is a plain function, tested on its own (``tests/test_srpv_laws.py``) and called by
the components. Every function accepts CasADi ``SX``/``MX`` expressions (and returns an
expression that can be embedded in model equations and differentiated) as well as floats and
numpy arrays (and returns a float or an array); see :func:`acausal.functions.elementwise`.
Only CasADi elementary operations are used and there is no Python branching on values.

Equation numbers and sections refer to the reference note ``srpv-physics.md`` and to Pollok &
Casella, "Modelling and Simulation of Self-regulating Pneumatic Valves", MCMDS 23(3), 2017.

Regularisation policy: a law that is used in model equations has a *finite* derivative with
respect to every argument everywhere in the physical domain, including zero flow and equal
pressures, because CasADi differentiates both branches of every ``if_else``.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from acausal.functions import elementwise, smooth_abs, smooth_step
from acausal.math import noEvent

__all__ = [
    "critical_pressure_ratio",
    "psi_choked",
    "psi",
    "valve_mass_flow",
    "euler_flux",
    "roe_flux",
    "stribeck",
    "lugre_zdot",
    "lugre_force",
    "lugre_friction",
    "quadratic_resistance_pressure",
    "sensing_line_resistances",
    "sensing_line_flow",
    "reducer_opening",
    "reducer_openings",
    "mechanism_phi",
    "mechanism_s",
    "transmission_ratio",
]


# ---------------------------------------------------------------------------------------------
# Flow function and valve mass flow (Eq. 1, srpv-physics.md §1.3)
# ---------------------------------------------------------------------------------------------


@elementwise
def critical_pressure_ratio(kappa: Any) -> Any:
    """Critical pressure ratio ``(2/(κ+1))^(κ/(κ−1))`` (0.5283 for κ = 1.4).

    Parameters
    ----------
    kappa : float or casadi.SX
        Isentropic exponent, > 1.

    Returns
    -------
    float or casadi.SX
        Downstream/upstream pressure ratio below which the flow is choked.

    Examples
    --------
    >>> round(critical_pressure_ratio(1.4), 4)
    0.5283
    """
    return ca.power(2.0 / (kappa + 1.0), kappa / (kappa - 1.0))


@elementwise
def psi_choked(kappa: Any) -> Any:
    """Choked value of the outflow function ``(2/(κ+1))^(1/(κ−1))·sqrt(κ/(κ+1))``.

    Parameters
    ----------
    kappa : float or casadi.SX
        Isentropic exponent, > 1.

    Returns
    -------
    float or casadi.SX
        ``ψ`` for pressure ratios at or below :func:`critical_pressure_ratio` (0.4842 for
        κ = 1.4).

    Examples
    --------
    >>> round(psi_choked(1.4), 4)
    0.4842
    """
    return ca.power(2.0 / (kappa + 1.0), 1.0 / (kappa - 1.0)) * ca.sqrt(kappa / (kappa + 1.0))


@elementwise
def psi(r: Any, kappa: Any) -> Any:
    """Saint-Venant–Wantzel outflow function ``ψ(r)`` of Eq. 1, corrected (§1.3).

    .. math::

        ψ(r) = \\sqrt{\\tfrac{κ}{κ-1}\\left(r^{2/κ} - r^{(κ+1)/κ}\\right)}
        \\quad (r_{crit} < r \\le 1), \\qquad ψ(r) = ψ(r_{crit}) \\quad (r \\le r_{crit})

    The paper prints the subcritical branch with the square root over the first factor
    only, which is discontinuous at ``r_crit``; the correct form puts it over the whole
    product and equals the choked value :func:`psi_choked` at ``r_crit``. Implemented by
    clamping ``r`` to ``[r_crit, 1]`` and evaluating the subcritical branch, which is C¹
    (``dψ/dr = 0`` at ``r_crit``, where the subcritical branch has its maximum).

    The slope is infinite at ``r = 1`` (``ψ ≈ sqrt(1 − r)``); :func:`valve_mass_flow` never
    evaluates ``ψ`` there.

    Parameters
    ----------
    r : float, array_like or casadi.SX
        Pressure ratio ``p_min/p_max`` in ``[0, 1]``; values outside are clamped.
    kappa : float or casadi.SX
        Isentropic exponent, > 1.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        ``ψ(r)`` [-].

    Examples
    --------
    >>> round(psi(0.3, 1.4), 4), round(psi(1.0, 1.4), 4)
    (0.4842, 0.0)
    """
    r_crit = ca.power(2.0 / (kappa + 1.0), kappa / (kappa - 1.0))
    rc = ca.fmin(ca.fmax(r, r_crit), 1.0)
    arg = kappa / (kappa - 1.0) * (ca.power(rc, 2.0 / kappa) - ca.power(rc, (kappa + 1.0) / kappa))
    # fmax: rounding can make arg a tiny negative number close to r = 1.
    return ca.sqrt(ca.fmax(arg, 0.0))


@elementwise
def valve_mass_flow(p_a: Any, p_b: Any, rho_a: Any, rho_b: Any, A_eff: Any, kappa: Any,
                    dp_lin: Any = 200.0) -> Any:
    """Compressible orifice mass flow of Eq. 1, symmetric in direction and regularised.

    .. math::

        \\dot m = \\operatorname{sgn}(p_a - p_b)\\, A_{eff}\\, ψ(p_{min}/p_{max})
                  \\sqrt{2 ρ_{hi} p_{max}}

    positive from ``a`` to ``b``, with ``ρ_hi`` the density on the high-pressure side. Choked
    flow (``p_min/p_max <= r_crit``) does not depend on the low pressure. For small
    differences the law tends to ``A sqrt(2 ρ |Δp|)``, whose slope is infinite at ``Δp = 0``;
    it is regularised as recommended in §1.3:

    * The law is written as ``ṁ = Δp · A ψ(1 − D/P) sqrt(2 ρ P) / D`` with
      ``D = max(|Δp|, dp_lin)`` and ``P = (p_a + p_b)/2 + D/2``. For ``|Δp| >= dp_lin`` this
      *is* Eq. 1 (``D = |Δp|``, ``P = p_max``); for ``|Δp| < dp_lin`` it is the linear law
      through the value at ``|Δp| = dp_lin`` (continuous there; the slope jumps from the
      linear to the square-root law, i.e. the law is C⁰ at ``±dp_lin``).
    * Inside the linear zone the reference pressure ``P`` uses the *mean* pressure and the
      density is blended, ``ρ = w ρ_a + (1 − w) ρ_b`` with ``w = smooth_step((Δp/dp_lin +
      1)/2)`` (``w = 1`` for ``Δp >= dp_lin``), instead of switching ``p_max`` and ``ρ_hi`` at
      ``Δp = 0``. So the law is smooth (C^∞) across ``Δp = 0``, zero at equal pressures, with
      finite derivatives with respect to all arguments, and exactly antisymmetric:
      ``ṁ(a, b) = −ṁ(b, a)``.
    * No square root or power is ever evaluated at 0 (``D >= dp_lin > 0`` and
      ``r <= 1 − dp_lin/P < 1``), so CasADi's derivatives stay finite also in branches that are
      not selected.

    Parameters
    ----------
    p_a, p_b : float, array_like or casadi.SX
        Pressures on both sides [Pa], > 0.
    rho_a, rho_b : float, array_like or casadi.SX
        Densities on both sides [kg/m³].
    A_eff : float, array_like or casadi.SX
        Effective flow area ``f(α)·A_ref`` [m²], >= 0.
    kappa : float or casadi.SX
        Isentropic exponent, > 1 (usually ``medium.kappa``).
    dp_lin : float or casadi.SX, default 200.0
        Half-width of the linear zone [Pa], > 0 (§3: 200 Pa).

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        Mass flow rate from ``a`` to ``b`` [kg/s].

    Examples
    --------
    >>> m = valve_mass_flow(3e5, 1e5, 3.56, 1.19, 1e-4, 1.4)   # choked
    >>> round(m, 5)
    0.07076
    >>> valve_mass_flow(2e5, 2e5, 2.4, 2.4, 1e-4, 1.4)
    0.0
    """
    dp = p_a - p_b
    d = ca.fmax(ca.fabs(dp), dp_lin)
    p_ref = 0.5 * (p_a + p_b) + 0.5 * d
    w = smooth_step(0.5 * (dp / dp_lin + 1.0))
    rho = w * rho_a + (1.0 - w) * rho_b
    return dp * A_eff * psi(1.0 - d / p_ref, kappa) * ca.sqrt(2.0 * rho * p_ref) / d


# ---------------------------------------------------------------------------------------------
# Gas dynamics: Roe flux (§2.1)
# ---------------------------------------------------------------------------------------------


@elementwise
def euler_flux(rho: Any, u: Any, p: Any, kappa: Any) -> tuple[Any, Any, Any]:
    """Physical flux of the 1-D Euler equations ``(ρu, ρu² + p, u(ρE + p))``.

    Parameters
    ----------
    rho, u, p : float, array_like or casadi.SX
        Density [kg/m³], velocity [m/s], pressure [Pa].
    kappa : float or casadi.SX
        Isentropic exponent, > 1.

    Returns
    -------
    tuple
        Mass [kg/(m² s)], momentum [Pa] and energy [W/m²] flux, with
        ``ρE = p/(κ−1) + ρu²/2``.

    Examples
    --------
    >>> euler_flux(1.0, 0.0, 1.0, 1.4)
    (0.0, 1.0, 0.0)
    """
    rho_e = p / (kappa - 1.0) + 0.5 * rho * u * u
    return rho * u, rho * u * u + p, u * (rho_e + p)


@elementwise
def roe_flux(rhoL: Any, uL: Any, pL: Any, rhoR: Any, uR: Any, pR: Any, kappa: Any,
             entropy_fix: Any = 0.1) -> tuple[Any, Any, Any]:
    """Roe's approximate Riemann flux for the 1-D Euler equations, with Harten's entropy fix.

    Roe (1981), as written in srpv-physics.md §2.1:
    ``F = (F(U_L) + F(U_R))/2 − ½ Σ_k |λ̃_k| α_k r_k`` with the Roe averages
    ``ũ, H̃`` (weighted by ``sqrt(ρ)``), ``ρ̃ = sqrt(ρ_L ρ_R)``,
    ``c̃² = (κ−1)(H̃ − ũ²/2)``, eigenvalues ``ũ − c̃, ũ, ũ + c̃``, wave strengths
    ``α₁,₃ = (Δp ∓ ρ̃c̃Δu)/(2c̃²)``, ``α₂ = Δρ − Δp/c̃²`` and eigenvectors
    ``(1, ũ ∓ c̃, H̃ ∓ ũc̃)``, ``(1, ũ, ũ²/2)``.

    Harten's entropy fix replaces ``|λ|`` by ``(λ² + ε²)/(2ε)`` where ``|λ| < ε``, with
    ``ε = entropy_fix · c̃``. It keeps a minimum dissipation in transonic rarefactions
    (where plain Roe admits expansion shocks) and near stagnation (``ũ ≈ 0``), and it is C¹:
    value and slope match ``|λ|`` at ``|λ| = ε``. ``entropy_fix = 0`` gives the plain Roe
    flux.

    With all waves moving right (``ũ − c̃ > ε``) the flux is exactly ``F(U_L)`` (upwinding), and
    ``F(U, U) = F(U)`` (consistency).

    Parameters
    ----------
    rhoL, uL, pL : float, array_like or casadi.SX
        Left state: density [kg/m³], velocity [m/s], pressure [Pa].
    rhoR, uR, pR : float, array_like or casadi.SX
        Right state.
    kappa : float or casadi.SX
        Isentropic exponent, > 1.
    entropy_fix : float or casadi.SX, default 0.1
        Harten's ``ε`` relative to the Roe-averaged speed of sound (§2.1: 0.1), >= 0.

    Returns
    -------
    tuple
        Mass, momentum and energy flux through the face (positive left → right).

    Examples
    --------
    >>> f = roe_flux(1.0, 0.0, 1.0, 0.125, 0.0, 0.1, 1.4)
    >>> [round(v, 4) for v in f]
    [0.3963, 0.55, 1.2959]
    """
    g1 = kappa - 1.0
    eL = pL / g1 + 0.5 * rhoL * uL * uL
    eR = pR / g1 + 0.5 * rhoR * uR * uR
    hL = (eL + pL) / rhoL
    hR = (eR + pR) / rhoR
    sL = ca.sqrt(rhoL)
    sR = ca.sqrt(rhoR)
    u_t = (sL * uL + sR * uR) / (sL + sR)
    h_t = (sL * hL + sR * hR) / (sL + sR)
    rho_t = sL * sR
    c2 = g1 * (h_t - 0.5 * u_t * u_t)
    c_t = ca.sqrt(c2)

    drho = rhoR - rhoL
    du = uR - uL
    dp = pR - pL
    a1 = (dp - rho_t * c_t * du) / (2.0 * c2)
    a2 = drho - dp / c2
    a3 = (dp + rho_t * c_t * du) / (2.0 * c2)

    eps = entropy_fix * c_t
    # Guarded denominator: finite even for entropy_fix = 0, where the branch is never taken.
    eps_den = 2.0 * ca.fmax(eps, 1e-12)

    def fixed_abs(lam: Any) -> Any:
        al = ca.fabs(lam)
        # noEvent: the entropy fix is a regularisation of a smooth flux, not a mode switch
        # (a modelling choice: it generates no state event).
        return ca.if_else(noEvent(al < eps), (lam * lam + eps * eps) / eps_den, al)

    w1 = fixed_abs(u_t - c_t) * a1
    w2 = fixed_abs(u_t) * a2
    w3 = fixed_abs(u_t + c_t) * a3

    fL = (rhoL * uL, rhoL * uL * uL + pL, uL * (eL + pL))
    fR = (rhoR * uR, rhoR * uR * uR + pR, uR * (eR + pR))
    d_mass = w1 + w2 + w3
    d_mom = w1 * (u_t - c_t) + w2 * u_t + w3 * (u_t + c_t)
    d_energy = w1 * (h_t - u_t * c_t) + w2 * (0.5 * u_t * u_t) + w3 * (h_t + u_t * c_t)
    return (0.5 * (fL[0] + fR[0]) - 0.5 * d_mass,
            0.5 * (fL[1] + fR[1]) - 0.5 * d_mom,
            0.5 * (fL[2] + fR[2]) - 0.5 * d_energy)


# ---------------------------------------------------------------------------------------------
# LuGre friction (§2.6; Canudas de Wit et al., IEEE TAC 40(3), 1995)
# ---------------------------------------------------------------------------------------------


@elementwise
def _stribeck_g(v: Any, Fs: Any, Fc: Any, vs: Any) -> Any:
    """Stribeck function ``g(v) = Fc + (Fs − Fc) exp(−(v/vs)²)`` [N]."""
    xi = v / vs
    return Fc + (Fs - Fc) * ca.exp(-xi * xi)


@elementwise
def stribeck(v: Any, Fs: Any, Fc: Any, vs: Any, Fv: Any) -> Any:
    """Steady-state (Stribeck) friction curve ``sgn(v)·g(v) + Fv·v`` of the LuGre model.

    ``g(v) = Fc + (Fs − Fc) exp(−(v/vs)²)``. This is the friction force of LuGre in steady
    sliding at constant ``v`` (``ż = 0``). It is discontinuous at ``v = 0`` (value 0 there) by
    nature; it is meant for tests and plots. In models use :func:`lugre_zdot` and
    :func:`lugre_force`, which are continuous.

    Parameters
    ----------
    v : float, array_like or casadi.SX
        Sliding velocity [m/s].
    Fs, Fc : float or casadi.SX
        Static (breakaway) and Coulomb friction force [N], ``Fs >= Fc > 0``.
    vs : float or casadi.SX
        Stribeck velocity [m/s], > 0.
    Fv : float or casadi.SX
        Viscous friction coefficient [N s/m].

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        Friction force [N], in the direction of ``v`` (it opposes the motion).

    Examples
    --------
    >>> stribeck(0.0, 40.0, 15.0, 0.002, 200.0)
    0.0
    >>> round(stribeck(1.0, 40.0, 15.0, 0.002, 200.0), 6)
    215.0
    """
    return ca.sign(v) * _stribeck_g(v, Fs, Fc, vs) + Fv * v


@elementwise
def lugre_zdot(v: Any, z: Any, Fs: Any, Fc: Any, vs: Any, sigma0: Any) -> Any:
    """Bristle dynamics of the LuGre model, ``ż = v − σ0 |v| z / g(v)``.

    ``g(v) = Fc + (Fs − Fc) exp(−(v/vs)²)``. In steady sliding ``z → sgn(v) g(v)/σ0``; while
    sticking the bristles deflect elastically, ``ż ≈ v`` (pre-sliding displacement
    ``≈ F/σ0``).

    ``|v|`` is the exact absolute value: the right-hand side is Lipschitz continuous (its
    derivative is bounded, and CasADi's derivative of ``|v|`` at 0 is 0), which is all an
    implicit integrator needs. A smooth ``|v|`` is *not* used: a width small enough not to
    change the physics would look like the kink to the solver anyway, and a larger one makes
    the bristles relax while sticking (rate ``σ0 ε/g``), i.e. spurious creep below breakaway.

    Parameters
    ----------
    v : float, array_like or casadi.SX
        Relative sliding velocity [m/s].
    z : float, array_like or casadi.SX
        Mean bristle deflection [m].
    Fs, Fc : float or casadi.SX
        Static (breakaway) and Coulomb friction force [N], ``Fs >= Fc > 0``.
    vs : float or casadi.SX
        Stribeck velocity [m/s], > 0.
    sigma0 : float or casadi.SX
        Bristle stiffness [N/m], > 0.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        ``dz/dt`` [m/s].

    Examples
    --------
    >>> lugre_zdot(0.01, 0.0, 40.0, 15.0, 0.002, 2.5e6)
    0.01
    """
    return v - sigma0 * ca.fabs(v) * z / _stribeck_g(v, Fs, Fc, vs)


@elementwise
def lugre_force(v: Any, z: Any, zdot: Any, sigma0: Any, sigma1: Any, Fv: Any) -> Any:
    """Friction force of the LuGre model, ``F = σ0 z + σ1 ż + Fv v``.

    Positive in the direction of ``v``: it is subtracted in the force balance of the sliding
    body (Eq. 3: ``− F_friction``). The dissipated power is ``F·v``.

    Parameters
    ----------
    v : float, array_like or casadi.SX
        Relative sliding velocity [m/s].
    z : float, array_like or casadi.SX
        Mean bristle deflection [m].
    zdot : float, array_like or casadi.SX
        Its time derivative [m/s], from :func:`lugre_zdot` (or the state derivative).
    sigma0 : float or casadi.SX
        Bristle stiffness [N/m].
    sigma1 : float or casadi.SX
        Bristle (micro-)damping [N s/m].
    Fv : float or casadi.SX
        Viscous friction coefficient [N s/m].

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        Friction force [N].

    Examples
    --------
    >>> round(lugre_force(0.0, 1e-5, 0.0, 2.5e6, 1000.0, 200.0), 9)
    25.0
    """
    return sigma0 * z + sigma1 * zdot + Fv * v


@elementwise
def lugre_friction(v: Any, z: Any, Fs: Any, Fc: Any, vs: Any, sigma0: Any, sigma1: Any,
                   Fv: Any) -> tuple[Any, Any]:
    """Both LuGre equations at once: ``(ż, F)`` from :func:`lugre_zdot` and :func:`lugre_force`.

    Parameters
    ----------
    v, z : float, array_like or casadi.SX
        Sliding velocity [m/s] and bristle deflection [m].
    Fs, Fc, vs, sigma0, sigma1, Fv : float or casadi.SX
        The six LuGre constants, see :func:`lugre_zdot` and :func:`lugre_force`.

    Returns
    -------
    tuple
        ``(zdot, F)``: bristle velocity [m/s] and friction force [N].

    Examples
    --------
    >>> zdot, F = lugre_friction(0.0, 1e-5, 40.0, 15.0, 0.002, 2.5e6, 1000.0, 200.0)
    >>> zdot, round(F, 9)
    (0.0, 25.0)
    """
    zdot = lugre_zdot(v, z, Fs, Fc, vs, sigma0)
    return zdot, lugre_force(v, z, zdot, sigma0, sigma1, Fv)


# ---------------------------------------------------------------------------------------------
# Boundary and small-pipe laws (§2.1 outlet, §2.5 sensing line and pressure reducers)
# ---------------------------------------------------------------------------------------------


@elementwise
def quadratic_resistance_pressure(u: Any, p_nom: Any, u_nom: Any, eps: Any = 1e-3) -> Any:
    """Outlet ghost-cell pressure of the quadratic resistance, ``p_e = p_nom·ξ·|ξ|``.

    ``ξ = u/u_nom`` (§2.1: "quadratic resistance normalised to 10 m/s at 1 bar",
    ``p_nom = 1e5`` Pa, ``u_nom = 10`` m/s). ``|ξ|`` is :func:`smooth_abs` with width ``eps``
    (relative to ``u_nom``): ``ξ|ξ|`` is already C¹, the smooth version is C^∞ and has the
    non-zero slope ``p_nom·eps/u_nom`` at ``u = 0``, so the boundary condition does not lose
    its stiffness at zero flow. The smoothing adds at most ``p_nom·eps²/2`` (0.05 Pa with the
    defaults) to the exact ``p_nom·ξ|ξ|``.

    Parameters
    ----------
    u : float, array_like or casadi.SX
        Velocity at the outlet [m/s], positive out of the pipe.
    p_nom : float or casadi.SX
        Pressure at the nominal velocity [Pa].
    u_nom : float or casadi.SX
        Nominal velocity [m/s], > 0.
    eps : float or casadi.SX, default 1e-3
        Smoothing width of ``|ξ|``, dimensionless, > 0.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        Pressure [Pa] (odd in ``u``).

    Examples
    --------
    >>> round(quadratic_resistance_pressure(10.0, 1e5, 10.0), 3)
    100000.05
    """
    xi = u / u_nom
    return p_nom * xi * smooth_abs(xi, eps)


@elementwise
def sensing_line_resistances(rho: Any, mu: Any, d: Any, L: Any,
                             zeta: Any) -> tuple[Any, Any]:
    """Laminar and turbulent resistance of a capillary, ``(R_lam, R_t)`` (§2.5).

    ``R_lam = 128 μ L/(π d⁴ ρ)`` (Hagen–Poiseuille, in mass flow) and
    ``R_t = ζ/(2 ρ A²)``, ``A = π d²/4``, so that ``Δp = R_lam ṁ + R_t ṁ|ṁ|``.

    Parameters
    ----------
    rho : float, array_like or casadi.SX
        Gas density [kg/m³].
    mu : float or casadi.SX
        Dynamic viscosity [Pa s].
    d, L : float or casadi.SX
        Line diameter and length [m].
    zeta : float or casadi.SX
        Loss coefficient of the turbulent part [-].

    Returns
    -------
    tuple
        ``R_lam`` [1/(m s)] and ``R_t`` [1/(kg m)].

    Examples
    --------
    >>> R_lam, R_t = sensing_line_resistances(2.4, 1.8e-5, 1.2e-3, 1.0, 1.5)
    >>> f"{R_lam:.4g}"
    '1.474e+08'
    """
    area = ca.pi * d * d / 4.0
    r_lam = 128.0 * mu * L / (ca.pi * d**4 * rho)
    r_t = zeta / (2.0 * rho * area * area)
    return r_lam, r_t


@elementwise
def sensing_line_flow(dp: Any, rho: Any, mu: Any, d: Any, L: Any, zeta: Any) -> Any:
    """Mass flow through the sensing line, ``Δp = R_lam ṁ + R_t ṁ|ṁ|`` solved for ``ṁ``.

    Explicit root of the quadratic in its cancellation-free form (§2.5)
    ``ṁ = 2Δp / (R_lam + sqrt(R_lam² + 4 R_t |Δp|))``: it does not subtract two nearly equal
    numbers at small ``Δp`` (as ``(−R_lam + sqrt(...))/(2R_t)`` would), stays valid for
    ``R_t = 0``, is odd in ``Δp`` and C¹ at ``Δp = 0`` (slope ``1/R_lam``) because the square
    root's argument stays ``>= R_lam² > 0``. Requires ``mu > 0``.

    Parameters
    ----------
    dp : float, array_like or casadi.SX
        Pressure difference along the line [Pa], positive in flow direction.
    rho : float, array_like or casadi.SX
        Gas density [kg/m³] (e.g. of the upstream or the mean state).
    mu : float or casadi.SX
        Dynamic viscosity [Pa s], > 0.
    d, L : float or casadi.SX
        Line diameter and length [m] (§3: 1.2 mm, 1 m).
    zeta : float or casadi.SX
        Loss coefficient of the turbulent part [-] (§3: 1.5).

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        Mass flow rate [kg/s].

    Examples
    --------
    >>> sensing_line_flow(0.0, 2.4, 1.8e-5, 1.2e-3, 1.0, 1.5)
    0.0
    """
    r_lam, r_t = sensing_line_resistances(rho, mu, d, L, zeta)
    return 2.0 * dp / (r_lam + ca.sqrt(r_lam * r_lam + 4.0 * r_t * ca.fabs(dp)))


@elementwise
def reducer_opening(x: Any) -> Any:
    """Normalised opening of a pressure-reducer orifice, the C¹ :func:`smooth_step` (§2.5).

    Parameters
    ----------
    x : float, array_like or casadi.SX
        Normalised control error, e.g. ``(p_set − δ − p_u)/b`` for the supply orifice.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        Opening in ``[0, 1]``; the effective area is ``A_max·opening``.

    Examples
    --------
    >>> reducer_opening(0.5)
    0.5
    """
    return smooth_step(x)


@elementwise
def reducer_openings(p: Any, p_set: Any, delta: Any, band: Any) -> tuple[Any, Any]:
    """Openings ``(y_sup, y_vent)`` of the supply and vent orifice of the reducers (§2.5).

    ``y_sup = smooth_step((p_set − δ − p)/b)`` and ``y_vent = smooth_step((p − p_set − δ)/b)``.
    Both are 0 inside ``[p_set − δ, p_set + δ]`` (closed upper chamber: gas spring) and ramp
    up over the proportional band ``b`` outside it.

    Parameters
    ----------
    p : float, array_like or casadi.SX
        Sensed (upper-chamber or pilot) pressure [Pa].
    p_set : float or casadi.SX
        Set pressure [Pa].
    delta : float or casadi.SX
        Half-width of the dead interval [Pa] (§3: 3000 Pa).
    band : float or casadi.SX
        Proportional band [Pa], > 0 (§3: 5000 Pa).

    Returns
    -------
    tuple
        ``(y_sup, y_vent)`` in ``[0, 1]``.

    Examples
    --------
    >>> reducer_openings(2.0e5, 2.0e5, 3000.0, 5000.0)
    (0.0, 0.0)
    """
    return (smooth_step((p_set - delta - p) / band), smooth_step((p - p_set - delta) / band))


# ---------------------------------------------------------------------------------------------
# Slider-crank mechanism (§2.3), closed forms for testing the multibody model
# ---------------------------------------------------------------------------------------------


@elementwise
def mechanism_phi(s: Any, r: Any, L: Any) -> Any:
    """Lever angle ``φ(s)`` of the slider-crank in closed form (§2.3).

    Geometry: shaft at the origin, lever pin ``B = (r cos φ, r sin φ)``, piston pin
    ``A = (r, −L + s)`` on the cylinder axis ``x = r``, rod length ``L``. The loop closure
    ``|B − A| = L`` reads ``P sin φ + Q cos φ = W`` with ``c = L − s``, ``P = 2rc``,
    ``Q = −2r²``, ``W = L² − c² − 2r²``, hence ``φ = asin(W/sqrt(P² + Q²)) − atan2(Q, P)``
    (the branch through ``φ = 0`` at ``s = 0``). The valve angle is ``α = 45° − φ``.

    Parameters
    ----------
    s : float, array_like or casadi.SX
        Piston position [m], positive up (closing).
    r : float or casadi.SX
        Lever radius [m] (§3: 0.035 m).
    L : float or casadi.SX
        Rod length [m] (§3: 0.10 m).

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        Lever angle ``φ`` [rad].

    Examples
    --------
    >>> abs(mechanism_phi(0.0, 0.035, 0.1)) < 1e-15
    True
    """
    c = L - s
    big_p = 2.0 * r * c
    big_q = -2.0 * r * r
    big_w = L * L - c * c - 2.0 * r * r
    return ca.asin(big_w / ca.sqrt(big_p * big_p + big_q * big_q)) - ca.atan2(big_q, big_p)


@elementwise
def mechanism_s(phi: Any, r: Any, L: Any) -> Any:
    """Piston position ``s(φ)``, the inverse of :func:`mechanism_phi` (§2.3).

    From the loop closure, ``L − s = −r sin φ + sqrt(L² − r²(1 − cos φ)²)`` (rod pointing
    up from the piston pin).

    Parameters
    ----------
    phi : float, array_like or casadi.SX
        Lever angle [rad].
    r, L : float or casadi.SX
        Lever radius and rod length [m].

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        Piston position ``s`` [m].

    Examples
    --------
    >>> mechanism_s(0.0, 0.035, 0.1)
    0.0
    """
    k = r * (1.0 - ca.cos(phi))
    return L + r * ca.sin(phi) - ca.sqrt(L * L - k * k)


@elementwise
def transmission_ratio(s: Any, r: Any, L: Any) -> Any:
    """Transmission ratio ``dφ/ds = (r sin φ + c)/(r (r sin φ + c cos φ))`` (§2.3).

    ``c = L − s`` and ``φ = mechanism_phi(s, r, L)``; obtained by implicit differentiation
    of the loop closure. About ``1/r`` near ``s = 0``. By virtual work the joint force on the
    piston is ``T_shaft · dφ/ds``.

    Parameters
    ----------
    s : float, array_like or casadi.SX
        Piston position [m].
    r, L : float or casadi.SX
        Lever radius and rod length [m].

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        ``dφ/ds`` [rad/m].

    Examples
    --------
    >>> round(transmission_ratio(0.0, 0.035, 0.1) * 0.035, 12)
    1.0
    """
    c = L - s
    phi = mechanism_phi(s, r, L)
    rs = r * ca.sin(phi)
    return (rs + c) / (r * (rs + c * ca.cos(phi)))
