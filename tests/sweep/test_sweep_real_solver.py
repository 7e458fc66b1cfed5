"""The shipped sweep with the real co-simulation as runner, on a LocalCluster (two runs)."""

from __future__ import annotations

import pandas as pd
from conftest import SAMPLES


def test_shipped_sweep_runs_the_real_solver(run_cli, tmp_path):
    status, out, err = run_cli("sweep", SAMPLES / "sweep_lv_random.toml", "--limit", "2",
                               "--workers", "1", "--out", tmp_path / "sw", "--no-progress")
    assert status == 0, err + out
    df = pd.read_parquet(tmp_path / "sw" / "results.parquet")
    assert len(df) == 2 and set(df["outcome"]) == {"ok"}, df[["outcome", "error"]]
    assert (tmp_path / "sw" / "summary.png").is_file()
