"""The polytropic power x**kappa from tables (solver/pneumatics/power_table.py): where the table
decides, its value is the correctly rounded power (checked in 50-digit decimal arithmetic, not
with the library's pow) and equals the compiled pow to the bit; elsewhere it says so."""

from __future__ import annotations

import decimal
import math

import numpy as np
import pytest
from numba import njit

from solver.pneumatics.power_table import N_PER, X_HI, X_LO, power_table, table_power

KAPPAS = [1.0, 1.2, 1.4, 1 / 1.4, 1 / 1.2]  # polytropic indices, and the nozzles' 1/k


@njit  # not cached: a cache of this file would keep an old table_power inlined
def _both(x, rows, coef, kappa):
    t = np.empty(x.shape[0])
    p = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        t[i] = table_power(x[i], rows, coef, 0)
        p[i] = x[i] ** kappa
    return t, p


def _tables(kappa):
    if np.finfo(np.longdouble).nmant < 63:
        pytest.skip("no 64-bit long double on this platform: every call uses pow")
    tab = power_table(kappa)
    assert tab is not None  # built, and its self-check against the compiled pow passed
    rows, coef = tab
    return rows[None], coef[None]


def _samples(kappa, n, seed):
    rng = np.random.default_rng(seed)
    x = [rng.uniform(X_LO, X_HI, n)]
    # row edges and the binade boundaries of the result, where the rounding is hardest
    edges = np.arange(int(X_LO * N_PER), int(X_HI * N_PER)) / N_PER
    x.append(np.nextafter(edges[1:], 0.0))
    x.append(edges)
    for e in range(-2, 3):
        xb = (2.0**e) ** (1.0 / kappa)
        if X_LO <= xb < X_HI:
            x.append(xb * (1.0 + np.linspace(-1e-8, 1e-8, 201)))
    return np.concatenate(x)


@pytest.mark.parametrize("kappa", KAPPAS)
def test_table_power_equals_the_compiled_pow_where_it_decides(kappa):
    rows, coef = _tables(kappa)
    x = _samples(kappa, 200_000, 11)
    t, p = _both(x, rows, coef, kappa)
    decided = t >= 0.0
    assert np.array_equal(t[decided], p[decided])
    assert decided.mean() > 0.85  # the fallback to pow stays the exception


@pytest.mark.parametrize("kappa", KAPPAS)
def test_table_power_is_the_correctly_rounded_power(kappa):
    rows, coef = _tables(kappa)
    x = _samples(kappa, 3000, 5)[::3]
    t, _ = _both(x, rows, coef, kappa)
    with decimal.localcontext() as ctx:
        ctx.prec = 50
        k = decimal.Decimal(kappa)
        for xi, ti in zip(x, t, strict=True):
            if ti < 0.0:
                continue
            exact = decimal.Decimal(float(xi)) ** k
            # the double nearest to the exact value: ti, or a neighbour if ti is wrong
            cands = [np.nextafter(ti, 0.0), ti, np.nextafter(ti, math.inf)]
            best = min(cands, key=lambda c: abs(decimal.Decimal(float(c)) - exact))
            assert best == ti, (xi, kappa)


def test_table_power_declines_outside_its_range_and_for_other_exponents():
    rows, coef = _tables(1.4)
    x = np.array([X_LO - 1e-12, X_HI, 10.0, 0.0, math.nan, -1.0])
    t, _ = _both(x, rows, coef, 1.4)
    assert np.all(t == -1.0)
    assert power_table(0.3) is None and power_table(2.5) is None
