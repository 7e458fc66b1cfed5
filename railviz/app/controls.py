"""The web app's controls: inputs in display units, their valid ranges, and the edits they make.

Every input offers only valid values, and what is typed is checked at the field: a message in
plain words appears right below the input (:attr:`Controls.notes`), and no run starts while any
field is wrong. :func:`validate` turns the page's values into the edits of the chosen scenario
file (dotted keys, as ``railviz run --set``); :mod:`railviz.app.record` writes the edited file,
which is what runs.

=====================  ==================================================  =========
input                  meaning                                             unit
=====================  ==================================================  =========
Curve radius           radius of the circular curve (magnitude)            m
Direction              left- or right-hand curve                           -
Cant                   superelevation of the outer rail                    mm
Transition length      length of each clothoid transition                  m
Curve length           length of the circular curve                        m
Speed                  vehicle speed (up to the cant-deficiency limit)     km/h
LV n offset            initial lever offset theta_0 of levelling valve n   deg
Creep law, mu          creep force law, friction coefficient               -
Bogie angle            rig: largest bogie yaw relative to the carbody      deg
Lateral force          rig: largest lateral force on the carbody           kN
Rotation/force times   rig: break points of the two programmes             s
=====================  ==================================================  =========

Speed limit: the cant deficiency d = G_c V^2 / (g R) - C (G_c the distance between the rail
contact lines) is usually kept below 150 mm (the warning band starts there); the hard limit is
where a rigid vehicle's inner wheels unload fully, d_max = G_c^2 / (2 h), h the carbody's centre
of gravity above the rail (a quasi-static estimate: the suspension's roll lowers it).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import viser

from solver import DataFileError, Scenario
from solver.constants import g
from solver.datafile import read_toml
from solver.scenario import CREEP_LAWS
from solver.track import CANT_MAX, R_MIN

__all__ = [
    "DEFAULT_DEAD_ZONE_DEG",
    "USUAL_DEFICIENCY_MM",
    "Controls",
    "InputError",
    "UIValues",
    "build_controls",
    "cant_deficiency_mm",
    "curve_values",
    "dead_zone_deg",
    "describe",
    "set_marks",
    "speed_limits",
    "validate",
    "vehicle_sets",
]

DEFAULT_DEAD_ZONE_DEG = 1.5  # [deg] shown until the vehicle parameter set carries its own
USUAL_DEFICIENCY_MM = 150.0  # [mm] usual cant-deficiency limit: the warning band starts here
DEFAULT_H_COG = 1.45  # [m] carbody centre of gravity above rail when the set has none
_PARAMETER_SETS = Path(__file__).resolve().parents[2] / "solver" / "parameter_sets"
LABELS = {
    "scenario": "Scenario",
    "vehicle": "Vehicle",
    "radius": "Curve radius [m]",
    "direction": "Direction",
    "cant": "Cant [mm]",
    "transition": "Transition length [m]",
    "curve": "Curve length [m]",
    "speed": "Speed [km/h]",
    "creep_law": "Creep law",
    "mu": "Friction coefficient mu",
    "bogie_angle": "Bogie angle [deg]",
    "lateral_force": "Lateral force [kN]",
    "yaw_times": "Bogie rotation times [s]",
    "force_times": "Lateral force times [s]",
}
# field -> (lowest, highest, unit as written in messages)
RANGES: dict[str, tuple[float, float, str]] = {
    "radius": (R_MIN, 20000.0, "m"),
    "cant": (0.0, CANT_MAX * 1000.0, "mm"),
    "transition": (1.0, 1000.0, "m"),
    "curve": (1.0, 5000.0, "m"),
    "mu": (0.05, 1.0, ""),
    "bogie_angle": (0.0, 10.0, "°"),
    "lateral_force": (-200.0, 200.0, "kN"),
}
TEXT_FIELDS = ("radius", "cant", "transition", "curve", "mu", "bogie_angle", "lateral_force",
               "yaw_times", "force_times")


class InputError(ValueError):
    """A value in the page is not acceptable: ``field`` names the input, the message says why."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


def lv_label(j: int, dead_zone: float) -> str:
    """Label of LV offset slider ``j`` (1-4) with its dead zone half-width [deg]."""
    return f"LV{j} offset [deg] (DZ ±{dead_zone:g}°)"


