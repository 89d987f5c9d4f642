"""The far field of the bubbles' volume history (solver/farfield.py) and the spherical domain it
bounds (domain.shape = "sphere").

The formula tests check the kernels against the finite-sphere Rayleigh-Plesset pressure written
out independently; the run test checks the boundary of a real bubble run against that formula fed
with the run's own recorded volume.
"""

import math

import numpy as np
import pytest

import cases
import solver
from solver import farfield


def finite_sphere_pressure(R, Rd, Rdd, r, p_inf, rho):
    """p_d = p_inf + rho [(R^2 R'' + 2 R R'^2) / r - R^4 R'^2 / (2 r^4)] (issue 12; the
    Rayleigh-Plesset equation integrated from the bubble wall to r)."""
    return p_inf + rho * ((R**2 * Rdd + 2.0 * R * Rd**2) / r - R**4 * Rd**2 / (2.0 * r**4))


def test_volume_derivatives_of_a_quadratic_are_exact_and_zero_before_the_start():
    t = np.linspace(0.0, 1.0e-3, 801)
    v = 1.0e-6 + 3.0e-3 * t + 0.5 * 40.0 * t**2
    q, qd = farfield.derivatives(t, v, 4.0e-4, 2.0e-5)
    assert math.isclose(q, 3.0e-3 + 40.0 * 4.0e-4, rel_tol=1e-9) and math.isclose(qd, 40.0, rel_tol=1e-7)
    # one-sided at the start and at the present: still exact for a quadratic
    for tau in (2.0e-6, 1.0e-3 - 1.0e-6):
        q, qd = farfield.derivatives(t, v, tau, 2.0e-5)
        assert math.isclose(qd, 40.0, rel_tol=1e-6), tau
    assert farfield.derivatives(t, v, 0.0, 2.0e-5) == (0.0, 0.0)
    assert farfield.derivatives(t, v, -1.0e-5, 2.0e-5) == (0.0, 0.0)


def test_field_of_one_bubble_is_the_finite_sphere_rayleigh_plesset_pressure():
    """With c -> infinity the far field of one volume source is p_d of the finite-sphere
    Rayleigh-Plesset equation and u = R^2 R' / r^2 radially; with a finite c the same at the
    retarded time t - (r - R) / c, plus the outgoing wave's velocity V'' / (4 pi r c). V(t) is a
    quadratic (which the fit reproduces exactly); R, R', R'' follow from V = 4/3 pi R^3."""
    rho, p_inf = 1000.0, 1.1e5
    V0, q0, a = 5.0e-7, 4.0e-3, -2.0  # V(t) = V0 + q0 t + a t^2 / 2, m^3
    t = np.linspace(0.0, 2.0e-3, 4001)
    v = V0 + q0 * t + 0.5 * a * t**2
    r = np.array([0.03, 0.05, 0.04])
    z = np.array([0.0, 0.02, -0.03])
    zb = 0.001
    d = np.hypot(r, z - zb)
    t_now = 1.5e-3
    rb = (3.0 * (V0 + q0 * t_now + 0.5 * a * t_now**2) / (4.0 * np.pi)) ** (1.0 / 3.0)
    for c in (1.0e12, 500.0):
        p, ur, uz = farfield.field(r, z, t_now, t, v[:, None], np.array([zb]), np.array([rb]), 4.0e-5, c, rho,
                                   p_inf, 0.0)
        tau = t_now - (d - rb) / c
        q = q0 + a * tau
        Rt = (3.0 * (V0 + q0 * tau + 0.5 * a * tau**2) / (4.0 * np.pi)) ** (1.0 / 3.0)
        Rd = q / (4.0 * np.pi * Rt**2)
        Rdd = (a - 8.0 * np.pi * Rt * Rd**2) / (4.0 * np.pi * Rt**2)
        # round-off of the fit: V'' comes from values ~1e4 x V'' h^2 (h the half window)
        np.testing.assert_allclose(p - p_inf, finite_sphere_pressure(Rt, Rd, Rdd, d, p_inf, rho) - p_inf, rtol=1e-9)
        speed = Rt**2 * Rd / d**2 + a / (4.0 * np.pi * d * c)
        np.testing.assert_allclose(ur, speed * r / d, rtol=1e-9)
        np.testing.assert_allclose(uz, speed * (z - zb) / d, rtol=1e-9)


