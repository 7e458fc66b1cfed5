"""A contact table at run time: its data classes and the compiled elastic contact of a wheelset.

A :class:`ContactTable` holds the rigid contact geometry of a wheelset against its lateral
displacement y (built by :mod:`solver.contact.search`, cached by :mod:`solver.contact.table`);
:func:`contact_kernel` (compiled, on :class:`ContactArrays`) and :func:`wheelset_contact` (Python
API) give the elastic contact of a wheelset state (y, z, roll) from it.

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
y, z, roll   wheelset state relative to the track (above)                                   m, rad
z_rigid      wheelset height at rigid contact (both wheels touching; past a fold: one)      m
phi_rigid    wheelset roll at rigid contact (past a fold: continued, see search.py)         rad
g            vertical gap of a patch at the rigid position (0 for the patch in contact)     m
gamma        contact angle in the wheelset y-z plane: the normal rail->wheel is             rad
             (-sin g, cos g) on the left and (+sin g, cos g) on the right wheel;
             gamma = atan(-dF/ds) of the wheel profile at the contact point
r            rolling radius r0 + F(s_c)                                                     m
y_c          lateral contact position on the wheelset (wheelset coordinates, left +)       m
delta_v      vertical interpenetration of a patch                                           m
delta        normal interpenetration of a patch                                             m
N            normal force                                                                   N
K_H          Hertz constant, N = K_H delta^1.5                                             N/m^1.5
alpha_a/_b   semi-axes per load^(1/3): a = alpha_a N^(1/3)                                 m/N^(1/3)
a, b         contact ellipse semi-axes, a longitudinal                                      m
c11..c33     Kalker's coefficients at a/b = alpha_a/alpha_b and nu                          -
===========  =============================================================================  =====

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from numba import njit

from .hertz import contact_modulus

FloatArray = npt.NDArray[np.float64]

#: gap given to a patch that does not exist at a grid point [m]
G_ABSENT = 1.0

#: layout of the last axis of ``ContactArrays.P`` (per grid point, side, patch)
PATCH_FIELDS = ("g", "gamma", "r", "y_c", "K_H", "alpha_a", "alpha_b", "c11", "c22", "c23",
                "c33")
#: layout of the last axis of the ``out`` array of :func:`contact_kernel`
OUT_FIELDS = ("active", "delta", "N", "gamma", "r", "y_c", "a", "b", "c11", "c22", "c23", "c33",
              "dN_ddelta_v", "dN_dy", "dN_droll", "cos_gamma", "sin_gamma")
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
    cos_gamma: FloatArray
    sin_gamma: FloatArray


# --------------------------------------------------------------------------- run time (compiled)


@njit(cache=True, _nrt=False)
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
        and z [N/rad]; all three 0 when inactive. dN/dz = -out[12]. 15, 16 cos and sin of
        gamma [-] (every patch: the callers' force directions need them too).
    """
    contact_core(arrays, y, z, roll, out, True)


@njit(cache=True, _nrt=False)
def contact_core(arrays: ContactArrays, y: float, z: float, roll: float, out: np.ndarray,
                 derivs: bool) -> None:
    """:func:`contact_kernel`; ``derivs`` False: the derivatives of N (fields 12-14) are not
    written (the quasi-static residual does not take them; the other fields are the same
    bits)."""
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
            d = dv * cg + sg * r * (roll - pr)
            # out[side, p, k] by index, not through a view (compiled without reference
            # counting, see solver.vehicle.quasistatic)
            out[side, p, 3] = gam
            out[side, p, 4] = r
            out[side, p, 5] = yc
            out[side, p, 15] = cg
            out[side, p, 16] = math.sin(gam)
            for k in range(4):
                out[side, p, 8 + k] = ((1.0 - w) * P[i, side, p, 7 + k]
                                       + w * P[i + 1, side, p, 7 + k])
            if d > 0.0:
                sd = math.sqrt(d)
                N = KH * d * sd
                c = N ** (1.0 / 3.0)
                out[side, p, 0] = 1.0
                out[side, p, 1] = d
                out[side, p, 2] = N
                out[side, p, 6] = aa * c
                out[side, p, 7] = ab * c
                if not derivs:
                    continue
                out[side, p, 12] = 1.5 * KH * sd * cg
                out[side, p, 14] = 1.5 * KH * sd * (sg * r - cg * yc)
                dyc = (P[i + 1, side, p, 3] - P[i, side, p, 3]) / arrays.dy
                dg = (P[i + 1, side, p, 0] - P[i, side, p, 0]) / arrays.dy
                ddv = dzr + dpr * yc + (pr - roll) * dyc - dg
                dgam = (P[i + 1, side, p, 1] - P[i, side, p, 1]) / arrays.dy
                dKH = (P[i + 1, side, p, 4] - P[i, side, p, 4]) / arrays.dy
                dr = (P[i + 1, side, p, 2] - P[i, side, p, 2]) / arrays.dy
                dlat = sgn * ((math.cos(gam) * dgam * r + math.sin(gam) * dr) * (roll - pr)
                              - math.sin(gam) * r * dpr)
                out[side, p, 13] = dKH * d * sd + 1.5 * KH * sd * (
                    ddv * cg - dv * math.sin(gam) * dgam + dlat)
            else:
                out[side, p, 0] = 0.0
                out[side, p, 1] = 0.0
                out[side, p, 2] = 0.0
                out[side, p, 6] = 0.0
                out[side, p, 7] = 0.0
                if not derivs:
                    continue
                out[side, p, 12] = 0.0
                out[side, p, 13] = 0.0
                out[side, p, 14] = 0.0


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
