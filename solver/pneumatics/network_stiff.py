"""Stiff-aware, error-controlled integrator of the air network (an option beside fixed-step RK4).

The volume masses of the air network relax through the spring-reservoir orifices with time
constants down to ~1.5 ms (Jacobian eigenvalues to about -650 1/s near equal pressures), so
explicit RK4 is stability-limited to h_a ~ 4 ms, while the slow dynamics (levelling-valve flows
driven by the lever angles, DPVs cracking at dP_set) vary over 0.1-10 s. :func:`stiff_advance`
integrates one macro step with RODAS3 (Sandu et al. 1997): a 4-stage, order-3 Rosenbrock method
with an embedded order-2 estimate, L-stable and stiffly accurate, so a step of tens of ms damps
the fast orifice modes instead of ringing on them. Each step costs 3 RHS evaluations, one finite-
difference Jacobian of the link flows w.r.t. the volume masses (one RHS per colour of the volume
graph: volumes that share no link are perturbed together, 2 colours for the vehicle network), one
for the time derivative of the flows (the inputs are linear in time) and one LU of an nv x nv
matrix. The step size is controlled on the volume masses (RMS of err_i / (atol + rtol |m_i|))
with the standard controller h_new = h min(6, max(0.2, 0.9 err^(-1/3))), h <= H. The input
rates change at every t_n, which starts a fast orifice transient; the embedded estimate
underrates it when h |lambda| >> 1 (both formulas damp it), so the first step of a macro step
(and of each LV sub-interval) is capped at FIRST_Z / rho, rho = Gershgorin bound of the mass
Jacobian (~3 ms for the vehicle network), and the controller grows the steps from there (a
vehicle macro step of 0.1-0.5 s takes 4-6 steps, ~25-35 RHS evaluations, against 400-2000 for
RK4 at 1 ms; the pressures stay within ~1e-8 .. 2e-7 of RK4 at 1 ms with the defaults).

Mass bookkeeping. Every stage derivative (RHS, Jacobian columns, time derivative) is built from
link-space quantities (flows q, dq/dm, dq/dt) mapped to the state by the same incidence as the
kernel (volume masses and the +/- accumulators of each link), so each stage increment K_i keeps
the linear invariants of the state (for each volume: m_i minus the net inflow its links'
accumulators record), and so does the new state y + sum M_i K_i: every volume mass changes by
exactly what the accumulators say entered and left it, and the total by boundary supply minus
exhaust (to rounding; a two-port flow of exactly 0 books its derivative on M+, as the kernel
would book a flow of that sign).

Non-smoothness. The LV flow is zero inside |theta| <= theta_dz and piecewise linear in theta
beyond (its table); theta is linear in time inside a macro step, so the times where it crosses
+-theta_dz (and 0 when theta_dz = 0, where the three-port path switches) and the table knots are
known in advance: the macro step is split there and no Rosenbrock step straddles a crossing (the
inputs of a stage are also evaluated a hair, 1e-10 of the macro step, inside its sub-interval, so
a jump of the table at theta_dz is seen from the correct side). Pressure-driven switches (DPV
cracking, orifice linear band, compressor cut-off) are left to the error control. A step that
fails (a non-finite or non-positive mass) is rejected and halved; should the step fall below
1e-9 H the rest of the sub-interval is done by RK4 at h_a = 1 ms (counted in ``stats[4]``).

Symbols
-------
========  =========================================================  ========  =================
symbol    meaning                                                    unit      source
========  =========================================================  ========  =================
y         state [m_1..m_nv, M+_1..M+_nl, M-_1..M-_nl]                kg        network_kernel
m         air mass of a volume                                       kg        paper eq. 6
M+, M-    cumulative mass through a link in its +/- direction        kg        network_kernel
q         link mass flow                                             kg/s      paper q_A, q_L, q_D
u         input vector (d_A [m], theta_L [rad], ...), linear in t    SI
H         macro step t_{n+1} - t_n                                   s
s         fraction of the macro step (t - t_n)/H                     -
h         Rosenbrock step (<= H)                                     s
h0        first step tried (<= 0: 1 ms)                              s
J         d(dy/dt)/dm, built from dq/dm (nv columns)                 1/s
f_t       d(dy/dt)/dt at fixed y (inputs linear in time)             kg/s^2
gamma     diagonal coefficient of RODAS3 (1/2)                       -         Sandu et al. 1997
K_i       stage increments (G K_i = f(Y_i) + sum C_ij/h K_j + ...)   kg
err       RMS of the embedded estimate K_4 / (atol + rtol |m|)       -
rtol      relative tolerance on the volume masses                    -
atol      absolute tolerance on the volume masses                    kg
theta_dz  half-width of the LV dead zone (link_f[l, 0])              rad       paper Fig. 4
========  =========================================================  ========  =================

The Rosenbrock form (Hairer & Wanner, Solving ODEs II, IV.7; KPP's implementation): with
G = I/(h gamma) - J,  Y_i = y + sum_j A_ij K_j,  G K_i = f(t + alpha_i h, Y_i) + sum_j C_ij/h K_j
+ h gamma_i f_t,  y_new = y + sum M_i K_i,  err = sum E_i K_i.

Hook-in: ``y_new, q_end, n_steps, h_last = stiff_advance(y, H, u_n, u_np1, net, rtol, atol, h0)``
replaces ``rk4_advance(y, H, n_sub, u_n, u_np1, net)`` (``net`` = ``PneumaticNetwork.arrays``);
pass ``h_last`` of the previous macro step as ``h0`` of the next. A caller that integrates many
macro steps allocates the work arrays once (``w = stiff_work(n_y, n_u, net)``, with the volume
colouring and the link ports) and calls ``stiff_advance_into(y, H, u_n, u_np1, net, rtol, atol,
h0, stats, w)``, which leaves the state in ``w[0][0]`` and the flows in ``w[0][1]`` (the same
bits; nothing carries over from one call to the next).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..numerics.linalg import lu_factor, lu_solve_row
from .network_kernel import (
    LEVELLING_VALVE,
    flows_same_inputs_into,
    network_rhs_into,
    rhs_work,
    rk4_advance_into,
    rk4_work,
)

__all__ = ["RTOL", "ATOL", "stiff_advance", "stiff_advance_into", "stiff_advance_stats",
           "stiff_work"]

#: default tolerances: relative [-] and absolute [kg] on the volume masses. The pressures meet
#: the 1e-4 acceptance rule by far at any rtol <= 1e-5; 1e-7 also keeps the orifice flows
#: (proportional to a few-Pa spring-reservoir difference) within ~2e-3 of their range
RTOL = 1e-7
ATOL = 1e-9

# RODAS3 (Sandu, Verwer, Blom, Spee, Carmichael, Potra, Atmos. Environ. 31 (1997) 3459),
# stored as full strictly lower-triangular matrices
_GAMMA = 0.5
_A = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0],
               [2.0, 0.0, 1.0, 0.0]])
_C = np.array([[0.0, 0.0, 0.0, 0.0], [4.0, 0.0, 0.0, 0.0], [1.0, -1.0, 0.0, 0.0],
               [1.0, -1.0, -8.0 / 3.0, 0.0]])
_M = np.array([2.0, 0.0, 1.0, 1.0])
_E = np.array([0.0, 0.0, 0.0, 1.0])
_ALPHA = np.array([0.0, 0.0, 1.0, 1.0])
_GAMMAS = np.array([0.5, 1.5, 0.0, 0.0])
_NEWF = np.array([True, False, True, True])
_ELO = 3.0  # order of the error estimate + 1

FAC_MAX, FAC_MIN, SAFETY = 6.0, 0.2, 0.9
EDGE = 1e-10  # stage inputs are evaluated this fraction of H inside their sub-interval
H_FALLBACK = 1e-3  # RK4 step [s] of the fallback
MAX_STEPS = 100000  # per macro step
FIRST_Z = 2.0  # first step of a macro step / LV sub-interval <= FIRST_Z / rho (docstring)


# --------------------------------------------------------------------------------------------
# structure: colouring of the volumes and LV breakpoints
# --------------------------------------------------------------------------------------------
@njit(cache=True)
def _colour_volumes(link_i, nv):
    """Colours (nv,) and their number such that no link has two volume ports of one colour
    (DSatur greedy colouring of the graph 'share a link'), so one RHS evaluation with all
    volumes of a colour perturbed gives dq/dm of each link w.r.t. each of its ports."""
    adj = np.zeros((nv, nv), np.bool_)
    for l in range(link_i.shape[0]):
        for p in range(1, 4):
            a = link_i[l, p]
            for r in range(p + 1, 4):
                b = link_i[l, r]
                if 0 <= a < nv and 0 <= b < nv and a != b:
                    adj[a, b] = True
                    adj[b, a] = True
    colour = np.full(nv, -1, np.int64)
    n_col = 0
    used = np.zeros(nv + 1, np.bool_)
    for _ in range(nv):
        best, best_sat, best_deg = -1, -1, -1
        for v in range(nv):  # uncoloured vertex with most distinct neighbour colours
            if colour[v] >= 0:
                continue
            used[:] = False
            deg = 0
            for w in range(nv):
                if adj[v, w]:
                    deg += 1
                    if colour[w] >= 0:
                        used[colour[w]] = True
            sat = 0
            for c in range(nv + 1):
                if used[c]:
                    sat += 1
            if sat > best_sat or (sat == best_sat and deg > best_deg):
                best, best_sat, best_deg = v, sat, deg
        used[:] = False
        for w in range(nv):
            if adj[best, w] and colour[w] >= 0:
                used[colour[w]] = True
        c = 0
        while used[c]:
            c += 1
        colour[best] = c
        n_col = max(n_col, c + 1)
    return colour, n_col


@njit(cache=True)
def _breakpoints(u_n, u_np1, link_i, link_f, tab_x, tab_n):
    """Sorted fractions s in (0, 1) of the macro step where the lever angle of an LV crosses
    -theta_dz, +theta_dz (0 if theta_dz = 0) or a knot of its table outside the dead zone,
    with 0 and 1 added at the ends; fractions closer than 1e-9 are merged."""
    cap = _breakpoint_capacity(link_i, tab_n)
    out = np.empty(cap)
    m = _breakpoints_into(u_n, u_np1, link_i, link_f, tab_x, tab_n, np.empty(cap), out)
    return out[:m]


@njit(cache=True)
def _breakpoint_capacity(link_i, tab_n):
    """Most fractions :func:`_breakpoints_into` can collect: 0, 1 and, per LV, its table's
    knots, +-theta_dz and 0."""
    cap = 2
    for l in range(link_i.shape[0]):
        if link_i[l, 0] == LEVELLING_VALVE:
            cap += tab_n[link_i[l, 5]] + 3
    return cap


@njit(cache=True, _nrt=False)
def _breakpoints_into(u_n, u_np1, link_i, link_f, tab_x, tab_n, cand, out):
    """:func:`_breakpoints` into ``out`` (returns how many), ``cand`` the work array of the
    candidates (both of :func:`_breakpoint_capacity` entries): kept sorted by insertion, as
    few as they are."""
    cand[0] = 0.0
    cand[1] = 1.0
    nc = 2
    for l in range(link_i.shape[0]):
        if link_i[l, 0] != LEVELLING_VALVE:
            continue
        j = link_i[l, 4]
        th0 = u_n[j]
        d = u_np1[j] - th0
        if d == 0.0:
            continue
        dz = link_f[l, 0]
        t = link_i[l, 5]
        n = tab_n[t]
        for k in range(n + 3):
            if k < n:
                v = tab_x[t, k]
                if abs(v) <= dz:
                    continue
            elif k == n:
                v = -dz
            elif k == n + 1:
                v = dz
            else:
                if dz > 0.0:
                    continue
                v = 0.0
            s = (v - th0) / d
            if 0.0 < s < 1.0:
                i = nc  # insertion: cand[:nc] stays sorted
                while cand[i - 1] > s:
                    cand[i] = cand[i - 1]
                    i -= 1
                cand[i] = s
                nc += 1
    out[0] = 0.0
    m = 1
    for k in range(1, nc):
        if cand[k] - out[m - 1] > 1e-9:
            out[m] = cand[k]
            m += 1
    out[m - 1] = 1.0  # the last kept point is 1 (or one merged with it)
    return m


# --------------------------------------------------------------------------------------------
# link space -> state, inputs, linear algebra
# --------------------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def _incidence(g, q, us, link_i, nv, nl, out):
    """Map a link-space vector ``g`` (flows [kg/s] or their derivatives) to the state rates
    ``out`` (n_y,) exactly as the kernel distributes the flows ``q`` [kg/s] at inputs ``us``:
    volumes src -= g, dst += g; two-port accumulators take g where q >= 0 (M+) / q < 0 (M-),
    three-port ones the open path's (supply M+ for input > 0, else exhaust M-)."""
    for i in range(nv):
        out[i] = 0.0
    for l in range(nl):
        a = link_i[l, 1]
        b = link_i[l, 2]
        c = link_i[l, 3]
        gl = g[l]
        if c >= 0:
            if us[link_i[l, 4]] > 0.0:
                src, dst, mag = b, a, gl
                out[nv + l] = gl
                out[nv + nl + l] = 0.0
            else:
                src, dst, mag = a, c, -gl
                out[nv + l] = 0.0
                out[nv + nl + l] = -gl
        else:  # q = 0 counts as + so that M+ - M- always moves g (also for derivatives at 0)
            src, dst, mag = a, b, gl
            out[nv + l] = gl if q[l] >= 0.0 else 0.0
            out[nv + nl + l] = -gl if q[l] < 0.0 else 0.0
        if src < nv:
            out[src] -= mag
        if dst < nv:
            out[dst] += mag


