"""Spherical-bubble equations of the ODE tier (solver/tiers/bubble_ode.py)."""

import numpy as np
import pytest

from solver.tiers import bubble_ode

RHO, P_INF = 1000.0, 111_135.0
# The library bubble (cases/library/bubble-single.toml): R0 3.06 mm, p_g0 4.92 MPa, gamma 1.25.
R0, PG0, GAMMA = 3.06e-3, 4.92e6, 1.25
TIMES = np.linspace(0.0, 3.2e-3, 33)


def scene(equation="rayleigh-plesset", c=1480.0, z=(0.0,), radius=R0, pressure=PG0):
    n = len(z)
    return bubble_ode.Scene(radius=[radius] * n, pressure=[pressure] * n, gamma=[GAMMA] * n, z=list(z),
                            p_inf=[P_INF] * n, rho=RHO, c=c, equation=equation)


def first(extrema, kind, bubble=0):
    return next(e for e in extrema if e[2] == kind and e[1] == bubble)


def turning_points(s, times=TIMES, rtol=bubble_ode.RTOL):
    _, extrema = bubble_ode.solve(s, times, rtol)
    mx, mn = first(extrema, "max"), first(extrema, "min")
    return np.array([mx[3], mx[0], mn[0]])  # R_max, t_max, t_collapse


def test_rayleigh_collapse_of_a_nearly_empty_bubble():
    """Start at rest at R_max with a gas pressure 1e-4 of the ambient: the first minimum comes
    within 1 % of Rayleigh's t_c = 0.915 R_max sqrt(rho/dp) (docs/references.md)."""
    R_max = 0.015
    s = scene(radius=R_max, pressure=1e-4 * P_INF)
    _, extrema = bubble_ode.solve(s, np.linspace(0.0, 2e-3, 21))
    t_c = bubble_ode.rayleigh_collapse_time(R_max, RHO, P_INF)
    collapse = first(extrema, "min")
    assert collapse[0] == pytest.approx(t_c, rel=0.01)
    assert collapse[3] < 1e-3 * R_max


def test_energy_balance_initial_state_reaches_its_r_max():
    """Rayleigh-Plesset conserves energy, so a bubble started by the energy balance of
    docs/references.md at x = R0/R_max = 0.2 reaches R_max (to the integrator's tolerance)."""
    x = 0.2
    s = scene(radius=x * 0.015, pressure=bubble_ode.energy_balance_pressure(x, GAMMA) * P_INF)
    assert turning_points(s)[0] == pytest.approx(0.015, rel=1e-6)
    assert bubble_ode.energy_balance_pressure(0.1, 1.25) == pytest.approx(304, abs=0.5)  # docs/references.md


def test_rayleigh_plesset_conserves_energy():
    """E = 2 pi rho R^3 U^2 + p_inf V + p_B V/(gamma - 1) is conserved by the undamped equation:
    over a full cycle its drift is integration error only, so it shrinks with the tolerance
    (about in proportion) and is below 1e-6 at rtol 1e-9."""
    s = scene()
    times = np.linspace(0.0, 4e-3, 401)
    drift = []
    for rtol in (1e-7, 1e-9):
        block, extrema = bubble_ode.solve(s, times, rtol)
        assert any(e[2] == "min" for e in extrema)  # a whole cycle is covered
        E = bubble_ode.energy(s, block.R[:, 0], block.U[:, 0])
        drift.append(np.max(np.abs(E / E[0] - 1.0)))
    assert drift[1] < drift[0] / 20
    assert drift[1] < 1e-6


@pytest.mark.parametrize("equation", ["keller-miksis", "gilmore"])
def test_compressible_equations_tend_to_rayleigh_plesset(equation):
    """Keller-Miksis and Gilmore differ from Rayleigh-Plesset by terms of order U/c: for
    c = 1480, 14800, 148000 m/s each tenfold step shrinks the difference in R_max, t_max and
    t_collapse about tenfold (first order; 8-12 allows the second-order remainder)."""
    ref = turning_points(scene("rayleigh-plesset"))
    diffs = [np.abs(turning_points(scene(equation, c)) / ref - 1.0) for c in (1480.0, 14800.0, 148000.0)]
    for coarse, fine in zip(diffs, diffs[1:]):
        assert np.all((coarse / fine > 8.0) & (coarse / fine < 12.0))
    assert np.all(diffs[-1] < 1e-3)


def test_pair_at_large_separation_tends_to_single_bubbles():
    """The coupling is of order R/d: two identical bubbles at d = 16.7, 167, 1667 R_max follow
    a single bubble ever closer, the difference shrinking tenfold per tenfold d, and both bubbles
    of the pair stay identical."""
    single = turning_points(scene("keller-miksis"))
    diffs = []
    for d in (0.25, 2.5, 25.0):
        _, extrema = bubble_ode.solve(scene("keller-miksis", z=(-d / 2, d / 2)), TIMES)
        lower = np.array([first(extrema, "max", 0)[3], first(extrema, "max", 0)[0], first(extrema, "min", 0)[0]])
        upper = np.array([first(extrema, "max", 1)[3], first(extrema, "max", 1)[0], first(extrema, "min", 1)[0]])
        np.testing.assert_allclose(lower, upper, rtol=1e-9)
        diffs.append(np.abs(lower / single - 1.0))
    for coarse, fine in zip(diffs, diffs[1:]):
        assert np.all((coarse / fine > 8.0) & (coarse / fine < 12.0))
    assert np.all(diffs[-1] < 1e-3)


def test_closer_pairs_reach_their_maximum_later():
    """In-phase neighbours add inertia: the single bubble peaks first, then the pair at
    d = 3.01 R_max, then at 1.66 R_max (paper Fig. 10: the larger gamma peaks earlier)."""
    R_max = 0.015
    t_max = [turning_points(scene("keller-miksis"))[1]]
    for gamma in (3.01, 1.66):
        d = gamma * R_max
        _, extrema = bubble_ode.solve(scene("keller-miksis", z=(-d / 2, d / 2)), TIMES)
        t_max.append(first(extrema, "max")[0])
    assert t_max[0] < t_max[1] < t_max[2]


def test_liquid_pressure_at_the_wall_and_far_away():
    """At a single bubble's wall the Bernoulli pressure equals the gas pressure (that is the
    Rayleigh-Plesset equation); far away the excess falls like 1/r; inside, the gas pressure."""
    s = scene()
    block, _ = bubble_ode.solve(s, TIMES)
    R, U, A = block.R[10:11], block.U[10:11], block.A[10:11]
    wall = bubble_ode.liquid_pressure(s, R, U, A, [R[0, 0] * (1 + 1e-12)], [0.0], P_INF)
    assert wall[0, 0] == pytest.approx(s.gas_pressure(R)[0, 0], rel=1e-9)
    far = bubble_ode.liquid_pressure(s, R, U, A, [1.0, 2.0], [0.0, 0.0], P_INF)[0] - P_INF
    assert far[0] / far[1] == pytest.approx(2.0, rel=1e-6)
    inside = bubble_ode.liquid_pressure(s, R, U, A, [0.0], [0.0], P_INF)
    assert inside[0, 0] == s.gas_pressure(R)[0, 0]


def test_bad_scene():
    with pytest.raises(ValueError, match="equation"):
        scene("rp")
    with pytest.raises(ValueError, match="same centre"):
        scene(z=(0.0, 0.0))
