"""Periodic orbits (acausal.analysis.periodic_orbit) against published values, closed forms
and independent scipy integrations.

* Van der Pol, ``mu = 1``: the period 6.663286859323130 (published high-precision value,
  e.g. Hairer, Norsett & Wanner, Solving ODEs I); the nontrivial Floquet multiplier is
  ``exp(integral over one period of div f = mu (1 - x^2))`` (Liouville: the product of the
  multipliers is the determinant of the monodromy matrix, the trivial one is 1), the
  integral computed with scipy's solve_ivp along the orbit.
* A cycle that is linear in polar coordinates, ``dr/dt = a r (1 - r^2)``,
  ``dtheta/dt = omega`` written in Cartesian form ``x' = a x (1 - r^2) - omega y``,
  ``y' = a y (1 - r^2) + omega x``: the cycle ``r = 1`` has period ``2 pi / omega``; the
  radial perturbation obeys ``d(dr)/dt = a (1 - 3 r^2) dr = -2 a dr``, so the nontrivial
  multiplier is ``exp(-2 a 2 pi / omega)``. Also with ``r^2`` through a torn block.
* Van der Pol, ``mu = 10`` (stiff relaxation cycle): multiple shooting against the period
  of a long scipy Radau run measured from its zero crossings.
* Newton-Picard on the return map (``method="newton_picard"``): the same published period
  and Liouville multiplier, both multipliers of a three-state cycle in closed form, the
  torn-block cycle.
* Design sensitivities (``orbit_sensitivities``) on the Hopf normal form, whose cycle has the
  radius ``sqrt(mu)`` and the period ``2 pi / omega``.
"""

from __future__ import annotations

import math
import shutil

import matplotlib
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.analysis import PeriodicOrbit, periodic_orbit
from acausal.errors import OptionError, OrbitError, ParameterError, SolverError, UnknownNameError
from acausal.solvers.reference_problems import bouncing_ball

matplotlib.use("Agg")

VDP_PERIOD_MU1 = 6.663286859323130  # published (high-precision computation)


class VanDerPol(Model):
    """``x'' - mu (1 - x^2) x' + x = 0`` as ``x' = y``, ``y' = mu (1 - x^2) y - x``."""

    mu = Parameter(1.0)
    x = Variable(start=2.0, fixed=True)
    y = Variable(start=0.0, fixed=True)

    def equations(self):
        yield der(self.x) == self.y
        yield der(self.y) == self.mu * (1 - self.x**2) * self.y - self.x


class PolarCycle(Model):
    """``dr/dt = a r (1 - r^2)``, ``dtheta/dt = omega`` in Cartesian form; ``r2`` is an
    algebraic variable (an output along the orbit: 1 on the cycle)."""

    a = Parameter(1.0)
    omega = Parameter(2.0)
    x = Variable(start=0.5, fixed=True)
    y = Variable(start=0.0, fixed=True)
    r2 = Variable()

    def equations(self):
        yield self.r2 == self.x**2 + self.y**2
        yield der(self.x) == self.a * self.x * (1 - self.r2) - self.omega * self.y
        yield der(self.y) == self.a * self.y * (1 - self.r2) + self.omega * self.x


class TornPolarCycle(Model):
    """The polar cycle with ``r^2`` from the torn block ``w^3 + w = s^3 + s`` (monotone,
    so ``w = s = x^2 + y^2``; the compiler cannot solve the cubic)."""

    a = Parameter(0.5)
    omega = Parameter(3.0)
    x = Variable(start=1.2, fixed=True)
    y = Variable(start=0.0, fixed=True)
    s = Variable()
    w = Variable(start=1.0)

    def equations(self):
        yield self.s == self.x**2 + self.y**2
        yield self.w**3 + self.w == self.s**3 + self.s
        yield der(self.x) == self.a * self.x * (1 - self.w) - self.omega * self.y
        yield der(self.y) == self.a * self.y * (1 - self.w) + self.omega * self.x