def _fmt(x: float) -> str:
    return f"{x:,.6g}".replace(",", " ")


def _range_text(name: str) -> str:
    lo, hi, unit = RANGES[name]
    return f"{_fmt(lo)} to {_fmt(hi)}{' ' + unit if unit and unit != '°' else unit}"


def parse_number(name: str, value: Any) -> float:
    """The number typed into field ``name``, inside its range; raises InputError in user words."""
    text = str(value).strip().replace(",", ".") if isinstance(value, str) else value
    if isinstance(text, str) and text == "":
        raise InputError(name, f"Enter a number ({_range_text(name)}).")
    try:
        x = float(text)
    except (TypeError, ValueError):
        shown = str(value)[:20]
        raise InputError(name, f"“{shown}” is not a number (allowed: {_range_text(name)}).") from None
    if not math.isfinite(x):
        raise InputError(name, f"Enter a finite number ({_range_text(name)}).")
    lo, hi, unit = RANGES[name]
    u = f" {unit}" if unit and unit != "°" else unit
    if x < lo:
        extra = " For a right-hand curve pick it under Direction." if name == "radius" and x < 0 else ""
        raise InputError(name, f"{_fmt(x)}{u} is too small (allowed: {_range_text(name)}).{extra}")
    if x > hi:
        raise InputError(name, f"{_fmt(x)}{u} is too large (allowed: {_range_text(name)}).")
    return x


def parse_times(name: str, value: Any, count: int) -> list[float]:
    """Break points typed as ``"0, 10, 40, ..."`` [s]: ``count`` of them, rising, from 0."""
    parts = [p for p in str(value).replace(";", " ").replace(",", " ").split() if p]
    if len(parts) != count:
        raise InputError(name, f"Give {count} times in seconds, separated by commas "
                         f"(e.g. 0, 10, 40, ...); found {len(parts)}.")
    try:
        ts = [float(p) for p in parts]
    except ValueError:
        raise InputError(name, "Times must be numbers in seconds, separated by commas.") from None
    if not all(math.isfinite(t) for t in ts) or ts[0] < 0.0 or ts[-1] > 1e5:
        raise InputError(name, "Times must lie between 0 and 100 000 s.")
    if any(b <= a for a, b in zip(ts, ts[1:], strict=False)):
        raise InputError(name, "Each time must be later than the one before.")
    return ts


def cant_deficiency_mm(speed_kmh: float, radius: float, cant_mm: float, G_c: float) -> float:
    """Cant deficiency [mm] (negative: cant excess) at ``speed_kmh`` on radius [m], cant [mm]."""
    V = speed_kmh / 3.6
    return G_c * V * V / (g * radius) * 1000.0 - cant_mm


def speed_limits(radius: float, cant_mm: float, G_c: float, h_cog: float) -> tuple[float, float, float]:
    """(usual limit, hard limit [km/h], hard deficiency [mm]) on radius [m] with cant [mm]."""
    d_hard = G_c * G_c / (2.0 * h_cog) * 1000.0  # [mm]

    def v(d_mm: float) -> float:
        return 3.6 * math.sqrt(max(cant_mm + d_mm, 0.0) / 1000.0 * g * radius / G_c)

    return v(USUAL_DEFICIENCY_MM), v(d_hard), d_hard


@functools.lru_cache(maxsize=32)
def carbody_cog_height(vehicle: str) -> float:
    """Carbody centre of gravity above rail [m] from the parameter set (``[carbody] h_cog``)."""
    path = Path(vehicle) if vehicle.endswith(".toml") else _PARAMETER_SETS / f"{vehicle}.toml"
    try:
        h = read_toml(path).get("carbody", {}).get("h_cog")
    except DataFileError:
        h = None
    return float(h) if isinstance(h, int | float) and h > 0 else DEFAULT_H_COG


