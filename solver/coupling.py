"""Interface between the vehicle model and the air suspension network.

The vehicle gives the network its inputs: air-spring deflections d_A and levelling-valve lever
angles theta_L = theta_geom(q) + theta_0 (3-D rod geometry incl. bogie yaw, plus the user's
initial offset). The network gives the vehicle the air-spring vertical forces
F_AS = (P_A - P_at) A_e(d_A) + F_S(d_A) (paper eq. 8) at the current air masses; the quasi-static
model takes them linearised about the predicted deflection d*: F = F* + k* (d_A - d*), with k*
the closed-spring stiffness dF/dd_A at fixed air mass (polytropic, from the network itself), or,
for the controlled exchange, the stiffness of spring and reservoir together (same expression with
the reservoir volume added: their orifice equalises the pressures within a vehicle step).

A dead-zone override (scenario ``lv.dead_zone_deg``) is applied on the input side: the valve sees
theta_eff = sign(theta) max(|theta| + dz_file - dz_new, 0), so its flow is zero for
|theta| < dz_new and the characteristic keeps its shape beyond the dead zone.

Symbols
-------
========  =============================================================  =====
symbol    meaning                                                        unit
========  =============================================================  =====
d_A       air-spring deflection, + compression                           m
theta_L   LV lever angle, + towards supply                               rad
theta_0   initial LV offset (scenario)                                   rad
P_A, P_B  spring and reservoir pressure (absolute)                       Pa
F_AS      air-spring vertical force                                      N
k_AS      closed-spring vertical stiffness dF_AS/dd_A                    N/m
m_A, m_B  air masses of spring and reservoir                             kg
========  =============================================================  =====
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .constants import p_atm
from .pneumatics.air_spring import (
    air_spring_force,
    closed_spring_stiffness,
    shape_slope,
    shape_value,
    stopper_force,
)
from .pneumatics.network import PneumaticNetwork
from .pneumatics.network_kernel import (
    network_rhs,
    network_rhs_into,
    node_states,
    node_states_into,
    rhs_work,
)
from .vehicle.kinematics import (
    kinematics_work,
    suspension_kinematics_into,
)


@njit(cache=True, error_model="numpy")
def _spring_forces_kernel(P, d, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y, kappa, stiff,
                          F, k, V_add):
    """F_AS [N] (and, if ``stiff``, k_AS [N/m]) of the 4 springs: the same expressions as
    :meth:`AirSpring.force` / :meth:`AirSpring.stiffness` (sp_i: volume kind, n, area kind, n;
    sp_f: sign (+1 height, -1 deflection), x_0, k_stop, c_comp, c_ext)."""
    for j in range(4):
        x = d[j]
        Pj = P[node_a[j]]
        s = sp_f[j, 0]
        dfl = (sp_f[j, 1] - x) if s > 0.0 else (x - sp_f[j, 1])
        nv, na = sp_i[j, 1], sp_i[j, 3]
        A_e = shape_value(sp_i[j, 2], a_x[j, :na], a_y[j, :na], na, x)
        F_S = stopper_force(dfl, sp_f[j, 3], sp_f[j, 4], sp_f[j, 2])
        F[j] = air_spring_force(Pj, P_at, A_e, F_S)
        if stiff:
            k_stop = sp_f[j, 2] if (dfl > sp_f[j, 3] or -dfl > sp_f[j, 4]) else 0.0
            V = shape_value(sp_i[j, 0], v_x[j, :nv], v_y[j, :nv], nv, x) + V_add[j]
            dV = s * shape_slope(sp_i[j, 0], v_x[j, :nv], v_y[j, :nv], nv, x)
            dA = s * shape_slope(sp_i[j, 2], a_x[j, :na], a_y[j, :na], na, x)
            k[j] = closed_spring_stiffness(Pj, P_at, V, dV, A_e, dA, kappa[j]) + k_stop


@njit(cache=True, error_model="numpy")
def _linearised_kernel(y, u, net, n_nodes, iu_d, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y,
                       kappa, V_add, F, k):
    """F_AS - k_AS d* [N] into F and k_AS [N/m] into k (4 each) at air state y and inputs u:
    node states, spring forces and stiffness in one call (see :meth:`linearised_forces`)."""
    _linearised_into(y, u, net, iu_d, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y, kappa, V_add,
                     F, k, air_side_work(y.shape[0], n_nodes, net))


@njit(cache=True, error_model="numpy", _nrt=False)
def _linearised_into(y, u, net, iu_d, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y, kappa, V_add,
                     F, k, xw):
    """:func:`_linearised_kernel` with the work arrays ``xw`` of :func:`air_side_work`."""
    P, T, d, _, _, _, _, work, _ = xw
    node_states_into(y, u, net, P, T, work)
    for j in range(4):
        d[j] = u[iu_d[j]]
    _spring_forces_kernel(P, d, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y, kappa, True, F, k,
                          V_add)
    for j in range(4):
        F[j] -= k[j] * d[j]


@njit(cache=True, error_model="numpy")
def air_side_work(n_y, n_nodes, net):
    """Work arrays of the air side of one exchange (:func:`_linearised_into`,
    :func:`_flow_change_into`, :func:`_inputs_into`): node P [Pa], T [K], four spring
    deflections and lever angles, a state rate and two sets of link flows, and the
    right-hand side's own (:func:`~solver.pneumatics.network_kernel.rhs_work`) and the
    suspension kinematics' (:func:`~solver.vehicle.kinematics.kinematics_work`)."""
    nl = net[5].shape[0]
    return (np.empty(n_nodes), np.empty(n_nodes), np.empty(4), np.empty(4), np.empty(n_y),
            np.empty(nl), np.empty(nl), rhs_work(n_y, net), kinematics_work())


