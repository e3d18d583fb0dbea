"""Continuation of equilibria and periodic orbits in one parameter (pseudo-arclength).

:func:`continuation` follows a branch of solutions of ``G(u) = 0``, ``u = [w, lambda]``, as
the parameter ``lambda`` varies, by pseudo-arclength continuation (Keller):

* tangent predictor ``u_pred = u_i + h t_i``, the tangent from ``[G_u; t_{i-1}^T] t = e``
  (oriented along the previous one, so folds are passed: the parameter turns back while
  the arclength goes on);
* Newton corrector on the bordered system ``[G(u); t_i . (u - u_pred)] = 0``;
* step-size control: the step grows after a corrector of at most 3 iterations, shrinks after
  one of more, is halved when the corrector fails or the tangent turns by more than
  ``continuation_engine.MAX_TURN`` (no jumping to another branch).

Equilibria: ``w = [x / x_nominal, z]`` and ``G = [ode / x_nominal; alg]`` (the DAE form, so
torn blocks are ordinary unknowns), Jacobians by CasADi's AD; stability and Hopf points
from the eigenvalues of the ODE Jacobian ``A = f_x - f_z alg_z^-1 alg_x``. Orbits: single or
multiple shooting; both systems and the engine are in
:mod:`acausal.analysis.continuation_engine`.

Special points, detected between consecutive points and located by the secant method
(Illinois) on the arclength from the earlier point, each trial point corrected onto the
branch:

* ``"fold"`` / ``"fold_of_cycles"``: the parameter component of the tangent changes sign;
* ``"hopf"``: the number of complex eigenvalues with positive real part changes; located
  where the real part of the complex pair nearest the imaginary axis vanishes; its
  frequency ``omega`` and eigenvector start the orbit branch (:meth:`ContinuationResult.switch`);
* ``"period_doubling"``, ``"neimark_sacker"``: multipliers crossing -1 or the unit circle.

Why not a package: see ``docs/continuation.md``.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.analysis.continuation_engine import (
    IM_TOL,
    EquilibriumSystem,
    OrbitSystem,
    Point,
    correct,
    follow,
    tangent,
)
from acausal.analysis.orbits import PeriodicOrbit, periodic_orbit
from acausal.analysis.sensitivities import (
    SENSITIVITY_SOLVERS,
    as_problem,
    check_parameters,
    final_states,
)
from acausal.errors import ContinuationError, OptionError, ParameterError, UnknownNameError
from acausal.solvers.initialization import initialize
from acausal.solvers.problem_functions import get_functions
from acausal.solvers.result import ResultBase

if TYPE_CHECKING:
    import pandas as pd

    from acausal.problem import DAEProblem

__all__ = ["continuation", "ContinuationResult", "SpecialPoint", "BranchPoint",
           "CONTINUATION_KINDS"]

#: What can be continued.
CONTINUATION_KINDS = ("equilibrium", "orbit")

# ---------------------------------------------------------------------- results
@dataclass(repr=False)
class SpecialPoint:
    """A fold, Hopf point, fold of cycles, period doubling or Neimark-Sacker point.

    Attributes
    ----------
    kind : str
        ``"fold"``, ``"hopf"``, ``"fold_of_cycles"``, ``"period_doubling"`` or
        ``"neimark_sacker"``.
    parameter : str
        The continued parameter's name.
    value : float
        Its value at the point.
    states : dict of str to float
        The equilibrium (or the orbit's start state on its section).
    located : bool
        Whether the secant iteration converged (otherwise: the first point after the
        crossing).
    frequency : float or None
        Hopf: the imaginary part ``omega`` of the critical eigenvalue pair.
    period : float or None
        Hopf: ``2 pi / omega``; orbits: the cycle's period.
    eigenvalues, multipliers : numpy.ndarray or None
        At the point.
    eigenvector : numpy.ndarray or None
        Hopf: the complex eigenvector of ``i omega`` (model units), the direction of the
        small cycles.
    minimum, maximum : dict of str to float, optional
        Orbits: each state's extremes over the period.
    p : numpy.ndarray
        The full parameter vector there.
    """

    kind: str
    parameter: str
    value: float
    states: dict[str, float]
    located: bool
    p: np.ndarray
    frequency: float | None = None
    period: float | None = None
    eigenvalues: np.ndarray | None = None
    multipliers: np.ndarray | None = None
    eigenvector: np.ndarray | None = None
    z: np.ndarray | None = None
    minimum: dict[str, float] | None = None
    maximum: dict[str, float] | None = None

    def __repr__(self) -> str:
        extra = ""
        if self.frequency is not None:
            extra = f", omega {self.frequency:.8g}"
        elif self.period is not None:
            extra = f", period {self.period:.8g}"
        return f"<SpecialPoint {self.kind} at {self.parameter} = {self.value:.8g}{extra}>"


@dataclass
class BranchPoint:
    """One point of a branch (see :attr:`ContinuationResult.points`)."""

    parameter: float
    states: dict[str, float]
    stable: bool
    eigenvalues: np.ndarray | None = None
    multipliers: np.ndarray | None = None
    period: float | None = None
    amplitude: dict[str, float] | None = None


@dataclass(repr=False)
class ContinuationResult(ResultBase):
    """A branch of equilibria or periodic orbits found by :func:`continuation`.

    ``r[name]`` reads along the branch: the parameter's name gives its values; a model
    variable its value at the equilibria (for orbits: the start state on the section);
    orbits also ``"period"``, ``"max(x)"``, ``"min(x)"`` and ``"amplitude(x)"`` (half the
    range over the period) of each state.

    Attributes
    ----------
    kind : str
        ``"equilibrium"`` or ``"orbit"``.
    parameter : str
    values : numpy.ndarray
        The parameter along the branch, in arclength order.
    x : numpy.ndarray
        ``(N, n_x)`` states.
    stable : numpy.ndarray
        ``(N,)`` booleans.
    eigenvalues : list of numpy.ndarray
        Equilibria: the ODE Jacobian's eigenvalues at each point.
    multipliers : list of numpy.ndarray
        Orbits: the Floquet multipliers at each point (by decreasing modulus).
    period, minimum, maximum : numpy.ndarray or None
        Orbits: ``(N,)`` periods, ``(N, n_x)`` extremes of the states.
    special_points : list of SpecialPoint
    message : str
        Why each direction ended.
    stats : dict
        ``steps``, ``wall_time``, ``integrator_calls`` (orbits), ...
    """

    kind: str
    parameter: str
    problem: DAEProblem
    values: np.ndarray
    x: np.ndarray
    z: np.ndarray
    p: np.ndarray
    stable: np.ndarray
    eigenvalues: list[np.ndarray]
    multipliers: list[np.ndarray]
    period: np.ndarray | None
    minimum: np.ndarray | None
    maximum: np.ndarray | None
    special_points: list[SpecialPoint]
    message: str
    range: tuple[float, float]
    stats: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    model: Any = None

    # ResultBase reads .time; a branch's abscissa is the parameter
    @property
    def time(self) -> np.ndarray:  # type: ignore[override]
        """The parameter values (the abscissa of the branch)."""
        return self.values

    @property
    def model_name(self) -> str:
        return self.problem.name

    @property
    def states(self) -> list[str]:
        return list(self.problem.x_names)

    @property
    def names(self) -> list[str]:
        """Every readable name."""
        P = self.problem
        if self.kind == "equilibrium":
            return [self.parameter] + list(P.outputs)
        return ([self.parameter, "period"] + list(P.x_names)
                + [f"{w}({n})" for w in ("max", "min", "amplitude") for n in P.x_names])

    @property
    def hopf_points(self) -> list[SpecialPoint]:
        return [s for s in self.special_points if s.kind == "hopf"]

    @property
    def folds(self) -> list[SpecialPoint]:
        return [s for s in self.special_points if s.kind in ("fold", "fold_of_cycles")]

    def special(self, kind: str) -> list[SpecialPoint]:
        """The special points of one kind."""
        return [s for s in self.special_points if s.kind == kind]

    def __len__(self) -> int:
        return len(self.values)

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def _evaluate(self, name: str) -> np.ndarray:
        P = self.problem
        if name == self.parameter:
            return self.values
        if self.kind == "orbit":
            if name == "period":
                return self.period
            for what in ("max", "min", "amplitude"):
                if name.startswith(what + "(") and name.endswith(")"):
                    inner = name[len(what) + 1:-1]
                    if inner in P.x_names:
                        i = P.x_names.index(inner)
                        lo, hi = self.minimum[:, i], self.maximum[:, i]
                        return {"max": hi, "min": lo, "amplitude": (hi - lo) / 2}[what]
            if name in P.x_names:
                return self.x[:, P.x_names.index(name)]
        elif name in P.outputs:
            fns = get_functions(P)
            f = fns.output_function(name)
            return np.array([float(f(0.0, xi, zi, self._p_at(v)))
                             for xi, zi, v in zip(self.x, self.z, self.values)])
        raise UnknownNameError(f"the continuation of {P.name} has no {name!r}", path=P.name,
                               name=name, candidates=self.names, ignore_case=True)

    def _p_at(self, value: float) -> np.ndarray:
        p = self.p.copy()
        p[self.problem.p_names.index(self.parameter)] = value
        return p

    @property
    def points(self) -> list[BranchPoint]:
        """The branch point by point."""
        out = []
        names = self.problem.x_names
        for i, v in enumerate(self.values):
            bp = BranchPoint(float(v), dict(zip(names, map(float, self.x[i]))),
                             bool(self.stable[i]))
            if self.kind == "equilibrium":
                bp.eigenvalues = self.eigenvalues[i]
            else:
                bp.multipliers, bp.period = self.multipliers[i], float(self.period[i])
                bp.amplitude = dict(zip(names, map(float, (self.maximum[i] - self.minimum[i])
                                                   / 2)))
            out.append(bp)
        return out

    def to_pandas(self, names: Any = None) -> pd.DataFrame:
        """The branch as a DataFrame: the parameter, the states (orbits: also the period and
        each state's amplitude) and ``stable``, one row per point."""
        import pandas as pd

        if names is None:
            names = list(self.problem.x_names)
            if self.kind == "orbit":
                names = ["period"] + names + [f"amplitude({n})" for n in self.problem.x_names]
        elif isinstance(names, str):
            names = [names]
        data = {self.parameter: self.values}
        data.update({n: self[n] for n in names if n != self.parameter})
        data["stable"] = self.stable
        return pd.DataFrame(data)

    def special_points_frame(self) -> pd.DataFrame:
        """The special points as a DataFrame (kind, parameter value, frequency, period,
        states)."""
        import pandas as pd

        rows = [{"kind": s.kind, self.parameter: s.value, "frequency": s.frequency,
                 "period": s.period, "located": s.located, **s.states,
                 **{f"amplitude({n})": (s.maximum[n] - s.minimum[n]) / 2
                    for n in (s.maximum or {})}}
                for s in self.special_points]
        return pd.DataFrame(rows)

    def plot(self, variable: str | None = None, ax: Any = None, **kw: Any) -> Any:  # type: ignore[override]
        """The bifurcation diagram of `variable` against the parameter: stable parts solid,
        unstable dashed, special points marked and labelled. Equilibria: the variable's
        value; orbits: its maximum and minimum over the period. Returns the axes."""
        from acausal.errors import optional_import

        plt = optional_import("matplotlib.pyplot", "plot", "ContinuationResult.plot()")
        if variable is None:
            variable = self.problem.x_names[0]
        if ax is None:
            _fig, ax = plt.subplots()
        curves = ([self[f"max({variable})"], self[f"min({variable})"]]
                  if self.kind == "orbit" else [self[variable]])
        color = kw.pop("color", None)
        for j, y in enumerate(curves):
            start = 0
            for i in range(1, len(self.values) + 1):
                if i == len(self.values) or self.stable[i] != self.stable[start]:
                    seg = slice(start, min(i + 1, len(self.values)))
                    line = ax.plot(self.values[seg], y[seg], color=color,
                                   linestyle="-" if self.stable[start] else "--",
                                   label=(f"{self.kind} {variable}" if j == 0 and start == 0
                                          else None), **kw)[0]
                    color = line.get_color()
                    start = i
        P = self.problem
        for s in self.special_points:
            if s.maximum is not None and variable in s.maximum:
                yv = [s.maximum[variable], s.minimum[variable]]
            elif variable in s.states:
                yv = [s.states[variable]]
            elif self.kind == "equilibrium" and variable in P.outputs:
                yv = [float(get_functions(P).output_function(variable)(
                    0.0, [s.states[n] for n in P.x_names],
                    s.z if s.z is not None else [], s.p))]
            else:
                continue
            ax.plot([s.value] * len(yv), yv, "o", color="k", markersize=4)
            ax.annotate(s.kind.replace("_", " "), (s.value, yv[0]), fontsize=7,
                        textcoords="offset points", xytext=(4, 4))
        ax.set_xlabel(self.parameter)
        ax.set_ylabel(variable)
        return ax

    def switch(self, point: SpecialPoint | int | None = None,
               range: tuple[float, float] | None = None, **kw: Any) -> ContinuationResult:
        """Start the orbit branch at a Hopf point of this equilibrium branch (default: the
        first one; an int picks among :attr:`hopf_points`) with period ``2 pi / omega``
        and a small amplitude; `range` defaults to this branch's, the other options to
        this call's (`kw` overrides them)."""
        hopf = self.hopf_points
        if point is None or isinstance(point, int):
            if not hopf:
                raise OptionError(f"the continuation of {self.model_name} has no Hopf point "
                                  "to start an orbit branch from")
            point = hopf[point or 0]
        if point.kind != "hopf":
            raise OptionError(f"switch needs a Hopf point, got a {point.kind} point")
        opts = {k: v for k, v in self.options.items()
                if k not in ("start", "kind", "period_guess", "direction", "params")}
        opts.update(kw)
        return continuation(self.model if self.model is not None else self.problem,
                            self.parameter, range or self.range, start=point, kind="orbit",
                            **opts)

    def __repr__(self) -> str:
        sp = ", ".join(f"{s.kind} at {s.value:.6g}" for s in self.special_points) or "none"
        lo, hi = (float(np.min(self.values)), float(np.max(self.values))) if len(self) else (
            math.nan, math.nan)
        return (f"<ContinuationResult of {self.model_name}: {self.kind} branch in "
                f"{self.parameter} over [{lo:.6g}, {hi:.6g}], {len(self)} points, "
                f"special points: {sp}>")




# ---------------------------------------------------------------------- the entry point
def _check_model(P: DAEProblem, p: np.ndarray) -> None:
    if P.events is not None or P.state_sets is not None:
        raise OptionError(
            f"continuation of {P.name}: hybrid models (events, when clauses, dynamic state "
            "selection) are not supported: equilibria and orbits of a hybrid model change "
            "at the events, which neither the Jacobian nor the monodromy matrix sees")
    if P.n_x == 0:
        raise OptionError(f"continuation of {P.name}: the model has no states")
    parts = [e for e in (P.ode, P.alg) if e.numel()]
    if any(ca.depends_on(e, P.t) for e in parts):
        if P.n_p:
            parts = [ca.substitute(e, P.p, ca.DM(p)) for e in parts]
        if any(ca.depends_on(e, P.t) for e in parts):
            raise OptionError(f"continuation of {P.name}: the equations depend on time (a "
                              "source or a time-dependent input): equilibria and free "
                              "periodic orbits need an autonomous model")


def _equilibrium_guess(P: DAEProblem, start: Any, p: np.ndarray, parameter: str
                       ) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(start, ResultBase):
        x = final_states(P, start, "continuation")
        z = np.array([start[n][-1] if n in start else P.z_start[i]
                      for i, n in enumerate(P.z_names)], float)
        return x, z
    if start is not None and not isinstance(start, Mapping):
        raise OptionError(f"continuation of {P.name}: start must be a dict of values, a "
                          f"Result, a PeriodicOrbit or a SpecialPoint, got "
                          f"{type(start).__name__}")
    x, z = initialize(P, p, 0.0, warn_assumed=False)
    x, z = np.array(x, float), np.array(z, float)
    for name, value in (start or {}).items():
        if name == parameter:
            continue
        if name in P.x_names:
            x[P.x_names.index(name)] = float(value)
        elif name in P.z_names:
            z[P.z_names.index(name)] = float(value)
        else:
            raise UnknownNameError(f"{P.name} has no state {name!r} (start)", path=P.name,
                                   name=str(name), candidates=P.x_names + P.z_names,
                                   ignore_case=True)
    return x, z


def _special(system: Any, kind: str, pt: Point, ok: bool, parameter: str) -> SpecialPoint:
    P = system.P
    if system.kind == "equilibrium":
        x, z, lam = system.unpack(pt.u)
        sp = SpecialPoint(kind, parameter, lam, dict(zip(P.x_names, map(float, x))), ok,
                          system.params(lam), eigenvalues=pt.info["eigenvalues"], z=z)
        if kind == "hopf":
            w, V = np.linalg.eig(system.ode_jacobian(pt.data))
            cplx = np.flatnonzero(w.imag > IM_TOL * (1 + np.abs(w)))
            if cplx.size:
                j = cplx[int(np.argmin(np.abs(w[cplx].real)))]
                sp.frequency = float(w[j].imag)
                sp.period = 2 * math.pi / sp.frequency
                sp.eigenvector = V[:, j]
        return sp
    x, T, lam = system.unpack(pt.u)
    sp = SpecialPoint(kind, parameter, lam, dict(zip(P.x_names, map(float, x))), ok,
                      system.params(lam), period=T, multipliers=pt.info["multipliers"])
    try:
        lo, hi = system.extremes(pt.u)
        sp.minimum = dict(zip(P.x_names, map(float, lo)))
        sp.maximum = dict(zip(P.x_names, map(float, hi)))
    except RuntimeError:
        pass
    return sp


def _distinct(special: list[tuple[str, Point, bool]]) -> list[tuple[str, Point, bool]]:
    """Without repeats: a start exactly on a special point is found by both directions."""
    out: list[tuple[str, Point, bool]] = []
    for kind, pt, ok in special:
        if not any(k == kind and np.max(np.abs(q.u - pt.u)) < 1e-7 for k, q, _ in out):
            out.append((kind, pt, ok))
    return out


def continuation(model: Any, parameter: str, range: Sequence[float], *, start: Any = None,
                 kind: str | None = None, params: Mapping[str, float] | None = None,
                 period_guess: float | None = None, direction: int | str = "both",
                 step: float = 0.02, min_step: float = 1e-6, max_step: float = 0.1,
                 max_steps: int = 300, tol: float | None = None, solver: str = "idas",
                 rtol: float = 1e-8, atol: float = 1e-10, n_points: int = 100,
                 n_segments: int = 1, solver_options: Mapping[str, Any] | None = None,
                 progress: bool = False) -> ContinuationResult:
    """Follow equilibria or periodic orbits as `parameter` varies over `range`
    (pseudo-arclength continuation), detecting folds, Hopf points, folds of cycles, period
    doubling and Neimark-Sacker points.

    Parameters
    ----------
    model : CompiledModel or DAEProblem
        An autonomous, continuous model.
    parameter : str
        The continued parameter.
    range : (float, float)
        The branch is followed while the parameter stays in this interval; it must contain
        the start value.
    start : dict, Result, PeriodicOrbit or SpecialPoint, optional
        Equilibria: a guess of the equilibrium at the start value (a dict of state and
        algebraic values, which may also set the parameter's start value; or a Result,
        whose last point is taken; default: the initial point), corrected by Newton.
        Orbits: a :class:`~acausal.analysis.PeriodicOrbit`; a Hopf
        :class:`SpecialPoint` of an equilibrium branch (the orbit branch starts there with
        period ``2 pi / omega`` and a small amplitude); or a point near the cycle (dict or
        Result) from which :func:`~acausal.analysis.periodic_orbit` with `period_guess`
        finds the first orbit.
    kind : {"equilibrium", "orbit"}, optional
        Default: "orbit" when `start` is an orbit or a Hopf point, else "equilibrium".
    params : dict, optional
        The other parameters (and the continued one's start value).
    period_guess : float, optional
        Orbits from a point: the period guess of :func:`periodic_orbit`.
    direction : {"both", 1, -1}
        Follow the branch towards increasing (1) or decreasing (-1) parameter from the
        start, or both ways (the branch is returned in arclength order). Ignored at a Hopf
        start (the branch goes where the cycles grow).
    step, min_step, max_step : float
        Arclength steps in the scaled unknowns (states in nominal units, the parameter in
        units of the range's width, the period in units of the first one).
    max_steps : int
        Steps per direction.
    tol : float, optional
        Accepted residual of the corrector: default 1e-10 (equilibria), ``10 * rtol``
        (orbits).
    solver, rtol, atol, solver_options
        Orbits: the integrator (IDAS or CVODES) and its tolerances.
    n_points : int
        Orbits: points per period from which each state's minimum and maximum are read.
    n_segments : int
        Orbits: 1 is single shooting; more is multiple shooting (the period split into as
        many integrations, each from its own start state, joined by continuity
        conditions), for unstable or stiff cycles whose single integration over the
        period amplifies errors by the largest multiplier.
    progress : bool
        Print each step.

    Returns
    -------
    ContinuationResult

    Raises
    ------
    ParameterError
        An unknown parameter (with close names), a start value outside `range`.
    UnknownNameError
        A start name that is no variable of the model.
    ContinuationError
        The start is no equilibrium (orbit) and Newton fails there.
    OrbitError
        :func:`periodic_orbit` finds no first orbit.
    OptionError
        A hybrid or time-dependent model, a bad option.
    """
    t_call = _time.perf_counter()
    P = as_problem(model)
    options = {"params": params, "direction": direction, "step": step, "min_step": min_step,
               "max_step": max_step, "max_steps": max_steps, "tol": tol, "solver": solver,
               "rtol": rtol, "atol": atol, "n_points": n_points, "n_segments": n_segments,
               "solver_options": solver_options, "progress": progress}
    if kind is None:
        is_orbit = isinstance(start, PeriodicOrbit) or (
            isinstance(start, SpecialPoint) and start.kind == "hopf")
        kind = "orbit" if is_orbit else "equilibrium"
    kind = str(kind).lower()
    if kind not in CONTINUATION_KINDS:
        raise OptionError(f"continuation: unknown kind {kind!r} (one of "
                          f"{', '.join(CONTINUATION_KINDS)})")
    solver = str(solver).lower()
    if solver not in SENSITIVITY_SOLVERS:
        raise OptionError(f"continuation: unknown solver {solver!r} (one of "
                          f"{', '.join(SENSITIVITY_SOLVERS)})")
    if direction not in ("both", 1, -1):
        raise OptionError(f"continuation: direction must be 'both', 1 or -1, got "
                          f"{direction!r}")
    if isinstance(n_segments, bool) or int(n_segments) != n_segments or n_segments < 1:
        raise OptionError(f"continuation: n_segments must be a positive integer, got "
                          f"{n_segments!r}")
    if not (0 < min_step <= step <= max_step):
        raise OptionError("continuation: the steps need 0 < min_step <= step <= max_step")
    k = check_parameters(P, [parameter])[0]
    try:
        lo, hi = (float(v) for v in range)
    except (TypeError, ValueError):
        raise OptionError(f"continuation: range must be two numbers (from, to), got "
                          f"{range!r}") from None
    if not (lo < hi and math.isfinite(lo) and math.isfinite(hi)):
        raise OptionError(f"continuation: range must be (low, high) with low < high, got "
                          f"{range!r}")
    # the parameters: of the start (a point or an orbit), else the model's and params
    if params is None and isinstance(start, SpecialPoint):
        p = start.p.copy()
        if start.parameter != parameter:
            raise OptionError(f"continuation in {parameter!r} from a {start.kind} point of "
                              f"a branch in {start.parameter!r}")
    elif params is None and isinstance(start, PeriodicOrbit):
        p = start.orbit.p.copy()
    elif params is None and isinstance(start, ResultBase) and hasattr(start, "p"):
        p = np.array(start.p, float)
    else:
        p = P.parameter_vector(params)
    if isinstance(start, Mapping) and parameter in start:
        p[k] = float(start[parameter])
    if isinstance(start, SpecialPoint):
        p[k] = start.value
    lam0 = float(p[k])
    if not lo <= lam0 <= hi:
        raise ParameterError(f"continuation of {P.name}: the start value {parameter} = "
                             f"{lam0:g} is outside the range [{lo:g}, {hi:g}]",
                             path=parameter, value=lam0)
    P.check_structure(p, "continuation")
    _check_model(P, p)
    scale = hi - lo
    bounds = (lo / scale, hi / scale)
    fns = get_functions(P)
    e = None

    if kind == "equilibrium":
        system: Any = EquilibriumSystem(P, k, p, scale)
        tol = 1e-10 if tol is None else float(tol)
        if isinstance(start, (SpecialPoint, PeriodicOrbit)) and not (
                isinstance(start, SpecialPoint) and start.kind in ("fold", "hopf")):
            raise OptionError("continuation of equilibria: start must be a dict, a Result or "
                              "a fold or Hopf point")
        if isinstance(start, SpecialPoint):
            x0, z0 = np.array([start.states[n] for n in P.x_names]), start.z
        else:
            x0, z0 = _equilibrium_guess(P, start, p, parameter)
        u_guess = system.pack(x0, z0, lam0)
        e = np.zeros(system.n)
        e[-1] = 1.0
        first = correct(system, u_guess, e, tol, max_iter=50)
        if first is None:
            ev = system.evaluate(u_guess)
            res = float(np.max(np.abs(ev[0]))) if ev is not None else math.nan
            raise ContinuationError(
                f"continuation of {P.name}: the start is not an equilibrium at {parameter} = "
                f"{lam0:g} (residual {res:.3g} in nominal units) and Newton from it does not "
                "converge; give start= a point near an equilibrium (a dict of state values, "
                "or the end of a simulation that settles)", parameter=lam0)
        T_ref = None
    else:
        tol = 10.0 * rtol if tol is None else float(tol)
        if isinstance(start, SpecialPoint):
            if start.kind != "hopf" or start.frequency is None:
                raise OptionError(f"continuation of orbits from a {start.kind} point: only "
                                  "a Hopf point of an equilibrium branch starts an orbit "
                                  "branch")
            T_ref = float(start.period)
        elif isinstance(start, PeriodicOrbit):
            T_ref = float(start.period)
        else:
            if period_guess is None:
                raise OptionError("continuation of orbits from a point needs period_guess= "
                                  "(or start= a PeriodicOrbit or a Hopf point)")
            po_params = dict(P.parameter_dict(p))
            start = periodic_orbit(model, float(period_guess), start, params=po_params,
                                   solver=solver, rtol=rtol, atol=atol, tol=tol,
                                   solver_options=solver_options)
            T_ref = float(start.period)
        system = OrbitSystem(fns, k, p, scale, T_ref, solver, rtol, atol,
                          dict(solver_options or {}), n_points, int(n_segments))
        first = None
        if isinstance(start, PeriodicOrbit):
            x0 = np.array([start.x0[n] for n in P.x_names])
            try:
                u0 = system.pack_orbit(x0, start.period, lam0)
            except RuntimeError as err:
                raise ContinuationError(
                    f"continuation of {P.name}: the integration along the start orbit "
                    f"failed: {str(err).splitlines()[-1]}", parameter=lam0,
                    solver=solver) from None
            e = np.zeros(system.n)
            e[-1] = 1.0
            first = correct(system, u0, e, tol, max_iter=20)
            if first is None:
                raise ContinuationError(
                    f"continuation of {P.name}: Newton fails on the start orbit at "
                    f"{parameter} = {lam0:g} (period {start.period:.6g})", parameter=lam0,
                    solver=solver)

    def describe(u: np.ndarray) -> str:
        if kind == "equilibrium":
            return f"{parameter} = {float(u[-1]) * scale:.8g}"
        return (f"{parameter} = {float(u[-1]) * scale:.8g}, period "
                f"{float(u[-2]) * T_ref:.8g}")

    common = {"bounds": bounds, "step": step, "min_step": min_step, "max_step": max_step,
              "max_steps": max_steps, "tol": tol, "progress": progress, "label": P.name,
              "describe": describe}
    runs = []
    if first is None:  # an orbit branch from a Hopf point
        u0 = system.pack(np.array([start.states[n] for n in P.x_names]), T_ref, lam0)
        t0 = system.hopf_tangent(start.eigenvector, start.frequency, T_ref)
        runs.append((1, follow(system, None, u0, t0, False, **common)))
    else:
        u0, J0, d0, _ = first
        pt0 = Point(u0, tangent(J0, e), d0, system.analyse(u0, d0))
        if hasattr(system, "finish"):
            system.finish(pt0)
        dirs = (-1, 1) if direction == "both" else (int(direction),)
        for d in dirs:
            t0 = pt0.t * d
            runs.append((d, follow(system, Point(u0, t0, d0, pt0.info), u0, t0, not runs,
                                   **common)))
    # arclength order: the backward run reversed, then the forward one
    points: list[Point] = []
    special: list[tuple[str, Point, bool]] = []
    for d, run in runs:
        if d == -1 and len(runs) == 2:
            points = run.points[::-1]
            special = run.special[::-1]
        else:
            points += run.points
            special += run.special
    message = "; ".join(f"{'increasing' if d == 1 else 'decreasing'}: {run.message}"
                        if first is not None else run.message for d, run in runs)
    specials = [_special(system, kd, pt, ok, parameter) for kd, pt, ok in _distinct(special)]
    N = len(points)
    if N == 0:
        raise ContinuationError(
            f"continuation of {P.name}: no cycle found near the Hopf point at {parameter} = "
            f"{lam0:g} ({message}); try a smaller step (the first cycle's amplitude in "
            "nominal units) or more segments", parameter=lam0, solver=solver)
    nx = P.n_x
    X = np.empty((N, nx))
    Z = np.zeros((N, P.n_z))
    lam = np.empty(N)
    period = mins = maxs = None
    if kind == "orbit":
        period, mins, maxs = np.empty(N), np.empty((N, nx)), np.empty((N, nx))
    for i, pt in enumerate(points):
        if kind == "equilibrium":
            X[i], Z[i], lam[i] = system.unpack(pt.u)
        else:
            X[i], period[i], lam[i] = system.unpack(pt.u)
            mins[i], maxs[i] = pt.info["minimum"], pt.info["maximum"]
    stats = {"steps": sum(r.steps for _, r in runs), "wall_time": _time.perf_counter() - t_call,
             "tol": tol}
    if kind == "orbit":
        stats.update({"solver": solver, "rtol": rtol, "atol": atol,
                      "integrator_calls": system.calls})
    return ContinuationResult(
        kind=kind, parameter=parameter, problem=P, values=lam, x=X, z=Z, p=p,
        stable=np.array([pt.info["stable"] for pt in points], bool),
        eigenvalues=[pt.info["eigenvalues"] for pt in points] if kind == "equilibrium" else [],
        multipliers=[pt.info["multipliers"] for pt in points] if kind == "orbit" else [],
        period=period, minimum=mins, maximum=maxs, special_points=specials, message=message,
        range=(lo, hi), stats=stats, options=options,
        model=model if not isinstance(model, type) else None)
