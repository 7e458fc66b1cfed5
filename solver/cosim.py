"""Co-simulation of the quasi-static vehicle and the air suspension (paper Fig. 5; docs/model.md).

For the macro step t_n -> t_{n+1} = t_n + h_v:

1. extrapolate q* at t_{n+1} linearly from the last two vehicle solutions (the controlled
   exchange: quadratically through the last three, :func:`solver.exchange.extrapolate_q`);
2. integrate the air network by RK4 with step <= h_a from t_n to t_{n+1}, its inputs (spring
   deflections d_A and LV lever angles theta_L) linear between their values at q_n and q*;
3. solve the vehicle equations at t_{n+1} by Newton-Raphson with the air-spring forces of the
   air state p* at t_{n+1}, linearised about the deflections of q*.

h_v is variable. The zone step is ``h_v_max`` while every body runs on a constant-curvature
element (tangent or circular curve) away from its ends, ``h_v_transition`` when any body is on
a transition or within one long step of an element boundary. The step control
(``solver.step_tol``, :func:`solver.exchange.step_control`) takes the zone step / 2^level: a
step whose estimated local error of a wheelset's lateral displacement
(:func:`solver.exchange.lateral_error`) exceeds the tolerance is taken again at half the size,
and the size doubles back where the error allows. Where the wheelsets re-centre at the ends of
curves they swing across the profiles' arc joins within a few metres, faster than the zone
step resolves. A step whose Newton solve (modified Newton, reused Jacobian) fails is taken as
two halves, down to ``h_v_min``, and only a step its halves cannot take is tried with the full
Newton (Levenberg-Marquardt fallback; with the paper's rates the full Newton comes first, then
the halves). The air always integrates the same physical time whatever h_v. Rig scenarios
(no travel) are :mod:`solver.rig_cosim`.

With ``solver.exchange = "controlled"`` (default) step 3 is followed by a check of the coupling
defect (:func:`coupling_defect`); above ``solver.exchange_tol`` steps 2-3 are redone with the
inputs of the solved q (Aitken-relaxed), see :func:`exchange_step`; on tracks the first
solve of step 3 stops at :data:`~solver.exchange.FIRST_LOOSE` times the Newton tolerances and
is finished to the full ones where no redo follows (BDF2 or backward rates).

Vehicle rates follow q_dot = (1 + alpha)(q - q_n)/h_v - alpha q_dot_n
(:func:`solver.exchange.rate_weight`). The default ``solver.rates = "bdf2"`` takes alpha =
omega/(1 + omega), omega = h_v/h_prev, with q_dot_n the slope of the step before: the
variable-step BDF2 formula, second order and L-stable (backward differences on a first step
and where a step grows more than twice). ``"backward"`` (alpha = 0) is first order and damps
the wheelsets' kinematic swing after a curve by ~30 % per 0.1 s step at 15 m/s; alpha = 1
(``"paper"``) is the paper's eq. (12), which rings undamped on the stiff creep-damped modes
(see solver.vehicle.steady.march_route).

Symbols
-------
=========  ==============================================================  =====
symbol     meaning                                                         unit
=========  ==============================================================  =====
h_v        vehicle (macro) step                                            s
h_a        air (RK4) step                                                  s
q, q*      vehicle unknowns (35), extrapolated unknowns                    m, rad
p, p*      air state (masses and link accumulators)                        kg
s_c        carbody arc position                                            m
=========  ==============================================================  =====
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from .coupling import AirVehicleCoupling
from .errors import ConvergenceError, RailvizError
from .exchange import (
    FALLBACK,
    FIRST_LOOSE,
    REDO_MAX,
    CompiledMarch,
    compiled_exchange,
    exchange_work,
    extrapolate_q,
    judge_step,
    level_step,
    rate_weight,
)
from .limits import locate_stop
from .pneumatics.network import load_network
from .pneumatics.network_stiff import ATOL, stiff_advance, stiff_work
from .scenario import Scenario
from .solution import Solution
from .track import Track
from .vehicle import QuasiStaticModel, QuasiStaticStepper, steady_curving
from .vehicle.frames import BodyFrames, track_frames
from .vehicle.modified_newton import newton_work
from .vehicle.quasistatic import D_NP, DW, NDIAG, NQ
from .vehicle.steady import _CREEP_IDS, _FD_STEP, _MAX_STEP, _TOL_X, channels_from_arrays

_PARAMS = Path(__file__).with_name("parameter_sets")
BODIES = ("carbody", "bogie1", "bogie2", "wheelset1", "wheelset2", "wheelset3", "wheelset4")
BLOCK = 50  # steps per progress/streaming block


def air_network_file(vehicle: str) -> Path:
    """The air-suspension network file of a vehicle parameter set (``<name>_air.toml``)."""
    p = Path(vehicle)
    if p.suffix == ".toml":
        cand = p.with_name(p.stem + "_air.toml")
    else:
        cand = _PARAMS / f"{vehicle}_air.toml"
    if not cand.is_file():
        raise RailvizError(f"vehicle {vehicle!r}: no air suspension file {cand.name} beside its "
                           "parameter set (needed for the co-simulation)")
    return cand


def air_network(vehicle: str, kappa: float | None = None, lv_flow_scale: float = 1.0):
    """The vehicle's air network; ``kappa`` [-] overrides the polytropic index of every volume,
    ``lv_flow_scale`` [-] multiplies every levelling-valve flow table (0: valves closed)."""
    path = air_network_file(vehicle)
    if kappa is None and lv_flow_scale == 1.0:
        return load_network(path)
    import tempfile

    from .datafile import read_toml
    from .scenario import dumps_toml

    data = read_toml(path)
    if kappa is not None:
        data.setdefault("gas", {})["kappa"] = float(kappa)
        for v in data.get("volume", []):
            v.pop("kappa", None)
    for ln in data.get("link", []):
        if ln.get("kind") == "levelling_valve":
            ln["mdot"] = [float(lv_flow_scale) * float(x) for x in ln["mdot"]]
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td) / path.name
        tmp.write_text(dumps_toml(data), encoding="utf-8")
        return load_network(tmp)


def _pose_channels(Rg: np.ndarray, Ab: np.ndarray) -> dict[str, np.ndarray]:
    """Pose channels from CoG positions (n, 7, 3) [m] and rotation matrices (n, 7, 3, 3)."""
    n = Rg.shape[0]
    # Ab are products of exact rotations (orthonormal to rounding, det 1): scipy's
    # orthogonalisation of arbitrary input is skipped (a 16th of the time, the same quaternions)
    quat = Rotation.from_matrix(Ab.reshape(-1, 3, 3), assume_valid=True).as_quat().reshape(
        n, 7, 4)  # xyzw
    out: dict[str, np.ndarray] = {}
    for k, b in enumerate(BODIES):
        for a, axis in enumerate("xyz"):
            out[f"{b}.pos_{axis}"] = Rg[:, k, a].copy()
        out[f"{b}.quat_w"] = quat[:, k, 3].copy()
        for a, axis in enumerate("xyz"):
            out[f"{b}.quat_{axis}"] = quat[:, k, a].copy()
    return out


def _geometry(model: QuasiStaticModel) -> dict[str, float]:
    x = model.arrays.x_off
    p = model.params
    g = {f"axle{i}_x": float(x[2 + i]) for i in range(1, 5)}
    g.update({"carbody_length": float(2 * abs(x[1]) + 6.2), "carbody_width": 2.9,
              "carbody_height": 2.4, "bogie_length": float(2 * abs(x[3] - x[1]) + 0.8),
              "bogie_width": 2.1, "bogie_height": 0.35, "wheelset_length": float(2 * p.r0),
              "wheelset_width": float(p.G_c + 0.15), "wheelset_height": float(2 * p.r0)})
    return g


class _Rows:
    """Raw per-step records in preallocated arrays (capacity doubles when full): scalars t,
    s_c, V, kappa, phi_t; q, diag, d_A, theta, air state y, inputs u, poses Rg, Ab."""

    def __init__(self, n_y: int, n_u: int, capacity: int = 1024) -> None:
        self.n = 0
        self.shapes = {"sc": (5,), "q": (NQ,), "diag": (NDIAG,), "d_A": (4,), "theta": (4,),
                       "y": (n_y,), "u": (n_u,), "Rg": (7, 3), "Ab": (7, 3, 3)}
        self.a = {k: np.empty((capacity,) + sh) for k, sh in self.shapes.items()}

    def __len__(self) -> int:
        return self.n

    def reserve(self, k: int) -> None:
        """Room for k more rows (capacity doubles until it fits)."""
        while self.n + k > self.a["q"].shape[0]:
            for key, v in self.a.items():
                grown = np.empty((2 * v.shape[0],) + v.shape[1:])
                grown[: self.n] = v[: self.n]
                self.a[key] = grown

    def append(self, **rows: Any) -> None:
        self.reserve(1)
        for k, v in rows.items():
            self.a[k][self.n] = v
        self.n += 1

    def get(self, key: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        stop = self.n if stop is None else min(stop, self.n)
        return self.a[key][start:stop]


class _Run:
    """State of one co-simulation run (shared by the track and rig drivers)."""

    def __init__(self, sc: Scenario, progress, cancel) -> None:
        s = sc.solver
        self.sc = sc
        self.progress = progress
        self.cancel = cancel
        rig = sc.is_rig
        self.model = QuasiStaticModel(sc.vehicle, mu=1e-9 if rig else s.mu, creep_law=s.creep_law)
        net = air_network(sc.vehicle, sc.kappa, sc.lv_flow_scale)
        self.cp = AirVehicleCoupling(self.model, net, np.array(sc.lv_offset), sc.lv_dead_zone,
                                     vent=sc.vent)
        self.alpha = 1.0 if s.rates == "paper" else 0.0
        self.bdf2 = s.rates == "bdf2"  # rates of each step: solver.exchange.rate_weight
        dz = sc.lv_dead_zone if sc.lv_dead_zone is not None else float(np.min(self.cp._dz_file))
        if np.any(np.abs(self.cp.theta_0) >= dz):
            raise RailvizError(
                f"{sc.source}: lv.offset_deg: {[round(math.degrees(x), 4) for x in sc.lv_offset]} "
                f"lies outside the dead zone (allowed: |x| < {math.degrees(dz):g} deg; the initial "
                "offset of a levelling valve sits inside its dead zone, see docs/model.md)")
        self.buf = _Rows(len(self.cp.net.state_names), self.cp._n_in)
        self.sent = 0
        self.t0 = time.perf_counter()
        self.steps = self.newton_its = self.halvings = self.redos = 0
        self.jacobians = 0  # vehicle Jacobians evaluated (finite differences)
        self.level = 0  # the step control's halvings of the zone step (exchange.step_control)
        self.rejections = 0  # steps the step control took again at half size
        self.max_defect = 0.0  # largest coupling defect left in an accepted step [kg/s]
        self.h_air = 0.0  # last step of the adaptive air integrator [s] (0: its first-step rule)
        # constant arguments of the compiled exchange (solver.exchange.exchange_kernel)
        m, a, cp = self.model, self.model.arrays, self.cp
        self.vehicle_args = (a.body, a.el_i, a.el_f, a.arb, m.ctab, m.params.r0,
                             _CREEP_IDS[m.creep_law], m.mu, m.G, _FD_STEP)
        self.newton_args = (_TOL_X * 10.0, _MAX_STEP)
        controlled = s.exchange == "controlled"
        # the stiffness the exchange linearises with: spring and reservoir, or closed spring
        self.air_args = (cp.net.arrays, cp._nn, cp._iu, cp._node_a_arr, float(cp.P_at),
                         *cp._sp_args, cp._V_res if controlled else cp._V_zero)
        self.air_method_args = (s.air_method == "rodas3", s.air_rtol, ATOL)
        self.input_args = (m._sg, m._lg, cp.theta_0, cp._dz_file,
                           -1.0 if cp.dead_zone is None else float(cp.dead_zone))
        #: vented LV (0..3, -1: none) and the time it opens [s]
        self.vent_args = (cp.vent[0] - 1, float(cp.vent[1])) if cp.vent is not None else (-1, 0.0)
        self.exchange_args = (controlled, s.coupling_iterations, s.exchange_tol, REDO_MAX)
        self._kernel_work: tuple | None = None

    def kernel_work(self, n_y: int, n_u: int) -> tuple:
        """Work arrays of the compiled exchange (the vehicle Newton's, the adaptive air
        integrator's and the exchange's own), allocated at the first call of the run: they
        carry nothing from one call to the next."""
        if self._kernel_work is None:
            net = self.cp.net.arrays
            self._kernel_work = (newton_work(self.model.arrays.el_i.shape[0]),
                                 stiff_work(n_y, n_u, net),
                                 *exchange_work(n_y, n_u, self.cp._nn, net))
        return self._kernel_work

    def air(self, y: np.ndarray, t: float, t_n: float, u: np.ndarray, u_n: np.ndarray,
            h0: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Air state and link flows at t_n [s] from y at t, inputs linear from u to u_n: RK4 at
        step <= h_a, or (``solver.air_method = "rodas3"``) the adaptive Rosenbrock integrator
        started with step h0 [s]; also returns the integrator's last step [s]."""
        st, net = self.sc.solver, self.cp.net
        if st.air_method == "rk4":
            y_n, q = net.advance(y, t, t_n, u, u_n, st.h_a)
            return y_n, q, 0.0
        y_n, q, _, h_last = stiff_advance(np.asarray(y, dtype=float), float(t_n - t),
                                          net.inputs(u), net.inputs(u_n), net.arrays,
                                          st.air_rtol, ATOL, h0)
        return y_n, q, float(h_last)

    def record(self, t: float, s_c: float, q: np.ndarray, diag: np.ndarray, fr: BodyFrames,
               y: np.ndarray, u: np.ndarray) -> None:
        """Keep the raw state of one vehicle step (channels are built in blocks)."""
        d_A, theta = self.cp.deflection_and_angle(q, fr)
        Rg, Ab = self.model.poses(q, fr)
        self.buf.append(sc=(t, s_c, fr.V, fr.kappa[0], fr.phi_t[0]), q=q, diag=diag, d_A=d_A,
                        theta=theta, y=y, u=u, Rg=Rg, Ab=Ab)

    def channels(self, start: int = 0, stop: int | None = None) -> dict[str, np.ndarray]:
        """Registry channels of the recorded steps [start:stop]."""
        b = self.buf
        if len(b.get("q", start, stop)) == 0:
            return {}
        t, s_c, V, kap, phi = (b.get("sc", start, stop)[:, i].copy() for i in range(5))
        Q, D = b.get("q", start, stop), b.get("diag", start, stop)
        d_A, theta = b.get("d_A", start, stop), b.get("theta", start, stop)
        out: dict[str, np.ndarray] = {"t": t, "s": s_c, "v": V, "track.kappa": kap}
        out.update(channels_from_arrays(Q, D))
        G_c = self.model.params.G_c
        out["track.cant"] = G_c * np.sin(phi)
        for j in range(4):
            out[f"spring{j + 1}.d_a"] = d_A[:, j].copy()
            out[f"lv{j + 1}.theta"] = theta[:, j].copy()
        out.update(self.cp.channels_rows(b.get("y", start, stop), b.get("u", start, stop)))
        out.update(_pose_channels(b.get("Rg", start, stop), b.get("Ab", start, stop)))
        for i in range(4):
            for sd, lab in ((0, "l"), (1, "r")):
                out[f"wheel{i + 1}{lab}.patches"] = D[:, DW * (2 * i + sd) + D_NP].copy()
            ql, qr = out[f"wheel{i + 1}l.q"], out[f"wheel{i + 1}r.q"]
            out[f"axle{i + 1}.dq"] = (ql - qr) / (ql + qr)
        if self.sc.is_rig:
            out["rig.bogie_yaw"] = np.asarray(self.sc.rig.bogie_yaw(t), dtype=float)
            out["rig.lateral_force"] = np.asarray(self.sc.rig.lateral_force(t), dtype=float)
        return out

    def flush(self, fraction: float, track: Track | None) -> None:
        if self.progress is None:
            return
        block = None
        if len(self.buf) > self.sent:
            block = Solution(self.channels(self.sent), {}, track, _geometry(self.model))
            self.sent = len(self.buf)
        self.progress(fraction, block)

    def cancelled(self) -> bool:
        return self.cancel is not None and self.cancel.is_set()

    def solution(self, track: Track | None, status: str) -> Solution:
        meta = {"status": status, "steps": self.steps, "newton_iterations": self.newton_its,
                "jacobians": self.jacobians,
                "halvings": self.halvings, "step_rejections": self.rejections,
                "solve_time_s": time.perf_counter() - self.t0,
                "vehicle": self.sc.vehicle, "scenario": self.sc.name,
                "h_a": self.sc.solver.h_a, "h_v_max": self.sc.solver.h_v_max,
                "exchange": self.sc.solver.exchange, "exchange_redos": self.redos,
                "max_coupling_defect_kg_s": self.max_defect, "rates": self.sc.solver.rates,
                "air_method": self.sc.solver.air_method}
        if self.buf:
            Y = self.buf.get("y")
            bal = self.cp.mass_balance_rows(Y[0], Y)
            err = np.abs(bal[:, :, 0] - bal[:, :, 1] - bal[:, :, 2])
            m0 = Y[:, self.cp._vol_a] + Y[:, self.cp._vol_b]
            meta["air_mass_balance_rel"] = float(np.max(err / m0))
        if not self.sc.is_rig:  # the rig runs without creep forces
            from .vehicle.steady import nadal_limit

            meta["mu"] = self.sc.solver.mu
            meta["nadal_limit"] = float(nadal_limit(self.model.gamma_flange, self.sc.solver.mu))
        return Solution(self.channels(), meta, track, _geometry(self.model))


