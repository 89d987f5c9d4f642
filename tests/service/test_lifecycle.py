"""Job state and helper processes against real servers: readers of starting runs, a user's
mistake failing once, the estimator helper killed, a cancel in each phase that does not poll,
and no process left behind by a server killed with -9."""

import csv
import io
import os
import signal
import threading
import time

import httpx
import numpy as np
import psutil

import store
from service.runner import BUILDING, COMPILING
from tests.servers import SPH, Server, wait_for

RUNS, READS, AT_ONCE = 10, 1000, 4
RACE_S = 300.0  # s, the reader race's bound
# An empirical run that takes a moment to write: 10 001 rows in blocks of 1000, each block a
# zarr append (the writer's chunks are 1024 rows), so readers meet it at every stage.
WRITING = {"case": "shock-tnt-8.3kg", "set": {"model": "empirical", "time.t_end": 0.01}}


def test_readers_of_starting_runs_get_rows_or_409(shared_server):
    """Runs are queued AT_ONCE at a time, a new one as one ends, until at least RUNS have been
    read READS times in all while they were queued, starting or being written."""
    api, url = shared_server.client, shared_server.url
    active, lock = [], threading.Lock()
    statuses, errors, reads = {}, [], [0]
    done = threading.Event()

    def reader():
        with httpx.Client(base_url=url, timeout=60) as client:
            while not done.is_set():
                with lock:
                    ids = list(active)
                if not ids:
                    time.sleep(0.005)
                for run_id in ids:
                    try:
                        answer = client.get(f"/runs/{run_id}/gauges", params={"every": 100})
                    except httpx.TransportError as exc:
                        errors.append(f"{run_id}: {type(exc).__name__}: {exc}")
                        continue
                    with lock:
                        reads[0] += 1
                        statuses[answer.status_code] = statuses.get(answer.status_code, 0) + 1
                    if answer.status_code == 200:
                        t = np.array(answer.json()["coords"]["time"]["data"])
                        if not np.allclose(t, np.arange(t.size) * 1e-4, rtol=1e-12, atol=0):
                            errors.append(f"{run_id}: {t.size} rows, times {t[:3]}...")
                    elif answer.status_code != 409 or not answer.json()["type"].endswith("/no-results-yet"):
                        errors.append(f"{run_id}: {answer.status_code} {answer.text[:200]}")

    threads = [threading.Thread(target=reader) for _ in range(AT_ONCE)]
    start, submitted, ended = time.monotonic(), [], []
    for t in threads:
        t.start()
    try:
        while len(ended) < RUNS or reads[0] < READS:
            # a bound of time, not of runs: how many reads a run gets depends on the machine's speed
            # (989 reads in 300 runs in one clean-clone CI, over 1000 in others)
            assert time.monotonic() - start < RACE_S, (len(submitted), reads[0], statuses, errors[:3])
            while len(active) < AT_ONCE:
                run_id = api.post("/runs", json=WRITING).json()["id"]
                submitted.append(run_id)
                with lock:
                    active.append(run_id)
            for run_id in list(active):
                if api.get(f"/runs/{run_id}").json()["status"] in ("successful", "failed", "dismissed"):
                    with lock:
                        active.remove(run_id)
                    ended.append(run_id)
            time.sleep(0.05)
    finally:
        done.set()
        for t in threads:
            t.join()
    elapsed = time.monotonic() - start
    print(f"reader race: {reads[0]} reads of {len(submitted)} starting runs in {elapsed:.0f} s, statuses {statuses}, "
          f"{len(errors)} errors")
    assert not errors, errors[:5]
    assert statuses.get(200, 0) > 0 and statuses.get(409, 0) > 0, statuses
    for run_id in submitted:
        assert shared_server.wait(run_id)["status"] == "successful"


def test_a_users_mistake_fails_once_and_says_so(shared_server):
    api = shared_server.client
    # A scene the model cannot stand for is refused before anything is queued.
    wrong_model = api.post("/runs", json={"case": "bubble-single", "set": {"model": "empirical"}})
    assert wrong_model.status_code == 422 and "needs a charge" in wrong_model.text, wrong_model.text
    # The solver's verdict: it stops at time.max_steps; no retry can change it.
    capped = api.post("/runs", json={"case": SPH["case"], "set": SPH["set"] | {"time.max_steps": 3}}).json()["id"]
    job = shared_server.wait(capped)
    assert (job["status"], job["failure"], job["attempts"]) == ("failed", "solver", 1), job
    assert "time.max_steps = 3" in job["message"] and job["state"] == "failed (solver)"


def test_the_estimator_helper_restarts(shared_server):
    api = shared_server.client
    pid = api.get("/health").json()["parts"]["estimator"]["pid"]
    os.kill(pid, signal.SIGKILL)
    seen = wait_for(lambda: (h := api.get("/health").json())["status"] == "degraded" and h, timeout=10,
                    what="/health never said degraded")
    assert seen["down"] == ["estimator"]
    job = api.post("/runs", json=SPH)  # an SPH case: it is dry-built by the helper
    assert job.status_code == 201, job.text
    health = wait_for(lambda: (h := api.get("/health").json())["status"] == "ok" and h, timeout=30)
    assert health["parts"]["estimator"]["pid"] != pid
    api.post(f"/runs/{job.json()['id']}/cancel")


