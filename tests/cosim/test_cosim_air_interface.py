"""The vehicle-air interface against closed forms: spring force, stiffness, dead-zone override."""

from __future__ import annotations

import numpy as np
import pytest

from solver.constants import p_atm
from solver.cosim import air_network
from solver.coupling import AirVehicleCoupling
from solver.vehicle import QuasiStaticModel

# narrow_gauge_emu_air.toml: A_e = 0.20 + 0.05 d [m^2], V_A = 0.040 - 0.20 d [m^3]
A_E, DA, V_A, DV = 0.20, 0.05, 0.040, -0.20


@pytest.fixture(scope="module")
def model():
    return QuasiStaticModel("narrow_gauge_emu")


@pytest.mark.parametrize("kappa", [1.0, 1.2, 1.4])
def test_spring_force_and_closed_spring_stiffness_match_the_polytropic_closed_form(model, kappa):
    cp = AirVehicleCoupling(model, air_network("narrow_gauge_emu", kappa), np.zeros(4))
    u = np.zeros(8)
    y = cp.initial_state(u, np.full(4, 73.5e3))
    F, k = cp.spring_forces(y, u)
    assert F == pytest.approx(np.full(4, 73.5e3), rel=1e-12)  # paper eq. 8 at d_A = 0
    P = p_atm + 73.5e3 / A_E
    # fixed air mass, P V^kappa = const: dF/dd = kappa P A_e (-dV/dd)/V + (P - P_at) dA_e/dd
    k_ref = kappa * P * A_E * (-DV) / V_A + (P - p_atm) * DA
    assert k == pytest.approx(np.full(4, k_ref), rel=1e-6)


def test_initial_state_has_no_orifice_flow(model):
    cp = AirVehicleCoupling(model, air_network("narrow_gauge_emu"), np.zeros(4))
    u = np.zeros(8)
    ch = cp.channels(cp.initial_state(u, np.full(4, 70e3)), u)
    for j in range(1, 5):
        assert ch[f"spring{j}.p_a"] == ch[f"spring{j}.p_b"]
        assert ch[f"orifice{j}.mdot"] == 0.0


def test_dead_zone_override_shifts_the_valve_characteristic(model):
    net = air_network("narrow_gauge_emu")
    dz_file = next(ln for ln in net.links if ln.name == "lv1").params["theta_dz"]  # 1.5 deg
    wide = AirVehicleCoupling(model, net, np.zeros(4), dead_zone=np.radians(4.0))
    theta = np.radians(np.array([3.9, -3.9, 5.0, -6.0]))
    u = wide.inputs_from(np.zeros(4), theta)
    # the valve sees sign(theta) max(|theta| - (dz_new - dz_file), 0)
    expect = np.sign(theta) * np.maximum(np.abs(theta) - (np.radians(4.0) - dz_file), 0.0)
    assert u[4:] == pytest.approx(expect, abs=1e-15)
    assert np.all(np.abs(u[4:6]) < dz_file)  # |theta| < 4 deg: inside the new dead zone