class Forced(Model):
    """A driven oscillator: not autonomous (unless the drive's amplitude is zero)."""

    omega = ac.Constant(1.0, unit="rad/s")
    amp = Parameter(1.0)
    x = Variable(start=0.0, fixed=True)
    v = Variable(start=0.0, fixed=True)

    def equations(self):
        yield der(self.x) == self.v
        yield der(self.v) == -self.x + self.amp * ac.sin(self.omega * ac.time)


@pytest.fixture(scope="module")
def vdp():
    return ac.compile(VanDerPol)


def _vdp_rhs(mu):
    def f(t, u):
        x, y = u[0], u[1]
        return [y, mu * (1 - x * x) * y - x, mu * (1 - x * x)]
    return f


def test_van_der_pol_period_and_floquet_multipliers(vdp):
    po = periodic_orbit(vdp, 6.5, rtol=1e-10, atol=1e-12, tol=1e-8)
    assert isinstance(po, PeriodicOrbit)
    assert po.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-8)
    assert abs(po.trivial_multiplier - 1.0) < 1e-6
    # Liouville along the orbit, integrated independently by scipy
    sol = solve_ivp(_vdp_rhs(1.0), (0.0, po.period), [po.x0["x"], po.x0["y"], 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-12)
    expected = math.exp(sol.y[2, -1])
    other = po.nontrivial_multipliers
    assert other.shape == (1,) and abs(other[0].imag) < 1e-12
    assert other[0].real == pytest.approx(expected, rel=1e-5)
    assert po.stable
    # the scipy trajectory closes on itself and matches the orbit's
    assert sol.y[:2, -1] == pytest.approx(sol.y[:2, 0], abs=1e-7)
    ref = solve_ivp(_vdp_rhs(1.0), (0.0, po.period), [po.x0["x"], po.x0["y"], 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-12, t_eval=po.time)
    assert np.max(np.abs(po["x"] - ref.y[0])) < 1e-6
    assert np.max(np.abs(po["y"] - ref.y[1])) < 1e-6
    assert po.time[0] == 0.0 and po.time[-1] == pytest.approx(po.period)


def test_van_der_pol_from_a_simulation_with_a_section(vdp):
    res = vdp.simulate(30.0)
    po = periodic_orbit(vdp, 7.0, res, section=("x", 0.0), rtol=1e-10, atol=1e-12,
                        tol=1e-8, solver="cvodes")
    assert po.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-7)
    assert po.x0["x"] == pytest.approx(0.0, abs=1e-10)
    # on the limit cycle of mu = 1 the crossing of x = 0 has |y| = 2.1727 (the amplitude
    # of y); checked against scipy: integrate to the next crossing of x = 0
    sol = solve_ivp(_vdp_rhs(1.0), (0.0, 20.0), [2.0, 0.0, 0.0], method="DOP853",
                    rtol=1e-12, atol=1e-12, events=lambda t, u: u[0], dense_output=True)
    y_at_crossings = np.abs(sol.y_events[0][-2:, 1])
    assert abs(po.x0["y"]) == pytest.approx(y_at_crossings[-1], rel=1e-6)


def test_multiple_shooting_matches_published_period(vdp):
    po = periodic_orbit(vdp, 6.0, {"x": 1.5, "y": 0.5}, method="multiple_shooting",
                        n_segments=5, rtol=1e-10, atol=1e-12, tol=1e-8)
    assert po.n_segments == 5
    assert po.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-8)
    assert abs(po.trivial_multiplier - 1.0) < 1e-6


def test_polar_cycle_closed_form():
    model = ac.compile(PolarCycle)
    omega, a = 1.5, 0.4
    T = 2 * math.pi / omega
    po = periodic_orbit(model, 0.8 * T, {"x": 0.7, "y": 0.2}, params={"omega": omega, "a": a},
                        rtol=1e-10, atol=1e-12, tol=1e-8)
    assert po.period == pytest.approx(T, rel=1e-8)
    assert po.nontrivial_multipliers[0].real == pytest.approx(math.exp(-2 * a * T), rel=1e-5)
    assert abs(po.trivial_multiplier - 1.0) < 1e-6
    assert po.stable
    # the algebraic variable along the orbit: r^2 = 1
    assert np.max(np.abs(po["r2"] - 1.0)) < 1e-6
    df = po.to_pandas(["x", "y", "r2"])
    assert list(df.columns) == ["x", "y", "r2"] and len(df) == len(po.time)
    ax = po.plot(["x", "y"])
    assert ax is not None


