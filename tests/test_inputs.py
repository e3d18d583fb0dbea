"""Top-level inputs given as time series: ``simulate(..., inputs=...)`` (issue 15, "Inputs").

The model is a first-order low-pass ``tau y' = u - y`` driven by the top-level input
``u.u``. Its response to a piecewise-linear (or piecewise-constant) input has a closed form
on every piece ``u(s) = u_a + m (s - a)``:

    y(b) = u_a + m (h - tau) + (y(a) - u_a + m tau) exp(-h / tau),   h = b - a,

which :func:`exact_lowpass` chains over the data times; the tests compare the simulated
trajectories with it (and with ``y = t^3 - 3 tau t^2 + 6 tau^2 t - 6 tau^3 (1 - e^{-t/tau})``
for a cubic input reproduced by the spline).
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
import pytest

import acausal as ac
from acausal import Model, Parameter, Variable, der
from acausal.cli import main
from acausal.connectors import RealInput
from acausal.errors import OptionError
from acausal.lang import pre, reinit, when
from acausal.solvers import simulate, sweep
from acausal.solvers.counters import BUILD_COUNTS

TAU = 0.5
MODEL = f"{__name__}:LowPass"


class LowPass(Model):
    """``tau y' = u - y`` from ``y = 0``."""

    tau = Parameter(TAU)
    u = RealInput()
    y = Variable(start=0.0, fixed=True)

    def equations(self):
        yield self.tau * der(self.y) == self.u.u - self.y


class Cubed(Model):
    """The low-pass driven by ``w`` with ``w^3 + w = u``: an algebraic variable that jumps
    when a held input jumps."""

    u = RealInput()
    y = Variable(start=0.0, fixed=True)
    w = Variable(start=0.0)

    def equations(self):
        yield self.w ** 3 + self.w == self.u.u
        yield TAU * der(self.y) == self.w - self.y


class TwoInputs(Model):
    """``tau y' = a + b - y`` with two top-level inputs."""

    a = RealInput()
    b = RealInput()
    y = Variable(start=0.0, fixed=True)

    def equations(self):
        yield TAU * der(self.y) == self.a.u + self.b.u - self.y


class Static(Model):
    """No states: ``w^3 + w = u``."""

    u = RealInput()
    w = Variable(start=0.0)

    def equations(self):
        yield self.w ** 3 + self.w == self.u.u


class Ball(Model):
    """A hybrid model with an input (a bouncing ball pushed by ``u``)."""

    u = RealInput()
    h = Variable(start=1.0, fixed=True)
    v = Variable(start=0.0, fixed=True)

    def equations(self):
        yield der(self.h) == self.v
        yield der(self.v) == -9.81 + self.u.u
        yield when(self.h < 0, reinit(self.v, -0.8 * pre(self.v)))


@pytest.fixture(scope="module")
def lowpass():
    return ac.compile(LowPass).problem


def exact_lowpass(t, td, vd, hold, tau=TAU, t0=0.0, y0=0.0):
    """The closed-form response of ``tau y' = u - y`` at the times `t` to the samples
    ``(td, vd)`` interpolated linearly (or held, `hold`), end values held outside them."""
    td, vd = np.asarray(td, float), np.asarray(vd, float)

    def piece(mid):
        k = np.searchsorted(td, mid, side="right") - 1
        if k < 0:
            return td[0], vd[0], 0.0
        if k >= len(td) - 1:
            return td[-1], vd[-1], 0.0
        return td[k], vd[k], 0.0 if hold else (vd[k + 1] - vd[k]) / (td[k + 1] - td[k])

    out = []
    for ti in np.asarray(t, float):
        edges = [t0, *[d for d in td if t0 < d < ti], ti]
        y = y0
        for a, b in zip(edges[:-1], edges[1:]):
            s, v, m = piece(0.5 * (a + b))
            ua, h = v + m * (a - s), b - a
            y = ua + m * (h - tau) + (y - ua + m * tau) * np.exp(-h / tau)
        out.append(y)
    return np.array(out)


