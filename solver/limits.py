"""Running-safety limits: wheel lift, cant deficiency, and the key figures' limit verdicts.

Symbols
-------
==========  ==============================================================  =====
symbol      meaning                                                         unit
==========  ==============================================================  =====
G_c         distance between the rail contact lines of the track            m
D           cant deficiency G_c V^2 |kappa| / g - |C|                       m
D_lim       usual cant-deficiency limit, D_LIM_REF * G_c / G_C_REF          m
Q_0         static wheel load of the axle                                   N
u           wheel unloading ratio (Q_0 - Q) / Q_0                           -
==========  ==============================================================  =====

Wheel lift. A wheel lifts when its load Q reaches zero. Beyond that there is no quasi-static
equilibrium (the vehicle would roll over or climb), so the solve stops there. A recorded row
with Q = 0 has Y/Q = +inf towards the flange (:func:`lifted_yq`), and a stop where a wheel's
load falls to zero is named "wheel lift" (:func:`locate_stop`). Both count as exceeding every
limit (Y/Q against Nadal, unloading ratio).

Cant deficiency. EN 13803 (track alignment design, standard gauge) gives 150 mm as the usual
limit of the cant deficiency of ordinary passenger trains, on the 1.500 m distance between the
running circles. The same uncompensated lateral acceleration, g * 0.150 / 1.500 = 0.98 m/s^2,
gives D_lim = 0.150 m * G_c / 1.500 m on another gauge: 113 mm for G_c = 1.1299 m (1067 mm
gauge; Japanese practice allows about 60 to 110 mm there). It is a representative value for a
warning, not a vehicle's approved limit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .errors import ConvergenceError

D_LIM_REF = 0.150  # [m] usual cant-deficiency limit on standard gauge (EN 13803)
G_C_REF = 1.500  # [m] contact-line distance that limit is given on (EN 13803)
UNLOADING_LIMIT = 0.6  # [-] usual quasi-static wheel-unloading limit dQ/Q_0 (EN 14363, twist)
LIFT_FRACTION = 0.05  # [-] a wheel below this part of Q_0 at a solver stop is lifting
PROBE_STEPS = 16  # sub-steps of the failed step walked again to find the stop's cause
PROBE_HALVINGS = 4  # a failed sub-step is halved this many times before the walk ends

WHEELS = tuple(f"wheel{i}{sd}" for i in range(1, 5) for sd in "lr")


def lifted_yq(Y: np.ndarray, Q: np.ndarray, left: bool) -> np.ndarray:
    """Y/Q [-] of a wheel (signed like Y); +inf towards the flange where Q <= 0 (lifted):
    -inf on a left wheel, +inf on a right one (Y is + left)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(Q > 0, Y / np.where(Q > 0, Q, 1.0), -np.inf if left else np.inf)


def wheel_words(wheel: str) -> str:
    """``wheel1l`` -> ``axle 1 left``."""
    return f"axle {wheel[5]} {'left' if wheel[6] == 'l' else 'right'}"


def cant_deficiency_limit(G_c: float) -> float:
    """Usual cant-deficiency limit [m] for a contact-line distance G_c [m]."""
    return D_LIM_REF * G_c / G_C_REF


def cant_deficiency_warnings(track: Any) -> list[str]:
    """One warning per curve whose cant deficiency exceeds the usual limit (empty if none)."""
    if track is None:
        return []
    lim = cant_deficiency_limit(track.contact_distance)
    out = []
    for n, c in enumerate(track.curves(), 1):
        if c["max_deficiency"] <= lim:
            continue
        s0, s1 = c["s_start"], c["s_start"] + c["length"]
        out.append(
            f"speed {3.6 * c['V']:.0f} km/h on curve {n} (R = {abs(c['radius']):g} m, cant "
            f"{1e3 * c['cant']:.0f} mm, s = {s0:g}-{s1:g} m) gives a cant deficiency of "
            f"{1e3 * c['max_deficiency']:.0f} mm, above the usual limit of {1e3 * lim:.0f} mm "
            f"(150 mm on standard gauge, EN 13803, scaled to G_c = {track.contact_distance:g} m); "
            f"equilibrium speed {3.6 * c['V_eq']:.0f} km/h")
    return out


