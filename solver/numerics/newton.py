"""Damped Newton-Raphson with a reusable Jacobian (modified Newton), no physics in here.

The Jacobian is factorised once and reused while the residual keeps falling fast; it is
refreshed when the contraction is slow (||R_new|| > refresh * ||R||) or a step fails. Failed
steps are halved (descent of the Euclidean norm of R); when even a fresh Newton direction gives
no descent, Levenberg-Marquardt steps with growing damping are tried. Convergence needs both
max |R_i| <= tol_f and max |dx_i| / tol_x_i <= 1.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lu_factor, lu_solve

__all__ = ["NewtonResult", "newton"]


@dataclass
class NewtonResult:
    """Outcome of :func:`newton`: solution, flag, counts, final residual and its worst entry."""

    x: np.ndarray
    converged: bool
    iterations: int
    jacobians: int
    residual_norm: float
    worst: int
    J: np.ndarray | None
    message: str = ""


def newton(
    fun: Callable[[np.ndarray], np.ndarray],
    jac: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    *,
    tol_f: float,
    tol_x: float | np.ndarray,
    max_iter: int = 30,
    J0: np.ndarray | None = None,
    refresh: float = 0.25,
    max_halvings: int = 10,
    max_step: float | np.ndarray | None = None,
) -> NewtonResult:
    """Solve fun(x) = 0 from x0.

    Parameters
    ----------
    fun, jac : callables
        Residual (n,) and Jacobian (n, n) at x.
    x0 : ndarray
        Start value (not modified).
    tol_f : float
        Residual tolerance on max |R_i| [units of R].
    tol_x : float or ndarray
        Step tolerance per component [units of x].
    max_iter : int
        Maximum number of Newton iterations.
    J0 : ndarray, optional
        A Jacobian to start with (reused from a previous solve); refreshed when needed.
    refresh : float
        Contraction ratio above which a stale Jacobian is recomputed [-].
    max_halvings : int
        Step halvings tried before a step is declared failed.
    max_step : float or ndarray, optional
        Largest change per component in one iteration [units of x]; longer Newton steps are
        scaled down as a whole (keeps iterates out of flat saturated regions).
    """
    x = np.array(x0, dtype=float)
    tx = np.broadcast_to(np.asarray(tol_x, dtype=float), x.shape)
    r = fun(x)
    nj = 0
    if J0 is None:
        J = jac(x)
        nj += 1
        fresh = True
    else:
        J = J0
        fresh = False
    lu = lu_factor(J, check_finite=False)
    nr = float(np.max(np.abs(r)))
    for it in range(1, max_iter + 1):
        dx = -lu_solve(lu, r, check_finite=False)
        if not np.all(np.isfinite(dx)):
            return NewtonResult(x, False, it, nj, nr, int(np.argmax(np.abs(r))), J,
                                "singular Jacobian")
        if nr <= tol_f and np.max(np.abs(dx) / tx) <= 1.0:
            x = x + dx
            r = fun(x)
            nr = float(np.max(np.abs(r)))
            return NewtonResult(x, True, it, nj, nr, int(np.argmax(np.abs(r))), J)
        lam = 1.0
        if max_step is not None:
            over = float(np.max(np.abs(dx) / max_step))
            if over > 1.0:
                lam = 1.0 / over
        ok = False
        n2 = float(np.linalg.norm(r))
        for _ in range(max_halvings + 1):
            xn = x + lam * dx
            rn = fun(xn)
            nn = float(np.linalg.norm(rn))
            if np.isfinite(nn) and nn < n2:
                ok = True
                break
            lam *= 0.5
        if not ok:
            if not fresh:
                J = jac(x)
                nj += 1
                fresh = True
                lu = lu_factor(J, check_finite=False)
                continue
            # Levenberg-Marquardt fallback: (J^T J + mu D) dx = -J^T R, D = diag(J^T J)
            JtJ = J.T @ J
            D = np.diag(np.maximum(np.diag(JtJ), 1e-300))
            g_ = J.T @ r
            n2 = float(np.linalg.norm(r))
            for mu in (1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3, 1e4):
                dx = -np.linalg.solve(JtJ + mu * D, g_)
                xn = x + dx
                rn = fun(xn)
                if np.all(np.isfinite(rn)) and float(np.linalg.norm(rn)) < n2:
                    ok = True
                    break
            if not ok:
                return NewtonResult(x, False, it, nj, nr, int(np.argmax(np.abs(r))), J,
                                    "no descent along the Newton direction")
            x, r = xn, rn
            nr = float(np.max(np.abs(r)))
            J = jac(x)
            nj += 1
            lu = lu_factor(J, check_finite=False)
            continue
        nn = float(np.linalg.norm(rn))
        slow = nn > refresh * n2
        x, r = xn, rn
        nr = float(np.max(np.abs(r)))
        if (slow and not fresh) or lam < 1.0:
            J = jac(x)
            nj += 1
            fresh = True
            lu = lu_factor(J, check_finite=False)
        else:
            fresh = False
    return NewtonResult(x, False, max_iter, nj, nr, int(np.argmax(np.abs(r))), J,
                        "iteration limit reached")
