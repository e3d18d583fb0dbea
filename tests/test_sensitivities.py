"""Forward sensitivities (acausal.analysis.sensitivities) against closed forms and against
central finite differences of acausal's own simulate().

Closed forms: the exponential decay ``x = x0 exp(-k t)`` (``dx/dk = -t x0 exp(-k t)``,
``dx/dx0 = exp(-k t)``), the same decay with its initial value set by an initial equation,
and a decay driven through a nonlinear torn block whose solution is linear
(``z1 = k x / (1 + a)``). The mass-spring-damper of the library is checked against central
differences of two simulate() runs at tight tolerances (step 1e-4 relative: truncation
error ~1e-8, integration error 1e-10 / 1e-4 = 1e-6 of the sensitivity).
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.analysis import SensitivityResult, sensitivities
from acausal.errors import OptionError, ParameterError, UnknownNameError
from acausal.solvers.reference_problems import bouncing_ball
from tests.analysis_models import Rig

matplotlib.use("Agg")


class Decay(Model):
    """``der(x) = -k x``, ``x(0) = 2``."""

    k = Parameter(0.7)
    x = Variable(start=2.0, fixed=True)

    def equations(self):
        yield der(self.x) == -self.k * self.x


class DecayFromParameter(Model):
    """The decay with its initial value an initial equation ``x = x0`` of a parameter."""

    k = Parameter(0.7)
    x0 = Parameter(3.0)
    x = Variable(start=1.0)

    def equations(self):
        yield der(self.x) == -self.k * self.x

    def initial_equations(self):
        yield self.x == self.x0


class TornLoop(Model):
    """``der(x) = -z1`` with the nonlinear loop ``z1 = k x - z2``, ``z2^3 = a^3 z1^3``:
    a torn block (the compiler cannot solve the cube) whose real solution is ``z2 = a z1``,
    so ``z1 = k x / (1 + a)`` and ``x = exp(-k t / (1 + a))``."""

    k = Parameter(2.0)
    a = Parameter(0.5)
    x = Variable(start=1.0, fixed=True)
    z1 = Variable(start=0.5)
    z2 = Variable(start=0.3)
    y = Variable()

    def equations(self):
        yield der(self.x) == -self.z1
        yield self.z1 == self.k * self.x - self.z2
        yield self.z2**3 == self.a**3 * self.z1**3
        yield self.y == self.z1 + self.z2


@pytest.fixture(scope="module")
def decay():
    return ac.compile(Decay)


@pytest.fixture(scope="module")
def rig():
    return ac.compile(Rig)


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_decay_parameter_and_initial_value_sensitivities_closed_form(decay, solver):
    r = sensitivities(decay, 3.0, ["k"], initial=["x"], n_points=31, solver=solver)
    t, k, x0 = r.time, 0.7, 2.0
    assert isinstance(r, SensitivityResult)
    np.testing.assert_allclose(r["x"], x0 * np.exp(-k * t), atol=1e-7)
    np.testing.assert_allclose(r["d(x)/d(k)"], -t * x0 * np.exp(-k * t), atol=1e-6)
    np.testing.assert_allclose(r["d(x)/d(x.start)"], np.exp(-k * t), atol=1e-6)
    assert r.directions == ["k", "x.start"]
    assert r.sensitivity("x", "k")[0] == 0.0


def test_parameter_overrides_change_the_point_of_linearization(decay):
    r = sensitivities(decay, 2.0, "k", params={"k": 1.3}, n_points=11)
    t = r.time
    np.testing.assert_allclose(r["d(x)/d(k)"], -t * 2.0 * np.exp(-1.3 * t), atol=1e-6)


def test_initial_equation_parameter_enters_through_the_initial_state():
    r = sensitivities(ac.compile(DecayFromParameter), 2.0, ["x0", "k"], n_points=21)
    t = r.time
    np.testing.assert_allclose(r["d(x)/d(x0)"], np.exp(-0.7 * t), atol=1e-6)
    np.testing.assert_allclose(r["d(x)/d(k)"], -t * 3.0 * np.exp(-0.7 * t), atol=1e-6)


def test_start_value_set_by_an_initial_equation_is_no_direction():
    with pytest.raises(OptionError, match="start value of 'x' is no initial condition"):
        sensitivities(ac.compile(DecayFromParameter), 1.0, ["k"], initial=["x"])


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_torn_block_and_algebraic_outputs_closed_form(solver):
    model = ac.compile(TornLoop)
    assert model.problem.block_of_z, "the loop must be a torn block for this test"
    r = sensitivities(model, 2.0, ["k", "a"], outputs=["x", "z1", "z2", "y", "der(x)"],
                      n_points=21, solver=solver)
    t, k, a = r.time, 2.0, 0.5
    x = np.exp(-k * t / (1 + a))
    dx_dk, dx_da = -t / (1 + a) * x, k * t / (1 + a) ** 2 * x
    tol = {"atol": 2e-7}
    np.testing.assert_allclose(r["d(x)/d(k)"], dx_dk, **tol)
    np.testing.assert_allclose(r["d(x)/d(a)"], dx_da, **tol)
    # z1 = k x / (1 + a)
    np.testing.assert_allclose(r["d(z1)/d(k)"], x / (1 + a) + k / (1 + a) * dx_dk, **tol)
    np.testing.assert_allclose(r["d(z1)/d(a)"], -k * x / (1 + a) ** 2 + k / (1 + a) * dx_da,
                               **tol)
    # z2 = a k x / (1 + a), the tearing variable
    np.testing.assert_allclose(r["d(z2)/d(a)"], k * x / (1 + a) ** 2 + a * k / (1 + a) * dx_da,
                               **tol)
    # y = z1 + z2 = k x, and der(x) = -z1
    np.testing.assert_allclose(r["d(y)/d(k)"], x + k * dx_dk, **tol)
    np.testing.assert_allclose(r["d(der(x))/d(k)"], -(x / (1 + a) + k / (1 + a) * dx_dk),
                               **tol)


def test_mass_spring_damper_against_central_differences_of_simulate(rig):
    outputs = ["mass.s", "mass.v", "spring.f", "damper.f", "der(mass.v)"]
    r = sensitivities(rig, 2.0, ["spring.c", "damper.d", "mass.m"], outputs=outputs,
                      initial=["mass.s"], n_points=41)
    tight = {"n_points": 41, "rtol": 1e-10, "atol": 1e-12}
    for name in ("spring.c", "damper.d", "mass.m"):
        value = rig.parameters[name]
        h = 1e-4 * value
        up = rig.simulate(2.0, params={name: value + h}, **tight)
        down = rig.simulate(2.0, params={name: value - h}, **tight)
        for out in outputs:
            fd = (up[out] - down[out]) / (2 * h)
            scale = np.max(np.abs(fd))
            err = np.max(np.abs(r.sensitivity(out, name) - fd))
            assert err <= 1e-5 * scale, (name, out, err, scale)
    np.testing.assert_allclose(r["mass.s"], rig.simulate(2.0, **tight)["mass.s"], atol=1e-8)


def test_initial_value_of_a_linear_system_is_the_scaled_trajectory(rig):
    """A linear homogeneous system started at (s0, 0) is s0 times the solution from (1, 0),
    so d(y)/d(s0) = y / s0 for every output y."""
    r = sensitivities(rig, 2.0, initial=["mass.s"], outputs=["mass.s", "spring.f"],
                      n_points=21)
    nominal = rig.simulate(2.0, n_points=21, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(r["d(mass.s)/d(mass.s.start)"], nominal["mass.s"] / 0.1,
                               atol=1e-6)
    np.testing.assert_allclose(r["d(spring.f)/d(mass.s.start)"], nominal["spring.f"] / 0.1,
                               atol=1e-5)


def test_result_reads_like_a_result(rig):
    r = sensitivities(rig, 1.0, ["spring.c"], outputs=["mass.s"], n_points=5)
    frame = r.to_pandas()
    assert list(frame.columns) == ["mass.s", "d(mass.s)/d(spring.c)"]
    assert frame.index.name == "time" and len(frame) == 5
    assert r.units["d(mass.s)/d(spring.c)"] == "m/(N/m)"
    assert r.matrix("mass.s").shape == (5, 1)
    assert r.jacobian.shape == (5, 1, 1)
    ax = r.plot()
    assert ax.get_ylabel() == "m/(N/m)"
    with pytest.raises(UnknownNameError, match=r"d\(mass.s\)/d\(spring.c\)"):
        r["d(mass.s)/d(spring.cc)"]


def test_unknown_names_are_named_with_close_matches(rig):
    with pytest.raises(ParameterError, match=r"no parameter 'spring\.cc'.*'spring\.c'"):
        sensitivities(rig, 1.0, ["spring.cc"])
    with pytest.raises(UnknownNameError, match=r"'mass\.ss'.*'mass\.s'") as info:
        sensitivities(rig, 1.0, ["spring.c"], outputs=["mass.ss"])
    assert "mass.s" in info.value.suggestions
    with pytest.raises(UnknownNameError, match=r"'mass\.vv'.*'mass\.v'"):
        sensitivities(rig, 1.0, ["spring.c"], initial=["mass.vv"])


def test_bad_options(rig):
    with pytest.raises(OptionError, match="what to differentiate by"):
        sensitivities(rig, 1.0)
    with pytest.raises(OptionError, match="unknown solver 'idass'.*'idas'"):
        sensitivities(rig, 1.0, ["spring.c"], solver="idass")
    with pytest.raises(OptionError, match="not supported yet"):
        sensitivities(bouncing_ball(), 1.0, ["e"])


class Algebraic(Model):
    """No states: ``z^3 + z = a (2 + sin(w t))``, so ``dz/da = (2 + sin(w t)) / (3 z^2 + 1)``."""

    a = Parameter(2.0)
    w = Parameter(2.0, unit="rad/s")
    z = Variable(start=1.0)

    def equations(self):
        yield self.z**3 + self.z == self.a * (2 + ac.sin(self.w * ac.time))


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_model_without_states(solver):
    r = sensitivities(ac.compile(Algebraic), 1.0, ["a"], outputs=["z"], n_points=6,
                      solver=solver)
    z, drive = r["z"], 2 + np.sin(2.0 * r.time)
    np.testing.assert_allclose(z**3 + z, 2.0 * drive, atol=1e-10)
    np.testing.assert_allclose(r["d(z)/d(a)"], drive / (3 * z**2 + 1), atol=1e-10)
