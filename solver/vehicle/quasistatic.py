"""Quasi-static residual Q(q, q_dot, F_AS, s) = 0 of the vehicle, compiled.

Seven bodies, each with its own trajectory frame at its arc position s_i (carbody s_c, bogies
s_c +- a, wheelsets at the bogie centre +- b), and coordinates relative to that frame:

=========  =============================================  =========================
body       index                                          unknowns (in q)
=========  =============================================  =========================
carbody    0                                              y, z, roll, pitch, yaw
bogie 1,2  1, 2 (front, rear)                             y, z, roll, pitch, yaw
wheelset   3..6 (axles 1..4 from the front)               y, z, roll, yaw, dw
=========  =============================================  =========================

35 unknowns; q[5 k + i] for body k. dw is the wheelset spin perturbation: the wheelset spins at
Omega = V / r0 + dw. Equations, in the same order: per body the lateral and vertical force, and
the roll, pitch and yaw moments about the CoG, all resolved in the body's trajectory frame; for
a wheelset the lateral and vertical force, roll and yaw moment and the axle torque.
Longitudinal positions follow s: there are no x equations, the net longitudinal forces (curving
resistance) are taken by the prescribed motion.

Forces
------
* Frame inertia and gravity at each CoG, in the canted track frame (Track module docstring):
  F = m (0, g sin phi_t - V^2 kappa cos phi_t, -g cos phi_t - V^2 kappa sin phi_t).
* Wheelset gyroscopic moment of the spin I_yy Omega: M_x = I_yy Omega (V kappa + yaw_dot),
  M_z = -I_yy Omega roll_dot.
* Suspension elements between body A (upper) and body B (lower) from the global positions of
  their attachment points P_A, P_B (exact rotations, so relative yaw ~ a/R and versines come out
  by themselves). The deflection d = A_A^T (P_B - P_A) in A's body axes gives the force on A,
  f_A = k d + c d_dot + F_0 (+ F_AS + k_AS d_z for an air spring), and the reaction on B at
  P_A as a vector, f_B = -A_B^T A_A f_A (A_i: rotation of body i's trajectory frame), so that
  action and reaction cancel as vectors also where the frames differ in cant or heading
  (transitions, curves). Anti-roll bar couples are carried the same way.
* Wheel-rail contact per wheel and patch from the compiled table kernel of solver.contact
  (:func:`wheelset_contact_forces`, shared with the dynamic model): normal force N along
  n = (0, -+sin gamma, cos gamma) (left/right) and creep forces along x and
  t = (0, cos gamma, -n_y) in the wheelset's axes, rotated by its rigid-contact roll into its
  trajectory frame (the rail's normal at the contact); creepages of solver.contact.creepages
  and a saturation law, spin moment about n. Below V_MIN the creepages are those of rolling
  at V_MIN (a standing vehicle keeps its creep stiffness).

Symbols
-------
===========  ====================================================  ========
symbol       meaning                                               unit
===========  ====================================================  ========
q, q_dot     unknowns and their rates                              m, rad, rad/s
V            speed                                                 m/s
kappa        curvature at the body's frame (+ left)                1/m
phi_t        cant angle at the body's frame (signed like kappa)    rad
F_AS, k_AS   air-spring vertical force and its stiffness           N, N/m
d_A          air-spring deflection (+ compression)                 m
xi, eta      longitudinal and lateral creepage                     -
phi_sp       spin creepage                                         1/m
Q, Y         wheel load and lateral force in the wheelset's frame  N
h_v          vehicle step; q_dot = 2 (q - q_n) / h_v - q_dot_n     s
===========  ====================================================  ========

q_dot is formed inside the kernel as q_dot = 2 inv_h (q - q_n) - qd_n: with inv_h = 1 / h_v this
is the paper's eq. (12), q_dot_{n+1} = 2 (q_{n+1} - q_n) / h_v - q_dot_n; the callers pass
inv_h = (1 + alpha) / (2 h_v) and alpha qd_n for the weighted form (alpha = 0: backward
differences), and inv_h = 0, qd_n = 0 for a steady state. The Jacobian is the central
difference of the compiled residual, bodies that share no equations stepped together (20 x 2
residual calls, each recomputing only the parts that depend on the stepped bodies; the
marching modified Newton takes the forward difference, 20 calls), in
:mod:`solver.vehicle.fd_jacobian`; that Newton is in :mod:`solver.vehicle.modified_newton`.

Compiled without reference counting: numba updates the reference count of every array
argument of a compiled function atomically at each call (on the 20 km route 20-25 % of the
run time went to these updates) and drops them only where nothing in the function releases an
array (a temporary of an array expression, a view, an array created there, an array variable
reassigned in a loop), and a function that keeps them pays them again for every array it
passes to a callee. The kernels that create no arrays -- residual_core and its parts here,
fd_jacobian.jacobian_core, the marching Newton (modified_newton.newton_core), contact_kernel, the
kinematics' pose and suspension kinematics, the linear algebra (solver.numerics.linalg), the
whole compiled exchange of a track step (solver.exchange.exchange_kernel with its air side
and the adaptive air integrator) and the march loop around it (solver.exchange.march_core)
-- are therefore compiled with ``_nrt=False``: their callers pass work arrays (residual_work,
jacobian_work, newton_work, stiff_work, exchange_work: tuples, which cost nothing to pass or
unpack there), rows are addressed by index (``A[k, i, j]`` with
``k`` passed) rather than through views, and copies are written out as loops. A function
compiled so compiles its callees the same way, so nothing below it may create an array.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..constants import g
from ..contact import (
    OUT_FIELDS,
    contact_core,
    creep_force_kernel,
    creepages_cs,
    kalker_linear,
)

__all__ = [
    "EQUATIONS",
    "NB",
    "NDIAG",
    "NQ",
    "UNKNOWNS",
    "residual_kernel",
    "residual_work",
    "wheelset_contact_forces",
]

NB = 7
NQ = 35
C_BEARING = 1.0  # [N m s/rad] tiny bearing drag on the spin perturbation: keeps the axle-torque
#                  equation regular when a wheel lifts (negligible against creep torques)
V_MIN = 0.5  # [m/s] creepages are normalised by max(V, V_MIN) so a standing vehicle is regular

_BODY = ("carbody", "bogie1", "bogie2", "wheelset1", "wheelset2", "wheelset3", "wheelset4")
UNKNOWNS: tuple[str, ...] = tuple(
    f"{b}.{k}"
    for i, b in enumerate(_BODY)
    for k in (("y", "z", "roll", "pitch", "yaw") if i < 3 else ("y", "z", "roll", "yaw", "dw"))
)
EQUATIONS: tuple[str, ...] = tuple(
    f"{b} {k}"
    for i, b in enumerate(_BODY)
    for k in (
        ("F_y", "F_z", "M_x", "M_y", "M_z") if i < 3 else ("F_y", "F_z", "M_x", "M_z", "axle torque")
    )
)

# diagnostics layout: per wheelset j, side s: base = DW * (2 j + s)
D_Q, D_Y, D_NP, D_FX, D_N0, D_N1, D_XI, D_ETA, D_GMAX, D_FT = range(10)
DW = 10
D_SPRING = 80  # d_A[4], f_AS[4]
D_BODY = 88  # F[7, 3] then M[7, 3]: all forces on each body (its frame, about its CoG)
NDIAG = 130

CREEP_KALKER_LINEAR = -1  # unsaturated; codes >= 0 are those of solver.contact.CREEP_LAWS
NF = len(OUT_FIELDS)
F_ACTIVE, F_DELTA, F_N, F_GAMMA, F_R, F_YC, F_A, F_B, F_C11, F_C22, F_C23, F_C33 = range(12)
F_COS, F_SIN = 15, 16  # cos, sin of gamma (OUT_FIELDS)


@njit(cache=True, _nrt=False)
def _rot_into(roll, pitch, yaw, R, k):
    """R[k] = Rz(yaw) Ry(pitch) Rx(roll) (pitch 0, the wheelsets': cos and sin not called, they
    are 1 and 0 exactly)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = (1.0, 0.0) if pitch == 0.0 else (math.cos(pitch), math.sin(pitch))
    cy, sy = math.cos(yaw), math.sin(yaw)
    R[k, 0, 0] = cy * cp
    R[k, 0, 1] = cy * sp * sr - sy * cr
    R[k, 0, 2] = cy * sp * cr + sy * sr
    R[k, 1, 0] = sy * cp
    R[k, 1, 1] = sy * sp * sr + cy * cr
    R[k, 1, 2] = sy * sp * cr - cy * sr
    R[k, 2, 0] = -sp
    R[k, 2, 1] = cp * sr
    R[k, 2, 2] = cp * cr