@njit(cache=True, error_model="numpy")
def _inputs_kernel(q, O, A, body, sg, lg, iu, theta_0, dz_file, dz_new, vent_j, theta_vent,
                   u):
    """Network inputs u (d_A [m] and theta_L [rad] at their indices iu, others 0) at vehicle
    state q in frames O, A: the values of :meth:`AirVehicleCoupling.inputs` (dz_new < 0: no
    dead-zone override; vent_j < 0: no vented spring, else that LV (0..3) at theta_vent)."""
    _inputs_into(q, O, A, body, sg, lg, iu, theta_0, dz_file, dz_new, vent_j, theta_vent, u,
                 np.empty(4), np.empty(4), kinematics_work())


@njit(cache=True, error_model="numpy", _nrt=False)
def _inputs_into(q, O, A, body, sg, lg, iu, theta_0, dz_file, dz_new, vent_j, theta_vent, u,
                 d, th, kw):
    """:func:`_inputs_kernel` with work arrays d, th (4 each) for the deflections and angles
    and kw (:func:`~solver.vehicle.kinematics.kinematics_work`)."""
    suspension_kinematics_into(q, O, A, body, sg, lg, d, th, kw)
    for i in range(u.shape[0]):
        u[i] = 0.0
    for j in range(4):
        u[iu[j]] = d[j]
        t = th[j] + theta_0[j]
        if dz_new >= 0.0:
            a = max(abs(t) + dz_file[j] - dz_new, 0.0)
            t = a if t > 0.0 else (-a if t < 0.0 else 0.0)
        u[iu[4 + j]] = t
    if vent_j >= 0:
        u[iu[4 + vent_j]] = theta_vent


@njit(cache=True, error_model="numpy")
def _flow_change_kernel(y, u_a, u_b, net, n_nodes):
    """max |q(y, u_b) - q(y, u_a)| over the links [kg/s] (two RHS evaluations)."""
    return _flow_change_into(y, u_a, u_b, net, air_side_work(y.shape[0], n_nodes, net))


@njit(cache=True, error_model="numpy", _nrt=False)
def _flow_change_into(y, u_a, u_b, net, xw):
    """:func:`_flow_change_kernel` with the work arrays ``xw`` of :func:`air_side_work`."""
    P, T, _, _, dy, qa, qb, work, _ = xw
    network_rhs_into(y, u_a, net, dy, qa, P, T, work)
    network_rhs_into(y, u_b, net, dy, qb, P, T, work)
    m = 0.0
    for i in range(qa.shape[0]):
        m = max(m, abs(qb[i] - qa[i]))
    return m


