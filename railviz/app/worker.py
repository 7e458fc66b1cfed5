"""The solver thread of the web app: debounce, cancel, restart.

GUI callbacks never solve anything: they hand a request (the Scenario to run) to
:meth:`SolverWorker.submit` and return. One long-lived thread takes the newest request (the
first one after a quiet period at once; the later ones of a burst, such as a slider being
dragged, after a short quiet period: the debounce), runs ``simulate(scenario, progress=...,
cancel=...)`` and reports through the callbacks below. A new request while a run is going
sets that run's cancel event (the solver checks it between steps and returns its partial rows
with status ``"cancelled"``), and the new run starts as soon as the old one has returned. Requests that were
superseded during the debounce are never started, so N rapid changes end in one completed run.

Callbacks (all called from the solver thread, never concurrently):

- ``on_start(run_id, scenario)``
- ``on_block(run_id, fraction, block)``: from the solver's ``progress`` (``block`` may be None)
- ``on_done(run_id, solution)``: a run that was not cancelled (complete, or failed with its rows)
- ``on_cancelled(run_id, solution_or_None)``
- ``on_error(run_id, exc)``: ``simulate`` raised (``RailvizError``: bad input; anything else is
  also kept in :attr:`SolverWorker.errors`)
- ``on_busy(run_id)``: every solve slot of the server is taken (``slots``, shared by the tabs);
  the run waits for one (a cancel while waiting ends it as cancelled)
"""

from __future__ import annotations

import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = ["RunRecord", "SolverWorker"]


@dataclass
class RunRecord:
    """What happened to one started run (for the UI and the tests).

    Parameters
    ----------
    run_id : int
        1, 2, ... in start order.
    scenario : object
        The Scenario handed to the solver.
    status : str
        ``"running"``, ``"complete"``, ``"cancelled"``, ``"failed"`` or ``"error"``.
    t_submit, t_start, t_end : float
        ``time.perf_counter()`` stamps [s] of the request, the solver start and the return.
    """

    run_id: int
    scenario: Any
    status: str = "running"
    t_submit: float = 0.0
    t_start: float = 0.0
    t_end: float = 0.0
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def _noop(*_a: Any) -> None:
    return None


