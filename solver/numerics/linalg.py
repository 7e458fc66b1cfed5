"""Dense LU factorisation with partial pivoting and its solve, compiled (numba).

Used by the vehicle Newton kernels (35 x 35) and the Rosenbrock air integrator (volume masses,
8 x 8): small systems where a call to LAPACK through numpy costs more than the arithmetic.

The vehicle's Jacobian couples each wheelset to its bogie and each bogie to the carbody only
(35 % of its entries are non-zero). :func:`lu_factor_sky` and :func:`lu_solve_sky` factor it in
a fixed ordering of the unknowns (wheelsets of a bogie, that bogie, the other bogie's, the
carbody last: little fill) and keep, per row, the span of its non-zero entries, which the
elimination and the two substitutions do not leave: a third of the factor's and half of the
solve's operations of the dense forms, the same partial pivoting. Their ``piv`` holds
4 n entries: the pivots, each row's first and last non-zero column, and the ordering
(:func:`sky_pivots`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["copy_ordered", "lu_factor", "lu_factor_sky", "lu_solve", "lu_solve_row", "lu_solve_sky",
           "sky_pivots"]


@njit(cache=True, _nrt=False)
def _pivot(LU, k):
    """Partial pivoting at column k of the factorisation: the row p >= k of the largest
    |LU[p, k]| swapped into row k (the first of equals); returns p, or -1 if that pivot is
    zero or not finite."""
    n = LU.shape[0]
    p = k
    big = abs(LU[k, k])
    for i in range(k + 1, n):
        if abs(LU[i, k]) > big:
            big = abs(LU[i, k])
            p = i
    if big == 0.0 or not math.isfinite(big):
        return -1
    if p != k:
        for c in range(n):
            tmp = LU[k, c]
            LU[k, c] = LU[p, c]
            LU[p, c] = tmp
    return p


@njit(cache=True, _nrt=False)
def lu_factor(LU, piv):
    """In-place LU factorisation of the square ``LU`` with partial pivoting (row swaps in
    ``piv``); returns False if a pivot is zero or not finite."""
    n = LU.shape[0]
    for k in range(n):
        p = _pivot(LU, k)
        if p < 0:
            return False
        piv[k] = p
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


def sky_pivots(order: np.ndarray) -> np.ndarray:
    """The ``piv`` array (4 n, int64) of :func:`lu_factor_sky` for the ordering ``order`` of
    the n unknowns (row/column i of the factors is unknown order[i])."""
    order = np.asarray(order, dtype=np.int64)
    n = order.size
    if sorted(order.tolist()) != list(range(n)):
        raise ValueError(f"order: not a permutation of 0..{n - 1}")
    piv = np.zeros(4 * n, dtype=np.int64)
    piv[3 * n:] = order
    return piv


@njit(cache=True, _nrt=False)
def copy_ordered(LU, J, piv):
    """LU[i, c] = J[order[i], order[c]] (the ordering in ``piv`` of :func:`sky_pivots`)."""
    n = LU.shape[0]
    o = 3 * n
    for i in range(n):
        r = piv[o + i]
        for c in range(n):
            LU[i, c] = J[r, piv[o + c]]


@njit(cache=True, _nrt=False)
def lu_factor_sky(LU, piv):
    """In-place LU factorisation with partial pivoting of the square ``LU`` (as
    :func:`lu_factor`), keeping the span of each row's non-zero entries: piv[k] the row
    swapped into row k, piv[n + i] the first and piv[2 n + i] the last non-zero column of
    row i (entries outside the span are exactly 0 and are not touched). Returns False if a
    pivot is zero or not finite."""
    n = LU.shape[0]
    for i in range(n):
        f = -1
        last = i
        for c in range(n):
            if LU[i, c] != 0.0:
                if f < 0:
                    f = c
                last = c
        piv[n + i] = min(f, i) if f >= 0 else i
        piv[2 * n + i] = max(last, i)
    for k in range(n):
        p = _pivot(LU, k)
        if p < 0:
            return False
        piv[k] = p
        if p != k:
            for b in (n, 2 * n):
                t = piv[b + k]
                piv[b + k] = piv[b + p]
                piv[b + p] = t
        inv = 1.0 / LU[k, k]
        lk = piv[2 * n + k]
        for i in range(k + 1, n):
            f = LU[i, k]
            if f != 0.0:
                f *= inv
                LU[i, k] = f
                for c in range(k + 1, lk + 1):
                    LU[i, c] -= f * LU[k, c]
                if lk > piv[2 * n + i]:
                    piv[2 * n + i] = lk
    return True


@njit(cache=True, _nrt=False)
def lu_solve_sky(LU, piv, b, x, w):
    """Solve J x = b with the factors of :func:`lu_factor_sky` of J in the ordering of
    ``piv`` (``x`` may be ``b`` itself); b and x in the unknowns' own order, ``w`` (n) work
    space for the solution in the factors' order."""
    n = LU.shape[0]
    o = 3 * n
    for i in range(n):
        w[i] = b[piv[o + i]]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = w[k]
            w[k] = w[p]
            w[p] = tmp
    for i in range(n):
        s = w[i]
        for c in range(piv[n + i], i):
            s -= LU[i, c] * w[c]
        w[i] = s
    for i in range(n - 1, -1, -1):
        s = w[i]
        for c in range(i + 1, piv[2 * n + i] + 1):
            s -= LU[i, c] * w[c]
        w[i] = s / LU[i, i]
    for i in range(n):
        x[piv[o + i]] = w[i]
