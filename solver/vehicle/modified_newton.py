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

from ..numerics.linalg import copy_ordered, lu_factor_sky, lu_solve_sky, sky_pivots
from .fd_jacobian import jacobian_core, jacobian_work
from .quasistatic import NB, NDIAG, NQ, residual_core, residual_work

__all__ = ["ORDER", "newton_core", "newton_kernel", "newton_pivots", "newton_work"]

#: the ordering of the unknowns in the Newton's factors (bodies: 0 carbody, 1-2 bogies, 3-6
#: wheelsets, 5 unknowns each): each bogie after its two wheelsets, the carbody last, so the
#: factors of the Jacobian stay almost as sparse as the Jacobian itself
ORDER = np.concatenate([np.arange(5 * k, 5 * k + 5) for k in (3, 4, 1, 5, 6, 2, 0)])


def newton_pivots() -> np.ndarray:
    """The pivot array (4 NQ, int64) that :func:`newton_core` takes with its factors."""
    return sky_pivots(ORDER)


@njit(cache=True)
def _scaled_norm(v, scale):
    """sqrt(sum (v_i / scale_i)^2) [-]."""
    s = 0.0
    for i in range(v.size):
        s += (v[i] / scale[i]) ** 2
    return math.sqrt(s)


@njit(cache=True)
def newton_work(ne):
    """Work arrays of :func:`newton_core` for a vehicle of ne suspension elements: its own
    (R, trial R, correction, simplified correction, trial state, diagnostics, the all-bodies
    mask, the linear solve's work space), :func:`residual_work`'s and :func:`jacobian_work`'s."""
    n = NQ
    return ((np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(NDIAG),
             np.ones(NB, dtype=np.bool_), np.empty(n)), residual_work(ne), jacobian_work(ne))


@njit(cache=True)
def newton_kernel(
    q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V,
    body, el_i, el_f, arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n,
    h, J, LU, piv, state, tol_f, tol_x, max_step, max_iter, refresh, natural, info,
):
    """:func:`newton_core` with its own work arrays (:func:`newton_work`)."""
    nw, rw, jw = newton_work(el_i.shape[0])
    newton_core(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS, k_AS,
                ctab, r0, creep_law, mu, G, slip, c_n, h, J, LU, piv, state, tol_f, tol_x,
                max_step, max_iter, refresh, natural, info, nw, rw, jw)


@njit(cache=True, _nrt=False)
def newton_core(
    q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V,
    body, el_i, el_f, arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n,
    h, J, LU, piv, state, tol_f, tol_x, max_step, max_iter, refresh, natural, info, nw, rw, jw,
):
    """Modified Newton on the residual, in place on q (compiled fast path of the stepper).

    J, LU, piv: Jacobian, its factors (in the ordering :data:`ORDER`) and pivots
    (:func:`newton_pivots`), reused across calls while ``state[0]`` is 1 (set to 1 here after
    a factorisation; the caller sets 0 to force a new Jacobian).
    Convergence: max |R| <= tol_f and max |dx_i| / tol_x_i <= 1. Steps longer than max_step
    are scaled down, failed steps halved. A step lam dx is accepted when (natural False) the
    Euclidean norm of R falls, or (natural True, Deuflhard's natural monotonicity test) the
    simplified correction with the same factors, J^-1 R(q + lam dx), is shorter than
    (1 - lam / 4) |dx| in the norm scaled by max_step: invariant to the scaling of the
    equations, so the stiff normal contact (~1e9 N/m) does not dominate it. The Jacobian is
    refreshed after a damped step or when the contraction (|R| ratio, or correction ratio)
    exceeds ``refresh``. info: [converged, iterations, jacobians, max |R|, worst equation].
    nw, rw, jw: the work arrays of :func:`newton_work` (compiled without reference counting,
    see :mod:`solver.vehicle.quasistatic`).
    """
    n = q.size
    Rv, Rn, dx, db, qn_, diag, every, ws = nw
    w0, w1, w2, w3, w4, w5, w6, x0, x1, x2, x3, x4, x5 = rw
    nj = 0
    residual_core(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS, k_AS,
                  ctab, r0, creep_law, mu, G, slip, c_n, Rv, diag, every, every, w0, w1, w2, w3,
                  w4, w5, w6, x0, x1, x2, x3, x4, x5)
    fresh = False
    if state[0] == 0:
        jacobian_core(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb,
                      F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, h, J, True, jw, Rv,
                      (w0, w1, w2, w3, w4, w5, w6), True)
        copy_ordered(LU, J, piv)
        nj += 1
        fresh = True
        if not lu_factor_sky(LU, piv):
            info[0] = 0.0
            info[1] = 0.0
            info[2] = nj
            return
        state[0] = 1
    it_done = max_iter
    reuse = False  # natural test: db = J^-1 R(q) with the current factors, the next correction
    for it in range(1, max_iter + 1):
        if reuse:
            for i in range(n):
                dx[i] = db[i]
        else:
            lu_solve_sky(LU, piv, Rv, dx, ws)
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
                lu_solve_sky(LU, piv, Rn, db, ws)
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
            # after an accepted step the last residual call was at the new q (its parts too)
            jacobian_core(q, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f,
                          arb, F_AS, k_AS, ctab, r0, creep_law, mu, G, slip, c_n, h, J, True,
                          jw, Rv, (w0, w1, w2, w3, w4, w5, w6), ok)
            copy_ordered(LU, J, piv)
            nj += 1
            fresh = True
            if not lu_factor_sky(LU, piv):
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
