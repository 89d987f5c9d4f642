"""An accuracy target that picks the model (service/select.py): the cheapest candidate whose
committed error band (solver/accuracy.py) meets every target, the free-field tiers only where the
scene is one, a clear refusal where nothing meets it, and the pick in the results' attributes
over HTTP."""

import pytest
from fastapi.testclient import TestClient

import cases
import store
from cases.schema import SPH_MAX_PER_RADIUS
from service import select
from service.app import create_app
from service.checks import assess
from service.settings import Settings
from service.worker import work
from solver import accuracy, ladders
from solver.build import bubble_volume_ratios, spacing

pytestmark = pytest.mark.filterwarnings("ignore:Using `httpx` with `starlette.testclient`")
# The library charge in a closed 0.8 m x 0.8 m tank, the gauge at 0.6 m: the walls lie nearer to
# the charge than the gauge, so neither the 1-D tier nor the fits stand for it.
WALLED = {"domain.r_max": 0.8, "domain.z_min": -0.4, "domain.z_max": 0.4, "gauges.0.r": 0.6}


def _pick(name="shock-tnt-8.3kg", **overrides):
    return select.resolve(cases.load(name, overrides))


def _worst(band: dict, q: str) -> float:
    e = band["quantities"][q]
    return max(abs(e["low"]), abs(e["high"]))


def test_the_targets_are_the_error_model_s_quantities():
    from cases.schema import BUBBLE_TARGETS, SHOCK_TARGETS, Accuracy

    assert list(Accuracy.model_fields) == [*SHOCK_TARGETS, *BUBBLE_TARGETS]
    assert set(SHOCK_TARGETS) == set(ladders.LADDERS["sph-shock"].levels[5])
    assert set(BUBBLE_TARGETS) == set(next(iter(ladders.LADDERS["sph-bubble"].levels.values())))


def test_a_target_is_validated_naming_the_field_and_its_range():
    def errors(overrides, name="shock-tnt-8.3kg"):
        with pytest.raises(cases.CaseError) as exc:
            cases.load(name, overrides)
        return exc.value.errors

    [(field, message)] = errors({"accuracy.peak_pressure": 5})
    assert field == "accuracy.peak_pressure" and "0.001 to 1" in message
    assert errors({"accuracy.min_radius": 0.05})[0][0] == "accuracy.min_radius"  # a bubble quantity, no bubble
    assert errors({"accuracy.peak_time": 0.05})[0] == ("accuracy.peak_time", "unknown key")
    # a target and a model (or spacing) of its own are exclusive: in one request ...
    assert errors({"accuracy.peak_pressure": 0.05, "model": "1d"})[0][0] == "accuracy.peak_pressure"
    # ... and in a case's own data (a library case's spacing is dropped by the target's override)
    data = cases.read("shock-tnt-8.3kg") | {"accuracy": {"peak_pressure": 0.05}}
    with pytest.raises(cases.CaseError) as exc:
        cases.load_dict(data)
    assert exc.value.errors[0][0] == "accuracy" and "resolution.particles_per_radius" in exc.value.errors[0][1]
    picked = cases.load("shock-tnt-8.3kg", {"accuracy.peak_pressure": 0.05})
    assert picked.model == "auto" and picked.resolution.particles_per_radius is None
    assert cases.load_dict(picked.model_dump(mode="json")) == picked  # as the job table stores it
    # a spacing set on it drops the target again, and the model it was to pick
    again = cases.load_dict(picked.model_dump(mode="json"), {"resolution.particles_per_radius": 5})
    assert (again.model, again.accuracy) == ("sph", None)


def test_the_cheapest_candidate_that_meets_the_band_is_picked():
    """Impulse within 5 %: the plain SPH meets it at 20 per radius, the remapped SPH at 10 (the
    committed bands), and the remap costs less, fewer particles and steps."""
    target = {"accuracy.impulse": 0.05, "domain.size": "auto"}
    chosen, record = _pick(**target)
    assert (chosen.model, record["remap"], record["resolution"]) == ("sph", True, 10)
    assert chosen.initial.remap is not None and chosen.accuracy is None
    e = record["band"]["impulse"]
    assert (e["low"], e["high"]) == ladders.LADDERS["sph-shock-remap"].levels[10]["impulse"]
    assert _worst(accuracy.band(chosen), "impulse") <= 5.0
    # the coarsest meeting level of its ladder: the one below misses
    ladder = select.ladder(ladders.LADDERS["sph-shock-remap"].levels, SPH_MAX_PER_RADIUS)
    below = select.candidate(cases.load("shock-tnt-8.3kg", target), "sph", "remap", ladder[ladder.index(10) - 1])
    assert _worst(accuracy.band(below), "impulse") > 5.0
    plain = next(r for r in record["rejected"] if r["candidate"].startswith("sph at "))
    assert plain["candidate"] == "sph at 20 particles per charge radius" and "costs about" in plain["reason"]
    assert float(plain["reason"].split("costs about ")[1].split(" s")[0]) > record["cost_s"]


