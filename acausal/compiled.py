"""``acausal.compile``: the whole pipeline, and the :class:`CompiledModel` it returns."""

from __future__ import annotations

import html
import pickle
import time as _time
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from acausal.compiler.backend.state_sets import generate_with_state_sets
from acausal.compiler.backend.statistics import Statistics, compute
from acausal.compiler.frontend.flat import FlatSystem
from acausal.compiler.pipeline import compile_structure
from acausal.compiler.structure.causal import CausalSystem, CompileOptions
from acausal.errors import DetachedModelError, FileFormatError

_PICKLE_FORMAT = 1
"""Version of the pickled state of a :class:`CompiledModel` (checked on loading)."""


class CompiledModel:
    """A model after flattening, structural analysis and code generation.

    Attributes
    ----------
    flat : FlatSystem
        The flattened model.
    causal : CausalSystem
        Every structural decision (aliases, states, blocks, tearing).
    problem : DAEProblem
        The generated semi-explicit DAE (CasADi expressions), input of the solvers.
    statistics : Statistics
        Translation-log statistics; ``statistics.for_component(path)`` for a subtree.

    Notes
    -----
    A compiled model pickles (:meth:`save`, :meth:`load`, or a process pool's pickling), so
    it can be shipped to a worker process and simulated there without recompiling. What
    crosses is what simulating needs: the `problem` (its CasADi functions serialized, see
    :class:`~acausal.problem.DAEProblem`), the `statistics` figures and the text of
    :meth:`report` for the whole model. The structural analysis (`flat`, `causal`:
    symbolic CasADi expressions and graphs) does not; on the loaded copy the methods that
    need it (:meth:`latex`, :meth:`plot_incidence`, ``report(component)``,
    ``statistics.for_component``) raise :class:`~acausal.errors.DetachedModelError`
    saying to recompile.
    """

    def __init__(self, causal: CausalSystem) -> None:
        self._causal: CausalSystem | None = causal
        self._flat: FlatSystem | None = causal.flat
        t0 = _time.perf_counter()
        self.problem = generate_with_state_sets(causal)
        causal.timings["codegen"] = _time.perf_counter() - t0
        self.statistics: Statistics = compute(causal)
        self.name = causal.flat.name
        self._report: str | None = None
        self._latex_shown: tuple[str | None] | None = None

    # -- pickling --------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        return {"format": _PICKLE_FORMAT, "name": self.name, "problem": self.problem,
                "statistics": replace(self.statistics, _cs=None),
                "report": self.report() if self._causal is not None else self._report}

    def __setstate__(self, state: dict[str, Any]) -> None:
        if state.get("format") != _PICKLE_FORMAT:
            raise FileFormatError(f"a pickled CompiledModel of format {state.get('format')!r}"
                                  f"; this version reads format {_PICKLE_FORMAT}: recompile")
        self._causal = self._flat = None
        self.name = state["name"]
        self.problem = state["problem"]
        self.statistics = state["statistics"]
        self._report = state["report"]
        self._latex_shown = None

    def save(self, path: str | Path) -> Path:
        """Pickle the model to `path` (see the class notes for what is kept); read it back
        with :meth:`CompiledModel.load`, e.g. in another process, to simulate without
        recompiling."""
        path = Path(path)
        with path.open("wb") as f:
            pickle.dump(self, f, protocol=pickle.HIGHEST_PROTOCOL)
        return path

    @classmethod
    def load(cls, path: str | Path) -> CompiledModel:
        """The compiled model pickled by :meth:`save` in `path`.

        Unpickling runs code named in the file: load only files you trust.

        Raises
        ------
        FileFormatError
            The file holds something else than a compiled model.
        """
        path = Path(path)
        with path.open("rb") as f:
            try:
                obj = pickle.load(f)
            except (pickle.UnpicklingError, EOFError, AttributeError, ImportError) as exc:
                raise FileFormatError(f"{path}: not a pickled CompiledModel ({exc})") from None
        if not isinstance(obj, cls):
            raise FileFormatError(f"{path}: holds a {type(obj).__name__}, not a "
                                  f"{cls.__name__}")
        return obj

    @property
    def detached(self) -> bool:
        """True for a model loaded from a pickle (no `flat`, no `causal`)."""
        return self._causal is None

    def _structure(self, what: str) -> CausalSystem:
        if self._causal is None:
            raise DetachedModelError(
                f"{what} of {self.name} needs the structural analysis, which a compiled "
                "model loaded from a pickle (CompiledModel.load, a worker process) does not "
                "keep: it keeps the problem (simulate, initialize), the statistics and "
                "report() of the whole model; compile the model again with "
                "acausal.compile() for this")
        return self._causal

    @property
    def causal(self) -> CausalSystem:
        """Every structural decision (aliases, states, blocks, tearing)."""
        return self._structure("causal")

    @property
    def flat(self) -> FlatSystem:
        """The flattened model."""
        self._structure("flat")
        return self._flat

    # -- inspection ------------------------------------------------------------------

    @property
    def states(self) -> list[str]:
        """Names of the continuous-time states."""
        return list(self.problem.x_names)

    @property
    def parameters(self) -> dict[str, float]:
        """Default parameter values by name."""
        return dict(zip(self.problem.p_names, map(float, self.problem.p_values)))

    def report(self, component: str = "") -> str:
        """Human-readable account of the causalization: states, dummy derivatives, each
        block with its equations and variables and the component they came from, and which
        variable is solved from which equation."""
        from acausal.compiler.backend.report import report

        if self._causal is None and not component and self._report is not None:
            return self._report  # computed before pickling
        cs = self._structure(f"report({component!r})")
        self.statistics.check_component(component)
        return report(cs, component)

    def plot_incidence(self, ax: Any = None, component: str = ""):
        """Picture of the BLT-sorted incidence matrix (matplotlib imported only here)."""
        from acausal.compiler.backend.report import plot_incidence

        return plot_incidence(self._structure("plot_incidence()"), ax=ax, component=component)

    def latex(self, component: str = "", form: str = "both") -> str:
        """LaTeX of the model's equations as written (``lhs = rhs``, per component) and of
        its causal form in BLT order (assignments ``v := expr``, algebraic systems with their
        iteration variables and residuals), as one ``aligned`` environment.

        ``component`` restricts both to a subtree, as in :meth:`report`; ``form`` is
        ``"both"``, ``"equations"`` or ``"causal"``. The naming rule of the variables is in
        :mod:`acausal.compiler.backend.latex` (sympy is imported only here).
        """
        from acausal.compiler.backend.latex import model_latex

        cs = self._structure("latex()")
        self.statistics.check_component(component)
        return model_latex(cs, component, form)

    def _repr_latex_(self) -> str | None:
        """Jupyter's rich display: :meth:`latex` in ``$$``, or None (the plain ``repr``) for
        a model too large to typeset usefully (see ``latex.notebook_latex``), or None for a
        model loaded from a pickle. Computed once (Jupyter asks for every format)."""
        if self._causal is None:
            return None
        if self._latex_shown is None:
            from acausal.compiler.backend.latex import notebook_latex

            self._latex_shown = (notebook_latex(self._causal),)
        return self._latex_shown[0]

    def _repr_html_(self) -> str:
        """Jupyter's rich display: the sizes of the problem, the states with their start
        values and units, the translation statistics, and the LaTeX of the equations
        (:meth:`_repr_latex_`, folded, when there is one); names escaped."""
        P = self.problem
        e = html.escape
        sizes = (f"{P.n_x} states, {P.n_z} algebraic variables, {P.n_p} parameters, "
                 f"{len(P.outputs)} names" + (" (loaded from a pickle)" if self.detached
                                              else ""))
        units = getattr(P, "units", None) or {}
        rows = "".join(
            f"<tr><td>{e(n)}</td><td>{float(P.x_start[i]):.6g}</td>"
            f"<td>{e(units.get(n, ''))}</td></tr>" for i, n in enumerate(P.x_names[:20]))
        more = (f"<p>... {P.n_x - 20} more states</p>" if P.n_x > 20 else "")
        out = [f"<div><strong>CompiledModel {e(self.name)}</strong>: {e(sizes)}",
               f"<table><tr><th>state</th><th>start</th><th>unit</th></tr>{rows}</table>"
               if P.n_x else "", more, self.statistics._repr_html_()]
        tex = self._repr_latex_()
        if tex:
            out.append(f"<details><summary>equations</summary>{e(tex)}</details>")
        out.append("</div>")
        return "\n".join(x for x in out if x)

    def __repr__(self) -> str:
        st = self.statistics
        return (f"<CompiledModel {self.name}: {st.states} states, {st.time_varying} "
                f"time-varying variables, {len(st.nonlinear_systems)} nonlinear systems>")

    # -- simulation ------------------------------------------------------------------

    def simulate(self, stop_time: float, **kwargs: Any):
        """Simulate; see :func:`acausal.solvers.simulate` for the options."""
        from acausal.solvers import simulate

        return simulate(self.problem, stop_time, **kwargs)

    def initialize(self, **kwargs: Any):
        """Consistent initial values; see :func:`acausal.solvers.initialize`."""
        from acausal.solvers import initialize

        return initialize(self.problem, **kwargs)

    def export_fmu(self, path: str | Path, kind: str = "me", fmi_version: str = "2.0",
                   **kwargs: Any) -> Path:
        """Write the model as an FMU: FMI 2.0 (``kind`` "me", "cs" or "both") or FMI 3.0
        Model Exchange (``fmi_version="3.0"``); see :func:`acausal.fmi.export_fmu` and
        ``docs/fmi.md``."""
        from acausal.fmi import export_fmu

        return export_fmu(self, path, kind=kind, fmi_version=fmi_version, **kwargs)


