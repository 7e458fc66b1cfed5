"""Malformed inputs: each ends in one line naming the file, key or flag, never a traceback.

Every case runs ``railviz ...`` in-process in an empty working folder (the output folder of runs
and sweeps) and checks: exit status 2 (bad input), one line on stderr holding the expected
fragment and the file, key or flag, no traceback, nothing new in the working folder, and under
30 s. A solver stop (exit status 1) ends with one such line, after any warnings about the
inputs, and keeps the results up to the stop in its ``--out`` folder and nothing else.
Special files (a named pipe, a sparse 17 MiB file, symbolic links, 200 000 nested arrays) are
made in the working folder before the snapshot. A few cases also run as a real subprocess,
the way a user sees them.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
IN = Path(__file__).resolve().parent / "inputs"
R160 = str(ROOT / "sample_tracks" / "single_curve_r160.toml")
RIG = str(ROOT / "sample_tracks" / "stationary_rig.toml")
WHEEL = str(ROOT / "solver" / "contact" / "profiles" / "s1002_mbench.csv")
RAIL = str(ROOT / "solver" / "contact" / "profiles" / "uic60_mbench_canted_1in40.csv")
RUN = ("run", "--quiet", "--no-figures")


def _in(name: str) -> str:
    return str(IN / name)


def _scenario(name: str, fragment: str) -> tuple:
    return (f"scenario-{name}", (*RUN, _in(name)), 2, [name, fragment])


def _set(scenario: str, override: str, fragment: str, ident: str) -> tuple:
    return (f"set-{ident}", (*RUN, scenario, "--set", override), 2, [fragment])


def _flag(flags: tuple[str, ...], fragment: str, ident: str, scenario: str = R160) -> tuple:
    return (f"flag-{ident}", (*RUN, scenario, *flags), 2, [flags[0], fragment])


def _contact(ident: str, extra: tuple[str, ...], fragments: list[str], wheel: str = WHEEL,
             rail: str = RAIL) -> tuple:
    return (f"contact-{ident}", ("contact-table", "--wheel", wheel, "--rail", rail,
                                 "--gauge", "1.435", *extra), 2, fragments)


# (id, argv, exit status, fragments that must all be in the one line on stderr)
CASES = [
    # scenario, track and rig files
    _scenario("bad_syntax.toml", "not valid TOML"),
    _scenario("unknown_section.toml", "weather: unknown key (allowed: track"),
    _scenario("track_and_rig.toml", "either a track or a rig programme"),
    _scenario("no_track.toml", "track: missing key"),
    _scenario("empty.toml", "track: missing key"),
    _scenario("not_utf8.toml", "not a UTF-8 text file"),
    _scenario("vehicle_unknown.toml", "scenario.vehicle: unknown vehicle 'nope' (allowed: "
              "narrow_gauge_emu"),
    _scenario("vehicle_no_air.toml", "has no air suspension, which a scenario run needs (allowed: "
              "narrow_gauge_emu"),
    _scenario("vehicle_path_missing.toml", "which is not a file"),
    _scenario("s_end_beyond.toml", "scenario.s_end: value 5000 out of range"),
    _scenario("s_start_after_end.toml", "scenario.s_start: must lie before s_end"),
    _scenario("lv_three_values.toml", "lv.offset_deg: expected 4 values, got 3"),
    _scenario("lv_out_of_range.toml", "lv.offset_deg[0]: value 20 out of range (allowed: -10 <= x"),
    _scenario("lv_string.toml", "lv.offset_deg[1]: expected a finite number"),
    _scenario("lv_dead_zone_negative.toml", "lv.dead_zone_deg: value -1 out of range (allowed: 0"),
    _scenario("air_kappa.toml", "air.kappa: value 2 out of range (allowed: 1 <= x <= 1.4)"),
    _scenario("h_a_large.toml", "solver.h_a: value 1 out of range (allowed: 1e-06 <= x <= 0.004"),
    _scenario("h_a_above_h_v_max.toml", "solver.h_a: value 0.002 out of range (allowed: x <= h_v_max"),
    _scenario("h_v_min_above_max.toml", "solver.h_v_min: must not exceed h_v_max"),
    _scenario("max_iter_zero.toml", "solver.max_iter: value 0 out of range (allowed: 1 <= x <= 1000)"),
    _scenario("max_iter_float.toml", "solver.max_iter: expected an integer"),
    _scenario("creep_law_unknown.toml", "solver.creep_law: got 'magic' (allowed: 'levi_chartet'"),
    _scenario("mu_nan.toml", "solver.mu: must be finite"),
    _scenario("mu_inf.toml", "solver.mu: must be finite"),
    _scenario("mu_huge.toml", "solver.mu: value 1e+300 out of range (allowed: 0.01 <= x <= 1)"),
    _scenario("decimate_zero.toml", "output.decimate_rrd: value 0 out of range (allowed: 1 <= x"),
    _scenario("solver_unknown_key.toml", "solver.h_vmax: unknown key (known keys here:"),
    _scenario("name_not_string.toml", "scenario.name: expected a string"),
    _scenario("radius_small.toml", "track.elements[2].radius: value 10 out of range"),
    _scenario("radius_string.toml", "track.elements[2].radius: expected a number"),
    _scenario("gauge_large.toml", "track.gauge: value 5 out of range"),
    _scenario("element_type_unknown.toml", "track.elements[2].type: got 'spiral' (allowed:"),
    _scenario("element_length_negative.toml", "track.elements[2].length: value -100 out of range"),
    _scenario("speed_zero.toml", "track.speed_kmh: value 0 out of range"),
    _scenario("speed_huge.toml", "track.speed_kmh: value 1e+300 out of range"),
    _scenario("cant_large.toml", "track.elements[2].cant: value 1.5 out of range"),
    _scenario("track_ref_missing.toml", "track: names 'no_such_track.toml', which is not a file"),
    ("scenario-track_ref_loop", (*RUN, _in("track_ref_loop_a.toml")), 2,
     ["track_ref_loop_", "track: track files name each other in a loop"]),
    _scenario("track_not_table.toml", "track: expected a table, got int"),
    _scenario("rig_duration_negative.toml", "rig.duration: value -1 out of range (allowed: 0 < x"),
    _scenario("rig_times_not_increasing.toml", "rig.bogie_yaw.t: times must increase strictly"),
    _scenario("rig_yaw_large.toml", "rig.bogie_yaw.value_deg[2]: value 40 out of range (allowed: "
              "-10 <= x <= 10)"),
    _scenario("rig_missing_history.toml", "rig.carbody_lateral_force: missing key"),
    _scenario("rig_values_length.toml", "rig.carbody_lateral_force.value: expected 6 values, got 2"),
    _scenario("rig_force_nan.toml", "rig.carbody_lateral_force.value[2]: expected a finite number"),
    # special files (made in the working folder)
    ("file-missing", (*RUN, "missing.toml"), 2, ["missing.toml: file not found"]),
    ("file-folder", (*RUN, "afolder"), 2, ["afolder: is a directory, expected a TOML file"]),
    ("file-under-a-file", (*RUN, "afile/x.toml"), 2, ["afile/x.toml: file not found"]),
    ("file-named-pipe", (*RUN, "fifo.toml"), 2, ["fifo.toml: is not a regular file"]),
    ("file-dev-zero", (*RUN, "/dev/zero"), 2, ["/dev/zero: is not a regular file"]),
    ("file-too-large", (*RUN, "huge.toml"), 2, ["huge.toml: file too large", "at most 16 MiB"]),
    ("file-nested", (*RUN, "nested.toml"), 2, ["nested.toml: arrays or tables nested too deeply"]),
    ("file-profile-pipe", ("contact-table", "--wheel", "fifo.csv", "--rail", RAIL, "--gauge",
                           "1.435"), 2, ["fifo.csv: is not a regular file"]),
    # overrides
    _set(RIG, "rig.duration=50", "rig.bogie_yaw.t[3]: value 160 out of range (allowed: 0 <= x "
         "<= 50 [s]) (after --set overrides)", "rig-duration-short"),
    _set(RIG, "rig.duration=-1", "rig.duration: value -1 out of range (allowed: 0 < x <= 100000 "
         "[s]) (value from --set)", "rig-duration-negative"),
    _set(RIG, "track.speed_kmh=20", "--set: track.speed_kmh: this scenario is a rig programme and "
         "has no track (allowed here: rig.*", "rig-track-speed"),
    _set(RIG, "rig.nope=1", "rig.nope: unknown key (known keys here:", "rig-unknown"),
    _set(R160, "track=1", "--set: track: cannot replace a whole table", "track-int"),
    _set(R160, 'track="/etc/hostname"', "--set: track: cannot replace a whole table",
         "track-path"),
    _set(R160, "track.elements[9].radius=100", "--set: track.elements[9].radius: track.elements "
         "has 5 entries (allowed index: 0..4)", "element-index"),
    _set(R160, "track.elements.2.radius=10", "track.elements[2].radius: value 10 out of range "
         "(allowed: |x| >= 50 [m], signed) (after --set overrides)", "element-radius"),
    _set(R160, "track.elements[2].radius=10", "track.elements[2].radius: value 10 out of range",
         "element-radius-brackets"),
    _set(R160, "track.elements.x.radius=100", "--set: track.elements.x.radius: track.elements is "
         "an array: give an element index", "element-name"),
    _set(R160, "track.elements.2.foo=1", "track.elements[2].foo: unknown key (known keys here: "
         "cant, length, radius", "element-unknown"),
    _set(R160, "track.gauge.x=1", "--set: track.gauge.x: cannot set: track.gauge is a value",
         "into-a-value"),
    _set(R160, "rig.duration=5", "--set: rig.duration: this scenario runs on a track and has no "
         "rig programme", "track-rig"),
    _set(R160, "solver.mu=7", "solver.mu: value 7 out of range (allowed: 0.01 <= x <= 1) (value "
         "from --set)", "mu"),
    _set(R160, "solver.nope=1", "solver.nope: unknown key (known keys here:", "unknown-key"),
    _set(R160, "solver.step_tol=-1e-5", "solver.step_tol: value -1e-05 out of range (allowed: "
         "0 <= x <= 0.01 [m]) (value from --set)", "step-tol"),
    _set(R160, "solver.rates=bdf3", "solver.rates: got 'bdf3' (allowed: 'backward', 'paper', "
         "'bdf2')", "rates"),
    _set(R160, "solver.h_a", "--set: solver.h_a: expected KEY=VALUE", "no-equals"),
    _set(R160, "a..b=1", "--set: a..b: malformed key (allowed: dotted keys", "malformed"),
    _set(R160, "lv.offset_deg=5", "lv.offset_deg: expected an array of numbers", "lv-scalar"),
    _set(R160, "scenario.vehicle=/etc/passwd", "scenario.vehicle: unknown vehicle '/etc/passwd' "
         "(allowed: narrow_gauge_emu", "vehicle-path"),
    _set(R160, "weather.wind=3", "weather: unknown key (allowed: track", "unknown-section"),
    # run flags
    _flag(("--rerun-serve", "-5"), "port -5 out of range (allowed: 0 <= port <= 65535",
          "rerun-serve-negative"),
    _flag(("--rerun-serve", "70000"), "port 70000 out of range (allowed: 0 <= port <= 65535",
          "rerun-serve-large"),
    _flag(("--rerun-web-port", "-1"), "port -1 out of range (allowed: 0 <= port <= 65535",
          "rerun-web-port"),
    _flag(("--rerun-linger", "nan"), "expected seconds, got 'nan' (allowed: 0 <= x <= 86400)",
          "linger-nan"),
    _flag(("--rerun-linger", "-5"), "expected seconds, got '-5' (allowed: 0 <= x <= 86400)",
          "linger-negative"),
    _flag(("--rerun-connect", "garbage://x"), "'garbage://x' is not a Rerun address (allowed: "
          "rerun+http://HOST:PORT/proxy", "rerun-connect"),
    _flag(("--out", "/proc/x"), "cannot create the output folder", "out-proc"),
    _flag(("--out", "afile/x"), "cannot create it (afile is not a folder)", "out-under-file"),
    _flag(("--out", "dangling"), "is a dangling symbolic link", "out-dangling"),
    _flag(("--out", "afile"), "exists and is not a folder", "out-file"),
    _flag(("--out", "full"), "folder exists and is not empty", "out-not-empty"),
    _flag(("--method", "fast"), "invalid choice: 'fast'", "method"),
    # serve
    ("serve-port", ("serve", "--port", "99999"), 2, ["--port", "port 99999 out of range"]),
    ("serve-port-negative", ("serve", "--port", "-1"), 2, ["--port", "port -1 out of range"]),
    ("serve-host-invalid", ("serve", "--host", "999.1.1.1"), 2,
     ["--host '999.1.1.1': not a valid IP address"]),
    ("serve-host-foreign", ("serve", "--host", "10.255.255.1"), 2,
     ["--host 10.255.255.1: cannot listen there (not an address of this machine"]),
    ("serve-host-garbage", ("serve", "--host", "a..b"), 2, ["--host 'a..b': not an IP address"]),
    ("serve-scenario", ("serve", "--scenario", _in("mu_nan.toml")), 2,
     ["mu_nan.toml: solver.mu: must be finite"]),
    # contact-table and profiles
    _contact("heights-1e6", (), ["wheel_heights_1e6.csv: points: heights span", "(allowed: at most "
             "0.2 m"], wheel=_in("wheel_heights_1e6.csv")),
    _contact("value-1e300", (), ["wheel_1e300.csv: points: heights span"],
             wheel=_in("wheel_1e300.csv")),
    _contact("spike-5m", (), ["wheel_spike_5m.csv: points: heights span"],
             wheel=_in("wheel_spike_5m.csv")),
    _contact("spike-4mm", (), ["wheel_spike_4mm.csv: points[200]: spike: 3.96 mm off both neighbours "
             "(allowed: at most 3 mm)"], wheel=_in("wheel_spike_4mm.csv")),
    _contact("not-monotone", (), ["wheel_not_monotone.csv: points[101]: lateral coordinate must be "
             "strictly monotone"], wheel=_in("wheel_not_monotone.csv")),
    _contact("three-points", (), ["wheel_three_points.csv: points: needs at least 4 points"],
             wheel=_in("wheel_three_points.csv")),
    _contact("bad-header", (), ["wheel_bad_header.csv: header: expected 's [m],h [m]'"],
             wheel=_in("wheel_bad_header.csv")),
    _contact("millimetres", (), ["wheel_millimetres.csv: points: lateral span", "wrong units?"],
             wheel=_in("wheel_millimetres.csv")),
    _contact("text-value", (), ["wheel_text.csv: line 2: expected two numbers"],
             wheel=_in("wheel_text.csv")),
    _contact("extension", (), ["wheel.txt: unknown profile format '.txt' (allowed: .prw, .prr, "
             ".csv)"], wheel=_in("wheel.txt")),
    _contact("swapped", (), ["are the wheel and rail files swapped? (allowed: a wheel profile for "
             "--wheel"], wheel=_in("rail_as_wheel.csv"), rail=_in("wheel_as_rail.csv")),
    _contact("csv-folder", ("--csv", "afolder"), ["--csv afolder: is a folder (give a file name)"]),
    _contact("png-folder", ("--png", "afolder"), ["--png afolder: is a folder (give a file name)"]),
    _contact("csv-under-file", ("--csv", "afile/t.csv"), ["--csv afile/t.csv: cannot write it"]),
    _contact("gauge", ("--gauge", "5"), ["--gauge 5: out of range (allowed: 0.6 <= x <= 1.7)"]),
    _contact("r0", ("--r0", "nan"), ["--r0 nan: out of range (allowed: 0.2 <= x <= 0.8)"]),
    _contact("flange-back", ("--flange-back", "2"), ["--flange-back 2: out of range"]),
    # rrd2parquet
    ("rrd-missing", ("rrd2parquet", "missing.rrd"), 2, ["missing.rrd: file not found"]),
    ("rrd-garbage", ("rrd2parquet", _in("garbage.rrd")), 2,
     ["garbage.rrd: not a readable Rerun recording"]),
    ("rrd-out-folder", ("rrd2parquet", _in("garbage.rrd"), "--out", "afolder"), 2,
     ["--out afolder: is a folder (give a file name)"]),
    ("rrd-pipe", ("rrd2parquet", "fifo.rrd"), 2, ["fifo.rrd: is not a regular file"]),
    # sweeps
    ("sweep-out-file", ("sweep", str(ROOT / "sample_tracks" / "sweep_lv_random.toml"), "--out",
                        "afile", "--limit", "1"), 2,
     ["--out afile: exists and is not a folder"]),
    ("sweep-huge-limit", ("sweep", _in("sweep_huge_out_of_range.toml"), "--limit", "1"), 2,
     ["sweep_huge_out_of_range.toml: run 0: override rejected", "lv.offset_deg[0]: value",
      "out of range (allowed: -10 <= x <= 10 [deg])"]),
    ("sweep-fixed-range", ("sweep", _in("sweep_fixed_out_of_range.toml"), "--limit", "2"), 2,
     ["run 0: override rejected", "solver.mu: value 5 out of range (allowed: 0.01 <= x <= 1)"]),
    ("sweep-fixed-key", ("sweep", _in("sweep_fixed_unknown_key.toml"), "--limit", "2"), 2,
     ["solver.nope: unknown key"]),
    ("sweep-bad-scenario", ("sweep", _in("sweep_bad_scenario.toml")), 2, ["no_such.toml"]),
    ("sweep-samples-zero", ("sweep", _in("sweep_samples_zero.toml")), 2,
     ["random.samples: value 0 out of range (allowed: 1 <= x"]),
    ("sweep-limit-zero", ("sweep", _in("sweep_samples_zero.toml"), "--limit", "0"), 2,
     ["--limit", "expected a positive integer, got 0"]),
    # solver stops (exit 1): the results up to the stop are kept in the --out folder
    ("stop-wheel-lift", (*RUN, R160, "--set", "track.speed_kmh=200", "--out", "stopped"), 1,
     ["stopped at s = 107.", "wheel lift at s = 107.", "(wheel1l, axle 1 left",
      "counted as exceeding the Y/Q and unloading limits", "results up to there in stopped/"]),
]
KEPT = {"stop-wheel-lift": "stopped"}  # solver stops: the output folder they keep


def _make_special_files(work: Path) -> None:
    (work / "afile").write_text("x")
    (work / "afolder").mkdir()
    (work / "full").mkdir()
    (work / "full" / "keep.txt").write_text("x")
    os.mkfifo(work / "fifo.toml")
    os.mkfifo(work / "fifo.csv")
    os.mkfifo(work / "fifo.rrd")
    os.symlink(work / "nowhere", work / "dangling")
    with open(work / "huge.toml", "wb") as f:
        f.truncate(17 * 1024 * 1024)  # sparse: no disk space used
    (work / "nested.toml").write_text("x = " + "[" * 200_000 + "]" * 200_000 + "\n")


def _tree(work: Path) -> set[str]:
    return {str(p.relative_to(work)) for p in work.rglob("*")}


@pytest.fixture(scope="module")
def corpus_cache(tmp_path_factory):
    """One contact-table cache for the corpus (outside the work folder the cases write to)."""
    return tmp_path_factory.mktemp("corpus_cache")


@pytest.fixture
def work(tmp_path, monkeypatch, corpus_cache):
    w = tmp_path / "work"
    w.mkdir()
    _make_special_files(w)
    monkeypatch.chdir(w)
    monkeypatch.setenv("RAILVIZ_CACHE_DIR", str(corpus_cache))
    monkeypatch.setenv("RERUN", "off")
    return w


@pytest.fixture
def warm_solver(work):
    """Build the default vehicle's contact table and compile the kernels before a solver-stop
    case is timed: the 30 s limit is for the case, not for a fresh checkout's one-off work."""
    import solver

    sc = solver.load_scenario(R160, **{"scenario.s_end": 60.0})
    solver.simulate(sc)


