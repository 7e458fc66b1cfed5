"""Server-side tests of the web app (no browser): handles, SI conversion, debounce/cancel,
refusals, saving, Rerun link, the serve command. The solver is the fake of fake_solver.py."""

from __future__ import annotations

import argparse
import math
import re
import threading
import time
import urllib.request

import numpy as np
import pytest
from fake_solver import FakeSolver

from railviz.app import DEFAULT_SCENARIO, RailvizApp, sample_scenarios
from railviz.app.controls import dead_zone_deg
from railviz.outputs.parquet import read_parquet
from solver import RailvizError


@pytest.fixture
def threads_before():
    return set(threading.enumerate())


@pytest.fixture
def make_app(tmp_path, threads_before):
    apps = []

    def _make(fake=None, **kw):
        kw.setdefault("run_on_start", False)
        app = RailvizApp(fake or FakeSolver(run_time=0.2), port=0, light=True,
                         export_dir=tmp_path / "exports", debounce=0.15, per_tab=False, **kw)
        apps.append(app)
        return app

    yield _make
    for app in apps:
        app.stop()
    time.sleep(0.2)
    left = [t.name for t in set(threading.enumerate()) - threads_before if t.is_alive()]
    assert left == [], f"threads left behind: {left}"


def test_ui_app_builds_on_port_zero_with_all_handles(make_app):
    fake = FakeSolver(run_time=0.1)
    app = make_app(fake, run_on_start=True)
    assert app.port > 0 and app.url.startswith("http://127.0.0.1:")
    c = app.controls
    for name in ("scenario", "vehicle", "radius", "direction", "cant", "transition", "curve",
                 "speed", "creep_law", "mu", "run", "stop", "auto_run", "progress", "status",
                 "scrub", "play", "follow", "key_figures", "save", "rerun", "files"):
        assert getattr(c, name) is not None, name
    dz = dead_zone_deg("narrow_gauge_emu")  # 1.5 deg until the parameter set carries its own
    assert len(c.lv) == 4 and all(f"DZ ±{dz:g}°" in h.label and f"dead zone ±{dz:g}°" in h.hint
                                  for h in c.lv)
    assert len(app.plots.handles) == 4
    assert set(app.scenarios) >= {"single_curve_r160", "stationary_rig", "long_route_20km"}
    assert app.worker.wait_idle(10)
    assert [r.status for r in app.worker.runs] == ["complete"]
    assert app.solution is fake.returned[-1]
    # the bodies are drawn where the last row puts them
    pos, _ = app.scene.last_pose["carbody"]
    np.testing.assert_array_equal(pos, [app.solution[f"carbody.pos_{a}"][-1] for a in "xyz"])
    assert "max Y/Q" in c.key_figures.content
    assert app.errors == [] and app.worker.errors == []


def test_ui_inputs_reach_the_solver_in_si_units(make_app):
    fake = FakeSolver(run_time=0.05)
    app = make_app(fake)
    c = app.controls
    # the typed fields hold text (checked and converted when committed)
    c.radius.value, c.direction.value, c.cant.value = "250", "right", "80"
    c.transition.value, c.curve.value, c.speed.value = "40", "120", 35.0
    for h, v in zip(c.lv, (1.2, -0.7, 0.0, 1.4), strict=True):  # inside the ±1.5° dead zone
        h.value = v
    c.creep_law.value, c.mu.value = "polach", "0.25"
    assert app.run_now()
    assert app.worker.wait_idle(10)
    sc = fake.calls[-1]
    kinds = [(e.kind, e.length) for e in sc.track.elements]
    assert kinds == [("tangent", 100.0), ("transition", 40.0), ("curve", 120.0), ("transition", 40.0),
                     ("tangent", 200.0)]  # tangents and G_c kept from single_curve_r160.toml
    curve = sc.track.elements[2]
    assert curve.kappa0 == -1.0 / 250.0  # right-hand: negative curvature [1/m]
    assert curve.C0 == -0.080  # [m], signed like the curvature
    assert curve.V == 35.0 / 3.6  # [m/s]
    assert sc.track.contact_distance == 1.1299  # the file's G_c (= narrow_gauge_emu)
    assert sc.lv_offset == tuple(math.radians(x) for x in (1.2, -0.7, 0.0, 1.4))  # [rad]
    assert (sc.solver.creep_law, sc.solver.mu) == ("polach", 0.25)


