"""Benchmark: time from a value change in the web app to updated plots (DESIGN §11: <= 1.5 s).

Run: ``.venv/bin/python tests/ui/bench_ui_value_change.py [--fake] [--browser]``. Prints only.

- server side (always): :func:`railviz.app.bench_value_change` - from the input change (the
  0.25 s debounce included) to the finished run's plots and key figures handed to viser;
- ``--browser``: end to end in headless Chromium - from typing a new speed into the page to the
  new key figures being visible in the page.

The solver is :func:`solver.simulate`; while it is not available (or with ``--fake``) the fake of
``tests/ui/fake_solver.py`` is used, and the figures then measure the app alone.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fake_solver import FakeSolver  # noqa: E402

from railviz.app import DEFAULT_SCENARIO, RailvizApp, bench_value_change  # noqa: E402
from solver import RailvizError, load_scenario, simulate  # noqa: E402


def pick_solver(force_fake: bool):
    if not force_fake:
        try:
            simulate(load_scenario(DEFAULT_SCENARIO))
            return simulate, "solver.simulate"
        except RailvizError as err:
            print(f"solver.simulate not usable ({err}); using the fake solver")
    return FakeSolver(run_time=0.3), "fake solver (0.3 s per run)"


def browser_times(sim, repeats: int) -> list[float]:
    from playwright.sync_api import sync_playwright

    args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    out = []
    with RailvizApp(sim, port=0, light=True, export_dir=tempfile.mkdtemp()) as app, \
            sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(tempfile.mkdtemp(), executable_path="/usr/bin/chromium",
                                                   headless=True, args=args)
        page = ctx.new_page()
        page.goto(app.url)
        page.get_by_label("Curve radius [m]").wait_for(timeout=30000)
        app.worker.wait_idle(60)
        row = page.locator("div.mantine-Flex-root").filter(
            has=page.locator("label", has_text="Speed [km/h]")).last
        box = row.locator("input.mantine-NumberInput-input")
        for k in range(repeats):
            before = page.locator("body").inner_text()
            before = before[before.index("max Y/Q"):before.index("steps,")]
            t0 = time.perf_counter()
            box.fill(str(12 + k))
            while True:
                txt = page.locator("body").inner_text()
                if "max Y/Q" in txt and txt[txt.index("max Y/Q"):txt.index("steps,")] != before:
                    break
                time.sleep(0.01)
            out.append(time.perf_counter() - t0)
        ctx.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fake", action="store_true", help="use the fake solver")
    ap.add_argument("--browser", action="store_true", help="also measure end to end in Chromium")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    sim, name = pick_solver(a.fake)
    t = bench_value_change(sim, repeats=a.repeats)
    print(f"value change -> updated plots, server side, {name}: "
          + ", ".join(f"{x:.2f} s" for x in t) + "  (budget 1.5 s)")
    if a.browser:
        tb = browser_times(sim, a.repeats)
        print(f"value change -> new key figures visible in Chromium (software GL), {name}: "
              + ", ".join(f"{x:.2f} s" for x in tb) + "  (budget 1.5 s)")


if __name__ == "__main__":
    main()