# -------------------------------------------------------------------------- accuracy
def test_ramp_through_linear_interpolation_matches_the_closed_form_idas(lowpass):
    # u = t up to t = 2, then held at 2: y = t - tau + tau e^{-t/tau}, then a decay to 2
    td = np.linspace(0.0, 2.0, 5)
    res = simulate(lowpass, 3.0, "idas", inputs={"u.u": (td, td)}, rtol=1e-9, atol=1e-11,
                   n_points=61)
    t = res.time
    ramp = t - TAU + TAU * np.exp(-t / TAU)
    y2 = 2.0 - TAU + TAU * np.exp(-2.0 / TAU)
    after = 2.0 + (y2 - 2.0) * np.exp(-(t - 2.0) / TAU)
    expected = np.where(t <= 2.0, ramp, after)
    np.testing.assert_allclose(res["y"], expected, rtol=0, atol=2e-8)
    np.testing.assert_allclose(res["u.u"], np.minimum(t, 2.0), rtol=0, atol=1e-14)


def test_sampled_sine_with_off_grid_times_cvodes(lowpass):
    # samples at irregular times that are not output times; the run starts inside the data
    td = np.array([0.0, 0.13, 0.37, 0.52, 0.81, 1.04, 1.33, 1.71, 1.9])
    vd = np.sin(3.0 * td)
    res = simulate(lowpass, 2.2, "cvodes", inputs={"u.u": (td, vd)}, start_time=0.2,
                   rtol=1e-9, atol=1e-11, n_points=45)
    expected = exact_lowpass(res.time, td, vd, hold=False, t0=0.2)
    np.testing.assert_allclose(res["y"], expected, rtol=0, atol=2e-8)
    np.testing.assert_allclose(res["u.u"], np.interp(res.time, td, vd), atol=1e-14)


@pytest.mark.parametrize("solver", ["BDF", "RK45"])
def test_zero_order_hold_matches_the_exact_piecewise_solution_scipy(lowpass, solver):
    td = np.array([0.0, 0.3, 0.55, 1.0, 1.6])
    vd = np.array([0.0, 1.0, -0.5, 2.0, 0.3])
    res = simulate(lowpass, 2.0, solver, inputs={"u.u": (td, vd)}, input_interpolation="hold",
                   rtol=1e-9, atol=1e-11, n_points=101)
    expected = exact_lowpass(res.time, td, vd, hold=True)
    np.testing.assert_allclose(res["y"], expected, rtol=0, atol=5e-8)
    # at a data time the row holds the new sample (the value from the right)
    k = int(np.flatnonzero(np.isclose(res.time, 0.3))[0])
    assert res["u.u"][k - 1:k + 2].tolist() == [0.0, 1.0, 1.0]


def test_hold_is_accurate_at_the_default_tolerance_whatever_the_data_times(lowpass):
    # jumps between output points, close to them and on them: the error stays of the
    # order of rtol (no step across a jump)
    td = np.array([0.0, 0.1, 0.1000001, 0.35, 0.4, 0.7777, 1.2])
    vd = np.array([1.0, -1.0, 3.0, 0.0, 2.0, -2.0, 0.5])
    for solver in ("idas", "cvodes", "LSODA"):
        res = simulate(lowpass, 1.5, solver, inputs={"u.u": (td, vd)},
                       input_interpolation="hold", n_points=31)
        expected = exact_lowpass(res.time, td, vd, hold=True)
        assert np.max(np.abs(res["y"] - expected)) < 2e-5, solver


def test_cubic_spline_reproduces_a_cubic_input(lowpass):
    # the not-a-knot spline through samples of t^3 is t^3 itself
    td = np.linspace(0.0, 1.0, 6)
    res = simulate(lowpass, 1.0, "idas", inputs={"u.u": (td, td ** 3)},
                   input_interpolation="cubic", rtol=1e-10, atol=1e-12, n_points=21)
    t, tau = res.time, TAU
    expected = (t ** 3 - 3 * tau * t ** 2 + 6 * tau ** 2 * t - 6 * tau ** 3
                + 6 * tau ** 3 * np.exp(-t / tau))
    np.testing.assert_allclose(res["u.u"], t ** 3, atol=1e-12)
    np.testing.assert_allclose(res["y"], expected, rtol=0, atol=1e-8)


