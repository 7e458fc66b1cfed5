"""The web app's plots (uplot): a channel picker per plot, element shading, baseline overlay,
replay cursor.

Each plot slot shows one channel group (:data:`GROUPS`: wheel loads, Y/Q, unloading ratio,
pressures, LV lever angle with the dead-zone band, LV and orifice flows, bogie yaw, carbody
roll) in display units (:mod:`railviz.outputs.units`: kN, kPa gauge, deg, g/s) over the
distance (km on routes of 2 km or more, m on a single curve) or the time t [s] on the rig.

Series of a slot, in order: x; the element shading (|curvature| of the track, or |bogie yaw| on
the rig, scaled to 0-1 on a hidden scale, so transitions are ramps and curves plateaus); the
replay cursor (a vertical segment on the same hidden scale); the dead-zone band (LV angle only:
-dz, +dz); the current run's channels; the pinned baseline's channels, dashed (only while a
baseline is pinned and its x axis is of the same kind). The current and baseline runs are put on
one x grid (the union of their thinned samples, each interpolated, NaN outside its own range).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser
import viser.uplot as up

from railviz.app.keyfigures import key_figures_markdown
from railviz.outputs.style import channel_color, component_label, curve_sign
from railviz.outputs.units import display, to_display
from solver import CHANNELS

__all__ = ["DEFAULT_GROUPS", "GROUPS", "PlotPanels", "axis_of", "key_figures_markdown"]

KM_ROUTE = 2000.0  # [m] routes at least this long are plotted over distance in km


@dataclass(frozen=True)
class Group:
    """One choice of the channel picker: registry channels (all of one unit) and how to show
    them (``derived="unloading"``: (Q_0 - Q)/Q_0 in %; ``band=True``: the LV dead zone)."""

    title: str
    names: tuple[str, ...]
    derived: str = ""
    band: bool = False


_WHEELS_13 = ("wheel1l", "wheel1r", "wheel3l", "wheel3r")
GROUPS: dict[str, Group] = {g.title: g for g in (
    Group("Wheel loads Q, axles 1 and 3", tuple(f"{w}.q" for w in _WHEELS_13)),
    Group("Y/Q, axles 1 and 3", tuple(f"{w}.yq" for w in _WHEELS_13)),
    Group("Unloading ratio, axles 1 and 3", tuple(f"{w}.q" for w in _WHEELS_13), derived="unloading"),
    Group("Air spring pressures P_A", tuple(f"spring{j}.p_a" for j in range(1, 5))),
    Group("Reservoir pressures P_B", tuple(f"spring{j}.p_b" for j in range(1, 5))),
    Group("LV lever angle (dead zone shaded)", tuple(f"lv{j}.theta" for j in range(1, 5)), band=True),
    Group("Levelling valve flows (+ supply)", tuple(f"lv{j}.mdot" for j in range(1, 5))),
    Group("Orifice flows (+ spring to reservoir)", tuple(f"orifice{j}.mdot" for j in range(1, 5))),
    Group("Bogie yaw", ("bogie1.yaw", "bogie2.yaw")),
    Group("Carbody roll", ("carbody.roll",)),
)}
_missing = [n for g in GROUPS.values() for n in g.names if n not in CHANNELS]
assert not _missing, f"plot channels not in the registry: {_missing}"
DEFAULT_GROUPS = ("Wheel loads Q, axles 1 and 3", "Air spring pressures P_A",
                  "Levelling valve flows (+ supply)", "Orifice flows (+ spring to reservoir)")
SHADE, CURSOR, BAND = "rgba(110,110,110,0.13)", "rgba(200,0,0,0.9)", "rgba(150,150,150,0.18)"


def axis_of(sol: Any) -> tuple[str, float]:
    """(axis kind, scale from SI): ("km", 1e-3) on routes >= 2 km, ("m", 1) on other tracks,
    ("t", 1) on the rig (no motion along the track)."""
    if sol is None or len(sol) == 0 or float(np.ptp(sol["s"])) <= 0.0:
        return "t", 1.0
    length = sol.track.length if sol.track is not None else float(np.ptp(sol["s"]))
    return ("km", 1e-3) if length >= KM_ROUTE else ("m", 1.0)


X_LABELS = {"km": "distance s [km]", "m": "distance s [m]", "t": "time t [s]"}


def _thin(n: int, max_points: int) -> np.ndarray | slice:
    if n <= max_points:
        return slice(None)
    return np.unique(np.linspace(0, n - 1, max_points).astype(int))


def _x(sol: Any, keep: Any) -> np.ndarray:
    kind, k = axis_of(sol)
    return np.asarray(sol["t" if kind == "t" else "s"][keep], dtype=float) * k


def _values(sol: Any, g: Group, keep: Any) -> list[np.ndarray]:
    out = []
    for n in g.names:
        if n not in sol:
            out.append(np.full(len(sol["t"][keep]), np.nan))
        elif g.derived == "unloading":
            w = n.split(".")[0]
            axle = w[:-1]
            q0 = 0.5 * (sol[f"{axle}l.q"][0] + sol[f"{axle}r.q"][0])
            out.append(100.0 * (q0 - np.asarray(sol[n][keep], dtype=float)) / q0)
        else:
            out.append(np.asarray(to_display(sol[n][keep], CHANNELS[n].unit), dtype=float))
    return out


def _unit(g: Group) -> str:
    return "%" if g.derived == "unloading" else display(CHANNELS[g.names[0]].unit)[0]


def _shade(sol: Any, keep: Any) -> tuple[np.ndarray, str]:
    """Element shading 0-1 and its legend label."""
    if axis_of(sol)[0] == "t":
        name, label = "rig.bogie_yaw", "bogie yaw (shaded)"
    else:
        name, label = "track.kappa", "curve / transition (shaded)"
    if name not in sol:
        return np.zeros(len(sol["t"][keep])), label
    v = np.abs(np.asarray(sol[name][keep], dtype=float))
    top = float(np.max(v)) if v.size else 0.0
    return (v / top if top > 0 else v), label


def _interp(x: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    if xs.size == 0:
        return np.full(x.shape, np.nan)
    out = np.interp(x, xs, ys)
    out[(x < xs[0]) | (x > xs[-1])] = np.nan
    return out


def _rgb(c: tuple[int, int, int]) -> str:
    return f"rgb({c[0]},{c[1]},{c[2]})"


# The x range is set by the app only when the run's extent changes (a new track or rig
# programme; a failed run's end); viser's uplot keeps a user's zoom (drag on the plot; a
# double-click goes back to the whole range) across data pushes with the same x range, and on
# every push uPlot re-fits the auto y scale to the data inside the x window shown. The y range
# is never set by the app.
def _x_scales(x0: float, x1: float) -> dict[str, up.Scale]:
    return {"x": up.Scale(time=False, auto=False, range=(x0, x1)), "y": up.Scale(auto=True),
            "el": up.Scale(auto=False, range=(0.0, 1.0))}


class PlotSlot:
    """One plot with its channel picker."""

    def __init__(self, owner: PlotPanels, gui: Any, group: str, order: int) -> None:
        self.owner = owner
        self.group = group
        self.picker = gui.add_dropdown(f"Plot {order}", tuple(GROUPS), initial_value=group)
        self.structure: tuple[Any, ...] = ()
        self.x_range: tuple[float, float] = (0.0, 1.0)
        self.handle = gui.add_uplot(  # never empty x data: see PlotPanels._fill
            (np.array([0.0, 1.0]), np.full(2, np.nan)), (up.Series(label="x"), up.Series(label="-")),
            title=group, scales=_x_scales(0.0, 1.0), legend=up.Legend(show=True, live=False),
            aspect=2.2,
        )
        self.picker.on_update(self._picked)

    def _picked(self, _event: Any) -> None:
        if self.picker.value in GROUPS:  # only offered values are read
            self.group = str(self.picker.value)
            self.owner.refresh()

    @property
    def n_series(self) -> int:
        """Series of the plot, the x axis included."""
        return len(self.handle.series)


class PlotPanels:
    """The plot slots, the pinned baseline and the replay cursor.

    Parameters
    ----------
    server : viser.ViserServer or viser.ClientHandle
        Whose GUI and ``atomic()`` to use (the caller opens the container).
    max_points : int
        Most rows of each run sent per plot.
    groups : sequence of str
        Initial group of each slot (one slot per entry).
    dead_zone : callable, optional
        Returns the LV dead-zone half-width [deg] to shade.
    """

    def __init__(self, server: viser.ViserServer | Any, max_points: int = 1500,
                 groups: tuple[str, ...] = DEFAULT_GROUPS,
                 dead_zone: Callable[[], float] | None = None) -> None:
        self.server = server
        self.max_points = max_points
        self.dead_zone = dead_zone or (lambda: 1.5)
        self.updates = 0
        self.sol: Any = None
        self.baseline: Any = None
        self.baseline_label = ""
        self.cursor: float | None = None  # in the shown run's own axis (s [m] or t [s])
        self.note = ""  # added to every title (e.g. a partial run's mark)
        self.extent: tuple[float, float] | None = None  # s [m] or t [s] range of a run going
        self.sign: int | None = None  # curve direction of a run going
        self.slots = [PlotSlot(self, server.gui, g, k + 1) for k, g in enumerate(groups)]

    @property
    def handles(self) -> list[Any]:
        return [s.handle for s in self.slots]

    def set_baseline(self, sol: Any, label: str = "") -> None:
        """Pin ``sol`` as the baseline drawn dashed in every plot (None unpins)."""
        self.baseline = sol if sol is not None and len(sol) else None
        self.baseline_label = label
        self.refresh()

    def set_cursor(self, value: float | None) -> None:
        """Put the replay cursor at carbody position s [m] (time t [s] on the rig)."""
        self.cursor = value
        self.refresh()

    def refresh(self) -> None:
        self.show(self.sol, self.extent, self.sign)

    def show(self, sol: Any, extent: tuple[float, float] | None = None,
             sign: int | None = None) -> None:
        """Fill every slot from ``sol`` (None or an empty Solution clears them).

        While ``sol`` is the part of a run solved so far: ``extent`` is the s [m] (t [s] on the
        rig) range of the whole run (the x axis spans it) and ``sign`` its curve direction (+1
        left, -1 right, 0 mixed: the inner/outer labels), so the plots keep their layout (and a
        user's zoom) while the run goes. None for a finished run: its data say both."""
        self.updates += 1
        self.sol, self.extent, self.sign = sol, extent, sign
        with self.server.atomic():
            for slot in self.slots:
                self._fill(slot, sol)

    def _comparable(self, sol: Any) -> bool:
        b = self.baseline
        return b is not None and sol is not None and axis_of(b)[0] == axis_of(sol)[0]

    def _fill(self, slot: PlotSlot, sol: Any) -> None:
        g = GROUPS[slot.group]
        kind, k, sign = "m", 1.0, 0
        x = np.zeros(0)
        cur: list[np.ndarray] = [np.zeros(0) for _ in g.names]
        bl: list[np.ndarray] = []
        shade, shade_label = np.zeros(0), "shading"
        if sol is not None and len(sol):
            kind, k = axis_of(sol)
            ref = sol["rig.bogie_yaw"] if kind == "t" and "rig.bogie_yaw" in sol else (
                sol["track.kappa"] if "track.kappa" in sol and kind != "t" else None)
            sign = curve_sign(ref) if self.sign is None else self.sign
            keep = _thin(len(sol), self.max_points)
            xc = _x(sol, keep)
            xs = [xc]
            base = self._comparable(sol)
            if base:
                bkeep = _thin(len(self.baseline), self.max_points)
                xb = _x(self.baseline, bkeep)
                xs.append(xb)
            if self.cursor is not None:
                xs.append(np.full(2, float(self.cursor) * k))
            x = np.sort(np.concatenate(xs))
            cur = [_interp(x, xc, y) for y in _values(sol, g, keep)]
            sh, shade_label = _shade(sol, keep)
            shade = _interp(x, xc, sh)
            if base:
                bl = [_interp(x, xb, y) for y in _values(self.baseline, g, bkeep)]
        cursor = np.full(x.shape, np.nan)
        if self.cursor is not None and x.size:
            idx = np.flatnonzero(x == float(self.cursor) * k)
            if idx.size >= 2:
                cursor[idx[0]], cursor[idx[-1]] = 0.0, 1.0
        unit = _unit(g)
        x_label = X_LABELS[kind]
        series = [up.Series(label=x_label),
                  up.Series(label=shade_label, scale="el", stroke="rgba(0,0,0,0)", fill=SHADE,
                            width=0, points=up.Series_Points(show=False)),
                  up.Series(label="replay", scale="el", stroke=CURSOR, width=1.5,
                            points=up.Series_Points(show=False))]
        data = [x, shade, cursor]
        if g.band:
            dz = float(self.dead_zone())
            for sgn in (-1.0, 1.0):
                series.append(up.Series(label=f"dead zone {'+' if sgn > 0 else '-'}{dz:g}°",
                                        stroke="rgba(120,120,120,0.7)", width=1, dash=[2, 3],
                                        points=up.Series_Points(show=False)))
                data.append(np.full(x.shape, sgn * dz))
        for n, y in zip(g.names, cur, strict=True):
            series.append(up.Series(label=component_label(n, sign), stroke=_rgb(channel_color(n)),
                                    width=1.5, points=up.Series_Points(show=False)))
            data.append(y)
        for n, y in zip(g.names, bl, strict=False):
            series.append(up.Series(label=f"{component_label(n, sign)} (baseline)",
                                    stroke=_rgb(channel_color(n)), width=1.2, dash=[7, 4],
                                    points=up.Series_Points(show=False)))
            data.append(y)
        title = f"{g.title} [{unit}]"
        if bl:
            title += f" · dashed: baseline {self.baseline_label}".rstrip()
        elif self.baseline is not None and sol is not None:
            title += " · baseline not comparable (other x axis)"
        if self.note and sol is not None and len(sol):
            title += f" · {self.note}"
        structure = (slot.group, kind, sign, len(bl), title, g.band and float(self.dead_zone()))
        h = slot.handle
        if structure != slot.structure:
            slot.structure = structure
            h.title = title
            h.series = tuple(series)
            h.axes = (up.Axis(label=x_label), up.Axis(label=unit))
            if g.band:
                h.bands = (up.Band(series=(4, 3), fill=BAND),)
            else:
                h.bands = ()
        if x.size < 2:  # viser's uplot keeps the x zoom relative to the data's x span: an empty
            # (or one-point) x makes that NaN for good, and later runs draw nothing
            data = [np.array([0.0, 1.0])] + [np.full(2, np.nan) for _ in data[1:]]
        x_range = self._x_range(sol, data[0], k)
        if x_range != slot.x_range:  # a new extent: the chart is rebuilt (and a zoom ends)
            slot.x_range = x_range
            h.scales = _x_scales(*x_range)
        h.data = tuple(np.asarray(d, dtype=float) for d in data)

    def _x_range(self, sol: Any, x: np.ndarray, k: float) -> tuple[float, float]:
        """The x range of a plot: the whole run while it goes (:attr:`extent`, in SI), the data
        of a finished run."""
        fin = x[np.isfinite(x)]
        lo, hi = (float(fin.min()), float(fin.max())) if fin.size and np.ptp(fin) > 0 else (0.0, 1.0)
        if self.extent is not None and sol is not None:
            lo, hi = min(lo, self.extent[0] * k), max(hi, self.extent[1] * k)
        return (float(f"{lo:.9g}"), float(f"{hi:.9g}"))
