"""Error types of the solver.

Every error raised for bad user input derives from :class:`RailvizError`, whose message names the
file, the key and the allowed range. The CLI prints ``str(err)`` and exits with status 2, so no
traceback ever reaches the user for bad input.
"""

from __future__ import annotations


class RailvizError(Exception):
    """Base class of every error the user can cause or needs to read."""


class DataFileError(RailvizError, ValueError):
    """A data file (track, scenario, parameter set, table) is malformed.

    Parameters
    ----------
    file : str
        Path of the file as given by the user.
    key : str
        Dotted key inside the file (``"elements[3].radius"``), or ``""`` for the whole file.
    problem : str
        What is wrong, including the allowed range where there is one.
    """

    def __init__(self, file: str, key: str, problem: str) -> None:
        self.file = str(file)
        self.key = key
        self.problem = problem
        where = f"{self.file}: {key}: " if key else f"{self.file}: "
        super().__init__(where + problem)


class TrackError(DataFileError):
    """A track description is malformed or physically inconsistent."""


class ParameterError(DataFileError):
    """A parameter set is malformed or out of range."""


class ConvergenceError(RailvizError):
    """An iterative solve did not converge; the message says where (s, t, worst equation)."""


class CouplingError(RailvizError):
    """The co-simulation could not complete a macro step."""