# -- exchange ---------------------------------------------------------------------------------


def coupling_defect(cp: AirVehicleCoupling, y: np.ndarray, u_star: np.ndarray,
                    u_new: np.ndarray) -> float:
    """Coupling defect [kg/s] of a macro step: the largest change of any link flow (orifice,
    LV, DPV) at the air state y of the step end when its inputs go from those of q* (u_star)
    to those of the solved q (u_new)."""
    return cp.flow_change(y, u_star, u_new)


def exchange_step(run: _Run, y: np.ndarray, t: float, t_n: float, u: np.ndarray,
                  u_star: np.ndarray, solve, inputs, closed: bool = False, quick: bool = False,
                  loose: bool = False) -> tuple[np.ndarray, Any, np.ndarray, np.ndarray]:
    """Air and vehicle over one macro step t -> t_n [s].

    The air is integrated with inputs linear from ``u`` to ``u_star`` (the inputs of q*), then
    ``solve(F_AS, k_AS) -> (q, extra)`` solves the vehicle and ``inputs(q)`` gives the inputs of
    the solved state. The air is integrated again with the solved inputs (and the vehicle
    re-solved) ``coupling_iterations`` times, and, with the controlled exchange, as long as the
    coupling defect (:func:`coupling_defect`) exceeds ``exchange_tol``, up to ``REDO_MAX``
    times. The controlled exchange linearises the spring forces with the stiffness of spring
    and reservoir together (their orifice equalises the pressures within milliseconds, a small
    part of a step), so the vehicle solve already sees most of the air's response to its
    deflection and one redo usually settles a step; the explicit exchange (and ``closed``, or
    a controlled step whose solve fails with the joint stiffness) keeps the paper's
    closed-spring stiffness. ``quick``: no closed-spring retry (the compiled exchange's
    attempt). ``loose`` (the caller's redos start from the last iterate: BDF2 or backward
    rates): ``solve`` takes a third argument, a factor on its Newton tolerances, and the first
    solve of a controlled step (no forced coupling iterations) is made to
    :data:`~solver.exchange.FIRST_LOOSE` times them: it only decides whether the air is
    redone, and where it is not, it is finished to the full tolerances and the defect judged
    again, so every step ends on a full-tolerance solve. Returns (q, extra, y at t_n, inputs
    of q)."""
    controlled = run.sc.solver.exchange == "controlled"
    if quick:
        return _exchange(run, y, t, t_n, u, u_star, solve, inputs, closed or not controlled,
                         loose)
    if controlled and not closed:
        try:
            return _exchange(run, y, t, t_n, u, u_star, solve, inputs, False, loose)
        except ConvergenceError:  # near the limits of equilibrium the closed spring is safer
            pass
    return _exchange(run, y, t, t_n, u, u_star, solve, inputs, True, loose)


