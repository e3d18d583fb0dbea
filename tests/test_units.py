"""Units: parsing (against SI definitions), the dimensional check of equations, connection
sets, relations and when clauses, the three modes, parameters given with units, constants
with units, and the whole library in "error" mode.

Expected dimensions and factors are SI definitions (1 bar = 1e5 Pa, 1 US gallon = 231 in^3 =
3.785411784e-3 m^3, 0 degC = 273.15 K), not values the code produced.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import pkgutil
import warnings

import numpy as np
import pytest

import acausal as ac
from acausal import CompileOptions, Constant, Model, Parameter, Variable, der
from acausal.compiler.frontend.flatten import flatten
from acausal.errors import ParameterError, UnitError, UnitWarning
from acausal.library.electrical import ConstantVoltage, Ground, Resistor
from acausal.units import convert_value, format_dims, parse_unit
from benchmarks.structural_scaling import ladder
from tests.example_scripts import EXAMPLES, load

# exponents of (m, kg, s, A, K, mol, cd)
VOLT = (2, 1, -3, -1, 0, 0, 0)


@pytest.mark.parametrize("text, dims, scale", [
    ("N.m", (2, 1, -2, 0, 0, 0, 0), 1.0),
    ("m/s2", (1, 0, -2, 0, 0, 0, 0), 1.0),
    ("kg.m2", (2, 1, 0, 0, 0, 0, 0), 1.0),
    ("W/(m2.K)", (0, 1, -3, 0, -1, 0, 0), 1.0),
    ("N.m.s/rad", (2, 1, -1, 0, 0, 0, 0), 1.0),
    ("V", VOLT, 1.0),
    ("Ohm", (2, 1, -3, -2, 0, 0, 0), 1.0),
    ("1", (0,) * 7, 1.0),
    ("rad", (0,) * 7, 1.0),
    ("deg", (0,) * 7, np.pi / 180),
    ("bar", (-1, 1, -2, 0, 0, 0, 0), 1e5),
    ("kPa", (-1, 1, -2, 0, 0, 0, 0), 1e3),
    ("m3/h", (3, 0, -1, 0, 0, 0, 0), 1 / 3600),
    ("USG/min", (3, 0, -1, 0, 0, 0, 0), 231 * 0.0254**3 / 60),
    ("m/s**2", (1, 0, -2, 0, 0, 0, 0), 1.0),  # pint's own syntax
    ("s-1", (0, 0, -1, 0, 0, 0, 0), 1.0),
])
def test_parse_unit_against_si_definitions(text: str, dims: tuple, scale: float) -> None:
    u = parse_unit(text)
    assert u.dims == tuple(float(d) for d in dims)
    assert u.scale == pytest.approx(scale, rel=1e-12)


def test_offset_units_and_value_conversion() -> None:
    assert parse_unit("degC").offset == pytest.approx(273.15)
    assert convert_value("2 bar", "Pa", "p") == pytest.approx(2e5)
    assert convert_value("20 degC", "K", "T") == pytest.approx(293.15)
    assert convert_value("293.15 K", "degC", "T") == pytest.approx(20.0)
    assert convert_value("1500 mm", "m", "x") == pytest.approx(1.5)
    with pytest.raises(ValueError, match="dimension"):
        convert_value("2 m", "Pa", "p_set")
    with pytest.raises(ValueError, match="declares no unit"):
        convert_value("2 bar", "", "k")


def test_format_dims_names_derived_units() -> None:
    assert format_dims(tuple(float(d) for d in VOLT)).startswith("V ")
    assert format_dims((1.0, 0, -1.0, 0, 0, 0, 0)) == "m/s"
    assert format_dims((0.0,) * 7) == "1"


class _Pinned(Model):
    """One resistor's law written wrong: ``v == R + i`` (the issue's example)."""

    R = Parameter(2.0, unit="Ohm")
    v = Variable(unit="V")
    i = Variable(unit="A")

    def equations(self):
        yield self.v == self.R + self.i
        yield self.i == 1.0


def test_sum_of_resistance_and_current_is_an_error_naming_the_equation() -> None:
    with pytest.raises(UnitError) as err:
        ac.compile(_Pinned)
    msg = str(err.value)
    assert "self.v == self.R + self.i in <top>" in msg  # the equation as written
    assert "test_units.py:" in msg and "<top>" in msg
    assert "Ohm" in msg and "'i' in A" in msg
    assert len(err.value.problems) == 1


def test_warn_mode_compiles_with_a_warning_and_off_is_silent() -> None:
    with pytest.warns(UnitWarning, match=r"self\.R \+ self\.i"):
        m = ac.compile(_Pinned, options=CompileOptions(units="warn"))
    assert m.simulate(1.0, n_points=2)["v"][-1] == pytest.approx(3.0)  # R + i, as written
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ac.compile(_Pinned, options=CompileOptions(units="off"))
    with pytest.raises(ParameterError, match="units="):
        ac.compile(_Pinned, options=CompileOptions(units="strict"))


class _Mass(Model):
    m = Parameter(1.0, unit="kg")
    k = Parameter(1.0, unit="N/m")
    x = Variable(unit="m", start=1.0, fixed=True)
    v = Variable(unit="m/s", start=0.0, fixed=True)

    def equations(self):
        yield der(self.x) == self.v
        yield self.m * der(self.v) == -self.k * self.x


def test_consistent_oscillator_passes_and_derivatives_carry_per_second() -> None:
    res = ac.compile(_Mass).simulate(1.0, n_points=11)
    assert res["x"][-1] == pytest.approx(np.cos(1.0), rel=1e-4)

    class Wrong(_Mass):
        def equations(self):
            yield der(self.x) == self.x  # m/s against m
            yield self.m * der(self.v) == -self.k * self.x

    with pytest.raises(UnitError, match=r"left side is in m/s, the right side in m"):
        ac.compile(Wrong)


def test_unknown_unit_names_the_declaration() -> None:
    class Fruit(Model):
        x = Variable(unit="bananas", start=0.0)

        def equations(self):
            yield der(self.x) == 1.0

    with pytest.raises(UnitError, match=r"variable x .*'bananas' is not a unit"):
        ac.compile(Fruit)


def test_scale_mismatch_and_dimensionless_arguments() -> None:
    class Mixed(Model):
        p_bar = Parameter(1.0, unit="bar")
        p = Variable(unit="Pa")

        def equations(self):
            yield self.p == self.p_bar + self.p  # same dimension, scales 1e5 and 1

    with pytest.raises(UnitError, match="scaled by 100000"):
        ac.compile(Mixed)

    class Exp(Model):
        tau = Parameter(1.0, unit="s")
        y = Variable(unit="1")

        def equations(self):
            yield self.y == ac.math.exp(-self.tau)  # exp of seconds

    with pytest.raises(UnitError, match="argument .* of exp is in s"):
        ac.compile(Exp)

    class Fine(Model):
        tau = Parameter(2.0, unit="s")
        y = Variable(unit="1")

        def equations(self):
            yield self.y == ac.math.exp(-ac.time / self.tau) + 1  # a number adapts

    res = ac.compile(Fine).simulate(1.0, n_points=3)
    assert res["y"][-1] == pytest.approx(np.exp(-0.5) + 1)


def test_numbers_have_an_unknown_unit_as_in_openmodelica() -> None:
    """A product with a number is unknown (the number may be a physical constant written
    as a Python float), so ``h == 1004.5*T`` passes."""

    class Enthalpy(Model):
        T = Parameter(300.0, unit="K")
        h = Variable(unit="J/kg")

        def equations(self):
            yield self.h == 1004.5 * self.T

    assert ac.compile(Enthalpy).simulate(1.0, n_points=2)["h"][0] == pytest.approx(301350.0)


def test_relations_are_checked() -> None:
    class Cmp(Model):
        x = Variable(unit="m", start=0.0, fixed=True)
        t_end = Parameter(1.0, unit="s")

        def equations(self):
            yield der(self.x) == ac.if_else(self.x > self.t_end, 0.0, 1.0)

    with pytest.raises(UnitError, match="operands of <"):
        ac.compile(Cmp)


def test_connection_set_with_incompatible_units() -> None:
    class Circuit(Model):
        src = ConstantVoltage(V=1.0)
        r = Resistor(p={"v": {"unit": "m"}})
        g = Ground()

        def equations(self):
            ac.connect(self.src.p, self.r.p)
            ac.connect(self.r.n, self.src.n)
            ac.connect(self.src.n, self.g.p)

    with pytest.raises(UnitError) as err:
        ac.compile(Circuit)
    msg = str(err.value)
    assert "connection set" in msg and "r.p.v" in msg and "src.p.v" in msg


def test_parameters_given_with_units_are_converted() -> None:
    class Tank(Model):
        p0 = Parameter(1e5, unit="Pa")
        T0 = Parameter(300.0, unit="K")
        p = Variable(unit="Pa")

        def equations(self):
            yield self.p == self.p0

    m = ac.compile(Tank, {"p0": "2 bar", "T0": "20 degC"})
    assert m.parameters["p0"] == pytest.approx(2e5)
    assert m.parameters["T0"] == pytest.approx(293.15)
    assert m.simulate(1.0, n_points=2, params={"p0": "3 bar"})["p"][-1] == pytest.approx(3e5)
    with pytest.raises(ParameterError, match="p0.*dimension m"):
        ac.compile(Tank, {"p0": "2 m"})
    with pytest.raises(ParameterError, match="p0"):
        ac.compile(Tank).simulate(1.0, params={"p0": "2 s"})


def test_constants_with_units_convert_on_purpose_and_become_numbers() -> None:
    """Modelica's ``unitCurrent`` idiom: a dimensionless path parameter times a constant of
    1 A; the constant is gone from the flat system after the check."""

    class Path(Model):
        unit_current = Constant(1.0, unit="A")
        s = Variable(unit="1")
        i = Variable(unit="A")

        def equations(self):
            yield self.s == 2.0
            yield self.i == self.s * self.unit_current

    flat = flatten(Path)
    assert all("unit_current" not in str(e.rhs) for e in flat.equations)
    assert ac.compile(Path).simulate(1.0, n_points=2)["i"][-1] == pytest.approx(2.0)

    class NoConstant(Path):
        def equations(self):
            yield self.s == 2.0
            yield self.i == self.s

    with pytest.raises(UnitError):
        ac.compile(NoConstant)


def test_identical_stages_are_checked_once_but_a_modified_one_is_checked() -> None:
    """The first instance of a class stands for the others with the same units; an instance
    whose units were modified is checked on its own."""

    Ladder = ladder(20)  # the RC ladder of the scaling benchmark
    ac.compile(Ladder)

    # the 7th resistor's current declared in volts: its own law v = R*i is now wrong
    with pytest.raises(UnitError, match=r"rs\[6\]"):
        ac.compile(Ladder, {"rs[6].i": {"unit": "V"}})


def _library_models() -> list[type]:
    out: list[type] = []
    for pkg in ("acausal.library", "acausal.components"):
        mod = importlib.import_module(pkg)
        for info in pkgutil.walk_packages(mod.__path__, pkg + "."):
            m = importlib.import_module(info.name)
            for obj in vars(m).values():
                if (inspect.isclass(obj) and issubclass(obj, Model) and obj is not Model
                        and obj.__module__ == m.__name__ and obj not in out):
                    out.append(obj)
    return out


def _example_models() -> list[type]:
    out: list[type] = []
    for path in sorted(EXAMPLES.glob("*.py")):
        if path.name.startswith("_"):
            continue
        m = load(path.stem, reuse=True)
        out += [obj for obj in vars(m).values() if inspect.isclass(obj)
                and issubclass(obj, Model) and obj.__module__ == m.__name__]
    for path in sorted((EXAMPLES / "library").glob("*.py")):
        spec = importlib.util.spec_from_file_location(f"_units_{path.stem}", path)
        m = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(m)
        out += [obj for obj in vars(m).values() if inspect.isclass(obj)
                and issubclass(obj, Model) and obj.__module__ == m.__name__]
    return out


def test_the_whole_library_passes_in_error_mode() -> None:
    """Every model of the library, the SRPV components and the examples that can be
    instantiated with its defaults flattens with units="error" (the default)."""
    checked = 0
    for cls in _library_models() + _example_models():
        try:
            flatten(cls, check_balance=False, units="error")
        except UnitError:
            raise
        except Exception:  # partial or needs arguments: not a complete model
            continue
        checked += 1
    assert checked > 100


def test_every_number_factor_is_unknown_also_two() -> None:
    """CasADi writes 2*x as twice(x): the same rule as 3*x (a product with a number is
    unknown), so sin(2*time) and sin(3*time) are both accepted."""

    class Twice(Model):
        y = Variable(unit="1")
        z = Variable(unit="1")

        def equations(self):
            yield self.y == ac.sin(2 * ac.time)
            yield self.z == ac.sin(3 * ac.time)

    res = ac.compile(Twice).simulate(1.0, n_points=2)
    assert res["y"][-1] == pytest.approx(np.sin(2.0))


def test_cli_param_with_a_unit_is_converted(capsys) -> None:
    """``acausal stats --param src.V="2 kV"`` reaches compile() as a quantity and is
    converted to the declared unit (V)."""
    from acausal.cli import main, parse_params
    from acausal.library.demos import RC

    assert parse_params(["src.V=2 kV"], RC) == {"src.V": "2 kV"}
    assert parse_params(["src.V=2"], RC) == {"src.V": 2.0}
    m = ac.compile(RC, parse_params(["src.V=2 kV"], RC))
    assert m.parameters["src.V"] == pytest.approx(2000.0)
    assert main(["stats", "acausal.library.demos:RC", "--no-cache", "--param",
                 "src.V=2 s"]) == 2
    assert "dimension s" in capsys.readouterr().err
