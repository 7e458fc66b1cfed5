"""The stepper's Newton: the grouped finite-difference Jacobian and the damping options."""

from __future__ import annotations

import numpy as np
import pytest

from solver.errors import ConvergenceError, ParameterError
from solver.vehicle import QuasiStaticModel, QuasiStaticStepper, steady_curving
from solver.vehicle.fd_jacobian import _fd_colouring, jacobian_core, jacobian_kernel, jacobian_work
from solver.vehicle.frames import circular_frames
from solver.vehicle.quasistatic import NB, NDIAG, NQ, residual_core, residual_work
from solver.vehicle.steady import _FD_STEP, cant_angle


@pytest.fixture(scope="module")
def model():
    return QuasiStaticModel("narrow_gauge_emu")


def test_fd_groups_share_no_equations(model):
    # every body of a group reaches equations no other body of the group reaches, so stepping
    # them together gives the columns of stepping one at a time; 4 groups of the 7 bodies
    touch = np.empty((NB, NB), dtype=np.bool_)
    colour = np.empty(NB, dtype=np.int64)
    n = _fd_colouring(model.arrays.el_i, model.arrays.arb, touch, colour)
    assert n == 4 and sorted(set(colour.tolist())) == list(range(4))
    for a in range(NB):
        for b in range(a + 1, NB):
            if colour[a] == colour[b]:
                assert not np.any(touch[:, a] & touch[:, b]), (a, b)
    assert touch[0, 1] and touch[3, 1] and not touch[3, 2]  # carbody-bogie, bogie-wheelset


@pytest.mark.parametrize("curve", [(400.0, 0.05, 20.0), (160.0, 0.0, 15.0)])
def test_grouped_jacobian_is_the_columnwise_central_difference_to_the_bit(model, curve):
    # reference: one unknown stepped at a time through the Python residual, same steps; the
    # Jacobian recomputes only the parts of the stepped bodies, so this also checks that the
    # parts it reuses are those of the unstepped state. R 160 m without cant at 15 m/s puts
    # the leading outer wheel of each bogie in two-point (tread and flange) contact.
    base = steady_curving(model, *curve)
    rng = np.random.default_rng(7)
    for _ in range(2):
        q = base.q + rng.normal(0.0, 2e-5, NQ)
        kw = {"q_n": q - rng.normal(0.0, 1e-5, NQ), "qd_n": rng.normal(0.0, 1e-3, NQ),
              "h_v": 0.1, "alpha": 0.0}
        J = model.jacobian(q, base.frames, **kw)
        ref = np.empty((NQ, NQ))
        for c in range(NQ):
            qp, qm = q.copy(), q.copy()
            qp[c] += _FD_STEP[c]
            qm[c] -= _FD_STEP[c]
            ref[:, c] = (model.residual(qp, base.frames, **kw)[0]
                         - model.residual(qm, base.frames, **kw)[0]) / (2.0 * _FD_STEP[c])
        assert np.array_equal(J.view(np.int64), ref.view(np.int64))


def test_one_sided_grouped_jacobian_is_the_columnwise_forward_difference_to_the_bit(model):
    # the marching Newton's Jacobian: reference one unknown stepped at a time through the
    # Python residual, (R(q + h e_c) - R(q)) / h with the same steps; in two-point contact
    # (R 160 m, no cant, 15 m/s) and with nonzero rates
    base = steady_curving(model, 160.0, 0.0, 15.0)
    rng = np.random.default_rng(11)
    q = base.q + rng.normal(0.0, 2e-5, NQ)
    kw = {"q_n": q - rng.normal(0.0, 1e-5, NQ), "qd_n": rng.normal(0.0, 1e-3, NQ),
          "h_v": 0.1, "alpha": 0.0}
    qn, qdn, ih = model._rates(q, kw["q_n"], kw["qd_n"], kw["h_v"], kw["alpha"])
    J = np.empty((NQ, NQ))
    jacobian_kernel(q, qn, qdn, ih, *model._args(base.frames, None, None), _FD_STEP, J, True)
    R0 = model.residual(q, base.frames, **kw)[0]
    ref = np.empty((NQ, NQ))
    for c in range(NQ):
        qp = q.copy()
        qp[c] += _FD_STEP[c]
        ref[:, c] = (model.residual(qp, base.frames, **kw)[0] - R0) / _FD_STEP[c]
    assert np.array_equal(J.view(np.int64), ref.view(np.int64))
    # and within the forward difference's truncation error of the central one: ~h/(4 delta)
    # relative on the Hertz contact (h = 1e-7 m, delta ~ 0.1 mm), 1e-3 of the column scale
    Jc = model.jacobian(q, base.frames, **kw)
    scale = np.max(np.abs(Jc), axis=0) + 1e-3
    assert np.max(np.abs(J - Jc) / scale) <= 1e-3


