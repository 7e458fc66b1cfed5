"""The compiled twins used for speed give the results of the Python code they replace, to the bit:
the full Newton (stepper fallback, rig), the air-spring forces, the air channels of a run and
the compiled macro step of the co-simulation."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES

from solver import load_scenario, simulate
from solver.cosim import air_network
from solver.coupling import AirVehicleCoupling
from solver.exchange import FALLBACK
from solver.vehicle import QuasiStaticModel
from solver.vehicle.quasistatic import NQ
from solver.vehicle.steady import _MAX_STEP, _TOL_X, ACCEPT_F, steady_curving


def _coupling():
    model = QuasiStaticModel("narrow_gauge_emu")
    cp = AirVehicleCoupling(model, air_network("narrow_gauge_emu"), np.zeros(4))
    return model, cp


def _states(cp, n=6, seed=3):
    rng = np.random.default_rng(seed)
    u0 = np.zeros(cp._n_in)
    y0 = cp.initial_state(u0, np.full(4, 60e3))
    Y = y0 * (1.0 + 0.05 * rng.standard_normal((n, y0.size)))
    Y[:, cp._nv:] = np.abs(Y[:, cp._nv:])
    U = np.zeros((n, cp._n_in))
    U[:, cp._iu[:4]] = 0.02 * rng.standard_normal((n, 4))
    U[:, cp._iu[4:]] = 0.1 * rng.standard_normal((n, 4))
    return Y, U


def test_spring_forces_and_air_channels_equal_the_python_expressions():
    _, cp = _coupling()
    Y, U = _states(cp)
    rows = cp.channels_rows(Y, U)
    for r, (y, u) in enumerate(zip(Y, U, strict=True)):
        F, k = cp.spring_forces(y, u)
        P = cp.net.node_pressures(y, u)
        d = cp.d_A_of(u)
        for j, sp in enumerate(cp._springs):
            Pj = P[cp._node_a[j]]
            assert F[j] == sp.force(Pj, d[j], cp.P_at)
            x = sp.deflection(d[j])
            k_stop = sp.k_stop if (x > sp.c_comp or -x > sp.c_ext) else 0.0
            assert k[j] == sp.stiffness(Pj, d[j], cp.P_at, cp._kappa[j]) + k_stop
        one = cp.channels(y, u)
        assert set(one) == set(rows)
        for name, v in one.items():
            assert rows[name][r] == v, name
        _, q1 = cp.net.rhs(y, u)
        _, q2 = cp.net.rhs(y, U[0])
        assert cp.flow_change(y, U[0], u) == float(np.max(np.abs(q1 - q2)))


def test_compiled_full_newton_gives_the_python_newton_iterates():
    model, _ = _coupling()
    first = steady_curving(model, 300.0, 0.05, 15.0)
    fr = first.frames
    q0 = first.q + 1e-4 * np.sin(np.arange(NQ))
    kw = {"q_n": first.q, "qd_n": np.zeros(NQ), "h_v": 0.1, "alpha": 0.0}
    x_py, res_py = model.solve(fr, q0, tol_f=0.05, tol_x=1e-7, **kw)
    res = model.solve_full(fr, q0, tol_f=0.05, tol_x=_TOL_X * 10.0, max_step=_MAX_STEP,
                           accept_f=ACCEPT_F, **kw)
    assert res.converged and res_py.converged
    assert res.iterations == res_py.iterations and res.jacobians == res_py.jacobians
    assert np.array_equal(res.x, x_py)


def test_mass_balance_rows_equal_the_per_row_balance():
    _, cp = _coupling()
    Y, _ = _states(cp)
    rows = cp.mass_balance_rows(Y[0], Y)
    for r, y in enumerate(Y):
        assert np.array_equal(rows[r], cp.mass_balance(Y[0], y))


@pytest.mark.parametrize("settings", [
    # whole curve, controlled exchange (Aitken-relaxed redos), BDF2 rates, step control (the
    # curve exit has steps taken again at half size, in the compiled march and in Python)
    {"scenario.s_end": None},
    {"scenario.s_end": None, "solver.rates": "backward"},
    {"solver.rates": "backward", "solver.step_tol": 0.0},  # fixed zone steps
    {"solver.exchange": "explicit"},
    {"solver.exchange": "explicit", "solver.coupling_iterations": 2},
    # whole curve: a handed-back step ends on a progress block, the next hands back at once
    {"scenario.s_end": None, "solver.rates": "paper"},
    {"solver.air_method": "rk4"},  # the paper's air integrator (rodas3 is the default)
    {"lv.dead_zone_deg": 2.0, "air.fault.vent_spring": 2, "air.fault.t_start": 3.0},
])
def test_compiled_exchange_step_gives_the_python_path_to_the_bit(monkeypatch, settings):
    # the curve entry (transition, element boundaries, LV switching; the whole curve also has
    # steps that need the full Newton, where the compiled march hands the step back to
    # Python): every channel, every counter and every progress block of the run with the
    # compiled march equals the run with the Python path
    import solver.cosim as cosim

    ov = {"scenario.s_end": 120.0, **settings}
    if ov["scenario.s_end"] is None:
        del ov["scenario.s_end"]
    run_steps = cosim.CompiledMarch.run_steps
    statuses = []

    def counted(self, *a, **k):
        out = run_steps(self, *a, **k)
        statuses.append(out[0])
        return out

    def run():
        blocks = []
        sol = simulate(load_scenario(SAMPLES / "single_curve_r160.toml", **ov),
                       progress=lambda f, b: blocks.append((f, b)))
        return sol, blocks

    monkeypatch.setattr(cosim.CompiledMarch, "run_steps", counted)
    fast, fast_blocks = run()
    monkeypatch.setattr(cosim, "CompiledMarch", lambda *a, **k: None)
    monkeypatch.setattr(cosim, "compiled_exchange", lambda *a, **k: None)
    slow, slow_blocks = run()
    assert fast.complete and slow.complete
    handed_back = statuses.count(FALLBACK)
    assert len(statuses) >= fast.meta["steps"] / 50  # the compiled march does the work ...
    if "scenario.s_end" not in ov:
        assert handed_back > 0  # ... and hands steps back with the Jacobian restored
    for key in ("steps", "newton_iterations", "jacobians", "halvings", "exchange_redos",
                "max_coupling_defect_kg_s", "step_rejections"):
        assert fast.meta[key] == slow.meta[key], key
    if "scenario.s_end" not in ov:
        assert fast.meta["step_rejections"] > 0
    assert slow.meta["exchange_redos"] > 0 or settings.get("solver.exchange") == "explicit"
    assert set(fast.data) == set(slow.data)
    for name, v in slow.data.items():
        assert np.array_equal(np.asarray(fast.data[name]), np.asarray(v), equal_nan=True), name
    assert [f for f, _ in fast_blocks] == [f for f, _ in slow_blocks]
    for (_, b1), (_, b2) in zip(fast_blocks, slow_blocks, strict=True):
        assert (b1 is None) == (b2 is None)
        if b1 is not None:
            assert all(np.array_equal(b1.data[k], b2.data[k], equal_nan=True) for k in b2.data)
