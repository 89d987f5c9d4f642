"""The auto domain (solver.domain.auto_domain) sizes itself by how far a wave can run before
t_end; for a charge that bound is the empirical front radius times FRONT_MARGIN, checked here
against the 1-D tier's shock front (Hopkinson scaling makes one charge mass enough)."""

import math

import numpy as np
import pytest

import cases
from solver.build import spacing
from solver.domain import FRONT_MARGIN, auto_domain
from solver.tiers import empirical, spherical
from solver.tiers import lagrangian1d as lg


@pytest.mark.parametrize("t_end", [2e-5, 1e-4, 4.5e-4, 1.15e-3, 3e-3])
def test_front_bound_covers_the_1d_shock_front(t_end):
    """At every t_end, from inside the near field (2e-5 s: the front at ~2 R0, where the fit is
    extrapolated) to the far field, the 1-D front lies inside the bound, and the bound exceeds it
    by at most 15 % (the domain is not grossly oversized)."""
    case = cases.load("shock-tnt-8.3kg", {"model": "1d", "time.t_end": t_end, "domain.size": "auto",
                                         "resolution.particles_per_radius": 50})
    result = spherical.simulate(case)
    front = float(result.records[-1, lg.FRONT_R])
    bound = FRONT_MARGIN * empirical.front_radius(8.3, t_end)
    assert front < bound < 1.15 * front


def test_auto_domain_keeps_reflections_from_the_gauges():
    """The sponge edges of the auto domain lie where a wave that ran as far as the bound, out and
    back, cannot reach the gauge before t_end: 2 R_edge - r_g >= bound (outer wall), and likewise
    for the top."""
    case = cases.load("shock-tnt-8.3kg", {"domain.size": "auto", "time.t_end": 4.5e-4,
                                         "gauges": '[{name="g",r=0.53,z=0.0}]', "resolution.particles_per_radius": 5})
    dx = spacing(case)
    r_max, z_min, z_max, width = auto_domain(case, dx, 0.0)
    bound = FRONT_MARGIN * empirical.front_radius(8.3, 4.5e-4)
    assert 2 * (r_max - width) - 0.53 >= bound
    assert math.hypot(0.53, 2 * (z_max - width)) >= bound
