"""One browser tab's workspace: its inputs, its runs, its plots and 3-D view (no physics).

A :class:`Session` is built on a GUI owner: a tab's ``client`` (viser per-client GUI and scene,
the default: every tab has its own state) or the ``server`` (one state shared by all tabs, for
headless use). It owns a :class:`~railviz.app.worker.SolverWorker`; the app's ``slots`` limit
how many tabs solve at once. Its plots, key-figure table, compare (baseline, preset pairs) and
view settings are its own :class:`~railviz.app.layout.Workspace` (``controls.key_figures`` is
that table): :meth:`Session._show_run` hands it every run put on screen, the replay its cursor.

Flow: a committed input (Enter in a form, a pause in typing, a slider or dropdown change) is
checked field by field (:func:`railviz.app.controls.validate`); a wrong field shows its message
below it and starts no run; good inputs become the full scenario file of the run
(:mod:`railviz.app.record`), which is what the worker solves. During a run the key figures say
they wait for it; a failed run says what happened physically and where, and keeps its partial
result on screen marked as partial; Stop keeps the stopped run's last pose drawn.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import threading
import time
import traceback
from collections.abc import Callable
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from railviz.app.controls import (
    LABELS,
    Controls,
    InputError,
    UIValues,
    add_save_controls,
    build_controls,
    carbody_cog_height,
    describe,
    scenario_display,
    set_marks,
    validate,
)
from railviz.app.layout import attach_workspace
from railviz.app.plots import KM_ROUTE, axis_of
from railviz.app.record import change_text, field_for, scenario_text, write_bundle, zip_folder
from railviz.app.runinfo import md_escape, plain_failure, run_extent, where_stopped
from railviz.app.scene import VehicleScene
from railviz.app.worker import SolverWorker
from solver import DataFileError, RailvizError, Solution, key_figures, load_scenario
from solver.datafile import read_toml

if TYPE_CHECKING:
    from railviz.app.server import RailvizApp

__all__ = ["Session", "md_escape", "plain_failure"]

COMMIT_DELAY = 0.8  # [s] pause in typing that commits a text field (viser sends no blur)
PROGRESS_INTERVAL = 0.1  # [s] fewest seconds between progress-bar updates during a run
SCRUB_LABELS = {"km": "Position [km]", "m": "Position [m]", "t": "Time [s]"}  # as the plots' x


class TabOwner:
    """A tab's ``ClientHandle`` with the server-like face the plots and the scene use
    (``gui``, ``scene``, ``atomic()``, ``get_clients()``, ``send_file_download``)."""

    def __init__(self, client: Any) -> None:
        self.client = client
        self.gui = client.gui
        self.scene = client.scene
        self.client_id = client.client_id

    def atomic(self) -> Any:
        return self.client.atomic()

    def get_clients(self) -> dict[int, Any]:
        return {self.client.client_id: self.client}

    def send_file_download(self, filename: str, content: bytes, **kw: Any) -> None:
        self.client.send_file_download(filename, content, **kw)

    def flush(self) -> None:
        self.client.flush()


class Session:
    """The state of one tab (or of all tabs when built on the server).

    Parameters
    ----------
    app : RailvizApp
        The app (scenarios, solve slots, export folder, Rerun viewer).
    owner : viser.ClientHandle or viser.ViserServer
        Where the GUI and scene go.
    client_id : int or None
        The tab's client id (None for the shared session).
    """

    def __init__(self, app: RailvizApp, owner: Any, client_id: int | None, initial: str, *,
                 simulate: Callable[..., Solution], light: bool, debounce: float,
                 run_on_start: bool) -> None:
        self.app = app
        self.owner = owner
        self.client_id = client_id
        self.errors = app.errors  # tracebacks of unexpected exceptions (shared list)
        self.messages: list[str] = []  # refusals and failures shown to the user
        self.solution: Solution | None = None  # run on screen (complete, or partial and marked)
        self.record: dict[str, Any] | None = None  # scenario text and inputs of self.solution
        self.last_figures: dict[str, Any] = {}
        self.completed: list[tuple[int, float, float]] = []  # (run id, t_submit, t_plots) [s]
        self.ui_interval, self.scene_interval = app.ui_interval, app.scene_interval
        self.live_after = app.live_after  # [s] into a run before its first live redraw
        self.replay_seconds = app.replay_seconds
        self._live: list[Solution] = []
        self._live_run = 0
        self._last_ui = self._last_scene = self._last_progress = 0.0
        self._progress_pct = 0.0
        self.live_redraws: list[float] = []  # seconds of each redraw during the current run
        self._lock = threading.RLock()
        self._records: dict[int, dict[str, Any]] = {}  # run id -> record
        self._pending_record: dict[str, Any] | None = None
        self._commit_timer: threading.Timer | None = None
        self._base: dict[str, Any] = {}
        self._closed = False
        self._tmp = Path(tempfile.mkdtemp(prefix="railviz-tab-"))
        self._scrub_scale = 1.0  # replay slider unit per SI unit (1e-3 on routes: km)
        self._extent: tuple[Any, int | None] = (None, None)  # x range, curve sign of the run going
        gui = owner.gui
        label_dz = _dead_zone_for(app.scenarios[initial])
        self.controls: Controls = build_controls(gui, app.scenarios, initial, label_dz)
        add_save_controls(gui, self.controls)
        self.scene = VehicleScene(owner, light=light)
        self.workspace = attach_workspace(self)  # plots, key figures, compare, view (this tab's)
        self.plots = self.workspace.plots
        self.controls.key_figures = self.workspace.table
        self.worker = SolverWorker(
            simulate, debounce=debounce, on_start=self._on_start, on_block=self._on_block,
            on_done=self._on_done, on_cancelled=self._on_cancelled, on_error=self._on_error,
            on_busy=self._on_busy, slots=app.slots,
            name=f"railviz-solver-{client_id if client_id is not None else 'shared'}",
        )
        self._play = threading.Event()
        self._quit = threading.Event()
        self._animator = threading.Thread(target=self._animate, daemon=True,
                                          name=f"railviz-replay-{client_id}")
        self._animator.start()
        self._wire()
        self._load_scenario_into_inputs(app.scenarios[initial])
        if run_on_start:
            self.run_now()

    # -- lifecycle ---------------------------------------------------------------------------------
    def close(self) -> None:
        """Cancel the tab's run and join its threads."""
        if self._closed:
            return
        self._closed = True
        if self._commit_timer is not None:
            self._commit_timer.cancel()
        self._quit.set()
        self._play.set()
        self.worker.stop()
        self._animator.join(5.0)
        shutil.rmtree(self._tmp, ignore_errors=True)

    # -- wiring --------------------------------------------------------------------------------------
    def _guard(self, fn: Callable[..., None]) -> Callable[..., None]:
        """Run a GUI callback; an unexpected exception is shown and kept, never raised."""

        def wrapped(event: Any) -> None:
            try:
                fn(event)
            except Exception:
                self.errors.append(traceback.format_exc())
                self._status("**Something went wrong in the app** (kept in the server log); the "
                             "last run is still shown.")

        return wrapped

    def _wire(self) -> None:
        c = self.controls
        for h in c.text_inputs:
            h.on_update(self._guard(self._typed))
        for h in [*c.choice_inputs, *c.slider_inputs]:
            h.on_update(self._guard(self._input_event))
        c.curve_form.on_submit(self._guard(lambda _e: self.commit()))
        c.rig_form.on_submit(self._guard(lambda _e: self.commit()))
        c.scenario.on_update(self._guard(self._scenario_event))
        c.run.on_click(self._guard(lambda _e: self.run_now()))
        c.stop.on_click(self._guard(lambda _e: self.stop_run()))
        c.scrub.on_update(self._guard(self._scrub_event))
        c.play.on_click(self._guard(lambda _e: self.toggle_play()))
        c.save.on_click(self._guard(lambda e: self.save(download=True)))
        c.rerun.on_click(self._guard(lambda _e: self.open_in_rerun()))

    def _typed(self, event: Any) -> None:
        """A keystroke in a text field: commit after a pause (Enter commits at once)."""
        if event.client_id is None:
            return
        if self._commit_timer is not None:
            self._commit_timer.cancel()
        self._commit_timer = threading.Timer(self.app.commit_delay, self._guard(lambda _e: self.commit()),
                                             args=(None,))
        self._commit_timer.daemon = True
        self._commit_timer.start()

    def _input_event(self, event: Any) -> None:
        if event.client_id is None:  # set from Python (filling the inputs): no run
            return
        self.input_changed()

    def _scenario_event(self, event: Any) -> None:
        if event.client_id is None:
            return
        if self.controls.scenario.value not in self.app.scenarios:  # only offered values are read
            self.refuse({"scenario": "Choose one of the offered scenarios."})
            return
        self._load_scenario_into_inputs(str(self.app.scenarios[self.controls.scenario.value]))
        self.run_now()

    def _scrub_event(self, event: Any) -> None:
        if event.client_id is None:
            return
        self._play.clear()
        self.show_position(float(self.controls.scrub.value) / self._scrub_scale)

    def refused_value(self, handle: Any, value: float) -> None:
        """A number outside an input's range was typed (dropped by the guard): say so there."""
        name = self.controls.field_of(handle)
        if name is None:
            return
        if name == "speed":
            msg = (f"{value:g} km/h is over the limit of {float(handle.max):g} km/h on this curve "
                   "(the inner wheels would unload fully)." if value > handle.max else
                   f"{value:g} km/h: give at least {float(handle.min):g} km/h.")
        elif name.startswith("lv"):
            msg = (f"{name.upper()}: {value:g}° is outside the dead zone ±{self.controls.dead_zone:g}° "
                   "(the valve would be open from the start).")
        else:
            msg = f"{value:g} is outside the allowed range {handle.min:g} to {handle.max:g}."
        self.refuse({name: msg}, dropped=True)

    # -- actions (also called by tests and the bench) -------------------------------------------------
    def commit(self) -> bool:
        """A text field committed (Enter or a pause): run if 'Run on change' is ticked."""
        if self._commit_timer is not None:
            self._commit_timer.cancel()
        return self.input_changed(immediate=True)

    def input_changed(self, immediate: bool = False) -> bool:
        """An input changed: check every field; schedule a (debounced) run if 'Run on change'."""
        if not self.controls.auto_run.value:
            return self._check_inputs() is not None
        return self.request_run(immediate=immediate)

    def run_now(self) -> bool:
        """The Run button: run the current inputs at once."""
        return self.request_run(immediate=True)

    def stop_run(self) -> None:
        """The Stop button."""
        self.worker.cancel()

    def _values(self) -> UIValues:
        return self.controls.values(carbody_cog_height(str(self.controls.vehicle.value)))

    def _check_inputs(self) -> dict[str, Any] | None:
        """The record of a run of the current inputs, or None (messages shown at the fields)."""
        try:
            v = self._values()
        except InputError as err:
            self.refuse({err.field: str(err)})
            return None
        base = self._base.get(v.scenario)
        if base is None:
            base = self._base[v.scenario] = read_toml(Path(v.scenario))
        checked = validate(v, base)
        self._show_notes(checked.errors, checked.warnings)
        self._update_speed_range(v, checked.numbers)
        if checked.errors:
            self.refuse(checked.errors)
            return None
        name, changes = self._run_name(v, checked.edits, base)
        edits = {**checked.edits, "scenario.name": name}
        header = (f"Written by the railviz web app: {name}\nInputs: {describe(v)}\n"
                  "Run it again with: railviz run scenario.toml")
        try:
            text = scenario_text(v.scenario, edits, header)
            folder = self._tmp / f"run{len(self._records) + 1}"
            from railviz.app.record import load_record

            sc = load_record(text, folder)
        except DataFileError as err:
            self.refuse({field_for(err.key): f"{err.problem.split(' (')[0]}."})
            return None
        return {"scenario": sc, "text": text, "name": name, "inputs": describe(v),
                "changes": changes, "values": v}

    def _run_name(self, v: UIValues, edits: dict[str, Any], base: dict[str, Any]) -> tuple[str, list[str]]:
        """The run's name: the scenario's, plus what was edited against the file."""
        original = str(base.get("scenario", {}).get("name", Path(v.scenario).stem))
        ref = validate(UIValues(**{**v.__dict__, **self._file_values(v.scenario)}), base).edits
        changes = []
        for key, value in edits.items():
            if ref.get(key) != value:
                changes.append(change_text(key, value))
        changes = list(dict.fromkeys(changes))
        return (f"{original}, edited: {', '.join(changes)}" if changes else original), changes

    def _file_values(self, path: str) -> dict[str, Any]:
        d = self._file_display.get(path) if hasattr(self, "_file_display") else None
        if d is None:
            return {}
        return d

    def request_run(self, immediate: bool) -> bool:
        """Check the inputs and hand the run to the worker; False if refused."""
        t_request = time.perf_counter()
        rec = self._check_inputs()
        if rec is None:
            return False
        rec["t_request"] = t_request  # [s] perf_counter when the change reached the app
        self._pending_record = rec
        self.worker.submit(rec["scenario"], immediate=immediate)
        if immediate:
            self._status(f"Starting **{md_escape(rec['name'])}** ...")
        return True

    def refuse(self, errors: dict[str, str], dropped: bool = False) -> None:
        """Show why the inputs were refused (at their fields); drop queued runs; keep the run
        on screen. ``dropped``: the value never reached the input (a slider's box, set back to
        its last valid value by the guard), so the inputs are still good and a run going on
        goes on."""
        for name, msg in errors.items():
            label = LABELS.get(name, name.upper() if name.startswith("lv") else name)
            self.messages.append(msg if msg.startswith(f"{label}:") else f"{label}: {msg}")
            note = self.controls.notes.get(name)
            if note is not None:
                note.content = f"**⚠ {md_escape(msg)}**"
                note.visible = True
        fields = ", ".join(LABELS.get(n, n.upper()) for n in errors)
        if dropped:
            self._status(f"**Not run:** {md_escape(fields)} keeps its last valid value (the "
                         "message is below the field).")
            return
        self.worker.cancel()
        self._status(f"**Not run:** check {md_escape(fields)} (the message is below the field). "
                     "The last run is still shown.")
        self._redisplay_last()

    def _show_notes(self, errors: dict[str, str], warnings: dict[str, str]) -> None:
        for name, note in self.controls.notes.items():
            if name in errors:
                continue
            if name == "speed":
                w = warnings.get("speed") or warnings.get("speed_info") or ""
                note.content = (f"**⚠ {md_escape(w)}**" if "speed" in warnings else md_escape(w))
                note.visible = bool(w)
            elif note.visible:
                note.visible = False

    def _update_speed_range(self, v: UIValues, numbers: dict[str, Any]) -> None:
        from railviz.app.controls import speed_limits

        R, C = numbers.get("radius"), numbers.get("cant")
        if not v.edit_track or R is None or C is None:
            return
        usual, hard, _ = speed_limits(R, C, v.contact_distance, v.h_cog)
        top = float(max(2.0, math.floor(hard)))
        h = self.controls.speed
        if h.max != top:
            h.max = top
            set_marks(h, ((1.0, "1"), (min(usual, top), f"{usual:.0f} usual"), (top, f"{top:g}")))

    def _status(self, text: str) -> None:
        self.controls.status.content = text

    def _load_scenario_into_inputs(self, path: str) -> None:
        """Fill the inputs from a scenario file (programmatic sets never schedule runs)."""
        c = self.controls
        sc = load_scenario(path)
        d = scenario_display(sc)
        editable = "radius" in d
        c.is_rig = sc.is_rig
        c.curve_form.visible = editable
        c.rig_folder.visible = sc.is_rig
        for h in c.track_inputs:
            h.disabled = not editable
        if editable:
            c.contact_distance = sc.track.contact_distance
            c.speed.max = 400.0  # widened first, narrowed to this curve's limit by the check
            c.radius.value, c.direction.value, c.cant.value = d["radius"], d["direction"], d["cant"]
            c.transition.value, c.curve.value = d["transition"], d["curve"]
            c.speed.value = d["speed"]
            c.track_note.visible = False
        else:
            c.track_note.content = ("Rig programme: no track; time runs along the x axis." if sc.is_rig else
                                    "Track from the file (the curve inputs apply to single curves).")
            c.track_note.visible = True
        if sc.is_rig:
            for k in ("bogie_angle", "lateral_force", "yaw_times", "force_times"):
                getattr(c, k).value = d[k]
        for h, off in zip(c.lv, d["lv"], strict=True):
            h.value = float(np.clip(off, h.min, h.max))
        if sc.vehicle in c.vehicle.options:
            c.vehicle.value = sc.vehicle
        c.creep_law.value = d["creep_law"]
        c.mu.value = d["mu"]
        c.scrub.label = SCRUB_LABELS["t" if sc.is_rig else (
            "km" if sc.track is not None and sc.track.length >= KM_ROUTE else "m")]
        file_vals = {"radius": c.radius.value, "direction": c.direction.value, "cant_mm": c.cant.value,
                     "transition_length": c.transition.value, "curve_length": c.curve.value,
                     "speed_kmh": float(c.speed.value),
                     "lv_offset_deg": tuple(float(x) for x in d["lv"]), "creep_law": d["creep_law"],
                     "mu": d["mu"], "vehicle": str(c.vehicle.value), "bogie_angle": c.bogie_angle.value,
                     "lateral_force": c.lateral_force.value, "yaw_times": c.yaw_times.value,
                     "force_times": c.force_times.value}
        if not hasattr(self, "_file_display"):
            self._file_display: dict[str, dict[str, Any]] = {}
        self._file_display[path] = file_vals
        self._show_notes({}, {})

    # -- worker callbacks (solver thread) ------------------------------------------------------------
    def _on_busy(self, run_id: int) -> None:
        n = self.app.max_solves
        self._status(f"**Busy:** the server is solving {n} run{'s' if n != 1 else ''} for other "
                     "tabs (its limit); yours starts as soon as one finishes.")

    def _on_start(self, run_id: int, scenario: Any) -> None:
        with self._lock:
            self._live = []
            self._live_run = run_id
            # the first live redraw comes live_after (at least one interval) into the run: a
            # short run (a single curve, ~1-2 s) draws only its result
            now = time.perf_counter()
            self._last_ui = now + max(self.live_after - self.ui_interval, 0.0)
            self._last_scene = now + max(self.live_after - self.scene_interval, 0.0)
            self._last_progress = now
            self._progress_pct = 0.0
            self.live_redraws = []
            rec = self._pending_record if self._pending_record and \
                self._pending_record["scenario"] is scenario else None
            if rec is not None:
                self._records[run_id] = rec
        self._play.clear()
        self.plots.note = ""
        self._extent = run_extent(scenario)  # (x range, curve sign) of the whole run
        self.scene.set_track(scenario.track)
        self.controls.progress.value = 0.0
        name = rec["name"] if rec else scenario.name
        self._status(f"Running **{md_escape(name)}** ...")
        self.controls.run_name.content = (f"**Running:** {md_escape(name)}  \n"
                                          f"{md_escape(rec['inputs']) if rec else ''}")
        self.controls.key_figures.content = (f"*Run {run_id} is going: key figures follow when it "
                                             "ends (the plots fill as it runs).*")

    def _on_block(self, run_id: int, fraction: float, block: Any) -> None:
        """A block of rows: keep it; redraw the plots at most every :attr:`ui_interval` and the
        3-D view every :attr:`scene_interval` seconds (the finished run is always drawn, by
        :meth:`_show_run`); move the progress bar by whole percents, at most every
        :data:`PROGRESS_INTERVAL` seconds."""
        now = time.perf_counter()
        with self._lock:
            if run_id != self._live_run:
                return
            if block is not None and len(block):
                self._live.append(block)
            pct = float(math.floor(100.0 * float(fraction)))
            moved = pct != self._progress_pct and (now - self._last_progress >= PROGRESS_INTERVAL
                                                   or pct >= 100.0)
            if moved:
                self._progress_pct, self._last_progress = pct, now
            partial = None
            if self._live and now - self._last_ui >= self.ui_interval:
                self._last_ui = now
                partial = Solution.concatenate(self._live) if len(self._live) > 1 else self._live[0]
                self._live = [partial]
        if moved:
            self.controls.progress.value = pct
        if partial is None:
            return
        t0 = time.perf_counter()
        self.plots.show(partial, *self._extent)
        if now - self._last_scene >= self.scene_interval:
            self._last_scene = now
            self.scene.show_row(partial, len(partial) - 1, follow=bool(self.controls.follow.value))
        self.live_redraws.append(time.perf_counter() - t0)

    def _show_run(self, run_id: int, sol: Solution, elapsed: float, partial: str = "") -> None:
        """Put a run on screen: plots, key figures (marked when partial), replay, 3-D pose."""
        self.solution = sol
        self.record = self._records.get(run_id)
        self.last_figures = key_figures(sol)
        self.plots.cursor = None
        self.plots.note = f"PARTIAL: {partial}" if partial else ""
        self.plots.show(sol)
        head = f"**PARTIAL RESULT** ({md_escape(partial)})\n\n" if partial else ""
        run = self.worker.runs[run_id - 1] if 0 < run_id <= len(self.worker.runs) else None
        self.workspace.run_done(run_id, run.scenario if run else None, sol, self.last_figures,
                                elapsed, head=head)
        self._set_scrub_range(sol)
        self.scene.show_row(sol, len(sol) - 1, follow=bool(self.controls.follow.value))
        name = self.record["name"] if self.record else str(sol.meta.get("scenario", ""))
        inputs = self.record["inputs"] if self.record else ""
        mark = " (partial)" if partial else ""
        self.controls.run_name.content = (f"**Run {run_id}{mark}:** {md_escape(name)}  \n"
                                          f"{md_escape(inputs)}")

    def _on_done(self, run_id: int, sol: Solution) -> None:
        rec = self.worker.runs[run_id - 1]
        elapsed = rec.t_end - rec.t_start
        if len(sol) == 0:
            self._on_error(run_id, RailvizError(str(sol.meta.get("status", ""))))
            return
        if sol.complete:
            self._show_run(run_id, sol, elapsed)
            self._status(f"Run {run_id} complete: {len(sol)} steps in {elapsed:.2f} s.")
        else:
            status = str(sol.meta.get("status", ""))
            msg = plain_failure(status, sol)
            self._show_run(run_id, sol, elapsed, partial=f"the run stopped {where_stopped(status, sol)}")
            self.messages.append(msg)
            self._status(f"**Run {run_id} failed.** {md_escape(msg)} The result up to there is "
                         "shown, marked as partial.")
        self.controls.progress.value = 100.0
        self.completed.append((run_id, rec.t_submit, time.perf_counter()))

    def _on_cancelled(self, run_id: int, sol: Any) -> None:
        if self.worker.pending:  # superseded by a newer request: it starts next
            return
        if sol is not None and len(sol):  # Stop: the stopped run stays drawn where it was
            rec = self.worker.runs[run_id - 1]
            self._show_run(run_id, sol, rec.t_end - rec.t_start, partial="stopped by you")
            self._status(f"Run {run_id} stopped; its result up to there is shown, marked as partial.")
            with self._lock:
                self._live_run = -1
        else:
            self._status("Run stopped; the last run is shown.")
            self._redisplay_last()

    def _on_error(self, run_id: int, err: Exception) -> None:
        msg = plain_failure(str(err), None) if "converge" in str(err) or "stopped" in str(err) else \
            "The run could not start with these inputs."
        self.messages.append(f"Run failed: {msg}")
        self._status(f"**Run failed.** {md_escape(msg)}  \nThe last run is still shown.")
        self._redisplay_last()

    def _redisplay_last(self) -> None:
        sol = self.solution
        with self._lock:
            self._live_run = -1  # ignore late blocks of a cancelled run
        if sol is not None:
            if self.plots.sol is not sol or self.plots.extent is not None:  # not drawn already
                self.plots.show(sol)
            self.scene.set_track(sol.track)
            self.scene.show_row(sol, len(sol) - 1, follow=bool(self.controls.follow.value))
        self.controls.progress.value = 100.0 if sol is not None else 0.0

    # -- replay ------------------------------------------------------------------------------------
    @staticmethod
    def _axis(sol: Solution) -> tuple[str, np.ndarray]:
        if float(np.ptp(sol["s"])) > 0.0:
            return "s", sol["s"]
        return "t", sol["t"]

    def _set_scrub_range(self, sol: Solution) -> None:
        """The replay slider spans the run in the plots' unit: km on routes, m on a single
        curve, s on the rig (:attr:`_scrub_scale` converts the slider's value to SI)."""
        kind, k = axis_of(sol)
        _, x = self._axis(sol)
        h = self.controls.scrub
        self._scrub_scale = k
        h.label = SCRUB_LABELS[kind]
        lo, hi = float(x[0]) * k, float(x[-1]) * k
        digits = -math.floor(math.log10(max((hi - lo) / 1000.0, 1e-6)))  # 1000+ round steps
        step = 10.0 ** -digits
        h.min, h.max = lo, max(hi, lo + step)
        h.step, h.precision = step, max(digits, 0)
        set_marks(h, tuple((v, _trim(f"{v:.{max(digits, 0)}f}")) for v in (h.min, h.max)))
        h.value = h.max

    def show_position(self, value: float) -> None:
        """Show the run on screen at carbody position s [m] (or time t [s] for rig runs)."""
        sol = self.solution
        if sol is None:
            return
        _, x = self._axis(sol)
        row = int(np.clip(np.searchsorted(x, value), 0, len(sol) - 1))
        self.scene.show_row(sol, row, follow=bool(self.controls.follow.value))
        end = float(self.controls.scrub.max) / self._scrub_scale
        self.workspace.cursor(value, final=value >= end * (1.0 - 1e-12))

    def toggle_play(self) -> None:
        """Start (from the beginning if at the end) or pause the replay."""
        if self._play.is_set():
            self._play.clear()
            return
        if self.solution is None:
            return
        h = self.controls.scrub
        if h.value >= h.max:
            h.value = h.min
        self._play.set()

    def _animate(self) -> None:
        dt = 0.25 if self.scene.light else 0.05
        while not self._quit.is_set():
            if not self._play.wait(0.5):
                continue
            if self._quit.is_set():
                return
            if self.solution is None:
                self._play.clear()
                continue
            try:
                h = self.controls.scrub
                step = (h.max - h.min) * dt / self.replay_seconds
                v = min(float(h.value) + step, float(h.max))
                h.value = v
                self.show_position(v / self._scrub_scale)
                if v >= h.max:
                    self._play.clear()
            except Exception:
                self.errors.append(traceback.format_exc())
                self._play.clear()
            time.sleep(dt)

    # -- saving and Rerun --------------------------------------------------------------------------
    def save(self, download: bool = False) -> list[Path]:
        """Write the run on screen as ``railviz run`` would (scenario file of its inputs,
        summary, figures, Parquet, .rrd) into a new subfolder of the export folder; with
        ``download`` also send it to the tab as a zip."""
        sol, rec = self.solution, self.record
        if sol is None or rec is None:
            self.controls.files.content = "Nothing to save yet."
            return []
        self.controls.files.content = "Saving ..."
        stem = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in Path(
            str(rec["values"].scenario)).stem)
        folder = self.app.export_dir / f"{stem}-{datetime.now():%Y%m%d-%H%M%S-%f}"
        paths = write_bundle(sol, rec["text"], folder)
        data = zip_folder(folder)
        if download and hasattr(self.owner, "send_file_download"):
            self.owner.send_file_download(f"{folder.name}.zip", data, save_immediately=True)
        self.last_zip = data
        names = ", ".join(p.name for p in paths)
        self.controls.files.content = (f"Saved **{md_escape(folder.name)}** ({md_escape(names)})"
                                       + (", downloaded as a zip." if download else "."))
        return paths

    def open_in_rerun(self) -> str | None:
        """Serve the run on screen to the Rerun web viewer on loopback; the viewer link."""
        if self.solution is None:
            self.controls.files.content = "No run to show yet."
            return None
        link = self.app.rerun_link(self.solution)
        self.controls.files.content = f"[Open this run in the Rerun web viewer]({link})  \n`{link}`"
        return link


def _trim(text: str) -> str:
    """``"500.0"`` -> ``"500"``, ``"20.002"`` stays."""
    return text.rstrip("0").rstrip(".") if "." in text else text


def _dead_zone_for(path: str) -> float:
    """LV dead zone half-width [deg] of a scenario (1.5° if it cannot be read)."""
    from solver.summary import lv_dead_zone

    try:
        return round(math.degrees(lv_dead_zone(load_scenario(path))), 3)
    except (RailvizError, KeyError, ValueError):
        from railviz.app.controls import DEFAULT_DEAD_ZONE_DEG

        return DEFAULT_DEAD_ZONE_DEG
