"""The top-level API: ``acausal.linearize`` takes the solvers' defaults, ``report()`` of a
component checks the name the way ``Statistics.for_component`` does, and unknown variable
attributes in modifications name the modified variable."""

from __future__ import annotations

import control
import numpy as np
import pytest

import acausal as ac
from acausal.connectors import RealInput, TranslationalFlange
from acausal.errors import UnknownNameError
from acausal.lang import Model, connect
from acausal.library.demos import RLC, MassSpringDamper
from acausal.library.translational import Mass
from acausal.solvers import linearize as solvers_linearize

# MassSpringDamper: m = 1 kg, spring c = 4 N/m, damper d = 0.4 N s/m
M, C, D = 1.0, 4.0, 0.4
A_MSD = np.array([[0.0, 1.0], [-C / M, -D / M]])


class Push(Model):
    """Force ``F.u`` [N] pushing the flange in the positive direction."""

    flange = TranslationalFlange()
    F = RealInput()

    def equations(self):
        yield self.flange.f == -self.F.u


class DrivenMSD(MassSpringDamper):
    """MassSpringDamper with a top-level force input ``u`` on the free flange of the mass."""

    u = RealInput()
    push = Push()

    def equations(self):
        yield from super().equations()
        connect(self.push.flange, self.m.flange_b)
        yield self.push.F.u == self.u.u


def _sorted_eigs(a: np.ndarray) -> np.ndarray:
    return np.array(sorted(np.linalg.eigvals(a), key=lambda z: (z.real, z.imag)))


