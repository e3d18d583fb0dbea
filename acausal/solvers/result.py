"""Simulation results: named trajectories, evaluated lazily from the stored states.

A :class:`Result` stores the time grid, the states and (when the solver produced them) the
algebraic variables at the output points, plus the parameter vector. Any other model
variable - aliases, explicitly solved variables, derivatives ``der(name)``, parameters - is
computed on first access from its CasADi expression, vectorized over the time grid with
``Function.map``, and then kept.

The reading API (``r["name"]``, ``names``, ``final``, ``to_pandas``, ``plot``, ``save``) is
:class:`ResultBase`'s, shared by :class:`Result` and by :class:`SavedResult`, the plain
columns that :meth:`ResultBase.load` reads back from a file (formats in
:mod:`acausal.solvers.result_io`).
"""

from __future__ import annotations

import html
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from acausal.errors import UnknownNameError, optional_import

if TYPE_CHECKING:
    import pandas as pd

    from acausal.problem import DAEProblem
    from acausal.solvers import result_io
    from acausal.solvers.initialization import InitializationInfo
    from acausal.solvers.problem_functions import ProblemFunctions

__all__ = ["Result", "ResultBase", "SavedResult", "EventRecord", "NO_UNIT"]

NO_UNIT = "(no unit)"
"""Y label of the axis of :meth:`ResultBase.plot` that holds the names without a unit."""


@dataclass
class EventRecord:
    """One event of a hybrid simulation (an entry of :attr:`Result.events`).

    Attributes
    ----------
    time : float
        When it happened.
    kind : {"initial", "state", "time", "terminal"}
        The start event, a zero crossing located by the root finder, a scheduled time
        event (``sample``, ``time >= t0``), or the final event.
    name : str
        Which crossing(s) or time event(s), as written in the model.
    changes : dict of str to (float, float)
        Discrete entries and states (``reinit``) that changed: name -> (before, after).
    """

    time: float
    kind: str
    name: str
    changes: dict[str, tuple[float, float]] = field(default_factory=dict)


