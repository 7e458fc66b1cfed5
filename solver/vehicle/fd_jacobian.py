"""Finite-difference Jacobian dR/dq of the quasi-static residual (compiled).

The bodies are grouped so that no two bodies of a group reach the same equations
(:func:`_fd_colouring`: 4 groups of the 7 bodies); unknown i of every body of a group is
stepped at once, and each stepped residual recomputes only the parts of the stepped bodies
(:func:`solver.vehicle.quasistatic.residual_core`), the others being those at q. Central
differences by default (20 x 2 residual calls), forward ones for the marching Newton (20).

Symbols
-------
=========  ==============================================================  =============
symbol     meaning                                                         unit
=========  ==============================================================  =============
q          unknowns (35): per body y, z, roll, pitch or spin, yaw          m, rad
R          residual (35): force and moment balances, axle torque           N, N m
J          dR/dq (35 x 35)                                                 N/m, N m/rad
h          finite-difference steps (35)                                    m, rad
touch      touch[k, b]: body k's equations depend on body b's unknowns     -
colour     group of each body                                              -
=========  ==============================================================  =============
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .quasistatic import NB, NDIAG, NQ, residual_core, residual_work

__all__ = ["jacobian_core", "jacobian_kernel", "jacobian_work"]


@njit(cache=True)
def _fd_colouring(el_i, arb, touch, colour):
    """Bodies grouped for the finite differences; returns the number of groups.

    touch (NB, NB) gets True where the equations of body k depend on the unknowns of body b
    (b itself and the bodies tied to it by a suspension element or an anti-roll bar); colour
    (NB) gets a group per body such that no two bodies of a group touch the same equations
    (greedy distance-2 colouring: {carbody}, {bogie 1, wheelset 3}, {bogie 2, wheelset 1},
    {wheelsets 2, 4})."""
    for a in range(NB):
        for b in range(NB):
            touch[a, b] = a == b
    for e in range(el_i.shape[0]):
        touch[el_i[e, 1], el_i[e, 2]] = True
        touch[el_i[e, 2], el_i[e, 1]] = True
    for e in range(arb.shape[0]):
        touch[int(arb[e, 0]), int(arb[e, 1])] = True
        touch[int(arb[e, 1]), int(arb[e, 0])] = True
    n_col = 0
    for b in range(NB):
        c = 0
        clash = True
        while clash:
            clash = False
            for b2 in range(b):
                if colour[b2] == c:
                    for k in range(NB):
                        if touch[k, b] and touch[k, b2]:
                            clash = True
            if clash:
                c += 1
        colour[b] = c
        n_col = max(n_col, c + 1)
    return n_col


@njit(cache=True, _nrt=False)
def _copy1(dst, src):
    """dst[:] = src, without the reference counting (and the shape check with its formatted
    message) of a slice assignment."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit(cache=True, _nrt=False)
def _copy2(dst, src):
    """dst[:, :] = src, without the reference counting of a slice assignment."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            dst[i, j] = src[i, j]


@njit(cache=True, _nrt=False)
def _copy3(dst, src):
    """dst[:, :, :] = src, without the reference counting of a slice assignment."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            for k in range(src.shape[2]):
                dst[i, j, k] = src[i, j, k]


@njit(cache=True)
def jacobian_work(ne):
    """Work arrays of :func:`jacobian_core`: residuals (R+, R-), diagnostics, the colouring
    (touch, colour), the stepped and needed bodies, the stepped state, the parts at q and
    those of a stepped call (:func:`residual_work`)."""
    own = (np.empty(NQ), np.empty(NQ), np.empty(NDIAG), np.empty((NB, NB), dtype=np.bool_),
           np.empty(NB, dtype=np.int64), np.empty(NB, dtype=np.bool_),
           np.empty(NB, dtype=np.bool_), np.empty(NQ))
    return own + residual_work(ne)[:7] + residual_work(ne)


@njit(cache=True, _nrt=False)
def _restore_group(grp, colour, el_i, w0, w1, w2, w3, w4, w5, w6, p0, p1, p2, p3, p4, p5,
                   p6):
    """Set back the residual parts (w0 .. w6, as in :func:`residual_work`) that the stepped
    calls of group ``grp`` recomputed to those at q (p0 .. p6): the kinematics and gravity of
    its bodies, the forces of the elements on them and the contact of its wheelsets."""
    for b in range(NB):
        if colour[b] != grp:
            continue
        for a in range(3):
            w2[b, a] = p2[b, a]
            for c in range(3):
                w0[b, a, c] = p0[b, a, c]
                w1[b, a, c] = p1[b, a, c]
        for a in range(w3.shape[1]):
            w3[b, a] = p3[b, a]
        for a in range(w4.shape[1]):
            w4[b, a] = p4[b, a]
        if b >= 3:
            _copy3(w6[b - 3], p6[b - 3])
    for e in range(el_i.shape[0]):
        if colour[el_i[e, 1]] == grp or colour[el_i[e, 2]] == grp:
            for a in range(w5.shape[1]):
                w5[e, a] = p5[e, a]


