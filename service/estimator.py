"""The API's helper process: ``service.checks.assess`` (which imports the solver, and so Numba)
run outside the HTTP process (docs/design.md, "Pitfalls").

One spawned child answers one request at a time over a pipe. It is started with the app and
restarted when it dies (within ``POLL_S``, or by the next request, which is then answered by the
new one); while it is down, ``alive()`` is False and ``/health`` says ``degraded``. It exits when
the pipe closes or the server is gone (``service.lifetime``).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
import traceback
import uuid

import cases

log = logging.getLogger("axisph.estimator")

POLL_S = 0.5
TIMEOUT_S = 60.0  # the longest an assessment may take (a dry build of a few million particles)


class EstimatorUnavailable(RuntimeError):
    """The helper did not answer (it died twice, or took longer than ``TIMEOUT_S``)."""


def _serve(conn, parent: int) -> None:
    """The child: answer ``(case_json, max_particles)`` requests with ``("ok", assessment)``,
    ``("case", errors)`` or ``("error", error_id)`` until the pipe closes."""
    from service.lifetime import exit_with_parent

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s[%(process)d] %(message)s")
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C for the server: it ends when its pipe closes
    exit_with_parent(parent, grace_s=0.0)
    from service.checks import assess

    while True:
        try:
            request = conn.recv()
        except EOFError:
            return
        try:
            answer = ("ok", assess(*request))
        except cases.CaseError as exc:
            answer = ("case", exc.errors)
        except Exception:
            error_id = uuid.uuid4().hex[:16]
            log.error("error %s assessing a case:\n%s", error_id, traceback.format_exc())
            answer = ("error", error_id)
        conn.send(answer)


class Estimator:
    """``estimator(case_json, max_particles)`` -> ``service.checks.assess``'s answer, computed in
    the helper process; a case it refuses raises ``cases.CaseError``, a helper that cannot
    answer ``EstimatorUnavailable``."""

    def __init__(self) -> None:
        self._ctx = multiprocessing.get_context("spawn")
        self._lock = threading.Lock()
        self._process = None
        self._conn = None
        self._closed = threading.Event()
        self._watch = threading.Thread(target=self._supervise, name="estimator-watch", daemon=True)

    def start(self) -> None:
        with self._lock:
            self._spawn()
        self._watch.start()

    def _spawn(self) -> None:
        ours, theirs = self._ctx.Pipe()
        self._process = self._ctx.Process(target=_serve, args=(theirs, os.getpid()), name="axisph-estimator",
                                          daemon=True)
        self._process.start()
        theirs.close()
        self._conn = ours
        log.info("estimator helper started, pid %d", self._process.pid)

    def _restart(self) -> None:
        log.warning("estimator helper %s exited with %s; starting another", self._process.pid, self._process.exitcode)
        self._conn.close()
        self._process.join(1.0)
        self._spawn()

    def _supervise(self) -> None:
        while not self._closed.wait(POLL_S):
            with self._lock:
                if not self._closed.is_set() and not self._process.is_alive():
                    self._restart()

    def alive(self) -> bool:
        return self._process is not None and self._process.is_alive()

    @property
    def pid(self) -> int | None:
        return self._process.pid if self._process is not None else None

    def __call__(self, case_json: dict, max_particles: int) -> dict:
        with self._lock:
            for attempt in (1, 2):
                if not self._process.is_alive():
                    self._restart()
                try:
                    self._conn.send((case_json, max_particles))
                    if not self._conn.poll(TIMEOUT_S):
                        self._process.kill()
                        raise EstimatorUnavailable(f"the estimator took longer than {TIMEOUT_S:g} s")
                    kind, value = self._conn.recv()
                    break
                except (EOFError, OSError):  # it died while answering: once more, on a new one
                    self._process.join(1.0)
                    if attempt == 2:
                        raise EstimatorUnavailable("the estimator helper died twice on this request") from None
        if kind == "case":
            raise cases.CaseError([tuple(e) for e in value])
        if kind == "error":
            raise EstimatorUnavailable(f"the estimator failed (error {value} in the server's log)")
        return value

    def close(self) -> None:
        self._closed.set()
        with self._lock:
            if self._process is not None:
                self._conn.close()  # the child's recv ends
                self._process.join(5.0)
                if self._process.is_alive():
                    self._process.kill()
