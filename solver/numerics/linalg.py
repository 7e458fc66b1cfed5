"""Dense LU factorisation with partial pivoting and its solve, compiled (numba).

Used by the vehicle Newton kernels (35 x 35) and the Rosenbrock air integrator (volume masses,
8 x 8): small systems where a call to LAPACK through numpy costs more than the arithmetic.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["lu_factor", "lu_solve", "lu_solve_row"]


@njit(cache=True, _nrt=False)
def lu_factor(LU, piv):
    """In-place LU factorisation of the square ``LU`` with partial pivoting (row swaps in
    ``piv``); returns False if a pivot is zero or not finite."""
    n = LU.shape[0]
    for k in range(n):
        p = k
        big = abs(LU[k, k])
        for i in range(k + 1, n):
            if abs(LU[i, k]) > big:
                big = abs(LU[i, k])
                p = i
        piv[k] = p
        if big == 0.0 or not math.isfinite(big):
            return False
        if p != k:
            for c in range(n):
                tmp = LU[k, c]
                LU[k, c] = LU[p, c]
                LU[p, c] = tmp
        inv = 1.0 / LU[k, k]
        for i in range(k + 1, n):
            LU[i, k] *= inv
            f = LU[i, k]
            if f != 0.0:
                for c in range(k + 1, n):
                    LU[i, c] -= f * LU[k, c]
    return True


@njit(cache=True, _nrt=False)
def lu_solve(LU, piv, b, x):
    """Solve LU x = b for the first n entries (LU, piv from :func:`lu_factor`); ``x`` may be
    ``b`` itself (solve in place)."""
    n = LU.shape[0]
    for i in range(n):
        x[i] = b[i]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = x[k]
            x[k] = x[p]
            x[p] = tmp
    for i in range(n):
        s = x[i]
        for c in range(i):
            s -= LU[i, c] * x[c]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for c in range(i + 1, n):
            s -= LU[i, c] * x[c]
        x[i] = s / LU[i, i]


@njit(cache=True, _nrt=False)
def lu_solve_row(LU, piv, B, r):
    """:func:`lu_solve` in place on row ``r`` of ``B`` (its first n entries): the same
    operations, without the view of the row that a compiled caller would reference-count."""
    n = LU.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = B[r, k]
            B[r, k] = B[r, p]
            B[r, p] = tmp
    for i in range(n):
        s = B[r, i]
        for c in range(i):
            s -= LU[i, c] * B[r, c]
        B[r, i] = s
    for i in range(n - 1, -1, -1):
        s = B[r, i]
        for c in range(i + 1, n):
            s -= LU[i, c] * B[r, c]
        B[r, i] = s / LU[i, i]