@njit(cache=True, _nrt=False)
def _held(s, s_a, s_b):
    """Fraction ``s`` of the macro step held EDGE inside the sub-interval [s_a, s_b]."""
    lo = s_a + EDGE
    hi = s_b - EDGE
    if hi <= lo:
        return 0.5 * (s_a + s_b)
    return min(max(s, lo), hi)


@njit(cache=True, _nrt=False)
def _inputs_at(s, s_a, s_b, u_n, u_np1, us):
    """Inputs ``us`` at fraction ``s`` of the macro step, held EDGE inside [s_a, s_b]."""
    s = _held(s, s_a, s_b)
    for j in range(u_n.shape[0]):
        us[j] = u_n[j] + s * (u_np1[j] - u_n[j])


# --------------------------------------------------------------------------------------------
# the integrator
# --------------------------------------------------------------------------------------------
@njit(cache=True)
def stiff_work(n_y, n_u, net):
    """Work arrays of :func:`stiff_advance_into` for a state of ``n_y`` entries and ``n_u``
    inputs on the network ``net``, with what depends on the network's structure only (the
    colouring of the volumes, each link's volume ports in ascending order): allocated once
    by a caller that integrates many macro steps. ``w[0][0]`` receives the state at the end
    of a macro step, ``w[0][1]`` the link flows there [kg/s]; ``w[8]`` takes the counts of a
    caller that keeps none (:func:`stiff_advance_stats`'s ``stats``), ``w[9]`` is the RK4
    fallback's (:func:`~solver.pneumatics.network_kernel.rk4_work`)."""
    vol_i, bnd_f, link_i, tab_n = net[0], net[4], net[5], net[9]
    nv = vol_i.shape[0]
    nl = link_i.shape[0]
    nn = nv + bnd_f.shape[0]
    ns = _A.shape[0]
    colour, n_col = _colour_volumes(link_i, nv)
    ports = np.full((nl, 3), -1, np.int64)
    for l in range(nl):
        m = 0
        for p in range(1, 4):
            j = link_i[l, p]
            if 0 <= j < nv:
                k = m  # insertion, ascending
                while k > 0 and ports[l, k - 1] > j:
                    ports[l, k] = ports[l, k - 1]
                    k -= 1
                ports[l, k] = j
                m += 1
    cap = _breakpoint_capacity(link_i, tab_n)
    arrays = (np.empty(n_y), np.empty(nl), np.empty(n_y), np.empty(n_y), np.empty(n_y),
              np.empty(n_y), np.empty(n_y), np.empty(n_y))
    mats = (np.empty((ns, n_y)), np.zeros((n_y, nv)), np.zeros((nl, nv)), np.empty((nv, nv)))
    link = (np.empty(nl), np.empty(nl), np.empty(nl), np.empty(nn), np.empty(nn))
    small = (np.empty(n_u), np.empty(n_u), np.empty(nv), np.empty(nv, np.int64), np.empty(cap),
             np.empty(cap), np.empty(ns))
    return (arrays, mats, link, small, colour, n_col, ports, rhs_work(n_y, net),
            np.zeros(6, np.int64), rk4_work(n_y, net))


