"""Key figures of a run (DESIGN §9): Y/Q, wheel unloading, unbalance, residual imbalance, air.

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
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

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


def key_figures(sol: Solution) -> dict[str, Any]:
    """Key figures as a JSON-ready dict (SI units; NaN where a channel is missing)."""
    out: dict[str, Any] = {"rows": len(sol), "status": sol.meta.get("status", "complete"),
                           "t_end_s": float(sol["t"][-1]) if len(sol) else 0.0,
                           "s_end_m": float(sol["s"][-1]) if len(sol) else 0.0}
    wheels = [f"wheel{i}{sd}" for i in range(1, 5) for sd in "lr"]
    if all(f"{w}.q" in sol for w in wheels) and len(sol):
        yq = {w: float(np.max(np.abs(sol[f"{w}.yq"]))) for w in wheels if f"{w}.yq" in sol}
        if yq:
            worst = max(yq, key=yq.get)
            out["max_yq"] = yq[worst]
            out["max_yq_wheel"] = worst
            # Y/Q towards the flange (the derailment quotient): Y is + left, so a left wheel
            # presses its flange with Y < 0, a right wheel with Y > 0
            fl = {w: float(np.max((-1.0 if w.endswith("l") else 1.0) * sol[f"{w}.yq"]))
                  for w in wheels if f"{w}.yq" in sol}
            worst = max(fl, key=fl.get)
            out["max_yq_flange"] = fl[worst]
            out["max_yq_flange_wheel"] = worst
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
