"""Tank filling (thesis Tables 4 and 5) with the chosen restriction."""

from __future__ import annotations

import pytest

from solver.pneumatics.quarter_car import load_pacini_spring
from solver.pneumatics.tank import (
    calibrate_conductance,
    fill_spring,
    load_compressor,
    load_tank_study,
)


@pytest.fixture(scope="module")
def data():
    return load_pacini_spring(), load_tank_study(), load_compressor()


def test_table4_delays_reproduced_with_the_shipped_conductance(data):
    sp, st, _ = data
    for c in st.tanks:
        r = fill_spring(sp, c.P, c.V, st.C, st.F_target, kappa_tank=st.kappa_tank)
        assert r.delay == pytest.approx(c.delay, rel=0.03), c.id   # thesis Table 4
        assert r.P_tank_final < c.P                                # the tank lost pressure
    # smaller tanks lose more pressure (thesis Fig. 59)
    losses = [c.P - fill_spring(sp, c.P, c.V, st.C, st.F_target).P_tank_final
              for c in st.tanks[:3]]
    assert losses[0] > losses[1] > losses[2]


def test_tank_mass_loss_equals_spring_mass_gain(data):
    sp, st, _ = data
    c = st.tanks[0]
    r = fill_spring(sp, c.P, c.V, st.C, st.F_target, t_end=2.0)
    m = r.run["spring.m"] + r.run["tank.m"]
    assert abs(m[-1] / m[0] - 1) < 1e-13


def test_shipped_conductance_is_the_least_squares_choice(data):
    sp, st, _ = data
    assert calibrate_conductance(sp, st, dt=5e-3, h_a=2e-3) == pytest.approx(st.C, rel=1e-2)


def test_table5_delays_with_compressor(data):
    sp, st, comp = data
    for c in st.compressor_tanks:
        r = fill_spring(sp, c.P, c.V, st.C, st.F_target, compressor=comp)
        assert r.delay == pytest.approx(c.delay, rel=0.03), c.id   # thesis Table 5
        no_comp = fill_spring(sp, c.P, c.V, st.C, st.F_target).delay
        assert r.delay < no_comp   # the compressor can only shorten the delay
