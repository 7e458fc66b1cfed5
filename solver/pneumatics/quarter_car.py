"""Quarter car with air spring, ISO 6358 orifice and auxiliary reservoir (thesis section 2.5.1).

The spring and reservoir are a :class:`~solver.pneumatics.network.PneumaticNetwork` (volume
``spring`` driven by the input ``h`` = spring height, volume ``reservoir``, link ``valve``); the
sprung mass obeys thesis eq. 26, M z'' = F - M g with F = (p_1 - p_atm) A_eff(h) and
h = h_0 + z - x (eq. 48). The mass, the network and the optional controller states are advanced
together by one compiled fixed-step RK4. Active modes (thesis section 3.6): PID on the mass flow
into the spring (``mode=1``, link ``actuator`` of kind mass_source) or PID on the coil current of
the proportional valve (``mode=2``, link ``actuator`` of kind proportional_valve, first-order
spool eq. 51 with M_s = 0). The controlled error is e = h_0 - h [m] (level the spring); the
derivative term acts on -z' (the body velocity) so that a road step gives no derivative kick.

Symbols
-------
=======  ==================================================  ========  ==================
symbol   meaning                                             unit      source
=======  ==================================================  ========  ==================
z        sprung-mass displacement                            m         thesis eq. 26
x        road (wheel) displacement                           m         thesis eq. 48
h        spring height h_0 + z - x                           m         thesis eq. 48
M        sprung mass                                         kg        Table 1
g        gravitational acceleration                          m/s^2     Table 1
p_1      spring pressure (absolute)                          Pa        eq. 18
p_2      reservoir pressure (absolute)                       Pa        eq. 23
F        spring force (p_1 - p_atm) A_eff(h)                 N         eq. 6
C        sonic conductance of the valve                      m^3/(s Pa) eq. 24
n        polytropic index c_p/c_v                            -         Table 1
K_p..    PID gains on e (mode 1: kg/(s m) ..; mode 2: A/m ..)          thesis Fig. 36-37
c_d      viscous damper of the strut                         N s/m     thesis Fig. 64
i_c      coil current                                        A         eq. 51
x_s      spool position                                      m         eq. 51
=======  ==================================================  ========  ==================
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from ..datafile import Table
from ..errors import ParameterError
from .air_spring import AirSpring, Shape, closed_spring_stiffness, shape_value
from .linear_model import LinearSpring
from .network import (
    BoundarySpec,
    LinkSpec,
    PneumaticNetwork,
    VolumeSpec,
    build_network,
    network_rhs,
    parameter_file,
    read_meta,
)

__all__ = [
    "LoopResult",
    "PaciniSpring",
    "QuarterCarResult",
    "closed_stiffness",
    "StepMetrics",
    "load_pacini_spring",
    "quarter_car_response",
    "sinusoid_loop",
    "spring_network",
    "step_metrics",
    "step_response",
]


@dataclass(frozen=True)
class PaciniSpring:
    """Thesis Table 1 and eq. 55-58 (SI, absolute pressures; polynomials in h [m])."""

    h_0: float
    M: float
    V_10: float
    A_0: float
    V_2: float
    p_0: float
    p_atm: float
    T_env: float
    g: float
    R: float
    c_p: float
    c_v: float
    beta_lam: float
    b: float
    rho_atm: float
    volume_coefficients: tuple[float, ...]
    area_coefficients: tuple[float, ...]
    nu: float
    alpha: float
    step: float = 0.010
    step_conductances: tuple[float, ...] = (0.5e-9, 5e-9, 10e-9, 20e-9)
    variants: dict[str, tuple[float, ...]] = field(default_factory=dict, compare=False)
    source: str = field(default="", compare=False)

    @property
    def n(self) -> float:
        """Polytropic index c_p/c_v [-]."""
        return self.c_p / self.c_v

    @property
    def volume(self) -> Shape:
        """V_1(h) [m^3], eq. 55."""
        return Shape.polynomial(self.volume_coefficients)

    @property
    def area(self) -> Shape:
        """A_eff(h) [m^2], eq. 56."""
        return Shape.polynomial(self.area_coefficients)

    def p_equilibrium(self, area: Shape | None = None) -> float:
        """Spring pressure [Pa] absolute that carries M g at h_0 with A_eff(h_0) of eq. 56
        (2.6837 bar; Table 1 rounds it to 2.682 bar, which would leave 3 N unbalanced)."""
        return self.p_atm + self.M * self.g / (area or self.area)(self.h_0)

    def air_spring(self, area: Shape | None = None, volume: Shape | None = None) -> AirSpring:
        """The :class:`AirSpring` (variable = height) with optional other shapes."""
        return AirSpring(volume or self.volume, area or self.area, "height", self.h_0)

    def linear(self) -> LinearSpring:
        """Linear model constants with Table 1, eq. 57-58 and n = c_p/c_v."""
        return LinearSpring.from_data(
            self.n, self.p_0, self.p_atm, self.nu, self.alpha, self.A_0, self.V_10, self.V_2,
            self.R, self.T_env, self.M,
        )


def load_pacini_spring(path: str | Path | None = None) -> PaciniSpring:
    """Load the thesis spring (default: ``pacini_spring.toml``); strict keys and ranges."""
    path = path or parameter_file("pacini_spring.toml")
    top = Table.from_file(path, ParameterError)
    source = read_meta(top).get("source", "")
    t = top.table("spring")
    pos = dict(lo=0.0, lo_open=True)
    vals = dict(
        h_0=t.number("h_0", hi=1.0, unit="m", **pos), M=t.number("M", hi=1e5, unit="kg", **pos),
        V_10=t.number("V_10", hi=1.0, unit="m^3", **pos),
        A_0=t.number("A_0", hi=1.0, unit="m^2", **pos),
        V_2=t.number("V_2", lo=0.0, hi=10.0, unit="m^3"),
        p_0=t.number("p_0", lo=1e4, hi=5e6, unit="Pa"),
        p_atm=t.number("p_atm", lo=5e4, hi=1.2e5, unit="Pa"),
        T_env=t.number("T_env", lo=200.0, hi=400.0, unit="K"),
        g=t.number("g", lo=9.0, hi=10.5, unit="m/s^2"),
        R=t.number("R", lo=200.0, hi=400.0, unit="J/(kg K)"),
        c_p=t.number("c_p", hi=1e5, unit="J/(kg K)", **pos),
        c_v=t.number("c_v", hi=1e5, unit="J/(kg K)", **pos),
        beta_lam=t.number("beta_lam", lo=0.5, hi=1.0, hi_open=True),
        b=t.number("b", lo=0.0, hi=0.99), rho_atm=t.number("rho_atm", lo=0.5, hi=2.0),
        volume_coefficients=tuple(t.numbers("volume_coefficients", min_length=1, unit="m^3")),
        area_coefficients=tuple(t.numbers("area_coefficients", min_length=1, unit="m^2")),
        nu=t.number("nu", lo=-1.0, hi=1.0, unit="m^2"),
        alpha=t.number("alpha", lo=-10.0, hi=10.0, unit="m"),
    )
    t.finish()
    if not 1.0 <= vals["c_p"] / vals["c_v"] <= 1.4001:
        raise ParameterError(str(path), "spring.c_p", "c_p/c_v must lie in [1, 1.4]")
    if top.has("study"):
        s = top.table("study")
        vals["step"] = s.number("step", lo=0.0, hi=0.2, unit="m")
        vals["step_conductances"] = tuple(
            s.numbers("step_conductances", min_length=1, lo=0.0, hi=1e-6, unit="m^3/(s Pa)"))
        s.finish()
    if top.has("variants"):
        v = top.table("variants")
        vals["variants"] = {
            k: tuple(v.numbers(k, min_length=1, lo=-10.0, hi=10.0)) for k in sorted(v.data)
            if k.startswith(("volume_", "area_"))
        }
        v.finish()
    top.finish()
    return PaciniSpring(**vals, source=source)


def spring_network(
    sp: PaciniSpring,
    C: float | None,
    *,
    volume: Shape | None = None,
    reservoir: bool = True,
    kappa: float | None = None,
    power_law: tuple[float, float] | None = None,
    actuator: LinkSpec | None = None,
    boundaries: tuple[BoundarySpec, ...] = (),
    extra_volumes: tuple[VolumeSpec, ...] = (),
    p_0: float | None = None,
) -> PneumaticNetwork:
    """Network of the thesis spring: ``spring`` (input ``h``) + ``reservoir`` + ``valve``.

    Parameters
    ----------
    sp : PaciniSpring
        Data.
    C : float or None
        ISO 6358 sonic conductance of the valve [m^3/(s Pa)]; None or 0: closed valve.
    volume : Shape, optional
        Other V(h) [m^3] (parameter studies); the spring still starts at p_0 [Pa].
    reservoir : bool
        Include the auxiliary reservoir V_2.
    kappa : float, optional
        Polytropic index [-] (default c_p/c_v).
    power_law : (R, beta), optional
        Use a power-law orifice R [Pa^beta s/kg], beta [-] (paper eq. 7) instead of ISO 6358.
    actuator : LinkSpec, optional
        An extra link into ``spring`` (active modes).
    boundaries, extra_volumes : tuple
        Extra nodes the actuator needs.
    p_0 : float, optional
        Initial (reference) pressure of spring and reservoir [Pa] absolute (default Table 1).
    """
    kappa = sp.n if kappa is None else kappa
    p_0 = sp.p_0 if p_0 is None else p_0
    vols = [VolumeSpec("spring", volume or sp.volume, p_0, sp.T_env, kappa, "h")]
    links = []
    if reservoir:
        vols.append(VolumeSpec("reservoir", sp.V_2, p_0, sp.T_env, kappa))
        if power_law is not None:
            links.append(LinkSpec("valve", "power_law", ("spring", "reservoir"),
                                  {"R": power_law[0], "beta": power_law[1], "dP_lin": 1.0}))
        elif C:
            links.append(LinkSpec(
                "valve", "iso6358", ("spring", "reservoir"),
                {"C": C, "b": sp.b, "beta_lam": sp.beta_lam, "m_sub": 0.5, "rho_ref": sp.rho_atm,
                 "T_ref": sp.T_env},
            ))
    vols += list(extra_volumes)
    if actuator is not None:
        links.append(actuator)
    return build_network(vols, list(boundaries), links, sp.R)


# --------------------------------------------------------------------------------------------
# compiled quarter-car integrator
# --------------------------------------------------------------------------------------------
NX = 4  # mechanical/controller states before the network states: z, z', integral of e, x_s


@njit(cache=True)
def _road(t, tg, xg):
    n = tg.shape[0]
    if t <= tg[0]:
        return xg[0], 0.0
    if t >= tg[n - 1]:
        return xg[n - 1], 0.0
    i = np.searchsorted(tg, t) - 1
    if i < 0:
        i = 0
    s = (xg[i + 1] - xg[i]) / (tg[i + 1] - tg[i])
    return xg[i] + s * (t - tg[i]), s


@njit(cache=True)
def _qc_rhs(t, X, tg, xg, net, ak, axs, ays, an, prm, mode, dX, u, q, P, T):
    h0, M, g, p_atm, Kp, Ki, Kd, u_max, c_s, k_s, K_fc, c_d = prm[:12]
    x, xd = _road(t, tg, xg)
    z = X[0]
    zd = X[1]
    h = h0 + z - x
    e = -(z - x)
    ed = -zd  # derivative on the body velocity: no derivative kick from road steps
    u[0] = h
    ctrl = 0.0
    if mode > 0:
        ctrl = Kp * e + Ki * X[2] + Kd * ed
        ctrl = min(max(ctrl, -u_max), u_max)
        u[1] = ctrl if mode == 1 else X[3]
    network_rhs(X[NX:], u, net, dX[NX:], q, P, T)
    F = (P[0] - p_atm) * shape_value(ak, axs, ays, an, h)
    dX[0] = zd
    dX[1] = (F - c_d * (zd - xd)) / M - g
    dX[2] = e
    dX[3] = (K_fc * ctrl - 2.0 * k_s * X[3]) / c_s if mode == 2 else 0.0
    return F, ctrl


@njit(cache=True)
def _qc_run(X0, t_out, tg, xg, h_a, net, ak, axs, ays, an, prm, mode):
    n_t = t_out.shape[0]
    nX = X0.shape[0]
    nl = net[5].shape[0]
    nn = net[0].shape[0] + net[4].shape[0]
    nu = 2 if mode > 0 else 1
    u = np.zeros(nu)
    q = np.zeros(nl)
    P = np.zeros(nn)
    T = np.zeros(nn)
    Xs = np.empty((n_t, nX))
    out = np.empty((n_t, 5 + nl))  # h, F, p_spring, p_res, ctrl, q...
    k1 = np.empty(nX)
    k2 = np.empty(nX)
    k3 = np.empty(nX)
    k4 = np.empty(nX)
    Xt = np.empty(nX)
    X = X0.copy()
    for n in range(n_t):
        if n > 0:
            H = t_out[n] - t_out[n - 1]
            n_sub = max(1, int(math.ceil(H / h_a - 1e-9)))
            hh = H / n_sub
            for k in range(n_sub):
                t0 = t_out[n - 1] + k * hh
                _qc_rhs(t0, X, tg, xg, net, ak, axs, ays, an, prm, mode, k1, u, q, P, T)
                for i in range(nX):
                    Xt[i] = X[i] + 0.5 * hh * k1[i]
                _qc_rhs(t0 + 0.5 * hh, Xt, tg, xg, net, ak, axs, ays, an, prm, mode, k2, u, q,
                        P, T)
                for i in range(nX):
                    Xt[i] = X[i] + 0.5 * hh * k2[i]
                _qc_rhs(t0 + 0.5 * hh, Xt, tg, xg, net, ak, axs, ays, an, prm, mode, k3, u, q,
                        P, T)
                for i in range(nX):
                    Xt[i] = X[i] + hh * k3[i]
                _qc_rhs(t0 + hh, Xt, tg, xg, net, ak, axs, ays, an, prm, mode, k4, u, q, P, T)
                for i in range(nX):
                    X[i] += hh / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        F, ctrl = _qc_rhs(t_out[n], X, tg, xg, net, ak, axs, ays, an, prm, mode, k1, u, q, P, T)
        Xs[n] = X
        out[n, 0] = u[0]
        out[n, 1] = F
        out[n, 2] = P[0]
        out[n, 3] = P[1] if nn > 1 else P[0]
        out[n, 4] = ctrl
        for l in range(nl):
            out[n, 5 + l] = q[l]
    return Xs, out


@dataclass
class QuarterCarResult:
    """Samples of a quarter-car run: ``t`` [s], road ``x`` [m], body ``z`` [m], spring height
    ``h`` [m], force ``F`` [N], pressures ``p_1``, ``p_2`` [Pa] absolute, controller output
    ``ctrl`` (mode 1: kg/s, mode 2: A), link flows ``q`` (n_t, n_l) [kg/s], states ``X``."""

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    h: np.ndarray
    F: np.ndarray
    p_1: np.ndarray
    p_2: np.ndarray
    ctrl: np.ndarray
    q: np.ndarray
    X: np.ndarray
    network: PneumaticNetwork


def quarter_car_response(
    sp: PaciniSpring,
    net: PneumaticNetwork,
    t: np.ndarray,
    x: np.ndarray,
    *,
    h_a: float = 1e-4,
    area: Shape | None = None,
    mode: int = 0,
    gains: tuple[float, float, float] = (0.0, 0.0, 0.0),
    u_max: float = 1.0,
    valve: tuple[float, float, float] = (7.5, 80.0, 2.78),
    c_d: float = 0.0,
) -> QuarterCarResult:
    """Quarter-car response to the road history ``x`` [m] given at times ``t`` [s] (linear in
    between), from rest at h_0 with the network at its reference state.

    Parameters
    ----------
    sp : PaciniSpring
        Data (M, g, p_atm, h_0).
    net : PneumaticNetwork
        From :func:`spring_network`; volume 0 must be the spring (input ``h``), volume 1 the
        reservoir if present, and for ``mode > 0`` the second input drives the actuator.
    t, x : ndarray
        Output times [s] and road displacement [m] at them.
    h_a : float
        RK4 step [s].
    area : Shape, optional
        Other A_eff(h) [m^2].
    mode : int
        0 passive, 1 PID on the mass flow [kg/s], 2 PID on the valve current [A].
    gains : (K_p, K_i, K_d)
        PID gains on e = h_0 - h [m] (mode 1: [kg/(s m)], [kg/(s^2 m)], [kg/m]; mode 2: [A/m],
        [A/(m s)], [A s/m]).
    u_max : float
        Controller output limit (mode 1 [kg/s], mode 2 [A]).
    valve : (c_s, k_s, K_fc)
        Spool friction [kg/s], spring constant [N/m], coil coefficient [N/A] (mode 2).
    c_d : float
        Viscous damper in parallel with the spring (the strut of thesis Fig. 64) [N s/m].
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    a = area or sp.area
    axs, ays, an = a.arrays()
    u0 = np.zeros(len(net.input_names))
    u0[0] = sp.h_0
    y0 = net.initial_state(u=u0)
    X0 = np.concatenate([np.zeros(NX), y0])
    prm = np.array([sp.h_0, sp.M, sp.g, sp.p_atm, *gains, u_max, *valve, c_d], float)
    Xs, out = _qc_run(X0, t, t, x, float(h_a), net.arrays, a.kind, axs, ays, an, prm, int(mode))
    return QuarterCarResult(t, x, Xs[:, 0], out[:, 0], out[:, 1], out[:, 2], out[:, 3],
                            out[:, 4], out[:, 5:], Xs, net)


