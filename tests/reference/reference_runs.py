"""The stored reference of the shipped scenarios: a few channels on a fixed grid (CSV).

``python tests/reference/reference_runs.py`` rewrites the files after a deliberate change of
the physics (say why in the commit); speed work and refactoring must leave them unchanged.

For each grid point the file keeps the channel's value (interpolated) and its band [lo, hi]
over two of the run's steps either side (tests/bands.py): a different step sequence that
places a contact jump or a levelling-valve switch a step earlier or later passes, a shift of
the results does not.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: bands
from bands import band, band_gap  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
SCENARIOS = {
    "single_curve": "single_curve_r160.toml",
    "rig": "stationary_rig.toml",
    "route": "long_route_20km.toml",
}
CHANNELS = (
    [f"wheel{a}{s}.q" for a in (1, 3) for s in "lr"]
    + [f"spring{j}.p_a" for j in range(1, 5)]
    + [f"lv{j}.theta" for j in range(1, 5)]
    + [f"orifice{j}.mdot" for j in (1, 2)]
)
#: allowed deviation per channel kind: solver tolerances, not round-off
TOLERANCE = {".q": 10.0, ".p_a": 50.0, ".theta": 1e-5, ".mdot": 2e-4}  # N, Pa, rad, kg/s
N_GRID = 241


def from_channels(x_name: str, x: np.ndarray, channels: dict[str, np.ndarray]
                  ) -> dict[str, np.ndarray]:
    """The reference columns of a run: the grid, and per channel its value, lo and hi."""
    grid = np.linspace(x[0], x[-1], N_GRID)
    out = {x_name: grid}
    for c in CHANNELS:
        y = np.asarray(channels[c], dtype=float)
        out[c] = np.interp(grid, x, y)
        out[f"{c}:lo"], out[f"{c}:hi"] = band(x, y, grid)
    return out


def sample(name: str) -> dict[str, np.ndarray]:
    """Run a shipped scenario and sample the reference channels on its grid (t on the rig,
    s on tracks)."""
    import solver

    sol = solver.simulate(solver.load_scenario(ROOT / "sample_tracks" / SCENARIOS[name]))
    x_name = "t" if name == "rig" else "s"
    return from_channels(x_name, np.asarray(sol[x_name], dtype=float),
                         {c: sol[c] for c in CHANNELS})


def gap(a: dict[str, np.ndarray], b: dict[str, np.ndarray], c: str) -> np.ndarray:
    """Per grid point, how far apart the bands of channel c of two runs are (0: overlap)."""
    return band_gap((a[f"{c}:lo"], a[f"{c}:hi"]), (b[f"{c}:lo"], b[f"{c}:hi"]))


def write(name: str, data: dict[str, np.ndarray]) -> Path:
    path = HERE / f"{name}.csv"
    cols = list(data)
    rows = np.column_stack([data[c] for c in cols])
    np.savetxt(path, rows, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    return path


def read(name: str) -> dict[str, np.ndarray]:
    path = HERE / f"{name}.csv"
    cols = path.read_text().splitlines()[0].split(",")
    arr = np.loadtxt(path, delimiter=",", skiprows=1)
    return {c: arr[:, i] for i, c in enumerate(cols)}


if __name__ == "__main__":
    for n in sys.argv[1:] or SCENARIOS:
        print(write(n, sample(n)))
