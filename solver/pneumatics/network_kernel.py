"""Compiled core of a pneumatic network: node states, link flows, right-hand side, fixed-step RK4.

The kernels read the flat arrays that :class:`~solver.pneumatics.network.PneumaticNetwork`
assembles (its ``arrays``, the argument ``net`` below). The state vector is
``[m_1 .. m_nv, M+_1 .. M+_nl, M-_1 .. M-_nl]``: the air mass of each volume and, per link, the
cumulative mass moved in its positive and in its negative direction (three-port links: the
cumulative signed mass through the supply path b -> a and through the exhaust path a -> c, so a
supply path flowing backwards returns air to the supply, not to the atmosphere). The RK4 weights
are the same for all components, so m(t) - m(0) equals the cumulative boundary supply minus
exhaust to rounding. The inputs are given at t_n and t_{n+1} and interpolated linearly inside the
macro step. All compiled code that reads the network arrays is one kernel (``_kernel``, with
``_input_block`` for what depends on the inputs only; the comment above it says why);
:func:`rk4_advance`, :func:`network_rhs`, :func:`node_states` and :func:`link_flow` wrap it.

Network arrays (``net``, in this order)
---------------------------------------
======  ==========  =================================================================
name    shape       content
======  ==========  =================================================================
vol_i   (nv, 4)     shape kind of V (-1: rigid), index of its input, shape points, power table
vol_f   (nv, 5)     V [m^3] (rigid), P_0 [Pa], rho_0 [kg/m^3], kappa [-], T_0 [K]
sh_x/y  (nv, NS)    points of the volume shapes V(x)
bnd_f   (nb, 2)     boundary P [Pa], T [K]
link_i  (nl, 7)     kind code, nodes a, b, c (-1: two-port), input index, table index,
                    power table of 1/k (levelling valves)
link_f  (nl, NF)    parameters (KIND_PARAMS order, SI), derived constants from D0
tab_x/y (nt, NS)    tables of LVs (theta -> q_ref) and compressors (P_to -> q), tab_n points
R_gas   float       gas constant [J/(kg K)]
pw_r/c  (np, NP, 8)  tables of x^kappa (:mod:`~solver.pneumatics.power_table`), (np, N_SERIES)
======  ==========  =================================================================

Symbols
-------
=======  ===================================================  ========  ====================
symbol   meaning                                              unit      source
=======  ===================================================  ========  ====================
m        air mass of a volume                                 kg        paper eq. 6
P, T     node pressure (absolute) and temperature             Pa, K     paper eq. 5
q        link mass flow                                       kg/s      paper q_A, q_L, q_D
H        macro step t_{n+1} - t_n                             s
n_sub    RK4 steps per macro step (step H/n_sub)              -
h_a      RK4 step of the air network                          s         paper Fig. 5
M+, M-   cumulative mass through a link in +/- direction      kg
u        input vector (d_A [m], theta_L [rad], x_s [m], ...)  SI
=======  ===================================================  ========  ====================
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .air_spring import SHAPE_POLY, shape_value_row
from .diff_pressure_valve import dpv_mass_flow_c
from .levelling_valve import lv_reference_flow_row
from .orifice import (
    isentropic_nozzle_mass_flow_c,
    iso6358_mass_flow,
    nozzle_flow_tail,
    nozzle_reduced_ratio,
    power_law_mass_flow_c,
)
from .power_table import table_power_c, table_row
from .proportional_valve import spool_areas

__all__ = ["flows_same_inputs_into", "link_flow", "network_rhs", "network_rhs_into", "node_states",
           "node_states_into", "rhs_work", "rk4_advance", "rk4_advance_into", "rk4_work"]

#: link kind codes (column 0 of link_i)
POWER_LAW, ISO6358, NOZZLE, LEVELLING_VALVE, DPV, MASS_SOURCE, COMPRESSOR, PROP_VALVE = range(8)
D0 = 10  # first column of the derived per-link constants (band slope, nozzle constants)


# --------------------------------------------------------------------------------------------
# compiled kernels
# --------------------------------------------------------------------------------------------
# Why one kernel: numba increfs the array arguments of a compiled function at its entry and
# decrefs them on every exit unless it can prove that unnecessary, which it does only where
# nothing in the function releases an array. These are atomic updates (~40 % of the old run
# time was spent in two instructions of NRT_incref/NRT_decref); a link law that took the network arrays cost
# 100-200 ns per call (8 arrays in, up to 16 updates), far more than the law, and inlining at
# the IR level (inline="always") re-creates the updates at every inlined call. Hence
# :func:`_kernel` holds all code that reads the network arrays -- node states, link dispatch,
# mass balance and the RK4 stages -- and calls only flow laws with scalar arguments and leaf
# look-ups (shape_value_row, table_row); its own updates happen once per macro step, those
# of :func:`_input_block` once per block of steps. The public functions below are thin
# wrappers around it. :func:`_kernel` and :func:`_input_block` create no arrays and are
# compiled without reference counting (_nrt=False; its callers pass the work arrays, rows are
# addressed by offset, the compressor's table is read without np.interp);
# :func:`network_rhs_into` gives the Rosenbrock integrator the right-hand side with work
# arrays it allocates once. error_model="numpy" (here and in the laws) drops the ZeroDivisionError
# branches of every division, which also defeat the pruning (a division by zero now gives
# inf/nan; nothing relied on the exception). Per-link constants (band slopes, nozzle
# constants) are precomputed by the builder into link_f[:, D0:]; all of it evaluates the same
# expressions as before, so results are identical to the bit.
#
# Where the time goes (2026-12, vehicle network, single-curve calls): the power
# (rho/rho_0)^kappa of the 8 volumes at every stage was ~65 % of the run time as calls to
# pow. It now comes from :mod:`~solver.pneumatics.power_table`, which returns pow's own bits
# (a table + 5-term series, checked against the rounding; ~7 % of the calls still go to pow),
# and the same for r^(1/k) of the levelling valves' nozzle law, written out below so that
# only the upstream node's T is formed. What depends on the inputs only (spring volumes, LV
# reference flows, open paths) changes at two of the four stage times of a step; it is
# evaluated by :func:`_input_block` for blocks of KB steps, one loop per volume or link.
# T = P/(rho R) of a volume is formed only where a law or the output needs it (_node_T), the
# link accumulators get no stage states (nothing reads them), the densities are formed for
# all volumes before the powers (independent divisions) and pow is called in a loop of its
# own (a mispredicted fallback stalls less). Rough shares now: volume powers ~30 %, their
# divisions ~8 %, LV nozzle law ~10 %, orifices/DPVs ~8 %, bookkeeping the rest.
MODE_ADVANCE, MODE_STATES, MODE_FLOWS, MODE_FLOWS_SAME = 0, 1, 2, 3
KB = 32  # RK4 steps per block of precomputed input-dependent values


@njit(cache=True, error_model="numpy")
def _compressor_flow(P_to, tab_x, tab_y, t, n):
    """np.interp(P_to, tab_x[t, :n], tab_y[t, :n]) written out with numpy's steps and edge
    cases (the same bits), without the arrays np.interp creates (the kernel that calls it is
    compiled without reference counting)."""
    if n == 1 or P_to < tab_x[t, 0]:
        return tab_y[t, 0]
    if math.isnan(P_to):
        return P_to
    if P_to >= tab_x[t, n - 1]:
        return tab_y[t, n - 1]
    j = 0
    while j < n - 2 and tab_x[t, j + 1] <= P_to:
        j += 1
    if tab_x[t, j] == P_to:
        return tab_y[t, j]
    slope = (tab_y[t, j + 1] - tab_y[t, j]) / (tab_x[t, j + 1] - tab_x[t, j])
    r = slope * (P_to - tab_x[t, j]) + tab_y[t, j]
    if math.isnan(r):
        r = slope * (P_to - tab_x[t, j + 1]) + tab_y[t, j + 1]
        if math.isnan(r) and tab_y[t, j] == tab_y[t, j + 1]:
            r = tab_y[t, j]
    return r


@njit(cache=True, error_model="numpy")
def _node_T(P_n, T_n, rho_n, R_gas):
    """Temperature [K] of a node: ``T_n`` if ``rho_n`` < 0 (boundary, empty volume, or given),
    else the polytropic volume's P/(rho R) (the same expression as its stored state)."""
    return T_n if rho_n < 0.0 else P_n / (rho_n * R_gas)