@njit(cache=True, _nrt=False)
def _frame_transfer(A, ka, kb, f0, f1, f2, out):
    """out = A_B^T A_A f: the vector f given in body A's frame, resolved in body B's frame
    (A_A f formed once, then resolved: the same operations in the same order per component)."""
    v0 = A[ka, 0, 0] * f0 + A[ka, 0, 1] * f1 + A[ka, 0, 2] * f2
    v1 = A[ka, 1, 0] * f0 + A[ka, 1, 1] * f1 + A[ka, 1, 2] * f2
    v2 = A[ka, 2, 0] * f0 + A[ka, 2, 1] * f1 + A[ka, 2, 2] * f2
    for c in range(3):
        g = 0.0
        g += A[kb, 0, c] * v0
        g += A[kb, 1, c] * v1
        g += A[kb, 2, c] * v2
        out[c] = g


@njit(cache=True)
def _dofs(q, qd, k):
    """(y, z, roll, pitch, yaw) and their rates of body k (wheelsets: pitch 0)."""
    i = 5 * k
    if k < 3:
        return (q[i], q[i + 1], q[i + 2], q[i + 3], q[i + 4],
                qd[i], qd[i + 1], qd[i + 2], qd[i + 3], qd[i + 4])
    return (q[i], q[i + 1], q[i + 2], 0.0, q[i + 3],
            qd[i], qd[i + 1], qd[i + 2], 0.0, qd[i + 3])