@njit(cache=True, error_model="numpy")
def stiff_advance_into(y, H, u_n, u_np1, net, rtol, atol, h0, stats, w):
    """:func:`stiff_advance_stats` with the work arrays of :func:`stiff_work` (``w``): the
    state at the end goes to ``w[0][0]``, the link flows there to ``w[0][1]`` [kg/s]; returns
    (accepted steps, h_last [s]). The same operations as the allocating form, to the bit."""
    (yc, q_end, yn, ys, yp, F, F0, ft), (K, Jm, dqdm, G), (dq, q0, qp, P, T), (
        us, ut, dm, piv, cand, bps, ck), colour, n_col, ports, work, _, rk = w
    vol_i, link_i, link_f, tab_x, tab_n = net[0], net[5], net[6], net[7], net[9]
    nv = vol_i.shape[0]
    nl = link_i.shape[0]
    n_y = y.shape[0]
    ns = _A.shape[0]
    n_bp = _breakpoints_into(u_n, u_np1, link_i, link_f, tab_x, tab_n, cand, bps)
    stats[5] += n_bp - 1
    for i in range(n_y):
        yc[i] = y[i]
    sqrt_eps = math.sqrt(2.220446049250313e-16)
    h = h0 if h0 > 0.0 else H_FALLBACK
    h = min(h, H)
    n_acc = 0
    n_rej = 0
    for ib in range(n_bp - 1):
        s_a = bps[ib]
        s_b = bps[ib + 1]
        t = s_a * H
        t_b = s_b * H
        fresh = True  # derivatives at (t, yc) still to compute
        first = True  # first step of the sub-interval: capped by FIRST_Z
        while t < t_b:
            h_try = h
            clipped = False
            if t + 1.1 * h_try >= t_b:  # take the rest (no sliver left for a last step)
                h_try = t_b - t
                clipped = True
            if (h_try < 1e-9 * H and not clipped) or n_acc + n_rej > MAX_STEPS:
                # give up on Rosenbrock for the rest of the sub-interval: RK4 at 1 ms
                _inputs_at(t / H, t / H, t / H, u_n, u_np1, us)
                _inputs_at(s_b, s_b, s_b, u_n, u_np1, ut)
                n_sub = max(1, int(math.ceil((t_b - t) / H_FALLBACK - 1e-9)))
                rk4_advance_into(yc, t_b - t, n_sub, us, ut, net, qp, rk)
                stats[2] += 4 * n_sub
                stats[4] += 1
                h = H_FALLBACK
                break
            if fresh:
                # RHS, Jacobian (link space, one RHS per colour) and time derivative at (t, yc)
                _inputs_at(t / H, s_a, s_b, u_n, u_np1, us)
                network_rhs_into(yc, us, net, F0, q0, P, T, work)
                for j in range(nv):
                    dm[j] = sqrt_eps * max(abs(yc[j]), 1e-6)
                for c in range(n_col):
                    for j in range(nv):  # the right-hand side reads the volume masses only
                        yp[j] = yc[j] + dm[j] if colour[j] == c else yc[j]
                    flows_same_inputs_into(yp, us, net, qp, P, T, work)  # us as for F0
                    for l in range(nl):
                        for p in range(1, 4):
                            j = link_i[l, p]
                            if 0 <= j < nv and colour[j] == c:
                                dqdm[l, j] = (qp[l] - q0[l]) / dm[j]
                # Jm = the incidence map of dq/dm (as _incidence maps each column), formed
                # link by link over the link's volume ports only (the other entries are 0)
                for i in range(nv):
                    for j in range(nv):
                        Jm[i, j] = 0.0
                for l in range(nl):
                    a = link_i[l, 1]
                    c3 = link_i[l, 3]
                    if c3 >= 0:
                        plus = us[link_i[l, 4]] > 0.0
                        src, dst = (link_i[l, 2], a) if plus else (a, c3)
                    else:
                        plus = q0[l] >= 0.0
                        src, dst = a, link_i[l, 2]
                    for p in range(3):
                        j = ports[l, p]
                        if j < 0:
                            continue
                        g = dqdm[l, j]
                        mag = -g if c3 >= 0 and not plus else g
                        if src < nv:
                            Jm[src, j] -= mag
                        if dst < nv:
                            Jm[dst, j] += mag
                        Jm[nv + l, j] = g if plus else 0.0
                        Jm[nv + nl + l, j] = 0.0 if plus else -g
                dt = min(sqrt_eps * (s_b - s_a) * H, 0.5 * (t_b - t))
                _inputs_at((t + dt) / H, s_a, s_b, u_n, u_np1, ut)
                network_rhs_into(yc, ut, net, F, qp, P, T, work)
                # the time step actually seen by the (held) inputs
                dt_eff = (_held((t + dt) / H, s_a, s_b) - _held(t / H, s_a, s_b)) * H
                for l in range(nl):
                    dq[l] = (qp[l] - q0[l]) / dt_eff if dt_eff != 0.0 else 0.0
                _incidence(dq, q0, us, link_i, nv, nl, ft)
                stats[2] += 2 + n_col
                stats[3] += 1
                fresh = False
                if first:
                    rho = 0.0
                    for i in range(nv):
                        r = 0.0
                        for j in range(nv):
                            r += abs(Jm[i, j])
                        rho = max(rho, r)
                    if rho * h_try > FIRST_Z:
                        h_try = FIRST_Z / rho
                        clipped = False
                    first = False
            # G = I/(h gamma) - J_mm
            hg = h_try * _GAMMA
            for i in range(nv):
                for j in range(nv):
                    G[i, j] = -Jm[i, j]
                G[i, i] += 1.0 / hg
            ok = lu_factor(G, piv)
            err = math.inf
            if ok:
                for st in range(ns):
                    if st == 0:
                        for i in range(n_y):
                            F[i] = F0[i]
                    elif _NEWF[st]:
                        for i in range(nv):  # stage masses (the RHS reads no accumulator)
                            acc = yc[i]
                            for k in range(st):
                                acc += _A[st, k] * K[k, i]
                            ys[i] = acc
                        _inputs_at((t + _ALPHA[st] * h_try) / H, s_a, s_b, u_n, u_np1, us)
                        network_rhs_into(ys, us, net, F, qp, P, T, work)
                        stats[2] += 1
                    hgs = h_try * _GAMMAS[st]
                    for k in range(st):
                        ck[k] = _C[st, k] / h_try
                    for i in range(n_y):
                        acc = F[i] + hgs * ft[i]
                        for k in range(st):
                            acc += ck[k] * K[k, i]
                        K[st, i] = acc
                    # block solve: G K_m = R_m, then K_a = h gamma (R_a + J_am K_m); row
                    # nv + l or nv + nl + l of J_am is zero outside link l's volume ports
                    lu_solve_row(G, piv, K, st)
                    for l in range(nl):
                        for i in (nv + l, nv + nl + l):
                            acc = K[st, i]
                            for p in range(3):
                                j = ports[l, p]
                                if j >= 0:
                                    acc += Jm[i, j] * K[st, j]
                            K[st, i] = hg * acc
                # new state and error estimate on the volume masses
                err2 = 0.0
                bad = False
                for i in range(n_y):
                    acc = yc[i]
                    for k in range(ns):
                        acc += _M[k] * K[k, i]
                    yn[i] = acc
                for i in range(nv):
                    e = 0.0
                    for k in range(ns):
                        e += _E[k] * K[k, i]
                    sc = atol + rtol * max(abs(yc[i]), abs(yn[i]))
                    err2 += (e / sc) ** 2
                    if not (yn[i] > 0.0) or not math.isfinite(yn[i]):
                        bad = True
                err = math.inf if bad else math.sqrt(err2 / nv)
                # restore the stage inputs of the step start (used again after a rejection)
                _inputs_at(t / H, s_a, s_b, u_n, u_np1, us)
            if err <= 1.0:
                fac = FAC_MAX if err == 0.0 else min(FAC_MAX, max(FAC_MIN, SAFETY * err
                                                                  ** (-1.0 / _ELO)))
                h_new = h_try * fac
                if clipped and fac >= 1.0:
                    h_new = max(h_new, h)
                t = t_b if clipped else t + h_try
                for i in range(n_y):
                    yc[i] = yn[i]
                n_acc += 1
                fresh = True
                h = min(h_new, H)
            else:
                n_rej += 1
                if math.isfinite(err):
                    h = h_try * max(FAC_MIN, SAFETY * err ** (-1.0 / _ELO))
                else:
                    h = 0.5 * h_try
    stats[0] += n_acc
    stats[1] += n_rej
    network_rhs_into(yc, u_np1, net, F, q_end, P, T, work)
    stats[2] += 1
    return n_acc, h


