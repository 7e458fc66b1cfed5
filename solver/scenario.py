"""Scenario files -> typed Scenario objects.

A scenario is one TOML file: the track (inline ``[track]`` or ``track = "file.toml"``) or a rig
programme (``[rig]``), and the tables below. Every table is optional except the track or rig;
defaults are the paper's settings. Overrides (``load_scenario(path, **{"lv.offset_deg":
[...]})`` or ``railviz run --set solver.h_a=5e-4``) are applied to the parsed TOML before it is
checked, so they get the same messages and ranges as the file.

Tables and keys
---------------
=====================  ==========================================================  ========
key                    meaning                                                     unit
=====================  ==========================================================  ========
scenario.name          label                                                       -
scenario.vehicle       parameter set name (``solver/parameter_sets/NAME.toml``)    -
scenario.s_start       carbody start position on the track                         m
scenario.s_end         end position (default: track length)                        m
lv.offset_deg          initial lever offsets theta_0 of LV 1..4 (+ towards supply) deg
lv.dead_zone_deg       override of the LV dead zone half-width                     deg
air.kappa              override of the polytropic index (1.0 .. 1.4)               -
solver.h_v_max         vehicle step on constant-curvature sections                 s
solver.h_v_min         smallest vehicle step (halving stops here)                  s
solver.h_v_transition  vehicle step on transitions and near element boundaries     s
solver.h_a             RK4 step of the air (air_method rk4), at most 4 ms          s
solver.step_tol        vehicle step error control: estimated local error of any wheelset's
                       lateral displacement in one step; a step above it is taken again at
                       half the size, the size doubles back where the error allows (0: off) m
solver.tol_force       Newton residual tolerance                                   N
solver.tol_step        Newton step tolerance                                       m
solver.max_iter        Newton iterations per step                                  -
solver.creep_law       levi_chartet | johnson_vermeulen | polach                   -
solver.mu              friction coefficient                                        -
solver.coupling_iterations  n > 0: redo the air step with the solved vehicle state n times
                       in every step (strong coupling, converges to the monolithic solution
                       of the same equations); 0: only as ``exchange`` asks              -
solver.exchange        controlled (default): redo the air step where the coupling defect
                       exceeds ``exchange_tol``; explicit: the paper's exchange (Fig. 5)  -
solver.exchange_tol    coupling defect tolerance: largest change of any orifice, LV or
                       DPV flow caused by the inputs at q* against those at the solved q kg/s
solver.air_method      rodas3 (default): adaptive L-stable Rosenbrock (error-controlled,
                       steps of tens of ms); rk4: the paper's RK4 at step h_a            -
solver.air_rtol        rodas3: relative tolerance on the air masses                     -
solver.rates           bdf2 (default): second-order backward differences through the last
                       two solutions; backward: q_dot = (q - q_n)/h_v; paper: eq. (12),
                       q_dot = 2 (q - q_n)/h_v - q_dot_n                                  -
lv.flow_scale          factor on every LV flow characteristic (0: valves closed)        -
air.fault.vent_spring  air spring 1..4 vented through its LV exhaust (valve held fully
                       open to atmosphere) from ``air.fault.t_start`` [s]                -
output.decimate_rrd    keep every n-th step in the Rerun recording                 -
=====================  ==========================================================  ========
"""

from __future__ import annotations

import copy
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .datafile import SCENARIO_SECTIONS, Table, read_toml
from .errors import DataFileError
from .rig import RigProgramme, load_rig
from .track import Track, load_track

