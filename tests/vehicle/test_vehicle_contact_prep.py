"""Softening of vanishing contact patches for the Newton solver."""

from __future__ import annotations

import numpy as np
import pytest

from solver.contact import (
    OUT_FIELDS,
    PATCH_FIELDS,
    ContactArrays,
    contact_kernel,
    standard_pair,
)
from solver.vehicle.contact_prep import soften_vanishing_patches


def test_vanished_patch_gap_grows_from_its_last_value():
    n = 11
    P = np.zeros((n, 2, 2, len(PATCH_FIELDS)))
    P[:, :, :, 1] = 0.1
    P[:, :, :, 4] = 1e11
    g = np.linspace(0.0, 1e-4, n)
    g[6:] = 1.0  # absent from the 7th point on
    P[:, 0, 0, 0] = g
    a = soften_vanishing_patches(ContactArrays(0.0, 1e-4, np.zeros(n), np.zeros(n), P), s_g=0.2)
    out = a.P[:, 0, 0, 0]
    assert np.array_equal(out[:6], g[:6])  # existing points untouched
    # reference: linear growth with slope s_g from the last existing point (y = 5e-4 m)
    assert out[6:] == pytest.approx(g[5] + 0.2 * (np.arange(6, n) - 5) * 1e-4)
    assert np.array_equal(a.P[:, 1], P[:, 1])


def test_softened_table_has_no_force_jump_where_the_tread_patch_vanishes():
    # narrow_1067: the tread patch of the left wheel vanishes between y = 6.25 and 6.30 mm.
    # Lowered by 0.15 mm below the rigid position the tread is loaded at 6.25 mm; across the
    # next grid cell its force must fall off gradually (not within 1e-9 m).
    t = standard_pair("narrow_1067")
    raw, soft = t.arrays, soften_vanishing_patches(t.arrays)
    out = np.zeros((2, 2, len(OUT_FIELDS)))

    def tread_N(arrays, y):
        i = int(round((y - arrays.y0) / arrays.dy))
        z = arrays.z_rigid[i] - 1.5e-4
        contact_kernel(arrays, y, z, arrays.phi_rigid[i], out)
        return out[0, 0, 2]

    y0 = 6.25e-3
    assert tread_N(raw, y0) > 0 and tread_N(soft, y0) == pytest.approx(tread_N(raw, y0))
    # the table itself now continues the vanished tread patch (contact table version 3), so
    # neither the raw nor the softened table unloads it within 1e-7 m
    assert tread_N(raw, y0 + 1e-7) > 0.99 * tread_N(raw, y0)
    assert tread_N(soft, y0 + 1e-7) > 0.99 * tread_N(soft, y0)
