"""Differential pressure valve (DPV) between the left and right reservoirs of a bogie.

No flow while |P_1 - P_2| <= dP_set; above it the valve flows from the high to the low side as a
power-law orifice (paper eq. 7) driven by the excess e = |P_1 - P_2| - dP_set, with a linear band
e < dP_lin so the flow is Lipschitz (and zero) at the opening point.

Symbols
-------
=======  ==============================================  ============  ==================
symbol   meaning                                         unit          source
=======  ==============================================  ============  ==================
q_D      DPV mass flow, + from port 1 to port 2          kg/s          paper q_D, eq. 9
dP_set   opening pressure difference                     Pa            paper section 2.2
R_D      resistance of the open valve                    Pa^beta s/kg  paper eq. 7 form
beta_D   exponent of the open valve                      -             paper eq. 7 form
dP_lin   linear band of the excess pressure              Pa
=======  ==============================================  ============  ==================
"""

from __future__ import annotations

from numba import njit

from .orifice import power_law_mass_flow_c

__all__ = ["dpv_mass_flow", "dpv_mass_flow_c"]


@njit(cache=True, error_model="numpy")
def dpv_mass_flow(
    P_1: float, P_2: float, dP_set: float, R_D: float, beta_D: float, dP_lin: float
) -> float:
    """DPV mass flow [kg/s] from port 1 to port 2; ``P_1``, ``P_2`` [Pa] absolute,
    ``dP_set`` [Pa], ``R_D`` [Pa^beta s/kg], ``beta_D`` [-], ``dP_lin`` [Pa]."""
    return dpv_mass_flow_c(P_1, P_2, dP_set, R_D, beta_D, dP_lin, dP_lin ** (beta_D - 1.0))


@njit(cache=True, error_model="numpy")
def dpv_mass_flow_c(
    P_1: float, P_2: float, dP_set: float, R_D: float, beta_D: float, dP_lin: float,
    s_lin: float,
) -> float:
    """:func:`dpv_mass_flow` [kg/s] with the band slope factor ``s_lin`` = dP_lin^(beta_D - 1)
    [Pa^(beta-1)] precomputed; other arguments as there."""
    dP = P_1 - P_2
    e = abs(dP) - dP_set
    if e <= 0.0:
        return 0.0
    q = power_law_mass_flow_c(e, 0.0, R_D, beta_D, dP_lin, s_lin)
    return q if dP > 0.0 else -q
