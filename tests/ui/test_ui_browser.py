"""Browser tests of the web app: Debian Chromium driven by Playwright (no ``playwright install``).

One browser and one page are shared by the tests of this module (the GUI takes ~3 s to come up);
the app runs in-process with the fake solver so the server side can check what the solver
received. Set ``RAILVIZ_SCREENSHOT=path.png`` to keep the screenshot of the first test.

Needs ``/usr/bin/chromium`` (``apt-get install -y chromium``) and the ``playwright`` package;
without them the tests are skipped with that reason, unless ``RAILVIZ_REQUIRE_BROWSER=1``, which
turns the skip into a failure (CI sets it).
"""

from __future__ import annotations

import math
import os
import threading
import time
from pathlib import Path

import pytest
from conftest import app_page, need_browser
from conftest import field as _field
from conftest import wait_until as _wait
from fake_solver import FakeSolver

from railviz.app import RailvizApp

pytestmark = pytest.mark.browser


def _need_browser() -> None:
    need_browser("browser tests")


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    """(app, fake, page): one app, one browser, one page for the module."""
    _need_browser()
    before = set(threading.enumerate())
    fake = FakeSolver(run_time=0.4, blocks=16)
    app = RailvizApp(fake, port=0, light=True, export_dir=tmp_path_factory.mktemp("exports"),
                     debounce=0.25, commit_delay=0.6)
    try:
        with app_page(app, downloads=True, timeout=15.0) as (page, tab, page_errors):
            yield app, fake, page
    finally:
        app.stop()
        time.sleep(0.2)
    left = [t.name for t in set(threading.enumerate()) - before if t.is_alive()]
    assert left == [], f"threads left behind: {left}"
    assert app.errors == [] and tab.worker.errors == []
    assert page_errors == []


def _type(locator, text: str, handle, expected: float | str) -> None:
    """Type into an input and wait until the server has the value."""
    locator.fill(text)
    _wait(lambda: handle.value == expected, 15.0,
          lambda: f"{text!r} on the server (has {handle.value!r})")


def _slider_row(page, label: str):
    return page.locator("div.mantine-Flex-root").filter(has=page.locator("label", has_text=label)).last


def _key_figures_text(page) -> str:
    body = page.locator("body").inner_text()
    if "max Y/Q" not in body or "solved in" not in body:  # "run N is going" while one runs
        return ""
    return body[body.index("max Y/Q"):body.index("solved in")]


def _plot_pixels(page) -> list[bytes]:
    return [page.locator(".uplot canvas").nth(0).screenshot()]  # the wheel loads (Plot 1)


def test_ui_browser_page_inputs_reach_solver_and_update_plots_and_save(env, tmp_path):
    app, fake, page = env
    page.get_by_label("Run on change").uncheck()
    _wait(lambda: app.controls.auto_run.value is False, what="Run on change off")
    figures_before, pixels_before = _key_figures_text(page), _plot_pixels(page)
    n_calls = len(fake.calls)

    c = app.controls
    # one input at a time: viser's client sends GUI updates through ONE sender throttled to
    # 50 ms that keeps only the latest message, so two inputs changed within 50 ms lose the first
    # text fields hold the text typed (checked and converted when committed or run)
    _type(_field(page, "Curve radius [m]"), "250", c.radius, "250")
    _type(_field(page, "Cant [mm]"), "80", c.cant, "80")
    _type(_slider_row(page, "Speed [km/h]").locator("input.mantine-NumberInput-input"), "40", c.speed, 40.0)
    _type(_slider_row(page, "LV1 offset [deg]").locator("input.mantine-NumberInput-input"), "1.2",
          c.lv[0], 1.2)
    time.sleep(0.4)  # longer than the debounce: with Run on change off nothing may start
    assert len(fake.calls) == n_calls
    page.get_by_role("button", name="Run", exact=True).click()
    _wait(lambda: len(fake.calls) == n_calls + 1 and not app.worker.busy, what="the run")

    assert len(fake.calls) == n_calls + 1  # exactly one run, with exactly these values in SI
    v = fake.last_values()
    assert v["kappa"] == 1.0 / 250.0  # [1/m]
    assert v["cant"] == 0.08  # [m]
    assert v["speed"] == 40.0 / 3.6  # [m/s]
    # LV1 as typed; LV2-4 keep the default scenario's offsets (paper pattern -1, -1, +1 deg)
    assert v["lv_offset"] == tuple(math.radians(x) for x in (1.2, -1.0, -1.0, 1.0))  # [rad]

    _wait(lambda: _key_figures_text(page) != figures_before, what="new key figures in the page")
    _wait(lambda: all(a != b for a, b in zip(_plot_pixels(page), pixels_before, strict=True)),
          what="redrawn plots in the page")

    # the run's name says what was edited
    _wait(lambda: "R 250 m" in page.locator("body").inner_text(), what="the run's name")
    with page.expect_download(timeout=60000) as dl:
        page.get_by_role("button", name="Save and download (.zip)").click()
    assert dl.value.suggested_filename.endswith(".zip")
    _wait(lambda: "Saved" in page.locator("body").inner_text(), what="saved files in the page")
    saved = {p.name for p in app.export_dir.rglob("*") if p.is_file()}
    assert {"scenario.toml", "summary.json", "solution.parquet"} <= saved
    assert any(n.endswith(".rrd") for n in saved)

    shot = Path(os.environ.get("RAILVIZ_SCREENSHOT", tmp_path / "railviz.png"))
    page.set_viewport_size({"width": 1400, "height": 2300})  # the whole panel
    time.sleep(0.5)
    page.screenshot(path=str(shot))
    page.set_viewport_size({"width": 1280, "height": 900})
    assert shot.stat().st_size > 50_000
    page.get_by_label("Run on change").check()
    _wait(lambda: app.controls.auto_run.value is True, what="Run on change on")


