"""Wheel-rail contact: profiles, tabular contact search, Hertz, Kalker, creep laws.
Bottom layer: imports only solver.errors and solver.datafile (never vehicle, cosim or railviz).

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

from .arc_profiles import ARC_RAIL, ARC_WHEEL, arc_rail_points, arc_wheel_points
from .conicity import (
    GAMMA_FLANK,
    GAP_IN_CONTACT,
    contact_point_spacing,
    equivalent_conicity,
    flange_contact_y,
    patches_in_contact,
    second_patch_y,
)
from .creep import (
    CREEP_LAWS,
    creep_force,
    creep_force_kernel,
    creepages,
    creepages_cs,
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
    contact_core,
    contact_kernel,
    load_contact_table,
    wheelset_contact,
)

__all__ = [
    "ARC_RAIL",
    "ARC_WHEEL",
    "CREEP_LAWS",
    "GAMMA_FLANK",
    "GAP_IN_CONTACT",
    "OUT_FIELDS",
    "PATCH_FIELDS",
    "STANDARD_PAIRS",
    "ContactArrays",
    "ContactPatches",
    "ContactTable",
    "HertzContact",
    "PAIR_DEFINITIONS",
    "Profile",
    "SampledProfile",
    "arc_rail_points",
    "arc_tread_wheel",
    "arc_wheel_points",
    "build_contact_table",
    "cache_dir",
    "contact_core",
    "contact_kernel",
    "contact_modulus",
    "contact_point_spacing",
    "creep_force",
    "creep_force_kernel",
    "creepages",
    "creepages_cs",
    "equivalent_conicity",
    "flange_contact_y",
    "hertz_constants",
    "hertz_contact",
    "hertz_m_n",
    "jis60_class_rail",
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
    "second_patch_y",
    "shipped_profile",
    "standard_pair",
    "uic60_rail",
    "wheelset_contact",
    "write_csv_profile",
]

#: name -> (gauge [m], flange-back distance [m], r0 [m]); profiles in PAIR_DEFINITIONS
STANDARD_PAIRS: dict[str, tuple[float, float, float]] = {
    "s1002_uic60_1435": (1.435, 1.360, 0.46),
    # representative narrow-gauge pair: 1:40 arc tread on a 60 kg-class rail (arc_profiles.py)
    "arc_jis60_1067": (1.067, 0.990, 0.43),
    # stand-in kept for comparison only (no vehicle uses it): S1002/UIC60 at 1067 mm
    "narrow_1067": (1.067, 0.990, 0.43),
}

#: name -> (wheel profile, rail profile, rail cant applied [-], tape circle from the wheel
#: back [m]); the profiles are callables (built on first use)
PAIR_DEFINITIONS: dict[str, tuple[str, str, float, float]] = {
    "s1002_uic60_1435": ("s1002", "uic60", 0.0, 0.070),  # rail file already canted 1:40
    "arc_jis60_1067": ("arc_tread", "jis60_class", 0.025, ARC_WHEEL.back),
    "narrow_1067": ("s1002", "uic60", 0.0, 0.070),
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


def arc_tread_wheel(ds: float = 0.1e-3) -> Profile:
    """The representative 1:40 arc-tread wheel of 860 mm diameter (arc_profiles.py), points
    every ``ds`` [m]."""
    s, h = arc_wheel_points(ARC_WHEEL, ds)
    return Profile("wheel", s, h, name="arc tread 1:40 (representative, 1067 mm gauge)",
                   source="railviz representative arc-tread wheel, solver/contact/arc_profiles.py")


def jis60_class_rail(ds: float = 0.1e-3) -> Profile:
    """The representative 60 kg-class rail head, uncanted (arc_profiles.py), points every
    ``ds`` [m]."""
    s, h = arc_rail_points(ARC_RAIL, ds)
    return Profile("rail", s, h, name="60 kg-class rail head (representative, JIS 60 kg type)",
                   source="railviz representative rail head, solver/contact/arc_profiles.py")


_PROFILES = {"s1002": s1002_wheel, "uic60": uic60_rail, "arc_tread": arc_tread_wheel,
             "jis60_class": jis60_class_rail}


def standard_pair(name: str, **kwargs: float) -> ContactTable:
    """Contact table of a shipped wheel/rail pair (cached on disk).

    Parameters
    ----------
    name : str
        ``"s1002_uic60_1435"``, ``"arc_jis60_1067"`` (narrow gauge) or ``"narrow_1067"``
        (stand-in: S1002/UIC60 at 1067 mm, comparison only) [-].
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
    wheel, rail, cant, back = PAIR_DEFINITIONS[name]
    kwargs.setdefault("back_to_tape", back)
    return load_contact_table(_PROFILES[wheel](), _PROFILES[rail](), gauge, fb, r0, cant,
                              **kwargs)
