"""S1002 wheel profile from its piecewise analytic definition (EN 13715, UIC 510-2).

Symbols
-------
=======  =====================================================================  ====
symbol   meaning                                                                unit
=======  =====================================================================  ====
S        lateral coordinate from the tape circle, positive towards the field     mm
         side (flange at S < 0); the standard's variable
F        radius increase over the tape circle (profile height, 28 mm at the      mm
         flange tip)
s, F_m   the same in metres (module API)                                         m
=======  =====================================================================  ====

The profile consists of eight sections, from the field side (A) to the flange back (H): a 1:15
cone (A), two polynomials (B, C) and five circular arcs or lines (D..H), with the coefficients of
the standard (as published in EN 13715:2006 Annex C and reproduced in many wheel-rail codes,
e.g. the DLR formulation by H. Netter). Defined for -70 mm <= S <= +60 mm; the flange back is at
S = -70 mm, the tape circle at S = 0.

References
----------
EN 13715:2006+A1:2010, Railway applications - Wheelsets and bogies - Wheels - Tread profile.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["S1002_S_MAX", "S1002_S_MIN", "s1002_height", "s1002_profile_points"]

FloatArray = npt.NDArray[np.float64]

S1002_S_MIN = -70.0e-3  # flange back [m]
S1002_S_MAX = 60.0e-3  # field-side end of the definition [m]

# section bounds (mm), from the flange back to the field side: H G F E D C B A
_BOUNDS = (-70.0, -62.764705882, -49.662510381, -39.764473993, -38.426669071, -35.0, -26.0,
           32.15796, 60.0)
# section A: F = AA - BA S
_AA, _BA = 1.364323640, 0.066666667
# section B: F = -BB S + CB S^2 - DB S^3 + EB S^4 - FB S^5 + GB S^6 - HB S^7 + IB S^8
_B = (0.0, -3.358537058e-02, 1.565681624e-03, -2.810427944e-05, 5.844240864e-08,
      -1.562379023e-08, 5.309217349e-15, -5.957839843e-12, 2.646656573e-13)
# section C: F = -(AC + BC S + CC S^2 + ... + HC S^7)
_C = (-4.320221063e+03, -1.038384026e+03, -1.065501873e+02, -6.051367875, -2.054332446e-01,
      -4.169739389e-03, -4.687195829e-05, -2.252755540e-07)
# section D: F = AD - sqrt(BD^2 - (S + CD)^2)
_AD, _BD, _CD = 16.446, 13.0, 26.210665
# section E: F = -AE - BE S
_AE, _BE = 93.576667419, 2.747477419
# sections F, G, H: F = A + sqrt(B^2 - (S + C)^2)
_AF, _BF, _CF = 8.834924130, 20.0, 58.558326413
_AG, _BG, _CG = 16.0, 12.0, 55.0
_AH, _BH, _CH = 9.519259302, 20.5, 49.5


def _poly(c: tuple[float, ...], S: FloatArray) -> FloatArray:
    out = np.zeros_like(S)
    for k in range(len(c) - 1, -1, -1):
        out = out * S + c[k]
    return out


def _arc(A: float, B: float, C: float, S: FloatArray, sign: float) -> FloatArray:
    return A + sign * np.sqrt(np.maximum(B * B - (S + C) ** 2, 0.0))


def s1002_height(s: float | FloatArray) -> FloatArray:
    """Radius increase F of the S1002 profile over the tape circle.

    Parameters
    ----------
    s : float or ndarray
        Lateral coordinate from the tape circle, positive towards the field side [m];
        valid in [-0.070, 0.060].

    Returns
    -------
    ndarray
        Radius increase F(s) [m] (0 at the tape circle, 0.028 at the flange tip).
    """
    S = np.atleast_1d(np.asarray(s, dtype=float)) * 1e3
    b = _BOUNDS
    conds = [S < b[1], S < b[2], S < b[3], S < b[4], S < b[5], S < b[6], S < b[7]]
    vals = [
        _arc(_AH, _BH, _CH, S, +1.0),
        _arc(_AG, _BG, _CG, S, +1.0),
        _arc(_AF, _BF, _CF, S, +1.0),
        -_AE - _BE * S,
        _arc(_AD, _BD, _CD, S, -1.0),
        _poly(_C, S),
        _poly(_B, S),
    ]
    F = np.select(conds, vals, default=_AA - _BA * S)
    return F * 1e-3


def s1002_profile_points(ds: float = 0.1e-3) -> tuple[FloatArray, FloatArray]:
    """Points of the S1002 profile on a uniform grid, including every section bound.

    Parameters
    ----------
    ds : float
        Maximum spacing of the points [m].

    Returns
    -------
    (s, F) : tuple of ndarray
        Lateral coordinate (field side positive) [m] and radius increase [m].
    """
    n = int(np.ceil((S1002_S_MAX - S1002_S_MIN) / ds)) + 1
    s = np.linspace(S1002_S_MIN, S1002_S_MAX, n)
    s = np.unique(np.concatenate([s, np.array(_BOUNDS) * 1e-3]))
    return s, s1002_height(s)
