"""Interrupting SPH runs in a real server: cancel one, SIGKILL the worker of another, stop the
server under a third and let the next server resume it."""

import os
import re
import signal
import threading
import time

import numpy as np

import store
from service.jobs import JobTable
from tests.servers import SPH, SPH_ROWS, Server, sse_events, wait_for


def test_cancel_and_kill(token_server):
    server = token_server
    api = server.client
    cancelled = api.post("/runs", json=SPH).json()["id"]
    killed = api.post("/runs", json=SPH).json()["id"]
    reference = api.post("/runs", json=SPH).json()["id"]
    events = []  # the reference run's Server-Sent Events, from the moment it was queued
    listener = threading.Thread(target=lambda: events.extend(sse_events(api, reference)))
    listener.start()
    resumed = []  # and the killed one's, across its resume
    resumed_listener = threading.Thread(target=lambda: resumed.extend(sse_events(api, killed)))
    resumed_listener.start()

    def running(run_id, fraction):
        job = api.get(f"/runs/{run_id}").json()
        return job if job["status"] == "running" and job["progress"]["fraction"] >= fraction else None

    # Cancel a running run: it stops at its next chunk of steps, and what it wrote stays readable.
    wait_for(lambda: running(cancelled, 0.05), what="the run to cancel never got going")
    asked = time.monotonic()
    assert api.post(f"/runs/{cancelled}/cancel").status_code == 202
    wait_for(lambda: api.get(f"/runs/{cancelled}").json()["status"] != "running", timeout=30)
    took = time.monotonic() - asked
    print(f"cancel of a stepping run acted in {took:.2f} s")
    assert took < 3.0  # the chunk of steps it was in (0.5 s, longer when one step is) and its finish
    job = server.wait(cancelled)
    assert job["status"] == "dismissed" and job["progress"]["fraction"] < 1.0, job
    partial = api.get(f"/runs/{cancelled}/gauges").json()
    times = partial["coords"]["time"]["data"]
    assert 0 < len(times) < SPH_ROWS and np.all(np.diff(times) > 0)
    assert store.open_run(server.data / "runs" / cancelled).attrs["status"] == "dismissed"

    # SIGKILL the worker of a run that has a checkpoint: another worker takes it up from there.
    checkpoint = server.data / "runs" / killed / store.CHECKPOINT
    job = wait_for(lambda: checkpoint.is_file() and running(killed, 0.05), what="no checkpoint")
    pid = int(re.match(r"[^:]+:(\d+):", job["worker"]).group(1))
    os.kill(pid, signal.SIGKILL)
    # The server sees its worker die: the job shows as lost, not as running on it, until the
    # next free worker (the dead one's replacement, a few seconds later) takes it up.
    wait_for(lambda: api.get(f"/runs/{killed}").json()["state"] == "running (lease expired, will be resumed)",
             timeout=10, what="the killed worker's job never showed its lease expired")
    final = server.wait(killed, timeout=300)
    assert final["status"] == "successful" and final["attempts"] == 2, final
    assert final["worker"] is None
    run = store.open_run(server.data / "runs" / killed)
    assert run.attrs["resumes"] == 1
    # Its progress never went back, though the resumed attempt started again from its checkpoint,
    # and no message of the lost attempt stayed on the running job.
    resumed_listener.join(timeout=60)
    running = [e[2] for e in resumed if e[2]["status"] == "running"]
    fractions = [e["progress"]["fraction"] for e in running]
    assert fractions == sorted(fractions) and {e["attempts"] for e in running} == {1, 2}, fractions
    assert all(e["message"] is None for e in running)

    # Meanwhile the reference run went through its states; its events show each step of it.
    listener.join(timeout=300)
    assert [e[2]["status"] for e in events[:1]] == ["accepted"]
    assert events[-1][0] == "status" and events[-1][2]["status"] == "successful"
    progress = [e[2] for e in events if e[0] == "progress" and e[2]["status"] == "running"]
    fractions = [e["progress"]["fraction"] for e in progress]
    assert len(fractions) >= 5 and fractions == sorted(fractions) and fractions[0] < 0.5, fractions
    assert all(e["progress"]["t"] > 0 and e["progress"]["info"]["n_particles"] > 0 for e in progress if e["progress"]["fraction"] > 0)
    versions = [int(e[1]) for e in events]
    assert versions == sorted(set(versions))
    done, ref = run.gauges.load(), store.open_run(server.data / "runs" / reference).gauges.load()
    # No row lost or written twice: the same sampling times as the uninterrupted run (exact).
    # The pressures are the same history but not bit for bit: a restored run repeats the
    # uninterrupted one only to round-off (~1e-10 relative; the store's strict xfail in
    # tests/store/test_store_resume.py tracks it), and the shock dynamics amplify that (CI runs
    # measured up to 1.4 MPa, 0.4 % of the 340 MPa swing, at 1 ms). So the pressures are held to
    # 2 % of the swing: a physics check of the resumed run, while the row check above is what
    # catches a lost or repeated step.
    assert done.sizes["time"] == ref.sizes["time"] == SPH_ROWS
    t = ref["time"].values
    np.testing.assert_array_equal(done["time"].values, t)
    p, p_ref = done["pressure"].values[:, 0], ref["pressure"].values[:, 0]
    swing = np.nanmax(np.abs(p_ref - p_ref[0]))
    assert swing > 1e8
    assert np.nanmax(np.abs(p - p_ref)) <= 0.02 * swing, np.nanmax(np.abs(p - p_ref))
    assert [s for s, _ in run.snapshots] == [s for s, _ in store.open_run(server.data / "runs" / reference).snapshots]
    assert len(run.snapshots) == 2
    png = api.get(f"/runs/{killed}/plots/snapshots/1.png", params={"field": "rho"})
    assert png.status_code == 200 and png.content.startswith(b"\x89PNG")
    assert api.get(f"/runs/{killed}/plots/snapshots/2.png").status_code == 404
    assert api.get(f"/runs/{killed}/plots/snapshots/0.png", params={"field": "colour"}).status_code == 422
    # Diagnostics are rows at step ends, whose times carry the same round-off.
    diag, ref_diag = run.diagnostics.load(), store.open_run(server.data / "runs" / reference).diagnostics.load()
    assert diag.sizes["time"] == ref_diag.sizes["time"] and np.all(np.diff(diag["time"].values) > 0)
    # A diagnostics row is taken at the first step start at or after each k diagnostics_dt, so two
    # runs whose step sizes drift apart by round-off (measured 1e-8 relative early, 8e-4 near 1 ms in
    # a 2026-12-15 CI run, when the echoes set dt) give row times less than one step apart: bound
    # by the largest step of the two runs. The row counts above catch a lost or repeated step.
    step = max(float(diag["dt"].max()), float(ref_diag["dt"].max()))
    assert np.max(np.abs(diag["time"].values - ref_diag["time"].values)) < step


def test_shutdown_requeues_and_a_new_server_resumes(tmp_path, sph_compiled):
    data = tmp_path / "data"
    server = Server(data, "--workers", "1")
    try:
        run_id = server.client.post("/runs", json=SPH).json()["id"]
        checkpoint = data / "runs" / run_id / store.CHECKPOINT
        wait_for(lambda: checkpoint.is_file() and server.client.get(f"/runs/{run_id}").json()["progress"]["fraction"] > 0.05)
    finally:
        server.stop()  # SIGINT: the worker stops at its next chunk and gives the job back
    job = JobTable(data / "jobs.sqlite").get(run_id)
    assert job.status == "accepted" and job.message == "its worker shut down; queued again"
    again = Server(data, "--workers", "1")
    try:
        done = again.wait(run_id)
    finally:
        again.stop()
    assert done["status"] == "successful" and done["attempts"] == 2
    run = store.open_run(data / "runs" / run_id)
    assert run.attrs["resumes"] == 1 and run.gauges.sizes["time"] == SPH_ROWS
    assert np.all(np.diff(run.gauges["time"].values) > 0)
