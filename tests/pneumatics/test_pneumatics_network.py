"""Network + RK4: closed forms, mass conservation, RK4 order, DPV and LV behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.errors import ParameterError
from solver.pneumatics.air_spring import Shape
from solver.pneumatics.network import (
    BoundarySpec,
    LinkSpec,
    VolumeSpec,
    build_network,
    load_network,
    parameter_file,
    vehicle_air_suspension,
)

R_GAS = 287.05


@pytest.mark.parametrize("kappa", [1.0, 1.4])
def test_closed_spring_compression_is_polytropic(kappa):
    # closed spring V(x) = 0.04 - 0.18 x compressed by 50 mm: P = P0 (V0/V1)^kappa
    net = build_network([VolumeSpec("a", Shape.polynomial([0.04, -0.18]), 4e5, 293.15, kappa,
                                    "d")], [], [], R_GAS)
    t = np.linspace(0.0, 1.0, 11)
    U = (0.05 * t)[:, None]
    res = net.simulate(t, U, net.initial_state(u=[0.0]), 1e-3)
    V1 = 0.04 - 0.18 * 0.05
    assert res["a.p"][-1] == pytest.approx(4e5 * (0.04 / V1) ** kappa, rel=1e-13)
    T_expected = 293.15 * (0.04 / V1) ** (kappa - 1.0)
    assert res["a.T"][-1] == pytest.approx(T_expected, rel=1e-12)


def test_adiabatic_choked_blowdown_matches_closed_form():
    # rigid V discharging through a choked nozzle, isentropic gas (kappa = k):
    # P/P0 = (1 + (k-1)/2 a t)^(-2k/(k-1)), a = CfA C1 R sqrt(T0) / V   (derivation in comments
    # of DESIGN-independent algebra: drho/dt = -CfA C1 P / (V sqrt T), P ~ rho^k, T ~ rho^(k-1))
    k, V, CfA, P0, T0 = 1.4, 0.01, 2e-6, 1e6, 300.0
    net = build_network([VolumeSpec("v", V, P0, T0, k)], [BoundarySpec("atm", 1e4, 300.0)],
                        [LinkSpec("n", "nozzle", ("v", "atm"), {"CfA": CfA, "k": k})], R_GAS)
    t = np.linspace(0.0, 2.0, 21)
    res = net.simulate(t, np.zeros((21, 0)), net.initial_state(), 1e-3)
    C1 = math.sqrt(k / R_GAS * (2 / (k + 1)) ** ((k + 1) / (k - 1)))
    a = CfA * C1 * R_GAS * math.sqrt(T0) / V
    P_exact = P0 * (1 + 0.5 * (k - 1) * a * t) ** (-2 * k / (k - 1))
    assert np.all(P_exact > 1e4 / 0.528)  # still choked over the whole run
    np.testing.assert_allclose(res["v.p"], P_exact, rtol=1e-9)


def test_choked_filling_from_constant_source_is_linear_in_time():
    # ISO 6358 choked: q = C rho_ref P_s sqrt(T_ref/T_s) constant while P_v < b P_s
    C, Ps, Ts = 2e-9, 1.2e6, 293.15
    net = build_network([VolumeSpec("v", 0.005, 1e5, 293.15, 1.4)],
                        [BoundarySpec("src", Ps, Ts)],
                        [LinkSpec("o", "iso6358", ("src", "v"), {"C": C, "T_ref": 293.15,
                                                                 "rho_ref": 1.2})], R_GAS)
    t = np.linspace(0.0, 1.0, 11)
    res = net.simulate(t, np.zeros((11, 0)), net.initial_state(), 1e-2)
    q = C * 1.2 * Ps
    assert np.all(res["v.p"] < 0.528 * Ps)
    np.testing.assert_allclose(res["v.m"] - res["v.m"][0], q * t, rtol=1e-12, atol=1e-18)
    sup, exh = net.boundary_exchange(res.y[-1])
    assert sup == pytest.approx(q * 1.0, rel=1e-12) and exh == 0.0


def _vehicle():
    return vehicle_air_suspension()


def test_vehicle_network_conserves_mass_with_lv_and_dpv_closed():
    # 4 springs + reservoirs + orifices + LVs in their dead zone + DPVs below dP_set:
    # total mass constant to 1e-10 over 1e5 RK4 steps while the springs are pumped
    net = _vehicle()
    n_t = 1001
    t = np.linspace(0.0, 10.0, n_t)
    U = np.zeros((n_t, 8))
    for j in range(4):
        U[:, j] = 0.02 * np.sin(2 * np.pi * (0.7 + 0.3 * j) * t + j)
        U[:, 4 + j] = 0.03 * np.sin(2 * np.pi * 0.5 * t + j)  # inside +-0.0349 rad
    res = net.simulate(t, U, net.initial_state(u=U[0]), 1e-4)  # 1e5 steps
    m = res.total_mass()
    assert np.max(np.abs(m / m[0] - 1.0)) < 1e-10
    assert np.all(res.q[:, [1, 3, 5, 7, 8, 9]] == 0.0)
    assert np.ptp(res["spring1.a.p"]) > 1e4  # the springs really were pumped


def test_mass_change_equals_supplied_minus_exhausted_with_lv_flow():
    net = _vehicle()
    n_t = 401
    t = np.linspace(0.0, 20.0, n_t)
    U = np.zeros((n_t, 8))
    U[:, 4] = 0.2 * np.sin(2 * np.pi * 0.1 * t)     # lv1 supplies then exhausts
    U[:, 6] = 0.15                                   # lv3 supplies
    U[:, 7] = -0.15                                  # lv4 exhausts -> DPV2 opens later
    res = net.simulate(t, U, net.initial_state(u=U[0]), 1e-3)
    m = res.total_mass()
    sup = np.array([net.boundary_exchange(y)[0] for y in res.y])
    exh = np.array([net.boundary_exchange(y)[1] for y in res.y])
    assert sup[-1] > 1e-2 and exh[-1] > 1e-2
    np.testing.assert_allclose(m - m[0], sup - exh, rtol=0, atol=1e-12 * m[0])


def test_rk4_error_drops_sixteen_fold_when_step_halves():
    # smooth nonlinear case: linear power law (beta = 1, no band) between two volumes at
    # different pressures, P ~ m^1.4. (Inputs are interpolated linearly between samples, which is
    # second order, so the order test runs with constant inputs.)
    net = build_network(
        [VolumeSpec("a", 0.004, 3e5, 290.0, 1.4), VolumeSpec("b", 0.01, 3e5, 290.0, 1.4)], [],
        [LinkSpec("o", "power_law", ("a", "b"), {"R": 2e7, "beta": 1.0, "dP_lin": 0.0})], R_GAS)
    y0 = net.initial_state({"a": 6e5})
    t = np.array([0.0, 0.5])
    U = np.zeros((2, 0))
    run = lambda h: net.simulate(t, U, y0, h).y[-1, 0]
    ref = run(0.5 / 4096)
    e1, e2, e3 = (abs(run(h) - ref) for h in (0.5 / 8, 0.5 / 16, 0.5 / 32))
    assert 13.0 < e1 / e2 < 19.0 and 13.0 < e2 / e3 < 19.0, (e1 / e2, e2 / e3)


def test_dpv_settles_at_set_pressure_and_conserves_mass():
    dP_set = 1.5e5
    net = build_network(
        [VolumeSpec("r", 0.04, 6e5, 293.15, 1.4), VolumeSpec("l", 0.04, 3e5, 293.15, 1.4)], [],
        [LinkSpec("dpv", "dpv", ("r", "l"), {"dP_set": dP_set, "R": 2000.0, "beta": 0.5,
                                              "dP_lin": 100.0})], R_GAS)
    t = np.linspace(0.0, 30.0, 301)
    res = net.simulate(t, np.zeros((301, 0)), net.initial_state(), 1e-3)
    dP = res["r.p"] - res["l.p"]
    assert dP[0] == pytest.approx(3e5)
    assert np.all(np.diff(dP) <= 1e-9)                 # monotone, no overshoot
    assert dP[-1] == pytest.approx(dP_set, abs=5.0)     # settles at dP_set (within 5 Pa)
    assert dP[-1] >= dP_set - 1e-6
    m = res.total_mass()
    assert np.max(np.abs(m / m[0] - 1)) < 1e-13


def test_advance_interpolates_inputs_and_matches_simulate():
    net = _vehicle()
    u0 = np.zeros(8)
    u1 = np.zeros(8)
    u1[:4] = 0.01
    u1[4] = 0.2
    y0 = net.initial_state(u=u0)
    y1, q1 = net.advance(y0, 0.0, 0.05, u0, u1, 1e-3)
    res = net.simulate([0.0, 0.05], np.vstack([u0, u1]), y0, 1e-3)
    np.testing.assert_array_equal(y1, res.y[-1])
    assert q1[net.link_index["lv1"]] > 0.0


def test_loader_rejects_unknown_and_out_of_range_keys(tmp_path):
    text = parameter_file("paper_air_suspension.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("dP_set = 1.5e5", "dP_sett = 1.5e5", 1))
    with pytest.raises(ParameterError, match=r"link\[8\]"):
        load_network(bad)
    bad.write_text(text.replace("beta = 0.5", "beta = 3.0", 1))
    with pytest.raises(ParameterError, match="beta.*out of range"):
        load_network(bad)


def test_proportional_valve_full_open_is_choked_nozzle_of_the_port_area():
    # thesis eq. 52-54, Table 3: x_s beyond p_w + R_h opens pi R_h^2; choked from 13.79 bar
    # into 3 bar: q = C_f pi R_h^2 P_u C1 / sqrt(T)
    net = build_network(
        [VolumeSpec("s", 0.003, 3e5, 283.15, 1.4)],
        [BoundarySpec("sup", 13.79e5, 283.15), BoundarySpec("atm", 1.01e5, 283.15)],
        [LinkSpec("pv", "proportional_valve", ("s", "sup", "atm"),
                  {"C_f": 0.25, "R_h": 3e-3, "p_w": 3.1e-3, "n_h": 1.0, "k": 1.4}, "x_s")], 287.0)
    y0 = net.initial_state(u=[0.0])
    C1 = math.sqrt(1.4 / 287.0 * (2 / 2.4) ** (2.4 / 0.4))
    q_in = 0.25 * math.pi * 9e-6 * 13.79e5 * C1 / math.sqrt(283.15)
    assert net.rhs(y0, [7e-3])[1][0] == pytest.approx(q_in, rel=1e-12)
    assert net.rhs(y0, [0.05e-3])[1][0] == 0.0            # closed centre
    assert net.rhs(y0, [-7e-3])[1][0] < 0.0               # exhaust to atmosphere


def test_compressor_delivers_its_table_until_cut_out():
    table = ([1e5, 1.5e6], [1e-3, 5e-4])
    net = build_network(
        [VolumeSpec("tank", 0.002, 8e5, 293.15, 1.4)], [BoundarySpec("atm", 101325.0, 293.15)],
        [LinkSpec("c", "compressor", ("atm", "tank"), {"P_cut": 1.0e6}, table=table)], R_GAS)
    q = net.rhs(net.initial_state(), [])[1][0]
    assert q == pytest.approx(1e-3 + (8e5 - 1e5) / 1.4e6 * (5e-4 - 1e-3))   # linear table
    assert net.rhs(net.initial_state({"tank": 1.01e6}), [])[1][0] == 0.0


def test_vehicle_channels_use_registry_names():
    from solver.pneumatics.network import vehicle_channels
    from solver.variables import CHANNELS

    net = _vehicle()
    t = np.linspace(0.0, 0.1, 3)
    res = net.simulate(t, np.zeros((3, 8)), net.initial_state(u=np.zeros(8)), 1e-3)
    ch = vehicle_channels(res)
    assert set(ch) <= set(CHANNELS) and len(ch) == 4 * 6 + 2
    assert ch["spring3.p_a"][0] == pytest.approx(4.07e5)


def test_builder_rejects_out_of_range_polytropic_index():
    with pytest.raises(ParameterError, match=r"a\.kappa.*allowed"):
        build_network([VolumeSpec("a", 0.01, 3e5, 290.0, 1.6)], [], [])


def test_lv_supply_path_flowing_backwards_returns_air_to_the_supply():
    # spring above the main-reservoir pressure with the lever on the supply side: the open
    # supply path flows back into the main reservoir (no check valve); nothing is exhausted
    net = _vehicle()
    u = np.zeros(8)
    u[4] = 0.2
    y0 = net.initial_state({v: 9.5e5 for v in net.volume_names}, u=u)
    res = net.simulate([0.0, 0.5], np.vstack([u, u]), y0, 1e-3)
    assert res["lv1.mdot"][0] < 0.0 and res["lv1.mdot"][-1] < 0.0
    sup, exh = net.boundary_exchange(res.y[-1])
    m = res.total_mass()
    assert sup < 0.0 and exh == 0.0
    assert m[-1] - m[0] == pytest.approx(sup - exh, rel=1e-10)


def test_vehicle_file_air_spring_force_and_strict_shape_tables(tmp_path):
    net = _vehicle()
    s = net.air_springs["spring1.a"]
    # paper eq. 8 at d_A = 0: (P_0 - P_at) A_e = (4.07e5 - 101325) * 0.18 = 55021.5 N
    assert s.force(4.07e5, 0.0, 101325.0) == pytest.approx(55021.5)
    # stopper beyond 40 mm compression: 2e6 N/m * 10 mm added
    assert s.force(4.07e5, 0.05, 101325.0) - (4.07e5 - 101325.0) * (0.18 + 0.1 * 0.05) == (
        pytest.approx(2e4))
    text = parameter_file("paper_air_suspension.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("coefficients = [0.18, 0.10] }", "coefficients = [0.18], x = [1] }"))
    with pytest.raises(ParameterError, match=r"air_spring\.standard\.area\.x: unknown key"):
        load_network(bad)


def test_vehicle_dpv_limits_left_right_imbalance_to_its_set_pressure():
    net = _vehicle()
    P0 = {v: 4.07e5 for v in net.volume_names}
    P0.update({"spring1.a": 6.0e5, "spring1.b": 6.0e5, "spring2.a": 3.0e5, "spring2.b": 3.0e5})
    u = np.zeros(8)
    t = np.linspace(0.0, 60.0, 61)
    res = net.simulate(t, np.zeros((61, 8)), net.initial_state(P0, u=u), 1e-3)
    dP = res["spring1.b.p"] - res["spring2.b.p"]
    assert dP[-1] == pytest.approx(1.5e5, abs=20.0)          # DPV set pressure
    assert res["spring1.a.p"][-1] == pytest.approx(res["spring1.b.p"][-1], abs=1.0)
    assert np.all(res["dpv1.mdot"] >= 0.0)                    # right (high) to left only
    m = res.total_mass()
    assert abs(m[-1] / m[0] - 1) < 1e-12