def test_unstable_cycle_is_reported_unstable():
    """``a < 0``: the cycle repels (multiplier ``exp(+2 |a| T)`` > 1); time-reversal of the
    stable one, found by Newton all the same."""
    model = ac.compile(PolarCycle)
    omega, a = 2.0, -0.3
    T = 2 * math.pi / omega
    po = periodic_orbit(model, T * 1.1, {"x": 1.05, "y": 0.0}, params={"omega": omega, "a": a},
                        rtol=1e-10, atol=1e-12, tol=1e-8)
    assert po.period == pytest.approx(T, rel=1e-8)
    assert not po.stable
    assert po.floquet_multipliers[0].real == pytest.approx(math.exp(2 * 0.3 * T), rel=1e-5)


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
@pytest.mark.parametrize("method", ["shooting", "multiple_shooting"])
def test_torn_block_cycle(solver, method):
    model = ac.compile(TornPolarCycle)
    assert model.problem.n_z >= 1  # the cubic stays a torn block
    a, omega = 0.5, 3.0
    T = 2 * math.pi / omega
    po = periodic_orbit(model, 1.1 * T, solver=solver, method=method, rtol=1e-8,
                        atol=1e-10, tol=1e-7)
    assert po.period == pytest.approx(T, rel=1e-6)
    assert po.nontrivial_multipliers[0].real == pytest.approx(math.exp(-2 * a * T), rel=1e-4)
    assert np.max(np.abs(po["w"] - 1.0)) < 1e-6
    assert np.max(np.abs(po["s"] - 1.0)) < 1e-6


def _scipy_period(mu: float) -> float:
    def upward(t, u):
        return u[0]
    upward.direction = 1.0
    sol = solve_ivp(lambda t, u: [u[1], mu * (1 - u[0] ** 2) * u[1] - u[0]], (0.0, 120.0),
                    [2.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-11, events=upward)
    up = sol.t_events[0]
    return float(np.mean(np.diff(up[-4:])))


def test_stiff_van_der_pol_multiple_shooting(vdp):
    """``mu = 10``: a relaxation cycle (nontrivial multiplier ~1e-19); the period from the
    upward zero crossings of scipy's DOP853 after a transient (the last three periods of
    120 s; 19.07837 s)."""
    expected = _scipy_period(10.0)
    res = vdp.simulate(60.0, params={"mu": 10.0})
    po = periodic_orbit(vdp, 19.0, res, method="multiple_shooting", n_segments=8,
                        rtol=1e-9, atol=1e-10, tol=1e-6)
    assert po.period == pytest.approx(expected, rel=1e-6)
    assert po.stable and abs(po.trivial_multiplier - 1.0) < 1e-5
    single = periodic_orbit(vdp, 19.0, res, rtol=1e-9, atol=1e-10, tol=1e-6)
    assert single.period == pytest.approx(expected, rel=1e-6)


# ---------------------------------------------------------------------- errors
def test_period_guess_from_which_newton_fails(vdp):
    with pytest.raises(OrbitError) as err:
        periodic_orbit(vdp, 6.5, max_iter=1)
    assert isinstance(err.value, SolverError)
    assert err.value.residual > 0 and math.isfinite(err.value.residual)
    assert "no convergence in 1 iterations" in str(err.value)
    # from 0.3 s Newton heads for the trivial solution T = 0 (x(T) = x(0) for T -> 0)
    with pytest.raises(OrbitError) as err:
        periodic_orbit(vdp, 0.3)
    assert math.isfinite(err.value.residual) and err.value.period < 0.3
    assert "residual" in str(err.value)


def test_start_at_an_equilibrium(vdp):
    with pytest.raises(OrbitError, match="equilibrium"):
        periodic_orbit(vdp, 6.5, {"x": 0.0, "y": 0.0})


def test_unknown_names(vdp):
    with pytest.raises(UnknownNameError) as err:
        periodic_orbit(vdp, 6.5, {"xx": 1.0})
    assert err.value.suggestions == ["x"] and "xx" in str(err.value)
    with pytest.raises(UnknownNameError) as err:
        periodic_orbit(vdp, 6.5, section=("yy", 0.0))
    assert "y" in err.value.suggestions
    with pytest.raises(ParameterError, match="muu"):
        periodic_orbit(vdp, 6.5, params={"muu": 2.0})
    with pytest.raises(OptionError, match="not a state"):
        periodic_orbit(ac.compile(PolarCycle), 3.0, section={"r2": 1.0})
    with pytest.raises(OptionError, match="multiple_shooting"):
        periodic_orbit(vdp, 6.5, method="multiple_shoting")


def test_unsupported_models(vdp):
    with pytest.raises(OptionError, match="not supported yet"):
        periodic_orbit(bouncing_ball(), 1.0)
    forced = ac.compile(Forced)
    with pytest.raises(OptionError, match="autonomous"):
        periodic_orbit(forced, 6.0)
    # without the drive the model is autonomous, but the harmonic oscillator has no
    # isolated cycle: from a period guess of 6 (not 2 pi) Newton's minimum-norm steps go to
    # the only solution of x(6) = x(0), the equilibrium, which is reported
    with pytest.raises(OrbitError, match="equilibrium"):
        periodic_orbit(forced, 6.0, {"x": 1.0}, params={"amp": 0.0})
    with pytest.raises(OptionError, match="positive"):
        periodic_orbit(vdp, -1.0)


def test_progress_prints_each_iteration(vdp, capsys):
    po = periodic_orbit(vdp, 6.5, progress=True)
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "iteration" in ln]
    assert len(lines) == po.iterations + 1
    assert "residual" in lines[0]


