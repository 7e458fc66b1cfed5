"""x**kappa of the polytropic law from a table, with exactly the result of the C library's pow.

The volumes of a network evaluate P = P_0 (rho/rho_0)^kappa at every RK4 stage; the power was
most of the air network's run time. For a volume with a table (built here once per kappa),
:func:`table_power_c` evaluates x^kappa for x = rho/rho_0 in [X_LO, X_HI) as

    x^kappa = c^kappa (1 + r)^kappa,   c = (j + 1/2) / N_PER,  j = floor(N_PER x),
    r = (x - c) / c  (|r| <= 1/512),   (1 + r)^kappa - 1 = sum_n C(kappa, n) r^n, n <= N_SERIES,

with c^kappa stored as a double-double (T_hi + T_lo, from the long-double power), and the sum
T_hi + w, w = T_hi e + T_lo, split exactly into s + s_lo (Fast2Sum). The error of s + s_lo
against the exact x^kappa is bounded per table row (``E`` below); the C library's pow is
within ``LIBM_MARGIN`` ulp of the exact value before its final rounding (glibc: 0.509 ulp in
all, i.e. 0.009 ulp before rounding, for the exponents and x here). Where
|s_lo| + E + LIBM_MARGIN ulp < ulp/2, the exact value, the library's unrounded value and
s + s_lo all round to s, so s IS pow(x, kappa) to the last bit; elsewhere (about 6 % of the
calls, and x outside the table) -1 is returned and the caller calls the power. Without a long
double of at least 64 mantissa bits no tables are built (every call uses pow).

Error bound of one row (u = 2^-53, rho_j = max |r|, eps_e = kappa rho_j (1 + rho_j)/(1 - rho_j)
>= |e| for kappa in [0.5, 2], where |C(kappa, n)| decreases with n):
rounding of r (2 u rho_j: two roundings), of the series (Estrin form, 2.1 u relative) and of r
times it (u): |e - e_exact| <= 5.11 u eps_e; of T_hi e and of its sum with T_lo: 2 u eps_e T;
of T_hi times the error of e: 5.11 u eps_e T; T_lo e left out: u eps_e T; table error tau T
(tau = 2^-61, 4x the long-double pow's 1 ulp); truncation |C(kappa, N+1)| rho_j^(N+1)/(1-rho_j)
T. In all E <= T_max (9 u eps_e + tau (1 + eps_e) + trunc) with T_max the largest value of
the row. A row whose values cross a binade boundary B = 2^E keeps one threshold for x below
x_B = B^(1/kappa) and one above it, decided from x (1e-9 away from x_B, so the result is
surely on that side of B; nearer, the power is called).

Symbols
-------
=======  ==================================================  ========
symbol   meaning                                             unit
=======  ==================================================  ========
x        rho/rho_0 of a polytropic volume                    -
kappa    exponent: polytropic index, or 1/k of a nozzle      -
c        table point (centre of the row's x interval)        -
T        c^kappa (T_hi + T_lo)                               -
ulp      spacing of the doubles at the row's values          -
=======  ==================================================  ========
"""

from __future__ import annotations

import decimal
import functools

import numpy as np
from numba import njit

__all__ = [
    "LIBM_MARGIN", "N_PER", "N_SERIES", "ROW", "X_HI", "X_LO", "power_table", "table_power",
    "table_power_c", "table_row",
]

X_LO, X_HI = 0.25, 4.0  # table range of x [-]
N_PER = 1024  # rows per unit of x: row j covers [j, j + 1) / N_PER (a power of two)
N_SERIES = 5  # terms of the binomial series (table_power_c takes five coefficients)
LIBM_MARGIN = 0.025  # [ulp] bound on the library pow's error before its rounding (glibc 0.009)
ROW = 8  # columns of a row: c, 1/c, T_hi, T_lo, thr_lo, xb_lo, xb_hi, thr_hi: a cache line
N_CHECK = 1 << 14  # samples compared with the compiled pow when a table is built
J0 = int(X_LO * N_PER)  # first row's j
NP = int(X_HI * N_PER) - J0  # rows


