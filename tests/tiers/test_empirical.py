"""Empirical shock and bubble fits (solver/tiers/empirical.py) against hand-computed values."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solver.eos import charge_radius
from solver.tiers import empirical
from solver.tiers.shock_factor import keel_shock_factor, shock_factor

RHO_C = 1000.0 * 1480.0

# (W kg, R m) -> Zamyshlyaev-Yakovlev (Pm Pa, theta s, I Pa s, E J/m^2) and Cole (the same four),
# computed by hand from the docs/references.md formulas, to 6 significant figures; e.g. for 8.3 kg at
# 1 m: W^(1/3) = 2.02469, R0 = (3 W/(4 pi 1630))^(1/3) = 0.10672 m, R/R0 = 9.3699 (near range),
# Pm = 44.1 x 2.02469^1.5 = 127.05 MPa, theta = 0.084 x 2.02469^0.77 = 0.14460 ms,
# I = Pm theta (1 - e^-1 + 0.368 ln 5) = 22.494 kPa s, E = Pm^2 theta (0.43233 + 0.10834)/(rho c).
HAND = {
    (8.3, 1.0): ((1.27051e8, 1.44603e-4, 2.24944e4, 8.52713e5), (1.15751e8, 1.60362e-4, 2.18495e4, 7.25669e5)),
    (8.3, 5.0): ((1.88661e7, 2.09382e-4, 4.83661e3, 2.72253e4), (1.87797e7, 2.28494e-4, 5.21625e3, 2.67824e4)),
    (1.0, 0.5): ((1.24734e8, 7.16213e-5, 1.09382e4, 4.07081e5), (1.14157e8, 7.94173e-5, 1.06743e4, 3.49505e5)),
    (100.0, 20.0): ((1.00577e7, 5.45569e-4, 6.71848e3, 2.01615e4), (1.00117e7, 5.92064e-4, 7.28628e3, 1.96139e4)),
}
KEYS = ("peak_pressure", "decay_time", "impulse", "energy_flux")
ROUNDING = 1e-4  # the hand values carry 6 significant figures


@pytest.mark.parametrize("W,R", list(HAND))
def test_shock_fits_match_hand_values(W, R):
    zy, cole = HAND[(W, R)]
    got_zy = empirical.zamyshlyaev_yakovlev(W, R, RHO_C)
    got_cole = empirical.cole(W, R)
    for key, want in zip(KEYS, zy):
        assert got_zy[key] == pytest.approx(want, rel=ROUNDING), key
    for key, want in zip(KEYS, cole):
        assert got_cole[key] == pytest.approx(want, rel=ROUNDING), key


def test_paper_case_values_quoted_in_references():
    """docs/references.md: 8.3 kg at 1.0 m, R/R0 about 9.4, ZY near range 127 MPa, Cole 116 MPa,
    theta 0.13-0.16 ms (quoted to 3 figures)."""
    assert 1.0 / charge_radius(8.3) == pytest.approx(9.4, abs=0.05)
    zy = empirical.zamyshlyaev_yakovlev(8.3, 1.0, RHO_C)
    assert zy["range"].startswith("near")
    assert zy["peak_pressure"] == pytest.approx(127e6, abs=0.5e6)
    assert empirical.cole(8.3, 1.0)["peak_pressure"] == pytest.approx(116e6, abs=0.5e6)
    for theta in (zy["decay_time"], empirical.cole(8.3, 1.0)["decay_time"]):
        assert 0.13e-3 <= theta <= 0.165e-3


@settings(max_examples=60, deadline=None)
@given(W=st.floats(0.1, 1000.0), ratio=st.floats(12.0, 240.0))
def test_zy_history_integrals_agree_with_cole_fits(W, ratio):
    """Where both fits hold (12 <= R/R0 <= 240), the impulse and energy flux integrated from the
    ZY history agree with Cole's independent fits within the ~10 % spread that docs/references.md
    gives between the two, and the peaks within 1 % (52.4 vs 52.16 MPa with exponent 1.13)."""
    R = ratio * charge_radius(W)
    zy, cole = empirical.zamyshlyaev_yakovlev(W, R, RHO_C), empirical.cole(W, R)
    assert zy["peak_pressure"] == pytest.approx(cole["peak_pressure"], rel=0.01)
    assert zy["impulse"] == pytest.approx(cole["impulse"], rel=0.10)
    assert zy["energy_flux"] == pytest.approx(cole["energy_flux"], rel=0.10)


def test_history_integrates_to_the_stated_impulse():
    Pm, theta = 1.0e8, 1.0e-4
    t = np.linspace(0.0, 6 * theta, 600_001)
    p = empirical.zy_history(t, Pm, theta)
    assert p[0] == Pm
    assert empirical.zy_history(np.array([theta]), Pm, theta)[0] == pytest.approx(Pm / math.e)
    assert empirical.zy_history(np.array([-1e-9, 5.01 * theta]), Pm, theta).tolist() == [0.0, 0.0]
    zy_I = Pm * theta * (1 - math.exp(-1) + 0.368 * math.log(5))
    assert np.trapezoid(p, t) == pytest.approx(zy_I, rel=1e-4)


def test_shock_arrival():
    """Rice-Walsh (docs/references.md): at the 127 MPa of 8.3 kg at 1 m, u_p = 77.2 m/s and
    U_s = 1645 m/s (p = rho0 U_s u_p: 1000 x 1645.3 x 77.19 = 127.0 MPa); weak shocks run at
    1483 m/s. The arrival at 1 m, integrated independently (trapezoid on 2000 points, brentq
    for u_p): 0.46219 ms, earlier than the acoustic 0.6036 ms."""
    assert empirical.rice_walsh_speed(127.05e6) == pytest.approx(1645.3, abs=0.1)
    assert empirical.rice_walsh_speed(1.0e3) == pytest.approx(1483.0, abs=0.01)
    t_a = empirical.arrival_time(8.3, 1.0)
    assert t_a == pytest.approx(0.46219e-3, rel=1e-4)
    assert t_a < (1.0 - charge_radius(8.3)) / 1483.0
    # Far away the front is acoustic: each further metre takes 1/1483 s (to 0.5 %).
    assert empirical.arrival_time(8.3, 21.0) - empirical.arrival_time(8.3, 20.0) == pytest.approx(1 / 1483, rel=0.005)


def test_range_warnings():
    R0 = charge_radius(8.3)
    assert empirical.fit_warnings(8.3, 20 * R0) == []
    near = empirical.fit_warnings(8.3, 8 * R0)  # inside ZY, below Cole
    assert len(near) == 1 and "Cole" in near[0]
    close = empirical.fit_warnings(8.3, 4 * R0)
    assert len(close) == 2 and "Zamyshlyaev" in close[0] and "4" in close[0]
    far = empirical.fit_warnings(8.3, 300 * R0)
    assert len(far) == 1 and "Zamyshlyaev" in far[0] and "240" in far[0]


def test_bubble_fits_hand_values():
    """Cole/Willis at H = 1 m: T = 2.11 W^(1/3)/11.1^(5/6), R_max = 3.38 W^(1/3)/11.1^(1/3)."""
    assert empirical.bubble_period(8.3, 1.0) == pytest.approx(0.574830, rel=ROUNDING)
    assert empirical.bubble_max_radius(8.3, 1.0) == pytest.approx(3.06786, rel=ROUNDING)
    assert empirical.bubble_period(100.0, 20.0) == pytest.approx(0.573866, rel=ROUNDING)
    assert empirical.bubble_max_radius(100.0, 20.0) == pytest.approx(5.04345, rel=ROUNDING)


def test_shock_factors():
    assert shock_factor(8.3, 1.0) == pytest.approx(2.8810, rel=ROUNDING)
    assert shock_factor(100.0, 20.0) == 0.5
    assert keel_shock_factor(2.0, math.pi / 2) == pytest.approx(2.0)
    assert keel_shock_factor(2.0, 0.0) == pytest.approx(1.0)
    assert keel_shock_factor(2.0, math.pi / 6) == pytest.approx(1.5)
