"""Volume adaptive scheme (solver/vas.py, docs/method.md §9, P-10): invariants of split and merge.

Each test builds a small bubble-stage model (a gas bubble in Tait water, a few hundred particles),
changes the gas state so that particles cross the thresholds, and calls ``Stepper.adapt`` (vas.adapt
on the model's particles) directly (no time stepping). Tolerances: round-off, i.e. a few ulp of the
summed quantity (1e-13 relative), except the pressure reconstruction, which is exact for a linear field up to the accuracy of the
renormalised operator on a full lattice (1e-9 relative, its own round-off over ~20 neighbours).
"""

import numpy as np
import pytest

import cases
from cases import CaseError
from solver import build, eos, vas
from solver.step import Stepper

DX = 1.0e-3


def small_model(radius=3.06e-3, **overrides):
    """bubble-single at dx = 1 mm in a 2 cm box with a pressure-release far-field sponge: ~800
    particles, ~15-40 of them gas."""
    ov = {"resolution.dx": DX, "domain.shape": "box", "domain.sponge_velocity": False, "domain.sponge_far_field": True,
          "domain.r_max": 0.02, "domain.z_min": -0.02, "domain.z_max": 0.02,
          "domain.sponge": 0.005, "bubbles.0.radius": radius, "time.t_end": 1e-4, "gauges.0.r": 0.01}
    ov.update(overrides)
    model = build(cases.load("bubble-single", ov))
    stepper = Stepper(model)
    stepper.stage(model.parts.y)  # EOS refresh: p, c of the initial state
    return model, stepper


def gas_of(model):
    return model.parts.bubble >= 0


def totals(model):
    P = model.parts
    return np.array([P.m.sum(), np.sum(P.m * P.uz), np.sum(P.m * P.ur), np.sum(P.m * P.e), np.sum(P.m * P.z)])


def scale_gas_density(model, factor):
    """Expand (factor < 1) or compress (factor > 1) the gas: areas scale by 1/factor."""
    P = model.parts
    P.y[4, gas_of(model)] *= factor


def test_mass_and_momentum_exact_through_many_splits_and_merges():
    model, stepper = small_model(radius=5e-3)
    rng = np.random.default_rng(7)
    P = model.parts
    P.y[2] = rng.normal(0.0, 5.0, P.n)
    P.y[3] = rng.normal(0.0, 5.0, P.n)
    P.y[5, gas_of(model)] = rng.uniform(1e4, 1e5, gas_of(model).sum())
    ref = totals(model)
    scale = np.array([P.m.sum(), np.sum(P.m * np.abs(P.uz)), np.sum(P.m * np.abs(P.ur)), np.sum(P.m * P.e),
                      np.sum(P.m * np.abs(P.z))])
    n_gas0 = gas_of(model).sum()
    seen_split = seen_merge = 0
    # expand the gas 8x in area (two split generations), then compress it back 12x
    for factor in [0.7] * 6 + [1.5] * 7:
        scale_gas_density(model, factor)
        s, m = stepper.adapt()
        seen_split += s
        seen_merge += m
        dev = np.abs(totals(model) - ref) / scale
        assert np.all(dev < 1e-13), f"after factor {factor}: relative change of (mass, sum m uz, sum m ur, sum m e, sum m z) {dev}"
        P = model.parts
        assert np.all(P.r > 0.0)
        assert np.all(np.isfinite(P.y)) and np.all(np.isfinite(P.p)) and np.all(P.m > 0.0)
    assert seen_split > 2 * n_gas0 and seen_merge > n_gas0, (seen_split, seen_merge, n_gas0)
    assert model.counters["n_split"] == seen_split and model.counters["n_merge"] == seen_merge


def test_nothing_to_adapt_builds_no_stage():
    """With every gas particle inside the band, vas.adapt returns the particles themselves and
    never asks for a stage (the neighbour lists stay valid)."""
    model, stepper = small_model()

    def no_stage(y):
        raise AssertionError("stage built with nothing to split or merge")

    parts, counts = vas.adapt(model.parts, no_stage, stepper.vas)
    assert parts is model.parts and counts == (0, 0)


def test_daughters_never_at_or_below_the_axis():
    """A large gas particle next to the axis (r_m < sqrt(V_m)/4): the inner daughters go to
    r_m/2, the masses still sum to m_m."""
    model, stepper = small_model()
    P = model.parts
    gas = np.flatnonzero(gas_of(model))
    i = gas[np.argmin(P.r[gas])]  # first column, r = dx/2
    P.m[i] *= 6.0  # area 6 V0: sqrt(V)/4 = 0.61 dx > r = 0.5 dx
    m_i, r_i = P.m[i], P.r[i]
    s, _ = stepper.adapt()
    assert s >= 1
    Q = model.parts
    d = Q.take(np.arange(Q.n - 4 * s, Q.n))  # daughters are appended last, four per mother
    assert np.all(Q.r > 0.0)
    quad = [q for q in range(0, d.n, 4) if abs(d.m[q:q + 4].sum() - m_i) < 1e-13 * m_i]
    assert quad, "the mother's four daughters were not found"
    q = quad[0]
    assert np.isclose(d.r[q:q + 4].min(), 0.5 * r_i, rtol=1e-12)