@njit(cache=True, error_model="numpy", _nrt=False)
def _input_block(VB, LB, r0, k0, kb, n_sub, u_n, u_np1, vol_i, vol_f, sh_x, sh_y, link_i,
                 link_f, tab_x, tab_y, tab_n):
    """Everything that depends on the inputs only, at the stage times of RK4 steps k0 ..
    k0 + kb - 1: row r0 + m of ``VB`` (volumes [m^3]) and ``LB`` (per link: q_ref [kg/s] or
    spool areas [m^2], open path) at t_n + (k0 + m/2) h (the stage times (k + c) h, c = 0,
    1/2, 1; computed as (k + c)/n_sub like the stages themselves); kb = 0: one row, at u_np1.
    One loop per volume or link over the times, called once per block of steps (a row offset
    r0 rather than a view VB[r0:]: compiled without reference counting, see above)."""
    nm = 2 * kb + 1 if kb > 0 else 1
    for i in range(vol_i.shape[0]):
        for m in range(nm):
            VB[r0 + m, i] = vol_f[i, 0]  # rigid
        if vol_i[i, 0] < 0:
            continue
        j = vol_i[i, 1]
        for m in range(nm):
            xv = u_np1[j] if kb == 0 else (u_n[j] + (k0 + (m >> 1) + 0.5 * (m & 1)) / n_sub
                                           * (u_np1[j] - u_n[j]))
            if vol_i[i, 0] == SHAPE_POLY:  # shape_value_row's sum, inline
                V = 0.0
                for n in range(vol_i[i, 2] - 1, -1, -1):
                    V = V * xv + sh_y[i, n]
            else:
                V = shape_value_row(vol_i[i, 0], sh_x, sh_y, i, vol_i[i, 2], xv)
            VB[r0 + m, i] = V
    for l in range(link_i.shape[0]):
        kind = link_i[l, 0]
        j = link_i[l, 4]
        if j < 0:
            continue
        for m in range(nm):
            uj = u_np1[j] if kb == 0 else (u_n[j] + (k0 + (m >> 1) + 0.5 * (m & 1)) / n_sub
                                           * (u_np1[j] - u_n[j]))
            if kind == LEVELLING_VALVE:
                q_ref = 0.0  # in the dead zone (as lv_reference_flow_row says)
                if abs(uj) > link_f[l, 0]:
                    t = link_i[l, 5]
                    q_ref = lv_reference_flow_row(uj, tab_x, tab_y, t, tab_n[t], link_f[l, 0])
                LB[r0 + m, 3 * l] = q_ref
            elif kind == MASS_SOURCE:
                LB[r0 + m, 3 * l] = link_f[l, 0] * uj
            elif kind == PROP_VALVE:
                LB[r0 + m, 3 * l], LB[r0 + m, 3 * l + 1] = spool_areas(
                    uj, link_f[l, 1], link_f[l, 2], link_f[l, 3])
            LB[r0 + m, 3 * l + 2] = 1.0 if uj > 0.0 else 0.0  # three-port: the open path


