"""One co-simulation macro step in compiled code: air (RK4 or adaptive), linearised spring forces, vehicle
modified Newton and the exchange's redos, in a single call (the fast path of
:func:`solver.cosim.exchange_step`).

The kernel computes exactly what the Python path does (same operations in the same order, so
the results are bit-identical) as long as every vehicle solve converges in the modified Newton
(:func:`solver.vehicle.modified_newton.newton_kernel`, with its retry from the predictor on a fresh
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

import numpy as np
from numba import njit

from .coupling import _flow_change_kernel, _inputs_kernel, _linearised_kernel
from .pneumatics.network_kernel import rk4_advance
from .pneumatics.network_stiff import stiff_advance
from .vehicle.modified_newton import newton_kernel
from .vehicle.quasistatic import NQ, residual_kernel

__all__ = ["CONVERGED", "FALLBACK", "exchange_kernel"]

CONVERGED = 0  # info[0]: the step is solved
FALLBACK = 1  # info[0]: a vehicle solve needs the Python path (full Newton, retry, halving)


@njit(cache=True)
def _vehicle_step(q0, qd0, h_v, alpha, F, k, O, A, kappa, phi_t, V, body, el_i, el_f, arb,
                  ctab, r0, creep_law, mu, G, fd_step, J, LU, piv, state, tol_f, tol_x,
                  max_step, natural, q_new, qd, info5):
    """:meth:`QuasiStaticStepper.step` without its full-Newton fallback and its diagnostics:
    q_new, qd of the solved step; returns False where the Python stepper would call the full
    Newton."""
    q_pred = q0 + h_v * qd0
    qdn = alpha * qd0
    ih = 0.5 * (1.0 + alpha) / h_v
    q_new[:] = q_pred
    info5[:] = 0.0
    stale = state[0] == 1
    newton_kernel(q_new, q0, qdn, ih, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F, k, ctab,
                  r0, creep_law, mu, G, 0.0, 0.0, fd_step, J, LU, piv, state, tol_f, tol_x,
                  max_step, 40, 0.25, natural, info5)
    if info5[0] != 1.0 and stale and natural:
        nj = info5[2]
        state[0] = 0
        q_new[:] = q_pred
        newton_kernel(q_new, q0, qdn, ih, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F, k,
                      ctab, r0, creep_law, mu, G, 0.0, 0.0, fd_step, J, LU, piv, state, tol_f,
                      tol_x, max_step, 40, 0.25, True, info5)
        info5[2] += nj
    if info5[0] != 1.0:
        return False
    qd[:] = (1.0 + alpha) * (q_new - q0) / h_v - alpha * qd0
    qd[19::5] = 0.0
    return True


@njit(cache=True)
def _air(y, H, n_sub, u, u_star, net, stiff, rtol, atol, h0):
    """Air state at the step end: RK4 in n_sub steps, or (stiff) the adaptive Rosenbrock
    integrator from first step h0 [s]; and the integrator's last step [s] (0 for RK4)."""
    if stiff:
        y_n, _, _, h_last = stiff_advance(y, H, u, u_star, net, rtol, atol, h0)
        return y_n, h_last
    y_n, _ = rk4_advance(y, H, n_sub, u, u_star, net)
    return y_n, 0.0