@dataclass(frozen=True)
class UIValues:
    """The values of the inputs as the page holds them (text fields as typed).

    Parameters
    ----------
    scenario : str
        Scenario file path (one the page offers).
    vehicle : str
        Parameter set name.
    radius, cant_mm, transition_length, curve_length, mu : str or float
        As typed: curve radius magnitude [m], cant [mm], element lengths [m], friction [-].
    direction : str
        ``"left"`` or ``"right"``.
    speed_kmh : float
        Speed [km/h].
    lv_offset_deg : tuple of 4 float
        LV offsets [deg].
    creep_law : str
        Creep force law name.
    edit_track : bool
        True if the inputs define the track (single-curve scenarios); False keeps the file's.
    is_rig : bool
        True for a rig programme (the rig inputs apply).
    bogie_angle, lateral_force, yaw_times, force_times : str or float
        Rig inputs as typed: deg, kN, and the two lists of break points [s].
    dead_zone : float
        LV dead zone half-width [deg].
    contact_distance, h_cog : float
        G_c [m] of the track and carbody centre of gravity height [m] (for the speed limit).
    """

    scenario: str
    vehicle: str
    radius: Any
    direction: str
    cant_mm: Any
    transition_length: Any
    curve_length: Any
    speed_kmh: float
    lv_offset_deg: tuple[float, float, float, float]
    creep_law: str
    mu: Any
    edit_track: bool = True
    is_rig: bool = False
    bogie_angle: Any = 4.0
    lateral_force: Any = 20.0
    yaw_times: Any = ""
    force_times: Any = ""
    dead_zone: float = DEFAULT_DEAD_ZONE_DEG
    contact_distance: float = 1.1299
    h_cog: float = DEFAULT_H_COG


@dataclass
class Checked:
    """What :func:`validate` found: the edits (dotted keys -> values), per-field errors and
    warnings (field -> message), and the parsed numbers (field -> value, display units)."""

    edits: dict[str, Any] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)
    warnings: dict[str, str] = field(default_factory=dict)
    numbers: dict[str, Any] = field(default_factory=dict)


def _speed_note(c: Checked, v: UIValues) -> None:
    """The speed check: a hard limit (error) and a warning band beyond the usual limit."""
    R, C = c.numbers.get("radius"), c.numbers.get("cant")
    speed = float(v.speed_kmh)
    if R is None or C is None:
        return
    usual, hard, d_hard = speed_limits(R, C, v.contact_distance, v.h_cog)
    d = cant_deficiency_mm(speed, R, C, v.contact_distance)
    if speed > hard + 1e-9:
        c.errors["speed"] = (f"{speed:g} km/h is over the limit of {hard:.0f} km/h on this curve: "
                             f"cant deficiency {d:.0f} mm, the inner wheels would unload fully "
                             f"(from {d_hard:.0f} mm).")
    elif d > USUAL_DEFICIENCY_MM:
        c.warnings["speed"] = (f"Cant deficiency {d:.0f} mm: above the usual "
                               f"{USUAL_DEFICIENCY_MM:.0f} mm ({usual:.0f} km/h); the limit is "
                               f"{hard:.0f} km/h.")
    else:
        word = "deficiency" if d >= 0 else "excess"
        c.warnings["speed_info"] = (f"Cant {word} {abs(d):.0f} mm (usual limit {usual:.0f} km/h, "
                                    f"hard limit {hard:.0f} km/h).")


def validate(v: UIValues, base: dict[str, Any] | None = None) -> Checked:
    """Check every field of ``v``; the edits of the scenario file ``base`` (its parsed TOML)."""
    c = Checked()

    def number(name: str, value: Any) -> None:
        try:
            c.numbers[name] = parse_number(name, value)
        except InputError as err:
            c.errors[name] = str(err)

    for j, x in enumerate(v.lv_offset_deg, start=1):
        if not (isinstance(x, int | float) and math.isfinite(x)) or abs(x) > v.dead_zone + 1e-9:
            c.errors[f"lv{j}"] = (f"LV{j}: {x} ° is outside the dead zone ±{v.dead_zone:g}° "
                                  "(the valve would be open from the start).")
    number("mu", v.mu)
    if v.creep_law not in CREEP_LAWS:
        c.errors["creep_law"] = f"Choose one of: {', '.join(CREEP_LAWS)}."
    c.edits.update({"scenario.vehicle": v.vehicle, "solver.creep_law": v.creep_law,
                    "lv.offset_deg": [float(x) for x in v.lv_offset_deg]})
    if "mu" in c.numbers:
        c.edits["solver.mu"] = c.numbers["mu"]
    if v.edit_track:
        for name, value in (("radius", v.radius), ("cant", v.cant_mm),
                            ("transition", v.transition_length), ("curve", v.curve_length)):
            number(name, value)
        _speed_note(c, v)
        if not c.errors:
            n = c.numbers
            c.edits.update({
                "track.elements[1].length": n["transition"], "track.elements[3].length": n["transition"],
                "track.elements[2].length": n["curve"],
                "track.elements[2].radius": n["radius"] if v.direction == "left" else -n["radius"],
                "track.elements[2].cant": n["cant"] / 1000.0,
                "track.speed_kmh": float(v.speed_kmh),
            })
            for k, e in enumerate((base or {}).get("track", {}).get("elements", []) or []):
                if isinstance(e, dict) and "speed_kmh" in e:
                    c.edits[f"track.elements[{k}].speed_kmh"] = float(v.speed_kmh)
    if v.is_rig:
        _rig_edits(c, v, base or {})
    return c


