"""Active quarter car (thesis section 3.6 / 4.6): PID on the spring mass flow, and PID on the
coil current of the proportional valve (eq. 50-54, Table 3), 50 mm road step, against the
passive response (Figs 62-63).

Symbols
-------
=========  ===================================================  ==========  ================
symbol     meaning                                              unit        source
=========  ===================================================  ==========  ================
step       road step (reached by a ramp of ``ramp`` s)          m           Fig. 62
C          spring-reservoir conductance                         m^3/(s Pa)  chosen
c_d        strut damper                                         N s/m       Fig. 64, chosen
P_supply   supply pressure of the active paths                  Pa          Table 2 tank 2
gains      PID gains on e = h_0 - h                             see pacini_valve.toml
=========  ===================================================  ==========  ================
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..datafile import Table
from ..errors import ParameterError
from .network import BoundarySpec, LinkSpec, read_meta
from .quarter_car import (
    PaciniSpring,
    QuarterCarResult,
    StepMetrics,
    parameter_file,
    quarter_car_response,
    spring_network,
    step_metrics,
)

__all__ = ["ActiveStudy", "ValveData", "active_step_responses", "load_valve"]


@dataclass(frozen=True)
class ValveData:
    """Thesis Table 3: k [-], C_f [-], k_s [N/m], c_s [kg/s], K_fc [N/A], n_h [-], p_w [m],
    R_h [m]."""

    k: float
    C_f: float
    k_s: float
    c_s: float
    K_fc: float
    n_h: float
    p_w: float
    R_h: float


@dataclass(frozen=True)
class ActiveStudy:
    """Settings of the active study (see pacini_valve.toml [active])."""

    step: float
    ramp: float
    C: float
    c_d: float
    P_supply: float
    flow_gains: tuple[float, float, float]
    flow_limit: float
    current_gains: tuple[float, float, float]
    current_limit: float


def load_valve(path: str | Path | None = None) -> tuple[ValveData, ActiveStudy]:
    """Load ``pacini_valve.toml`` (or ``path``), strictly."""
    top = Table.from_file(path or parameter_file("pacini_valve.toml"), ParameterError)
    read_meta(top)
    v = top.table("valve")
    pos = dict(lo=0.0, lo_open=True)
    valve = ValveData(
        v.number("k", lo=1.0, lo_open=True, hi=1.7), v.number("C_f", hi=1.0, **pos),
        v.number("k_s", hi=1e6, unit="N/m", **pos), v.number("c_s", hi=1e6, unit="kg/s", **pos),
        v.number("K_fc", hi=1e4, unit="N/A", **pos), v.number("n_h", lo=1.0, hi=20.0),
        v.number("p_w", lo=0.0, hi=0.1, unit="m"), v.number("R_h", hi=0.1, unit="m", **pos),
    )
    v.finish()
    a = top.table("active")
    study = ActiveStudy(
        a.number("step", hi=0.2, unit="m", **pos), a.number("ramp", hi=1.0, unit="s", **pos),
        a.number("C", lo=0.0, hi=1e-5, unit="m^3/(s Pa)"),
        a.number("c_d", lo=0.0, hi=1e6, unit="N s/m"),
        a.number("P_supply", lo=1e5, hi=5e6, unit="Pa"),
        tuple(a.numbers("flow_gains", length=3, lo=-1e6, hi=1e6)),
        a.number("flow_limit", hi=10.0, unit="kg/s", **pos),
        tuple(a.numbers("current_gains", length=3, lo=-1e6, hi=1e6)),
        a.number("current_limit", hi=10.0, unit="A", **pos),
    )
    a.finish()
    top.finish()
    return valve, study


def active_step_responses(
    sp: PaciniSpring, valve: ValveData, study: ActiveStudy, *, t_end: float = 4.0,
    dt_out: float = 2e-3, h_a: float = 1e-4,
) -> dict[str, tuple[QuarterCarResult, StepMetrics]]:
    """Passive, PID-on-flow and PID-on-valve-current responses to the road step, keyed
    ``"passive"``, ``"pid_flow"``, ``"pid_valve"``; ``t_end``, ``dt_out``, ``h_a`` [s]."""
    t = np.arange(0.0, t_end + 0.5 * dt_out, dt_out)
    x = study.step * np.minimum(t / study.ramp, 1.0)
    supply = BoundarySpec("supply", study.P_supply, sp.T_env)
    atm = BoundarySpec("atm", sp.p_atm, sp.T_env)
    out = {}
    net = spring_network(sp, study.C, p_0=sp.p_equilibrium())
    out["passive"] = quarter_car_response(sp, net, t, x, h_a=h_a, c_d=study.c_d)
    act = LinkSpec("actuator", "mass_source", ("supply", "spring"), {"gain": 1.0}, "q_cmd")
    net = spring_network(sp, study.C, actuator=act, boundaries=(supply,),
                         p_0=sp.p_equilibrium())
    out["pid_flow"] = quarter_car_response(
        sp, net, t, x, h_a=h_a, c_d=study.c_d, mode=1, gains=study.flow_gains,
        u_max=study.flow_limit)
    pv = LinkSpec("actuator", "proportional_valve", ("spring", "supply", "atm"),
                  {"C_f": valve.C_f, "R_h": valve.R_h, "p_w": valve.p_w, "n_h": valve.n_h,
                   "k": valve.k}, "x_s")
    net = spring_network(sp, study.C, actuator=pv, boundaries=(supply, atm),
                         p_0=sp.p_equilibrium())
    out["pid_valve"] = quarter_car_response(
        sp, net, t, x, h_a=h_a, c_d=study.c_d, mode=2, gains=study.current_gains,
        u_max=study.current_limit, valve=(valve.c_s, valve.k_s, valve.K_fc))
    return {k: (r, step_metrics(t, r.z, study.step)) for k, r in out.items()}
