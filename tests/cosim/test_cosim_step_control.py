"""The vehicle step's rates and its error control: the BDF2 rates and the local-error
estimates against closed forms, the controller's verdicts, and the curve exit of the single
curve (where the wheelsets swing across the profiles' arc joins) against a fine-step run."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES

from solver import load_scenario, simulate
from solver.exchange import BDF2_GROWTH, LEVELS, lateral_error, level_step, rate_weight, step_control
from solver.vehicle.quasistatic import NQ

WHEELS = [f"wheel{i}{s}.q" for i in range(1, 5) for s in "lr"]
LATERAL = [5 * k for k in range(3, 7)]  # wheelset y in q (bodies 3..6)


def _path(coef):
    """q(t): the same polynomial (ascending coefficients) in every unknown."""
    return lambda t: np.full(NQ, float(np.polyval(coef[::-1], t)))


def test_bdf2_rates_are_exact_for_a_quadratic_motion_on_unequal_steps():
    # closed form: BDF2 differentiates the parabola through its three points exactly, so its
    # rate at t_n + h equals q'(t_n + h) for a quadratic q, on any steps h_1, h (h <= 2 h_1)
    c0, c1, c2 = 0.3, -1.7, 2.9
    q = _path([c0, c1, c2])
    h_1, h = 0.13, 0.21
    a = rate_weight(0.0, True, h, h_1)
    assert a == pytest.approx((h / h_1) / (1.0 + h / h_1), rel=1e-15)
    slope = (q(0.0) - q(-h_1)) / h_1
    rate = (1.0 + a) * (q(h) - q(0.0)) / h - a * slope
    assert rate == pytest.approx(np.full(NQ, c1 + 2.0 * c2 * h), rel=1e-12)
    # backward differences miss it by c2 h (the first-order error)
    back = (q(h) - q(0.0)) / h
    assert back[0] - (c1 + 2.0 * c2 * h) == pytest.approx(-c2 * h, rel=1e-12)
    # the other schemes keep their weight; BDF2 falls back to backward differences on the
    # first step and where the step grows more than BDF2_GROWTH times
    assert rate_weight(1.0, False, h, h_1) == 1.0 and rate_weight(0.0, False, h, h_1) == 0.0
    assert rate_weight(0.0, True, h, 0.0) == 0.0
    assert rate_weight(0.0, True, 1.01 * BDF2_GROWTH * h_1, h_1) == 0.0


def test_lateral_error_is_the_local_error_of_each_scheme():
    # closed forms (Taylor): backward differences err by h^2/2 q'' per step, BDF2 by
    # h^2 (h + h_1)^2 / (6 (2 h + h_1)) q''' (2/9 h^3 q''' on equal steps). The estimate is
    # that constant over the extrapolation's, times the distance from the extrapolation; fed
    # the exact q(t_n + h) it is the local error itself. (Fed the scheme's own solution, whose
    # distance holds its error too, it is 1.5x (BE) and 11/9 x (BDF2) the error on equal
    # steps: conservative, as the docstring says.)
    h_2, h_1, h = 0.17, 0.11, 0.2
    c2 = 3.0e-3
    q = _path([1e-3, 2e-3, c2])  # q'' = 2 c2
    e = lateral_error(q(h), q(0.0), q(-h_1), h, h_1, q(-h_1 - h_2), h_2, False)
    assert e == pytest.approx(h * h / 2.0 * 2.0 * c2, rel=1e-9)
    c3 = 5.0e-3
    q = _path([1e-3, 2e-3, -4e-3, c3])  # q''' = 6 c3
    e = lateral_error(q(h), q(0.0), q(-h_1), h, h_1, q(-h_1 - h_2), h_2, True)
    assert e == pytest.approx(h**2 * (h + h_1) ** 2 / (6.0 * (2.0 * h + h_1)) * 6.0 * c3,
                              rel=1e-9)
    e_eq = lateral_error(q(h), q(0.0), q(-h), h, h, q(-2 * h), h, True)
    assert e_eq == pytest.approx(2.0 / 9.0 * h**3 * 6.0 * c3, rel=1e-9)
    # only the wheelsets' lateral displacements count; no estimate without a previous step
    qn = q(h).copy()
    qn[[i + 1 for i in LATERAL]] += 1.0
    assert lateral_error(qn, q(0.0), q(-h), h, h, q(-2 * h), h, True) == pytest.approx(e_eq)
    assert lateral_error(q(h), q(0.0), q(0.0), h, 0.0, q(0.0), 0.0, False) == 0.0


def test_step_control_halves_above_the_tolerance_and_doubles_well_below_it():
    tol, h_min = 1e-5, 1e-3
    assert step_control(2e-5, tol, 0, 0.1, h_min, False) == (True, 1)
    assert step_control(0.9e-5, tol, 3, 0.1, h_min, False) == (False, 3)
    assert step_control(0.24e-5, tol, 3, 0.1, h_min, False) == (False, 2)  # h^2: x4 < tol
    assert step_control(0.26e-5, tol, 3, 0.1, h_min, False) == (False, 3)
    assert step_control(0.24e-5, tol, 3, 0.1, h_min, True) == (False, 3)  # h^3: x8 > tol
    assert step_control(0.12e-5, tol, 3, 0.1, h_min, True) == (False, 2)
    assert step_control(0.0, tol, 0, 0.1, h_min, True) == (False, 0)  # never above the zone
    assert step_control(1.0, tol, 3, 1.5e-3, h_min, False) == (False, 3)  # h_v_min reached
    assert step_control(1.0, tol, LEVELS, 0.1, h_min, False) == (False, LEVELS)
    assert step_control(1.0, 0.0, 2, 0.1, h_min, False) == (False, 2)  # 0: no control
    # a level reached in the long-step zone (0.5 s / 2^8) carried into a 0.1 s zone
    assert level_step(0.5, 8, h_min) == 0.5 / 256 and level_step(0.1, 8, h_min) == h_min
    assert level_step(0.1, 3, h_min) == 0.1 / 8


@pytest.fixture(scope="module")
def curve_exit():
    # the exit of the single curve: the wheelsets leave the flange side of the arc tread and
    # swing across its arc joins to the centre within ~10 m (overshooting once)
    ov = {"scenario.s_start": 270.0, "scenario.s_end": 340.0}
    fine = {"solver.step_tol": 0.0, "solver.h_v_max": 0.002, "solver.h_v_transition": 0.002,
            "solver.h_v_min": 1e-4}
    run = lambda **k: simulate(load_scenario(SAMPLES / "single_curve_r160.toml", **ov, **k))  # noqa: E731
    return {"default": run(), "fixed_backward": run(**{"solver.step_tol": 0.0,
                                                      "solver.rates": "backward"}),
            "fine": run(**fine)}


def _wheel_load_error(sol, ref) -> float:
    """Largest wheel-load deviation [N] at the steps of ``sol`` from the fine run ``ref``,
    from 2 m after the start on (the runs start from the steady curving solution of the start
    point, which the first step of each leaves in its own way)."""
    s = np.asarray(sol["s"])
    m = s > s[0] + 2.0
    return max(float(np.max(np.abs(np.asarray(sol[k])[m] - np.interp(s[m], ref["s"], ref[k]))))
               for k in WHEELS)


def test_step_control_follows_the_wheelsets_swing_at_the_curve_exit(curve_exit):
    d, old, fine = curve_exit["default"], curve_exit["fixed_backward"], curve_exit["fine"]
    assert d.complete and old.complete and fine.complete
    # reference: BDF2 at a fixed 2 ms (12600 steps); backward differences at 2 ms differ from
    # it by 29 N (measured when written), so it is converged far below the bounds here
    err_default, err_old = _wheel_load_error(d, fine), _wheel_load_error(old, fine)
    # measured when written: 117 N with 191 steps (6 taken again at half size), against
    # 1112 N for fixed zone steps with backward differences (164 steps): they cut the swing
    # short, 3 steps of 0.1 s across it
    assert err_default <= 200.0, err_default
    assert err_old >= 800.0, err_old
    assert d.meta["step_rejections"] > 0 and old.meta["step_rejections"] == 0
    assert d.meta["steps"] < 1.5 * old.meta["steps"]
