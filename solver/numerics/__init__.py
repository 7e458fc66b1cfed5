"""Numerics without railway or gas physics: Newton-Raphson (more may follow)."""

from .newton import NewtonResult, newton

__all__ = ["NewtonResult", "newton"]
