"""The compiled per-step track queries against an independent element-by-element walk.

``track_frames`` (one compiled call for all bodies), ``Track.frame`` / ``frame_data`` /
``position`` (the same kernel for arrays), ``Track.speed`` and ``Track.step_zone`` (and their
compiled twins of the march) are checked
on every shipped track and on a route with every element kind, at random positions and where
the bodies straddle element boundaries or the route ends. The reference shares no table and no
lookup with ``solver.track``: it scans the element list, integrates the curvature law with
scipy's adaptive quadrature (heading = integral of kappa, position = integral of
(cos psi, sin psi)), takes cant and speed ramps in closed form and builds the rotation from its
axes.

Tolerances: 1e-12 [rad] for cant angles and the rotation matrices (heading), 1e-12 [1/m] for
curvatures, 1e-12 [m/s] for speeds. Origins: 1e-12 [m] + 1e-15 [rad] * s [m]: both sides sum
the element turn angles with their own round-off (a few 1e-15 rad after 20 km), which moves a
point s metres down the route by up to s times that angle (measured: at most 4.3e-16 s).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import quad

from solver import track_kernel as tk
from solver.track import Element, Track, load_track
from solver.vehicle.frames import track_frames

X_OFF = np.array([0.0, 7.15, -7.15, 8.2, 6.1, -6.1, -8.2])  # carbody, bogies, wheelsets [m]
TOL = 1e-12
PANEL = 25.0  # [m] quadrature panel of the reference


class Walk:
    """Element-by-element evaluation, one point at a time."""

    def __init__(self, tr: Track):
        self.el, self.ramp, self.G_c = tr.elements, tr.speed_ramp, tr.contact_distance
        self.start, self.psi0, self.xy0 = [0.0], [0.0], [(0.0, 0.0)]
        for e in self.el:
            dx, dy = self._local(e, e.length)
            c, s = math.cos(self.psi0[-1]), math.sin(self.psi0[-1])
            x0, y0 = self.xy0[-1]
            self.xy0.append((x0 + (c * dx - s * dy), y0 + (s * dx + c * dy)))
            self.psi0.append(self.psi0[-1] + self._turn(e, e.length))
            self.start.append(self.start[-1] + e.length)
        self.length = self.start[-1]

    @staticmethod
    def _kappa(e: Element, u: float) -> float:
        return e.kappa0 + (e.kappa1 - e.kappa0) * u / e.length

    def _turn(self, e: Element, u: float) -> float:
        """Heading change [rad] over the first u [m] of e: the integral of the curvature
        (Gauss-Kronrod integrates the linear law exactly up to round-off)."""
        return quad(lambda w: self._kappa(e, w), 0.0, u, epsabs=1e-12, epsrel=1e-12)[0]

    def _local(self, e: Element, u: float) -> tuple[float, float]:
        """Position after u [m] into e, in the element's start frame: adaptive quadrature on
        panels of 25 m from the element start (the whole ones cached) and the rest, summed
        exactly (math.fsum)."""
        n = int(u // PANEL)
        parts = [self._panel(e, k * PANEL, (k + 1) * PANEL) for k in range(n)]
        if u > n * PANEL:
            parts.append(self._panel(e, n * PANEL, u))
        return math.fsum(p[0] for p in parts), math.fsum(p[1] for p in parts)

    @staticmethod
    @functools.cache
    def _panel(e: Element, a: float, b: float) -> tuple[float, float]:
        def psi(w: float) -> float:
            return e.kappa0 * w + 0.5 * (e.kappa1 - e.kappa0) / e.length * w * w

        opts = {"epsabs": 1e-13, "epsrel": 1e-13, "limit": 200}
        return (quad(lambda w: math.cos(psi(w)), a, b, **opts)[0],
                quad(lambda w: math.sin(psi(w)), a, b, **opts)[0])

    def where(self, s: float) -> tuple[int, float]:
        s = min(max(s, 0.0), self.length)
        k = 0
        while k < len(self.el) - 1 and s >= self.start[k + 1]:
            k += 1
        return k, s - self.start[k]

    def frame(self, s_raw: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Origin (3,) [m], rotation (3, 3), kappa [1/m], phi_t [rad] at s_raw [m]; beyond the
        ends straight on along the end tangent."""
        k, u = self.where(s_raw)
        e = self.el[k]
        kappa = self._kappa(e, u)
        phi = math.asin((e.C0 + (e.C1 - e.C0) * u / e.length) / self.G_c)
        psi = self.psi0[k] + self._turn(e, u)
        dx, dy = self._local(e, u)
        c, sn = math.cos(self.psi0[k]), math.sin(self.psi0[k])
        x0, y0 = self.xy0[k]
        ex = np.array([math.cos(psi), math.sin(psi), 0.0])  # forward, level
        ey = np.array([-math.sin(psi), math.cos(psi), 0.0])  # left, level
        ez = np.array([0.0, 0.0, 1.0])
        # cant: the frame rolls about its x axis by -phi (a positive cant lowers the left side)
        R = np.column_stack([ex, math.cos(phi) * ey - math.sin(phi) * ez,
                             math.sin(phi) * ey + math.cos(phi) * ez])
        beyond = s_raw - min(max(s_raw, 0.0), self.length)
        O = np.array([x0 + c * dx - sn * dy, y0 + sn * dx + c * dy, 0.0]) + beyond * ex
        return O, R, kappa, phi

    def speed(self, s: float) -> float:
        k, u = self.where(s)
        e = self.el[k]
        if k > 0 and self.el[k - 1].V < e.V:  # ramp up from the slower element before
            lr = min(self.ramp, 0.5 * e.length)
            if u < lr:
                return self.el[k - 1].V + (e.V - self.el[k - 1].V) * u / lr
        if k + 1 < len(self.el) and self.el[k + 1].V < e.V:  # ramp down to the one after
            lr = min(self.ramp, 0.5 * e.length)
            if u > e.length - lr:
                return self.el[k + 1].V + (e.V - self.el[k + 1].V) * (e.length - u) / lr
        return e.V

    def in_zone(self, s: float, margin: float) -> bool:
        k, _ = self.where(s)
        return self.el[k].kind == "transition" or any(
            abs(b - s) < margin for b in self.start[1:-1])


