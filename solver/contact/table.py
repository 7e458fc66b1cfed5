"""Contact table of a wheelset on a track: from the disk cache, or built and cached.

The contact table is split by what happens when:

* :mod:`solver.contact.search` builds it once per wheel/rail pair (rigid contact search, branch
  following, patch search and continuation, Hertz and Kalker per grid point; its docstring has
  the Method): :func:`build_contact_table`;
* :mod:`solver.contact.lookup` holds its data classes and evaluates it at run time (frames,
  signs and the run-time formulas in its docstring): :class:`ContactTable`,
  :class:`ContactArrays`, :class:`ContactPatches`, the compiled :func:`contact_kernel` and
  :func:`wheelset_contact`;
* this module keeps it on disk: :func:`cache_dir`, :func:`load_contact_table` (cache key: a hash
  of :data:`CODE_VERSION`, the profiles' point data and all set-up numbers).

The public names of all three are importable from here (this module's ``__all__`` lists them) and
from :mod:`solver.contact`.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .lookup import (
    G_ABSENT,
    OUT_FIELDS,
    PATCH_FIELDS,
    ContactArrays,
    ContactPatches,
    ContactTable,
    contact_core,
    contact_kernel,
    wheelset_contact,
)
from .profiles import Profile, read_profile
from .search import CODE_VERSION, _hash_inputs, build_contact_table

__all__ = [
    "CODE_VERSION",
    "G_ABSENT",
    "OUT_FIELDS",
    "PATCH_FIELDS",
    "ContactArrays",
    "ContactPatches",
    "ContactTable",
    "build_contact_table",
    "cache_dir",
    "contact_core",
    "contact_kernel",
    "load_contact_table",
    "wheelset_contact",
]

def cache_dir() -> Path:
    """Folder of the contact-table cache: $RAILVIZ_CACHE_DIR, else ~/.cache/railviz/contact."""
    env = os.environ.get("RAILVIZ_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "railviz" / "contact"


def _save(table: ContactTable, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {"y": table.y, "z_rigid": table.z_rigid, "phi_rigid": table.phi_rigid}
    arrays.update({"patch_" + k: v for k, v in table.patch.items()})
    meta = {k: v for k, v in table.meta.items() if not k.startswith("_")}
    header = dict(r0=table.r0, gauge=table.gauge, flange_back=table.flange_back, E=table.E,
                  nu=table.nu, key=table.key, meta=meta)
    arrays["header"] = np.array(json.dumps(header))
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)


def _load(path: Path) -> ContactTable | None:
    try:
        with np.load(path, allow_pickle=False) as d:
            header = json.loads(str(d["header"]))
            patch = {k[6:]: d[k] for k in d.files if k.startswith("patch_")}
            return ContactTable(y=d["y"], z_rigid=d["z_rigid"], phi_rigid=d["phi_rigid"],
                                patch=patch, r0=header["r0"], gauge=header["gauge"],
                                flange_back=header["flange_back"], E=header["E"],
                                nu=header["nu"], key=header["key"], meta=header["meta"])
    except (OSError, ValueError, KeyError):
        return None


def load_contact_table(wheel: Profile | str | Path, rail: Profile | str | Path, gauge: float,
                       flange_back: float,
                       r0: float, rail_cant: float = 0.0, *, use_cache: bool = True,
                       **kwargs: float) -> ContactTable:
    """Contact table of a wheel/rail pair, from the disk cache or computed and cached.

    Parameters
    ----------
    wheel, rail : Profile or path
        Wheel and rail profiles, or their files (``.prw``/``.prr``/``.csv``).
    gauge : float
        Track gauge [m].
    flange_back : float
        Flange-back distance [m].
    r0 : float
        Nominal rolling radius [m].
    rail_cant : float
        Inclination applied to the rail profile [-] (0: as drawn).
    use_cache : bool
        Read and write the cache in :func:`cache_dir` [-].
    **kwargs
        Further arguments of :func:`build_contact_table` (y_max [m], dy [m], back_to_tape [m],
        gauge_depth [m], E [Pa], nu [-], ds [m]).

    Returns
    -------
    ContactTable
    """
    if isinstance(wheel, str | Path):
        wheel = read_profile(wheel, "wheel")
    if isinstance(rail, str | Path):
        rail = read_profile(rail, "rail")
    defaults = dict(y_max=0.012, dy=0.05e-3, back_to_tape=0.070, gauge_depth=0.014, E=2.1e11,
                    nu=0.28, ds=0.02e-3)
    unknown = set(kwargs) - set(defaults)
    if unknown:
        raise TypeError(f"unknown argument(s) {sorted(unknown)}")
    defaults.update(kwargs)
    numbers = dict(gauge=gauge, flange_back=flange_back, r0=r0, rail_cant=rail_cant, **defaults)
    key = _hash_inputs(wheel, rail, numbers)
    path = cache_dir() / f"contact-{key}.npz"
    if use_cache and path.exists():
        table = _load(path)
        if table is not None and table.key == key:
            return table
    table = build_contact_table(wheel, rail, gauge, flange_back, r0, rail_cant, **defaults)
    if use_cache:
        try:
            _save(table, path)
        except OSError:
            pass  # a read-only cache folder only costs the recomputation next time
    return table
