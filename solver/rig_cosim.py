"""Co-simulation on the stationary rig (paper section 4.1; docs/model.md).

Rig scenarios (no travel) step in time on a bogie rotational-resistance rig: each bogie stands
on a turntable that turns its rails, and so its wheelsets, with it about the bogie centre (front
bogie +psi_b, rear -psi_b, as in a curve). The bogie and its wheelsets are held at zero lateral
displacement and yaw relative to their turned rails (creep forces off), so the primary
suspension is not sheared; the carbody is free and the bogie yaw relative to it (psi_b) comes
out of the turned frames. The macro step is that of :mod:`solver.cosim`, in time: h_v_transition
while a programme history ramps, h_v_max while it holds, each step ending on the programme's
break points.

Symbols
-------
=========  ==============================================================  =====
symbol     meaning                                                         unit
=========  ==============================================================  =====
psi_b      turntable angle of the front bogie (rear: -psi_b)               rad
F_y        lateral force on the carbody                                    N
h          macro step                                                      s
q, qd      vehicle unknowns (35) and their rates                           m, rad
=========  ==============================================================  =====
"""

from __future__ import annotations

import math

import numpy as np

from .cosim import BLOCK, _predict, _Run, exchange_step
from .errors import ConvergenceError
from .exchange import rate_weight
from .scenario import Scenario
from .solution import Solution
from .track import Element, Track
from .vehicle import steady_curving
from .vehicle.frames import BodyFrames, track_frames
from .vehicle.quasistatic import EQUATIONS, NQ

__all__ = ["run_rig", "turntable_frames"]


