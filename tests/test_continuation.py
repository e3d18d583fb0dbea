"""Continuation of equilibria and periodic orbits (acausal.analysis.continuation) against
closed forms.

* Fold ``x' = p - x^2``: equilibria ``x = +-sqrt(p)`` for ``p >= 0``, a fold at ``p = 0``;
  the Jacobian ``-2x``: stable on ``x > 0``, unstable on ``x < 0``.
* Hopf normal form ``x' = mu x - w y - x r^2``, ``y' = w x + mu y - y r^2``: the origin's
  eigenvalues ``mu +- i w`` (Hopf at ``mu = 0``, frequency ``w``); the cycle ``r = sqrt(mu)``
  with period ``2 pi / w`` and, from ``r' = r (mu - r^2)`` linearized at the cycle
  (``mu - 3 r^2 = -2 mu``), the nontrivial multiplier ``exp(-4 pi mu / w)``.
* Brusselator ``x' = a - (b + 1) x + x^2 y``, ``y' = b x - x^2 y``: equilibrium ``(a, b/a)``,
  trace ``b - 1 - a^2`` and determinant ``a^2``: Hopf at ``b = 1 + a^2`` with ``omega = a``.
* Bautin-type radial form ``r' = r (mu + 2 r^2 - r^4)``, ``theta' = w`` in Cartesian form:
  the origin loses stability at ``mu = 0`` (subcritical Hopf), the cycles
  ``r^2 = 1 +- sqrt(1 + mu)`` meet in a fold of cycles at ``mu = -1``, ``r = 1``; the radial
  linearization ``4 r^2 (1 - r^2)`` gives the multiplier ``exp(4 r^2 (1 - r^2) 2 pi / w)``
  (inner cycles unstable, outer stable).
* The same with ``w = 0.25`` by multiple shooting: the inner cycles' multiplier reaches
  ``exp(8 pi)``.
* Van der Pol: the origin's Hopf point at ``mu = 0`` (``omega = 1``), degenerate (a linear
  centre: cycles of every amplitude with period ``2 pi``); the cycle's period at ``mu = 1``
  (published 6.663286859323130) and, at small ``mu``, amplitude 2 and period
  ``2 pi (1 + mu^2 / 16)`` (averaging); and ``periodic_orbit`` at ``mu = 0.7``.
* Period doubling and Neimark-Sacker: a cycle ``r = 1``, ``z = 0`` with ``theta' = w`` whose
  transverse coordinates ``(a, b) = (r - 1, z)`` obey a linear system in a frame turning with
  the angle: by ``theta / 2`` with rates ``(mu, -1)`` (one turn of the cycle turns the frame
  by pi: multipliers ``-exp(mu T)``, ``-exp(-T)``, a flip at ``mu = 0``), or by ``q theta``
  with rate ``mu`` (multipliers ``exp(mu T) exp(+-2 pi i q)``, a pair crossing the unit
  circle at ``mu = 0``). Their transverse dynamics are exactly linear, so no period-doubled
  or torus branch is born: the test is the detection on the primary branch. A published
  period-doubling case with a clean closed form (Rossler's cascade has none) was not found.
"""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.analysis import ContinuationResult, continuation, periodic_orbit
from acausal.errors import (
    ContinuationError,
    OptionError,
    ParameterError,
    SolverError,
    UnknownNameError,
)
from acausal.solvers.reference_problems import bouncing_ball

matplotlib.use("Agg")


class Fold(Model):
    """``x' = p - x^2``."""

    p = Parameter(1.0)
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == self.p - self.x**2


class HopfNormalForm(Model):
    """The Hopf normal form, supercritical (cycle ``r = sqrt(mu)``)."""

    mu = Parameter(-0.5)
    w = Parameter(2.0)
    x = Variable(start=0.1)
    y = Variable(start=0.0)

    def equations(self):
        r2 = self.x**2 + self.y**2
        yield der(self.x) == self.mu * self.x - self.w * self.y - self.x * r2
        yield der(self.y) == self.w * self.x + self.mu * self.y - self.y * r2


