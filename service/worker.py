"""A worker process: claim a job, run it under a lease, record how it ended, repeat.

Workers are started with ``spawn`` (Numba and zarr are not fork-safe). While a job runs, a
``Lease`` renews the claim from a background thread, records progress, and answers the solver's
``should_stop`` poll: True when a cancel was requested or when the lease was lost (another
worker took the job over after this one stalled, so this one must stop writing).

A cancel acts within a second in every phase. The lease thread reads the job's cancel flag
every ``POLL_S``; a running solver sees it at its next chunk of steps (``runner`` phases: about
half a second). A job in a phase that does not poll is ended by the lease thread itself when no
raise has ended it ``GRACE_S`` after the cancel was seen: the results are closed as dismissed
(``runner.ResultsWriter.dismiss``, after which the main thread's writes are dropped) and the job is
recorded as dismissed (tried again at the next poll if the table was busy); the main thread then
unwinds where it can:

* building (or restoring) the model, Python and NumPy: the lease sends the main thread
  ``SIGUSR1``, whose handler raises ``runner.CancelRequested``; a raise that something swallows
  (a callback from C, code that clears the error) is raised again when the phase outlasts it by
  ``GRACE_S``;
* compiling kernels: no signal. A raise inside the compiler can land in one of llvmlite's
  callbacks from C++, which then hands LLVM a null result (a worker crashed so, with SIGSEGV).
  ``runner.compile_phases`` reports every compilation's start, and the cancel is
  raised there, in Python, before the next kernel's compilation begins.
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import sqlite3
import threading
import time
import uuid
from pathlib import Path

from service import lifetime
from service.job import Job
from service.jobs import JobTable
from service.runner import BUILDING, INFRASTRUCTURE, RESTORING, CancelRequested, Eta, Outcome, execute_job, results_warnings
from service.settings import LEASE_S, Settings

log = logging.getLogger("axisph.worker")

# Progress is written to the table at most this often (s): a few SSE events per second.
PROGRESS_EVERY = 0.25
# The cancel flag is read this often (s).
POLL_S = 0.2
# A cancel in a phase that does not poll and that no raise has ended after this long (s) is ended
# by the lease thread (module docstring).
GRACE_S = 0.25
# The phases in which a cancel signals the main thread (module docstring).
SIGNALLED = (BUILDING, RESTORING)


def owner_id() -> str:
    """Names a worker in the job table: ``owner_prefix`` and a random part."""
    return f"{owner_prefix(os.getpid())}{uuid.uuid4().hex[:8]}"


def owner_prefix(pid: int) -> str:
    """The start of the owner names of the worker process ``pid`` on this host."""
    return f"{socket.gethostname()}:{pid}:"


def progress_record(fraction: float, t: float, info: dict, eta: Eta) -> dict:
    """What ``JobTable.heartbeat`` records of a ``progress(fraction, t, info)`` call."""
    wall = float(info.get("wall_time", 0.0))
    return {"fraction": fraction, "t": t, "wall_time": wall, "eta": eta(fraction, wall),
            "info": {k: v for k, v in info.items() if isinstance(v, (int, float, str)) and k not in ("eta", "wall_time")}}


class Lease:
    """Holds one claimed job for as long as it runs (see the module docstring)."""

    def __init__(self, table: JobTable, job: Job, owner: str, lease_s: float, shutdown: threading.Event):
        self.table, self.job_id, self.owner, self.lease_s = table, job.id, owner, lease_s
        self.shutdown = shutdown
        self.cancel = False
        self.lost = False
        self.interrupted = False  # CancelRequested was raised
        self.ended = False  # the lease thread ended the cancelled run itself
        self.writer = None  # the run's runner.ResultsWriter, once the runner attaches it
        self._phase: str | None = None  # the runner's phase that does not poll, None in one that does
        self._cancel_seen: float | None = None
        self._raised = 0.0  # when the last CancelRequested was raised
        self._shown: str | None = None  # the phase shown in the progress info until the first chunk
        self._eta = Eta()
        self._pending: dict | None = None
        self._last_write = 0.0
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._main = threading.current_thread() is threading.main_thread()
        if self._main:
            self._previous = signal.signal(signal.SIGUSR1, self._on_signal)
        self._thread = threading.Thread(target=self._beat, name=f"lease-{job.id}", daemon=True)
        self._thread.start()

    # --- the lease thread ---------------------------------------------------------------------

    def _answer(self, answer: bool | None) -> None:
        if answer is None:
            self.lost = True
        elif answer:
            self.cancel = True
            if self._phase is not None:
                self._signal()
                now = time.monotonic()
                self._cancel_seen = self._cancel_seen or now
                if now - self._cancel_seen >= GRACE_S and not self.ended:
                    self._end()

    def _signal(self) -> None:
        """SIGUSR1 to the main thread while it builds the model and a raise is due."""
        if self._main and self._phase in SIGNALLED and self._raise_due():
            signal.pthread_kill(threading.main_thread().ident, signal.SIGUSR1)

    def _end(self) -> None:
        """End the cancelled run from the lease thread (module docstring). The job is recorded as
        dismissed even when its results could not be closed or read."""
        warnings = None
        if self.writer is not None:
            try:
                self.writer.dismiss()
                warnings = results_warnings(self.writer.run_dir)
            except Exception:
                log.exception("job %s: closing its results as dismissed failed", self.job_id)
        try:
            self.table.finish(self.job_id, self.owner, "dismissed", "cancelled on request", warnings=warnings)
        except sqlite3.Error as exc:  # tried again at the next poll
            log.warning("job %s: recording its cancel failed: %s", self.job_id, exc)
            return
        self.ended = True
        if self.writer is not None:  # (idempotent; and a writer attached meanwhile)
            self.writer.dismiss()
        log.info("job %s: cancelled; ended by its lease while the main thread is %s", self.job_id, self._shown)

    def _write(self) -> None:
        """One heartbeat. A failed one (the table busy or unreachable) is logged and the next
        one tries again; the run goes on while its lease lasts."""
        with self._lock:
            pending, self._pending = self._pending, None
            try:
                answer = self.table.heartbeat(self.job_id, self.owner, self.lease_s, pending)
            except sqlite3.Error as exc:
                log.warning("job %s: heartbeat failed: %s", self.job_id, exc)
                return
            finally:
                self._last_write = time.monotonic()
        self._answer(answer)

    def _beat(self) -> None:
        """The lease thread: a poll every ``POLL_S`` until the run ends. A poll that raises is
        logged and the next one tries again: a lease thread that died would leave the job with
        no heartbeat and its cancel unanswered."""
        while not self._done.wait(POLL_S):
            try:
                self._poll()
            except Exception:
                log.exception("job %s: a poll of its lease failed", self.job_id)

    def _poll(self) -> None:
        if self.ended:  # no job left in the table: only the main thread to unwind
            self._signal()
            return
        due = self.lease_s / 3.0 if self._pending is None else PROGRESS_EVERY
        if time.monotonic() - self._last_write >= due:
            self._write()
            return
        try:
            self._answer(self.table.poll(self.job_id, self.owner))
        except sqlite3.Error as exc:
            log.warning("job %s: reading its cancel flag failed: %s", self.job_id, exc)

    # --- the main thread ----------------------------------------------------------------------

    def _raise_due(self) -> bool:
        """No CancelRequested on its way: none raised yet, or the phase has outlasted the last one
        by ``GRACE_S`` (something swallowed it)."""
        return not self.interrupted or time.monotonic() - self._raised >= GRACE_S

    def _interrupt(self) -> None:
        self.interrupted, self._raised = True, time.monotonic()
        if self.writer is not None:
            self.writer.cancelled = True
        raise CancelRequested(f"run {self.job_id} cancelled")

    def _on_signal(self, signum, frame) -> None:
        if self._phase in SIGNALLED and self._raise_due():
            self._interrupt()

    def phase(self, text: str | None) -> None:
        """``runner`` phases: a phase that does not poll is ended by a cancel (module docstring),
        and is shown; a cancel already seen raises as one begins (each compilation's start)."""
        self._phase = text
        if text is not None and text != self._shown:
            self._shown = text
            self._pending = {"fraction": 0.0, "t": 0.0, "wall_time": 0.0, "info": {"phase": text}}
        if text is not None and self.cancel and self._raise_due():
            self._interrupt()

    def attach(self, writer) -> None:
        """``runner.execute``'s ``attach``: the run's writer, dismissed at once if the run ended."""
        self.writer = writer
        if self.ended:
            writer.dismiss()

    def progress(self, fraction: float, t: float, info: dict) -> None:
        self._pending = progress_record(fraction, t, info, self._eta)
        if time.monotonic() - self._last_write >= PROGRESS_EVERY:
            self._write()

    def should_stop(self) -> bool:
        return self.cancel or self.lost or self.shutdown.is_set()

    def close(self) -> None:
        self._phase = None
        self._done.set()
        self._thread.join()
        if self._main:  # (not back to the default action, which ends the process, for a late signal)
            signal.signal(signal.SIGUSR1, self._previous if self._previous != signal.SIG_DFL else signal.SIG_IGN)
        if self._pending is not None and not self.lost:
            self._write()


def run_claimed(table: JobTable, settings: Settings, job: Job, owner: str, shutdown: threading.Event) -> None:
    """Run one claimed job to its end and record the end in the table (``runner.Outcome``). A
    job stopped by ``shutdown`` (not by a cancel), or whose run raised an infrastructure error,
    is queued again, to resume from its checkpoint."""
    lease = Lease(table, job, owner, settings.lease_s, shutdown)
    try:
        outcome = execute_job(job.case, settings.run_dir(job.id), progress=lease.progress,
                              should_stop=lease.should_stop, phase=lease.phase, attach=lease.attach)
    except CancelRequested:
        outcome = Outcome("dismissed", "cancelled on request")
    except INFRASTRUCTURE as exc:
        lease.close()
        error_id = uuid.uuid4().hex[:16]
        log.error("job %s: infrastructure failure %s", job.id, error_id, exc_info=exc)
        table.release(job.id, owner, f"queued again after an infrastructure failure ({type(exc).__name__}, "
                                     f"error {error_id} in the worker's log)")
        return
    lease.close()
    if lease.ended:  # the lease thread recorded the end
        return
    if lease.lost:
        log.warning("job %s: lease lost; another worker holds it", job.id)
        return
    if outcome.status == "dismissed" and not lease.cancel:
        table.release(job.id, owner, "its worker shut down; queued again")
        return
    table.finish(job.id, owner, outcome.status, outcome.message, outcome.summary, outcome.failure, outcome.warnings)


def work(settings: Settings, poll_s: float = 0.2, stop: threading.Event | None = None, once: bool = False) -> None:
    """Claim and run jobs until ``stop`` is set (or, with ``once``, until the queue is empty)."""
    table = JobTable(settings.db)
    owner = owner_id()
    stop = stop or threading.Event()
    log.info("worker %s on %s", owner, settings.data)
    with lifetime.announce(settings.data):
        while not stop.is_set():
            job = table.claim(owner, settings.lease_s)
            if job is None:
                if once:
                    return
                stop.wait(poll_s)
                continue
            log.info("job %s (%s), attempt %d", job.id, job.name, job.attempts)
            run_claimed(table, settings, job, owner, stop)


def main(data: str, lease_s: float = LEASE_S, threads: int | None = None, parent: int | None = None) -> None:
    """Entry point of a worker process: runs until SIGTERM / SIGINT, or until the process
    ``parent`` (the server that spawned it) is gone: then it stops its job at the next chunk
    (queued again), and ends at once when that takes longer than a few seconds (the job's lease
    then expires and another worker resumes it). ``threads``: Numba threads of this worker's
    kernels (default all cores; with N workers on one machine, cores / N keeps threads x
    processes <= cores, docs/design.md, "Pitfalls")."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s[%(process)d] %(message)s")
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    if parent is not None:
        lifetime.exit_with_parent(parent, on_gone=stop.set, grace_s=5.0)
    import numba

    import solver  # noqa: F401  (import, once, before the first claim: a claimed job starts at once)
    import store  # noqa: F401

    if threads is not None:
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    work(Settings(data=Path(data), lease_s=lease_s), stop=stop)