def test_no_cycling_daughters_and_merged_particles_inside_the_band():
    """Right after a split, and right after a merge, a second pass on the unchanged state does
    nothing: the daughters lie above alpha_merge V0, the merged particles below alpha_split V0."""
    model, stepper = small_model(radius=5e-3)
    vas_cfg = model.case.numerics.vas
    v0 = DX * DX
    scale_gas_density(model, 0.6)  # areas ~1.67 V0: every gas particle splits
    s, m = stepper.adapt()
    assert s > 0
    area = model.parts.area[gas_of(model)]
    assert area.min() >= vas_cfg.alpha_merge * v0 and area.max() < vas_cfg.alpha_split * v0
    assert stepper.adapt() == (0, 0)
    scale_gas_density(model, 1.6 / 0.3)  # areas below 0.3 V0: merges
    s, m = stepper.adapt()
    assert m > 0 and s == 0
    assert model.parts.area[gas_of(model)].max() < vas_cfg.alpha_split * v0
    s2, _ = stepper.adapt()
    assert s2 == 0


def test_each_particle_in_at_most_one_merge_per_step():
    model, stepper = small_model(radius=5e-3)
    scale_gas_density(model, 4.0)  # every gas particle is a merge candidate
    P = model.parts
    n_gas = gas_of(model).sum()
    _, m = stepper.adapt()
    assert 0 < m <= n_gas // 2
    assert gas_of(model).sum() == n_gas - m
    # the pair selection itself: random preferences, every index at most once
    rng = np.random.default_rng(3)
    for _ in range(50):
        n = 40
        cand = rng.permutation(n)[:25]
        partner = rng.integers(-1, n, cand.size)
        partner[partner == cand] = -1
        pairs = vas.claim_pairs(cand, partner, n)
        flat = pairs.ravel()
        assert flat.size == np.unique(flat).size


def test_split_reconstructs_a_linear_pressure_field():
    """p_d = p_m + <grad p>^L_m . (x_d - x_m) (P-10): with a linear pressure field in the gas and
    the water around it, each daughter gets p(x_d) and rho_d = EOS^-1(p(x_d))."""
    model, stepper = small_model(radius=8e-3, **{"environment.gravity": False})
    P = model.parts
    g = np.array([2.0e6, -3.0e6])  # Pa/m: 2-3 kPa across a particle, far inside the 20 % limiter
    p0 = model.case.bubbles[0].pressure  # gas and water at the gas pressure, plus the linear part
    p_lin = p0 + g[0] * P.r + g[1] * P.z
    kinds, pars = model.mat_kind[P.mat], model.mat_par[P.mat]
    P.y[4] = np.array([eos.density(kinds[i], pars[i], p_lin[i], 0.0) for i in range(P.n)])
    gas = np.flatnonzero(gas_of(model))
    i = gas[np.argmin(np.hypot(P.r[gas] - 3.5 * DX, P.z[gas]))]  # well inside the gas, 3.5 dx off the axis
    P.m[i] *= 1.7
    s, _ = stepper.adapt()
    assert s == 1
    Q = model.parts
    rd, zd = Q.r[-4:], Q.z[-4:]
    expected = p0 + g[0] * rd + g[1] * zd
    got = Q.p[-4:]
    assert np.allclose(got, expected, rtol=1e-9, atol=0.0), (got, expected)


def test_merge_threshold_must_bracket_the_daughters():
    with pytest.raises(CaseError) as err:
        cases.load("bubble-single", {"numerics.vas.alpha_merge": 2.0 / 3.0})
    assert any("alpha_merge" in msg for _, msg in err.value.errors)


def test_no_split_within_a_quarter_spacing_of_the_axis():
    """A large gas particle at r < dx/4 waits (solver/vas.py EDGE_GAP): its daughters would stand
    less than dx/4 apart. The same particle at r = 0.3 dx splits."""
    for r, splits in ((0.2, False), (0.3, True)):
        model, stepper = small_model()
        P = model.parts
        gas = np.flatnonzero(gas_of(model))
        i = gas[np.argmin(P.r[gas])]
        P.m[i] *= 6.0
        P.y[0, i] = r * model.dx
        m_i = P.m[i]
        stepper.adapt()
        assert (m_i not in model.parts.m) == splits
