"""Executors: what runs the queued jobs of a job table.

Both have the same interface, ``start()`` / ``stop()``, and both take jobs from the table with a
lease, so the table stays the truth whichever executes:

* ``LocalExecutor``: N spawned worker processes on this machine (the embedded default); a dead
  worker is replaced, and its job is taken up again when its lease expires.
* ``DaskExecutor``: a dispatcher thread claims jobs and runs each as a task on a Dask
  distributed cluster; the tasks write into the same data folder (which the cluster's workers
  must share), report progress through a Dask ``Queue`` and poll a Dask ``Event`` for
  cancellation. The dispatcher heartbeats the leases and records how each task ended.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import threading
import time
import traceback

from service import lifetime, worker
from service.jobs import JobTable
from service.runner import Eta, Outcome, execute_job
from service.settings import Settings

log = logging.getLogger("axisph.executor")


class LocalExecutor:
    """``n`` worker processes, started with ``spawn`` and replaced when they die (the lease of a
    dead one's job is ended at once, so that the job shows as lost and the next free worker
    resumes it); each runs its kernels on cores / n Numba threads, so that threads x processes
    <= cores."""

    def __init__(self, settings: Settings, n: int):
        self.settings, self.n = settings, n
        self.table = JobTable(settings.db)
        self._ctx = multiprocessing.get_context("spawn")
        self.processes: list = []
        self._stop = threading.Event()
        self._watch = threading.Thread(target=self._supervise, name="workers", daemon=True)

    def health(self) -> dict:
        """``ok`` while every worker process lives (a dead one is replaced within a second)."""
        alive = [p.pid for p in self.processes if p.is_alive()]
        return {"status": "ok" if len(alive) == self.n else "down", "workers": self.n, "alive": alive}

    def _spawn(self):
        p = self._ctx.Process(
            target=worker.main,
            args=(str(self.settings.data), self.settings.lease_s, max(1, (os.cpu_count() or 1) // self.n), os.getpid()),
            name="axisph-worker",
        )
        p.start()
        return p

    def start(self) -> None:
        self.processes = [self._spawn() for _ in range(self.n)]
        self._watch.start()

    def _supervise(self) -> None:
        while not self._stop.wait(0.5):
            for i, p in enumerate(self.processes):
                if not p.is_alive() and not self._stop.is_set():
                    lost = self.table.expire(worker.owner_prefix(p.pid))
                    log.warning("worker %s exited with %s (%d jobs lost); starting another", p.pid, p.exitcode, lost)
                    self.processes[i] = self._spawn()

    def stop(self, timeout: float = 30.0) -> None:
        """SIGTERM every worker: a running job stops at its next chunk and is queued again."""
        self._stop.set()
        if self._watch.is_alive():
            self._watch.join()
        for p in self.processes:
            p.terminate()
        for p in self.processes:
            p.join(timeout)
            if p.is_alive():
                p.kill()


# Names of the Dask objects that carry progress and cancel requests.
PROGRESS_QUEUE = "axisph-progress"


def _cancel_event(job_id: str) -> str:
    return f"axisph-cancel-{job_id}"


def dask_task(job_id: str, case_json: dict, run_dir: str) -> Outcome:
    """What runs on a Dask worker: one job, with progress to the dispatcher's queue. Returns
    ``execute_job``'s ``Outcome``; infrastructure failures raise a plain ``RuntimeError``
    carrying the traceback (no solver classes cross to the dispatcher). A cancel is seen at the
    next chunk of steps (a task runs in a thread of the Dask worker, which no signal can
    interrupt: ``service.worker``'s immediate cancel of a build is for the local workers)."""
    from distributed import Event, Queue

    queue, cancel = Queue(PROGRESS_QUEUE), Event(_cancel_event(job_id))
    last, eta = [0.0, False], Eta()

    def progress(fraction, t, info):
        record = worker.progress_record(fraction, t, info, eta)
        if time.monotonic() - last[0] >= worker.PROGRESS_EVERY:
            queue.put({"id": job_id, **record})
            last[0] = time.monotonic()
            last[1] = cancel.is_set()

    try:
        return execute_job(case_json, run_dir, progress=progress, should_stop=lambda: last[1])
    except Exception:
        raise RuntimeError(traceback.format_exc()) from None


class DaskExecutor:
    """Runs the table's jobs on the Dask cluster at ``address`` (``tcp://host:port``), or on an
    existing ``distributed.Client``."""

    def __init__(self, settings: Settings, address=None, client=None):
        self.settings, self.address, self.client = settings, address, client
        self.table = JobTable(settings.db)
        self.owner = f"dask-{worker.owner_id()}"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._dispatch, name="dask-dispatch", daemon=True)
        self.inflight: dict = {}

    def start(self) -> None:
        from distributed import Client, Queue

        if self.client is None:
            self.client = Client(self.address)
        self._presence = lifetime.announce(self.settings.data)
        self._queue = Queue(PROGRESS_QUEUE, client=self.client)
        self._thread.start()

    def health(self) -> dict:
        """``ok`` while the dispatcher runs and the cluster answers."""
        up = self._thread.is_alive() and self.client is not None and self.client.status == "running"
        return {"status": "ok" if up else "down", "scheduler": self.address}

    def _slots(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def _dispatch(self) -> None:
        while not self._stop.wait(0.2):
            try:
                self._tick()
            except Exception:
                log.error("dask dispatcher: %s", traceback.format_exc())

    def _tick(self) -> None:
        from distributed import Event

        while len(self.inflight) < self._slots():
            job = self.table.claim(self.owner, self.settings.lease_s)
            if job is None:
                break
            run_dir = str(self.settings.run_dir(job.id).resolve())
            future = self.client.submit(dask_task, job.id, job.case, run_dir,
                                        key=f"axisph-{job.id}-{job.attempts}", pure=False)
            self.inflight[job.id] = future
        latest = {p["id"]: p for p in self._queue.get(batch=True)}
        for job_id, future in list(self.inflight.items()):
            if future.done():
                del self.inflight[job_id]
                try:
                    o = future.result()
                except Exception as exc:
                    log.error("dask task of job %s: %s", job_id, exc)
                    self.table.release(job_id, self.owner, "queued again after an infrastructure failure "
                                       "(the dispatcher's log has the traceback)")
                else:
                    self.table.finish(job_id, self.owner, o.status, o.message, o.summary, o.failure, o.warnings)
                continue
            cancel = self.table.heartbeat(job_id, self.owner, self.settings.lease_s, latest.get(job_id))
            if cancel:
                Event(_cancel_event(job_id), client=self.client).set()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        for job_id, future in self.inflight.items():
            future.cancel()
            self.table.release(job_id, self.owner, "the dispatcher shut down; queued again")
        self._presence.close()
        if self.address is not None:
            self.client.close()
