"""Track alignment: tangents, clothoid transitions and circular curves, cant and speed along s.

A route is a sequence of elements. Curvature is constant on tangents (0) and circular curves
(1/R) and linear in s on transitions (clothoids); cant is constant on tangents and curves and
ramps linearly along transitions, so curvature, cant and heading are continuous everywhere.

Sign conventions (README "Conventions"): x forward, y left, z up. Curvature and radius are
positive for left-hand curves. Cant is stored *signed* with the curve: the file gives the cant
magnitude C >= 0 of a curve (superelevation of its outer rail); inside the solver
``Track.cant(s)`` carries the sign of the curvature, so a left-hand curve (outer rail = right
rail raised) has C > 0 and cant angle phi_t > 0. The track frame at s is the horizontal
heading frame rolled about its x axis by -phi_t: a positive cant angle lowers the left side.
With these signs the quasi-static balance of a body of mass m reads
F_y = m (V^2 kappa cos phi_t - g sin phi_t) for either curve direction.

Symbols
-------
=============  =============================================================  =====
symbol         meaning                                                        unit
=============  =============================================================  =====
s              arc length along the centre line                               m
kappa          curvature, + left                                              1/m
R              radius 1/kappa (signed)                                        m
C              cant (signed like kappa), superelevation of the outer rail     m
G_c            distance between the rail contact lines                        m
phi_t          cant angle asin(C / G_c) (signed like kappa)                   rad
psi_t          heading of the centre line (angle of the tangent from global x) rad
x, y           global position of the centre line                             m
V              vehicle speed                                                  m/s
C_eq           equilibrium cant G_c V^2 kappa / g                             m
D              cant deficiency C_eq - C (negative: cant excess)               m
=============  =============================================================  =====

Limits checked by the loader: |R| >= 50 m; 0 <= C <= min(0.2 m, C_lim(G_c)) with the
gauge-based limit C_lim = 0.2 m * G_c / 1.5 m (the same cant angle, 7.66 deg, as 200 mm on
standard gauge); positive lengths; 0.6 m <= gauge <= 1.7 m; 0 < speed <= 400 km/h.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import track_kernel as tk
from .constants import g

R_MIN = 50.0  # [m] smallest radius accepted
CANT_MAX = 0.2  # [m] largest cant accepted on any gauge
CANT_ANGLE_MAX = math.asin(0.2 / 1.5)  # [rad] gauge-based limit (200 mm on 1500 mm)
GAUGE_RANGE = (0.6, 1.7)  # [m]
SPEED_MAX_KMH = 400.0
ELEMENT_TYPES = ("tangent", "transition", "curve")
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)


def track_rotation(psi: Any, phi: Any) -> np.ndarray:
    """Track-frame rotation R = Rz(psi_t) Rx(-phi_t), shape (..., 3, 3), for heading psi_t [rad]
    and cant angle phi_t [rad]; columns are the frame's x, y, z axes in global coordinates."""
    psi, phi = np.asarray(psi, dtype=float), np.asarray(phi, dtype=float)
    if psi.shape != phi.shape:
        psi, phi = np.broadcast_arrays(psi, phi)
    cp, sp = np.cos(psi), np.sin(psi)
    cf, sf = np.cos(phi), np.sin(phi)
    R = np.zeros(psi.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = cp, -sp * cf, -sp * sf
    R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = sp, cp * cf, cp * sf
    R[..., 2, 1], R[..., 2, 2] = -sf, cf
    return R


def default_contact_distance(gauge: float) -> float:
    """Distance between the rail contact lines G_c [m] for a track gauge [m].

    1.500 m for standard gauge (1.435 m), otherwise gauge + 0.053 m (1.120 m for 1.067 m).
    """
    if abs(gauge - 1.435) < 1e-9:
        return 1.5
    return gauge + 0.053


def cant_limit(G_c: float) -> float:
    """Largest cant accepted [m] for a contact-line distance G_c [m]."""
    return min(CANT_MAX, G_c * math.sin(CANT_ANGLE_MAX))


@dataclass(frozen=True)
class Element:
    """One track element with its start and end values (transitions ramp linearly).

    Parameters
    ----------
    kind : str
        ``"tangent"``, ``"transition"`` or ``"curve"``.
    length : float
        Element length [m].
    kappa0, kappa1 : float
        Curvature at start and end [1/m] (+ left).
    C0, C1 : float
        Signed cant at start and end [m].
    V : float
        Set speed on the element [m/s].
    """

    kind: str
    length: float
    kappa0: float
    kappa1: float
    C0: float
    C1: float
    V: float


@dataclass
class Track:
    """A route: elements laid end to end from the global origin heading along +x.

    Parameters
    ----------
    elements : list of Element
        The route in order.
    gauge : float
        Track gauge [m].
    contact_distance : float
        Distance between the rail contact lines G_c [m].
    speed_ramp : float
        Length [m] over which the speed changes between elements of different set speed; the
        ramp lies in the faster element, next to the boundary, so a slower element (a curve)
        is run at its own speed throughout.
    name : str
        Label for tables and figures.
    source : str
        File it was read from ('' if built in code).

    Notes
    -----
    All per-element laws (start positions, curvature and cant ramps, speed ramps, heading and
    position at the element starts) are tabulated once at construction; a query finds its
    element by bisection on the start positions, so its cost does not grow with the route.
    Frames (``frame``, ``frame_data``, ``position``, ``body_frames``) run one compiled kernel
    (:mod:`solver.track_kernel`) on a table of these laws, with no Python loop over points or
    elements; scalar ``s`` (a Python or numpy float) takes a pure-Python path for ``speed``,
    ``curvature``, ``cant`` and ``element_index``. ``elements`` must not be changed in place
    after construction (build a new Track instead).
    """

    elements: list[Element]
    gauge: float
    contact_distance: float
    speed_ramp: float = 100.0
    name: str = ""
    source: str = ""
    _s0: np.ndarray = field(init=False, repr=False)
    _psi0: np.ndarray = field(init=False, repr=False)
    _xy0: np.ndarray = field(init=False, repr=False)
    _V_const: float | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        els = self.elements
        L = np.array([e.length for e in els], dtype=float)
        self._s0 = np.concatenate([[0.0], np.cumsum(L)])
        speeds = {e.V for e in els}
        self._V_const = float(speeds.pop()) if len(speeds) == 1 else None
        n = len(els)
        # Per-element tables (arrays for vector queries, lists for scalar ones).
        k0 = np.array([e.kappa0 for e in els], dtype=float)
        k1 = np.array([e.kappa1 for e in els], dtype=float)
        c0 = np.array([e.C0 for e in els], dtype=float)
        c1 = np.array([e.C1 for e in els], dtype=float)
        V = np.array([e.V for e in els], dtype=float)
        self._L, self._k0, self._c0, self._V = L, k0, c0, V
        self._dkap = k1 - k0  # kappa = k0 + dkap (u / L)
        self._dcant = c1 - c0  # C = c0 + dcant (u / L)
        self._psi2 = 0.5 * (k1 - k0) / L  # psi = psi0 + k0 u + psi2 u^2
        # Centre-line shape per element (as decided in _local_xy): 0 straight, 1 arc, 2 clothoid.
        self._geo = np.array([
            0 if (e.kappa1 - e.kappa0) / e.length == 0.0 and e.kappa0 == 0.0
            else 1 if (e.kappa1 - e.kappa0) / e.length == 0.0 else 2 for e in els
        ], dtype=np.int8)
        self._n_pan = [0] * n  # Gauss-Legendre panels of each clothoid (see _local_xy)
        for j, e in enumerate(els):
            if self._geo[j] == 2:
                dk = (e.kappa1 - e.kappa0) / e.length
                turn = abs(e.kappa0) * e.length + 0.5 * abs(dk) * e.length**2
                self._n_pan[j] = max(1, math.ceil(turn / 0.2), math.ceil(e.length / 200.0))
        self._transition = np.array([e.kind == "transition" for e in els], dtype=bool)
        # Speed ramps. Boundary k (between elements k and k+1) with V_k > V_k+1 ramps down at
        # the end of element k ("dn"); with V_k < V_k+1 it ramps up at the start of k+1 ("up").
        # A ramp is at most half its element long, so the two ramps of one element are apart.
        up = np.zeros(n, dtype=bool)
        dn = np.zeros(n, dtype=bool)
        lr_up = np.ones(n)
        lr_dn = np.ones(n)
        v_prev = V.copy()  # speed the up-ramp starts from (V of element k-1)
        v_next = V.copy()  # speed the down-ramp ends at (V of element k+1)
        for k in range(n - 1):
            va, vb = V[k], V[k + 1]
            if va > vb:
                dn[k], lr_dn[k], v_next[k] = True, min(self.speed_ramp, 0.5 * L[k]), vb
            elif va < vb:
                up[k + 1], lr_up[k + 1], v_prev[k + 1] = True, min(self.speed_ramp, 0.5 * L[k + 1]), va
        self._up, self._dn, self._lr_up, self._lr_dn = up, dn, lr_up, lr_dn
        self._v_prev, self._v_next = v_prev, v_next
        self._dn_from = L - lr_dn  # the down-ramp covers u > L - lr_dn
        # Python lists of the same values for the scalar path.
        self._s0_l = self._s0.tolist()
        self._L_l, self._k0_l, self._c0_l = L.tolist(), k0.tolist(), c0.tolist()
        self._dkap_l, self._dcant_l = self._dkap.tolist(), self._dcant.tolist()
        self._length = float(self._s0[-1])
        # Heading and position at the element starts.
        self._psi0 = np.zeros(n + 1)
        self._xy0 = np.zeros((n + 1, 2))
        for i, e in enumerate(els):
            u = np.array([e.length], dtype=float)
            dpsi = e.kappa0 * e.length + 0.5 * (e.kappa1 - e.kappa0) * e.length
            self._psi0[i + 1] = self._psi0[i] + dpsi
            dx, dy = self._local_xy(i, u)
            c, s_ = math.cos(self._psi0[i]), math.sin(self._psi0[i])
            self._xy0[i + 1] = self._xy0[i] + [c * dx[0] - s_ * dy[0], s_ * dx[0] + c * dy[0]]
        self._cos0 = np.array([math.cos(p) for p in self._psi0[:n]])
        self._sin0 = np.array([math.sin(p) for p in self._psi0[:n]])
        self._s0_in = self._s0[1:n].copy()  # inner boundaries: element = searchsorted(right)
        # The compiled kernels' table: one row per quantity (track_kernel.ROWS), one column
        # per element.
        rows = {
            "s0": self._s0[:n], "L": L, "k0": k0, "dkap": self._dkap, "c0": c0,
            "dcant": self._dcant, "psi0": self._psi0[:n], "psi2": self._psi2,
            "cos0": self._cos0, "sin0": self._sin0, "x0": self._xy0[:n, 0],
            "y0": self._xy0[:n, 1], "geo": self._geo,
            "dk": [(e.kappa1 - e.kappa0) / e.length for e in els], "n_pan": self._n_pan,
        }
        self._tab = np.ascontiguousarray([np.asarray(rows[r], dtype=float) for r in tk.ROWS])
        sp = {"s0": self._s0[:n], "L": L, "V": V, "up": up, "lr_up": lr_up, "v_prev": v_prev,
              "dn": dn, "dn_from": self._dn_from, "v_next": v_next, "lr_dn": lr_dn,
              "transition": self._transition}
        #: speed ramps and transitions for the compiled march (track_kernel.SPEED_ROWS)
        self._speed_tab = np.ascontiguousarray(
            [np.asarray(sp[r], dtype=float) for r in tk.SPEED_ROWS])

    # -- element lookup -----------------------------------------------------------------------
    @property
    def length(self) -> float:
        """Total route length [m]."""
        return self._length

    @property
    def boundaries(self) -> np.ndarray:
        """Arc lengths of the element boundaries [m], from 0 to ``length``."""
        return self._s0.copy()

    def _locate(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.asarray(s, dtype=float)
        if s.ndim == 0 or s.size > 64:
            if not np.isfinite(s).all():
                raise ValueError("s must be finite")
            sc = np.clip(s, 0.0, self._length)
        else:  # few points (the bodies of a vehicle): check the range in Python
            v = s.ravel().tolist()
            if not all(map(math.isfinite, v)):
                raise ValueError("s must be finite")
            inside = v and min(v) >= 0.0 and max(v) <= self._length
            sc = s if inside else np.clip(s, 0.0, self._length)  # clip keeps in-range values
        # element k holds s0[k] <= s < s0[k+1]; sc == length falls in the last element
        i = np.searchsorted(self._s0_in, sc, side="right")
        return s, i, sc - self._s0[i]

    def _locate1(self, s: float) -> tuple[int, float]:
        """Scalar ``_locate``: element index and distance into it (same values)."""
        if not math.isfinite(s):
            raise ValueError("s must be finite")
        L = self._length
        sc = 0.0 if s < 0.0 else (L if s > L else s)
        i = bisect_right(self._s0_l, sc) - 1
        n = len(self._L_l)
        i = 0 if i < 0 else (n - 1 if i > n - 1 else i)
        return i, sc - self._s0_l[i]

    def element_index(self, s: Any) -> Any:
        """Index of the element at arc length s [m] (0 before the start, the last one beyond
        the end); an int for a scalar s, else an integer array of the shape of s."""
        if isinstance(s, float) or type(s) is int:
            return self._locate1(float(s))[0]
        return self._locate(s)[1]

    def step_zone(self, s: Any, margin: float) -> bool:
        """True if any of the arc lengths s [m] (a sequence of floats, e.g. the body
        positions) lies on a transition or closer than ``margin`` [m] to an element boundary
        other than the two route ends: where the co-simulation takes its short step (the
        compiled :func:`solver.track_kernel.step_zone`, which the march calls too)."""
        return bool(tk.step_zone(np.asarray(s, dtype=float).ravel(), self._speed_tab,
                                 self._length, float(margin)))

    # -- along-track functions ----------------------------------------------------------------
    def curvature(self, s: Any) -> np.ndarray:
        """Curvature kappa(s) [1/m], + for left-hand curves. ``s`` [m], any shape."""
        if isinstance(s, float) or type(s) is int:
            i, u = self._locate1(float(s))
            return np.float64(self._k0_l[i] + self._dkap_l[i] * (u / self._L_l[i]))
        s, i, u = self._locate(s)
        return self._k0[i] + self._dkap[i] * (u / self._L[i])

    def cant(self, s: Any) -> np.ndarray:
        """Signed cant C(s) [m] (sign of the curvature; linear along transitions)."""
        if isinstance(s, float) or type(s) is int:
            i, u = self._locate1(float(s))
            return np.float64(self._c0_l[i] + self._dcant_l[i] * (u / self._L_l[i]))
        s, i, u = self._locate(s)
        return self._c0[i] + self._dcant[i] * (u / self._L[i])

    def cant_angle(self, s: Any) -> np.ndarray:
        """Cant angle phi_t(s) = asin(C / G_c) [rad], signed like the curvature."""
        return np.arcsin(self.cant(s) / self.contact_distance)

    def heading(self, s: Any) -> np.ndarray:
        """Heading psi_t(s) [rad] of the centre line, from global x, + counter-clockwise."""
        s, i, u = self._locate(s)
        return self._psi0[i] + self._k0[i] * u + self._psi2[i] * u**2

    def _local_xy(self, i: int, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position after running u [m] into element i, in the element's start frame (numpy;
        builds the element-start positions at construction, the queries run the same law in
        :func:`solver.track_kernel._local_xy`)."""
        e = self.elements[i]
        k0, dk = e.kappa0, (e.kappa1 - e.kappa0) / e.length
        if dk == 0.0:
            if k0 == 0.0:
                return u.copy(), np.zeros_like(u)
            return np.sin(k0 * u) / k0, (1.0 - np.cos(k0 * u)) / k0
        # Clothoid: integrate (cos psi, sin psi), psi = k0 u + dk u^2 / 2, by composite
        # 12-point Gauss-Legendre; panels keep the heading change per panel below 0.2 rad
        # (their number is set in __post_init__).
        n_pan = self._n_pan[i]
        x = np.zeros_like(u)
        y = np.zeros_like(u)
        for p in range(n_pan):
            a, b = u * p / n_pan, u * (p + 1) / n_pan
            half = 0.5 * (b - a)
            w = (0.5 * (a + b))[..., None] + half[..., None] * _GL_X
            psi = k0 * w + 0.5 * dk * w**2
            x += half * (np.cos(psi) @ _GL_W)
            y += half * (np.sin(psi) @ _GL_W)
        return x, y

    def _frames(self, s: Any) -> tuple[np.ndarray, ...]:
        """(origin (n, 3) [m], rotation (n, 3, 3), kappa (n,) [1/m], phi_t (n,) [rad]) at the
        arc lengths s [m] (any shape, flattened; clipped to the route)."""
        flat = np.ascontiguousarray(s, dtype=float).ravel()
        n = flat.size
        out = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty(n), np.empty(n)
        if not tk.frame_points(flat, self._tab, self.contact_distance, self._length, *out):
            raise ValueError("s must be finite")
        return out

    def position(self, s: Any) -> tuple[np.ndarray, np.ndarray]:
        """Global position (x, y) [m] of the centre line at arc length s [m]."""
        shape = np.shape(s)
        O = self._frames(s)[0]
        return O[:, 0].reshape(shape), O[:, 1].reshape(shape)

    def frame(self, s: Any) -> tuple[np.ndarray, np.ndarray]:
        """Track frame at s: origin [m] shape (..., 3) and rotation matrix shape (..., 3, 3).

        The columns of the rotation are the frame's x (forward), y (left) and z (up) axes in
        global coordinates: R = Rz(psi_t) Rx(-phi_t). The origin is on the centre line at
        rail level (z = 0; no vertical alignment).
        """
        shape = np.shape(s)
        O, A = self._frames(s)[:2]
        return O.reshape(shape + (3,)), A.reshape(shape + (3, 3))

    def frame_data(self, s: Any) -> tuple[np.ndarray, ...]:
        """(origin (n, 3) [m], rotation (n, 3, 3), kappa [1/m], phi_t [rad]) at s [m] (1-D), in
        one compiled pass: the fast path for per-step use (same values as the single calls)."""
        return self._frames(np.atleast_1d(s))

    def body_frames(self, s_c: float, x_off: np.ndarray) -> tuple[np.ndarray, ...]:
        """Frames of bodies at arc offsets x_off (n,) [m] from s_c [m], in one compiled call:
        (origin (n, 3) [m], rotation (n, 3, 3), kappa (n,) [1/m], phi_t (n,) [rad], arc
        positions s_c + x_off (n,) [m]). Beyond the route ends a frame continues straight
        along the end tangent (curvature and cant of the end)."""
        n = x_off.shape[0]
        out = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty(n), np.empty(n), np.empty(n)
        if not tk.body_frames(float(s_c), x_off, self._tab, self.contact_distance,
                              self._length, *out):
            raise ValueError("s must be finite")
        return out

    def speed(self, s: Any) -> np.ndarray:
        """Speed V(s) [m/s]: the element's set speed, with linear ramps (see ``speed_ramp``)."""
        scalar = isinstance(s, float) or type(s) is int
        if self._V_const is not None:  # one speed everywhere: no ramps
            if scalar:
                return np.array(self._V_const)
            return np.full(np.shape(s), self._V_const)
        if scalar:  # the compiled twin the march uses (speed-up and slow-down ramps)
            if not math.isfinite(s):
                raise ValueError("s must be finite")
            return np.array(tk.speed_at(float(s), self._speed_tab, self._length, math.nan))
        s, i, u = self._locate(s)
        shape = np.shape(s)
        i, u = np.atleast_1d(i), np.atleast_1d(u)
        out = self._V[i]
        m = self._up[i]
        if m.any():
            m &= u < self._lr_up[i]
            j = i[m]
            va = self._v_prev[j]
            out[m] = va + (self._V[j] - va) * u[m] / self._lr_up[j]
        m = self._dn[i]
        if m.any():
            m &= u > self._dn_from[i]
            j = i[m]
            vb = self._v_next[j]
            out[m] = vb + (self._V[j] - vb) * (self._L[j] - u[m]) / self._lr_dn[j]
        return out.reshape(shape)

    def cant_deficiency(self, s: Any, V: Any | None = None) -> np.ndarray:
        """Cant deficiency D = G_c V^2 |kappa| / g - |C| [m]; negative values are cant excess.

        ``V`` [m/s] defaults to the track's speed profile.
        """
        V = self.speed(s) if V is None else np.asarray(V, dtype=float)
        return self.contact_distance * V**2 * np.abs(self.curvature(s)) / g - np.abs(self.cant(s))

    # -- summaries ----------------------------------------------------------------------------
    def curves(self) -> list[dict[str, float]]:
        """One record per circular curve: index, s_start [m], length [m], radius [m] (signed),
        cant [m] (magnitude), V [m/s], V_eq equilibrium speed [m/s], deficiency [m] (<0 excess),
        and the largest deficiency and excess anywhere on the curve and its transitions [m]."""
        out = []
        for k, e in enumerate(self.elements):
            if e.kind != "curve":
                continue
            lo = self._s0[k - 1] if k > 0 and self.elements[k - 1].kind == "transition" else self._s0[k]
            hi = (
                self._s0[k + 2]
                if k + 1 < len(self.elements) and self.elements[k + 1].kind == "transition"
                else self._s0[k + 1]
            )
            ss = np.linspace(lo, hi, 401)
            D = self.cant_deficiency(ss)
            R = 1.0 / e.kappa0
            phi = math.asin(abs(e.C0) / self.contact_distance)
            out.append({
                "index": k,
                "s_start": float(self._s0[k]),
                "length": e.length,
                "radius": R,
                "cant": abs(e.C0),
                "V": e.V,
                "V_eq": math.sqrt(g * abs(R) * math.tan(phi)),
                "deficiency": float(self.contact_distance * e.V**2 / (g * abs(R)) - abs(e.C0)),
                "max_deficiency": float(max(D.max(), 0.0)),
                "max_excess": float(max(-D.min(), 0.0)),
            })
        return out

    def to_dict(self) -> dict[str, Any]:
        """The track as a TOML-ready ``{"track": {...}}`` mapping that ``load_track`` reads back."""
        els = []
        for e in self.elements:
            d: dict[str, Any] = {"type": e.kind, "length": e.length}
            if e.kind == "curve":
                d["radius"] = 1.0 / e.kappa0
                d["cant"] = abs(e.C0)
            d["speed_kmh"] = e.V * 3.6
            els.append(d)
        return {"track": {
            "name": self.name, "gauge": self.gauge, "contact_distance": self.contact_distance,
            "speed_kmh": self.elements[0].V * 3.6, "speed_ramp": self.speed_ramp, "elements": els,
        }}


# -- loading ----------------------------------------------------------------------------------


# the track file loader lives in track_file.py; its names stay importable from here
from .track_file import load_track, parse_track, single_curve, track_from_dict  # noqa: E402,F401
