"""Where numba keeps the compiled kernels: a folder named for a hash of this package's source.

numba keys a cached kernel on the file that defines it only, so a kernel that calls a changed
kernel of another file would otherwise load its old machine code after an edit or an update.
Imported first by :mod:`solver`, before any kernel is compiled.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

KEEP = 3  # newest source versions whose kernels are kept


def _digest() -> str:
    root = Path(__file__).parent
    h = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _bases() -> list[Path]:
    """Candidate parents of the cache folders: ~/.cache/railviz/numba, then the temp folder."""
    out = []
    try:
        out.append(Path.home() / ".cache" / "railviz" / "numba")
    except (RuntimeError, KeyError, OSError):  # no home directory (arbitrary container uid)
        pass
    uid = os.getuid() if hasattr(os, "getuid") else 0
    out.append(Path(tempfile.gettempdir()) / f"railviz-numba-{uid}")
    return out


def _prune(base: Path, here: Path) -> None:
    """Remove all but the KEEP newest cache folders under base (never ``here``); folders that
    vanish or cannot be read meanwhile (another process pruning) are skipped."""
    stamped = []
    try:
        entries = list(base.iterdir())
    except OSError:
        return
    for d in entries:
        try:
            if d != here and d.is_dir():
                stamped.append((d.stat().st_mtime, d))
        except OSError:
            continue
    stamped.sort(reverse=True)
    for _, d in stamped[KEEP - 1:]:
        shutil.rmtree(d, ignore_errors=True)


def use_source_keyed_cache() -> None:
    """Keep numba's compiled kernels in a folder named for a hash of this package's source
    (under ~/.cache/railviz/numba, or the temp folder when the home cannot be written;
    $NUMBA_CACHE_DIR, if set, is used as it is). The KEEP newest folders are kept."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    digest = _digest()
    for base in _bases():
        here = base / digest
        try:
            here.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if not os.access(here, os.W_OK):
            continue
        os.environ["NUMBA_CACHE_DIR"] = str(here)
        if "numba" in sys.modules:  # imported before us: its configuration is already read
            sys.modules["numba"].config.CACHE_DIR = str(here)
        _prune(base, here)
        return


use_source_keyed_cache()
