"""Compiled per-point track evaluation on the per-element table of :class:`solver.track.Track`.

One column of the table per element, one row per quantity (``ROWS`` below); a point finds its
element by bisection on the element starts, so every query costs O(log n) in the number of
elements n and no Python loop runs per element or per point. The arithmetic is the one of the
element laws in :mod:`solver.track` (straight lines and circular arcs in closed form, clothoids
by composite 12-point Gauss-Legendre quadrature of (cos psi, sin psi)).

Symbols
-------
=======  ================================================================  =====
symbol   meaning                                                           unit
=======  ================================================================  =====
s        arc length along the centre line                                  m
u        distance into the element, s - s0                                 m
s0, L    start and length of an element                                    m
kappa    curvature kappa0 + dkappa u / L (+ left)                          1/m
C        signed cant C0 + dC u / L                                         m
phi_t    cant angle asin(C / G_c)                                          rad
psi_t    heading psi0 + kappa0 u + psi2 u^2                                rad
psi2     heading coefficient (kappa1 - kappa0) / (2 L)                     1/m^2
x0, y0   global position of the element start                              m
G_c      distance between the rail contact lines                           m
=======  ================================================================  =====
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["ROWS", "body_frames", "frame_points"]

# rows of the element table (Track._tab), in this order
ROWS = (
    "s0",  # element start [m]
    "L",  # element length [m]
    "k0",  # curvature at the start [1/m]
    "dkap",  # curvature change over the element [1/m]
    "c0",  # signed cant at the start [m]
    "dcant",  # cant change over the element [m]
    "psi0",  # heading at the start [rad]
    "psi2",  # heading coefficient of u^2 [1/m^2]
    "cos0",  # cos psi0 [-]
    "sin0",  # sin psi0 [-]
    "x0",  # global x of the start [m]
    "y0",  # global y of the start [m]
    "geo",  # centre-line shape: 0 straight, 1 circular arc, 2 clothoid
    "dk",  # clothoid curvature rate (kappa1 - kappa0) / L [1/m^2]
    "n_pan",  # Gauss-Legendre panels of a clothoid (0 otherwise)
)
S0, LEN, K0, DKAP, C0, DCANT, PSI0, PSI2, COS0, SIN0, X0, Y0, GEO, DK, NPAN = range(len(ROWS))

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)


@njit(cache=True)
def _bisect_right(a: np.ndarray, n: int, x: float) -> int:
    """Number of a[0 .. n-1] <= x for ascending a (Python's ``bisect_right``)."""
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True)
def _element(tab: np.ndarray, s: float) -> int:
    """Element index k with s0[k] <= s < s0[k+1] for s in [0, length] (the last at the end)."""
    i = _bisect_right(tab[S0], tab.shape[1], s) - 1
    return 0 if i < 0 else i


@njit(cache=True)
def _local_xy(tab: np.ndarray, i: int, u: float) -> tuple[float, float]:
    """Position (dx, dy) [m] u [m] into element i, in the element's start frame."""
    geo = tab[GEO, i]
    k0 = tab[K0, i]
    if geo == 0.0:
        return u, 0.0
    if geo == 1.0:
        return math.sin(k0 * u) / k0, (1.0 - math.cos(k0 * u)) / k0
    # clothoid psi = k0 w + dk w^2 / 2: composite 12-point Gauss-Legendre in n_pan panels
    dk = tab[DK, i]
    n_pan = int(tab[NPAN, i])
    x = 0.0
    y = 0.0
    for p in range(n_pan):
        a = u * p / n_pan
        b = u * (p + 1) / n_pan
        half = 0.5 * (b - a)
        mid = 0.5 * (a + b)
        cx = 0.0
        cy = 0.0
        for q in range(12):
            w = mid + half * _GL_X[q]
            psi = k0 * w + 0.5 * dk * (w * w)
            cx += math.cos(psi) * _GL_W[q]
            cy += math.sin(psi) * _GL_W[q]
        x += half * cx
        y += half * cy
    return x, y


@njit(cache=True)
def _point(tab: np.ndarray, G_c: float, s: float, O: np.ndarray, A: np.ndarray,
           kap: np.ndarray, phi: np.ndarray, j: int) -> None:
    """Frame at s [m] (in [0, length]) into row j of O (n, 3) [m], A (n, 3, 3), kap [1/m],
    phi [rad]."""
    i = _element(tab, s)
    u = s - tab[S0, i]
    k0 = tab[K0, i]
    f = u / tab[LEN, i]
    kap[j] = k0 + tab[DKAP, i] * f
    ph = math.asin((tab[C0, i] + tab[DCANT, i] * f) / G_c)
    phi[j] = ph
    psi = tab[PSI0, i] + k0 * u + tab[PSI2, i] * (u * u)
    dx, dy = _local_xy(tab, i, u)
    c, sn = tab[COS0, i], tab[SIN0, i]
    O[j, 0] = tab[X0, i] + c * dx - sn * dy
    O[j, 1] = tab[Y0, i] + sn * dx + c * dy
    O[j, 2] = 0.0
    cp, sp = math.cos(psi), math.sin(psi)
    cf, sf = math.cos(ph), math.sin(ph)
    A[j, 0, 0], A[j, 0, 1], A[j, 0, 2] = cp, -sp * cf, -sp * sf
    A[j, 1, 0], A[j, 1, 1], A[j, 1, 2] = sp, cp * cf, cp * sf
    A[j, 2, 0], A[j, 2, 1], A[j, 2, 2] = 0.0, -sf, cf