def test_reuse_jacobian_finds_the_same_orbit(vdp):
    """Chord steps (the Newton matrix kept while it converges) end at the published period
    too, with the monodromy matrix recomputed at the solution."""
    full = periodic_orbit(vdp, 6.5, rtol=1e-10, atol=1e-12, tol=1e-8)
    chord = periodic_orbit(vdp, 6.5, rtol=1e-10, atol=1e-12, tol=1e-8, reuse_jacobian=True)
    assert chord.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-8)
    assert chord.stats["jacobian_evaluations"] <= full.stats["jacobian_evaluations"]
    assert chord.nontrivial_multipliers[0].real == pytest.approx(
        full.nontrivial_multipliers[0].real, rel=1e-5)



def test_central_differences_approximate_the_monodromy(vdp):
    """``jacobian="central_differences"`` (for large models): the same orbit; multipliers
    within 1e-4 of the exact ones (step 1e-4, rtol 1e-10: error ~ rtol / step)."""
    exact = periodic_orbit(vdp, 6.5, rtol=1e-10, atol=1e-12, tol=1e-8)
    fd = periodic_orbit(vdp, 6.5, rtol=1e-10, atol=1e-12, tol=1e-8,
                        jacobian="central_differences")
    assert fd.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-8)
    assert np.max(np.abs(fd.floquet_multipliers - exact.floquet_multipliers)) < 1e-4
    assert fd.stats["jacobian"] == "central_differences"
    with pytest.raises(OptionError, match="jacobian"):
        periodic_orbit(vdp, 6.5, jacobian="numeric")


# ---------------------------------------------------------------------- Newton-Picard
class SlowPolarCycle(Model):
    """The polar cycle (``dr/dt = a r (1 - r^2)``, ``dtheta/dt = omega``) and a decoupled
    decay ``w' = -b w``: the nontrivial multipliers are ``exp(-2 a T)`` (radial) and
    ``exp(-b T)``, ``T = 2 pi / omega``; with a small ``a`` the radial one is near 1, so
    plain returns alone would converge slowly."""

    a = Parameter(0.05)
    b = Parameter(1.0)
    omega = Parameter(2 * math.pi)
    x = Variable(start=1.3, fixed=True)
    y = Variable(start=0.0, fixed=True)
    w = Variable(start=0.5, fixed=True)

    def equations(self):
        r2 = self.x**2 + self.y**2
        yield der(self.x) == self.a * self.x * (1 - r2) - self.omega * self.y
        yield der(self.y) == self.a * self.y * (1 - r2) + self.omega * self.x
        yield der(self.w) == -self.b * self.w


