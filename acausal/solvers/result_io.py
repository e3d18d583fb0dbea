"""Result files: the Modelica trajectory ``.mat`` layout, CSV, and parquet/HDF5 via pandas.

This module reads and writes plain data (:class:`ResultData`: a time grid, named columns,
parameters, units); :meth:`acausal.solvers.Result.save` and :meth:`~acausal.solvers.Result.load`
are the user's entry points and turn it into and out of a result.

The ``.mat`` file is what OpenModelica and Dymola write (MATLAB v4, "binTrans" storage), so
their post-processors (DyMat, ModelicaRes, OMPython, the tools' plot windows) read it:

``Aclass``
    4 text rows: ``"Atrajectory"``, ``"1.1"``, ``""``, ``"binTrans"`` (``"binNormal"``: every
    matrix below stored the other way round; both are read).
``name``, ``description``
    Text matrices with one column per signal (padded with blanks); ``name[:, 0]`` is
    ``time``. The description holds the unit as ``[unit]``, as Dymola writes it.
``dataInfo``
    int32, one column per signal: ``[matrix, column, interpolation, extrapolation]``.
    ``matrix`` 0 is the abscissa (time), 1 ``data_1``, 2 ``data_2``; ``column`` is the
    1-based row of that matrix, negative for a negated alias (the signal is minus the
    stored values); interpolation 0 (linear); extrapolation -1 (undefined outside the
    time range) for trajectories, 0 (keep the value) for parameters.
``data_1``
    Parameters, one row each, two columns (the value at the start and the stop time);
    row 1 is ``[t0, tEnd]``.
``data_2``
    Trajectories, one row each, one column per output time; row 1 is time. Trajectories
    that are equal (aliases) or opposite share one row.

CSV holds ``time`` and one column per name, nothing else (the parameters are constant
columns; units are not kept): any spreadsheet or ``pandas.read_csv`` reads it. Parquet and
HDF5 hold the same table through pandas and need pyarrow (or fastparquet) and PyTables.
"""

from __future__ import annotations

import csv
import importlib.util
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from acausal.errors import FileFormatError, MissingDependencyError, OptionError, optional_import

__all__ = ["ResultData", "write", "read", "SUFFIXES"]

SUFFIXES = (".mat", ".csv", ".parquet", ".h5", ".hdf5", ".hdf")
"""File suffixes :func:`write` and :func:`read` know (the format is chosen by the suffix)."""

ACLASS = ("Atrajectory", "1.1", "", "binTrans")
"""The ``Aclass`` rows of the files written here."""

_UNIT = re.compile(r"\s*\[([^\]|]*)(?:\|[^\]]*)?\]\s*$")


@dataclass
class ResultData:
    """What a result file holds.

    Attributes
    ----------
    time : numpy.ndarray
        Output times (repeated at an event: left and right limit).
    columns : dict of str to numpy.ndarray
        Trajectories by name, each ``len(time)`` long, in file order.
    parameters : dict of str to float
        Time-invariant parameters by name (``data_1`` of a ``.mat``; empty for a table).
    units : dict of str to str
        Unit of the names that have one.
    """

    time: np.ndarray
    columns: dict[str, np.ndarray]
    parameters: dict[str, float] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise OptionError(f"{path}: unknown result file type {path.suffix or '(no suffix)'!r}; "
                          f"use one of {', '.join(SUFFIXES)}")
    return suffix


def write(data: ResultData, path: str | Path) -> Path:
    """Write ``data`` to ``path`` in the format its suffix names (see :data:`SUFFIXES`)."""
    path = Path(path)
    suffix = _suffix(path)
    if suffix == ".mat":
        _write_mat(data, path)
    elif suffix == ".csv":
        _write_csv(data, path)
    else:
        df = _frame(data, suffix, path)
        if suffix == ".parquet":
            df.to_parquet(path, index=False)
        else:
            df.to_hdf(path, key="result", mode="w")
    return path


def read(path: str | Path) -> ResultData:
    """Read a file written by :func:`write` (a ``.mat`` also from OpenModelica or Dymola)."""
    path = Path(path)
    suffix = _suffix(path)
    if not path.is_file():
        raise FileNotFoundError(f"no result file {path}")
    if suffix == ".mat":
        return _read_mat(path)
    if suffix == ".csv":
        return _read_csv(path)
    pd = _pandas_for(suffix, path)
    df = pd.read_parquet(path) if suffix == ".parquet" else pd.read_hdf(path, key="result")
    return _table(path, [str(c) for c in df.columns], df.to_numpy(dtype=float))


