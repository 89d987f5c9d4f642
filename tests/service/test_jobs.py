"""The job table on its own: queueing, leases, expiry, cancellation, idempotency, pagination."""

import threading
import time

import pytest

from service.cursors import BadCursor
from service.job import MAX_ATTEMPTS, JobNotFound
from service.jobs import IdempotencyConflict, JobFinished, JobTable

CASE = {"name": "c", "model": "empirical"}


@pytest.fixture
def table(tmp_path):
    return JobTable(tmp_path / "jobs.sqlite")


def test_wal_mode(table):
    with table._read() as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_claim_heartbeat_finish(table):
    job, created = table.submit(CASE, "h")
    assert created and job.status == "accepted"
    claimed = table.claim("w1", lease_s=10)
    assert claimed.id == job.id and claimed.status == "running" and claimed.attempts == 1
    assert table.claim("w2", lease_s=10) is None  # held
    assert table.heartbeat(job.id, "w1", 10, {"fraction": 0.5, "t": 1e-4, "wall_time": 2.0, "eta": 2.0}) is False
    seen = table.get(job.id)
    assert (seen.fraction, seen.sim_time, seen.eta) == (0.5, 1e-4, 2.0)
    assert table.poll(job.id, "w1") is False and table.poll(job.id, "w2") is None
    assert table.heartbeat(job.id, "w2", 10) is None  # not w2's lease
    assert not table.finish(job.id, "w2", "successful")
    assert table.finish(job.id, "w1", "successful", summary={"steps": 3}, warnings=["gauge in a sponge"])
    done = table.get(job.id)
    assert done.status == "successful" and done.fraction == 1.0 and done.to_json()["summary"] == {"steps": 3}
    assert done.to_json()["warnings"] == ["gauge in a sponge"] and done.eta is None


def test_expired_lease_is_taken_over(table):
    job, _ = table.submit(CASE, "h")
    table.claim("w1", lease_s=0.05)
    time.sleep(0.1)
    lost = table.get(job.id).to_json()
    assert lost["state"] == "running (lease expired, will be resumed)" and lost["worker"] is None
    again = table.claim("w2", lease_s=10)
    assert again.id == job.id and again.lease_owner == "w2" and again.attempts == 2
    assert table.heartbeat(job.id, "w1", 10) is None  # w1 learns it lost the job


def test_progress_never_goes_back_and_messages_are_replaced(table):
    job, _ = table.submit(CASE, "h")
    table.claim("w1", lease_s=10)
    table.heartbeat(job.id, "w1", 10, {"fraction": 0.58, "t": 5.8e-4, "wall_time": 9.0})
    assert table.release(job.id, "w1", "its worker shut down; queued again")
    assert table.get(job.id).message == "its worker shut down; queued again"
    resumed = table.claim("w2", lease_s=10)
    assert resumed.message is None and resumed.fraction == 0.58
    # The resumed run reports from its checkpoint (48 %): what the job shows stays at 58 %.
    table.heartbeat(job.id, "w2", 10, {"fraction": 0.48, "t": 4.8e-4, "wall_time": 1.0})
    assert (table.get(job.id).fraction, table.get(job.id).sim_time) == (0.58, 5.8e-4)
    table.heartbeat(job.id, "w2", 10, {"fraction": 0.7, "t": 7e-4, "wall_time": 3.0})
    assert table.get(job.id).fraction == 0.7


def test_lost_too_often_fails(table):
    job, _ = table.submit(CASE, "h")
    for i in range(MAX_ATTEMPTS):
        assert table.claim(f"w{i}", lease_s=0.01).id == job.id
        time.sleep(0.02)
    assert table.claim("last", lease_s=10) is None
    failed = table.get(job.id)
    assert failed.status == "failed" and f"lost {MAX_ATTEMPTS} times" in failed.message
    assert failed.to_json()["state"] == "failed (infrastructure)"


def test_release_requeues_then_fails(table):
    job, _ = table.submit(CASE, "h")
    for i in range(MAX_ATTEMPTS):
        assert table.claim("w", lease_s=10).id == job.id
        assert table.release(job.id, "w", "disk full")
    final = table.get(job.id)
    assert final.status == "failed" and final.message == "disk full" and final.failure == "infrastructure"


def test_cancel(table):
    queued, _ = table.submit(CASE, "a")
    running, _ = table.submit(CASE, "b")
    assert table.cancel(queued.id).status == "dismissed"
    assert table.claim("w", 10).id == running.id  # the dismissed one is not claimed
    asked = table.cancel(running.id)
    assert asked.status == "running" and asked.cancel_requested
    assert table.heartbeat(running.id, "w", 10) is True
    with pytest.raises(ValueError):  # a failed run says which kind of failure; others none
        table.finish(running.id, "w", "failed")
    table.finish(running.id, "w", "dismissed")
    with pytest.raises(JobFinished):
        table.cancel(running.id)
    with pytest.raises(JobNotFound):
        table.cancel("0" * 32)


def test_cancelled_job_of_a_dead_worker_is_dismissed(table):
    job, _ = table.submit(CASE, "h")
    table.claim("w1", lease_s=0.05)
    table.cancel(job.id)
    time.sleep(0.1)
    assert table.claim("w2", 10) is None
    assert table.get(job.id).status == "dismissed"


def test_idempotency(table):
    a, created_a = table.submit(CASE, "h", "key-1", "body-1")
    b, created_b = table.submit(CASE, "h", "key-1", "body-1")
    assert created_a and not created_b and a.id == b.id
    with pytest.raises(IdempotencyConflict):
        table.submit(CASE, "h", "key-1", "body-2")
    assert sum(table.counts().values()) == 1


def test_pagination_newest_first(table):
    ids = [table.submit(CASE | {"name": f"c{i}"}, "h")[0].id for i in range(7)]
    seen, cursor = [], None
    while True:
        page, cursor = table.list(limit=3, cursor=cursor)
        seen += [j.id for j in page]
        if cursor is None:
            break
    assert seen == ids[::-1]
    assert [j.name for j in table.list(name="c2")[0]] == ["c2"]
    with pytest.raises(BadCursor):
        table.list(cursor="bm90LWEtY3Vyc29y")


def test_concurrent_claims_never_share_a_job(table):
    n = 40
    for i in range(n):
        table.submit(CASE, str(i))
    claimed, lock = [], threading.Lock()

    def claimer(name):
        while (job := table.claim(name, 60)) is not None:
            with lock:
                claimed.append(job.id)

    threads = [threading.Thread(target=claimer, args=(f"w{i}",)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(claimed) == n == len(set(claimed))


def test_the_leases_of_a_dead_worker_end_at_once(table):
    job, _ = table.submit(CASE, "h")
    table.claim("host:123:abcd", lease_s=60)
    assert table.expire("host:12:") == 0 and table.expire("host:123:") == 1
    assert table.get(job.id).to_json()["state"] == "running (lease expired, will be resumed)"
    assert table.claim("host:456:efgh", lease_s=60).id == job.id
