"""railviz: CLI, web app, recordings, export and sweeps on top of :mod:`solver`."""

__version__ = "0.1.0"
