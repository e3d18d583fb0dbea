"""A CasADi function evaluated at many points straight from numpy arrays.

Passing numpy arrays to a (mapped) :class:`casadi.Function` converts them to ``DM`` element
by element in the SWIG layer: 0.1 s for the 140 x 6,000 states of a 60-s run of the
two-valve case, more than the evaluation itself with C code (polishing z at those points
took 0.32 s, 0.04 s of it the evaluation). :meth:`casadi.Function.buffer` reads the inputs
and writes the outputs in place in numpy's memory instead; :class:`PointMap` is that call
for "one column of each input per point", with the map built once per number of points.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import casadi as ca
import numpy as np

#: Maps kept per function (one per number of points and choice of shared inputs); a run's
#: result is read at one length, a hybrid run's parts at a few.
MAPS_KEPT = 8


class PointMap:
    """``f`` at ``n`` points: ``pm(n, a0, a1, ...)`` with each ``ai`` either one column per
    point (shape ``(f.numel_in(i), n)``, column-major or not) or one vector for all points
    (shape ``(f.numel_in(i),)`` or ``(f.numel_in(i), 1)``: passed once, not repeated).

    Returns the outputs as numpy arrays of shape ``(f.size1_out(j), f.size2_out(j) * n)``,
    dense (what ``np.asarray(f.map(n)(...))`` gives, without the conversions). The inputs of
    ``f`` must be dense vectors; NaN and inf pass through as in CasADi's own call.
    """

    def __init__(self, f: ca.Function) -> None:
        for i in range(f.n_in()):
            if f.size2_in(i) != 1 or not f.sparsity_in(i).is_dense():
                raise ValueError(f"PointMap({f.name()}): input {f.name_in(i)!r} is not a "
                                 f"dense column ({f.size1_in(i)}x{f.size2_in(i)})")
        self.function = f
        self._maps: dict[tuple[int, tuple[int, ...]], ca.Function] = {}
        self._lock = threading.Lock()

    def mapped(self, n: int, shared: tuple[int, ...] = ()) -> ca.Function:
        """The map of ``f`` over ``n`` points with inputs ``shared`` passed once (built once
        per ``(n, shared)``)."""
        key = (n, shared)
        with self._lock:
            fm = self._maps.get(key)
            if fm is None:
                if len(self._maps) >= MAPS_KEPT:
                    self._maps.clear()
                fm = self.function.map(f"{self.function.name()}_at_{n}", "serial", n,
                                       list(shared), [])
                self._maps[key] = fm
        return fm

    def __call__(self, n: int, *args: np.ndarray | Sequence[float] | float
                 ) -> list[np.ndarray]:
        f = self.function
        if len(args) != f.n_in():
            raise TypeError(f"{f.name()} takes {f.n_in()} inputs, got {len(args)}")
        cols: list[np.ndarray] = []
        shared: list[int] = []
        for i, a in enumerate(args):
            arr = np.asarray(a, dtype=float)
            m = f.numel_in(i)
            if arr.ndim <= 1 or (arr.ndim == 2 and arr.shape[1] == 1 and n != 1):
                flat = np.ascontiguousarray(arr.reshape(-1))
                if flat.size != m:
                    raise ValueError(f"{f.name()}: input {f.name_in(i)!r} has {flat.size} "
                                     f"values for all points, expected {m}")
                shared.append(i)
            else:
                if arr.shape != (m, n):
                    raise ValueError(f"{f.name()}: input {f.name_in(i)!r} has shape "
                                     f"{arr.shape}, expected ({m}, {n})")
                flat = arr.reshape(-1, order="F")  # a view when arr is column-major
                if not flat.flags.c_contiguous:
                    flat = np.ascontiguousarray(flat)
            cols.append(flat)
        fm = self.mapped(n, tuple(shared))
        buf, run = fm.buffer()
        for i, flat in enumerate(cols):
            buf.set_arg(i, memoryview(flat))
        outs = [np.empty(fm.nnz_out(j)) for j in range(fm.n_out())]
        for j, o in enumerate(outs):
            buf.set_res(j, memoryview(o))
        run()
        if buf.ret():
            raise RuntimeError(f"{f.name()}: evaluation at {n} points failed "
                               f"(return code {buf.ret()})")
        return [self._dense(fm, j, o) for j, o in enumerate(outs)]

    @staticmethod
    def _dense(fm: ca.Function, j: int, nz: np.ndarray) -> np.ndarray:
        sp = fm.sparsity_out(j)
        shape = (sp.size1(), sp.size2())
        if sp.is_dense():
            return nz.reshape(shape, order="F")
        out = np.zeros(shape)
        out[np.asarray(sp.row(), dtype=np.intp), np.asarray(sp.get_col(), dtype=np.intp)] = nz
        return out