def wheel_lift(ch: dict[str, np.ndarray], stopped: bool,
               axle_x: np.ndarray | tuple[float, ...]) -> dict[str, Any] | None:
    """The wheel lift of a run, or None.

    ``ch`` holds ``s``, ``t`` and the wheel loads ``wheel{i}{l,r}.q`` of the recorded rows, the
    first row static. A row with Q <= 0 is a lift there. A run that ``stopped`` lifts at its
    last row if a wheel's load there is below LIFT_FRACTION of Q_0, or its trend over the last
    two rows reaches zero within one more row.
    """
    if len(ch["s"]) == 0 or not all(f"{w}.q" in ch for w in WHEELS):
        return None
    q0 = {w: 0.5 * (ch[f"wheel{w[5]}l.q"][0] + ch[f"wheel{w[5]}r.q"][0]) for w in WHEELS}
    frac = {w: np.asarray(ch[f"{w}.q"], dtype=float) / q0[w] for w in WHEELS}
    hit = [(int(np.argmax(f <= 0.0)), w) for w, f in frac.items() if np.any(f <= 0.0)]
    if hit:
        k, wheel = min(hit)
    elif stopped:
        k = len(ch["s"]) - 1
        wheel = min(WHEELS, key=lambda w: frac[w][k])
        f = frac[wheel]
        trend = 2.0 * f[k] - f[k - 1] if k >= 1 else f[k]
        if not (f[k] < LIFT_FRACTION or trend <= 0.0):
            return None
    else:
        return None
    s = float(ch["s"][k])
    return {"wheel": wheel, "s_m": s, "t_s": float(ch["t"][k]),
            "axle_s_m": s + float(axle_x[int(wheel[5]) - 1]),
            "load_fraction": float(max(frac[wheel][k], 0.0))}


def lift_words(lift: dict[str, Any]) -> str:
    """``wheel lift at s = ... m (wheel1l, axle 1 left, ...)``."""
    return (f"wheel lift at s = {lift['s_m']:.2f} m ({lift['wheel']}, {wheel_words(lift['wheel'])},"
            f" at track position {lift['axle_s_m']:.2f} m, load {100 * lift['load_fraction']:.1f} %"
            " of static)")


def locate_stop(err: ConvergenceError, advance: Callable[..., dict[str, Any]], run: Any,
                stepper: Any, track: Any, ds: float, state: tuple) -> str:
    """Status text of a track run stopped by ``err``; names a wheel lift when there is one.

    ``state`` = (s, q, q_prev, h_prev, y, u, t, past2) is the last solved step, ``ds`` [m] the step
    that failed. That step is walked again in PROBE_STEPS sub-steps (``advance`` without
    halving), each recorded in ``run``; a failed sub-step is halved up to PROBE_HALVINGS times
    (near the limit the equilibrium may exist a little further), then the walk ends and
    :func:`wheel_lift` judges the rows recorded since the last solved step.
    """
    s, q, q_prev, h_prev, y, u, t, past2 = state
    d = ds / PROBE_STEPS
    d_min = ds / PROBE_STEPS / 2**PROBE_HALVINGS
    s_end = s + ds
    cause: Exception = err
    n0 = len(run.buf)
    while s < s_end - 1e-9:
        try:
            out = advance(run, stepper, track, s, min(d, s_end - s), q, q_prev, h_prev, y, u,
                          t, depth=99, past2=past2)
        except ConvergenceError as exc:
            cause = exc
            if d / 2 < d_min:
                break
            d /= 2  # closer to the limit: the equilibrium may still exist a little further
            continue
        q_prev, h_prev, past2 = out["past"]
        q, y, u, t, s = out["q"], out["y"], out["u"], out["t"], out["s"]
        run.record(t, s, q, out["diag"], out["fr"], y, u)
    n = len(run.buf)
    ch = {k: np.concatenate([a[k][:1], b[k]])
          for a in (run.channels(0, 1),) for b in (run.channels(max(min(n0, n - 2) - 1, 0)),)
          for k in ("s", "t", *(f"{w}.q" for w in WHEELS))}
    lift = wheel_lift(ch, True, run.model.arrays.x_off[3:7])
    where = f"stopped at s = {s:.2f} m, t = {t:.2f} s"
    if lift is None:
        return f"{where}: {cause}"
    return (f"{where}: {lift_words(lift)}: no quasi-static equilibrium beyond (the vehicle would "
            "roll over); counted as exceeding the Y/Q and unloading limits")


def limit_verdicts(kf: dict[str, Any], lift: dict[str, Any] | None) -> dict[str, Any]:
    """Per limit: value, limit and ``exceeded`` (always True after a wheel lift)."""
    out: dict[str, Any] = {}
    if "max_yq" in kf and "nadal_limit" in kf:
        out["max_yq"] = {"value": kf["max_yq"], "limit": kf["nadal_limit"],
                         "exceeded": bool(lift is not None or not kf["max_yq"] <= kf["nadal_limit"])}
    if "max_unloading_ratio" in kf:
        u = kf["max_unloading_ratio"]
        out["max_unloading_ratio"] = {"value": u, "limit": UNLOADING_LIMIT,
                                      "exceeded": bool(lift is not None or not u <= UNLOADING_LIMIT)}
    if lift is not None:
        for v in out.values():
            v["reason"] = lift_words(lift)
    return out


def finite_max(v: np.ndarray) -> float:
    """Largest finite value of ``v`` (-inf if none)."""
    f = v[np.isfinite(v)]
    return float(np.max(f)) if f.size else -math.inf