class ResultBase:
    """The reading API of a result: trajectories by name over :attr:`time`.

    Subclasses provide :attr:`names`, :attr:`params`, :attr:`units`, :attr:`states` and
    ``_evaluate(name)`` (the stored array, raising :class:`~acausal.errors.UnknownNameError`
    for a name that is not there); everything a user reads goes through the methods here,
    whether the result comes from a simulation (:class:`Result`) or from a file
    (:class:`SavedResult`).
    """

    time: np.ndarray
    stats: dict[str, Any]
    status: str
    events: list[EventRecord]

    # -- what a subclass provides ----------------------------------------------------------
    @property
    def names(self) -> list[str]:  # pragma: no cover - abstract
        """Every readable name."""
        raise NotImplementedError

    @property
    def states(self) -> list[str]:  # pragma: no cover - abstract
        """Names of the states (what :meth:`plot` draws by default)."""
        raise NotImplementedError

    @property
    def params(self) -> dict[str, float]:  # pragma: no cover - abstract
        """Parameter values by name."""
        raise NotImplementedError

    @property
    def units(self) -> dict[str, str]:  # pragma: no cover - abstract
        """Declared unit by name, for the names that have one."""
        raise NotImplementedError

    @property
    def model_name(self) -> str:  # pragma: no cover - abstract
        """Name of the simulated model (may be empty for a loaded file)."""
        raise NotImplementedError

    def _evaluate(self, name: str) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _evaluate_all(self) -> None:
        """Hook: compute every name at once before a full table is read (default: no-op)."""

    # -- reading -------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.time)

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def __getitem__(self, name: str) -> np.ndarray:
        """Trajectory of `name` at the output times (a copy).

        Raises
        ------
        UnknownNameError
            `name` is not in the result; the message suggests close names.
        """
        return self._evaluate(name).copy()

    def final(self, name: str) -> float:
        """Value of `name` at the last output time."""
        val = self._evaluate(name)
        if not len(val):
            raise ValueError(f"the result of {self.model_name} has no time points")
        return float(val[-1])

    def unit(self, name: str) -> str:
        """Declared unit of `name` (``""`` when it has none; an unknown name raises)."""
        self._evaluate(name)
        return self.units.get(name, "")

    def to_pandas(self, names: Sequence[str] | str | None = None) -> pd.DataFrame:
        """A DataFrame indexed by time with one column per name (default: all names)."""
        pd = optional_import("pandas", "data", "Result.to_pandas()")

        if isinstance(names, str):
            names = [names]
        if names is None:
            names = self.names
            self._evaluate_all()
        data = {n: self._evaluate(n) for n in names}
        return pd.DataFrame(data, index=pd.Index(self.time, name="time"))

    def plot(self, names: Iterable[str] | str | None = None, ax: Any = None,
             **kwargs: Any) -> Any:
        """Plot trajectories against time with matplotlib, one axis per unit.

        Without `ax`, the names are grouped by their declared unit (:attr:`units`) onto
        stacked axes sharing the time axis, in the order their units first appear among
        `names`, each labelled with its unit and a legend of its names; the names without
        a unit share a last axis labelled ``"(no unit)"`` (:data:`NO_UNIT`). Pressure in Pa
        and position in m thus never share a scale.

        Parameters
        ----------
        names : str or list of str, optional
            Variables to plot (default: the states).
        ax : matplotlib.axes.Axes, optional
            One axes to draw every name into (labelled with the unit when they share one);
            a new figure is made when omitted.
        **kwargs
            Passed to ``Axes.plot``.

        Returns
        -------
        matplotlib.axes.Axes or list of matplotlib.axes.Axes
            `ax` when given; else the one axes when there is one unit, or the list of axes
            from top to bottom (as ``plt.subplots`` squeezes its result).
        """
        plt = optional_import("matplotlib.pyplot", "plot", "Result.plot()")

        if names is None:
            names = self.states
        elif isinstance(names, str):
            names = [names]
        names = list(names)
        values = {n: self._evaluate(n) for n in names}  # unknown names fail before drawing
        units = self.units
        if ax is not None:
            groups = [(_unit_label(names, units), names)]
            axes = [ax]
        else:
            groups = _unit_groups(names, units) or [("", [])]
            _, grid = plt.subplots(len(groups), 1, sharex=True, squeeze=False,
                                   figsize=(6.4, 1.0 + 2.4 * len(groups)))
            axes = list(grid[:, 0])
        for a, (label, group) in zip(axes, groups):
            for n in group:
                a.plot(self.time, values[n], label=n, **kwargs)
            if label:
                a.set_ylabel(label)
            if group:
                a.legend()
        axes[-1].set_xlabel("time [s]")
        if ax is not None:
            return ax
        return axes[0] if len(axes) == 1 else axes

    # -- files, display ------------------------------------------------------------------
    def save(self, path: str | Path, names: Iterable[str] | None = None, *,
             parameters: bool = True) -> Path:
        """Write time and trajectories to a file; the suffix picks the format.

        ``.mat``: the trajectory layout of OpenModelica and Dymola (parameters in
        ``data_1``, trajectories in ``data_2``, units in the descriptions), read by their
        tools and post-processors; ``.csv``: a plain table (``time`` then one column per
        name); ``.parquet``, ``.h5``/``.hdf5``: the same table through pandas (needs
        pyarrow or PyTables). See :mod:`acausal.solvers.result_io`.

        Parameters
        ----------
        path : str or Path
            File to write (overwritten).
        names : iterable of str, optional
            Names to write (default: every name: states, algebraic variables, the other
            outputs, derivatives and parameters).
        parameters : bool
            Also write every parameter when `names` is given (default True).

        Returns
        -------
        Path
            The file written. :meth:`load` reads it back.
        """
        from acausal.solvers import result_io

        return result_io.write(self._data(names, parameters), path)

    def _data(self, names: Iterable[str] | None, parameters: bool) -> result_io.ResultData:
        from acausal.solvers import result_io

        if names is None:
            self._evaluate_all()
            chosen = self.names
        else:
            chosen = [names] if isinstance(names, str) else list(names)
            if parameters:
                chosen += [n for n in self.params if n not in chosen]
        values = {n: self._evaluate(n) for n in chosen}  # unknown names fail here
        params = self.params
        constant = {n: float(values[n][0]) for n in chosen if n in params and len(values[n])
                    and np.all(values[n] == values[n][0])}
        units = self.units
        return result_io.ResultData(
            time=np.asarray(self.time, float),
            columns={n: v for n, v in values.items() if n not in constant},
            parameters=constant, units={n: units[n] for n in chosen if n in units})

    @staticmethod
    def load(path: str | Path) -> SavedResult:
        """Read a result file (``.mat``, also one of OpenModelica or Dymola, ``.csv``,
        ``.parquet``, ``.h5``) as a :class:`SavedResult`, which reads like a result:
        ``r["name"]``, ``names``, ``time``, ``final``, ``params``, ``to_pandas``, ``plot``.

        A ``.csv`` (or parquet/HDF5) table keeps names and values only: its parameters are
        plain constant columns (``params`` is empty) and its units are not known.

        Raises
        ------
        FileFormatError
            The file is not in the layout its suffix says.
        MissingDependencyError
            Parquet/HDF5 without pandas and pyarrow / PyTables.
        """
        from acausal.solvers import result_io

        path = Path(path)
        return SavedResult(result_io.read(path), name=path.stem)

    def _repr_html_(self) -> str:
        """Notebook display: model, time span, size, status, solver statistics and the
        final values of the states, as a compact table (names escaped)."""
        t = self.time
        span = f"{t[0]:g} .. {t[-1]:g} s" if len(t) else "empty"
        rows = [("time", span), ("points", str(len(t))), ("names", str(len(self.names))),
                ("status", self.status)]
        if getattr(self, "message", ""):
            rows.append(("message", self.message))
        if self.events:
            rows.append(("events", str(len(self.events))))
        rows += [(str(k), _short(v)) for k, v in self.stats.items()]
        states = self.states
        head = f"{type(self).__name__} of {self.model_name or '?'}"
        out = [f"<div><strong>{html.escape(head)}</strong>", _html_table(rows)]
        if states and len(t):
            shown = states[:20]
            units = self.units
            out.append(_html_table(
                [(n, f"{self.final(n):.6g}" + (f" {units[n]}" if n in units else ""))
                 for n in shown], header=("state", f"at t = {t[-1]:g}")))
            if len(states) > len(shown):
                out.append(f"<p>... {len(states) - len(shown)} more states</p>")
        out.append("</div>")
        return "\n".join(out)