@pytest.mark.parametrize("solver", ["idas", "cvodes", "Radau"])
def test_algebraic_variables_follow_the_held_input_at_every_row(solver):
    P = ac.compile(Cubed).problem
    td = np.array([0.0, 0.25, 0.6])
    vd = np.array([0.0, 2.0, 10.0])  # w = 0, 1, 2 (w^3 + w = u)
    res = simulate(P, 1.0, solver, inputs={"u.u": (td, vd)}, input_interpolation="hold",
                   n_points=21, rtol=1e-9, atol=1e-11)
    w = np.select([res.time < 0.25, res.time < 0.6], [0.0, 1.0], 2.0)
    np.testing.assert_allclose(res["w"], w, atol=1e-9)
    # y is the low-pass of w, a held signal with values 0, 1, 2
    expected = exact_lowpass(res.time, td, [0.0, 1.0, 2.0], hold=True)
    np.testing.assert_allclose(res["y"], expected, atol=1e-7)


def test_model_without_states_is_solved_with_the_input_of_each_time():
    P = ac.compile(Static).problem
    td, vd = np.array([0.0, 1.0]), np.array([0.0, 10.0])
    res = simulate(P, 1.5, inputs={"u.u": (td, vd)}, n_points=4)  # t = 0, .5, 1, 1.5
    u = np.array([0.0, 5.0, 10.0, 10.0])
    np.testing.assert_allclose(res["u.u"], u)
    np.testing.assert_allclose(res["w"] ** 3 + res["w"], u, atol=1e-9)


# -------------------------------------------------------------------------- forms, defaults
def test_series_and_dataframe_give_the_same_run_as_arrays(lowpass):
    td = np.array([0.0, 0.4, 0.9, 1.3])
    vd = np.array([0.5, -1.0, 1.0, 0.0])
    ref = simulate(lowpass, 1.5, inputs={"u.u": (td, vd)}, n_points=16)
    by_series = simulate(lowpass, 1.5, inputs={"u.u": pd.Series(vd, index=td)}, n_points=16)
    by_frame = simulate(lowpass, 1.5, inputs=pd.DataFrame({"u.u": vd}, index=td),
                        n_points=16)
    named = simulate(lowpass, 1.5, inputs=pd.Series(vd, index=td, name="u.u"), n_points=16)
    np.testing.assert_array_equal(by_series["y"], ref["y"])
    np.testing.assert_array_equal(by_frame["y"], ref["y"])
    np.testing.assert_array_equal(named["y"], ref["y"])
    with pytest.raises(OptionError, match="needs a name"):
        simulate(lowpass, 1.5, inputs=pd.Series(vd, index=td))
    np.testing.assert_allclose(ref["y"], exact_lowpass(ref.time, td, vd, False), atol=1e-5)


def test_inputs_not_given_keep_their_parameter_value():
    P = ac.compile(TwoInputs).problem
    assert sorted(P.inputs) == ["a.u", "b.u"]
    td = np.array([0.0, 1.0])
    res = simulate(P, 1.5, inputs={"a.u": (td, td)}, params={"b.u": 0.5}, rtol=1e-9,
                   atol=1e-11, n_points=16)
    # u = t + 0.5 until 1, then 1.5: the same closed form with shifted samples
    expected = exact_lowpass(res.time, td, td + 0.5, hold=False)
    np.testing.assert_allclose(res["y"], expected, atol=1e-8)
    np.testing.assert_allclose(res["b.u"], 0.5)