CREEP_LAWS = ("levi_chartet", "johnson_vermeulen", "polach")
EXCHANGES = ("controlled", "explicit")
AIR_METHODS = ("rk4", "rodas3")
RATES = ("backward", "paper", "bdf2")


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the co-simulation. Steps [s], tolerances [N], [m]."""

    h_v_max: float = 0.5
    h_v_min: float = 1e-3
    h_v_transition: float = 0.1
    h_a: float = 1e-3
    step_tol: float = 1e-5
    tol_force: float = 1e-3
    tol_step: float = 1e-9
    max_iter: int = 25
    creep_law: str = "levi_chartet"
    mu: float = 0.3
    coupling_iterations: int = 0
    exchange: str = "controlled"
    exchange_tol: float = 2e-4
    rates: str = "bdf2"
    air_method: str = "rodas3"
    air_rtol: float = 1e-7


@dataclass
class Scenario:
    """One runnable case.

    Parameters
    ----------
    name : str
        Label (file stem if the file gives none).
    vehicle : str
        Parameter set name or path.
    track : Track or None
        Route for travelling runs.
    rig : RigProgramme or None
        Programme for stationary rig runs (no travel).
    lv_offset : tuple of 4 float
        Initial LV lever offsets theta_0 [rad], LV 1..4, + towards supply.
    lv_dead_zone : float or None
        Override of the LV dead zone half-width [rad].
    kappa : float or None
        Override of the polytropic index [-].
    s_start, s_end : float
        Carbody travel range [m] (track runs).
    solver : SolverSettings
        Numerical settings.
    decimate_rrd : int
        Row decimation for recordings.
    lv_flow_scale : float
        Factor on the LV flow characteristics [-] (0: valves closed).
    vent : tuple (spring 1..4, t_start [s]) or None
        Fault: that spring vented through its LV exhaust from t_start.
    source : str
        File it came from; ``text`` its text (kept in the outputs' metadata).
    """

    name: str
    vehicle: str = "narrow_gauge_emu"
    track: Track | None = None
    rig: RigProgramme | None = None
    lv_offset: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    lv_dead_zone: float | None = None
    kappa: float | None = None
    lv_flow_scale: float = 1.0
    vent: tuple[int, float] | None = None
    s_start: float = 0.0
    s_end: float | None = None
    solver: SolverSettings = field(default_factory=SolverSettings)
    decimate_rrd: int = 1
    source: str = ""
    text: str = ""
    overrides: dict[str, Any] = field(default_factory=dict)

    @property
    def is_rig(self) -> bool:
        return self.rig is not None


_KEY_PART = re.compile(r"[A-Za-z0-9_-]+")


def override_path(key: str) -> list[str | int]:
    """``"track.elements[2].radius"`` or ``"track.elements.2.radius"`` -> [track, elements, 2,
    radius]: the one grammar of overrides (dotted keys; array elements by index)."""
    parts = re.sub(r"\[(\d+)\]", r".\1", key.strip()).split(".")
    if not parts or not all(_KEY_PART.fullmatch(p) for p in parts):
        raise DataFileError("--set", key, "malformed key (allowed: dotted keys such as "
                            "solver.h_a or track.elements.2.radius, or track.elements[2].radius)")
    return [int(p) if p.isdigit() else p for p in parts]


def _apply_override(data: dict[str, Any], key: str, value: Any, file: str) -> None:
    """Set ``key`` in the parsed file ``data``; refuses what the loaders could not apply."""
    parts = override_path(key)
    if len(parts) == 1:
        raise DataFileError("--set", key, "cannot replace a whole table or file reference; set "
                            f"one of its keys (e.g. {key}.NAME=VALUE or track.elements.2.radius=100)")
    d: Any = data
    for i, p in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(str(x) for x in parts[:i]) or "the file"
        if isinstance(d, list):
            if not isinstance(p, int):
                raise DataFileError("--set", key, f"{where} is an array: give an element index, "
                                    f"e.g. {where}.0")
            if not 0 <= p < len(d):
                raise DataFileError("--set", key, f"{where} has {len(d)} entries (allowed "
                                    f"index: 0..{len(d) - 1})")
        elif isinstance(d, dict):
            if isinstance(p, int):
                raise DataFileError("--set", key, f"{where} is a table, not an array")
        else:
            raise DataFileError("--set", key, f"cannot set: {where} is a value, not a table")
        if last:
            d[p] = value
        elif isinstance(d, dict):
            d = d.setdefault(p, {})
        else:
            d = d[p]


def parse_override(text: str) -> tuple[str, Any]:
    """``"solver.h_a=5e-4"`` -> ("solver.h_a", 0.0005); values are read as TOML values
    (numbers, true/false, "strings", [arrays]); bare words are taken as strings."""
    import tomllib

    if "=" not in text:
        raise DataFileError("--set", text, "expected KEY=VALUE, e.g. solver.h_a=5e-4")
    key, raw = (x.strip() for x in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def load_scenario(path: str | Path, **overrides: Any) -> Scenario:
    """Read a scenario file strictly; ``overrides`` map dotted keys to values.

    Raises
    ------
    DataFileError
        Naming the file, the key and the allowed range.
    """
    try:
        return _load_scenario(Path(path), overrides)
    except DataFileError as err:
        if err.file == "--set" or not overrides or err.problem.endswith("overrides)"):
            raise
        try:
            where = override_path(err.key)
        except DataFileError:
            raise err from None
        if any(override_path(k) == where[: len(override_path(k))] for k in overrides):
            raise type(err)(err.file, err.key, err.problem + " (value from --set)") from None
        if any(override_path(k)[0] == where[0] for k in overrides):
            raise type(err)(err.file, err.key, err.problem + " (after --set overrides)") from None
        raise


def _load_scenario(path: Path, overrides: dict[str, Any]) -> Scenario:
    data = read_toml(path)
    text = path.read_text(encoding="utf-8")
    _check_override_sections(data, overrides)
    for k, v in overrides.items():
        if override_path(k)[0] != "track":  # track overrides are applied by _load_track_from
            _apply_override(data, k, v, str(path))
    file = str(path)
    top = Table(data, file)
    for key in data:
        if key != "track" and key not in SCENARIO_SECTIONS:
            raise top.fail(key, f"unknown key (allowed: track, {', '.join(SCENARIO_SECTIONS)})")
    sc = top.table("scenario", default=None)
    name = sc.string("name", default=path.stem)
    vehicle = sc.string("vehicle", default="narrow_gauge_emu")
    sets = Path(__file__).with_name("parameter_sets")
    runnable = sorted(p.stem for p in sets.glob("*.toml") if p.with_name(p.stem + "_air.toml").is_file())
    if vehicle.endswith(".toml"):  # a parameter file: relative to the scenario file
        vp = Path(vehicle)
        vp = vp if vp.is_absolute() else (path.parent / vp)
        if not vp.is_file():
            raise sc.fail("vehicle", f"names {vehicle!r}, which is not a file (paths are relative "
                          "to the scenario file; or give a shipped set: "
                          f"{', '.join(runnable)})")
        vehicle = str(vp.resolve())
    elif vehicle not in runnable:
        why = (f"vehicle {vehicle!r} has no air suspension, which a scenario run needs"
               if (sets / f"{vehicle}.toml").is_file() else f"unknown vehicle {vehicle!r}")
        raise sc.fail("vehicle", f"{why} (allowed: {', '.join(runnable)}, "
                      "or a .toml path relative to the scenario file)")
    s_start = sc.number("s_start", lo=0.0, default=0.0, unit="m")
    s_end = sc.number("s_end", lo=0.0, lo_open=True, default=None, unit="m")
    sc.finish()

    track = rig = None
    if "rig" in data and "track" in data:
        raise top.fail("rig", "a scenario has either a track or a rig programme, not both")
    if "rig" in data:
        rig = load_rig(path, data)
    elif "track" in data:
        track = _load_track_from(path, data, overrides)
        if s_end is not None and s_end > track.length:
            raise top.fail("scenario.s_end", f"value {s_end:g} out of range (allowed: s_start < x <= "
                           f"{track.length:g} [m], the track length)")
        if s_start >= (s_end if s_end is not None else track.length):
            raise top.fail("scenario.s_start", "must lie before s_end / the end of the track")
    else:
        raise top.fail("track", "missing key (a [track] table, track = \"FILE\", or a [rig] table)")

    lv = top.table("lv", default=None)
    off = lv.numbers("offset_deg", length=4, lo=-10.0, hi=10.0, default=[0.0] * 4, unit="deg")
    dz = lv.number("dead_zone_deg", lo=0.0, hi=10.0, default=None, unit="deg")
    flow_scale = lv.number("flow_scale", lo=0.0, hi=100.0, default=1.0)
    lv.finish()
    air = top.table("air", default=None)
    kappa = air.number("kappa", lo=1.0, hi=1.4, default=None)
    vent = None
    if air.has("fault"):
        fa = air.table("fault")
        vent = (fa.integer("vent_spring", lo=1, hi=4),
                fa.number("t_start", lo=0.0, hi=1e5, default=0.0, unit="s"))
        fa.finish()
    air.finish()
    so = top.table("solver", default=None)
    d = SolverSettings()
    settings = SolverSettings(
        h_v_max=so.number("h_v_max", lo=1e-4, hi=10.0, default=d.h_v_max, unit="s"),
        h_v_min=so.number("h_v_min", lo=1e-6, hi=1.0, default=d.h_v_min, unit="s"),
        h_v_transition=so.number("h_v_transition", lo=1e-4, hi=10.0, default=d.h_v_transition, unit="s"),
        # RK4 is stable only for steps below ~2.8 x the fastest air time constant; the orifice
        # and valve time constants of the shipped networks are a few milliseconds
        h_a=so.number("h_a", lo=1e-6, hi=4e-3, default=d.h_a, unit="s"),
        # 10 um: a wheel load follows a wheelset's lateral displacement by up to ~4 kN/mm
        # where the wheelsets re-centre at the ends of curves
        step_tol=so.number("step_tol", lo=0.0, hi=1e-2, default=d.step_tol, unit="m"),
        tol_force=so.number("tol_force", lo=1e-9, hi=1e3, lo_open=True, default=d.tol_force, unit="N"),
        tol_step=so.number("tol_step", lo=1e-15, hi=1e-3, default=d.tol_step, unit="m"),
        max_iter=so.integer("max_iter", lo=1, hi=1000, default=d.max_iter),
        creep_law=so.choice("creep_law", CREEP_LAWS, default=d.creep_law),
        mu=so.number("mu", lo=0.01, hi=1.0, default=d.mu),
        coupling_iterations=so.integer("coupling_iterations", lo=0, hi=50,
                                       default=d.coupling_iterations),
        exchange=so.choice("exchange", EXCHANGES, default=d.exchange),
        # 2e-4 kg/s: a fifth of the 1 g/s that separates exchange ringing from physics here
        exchange_tol=so.number("exchange_tol", lo=1e-7, hi=1.0, default=d.exchange_tol,
                               unit="kg/s"),
        rates=so.choice("rates", RATES, default=d.rates),
        air_method=so.choice("air_method", AIR_METHODS, default=d.air_method),
        air_rtol=so.number("air_rtol", lo=1e-12, hi=1e-3, default=d.air_rtol),
    )
    so.finish()
    if settings.h_a > settings.h_v_max:
        raise so.fail("h_a", f"value {settings.h_a:g} out of range (allowed: x <= h_v_max = "
                      f"{settings.h_v_max:g} [s]; the air step must not exceed the vehicle step)")
    if settings.h_v_min > settings.h_v_max:
        raise so.fail("h_v_min", f"must not exceed h_v_max = {settings.h_v_max:g} s")
    out = top.table("output", default=None)
    decimate = out.integer("decimate_rrd", lo=1, hi=10000, default=1)
    out.finish()
    top.table("meta", default=None)  # free-form: read but not checked
    top.has("track") and top._read.add("track")  # read by load_track
    top.has("rig") and top._read.add("rig")  # read by load_rig
    for k in ("vehicle", "contact", "dynamic"):
        if k in data:
            raise top.fail(k, "not supported in scenario files yet (use scenario.vehicle)")
    top.finish()
    return Scenario(
        name=name, vehicle=vehicle, track=track, rig=rig,
        lv_offset=tuple(math.radians(x) for x in off),
        lv_dead_zone=None if dz is None else math.radians(dz), kappa=kappa,
        lv_flow_scale=flow_scale, vent=vent,
        s_start=s_start, s_end=s_end, solver=settings, decimate_rrd=decimate,
        source=str(path), text=text, overrides=dict(overrides),
    )


def _check_override_sections(data: dict[str, Any], overrides: dict[str, Any]) -> None:
    """Refuse overrides of a track on a rig scenario and of a rig on a track scenario."""
    for k in overrides:
        head = override_path(k)[0]
        if head == "track" and "rig" in data:
            raise DataFileError("--set", k, "this scenario is a rig programme and has no track "
                                "(allowed here: rig.*, scenario.*, lv.*, air.*, solver.*, output.*)")
        if head == "rig" and "rig" not in data:
            raise DataFileError("--set", k, "this scenario runs on a track and has no rig "
                                "programme (allowed here: track.*, scenario.*, lv.*, air.*, "
                                "solver.*, output.*)")


def _load_track_from(path: Path, data: dict[str, Any], overrides: dict[str, Any]) -> Track:
    if not any(override_path(k)[0] == "track" for k in overrides):
        return load_track(path)
    # overrides touch the track: apply them to the parsed track (inline, or the file it names)
    from .errors import TrackError
    from .track import parse_track

    merged = copy.deepcopy(data)
    file = str(path)
    if isinstance(merged.get("track"), str):
        ref = merged["track"]
        target = path.parent / ref
        if not target.is_file():
            raise DataFileError(file, "track", f"names {ref!r}, which is not a file next to this one")
        merged["track"] = read_toml(target, TrackError).get("track")
        file = str(target)
    for k, v in overrides.items():
        if override_path(k)[0] == "track":
            _apply_override(merged, k, v, file)
    t = Table({"track": merged["track"]}, file, "", TrackError).table("track")
    try:
        track = parse_track(t)
        t.finish()
    except DataFileError as err:
        raise type(err)(err.file, err.key, err.problem + " (after --set overrides)") from None
    return track


def dumps_toml(d: dict[str, Any], prefix: str = "") -> str:
    """TOML text of ``d`` (numbers, strings, bools, arrays, tables, arrays of tables); floats
    written as their shortest exact text, so the file reads back to the same values."""
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict) or (isinstance(v, list) and v and all(isinstance(x, dict) for x in v)):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_value(v)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v in tables:
        full = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            out += f"\n[{full}]\n" + dumps_toml(v, full)
        else:
            for item in v:
                out += f"\n[[{full}]]\n" + dumps_toml(item, full)
    return out


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"cannot write {v!r} to a scenario file")
        return repr(v)  # shortest text that reads back to the same float
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # JSON string escapes are valid TOML
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to a scenario file")
