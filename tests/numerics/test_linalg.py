"""Compiled dense and ordered-sparse LU (solver.numerics.linalg) against numpy's solve
(LAPACK), on the vehicle Newton's own Jacobian structure, on dense systems that need row
swaps, and on a singular one."""

from __future__ import annotations

import numpy as np
import pytest

from solver.numerics.linalg import (
    copy_ordered,
    lu_factor,
    lu_factor_sky,
    lu_solve,
    lu_solve_sky,
    sky_pivots,
)
from solver.vehicle.modified_newton import ORDER, newton_pivots
from solver.vehicle.quasistatic import NQ


def _vehicle_pattern():
    """Non-zero pattern of the vehicle Jacobian (35 x 35): each body's 5 x 5 block, each
    wheelset with its bogie (bodies 3, 4 on bogie 1; 5, 6 on bogie 2), each bogie with the
    carbody (body 0)."""
    pat = np.zeros((NQ, NQ), dtype=bool)
    pairs = [(k, k) for k in range(7)] + [(1, 3), (1, 4), (2, 5), (2, 6), (0, 1), (0, 2)]
    for a, b in pairs:
        pat[5 * a:5 * a + 5, 5 * b:5 * b + 5] = True
        pat[5 * b:5 * b + 5, 5 * a:5 * a + 5] = True
    return pat


def _solve_sky(J, b, piv):
    LU = np.empty_like(J)
    copy_ordered(LU, J, piv)
    assert lu_factor_sky(LU, piv)
    x = np.empty_like(b)
    lu_solve_sky(LU, piv, b, x, np.empty_like(b))
    return x, LU


def test_ordered_sparse_lu_solves_the_vehicle_structure_like_lapack():
    rng = np.random.default_rng(7)
    pat = _vehicle_pattern()
    for trial in range(20):
        # contact-stiff wheelset diagonals (1e9) against soft suspension couplings (1e5),
        # random signs: partial pivoting has rows to choose between inside the blocks
        J = np.where(pat, rng.standard_normal((NQ, NQ)) * 1e5, 0.0)
        J[15:, 15:] += np.where(pat[15:, 15:], rng.standard_normal((20, 20)) * 1e9, 0.0)
        b = rng.standard_normal(NQ) * 1e4
        x, LU = _solve_sky(J, b, newton_pivots())
        x_ref = np.linalg.solve(J, b)
        assert np.max(np.abs(x - x_ref)) <= 1e-9 * np.max(np.abs(x_ref)), trial
        # in place (x is b) gives the same bits
        y = b.copy()
        LU2 = np.empty_like(J)
        piv = newton_pivots()
        copy_ordered(LU2, J, piv)
        lu_factor_sky(LU2, piv)
        lu_solve_sky(LU2, piv, y, y, np.empty_like(y))
        assert np.array_equal(y, x)
    # the ordering keeps the factors nearly as sparse as J: nothing outside the row spans
    piv = newton_pivots()
    LU = np.empty_like(J)
    copy_ordered(LU, J, piv)
    lu_factor_sky(LU, piv)
    n = NQ
    for i in range(n):
        first, last = piv[n + i], piv[2 * n + i]
        assert not np.any(LU[i, :first]) and not np.any(LU[i, last + 1:])
    assert np.count_nonzero(LU) < 0.6 * n * n  # J: 0.45 n^2 structural non-zeros here


@pytest.mark.parametrize("order", [np.arange(NQ), ORDER, np.random.default_rng(3).permutation(NQ)])
def test_ordered_sparse_lu_matches_the_dense_lu_on_dense_systems_with_row_swaps(order):
    rng = np.random.default_rng(11)
    A = rng.standard_normal((NQ, NQ))
    A[np.diag_indices(NQ)] *= 1e-3  # small diagonal: every column needs a row swap
    b = rng.standard_normal(NQ)
    x, _ = _solve_sky(A, b, sky_pivots(order))
    LU, p = A.copy(), np.zeros(NQ, np.int64)
    assert lu_factor(LU, p)
    x_dense = np.empty(NQ)
    lu_solve(LU, p, b, x_dense)
    x_ref = np.linalg.solve(A, b)
    cond = np.linalg.cond(A)
    for got in (x, x_dense):
        assert np.max(np.abs(got - x_ref)) <= 1e-13 * cond * np.max(np.abs(x_ref))


def test_ordered_sparse_lu_reports_a_singular_matrix():
    pat = _vehicle_pattern()
    J = np.where(pat, 1.0, 0.0) + np.eye(NQ)
    J[:, 7] = 0.0  # an unknown that no equation sees
    LU = np.empty_like(J)
    piv = newton_pivots()
    copy_ordered(LU, J, piv)
    assert not lu_factor_sky(LU, piv)


def test_sky_pivots_rejects_an_order_that_is_not_a_permutation():
    with pytest.raises(ValueError, match="permutation"):
        sky_pivots(np.array([0, 1, 1]))