@njit(cache=True, error_model="numpy", _nrt=False)
def _kernel(yc, H, n_sub, u_n, u_np1, vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x,
            tab_y, tab_n, R_gas, pw_r, pw_c, K, dy, yt, q, P, T, rho, xs, VB, LB, mode):
    """MODE_ADVANCE: ``n_sub`` RK4 steps of H/n_sub [s] on ``yc`` in place (inputs linear from
    ``u_n`` to ``u_np1``), then ``dy``, ``q``, ``P``, ``T`` at (yc, u_np1) (n_sub = 0: only
    those, i.e. the RHS). MODE_STATES: only ``P``, ``T`` from the masses ``yc``, inputs
    ``u_np1``. MODE_FLOWS: only the link flows ``q`` from the given ``P``, ``T``.
    MODE_FLOWS_SAME: the states and link flows of the RHS (n_sub = 0), the input-dependent
    row of ``VB``, ``LB`` kept from the call before (same inputs). Work arrays:
    ``K`` (5, n_y) the stage derivatives (row 4: at the end), ``rho`` (n_nodes) densities
    (-1: take ``T``), ``xs`` (2, nv) rho/rho_0 and its power, ``VB`` (2 kb + 2, nv) and
    ``LB`` (2 kb + 2, 3 nl) the input-dependent values of a block of kb = min(KB, n_sub) steps
    (:func:`_input_block`; last row: at u_np1)."""
    n_y = yc.shape[0]
    nv = vol_i.shape[0]
    nb = bnd_f.shape[0]
    nl = link_i.shape[0]
    nvy = min(nv, n_y)
    h = H / n_sub if n_sub > 0 else 0.0
    # boundary states are constant; MODE_FLOWS takes every T as given
    for j in range(nb):
        if mode != MODE_FLOWS:
            P[nv + j] = bnd_f[j, 0]
            T[nv + j] = bnd_f[j, 1]
        rho[nv + j] = -1.0
    for i in range(nv):
        rho[i] = -1.0
    mb = VB.shape[0] - 1  # row of the values at u_np1
    k0 = 0
    for k in range(n_sub + 1):
        last = k == n_sub
        if last:
            if mode != MODE_FLOWS_SAME:
                _input_block(VB, LB, mb, 0, 0, n_sub, u_n, u_np1, vol_i, vol_f, sh_x, sh_y,
                             link_i, link_f, tab_x, tab_y, tab_n)
        elif k % KB == 0:
            k0 = k
            _input_block(VB, LB, 0, k0, min(KB, n_sub - k0), n_sub, u_n, u_np1, vol_i, vol_f,
                         sh_x, sh_y, link_i, link_f, tab_x, tab_y, tab_n)
        for st in range(1 if last else 4):
            # row of the stage inputs at t_n + (k + c) h, c = 0, 1/2, 1/2, 1
            m = mb if last else 2 * (k - k0) + (0 if st == 0 else (2 if st == 3 else 1))
            # stage masses (the link accumulators do not enter the right-hand side)
            if st == 0:
                for i in range(nvy):
                    yt[i] = yc[i]
            elif st == 3:
                for i in range(nvy):
                    yt[i] = yc[i] + h * K[2, i]
            else:
                for i in range(nvy):
                    yt[i] = yc[i] + 0.5 * h * K[st - 1, i]
            # node states: polytropic volumes (paper eq. 5); T only where needed (_node_T).
            # First all densities (independent divisions), then the powers.
            if mode != MODE_FLOWS:
                for i in range(nv):
                    if yt[i] <= 0.0:
                        P[i] = 0.0
                        T[i] = vol_f[i, 4]
                        rho[i] = -1.0
                    else:
                        r = yt[i] / VB[m, i]
                        rho[i] = r
                        xs[0, i] = r / vol_f[i, 2]
                for i in range(nv):  # no calls here: a mispredicted fallback stalls less below
                    if rho[i] >= 0.0:
                        x = xs[0, i]
                        t = vol_i[i, 3]
                        row = table_row(x) if t >= 0 else -1
                        px = -1.0  # x ** kappa from the table where it gives the same bits
                        if row >= 0:
                            px = table_power_c(x, pw_r[t, row, 0], pw_r[t, row, 1],
                                               pw_r[t, row, 2], pw_r[t, row, 3],
                                               pw_r[t, row, 4], pw_r[t, row, 5],
                                               pw_r[t, row, 6], pw_r[t, row, 7], pw_c[t, 0],
                                               pw_c[t, 1], pw_c[t, 2], pw_c[t, 3], pw_c[t, 4])
                        xs[1, i] = px
                for i in range(nv):
                    if rho[i] >= 0.0:
                        px = xs[1, i]
                        if px < 0.0:
                            px = xs[0, i] ** vol_f[i, 3]
                        P[i] = vol_f[i, 1] * px
                        if last:
                            T[i] = P[i] / (rho[i] * R_gas)
            if mode == MODE_STATES:
                return
            # link flows and mass balance into K[kr] (MODE_FLOWS: flows only)
            kr = 4 if last else st
            if mode == MODE_ADVANCE:
                for i in range(nv):
                    K[kr, i] = 0.0
            for l in range(nl):
                kind = link_i[l, 0]
                a = link_i[l, 1]
                b = link_i[l, 2]
                c = link_i[l, 3]
                ql = 0.0
                if kind == POWER_LAW:
                    ql = power_law_mass_flow_c(P[a], P[b], link_f[l, 0], link_f[l, 1],
                                               link_f[l, 2], link_f[l, D0])
                elif kind == DPV:
                    ql = dpv_mass_flow_c(P[a], P[b], link_f[l, 0], link_f[l, 1], link_f[l, 2],
                                         link_f[l, 3], link_f[l, D0])
                elif kind == LEVELLING_VALVE:
                    q_ref = LB[m, 3 * l]
                    if q_ref != 0.0:
                        # lv_scaled_flow_c written out: the nozzle law (unit area) on the open
                        # path, T only of the upstream node, r^(1/k) from a table
                        n_1, n_2, ref = (b, a, link_f[l, 8]) if q_ref > 0.0 else (
                            a, c, link_f[l, 9])
                        if P[n_1] >= P[n_2]:
                            n_u, n_d, cfa = n_1, n_2, 1.0
                        else:
                            n_u, n_d, cfa = n_2, n_1, -1.0
                        noz = 0.0
                        if cfa < 0.0 or P[n_u] > 0.0:
                            rr, sc = nozzle_reduced_ratio(P[n_d] / P[n_u], link_f[l, 7])
                            if rr >= 1.0:
                                psi = 0.0
                            elif rr <= link_f[l, D0 + 4]:
                                psi = sc * link_f[l, D0 + 2]
                            else:
                                r_1k = -1.0
                                t = link_i[l, 6]
                                row = table_row(rr) if t >= 0 else -1
                                if row >= 0:
                                    r_1k = table_power_c(
                                        rr, pw_r[t, row, 0], pw_r[t, row, 1], pw_r[t, row, 2],
                                        pw_r[t, row, 3], pw_r[t, row, 4], pw_r[t, row, 5],
                                        pw_r[t, row, 6], pw_r[t, row, 7], pw_c[t, 0],
                                        pw_c[t, 1], pw_c[t, 2], pw_c[t, 3], pw_c[t, 4])
                                if r_1k < 0.0:
                                    r_1k = rr ** link_f[l, D0] if rr > 0.0 else 0.0
                                psi = nozzle_flow_tail(rr, r_1k, sc, link_f[l, D0 + 1],
                                                       link_f[l, D0 + 2], link_f[l, D0 + 3])
                            noz = cfa * P[n_u] / math.sqrt(
                                _node_T(P[n_u], T[n_u], rho[n_u], R_gas)) * psi
                        ql = q_ref * noz / ref
                elif kind == ISO6358:
                    ql = iso6358_mass_flow(P[a], P[b], _node_T(P[a], T[a], rho[a], R_gas),
                                           _node_T(P[b], T[b], rho[b], R_gas), link_f[l, 0],
                                           link_f[l, 1], link_f[l, 2], link_f[l, 3],
                                           link_f[l, 4], link_f[l, 5], link_f[l, 6])
                elif kind == NOZZLE:
                    ql = isentropic_nozzle_mass_flow_c(
                        P[a], P[b], _node_T(P[a], T[a], rho[a], R_gas),
                        _node_T(P[b], T[b], rho[b], R_gas), link_f[l, 0], link_f[l, D0],
                        link_f[l, D0 + 1], link_f[l, D0 + 2], link_f[l, D0 + 3],
                        link_f[l, D0 + 4], link_f[l, 2])
                elif kind == MASS_SOURCE:
                    ql = LB[m, 3 * l]
                elif kind == COMPRESSOR:
                    if P[b] < link_f[l, 0]:
                        t = link_i[l, 5]
                        ql = _compressor_flow(P[b], tab_x, tab_y, t, tab_n[t])
                elif kind == PROP_VALVE:
                    A_in = LB[m, 3 * l]
                    A_ex = LB[m, 3 * l + 1]
                    T_a = _node_T(P[a], T[a], rho[a], R_gas)
                    if A_in > 0.0:
                        ql += isentropic_nozzle_mass_flow_c(
                            P[b], P[a], _node_T(P[b], T[b], rho[b], R_gas), T_a,
                            link_f[l, 0] * A_in, link_f[l, D0], link_f[l, D0 + 1],
                            link_f[l, D0 + 2], link_f[l, D0 + 3], link_f[l, D0 + 4],
                            link_f[l, 5])
                    if A_ex > 0.0:
                        ql -= isentropic_nozzle_mass_flow_c(
                            P[a], P[c], T_a, _node_T(P[c], T[c], rho[c], R_gas),
                            link_f[l, 0] * A_ex, link_f[l, D0], link_f[l, D0 + 1],
                            link_f[l, D0 + 2], link_f[l, D0 + 3], link_f[l, D0 + 4],
                            link_f[l, 5])
                q[l] = ql
                if mode != MODE_ADVANCE:
                    continue
                if c >= 0:
                    # three-port: the input picks the open path; supply b -> a carries q,
                    # exhaust a -> c carries -q (each may reverse with the pressures)
                    if LB[m, 3 * l + 2] > 0.0:
                        src, dst, mag = b, a, ql
                        K[kr, nv + l] = ql
                        K[kr, nv + nl + l] = 0.0
                    else:
                        src, dst, mag = a, c, -ql
                        K[kr, nv + l] = 0.0
                        K[kr, nv + nl + l] = -ql
                else:
                    src, dst, mag = a, b, ql  # signed: q > 0 from a to b
                    K[kr, nv + l] = ql if ql > 0.0 else 0.0
                    K[kr, nv + nl + l] = -ql if ql < 0.0 else 0.0
                if src < nv:
                    K[kr, src] -= mag
                if dst < nv:
                    K[kr, dst] += mag
            if mode != MODE_ADVANCE:
                return
            if last:
                for i in range(n_y):
                    dy[i] = K[4, i]
        if not last:
            for i in range(n_y):
                yc[i] = yc[i] + h / 6.0 * (K[0, i] + 2.0 * K[1, i] + 2.0 * K[2, i] + K[3, i])