class Hopf(Model):
    """The Hopf normal form ``z' = (mu + i omega) z - |z|^2 z``: the cycle ``|z| = sqrt(mu)``
    with period ``2 pi / omega``, so ``d(amplitude of x)/d(mu) = 1 / sqrt(mu)`` (the
    peak-to-peak of ``x`` is ``2 sqrt(mu)``) and ``d(period)/d(omega) = -2 pi / omega^2``;
    the amplitude does not depend on ``omega``, nor the period on ``mu``."""

    mu = Parameter(0.5)
    omega = Parameter(2.0)
    x = Variable(start=0.3, fixed=True)
    y = Variable(start=0.0, fixed=True)

    def equations(self):
        r2 = self.x**2 + self.y**2
        yield der(self.x) == self.mu * self.x - self.omega * self.y - self.x * r2
        yield der(self.y) == self.omega * self.x + self.mu * self.y - self.y * r2


def test_newton_picard_van_der_pol_published_period(vdp):
    """The return map to ``x = 0`` (upwards) from a point off the cycle: the published
    period, and the multiplier (Ritz value, central differences of returns) against
    Liouville's formula integrated by scipy."""
    po = periodic_orbit(vdp, 6.5, {"x": 1.5, "y": 0.5}, method="newton_picard",
                        section=("x", 0.0), rtol=1e-10, atol=1e-12, tol=1e-8, fd_step=1e-3)
    assert po.method == "newton_picard" and "crossed upwards" in po.section
    assert po.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-8)
    assert po.x0["x"] == pytest.approx(0.0, abs=1e-10) and po.x0["y"] > 0
    sol = solve_ivp(_vdp_rhs(1.0), (0.0, po.period), [po.x0["x"], po.x0["y"], 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-12)
    assert sol.y[:2, -1] == pytest.approx(sol.y[:2, 0], abs=1e-7)  # scipy closes it too
    (other,) = po.nontrivial_multipliers
    assert other.real == pytest.approx(math.exp(sol.y[2, -1]), rel=2e-3)
    assert po.stable and po.trivial_multiplier == 1.0
    assert po.time[-1] == pytest.approx(po.period)
    assert po.stats["options"]["method"] == "newton_picard"


def test_newton_picard_from_a_simulation_default_section(vdp):
    res = vdp.simulate(30.0)
    po = periodic_orbit(vdp, 7.0, res, method="newton_picard", rtol=1e-10, atol=1e-12,
                        tol=1e-8)
    assert po.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-8)


@pytest.mark.parametrize("n_subspace", [1, 2])
def test_newton_picard_two_multipliers_closed_form(n_subspace):
    """Both nontrivial multipliers of the three-state cycle against ``exp(-2 a T)`` and
    ``exp(-b T)``; started with a one-dimensional subspace, the Newton part takes the
    radial direction (0.905), and the subspace grows by the direction of ``w`` (0.368, above
    the contraction target 0.5 of the plain returns)."""
    model = ac.compile(SlowPolarCycle)
    po = periodic_orbit(model, 1.1, {"x": 1.3, "y": 0.0, "w": 0.5}, method="newton_picard",
                        section=("y", 0.0), rtol=1e-10, atol=1e-12, tol=1e-8,
                        n_subspace=n_subspace, fd_step=1e-3)
    assert po.period == pytest.approx(1.0, rel=1e-8)
    assert abs(po.x0["w"]) < 1e-7 and po.x0["x"] == pytest.approx(1.0, abs=1e-7)
    expected = [math.exp(-2 * 0.05), math.exp(-1.0)]
    got = np.sort(np.abs(po.nontrivial_multipliers))[::-1]
    assert got == pytest.approx(expected, rel=1e-4)
    assert po.stats["n_subspace"] == 2
    # Newton on the slow direction: far fewer iterations than plain returns would need
    # (0.905^k from a radial error of 0.3 to 1e-8: about 170)
    assert po.iterations <= 8


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_newton_picard_torn_block_cycle(solver):
    model = ac.compile(TornPolarCycle)
    T = 2 * math.pi / 3.0
    po = periodic_orbit(model, 1.1 * T, solver=solver, method="newton_picard", rtol=1e-8,
                        atol=1e-10, tol=1e-7)
    assert po.period == pytest.approx(T, rel=1e-6)
    assert po.nontrivial_multipliers[0].real == pytest.approx(math.exp(-2 * 0.5 * T),
                                                              rel=2e-2)
    assert np.max(np.abs(po["w"] - 1.0)) < 1e-6


