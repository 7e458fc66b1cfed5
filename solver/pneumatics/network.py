"""Pneumatic network: volumes + boundary nodes + links, assembled from specs or a TOML file.

A network is built from data (:class:`VolumeSpec`, :class:`BoundarySpec`, :class:`LinkSpec`, or a
TOML file through :func:`load_network`): names are checked, parameters validated against
:data:`KIND_PARAMS` and everything indexed into the flat arrays that the compiled kernel in
:mod:`solver.pneumatics.network_kernel` reads (one RHS, fixed-step RK4 with step h_a; the state
vector and the array layout are described there). Inputs (spring variables d_A or h, LV lever
angles theta_L, valve spool positions, prescribed flows) are named;
:meth:`PneumaticNetwork.advance` takes their values at t_n and t_{n+1} and interpolates linearly
inside the macro step.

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
V        volume of a volume node (rigid, or a shape V(x))     m^3       paper eq. 5
P_0,T_0  reference state of the polytropic law (absolute)     Pa, K     paper eq. 5
kappa    polytropic index                                     -         paper eq. 5
R_gas    gas constant                                         J/(kg K)
q        link mass flow (sign: table above)                   kg/s      paper q_A, q_L, q_D
h_a      RK4 step of the air network                          s         paper Fig. 5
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
from .gas import density_from_pressure, ideal_gas_density
from .network_kernel import (
    COMPRESSOR,
    D0,
    DPV,
    ISO6358,
    LEVELLING_VALVE,
    MASS_SOURCE,
    NOZZLE,
    POWER_LAW,
    PROP_VALVE,
    _simulate,
    network_rhs,
    node_states,
    rk4_advance,
)
from .orifice import isentropic_nozzle_mass_flow, nozzle_constants
from .power_table import N_SERIES, ROW, power_table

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
NS = 64  # maximum points of a shape or table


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


def _power_tables(vol_i: np.ndarray, vol_f: np.ndarray, link_i: np.ndarray,
                  link_f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stacked tables of :func:`~solver.pneumatics.power_table.power_table`, one per distinct
    exponent: the polytropic indices of the volumes (table in ``vol_i[:, 3]``, -1: none) and
    1/k of the levelling valves' nozzle law (``link_i[:, 6]``)."""
    exps: list[float] = []
    tables = []

    def index(e: float) -> int:
        if e not in exps:
            tab = power_table(e)
            if tab is None:
                return -1
            exps.append(e)
            tables.append(tab)
        return exps.index(e)

    for i in range(vol_i.shape[0]):
        vol_i[i, 3] = index(float(vol_f[i, 3]))
    for l in range(link_i.shape[0]):
        if link_i[l, 0] == LEVELLING_VALVE:
            link_i[l, 6] = index(float(link_f[l, D0]))
    if not tables:
        return np.zeros((1, 1, ROW)), np.zeros((1, N_SERIES))
    return np.stack([t[0] for t in tables]), np.stack([t[1] for t in tables])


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
        vol_i = np.full((nv, 4), -1, np.int64)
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
                vol_i[i, :3] = (v.V.kind, self.input_index[v.input], n)
                sh_x[i, :n] = xs
                sh_y[i, :n] = ys
            else:
                vol_f[i, 0] = float(v.V)
        bnd_f = np.array([(b.P, b.T) for b in boundaries], float).reshape(nb, 2)
        link_i = np.full((nl, 7), -1, np.int64)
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
        pw_rows, pw_coef = _power_tables(vol_i, vol_f, link_i, link_f)
        self.arrays = (vol_i, vol_f, sh_x, sh_y, bnd_f, link_i, link_f, tab_x, tab_y, tab_n,
                       self.R_gas, pw_rows, pw_coef)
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