def mixed_route() -> Track:
    """Every element kind, left and right, a reverse transition, a long many-panel clothoid,
    speed changes with ramps."""
    E = Element
    return Track([
        E("tangent", 120.0, 0.0, 0.0, 0.0, 0.0, 30.0),
        E("transition", 60.0, 0.0, 1 / 300, 0.0, 0.08, 30.0),
        E("curve", 150.0, 1 / 300, 1 / 300, 0.08, 0.08, 20.0),
        E("transition", 80.0, 1 / 300, -1 / 500, 0.08, -0.05, 25.0),
        E("curve", 90.0, -1 / 500, -1 / 500, -0.05, -0.05, 25.0),
        E("transition", 45.0, -1 / 500, 0.0, -0.05, 0.0, 35.0),
        E("tangent", 20.0, 0.0, 0.0, 0.0, 0.0, 40.0),
        E("transition", 900.0, 0.0, 1 / 60, 0.0, 0.1, 15.0),
        E("curve", 10.0, 1 / 60, 1 / 60, 0.1, 0.1, 12.0),
        E("transition", 30.0, 1 / 60, 0.0, 0.1, 0.0, 12.0),
        E("tangent", 100.0, 0.0, 0.0, 0.0, 0.0, 33.0),
    ], 1.435, 1.5, 100.0)


def shipped_tracks(samples) -> dict[str, Track]:
    """Every sample file with an inline [track] table."""
    return {p.name: load_track(p) for p in sorted(samples.glob("*.toml"))
            if "\n[track]" in "\n" + p.read_text(encoding="utf-8")}


def test_all_shipped_tracks_are_covered(samples):
    names = set(shipped_tracks(samples))
    assert {"single_curve_r160.toml", "long_route_20km.toml"} <= names
    n_curves = sum(e.kind == "curve" for e in load_track(samples / "long_route_20km.toml").elements)
    assert n_curves == 30


def carbody_positions(tr: Track, n_random: int, seed: int, every_body: bool = True) -> np.ndarray:
    """Random positions, a body on each element boundary (every body, or one body per
    boundary in turn), just before it and 0.3 m past it, and beyond both route ends."""
    b = tr.boundaries
    rng = np.random.default_rng(seed)
    if every_body:
        near = (b[:, None] - X_OFF[None, :]).ravel()
    else:
        near = b - X_OFF[np.arange(b.size) % X_OFF.size]
    return np.concatenate([rng.uniform(0.0, tr.length, n_random), near,
                           np.nextafter(near, -np.inf), near + 0.3,
                           [-9.0, 1.0, tr.length - 1.0, tr.length + 9.0]])


