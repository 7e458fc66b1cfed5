"""The air integrator inside the co-simulation: the adaptive Rosenbrock method (the default)
against the paper's RK4 at h_a = 1 ms.

Acceptance rule for an air integrator (reference: the paper's RK4 at h_a = 1 ms): on every
shipped scenario, pressures within 1e-4 relative and wheel loads within 0.01 kN, air mass
bookkeeping exact. Measured when the default changed (the vehicle's step control on): the
largest pressure deviation 2.1e-6 relative (20 km route; 1.6e-9 .. 2.6e-8 on the others),
wheel loads within 0.05 N everywhere.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES

from solver import load_scenario, simulate
from solver.errors import DataFileError

WHEELS = [f"wheel{a}{s}.q" for a in range(1, 5) for s in "lr"]
PRESSURES = [f"spring{j}.{p}" for j in range(1, 5) for p in ("p_a", "p_b")]
SHIPPED = ["single_curve_r160.toml", "single_curve_r160_zero.toml", "stationary_rig.toml",
           "dpv_vented_spring_rig.toml", "long_route_20km.toml"]


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_default_air_integrator_matches_rk4_at_1ms_and_keeps_the_mass_bookkeeping(name):
    ros = simulate(load_scenario(SAMPLES / name))
    rk4 = simulate(load_scenario(SAMPLES / name, **{"solver.air_method": "rk4",
                                                    "solver.h_a": 1e-3}))
    assert rk4.meta["air_method"] == "rk4" and ros.meta["air_method"] == "rodas3"
    assert ros.complete and rk4.complete
    x = "t" if "rig" in name else "s"
    # the same steps in both runs, as measured; should a step choice ever differ, compare at
    # the reference run's positions
    def at_ref(c):
        return np.interp(rk4[x], ros[x], ros[c])
    for p in PRESSURES:
        assert np.max(np.abs(at_ref(p) - rk4[p]) / rk4[p]) <= 1e-4, p
    assert max(np.max(np.abs(at_ref(w) - rk4[w])) for w in WHEELS) <= 10.0  # 0.01 kN
    assert ros.meta["air_mass_balance_rel"] < 1e-10


def test_unknown_air_method_is_refused_with_the_allowed_names():
    with pytest.raises(DataFileError, match="rk4.*rodas3"):
        load_scenario(SAMPLES / "single_curve_r160.toml", **{"solver.air_method": "euler"})
