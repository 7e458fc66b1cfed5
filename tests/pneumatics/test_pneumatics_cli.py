"""Every ``railviz airspring`` study runs with small settings and writes its figure + curves."""

from __future__ import annotations

import json

import pandas as pd
import pytest

FILES = {"validate": ["validate_step.png", "validate_step.csv"], "bode": ["bode.png", "bode.csv"],
         "loops": ["loops.png", "loops.csv"], "tank": ["tank.png", "tank.csv"],
         "active": ["active.png", "active.csv"]}


@pytest.mark.parametrize("study", list(FILES))
def test_airspring_study_writes_png_and_csv(run_cli, tmp_path, study):
    status, out, err = run_cli("airspring", study, "--quick", "--json", "--out", tmp_path)
    assert status == 0, err
    obj = json.loads(out)
    for name in FILES[study]:
        p = tmp_path / name
        assert p.is_file() and p.stat().st_size > 1000, name
    assert pd.read_csv(tmp_path / FILES[study][1]).shape[0] > 10
    assert not list(tmp_path.glob("*.tmp"))
    if study == "validate":
        # seed README numbers, and one step entry per conductance of thesis Figs 38-39
        assert obj["K_V1"] == pytest.approx(35490, rel=1e-3)
        assert obj["K_A"] == pytest.approx(18760, rel=1e-3)
        assert obj["K_V12"] == pytest.approx(7060, rel=1e-3)
        assert obj["f_spring_hz"] == pytest.approx(2.196, rel=5e-3)
        assert obj["f_spring_reservoir_hz"] == pytest.approx(1.515, rel=5e-3)
        assert [s["C"] for s in obj["step"]] == [0.5e-9, 5e-9, 10e-9, 20e-9]
        assert set(obj["step"][0]) >= {"C", "peak_m", "overshoot", "settling_2pct_s"}
        # more conductance, lower first peak (thesis section 4.1)
        peaks = [s["peak_m"] for s in obj["step"]]
        assert peaks == sorted(peaks, reverse=True)
    if study == "tank":
        d = obj["delays"][0]
        assert (d["tank"], d["pressure_bar"], d["volume_l"]) == (1, 13.79, 1.89)
        assert d["delay_s"] == pytest.approx(1.8, rel=0.03)  # thesis Table 4
        assert len(obj["compressor_delays"]) == 6
    if study == "loops":
        e = obj["loop_energy_J"]
        # a closed adiabatic spring is reversible; an open orifice dissipates, more when wider
        assert abs(e["closed valve"]) < 1e-6
        assert 0 < e["1 mm orifice"] < e["2 mm orifice"]
    if study == "active":
        assert obj["pid_flow"]["peak_m"] < obj["passive"]["peak_m"]


def test_airspring_bad_out_folder_is_a_clean_error(run_cli, tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    status, out, err = run_cli("airspring", "bode", "--quick", "--out", f)
    assert status == 2 and "not a folder" in err and "Traceback" not in err


def test_airspring_bad_spring_file_is_a_clean_error(run_cli, tmp_path):
    bad = tmp_path / "s.toml"
    bad.write_text("[spring]\nh_0 = 0.165\n")
    status, out, err = run_cli("airspring", "validate", "--quick", "--spring", bad, "--out",
                               tmp_path)
    assert status == 2 and "s.toml" in err and "missing" in err