def test_corpus_size():
    assert len(CASES) >= 80
    assert len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize(("argv", "status", "fragments"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_corpus_case(work, capsys, argv, status, fragments, request):
    from railviz.cli import main

    if status == 1:
        request.getfixturevalue("warm_solver")

    before = _tree(work)
    t0 = time.perf_counter()
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse
        code = exc.code
    elapsed = time.perf_counter() - t0
    out = capsys.readouterr()
    lines = [ln for ln in out.err.splitlines() if ln.strip()]
    assert code == status, out.err
    if status == 1:  # a solver stop may follow warnings about the inputs, one line each
        assert all(": warning: " in ln for ln in lines[:-1]), out.err
        lines = lines[-1:]
    assert len(lines) == 1, out.err
    for frag in fragments:
        assert frag in lines[0], f"{frag!r} not in {lines[0]!r}"
    assert "Traceback" not in out.err + out.out
    assert "DESIGN" not in lines[0] and "issue" not in lines[0].lower()
    # no internal temporary file is named (the user's own paths, in the work folder or the
    # checkout, may be)
    shown = lines[0].replace(str(work), "").replace(str(ROOT), "")
    assert "/tmp/" not in shown or "/proc" in lines[0]
    new = _tree(work) - before
    kept = next((k for i, k in KEPT.items() if argv == next(c[1] for c in CASES if c[0] == i)),
                None)
    if kept is None:
        assert not new and _tree(work) == before, "something was left in the output folder"
    else:  # the results up to the stop, and nothing else
        assert {"solution.parquet", "summary.json"} <= {p.split("/", 1)[-1] for p in new}
        assert all(p == kept or p.startswith(kept + "/") for p in new), new
    assert elapsed < 30.0


SUBPROCESS = ["scenario-bad_syntax.toml", "file-nested", "flag-rerun-serve-large", "set-track-path",
              "contact-heights-1e6", "serve-host-foreign"]


@pytest.mark.parametrize("ident", SUBPROCESS)
def test_corpus_as_the_user_sees_it(work, ident):
    """A few cases as a real process: one line on stderr, no traceback, exit status 2."""
    argv, status, fragments = next(c[1:] for c in CASES if c[0] == ident)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, "-m", "railviz", *argv], capture_output=True, text=True,
                       timeout=60, env=env, cwd=work)
    assert p.returncode == status, p.stderr
    assert "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert all(f in p.stderr for f in fragments)
