"""FMU import (acausal.fmi.fmu_component, issue 17): an FMU exported by acausal, imported back
as a causal block and connected to acausal components.

The FMUs are built once per module in a temporary folder (about 3 s each). References: the
closed form of a mass-spring-damper under linear force feedback (underdamped), and the same
model written all in acausal (IDAS, tight tolerances), which shares no code with the FMU's
evaluation path (the FMU's binary is CasADi-generated C called through FMI by FMPy's
ctypes wrappers).
"""

from __future__ import annotations

import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")

import acausal as ac  # noqa: E402
from acausal import Model, Parameter, connect  # noqa: E402
from acausal.connectors import RealInput, RealOutput  # noqa: E402
from acausal.errors import FMUImportError, SolverError  # noqa: E402
from acausal.fmi import export_fmu, fmu_component  # noqa: E402
from tests.test_fmi import (  # noqa: E402 - the plant: s(0) = 1, v(0) = 0, y = s
    DrivenMSD,
    msd_closed_form,
)


class Feedback(Model):
    """The force law ``y = F0 - kf * u`` (an acausal component on the other side)."""

    F0 = Parameter(3.0)
    kf = Parameter(2.0)
    u = RealInput()
    y = RealOutput()

    def equations(self):
        yield self.y.u == self.F0 - self.kf * self.u.u


class AllAcausal(Model):
    """The reference: the plant written in acausal, in the same loop."""

    plant = DrivenMSD()
    ctrl = Feedback()

    def equations(self):
        connect(self.plant.y, self.ctrl.u)
        connect(self.ctrl.y, self.plant.u)
        return []