# -- tables --------------------------------------------------------------------------------

def _table_names(data: ResultData) -> list[str]:
    return [*data.columns, *(n for n in data.parameters if n not in data.columns)]


def _table_matrix(data: ResultData) -> np.ndarray:
    n = len(data.time)
    cols = [data.time] + [data.columns[k] if k in data.columns else
                          np.full(n, data.parameters[k]) for k in _table_names(data)]
    return np.column_stack([np.asarray(c, float) for c in cols]) if n else np.zeros((0, 1))


def _table(path: Path, header: list[str], matrix: np.ndarray) -> ResultData:
    if not header or header[0] != "time":
        raise FileFormatError(f"{path}: the first column must be 'time', got "
                              f"{header[0] if header else 'no columns'!r}")
    matrix = np.asarray(matrix, float).reshape(-1, len(header))
    return ResultData(time=matrix[:, 0].copy(),
                      columns={n: matrix[:, i + 1].copy() for i, n in enumerate(header[1:])})


def _write_csv(data: ResultData, path: Path) -> None:
    with path.open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["time", *_table_names(data)])
        out.writerows(_table_matrix(data).tolist())  # repr of floats: exact round trip


def _read_csv(path: Path) -> ResultData:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise FileFormatError(f"{path}: empty CSV file, expected a 'time' column and names")
    try:
        values = [[float(v) for v in row] for row in rows[1:] if row]
    except ValueError as exc:
        raise FileFormatError(f"{path}: not a result table (a value is no number: {exc})"
                              ) from None
    return _table(path, rows[0], np.array(values, float))


def _engine_installed(suffix: str) -> bool:
    """Whether the package pandas needs for `suffix` (pyarrow or fastparquet, PyTables) is
    installed (looked up, not imported)."""
    engines = ("pyarrow", "fastparquet") if suffix == ".parquet" else ("tables",)
    return any(importlib.util.find_spec(e) is not None for e in engines)


def _pandas_for(suffix: str, path: Path):
    """pandas, after checking that the engine the format needs is installed."""
    pd = optional_import("pandas", "data", f"a {suffix} result file")
    if not _engine_installed(suffix):
        need = "pyarrow (or fastparquet)" if suffix == ".parquet" else "PyTables"
        pip = "pyarrow" if suffix == ".parquet" else "tables"
        raise MissingDependencyError(f"{path.name}: a {suffix} result file needs {need}, "
                                     f"which is not installed: pip install {pip} (or "
                                     "pip install 'acausal[files]'; or save as .mat or .csv)")
    return pd


def _frame(data: ResultData, suffix: str, path: Path):
    pd = _pandas_for(suffix, path)
    return pd.DataFrame(_table_matrix(data), columns=["time", *_table_names(data)])


# -- the Modelica .mat layout --------------------------------------------------------------

def _text_matrix(rows: list[str]) -> np.ndarray:
    """One string per row, blank-padded; UTF-8 bytes as characters (MATLAB v4 text is bytes)."""
    raw = [r.encode("utf-8").decode("latin-1") for r in rows]
    width = max([len(r) for r in raw] + [1])
    return np.array([list(r.ljust(width)) for r in raw], dtype="<U1").reshape(len(raw), width)


def _decode_rows(chars: np.ndarray) -> list[str]:
    """The strings of the rows of a text matrix (trailing blanks and NULs dropped)."""
    out = []
    for row in np.atleast_2d(chars):
        text = "".join(row).rstrip(" \0")
        try:
            text = text.encode("latin-1").decode("utf-8")
        except (UnicodeEncodeError, UnicodeDecodeError):
            pass  # a latin-1 file: keep the characters as read
        out.append(text)
    return out


