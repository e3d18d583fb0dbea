"""IDAS's linear solver chosen from the Jacobian's pattern (``choose_linear_solver``):
CasADi's sparse QR where its factors are no larger than CSparse's LU, CSparse otherwise.

The patterns have known factor sizes: a tridiagonal matrix in a scrambled order fills in
under LU in that (natural) order but not under QR, whose columns are put in AMD order
(back to a band); a dense row makes ``A^T A`` and so R dense, while LU of a matrix with a
dense last row only fills that row.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from acausal.solvers import reference_problems as ex
from acausal.solvers import simulate
from acausal.solvers.problem_functions import choose_linear_solver, get_functions


def scrambled_tridiagonal(n: int) -> ca.Sparsity:
    perm = np.random.default_rng(1).permutation(n)
    rows, cols = [], []
    for i in range(n):
        for j in (i - 1, i, i + 1):
            if 0 <= j < n:
                rows.append(int(perm[i]))
                cols.append(int(perm[j]))
    return ca.Sparsity.triplet(n, n, rows, cols)


def test_qr_where_lu_in_the_given_order_fills_in():
    pattern = scrambled_tridiagonal(200)
    v, r, _, _ = pattern.qr_sparse(True)
    assert v.nnz() + r.nnz() < 6 * 200  # a band again in AMD order
    assert choose_linear_solver(pattern) == "qr"


def test_csparse_where_qr_fills_in():
    n = 50
    d = list(range(n))
    dense_last_row = ca.Sparsity.triplet(n, n, d + [n - 1] * n, d + d)
    v, r, _, _ = dense_last_row.qr_sparse(True)
    assert v.nnz() + r.nnz() >= n * (n + 1) // 2  # R is dense
    assert choose_linear_solver(dense_last_row) == "csparse"
    assert choose_linear_solver(ca.Sparsity.banded(n, 1)) == "csparse"  # QR 246 > LU 198


def test_structurally_singular_and_empty_patterns_keep_csparse():
    assert choose_linear_solver(ca.Sparsity.triplet(3, 3, [0, 1], [0, 0])) == "csparse"
    assert choose_linear_solver(ca.Sparsity(0, 0)) == "csparse"


def test_idas_runs_with_either_choice_and_the_user_option_wins():
    P = ex.rc_circuit(algebraic_current=True)  # C.v = 1 - exp(-t / (R C)) with R C = 1
    assert get_functions(P).idas_linear_solver in ("qr", "csparse")
    for extra in (None, {"linear_solver": "auto"}, {"linear_solver": "csparse"},
                  {"linear_solver": "qr"}):
        res = simulate(P, 2.0, n_points=21, rtol=1e-8, atol=1e-10, solver_options=extra)
        np.testing.assert_allclose(res["C.v"], 1.0 - np.exp(-res.time), atol=1e-6)