@njit(cache=True, _nrt=False)
def _rigid_roll(ctab, y):
    """Wheelset roll at rigid contact phi_rigid(y) [rad], interpolated as contact_kernel does."""
    n = ctab.phi_rigid.shape[0]
    u = min(max((y - ctab.y0) / ctab.dy, 0.0), n - 1.0)
    i = min(int(u), n - 2)
    w = u - i
    return (1.0 - w) * ctab.phi_rigid[i] + w * ctab.phi_rigid[i + 1]


@njit(cache=True)
def wheelset_contact_forces(q, qd, k, kappa, V, Vr, ctab, r0, creep_law, mu, G, slip, c_n,
                            out, F, M, diag, bd0):
    """Add the wheel-rail forces of wheelset body k to F[k], M[k] (its trajectory frame, about
    its CoG) and the wheel forces to diag[bd0:]; returns the axle torque of the creep forces
    [N m]. One loop serves the quasi-static residual and the dynamic model.

    Per patch, in the wheelset's axes (gamma is the wheel profile angle, table.py): normal
    n = (0, -+sin gamma, cos gamma) (left/right), tangent t = (0, cos gamma, -n_y), contact
    point (-yaw y_c, y_c, -r); force and point are then rotated into the trajectory frame by
    the wheelset's rigid-contact roll phi_rigid(y) of the table, at which that point and normal
    are the rail's (the track-frame contact angle is gamma +- phi_rigid: the gravitational
    stiffness of the normal forces). The elastic roll beyond phi_rigid (~1e-5 rad) moves the
    contact over the wheel, not over the rail, and is left out of the geometry as the
    table's O(delta) shift of the contact point is. Lateral creepage:
    eta = w_t / V - psi / cos(gamma), with the sliding rate w_t of the contact point along t;
    slip = 0: the constrained (quasi-static) rate w_y / cos(gamma), w_y = y_dot + r roll_dot,
    of a wheel that follows the rail surface; slip = 1 (dynamic model): the true rate
    cos(gamma) w_y - n_y w_z, w_z = z_dot + y_c roll_dot, plus a normal contact damping
    c_n [N s/m] on the approach rate along n (N + N_d >= 0).
    """
    inc = np.empty((1, 2, 2, NCI))
    contact_increments(q, qd, k, kappa, V, Vr, ctab, r0, creep_law, mu, G, slip, c_n, out, inc,
                       0)
    return apply_contact(inc, 0, k, F, M, diag, bd0)


#: fields of a wheel-rail patch's contribution (see :func:`contact_increments`)
(C_ACT, C_F0, C_F1, C_F2, C_M0, C_M1, C_M2, C_RFX, C_FX, C_NT, C_GAM, C_XI, C_ETA,
 C_FT) = range(14)
NCI = 14


