"""The cost and error model of a case before it runs (solver.cost, solver.accuracy)."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

import cases
from solver import MemorySink, accuracy, cost, ladders, run
from solver.build import build

BENCHMARKS = Path(__file__).parents[2] / "benchmarks"


@pytest.mark.parametrize("name, overrides", [
    # the library charge at 4 per radius on the auto domain: the products' phase and the front
    ("shock-tnt-8.3kg", {"resolution.particles_per_radius": 4, "domain.size": "auto", "time.t_end": 1.0e-4}),
    # the library bubble, coarse, in its far-field sphere: gas and Tait water at the wall
    ("bubble-single", {"resolution.dx": 1.5e-3, "resolution.h_factor": 2.0, "environment.gravity": False,
                       "domain.shape": "sphere", "domain.radius": 0.06, "domain.mirror_z": 0.0,
                       "time.t_end": 1.0e-4, "gauges.0.r": 0.03, "output.gauge_dt": 1e-5}),
])
def test_estimated_steps_within_1_5x_of_a_real_run(name, overrides):
    """Issue 13's acceptance for the cost model: the step count of the time-step rule applied to
    the fast tier's states, against the steps the SPH run takes."""
    case = cases.load(name, overrides)
    estimated = cost.stepping(build(case))[0]
    taken = run(build(case), MemorySink())["steps"]
    assert 1 / 1.5 < estimated / taken < 1.5, (estimated, taken)


def test_step_cost_is_measured_once_per_process(sph_compiled):
    first = cost.step_cost("shock", "rk4", False)  # the serial twins: what sph_compiled's short run compiles
    assert first[0] >= 0 and first[1] > 0 and cost.step_cost("shock", "rk4", False) == first


def _convergence_rows(config: str) -> dict[int, dict[str, list[float]]]:
    """Per particles-per-radius, each error column of one config's table in
    benchmarks/shock_convergence.txt over its gauges (NaN dropped)."""
    text = (BENCHMARKS / "shock_convergence.txt").read_text()
    block = text.split(f"\n{config}: {{", 1)[1].split("\n\n", 1)[0]
    out, ppr = {}, None
    for line in block.splitlines():
        m = re.match(r"\s+(\d+)\s+\d+\s+\d+\s+[\d.]+\s+(eq1.*)", line) or re.match(r"\s+()(ax1.*|d45.*|eq2.*)", line)
        if not m:
            continue
        ppr = int(m.group(1)) if m.group(1) else ppr
        values = [float(v) for v in m.group(2).split()[1:5]]
        for q, v in zip(("peak_pressure", "arrival_time", "decay_time", "impulse"), values):
            if not math.isnan(v):
                out.setdefault(ppr, {}).setdefault(q, []).append(v)
    return out


@pytest.mark.parametrize("config, ladder", [("riemann", "sph-shock"), ("riemann-pc", "sph-shock-pc"),
                                            ("riemann-remap", "sph-shock-remap")])
def test_shock_bands_are_the_committed_benchmark(config, ladder):
    """The bands are the range over the gauges of benchmarks/shock_convergence.txt: when the
    benchmark is rerun with other numbers, this fails until the table follows."""
    measured = _convergence_rows(config)
    table = ladders.LADDERS[ladder].levels
    assert set(table) == set(measured)
    for ppr, quantities in measured.items():
        for q, values in quantities.items():
            assert table[ppr][q] == pytest.approx((min(values), max(values)), abs=0.006), (ppr, q)


def _shock(**overrides):
    return cases.load("shock-tnt-8.3kg", {"domain.size": "auto", "time.integrator": "rk4", **overrides})


def test_a_band_is_measured_interpolated_extrapolated_or_not_measured():
    measured = accuracy.band(_shock(**{"resolution.particles_per_radius": 10}))["quantities"]["peak_pressure"]
    assert (measured["low"], measured["high"], measured["how"]) == (-32.05, -30.06, "measured")
    between = accuracy.band(_shock(**{"resolution.particles_per_radius": 14}))["quantities"]["peak_pressure"]
    assert -32.05 < between["low"] < -21.03 and "interpolated" in between["how"]
    finer = accuracy.band(_shock(**{"resolution.particles_per_radius": 40}))["quantities"]
    assert -21.03 < finer["peak_pressure"]["low"] < finer["peak_pressure"]["high"] < -10.0
    assert "extrapolated" in finer["peak_pressure"]["how"] and "order" in finer["peak_pressure"]["how"]
    # the arrival error does not shrink from 10 to 20 per radius: no order, no extrapolation
    assert finer["arrival_time"]["low"] is None and "not measured" in finer["arrival_time"]["how"]
    coarse = accuracy.band(_shock(**{"resolution.particles_per_radius": 3}))["quantities"]["peak_pressure"]
    assert coarse["low"] is None and "not measured" in coarse["how"]