class Result(ResultBase):
    """Trajectories of one simulation.

    Parameters
    ----------
    problem : DAEProblem
        The simulated problem.
    functions : ProblemFunctions
        Its CasADi functions (used to evaluate outputs).
    time : numpy.ndarray
        Output times reached.
    x : numpy.ndarray
        States, shape ``(len(time), n_x)``.
    z : numpy.ndarray or None
        Algebraic variables, shape ``(len(time), n_z)``; None to compute them on demand
        with `z_provider` (ODE-form solvers integrate x only).
    p : numpy.ndarray
        Parameter vector used.
    stats : dict
        Solver statistics (see :func:`~acausal.solvers.simulate`).
    initialization : InitializationInfo, optional
        What the initialization did.
    status : {"success", "interrupted", "failed", "terminated"}
        ``"interrupted"``: stopped by Ctrl-C; ``"failed"``: partial result of a solver
        failure (attached to the :class:`~acausal.errors.SolverError`); ``"terminated"``:
        a ``terminate()`` of a hybrid model ended the run (its message in `message`).
    message : str
        Why the result is partial, if it is.
    z_provider : callable, optional
        ``() -> z`` array, called once when z is first needed.
    p_rows : numpy.ndarray, optional
        Hybrid runs: the parameter vector of every row, shape ``(len(time), n_p)`` (the
        discrete entries change at events); None when `p` holds for every row.
    events : list of EventRecord, optional
        Hybrid runs: the events, in order.

    Attributes
    ----------
    time : numpy.ndarray
    stats : dict
    status : str
    interrupted : bool
        True when the simulation was stopped by Ctrl-C; the result then ends at the last
        completed output point.
    events : list of EventRecord
        The events of a hybrid run (empty for a continuous model). At each event other
        than the initial one, `time` holds the event time twice: the left limit (before
        the event iteration) then the right limit (after it), as Modelica tools write
        them; ``to_pandas`` keeps both rows (a non-unique time index).

    Examples
    --------
    >>> res = simulate(problem, 10.0)            # doctest: +SKIP
    >>> res["C.v"][-1], res.final("C.v")         # doctest: +SKIP
    >>> res.to_pandas(["C.v", "R.i"]).plot()     # doctest: +SKIP
    """

    def __init__(self, problem: DAEProblem, functions: ProblemFunctions, time: np.ndarray,
                 x: np.ndarray, z: np.ndarray | None, p: np.ndarray, *,
                 stats: dict[str, Any] | None = None,
                 initialization: InitializationInfo | None = None, status: str = "success",
                 message: str = "", z_provider: Callable[[], np.ndarray] | None = None,
                 p_rows: np.ndarray | None = None,
                 events: list[EventRecord] | None = None) -> None:
        self.problem = problem
        self._fns = functions
        self.time = np.asarray(time, dtype=float)
        self._x = np.asarray(x, dtype=float).reshape(len(self.time), problem.n_x)
        self._z = None if z is None else np.asarray(z, float).reshape(len(self.time),
                                                                        problem.n_z)
        self._z_provider = z_provider
        self._p = np.asarray(p, dtype=float)
        self._p_rows = None if p_rows is None else np.asarray(p_rows, float)
        self.events: list[EventRecord] = list(events or [])
        self.stats: dict[str, Any] = dict(stats or {})
        self.initialization = initialization
        self.status = status
        self.message = message
        self._values: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ basic views
    @property
    def interrupted(self) -> bool:
        """Whether Ctrl-C stopped the simulation before the stop time."""
        return self.status == "interrupted"

    @property
    def names(self) -> list[str]:
        """Every readable name: all model variables, derivatives and parameters."""
        return list(self.problem.outputs)

    @property
    def states(self) -> list[str]:
        """Names of the states."""
        return list(self.problem.x_names)

    @property
    def x(self) -> np.ndarray:
        """States at the output times, shape ``(len(time), n_x)`` (a copy)."""
        return self._x.copy()

    @property
    def z(self) -> np.ndarray:
        """Algebraic variables at the output times, shape ``(len(time), n_z)`` (a copy)."""
        return self._zarr().copy()

    @property
    def params(self) -> dict[str, float]:
        """Parameter values used, by name."""
        return self.problem.parameter_dict(self._p)

    @property
    def units(self) -> dict[str, str]:
        """Declared unit by name (``problem.units``: ``"der(x)"`` has x's unit over s)."""
        return dict(getattr(self.problem, "units", None) or {})

    @property
    def model_name(self) -> str:
        """Name of the simulated problem."""
        return self.problem.name

    @property
    def p(self) -> np.ndarray:
        """Parameter vector used (a copy)."""
        return self._p.copy()

    def __contains__(self, name: object) -> bool:
        return name in self.problem.outputs

    def __repr__(self) -> str:
        t = (f"t = {self.time[0]:g} .. {self.time[-1]:g}" if len(self.time) else "empty")
        return (f"<Result {self.problem.name!r} {t}, {len(self.time)} points, "
                f"{len(self.problem.outputs)} names, solver={self.stats.get('solver')}, "
                f"status={self.status}>")

    # ------------------------------------------------------------------ evaluation
    def _zarr(self) -> np.ndarray:
        if self._z is None:
            if self._z_provider is None or self.problem.n_z == 0:
                self._z = np.zeros((len(self.time), self.problem.n_z))
            else:
                self._z = np.asarray(self._z_provider(), float).reshape(
                    len(self.time), self.problem.n_z)
                self._z_provider = None
        return self._z

    def _pmat(self) -> np.ndarray:
        """The parameters for a mapped evaluation: one column, or one per row (hybrid)."""
        return self._p if self._p_rows is None else self._p_rows.T

    def _unknown(self, name: str) -> UnknownNameError:
        return UnknownNameError(f"no variable {name!r} in the result of {self.problem.name}",
                                path=self.problem.name, name=name,
                                candidates=list(self.problem.outputs), ignore_case=True)

    def _evaluate(self, name: str) -> np.ndarray:
        cached = self._values.get(name)
        if cached is not None:
            return cached
        if name not in self.problem.outputs:
            raise self._unknown(name)
        n = len(self.time)
        where = self._fns.symbol_index.get(name)
        if where is not None:
            kind, i = where
            if kind == "x":
                val = self._x[:, i].copy()
            elif kind == "z":
                val = self._zarr()[:, i].copy()
            else:
                val = (np.full(n, self._p[i]) if self._p_rows is None
                       else self._p_rows[:, i].copy())
        elif n == 0:
            val = np.zeros(0)
        else:
            f = self._fns.output_function(name)
            z = (self._zarr() if self._fns.depends_on_z(name)
                 else np.zeros((n, self.problem.n_z)))
            with np.errstate(all="ignore"):
                val = self._fns.at_points(f)(n, self.time[None, :], self._x.T, z.T,
                                             self._pmat())[0].ravel()
        self._values[name] = val
        return val

    def _evaluate_all(self) -> None:
        """Evaluate every output in one vectorized call (faster than one by one)."""
        n = len(self.time)
        todo = [nm for nm in self.problem.outputs if nm not in self._values]
        if not todo or n == 0:
            return
        f = self._fns.outputs_all()
        z = self._zarr() if self.problem.n_z else np.zeros((n, 0))
        with np.errstate(all="ignore"):
            vals = self._fns.at_points(f)(n, self.time[None, :], self._x.T, z.T,
                                          self._pmat())[0]
        for k, nm in enumerate(self.problem.outputs):
            self._values.setdefault(nm, vals[k].copy())


