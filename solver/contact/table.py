"""Tabular rigid contact search for a wheelset on a track, its disk cache and run-time evaluation.

Frames and signs
----------------
Track frame: y left, z up, origin on the centre line at the level of the rail tops (both rails'
highest points at z = 0). Wheelset state relative to the track: lateral displacement y (left
positive), height z of the wheelset centre above r0 (z = 0: axle r0 above the rail-top plane) and
roll (positive about x, raises the left wheel). Sides: 0 = left, 1 = right (looking in the
direction of travel); patches: 0 = tread, 1 = flange (max two per wheel).

Symbols
-------
===========  =============================================================================  =====
symbol       meaning                                                                        unit
===========  =============================================================================  =====
y            wheelset lateral displacement relative to the track (table grid)               m
z_rigid      wheelset height at rigid contact (both wheels touching; past a fold: one)      m
phi_rigid    wheelset roll at rigid contact (past a fold: continued, see Method)            rad
g            vertical gap of a patch at the rigid position (0 for the patch in contact)     m
gamma        contact angle in the wheelset y-z plane: the normal rail->wheel is             rad
             (-sin g, cos g) on the left and (+sin g, cos g) on the right wheel;
             gamma = atan(-dF/ds) of the wheel profile at the contact point
r            rolling radius r0 + F(s_c)                                                     m
y_c          lateral contact position on the wheelset (wheelset coordinates, left +)       m
A, B         Hertz curvature sums along x (cos(gamma)/(2 r)) and the profile (kappa_w +     1/m
             kappa_r)/2, kappa convex positive (B clamped to >= A/50, see Notes)
K_H          Hertz constant, N = K_H delta^1.5                                             N/m^1.5
alpha_a/_b   semi-axes per load^(1/3): a = alpha_a N^(1/3)                                 m/N^(1/3)
c11..c33     Kalker's coefficients at a/b = alpha_a/alpha_b and nu                          -
===========  =============================================================================  =====

Method
------
For y = 0, dy, 2 dy, ... the roll phi at which the smallest vertical distance between wheel and
rail is the same on both sides is followed by continuation (Brent's method in a bracket around
the secant prediction, on the branch where that difference rises with phi); the wheelset is
then lowered until it touches (z_rigid). The branch is kinematically regular while
2 b > r (tan g_L + tan g_R) (b: lateral contact positions, r: rolling radius): the contact
normals meet above axle height. On the 70 deg flank of a narrow-gauge pair (narrow_1067,
y = 7.0 mm) it ends in a fold: the rigid wheelset with free roll would snap through to another
branch (about +5 mrad, +3 mm). No rigid position continuous in y exists there, so past a fold
the reference roll phi_rigid continues with the branch's mean slope of its last points and only
the flanging wheel touches (the other has a gap g > 0); z_rigid and phi_rigid stay continuous
and the flanging wheel meets the flank as a wall of its contact angle. (Before contact table
3 a global Brent bracket picked another root past the fold: a jump of 3 mm and 5 mrad.)

The vertical gap along the wheel profile is then searched for local minima (profiles
resampled at 0.02 mm from a cubic spline of the points, minima refined by a parabola). The wheel
profile is split where its angle first exceeds 0.2 rad going from the tape circle towards the
flange (S1002: s = -23.9 mm, inside the zone the contact jumps over on UIC60 1:40): a minimum on
the flange side of that point is the flange patch, otherwise the tread patch; in each class the
lowest minimum is kept. Limitation: a contact point that slides continuously across the split
changes slot between two grid points, and the linear interpolation then sees both slots absent
within that one grid step (no force for |y - y_j| < 0.05 mm); no such crossing occurs for the
shipped pairs (checked in tests). A patch that stops being a minimum (it merges with the
neighbouring maximum of the gap curve) is continued from its last point: first along the
shoulder it leaves (the point of locally smallest |dg/ds| within 1 mm; at the merge it is the
minimum itself, so the gap is continuous) while that stays within 0.5 mm of the wheel's
contact, then with a gap growing by 0.2 per metre of y up to 1 mm; only beyond that is it
absent (gap :data:`G_ABSENT`, 1 m, never active; geometry of the nearest grid point with a
patch). ``patch["exists"]`` marks the true minima. The right side is the mirror of the left
one (y -> -y, roll -> -roll), so a pair of mirrored profiles gives an exactly mirrored table.

Run time (elastic contact from the rigid table, small angles)
-------------------------------------------------------------
    delta_v = (z_rigid(y) + phi_rigid(y) y_c) - (z + roll y_c) - g(y)
    delta   = max(delta_v cos(gamma) +- sin(gamma) r (roll - phi_rigid(y)), 0)   (+ left)
    N = K_H delta^1.5,  a, b = alpha_a,b N^(1/3)

delta is the normal interpenetration at the patch when the wheelset is moved from its reference
position (same y) by dz and droll: the wheel point (y_c, -r) moves by dZ = dz + y_c droll and
dY = r droll, and the approach along the normal (-+ sin g, cos g) is cos(g) dZ -+ sin(g) dY
(the lateral term matters on the flange: r tan(g) ~ 1.2 m against y_c ~ 0.5 m at 70 deg).
The contact point is kept where the search put it (its shift with the penetration is
neglected, O(delta) on the location). Quantities are linearly interpolated in y; outside the
grid y is clamped to its ends. At fixed z and roll the flange penetration grows with
sin(gamma) per unit y (checked in tests).

Notes
-----
* No roll dimension is tabulated: the roll enters to first order through delta (linear in
  roll - phi_rigid(y)); the contact geometry is that of the reference position at the same y.
  gamma is measured in the wheelset frame (the wheel profile angle), so the normal rotates with
  the wheelset; the track-frame angle is gamma + roll (left) and gamma - roll (right).
* B <= 0 (conformal flange-root contact) has no Hertz solution; B is clamped to >= A/50 there
  (never reached by the shipped pairs' true minima, whose B/A lies in 0.26..163; continued
  patches on a shoulder can reach it). Flange patches reach a/b ~ 24, beyond Kalker's table:
  see kalker.py (asymptotic continuation).
* True minima appear or vanish between grid points only where their gap is >= 0.09 mm (checked
  in tests); with the continuation their gap stays continuous there.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from numba import njit
from scipy.optimize import brentq

from ..errors import RailvizError
from .hertz import contact_modulus, hertz_constants
from .kalker import kalker_coefficients
from .profiles import Profile, SampledProfile, read_profile

__all__ = [
    "CODE_VERSION",
    "G_ABSENT",
    "OUT_FIELDS",
    "PATCH_FIELDS",
    "ContactArrays",
    "ContactPatches",
    "ContactTable",
    "build_contact_table",
    "cache_dir",
    "contact_kernel",
    "load_contact_table",
    "wheelset_contact",
]

FloatArray = npt.NDArray[np.float64]

#: bump when the table computation changes (part of the cache key)
CODE_VERSION = "contact-table-4"
#: gap given to a patch that does not exist at a grid point [m]
G_ABSENT = 1.0
GAMMA_FLANGE = 0.2  # wheel profile angle that starts the flange region [rad]
B_OVER_A_MIN = 0.02
ROLL_W0 = 1e-4  # first half-width of the roll bracket around the predicted root [rad]
ROLL_W_MAX = 1.6e-3  # largest half-width (and largest step off the prediction) [rad]
ROLL_BLEND = 5  # points of a rigid branch whose mean slope continues it past a fold [-]
GHOST_WINDOW = 1.0e-3  # search half-width around the last position of a vanished patch [m]
GHOST_G_MAX = 0.5e-3  # a ghost is followed while its gap stays below this [m]
GHOST_STEP = 0.05e-3  # largest change of a ghost's gap between grid points [m]
GHOST_SLOPE = 0.2  # then its gap grows with this slope per metre of y [-]
GHOST_EXT_MAX = 1.0e-3  # ... up to this gap, beyond which the patch is absent [m]

#: layout of the last axis of ``ContactArrays.P`` (per grid point, side, patch)
PATCH_FIELDS = ("g", "gamma", "r", "y_c", "K_H", "alpha_a", "alpha_b", "c11", "c22", "c23",
                "c33")
#: layout of the last axis of the ``out`` array of :func:`contact_kernel`
OUT_FIELDS = ("active", "delta", "N", "gamma", "r", "y_c", "a", "b", "c11", "c22", "c23", "c33",
              "dN_ddelta_v", "dN_dy", "dN_droll")
_P = {k: i for i, k in enumerate(PATCH_FIELDS)}
_O = {k: i for i, k in enumerate(OUT_FIELDS)}


class ContactArrays(NamedTuple):
    """Plain arrays of a contact table for compiled code (:func:`contact_kernel`).

    Attributes
    ----------
    y0 : float
        First grid point [m].
    dy : float
        Grid step [m].
    z_rigid : ndarray, shape (n,)
        Rigid-contact wheelset height [m].
    phi_rigid : ndarray, shape (n,)
        Rigid-contact wheelset roll [rad].
    P : ndarray, shape (n, 2, 2, len(PATCH_FIELDS))
        Patch data per grid point, side, patch; fields :data:`PATCH_FIELDS` (SI units).
    """

    y0: float
    dy: float
    z_rigid: FloatArray
    phi_rigid: FloatArray
    P: FloatArray


@dataclass(frozen=True)
class ContactTable:
    """Rigid contact geometry of a wheelset against its lateral displacement y, with materials.

    Attributes
    ----------
    y : ndarray, shape (n,)
        Grid of lateral displacements [m].
    z_rigid, phi_rigid : ndarray, shape (n,)
        Rigid-contact height [m] and roll [rad].
    patch : dict of ndarray, shape (n, 2, 2)
        Per side and patch: ``exists`` (bool), ``g`` [m], ``gamma`` [rad], ``r`` [m], ``y_c`` [m],
        ``s_w`` (wheel profile coordinate) [m], ``y_r`` (track lateral position of the contact
        on the rail) [m], ``A``, ``B`` [1/m], ``K_H`` [N/m^1.5], ``alpha_a``, ``alpha_b``
        [m/N^(1/3)], ``c11``, ``c22``, ``c23``, ``c33`` [-].
    r0 : float
        Nominal rolling radius [m].
    gauge, flange_back : float
        Track gauge and wheelset flange-back distance [m].
    E, nu, G : float
        Young's modulus [Pa], Poisson's ratio [-], shear modulus [Pa].
    key : str
        Cache key (hash of all inputs).
    meta : dict
        Names and set-up values for reports.
    """

    y: FloatArray
    z_rigid: FloatArray
    phi_rigid: FloatArray
    patch: dict[str, np.ndarray]
    r0: float
    gauge: float
    flange_back: float
    E: float
    nu: float
    key: str
    meta: dict = field(default_factory=dict)

    @property
    def G(self) -> float:
        """Shear modulus E/(2(1+nu)) [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def E_star(self) -> float:
        """Contact modulus E/(2(1-nu^2)) [Pa]."""
        return contact_modulus(self.E, self.nu)

    @property
    def arrays(self) -> ContactArrays:
        """The plain arrays for :func:`contact_kernel` (built once, then cached)."""
        cached = self.meta.get("_arrays")
        if cached is None:
            P = np.stack([self.patch[k] for k in PATCH_FIELDS], axis=-1).astype(np.float64)
            cached = ContactArrays(float(self.y[0]), float(self.y[1] - self.y[0]),
                                   np.ascontiguousarray(self.z_rigid),
                                   np.ascontiguousarray(self.phi_rigid), np.ascontiguousarray(P))
            self.meta["_arrays"] = cached
        return cached

    def delta_r(self) -> FloatArray:
        """Rolling-radius difference r_left - r_right of the patch in contact [m] vs y."""
        return self.rolling_radius(0) - self.rolling_radius(1)

    def contact_patch_index(self, side: int) -> np.ndarray:
        """Index of the patch in rigid contact (gap 0) on ``side`` [-] vs y (the lower gap)."""
        return np.argmin(self.patch["g"][:, side, :], axis=1)

    def rolling_radius(self, side: int) -> FloatArray:
        """Rolling radius of the patch in rigid contact on ``side`` [m] vs y."""
        k = self.contact_patch_index(side)
        return self.patch["r"][np.arange(self.y.size), side, k]

    def contact_angle(self, side: int) -> FloatArray:
        """Contact angle of the patch in rigid contact on ``side`` [rad] vs y."""
        k = self.contact_patch_index(side)
        return self.patch["gamma"][np.arange(self.y.size), side, k]


@dataclass(frozen=True)
class ContactPatches:
    """Elastic contact of one wheelset state; arrays of shape (2, 2) [side, patch].

    Attributes
    ----------
    active : ndarray of bool
        Patch in contact (delta > 0).
    delta : ndarray
        Normal penetration [m].
    N : ndarray
        Normal force [N].
    gamma : ndarray
        Contact angle [rad] (sign convention in the module docstring).
    r : ndarray
        Rolling radius [m].
    y_c : ndarray
        Lateral contact position on the wheelset [m].
    a, b : ndarray
        Semi-axes, a longitudinal [m].
    c11, c22, c23, c33 : ndarray
        Kalker's coefficients [-].
    dN_ddelta_v : ndarray
        Derivative of N with respect to the vertical interpenetration delta_v [N/m].
    dN_dy : ndarray
        Derivative of N with respect to y at fixed z and roll [N/m].
    """

    active: np.ndarray
    delta: FloatArray
    N: FloatArray
    gamma: FloatArray
    r: FloatArray
    y_c: FloatArray
    a: FloatArray
    b: FloatArray
    c11: FloatArray
    c22: FloatArray
    c23: FloatArray
    c33: FloatArray
    dN_ddelta_v: FloatArray
    dN_dy: FloatArray
    dN_droll: FloatArray


# --------------------------------------------------------------------------- run time (compiled)


@njit(cache=True)
def contact_kernel(arrays: ContactArrays, y: float, z: float, roll: float,
                   out: np.ndarray) -> None:
    """Elastic contact of one wheelset from its table (compiled).

    Parameters
    ----------
    arrays : ContactArrays
        ``table.arrays``.
    y : float
        Wheelset lateral displacement relative to the track [m].
    z : float
        Wheelset height above r0 [m].
    roll : float
        Wheelset roll relative to the track [rad].
    out : ndarray, shape (2, 2, len(OUT_FIELDS)), float64
        Written: out[side, patch, k] with k in :data:`OUT_FIELDS` order: 0 active (1.0/0.0),
        1 delta [m], 2 N [N], 3 gamma [rad], 4 r [m], 5 y_c [m], 6 a [m], 7 b [m], 8 c11,
        9 c22, 10 c23, 11 c33 [-], 12 dN/d(delta_v) [N/m], 13 dN/dy at fixed z and roll [N/m]
        (exact derivative of the interpolated N inside the grid cell), 14 dN/droll at fixed y
        and z [N/rad]; all three 0 when inactive. dN/dz = -out[12].
    """
    n = arrays.z_rigid.shape[0]
    u = (y - arrays.y0) / arrays.dy
    if u < 0.0:
        u = 0.0
    if u > n - 1.0:
        u = n - 1.0
    i = int(u)
    if i > n - 2:
        i = n - 2
    w = u - i
    P = arrays.P
    zr = (1.0 - w) * arrays.z_rigid[i] + w * arrays.z_rigid[i + 1]
    pr = (1.0 - w) * arrays.phi_rigid[i] + w * arrays.phi_rigid[i + 1]
    dzr = (arrays.z_rigid[i + 1] - arrays.z_rigid[i]) / arrays.dy
    dpr = (arrays.phi_rigid[i + 1] - arrays.phi_rigid[i]) / arrays.dy
    for side in range(2):
        sgn = 1.0 if side == 0 else -1.0
        for p in range(2):
            g = (1.0 - w) * P[i, side, p, 0] + w * P[i + 1, side, p, 0]
            gam = (1.0 - w) * P[i, side, p, 1] + w * P[i + 1, side, p, 1]
            r = (1.0 - w) * P[i, side, p, 2] + w * P[i + 1, side, p, 2]
            yc = (1.0 - w) * P[i, side, p, 3] + w * P[i + 1, side, p, 3]
            KH = (1.0 - w) * P[i, side, p, 4] + w * P[i + 1, side, p, 4]
            aa = (1.0 - w) * P[i, side, p, 5] + w * P[i + 1, side, p, 5]
            ab = (1.0 - w) * P[i, side, p, 6] + w * P[i + 1, side, p, 6]
            cg = math.cos(gam)
            sg = sgn * math.sin(gam)
            dv = (zr + pr * yc) - (z + roll * yc) - g
            dyc = (P[i + 1, side, p, 3] - P[i, side, p, 3]) / arrays.dy
            dg = (P[i + 1, side, p, 0] - P[i, side, p, 0]) / arrays.dy
            d = dv * cg + sg * r * (roll - pr)
            o = out[side, p]
            o[3] = gam
            o[4] = r
            o[5] = yc
            for k in range(4):
                o[8 + k] = (1.0 - w) * P[i, side, p, 7 + k] + w * P[i + 1, side, p, 7 + k]
            if d > 0.0:
                sd = math.sqrt(d)
                N = KH * d * sd
                c = N ** (1.0 / 3.0)
                o[0] = 1.0
                o[1] = d
                o[2] = N
                o[6] = aa * c
                o[7] = ab * c
                o[12] = 1.5 * KH * sd * cg
                o[14] = 1.5 * KH * sd * (sg * r - cg * yc)
                ddv = dzr + dpr * yc + (pr - roll) * dyc - dg
                dgam = (P[i + 1, side, p, 1] - P[i, side, p, 1]) / arrays.dy
                dKH = (P[i + 1, side, p, 4] - P[i, side, p, 4]) / arrays.dy
                dr = (P[i + 1, side, p, 2] - P[i, side, p, 2]) / arrays.dy
                dlat = sgn * ((math.cos(gam) * dgam * r + math.sin(gam) * dr) * (roll - pr)
                              - math.sin(gam) * r * dpr)
                o[13] = dKH * d * sd + 1.5 * KH * sd * (ddv * cg - dv * math.sin(gam) * dgam
                                                       + dlat)
            else:
                o[0] = 0.0
                o[1] = 0.0
                o[2] = 0.0
                o[6] = 0.0
                o[7] = 0.0
                o[12] = 0.0
                o[13] = 0.0
                o[14] = 0.0


def wheelset_contact(table: ContactTable, y: float, z: float, roll: float) -> ContactPatches:
    """Elastic contact of a wheelset state (Python API over :func:`contact_kernel`).

    Parameters
    ----------
    table : ContactTable
        The contact table of the wheelset.
    y : float
        Lateral displacement relative to the track [m].
    z : float
        Height of the wheelset centre above r0 [m].
    roll : float
        Roll relative to the track [rad] (positive raises the left wheel).

    Returns
    -------
    ContactPatches
        Arrays of shape (2, 2) [side, patch].
    """
    out = np.zeros((2, 2, len(OUT_FIELDS)))
    contact_kernel(table.arrays, float(y), float(z), float(roll), out)
    kw = {k: out[:, :, i].copy() for i, k in enumerate(OUT_FIELDS)}
    kw["active"] = kw["active"] > 0.5
    return ContactPatches(**kw)


# --------------------------------------------------------------------------- table construction


@dataclass(frozen=True)
class _Side:
    """Left wheel and left rail placed in the track frame (right side = mirror)."""

    wheel: SampledProfile
    rail: SampledProfile
    y_tc: float  # lateral position of the tape circle on the wheelset [m]
    e_r: float  # track lateral position of the rail profile origin [m]
    h_top: float  # rail top height in its own frame [m]
    r0: float
    s_split: float  # wheel coordinate where the flange region begins [m]

    def gap(self, y: float, z: float, phi: float) -> tuple[FloatArray, FloatArray]:
        """Vertical gap along the wheel samples and their track lateral positions."""
        w = self.wheel
        yw = self.y_tc + w.s
        zw = -(self.r0 + w.h)
        c, s = math.cos(phi), math.sin(phi)
        Y = y + yw * c - zw * s
        Z = self.r0 + z + yw * s + zw * c
        ys = self.e_r + self.rail.s
        zr = np.interp(Y, ys, self.rail.h - self.h_top, left=np.nan, right=np.nan)
        g = Z - zr
        g[np.isnan(g)] = np.inf
        return g, Y

    def min_gap(self, y: float, phi: float) -> float:
        g, _ = self.gap(y, 0.0, phi)
        i = int(np.argmin(g))
        return _parabola(g, i)[1]


def _parabola(g: FloatArray, i: int) -> tuple[float, float]:
    """Offset t in samples and value of the parabola through g[i-1], g[i], g[i+1]."""
    if i <= 0 or i >= g.size - 1 or not np.isfinite(g[i - 1]) or not np.isfinite(g[i + 1]):
        return 0.0, float(g[i])
    gm, g0, gp = g[i - 1], g[i], g[i + 1]
    den = gm - 2.0 * g0 + gp
    if den <= 0.0:
        return 0.0, float(g0)
    t = 0.5 * (gm - gp) / den
    t = min(max(t, -0.5), 0.5)
    return t, float(g0 - 0.25 * (gm - gp) * t)


def _local_minima(g: FloatArray, tol: float = 1e-7) -> list[int]:
    """Indices of the significant interior local minima of g (plateaus once; shallow dips that a
    hump of less than ``tol`` [m] separates from a lower minimum are merged into it)."""
    fin = np.isfinite(g)
    gg = np.where(fin, g, 1e300)  # finite stand-in: no inf - inf in diff
    d = np.diff(gg)
    cand = np.where((d[:-1] < 0) & (d[1:] >= 0))[0] + 1
    cand = [int(i) for i in cand if fin[i - 1] and fin[i] and fin[i + 1]]
    cand.sort(key=lambda i: gg[i])
    accepted: list[int] = []
    for i in cand:
        ok = True
        for j in accepted:
            lo, hi = (i, j) if i < j else (j, i)
            if np.max(gg[lo:hi + 1]) < gg[i] + tol:
                ok = False
                break
        if ok:
            accepted.append(i)
    return accepted


def _roll_f(side: _Side, y: float, phi: float) -> float:
    """Difference of the smallest vertical gaps left - right at roll phi [m]."""
    return side.min_gap(y, phi) - side.min_gap(-y, -phi)


def _track_root(side: _Side, y: float, p: float) -> float | None:
    """Root of f(phi) = min_gap_left - min_gap_right near the prediction p on a branch where f
    rises with phi (the kinematically regular branches); None if there is none within 1 mrad."""
    w = ROLL_W0
    while w <= ROLL_W_MAX:
        a, b = p - w, p + w
        fa, fb = _roll_f(side, y, a), _roll_f(side, y, b)
        if fa < 0.0 < fb:
            r = float(brentq(lambda x: _roll_f(side, y, x), a, b, xtol=1e-13, rtol=1e-13,
                             maxiter=200))
            e = 1e-7
            if _roll_f(side, y, r + e) > _roll_f(side, y, r - e) and abs(r - p) <= ROLL_W_MAX:
                return r
            return None
        w *= 2.0
    return None


def _rigid_rolls(side: _Side, y: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """Reference roll on the grid y = 0, dy, 2 dy, ... [rad] and the mask of its points on the
    rigid branch (both wheels touching).

    The branch starting at phi(0) = 0 is followed by continuation (root near the secant
    prediction). It can end in a fold, where the constraint Jacobian is singular: the two
    contact normals meet at axle height, 2 b = r (tan g_L + tan g_R) (reached on the 70 deg
    flank when the gauge is narrow: narrow_1067 at y = 7.0 mm). Past the fold the rigid
    wheelset with free roll snaps through to another branch (about 5 mrad more roll and 3 mm
    higher); no continuous rigid solution exists. The reference roll is then continued
    linearly with the mean slope of the last ``ROLL_BLEND`` points of the branch and only the
    flanging wheel touches (the other wheel has a gap): the elastic wheelset keeps the roll it
    had and meets the flank as a wall of its contact angle."""
    n = y.size
    phi = np.zeros(n)
    rigid = np.ones(n, dtype=bool)
    for j in range(1, n):
        p = 2.0 * phi[j - 1] - phi[j - 2] if j >= 2 else phi[j - 1]
        r = _track_root(side, y[j], p)
        if r is None:
            k = max(j - 1 - ROLL_BLEND, 0)
            slope = (phi[j - 1] - phi[k]) / (y[j - 1] - y[k]) if j > 1 else 0.0
            phi[j:] = phi[j - 1] + slope * (y[j:] - y[j - 1])
            rigid[j:] = False
            break
        phi[j] = r
    return phi, rigid


def _patches_left(side: _Side, y: float, z: float, phi: float) -> list[dict]:
    """Patches of the left wheel at the rigid position: one dict per class (tread, flange)."""
    g, Y = side.gap(y, z, phi)
    w = side.wheel
    best: list[dict | None] = [None, None]
    mins = _local_minima(g)
    if not mins:
        i = int(np.argmin(g))
        mins = [i]
    for i in mins:
        t, gmin = _parabola(g, i)
        lo, hi = max(i - 1, 0), min(i + 1, w.s.size - 1)
        s_c = float(w.s[i] + t * (w.s[hi] - w.s[lo]) / max(hi - lo, 1))
        k = 1 if s_c < side.s_split else 0
        if best[k] is not None and best[k]["g"] <= gmin:
            continue
        best[k] = _patch_at(side, s_c, max(gmin, 0.0), Y)
    return best  # type: ignore[return-value]


def _patch_at(side: _Side, s_c: float, g: float, Y: FloatArray) -> dict:
    """Geometry of a patch at wheel coordinate s_c with gap g (Y: track positions of the
    wheel samples)."""
    w, ra = side.wheel, side.rail
    gamma = math.atan(-float(np.interp(s_c, w.s, w.slope)))
    F = float(np.interp(s_c, w.s, w.h))
    Yc = float(np.interp(s_c, w.s, Y))
    kr = float(np.interp(Yc - side.e_r, ra.s, ra.kappa))
    kw = float(np.interp(s_c, w.s, w.kappa))
    return {"g": g, "gamma": gamma, "r": side.r0 + F, "y_c": side.y_tc + s_c, "s_w": s_c,
            "y_r": Yc, "kappa_w": kw, "kappa_r": kr}


def _ghost(side: _Side, y: float, z: float, phi: float, p: int, s_prev: float) -> dict | None:
    """Continuation of a vanished patch of class p near wheel coordinate s_prev: the point of
    the gap curve where |dg/ds| is locally smallest (the shoulder left when a gap minimum
    merges with its neighbouring maximum; at the merge it is the minimum itself, so the gap
    continues continuously). None if that point is not inside the search window."""
    g, Y = side.gap(y, z, phi)
    s = side.wheel.s
    cls = s < side.s_split if p == 1 else s >= side.s_split
    idx = np.flatnonzero(cls & (np.abs(s - s_prev) <= GHOST_WINDOW) & np.isfinite(g))
    if idx.size < 5:
        return None
    a = np.abs(np.gradient(g[idx]))
    m = int(np.argmin(a))
    if m == 0 or m == idx.size - 1:
        return None
    i = int(idx[m])
    return _patch_at(side, float(s[i]), float(g[i]), Y)


def _continue_vanished(side: _Side, raw: dict[str, np.ndarray], y: FloatArray,
                       z_rigid: FloatArray, phi_rigid: FloatArray) -> np.ndarray:
    """Give the left wheel's absent patch points next to existing ones a continuous gap: the
    ghost of :func:`_ghost` while its gap is below GHOST_G_MAX, then a gap growing linearly
    with slope GHOST_SLOPE from the last value. Returns the mask of points given geometry."""
    n = y.size
    filled = np.zeros((n, 2), dtype=bool)
    for p in range(2):
        ex = np.isfinite(raw["g"][:, 0, p])
        if ex.all() or not ex.any():
            continue
        i = 0
        while i < n:
            if ex[i]:
                i += 1
                continue
            a = i
            while i < n and not ex[i]:
                i += 1
            b = i - 1  # absent run a..b
            mid = 0.5 * (a + b)
            seqs = []
            if a > 0:
                seqs.append((a - 1, [k for k in range(a, b + 1) if b + 1 >= n or k <= mid]))
            if b < n - 1:
                seqs.append((b + 1, [k for k in range(b, a - 1, -1) if a == 0 or k > mid]))
            for j0, seq in seqs:
                s_prev, g_last, y_last, alive = raw["s_w"][j0, 0, p], raw["g"][j0, 0, p], y[j0], True
                for k in seq:
                    gh = _ghost(side, y[k], z_rigid[k], phi_rigid[k], p, s_prev) if alive else None
                    g_other = np.nanmin(raw["g"][k, 0, :])  # the patch of the wheel in contact
                    if (gh is not None and gh["g"] - g_other <= GHOST_G_MAX
                            and abs(gh["g"] - g_last) <= GHOST_STEP):
                        for q, v in gh.items():
                            raw[q][k, 0, p] = v
                        s_prev, g_last, y_last = gh["s_w"], gh["g"], y[k]
                        filled[k, p] = True
                    else:
                        alive = False
                        g_ext = g_last + GHOST_SLOPE * abs(y[k] - y_last)
                        if g_ext > GHOST_EXT_MAX:
                            break  # absent from here on (G_ABSENT): never loaded this far
                        raw["g"][k, 0, p] = g_ext
    return filled


def _placement(wheel: SampledProfile, rail: SampledProfile, gauge: float, flange_back: float,
               back_to_tape: float, gauge_depth: float, r0: float) -> _Side:
    h_top = float(rail.h.max())
    above = rail.h >= h_top - gauge_depth
    s_g = float(rail.s[above].min())
    e_r = gauge / 2.0 - s_g
    y_tc = flange_back / 2.0 + back_to_tape
    steep = (wheel.s < 0.0) & (np.arctan(-wheel.slope) > GAMMA_FLANGE)
    s_split = float(wheel.s[steep].max()) if steep.any() else -np.inf
    return _Side(wheel, rail, y_tc, e_r, h_top, r0, s_split)


def _hash_inputs(wheel: Profile, rail: Profile, numbers: dict[str, float]) -> str:
    m = hashlib.sha256()
    m.update(CODE_VERSION.encode())
    m.update(wheel.digest().encode())
    m.update(rail.digest().encode())
    m.update(json.dumps(numbers, sort_keys=True).encode())
    return m.hexdigest()[:32]


def build_contact_table(wheel: Profile, rail: Profile, gauge: float, flange_back: float,
                        r0: float, rail_cant: float = 0.0, *, y_max: float = 0.012,
                        dy: float = 0.05e-3, back_to_tape: float = 0.070,
                        gauge_depth: float = 0.014, E: float = 2.1e11, nu: float = 0.28,
                        ds: float = 0.02e-3) -> ContactTable:
    """Compute a contact table (no cache; see :func:`load_contact_table`).

    Parameters
    ----------
    wheel, rail : Profile
        Wheel and rail profiles (module :mod:`profiles` convention).
    gauge : float
        Track gauge, measured ``gauge_depth`` below the rail top [m].
    flange_back : float
        Flange-back distance of the wheelset [m].
    r0 : float
        Nominal rolling radius at the tape circle [m].
    rail_cant : float
        Inclination applied to the rail profile (0.025 for 1:40; 0 takes the file as drawn) [-].
    y_max : float
        Grid covers -y_max..y_max [m].
    dy : float
        Grid step [m], <= 0.05e-3.
    back_to_tape : float
        Distance from the flange back to the tape circle [m] (70 mm for S1002).
    gauge_depth : float
        Depth of the gauge measuring line below the rail top [m].
    E : float
        Young's modulus [Pa].
    nu : float
        Poisson's ratio [-].
    ds : float
        Resampling step of the profiles [m].

    Returns
    -------
    ContactTable
    """
    numbers = dict(gauge=gauge, flange_back=flange_back, r0=r0, rail_cant=rail_cant, y_max=y_max,
                   dy=dy, back_to_tape=back_to_tape, gauge_depth=gauge_depth, E=E, nu=nu, ds=ds)
    for k, v in numbers.items():
        if not math.isfinite(v):
            raise RailvizError(f"contact table: {k} must be finite, got {v}")
    if not 0.5 <= gauge <= 2.0:
        raise RailvizError(f"contact table: gauge {gauge:g} m outside 0.5..2.0 m")
    if not 0.3 <= flange_back < gauge:
        raise RailvizError(f"contact table: flange-back distance {flange_back:g} m must be in "
                           f"0.3 m..gauge ({gauge:g} m)")
    if not 0.1 <= r0 <= 1.0:
        raise RailvizError(f"contact table: r0 {r0:g} m outside 0.1..1.0 m")
    if not abs(rail_cant) <= 0.1:
        raise RailvizError(f"contact table: rail cant {rail_cant:g} outside -0.1..0.1")
    if not 0.0 < dy <= 0.05e-3 + 1e-12:
        raise RailvizError(f"contact table: grid step {dy:g} m must be in 0..5e-5 m")
    key = _hash_inputs(wheel, rail, numbers)
    sw = SampledProfile(wheel, ds)
    sr = SampledProfile(rail.canted(rail_cant), ds)
    side = _placement(sw, sr, gauge, flange_back, back_to_tape, gauge_depth, r0)
    n_half = int(round(y_max / dy))
    y = np.arange(-n_half, n_half + 1) * dy
    n = y.size
    names = ("g", "gamma", "r", "y_c", "s_w", "y_r", "kappa_w", "kappa_r")
    raw = {k: np.full((n, 2, 2), np.nan) for k in names}
    z_rigid = np.empty(n)
    phi_rigid = np.empty(n)
    phi_pos, rigid_pos = _rigid_rolls(side, y[n_half:])
    rigid = np.concatenate([rigid_pos[:0:-1], rigid_pos])
    for j in range(n_half, n):  # y >= 0; y < 0 by mirror
        phi = phi_pos[j - n_half]
        z = -min(side.min_gap(y[j], phi), side.min_gap(-y[j], -phi))
        for jj, yy, pp in ((j, y[j], phi), (n - 1 - j, -y[j], -phi)):
            z_rigid[jj] = z
            phi_rigid[jj] = pp
            left = _patches_left(side, yy, z, pp)
            right = _patches_left(side, -yy, z, -pp)  # mirror: right wheel of (yy, pp)
            for sd, pl in ((0, left), (1, right)):
                for p in range(2):
                    if pl[p] is not None:
                        for k in names:
                            raw[k][jj, sd, p] = pl[p][k]
    exists = np.isfinite(raw["g"])
    filled = _continue_vanished(side, raw, y, z_rigid, phi_rigid)
    # the right wheel at y is the left wheel at -y mirrored
    for k in names:
        raw[k][:, 1, :] = raw[k][::-1, 0, :]
    filled = np.stack([filled, filled[::-1]], axis=1)
    # the right side was computed in the mirrored frame: its y_c and y_r change sign
    raw["y_c"][:, 1, :] *= -1.0
    raw["y_r"][:, 1, :] *= -1.0
    # the patch in contact has gap 0 (both sides touch at a rigid position; in a roll blend
    # only the lower side does)
    gmin = np.min(np.where(exists, raw["g"], np.inf), axis=2)
    gmin[~rigid] = gmin[~rigid].min(axis=1, keepdims=True)
    raw["g"] = raw["g"] - gmin[:, :, None]
    has_g = np.isfinite(raw["g"])
    _fill_absent(raw, exists | filled)
    raw["g"][~has_g] = G_ABSENT
    patch = _hertz_kalker(raw, E, nu)
    patch["exists"] = exists
    meta = {"wheel": wheel.name, "rail": rail.name, "rail_cant": rail_cant,
            "y_tc": side.y_tc, "e_r": side.e_r, "back_to_tape": back_to_tape,
            "gauge_depth": gauge_depth, "wheel_source": wheel.source,
            "rail_source": rail.source}
    return ContactTable(y=y, z_rigid=z_rigid, phi_rigid=phi_rigid, patch=patch, r0=r0,
                        gauge=gauge, flange_back=flange_back, E=E, nu=nu, key=key, meta=meta)


def _fill_absent(raw: dict[str, np.ndarray], exists: np.ndarray) -> None:
    """Give absent patches the geometry of the nearest grid point where they exist."""
    n = exists.shape[0]
    idx = np.arange(n)
    for sd in range(2):
        for p in range(2):
            ok = exists[:, sd, p]
            if ok.all():
                continue
            for k, arr in raw.items():
                if k == "g":
                    continue
                col = arr[:, sd, p]
                if not ok.any():
                    other = arr[:, sd, 1 - p]
                    col[:] = other
                    continue
                good = idx[ok]
                pos = np.searchsorted(good, idx).clip(1, good.size - 1)
                left, right = good[pos - 1], good[pos]
                near = np.where(np.abs(idx - left) <= np.abs(right - idx), left, right)
                near = np.where(ok, idx, near)
                col[:] = col[near]


def _hertz_kalker(raw: dict[str, np.ndarray], E: float, nu: float) -> dict[str, np.ndarray]:
    E_star = contact_modulus(E, nu)
    A = np.cos(raw["gamma"]) / (2.0 * raw["r"])
    B = 0.5 * (raw["kappa_w"] + raw["kappa_r"])
    B = np.maximum(B, B_OVER_A_MIN * A)
    shape = A.shape
    out = {k: np.empty(shape) for k in ("K_H", "alpha_a", "alpha_b", "c11", "c22", "c23", "c33")}
    memo: dict[tuple[float, float], tuple] = {}
    for ix in np.ndindex(shape):
        key = (float(A[ix]), float(B[ix]))
        res = memo.get(key)
        if res is None:
            aa, ab, KH = hertz_constants(key[0], key[1], E_star)
            res = (KH, aa, ab, *kalker_coefficients(aa / ab, nu))
            memo[key] = res
        for k, v in zip(("K_H", "alpha_a", "alpha_b", "c11", "c22", "c23", "c33"), res,
                        strict=True):
            out[k][ix] = v
    patch = {k: v.copy() for k, v in raw.items()}
    patch["A"] = A
    patch["B"] = B
    patch.update(out)
    return patch


# --------------------------------------------------------------------------- cache


def cache_dir() -> Path:
    """Folder of the contact-table cache: $RAILVIZ_CACHE_DIR, else ~/.cache/railviz/contact."""
    env = os.environ.get("RAILVIZ_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "railviz" / "contact"


def _save(table: ContactTable, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {"y": table.y, "z_rigid": table.z_rigid, "phi_rigid": table.phi_rigid}
    arrays.update({"patch_" + k: v for k, v in table.patch.items()})
    meta = {k: v for k, v in table.meta.items() if not k.startswith("_")}
    header = dict(r0=table.r0, gauge=table.gauge, flange_back=table.flange_back, E=table.E,
                  nu=table.nu, key=table.key, meta=meta)
    arrays["header"] = np.array(json.dumps(header))
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)


def _load(path: Path) -> ContactTable | None:
    try:
        with np.load(path, allow_pickle=False) as d:
            header = json.loads(str(d["header"]))
            patch = {k[6:]: d[k] for k in d.files if k.startswith("patch_")}
            return ContactTable(y=d["y"], z_rigid=d["z_rigid"], phi_rigid=d["phi_rigid"],
                                patch=patch, r0=header["r0"], gauge=header["gauge"],
                                flange_back=header["flange_back"], E=header["E"],
                                nu=header["nu"], key=header["key"], meta=header["meta"])
    except (OSError, ValueError, KeyError):
        return None


def load_contact_table(wheel: Profile | str | Path, rail: Profile | str | Path, gauge: float,
                       flange_back: float,
                       r0: float, rail_cant: float = 0.0, *, use_cache: bool = True,
                       **kwargs: float) -> ContactTable:
    """Contact table of a wheel/rail pair, from the disk cache or computed and cached.

    Parameters
    ----------
    wheel, rail : Profile or path
        Wheel and rail profiles, or their files (``.prw``/``.prr``/``.csv``).
    gauge : float
        Track gauge [m].
    flange_back : float
        Flange-back distance [m].
    r0 : float
        Nominal rolling radius [m].
    rail_cant : float
        Inclination applied to the rail profile [-] (0: as drawn).
    use_cache : bool
        Read and write the cache in :func:`cache_dir` [-].
    **kwargs
        Further arguments of :func:`build_contact_table` (y_max [m], dy [m], back_to_tape [m],
        gauge_depth [m], E [Pa], nu [-], ds [m]).

    Returns
    -------
    ContactTable
    """
    if isinstance(wheel, str | Path):
        wheel = read_profile(wheel, "wheel")
    if isinstance(rail, str | Path):
        rail = read_profile(rail, "rail")
    defaults = dict(y_max=0.012, dy=0.05e-3, back_to_tape=0.070, gauge_depth=0.014, E=2.1e11,
                    nu=0.28, ds=0.02e-3)
    unknown = set(kwargs) - set(defaults)
    if unknown:
        raise TypeError(f"unknown argument(s) {sorted(unknown)}")
    defaults.update(kwargs)
    numbers = dict(gauge=gauge, flange_back=flange_back, r0=r0, rail_cant=rail_cant, **defaults)
    key = _hash_inputs(wheel, rail, numbers)
    path = cache_dir() / f"contact-{key}.npz"
    if use_cache and path.exists():
        table = _load(path)
        if table is not None and table.key == key:
            return table
    table = build_contact_table(wheel, rail, gauge, flange_back, r0, rail_cant, **defaults)
    if use_cache:
        try:
            _save(table, path)
        except OSError:
            pass  # a read-only cache folder only costs the recomputation next time
    return table
