"""A synthetic Solution for I/O tests (values are arbitrary smooth signals, not physics)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from solver import Solution, load_track
from solver.variables import CHANNELS


def synthetic_solution(samples, n: int = 500) -> Solution:
    track = load_track(samples / "single_curve_r160.toml")
    t = np.linspace(0.0, 180.0, n)
    s = t * track.length / 180.0
    o, R = track.frame(s)
    q = Rotation.from_matrix(R).as_quat()  # xyzw
    data = {"t": t, "s": s}
    for k, name in enumerate(CHANNELS):
        if name in ("t", "s") or ".pos_" in name or ".quat_" in name:
            continue
        data[name] = np.sin(0.01 * (k + 1) * t) * (1 + k)
    for body in ("carbody", "bogie1", "bogie2", "wheelset1", "wheelset2", "wheelset3", "wheelset4"):
        for j, a in enumerate("xyz"):
            data[f"{body}.pos_{a}"] = o[:, j]
        for j, a in enumerate("xyzw"):
            data[f"{body}.quat_{a}"] = q[:, j]
    return Solution(data, {"scenario": "synthetic", "scenario_text": "[track]\n"}, track)
