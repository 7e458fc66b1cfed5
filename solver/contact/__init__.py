"""Wheel-rail contact (DESIGN §4): profiles, tabular contact search, Hertz, Kalker, creep laws.

Usage::

    from solver.contact import standard_pair, wheelset_contact, creepages, creep_force
    table = standard_pair("s1002_uic60_1435")          # cached on disk
    cp = wheelset_contact(table, y=0.002, z=-1e-4, roll=0.0)
    cp.N[0, 0]                                          # left tread normal force [N]

Compiled path: ``contact_kernel(table.arrays, y, z, roll, out)`` with
``out = np.zeros((2, 2, len(OUT_FIELDS)))``; ``creepages`` and ``creep_force_kernel`` are
``numba.njit`` functions callable from compiled code.
"""

from __future__ import annotations

from importlib import resources

from .conicity import GAP_IN_CONTACT, equivalent_conicity, flange_contact_y, patches_in_contact
from .creep import (
    CREEP_LAWS,
    creep_force,
    creep_force_kernel,
    creepages,
    johnson_vermeulen,
    kalker_linear,
    law_code,
    levi_chartet,
    polach,
)
from .hertz import HertzContact, contact_modulus, hertz_constants, hertz_contact, hertz_m_n
from .kalker import kalker_coefficients
from .profiles import Profile, SampledProfile, read_profile, write_csv_profile
from .s1002 import s1002_height, s1002_profile_points
from .table import (
    OUT_FIELDS,
    PATCH_FIELDS,
    ContactArrays,
    ContactPatches,
    ContactTable,
    build_contact_table,
    cache_dir,
    contact_kernel,
    load_contact_table,
    wheelset_contact,
)

__all__ = [
    "CREEP_LAWS",
    "GAP_IN_CONTACT",
    "OUT_FIELDS",
    "PATCH_FIELDS",
    "STANDARD_PAIRS",
    "ContactArrays",
    "ContactPatches",
    "ContactTable",
    "HertzContact",
    "Profile",
    "SampledProfile",
    "build_contact_table",
    "cache_dir",
    "contact_kernel",
    "contact_modulus",
    "creep_force",
    "creep_force_kernel",
    "creepages",
    "equivalent_conicity",
    "flange_contact_y",
    "hertz_constants",
    "hertz_contact",
    "hertz_m_n",
    "johnson_vermeulen",
    "kalker_coefficients",
    "kalker_linear",
    "law_code",
    "levi_chartet",
    "load_contact_table",
    "patches_in_contact",
    "polach",
    "read_profile",
    "s1002_height",
    "s1002_profile_points",
    "s1002_wheel",
    "shipped_profile",
    "standard_pair",
    "uic60_rail",
    "wheelset_contact",
    "write_csv_profile",
]

#: name -> (gauge [m], flange-back distance [m], r0 [m]); profiles S1002 on UIC60 1:40
STANDARD_PAIRS: dict[str, tuple[float, float, float]] = {
    "s1002_uic60_1435": (1.435, 1.360, 0.46),
    "narrow_1067": (1.067, 0.990, 0.43),  # stand-in: same profiles at 1067 mm (profiles/README)
}


def shipped_profile(filename: str, kind: str) -> Profile:
    """A profile shipped in ``solver/contact/profiles/``.

    Parameters
    ----------
    filename : str
        File name inside the package data folder [-].
    kind : str
        ``"wheel"`` or ``"rail"`` [-].
    """
    ref = resources.files(__package__).joinpath("profiles", filename)
    with resources.as_file(ref) as path:
        return read_profile(path, kind)


def s1002_wheel(ds: float = 0.1e-3) -> Profile:
    """The S1002 wheel from its EN 13715 analytic definition, sampled every ``ds`` [m]."""
    s, F = s1002_profile_points(ds)
    return Profile("wheel", s, F, name="S1002 (EN 13715 analytic)",
                   source="S1002, EN 13715 piecewise analytic definition (solver/contact/s1002.py)")


def uic60_rail() -> Profile:
    """The UIC60 rail canted 1:40 of the Manchester benchmark (converted, attribution kept)."""
    return shipped_profile("uic60_mbench_canted_1in40.csv", "rail")


def standard_pair(name: str, **kwargs: float) -> ContactTable:
    """Contact table of a shipped wheel/rail pair (cached on disk).

    Parameters
    ----------
    name : str
        ``"s1002_uic60_1435"`` or ``"narrow_1067"`` (stand-in) [-].
    **kwargs
        Further arguments of :func:`load_contact_table` (E [Pa], nu [-], y_max [m], ...).

    Returns
    -------
    ContactTable
    """
    from ..errors import RailvizError

    if name not in STANDARD_PAIRS:
        raise RailvizError(f"unknown contact pair {name!r} (allowed: {', '.join(STANDARD_PAIRS)})")
    gauge, fb, r0 = STANDARD_PAIRS[name]
    return load_contact_table(s1002_wheel(), uic60_rail(), gauge, fb, r0, 0.0, **kwargs)