def test_linearize_defaults_are_the_top_level_inputs_and_the_states():
    m = ac.compile(DrivenMSD)
    sys = ac.linearize(m)
    assert isinstance(sys, control.StateSpace)
    assert sys.state_labels == ["m.s", "m.v"]
    assert sys.input_labels == ["u_u"] and sys.output_labels == ["m_s", "m_v"]
    np.testing.assert_allclose(sys.A, A_MSD, atol=1e-12)
    np.testing.assert_allclose(_sorted_eigs(sys.A), _sorted_eigs(A_MSD), atol=1e-8)
    np.testing.assert_allclose(_sorted_eigs(sys.A),
                               sorted(np.roots([M, D, C]), key=lambda z: (z.real, z.imag)),
                               atol=1e-8)
    np.testing.assert_allclose(sys.B, [[0.0], [1.0 / M]], atol=1e-12)
    np.testing.assert_allclose(sys.C, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(sys.D, np.zeros((2, 1)), atol=1e-12)
    # the wrapper is the solvers' function on the problem, defaults included
    direct = solvers_linearize(m.problem)
    for a, b in zip((sys.A, sys.B, sys.C, sys.D), (direct.A, direct.B, direct.C, direct.D)):
        np.testing.assert_array_equal(a, b)


def test_linearize_without_inputs_defaults_to_the_states_not_an_empty_system():
    m = ac.compile(MassSpringDamper)
    # no top-level inputs: the autonomous system x' = A x, y = x (B and D have no columns)
    for sys in (ac.linearize(m), solvers_linearize(m.problem)):
        assert isinstance(sys, control.StateSpace)
        assert sys.state_labels == ["m.s", "m.v"] and sys.output_labels == ["m_s", "m_v"]
        assert sys.ninputs == 0 and sys.B.shape == (2, 0) and sys.D.shape == (2, 0)
        np.testing.assert_allclose(_sorted_eigs(sys.A),
                                   sorted(np.roots([M, D, C]), key=lambda z: (z.real, z.imag)),
                                   atol=1e-8)
        np.testing.assert_allclose(sys.C, np.eye(2), atol=1e-12)
    # python-control works on it: poles, and the free response from s = 1 is
    # s(t) = e^{-a t} (cos(wd t) + a / wd sin(wd t)), a = D / (2 M), wd = sqrt(C/M - a^2)
    np.testing.assert_allclose(sorted(sys.poles(), key=lambda z: (z.real, z.imag)),
                               _sorted_eigs(A_MSD), atol=1e-8)
    T = np.linspace(0.0, 5.0, 51)
    resp = control.initial_response(sys, T=T, X0=[1.0, 0.0])
    a = D / (2 * M)
    wd = np.sqrt(C / M - a**2)
    np.testing.assert_allclose(resp.outputs[0], np.exp(-a * T) * (np.cos(wd * T)
                                                                  + a / wd * np.sin(wd * T)),
                               atol=1e-6)
    sys = ac.linearize(m, outputs=[])
    assert sys.state_labels == ["m.s", "m.v"] and sys.ninputs == 0 and sys.noutputs == 0
    np.testing.assert_allclose(_sorted_eigs(sys.A), _sorted_eigs(A_MSD), atol=1e-8)


def test_linearize_explicit_inputs_outputs_and_operating_point_still_work():
    m = ac.compile(DrivenMSD)
    sys = ac.linearize(m, None, ["u.u"], ["m.s", "k.f"])  # positional, as before
    assert sys.input_labels == ["u_u"] and sys.output_labels == ["m_s", "k_f"]
    np.testing.assert_allclose(sys.A, A_MSD, atol=1e-12)
    np.testing.assert_allclose(sys.C, [[1.0, 0.0], [C, 0.0]], atol=1e-12)
    # parameters reach the matrices without recompiling
    stiff = ac.linearize(m, inputs=["u.u"], outputs=["m.s"], params={"k.c": 9.0})
    np.testing.assert_allclose(stiff.A, [[0.0, 1.0], [-9.0, -D]], atol=1e-12)
    assert ac.linearize(m.problem, inputs=["u.u"], outputs=["m.v"]).output_labels == ["m_v"]
    with pytest.raises(UnknownNameError, match="did you mean 'u.u'"):
        ac.linearize(m, inputs=["u.uu"])
    with pytest.raises(TypeError):
        ac.linearize(m, input=["u.u"])  # unknown keyword arguments are rejected


def test_report_of_a_component_checks_the_name_like_for_component():
    m = ac.compile(RLC)
    with pytest.raises(UnknownNameError) as by_report:
        m.report("cc")
    with pytest.raises(UnknownNameError) as by_stats:
        m.statistics.for_component("cc")
    assert str(by_report.value) == str(by_stats.value)
    assert "'cc'" in str(by_report.value) and "RLC" in str(by_report.value)
    assert by_report.value.suggestions == ["c"]
    text = m.report("c")
    assert "States: c.v" in text and "l.i" not in text.split("Sorted equations")[0]
    assert m.report("") == m.report()


def test_report_of_a_component_computes_the_statistics_once(monkeypatch):
    from acausal.compiler.backend import report as report_module
    from acausal.compiler.backend import statistics as statistics_module

    m = ac.compile(RLC)
    calls = []
    real = statistics_module.compute

    def counting(cs, path="", exclude=()):
        calls.append(path)
        return real(cs, path, exclude)

    monkeypatch.setattr(statistics_module, "compute", counting)
    monkeypatch.setattr(report_module, "compute", counting)
    m.report("c")
    assert calls == ["c"]


@pytest.mark.parametrize("make, path, attr, suggestion", [
    (lambda: Mass(s={"startt": 1.0}), "s", "startt", "start"),
    (lambda: MassSpringDamper(m={"s": {"startt": 1.0}}), "m.s", "startt", "start"),
    (lambda: (MassSpringDamper, {"m.s.fixd": True}), "m.s", "fixd", "fixed"),
])
def test_unknown_attribute_in_a_modification_names_the_variable(make, path, attr, suggestion):
    target = make()
    model, overrides = target if isinstance(target, tuple) else (target, {})
    with pytest.raises(UnknownNameError) as ei:
        ac.compile(model, overrides)
    assert str(ei.value) == (f"modification of {path}: variable attribute {attr!r} does not "
                             f"exist (did you mean {suggestion!r}?)")
    assert ei.value.path == path
    assert ei.value.__cause__ is None and ei.value.__suppress_context__


def test_unknown_name_errors_carry_the_name_and_the_path():
    # `name` used to be None: AttributeError.__init__ reset it after it was set
    with pytest.raises(UnknownNameError) as parameter:
        ac.compile(MassSpringDamper, {"k.cc": 1.0})
    err = parameter.value
    assert (err.name, err.path, err.suggestions) == ("cc", "k.cc", ["c"])
    assert isinstance(err, AttributeError) and err.args[0].startswith("modification 'k.cc'")
    with pytest.raises(UnknownNameError) as attribute:  # re-raised naming the variable
        ac.compile(MassSpringDamper, {"m.s.startt": 1.0})
    assert (attribute.value.name, attribute.value.path) == ("startt", "m.s")
    assert attribute.value.suggestions == ["start"]  # kept through the re-raise
    with pytest.raises(UnknownNameError) as output:  # names given to the solvers
        ac.linearize(ac.compile(MassSpringDamper), outputs=["m.ss"])
    assert (output.value.name, output.value.path) == ("m.ss", "MassSpringDamper")
    assert output.value.suggestions == ["m.s"]


def test_every_error_class_is_exported_by_acausal_errors():
    """Each exception and warning class defined in acausal.errors is in its ``__all__``."""
    import inspect

    import acausal.errors as errors

    defined = {n for n, o in vars(errors).items() if inspect.isclass(o)
               and issubclass(o, (Exception, Warning)) and o.__module__ == errors.__name__}
    assert defined <= set(errors.__all__), sorted(defined - set(errors.__all__))
