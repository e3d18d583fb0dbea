"""Result files (.mat in the Modelica trajectory layout, .csv, parquet/HDF5), the pickling of
CompiledModel, and the notebook displays (issue 15, "Results").

The .mat files are decoded here by the layout OpenModelica and Dymola document, with
scipy.io.loadmat and the helper ``_decode_trajectory_file`` below (not with the code under
test): ``Aclass`` rows, ``name``/``description`` as char matrices with one column per signal
("binTrans"), ``dataInfo`` columns ``[matrix, signed column, interpolation,
extrapolation]``, parameters in ``data_1``, trajectories in ``data_2``. The values are
compared with the result's own arrays and with the RC circuit's closed form
``c.v(t) = V (1 - exp(-t / (R C)))``. Files in the other ("binNormal") storage and CSV files
are written by hand here and read with ``Result.load``.
"""

from __future__ import annotations

import csv
import html
import pickle
import re
import struct
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import acausal as ac
from acausal.compiled import CompiledModel
from acausal.errors import (
    DetachedModelError,
    FileFormatError,
    MissingDependencyError,
    OptionError,
    UnknownNameError,
)
from acausal.library import demos
from acausal.solvers import Result
from acausal.solvers.result import SavedResult
from acausal.solvers.result_io import ResultData

ROOT = Path(__file__).resolve().parents[1]
V, R, C = 2.0, 10.0, 0.1  # the RC demo: src.V, r.R, c.C


@pytest.fixture(scope="module")
def rc_model() -> CompiledModel:
    return ac.compile(demos.RC)


@pytest.fixture(scope="module")
def rc(rc_model) -> Result:
    return rc_model.simulate(1.0, n_points=21, rtol=1e-9, atol=1e-12)


def _closed_form(t: np.ndarray) -> np.ndarray:
    return V * (1 - np.exp(-t / (R * C)))


def _chars(matrix: np.ndarray, by_column: bool) -> list[str]:
    """Strings of a loadmat char matrix, one per column (binTrans) or per row."""
    m = np.asarray(matrix)
    lines = m.T if by_column else m
    return ["".join(line).rstrip(" \0") for line in lines]


def _decode_trajectory_file(path: Path) -> dict:
    """Decode a binTrans trajectory file by the documented layout, independently of
    acausal: name -> values (data_1 entries as a pair [start, end])."""
    m = scipy.io.loadmat(str(path), chars_as_strings=False)
    aclass = _chars(m["Aclass"], by_column=False)
    assert aclass == ["Atrajectory", "1.1", "", "binTrans"]
    names = _chars(m["name"], by_column=True)
    descriptions = _chars(m["description"], by_column=True)
    info = m["dataInfo"]
    assert info.dtype == np.int32 and info.shape == (4, len(names))
    data = {1: m["data_1"], 2: m["data_2"]}  # binTrans: one row per stored signal
    out = {}
    for i, name in enumerate(names):
        matrix, column, interpolation, extrapolation = (int(v) for v in info[:, i])
        assert interpolation == 0
        if matrix == 0:
            out[name] = data[2][0]
            continue
        out[name] = np.sign(column) * data[matrix][abs(column) - 1]
    return {"names": names, "descriptions": dict(zip(names, descriptions)), "info": info,
            "values": out, "raw": m}


# -- .mat --------------------------------------------------------------------------------

