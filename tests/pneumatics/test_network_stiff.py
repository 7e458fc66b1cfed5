"""Stiff air-network integrator (RODAS3, solver.pneumatics.network_stiff): exact mass
bookkeeping, agreement with RK4 at 1 ms on a replayed input history, closed-form linear
solutions with convergence in rtol, and LV dead-zone crossings split out of the steps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from solver.pneumatics.network import BoundarySpec, LinkSpec, VolumeSpec, build_network, load_network
from solver.pneumatics.network_kernel import (
    flows_same_inputs_into,
    network_rhs,
    network_rhs_into,
    node_states,
    rhs_work,
    rk4_advance,
)
from solver.pneumatics.network_stiff import (
    ATOL,
    RTOL,
    _breakpoints,
    _colour_volumes,
    _incidence,
    stiff_advance,
    stiff_advance_into,
    stiff_advance_stats,
    stiff_work,
)

DATA = Path(__file__).resolve().parent / "data" / "rk4_reference_emu.npz"
NETWORK = DATA.with_name("rk4_reference_emu_air.toml")  # frozen copy of the vehicle network
R_GAS = 287.05
T0 = 293.15


@pytest.fixture(scope="module")
def ref():
    return dict(np.load(DATA))


@pytest.fixture(scope="module")
def emu():
    return load_network(NETWORK)


def _replay(net, t, U, y0, rtol=RTOL, atol=ATOL):
    """States and end-of-step link flows at the samples t [s] from stiff_advance, each macro
    step started with the h_last of the one before; also the stats."""
    Y = np.empty((len(t), len(y0)))
    Q = np.empty((len(t), len(net.links)))
    Y[0] = y0
    Q[0] = net.rhs(y0, U[0])[1]
    y, h = np.asarray(y0, float), 0.0
    stats = np.zeros(6, np.int64)
    for k in range(len(t) - 1):
        y, q, _, h = stiff_advance_stats(y, t[k + 1] - t[k], U[k], U[k + 1], net.arrays, rtol,
                                         atol, h, stats)
        Y[k + 1], Q[k + 1] = y, q
    return Y, Q, stats


def _inflow_from_accumulators(net, y):
    """Net mass [kg] each volume received according to the link accumulators of state y."""
    nv, nl = len(net.volumes), len(net.links)
    inflow = np.zeros(nv)
    for l in range(nl):
        pos, neg = y[nv + l], y[nv + nl + l]
        a, b, c = (int(x) for x in net.arrays[5][l, 1:4])
        moves = [(b, a, pos), (a, c, neg)] if c >= 0 else [(a, b, pos), (b, a, neg)]
        for src, dst, mass in moves:
            if src < nv:
                inflow[src] -= mass
            if dst < nv:
                inflow[dst] += mass
    return inflow


def _pressures(net, Y, U):
    nv, nn = len(net.volumes), len(net.node_index)
    P, T = np.empty(nn), np.empty(nn)
    out = np.empty((len(Y), nv))
    for k in range(len(Y)):
        node_states(Y[k, :nv].copy(), U[k], net.arrays, P, T)
        out[k] = P[:nv]
    return out


# ---------------------------------------------------------------------------------------------
def test_stage_derivatives_use_the_kernel_incidence(ref, emu):
    # the link-space -> state map used for the stages, the Jacobian and f_t gives the kernel's
    # RHS exactly from its own link flows (supply and exhaust paths, both flow signs)
    nn = len(emu.node_index)
    for k in range(0, len(ref["t"]), 7):
        y, u = ref["Y_adv"][k], ref["U"][k]
        dy, q = np.empty(len(y)), np.empty(len(emu.links))
        network_rhs(y, u, emu.arrays, dy, q, np.empty(nn), np.empty(nn))
        out = np.empty(len(y))
        _incidence(q, q, u, emu.arrays[5], len(emu.volumes), len(emu.links), out)
        np.testing.assert_allclose(out, dy, rtol=0, atol=1e-17)


def test_flows_at_the_same_inputs_are_the_full_right_hand_sides_flows(ref, emu):
    # the Jacobian's stepped calls keep the spring volumes and LV reference flows of the call
    # before (the same inputs): their link flows are those of a full right-hand side, to the
    # bit, at the stepped masses (both LV paths, LVs inside and outside the dead zone)
    nn, nl, nv = len(emu.node_index), len(emu.links), len(emu.volumes)
    rng = np.random.default_rng(3)
    for k in range(0, len(ref["t"]), 5):
        y, u = ref["Y_adv"][k], ref["U"][k]
        w = rhs_work(len(y), emu.arrays)
        P, T = np.empty(nn), np.empty(nn)
        q_full, q_same = np.empty(nl), np.empty(nl)
        network_rhs_into(y, u, emu.arrays, np.empty(len(y)), np.empty(nl), P, T, w)
        ys = y.copy()
        ys[:nv] *= 1.0 + 1e-3 * rng.standard_normal(nv)
        flows_same_inputs_into(ys, u, emu.arrays, q_same, P, T, w)
        network_rhs_into(ys, u, emu.arrays, np.empty(len(y)), q_full, P, T, rhs_work(len(y),
                                                                                      emu.arrays))
        assert np.array_equal(q_same, q_full)
        assert np.any(q_full != 0.0)
        # the inputs are those of the call before: other inputs passed in are not read
        flows_same_inputs_into(ys, u + 0.01, emu.arrays, q_same, P, T, w)
        assert np.array_equal(q_same, q_full)


def test_volume_colouring_separates_the_ports_of_every_link(emu):
    # one RHS per colour gives dq/dm: no link may have two volume ports of one colour
    # (the vehicle network is a chain spring-reservoir-DPV-reservoir-spring: 2 colours)
    nv = len(emu.volumes)
    colour, n_col = _colour_volumes(emu.arrays[5], nv)
    assert n_col == 2
    for ports in emu.arrays[5][:, 1:4]:
        vols = [int(p) for p in ports if 0 <= p < nv]
        assert len({int(colour[p]) for p in vols}) == len(vols)


def test_reused_work_arrays_give_the_allocating_integrator_to_the_bit(ref, emu):
    # the compiled march keeps one set of work arrays for all its macro steps: nothing may
    # carry over from one step to the next, so the replayed history (LV supply and exhaust,
    # both DPVs), integrated twice over in alternating order with one work set, must equal
    # the integrator that allocates afresh at every call, to the bit
    Y, Q, _ = _replay(emu, ref["t"], ref["U"], ref["y0"])
    t, U = ref["t"], ref["U"]
    w = stiff_work(len(ref["y0"]), U.shape[1], emu.arrays)
    stats = np.zeros(6, np.int64)
    order = list(range(0, len(t) - 1, 2)) + list(range(1, len(t) - 1, 2))
    h_in = np.empty(len(t))  # the h0 of each step in the replay: the h_last of the one before
    y, h = np.asarray(ref["y0"], float), 0.0
    for k in range(len(t) - 1):
        h_in[k] = h
        y, _, _, h = stiff_advance(y, t[k + 1] - t[k], U[k], U[k + 1], emu.arrays, RTOL, ATOL, h)
    for k in order:
        stiff_advance_into(Y[k].copy(), t[k + 1] - t[k], U[k], U[k + 1], emu.arrays, RTOL, ATOL,
                           h_in[k], stats, w)
        assert np.array_equal(w[0][0], Y[k + 1]), k
        assert np.array_equal(w[0][1], Q[k + 1]), k
    assert stats[3] > len(t)  # Jacobians were formed again and again in the same arrays


def test_mass_bookkeeping_is_exact(ref, emu):
    # 10 s with LV supply and exhaust and both DPVs: every volume's mass changes by exactly what
    # its link accumulators say it received, and the total by boundary supply - exhaust
    Y, _, _ = _replay(emu, ref["t"], ref["U"], ref["y0"])
    nv = len(emu.volumes)
    sup, exh = emu.boundary_exchange(Y[-1])
    assert sup > 0.05 and exh > 0.05  # both used (guards the value of the check)
    dm = Y[-1, :nv] - Y[0, :nv]
    np.testing.assert_allclose(dm, _inflow_from_accumulators(emu, Y[-1]), rtol=0,
                               atol=1e-10 * (sup + exh))
    assert abs(dm.sum() - (sup - exh)) <= 1e-10 * (sup + exh)


def test_mass_bookkeeping_from_exactly_zero_flow():
    # two equal volumes at the same pressure: the orifice flow is exactly 0 at the start while
    # its derivative is not, and its accumulators must still follow the masses
    net = build_network(
        [VolumeSpec("a", 0.05, 4e5, T0), VolumeSpec("b", 0.05, 4e5, T0)],
        [BoundarySpec("sup", 6e5, T0)],
        [LinkSpec("orf", "power_law", ("a", "b"), {"R": 1145.43, "beta": 0.59}),
         LinkSpec("src", "mass_source", ("sup", "b"), {"gain": 0.01}, input="u")], R_GAS)
    y0 = net.initial_state()
    assert net.rhs(y0, [1.0])[1][0] == 0.0
    Y, _, _ = _replay(net, np.array([0.0, 0.5]), np.array([[1.0], [1.0]]), y0)
    dm = Y[-1, :2] - y0[:2]
    assert dm[0] > 1e-3  # the orifice carried half of the source's 5 g
    np.testing.assert_allclose(dm, _inflow_from_accumulators(net, Y[-1]), rtol=0,
                               atol=1e-10 * np.abs(dm).sum())


def test_matches_rk4_1ms_on_replayed_history(ref, emu):
    # the stored 10 s input history (springs +-20 mm at 0.7-1.9 Hz, levers through the dead
    # zone into supply and exhaust, both DPVs flowing) replayed from the same start; the
    # reference is RK4 at h_a = 1 ms (PneumaticNetwork.advance)
    t, U = ref["t"], ref["U"]
    Y, Q, stats = _replay(emu, t, U, ref["y0"])
    P, P_rk4 = _pressures(emu, Y, U), _pressures(emu, ref["Y_adv"], U)
    assert np.max(np.abs(P - P_rk4) / P_rk4) < 1e-5
    scale = np.abs(ref["Q_adv"]).max(axis=0)
    assert np.all(np.max(np.abs(Q - ref["Q_adv"]), axis=0) <= 3e-3 * scale)
    assert stats[4] == 0  # no RK4 fallback
    assert stats[5] > len(t) - 1  # some macro steps were split at LV crossings


# ---------------------------------------------------------------------------------------------
def _linear_pair(R_o=None):
    """Two isothermal (kappa = 1, so P = R T m / V) rigid volumes a (0.04 m^3) and b
    (0.06 m^3) joined by a linear orifice (beta = 1) with eigenvalue about -650 1/s; a is filled
    from a 6 bar boundary through a slow linear link, b by a mass source gain * u(t)."""
    c_a, c_b = R_GAS * T0 / 0.04, R_GAS * T0 / 0.06
    R_o = R_o or (c_a + c_b) / 650.0
    R_f = c_a / 0.5
    net = build_network(
        [VolumeSpec("a", 0.04, 4e5, T0, 1.0), VolumeSpec("b", 0.06, 4e5, T0, 1.0)],
        [BoundarySpec("sup", 6e5, T0)],
        [LinkSpec("fill", "power_law", ("sup", "a"), {"R": R_f, "beta": 1.0}),
         LinkSpec("orf", "power_law", ("a", "b"), {"R": R_o, "beta": 1.0}),
         LinkSpec("src", "mass_source", ("sup", "b"), {"gain": 0.01}, input="u")],
        R_GAS)
    A = np.array([[-c_a / R_f - c_a / R_o, c_b / R_o], [c_a / R_o, -c_b / R_o]])
    return net, A, 6e5 / R_f


def _exact_pair(A, f_sup, m0, t, u, gain=0.01):
    """Exact masses [kg] at the samples t of m' = A m + (f_sup, gain u(t)), u linear between
    the samples: the augmented linear system w = (m, 1, t) through expm."""
    out = [np.asarray(m0, float)]
    for k in range(len(t) - 1):
        H = t[k + 1] - t[k]
        slope = (u[k + 1] - u[k]) / H
        M = np.zeros((4, 4))
        M[:2, :2] = A
        M[:2, 2] = (f_sup, gain * u[k])
        M[1, 3] = gain * slope
        M[3, 2] = 1.0
        w = expm(M * H) @ np.concatenate((out[-1], [1.0, 0.0]))
        out.append(w[:2])
    return np.array(out)


def test_linear_pair_matches_closed_form_and_converges_in_rtol():
    net, A, f_sup = _linear_pair()
    assert np.min(np.linalg.eigvals(A).real) < -600.0  # stiff: RK4 needs h_a < ~4 ms
    t = np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0])
    u = np.array([0.0, 1.0, 1.0, -0.5, 0.3, 0.3, 0.0])[:, None]
    y0 = net.initial_state({"a": 5e5, "b": 3e5})
    exact = _exact_pair(A, f_sup, y0[:2], t, u[:, 0])
    errs = []
    for rtol in (1e-4, 1e-6, 1e-8):
        Y, _, stats = _replay(net, t, u, y0, rtol, 1e-12)
        errs.append(np.max(np.abs(Y[:, :2] - exact) / exact))
        sup, exh = net.boundary_exchange(Y[-1])
        assert Y[-1, :2].sum() - y0[:2].sum() == pytest.approx(sup - exh, rel=1e-12, abs=1e-15)
        if rtol == 1e-6:  # L-stable steps far beyond the explicit limit
            assert stats[0] < 120 and stats[4] == 0
    assert errs[0] < 1e-4 and errs[1] < 1e-6 and errs[2] < 1e-8
    assert errs[0] > errs[1] > errs[2]


def test_first_step_resolves_the_fast_transient():
    # a macro step that starts 2 bar from the orifice equilibrium: the first step is capped
    # near 2 / |lambda| whatever h0, so a huge h0 gives the same answer as a small one, in
    # fewer steps than RK4 at 1 ms (500) and with the last ones far beyond its 4 ms limit
    net, A, f_sup = _linear_pair()
    y0 = net.initial_state({"a": 5e5, "b": 3e5})
    u0, u1 = np.array([0.2]), np.array([0.8])
    exact = _exact_pair(A, f_sup, y0[:2], np.array([0.0, 0.5]), np.array([0.2, 0.8]))[-1]
    for h0 in (1e-4, 0.5):
        y, _, n, h_last = stiff_advance(y0, 0.5, u0, u1, net.arrays, RTOL, ATOL, h0)
        assert np.max(np.abs(y[:2] - exact) / exact) < 10 * RTOL
        assert 1 <= n < 250 and 0.05 < h_last <= 0.5


# ---------------------------------------------------------------------------------------------
DZ = 0.02


def _lv_rig():
    """A spring (0.04 m^3) with its reservoir (0.06 m^3, vehicle orifice) and an LV whose
    characteristic JUMPS at the dead-zone edge (to +-2 g/s at +-theta_dz), so a step that
    straddles a crossing would be visibly wrong."""
    return build_network(
        [VolumeSpec("s", 0.04, 4.7e5, T0), VolumeSpec("r", 0.06, 4.7e5, T0)],
        [BoundarySpec("mr", 8.8e5, T0), BoundarySpec("atm", 101325.0, T0)],
        [LinkSpec("orf", "power_law", ("s", "r"), {"R": 1145.43, "beta": 0.59}),
         LinkSpec("lv", "levelling_valve", ("s", "mr", "atm"),
                  {"theta_dz": DZ, "P_sup_up": 8.8e5, "P_sup_dn": 4.7e5, "P_ex_up": 4.7e5,
                   "P_ex_dn": 101325.0}, input="theta",
                  table=([-0.5, -0.1, -DZ, DZ, 0.1, 0.5],
                         [-0.005, -0.005, -0.002, 0.002, 0.01, 0.01]))],
        R_GAS)


def _theta(t):
    return -0.05 + 0.1 * t  # crosses -theta_dz at 0.3 s and +theta_dz at 0.7 s


def test_breakpoints_are_the_dead_zone_crossings():
    net = _lv_rig()
    link_i, link_f, tab_x, tab_n = (net.arrays[k] for k in (5, 6, 7, 9))
    s = _breakpoints(np.array([_theta(0.0)]), np.array([_theta(1.0)]), link_i, link_f, tab_x,
                     tab_n)
    np.testing.assert_allclose(s, [0.0, 0.3, 0.7, 1.0], atol=1e-14)
    # a table knot outside the dead zone is a breakpoint too; none for a constant angle
    s = _breakpoints(np.array([0.05]), np.array([0.15]), link_i, link_f, tab_x, tab_n)
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0], atol=1e-14)
    s = _breakpoints(np.array([0.05]), np.array([0.05]), link_i, link_f, tab_x, tab_n)
    np.testing.assert_allclose(s, [0.0, 1.0])


@pytest.mark.parametrize("grid", [
    [0.0, 1.0],                          # both crossings inside one macro step
    [0.0, 0.25, 0.5, 0.75, 1.0],         # crossings inside the 2nd and 3rd steps
    [0.0, 0.1, 0.35, 0.6, 0.85, 1.0],    # other offsets
    [0.0, 0.29, 0.31, 0.69, 0.71, 1.0],  # crossings mid-way in short steps
])
def test_dead_zone_crossing_is_independent_of_where_it_falls(grid):
    net = _lv_rig()
    y0 = net.initial_state()
    # reference: RK4 at 20 us on macro steps that end at the crossings, their end angles held
    # 1e-12 rad inside so that no RK4 stage sees the flow of the other side of the jump
    y_ref = y0
    for a, b in ((0.0, 0.3), (0.3, 0.7), (0.7, 1.0)):
        y_ref, _ = rk4_advance(y_ref, b - a, round((b - a) / 2e-5),
                               np.array([_theta(a) + 1e-12]), np.array([_theta(b) - 1e-12]),
                               net.arrays)
    t = np.array(grid)
    Y, _, _ = _replay(net, t, _theta(t)[:, None], y0)
    m, m_ref = Y[-1, :2], y_ref[:2]
    assert np.max(np.abs(m - m_ref) / m_ref) < 1e-7
    # both LV paths carried flow (exhaust before 0.3 s, supply after 0.7 s) and its
    # accumulators (M+ supply, M- exhaust; not error-controlled, so compared on the scale of
    # the masses) agree with the reference too
    lv = [3, 5]
    assert np.all(Y[-1, lv] > 1e-4)
    np.testing.assert_allclose(Y[-1, lv], y_ref[lv], rtol=0, atol=1e-8 * m_ref.sum())
