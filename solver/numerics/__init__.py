"""Numerics without railway or gas physics: Newton-Raphson, compiled dense LU (linalg).
Imports numpy and numba only; every other solver package may use it."""

from .newton import NewtonResult, newton

__all__ = ["NewtonResult", "newton"]