class SavedResult(ResultBase):
    """A result read back from a file (:meth:`ResultBase.load`): plain columns, read with
    the same API as a :class:`Result` (``r["name"]``, ``names``, ``time``, ``final``,
    ``params``, ``units``, ``to_pandas``, ``plot``, ``save``).

    Parameters are readable by name like the trajectories (constant columns). The states
    are not recorded in a file; :attr:`states` (what :meth:`plot` draws by default) are
    the names ``x`` whose ``der(x)`` is in the file.

    Parameters
    ----------
    data : acausal.solvers.result_io.ResultData
        What the file holds.
    name : str
        Where it came from (the file's stem), for messages.
    """

    def __init__(self, data: result_io.ResultData, name: str = "") -> None:
        self.time = np.asarray(data.time, float)
        n = len(self.time)
        self._columns: dict[str, np.ndarray] = {k: np.asarray(v, float)
                                                for k, v in data.columns.items()}
        for k, v in data.parameters.items():
            self._columns.setdefault(k, np.full(n, float(v)))
        self._params = {k: float(v) for k, v in data.parameters.items()}
        self._units = dict(data.units)
        self._name = name
        self.stats: dict[str, Any] = {}
        self.status = "loaded"
        self.message = ""
        self.events: list[EventRecord] = []

    @property
    def names(self) -> list[str]:
        """Every name in the file (time excluded)."""
        return list(self._columns)

    @property
    def states(self) -> list[str]:
        """The names ``x`` whose derivative ``der(x)`` is in the file."""
        return [n for n in self._columns if f"der({n})" in self._columns]

    @property
    def params(self) -> dict[str, float]:
        """The parameters the file records as such (``data_1`` of a ``.mat``)."""
        return dict(self._params)

    @property
    def units(self) -> dict[str, str]:
        """The units the file records (the descriptions of a ``.mat``)."""
        return dict(self._units)

    @property
    def model_name(self) -> str:
        """The file's stem."""
        return self._name

    def __contains__(self, name: object) -> bool:
        return name in self._columns

    def __repr__(self) -> str:
        t = (f"t = {self.time[0]:g} .. {self.time[-1]:g}" if len(self.time) else "empty")
        return (f"<SavedResult {self._name!r} {t}, {len(self.time)} points, "
                f"{len(self._columns)} names, {len(self._params)} parameters>")

    def _evaluate(self, name: str) -> np.ndarray:
        val = self._columns.get(name)
        if val is None:
            raise UnknownNameError(f"no variable {name!r} in the saved result {self._name}",
                                   path=self._name, name=name, candidates=list(self._columns),
                                   ignore_case=True)
        return val