def _rig_edits(c: Checked, v: UIValues, base: dict[str, Any]) -> None:
    rig = base.get("rig", {})
    yaw, force = rig.get("bogie_yaw", {}), rig.get("carbody_lateral_force", {})
    for name, value in (("bogie_angle", v.bogie_angle), ("lateral_force", v.lateral_force)):
        try:
            c.numbers[name] = parse_number(name, value)
        except InputError as err:
            c.errors[name] = str(err)
    times = {}
    for name, value, prog in (("yaw_times", v.yaw_times, yaw), ("force_times", v.force_times, force)):
        try:
            times[name] = parse_times(name, value, len(prog.get("t", [])))
        except InputError as err:
            c.errors[name] = str(err)
    if c.errors:
        return

    def scaled(values: list[float], peak: float) -> list[float]:
        top = max((abs(x) for x in values), default=0.0)
        return [float(x) * peak / top if top > 0 else float(x) for x in values]

    c.edits.update({
        "rig.bogie_yaw.value_deg": scaled(yaw.get("value_deg", []), c.numbers["bogie_angle"]),
        "rig.carbody_lateral_force.value": scaled(force.get("value", []),
                                                  1000.0 * c.numbers["lateral_force"]),
        "rig.bogie_yaw.t": times["yaw_times"],
        "rig.carbody_lateral_force.t": times["force_times"],
        "rig.duration": max(float(rig.get("duration", 0.0)), times["yaw_times"][-1],
                            times["force_times"][-1]),
    })


def describe(v: UIValues) -> str:
    """The run's inputs in one line (display units)."""
    parts = []
    if v.edit_track:
        parts.append(f"R {v.radius} m {v.direction}, cant {v.cant_mm} mm, transitions "
                     f"{v.transition_length} m, curve {v.curve_length} m, {v.speed_kmh:g} km/h")
    if v.is_rig:
        parts.append(f"bogie angle {v.bogie_angle}°, lateral force {v.lateral_force} kN, rotation "
                     f"at {v.yaw_times} s, force at {v.force_times} s")
    parts.append("LV " + "/".join(f"{x:+.1f}" for x in v.lv_offset_deg) + "°")
    parts.append(f"{v.creep_law}, mu {v.mu}")
    parts.append(v.vehicle)
    return "; ".join(parts)


def curve_values(sc: Scenario) -> dict[str, Any] | None:
    """Display values of a single-curve scenario's track, or None if the track is not one."""
    tr = sc.track
    if tr is None:
        return None
    kinds = [e.kind for e in tr.elements]
    if kinds != ["tangent", "transition", "curve", "transition", "tangent"]:
        return None
    if tr.elements[1].length != tr.elements[3].length:
        return None
    c = tr.elements[2]
    if tr.elements[0].V != c.V or c.V != tr.elements[4].V:
        return None
    R = 1.0 / c.kappa0
    return {"radius": abs(R), "direction": "left" if R > 0 else "right", "cant_mm": abs(c.C0) * 1000.0,
            "transition_length": tr.elements[1].length, "curve_length": c.length,
            "speed_kmh": c.V * 3.6}


def _find_key(d: Any, names: tuple[str, ...]) -> float | None:
    if isinstance(d, dict):
        for k, v in d.items():
            if k in names and isinstance(v, int | float):
                return float(v)
            found = _find_key(v, names)
            if found is not None:
                return found
    elif isinstance(d, list):
        for item in d:
            found = _find_key(item, names)
            if found is not None:
                return found
    return None