@njit(cache=True, error_model="numpy")
def _run_kernel(yc, H, n_sub, u_n, u_np1, net, dy, q, P, T, mode):
    (vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y, tab_n, R_gas, pw_r,
     pw_c) = net
    n_y = yc.shape[0]
    nv = vol_i.shape[0]
    nl = link_i.shape[0]
    kb = min(KB, n_sub)  # rows of the input blocks: 2 kb + 1, and one at u_np1
    K = np.empty((5, n_y))
    yt = np.empty(n_y)
    _kernel(yc, H, n_sub, u_n, u_np1, vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x,
            tab_y, tab_n, R_gas, pw_r, pw_c, K, dy, yt, q, P, T,
            np.empty(nv + bnd_f.shape[0]), np.empty((2, nv)), np.empty((2 * kb + 2, nv)),
            np.empty((2 * kb + 2, 3 * nl)), mode)


@njit(cache=True, error_model="numpy")
def node_states(m, u, net, P, T):
    """Fill absolute pressures ``P`` [Pa] and temperatures ``T`` [K] of all nodes (volumes first,
    then boundaries) from masses ``m`` [kg] and inputs ``u``."""
    nv = net[0].shape[0]
    _run_kernel(m[:nv].copy(), 0.0, 0, u, u, net, np.empty(0), np.empty(0), P, T, MODE_STATES)


