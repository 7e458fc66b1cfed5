"""Flow laws and gas relations against closed forms, continuity and antisymmetry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solver.pneumatics.diff_pressure_valve import dpv_mass_flow
from solver.pneumatics.gas import polytropic_pressure, polytropic_temperature
from solver.pneumatics.levelling_valve import lv_mass_flow
from solver.pneumatics.orifice import (
    beater_conductance,
    isentropic_nozzle_mass_flow,
    iso6358_mass_flow,
    iso6358_subsonic_factor,
    nozzle_critical_ratio,
    nozzle_flow_function,
    power_law_mass_flow,
)
from solver.pneumatics.proportional_valve import circular_segment_area, spool_areas

pressures = st.floats(5e4, 2e6)
temperatures = st.floats(250.0, 350.0)
B, BLAM = 0.528, 0.999


def test_iso6358_choked_flow_equals_c_rho_p():
    # ISO 6358-1 choked flow: q = C rho_0 p_1 sqrt(T_0/T_1); numbers by hand:
    # 5e-9 * 1.185 * 6e5 = 3.555e-3; * sqrt(283.15/300) = 0.971511 -> 3.45372e-3 kg/s
    q = iso6358_mass_flow(6e5, 1e5, 300.0, 300.0, 5e-9, B, BLAM, 0.5, 0.0, 1.185, 283.15)
    assert q == pytest.approx(5e-9 * 1.185 * 6e5 * math.sqrt(283.15 / 300.0), rel=1e-14)
    assert q == pytest.approx(3.45372e-3, rel=1e-5)


def test_nozzle_choked_mass_flow_parameter_of_air():
    # textbook choked mass flow parameter of air (k = 1.4, R = 287): q sqrt(T)/(A p) = 0.040418
    q = isentropic_nozzle_mass_flow(1e6, 1e5, 300.0, 300.0, 1e-5, 1.4, 287.0, 0.999)
    assert q * math.sqrt(300.0) / (1e-5 * 1e6) == pytest.approx(0.040418, rel=1e-4)
    assert nozzle_critical_ratio(1.4) == pytest.approx(0.528282, rel=1e-5)


def test_nozzle_function_continuous_at_critical_ratio_with_standard_c2():
    # with C2 = sqrt(2k/(R(k-1))) (seed README) the subsonic branch meets C1 at P_cr
    r = nozzle_critical_ratio(1.4)
    lo = nozzle_flow_function(r, 1.4, 287.0, 0.999)
    hi = nozzle_flow_function(r * (1 + 1e-9), 1.4, 287.0, 0.999)
    assert hi == pytest.approx(lo, rel=1e-7)
    # linear band: continuous at r_lin and zero at r = 1
    assert nozzle_flow_function(0.999 + 1e-12, 1.4, 287.0, 0.999) == pytest.approx(
        nozzle_flow_function(0.999, 1.4, 287.0, 2.0), rel=1e-6)
    assert nozzle_flow_function(1.0, 1.4, 287.0, 0.999) == 0.0


@pytest.mark.parametrize("r0", [B, BLAM])
def test_iso6358_factor_continuous_at_b_and_beta_lam(r0):
    eps = 1e-10
    lo = iso6358_subsonic_factor(r0 - eps, B, BLAM, 0.5)
    hi = iso6358_subsonic_factor(r0 + eps, B, BLAM, 0.5)
    assert hi == pytest.approx(lo, abs=1e-6)


def test_iso6358_laminar_slope_is_thesis_k1():
    # thesis eq. 25: k1 = C rho / (1 - beta_lam) sqrt(1 - ((beta_lam - b)/(1 - b))^2)
    C, rho = 1e-8, 1.185
    k1 = C * rho / (1 - BLAM) * math.sqrt(1 - ((BLAM - B) / (1 - B)) ** 2)
    p1, p2 = 3e5, 3e5 - 50.0
    q = iso6358_mass_flow(p1, p2, 283.15, 283.15, C, B, BLAM, 0.5, 0.0, rho, 283.15)
    assert q == pytest.approx(k1 * (p1 - p2), rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(P_1=pressures, P_2=pressures, T_1=temperatures, T_2=temperatures)
def test_flow_laws_antisymmetric_when_ports_swap(P_1, P_2, T_1, T_2):
    iso = lambda a, b, ta, tb: iso6358_mass_flow(a, b, ta, tb, 5e-9, B, BLAM, 0.5, 0.0, 1.185,
                                                 283.15)
    noz = lambda a, b, ta, tb: isentropic_nozzle_mass_flow(a, b, ta, tb, 1e-5, 1.4, 287.0, 0.999)
    for f in (iso, noz):
        assert f(P_1, P_2, T_1, T_2) == pytest.approx(-f(P_2, P_1, T_2, T_1), rel=1e-12, abs=0)
    assert power_law_mass_flow(P_1, P_2, 2e3, 0.5, 100.0) == pytest.approx(
        -power_law_mass_flow(P_2, P_1, 2e3, 0.5, 100.0), rel=1e-12)
    assert dpv_mass_flow(P_1, P_2, 1.5e5, 2e3, 0.5, 100.0) == pytest.approx(
        -dpv_mass_flow(P_2, P_1, 1.5e5, 2e3, 0.5, 100.0), rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(P_1=pressures, P_2=pressures)
def test_iso6358_monotone_in_pressure_difference(P_1, P_2):
    f = lambda p2: iso6358_mass_flow(P_1, p2, 293.0, 293.0, 5e-9, B, BLAM, 0.5, 0.0, 1.185, 293.)
    assert f(min(P_2, P_1)) >= f(max(P_2, P_1)) - 1e-18


def test_power_law_matches_eq7_outside_band_and_is_continuous_at_band_edge():
    R, beta, band = 2e3, 0.5, 100.0
    assert power_law_mass_flow(5e5, 4e5, R, beta, band) == pytest.approx(1e5**0.5 / R)
    assert power_law_mass_flow(5e5, 5e5 - band * (1 - 1e-12), R, beta, band) == pytest.approx(
        band**0.5 / R, rel=1e-9)
    # Lipschitz at 0: finite slope band^(beta-1)/R
    assert power_law_mass_flow(1e5 + 1.0, 1e5, R, beta, band) == pytest.approx(
        band ** (beta - 1) / R, rel=1e-9)


def test_dpv_closed_below_set_and_driven_by_excess_above():
    assert dpv_mass_flow(5e5, 5e5 - 1.49e5, 1.5e5, 2e3, 0.5, 100.0) == 0.0
    # excess 40 kPa: sqrt(4e4)/2000 = 0.1 kg/s from high to low
    assert dpv_mass_flow(3e5, 5e5 - 0.1e5 + 0.0, 1.5e5, 2e3, 0.5, 100.0) == pytest.approx(-0.1)


THETA = np.array([-0.3, -0.1, -0.0349, 0.0349, 0.1, 0.3])
QTAB = np.array([-0.006, -0.003, 0.0, 0.0, 0.003, 0.006])
REF = (8.8e5, 4.07e5, 4.07e5, 101325.0, 293.15)


def _lv(theta, P_A, P_MR=8.8e5, P_at=101325.0, T=293.15):
    return lv_mass_flow(theta, P_A, T, P_MR, T, P_at, T, THETA, QTAB, 6, 0.0349, *REF, 1.4,
                        287.05, 0.999)


@settings(max_examples=200, deadline=None)
@given(theta=st.floats(-0.0349, 0.0349), P_A=pressures, P_MR=pressures)
def test_lv_zero_flow_inside_dead_zone_for_any_pressures(theta, P_A, P_MR):
    assert _lv(theta, P_A, P_MR) == 0.0


def test_lv_sign_and_unit_scaling_at_reference_pressures():
    # at the reference pressures the flow is the table value (scaling factor 1)
    assert _lv(0.1, 4.07e5) == pytest.approx(0.003, rel=1e-12)
    assert _lv(-0.1, 4.07e5) == pytest.approx(-0.003, rel=1e-12)
    assert _lv(0.2, 4.07e5) == pytest.approx(0.0045, rel=1e-12)
    # supply above the dead zone is positive, exhaust below negative, at other pressures too
    assert _lv(0.05, 6e5) > 0.0 and _lv(-0.05, 2e5) < 0.0
    # choked supply (P_A / P_MR < 0.528 both): flow independent of P_A
    assert _lv(0.1, 3.0e5) == pytest.approx(_lv(0.1, 4.07e5), rel=1e-12)
    # higher spring pressure, less exhaust pressure ratio margin: smaller supply
    assert _lv(0.1, 7e5) < _lv(0.1, 4.07e5)


def test_polytropic_relations_closed_forms():
    # P = P0 (rho/rho0)^kappa; doubling density at kappa = 1.4 gives 2^1.4 = 2.639016
    assert polytropic_pressure(2.0, 1.0, 1e5, 1.0, 1.4) == pytest.approx(1e5 * 2.639016, rel=1e-6)
    assert polytropic_temperature(2.639016e5, 1e5, 300.0, 1.4) == pytest.approx(
        300.0 * 2.0**0.4, rel=1e-6)


def test_beater_conductance_and_spool_areas():
    # C = 0.128e-8 d^2 (d in mm): 1 mm -> 1.28e-9, 2 mm -> 5.12e-9 m^3/(s Pa)
    assert beater_conductance(1e-3) == pytest.approx(1.28e-9)
    assert beater_conductance(2e-3) == pytest.approx(5.12e-9)
    R = 3e-3
    assert circular_segment_area(0.0, R) == pytest.approx(math.pi * R**2 / 2, rel=1e-12)
    assert circular_segment_area(-R, R) == pytest.approx(math.pi * R**2)
    # eq. 52-53 with Table 3: both paths closed for |x_s| <= p_w - R_h = 0.1 mm
    assert spool_areas(0.05e-3, R, 3.1e-3, 1.0) == (0.0, 0.0)
    A_in, A_ex = spool_areas(6.1e-3, R, 3.1e-3, 1.0)
    assert A_in == pytest.approx(math.pi * R**2) and A_ex == 0.0
    A_in, A_ex = spool_areas(-3.1e-3, R, 3.1e-3, 1.0)
    assert A_in == 0.0 and A_ex == pytest.approx(math.pi * R**2 / 2)


def test_air_spring_stopper_and_force():
    from solver.pneumatics.air_spring import AirSpring, Shape, stopper_force

    # stopper acts only beyond the clearance, linearly, pushing the ends apart in compression
    assert stopper_force(0.02, 0.03, 0.04, 1e6) == 0.0
    assert stopper_force(0.035, 0.03, 0.04, 1e6) == pytest.approx(5e3)
    assert stopper_force(-0.05, 0.03, 0.04, 1e6) == pytest.approx(-1e4)
    s = AirSpring(Shape.polynomial([0.04, -0.18]), Shape.table([-0.1, 0.1], [0.17, 0.19]),
                  "deflection", 0.0, 1e6, 0.03, 0.04)
    # F = (P - P_at) A_e(d) + F_S: at d = 0.05 the area table gives 0.185 m^2
    assert s.force(5e5, 0.05, 1e5) == pytest.approx(4e5 * 0.185 + 2e4)


def test_lever_angle_geometry():
    from solver.pneumatics.levelling_valve import lever_angle, lv_lever_angle

    L, Lr = 0.2, 0.5
    # levelled: rod vertical below the lever end, lever horizontal
    assert lever_angle(L, 0.0, -Lr, L, Lr) == pytest.approx(0.0, abs=1e-15)
    # any solution satisfies the rod-length constraint
    for B in [(0.21, 0.03, -0.47), (0.18, -0.05, -0.52), (0.2, 0.0, -0.45)]:
        t = lever_angle(*B, L, Lr)
        E = (L * math.cos(t), 0.0, L * math.sin(t))
        assert math.dist(E, B) == pytest.approx(Lr, rel=1e-12)
    # carbody 5 mm down (rod end 5 mm up): t = asin(dz/L) to first order -> supply side
    d = 1e-4
    assert lv_lever_angle(L, 0, -Lr + d, L, 0, -Lr, L, Lr, 0.0) == pytest.approx(d / L, rel=1e-3)
    # bogie yaw moves the rod end sideways by e: the rod tilts and the lever end drops by about
    # e^2 / (2 L_rod), t ~ -e^2 / (2 L L_rod), the same for +e and -e
    e = 0.02
    t_p = lv_lever_angle(L, e, -Lr, L, 0, -Lr, L, Lr, 0.0)
    t_m = lv_lever_angle(L, -e, -Lr, L, 0, -Lr, L, Lr, 0.0)
    assert t_p == pytest.approx(-(e**2) / (2 * L * Lr), rel=2e-2) and t_p == pytest.approx(t_m)
    assert lv_lever_angle(L, 0, -Lr, L, 0, -Lr, L, Lr, 0.01) == pytest.approx(0.01)
    assert math.isnan(lever_angle(L, 0.0, -2.0, L, Lr))  # rod too short