@dataclass(frozen=True)
class StepMetrics:
    """Peak [m], overshoot (fraction of the step) [-] and 2 % settling time [s]."""

    peak_m: float
    overshoot: float
    settling_2pct_s: float


def step_metrics(t: np.ndarray, z: np.ndarray, step: float) -> StepMetrics:
    """Metrics of a step response ``z`` [m] at ``t`` [s] to a step of ``step`` [m]: the band is
    +-2 % of the step around the step value; settling = last time outside it (nan if the run
    ends outside)."""
    peak = float(np.max(z)) if step > 0 else float(np.min(z))
    outside = np.nonzero(np.abs(z - step) > 0.02 * abs(step))[0]
    if len(outside) == 0:
        ts = 0.0
    elif outside[-1] == len(z) - 1:
        ts = math.nan
    else:
        ts = float(t[outside[-1] + 1])
    return StepMetrics(peak, (peak - step) / step, ts)


def step_response(
    sp: PaciniSpring, C: float | None, *, step: float | None = None, t_end: float = 4.0,
    h_a: float = 1e-4, dt_out: float = 2e-3,
) -> tuple[QuarterCarResult, StepMetrics]:
    """Nonlinear response to a road step ``step`` [m] at t = 0 (thesis Figs 38-39) with ISO
    6358 conductance ``C`` [m^3/(s Pa)] (None: closed valve), run to ``t_end`` [s], from static
    equilibrium at h_0 (:meth:`PaciniSpring.p_equilibrium`)."""
    step = sp.step if step is None else step
    t = np.arange(0.0, t_end + 0.5 * dt_out, dt_out)
    x = np.full_like(t, step)
    net = spring_network(sp, C, p_0=sp.p_equilibrium())
    res = quarter_car_response(sp, net, t, x, h_a=h_a)
    return res, step_metrics(t, res.z, step)




