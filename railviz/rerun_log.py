"""Rerun recordings of a Solution: static geometry, body poses, grouped time series, blueprint.

Entity paths follow the channel registry: a channel ``<component>.<quantity>`` (for example
``wheel1l.q``, ``spring3.p_a``) goes to the wide entity ``/signals/<class>/<quantity>`` where
``<class>`` is the component name without its number and side (``wheel``, ``spring``), with one
series per component named as in the registry (``wheel1l`` …). Values are SI (pressures
absolute), exactly as in the Solution and in Parquet, so ``rrd2parquet`` gives back the same
numbers. Body poses (``<body>.pos_*``, ``<body>.quat_*``) become transforms of
``/world/vehicle/<body>``. Timelines: ``sim_time`` (duration [s]) and ``distance_mm`` (integer
sequence, s in millimetres). All logging is columnar (``send_columns``).
"""

from __future__ import annotations

import re
import uuid
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from solver import CHANNELS, Solution

BODIES = ("carbody", "bogie1", "bogie2", "wheelset1", "wheelset2", "wheelset3", "wheelset4")
_POSE = re.compile(r"\.(pos|quat)_[wxyz]$")
_CLASS = re.compile(r"^([a-z]+?)(\d+[lr]?)?$")
# default drawing sizes [m] (length, width, height) when the Solution carries no geometry
DEFAULT_SIZES = {"carbody": (20.0, 2.8, 2.6), "bogie": (3.0, 2.2, 0.4), "wheelset": (0.3, 2.0, 0.86)}
COLORS = {"carbody": (70, 130, 180), "bogie": (90, 90, 90), "wheelset": (160, 60, 40)}


def signal_groups(names: list[str]) -> dict[str, list[str]]:
    """Entity path -> channel names in it (registry order), for all plottable channels."""
    groups: dict[str, list[str]] = defaultdict(list)
    for name in names:
        if name in ("t", "s") or _POSE.search(name) or "." not in name:
            continue
        comp, qty = name.split(".", 1)
        m = _CLASS.match(comp)
        cls = m.group(1) if m else comp
        groups[f"/signals/{cls}/{qty}"].append(name)
    return dict(groups)


def index_names(names: list[str]) -> list[str]:
    """Channels without a component (``t``, ``s``, ``v``): logged together under /signals/index."""
    return [n for n in names if "." not in n]


def series_name(name: str) -> str:
    """Series label inside a group: the component part of the channel name."""
    return name.split(".", 1)[0]


def blueprint(sol: Solution | None = None) -> rrb.Blueprint:
    """3-D view beside plots of wheel loads, pressures and valve flows; time panel on sim_time."""
    plots = [
        rrb.TimeSeriesView(origin="/signals/wheel/q", name="Wheel loads Q [N]"),
        rrb.TimeSeriesView(origin="/signals/wheel/y", name="Lateral forces Y [N]"),
        rrb.TimeSeriesView(origin="/signals/spring/p_a", name="Air spring pressure [Pa abs]"),
        rrb.TimeSeriesView(origin="/signals/spring/p_b", name="Reservoir pressure [Pa abs]"),
        rrb.TimeSeriesView(origin="/signals/lv/mdot", name="LV mass flow [kg/s]"),
        rrb.TimeSeriesView(origin="/signals/lv/theta", name="LV lever angle [rad]"),
    ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="/world", name="Vehicle"),
            rrb.Grid(*plots),
            column_shares=[2, 3],
        ),
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=True,
    )


