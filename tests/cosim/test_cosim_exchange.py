"""Error-controlled exchange against the strongly coupled solution; mass bookkeeping; the
closed-valve LV study; the DPV case."""

from __future__ import annotations

import numpy as np
import pytest
from bands import run_gap
from conftest import SAMPLES

from solver import load_scenario, simulate

ORIFICES = [f"orifice{j}.mdot" for j in range(1, 5)]
WHEELS = [f"wheel{i}{s}.q" for i in range(1, 5) for s in "lr"]


def _run(name: str, **ov):
    return simulate(load_scenario(SAMPLES / name, **ov))


@pytest.fixture(scope="module")
def curve():
    return {"default": _run("single_curve_r160.toml"),
            "strong": _run("single_curve_r160.toml", **{"solver.coupling_iterations": 5}),
            "explicit": _run("single_curve_r160.toml", **{"solver.exchange": "explicit"})}


def test_controlled_exchange_removes_the_orifice_ringing(curve):
    d, s, e = curve["default"], curve["strong"], curve["explicit"]
    assert d.complete and s.complete and np.allclose(d["s"], s["s"])
    # physical orifice flow: deflection rate ~2 mm/s x A_e 0.2 m^2 x rho 5.6 kg/m^3 x V_B/(V_A
    # + V_B) 0.6 = 1.3 g/s; the explicit exchange rings at ~50 g/s (kept as the contrast)
    assert max(np.max(np.abs(d[n])) for n in ORIFICES) <= 5e-3
    assert max(np.max(np.abs(e[n])) for n in ORIFICES) > 20e-3
    assert max(np.max(np.abs(d[n] - s[n])) for n in ORIFICES) <= 1e-3
    assert max(np.max(np.abs(d[n] - s[n])) for n in WHEELS) <= 50.0


def test_air_mass_bookkeeping_is_exact(curve):
    # m_A + m_B change of each spring = LV supply - exhaust +- DPV flow, from the link
    # accumulators (same RK4 weights): rounding only
    for sol in curve.values():
        assert sol.meta["air_mass_balance_rel"] < 1e-10


def test_rates_choice_is_read():
    sc = load_scenario(SAMPLES / "single_curve_r160.toml", **{"solver.rates": "paper"})
    assert sc.solver.rates == "paper"
    with pytest.raises(Exception, match="rates"):
        load_scenario(SAMPLES / "single_curve_r160.toml", **{"solver.rates": "forward"})


def test_lv_study_closed_valves_leave_no_residual_and_parts_add_up():
    from railviz.cli.lv_study import study

    res = study(str(SAMPLES / "single_curve_r160.toml"), [])
    runs = {r["lv_flow_scale"]: r for r in res["runs"]}
    closed, run = runs[0.0], runs[1.0]
    assert closed["max_lv_flow_kg_s"] == 0.0 and closed["lv_mass_moved_kg"] == 0.0
    assert max(abs(x) for x in closed["residual"]) <= 1e-3  # 0.1 % of Q0
    for i in range(4):
        assert run["residual_lv_part"][i] == pytest.approx(run["residual"][i]
                                                           - closed["residual"][i], abs=1e-12)
    assert abs(run["residual"][0]) > 0.01  # the paper offsets leave more than 1 %


def test_dpv_limits_the_left_right_difference_of_a_vented_spring():
    sol = _run("dpv_vented_spring_rig.toml")
    assert sol.complete
    dP = sol["spring2.p_b"] - sol["spring1.p_b"]
    # dP_set 150 kPa; the open DPV (R = 1145 Pa^0.59 s/kg, linear band 100 Pa) passes the
    # ~4.5 g/s that LV 2 supplies and LV 1 exhausts at an excess of 35 Pa: the difference
    # never exceeds the setting by more than the 100 Pa band
    assert np.max(dP) <= 1.5e5 + 100.0
    open_ = dP > 1.5e5
    assert open_.sum() > 10 and np.all(sol["dpv1.mdot"][open_] < 0.0)  # left -> right
    assert np.all(sol["dpv1.mdot"][dP < 1.5e5] == 0.0)
    assert sol.meta["air_mass_balance_rel"] < 1e-10


