"""The bubble stage (method.md §3, §7, §10; paper §3): initial state, bubble histories, and the
single-bubble cycle against Keller-Miksis.

The fast tests check the built state and the history rows exactly (round-off). The cycle test is
the issue's acceptance test (R_max and its time within 5 % of Keller-Miksis of the same initial
state, first collapse within 10 %, stable through collapse and rebound, >= 95 % of gas particle
areas inside the VAS band); it is the suite's longest test (~6 min on two cores), in the default run
because the issue asks for it in CI.
"""

import math

import numpy as np
import pytest

import cases
from solver import MemorySink, build, probes, run
from solver.step import Stepper
from solver.tiers import scene_of_model
from solver.tiers.bubble_ode import solve

DX = 1.5e-3


def pair_model():
    """bubble-pair-g1.66 at dx = 1.5 mm in a 6 cm box (about 3000 particles)."""
    return build(cases.load("bubble-pair-g1.66", {
        "resolution.dx": DX, "domain.r_max": 0.03, "domain.z_min": -0.03, "domain.z_max": 0.03,
        "domain.sponge": 0.006, "gauges.0.r": 0.02, "time.t_end": 1e-6, "output.gauge_dt": 1e-7}))


def test_initial_state_is_hydrostatic_with_the_bubble_gas_at_its_pressure():
    model = pair_model()
    Stepper(model).stage(model.parts.y)  # EOS refresh
    P = model.parts
    case = model.case
    env = case.environment
    water = P.bubble < 0
    p_hydro = env.p_atm + case.water.rho0 * env.g * (env.depth - P.z[water])
    assert np.allclose(P.p[water], p_hydro, rtol=1e-12, atol=0.0)
    for k, b in enumerate(case.bubbles):
        gas = P.bubble == k
        assert gas.sum() > 0
        assert np.allclose(P.p[gas], b.pressure, rtol=1e-12) and np.allclose(P.rho[gas], b.density, rtol=1e-15)
        inside = np.hypot(P.r, P.z - b.z) < b.radius
        assert np.array_equal(gas, inside), "gas particles are exactly the lattice points inside the sphere"


def test_bubble_history_rows_per_bubble_and_total():
    """Volume = sum 2 pi r V (P-12), max and mass-weighted mean pressure, centroid, count; the
    last column is the total over both bubbles. At t = 0 every gas particle is at p_g0 and the two
    bubbles are mirror images of each other."""
    model = pair_model()
    Stepper(model).stage(model.parts.y)
    P = model.parts
    rows = probes.bubble_rows(P, 2)
    for k, b in enumerate(model.case.bubbles):
        gas = P.bubble == k
        assert math.isclose(rows["volume"][k], np.sum(2.0 * np.pi * P.r[gas] * P.area[gas]), rel_tol=1e-13)
        assert rows["n_particles"][k] == gas.sum()
        assert math.isclose(rows["pressure_max"][k], b.pressure, rel_tol=1e-12)
        assert math.isclose(rows["pressure_mean"][k], b.pressure, rel_tol=1e-12)
        vi = P.m[gas] / P.rho[gas]
        assert math.isclose(rows["centroid_z"][k], np.sum(vi * P.z[gas]) / vi.sum(), rel_tol=1e-12)
        assert abs(rows["centroid_z"][k] - b.z) < 0.5 * DX  # the lattice need not be centred on the bubble
    assert math.isclose(rows["volume"][2], rows["volume"][0] + rows["volume"][1], rel_tol=1e-14)
    assert rows["n_particles"][2] == rows["n_particles"][0] + rows["n_particles"][1]
    assert math.isclose(rows["volume"][0], rows["volume"][1], rel_tol=1e-12)  # lattice symmetric about z = 0
    assert math.isclose(rows["centroid_z"][0], -rows["centroid_z"][1], rel_tol=1e-12)
    assert math.isclose(rows["centroid_z"][2], 0.0, abs_tol=1e-12)


