"""Air spring filled from an air tank, with and without a compressor (thesis 3.5, 4.5).

The spring of Table 1 is held at h_0 (input ``h``) and connected to a rigid tank (polytropic,
kappa_tank) through an ISO 6358 restriction of conductance C (chosen, see
``pacini_tanks.toml``); optionally a compressor (mass flow table against tank pressure, off above
P_cut) feeds the tank from the atmosphere. The inflation delay is the time at which the spring
force (p_1 - p_atm) A_eff(h_0) reaches F_target (Table 4 / 5); the tank pressure at that time is
the "final tank pressure" (valve assumed to close when the force is reached; Fig. 59).

Symbols
-------
==========  ================================================  ==========  ================
symbol      meaning                                           unit        source
==========  ================================================  ==========  ================
P_tank      tank pressure (absolute, as printed)              Pa          Table 2
V_tank      tank volume                                       m^3         Table 2
C           tank-spring sonic conductance                     m^3/(s Pa)  chosen
F_target    required spring force                             N           section 3.5
t_d         inflation delay                                   s           Table 4, 5
==========  ================================================  ==========  ================
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from ..constants import T_ref
from ..datafile import Table
from ..errors import ParameterError
from .network import BoundarySpec, LinkSpec, NetworkResult, VolumeSpec, build_network, read_meta
from .quarter_car import PaciniSpring, parameter_file

__all__ = [
    "Compressor",
    "FillResult",
    "TankCase",
    "TankStudy",
    "calibrate_conductance",
    "fill_spring",
    "load_compressor",
    "load_tank_study",
]


@dataclass(frozen=True)
class TankCase:
    """One tank: thesis id, pressure ``P`` [Pa], volume ``V`` [m^3], thesis delay [s]."""

    id: int
    P: float
    V: float
    delay: float


@dataclass(frozen=True)
class TankStudy:
    """Table 2/4 tanks, Table 5 tanks, F_target [N], C [m^3/(s Pa)], kappa_tank [-]."""

    tanks: tuple[TankCase, ...]
    compressor_tanks: tuple[TankCase, ...]
    F_target: float
    C: float
    kappa_tank: float


@dataclass(frozen=True)
class Compressor:
    """Delivery table: tank pressure [Pa] -> mass flow [kg/s]; off above ``P_cut`` [Pa]."""

    pressure: tuple[float, ...]
    mdot: tuple[float, ...]
    P_cut: float


def _cases(top: Table, name: str) -> tuple[TankCase, ...]:
    out = []
    for t in top.tables(name, min_length=1):
        out.append(TankCase(t.integer("id", lo=1), t.number("P", lo=1e5, hi=5e6, unit="Pa"),
                            t.number("V", lo=0.0, lo_open=True, hi=1.0, unit="m^3"),
                            t.number("delay", lo=0.0, hi=100.0, unit="s")))
        t.finish()
    return tuple(out)


def load_tank_study(path: str | Path | None = None) -> TankStudy:
    """Load ``pacini_tanks.toml`` (or ``path``), strictly."""
    top = Table.from_file(path or parameter_file("pacini_tanks.toml"), ParameterError)
    read_meta(top)
    s = top.table("study")
    F = s.number("F_target", lo=0.0, lo_open=True, hi=1e6, unit="N")
    C = s.number("C", lo=0.0, lo_open=True, hi=1e-5, unit="m^3/(s Pa)")
    kappa = s.number("kappa_tank", lo=1.0, hi=1.4)
    s.finish()
    study = TankStudy(_cases(top, "tank"), _cases(top, "compressor_tank"), F, C, kappa)
    top.finish()
    return study


def load_compressor(path: str | Path | None = None) -> Compressor:
    """Load ``pacini_compressor.toml`` (or ``path``), strictly."""
    top = Table.from_file(path or parameter_file("pacini_compressor.toml"), ParameterError)
    read_meta(top)
    c = top.table("compressor")
    P_cut = c.number("P_cut", lo=1e5, hi=5e6, unit="Pa")
    p = c.numbers("pressure", min_length=2, lo=1e4, hi=5e6, unit="Pa")
    q = c.numbers("mdot", length=len(p), lo=0.0, hi=1.0, unit="kg/s")
    if np.any(np.diff(p) <= 0):
        raise c.fail("pressure", "must be strictly increasing")
    c.finish()
    top.finish()
    return Compressor(tuple(p), tuple(q), P_cut)


@dataclass
class FillResult:
    """A filling run: time ``t`` [s], spring force ``F`` [N], tank pressure ``P_tank`` [Pa],
    delay [s] (nan if not reached), tank pressure at the delay [Pa], the time [s] at which a
    compressor has refilled the tank to 99.5 % of its initial pressure after the valve closed
    (nan without compressor or if not reached), and the filling-phase network samples ``run``."""

    run: NetworkResult
    t: np.ndarray
    F: np.ndarray
    P_tank: np.ndarray
    delay: float
    P_tank_final: float
    refill_time: float = math.nan


def _tank_network(sp, P_tank, V_tank, C, kappa_tank, compressor, valve: bool):
    vols = [VolumeSpec("spring", sp.volume, sp.p_0, sp.T_env, sp.n, "h"),
            VolumeSpec("tank", V_tank, P_tank, sp.T_env, kappa_tank)]
    links = []
    if valve:
        links.append(LinkSpec("valve", "iso6358", ("tank", "spring"),
                              {"C": C, "b": sp.b, "beta_lam": sp.beta_lam, "rho_ref": sp.rho_atm,
                               "T_ref": sp.T_env}))
    bnds = []
    if compressor is not None:
        bnds.append(BoundarySpec("atm", sp.p_atm, T_ref))
        links.append(LinkSpec("compressor", "compressor", ("atm", "tank"),
                              {"P_cut": compressor.P_cut},
                              table=(compressor.pressure, compressor.mdot)))
    return build_network(vols, bnds, links, sp.R)


def fill_spring(
    sp: PaciniSpring, P_tank: float, V_tank: float, C: float, F_target: float, *,
    kappa_tank: float = 1.4, compressor: Compressor | None = None, t_end: float = 4.0,
    dt: float = 2e-3, h_a: float = 1e-3, close_at_target: bool = False, t_total: float = 10.0,
) -> FillResult:
    """Fill the spring held at h_0 from a tank at ``P_tank`` [Pa] of volume ``V_tank`` [m^3]
    through conductance ``C`` [m^3/(s Pa)] until ``t_end`` [s]; delay to ``F_target`` [N].

    With ``close_at_target`` the valve closes at the first sample past the delay and the run
    continues to ``t_total`` [s] with the tank alone (and its compressor: Fig. 60)."""
    net = _tank_network(sp, P_tank, V_tank, C, kappa_tank, compressor, True)
    t = np.arange(0.0, t_end + 0.5 * dt, dt)
    U = np.full((len(t), 1), sp.h_0)
    res = net.simulate(t, U, net.initial_state(u=[sp.h_0]), h_a)
    F = (res["spring.p"] - sp.p_atm) * sp.area(sp.h_0)
    P_t = res["tank.p"]
    i = int(np.argmax(F >= F_target))
    if F[i] < F_target or i == 0:
        return FillResult(res, t, F, P_t, math.nan, float(P_t[-1]))
    w = (F_target - F[i - 1]) / (F[i] - F[i - 1])
    delay = float(t[i - 1] + w * dt)
    P_final = float(P_t[i - 1] + w * (P_t[i] - P_t[i - 1]))
    if not close_at_target:
        return FillResult(res, t, F, P_t, delay, P_final)
    closed = _tank_network(sp, P_tank, V_tank, C, kappa_tank, compressor, False)
    t2 = np.arange(t[i], t_total + 0.5 * dt, dt)
    y2 = res.y[i, : len(closed.state_names)].copy()
    y2[2:] = 0.0
    r2 = closed.simulate(t2, np.full((len(t2), 1), sp.h_0), y2, h_a)
    tt = np.concatenate([t[: i + 1], t2[1:]])
    FF = np.concatenate([F[: i + 1], (r2["spring.p"][1:] - sp.p_atm) * sp.area(sp.h_0)])
    PP = np.concatenate([P_t[: i + 1], r2["tank.p"][1:]])
    refill = math.nan
    if compressor is not None:
        ok = np.nonzero(r2["tank.p"] >= 0.995 * P_tank)[0]
        if len(ok):
            refill = float(t2[ok[0]])
    return FillResult(res, tt, FF, PP, delay, P_final, refill)


def calibrate_conductance(sp: PaciniSpring, study: TankStudy, **kw) -> float:
    """C [m^3/(s Pa)] minimising sum log(delay/delay_thesis)^2 over the Table 4 tanks."""

    def cost(logC: float) -> float:
        err = 0.0
        for c in study.tanks:
            d = fill_spring(sp, c.P, c.V, 10.0**logC, study.F_target,
                            kappa_tank=study.kappa_tank, **kw).delay
            err += math.log(d / c.delay) ** 2 if math.isfinite(d) else 100.0
        return err

    res = minimize_scalar(cost, bounds=(-9.5, -8.5), method="bounded", options={"xatol": 1e-5})
    return float(10.0**res.x)
