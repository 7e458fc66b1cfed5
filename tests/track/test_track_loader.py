"""Strict track loading: every malformed file is rejected with a message naming the key."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from solver import TrackError, load_track
from solver.track import cant_limit

GOOD = """\
[track]
name = "test"
gauge = 1.067
speed_kmh = 40.0

[[track.elements]]
type = "tangent"
length = 100.0

[[track.elements]]
type = "transition"
length = 50.0

[[track.elements]]
type = "curve"
length = 100.0
radius = 300.0
cant = 0.08

[[track.elements]]
type = "transition"
length = 50.0

[[track.elements]]
type = "tangent"
length = 100.0
"""

# (case id, edit to apply to GOOD, text that must appear in the message: key and/or range)
BAD = [
    ("unknown_top_key", lambda t: t + "\n[foo]\nx = 1\n", "foo"),
    ("unknown_track_key", lambda t: t.replace("gauge = 1.067", "gauge = 1.067\ngage = 1"), "track.gage"),
    ("unknown_element_key", lambda t: t.replace("cant = 0.08", "cant = 0.08\nsuper = 1"),
     "track.elements[2].super"),
    ("missing_gauge", lambda t: t.replace("gauge = 1.067\n", ""), "track.gauge: missing"),
    ("missing_length", lambda t: t.replace("length = 100.0\nradius", "radius"),
     "track.elements[2].length: missing"),
    ("missing_track", lambda t: "[meta]\nx = 1\n", "track: missing"),
    ("radius_too_small", lambda t: t.replace("radius = 300.0", "radius = 40.0"),
     "track.elements[2].radius: value 40 out of range (allowed: |x| >= 50"),
    ("cant_above_0p2", lambda t: t.replace("cant = 0.08", "cant = 0.25"),
     "track.elements[2].cant: value 0.25 out of range (allowed: 0 <= x <= 0.2"),
    ("cant_above_gauge_limit", lambda t: t.replace("cant = 0.08", "cant = 0.16"),
     f"allowed: 0 <= x <= {cant_limit(1.12):g}"),
    ("negative_cant", lambda t: t.replace("cant = 0.08", "cant = -0.01"), "elements[2].cant"),
    ("zero_length", lambda t: t.replace("length = 50.0", "length = 0.0", 1),
     "track.elements[1].length: value 0 out of range (allowed: 0 < x"),
    ("negative_length", lambda t: t.replace("length = 100.0", "length = -5.0", 1),
     "track.elements[0].length"),
    ("string_for_number", lambda t: t.replace("radius = 300.0", 'radius = "300"'),
     "track.elements[2].radius: expected a number, got str"),
    ("bool_for_number", lambda t: t.replace("speed_kmh = 40.0", "speed_kmh = true"),
     "track.speed_kmh: expected a number"),
    ("nan", lambda t: t.replace("radius = 300.0", "radius = nan"), "elements[2].radius: must be finite"),
    ("inf", lambda t: t.replace("speed_kmh = 40.0", "speed_kmh = inf"), "speed_kmh: must be finite"),
    ("unknown_type", lambda t: t.replace('type = "curve"', 'type = "spiral"'),
     "track.elements[2].type: got 'spiral' (allowed: 'tangent', 'transition', 'curve')"),
    ("transition_end_radius_mismatch",
     lambda t: t.replace('length = 50.0\n', 'length = 50.0\nradius_end = 200.0\n', 1),
     "track.elements[1].radius_end: curvature does not meet"),
    ("transition_end_cant_mismatch",
     lambda t: t.replace('length = 50.0\n', 'length = 50.0\ncant_end = 0.05\n', 1),
     "track.elements[1].cant_end: cant does not meet"),
    ("curve_without_transition",
     lambda t: t.replace('type = "transition"\nlength = 50.0\n', 'type = "tangent"\nlength = 50.0\n', 1),
     "track.elements[2].radius: curvature does not meet"),
    ("two_transitions_without_values",
     lambda t: t.replace('[[track.elements]]\ntype = "curve"\nlength = 100.0\nradius = 300.0\n'
                         'cant = 0.08\n', ""),
     "radius_end: needed"),
    ("gauge_out_of_range", lambda t: t.replace("gauge = 1.067", "gauge = 3.0"),
     "track.gauge: value 3 out of range (allowed: 0.6 <= x <= 1.7"),
    ("speed_too_high", lambda t: t.replace("speed_kmh = 40.0", "speed_kmh = 900.0"),
     "track.speed_kmh: value 900 out of range"),
    ("elements_not_tables", lambda t: t.split("[[track.elements]]")[0] + "elements = [1, 2]\n",
     "track.elements: expected an array of tables"),
    ("no_elements", lambda t: t.split("[[track.elements]]")[0] + "elements = []\n",
     "track.elements: expected at least 1"),
    ("truncated_file", lambda t: t[: t.index("radius = 300.0") + 8], "not valid TOML"),
    ("not_toml", lambda t: "x,y\n0.0,1.0\n", "not valid TOML"),
    ("binary_file", lambda t: "", "not a UTF-8 text file (expected TOML)"),
    ("track_names_missing_file", lambda t: 'track = "nowhere.toml"\n',
     "track: names 'nowhere.toml', which is not a file"),
]


@pytest.mark.parametrize("case,edit,expected", BAD, ids=[b[0] for b in BAD])
def test_loader_rejects_malformed_file_naming_the_key(tmp_path, case, edit, expected):
    p = tmp_path / f"{case}.toml"
    if case == "binary_file":
        p.write_bytes(b"\x00\x01\xff\xfe")
    else:
        p.write_text(edit(GOOD), encoding="utf-8")
    with pytest.raises(TrackError) as exc:
        load_track(p)
    msg = str(exc.value)
    assert msg.startswith(str(p)), msg
    assert expected in msg, msg


def test_good_base_file_loads(tmp_path):
    p = tmp_path / "good.toml"
    p.write_text(GOOD)
    t = load_track(p)
    assert t.length == 400.0 and len(t.curves()) == 1
    assert t.contact_distance == pytest.approx(1.12)


def test_missing_file_and_directory_are_named(tmp_path):
    for p, text in ((tmp_path / "nope.toml", "file not found"), (tmp_path, "is a directory")):
        with pytest.raises(TrackError, match=text):
            load_track(p)


def test_scenario_file_naming_a_track_file_loads_that_track(tmp_path, samples):
    sc = tmp_path / "sc.toml"
    (tmp_path / "t.toml").write_text(GOOD)
    sc.write_text('track = "t.toml"\n[solver]\nh_a = 1e-3\n')
    assert load_track(sc).length == 400.0
    inline = tmp_path / "inline.toml"
    inline.write_text(GOOD + '\n[vehicle]\nname = "x"\n')
    assert load_track(inline).length == 400.0


def test_cli_prints_message_without_traceback_and_exits_2(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(GOOD.replace("radius = 300.0", "radius = 20.0"))
    res = subprocess.run([sys.executable, "-m", "railviz", "track", str(p)],
                         capture_output=True, text=True)
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert "track.elements[2].radius" in res.stderr and ">= 50" in res.stderr


# -- round trip of random valid routes ---------------------------------------------------------
radius = st.one_of(st.floats(50.0, 5000.0), st.floats(-5000.0, -50.0))


@st.composite
def routes(draw):
    n = draw(st.integers(1, 5))
    gauge = draw(st.sampled_from([1.067, 1.435, 1.0]))
    els = [{"type": "tangent", "length": draw(st.floats(1.0, 500.0))}]
    for _ in range(n):
        R = draw(radius)
        C = draw(st.floats(0.0, cant_limit(gauge + 0.053 if gauge != 1.435 else 1.5)))
        V = draw(st.floats(5.0, 200.0))
        els += [{"type": "transition", "length": draw(st.floats(1.0, 200.0)), "speed_kmh": V},
                {"type": "curve", "length": draw(st.floats(1.0, 800.0)), "radius": R, "cant": C,
                 "speed_kmh": V},
                {"type": "transition", "length": draw(st.floats(1.0, 200.0)), "speed_kmh": V},
                {"type": "tangent", "length": draw(st.floats(1.0, 500.0))}]
    return {"track": {"name": "random", "gauge": gauge, "speed_kmh": draw(st.floats(1.0, 300.0)),
                      "elements": els}}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(routes())
def test_random_valid_routes_survive_write_read_round_trip(tmp_path, data):
    p1, p2 = tmp_path / "a.toml", tmp_path / "b.toml"
    p1.write_text(tomli_w.dumps(data))
    t1 = load_track(p1)
    p2.write_text(tomli_w.dumps(t1.to_dict()))
    t2 = load_track(p2)
    # radius <-> curvature and km/h <-> m/s conversions may move the last bit, nothing more
    assert [e.kind for e in t1.elements] == [e.kind for e in t2.elements]
    a = np.array([[e.length, e.kappa0, e.kappa1, e.C0, e.C1, e.V] for e in t1.elements])
    b = np.array([[e.length, e.kappa0, e.kappa1, e.C0, e.C1, e.V] for e in t2.elements])
    assert np.allclose(a, b, rtol=1e-14, atol=0)
    s = np.linspace(0, t1.length, 200)
    for f in ("curvature", "cant", "heading", "speed"):
        assert np.allclose(getattr(t1, f)(s), getattr(t2, f)(s), rtol=1e-12, atol=1e-15)
    assert math.isclose(t1.length, sum(e["length"] for e in data["track"]["elements"]), rel_tol=1e-12)