def test_two_inputs_with_data_times_within_rounding_of_each_other():
    # the second input's times are the first's plus 1e-14: one segment edge each, not a
    # segment of rounding-error length
    P = ac.compile(TwoInputs).problem
    ta = np.array([0.0, 0.3, 0.7])
    for solver in ("idas", "BDF"):
        res = simulate(P, 1.0, solver, inputs={"a.u": (ta, [0.0, 1.0, 0.0]),
                                                "b.u": (ta + 1e-14, [0.0, 1.0, 0.0])},
                       input_interpolation="hold", n_points=11, rtol=1e-9, atol=1e-11)
        expected = exact_lowpass(res.time, ta, [0.0, 2.0, 0.0], hold=True)
        np.testing.assert_allclose(res["y"], expected, atol=1e-7)


def test_one_derived_problem_serves_any_data_length_and_interpolation(lowpass):
    simulate(lowpass, 1.0, inputs={"u.u": ([0.0, 1.0], [0.0, 1.0])}, n_points=11)
    before = BUILD_COUNTS["functions"]
    for n, kind in ((7, "linear"), (13, "hold"), (5, "cubic")):
        td = np.linspace(0.0, 1.0, n)
        res = simulate(lowpass, 1.0, inputs={"u.u": (td, np.cos(td))},
                       input_interpolation=kind, n_points=11)
        assert res.status == "success"
    assert BUILD_COUNTS["functions"] == before
    # new values at the same times (a sweep over data): no integrator is built either
    td = np.linspace(0.0, 1.0, 7)
    for solver in ("idas", "cvodes"):
        simulate(lowpass, 1.0, solver, inputs={"u.u": (td, np.cos(td))}, n_points=11)
        again = simulate(lowpass, 1.0, solver, inputs={"u.u": (td, 2 + np.sin(td))},
                         n_points=11)
        assert again.stats["integrators_built"] == 0
        np.testing.assert_allclose(again["y"], exact_lowpass(again.time, td, 2 + np.sin(td),
                                                             False), atol=2e-5)


# -------------------------------------------------------------------------- errors
@pytest.mark.parametrize("kwargs, words", [
    ({"inputs": {"u.v": ([0, 1], [0, 1])}}, ["no top-level input 'u.v'", "'u.u'"]),
    ({"inputs": {"tau": ([0, 1], [0, 1])}}, ["'tau' is a parameter", "not a top-level input"]),
    ({"inputs": {"u.u": ([0, 1, 1], [0, 1, 2])}}, ["'u.u'", "strictly increasing"]),
    ({"inputs": {"u.u": ([0, 2, 1], [0, 1, 2])}}, ["'u.u'", "strictly increasing"]),
    ({"inputs": {"u.u": ([0, 1], [0, np.nan])}}, ["'u.u'", "NaN"]),
    ({"inputs": {"u.u": ([0, np.nan], [0, 1])}}, ["'u.u'", "NaN"]),
    ({"inputs": {"u.u": ([0, 1, 2], [0, 1])}}, ["'u.u'", "3 times but 2 values"]),
    ({"inputs": {"u.u": ([], [])}}, ["'u.u'", "no samples"]),
    ({"inputs": {"u.u": 3.0}}, ["'u.u'", "(times, values)"]),
    ({"inputs": {"u.u": ([0, 1], [0, 1])}, "params": {"u.u": 1.0}}, ["'u.u'", "both"]),
    ({"inputs": {"u.u": ([0, 1], [0, 1])}, "input_interpolation": "spline"},
     ["'spline'", "linear, hold, cubic"]),
])
def test_bad_inputs_raise_option_errors_naming_the_input(lowpass, kwargs, words):
    with pytest.raises(OptionError) as err:
        simulate(lowpass, 1.0, **kwargs)
    for w in words:
        assert w in str(err.value)


def test_hybrid_models_take_input_series():
    # (hybrid runs against closed forms: tests/test_inputs_hybrid.py) the ball pushed up
    # by u = 9.81 from t = 0.2 on holds its velocity there: h = 1 - 9.81 (0.02 + 0.2 s)
    P = ac.compile(Ball).problem
    res = simulate(P, 0.3, inputs={"u.u": ([0.0, 0.2], [0.0, 9.81])},
                   input_interpolation="hold", rtol=1e-10, atol=1e-12)
    assert res.final("v") == pytest.approx(-9.81 * 0.2, rel=1e-9)
    assert res.final("h") == pytest.approx(1 - 9.81 * (0.02 + 0.2 * 0.1), rel=1e-9)


