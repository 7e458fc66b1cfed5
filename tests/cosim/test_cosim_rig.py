"""Stationary rig (paper section 4.1) through the co-simulation: LV dead zone, hysteresis, mass."""

from __future__ import annotations

import numpy as np
import pytest

from solver import load_scenario, simulate

DZ = np.radians(1.5)  # dead-zone half-width of narrow_gauge_emu_air.toml [rad]


@pytest.fixture(scope="module")
def rig(request):
    from conftest import SAMPLES

    return simulate(load_scenario(SAMPLES / "stationary_rig.toml"))


def _rig_file(tmp_path, samples, yaw_deg: float, force: float):
    text = (samples / "stationary_rig.toml").read_text()
    text = text.replace("value_deg = [0.0, 0.0, 4.0, 4.0, 0.0, 0.0]",
                        f"value_deg = [0.0, 0.0, {yaw_deg}, {yaw_deg}, 0.0, 0.0]")
    text = text.replace("value = [0.0, 0.0, 20000.0, 20000.0, 0.0, 0.0]",
                        f"value = [0.0, 0.0, {force}, {force}, 0.0, 0.0]")
    p = tmp_path / "rig.toml"
    p.write_text(text)
    return p


def test_zero_offsets_and_small_rotation_give_no_lv_flow(tmp_path, samples):
    p = _rig_file(tmp_path, samples, 0.5, 0.0)
    sol = simulate(load_scenario(p, **{"lv.offset_deg": [0.0] * 4}))
    assert sol.complete
    assert np.degrees(np.max(np.abs([sol[f"lv{j}.theta"] for j in range(1, 5)]))) < 1.5
    for j in range(1, 5):
        assert np.all(sol[f"lv{j}.mdot"] == 0.0)  # inside the dead zone the valve is shut
        p_a = sol[f"spring{j}.p_a"]
        assert np.max(np.abs(p_a - p_a[0])) / p_a[0] < 1e-3  # only the volume change of 0.5 deg


def test_full_programme_flows_only_beyond_the_dead_zone(rig):
    assert rig.complete
    for j in range(1, 5):
        th, q = rig[f"lv{j}.theta"], rig[f"lv{j}.mdot"]
        inside = np.abs(th) < DZ - 1e-9
        assert np.all(q[inside] == 0.0)
        beyond = np.abs(th) > DZ + np.radians(0.2)
        assert np.any(beyond), "the programme must drive the lever beyond the dead zone"
        assert np.all(np.sign(q[beyond]) == np.sign(th[beyond]))  # + supply above, - exhaust


def test_pressures_after_the_programme_differ_and_grow_with_diagonal_offset(tmp_path, samples):
    change = []
    for a in (0.0, 0.5, 1.0):  # diagonal difference (th1 + th4) - (th2 + th3) = 4a
        sol = simulate(load_scenario(samples / "stationary_rig.toml",
                                     **{"lv.offset_deg": [a, -a, -a, a]}))
        p = np.array([sol[f"spring{j}.p_a"] for j in range(1, 5)])
        change.append(np.max(np.abs(p[:, -1] - p[:, 0])))
    assert change[1] > 0.0 and change[2] > 0.0
    assert change[0] < change[1] < change[2], change


def test_air_mass_bookkeeping_is_exact(rig):
    m = sum(rig[f"spring{j}.m_a"] + rig[f"spring{j}.m_b"] for j in range(1, 5))
    net = sum(rig[f"lv{j}.m_supplied"] - rig[f"lv{j}.m_exhausted"] for j in range(1, 5))
    # the LVs are the only paths to the main reservoir and the atmosphere (DESIGN 5)
    assert np.max(np.abs((m - m[0]) - net)) <= 1e-12 * m[0]
    assert np.max(np.abs(net)) > 1e-4  # air did flow


def _relative_pose(sol, i, ws, bogie):
    """Wheelset CoG in the bogie's axes [m] and relative yaw [rad] at step i, from the global
    pose channels (an independent reading of the state)."""
    from scipy.spatial.transform import Rotation

    def pose(b):
        p = np.array([sol[f"{b}.pos_{a}"][i] for a in "xyz"])
        R = Rotation.from_quat([sol[f"{b}.quat_{a}"][i] for a in "xyzw"]).as_matrix()
        return p, R

    pw, Rw = pose(ws)
    pb, Rb = pose(bogie)
    rel = Rb.T @ (pw - pb)
    Rrel = Rb.T @ Rw
    return rel, np.arctan2(Rrel[1, 0], Rrel[0, 0])


