"""railviz solver: physics and numerics (SI units, absolute pressures); the public API is here.
May import numpy, scipy, numba; never railviz, viser, rerun, pyarrow or matplotlib.
"""

from __future__ import annotations

from . import kernel_cache  # noqa: F401 (first: names the kernel cache folder)
from .errors import (
    ConvergenceError,
    CouplingError,
    DataFileError,
    ParameterError,
    RailvizError,
    TrackError,
)
from .rig import RigProgramme, load_rig
from .scenario import Scenario, SolverSettings, load_scenario
from .simulation import simulate
from .solution import Solution
from .summary import key_figures
from .track import Track, load_track
from .variables import CHANNELS, Channel

__version__ = "0.1.0"

__all__ = [
    "CHANNELS",
    "Channel",
    "ConvergenceError",
    "CouplingError",
    "DataFileError",
    "ParameterError",
    "RailvizError",
    "RigProgramme",
    "Scenario",
    "Solution",
    "SolverSettings",
    "Track",
    "TrackError",
    "__version__",
    "load_rig",
    "key_figures",
    "load_scenario",
    "simulate",
    "load_track",
]
