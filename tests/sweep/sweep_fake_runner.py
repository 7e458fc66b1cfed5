"""A deterministic stand-in for ``solver.simulate`` used by the sweep tests (NOT physics).

``run(scenario, method=...)`` returns a :class:`solver.Solution` on the scenario's track whose
wheel loads carry a made-up curving term and a made-up residual unbalance that grows with the
diagonal LV offset difference, so that the sweep's key figures and summary have something to
show. It is a pure function of the scenario (bitwise reproducible in any process).

Controls, as scenario overrides in the free-form ``[meta]`` table (so a sweep file's ``[fixed]``
sets them and every worker process sees them):

- ``meta.fake_log``: file to which each finished call appends one JSON line
  ``{"overrides": ..., "pid": ...}`` (to count how often each run was computed);
- ``meta.fake_sleep``: seconds to sleep per call (to interrupt a sweep part-way);
- ``meta.fake_work``: number of CPU-bound iterations per call (for the throughput bench).

A scenario whose route has a set speed above 80 km/h raises ConvergenceError (a runner failure);
above 60 km/h the Solution stops at s = 300 m with a status message (a partial run).
"""

from __future__ import annotations

import json
import math
import os
import time

import numpy as np

from solver import ConvergenceError, Solution

G = 9.80665  # [m/s^2]
Q_0 = 41.0e3  # [N] made-up static wheel load
AXLE_GAIN = (0.030, 0.026, -0.022, -0.018)  # [-] made-up residual unbalance per axle
AXLE_X = (7.95, 5.85, -5.85, -7.95)  # [m] as solver.summary.DEFAULT_AXLE_X


def _busy(n: int) -> float:
    x = np.linspace(0.0, 1.0, 2000)
    acc = 0.0
    for k in range(n):
        acc += float(np.sum(np.sin(x * (k + 1))))
    return acc


def run(scenario, method: str = "quasi-static", progress=None, cancel=None) -> Solution:
    track = scenario.track
    V_max = max(e.V for e in track.elements)
    if V_max * 3.6 > 80.0:
        raise ConvergenceError(f"fake runner: no equilibrium at s=120.0 m, t=9.0 s (set speed "
                               f"{V_max * 3.6:.0f} km/h above 80 km/h)")
    ov = scenario.overrides
    work = int(ov.get("meta.fake_work", 0))
    if work:
        _busy(work)
    delay = float(ov.get("meta.fake_sleep", 0.0))
    if delay:
        time.sleep(delay)
    s_end = scenario.s_end if scenario.s_end is not None else track.length
    s_c = np.arange(scenario.s_start, s_end - 8.0, 1.0)  # carbody positions [m]
    V = track.speed(s_c)
    t = np.concatenate([[0.0], np.cumsum(np.diff(s_c) / (0.5 * (V[1:] + V[:-1])))])
    theta = np.degrees(scenario.lv_offset)
    diag = (theta[0] + theta[3]) - (theta[1] + theta[2])
    total = float(np.sum(np.abs(track.curvature(np.arange(0.0, track.length, 1.0)))))
    data = {"t": t, "s": s_c, "v": V, "track.kappa": track.curvature(s_c)}
    for i in range(1, 5):
        s_ax = np.clip(s_c + AXLE_X[i - 1], 0.0, track.length)
        kappa = track.curvature(s_ax)
        a_lat = (V**2 * kappa - G * np.sin(track.cant_angle(s_ax))) / G  # [-] made up
        passed = np.cumsum(np.abs(kappa)) / total  # fraction of the route's curvature passed
        dq = -1.3 * a_lat + AXLE_GAIN[i - 1] * math.tanh(diag / 2.0) * (1 + V / 20.0) * passed
        for side, sgn in (("l", 1.0), ("r", -1.0)):
            Q = Q_0 * (1.0 + sgn * dq)
            Y = 0.05 * Q_0 * np.tanh(50.0 * kappa) * (1.0 + 0.3 * sgn) + 0.01 * Q
            data[f"wheel{i}{side}.q"] = Q
            data[f"wheel{i}{side}.y"] = Y
            data[f"wheel{i}{side}.yq"] = Y / Q
    for j in range(1, 5):
        data[f"spring{j}.p_a"] = 5.0e5 + 1.0e4 * theta[j - 1] * np.tanh(s_c / 100.0)
    log = ov.get("meta.fake_log")
    if log:
        line = json.dumps({"overrides": scenario.overrides, "pid": os.getpid()}, sort_keys=True)
        fd = os.open(log, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, (line + "\n").encode())
        finally:
            os.close(fd)
    meta = {"scenario": scenario.name, "method": method}
    if V_max * 3.6 > 60.0:  # keeps the rows up to a made-up failure, as simulate() does
        keep = s_c <= 300.0
        data = {k: v[keep] for k, v in data.items()}
        meta["status"] = "failed at s=300.0 m, t=20.0 s: fake runner above 60 km/h"
    return Solution(data, meta, track)
