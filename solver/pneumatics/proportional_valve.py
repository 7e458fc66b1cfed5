"""Proportional spool valve (thesis section 2.6, eq. 50-54, Table 3; Richer & Hurmuzlu 2000).

The spool position x_s opens a circular port of radius R_h towards supply (x_s > 0) or exhaust
(x_s < 0); the port is covered by a land of half-width p_w, so the open area is the circular
segment uncovered by the land edge (eq. 52-53, written with acos: 2 atan(sqrt((1-c)/(1+c))) =
acos(c)). The flow through the open area is the isentropic nozzle of eq. 54 with C2 =
sqrt(2k/(R(k-1))). The spool obeys eq. 51, M_s x_s'' + c_s x_s' + 2 k_s x_s = K_fc i_c; Table 3
gives no M_s, so M_s = 0 (first-order spool, time constant c_s / (2 k_s)) unless given.

Symbols
-------
======  =======================================  ======  ======================
symbol  meaning                                  unit    source
======  =======================================  ======  ======================
x_s     spool displacement (+ towards supply)    m       thesis eq. 50-53
R_h     port (hole) radius                       m       Table 3: 3 mm
p_w     half spool (land) width                  m       Table 3: 3.1 mm
n_h     number of active holes per path          -       Table 3: 1
C_f     discharge coefficient                    -       Table 3: 0.25
k_s     spool spring constant                    N/m     Table 3: 80
c_s     spool viscous friction coefficient       kg/s    Table 3: 7.5
K_fc    coil force coefficient                   N/A     Table 3: 2.78
i_c     coil current                             A       eq. 51
M_s     spool mass (not in Table 3)              kg      eq. 51
A_in    supply path area                         m^2     eq. 52
A_ex    exhaust path area                        m^2     eq. 53
======  =======================================  ======  ======================
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["circular_segment_area", "spool_areas", "spool_acceleration", "spool_static_position"]


@njit(cache=True, error_model="numpy")
def circular_segment_area(d: float, R_h: float) -> float:
    """Area [m^2] of a circle of radius ``R_h`` [m] beyond a chord at signed distance ``d`` [m]
    from its centre: R^2 acos(d/R) - d sqrt(R^2 - d^2); 0 for d >= R, pi R^2 for d <= -R."""
    if d >= R_h:
        return 0.0
    if d <= -R_h:
        return math.pi * R_h * R_h
    return R_h * R_h * math.acos(d / R_h) - d * math.sqrt(R_h * R_h - d * d)


@njit(cache=True, error_model="numpy")
def spool_areas(x_s: float, R_h: float, p_w: float, n_h: float) -> tuple[float, float]:
    """(A_in, A_ex) [m^2] at spool position ``x_s`` [m] (eq. 52-53); ``R_h``, ``p_w`` [m],
    ``n_h`` [-]. Both paths are closed while |x_s| <= p_w - R_h."""
    A_in = n_h * circular_segment_area(p_w - x_s, R_h)
    A_ex = n_h * circular_segment_area(p_w + x_s, R_h)
    return A_in, A_ex


@njit(cache=True, error_model="numpy")
def spool_acceleration(
    x_s: float, v_s: float, i_c: float, M_s: float, c_s: float, k_s: float, K_fc: float
) -> float:
    """x_s'' [m/s^2] from eq. 51 for ``x_s`` [m], ``v_s`` [m/s], ``i_c`` [A], ``M_s`` [kg] > 0,
    ``c_s`` [kg/s], ``k_s`` [N/m], ``K_fc`` [N/A]."""
    return (K_fc * i_c - c_s * v_s - 2.0 * k_s * x_s) / M_s


@njit(cache=True, error_model="numpy")
def spool_static_position(i_c: float, k_s: float, K_fc: float) -> float:
    """Steady spool position K_fc i_c / (2 k_s) [m] for current ``i_c`` [A]."""
    return K_fc * i_c / (2.0 * k_s)
