"""The viser web app for what-if exploration: lifecycle and the tabs, no physics.

:class:`RailvizApp` starts a viser server (127.0.0.1 by default) with its origin guard
(:mod:`railviz.app.guard`) and gives every browser tab its own :class:`~railviz.app.session.Session`
(viser's per-client GUI and scene): its own inputs, runs, plots and 3-D view. At most
``max_solves`` tabs solve at once; the others wait with a "busy" message. The solver function is
injected (``simulate=``, default :func:`solver.simulate`): anything with the contract of
:mod:`solver.simulation` works, which is how the tests use a fake.

``per_tab=False`` builds one shared session on the server instead (all tabs see one state); the
server-side tests use it, since they run without a browser. Attributes of the app that it does
not have itself (``controls``, ``worker``, ``solution``, ``run_now`` ...) are those of
:attr:`RailvizApp.session`: the shared session, or the newest tab's.
"""

from __future__ import annotations

import socket
import threading
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import viser

from railviz.app.guard import OriginGuard
from railviz.app.session import Session, TabOwner, md_escape
from solver import RailvizError, Solution, load_scenario

__all__ = ["DEFAULT_SCENARIO", "MAX_SOLVES", "RailvizApp", "bench_value_change", "md_escape",
           "sample_scenarios"]

SAMPLES = Path(__file__).resolve().parents[2] / "sample_tracks"
DEFAULT_SCENARIO = SAMPLES / "single_curve_r160.toml"
REPLAY_SECONDS = 10.0  # [s] wall time of a full replay
MAX_SOLVES = 2  # solves at once over all tabs (the machine has 2 cores)


def sample_scenarios(folder: Path = SAMPLES, extra: Path | None = None) -> dict[str, str]:
    """Label -> path of the scenario files ``load_scenario`` accepts (sorted; ``extra`` first)."""
    out: dict[str, str] = {}
    paths = ([extra] if extra is not None else []) + sorted(Path(folder).glob("*.toml"))
    for p in paths:
        try:
            load_scenario(p)
        except RailvizError:
            continue
        label = p.stem
        if label in out and out[label] != str(p):
            label = str(p)
        out[label] = str(p)
    return out