@njit(cache=True, _nrt=False)
def jacobian_core(
    q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V,
    body, el_i, el_f, arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, h, J,
    one_sided, jw, R_q, parts_q, at_q,
):
    """Central-difference Jacobian dR/dq (35 x 35) with steps h (35) [m, rad, rad/s];
    ``one_sided``: forward differences (R(q + h e_i) - R(q))/h, half the residual calls.

    Unknown i of every body of a group of :func:`_fd_colouring` is stepped at once (20 pairs of
    residual calls instead of 35, or 20 calls one-sided): the equations a body's unknowns
    reach are not reached by the others of its group, so every entry is, to the bit, that of
    stepping one unknown at a time (0 where a body's equations do not depend on the unknown).

    The forward difference errs by ~h/(4 delta) relative on the Hertz contact (delta ~0.1 mm
    its compression: ~2.5e-4), the central one by ~1e-8: the marching modified Newton, where J
    only steers the iterations (the converged state is set by the residual and the
    tolerances), takes the one-sided one; the full Newton, the steady states and
    :meth:`QuasiStaticModel.jacobian` the central one. ``jw``: the work arrays of
    :func:`jacobian_work` (compiled without reference counting, see
    :mod:`solver.vehicle.quasistatic`). ``at_q``: the caller's last residual call was at q
    with every body fresh, so its residual ``R_q`` (NQ) and parts ``parts_q`` (the first 7
    work arrays of :func:`residual_work`) are those at q, to the bit, and are taken instead of
    computing them again (False: computed here; the two are then any arrays of those
    types)."""
    (Rp, Rm, diag, touch, colour, fresh, need, qq, b0, b1, b2, b3, b4, b5, b6, w0, w1, w2,
     w3, w4, w5, w6, x0, x1, x2, x3, x4, x5) = jw
    n_col = _fd_colouring(el_i, arb, touch, colour)
    if at_q:
        p0, p1, p2, p3, p4, p5, p6 = parts_q
        R0 = R_q
    else:
        # the parts of every body at q, once; each stepped residual recomputes only the parts
        # that depend on the stepped bodies (residual_core), the others are the same bits
        for b in range(NB):
            fresh[b] = True
            need[b] = True
        residual_core(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb,
                      F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, Rm, diag, fresh, need,
                      b0, b1, b2, b3, b4, b5, b6, x0, x1, x2, x3, x4, x5)
        p0, p1, p2, p3, p4, p5, p6 = b0, b1, b2, b3, b4, b5, b6
        R0 = Rm
    for i in range(NQ):
        qq[i] = q[i]
    # the stepped calls' parts start as those at q; after each group only the parts its calls
    # recomputed (its bodies', their elements', its wheelsets' contact) are set back
    _copy3(w0, p0)
    _copy3(w1, p1)
    _copy2(w2, p2)
    _copy2(w3, p3)
    _copy2(w4, p4)
    _copy2(w5, p5)
    for a in range(4):
        _copy3(w6[a], p6[a])
    for grp in range(n_col):
        # the group's parts are recomputed in every call below; the others stay those at q
        for b in range(NB):
            fresh[b] = colour[b] == grp
        for k in range(NB):  # the equations the group reaches
            need[k] = False
            for b in range(NB):
                if fresh[b] and touch[k, b]:
                    need[k] = True
        if grp > 0:
            _restore_group(grp - 1, colour, el_i, w0, w1, w2, w3, w4, w5, w6, p0, p1, p2, p3,
                           p4, p5, p6)
        for i in range(5):
            for sgn in range(1 if one_sided else 2):
                for b in range(NB):
                    if colour[b] == grp:
                        c = 5 * b + i
                        qq[c] = q[c] + h[c] if sgn == 0 else q[c] - h[c]
                R = Rp if sgn == 0 else Rm
                residual_core(qq, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f,
                              arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, R, diag,
                              fresh, need, w0, w1, w2, w3, w4, w5, w6, x0, x1, x2, x3, x4, x5)
            Rb = R0 if one_sided else Rm
            for b in range(NB):
                if colour[b] == grp:
                    c = 5 * b + i
                    qq[c] = q[c]
                    dq = h[c] if one_sided else 2.0 * h[c]
                    for kr in range(NB):  # rows by body: 0 where b does not reach them
                        if touch[kr, b]:
                            for r in range(5 * kr, 5 * kr + 5):
                                J[r, c] = (Rp[r] - Rb[r]) / dq
                        else:
                            for r in range(5 * kr, 5 * kr + 5):
                                J[r, c] = 0.0


@njit(cache=True)
def jacobian_kernel(
    q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V,
    body, el_i, el_f, arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, h, J,
    one_sided=False,
):
    """:func:`jacobian_core` with its own work arrays: dR/dq into J (35 x 35) by central
    differences (``one_sided``: forward) with steps h (35) [m, rad, rad/s]."""
    jw = jacobian_work(el_i.shape[0])
    jacobian_core(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                  k_AS, ctab, r0, creep_law, mu, G, slip, c_n, h, J, one_sided, jw, jw[1],
                  jw[8:15], False)
