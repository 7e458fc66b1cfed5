"""The dependency rules of DESIGN §2, checked on the source text and by ruff."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

from conftest import ROOT

BANNED = re.compile(r"^\s*(import|from)\s+(railviz|viser|rerun|pyarrow|matplotlib)\b", re.M)


def test_solver_never_imports_ui_or_file_format_libraries():
    offenders = [
        str(p.relative_to(ROOT))
        for p in (ROOT / "solver").rglob("*.py")
        if BANNED.search(p.read_text(encoding="utf-8"))
    ]
    assert offenders == []


def test_importing_solver_loads_no_ui_module():
    code = (
        "import sys, solver; bad=[m for m in ('viser','rerun','pyarrow','matplotlib','railviz')"
        " if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


def test_ruff_is_clean():
    ruff = shutil.which("ruff") or str(ROOT / ".venv" / "bin" / "ruff")
    res = subprocess.run(
        [ruff, "check", "solver", "railviz", "tests", "sample_tracks"],
        capture_output=True, text=True, cwd=ROOT,
    )
    assert res.returncode == 0, res.stdout + res.stderr
