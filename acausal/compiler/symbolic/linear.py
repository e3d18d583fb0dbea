"""Vectorised linear analysis of residuals: incidence and coefficients, all in CasADi.

One Jacobian of the whole residual vector gives, for every equation, the variables it
contains and the coefficient of each; a dependency sweep says which coefficients depend on
unknowns (nonlinear or variable-coefficient occurrences). Everything is read from whole
vectors (sparsity patterns, one numeric evaluation, one dependency sweep) into numpy arrays:
a CasADi call from Python costs tens of microseconds, so per-equation or per-coefficient
symbolic work would dominate the structural passes.
"""

from __future__ import annotations

from collections.abc import Sequence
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


def unique(x: np.ndarray) -> np.ndarray:
    """The distinct values of the integer array ``x``, ascending: ``np.unique(x)`` by one
    sort (numpy 2.4's ``np.unique`` of values alone hashes them, about 15 times slower on
    integer arrays of 10^3 to 10^5 entries)."""
    v = np.sort(np.asarray(x).ravel())
    if len(v) < 2:
        return v
    return v[np.concatenate(([True], v[1:] != v[:-1]))]


def column(exprs: Sequence[ca.SX]) -> ca.SX:
    """The scalars ``exprs`` (each 1x1, a structural zero included) as one column: what
    ``vertcat(*exprs)`` gives, built as a row reshaped (``vertcat`` joins transposed copies
    of the elements, about a tenth more time for a column of 10^5 scalars; the row is
    joined directly, and the reshape of a row to a column keeps its nonzeros in order).
    A list that does not join into one row (columns) goes through ``vertcat``."""
    if not len(exprs):
        return ca.SX(0, 1)
    try:
        row = ca.horzcat(*exprs)
    except RuntimeError:  # columns of different lengths
        return ca.vertcat(*exprs)
    if row.shape == (1, len(exprs)):
        return ca.reshape(row, len(exprs), 1)
    return ca.vertcat(*exprs)


def stack(parts: Sequence[ca.SX]) -> ca.SX:
    """``vertcat`` of columns, written into one dense column by slices of its nonzeros.

    CasADi concatenates vertically by transposing every part, concatenating the rows and
    transposing back: several copies of every entry and new patterns of the full length,
    6 to 7 times the cost of one copy and more per entry the longer the column (0.1 s for
    the 150k outputs of a ladder of 10^4 stages, 0.6 s at 10^6 entries). The entries are
    the same nodes (so the functions built from them are the same); parts that are not
    dense columns are concatenated by CasADi."""
    parts = [x for x in parts if x.numel()]
    if not parts:
        return ca.SX(0, 1)
    if len(parts) == 1 or not all(x.size2() == 1 and x.is_dense() for x in parts):
        return ca.vertcat(*parts)
    col = ca.SX(ca.Sparsity.dense(sum(x.numel() for x in parts), 1))
    k = 0
    for x in parts:
        m = x.numel()
        col.nz[k:k + m] = x
        k += m
    return col


def _pick(col: ca.SX, idx: Sequence[int] | np.ndarray) -> ca.SX:
    """Entries ``idx`` of a column as a column: :func:`take`, read as nonzeros when the
    column is dense (the same entries, without the row-and-column indexing: about half the
    cost)."""
    if col.size2() == 1 and col.numel() > 1 and col.is_dense():
        return col.nz[np.asarray(idx, dtype=np.int64).tolist()]
    return take(col, idx)


def take(col: ca.SX, idx) -> ca.SX:
    """Elements ``idx`` (a list or integer array) of the column ``col``, as a column.

    (``col[list]`` would give a row when ``col`` is 1x1.) A dense column of more than one
    row is read by its nonzeros (``get_nz``: the same elements, without the row/column
    index mapping of ``col[list, 0]``, a third cheaper on long columns).
    """
    ix = np.asarray(idx, dtype=np.int64).tolist()
    if col.size1() > 1 and col.size2() == 1 and col.is_dense():
        return col.get_nz(False, ix)
    return col[ix, 0]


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
    CasADi folds operations on constants when it builds them. The sweep is a forward
    sparsity sweep of the evaluating function itself, seeded on all its inputs at once (an
    MX call of it: ``which_depends`` would build a second function of the whole graph).
    """
    n = exprs.numel()
    if n == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    f = ca.Function("constants", [], [exprs], {"allow_free": True})
    if not f.has_free():
        return np.ones(n, dtype=bool), np.asarray(f.call([])[0], dtype=float).ravel()
    free = column(f.free_sx())
    g = ca.Function("constants", [free], [exprs])
    z = ca.MX.sym("z")
    seeded = ca.Function("seeded", [z], [g(ca.repmat(z, free.numel(), 1))])
    is_const = np.diff(np.asarray(seeded.sparsity_jac(0, 0).T.colind(), dtype=np.int64)) == 0
    values = np.full(n, np.nan)
    if is_const.any():
        with np.errstate(all="ignore"):
            vals = np.asarray(g(np.zeros(free.numel())), dtype=float).ravel()
        values[is_const] = vals[is_const]
    return is_const, values


def _mask_rows(indptr: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Which entries of a CSR pattern (row pointer ``indptr``) are in the rows ``rows``."""
    sel = np.zeros(len(indptr) - 1, dtype=bool)
    sel[rows] = True
    return np.repeat(sel, np.diff(indptr))


