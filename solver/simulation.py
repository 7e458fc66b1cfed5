"""``simulate(scenario, method, progress, cancel) -> Solution``: the one entry point for runs.

Contract used by the CLI, the web app and the sweeps:

- ``progress(fraction, block)`` is called from the solving thread every few steps with the run
  fraction done (0..1) and a Solution of the rows solved since the last call (or None);
- ``cancel`` is any object with ``is_set()`` (``threading.Event``); it is checked between
  progress blocks (at most 50 vehicle steps, tens of milliseconds: track runs march a block in
  one compiled call) and a cancelled run returns the rows so far with
  ``meta["status"] = "cancelled"``;
- a run that fails returns the rows up to the failure with ``meta["status"]`` saying where (s, t)
  and why, unless nothing could be solved, in which case the error is raised.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .errors import RailvizError
from .scenario import Scenario
from .solution import Solution

METHODS = ("quasi-static", "dynamic")
Progress = Callable[[float, Solution | None], None]


def simulate(
    scenario: Scenario,
    method: str = "quasi-static",
    progress: Progress | None = None,
    cancel: Any = None,
) -> Solution:
    """Run a scenario.

    Parameters
    ----------
    scenario : Scenario
        From :func:`solver.load_scenario`.
    method : str
        ``"quasi-static"`` (the paper's co-simulation) or ``"dynamic"`` (reference solver).
    progress : callable, optional
        ``progress(fraction [-], block)``, see the module docstring.
    cancel : object with ``is_set()``, optional
        Checked between progress blocks (at most 50 vehicle steps).
    """
    if method not in METHODS:
        raise RailvizError(f"method {method!r} unknown (allowed: {', '.join(METHODS)})")
    if method == "dynamic":
        from .reference import run_dynamic

        return run_dynamic(scenario, progress, cancel)
    from .cosim import run_quasi_static

    return run_quasi_static(scenario, progress, cancel)
