"""The CasADi functions of a :class:`~acausal.solvers.DAEProblem`, built once and cached.

Three forms of the same model are needed:

* the **DAE form** for IDAS: ``(t, x, z, p) -> (ode, alg)``;
* the **ODE form** for CVODES and scipy: the algebraic variables are eliminated inside the
  right-hand side with a CasADi rootfinder (Newton or KINSOL), ``z = Z(x, t, p)`` with
  ``alg(t, x, Z, p) = 0``. CasADi differentiates through the rootfinder with the implicit
  function theorem, so the Jacobians handed to the integrators stay exact. Where a torn
  block has no solution (the Newton result fails the step test of :data:`Z_STEP_TOL`) the
  right-hand side is NaN, a recoverable failure for the integrators;
* the **outputs**: every named model variable as a function of ``(t, x, z, p)``, evaluated
  lazily and vectorized with ``Function.map`` when a result is read.

The integrator oracles run in a normalized time ``tau`` with ``t = t_offset + h * tau``,
where the chunk's start time ``t_offset`` and the output interval ``h`` are extra
parameters (``dx/dtau = h * ode``). The output grid of an integrator is then ``tau = 1, 2,
..., k``, so one integrator object per chunk length ``k`` serves every chunk, start time,
stop time and output interval: changing any of them does not build anything. The ODE-form
oracle takes the guess of the algebraic variables as a further parameter, refreshed at
every chunk. The oracles also work on scaled states ``x = scale * x_scaled``, the scale
being one more parameter: CasADi's SUNDIALS integrators take one scalar absolute
tolerance, which on the scaled states is the per-state tolerance ``atol * scale_i`` (see
:func:`~acausal.solvers.simulate`, where the scale is the states' nominal values).

With ``codegen=True`` the SX functions are generated as C, compiled and loaded as
external functions (see :mod:`acausal.solvers.c_build`); rootfinders, which CasADi cannot
generate, are then built on top of the compiled residual functions.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from acausal.solvers.c_build import compile_function
from acausal.solvers.counters import BUILD_COUNTS
from acausal.solvers.mapped import PointMap

if TYPE_CHECKING:
    from acausal.problem import DAEProblem

__all__ = ["ProblemFunctions", "get_functions", "ROOTFINDER_DEFAULTS", "Z_LINEAR_SOLVER"]

#: Linear solver of the torn blocks (Newton steps, the step test, the implicit-function
#: derivatives): LAPACK's dense QR. A singular block Jacobian (a fold) gives inf, not an
#: error, like CasADi's own sparse ``"qr"``; but that one does not scale its Householder
#: vectors and returns NaN for a well-conditioned matrix with entries near 1e-150 (their
#: squares underflow), which a torn block whose solution component is exactly zero produces
#: as Newton drives it to zero (1e-43, 1e-86, ...): the SRPV case's pin angle made the
#: right-hand side and its Jacobian NaN and stopped Radau.
Z_LINEAR_SOLVER = "lapackqr"

#: Default options of the rootfinder that eliminates z in the ODE form. The rootfinder runs
#: without ``error_on_fail``; its result is accepted only if one more Newton step would
#: change z by less than :data:`Z_STEP_TOL` (relative), else it is replaced by NaN. An
#: integrator treats NaN as a recoverable failure and retries with a smaller step, whereas
#: an exception would end the integration (a trial step that leaves the region where a
#: torn block has a solution is normal), and without the check CasADi's Newton would hand
#: back its last iterate as if it were a solution.
#: Newton runs without line search: it starts from a nearby z (the previous solution), where
#: full steps converge quadratically, and a backtracking search makes every evaluation where
#: a torn block has no solution about 30 times slower (dozens of residuals per iteration),
#: which an integrator probing such a region pays thousands of times.
#: The linear solver is :data:`Z_LINEAR_SOLVER`, also for the derivatives through the
#: rootfinder.
ROOTFINDER_DEFAULTS: dict[str, dict[str, Any]] = {
    "newton": {"abstol": 1e-12, "max_iter": 25, "line_search": False, "error_on_fail": False,
               "show_eval_warnings": False, "linear_solver": Z_LINEAR_SOLVER},
    "kinsol": {"abstol": 1e-12, "max_iter": 25, "error_on_fail": False,
               "show_eval_warnings": False, "disable_internal_warnings": True,
               "linear_solver": Z_LINEAR_SOLVER},
}

#: Convergence test of a torn block's solution: ``|J^-1 alg(z)| <= Z_STEP_TOL (1 + |z|)``
#: (inf-norms). A Newton step is in the units of z, so the test does not depend on how the
#: residuals are scaled (pascals or bars).
Z_STEP_TOL = 1e-8

_MAX_INTEGRATORS = 32

#: With ``solver_options={"linear_solver": "auto"}`` (opt-in; the default is CSparse, so
#: that results do not change between versions), IDAS's linear solver is CasADi's sparse QR
#: (``"qr"``) when its factors (the Householder
#: vectors and R, columns in AMD order) have at most this many times the entries of the
#: sparse LU that CSparse (``"csparse"``, natural order, partial pivoting) computes for the
#: same pattern, else CSparse. CasADi's QR factors in preallocated memory, CSparse allocates
#: its factors at every factorization: the two-valve case (168 unknowns, QR 3,068 entries
#: against 6,164 for LU) integrates its 60 s in 1.7-1.9 s of IDAS CPU with QR against
#: 2.5-2.9 s with CSparse (the linear solver was a third of the integration), while a
#: pattern whose QR fills in (a dense row makes R dense) stays with CSparse, which was ten
#: times faster than QR on 1000 torn springs.
QR_FILL_RATIO = 1.0


def choose_linear_solver(pattern: ca.Sparsity) -> str:
    """``"qr"`` or ``"csparse"`` for the square sparsity `pattern` of an integrator's
    Jacobian, by the entries of the two factorizations (see :data:`QR_FILL_RATIO`).

    The LU entries are counted by SuperLU (scipy) on random values in the natural column
    order; a pattern that is structurally singular keeps ``"csparse"``.
    """
    n = pattern.size1()
    if n == 0 or pattern.size2() != n:
        return "csparse"
    import scipy.sparse as sps
    from scipy.sparse.linalg import splu

    rows, cols = pattern.get_triplet()
    values = np.random.default_rng(0).uniform(1.0, 2.0, len(rows))
    A = sps.csc_matrix((values, (rows, cols)), shape=(n, n))
    A = A + sps.diags(np.where(A.diagonal() != 0, float(n), 0.0))
    try:
        lu = splu(A.tocsc(), permc_spec="NATURAL")
    except RuntimeError:  # structurally singular
        return "csparse"
    v, r, _, _ = pattern.qr_sparse(True)
    return "qr" if v.nnz() + r.nnz() <= QR_FILL_RATIO * (lu.L.nnz + lu.U.nnz) else "csparse"


def freeze(obj: Any) -> Any:
    """A hashable, deterministic version of nested dicts/lists of options."""
    if isinstance(obj, dict):
        return tuple(sorted((str(k), freeze(v)) for k, v in obj.items()))
    if isinstance(obj, (list, tuple)):
        return tuple(freeze(v) for v in obj)
    if isinstance(obj, np.ndarray):
        return ("array", obj.tobytes())
    return obj


def get_functions(problem: DAEProblem, codegen: bool = False, rootfinder: str = "newton",
                  rootfinder_options: dict[str, Any] | None = None) -> ProblemFunctions:
    """Return the (cached) :class:`ProblemFunctions` of `problem`.

    Parameters
    ----------
    problem : DAEProblem
    codegen : bool
        Compile the functions to C (cached on disk).
    rootfinder : {"newton", "kinsol"}
        CasADi rootfinder plugin that eliminates z in the ODE form.
    rootfinder_options : dict, optional
        Options merged into :data:`ROOTFINDER_DEFAULTS`.
    """
    if rootfinder not in ROOTFINDER_DEFAULTS:
        raise ValueError(f"rootfinder must be one of {sorted(ROOTFINDER_DEFAULTS)}, "
                         f"got {rootfinder!r}")
    key = ("functions", bool(codegen), rootfinder, freeze(rootfinder_options or {}))
    with problem._lock:
        fns = problem._cache.get(key)
        if fns is None:
            fns = ProblemFunctions(problem, codegen=codegen, rootfinder=rootfinder,
                                   rootfinder_options=rootfinder_options)
            problem._cache[key] = fns
    return fns


class ProblemFunctions:
    """CasADi functions of one problem (see the module docstring for the forms).

    Attributes
    ----------
    dae : casadi.Function
        ``(t, x, z, p) -> (ode, alg)``, plain SX (used for checks and diagnosis).
    idas_oracle, cvodes_oracle : casadi.Function
        Integrator oracles with CasADi's DAE signature ``(t, x, z, p, u) -> (ode, alg,
        quad, zero)`` in normalized time and on scaled states ``x / scale``. Their ``p`` is
        ``[p; t_offset; h; scale]`` for IDAS and ``[p; t_offset; h; scale; z_guess]`` for
        CVODES.
    rhs : casadi.Function
        ``(t, x, p, z_guess) -> (xdot, z)``: the ODE form for scipy (NaN where a torn
        block has no solution).
    rhs_jac : casadi.Function
        ``(t, x, p, z_guess) -> d xdot / d x`` (exact, through the rootfinder).
    z_solver : casadi.Function or None
        ``(z_guess, t, x, p) -> z``: the torn blocks solved, NaN where they have no
        solution (None when there is no z).
    alg_of_z, alg_jac_z : casadi.Function or None
        ``(z, t, x, p) ->`` the residuals and their Jacobian ``d alg / d z``.

    Every form is built on first use, so a solver pays only for what it needs.
    """

    def __init__(self, problem: DAEProblem, *, codegen: bool = False,
                 rootfinder: str = "newton",
                 rootfinder_options: dict[str, Any] | None = None) -> None:
        BUILD_COUNTS["functions"] += 1
        self.problem = problem
        self.codegen = codegen
        self.nx, self.nz, self.np = problem.n_x, problem.n_z, problem.n_p
        self._rf_plugin = rootfinder
        self._rf_options = dict(ROOTFINDER_DEFAULTS[rootfinder])
        self._rf_options.update(rootfinder_options or {})
        self._lazy: dict[str, Any] = {}
        P = problem
        self.dae = ca.Function("acausal_dae", [P.t, P.x, P.z, P.p], [P.ode, P.alg],
                               ["t", "x", "z", "p"], ["ode", "alg"])
        self._integrators: OrderedDict[Any, ca.Function] = OrderedDict()
        self._output_functions: dict[str, ca.Function] = {}
        self._outputs_all: ca.Function | None = None
        self._z_accum: dict[int, ca.Function] = {}
        self._point_maps: dict[int, PointMap] = {}
        self.symbol_index = self._symbol_index()

    # Each form is built (and with codegen compiled) on first use only: a CVODES user never
    # pays for the IDAS oracle, nor an IDAS user for the rootfinder.
    def _get(self, name: str, build: Callable[[], Any]) -> Any:
        with self.problem._lock:
            if name not in self._lazy:
                self._lazy[name] = build()
            return self._lazy[name]

    def _compile(self, f: ca.Function) -> ca.Function:
        return compile_function(f) if self.codegen else f

    @property
    def idas_oracle(self) -> ca.Function:
        def build() -> ca.Function:
            P, e = self.problem, ca.SX(0, 1)
            toff, h = ca.SX.sym("t_offset"), ca.SX.sym("h")
            xs, scale = ca.SX.sym("x_scaled", self.nx), ca.SX.sym("x_scale", self.nx)
            ode_s, alg_s = ca.substitute([P.ode, P.alg], [P.t, P.x],
                                         [toff + h * P.t, scale * xs])
            return self._compile(ca.Function(
                "acausal_dae_oracle", [P.t, xs, P.z, ca.vertcat(P.p, toff, h, scale), e],
                [h * ode_s / scale, alg_s, e, e], ca.dyn_in(), ca.dyn_out()))
        return self._get("idas_oracle", build)

    @property
    def idas_linear_solver(self) -> str:
        """IDAS's linear solver for this problem (:func:`choose_linear_solver` of the
        pattern of ``[d ode/dx + I, d ode/dz; d alg/dx, d alg/dz]``)."""
        def build() -> str:
            P = self.problem
            n = self.nx + self.nz
            jac = ca.jacobian_sparsity(ca.vertcat(P.ode, P.alg), ca.vertcat(P.x, P.z))
            diag = ca.Sparsity.triplet(n, n, list(range(self.nx)), list(range(self.nx)))
            return choose_linear_solver(jac + diag)  # + : the union of the patterns
        return self._get("idas_linear_solver", build)

    @property
    def cvodes_oracle(self) -> ca.Function:
        if self.nz == 0:  # [p; t_offset; h; scale; z_guess] without z_guess: the same
            return self.idas_oracle

        def build() -> ca.Function:
            tm, xm = ca.MX.sym("t"), ca.MX.sym("x_scaled", self.nx)
            pm, zg = ca.MX.sym("p", self.np), ca.MX.sym("z_guess", self.nz)
            toffm, hm, em = ca.MX.sym("t_offset"), ca.MX.sym("h"), ca.MX(0, 1)
            scale = ca.MX.sym("x_scale", self.nx)
            ts = toffm + hm * tm
            xd_s = hm * self._ode_form(zg, ts, scale * xm, pm)[0] / scale
            return ca.Function("acausal_ode_oracle",
                               [tm, xm, em, ca.vertcat(pm, toffm, hm, scale, zg), em],
                               [xd_s, em, em, em], ca.dyn_in(), ca.dyn_out())
        return self._get("cvodes_oracle", build)

    @property
    def alg_of_z(self) -> ca.Function | None:
        """``(z, t, x, p) -> alg``: the residual with the unknown first, as ca.rootfinder
        expects (None without algebraic variables)."""
        if self.nz == 0:
            return None
        P = self.problem
        return self._get("alg_of_z", lambda: self._compile(ca.Function(
            "acausal_alg", [P.z, P.t, P.x, P.p], [P.alg], ["z", "t", "x", "p"], ["alg"])))

    @property
    def _ode_of_z(self) -> ca.Function:
        P = self.problem
        return self._get("ode_of_z", lambda: self._compile(ca.Function(
            "acausal_ode_of_z", [P.t, P.x, P.z, P.p], [P.ode], ["t", "x", "z", "p"],
            ["ode"])))

    @property
    def alg_jac_z(self) -> ca.Function | None:
        """``(z, t, x, p) -> d alg / d z`` (sparse)."""
        if self.nz == 0:
            return None
        P = self.problem
        return self._get("alg_jac_z", lambda: self._compile(ca.Function(
            "acausal_alg_jac_z", [P.z, P.t, P.x, P.p], [ca.jacobian(P.alg, P.z)],
            ["z", "t", "x", "p"], ["jac"])))

    @property
    def _rootfinder(self) -> ca.Function:
        """The bare CasADi rootfinder (returns its last iterate even when it failed)."""
        return self._get("rootfinder", lambda: ca.rootfinder(
            "acausal_rootfinder", self._rf_plugin, self.alg_of_z, self._rf_options))

    @property
    def _z_and_ok(self) -> ca.Function:
        """``(z_guess, t, x, p) -> (z, ok)``: the rootfinder and its convergence flag; z is
        NaN where ``ok`` is 0."""
        def build() -> ca.Function:
            zg, tm = ca.MX.sym("z_guess", self.nz), ca.MX.sym("t")
            xm, pm = ca.MX.sym("x", self.nx), ca.MX.sym("p", self.np)
            z = self._rootfinder(zg, tm, xm, pm)
            # QR: a singular Jacobian (a fold of the torn block) gives inf, not an error
            jac = self.alg_jac_z(z, tm, xm, pm)
            step = ca.solve(jac, self.alg_of_z(z, tm, xm, pm), Z_LINEAR_SOLVER)
            # norm_inf skips NaN (max of [nan, nan] is 0): without the finiteness tests a NaN
            # step would accept a z that the rootfinder did not solve, and an infinite
            # Jacobian (sqrt at 0) would make the step 0 whatever the residual
            finite = ca.logic_and(ca.norm_1(step) + ca.norm_1(z) < ca.inf,
                                  ca.sum1(ca.sum2(ca.fabs(jac))) < ca.inf)
            ok = ca.logic_and(ca.norm_inf(step) <= Z_STEP_TOL * (1 + ca.norm_inf(z)), finite)
            safe = ca.if_else(ok, z, ca.MX(ca.DM.nan(self.nz, 1)), True)
            return ca.Function("acausal_zsolve_ok", [zg, tm, xm, pm], [safe, ok],
                               ["z_guess", "t", "x", "p"], ["z", "ok"])
        return self._get("z_and_ok", build)

    @property
    def z_solver(self) -> ca.Function | None:
        """``(z_guess, t, x, p) -> z``, NaN where the torn blocks have no solution.

        Differentiable: the derivatives are those of the implicit function where the
        solution is accepted.
        """
        if self.nz == 0:
            return None

        def build() -> ca.Function:
            zg, tm = ca.MX.sym("z_guess", self.nz), ca.MX.sym("t")
            xm, pm = ca.MX.sym("x", self.nx), ca.MX.sym("p", self.np)
            return ca.Function("acausal_zsolve", [zg, tm, xm, pm],
                               [self._z_and_ok(zg, tm, xm, pm)[0]],
                               ["z_guess", "t", "x", "p"], ["z"])
        return self._get("z_solver", build)

    def _ode_form(self, zg: ca.MX, t: ca.MX, x: ca.MX, p: ca.MX) -> tuple[ca.MX, ca.MX]:
        """``(xdot, z)`` of the ODE form; xdot is NaN where a torn block has no solution,
        also when the states do not depend on it (the model has no solution there)."""
        z, ok = self._z_and_ok(zg, t, x, p)
        xd = self._ode_of_z(t, x, z, p)
        return ca.if_else(ok, xd, ca.MX(ca.DM.nan(self.nx, 1)), True), z

    def _rhs_pair(self) -> tuple[ca.Function, ca.Function]:
        P = self.problem
        if self.nz == 0:
            e = ca.SX(0, 1)
            rhs = self._compile(ca.Function("acausal_rhs", [P.t, P.x, P.p, e], [P.ode, e],
                                            ["t", "x", "p", "z_guess"], ["xdot", "z"]))
            jac = self._compile(ca.Function(
                "acausal_rhs_jac", [P.t, P.x, P.p, e], [ca.jacobian(P.ode, P.x)],
                ["t", "x", "p", "z_guess"], ["jac"]))
            return rhs, jac
        tm, xm = ca.MX.sym("t"), ca.MX.sym("x", self.nx)
        pm, zg = ca.MX.sym("p", self.np), ca.MX.sym("z_guess", self.nz)
        xd, zs = self._ode_form(zg, tm, xm, pm)
        rhs = ca.Function("acausal_rhs", [tm, xm, pm, zg], [xd, zs],
                          ["t", "x", "p", "z_guess"], ["xdot", "z"])
        jac = ca.Function("acausal_rhs_jac", [tm, xm, pm, zg], [ca.jacobian(xd, xm)],
                          ["t", "x", "p", "z_guess"], ["jac"])
        return rhs, jac

    @property
    def rhs(self) -> ca.Function:
        return self._get("rhs_pair", self._rhs_pair)[0]

    @property
    def rhs_jac(self) -> ca.Function:
        return self._get("rhs_pair", self._rhs_pair)[1]

    # ------------------------------------------------------------------ integrators
    def integrator(self, solver: str, tout: np.ndarray, grid_key: Any,
                   options: dict[str, Any]) -> ca.Function:
        """A CasADi integrator from tau = 0 over the normalized output times `tout` (cached)."""
        key = (solver, grid_key, freeze(options))
        with self.problem._lock:
            F = self._integrators.get(key)
            if F is not None:
                self._integrators.move_to_end(key)
                return F
        BUILD_COUNTS["integrator"] += 1
        oracle = self.idas_oracle if solver == "idas" else self.cvodes_oracle
        F = ca.integrator(f"acausal_{solver}", solver, oracle, 0.0,
                          [float(v) for v in tout], options)
        with self.problem._lock:
            self._integrators[key] = F
            while len(self._integrators) > _MAX_INTEGRATORS:
                self._integrators.popitem(last=False)
        return F

    # ------------------------------------------------------------------ outputs
    def _symbol_index(self) -> dict[str, tuple[str, int] | None]:
        """Name -> ("x"|"z"|"p", index) for outputs that are plain symbols, else None.

        Plain symbols are read from the trajectory arrays without evaluating anything.
        """
        P = self.problem
        return {name: P.symbol_of(name) for name in P.outputs}

    def output_function(self, name: str) -> ca.Function:
        """``(t, x, z, p) -> value`` of one output (cached)."""
        f = self._output_functions.get(name)
        if f is None:
            P = self.problem
            f = ca.Function("acausal_output", [P.t, P.x, P.z, P.p], [P.outputs[name]])
            self._output_functions[name] = f
        return f

    def outputs_all(self) -> ca.Function:
        """``(t, x, z, p) -> all outputs`` stacked in the order of ``problem.outputs``."""
        if self._outputs_all is None:
            P = self.problem
            self._outputs_all = ca.Function(
                "acausal_outputs", [P.t, P.x, P.z, P.p], [ca.vertcat(*P.outputs.values())])
        return self._outputs_all

    def at_points(self, f: ca.Function) -> PointMap:
        """``f`` (one of these functions) evaluated at many points from numpy arrays
        (:class:`~acausal.solvers.mapped.PointMap`, kept with its maps for the next call)."""
        pm = self._point_maps.get(id(f))
        if pm is None or pm.function is not f:
            pm = self._point_maps[id(f)] = PointMap(f)
        return pm

    def depends_on_z(self, name: str) -> bool:
        """Whether output `name` needs the algebraic variables."""
        return self.nz > 0 and bool(ca.depends_on(self.problem.outputs[name], self.problem.z))

    # ------------------------------------------------------------------ z along a trajectory
    @property
    def _polish_step(self) -> ca.Function:
        """``(z, t, x, p) -> (z, step, |J|)``: z polished from a close guess by one Newton
        step and one chord step (the same Jacobian ``J``), the chord step, and the sum of
        ``|J|`` (finite or not); :meth:`polish_z` applies the test of :data:`Z_STEP_TOL` to
        them (``|step| <= Z_STEP_TOL (1 + |z|)``, inf-norms, all finite) in numpy.

        Two residuals, one Jacobian and two solves of the (compiled) residual functions. The
        rootfinder behind :attr:`z_solver` differentiates the residual by forward sweeps and
        repeats the test afterwards: on the two-valve case (28 algebraic variables) it cost
        330 us per output point with C code and 500 us with SX functions, against 55-70 and
        180 us here, and polishing the 6,000 output points of a 60-s run was a third of the
        run with C code. The test is left to numpy because, written with CasADi's logical
        operations, it doubled the cost of the step (0.28 against 0.14 s for those 6,000
        points, C code).
        """
        def build() -> ca.Function:
            zm, tm = ca.MX.sym("z", self.nz), ca.MX.sym("t")
            xm, pm = ca.MX.sym("x", self.nx), ca.MX.sym("p", self.np)
            jac = self.alg_jac_z(zm, tm, xm, pm)
            z1 = zm - ca.solve(jac, self.alg_of_z(zm, tm, xm, pm), Z_LINEAR_SOLVER)
            step = ca.solve(jac, self.alg_of_z(z1, tm, xm, pm), Z_LINEAR_SOLVER)
            return ca.Function("acausal_zpolish", [zm, tm, xm, pm],
                               [z1 - step, step, ca.sum1(ca.sum2(ca.fabs(jac)))],
                               ["z_guess", "t", "x", "p"], ["z", "step", "jac_abs_sum"])
        return self._get("polish_step", build)

    def polish_z(self, time: np.ndarray, X: np.ndarray, p: np.ndarray,
                 Z: np.ndarray) -> np.ndarray:
        """Re-solve ``alg = 0`` for z at every output point, starting from ``Z``.

        IDAS's error test leaves z out (``suppress_algebraic``), so an algebraic variable that
        does not feed back into the states can be off by far more than the tolerance; the
        integrator's (interpolated) value is close, so a Newton and a chord step make z
        consistent with x (:attr:`_polish_step`). Points where that does not pass the step
        test are solved by the rootfinder (:attr:`z_solver`) from the integrator's value;
        points without a solution keep the integrator's value. `p` is one parameter vector,
        or one per row (shape ``(n, n_p)``).
        """
        n = len(time)
        if self.nz == 0 or n == 0:
            return Z
        Zin = np.asarray(Z, float)
        t = np.asarray(time, float)
        Xt = np.asarray(X, float).T
        p = np.asarray(p, float)
        Pt = p if p.ndim == 1 else p.T
        with np.errstate(all="ignore"):
            zt, step, jac_sum = self.at_points(self._polish_step)(n, Zin.T, t[None, :], Xt,
                                                                  Pt)
            small = (np.max(np.abs(step), axis=0, initial=0.0)
                     <= Z_STEP_TOL * (1 + np.max(np.abs(zt), axis=0, initial=0.0)))
        out = zt.T.reshape(n, self.nz)
        bad = ~(small & np.isfinite(jac_sum.ravel()) & np.all(np.isfinite(out), axis=1)
                & np.all(np.isfinite(step), axis=0))
        if bad.any():  # far from the solution: the rootfinder, from the integrator's value
            j = np.flatnonzero(bad)
            with np.errstate(all="ignore"):
                again = self.at_points(self.z_solver)(
                    len(j), Zin[j].T, t[j][None, :], Xt[:, j], Pt if Pt.ndim == 1 else Pt[:, j]
                )[0].T.reshape(len(j), self.nz)
            fine = np.all(np.isfinite(again), axis=1)
            again[~fine] = Zin[j][~fine]
            out[j] = again
        return out

    def z_trajectory(self, time: np.ndarray, X: np.ndarray, p: np.ndarray,
                     z0: np.ndarray) -> np.ndarray:
        """Solve ``alg = 0`` for z at every time point, each from the previous solution.

        The continuation (``mapaccum``, sequential in C++) follows the branch of solutions
        that starts at the consistent `z0`, as the integration did.
        """
        n = len(time)
        if self.nz == 0:
            return np.zeros((n, 0))
        acc = self._z_accum.get(n)
        if acc is None:
            zg = ca.MX.sym("z_guess", self.nz)
            tm, xm, pm = ca.MX.sym("t"), ca.MX.sym("x", self.nx), ca.MX.sym("p", self.np)
            step = ca.Function("acausal_zstep", [zg, tm, xm, pm],
                               [self.z_solver(zg, tm, xm, pm)])
            acc = step.mapaccum("acausal_zaccum", n)
            self._z_accum = {n: acc}
        time = np.asarray(time, float)
        X = np.asarray(X, float)
        with np.errstate(all="ignore"):
            Z = np.asarray(acc(z0, time[None, :], X.T, p).full()).T.reshape(n, self.nz)
        if np.all(np.isfinite(Z)):
            return Z
        # Some point has no solution (e.g. the end of a failed run): point by point,
        # continuing from the last good solution, NaN where there is none.
        out = np.full((n, self.nz), np.nan)
        guess = np.asarray(z0, float)
        for j in range(n):
            with np.errstate(all="ignore"):
                zj = np.asarray(self.z_solver(guess, time[j], X[j], p)).ravel()
            out[j] = zj
            if np.all(np.isfinite(zj)):
                guess = zj
        return out