@njit(cache=True, error_model="numpy", _nrt=False)
def node_states_into(y, u, net, P, T, work):
    """:func:`node_states` from the state ``y`` (its volume masses [kg] first) with the work
    arrays of :func:`rhs_work` (the same bits, without the allocations)."""
    K, yt, rho, xs, VB, LB = work
    (vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y, tab_n, R_gas, pw_r,
     pw_c) = net
    _kernel(y, 0.0, 0, u, u, vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y,
            tab_n, R_gas, pw_r, pw_c, K, yt, yt, K[4], P, T, rho, xs, VB, LB, MODE_STATES)


@njit(cache=True, error_model="numpy")
def link_flow(l, P, T, u, net):
    """Mass flow [kg/s] of link ``l`` for node pressures ``P`` [Pa] and temperatures ``T`` [K]."""
    nl = net[5].shape[0]
    q = np.empty(nl)
    _run_kernel(np.empty(0), 0.0, 0, u, u, net, np.empty(0), q, P, T, MODE_FLOWS)
    return q[l]


@njit(cache=True, error_model="numpy")
def network_rhs(y, u, net, dy, q, P, T):
    """Right-hand side: fills ``dy`` (d/dt of the state [kg/s]) and link flows ``q`` [kg/s].

    ``P`` and ``T`` are work arrays of length n_nodes (filled with node pressures [Pa] and
    temperatures [K]). Three-port links (LV, proportional valve) have their supply path b -> a
    open when their input is > 0 and their exhaust path a -> c otherwise.
    """
    _run_kernel(y, 0.0, 0, u, u, net, dy, q, P, T, MODE_ADVANCE)  # n_sub = 0: y unchanged


