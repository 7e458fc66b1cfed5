"""Browser tests of the workspace (issue: every tab its own state, validation at the field, Stop).

Debian Chromium via Playwright, the fake solver, one app per module with a state per tab.
Screenshots of the main views go to ``tests/ui/screenshots/`` (gitignored).
"""

from __future__ import annotations

import re
import shutil
import tempfile
import time
import zipfile
from io import BytesIO
from pathlib import Path

import pytest
from conftest import CHROMIUM, CHROMIUM_ARGS, need_browser
from conftest import field as _field
from conftest import wait_until as _wait
from fake_solver import FakeSolver

from railviz.app import RailvizApp

pytestmark = pytest.mark.browser
SHOTS = Path(__file__).resolve().parent / "screenshots"
ARGS = [*CHROMIUM_ARGS, "--disable-gpu"]


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    need_browser("browser tests")
    from playwright.sync_api import sync_playwright

    fake = FakeSolver(run_time=0.4, blocks=16)
    app = RailvizApp(fake, port=0, light=True, export_dir=tmp_path_factory.mktemp("exports"),
                     debounce=0.25, commit_delay=0.6)
    pw = sync_playwright().start()
    browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
    SHOTS.mkdir(exist_ok=True)
    try:
        yield app, fake, browser
    finally:
        browser.close()
        pw.stop()
        app.stop()
    assert app.errors == []


def _open(app, browser, count: int):
    ctx = browser.new_context(viewport={"width": 1280, "height": 1000}, accept_downloads=True)
    page = ctx.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(app.url)
    _field(page, "Curve radius [m]").wait_for(timeout=30000)
    session = app.wait_for_tab(30.0, count)
    _wait(lambda: session.solution is not None and not session.worker.busy, 20, "the first run")
    _wait(lambda: "max Y/Q" in page.locator("body").inner_text(), 15, "key figures in the page")
    return ctx, page, session, errors


def test_ui_two_tabs_have_their_own_inputs_and_results(env):
    app, fake, browser = env
    ctx1, p1, s1, e1 = _open(app, browser, 1)
    ctx2, p2, s2, e2 = _open(app, browser, 2)
    try:
        assert s1 is not s2
        _field(p1, "Curve radius [m]").fill("250")
        _field(p2, "Curve radius [m]").fill("400")
        _field(p1, "Curve radius [m]").press("Enter")
        _field(p2, "Curve radius [m]").press("Enter")
        for s, r in ((s1, 250.0), (s2, 400.0)):
            _wait(lambda s=s, r=r: s.record is not None and f"R {r:g} m" in s.record["name"]
                  and not s.worker.busy, 15, f"tab run with R {r}")
            curve = next(e for e in s.solution.track.elements if e.kind == "curve")
            assert curve.kappa0 == 1.0 / r
        assert _field(p1, "Curve radius [m]").input_value() == "250"
        assert _field(p2, "Curve radius [m]").input_value() == "400"
        _wait(lambda: "R 250 m" in p1.locator("body").inner_text(), 10, "tab 1 name")
        _wait(lambda: "R 400 m" in p2.locator("body").inner_text(), 10, "tab 2 name")
        assert "R 400 m" not in p1.locator("body").inner_text()
        p1.screenshot(path=str(SHOTS / "tab1_R250.png"))
        p2.screenshot(path=str(SHOTS / "tab2_R400.png"))
    finally:
        ctx1.close()
        ctx2.close()
    assert e1 == [] and e2 == []


def _slider_box(page, label: str):
    row = page.locator("div.mantine-Flex-root").filter(has=page.locator("label", has_text=label)).last
    return row.locator("input.mantine-NumberInput-input")


def test_ui_invalid_values_show_at_their_field_and_start_no_run(env):
    app, fake, browser = env
    ctx, page, s, errors = _open(app, browser, 1)
    try:
        cases = [
            (_field(page, "Curve radius [m]"), "0", "too small"),
            (_field(page, "Curve radius [m]"), "abc", "is not a number"),
            (_field(page, "Curve length [m]"), "1e9", "too large"),
            (_slider_box(page, "LV1 offset"), "3", "outside the dead zone"),
            (_slider_box(page, "Speed [km/h]"), "150", "over the limit"),
        ]
        for k, (box, text, words) in enumerate(cases):
            n_runs = len(s.worker.runs)
            box.fill(text)
            if k < 3:
                box.press("Enter")
            note = page.get_by_text(words)
            note.first.wait_for(timeout=15000)
            msg = note.first.inner_text()
            assert "DESIGN" not in msg and not re.search(r"/\w+/|\w:\\", msg), msg
            time.sleep(0.8)
            assert len(s.worker.runs) == n_runs, f"{text!r} started a run"
            page.screenshot(path=str(SHOTS / f"invalid_{k}.png"))
            # fix the field again (the good value runs). A slider's box left at a refused value
            # is set back to its last valid value (test_ui_browser_fields.py); fix it anyway,
            # like a user would.
            if k < 4:
                box.fill(("160", "160", "100", "0.5")[k])  # 0.5: not the value the app still has
                if k < 3:
                    box.press("Enter")
                _wait(lambda n=n_runs: len(s.worker.runs) > n and not s.worker.busy, 10, "fixed run")
                time.sleep(0.3)
    finally:
        ctx.close()
    assert errors == []


def test_ui_stop_on_the_route_keeps_the_vehicle_drawn_and_save_downloads(env, tmp_path):
    app, fake, browser = env
    ctx, page, s, errors = _open(app, browser, 1)
    try:
        # long enough that Stop surely arrives first: the software-rendered page is slow while
        # the 20 km route's rails are drawn, so a click can take seconds to reach the app
        fake.run_time = 30.0
        n_runs = len(s.worker.runs)
        page.get_by_role("combobox", name="Scenario").click()
        page.get_by_role("option", name="long_route_20km").click()
        _wait(lambda: len(s.worker.runs) > n_runs and s._live_run == len(s.worker.runs)
              and len(s._live) > 0, 20, "the route run going")  # its own blocks, not the last run's
        time.sleep(1.5)
        t0 = time.monotonic()
        page.get_by_role("button", name="Stop").click()
        _wait(lambda: not s.worker.busy, 20, "the stop")
        print(f"Stop reached the app {time.monotonic() - t0:.1f} s after the click began")
        fake.run_time = 0.4
        assert s.solution is not None and not s.solution.complete and len(s.solution) > 0
        pos, _ = s.scene.last_pose["carbody"]
        assert abs(pos[0] - s.solution["carbody.pos_x"][-1]) < 1e-9  # drawn where it stopped
        _wait(lambda: "PARTIAL" in page.locator("body").inner_text(), 10, "the partial mark")
        time.sleep(1.5)
        page.screenshot(path=str(SHOTS / "route_after_stop.png"))
        with page.expect_download(timeout=60000) as dl:
            page.get_by_role("button", name="Save and download (.zip)").click()
        target = tmp_path / "run.zip"
        dl.value.save_as(target)
        names = zipfile.ZipFile(BytesIO(target.read_bytes())).namelist()
        assert any(n.endswith("/scenario.toml") for n in names)
        assert any(n.endswith("/solution.parquet") for n in names)
    finally:
        fake.run_time = 0.4
        ctx.close()
    assert errors == []


@pytest.fixture(autouse=True, scope="module")
def _tmp_profile():
    d = tempfile.mkdtemp(prefix="railviz-chromium-")
    yield d
    shutil.rmtree(d, ignore_errors=True)
