"""Key figures of a run: Y/Q, wheel unloading, unbalance, residual imbalance, air; summary.json.

Symbols
-------
==========  ==============================================================  =====
symbol      meaning                                                         unit
==========  ==============================================================  =====
Q           wheel load                                                      N
Q_0         static wheel load of the axle (mean of its two wheels, row 0)   N
dQ          wheel-load unbalance of an axle (Q_l - Q_r) / (Q_l + Q_r)       -
u           wheel unloading ratio (Q_0 - Q) / Q_0                           -
Y/Q         lateral over vertical wheel-rail force (Y + left)               -
Y/Q_fl      Y/Q towards the flange (-Y/Q on left wheels), against Nadal     -
x_i         position of axle i ahead of the carbody centre                  m
==========  ==============================================================  =====

Residual imbalance after a curve: the mean unbalance dQ of each axle while the whole vehicle (all
four axles) runs on the second half of the tangent that follows the curve's exit transition,
and the same mean on the second half of the tangent before the curve; ``change`` is after minus
before. Axle positions come from ``Solution.geometry["axle{i}_x"]``.

:func:`summary_document` is the content of ``summary.json``: the scenario (name, file, SHA-256
and text), every input after overrides, the key figures with one Y/Q key (``max_yq``, towards
the flange, against the Nadal limit), a unit for every figure (``"1"`` for fractions), timings
and versions.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import asdict
from typing import Any

import numpy as np

from .limits import cant_deficiency_warnings, finite_max, limit_verdicts, wheel_lift
from .solution import Solution

DEFAULT_AXLE_X = (7.95, 5.85, -5.85, -7.95)  # [m] narrow-gauge EMU: a = 6.9 m, b = 1.05 m


def axle_positions(sol: Solution) -> tuple[float, ...]:
    """Axle positions ahead of the carbody centre [m], axles 1-4."""
    return tuple(sol.geometry.get(f"axle{i}_x", DEFAULT_AXLE_X[i - 1]) for i in range(1, 5))


def unbalance(sol: Solution, axle: int) -> np.ndarray:
    """Wheel-load unbalance (Q_l - Q_r) / (Q_l + Q_r) [-] of an axle (1-4) over the run."""
    ql, qr = sol[f"wheel{axle}l.q"], sol[f"wheel{axle}r.q"]
    return (ql - qr) / (ql + qr)


def _tangent_windows(track: Any) -> list[tuple[float, float, float, float]]:
    """Per curve: (before_lo, before_hi, after_lo, after_hi) arc-length windows [m]."""
    els, b = track.elements, track.boundaries
    out = []
    for k, e in enumerate(els):
        if e.kind != "curve":
            continue
        j0 = k - 1 if k > 0 and els[k - 1].kind == "transition" else k
        j1 = k + 1 if k + 1 < len(els) and els[k + 1].kind == "transition" else k
        # tangent before: element j0-1 if it is a tangent
        if j0 - 1 >= 0 and els[j0 - 1].kind == "tangent":
            blo, bhi = 0.5 * (b[j0 - 1] + b[j0]), b[j0]
        else:
            blo = bhi = math.nan
        if j1 + 1 < len(els) and els[j1 + 1].kind == "tangent":
            alo, ahi = 0.5 * (b[j1 + 1] + b[j1 + 2]), b[j1 + 2]
        else:
            alo = ahi = math.nan
        out.append((blo, bhi, alo, ahi))
    return out


def _window_mean(s_axle: np.ndarray, v: np.ndarray, lo: float, hi: float) -> float:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return math.nan
    m = (s_axle >= lo) & (s_axle <= hi)
    return float(np.mean(v[m])) if np.any(m) else math.nan


def residual_imbalance(sol: Solution) -> list[dict[str, Any]]:
    """Per curve and axle: unbalance before, after, and the change (after - before) [-]."""
    track = sol.track
    if track is None or not all(f"wheel{i}{sd}.q" in sol for i in range(1, 5) for sd in "lr"):
        return []
    xs = axle_positions(sol)
    x_hi, x_lo = max(xs), min(xs)
    rows = []
    for n, (blo, bhi, alo, ahi) in enumerate(_tangent_windows(track), 1):
        for i in range(1, 5):
            dq = unbalance(sol, i)
            # carbody positions with every axle inside the window
            before = _window_mean(sol["s"], dq, blo - x_lo, bhi - x_hi)
            after = _window_mean(sol["s"], dq, alo - x_lo, ahi - x_hi)
            rows.append({"curve": n, "axle": i, "before": before, "after": after,
                         "change": after - before})
    return rows


def json_ready(v: Any) -> Any:
    """``v`` with every non-finite float replaced by None (JSON has no inf or NaN)."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: json_ready(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [json_ready(x) for x in v]
    return v