def test_ui_twenty_rapid_changes_end_in_one_completed_run(make_app):
    fake = FakeSolver(run_time=0.4, blocks=20)
    app = make_app(fake)
    c = app.controls
    rng = np.random.default_rng(1)
    # gaps around the debounce (0.15 s): some changes start a run that the next one cancels
    for k in range(20):
        c.speed.value = 11.0 + k
        assert app.input_changed()
        time.sleep(float(rng.uniform(0.0, 0.3)))
    assert app.worker.wait_idle(15)
    statuses = [r.status for r in app.worker.runs]
    assert statuses.count("complete") == 1 and statuses[-1] == "complete", statuses
    assert statuses.count("cancelled") >= 1, statuses  # restarts really happened
    assert fake.calls[-1].track.elements[2].V == 30.0 / 3.6
    assert app.solution is fake.returned[-1] and app.solution.complete
    # cancelled runs returned partial rows, as the contract says
    partial = [s for s in fake.returned if s.meta["status"] == "cancelled"]
    assert partial and all(len(s) < 600 for s in partial)
    assert set(fake.threads) == {"railviz-solver-shared"}
    assert app.errors == [] and app.worker.errors == []


@pytest.mark.parametrize(("field", "value", "says"), [
    ("radius", "-100", "too small"),
    ("radius", "30", "too small"),
    ("cant", "300", "too large"),
    ("cant", "-5", "too small"),
    ("mu", "5", "too large"),
    ("radius", "abc", "is not a number"),
])
def test_ui_bad_values_are_refused_and_the_last_good_run_stays(make_app, field, value, says):
    fake = FakeSolver(run_time=0.05)
    app = make_app(fake)
    app.run_now()
    assert app.worker.wait_idle(10)
    good, n_calls, figures = app.solution, len(fake.calls), app.controls.key_figures.content
    getattr(app.controls, field).value = value
    assert app.input_changed() is False
    time.sleep(0.3)  # longer than the debounce: nothing may start
    assert len(fake.calls) == n_calls
    assert says in app.messages[-1] and "Not run" in app.controls.status.content
    note = app.controls.notes[field]  # the message is shown at the field, in user words
    assert note.visible and says in note.content and "DESIGN" not in note.content
    assert "/" not in note.content.replace("km/h", "")
    assert app.solution is good and app.controls.key_figures.content == figures


def test_ui_solver_failure_is_shown_and_keeps_the_last_good_run(make_app):
    fake = FakeSolver(run_time=0.05)

    def flaky(scenario, **kw):
        if scenario.track.elements[2].V > 50 / 3.6:
            raise RailvizError("the quasi-static solver is not available yet in this build")
        return fake(scenario, **kw)

    app = make_app(flaky)
    app.run_now()
    assert app.worker.wait_idle(10)
    good = app.solution
    app.controls.speed.value = 60.0
    app.run_now()
    assert app.worker.wait_idle(10)
    assert app.messages[-1].startswith("Run failed: ")
    assert "/" not in app.messages[-1]  # no file paths in what the user reads
    assert "Run failed" in app.controls.status.content
    assert app.solution is good
    assert app.errors == [] and app.worker.errors == []


def test_ui_save_writes_rrd_and_parquet_of_the_shown_run(make_app):
    app = make_app(FakeSolver(run_time=0.05))
    app.run_now()
    assert app.worker.wait_idle(10)
    paths = app.save()
    names = [p.name for p in paths]
    assert {"scenario.toml", "summary.json", "solution.parquet"} <= set(names)
    assert any(n.endswith(".rrd") for n in names) and any(n.endswith(".png") for n in names)
    assert all(p.is_file() and p.stat().st_size > 0 for p in paths)
    assert paths[0].parent.parent == app.export_dir
    back = read_parquet(paths[names.index("solution.parquet")])
    np.testing.assert_array_equal(back["wheel1l.q"], app.solution["wheel1l.q"])
    assert "Saved" in app.controls.files.content and "solution.parquet" in app.controls.files.content


