"""A stand-in for ``solver.simulate`` for the web-app tests (same contract, not the physics).

It honours the contract of :mod:`solver.simulation`: ``progress(fraction, block)`` is called from
the solving thread after every block of rows, ``cancel.is_set()`` is checked between blocks, and
a cancelled run returns the rows so far with ``meta["status"] = "cancelled"``. Short sleeps make
a run last about ``run_time`` seconds so cancel/restart can be exercised.

The values come from the scenario's track, so every input the app passes shows in the results:
body poses from ``track.frame(s)`` at each body's own arc position; wheel loads from a rigid
vehicle's quasi-static lateral load transfer, Delta Q = m_axle * a_y * h / G_c with the
uncompensated lateral acceleration a_y = V^2 kappa cos(phi_t) - g sin(phi_t) (outer wheel
gains); a residual imbalance that builds up over the curve in proportion to the LV offsets (a
caricature of the hysteresis); air spring pressures from the spring loads over the effective
area; LV flows outside the dead zone; orifice flows from the pressure rate. Every call is kept in
``calls`` so the tests can check what the solver received.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from solver import Scenario, Solution
from solver.constants import g, p_atm

BODY_X = {  # [m] ahead of the carbody centre (a = 6.9 m, b = 1.05 m)
    "carbody": 0.0, "bogie1": 6.9, "bogie2": -6.9,
    "wheelset1": 7.95, "wheelset2": 5.85, "wheelset3": -5.85, "wheelset4": -7.95,
}
BODY_Z = {"carbody": 1.9, "bogie": 0.65, "wheelset": 0.43}  # [m] centre above rail
M_CAR, M_AXLE = 30000.0, 8000.0  # [kg] carbody; share of the whole car per axle
H_COG = 1.45  # [m]
A_E = 0.2  # [m^2]
DEAD_ZONE = math.radians(1.5)  # [rad]


class FakeSolver:
    """Callable like ``solver.simulate``; records every scenario it was given.

    Parameters
    ----------
    run_time : float
        Wall time of a full run [s].
    rows : int
        Rows per run.
    blocks : int
        Progress calls per run.
    """

    def __init__(self, run_time: float = 0.3, rows: int = 600, blocks: int = 12) -> None:
        self.run_time, self.rows, self.blocks = run_time, rows, blocks
        self.calls: list[Scenario] = []
        self.returned: list[Solution] = []
        self.threads: list[str] = []
        self._lock = threading.Lock()

    def __call__(self, scenario: Scenario, method: str = "quasi-static", progress: Any = None,
                 cancel: Any = None) -> Solution:
        with self._lock:
            self.calls.append(scenario)
            self.threads.append(threading.current_thread().name)
        dt = self.run_time / self.blocks  # read once: a later change affects later runs only
        full = fake_solution(scenario, self.rows)
        n = len(full)
        edges = np.linspace(0, n, self.blocks + 1).astype(int)
        for k in range(self.blocks):
            if cancel is not None and cancel.is_set():
                part = full.select(slice(0, edges[k]))
                part.meta["status"] = "cancelled"
                self.returned.append(part)
                return part
            time.sleep(dt)
            if progress is not None:
                progress(edges[k + 1] / n, full.select(slice(edges[k], edges[k + 1])))
        self.returned.append(full)
        return full

    def last_values(self) -> dict[str, Any]:
        """Radius [m], cant [m], speed [m/s], LV offsets [rad] of the last call."""
        sc = self.calls[-1]
        curve = next(e for e in sc.track.elements if e.kind == "curve")
        return {"kappa": curve.kappa0, "cant": abs(curve.C0), "speed": curve.V,
                "lv_offset": sc.lv_offset, "creep_law": sc.solver.creep_law, "mu": sc.solver.mu}


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def fake_solution(sc: Scenario, rows: int = 600) -> Solution:
    """All registry channels the app shows, for a track or rig scenario (SI, absolute Pa)."""
    off = np.asarray(sc.lv_offset, dtype=float)
    data: dict[str, np.ndarray] = {}
    track = sc.track
    if track is not None:
        s_end = sc.s_end if sc.s_end is not None else track.length
        s = np.linspace(sc.s_start, s_end, rows)
        V = track.speed(s)
        dt = np.diff(s) / (0.5 * (V[1:] + V[:-1]))
        t = np.concatenate([[0.0], np.cumsum(dt)])
        kappa, cant, phi = track.curvature(s), track.cant(s), track.cant_angle(s)
        G_c = track.contact_distance
        # progress through the curves: 0 before, 1 after (drives the fake hysteresis)
        past = _smoothstep(np.cumsum(np.abs(kappa)) / max(np.sum(np.abs(kappa)), 1e-12))
    else:
        t = np.linspace(0.0, sc.rig.duration, rows)
        s = np.zeros(rows)
        V = np.zeros(rows)
        kappa = cant = phi = np.zeros(rows)
        G_c = 1.12
        past = t / t[-1]
    a_y = V**2 * kappa * np.cos(phi) - g * np.sin(phi)  # [m/s^2] uncompensated, + outward-left
    if track is None:
        a_y = sc.rig.lateral_force(t) / M_CAR
    data.update({"t": t, "s": s, "v": V, "track.kappa": kappa, "track.cant": cant})
    data["carbody.y"] = -0.004 * a_y
    data["carbody.roll"] = 0.01 * a_y
    for body in ("carbody", "bogie1", "bogie2"):
        for k in ("z", "pitch", "yaw"):
            data[f"{body}.{k}"] = np.zeros(rows)
        if body != "carbody":
            data[f"{body}.y"] = -0.001 * a_y
            data[f"{body}.roll"] = 0.002 * a_y
    for body, x in BODY_X.items():
        cls = body.rstrip("0123456789")
        if track is not None:
            o, R = track.frame(s + x)
        else:
            o = np.column_stack([np.full(rows, x), np.zeros(rows), np.zeros(rows)])
            R = np.broadcast_to(np.eye(3), (rows, 3, 3))
        roll = data.get(f"{body}.roll", np.zeros(rows)) if cls != "wheelset" else np.zeros(rows)
        y = data.get(f"{body}.y", np.zeros(rows))
        local = np.column_stack([np.zeros(rows), y, np.full(rows, BODY_Z[cls])])
        pos = o + np.einsum("nij,nj->ni", R, local)
        rot = Rotation.from_matrix(R) * Rotation.from_euler("x", -roll[:, None])
        q = rot.as_quat()  # xyzw
        for j, a in enumerate("xyz"):
            data[f"{body}.pos_{a}"] = pos[:, j]
        for j, a in enumerate("xyzw"):
            data[f"{body}.quat_{a}"] = q[:, j]
    Q0 = M_AXLE * g / 2
    dQ = M_AXLE * a_y * H_COG / G_c  # [N] to the outer (right for a left curve) wheel
    resid = {1: off[1] - off[0], 2: off[1] - off[0], 3: off[3] - off[2], 4: off[3] - off[2]}
    for i in range(1, 5):
        r = 5.0e4 * resid[i] * past  # [N] per rad of offset difference
        Q_l, Q_r = Q0 - 0.5 * dQ + r, Q0 + 0.5 * dQ - r
        data[f"wheelset{i}.y"] = 0.002 * np.tanh(50 * kappa)
        for k in ("z", "roll", "yaw"):
            data[f"wheelset{i}.{k}"] = np.zeros(rows)
        for side, Q in (("l", Q_l), ("r", Q_r)):
            Y = Q * 0.3 * np.tanh(80 * kappa) * (1.0 if i in (1, 3) else -0.5)
            data[f"wheel{i}{side}.q"] = Q
            data[f"wheel{i}{side}.y"] = Y
            data[f"wheel{i}{side}.yq"] = Y / Q
            data[f"wheel{i}{side}.patches"] = np.ones(rows)
        data[f"axle{i}.dq"] = (Q_l - Q_r) / (Q_l + Q_r)
    F0 = M_CAR * g / 4
    dF = M_CAR / 2 * a_y * (H_COG - 0.85) / 1.9  # [N] per spring, right side gains
    for j in range(1, 5):
        right = j in (1, 3)
        o_j = off[j - 1]
        F = F0 + (dF if right else -dF) + 5.0e4 * o_j * past
        p_a = p_atm + F / A_E
        dpdt = np.gradient(p_a, t) if rows > 1 else np.zeros(rows)
        theta = o_j + (1.0 if right else -1.0) * 0.02 * np.tanh(a_y)
        mdot = np.where(np.abs(theta) > DEAD_ZONE, 0.05 * (theta - np.sign(theta) * DEAD_ZONE), 0.0)
        dt_all = np.diff(t, prepend=t[0])
        data[f"spring{j}.p_a"] = p_a
        data[f"spring{j}.p_b"] = p_a - 0.02 * dpdt
        data[f"spring{j}.d_a"] = (F - F0) / 3.0e5
        data[f"spring{j}.f"] = F
        data[f"lv{j}.theta"] = theta
        data[f"lv{j}.mdot"] = mdot
        data[f"lv{j}.m_supplied"] = np.cumsum(np.maximum(mdot, 0) * dt_all)
        data[f"lv{j}.m_exhausted"] = np.cumsum(np.maximum(-mdot, 0) * dt_all)
        data[f"spring{j}.m_a"] = p_a * 0.04 / (287.05 * 293.15)
        data[f"spring{j}.m_b"] = p_a * 0.04 / (287.05 * 293.15)
        data[f"orifice{j}.mdot"] = 1e-7 * dpdt
    data["dpv1.mdot"] = np.zeros(rows)
    data["dpv2.mdot"] = np.zeros(rows)
    geometry = {f"axle{i}_x": BODY_X[f"wheelset{i}"] for i in range(1, 5)}
    meta = {"scenario": sc.name, "scenario_text": sc.text, "status": "complete", "solver": "fake"}
    return Solution(data, meta, track, geometry)
