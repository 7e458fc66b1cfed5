"""Air-spring deflections and levelling-valve lever angles from a solved state."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from solver.vehicle import QuasiStaticModel, steady_curving
from solver.vehicle.frames import circular_frames


@pytest.fixture(scope="module")
def cone():
    return QuasiStaticModel("narrow_gauge_emu", profiles="conical")


def test_deflections_agree_with_the_spring_elements(cone):
    # two separate computations of d_A: the element loop of the residual and the kinematics
    r = steady_curving(cone, 200.0, 0.1, 8.0)
    d_A, _ = cone.spring_and_lever(r.q, r.frames)
    for j in range(4):
        assert d_A[j] == pytest.approx(r[f"spring{j + 1}.d_a"], abs=1e-12)


def _reference_theta(p, j, dz, psi):
    """Brute-force linkage: rotate the rod point with the bogie (yaw psi, lift dz) and find
    the lever angle whose end is one rod length away (scalar root finding)."""
    lv = p.levelling_valve
    x_b = p.a if j < 2 else -p.a
    side = -1.0 if j % 2 == 0 else 1.0
    e = -1.0 if x_b > 0 else 1.0
    rod0 = np.array([e * lv.x_r, side * lv.y_r])  # from the bogie centre
    c, s = math.cos(psi), math.sin(psi)
    rod = np.array([x_b + c * rod0[0] - s * rod0[1], c * rod0[1] + s * rod0[0], lv.h_r + dz])
    pivot = np.array([x_b + e * lv.x_r - e * lv.L_l, side * lv.y_r, lv.h_r + lv.L_r])
    f = lambda th: np.linalg.norm(
        pivot + lv.L_l * np.array([e * math.cos(th), 0.0, math.sin(th)]) - rod) - lv.L_r
    return brentq(f, -0.6, 0.6, xtol=1e-14)


@pytest.mark.parametrize(("dz", "psi"), [(0.01, 0.0), (-0.02, 0.0), (0.0, math.radians(4.0)),
                                         (0.005, -math.radians(3.0))])
def test_lever_angle_matches_linkage_geometry(cone, dz, psi):
    # Straight track, carbody fixed; front bogie lifted by dz and yawed by psi relative to the
    # carbody. Small-lift limit: theta = dz / L_l; yaw tilts the rod (second order).
    p = cone.params
    fr = circular_frames(cone.arrays.x_off, 0.0, 0.0, 0.0)
    q = np.zeros(35)
    q[5 + 1] = dz
    q[5 + 4] = psi
    _, th = cone.spring_and_lever(q, fr)
    for j in (0, 1):
        assert th[j] == pytest.approx(_reference_theta(p, j, dz, psi), abs=1e-9)
    assert th[2] == pytest.approx(0.0, abs=1e-12) and th[3] == pytest.approx(0.0, abs=1e-12)
    if psi == 0.0:
        assert th[0] == pytest.approx(dz / p.levelling_valve.L_l, rel=0.05)
