"""Every web-app run is a record: the scenario file of its edited inputs, and the bundle of a run.

:func:`scenario_text` writes the full scenario TOML of the page's inputs: the chosen scenario
file with the edits applied (the same dotted keys as ``railviz run --set``) and the track
inlined, so the file stands alone. The app runs exactly that file (:func:`load_record`), so a
saved bundle is what ``railviz run scenario.toml`` writes: :func:`write_bundle` puts
``scenario.toml``, ``solution.parquet``, ``summary.json``, the figures and ``recording.rrd``
into a folder, with the Parquet metadata set the way ``railviz run`` sets it (the scenario
file by its name, ``scenario.toml``: ``railviz run <bundle>/scenario.toml --no-zero-offset``
reproduces ``solution.parquet`` byte for byte from any working folder); :func:`zip_folder`
packs it for the browser download.
"""

from __future__ import annotations

import copy
import io
import json
import math
import zipfile
from pathlib import Path
from typing import Any

from solver import RailvizError, Scenario, Solution, load_scenario
from solver.datafile import read_toml
from solver.scenario import dumps_toml, override_path
from solver.summary import json_ready

__all__ = ["BUNDLE_SCENARIO", "change_text", "field_for", "load_record", "scenario_text",
           "toml_dumps", "write_bundle", "zip_folder"]

BUNDLE_SCENARIO = "scenario.toml"  # name of the scenario file inside a bundle


toml_dumps = dumps_toml  # the scenario writer of solver.scenario


def _set(data: dict[str, Any], key: str, value: Any) -> None:
    parts = override_path(key)
    d: Any = data
    for p in parts[:-1]:
        d = d[p] if isinstance(d, list) else d.setdefault(p, {})
    d[parts[-1]] = value


def scenario_text(base: str | Path, edits: dict[str, Any], header: str = "") -> str:
    """The scenario file of ``base`` with ``edits`` (dotted keys -> values) applied, standing
    alone: a track named by file is inlined and a vehicle parameter file is given by its full
    path."""
    path = Path(base)
    data = copy.deepcopy(read_toml(path))
    if isinstance(data.get("track"), str):
        data["track"] = read_toml(path.parent / data["track"]).get("track")
    vehicle = data.get("scenario", {}).get("vehicle")
    if isinstance(vehicle, str) and vehicle.endswith(".toml") and not Path(vehicle).is_absolute():
        data["scenario"]["vehicle"] = str((path.parent / vehicle).resolve())
    for k, v in edits.items():
        _set(data, k, v)
    head = "".join(f"# {line}\n" for line in header.splitlines()) if header else ""
    return head + toml_dumps(data)


def load_record(text: str, folder: Path) -> Scenario:
    """Write ``text`` as the scenario file in ``folder`` and load it (the run's Scenario)."""
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / BUNDLE_SCENARIO
    p.write_text(text, encoding="utf-8")
    return load_scenario(p)




def write_bundle(sol: Solution, text: str, folder: Path, *, figures: bool = True,
                 rrd: bool = True) -> list[Path]:
    """Write the run ``sol`` of scenario text ``text`` into ``folder`` as ``railviz run`` would.

    Returns the files written. The Parquet metadata are those of ``railviz run scenario.toml``
    (scenario name, file, text, no overrides, method, dead zone; no timings).
    """
    from railviz.outputs.parquet import versions, write_parquet
    from solver.summary import lv_dead_zone, summary_document

    folder.mkdir(parents=True, exist_ok=True)
    sc = load_record(text, folder)
    run = sol.select(slice(None))  # a copy: the meta below belong to the bundle only
    solve_time = run.meta.pop("solve_time_s", math.nan)
    try:
        dz = lv_dead_zone(sc)
    except RailvizError:
        dz = None
    run.meta.update({"scenario": sc.name, "scenario_file": BUNDLE_SCENARIO, "scenario_text": sc.text,
                     "overrides": {}, "method": "quasi-static", "lv_dead_zone_rad": dz})
    paths = [folder / BUNDLE_SCENARIO, write_parquet(run, folder / "solution.parquet")]
    doc = summary_document(run, sc, timings={"solve_time_s": solve_time}, versions=versions())
    summary = folder / "summary.json"
    summary.write_text(json.dumps(json_ready(doc), indent=2), encoding="utf-8")
    paths.append(summary)
    if figures:
        from railviz.outputs.figures import run_figures

        paths += run_figures(run, folder, None)
    if rrd:
        from railviz.outputs.rerun_log import write_rrd

        paths.append(write_rrd(run, folder / "recording.rrd", decimate=sc.decimate_rrd))
    return paths


def zip_folder(folder: Path) -> bytes:
    """The files of ``folder`` (not recursive) as a zip under the folder's name."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for p in sorted(folder.iterdir()):
            if p.is_file():
                z.write(p, f"{folder.name}/{p.name}")
    return buf.getvalue()


def change_text(key: str, value: Any) -> str:
    """A scenario edit in the run's name (\"R 300 m left\", \"LV +1.0/... °\")."""
    short = {"track.elements[2].radius": ("R", "m"), "track.elements[2].cant": ("cant", "mm"),
             "track.elements[1].length": ("transitions", "m"), "track.elements[2].length": ("curve", "m"),
             "track.speed_kmh": ("", "km/h"), "solver.mu": ("mu", ""), "solver.creep_law": ("", ""),
             "scenario.vehicle": ("", ""), "rig.duration": ("duration", "s")}
    if key == "track.elements[2].cant":
        return f"cant {1000.0 * float(value):g} mm"
    if key == "track.elements[2].radius":
        return f"R {abs(float(value)):g} m {'left' if float(value) > 0 else 'right'}"
    if key == "lv.offset_deg":
        return "LV " + "/".join(f"{x:+.1f}" for x in value) + "°"
    if key.startswith("rig.bogie_yaw"):
        return "bogie rotation"
    if key.startswith("rig.carbody_lateral_force"):
        return "lateral force"
    if key.endswith("speed_kmh"):
        return f"{float(value):g} km/h"
    name, unit = short.get(key, (key.split(".")[-1], ""))
    return f"{name} {value:g} {unit}".strip() if isinstance(value, float) else f"{name} {value}".strip()


def field_for(key: str) -> str:
    """The input field a scenario key belongs to (where its message is shown)."""
    if key.endswith("radius"):
        return "radius"
    if key.endswith("cant"):
        return "cant"
    if key.endswith("speed_kmh"):
        return "speed"
    if "elements[2]" in key and key.endswith("length"):
        return "curve"
    if key.endswith("length"):
        return "transition"
    if key.startswith("lv"):
        return "lv1"
    if key == "solver.mu":
        return "mu"
    if "bogie_yaw" in key:
        return "yaw_times"
    if "lateral_force" in key or key.startswith("rig"):
        return "force_times"
    return "scenario"