def check_frames(tr: Track, s_c: np.ndarray) -> None:
    ref = Walk(tr)
    frames = [track_frames(tr, c, X_OFF) for c in s_c.tolist()]
    for c, fr in zip(s_c.tolist(), frames, strict=True):
        assert fr.V == pytest.approx(ref.speed(c), rel=0, abs=TOL)
        assert fr.O.shape == (7, 3) and fr.A.shape == (7, 3, 3)
        assert fr.O.flags.c_contiguous and fr.A.flags.c_contiguous
        np.testing.assert_array_equal(fr.s, c + X_OFF)
    s_b = s_c[:, None] + X_OFF[None, :]
    want = [ref.frame(s) for s in s_b.ravel().tolist()]
    O = np.array([w[0] for w in want]).reshape(s_b.shape + (3,))
    A = np.array([w[1] for w in want]).reshape(s_b.shape + (3, 3))
    kappa = np.array([w[2] for w in want]).reshape(s_b.shape)
    phi = np.array([w[3] for w in want]).reshape(s_b.shape)
    err_O = np.abs(np.array([f.O for f in frames]) - O).max(axis=-1)
    tol_O = TOL + 1e-15 * np.abs(s_b)
    k = np.unravel_index(np.argmax(err_O - tol_O), s_b.shape)
    assert np.all(err_O <= tol_O), (f"s_c = {s_c[k[0]]!r}, body {k[1]}", err_O[k])
    np.testing.assert_allclose(np.array([f.A for f in frames]), A, rtol=0, atol=TOL)
    np.testing.assert_allclose(np.array([f.kappa for f in frames]), kappa, rtol=0, atol=TOL)
    np.testing.assert_allclose(np.array([f.phi_t for f in frames]), phi, rtol=0, atol=TOL)
    # the array queries run the same kernel: same values as the body frames
    s = (s_c[:, None] + X_OFF[None, :]).ravel()
    inside = (s >= 0.0) & (s <= tr.length)
    O, A = tr.frame(s[inside])
    O7 = np.concatenate([track_frames(tr, c, X_OFF).O for c in s_c.tolist()])[inside]
    np.testing.assert_array_equal(O, O7)
    O2, A2, kappa2, phi2 = tr.frame_data(s[inside])
    np.testing.assert_array_equal(O2, O)
    np.testing.assert_array_equal(A2, A)
    np.testing.assert_array_equal(kappa2, tr.curvature(s[inside]))
    x, y = tr.position(s[inside].reshape(-1, 1))
    assert x.shape == (inside.sum(), 1)
    np.testing.assert_array_equal(np.c_[x.ravel(), y.ravel()], O[:, :2])


@pytest.mark.parametrize("name", ["single_curve_r160.toml", "long_route_20km.toml"])
def test_body_frames_match_the_walk_on_the_shipped_tracks(samples, name):
    tr = shipped_tracks(samples)[name]
    check_frames(tr, carbody_positions(tr, 150, 11, every_body=len(tr.elements) < 20))


def test_body_frames_match_the_walk_on_every_element_kind():
    tr = mixed_route()
    check_frames(tr, carbody_positions(tr, 150, 12))


@pytest.mark.parametrize("which", ["mixed", "long_route_20km.toml"])
def test_speed_and_step_zone_match_the_walk(samples, which):
    tr = mixed_route() if which == "mixed" else shipped_tracks(samples)[which]
    ref = Walk(tr)
    s_c = carbody_positions(tr, 400, 13, every_body=len(tr.elements) < 20)
    V_const = math.nan if tr._V_const is None else tr._V_const
    for c in s_c.tolist():
        assert float(tr.speed(c)) == pytest.approx(ref.speed(c), rel=0, abs=TOL), c
        # the compiled march's twins give the same bits
        assert tk.speed_at(c, tr._speed_tab, tr.length, V_const) == float(tr.speed(c)), c
        s_b = (c + X_OFF).tolist()
        for margin in (0.0, 1.4, 5.0):
            assert tr.step_zone(s_b, margin) == any(ref.in_zone(s, margin) for s in s_b), (c, margin)
            assert tk.step_zone(c + X_OFF, tr._speed_tab, tr.length, margin) == tr.step_zone(
                s_b, margin), (c, margin)
    np.testing.assert_allclose(tr.speed(s_c), [ref.speed(c) for c in s_c.tolist()], rtol=0, atol=TOL)
    assert tr.step_zone(np.array(s_c[:3]), 0.0) == tr.step_zone(s_c[:3].tolist(), 0.0)


def test_fast_path_refuses_non_finite_positions():
    tr = mixed_route()
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError, match="finite"):
            track_frames(tr, bad, X_OFF)
        with pytest.raises(ValueError, match="finite"):
            track_frames(tr, 10.0, np.r_[X_OFF[:6], bad])
        with pytest.raises(ValueError, match="finite"):
            tr.frame(np.array([1.0, bad]))
        with pytest.raises(ValueError, match="finite"):
            tr.speed(bad)
