"""Kinematics of a solved state: body poses, air-spring deflections d_A, levelling-valve lever
angles theta_L. Compiled, so the co-simulation can call it at every air step.

Levelling valve j (one per air spring, paper numbering 1 front right, 2 front left, 3 rear
right, 4 rear left): the valve body is on the carbody; its lever (length L_l, horizontal at
theta = 0, pointing along the carbody x axis towards the carbody centre) turns about the
carbody y axis through the pivot P_v; a rod of length L_r joins the lever end to the point P_r
on the bogie frame, vertically below the lever end in the nominal geometry. For any state the
lever angle solves |P_v + L_l (e cos theta, 0, sin theta) - P_r| = L_r in carbody axes
(e = +-1 the lever direction), i.e. with D = P_r - P_v = (D_x, D_y, D_z):

    e D_x cos(theta) + D_z sin(theta) = (L_l^2 + |D|^2 - L_r^2) / (2 L_l),

so theta = beta + acos(K / rho), beta = atan2(D_z, e D_x), rho = sqrt(D_x^2 + D_z^2). The rod's
lower end moves with the bogie's vertical motion, roll, pitch and yaw: a yawed bogie moves P_r
along x by about -y_r psi and tilts the rod, which turns the lever. theta > 0 lifts the lever
end (bogie closer to the carbody: spring compressed, the valve supplies air).

Symbols
-------
=======  ==============================================================  =====
symbol   meaning                                                         unit
=======  ==============================================================  =====
d_A      air-spring deflection, + compression (P_B - P_A along carbody z)  m
theta_L  lever angle from the geometry (the user offset theta_0 is added    rad
         by the pneumatic model)
L_l      lever length                                                    m
L_r      rod length                                                      m
x_r      rod position from the bogie centre along x (+ towards the        m
         carbody centre)
y_r      rod lateral semi-spacing                                        m
h_r      height of the rod's lower joint above rail                      m
=======  ==============================================================  =====
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import VehicleParams
from .quasistatic import _rot_into as _rot

__all__ = ["body_poses", "body_poses_into", "kinematics_work", "lever_geometry", "spring_geometry",
           "suspension_kinematics", "suspension_kinematics_into"]


def spring_geometry(p: VehicleParams) -> np.ndarray:
    """Air-spring attachment rows (4, 7): bogie index, u_A (carbody axes, 3), u_B (bogie axes,
    3) [m] for springs 1..4 (same points as the spring elements)."""
    from .elements import spring_position

    rows = []
    for j in range(4):
        kb, x, y = spring_position(p, j)
        rows.append([kb, x, y, p.secondary.h_s - p.carbody.h, 0.0, y,
                     p.secondary.h_s - p.bogie.h])
    return np.array(rows, dtype=np.float64)


def lever_geometry(p: VehicleParams) -> np.ndarray:
    """Levelling-valve rows (4, 10): bogie index, pivot P_v (carbody axes, 3), rod point P_r
    (bogie axes, 3), L_l, L_r [m], lever direction e (last column) for valves 1..4."""
    from .elements import spring_position

    lv = p.levelling_valve
    rows = []
    for j in range(4):
        kb, x_b, y_s = spring_position(p, j)
        side = 1.0 if y_s > 0 else -1.0
        inward = -1.0 if x_b > 0 else 1.0  # towards the carbody centre
        xr = inward * lv.x_r  # rod point from the bogie centre
        y = side * lv.y_r
        z_top = lv.h_r + lv.L_r  # lever end height above rail
        pivot = (x_b + xr - inward * lv.L_l, y, z_top - p.carbody.h)
        rod = (xr, y, lv.h_r - p.bogie.h)
        rows.append([kb, *pivot, *rod, lv.L_l, lv.L_r, inward])
    return np.array(rows, dtype=np.float64)


@njit(cache=True, _nrt=False)
def _pose(q, O, A, body, k, Rg, Ab, Arel):
    """CoG (global) and body axes of body k (0 carbody, 1, 2 bogies) into Rg (3), Ab (3, 3);
    Arel (1, 3, 3) is work space."""
    i = 5 * k
    _rot(q[i + 2], q[i + 3], q[i + 4], Arel, 0)
    hz = body[k, 4] + q[i + 1]
    for a in range(3):
        Rg[a] = O[k, a] + A[k, a, 1] * q[i] + A[k, a, 2] * hz
        for b in range(3):
            Ab[a, b] = (A[k, a, 0] * Arel[0, 0, b] + A[k, a, 1] * Arel[0, 1, b]
                        + A[k, a, 2] * Arel[0, 2, b])


@njit(cache=True)
def suspension_kinematics(q, O, A, body, sg, lg, d_A, theta):
    """Fill d_A (4) [m] and theta (4) [rad] for state q (35,) in frames O (7, 3), A (7, 3, 3);
    body (7, 5) as in the residual; sg = spring_geometry(p), lg = lever_geometry(p)."""
    suspension_kinematics_into(q, O, A, body, sg, lg, d_A, theta, kinematics_work())


@njit(cache=True)
def kinematics_work():
    """Work arrays of :func:`suspension_kinematics_into`: carbody and body CoG (3) and axes
    (3, 3), the rotation scratch (1, 3, 3) and the lever rod vector (3)."""
    return (np.empty(3), np.empty((3, 3)), np.empty(3), np.empty((3, 3)), np.empty((1, 3, 3)),
            np.empty(3))


@njit(cache=True, _nrt=False)
def suspension_kinematics_into(q, O, A, body, sg, lg, d_A, theta, kw):
    """:func:`suspension_kinematics` with the work arrays ``kw`` of :func:`kinematics_work`
    (the same bits, without the allocations)."""
    Rc, Ac, Rb, Abg, Arel, D = kw
    _pose(q, O, A, body, 0, Rc, Ac, Arel)
    for j in range(4):
        kb = int(sg[j, 0])
        _pose(q, O, A, body, kb, Rb, Abg, Arel)
        # air spring: d = A_c^T (P_B - P_A), d_A = d_z
        dz = 0.0
        for a in range(3):
            PA = Rc[a] + Ac[a, 0] * sg[j, 1] + Ac[a, 1] * sg[j, 2] + Ac[a, 2] * sg[j, 3]
            PB = Rb[a] + Abg[a, 0] * sg[j, 4] + Abg[a, 1] * sg[j, 5] + Abg[a, 2] * sg[j, 6]
            dz += Ac[a, 2] * (PB - PA)
        d_A[j] = dz
        # levelling valve: rod point in carbody axes relative to the pivot
        kb = int(lg[j, 0])
        _pose(q, O, A, body, kb, Rb, Abg, Arel)
        D[0], D[1], D[2] = 0.0, 0.0, 0.0
        for a in range(3):
            Pr = Rb[a] + Abg[a, 0] * lg[j, 4] + Abg[a, 1] * lg[j, 5] + Abg[a, 2] * lg[j, 6]
            Pv = Rc[a] + Ac[a, 0] * lg[j, 1] + Ac[a, 1] * lg[j, 2] + Ac[a, 2] * lg[j, 3]
            for b in range(3):
                D[b] += Ac[a, b] * (Pr - Pv)
        L_l, L_r, e = lg[j, 7], lg[j, 8], lg[j, 9]
        Dx = e * D[0]
        rho = math.sqrt(Dx * Dx + D[2] * D[2])
        K = (L_l * L_l + D[0] * D[0] + D[1] * D[1] + D[2] * D[2] - L_r * L_r) / (2.0 * L_l)
        c = min(max(K / rho, -1.0), 1.0)
        theta[j] = math.atan2(D[2], Dx) + math.acos(c)


@njit(cache=True)
def body_poses(q, O, A, body, Rg, Ab):
    """Global pose of the seven bodies at state q: CoG positions Rg (7, 3) [m] and rotation
    matrices Ab (7, 3, 3) (columns = body axes in global coordinates)."""
    body_poses_into(q, O, A, body, Rg, Ab, np.empty((1, 3, 3)))


@njit(cache=True, _nrt=False)
def body_poses_into(q, O, A, body, Rg, Ab, Arel):
    """:func:`body_poses` with its rotation scratch ``Arel`` (1, 3, 3) passed in (the same
    bits, without the allocation)."""
    for k in range(7):
        i = 5 * k
        if k < 3:
            _rot(q[i + 2], q[i + 3], q[i + 4], Arel, 0)
        else:
            _rot(q[i + 2], 0.0, q[i + 3], Arel, 0)
        hz = body[k, 4] + q[i + 1]
        for a in range(3):
            Rg[k, a] = O[k, a] + A[k, a, 1] * q[i] + A[k, a, 2] * hz
            for b in range(3):
                Ab[k, a, b] = (A[k, a, 0] * Arel[0, 0, b] + A[k, a, 1] * Arel[0, 1, b]
                               + A[k, a, 2] * Arel[0, 2, b])
