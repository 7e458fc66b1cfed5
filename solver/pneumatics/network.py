"""Pneumatic network: volumes + boundary nodes + links, one RHS, fixed-step RK4 with step h_a.

A network is built from data (:class:`VolumeSpec`, :class:`BoundarySpec`, :class:`LinkSpec`, or a
TOML file through :func:`load_network`) into flat arrays that the compiled kernels read. The state
vector is ``[m_1 .. m_nv, M+_1 .. M+_nl, M-_1 .. M-_nl]``: the air mass of each volume and, per
link, the cumulative mass moved in its positive and in its negative direction (three-port links:
the cumulative signed mass through the supply path b -> a and through the exhaust path a -> c,
so a supply path flowing backwards returns air to the supply, not to the atmosphere). The RK4 weights
are the same for all components, so m(t) - m(0) equals the cumulative boundary supply minus
exhaust to rounding. Inputs (spring variables d_A or h, LV lever angles theta_L, valve spool
positions, prescribed flows) are named; :meth:`PneumaticNetwork.advance` takes their values at
t_n and t_{n+1} and interpolates linearly inside the macro step (DESIGN 7). All compiled code
that reads the network arrays is one kernel (``_kernel``; the comment above it says why);
:func:`rk4_advance`, :func:`network_rhs`, :func:`node_states` and :func:`link_flow` wrap it.

Link kinds and their flow sign (q > 0):

==================  =========================  ==========================================
kind                nodes                      q > 0 means / parameters
==================  =========================  ==========================================
power_law           from, to                   from -> to; R, beta, dP_lin (paper eq. 7)
iso6358             from, to                   from -> to; C, b, beta_lam, m_sub, dp_crack,
                                               rho_ref, T_ref (thesis eq. 24-25)
nozzle              from, to                   from -> to; CfA, k, r_lin (thesis eq. 54)
dpv                 from, to                   from -> to; dP_set, R, beta, dP_lin
mass_source         from, to                   from -> to; q = gain * input
compressor          from, to                   from -> to; table P_to -> q, off at P_cut
levelling_valve     spring, supply, exhaust    into the spring; table theta -> q_ref; theta_dz,
                                               P_sup_up, P_sup_dn, P_ex_up, P_ex_dn, T_ref, k,
                                               r_lin
proportional_valve  spring, supply, exhaust    into the spring; input x_s; C_f, R_h, p_w, n_h,
                                               k, r_lin (thesis eq. 52-54)
==================  =========================  ==========================================

Symbols
-------
=======  ===================================================  ========  ====================
symbol   meaning                                              unit      source
=======  ===================================================  ========  ====================
m        air mass of a volume                                 kg        paper eq. 6
q        link mass flow                                       kg/s      paper q_A, q_L, q_D
h_a      RK4 step of the air network                          s         paper Fig. 5
M+, M-   cumulative mass through a link in +/- direction      kg        DESIGN 5
u        input vector (d_A [m], theta_L [rad], x_s [m], ...)  SI
=======  ===================================================  ========  ====================
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
from numba import njit

from ..constants import R_air, T_ref, kappa_air, rho_ref
from ..datafile import Table
from ..errors import ParameterError
from .air_spring import SHAPE_TABLE, AirSpring, Shape, shape_value_row
from .diff_pressure_valve import dpv_mass_flow_c
from .gas import density_from_pressure, ideal_gas_density
from .levelling_valve import lv_reference_flow_row, lv_scaled_flow_c
from .orifice import (
    isentropic_nozzle_mass_flow,
    isentropic_nozzle_mass_flow_c,
    iso6358_mass_flow,
    nozzle_constants,
    power_law_mass_flow_c,
)
from .proportional_valve import spool_areas

__all__ = [
    "KIND_PARAMS",
    "BoundarySpec",
    "LinkSpec",
    "NetworkResult",
    "PneumaticNetwork",
    "VolumeSpec",
    "build_network",
    "load_network",
    "network_rhs",
    "parameter_file",
    "vehicle_air_suspension",
    "vehicle_channels",
    "rk4_advance",
]

POWER_LAW, ISO6358, NOZZLE, LEVELLING_VALVE, DPV, MASS_SOURCE, COMPRESSOR, PROP_VALVE = range(8)
KIND_CODES = {
    "power_law": POWER_LAW, "iso6358": ISO6358, "nozzle": NOZZLE, "levelling_valve":
    LEVELLING_VALVE, "dpv": DPV, "mass_source": MASS_SOURCE, "compressor": COMPRESSOR,
    "proportional_valve": PROP_VALVE,
}
THREE_PORT = ("levelling_valve", "proportional_valve")
TABLE_KINDS = ("levelling_valve", "compressor")

# parameter name -> (default or None = required, lo, hi, unit); order = column in link_f
KIND_PARAMS: dict[str, dict[str, tuple[float | None, float, float, str]]] = {
    "power_law": {"R": (None, 1e-3, 1e15, "Pa^beta s/kg"), "beta": (None, 0.1, 1.0, "-"),
                  "dP_lin": (100.0, 0.0, 1e5, "Pa")},
    "iso6358": {"C": (None, 0.0, 1e-5, "m^3/(s Pa)"), "b": (0.528, 0.0, 0.99, "-"),
                "beta_lam": (0.999, 0.5, 0.99999, "-"), "m_sub": (0.5, 0.1, 2.0, "-"),
                "dp_crack": (0.0, 0.0, 1e6, "Pa"), "rho_ref": (rho_ref, 0.5, 2.0, "kg/m^3"),
                "T_ref": (T_ref, 200.0, 400.0, "K")},
    "nozzle": {"CfA": (None, 0.0, 1e-2, "m^2"), "k": (kappa_air, 1.0001, 1.7, "-"),
               "r_lin": (0.999, 0.9, 1.0, "-")},
    "levelling_valve": {"theta_dz": (None, 0.0, 0.5, "rad"), "P_sup_up": (None, 1e4, 5e6, "Pa"),
                        "P_sup_dn": (None, 1e4, 5e6, "Pa"), "P_ex_up": (None, 1e4, 5e6, "Pa"),
                        "P_ex_dn": (None, 1e4, 5e6, "Pa"), "T_ref": (T_ref, 200.0, 400.0, "K"),
                        "k": (kappa_air, 1.0001, 1.7, "-"), "r_lin": (0.999, 0.9, 1.0, "-")},
    "dpv": {"dP_set": (None, 0.0, 1e6, "Pa"), "R": (None, 1e-3, 1e15, "Pa^beta s/kg"),
            "beta": (None, 0.1, 1.0, "-"), "dP_lin": (100.0, 0.0, 1e5, "Pa")},
    "mass_source": {"gain": (1.0, -1e6, 1e6, "kg/s per input unit")},
    "compressor": {"P_cut": (None, 1e4, 5e6, "Pa")},
    "proportional_valve": {"C_f": (None, 0.0, 1.0, "-"), "R_h": (None, 1e-5, 0.1, "m"),
                           "p_w": (None, 0.0, 0.1, "m"), "n_h": (1.0, 1.0, 20.0, "-"),
                           "k": (kappa_air, 1.0001, 1.7, "-"), "r_lin": (0.999, 0.9, 1.0, "-")},
}
NF = 15  # float parameter columns per link
D0 = 10  # first column of the derived per-link constants (band slope, nozzle constants)
NS = 64  # maximum points of a shape or table


# --------------------------------------------------------------------------------------------
# compiled kernels
# --------------------------------------------------------------------------------------------
# Why one kernel: numba increfs the array arguments of a compiled function at its entry and
# decrefs them on every exit unless it can prove that unnecessary, which it only does for leaf
# functions (no calls). These are atomic updates (~40 % of the old run time was spent in two
# instructions of NRT_incref/NRT_decref); a link law that took the network arrays cost
# 100-200 ns per call (8 arrays in, up to 16 updates), far more than the law, and inlining at
# the IR level (inline="always") re-creates the updates at every inlined call. Hence
# :func:`_kernel` holds all code that reads the network arrays -- node states, link dispatch,
# mass balance and the RK4 stages -- and calls only flow laws with scalar arguments and leaf
# look-ups (shape_value_row, lv_reference_flow_row); its own updates happen once per macro
# step. The public functions below are thin wrappers around it. error_model="numpy" (here and
# in the laws) drops the ZeroDivisionError branches of every division, which also defeat the
# pruning (a division by zero now gives inf/nan; nothing relied on the exception). Per-link
# constants (band slopes, nozzle constants) are precomputed by the builder into link_f[:, D0:];
# all of it evaluates the same expressions as before, so results are identical to the bit.
MODE_ADVANCE, MODE_STATES, MODE_FLOWS = 0, 1, 2


@njit(cache=True, error_model="numpy")
def _compressor_flow(P_to, tab_x, tab_y, t, n):
    return np.interp(P_to, tab_x[t, :n], tab_y[t, :n])


@njit(cache=True, error_model="numpy")
def _kernel(yc, H, n_sub, u_n, u_np1, vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x,
            tab_y, tab_n, R_gas, K, dy, yt, us, q, P, T, mode):
    """MODE_ADVANCE: ``n_sub`` RK4 steps of H/n_sub [s] on ``yc`` in place (inputs linear from
    ``u_n`` to ``u_np1``), then ``dy``, ``q``, ``P``, ``T`` at (yc, u_np1) (n_sub = 0: only
    those, i.e. the RHS). MODE_STATES: only ``P``, ``T`` from the masses ``yc``, inputs
    ``u_np1``. MODE_FLOWS: only the link flows ``q`` from the given ``P``, ``T``."""
    n_y = yc.shape[0]
    nv = vol_i.shape[0]
    nb = bnd_f.shape[0]
    nl = link_i.shape[0]
    nu = u_n.shape[0]
    h = H / n_sub if n_sub > 0 else 0.0
    for k in range(n_sub + 1):
        last = k == n_sub
        for st in range(1 if last else 4):
            # stage inputs at t_n + (k + c) h, c = 0, 1/2, 1/2, 1, and stage state
            if last:
                for j in range(nu):
                    us[j] = u_np1[j]
            else:
                s_u = (k + (0.0 if st == 0 else (1.0 if st == 3 else 0.5))) / n_sub
                for j in range(nu):
                    us[j] = u_n[j] + s_u * (u_np1[j] - u_n[j])
            if st == 0:
                for i in range(n_y):
                    yt[i] = yc[i]
            elif st == 3:
                for i in range(n_y):
                    yt[i] = yc[i] + h * K[2, i]
            else:
                for i in range(n_y):
                    yt[i] = yc[i] + 0.5 * h * K[st - 1, i]
            # node states: polytropic volumes (paper eq. 5), then the boundaries
            if mode != MODE_FLOWS:
                for i in range(nv):
                    V = vol_f[i, 0]
                    if vol_i[i, 0] >= 0:
                        V = shape_value_row(vol_i[i, 0], sh_x, sh_y, i, vol_i[i, 2],
                                            us[vol_i[i, 1]])
                    if yt[i] <= 0.0:
                        P[i] = 0.0
                        T[i] = vol_f[i, 4]
                    else:
                        rho = yt[i] / V
                        Pi = vol_f[i, 1] * (rho / vol_f[i, 2]) ** vol_f[i, 3]
                        P[i] = Pi
                        T[i] = Pi / (rho * R_gas)
                for j in range(nb):
                    P[nv + j] = bnd_f[j, 0]
                    T[nv + j] = bnd_f[j, 1]
            if mode == MODE_STATES:
                return
            # link flows and mass balance (MODE_FLOWS: flows only, dy untouched)
            if mode != MODE_FLOWS:
                for i in range(nv):
                    dy[i] = 0.0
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
                    t = link_i[l, 5]
                    q_ref = lv_reference_flow_row(us[link_i[l, 4]], tab_x, tab_y, t, tab_n[t],
                                                  link_f[l, 0])
                    if q_ref != 0.0:
                        ql = lv_scaled_flow_c(q_ref, P[a], T[a], P[b], T[b], P[c], T[c],
                                              link_f[l, 8], link_f[l, 9], link_f[l, D0],
                                              link_f[l, D0 + 1], link_f[l, D0 + 2],
                                              link_f[l, D0 + 3], link_f[l, D0 + 4], link_f[l, 7])
                elif kind == ISO6358:
                    ql = iso6358_mass_flow(P[a], P[b], T[a], T[b], link_f[l, 0], link_f[l, 1],
                                           link_f[l, 2], link_f[l, 3], link_f[l, 4],
                                           link_f[l, 5], link_f[l, 6])
                elif kind == NOZZLE:
                    ql = isentropic_nozzle_mass_flow_c(P[a], P[b], T[a], T[b], link_f[l, 0],
                                                       link_f[l, D0], link_f[l, D0 + 1],
                                                       link_f[l, D0 + 2], link_f[l, D0 + 3],
                                                       link_f[l, D0 + 4], link_f[l, 2])
                elif kind == MASS_SOURCE:
                    ql = link_f[l, 0] * us[link_i[l, 4]]
                elif kind == COMPRESSOR:
                    if P[b] < link_f[l, 0]:
                        t = link_i[l, 5]
                        ql = _compressor_flow(P[b], tab_x, tab_y, t, tab_n[t])
                elif kind == PROP_VALVE:
                    A_in, A_ex = spool_areas(us[link_i[l, 4]], link_f[l, 1], link_f[l, 2],
                                             link_f[l, 3])
                    if A_in > 0.0:
                        ql += isentropic_nozzle_mass_flow_c(
                            P[b], P[a], T[b], T[a], link_f[l, 0] * A_in, link_f[l, D0],
                            link_f[l, D0 + 1], link_f[l, D0 + 2], link_f[l, D0 + 3],
                            link_f[l, D0 + 4], link_f[l, 5])
                    if A_ex > 0.0:
                        ql -= isentropic_nozzle_mass_flow_c(
                            P[a], P[c], T[a], T[c], link_f[l, 0] * A_ex, link_f[l, D0],
                            link_f[l, D0 + 1], link_f[l, D0 + 2], link_f[l, D0 + 3],
                            link_f[l, D0 + 4], link_f[l, 5])
                q[l] = ql
                if mode == MODE_FLOWS:
                    continue
                if c >= 0:
                    # three-port: the input picks the open path; supply b -> a carries q,
                    # exhaust a -> c carries -q (each may reverse with the pressures)
                    if us[link_i[l, 4]] > 0.0:
                        src, dst, mag = b, a, ql
                        dy[nv + l] = ql
                        dy[nv + nl + l] = 0.0
                    else:
                        src, dst, mag = a, c, -ql
                        dy[nv + l] = 0.0
                        dy[nv + nl + l] = -ql
                else:
                    src, dst, mag = a, b, ql  # signed: q > 0 from a to b
                    dy[nv + l] = ql if ql > 0.0 else 0.0
                    dy[nv + nl + l] = -ql if ql < 0.0 else 0.0
                if src < nv:
                    dy[src] -= mag
                if dst < nv:
                    dy[dst] += mag
            if mode == MODE_FLOWS:
                return
            for i in range(n_y):
                K[st, i] = dy[i]
        if not last:
            for i in range(n_y):
                yc[i] = yc[i] + h / 6.0 * (K[0, i] + 2.0 * K[1, i] + 2.0 * K[2, i] + K[3, i])


@njit(cache=True, error_model="numpy")
def _run_kernel(yc, H, n_sub, u_n, u_np1, net, dy, q, P, T, mode):
    vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y, tab_n, R_gas = net
    n_y = yc.shape[0]
    K = np.empty((4, n_y))
    yt = np.empty(n_y)
    us = np.empty(u_n.shape[0])
    _kernel(yc, H, n_sub, u_n, u_np1, vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x,
            tab_y, tab_n, R_gas, K, dy, yt, us, q, P, T, mode)


@njit(cache=True, error_model="numpy")
def node_states(m, u, net, P, T):
    """Fill absolute pressures ``P`` [Pa] and temperatures ``T`` [K] of all nodes (volumes first,
    then boundaries) from masses ``m`` [kg] and inputs ``u``."""
    nv = net[0].shape[0]
    _run_kernel(m[:nv].copy(), 0.0, 0, u, u, net, np.empty(0), np.empty(0), P, T, MODE_STATES)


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


@njit(cache=True, error_model="numpy")
def _band_slope(dP_lin, beta):
    return dP_lin ** (beta - 1.0)


def _derived_constants(kind: str, row: np.ndarray, R_gas: float) -> None:
    """Store the per-link constants the kernels read from ``row[D0:]``: the linear-band slope
    factor dP_lin^(beta-1) [Pa^(beta-1)] of power-law links and DPVs, the nozzle constants
    (1/k, 2/(k+1), C1, C2, r_chk) of nozzle-law links (same expressions as the laws, so the kernels
    give the results of the plain laws to the last bit)."""
    if kind == "power_law":
        row[D0] = _band_slope(row[2], row[1])
    elif kind == "dpv":
        row[D0] = _band_slope(row[3], row[2])
    elif kind in ("levelling_valve", "nozzle", "proportional_valve"):
        k = row[{"levelling_valve": 6, "nozzle": 1, "proportional_valve": 4}[kind]]
        row[D0:D0 + 5] = nozzle_constants(k, R_gas)


# --------------------------------------------------------------------------------------------
# data model and builder
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class VolumeSpec:
    """A volume of the network.

    Parameters
    ----------
    name : str
        Node name (``"spring1.a"``); its mass state is ``name + ".m"``.
    V : float or Shape
        Rigid volume [m^3], or a :class:`Shape` V(x) [m^3] of the input ``input`` [m].
    P_0, T_0 : float
        Reference state of the polytropic law [Pa] absolute, [K] (rho_0 = P_0/(R T_0)).
    kappa : float
        Polytropic index [-], 1.0 .. 1.4.
    input : str or None
        Name of the input driving V (spring height or deflection) [m].
    """

    name: str
    V: float | Shape
    P_0: float
    T_0: float
    kappa: float = kappa_air
    input: str | None = None


@dataclass(frozen=True)
class BoundarySpec:
    """A boundary node at constant pressure ``P`` [Pa] (absolute) and temperature ``T`` [K]."""

    name: str
    P: float
    T: float


@dataclass(frozen=True)
class LinkSpec:
    """A link (flow device). ``kind`` is a key of :data:`KIND_PARAMS`; ``nodes`` (from, to) or
    (spring, supply, exhaust); ``params`` in SI units; ``input`` names the driving input;
    ``table`` = (x, q) for LV (theta [rad] -> q_ref [kg/s]) and compressor (P [Pa] -> q [kg/s])."""

    name: str
    kind: str
    nodes: tuple[str, ...]
    params: Mapping[str, float] = field(default_factory=dict)
    input: str | None = None
    table: tuple[Sequence[float], Sequence[float]] | None = None


@dataclass
class NetworkResult:
    """Samples of a network run: time ``t`` [s], states ``y`` (n_t, n_y), link flows ``q``
    [kg/s] (n_t, n_l), node pressures ``P`` [Pa] and temperatures ``T`` [K] (n_t, n_nodes),
    inputs ``U`` (n_t, n_inputs) in SI."""

    network: PneumaticNetwork
    t: np.ndarray
    y: np.ndarray
    q: np.ndarray
    P: np.ndarray
    T: np.ndarray
    U: np.ndarray | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        """``"<volume>.m"`` / ``"<link>.m_pos"`` / ``"<link>.m_neg"`` states, ``"<node>.p"`` [Pa],
        ``"<node>.T"`` [K], ``"<link>.mdot"`` [kg/s], or an input by name (SI)."""
        net = self.network
        if name in net.state_index:
            return self.y[:, net.state_index[name]]
        node, _, what = name.rpartition(".")
        if what == "p" and node in net.node_index:
            return self.P[:, net.node_index[node]]
        if what == "T" and node in net.node_index:
            return self.T[:, net.node_index[node]]
        if what == "mdot" and node in net.link_index:
            return self.q[:, net.link_index[node]]
        if self.U is not None and name in net.input_index:
            return self.U[:, net.input_index[name]]
        raise KeyError(f"unknown network channel {name!r}")

    def total_mass(self) -> np.ndarray:
        """Total air mass in the volumes [kg] at each sample."""
        return self.y[:, : len(self.network.volume_names)].sum(axis=1)


class PneumaticNetwork:
    """A compiled pneumatic network (use :func:`build_network` or :func:`load_network`)."""

    def __init__(
        self,
        volumes: Sequence[VolumeSpec],
        boundaries: Sequence[BoundarySpec],
        links: Sequence[LinkSpec],
        R_gas: float = R_air,
        where: str = "network",
    ) -> None:
        self.volumes = tuple(volumes)
        self.boundaries = tuple(boundaries)
        self.links = tuple(links)
        self.R_gas = float(R_gas)
        self.volume_names = [v.name for v in volumes]
        self.boundary_names = [b.name for b in boundaries]
        self.link_names = [lk.name for lk in links]
        names = self.volume_names + self.boundary_names
        if len(set(names)) != len(names) or len(set(self.link_names)) != len(self.link_names):
            raise ParameterError(where, "", "node and link names must be unique")
        self.node_index = {n: i for i, n in enumerate(names)}
        self.link_index = {n: i for i, n in enumerate(self.link_names)}
        inputs: list[str] = []
        for v in volumes:
            if v.input and v.input not in inputs:
                inputs.append(v.input)
        for lk in links:
            if lk.input and lk.input not in inputs:
                inputs.append(lk.input)
        self.input_names = inputs
        self.input_index = {n: i for i, n in enumerate(inputs)}
        nl = len(links)
        self.state_names = (
            [f"{v}.m" for v in self.volume_names]
            + [f"{lk}.m_pos" for lk in self.link_names]
            + [f"{lk}.m_neg" for lk in self.link_names]
        )
        self.state_index = {n: i for i, n in enumerate(self.state_names)}
        nv, nb = len(volumes), len(boundaries)
        vol_i = np.full((nv, 3), -1, np.int64)
        vol_f = np.zeros((nv, 5))
        sh_x = np.zeros((max(nv, 1), NS))
        sh_y = np.zeros((max(nv, 1), NS))
        for i, v in enumerate(volumes):
            for key, val, lo, hi, unit in (("P_0", v.P_0, 1e3, 1e8, "Pa"),
                                           ("T_0", v.T_0, 100.0, 1000.0, "K"),
                                           ("kappa", v.kappa, 1.0, 1.4, "-")):
                if not lo <= float(val) <= hi:
                    raise ParameterError(where, f"{v.name}.{key}", f"value {val} out of range "
                                         f"(allowed: {lo:g} <= x <= {hi:g} [{unit}])")
            if not isinstance(v.V, Shape) and not float(v.V) > 0.0:
                raise ParameterError(where, f"{v.name}.V", f"value {v.V} out of range "
                                     "(allowed: 0 < x [m^3])")
            rho_0 = ideal_gas_density(v.P_0, v.T_0, self.R_gas)
            vol_f[i, 1:] = (v.P_0, rho_0, v.kappa, v.T_0)
            if isinstance(v.V, Shape):
                if not v.input:
                    raise ParameterError(where, v.name, "a volume shape needs an input")
                xs, ys, n = v.V.arrays()
                if n > NS:
                    raise ParameterError(where, v.name, f"at most {NS} shape points")
                vol_i[i] = (v.V.kind, self.input_index[v.input], n)
                sh_x[i, :n] = xs
                sh_y[i, :n] = ys
            else:
                vol_f[i, 0] = float(v.V)
        bnd_f = np.array([(b.P, b.T) for b in boundaries], float).reshape(nb, 2)
        link_i = np.full((nl, 6), -1, np.int64)
        link_f = np.zeros((nl, NF))
        tables = [lk for lk in links if lk.kind in TABLE_KINDS]
        tab_x = np.zeros((max(len(tables), 1), NS))
        tab_y = np.zeros((max(len(tables), 1), NS))
        tab_n = np.zeros(max(len(tables), 1), np.int64)
        n_tab = 0
        for l, lk in enumerate(links):
            w = f"link {lk.name!r}"
            if lk.kind not in KIND_CODES:
                raise ParameterError(where, lk.name, f"unknown kind {lk.kind!r} "
                                     f"(allowed: {', '.join(KIND_CODES)})")
            n_ports = 3 if lk.kind in THREE_PORT else 2
            if len(lk.nodes) != n_ports:
                raise ParameterError(where, lk.name, f"{lk.kind} needs {n_ports} nodes")
            for nd in lk.nodes:
                if nd not in self.node_index:
                    raise ParameterError(where, lk.name, f"unknown node {nd!r}")
            ports = [self.node_index[nd] for nd in lk.nodes] + [-1]
            link_i[l, 0] = KIND_CODES[lk.kind]
            link_i[l, 1:4] = ports[:3] if n_ports == 3 else (ports[0], ports[1], -1)
            if lk.kind in ("levelling_valve", "proportional_valve", "mass_source"):
                if not lk.input:
                    raise ParameterError(where, lk.name, f"{lk.kind} needs an input")
                link_i[l, 4] = self.input_index[lk.input]
            spec = KIND_PARAMS[lk.kind]
            unknown = sorted(set(lk.params) - set(spec))
            if unknown:
                raise ParameterError(where, f"{lk.name}.{unknown[0]}",
                                     f"unknown parameter (allowed: {', '.join(spec)})")
            for j, (pname, (default, lo, hi, unit)) in enumerate(spec.items()):
                val = lk.params.get(pname, default)
                if val is None:
                    raise ParameterError(where, f"{lk.name}.{pname}", f"missing [{unit}]")
                if not (lo <= float(val) <= hi):
                    raise ParameterError(where, f"{lk.name}.{pname}",
                                         f"value {val} out of range (allowed: {lo} <= x <= {hi}"
                                         f" [{unit}])")
                link_f[l, j] = float(val)
            if lk.kind == "levelling_valve":  # nozzle flows at the reference pressures
                k_, r_ = link_f[l, 6], link_f[l, 7]
                T_r = link_f[l, 5]
                link_f[l, 8] = isentropic_nozzle_mass_flow(link_f[l, 1], link_f[l, 2], T_r, T_r,
                                                           1.0, k_, self.R_gas, r_)
                link_f[l, 9] = isentropic_nozzle_mass_flow(link_f[l, 3], link_f[l, 4], T_r, T_r,
                                                           1.0, k_, self.R_gas, r_)
                if not (link_f[l, 8] > 0.0 and link_f[l, 9] > 0.0):
                    raise ParameterError(where, lk.name, "reference pressures must have "
                                         "P_sup_up > P_sup_dn and P_ex_up > P_ex_dn")
            _derived_constants(lk.kind, link_f[l], self.R_gas)
            if lk.kind in TABLE_KINDS:
                if lk.table is None:
                    raise ParameterError(where, lk.name, f"{lk.kind} needs a table ({w})")
                x, yv = (np.asarray(a, float) for a in lk.table)
                if len(x) < 2 or len(x) != len(yv) or len(x) > NS or np.any(np.diff(x) <= 0):
                    raise ParameterError(where, lk.name, f"table needs 2..{NS} points with "
                                         "strictly increasing abscissa and equal lengths")
                tab_x[n_tab, : len(x)] = x
                tab_y[n_tab, : len(x)] = yv
                tab_n[n_tab] = len(x)
                link_i[l, 5] = n_tab
                n_tab += 1
        self.arrays = (vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y, tab_n,
                       self.R_gas)
        #: spring volume name -> :class:`AirSpring` (area, stopper) when read from a file
        self.air_springs: dict[str, AirSpring] = {}

    # -- helpers -----------------------------------------------------------------------------
    def inputs(self, values: Mapping[str, float] | Sequence[float] | np.ndarray) -> np.ndarray:
        """Input vector from a name -> value mapping (all inputs required) or a sequence."""
        if isinstance(values, Mapping):
            missing = [n for n in self.input_names if n not in values]
            if missing:
                raise KeyError(f"missing inputs {missing}")
            return np.array([float(values[n]) for n in self.input_names])
        u = np.asarray(values, float).reshape(-1)
        if u.shape[0] != len(self.input_names):
            raise ValueError(f"expected {len(self.input_names)} inputs {self.input_names}")
        return u

    def volume(self, name: str, u: np.ndarray) -> float:
        """Current volume [m^3] of volume node ``name`` at inputs ``u``."""
        i = self.node_index[name]
        vol_i, vol_f, sh_x, sh_y = self.arrays[:4]
        if vol_i[i, 0] < 0:
            return float(vol_f[i, 0])
        x = float(np.asarray(u, float)[vol_i[i, 1]])
        return float(shape_value_row(int(vol_i[i, 0]), sh_x, sh_y, i, int(vol_i[i, 2]), x))

    def initial_state(
        self, pressures: Mapping[str, float] | None = None, u: np.ndarray | None = None
    ) -> np.ndarray:
        """State with each volume at the given absolute pressure [Pa] (default: its P_0) at
        inputs ``u``; link accumulators zero."""
        pressures = pressures or {}
        u = np.zeros(len(self.input_names)) if u is None else self.inputs(u)
        y = np.zeros(len(self.state_names))
        for i, v in enumerate(self.volumes):
            P = float(pressures.get(v.name, v.P_0))
            rho0 = ideal_gas_density(v.P_0, v.T_0, self.R_gas)
            y[i] = density_from_pressure(P, v.P_0, rho0, v.kappa) * self.volume(v.name, u)
        return y

    def rhs(self, y: np.ndarray, u) -> tuple[np.ndarray, np.ndarray]:
        """(dy/dt [kg/s], link flows q [kg/s]) at state ``y`` and inputs ``u``."""
        y = np.asarray(y, float)
        dy = np.empty_like(y)
        q = np.empty(len(self.links))
        nn = len(self.node_index)
        network_rhs(y, self.inputs(u), self.arrays, dy, q, np.empty(nn), np.empty(nn))
        return dy, q

    def node_pressures(self, y: np.ndarray, u) -> np.ndarray:
        """Absolute pressures [Pa] of all nodes (volumes then boundaries)."""
        nn = len(self.node_index)
        P, T = np.empty(nn), np.empty(nn)
        node_states(np.asarray(y, float)[: len(self.volumes)], self.inputs(u), self.arrays, P, T)
        return P

    def advance(self, y, t_n: float, t_np1: float, u_n, u_np1, h_a: float):
        """One macro step t_n -> t_{n+1} [s] by RK4 with step <= ``h_a`` [s] (equal sub-steps,
        ceil((t_{n+1}-t_n)/h_a) of them), inputs linear between ``u_n`` and ``u_np1``.
        Returns (y_{n+1}, link flows at t_{n+1} [kg/s])."""
        H = float(t_np1 - t_n)
        n_sub = max(1, int(math.ceil(H / h_a - 1e-9)))
        return rk4_advance(np.asarray(y, float), H, n_sub, self.inputs(u_n), self.inputs(u_np1),
                           self.arrays)

    def simulate(self, t, U, y0, h_a: float) -> NetworkResult:
        """Run over sample times ``t`` [s] with input history ``U`` (n_t, n_inputs) given at the
        samples (linear in between) from state ``y0``, RK4 step <= ``h_a`` [s]."""
        t = np.asarray(t, float)
        U = np.asarray(U, float).reshape(len(t), len(self.input_names))
        Y, Q, P, T = _simulate(np.asarray(y0, float), t, U, float(h_a), self.arrays)
        return NetworkResult(self, t, Y, Q, P, T, U)

    def boundary_exchange(self, y: np.ndarray) -> tuple[float, float]:
        """(supplied, exhausted) [kg]: cumulative mass that entered the volumes from boundary
        nodes and left them to boundary nodes, from the link accumulators of state ``y``."""
        nv, nl = len(self.volumes), len(self.links)
        link_i = self.arrays[5]
        sup = exh = 0.0
        for l in range(nl):
            pos, neg = float(y[nv + l]), float(y[nv + nl + l])
            a, b, c = (int(x) for x in link_i[l, 1:4])
            moves = [(b, a, pos), (a, c, neg)] if c >= 0 else [(a, b, pos), (b, a, neg)]
            for src, dst, mass in moves:
                if src >= nv and dst < nv:
                    sup += mass
                elif src < nv and dst >= nv:
                    exh += mass
        return sup, exh


def build_network(
    volumes: Sequence[VolumeSpec],
    boundaries: Sequence[BoundarySpec],
    links: Sequence[LinkSpec],
    R_gas: float = R_air,
) -> PneumaticNetwork:
    """Build a :class:`PneumaticNetwork` from specs (``R_gas`` [J/(kg K)])."""
    return PneumaticNetwork(volumes, boundaries, links, R_gas)


def read_meta(top: Table) -> dict[str, str]:
    """Read the optional ``[meta]`` table (strings only: source, note, ...)."""
    if not top.has("meta"):
        return {}
    meta = top.table("meta")
    out = {k: meta.string(k) for k in list(meta.data)}
    meta.finish()
    return out


def _shape_from(t: Table, unit: str, finish: bool = False) -> Shape:
    kind = t.choice("shape", ("poly", "table"))
    if kind == "poly":
        shape = Shape.polynomial(t.numbers("coefficients", min_length=1))
    else:
        x = t.numbers("x", min_length=2, unit="m")
        vals = t.numbers("values", length=len(x), unit=unit)
        if np.any(np.diff(x) <= 0):
            raise t.fail("x", "must be strictly increasing")
        shape = Shape(SHAPE_TABLE, tuple(x), tuple(vals))
    if finish:
        t.finish()
    return shape


def load_network(path: str | Path) -> PneumaticNetwork:
    """Read a network TOML file (``[gas]``, ``[[boundary]]``, ``[[volume]]``, ``[[link]]``).

    Pressures are absolute [Pa], temperatures [K], volumes [m^3], angles [rad]; see
    ``solver/parameter_sets/paper_air_suspension.toml`` for the layout.
    """
    top = Table.from_file(path, ParameterError)
    read_meta(top)
    gas = top.table("gas")
    R_gas = gas.number("R", lo=200.0, hi=400.0, unit="J/(kg K)")
    kappa = gas.number("kappa", lo=1.0, hi=1.4, default=kappa_air)
    gas.finish()
    bnds = []
    for b in top.tables("boundary"):
        bnds.append(BoundarySpec(b.string("name"), b.number("P", lo=1e4, hi=5e6, unit="Pa"),
                                 b.number("T", lo=200.0, hi=400.0, unit="K")))
        b.finish()
    springs: dict[str, AirSpring] = {}
    if top.has("air_spring"):
        st = top.table("air_spring")
        for sname in list(st.data):
            springs[sname] = _air_spring_from(st.table(sname))
        st.finish()
    vols = []
    spring_of: dict[str, str] = {}
    for v in top.tables("volume", min_length=1):
        name = v.string("name")
        kind = v.choice("kind", ("rigid", "spring"))
        if kind == "rigid":
            V: float | Shape = v.number("V", lo=0.0, lo_open=True, hi=10.0, unit="m^3")
            inp = None
        else:
            if v.has("air_spring"):
                sname = v.choice("air_spring", tuple(springs) or ("(none defined)",))
                V = springs[sname].volume
                spring_of[name] = sname
            else:
                V = _shape_from(v, "m^3")
            inp = v.string("input")
        vols.append(VolumeSpec(
            name, V, v.number("P_0", lo=1e4, hi=5e6, unit="Pa"),
            v.number("T_0", lo=200.0, hi=400.0, unit="K"),
            v.number("kappa", lo=1.0, hi=1.4, default=kappa), inp,
        ))
        v.finish()
    links = []
    for lt in top.tables("link"):
        name = lt.string("name")
        kind = lt.choice("kind", tuple(KIND_CODES))
        raw = lt._get("nodes", None)  # Table has no reader for arrays of strings
        if not isinstance(raw, list) or not all(isinstance(n, str) for n in raw):
            raise lt.fail("nodes", "expected an array of node names (from, to) or "
                          "(spring, supply, exhaust)")
        nodes = tuple(raw)
        inp = lt.string("input", default=None)
        table = None
        if kind == "levelling_valve":
            x = lt.numbers("theta", min_length=2, unit="rad")
            table = (x, lt.numbers("mdot", length=len(x), unit="kg/s"))
        elif kind == "compressor":
            x = lt.numbers("pressure", min_length=2, unit="Pa")
            table = (x, lt.numbers("mdot", length=len(x), unit="kg/s"))
        params = {}
        for pname, (default, lo, hi, unit) in KIND_PARAMS[kind].items():
            if default is None or lt.has(pname):
                params[pname] = lt.number(pname, lo=lo, hi=hi, unit=unit)
        lt.finish()
        links.append(LinkSpec(name, kind, nodes, params, inp, table))
    top.finish()
    net = PneumaticNetwork(vols, bnds, links, R_gas, where=str(path))
    net.air_springs = {vol: springs[sname] for vol, sname in spring_of.items()}
    return net


def _air_spring_from(t: Table) -> AirSpring:
    variable = t.choice("variable", ("height", "deflection"))
    vol = _shape_from(t.table("volume"), "m^3", finish=True)
    area = _shape_from(t.table("area"), "m^2", finish=True)
    spring = AirSpring(
        vol, area, variable, t.number("x_0", lo=-1.0, hi=1.0, unit="m"),
        t.number("k_stop", lo=0.0, hi=1e9, default=0.0, unit="N/m"),
        t.number("c_comp", lo=0.0, hi=1.0, default=1.0, unit="m"),
        t.number("c_ext", lo=0.0, hi=1.0, default=1.0, unit="m"),
    )
    t.finish()
    return spring


def parameter_file(name: str) -> Path:
    """Path of a shipped parameter set ``name`` (file in solver/parameter_sets/)."""
    return Path(str(resources.files("solver") / "parameter_sets" / name))


def vehicle_air_suspension(path: str | Path | None = None) -> PneumaticNetwork:
    """The 4-spring vehicle network (default: ``paper_air_suspension.toml``, representative).

    Inputs ``spring<j>.d_a`` [m] (+ compression) and ``lv<j>.theta`` [rad]; nodes
    ``spring<j>.a`` (spring A), ``spring<j>.b`` (reservoir B), ``mr``, ``atm``; links
    ``orifice<j>`` (+ A to B), ``lv<j>`` (+ supply), ``dpv1``/``dpv2`` (+ right to left).
    ``net.air_springs["spring<j>.a"]`` is the :class:`AirSpring` (A_e(d_A), stopper) giving the
    vertical force of paper eq. 8 from P_A.
    """
    return load_network(path or parameter_file("paper_air_suspension.toml"))


def vehicle_channels(res: NetworkResult) -> dict[str, np.ndarray]:
    """Channels of the result registry (solver/variables.py) from a run of
    :func:`vehicle_air_suspension`: ``spring<j>.p_a``, ``spring<j>.p_b`` [Pa] absolute,
    ``spring<j>.d_a`` [m], ``lv<j>.theta`` [rad], ``lv<j>.mdot``, ``orifice<j>.mdot``,
    ``dpv<k>.mdot`` [kg/s] with the registry's signs (LV + supply, orifice + spring to
    reservoir, DPV + right to left)."""
    out: dict[str, np.ndarray] = {}
    for j in range(1, 5):
        out[f"spring{j}.p_a"] = res[f"spring{j}.a.p"]
        out[f"spring{j}.p_b"] = res[f"spring{j}.b.p"]
        if res.U is not None:
            out[f"spring{j}.d_a"] = res[f"spring{j}.d_a"]
            out[f"lv{j}.theta"] = res[f"lv{j}.theta"]
        out[f"lv{j}.mdot"] = res[f"lv{j}.mdot"]
        out[f"orifice{j}.mdot"] = res[f"orifice{j}.mdot"]
    for k in (1, 2):
        out[f"dpv{k}.mdot"] = res[f"dpv{k}.mdot"]
    return out