@njit(cache=True, _nrt=False)
def contact_increments(q, qd, k, kappa, V, Vr, ctab, r0, creep_law, mu, G, slip, c_n, out,
                       inc, j):
    """The wheel-rail forces of wheelset body k, per patch [s, p] into inc[j] (inc: (n, 2, 2,
    NCI)): the increments :func:`apply_contact` adds to F[k] [N], M[k] [N m], the axle torque
    and diag (the physics of :func:`wheelset_contact_forces`)."""
    i = 5 * k
    y, z, ro, ya, dw = q[i], q[i + 1], q[i + 2], q[i + 3], q[i + 4]
    yd, zd, rod, yad = qd[i], qd[i + 1], qd[i + 2], qd[i + 3]
    pr = _rigid_roll(ctab, y)
    cr, sr = math.cos(pr), math.sin(pr)
    contact_core(ctab, y, z, ro, out, False)  # N's derivatives are not needed here
    for s in range(2):
        for p in range(2):
            inc[j, s, p, C_ACT] = out[s, p, F_ACTIVE]
            if out[s, p, F_ACTIVE] <= 0.0:
                continue
            gam = out[s, p, F_GAMMA]
            N = out[s, p, F_N]
            r = out[s, p, F_R]
            yc = out[s, p, F_YC]
            sgam, cgam = out[s, p, F_SIN], out[s, p, F_COS]  # contact_kernel's, of gam
            ny = -sgam if s == 0 else sgam
            xi, eta, sp = creepages_cs(s, Vr, kappa, r, r0, yc, cgam, sgam, y, yd, ya, yad, dw,
                                       rod)
            wy = yd + r * rod
            wz = zd + yc * rod
            if slip > 0.0:
                eta += (cgam * wy - ny * wz - wy / cgam) / Vr
            a_, b_ = out[s, p, F_A], out[s, p, F_B]
            c11, c22, c23, c33 = (out[s, p, F_C11], out[s, p, F_C22], out[s, p, F_C23],
                                  out[s, p, F_C33])
            if creep_law < 0:
                Fx, Ft, Msp = kalker_linear(a_, b_, c11, c22, c23, c33, xi, eta, sp, G)
            else:
                Fx, Ft, Msp = creep_force_kernel(creep_law, N, a_, b_, c11, c22, c23, c33,
                                                 xi, eta, sp, mu, G)
            Nt = N
            if c_n > 0.0:
                Nt = N + max(-c_n * (ny * wy + cgam * wz), -N)
            # wheelset axes, then rotated by the roll into the trajectory frame
            b1 = Ft * cgam + Nt * ny
            b2 = -Ft * ny + Nt * cgam
            Fc0 = Fx
            Fc1 = cr * b1 - sr * b2
            Fc2 = sr * b1 + cr * b2
            p0 = -ya * yc
            p1 = cr * yc + sr * r
            p2 = sr * yc - cr * r
            n1 = cr * ny - sr * cgam
            n2 = sr * ny + cr * cgam
            inc[j, s, p, C_F0] = Fc0
            inc[j, s, p, C_F1] = Fc1
            inc[j, s, p, C_F2] = Fc2
            inc[j, s, p, C_M0] = p1 * Fc2 - p2 * Fc1
            inc[j, s, p, C_M1] = p2 * Fc0 - p0 * Fc2 + Msp * n1
            inc[j, s, p, C_M2] = p0 * Fc1 - p1 * Fc0 + Msp * n2
            inc[j, s, p, C_RFX] = r * Fx
            inc[j, s, p, C_FX] = Fx
            inc[j, s, p, C_NT] = Nt
            inc[j, s, p, C_GAM] = gam
            inc[j, s, p, C_XI] = xi
            inc[j, s, p, C_ETA] = eta
            inc[j, s, p, C_FT] = Ft