def run_rig(sc: Scenario, progress=None, cancel=None) -> Solution:
    """Stationary rig (paper section 4.1): bogies turned on turntables (:func:`turntable_frames`),
    lateral force on the carbody given."""
    run = _Run(sc, progress, cancel)
    model, cp, st, rig = run.model, run.cp, sc.solver, sc.rig
    x_off = model.arrays.x_off
    p = model.params
    L = float(np.ptp(x_off)) + 40.0
    track = Track([Element("tangent", L, 0.0, 0.0, 0.0, 0.0, 1e-3)], p.gauge, p.G_c)
    s_c = 0.5 * L
    fr_straight = track_frames(track, s_c, x_off, 0.0)
    fr = fr_straight
    first = steady_curving(model, math.inf, 0.0, 0.0)
    q = first.q
    u = cp.inputs(q, fr)
    y = cp.initial_state(u, model.F_AS0 + model.k_AS0 * cp.d_A_of(u))
    # held by the rig, relative to the turned frames: bogie yaw (k=1,2: index 5k+4), wheelset
    # lateral and yaw (k=3..6: 5k, 5k+3)
    pidx = np.array([9, 14, 15, 20, 25, 30, 18, 23, 28, 33])
    scale = 1e7  # [N/m] or [N m/rad]: residual of a prescribed coordinate

    turned: dict[float, BodyFrames] = {}  # the programme holds psi_b for long stretches

    def frames(t_: float) -> BodyFrames:
        psi_b = float(rig.bogie_yaw(t_))
        if psi_b not in turned:
            turned.clear()
            turned[psi_b] = turntable_frames(fr_straight, psi_b)
        return turned[psi_b]

    # the Jacobian is carried from solve to solve (a modified Newton: refreshed on slow
    # contraction or a failed line search, and a solve that fails with it is taken again
    # with a fresh one); the rig's steps change the state slowly
    J_rig = np.empty((NQ, NQ))
    have_J = [False]

    def solve(t_: float, fr: BodyFrames, q0: np.ndarray, qn: np.ndarray, qdn: np.ndarray,
              h: float, F_eff: np.ndarray, k_eff: np.ndarray, a: float) -> np.ndarray:
        F_y = float(rig.lateral_force(t_))
        x0 = q0.copy()
        x0[pidx] = 0.0
        # compiled twin of solver.numerics.newton.newton on the rig's equations (held rows
        # pidx replaced by scale * x, lateral force added to equation 0)
        kw = dict(tol_f=max(st.tol_force, 0.05), tol_x=1e-9, max_iter=st.max_iter, pidx=pidx,
                  scale=scale, F_y=F_y, F_AS=F_eff, k_AS=k_eff, q_n=qn, qd_n=qdn, h_v=h,
                  alpha=a, J=J_rig)
        res = model.solve_full(fr, x0, reuse=have_J[0], **kw)
        if not res.converged and have_J[0]:
            run.newton_its += res.iterations
            run.jacobians += res.jacobians
            res = model.solve_full(fr, x0, reuse=False, **kw)
        have_J[0] = res.converged
        if not res.converged:
            raise ConvergenceError(f"rig step did not converge at t = {t_:.3f} s; worst equation "
                                   f"'{EQUATIONS[res.worst]}' with |R| = {res.residual_norm:.3g}")
        run.newton_its += res.iterations
        run.jacobians += res.jacobians
        return res.x

    F_eff, k_eff = cp.linearised_forces(y, u)
    q = solve(0.0, fr, q, q, np.zeros(NQ), 1.0, F_eff, k_eff, run.alpha)
    u = cp.inputs(q, fr)
    _, diag = model.residual(q, fr, F_AS=F_eff, k_AS=k_eff)
    t = 0.0
    run.record(t, s_c, q, diag, fr, y, u)
    qd = np.zeros(NQ)
    q_prev, h_prev, past2 = None, None, None
    breaks = np.unique(np.concatenate([rig.t_yaw, rig.t_force, [rig.duration]]))
    status = "complete"
    while t < rig.duration - 1e-9:
        if run.cancelled():
            status = "cancelled"
            break
        ramp = _rig_ramping(rig, t)
        h_v = st.h_v_transition if ramp else st.h_v_max
        nxt = breaks[breaks > t + 1e-9]
        t_n = min(t + h_v, float(nxt[0]) if nxt.size else rig.duration)
        h = t_n - t
        q_star = _predict(run, q, q_prev, h_prev, past2, h)
        fr = frames(t_n)
        u_star = cp.inputs(q_star, fr, t_n)

        last: list[np.ndarray] = [q_star]
        a = rate_weight(run.alpha, run.bdf2, h, 0.0 if h_prev is None else h_prev)

        def solve_rig(F_eff: np.ndarray, k_eff: np.ndarray, fr=fr, t_n=t_n, h=h, last=last,
                      qn=q, qdn=qd, a=a):
            # from the last iterate
            last.append(solve(t_n, fr, last[-1], qn, qdn, h, F_eff, k_eff, a))
            return last[-1], (F_eff, k_eff)

        try:
            q_new, (F_eff, k_eff), y_star, u = exchange_step(
                run, y, t, t_n, u, u_star, solve_rig, lambda x, fr=fr, t_n=t_n: cp.inputs(x, fr, t_n))
        except ConvergenceError as err:
            status = f"stopped at t = {t:.2f} s: {err}"
            break
        # the new qd: a BDF2 step keeps its slope (the next step's qd_n), others their rate
        qd_new = (q_new - q) / h if run.bdf2 else (1.0 + a) * (q_new - q) / h - a * qd
        past2 = None if q_prev is None else (q_prev, h_prev)
        q_prev, h_prev, qd_prev = q, h, qd
        q, y, t, qd = q_new, y_star, t_n, qd_new
        _, diag = model.residual(q, fr, F_AS=F_eff, k_AS=k_eff, q_n=q_prev, qd_n=qd_prev, h_v=h,
                                 alpha=a)
        run.steps += 1
        run.record(t, s_c, q, diag, fr, y, u)
        if len(run.buf) % BLOCK == 0:
            run.flush(t / rig.duration, None)
    run.flush(1.0, None)
    return run.solution(None, status)


def turntable_frames(fr: BodyFrames, psi_b: float) -> BodyFrames:
    """Frames of the bodies on the rig with the turntables turned: each bogie's frame and its
    wheelsets' frames rotated about the vertical through the bogie centre, by psi_b [rad] for
    the front bogie (bodies 1, 3, 4) and -psi_b for the rear one (bodies 2, 5, 6)."""
    O, A = fr.O.copy(), fr.A.copy()
    for k, members, sign in ((1, (1, 3, 4), 1.0), (2, (2, 5, 6), -1.0)):
        c, s_ = math.cos(sign * psi_b), math.sin(sign * psi_b)
        Rz = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
        centre = fr.O[k].copy()
        for i in members:
            O[i] = centre + Rz @ (fr.O[i] - centre)
            A[i] = Rz @ fr.A[i]
    return BodyFrames(O=O, A=np.ascontiguousarray(A), kappa=fr.kappa, phi_t=fr.phi_t, V=fr.V,
                      s=fr.s)


def _rig_ramping(rig, t: float) -> bool:
    """True while either programme history changes at time t [s]."""
    for tt, v in ((rig.t_yaw, rig.psi_b), (rig.t_force, rig.F_y)):
        k = int(np.searchsorted(tt, t, side="right")) - 1
        if 0 <= k < len(tt) - 1 and v[k + 1] != v[k]:
            return True
    return False