def _write_mat(data: ResultData, path: Path) -> None:
    sio = _scipy_io()
    time = np.asarray(data.time, float)
    if not len(time):
        raise OptionError(f"{path}: the result has no time points; nothing to save")
    params = list(data.parameters)
    names = ["time", *params]
    info = [[0, 1, 0, -1]] + [[1, i + 2, 0, 0] for i in range(len(params))]
    data1 = [[time[0], time[-1]]] + [[data.parameters[n]] * 2 for n in params]
    rows: list[np.ndarray] = [time]
    row_of: dict[bytes, int] = {}  # the bytes of a stored row -> its 1-based index
    for n, values in data.columns.items():
        if n in data.parameters:
            continue
        v = np.asarray(values, float) + 0.0  # -0.0 -> 0.0: equal rows have equal bytes
        k = row_of.get(v.tobytes())
        if k is None:
            k = row_of.get((-v + 0.0).tobytes())
            k = None if k is None else -k
        if k is None:
            rows.append(v)
            k = row_of[v.tobytes()] = len(rows)
        names.append(n)
        info.append([2, k, 0, -1])
    descriptions = [f"[{data.units[n]}]" if data.units.get(n) else "" for n in names]
    if data.units.get("time") is None:
        descriptions[0] = "Simulation time [s]"
    sio.savemat(str(path), {  # binTrans: one column per signal, per time point
        "Aclass": _text_matrix(list(ACLASS)),
        "name": np.ascontiguousarray(_text_matrix(names).T),
        "description": np.ascontiguousarray(_text_matrix(descriptions).T),
        "dataInfo": np.ascontiguousarray(np.array(info, dtype=np.int32).T),
        "data_1": np.array(data1, dtype=float),
        "data_2": np.vstack(rows),
    }, format="4")


def _scipy_io():
    import scipy.io

    return scipy.io


def _read_mat(path: Path) -> ResultData:
    sio = _scipy_io()
    try:
        m = sio.loadmat(str(path), chars_as_strings=False)
    except Exception as exc:  # scipy raises several types for a file that is no MATLAB file
        raise FileFormatError(f"{path}: not a MATLAB file ({exc})") from None
    missing = [k for k in ("Aclass", "name", "dataInfo") if k not in m]
    aclass = _decode_rows(m["Aclass"]) if "Aclass" in m else []
    if missing or not aclass or aclass[0] != "Atrajectory":
        raise FileFormatError(
            f"{path}: not a Modelica trajectory file (Aclass 'Atrajectory' with name, "
            f"dataInfo, data_1, data_2); missing: {', '.join(missing) or 'Atrajectory'}")
    trans = len(aclass) > 3 and aclass[3] == "binTrans"
    if len(aclass) > 1 and aclass[1] != "1.1":
        raise FileFormatError(f"{path}: trajectory file version {aclass[1]!r}; only 1.1 is read")

    def normal(key: str) -> np.ndarray:  # one row per signal (name/dataInfo) or per sample
        a = np.atleast_2d(m[key])
        return a.T if trans else a

    names = _decode_rows(normal("name"))
    descriptions = (_decode_rows(normal("description")) if "description" in m
                    else [""] * len(names))
    info = normal("dataInfo").astype(int)
    matrices = {j: (np.atleast_2d(m[f"data_{j}"]) if trans
                    else np.atleast_2d(m[f"data_{j}"]).T)  # one row per stored column
                for j in (1, 2) if f"data_{j}" in m}
    if len(info) != len(names) or 2 not in matrices:
        raise FileFormatError(f"{path}: {len(names)} names, {len(info)} dataInfo entries "
                              f"and {'a' if 2 in matrices else 'no'} data_2 matrix")
    time = matrices[2][0].astype(float)
    columns: dict[str, np.ndarray] = {}
    parameters: dict[str, float] = {}
    units: dict[str, str] = {}
    for name, desc, (j, k, *_rest) in zip(names, descriptions, info):
        unit = _UNIT.search(desc)
        if unit and unit.group(1).strip():
            units[name] = unit.group(1).strip()
        if j == 0:
            continue
        if j not in matrices or not 0 < abs(k) <= len(matrices[j]):
            raise FileFormatError(f"{path}: dataInfo of {name!r} points at column {k} of "
                                  f"data_{j}, which does not exist")
        values = np.sign(k) * matrices[j][abs(k) - 1].astype(float)
        if j == 1:
            parameters[name] = float(values[0])
        else:
            columns[name] = values
    return ResultData(time=time, columns=columns, parameters=parameters, units=units)
