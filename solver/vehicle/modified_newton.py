"""The compiled modified Newton of the quasistatic residual (the stepper's fast path): Jacobian
and LU factors reused across steps, refreshed on slow contraction or after a damped step.

Symbols
-------
=========  ==============================================================  =============
symbol     meaning                                                         unit
=========  ==============================================================  =============
q          unknowns (35), solved in place                                  m, rad
R          residual of :func:`solver.vehicle.quasistatic.residual_kernel`   N, N m
J, LU      Jacobian dR/dq and its factors                                  N/m, N m/rad
dx         Newton correction                                               m, rad
lam        damping factor of a step                                        -
theta      contraction: |J^-1 R(q + lam dx)| / |dx| in the max_step norm   -
=========  ==============================================================  =============
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..numerics.linalg import lu_factor, lu_solve
from .quasistatic import NB, NCI, NDIAG, NEI, NF, jacobian_kernel, residual_core

__all__ = ["newton_kernel"]


@njit(cache=True)
def _scaled_norm(v, scale):
    """sqrt(sum (v_i / scale_i)^2) [-]."""
    s = 0.0
    for i in range(v.size):
        s += (v[i] / scale[i]) ** 2
    return math.sqrt(s)


@njit(cache=True)
def newton_kernel(
    q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V,
    body, el_i, el_f, arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n,
    h, J, LU, piv, state, tol_f, tol_x, max_step, max_iter, refresh, natural, info,
):
    """Modified Newton on the residual, in place on q (compiled fast path of the stepper).

    J, LU, piv: Jacobian, its factors and pivots, reused across calls while ``state[0]`` is 1
    (set to 1 here after a factorisation; the caller sets 0 to force a new Jacobian).
    Convergence: max |R| <= tol_f and max |dx_i| / tol_x_i <= 1. Steps longer than max_step
    are scaled down, failed steps halved. A step lam dx is accepted when (natural False) the
    Euclidean norm of R falls, or (natural True, Deuflhard's natural monotonicity test) the
    simplified correction with the same factors, J^-1 R(q + lam dx), is shorter than
    (1 - lam / 4) |dx| in the norm scaled by max_step: invariant to the scaling of the
    equations, so the stiff normal contact (~1e9 N/m) does not dominate it. The Jacobian is
    refreshed after a damped step or when the contraction (|R| ratio, or correction ratio)
    exceeds ``refresh``. info: [converged, iterations, jacobians, max |R|, worst equation].
    """
    n = q.size
    Rv = np.empty(n)
    Rn = np.empty(n)
    dx = np.empty(n)
    db = np.empty(n)
    qn_ = np.empty(n)
    diag = np.empty(NDIAG)
    # residual_kernel's work arrays, once per call (residual_core is called directly: a call
    # through residual_kernel costs its allocations and another round of atomic
    # reference-count updates on every array argument)
    every = np.ones(NB, dtype=np.bool_)
    w0, w1 = np.empty((NB, 3, 3)), np.empty((NB, 3, 3))
    w2, w3, w4 = np.empty((NB, 3)), np.empty((NB, 5)), np.empty((NB, 2))
    w5, w6 = np.empty((el_i.shape[0], NEI)), np.empty((4, 2, 2, NCI))
    x0, x1, x2, x3 = np.empty(n), np.empty((NB, 3)), np.empty((NB, 3)), np.empty(4)
    x4, x5 = np.empty(3), np.empty((2, 2, NF))
    nj = 0
    residual_core(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS, k_AS,
                  ctab, r0, creep_law, mu, G, slip, c_n, Rv, diag, every, every, w0, w1, w2, w3,
                  w4, w5, w6, x0, x1, x2, x3, x4, x5)
    fresh = False
    if state[0] == 0:
        jacobian_kernel(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb,
                        F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, h, J)
        LU[:, :] = J
        nj += 1
        fresh = True
        if not lu_factor(LU, piv):
            info[0] = 0.0
            info[1] = 0.0
            info[2] = nj
            return
        state[0] = 1
    it_done = max_iter
    reuse = False  # natural test: db = J^-1 R(q) with the current factors, the next correction
    for it in range(1, max_iter + 1):
        if reuse:
            dx[:] = db
        else:
            lu_solve(LU, piv, Rv, dx)
        nr = 0.0
        n2 = 0.0
        worst = 0
        over = 0.0
        conv_x = 0.0
        for i in range(n):
            dx[i] = -dx[i]
            if abs(Rv[i]) > nr:
                nr = abs(Rv[i])
                worst = i
            n2 += Rv[i] * Rv[i]
            over = max(over, abs(dx[i]) / max_step[i])
            conv_x = max(conv_x, abs(dx[i]) / tol_x[i])
        if not np.isfinite(over):
            it_done = it
            break
        if nr <= tol_f and conv_x <= 1.0:
            for i in range(n):
                q[i] += dx[i]
            info[0] = 1.0
            info[1] = it
            info[2] = nj
            info[3] = nr
            info[4] = worst
            return
        nd = _scaled_norm(dx, max_step) if natural else 0.0
        lam = 1.0 if over <= 1.0 else 1.0 / over
        ok = False
        slow = False
        for _ in range(11):
            for i in range(n):
                qn_[i] = q[i] + lam * dx[i]
            residual_core(qn_, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb,
                          F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, Rn, diag, every,
                          every, w0, w1, w2, w3, w4, w5, w6, x0, x1, x2, x3, x4, x5)
            if natural:
                lu_solve(LU, piv, Rn, db)
                theta = _scaled_norm(db, max_step) / nd
                ok = np.isfinite(theta) and theta < 1.0 - 0.25 * lam
                slow = theta > refresh
            else:
                nn = 0.0
                for i in range(n):
                    nn += Rn[i] * Rn[i]
                ok = nn < n2
                slow = nn > refresh * refresh * n2
            if ok:
                break
            lam *= 0.5
        if not ok:
            if fresh:
                it_done = it
                break
        else:
            for i in range(n):
                q[i] = qn_[i]
                Rv[i] = Rn[i]
        reuse = False
        if (not ok) or (slow and not fresh) or lam < 1.0:
            jacobian_kernel(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f,
                            arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, h, J)
            LU[:, :] = J
            nj += 1
            fresh = True
            if not lu_factor(LU, piv):
                state[0] = 0
                it_done = it
                break
        else:
            fresh = False
            reuse = natural
    nr = 0.0
    worst = 0
    for i in range(n):
        if abs(Rv[i]) > nr:
            nr = abs(Rv[i])
            worst = i
    info[0] = 0.0
    info[1] = it_done
    info[2] = nj
    info[3] = nr
    info[4] = worst
