"""Cavitation by the water's local mean (solver/cavitation.py, docs/method.md §8)."""

import numpy as np
import pytest

from solver import eos, kernel
from solver.ghosts import C, MIRROR, V, WALL, P as PRESSURE
from solver.step import Stepper

P_CAV = 2339.0
# a small water box on the axis (mirrors) with walls: every kind of neighbour a water particle has
BOX = {"domain.r_max": 0.2, "domain.z_min": -0.1, "domain.z_max": 0.1, "domain.walls": ["outer"],
       "resolution.dx": 0.01, "domain.sponge": 0.02, "time.t_end": 1e-5, "gauges.0.r": 0.05}


def staged(water_model, pressure):
    """The stage of a water box whose particle i has the law's pressure ``pressure(r, z, parity)``
    (parity: the lattice checkerboard, +1 or -1), with water.cavitation_pressure = P_CAV; the
    particles' pressure after the stage, their law's pressure, the stage and the model."""
    model = water_model(BOX)
    P = model.parts
    parity = np.where((np.round(P.r / model.dx - 0.5) + np.round(P.z / model.dx - 0.5)) % 2 == 0, 1.0, -1.0)
    law = pressure(P.r, P.z, parity)
    kind, par = model.mat_kind[0], model.mat_par[0]
    P.y[4] = [eos.density(kind, par, p, 0.0) for p in law]
    model.cavitation[0] = P_CAV
    stepper = Stepper(model)
    stage = stepper.stage(P.y)
    return P.p.copy(), np.array([eos.law(kind, par, rho, 0.0) for rho in P.y[4]]), stage, model


def test_water_whose_local_mean_lies_above_p_cav_is_not_touched(water_model):
    """A checkerboard of +-200 kPa about p_cav + 100 kPa: half the particles lie below p_cav, which
    a per-particle cut-off would clip (raising the mean by ~50 kPa); their local mean does not."""
    p, law, _, _ = staged(water_model, lambda r, z, s: P_CAV + 1.0e5 + 2.0e5 * s)
    assert (law < P_CAV).mean() > 0.4
    assert np.array_equal(p, law)


def test_water_in_tension_is_lifted_to_a_local_mean_of_p_cav(water_model):
    """Uniform water at p_cav - 1 MPa: every particle is lifted by 1 MPa (the Shepard mean of a
    uniform field is the field, to round-off), its mirrors with it."""
    p, law, stage, _ = staged(water_model, lambda r, z, s: np.full_like(r, P_CAV - 1.0e6))
    assert np.all(np.abs(p - P_CAV) <= 1e-9 * 1.0e6)
    mirror = stage.kind == MIRROR
    assert mirror.any()
    assert np.array_equal(stage.ext[PRESSURE, mirror], p[stage.src[mirror]])
    assert np.array_equal(stage.ext[PRESSURE, : stage.n], p)


@pytest.mark.parametrize("amplitude", [2.0e5, 5.0e5])
def test_noisy_water_in_tension_keeps_its_noise_about_a_mean_of_p_cav(water_model, amplitude):
    """A checkerboard of +-A about p_cav - 1 MPa: inside the box, where a particle's kernel covers
    a full lattice, its lift is 1 MPa - s_i A k with k = sum_j s_j W_ij / sum_j W_ij the kernel's
    own residual of a checkerboard (computed here from solver.kernel.w on the lattice): the
    particles keep their differences less that residual. The checkerboard's volumes V = m/(2 pi r
    rho) differ by +-A/(rho c^2) ~ 2e-4, which moves the mean of the 1 MPa field by ~200 Pa:
    the tolerance is 5e-3 A."""
    p, law, stage, model = staged(water_model, lambda r, z, s: P_CAV - 1.0e6 + amplitude * s)
    dx, h = model.dx, model.h
    offsets = np.arange(-6, 7)
    i, j = np.meshgrid(offsets, offsets)
    d = np.hypot(i, j) * dx
    sign = np.where((i + j) % 2 == 0, 1.0, -1.0)
    weight = np.array([kernel.w(x, h) if x < 2 * h else 0.0 for x in d.ravel()]).reshape(d.shape)
    residual = np.sum(sign * weight) / np.sum(weight)
    r, z = stage.ext[0, : stage.n], stage.ext[1, : stage.n]
    inside = (r > 2 * h + dx) & (r < BOX["domain.r_max"] - 2 * h - dx) & (np.abs(z) < BOX["domain.z_max"] - 2 * h - dx)
    assert inside.sum() > 10
    s_i = np.sign(law - (P_CAV - 1.0e6))
    expected = 1.0e6 - s_i * amplitude * residual
    assert np.all(np.abs((p - law)[inside] - expected[inside]) <= 5e-3 * amplitude)