@njit(cache=True, error_model="numpy", _nrt=False)
def network_rhs_into(y, u, net, dy, q, P, T, work):
    """:func:`network_rhs` with the kernel's work arrays given: ``work`` =
    :func:`rhs_work` (the same bits, without the allocations)."""
    K, yt, rho, xs, VB, LB = work
    (vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y, tab_n, R_gas, pw_r,
     pw_c) = net
    _kernel(y, 0.0, 0, u, u, vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y,
            tab_n, R_gas, pw_r, pw_c, K, dy, yt, q, P, T, rho, xs, VB, LB, MODE_ADVANCE)


@njit(cache=True, error_model="numpy", _nrt=False)
def flows_same_inputs_into(y, u, net, q, P, T, work):
    """The link flows ``q`` [kg/s] of :func:`network_rhs_into` at the masses of ``y`` and the
    inputs ``u`` of the last call on the same ``work`` (its spring volumes and LV reference
    flows are taken from that call, not formed again; no state rates): the same bits as the
    flows of a full call. The adaptive integrator's finite-difference Jacobian steps the masses
    at fixed inputs."""
    K, yt, rho, xs, VB, LB = work
    (vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y, tab_n, R_gas, pw_r,
     pw_c) = net
    _kernel(y, 0.0, 0, u, u, vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y,
            tab_n, R_gas, pw_r, pw_c, K, yt, yt, q, P, T, rho, xs, VB, LB, MODE_FLOWS_SAME)