def _exchange(run: _Run, y: np.ndarray, t: float, t_n: float, u: np.ndarray,
              u_star: np.ndarray, solve, inputs, closed: bool, loose: bool = False
              ) -> tuple[np.ndarray, Any, np.ndarray, np.ndarray]:
    st, cp = run.sc.solver, run.cp
    controlled = st.exchange == "controlled"
    # ``loose`` (the track's solve takes a tolerance scale, and its redo starts from the last
    # iterate): with the controlled exchange and no forced coupling iterations the first solve
    # stops at FIRST_LOOSE times the Newton tolerances; it only decides the redo, and is
    # finished to the full ones where none follows
    loose = loose and controlled and st.coupling_iterations == 0

    def solve_at(y_s: np.ndarray, u_s: np.ndarray, scale: float | None = None):
        F_eff, k_eff = cp.linearised_forces(y_s, u_s, not closed)
        return solve(F_eff, k_eff) if scale is None else solve(F_eff, k_eff, scale)

    h0 = run.h_air
    y_star, _, run.h_air = run.air(y, t, t_n, u, u_star, h0)
    q_new, extra = solve_at(y_star, u_star, FIRST_LOOSE if loose else None)
    u_new = inputs(q_new)
    n = 0
    change = math.inf
    r_old = omega = None
    while True:
        forced = n < st.coupling_iterations and change >= 1e-9
        defect = coupling_defect(cp, y_star, u_star, u_new) if controlled else 0.0
        redo = forced or (controlled and defect > st.exchange_tol and n < REDO_MAX)
        if not redo and not loose:
            break
        if redo:  # the air again with the inputs of the solved q
            r = u_new - u_star
            if controlled:  # Aitken's dynamic relaxation of the fixed point u = G(u)
                if r_old is None:
                    omega = 1.0
                else:
                    dr = r - r_old
                    den = float(dr @ dr)
                    omega = (float(np.clip(-omega * (r_old @ dr) / den, 0.1, 2.0)) if den > 0
                             else 1.0)
                r_old = r
            u_star = u_star + (omega if controlled else 1.0) * r
            y_star, _, _ = run.air(y, t, t_n, u, u_star, h0)
        # (no redo after the loose first solve: it is finished to the full tolerances)
        loose = False
        q_it, extra = solve_at(y_star, u_star)
        if redo:
            change = float(np.max(np.abs(q_it - q_new)))
            n += 1
        q_new, u_new = q_it, inputs(q_it)
    run.redos += n
    run.max_defect = max(run.max_defect, defect)
    return q_new, extra, y_star, u_new


