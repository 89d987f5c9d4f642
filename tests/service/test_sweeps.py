"""Sweeps over HTTP against a real server: a grid of two parameter lists, its aggregated status,
its results stacked along ``run`` as JSON, netCDF and a zipped zarr store; a refused point
refuses the sweep."""

import zarr
import numpy as np
import xarray as xr

import store
from tests.netcdf_checks import cf_check, read_netcdf
from tests.servers import wait_for

SWEEP = {"case": "shock-tnt-8.3kg", "set": {"model": "empirical"},
         "vary": {"charges.0.mass": [1.0, 8.3], "gauges.0.r": [1.0, 2.0]}}


def test_sweep_grid_status_and_stacked_results(shared_server, tmp_path):
    api = shared_server.client
    created = api.post("/sweeps", json=SWEEP)
    assert created.status_code == 201, created.text
    sweep = created.json()
    assert created.headers["location"] == f"/sweeps/{sweep['id']}"
    grid = [(r["parameters"]["charges.0.mass"], r["parameters"]["gauges.0.r"]) for r in sweep["runs"]]
    assert grid == [(1.0, 1.0), (1.0, 2.0), (8.3, 1.0), (8.3, 2.0)]
    done = wait_for(lambda: (s := api.get(f"/sweeps/{sweep['id']}").json())["status"] == "successful" and s,
                    timeout=120, what="the sweep did not finish")
    assert done["counts"] == {"successful": 4}

    ids = [r["id"] for r in sweep["runs"]]
    nc = api.get(f"/sweeps/{sweep['id']}/gauges", params={"format": "netcdf"}).content
    checked = cf_check(nc, tmp_path)
    assert checked["high"] == checked["medium"] == checked["low"] == 0, checked["messages"]
    ds = read_netcdf(nc)
    assert list(ds["run"].values) == ids and ds["pressure"].dims == ("run", "gauge", "time")
    assert list(ds["charges_0_mass"].values) == [1.0, 1.0, 8.3, 8.3]
    assert ds["charges_0_mass"].attrs["long_name"] == "case parameter charges.0.mass"
    for k, run_id in enumerate(ids):
        stored = store.open_run(shared_server.data / "runs" / run_id).gauges
        assert np.array_equal(ds["pressure"].values[k].T, stored["pressure"].values)
        assert float(ds["r"].values[k, 0]) == grid[k][1]
    peaks = ds["pressure"].max("time").values[:, 0]
    assert peaks[2] > peaks[0] and peaks[0] > peaks[1]  # more charge, stronger; farther, weaker
    assert ds.attrs["Conventions"] == "CF-1.11" and ds.attrs["axisph_sweep_id"] == sweep["id"]

    as_json = api.get(f"/sweeps/{sweep['id']}/gauges").json()
    assert as_json["metadata"]["runs"] == ids and as_json["dims"]["run"] == 4

    path = tmp_path / "sweep.zarr.zip"
    path.write_bytes(api.get(f"/sweeps/{sweep['id']}/gauges", params={"format": "zarr"}).content)
    stacked = xr.open_zarr(zarr.storage.ZipStore(path, mode="r"), consolidated=False).load()
    assert np.array_equal(stacked["pressure"].transpose("run", "gauge", "time").values, ds["pressure"].values)

    assert api.get(f"/sweeps/{sweep['id']}/bubbles").status_code == 404  # the fits write no bubbles


def test_a_refused_point_refuses_the_sweep(shared_server):
    api = shared_server.client
    before = sum(api.get("/health").json()["jobs"].values())
    body = {**SWEEP, "vary": {"charges.0.mass": [1.0, -2.0]}}
    refused = api.post("/sweeps", json=body)
    assert refused.status_code == 422, refused.text
    (error,) = refused.json()["errors"]
    assert error["field"] == "vary.charges.0.mass" and error["message"].startswith('at {"charges.0.mass": -2.0}')
    assert sum(api.get("/health").json()["jobs"].values()) == before  # nothing queued
    assert api.get("/sweeps/" + "0" * 32).status_code == 404
