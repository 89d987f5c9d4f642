"""The service end to end: a real ``axisph serve`` process with spawned workers on 127.0.0.1.

Quick jobs use the empirical tier (milliseconds); jobs that must last long enough to be
cancelled or killed use a tiny SPH case (test_server_sph.py)."""

import io
import json
import threading
import uuid

import numpy as np
import xarray as xr

import store
from tests.netcdf_checks import cf_check, read_netcdf
from tests.servers import QUICK, sse_events

PROBLEM = "application/problem+json"


def assert_cf_time_series(ds: xr.Dataset, run_id: str) -> None:
    """What the CF checker does not check of a timeSeries of stations (CF 9, appendix H.2.1), and
    the provenance."""
    assert ds.attrs["Conventions"] == "CF-1.11" and ds.attrs["featureType"] == "timeSeries"
    for key in ("title", "source", "history", "references", "comment"):
        assert isinstance(ds.attrs[key], str) and ds.attrs[key], key
    assert ds.attrs["axisph_run_id"] == run_id and len(ds.attrs["axisph_case_hash"]) == 64
    assert json.loads(ds.attrs["axisph_case"])["name"] == ds.attrs["axisph_case_name"]
    # one station variable with cf_role timeseries_id; the data variables' instance dimension is its
    ids = [v for v in ds.variables if ds[v].attrs.get("cf_role") == "timeseries_id"]
    assert ids == ["gauge"] and ds["gauge"].dims == ("gauge",)
    # the time coordinate: units of time, axis T, monotonic
    assert ds["time"].attrs["units"].startswith("seconds since ") and ds["time"].attrs["axis"] == "T"
    assert np.all(np.diff(ds["time"].values) > 0)
    # station coordinates r, z with units, named in each data variable's coordinates
    assert ds["r"].attrs["units"] == ds["z"].attrs["units"] == "m" and ds["z"].attrs["positive"] == "up"
    for name, var in ds.data_vars.items():
        assert var.dims == ("gauge", "time") and var.attrs["units"] and var.attrs["long_name"]
        assert set(var.encoding.get("coordinates", "").split()) >= {"r", "z"}, var.encoding
    assert ds["pressure"].attrs["standard_name"] == "sea_water_pressure"


def test_submit_events_results(shared_server, tmp_path):
    server = shared_server  # no token: every route is open
    api = server.client
    created = api.post("/runs", json=QUICK)
    assert created.status_code == 201, created.text
    run_id = created.json()["id"]
    assert created.headers["location"] == f"/runs/{run_id}"

    # The events of a quick run may be over before the stream opens: then there is just the
    # last one (test_server_sph.py follows a longer run's progress events).
    events = sse_events(api, run_id)
    assert events[-1][0] == "status" and events[-1][2]["status"] == "successful"
    # A client reconnecting with the last id it saw gets only the final state again.
    again = api.get(f"/runs/{run_id}/events", headers={"Last-Event-ID": events[-1][1]})
    assert again.text.count("event: status") == 0

    polled = api.get(f"/runs/{run_id}").json()
    assert polled["status"] == "successful" and polled["summary"]["gauges"]["R1m"]["peak"] > 1e8

    stored = store.open_run(server.data / "runs" / run_id).gauges.load()
    as_json = api.get(f"/runs/{run_id}/gauges").json()
    assert as_json["coords"]["time"]["data"] == stored["time"].values.tolist()
    assert as_json["data_vars"]["pressure"]["data"] == stored["pressure"].values.tolist()
    assert as_json["data_vars"]["pressure"]["attrs"]["units"] == "Pa"
    meta = as_json["metadata"]
    assert (meta["run_id"], meta["model"], meta["case_name"], meta["status"]) == (run_id, "empirical", "shock-tnt-8.3kg",
                                                                                  "successful")
    assert meta["case"]["model"] == "empirical" and meta["case_hash"] == polled["case_hash"]
    assert meta["solver_version"] and meta["service_version"] and meta["created"] and meta["finished"]

    csv = api.get(f"/runs/{run_id}/gauges", params={"format": "csv"})
    assert csv.headers["content-type"].startswith("text/csv")
    lines = csv.text.split("\r\n")
    header = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    comments = dict(line[2:].split(": ", 1) for line in lines[:header])
    assert comments["run_id"] == run_id and comments["model"] == "empirical" and comments["group"] == "gauges"
    assert json.loads(comments["case"])["name"] == "shock-tnt-8.3kg" and len(comments["case_hash"]) == 64
    assert lines[header] == "time (s),pressure[R1m] (Pa)"
    table = np.loadtxt(io.StringIO(csv.text), delimiter=",", comments="#", skiprows=header + 1)
    assert np.array_equal(table[:, 0], stored["time"].values)
    assert np.array_equal(table[:, 1], stored["pressure"].values[:, 0])

    nc = api.get(f"/runs/{run_id}/gauges", headers={"Accept": "application/x-netcdf"})
    assert nc.headers["content-type"] == "application/x-netcdf"
    ds = read_netcdf(nc.content)
    assert ds["pressure"].dims == ("gauge", "time")  # CF timeSeries: station first
    assert np.array_equal(ds["pressure"].values.T, stored["pressure"].values)
    assert ds["pressure"].attrs["units"] == "Pa" and list(ds["gauge"].values) == ["R1m"]
    assert_cf_time_series(ds, run_id)
    checked = cf_check(nc.content, tmp_path)
    assert checked["high"] == checked["medium"] == checked["low"] == 0, checked["messages"]
    assert checked["scored"] == checked["possible"] > 100

    window = {"name": "R1m", "t0": 5e-4, "t1": 8e-4, "every": 7}
    part = api.get(f"/runs/{run_id}/gauges", params=window).json()
    expected = store.select(stored, ["R1m"], 5e-4, 8e-4, 7)
    assert part["coords"]["time"]["data"] == expected["time"].values.tolist()
    assert part["data_vars"]["pressure"]["data"] == expected["pressure"].values.tolist()

    for path in ("bubbles", "diagnostics", "plots/bubbles.png"):  # an empirical run has neither: 404, no blank plot
        empty = api.get(f"/runs/{run_id}/{path}", params={"format": "csv"})
        assert empty.status_code == 404 and empty.json()["type"].endswith("/empty-group"), empty.text
    png = api.get(f"/runs/{run_id}/plots/gauges.png")
    assert png.headers["content-type"] == "image/png" and png.content.startswith(b"\x89PNG")

    bad = api.get(f"/runs/{run_id}/gauges", params={"name": "R9m"})
    assert bad.status_code == 422 and bad.headers["content-type"].startswith(PROBLEM)