@dataclass
class LoopResult:
    """One cycle of a prescribed sinusoidal height (sprung mass fixed): ``h`` [m], spring
    pressure ``p`` [Pa] absolute, force ``F`` [N], closed-spring stiffness ``K`` [N/m] (eq. 12)
    at the current state, and the loop energy ``E`` = closed integral of F dh [J] (dissipated
    per cycle; 0 for a reversible spring)."""

    t: np.ndarray
    h: np.ndarray
    p: np.ndarray
    F: np.ndarray
    K: np.ndarray
    E: float


def sinusoid_loop(
    sp: PaciniSpring, C: float | None, *, amplitude: float = 0.05, f: float = 1.0,
    cycles: int = 2, n_per_cycle: int = 400, h_a: float = 1e-4,
    volume: Shape | None = None, area: Shape | None = None,
) -> LoopResult:
    """Height h = h_0 + ``amplitude`` sin(2 pi ``f`` t) [m, Hz] with the sprung mass fixed
    (thesis 4.2, Figs 44-46 and 54-56); ``C`` [m^3/(s Pa)] (None: closed valve). Returns the
    last of ``cycles`` cycles."""
    net = spring_network(sp, C, volume=volume)
    T = cycles / f
    t = np.linspace(0.0, T, cycles * n_per_cycle + 1)
    h = sp.h_0 + amplitude * np.sin(2 * np.pi * f * t)
    res = net.simulate(t, h[:, None], net.initial_state(u=[sp.h_0]), h_a)
    a = area or sp.area
    v = volume or sp.volume
    p = res["spring.p"]
    F = (p - sp.p_atm) * np.array([a(x) for x in h])
    K = np.array([closed_spring_stiffness(pi, sp.p_atm, v(x), v.slope(x), a(x), a.slope(x),
                                          sp.n) for pi, x in zip(p, h, strict=True)])
    sel = slice((cycles - 1) * n_per_cycle, None)
    hs, Fs = h[sel], F[sel]
    E = float(-np.sum(0.5 * (Fs[1:] + Fs[:-1]) * np.diff(hs)))
    return LoopResult(t[sel], hs, p[sel], Fs, K[sel], E)


def closed_stiffness(sp: PaciniSpring, p: float, h: float, area: Shape | None = None,
                     volume: Shape | None = None) -> float:
    """Closed-spring stiffness -dF/dh [N/m] at pressure ``p`` [Pa] and height ``h`` [m]
    (thesis eq. 12)."""
    a = area or sp.area
    v = volume or sp.volume
    return float(closed_spring_stiffness(p, sp.p_atm, v(h), v.slope(h), a(h), a.slope(h), sp.n))
