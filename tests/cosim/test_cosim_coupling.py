"""Convergence of the co-simulation in h_v and h_a, and the limit of strong coupling."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES

from solver import load_scenario, simulate
from solver.track import single_curve


def _run(h_v: float, h_a: float = 1e-3, iters: int = 0, offsets=(1.0, -1.0, -1.0, 1.0),
         exchange: str = "controlled", rates: str = "bdf2"):
    # fixed steps (no step control), so that h_v alone sets the error; the paper's RK4 at h_a
    sc = load_scenario(SAMPLES / "single_curve_r160.toml", **{"solver.exchange": exchange,
        "solver.air_method": "rk4",
        "solver.h_v_max": h_v, "solver.h_v_transition": h_v, "solver.h_v_min": h_v / 64,
        "solver.h_a": h_a, "solver.coupling_iterations": iters, "lv.offset_deg": list(offsets),
        "solver.rates": rates, "solver.step_tol": 0.0})
    # a short curve (transitions 20 m, curve 30 m) keeps the runs small; G_c of the file (= the
    # vehicle's, 1.1299 m), not the gauge default 1.120 m
    sc.track = single_curve(160.0, 0.105, 10.0, 20.0, 30.0, 20.0, 40.0,
                            contact_distance=sc.track.contact_distance)
    return simulate(sc)


def _final(sol) -> np.ndarray:
    """Wheel loads [N] and spring pressures [Pa] at the end of the run (exit tangent)."""
    names = [f"wheel{i}{s}.q" for i in (1, 3) for s in "lr"] + [f"spring{j}.p_a" for j in range(1, 5)]
    return np.array([sol[n][-1] for n in names])


@pytest.fixture(scope="module", params=["backward", "bdf2"])
def ladder(request):
    return request.param, {h: _run(h, rates=request.param) for h in (0.4, 0.1, 0.025, 0.0125)}


def test_results_converge_as_the_vehicle_step_shrinks(ladder):
    rates, runs = ladder
    assert all(sol.complete for sol in runs.values())
    ref = _final(runs[0.0125])
    err = [np.max(np.abs(_final(runs[h]) - ref) / np.abs(ref)) for h in (0.4, 0.1, 0.025)]
    assert err[0] > err[1] > err[2]
    # observed order between h_v = 0.1 and 0.025 s against the finest run (0.0125 s), against
    # the order of the rates: backward differences are first order (measured when written:
    # errors 2.4e-4, 1.8e-4, 5.3e-5, order 0.88), BDF2 second order (7.2e-4, 6.1e-5, 4.8e-6,
    # order 1.84; 2.06 from 0.025 to 0.0125 s against 0.00625 s). The q* of the controlled
    # exchange is removed by its redos, so it does not set the order
    order = np.log(err[1] / err[2]) / np.log(4.0)
    lo, hi = (0.6, 1.5) if rates == "backward" else (1.5, 2.6)
    assert lo < order < hi, (err, order)
    assert err[1] < 5e-3  # h_v = 0.1 s: within 0.5 % of the finest run


def test_air_step_change_barely_moves_the_result():
    a, b = _final(_run(0.2, h_a=2e-3)), _final(_run(0.2, h_a=5e-4))
    # RK4 at h_a well below the air time constants (~2 ms): measured 1.6e-10 when written
    assert np.max(np.abs(a - b) / np.abs(b)) < 1e-7


def test_small_h_v_cosimulation_matches_the_strongly_coupled_solution():
    diffs = []
    for h in (0.2, 0.05):
        # the paper's explicit exchange: its splitting error is what shrinks with h_v
        loose, strong = _run(h, exchange="explicit"), _run(h, iters=20, exchange="explicit")
        assert loose.complete and strong.complete
        diffs.append(np.max(np.abs(_final(loose) - _final(strong)) / np.abs(_final(strong))))
    # the explicit exchange (q* extrapolated) differs from the monolithic solution of the same
    # discrete equations (coupling iterated to 1e-9) by a splitting error that vanishes with
    # h_v. Measured when written: 1.6e-4 at h_v = 0.2 s, 2.5e-5 at 0.05 s.
    assert diffs[1] < diffs[0]
    assert diffs[1] < 1e-4