def test_idempotency_validation_limits_concurrency(shared_server):
    server = shared_server
    api = server.client

    key = {"Idempotency-Key": uuid.uuid4().hex}
    first = api.post("/runs", json=QUICK, headers=key)
    second = api.post("/runs", json=QUICK, headers=key)
    assert first.status_code == second.status_code == 201
    assert first.json()["id"] == second.json()["id"] and second.headers["idempotent-replayed"] == "true"
    other = api.post("/runs", json={**QUICK, "set": {"model": "empirical", "time.t_end": 5e-4}}, headers=key)
    assert other.status_code == 422 and other.headers["content-type"].startswith(PROBLEM)
    assert other.json()["errors"][0]["field"] == "Idempotency-Key"

    bad = api.post("/runs", json={"case": "shock-tnt-8.3kg", "set": {"gauges.0.r": -1}})
    assert bad.status_code == 422 and bad.headers["content-type"].startswith(PROBLEM)
    assert [e["field"] for e in bad.json()["errors"]] == ["set.gauges.0.r"]

    # The library case at its own resolution is ~5e5 particles: refused before it queues.
    big = api.post("/runs", json={"case": "shock-tnt-8.3kg"})
    assert big.status_code == 422 and big.json()["type"].endswith("/too-large"), big.text
    assert big.json()["errors"][0]["field"] == "case.resolution"

    missing = api.get("/runs/" + "f" * 32)
    assert missing.status_code == 404 and missing.headers["content-type"].startswith(PROBLEM)

    # 20 submissions from 5 client threads, under a name of their own.
    ids, lock, concurrent = [], threading.Lock(), f"concurrent-{uuid.uuid4().hex[:8]}"

    def submit(k):
        import httpx

        with httpx.Client(base_url=server.url, timeout=60) as c:
            for i in range(4):
                body = {"case": "shock-tnt-8.3kg", "set": {"model": "empirical", "name": concurrent,
                                                           "time.t_end": 1e-3 + 1e-5 * (4 * k + i)}}
                r = c.post("/runs", json=body)
                assert r.status_code == 201, r.text
                with lock:
                    ids.append(r.json()["id"])

    threads = [threading.Thread(target=submit, args=(k,)) for k in range(5)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(ids) == len(set(ids)) == 20
    finished = [server.wait(i) for i in ids]
    assert all(j["status"] == "successful" for j in finished), [j["message"] for j in finished]
    assert all(j["attempts"] == 1 for j in finished)
    listed, page = [], {"next": None}
    while True:
        params = {"limit": 7, "name": concurrent} | ({"cursor": page["next"]} if page["next"] else {})
        page = api.get("/runs", params=params).json()
        listed += [r["id"] for r in page["runs"]]
        if page["next"] is None:
            break
    assert sorted(listed) == sorted(ids)  # nothing lost, nothing twice
    for i in ids:
        t = store.open_run(server.data / "runs" / i).gauges["time"].values
        assert np.all(np.diff(t) > 0)


def test_token(token_server):
    server = token_server
    bare = server.client.__class__(base_url=server.url)
    assert bare.get("/health").status_code == 200
    for method, path in (("GET", "/runs"), ("GET", "/cases"), ("POST", "/runs"), ("GET", "/jobs"),
                         ("POST", "/processes/empirical/execution"), ("GET", "/metrics")):
        r = bare.request(method, path, json=QUICK if method == "POST" else None)
        assert r.status_code == 401 and r.headers["content-type"].startswith(PROBLEM)
        assert r.headers["www-authenticate"].startswith("Bearer")
    for path in ("/openapi.json", "/docs", "/docs/assets/swagger-ui.css"):  # they hold no data
        assert bare.get(path).status_code == 200, path
    bare.close()
    before = len(server.client.get("/runs").json()["runs"])
    job = server.client.post("/runs", json=QUICK)  # the fixture's client sends the token
    assert job.status_code == 201
    assert server.wait(job.json()["id"])["status"] == "successful"
    assert len(server.client.get("/runs").json()["runs"]) == before + 1  # nothing queued without it


def test_sweep_through_a_server(shared_server, capsys):
    from service import cli

    rc = cli.main(["sweep", "shock-tnt-8.3kg", "--set", "model=empirical", "--vary", "gauges.0.r=0.8,1.6",
                   "--url", shared_server.url])
    lines = capsys.readouterr().out.splitlines()
    assert rc == 0 and len(lines) == 3
    peaks = [json.loads(line.split(None, 3)[3])["R1m"]["peak"] for line in lines[1:]]
    assert peaks[0] > peaks[1]  # nearer, stronger