def compile(model: Any, overrides: Mapping[str, Any] | None = None, *,  # noqa: A001
            options: CompileOptions | None = None, **kw_overrides: Any) -> CompiledModel:
    """Flatten, analyse and generate code for ``model``.

    Parameters
    ----------
    model : Model subclass or configured instance
        ``Circuit`` or ``Circuit(R=10)``.
    overrides : mapping, optional
        Dotted-path modifications (``{"valve1.D": 0.1}``); keyword arguments are merged in.
        A parameter value may be a string with a unit (``{"valve1.p_set": "2 bar"}``),
        converted to the declared unit.
    options : CompileOptions, optional
        Solvability rule, tearing and alias switches, the unit check (``units=``).

    Returns
    -------
    CompiledModel

    Raises
    ------
    acausal.errors.AcausalError
        Subclasses name the component, equation or variable at fault: ``UnknownNameError``,
        ``ParameterError``, ``PartialModelError``, ``BalanceError``,
        ``StructurallySingularError``, ``IndexReductionError``, ``UnitError`` (a unit that
        cannot be parsed or an equation whose dimensions disagree; see
        :mod:`acausal.compiler.frontend.unit_check` and ``CompileOptions(units=...)``).
    """
    ov = dict(overrides or {})
    ov.update(kw_overrides)
    return CompiledModel(compile_structure(model, ov, options))
