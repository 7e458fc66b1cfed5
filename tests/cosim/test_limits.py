"""Wheel lift (named, counted as exceeding every limit, no NaN or null) and the cant-deficiency
warning."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import SAMPLES

from solver import key_figures, load_scenario, simulate
from solver.limits import cant_deficiency_limit, cant_deficiency_warnings, lifted_yq
from solver.summary import summary_document

R160 = SAMPLES / "single_curve_r160.toml"


@pytest.fixture(scope="module")
def lifted():
    # 200 km/h on R160/105 mm: a_nc ~ 19 m/s^2 in the curve, far beyond roll-over
    return simulate(load_scenario(R160, **{"track.speed_kmh": 200.0}))


def test_wheel_lift_stops_the_run_and_is_named(lifted):
    st = lifted.meta["status"]
    assert not lifted.complete and st.startswith("stopped at s = ")
    assert "wheel lift at s = " in st and "(wheel1l, axle 1 left" in st
    # the inner leading wheel: in the entry transition, axle 1 sees the most curvature
    (lift,) = key_figures(lifted)["wheel_lift"]
    assert lift["wheel"] == "wheel1l" and 100.0 < lift["s_m"] < 110.0
    assert lift["load_fraction"] < 0.05
    assert lift["axle_s_m"] == pytest.approx(lift["s_m"] + 7.95)
    # results up to the stop are kept: the load fell smoothly from 1 to nearly 0
    u = key_figures(lifted)["max_unloading_ratio"]
    assert 0.95 < u <= 1.0


def test_step_counts_leave_out_the_halves_of_a_step_that_failed(lifted):
    # every recorded row after the first is one step, or two halves counted as two steps and
    # one halving; the halves of the failed step (and their halvings) are not counted
    whole = simulate(load_scenario(R160))
    for sol in (whole, lifted):
        assert sol.meta["steps"] == len(sol) - 1 + sol.meta["halvings"]
    assert lifted.meta["halvings"] < 5


def test_wheel_lift_exceeds_every_limit_with_no_nan_or_null(lifted):
    doc = summary_document(lifted, load_scenario(R160, **{"track.speed_kmh": 200.0}))
    lim = doc["limits"]
    assert lim["max_yq"]["exceeded"] and lim["max_unloading_ratio"]["exceeded"]
    assert "wheel lift at s = " in lim["max_yq"]["reason"]
    assert math.isfinite(doc["max_yq"]) and doc["max_yq"] < doc["nadal_limit"]  # in contact
    keys = ("max_yq", "max_yq_wheel", "max_unloading_ratio", "wheel_lift", "limits", "status")
    text = json.dumps({k: doc[k] for k in keys}, allow_nan=False)  # raises on NaN or inf
    assert "null" not in text
    for w in (f"wheel{i}{sd}" for i in range(1, 5) for sd in "lr"):
        assert not np.isnan(lifted[f"{w}.yq"]).any()


def test_a_lifted_row_has_infinite_yq_towards_the_flange():
    Y, Q = np.array([-5e3, 0.0, 3e3]), np.array([5e4, 0.0, 0.0])
    assert lifted_yq(Y, Q, left=True).tolist() == [-0.1, -np.inf, -np.inf]
    assert lifted_yq(Y, Q, left=False).tolist() == [-0.1, np.inf, np.inf]


def test_cant_deficiency_above_the_usual_limit_warns():
    # EN 13803: 150 mm on the 1.5 m standard-gauge contact distance; G_c = 1.1299 m -> 113 mm
    assert cant_deficiency_limit(1.1299) == pytest.approx(0.150 * 1.1299 / 1.5)
    sc = load_scenario(R160, **{"track.speed_kmh": 90.0})
    (w,) = cant_deficiency_warnings(sc.track)
    # D = G_c V^2 / (g R) - C = 1.1299 * 25^2 / (9.80665 * 160) - 0.105 = 0.345 m
    D = 1.1299 * 25.0**2 / (9.80665 * 160.0) - 0.105
    assert f"{1e3 * D:.0f}" == "345" and "cant deficiency of 345 mm" in w
    assert w.startswith("speed 90 km/h on curve 1 (R = 160 m, cant 105 mm, s = 150-250 m)")
    assert "usual limit of 113 mm (150 mm on standard gauge, EN 13803" in w
    assert cant_deficiency_warnings(load_scenario(R160).track) == []  # 10 km/h: cant excess
    # the long route runs within the limit at its line speeds
    assert cant_deficiency_warnings(load_scenario(SAMPLES / "long_route_20km.toml").track) == []


def test_cant_deficiency_warning_reaches_the_cli_and_the_summary(run_cli, tmp_path, monkeypatch):
    monkeypatch.setenv("RERUN", "off")
    out = tmp_path / "o"
    code, _, err = run_cli("run", "--quiet", "--no-figures", "--no-zero-offset", str(R160), "--set",
                "track.speed_kmh=90", "--set", "scenario.s_end=120", "--out", str(out))
    assert code == 0, err
    lines = [ln for ln in err.splitlines() if "warning" in ln]
    assert len(lines) == 1 and "cant deficiency of 345 mm" in lines[0]
    doc = json.loads((out / "summary.json").read_text())
    assert len(doc["warnings"]) == 1 and "345 mm" in doc["warnings"][0]
