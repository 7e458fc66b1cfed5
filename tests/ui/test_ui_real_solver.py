"""The web app with the real co-simulation (no browser): the default scenario runs and shows."""

from __future__ import annotations

import numpy as np
import pytest

from railviz.app import RailvizApp
from solver import simulate


def test_app_runs_the_real_solver_on_the_default_single_curve():
    with RailvizApp(simulate, port=0, light=True, run_on_start=False, per_tab=False) as app:
        assert app.run_now()
        app.worker.wait_idle(120.0)
        sol = app.solution
        assert sol is not None and sol.complete
        # the paper's curve: 105 mm cant at 10 km/h is cant excess, the inner (left) wheels of
        # axle 3 carry more than the outer ones inside the curve
        s = sol["s"]
        m = (s > 158.0) & (s < 242.0)
        assert np.mean(sol["wheel3l.q"][m] - sol["wheel3r.q"][m]) > 0
        assert "max_yq" in app.last_figures and app.completed


def test_fig8_preset_pair_with_the_real_solver_pins_the_run_without_offsets():
    import math

    from conftest import wait_until

    from railviz.app.compare import PRESETS

    title = next(t for t in PRESETS if t.startswith("Fig. 8"))
    with RailvizApp(simulate, port=0, light=True, run_on_start=False, per_tab=False) as app:
        ws = app.workspace
        assert ws.start_preset(title)
        wait_until(lambda: len(app.completed) >= 2 and not app.worker.busy, 240, "both runs")
        runs = app.worker.runs
        assert [r.status for r in runs] == ["complete", "complete"], [r.message for r in runs]
        assert runs[0].scenario.lv_offset == (0.0, 0.0, 0.0, 0.0)  # the baseline runs first
        assert runs[1].scenario.lv_offset == tuple(math.radians(x) for x in (1.0, -1.0, -1.0, 1.0))
        figures, base, label = ws.compare.baseline
        cur = app.solution
        assert cur.complete and base.complete and base is not cur
        assert "run 1" in label and "no LV offsets" in label  # the other run is the baseline
        assert ws.compare.awaiting is None and app.record is not None
        # the offsets change the wheel-load imbalance left after the curve (here they reverse
        # it on every axle): the two runs are really different
        kf_cur, kf_base = app.last_figures["final_unbalance"], figures["final_unbalance"]
        assert set(kf_cur) == set(kf_base) == {"1", "2", "3", "4"}
        assert all(abs(kf_cur[a] - kf_base[a]) > 0.02 for a in kf_cur), (kf_cur, kf_base)
        table = ws.table.content
        assert "Baseline: run 1" in table and "| current | baseline | Δ |" in table
        labels = [str(s["label"]) for s in app.plots.slots[0].handle.series]
        assert sum("(baseline)" in x for x in labels) == 4  # dashed beside the current run
        assert app.errors == [] and app.worker.errors == []


def test_real_wheel_lift_is_said_in_plain_words_and_the_partial_run_stays_marked():
    with RailvizApp(simulate, port=0, light=True, run_on_start=False, per_tab=False) as app:
        app.controls.speed.value = 97.0  # under the app's quasi-static limit (99 km/h), yet
        assert app.run_now()  # the suspended vehicle lifts its inner wheels in the curve
        assert app.worker.wait_idle(120.0)
        run = app.worker.runs[-1]
        sol = app.solution
        assert run.status == "failed" and sol is not None and not sol.complete and len(sol) > 1
        s_end = float(sol["s"][-1])
        assert 100.0 < s_end < 260.0  # in the curve (transition from 150 m)
        msg = app.messages[-1]
        assert msg.startswith(f"Wheel lift at s = {s_end:.1f} m"), msg  # what, and where
        assert "left wheel of axle 1" in msg and "overturn" in msg
        assert "wheel1l" not in msg and "/" not in msg and "DESIGN" not in msg
        assert "failed" in app.controls.status.content
        assert "(partial)" in app.controls.run_name.content
        assert app.workspace.table.content.startswith("**PARTIAL RESULT**")
        assert all("PARTIAL" in h.title for h in app.plots.handles)  # the plots say it too
        assert app.controls.scrub.max == pytest.approx(s_end, abs=0.2)
        assert app.errors == [] and app.worker.errors == []