def test_field_of_two_bubbles_is_the_superposition_of_their_monopoles():
    """Velocities add; pressures add in their linear parts rho V''/(4 pi d), and the kinetic term
    is that of the summed velocity (c -> infinity, so that u is the incompressible part)."""
    rho, p_inf, c = 1000.0, 1.1e5, 1.0e12
    t = np.linspace(0.0, 1.0e-3, 2001)
    v = np.stack([1e-6 + 2e-3 * t + 10.0 * t**2, 2e-6 + 1e-3 * t - 5.0 * t**2], axis=1)
    r, z = np.array([0.02, 0.05]), np.array([0.01, -0.04])
    zb, rb = np.array([-0.012, 0.012]), np.array([0.005, 0.006])
    p, ur, uz = farfield.field(r, z, 8e-4, t, v, zb, rb, 4e-5, c, rho, p_inf, 0.0)
    one = [farfield.field(r, z, 8e-4, t, np.ascontiguousarray(v[:, k:k + 1]), zb[k:k + 1], rb[k:k + 1], 4e-5, c, rho,
                          p_inf, 0.0) for k in range(2)]
    np.testing.assert_allclose(ur, one[0][1] + one[1][1], rtol=1e-12)
    np.testing.assert_allclose(uz, one[0][2] + one[1][2], rtol=1e-12)
    lin = sum(q[0] - p_inf + 0.5 * rho * (q[1] ** 2 + q[2] ** 2) for q in one)
    np.testing.assert_allclose(p - p_inf, lin - 0.5 * rho * (ur**2 + uz**2), rtol=1e-10)


def test_sphere_case_is_validated():
    base = {"domain.shape": "sphere", "environment.gravity": False}
    with pytest.raises(cases.CaseError, match="domain.radius"):
        cases.load("bubble-single", {**base, "domain.radius": None})
    with pytest.raises(cases.CaseError, match="domain.r_max"):
        cases.load("bubble-single", {**base, "domain.r_max": 0.1})
    with pytest.raises(cases.CaseError, match="gauges.0"):
        cases.load("bubble-single", {**base, "domain.radius": 0.02})
    with pytest.raises(cases.CaseError, match="bubbles.0"):
        cases.load("bubble-single", {**base, "domain.radius": 0.005, "gauges": []})
    with pytest.raises(cases.CaseError, match="gravity"):
        cases.load("bubble-single", {**base, "domain.radius": 0.06, "domain.mirror_z": 0.0, "environment.gravity": True})
    with pytest.raises(cases.CaseError, match="bubbles.0"):
        cases.load("bubble-pair-g1.66", {**base, "domain.radius": 0.1, "domain.mirror_z": 0.0})


# A small scene: bubble-single at dx = 1 mm in a sphere of radius 20 mm with the z = 0 plane as a
# mirror, through its fast expansion (R from 3.2 to ~9 mm, about 490 particles, ~25 s).
SMALL = {"resolution.dx": 1.0e-3, "resolution.h_factor": 2.0, "environment.gravity": False, "time.t_end": 3.0e-4,
         "domain.shape": "sphere", "domain.radius": 0.02, "domain.mirror_z": 0.0, "gauges": [],
         "output.gauge_dt": 1.0e-6, "output.snapshot_times": [k * 1.0e-5 for k in range(1, 31)]}


def test_boundary_pressure_follows_the_finite_sphere_formula_of_the_measured_volume():
    """The pressure of the boundary layer's innermost particles (R_d <= d < R_d + dx) in snapshots
    every 10 us against p_d of the finite-sphere Rayleigh-Plesset equation at their mean distance d
    and the retarded time t - (d - R) / c, fed with the run's recorded volume (the bubbles group,
    1 us rows): R, R', R'' from a least-squares quadratic of V over the rows within half of
    farfield.BOUNDARY_WINDOW of the retarded time and up to the snapshot, as the boundary has them
    (np.polyfit, written here independently of the solver's fit). Within 2 % of the largest
    |p_d - p_inf| (the issue's tolerance), from the time the pulse front has crossed the layer
    (the formula is continuous there, the particles straddle it). A boundary that used half the
    volume across the mirror, no retardation, or the wrong centre misses by tens of per cent."""
    case = cases.load("bubble-single", SMALL)
    model = solver.build(case)
    sink = solver.MemorySink()
    solver.run(model, sink)
    t, vol = sink.series("bubbles", "volume")
    V = vol[:, -1]
    rd, c, rho, p_inf, dx = case.domain.radius, model.sponge["c"], case.water.rho0, model.p_ref, model.dx
    got, want = [], []
    for ts, f in sink.snapshots:
        d = np.hypot(f["r"], f["z"])
        layer = (d >= rd) & (d < rd + dx)
        dm = float(d[layer].mean())
        tau = ts - (dm - (3.0 * np.interp(ts, t, V) / (4.0 * np.pi)) ** (1.0 / 3.0)) / c
        if tau < farfield.BOUNDARY_WINDOW:  # the front and the first window
            continue
        sel = (np.abs(t - tau) <= 0.5 * farfield.BOUNDARY_WINDOW) & (t <= ts)
        a2, a1, a0 = np.polyfit(t[sel] - tau, V[sel], 2)
        R = (3.0 * a0 / (4.0 * np.pi)) ** (1.0 / 3.0)
        Rd = a1 / (4.0 * np.pi * R**2)
        Rdd = (2.0 * a2 - 8.0 * np.pi * R * Rd**2) / (4.0 * np.pi * R**2)
        got.append(f["p"][layer].mean())
        want.append(finite_sphere_pressure(R, Rd, Rdd, dm, p_inf, rho))
    got, want = np.array(got), np.array(want)
    assert got.size >= 15 and np.all(np.isfinite(got))
    err = np.max(np.abs(got - want)) / np.max(np.abs(want - p_inf))
    assert err < 0.02, err