def _predict(run: _Run, q: np.ndarray, q_prev, h_prev, past2, h_v: float) -> np.ndarray:
    """q* of the next step [m, rad] (:func:`solver.exchange.extrapolate_q`, the compiled
    march's own): linear from the last two solutions, quadratic through the last three with
    the controlled exchange."""
    if q_prev is None:
        return q
    q_2, h_2 = past2 if past2 is not None else (q_prev, 0.0)
    out = np.empty_like(q)
    extrapolate_q(q, q_prev, float(h_prev), q_2, float(h_2), float(h_v),
                  run.exchange_args[0], out)
    return out


# -- track runs -------------------------------------------------------------------------------
def _step_size(track: Track, s_c: float, x_off: np.ndarray, V: float, sc: Scenario) -> float:
    """h_v [s] at carbody position s_c: short on transitions and near element boundaries."""
    st = sc.solver
    margin = V * st.h_v_max + 1e-9
    if track.step_zone(s_c + x_off, margin):
        return st.h_v_transition
    return st.h_v_max


def run_track(sc: Scenario, progress=None, cancel=None) -> Solution:
    """Quasi-static co-simulation along the scenario's track."""
    run = _Run(sc, progress, cancel)
    model, cp, st = run.model, run.cp, sc.solver
    track = sc.track
    if abs(track.gauge - model.params.gauge) > 1e-6:
        raise RailvizError(f"{sc.source}: track gauge {track.gauge:g} m does not match the "
                           f"vehicle {sc.vehicle!r} gauge {model.params.gauge:g} m")
    x_off = model.arrays.x_off
    s0 = max(sc.s_start, float(np.max(-x_off)))
    s1 = min(sc.s_end if sc.s_end is not None else track.length, track.length - float(np.max(x_off)))
    if s1 <= s0:
        raise RailvizError(f"{sc.source}: the track is too short for the vehicle "
                           f"(needs more than {float(np.ptp(x_off)):g} m)")
    V0 = float(track.speed(s0))
    fr = track_frames(track, s0, x_off, V0)
    kap0 = float(track.curvature(s0))
    R0 = 1.0 / kap0 if kap0 != 0 else math.inf
    first = steady_curving(model, R0, abs(float(track.cant(s0))), V0)
    q = first.q
    u = cp.inputs(q, fr)
    F0 = model.F_AS0 + model.k_AS0 * cp.d_A_of(u)
    y = cp.initial_state(u, F0)
    stepper = QuasiStaticStepper(model, q, alpha=run.alpha, tol_f=max(st.tol_force, 0.05),
                                 J0=first.newton.J)
    F_eff, k_eff = cp.linearised_forces(y, u)
    _, diag = model.residual(q, fr, F_AS=F_eff, k_AS=k_eff)
    t, s_c = 0.0, s0
    run.record(t, s_c, q, diag, fr, y, u)
    q_prev, h_prev, past2 = None, None, None
    status = "complete"
    block = CompiledMarch(run, stepper, track, s1) if stepper._J is not None else None
    python_next = False  # the compiled march handed the next step back
    while s_c < s1 - 1e-9:
        if run.cancelled():
            status = "cancelled"
            break
        if block is not None and not python_next:
            n0 = len(run.buf)
            why, q, q_prev, h_prev, past2, y, u, t, s_c = block.run_steps(
                BLOCK - n0 % BLOCK, q, q_prev, h_prev, past2, y, u, t, s_c)
            if len(run.buf) > n0 and len(run.buf) % BLOCK == 0:
                run.flush((s_c - s0) / (s1 - s0), track)
            python_next = why == FALLBACK
            continue
        python_next = False
        V = float(track.speed(s_c))
        level = run.level
        h_v = level_step(_step_size(track, s_c, x_off, V, sc), level, st.h_v_min)
        ds = min(V * h_v, s1 - s_c)
        keep = _stepper_state(run, stepper)
        try:
            out = _advance(run, stepper, track, s_c, ds, q, q_prev, h_prev, y, u, t,
                           compiled=block is None, past2=past2)
        except ConvergenceError as err:  # walk the failed step again to name a wheel lift
            status = locate_stop(err, _advance, run, stepper, track, ds,
                                 (s_c, q, q_prev, h_prev, y, u, t, past2))
            break
        h_1 = 0.0 if h_prev is None else h_prev
        q_2, h_2 = (q, 0.0) if past2 is None else past2
        retake, run.level = judge_step(
            out["q"], q, q if q_prev is None else q_prev, out["h"], h_1, q_2, h_2,
            rate_weight(run.alpha, run.bdf2, out["h"], h_1), run.bdf2, st.step_tol, level,
            st.h_v_min)
        if retake:  # as the compiled march: the step is taken again, its work counted
            _restore_stepper(run, stepper, keep)
            run.rejections += 1
            continue
        q_prev, h_prev, past2 = out["past"]
        q, y, u, t, s_c, fr, diag = (out[k] for k in ("q", "y", "u", "t", "s", "fr", "diag"))
        run.record(t, s_c, q, diag, fr, y, u)
        if len(run.buf) % BLOCK == 0:
            run.flush((s_c - s0) / (s1 - s0), track)
    if len(run.buf) <= 1 and status != "complete" and status != "cancelled":
        raise ConvergenceError(status)
    run.flush(1.0, track)
    return run.solution(track, status)


