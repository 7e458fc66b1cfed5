"""Creepages of a wheel and nonlinear creep-force laws (Levi-Chartet, Shen-Hedrick-Elkins, Polach).

Symbols
-------
=========  ==================================================================  ========
symbol     meaning                                                             unit
=========  ==================================================================  ========
V          forward speed of the track frame (wheelset centre) along the track   m/s
kappa      track curvature, + for a left-hand curve                            1/m
r, r0      rolling radius at the contact point, nominal rolling radius         m
y_c        lateral contact position on the wheelset, left positive             m
gamma      contact angle in the wheelset y-z plane (see lookup.py for the sign)  rad
y, y_dot   wheelset lateral displacement and velocity relative to the track    m, m/s
psi        wheelset yaw relative to the track                                  rad
psi_dot    wheelset yaw rate relative to the track                             rad/s
omega_p    spin (pitch-rate) perturbation: Omega = V/r0 + omega_p               rad/s
xi, eta    longitudinal and lateral creepage                                   -
phi        spin creepage                                                       1/m
N          normal force                                                        N
a, b       contact semi-axes (a along the rolling direction)                   m
c = sqrt(ab)                                                                   m
G          shear modulus                                                       Pa
mu         friction coefficient                                                -
C11..C33   Kalker's coefficients (kalker.py)                                    -
F_x, F_y   creep forces on the wheel along x and along the lateral tangent t    N
M_z        spin moment on the wheel about the contact normal n                 N m
=========  ==================================================================  ========

Contact frame of a wheel: x forward; t the lateral tangent of the contact plane with a positive
wheelset-y component, t = (cos g, sin g) left and (cos g, -sin g) right in the wheelset (y, z)
plane; n = x cross t the normal from the rail into the wheel ((-sin g, cos g) left,
(+sin g, cos g) right). The creepages are the velocity of the wheel material at the contact point
relative to the rail, divided by V, and the force on the wheel opposes them (Kalker's linear
theory: F_x = -G c^2 C11 xi, F_y = -G c^2 C22 eta - G c^3 C23 phi,
M_z = G c^3 C23 eta - G c^4 C33 phi).

Creepages (moving track frame, small angles; Garg & Dukkipati 1984 §5.2 with the track-frame
rotation kappa V added), with s = +1 on the left and -1 on the right wheel,
Omega = V/r0 + omega_p and omega_z = V kappa + psi_dot:

    xi  = [V (1 - kappa (y + y_c)) - psi_dot y_c - Omega r] / V
    eta = (y_dot + r roll_dot - V psi) / (V cos gamma)
    phi = (omega_z cos gamma - s Omega sin gamma) / V

Both parts of eta are sliding rates along the contact tangent t of the true contact point. The
rate part: a wheel that follows the rail surface moves vertically by y_dot tan gamma, so its
rate along t is y_dot / cos gamma. The yaw part: the wheel yawed by psi touches the prismatic
rail where its normal has no x component, a lead angle psi tan gamma round the wheel from the
point below the axle; there the spin adds a vertical velocity V psi tan gamma to the lateral
-V psi, and along t the two give -V psi / cos gamma (checked against the exact contact point of
a yawed cone in tests/contact/test_contact_creep.py; projecting -V psi at the point below the
axle, -V psi cos gamma, misses the lead and is 5.6 times too small on a 65 deg flank).

V must be > 0 (for a stationary rig use a small reference speed).

Laws (F_lin = (F_x, F_y) of Kalker's linear theory, |F_lin| its magnitude, mu N the limit):

* ``levi_chartet``: F = mu N (1 - exp(-|F_lin|/(mu N))), the exponential saturation of the
  resultant linear creep force. The seed paper names "Levi-Chartet's nonlinear creep force model"
  without giving it; this is the form used under that name here.
* ``johnson_vermeulen`` (Shen-Hedrick-Elkins form): with u = |F_lin|/(mu N),
  F = mu N (u - u^2/3 + u^3/27) for u < 3, else mu N.
* ``polach`` (Polach 2000): F = 2 mu N/pi (k_A e/(1 + (k_A e)^2) + arctan(k_S e)),
  e = G pi a b c_jj s_C/(4 mu N), c_jj = sqrt((C11 xi/s)^2 + (C22 eta/s)^2), s = |(xi, eta)|,
  s_C = |(xi, eta_C)| with eta_C = eta + phi a where |eta + phi a| > |eta| (else eta);
  F_x = -F xi/s_C, F_y = -F eta/s_C plus the spin lateral force of Polach's eq. (13)-(16), which
  rises with the Kalker slope G c^3 C23 and falls back towards 0 at large spin (full-slip
  rotation has no resultant); k_A = k_S = 1 (the 2000 form) keeps the Kalker slope.

For the first two the force direction is that of F_lin; the spin moment of every law is Kalker's
linear M_z scaled by the same factor |F|/|F_lin| (a common choice; none of the three papers
prescribes M_z).

References
----------
V. K. Garg, R. V. Dukkipati, Dynamics of Railway Vehicle Systems, Academic Press, 1984, ch. 5.
Z. Y. Shen, J. K. Hedrick, J. A. Elkins, A comparison of alternative creep force models for rail
vehicle dynamic analysis, Vehicle System Dynamics 12 (1983) 79-83. doi:10.1080/00423118308968725
O. Polach, A fast wheel-rail forces calculation computer code, Vehicle System Dynamics 33 Suppl.
(2000) 728-739. doi:10.1080/00423114.1999.12063125
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import RailvizError

__all__ = [
    "CREEP_LAWS",
    "creep_force",
    "creep_force_kernel",
    "creepages",
    "creepages_cs",
    "johnson_vermeulen",
    "kalker_linear",
    "law_code",
    "levi_chartet",
    "polach",
]

#: creep law name -> integer code used by the compiled kernels
CREEP_LAWS: dict[str, int] = {"levi_chartet": 0, "johnson_vermeulen": 1, "polach": 2}


@njit(cache=True)
def creepages(side: int, V: float, kappa: float, r: float, r0: float, y_c: float, gamma: float,
              y: float, y_dot: float, psi: float, psi_dot: float, omega_p: float = 0.0,
              roll_dot: float = 0.0) -> tuple:
    """Creepages (xi, eta, phi) of one wheel from the wheelset motion in the moving track frame.

    Parameters
    ----------
    side : int
        0 = left wheel, 1 = right wheel [-].
    V : float
        Forward speed [m/s], > 0.
    kappa : float
        Track curvature, + left [1/m].
    r : float
        Rolling radius at the contact [m].
    r0 : float
        Nominal rolling radius [m].
    y_c : float
        Lateral contact position on the wheelset, left positive [m].
    gamma : float
        Contact angle (sign convention of lookup.py) [rad].
    y : float
        Wheelset lateral displacement relative to the track [m].
    y_dot : float
        Wheelset lateral velocity relative to the track [m/s].
    psi : float
        Wheelset yaw relative to the track [rad].
    psi_dot : float
        Wheelset yaw rate relative to the track [rad/s].
    omega_p : float
        Spin perturbation, Omega = V/r0 + omega_p [rad/s].
    roll_dot : float
        Wheelset roll rate relative to the track [rad/s].

    Returns
    -------
    (xi, eta, phi) : tuple of float
        Longitudinal [-], lateral [-] and spin [1/m] creepage.
    """
    return creepages_cs(side, V, kappa, r, r0, y_c, math.cos(gamma), math.sin(gamma), y, y_dot,
                        psi, psi_dot, omega_p, roll_dot)


@njit(cache=True)
def creepages_cs(side: int, V: float, kappa: float, r: float, r0: float, y_c: float,
                 cos_g: float, sin_g: float, y: float, y_dot: float, psi: float,
                 psi_dot: float, omega_p: float, roll_dot: float) -> tuple:
    """:func:`creepages` from cos and sin of the contact angle (``cos_g``, ``sin_g`` [-]),
    for a caller that has them already (the same bits)."""
    s = 1.0 if side == 0 else -1.0
    Omega = V / r0 + omega_p
    omega_z = V * kappa + psi_dot
    xi = (V * (1.0 - kappa * (y + y_c)) - psi_dot * y_c - Omega * r) / V
    eta = (y_dot + r * roll_dot - V * psi) / (V * cos_g)
    phi = (omega_z * cos_g - s * Omega * sin_g) / V
    return xi, eta, phi


@njit(cache=True)
def kalker_linear(a: float, b: float, c11: float, c22: float, c23: float, c33: float,
                  xi: float, eta: float, phi: float, G: float) -> tuple:
    """Kalker's linear creep forces (F_x [N], F_y [N], M_z [N m]).

    Parameters
    ----------
    a, b : float
        Semi-axes [m].
    c11, c22, c23, c33 : float
        Kalker's coefficients [-].
    xi, eta : float
        Longitudinal and lateral creepage [-].
    phi : float
        Spin creepage [1/m].
    G : float
        Shear modulus [Pa].
    """
    c2 = a * b
    c = math.sqrt(c2)
    Fx = -G * c2 * c11 * xi
    Fy = -G * c2 * c22 * eta - G * c2 * c * c23 * phi
    Mz = G * c2 * c * c23 * eta - G * c2 * c2 * c33 * phi
    return Fx, Fy, Mz


@njit(cache=True)
def levi_chartet(N: float, a: float, b: float, c11: float, c22: float, c23: float, c33: float,
                 xi: float, eta: float, phi: float, mu: float, G: float) -> tuple:
    """Exponential saturation of the resultant Kalker force (F_x [N], F_y [N], M_z [N m]).

    Parameters are those of :func:`creep_force` (N [N], a, b [m], c_ij [-], xi, eta [-],
    phi [1/m], mu [-], G [Pa]).
    """
    Fx, Fy, Mz = kalker_linear(a, b, c11, c22, c23, c33, xi, eta, phi, G)
    F_lin = math.hypot(Fx, Fy)
    muN = mu * N
    if muN <= 0.0:
        return 0.0, 0.0, 0.0
    if F_lin <= 0.0:
        return 0.0, 0.0, Mz
    u = F_lin / muN
    if u < 1e-8:
        eps = 1.0 - 0.5 * u
    else:
        eps = -math.expm1(-u) / u
    return eps * Fx, eps * Fy, eps * Mz


@njit(cache=True)
def johnson_vermeulen(N: float, a: float, b: float, c11: float, c22: float, c23: float,
                      c33: float, xi: float, eta: float, phi: float, mu: float, G: float) -> tuple:
    """Johnson-Vermeulen saturation in the Shen-Hedrick-Elkins form (F_x [N], F_y [N], M_z [N m]).

    Parameters are those of :func:`creep_force`.
    """
    Fx, Fy, Mz = kalker_linear(a, b, c11, c22, c23, c33, xi, eta, phi, G)
    F_lin = math.hypot(Fx, Fy)
    muN = mu * N
    if muN <= 0.0:
        return 0.0, 0.0, 0.0
    if F_lin <= 0.0:
        return 0.0, 0.0, Mz
    u = F_lin / muN
    if u < 3.0:
        eps = 1.0 - u / 3.0 + u * u / 27.0
    else:
        eps = 1.0 / u
    return eps * Fx, eps * Fy, eps * Mz


@njit(cache=True)
def polach(N: float, a: float, b: float, c11: float, c22: float, c23: float, c33: float,
           xi: float, eta: float, phi: float, mu: float, G: float, k_A: float = 1.0,
           k_S: float = 1.0) -> tuple:
    """Polach's creep force method (F_x [N], F_y [N], M_z [N m]).

    Parameters are those of :func:`creep_force`, plus the reduction factors k_A, k_S [-]
    (Polach 2005; 1.0 gives the 2000 method with the Kalker slope).
    """
    muN = mu * N
    Fx_l, Fy_l, Mz_l = kalker_linear(a, b, c11, c22, c23, c33, xi, eta, phi, G)
    if muN <= 0.0:
        return 0.0, 0.0, 0.0
    s = math.hypot(xi, eta)
    # creepage including the spin (Polach 2000 eq. 10-11): eta_C = eta + phi a when that is larger
    eta_C = eta + phi * a
    if abs(eta_C) <= abs(eta):
        eta_C = eta
    s_C = math.hypot(xi, eta_C)
    if s_C <= 0.0:
        return 0.0, 0.0, Mz_l
    Fx = 0.0
    Fy = 0.0
    if s > 0.0:
        cjj = math.hypot(c11 * xi / s, c22 * eta / s)
        e = G * math.pi * a * b * cjj * s_C / (4.0 * muN)
        F = 2.0 * muN / math.pi * (k_A * e / (1.0 + (k_A * e) ** 2) + math.atan(k_S * e))
        Fx = -F * xi / s_C
        Fy = -F * eta / s_C
    # lateral force from spin (Polach 2000 eq. 13-16), signed to match Kalker's -G c^3 C23 phi
    if phi != 0.0:
        f_ab = 1.0 + 6.3 * (1.0 - math.exp(-a / b))
        eps_M = 8.0 / 3.0 * G * b * math.sqrt(a * b) / muN * c23 * s_C / f_ab
        d = (eps_M * eps_M - 1.0) / (eps_M * eps_M + 1.0)
        K_M = abs(eps_M) * (d**3 / 3.0 - d * d / 2.0 + 1.0 / 6.0) - math.sqrt(
            max(1.0 - d * d, 0.0) ** 3) / 3.0
        Fy += 9.0 / 16.0 * a * muN * K_M * f_ab * phi / s_C
    F_lin = math.hypot(Fx_l, Fy_l)
    ratio = math.hypot(Fx, Fy) / F_lin if F_lin > 0.0 else 1.0
    return Fx, Fy, ratio * Mz_l


@njit(cache=True)
def creep_force_kernel(law: int, N: float, a: float, b: float, c11: float, c22: float,
                       c23: float, c33: float, xi: float, eta: float, phi: float, mu: float,
                       G: float) -> tuple:
    """Compiled dispatcher: ``law`` is a code of :data:`CREEP_LAWS`; see :func:`creep_force`."""
    if law == 0:
        return levi_chartet(N, a, b, c11, c22, c23, c33, xi, eta, phi, mu, G)
    if law == 1:
        return johnson_vermeulen(N, a, b, c11, c22, c23, c33, xi, eta, phi, mu, G)
    return polach(N, a, b, c11, c22, c23, c33, xi, eta, phi, mu, G, 1.0, 1.0)


def law_code(law: str | int) -> int:
    """Integer code of a creep law name (``levi_chartet``, ``johnson_vermeulen``, ``polach``).

    Parameters
    ----------
    law : str or int
        Name or code [-].
    """
    if isinstance(law, int | np.integer) and int(law) in CREEP_LAWS.values():
        return int(law)
    if isinstance(law, str) and law in CREEP_LAWS:
        return CREEP_LAWS[law]
    raise RailvizError(f"unknown creep law {law!r} (allowed: {', '.join(CREEP_LAWS)})")


def creep_force(law: str | int, N: float, a: float, b: float, c11: float, c22: float,
                c23: float, c33: float, xi: float, eta: float, phi: float, mu: float,
                G: float) -> tuple[float, float, float]:
    """Creep forces on the wheel in the contact plane by a named saturation law.

    Parameters
    ----------
    law : str or int
        ``"levi_chartet"``, ``"johnson_vermeulen"`` or ``"polach"`` (or its code) [-].
    N : float
        Normal force [N].
    a, b : float
        Semi-axes, a along the rolling direction [m].
    c11, c22, c23, c33 : float
        Kalker's coefficients [-].
    xi, eta : float
        Longitudinal and lateral creepage [-].
    phi : float
        Spin creepage [1/m].
    mu : float
        Friction coefficient [-].
    G : float
        Shear modulus [Pa].

    Returns
    -------
    (F_x, F_y, M_z) : tuple of float
        Longitudinal [N] and lateral (along t) [N] force and spin moment [N m] on the wheel.
    """
    return creep_force_kernel(law_code(law), float(N), float(a), float(b), float(c11),
                              float(c22), float(c23), float(c33), float(xi), float(eta),
                              float(phi), float(mu), float(G))