def test_newton_picard_section_never_crossed(vdp):
    """A section beyond the cycle's range of ``x`` (|x| < 2.01): no return, a named error."""
    with pytest.raises(OrbitError, match="no return to the section"):
        periodic_orbit(vdp, 6.5, {"x": 1.5, "y": 0.5}, method="newton_picard",
                       section=("x", 5.0))
    with pytest.raises(OptionError, match="n_segments"):
        periodic_orbit(vdp, 6.5, method="newton_picard", n_segments=4)


# ---------------------------------------------------------------------- design sensitivities
@pytest.mark.parametrize("method", ["shooting", "newton_picard"])
def test_orbit_sensitivities_hopf_closed_form(method):
    from acausal.analysis import orbit_sensitivities

    model = ac.compile(Hopf)
    mu, omega = 0.5, 2.0
    po = periodic_orbit(model, 3.0, {"x": 0.6, "y": 0.1}, method=method, rtol=1e-10,
                        atol=1e-12, tol=1e-8, n_points=401)
    s = orbit_sensitivities(model, po, ["mu", "omega", ("mu", "omega")], ["x"])
    assert s.amplitude["x"] == pytest.approx(2 * math.sqrt(mu), rel=1e-7)
    assert s.d_amplitude["x"]["mu"] == pytest.approx(1 / math.sqrt(mu), rel=1e-5)
    assert abs(s.d_amplitude["x"]["omega"]) < 1e-6
    assert s.d_period["omega"] == pytest.approx(-2 * math.pi / omega**2, rel=1e-5)
    assert abs(s.d_period["mu"]) < 1e-6
    # a group scales both by one factor, per unit of its first member (mu):
    # d/d(eps) / mu = (mu dT/dmu + omega dT/domega) / mu = -2 pi / (omega mu)
    assert s.d_period["mu + omega"] == pytest.approx(-2 * math.pi / (omega * mu), rel=1e-5)
    df = s.to_pandas()
    assert df.loc["omega", "rel d(period)"] == pytest.approx(-1.0, rel=1e-5)
    assert df.loc["mu", "rel d(amplitude x)"] == pytest.approx(0.5, rel=1e-5)


def test_orbit_sensitivities_errors(vdp):
    from acausal.analysis import orbit_sensitivities

    po = periodic_orbit(vdp, 6.5)
    with pytest.raises(ParameterError, match="muu"):
        orbit_sensitivities(vdp, po, ["muu"])
    with pytest.raises(UnknownNameError, match="xx"):
        orbit_sensitivities(vdp, po, ["mu"], ["xx"])


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
def test_codegen_newton_picard_and_no_exact_sensitivities(vdp):
    """``codegen=True`` (the model functions as compiled C) integrates the return map to the
    published period; the compiled oracle has no derivatives, so exact shooting asks for
    central differences or Newton-Picard by name."""
    po = periodic_orbit(vdp, 6.5, {"x": 1.5, "y": 0.5}, method="newton_picard",
                        section=("x", 0.0), rtol=1e-10, atol=1e-12, tol=1e-8, codegen=True)
    assert po.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-8)
    assert po.stats["codegen"] is True
    with pytest.raises(OptionError, match="codegen=True has no exact sensitivities"):
        periodic_orbit(vdp, 6.5, codegen=True)
    fd = periodic_orbit(vdp, 6.5, rtol=1e-10, atol=1e-12, tol=1e-8, codegen=True,
                        jacobian="central_differences")
    assert fd.period == pytest.approx(VDP_PERIOD_MU1, abs=1e-8)