class TornHopf(Model):
    """The Hopf normal form with ``r^2`` from the torn block ``v^3 + v = s^3 + s`` (the
    compiler cannot solve the cubic; ``v = s``)."""

    mu = Parameter(-0.5)
    w = Parameter(1.5)
    x = Variable(start=0.1)
    y = Variable(start=0.0)
    s = Variable()
    v = Variable(start=0.0)

    def equations(self):
        yield self.s == self.x**2 + self.y**2
        yield self.v**3 + self.v == self.s**3 + self.s
        yield der(self.x) == self.mu * self.x - self.w * self.y - self.x * self.v
        yield der(self.y) == self.w * self.x + self.mu * self.y - self.y * self.v


class Brusselator(Model):
    a = Parameter(1.5)
    b = Parameter(2.0)
    x = Variable(start=1.0)
    y = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == self.a - (self.b + 1) * self.x + self.x**2 * self.y
        yield der(self.y) == self.b * self.x - self.x**2 * self.y


class Bautin(Model):
    """``r' = r (mu + 2 r^2 - r^4)``, ``theta' = w``."""

    mu = Parameter(-0.5)
    w = Parameter(1.0)
    x = Variable(start=0.0)
    y = Variable(start=0.0)

    def equations(self):
        r2 = self.x**2 + self.y**2
        g = self.mu + 2 * r2 - r2**2
        yield der(self.x) == self.x * g - self.w * self.y
        yield der(self.y) == self.y * g + self.w * self.x


class _TransverseCycle(Model):
    """The cycle ``x^2 + y^2 = 1``, ``z = 0`` turning at ``omega``; subclasses give the
    transverse rates ``(da, db)`` of ``a = rho - 1``, ``b = z``."""

    mu = Parameter(-0.5)
    omega = Parameter(1.0)
    x = Variable(start=1.0)
    y = Variable(start=0.0)
    z = Variable(start=0.0)
    rho = Variable()

    def transverse(self, a, b, c, s):
        raise NotImplementedError

    def equations(self):
        yield self.rho == ac.sqrt(self.x**2 + self.y**2)
        c, s = self.x / self.rho, self.y / self.rho
        da, db = self.transverse(self.rho - 1, self.z, c, s)
        yield der(self.x) == da * c - self.omega * self.y
        yield der(self.y) == da * s + self.omega * self.x
        yield der(self.z) == db


class Flip(_TransverseCycle):
    """Frame turning by ``theta / 2``, rates ``(mu, -1)``: ``(a, b)' = (omega / 2) J (a, b)
    + R D R^T (a, b)`` with ``R D R^T = m I + q [[cos theta, sin theta], [sin theta,
    -cos theta]]``, ``m, q = (mu -+ 1) / 2``."""

    def transverse(self, a, b, c, s):
        m, q = (self.mu - 1) / 2, (self.mu + 1) / 2
        da = -(self.omega / 2) * b + (m + q * c) * a + q * s * b
        db = (self.omega / 2) * a + q * s * a + (m - q * c) * b
        return da, db


class Torus(_TransverseCycle):
    """Frame turning by ``q theta`` (``q = 0.3``), rate ``mu``."""

    q = Parameter(0.3)

    def transverse(self, a, b, c, s):
        return (self.mu * a - self.q * self.omega * b, self.q * self.omega * a + self.mu * b)


@pytest.fixture(scope="module")
def fold():
    return ac.compile(Fold)


@pytest.fixture(scope="module")
def hopf():
    return ac.compile(HopfNormalForm)


@pytest.fixture(scope="module")
def hopf_branches(hopf):
    eq = continuation(hopf, "mu", (-0.5, 0.5))
    return eq, eq.switch(range=(-0.5, 0.5))


# ---------------------------------------------------------------------- equilibria
def test_fold_branch_and_stability(fold):
    r = continuation(fold, "p", (-1.0, 2.0))
    assert isinstance(r, ContinuationResult) and r.kind == "equilibrium"
    p, x = r["p"], r["x"]
    assert np.max(np.abs(p - x**2)) < 1e-9                # on x = +-sqrt(p)
    assert x.min() == pytest.approx(-math.sqrt(2.0), abs=1e-9)   # both ends of the range
    assert x.max() == pytest.approx(math.sqrt(2.0), abs=1e-9)
    assert np.all(r.stable == (x > 0)), "stable exactly where -2x < 0"
    folds = r.folds
    assert len(folds) == 1 and folds[0].kind == "fold" and folds[0].located
    assert abs(folds[0].value) < 1e-8 and abs(folds[0].states["x"]) < 1e-4
    assert r.hopf_points == []
    ev = np.array([e[0] for e in r.eigenvalues])
    np.testing.assert_allclose(ev.real, -2 * x, atol=1e-8)
    df = r.to_pandas()
    assert list(df.columns) == ["p", "x", "stable"] and len(df) == len(r)
    assert "reached the end of the range" in r.message


