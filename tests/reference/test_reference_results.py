"""Results must not drift: the shipped scenarios against their stored reference.

The reference (CSV beside this file, written by ``reference_runs.py``) holds wheel loads of axles
1 and 3, spring pressures, lever angles and orifice flows on a fixed grid, each with the band of
values the run takes within two of its steps (tests/bands.py). Refactoring and speed work
must reproduce it within the solver tolerances (Newton 0.05 N per equation; the exchange and
the step control move steady results by less than reference_runs.TOLERANCE). Events (contact
jumps, levelling-valve switches) land on a different step when the Newton path changes within
its tolerance: on the 20 km route that moved single wheel loads by up to 190 N at the grid
points next to them (one-sided instead of central Jacobians, other refresh rules, a looser
force or exchange tolerance), which the bands absorb and a plain interpolation did not.
A deliberate physics change rewrites the files in the same commit, with the reason.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference_runs import CHANNELS, SCENARIOS, TOLERANCE, from_channels, gap, read, sample


def _worst(new, ref):
    worst = {}
    for c in CHANNELS:
        tol = next(v for k, v in TOLERANCE.items() if c.endswith(k))
        worst[c] = float(np.max(gap(new, ref, c))) / tol
    return worst


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_shipped_scenario_reproduces_its_stored_reference(name):
    ref = read(name)
    new = sample(name)
    x = "t" if name == "rig" else "s"
    assert new[x] == pytest.approx(ref[x], rel=1e-9, abs=1e-6)  # the CSV keeps 10 digits
    worst = _worst(new, ref)
    assert max(worst.values()) <= 1.0, {k: round(v, 3) for k, v in worst.items() if v > 1.0}


def test_band_comparison_flags_an_offset_and_passes_an_event_a_step_later():
    # synthetic run: 0.5 m steps, a 3 kN wheel-load step at s = 400 m on a slope of 1 N/m
    s = np.arange(0.0, 1000.0 + 1e-9, 0.5)
    base = {c: np.zeros_like(s) for c in CHANNELS}
    base["wheel1l.q"] = 50e3 + s + np.where(s >= 400.0, 3e3, 0.0)
    ref = from_channels("s", s, base)
    assert max(_worst(from_channels("s", s, base), ref).values()) == 0.0
    later = dict(base, **{"wheel1l.q": 50e3 + s + np.where(s >= 400.5, 3e3, 0.0)})
    assert max(_worst(from_channels("s", s, later), ref).values()) <= 1.0
    # 20 N up everywhere: the gap is the offset less the slope within the bands (+-1 m)
    shifted = dict(base, **{"wheel1l.q": base["wheel1l.q"] + 2.0 * TOLERANCE[".q"]})
    assert _worst(from_channels("s", s, shifted), ref)["wheel1l.q"] > 1.5
