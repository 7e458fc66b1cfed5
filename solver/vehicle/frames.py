"""Trajectory frames of the seven bodies.

Each body has a frame on the track centre line at rail level at its arc position
s_i = s_c + x_i, x forward, y left, z up, rotated by heading psi_t and cant: R = Rz(psi_t)
Rx(-phi_t) (same convention as :meth:`solver.track.Track.frame`).

Symbols
-------
=======  ====================================================  =====
symbol   meaning                                               unit
=======  ====================================================  =====
s_c      arc position of the carbody centre                    m
x_i      arc offset of body i from the carbody                 m
kappa    curvature (+ left)                                    1/m
phi_t    cant angle, signed like kappa                         rad
O, R     frame origin (global) and rotation (columns = axes)   m, -
=======  ====================================================  =====
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..track import track_rotation

__all__ = ["BodyFrames", "circular_frames", "track_frames"]


@dataclass(frozen=True)
class BodyFrames:
    """Frames of the bodies at one instant: O (7, 3) [m], A (7, 3, 3), kappa (7,) [1/m],
    phi_t (7,) [rad], V [m/s], s (7,) [m]."""

    O: np.ndarray
    A: np.ndarray
    kappa: np.ndarray
    phi_t: np.ndarray
    V: float
    s: np.ndarray


def circular_frames(x_off: np.ndarray, kappa: float, phi_t: float, V: float) -> BodyFrames:
    """Frames on a circular curve of curvature kappa [1/m] (0: straight) with constant cant
    angle phi_t [rad] at speed V [m/s]; body i at arc x_off[i] [m] from the carbody."""
    x = np.asarray(x_off, dtype=float)
    psi = kappa * x
    O = np.zeros((x.size, 3))
    if kappa == 0.0:
        O[:, 0] = x
    else:
        O[:, 0] = np.sin(psi) / kappa
        O[:, 1] = (1.0 - np.cos(psi)) / kappa
    return BodyFrames(
        O=O, A=track_rotation(psi, np.full_like(x, phi_t)), kappa=np.full_like(x, kappa),
        phi_t=np.full_like(x, phi_t), V=float(V), s=x.copy(),
    )


def track_frames(track: Any, s_c: float, x_off: np.ndarray, V: float | None = None) -> BodyFrames:
    """Frames of the bodies on a :class:`solver.track.Track` with the carbody at s_c [m].

    Positions beyond the ends of the track continue straight along the end tangents. V [m/s]
    defaults to the track speed at s_c. One compiled call (:meth:`Track.body_frames`).
    """
    x = x_off if type(x_off) is np.ndarray and x_off.dtype == np.float64 else np.asarray(
        x_off, dtype=float)
    O, A, kappa, phi, s = track.body_frames(s_c, x)
    V_ = float(track.speed(s_c)) if V is None else float(V)
    return BodyFrames(O=O, A=A, kappa=kappa, phi_t=phi, V=V_, s=s)