@njit(cache=True, _nrt=False)
def apply_contact(inc, j, k, F, M, diag, bd0):
    """Add the patch contributions inc[j] (inc: (n, 2, 2, NCI)) of :func:`contact_increments`
    to F[k], M[k] and diag[bd0:]; returns the axle torque of the creep forces [N m]."""
    torque = 0.0
    for s in range(2):
        bd = bd0 + DW * s
        for p in range(2):
            if inc[j, s, p, C_ACT] <= 0.0:
                continue
            F[k, 0] += inc[j, s, p, C_F0]
            F[k, 1] += inc[j, s, p, C_F1]
            F[k, 2] += inc[j, s, p, C_F2]
            M[k, 0] += inc[j, s, p, C_M0]
            M[k, 1] += inc[j, s, p, C_M1]
            M[k, 2] += inc[j, s, p, C_M2]
            torque -= inc[j, s, p, C_RFX]
            diag[bd + D_Q] += inc[j, s, p, C_F2]
            diag[bd + D_Y] += inc[j, s, p, C_F1]
            diag[bd + D_NP] += 1.0
            diag[bd + D_FX] += inc[j, s, p, C_FX]
            diag[bd + D_N0 + p] = inc[j, s, p, C_NT]
            diag[bd + D_GMAX] = max(diag[bd + D_GMAX], inc[j, s, p, C_GAM])
            if p == 0:
                diag[bd + D_XI] = inc[j, s, p, C_XI]
                diag[bd + D_ETA] = inc[j, s, p, C_ETA]
                diag[bd + D_FT] = inc[j, s, p, C_FT]
    return torque


