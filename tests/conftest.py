"""Shared fixtures: paths to shipped data and a temporary export folder."""

from __future__ import annotations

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
