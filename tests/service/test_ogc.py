"""OGC API - Processes - Part 1: Core against a real server, by a client written from the
standard (OGC 18-062r2: its requirements and the examples of its sections 7.2-7.13), not from
this code: it knows the landing page's URL and nothing else, finds every resource by its link
relation, and checks what the standard requires of each answer."""

import time

import httpx

from tests.netcdf_checks import cf_check, read_netcdf

OGC_REL = "http://www.opengis.net/def/rel/ogc/1.0/"
CORE = "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/core"
EXCEPTIONS = "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/"
STATUS_CODES = {"accepted", "running", "successful", "failed", "dismissed"}  # statusCode.yaml


class OGCClient:
    """A client of the standard: navigation by links, execute, status, results, dismiss."""

    def __init__(self, landing: str):
        self.http = httpx.Client(timeout=120.0, headers={"Accept": "application/json"})
        self.landing = self.get(landing)

    def get(self, url: str, **kw) -> dict:
        r = self.http.get(url, **kw)
        assert r.status_code == 200, (url, r.status_code, r.text)
        assert r.headers["content-type"].startswith("application/json")
        return r.json()

    def link(self, document: dict, rel: str) -> str:
        (href,) = [link["href"] for link in document["links"] if link["rel"] == rel]
        return href

    def execute(self, process: dict, inputs: dict, asynchronous: bool) -> httpx.Response:
        url = self.link(process, OGC_REL + "execute")
        headers = {"Prefer": "respond-async"} if asynchronous else {}
        return self.http.post(url, json={"inputs": inputs, "response": "document"}, headers=headers)

    def wait(self, status_url: str, timeout: float = 120.0) -> dict:
        deadline = time.monotonic() + timeout
        while True:
            info = self.get(status_url)
            assert_status_info(info)
            if info["status"] in ("successful", "failed", "dismissed"):
                return info
            assert time.monotonic() < deadline, info
            time.sleep(0.1)


def assert_status_info(info: dict) -> None:
    """statusInfo.yaml: required jobID, status (a statusCode), type 'process'; progress 0-100."""
    assert {"jobID", "status", "type"} <= set(info) and info["type"] == "process"
    assert info["status"] in STATUS_CODES
    assert 0 <= info.get("progress", 0) <= 100


def assert_exception(r: httpx.Response, status: int, kind: str | None = None) -> dict:
    """An exception (exception.yaml: ``type`` required), here RFC 9457 problem documents."""
    assert r.status_code == status, r.text
    body = r.json()
    assert "type" in body
    if kind is not None:
        assert body["type"] == EXCEPTIONS + kind, body
    return body


