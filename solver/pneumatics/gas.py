"""Ideal-gas and polytropic relations.

Every volume of the network holds an air mass m in a volume V; its state follows the polytropic
law of paper eq. 5 (thesis eq. 10 and 17) from a reference state (P_0, rho_0), and its temperature
follows from the ideal gas law (thesis eq. 16).

Symbols
-------
=======  ===============================================  ========  =========================
symbol   meaning                                          unit      source
=======  ===============================================  ========  =========================
P        absolute pressure                                Pa        paper eq. 5
P_0      reference pressure (equilibrium state)           Pa        paper eq. 5, thesis p10
rho      density m / V                                    kg/m^3    thesis eq. 15
rho_0    reference density at P_0                         kg/m^3    paper eq. 5
kappa    polytropic index, 1 (isothermal) .. 1.4          -         paper eq. 5, thesis n
T        temperature P / (rho R)                          K         thesis eq. 16
R        specific gas constant                            J/(kg K)  thesis Table 1
=======  ===============================================  ========  =========================

With mass as the state, dP/dt = kappa P (mdot/m - Vdot/V) follows by differentiation and is thesis
eq. 18 / 23; the integrator never needs Vdot.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "density_from_pressure",
    "ideal_gas_density",
    "ideal_gas_temperature",
    "polytropic_pressure",
    "polytropic_temperature",
]


@njit(cache=True)
def polytropic_pressure(m: float, V: float, P_0: float, rho_0: float, kappa: float) -> float:
    """Pressure of mass ``m`` [kg] in volume ``V`` [m^3], P = P_0 (rho/rho_0)^kappa [Pa].

    ``P_0`` [Pa] and ``rho_0`` [kg/m^3] are the reference state, ``kappa`` [-] the index.
    """
    return P_0 * (m / (V * rho_0)) ** kappa


@njit(cache=True)
def density_from_pressure(P: float, P_0: float, rho_0: float, kappa: float) -> float:
    """Inverse of :func:`polytropic_pressure`: density [kg/m^3] at pressure ``P`` [Pa]."""
    return rho_0 * (P / P_0) ** (1.0 / kappa)


@njit(cache=True)
def ideal_gas_density(P: float, T: float, R: float) -> float:
    """rho = P / (R T) [kg/m^3] for pressure ``P`` [Pa], temperature ``T`` [K], ``R`` [J/(kg K)]."""
    return P / (R * T)


@njit(cache=True)
def ideal_gas_temperature(P: float, rho: float, R: float) -> float:
    """T = P / (rho R) [K] for pressure ``P`` [Pa], density ``rho`` [kg/m^3], ``R`` [J/(kg K)]."""
    return P / (rho * R)


@njit(cache=True)
def polytropic_temperature(P: float, P_0: float, T_0: float, kappa: float) -> float:
    """T = T_0 (P/P_0)^((kappa-1)/kappa) [K] (thesis eq. 18 factor), ``P``, ``P_0`` [Pa]."""
    return T_0 * math.pow(P / P_0, (kappa - 1.0) / kappa)