@njit(cache=True, _nrt=False)
def _element_forces(el_i, el_f, A, Arel, Ab, Rg, W, F_AS, k_AS, fB, EI, fresh, need):
    """Contribution of each suspension element e whose bodies' equations are needed and one of
    which is ``fresh``: force [N] and moment [N m] on body A (0:3, 3:6) and those subtracted
    from body B (6:9, 9:12), each in its trajectory frame about its CoG; air-spring deflection
    [m] and force [N] (12, 13) where it has one; in row e of EI (n_elements, NEI); fB (3) is
    work space."""
    for e in range(el_i.shape[0]):
        kind, ka, kb, sidx = el_i[e, 0], el_i[e, 1], el_i[e, 2], el_i[e, 3]
        if not ((need[ka] or need[kb]) and (fresh[ka] or fresh[kb])):
            continue
        uA0, uA1, uA2 = el_f[e, 0], el_f[e, 1], el_f[e, 2]
        uB0, uB1, uB2 = el_f[e, 3], el_f[e, 4], el_f[e, 5]
        # global attachment points
        PA0 = Rg[ka, 0] + Ab[ka, 0, 0] * uA0 + Ab[ka, 0, 1] * uA1 + Ab[ka, 0, 2] * uA2
        PA1 = Rg[ka, 1] + Ab[ka, 1, 0] * uA0 + Ab[ka, 1, 1] * uA1 + Ab[ka, 1, 2] * uA2
        PA2 = Rg[ka, 2] + Ab[ka, 2, 0] * uA0 + Ab[ka, 2, 1] * uA1 + Ab[ka, 2, 2] * uA2
        PB0 = Rg[kb, 0] + Ab[kb, 0, 0] * uB0 + Ab[kb, 0, 1] * uB1 + Ab[kb, 0, 2] * uB2
        PB1 = Rg[kb, 1] + Ab[kb, 1, 0] * uB0 + Ab[kb, 1, 1] * uB1 + Ab[kb, 1, 2] * uB2
        PB2 = Rg[kb, 2] + Ab[kb, 2, 0] * uB0 + Ab[kb, 2, 1] * uB1 + Ab[kb, 2, 2] * uB2
        g0, g1, g2 = PB0 - PA0, PB1 - PA1, PB2 - PA2
        d0 = Ab[ka, 0, 0] * g0 + Ab[ka, 1, 0] * g1 + Ab[ka, 2, 0] * g2
        d1 = Ab[ka, 0, 1] * g0 + Ab[ka, 1, 1] * g1 + Ab[ka, 2, 1] * g2
        d2 = Ab[ka, 0, 2] * g0 + Ab[ka, 1, 2] * g1 + Ab[ka, 2, 2] * g2
        # arms in the frames (small-rotation velocities of the points)
        aA0 = Arel[ka, 0, 0] * uA0 + Arel[ka, 0, 1] * uA1 + Arel[ka, 0, 2] * uA2
        aA1 = Arel[ka, 1, 0] * uA0 + Arel[ka, 1, 1] * uA1 + Arel[ka, 1, 2] * uA2
        aA2 = Arel[ka, 2, 0] * uA0 + Arel[ka, 2, 1] * uA1 + Arel[ka, 2, 2] * uA2
        aB0 = Arel[kb, 0, 0] * uB0 + Arel[kb, 0, 1] * uB1 + Arel[kb, 0, 2] * uB2
        aB1 = Arel[kb, 1, 0] * uB0 + Arel[kb, 1, 1] * uB1 + Arel[kb, 1, 2] * uB2
        aB2 = Arel[kb, 2, 0] * uB0 + Arel[kb, 2, 1] * uB1 + Arel[kb, 2, 2] * uB2
        wx, wy, wz = W[ka, 2], W[ka, 3], W[ka, 4]
        vA0 = wy * aA2 - wz * aA1
        vA1 = W[ka, 0] + wz * aA0 - wx * aA2
        vA2 = W[ka, 1] + wx * aA1 - wy * aA0
        wx, wy, wz = W[kb, 2], W[kb, 3], W[kb, 4]
        v0 = wy * aB2 - wz * aB1 - vA0
        v1 = W[kb, 0] + wz * aB0 - wx * aB2 - vA1
        v2 = W[kb, 1] + wx * aB1 - wy * aB0 - vA2
        dd0 = Arel[ka, 0, 0] * v0 + Arel[ka, 1, 0] * v1 + Arel[ka, 2, 0] * v2
        dd1 = Arel[ka, 0, 1] * v0 + Arel[ka, 1, 1] * v1 + Arel[ka, 2, 1] * v2
        dd2 = Arel[ka, 0, 2] * v0 + Arel[ka, 1, 2] * v1 + Arel[ka, 2, 2] * v2
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        if kind == 0:
            f0 = el_f[e, 6] * d0 + el_f[e, 9] * dd0 + el_f[e, 12]
            f1 = el_f[e, 7] * d1 + el_f[e, 10] * dd1 + el_f[e, 13]
            f2 = el_f[e, 8] * d2 + el_f[e, 11] * dd2 + el_f[e, 14]
            if sidx >= 0:
                f2 += F_AS[sidx] + k_AS[sidx] * d2
                EI[e, 12] = d2
                EI[e, 13] = F_AS[sidx] + k_AS[sidx] * d2 + el_f[e, 11] * dd2
        else:  # lateral bump stop with clearance
            gap = el_f[e, 15]
            if d1 > gap:
                f1 = el_f[e, 7] * (d1 - gap)
            elif d1 < -gap:
                f1 = el_f[e, 7] * (d1 + gap)
        # force on A in A's frame
        fA0 = Arel[ka, 0, 0] * f0 + Arel[ka, 0, 1] * f1 + Arel[ka, 0, 2] * f2
        fA1 = Arel[ka, 1, 0] * f0 + Arel[ka, 1, 1] * f1 + Arel[ka, 1, 2] * f2
        fA2 = Arel[ka, 2, 0] * f0 + Arel[ka, 2, 1] * f1 + Arel[ka, 2, 2] * f2
        EI[e, 0] = fA0
        EI[e, 1] = fA1
        EI[e, 2] = fA2
        EI[e, 3] = aA1 * fA2 - aA2 * fA1
        EI[e, 4] = aA2 * fA0 - aA0 * fA2
        EI[e, 5] = aA0 * fA1 - aA1 * fA0
        # -f on B at P_A, as a vector: f_B = -A_B^T A_A f_A; arm from B's CoG in B's frame
        _frame_transfer(A, ka, kb, fA0, fA1, fA2, fB)
        e0, e1, e2 = PA0 - Rg[kb, 0], PA1 - Rg[kb, 1], PA2 - Rg[kb, 2]
        r0_ = A[kb, 0, 0] * e0 + A[kb, 1, 0] * e1 + A[kb, 2, 0] * e2
        r1_ = A[kb, 0, 1] * e0 + A[kb, 1, 1] * e1 + A[kb, 2, 1] * e2
        r2_ = A[kb, 0, 2] * e0 + A[kb, 1, 2] * e1 + A[kb, 2, 2] * e2
        EI[e, 6] = fB[0]
        EI[e, 7] = fB[1]
        EI[e, 8] = fB[2]
        EI[e, 9] = r1_ * fB[2] - r2_ * fB[1]
        EI[e, 10] = r2_ * fB[0] - r0_ * fB[2]
        EI[e, 11] = r0_ * fB[1] - r1_ * fB[0]