# -------------------------------------------------------------------------- sweep
def test_sweep_passes_common_and_per_case_inputs(lowpass):
    td = np.array([0.0, 0.5, 1.0])
    vd = np.array([0.0, 1.0, 0.0])
    df = sweep(lowpass, {"tau": [0.25, 0.5]}, lambda r: r.final("y"), 1.2, executor="serial",
               progress=False, inputs={"u.u": (td, vd)}, rtol=1e-9, atol=1e-11)
    for tau in (0.25, 0.5):
        assert df.loc[tau, "metric"] == pytest.approx(
            exact_lowpass([1.2], td, vd, False, tau=tau)[0], abs=1e-8)
    cases = [{"u.u": (td, vd)}, {"u.u": (td, 2 * vd)}]
    df = sweep(lowpass, [{"tau": 0.5}, {"tau": 0.25}], lambda r: {"y_end": r.final("y")},
               1.2, executor="serial", progress=False, inputs=cases,
               input_interpolation="hold", rtol=1e-9, atol=1e-11)
    assert df["y_end"].tolist() == pytest.approx(
        [exact_lowpass([1.2], td, vd, True, tau=0.5)[0],
         exact_lowpass([1.2], td, 2 * vd, True, tau=0.25)[0]], abs=1e-8)
    with pytest.raises(OptionError, match="2 points"):
        sweep(lowpass, {"tau": [0.25, 0.5]}, lambda r: 0.0, 1.0, executor="serial",
              progress=False, inputs=cases[:1])
    with pytest.raises(OptionError, match="no top-level input 'x'"):
        sweep(lowpass, {"tau": [0.25]}, lambda r: 0.0, 1.0, executor="serial",
              progress=False, inputs={"x": (td, vd)})


# -------------------------------------------------------------------------- CLI
@pytest.fixture
def _importable(monkeypatch):
    monkeypatch.setitem(sys.modules, __name__, sys.modules[__name__])


def test_cli_reads_inputs_from_csv(_importable, tmp_path, capsys):
    td = np.array([0.0, 0.3, 0.55, 1.0])
    vd = np.array([0.0, 1.0, -0.5, 2.0])
    data = tmp_path / "u.csv"
    rows = "".join(f"{float(t)!r},{float(v)!r}\n" for t, v in zip(td, vd))
    data.write_text("time,u.u\n" + rows)
    out = tmp_path / "out.csv"
    rc = main(["simulate", MODEL, "--stop-time", "1.5", "--n-points", "16", "--inputs",
               str(data), "--input-interpolation", "hold", "--rtol", "1e-9", "--atol",
               "1e-11", "--var", "y", "--var", "u.u", "--csv", str(out)])
    assert rc == 0, capsys.readouterr().err
    df = pd.read_csv(out, index_col="time")
    np.testing.assert_allclose(df["y"], exact_lowpass(df.index, td, vd, True), atol=1e-8)
    np.testing.assert_allclose(df["u.u"], [vd[np.searchsorted(td, t, "right") - 1]
                                           for t in df.index])


def test_cli_reports_bad_input_files(_importable, tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,u.u\n0,1\n1,oops\n")
    rc = main(["simulate", MODEL, "--stop-time", "1", "--inputs", str(bad)])
    err = capsys.readouterr().err
    assert rc == 2 and "line 3" in err and "'oops' is not a number" in err
    wrong = tmp_path / "wrong.csv"
    wrong.write_text("time,uu\n0,1\n1,2\n")
    rc = main(["simulate", MODEL, "--stop-time", "1", "--inputs", str(wrong)])
    err = capsys.readouterr().err
    assert rc == 2 and "no top-level input 'uu'" in err and "'u.u'" in err
