"""Every run is a record: the saved bundle's scenario file reproduces the run with railviz run,
from the bundle folder or from any other working folder."""

from __future__ import annotations

import json
import os
import tomllib
import zipfile
from io import BytesIO

import pyarrow.parquet as pq

from railviz.app import RailvizApp
from solver import simulate


def test_ui_saved_bundle_reruns_bitwise_with_railviz_run(tmp_path, run_cli):
    with RailvizApp(simulate, port=0, light=True, run_on_start=False, per_tab=False,
                    export_dir=tmp_path / "exports") as app:
        app.controls.radius.value = "300"
        assert app.run_now()
        assert app.worker.wait_idle(180.0)
        assert app.solution is not None and app.solution.complete
        assert "R 300 m" in app.controls.run_name.content  # the run's name says what was edited
        paths = app.save()
        data = app.last_zip
    names = {p.name for p in paths}
    assert {"scenario.toml", "solution.parquet", "summary.json", "recording.rrd"} <= names
    assert any(n.endswith(".png") for n in names)
    z = zipfile.ZipFile(BytesIO(data))
    folder = tmp_path / "unzipped"
    z.extractall(folder)
    (bundle,) = list(folder.iterdir())
    sc = tomllib.loads((bundle / "scenario.toml").read_text())
    assert sc["track"]["elements"][2]["radius"] == 300.0
    again = {}
    cwd = os.getcwd()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    try:  # railviz run in the bundle folder, as its header says, and from any other folder
        for where, path in (("inside", "scenario.toml"), ("outside", str(bundle / "scenario.toml")),
                            ("relative", os.path.relpath(bundle / "scenario.toml", elsewhere))):
            os.chdir(bundle if where == "inside" else elsewhere)
            status, _, _ = run_cli("run", path, "--out", str(tmp_path / where),
                                   "--no-zero-offset", "--no-figures", "--quiet")
            assert status == 0
            again[where] = (tmp_path / where / "solution.parquet").read_bytes()
    finally:
        os.chdir(cwd)
    saved = (bundle / "solution.parquet").read_bytes()
    assert all(b == saved for b in again.values()), [k for k, b in again.items() if b != saved]
    meta = json.loads(pq.read_schema(bundle / "solution.parquet").metadata[b"railviz.meta"])
    assert meta["scenario_file"] == "scenario.toml"  # the file's name, never a path