def key_figures(sol: Solution) -> dict[str, Any]:
    """Key figures as a JSON-ready dict (SI units; NaN where a channel is missing)."""
    out: dict[str, Any] = {"rows": len(sol), "status": sol.meta.get("status", "complete"),
                           "t_end_s": float(sol["t"][-1]) if len(sol) else 0.0,
                           "s_end_m": float(sol["s"][-1]) if len(sol) else 0.0}
    wheels = [f"wheel{i}{sd}" for i in range(1, 5) for sd in "lr"]
    if all(f"{w}.q" in sol for w in wheels) and len(sol):
        # Y/Q towards the flange (the derailment quotient): Y is + left, so a left wheel
        # presses its flange with Y < 0, a right wheel with Y > 0; a lifted wheel (Q = 0, Y/Q
        # +inf towards the flange) is reported by "wheel_lift", the maximum is over the rows
        # in contact
        fl = {w: finite_max((-1.0 if w.endswith("l") else 1.0) * sol[f"{w}.yq"])
              for w in wheels if f"{w}.yq" in sol}
        if fl:
            worst = max(fl, key=fl.get)
            out["max_yq"] = fl[worst]
            out["max_yq_wheel"] = worst
        if "nadal_limit" in sol.meta:
            out["nadal_limit"] = float(sol.meta["nadal_limit"])
        unload = {}
        for i in range(1, 5):
            Q0 = 0.5 * (sol[f"wheel{i}l.q"][0] + sol[f"wheel{i}r.q"][0])
            for sd in "lr":
                unload[f"wheel{i}{sd}"] = float(np.max((Q0 - sol[f"wheel{i}{sd}.q"]) / Q0))
        worst = max(unload, key=unload.get)
        out["max_unloading_ratio"] = unload[worst]
        out["max_unloading_wheel"] = worst
        out["max_abs_unbalance"] = {str(i): float(np.max(np.abs(unbalance(sol, i))))
                                    for i in range(1, 5)}
        out["final_unbalance"] = {str(i): float(unbalance(sol, i)[-1]) for i in range(1, 5)}
        out["residual_imbalance"] = residual_imbalance(sol)
        ch = {k: sol[k] for k in ("s", "t", *(f"{w}.q" for w in wheels))}
        lift = wheel_lift(ch, out["status"].startswith("stopped"), axle_positions(sol))
        out["wheel_lift"] = [] if lift is None else [lift]
        out["limits"] = limit_verdicts(out, lift)
    p = {}
    for j in range(1, 5):
        for k in ("p_a", "p_b"):
            name = f"spring{j}.{k}"
            if name in sol and len(sol):
                p[name] = {"min": float(np.min(sol[name])), "max": float(np.max(sol[name]))}
    if p:
        out["pressure_extremes_pa"] = p
    lv = {}
    for j in range(1, 5):
        if f"lv{j}.m_supplied" in sol and len(sol):
            lv[str(j)] = {"supplied_kg": float(sol[f"lv{j}.m_supplied"][-1]),
                          "exhausted_kg": float(sol[f"lv{j}.m_exhausted"][-1])}
    if lv:
        out["lv_air_mass"] = lv
    return out


# unit of every key figure in summary.json ("1": a fraction or a count)
FIGURE_UNITS: dict[str, str] = {
    "rows": "1", "t_end_s": "s", "s_end_m": "m", "max_yq": "1", "nadal_limit": "1",
    "max_unloading_ratio": "1", "max_abs_unbalance": "1", "final_unbalance": "1",
    "residual_imbalance": "1", "pressure_extremes_pa": "Pa (absolute)", "lv_air_mass": "kg",
    "lv_dead_zone_rad": "rad", "limits": "1",
}


