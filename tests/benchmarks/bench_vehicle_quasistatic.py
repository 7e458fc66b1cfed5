"""Benchmark of the quasi-static vehicle solver (not collected by pytest; run it directly).

    .venv/bin/python tests/benchmarks/bench_vehicle_quasistatic.py [--profiles conical]

Prints the time of one residual, one Jacobian, one quasi-static step, the single curve and the
20 km route of sample_tracks/ marched with fixed air-spring forces (DESIGN §11 budgets:
single curve <= 1 s, 20 km route <= 10 s, both including the pneumatics of the next issue).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from solver import load_track
from solver.vehicle import QuasiStaticModel, march_route, steady_curving

ROOT = Path(__file__).resolve().parents[2]


def _time(f, n):
    f()
    t = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t) / n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--profiles", default=None, help="contact pair (default: the vehicle's)")
    ap.add_argument("--ds", type=float, default=1.0, help="step of the carbody [m]")
    args = ap.parse_args()
    m = QuasiStaticModel("narrow_gauge_emu", profiles=args.profiles)
    r = steady_curving(m, 600.0, 0.05, 15.0)
    t_res = _time(lambda: m.residual(r.q, r.frames), 2000)
    t_jac = _time(lambda: m.jacobian(r.q, r.frames), 50)
    print(f"profiles: {m.profiles}")
    print(f"residual:            {t_res * 1e6:8.1f} us")
    print(f"jacobian (70 res.):  {t_jac * 1e6:8.1f} us")
    for name in ("single_curve_r160.toml", "long_route_20km.toml"):
        tr = load_track(ROOT / "sample_tracks" / name)
        march_route(m, tr, ds=args.ds, s_end=min(tr.length - 10.0, 60.0))  # warm caches
        t0 = time.perf_counter()
        try:
            res = march_route(m, tr, ds=args.ds)
        except Exception as err:  # report and go on with the next route
            print(f"{name}: failed after {time.perf_counter() - t0:.2f} s: {err}")
            continue
        wall = time.perf_counter() - t0
        n = len(res.s) - 1
        print(f"{name}: {tr.length / 1e3:.2f} km, {n} steps of {args.ds:g} m: {wall:.2f} s "
              f"({wall / n * 1e3:.3f} ms/step, {np.mean(res.iterations[1:]):.2f} Newton "
              f"iterations/step, {int(res.jacobians.sum())} Jacobians)")


if __name__ == "__main__":
    main()
