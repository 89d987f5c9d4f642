"""The worker side of the job table: leases (docs/design.md, "The service").

A worker *claims* a job with a lease (``lease_owner``, ``lease_expires``) and keeps it by
heartbeating; a job whose lease ran out (worker killed) is claimed again by the next worker,
which resumes it from its checkpoint, until it has been started ``MAX_ATTEMPTS`` times. Only the
lease holder writes a job's progress and its end.
"""

from __future__ import annotations

import json
import time
from typing import Any

from service.job import FAILURES, MAX_ATTEMPTS, TERMINAL, Job
from service.jobdb import JobDatabase


class Leases(JobDatabase):
    """Claiming, heartbeating, finishing and giving back jobs (``service.jobs.JobTable`` is this
    with the client side)."""

    def claim(self, owner: str, lease_s: float) -> Job | None:
        """Take the oldest queued job, or a running one whose lease expired, for ``lease_s``
        seconds (its message is cleared). An expired job that was asked to stop is dismissed
        instead, and one that has been started ``MAX_ATTEMPTS`` times is failed."""
        now = time.time()
        with self._write() as db:
            db.execute(
                "UPDATE jobs SET status = 'dismissed', finished = ?, updated = ?, lease_owner = NULL,"
                " message = 'cancelled; its worker stopped before it could confirm', version = version + 1"
                " WHERE status = 'running' AND lease_expires < ? AND cancel_requested = 1",
                (now, now, now),
            )
            db.execute(
                "UPDATE jobs SET status = 'failed', finished = ?, updated = ?, lease_owner = NULL,"
                " message = 'its worker was lost ' || attempts || ' times (last lease expired)',"
                " failure = 'infrastructure', version = version + 1"
                " WHERE status = 'running' AND lease_expires < ? AND attempts >= ?",
                (now, now, now, MAX_ATTEMPTS),
            )
            row = db.execute(
                "SELECT id FROM jobs WHERE status = 'accepted' OR (status = 'running' AND lease_expires < ?)"
                " ORDER BY seq LIMIT 1",
                (now,),
            ).fetchone()
            if row is None:
                return None
            db.execute(
                "UPDATE jobs SET status = 'running', lease_owner = ?, lease_expires = ?, updated = ?,"
                " started = COALESCE(started, ?), attempts = attempts + 1, message = NULL, eta = NULL,"
                " version = version + 1 WHERE id = ?",
                (owner, now + lease_s, now, now, row["id"]),
            )
            return self._get(db, row["id"])

    def poll(self, job_id: str, owner: str) -> bool | None:
        """Whether a cancel was requested (a read only, cheap enough to ask several times a
        second), or None when the lease is no longer ``owner``'s."""
        with self._read() as db:
            row = db.execute(
                "SELECT cancel_requested FROM jobs WHERE id = ? AND lease_owner = ? AND status = 'running'",
                (job_id, owner),
            ).fetchone()
        return None if row is None else bool(row["cancel_requested"])

    def expire(self, owner_prefix: str) -> int:
        """End at once the leases of the owners whose names start with ``owner_prefix`` (a worker
        process known to be dead): their jobs show as such and are taken up by the next claim,
        not a lease later. Returns how many."""
        now = time.time()
        with self._write() as db:
            cur = db.execute(
                "UPDATE jobs SET lease_expires = ?, updated = ?, version = version + 1"
                " WHERE status = 'running' AND substr(lease_owner, 1, ?) = ?",
                (now, now, len(owner_prefix), owner_prefix),
            )
            return cur.rowcount

    def heartbeat(
        self, job_id: str, owner: str, lease_s: float, progress: dict[str, Any] | None = None
    ) -> bool | None:
        """Extend the lease, and record ``progress`` ({fraction, t, wall_time, eta, info}) when
        given; the recorded fraction and time never go down (a resumed run repeats what its lost
        attempt did after the checkpoint). Returns whether a cancel was requested, or None when
        the lease is no longer ``owner``'s (it expired and another worker took the job): the
        caller must stop writing."""
        now = time.time()
        with self._write() as db:
            if progress is None:
                row = db.execute(
                    "UPDATE jobs SET lease_expires = ? WHERE id = ? AND lease_owner = ? AND status = 'running'"
                    " RETURNING cancel_requested",
                    (now + lease_s, job_id, owner),
                ).fetchone()
            else:
                row = db.execute(
                    "UPDATE jobs SET lease_expires = ?, updated = ?, fraction = MAX(fraction, ?),"
                    " sim_time = MAX(sim_time, ?), wall_time = ?, eta = ?, info = ?, version = version + 1"
                    " WHERE id = ? AND lease_owner = ? AND status = 'running' RETURNING cancel_requested",
                    (
                        now + lease_s,
                        now,
                        float(progress["fraction"]),
                        float(progress["t"]),
                        float(progress["wall_time"]),
                        progress.get("eta"),
                        json.dumps(progress.get("info", {})),
                        job_id,
                        owner,
                    ),
                ).fetchone()
        return None if row is None else bool(row["cancel_requested"])

    def finish(
        self,
        job_id: str,
        owner: str,
        status: str,
        message: str | None = None,
        summary: dict | None = None,
        failure: str | None = None,
        warnings: list[str] | None = None,
    ) -> bool:
        """Record the end of a run by the lease holder: a failed one with its kind of ``failure``
        (``FAILURES``), and the ``warnings`` of its results when given. False when the lease was
        lost."""
        if status not in TERMINAL:
            raise ValueError(f"status must be one of {TERMINAL}, not {status!r}")
        if (failure is not None) != (status == "failed") or failure not in (None, *FAILURES):
            raise ValueError(f"a failed run needs a failure of {FAILURES}, another none; got {status!r}, {failure!r}")
        now = time.time()
        fraction = "1.0" if status == "successful" else "fraction"
        with self._write() as db:
            cur = db.execute(
                f"UPDATE jobs SET status = ?, message = ?, summary = ?, failure = ?, warnings = COALESCE(?, warnings),"
                f" finished = ?, updated = ?, fraction = {fraction}, eta = NULL, lease_owner = NULL, lease_expires = NULL,"
                " version = version + 1 WHERE id = ? AND lease_owner = ? AND status = 'running'",
                (status, message, json.dumps(summary) if summary is not None else None, failure,
                 json.dumps(warnings) if warnings is not None else None, now, now, job_id, owner),
            )
            return cur.rowcount == 1

    def release(self, job_id: str, owner: str, message: str) -> bool:
        """Give a job back after an infrastructure failure: it is queued again (and resumes from
        its checkpoint), or failed when it has been started ``MAX_ATTEMPTS`` times."""
        now = time.time()
        with self._write() as db:
            cur = db.execute(
                "UPDATE jobs SET status = CASE WHEN attempts >= ? THEN 'failed' ELSE 'accepted' END,"
                " failure = CASE WHEN attempts >= ? THEN 'infrastructure' ELSE NULL END,"
                " finished = CASE WHEN attempts >= ? THEN ? ELSE NULL END, message = ?, updated = ?,"
                " eta = NULL, lease_owner = NULL, lease_expires = NULL, version = version + 1"
                " WHERE id = ? AND lease_owner = ? AND status = 'running'",
                (MAX_ATTEMPTS, MAX_ATTEMPTS, MAX_ATTEMPTS, now, message, now, job_id, owner),
            )
            return cur.rowcount == 1