def test_ui_open_in_rerun_serves_on_loopback(make_app):
    app = make_app(FakeSolver(run_time=0.05))
    app.run_now()
    assert app.worker.wait_idle(10)
    link = app.open_in_rerun()
    assert link.startswith("http://127.0.0.1:") and "127.0.0.1" in app._rerun["uri"]
    assert link in app.controls.files.content
    with urllib.request.urlopen(link.split("?")[0], timeout=10) as r:
        assert r.status == 200


@pytest.mark.parametrize("name", ["stationary_rig", "long_route_20km"])
def test_ui_other_scenarios_run_with_their_own_track_or_rig(make_app, name):
    fake = FakeSolver(run_time=0.05)
    app = make_app(fake)
    app.controls.scenario.value = name
    app.session._load_scenario_into_inputs(app.scenarios[name])
    assert app.controls.radius.disabled and app.controls.track_note.visible
    app.controls.lv[1].value = -0.5
    app.run_now()
    assert app.worker.wait_idle(10)
    sc = fake.calls[-1]
    assert sc.name.startswith(app.session._base[app.scenarios[name]]["scenario"]["name"])
    assert sc.lv_offset[1] == math.radians(-0.5)
    if name == "stationary_rig":
        assert sc.is_rig and sc.track is None
    else:  # the file's route, untouched by the curve inputs
        assert len(sc.track.elements) > 5 and sc.track.length > 19000.0
    assert app.solution is fake.returned[-1]
    assert app.errors == [] and app.worker.errors == []


def test_ui_sample_scenarios_are_the_loadable_files():
    found = sample_scenarios()
    assert found["single_curve_r160"] == str(DEFAULT_SCENARIO)
    assert all(p.endswith(".toml") for p in found.values())


def test_ui_serve_command_prints_url_and_stops(capsys, tmp_path, threads_before):
    from railviz.cli.serve import run

    stop = threading.Event()
    args = argparse.Namespace(scenario=None, host="127.0.0.1", port=0, light=True, out=tmp_path)
    th = threading.Thread(target=run, args=(args, stop))
    th.start()
    try:
        url, out = None, ""
        for _ in range(200):
            out += capsys.readouterr().out
            m = re.search(r"railviz web app: (\S+)", out)
            if m:
                url = m.group(1)
                break
            time.sleep(0.05)
        assert url and url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200
    finally:
        stop.set()
        th.join(15)
    assert not th.is_alive()


def test_ui_rails_are_drawn_with_cant():
    from railviz.app.scene import rail_lines
    from solver.track import single_curve

    track = single_curve(160.0, 0.105, 10.0, 50.0, 100.0, gauge=1.067, contact_distance=1.12)
    rails, sleepers = rail_lines(track, step=1.0)
    n = rails.shape[0] // 2
    left, right = rails[:n, 0, :], rails[n:, 0, :]  # segment start points, same s for both rails
    s = np.linspace(0.0, track.length, n + 1)[:-1]
    mid = np.argmin(np.abs(s - 200.0))  # middle of the circular curve
    # outer (right) rail of a left-hand curve is higher by the cant C = G_c sin(phi_t) (definition)
    assert right[mid, 2] - left[mid, 2] == pytest.approx(0.105, abs=1e-12)
    # and they are G_c apart
    assert np.linalg.norm(right[mid] - left[mid]) == pytest.approx(1.12, abs=1e-12)
    # on the first tangent both rails lie at rail level
    assert left[10, 2] == pytest.approx(0.0, abs=1e-15) and right[10, 2] == pytest.approx(0.0, abs=1e-15)
    assert sleepers.shape[1:] == (2, 3)


def test_ui_plots_fill_while_the_run_is_going_and_replay_moves_the_vehicle(make_app):
    fake = FakeSolver(run_time=1.0, blocks=20)
    app = make_app(fake, ui_interval=0.1, live_after=0.0)
    app.controls.follow.value = False
    shown: list[int] = []
    show = app.plots.show
    app.plots.show = lambda sol, *a: (shown.append(len(sol) if sol is not None else 0), show(sol, *a))
    app.run_now()
    assert app.worker.wait_idle(10)
    assert len(shown) >= 3 and shown[-1] == 600  # several partial refills, then the whole run
    assert any(0 < n < 600 for n in shown)
    assert shown[:-1] == sorted(shown[:-1])  # the partial plots grow
    # replay: scrub to the start, play; the vehicle is moved back to the end of the run
    sol = app.solution
    app.controls.scrub.value = 0.0
    app.show_position(0.0)
    np.testing.assert_array_equal(app.scene.last_pose["carbody"][0],
                                  [sol[f"carbody.pos_{a}"][0] for a in "xyz"])
    app.session.replay_seconds = 0.5  # the tab's own replay speed
    app.toggle_play()
    end = time.monotonic() + 5
    while app.session._play.is_set() and time.monotonic() < end:
        time.sleep(0.05)
    assert not app.session._play.is_set() and app.controls.scrub.value == app.controls.scrub.max
    np.testing.assert_array_equal(app.scene.last_pose["carbody"][0],
                                  [sol[f"carbody.pos_{a}"][-1] for a in "xyz"])