def dead_zone_deg(vehicle: str, override_rad: float | None = None) -> float:
    """LV dead zone half-width [deg]: the scenario's override, else the vehicle parameter set's
    ``dead_zone``/``theta_dz`` key [rad] if it has one, else :data:`DEFAULT_DEAD_ZONE_DEG`."""
    if override_rad is not None:
        return round(math.degrees(override_rad), 3)
    path = Path(vehicle) if vehicle.endswith(".toml") else _PARAMETER_SETS / f"{vehicle}.toml"
    try:
        found = _find_key(read_toml(path), ("dead_zone", "theta_dz", "lv_dead_zone"))
    except DataFileError:
        found = None
    return DEFAULT_DEAD_ZONE_DEG if found is None else round(math.degrees(found), 3)


def vehicle_sets() -> list[str]:
    """Names of the shipped vehicle parameter sets that can run here: a ``[carbody]`` table and
    an air suspension (``NAME_air.toml``, which the co-simulation needs)."""
    out = []
    for p in sorted(_PARAMETER_SETS.glob("*.toml")):
        if not p.with_name(f"{p.stem}_air.toml").is_file():
            continue
        try:
            if "carbody" in read_toml(p):
                out.append(p.stem)
        except DataFileError:
            continue
    return out or ["narrow_gauge_emu"]




@dataclass
class Controls:
    """Handles of every control (named after the input); ``notes`` holds the message shown
    below each field (field name -> markdown handle)."""

    scenario: Any
    vehicle: Any
    track_note: Any
    run_name: Any
    curve_form: Any
    radius: Any
    direction: Any
    cant: Any
    transition: Any
    curve: Any
    speed: Any
    rig_folder: Any
    rig_form: Any
    bogie_angle: Any
    lateral_force: Any
    yaw_times: Any
    force_times: Any
    lv: list[Any]
    creep_law: Any
    mu: Any
    run: Any
    stop: Any
    auto_run: Any
    progress: Any
    status: Any
    scrub: Any
    play: Any
    follow: Any
    key_figures: Any
    notes: dict[str, Any] = field(default_factory=dict)
    save: Any = None
    rerun: Any = None
    files: Any = None
    paths: dict[str, str] = field(default_factory=dict)  # scenario label -> file
    dead_zone: float = DEFAULT_DEAD_ZONE_DEG
    contact_distance: float = 1.1299
    is_rig: bool = False

    @property
    def text_inputs(self) -> list[Any]:
        """Typed fields: a run starts when they are committed (Enter, or a pause in typing)."""
        return [self.radius, self.cant, self.transition, self.curve, self.mu, self.bogie_angle,
                self.lateral_force, self.yaw_times, self.force_times]

    @property
    def slider_inputs(self) -> list[Any]:
        return [self.speed, *self.lv]

    @property
    def choice_inputs(self) -> list[Any]:
        return [self.vehicle, self.direction, self.creep_law]

    @property
    def inputs(self) -> list[Any]:
        """Every control whose change starts a run."""
        return [*self.choice_inputs, *self.slider_inputs, *self.text_inputs]

    @property
    def track_inputs(self) -> list[Any]:
        return [self.radius, self.direction, self.cant, self.transition, self.curve, self.speed]

    def field_of(self, handle: Any) -> str | None:
        """The field name of an input handle (the keys of :attr:`notes`)."""
        names = {id(self.radius): "radius", id(self.cant): "cant", id(self.transition): "transition",
                 id(self.curve): "curve", id(self.speed): "speed", id(self.mu): "mu",
                 id(self.bogie_angle): "bogie_angle", id(self.lateral_force): "lateral_force",
                 id(self.yaw_times): "yaw_times", id(self.force_times): "force_times"}
        names.update({id(h): f"lv{j}" for j, h in enumerate(self.lv, start=1)})
        return names.get(id(handle))

    def values(self, h_cog: float = DEFAULT_H_COG) -> UIValues:
        """Current values (only the scenario and vehicle are checked here: they must be ones the
        page offers, so no client can name a file)."""
        label, vehicle = str(self.scenario.value), str(self.vehicle.value)
        if label not in self.paths:
            raise InputError("scenario", f"Choose one of the offered scenarios: {', '.join(self.paths)}.")
        if vehicle not in tuple(self.vehicle.options):
            raise InputError("vehicle", f"Choose one of the offered vehicles: "
                             f"{', '.join(self.vehicle.options)}.")
        return UIValues(
            scenario=self.paths[label], vehicle=vehicle,
            radius=self.radius.value, direction=str(self.direction.value), cant_mm=self.cant.value,
            transition_length=self.transition.value, curve_length=self.curve.value,
            speed_kmh=float(self.speed.value), lv_offset_deg=tuple(float(h.value) for h in self.lv),
            creep_law=str(self.creep_law.value), mu=self.mu.value,
            edit_track=not self.radius.disabled, is_rig=self.is_rig,
            bogie_angle=self.bogie_angle.value, lateral_force=self.lateral_force.value,
            yaw_times=self.yaw_times.value, force_times=self.force_times.value,
            dead_zone=self.dead_zone, contact_distance=self.contact_distance, h_cog=h_cog,
        )


