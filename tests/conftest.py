"""Shared fixtures: paths to shipped data and a temporary export folder."""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_tracks"
DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture
def samples() -> Path:
    """Folder of the shipped track and scenario files."""
    return SAMPLES


@pytest.fixture
def run_cli(capsys):
    """Run ``railviz ARGS`` in-process; returns (status, stdout, stderr)."""
    from railviz.cli import main

    def _run(*args: str) -> tuple[int, str, str]:
        status = main([str(a) for a in args])
        out = capsys.readouterr()
        return status, out.out, out.err

    return _run


CHROMIUM = "/usr/bin/chromium"  # Debian's package; never `playwright install`
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


BROWSER_ARGS = [*CHROMIUM_ARGS, "--disable-gpu"]


def field(page, label: str):
    """A text field of the web app by its label (viser's text inputs are not tied to their
    label element)."""
    row = page.locator("div.mantine-Flex-root").filter(has=page.locator("label", has_text=label))
    return row.last.locator("input").first


@contextlib.contextmanager
def app_page(app, width: int = 1280, height: int = 900, downloads: bool = False,
             timeout: float = 20.0):
    """One Chromium page (own profile) on the in-process ``app``, loaded and past its first run;
    yields (page, tab session, errors the page raised) and closes browser and profile after."""
    need_browser("browser tests")
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="railviz-chromium-")
    pw = sync_playwright().start()
    try:
        ctx = pw.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=BROWSER_ARGS,
            viewport={"width": width, "height": height}, accept_downloads=downloads)
        try:
            page = ctx.new_page()
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(app.url)
            field(page, "Curve radius [m]").wait_for(timeout=30000)
            tab = app.wait_for_tab(30.0)  # this page's session: app.controls, app.worker ...
            assert tab.worker.wait_idle(timeout)
            wait_until(lambda: "max Y/Q" in page.locator("body").inner_text(), timeout,
                       "the first run on the page")
            yield page, tab, errors
        finally:
            ctx.close()
    finally:
        pw.stop()
        shutil.rmtree(profile, ignore_errors=True)


def wait_until(cond, timeout: float = 10.0, what: object = "condition") -> None:
    """Poll ``cond()`` every 50 ms until it is true; fail naming ``what`` (or its result)."""
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what() if callable(what) else what}")


def need_browser(purpose: str) -> None:
    """Skip (or, with RAILVIZ_REQUIRE_BROWSER=1 as in CI, fail) when Chromium or Playwright is
    missing; ``purpose`` starts the message."""
    import os

    missing = []
    if not Path(CHROMIUM).is_file():
        missing.append(f"{CHROMIUM} (apt-get install -y chromium)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("the playwright package")
    if missing:
        msg = f"{purpose} needs " + " and ".join(missing)
        if os.environ.get("RAILVIZ_REQUIRE_BROWSER") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
