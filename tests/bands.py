"""Comparing two runs whose step sequences differ: bands of values within a few steps.

A run is known only at its own steps. Around a point g the band of a channel is [lo, hi] of
the values the run takes within ``window`` of its own steps either side (the step that holds g
sets the width). Two runs agree where their bands overlap within a tolerance: on steady
stretches the bands are as narrow as the change over a few steps and the check is as strict
as the tolerance; across a contact jump or a levelling-valve switch they are as wide as the
change there, so an event that a different, equally converged step sequence places a step
earlier or later passes, and a shift of the results does not.
"""

from __future__ import annotations

import numpy as np

WINDOW = 2.0  # half-width of a band in steps of the run


def band(x: np.ndarray, y: np.ndarray, grid: np.ndarray, window: float = WINDOW
         ) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of y over [g - d, g + d] at each grid point g, d = window times the step of x
    that holds g (the run's values inside, its interpolation at the ends)."""
    x, y, grid = (np.asarray(a, dtype=float) for a in (x, y, grid))
    lo, hi = np.empty(grid.size), np.empty(grid.size)
    k = np.clip(np.searchsorted(x, grid), 1, x.size - 1)
    d = window * (x[k] - x[k - 1])
    first = np.searchsorted(x, grid - d, side="left")  # x is increasing: the window's steps
    last = np.searchsorted(x, grid + d, side="right")
    ends_lo, ends_hi = np.interp(grid - d, x, y), np.interp(grid + d, x, y)
    for i in range(grid.size):
        inside = y[first[i]:last[i]]
        lo[i] = min(inside.min(initial=np.inf), ends_lo[i], ends_hi[i])
        hi[i] = max(inside.max(initial=-np.inf), ends_lo[i], ends_hi[i])
    return lo, hi


def band_gap(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Per grid point, how far apart two bands (lo, hi) are (0 where they overlap)."""
    return np.maximum(np.maximum(a[0] - b[1], b[0] - a[1]), 0.0)


def run_gap(x_a: np.ndarray, y_a: np.ndarray, x_b: np.ndarray, y_b: np.ndarray,
            grid: np.ndarray) -> np.ndarray:
    """Per grid point, how far apart the bands of channel y of two runs (at their steps x_a,
    x_b) are."""
    return band_gap(band(x_a, y_a, grid), band(x_b, y_b, grid))
