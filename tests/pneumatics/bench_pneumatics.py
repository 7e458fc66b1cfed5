"""Benchmark of the compiled air network (not collected by pytest; run it directly).

    .venv/bin/python tests/pneumatics/bench_pneumatics.py

Prints RK4 steps per second of the 4-spring vehicle network through ``simulate`` and through
the per-macro-step ``advance`` call the co-simulation will use, and of the quarter car.
"""

from __future__ import annotations

import time

import numpy as np

from solver.pneumatics.network import vehicle_air_suspension
from solver.pneumatics.quarter_car import load_pacini_spring, step_response


def main() -> None:
    net = vehicle_air_suspension()
    n_t, h_a = 2001, 1e-4
    t = np.linspace(0.0, 20.0, n_t)
    U = np.zeros((n_t, 8))
    U[:, :4] = 0.01 * np.sin(t)[:, None]
    U[:, 4:] = 0.1 * np.sin(0.5 * t)[:, None]
    y0 = net.initial_state(u=U[0])
    net.simulate(t[:3], U[:3], y0, h_a)  # compile / load cache
    t0 = time.perf_counter()
    net.simulate(t, U, y0, h_a)
    dt = time.perf_counter() - t0
    n = (t[-1] - t[0]) / h_a
    print(f"vehicle network simulate: {n:.0f} RK4 steps in {dt:.3f} s -> {n / dt:,.0f} steps/s")
    y = y0
    t0 = time.perf_counter()
    for k in range(n_t - 1):  # macro steps of 10 ms with 100 RK4 steps each
        y, _ = net.advance(y, t[k], t[k + 1], U[k], U[k + 1], h_a)
    dt = time.perf_counter() - t0
    print(f"vehicle network advance (h_v = 10 ms, h_a = 0.1 ms): {n_t - 1} macro steps in "
          f"{dt:.3f} s -> {(n_t - 1) / dt:,.0f} macro steps/s")
    sp = load_pacini_spring()
    step_response(sp, 1e-8, t_end=0.1)
    t0 = time.perf_counter()
    step_response(sp, 1e-8, t_end=5.0, h_a=1e-4)
    dt = time.perf_counter() - t0
    print(f"quarter car 5 s at h_a = 0.1 ms: {dt:.3f} s -> {5e4 / dt:,.0f} steps/s")


if __name__ == "__main__":
    main()