@njit(cache=True)
def frame_points(s: np.ndarray, tab: np.ndarray, G_c: float, length: float, O: np.ndarray,
                 A: np.ndarray, kap: np.ndarray, phi: np.ndarray) -> bool:
    """Frames at the arc lengths s (n,) [m], clipped to [0, length] [m], into origin O (n, 3)
    [m], rotation A (n, 3, 3) (columns = frame axes, R = Rz(psi_t) Rx(-phi_t)), kap (n,)
    [1/m] and phi (n,) [rad]; False (nothing evaluated) if any s is not finite."""
    n = s.shape[0]
    for j in range(n):
        if not math.isfinite(s[j]):
            return False
    for j in range(n):
        sj = min(max(s[j], 0.0), length)
        _point(tab, G_c, sj, O, A, kap, phi, j)
    return True


@njit(cache=True)
def body_frames(s_c: float, x_off: np.ndarray, tab: np.ndarray, G_c: float, length: float,
                O: np.ndarray, A: np.ndarray, kap: np.ndarray, phi: np.ndarray,
                s: np.ndarray) -> bool:
    """Frames of bodies at s = s_c + x_off (n,) [m] into O, A, kap, phi (as
    :func:`frame_points`) and s (n,) [m]; beyond the route ends a frame continues straight
    along the end tangent. False (frames not evaluated) if any s is not finite."""
    n = x_off.shape[0]
    for j in range(n):
        s[j] = s_c + x_off[j]
    if not frame_points(s, tab, G_c, length, O, A, kap, phi):
        return False
    for j in range(n):
        d = s[j] - min(max(s[j], 0.0), length)  # 0 on the route
        for a in range(3):
            O[j, a] = O[j, a] + A[j, a, 0] * d
    return True


# rows of the speed table (Track._speed_tab), one column per element
SPEED_ROWS = ("s0", "L", "V", "up", "lr_up", "v_prev", "dn", "dn_from", "v_next", "lr_dn",
              "transition")
_P_S0, _P_L, _P_V, _P_UP, _P_LRUP, _P_VPREV, _P_DN, _P_DNFROM, _P_VNEXT, _P_LRDN, _P_TR = range(11)


@njit(cache=True)
def speed_at(s: float, sp: np.ndarray, length: float, V_const: float) -> float:
    """Speed V(s) [m/s] of :meth:`solver.track.Track.speed` (scalar s [m]): the element's set
    speed with its linear ramps, from the speed table ``sp``; V_const [m/s] if not nan (one
    speed everywhere)."""
    if V_const == V_const:
        return V_const
    n = sp.shape[1]
    sc = 0.0 if s < 0.0 else (length if s > length else s)
    i = _bisect_right(sp[_P_S0], n, sc) - 1
    if sc >= length:  # the end of the route belongs to the last element
        i = n - 1
    i = 0 if i < 0 else (n - 1 if i > n - 1 else i)
    u = sc - sp[_P_S0, i]
    v = V_i = sp[_P_V, i]
    if sp[_P_UP, i] != 0.0 and u < sp[_P_LRUP, i]:
        va = sp[_P_VPREV, i]
        v = va + (V_i - va) * u / sp[_P_LRUP, i]
    if sp[_P_DN, i] != 0.0 and u > sp[_P_DNFROM, i]:
        vb = sp[_P_VNEXT, i]
        v = vb + (V_i - vb) * (sp[_P_L, i] - u) / sp[_P_LRDN, i]
    return v


@njit(cache=True)
def step_zone(s: np.ndarray, sp: np.ndarray, length: float, margin: float) -> bool:
    """:meth:`solver.track.Track.step_zone`: True if any s [m] lies on a transition or closer
    than ``margin`` [m] to an inner element boundary."""
    n = sp.shape[1]
    s0 = sp[_P_S0]
    for k in range(s.shape[0]):
        si = s[k]
        # bisect_right over the n element starts and the route end
        j = _bisect_right(s0, n, si)
        if j == n and si >= length:
            j = n + 1
        if sp[_P_TR, 0 if j < 1 else (n - 1 if j > n else j - 1)] != 0.0:
            return True
        lo = j - 1 if j - 1 < n - 1 else n - 1
        if lo >= 1 and abs(s0[lo] - si) < margin:
            return True
        hi = j if j > 1 else 1
        if hi <= n - 1 and abs(s0[hi] - si) < margin:
            return True
    return False
