"""Preparation of a contact table for the quasi-static Newton solver (vehicle side).

A patch that stops existing between two grid points of a table (gap set to ``G_ABSENT``) can
still be loaded at the last grid point where it exists; linear interpolation then unloads it
within a tiny fraction of a grid step, a jump of the wheel-rail forces in y for which Newton
has no root (seen with narrow_1067: the tread patch vanishes at y = 6.25 mm with a gap of only
0.093 mm while the flange root carries the wheel). Here, on a copy of the arrays, the gap of an
absent patch instead grows linearly from its last existing value with slope ``s_g`` (per metre
of lateral displacement), so its load fades over (delta_v - g) / s_g. The other fields of absent
points already hold the geometry of the nearest existing point.

Symbols
-------
=======  ============================================================  =====
symbol   meaning                                                       unit
=======  ============================================================  =====
g        gap of a patch at the rigid position                          m
s_g      growth rate of the gap of a vanished patch (0.2 ~ tan of the   -
         angle between tread and flange-root contact, S1002)
=======  ============================================================  =====
"""

from __future__ import annotations

import numpy as np

from ..contact import ContactArrays

__all__ = ["soften_vanishing_patches"]

_ABSENT = 0.5  # [m] gaps above this mark a patch that does not exist (G_ABSENT = 1 m)


def soften_vanishing_patches(arrays: ContactArrays, s_g: float = 0.2) -> ContactArrays:
    """A copy of ``arrays`` in which absent patches get a gap growing with slope s_g [-] from
    the nearest grid point where they exist (capped at 1 m); unchanged where none is absent."""
    P = arrays.P.copy()
    n = P.shape[0]
    y = arrays.y0 + arrays.dy * np.arange(n)
    for s in range(P.shape[1]):
        for p in range(P.shape[2]):
            g = P[:, s, p, 0]
            exists = g < _ABSENT
            if exists.all() or not exists.any():
                continue
            idx = np.flatnonzero(exists)
            for k in np.flatnonzero(~exists):
                j = idx[np.argmin(np.abs(idx - k))]
                g[k] = min(g[j] + s_g * abs(y[k] - y[j]), 1.0)
    return ContactArrays(arrays.y0, arrays.dy, arrays.z_rigid, arrays.phi_rigid, P)