def test_mat_file_in_the_modelica_layout(rc, tmp_path):
    path = rc.save(tmp_path / "rc.mat")
    f = _decode_trajectory_file(path)
    names, values, info, m = f["names"], f["values"], f["info"], f["raw"]
    assert names[0] == "time" and list(info[:, 0]) == [0, 1, 0, -1]
    assert sorted(names[1:]) == sorted(rc.names)  # every name, parameters included
    # time: row 1 of data_2, and [t0, tEnd] as row 1 of data_1
    np.testing.assert_array_equal(m["data_2"][0], rc.time)
    np.testing.assert_array_equal(m["data_1"][0], [rc.time[0], rc.time[-1]])
    assert m["data_1"].shape[1] == 2 and m["data_2"].shape[1] == len(rc.time)
    col = {n: info[:, i] for i, n in enumerate(names)}
    for name in rc.names:  # data_1 holds the values at the start and the end
        expected = rc[name][[0, -1]] if col[name][0] == 1 else rc[name]
        np.testing.assert_array_equal(values[name], expected, err_msg=name)
    # parameters in data_1 (keep their value outside the time range), trajectories in data_2
    for p, value in (("src.V", V), ("r.R", R), ("c.C", C)):
        assert col[p][0] == 1 and col[p][3] == 0
        np.testing.assert_array_equal(values[p], [value, value])
    for n in ("c.v", "r.i", "der(c.v)", "src.i"):
        assert col[n][0] == 2 and col[n][3] == -1
    # the closed form of the RC circuit, and its current (V - v) / R
    t = values["time"]
    np.testing.assert_allclose(values["c.v"], _closed_form(t), atol=1e-7)
    np.testing.assert_allclose(values["r.i"], (V - _closed_form(t)) / R, atol=1e-8)
    # aliases share a stored row; the source's current is minus the resistor's (negated
    # alias: negative column)
    assert m["data_2"].shape[0] < len(rc.names) - 3 + 1
    assert col["src.i"][1] == -col["r.i"][1] or col["src.p.i"][1] == -col["r.i"][1]
    assert (info[1] < 0).any()
    # units in the descriptions, as [unit]
    assert f["descriptions"]["c.v"] == "[V]" and f["descriptions"]["r.R"] == "[Ohm]"
    assert f["descriptions"]["der(c.v)"] == "[V/s]"