def _phase(api, run_id):
    job = api.get(f"/runs/{run_id}").json()
    return job["status"] == "running" and job["progress"]["info"].get("phase")


def _cancel_timed(server, run_id) -> float:
    """Seconds from a cancel to the run recorded as dismissed (a failure shows the server's log,
    where the worker says how it handled the cancel)."""
    api = server.client
    start = time.monotonic()
    assert api.post(f"/runs/{run_id}/cancel").status_code == 202
    try:
        wait_for(lambda: api.get(f"/runs/{run_id}").json()["status"] == "dismissed", timeout=10)
    except TimeoutError:
        raise TimeoutError(f"not dismissed within 10 s; the server's log:\n{server.logs()[-6000:]}") from None
    return time.monotonic() - start


def _gone(pids) -> bool:
    for pid in pids:
        try:
            if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                return False
        except psutil.NoSuchProcess:
            pass
    return True


def test_cancel_in_each_phase_then_kill_the_server(tmp_path):
    """A server whose Numba cache is empty, so that its worker compiles the kernels: a cancel
    while the model is built and one while the kernels compile both act within a second; then the
    server is killed with -9 while its worker compiles, and every process it started ends."""
    server = Server(tmp_path / "data", "--workers", "1", env={"NUMBA_CACHE_DIR": str(tmp_path / "numba")})
    api = server.client
    try:
        # 2.1 M particles: the build takes a second or two (the helper's dry build, before, too).
        big = api.post("/runs", json={"case": "shock-tnt-8.3kg", "set": {"resolution.particles_per_radius": 20}},
                       timeout=120).json()["id"]
        wait_for(lambda: _phase(api, big) == BUILDING, timeout=60, what="never seen building")
        in_build = _cancel_timed(server, big)
        rows = store.open_run(server.data / "runs" / big).gauges.sizes["time"] if (
            server.data / "runs" / big / store.RESULTS).exists() else 0
        assert rows == 0  # it never stepped

        small = api.post("/runs", json=SPH).json()["id"]
        wait_for(lambda: _phase(api, small) == COMPILING, timeout=60, what="never seen compiling")
        in_compile = _cancel_timed(server, small)
        run = store.open_run(server.data / "runs" / small)
        assert run.attrs["status"] == "dismissed" and run.gauges.sizes["time"] <= 1
        print(f"cancel acted in {in_build:.2f} s while building, {in_compile:.2f} s while compiling")
        assert in_build < 1.0 and in_compile < 1.0, server.logs()[-6000:]

        busy = api.post("/runs", json=SPH).json()["id"]
        wait_for(lambda: _phase(api, busy) == COMPILING, timeout=60, what="never seen compiling")
        children = [p.pid for p in psutil.Process(server.process.pid).children(recursive=True)]
        assert len(children) >= 3  # the worker, the estimator helper, multiprocessing's resource tracker
    finally:
        server.process.kill()  # -9, the server alone
        server.process.wait()
        server.client.close()
        server.log.close()
    start = time.monotonic()
    try:
        wait_for(lambda: _gone(children), timeout=30, what="a child of the killed server is still there")
    finally:
        for pid in children:  # (so that a failure leaves nothing behind either)
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    print(f"the killed server's {len(children)} children ended within {time.monotonic() - start:.1f} s")


def test_results_say_when_they_are_wrong(shared_server):
    """A gauge in a sponge layer: warned at submission, in the job record and in the results'
    attributes (the solver stops it after three steps: a failed run keeps its warnings too)."""
    api = shared_server.client
    body = {"case": SPH["case"], "set": SPH["set"] | {"gauges.0.r": 0.9, "time.max_steps": 3}}
    submitted = api.post("/runs", json=body).json()
    assert any("sponge layer of the outer wall" in w for w in submitted["warnings"]), submitted["warnings"]
    job = shared_server.wait(submitted["id"])
    assert job["failure"] == "solver" and job["warnings"] == submitted["warnings"]
    assert store.open_run(shared_server.data / "runs" / job["id"]).attrs["warnings"] == job["warnings"]


def test_csv_quotes_what_needs_quoting(shared_server):
    api = shared_server.client
    name = '☃ gauge, "1 m"\nnext line'
    body = {"case": "shock-tnt-8.3kg", "set": {"model": "empirical", "gauges.0.name": name}}
    job = shared_server.wait(api.post("/runs", json=body).json()["id"])
    text = api.get(f"/runs/{job['id']}/gauges", params={"format": "csv"}).text
    comments = [line for line in text.split("\r\n") if line.startswith("#")]  # the provenance, a line each
    assert any(line.startswith("# case: {") and "next line" in line for line in comments)
    table = text.split("\r\n", len(comments))[-1]
    rows = list(csv.reader(io.StringIO(table, newline="")))
    assert rows[0] == ["time (s)", f"pressure[{name}] (Pa)"] and len(rows) == 1002
    assert table.count("\r\n") == 1002  # RFC 4180 line ends; the name's own line break is inside quotes