def test_one_direction_and_start_dict(fold):
    r = continuation(fold, "p", (0.5, 2.0), start={"p": 1.0, "x": 0.9}, direction=1)
    assert r["p"][0] == pytest.approx(1.0) and r["p"][-1] == pytest.approx(2.0)
    assert np.all(np.diff(r["p"]) > 0)
    np.testing.assert_allclose(r["x"], np.sqrt(r["p"]), atol=1e-9)


def test_hopf_normal_form_point_and_frequency(hopf_branches):
    eq, _orbits = hopf_branches
    np.testing.assert_allclose(eq["x"], 0.0, atol=1e-12)
    assert np.all(eq.stable == (eq["mu"] < 0))
    (h,) = eq.hopf_points
    assert h.located and abs(h.value) < 1e-9
    assert h.frequency == pytest.approx(2.0, abs=1e-9)
    assert h.period == pytest.approx(math.pi, abs=1e-9)


def test_brusselator_hopf_at_one_plus_a_squared():
    m = ac.compile(Brusselator)
    for a in (1.0, 1.5):
        r = continuation(m, "b", (1.0, 4.0), params={"a": a, "b": 2.0})
        np.testing.assert_allclose(r["x"], a, atol=1e-10)
        np.testing.assert_allclose(r["y"], r["b"] / a, atol=1e-10)
        (h,) = r.hopf_points
        assert h.value == pytest.approx(1 + a**2, abs=1e-8)
        assert h.frequency == pytest.approx(a, abs=1e-8)
        away = np.abs(r["b"] - (1 + a**2)) > 1e-9  # a = 1 starts on the Hopf point
        assert np.all(r.stable[away] == (r["b"] < 1 + a**2)[away])
    # the cycles born there: period 2 pi / a at the Hopf point, growing with b
    o = r.switch(max_steps=15)
    assert o["b"].min() > 1 + a**2 and o["period"][0] == pytest.approx(2 * math.pi / a, rel=1e-3)
    assert np.all(o.stable) and np.all(np.diff(o["amplitude(x)"]) > 0)


def test_torn_block_equilibria_and_orbits():
    """Equilibria with an algebraic unknown in the bordered system; orbits through the torn
    block with IDAS and CVODES (its rootfinder in the right-hand side)."""
    m = ac.compile(TornHopf)
    assert m.problem.n_z >= 1
    eq = continuation(m, "mu", (-0.5, 0.5))
    (h,) = eq.hopf_points
    assert abs(h.value) < 1e-9 and h.frequency == pytest.approx(1.5, abs=1e-9)
    np.testing.assert_allclose(eq["s"], 0.0, atol=1e-12)  # an algebraic variable
    for solver, end in (("idas", 0.3), ("cvodes", 0.1)):
        o = eq.switch(range=(-0.5, end), solver=solver, max_steps=40)
        r = np.hypot(o["x"], o["y"])
        np.testing.assert_allclose(o["mu"], r**2, atol=1e-6)
        assert o["mu"][-1] == pytest.approx(end)
        np.testing.assert_allclose(o["period"], 2 * math.pi / 1.5, rtol=1e-6)


# ---------------------------------------------------------------------- orbits
def test_hopf_normal_form_cycles(hopf_branches):
    _eq, o = hopf_branches
    assert o.kind == "orbit" and len(o) > 5
    mu = o["mu"]
    assert mu.min() > 0 and mu[-1] == pytest.approx(0.5)
    r = np.hypot(o["x"], o["y"])
    # mu = r^2; near the Hopf point mu is determined to about tol / (r T) (the corrector's
    # residual over the periodicity condition's derivative in mu), so compare in mu
    np.testing.assert_allclose(mu, r**2, atol=1e-6)
    np.testing.assert_allclose(r[mu > 0.01], np.sqrt(mu[mu > 0.01]), rtol=1e-6)
    np.testing.assert_allclose(o["amplitude(x)"], r, rtol=1e-3)
    np.testing.assert_allclose(o["period"], math.pi, rtol=1e-7)
    other = np.array([m[np.argmax(np.abs(m - 1.0))] for m in o.multipliers])
    np.testing.assert_allclose(other.real, np.exp(-4 * math.pi * mu / 2.0), rtol=1e-5,
                               atol=1e-7)
    assert np.all(o.stable)
    assert o.special_points == []
    pts = o.points
    assert pts[-1].period == pytest.approx(math.pi, rel=1e-7)
    assert pts[-1].amplitude["y"] == pytest.approx(math.sqrt(0.5), rel=1e-3)


