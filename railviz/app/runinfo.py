"""What the web app says about a run: where a failed run stopped and why, in plain words; the
extent of a run before it is solved; markdown escaping of names shown in the page.

Places are given in the plots' unit: s in km on routes, in m on a single curve, t in s on the
rig (:func:`railviz.app.plots.axis_of`). No channel or key names reach the page (a wheel is
"the left wheel of axle 1").
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from railviz.app.plots import axis_of
from railviz.outputs.style import curve_sign
from solver import Solution

__all__ = ["md_escape", "plain_failure", "run_extent", "where_stopped"]


def md_escape(text: str) -> str:
    """Text shown literally inside markdown (file names like ``<web app>``, keys like ``h_v``)."""
    out = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    for ch in "\\`*_[]|#":
        out = out.replace(ch, "\\" + ch)
    return out


def where_stopped(status: str, sol: Solution | None) -> str:
    """Where a run stopped, in the plots' unit: s in km on routes, in m on a single curve, t in s
    on the rig (from the status text, else the last row)."""
    kind, k = axis_of(sol) if sol is not None and len(sol) else ("m", 1.0)
    m = re.search(r"s = (-?[\d.]+) m", status)
    t = re.search(r"t = (-?[\d.]+) s", status)
    rig = kind == "t" and sol is not None and len(sol) > 0
    if m and not rig:
        s = float(m.group(1))
        return f"at s = {s / 1e3:.3f} km" if kind == "km" else f"at s = {s:.1f} m"
    if t:
        return f"at t = {float(t.group(1)):.1f} s"
    if sol is not None and len(sol):
        if rig:
            return f"at t = {float(sol['t'][-1]):.1f} s"
        s = float(sol["s"][-1])
        return f"at s = {s / 1e3:.3f} km" if kind == "km" else f"at s = {s:.1f} m"
    return "at the start"


def _wheel_words(name: str) -> str:
    """``wheel1l`` -> ``the left wheel of axle 1``."""
    return f"the {'left' if name.endswith('l') else 'right'} wheel of axle {name[5]}"


def plain_failure(status: str, sol: Solution | None) -> str:
    """What a failed run means physically, and where (s on a track, t on the rig), in plain
    words (no channel or key names)."""
    where = where_stopped(status, sol)
    named = sorted(set(re.findall(r"\((wheel[1-4][lr])\b", status)))
    low: list[str] = []
    if sol is not None and len(sol):
        loads = {n: float(sol[n][-1]) for n in sol.channels if n.startswith("wheel") and n.endswith(".q")}
        q0 = {n: float(sol[n][0]) for n in loads}
        low = [n.split(".")[0] for n, q in loads.items() if q0[n] > 0 and q <= 0.05 * q0[n]]
    wheels = named or sorted(low)
    if wheels or "wheel lift" in status or "roll over" in status:
        which = " and ".join(_wheel_words(w) for w in wheels) or "the inner wheels"
        return (f"Wheel lift {where}: the load on {which} falls to zero, the wheel lifts off the "
                "rail and the vehicle would overturn, so the run cannot go on. Lower the speed "
                "(or change the curve) and run again.")
    if "did not converge" in status:
        return (f"The solver found no balanced state of the vehicle {where} (the forces cannot "
                "be balanced with these inputs).")
    return f"The run stopped {where}."


def run_extent(sc: Any) -> tuple[tuple[float, float] | None, int | None]:
    """The s [m] range of a track run (t [s] on the rig) and its curve direction (+1 left, -1
    right, 0 mixed or straight), before it is solved."""
    try:
        if sc.track is None:
            return (0.0, float(sc.rig.duration)), curve_sign(np.asarray(sc.rig.psi_b))
        end = float(sc.s_end if sc.s_end is not None else sc.track.length)
        s = np.linspace(float(sc.s_start), end, 4001)
        return (float(sc.s_start), end), curve_sign(sc.track.curvature(s))
    except (AttributeError, TypeError, ValueError):
        return None, None