def test_ogc_processes_core(shared_server, tmp_path):
    client = OGCClient(shared_server.url + "/")
    landing = client.landing  # 7.2: landing page with service-desc, conformance, processes, job-list links
    assert client.http.get(client.link(landing, "service-desc")).json()["openapi"].startswith("3.")
    conformance = client.get(client.link(landing, OGC_REL + "conformance"))  # 7.4
    assert CORE in conformance["conformsTo"]
    assert {c.rsplit("/", 1)[1] for c in conformance["conformsTo"]} >= {"core", "json", "job-list", "dismiss"}

    processes = client.get(client.link(landing, OGC_REL + "processes"))  # 7.9: process list
    by_id = {p["id"]: p for p in processes["processes"]}
    for summary in by_id.values():  # processSummary.yaml
        assert {"id", "version", "links"} <= set(summary)
        assert set(summary["jobControlOptions"]) <= {"sync-execute", "async-execute", "dismiss"}
    assert {"shock-tnt-8.3kg", "bubble-single", "sph", "empirical", "ode", "1d"} <= set(by_id)

    # 7.10: a process description, its inputs with schemas (here: the case format's sections)
    empirical = client.get(client.link(by_id["empirical"], "self"))
    assert "sync-execute" in empirical["jobControlOptions"]
    time_input = empirical["inputs"]["time"]
    assert time_input["minOccurs"] == 1 and time_input["schema"]["properties"]["t_end"]["maximum"] == 10.0
    assert "gauges" in empirical["outputs"]
    shock = client.get(client.link(by_id["shock-tnt-8.3kg"], "self"))
    assert shock["jobControlOptions"] == ["async-execute"]  # an SPH case
    assert shock["inputs"]["charges"]["schema"]["default"][0]["mass"] == 8.3  # the library case's own value

    # 7.11: synchronous execution of a tier: 200 and the results document (outputs by reference)
    inputs = {"time": {"t_end": 5e-4}, "charges": [{"mass": 1.0}], "gauges": [{"name": "g1", "r": 1.0, "z": 0.0}]}
    sync = client.execute(empirical, inputs, asynchronous=False)
    assert sync.status_code == 200, sync.text
    results = sync.json()
    rows = client.get(results["gauges"]["href"])
    assert rows["coords"]["time"]["data"][-1] == 5e-4 and rows["metadata"]["model"] == "empirical"
    assert "bubbles" not in results  # the fits write no bubble rows

    # asynchronous execution: 201, Location of the job's status (7.11.4), then status and results (7.12, 7.13)
    bubble = client.get(client.link(by_id["bubble-single"], "self"))
    accepted = client.execute(bubble, {"model": "ode", "time": {"t_end": 2e-3}}, asynchronous=True)
    assert accepted.status_code == 201, accepted.text
    assert accepted.headers["preference-applied"] == "respond-async"
    assert_status_info(accepted.json())
    info = client.wait(accepted.headers["location"])
    assert info["status"] == "successful" and info["processID"] == "bubble-single"
    results = client.get(client.link(info, OGC_REL + "results"))
    assert "bubbles" in results
    bubbles = client.get(results["bubbles"]["href"])
    assert bubbles["metadata"]["model"] == "ode" and bubbles["coords"]["time"]["data"][-1] == 2e-3
    nc = client.http.get(results["bubbles"]["href"], params={"format": "netcdf"}).content  # a CF download too
    checked = cf_check(nc, tmp_path)
    assert checked["high"] == checked["medium"] == checked["low"] == 0, checked["messages"]
    assert read_netcdf(nc).attrs["axisph_run_id"] == info["jobID"]

    # 7.12 job list: the job is there, every entry a statusInfo, limit honoured, paged by 'next'
    jobs = client.get(client.link(landing, OGC_REL + "job-list"), params={"limit": 1})
    assert len(jobs["jobs"]) == 1
    seen = [jobs["jobs"][0]["jobID"]] + [j["jobID"] for j in client.get(client.link(jobs, "next"))["jobs"]]
    assert info["jobID"] in seen
    listed = client.get(client.link(landing, OGC_REL + "job-list"), params={"status": "successful", "limit": 50})
    assert listed["jobs"] and all(j["status"] == "successful" for j in listed["jobs"])

    # exceptions the standard names
    assert_exception(client.http.get(shared_server.url + "/processes/no-such"), 404, "no-such-process")
    assert_exception(client.http.get(shared_server.url + "/jobs/" + "0" * 32), 404, "no-such-job")
    bad = assert_exception(client.execute(empirical, {"time": {"t_end": -1.0}}, asynchronous=False), 422)
    assert [e["field"] for e in bad["errors"]] == ["inputs.time.t_end"]
    fixed = assert_exception(client.execute(empirical, inputs | {"model": "sph"}, asynchronous=False), 422)
    assert fixed["errors"][0]["field"] == "inputs.model"

    # 13 dismiss: the finished job is deleted with its results
    dismissed = client.http.delete(client.link(info, "self"))
    assert dismissed.status_code == 200 and dismissed.json()["status"] == "dismissed"
    assert_exception(client.http.get(client.link(info, "self")), 404, "no-such-job")
    assert not (shared_server.data / "runs" / info["jobID"]).exists()