def test_bautin_subcritical_hopf_and_fold_of_cycles():
    m = ac.compile(Bautin)
    eq = continuation(m, "mu", (-1.5, 0.5))
    (h,) = eq.hopf_points
    assert abs(h.value) < 1e-9 and h.frequency == pytest.approx(1.0, abs=1e-9)
    o = eq.switch(range=(-1.5, 0.5))
    mu, r = o["mu"], np.hypot(o["x"], o["y"])
    inner = r < 1
    np.testing.assert_allclose(mu, r**4 - 2 * r**2, atol=1e-6)  # g(r) = 0 on the cycles
    far = np.abs(mu + 1) > 0.01  # r^2 = 1 +- sqrt(1 + mu) is ill-conditioned at the fold
    expected = np.sqrt(1 + np.where(inner, -1, 1) * np.sqrt(np.clip(1 + mu, 0, None)))
    np.testing.assert_allclose(r[far], expected[far], rtol=1e-4, atol=1e-5)
    assert np.all(o.stable == ~inner), "inner cycles unstable, outer stable"
    assert mu.min() > -1 - 1e-9 and mu[-1] == pytest.approx(0.5)
    (fc,) = o.folds
    assert fc.kind == "fold_of_cycles" and fc.located
    assert fc.value == pytest.approx(-1.0, abs=1e-6)
    assert math.hypot(fc.states["x"], fc.states["y"]) == pytest.approx(1.0, abs=2e-3)
    assert fc.period == pytest.approx(2 * math.pi, rel=1e-7)
    assert fc.maximum["x"] == pytest.approx(1.0, abs=1e-3)  # the circle r = 1
    assert o.special_points_frame()["amplitude(y)"].iloc[0] == pytest.approx(1.0, abs=1e-3)
    k = int(np.argmin(np.abs(mu - 0.2)))
    other = o.multipliers[k][np.argmax(np.abs(o.multipliers[k] - 1.0))]
    rk = r[k]
    assert other.real == pytest.approx(math.exp(4 * rk**2 * (1 - rk**2) * 2 * math.pi),
                                       rel=1e-4)


def test_multiple_shooting_through_strongly_unstable_cycles():
    """The Bautin-type cycles with ``w = 0.25``: the inner cycles' multiplier
    ``exp(4 r^2 (1 - r^2) 2 pi / w)`` reaches 8e10 (at ``r^2 = 1/2``). Single shooting
    crawls there (300 steps end near ``mu = -0.32``, not in this test: 40 s); 4 segments
    pass the fold of cycles."""
    m = ac.compile(Bautin)
    eq = continuation(m, "mu", (-1.2, 0.1), params={"w": 0.25})
    o = eq.switch(range=(-1.2, 0.05), n_segments=4, max_step=0.2)
    mu, r = o["mu"], np.hypot(o["x"], o["y"])
    np.testing.assert_allclose(mu, r**4 - 2 * r**2, atol=1e-6)
    (fc,) = o.folds
    assert fc.value == pytest.approx(-1.0, abs=1e-6)
    assert fc.period == pytest.approx(8 * math.pi, rel=1e-7)
    assert r.max() > 1.4 and mu[-1] == pytest.approx(0.05, abs=1e-12)
    k = int(np.argmin(np.abs(r**2 - 0.5)))
    largest = np.max(np.abs(o.multipliers[k]))
    expected = math.exp(4 * r[k] ** 2 * (1 - r[k] ** 2) * 8 * math.pi)
    assert largest == pytest.approx(expected, rel=1e-3)
    assert np.all(o.stable == (r > 1))


