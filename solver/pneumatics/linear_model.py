"""Linearised air spring + reservoir (thesis section 2.5.2, eq. 28-49; Quaglia & Sorli 2001).

Around h_0 the spring + secant-linearised orifice + reservoir is a three-element stiffness

    F/h (s) = -K(s),  K(s) = K_SV (s tau K_S/K_SV + 1) / (s tau + 1),  tau = R_f C_2 K_V12/K_V1

(eq. 47) and on a sprung mass M the road-to-body transmissibility is z/x = K(s) / (M s^2 + K(s))
(eq. 49, derived again from eq. 30-35 and 48 because the printed denominator is garbled).
All curves |z/x|(f) for 0 < R_f < inf pass through one point B where the R_f -> 0 and
R_f -> inf curves cross: omega_B^2 = 2 K_S K_SV / (M (K_S + K_SV)), |z/x|_B = (K_S + K_SV) /
(K_S - K_SV).

Symbols
-------
=======  =================================================  ==========  =====================
symbol   meaning                                            unit        source
=======  =================================================  ==========  =====================
n        polytropic index c_p / c_v                         -           thesis eq. 10
p_10     initial spring pressure (absolute)                 Pa          Table 1
nu       dV/dh at h_0                                       m^2         eq. 57
alpha    dA_eff/dh at h_0                                   m           eq. 58
K_V1     volumetric stiffness n p_10 nu A_0 / V_10          N/m         eq. 39
K_A      area stiffness -(p_10 - p_atm) alpha               N/m         eq. 40
K_V12    volumetric stiffness with the reservoir            N/m         eq. 43
K_S      K_V1 + K_A (valve closed)                          N/m         eq. 38
K_SV     K_V12 + K_A (valve open)                           N/m         eq. 43
C_2      pneumatic capacity V_2 / (n R T_20)                kg/Pa       eq. 46
R_f      linear flow resistance (p_1 - p_2) / mdot          Pa s/kg     eq. 35-36
b_star   secant pressure ratio, b < b* < 1                  -           eq. 36
f_S      natural frequency, spring only                     Hz          eq. 44
f_SV     natural frequency, spring + reservoir              Hz          eq. 45
=======  =================================================  ==========  =====================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

__all__ = [
    "LinearSpring",
    "crossing_point",
    "displacement_transmissibility",
    "dynamic_stiffness",
    "natural_frequencies",
    "optimal_resistance",
    "peak_frequency",
    "resistance_from_conductance",
]


@dataclass(frozen=True)
class LinearSpring:
    """Linear model constants (eq. 39-46): stiffnesses [N/m], C_2 [kg/Pa], M [kg]."""

    K_V1: float
    K_A: float
    K_V12: float
    C_2: float
    M: float

    @property
    def K_S(self) -> float:
        """Closed-valve stiffness K_V1 + K_A [N/m]."""
        return self.K_V1 + self.K_A

    @property
    def K_SV(self) -> float:
        """Open-valve stiffness K_V12 + K_A [N/m]."""
        return self.K_V12 + self.K_A

    @classmethod
    def from_data(
        cls, n: float, p_10: float, p_atm: float, nu: float, alpha: float, A_0: float,
        V_10: float, V_20: float, R: float, T_20: float, M: float,
    ) -> LinearSpring:
        """Constants from the operating point: ``n`` [-], ``p_10``, ``p_atm`` [Pa] absolute,
        ``nu`` [m^2], ``alpha`` [m], ``A_0`` [m^2], ``V_10``, ``V_20`` [m^3], ``R`` [J/(kg K)],
        ``T_20`` [K], ``M`` [kg]."""
        K_V1 = n * p_10 * nu * A_0 / V_10
        K_V12 = n * p_10 * nu * A_0 / (V_10 + V_20)
        K_A = -(p_10 - p_atm) * alpha
        return cls(K_V1, K_A, K_V12, V_20 / (n * R * T_20), M)

    def tau(self, R_f: float) -> float:
        """Time constant R_f C_2 K_V12/K_V1 [s] for resistance ``R_f`` [Pa s/kg]."""
        return R_f * self.C_2 * self.K_V12 / self.K_V1


def natural_frequencies(lin: LinearSpring) -> tuple[float, float]:
    """(f_S, f_SV) [Hz], eq. 44-45."""
    return (math.sqrt(lin.K_S / lin.M) / (2 * math.pi),
            math.sqrt(lin.K_SV / lin.M) / (2 * math.pi))


def dynamic_stiffness(lin: LinearSpring, R_f: float, f: np.ndarray) -> np.ndarray:
    """K(i 2 pi f) = -F/h [N/m] (complex), eq. 47, for ``R_f`` [Pa s/kg] and ``f`` [Hz]."""
    s = 2j * np.pi * np.asarray(f, float)
    tau = lin.tau(R_f)
    return lin.K_SV * (s * tau * lin.K_S / lin.K_SV + 1.0) / (s * tau + 1.0)


def displacement_transmissibility(lin: LinearSpring, R_f: float, f: np.ndarray) -> np.ndarray:
    """z/x (complex) [-], eq. 49, for ``R_f`` [Pa s/kg] and frequencies ``f`` [Hz]."""
    s = 2j * np.pi * np.asarray(f, float)
    K = dynamic_stiffness(lin, R_f, f)
    return K / (lin.M * s**2 + K)


def crossing_point(lin: LinearSpring) -> tuple[float, float]:
    """(f_B [Hz], |z/x|_B [-]): the point common to all |z/x| curves."""
    w2 = 2.0 * lin.K_S * lin.K_SV / (lin.M * (lin.K_S + lin.K_SV))
    return math.sqrt(w2) / (2 * math.pi), (lin.K_S + lin.K_SV) / (lin.K_S - lin.K_SV)


def peak_frequency(lin: LinearSpring, R_f: float) -> tuple[float, float]:
    """(frequency [Hz], |z/x|) of the resonance peak for ``R_f`` [Pa s/kg]."""
    f_S, f_SV = natural_frequencies(lin)
    res = minimize_scalar(
        lambda f: -abs(displacement_transmissibility(lin, R_f, np.array([f]))[0]),
        bounds=(0.5 * f_SV, 1.5 * f_S), method="bounded", options={"xatol": 1e-9},
    )
    return float(res.x), float(-res.fun)


def optimal_resistance(lin: LinearSpring) -> float:
    """R_f [Pa s/kg] whose |z/x| peak sits at the common point B (thesis section 4.1)."""
    f_B, _ = crossing_point(lin)
    tau_B = 1.0 / (2 * math.pi * f_B)
    R_B = tau_B / (lin.C_2 * lin.K_V12 / lin.K_V1)
    g = lambda lr: peak_frequency(lin, 10.0**lr)[0] - f_B
    return 10.0 ** brentq(g, math.log10(R_B) - 2, math.log10(R_B) + 2, xtol=1e-10)


def resistance_from_conductance(C: float, b_star: float, rho_ref: float) -> float:
    """Secant resistance R_f = (1 - b*) / (rho_ref C) [Pa s/kg], eq. 36; ``C`` [m^3/(s Pa)],
    ``b_star`` [-], ``rho_ref`` [kg/m^3]."""
    return (1.0 - b_star) / (rho_ref * C)
