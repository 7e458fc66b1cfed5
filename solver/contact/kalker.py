"""Kalker's coefficients of the linear theory of rolling contact for elliptic contact areas.

Symbols
-------
=====  ===================================================================  ====
symbol meaning                                                              unit
=====  ===================================================================  ====
a, b   semi-axes of the contact ellipse, a along the rolling direction       m
g      min(a/b, b/a)                                                        -
nu     Poisson's ratio                                                      -
C11    longitudinal creepage coefficient                                    -
C22    lateral creepage coefficient                                         -
C23    lateral-spin coupling coefficient                                    -
C33    spin coefficient                                                     -
=====  ===================================================================  ====

Linear creep forces with c = sqrt(a b) and shear modulus G [Kalker 1990, eq. (E.3)]:

    F_x = -G c^2 C11 xi,   F_y = -G c^2 C22 eta - G c^3 C23 phi,
    M_z =  G c^3 C23 eta - G c^4 C33 phi.

The table is Kalker (1990) Table E.3 (values for nu = 0, 0.25, 0.5 at g = 0.1 .. 1.0 for a < b
and for a > b). It is interpolated linearly in g inside each half of the table and by the
quadratic Lagrange polynomial through nu = 0, 0.25, 0.5. Outside 0.1 <= a/b <= 10 the end row is
scaled by the ratio of Kalker's asymptotic expressions for g -> 0 (continuous at g = 0.1; C33 for
a > b is kept constant, its table values vary by 4 % from b/a = 0.2 to 0.1). The entry
a/b = 0.8, nu = 0.25 of C23 reads 1.25 (a copy circulating in some codes has 1.15, a typo that
breaks the monotone sequence 1.03, 1.14, ., 1.36).

References
----------
J. J. Kalker, Three-Dimensional Elastic Bodies in Rolling Contact, Kluwer, 1990, Appendix E.
doi:10.1007/978-94-015-7889-9
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["KALKER_G", "KALKER_NU", "KALKER_TABLE", "kalker_coefficients"]

KALKER_G = np.round(np.arange(1, 11) * 0.1, 10)  # g = 0.1 .. 1.0
KALKER_NU = np.array([0.0, 0.25, 0.5])

# rows g = 0.1 .. 1.0; per row: C11(nu=0,.25,.5), C22(...), C23(...), C33(...)
_A_LT_B = [  # a/b = g
    [2.51, 3.31, 4.85, 2.51, 2.52, 2.53, 0.334, 0.473, 0.731, 6.42, 8.28, 11.7],
    [2.59, 3.37, 4.81, 2.59, 2.63, 2.66, 0.483, 0.603, 0.809, 3.46, 4.27, 5.66],
    [2.68, 3.44, 4.80, 2.68, 2.75, 2.81, 0.607, 0.715, 0.889, 2.49, 2.96, 3.72],
    [2.78, 3.53, 4.82, 2.78, 2.88, 2.98, 0.720, 0.823, 0.977, 2.02, 2.32, 2.77],
    [2.88, 3.62, 4.83, 2.88, 3.01, 3.14, 0.827, 0.929, 1.07, 1.74, 1.93, 2.22],
    [2.98, 3.72, 4.91, 2.98, 3.14, 3.31, 0.930, 1.03, 1.18, 1.56, 1.68, 1.86],
    [3.09, 3.81, 4.97, 3.09, 3.28, 3.48, 1.03, 1.14, 1.29, 1.43, 1.50, 1.60],
    [3.19, 3.91, 5.05, 3.19, 3.41, 3.65, 1.13, 1.25, 1.40, 1.34, 1.37, 1.42],
    [3.29, 4.01, 5.12, 3.29, 3.54, 3.82, 1.23, 1.36, 1.51, 1.27, 1.27, 1.27],
    [3.40, 4.12, 5.20, 3.40, 3.67, 3.98, 1.33, 1.47, 1.63, 1.21, 1.19, 1.16],
]
_A_GT_B = [  # b/a = g
    [10.7, 11.7, 12.9, 10.7, 12.8, 16.0, 12.2, 14.6, 18.0, 0.795, 0.526, 0.228],
    [6.96, 7.78, 8.82, 6.96, 8.14, 9.79, 5.72, 6.63, 7.89, 0.828, 0.601, 0.341],
    [5.57, 6.34, 7.34, 5.57, 6.40, 7.51, 3.79, 4.32, 5.01, 0.868, 0.674, 0.446],
    [4.84, 5.57, 6.57, 4.84, 5.48, 6.31, 2.88, 3.24, 3.70, 0.912, 0.747, 0.549],
    [4.37, 5.10, 6.11, 4.37, 4.90, 5.56, 2.35, 2.62, 2.96, 0.958, 0.819, 0.650],
    [4.06, 4.78, 5.80, 4.06, 4.50, 5.04, 2.01, 2.23, 2.50, 1.01, 0.892, 0.751],
    [3.82, 4.54, 5.58, 3.82, 4.21, 4.67, 1.76, 1.95, 2.18, 1.05, 0.965, 0.852],
    [3.65, 4.36, 5.42, 3.65, 3.99, 4.39, 1.58, 1.75, 1.94, 1.10, 1.04, 0.954],
    [3.51, 4.22, 5.30, 3.51, 3.81, 4.16, 1.44, 1.59, 1.77, 1.16, 1.11, 1.06],
    [3.40, 4.12, 5.20, 3.40, 3.67, 3.98, 1.33, 1.47, 1.63, 1.21, 1.19, 1.16],
]
#: KALKER_TABLE[case, row, coefficient, nu]: case 0 a <= b (g = a/b), case 1 a > b (g = b/a);
#: row g = 0.1 (row 0) .. 1.0 (row 9); coefficient C11, C22, C23, C33; nu = 0, 0.25, 0.5.
KALKER_TABLE = np.array([_A_LT_B, _A_GT_B], dtype=np.float64).reshape(2, 10, 4, 3)


@njit(cache=True)
def kalker_coefficients_kernel(a_over_b: float, nu: float, table: np.ndarray) -> tuple:
    """Compiled core of :func:`kalker_coefficients` (``table`` = :data:`KALKER_TABLE`)."""
    if a_over_b <= 1.0:
        case = 0
        g = a_over_b
    else:
        case = 1
        g = 1.0 / a_over_b
    x = (g - 0.1) / 0.1
    if x < 0.0:
        x = 0.0
    if x > 9.0:
        x = 9.0
    i = int(x)
    if i > 8:
        i = 8
    w = x - i
    # quadratic Lagrange weights in nu through 0, 0.25, 0.5
    l0 = (nu - 0.25) * (nu - 0.5) / ((0.0 - 0.25) * (0.0 - 0.5))
    l1 = (nu - 0.0) * (nu - 0.5) / ((0.25 - 0.0) * (0.25 - 0.5))
    l2 = (nu - 0.0) * (nu - 0.25) / ((0.5 - 0.0) * (0.5 - 0.25))
    out = np.empty(4)
    for k in range(4):
        c0 = (1.0 - w) * table[case, i, k, 0] + w * table[case, i + 1, k, 0]
        c1 = (1.0 - w) * table[case, i, k, 1] + w * table[case, i + 1, k, 1]
        c2 = (1.0 - w) * table[case, i, k, 2] + w * table[case, i + 1, k, 2]
        out[k] = l0 * c0 + l1 * c1 + l2 * c2
    if g < 0.1:  # beyond the table: end row scaled by Kalker's asymptotes
        r = _asymptote(case, g, nu) / _asymptote(case, 0.1, nu)
        for k in range(4):
            out[k] *= r[k]
    return out[0], out[1], out[2], out[3]


@njit(cache=True)
def _asymptote(case: int, g: float, nu: float) -> np.ndarray:
    """Kalker's asymptotic coefficients for g -> 0 (Kalker 1990 §E; C33 for a > b: constant)."""
    out = np.empty(4)
    if case == 0:  # a/b -> 0
        out[0] = math.pi**2 / (4.0 * (1.0 - nu))
        out[1] = math.pi**2 / 4.0
        out[2] = math.pi * math.sqrt(g) / (3.0 * (1.0 - nu)) * (1.0 + nu * (math.log(16.0 / g)
                                                                            - 5.0))
        out[3] = math.pi**2 / (16.0 * (1.0 - nu) * g)
    else:  # b/a -> 0
        al = math.log(16.0 / g**2)
        c = 3.0 - math.log(4.0)
        out[0] = 2.0 * math.pi / ((al - 2.0 * nu) * g) * (1.0 + c / (al - 2.0 * nu))
        d = (1.0 - nu) * al + 2.0 * nu
        out[1] = 2.0 * math.pi / g * (1.0 + (1.0 - nu) * c / d) / d
        out[2] = 2.0 * math.pi / (3.0 * g**1.5 * ((1.0 - nu) * al - 2.0 + 4.0 * nu))
        out[3] = 1.0
    return out


def kalker_coefficients(a_over_b: float, nu: float) -> tuple[float, float, float, float]:
    """Kalker's coefficients C11, C22, C23, C33 for the ellipse ratio a/b and Poisson's ratio.

    Parameters
    ----------
    a_over_b : float
        Ratio of the semi-axis along the rolling direction to the lateral one [-], > 0.
    nu : float
        Poisson's ratio [-], 0 <= nu <= 0.5.

    Returns
    -------
    (C11, C22, C23, C33) : tuple of float
        Dimensionless coefficients [-].
    """
    if not a_over_b > 0.0:
        raise ValueError(f"a/b must be > 0, got {a_over_b}")
    if not 0.0 <= nu <= 0.5:
        raise ValueError(f"Poisson's ratio must be in 0..0.5, got {nu}")
    return kalker_coefficients_kernel(float(a_over_b), float(nu), KALKER_TABLE)