@njit(cache=True, error_model="numpy")
def rhs_work(n_y, net):
    """Work arrays of :func:`network_rhs_into` for a state of n_y entries (those
    :func:`_run_kernel` allocates for a right-hand side: no RK4 steps, one input row)."""
    nv, nl = net[0].shape[0], net[5].shape[0]
    nn = nv + net[4].shape[0]
    return (np.empty((5, n_y)), np.empty(n_y), np.empty(nn), np.empty((2, nv)),
            np.empty((2, nv)), np.empty((2, 3 * nl)))


@njit(cache=True, error_model="numpy")
def rk4_advance(y, H, n_sub, u_n, u_np1, net):
    """Advance state ``y`` over a macro step ``H`` [s] by ``n_sub`` RK4 steps of H/n_sub [s].

    The inputs are linear between ``u_n`` (at the start) and ``u_np1`` (at the end). Returns the
    new state and the link flows [kg/s] at the end of the step.
    """
    nn = net[0].shape[0] + net[4].shape[0]
    yc = y.copy()
    q = np.empty(net[5].shape[0])
    _run_kernel(yc, H, n_sub, u_n, u_np1, net, np.empty(y.shape[0]), q, np.empty(nn),
                np.empty(nn), MODE_ADVANCE)
    return yc, q


