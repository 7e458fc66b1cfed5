"""Where numba keeps the compiled kernels: a folder named for a hash of this package's source.

numba keys a cached kernel on the file that defines it only, so a kernel that calls a changed
kernel of another file would otherwise load its old machine code after an edit or an update.
Imported first by :mod:`solver`, before any kernel is compiled.
"""

from __future__ import annotations


def use_source_keyed_cache() -> None:
    """Keep numba's compiled kernels in a folder named for a hash of this package's source
    (~/.cache/railviz/numba/HASH, or $NUMBA_CACHE_DIR if set): numba keys a cached kernel on
    the file that defines it only, so a kernel calling a changed kernel of another file would
    otherwise load its old machine code. The three newest folders are kept."""
    import hashlib
    import os
    import shutil
    import sys
    from pathlib import Path

    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    root = Path(__file__).parent
    h = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    base = Path.home() / ".cache" / "railviz" / "numba"
    here = base / h.hexdigest()[:16]
    try:
        here.mkdir(parents=True, exist_ok=True)
        old = sorted((d for d in base.iterdir() if d.is_dir() and d != here),
                     key=lambda d: d.stat().st_mtime, reverse=True)
        for d in old[2:]:
            shutil.rmtree(d, ignore_errors=True)
    except OSError:  # read-only home: numba falls back to __pycache__ (or no cache)
        return
    os.environ["NUMBA_CACHE_DIR"] = str(here)
    if "numba" in sys.modules:  # imported before us: its configuration is already read
        sys.modules["numba"].config.CACHE_DIR = str(here)



use_source_keyed_cache()