def _note(gui: Any) -> Any:
    return gui.add_markdown("", visible=False)


def build_controls(gui: Any, scenarios: dict[str, str], initial: str,
                   dead_zone: float = DEFAULT_DEAD_ZONE_DEG) -> Controls:
    """Add the folders of controls to ``gui`` (a tab's ``client.gui``, or ``server.gui``).

    Parameters
    ----------
    scenarios : dict
        Label shown -> scenario file path.
    initial : str
        Label of the scenario selected first.
    dead_zone : float
        LV dead zone half-width [deg]: the range of the LV sliders.
    """
    gui.configure_theme(control_width="large", show_share_button=False, show_logo=False)
    notes: dict[str, Any] = {}
    with gui.add_folder("Scenario"):
        scenario = gui.add_dropdown(LABELS["scenario"], list(scenarios), initial_value=initial)
        vehicles = vehicle_sets()
        vehicle = gui.add_dropdown(LABELS["vehicle"], vehicles, initial_value=vehicles[0])
        track_note = gui.add_markdown("", visible=False)
        run_name = gui.add_markdown("")
    with gui.add_form("Curve (Enter applies)") as curve_form:
        radius = gui.add_text(LABELS["radius"], "160", hint=f"{_range_text('radius')}; the side "
                              "is chosen under Direction")
        notes["radius"] = _note(gui)
        direction = gui.add_dropdown(LABELS["direction"], ("left", "right"), initial_value="left")
        cant = gui.add_text(LABELS["cant"], "105", hint=_range_text("cant"))
        notes["cant"] = _note(gui)
        transition = gui.add_text(LABELS["transition"], "50", hint=_range_text("transition"))
        notes["transition"] = _note(gui)
        curve = gui.add_text(LABELS["curve"], "100", hint=_range_text("curve"))
        notes["curve"] = _note(gui)
        speed = gui.add_slider(LABELS["speed"], min=1.0, max=120.0, step=1.0, initial_value=10.0,
                               hint="up to the cant-deficiency limit of this curve")
        notes["speed"] = gui.add_markdown("")
    with gui.add_folder("Rig programme", visible=False) as rig_folder, \
            gui.add_form("Rig (Enter applies)") as rig_form:
        bogie_angle = gui.add_text(LABELS["bogie_angle"], "4", hint="largest bogie yaw relative "
                                   f"to the carbody ({_range_text('bogie_angle')})")
        notes["bogie_angle"] = _note(gui)
        lateral_force = gui.add_text(LABELS["lateral_force"], "20", hint="largest lateral force "
                                     f"on the carbody, + left ({_range_text('lateral_force')})")
        notes["lateral_force"] = _note(gui)
        yaw_times = gui.add_text(LABELS["yaw_times"], "", hint="break points of the bogie "
                                 "rotation (hold, rotate, hold, rotate back, hold)")
        notes["yaw_times"] = _note(gui)
        force_times = gui.add_text(LABELS["force_times"], "", hint="break points of the lateral "
                                   "force (hold, raise, hold, release, hold)")
        notes["force_times"] = _note(gui)
    with gui.add_folder("Levelling valves"):
        marks = ((-dead_zone, f"-{dead_zone:g}"), (0.0, "0"), (dead_zone, f"+{dead_zone:g}"))
        sides = {1: "front bogie, right", 2: "front bogie, left", 3: "rear bogie, right",
                 4: "rear bogie, left"}
        lv = []
        for j in range(1, 5):
            lv.append(gui.add_slider(
                lv_label(j, dead_zone), min=-dead_zone, max=dead_zone, step=0.1, initial_value=0.0,
                marks=marks, hint=f"LV{j} ({sides[j]}): initial lever offset, + towards supply; "
                f"offsets stay inside the dead zone ±{dead_zone:g}°, where the valve is closed"))
            notes[f"lv{j}"] = _note(gui)
    with gui.add_folder("Contact", expand_by_default=False):
        creep_law = gui.add_dropdown(LABELS["creep_law"], CREEP_LAWS, initial_value=CREEP_LAWS[0])
        mu = gui.add_text(LABELS["mu"], "0.3", hint=_range_text("mu"))
        notes["mu"] = _note(gui)
    with gui.add_folder("Run"):
        run = gui.add_button("Run", icon=viser.Icon.PLAYER_PLAY)
        stop = gui.add_button("Stop", color="red", icon=viser.Icon.PLAYER_STOP)
        auto_run = gui.add_checkbox("Run on change", True)
        progress = gui.add_progress_bar(0.0, animated=False)
        status = gui.add_markdown("Starting ...")
    with gui.add_folder("Replay"):
        scrub = gui.add_slider("Position [m]", min=0.0, max=1.0, step=0.1, initial_value=0.0)
        play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
        follow = gui.add_checkbox("Follow vehicle", True)
    key_figures = None  # the workspace's table (railviz.app.layout), set by the session
    return Controls(scenario, vehicle, track_note, run_name, curve_form, radius, direction, cant,
                    transition, curve, speed, rig_folder, rig_form, bogie_angle, lateral_force,
                    yaw_times, force_times, lv, creep_law, mu, run, stop, auto_run, progress,
                    status, scrub, play, follow, key_figures, notes=notes, paths=dict(scenarios),
                    dead_zone=dead_zone)