def test_a_band_says_how_the_case_differs_from_the_measured_scene():
    near = accuracy.band(_shock(**{"gauges.0.r": 0.3}))
    assert any("gauge 'R1m'" in n for n in near["notes"])
    other = accuracy.band(_shock(**{"numerics.viscosity": "delta"}))
    assert other["quantities"] == {} and "numerics.viscosity" in other["notes"][0]
    # the ODE's band is computed on the scene (tests/service/test_select.py); its notes say what
    # the tier leaves out of this case: the domain, and under gravity the collapse's R_min
    ode = accuracy.band(cases.load("bubble-single", {"model": "ode"}))
    assert ode["quantities"]["min_radius"]["low"] is None and ode["quantities"]["collapse_time"]["how"] == "computed"
    assert any("free water" in n for n in ode["notes"]) and any("gravity" in n for n in ode["notes"])


def test_one_d_wall_time_follows_the_committed_ladder():
    """cost.one_d_wall_time, scaled from the finest level of benchmarks/spherical_reference.txt,
    against that file's wall times of the levels from 200 cells per radius (below, a run's fixed
    cost, not the N^2 of its cells and steps, sets the time)."""
    text = (BENCHMARKS / "spherical_reference.txt").read_text().split("gauge R2m")[0]
    rows = [line.split() for line in text.splitlines() if re.match(r"\s+\d+\s+[\d.]+\s+[\d.]+", line)]
    walls = {float(r[0]): float(r[-1]) for r in rows}
    assert min(walls) <= 200 and max(walls) == cost.ONE_D_REFERENCE["cells_per_radius"]
    for n, wall in walls.items():
        if n >= 200:
            estimated = cost.one_d_wall_time(8.3, n, 2.1e-3)
            assert 1 / 1.5 < estimated / wall < 1.5, (n, estimated, wall)


def test_the_bubble_lattice_volume_is_cheap_and_tends_to_the_sphere():
    """solver.build.bubble_volume_ratios costs one operation per lattice row and bisection step,
    so a tiny dx is cheap; at R0/dx = 3060 the boundary shell of cells is 3 dx/R0 = 1e-3 of the
    volume and the cut cells' errors average out, so the lattice holds the sphere's volume well within 1e-4;
    a band at an unmeasured spacing does not ask for it."""
    from solver.build import bubble_volume_ratios

    fine = cases.load("bubble-single", {"resolution.dx": 1.0e-6})
    assert abs(bubble_volume_ratios(fine, 1.0e-6)[0] - 1.0) < 1.0e-4
    band = accuracy.band(cases.load("bubble-single", {"resolution.dx": 1.0e-7}))
    assert all(q["low"] is None for q in band["quantities"].values())


def test_a_bubble_in_physical_water_gets_the_band_measured_in_physical_water():
    """The SPH bubble band is the ladder of the case's water law: Mie-Grueneisen rows for a case in
    Mie-Grueneisen water (no note that its water differs), the Tait rows otherwise."""
    over = {"resolution.dx": 1.0e-3, "domain.shape": "sphere", "domain.radius": 0.06, "domain.mirror_z": 0.0,
            "environment.gravity": False}
    mg = accuracy.band(cases.load("bubble-single", {**over, "water.eos": "mie-gruneisen"}))
    tait = accuracy.band(cases.load("bubble-single", over))
    assert "sphere-4-mg-sw0.005" in mg["source"] and "sphere-4-tait-sw0.005" in tait["source"]
    assert not any("water" in n and "measured in" in n for n in mg["notes"] + tait["notes"]), (mg["notes"], tait["notes"])
    from solver.build import bubble_volume_ratios

    d = bubble_volume_ratios(cases.load("bubble-single", over), 1.0e-3)[0] ** (1.0 / 3.0) - 1.0
    for band, ladder in ((mg, "sph-bubble-mg"), (tait, "sph-bubble")):
        measured = ladders.LADDERS[ladder].levels[3.06]["min_radius"][0]  # carried to the lattice's bubble
        assert math.isclose(band["quantities"]["min_radius"]["low"], 100.0 * ((1 + measured / 100.0) * (1 + d) - 1))


def test_the_particles_that_vas_adds_to_the_expanding_products_are_counted():
    """The library charge at 5 per radius to 0.2 ms: its products split once, as their area passes
    alpha_split times the start's, adding a few per cent to the fluid particles. The estimated
    fluid particles of a mean step (solver.cost.stepping) against the run's: the particles VAS
    adds within half of the run's (the 1-D tier's products radius times the split), the mean
    within 3 % (where the start's count alone would already be within 3 %, the added ones are
    what the first check is for)."""
    from solver.step import Stepper

    case = cases.load("shock-tnt-8.3kg", {"resolution.particles_per_radius": 5, "domain.size": "auto",
                                          "time.t_end": 2.0e-4})
    model = build(case)
    n0 = model.parts.n
    _, particles = cost.stepping(model)
    stepper, counts = Stepper(model), []
    while model.t < case.time.t_end * (1.0 - 1e-12):
        stepper.step(case.time.t_end - model.t)
        counts.append(model.parts.n)
    added = np.mean(counts) - n0
    assert added > 20 and 0.5 < (particles - n0) / added < 1.5, (particles - n0, added)
    assert abs(particles / np.mean(counts) - 1.0) < 0.03
