"""The bubble stage (docs/method.md §3, §8, §11; paper §3): initial state, bubble histories, and the
single-bubble cycle against Keller-Miksis.

The fast tests check the built state and the history rows exactly (round-off). The cycle tests
run the single bubble in the far-field sphere against Keller-Miksis: a coarse one in the default
run, and the one that holds issue 12's goals, marked slow.
"""

import math

import numpy as np
import pytest

import cases
from solver import MemorySink, bubbles, build, probes, run
from solver.step import Stepper
from solver.tiers import scene_of_model
from solver.tiers.bubble_ode import solve

DX = 1.5e-3


def pair_model():
    """bubble-pair-g1.66 at dx = 1.5 mm in a 6 cm box with a pressure-release far-field sponge
    (about 3000 particles)."""
    return build(cases.load("bubble-pair-g1.66", {
        "resolution.dx": DX, "domain.shape": "box", "domain.sponge_velocity": False, "domain.sponge_far_field": True,
        "domain.r_max": 0.03, "domain.z_min": -0.03, "domain.z_max": 0.03,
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


def test_bubble_history_rows_per_bubble_and_total():
    """Volume = sum 2 pi r V (P-12), max and mass-weighted mean pressure, centroid, count; the
    last column is the total over both bubbles. At t = 0 every gas particle is at p_g0 and the two
    bubbles are mirror images of each other."""
    model = pair_model()
    Stepper(model).stage(model.parts.y)
    P = model.parts
    rows = bubbles.bodies(model)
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


# The cycle: bubble-single with the z = 0 plane as a symmetry plane (gravity off: buoyancy moves a
# 15 mm bubble ~0.1 mm in one 3 ms cycle), R0 = 3.2 dx, in the far-field sphere of radius
# 4 R_max (domain.shape = "sphere"): the water beyond 60 mm is the far field of the bubble's own
# volume history (solver/farfield.py), so the domain no longer sets the answer
# (benchmarks/bubble_single.txt has 4 and 8 R_max against the sponges).
R_MAX = 0.015
CYCLE = {"resolution.dx": 1.0e-3, "resolution.h_factor": 2.0, "environment.gravity": False,
         "domain.shape": "sphere", "domain.radius": 4 * R_MAX, "domain.mirror_z": 0.0,
         "gauges": [{"name": "2Rmax", "r": 2 * R_MAX, "z": 0.0}], "time.t_end": 3.4e-3,
         "output.gauge_dt": 5e-6, "output.snapshot_times": [k * 1.0e-4 for k in range(1, 34)]}


def cycle(overrides: dict) -> dict:
    """Run the cycle; the measured first cycle (probes.first_cycle) with the collapse pressure
    peak in the gas (``p_gas``: of the largest particle pressure; ``p_gas_mean``: of the
    mass-weighted mean, the bubble pressure Keller-Miksis's uniform gas stands for), both against
    Keller-Miksis of the same initial state and the model's c, the VAS band fraction and the mass
    drift."""
    case = cases.load("bubble-single", {**CYCLE, **overrides})
    dx = case.resolution.dx
    model = build(case)
    scene = scene_of_model(model)  # Keller-Miksis of the initial state, before the run moves it
    mass0 = model.parts.m.sum()
    sink = MemorySink()
    out = run(model, sink)
    t, vol = sink.series("bubbles", "volume")
    _, pmax = sink.series("bubbles", "pressure_max")
    _, pmean = sink.series("bubbles", "pressure_mean")
    R = (3.0 * vol[:, -1] / (4.0 * np.pi)) ** (1.0 / 3.0)
    times = np.arange(0.0, 3.5e-3, 1e-6)
    block, _ = solve(scene, times)
    sph, km = probes.first_cycle(t, R), probes.first_cycle(times, block.R[:, 0])
    after = t > sph["t_max"]
    p_km = float(scene.gas_pressure(km["R_min"])[0])
    areas = np.concatenate([s["area"][s["bubble"] >= 0] for _, s in sink.snapshots]) / dx**2
    vas = case.numerics.vas
    return {"status": out["status"], "finite": bool(np.all(np.isfinite(vol))), "t_end": t[-1],
            "mass": model.parts.m.sum() / mass0 - 1.0,
            "band": float(np.mean((areas >= vas.alpha_merge) & (areas < vas.alpha_split))),
            "err": {k: sph[k] / km[k] - 1.0 for k in sph},
            "p_gas": float(np.max(pmax[after, -1])) / p_km - 1.0,
            "p_gas_mean": float(np.max(pmean[after, -1])) / p_km - 1.0}


def test_single_bubble_cycle_in_the_far_field_sphere():
    """The default run's cycle check at dx = 1 mm: stable through collapse and rebound
    (no blow-up, no NaN, mass to round-off), >= 95 % of the gas particle areas inside the VAS band
    [alpha_m, alpha_s) V0, R_max and its time within 5 % and the first collapse within 10 % of
    Keller-Miksis of the same initial state and c (issue 3's acceptance tolerances), and the
    collapse's depth: R_min within 10 % (issue 12's goal)."""
    m = cycle({})
    assert m["status"] == "successful" and m["finite"] and m["t_end"] >= CYCLE["time.t_end"] - 1e-9, m
    assert abs(m["mass"]) < 1e-12 and m["band"] >= 0.95, m
    e = m["err"]
    assert abs(e["R_max"]) < 0.05 and abs(e["t_max"]) < 0.05 and abs(e["t_min"]) < 0.10 and abs(e["R_min"]) < 0.10, m


@pytest.mark.slow
def test_single_bubble_cycle_meets_the_far_field_goals():
    """Issue 12's goals for the far-field boundary at 4 R_max (t(R_max), R_max and the first
    collapse within 2 % of Keller-Miksis of the same initial state and c) and for the collapse
    (R_min within 10 %, the gas pressure peak within 20 %), at dx = 0.8 mm (slow). The peak is
    that of the bubble's mean gas pressure: Keller-Miksis's gas is uniform, and the largest
    particle pressure is one particle's spike that jumps with the step sequence (docs/method.md
    §11)."""
    m = cycle({"resolution.dx": 0.8e-3})
    assert m["status"] == "successful" and m["finite"], m
    e = m["err"]
    assert (abs(e["R_max"]) < 0.02 and abs(e["t_max"]) < 0.02 and abs(e["t_min"]) < 0.02
            and abs(e["R_min"]) < 0.10 and abs(m["p_gas_mean"]) < 0.20), m


@pytest.mark.slow
def test_pair_runs_through_contact_and_the_first_collapse():
    """bubble-pair-g1.66 as the library ships it (dx 0.98 mm, far-field sphere, cavitating water, to
    its t_end of 4 ms): the water sheet between the bubbles thins to contact in the collapse
    (benchmarks/bubble_pair.txt, finding (b)), where its particles, carried out from the axis,
    shrink to a fraction of dx^2 (the interface distance's h floor, docs/method.md §3), and the
    merged pair rebounds through water that would tear without the cavitation cut-off (§8: it blew
    up without it). The run goes through it past a recorded rebound of the pair's total
    volume, rows finite, mass to round-off. No accuracy bound: the coupled ODE of two spherical
    bubbles is no converged reference for a pair that merges (slow)."""
    case = cases.load("bubble-pair-g1.66", {"output.gauge_dt": 5e-6})
    model = build(case)
    mass0 = model.parts.m.sum()
    sink = MemorySink()
    out = run(model, sink)
    t, vol = sink.series("bubbles", "volume")
    R = (3.0 * vol[:, -1] / (4.0 * np.pi)) ** (1.0 / 3.0)
    cyc = probes.first_cycle(t, R)
    assert out["status"] == "successful" and np.all(np.isfinite(vol)), out
    assert abs(model.parts.m.sum() / mass0 - 1.0) < 1e-12
    assert np.isfinite(cyc["t_min"]) and cyc["t_min"] < t[-1], cyc


def _recorded_volume_ratio(model):
    """The initial gas volume the bubble rows record (sum m/rho over both halves), over 4/3 pi R0^3."""
    rows = bubbles.bodies(model)
    return rows["volume"][0] / (4.0 / 3.0 * math.pi * model.case.bubbles[0].radius ** 3)


def test_the_gas_is_the_lattice_ball_nearest_the_bubbles_volume():
    """The gas starts in the cells nearest its centre (every cell nearer than its farthest gas cell
    is gas; at that distance, ties) whose volume is never further from the sphere's than that of the
    cells whose centres lie inside R, counted here on the built lattice, and nearer at some
    spacings (0.8 mm: 1.206 x before); the built model's recorded volume is the ratio it reports."""
    nearer = 0
    for dx in np.linspace(6.0e-4, 1.2e-3, 13):
        for over in ({}, {"domain.mirror_z": 0.0, "environment.gravity": False}):
            model = build(cases.load("bubble-single", {"resolution.dx": dx, **over}))
            b, p, sym = model.case.bubbles[0], model.parts, model.info["symmetry_factor"]
            v0 = 4.0 / 3.0 * math.pi * b.radius ** 3
            d = np.hypot(p.r, p.z - b.z)
            gas = p.bubble == 0
            assert d[gas].max() <= d[~gas].min() * (1.0 + 1e-9), dx
            ratio = _recorded_volume_ratio(model)
            assert math.isclose(model.info["bubble_volume_ratio"][0], ratio, rel_tol=1e-9)
            inside_r = sym * np.sum(2.0 * math.pi * p.r[d < b.radius] * dx * dx) / v0
            assert abs(ratio - 1.0) <= abs(inside_r - 1.0) + 1e-12, (dx, ratio, inside_r)
            nearer += abs(ratio - 1.0) < abs(inside_r - 1.0) - 0.01
    assert nearer >= 5


def test_the_gas_cells_do_not_depend_on_the_last_bits_of_dx():
    """Cells tied in distance are tied exactly (lattice units, the centre snapped to 1/1024 of a
    cell), and of a tie those farthest from the axis join first: spacings a few units in the last
    place apart start the same cells (the rounding-split ties before did not, docs/method.md §1),
    and the tied cells that are gas are the first of their tie by column from the outside in,
    then row."""
    from solver.build import GasCells

    for over in ({}, {"domain.mirror_z": 0.0, "environment.gravity": False}):
        for base in (1.0e-3, 8.0e-4, 7.56e-4, 6.0e-4):
            shapes = set()
            for k in range(-6, 7):
                dx = base * (1.0 + k * 2.0 ** -50)
                case = cases.load("bubble-single", {"resolution.dx": dx, **over})
                shapes.add(tuple(int(n) for n in GasCells(case, case.bubbles[0], dx).n if n))
            assert len(shapes) == 1, (base, over, shapes)
            model = build(cases.load("bubble-single", {"resolution.dx": base, **over}))
            b, p = model.case.bubbles[0], model.parts
            i = np.rint(p.r / base - 0.5)  # columns
            d2 = np.round((i + 0.5) ** 2 + (p.z - b.z) ** 2 / base**2, 6)
            gas = p.bubble == 0
            tie = d2 == d2[gas].max()
            order = np.lexsort((p.z[tie], -i[tie]))
            taken = gas[tie][order]
            assert not np.any(taken[1:] & ~taken[:-1]), (base, over)  # gas first, then water


def test_a_bubble_the_lattice_misses_is_warned():
    """Where no lattice ball holds the sphere's volume within 1 % in radius (at 2 mm, R/dx 1.5):
    a run whose equivalent radius is more than service.checks.BUBBLE_RADIUS_WARN off is warned
    (R_max and the period scale with it), naming a finer spacing that fits; a model built there
    holds the bubble within 1 % in radius."""
    from service.checks import BUBBLE_RADIUS_WARN, model_warnings

    coarse = build(cases.load("bubble-single", {"resolution.dx": 2.0e-3}))
    ratio = _recorded_volume_ratio(coarse)
    assert abs(ratio ** (1 / 3) - 1) > BUBBLE_RADIUS_WARN
    [warning] = [w for w in model_warnings(coarse) if w.startswith("bubbles.0")]
    dx = float(warning.split("resolution.dx = ")[1].split(" m")[0])
    ratio = _recorded_volume_ratio(build(cases.load("bubble-single", {"resolution.dx": dx})))
    assert 1.6e-3 <= dx < 2.0e-3 and abs(ratio ** (1 / 3) - 1) <= BUBBLE_RADIUS_WARN, (dx, ratio)
    assert not [w for w in model_warnings(build(cases.load("bubble-single", {"resolution.dx": 1.0e-3})))
                if w.startswith("bubbles.0")]


def test_several_bubbles_without_a_cavitation_cut_off_are_warned():
    """A pair's rebound tears water that has no cut-off (docs/method.md §8): a model of several
    bubbles without water.cavitation_pressure is warned, naming the field; the library pair (which
    sets it), a single bubble and the pair's ODE tier are not."""
    from service.checks import model_warnings

    def warned(name, over):
        return [w for w in model_warnings(build(cases.load(name, over)))
                if w.startswith("water.cavitation_pressure")]

    coarse = {"resolution.dx": 3.0e-3}
    assert warned("bubble-pair-g1.66", {**coarse, "water.cavitation_pressure": None})
    assert not warned("bubble-pair-g1.66", coarse)
    assert not warned("bubble-single", coarse)
    assert not warned("bubble-pair-g1.66", {"model": "ode", "water.cavitation_pressure": None})


def test_a_bubble_in_mie_grueneisen_water_with_a_cut_off_runs():
    """Cut-off water keeps its law's sound speed (solver/eos.py, ``law``): with the 1 % floor that
    the flat cut gave Mie-Grueneisen's numerical dp/drho, this run (the library bubble at 1.5 mm in
    a far-field sphere, 0.2 ms) blew up within its first tens of microseconds."""
    over = {"resolution.dx": 1.5e-3, "resolution.h_factor": 2.0, "environment.gravity": False, "time.t_end": 2.0e-4,
            "domain.mirror_z": 0.0, "domain.shape": "sphere", "domain.radius": 0.06,
            "gauges": [{"name": "g", "r": 0.03, "z": 0.0}], "water.eos": "mie-gruneisen",
            "numerics.alpha_switch": True, "numerics.alpha_min": 0.005, "water.cavitation_pressure": 2339.0}
    sink = MemorySink()
    summary = run(build(cases.load("bubble-single", over)), sink)
    assert summary["status"] == "successful", summary
    t, p = sink.series("gauges", "pressure")
    assert t[-1] >= 2.0e-4 * (1 - 1e-9) and np.all(np.isfinite(p))
