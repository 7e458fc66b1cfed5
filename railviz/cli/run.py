"""``railviz run SCENARIO``: headless run writing Parquet, summary, figures (and .rrd).

Output goes to ``exports/<scenario>-<timestamp>/`` (or ``--out DIR``): the folder is filled
under a temporary name and renamed when complete, so a folder that exists is whole. A scenario
with LV offsets is also run with zero offsets (``zero_offset.parquet``), the baseline the
figures draw dashed. Timings go to summary.json only, and the Parquet metadata name the
scenario file by its file name (not the path as typed), so two identical runs give
byte-identical Parquet files from any working folder (``railviz run <bundle>/scenario.toml``
reproduces a web-app bundle's ``solution.parquet``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from railviz.cli.checks import check_out_folder, port_arg, seconds_arg
from solver import RailvizError, key_figures, load_scenario, simulate
from solver.limits import cant_deficiency_warnings, lift_words
from solver.scenario import parse_override
from solver.summary import json_ready, lv_dead_zone, summary_document


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run", help="run a scenario headless: Parquet, summary.json, figures, optional .rrd",
        description="Run a scenario file and write solution.parquet (one row per vehicle step, SI "
        "units), summary.json (inputs and key figures with units) and PNG figures into "
        "exports/<scenario>-<timestamp>/. A scenario with LV offsets is also run with zero "
        "offsets (zero_offset.parquet), drawn dashed in the figures. The model is described in "
        "docs/model.md.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("scenario", type=Path,
                   help="scenario file (TOML), e.g. sample_tracks/single_curve_r160.toml")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key, e.g. --set solver.air_method=rk4 "
                   "--set solver.h_a=5e-4 --set 'lv.offset_deg=[1,-1,-1,1]'")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: exports/<scenario>-<timestamp>)")
    p.add_argument("--method", choices=("quasi-static", "dynamic"), default="quasi-static",
                   help="quasi-static: the co-simulation of the paper (fast); dynamic: the dynamic "
                   "reference model with inertia (slow, for checks)")
    p.add_argument("--no-zero-offset", action="store_true",
                   help="skip the second run with zero LV offsets (the dashed baseline)")
    p.add_argument("--rrd", action="store_true", help="also write recording.rrd (Rerun)")
    p.add_argument("--rerun-serve", nargs="?", const=9876, type=port_arg, metavar="PORT",
                   help="stream live to a Rerun gRPC server on 127.0.0.1:PORT (default 9876, 0 = "
                   "free port) and serve the Rerun web viewer on 127.0.0.1 (URL printed)")
    p.add_argument("--rerun-web-port", type=port_arg, default=9090, metavar="PORT",
                   help="port of the web viewer served with --rerun-serve (default 9090, 0 = free)")
    p.add_argument("--rerun-linger", type=seconds_arg, default=1.0, metavar="SECONDS",
                   help="with --rerun-serve: keep serving this long after the run so that viewers "
                   "receive everything (default 1 s; Ctrl-C ends it early)")
    p.add_argument("--rerun-connect", metavar="URL", type=rerun_url_arg,
                   help="push live to a running Rerun viewer, e.g. rerun+http://127.0.0.1:9876/proxy")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def rerun_url_arg(text: str) -> str:
    """A Rerun viewer address: rerun+http://HOST:PORT/proxy (or rerun+https://, rerun://)."""
    if not re.fullmatch(r"rerun(\+https?)?://[A-Za-z0-9.\-\[\]:]+(/proxy)?/?", text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a Rerun address (allowed: "
                                         "rerun+http://HOST:PORT/proxy, e.g. "
                                         "rerun+http://127.0.0.1:9876/proxy)")
    return text


def clean_stale_partials(parent: Path) -> None:
    """Remove ``.NAME.partial<PID>`` folders of runs whose process no longer exists."""
    try:
        entries = list(parent.glob(".*.partial*"))
    except OSError:
        return
    for d in entries:
        m = re.fullmatch(r"\..+\.partial(\d+)", d.name)
        if m is None or not d.is_dir() or d.is_symlink() or _alive(int(m.group(1))):
            continue
        shutil.rmtree(d, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True




def run(args: argparse.Namespace) -> int:
    from railviz.outputs.parquet import write_parquet

    overrides = dict(parse_override(o) for o in args.overrides)
    sc = load_scenario(args.scenario, **overrides)
    if args.out is not None:
        out = check_out_folder("--out", args.out)
    else:  # exports/<scenario>-<timestamp>, with a suffix when two runs start in one second
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        out = Path("exports") / f"{args.scenario.stem}-{stamp}"
        n = 1
        while out.exists() or any(out.parent.glob(f".{out.name}.partial*")):
            n += 1
            out = Path("exports") / f"{args.scenario.stem}-{stamp}-{n}"
    clean_stale_partials(out.parent)
    tmp = out.with_name(f".{out.name}.partial{os.getpid()}")
    try:  # before the run: an output folder that cannot be made is known at once
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir(parents=True)
    except OSError as exc:
        raise RailvizError(f"--out {out}: cannot create the output folder ({exc.strerror})") from None
    live = None  # a busy port leaves nothing behind
    if args.rerun_serve is not None or args.rerun_connect:
        try:
            live = _live_writer(args, sc.decimate_rrd)
        except (RuntimeError, OSError) as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            flag = "--rerun-connect" if args.rerun_connect else "--rerun-serve"
            raise RailvizError(f"{flag}: cannot start the live stream ({exc})") from None
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    for w in cant_deficiency_warnings(sc.track):  # one line each, before the run
        print(f"railviz run: warning: {w}", file=sys.stderr)
    with_zero = not getattr(args, "no_zero_offset", False) and any(x != 0 for x in sc.lv_offset)
    t0 = time.perf_counter()
    try:
        sol = _solve(sc, args, live)
        base = None
        if with_zero:  # the baseline: the same scenario with zero LV offsets
            zero = load_scenario(args.scenario, **{**overrides, "lv.offset_deg": [0.0] * 4})
            base = _solve(zero, args, None, " (zero offset)")
    except BaseException:  # nothing half-made stays behind
        shutil.rmtree(tmp, ignore_errors=True)
        if live is not None:
            live.close()
        raise
    wall = time.perf_counter() - t0
    if live is not None:
        live.flush()  # the last rows go out now, before the files are written
    timings = {"wall_time_s": wall, "solve_time_s": sol.meta.pop("solve_time_s", math.nan)}
    try:
        dz = lv_dead_zone(sc)
    except RailvizError:
        dz = None
    for run_sol, run_sc in ((sol, sc), (base, None)):
        if run_sol is None:
            continue
        run_sol.meta.pop("solve_time_s", None)  # timings stay out of the Parquet file
        run_sol.meta.update({"scenario": sc.name + (" (zero offset)" if run_sc is None else ""),
                             "scenario_file": args.scenario.name, "scenario_text": sc.text,
                             "overrides": {k: str(v) for k, v in overrides.items()},
                             "method": args.method, "lv_dead_zone_rad": dz})
    try:
        write_parquet(sol, tmp / "solution.parquet")
        if base is not None:
            write_parquet(base, tmp / "zero_offset.parquet")
        from railviz.outputs.parquet import versions

        figs = summary_document(sol, sc, timings=timings, versions=versions())
        if base is not None:
            figs["zero_offset"] = key_figures(base)
        (tmp / "summary.json").write_text(json.dumps(json_ready(figs), indent=2), encoding="utf-8")
        if not args.no_figures:
            from railviz.outputs.figures import run_figures

            run_figures(sol, tmp, base)
        if args.rrd:
            from railviz.outputs.rerun_log import write_rrd

            write_rrd(sol, tmp / "recording.rrd", decimate=sc.decimate_rrd)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if live is not None:
            live.close()
        raise
    try:  # the finished run is never deleted: if the rename fails it stays under its temp name
        out.parent.mkdir(parents=True, exist_ok=True)
        if out.is_dir() and not any(out.iterdir()):
            out.rmdir()
        os.replace(tmp, out)
    except OSError as exc:
        if live is not None:
            live.close()
        raise RailvizError(f"--out {out}: cannot move the finished run there ({exc.strerror}); "
                           f"it is kept in {tmp}") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if live is not None:
            live.close()
        raise
    if live is not None:
        live.close()  # flush, linger for connected viewers, stop the server and the web viewer
    print(f"{sc.name}: {len(sol)} steps in {wall:.2f} s, status {sol.meta.get('status')}")
    _print_summary(figs)
    print(f"wrote {args.out if args.out is not None else out}/")
    if sol.complete:
        return 0
    if sol.meta.get("status") != "cancelled":  # a solver stop: results up to it are kept
        print(f"railviz run: {sol.meta.get('status')} (results up to there in "
              f"{args.out if args.out is not None else out}/)", file=sys.stderr)
    return 1


def _solve(sc: Any, args: argparse.Namespace, live: Any, what: str = "") -> Any:
    """Run ``sc`` with a progress bar (percent), streaming blocks to ``live`` if given."""
    from tqdm import tqdm

    bar = tqdm(total=100, desc=(sc.name + what)[:50], disable=args.quiet, leave=False,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

    def progress(frac: float, block: Any) -> None:
        bar.n = round(100 * min(max(frac, 0.0), 1.0), 1)
        bar.refresh()
        if live is not None and block is not None and len(block):
            live.push(block)

    try:
        return simulate(sc, method=args.method, progress=progress)
    finally:
        bar.close()


def _print_summary(f: dict[str, Any]) -> None:
    if "max_yq" in f:
        nadal = f" (Nadal limit {f['nadal_limit']:.2f})" if "nadal_limit" in f else ""
        print(f"  max Y/Q towards the flange {f['max_yq']:.3f} ({f['max_yq_wheel']})"
              f"{nadal}, max unloading ratio {f['max_unloading_ratio']:.3f} "
              f"({f['max_unloading_wheel']})")
    for lift in f.get("wheel_lift", []):
        print(f"  {lift_words(lift)}: exceeds the Y/Q and unloading limits")
    for r in f.get("residual_imbalance", [])[:8]:
        if r["change"] == r["change"]:
            print(f"  curve {r['curve']} axle {r['axle']}: unbalance before {100 * r['before']:+.2f} %,"
                  f" after {100 * r['after']:+.2f} %")
    for j, m in f.get("lv_air_mass", {}).items():
        print(f"  LV{j}: supplied {1e3 * m['supplied_kg']:.2f} g, exhausted {1e3 * m['exhausted_kg']:.2f} g")


def _live_writer(args: argparse.Namespace, decimate: int = 1):
    """The live stream of ``--rerun-serve`` / ``--rerun-connect`` (blocks come from progress).

    Everything listens on 127.0.0.1 only: the gRPC server sink and the web viewer (served by
    the wheel's rerun CLI, since ``rr.serve_web_viewer`` in 0.41 cannot bind to loopback).
    """
    from railviz.outputs.rerun_log import LiveStream

    live = LiveStream(args.rerun_serve, web_port=args.rerun_web_port,
                      connect_url=args.rerun_connect, decimate=decimate,
                      linger=args.rerun_linger)
    if live.grpc_uri:
        print(f"Rerun gRPC stream on {live.grpc_uri}", flush=True)
        print(f"Rerun web viewer: {live.url}", flush=True)
    if args.rerun_connect:
        print(f"Rerun: pushing to {args.rerun_connect}", flush=True)
    return live
