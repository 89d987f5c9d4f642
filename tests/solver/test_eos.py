"""Equations of state (docs/method.md §8): inverse round trips and the water shock Hugoniot."""

import math

import numpy as np
import pytest

from solver import eos


def _par(values):
    par = np.zeros(eos.NPAR)
    par[eos.CAVITATION] = -np.inf  # the law's own tension (water cavitates only where a case says)
    par[: len(values)] = values
    return par


MATERIALS = {
    "mie-gruneisen": (eos.MIE_GRUNEISEN, eos.WATER_MG, np.linspace(900.0, 1900.0, 41), [0.0, 1.0e5, 2.0e6]),
    "jwl": (eos.JWL, eos.TNT_JWL, np.geomspace(1.0, 3000.0, 41), [eos.TNT_E0, 1.0e6, 1.0e5]),
    "tait": (eos.TAIT, _par([1000.0, 200.0, 7.15, 1.0e5]), np.linspace(980.0, 1050.0, 21), [0.0]),
    "polytropic": (eos.POLYTROPIC, _par([1.0, 4.0e6, 1.25]), np.geomspace(1e-3, 10.0, 21), [0.0]),
}


@pytest.mark.parametrize("name", MATERIALS)
def test_inverse_round_trip(name):
    """p(rho(p, e), e) = p to 1e-10 (relative) over the range each material meets."""
    kind, par, rhos, energies = MATERIALS[name]
    for e in energies:
        for rho in rhos:
            p = eos.pressure(kind, par, rho, e)
            back = eos.pressure(kind, par, eos.density(kind, par, p, e), e)
            assert abs(back - p) <= 1e-10 * max(abs(p), 1.0), (name, rho, e, p, back)


def rice_walsh(up):
    """Rice & Walsh (1957) water Hugoniot, docs/references.md: U_s = 1.483 + 25.306 log10(1 + u_p/5.19)
    km/s; returns (p, rho/rho0) for particle velocities u_p in km/s."""
    us = 1.483 + 25.306 * np.log10(1.0 + up / 5.19)
    return 1000.0 * us * up * 1.0e6, us / (us - up)


def test_mie_gruneisen_on_water_hugoniot():
    """On the Hugoniot the internal energy jump is e = (p + p0)(v0 - v)/2 (Rankine-Hugoniot);
    the Mie-Grueneisen pressure at (rho, e) of the Rice-Walsh Hugoniot must match its pressure
    within the 15 % that docs/references.md allows, from 0.1 to 15 GPa."""
    up = np.geomspace(0.05, 4.0, 60)
    p_h, ratio = rice_walsh(up)
    sel = (p_h >= 1.0e8) & (p_h <= 1.5e10)
    assert sel.sum() > 20
    worst = 0.0
    for p, x in zip(p_h[sel], ratio[sel]):
        rho = 1000.0 * x
        e = 0.5 * p * (1.0 / 1000.0 - 1.0 / rho)
        p_mg = eos.pressure(eos.MIE_GRUNEISEN, eos.WATER_MG, rho, e)
        worst = max(worst, abs(p_mg / p - 1.0))
    assert worst < 0.15, worst


def test_jwl_initial_state_and_sound_speed():
    """TNT products at rho0 and e0: p = 8.4 GPa (docs/method.md §8); water sound speed at rest = C."""
    p = eos.pressure(eos.JWL, eos.TNT_JWL, 1630.0, eos.TNT_E0)
    assert abs(p - 8.38e9) < 0.02e9
    c = eos.sound_speed(eos.MIE_GRUNEISEN, eos.WATER_MG, 1000.0, 0.0)
    assert abs(c - 1480.0) < 1.0


@pytest.mark.parametrize("name", ["mie-gruneisen", "tait"])
def test_water_cavitates_at_its_cut_off(name):
    """Water's pressure with a cavitation pressure p_cav is max(p_EOS, p_cav): the law's own value
    wherever it gives more, p_cav wherever the law would put the water in deeper tension
    (docs/method.md §8)."""
    import cases
    from cases.schema import VAPOUR_PRESSURE
    from solver.build import materials

    kind, par, rhos, energies = MATERIALS[name]
    rhos = np.linspace(0.2 * par[0], 1.2 * par[0], 101)
    law = np.array([eos.pressure(kind, par, rho, 0.0) for rho in rhos])
    assert law.min() < -1.0e5  # the range reaches into the law's tension
    cut = par.copy()
    cut[eos.CAVITATION] = 2339.0
    np.testing.assert_array_equal([eos.pressure(kind, cut, rho, 0.0) for rho in rhos], np.maximum(law, 2339.0))
    # the cavitated water keeps its liquid's stiffness (the law's dp/drho, not the flat cut's zero) on
    # an isentrope of the cut pressure: c^2 = dp_law/drho + (p_cut/rho^2) dp/de, the liquid's own c
    # above the cut; and its inverse is the law's
    for rho, p in zip(rhos, law):
        c2 = eos._dp_drho(kind, par, rho, 0.0) + max(p, 2339.0) / rho**2 * eos._dp_de(kind, par, rho)
        assert math.isclose(eos.sound_speed(kind, cut, rho, 0.0) ** 2, max(c2, 1e-4 * eos._dp_drho(kind, par, par[0], 0.0)),
                            rel_tol=1e-12)
        if p > 2339.0:
            assert eos.sound_speed(kind, cut, rho, 0.0) == eos.sound_speed(kind, par, rho, 0.0)
    assert eos.sound_speed(kind, cut, 0.95 * par[0], 0.0) > 0.5 * eos.sound_speed(kind, par, par[0], 0.0)
    if kind == eos.MIE_GRUNEISEN:  # the law's tension term drives c^2 below zero (to the floor), the cut's not
        c0 = eos.sound_speed(kind, par, par[0], 0.0)
        assert eos.sound_speed(kind, par, 0.4 * par[0], 0.0) < 0.02 * c0 < 0.9 * c0 < eos.sound_speed(kind, cut, 0.4 * par[0], 0.0)
    for p in law[::10]:
        assert eos.density(kind, cut, p, 0.0) == eos.density(kind, par, p, 0.0)
    # a case's water.cavitation_pressure reaches the water's parameters, the vapour pressure by
    # default; null keeps the law's tension
    case = {"mie-gruneisen": "shock-tnt-8.3kg", "tait": "bubble-single"}[name]
    set_ = materials(cases.load(case, {"water.cavitation_pressure": 5000.0}), 1.0e5)[1][0]
    assert set_[eos.CAVITATION] == 5000.0
    assert materials(cases.load(case), 1.0e5)[1][0][eos.CAVITATION] == VAPOUR_PRESSURE
    assert materials(cases.load(case, {"water.cavitation_pressure": None}), 1.0e5)[1][0][eos.CAVITATION] == -np.inf


def test_a_cavitation_pressure_above_the_atmosphere_is_refused():
    import cases

    with pytest.raises(cases.CaseError, match="water.cavitation_pressure"):
        cases.load("bubble-single", {"water.cavitation_pressure": 2339.0, "environment.p_atm": 1000.0})
    # the default too, and the message says how to turn it off
    with pytest.raises(cases.CaseError, match=r"water.cavitation_pressure: 2339 Pa .*null"):
        cases.load("shock-tnt-8.3kg", {"environment.p_atm": 1000.0})
    assert cases.load("shock-tnt-8.3kg", {"environment.p_atm": 1000.0, "water.cavitation_pressure": None})