def _stepper_state(run: _Run, stepper: QuasiStaticStepper) -> tuple:
    """What a step changes in the stepper and in the run's step counters (the work counters
    newton_its and redos keep counting), for :func:`_restore_stepper`."""
    J = None if stepper._J is None else (stepper._J.copy(), stepper._LU.copy(),
                                         stepper._piv.copy(), stepper._state.copy())
    return (stepper.q.copy(), stepper.qd.copy(), J, run.steps, run.halvings, run.max_defect,
            run.h_air)


def _restore_stepper(run: _Run, stepper: QuasiStaticStepper, keep: tuple) -> None:
    stepper.q, stepper.qd = keep[0], keep[1]
    if keep[2] is None:
        stepper._J = None
    else:
        stepper._J[:], stepper._LU[:], stepper._piv[:], stepper._state[:] = keep[2]
    run.steps, run.halvings, run.max_defect, run.h_air = keep[3:]


def _advance(run: _Run, stepper: QuasiStaticStepper, track: Track, s_c: float, ds: float,
             q: np.ndarray, q_prev, h_prev, y: np.ndarray, u: np.ndarray, t: float,
             depth: int = 0, compiled: bool = True, past2: tuple | None = None
             ) -> dict[str, Any]:
    """One macro step of length ds [m]. First the quick attempt: the exchange with the
    modified Newton only (:func:`solver.exchange.compiled_exchange`, or its Python twin); if
    it fails, with backward rates two half steps (each tried the same way) down to
    ``h_v_min``, and only when the halves fail too the full Newton with Levenberg-Marquardt
    fallback at this size (with the paper's rates the full Newton first, then the halves).
    ``past2`` = (q, h_v) of the step before q_prev (the controlled exchange's quadratic q*).
    ``compiled`` False: the quick attempt of the step itself (not of its halves) is known to
    fail (the compiled march handed the step back). The result's ``past`` = (q_prev, h_prev,
    past2) for the next step: after halves, those of the last half."""
    model, cp, st = run.model, run.cp, run.sc.solver
    Va, Vb = float(track.speed(s_c)), float(track.speed(s_c + ds))
    h_v = ds / max(0.5 * (Va + Vb), 1e-6)
    s_n = s_c + ds
    fr = track_frames(track, s_n, model.arrays.x_off, Vb)
    q_star = _predict(run, q, q_prev, h_prev, past2, h_v)
    t_n = t + h_v
    u_star = cp.inputs(q_star, fr, t_n)
    alpha = rate_weight(run.alpha, run.bdf2, h_v, 0.0 if h_prev is None else h_prev)
    saved = (stepper.q.copy(), stepper.qd.copy())
    where = f"s = {s_n:.3f} m, t = {t_n:.3f} s"

    last: list[np.ndarray] = []
    full = [True]  # False: the quick attempt (modified Newton only, no closed-spring retry)

    def solve(F_eff: np.ndarray, k_eff: np.ndarray, scale: float = 1.0):
        stepper.q, stepper.qd = saved[0].copy(), saved[1].copy()
        start = None
        if last and alpha == 0.0:
            # a redo starts Newton from the previous iterate: with backward differences the
            # old rate only sets the predictor q_n + h_v qd_n, not the equations
            stepper.qd = (last[-1] - saved[0]) / h_v
        elif last and run.bdf2:  # a BDF2 step's qd_n enters its equations
            start = last[-1]
        q_it, diag, res = stepper.step(fr, h_v, where=where, F_AS=F_eff, k_AS=k_eff,
                                       full=full[0], alpha=alpha, slope=run.bdf2, start=start,
                                       tol_scale=scale)
        run.newton_its += res.iterations
        run.jacobians += res.jacobians
        last.append(q_it)
        return q_it, diag

    def exchange(quick: bool):
        full[0] = not quick
        last.clear()
        return exchange_step(run, y, t, t_n, u, u_star, solve, lambda x: cp.inputs(x, fr, t_n),
                             quick=quick, loose=run.bdf2 or alpha == 0.0)

    def halves():
        counts = (run.steps, run.halvings)  # kept only if both halves are taken
        run.halvings += 1
        try:
            half = _advance(run, stepper, track, s_c, ds / 2, q, q_prev, h_prev, y, u, t,
                            depth + 1, past2=past2)
            out = _advance(run, stepper, track, half["s"], ds / 2, half["q"],
                           *half["past"][:2], half["y"], half["u"], half["t"], depth + 1,
                           past2=half["past"][2])
            return {**out, "h": h_v}  # h: the whole step's (the step control's estimate)
        except ConvergenceError:  # a failed step leaves the stepper at its start
            run.steps, run.halvings = counts
            stepper.q, stepper.qd = saved
            raise

    can_halve = h_v / 2 >= st.h_v_min and depth < 8
    # with backward rates a failed quick attempt is followed by the halves (near the contact
    # table's arc joins they keep to the branch the vehicle is on, where a long Newton path
    # may end on another one), then the full Newton; with the paper's rates, whose ringing
    # fails the quick attempt in a third of the steps, the full Newton comes first
    halves_first = run.alpha == 0.0
    out = None
    quick_failed = not compiled
    if compiled:
        out = compiled_exchange(run, stepper, fr, y, t, t_n, h_v, u, u_star, alpha)
        if out is False:  # the compiled attempt failed
            out, quick_failed = None, True
        elif out is None and stepper._J is not None:
            # no compiled path: the Python twin of its attempt, undone if it fails
            keep = (stepper._J.copy(), stepper._LU.copy(), stepper._piv.copy(),
                    stepper._state.copy(), run.newton_its, run.redos, run.max_defect, run.h_air,
                    run.jacobians)
            try:
                out = exchange(True)
            except ConvergenceError:
                stepper._J[:], stepper._LU[:], stepper._piv[:], stepper._state[:] = keep[:4]
                run.newton_its, run.redos, run.max_defect, run.h_air, run.jacobians = keep[4:]
                stepper.q, stepper.qd = saved
                quick_failed = True
    halved = out is None and quick_failed and halves_first and can_halve
    if halved:
        try:
            return halves()
        except ConvergenceError:
            pass
    if out is None:
        try:
            out = exchange(False)
        except ConvergenceError:
            stepper.q, stepper.qd = saved
            if halved or not can_halve:
                raise  # the halves were tried (or cannot be)
            return halves()
    q_new, diag, y_star, u_new = out
    run.steps += 1
    # past: (q_prev, h_prev, past2) as seen from the end of this step, for its successor
    return {"q": q_new, "y": y_star, "u": u_new, "t": t + h_v, "s": s_n, "fr": fr, "h": h_v,
            "diag": diag, "past": (q, h_v, None if q_prev is None else (q_prev, h_prev))}


def run_quasi_static(sc: Scenario, progress=None, cancel=None) -> Solution:
    """Dispatch to the rig (:func:`solver.rig_cosim.run_rig`) or the track driver."""
    if sc.is_rig:
        from .rig_cosim import run_rig

        return run_rig(sc, progress, cancel)
    return run_track(sc, progress, cancel)
