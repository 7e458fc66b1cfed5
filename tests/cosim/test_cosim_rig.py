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
