"""Contact table: conical wheels (closed form), mirror symmetry, S1002/UIC60 flange contact,
rigid-contact kinematics, elastic penetration, compiled kernel and disk cache."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.contact import (
    OUT_FIELDS,
    Profile,
    build_contact_table,
    contact_core,
    contact_kernel,
    hertz_constants,
    load_contact_table,
    s1002_wheel,
    standard_pair,
    uic60_rail,
    wheelset_contact,
)

LAMBDA, RHO, R0, GAUGE, FB = 0.05, 0.005, 0.45, 1.435, 1.36
HALF = 0.0045  # rail head half width: the gauge point is its innermost point


@pytest.fixture(scope="module")
def s1002():
    return build_contact_table(s1002_wheel(), uic60_rail(), 1.435, 1.360, 0.46)


@pytest.fixture(scope="module")
def cone():
    s = np.linspace(-0.05, 0.05, 201)
    wheel = Profile("wheel", s, -LAMBDA * s, name="cone 1:20")
    sr = np.linspace(-HALF, HALF, 181)
    rail = Profile("rail", sr, np.sqrt(RHO**2 - sr**2) - RHO, name="round-topped R5")
    return build_contact_table(wheel, rail, GAUGE, FB, R0, y_max=0.006)


def _cone_exact(y):
    """Independent rigid solution: cone lines tangent to the two rail circles (centres at
    (+-e_r, -RHO)); unknowns z, roll (Newton). The rail is placed with its gauge point (innermost
    point within 14 mm of the top: here its first point s = -HALF) at gauge/2."""
    e_r, y_tc, k = GAUGE / 2 + HALF, FB / 2 + 0.070, math.sqrt(1 + LAMBDA**2)

    def centre_in_ws(side, z, phi):
        cy, cz = (e_r if side == 0 else -e_r) - y, -RHO - (R0 + z)
        c, s = math.cos(phi), math.sin(phi)
        return c * cy + s * cz, -s * cy + c * cz

    def eqs(v):
        z, phi = v
        (ly, lz), (ry, rz) = centre_in_ws(0, z, phi), centre_in_ws(1, z, phi)
        return [(LAMBDA * ly - lz - LAMBDA * y_tc - R0) / k - RHO,
                (-LAMBDA * ry - rz - LAMBDA * y_tc - R0) / k - RHO]

    v = np.zeros(2)
    for _ in range(20):
        f = np.array(eqs(v))
        J = np.column_stack([(np.array(eqs(v + h)) - f) / 1e-7 for h in np.eye(2) * 1e-7])
        v = v - np.linalg.solve(J, f)
    z, phi = v
    assert np.abs(eqs(v)).max() < 1e-14
    ly, ry = centre_in_ws(0, z, phi)[0], centre_in_ws(1, z, phi)[0]
    fl = ly - RHO * LAMBDA / k  # foot of the perpendicular on the wheel line (y component)
    fr = ry + RHO * LAMBDA / k
    r_l = R0 - LAMBDA * (fl - y_tc)
    r_r = R0 - LAMBDA * (-fr - y_tc)
    return z, phi, r_l, r_r


def test_conical_wheels_match_the_exact_rigid_solution(cone):
    idx = np.arange(0, cone.y.size, 20)
    for j in idx:
        z, phi, r_l, r_r = _cone_exact(cone.y[j])
        assert cone.z_rigid[j] == pytest.approx(z, abs=3e-8)  # rail polyline: ds^2/(8 RHO)
        assert cone.phi_rigid[j] == pytest.approx(phi, abs=1e-8)
        assert cone.rolling_radius(0)[j] == pytest.approx(r_l, abs=2e-8)
        assert cone.rolling_radius(1)[j] == pytest.approx(r_r, abs=2e-8)
    # contact angle of a cone = its slope, on both wheels; one patch only (no flange)
    np.testing.assert_allclose(cone.patch["gamma"][:, :, 0], math.atan(LAMBDA), atol=1e-9)
    assert not cone.patch["exists"][:, :, 1].any()


def test_conical_wheels_delta_r_is_2_lambda_y(cone):
    # first-order theory: delta r = 2 lambda y_rail, y_rail the lateral shift of the wheels at
    # rail level. Rolling about the axle moves the contact points (a depth r0 below it) by
    # r0 phi, and phi = lambda y_rail / e (e the contact half distance), so
    # y_rail = y + r0 phi  ->  phi = lambda y/(e - r0 lambda),  delta r = 2 lambda y e/(e - r0 lambda)
    # (3.2 % more than 2 lambda y for this wheelset).
    e = GAUGE / 2 + HALF
    np.testing.assert_allclose(cone.delta_r(), 2 * LAMBDA * cone.y * e / (e - R0 * LAMBDA),
                               rtol=2e-3, atol=1e-9)
    np.testing.assert_allclose(cone.phi_rigid, LAMBDA * cone.y / (e - R0 * LAMBDA), rtol=2e-3,
                               atol=1e-12)


def test_symmetric_pair_gives_a_mirrored_table(s1002):
    P = s1002.patch
    assert s1002.delta_r()[s1002.y.size // 2] == 0.0
    np.testing.assert_array_equal(s1002.delta_r(), -s1002.delta_r()[::-1])
    np.testing.assert_array_equal(s1002.z_rigid, s1002.z_rigid[::-1])
    np.testing.assert_array_equal(s1002.phi_rigid, -s1002.phi_rigid[::-1])
    for k in ("g", "gamma", "r", "K_H", "c11", "c33"):
        np.testing.assert_array_equal(P[k][:, 0, :], P[k][::-1, 1, :])
    np.testing.assert_array_equal(P["y_c"][:, 0, :], -P["y_c"][::-1, 1, :])


def test_s1002_uic60_flange_contact_band(s1002):
    """Where flange contact begins on S1002 / UIC60 1:40, gauge 1435, flange-back 1360.

    Nominal flangeway clearance: 1435/2 - 1360/2 - 32.5 mm (S1002 flange thickness) = 5 mm, so
    the flange must reach the gauge corner at y of about 5 mm. The table shows a second
    (flange-root) patch that touches from y = 4.85 mm (contact jump from the tread at -17.7 mm to
    the flange root at -28.4 mm from the tape circle, contact angle about 0.29 rad), after which
    the contact runs up the flange root and reaches the 70 deg flank (section E) at y = 6.26 mm.
    Before the jump the wheelset roll is small (0.33 mrad, rolling-radius difference on crowned
    rails); on the flank it rises steeply because rolling about the axle moves the flange contact
    back towards the rail (see test_rigid_contact_kinematics)."""
    y, P = s1002.y, s1002.patch
    pos = y >= 0
    flange_touch = pos & P["exists"][:, 0, 1] & (P["g"][:, 0, 1] == 0.0)
    y_f = y[flange_touch].min()
    assert 4.80e-3 < y_f < 4.95e-3
    j = np.flatnonzero(y == y_f)[0]
    # two-point contact at the jump: the tread patch is still there with a tiny gap
    assert P["exists"][j, 0, 0] and P["g"][j, 0, 0] < 2e-5
    assert P["exists"][j - 2, 0, 1] and 0 < P["g"][j - 2, 0, 1] < 3e-5  # narrow band
    assert 0.25 < P["gamma"][j, 0, 1] < 0.35
    assert s1002.phi_rigid[j] == pytest.approx(3.4e-4, abs=0.3e-4)
    flank = pos & (s1002.contact_angle(0) > math.radians(69.5))
    y_70 = y[flank].min()
    assert 6.2e-3 < y_70 < 6.35e-3
    assert np.degrees(s1002.contact_angle(0)).max() == pytest.approx(70.0, abs=0.1)
    # right wheel stays on its tread meanwhile
    assert np.all(s1002.contact_angle(1)[pos] < 0.05)


def test_no_patch_slides_across_the_tread_flange_split(s1002):
    # a contact patch (gap 0) must never change slot between neighbouring grid points without
    # the other slot being in contact too (that would leave one grid step without force)
    # (a jump between two coexisting patches is fine: both exist at both grid points)
    for sd in (0, 1):
        g = s1002.patch["g"][:, sd, :]
        ex = s1002.patch["exists"][:, sd, :]
        touching = g == 0.0
        changes = 0
        for j in range(g.shape[0] - 1):
            if touching[j].tolist() != touching[j + 1].tolist():
                changes += 1
                assert (touching[j] & touching[j + 1]).any() or (ex[j].all() and ex[j + 1].all())
        assert changes == 1  # the tread -> flange-root jump at |y| = 4.85 mm


def test_rigid_contact_kinematics(s1002):
    # first-order rigid constraint at each contact: the normal approach is zero,
    # dZ - t dY = 0 at the wheel point, t the track-frame slope of the common tangent
    y, j_all = s1002.y, np.arange(5, s1002.y.size - 5, 37)
    dz, dphi = np.gradient(s1002.z_rigid, y), np.gradient(s1002.phi_rigid, y)
    checked = 0
    for j in j_all:
        k = [s1002.contact_patch_index(sd)[j] for sd in (0, 1)]
        if any(s1002.contact_patch_index(sd)[j - 2] != k[sd] or
               s1002.contact_patch_index(sd)[j + 2] != k[sd] for sd in (0, 1)):
            continue
        M, rhs = np.zeros((2, 2)), np.zeros(2)
        for sd in (0, 1):
            g, r, yc = (s1002.patch[q][j, sd, k[sd]] for q in ("gamma", "r", "y_c"))
            ph = s1002.phi_rigid[j]
            t = math.tan(g + ph) if sd == 0 else math.tan(ph - g)
            # wheel point (y_c, -r) of the wheelset: dY = dy + (r cos ph - y_c sin ph) droll,
            # dZ = dz + (y_c cos ph + r sin ph) droll
            M[sd] = [1.0, yc * math.cos(ph) + r * math.sin(ph)
                     - t * (r * math.cos(ph) - yc * math.sin(ph))]
            rhs[sd] = t
        dz_e, dphi_e = np.linalg.solve(M, rhs)
        if abs(dz[j]) < 5 and abs(np.gradient(dz, y)[j]) < 2e4:  # smooth part of the curve
            assert dz[j] == pytest.approx(dz_e, abs=2e-3 + 0.01 * abs(dz_e))
            assert dphi[j] == pytest.approx(dphi_e, abs=2e-3 + 0.01 * abs(dphi_e))
            checked += 1
    assert checked > 8


def test_elastic_penetration_from_a_vertical_drop(s1002):
    j = s1002.y.size // 2 + 40  # y = 2 mm
    y, dz = s1002.y[j], 80e-6
    cp = wheelset_contact(s1002, y, s1002.z_rigid[j] - dz, s1002.phi_rigid[j])
    for sd in (0, 1):
        g = s1002.patch["gamma"][j, sd, 0]
        assert cp.active[sd, 0]
        assert cp.delta[sd, 0] == pytest.approx(dz * math.cos(g), rel=1e-9)
        # K_H from the curvature sums: A = cos(gamma)/(2 r) (wheel rolling direction)
        A = math.cos(g) / (2 * s1002.patch["r"][j, sd, 0])
        assert s1002.patch["A"][j, sd, 0] == pytest.approx(A, rel=1e-12)
        aa, ab, KH = hertz_constants(A, s1002.patch["B"][j, sd, 0], s1002.E_star)
        N = KH * cp.delta[sd, 0] ** 1.5
        assert cp.N[sd, 0] == pytest.approx(N, rel=1e-9)
        assert cp.a[sd, 0] == pytest.approx(aa * N ** (1 / 3), rel=1e-9)
    assert not cp.active[:, 1].any()
    # roll raises the left wheel: left load falls, right load rises
    cp2 = wheelset_contact(s1002, y, s1002.z_rigid[j] - dz, s1002.phi_rigid[j] + 2e-5)
    assert cp2.N[0, 0] < cp.N[0, 0] and cp2.N[1, 0] > cp.N[1, 0]
    # lifted wheelset: no contact
    cp3 = wheelset_contact(s1002, y, s1002.z_rigid[j] + 1e-5, s1002.phi_rigid[j])
    assert not cp3.active.any() and (cp3.N == 0).all()


def test_kernel_interpolates_linearly_between_grid_points(s1002):
    j = s1002.y.size // 2 + 13
    ym = 0.5 * (s1002.y[j] + s1002.y[j + 1])
    out = np.zeros((2, 2, len(OUT_FIELDS)))
    contact_kernel(s1002.arrays, ym, -1e-3, 0.0, out)
    for q in ("r", "y_c", "gamma"):
        i = OUT_FIELDS.index(q)
        np.testing.assert_allclose(out[:, :, i], 0.5 * (s1002.patch[q][j] + s1002.patch[q][j + 1]),
                                   rtol=1e-12)


def test_kernel_without_derivatives_gives_the_same_contact_and_leaves_them_unwritten(s1002):
    # the residual's call (derivs False) skips only dN/d(delta_v), dN/dy, dN/droll: every
    # other field is the full kernel's to the bit, in one- and two-point contact and lifted
    der = [OUT_FIELDS.index(k) for k in ("dN_ddelta_v", "dN_dy", "dN_droll")]
    rest = [i for i in range(len(OUT_FIELDS)) if i not in der]
    n_with = 0
    for y, dz in ((0.0, -1e-4), (6e-3, -1e-4), (-7.5e-3, -2e-4), (0.0, 1e-3)):
        j = int(np.argmin(np.abs(s1002.y - y)))
        z = s1002.z_rigid[j] + dz
        full = np.zeros((2, 2, len(OUT_FIELDS)))
        part = np.full((2, 2, len(OUT_FIELDS)), 7.0)
        contact_kernel(s1002.arrays, y, z, 0.0, full)
        contact_core(s1002.arrays, y, z, 0.0, part, False)
        assert np.array_equal(part[:, :, rest], full[:, :, rest])
        assert (part[:, :, der] == 7.0).all()
        n_with += int(np.count_nonzero(full[:, :, der]) > 0)
    assert n_with == 3  # the full kernel has derivatives to leave out, but for the lifted case


def test_disk_cache_round_trip_and_key(tmp_path, monkeypatch):
    monkeypatch.setenv("RAILVIZ_CACHE_DIR", str(tmp_path))
    s = np.linspace(-0.05, 0.05, 101)
    wheel = Profile("wheel", s, -LAMBDA * s)
    sr = np.linspace(-HALF, HALF, 91)
    rail = Profile("rail", sr, np.sqrt(RHO**2 - sr**2) - RHO)
    t1 = load_contact_table(wheel, rail, GAUGE, FB, R0, y_max=0.002)
    files = list(tmp_path.glob("contact-*.npz"))
    assert len(files) == 1
    t2 = load_contact_table(wheel, rail, GAUGE, FB, R0, y_max=0.002)
    assert t2.key == t1.key
    np.testing.assert_array_equal(t2.patch["K_H"], t1.patch["K_H"])
    np.testing.assert_array_equal(t2.z_rigid, t1.z_rigid)
    t3 = load_contact_table(wheel, rail, GAUGE + 0.001, FB, R0, y_max=0.002)
    assert t3.key != t1.key
    assert len(list(tmp_path.glob("contact-*.npz"))) == 2
    # a damaged cache file is recomputed and replaced, not an error
    files[0].write_bytes(b"not an npz file")
    t4 = load_contact_table(wheel, rail, GAUGE, FB, R0, y_max=0.002)
    np.testing.assert_array_equal(t4.z_rigid, t1.z_rigid)
    assert load_contact_table(wheel, rail, GAUGE, FB, R0, y_max=0.002).key == t1.key
    assert not list(tmp_path.glob("*.tmp*"))


def test_standard_pairs_and_materials(tmp_path, monkeypatch):
    monkeypatch.setenv("RAILVIZ_CACHE_DIR", str(tmp_path))
    t = standard_pair("narrow_1067", y_max=0.008)
    assert (t.gauge, t.flange_back, t.r0) == (1.067, 0.990, 0.43)
    assert t.G == pytest.approx(2.1e11 / 2.56)
    # rolling radius at the centre about r0 (contact near the tape circle)
    assert t.rolling_radius(0)[t.y.size // 2] == pytest.approx(0.43, abs=1e-3)
    assert t.delta_r()[t.y.size // 2] == 0.0
    assert (t.patch["exists"][:, 0, 1] & (t.y > 0)).any()  # flange reached within 8 mm


def test_patches_appear_and_vanish_only_with_a_large_gap(s1002):
    # a patch that appears or vanishes between grid points must not be loaded there: its gap is
    # >= 0.09 mm, i.e. it would carry >= ~100 kN (K_H g^1.5) before the discontinuity matters
    P = s1002.patch
    events = 0
    for sd in (0, 1):
        for p in (0, 1):
            ex = P["exists"][:, sd, p]
            for j in np.flatnonzero(np.diff(ex.astype(int))):
                jj = j if ex[j] else j + 1
                assert P["g"][jj, sd, p] > 0.09e-3
                assert P["K_H"][jj, sd, p] * P["g"][jj, sd, p] ** 1.5 > 9e4
                events += 1
    assert events == 4  # tread vanishes at |y| = 5.35 mm, flange root appears at |y| = 3.9 mm


def test_kernel_derivatives_match_finite_differences(s1002):
    # dN/dz = -dN/ddelta_v, dN/dy and dN/droll as returned (inside one cell); the roll term
    # of the wheel point (y_c, -r) of the wheelset: dZ = y_c droll, dY = r droll, normal
    # approach cos(g) dZ -/+ sin(g) dY (left/right normal (-/+ sin g, cos g))
    j = s1002.y.size // 2 + 57
    y0 = s1002.y[j] + 0.3 * (s1002.y[1] - s1002.y[0])
    z0, r0 = s1002.z_rigid[j] - 60e-6, s1002.phi_rigid[j]
    cp = wheelset_contact(s1002, y0, z0, r0)
    h = 1e-9
    for sd in (0, 1):
        k = cp.dN_ddelta_v[sd, 0]
        dz = (wheelset_contact(s1002, y0, z0 + h, r0).N - wheelset_contact(
            s1002, y0, z0 - h, r0).N)[sd, 0] / (2 * h)
        dr = (wheelset_contact(s1002, y0, z0, r0 + h).N - wheelset_contact(
            s1002, y0, z0, r0 - h).N)[sd, 0] / (2 * h)
        dy = (wheelset_contact(s1002, y0 + h, z0, r0).N - wheelset_contact(
            s1002, y0 - h, z0, r0).N)[sd, 0] / (2 * h)
        assert dz == pytest.approx(-k, rel=1e-5)
        assert dr == pytest.approx(cp.dN_droll[sd, 0], rel=1e-5)
        sgn, g = (1.0, -1.0)[sd], cp.gamma[sd, 0]
        assert cp.dN_droll[sd, 0] == pytest.approx(
            -k * cp.y_c[sd, 0] + sgn * k * math.tan(g) * cp.r[sd, 0], rel=1e-12)
        assert dy == pytest.approx(cp.dN_dy[sd, 0], rel=1e-5)


def test_rigid_position_touches_both_wheels_without_penetration(s1002):
    # rigid contact: at (z_rigid, phi_rigid) the smallest vertical gap over the whole wheel is 0
    # on both sides (touching, nowhere penetrating); lowering the wheelset by 1 um penetrates
    from solver.contact.profiles import SampledProfile
    from solver.contact.search import _placement

    side = _placement(SampledProfile(s1002_wheel()), SampledProfile(uic60_rail()), 1.435, 1.36,
                      0.070, 0.014, 0.46)
    for j in range(0, s1002.y.size, 53):
        y, z, ph = s1002.y[j], s1002.z_rigid[j], s1002.phi_rigid[j]
        for yy, pp in ((y, ph), (-y, -ph)):  # left wheel, right wheel (mirror)
            g, _ = side.gap(yy, z, pp)
            assert -2e-9 < g.min() < 2e-8
            assert side.gap(yy, z - 1e-6, pp)[0].min() < -0.9e-6
