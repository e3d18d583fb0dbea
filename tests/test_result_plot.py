"""Result.plot groups the names by unit onto stacked axes (issue 15, "Results").

Before, every name went onto one axis labelled "time" with no y label. The units expected
here are the ones the models declare (SI, as in the Modelica Standard Library: a voltage in
V, a current in A, ``der(h)`` of a height in m is in m/s), not read back from the code under
test; the line data are compared with the result's own arrays (what was drawn is what the
result holds) and, for the RC circuit, with its closed form.
"""

from __future__ import annotations

import numpy as np
import pytest

import acausal as ac
from acausal import Model, Variable
from acausal.errors import UnknownNameError
from acausal.library import demos
from acausal.solvers import Result, simulate
from acausal.solvers import reference_problems as ex
from acausal.solvers.result import NO_UNIT

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


class RCWithRatio(Model):
    """The RC demo and a dimensionless ``ratio = c.v / src.V`` (no unit declared)."""

    rc = demos.RC()
    ratio = Variable()

    def equations(self):
        yield self.ratio == self.rc.c.v / self.rc.src.V


@pytest.fixture(scope="module")
def rc_result() -> Result:
    return ac.compile(RCWithRatio).simulate(1.0, n_points=21)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _labels(ax) -> list[str]:
    return [line.get_label() for line in ax.get_lines()]


def test_one_axis_per_unit_with_the_unit_as_y_label(rc_result):
    names = ["rc.c.v", "rc.r.i", "rc.src.v", "der(rc.c.v)", "ratio"]
    axes = rc_result.plot(names)
    assert isinstance(axes, list) and len(axes) == 4
    assert [a.get_ylabel() for a in axes] == ["V", "A", "V/s", NO_UNIT]
    assert NO_UNIT == "(no unit)"
    assert [_labels(a) for a in axes] == [["rc.c.v", "rc.src.v"], ["rc.r.i"],
                                          ["der(rc.c.v)"], ["ratio"]]
    # one figure, stacked, sharing the time axis; the time label on the bottom axis only
    assert len({id(a.figure) for a in axes}) == 1 and len(axes[0].figure.axes) == 4
    assert all(axes[0].get_shared_x_axes().joined(axes[0], a) for a in axes[1:])
    assert axes[-1].get_xlabel() == "time [s]" and axes[0].get_xlabel() == ""
    tops = [a.get_position().y0 for a in axes]
    assert tops == sorted(tops, reverse=True)  # first unit on top
    # every axis has a legend naming its lines
    for a in axes:
        assert [t.get_text() for t in a.get_legend().get_texts()] == _labels(a)


def test_the_lines_hold_the_trajectories(rc_result):
    axes = rc_result.plot(["rc.c.v", "ratio"])
    (v_line,), (ratio_line,) = (a.get_lines() for a in axes)
    t = rc_result.time
    np.testing.assert_array_equal(v_line.get_xdata(), t)
    np.testing.assert_array_equal(v_line.get_ydata(), rc_result["rc.c.v"])
    # closed form of the demo: 2 V through 10 Ohm into 0.1 F from 0 V
    np.testing.assert_allclose(v_line.get_ydata(), 2.0 * (1 - np.exp(-t)), atol=1e-5)
    np.testing.assert_allclose(ratio_line.get_ydata(), 1 - np.exp(-t), atol=1e-5)


def test_one_unit_gives_one_axes_and_the_states_by_default(rc_result):
    ax = rc_result.plot()  # the states: rc.c.v only
    assert not isinstance(ax, list)
    assert _labels(ax) == ["rc.c.v"] and ax.get_ylabel() == "V"


def test_a_given_axis_takes_every_name(rc_result):
    fig, ax = plt.subplots()
    assert rc_result.plot(["rc.c.v", "rc.r.i", "ratio"], ax=ax) is ax
    assert _labels(ax) == ["rc.c.v", "rc.r.i", "ratio"] and len(fig.axes) == 1
    assert ax.get_ylabel() == ""  # mixed units: no single label
    fig2, ax2 = plt.subplots()
    rc_result.plot(["rc.c.v", "rc.src.v"], ax=ax2, linestyle="--")
    assert ax2.get_ylabel() == "V"
    assert {line.get_linestyle() for line in ax2.get_lines()} == {"--"}


def test_a_problem_without_units_draws_one_no_unit_axis():
    res = simulate(ex.rc_circuit(), 1.0, n_points=11)  # hand-written problem, no units
    ax = res.plot(["C.v", "R.i"])
    assert _labels(ax) == ["C.v", "R.i"] and ax.get_ylabel() == NO_UNIT


def test_hybrid_result_units_and_no_unit_flag():
    res = ac.compile(demos.BouncingBall).simulate(1.0, n_points=11)
    axes = res.plot(["h", "v", "der(h)", "der(v)", "flying"])
    # h in m, v and der(h) in m/s, der(v) in m/s/s, the Boolean flag without a unit
    assert [a.get_ylabel() for a in axes] == ["m", "m/s", "m/s/s", NO_UNIT]
    assert [_labels(a) for a in axes] == [["h"], ["v", "der(h)"], ["der(v)"], ["flying"]]
    assert len(axes[0].get_lines()[0].get_xdata()) == len(res.time)  # both event limits


def test_unknown_name_fails_before_a_figure_is_made(rc_result):
    before = plt.get_fignums()
    with pytest.raises(UnknownNameError, match="rc.c.vv"):
        rc_result.plot(["rc.c.v", "rc.c.vv"])
    assert plt.get_fignums() == before


def test_a_loaded_result_plots_by_the_units_of_its_file(rc_result, tmp_path):
    saved = Result.load(rc_result.save(tmp_path / "rc.mat"))
    axes = saved.plot(["rc.c.v", "rc.r.i", "ratio"])
    assert [a.get_ylabel() for a in axes] == ["V", "A", NO_UNIT]
    np.testing.assert_array_equal(axes[0].get_lines()[0].get_ydata(), rc_result["rc.c.v"])