def test_period_doubling_on_a_flip_cycle():
    m = ac.compile(Flip)
    po = periodic_orbit(m, 6.0, {"x": 1.0, "y": 0.0, "z": 0.01})
    o = continuation(m, "mu", (-0.5, 0.5), start=po)
    T = 2 * math.pi
    np.testing.assert_allclose(o["period"], T, rtol=1e-7)
    for mu_k, mult in zip(o["mu"], o.multipliers):
        other = np.sort(mult[np.argsort(np.abs(mult - 1.0))[1:]].real)
        np.testing.assert_allclose(other, np.sort([-math.exp(mu_k * T), -math.exp(-T)]),
                                   rtol=1e-5, atol=1e-8)
    (pd,) = o.special("period_doubling")
    assert pd.located and abs(pd.value) < 1e-6
    assert np.all(o.stable == (o["mu"] < 0))


def test_neimark_sacker_on_a_turning_frame():
    m = ac.compile(Torus)
    po = periodic_orbit(m, 6.0, {"x": 1.0, "y": 0.0, "z": 0.01})
    o = continuation(m, "mu", (-0.5, 0.5), start=po, direction=1)
    (ns,) = o.special("neimark_sacker")
    assert ns.located and abs(ns.value) < 1e-6
    pair = ns.multipliers[np.abs(ns.multipliers.imag) > 1e-6]
    np.testing.assert_allclose(np.sort(np.angle(pair)), [-0.6 * math.pi, 0.6 * math.pi],
                               atol=1e-6)
    assert o.special("period_doubling") == []


def test_orbit_branch_from_a_simulated_point(hopf):
    res = hopf.simulate(30.0, params={"mu": 0.25})
    o = continuation(hopf, "mu", (0.1, 0.4), start=res, kind="orbit", period_guess=3.0)
    np.testing.assert_allclose(np.hypot(o["x"], o["y"]), np.sqrt(o["mu"]), rtol=1e-5)
    assert o["mu"].min() == pytest.approx(0.1) and o["mu"].max() == pytest.approx(0.4)


class VanDerPol(Model):
    """``x' = y``, ``y' = mu (1 - x^2) y - x``: the origin's eigenvalues
    ``(mu +- sqrt(mu^2 - 4)) / 2`` cross the imaginary axis at ``mu = 0`` with ``omega = 1``."""

    mu = Parameter(-0.5)
    x = Variable(start=0.0)
    y = Variable(start=0.0)

    def equations(self):
        yield der(self.x) == self.y
        yield der(self.y) == self.mu * (1 - self.x**2) * self.y - self.x


def test_van_der_pol_branch_reaches_the_published_period():
    """The orbit branch from ``mu = 0.5`` both ways: at the range's end ``mu = 1`` the period
    is 6.663286859323130 (published; also ``tests/test_orbits.py``), at ``mu = 0.05`` the
    averaging result amplitude ``2 + O(mu^2)``, period ``2 pi (1 + mu^2 / 16)``. The Hopf
    point at ``mu = 0`` is degenerate (the nonlinear term vanishes with ``mu``: a linear
    centre there), so the branch is not started from it."""
    m = ac.compile(VanDerPol)
    eq = continuation(m, "mu", (-0.5, 1.0))
    (h,) = eq.hopf_points
    assert abs(h.value) < 1e-9 and h.frequency == pytest.approx(1.0, abs=1e-9)
    # from the Hopf point: the family of the linear centre at mu = 0 (every amplitude,
    # period 2 pi), a vertical branch with no fold (its tangent's mu component is noise)
    centre = eq.switch(max_steps=25)
    assert np.max(np.abs(centre["mu"])) < 1e-5 and centre["amplitude(x)"].max() > 1.0
    np.testing.assert_allclose(centre["period"], 2 * math.pi, rtol=1e-7)
    assert centre.folds == []
    po = periodic_orbit(m, 6.5, {"x": 2.0, "y": 0.0}, params={"mu": 0.5})
    o = continuation(m, "mu", (0.05, 1.0), start=po)
    assert o["mu"][0] == pytest.approx(0.05, abs=1e-12)
    assert o["mu"][-1] == pytest.approx(1.0, abs=1e-12)
    assert o["period"][-1] == pytest.approx(6.663286859323130, abs=1e-6)
    assert np.all(o.stable)
    assert o["amplitude(x)"][0] == pytest.approx(2.0, abs=1e-3)
    assert o["period"][0] == pytest.approx(2 * math.pi * (1 + 0.05**2 / 16), rel=1e-5)
    # from the orbit with 3 segments: the same branch
    o3 = continuation(m, "mu", (0.5, 0.7), start=po, n_segments=3, direction=1)
    assert o3["period"][0] == pytest.approx(po.period, rel=1e-7)
    po7 = periodic_orbit(m, 6.5, {"x": 2.0, "y": 0.0}, params={"mu": 0.7})
    assert o3["mu"][-1] == pytest.approx(0.7, abs=1e-12)
    assert o3["period"][-1] == pytest.approx(po7.period, rel=1e-7)


