"""The compiled Jacobian against an independent finite-difference reference."""

from __future__ import annotations

import numpy as np
import pytest

from solver.vehicle import QuasiStaticModel, steady_curving


def _richardson(model, q, fr, kw, c, h):
    """Richardson-extrapolated central difference (error O(h^4)) of column c, in Python."""
    def d(hh):
        qp, qm = q.copy(), q.copy()
        qp[c] += hh
        qm[c] -= hh
        return (model.residual(qp, fr, **kw)[0] - model.residual(qm, fr, **kw)[0]) / (2 * hh)

    return (4 * d(h / 2) - d(h)) / 3


@pytest.mark.parametrize("profiles", ["conical", None])
def test_jacobian_matches_finite_differences_at_random_states(profiles):
    # Reference: Richardson extrapolation of central differences at steps 4e-7 / 2e-7
    # (independent of the kernel's own step), at states perturbed randomly around a solved
    # curving state, with nonzero rates so the q_dot terms (creepages, dampers) are exercised.
    # The contact tables are linear in y between grid points: the wheelset y are put at cell
    # centres so that no difference quotient straddles a kink.
    model = QuasiStaticModel("narrow_gauge_emu", profiles=profiles)
    base = steady_curving(model, 800.0, 0.04, 20.0)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = base.q + rng.normal(0.0, 2e-5, base.q.size)
        y0, dy = model.ctab.y0, model.ctab.dy
        q[15::5] = y0 + (np.floor((q[15::5] - y0) / dy) + 0.5) * dy
        q_n = q - rng.normal(0.0, 1e-5, q.size)
        kw = {"q_n": q_n, "qd_n": rng.normal(0.0, 1e-3, q.size), "h_v": 0.05}
        J = model.jacobian(q, base.frames, **kw)
        steps = np.where(np.arange(q.size) % 5 == 4, 1e-4, 4e-7)
        steps[:15] = 4e-7
        for c in range(q.size):
            ref = _richardson(model, q, base.frames, kw, c, steps[c])
            scale = np.max(np.abs(ref)) + 1e-3
            assert np.max(np.abs(J[:, c] - ref)) <= 1e-6 * scale, c