@njit(cache=True, error_model="numpy")
def stiff_advance_stats(y, H, u_n, u_np1, net, rtol, atol, h0, stats):
    """:func:`stiff_advance` that also adds to ``stats`` (int64, >= 6 entries): accepted steps,
    rejected steps, RHS evaluations, Jacobians, RK4 fallbacks, sub-intervals (LV splits + 1).

    Returns (y_new, q_end [kg/s], accepted steps, h_last [s])."""
    w = stiff_work(y.shape[0], u_n.shape[0], net)
    n_acc, h = stiff_advance_into(y, H, u_n, u_np1, net, rtol, atol, h0, stats, w)
    return w[0][0], w[0][1], n_acc, h


@njit(cache=True, error_model="numpy")
def stiff_advance(y, H, u_n, u_np1, net, rtol, atol, h0):
    """Advance state ``y`` [kg] over a macro step ``H`` [s] by adaptive RODAS3 steps.

    The inputs are linear between ``u_n`` (at the start) and ``u_np1`` (at the end); ``net`` are
    the network arrays (:attr:`PneumaticNetwork.arrays`). ``rtol`` [-] and ``atol`` [kg] bound
    the local error of the volume masses (defaults :data:`RTOL`, :data:`ATOL`); ``h0`` [s] is the
    first step tried (the ``h_last`` of the previous macro step; <= 0: 1 ms).

    Returns (y_new [kg], link flows at the end q_end [kg/s], accepted steps, h_last [s]: the
    step proposed for the next macro step).
    """
    stats = np.zeros(6, np.int64)
    return stiff_advance_stats(y, H, u_n, u_np1, net, rtol, atol, h0, stats)