@njit(cache=True)
def exchange_kernel(y, H, n_sub, stiff, rtol, atol, h0, u, u_star, q0, qd0, h_v, alpha,
                    O, A, kappa, phi_t, V, body, el_i, el_f, arb, ctab, r0, creep_law, mu, G,
                    fd_step, J, LU, piv, state, tol_f, tol_x, max_step, natural,
                    net, n_nodes, iu, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y, kappa_sp,
                    V_add, sg, lg, theta_0, dz_file, dz_new, vent_j, theta_vent,
                    controlled, coupling_iterations, exchange_tol, redo_max,
                    q_out, qd_out, diag_out, y_out, u_out, info):
    """One macro step of :func:`solver.cosim._exchange` (the stepper's solve closure of
    :func:`solver.cosim._advance` included) on the modified-Newton path.

    Writes q_out, qd_out (the stepper's new state), diag_out, y_out (air state at t_{n+1}),
    u_out (inputs of the solved q) and info = [status, Newton iterations, redos, last coupling
    defect [kg/s], last step of the adaptive air integrator in the first pass [s]] (stiff:
    that integrator, RK4 otherwise); status FALLBACK leaves the outputs undefined and J, LU, piv, state
    changed (the caller restores them)."""
    n_in = u.shape[0]
    F = np.empty(4)
    k = np.empty(4)
    info5 = np.zeros(5)
    qd_try = np.empty(NQ)
    q_it = np.empty(NQ)
    u_new = np.empty(n_in)
    info[0] = FALLBACK
    info[1] = 0.0
    info[2] = 0.0
    info[3] = 0.0
    its = 0

    y_star, h_air = _air(y, H, n_sub, u, u_star, net, stiff, rtol, atol, h0)
    _linearised_kernel(y_star, u_star, net, n_nodes, iu, node_a, P_at, sp_i, sp_f, v_x, v_y,
                       a_x, a_y, kappa_sp, V_add, F, k)
    if not _vehicle_step(q0, qd0, h_v, alpha, F, k, O, A, kappa, phi_t, V, body, el_i, el_f,
                         arb, ctab, r0, creep_law, mu, G, fd_step, J, LU, piv, state, tol_f,
                         tol_x, max_step, natural, q_out, qd_out, info5):
        return
    its += int(info5[1])
    _inputs_kernel(q_out, O, A, body, sg, lg, iu, theta_0, dz_file, dz_new, vent_j, theta_vent,
                   u_new)
    n = 0
    change = np.inf
    omega = 1.0
    r_old = np.zeros(n_in)
    defect = 0.0
    while True:
        forced = n < coupling_iterations and change >= 1e-9
        defect = _flow_change_kernel(y_star, u_star, u_new, net, n_nodes) if controlled else 0.0
        if not forced and not (controlled and defect > exchange_tol and n < redo_max):
            break
        r = u_new - u_star
        if controlled:  # Aitken's dynamic relaxation (as in solver.cosim._exchange)
            if n == 0:
                omega = 1.0
            else:
                dr = r - r_old
                den = float(np.dot(dr, dr))
                if den > 0:
                    omega = min(max(-omega * np.dot(r_old, dr) / den, 0.1), 2.0)
                else:
                    omega = 1.0
            r_old = r
        u_star = u_star + (omega if controlled else 1.0) * r
        y_star, _ = _air(y, H, n_sub, u, u_star, net, stiff, rtol, atol, h0)
        _linearised_kernel(y_star, u_star, net, n_nodes, iu, node_a, P_at, sp_i, sp_f, v_x, v_y,
                           a_x, a_y, kappa_sp, V_add, F, k)
        # a redo starts Newton from the previous iterate: with backward differences the old
        # rate only sets the predictor q_n + h_v qd_n, not the equations
        qd_start = (q_out - q0) / h_v if alpha == 0.0 else qd0
        if not _vehicle_step(q0, qd_start, h_v, alpha, F, k, O, A, kappa, phi_t, V, body, el_i,
                             el_f, arb, ctab, r0, creep_law, mu, G, fd_step, J, LU, piv, state,
                             tol_f, tol_x, max_step, natural, q_it, qd_try, info5):
            return
        its += int(info5[1])
        change = np.max(np.abs(q_it - q_out))
        q_out[:] = q_it
        qd_out[:] = qd_try
        _inputs_kernel(q_out, O, A, body, sg, lg, iu, theta_0, dz_file, dz_new, vent_j,
                       theta_vent, u_new)
        n += 1
    # the stepper's diagnostics of the last solve (q_dot = qd_out, its forces F, k)
    R = np.empty(NQ)
    residual_kernel(q_out, q_out, 1.0 * (-qd_out), 1.0, O, A, kappa, phi_t, V, body, el_i,
                    el_f, arb, F, k, ctab, r0, creep_law, mu, G, 0.0, 0.0, R, diag_out)
    y_out[:] = y_star
    u_out[:] = u_new
    info[0] = CONVERGED
    info[1] = its
    info[2] = n
    info[3] = defect
    info[4] = h_air