@pytest.mark.slow
def test_long_route_controlled_exchange_matches_strong_coupling_at_every_step():
    d = _run("long_route_20km.toml")
    s = _run("long_route_20km.toml", **{"solver.coupling_iterations": 5})
    assert d.complete and s.complete
    # the two runs take different steps where the step control or a halving decides a step
    # differently (9304 against 9289 rows); they are compared by their bands over two steps
    # either side at the default run's steps (tests/bands.py), so that a valve switch or
    # contact jump placed one step apart is not taken for a coupling error (read point by
    # point at the same positions: 4.5 g/s and 0.29 kN at such single events)
    x, xs = np.asarray(d["s"]), np.asarray(s["s"])

    def dev(names):
        return max(float(np.max(run_gap(x, d[n], xs, s[n], x))) for n in names)

    # measured: 0.13 g/s (peak flow 14.5 g/s; explicit exchange: +-200 g/s), wheel loads 5.7 N
    assert dev(ORIFICES) <= 2e-3
    assert dev(WHEELS) <= 100.0


def test_q_star_is_exact_for_a_quadratic_motion_and_linear_where_the_step_grows():
    # closed form: a quadratic in time is reproduced exactly by the three-point extrapolation
    # on unequal steps; the linear one misses it by c h (h + h_1) (Newton's remainder)
    from solver.exchange import QUAD_GROWTH, extrapolate_q

    a, b, c = np.array([1.0, -2.0]), np.array([0.3, 0.7]), np.array([-4.0, 2.5])
    path = lambda t: a + b * t + c * t * t  # noqa: E731
    h_2, h_1, h = 0.31, 0.2, 0.27
    q_2, q_1, q = path(-h_1 - h_2), path(-h_1), path(0.0)
    out = np.empty(2)
    extrapolate_q(q, q_1, h_1, q_2, h_2, h, True, out)
    assert np.allclose(out, path(h), rtol=0.0, atol=1e-13)
    extrapolate_q(q, q_1, h_1, q_2, h_2, h, False, out)  # the paper's linear q*
    assert np.allclose(out, path(h) - c * h * (h + h_1), rtol=0.0, atol=1e-13)
    lin = out.copy()
    h_long = 1.01 * QUAD_GROWTH * h_1  # the step grows: back to the linear q*
    extrapolate_q(q, q_1, h_1, q_2, h_2, h_long, True, out)
    extrapolate_q(q, q_1, h_1, q_2, h_2, h_long, False, lin)
    assert np.array_equal(out, lin)
    extrapolate_q(q, q_1, h_1, q_2, 0.0, h, True, out)  # no third point yet
    assert np.allclose(out, q + (q - q_1) * (h / h_1), rtol=0.0, atol=1e-15)
    extrapolate_q(q, q_1, 0.0, q_2, 0.0, h, True, out)  # no past at all
    assert np.array_equal(out, q)


@pytest.mark.parametrize("rates", ["bdf2", "backward", "paper"])
def test_every_step_ends_on_a_full_tolerance_solve_after_the_loose_first_one(monkeypatch, rates):
    # the Python path (the compiled one is its bit-identical twin): each step's first solve
    # is made to FIRST_LOOSE times the Newton tolerances (not with the paper's rates, whose
    # redo restarts from the predictor), and the last solve of every accepted step is made to
    # the full tolerances
    import solver.cosim as cosim
    from solver.exchange import FIRST_LOOSE
    from solver.vehicle.march import QuasiStaticStepper

    scales: list[float] = []
    step = QuasiStaticStepper.step

    def recorded(self, *a, tol_scale=1.0, **k):
        scales.append(tol_scale)
        return step(self, *a, tol_scale=tol_scale, **k)

    ends: list[float] = []
    advance = cosim._advance

    def counted(*a, **k):
        out = advance(*a, **k)
        ends.append(scales[-1])
        return out

    monkeypatch.setattr(QuasiStaticStepper, "step", recorded)
    monkeypatch.setattr(cosim, "_advance", counted)
    monkeypatch.setattr(cosim, "CompiledMarch", lambda *a, **k: None)
    monkeypatch.setattr(cosim, "compiled_exchange", lambda *a, **k: None)
    sol = _run("single_curve_r160.toml", **{"scenario.s_end": 120.0, "solver.rates": rates})
    assert sol.complete and len(ends) >= sol.meta["steps"]
    assert set(ends) == {1.0}
    loose = scales.count(FIRST_LOOSE)
    if rates == "paper":
        assert loose == 0 and set(scales) == {1.0}
    else:
        assert loose >= sol.meta["steps"] and set(scales) == {1.0, FIRST_LOOSE}