# ---------------------------------------------------------------------- output
def test_plot_stable_solid_unstable_dashed(fold, hopf_branches):
    r = continuation(fold, "p", (-1.0, 2.0))
    ax = r.plot("x")
    styles = {line.get_linestyle() for line in ax.get_lines() if len(line.get_xdata()) > 1}
    assert styles == {"-", "--"}
    solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"
             and len(ln.get_xdata()) > 1]
    assert all(np.all(np.asarray(ln.get_ydata()) >= -1e-6) for ln in solid)
    assert ax.get_xlabel() == "p"
    _eq, o = hopf_branches
    ax = o.plot("x")
    assert len([ln for ln in ax.get_lines() if len(ln.get_xdata()) > 1]) == 2  # max, min
    assert o.special_points_frame().empty


def test_progress_prints_each_step(fold, capsys):
    r = continuation(fold, "p", (0.5, 1.5), direction=1, progress=True)
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == r.stats["steps"] and out[0].startswith("continuation Fold: step 1:")


# ---------------------------------------------------------------------- bad input
def test_unknown_parameter(fold):
    with pytest.raises(ParameterError, match="Fold has no parameter 'q'"):
        continuation(fold, "q", (0.0, 1.0))


def test_range_without_the_start_value(fold):
    with pytest.raises(ParameterError, match=r"p = 1 is outside the range \[2, 3\]"):
        continuation(fold, "p", (2.0, 3.0))
    with pytest.raises(OptionError, match="low < high"):
        continuation(fold, "p", (3.0, 2.0))


def test_start_without_equilibrium(fold):
    with pytest.raises(ContinuationError, match="not an equilibrium at p = -1") as err:
        continuation(fold, "p", (-2.0, 1.0), params={"p": -1.0})
    assert isinstance(err.value, SolverError) and err.value.parameter == -1.0


def test_no_cycle_within_the_range_from_a_hopf_point(hopf_branches):
    """A first step of amplitude 0.5 from the Hopf point lands on the cycle at mu = 0.25,
    outside the range: a named error, not an empty branch or a point outside."""
    eq, _orbits = hopf_branches
    with pytest.raises(ContinuationError, match="no cycle found near the Hopf point.*"
                                                "outside the range"):
        eq.switch(range=(-0.5, 0.01), step=0.5, max_step=0.5)


def test_unknown_start_name(fold):
    with pytest.raises(UnknownNameError, match="no state 'xx'"):
        continuation(fold, "p", (0.0, 2.0), start={"xx": 1.0})


class Driven(Model):
    omega = ac.Constant(1.0, unit="rad/s")
    amp = Parameter(1.0)
    x = Variable(start=0.0)

    def equations(self):
        yield der(self.x) == -self.x + self.amp * ac.sin(self.omega * ac.time)


def test_hybrid_model_and_bad_options(fold, hopf):
    ball = bouncing_ball()
    with pytest.raises(OptionError, match="hybrid"):
        continuation(ball, ball.p_names[0], (0.0, 100.0))
    with pytest.raises(OptionError, match="depend on time"):
        continuation(ac.compile(Driven), "amp", (0.0, 2.0))
    with pytest.raises(OptionError, match="direction"):
        continuation(fold, "p", (0.0, 2.0), direction="up")
    with pytest.raises(OptionError, match="period_guess"):
        continuation(hopf, "mu", (-1.0, 1.0), kind="orbit")
    with pytest.raises(OptionError, match="unknown kind"):
        continuation(fold, "p", (0.0, 2.0), kind="cycle")
    eq = continuation(fold, "p", (0.0, 2.0), direction=1)
    with pytest.raises(OptionError, match="no Hopf point"):
        eq.switch()