class RailvizApp:
    """The running web app.

    Parameters
    ----------
    simulate : callable, optional
        The solver entry point (default :func:`solver.simulate`).
    scenario : str or Path, optional
        Scenario file opened first (default: the single curve R = 160 m).
    host : str
        Interface to bind (default loopback).
    port : int
        Port; 0 picks a free one; a busy port is replaced by the next free one (see :attr:`port`).
    light : bool
        Light scene mode for software-rendered browsers.
    export_dir : str or Path
        Folder for saved runs (a subfolder per save).
    debounce : float
        Quiet time that ends a burst of changes (a slider being dragged) before its last value
        runs [s]; the first change after such a quiet time runs at once.
    ui_interval : float
        Smallest time between live plot/scene updates during a run [s] (default 0.5 s; light
        mode: at least 0.5 s for plots and 1 s for the scene). The finished run is always drawn.
    live_after : float
        Seconds into a run before its first live redraw [s]: a short run (a single curve or the
        rig, ~1-2 s) draws only its result; the redraws would only slow it down (the browser
        and the solver share the CPU), a long run (a route) shows its progress.
    run_on_start : bool
        Run the initial scenario at once (in each new tab).
    allow_origins : sequence of str
        Web page origins accepted besides the app's own (see :mod:`railviz.app.guard`).
    per_tab : bool
        Each browser tab has its own state (default); False: one state shared by all tabs.
    max_solves : int
        Solves at once over all tabs; more wait with a "busy" message.
    commit_delay : float
        Pause in typing that commits a text field [s] (Enter commits at once).
    """

    def __init__(
        self,
        simulate: Callable[..., Solution] | None = None,
        scenario: str | Path | None = None,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        light: bool = False,
        export_dir: str | Path = "exports",
        debounce: float = 0.25,
        ui_interval: float = 0.5,
        live_after: float = 2.0,
        run_on_start: bool = True,
        verbose: bool = False,
        allow_origins: tuple[str, ...] | list[str] = (),
        per_tab: bool = True,
        max_solves: int = MAX_SOLVES,
        commit_delay: float = 0.8,
    ) -> None:
        if simulate is None:
            from solver import simulate as simulate_default

            simulate = simulate_default
        self.export_dir = Path(export_dir)
        self.ui_interval = max(ui_interval, 0.5) if light else ui_interval
        # a software-rendered browser needs ~0.2-0.5 s per 3-D frame and ~0.1 s per plot redraw:
        # in light mode refill the plots and move the vehicle less often during a run
        self.scene_interval = max(self.ui_interval, 1.0) if light else self.ui_interval
        self.live_after = float(live_after)
        self.replay_seconds = REPLAY_SECONDS
        self.commit_delay = commit_delay
        self.max_solves = max(1, int(max_solves))
        self.slots = threading.BoundedSemaphore(self.max_solves)
        extra = Path(scenario).resolve() if scenario is not None else None
        if extra is not None:
            load_scenario(extra)  # a bad --scenario file is a clear error before anything starts
        self.scenarios = sample_scenarios(SAMPLES, extra)
        if not self.scenarios:
            raise RailvizError(f"no scenario files found in {SAMPLES}")
        initial_path = str(extra) if extra is not None else str(DEFAULT_SCENARIO)
        self.initial = next((k for k, v in self.scenarios.items() if v == initial_path),
                            next(iter(self.scenarios)))
        self.errors: list[str] = []  # tracebacks of unexpected exceptions in callbacks
        self.sessions: dict[int | None, Session] = {}
        self._newest: Session | None = None
        self._sessions_lock = threading.Lock()
        self._rerun: dict[str, Any] = {}
        self._stopped = False
        self._session_args = {"simulate": simulate, "light": light, "debounce": debounce,
                              "run_on_start": run_on_start}
        self.per_tab = per_tab
        self.light = light

        self.server = viser.ViserServer(host=host, port=port, verbose=verbose)
        try:
            self.guard = OriginGuard(self.server, host, allow_origins, on_refused=self._refused)
            self._build()
        except BaseException:
            self.server.stop()
            raise

    def _build(self) -> None:
        """Hooks for tabs; the shared session when not per tab."""
        if self.per_tab:
            self.server.on_client_connect(self._safely(self._client_connected))
            self.server.on_client_disconnect(self._safely(self._client_disconnected))
        else:
            self._add_session(self.server, None)
            self.server.on_client_connect(self._safely(lambda client: self.session.scene.follow([client])))

    def _add_session(self, owner: Any, client_id: int | None) -> Session:
        s = Session(self, owner, client_id, self.initial, **self._session_args)
        with self._sessions_lock:
            self.sessions[client_id] = s
            self._newest = s
        return s

    def _safely(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        def wrapped(arg: Any) -> None:
            try:
                fn(arg)
            except Exception:
                self.errors.append(traceback.format_exc())

        return wrapped

    def _client_connected(self, client: Any) -> None:
        if self._stopped:
            return
        s = self._add_session(TabOwner(client), client.client_id)
        s.scene.follow([client])

    def _client_disconnected(self, client: Any) -> None:
        with self._sessions_lock:
            s = self.sessions.pop(client.client_id, None)
            if s is self._newest:
                self._newest = next(reversed(self.sessions.values()), None)
        if s is not None:
            s.close()

    def _refused(self, client_id: int, handle: Any, value: float) -> None:
        s = self.sessions.get(client_id if self.per_tab else None)
        if s is not None:
            s.refused_value(handle, value)

    @property
    def session(self) -> Session:
        """The shared session, or the newest tab's (what tests and the bench drive)."""
        s = self._newest
        if s is None:
            raise RailvizError("no browser tab is connected yet")
        return s

    def wait_for_tab(self, timeout: float = 30.0, count: int = 1) -> Session:
        """The newest tab's session once ``count`` tabs are connected."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if len(self.sessions) >= count and self._newest is not None:
                return self._newest
            time.sleep(0.05)
        raise RailvizError("no browser tab connected in time")

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name in ("server", "sessions"):
            raise AttributeError(name)
        return getattr(self.session, name)

    # -- lifecycle -------------------------------------------------------------------------------
    @property
    def port(self) -> int:
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        host = self.server.get_host()
        return f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{self.port}"

    def stop(self) -> None:
        """Cancel the runs, join the threads, stop the server."""
        if self._stopped:
            return
        self._stopped = True
        with self._sessions_lock:
            sessions = list(self.sessions.values())
        for s in sessions:
            s.close()
        if "viewer" in self._rerun:
            self._rerun["viewer"].stop()
        for w in self._rerun.get("writers", []):
            try:
                w.close()
            except Exception:  # closing a live stream at exit must not raise
                pass
        self.server.stop()

    def __enter__(self) -> RailvizApp:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- Rerun ------------------------------------------------------------------------------------
    def rerun_link(self, sol: Solution) -> str:
        """Serve ``sol`` to the Rerun web viewer on loopback (one viewer for all tabs)."""
        import urllib.parse

        import rerun as rr

        from railviz.outputs.rerun_log import RecordingWriter, WebViewer

        with self._sessions_lock:
            if "grpc" not in self._rerun:
                grpc_port, web_port = _free_port(), _free_port()
                grpc = rr.GrpcServerSink(bind_ip="127.0.0.1", port=grpc_port)
                self._rerun.update(grpc=grpc, web_port=web_port, writers=[],
                                   uri=f"rerun+http://127.0.0.1:{grpc_port}/proxy")
                # on 127.0.0.1 (serve_web_viewer binds 0.0.0.0)
                self._rerun["viewer"] = WebViewer(self._rerun["uri"], web_port)
        w = RecordingWriter(grpc=self._rerun["grpc"])
        w.send(sol)
        w.rec.flush()
        self._rerun["writers"].append(w)
        link = (f"http://127.0.0.1:{self._rerun['web_port']}/?url="
                f"{urllib.parse.quote(self._rerun['uri'], safe='')}")
        self._rerun["link"] = link
        return link


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def bench_value_change(simulate: Callable[..., Solution] | None = None, repeats: int = 3,
                       debounce: float = 0.25) -> list[float]:
    """Seconds from an input change to updated plots, for the default single curve.

    Measured on the server: from the change (the debounce included) to the moment the finished
    run's plots and key figures have been handed to viser. Printed by the benchmarks; never
    asserted.
    """
    times = []
    with RailvizApp(simulate, port=0, light=True, debounce=debounce, run_on_start=False,
                    per_tab=False) as app:
        app.run_now()
        app.worker.wait_idle(120.0)
        for k in range(repeats):
            app.controls.speed.value = 10.0 + (k + 1)
            n = len(app.completed)
            t0 = time.perf_counter()
            app.input_changed()
            end = t0 + 120.0  # the debounced run may not have started yet: wait for its result
            while len(app.completed) <= n and time.perf_counter() < end:
                app.worker.wait_idle(0.5)
                time.sleep(0.01)
            if len(app.completed) > n:
                times.append(app.completed[-1][2] - t0)
    return times