def test_ui_live_redraws_are_throttled_and_the_finished_run_is_always_drawn(make_app, monkeypatch):
    fake = FakeSolver(run_time=2.0, blocks=80)  # a progress block every 25 ms
    app = make_app(fake)  # the default: plots and 3-D at most every 0.5 s while a run goes,
    assert app.session.ui_interval == 0.5 and app.session.scene_interval >= 0.5  # from 2 s on
    assert app.session.live_after == 2.0
    app.session.live_after = 0.0  # (from the start here)
    shown: list[tuple[float, int]] = []
    show = app.plots.show
    app.plots.show = lambda sol, *a: (shown.append((time.perf_counter(), len(sol))), show(sol, *a))
    progress: list[float] = []
    bar = app.controls.progress
    cls = type(bar)
    setter = cls.value.fset  # count what is sent to the page's progress bar

    def counted(self, v):
        if self is bar:
            progress.append(float(v))
        setter(self, v)

    monkeypatch.setattr(cls, "value", property(cls.value.fget, counted))
    app.run_now()
    assert app.worker.wait_idle(15)
    monkeypatch.undo()
    live = shown[:-1]
    assert shown[-1][1] == 600 and app.solution is fake.returned[-1]  # the final drawing
    assert 2 <= len(live) <= 6, live  # not one per block (80)
    gaps = [b[0] - a[0] for a, b in zip(live, live[1:], strict=False)]
    assert all(g >= 0.45 for g in gaps), gaps
    assert len(app.session.live_redraws) == len(live)
    run = app.worker.runs[-1]
    # whole percents, 0.1 s apart (the progress bar is not sent 80 times)
    assert len(progress) <= (run.t_end - run.t_start) / 0.1 + 3 and progress[-1] == 100.0
    assert len(progress) < 80


def test_ui_a_short_run_draws_only_its_result(make_app):
    fake = FakeSolver(run_time=1.0, blocks=40)  # shorter than live_after (2 s)
    app = make_app(fake)
    shown: list[int] = []
    show = app.plots.show
    app.plots.show = lambda sol, *a: (shown.append(len(sol)), show(sol, *a))
    app.run_now()
    assert app.worker.wait_idle(15)
    run = app.worker.runs[-1]
    if run.t_end - run.t_start < 1.9:  # (a heavily loaded machine may stretch the run)
        assert shown == [600] and app.session.live_redraws == []
    assert shown[-1] == 600 and app.solution is fake.returned[-1]


def test_ui_stop_cancels_the_run_and_keeps_the_last_complete_one(make_app):
    fake = FakeSolver(run_time=0.05)
    app = make_app(fake)
    app.run_now()
    assert app.worker.wait_idle(10)
    good = app.solution
    fake.run_time = 5.0
    app.controls.speed.value = 30.0
    app.run_now()
    time.sleep(0.5)
    assert app.worker.busy
    app.stop_run()
    assert app.worker.wait_idle(3)  # the solver saw the cancel flag between blocks
    assert app.worker.runs[-1].status == "cancelled"
    assert fake.returned[-1].meta["status"] == "cancelled" and 0 < len(fake.returned[-1]) < 600
    # the stopped run stays drawn where it stopped, marked as partial
    assert app.solution is fake.returned[-1] and app.solution is not good
    assert "stopped" in app.controls.status.content and "PARTIAL" in app.controls.key_figures.content
    pos, _ = app.scene.last_pose["carbody"]
    np.testing.assert_array_equal(pos, [app.solution[f"carbody.pos_{a}"][-1] for a in "xyz"])
