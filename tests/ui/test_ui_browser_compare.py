"""Browser test of compare / plots / 3-D (Debian Chromium via Playwright, fake solver).

Pins a baseline from the page, changes an LV offset, and checks in the browser's own uPlot
objects that the wheel-load plot has two series per channel and that the key-figure table shows
both runs. Screenshots of the main views are kept in ``tests/ui/screenshots/`` (small PNGs).
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from conftest import app_page
from fake_solver import FakeSolver

from railviz.app import RailvizApp

pytestmark = pytest.mark.browser
SHOTS = Path(__file__).parent / "screenshots"
UPLOT_SERIES = """() => Object.values(window.__viserTestpoints?.uplots ?? {})
    .map(t => t.chart.series.map(s => s.label))"""
X_SPANS = """() => Object.values(window.__viserTestpoints?.uplots ?? {})
    .map(t => [t.chart.scales.x.min, t.chart.scales.x.max, t.chart.scales.y.min,
               t.chart.scales.y.max])"""


def _wait(cond, timeout: float = 15.0, what: str = "condition") -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    app = RailvizApp(FakeSolver(run_time=0.3, blocks=8), port=0, light=True,
                     export_dir=tmp_path_factory.mktemp("exports"), debounce=0.2)
    try:
        with app_page(app, width=1400) as (page, tab, errors):
            yield app, page
    finally:
        app.stop()
    assert errors == [] and app.errors == [] and tab.worker.errors == []


def _shot(page, name: str) -> Path:
    SHOTS.mkdir(exist_ok=True)
    p = SHOTS / f"{name}.png"
    time.sleep(1.0)
    page.screenshot(path=str(p), scale="css")
    return p


def test_ui_browser_baseline_pinned_offsets_changed(env):
    app, page = env
    p = _shot(page, "main_plots")
    assert p.stat().st_size > 20_000
    # every plot's x axis spans the run (a tab's plots are created empty, then filled: an empty
    # x once made viser's uplot x scale NaN for good and the plots blank)
    spans = page.evaluate(X_SPANS)
    assert len(spans) == 4 and all(lo is not None and hi is not None and lo == 0 and hi == 500
                                   for lo, hi, *_ in spans), spans  # the 500 m single curve
    assert all(ylo is not None and yhi is not None and ylo < yhi for *_, ylo, yhi in spans), spans
    page.get_by_role("tab", name="Compare").click()
    page.get_by_role("button", name="Pin current run as baseline").click()
    _wait(lambda: app.workspace.compare.baseline is not None, what="the pin")
    n = len(app.completed)
    row = page.locator("div.mantine-Flex-root").filter(
        has=page.locator("label", has_text="LV1 offset [deg]")).last
    row.locator("input.mantine-NumberInput-input").fill("0")
    _wait(lambda: len(app.completed) > n and not app.worker.busy, what="the run with LV1 = 0")

    def wheel_plot() -> list[str]:
        for labels in page.evaluate(UPLOT_SERIES):
            if any(str(x).startswith("axle 1") for x in labels) and any(
                    "(baseline)" in str(x) for x in labels):
                return labels
        return []

    _wait(lambda: len(wheel_plot()) > 0, what="a wheel-load plot with baseline series")
    labels = wheel_plot()
    cur = [x for x in labels if str(x).startswith("axle") and "(baseline)" not in str(x)]
    base = [x for x in labels if "(baseline)" in str(x)]
    assert len(cur) == 4 and len(base) == 4
    page.get_by_role("tab", name="Key figures").click()
    _wait(lambda: "baseline" in page.locator("body").inner_text(), what="the table with both runs")
    body = page.locator("body").inner_text()
    assert "current" in body and "Baseline: run" in body and "Δ" in body
    _shot(page, "compare_baseline")


def test_ui_browser_views_lv_angle_and_3d_main(env):
    app, page = env
    combo = page.get_by_role("combobox", name="Plot 2")
    combo.click()
    page.get_by_role("option", name="LV lever angle (dead zone shaded)").click()
    _wait(lambda: app.plots.slots[1].group.startswith("LV lever"), what="the picked group")
    page.get_by_role("tab", name="View").click()
    page.get_by_role("combobox", name="Main area").click()
    page.get_by_role("option", name="3-D main, plots beside").click()
    _wait(lambda: app.workspace.layout.value.startswith("3-D"), what="the layout")
    _shot(page, "main_3d")
    page.get_by_role("combobox", name="Main area").click()
    page.get_by_role("option", name="Plots main, 3-D beside").click()
