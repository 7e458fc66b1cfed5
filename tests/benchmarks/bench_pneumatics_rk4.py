"""Benchmark of the RK4 air-network kernel used by the co-simulation (not collected by pytest).

    .venv/bin/python tests/benchmarks/bench_pneumatics_rk4.py

Prints, for the 4-spring vehicle network of solver/parameter_sets/narrow_gauge_emu_air.toml
(8 volumes, 10 links, 28 states), the time per RK4 step of ``rk4_advance`` itself (H = 0.1 s,
n_sub = 100) and through ``PneumaticNetwork.advance`` with macro steps of 0.1 s and 0.5 s at
h_a = 1e-3 s (the co-simulation's h_v_transition and h_v_max), once with the levelling valves
open (supply on the right, exhaust on the left) and once with them in their dead zone, the
extra cost of one open-LV evaluation, the fixed cost of one ``advance`` call, the time of one
``network_rhs`` call from Python, and the projected air time of the 180 000-step single-curve
run and of a 2 million-step 20 km route. Best of several repeats (the machine is shared);
figures only, nothing is asserted.

Measured on 2026-12-13 (2 shared cores, load ~2): before the kernel rework (commit 3f74bb9)
7.06 us per RK4 step with the LVs open; after it about 1.1-1.3 us. On 2026-12-17 (load < 1,
best of 40, the kernel of commit 3fee1bb and the new one in one process, interleaved):
rk4_advance 2.14 -> 1.54 us per RK4 step with the LVs closed and 2.79 -> 1.87 us with them
open, after the power tables (solver/pneumatics/power_table.py) and the input blocks of the
kernel; the recorded calls of the single-curve run 1.9 -> 1.2 us per step.
"""

from __future__ import annotations

import time

import numpy as np

from solver.pneumatics.network import load_network, network_rhs, parameter_file, rk4_advance

H_A = 1e-3


def _best(f, repeat: int = 15) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def _inputs(net, theta: float) -> tuple[np.ndarray, np.ndarray]:
    nu = len(net.input_names)
    u_n, u_np1 = np.zeros(nu), np.zeros(nu)
    for j in range(1, 5):
        side = 1.0 if j in (1, 3) else -1.0
        u_n[net.input_index[f"spring{j}.d_a"]] = 0.005 * j
        u_np1[net.input_index[f"spring{j}.d_a"]] = -0.005 * j
        u_n[net.input_index[f"lv{j}.theta"]] = side * theta
        u_np1[net.input_index[f"lv{j}.theta"]] = side * 1.5 * theta
    return u_n, u_np1


def _per_step(net, y0, u_n, u_np1, H: float, n_calls: int) -> float:
    def run():  # each call from y0, so every repeat times the same pressures and valve states
        for _ in range(n_calls):
            net.advance(y0, 0.0, H, u_n, u_np1, H_A)
    return _best(run) / (n_calls * round(H / H_A))


def main() -> None:
    net = load_network(parameter_file("narrow_gauge_emu_air.toml"))
    y0 = net.initial_state({"spring1.b": 5.5e5, "spring2.b": 3.9e5})
    u_open = _inputs(net, 0.06)   # 3.4 .. 5.2 deg: LV flows on all four springs
    u_closed = _inputs(net, 0.0)  # dead zone: no LV flow
    net.advance(y0, 0.0, 0.01, *u_open, H_A)  # compile / load the cache
    print(f"vehicle network narrow_gauge_emu_air.toml: {len(net.volumes)} volumes, "
          f"{len(net.links)} links, {len(y0)} states, h_a = {H_A:g} s")
    step = {}
    for label, u in (("LVs open", u_open), ("LVs closed", u_closed)):
        for H, n_calls in ((0.1, 500), (0.5, 100)):
            s = _per_step(net, y0, *u, H, n_calls)
            step[label, H] = s
            print(f"advance, {label:10s}, H = {H:g} s: {1e6 * s:.3f} us per RK4 step "
                  f"({1e9 * s / 4:.0f} ns per RHS)")
    for label, (u_n, u_np1) in (("LVs open", u_open), ("LVs closed", u_closed)):
        def direct(u_n=u_n, u_np1=u_np1):
            for _ in range(20):
                rk4_advance(y0, 0.1, 100, u_n, u_np1, net.arrays)
        s = _best(direct, 30) / 2000
        print(f"rk4_advance, {label:10s}, H = 0.1 s, n_sub = 100: {1e6 * s:.3f} us per RK4 step")
    d_lv = (step["LVs open", 0.5] - step["LVs closed", 0.5]) / 16
    print(f"extra cost of one open-LV evaluation: {1e9 * d_lv:.1f} ns (4 LVs x 4 stages)")
    fixed = _best(lambda: [net.advance(y0, 0.0, H_A, *u_open, H_A) for _ in range(2000)]) / 2000
    print(f"advance with one RK4 step (fixed cost of a call): {1e6 * fixed:.1f} us")
    nn = len(net.node_index)
    dy, q = np.empty_like(y0), np.empty(len(net.links))
    P, T = np.empty(nn), np.empty(nn)
    u = u_open[0]
    rhs = _best(lambda: [network_rhs(y0, u, net.arrays, dy, q, P, T) for _ in range(2000)])
    print(f"network_rhs called from Python: {1e6 * rhs / 2000:.2f} us per call")
    s = step["LVs open", 0.5]
    print(f"projected air time (LVs open): single curve (180 000 RK4 steps) {180_000 * s:.2f} s,"
          f" 20 km route (2 000 000 RK4 steps) {2_000_000 * s:.2f} s")


if __name__ == "__main__":
    main()
