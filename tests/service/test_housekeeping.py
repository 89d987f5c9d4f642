"""Housekeeping against a real server: DELETE of a queued and of a finished run (a running one:
test_remote_zarr.py), finished runs deleted after the retention time, idempotency keys that
expire."""

import time
import uuid
from datetime import datetime

import pytest

from tests.servers import QUICK, SPH, Server, wait_for

RETENTION_S = 4.0
TTL_S = 1.0


@pytest.fixture(scope="module")
def brief_server(tmp_path_factory):
    """A server that keeps finished runs RETENTION_S and idempotency keys TTL_S."""
    server = Server(tmp_path_factory.mktemp("brief") / "data", "--retention-days", str(RETENTION_S / 86400),
                    "--idempotency-ttl-hours", str(TTL_S / 3600))
    yield server
    server.stop()


def test_delete_queued_and_finished_runs(shared_server):
    api = shared_server.client
    job = shared_server.wait(api.post("/runs", json=QUICK).json()["id"])
    folder = shared_server.data / "runs" / job["id"]
    assert folder.is_dir()
    assert api.delete(f"/runs/{job['id']}").status_code == 204
    assert api.get(f"/runs/{job['id']}").status_code == 404 and not folder.exists()
    assert api.delete(f"/runs/{job['id']}").status_code == 404
    # a queued one goes at once, with its idempotency key: the key then makes a new run. Both
    # workers are held by SPH runs meanwhile, so that it is still queued when it is deleted (an
    # idle worker claims a job within a fraction of a second: it was once running by then)
    busy = [api.post("/runs", json=SPH).json()["id"] for _ in range(2)]
    wait_for(lambda: all(api.get(f"/runs/{b}").json()["status"] == "running" for b in busy),
             timeout=60, what="the workers never took the SPH runs")
    key = {"Idempotency-Key": uuid.uuid4().hex}
    big = {"case": "shock-tnt-8.3kg", "set": {"model": "empirical", "time.t_end": 5e-4}}
    first = api.post("/runs", json=big, headers=key).json()
    assert api.delete(f"/runs/{first['id']}").status_code == 204
    for b in busy:
        api.post(f"/runs/{b}/cancel")
    again = api.post("/runs", json=big, headers=key)
    assert again.status_code == 201 and again.json()["id"] != first["id"] and "idempotent-replayed" not in again.headers
    assert shared_server.wait(again.json()["id"])["status"] == "successful"


def test_retention_and_idempotency_expiry(brief_server):
    api = brief_server.client
    key = {"Idempotency-Key": uuid.uuid4().hex}
    first = api.post("/runs", json=QUICK, headers=key)
    replay = api.post("/runs", json=QUICK, headers=key)
    assert replay.headers["idempotent-replayed"] == "true" and replay.json()["id"] == first.json()["id"]
    other = {**QUICK, "set": {"model": "empirical", "time.t_end": 5e-4}}
    assert api.post("/runs", json=other, headers=key).status_code == 422  # within the TTL: another body is refused
    finished = brief_server.wait(first.json()["id"])
    assert finished["status"] == "successful"
    time.sleep(TTL_S + 0.2)
    fresh = api.post("/runs", json=other, headers=key)  # the key has expired: it names a new run
    assert fresh.status_code == 201 and fresh.json()["id"] != first.json()["id"], fresh.text

    folder = brief_server.data / "runs" / first.json()["id"]
    finished_at = datetime.fromisoformat(finished["finished"].replace("Z", "+00:00")).timestamp()
    wait_for(lambda: api.get(f"/runs/{first.json()['id']}").status_code == 404, timeout=RETENTION_S + 10,
             what="the finished run was kept past its retention")
    kept = time.time() - finished_at
    assert not folder.exists()
    assert RETENTION_S <= kept <= RETENTION_S + 3.0, kept  # (the housekeeper looks twice a second)
