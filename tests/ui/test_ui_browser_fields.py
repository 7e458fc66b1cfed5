"""Browser tests of what the page shows for a slider box left at a refused value, the rig form,
a failed (partial) run, the route replay in km and a zoom kept across new results.

Debian Chromium via Playwright, the fake solver (``StoppingFake`` can end a run the way the
co-simulation ends one at a wheel lift: the rows up to there, the status naming where), one app
and one page for the module. Screenshots go to ``tests/ui/screenshots/`` (gitignored).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import app_page
from conftest import field as _field
from conftest import wait_until as _wait
from fake_solver import FakeSolver

from railviz.app import RailvizApp
from railviz.app.runinfo import plain_failure
from solver import Solution
from solver.limits import lift_words

pytestmark = pytest.mark.browser
SHOTS = Path(__file__).resolve().parent / "screenshots"
CHARTS = """() => Object.values(window.__viserTestpoints?.uplots ?? {}).map(t => ({
    title: t.chart.root.querySelector('.u-title')?.textContent ?? '',
    x: [t.chart.scales.x.min, t.chart.scales.x.max], y: [t.chart.scales.y.min, t.chart.scales.y.max],
    creates: t.createCount}))"""


def lift_status(s: float, t: float, wheel: str = "wheel1l") -> str:
    """The status the co-simulation gives a track run stopped by a wheel lift (solver.limits)."""
    lift = {"wheel": wheel, "s_m": s, "t_s": t, "axle_s_m": s + 7.95, "load_fraction": 0.0}
    return (f"stopped at s = {s:.2f} m, t = {t:.2f} s: {lift_words(lift)}: no quasi-static "
            "equilibrium beyond (the vehicle would roll over); counted as exceeding the Y/Q and "
            "unloading limits")


class StoppingFake(FakeSolver):
    """The fake solver; with ``stop_at`` [m] a track run ends there like a wheel lift."""

    stop_at: float | None = None

    def __call__(self, scenario: Any, method: str = "quasi-static", progress: Any = None,
                 cancel: Any = None) -> Solution:
        sol = super().__call__(scenario, method, progress, cancel)
        if self.stop_at is None or not sol.complete or scenario.track is None:
            return sol
        part = sol.select(slice(0, int(np.searchsorted(sol["s"], self.stop_at))))
        part.meta["status"] = lift_status(float(part["s"][-1]), float(part["t"][-1]))
        self.returned[-1] = part
        return part


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    fake = StoppingFake(run_time=0.4, blocks=8)
    app = RailvizApp(fake, port=0, light=True, export_dir=tmp_path_factory.mktemp("exports"),
                     debounce=0.25, commit_delay=0.6)
    SHOTS.mkdir(exist_ok=True)
    try:
        with app_page(app, width=1400, height=1000) as (page, tab, errors):
            yield app, fake, page
    finally:
        app.stop()
    assert errors == [] and app.errors == [] and tab.worker.errors == []


def _row(page, label: str):
    return page.locator("div.mantine-Flex-root").filter(has=page.locator("label", has_text=label)).last


def _box(page, label: str):
    """The number box of a slider."""
    return _row(page, label).locator("input.mantine-NumberInput-input")


def _body(page) -> str:
    return page.locator("body").inner_text()


def _settled(app, n_runs: int, what: str) -> None:
    _wait(lambda: len(app.worker.runs) > n_runs and not app.worker.busy, 15, what)


def _pick_scenario(app, page, name: str) -> None:
    n = len(app.worker.runs)
    page.get_by_role("combobox", name="Scenario").click()
    page.get_by_role("option", name=name, exact=True).click()
    _settled(app, n, f"the run of {name}")


@pytest.mark.parametrize(("label", "typed", "words", "wait_for_note"), [
    ("LV1 offset", "3", "outside the dead zone", False),  # focus moved away at once
    ("LV1 offset", "-4", "outside the dead zone", True),  # after the message is shown
    ("Speed [km/h]", "150", "over the limit", False),
])
def test_ui_slider_box_left_at_a_refused_value_keeps_the_last_valid_one(env, label, typed, words,
                                                                         wait_for_note):
    app, fake, page = env
    handle = app.controls.lv[0] if label.startswith("LV1") else app.controls.speed
    before, n_runs, n_calls = handle.value, len(app.worker.runs), len(fake.calls)
    shown = app.solution
    box = _box(page, label)
    box.fill(typed)
    if wait_for_note:
        page.get_by_text(words).first.wait_for(timeout=10000)
    box.press("Tab")  # focus moves on: the browser clamps the box to the slider's end on blur
    page.get_by_text(words).first.wait_for(timeout=10000)  # the message at the field
    _wait(lambda: box.input_value() == f"{before:g}", 5,
          lambda: f"the box back at {before:g} (shows {box.input_value()!r})")
    time.sleep(2.0)  # longer than the debounce and the echo window
    assert handle.value == before and box.input_value() == f"{before:g}"
    assert len(app.worker.runs) == n_runs and len(fake.calls) == n_calls, "a run was started"
    assert app.solution is shown
    assert "keeps its last valid value" in _body(page)
    page.screenshot(path=str(SHOTS / f"refused_{label.split()[0].lower()}_{typed}.png"))
    # the next good value runs as usual, and the message goes
    good = before + (0.5 if before < 1.0 else -0.5) if label.startswith("LV1") else before + 1.0
    box.fill(f"{good:g}")
    _settled(app, n_runs, "the run of a good value")
    assert handle.value == good
    _wait(lambda: page.get_by_text(words).count() == 0, 5, "the message gone")


def test_ui_rig_form_edits_reach_the_run(env):
    app, fake, page = env
    _pick_scenario(app, page, "stationary_rig")
    rig_title = page.get_by_text("Rig (Enter applies)")
    if not _field(page, "Bogie angle [deg]").is_visible():
        rig_title.click()
    n_runs = len(app.worker.runs)
    c = app.controls
    # one field at a time, as a user types: viser's client sends GUI updates through one sender
    # throttled to 50 ms that keeps only the latest message
    for label, handle, text in (("Bogie angle [deg]", c.bogie_angle, "2.5"),
                                ("Lateral force [kN]", c.lateral_force, "-12"),
                                ("Bogie rotation times [s]", c.yaw_times, "0, 5, 30, 100, 130, 150"),
                                ("Lateral force times [s]", c.force_times, "0, 40, 60, 80, 100, 150")):
        _field(page, label).fill(text)
        _wait(lambda h=handle, t=text: h.value == t, 5, f"{label} on the server")
    times = _field(page, "Lateral force times [s]")
    times.press("Enter")
    _settled(app, n_runs, "the rig run")
    assert len(app.worker.runs) == n_runs + 1  # one run for the whole form
    rig = fake.calls[-1].rig
    assert math.degrees(float(np.max(np.abs(rig.psi_b)))) == pytest.approx(2.5)
    assert float(rig.F_y[np.argmax(np.abs(rig.F_y))]) == pytest.approx(-12000.0)
    assert list(rig.t_yaw) == [0.0, 5.0, 30.0, 100.0, 130.0, 150.0]
    assert list(rig.t_force) == [0.0, 40.0, 60.0, 80.0, 100.0, 150.0]
    assert rig.duration == pytest.approx(220.0)  # the file's, longer than the new programmes
    assert app.solution is fake.returned[-1]
    body = _body(page)
    assert "bogie rotation" in body and "lateral force" in body  # the run's name says so
    assert "Time [s]" in body  # the replay runs over time on the rig
    _wait(lambda: any(c["x"][1] is not None and abs(c["x"][1] - 220.0) < 1e-6
                      for c in page.evaluate(CHARTS)), 10, "plots over the rig's time")
    page.screenshot(path=str(SHOTS / "rig_form.png"))
    _pick_scenario(app, page, "single_curve_r160")


def test_ui_failed_run_says_where_and_keeps_the_partial_result(env):
    app, fake, page = env
    n_runs = len(app.worker.runs)
    fake.stop_at = 300.0
    try:
        _box(page, "Speed [km/h]").fill("60")
        _settled(app, n_runs, "the stopped run")
    finally:
        fake.stop_at = None
    sol = app.solution
    assert sol is fake.returned[-1] and not sol.complete and 0 < float(sol["s"][-1]) <= 300.0
    where = f"at s = {float(sol['s'][-1]):.1f} m"
    _wait(lambda: "failed" in _body(page) and where in _body(page), 10, "the failure message")
    body = _body(page)
    assert f"Wheel lift {where}" in body and "left wheel of axle 1" in body
    assert "PARTIAL RESULT" in body and "(partial)" in body  # key figures and the run's name
    assert "wheel1l" not in app.messages[-1] and "DESIGN" not in body
    assert app.controls.scrub.max == pytest.approx(float(sol["s"][-1]), abs=0.2)
    _wait(lambda: any("PARTIAL" in c["title"] and c["x"][1] is not None
                      and c["x"][1] == pytest.approx(float(sol["s"][-1]), abs=1e-6)
                      for c in page.evaluate(CHARTS)), 10, "plots of the partial run, marked")
    time.sleep(1.0)
    page.screenshot(path=str(SHOTS / "failed_run.png"))
    n_runs = len(app.worker.runs)
    _box(page, "Speed [km/h]").fill("10")
    _settled(app, n_runs, "a complete run again")
    _wait(lambda: "PARTIAL" not in _body(page), 10, "the partial mark gone")


def test_ui_plain_failure_names_the_place_in_the_plots_unit():
    from fake_solver import fake_solution

    from railviz.app.server import SAMPLES
    from solver import load_scenario

    route = fake_solution(load_scenario(SAMPLES / "long_route_20km.toml"), 400)
    part = route.select(slice(0, 250))
    s, t = float(part["s"][-1]), float(part["t"][-1])
    msg = plain_failure(lift_status(s, t, "wheel3r"), part)
    assert msg.startswith(f"Wheel lift at s = {s / 1e3:.3f} km:"), msg  # km on routes
    assert "right wheel of axle 3" in msg and "wheel3r" not in msg
    rig = fake_solution(load_scenario(SAMPLES / "stationary_rig.toml"), 100).select(slice(0, 40))
    msg = plain_failure("stopped at t = 87.30 s: quasi-static solve did not converge", rig)
    assert "at t = 87.3 s" in msg and "balanced" in msg  # time on the rig


def test_ui_user_zoom_survives_new_results_until_double_click(env):
    app, fake, page = env
    _wait(lambda: all(c["x"] == [0, 500] for c in page.evaluate(CHARTS)), 10, "whole curve")
    plot = page.locator(".uplot .u-over").first
    box = plot.bounding_box()
    assert box is not None
    y = box["y"] + 0.5 * box["height"]
    page.mouse.move(box["x"] + 0.3 * box["width"], y)
    page.mouse.down()
    page.mouse.move(box["x"] + 0.5 * box["width"], y, steps=5)
    page.mouse.move(box["x"] + 0.6 * box["width"], y, steps=5)
    page.mouse.up()
    zoomed = page.evaluate(CHARTS)[0]["x"]
    assert 100 < zoomed[0] < zoomed[1] < 400, zoomed  # the user's window on the curve
    y_before = page.evaluate(CHARTS)[0]["y"]
    for cant in ("0", "105"):  # two new results; the wheel loads move a lot with the cant
        n_runs = len(app.worker.runs)
        cant_box = _field(page, "Cant [mm]")
        cant_box.fill(cant)
        cant_box.press("Enter")
        _settled(app, n_runs, f"the run with cant {cant}")
        time.sleep(1.5)  # the pushed data drawn
        now = page.evaluate(CHARTS)[0]
        assert now["x"] == pytest.approx(zoomed), (cant, now)  # the zoom is kept
        # the y axis follows the new data inside the user's window
        h = app.plots.slots[0].handle
        x = np.asarray(h.data[0])
        inside = (x >= zoomed[0]) & (x <= zoomed[1])
        ys = np.concatenate([np.asarray(d)[inside] for d in h.data[3:]])
        lo, hi = float(np.nanmin(ys)), float(np.nanmax(ys))
        assert now["y"][0] <= lo and now["y"][1] >= hi, (now["y"], lo, hi)
        assert now["y"][1] - now["y"][0] < 3.0 * max(hi - lo, 1e-6) + 2.0, (now["y"], lo, hi)
        if cant == "0":
            assert now["y"] != y_before
    page.screenshot(path=str(SHOTS / "zoom_kept.png"))
    plot.dblclick()
    _wait(lambda: page.evaluate(CHARTS)[0]["x"] == [0, 500], 5, "the whole range after dblclick")


def test_ui_route_replay_slider_reads_in_km(env):
    app, fake, page = env
    _pick_scenario(app, page, "long_route_20km")
    end_km = float(app.solution["s"][-1]) / 1e3
    c = app.controls
    assert c.scrub.label == "Position [km]" and c.scrub.max == pytest.approx(end_km)
    assert c.scrub.step <= 0.05
    _wait(lambda: "Position [km]" in _body(page), 10, "the km label in the page")
    assert "Position [m]" not in _body(page)
    box = _box(page, "Position [km]")
    # the label can reach the page before the box's new value (seen under load on two cores)
    def at_end() -> bool:
        try:
            return abs(float(box.input_value()) - end_km) <= 0.01
        except ValueError:  # the box between two values
            return False

    _wait(at_end, 10, "the box at the route end")
    assert float(box.input_value()) == pytest.approx(end_km, abs=0.01)
    box.fill("10")  # 10 km along the route: the vehicle is drawn there
    _wait(lambda: c.scrub.value == 10.0, 5, "the replay at 10 km")
    sol = app.solution
    row = int(np.searchsorted(sol["s"], 10000.0))
    _wait(lambda: abs(app.scene.last_pose["carbody"][0][0] - sol["carbody.pos_x"][row]) < 1e-9, 5,
          "the vehicle drawn at 10 km")
    _wait(lambda: app.plots.cursor == pytest.approx(10000.0), 5, "the plots' cursor (in SI)")
    assert all(c["x"][1] == pytest.approx(end_km, abs=1e-6) for c in page.evaluate(CHARTS))
    time.sleep(1.0)
    page.screenshot(path=str(SHOTS / "route_km.png"))
    _pick_scenario(app, page, "single_curve_r160")