def test_turntables_turn_the_wheelsets_so_the_primary_suspension_is_not_sheared(rig):
    # A rotational-resistance rig turns each bogie on a turntable: its rails, and so its
    # wheelsets, turn with it about the bogie centre. At the end of the rotation (4 deg, before
    # the lateral force) the wheelsets sit in the bogie as at t = 0 (no relative yaw, lateral or
    # longitudinal offset), so the primary springs carry no shear, and the wheel loads show no
    # warp: holding the wheelsets on straight rails while the bogie turns shears each axle
    # box by b sin(4 deg) = 73 mm (~366 kN) and gave Q1l/Q1r = 56.9/46.0 kN. What remains is
    # the LV air flow that the rod tilt starts (levers beyond the dead zone), ~0.7 kN per axle.
    t = rig["t"]
    i = int(np.argmin(np.abs(t - 40.0)))
    assert t[i] == pytest.approx(40.0)
    assert np.degrees(rig["rig.bogie_yaw"][i]) == pytest.approx(4.0)
    assert rig["rig.lateral_force"][i] == 0.0
    for a in range(1, 5):
        assert abs(rig[f"wheel{a}l.q"][i] - rig[f"wheel{a}r.q"][i]) <= 2.0e3
    for ws, bogie in (("wheelset1", "bogie1"), ("wheelset2", "bogie1"),
                      ("wheelset3", "bogie2"), ("wheelset4", "bogie2")):
        rel0, yaw0 = _relative_pose(rig, 0, ws, bogie)
        rel, yaw = _relative_pose(rig, i, ws, bogie)
        assert abs(yaw - yaw0) <= 1e-8  # no relative yaw (Newton step tolerance 1e-9 per coordinate)
        # CoG offsets: only the micrometres of bogie pitch/roll on the vertical primary springs
        # under the LV-driven load changes (1e-5 rad x 0.17 m), against 73 mm without turntables
        assert np.max(np.abs(rel[:2] - rel0[:2])) <= 1e-5
    # the bogies are turned relative to the carbody, front and rear in opposite senses
    _, yaw_f = _relative_pose(rig, i, "bogie1", "carbody")
    _, yaw_r = _relative_pose(rig, i, "bogie2", "carbody")
    assert np.degrees(yaw_f) == pytest.approx(4.0, abs=0.01)
    assert np.degrees(yaw_r) == pytest.approx(-4.0, abs=0.01)


def test_turning_the_bogie_tilts_the_lv_rod_as_the_closed_form_says():
    # Lever (length L_l, along x, horizontal) on the carbody, rod (length L_r) down to the bogie
    # at (x_r, y_r) = (0, +-1.0) m from the bogie centre. Turning the bogie by psi moves the rod
    # foot by dx = -y_r sin(psi), dy = y_r (cos(psi) - 1), so the lever end must satisfy
    # (L_l cos(th) - L_l - e dx)^2 + dy^2 + (L_l sin(th) + L_r)^2 = L_r^2 (carbody at rest; e the
    # lever direction along x). Solved here independently of the model: -2.35/-2.37 deg at 4 deg.
    from scipy.optimize import brentq

    from solver.rig_cosim import turntable_frames
    from solver.vehicle import QuasiStaticModel, steady_curving
    from solver.vehicle.frames import circular_frames

    model = QuasiStaticModel("narrow_gauge_emu")
    q = steady_curving(model, np.inf, 0.0, 0.0).q
    fr = circular_frames(model.arrays.x_off, 0.0, 0.0, 0.0)
    psi = np.radians(4.0)
    _, th0 = model.spring_and_lever(q, fr)
    _, th = model.spring_and_lever(q, turntable_frames(fr, psi))
    from solver.vehicle.kinematics import lever_geometry

    lv = model.params.levelling_valve
    L_l, L_r = lv.L_l, lv.L_r
    expected = []
    for row in lever_geometry(model.params):  # bogie index, pivot (3), rod point (3), .., e
        sign = 1.0 if int(row[0]) == 1 else -1.0  # front bogie +psi, rear -psi
        y_r, e = row[5], row[-1]
        dx, dy = -y_r * np.sin(sign * psi), y_r * (np.cos(psi) - 1.0)

        def gap(a, dx=dx, dy=dy, e=e):
            return ((L_l * np.cos(a) - L_l - e * dx) ** 2 + dy**2
                    + (L_l * np.sin(a) + L_r) ** 2 - L_r**2)

        expected.append(brentq(gap, -0.3, 0.0))
    assert np.degrees(th - th0) == pytest.approx(np.degrees(expected), abs=1e-3)


def test_rig_newton_carries_its_jacobian_from_step_to_step(rig):
    # the rig's full Newton reuses its Jacobian across steps and refreshes it only where the
    # contraction is slow (measured: 14 Jacobians for 580 steps); a fresh one at every step
    # would count at least one per step
    assert rig.meta["steps"] > 500
    assert 1 <= rig.meta["jacobians"] <= rig.meta["steps"] / 10
