"""Profiles: S1002 analytic definition against the Manchester benchmark file, readers, CSV."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from solver.contact import read_profile, s1002_height, shipped_profile, write_csv_profile
from solver.contact.profiles import Profile, SampledProfile
from solver.errors import DataFileError

REF = Path("/work/shared/reference/profiles")
PKG = Path(__file__).resolve().parents[2] / "solver" / "contact" / "profiles"


def _wheel_reference() -> Profile:
    # the converted copy shipped as package data (conversion checked below when REF exists)
    return shipped_profile("s1002_mbench.csv", "wheel")


def test_s1002_analytic_matches_benchmark_file_within_1e_4_mm():
    # reference: MBench_S1002_v3.prw (Manchester benchmark, CONTACT examples), points in mm
    w = _wheel_reference()
    dev = np.abs(s1002_height(w.s) - w.h)
    assert w.s.size > 300
    assert dev.max() < 1e-7  # 1e-4 mm


def test_s1002_flange_height_28_mm_and_max_flank_angle_70_deg():
    # EN 13715: flange tip 28 mm above the tape circle; flank (section E) slope 2.747 = tan 70 deg
    s = np.linspace(-0.0700, 0.060, 130001)
    F = s1002_height(s)
    assert F.max() == pytest.approx(0.028, abs=1e-9)
    assert s[np.argmax(F)] == pytest.approx(-0.055, abs=1e-5)
    flank = (s > s[np.argmax(F)]) & (s < 0.0)  # from the tip to the tape circle
    angle = np.degrees(np.arctan(-np.gradient(F, s)[flank]))
    assert angle.max() == pytest.approx(70.0, abs=0.05)


@pytest.mark.skipif(not REF.exists(), reason="shared reference folder not mounted")
def test_simpack_reader_and_shipped_csv_agree_with_original_files():
    w = read_profile(REF / "MBench_S1002_v3.prw", "wheel")
    r = read_profile(REF / "MBench_UIC60_v3.prr", "rail")
    ws = shipped_profile("s1002_mbench.csv", "wheel")
    rs = shipped_profile("uic60_mbench_canted_1in40.csv", "rail")
    np.testing.assert_allclose(ws.s, w.s, atol=1e-12)
    np.testing.assert_allclose(rs.h, r.h, atol=1e-12)
    # rail: origin at the highest point, head 72 mm wide at 14 mm below the top (UIC60 head)
    assert r.h.max() == pytest.approx(0.0, abs=1e-7)
    above = r.s[r.h >= -0.014]
    assert above.max() - above.min() == pytest.approx(0.0719, abs=0.0005)
    # gauge side (s < 0) is the wider one: canting 1:40 moves the top point to the field side
    assert -above.min() > above.max()


def test_shipped_profiles_keep_attribution():
    for name in ("s1002_mbench.csv", "uic60_mbench_canted_1in40.csv"):
        text = (PKG / name).read_text(encoding="utf-8")
        assert "CONTACT" in text and "Apache" in text and "Manchester" in text


def test_csv_round_trip(tmp_path):
    p = Profile("rail", np.linspace(-0.03, 0.03, 61), -np.linspace(-0.03, 0.03, 61) ** 2,
                name="parabola", source="made up for the test")
    f = tmp_path / "rail.csv"
    write_csv_profile(p, f)
    q = read_profile(f, "rail")
    np.testing.assert_allclose(q.s, p.s, rtol=1e-9)
    np.testing.assert_allclose(q.h, p.h, rtol=1e-9, atol=1e-15)
    assert "made up" in q.source


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("x,y\n0,0\n", "header"),
        ("s [m],h [m]\n0,0\n0.001,0\n0.002,0\n0.001,0\n", "monotone"),
        ("s [m],h [m]\n0,0\nabc,1\n", "two numbers"),
        ("s [m],h [m]\n0,0\n1,0\n2,0\n30,0\n", "units"),
    ],
)
def test_csv_reader_rejects_bad_files(tmp_path, text, problem):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(DataFileError, match=problem):
        read_profile(f, "wheel")


def test_reader_rejects_missing_file_and_wrong_kind(tmp_path):
    with pytest.raises(DataFileError, match="not found"):
        read_profile(tmp_path / "nope.prw", "wheel")
    with pytest.raises(DataFileError, match="unknown profile format"):
        read_profile(tmp_path / "x.txt", "wheel")


def test_sampled_curvature_of_a_circle():
    # circle of radius 0.3 m (rail crown): curvature 1/0.3 convex; closed form
    s = np.linspace(-0.03, 0.03, 301)
    p = Profile("rail", s, np.sqrt(0.3**2 - s**2) - 0.3)
    sp = SampledProfile(p)
    inner = np.abs(sp.s) < 0.025
    np.testing.assert_allclose(sp.kappa[inner], 1 / 0.3, rtol=1e-4)
    np.testing.assert_allclose(sp.slope[inner], -sp.s[inner] / np.sqrt(0.09 - sp.s[inner] ** 2),
                               atol=1e-6)


def test_canting_moves_the_rail_top_to_the_field_side():
    # a crown of radius R inclined by 1:40 towards the track centre: the new top is the point
    # whose normal was tilted by atan(1/40) to the field side, R sin(a) from the old top
    R, a = 0.3, np.arctan(1 / 40)
    s = np.linspace(-0.036, 0.036, 721)
    c = Profile("rail", s, np.sqrt(R**2 - s**2) - R).canted(1 / 40)
    assert c.h.max() == pytest.approx(0.0, abs=1e-15)
    assert c.s[np.argmax(c.h)] == pytest.approx(0.0, abs=1e-12)
    assert -c.s[0] - 0.036 == pytest.approx(R * np.sin(a), abs=2e-4)
    assert 0.036 - c.s[-1] == pytest.approx(R * np.sin(a), abs=2e-4)
