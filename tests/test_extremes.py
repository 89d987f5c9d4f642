"""Small versions of the stability map's extreme cells (benchmarks/stability_map.py, issue 13
part 4): each runs clean (successful, finite rows, mass exact, a sane step count) or is refused
before anything is queued with an error that names the field."""

import importlib.util
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from service.app import create_app
from service.checks import assess
from service.jobs import JobTable
from service.settings import Settings
from solver.eos import charge_radius

pytestmark = pytest.mark.filterwarnings("ignore:Using `httpx` with `starlette.testclient`")
_spec = importlib.util.spec_from_file_location("stability_map", Path(__file__).parents[1] / "benchmarks" / "stability_map.py")
stability_map = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(stability_map)
shock, bubble = stability_map.shock, stability_map.bubble
R0 = float(charge_radius(8.3))


@pytest.mark.parametrize("spec", [
    shock(mass=0.01, ppr=4, distance=3.0),
    shock(mass=1000.0, ppr=4, distance=3.0),
    shock(ppr=4, distance=3.0, **{"environment.depth": 12000.0}),
    shock(ppr=4, distance=3.0, **{"time.cfl": 1.0, "time.integrator": "pc"}),
    shock(ppr=4, distance=3.0, **{"resolution.h_factor": 1.0}),
    shock(ppr=4, distance=3.0, **{"domain.size": "explicit", "domain.r_max": 2 * R0, "domain.z_min": -6 * R0,
                                  "domain.z_max": 6 * R0, "gauges.0.r": 0.0, "gauges.0.z": 4 * R0}),
    bubble(ratio=1.0e4, gamma=1.67, **{"time.t_end": 2.0e-6}),
    bubble(density=0.1, **{"time.t_end": 3.0e-6, "resolution.h_factor": 2.5}),
], ids=["0.01 kg", "1000 kg", "12 km deep", "cfl 1 pc", "h/dx 1", "wall nearer than the gauge",
        "bubble p_g0/p_inf 1e4, gamma 1.67", "bubble gas 0.1 kg/m3, h/dx 2.5"])
def test_extreme_cells_run_clean(spec):
    result = stability_map.evaluate(*spec)
    assert result["verdict"] == "ok", result


@pytest.fixture
def api(tmp_path):
    with TestClient(create_app(Settings(data=tmp_path), estimator=assess)) as client:
        yield client


@pytest.mark.parametrize("spec, field", [
    (shock(**{"time.cfl": 1.5}), "set.time.cfl"),
    (shock(**{"domain.size": "explicit", "domain.r_max": 1.0, "domain.z_min": -1.0, "domain.z_max": 0.05}),
     "set.charges.0.mass"),
    (shock(**{"domain.size": "explicit", "domain.r_max": 1.0, "domain.z_min": 0.3, "domain.z_max": 1.0,
              "gauges.0.z": 0.5}), "set.charges.0.mass"),
    (shock(**{"charges": [{"mass": 8.3, "z": 0.0}, {"mass": 8.3, "z": 0.1}]}), "set.charges.1"),
    (bubble(**{"domain.mirror_z": 0.001, "domain.z_min": 0.001, "domain.walls": ["outer", "top"],
               "gauges.0.z": 0.01}), "set.bubbles.0.pressure"),
    (bubble(**{"domain.mirror_z": 0.01, "domain.z_min": 0.01, "domain.walls": ["outer", "top"],
               "gauges.0.z": 0.02}), "set.bubbles.0.pressure"),
    (shock(**{"gauges.0.r": 0.5 * R0}), "set.gauges.0.r"),
], ids=["cfl past the limit", "charge cut by the top wall", "charge outside the domain", "charges overlapping",
        "bubble cut by the mirror plane", "bubble below the mirror plane", "gauge inside the charge"])
def test_extreme_cells_refused_before_queueing(api, tmp_path, spec, field):
    name, overrides = spec
    response = api.post("/runs", json={"case": name, "set": overrides})
    assert response.status_code == 422, response.text
    assert field in [e["field"] for e in response.json()["errors"]], response.json()
    assert sum(JobTable(Settings(data=tmp_path).db).counts().values()) == 0
