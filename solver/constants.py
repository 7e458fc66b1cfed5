"""Physical constants in SI units.

Symbols
-------
=========  ==========================================  ===========  ==========================
symbol     meaning                                     unit         source
=========  ==========================================  ===========  ==========================
g          standard gravity                            m/s^2        CGPM 1901 (exact)
R_air      specific gas constant of dry air            J/(kg K)     8.314462618 / 0.0289647
kappa_air  ratio of specific heats of dry air c_p/c_v  -            ISO 6358-1:2013 (1.4)
p_atm      standard atmospheric pressure (absolute)    Pa           ISO 2533 (exact)
T_ref      reference temperature (ISO 6358 ANR)        K            ISO 8778 (20 degC)
rho_ref    air density at p_atm and T_ref              kg/m^3       p_atm / (R_air T_ref)
=========  ==========================================  ===========  ==========================
"""

from __future__ import annotations

g: float = 9.80665
R_air: float = 8.314462618 / 0.0289647  # = 287.05 J/(kg K); molar mass of dry air, ISO 2533
kappa_air: float = 1.4
p_atm: float = 101325.0
T_ref: float = 293.15
rho_ref: float = p_atm / (R_air * T_ref)
