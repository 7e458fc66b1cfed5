"""The web app's 3-D scene: the track with both rails drawn with cant, and the vehicle bodies.

Scene tree (global frame: x, y horizontal, z up; metres)::

    /track/rails/<k>     both rails as line segments at +-G_c/2 in each track frame (so the
                         outer rail of a canted curve is higher), sampled along s, in pieces of
                         at most CHUNK_M metres (the browser skips drawing the pieces out of
                         view: a 20 km route costs about what the piece in view costs)
    /track/sleepers/<k>  cross segments every few metres, in the same pieces
    /vehicle/<body>   boxes for carbody, bogie1-2, wheelset1-4, posed from the Solution's
                      ``<body>.pos_[xyz]`` [m] and ``<body>.quat_[wxyz]`` channels

    /vehicle/wheelset<i>/wheel_<l|r>   wheel discs, coloured by wheel load Q/Q_0 or unloading
                      ratio (Q_0 - Q)/Q_0 (Q_0 the axle's mean load in the first row)
    /vehicle/carbody/exaggeration      the label stating the exaggeration factor

Poses are set inside ``server.atomic()`` at most at the rate the caller chooses (the app updates
at about 10-20 Hz, never per solver step). With an exaggeration factor k, each body's motion
relative to its track frame (lateral y and vertical z - z(row 0) [m]; roll, pitch, yaw [rad];
the registry channels ``<body>.y`` etc.) is shown k times: the displayed pose adds (k - 1) times
that motion to the true one. :attr:`VehicleScene.last_pose` keeps the true pose.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import viser
from scipy.spatial.transform import Rotation

from railviz.outputs.rerun_log import BODIES, COLORS, DEFAULT_SIZES

__all__ = ["WHEEL_MODES", "VehicleScene", "rail_lines", "wheel_color"]

WHEEL_MODES = ("load Q / Q0", "unloading ratio", "plain")
WHEEL_RADIUS, WHEEL_WIDTH = 0.43, 0.13  # [m] drawn wheel disc

MAX_SAMPLES = 4000  # track samples per rail
CAMERA_OFFSET = np.array([-24.0, -16.0, 9.0])  # [m] from the carbody, in its heading frame
CHUNK_M = 500.0  # [m] longest piece of track drawn as one scene node


def rail_lines(track: Any, step: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Segments of both rails, shape (2(N-1), 2, 3), and sleepers, shape (M, 2, 3) [m].

    The rails lie at +-G_c/2 along each track frame's y axis (rail level, z = 0 in the frame),
    so cant lifts the outer rail and lowers the inner one.
    """
    n = int(min(MAX_SAMPLES, max(50, track.length / step))) + 1
    s = np.linspace(0.0, track.length, n)
    o, R = track.frame(s)
    half = 0.5 * track.contact_distance
    y = R[:, :, 1]
    rails = []
    for sign in (1.0, -1.0):
        p = o + sign * half * y
        rails.append(np.stack([p[:-1], p[1:]], axis=1))
    m = int(min(2000, max(10, track.length / 2.0))) + 1
    ss = np.linspace(0.0, track.length, m)
    o2, R2 = track.frame(ss)
    below = -0.05 * R2[:, :, 2]
    w = 0.5 * track.gauge + 0.35
    sleepers = np.stack([o2 + below + w * R2[:, :, 1], o2 + below - w * R2[:, :, 1]], axis=1)
    return np.concatenate(rails), sleepers


def _pieces(n: int, count: int) -> list[tuple[int, int]]:
    """``count`` consecutive index ranges covering ``0 .. n`` (none empty)."""
    edges = np.unique(np.linspace(0, n, min(count, max(n, 1)) + 1).astype(int))
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]


def wheel_color(q: float, q0: float, mode: str) -> tuple[int, int, int]:
    """RGB of a wheel: load Q/Q_0 from blue (0.5, unloaded) over grey (1) to red (1.5); or
    unloading ratio (Q_0 - Q)/Q_0 from green (<= 0) over yellow (0.3) to red (>= 0.6)."""
    if mode == "plain" or not (np.isfinite(q) and np.isfinite(q0) and q0 > 0):
        return (40, 40, 40)
    if mode == "unloading ratio":
        u = float(np.clip((q0 - q) / q0 / 0.6, 0.0, 1.0))
        if u < 0.5:
            return (int(40 + 400 * u), 170, 60)
        return (240, int(170 - 300 * (u - 0.5)), 40)
    t = float(np.clip((q / q0 - 1.0) / 0.5, -1.0, 1.0))
    grey = np.array([150.0, 150.0, 150.0])
    end = np.array([220.0, 30.0, 30.0]) if t > 0 else np.array([30.0, 80.0, 220.0])
    c = grey + abs(t) * (end - grey)
    return (int(c[0]), int(c[1]), int(c[2]))