@njit(cache=True)
def residual_kernel(
    q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V,
    body, el_i, el_f, arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, R, diag,
):
    """Fill R (35) with the quasi-static residual [N, N m] and diag (NDIAG) with wheel forces.

    q, q_n, qd_n : unknowns now, at the previous step, and their previous rates.
    O (7, 3), A (7, 3, 3) : trajectory frame origin [m] and rotation of each body.
    kappa, phi_t (7) : curvature [1/m] and cant angle [rad] at each body's frame.
    V : speed [m/s]. body (7, 5): m, I_xx, I_yy, I_zz, h. el_i (n, 4): kind, A, B, spring.
    el_f (n, 16): u_A(3), u_B(3), k(3), c(3), F_0(3), gap. arb (m, 3): A, B, k_r.
    F_AS, k_AS (4): air-spring force [N] and stiffness [N/m]. ctab: contact arrays
    (solver.contact.ContactArrays); r0 nominal rolling radius [m]; creep_law code; mu [-];
    G shear modulus [Pa]. slip, c_n: contact-velocity model (0, 0: quasi-static; 1, C_N: the
    dynamic model's true sliding rate and normal damping [N s/m], see
    :func:`wheelset_contact_forces`). diag[D_BODY:] gets the total force and moment on each
    body (its trajectory frame, about its CoG).
    """
    fresh = np.ones(NB, dtype=np.bool_)
    residual_core(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS, k_AS,
                  ctab, r0, creep_law, mu, G, slip, c_n, R, diag, fresh, fresh,
                  np.empty((NB, 3, 3)),
                  np.empty((NB, 3, 3)), np.empty((NB, 3)), np.empty((NB, 5)),
                  np.full((NB, 6), np.nan), np.empty((el_i.shape[0], NEI)),
                  np.empty((4, 2, 2, NCI)), np.empty(NQ), np.empty((NB, 3)), np.empty((NB, 3)),
                  np.empty(4), np.empty(3), np.empty((2, 2, NF)))


NEI = 14  # fields of a suspension element's contribution (forces, moments on A and B, spring)