def test_jacobian_from_the_callers_residual_parts_equals_the_one_computed_afresh(model):
    # the marching Newton hands the Jacobian the residual and parts of its last call at q
    # (instead of their being computed again): the same columns to the bit
    base = steady_curving(model, 160.0, 0.0, 15.0)
    rng = np.random.default_rng(5)
    q = base.q + rng.normal(0.0, 2e-5, NQ)
    qn, qdn, ih = model._rates(q, q - rng.normal(0.0, 1e-5, NQ), rng.normal(0.0, 1e-3, NQ),
                               0.05, 0.5)
    args = model._args(base.frames, None, None)
    ne = model.arrays.el_i.shape[0]
    J = np.empty((NQ, NQ))
    jacobian_kernel(q, qn, qdn, ih, *args, _FD_STEP, J, True)
    rw = residual_work(ne)
    R = np.empty(NQ)
    every = np.ones(NB, dtype=np.bool_)
    residual_core(q, qn, qdn, ih, *args, R, np.empty(NDIAG), every, every, *rw)
    Jq = np.full((NQ, NQ), np.nan)
    jacobian_core(q, qn, qdn, ih, *args, _FD_STEP, Jq, True, jacobian_work(ne), R, rw[:7], True)
    assert np.array_equal(Jq.view(np.int64), J.view(np.int64))
    # and they are taken, not recomputed: an offset residual offsets every touched column
    jacobian_core(q, qn, qdn, ih, *args, _FD_STEP, Jq, True, jacobian_work(ne), R + 1.0,
                  rw[:7], True)
    shift = (J - Jq) * _FD_STEP[None, :]  # 1 in the rows a column reaches, else 0
    assert np.all((np.abs(shift) < 1e-6) | (np.abs(shift - 1.0) < 1e-6))
    assert np.all(np.abs(shift - 1.0) < 1e-6, axis=0).sum() == 0  # only the touched rows
    assert np.all(np.any(np.abs(shift - 1.0) < 1e-6, axis=0))


def test_natural_damping_steps_across_an_arc_boundary(model):
    # Steady curve R 400 m, 50 mm, 20 m/s, then one 0.1 s step into R 360 m: wheelset 2 moves
    # from y = -1.286 mm across the arc boundary of the profiles at -1.25 mm (Hertz constant
    # and Kalker coefficients jump within one table cell). The |R| test stalls on the ridge of
    # the stiff normal contact (the caller would halve the step); the natural monotonicity
    # test (the default) reaches the root.
    st = steady_curving(model, 400.0, 0.05, 20.0)
    fr = circular_frames(model.arrays.x_off, 1 / 360.0, cant_angle(360.0, 0.05, model.params.G_c),
                         20.0)
    assert -1.30e-3 < st.q[20] < -1.25e-3
    with pytest.raises(ConvergenceError, match="wheelset"):
        QuasiStaticStepper(model, st.q, tol_f=0.05, J0=st.newton.J,
                           damping="residual").step(fr, 0.1)
    sp = QuasiStaticStepper(model, st.q, tol_f=0.05, J0=st.newton.J, damping="natural")
    q, _, res = sp.step(fr, 0.1)
    assert res.converged and res.jacobians <= 5
    assert -1.25e-3 < q[20] < -1.20e-3
    R, _ = model.residual(q, fr, q_n=st.q, qd_n=np.zeros(NQ), h_v=0.1, alpha=0.0)
    assert np.max(np.abs(R)) <= 0.05


def test_stepper_rejects_an_unknown_damping(model):
    with pytest.raises(ParameterError, match="damping"):
        QuasiStaticStepper(model, model.initial_state(), damping="armijo")