def _unit_groups(names: Sequence[str], units: Mapping[str, str]
                 ) -> list[tuple[str, list[str]]]:
    """``(y label, names)`` per axis of :meth:`ResultBase.plot`: one per unit in the order
    of first appearance, then the names without a unit under :data:`NO_UNIT`."""
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(units.get(n, ""), []).append(n)
    out = [(u, g) for u, g in groups.items() if u]
    if "" in groups:
        out.append((NO_UNIT, groups[""]))
    return out


def _unit_label(names: Sequence[str], units: Mapping[str, str]) -> str:
    """Y label of one axis holding all `names`: their unit when they share one."""
    found = {units.get(n, "") for n in names}
    return found.pop() if len(found) == 1 else ""


def _short(value: Any) -> str:
    """A statistics value for a table cell (floats to 6 significant digits)."""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _html_table(rows: Sequence[tuple[str, str]], header: tuple[str, str] | None = None
                ) -> str:
    """A two-column HTML table of ``(key, value)`` rows, both escaped."""
    e = html.escape
    out = ["<table>"]
    if header:
        out.append(f"<tr><th>{e(header[0])}</th><th>{e(header[1])}</th></tr>")
    out += [f"<tr><td>{e(str(k))}</td><td>{e(str(v))}</td></tr>" for k, v in rows]
    out.append("</table>")
    return "".join(out)
