"""Benchmark: contact evaluation for all eight wheels of one vehicle state (printed, not asserted).

Run: ``.venv/bin/python tests/contact/bench_contact.py``. Per vehicle state: 4 wheelsets x
(contact_kernel: 2 wheels x 2 patches) and, for every patch, creepages + creep force.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from solver.contact import (
    OUT_FIELDS,
    contact_kernel,
    creep_force_kernel,
    creepages,
    law_code,
    standard_pair,
    wheelset_contact,
)


@njit(cache=True)
def vehicle_contact(arrays, q, r0, V, kappa, law, mu, G, out, forces):
    """q[k] = (y, z, roll, y_dot, psi, psi_dot) of wheelset k; forces[k, side, patch, 3]."""
    for k in range(q.shape[0]):
        y, z, roll, y_dot, psi, psi_dot = q[k, 0], q[k, 1], q[k, 2], q[k, 3], q[k, 4], q[k, 5]
        contact_kernel(arrays, y, z, roll, out[k])
        for side in range(2):
            for p in range(2):
                o = out[k, side, p]
                if o[0] > 0.5:
                    xi, eta, phi = creepages(side, V, kappa, o[4], r0, o[5], o[3], y, y_dot, psi,
                                             psi_dot, 0.0, 0.0)
                    Fx, Fy, Mz = creep_force_kernel(law, o[2], o[6], o[7], o[8], o[9], o[10],
                                                    o[11], xi, eta, phi, mu, G)
                    forces[k, side, p, 0] = Fx
                    forces[k, side, p, 1] = Fy
                    forces[k, side, p, 2] = Mz
                else:
                    forces[k, side, p, 0] = 0.0
                    forces[k, side, p, 1] = 0.0
                    forces[k, side, p, 2] = 0.0



def main() -> None:
    table = standard_pair("s1002_uic60_1435")
    arrays = table.arrays
    q = np.array([[0.002, -3e-4, 0.0, 0.0, 1e-3, 0.0], [0.004, -2e-4, 1e-4, 0.0, -1e-3, 0.0],
                  [-0.001, -3e-4, 0.0, 0.0, 2e-3, 0.0], [0.0055, -1e-4, 2e-4, 0.0, 0.0, 0.0]])
    out = np.zeros((4, 2, 2, len(OUT_FIELDS)))
    forces = np.zeros((4, 2, 2, 3))
    for name in ("levi_chartet", "johnson_vermeulen", "polach"):
        code = law_code(name)
        vehicle_contact(arrays, q, table.r0, 10.0, 1 / 160, code, 0.3, table.G, out, forces)
        n = 20000
        t0 = time.perf_counter()
        for _ in range(n):
            vehicle_contact(arrays, q, table.r0, 10.0, 1 / 160, code, 0.3, table.G, out, forces)
        dt = (time.perf_counter() - t0) / n
        print(f"compiled, 8 wheels (4 wheelsets, contact + creep, {name:17s}): "
              f"{dt * 1e6:6.2f} us per vehicle state (incl. Python call overhead)")
    t0 = time.perf_counter()
    n = 2000
    for _ in range(n):
        for k in range(4):
            wheelset_contact(table, q[k, 0], q[k, 1], q[k, 2])
    print(f"Python API wheelset_contact, 4 wheelsets: {(time.perf_counter() - t0) / n * 1e6:6.1f} "
          "us per vehicle state")
    t0 = time.perf_counter()
    standard_pair("s1002_uic60_1435", use_cache=False)
    print(f"table build S1002/UIC60 (961 y points, no cache): {time.perf_counter() - t0:.2f} s")
    t0 = time.perf_counter()
    standard_pair("s1002_uic60_1435")
    print(f"table load from cache: {(time.perf_counter() - t0) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
