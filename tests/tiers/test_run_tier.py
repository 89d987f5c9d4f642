"""The fast tiers end to end: ``solver.run`` on library cases with ``model`` = "empirical" or
"ode", into a MemorySink and into the store (read back with the same readers as SPH runs)."""

import json

import numpy as np
import pytest

import cases
import solver
import store
from solver.eos import charge_radius
from solver.sink import BUBBLE_VARIABLES, MemorySink
from solver.tiers import bubble_ode, empirical

SHOCK = "shock-tnt-8.3kg"


def run(name, model, overrides=None, **kwargs):
    case = cases.load(name, {"model": model, **(overrides or {})})
    sink = MemorySink()
    return case, sink, solver.run(solver.build(case), sink, **kwargs)


def test_empirical_shock_history():
    # t_end 2 ms: the fit's history ends at arrival (0.6 ms) + 5 theta (0.72 ms), after the
    # library case's 1 ms.
    case, sink, summary = run(SHOCK, "empirical", {"time.t_end": 2e-3})
    assert summary["status"] == sink.status == "successful"
    t, p = sink.series("gauges", "pressure")
    assert t.size == round(case.time.t_end / case.output.gauge_dt) + 1 and t[0] == 0.0
    assert np.all(np.diff(t) > 0)
    entry = sink.layout["attrs"]["shock"][0]
    fit = entry["zamyshlyaev_yakovlev"]
    t_a = entry["arrival_time"]
    assert t_a == pytest.approx(empirical.arrival_time(8.3, 1.0))
    assert entry["arrival_time_acoustic"] == pytest.approx((1.0 - charge_radius(8.3)) / case.water.c0)
    ambient = case.environment.p_atm  # depth 0, no gravity
    assert np.all(p[t < t_a, 0] == ambient)
    # The sampled peak is the fit's peak decayed by at most one sampling interval.
    peak = summary["gauges"]["R1m"]
    assert fit["peak_pressure"] * np.exp(-case.output.gauge_dt / fit["decay_time"]) <= peak["peak"] - ambient <= fit["peak_pressure"]
    assert t_a <= peak["time"] < t_a + case.output.gauge_dt
    # Impulse of the written history, to the fit's end at 5 theta, is the fit's (trapezoid error).
    window = (t >= t_a) & (t <= t_a + 5 * fit["decay_time"])
    assert np.trapezoid(p[window, 0] - ambient, t[window]) == pytest.approx(fit["impulse"], rel=0.01)
    assert sink.layout["attrs"]["shock_factors"][0]["shock_factor"] == pytest.approx(np.sqrt(8.3))
    assert any("Cole" in w for w in sink.layout["attrs"]["warnings"])  # R/R0 = 9.4 < 10


def test_empirical_gauges_inside_the_charge_and_far_away():
    _, sink, summary = run(SHOCK, "empirical", {
        "gauges": [{"name": "in", "r": 0.05, "z": 0.0}, {"name": "far", "r": 5.0, "z": 4.0}],
        "environment": {"depth": 10.0, "gravity": True},
    })
    t, p = sink.series("gauges", "pressure")
    assert np.all(np.isnan(p[:, 0])) and summary["gauges"]["in"]["peak"] is None
    case = cases.load(SHOCK, {"environment": {"depth": 10.0, "gravity": True}})
    assert p[0, 1] == pytest.approx(case.environment.p_atm + 1000.0 * 9.81 * (10.0 - 4.0))
    warnings = sink.layout["attrs"]["warnings"]
    assert any(w.startswith("gauge in lies inside charge") for w in warnings)
    bubble = sink.layout["attrs"]["bubble_fits"][0]
    assert bubble["period"] == pytest.approx(empirical.bubble_period(8.3, 10.0))


def test_ode_single_bubble_rows():
    case, sink, summary = run("bubble-single", "ode")
    assert summary["status"] == "successful" and summary["t"] == pytest.approx(case.time.t_end)
    assert sink.layout["bubbles"] == ["bubble"]
    t, V = sink.series("bubbles", "volume")
    assert V.shape == (t.size, 2) and np.all(V[:, 1] == V[:, 0])
    _, p_max = sink.series("bubbles", "pressure_max")
    _, p_mean = sink.series("bubbles", "pressure_mean")
    np.testing.assert_allclose(p_max, p_mean, rtol=1e-14)
    assert np.all(sink.series("bubbles", "n_particles")[1] == 0)
    info = sink.layout["attrs"]["bubble_ode"][0]
    # The case file's numbers (benchmarks/tiers_bubble_design.txt): R_max 15.0 mm near 1.46 ms.
    assert info["max_radius"] == pytest.approx(0.015, rel=0.002)
    assert info["max_time"] == pytest.approx(1.46e-3, rel=0.01)
    assert V[:, 0].max() == pytest.approx(4 / 3 * np.pi * info["max_radius"] ** 3, rel=1e-3)
    assert sink.layout["attrs"]["warnings"] == []


