"""``railviz bench``: wall times against the performance budgets (printed, never asserted).

Each scenario runs once to warm the numba and contact-table caches, then ``--repeat`` times;
the best time is reported beside its budget. Optional parts: the dynamic reference (ratio),
the web-app rerun latency, the recording overhead and the sweep throughput.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SAMPLES = Path(__file__).resolve().parents[2] / "sample_tracks"
CASES = [  # (label, scenario file, budget [s], overrides)
    ("stationary rig", "stationary_rig.toml", 0.25, {}),
    ("single curve R160", "single_curve_r160.toml", 0.25, {}),
    ("20 km route", "long_route_20km.toml", 1.5, {}),
]
ROUTE = "long_route_20km.toml"
KEYS = {"stationary rig": "rig", "single curve R160": "single_curve", "20 km route": "route"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="print wall times of the shipped scenarios against their budgets",
                       description="Run the shipped scenarios with warm caches and print their "
                       "wall times beside the budgets (rig <= 0.25 s, single curve <= 0.25 s, "
                       "20 km route <= 1.5 s), plus optional parts. Nothing is asserted. --json "
                       "times every part (80 km route, dynamic ratio, controlled/explicit "
                       "exchange, web-app rerun, peak RSS) and prints one JSON object.")
    p.add_argument("--repeat", type=int, default=2, help="timed runs per case (best is shown)")
    p.add_argument("--quick", action="store_true", help="single curve only, one timed run")
    p.add_argument("--app", action="store_true", help="also time the web-app rerun (<= 1.5 s)")
    p.add_argument("--rrd", action="store_true", help="also time writing the route's .rrd")
    p.add_argument("--dynamic", action="store_true", help="also run the dynamic reference")
    p.add_argument("--sweep", action="store_true", help="also measure sweep throughput")
    p.add_argument("--json", action="store_true", help="time every part (cases, route_x4_s, "
                   "scaling_x4, dynamic_ratio, controlled_over_explicit, app_rerun_s, peak RSS) "
                   "and print them as one JSON object")
    p.add_argument("--no-dynamic", action="store_true", help="with --json: skip the dynamic "
                   "reference (slow)")
    p.set_defaults(func=run)


def _time(fn, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _time_cpu(fn, repeat: int) -> tuple[float, float, object]:
    """Best wall and best process CPU time [s] of ``repeat`` calls."""
    wall = cpu = float("inf")
    out = None
    for _ in range(max(1, repeat)):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu, out


def repeated_route(n: int, directory: Path) -> Path:
    """A scenario file of the 20 km route with its track elements repeated ``n`` times."""
    from solver.datafile import read_toml
    from solver.scenario import dumps_toml

    data = read_toml(SAMPLES / ROUTE)
    data["track"]["elements"] = list(data["track"]["elements"]) * n
    data["scenario"]["name"] = f"{data['scenario']['name']} x{n}"
    out = Path(directory) / f"route_x{n}.toml"
    out.write_text(dumps_toml(data), encoding="utf-8")
    return out


_RSS_SNIPPET = """
import resource, sys
from solver import load_scenario, simulate
sc = load_scenario(sys.argv[1])
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
sol = simulate(sc)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
arrays = sum(v.nbytes for v in sol.data.values())
print(base, peak, arrays, len(sol))
"""


def peak_rss(path: Path) -> dict[str, float]:
    """Peak RSS [MB] of a fresh process running the scenario, before and after the run, and the
    size of the solution arrays [MB]."""
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", _RSS_SNIPPET, str(path)], capture_output=True,
                         text=True, cwd=root, check=True)
    base, peak, arrays, n = out.stdout.split()[-4:]
    return {"rss_base_mb": int(base) / 1024, "rss_peak_mb": int(peak) / 1024,
            "solution_mb": int(arrays) / 2**20, "rows": int(n)}


def run_json(args: argparse.Namespace) -> int:
    """Every part timed in this one process (warm caches), printed as one JSON object."""
    from solver import load_scenario, simulate

    repeat = max(1, args.repeat)
    res: dict[str, object] = {}
    for label, fname, budget, ov in CASES:
        sc = load_scenario(SAMPLES / fname, **ov)
        simulate(sc)
        wall, cpu, sol = _time_cpu(lambda sc=sc: simulate(sc), repeat)
        k = KEYS[label]
        res[f"{k}_s"], res[f"{k}_cpu_s"], res[f"{k}_steps"] = wall, cpu, len(sol)
        res[f"{k}_budget_s"] = budget
    with tempfile.TemporaryDirectory() as td:
        x4 = repeated_route(4, Path(td))
        sc4 = load_scenario(x4)
        wall, cpu, sol = _time_cpu(lambda: simulate(sc4), 1)
        res["route_x4_s"], res["route_x4_cpu_s"], res["route_x4_steps"] = wall, cpu, len(sol)
        res["scaling_x4"] = wall / float(res["route_s"])
        res["scaling_x4_cpu"] = cpu / float(res["route_cpu_s"])
        if not args.quick:
            r1, r4 = peak_rss(SAMPLES / ROUTE), peak_rss(x4)
            res["rss_route"], res["rss_route_x4"] = r1, r4
            res["rss_growth_x4_mb"] = r4["rss_peak_mb"] - r1["rss_peak_mb"]
            res["solution_growth_x4_mb"] = r4["solution_mb"] - r1["solution_mb"]
    curve = SAMPLES / "single_curve_r160.toml"
    scs = {ex: load_scenario(curve, **{"solver.exchange": ex}) for ex in ("explicit", "controlled")}
    for sc in scs.values():
        simulate(sc)
    times = {ex: (math.inf, math.inf) for ex in scs}
    for _ in range(max(repeat, 5)):  # interleaved: a slow spell of a shared machine hits both
        for ex, sc in scs.items():
            wall, cpu, _ = _time_cpu(lambda sc=sc: simulate(sc), 1)
            times[ex] = (min(times[ex][0], wall), min(times[ex][1], cpu))
    res["controlled_s"], res["explicit_s"] = times["controlled"][0], times["explicit"][0]
    res["controlled_over_explicit"] = times["controlled"][0] / times["explicit"][0]
    res["controlled_over_explicit_cpu"] = times["controlled"][1] / times["explicit"][1]
    if not args.no_dynamic:
        sc = load_scenario(curve)
        qs_wall, qs_cpu, _ = _time_cpu(lambda: simulate(sc), repeat)
        simulate(sc, method="dynamic")  # warm
        dyn_wall, dyn_cpu, _ = _time_cpu(lambda: simulate(sc, method="dynamic"), 1)
        res["dynamic_s"], res["dynamic_cpu_s"] = dyn_wall, dyn_cpu
        res["dynamic_ratio"] = dyn_wall / qs_wall
        res["dynamic_ratio_cpu"] = dyn_cpu / qs_cpu
    try:
        from railviz.app import bench_value_change
    except ImportError:
        res["app_rerun_s"] = None
    else:
        with contextlib.redirect_stdout(sys.stderr):  # the server's banner: stdout is the JSON
            t = bench_value_change(simulate)
        res["app_rerun_s"] = min(t) if t else None
    print(json.dumps(res, indent=2))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.json:
        return run_json(args)
    from solver import load_scenario, simulate

    cases = CASES[1:2] if args.quick else CASES
    repeat = 1 if args.quick else args.repeat
    print(f"{'case':<22} {'steps':>6} {'wall [s]':>9} {'budget [s]':>10}  verdict   (paper: QS)")
    paper = {"stationary rig": 5.4, "single curve R160": 7.0, "20 km route": 80.0}
    route_sol = None
    for label, fname, budget, ov in cases:
        sc = load_scenario(SAMPLES / fname, **ov)
        simulate(sc)  # warm caches
        wall, sol = _time(lambda sc=sc: simulate(sc), repeat)
        verdict = "ok" if wall <= budget else "OVER"
        print(f"{label:<22} {len(sol):>6} {wall:>9.2f} {budget:>10.1f}  {verdict:<8}  "
              f"({paper[label]:.1f} s)")
        if label == "20 km route":
            route_sol = (sol, wall)
    if args.rrd and route_sol is not None:
        import tempfile

        from railviz.outputs.rerun_log import write_rrd

        sol, wall = route_sol
        with tempfile.TemporaryDirectory() as td:
            t0 = time.perf_counter()
            write_rrd(sol, Path(td) / "r.rrd")
            w = time.perf_counter() - t0
        print(f"{'20 km .rrd write':<22} {len(sol):>6} {w:>9.2f} {0.1 * wall:>10.2f}  "
              f"{'ok' if w <= 0.1 * wall else 'OVER':<8}  (10 % of the solve)")
    if args.dynamic:
        try:
            from railviz.cli.compare import bench as compare_bench
        except ImportError:
            print("dynamic reference: not available in this build")
        else:
            compare_bench()
    if args.app:
        from railviz.app import bench_value_change

        times = bench_value_change(simulate)
        best = min(times) if times else float("nan")
        print(f"{'web app rerun':<22} {'':>6} {best:>9.2f} {1.5:>10.1f}  "
              f"{'ok' if best <= 1.5 else 'OVER':<8}  (value change -> plots)")
    if args.sweep:
        from railviz.sweeps import bench_throughput

        bench_throughput(SAMPLES / "sweep_lv_random.toml", runs=8, workers=(1, 2))
    return 0
