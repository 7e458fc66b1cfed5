"""Marching the quasi-static vehicle along a route: the stepper of the co-simulation and a
fixed-air march (``march_route``), with the channels of marched states.

Symbols
-------
=======  ===============================================================  =========
symbol   meaning                                                          unit
=======  ===============================================================  =========
s        arc position of the carbody centre                               m
h_v      vehicle step                                                     s
alpha    weight of the previous rate: q_dot = (1 + alpha)(q - q_n)/h_v    -
         - alpha q_dot_n (1: the paper's eq. (12); 0: backward differences)
q, q_n   unknowns now and at the previous step                            m, rad
F_AS     air-spring forces (fixed in march_route)                         N
=======  ===============================================================  =========
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConvergenceError, ParameterError
from ..limits import lifted_yq
from ..numerics.newton import NewtonResult
from ..variables import CHANNELS
from .frames import BodyFrames, track_frames
from .kinematics import body_poses, suspension_kinematics
from .modified_newton import newton_kernel, newton_pivots
from .quasistatic import (
    D_NP,
    D_Q,
    D_SPRING,
    D_Y,
    DW,
    EQUATIONS,
    NDIAG,
    NQ,
    UNKNOWNS,
)
from .steady import _FD_STEP, _MAX_STEP, _TOL_X, ACCEPT_F, QuasiStaticModel, steady_curving

__all__ = ["QuasiStaticStepper", "RouteResult", "channels_from_arrays", "march_route"]

#: iterations in a row without max |R| falling below 0.9 of its best after which the stepper's
#: full Newton gives up: stalled at an arc boundary of the contact table it does not recover.
#: Chosen when the full Newton came before the halving of a step (then on the 20 km route 16
#: lost none of its 144 successes, 12 lost 2); with backward rates the halves now come first
_STALL = 16
#: default damping of the stepper's modified Newton (see QuasiStaticStepper): Deuflhard's
#: natural monotonicity test, blind to the scaling of the stiff contact equations; at the arc
#: boundaries of the contact table the residual test stalls on a local minimum of |R| (20 km
#: route: 248 halvings against 84)
DAMPING = "natural"


@dataclass
class RouteResult:
    """Marching result: s [m], t [s] and channels (name -> array), patches (n, 4, 2),
    states q (n, 35), global body poses (positions (n, 7, 3) [m], rotations (n, 7, 3, 3)),
    air-spring deflections d_A and lever angles theta_L (n, 4) [m, rad], Newton iterations
    and Jacobians per step, wall time [s]."""

    s: np.ndarray
    t: np.ndarray
    channels: dict[str, np.ndarray]
    patches: np.ndarray
    q: np.ndarray
    iterations: np.ndarray
    jacobians: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    theta_L: np.ndarray
    wall_time: float = 0.0

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]


class QuasiStaticStepper:
    """One vehicle step after another: q_dot from the step rule, warm starts, Jacobian reuse.

    The co-simulation calls :meth:`step` once per vehicle step h_v with the air-spring forces of
    that instant; marching with fixed forces is :func:`march_route`.

    Parameters
    ----------
    model : QuasiStaticModel
        The equations.
    q0 : ndarray
        Solved state to start from (35,).
    alpha : float
        q_dot = (1 + alpha) (q - q_n) / h_v - alpha qd_n [-]; 1 is the paper's eq. (12),
        0 (default) backward differences (see :func:`march_route`).
    tol_f : float
        Newton residual tolerance [N, N m].
    damping : str
        Step acceptance of the modified Newton: ``"residual"`` (default, :data:`DAMPING`),
        descent of |R|; ``"natural"``, Deuflhard's natural monotonicity test, and after a
        failure from a reused Jacobian one more try from the predictor with a fresh one.

    Notes
    -----
    Most failed steps are wheelsets crossing an arc boundary of the profiles (wheel y about
    +-1.25, 2.7, 3.9 mm on arc_jis60_1067): the Hertz constant, the contact ellipse and the
    Kalker coefficients jump there, which the contact table spreads over one 50 um cell. The
    residual then has a ridge of |R| (the stiff normal contact, ~1e9 N/m, dominates it) and,
    for long steps, no root on the branch followed (a fold: det J changes sign in that cell);
    halving the step (more creep damping per step) crosses it. ``"natural"`` is blind to the
    ridge and solves most of these steps without halving (route: 248 halvings -> 84), but the
    equilibria are not unique at such a cell, so a run may settle on another one (a wheelset
    0.1 mm apart on a curve, 37 N of wheel load): not the default while the stored reference
    runs were made with ``"residual"``.
    """

    def __init__(self, model: QuasiStaticModel, q0: np.ndarray, *, alpha: float = 0.0,
                 tol_f: float = 1e-3, J0: np.ndarray | None = None,
                 damping: str | None = None) -> None:
        self.model = model
        self.q = np.array(q0, dtype=float)
        self.qd = np.zeros(NQ)
        self._J: np.ndarray | None = None
        if J0 is not None:
            self._J = np.array(J0, dtype=float)
            self._LU = self._J.copy()
            self._piv = newton_pivots()
            self._state = np.zeros(1, dtype=np.int64)
        self.alpha = float(alpha)
        self.tol_f = float(tol_f)
        self.damping = DAMPING if damping is None else damping
        if self.damping not in ("residual", "natural"):
            raise ParameterError("damping", "", f"{self.damping!r} not available here "
                                 "(allowed: residual, natural)")

    def step(self, frames: BodyFrames, h_v: float, *, where: str = "",
             F_AS: np.ndarray | None = None, k_AS: np.ndarray | None = None,
             full: bool = True, alpha: float | None = None, slope: bool = False,
             start: np.ndarray | None = None, tol_scale: float = 1.0
             ) -> tuple[np.ndarray, np.ndarray, NewtonResult]:
        """Solve the next state over h_v [s] in ``frames``; returns (q, diag, Newton result).

        The compiled modified Newton (:func:`modified_newton.newton_kernel`) runs first; if it
        fails, the full Newton with Levenberg-Marquardt fallback (compiled twin of the Python
        one, fresh Jacobians) retries from the same start and gives up after :data:`_STALL`
        iterations without progress; then a ConvergenceError names the worst equation.
        ``full`` False: no full Newton (a ConvergenceError when the modified one fails; the
        Jacobian it leaves is the caller's to restore). ``alpha`` [-]: this step's rate weight
        (default: the stepper's); ``slope``: keep the slope (q - q_n)/h_v as the new rate
        (BDF2 steps, :func:`solver.exchange.rate_weight`), not the rate of the equations.
        ``start``: Newton's first iterate (default: the predictor q_n + h_v qd_n).
        ``tol_scale`` [-]: factor on the Newton tolerances (force and step) of this solve.
        """
        m = self.model
        a = self.alpha if alpha is None else float(alpha)
        kw = {"F_AS": F_AS, "k_AS": k_AS}
        q_pred = self.q + h_v * self.qd if start is None else np.array(start, dtype=float)
        qn, qdn, ih = m._rates(q_pred, self.q, self.qd, h_v, a)
        q_new = q_pred.copy()
        if self._J is None:
            self._J = np.empty((NQ, NQ))
            self._LU = np.empty((NQ, NQ))
            self._piv = newton_pivots()
            self._state = np.zeros(1, dtype=np.int64)
        info = np.zeros(5)
        args = m._args(frames, F_AS, k_AS)
        natural = self.damping == "natural"
        stale = self._state[0] == 1
        tol_f, tol_x = self.tol_f * tol_scale, _TOL_X * 10.0 * tol_scale
        newton_kernel(q_new, qn, qdn, ih, *args, _FD_STEP, self._J, self._LU, self._piv,
                      self._state, tol_f, tol_x, _MAX_STEP, 40, 0.25, natural, info)
        if info[0] != 1.0 and stale and natural:
            # the reused Jacobian misled the first steps: once more from the predictor with
            # a fresh one before the full Newton
            nj = info[2]
            self._state[0] = 0
            q_new[:] = q_pred
            newton_kernel(q_new, qn, qdn, ih, *args, _FD_STEP, self._J, self._LU, self._piv,
                          self._state, tol_f, tol_x, _MAX_STEP, 40, 0.25, True, info)
            info[2] += nj
        if info[0] == 1.0:
            res = NewtonResult(q_new, True, int(info[1]), int(info[2]), float(info[3]),
                               int(info[4]), None)
        elif not full:
            raise ConvergenceError(f"modified Newton did not converge"
                                   f"{(' at ' + where) if where else ''}")
        else:
            self._state[0] = 0
            # the compiled twin of ``m.solve(frames, q_pred, J0=None, tol_x=tol_x, ...)``
            res = m.solve_full(frames, q_pred, tol_f=tol_f, tol_x=tol_x,
                               max_step=_MAX_STEP, accept_f=ACCEPT_F, q_n=self.q, qd_n=self.qd,
                               h_v=h_v, alpha=a, stall=_STALL, **kw)
            if not res.converged:
                raise ConvergenceError(
                    f"quasi-static solve did not converge{(' at ' + where) if where else ''} "
                    f"after {res.iterations} iterations ({res.message}); worst equation "
                    f"'{EQUATIONS[res.worst]}' with |R| = {res.residual_norm:.3g}")
            q_new = res.x
        qd = (1.0 + a) * (q_new - self.q) / h_v - a * self.qd
        qd[19::5] = 0.0
        _, diag = m.residual(q_new, frames, q_n=q_new, qd_n=-qd, h_v=1.0, **kw)
        if slope:
            qd = (q_new - self.q) / h_v
            qd[19::5] = 0.0
        self.q, self.qd = q_new, qd
        return q_new, diag, res


def channels_from_arrays(q: np.ndarray, diag: np.ndarray) -> dict[str, np.ndarray]:
    """Channel arrays (names from solver.variables) from states q (n, 35) and diag (n, NDIAG)."""
    out: dict[str, np.ndarray] = {}
    for i, name in enumerate(UNKNOWNS):
        if name in CHANNELS:
            out[name] = q[:, i].copy()
    for j in range(4):
        for s, lab in ((0, "l"), (1, "r")):
            b = DW * (2 * j + s)
            Q, Y = diag[:, b + D_Q], diag[:, b + D_Y]
            w = f"wheel{j + 1}{lab}"
            out[f"{w}.q"] = Q.copy()
            out[f"{w}.y"] = Y.copy()
            out[f"{w}.yq"] = lifted_yq(Y, Q, lab == "l")  # +inf towards the flange if lifted
    for j in range(4):
        out[f"spring{j + 1}.d_a"] = diag[:, D_SPRING + j].copy()
        out[f"spring{j + 1}.f"] = diag[:, D_SPRING + 4 + j].copy()
    return out


def _grid_frames(track: Any, s_grid: np.ndarray, x_off: np.ndarray, V: float | None):
    """Frames of all bodies at all steps, vectorised: O (n, 7, 3), A (n, 7, 3, 3), kappa,
    phi_t (n, 7), V (n,)."""
    s_raw = s_grid[:, None] + x_off[None, :]
    s = np.clip(s_raw, 0.0, track.length)
    O, A = track.frame(s.ravel())
    O = O.reshape(s.shape + (3,)) + A.reshape(s.shape + (3, 3))[..., :, 0] * (s_raw - s)[..., None]
    A = A.reshape(s.shape + (3, 3))
    kap = np.asarray(track.curvature(s.ravel()), dtype=float).reshape(s.shape)
    phi = np.asarray(track.cant_angle(s.ravel()), dtype=float).reshape(s.shape)
    Vs = (np.asarray(track.speed(s_grid), dtype=float) if V is None
          else np.full(s_grid.size, float(V)))
    return (np.ascontiguousarray(O), np.ascontiguousarray(A), np.ascontiguousarray(kap),
            np.ascontiguousarray(phi), Vs, s_raw)


def march_route(
    model: QuasiStaticModel,
    track: Any,
    *,
    ds: float = 1.0,
    s_start: float | None = None,
    s_end: float | None = None,
    F_AS: np.ndarray | None = None,
    k_AS: np.ndarray | None = None,
    V: float | None = None,
    alpha: float = 0.0,
    tol_f: float = 0.05,
) -> RouteResult:
    """March along a track with fixed air-spring forces and stiffness.

    Steps of ds [m] of the carbody centre from s_start (default: a + b, so the front wheelset
    is on the track) to s_end; h_v = ds / V. Starts from the steady solution at s_start.
    A step whose Newton solve fails is halved and retried (down to ds / 64); then a
    ConvergenceError names s, t and the worst equation.
    V [m/s] overrides the track speed. alpha [-] weights the previous rate in
    q_dot = (1 + alpha) (q - q_n) / h_v - alpha qd_n: alpha = 1 is the paper's eq. (12)
    (trapezoidal; it rings undamped on the stiff creep-damped modes, amplification -> -1 for
    h_v f22 / V >> 1), alpha = 0 (default) backward differences (L-stable). tol_f [N, N m] is
    the Newton residual tolerance per step (default 0.05, ~1e-6 of a wheel load: tighter
    tolerances stall at the kinks of the linearly interpolated contact tables).
    """
    import time

    if abs(float(track.gauge) - model.params.gauge) > 1e-6:
        raise ParameterError(model.params.file, "geometry.gauge",
                             f"vehicle gauge {model.params.gauge:g} m does not match the track "
                             f"gauge {float(track.gauge):g} m")
    x_off = model.arrays.x_off
    s0 = float(np.max(-x_off)) if s_start is None else float(s_start)
    s1 = track.length - float(np.max(x_off)) if s_end is None else float(s_end)
    n = max(int(math.ceil((s1 - s0) / ds)), 1)
    s_grid = np.linspace(s0, s1, n + 1)
    kw = {"F_AS": F_AS, "k_AS": k_AS}
    t0 = time.perf_counter()
    O, A, kap, phi, Vs, s_b = _grid_frames(track, s_grid, x_off, V)

    def frames(i: int) -> BodyFrames:
        return BodyFrames(O=O[i], A=A[i], kappa=kap[i], phi_t=phi[i], V=float(Vs[i]), s=s_b[i])

    fr = frames(0)
    R0 = 1.0 / fr.kappa[0] if fr.kappa[0] != 0 else math.inf
    first = steady_curving(model, R0, abs(float(track.cant(s_grid[0]))), fr.V, **kw)
    stepper = QuasiStaticStepper(model, first.q, alpha=alpha, tol_f=tol_f, J0=first.newton.J)
    qs = np.empty((n + 1, NQ))
    diags = np.empty((n + 1, NDIAG))
    its = np.zeros(n + 1, dtype=int)
    jac = np.zeros(n + 1, dtype=int)
    t = np.zeros(n + 1)
    qs[0] = first.q
    diags[0] = model.residual(first.q, fr, **kw)[1]
    def speed(s_: float) -> float:
        return float(track.speed(s_)) if V is None else float(V)

    def advance(sa: float, sb: float, Va: float, Vb: float, fr_b: BodyFrames, t_a: float,
                depth: int):
        """Step from sa to sb; on failure halve the step (at most 6 times)."""
        h_v = (sb - sa) / max(0.5 * (Va + Vb), 1e-3)
        where = f"s = {sb:.3f} m, t = {t_a + h_v:.3f} s"
        saved = (stepper.q.copy(), stepper.qd.copy())
        try:
            qq, dg, rs = stepper.step(fr_b, h_v, where=where, **kw)
            return qq, dg, rs, t_a + h_v
        except ConvergenceError:
            if depth >= 6:
                raise
            stepper.q, stepper.qd = saved
            sm = 0.5 * (sa + sb)
            Vm = speed(sm)
            _, _, rs1, t_m = advance(sa, sm, Va, Vm, track_frames(track, sm, x_off, V), t_a,
                                     depth + 1)
            qq, dg, rs2, t_b = advance(sm, sb, Vm, Vb, fr_b, t_m, depth + 1)
            rs2.iterations += rs1.iterations
            rs2.jacobians += rs1.jacobians
            return qq, dg, rs2, t_b

    for i in range(1, n + 1):
        qs[i], diags[i], res, t[i] = advance(s_grid[i - 1], s_grid[i], Vs[i - 1], Vs[i],
                                             frames(i), t[i - 1], 0)
        its[i], jac[i] = res.iterations, res.jacobians
    wall = time.perf_counter() - t0
    pos = np.empty((n + 1, 7, 3))
    rot = np.empty((n + 1, 7, 3, 3))
    th = np.empty((n + 1, 4))
    dA = np.empty(4)
    for i in range(n + 1):
        body_poses(qs[i], O[i], A[i], model.arrays.body, pos[i], rot[i])
        suspension_kinematics(qs[i], O[i], A[i], model.arrays.body, model._sg, model._lg, dA,
                              th[i])
    ch = channels_from_arrays(qs, diags)
    for j in range(4):
        ch[f"lv{j + 1}.theta"] = th[:, j].copy()
    ch["v"] = Vs
    ch["track.kappa"] = np.asarray(track.curvature(s_grid), dtype=float)
    ch["track.cant"] = np.asarray(track.cant(s_grid), dtype=float)
    pat = np.stack([diags[:, DW * (2 * j + s) + D_NP] for j in range(4) for s in range(2)],
                   axis=1).reshape(n + 1, 4, 2).astype(int)
    return RouteResult(s=s_grid, t=t, channels=ch, patches=pat, q=qs, iterations=its,
                       jacobians=jac, positions=pos, rotations=rot, theta_L=th, wall_time=wall)
