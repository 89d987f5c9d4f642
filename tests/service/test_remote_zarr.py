"""Each run's results.zarr as a zarr store over HTTP, opened with plain xarray (fsspec's HTTP file
system) from another process: a finished run equals what the store holds, lazily (no chunk read
before the values are asked for), and a running run shows its committed rows only."""

import json
import subprocess
import sys
import time

import numpy as np
from prometheus_client.parser import text_string_to_metric_families

import store
from tests.servers import QUICK, SPH, SPH_ROWS, wait_for

# Run in another process: open one group of a run's store over HTTP with nothing but xarray.
OPEN = """
import json, sys
import xarray as xr
ds = xr.open_zarr(sys.argv[1], group=sys.argv[2])
lazy = type(ds["pressure"].data).__module__.split(".")[0]
print(json.dumps({"lazy": lazy, "rows": ds.attrs["rows"], "units": ds["pressure"].attrs["units"]}), flush=True)
sys.stdin.readline()  # the test reads the server's counters before the values are loaded
print(json.dumps({"time": ds["time"].values.tolist(), "pressure": ds["pressure"].values.tolist(),
                  "gauge": [str(g) for g in ds["gauge"].values], "r": ds["r"].values.tolist()}), flush=True)
"""


def zarr_reads(server) -> float:
    """Requests the server has answered on its zarr keys route so far."""
    total = 0.0
    for family in text_string_to_metric_families(server.client.get("/metrics").text):
        for sample in family.samples:
            if sample.name == "http_requests_total" and sample.labels["handler"] == "/runs/{run_id}/zarr/{key:path}":
                total += sample.value
    return total


def open_remote(server, run_id: str, group: str = "gauges"):
    """Open a group in another process; returns (its first line, a function giving the values)."""
    child = subprocess.Popen([sys.executable, "-c", OPEN, f"{server.url}/runs/{run_id}/zarr", group],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = child.stdout.readline()
    assert first, child.stderr.read()

    def values():
        child.stdin.write("\n")
        child.stdin.flush()
        out, err = child.communicate(timeout=60)
        assert child.returncode == 0, err
        return json.loads(out)

    return json.loads(first), values


def test_a_finished_run_opens_lazily_with_plain_xarray(shared_server):
    server = shared_server
    run_id = server.client.post("/runs", json=QUICK).json()["id"]
    assert server.wait(run_id)["status"] == "successful"
    before = zarr_reads(server)
    opened, values = open_remote(server, run_id)
    assert opened["lazy"] == "dask" and opened["rows"] == 1001 and opened["units"] == "Pa"
    after_open = zarr_reads(server)
    got = values()
    after_load = zarr_reads(server)
    # opening read metadata only (the group's one consolidated document, and zarr's probes); the
    # values came with the load: the pressure chunk and the coordinates' own
    assert 1 <= after_open - before <= 10 and after_load - after_open >= 2
    stored = store.open_run(server.data / "runs" / run_id).gauges
    assert got["time"] == stored["time"].values.tolist()
    assert got["pressure"] == stored["pressure"].values.tolist()
    assert got["gauge"] == ["R1m"] and got["r"] == [1.0]

    api = server.client
    root = api.get(f"/runs/{run_id}/zarr/zarr.json").json()  # the root: the run's attributes, every node below
    assert root["attributes"]["case_hash"] == api.get(f"/runs/{run_id}").json()["case_hash"]
    assert "gauges/pressure" in root["consolidated_metadata"]["metadata"]
    for key in ("%2E%2E/jobs.sqlite", "%2E%2E/%2E%2E/jobs.sqlite", "gauges/%2E%2E/%2E%2E/%2E%2E/c/0"):  # (the client
        answer = api.get(f"/runs/{run_id}/zarr/{key}")  # would resolve a plain '..' itself)
        assert answer.status_code in (404, 422) and "SQLite format" not in answer.text, key
    missing = api.get(f"/runs/{run_id}/zarr/.zgroup")  # zarr v2's key, which a v3 client probes: absent
    assert missing.status_code == 404 and missing.headers["content-type"].startswith("application/problem+json")
    assert api.get(f"/runs/{run_id}/zarr/gauges/pressure/c/5/0").status_code == 404  # past the rows


def test_a_running_run_shows_its_committed_rows(shared_server, sph_compiled):
    """The small SPH case of tests/servers.py: the only model that writes its rows while it runs
    (the fast tiers write theirs at the end), committed at each of its frequent checkpoints."""
    server = shared_server
    run_id = server.client.post("/runs", json=SPH).json()["id"]
    results = server.data / "runs" / run_id / store.RESULTS

    def committed():
        try:
            return store.open_group(results, "gauges").sizes["time"]
        except store.NoResults:
            return 0

    wait_for(committed, timeout=120, what="no committed gauge rows")
    assert server.client.get(f"/runs/{run_id}").json()["status"] == "running"
    opened, values = open_remote(server, run_id)
    got = values()
    assert server.client.get(f"/runs/{run_id}").json()["status"] == "running"  # still writing
    rows = len(got["time"])
    assert rows == opened["rows"] and 0 < rows < SPH_ROWS  # some, not all
    now = store.open_group(results, "gauges")
    assert got["time"] == now["time"].values[:rows].tolist()
    assert got["pressure"] == now["pressure"].values[:rows].tolist()

    # DELETE of a running run: cancelled, then deleted with its folder once it has stopped
    deleting = server.client.delete(f"/runs/{run_id}")
    assert deleting.status_code == 202 and deleting.json()["cancel_requested"]
    start = time.monotonic()
    wait_for(lambda: server.client.get(f"/runs/{run_id}").status_code == 404, timeout=30, what="not deleted")
    assert not results.parent.exists()
    print(f"running run deleted {time.monotonic() - start:.2f} s after its DELETE")
    assert np.isfinite(got["pressure"]).all()