def set_marks(slider: Any, marks: tuple[tuple[float, str], ...]) -> None:
    """Change the labelled marks under a slider (viser 1.1 has no public setter for them)."""
    from viser._messages import GuiSliderMark

    slider._marks = tuple(GuiSliderMark(value=float(v), label=str(label)) for v, label in marks)


def add_save_controls(gui: Any, c: Controls) -> None:
    """The Save / Rerun folder (added after the plots so it sits at the bottom)."""
    with gui.add_folder("Save"):
        c.save = gui.add_button("Save and download (.zip)", icon=viser.Icon.DEVICE_FLOPPY,
                                hint="scenario file of these inputs, summary, figures, Parquet "
                                "and .rrd, as railviz run writes them")
        c.rerun = gui.add_button("Open in Rerun", icon=viser.Icon.EXTERNAL_LINK)
        c.files = gui.add_markdown("")


def scenario_display(sc: Scenario) -> dict[str, Any]:
    """Values of the inputs for a loaded scenario (display units; text fields as text)."""
    out: dict[str, Any] = {"lv": [round(math.degrees(x), 1) for x in sc.lv_offset],
                           "vehicle": sc.vehicle, "creep_law": sc.solver.creep_law,
                           "mu": f"{sc.solver.mu:g}"}
    vals = curve_values(sc)
    if vals is not None:
        out.update(radius=f"{vals['radius']:g}", direction=vals["direction"],
                   cant=f"{vals['cant_mm']:g}", transition=f"{vals['transition_length']:g}",
                   curve=f"{vals['curve_length']:g}", speed=float(round(vals["speed_kmh"])))
    if sc.rig is not None:
        r = sc.rig
        out.update(bogie_angle=f"{math.degrees(float(max(abs(r.psi_b)))):g}",
                   lateral_force=f"{float(r.F_y[abs(r.F_y).argmax()]) / 1000.0:g}",
                   yaw_times=", ".join(f"{t:g}" for t in r.t_yaw),
                   force_times=", ".join(f"{t:g}" for t in r.t_force))
    return out
