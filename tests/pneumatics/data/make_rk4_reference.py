"""Regenerate ``rk4_reference_emu.npz``: a 10 s run of the narrow-gauge EMU air network.

    .venv/bin/python tests/pneumatics/data/make_rk4_reference.py

The stored file was made on 2026-12-13 with the network code of commit 3f74bb9 (issue 3, before
the RK4 performance rework; regenerated with that code and the frozen network file, bit for bit
the same), so ``test_pneumatics_rk4_reference.py`` checks that the reworked
kernels give the same results to rounding. Do NOT regenerate it with changed kernels unless the
physics was changed on purpose (then say so in the commit).

To run it with the old code, put a copy of the solver package whose pneumatics/*.py come from
``git show 3f74bb9:solver/pneumatics/<file>`` first on PYTHONPATH.

Run: rk4_reference_emu_air.toml (a frozen copy of
solver/parameter_sets/narrow_gauge_emu_air.toml as of 12:53 UTC that day, LV characteristic
0.01 kg/s at 6 deg), 10 s, irregular macro steps of about 50 ms (20 .. 80 RK4 steps of h <= h_a
= 1e-3 s each), spring deflections +-20 mm at different frequencies, lever angles sweeping
through the dead zone into supply and exhaust (LV supply and exhaust paths both used),
reservoirs 3b/4b started 200 kPa apart so dpv2 flows from the start, 1b/2b 130 kPa apart so dpv1
opens once the LVs have pushed the right and left sides apart (each DPV flows during 6-10 % of
the samples). Stores the inputs, the initial state,
and the states, link flows and node pressures at the samples from
``PneumaticNetwork.simulate`` and from a loop of ``PneumaticNetwork.advance``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from solver.pneumatics.network import load_network

HERE = Path(__file__).resolve().parent
OUT = HERE / "rk4_reference_emu.npz"
NETWORK = HERE / "rk4_reference_emu_air.toml"  # frozen copy of narrow_gauge_emu_air.toml
H_A = 1e-3


def reference_inputs(net) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t [s], U (n_t, n_u) in SI, y0) of the reference run."""
    rng = np.random.default_rng(20261213)
    t = np.concatenate(([0.0], np.cumsum(rng.uniform(0.02, 0.08, 400))))
    t = t[t <= 10.0]
    t[-1] = 10.0
    U = np.zeros((len(t), len(net.input_names)))
    for j in range(1, 5):
        d = net.input_index[f"spring{j}.d_a"]
        U[:, d] = 0.02 * np.sin(2.0 * np.pi * (0.3 + 0.4 * j) * t + j)
        th = net.input_index[f"lv{j}.theta"]
        side = 1.0 if j in (1, 3) else -1.0  # right springs supplied, left exhausted, mostly
        U[:, th] = side * 0.12 * np.sin(2.0 * np.pi * 0.15 * t + 0.3 * j) + side * 0.05
    y0 = net.initial_state({"spring1.a": 5.3e5, "spring1.b": 5.4e5, "spring2.a": 4.2e5,
                            "spring2.b": 4.1e5, "spring3.a": 5.0e5, "spring3.b": 5.8e5,
                            "spring4.b": 3.8e5}, u=U[0])
    return t, U, y0


def main() -> None:
    net = load_network(NETWORK)
    t, U, y0 = reference_inputs(net)
    res = net.simulate(t, U, y0, H_A)
    Y_adv = np.empty_like(res.y)
    Q_adv = np.empty_like(res.q)
    Y_adv[0], Q_adv[0] = y0, res.q[0]
    y = y0
    for k in range(len(t) - 1):
        y, q = net.advance(y, t[k], t[k + 1], U[k], U[k + 1], H_A)
        Y_adv[k + 1], Q_adv[k + 1] = y, q
    tmp = OUT.with_suffix(".tmp.npz")
    np.savez(tmp, t=t, U=U, y0=y0, h_a=H_A, Y=res.y, Q=res.q, P=res.P, T=res.T, Y_adv=Y_adv,
             Q_adv=Q_adv)
    os.replace(tmp, OUT)
    print(f"wrote {OUT} ({len(t)} samples)")


if __name__ == "__main__":
    main()
