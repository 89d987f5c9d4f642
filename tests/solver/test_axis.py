"""The axis and the symmetry plane (solver/axis.py, docs/method.md §3, §6): mirror sources and signs,
the reflection of a particle put across, and the hoop rate's limit near the axis."""

import numpy as np

from solver import axis, motion


def test_mirror_sources_cover_the_axis_the_plane_and_the_corner():
    r = np.array([0.1, 0.5, 0.1, 0.5])
    z = np.array([2.0, 2.0, 1.1, 1.1])  # the plane at z = 1: the last two lie within reach of it
    src, sr, sz = axis.mirror_sources(r, z, 0.2, 1.0)
    got = sorted(zip(src.tolist(), sr.tolist(), sz.tolist()))
    assert got == [(0, -1.0, 1.0), (2, -1.0, -1.0), (2, -1.0, 1.0), (2, 1.0, -1.0), (3, 1.0, -1.0)]
    src, sr, sz = axis.mirror_sources(r, z, 0.2, np.nan)  # no plane: the axis mirrors alone
    assert sorted(src.tolist()) == [0, 2] and np.all(sr == -1.0) and np.all(sz == 1.0)


def test_reflect_sends_a_particle_back_across_the_axis_and_the_plane_and_counts_it():
    y = np.array([[-0.1, 0.3, -0.2], [2.0, 0.8, 0.9], [-5.0, 1.0, -2.0], [1.0, 2.0, -3.0], [1.0, 1.0, 1.0],
                  [7.0, 7.0, 7.0]])
    out = y.copy()
    assert axis.reflect(out, 1.0) == 4  # particle 0 once (axis), 1 once (plane), 2 twice
    np.testing.assert_array_equal(out[0], [0.1, 0.3, 0.2])
    np.testing.assert_allclose(out[1], [2.0, 1.2, 1.1])
    np.testing.assert_array_equal(out[2], [5.0, 1.0, 2.0])
    np.testing.assert_array_equal(out[3], [1.0, -2.0, 3.0])
    np.testing.assert_array_equal(out[4:], y[4:])
    out = y.copy()
    assert axis.reflect(out, np.nan) == 2  # no plane


def test_advance_reflects_as_reflect_does():
    rng = np.random.default_rng(3)
    base = rng.normal(size=(6, 50))
    rates = rng.normal(size=(6, 50))
    out = np.empty_like(base)
    motion.advance(out, base, rates, 0.7, -0.2)
    want = base + 0.7 * rates
    axis.reflect(want, -0.2)
    np.testing.assert_array_equal(out, want)


def test_hoop_rate_is_u_over_r_off_the_axis_and_second_order_bounded_near_it():
    r_axis, a, b = 0.5e-3, 40.0, 3.0e6  # u_r = a r + b r^3, u_r/r = a + b r^2
    for r in (r_axis, 2 * r_axis, 0.1):
        u = a * r + b * r**3
        assert axis.hoop(r, u, a + 3 * b * r * r, r_axis) == u / r
    for r in np.linspace(0.0, r_axis, 11):
        u, dudr = a * r + b * r**3, a + 3 * b * r * r
        # the blend's error against u_r/r is 2 b r^2 (1 - r/r_axis): O(r^2), and finite at r = 0
        np.testing.assert_allclose(axis.hoop(r, u, dudr, r_axis), a + b * r * r + 2 * b * r * r * (1 - r / r_axis),
                                   rtol=1e-12)