@pytest.fixture(scope="module")
def fmu(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("fmu_import")
    return export_fmu(ac.compile(DrivenMSD), folder / "MSD.fmu")


@pytest.fixture(scope="module")
def block(fmu):
    return fmu_component(fmu, name="MSDBlock")


def _with_fmu(block_cls):
    class WithFMU(Model):
        """The same loop with the plant imported from its FMU."""

        plant = block_cls()
        ctrl = Feedback()

        def equations(self):
            connect(self.plant.y_u, self.ctrl.u)
            connect(self.ctrl.y, self.plant.u_u)
            return []

    return WithFMU


def test_block_has_the_fmu_interface(block):
    """Members from modelDescription.xml: one RealInput per input, one RealOutput per output
    (acausal's FMUs list the states as outputs too), the real parameters with their
    defaults, one state variable per continuous state, fixed at the FMU's initial values."""
    decls = block._declarations
    assert type(decls["u_u"]).__name__ == "RealInput"
    outputs = sorted(n for n, d in decls.items() if type(d).__name__ == "RealOutput")
    assert outputs == ["m_s", "m_v", "y_u"]
    assert decls["k_c"].default == 4.0 and decls["d_d"].default == 0.4
    states = [m for _, m, _ in block.fmu_info.states]
    assert states == ["m_s_state", "m_v_state"]
    assert block.fmu_info.x0 == [1.0, 0.0]
    assert decls["m_s_state"].fixed and decls["m_s_state"].start == 1.0


def test_imported_fmu_matches_all_acausal_model_and_closed_form(block):
    """FMU in the loop == the all-acausal loop (1e-6 relative) == closed form with the
    feedback folded into the spring (k + kf, force F0)."""
    t_end = 5.0
    ref = ac.compile(AllAcausal).simulate(t_end, output_interval=0.05, rtol=1e-10, atol=1e-12)
    res = ac.compile(_with_fmu(block)).simulate(t_end, output_interval=0.05, rtol=1e-10,
                                                atol=1e-12)
    assert np.allclose(res.time, ref.time)
    s_ref, s_fmu = ref["plant.y.u"], res["plant.y_u.u"]
    scale = np.max(np.abs(s_ref))
    assert np.max(np.abs(s_fmu - s_ref)) <= 1e-6 * scale
    assert np.max(np.abs(res["ctrl.y.u"] - ref["ctrl.y.u"])) <= 1e-6 * np.max(
        np.abs(ref["ctrl.y.u"]))
    exact = msd_closed_form(res.time, F=3.0, k=4.0 + 2.0)
    assert np.max(np.abs(s_fmu - exact)) <= 1e-6 * scale
    assert np.max(np.abs(s_ref - exact)) <= 1e-6 * scale


def test_fmu_parameters_are_parameters_of_the_block(block):
    """A parameter of the FMU changed at compile time (with its unit from the model
    description) and at simulate time (CVODES, whose Jacobian goes through the FMU's
    directional derivatives) is honoured."""
    assert block._declarations["k_c"].unit == "N/m"  # the FMU's unit, so values with units
    model = ac.compile(_with_fmu(block), {"plant.k_c": "7 N/m"})
    res = model.simulate(4.0, output_interval=0.05, rtol=1e-10, atol=1e-12)
    exact = msd_closed_form(res.time, F=3.0, k=7.0 + 2.0)
    assert np.max(np.abs(res["plant.y_u.u"] - exact)) <= 1e-6
    res2 = model.simulate(4.0, solver="cvodes", output_interval=0.05, rtol=1e-10, atol=1e-12,
                          params={"plant.d_d": 0.8, "ctrl.kf": 1.0})
    exact2 = msd_closed_form(res2.time, F=3.0, k=7.0 + 1.0, c=0.8)
    assert np.max(np.abs(res2["plant.y_u.u"] - exact2)) <= 1e-6


def test_derivatives_of_the_fmu_function_match_the_equations(block):
    """The CasADi function's Jacobian (directional derivatives for states and inputs,
    central differences for time and parameters) against the plant's equations
    ``der(s) = v, der(v) = (u - c s - d v) / m``."""
    import casadi as ca

    f = block.fmu_function
    info = block.fmu_info
    names = ["time"] + [n for n, _, _ in info.states] + [n for n, _, _ in info.inputs] + [
        n for n, _, _ in info.parameters]
    values = {"time": 0.3, "m.s": 0.7, "m.v": -0.2, "u.u": 1.5, "m.m": 2.0, "k.c": 4.0,
              "d.d": 0.4}
    w = [values.get(n, 0.0) for n in names]
    sym = ca.SX.sym("w", len(w))
    jac = np.asarray(ca.Function("j", [sym], [ca.jacobian(f(sym), sym)])(w).full())
    row = 1  # der(m.v)
    col = {n: k for k, n in enumerate(names)}
    s, v, u, m, c, d = 0.7, -0.2, 1.5, 2.0, 4.0, 0.4
    assert jac[row, col["m.s"]] == pytest.approx(-c / m, rel=1e-9)
    assert jac[row, col["m.v"]] == pytest.approx(-d / m, rel=1e-9)
    assert jac[row, col["u.u"]] == pytest.approx(1 / m, rel=1e-9)
    assert jac[row, col["m.m"]] == pytest.approx(-(u - c * s - d * v) / m ** 2, rel=1e-6)
    assert jac[row, col["k.c"]] == pytest.approx(-s / m, rel=1e-6)
    assert jac[row, col["time"]] == pytest.approx(0.0, abs=1e-8)


def test_codegen_is_a_clear_error(block):
    model = ac.compile(_with_fmu(block))
    with pytest.raises(SolverError, match="codegen=False"):
        model.simulate(0.1, codegen=True)


def _rezip(src: Path, dst: Path, edit=None, drop: str | None = None) -> Path:
    """A copy of the FMU `src`, its modelDescription.xml passed through `edit`, the members
    starting with `drop` left out."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if drop and item.filename.startswith(drop):
                continue
            data = zin.read(item.filename)
            if edit and item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
    return dst


def test_bad_input_gets_named_errors(fmu, tmp_path):
    text = tmp_path / "notes.fmu"
    text.write_text("not a zip")
    with pytest.raises(FMUImportError, match="not an FMU"):
        fmu_component(text)
    with pytest.raises(FMUImportError, match="no such file"):
        fmu_component(tmp_path / "missing.fmu")
    empty = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "x")
    with pytest.raises(FMUImportError, match="no modelDescription.xml"):
        fmu_component(empty)
    fmi3 = _rezip(fmu, tmp_path / "fmi3.fmu",
                  lambda s: s.replace('fmiVersion="2.0"', 'fmiVersion="3.0"'))
    with pytest.raises(FMUImportError, match="FMI 3.0"):
        fmu_component(fmi3)
    cs = _rezip(fmu, tmp_path / "cs.fmu", lambda s: s.replace(
        "<ModelExchange ", "<CoSimulation ").replace("</ModelExchange>", "</CoSimulation>"))
    with pytest.raises(FMUImportError, match="Co-Simulation"):
        fmu_component(cs)
    events = _rezip(fmu, tmp_path / "events.fmu", lambda s: s.replace(
        'numberOfEventIndicators="0"', 'numberOfEventIndicators="2"'))
    with pytest.raises(FMUImportError, match="2 event indicators"):
        fmu_component(events)
    massless = _rezip(fmu, tmp_path / "massless.fmu", lambda s: s.replace(
        '<Real unit="kg" min="0.0" start="1.0" />', '<Real unit="kg" min="0.0" start="0.0" />'))
    with pytest.raises(FMUImportError, match="initialization with the default parameters "
                                             "failed.*the FMU logged"):
        fmu_component(massless)
    nobin = _rezip(fmu, tmp_path / "nobin.fmu", drop="binaries/")
    with pytest.raises(FMUImportError, match="no binary for this platform"):
        fmu_component(nobin)
    with pytest.raises(FMUImportError, match=r"no variable 'k.cc'.*'k.c'"):
        fmu_component(fmu, rename={"k.cc": "stiffness"})


def test_rename_and_folder_input(fmu, tmp_path):
    """An unpacked FMU folder is accepted; rename gives members other names; parameters
    limits the exposed ones (the others keep the FMU's values)."""
    folder = tmp_path / "unpacked"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    cls = fmu_component(folder, rename={"u.u": "force", "y.u": "pos"}, parameters=["k.c"])
    assert {"force", "pos"} <= set(cls._declarations)
    assert [m for _, m, _ in cls.fmu_info.parameters] == ["k_c"]

    class Loop(Model):
        plant = cls(k_c=7.0)
        ctrl = Feedback()

        def equations(self):
            connect(self.plant.pos, self.ctrl.u)
            connect(self.ctrl.y, self.plant.force)
            return []

    res = ac.compile(Loop).simulate(2.0, solver="cvodes", output_interval=0.1, rtol=1e-9,
                                    atol=1e-11)
    assert np.max(np.abs(res["plant.pos.u"] - msd_closed_form(res.time, 3.0, k=9.0))) <= 1e-6
    shutil.rmtree(folder)


def test_forward_substitution_keeps_call_nodes(block):
    """The defect behind the import's code-generation hook: CasADi 3.8's
    ``substitute_inplace`` returns one of a call's arguments for the call's output;
    ``acausal.compiler.symbolic.external.substitute_forward`` (what the code generator uses) gives the
    definitions' values, checked numerically against the FMU evaluated directly."""
    import casadi as ca

    from acausal.compiler.symbolic.external import substitute_forward

    f = block.fmu_function
    n = block.fmu_info.n_in
    w = ca.SX.sym("w", n)
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    out = f(w)
    defs = [out[1], a + out[0]]  # a = der(m.v), b = a + der(m.s)
    exprs = substitute_forward([a, b], defs, [b])
    point = [0.0, 0.7, -0.2, 1.5] + [1.0] * (n - 4)
    value = float(ca.Function("e", [w], [exprs[0]])(point))
    direct = f.instance.evaluate(np.array(point))
    assert value == pytest.approx(direct[1] + direct[0], rel=1e-12)


def test_two_blocks_of_one_fmu_with_different_parameters(block):
    """Two blocks of the same class (one FMU function, one FMU instance per parameter
    vector) with different stiffnesses and gains: each follows its own closed form."""

    class Two(Model):
        p1 = block(k_c=5.0)
        p2 = block(k_c=8.0)
        c1 = Feedback()
        c2 = Feedback(kf=1.0)

        def equations(self):
            connect(self.p1.y_u, self.c1.u)
            connect(self.c1.y, self.p1.u_u)
            connect(self.p2.y_u, self.c2.u)
            connect(self.c2.y, self.p2.u_u)
            return []

    res = ac.compile(Two).simulate(2.0, solver="cvodes", output_interval=0.05, rtol=1e-9,
                                   atol=1e-11)
    assert np.max(np.abs(res["p1.y_u.u"] - msd_closed_form(res.time, 3.0, k=7.0))) <= 1e-6
    assert np.max(np.abs(res["p2.y_u.u"] - msd_closed_form(res.time, 3.0, k=9.0))) <= 1e-6
    assert len(block.fmu_function._pool) >= 2
