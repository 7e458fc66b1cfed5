"""The optional adaptive Rosenbrock air integrator inside the co-simulation.

Acceptance rule for an air integrator (reference: the paper's RK4 at h_a = 1 ms, the default):
pressures within 1e-4 relative and wheel loads within 0.01 kN, air mass bookkeeping exact.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES

from solver import load_scenario, simulate
from solver.errors import DataFileError

WHEELS = [f"wheel{a}{s}.q" for a in range(1, 5) for s in "lr"]
PRESSURES = [f"spring{j}.{p}" for j in range(1, 5) for p in ("p_a", "p_b")]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["single_curve_r160.toml", "stationary_rig.toml"])
def test_rodas3_air_matches_rk4_at_1ms_and_keeps_the_mass_bookkeeping(name):
    rk4 = simulate(load_scenario(SAMPLES / name))
    ros = simulate(load_scenario(SAMPLES / name, **{"solver.air_method": "rodas3"}))
    assert rk4.meta["air_method"] == "rk4" and ros.meta["air_method"] == "rodas3"
    assert ros.complete and len(ros["t"]) == len(rk4["t"])
    for p in PRESSURES:
        assert np.max(np.abs(ros[p] - rk4[p]) / rk4[p]) <= 1e-4
    assert max(np.max(np.abs(ros[w] - rk4[w])) for w in WHEELS) <= 10.0  # 0.01 kN
    assert ros.meta["air_mass_balance_rel"] < 1e-10


def test_unknown_air_method_is_refused_with_the_allowed_names():
    with pytest.raises(DataFileError, match="rk4.*rodas3"):
        load_scenario(SAMPLES / "single_curve_r160.toml", **{"solver.air_method": "euler"})