@njit(cache=True, _nrt=False)
def residual_core(
    q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V,
    body, el_i, el_f, arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, R, diag,
    fresh, need, Arel, Ab, Rg, W, Fg, EI, CI, qd, F, M, axle, fB, out,
):
    """:func:`residual_kernel` from parts: the kinematics and gravity of each body (Arel, Ab,
    Rg, W, Fg), each suspension element's forces (EI) and each wheelset's contact (CI) are
    computed where they depend on a body with ``fresh`` True and taken from those arrays
    otherwise; the sums are always formed in the same order, so a residual in which some
    bodies reuse the parts of an earlier call with their same unknowns equals, to the bit,
    the residual computed afresh (the finite-difference Jacobian relies on this). Only the
    equations of bodies with ``need`` True are formed (the others are left incomplete); a
    body with ``fresh`` True needs its own and its neighbours' equations.

    qd (NQ), F, M (NB, 3), axle (4), fB (3), out (2, 2, NF) are work arrays (compiled without
    reference counting, see the module docstring)."""
    for i in range(NQ):
        qd[i] = 2.0 * inv_h * (q[i] - q_n[i]) - qd_n[i]
    for j in range(4):
        qd[15 + 5 * j + 4] = 0.0
    for k in range(NB):
        for a in range(3):
            F[k, a] = 0.0
            M[k, a] = 0.0
    for j in range(4):
        axle[j] = 0.0
    for i in range(diag.shape[0]):
        diag[i] = 0.0
    for k in range(NB):
        if fresh[k]:
            y, z, ro, pi, ya, yd, zd, rod, pid, yad = _dofs(q, qd, k)
            W[k, 0], W[k, 1], W[k, 2], W[k, 3], W[k, 4] = yd, zd, rod, pid, yad
            _rot_into(ro, pi, ya, Arel, k)
            hz = body[k, 4] + z
            for a in range(3):
                Rg[k, a] = O[k, a] + A[k, a, 1] * y + A[k, a, 2] * hz
                for b in range(3):
                    Ab[k, a, b] = A[k, a, 0] * Arel[k, 0, b] + A[k, a, 1] * Arel[k, 1, b] + A[
                        k, a, 2] * Arel[k, 2, b]
            m = body[k, 0]
            # gravity and centripetal load in the frame: a function of m, phi_t, kappa and V
            # only (Fg[k, 2:6] the values it was formed with; NaN at first), formed again
            # only where they changed (they are constant within a step)
            if not (Fg[k, 2] == m and Fg[k, 3] == phi_t[k] and Fg[k, 4] == kappa[k]
                    and Fg[k, 5] == V):
                ck, sk = math.cos(phi_t[k]), math.sin(phi_t[k])
                ac = V * V * kappa[k]
                Fg[k, 0] = m * (g * sk - ac * ck)
                Fg[k, 1] = m * (-g * ck - ac * sk)
                Fg[k, 2] = m
                Fg[k, 3] = phi_t[k]
                Fg[k, 4] = kappa[k]
                Fg[k, 5] = V
        if need[k]:
            F[k, 1] += Fg[k, 0]
            F[k, 2] += Fg[k, 1]
    # suspension elements
    _element_forces(el_i, el_f, A, Arel, Ab, Rg, W, F_AS, k_AS, fB, EI, fresh, need)
    for e in range(el_i.shape[0]):
        ka, kb, sidx = el_i[e, 1], el_i[e, 2], el_i[e, 3]
        if not (need[ka] or need[kb]):
            continue
        if sidx >= 0 and el_i[e, 0] == 0:
            diag[D_SPRING + sidx] = EI[e, 12]
            diag[D_SPRING + 4 + sidx] = EI[e, 13]
        if need[ka]:
            F[ka, 0] += EI[e, 0]
            F[ka, 1] += EI[e, 1]
            F[ka, 2] += EI[e, 2]
            M[ka, 0] += EI[e, 3]
            M[ka, 1] += EI[e, 4]
            M[ka, 2] += EI[e, 5]
        if need[kb]:
            F[kb, 0] -= EI[e, 6]
            F[kb, 1] -= EI[e, 7]
            F[kb, 2] -= EI[e, 8]
            M[kb, 0] -= EI[e, 9]
            M[kb, 1] -= EI[e, 10]
            M[kb, 2] -= EI[e, 11]
    # anti-roll bars
    for e in range(arb.shape[0]):
        ka, kb = int(arb[e, 0]), int(arb[e, 1])
        rel = (q[5 * kb + 2] - phi_t[kb]) - (q[5 * ka + 2] - phi_t[ka])
        if need[ka]:
            M[ka, 0] += arb[e, 2] * rel
        if need[kb]:
            _frame_transfer(A, ka, kb, arb[e, 2] * rel, 0.0, 0.0, fB)
            M[kb, 0] -= fB[0]
            M[kb, 1] -= fB[1]
            M[kb, 2] -= fB[2]
    # wheelsets: gyroscopic terms and contact
    Vr = max(V, V_MIN)
    for j in range(4):
        k = 3 + j
        if not need[k]:
            continue
        i = 5 * k
        Om = V / r0 + q[i + 4]
        Iy = body[k, 2]
        M[k, 0] += Iy * Om * (V * kappa[k] + qd[i + 3])
        M[k, 2] -= Iy * Om * qd[i + 2]
        if fresh[k]:
            contact_increments(q, qd, k, kappa[k], V, Vr, ctab, r0, creep_law, mu, G, slip, c_n,
                               out, CI, j)
        axle[j] = apply_contact(CI, j, k, F, M, diag, DW * 2 * j)
    for k in range(NB):
        for a in range(3):
            diag[D_BODY + 3 * k + a] = F[k, a]
            diag[D_BODY + 3 * NB + 3 * k + a] = M[k, a]
    for k in range(3):
        R[5 * k] = F[k, 1]
        R[5 * k + 1] = F[k, 2]
        R[5 * k + 2] = M[k, 0]
        R[5 * k + 3] = M[k, 1]
        R[5 * k + 4] = M[k, 2]
    for j in range(4):
        k = 3 + j
        R[5 * k] = F[k, 1]
        R[5 * k + 1] = F[k, 2]
        R[5 * k + 2] = M[k, 0]
        R[5 * k + 3] = M[k, 2]
        R[5 * k + 4] = axle[j] - C_BEARING * q[5 * k + 4]


@njit(cache=True)
def residual_work(ne):
    """Work arrays of :func:`residual_core` after ``every``: the parts (Arel, Ab, Rg, W, Fg,
    EI, CI) and the scratch (qd, F, M, axle, fB, out), for a caller that evaluates the residual
    repeatedly; ne: number of suspension elements."""
    return (np.empty((NB, 3, 3)), np.empty((NB, 3, 3)), np.empty((NB, 3)), np.empty((NB, 5)),
            np.full((NB, 6), np.nan), np.empty((ne, NEI)), np.empty((4, 2, 2, NCI)), np.empty(NQ),
            np.empty((NB, 3)), np.empty((NB, 3)), np.empty(4), np.empty(3), np.empty((2, 2, NF)))
