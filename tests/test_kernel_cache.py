"""Compiled kernels are cached per version of the solver's source: an edit anywhere in the
package (say a kernel that others call) gives a new cache folder, so no stale machine code
is loaded; the same source finds its folder again."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import solver

CODE = "import os, solver; print(os.environ['NUMBA_CACHE_DIR'])"


def _cache_folder_with_home(home: Path) -> Path:
    return _cache_folder(Path(solver.__file__).parent.parent, home)


def _cache_folder(pkg_parent: Path, home: Path) -> Path:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(HOME=str(home), PYTHONPATH=str(pkg_parent))
    out = subprocess.run([sys.executable, "-c", CODE], env=env, capture_output=True, text=True,
                         check=True, cwd=pkg_parent)
    return Path(out.stdout.strip())


def test_kernel_cache_folder_follows_the_source(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(Path(solver.__file__).parent, src / "solver",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nb[ic]"))
    home = tmp_path / "home"
    first = _cache_folder(src, home)
    assert first.is_dir() and first.parent == home / ".cache" / "railviz" / "numba"
    assert _cache_folder(src, home) == first
    kernel = src / "solver" / "vehicle" / "quasistatic.py"
    kernel.write_text(kernel.read_text() + "\n# edited\n")
    second = _cache_folder(src, home)
    assert second != first and second.is_dir() and first.is_dir()


def test_kernel_cache_without_a_writable_home_goes_to_the_temp_folder(tmp_path, monkeypatch):
    import tempfile

    from solver import kernel_cache

    folder = _cache_folder_with_home(Path("/proc/1"))  # a home nobody can write
    assert folder.parent == Path(tempfile.gettempdir()) / f"railviz-numba-{os.getuid()}"

    def no_home():
        raise RuntimeError("Could not determine home directory.")

    monkeypatch.setattr(kernel_cache.Path, "home", staticmethod(no_home))
    assert kernel_cache._bases() == [Path(tempfile.gettempdir()) / f"railviz-numba-{os.getuid()}"]


def test_kernel_cache_keeps_the_newest_folders_and_skips_vanished_ones(tmp_path):
    from solver import kernel_cache

    base = tmp_path / "numba"
    here = base / "current"
    here.mkdir(parents=True)
    for i in range(6):
        d = base / f"old{i}"
        d.mkdir()
        os.utime(d, (1000.0 + i, 1000.0 + i))
    kernel_cache._prune(base, here)
    assert sorted(p.name for p in base.iterdir()) == ["current", "old4", "old5"]
    kernel_cache._prune(tmp_path / "missing", here)  # nothing to read: no error