def _body_x(sol: Any, body: str) -> float:
    """Position of a body ahead of the carbody centre [m] (from the axle positions)."""
    ax = [sol.geometry.get(f"axle{i}_x", d) for i, d in enumerate((7.95, 5.85, -5.85, -7.95), 1)]
    if body.startswith("wheelset"):
        return float(ax[int(body[8:]) - 1])
    if body == "bogie1":
        return 0.5 * (ax[0] + ax[1])
    if body == "bogie2":
        return 0.5 * (ax[2] + ax[3])
    return 0.0


def exaggerated_pose(sol: Any, body: str, row: int, k: float, p: np.ndarray,
                     q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pose (position [m], quaternion wxyz) of ``body`` with its motion relative to the track
    frame shown ``k`` times (k = 1: the true pose)."""
    if k == 1.0 or f"{body}.y" not in sol:
        return p, q
    R_t = np.eye(3)
    if sol.track is not None and float(np.ptp(sol["s"])) > 0:
        s_b = float(np.clip(sol["s"][row] + _body_x(sol, body), 0.0, sol.track.length))
        R_t = np.asarray(sol.track.frame(np.array([s_b]))[1][0])

    def ch(name: str, first: bool = False) -> float:
        key = f"{body}.{name}"
        if key not in sol:
            return 0.0
        return float(sol[key][row] - (sol[key][0] if first else 0.0))

    d = np.array([0.0, ch("y"), ch("z", first=True)])
    p2 = p + (k - 1.0) * (R_t @ d)
    extra = Rotation.from_euler("ZYX", [(k - 1.0) * ch("yaw"), (k - 1.0) * ch("pitch"),
                                        (k - 1.0) * ch("roll")])
    R_g = Rotation.from_quat([q[1], q[2], q[3], q[0]])
    R_new = Rotation.from_matrix(R_t @ extra.as_matrix() @ R_t.T) * R_g
    x, y, z, w = R_new.as_quat()
    return p2, np.array([w, x, y, z])


class VehicleScene:
    """Track and vehicle in a viser scene.

    Parameters
    ----------
    server : viser.ViserServer
    light : bool
        Light mode for software-rendered browsers: no environment map, a hemisphere light, no
        shadows, no ground grid.
    """

    def __init__(self, server: viser.ViserServer, light: bool = False) -> None:
        self.server = server
        self.light = light
        sc = server.scene
        sc.set_up_direction("+z")
        if light:
            sc.configure_environment_map(hdri=None)
            sc.add_light_hemisphere("/light", sky_color=(255, 255, 255), ground_color=(120, 120, 120),
                                    intensity=2.0)
        self._track_key: Any = None
        self._boxes: dict[str, Any] = {}
        self._rails: list[Any] = []
        self._sleepers: list[Any] = []
        self._grid: Any = None
        self.last_pose: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # true poses
        self.exaggeration = 1.0  # displayed motion relative to the track / true motion
        self.wheel_mode = WHEEL_MODES[0]
        self.follow_enabled: Any = None  # callable -> bool: follow when show_row is not told
        self._wheels: dict[str, Any] = {}
        self._wheel_rgb: dict[str, tuple[int, int, int]] = {}
        self._label: Any = None
        self._last: tuple[Any, int, bool] | None = None

    # -- static parts --------------------------------------------------------------------------
    def set_track(self, track: Any) -> None:
        """Draw ``track`` (or remove it for rig runs); does nothing if the same alignment is
        already shown (a speed change does not redraw the rails)."""
        key = None if track is None else (
            track.gauge, track.contact_distance,
            tuple((e.kind, e.length, e.kappa0, e.kappa1, e.C0, e.C1) for e in track.elements))
        if key == self._track_key:
            return
        self._track_key = key
        for h in (*self._rails, *self._sleepers, self._grid):
            if h is not None:
                h.remove()
        self._rails, self._sleepers, self._grid = [], [], None
        if track is None:
            return
        rails, sleepers = rail_lines(track)
        sc = self.server.scene
        pieces = max(1, int(np.ceil(track.length / CHUNK_M)))
        half = len(rails) // 2  # the first rail's segments, then the other's (same s)
        with self.server.atomic():
            for k, (a, b) in enumerate(_pieces(half, pieces)):
                both = np.concatenate([rails[a:b], rails[half + a:half + b]])
                self._rails.append(sc.add_line_segments(f"/track/rails/{k}", both, (60, 60, 70),
                                                        thickness=0.07))
            for k, (a, b) in enumerate(_pieces(len(sleepers), pieces)):
                self._sleepers.append(sc.add_line_segments(
                    f"/track/sleepers/{k}", sleepers[a:b], (150, 120, 90), thickness=0.15))
        if self.light:  # the fading grid shader is the most expensive thing to software-render
            return
        pts = rails.reshape(-1, 3)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = 0.5 * (lo + hi)
        size = float(max(hi[0] - lo[0], hi[1] - lo[1]) + 100.0)
        self._grid = sc.add_grid("/ground", width=size, height=size, cell_size=10.0, section_size=50.0,
                                 position=(centre[0], centre[1], -0.3), shadow_opacity=0.0)

    def set_bodies(self, geometry: dict[str, float] | None = None) -> None:
        """Create the body boxes (sizes from ``geometry`` [m] or the defaults)."""
        if self._boxes:
            return
        geo = geometry or {}
        for body in BODIES:
            cls = body.rstrip("0123456789")
            L, W, H = (geo.get(f"{cls}_length", DEFAULT_SIZES[cls][0]),
                       geo.get(f"{cls}_width", DEFAULT_SIZES[cls][1]),
                       geo.get(f"{cls}_height", DEFAULT_SIZES[cls][2]))
            self._boxes[body] = self.server.scene.add_box(
                f"/vehicle/{body}", color=COLORS[cls][:3], dimensions=(L, W, H),
                opacity=0.55 if cls == "carbody" else None, cast_shadow=not self.light,
                receive_shadow=not self.light, visible=False,
            )
            if cls == "wheelset":
                half = 0.5 * geo.get("contact_distance", 1.12)
                for side, sign in (("l", 1.0), ("r", -1.0)):
                    self._wheels[f"wheel{body[8:]}{side}"] = self.server.scene.add_cylinder(
                        f"/vehicle/{body}/wheel_{side}", radius=WHEEL_RADIUS, height=WHEEL_WIDTH,
                        color=(40, 40, 40), position=(0.0, sign * half, 0.0),
                        wxyz=(np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0), cast_shadow=False,
                        receive_shadow=False, radial_segments=20)
        self._label = self.server.scene.add_label(
            "/vehicle/carbody/exaggeration", self.exaggeration_text(short=True),
            position=(0.0, 0.0, 2.4), font_screen_scale=0.9)

    def exaggeration_text(self, short: bool = False) -> str:
        """What the 3-D view states about its scale (``short``: the label over the carbody,
        which must fit a narrow view; the panel's status line says it in full)."""
        k = self.exaggeration
        if k == 1.0:
            return "true scale"
        return f"motions x{k:g}" if short else f"motions x{k:g} (displacements and rotations)"

    def set_view(self, exaggeration: float | None = None, wheel_mode: str | None = None) -> None:
        """Change the exaggeration factor or the wheel colouring and redraw the last row."""
        if exaggeration is not None:
            self.exaggeration = float(exaggeration)
            if self._label is not None:
                self._label.text = self.exaggeration_text(short=True)
        if wheel_mode is not None and wheel_mode in WHEEL_MODES:
            self.wheel_mode = wheel_mode
        if self._last is not None:
            self.show_row(*self._last)

    def _color_wheels(self, sol: Any, row: int) -> None:
        for w, h in self._wheels.items():
            if f"{w}.q" not in sol:
                continue
            axle = w[:-1]
            q0 = 0.5 * (sol[f"{axle}l.q"][0] + sol[f"{axle}r.q"][0])
            rgb = wheel_color(float(sol[f"{w}.q"][row]), float(q0), self.wheel_mode)
            if self._wheel_rgb.get(w) != rgb:
                self._wheel_rgb[w] = rgb
                h.color = rgb

    # -- moving parts --------------------------------------------------------------------------
    def show_row(self, sol: Any, row: int, follow: bool | None = None) -> None:
        """Pose every body at row ``row`` of ``sol``; optionally move the cameras along
        (``follow=None``: as :attr:`follow_enabled` says, so a redisplay after Stop follows too)."""
        if sol is None or len(sol) == 0:
            return
        if follow is None:
            follow = bool(self.follow_enabled()) if self.follow_enabled is not None else False
        self.set_bodies(sol.geometry)
        row = int(np.clip(row, 0, len(sol) - 1))
        self._last = (sol, row, follow)
        with self.server.atomic():
            for body, h in self._boxes.items():
                if f"{body}.pos_x" not in sol:
                    continue
                p = np.array([sol[f"{body}.pos_{a}"][row] for a in "xyz"])
                q = np.array([sol[f"{body}.quat_{a}"][row] for a in "wxyz"])  # viser: wxyz
                q = q / np.linalg.norm(q)
                h.position, h.wxyz = exaggerated_pose(sol, body, row, self.exaggeration, p, q)
                if not h.visible:
                    h.visible = True
                self.last_pose[body] = (p, q)
            self._color_wheels(sol, row)
        if follow and "carbody" in self.last_pose:
            self.follow()

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(look_at, position) [m]: behind and beside the carbody, turned with its heading."""
        if "carbody" not in self.last_pose:
            return None
        p, (w, x, y, z) = self.last_pose["carbody"]
        psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        c, s = np.cos(psi), np.sin(psi)
        off = np.array([c * CAMERA_OFFSET[0] - s * CAMERA_OFFSET[1],
                        s * CAMERA_OFFSET[0] + c * CAMERA_OFFSET[1], CAMERA_OFFSET[2]])
        return p, p + off

    def follow(self, clients: list[Any] | None = None) -> None:
        """Point the cameras (every client's by default) at the carbody."""
        pose = self.camera_pose()
        if pose is None:
            return
        for client in clients if clients is not None else self.server.get_clients().values():
            with client.atomic():  # position first: the client keeps its view direction
                client.camera.position = pose[1]
                client.camera.look_at = pose[0]
