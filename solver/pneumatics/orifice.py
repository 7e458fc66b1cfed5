"""Flow laws of restrictions: power-law orifice, ISO 6358 orifice, isentropic nozzle.

Each law is one compiled pure function of the upstream/downstream absolute pressures and the
temperatures of both ports; the mass flow is positive from port 1 to port 2 and the law is
antisymmetric: q(P_1, P_2, T_1, T_2) = -q(P_2, P_1, T_2, T_1). The upstream temperature is used.

Symbols
-------
=========  =================================================  ================  ==================
symbol     meaning                                            unit              source
=========  =================================================  ================  ==================
q          mass flow, + from port 1 to port 2                 kg/s              paper q_A
P_1, P_2   absolute pressures of the ports                    Pa
T_1, T_2   temperatures of the ports                          K
R          power-law resistance                               Pa^beta s/kg      paper eq. 7
beta       power-law exponent                                 -                 paper eq. 7
dP_lin     half-width of the linear band of the power law     Pa
C          sonic conductance                                  m^3/(s Pa)        ISO 6358, th. 24
b          critical pressure ratio                            -                 ISO 6358, th. 24
beta_lam   pressure ratio where laminar flow starts           -                 thesis eq. 24-25
m_sub      subsonic index (0.5 in thesis eq. 24)              -                 ISO 6358-1:2013
dp_crack   cracking pressure (0: none)                        Pa                ISO 6358-3
rho_ref    density at the conductance reference state         kg/m^3            thesis rho_atm
T_ref      reference temperature of C                         K                 thesis T_env
C_f A      discharge coefficient times area                   m^2               thesis eq. 54
k          ratio of specific heats                            -                 thesis Table 3
R_gas      specific gas constant                              J/(kg K)
r_lin      pressure ratio above which the nozzle is linear    -                 (regularisation)
=========  =================================================  ================  ==================

References
----------
T. Tanaka, H. Sugiyama, QR of RTRI 62(2), 2021, eq. 7. doi:10.2219/rtriqr.62.2_142
ISO 6358-1:2013 Pneumatic fluid power - Determination of flow-rate characteristics.
V. M. Pacini, MSc thesis, Politecnico di Torino, eq. 24-25 and 54 (C2 = sqrt(2k/(R(k-1)))).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "beater_conductance",
    "iso6358_mass_flow",
    "iso6358_subsonic_factor",
    "nozzle_critical_ratio",
    "nozzle_flow_function",
    "isentropic_nozzle_mass_flow",
    "isentropic_nozzle_mass_flow_c",
    "nozzle_constants",
    "nozzle_flow_function_c",
    "nozzle_flow_tail",
    "nozzle_reduced_ratio",
    "power_law_mass_flow",
    "power_law_mass_flow_c",
]


@njit(cache=True, error_model="numpy")
def power_law_mass_flow(P_1: float, P_2: float, R: float, beta: float, dP_lin: float) -> float:
    """Power-law orifice, paper eq. 7: R q = sign(dP) |dP|^beta, dP = P_1 - P_2.

    Inside |dP| < ``dP_lin`` [Pa] the law is the secant line q = dP dP_lin^(beta-1) / R, which
    meets the power law at the band edges, so q is Lipschitz at dP = 0.

    Parameters
    ----------
    P_1, P_2 : float
        Absolute port pressures [Pa].
    R : float
        Resistance [Pa^beta s/kg].
    beta : float
        Exponent [-] (0 < beta <= 1 in practice).
    dP_lin : float
        Half-width of the linear band [Pa] (0 disables it).

    Returns
    -------
    float
        Mass flow from port 1 to port 2 [kg/s].
    """
    return power_law_mass_flow_c(P_1, P_2, R, beta, dP_lin, dP_lin ** (beta - 1.0))


@njit(cache=True, error_model="numpy")
def power_law_mass_flow_c(
    P_1: float, P_2: float, R: float, beta: float, dP_lin: float, s_lin: float
) -> float:
    """:func:`power_law_mass_flow` [kg/s] with the band slope factor ``s_lin`` = dP_lin^(beta-1)
    [Pa^(beta-1)] precomputed (compiled networks store it per link); ``P_1``, ``P_2``,
    ``dP_lin`` [Pa], ``R`` [Pa^beta s/kg], ``beta`` [-]."""
    dP = P_1 - P_2
    a = abs(dP)
    if a < dP_lin:
        return dP * s_lin / R
    if dP == 0.0:
        return 0.0
    q = (math.sqrt(a) if beta == 0.5 else a**beta) / R
    return q if dP > 0.0 else -q


@njit(cache=True, error_model="numpy")
def iso6358_subsonic_factor(r: float, b: float, beta_lam: float, m_sub: float) -> float:
    """Flow factor phi(r) = q / (C rho_ref P_up sqrt(T_ref/T_up)) [-] of ISO 6358 (thesis 24-25).

    ``r`` = P_down/P_up [-] in [0, 1]; choked (phi = 1) for r <= ``b``; subsonic
    [1 - ((r-b)/(1-b))^2]^m_sub for b < r <= ``beta_lam``; laminar, linear in (1 - r) and zero at
    r = 1, above ``beta_lam`` (thesis eq. 25 gives the slope k1 so that phi is continuous).
    """
    if r <= b:
        return 1.0
    if r <= beta_lam:
        x = (r - b) / (1.0 - b)
        return (1.0 - x * x) ** m_sub
    x = (beta_lam - b) / (1.0 - b)
    phi_lam = (1.0 - x * x) ** m_sub
    return phi_lam * (1.0 - r) / (1.0 - beta_lam)


@njit(cache=True, error_model="numpy")
def iso6358_mass_flow(
    P_1: float,
    P_2: float,
    T_1: float,
    T_2: float,
    C: float,
    b: float,
    beta_lam: float,
    m_sub: float,
    dp_crack: float,
    rho_ref: float,
    T_ref: float,
) -> float:
    """ISO 6358 orifice (thesis eq. 24-25): laminar / subsonic / choked mass flow [kg/s].

    The thesis prints the subsonic factor with (p_o - b); the pressure ratio r = p_o/p_i is
    meant (ISO 6358-1), as used here.

    Parameters
    ----------
    P_1, P_2 : float
        Absolute port pressures [Pa].
    T_1, T_2 : float
        Port temperatures [K]; the upstream one is used.
    C : float
        Sonic conductance [m^3/(s Pa)].
    b : float
        Critical pressure ratio [-].
    beta_lam : float
        Pressure ratio above which the flow is laminar [-] (b < beta_lam < 1).
    m_sub : float
        Subsonic index [-] (0.5 in thesis eq. 24).
    dp_crack : float
        Cracking pressure [Pa]: the upstream pressure is reduced by it and there is no flow while
        the pressure difference is below it (0 for a plain orifice).
    rho_ref : float
        Density at the reference state of ``C`` [kg/m^3].
    T_ref : float
        Reference temperature of ``C`` [K].

    Returns
    -------
    float
        Mass flow from port 1 to port 2 [kg/s].
    """
    if P_1 >= P_2:
        P_u, P_d, T_u, sgn = P_1 - dp_crack, P_2, T_1, 1.0
    else:
        P_u, P_d, T_u, sgn = P_2 - dp_crack, P_1, T_2, -1.0
    if P_u <= P_d:
        return 0.0
    phi = iso6358_subsonic_factor(P_d / P_u, b, beta_lam, m_sub)
    return sgn * C * rho_ref * P_u * math.sqrt(T_ref / T_u) * phi


@njit(cache=True, error_model="numpy")
def nozzle_critical_ratio(k: float) -> float:
    """Critical pressure ratio P_cr = (2/(k+1))^(k/(k-1)) [-] for ratio of specific heats ``k``."""
    return (2.0 / (k + 1.0)) ** (k / (k - 1.0))


@njit(cache=True, error_model="numpy")
def nozzle_flow_function(r: float, k: float, R_gas: float, r_lin: float) -> float:
    """Flow function psi(r) [sqrt(kg K/J)] of the isentropic nozzle (thesis eq. 54).

    psi = C1 for r <= P_cr (choked), C2 r^(1/k) sqrt(1 - r^((k-1)/k)) above, with
    C1 = sqrt(k/R (2/(k+1))^((k+1)/(k-1))) and C2 = sqrt(2k/(R(k-1))) (the standard constant;
    with it psi is continuous at P_cr). For r > ``r_lin`` [-] psi is the straight line to
    psi(1) = 0, which keeps the flow Lipschitz at zero pressure difference (r_lin >= 1: off).
    """
    inv_k, crit, C1, C2, r_chk = nozzle_constants(k, R_gas)
    return nozzle_flow_function_c(r, inv_k, crit, C1, C2, r_chk, r_lin)


@njit(cache=True, error_model="numpy")
def nozzle_constants(k: float, R_gas: float) -> tuple[float, float, float, float, float]:
    """Constants of the nozzle flow function for ``k`` [-] and ``R_gas`` [J/(kg K)]:
    (1/k [-], 2/(k+1) [-], C1 [sqrt(kg K/J)], C2 [sqrt(kg K/J)]) of thesis eq. 54, and
    r_chk = 0.999 P_cr [-]: pressure ratios below it are choked beyond any rounding doubt, so
    the flow function skips its power there (same result as the full test)."""
    inv_k = 1.0 / k
    crit = 2.0 / (k + 1.0)
    C1 = math.sqrt(k / R_gas * (2.0 / (k + 1.0)) ** ((k + 1.0) / (k - 1.0)))
    C2 = math.sqrt(2.0 * k / (R_gas * (k - 1.0)))
    r_chk = 0.999 * crit ** (k / (k - 1.0))
    return inv_k, crit, C1, C2, r_chk


@njit(cache=True, error_model="numpy")
def nozzle_flow_function_c(
    r: float, inv_k: float, crit: float, C1: float, C2: float, r_chk: float, r_lin: float
) -> float:
    """:func:`nozzle_flow_function` [sqrt(kg K/J)] with the constants of
    :func:`nozzle_constants` precomputed (``inv_k``, ``crit``, ``r_chk`` [-], ``C1``, ``C2``
    [sqrt(kg K/J)]); ``r``, ``r_lin`` [-]. Assembled from :func:`nozzle_reduced_ratio` and
    :func:`nozzle_flow_tail` (compiled networks evaluate the power r^(1/k) in between from a
    table)."""
    r, scale = nozzle_reduced_ratio(r, r_lin)
    if r >= 1.0:
        return 0.0
    if r <= r_chk:  # surely choked: the test in nozzle_flow_tail would say so too
        return scale * C1
    return nozzle_flow_tail(r, r**inv_k if r > 0.0 else 0.0, scale, crit, C1, C2)


@njit(cache=True, error_model="numpy")
def nozzle_reduced_ratio(r: float, r_lin: float) -> tuple[float, float]:
    """(r, scale) [-] of the flow function at pressure ratio ``r`` [-]: above ``r_lin`` [-] the
    function is the straight line from psi(r_lin) to psi(1) = 0, i.e. scale psi(r_lin)."""
    scale = 1.0
    if r > r_lin:
        scale = (1.0 - r) / (1.0 - r_lin)
        r = r_lin
    return r, scale


@njit(cache=True, error_model="numpy")
def nozzle_flow_tail(
    r: float, r_1k: float, scale: float, crit: float, C1: float, C2: float
) -> float:
    """Flow function [sqrt(kg K/J)] at the reduced ratio ``r`` [-] (r_chk < r < 1) given
    ``r_1k`` = r^(1/k) [-] and the line factor ``scale`` [-]; ``crit`` [-], ``C1``, ``C2``
    [sqrt(kg K/J)] as in :func:`nozzle_constants`."""
    # r <= P_cr  <=>  r^((k-1)/k) = r / r^(1/k) <= 2/(k+1)  (no second power needed)
    if r <= 0.0 or r / r_1k <= crit:
        return scale * C1
    return scale * C2 * r_1k * math.sqrt(1.0 - r / r_1k)


@njit(cache=True, error_model="numpy")
def isentropic_nozzle_mass_flow(
    P_1: float, P_2: float, T_1: float, T_2: float, CfA: float, k: float, R_gas: float, r_lin: float
) -> float:
    """Isentropic nozzle with discharge coefficient, thesis eq. 54: q = C_f A P_u psi / sqrt(T_u).

    Parameters
    ----------
    P_1, P_2 : float
        Absolute port pressures [Pa].
    T_1, T_2 : float
        Port temperatures [K]; the upstream one is used.
    CfA : float
        Discharge coefficient times flow area [m^2].
    k : float
        Ratio of specific heats [-].
    R_gas : float
        Specific gas constant [J/(kg K)].
    r_lin : float
        Pressure ratio above which the flow is linearised to zero at r = 1 [-] (>= 1: off).

    Returns
    -------
    float
        Mass flow from port 1 to port 2 [kg/s].
    """
    inv_k, crit, C1, C2, r_chk = nozzle_constants(k, R_gas)
    return isentropic_nozzle_mass_flow_c(P_1, P_2, T_1, T_2, CfA, inv_k, crit, C1, C2, r_chk,
                                         r_lin)


@njit(cache=True, error_model="numpy")
def isentropic_nozzle_mass_flow_c(
    P_1: float, P_2: float, T_1: float, T_2: float, CfA: float,
    inv_k: float, crit: float, C1: float, C2: float, r_chk: float, r_lin: float,
) -> float:
    """:func:`isentropic_nozzle_mass_flow` [kg/s] with the constants of :func:`nozzle_constants`
    precomputed; ``P_1``, ``P_2`` [Pa], ``T_1``, ``T_2`` [K], ``CfA`` [m^2], ``inv_k``,
    ``crit``, ``r_chk``, ``r_lin`` [-], ``C1``, ``C2`` [sqrt(kg K/J)]."""
    if P_1 >= P_2:
        if P_1 <= 0.0:
            return 0.0
        return CfA * P_1 / math.sqrt(T_1) * nozzle_flow_function_c(P_2 / P_1, inv_k, crit, C1,
                                                                    C2, r_chk, r_lin)
    return -CfA * P_2 / math.sqrt(T_2) * nozzle_flow_function_c(P_1 / P_2, inv_k, crit, C1, C2,
                                                                 r_chk, r_lin)


def beater_conductance(d: float) -> float:
    """Sonic conductance [m^3/(s Pa)] of a sharp orifice of diameter ``d`` [m], C = 0.128e-8 d^2
    with d in mm (Beater 2007, quoted in thesis section 2.5.1.3)."""
    return 0.128e-8 * (d * 1e3) ** 2