class RecordingWriter:
    """Writes a run into a Rerun recording, as a whole or block by block (live).

    Parameters
    ----------
    path : str or Path, optional
        ``.rrd`` file to save to.
    grpc : rr.GrpcServerSink, optional
        Live sink (bind it to 127.0.0.1).
    connect_url : str, optional
        Push to a viewer that is already running (``rerun+http://127.0.0.1:9876/proxy``).
    decimate : int
        Keep every ``decimate``-th row in the recording (Parquet is never decimated).
    """

    def __init__(self, path: str | Path | None = None, *, grpc: Any = None,
                 connect_url: str | None = None, decimate: int = 1, strict: bool = False,
                 recording_id: str | None = None) -> None:
        self.rec = rr.RecordingStream("railviz", recording_id=recording_id or str(uuid.uuid4()))
        self.path = Path(path) if path else None
        self.decimate = max(1, int(decimate))
        self.strict = strict
        self._row = 0
        self._static_done = False
        sinks = []
        if self.path:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.path)))
        if grpc is not None:
            sinks.append(grpc)
        if connect_url:
            sinks.append(rr.GrpcSink(connect_url))
        if sinks:
            self.rec.set_sinks(*sinks)
        self.rec.send_blueprint(blueprint())

    # -- static --------------------------------------------------------------------------------
    def log_static(self, sol: Solution) -> None:
        """Track centre line and rails (with cant), body boxes, series names."""
        rec = self.rec
        track = sol.track
        if track is not None:
            s = np.linspace(0.0, track.length, max(200, int(track.length / 2.0)))
            o, R = track.frame(s)
            half = 0.5 * track.contact_distance
            left = o + half * R[:, :, 1]
            right = o - half * R[:, :, 1]
            rec.log("/world/track/centre", rr.LineStrips3D([o], colors=[(150, 150, 150)], radii=0.02),
                    static=True)
            rec.log("/world/track/rails", rr.LineStrips3D([left, right], colors=[(60, 60, 60)],
                                                          radii=0.04), static=True)
        geo = sol.geometry
        for body in BODIES:
            if f"{body}.pos_x" not in sol:
                continue
            cls = body.rstrip("0123456789")
            L, W, H = (geo.get(f"{cls}_length", DEFAULT_SIZES[cls][0]),
                       geo.get(f"{cls}_width", DEFAULT_SIZES[cls][1]),
                       geo.get(f"{cls}_height", DEFAULT_SIZES[cls][2]))
            rec.log(f"/world/vehicle/{body}/shape",
                    rr.Boxes3D(half_sizes=[(L / 2, W / 2, H / 2)], colors=[COLORS[cls]],
                               fill_mode="solid"), static=True)
        rec.log("/signals/index", rr.SeriesLines(names=index_names(sol.names)), static=True)
        for path, names in signal_groups(sol.names).items():
            rec.log(path, rr.SeriesLines(names=[series_name(n) for n in names]), static=True)
        self._static_done = True

    # -- time-varying --------------------------------------------------------------------------
    def send(self, sol: Solution) -> None:
        """Send the rows of ``sol`` (a whole run or the next block of one)."""
        if not self._static_done:
            self.log_static(sol)
        n = len(sol)
        idx = np.arange(self._row, self._row + n)
        keep = np.nonzero(idx % self.decimate == 0)[0]
        self._row += n
        if keep.size == 0:
            return
        t = sol["t"][keep]
        s_mm = np.round(sol["s"][keep] * 1e3).astype(np.int64)
        indexes = [rr.TimeColumn("sim_time", duration=t), rr.TimeColumn("distance_mm", sequence=s_mm)]
        groups = {"/signals/index": index_names(sol.names), **signal_groups(sol.names)}
        for path, names in groups.items():
            arr = np.column_stack([sol[nm][keep] for nm in names])
            self.rec.send_columns(path, indexes=indexes, columns=rr.Scalars.columns(scalars=arr),
                                  strict=self.strict)
        for body in BODIES:
            if f"{body}.pos_x" not in sol:
                continue
            pos = np.column_stack([sol[f"{body}.pos_{a}"][keep] for a in "xyz"])
            quat = np.column_stack([sol[f"{body}.quat_{a}"][keep] for a in "xyzw"])  # rerun: xyzw
            self.rec.send_columns(
                f"/world/vehicle/{body}", indexes=indexes,
                columns=rr.Transform3D.columns(translation=pos, quaternion=quat), strict=self.strict,
            )

    def close(self) -> None:
        """Flush and write the footer."""
        self.rec.flush()
        self.rec.disconnect()


def write_rrd(sol: Solution, path: str | Path, decimate: int = 1, strict: bool = False) -> Path:
    """Write ``sol`` as a recording with its blueprint to ``path`` (temporary name, then rename)."""
    import os

    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    w = RecordingWriter(tmp, decimate=decimate, strict=strict)
    w.send(sol)
    w.close()
    os.replace(tmp, path)
    return path


def read_rrd(path: str | Path) -> Solution:
    """Rebuild the wide table of a recording written by :class:`RecordingWriter`.

    Returns a Solution with ``t``, ``s`` and every logged channel, in SI units as logged
    (scalars exactly; body poses to the float32 precision Rerun stores transforms in).
    """
    cols: dict[str, dict[int, float]] = defaultdict(dict)
    names_of: dict[str, list[str]] = {}
    t_of: dict[int, float] = {}
    s_of: dict[int, int] = {}
    poses: dict[str, dict[int, tuple]] = defaultdict(dict)
    for chunk in rr.chunk.RrdReader(str(path)).stream():
        entity = chunk.entity_path
        batch = chunk.to_record_batch()
        fields = batch.schema.names
        if entity.startswith("/world/vehicle/") and "Transform3D:translation" in fields:
            body = entity.rsplit("/", 1)[1]
            t = batch.column("sim_time").cast("int64").to_numpy()
            tr = batch.column("Transform3D:translation").to_pylist()
            qu = batch.column("Transform3D:quaternion").to_pylist()
            for ti, p3, q4 in zip(t, tr, qu, strict=True):
                poses[body][int(ti)] = (*p3[0], q4[0][3], *q4[0][:3])
        elif entity.startswith("/signals/"):
            if "SeriesLines:names" in fields:
                names_of[entity] = batch.column("SeriesLines:names").to_pylist()[0]
            if "Scalars:scalars" in fields and "sim_time" in fields:
                t = batch.column("sim_time").cast("int64").to_numpy()
                vals = batch.column("Scalars:scalars").to_pylist()
                d = batch.column("distance_mm").to_numpy()
                for ti, di, v in zip(t, d, vals, strict=True):
                    t_of[int(ti)] = ti * 1e-9
                    s_of[int(ti)] = int(di)
                    cols[entity][int(ti)] = v
    keys = sorted(t_of)
    data: dict[str, np.ndarray] = {"t": np.array([t_of[k] for k in keys]),
                                   "s": np.array([s_of[k] * 1e-3 for k in keys])}
    if "/signals/index" in cols:
        idx = np.array([cols["/signals/index"][k] for k in keys], dtype=float)
        for j, name in enumerate(names_of.get("/signals/index", [])):
            data[name] = idx[:, j]
    for entity, rows in cols.items():
        if entity == "/signals/index":
            continue
        qty = entity.split("/", 3)[3]
        comps = names_of.get(entity, [])
        arr = np.array([rows[k] for k in keys], dtype=float)
        for j, comp in enumerate(comps):
            name = f"{comp}.{qty}"
            if name in CHANNELS:
                data[name] = arr[:, j]
    for body, rows in poses.items():  # stored as float32 by Rerun
        arr = np.array([rows[k] for k in keys], dtype=float)
        for j, comp in enumerate(("pos_x", "pos_y", "pos_z", "quat_w", "quat_x", "quat_y", "quat_z")):
            data[f"{body}.{comp}"] = arr[:, j]
    return Solution(data)