def test_ui_browser_bad_values_are_refused_visibly(env):
    app, fake, page = env
    radius, cant = _field(page, "Curve radius [m]"), _field(page, "Cant [mm]")
    c = app.controls

    def unchanged(good, figures, n_calls):
        time.sleep(0.4)  # longer than the debounce
        assert len(fake.calls) == n_calls
        assert app.solution is good and _key_figures_text(page) == figures

    def said(words: str) -> None:  # at the field, in user words, and "Not run" in the status
        note = page.get_by_text(words).first
        note.wait_for(timeout=15000)  # generous: two loaded cores run the suite and Chromium
        assert "DESIGN" not in note.inner_text() and "<web app>" not in note.inner_text()
        assert "Not run" in page.locator("body").inner_text()

    # the last run's figures are on the page before the refusals are judged against them
    _wait(lambda: app.solution is not None and _key_figures_text(page) != "",
          what="key figures of the last run in the page")
    good, figures, n_calls = app.solution, _key_figures_text(page), len(fake.calls)
    _type(radius, "-100", c.radius, "-100")  # the server has it before its answer is awaited
    radius.press("Enter")
    said("is too small")
    unchanged(good, figures, n_calls)
    # text is kept in the field and refused there when committed
    _type(radius, "abc", c.radius, "abc")
    radius.press("Enter")
    said("is not a number")
    assert c.radius.value == "abc"
    unchanged(good, figures, n_calls)

    _type(radius, "300", c.radius, "300")  # good again: committed, Run on change starts a run
    radius.press("Enter")
    _wait(lambda: len(fake.calls) > n_calls and not app.worker.busy, what="the run after fixing")
    # while a run is going the figures are replaced by its progress (""): wait for the new ones
    _wait(lambda: _key_figures_text(page) not in (figures, ""), what="its key figures")
    good, figures, n_calls = app.solution, _key_figures_text(page), len(fake.calls)
    _type(cant, "300", c.cant, "300")
    cant.press("Enter")
    said("is too large")
    unchanged(good, figures, n_calls)
    _type(cant, "80", c.cant, "80")
    cant.press("Enter")
    _wait(lambda: len(fake.calls) > n_calls and not app.worker.busy, what="the run after fixing")


def test_ui_browser_twenty_slider_steps_end_in_one_completed_run(env):
    app, fake, page = env
    assert app.worker.wait_idle(10)
    runs_before = len(app.worker.runs)
    start = app.controls.speed.value
    arrivals: list[float] = []
    app.controls.speed.on_update(lambda e: arrivals.append(app.controls.speed.value))
    slider = _slider_row(page, "Speed [km/h]").get_by_role("slider")
    slider.focus()
    # viser's client coalesces GUI updates (one 50 ms throttled sender; while keys are being
    # pressed it often sends only the first and the last value), so the server may see a long
    # quiet gap after the first step and start a run: slow fake runs (5 s) make sure such a run
    # is still going when the next value arrives and must be cancelled by it
    fake.run_time = 5.0
    try:
        for _ in range(20):
            page.keyboard.press("ArrowRight")
        _wait(lambda: app.controls.speed.value == start + 20, what="the final slider value")
    finally:
        fake.run_time = 0.4  # the final run starts after the debounce and is quick
    assert app.worker.wait_idle(15)
    runs = app.worker.runs[runs_before:]
    assert [r.status for r in runs].count("complete") == 1 and runs[-1].status == "complete"
    assert all(r.status == "cancelled" for r in runs[:-1])
    assert runs[-1].scenario.track.elements[2].V == (start + 20) / 3.6
    assert app.solution is fake.returned[-1]
    assert arrivals[-1] == start + 20 and len(arrivals) >= 2
    assert app.errors == [] and app.worker.errors == []