def test_a_shock_target_only_the_1d_tier_meets_picks_it_in_free_field_only():
    """Peak within 2 %: the fits (-3.8 to +4.4 %) and the SPH (no better than -5.2 % at 200 per
    radius, extrapolated) miss it; the 1-D tier meets it between 200 and 400 cells per radius."""
    assert max(map(abs, ladders.EMPIRICAL["peak_pressure"])) > 2.0
    chosen, record = _pick(**{"accuracy.peak_pressure": 0.02})
    assert chosen.model == "1d" and record["model"] == "1d"
    n = record["resolution"]
    assert 200 < n < 400 and _worst(accuracy.band(chosen), "peak_pressure") <= 2.0
    ladder = select.ladder(ladders.LADDERS["1d"].levels, select.ONE_D_MAX_PER_RADIUS)
    coarser = cases.load("shock-tnt-8.3kg", {"model": "1d", "resolution.particles_per_radius": ladder[ladder.index(n) - 1]})
    assert _worst(accuracy.band(coarser), "peak_pressure") > 2.0
    # walls nearer than the gauge: the 1-D tier (and the fits) are refused, and nothing else meets 2 %
    with pytest.raises(cases.CaseError) as exc:
        _pick(**WALLED, **{"accuracy.peak_pressure": 0.02})
    [(field, message)] = exc.value.errors
    assert field == "accuracy.peak_pressure" and "+-2 %" in message and "sph at 200" in message
    # a looser target there picks the SPH, and says why not the 1-D tier
    chosen, record = _pick(**WALLED, **{"accuracy.peak_pressure": 0.25})
    assert chosen.model == "sph" and _worst(accuracy.band(chosen), "peak_pressure") <= 25.0
    reasons = {r["candidate"]: r["reason"] for r in record["rejected"]}
    assert "not a free field" in reasons["1d"] and "domain.z_max" in reasons["1d"] and "not a free field" in reasons["empirical"]


def test_a_target_nothing_meets_is_refused_naming_the_quantity_and_the_best_band():
    with pytest.raises(cases.CaseError) as exc:
        _pick(**{"accuracy.peak_pressure": 0.002})
    [(field, message)] = exc.value.errors
    finest = accuracy.band(cases.load("shock-tnt-8.3kg", {"model": "1d", "resolution.particles_per_radius": 5000}))
    assert field == "accuracy.peak_pressure" and "+-0.2 %" in message and "1d at 5000 cells" in message
    assert _worst(finest, "peak_pressure") > 0.2  # the committed ladder extrapolated to the schema's finest
    with pytest.raises(cases.CaseError) as exc:  # gravity makes the ODE's collapse unbanded; the SPH's is +18-19 %
        _pick("bubble-single", **{"accuracy.min_radius": 0.01})
    assert exc.value.errors[0][0] == "accuracy.min_radius"


def test_a_bubble_target_picks_the_ode_where_its_band_holds_and_the_measured_sph_where_not():
    chosen, record = _pick("bubble-single", **{"accuracy.collapse_time": 0.035})
    assert chosen.model == "ode" and 0.0 < -record["band"]["collapse_time"]["low"] < 1.0  # Keller-Miksis against Gilmore
    # bubble-single's gravity (zeta 1.3e-3) leaves the ODE's R_min unbanded: the SPH's measured band
    # (carried to this case's lattice bubble volume) picks its coarsest level where that band meets the
    # target, and a finer one where the target lies just inside the coarsest's worst error
    level = next(iter(ladders.LADDERS["sph-bubble"].levels))
    coarsest = _worst(accuracy.band(cases.load("bubble-single", {"resolution.particles_per_radius": level})), "min_radius")
    _, record_finer = _pick("bubble-single", **{"accuracy.min_radius": (coarsest - 0.2) / 100})
    assert record_finer["resolution"] > level
    chosen, record = _pick("bubble-single", **{"accuracy.min_radius": (coarsest + 0.2) / 100})
    assert (chosen.model, record["resolution"]) == ("sph", pytest.approx(level))
    offset = bubble_volume_ratios(chosen, spacing(chosen))[0] ** (1 / 3)
    measured = ladders.LADDERS["sph-bubble"].levels[level]["min_radius"][0]
    assert record["band"]["min_radius"]["low"] == pytest.approx(100 * ((1 + measured / 100) * offset - 1))
    assert "not spherical" in next(r["reason"] for r in record["rejected"] if r["candidate"] == "ode")