def test_run_writes_bubble_rows_and_vas_counters():
    model = pair_model()
    sink = MemorySink()
    run(model, sink)
    t, vol = sink.series("bubbles", "volume")
    assert vol.shape == (t.size, 3) and np.all(vol > 0.0)
    _, n_split = sink.series("diagnostics", "n_split")
    _, n_merge = sink.series("diagnostics", "n_merge")
    assert n_split.size and n_merge.size and np.all(n_split >= 0) and np.all(n_merge >= 0)
    assert sink.layout["bubbles"] == ["lower", "upper"]


# The coarse cycle of the acceptance test: bubble-single with the z = 0 plane as a symmetry plane
# (gravity off: buoyancy moves a 15 mm bubble ~0.1 mm in one 3 ms cycle), R0 = 3 dx, walls 12 R_max
# from the centre with a pressure-release sponge of 0.8 R_max relaxing towards the far field of
# the bubble's volume source (domain.sponge_far_field). The walls' distance matters through the
# inertia of the water beyond the sponge (benchmarks/bubble_single.txt, all at dx = 1 mm with the
# far field): walls 4 R_max away, R_max 15 % early and 10 % small; 8 R_max away, 5.1 % early and
# 4.5 % small; 12 R_max (this run, 2026-12-15): 2.8 % early and 3.4 % small.
CYCLE = {"resolution.dx": 1.0e-3, "resolution.h_factor": 2.0, "environment.gravity": False,
         "domain.r_max": 0.18, "domain.z_min": 0.0, "domain.z_max": 0.18, "domain.mirror_z": 0.0,
         "domain.walls": ["outer", "top"], "domain.sponge": 0.012, "domain.sponge_far_field": True,
         "time.t_end": 3.4e-3,
         "output.gauge_dt": 5e-6, "output.snapshot_times": [k * 1.0e-4 for k in range(1, 34)]}


def test_single_bubble_cycle_against_keller_miksis():
    """R_max and its time within 5 % of Keller-Miksis of the same initial state (the discrete gas
    volume, p_g0, gamma, p_inf, rho0 and the Tait sound speed of the built model), the first
    collapse within 10 %, no blow-up, no NaN and mass to round-off through collapse and rebound,
    and >= 95 % of the gas particle areas (all snapshots) inside the VAS band [alpha_m, alpha_s) V0
    (tolerances from the issue). Measured 2026-12-15 without snapshots: R_max -3.4 % at -2.8 %,
    first collapse -0.5 %; with snapshots the test took 6:18 on two cores (in the default run: it is
    the issue's CI acceptance test, and the slowest test of the suite)."""
    case = cases.load("bubble-single", CYCLE)
    dx = case.resolution.dx
    model = build(case)
    scene = scene_of_model(model)  # Keller-Miksis of the initial state, before the run moves it
    mass0 = model.parts.m.sum()
    sink = MemorySink()
    out = run(model, sink)
    assert out["status"] == "successful", out
    assert math.isclose(model.parts.m.sum(), mass0, rel_tol=1e-12)
    t, vol = sink.series("bubbles", "volume")
    assert np.all(np.isfinite(vol)) and t[-1] >= case.time.t_end - 1e-9
    R = (3.0 * vol[:, -1] / (4.0 * np.pi)) ** (1.0 / 3.0)
    _, extrema = solve(scene, np.array([0.0, 3.5e-3]))
    t_max, r_max = next((e[0], e[3]) for e in extrema if e[2] == "max")
    t_min = next(e[0] for e in extrema if e[2] == "min")
    k = int(np.argmax(R))
    after = t > t[k]
    t_col = t[after][int(np.argmin(R[after]))]
    areas = np.concatenate([s["area"][s["bubble"] >= 0] for _, s in sink.snapshots]) / dx**2
    vas = case.numerics.vas
    inside = float(np.mean((areas >= vas.alpha_merge) & (areas < vas.alpha_split)))
    measured = {"R_max": R[k] / r_max - 1.0, "t_Rmax": t[k] / t_max - 1.0, "t_collapse": t_col / t_min - 1.0,
                "inside_band": inside}
    assert (abs(measured["R_max"]) < 0.05 and abs(measured["t_Rmax"]) < 0.05
            and abs(measured["t_collapse"]) < 0.10 and inside >= 0.95), measured