def test_ode_pair_total_and_overlap_warning():
    _, sink, _ = run("bubble-pair-g1.66", "ode")
    assert sink.layout["bubbles"] == ["lower", "upper"]
    _, V = sink.series("bubbles", "volume")
    np.testing.assert_allclose(V[:, 2], V[:, 0] + V[:, 1])
    _, zc = sink.series("bubbles", "centroid_z")
    assert np.all(np.abs(zc[:, 2]) < 1e-3)  # near-symmetric pair about z = 0
    assert any("overlap" in w for w in sink.layout["attrs"]["warnings"])  # d = 1.66 R_max < 2 R_max
    _, sink, _ = run("bubble-pair-g3.01", "ode")
    assert sink.layout["attrs"]["warnings"] == []


def test_stop_keeps_rows():
    calls = []
    _, sink, summary = run("bubble-single", "ode", progress=lambda f, t, info: calls.append((f, t, info)),
                           should_stop=lambda: len(calls) >= 2)
    assert summary["status"] == sink.status == "dismissed" and "stopped" in sink.message
    t, _ = sink.series("gauges", "pressure")
    assert t[-1] == pytest.approx(calls[-1][1]) and t[-1] < 4e-3
    assert set(calls[0][2]) >= {"step", "dt", "n_particles", "wall_time"}


def test_empirical_stop_keeps_rows():
    _, sink, summary = run(SHOCK, "empirical", {"time.t_end": 2e-3}, should_stop=lambda: True)
    assert summary["status"] == sink.status == "dismissed"
    t, _ = sink.series("gauges", "pressure")
    assert 0 < t.size < 2001 and t[-1] == pytest.approx(summary["t"])


def test_integrator_failure_is_a_solver_error(monkeypatch):
    original = bubble_ode.march

    def failing(*args, **kwargs):
        for k, item in enumerate(original(*args, **kwargs)):
            if k == 1:
                raise bubble_ode.OdeFailure("step size underflow (test)")
            yield item

    monkeypatch.setattr(bubble_ode, "march", failing)
    case = cases.load("bubble-single", {"model": "ode"})
    sink = MemorySink()
    with pytest.raises(solver.SolverError, match="underflow"):
        solver.run(solver.build(case), sink)
    assert sink.status == "failed"
    assert sink.series("gauges", "pressure")[0].size > 0  # what was computed is kept


def test_tier_needs_its_scene():
    with pytest.raises(cases.CaseError) as err:
        run("bubble-single", "empirical")
    assert err.value.errors[0][0] == "model"
    with pytest.raises(cases.CaseError):
        run(SHOCK, "ode")


@pytest.mark.parametrize("name,model", [(SHOCK, "empirical"), ("bubble-pair-g3.01", "ode")])
def test_results_open_with_the_store_readers(tmp_path, name, model):
    case = cases.load(name, {"model": model})
    summary = solver.run(solver.build(case), store.RunWriter(tmp_path / "run"))
    result = store.open_run(tmp_path / "run")
    assert result.attrs["status"] == "successful" and result.attrs["model"] == model
    gauges = result.gauges
    assert list(gauges["gauge"].values) == [g.name for g in case.gauges]
    assert gauges["pressure"].attrs["units"] == "Pa"
    peak = summary["gauges"][case.gauges[0].name]["peak"]
    assert float(gauges["pressure"].max()) == pytest.approx(peak)
    bubbles = result.bubbles
    assert set(BUBBLE_VARIABLES) <= set(bubbles.data_vars)
    assert list(bubbles["bubble"].values)[-1] == "total"
    if model == "ode":
        assert bubbles.sizes["time"] == gauges.sizes["time"]
        assert json.loads(json.dumps(result.attrs["bubble_ode"]))[0]["bubble"] == "lower"
    else:
        assert result.attrs["shock_factors"][0]["gauge"] == "R1m"
