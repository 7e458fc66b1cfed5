"""Linear model (thesis eq. 39-49) and nonlinear quarter car against Table 1 numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.errors import ParameterError
from solver.pneumatics.linear_model import (
    LinearSpring,
    crossing_point,
    displacement_transmissibility,
    dynamic_stiffness,
    natural_frequencies,
    optimal_resistance,
    peak_frequency,
)
from solver.pneumatics.quarter_car import (
    load_pacini_spring,
    quarter_car_response,
    spring_network,
    step_metrics,
    step_response,
)


@pytest.fixture(scope="module")
def sp():
    return load_pacini_spring()


def test_linear_stiffnesses_and_frequencies_from_table1(sp):
    lin = sp.linear()
    # seed README (checked by computation): K_V1 = 35490, K_A = 18760, K_V12 = 7060 N/m,
    # f = 2.196 / 1.515 Hz; the thesis prints 2.214 / 1.523 Hz (section 4.1)
    assert lin.K_V1 == pytest.approx(35490, rel=5e-4)
    assert lin.K_A == pytest.approx(18760, rel=5e-4)
    assert lin.K_V12 == pytest.approx(7060, rel=5e-4)
    f_S, f_SV = natural_frequencies(lin)
    assert f_S == pytest.approx(2.196, rel=5e-3) and f_SV == pytest.approx(1.515, rel=5e-3)
    assert f_S == pytest.approx(2.214, rel=1e-2) and f_SV == pytest.approx(1.523, rel=1e-2)


def test_closed_spring_finite_difference_stiffness_equals_kv1_plus_ka(sp):
    net = spring_network(sp, None, reservoir=False)
    y0 = net.initial_state(u=[sp.h_0])
    d = 1e-5
    F = lambda h: (net.node_pressures(y0, [h])[0] - sp.p_atm) * sp.area(h)
    K_fd = -(F(sp.h_0 + d) - F(sp.h_0 - d)) / (2 * d)
    assert K_fd == pytest.approx(35490 + 18760, rel=1e-2)


def test_all_transmissibility_curves_pass_through_point_b(sp):
    lin = sp.linear()
    f_B, T_B = crossing_point(lin)
    for R_f in (1e5, 1e6, 3e6, 1e7, 1e8):
        T = abs(displacement_transmissibility(lin, R_f, np.array([f_B]))[0])
        assert T == pytest.approx(T_B, rel=1e-10)
    # limits: R_f -> 0 and inf give the undamped spring+reservoir and spring-only resonances
    assert abs(dynamic_stiffness(lin, 1e-6, np.array([1.0]))[0]) == pytest.approx(lin.K_SV)
    assert abs(dynamic_stiffness(lin, 1e14, np.array([1.0]))[0]) == pytest.approx(lin.K_S,
                                                                                   rel=1e-6)
    R_opt = optimal_resistance(lin)
    f_pk, T_pk = peak_frequency(lin, R_opt)
    assert f_pk == pytest.approx(f_B, rel=1e-6) and T_pk == pytest.approx(T_B, rel=1e-4)


def test_power_law_with_beta_one_reduces_to_three_element_stiffness(sp):
    # nonlinear network, small sinusoidal height (0.1 mm) at 1.8 Hz, power-law orifice with
    # beta = 1 and R = R_f: the force response must be K(i omega) of eq. 47 (linear model built
    # from the polynomial derivatives at h_0, so only the model structure is compared)
    R_f, f, amp = 3e6, 1.8, 1e-4
    net = spring_network(sp, None, power_law=(R_f, 1.0))
    t = np.arange(0.0, 3.0 + 1e-9, 1e-3)
    h = sp.h_0 + amp * np.sin(2 * np.pi * f * t)
    res = net.simulate(t, h[:, None], net.initial_state(u=[sp.h_0]), 1e-4)
    F = (res["spring.p"] - sp.p_atm) * np.array([sp.area(x) for x in h])
    F0 = (sp.p_0 - sp.p_atm) * sp.area(sp.h_0)
    sel = t >= 1.5
    A = np.column_stack([np.sin(2 * np.pi * f * t[sel]), np.cos(2 * np.pi * f * t[sel])])
    a, b = np.linalg.lstsq(A, F[sel] - F0, rcond=None)[0]
    K_sim = -(a + 1j * b) / amp   # F - F0 = -K (h - h0), h - h0 = amp sin
    lin = LinearSpring.from_data(sp.n, sp.p_0, sp.p_atm, sp.volume.slope(sp.h_0),
                                 sp.area.slope(sp.h_0), sp.area(sp.h_0), sp.volume(sp.h_0),
                                 sp.V_2, sp.R, sp.T_env, sp.M)
    K_lin = dynamic_stiffness(lin, R_f, np.array([f]))[0]
    assert abs(K_sim) == pytest.approx(abs(K_lin), rel=1e-2)
    assert np.angle(K_sim) == pytest.approx(np.angle(K_lin), abs=0.01)
    assert np.angle(K_lin) > 0.1  # the test runs where the orifice really matters


def _oscillation_frequency(t, z):
    zc = z - z[len(z) // 2:].mean()
    up = np.nonzero((zc[:-1] < 0) & (zc[1:] >= 0))[0]
    tc = t[up] - zc[up] * (t[up + 1] - t[up]) / (zc[up + 1] - zc[up])
    return (len(tc) - 1) / (tc[-1] - tc[0])


@pytest.mark.parametrize(("C", "which"), [(None, 0), (3e-6, 1)])
def test_small_step_oscillates_at_linear_natural_frequency(sp, C, which):
    # 0.1 mm road step; closed valve -> f_S, wide-open valve -> f_SV (eq. 44-45 with the
    # polynomial slopes at h_0, which differ from eq. 57-58 by < 0.2 %)
    t = np.arange(0.0, 3.0, 5e-4)
    res = quarter_car_response(sp, spring_network(sp, C), t, np.full_like(t, 1e-4), h_a=5e-5)
    f_exp = natural_frequencies(sp.linear())[which]
    assert _oscillation_frequency(t, res.z) == pytest.approx(f_exp, rel=1e-2)


def test_step_response_settles_at_the_step_and_damping_orders(sp):
    # physics: with the valve open the air redistributes and the body settles at z = step
    # (the spring returns to h_0); a closed valve gives an undamped spring (no settling)
    out = {}
    for C in (None, 10e-9):
        res, m = step_response(sp, C, t_end=5.0, h_a=2e-4, dt_out=5e-3)
        out[C] = m
        if C:
            assert res.z[-1] == pytest.approx(0.010, abs=2e-4)
            assert res.p_1[-1] == pytest.approx(res.p_2[-1], rel=1e-3)
    assert math.isnan(out[None].settling_2pct_s)
    assert out[None].overshoot > 0.95  # nearly undamped: peak about twice the step
    assert out[10e-9].peak_m < out[None].peak_m and out[10e-9].settling_2pct_s < 5.0


def test_step_metrics_on_a_known_curve():
    t = np.linspace(0, 10, 10001)
    z = 1.0 - np.exp(-t) * np.cos(2 * np.pi * t)   # peak near t = 0.5 is 1 + exp(-0.5)*...
    m = step_metrics(t, z, 1.0)
    assert m.peak_m == pytest.approx(1 + math.exp(-0.5 + 0.0), rel=2e-2)
    assert m.settling_2pct_s == pytest.approx(math.log(50), abs=0.5)


def test_loader_names_file_key_and_range(tmp_path, sp):
    from solver.pneumatics.quarter_car import parameter_file

    text = parameter_file("pacini_spring.toml").read_text()
    bad = tmp_path / "s.toml"
    bad.write_text(text.replace("M = 285.0", "M = -285.0"))
    with pytest.raises(ParameterError, match=r"s\.toml: spring\.M: .*allowed"):
        load_pacini_spring(bad)
    bad.write_text(text.replace("h_0 = 0.165", "h0 = 0.165"))
    with pytest.raises(ParameterError, match="h_0"):
        load_pacini_spring(bad)


def test_dynamic_stiffness_maximum_phase_lead_closed_form(sp):
    # three-element (Zener) stiffness: max phase lead asin((K_S - K_SV)/(K_S + K_SV)) at
    # omega = 1/(tau sqrt(K_S/K_SV))
    lin = sp.linear()
    R_f = 3e6
    w_max = 1.0 / (lin.tau(R_f) * math.sqrt(lin.K_S / lin.K_SV))
    f = np.array([w_max / (2 * math.pi)])
    phi = np.angle(dynamic_stiffness(lin, R_f, f))[0]
    assert phi == pytest.approx(math.asin((lin.K_S - lin.K_SV) / (lin.K_S + lin.K_SV)), rel=1e-12)
    assert np.angle(dynamic_stiffness(lin, R_f, f * 1.01))[0] < phi
    assert np.angle(dynamic_stiffness(lin, R_f, f / 1.01))[0] < phi
