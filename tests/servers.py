"""A real ``axisph serve`` process on 127.0.0.1 for the tests (``Server``), the runs they submit
to it (``QUICK``, ``SPH``) and the waits on it; the servers themselves are the session fixtures of
``tests/conftest.py``."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx

AXISPH = str(Path(sys.executable).with_name("axisph"))

# A fast job: the empirical tier of the library shock case (1001 rows, well under a second).
QUICK = {"case": "shock-tnt-8.3kg", "set": {"model": "empirical"}}


# A small SPH run: the library charge in a closed 1 m x 2 m tank (5 particles per radius, ~4400
# particles, ~350 steps; the shock passes the 0.5 m gauge at 0.22 ms, then the walls' echoes). It
# lasts several seconds of wall time on an idle 2-core machine (the solver does ~0.3 M
# particle-steps/s, benchmarks/throughput.txt), i.e. many chunks of steps: long enough to be
# cancelled or killed, with two snapshots and frequent checkpoints. (At 3 per radius it finished
# in under a second once the solver got faster, before the tests could interrupt it.)
# SPH_ROWS: its gauge rows, t = 0, 1 us, ..., 1 ms.
SPH = {
    "case": "shock-tnt-8.3kg",
    "set": {"resolution.particles_per_radius": 5, "domain.r_max": 1.0, "domain.z_min": -1.0, "domain.z_max": 1.0,
            "time.t_end": 1.0e-3, "output.checkpoint_every": 0.2, "gauges.0.r": 0.5,
            "output.snapshot_times": [2.0e-4, 6.0e-4],
            # The volume adaptive scheme is off here: a resumed run repeats the uninterrupted one
            # only to round-off (~1e-10, see tests/store/test_store_resume.py), and the split/merge
            # thresholds can turn that into a different particle set, i.e. a macroscopically
            # different (equally valid) history -- measured 1.4 MPa of 15 MPa at 1 ms in one CI run.
            # These tests are about the job machinery: rows neither lost nor repeated.
            "numerics.vas.enabled": False},
}
SPH_ROWS = 1001


TOKEN = "a-secret-token"


def wait_for(predicate, timeout=300.0, what=""):
    """Poll ``predicate`` (often: every 20 ms) until it returns something true; return that."""
    deadline = time.monotonic() + timeout
    while not (value := predicate()):
        if time.monotonic() > deadline:
            raise TimeoutError(what)
        time.sleep(0.02)
    return value


def sse_events(client, run_id):
    """Every event of a run's stream until it ends: (event, id, data) tuples."""
    events, current = [], {}
    with client.stream("GET", f"/runs/{run_id}/events", timeout=120) as response:
        assert response.status_code == 200
        assert response.headers["content-type"].startswith("text/event-stream")
        for line in response.iter_lines():
            if line.startswith(":"):
                continue
            if line == "":
                if "data" in current:
                    events.append((current.get("event"), current.get("id"), json.loads(current["data"])))
                    if current.get("event") == "status":
                        break
                current = {}
                continue
            key, _, value = line.partition(": ")
            current[key] = value
    return events


class Server:
    """``axisph serve --port 0`` on ``data``: its URL is the one it prints."""

    def __init__(self, data: Path, *args: str, token: str | None = None, env: dict | None = None):
        self.data = data
        env = dict(os.environ, AXISPH_TOKEN=token or "", **(env or {}))
        self.log_path = data.parent / f"server-{data.name}-{time.monotonic_ns()}.log"
        self.log = open(self.log_path, "wb")
        self.process = subprocess.Popen(
            [AXISPH, "serve", "--port", "0", "--data", str(data), *args],
            stdout=self.log, stderr=subprocess.STDOUT, env=env, start_new_session=True,
        )
        found = wait_for(lambda: re.search(r"listening on (http://\S+)", self.logs()) or self.process.poll() is not None,
                         timeout=60, what="the server printed no URL")
        if self.process.poll() is not None:
            raise RuntimeError(f"server did not start:\n{self.logs()}")
        self.url = found.group(1)
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self.client = httpx.Client(base_url=self.url, headers=headers, timeout=30.0)
        wait_for(lambda: self._healthy(), timeout=60, what=f"the server at {self.url} did not answer")

    def _healthy(self) -> bool:
        try:
            return self.client.get("/health").json()["status"] == "ok"
        except httpx.TransportError:
            return False

    def logs(self) -> str:
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text(errors="replace")

    def wait(self, run_id: str, timeout: float = 120.0) -> dict:
        deadline = time.monotonic() + timeout
        while True:
            job = self.client.get(f"/runs/{run_id}").json()
            if job["status"] in ("successful", "failed", "dismissed"):
                return job
            if time.monotonic() > deadline:
                raise TimeoutError(f"run {run_id} still {job['status']} after {timeout} s:\n{self.logs()}")
            time.sleep(0.1)

    def stop(self) -> None:
        self.client.close()
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)  # the server and its workers
                self.process.wait()
        self.log.close()
