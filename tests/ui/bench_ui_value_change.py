"""Benchmark: time from a value change in the web app to updated plots (budget 0.5 s).

Run: ``.venv/bin/python tests/ui/bench_ui_value_change.py [--fake] [--browser] [--rig]
[--route-lag]``. Prints only.

- server side (always): :func:`railviz.app.bench_value_change` - from the input change to the
  finished run's plots and key figures handed to viser (single curve);
- ``--browser``: end to end in headless Chromium - from typing a new value into the page (the
  speed slider's box on the single curve; with ``--rig`` the lateral force of the rig form,
  then Enter) to the new key figures being visible in the page, split into: Playwright typing
  it, browser to app
  (viser's 50 ms send throttle and the websocket), the app's checks (validation, scenario
  file), waiting for the solver thread (debounce), the solver itself, the app drawing the
  result (key figures, plots, 3-D) and the page showing it;
- ``--route-lag``: the 20 km route in Chromium: how long the page's main thread is blocked
  (largest gap of a 50 ms timer in the page) while the run goes, and the app's live redraws,
  with plots and 3-D redrawn at most every 0.5 s (the app's default) and every 0.1 s (as it was).

The solver is :func:`solver.simulate`; while it is not available (or with ``--fake``) the fake of
``tests/ui/fake_solver.py`` is used, and the figures then measure the app alone.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fake_solver import FakeSolver  # noqa: E402

from railviz.app import DEFAULT_SCENARIO, RailvizApp, bench_value_change  # noqa: E402
from solver import RailvizError, load_scenario, simulate  # noqa: E402

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
LAG_MONITOR = """() => { window.__lag = {max: 0, last: performance.now(), gaps: []};
  window.__lagTimer = setInterval(() => { const now = performance.now();
    const gap = now - window.__lag.last; window.__lag.last = now;
    if (gap > window.__lag.max) window.__lag.max = gap; window.__lag.gaps.push(gap); }, 50); }"""


def pick_solver(force_fake: bool) -> tuple[Any, str]:
    if not force_fake:
        try:
            simulate(load_scenario(DEFAULT_SCENARIO))
            return simulate, "solver.simulate"
        except RailvizError as err:
            print(f"solver.simulate not usable ({err}); using the fake solver")
    return FakeSolver(run_time=0.3), "fake solver (0.3 s per run)"


def _browser(p: Any) -> Any:
    return p.chromium.launch_persistent_context(tempfile.mkdtemp(), executable_path="/usr/bin/chromium",
                                                headless=True, args=ARGS,
                                                viewport={"width": 1400, "height": 1000})


def _row(page: Any, label: str) -> Any:
    return page.locator("div.mantine-Flex-root").filter(has=page.locator("label", has_text=label)).last


def _figures(page: Any) -> str:
    txt = page.locator("body").inner_text()
    if "steps," not in txt or "solved in" not in txt:
        return ""
    start = txt.index("max Y/Q") if "max Y/Q" in txt else max(txt.index("steps,") - 400, 0)
    return txt[start:txt.index("steps,")]


def browser_times(sim: Any, repeats: int, rig: bool, live: bool = True) -> list[dict[str, float]]:
    """Per change: the total and its parts [s] (see the module docstring); ``live=False``: no
    plot or 3-D redraws while a run goes (only its result is drawn)."""
    from playwright.sync_api import sync_playwright

    out = []
    with RailvizApp(sim, port=0, light=True, export_dir=tempfile.mkdtemp()) as app, \
            sync_playwright() as p:
        ctx = _browser(p)
        page = ctx.new_page()
        page.goto(app.url)
        _row(page, "Curve radius [m]").locator("input").first.wait_for(timeout=30000)
        s = app.wait_for_tab(30.0)
        s.worker.wait_idle(120)
        if not live:
            s.ui_interval = s.scene_interval = float("inf")
        if rig:
            page.get_by_role("combobox", name="Scenario").click()
            page.get_by_role("option", name="stationary_rig", exact=True).click()
            time.sleep(1.0)
            s.worker.wait_idle(120)
            box = _row(page, "Lateral force [kN]").locator("input").first
        else:
            box = _row(page, "Speed [km/h]").locator("input.mantine-NumberInput-input")
        while not _figures(page):
            time.sleep(0.05)
        for k in range(repeats + 1):  # the first change warms the page up: not counted
            time.sleep(1.5)  # the page idle again (its last 3-D frame drawn), as after reading
            before, n = _figures(page), len(s.completed)
            t0 = time.perf_counter()
            box.fill(str((15 + k) if rig else (12 + k)))
            if rig:
                box.press("Enter")
            t_typed = time.perf_counter()
            while _figures(page) == before or len(s.completed) <= n:
                time.sleep(0.005)
            t_seen = time.perf_counter()
            run_id, t_submit, t_plots = s.completed[-1]
            run = s.worker.runs[run_id - 1]
            t_req = s._records.get(run_id, {}).get("t_request", t_submit)
            if k == 0:
                continue
            out.append({"total": t_seen - t0, "typing": t_typed - t0, "to app": t_req - t_typed,
                        "checks": t_submit - t_req,
                        "wait": run.t_start - t_submit, "solver": run.t_end - run.t_start,
                        "draw": t_plots - run.t_end, "page": t_seen - t_plots})
        ctx.close()
    return out


def route_lag(sim: Any, interval: float) -> dict[str, float]:
    """The 20 km route in Chromium with live redraws at most every ``interval`` seconds."""
    from playwright.sync_api import sync_playwright

    with RailvizApp(sim, port=0, light=True, export_dir=tempfile.mkdtemp(), ui_interval=interval,
                    run_on_start=False) as app, sync_playwright() as p:
        ctx = _browser(p)
        page = ctx.new_page()
        page.goto(app.url)
        _row(page, "Curve radius [m]").locator("input").first.wait_for(timeout=30000)
        s = app.wait_for_tab(30.0)
        s.ui_interval = s.scene_interval = interval  # plots and 3-D alike (light mode: 0.5, 1 s)
        page.get_by_role("combobox", name="Scenario").click()
        page.get_by_role("option", name="long_route_20km", exact=True).click()
        while not s.worker.busy:
            time.sleep(0.01)
        page.evaluate(LAG_MONITOR)
        t0 = time.perf_counter()
        s.worker.wait_idle(600)
        t_run = time.perf_counter() - t0
        time.sleep(1.0)
        lag = page.evaluate("() => { clearInterval(window.__lagTimer); return window.__lag; }")
        gaps = sorted(lag["gaps"])
        ctx.close()
        run = s.worker.runs[-1]
    blocked = sum(g - 50.0 for g in gaps if g > 100.0) / 1e3
    return {"run_s": t_run, "solver_s": run.t_end - run.t_start, "redraws": len(s.live_redraws),
            "redraw_s": sum(s.live_redraws), "page_max_gap_s": lag["max"] / 1e3,
            "page_p95_gap_s": gaps[int(0.95 * (len(gaps) - 1))] / 1e3 if gaps else 0.0,
            "page_blocked_s": blocked}


def _fmt_parts(rows: list[dict[str, float]]) -> str:
    keys = ("total", "typing", "to app", "checks", "wait", "solver", "draw", "page")
    med = {k: statistics.median(r[k] for r in rows) for k in keys}
    return ", ".join(f"{k} {med[k]:.3f} s" for k in keys)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--fake", action="store_true", help="use the fake solver")
    ap.add_argument("--browser", action="store_true", help="also measure end to end in Chromium")
    ap.add_argument("--rig", action="store_true", help="with --browser: the rig form, not the curve")
    ap.add_argument("--route-lag", action="store_true", help="page lag during the 20 km route")
    ap.add_argument("--no-live", action="store_true",
                    help="with --browser: no live redraws while a run goes")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--verbose", action="store_true", help="print the split of every change")
    a = ap.parse_args()
    sim, name = pick_solver(a.fake)
    if not a.route_lag:
        t = bench_value_change(sim, repeats=a.repeats)
        print(f"value change -> updated plots, server side, {name}: "
              + ", ".join(f"{x:.2f} s" for x in t) + "  (budget 0.5 s)")
    if a.browser:
        rows = browser_times(sim, a.repeats, a.rig, live=not a.no_live)
        what = "rig lateral force + Enter" if a.rig else "single-curve speed"
        print(f"{what} -> new key figures visible in Chromium (software GL), {name}: "
              + ", ".join(f"{r['total']:.2f} s" for r in rows) + "  (budget 0.5 s)")
        print(f"  median split: {_fmt_parts(rows)}")
        if a.verbose:
            for r in rows:
                print("   ", ", ".join(f"{k} {v:.3f}" for k, v in r.items()))
    if a.route_lag:
        for interval in (0.5, 0.1):
            r = route_lag(sim, interval)
            print(f"20 km route, live redraws at most every {interval:g} s, {name}: "
                  + ", ".join(f"{k} {v:.2f}" if isinstance(v, float) else f"{k} {v}"
                              for k, v in r.items()))


if __name__ == "__main__":
    main()