def test_the_ode_band_is_the_spread_of_the_compressible_equations_on_the_case_s_own_scene():
    """Computed, not looked up: it grows with the bubble's strength (the wall Mach number), and
    gives nothing for several bubbles or a strongly anisotropic collapse."""
    def spread(pressure, **env):
        data = {"name": "own", "model": "ode", "time": {"t_end": 1.0}, "environment": {"depth": 50.0, **env},
                "bubbles": [{"radius": 0.05, "pressure": pressure}]}
        return accuracy.band(cases.load_dict(data))["quantities"]

    weak, strong = spread(2e7)["min_radius"], spread(2e8)["min_radius"]
    assert 0.0 < strong["high"] and strong["high"] > 3.0 * weak["high"] and strong["low"] == -strong["high"]
    shallow_and_heavy = spread(2e8, gravity=True, g=90.0, depth=1.0)  # zeta = rho g R_max / p_inf above 0.1
    assert all(q["low"] is None for q in shallow_and_heavy.values())
    pair = accuracy.band(cases.load("bubble-pair-g1.66", {"model": "ode"}))
    assert pair["quantities"] == {} and "several bubbles" in pair["notes"][0]


def test_over_http_the_pick_is_estimated_refused_or_run_into_the_results_attributes(tmp_path):
    settings = Settings(data=tmp_path)
    body = {"case": "shock-tnt-8.3kg", "set": {"accuracy.peak_pressure": 0.05}}
    with TestClient(create_app(settings, estimator=assess)) as api:
        estimate = api.post("/estimate", json=body).json()["estimate"]
        assert estimate["selection"]["model"] == "empirical" and estimate["error"]["model"] == "empirical"
        # refused before anything is queued, naming the field as the request gave it
        refused = api.post("/runs", json={"case": "shock-tnt-8.3kg", "set": {"accuracy.peak_pressure": 0.002}})
        assert refused.status_code == 422 and refused.json()["errors"][0]["field"] == "set.accuracy.peak_pressure"
        assert api.get("/runs").json()["runs"] == []
        # the same field in an inline case
        case = {k: v for k, v in cases.read("shock-tnt-8.3kg").items() if k != "resolution"}
        response = api.post("/runs", json={"case": case | {"accuracy": {"peak_pressure": 0.05}}})
        assert response.status_code == 201, response.text
        job = response.json()
        assert job["estimate"]["selection"]["model"] == "empirical"
        work(settings, once=True)
        assert api.get(f"/runs/{job['id']}").json()["status"] == "successful"
        metadata = api.get(f"/runs/{job['id']}/gauges").json()["metadata"]
    attrs = store.open_run(settings.run_dir(job["id"])).attrs
    assert attrs["selection"]["model"] == "empirical" and "cheapest" in attrs["selection"]["reason"]
    assert attrs["model"] == "empirical" and metadata["selection"]["model"] == "empirical"


def test_a_real_server_runs_a_target_and_its_downloads_name_the_pick(shared_server):
    """``axisph serve`` with its estimator helper and worker processes: the worker picks again,
    as the submission did, and the CSV's provenance lines carry the pick."""
    client = shared_server.client
    job = client.post("/runs", json={"case": "shock-tnt-8.3kg", "set": {"accuracy.peak_pressure": 0.05}}).json()
    assert job["model"] == "auto" and job["estimate"]["selection"]["model"] == "empirical"
    assert shared_server.wait(job["id"])["status"] == "successful"
    assert client.get(f"/runs/{job['id']}/gauges").json()["metadata"]["selection"]["model"] == "empirical"
    line = next(x for x in client.get(f"/runs/{job['id']}/gauges", params={"format": "csv"}).text.splitlines()
                if x.startswith("# selection:"))
    assert '"model":"empirical"' in line


def test_a_scene_written_from_scratch_gets_the_numerics_its_band_was_measured_with():
    """The stage defaults (cases/schema.py STAGE_DEFAULTS) are the numerics the ladders ran with: a
    case that gives none gets the measured band, not the note that the band holds for the library's
    numerics only; a case's own value wins, key by key, and then the band says it differs."""
    shock = {"name": "own-charge", "time": {"t_end": 3e-4}, "charges": [{"mass": 1.0}],
             "gauges": [{"name": "g", "r": 0.6, "z": 0.0}]}  # 1 kg: R0 = 53 mm, the gauge at 11 R0
    band = accuracy.band(cases.load_dict(shock))
    assert band["quantities"] and not any("numerics only" in n for n in band["notes"])
    own = cases.load_dict(shock | {"numerics": {"viscosity": "delta"}})
    assert own.numerics.viscosity == "delta" and own.numerics.shifting is False  # the rest still the stage's
    assert any("numerics.viscosity" in n for n in accuracy.band(own)["notes"])
    bubble = {"name": "own-bubble", "time": {"t_end": 1e-3}, "domain": {"shape": "sphere", "radius": 0.05},
              "resolution": {"dx": 1e-3}, "bubbles": [{"radius": 2.5e-3, "pressure": 4e6, "density": 10.0}]}
    case = cases.load_dict(bubble)
    assert case.resolution.h_factor == 2.0 and case.numerics.alpha_switch
    assert not any("h = 2 dx" in n or "viscosity" in n for n in accuracy.band(case)["notes"])
    assert cases.load_dict(bubble | {"numerics": {"alpha": 0.04}}).numerics.alpha_min == 0.01  # alpha / 4
    assert cases.load_dict(shock).numerics != case.numerics
