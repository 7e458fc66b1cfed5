"""Every shipped scenario runs end to end through ``railviz run`` (PyBaMM test_scripts pattern)."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest
from conftest import SAMPLES

SCENARIOS = sorted(p.name for p in SAMPLES.glob("*.toml") if not p.name.startswith("sweep_"))
FIXED = ["t", "s", "carbody.y", "carbody.roll", "bogie1.yaw", "wheelset1.y", "wheelset1.yaw",
         "wheel1l.q", "wheel1l.y", "wheel1l.yq", "spring3.p_a", "spring3.p_b", "spring3.d_a",
         "lv2.theta", "lv2.mdot", "orifice2.mdot", "dpv1.mdot"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_shipped_scenario_runs_and_writes_its_outputs(name, run_cli, tmp_path):
    extra = ["--set", "scenario.s_end=2500"] if name.startswith("long_route") else []
    out = tmp_path / "run"
    status, stdout, err = run_cli("run", SAMPLES / name, "--out", out, "--quiet", *extra)
    assert status == 0, err + stdout
    files = sorted(p.name for p in out.iterdir())
    assert "solution.parquet" in files and "summary.json" in files
    assert any(f.endswith(".png") for f in files)
    cols = pq.read_schema(out / "solution.parquet").names
    assert set(FIXED) <= set(cols)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["rows"] > 10


def test_run_refuses_a_bad_override_with_the_key_named(run_cli, tmp_path):
    status, _, err = run_cli("run", SAMPLES / "single_curve_r160.toml", "--out", tmp_path / "x",
                             "--set", "lv.offset_deg=[1, 2]")
    assert status == 2 and "lv.offset_deg" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()
