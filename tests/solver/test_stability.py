"""Robustness (issue #2): hydrostatic rest, exact mass, no particle across the axis, and a
deliberately unstable run that ends with the solver's error instead of a crash or NaN rows."""

import numpy as np
import pytest

import cases
import solver

# The box of the bubble cases before they moved to the far-field sphere: walls all round, a 15 mm
# pressure-release sponge relaxing towards the far field.
BUBBLE_BOX = {"domain.shape": "box", "domain.sponge": 0.015, "domain.sponge_velocity": False,
              "domain.sponge_far_field": True}

TINY_SHOCK = {"resolution.particles_per_radius": 3, "domain.size": "auto", "time.t_end": 1.0e-4,
              "gauges.0.r": 0.5}


def test_hydrostatic_column_stays_at_rest(water_model):
    """A 0.5 m water column (Tait, artificial c0 = 30 m/s, gravity on) in a closed box stays at the
    hydrostatic state p = p_ref - rho g z over 20 acoustic times H/c0: the mean pressure error is
    below 1 % of the hydrostatic head rho g H and velocities stay below 1 % of sqrt(g H)."""
    H = 0.5
    model = water_model({**BUBBLE_BOX, "domain.r_max": 0.2, "domain.z_min": -H, "domain.z_max": 0.0, "resolution.dx": 0.02,
                         "water.tait_c0": 30.0, "time.t_end": 20 * H / 30.0, "gauges.0.r": 0.1,
                         "gauges.0.z": -0.25, "output.gauge_dt": 1e-3, "bubbles.0.radius": 0.05,
                         "bubbles.0.z": -0.25}, base="bubble-single")
    sink = solver.MemorySink()
    solver.run(model, sink)
    P = model.parts
    rho_g = model.case.water.rho0 * model.gravity
    exact = model.p_ref - rho_g * P.z
    err = np.abs(P.p - exact)
    assert err.mean() < 0.01 * rho_g * H, err.mean() / (rho_g * H)
    assert np.max(np.hypot(P.ur, P.uz)) < 0.01 * np.sqrt(model.gravity * H)


def test_noise_on_the_lattice_at_ambient_pressure_does_not_grow(water_model):
    """The square lattice at uniform ambient pressure (1.1e5 Pa, no gravity) is a stable state:
    random velocities of 1e-5 m/s do not grow over 0.1 s (3 acoustic times of the 0.5 m column).
    With the absolute pressure in the L2 gradient sum the lattice was shear-unstable (largest
    eigenvalue of the right-hand side +115 /s, see solver/rates.py) and they grew 415-fold."""
    model = water_model({**BUBBLE_BOX, "domain.r_max": 0.2, "domain.z_min": -0.5, "domain.z_max": 0.0, "resolution.dx": 0.02,
                         "water.tait_c0": 30.0, "time.t_end": 0.1, "environment.gravity": False,
                         "gauges.0.r": 0.1, "gauges.0.z": -0.25, "output.gauge_dt": 1e-2,
                         "bubbles.0.radius": 0.05, "bubbles.0.z": -0.25}, base="bubble-single")
    P = model.parts
    P.y[2:4] = 1.0e-5 * np.random.default_rng(0).standard_normal((2, P.n))
    u0 = np.max(np.hypot(P.ur, P.uz))
    solver.run(model, solver.MemorySink())
    P = model.parts  # the run reorders the particles into new arrays
    assert np.max(np.hypot(P.ur, P.uz)) < u0, np.max(np.hypot(P.ur, P.uz)) / u0


@pytest.fixture(scope="module")
def tiny_shock():
    model = solver.build(cases.load("shock-tnt-8.3kg", TINY_SHOCK))
    sink = solver.MemorySink()
    solver.run(model, sink)
    return model, sink


def test_mass_exactly_conserved_and_no_particle_across_the_axis(tiny_shock):
    """Total mass is constant to round-off (the volume adaptive scheme splits and merges the
    detonation-product particles, which reorders the sum: relative 1e-13 for ~1e3 terms)."""
    model, sink = tiny_shock
    _, mass = sink.series("diagnostics", "mass")
    assert mass.size > 2 and np.allclose(mass, mass[0], rtol=1e-13, atol=0.0)
    assert model.parts.r.min() > 0.0
    assert sink.status == "successful"


def test_unstable_run_ends_with_a_clear_error():
    """CFL = 8 blows up: the run raises SolverError saying where and when, the sink is finished
    as failed with that message, and every row it received is finite. (The schema refuses a CFL
    above 1; the case is made past it without validation.)"""
    case = cases.load("shock-tnt-8.3kg", TINY_SHOCK)
    model = solver.build(case.model_copy(update={"time": case.time.model_copy(update={"cfl": 8.0})}))
    sink = solver.MemorySink()
    with pytest.raises(solver.SolverError, match=r"blow-up at t = .* step \d+") as err:
        solver.run(model, sink)
    assert sink.status == "failed" and sink.message == str(err.value)
    assert "(r, z)" in sink.message
    for group in ("gauges", "diagnostics"):
        for t, block in sink.rows[group]:
            assert np.all(np.isfinite(t)) and all(np.all(np.isfinite(v)) for v in block.values())