@functools.lru_cache(maxsize=32)
def power_table(kappa: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(rows (NP, ROW): c, 1/c, T_hi, T_lo, threshold on |s_lo| below the binade boundary B
    inside the row, the band (xb_lo, xb_hi) of x around x_B = B^(1/kappa) (inf: no boundary),
    threshold above it (-1: never decide); series coefficients C(kappa, n), n = 1 .. N_SERIES)
    for exponent ``kappa`` [-], or None without a 64-bit long double or for kappa outside
    [0.5, 2]. Read only (shared between networks)."""
    kappa = float(kappa)
    one = np.longdouble(1.0)
    if not 0.5 <= kappa <= 2.0 or (one + np.longdouble(2.0**-63)) - one != 2.0**-63:
        return None  # no 64-bit long double arithmetic (or emulated by a double)
    u = 2.0**-53
    tau = 2.0**-61
    c = (np.arange(J0, J0 + NP) + 0.5) / N_PER
    Tl = np.power(c.astype(np.longdouble), np.longdouble(kappa))
    T_hi = Tl.astype(np.float64)
    T_lo = (Tl - T_hi.astype(np.longdouble)).astype(np.float64)
    # the long-double power near the double one (a few ulp: numpy's may not be libm's) and
    # exact to tau on a few rows
    if np.any(np.abs(T_hi - np.power(c, kappa)) > 4.0 * np.spacing(T_hi)) or not _check_rows(
            c, T_hi, T_lo, kappa, tau):
        return None
    coef = np.empty(N_SERIES)
    c_n = 1.0
    for n in range(N_SERIES):
        c_n = c_n * (kappa - n) / (n + 1)
        coef[n] = c_n
    c_next = abs(c_n * (kappa - N_SERIES) / (N_SERIES + 1))
    h = 0.5 / N_PER
    rho = h / c * (1.0 + 4.0 * u)  # |x - c| <= h, r = (x - c)/c rounded twice
    eps_e = kappa * rho * (1.0 + rho) / (1.0 - rho)
    lo = np.power(c - h, kappa) * (1.0 - 1e-12)
    hi = np.power(c + h, kappa) * (1.0 + 1e-12)
    trunc = c_next * rho ** (N_SERIES + 1) / (1.0 - rho)
    err = hi * (9.0 * u * eps_e + tau * (1.0 + eps_e) + trunc)
    # the row's values lie in [2^E_lo, 2^(E_lo+2)): below the binade boundary B = 2^(E_lo+1)
    # (and at it, where the gap below is the smaller one) the ulp of the lower binade applies
    E_lo = np.floor(np.log2(lo))
    E_hi = np.floor(np.log2(hi))
    if np.any(E_hi > E_lo + 1):
        return None
    # x_B = B^(1/kappa) with a band of 1e-9 around it where no threshold is trusted
    x_B = np.where(E_hi > E_lo, np.ldexp(1.0, (E_lo + 1).astype(int)) ** (1.0 / kappa), np.inf)
    thr_lo = np.ldexp(1.0, (E_lo - 52).astype(int)) * (0.5 - LIBM_MARGIN) - err
    thr_hi = np.ldexp(1.0, (E_hi - 52).astype(int)) * (0.5 - LIBM_MARGIN) - err
    rows = np.column_stack([c, 1.0 / c, T_hi, T_lo, np.maximum(thr_lo, -1.0),
                            x_B * (1.0 - 1e-9), x_B * (1.0 + 1e-9), np.maximum(thr_hi, -1.0)])
    rows.setflags(write=False)
    coef.setflags(write=False)
    # last guard: the table agrees with this platform's compiled pow on a sample
    x = np.random.default_rng(20261217).uniform(X_LO, X_HI, N_CHECK)
    if _mismatches(x, rows, coef, kappa) > 0:
        return None
    return rows, coef


@njit(cache=True, error_model="numpy")
def _mismatches(x: np.ndarray, rows: np.ndarray, coef: np.ndarray, kappa: float) -> int:
    """Number of ``x`` [-] where :func:`table_power` decides and differs from x ** kappa."""
    n = 0
    for i in range(x.shape[0]):
        row = table_row(x[i])
        if row >= 0:
            v = table_power_c(x[i], rows[row, 0], rows[row, 1], rows[row, 2], rows[row, 3],
                              rows[row, 4], rows[row, 5], rows[row, 6], rows[row, 7],
                              coef[0], coef[1], coef[2], coef[3], coef[4])
            if v >= 0.0 and v != x[i] ** kappa:
                n += 1
    return n


def _check_rows(c: np.ndarray, T_hi: np.ndarray, T_lo: np.ndarray, kappa: float,
                tau: float) -> bool:
    """True if T_hi + T_lo of a few rows is c^kappa to the relative error ``tau`` (40-digit
    decimal arithmetic, exact for the binary c and kappa)."""
    with decimal.localcontext() as ctx:
        ctx.prec = 40
        k = decimal.Decimal(kappa)
        for j in np.linspace(0, len(c) - 1, 7).astype(int):
            exact = decimal.Decimal(float(c[j])) ** k
            got = decimal.Decimal(float(T_hi[j])) + decimal.Decimal(float(T_lo[j]))
            if abs(got - exact) > decimal.Decimal(tau) * exact:
                return False
    return True


@njit(cache=True, error_model="numpy")
def table_row(x: float) -> int:
    """Row of the tables for ``x`` [-] (-1 outside [X_LO, X_HI), also for nan)."""
    row = -1
    if x >= X_LO and x < X_HI:
        row = int(x * N_PER) - J0  # exact: N_PER is a power of two
    return row


@njit(cache=True, error_model="numpy")
def table_power_c(
    x: float, c: float, inv_c: float, T_hi: float, T_lo: float, thr_lo: float, xb_lo: float,
    xb_hi: float, thr_hi: float, c1: float, c2: float, c3: float, c4: float, c5: float,
) -> float:
    """x**kappa [-] from the entries ``c`` .. ``thr_hi`` of x's table row (:func:`table_row`)
    and the series coefficients ``c1`` .. ``c5`` (scalar arguments: compiled networks index
    the tables themselves, so no array is passed and no reference count updated); -1.0 where
    the table cannot decide the rounding."""
    # the threshold for the binade of the result, from x (off the critical path)
    thr = thr_lo if x < xb_lo else (thr_hi if x > xb_hi else -1.0)
    r = (x - c) * inv_c  # x - c is exact (Sterbenz)
    r2 = r * r
    e = r * ((c1 + c2 * r) + r2 * ((c3 + c4 * r) + r2 * c5))  # Estrin: short dependencies
    w = T_hi * e + T_lo
    s = T_hi + w
    s_lo = (T_hi - s) + w  # Fast2Sum: s + s_lo = T_hi + w exactly (|w| < T_hi)
    return s if abs(s_lo) < thr else -1.0


@njit(cache=True, error_model="numpy")
def table_power(x: float, rows: np.ndarray, coef: np.ndarray, t: int) -> float:
    """x**kappa [-] from table ``t`` of the stacked tables ``rows`` (n_tab, NP, ROW) and
    ``coef`` (n_tab, N_SERIES) of :func:`power_table`, bit-identical to the C library's pow, or
    -1.0 where the table cannot decide the rounding (or x is outside [X_LO, X_HI)): the caller
    then evaluates x ** kappa."""
    row = table_row(x)
    if row < 0:
        return -1.0
    return table_power_c(x, rows[t, row, 0], rows[t, row, 1], rows[t, row, 2], rows[t, row, 3],
                         rows[t, row, 4], rows[t, row, 5], rows[t, row, 6], rows[t, row, 7],
                         coef[t, 0], coef[t, 1], coef[t, 2], coef[t, 3], coef[t, 4])
