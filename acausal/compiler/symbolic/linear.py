"""Vectorised linear analysis of residuals: incidence and coefficients, all in CasADi.

One Jacobian of the whole residual vector gives, for every equation, the variables it
contains and the coefficient of each; a dependency sweep says which coefficients depend on
unknowns (nonlinear or variable-coefficient occurrences). Everything is read from whole
vectors (sparsity patterns, one numeric evaluation, one dependency sweep) into numpy arrays:
a CasADi call from Python costs tens of microseconds, so per-equation or per-coefficient
symbolic work would dominate the structural passes.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

#: Nonzeros per Jacobian chunk (see :func:`analyse`).
_CHUNK_NNZ = 4000


def _csr(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    """Row pointer and column indices (sorted within rows) of a sparsity pattern."""
    spt = sp.T
    return (np.asarray(spt.colind(), dtype=np.int64),
            np.asarray(spt.row(), dtype=np.int64))


def take(col: ca.SX, idx) -> ca.SX:
    """Elements ``idx`` (a list or integer array) of the column ``col``, as a column.

    (``col[list]`` would give a row when ``col`` is 1x1.)
    """
    return col[np.asarray(idx, dtype=np.int64).tolist(), 0]


def depends(exprs: ca.SX, syms: ca.SX) -> np.ndarray:
    """For each element of ``exprs``, whether it depends on any element of ``syms``."""
    if exprs.numel() == 0:
        return np.zeros(0, dtype=bool)
    if syms.numel() == 0:
        return np.zeros(exprs.numel(), dtype=bool)
    return np.asarray(ca.which_depends(exprs, syms, 1, True), dtype=bool)


def constant_values(exprs: ca.SX) -> tuple[np.ndarray, np.ndarray]:
    """Which elements of the column ``exprs`` are constants, and their values (NaN if not).

    One dependency sweep over all free symbols and one numeric evaluation replace a Python
    ``is_constant``/``float`` call per element. An expression free of symbols is a constant:
    CasADi folds operations on constants when it builds them.
    """
    n = exprs.numel()
    if n == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    f = ca.Function("constants", [], [exprs], {"allow_free": True})
    if not f.has_free():
        return np.ones(n, dtype=bool), np.asarray(ca.evalf(exprs), dtype=float).ravel()
    free = ca.vertcat(*f.free_sx())
    is_const = ~depends(exprs, free)
    values = np.full(n, np.nan)
    if is_const.any():
        g = ca.Function("constants", [free], [exprs])
        with np.errstate(all="ignore"):
            vals = np.asarray(g(np.zeros(free.numel())), dtype=float).ravel()
        values[is_const] = vals[is_const]
    return is_const, values


class LinearInfo:
    """Incidence and coefficient classification of a residual vector w.r.t. unknowns.

    Array form (what the passes use): the Jacobian's pattern in CSR order, ``indptr`` and
    ``cols`` (columns sorted within each row); nonzero ``k`` has the coefficient
    ``coef_vec[k]``, ``coef_value[k]`` (NaN unless ``coef_is_const[k]``), ``coef_time[k]``
    (depends on time) and the unknowns it depends on, ``dep_cols[dep_indptr[k]:
    dep_indptr[k+1]]`` (none: a constant or parameter expression). ``offset`` is the residual
    at zero unknowns, with ``offset_is_const``/``offset_value``/``offset_time`` likewise.

    List form (``rows``, ``coef_const``), built on first use: ``rows[e]`` lists ``(v, k)``
    pairs, equation ``e`` contains unknown ``v`` with coefficient index ``k``;
    ``coef_const[k]`` is the constant value or None.
    """

    def __init__(self, indptr: np.ndarray, cols: np.ndarray, coef_vec: ca.SX,
                 coef_is_const: np.ndarray, coef_value: np.ndarray, dep_indptr: np.ndarray,
                 dep_cols: np.ndarray, coef_time: np.ndarray, offset: ca.SX,
                 offset_is_const: np.ndarray, offset_value: np.ndarray,
                 offset_time: np.ndarray) -> None:
        self.indptr = indptr
        self.cols = cols
        self.coef_vec = coef_vec
        self.coef_is_const = coef_is_const
        self.coef_value = coef_value
        self.dep_indptr = dep_indptr
        self.dep_cols = dep_cols
        self.coef_time = coef_time
        self.offset = offset
        self.offset_is_const = offset_is_const
        self.offset_value = offset_value
        self.offset_time = offset_time

    @property
    def n_eq(self) -> int:
        return len(self.indptr) - 1

    @property
    def degree(self) -> np.ndarray:
        """Number of unknowns in each equation."""
        return np.diff(self.indptr)

    @cached_property
    def rows(self) -> list[list[tuple[int, int]]]:
        cols = self.cols.tolist()
        p = self.indptr.tolist()
        return [[(cols[k], k) for k in range(p[e], p[e + 1])] for e in range(len(p) - 1)]

    @cached_property
    def coef_const(self) -> list[float | None]:
        return [float(v) if c else None
                for c, v in zip(self.coef_is_const.tolist(), self.coef_value.tolist())]


#: Rows from which :func:`sparsity` separates the dense rows first.
_SPLIT_ROWS = 100000


def sparsity(residuals: ca.SX, unknowns: ca.SX) -> tuple[np.ndarray, np.ndarray]:
    """CSR incidence (row pointer, columns) of ``residuals`` in ``unknowns``.

    CasADi colours the whole pattern at once: one dense row (the flows meeting at a ground)
    makes forward sweeps, one dense column (its potential) reverse sweeps, as many as the
    system is large, and the cost grows with the square of the size (1.9 s at 240k rows and
    unknowns, 15 s at 360k). From :data:`_SPLIT_ROWS` rows the dense rows are found first;
    the other rows take forward sweeps, the dense ones reverse sweeps. The pattern is the
    same (a dependency sweep is exact on the expression graph, whatever the seeding).

    All three questions are put to one SX function of the residuals, called from small MX
    functions (:func:`_split_pattern`): building an SX function walks the whole graph, so
    one instead of three (and no symbolic copy of the graph for the folded question) is
    what keeps this at a few graph walks."""
    if residuals.numel() == 0 or unknowns.numel() == 0:
        return np.zeros(residuals.numel() + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if residuals.numel() < _SPLIT_ROWS:
        return _csr(ca.jacobian_sparsity(residuals, unknowns))
    return _split_pattern(residuals, unknowns)


def _split_pattern(residuals: ca.SX, unknowns: ca.SX) -> tuple[np.ndarray, np.ndarray]:
    """:func:`sparsity` of a large system, dense rows apart.

    The unknowns folded into 64 groups (unknown ``i`` seeds bit ``i mod 64``) make one
    forward sweep, which counts the groups each row meets: a row meeting at least 16 is
    dense (counted exactly: a symbolic copy of the graph on the folded unknowns would
    cancel ``u_a - u_b`` of one group). An MX call of the one SX function propagates the
    dependency bits through its graph exactly as a sweep of the SX function itself would."""
    m, n = residuals.numel(), unknowns.numel()
    k = min(64, n)
    f = ca.Function("residuals", [unknowns], [residuals], {"allow_free": True})
    z = ca.MX.sym("z", k)
    fold = ca.DM(ca.Sparsity.triplet(n, k, list(range(n)), (np.arange(n) % k).tolist()), 1.0)
    folded = ca.Function("folded", [z], [f(ca.mtimes(fold, z))])
    groups = np.diff(_csr(folded.sparsity_jac(0, 0))[0])
    dense = groups >= min(16, k)
    u = ca.MX.sym("u", n)
    out = f(u)
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    for idx, weight in ((np.flatnonzero(~dense), 0.0), (np.flatnonzero(dense), 1.0)):
        if not len(idx):
            continue
        part = ca.Function("part", [u], [out[idx.tolist()]],
                           {"ad_weight_sp": weight}).sparsity_jac(0, 0)
        r, c = part.get_triplet()
        rows.append(idx[np.asarray(r, dtype=np.int64)])
        cols.append(np.asarray(c, dtype=np.int64))
    r_all, c_all = np.concatenate(rows), np.concatenate(cols)
    order = np.lexsort((c_all, r_all))
    r_all, c_all = r_all[order], c_all[order]
    return np.concatenate(([0], np.cumsum(np.bincount(r_all, minlength=m)))).astype(np.int64), c_all


def _jacobian_nonzeros(residuals: ca.SX, unknowns: ca.SX, indptr: np.ndarray,
                       cols: np.ndarray) -> ca.SX:
    """The Jacobian's nonzeros in CSR order, computed in row chunks.

    CasADi colours the whole Jacobian at once; one dense row (a node where a thousand flows
    meet) together with one dense column (a ground potential in a thousand connections) then
    forces a thousand sweeps over the whole expression graph. Chunks of rows, each
    differentiated only w.r.t. the unknowns it contains, keep the cost linear.
    """
    n_eq = len(indptr) - 1
    parts: list[ca.SX] = []
    start = 0
    while start < n_eq:
        stop = int(np.searchsorted(indptr, indptr[start] + _CHUNK_NNZ, side="right")) - 1
        stop = min(max(stop, start + 1), n_eq)
        a, b = int(indptr[start]), int(indptr[stop])
        if b > a:
            local = np.unique(cols[a:b])
            J = ca.jacobian(residuals[start:stop], take(unknowns, local))
            pi, pc = _csr(J.sparsity())
            want_pi, want_pc = indptr[start:stop + 1] - a, np.searchsorted(local, cols[a:b])
            if not (np.array_equal(pi, want_pi) and np.array_equal(pc, want_pc)):
                # not expected (both patterns come from the same dependency sweep), but the
                # coefficients must line up with the incidence: put J on that pattern
                rows = np.repeat(np.arange(stop - start), np.diff(want_pi))
                J = ca.project(J, ca.Sparsity.triplet(stop - start, len(local), rows.tolist(),
                                                      want_pc.tolist()))
            parts.append(ca.vec(J.T.nz[:]))
        start = stop
    return ca.vertcat(*parts) if parts else ca.SX(0, 1)


def analyse(residuals: ca.SX, unknowns: ca.SX, t: ca.SX,
            pattern: tuple[np.ndarray, np.ndarray] | None = None) -> LinearInfo:
    """Jacobian-based incidence/coefficients of ``residuals`` w.r.t. ``unknowns``
    (``pattern``: their CSR incidence, when the caller has it already)."""
    n_eq = residuals.numel()
    n_var = unknowns.numel()
    indptr, cols = pattern if pattern is not None else sparsity(residuals, unknowns)
    nz = _jacobian_nonzeros(residuals, unknowns, indptr, cols) if len(cols) else ca.SX(0, 1)
    coef_is_const, coef_value = constant_values(nz)
    # only non-constant coefficients can depend on unknowns or time (most are ±1)
    n_nz = len(cols)
    dep_count = np.zeros(n_nz, dtype=np.int64)
    dep_cols = np.zeros(0, dtype=np.int64)
    coef_time = np.zeros(n_nz, dtype=bool)
    varying = np.flatnonzero(~coef_is_const)
    if len(varying):
        nzv = take(nz, varying)
        if n_var:
            vp, vc = sparsity(nzv, unknowns)
            dep_count[varying] = np.diff(vp)
            dep_cols = vc
        coef_time[varying] = depends(nzv, t)
    dep_indptr = np.concatenate(([0], np.cumsum(dep_count)))
    offset = ca.substitute(residuals, unknowns, ca.DM.zeros(n_var)) if n_var else residuals
    offset_is_const, offset_value = constant_values(offset)
    offset_time = depends(offset, t) if n_eq else np.zeros(0, dtype=bool)
    return LinearInfo(indptr, cols, nz, coef_is_const, coef_value, dep_indptr, dep_cols,
                      coef_time, offset, offset_is_const, offset_value, offset_time)