def lv_dead_zone(sc: Any) -> float:
    """Half-width of the LV dead zone of a scenario [rad] (its override or the network file's
    smallest)."""
    if sc.lv_dead_zone is not None:
        return float(sc.lv_dead_zone)
    from .cosim import air_network

    net = air_network(sc.vehicle, sc.kappa)
    return float(min(float(lk.params["theta_dz"]) for lk in net.links
                     if lk.name.startswith("lv") and "theta_dz" in lk.params))


def scenario_inputs(sc: Any) -> dict[str, Any]:
    """Every input of a scenario after overrides, JSON-ready, SI units (angles [rad])."""
    out: dict[str, Any] = {
        "vehicle": sc.vehicle, "lv_offset_rad": list(sc.lv_offset),
        "lv_offset_deg": [math.degrees(x) for x in sc.lv_offset],
        "lv_dead_zone_rad": sc.lv_dead_zone, "kappa": sc.kappa, "s_start_m": sc.s_start,
        "s_end_m": sc.s_end, "decimate_rrd": sc.decimate_rrd,
        "solver": asdict(sc.solver), "overrides": {k: str(v) for k, v in sc.overrides.items()},
    }
    tr = sc.track
    if tr is not None:
        out["track"] = {**tr.to_dict()["track"], "length_m": float(tr.length)}  # file units
    rig = sc.rig
    if rig is not None:
        out["rig"] = {"name": rig.name, "duration_s": rig.duration,
                      "bogie_yaw": {"t_s": list(map(float, rig.t_yaw)),
                                    "value_rad": list(map(float, rig.psi_b))},
                      "carbody_lateral_force": {"t_s": list(map(float, rig.t_force)),
                                                "value_N": list(map(float, rig.F_y))}}
    return out


def summary_document(sol: Solution, sc: Any = None, *, timings: dict[str, float] | None = None,
                     versions: dict[str, str] | None = None) -> dict[str, Any]:
    """The content of ``summary.json`` for a run of scenario ``sc`` (see the module docstring).

    Key figures stay at the top level (``status``, ``rows``, ``max_yq`` ...); ``units`` gives
    the unit of each one; ``scenario``, ``inputs``, ``timings`` [s] and ``versions`` describe the
    run.
    """
    kf = key_figures(sol)
    doc: dict[str, Any] = dict(kf)
    doc["warnings"] = cant_deficiency_warnings(sol.track if sol.track is not None
                                               else getattr(sc, "track", None))
    if "lv_dead_zone_rad" in sol.meta:
        doc["lv_dead_zone_rad"] = sol.meta["lv_dead_zone_rad"]
    text = sol.meta.get("scenario_text", "") or (sc.text if sc is not None else "")
    doc["scenario"] = {"name": sol.meta.get("scenario", getattr(sc, "name", "")),
                       "file": sol.meta.get("scenario_file", getattr(sc, "source", "")),
                       "sha256": hashlib.sha256(text.encode()).hexdigest(), "text": text,
                       "method": sol.meta.get("method", "quasi-static")}
    if sc is not None:
        doc["inputs"] = scenario_inputs(sc)
    doc["units"] = {k: FIGURE_UNITS[k] for k in doc if k in FIGURE_UNITS}
    doc["definitions"] = {
        "max_yq": "largest Y/Q towards the flange over all wheels (derailment quotient)",
        "nadal_limit": "Nadal limit of Y/Q for the flange angle and friction coefficient",
        "max_unloading_ratio": "largest (Q_0 - Q)/Q_0, Q_0 the static wheel load of the axle",
        "max_abs_unbalance": "per axle, largest |Q_l - Q_r|/(Q_l + Q_r)",
        "residual_imbalance": "per curve and axle, mean unbalance on the tangents before and "
                              "after the curve with the whole vehicle on them",
        "wheel_lift": "wheels whose load fell to zero (empty: none); a lift exceeds every limit",
        "limits": "per figure: value, limit (Nadal for Y/Q, 0.6 for unloading as in EN 14363) "
                  "and whether it is exceeded",
        "warnings": "inputs outside usual practice, e.g. a cant deficiency above the usual limit",
    }
    stats = {k: sol.meta[k] for k in ("steps", "newton_iterations", "jacobians", "halvings",
                                      "solve_time_s") if k in sol.meta}
    doc["timings"] = {**stats, **(timings or {})}
    if versions:
        doc["versions"] = versions
    return doc