class LinearInfo:
    """Incidence and coefficient classification of a residual vector w.r.t. unknowns.

    Array form (what the passes use): the Jacobian's pattern in CSR order, ``indptr`` and
    ``cols`` (columns sorted within each row); nonzero ``k`` has the coefficient
    ``coef_vec[k]``, ``coef_value[k]`` (NaN unless ``coef_is_const[k]``), ``coef_time[k]``
    (depends on time) and the unknowns it depends on, ``dep_cols[dep_indptr[k]:
    dep_indptr[k+1]]`` (none: a constant or parameter expression). ``offset`` is the residual
    at zero unknowns, with ``offset_is_const``/``offset_value``/``offset_time`` likewise.

    The offsets are worked out when one of them is first read (from the ``residuals``,
    ``unknowns`` and ``t`` the analysis was of): alias elimination reads them, the graph
    does not, and at 10^5 equations they are a substitution, two functions and a dependency
    sweep of the whole system.

    List form (``rows``, ``coef_const``), built on first use: ``rows[e]`` lists ``(v, k)``
    pairs, equation ``e`` contains unknown ``v`` with coefficient index ``k``;
    ``coef_const[k]`` is the constant value or None.
    """

    def __init__(self, indptr: np.ndarray, cols: np.ndarray, coef_vec: ca.SX,
                 coef_is_const: np.ndarray, coef_value: np.ndarray, dep_indptr: np.ndarray,
                 dep_cols: np.ndarray, coef_time: np.ndarray, *, residuals: ca.SX,
                 unknowns: ca.SX, t: ca.SX) -> None:
        self.indptr = indptr
        self.cols = cols
        self.coef_vec = coef_vec
        self.coef_is_const = coef_is_const
        self.coef_value = coef_value
        self.dep_indptr = dep_indptr
        self.dep_cols = dep_cols
        self.coef_time = coef_time
        self._source = (residuals, unknowns, t)

    @cached_property
    def _offsets(self) -> tuple[ca.SX, np.ndarray, np.ndarray, np.ndarray]:
        out = self._offsets_of(None)
        self._source = (None, None, None)
        return out

    def offsets(self, rows: np.ndarray | None = None
                ) -> tuple[ca.SX, np.ndarray, np.ndarray, np.ndarray]:
        """``offset``, ``offset_is_const``, ``offset_value`` and ``offset_time`` of the
        equations ``rows`` (ascending; None: all): of these only, when the offsets of all
        were not needed yet (the same expressions: each residual at zero unknowns is what
        it is whatever else is substituted in the same call)."""
        if rows is None or "_offsets" in self.__dict__:
            full = self._offsets
            return full if rows is None else (take(full[0], rows), *(a[rows] for a in full[1:]))
        return self._offsets_of(np.asarray(rows, dtype=np.int64))

    def _offsets_of(self, rows: np.ndarray | None
                    ) -> tuple[ca.SX, np.ndarray, np.ndarray, np.ndarray]:
        """The offsets of ``rows`` (None: all), substituting zero for the unknowns those
        rows contain only (the cost of a substitution grows with its symbols)."""
        residuals, unknowns, t = self._source
        cols = self.cols
        if rows is not None:
            if not len(rows):
                return ca.SX(0, 1), np.zeros(0, dtype=bool), np.zeros(0), np.zeros(0, bool)
            residuals = take(residuals, rows)
            cols = cols[_mask_rows(self.indptr, rows)]
        # (no unknown in them: all of them, as a substitution also copies the expressions)
        syms = take(unknowns, unique(cols)) if len(cols) else unknowns
        offset = (ca.substitute(residuals, syms, ca.DM.zeros(syms.numel()))
                  if syms.numel() else residuals)
        is_const, value = constant_values(offset)
        on_time = depends(offset, t) if offset.numel() else np.zeros(0, dtype=bool)
        return offset, is_const, value, on_time

    @property
    def offset(self) -> ca.SX:
        """The residuals at zero unknowns (a column)."""
        return self._offsets[0]

    @property
    def offset_is_const(self) -> np.ndarray:
        return self._offsets[1]

    @property
    def offset_value(self) -> np.ndarray:
        return self._offsets[2]

    @property
    def offset_time(self) -> np.ndarray:
        return self._offsets[3]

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
            local = unique(cols[a:b])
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
    (``pattern``: their CSR incidence, when the caller has it already); the offsets are
    computed on first use (see :class:`LinearInfo`)."""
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
            # a coefficient of row e can only contain the unknowns of row e: the sweep is
            # w.r.t. those (one input per unknown of the system would cost more than it)
            row = np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))[varying]
            local = unique(cols[_mask_rows(indptr, row)])
            vp, vc = sparsity(nzv, take(unknowns, local))
            dep_count[varying] = np.diff(vp)
            dep_cols = local[vc]
        coef_time[varying] = depends(nzv, t)
    dep_indptr = np.concatenate(([0], np.cumsum(dep_count)))
    return LinearInfo(indptr, cols, nz, coef_is_const, coef_value, dep_indptr, dep_cols,
                      coef_time, residuals=residuals, unknowns=unknowns, t=t)