def _v4_headers(raw: bytes) -> list[tuple[str, int, int, int]]:
    """(name, type, rows, columns) of each matrix of a little-endian MATLAB v4 file, walked
    by the format's headers (type = 1000 M + 100 O + 10 P + T; P: 0 double, 2 int32, 5
    uint8)."""
    size = {0: 8, 1: 4, 2: 4, 3: 2, 4: 2, 5: 1}
    out, pos = [], 0
    while pos < len(raw):
        mopt, rows, cols, imag, namelen = struct.unpack("<5i", raw[pos:pos + 20])
        name = raw[pos + 20:pos + 20 + namelen].rstrip(b"\0").decode()
        out.append((name, mopt, rows, cols))
        pos += 20 + namelen + rows * cols * size[(mopt // 10) % 10] * (2 if imag else 1)
    return out


def test_mat_file_headers_are_matlab_v4_text_int32_and_doubles(rc, tmp_path):
    raw = rc.save(tmp_path / "rc.mat").read_bytes()
    heads = _v4_headers(raw)
    n, nt = len(rc.names) + 1, len(rc.time)
    assert [h[0] for h in heads] == ["Aclass", "name", "description", "dataInfo", "data_1",
                                     "data_2"]
    types = {h[0]: h[1:] for h in heads}
    assert types["Aclass"] == (51, 4, 11)  # uint8 text, 4 rows of 11 characters
    assert types["name"][0] == 51 and types["name"][2] == n  # one column per signal
    assert types["description"][0] == 51 and types["description"][2] == n
    assert types["dataInfo"] == (20, 4, n)  # int32
    assert types["data_1"] == (0, 4, 2)  # doubles: time and the three parameters
    assert types["data_2"][0] == 0 and types["data_2"][2] == nt


def test_mat_round_trip_reads_like_the_result(rc, tmp_path):
    saved = Result.load(rc.save(tmp_path / "rc.mat"))
    assert isinstance(saved, SavedResult)
    assert sorted(saved.names) == sorted(rc.names)
    np.testing.assert_array_equal(saved.time, rc.time)
    for name in rc.names:
        np.testing.assert_array_equal(saved[name], rc[name])
    assert saved.params == {"src.V": V, "r.R": R, "c.C": C}
    assert saved.final("c.v") == rc.final("c.v")
    assert saved.final("c.v") == pytest.approx(_closed_form(1.0), abs=1e-7)
    assert saved.units["c.v"] == "V" and saved.unit("r.i") == "A" and saved.units["time"] == "s"
    assert saved.states == ["c.v"] and "c.v" in saved and "nope" not in saved
    df = saved.to_pandas(["c.v", "r.i"])
    np.testing.assert_array_equal(df.index.to_numpy(), rc.time)
    np.testing.assert_array_equal(df["r.i"].to_numpy(), rc["r.i"])
    with pytest.raises(UnknownNameError, match="did you mean 'c.v'"):
        saved["c.vv"]


def test_names_select_what_is_written(rc, tmp_path):
    f = _decode_trajectory_file(rc.save(tmp_path / "a.mat", names=["c.v", "der(c.v)"]))
    assert f["names"] == ["time", "src.V", "r.R", "c.C", "c.v", "der(c.v)"]
    np.testing.assert_allclose(f["values"]["der(c.v)"], np.exp(-f["values"]["time"]) *
                               V / (R * C), atol=1e-6)  # d/dt of the closed form
    f = _decode_trajectory_file(rc.save(tmp_path / "b.mat", names=["c.v"], parameters=False))
    assert f["names"] == ["time", "c.v"] and f["raw"]["data_1"].shape == (1, 2)
    with pytest.raises(UnknownNameError, match="c.vv"):
        rc.save(tmp_path / "c.mat", names=["c.vv"])
    assert not (tmp_path / "c.mat").exists()


def test_hybrid_result_keeps_both_event_limits_and_its_discrete_trajectories(tmp_path):
    res = ac.compile(demos.BouncingBall).simulate(1.5, n_points=16)
    f = _decode_trajectory_file(res.save(tmp_path / "ball.mat"))
    col = {n: f["info"][:, i] for i, n in enumerate(f["names"])}
    t = f["values"]["time"]
    assert len(t) == len(res.time) and len(np.unique(t)) < len(t)  # event times twice
    first = [e.time for e in res.events if e.kind == "state"][0]
    # until the first impact: free fall from 1 m
    before = t <= first
    np.testing.assert_allclose(f["values"]["h"][before], 1 - 9.81 / 2 * t[before] ** 2,
                               atol=1e-6)
    assert col["impact"][0] == 2  # a discrete entry that changes: a trajectory
    np.testing.assert_array_equal(f["values"]["impact"], res["impact"])
    assert col["g"][0] == 1 and f["values"]["g"][0] == 9.81
    loaded = Result.load(tmp_path / "ball.mat")
    np.testing.assert_array_equal(loaded["v"], res["v"])
    assert loaded.states == ["h", "v"]


def _text(rows: list[str]) -> np.ndarray:
    width = max(len(r) for r in rows)
    return np.array([list(r.ljust(width)) for r in rows])


def test_load_reads_a_binnormal_file_written_by_hand(tmp_path):
    # Dymola's "binNormal" storage: one row per name and per time point (written here with
    # scipy directly, following the documented layout); a negated alias and a parameter
    t = np.linspace(0.0, 1.0, 5)
    path = tmp_path / "normal.mat"
    scipy.io.savemat(str(path), {
        "Aclass": _text(["Atrajectory", "1.1", "", "binNormal"]),
        "name": _text(["time", "k", "x", "y", "minus_x"]),
        "description": _text(["Time [s]", "gain [1/s]", "position [m]", "", "[m|mm]"]),
        "dataInfo": np.array([[0, 1, 0, -1], [1, 2, 0, 0], [2, 2, 0, -1], [2, 3, 0, -1],
                              [2, -2, 0, -1]], np.int32),
        "data_1": np.array([[0.0, 3.0], [1.0, 3.0]]),
        "data_2": np.column_stack([t, t ** 2, np.sin(t)]),
    }, format="4")
    r = Result.load(path)
    assert r.names == ["x", "y", "minus_x", "k"]
    np.testing.assert_array_equal(r.time, t)
    np.testing.assert_array_equal(r["x"], t ** 2)
    np.testing.assert_array_equal(r["minus_x"], -t ** 2)
    np.testing.assert_array_equal(r["y"], np.sin(t))
    assert r.params == {"k": 3.0} and r.final("k") == 3.0
    assert r.units == {"time": "s", "k": "1/s", "x": "m", "minus_x": "m"}


def test_load_reads_an_openmodelica_style_bintrans_file_written_by_hand(tmp_path):
    t = np.array([0.0, 0.5, 0.5, 1.0])
    path = tmp_path / "om.mat"
    scipy.io.savemat(str(path), {
        "Aclass": _text(["Atrajectory", "1.1", " ", "binTrans"]),
        "name": np.ascontiguousarray(_text(["time", "p", "der(s)", "s"]).T),
        "description": np.ascontiguousarray(_text(["", "", "", ""]).T),
        "dataInfo": np.ascontiguousarray(np.array(
            [[0, 1, 0, -1], [1, 2, 0, 0], [2, 2, 0, -1], [2, 3, 0, -1]], np.int32).T),
        "data_1": np.array([[0.0, 1.0], [2.5, 2.5]]),
        "data_2": np.vstack([t, [1.0, 1.0, -1.0, -1.0], [0.0, 0.5, 0.5, 0.0]]),
    }, format="4")
    r = Result.load(path)
    assert r.states == ["s"] and r.params == {"p": 2.5}
    np.testing.assert_array_equal(r["der(s)"], [1.0, 1.0, -1.0, -1.0])


def test_files_that_are_not_trajectory_files(tmp_path):
    other = tmp_path / "other.mat"
    scipy.io.savemat(str(other), {"a": np.eye(2)}, format="4")
    with pytest.raises(FileFormatError, match="other.mat.*not a Modelica trajectory file"):
        Result.load(other)
    junk = tmp_path / "junk.mat"
    junk.write_bytes(b"not a mat file at all")
    with pytest.raises(FileFormatError, match="junk.mat"):
        Result.load(junk)
    with pytest.raises(FileNotFoundError):
        Result.load(tmp_path / "absent.mat")
    with pytest.raises(OptionError, match=r"'\.txt'.*\.mat, \.csv"):
        Result.load(tmp_path / "x.txt")


# -- .csv, parquet, HDF5 -----------------------------------------------------------------

def test_csv_is_a_plain_table_with_time_first(rc, tmp_path):
    path = rc.save(tmp_path / "rc.csv")
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0][0] == "time" and sorted(rows[0][1:]) == sorted(rc.names)
    table = np.array(rows[1:], float)
    np.testing.assert_array_equal(table[:, 0], rc.time)
    for j, name in enumerate(rows[0][1:], start=1):
        np.testing.assert_array_equal(table[:, j], rc[name])  # exact: floats as repr
    np.testing.assert_allclose(table[:, rows[0].index("c.v")], _closed_form(rc.time),
                               atol=1e-7)
    loaded = Result.load(path)
    assert loaded.params == {} and loaded.units == {}  # a table keeps names and values only
    np.testing.assert_array_equal(loaded["r.R"], np.full(len(rc.time), R))
    np.testing.assert_array_equal(loaded["der(c.v)"], rc["der(c.v)"])


def test_csv_written_by_hand_and_bad_tables(tmp_path):
    good = tmp_path / "hand.csv"
    good.write_text('time,"a[1,2]",b\n0,1,2\n1,3,4\n')
    r = Result.load(good)
    assert r.names == ["a[1,2]", "b"] and list(r["a[1,2]"]) == [1.0, 3.0]
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,1\n")
    with pytest.raises(FileFormatError, match="first column must be 'time', got 't'"):
        Result.load(bad)
    bad.write_text("time,x\n0,high\n")
    with pytest.raises(FileFormatError, match="bad.csv.*no number"):
        Result.load(bad)


@pytest.mark.parametrize("suffix, engine, needed", [(".parquet", "pyarrow", "pyarrow"),
                                                    (".h5", "tables", "PyTables")])
def test_parquet_and_hdf5_name_the_missing_package(rc, tmp_path, monkeypatch, suffix, engine,
                                                   needed):
    from acausal.solvers import result_io

    monkeypatch.setattr(result_io, "_engine_installed", lambda suffix: False)  # as if absent
    with pytest.raises(MissingDependencyError,
                       match=rf"needs {needed}.*pip install {engine}.*acausal\[files\]"):
        rc.save(tmp_path / f"rc{suffix}")
    assert not (tmp_path / f"rc{suffix}").exists()


def test_parquet_round_trip_read_by_pyarrow(rc, tmp_path):
    """The parquet file holds time and one column per name, as pyarrow itself reads it."""
    pq = pytest.importorskip("pyarrow.parquet")
    path = rc.save(tmp_path / "rc.parquet", names=["c.v", "r.i"], parameters=False)
    table = pq.read_table(path)
    assert table.column_names == ["time", "c.v", "r.i"]
    np.testing.assert_allclose(table.column("c.v").to_numpy(), _closed_form(rc.time),
                               atol=1e-7)
    back = Result.load(path)
    assert back.names == ["c.v", "r.i"]
    np.testing.assert_array_equal(back.time, rc.time)
    np.testing.assert_array_equal(back["r.i"], rc["r.i"])


def test_hdf5_round_trip_read_by_pytables(rc, tmp_path):
    """The HDF5 file has the table under the key ``result`` (PyTables opens it)."""
    tables = pytest.importorskip("tables")
    path = rc.save(tmp_path / "rc.h5", names=["c.v"], parameters=False)
    with tables.open_file(str(path)) as h5:
        assert "/result" in h5
    back = Result.load(path)
    assert back.names == ["c.v"]
    np.testing.assert_allclose(back["c.v"], _closed_form(rc.time), atol=1e-7)


def test_unknown_suffix_and_empty_result(rc, tmp_path):
    with pytest.raises(OptionError, match="unknown result file type '.xlsx'"):
        rc.save(tmp_path / "rc.xlsx")
    empty = SavedResult(ResultData(time=np.zeros(0), columns={"x": np.zeros(0)}), name="e")
    with pytest.raises(OptionError, match="no time points"):
        empty.save(tmp_path / "e.mat")


# -- CompiledModel pickling -----------------------------------------------------------------

_WORKER = """
import sys
import acausal.compiler.pipeline as pipeline
from acausal.compiled import CompiledModel

def no_compiling(*args, **kwargs):
    raise AssertionError("the worker compiled the model")

pipeline.compile_structure = no_compiling
m = CompiledModel.load(sys.argv[1])
res = m.simulate(1.0, n_points=11, rtol=1e-9, atol=1e-12)
print(m.detached, repr(res.final("c.v")), repr(res.final("r.i")))
print("acausal.library.demos" in sys.modules)
"""


def test_compiled_model_simulates_in_another_process_without_recompiling(rc_model, tmp_path):
    path = rc_model.save(tmp_path / "rc.pkl")
    out = subprocess.run([sys.executable, "-c", _WORKER, str(path)], capture_output=True,
                         text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    (detached, v, i), (imported_library,) = (line.split() for line in
                                              out.stdout.splitlines())
    assert detached == "True" and imported_library == "False"  # no model class needed
    assert float(v) == pytest.approx(_closed_form(1.0), abs=1e-7)
    assert float(i) == pytest.approx((V - _closed_form(1.0)) / R, abs=1e-8)


def test_a_loaded_model_keeps_simulation_statistics_and_the_report(rc_model):
    clone = pickle.loads(pickle.dumps(rc_model))
    assert not rc_model.detached and clone.detached
    assert str(clone.statistics) == str(rc_model.statistics)
    assert clone.report() == rc_model.report()
    assert clone.states == ["c.v"] and clone.parameters == rc_model.parameters
    assert repr(clone) == repr(rc_model)
    assert clone._repr_latex_() is None and "CompiledModel RC" in clone._repr_html_()
    for call, what in ((lambda: clone.latex(), "latex()"),
                       (lambda: clone.plot_incidence(), "plot_incidence()"),
                       (lambda: clone.report("c"), "report('c')"),
                       (lambda: clone.causal, "causal"), (lambda: clone.flat, "flat")):
        with pytest.raises(DetachedModelError, match=rf"{re.escape(what)} of RC needs the "
                                                     r"structural analysis.*acausal\.compile"):
            call()
    again = pickle.loads(pickle.dumps(clone))  # a loaded model pickles again
    assert again.report() == rc_model.report()
    res = again.simulate(1.0, n_points=5, rtol=1e-9, atol=1e-12)
    assert res.final("c.v") == pytest.approx(_closed_form(1.0), abs=1e-7)


def test_compiled_model_load_of_another_file(tmp_path):
    path = tmp_path / "dict.pkl"
    path.write_bytes(pickle.dumps({"a": 1}))
    with pytest.raises(FileFormatError, match="holds a dict, not a CompiledModel"):
        CompiledModel.load(path)
    path.write_bytes(b"garbage")
    with pytest.raises(FileFormatError, match="not a pickled CompiledModel"):
        CompiledModel.load(path)


# -- notebook display ---------------------------------------------------------------------

def test_statistics_html_has_the_figures_and_escapes(rc_model):
    st = rc_model.statistics
    page = st._repr_html_()
    # the RC demo: one state c.v, three parameters, no algebraic loop
    assert "<td>Continuous time states</td><td>1  (c.v)</td>" in page
    assert "<td>Parameters</td><td>3</td>" in page
    assert f"<td>Alias variables</td><td>{st.alias}</td>" in page
    odd = replace(st, state_names=["a<b>&c"], warnings=["x < y"])
    page = odd._repr_html_()
    assert "a&lt;b&gt;&amp;c" in page and "x &lt; y" in page and "<b>" not in page


def test_compiled_model_html(rc_model):
    page = rc_model._repr_html_()
    assert "1 states, 0 algebraic variables, 3 parameters" in page
    assert "<tr><td>c.v</td><td>0</td><td>V</td></tr>" in page  # state, start, unit
    assert "<caption>Statistics</caption>" in page
    assert "<details><summary>equations</summary>$$" in page  # the LaTeX display, folded
    clone = pickle.loads(pickle.dumps(rc_model))
    clone.name = "RC<script>"
    assert "RC&lt;script&gt;" in clone._repr_html_() and "<script>" not in clone._repr_html_()


def test_result_html(rc, tmp_path):
    page = rc._repr_html_()
    assert "Result of RC" in page and "<td>points</td><td>21</td>" in page
    assert "<td>status</td><td>success</td>" in page and "<td>solver</td><td>idas</td>" in page
    assert f"<td>steps</td><td>{rc.stats['steps']}</td>" in page
    assert f"<tr><td>c.v</td><td>{_closed_form(1.0):.6g} V</td></tr>" in page
    odd = SavedResult(ResultData(time=np.array([0.0, 1.0]),
                                 columns={"x<y": np.array([1.0, 2.0]),
                                          "der(x<y)": np.zeros(2)}), name="<odd>")
    page = odd._repr_html_()
    assert "SavedResult of &lt;odd&gt;" in page and "<td>x&lt;y</td><td>2</td>" in page
    assert "<odd>" not in page and "<td>status</td><td>loaded</td>" in page
    assert html.unescape("x&lt;y") == "x<y"
