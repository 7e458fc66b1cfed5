"""Exact Hertz contact and Kalker's coefficient table."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from solver.contact import contact_modulus, hertz_contact, hertz_m_n, kalker_coefficients
from solver.contact.kalker import KALKER_TABLE

E_STAR = contact_modulus(2.1e11, 0.28)


def test_sphere_on_plane_closed_form():
    # Johnson (1985) eq. 4.22-4.23: a^3 = 3NR/(4E*), delta = a^2/R, p0 = 3N/(2 pi a^2)
    R, N = 0.46, 5.0e4
    h = hertz_contact(1 / (2 * R), 1 / (2 * R), N, E_STAR)
    a = (3 * N * R / (4 * E_STAR)) ** (1 / 3)
    assert h.a == pytest.approx(a, rel=1e-9)
    assert h.b == pytest.approx(a, rel=1e-9)
    assert h.delta == pytest.approx(a * a / R, rel=1e-9)
    assert h.p0 == pytest.approx(3 * N / (2 * math.pi * a * a), rel=1e-9)
    assert h.K_H == pytest.approx(N / (a * a / R) ** 1.5, rel=1e-9)


# Hertz's coefficients m, n: Timoshenko & Goodier, Theory of Elasticity (1951), table in §140
# (also Boresi, Advanced Mechanics of Materials); printed to 3-4 digits
MN_TABLE = [
    (90, 1.000, 1.000), (80, 1.128, 0.893), (70, 1.284, 0.802), (60, 1.486, 0.717),
    (50, 1.754, 0.641), (40, 2.136, 0.567), (30, 2.731, 0.493), (20, 3.813, 0.4125),
    (10, 6.604, 0.3112),
]


@pytest.mark.parametrize(("theta", "m", "n"), MN_TABLE)
def test_classic_m_n_coefficients(theta, m, n):
    mm, nn = hertz_m_n(theta)
    assert mm == pytest.approx(m, rel=2e-3)
    assert nn == pytest.approx(n, rel=3e-3)


def _boussinesq_displacement(x0, y0, a, b, p0):
    """Normal surface displacement (both bodies, 1/(pi E*)) of the Hertz pressure, integrated
    numerically along rays from (x0, y0): u = 1/(pi E*) int dtheta int p(P + rho e) drho."""

    def ray(theta):
        c, s = math.cos(theta), math.sin(theta)
        # 1 - ((x0 + rho c)/a)^2 - ((y0 + rho s)/b)^2 = A0 - 2 B0 rho - C0 rho^2
        C0 = (c / a) ** 2 + (s / b) ** 2
        B0 = x0 * c / a**2 + y0 * s / b**2
        A0 = 1 - (x0 / a) ** 2 - (y0 / b) ** 2
        rho1 = (-B0 + math.sqrt(B0 * B0 + A0 * C0)) / C0
        val, _ = quad(lambda rho: math.sqrt(max(A0 - 2 * B0 * rho - C0 * rho * rho, 0.0)),
                      0.0, rho1, limit=200)
        return val

    val, _ = quad(ray, 0.0, 2 * math.pi, limit=200)
    return p0 * val / (math.pi * E_STAR)


def test_elliptic_case_against_boussinesq_integral():
    # wheel-on-rail like curvature sums: the pressure found must give the displacement
    # delta - A x^2 - B y^2 inside the ellipse (independent numerical integration)
    A, B, N = 1.087, 3.8, 8.0e4
    h = hertz_contact(A, B, N, E_STAR)
    assert h.b < h.a  # larger curvature sum across y -> shorter semi-axis along y
    assert 2 * math.pi * h.a * h.b * h.p0 / 3 == pytest.approx(N, rel=1e-12)
    for x0, y0 in [(0.0, 0.0), (0.5 * h.a, 0.0), (0.0, 0.6 * h.b), (0.3 * h.a, -0.4 * h.b)]:
        u = _boussinesq_displacement(x0, y0, h.a, h.b, h.p0)
        assert u == pytest.approx(h.delta - A * x0**2 - B * y0**2, rel=2e-6)


def test_hertz_scaling_with_load():
    # a ~ N^(1/3), delta ~ N^(2/3): N = K_H delta^1.5 independent of N
    h1 = hertz_contact(1.0, 5.0, 1e4, E_STAR)
    h2 = hertz_contact(1.0, 5.0, 8e4, E_STAR)
    assert h2.a / h1.a == pytest.approx(2.0, rel=1e-9)
    assert h2.delta / h1.delta == pytest.approx(4.0, rel=1e-9)
    assert h2.K_H == pytest.approx(h1.K_H, rel=1e-9)


# --- Kalker ---------------------------------------------------------------------------------
# spot values of Kalker (1990) Table E.3: (a/b, nu, C11, C22, C23, C33)
KALKER_POINTS = [
    (1.0, 0.25, 4.12, 3.67, 1.47, 1.19),
    (0.1, 0.0, 2.51, 2.51, 0.334, 6.42),
    (0.5, 0.5, 4.83, 3.14, 1.07, 2.22),
    (1 / 0.2, 0.25, 7.78, 8.14, 6.63, 0.601),
    (1 / 0.6, 0.5, 5.80, 5.04, 2.50, 0.751),
]


@pytest.mark.parametrize(("ab", "nu", "c11", "c22", "c23", "c33"), KALKER_POINTS)
def test_kalker_table_values_reproduced(ab, nu, c11, c22, c23, c33):
    got = kalker_coefficients(ab, nu)
    np.testing.assert_allclose(got, (c11, c22, c23, c33), rtol=1e-9)


def test_kalker_table_nu_zero_longitudinal_equals_lateral():
    # for nu = 0 the longitudinal and lateral problems coincide: C11 = C22 (Kalker 1990)
    np.testing.assert_array_equal(KALKER_TABLE[:, :, 0, 0], KALKER_TABLE[:, :, 1, 0])


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.5])
def test_kalker_narrow_ellipse_asymptotes(nu):
    # a/b -> 0 (Kalker 1967): C11 -> pi^2/(4(1-nu)), C22 -> pi^2/4, C33 -> pi^2/(16(1-nu) a/b);
    # the table row a/b = 0.1 is within a few per cent of these limits
    c11, c22, _, c33 = kalker_coefficients(0.1, nu)
    assert c11 == pytest.approx(math.pi**2 / (4 * (1 - nu)), rel=0.03)
    assert c22 == pytest.approx(math.pi**2 / 4, rel=0.03)
    assert c33 == pytest.approx(math.pi**2 / (16 * (1 - nu) * 0.1), rel=0.06)


def test_kalker_interpolation_between_rows_and_in_nu():
    # linear in a/b between rows; quadratic in nu through the three tabulated values
    mid = kalker_coefficients(0.85, 0.25)
    np.testing.assert_allclose(mid, 0.5 * (np.array(kalker_coefficients(0.8, 0.25))
                                           + np.array(kalker_coefficients(0.9, 0.25))), rtol=1e-12)
    c = [kalker_coefficients(1.0, nu)[0] for nu in (0.0, 0.25, 0.5)]
    lag = np.polyfit([0.0, 0.25, 0.5], c, 2)
    assert kalker_coefficients(1.0, 0.28)[0] == pytest.approx(np.polyval(lag, 0.28), rel=1e-12)
    with pytest.raises(ValueError, match="Poisson"):
        kalker_coefficients(1.0, 0.6)


@pytest.mark.parametrize("nu", [0.0, 0.28, 0.5])
def test_kalker_beyond_the_table_follows_the_asymptotes_continuously(nu):
    # g < 0.1: the end row scaled by Kalker's g -> 0 asymptotes; C11 for a > b grows like
    # 2 pi/((al - 2 nu) g) (1 + (3 - ln 4)/(al - 2 nu)), al = ln(16/g^2) (Kalker 1990 §E);
    # C11 for a < b tends to a constant
    for ab in (0.1, 10.0):
        inside = np.array(kalker_coefficients(ab * (1 + 1e-9) if ab < 1 else ab * (1 - 1e-9), nu))
        outside = np.array(kalker_coefficients(ab * (1 - 1e-9) if ab < 1 else ab * (1 + 1e-9), nu))
        np.testing.assert_allclose(outside, inside, rtol=1e-6)
    c_10, c_50 = kalker_coefficients(10.0, nu)[0], kalker_coefficients(50.0, nu)[0]
    al10, al50 = math.log(16 * 100), math.log(16 * 2500)
    c = 3 - math.log(4)
    ratio = 5 * (al10 - 2 * nu) / (al50 - 2 * nu) * (1 + c / (al50 - 2 * nu)) / (
        1 + c / (al10 - 2 * nu))
    assert c_50 / c_10 == pytest.approx(ratio, rel=1e-9)
    assert kalker_coefficients(0.02, nu)[0] == pytest.approx(kalker_coefficients(0.1, nu)[0])
