"""Quasi-static solutions: static equilibrium and steady curving (marching: march.py).

:class:`QuasiStaticModel` binds a vehicle parameter set to the compiled residual of
:mod:`solver.vehicle.quasistatic`; the functions below solve it by Newton-Raphson
(:func:`solver.numerics.newton`).

Symbols
-------
=======  ======================================================  =====
symbol   meaning                                                 unit
=======  ======================================================  =====
R        curve radius (+ left, inf = straight)                    m
C        cant (superelevation of the outer rail, >= 0)           m
V        speed                                                   m/s
phi_t    cant angle asin(C / G_c), signed like the curvature     rad
F_AS     air-spring vertical forces (springs 1..4)               N
k_AS     air-spring vertical stiffness (linear stand-in)         N/m
h_v      vehicle step                                            s
Q, Y     wheel load and lateral force on the wheel (+ left)      N
=======  ======================================================  =====

Outputs use the channel names of :mod:`solver.variables`. Y is the lateral force of the rail
on the wheel in the wheelset's track frame, positive to the left (so that the sum over wheels
balances m (V^2 kappa cos phi_t - g sin phi_t)); Y/Q is signed in the same way.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit, objmode

from ..constants import g
from ..contact import CREEP_LAWS, contact_point_spacing, standard_pair
from ..errors import ConvergenceError, ParameterError
from ..numerics.newton import NewtonResult, newton
from .conical import conical_table
from .contact_prep import soften_vanishing_patches
from .elements import VehicleArrays, build_arrays
from .fd_jacobian import jacobian_kernel
from .frames import BodyFrames, circular_frames
from .kinematics import body_poses, lever_geometry, spring_geometry, suspension_kinematics
from .params import VehicleParams, check_contact_distance, load_vehicle
from .quasistatic import (
    CREEP_KALKER_LINEAR,
    D_GMAX,
    D_N0,
    D_NP,
    DW,
    EQUATIONS,
    NDIAG,
    NQ,
    residual_kernel,
)

__all__ = [
    "QuasiStaticModel",
    "QuasiStaticStepper",
    "channels_from_arrays",
    "RouteResult",
    "SteadyResult",
    "march_route",
    "static_equilibrium",
    "steady_curving",
]

_CREEP_IDS = {"kalker_linear": CREEP_KALKER_LINEAR, **CREEP_LAWS}
_FD_STEP = np.array([1e-7, 1e-7, 1e-7, 1e-7, 1e-7] * 3 + [1e-7, 1e-7, 1e-7, 1e-7, 1e-5] * 4)
_TOL_X = np.array([1e-8] * 15 + [1e-8, 1e-8, 1e-8, 1e-8, 1e-6] * 4)
ACCEPT_F = 0.1  # [N, N m] residual accepted when Newton stalls (~2e-6 of a wheel load)
_MAX_STEP = np.array([5e-3] * 15 + [2e-3, 1e-3, 2e-3, 2e-3, 0.05] * 4)  # [m, rad, rad/s]


# -- compiled full Newton (the fallback of the stepper and the rig's solve) ----------------------
NEWTON_MESSAGES = ("", "singular Jacobian", "no descent along the Newton direction",
                   "iteration limit reached", "stalled")
_LM_MU = np.array([1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3, 1e4])


@njit(cache=True)
def _fixed_res(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS, k_AS,
               ctab, r0, creep_law, mu, G, pidx, scale, F_y, R, diag):
    residual_kernel(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                    k_AS, ctab, r0, creep_law, mu, G, 0.0, 0.0, R, diag)
    R[0] += F_y
    for i in pidx:
        R[i] = scale * x[i]


@njit(cache=True)
def _fixed_jac(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS, k_AS,
               ctab, r0, creep_law, mu, G, h, pidx, scale, J):
    jacobian_kernel(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                    k_AS, ctab, r0, creep_law, mu, G, 0.0, 0.0, h, J)
    for i in pidx:
        J[i, :] = 0.0
        J[i, i] = scale


@njit(cache=True)
def full_newton_kernel(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                       k_AS, ctab, r0, creep_law, mu, G, h, tol_f, tol_x, max_step, max_iter,
                       refresh, max_halvings, pidx, scale, F_y, accept_f, stall, info, J,
                       reuse):
    """Compiled :func:`solver.numerics.newton.newton` (fresh Jacobian, step limit, halvings,
    Levenberg-Marquardt fallback) on the residual, in place on x; rows ``pidx`` are replaced
    by ``scale * x[i]`` (coordinates held by the rig) and ``F_y`` is added to equation 0.
    ``stall`` > 0: give up (message code 4) after that many iterations in a row without
    max |R| falling below 0.9 of its best value (0: never; the Python twin has no such exit).
    Not converged but max |R| <= accept_f and x finite: accepted (flag info[5] = 1).
    ``J`` (n, n): the Jacobian, computed at x unless ``reuse`` (then the one passed in is
    taken, as a modified Newton does, and refreshed on slow contraction or a failed line
    search); on return the last one computed or used.
    info: [converged, iterations, jacobians, max |R|, worst, accepted, message code]."""
    n = x.size
    r = np.empty(n)
    rn = np.empty(n)
    xn = np.empty(n)
    dx = np.empty(n)
    diag = np.empty(NDIAG)
    _fixed_res(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS, k_AS,
               ctab, r0, creep_law, mu, G, pidx, scale, F_y, r, diag)
    nj = 0
    fresh = False
    if not reuse:
        _fixed_jac(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                   k_AS, ctab, r0, creep_law, mu, G, h, pidx, scale, J)
        nj = 1
        fresh = True
    nr = np.max(np.abs(r))
    code = 3
    conv = False
    it_out = max_iter
    best = np.inf
    since = 0
    for it in range(1, max_iter + 1):
        if stall > 0:
            if nr < 0.9 * best:
                best = nr
                since = 0
            else:
                since += 1
                if since >= stall:
                    code = 4
                    it_out = it
                    break
        # LAPACK gesv = getrf + getrs, as scipy's lu_factor + lu_solve: the same iterates
        dx[:] = np.linalg.solve(J, r)
        fin = True
        cx = 0.0
        over = 0.0
        for i in range(n):
            dx[i] = -dx[i]
            if not np.isfinite(dx[i]):
                fin = False
            cx = max(cx, abs(dx[i]) / tol_x[i])
            over = max(over, abs(dx[i]) / max_step[i])
        if not fin:
            code = 1
            it_out = it
            break
        if nr <= tol_f and cx <= 1.0:
            for i in range(n):
                x[i] += dx[i]
            _fixed_res(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                       k_AS, ctab, r0, creep_law, mu, G, pidx, scale, F_y, r, diag)
            nr = np.max(np.abs(r))
            conv = True
            code = 0
            it_out = it
            break
        lam = 1.0
        if over > 1.0:
            lam = 1.0 / over
        ok = False
        n2 = np.sqrt(np.dot(r, r))
        nn = 0.0
        for _ in range(max_halvings + 1):
            for i in range(n):
                xn[i] = x[i] + lam * dx[i]
            _fixed_res(xn, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                       k_AS, ctab, r0, creep_law, mu, G, pidx, scale, F_y, rn, diag)
            nn = np.sqrt(np.dot(rn, rn))
            if np.isfinite(nn) and nn < n2:
                ok = True
                break
            lam *= 0.5
        if not ok:
            if not fresh:
                _fixed_jac(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb,
                           F_AS, k_AS, ctab, r0, creep_law, mu, G, h, pidx, scale, J)
                nj += 1
                fresh = True
                continue
            # numpy's own products (A.T @ A takes its syrk path): the same LM steps as Python
            with objmode(JtJ="float64[:, :]", g_="float64[:]"):
                JtJ = J.T @ J
                g_ = J.T @ r
            for m_ in _LM_MU:
                M = JtJ.copy()
                for i in range(n):
                    M[i, i] += m_ * max(JtJ[i, i], 1e-300)
                d2 = -np.linalg.solve(M, g_)
                for i in range(n):
                    xn[i] = x[i] + d2[i]
                _fixed_res(xn, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb,
                           F_AS, k_AS, ctab, r0, creep_law, mu, G, pidx, scale, F_y, rn, diag)
                if np.all(np.isfinite(rn)) and np.sqrt(np.dot(rn, rn)) < n2:
                    ok = True
                    break
            if not ok:
                code = 2
                it_out = it
                break
            x[:] = xn
            r[:] = rn
            nr = np.max(np.abs(r))
            _fixed_jac(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                       k_AS, ctab, r0, creep_law, mu, G, h, pidx, scale, J)
            nj += 1
            continue
        slow = nn > refresh * n2
        x[:] = xn
        r[:] = rn
        nr = np.max(np.abs(r))
        if (slow and not fresh) or lam < 1.0:
            _fixed_jac(x, q_n, qd_n, inv_h, O, A, kappa, phi_t, V, body, el_i, el_f, arb, F_AS,
                       k_AS, ctab, r0, creep_law, mu, G, h, pidx, scale, J)
            nj += 1
            fresh = True
        else:
            fresh = False
    worst = 0
    big = -1.0
    for i in range(n):
        if abs(r[i]) > big:
            big = abs(r[i])
            worst = i
    accepted = 0.0
    if not conv and nr <= accept_f and np.all(np.isfinite(x)):
        conv = True
        accepted = 1.0
    info[0] = 1.0 if conv else 0.0
    info[1] = it_out
    info[2] = nj
    info[3] = nr
    info[4] = worst
    info[5] = accepted
    info[6] = code


@functools.lru_cache(maxsize=8)
def _pair_and_arrays(name: str):
    """(contact table of a shipped pair, its arrays with softened absent patches), once per
    process: the table file is keyed by its inputs, and nothing writes to these arrays."""
    table = standard_pair(name)
    return table, soften_vanishing_patches(table.arrays)


class QuasiStaticModel:
    """The quasi-static equations of one vehicle: residual, Jacobian and a Newton solve.

    Parameters
    ----------
    params : VehicleParams or str
        Parameter set or its name.
    mu : float, optional
        Friction coefficient [-] (default: the parameter set's).
    creep_law : str, optional
        Saturation law name (default: the parameter set's).
    profiles : str, optional
        Contact pair: ``"conical"`` (synthetic cones, :mod:`solver.vehicle.conical`) or a
        tabulated pair name (default: the parameter set's).

    Notes
    -----
    Air spring j (1 front right, 2 front left, 3 rear right, 4 rear left) pushes the carbody up
    and the bogie down with F = F_AS[j] + k_AS[j] d_A[j] (+ c_z d_A_dot), d_A the deflection
    (+ compression) from the nominal height. Defaults: F_AS = m_c g / 4, k_AS = the set's
    ``vertical_k`` (a linear stand-in for a spring of fixed air mass). To linearise a pneumatic
    force F*(d*) with stiffness k* about the deflection d*, pass F_AS = F* - k* d*, k_AS = k*;
    :meth:`spring_and_lever` gives d_A and the lever angles theta_L of a state.
    """

    def __init__(
        self,
        params: VehicleParams | str = "narrow_gauge_emu",
        *,
        mu: float | None = None,
        creep_law: str | None = None,
        profiles: str | None = None,
    ) -> None:
        p = load_vehicle(params) if isinstance(params, str) else params
        self.params = p
        self.arrays: VehicleArrays = build_arrays(p)
        self.mu = float(p.contact.mu if mu is None else mu)
        if not 0.0 < self.mu <= 1.0:
            raise ParameterError("mu", "", f"friction coefficient {self.mu:g} out of range "
                                 "(allowed: 0 < x <= 1)")
        law = p.contact.creep_law if creep_law is None else creep_law
        if law not in _CREEP_IDS:
            raise ParameterError("creep_law", "", f"{law!r} not available here "
                                 f"(allowed: {', '.join(_CREEP_IDS)})")
        self.creep_law = law
        self.profiles = p.contact.profiles if profiles is None else profiles
        if self.profiles == "conical":
            self.ctab = conical_table(p.G_c / 2, p.r0, p.contact.conicity)
            self.G = p.contact.G
        else:
            table, self.ctab = _pair_and_arrays(self.profiles)
            self.G = table.G
            if abs(table.r0 - p.r0) > 1e-3:
                raise ParameterError(p.file, "geometry.r0", f"{p.r0:g} m does not match the "
                                     f"contact pair {self.profiles!r} (r0 = {table.r0:g} m)")
            check_contact_distance(p, contact_point_spacing(table), self.profiles)
        P = self.ctab.P
        #: largest contact angle of the profile pair (flange flank) [rad], for Nadal's limit
        self.gamma_flange = float(np.max(np.where(P[..., 0] < 0.5, P[..., 1], 0.0)))
        self.z_rigid0 = float(np.interp(0.0, self.ctab.y0 + self.ctab.dy * np.arange(
            self.ctab.z_rigid.size), self.ctab.z_rigid))
        self._sg = spring_geometry(p)
        self._lg = lever_geometry(p)
        self.F_AS0 = np.full(4, p.carbody.m * g / 4)
        self.k_AS0 = np.full(4, p.secondary.k_AS)

    # -- kernels -------------------------------------------------------------------------------
    def _args(self, fr: BodyFrames, F_AS: np.ndarray | None, k_AS: np.ndarray | None) -> tuple:
        a = self.arrays
        return (
            fr.O, fr.A, fr.kappa, fr.phi_t, float(fr.V), a.body, a.el_i, a.el_f, a.arb,
            self.F_AS0 if F_AS is None else np.asarray(F_AS, dtype=float),
            self.k_AS0 if k_AS is None else np.asarray(k_AS, dtype=float),
            self.ctab, self.params.r0, _CREEP_IDS[self.creep_law], self.mu, self.G, 0.0, 0.0,
        )

    def residual(
        self,
        q: np.ndarray,
        frames: BodyFrames,
        *,
        F_AS: np.ndarray | None = None,
        k_AS: np.ndarray | None = None,
        q_n: np.ndarray | None = None,
        qd_n: np.ndarray | None = None,
        h_v: float | None = None,
        alpha: float = 1.0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Residual [N, N m] (35,) and diagnostics at state q.

        q_dot = (1 + alpha) (q - q_n) / h_v - alpha qd_n with step h_v [s]; alpha = 1 is the
        paper's eq. (12), alpha = 0 backward differences; q_dot = 0 when h_v is None.
        """
        q = np.asarray(q, dtype=float)
        qn, qdn, ih = self._rates(q, q_n, qd_n, h_v, alpha)
        R = np.empty(NQ)
        diag = np.empty(NDIAG)
        residual_kernel(q, qn, qdn, ih, *self._args(frames, F_AS, k_AS), R, diag)
        return R, diag

    def jacobian(self, q: np.ndarray, frames: BodyFrames, **kw: Any) -> np.ndarray:
        """dR/dq (35, 35) by central differences inside the compiled kernel (same keywords as
        :meth:`residual`)."""
        q = np.asarray(q, dtype=float)
        qn, qdn, ih = self._rates(q, kw.get("q_n"), kw.get("qd_n"), kw.get("h_v"),
                                  kw.get("alpha", 1.0))
        J = np.empty((NQ, NQ))
        jacobian_kernel(q, qn, qdn, ih, *self._args(frames, kw.get("F_AS"), kw.get("k_AS")),
                        _FD_STEP, J)
        return J

    @staticmethod
    def _rates(q, q_n, qd_n, h_v, alpha):
        # the kernel forms q_dot = 2 inv_h (q - q_n) - qd_n
        if h_v is None:
            return q.copy(), np.zeros(NQ), 0.0
        qdn = np.zeros(NQ) if qd_n is None else alpha * np.asarray(qd_n, dtype=float)
        return np.asarray(q_n, dtype=float), qdn, 0.5 * (1.0 + alpha) / h_v

    def spring_and_lever(self, q: np.ndarray, frames: BodyFrames) -> tuple[np.ndarray, np.ndarray]:
        """Air-spring deflections d_A [m] (+ compression) and geometric levelling-valve lever
        angles theta_L [rad] of springs/valves 1..4 at state q (see kinematics.py)."""
        d_A = np.empty(4)
        theta = np.empty(4)
        suspension_kinematics(np.asarray(q, dtype=float), frames.O, frames.A, self.arrays.body,
                              self._sg, self._lg, d_A, theta)
        return d_A, theta

    def poses(self, q: np.ndarray, frames: BodyFrames) -> tuple[np.ndarray, np.ndarray]:
        """Global CoG positions (7, 3) [m] and rotation matrices (7, 3, 3) of carbody, bogies
        1-2 and wheelsets 1-4 at state q."""
        Rg = np.empty((7, 3))
        Ab = np.empty((7, 3, 3))
        body_poses(np.asarray(q, dtype=float), frames.O, frames.A, self.arrays.body, Rg, Ab)
        return Rg, Ab

    def solve_full(self, frames: BodyFrames, q0: np.ndarray, *, tol_f: float,
                   tol_x: np.ndarray, max_step: np.ndarray | None = None, max_iter: int = 40,
                   accept_f: float = -1.0, pidx: np.ndarray | None = None, scale: float = 0.0,
                   F_y: float = 0.0, F_AS=None, k_AS=None, q_n=None, qd_n=None,
                   h_v: float | None = None, alpha: float = 1.0, stall: int = 0,
                   J: np.ndarray | None = None, reuse: bool = False) -> NewtonResult:
        """Compiled :func:`solver.numerics.newton.newton` from q0 (see
        :func:`full_newton_kernel`, also for ``stall``): a fresh Jacobian, or with ``reuse``
        the one in ``J`` (NQ, NQ), which then holds the last Jacobian on return; returns the
        NewtonResult (J None), raises nothing."""
        x = np.array(q0, dtype=float)
        qn, qdn, ih = self._rates(x, q_n, qd_n, h_v, alpha)
        info = np.zeros(7)
        ms = np.full(NQ, np.inf) if max_step is None else max_step
        tx = (np.full(NQ, float(tol_x)) if np.ndim(tol_x) == 0
              else np.broadcast_to(np.asarray(tol_x, dtype=float), (NQ,)).copy())
        pi = np.zeros(0, np.int64) if pidx is None else np.asarray(pidx, np.int64)
        if J is None:
            J, reuse = np.empty((NQ, NQ)), False
        try:
            full_newton_kernel(x, qn, qdn, ih, *self._args(frames, F_AS, k_AS)[:16], _FD_STEP,
                               float(tol_f), tx, ms, int(max_iter), 0.25, 10, pi, float(scale),
                               float(F_y), float(accept_f), int(stall), info, J,
                               bool(reuse))
        except np.linalg.LinAlgError:  # exactly singular Jacobian
            return NewtonResult(x, False, int(info[1]), int(info[2]), float(info[3]),
                                int(info[4]), None, NEWTON_MESSAGES[1])
        msg = NEWTON_MESSAGES[int(info[6])]
        if info[5] == 1.0:
            msg = f"accepted at |R| = {info[3]:.2g} (table kink)"
        return NewtonResult(x, bool(info[0] == 1.0), int(info[1]), int(info[2]), float(info[3]),
                            int(info[4]), None, msg)

    def initial_state(self) -> np.ndarray:
        """A start state with all wheels in contact (wheelsets 0.1 mm into the rails)."""
        q = np.zeros(NQ)
        for k in range(7):
            q[5 * k + 1] = self.z_rigid0 - 1e-4
        return q

    def solve(
        self,
        frames: BodyFrames,
        q0: np.ndarray,
        *,
        J0: np.ndarray | None = None,
        tol_f: float = 1e-5,
        tol_x: float | np.ndarray | None = None,
        max_iter: int = 40,
        where: str = "",
        **kw: Any,
    ) -> tuple[np.ndarray, NewtonResult]:
        """Newton solve of the residual from q0; raises ConvergenceError naming ``where``
        (s, t) and the worst equation when it fails."""
        fun = lambda x: self.residual(x, frames, **kw)[0]
        jac = lambda x: self.jacobian(x, frames, **kw)
        tx = _TOL_X if tol_x is None else _TOL_X * (np.asarray(tol_x) / 1e-8)
        res = newton(fun, jac, q0, tol_f=tol_f, tol_x=tx, max_iter=max_iter, J0=J0,
                     max_step=_MAX_STEP)
        if not res.converged and res.residual_norm <= ACCEPT_F and np.all(np.isfinite(res.x)):
            # Newton stalls at kinks of the linearly interpolated contact tables with a tiny
            # residual left; accept it (flagged in the message)
            res.converged = True
            res.message = f"accepted at |R| = {res.residual_norm:.2g} (table kink)"
        if not res.converged:
            raise ConvergenceError(
                f"quasi-static solve did not converge{(' at ' + where) if where else ''} after "
                f"{res.iterations} iterations ({res.message}); worst equation "
                f"'{EQUATIONS[res.worst]}' with |R| = {res.residual_norm:.3g}"
            )
        return res.x, res


# -- results ------------------------------------------------------------------------------------
def state_channels(q: np.ndarray, diag: np.ndarray, frames: BodyFrames) -> dict[str, float]:
    """Channel values (names from solver.variables) of one solved state."""
    ch = channels_from_arrays(np.asarray(q)[None, :], np.asarray(diag)[None, :])
    out = {k: float(v[0]) for k, v in ch.items()}
    out["v"] = float(frames.V)
    out["track.kappa"] = float(frames.kappa[0])
    return out


def patch_counts(diag: np.ndarray) -> np.ndarray:
    """Active contact patches per wheel, shape (4, 2) [axle, side 0 left / 1 right]."""
    return np.array([[int(diag[DW * (2 * j + s) + D_NP]) for s in range(2)] for j in range(4)])


def patch_forces(diag: np.ndarray) -> np.ndarray:
    """Normal force per patch, shape (4, 2, 2) [axle, side, tread/flange] [N]."""
    return np.array([[[diag[DW * (2 * j + s) + D_N0 + p] for p in range(2)] for s in range(2)]
                     for j in range(4)])


def contact_angles(diag: np.ndarray) -> np.ndarray:
    """Largest contact angle in contact per wheel, shape (4, 2) [rad] (0 when lifted)."""
    return np.array([[diag[DW * (2 * j + s) + D_GMAX] for s in range(2)] for j in range(4)])


def nadal_limit(gamma: float | np.ndarray, mu: float) -> float | np.ndarray:
    """Nadal's limit (tan gamma - mu) / (1 + mu tan gamma) [-] for contact angle gamma [rad]
    and friction coefficient mu [-]."""
    tg = np.tan(gamma)
    return (tg - mu) / (1.0 + mu * tg)


@dataclass
class SteadyResult:
    """A solved steady state: q (35,), channels (name -> value), patches (4, 2), frames."""

    q: np.ndarray
    channels: dict[str, float]
    patches: np.ndarray
    patch_N: np.ndarray
    gamma_max: np.ndarray
    frames: BodyFrames
    newton: NewtonResult
    residual: np.ndarray
    info: dict[str, float] = field(default_factory=dict)

    def __getitem__(self, name: str) -> float:
        return self.channels[name]


def _result(model: QuasiStaticModel, q: np.ndarray, fr: BodyFrames, res: NewtonResult,
            **kw: Any) -> SteadyResult:
    R, diag = model.residual(q, fr, **kw)
    ch = state_channels(q, diag, fr)
    _, theta = model.spring_and_lever(q, fr)
    for j in range(4):
        ch[f"lv{j + 1}.theta"] = float(theta[j])
    return SteadyResult(q=q, channels=ch, patches=patch_counts(diag),
                        patch_N=patch_forces(diag), gamma_max=contact_angles(diag), frames=fr,
                        newton=res, residual=R)


def cant_angle(radius: float, cant: float, G_c: float) -> float:
    """Signed cant angle phi_t [rad] for radius [m] (+ left, inf straight) and cant [m] >= 0."""
    if not 0.0 <= cant < G_c:
        raise ParameterError("cant", "", f"cant {cant:g} m out of range (allowed: 0 <= x < {G_c:g})")
    sign = -1.0 if radius < 0 else 1.0
    return sign * math.asin(cant / G_c)


def static_equilibrium(model: QuasiStaticModel, V: float = 0.0, **kw: Any) -> SteadyResult:
    """Equilibrium on straight level track at speed V [m/s] (fixed air-spring forces)."""
    return steady_curving(model, math.inf, 0.0, V, **kw)


def steady_curving(
    model: QuasiStaticModel,
    radius: float,
    cant: float,
    V: float,
    *,
    q0: np.ndarray | None = None,
    F_AS: np.ndarray | None = None,
    k_AS: np.ndarray | None = None,
    steps: int = 4,
) -> SteadyResult:
    """Steady curving on a circular curve: radius [m] (+ left, inf straight), cant [m], V [m/s].

    Tries a direct Newton solve from q0 (default: static state); if that fails, continues in
    curvature and cant from the straight track with adaptive steps (first step 1/steps).
    """
    if not (math.isinf(radius) or abs(radius) >= 10.0):
        raise ParameterError("radius", "", f"{radius:g} m out of range (allowed: |x| >= 10 [m])")
    if V < 0 or V > 120.0:
        raise ParameterError("speed", "", f"{V:g} m/s out of range (allowed: 0 <= x <= 120 [m/s])")
    kappa = 0.0 if math.isinf(radius) else 1.0 / radius
    phi = cant_angle(radius, cant, model.params.G_c)
    x_off = model.arrays.x_off
    kw = {"F_AS": F_AS, "k_AS": k_AS}
    where = f"R = {radius:g} m, cant = {cant:g} m, V = {V:g} m/s"
    if q0 is None:
        q0 = model.initial_state()
    fr = circular_frames(x_off, kappa, phi, V)
    try:
        q, res = model.solve(fr, q0, where=where, **kw)
        return _result(model, q, fr, res, **kw)
    except ConvergenceError:
        if kappa == 0.0 and phi == 0.0:  # the static problem itself: nothing to continue from
            raise
    # adaptive continuation in curvature and cant from the straight track
    q = static_equilibrium(model, V, F_AS=F_AS, k_AS=k_AS).q if steps >= 0 else q0
    lam, dlam, J = 0.0, 1.0 / max(steps, 4), None
    while lam < 1.0:
        step = min(dlam, 1.0 - lam)
        f = circular_frames(x_off, (lam + step) * kappa, (lam + step) * phi, V)
        try:
            q_new, res = model.solve(f, q, J0=J, where=where, max_iter=60, **kw)
        except ConvergenceError:
            dlam = 0.5 * step
            J = None
            if dlam < 1.0 / 64:
                return _pseudo_transient(model, x_off, kappa, phi, V, lam, q, where, kw)
            continue
        q, J, lam = q_new, res.J, lam + step
        dlam = min(1.5 * step, 0.25)
    return _result(model, q, fr, res, **kw)


def _pseudo_transient(model: QuasiStaticModel, x_off: np.ndarray, kappa: float, phi: float,
                      V: float, lam0: float, q: np.ndarray, where: str, kw: dict
                      ) -> SteadyResult:
    """Steady state by marching in pseudo-time (backward differences, creep damping) while
    curvature and cant ramp from lam0 to their final values, then holding them until the
    state is stationary; a last Newton solve with q_dot = 0 polishes it. Used when plain
    continuation fails (e.g. on steep parts of a contact table near the flange)."""
    h_v = 0.05  # [s] pseudo-time step
    stepper = QuasiStaticStepper(model, q, alpha=0.0, tol_f=0.01)

    def advance(la: float, lb: float, depth: int) -> None:
        f = circular_frames(x_off, lb * kappa, lb * phi, V)
        saved = (stepper.q.copy(), stepper.qd.copy())
        try:
            stepper.step(f, h_v * (lb - la) / dl, where=where, **kw)
        except ConvergenceError:
            if depth >= 8:
                raise
            stepper.q, stepper.qd = saved
            advance(la, 0.5 * (la + lb), depth + 1)
            advance(0.5 * (la + lb), lb, depth + 1)

    n = max(int(math.ceil((1.0 - lam0) * 400)), 1)
    dl = (1.0 - lam0) / n
    for i in range(n):
        advance(lam0 + i * dl, lam0 + (i + 1) * dl, 0)
    fr = circular_frames(x_off, kappa, phi, V)
    for _ in range(400):
        q_old = stepper.q.copy()
        stepper.step(fr, h_v, where=where, **kw)
        if np.max(np.abs(stepper.q - q_old) / _TOL_X) < 1.0:
            break
    try:
        q, res = model.solve(fr, stepper.q, where=where, max_iter=20, **kw)
    except ConvergenceError:
        R, _ = model.residual(stepper.q, fr, **kw)
        nr = float(np.max(np.abs(R)))
        if nr > 0.05:  # [N, N m] as the marching tolerance (kinks of the contact tables)
            raise
        q = stepper.q
        res = NewtonResult(q, True, 0, 0, nr, int(np.argmax(np.abs(R))), None,
                           "stationary state of the pseudo-time march")
    return _result(model, q, fr, res, **kw)


# marching lives in march.py; its names stay importable from here
from .march import QuasiStaticStepper, RouteResult, channels_from_arrays, march_route  # noqa: E402