@njit(cache=True, error_model="numpy")
def _air_rows_kernel(Y, U, net, iu_d, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y, kappa,
                     PP, QQ, FF):
    """Per row n: node pressures PP[n], link flows QQ[n] and spring forces FF[n] at Y[n], U[n]
    (the values of :meth:`AirVehicleCoupling.channels`, for all recorded steps at once)."""
    nn = PP.shape[1]
    dy = np.empty(Y.shape[1])
    P = np.empty(nn)
    T = np.empty(nn)
    d = np.empty(4)
    k = np.empty(4)
    F = np.empty(4)
    for r in range(Y.shape[0]):
        y = Y[r].copy()
        u = U[r].copy()
        q = np.empty(QQ.shape[1])
        network_rhs(y, u, net, dy, q, P, T)
        for j in range(4):
            d[j] = u[iu_d[j]]
        _spring_forces_kernel(P, d, node_a, P_at, sp_i, sp_f, v_x, v_y, a_x, a_y, kappa,
                              False, F, k, k)  # k, V_add: unused without stiffness
        PP[r] = P
        QQ[r] = q
        FF[r] = F


@dataclass
class AirVehicleCoupling:
    """Maps vehicle states to network inputs and air states to spring forces.

    Parameters
    ----------
    model : QuasiStaticModel
        Vehicle equations (gives d_A and theta_geom through ``spring_and_lever``).
    net : PneumaticNetwork
        The 4-spring network with inputs ``spring<j>.d_a`` and ``lv<j>.theta``.
    theta_0 : array of 4 float
        Initial LV offsets [rad], + towards supply.
    dead_zone : float, optional
        Override of the LV dead-zone half-width [rad] (None: as in the network file).
    P_at : float
        Atmospheric pressure [Pa].
    vent : (spring 1..4, t_start [s]) or None
        Fault: from t_start that spring's LV is held at the most negative angle of its table
        (exhaust fully open), so the spring and its reservoir vent to atmosphere.
    """

    model: object
    net: PneumaticNetwork
    theta_0: np.ndarray
    dead_zone: float | None = None
    P_at: float = p_atm
    vent: tuple[int, float] | None = None
    _iu: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        names = list(self.net.input_names)
        self._iu = np.array([names.index(f"spring{j}.d_a") for j in range(1, 5)]
                            + [names.index(f"lv{j}.theta") for j in range(1, 5)])
        self._n_in = len(names)
        self.theta_0 = np.asarray(self.theta_0, dtype=float)
        self._node_a = [self.net.node_index[f"spring{j}.a"] for j in range(1, 5)]
        self._node_b = [self.net.node_index[f"spring{j}.b"] for j in range(1, 5)]
        self._springs = [self.net.air_springs[f"spring{j}.a"] for j in range(1, 5)]
        vols = [v.name for v in self.net.volumes]
        self._vol_a = [vols.index(f"spring{j}.a") for j in range(1, 5)]
        self._kappa = [self.net.volumes[i].kappa for i in self._vol_a]
        self._vol_b = [vols.index(f"spring{j}.b") for j in range(1, 5)]
        links = [ln.name for ln in self.net.links]
        self._links = {name: i for i, name in enumerate(links)}
        self._dz_file = np.array([self._lv_dead_zone(j) for j in range(1, 5)])
        st = list(self.net.state_names)
        self._lv_pos = [st.index(f"lv{j}.m_pos") for j in range(1, 5)]
        self._lv_neg = [st.index(f"lv{j}.m_neg") for j in range(1, 5)]
        self._nv, self._nl = len(self.net.volumes), len(self.net.links)
        ti = int(self.net.arrays[5][self._links["lv1"], 5])
        self._theta_vent = float(self.net.arrays[7][ti, 0])  # first (most negative) table angle
        # flat arrays of the 4 springs for the compiled force kernel
        ns = max(len(sh.x) for sp in self._springs for sh in (sp.volume, sp.area))
        self._sp_i = np.zeros((4, 4), np.int64)
        self._sp_f = np.zeros((4, 5))
        self._sp_sh = np.zeros((4, 4, ns))  # volume x, y, area x, y
        for j, sp in enumerate(self._springs):
            self._sp_i[j] = (sp.volume.kind, len(sp.volume.values), sp.area.kind,
                             len(sp.area.values))
            self._sp_f[j] = (1.0 if sp.variable == "height" else -1.0, sp.x_0, sp.k_stop,
                             sp.c_comp, sp.c_ext)
            for r, a in enumerate((sp.volume.x, sp.volume.values, sp.area.x, sp.area.values)):
                self._sp_sh[j, r, :len(a)] = a
        self._sp_args = (self._sp_i, self._sp_f, np.ascontiguousarray(self._sp_sh[:, 0]),
                         np.ascontiguousarray(self._sp_sh[:, 1]),
                         np.ascontiguousarray(self._sp_sh[:, 2]),
                         np.ascontiguousarray(self._sp_sh[:, 3]),
                         np.array(self._kappa, dtype=float))
        self._node_a_arr = np.array(self._node_a, np.int64)
        self._nn = len(self.net.node_index)
        self._nvol = len(self.net.volumes)
        self._V_zero = np.zeros(4)
        vol_i, vol_f = self.net.arrays[0], self.net.arrays[1]
        self._V_res = np.array([vol_f[b, 0] if vol_i[b, 0] < 0 else 0.0 for b in self._vol_b])

    def _lv_dead_zone(self, j: int) -> float:
        link = next(ln for ln in self.net.links if ln.name == f"lv{j}")
        return float(link.params["theta_dz"])

    # -- vehicle -> air ------------------------------------------------------------------------
    def deflection_and_angle(self, q: np.ndarray, frames) -> tuple[np.ndarray, np.ndarray]:
        """d_A [m] (4) and theta_L = theta_geom + theta_0 [rad] (4) at state q in frames."""
        d_A, theta = self.model.spring_and_lever(q, frames)
        return d_A, theta + self.theta_0

    def inputs(self, q: np.ndarray, frames, t: float = 0.0) -> np.ndarray:
        """Network input vector at vehicle state q and time t [s] (dead-zone override and
        vent fault applied): :meth:`inputs_from` of :meth:`deflection_and_angle`, compiled."""
        u = np.empty(self._n_in)
        m = self.model
        vent_j = self.vent[0] - 1 if self.vent is not None and t >= self.vent[1] - 1e-12 else -1
        _inputs_kernel(np.asarray(q, dtype=float), frames.O, frames.A, m.arrays.body, m._sg,
                       m._lg, self._iu, self.theta_0, self._dz_file,
                       -1.0 if self.dead_zone is None else float(self.dead_zone), vent_j,
                       self._theta_vent, u)
        return u

    def inputs_from(self, d_A: np.ndarray, theta: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Network input vector from d_A [m] and theta_L [rad] (4 each) at time t [s]."""
        u = np.zeros(self._n_in)
        u[self._iu[:4]] = d_A
        if self.dead_zone is not None:
            a = np.abs(theta) + self._dz_file - self.dead_zone
            theta = np.sign(theta) * np.maximum(a, 0.0)
        u[self._iu[4:]] = theta
        if self.vent is not None and t >= self.vent[1] - 1e-12:
            u[self._iu[3 + self.vent[0]]] = self._theta_vent
        return u

    def d_A_of(self, u: np.ndarray) -> np.ndarray:
        return u[self._iu[:4]]

    # -- air -> vehicle ------------------------------------------------------------------------
    def spring_forces(self, y: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Air-spring forces F_AS [N] (4) at air state y, inputs u, and their closed-spring
        stiffness dF/dd_A [N/m] (4) at fixed air mass (polytropic, thesis eq. 12, with the
        stopper's slope beyond its clearance)."""
        # closed spring (thesis eq. 12, -dF/dh = dF/dd_A) plus the stopper's slope
        return self._fk(y, u, True)

    def _fk(self, y: np.ndarray, u: np.ndarray, stiff: bool, V_add: np.ndarray | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
        P, T = np.empty(self._nn), np.empty(self._nn)
        node_states(y[: self._nvol], u, self.net.arrays, P, T)
        F, k = np.empty(4), np.empty(4)
        _spring_forces_kernel(P, u[self._iu[:4]], self._node_a_arr, float(self.P_at),
                              *self._sp_args, stiff, F, k,
                              self._V_zero if V_add is None else V_add)
        return F, k

    def _forces(self, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self._fk(y, u, False)[0]

    def linearised_forces(self, y: np.ndarray, u_star: np.ndarray, equilibrated: bool = False
                          ) -> tuple[np.ndarray, np.ndarray]:
        """(F_AS, k_AS) for the vehicle residual, whose spring force is F_AS + k_AS d_A:
        the force linearised about the deflection d* of ``u_star``, with the closed-spring
        stiffness, or (``equilibrated``) with that of the spring and its reservoir together
        (the orifice has equalised their pressures)."""
        F, k = np.empty(4), np.empty(4)
        _linearised_kernel(np.asarray(y, dtype=float), np.asarray(u_star, dtype=float),
                           self.net.arrays, self._nn, self._iu, self._node_a_arr,
                           float(self.P_at), *self._sp_args,
                           self._V_res if equilibrated else self._V_zero, F, k)
        return F, k

    def initial_state(self, u0: np.ndarray, F_target: np.ndarray) -> np.ndarray:
        """Air state whose springs carry F_target [N] (4) at the deflections of u0, reservoirs
        at the spring pressure (no orifice flow), link accumulators zero."""
        d = self.d_A_of(u0)
        pressures = {}
        for j in range(4):
            sp = self._springs[j]
            F_at = sp.force(self.P_at, d[j], self.P_at)  # stopper part only
            P = self.P_at + (F_target[j] - F_at) / sp.area(d[j])
            pressures[f"spring{j + 1}.a"] = P
            pressures[f"spring{j + 1}.b"] = P
        return self.net.initial_state(pressures, u=u0)

    def mass_balance(self, y0: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Per spring j (4): [m_A + m_B change, LV net supply, DPV net inflow] [kg] from
        state y0 to y; the first equals the sum of the other two (mass conservation)."""
        nv, nl = self._nv, self._nl
        acc = (y[nv:nv + nl] - y0[nv:nv + nl]) - (y[nv + nl:] - y0[nv + nl:])  # net along +
        out = np.zeros((4, 3))
        for j in range(4):
            out[j, 0] = (y[self._vol_a[j]] + y[self._vol_b[j]]
                         - y0[self._vol_a[j]] - y0[self._vol_b[j]])
            pos, neg = y[self._lv_pos[j]] - y0[self._lv_pos[j]], y[self._lv_neg[j]] - y0[self._lv_neg[j]]
            out[j, 1] = pos - neg
        link_i = self.net.arrays[5]
        for k in (1, 2):
            li = self._links[f"dpv{k}"]
            a, b = int(link_i[li, 1]), int(link_i[li, 2])
            for j in range(4):
                if self._node_b[j] == a:
                    out[j, 2] -= acc[li]
                elif self._node_b[j] == b:
                    out[j, 2] += acc[li]
        return out

    def flow_change(self, y: np.ndarray, u_a: np.ndarray, u_b: np.ndarray) -> float:
        """Largest change of any link flow [kg/s] at air state y when the inputs go from u_a
        to u_b."""
        return float(_flow_change_kernel(np.asarray(y, dtype=float), self.net.inputs(u_a),
                                         self.net.inputs(u_b), self.net.arrays, self._nn))

    def mass_balance_rows(self, y0: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """:meth:`mass_balance` for every row of Y (n, n_y) at once: (n, 4, 3) [kg]."""
        Y = np.asarray(Y, dtype=float)
        nv, nl = self._nv, self._nl
        acc = (Y[:, nv:nv + nl] - y0[nv:nv + nl]) - (Y[:, nv + nl:] - y0[nv + nl:])
        out = np.zeros((Y.shape[0], 4, 3))
        for j in range(4):
            a, b = self._vol_a[j], self._vol_b[j]
            out[:, j, 0] = Y[:, a] + Y[:, b] - y0[a] - y0[b]
            out[:, j, 1] = ((Y[:, self._lv_pos[j]] - y0[self._lv_pos[j]])
                            - (Y[:, self._lv_neg[j]] - y0[self._lv_neg[j]]))
        link_i = self.net.arrays[5]
        for k in (1, 2):
            li = self._links[f"dpv{k}"]
            a, b = int(link_i[li, 1]), int(link_i[li, 2])
            for j in range(4):
                if self._node_b[j] == a:
                    out[:, j, 2] -= acc[:, li]
                elif self._node_b[j] == b:
                    out[:, j, 2] += acc[:, li]
        return out

    # -- results -------------------------------------------------------------------------------
    def channels_rows(self, Y: np.ndarray, U: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`channels` of all rows of air states Y (n, n_y) and inputs U (n, n_u) at once."""
        Y = np.ascontiguousarray(Y, dtype=float)
        U = np.ascontiguousarray(U, dtype=float)
        n = Y.shape[0]
        PP, QQ, FF = np.empty((n, self._nn)), np.empty((n, self._nl)), np.empty((n, 4))
        _air_rows_kernel(Y, U, self.net.arrays, self._iu[:4].copy(), self._node_a_arr,
                         float(self.P_at), *self._sp_args, PP, QQ, FF)
        out: dict[str, np.ndarray] = {}
        for j in range(4):
            n_ = j + 1
            out[f"spring{n_}.p_a"] = PP[:, self._node_a[j]].copy()
            out[f"spring{n_}.p_b"] = PP[:, self._node_b[j]].copy()
            out[f"spring{n_}.m_a"] = Y[:, self._vol_a[j]].copy()
            out[f"spring{n_}.m_b"] = Y[:, self._vol_b[j]].copy()
            out[f"spring{n_}.f"] = FF[:, j].copy()
            out[f"lv{n_}.mdot"] = QQ[:, self._links[f"lv{n_}"]].copy()
            out[f"orifice{n_}.mdot"] = QQ[:, self._links[f"orifice{n_}"]].copy()
            out[f"lv{n_}.m_supplied"] = Y[:, self._lv_pos[j]].copy()
            out[f"lv{n_}.m_exhausted"] = Y[:, self._lv_neg[j]].copy()
        for k in (1, 2):
            out[f"dpv{k}.mdot"] = QQ[:, self._links[f"dpv{k}"]].copy()
        return out

    def channels(self, y: np.ndarray, u: np.ndarray) -> dict[str, float]:
        """Air channels of the registry at air state y and inputs u."""
        P = self.net.node_pressures(y, u)
        _, q = self.net.rhs(y, u)
        F = self._forces(y, u)
        out: dict[str, float] = {}
        for j in range(4):
            n = j + 1
            out[f"spring{n}.p_a"] = float(P[self._node_a[j]])
            out[f"spring{n}.p_b"] = float(P[self._node_b[j]])
            out[f"spring{n}.m_a"] = float(y[self._vol_a[j]])
            out[f"spring{n}.m_b"] = float(y[self._vol_b[j]])
            out[f"spring{n}.f"] = float(F[j])
            out[f"lv{n}.mdot"] = float(q[self._links[f"lv{n}"]])
            out[f"orifice{n}.mdot"] = float(q[self._links[f"orifice{n}"]])
            out[f"lv{n}.m_supplied"] = float(y[self._lv_pos[j]])
            out[f"lv{n}.m_exhausted"] = float(y[self._lv_neg[j]])
        for k in (1, 2):
            out[f"dpv{k}.mdot"] = float(q[self._links[f"dpv{k}"]])
        return out
