"""Exact Hertz theory of elliptic contact (complete elliptic integrals).

Symbols
-------
=======  ==============================================================  ===========
symbol   meaning                                                         unit
=======  ==============================================================  ===========
A, B     curvature sums along x (rolling) and y (lateral):               1/m
         gap h = A x^2 + B y^2, A = (1/R_1x + 1/R_2x)/2 ...
E, nu    Young's modulus and Poisson's ratio (same for both bodies)       Pa, -
E_star   contact modulus 1/E* = (1-nu_1^2)/E_1 + (1-nu_2^2)/E_2           Pa
N        normal force                                                    N
a, b     semi-axes along x and y                                         m
e        eccentricity of the ellipse, e^2 = 1 - (minor/major)^2          -
delta    approach (normal penetration) of distant points                 m
p0       peak pressure 3N/(2 pi a b)                                     Pa
K_H      Hertz constant of N = K_H delta^1.5                             N/m^1.5
=======  ==============================================================  ===========

With the major semi-axis along the direction of the smaller curvature sum (A' <= B'),
K = K(e), E = E(e) (``scipy.special.ellipk(e^2)``, ``ellipe(e^2)``) [Johnson 1985, §4.2]:

    A' = 3N/(2 pi E* a_maj^3 e^2) (K - E)
    B' = 3N/(2 pi E* a_maj^3 e^2) (E/(1-e^2) - K)
    delta = 3N K / (2 pi E* a_maj)

so that B'/A' = (E/(1-e^2) - K)/(K - E) fixes e (solved by Brent's method), then a_maj follows.
The semi-axes scale as N^(1/3) and delta as N^(2/3), which gives K_H.

References
----------
K. L. Johnson, Contact Mechanics, Cambridge University Press, 1985, ch. 4.
doi:10.1017/CBO9781139171731
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

__all__ = ["HertzContact", "contact_modulus", "hertz_constants", "hertz_contact", "hertz_m_n"]


@dataclass(frozen=True)
class HertzContact:
    """Result of :func:`hertz_contact` for one load.

    Attributes
    ----------
    a, b : float
        Semi-axes along x and y [m].
    delta : float
        Approach [m].
    p0 : float
        Peak pressure [Pa].
    K_H : float
        Hertz constant, N = K_H delta^1.5 [N/m^1.5].
    e2 : float
        Squared eccentricity [-].
    """

    a: float
    b: float
    delta: float
    p0: float
    K_H: float
    e2: float


def contact_modulus(E: float, nu: float) -> float:
    """Contact modulus E* of two bodies of the same material [Pa].

    Parameters
    ----------
    E : float
        Young's modulus [Pa].
    nu : float
        Poisson's ratio [-].
    """
    return E / (2.0 * (1.0 - nu * nu))


def _ratio(e2: float) -> float:
    K, E = ellipk(e2), ellipe(e2)
    return float((E / (1.0 - e2) - K) / (K - E))


def _solve_e2(r: float) -> float:
    """Squared eccentricity for the curvature ratio r = B'/A' >= 1."""
    if r <= 1.0 + 1e-12:
        return 0.0
    # ratio grows without bound as e2 -> 1; bracket in the variable 1 - e2 (log-spaced)
    lo, hi = 1e-14, 1.0 - 1e-16
    if _ratio(hi) < r:
        raise ValueError(f"curvature ratio {r:g} too large for the Hertz solver")
    if _ratio(lo) > r:
        return lo
    return float(brentq(lambda m: _ratio(m) - r, lo, hi, xtol=1e-15, rtol=1e-14, maxiter=300))


def hertz_contact(A: float, B: float, N: float, E_star: float) -> HertzContact:
    """Exact Hertz solution for curvature sums A, B, load N and contact modulus E*.

    Parameters
    ----------
    A : float
        Curvature sum in the rolling direction x [1/m], > 0.
    B : float
        Curvature sum in the lateral direction y [1/m], > 0.
    N : float
        Normal force [N], > 0.
    E_star : float
        Contact modulus [Pa].

    Returns
    -------
    HertzContact
        Semi-axes a (along x), b (along y) [m], approach [m], peak pressure [Pa], K_H [N/m^1.5].
    """
    if not (A > 0 and B > 0 and N > 0 and E_star > 0):
        raise ValueError("Hertz contact needs A, B, N, E* > 0")
    Ap, Bp = min(A, B), max(A, B)
    e2 = _solve_e2(Bp / Ap)
    if e2 < 1e-10:  # circle: K - E -> pi e^2 / 4
        a_maj = (3.0 * N / (8.0 * E_star * Ap)) ** (1.0 / 3.0)
        K = math.pi / 2.0
    else:
        K, E = float(ellipk(e2)), float(ellipe(e2))
        a_maj = (3.0 * N * (K - E) / (2.0 * math.pi * E_star * e2 * Ap)) ** (1.0 / 3.0)
    a_min = a_maj * math.sqrt(1.0 - e2)
    delta = 3.0 * N * K / (2.0 * math.pi * E_star * a_maj)
    a, b = (a_maj, a_min) if A <= B else (a_min, a_maj)
    return HertzContact(a=a, b=b, delta=delta, p0=3.0 * N / (2.0 * math.pi * a * b),
                        K_H=N / delta**1.5, e2=e2)


def hertz_m_n(theta_deg: float) -> tuple[float, float]:
    """Hertz's coefficients m, n (a = m c, b = n c, c = (3N/(4E*(A+B)))^(1/3)) for the auxiliary
    angle theta, cos(theta) = |B - A|/(A + B).

    Parameters
    ----------
    theta_deg : float
        Auxiliary angle theta [deg], 0 < theta <= 90.

    Returns
    -------
    (m, n) : tuple of float
        Major and minor coefficient [-].
    """
    c = math.cos(math.radians(theta_deg))
    A, B = 1.0 - c, 1.0 + c  # A + B = 2
    h = hertz_contact(A, B, 1.0, 1.0)
    scale = (3.0 / (4.0 * (A + B))) ** (1.0 / 3.0)
    return max(h.a, h.b) / scale, min(h.a, h.b) / scale


def hertz_constants(A: float, B: float, E_star: float) -> tuple[float, float, float]:
    """Load-independent Hertz constants: a = alpha_a N^(1/3), b = alpha_b N^(1/3), N = K_H d^1.5.

    Parameters
    ----------
    A, B : float
        Curvature sums along x and y [1/m].
    E_star : float
        Contact modulus [Pa].

    Returns
    -------
    (alpha_a, alpha_b, K_H) : tuple of float
        [m/N^(1/3)], [m/N^(1/3)], [N/m^1.5].
    """
    h = hertz_contact(A, B, 1.0, E_star)
    return h.a, h.b, h.K_H