class SolverWorker:
    """One background thread that runs the newest requested scenario.

    Parameters
    ----------
    simulate : callable
        ``simulate(scenario, progress=..., cancel=...) -> Solution`` (the contract of
        :func:`solver.simulate`).
    debounce : float
        Quiet time after the last request before a run starts [s]; a request that comes after at
        least this quiet time starts at once (a single edit waits for nothing).
    on_start, on_block, on_done, on_cancelled, on_error, on_busy : callable, optional
        See the module docstring.
    slots : threading.Semaphore, optional
        Shared limit on concurrent solves (one slot per running solve).
    """

    def __init__(
        self,
        simulate: Callable[..., Any],
        *,
        debounce: float = 0.25,
        on_start: Callable[..., None] = _noop,
        on_block: Callable[..., None] = _noop,
        on_done: Callable[..., None] = _noop,
        on_cancelled: Callable[..., None] = _noop,
        on_error: Callable[..., None] = _noop,
        on_busy: Callable[..., None] = _noop,
        slots: threading.Semaphore | None = None,
        name: str = "railviz-solver",
    ) -> None:
        self.simulate = simulate
        self.debounce = float(debounce)
        self.on_start, self.on_block, self.on_done = on_start, on_block, on_done
        self.on_cancelled, self.on_error, self.on_busy = on_cancelled, on_error, on_busy
        self.slots = slots
        self.runs: list[RunRecord] = []
        self.errors: list[str] = []  # tracebacks of unexpected exceptions (solver or callbacks)
        self._cond = threading.Condition()
        self._pending: tuple[Any, float, bool] | None = None  # (scenario, t_submit, immediate)
        self._last_submit = 0.0
        self._cancel: threading.Event | None = None
        self._busy = False
        self._shutdown = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    # -- requests (any thread) -------------------------------------------------------------------
    def submit(self, scenario: Any, *, immediate: bool = False) -> None:
        """Schedule a run of ``scenario``; cancels the run in progress and any older request.

        ``immediate`` skips the debounce (the Run button); so does the first request after a
        quiet time of at least the debounce.
        """
        now = time.perf_counter()
        with self._cond:
            leading = now - self._last_submit >= self.debounce
            self._pending = (scenario, now, immediate or leading)
            self._last_submit = now
            if self._cancel is not None:
                self._cancel.set()
            self._cond.notify_all()

    def cancel(self) -> None:
        """Stop the run in progress and drop any request not yet started (the Stop button)."""
        with self._cond:
            self._pending = None
            if self._cancel is not None:
                self._cancel.set()
            self._cond.notify_all()

    @property
    def pending(self) -> bool:
        """True while a request waits to start."""
        with self._cond:
            return self._pending is not None

    @property
    def busy(self) -> bool:
        """True while a request is waiting or a run is going."""
        with self._cond:
            return self._busy or self._pending is not None

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until no request is pending and no run is going; False on timeout [s]."""
        end = time.monotonic() + timeout
        with self._cond:
            while self._busy or self._pending is not None:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return True

    def stop(self, timeout: float = 10.0) -> None:
        """Cancel everything and join the thread (waits at most ``timeout`` [s])."""
        with self._cond:
            self._shutdown = True
            self._pending = None
            if self._cancel is not None:
                self._cancel.set()
            self._cond.notify_all()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    # -- the thread ------------------------------------------------------------------------------
    def _take(self) -> tuple[Any, float] | None:
        """Wait for a request and its debounce; None when shutting down."""
        with self._cond:
            while True:
                if self._shutdown:
                    return None
                if self._pending is None:
                    self._cond.wait()
                    continue
                scenario, t_submit, immediate = self._pending
                quiet = time.perf_counter() - self._last_submit
                if not immediate and quiet < self.debounce:
                    self._cond.wait(self.debounce - quiet)
                    continue
                self._pending = None
                self._busy = True
                self._cancel = threading.Event()
                return scenario, t_submit

    def _loop(self) -> None:
        while True:
            job = self._take()
            if job is None:
                return
            scenario, t_submit = job
            rec = RunRecord(len(self.runs) + 1, scenario, t_submit=t_submit, t_start=time.perf_counter())
            self.runs.append(rec)
            cancel = self._cancel
            assert cancel is not None
            try:
                self._run(rec, cancel)
            except Exception:  # a callback failed: keep the thread alive, keep the trace
                self.errors.append(traceback.format_exc())
                rec.status = "error"
            finally:
                rec.t_end = rec.t_end or time.perf_counter()
                with self._cond:
                    self._busy = False
                    self._cancel = None
                    self._cond.notify_all()

    def _run(self, rec: RunRecord, cancel: threading.Event) -> None:
        if not self._take_slot(rec, cancel):
            return
        try:
            self._solve(rec, cancel)
        finally:
            if self.slots is not None:
                self.slots.release()

    def _take_slot(self, rec: RunRecord, cancel: threading.Event) -> bool:
        """Wait for a free solve slot; False (run cancelled) if cancelled while waiting."""
        if self.slots is None or self.slots.acquire(blocking=False):
            return True
        self.on_busy(rec.run_id)
        while not self.slots.acquire(timeout=0.1):
            if cancel.is_set():
                rec.status, rec.t_end = "cancelled", time.perf_counter()
                self.on_cancelled(rec.run_id, None)
                return False
        return True

    def _solve(self, rec: RunRecord, cancel: threading.Event) -> None:
        from solver import RailvizError

        self.on_start(rec.run_id, rec.scenario)

        def progress(fraction: float, block: Any = None) -> None:
            if not cancel.is_set():
                self.on_block(rec.run_id, fraction, block)

        try:
            sol = self.simulate(rec.scenario, progress=progress, cancel=cancel)
        except RailvizError as err:
            rec.status, rec.message, rec.t_end = "error", str(err), time.perf_counter()
            self.on_error(rec.run_id, err)
            return
        except Exception as err:  # solver bug: show it, keep the trace, keep running
            self.errors.append(traceback.format_exc())
            rec.status, rec.message, rec.t_end = "error", f"{type(err).__name__}: {err}", time.perf_counter()
            self.on_error(rec.run_id, err)
            return
        rec.t_end = time.perf_counter()
        status = str(sol.meta.get("status", "complete")) if sol is not None else "cancelled"
        if cancel.is_set() or status == "cancelled":
            rec.status = "cancelled"
            self.on_cancelled(rec.run_id, sol)
            return
        rec.status = "complete" if status == "complete" else "failed"
        rec.message = "" if status == "complete" else status
        self.on_done(rec.run_id, sol)
