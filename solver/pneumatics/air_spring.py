"""Air spring: volume and effective area against spring height or deflection, force, stiffness.

Shapes (V(x), A_e(x)) are polynomials in x (thesis eq. 55-56) or piecewise-linear tables
(linearly extrapolated beyond the ends); x is the spring height h (thesis) or the deflection d_A
(paper, + compression), as the data says. The vertical force is paper eq. 8 / thesis eq. 6 plus a
stopper F_S acting only beyond a clearance.

Symbols
-------
=========  ==================================================  ========  =======================
symbol     meaning                                             unit      source
=========  ==================================================  ========  =======================
h          spring height                                       m         thesis eq. 19-20
d_A        spring deflection (+ compression)                   m         paper eq. 6, 8
V          spring volume V(x)                                  m^3       thesis eq. 55
A_e        effective area A_e(x)                               m^2       thesis eq. 56
P, P_at    spring and atmospheric pressure (absolute)          Pa        paper eq. 8
F_AS       vertical spring force (P - P_at) A_e + F_S          N         paper eq. 8
F_S        stopper force beyond the clearance                  N         paper eq. 8
k_stop     stopper stiffness                                   N/m
c_comp     clearance before the stopper acts in compression    m
c_ext      clearance before the stopper acts in extension      m
K_s        stiffness -dF/dh of the closed spring               N/m       thesis eq. 12
nu, alpha  dV/dh and dA_e/dh                                   m^2, m    thesis eq. 57-58
=========  ==================================================  ========  =======================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = [
    "SHAPE_POLY",
    "SHAPE_TABLE",
    "AirSpring",
    "Shape",
    "air_spring_force",
    "closed_spring_stiffness",
    "shape_slope",
    "shape_value",
    "shape_value_row",
    "stopper_force",
]

SHAPE_POLY = 0
SHAPE_TABLE = 1


@njit(cache=True, error_model="numpy")
def shape_value(kind: int, xs: np.ndarray, ys: np.ndarray, n: int, x: float) -> float:
    """Value of a shape at ``x`` [m]: polynomial sum ys[k] x^k (kind 0) or table (kind 1).

    Tables are piecewise linear through (xs[i], ys[i]), i < n, extrapolated linearly.
    """
    return shape_value_row(kind, xs.reshape((1, xs.shape[0])), ys.reshape((1, ys.shape[0])), 0,
                           n, x)


@njit(cache=True, error_model="numpy")
def shape_value_row(
    kind: int, xs: np.ndarray, ys: np.ndarray, row: int, n: int, x: float
) -> float:
    """:func:`shape_value` [value unit] of the shape stored in row ``row`` of the 2-D arrays
    ``xs`` [m], ``ys``, at ``x`` [m] (compiled networks keep all shapes in one array; a leaf
    function with one return, so it costs no reference counting in compiled loops)."""
    v = 0.0
    if kind == SHAPE_POLY:
        for k in range(n - 1, -1, -1):
            v = v * x + ys[row, k]
    else:
        i = 0
        while i < n - 2 and x > xs[row, i + 1]:
            i += 1
        v = ys[row, i] + (ys[row, i + 1] - ys[row, i]) * (x - xs[row, i]) / (
            xs[row, i + 1] - xs[row, i])
    return v


@njit(cache=True, error_model="numpy")
def shape_slope(kind: int, xs: np.ndarray, ys: np.ndarray, n: int, x: float) -> float:
    """Derivative d(shape)/dx at ``x`` [m] (per metre of x) of :func:`shape_value`."""
    if kind == SHAPE_POLY:
        v = 0.0
        for k in range(n - 1, 0, -1):
            v = v * x + k * ys[k]
        return v
    i = 0
    while i < n - 2 and x > xs[i + 1]:
        i += 1
    return (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i])


@njit(cache=True, error_model="numpy")
def stopper_force(d_A: float, c_comp: float, c_ext: float, k_stop: float) -> float:
    """Stopper force F_S [N] (+ pushes the spring ends apart) for deflection ``d_A`` [m]
    (+ compression): k_stop (d_A - c_comp) beyond ``c_comp`` [m], -k_stop (-d_A - c_ext) beyond
    ``c_ext`` [m] in extension, zero in between; ``k_stop`` [N/m]."""
    if d_A > c_comp:
        return k_stop * (d_A - c_comp)
    if -d_A > c_ext:
        return -k_stop * (-d_A - c_ext)
    return 0.0


@njit(cache=True, error_model="numpy")
def air_spring_force(P: float, P_at: float, A_e: float, F_S: float) -> float:
    """Vertical force F_AS = (P - P_at) A_e + F_S [N] (paper eq. 8); ``P``, ``P_at`` [Pa],
    ``A_e`` [m^2], ``F_S`` [N]."""
    return (P - P_at) * A_e + F_S


@njit(cache=True, error_model="numpy")
def closed_spring_stiffness(
    P: float, P_at: float, V: float, dV_dh: float, A_e: float, dA_dh: float, kappa: float
) -> float:
    """Stiffness K_s = -dF/dh [N/m] of the closed spring, thesis eq. 12 (= K_V1 + K_A at h0).

    ``P``, ``P_at`` [Pa]; ``V`` [m^3]; ``dV_dh`` [m^2]; ``A_e`` [m^2]; ``dA_dh`` [m];
    ``kappa`` [-] (polytropic index).
    """
    return kappa * P * A_e * dV_dh / V - (P - P_at) * dA_dh


@dataclass(frozen=True)
class Shape:
    """A function of the spring variable x [m]: polynomial coefficients (ascending powers) or a
    table (x [m], value). ``values`` are in [m^3] for volumes and [m^2] for areas."""

    kind: int
    x: tuple[float, ...]
    values: tuple[float, ...]

    @classmethod
    def polynomial(cls, coefficients: list[float] | tuple[float, ...]) -> Shape:
        """Shape sum c_k x^k from ascending coefficients ``c_k`` [unit/m^k]."""
        return cls(SHAPE_POLY, tuple(0.0 for _ in coefficients), tuple(map(float, coefficients)))

    @classmethod
    def table(cls, x: list[float], values: list[float]) -> Shape:
        """Piecewise-linear shape through (x [m], values), x strictly increasing, >= 2 points."""
        if len(x) < 2 or len(x) != len(values) or np.any(np.diff(x) <= 0):
            raise ValueError("table needs >= 2 points with strictly increasing x")
        return cls(SHAPE_TABLE, tuple(map(float, x)), tuple(map(float, values)))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, int]:
        return np.array(self.x, float), np.array(self.values, float), len(self.values)

    def __call__(self, x: float) -> float:
        """Value at ``x`` [m]."""
        xs, ys, n = self.arrays()
        return shape_value(self.kind, xs, ys, n, float(x))

    def slope(self, x: float) -> float:
        """Derivative at ``x`` [m] [value/m]."""
        xs, ys, n = self.arrays()
        return shape_slope(self.kind, xs, ys, n, float(x))


@dataclass(frozen=True)
class AirSpring:
    """Air spring geometry and stopper.

    Parameters
    ----------
    volume : Shape
        V(x) [m^3].
    area : Shape
        A_e(x) [m^2].
    variable : str
        ``"height"`` (x = h, V grows with x) or ``"deflection"`` (x = d_A, + compression).
    x_0 : float
        Value of x at the reference (levelled) state [m].
    k_stop : float
        Stopper stiffness [N/m] (0: no stopper).
    c_comp, c_ext : float
        Stopper clearances in compression and extension from x_0 [m].
    """

    volume: Shape
    area: Shape
    variable: str = "height"
    x_0: float = 0.0
    k_stop: float = 0.0
    c_comp: float = 1.0
    c_ext: float = 1.0

    def deflection(self, x: float) -> float:
        """Deflection d_A [m] (+ compression) at spring variable ``x`` [m]."""
        return (self.x_0 - x) if self.variable == "height" else (x - self.x_0)

    def force(self, P: float, x: float, P_at: float) -> float:
        """Vertical force [N] at pressure ``P`` [Pa], variable ``x`` [m], ``P_at`` [Pa]."""
        F_S = stopper_force(self.deflection(x), self.c_comp, self.c_ext, self.k_stop)
        return air_spring_force(P, P_at, self.area(x), F_S)

    def stiffness(self, P: float, x: float, P_at: float, kappa: float) -> float:
        """Closed-spring stiffness -dF/dh [N/m] at ``P`` [Pa], ``x`` [m] (thesis eq. 12)."""
        s = 1.0 if self.variable == "height" else -1.0
        return closed_spring_stiffness(
            P, P_at, self.volume(x), s * self.volume.slope(x), self.area(x),
            s * self.area.slope(x), kappa,
        )