@njit(cache=True, error_model="numpy")
def rk4_work(n_y, net):
    """Work arrays of :func:`rk4_advance_into` for a state of n_y entries: the state rate,
    node P [Pa] and T [K], and :func:`_kernel`'s (input blocks of KB steps, the last row for
    the values at the step end, as many rows as any n_sub needs)."""
    nv, nl = net[0].shape[0], net[5].shape[0]
    nn = nv + net[4].shape[0]
    return (np.empty(n_y), np.empty(nn), np.empty(nn), np.empty((5, n_y)), np.empty(n_y),
            np.empty(nn), np.empty((2, nv)), np.empty((2 * KB + 2, nv)),
            np.empty((2 * KB + 2, 3 * nl)))


@njit(cache=True, error_model="numpy", _nrt=False)
def rk4_advance_into(yc, H, n_sub, u_n, u_np1, net, q, rw):
    """:func:`rk4_advance` in place on ``yc`` [kg], the link flows at the end into ``q``
    [kg/s], with the work arrays ``rw`` of :func:`rk4_work` (the same bits, without the
    allocations: the kernel takes the row of the end values as the last row of its blocks)."""
    dy, P, T, K, yt, rho, xs, VB, LB = rw
    (vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y, tab_n, R_gas, pw_r,
     pw_c) = net
    _kernel(yc, H, n_sub, u_n, u_np1, vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x,
            tab_y, tab_n, R_gas, pw_r, pw_c, K, dy, yt, q, P, T, rho, xs, VB, LB, MODE_ADVANCE)


@njit(cache=True, error_model="numpy")
def _simulate(y0, t, U, h_a, net):
    n_t = t.shape[0]
    nv = net[0].shape[0]
    nn = nv + net[4].shape[0]
    nl = net[5].shape[0]
    Y = np.empty((n_t, y0.shape[0]))
    Q = np.empty((n_t, nl))
    PP = np.empty((n_t, nn))
    TT = np.empty((n_t, nn))
    dy = np.empty(y0.shape[0])
    q = np.empty(nl)
    P = np.empty(nn)
    T = np.empty(nn)
    y = y0.copy()
    network_rhs(y, U[0], net, dy, q, P, T)
    Y[0] = y
    Q[0] = q
    PP[0] = P
    TT[0] = T
    for n in range(n_t - 1):
        H = t[n + 1] - t[n]
        n_sub = max(1, int(math.ceil(H / h_a - 1e-9)))
        y, q = rk4_advance(y, H, n_sub, U[n], U[n + 1], net)
        Y[n + 1] = y
        Q[n + 1] = q
        node_states(y[:nv], U[n + 1], net, P, T)
        PP[n + 1] = P
        TT[n + 1] = T
    return Y, Q, PP, TT

