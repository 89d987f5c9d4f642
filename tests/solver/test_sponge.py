"""Sponge layers (docs/method.md §7): the wave a sponge sends back is < 5 % of the incident one.

The same spherical pulse runs twice on the same lattice: once in a box whose outer wall (with its
default sponge of 10 dx) lies 0.3 m beyond the gauge, once in the auto domain, in which no
reflection reaches the gauge before t_end. Until a reflection arrives the two runs are the same
computation up to round-off, so their difference at the gauge after the earliest time a reflection
can arrive is the reflected wave (before it, the two runs differ by ~1 Pa of a 13 kPa peak). The
pulse (sigma = 6 dx, main wavelength ~ 4.4 sigma = 2.6 sponge widths) is longer than the sponge,
which is the hard case for a sponge.
"""

import numpy as np
import pytest

import cases
import solver
from solver import farfield

# a small closed water box with a sponge on its outer wall only
BOX_SPONGE = {"domain.r_max": 0.2, "domain.z_min": -0.2, "domain.z_max": 0.2, "domain.walls": ["outer"],
              "resolution.dx": 0.01, "domain.sponge": 0.05, "time.t_end": 1e-5, "gauges.0.r": 0.05}

DX = 0.01
SIGMA = 6 * DX
EPS = 1.0e-4
GAUGE = {"name": "g", "r": 0.2, "z": 0.0}
T_END = 6.5e-4  # the wall reflection reaches the gauge at (0.5 + 0.3)/c = 5.4e-4 s
# earliest arrival of anything reflected by the sponge, whose inner edge is at r = 0.4 m: the
# pulse front (2 sigma ahead of its centre) travels 0.4 + 0.2 m
T_REFLECTION = (0.6 - 2 * SIGMA) / 1480.0


def run(water_model, over):
    model = water_model({"resolution.dx": DX, "time.t_end": T_END, "gauges": [GAUGE],
                         "output.gauge_dt": 1.0e-6, **over})
    P = model.parts
    R = np.hypot(P.r, P.z)
    P.y[4] *= 1.0 + EPS * np.exp(-((R / SIGMA) ** 2))
    P.m[:] = 2.0 * np.pi * P.rho * P.r * model.dx**2
    sink = solver.MemorySink()
    solver.run(model, sink)
    t, p = sink.series("gauges", "pressure")
    return t, p[:, 0] - model.p_ref


def test_sponge_reflects_less_than_five_percent(water_model):
    box = {"domain.r_max": 0.5, "domain.z_min": 0.0, "domain.mirror_z": 0.0, "domain.z_max": 0.7,
           "domain.walls": ["outer", "top"]}
    t, p_box = run(water_model, box)
    t_ref, p_free = run(water_model, {"domain.size": "auto"})
    assert np.array_equal(t, t_ref)
    incident = np.max(np.abs(p_free))
    late = t >= T_REFLECTION
    reflected = np.max(np.abs(p_box - p_free)[late])
    assert reflected / incident < 0.05, (reflected, incident)
    # the comparison is sensitive: without the sponge the wall sends back a strong wave. A rigid
    # plane at the wall's distance would return (gauge distance 0.2 m) / (image distance 0.8 m) =
    # 0.25 of the incident peak by spherical spreading; the cylindrical wall focuses a little
    # (measured 0.34), so 0.2 marks a wall that reflects
    t, p_hard = run(water_model, {**box, "domain.sponge": 0.0})
    assert np.max(np.abs(p_hard - p_free)[late]) / incident > 0.2


def test_far_field_sponge_amplitude_is_the_volume_curvature_and_filters_acoustic_pulses():
    """A = rho0 V''/(4 pi) at the retarded time with the sponge's window (solver/farfield.py,
    SPONGE_WINDOW): exact for a parabola (the least-squares fit reproduces it to round-off), and a
    pulse much shorter than the window (the acoustic part the sponge must absorb) is averaged out
    far below its own curvature."""
    window = farfield.SPONGE_WINDOW
    t = np.linspace(0.0, 1.0e-3, 1401)
    a = 3.0e-3  # V'' in m^3/s^2
    v = 1.0e-5 + 2.0e-3 * t + 0.5 * a * t**2
    assert np.isclose(farfield.derivatives(t, v, 5.0e-4, window)[1], a, rtol=1e-9)
    # a 10 us Gaussian blip of volume on top: its own curvature peaks at ~ dv / (10 us)^2
    dv, width = 1.0e-8, 1.0e-5
    blip = dv * np.exp(-(((t - 5.0e-4) / width) ** 2))
    got = farfield.derivatives(t, v + blip, 5.0e-4, window)[1] - a
    assert abs(got) < 0.01 * (2.0 * dv / width**2)


def test_far_field_sponge_needs_a_pressure_release_sponge():
    with pytest.raises(cases.CaseError, match="sponge_far_field"):
        cases.load("bubble-single", {"domain.shape": "box", "domain.sponge_velocity": True, "domain.sponge_far_field": True})


def test_sponge_relaxes_to_the_far_field_target(water_model):
    """With an amplitude A the sponge's ambient state is p_inf + A / |x - x_c| (sponge.relax):
    after a relaxation much longer than 1/sigma every water particle deep in the layer has that
    pressure, and the particles outside the layer are untouched."""
    from solver import eos, sponge

    model = water_model({**BOX_SPONGE, "domain.sponge_velocity": False})
    P, sp = model.parts, model.sponge
    y = P.y.copy()
    amp, z_c = -1.0e3, 0.02  # Pa m, m
    walls = sponge.Layers(model).walls
    sponge.relax(y, P.mat, model.mat_kind, model.mat_par, 1.0e3 / sp["sigma_max"], *model.box, sp["width"],
                 walls, sp["sigma_max"], model.p_ref, model.case.water.rho0, model.gravity, False, amp, z_c)
    kind, par = model.mat_kind[0], model.mat_par[0]
    p = np.array([eos.pressure(kind, par, rho, 0.0) for rho in y[4]])
    deep = P.r > model.box[0] - 0.5 * sp["width"]
    target = model.p_ref + amp / np.hypot(P.r, P.z - z_c)
    np.testing.assert_allclose(p[deep], target[deep], rtol=1e-9)
    inside = P.r < model.box[0] - sp["width"]
    np.testing.assert_array_equal(y[4][inside], P.y[4][inside])