def test_the_lift_is_the_local_mean_everywhere_with_or_without_tension_nearby(water_model):
    """Water at p_cav + 1 MPa cos(2 pi z / 0.1 m) plus a +-0.2 MPa checkerboard: bands in tension
    and bands far above it. The lift of every real particle is max(0, p_cav - <p>_i) computed here
    by brute force over all water entries of the stage within 2h (the kernel's shortcut for
    particles with no tense neighbour changes nothing), to 1e-9 of the field's scale."""
    p, law, stage, model = staged(water_model, lambda r, z, s: P_CAV + 1.0e6 * np.cos(2 * np.pi * z / 0.1) + 2.0e5 * s)
    ext, n, h = stage.ext, stage.n, model.h
    water = (stage.kind != WALL) & (stage.ph == eos.LIQUID)
    p_law = np.zeros(ext.shape[1])  # the law's pressure of every water entry (the stage holds the lifted)
    p_law[:n] = law
    mirror = stage.kind == MIRROR
    p_law[mirror] = law[stage.src[mirror]]
    d = np.hypot(ext[0, :n, None] - ext[0, None, :], ext[1, :n, None] - ext[1, None, :])
    wv = np.where((d < 2 * h) & water[None, :], np.vectorize(kernel.w)(d, h) * ext[V, None, :], 0.0)
    mean = (wv * p_law[None, :]).sum(axis=1) / wv.sum(axis=1)
    assert 0.2 < (mean < P_CAV).mean() < 0.8  # both kinds of particle
    np.testing.assert_allclose(p - law, np.maximum(0.0, P_CAV - mean), rtol=0.0, atol=1e-9 * 1.0e6)

def test_lifted_water_gets_the_sound_speed_of_its_lifted_pressure(water_model):
    """Mie-Grueneisen water stretched to 0.45 rho0 (p_law ~ -1.2 GPa), where the law's own
    isentrope has c^2 < 0 (c at its 1 % floor): lifted to p_cav, each particle's c is that of the
    lifted pressure, eos.isentropic_sound_speed(rho, e, p), within 1 % of the liquid's at rest,
    in the particle arrays and in the stage's real and mirror entries."""
    model = water_model(BOX)
    P = model.parts
    kind, par = model.mat_kind[0], model.mat_par[0]
    P.y[4] = 0.45 * par[0]
    model.cavitation[0] = P_CAV
    stage = Stepper(model).stage(P.y)
    c0 = eos.sound_speed(kind, par, par[0], 0.0)
    assert eos.sound_speed(kind, par, 0.45 * par[0], 0.0) < 0.02 * c0  # the law's: the floor
    assert np.all(np.abs(P.p - P_CAV) <= 1e-9 * 1.2e9)
    expected = [eos.isentropic_sound_speed(kind, par, r, x, q) for r, x, q in zip(P.y[4], P.y[5], P.p)]
    np.testing.assert_array_equal(P.c, expected)
    assert np.all(np.abs(P.c / c0 - 1.0) < 0.01)
    mirror = stage.kind == MIRROR
    assert np.array_equal(stage.ext[C, : stage.n], P.c)
    assert np.array_equal(stage.ext[C, mirror], P.c[stage.src[mirror]])


def test_a_charge_below_a_free_surface_without_a_cut_off_is_warned():
    """A shock case whose water keeps its tension (water.cavitation_pressure = null) and ends at a
    free surface, whose reflection puts it in tension, is warned, naming the field; not with the
    default cut-off, nor in a walled or auto-sized domain, nor for a free bottom replaced by a
    symmetry plane."""
    import cases
    from service.checks import model_warnings
    from service.runner import build

    coarse = {"resolution.particles_per_radius": 2, "domain.size": "explicit", "domain.r_max": 1.0,
              "domain.z_min": -1.0, "domain.z_max": 0.3, "water.cavitation_pressure": None}

    def warned(over):
        return [w for w in model_warnings(build(cases.load("shock-tnt-8.3kg", {**coarse, **over})))
                if "free surface" in w]

    [warning] = warned({"domain.walls": ["outer", "bottom"]})
    assert "top side" in warning and "water.cavitation_pressure" in warning
    assert not warned({"domain.walls": ["outer", "bottom"], "water.cavitation_pressure": 2339.0})
    assert not warned({})
    assert not warned({"domain.size": "auto"})
    assert not warned({"domain.walls": ["outer", "top"], "domain.z_min": 0.0, "domain.mirror_z": 0.0})
