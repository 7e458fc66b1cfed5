"""One co-simulation macro step in compiled code: air (RK4 or adaptive), linearised spring forces, vehicle
modified Newton and the exchange's redos, in a single call (the fast path of
:func:`solver.cosim.exchange_step`).

The kernel computes exactly what the Python path does (same operations in the same order, so
the results are bit-identical) as long as every vehicle solve converges in the modified Newton
(:func:`solver.vehicle.modified_newton.newton_core`, with its retry from the predictor on a fresh
Jacobian). Anything else (the full Newton with Levenberg-Marquardt fallback, the closed-spring
retry of the controlled exchange, step halving, error messages) stays in Python: the kernel
reports ``FALLBACK`` and the caller restores the Jacobian it was given and runs the Python
path from the start of the step.

Symbols
-------
=========  ==============================================================  =======
symbol     meaning                                                         unit
=========  ==============================================================  =======
y          air state at the step start (masses, link accumulators)         kg
H          air time span of the step, t_{n+1} - t_n                        s
n_sub      RK4 sub-steps over H                                            -
h0         first step of the adaptive air integrator (its last one before)  s
u, u*      network inputs at the step start and of the extrapolated q*     m, rad
q_0, qd_0  vehicle state and rate at the step start                        m, rad, /s
h_v        vehicle step                                                    s
alpha      weight of the previous rate (0: backward differences)           -
F, k       linearised spring forces F_AS - k_AS d* and stiffness k_AS      N, N/m
defect     largest link-flow change between the inputs of q* and of q      kg/s
=========  ==============================================================  =======
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from .coupling import _flow_change_into, _inputs_into, _linearised_into, air_side_work
from .pneumatics.network_kernel import rk4_advance_into
from .pneumatics.network_stiff import stiff_advance_into, stiff_work
from .track_kernel import body_frames, speed_at, step_zone
from .vehicle.fd_jacobian import _copy1, _copy2
from .vehicle.kinematics import body_poses_into, kinematics_work, suspension_kinematics_into
from .vehicle.modified_newton import newton_core, newton_work
from .vehicle.quasistatic import NDIAG, NQ, residual_core

if TYPE_CHECKING:
    from .cosim import _Run
    from .track import Track
    from .vehicle.frames import BodyFrames
    from .vehicle.march import QuasiStaticStepper

__all__ = ["BDF2_GROWTH", "BLOCK_END", "CONVERGED", "DONE", "FALLBACK", "FIRST_LOOSE", "LEVELS",
           "REDO_MAX",
           "CompiledMarch", "compiled_exchange", "exchange_kernel", "exchange_work", "judge_step",
           "lateral_error", "level_step", "march_block", "rate_weight", "step_control"]

REDO_MAX = 6  # redos of one macro step that the controlled exchange may spend
QUAD_GROWTH = 1.5  # largest growth of h_v from step to step for the quadratic q*
LEVELS = 12  # halvings of a step size that the step control may ask for (2^-12 of it)
BDF2_GROWTH = 2.0  # largest h_v/h_prev of a BDF2 step (zero-stable below 1 + sqrt 2)
#: the first vehicle solve of a controlled macro step stops at this multiple of the Newton
#: tolerances (force and step): it only decides whether the air is redone and starts the next
#: solve, and a step always ends on a solve to the full tolerances whose coupling defect is
#: judged again (solver.cosim._exchange). On the 20 km route 9 steps in 10 are redone, so
#: their first solve to the full tolerances was work thrown away (~1 in 7 Newton iterations)
FIRST_LOOSE = 1000.0

CONVERGED = 0  # info[0]: the step is solved
FALLBACK = 1  # info[0]: a vehicle solve needs the Python path (full Newton, retry, halving)


@njit(cache=True)
def rate_weight(alpha, bdf2, h, h_1):
    """alpha [-] of the rates q_dot = (1 + alpha)(q - q_n)/h - alpha qd_n of a vehicle step of
    h [s] after one of h_1 [s] (0: none): the scheme's ``alpha`` (0 backward differences, 1
    the paper's eq. 12), or with ``bdf2`` omega/(1 + omega), omega = h/h_1, where qd_n is the
    slope (q_n - q_{n-1})/h_1 of the step before: then the rates are those of the
    variable-step BDF2 formula, (1 + 2 omega)/(1 + omega) (q - q_n)/h - omega^2/(1 + omega)
    (q_n - q_{n-1})/h. BDF2 falls back to backward differences on the first step and where
    the step grows more than BDF2_GROWTH times."""
    if not bdf2:
        return alpha
    if h_1 <= 0.0 or h > BDF2_GROWTH * h_1:
        return 0.0
    w = h / h_1
    return w / (1.0 + w)


@njit(cache=True, _nrt=False)
def _vehicle_step(q0, qd0, h_v, alpha, F, k, O, A, kappa, phi_t, V, body, el_i, el_f, arb,
                  ctab, r0, creep_law, mu, G, fd_step, J, LU, piv, state, tol_f, tol_x,
                  max_step, natural, q_new, qd, info5, start, vw, q_pred, qdn):
    """:meth:`QuasiStaticStepper.step` without its full-Newton fallback and its diagnostics:
    q_new, qd of the solved step; returns False where the Python stepper would call the full
    Newton. Newton starts from the predictor q0 + h_v qd0, or from ``start`` if it is not
    empty. q_pred, qdn (NQ): work arrays."""
    for i in range(q0.shape[0]):
        q_pred[i] = q0[i] + h_v * qd0[i] if start.shape[0] == 0 else start[i]
        qdn[i] = alpha * qd0[i]
    ih = 0.5 * (1.0 + alpha) / h_v
    _copy1(q_new, q_pred)
    for i in range(info5.shape[0]):
        info5[i] = 0.0
    stale = state[0] == 1
    newton_core(q_new, q0, qdn, ih, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F, k, ctab,
                r0, creep_law, mu, G, 0.0, 0.0, fd_step, J, LU, piv, state, tol_f, tol_x,
                max_step, 40, 0.25, natural, info5, vw[0], vw[1], vw[2])
    if info5[0] != 1.0 and stale and natural:
        nj = info5[2]
        state[0] = 0
        _copy1(q_new, q_pred)
        newton_core(q_new, q0, qdn, ih, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F, k,
                    ctab, r0, creep_law, mu, G, 0.0, 0.0, fd_step, J, LU, piv, state, tol_f,
                    tol_x, max_step, 40, 0.25, True, info5, vw[0], vw[1], vw[2])
        info5[2] += nj
    if info5[0] != 1.0:
        return False
    for i in range(q0.shape[0]):
        qd[i] = (1.0 + alpha) * (q_new[i] - q0[i]) / h_v - alpha * qd0[i]
    for j in range(4):
        qd[19 + 5 * j] = 0.0
    return True


@njit(cache=True, _nrt=False)
def _air(y, H, n_sub, u, u_star, net, stiff, rtol, atol, h0, aw):
    """Air state at the step end into ``aw[0][0]`` (``aw``: the work arrays of
    :func:`solver.pneumatics.network_stiff.stiff_work`): RK4 in n_sub steps, or (stiff) the
    adaptive Rosenbrock integrator from first step h0 [s]; returns the integrator's last step
    [s] (0 for RK4). It returns no array, so a caller compiled without reference counting
    takes none it would have to release."""
    if stiff:
        _, h_last = stiff_advance_into(y, H, u, u_star, net, rtol, atol, h0, aw[8], aw)
        return h_last
    y_n = aw[0][0]
    _copy1(y_n, y)
    rk4_advance_into(y_n, H, n_sub, u, u_star, net, aw[0][1], aw[9])
    return 0.0


@njit(cache=True)
def exchange_work(n_y, n_in, n_nodes, net):
    """Work arrays (xw, xk) of :func:`exchange_kernel` for an air state of n_y entries, n_in
    network inputs and n_nodes nodes: those of its air side
    (:func:`solver.coupling.air_side_work`) and its own (forces and stiffnesses of the
    springs, Newton counters, trial solutions, relaxed inputs and their residuals, the
    diagnostics' residual, predictor and rates, the first solve's step tolerances)."""
    xk = (np.empty(4), np.empty(4), np.zeros(5), np.empty(NQ), np.empty(NQ), np.empty(n_in),
          np.empty(n_in), np.empty(n_in), np.empty(n_in), np.empty(NQ), np.empty(NQ),
          np.empty(NQ), np.empty(NQ), np.empty(0), np.empty(NQ), np.empty(NQ))
    return air_side_work(n_y, n_nodes, net), xk


@njit(cache=True, _nrt=False)
def exchange_kernel(y, H, n_sub, stiff, rtol, atol, h0, u, u_star, q0, qd0, h_v, alpha,
                    slope, O, A, kappa, phi_t, V, body, el_i, el_f, arb, ctab, r0, creep_law, mu, G,
                    fd_step, J, LU, piv, state, tol_f, tol_x, max_step, natural,
                    net, n_nodes, iu, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y, kappa_sp,
                    V_add, sg, lg, theta_0, dz_file, dz_new, vent_j, theta_vent,
                    controlled, coupling_iterations, exchange_tol, redo_max,
                    q_out, qd_out, diag_out, y_out, u_out, info, vw, aw, xw, xk):
    """One macro step of :func:`solver.cosim._exchange` (the stepper's solve closure of
    :func:`solver.cosim._advance` included) on the modified-Newton path.

    Writes q_out, qd_out (the stepper's new state: the rate, or with ``slope`` the slope
    (q - q_0)/h_v that BDF2 steps take as their qd_0), diag_out, y_out (air state at t_{n+1}),
    u_out (inputs of the solved q) and info = [status, Newton iterations, redos, last coupling
    defect [kg/s], last step of the adaptive air integrator in the first pass [s] (stiff:
    that integrator, RK4 otherwise), Jacobians evaluated]; vw, aw: the work arrays of the
    vehicle Newton (:func:`solver.vehicle.modified_newton.newton_work`) and of the adaptive
    air integrator (:func:`solver.pneumatics.network_stiff.stiff_work`); xw, xk: those of
    the air side and of this kernel (:func:`exchange_work`); status FALLBACK leaves the
    outputs undefined and J, LU, piv, state changed (the caller restores them). With the
    controlled exchange, no forced coupling iterations and rates that start a redo from the
    previous iterate (BDF2 slope or backward differences) the first solve is made to
    FIRST_LOOSE times the tolerances and, where no redo follows, finished to the full ones
    before the defect is judged again (the Python path's ``loose``)."""
    n_in = u.shape[0]
    (F, k, info5, qd_try, q_it, u_new, u_st, r, r_old, R, nqd, q_pred, qdn, no_start,
     qd_start, tol_x1) = xk
    # the first solve to FIRST_LOOSE times the tolerances (controlled exchange, no forced
    # coupling iterations), finished to the full ones where no redo follows; not with the
    # paper's rates, whose finish (like their redo) starts again from the predictor
    loose = controlled and coupling_iterations == 0 and (slope or alpha == 0.0)
    tol_f1 = tol_f * FIRST_LOOSE if loose else tol_f
    for i in range(NQ):
        tol_x1[i] = tol_x[i] * FIRST_LOOSE if loose else tol_x[i]
    for i in range(n_in):
        u_st[i] = u_star[i]  # relaxed below in place; the caller's array stays as it was
        r_old[i] = 0.0
    u_star = u_st
    info[0] = FALLBACK
    info[1] = 0.0
    info[2] = 0.0
    info[3] = 0.0
    info[5] = 0.0
    its = 0
    jac = 0

    h_air = _air(y, H, n_sub, u, u_star, net, stiff, rtol, atol, h0, aw)
    y_star = aw[0][0]  # the air state at t_{n+1} of this pass (and of each redo below)
    _linearised_into(y_star, u_star, net, iu, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y,
                     kappa_sp, V_add, F, k, xw)
    if not _vehicle_step(q0, qd0, h_v, alpha, F, k, O, A, kappa, phi_t, V, body, el_i, el_f,
                         arb, ctab, r0, creep_law, mu, G, fd_step, J, LU, piv, state, tol_f1,
                         tol_x1, max_step, natural, q_out, qd_out, info5, no_start, vw, q_pred,
                         qdn):
        return
    its += int(info5[1])
    jac += int(info5[2])
    _inputs_into(q_out, O, A, body, sg, lg, iu, theta_0, dz_file, dz_new, vent_j, theta_vent,
                 u_new, xw[2], xw[3], xw[8])
    n = 0
    change = np.inf
    omega = 1.0
    defect = 0.0
    while True:
        forced = n < coupling_iterations and change >= 1e-9
        defect = _flow_change_into(y_star, u_star, u_new, net, xw) if controlled else 0.0
        redo = forced or (controlled and defect > exchange_tol and n < redo_max)
        if not redo and not loose:
            break
        if redo:  # the air again with the inputs of the solved q
            loose = False
            for i in range(n_in):
                r[i] = u_new[i] - u_star[i]
            if controlled:  # Aitken's dynamic relaxation (as in solver.cosim._exchange)
                if n == 0:
                    omega = 1.0
                else:
                    den = 0.0
                    num = 0.0
                    for i in range(n_in):  # dr = r - r_old: <dr, dr>, <r_old, dr>
                        dri = r[i] - r_old[i]
                        den += dri * dri
                        num += r_old[i] * dri
                    if den > 0:
                        omega = min(max(-omega * num / den, 0.1), 2.0)
                    else:
                        omega = 1.0
                for i in range(n_in):
                    r_old[i] = r[i]
            w_r = omega if controlled else 1.0
            for i in range(n_in):
                u_star[i] = u_star[i] + w_r * r[i]
            _air(y, H, n_sub, u, u_star, net, stiff, rtol, atol, h0, aw)
            _linearised_into(y_star, u_star, net, iu, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x,
                             a_y, kappa_sp, V_add, F, k, xw)
        else:  # no redo after the loose first solve: finish it to the full tolerances
            loose = False
        # a redo (or the finish) starts Newton from the previous iterate: with backward
        # differences the old rate only sets the predictor q_n + h_v qd_n, not the equations;
        # a BDF2 step's qd_n enters its equations, so it is given the start itself
        for i in range(NQ):
            qd_start[i] = (q_out[i] - q0[i]) / h_v if alpha == 0.0 else qd0[i]
        start = q_out if slope and alpha != 0.0 else no_start
        if not _vehicle_step(q0, qd_start, h_v, alpha, F, k, O, A, kappa, phi_t, V, body, el_i,
                             el_f, arb, ctab, r0, creep_law, mu, G, fd_step, J, LU, piv, state,
                             tol_f, tol_x, max_step, natural, q_it, qd_try, info5,
                             start, vw, q_pred, qdn):
            return
        its += int(info5[1])
        jac += int(info5[2])
        dq = 0.0
        for i in range(NQ):
            dq = max(dq, abs(q_it[i] - q_out[i]))
            q_out[i] = q_it[i]
            qd_out[i] = qd_try[i]
        _inputs_into(q_out, O, A, body, sg, lg, iu, theta_0, dz_file, dz_new, vent_j,
                     theta_vent, u_new, xw[2], xw[3], xw[8])
        if redo:
            change = dq
            n += 1
    # the stepper's diagnostics of the last solve (q_dot = qd_out, its forces F, k)
    for i in range(NQ):
        nqd[i] = 1.0 * (-qd_out[i])
    every, rw = vw[0][6], vw[1]  # residual_kernel's call, with the Newton's work arrays
    residual_core(q_out, q_out, nqd, 1.0, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F, k,
                  ctab, r0, creep_law, mu, G, 0.0, 0.0, R, diag_out, every, every, rw[0], rw[1],
                  rw[2], rw[3], rw[4], rw[5], rw[6], rw[7], rw[8], rw[9], rw[10], rw[11], rw[12])
    if slope:
        for i in range(NQ):
            qd_out[i] = (q_out[i] - q0[i]) / h_v
        for j in range(4):
            qd_out[19 + 5 * j] = 0.0
    _copy1(y_out, y_star)
    _copy1(u_out, u_new)
    info[0] = CONVERGED
    info[1] = its
    info[2] = n
    info[3] = defect
    info[4] = h_air
    info[5] = jac


@njit(cache=True)
def extrapolate_q(q, q_1, h_1, q_2, h_2, h, quadratic, out):
    """q* at t_n + h [s] into ``out``: from q at t_n and q_1 at t_n - h_1 linearly, or, with
    ``quadratic`` and q_2 at t_n - h_1 - h_2 (h_2 > 0), through all three (Newton's divided
    differences). h_1 <= 0: no past, q* = q. The quadratic is taken only while no step grows
    beyond QUAD_GROWTH times the one before (h <= QUAD_GROWTH h_1, h_1 <= QUAD_GROWTH h_2: a
    curvature read from short steps says little about a long one, and the weight of q_2
    grows as h_2 shrinks)."""
    if h_1 <= 0.0:
        _copy1(out, q)
    elif quadratic and h_2 > 0.0 and h <= QUAD_GROWTH * h_1 and h_1 <= QUAD_GROWTH * h_2:
        for i in range(q.shape[0]):
            d1 = (q[i] - q_1[i]) / h_1
            d2 = (d1 - (q_1[i] - q_2[i]) / h_2) / (h_1 + h_2)
            out[i] = q[i] + h * d1 + h * (h + h_1) * d2
    else:
        for i in range(q.shape[0]):
            out[i] = q[i] + (q[i] - q_1[i]) * (h / h_1)


@njit(cache=True)
def lateral_error(q_new, q, q_1, h, h_1, q_2, h_2, second_order):
    """Estimated local error [m] of a vehicle step of h [s] from q to q_new, on the wheelsets'
    lateral displacements: the distance d of q_new from the extrapolation of the past
    solutions (q at t_n, q_1 at t_n - h_1, q_2 at t_n - h_1 - h_2 [s]) times the ratio of the
    scheme's error constant to the extrapolation's. Backward differences: the straight line
    through q_1 and q misses by h (h + h_1)/2 q'', the step's error is h^2/2 q'', so the
    error is h/(h + h_1) d. ``second_order`` (a BDF2 step, h_2 > 0): the parabola through
    q_2, q_1 and q misses by h (h + h_1)(h + h_1 + h_2)/6 q''', the BDF2 step's error is
    h^2 (h + h_1)^2/(6 (2 h + h_1)) q''' (2/9 h^3 q''' for equal steps), so the error is
    h (h + h_1)/((2 h + h_1)(h + h_1 + h_2)) d. 0 without a previous step (h_1 <= 0).
    d holds the step's own error as well as the extrapolation's miss (the same sign where the
    motion is not stiff), so the estimate is conservative: it is the error times 1.5 (BE) or
    11/9 (BDF2) on equal steps, and the tolerance acts as about tol/1.5 .. tol/1.2."""
    if h_1 <= 0.0:
        return 0.0
    quad = second_order and h_2 > 0.0
    e = 0.0
    for k in range(3, 7):  # wheelsets 1..4 are bodies 3..6, y is their first unknown
        i = 5 * k
        d1 = (q[i] - q_1[i]) / h_1
        p = q[i] + h * d1
        if quad:
            p += h * (h + h_1) * (d1 - (q_1[i] - q_2[i]) / h_2) / (h_1 + h_2)
        d = abs(q_new[i] - p)
        if d > e:
            e = d
    if quad:
        return h * (h + h_1) / ((2.0 * h + h_1) * (h + h_1 + h_2)) * e
    return h / (h + h_1) * e


@njit(cache=True)
def level_step(h_zone, level, h_v_min):
    """The step [s] at ``level`` of the step control in a zone of step ``h_zone`` [s]:
    h_zone / 2^level, not below ``h_v_min`` [s] (a level reached in a zone of long steps may
    carry into one of short steps)."""
    h = h_zone * 0.5 ** level
    if h < h_v_min <= h_zone:
        h = h_v_min
    return h


@njit(cache=True)
def step_control(err, tol, level, h_v, h_v_min, second_order):
    """The step control's verdict on a solved step of h_v [s] taken at ``level`` (the step
    size is the zone's h_v / 2^level) with estimated local error ``err`` [m]: (retake, next
    level). Above ``tol`` [m] the step is taken again at half its size (while that stays >=
    ``h_v_min`` [s] and level < LEVELS); a step whose error would stay below tol at twice
    the size (err <= tol/4, the error growing as h^2; ``second_order``: tol/8, as h^3) lets
    the next one be twice as long. tol = 0: no control."""
    if tol <= 0.0:
        return False, level
    if err > tol and level < LEVELS and 0.5 * h_v >= h_v_min:
        return True, level + 1
    if err <= (0.125 if second_order else 0.25) * tol and level > 0:
        return False, level - 1
    return False, level


@njit(cache=True)
def judge_step(q_new, q, q_1, h, h_1, q_2, h_2, alpha, bdf2, tol, level, h_v_min):
    """The step control on a solved step of h [s] taken with rate weight ``alpha``
    (:func:`rate_weight`), for both drivers: a BDF2 step (``bdf2``, alpha > 0, a third past
    solution) is judged by the second-order estimate of :func:`lateral_error`, any other by
    the first-order one; returns :func:`step_control`'s (retake, next level)."""
    second = bdf2 and alpha > 0.0 and h_2 > 0.0
    err = lateral_error(q_new, q, q_1, h, h_1, q_2, h_2, second)
    return step_control(err, tol, level, h, h_v_min, second)


DONE = 2  # march_block: the end of the track is reached
BLOCK_END = 3  # march_block: n_max steps taken


@njit(cache=True, _nrt=False)
def _copy_row(dst, r, src):
    """dst[r, :] = src, by index (see :func:`solver.vehicle.fd_jacobian._copy1`; the row is
    not taken as a view, which the march would reference-count)."""
    for i in range(src.shape[0]):
        dst[r, i] = src[i]


@njit(cache=True)
def march_block(n_max, s1, x_off, h_v_max, h_v_transition, tab, G_c, length, sp, V_const,
                st, q, q_prev, q_prev2, qd, y, u, rates, veh, newton, J, LU, piv, state, Jb,
                LUb, pivb,
                stateb, air, air_method, inputs, vent, theta_vent, exchange, ctl, rows, row0,
                info):
    """Up to n_max macro steps of :func:`solver.cosim.run_track` in one call: step size, body
    frames, extrapolated q*, :func:`exchange_kernel` and the recorded row of each step, with
    the same operations as the Python loop (results bit-identical).

    st = [t [s], s_c [m], h_prev [s], h_prev2 [s], level of the step control] (a step of 0:
    none yet; :func:`step_control`, ``ctl`` = (step_tol [m], h_v_min [s])); q, q_prev, q_prev2
    (the solutions of the last three steps, for :func:`extrapolate_q`), qd (the stepper's
    rate), y, u are the state, updated in place after each completed step; rows = the
    recording arrays (sc, q, diag, d_A, theta, y, u, Rg, Ab), written from row0; rates =
    (alpha, bdf2) of :func:`rate_weight`. Stops at the
    track end s1 [m] (info[1] = DONE), after n_max steps (BLOCK_END), or before a step the
    compiled exchange cannot take (FALLBACK; J, LU, piv, state are then as before that step,
    also kept in Jb .. stateb while a step runs). info = [steps done, status, Newton
    iterations, redos, largest coupling defect [kg/s], last step of the adaptive air
    integrator [s], steps retaken by the step control, Jacobians evaluated] (accumulated)."""
    work = march_work(x_off.shape[0], q.shape[0], rows[2].shape[1], y.shape[0], u.shape[0])
    vw = newton_work(veh[1].shape[0])  # once per block: the Newton's work arrays
    aw = stiff_work(y.shape[0], u.shape[0], air[0])  # and the air integrator's
    xw, xk = exchange_work(y.shape[0], u.shape[0], air[1], air[0])  # and the exchange's
    march_core(n_max, s1, x_off, h_v_max, h_v_transition, tab, G_c, length, sp, V_const,
               st, q, q_prev, q_prev2, qd, y, u, rates, veh, newton, J, LU, piv, state, Jb,
               LUb, pivb, stateb, air, air_method, inputs, vent, theta_vent, exchange, ctl,
               rows, row0, info, work, vw, aw, xw, xk)


@njit(cache=True)
def march_work(nb, n_q, n_diag, n_y, n_u):
    """Work arrays of :func:`march_core` for nb bodies, n_q unknowns, n_diag diagnostics, an
    air state of n_y entries and n_u network inputs: the bodies' frames (O, A, kappa, phi_t,
    s), the exchange's outputs (q, qd, diag, y, u), q* and its inputs, the exchange's info,
    the spring deflections and lever angles with their kinematics' work, and the rotation
    scratch of the body poses."""
    return (np.empty((nb, 3)), np.empty((nb, 3, 3)), np.empty(nb), np.empty(nb), np.empty(nb),
            np.empty(n_q), np.empty(n_q), np.empty(n_diag), np.empty(n_y), np.empty(n_u),
            np.empty(n_u), np.empty(n_q), np.zeros(6), np.empty(4), np.empty(4),
            kinematics_work(), np.empty((1, 3, 3)))


@njit(cache=True, _nrt=False)
def march_core(n_max, s1, x_off, h_v_max, h_v_transition, tab, G_c, length, sp, V_const,
               st, q, q_prev, q_prev2, qd, y, u, rates, veh, newton, J, LU, piv, state, Jb,
               LUb, pivb, stateb, air, air_method, inputs, vent, theta_vent, exchange, ctl,
               rows, row0, info, work, vw, aw, xw, xk):
    """The loop of :func:`march_block` on the work arrays it allocates (``work``: those of
    :func:`march_work`; vw, aw, xw, xk those of
    :func:`exchange_kernel`), compiled without reference counting (see
    :mod:`solver.vehicle.quasistatic`): the arrays of every call in the loop are not counted
    in and out at each step."""
    body = veh[0]
    h_a, stiff, rtol, atol = air_method
    sg, lg, theta_0, dz_file, dz_new = inputs
    nb = x_off.shape[0]
    (O, A, kap, phi, s_b, q_out, qd_out, diag, y_out, u_out, u_star, q_star, ix, dA, th, kw,
     Arel) = work
    info[1] = BLOCK_END
    n_done = 0
    while n_done < n_max:
        t, s_c = st[0], st[1]
        if not s_c < s1 - 1e-9:
            info[1] = DONE
            return
        V = speed_at(s_c, sp, length, V_const)
        for j in range(nb):
            s_b[j] = s_c + x_off[j]
        h_v = h_v_transition if step_zone(s_b, sp, length, V * h_v_max + 1e-9) else h_v_max
        level = int(st[4])
        h_v = level_step(h_v, level, ctl[1])
        ds = min(V * h_v, s1 - s_c)
        Va, Vb = speed_at(s_c, sp, length, V_const), speed_at(s_c + ds, sp, length, V_const)
        h_v = ds / max(0.5 * (Va + Vb), 1e-6)
        s_n = s_c + ds
        body_frames(s_n, x_off, tab, G_c, length, O, A, kap, phi, s_b)
        extrapolate_q(q, q_prev, st[2], q_prev2, st[3], h_v, exchange[0], q_star)
        t_n = t + h_v
        vent_j = vent[0] if vent[0] >= 0 and t_n >= vent[1] - 1e-12 else -1
        _inputs_into(q_star, O, A, body, sg, lg, air[2], theta_0, dz_file, dz_new, vent_j,
                     theta_vent, u_star, xw[2], xw[3], xw[8])
        H = t_n - t
        n_sub = max(1, int(math.ceil(H / h_a - 1e-9)))
        _copy2(Jb, J)
        _copy2(LUb, LU)
        _copy1(pivb, piv)
        _copy1(stateb, state)
        alpha = rate_weight(rates[0], rates[1], h_v, st[2])
        exchange_kernel(y, H, n_sub, stiff, rtol, atol, info[5], u, u_star, q, qd, h_v, alpha,
                        rates[1], O, A, kap, phi, Vb, *veh, J, LU, piv, state, *newton, *air, sg, lg,
                        theta_0, dz_file, dz_new, vent_j, theta_vent, *exchange, q_out, qd_out,
                        diag, y_out, u_out, ix, vw, aw, xw, xk)
        retake = False
        if ix[0] == CONVERGED:
            retake, st[4] = judge_step(q_out, q, q_prev, h_v, st[2], q_prev2, st[3], alpha,
                                       rates[1], ctl[0], level, ctl[1])
        if ix[0] != CONVERGED or retake:
            _copy2(J, Jb)
            _copy2(LU, LUb)
            _copy1(piv, pivb)
            _copy1(state, stateb)
        if ix[0] != CONVERGED:
            info[1] = FALLBACK
            return
        if retake:  # the work counts, the step does not
            info[2] += ix[1]
            info[3] += ix[2]
            info[6] += 1
            info[7] += ix[5]
            continue
        info[2] += ix[1]
        info[3] += ix[2]
        info[4] = max(info[4], ix[3])
        info[5] = ix[4]
        info[7] += ix[5]
        _copy1(q_prev2, q_prev)
        st[3] = st[2]
        _copy1(q_prev, q)
        _copy1(q, q_out)
        _copy1(qd, qd_out)
        _copy1(y, y_out)
        _copy1(u, u_out)
        st[0] = t + h_v
        st[1] = s_n
        st[2] = h_v
        # the recorded row (solver.cosim._Run.record)
        r = row0 + int(info[0])
        rows[0][r, 0] = st[0]
        rows[0][r, 1] = s_n
        rows[0][r, 2] = Vb
        rows[0][r, 3] = kap[0]
        rows[0][r, 4] = phi[0]
        _copy_row(rows[1], r, q)
        _copy_row(rows[2], r, diag)
        suspension_kinematics_into(q, O, A, body, sg, lg, dA, th, kw)
        _copy_row(rows[3], r, dA)
        for j in range(4):
            rows[4][r, j] = th[j] + theta_0[j]
        _copy_row(rows[5], r, y)
        _copy_row(rows[6], r, u)
        body_poses_into(q, O, A, body, rows[7][r], rows[8][r], Arel)
        info[0] += 1
        n_done += 1


# -- Python drivers ---------------------------------------------------------------------------
def compiled_exchange(run: _Run, stepper: QuasiStaticStepper, fr: BodyFrames, y: np.ndarray,
                      t: float, t_n: float, h_v: float, u: np.ndarray, u_star: np.ndarray,
                      alpha: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | bool | None:
    """The quick attempt of a track step (:func:`solver.cosim.exchange_step` with the modified
    Newton only, no closed-spring retry) in one compiled call (:func:`exchange_kernel`):
    (q, diag, y at t_n, inputs of q); False when it fails (the step needs a halving or the
    full Newton; the stepper's Jacobian is then restored); None when it cannot run (no
    Jacobian yet). ``alpha`` [-]: the step's rate weight (:func:`rate_weight`)."""
    if stepper._J is None:
        return None
    saved = (stepper._J.copy(), stepper._LU.copy(), stepper._piv.copy(), stepper._state.copy())
    H = float(t_n - t)
    n_sub = max(1, int(math.ceil(H / run.sc.solver.h_a - 1e-9)))
    j, t_vent = run.vent_args
    vent_j = j if j >= 0 and t_n >= t_vent - 1e-12 else -1
    q_out, qd_out = np.empty(NQ), np.empty(NQ)
    diag, y_out, u_out = np.empty(NDIAG), np.empty_like(y), np.empty_like(u)
    info = np.zeros(6)
    try:
        exchange_kernel(y, H, n_sub, *run.air_method_args, run.h_air, u, u_star, stepper.q,
                        stepper.qd, h_v, alpha, run.bdf2, fr.O, fr.A, fr.kappa, fr.phi_t, float(fr.V),
                        *run.vehicle_args, stepper._J, stepper._LU, stepper._piv,
                        stepper._state, stepper.tol_f, *run.newton_args,
                        stepper.damping == "natural", *run.air_args, *run.input_args, vent_j,
                        run.cp._theta_vent, *run.exchange_args, q_out, qd_out, diag, y_out,
                        u_out, info, *run.kernel_work(y.shape[0], u.shape[0]))
    except (ZeroDivisionError, FloatingPointError, np.linalg.LinAlgError):
        info[0] = FALLBACK
    if info[0] != CONVERGED:
        stepper._J[:], stepper._LU[:], stepper._piv[:], stepper._state[:] = saved
        return False
    stepper.q, stepper.qd = q_out, qd_out
    run.newton_its += int(info[1])
    run.redos += int(info[2])
    run.max_defect = max(run.max_defect, float(info[3]))
    run.h_air = float(info[4])
    run.jacobians += int(info[5])
    return q_out, diag, y_out, u_out


class CompiledMarch:
    """The compiled march of a track run (:func:`march_block`): its state
    arrays and constant arguments."""

    def __init__(self, run: _Run, stepper: QuasiStaticStepper, track: Track, s1: float) -> None:
        self.run, self.stepper, self.track, self.s1 = run, stepper, track, s1
        self.newton = (stepper.tol_f, *run.newton_args, stepper.damping == "natural")
        self.air_method = (run.sc.solver.h_a, *run.air_method_args)
        self.V_const = math.nan if track._V_const is None else float(track._V_const)
        self.backup = (np.empty((NQ, NQ)), np.empty((NQ, NQ)), np.empty(4 * NQ, np.int64),
                       np.empty(1, np.int64))
        self.info = np.zeros(8)
        self.ctl = (run.sc.solver.step_tol, run.sc.solver.h_v_min)

    def run_steps(self, n_max: int, q, q_prev, h_prev, past2, y, u, t: float, s_c: float):
        """Up to n_max steps from the given state (past2 = (q_prev2, h_prev2) or None, the step
        before q_prev); returns (status, q, q_prev, h_prev, past2, y, u, t, s_c) after the steps
        taken (status DONE, BLOCK_END or FALLBACK: the next step needs the Python path)."""
        run, sp = self.run, self.stepper
        buf = run.buf
        buf.reserve(n_max)
        st = np.array([t, s_c, 0.0 if h_prev is None else h_prev,
                       0.0 if past2 is None else past2[1], float(run.level)])
        qa, qpa, qda = q.copy(), (q if q_prev is None else q_prev).copy(), sp.qd.copy()
        qp2 = (qpa if past2 is None else past2[0]).copy()
        ya, ua = y.copy(), u.copy()
        info = self.info
        info[:] = 0.0
        info[5] = run.h_air
        Jb, LUb, pivb, stateb = self.backup  # the state to restore if a step raises
        Jb[:], LUb[:], pivb[:], stateb[:] = sp._J, sp._LU, sp._piv, sp._state
        rows = tuple(buf.a[k] for k in ("sc", "q", "diag", "d_A", "theta", "y", "u", "Rg", "Ab"))
        try:
            march_block(n_max, self.s1, run.model.arrays.x_off, run.sc.solver.h_v_max,
                        run.sc.solver.h_v_transition, self.track._tab,
                        self.track.contact_distance, self.track._length, self.track._speed_tab,
                        self.V_const, st, qa, qpa, qp2, qda, ya, ua, (run.alpha, run.bdf2),
                        run.vehicle_args,
                        self.newton, sp._J, sp._LU, sp._piv, sp._state, *self.backup,
                        run.air_args, self.air_method, run.input_args, run.vent_args,
                        run.cp._theta_vent, run.exchange_args, self.ctl, rows, buf.n, info)
        except (ZeroDivisionError, FloatingPointError, np.linalg.LinAlgError):
            sp._J[:], sp._LU[:], sp._piv[:], sp._state[:] = Jb, LUb, pivb, stateb
            info[1] = FALLBACK
        n = int(info[0])
        buf.n += n
        run.steps += n
        run.newton_its += int(info[2])
        run.redos += int(info[3])
        run.max_defect = max(run.max_defect, float(info[4]))
        run.h_air = float(info[5])
        run.rejections += int(info[6])
        run.jacobians += int(info[7])
        run.level = int(st[4])
        if n == 0:
            return int(info[1]), q, q_prev, h_prev, past2, y, u, t, s_c
        sp.q, sp.qd = qa.copy(), qda.copy()
        past2 = (qp2, float(st[3])) if st[3] > 0.0 else None
        return int(info[1]), qa, qpa, float(st[2]), past2, ya, ua, float(st[0]), float(st[1])
