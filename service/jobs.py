"""The job table: the one source of truth about runs (docs/design.md, "The service").

SQLite in WAL mode (``service.jobdb``), so the HTTP process and any number of worker processes
read and write it at once. Clients submit, read, cancel and delete jobs here; workers claim them
with leases (``service.leases``). The job record, its statuses and kinds of failure are in
``service.job``, the pagination cursors in ``service.cursors``.
"""

from __future__ import annotations

import json
import time
import uuid

from service.cursors import decode_cursor, encode_cursor
from service.job import STATUSES, TERMINAL, Job
from service.leases import Leases


class IdempotencyConflict(ValueError):
    """An ``Idempotency-Key`` reused with a different request body."""


class JobFinished(ValueError):
    """The job is already in a terminal status."""


class JobTable(Leases):
    """All access to the job table: the client side here, the worker side in ``Leases``, the
    connections in ``service.jobdb.JobDatabase``."""

    # --- submitting and reading -------------------------------------------------------------

    def submit(
        self,
        case: dict,
        case_hash: str,
        idempotency_key: str | None = None,
        request_hash: str | None = None,
        warnings: list[str] = (),
        estimate: dict | None = None,
    ) -> tuple[Job, bool]:
        """Queue a validated case (its JSON dict) with the warnings and the estimate
        (``service.checks.assess``) known before it runs.
        Returns ``(job, created)``; with an ``idempotency_key`` seen before (less than
        ``idempotency_ttl_s`` ago, and its job not deleted since) and the same ``request_hash``,
        the earlier job and ``created=False``; with another request hash,
        ``IdempotencyConflict``. An expired key is forgotten and used afresh."""
        now = time.time()
        with self._write() as db:
            if idempotency_key is not None:
                if self.idempotency_ttl_s is not None:
                    db.execute("DELETE FROM idempotency WHERE key = ? AND created < ?",
                               (idempotency_key, now - self.idempotency_ttl_s))
                row = db.execute(
                    "SELECT request_hash, job_id FROM idempotency WHERE key = ?", (idempotency_key,)
                ).fetchone()
                if row is not None:
                    if row["request_hash"] != request_hash:
                        raise IdempotencyConflict(
                            f"Idempotency-Key '{idempotency_key}' was used for another request body"
                        )
                    return self._get(db, row["job_id"]), False
            job_id = uuid.uuid4().hex
            db.execute(
                "INSERT INTO jobs (id, status, name, model, case_json, case_hash, created, updated, warnings, estimate)"
                " VALUES (?, 'accepted', ?, ?, ?, ?, ?, ?, ?, ?)",
                (job_id, case["name"], case.get("model", "sph"), json.dumps(case), case_hash, now, now,
                 json.dumps(list(warnings)), json.dumps(estimate or {})),
            )
            if idempotency_key is not None:
                db.execute(
                    "INSERT INTO idempotency (key, request_hash, job_id, created) VALUES (?, ?, ?, ?)",
                    (idempotency_key, request_hash, job_id, now),
                )
            return self._get(db, job_id), True

    def get(self, job_id: str) -> Job:
        with self._read() as db:
            return self._get(db, job_id)

    def list(
        self,
        status: str | None = None,
        name: str | None = None,
        limit: int = 50,
        cursor: str | None = None,
    ) -> tuple[list[Job], str | None]:
        """Newest first. Returns a page and the cursor of the next page (None on the last)."""
        where, args = [], []
        if status is not None:
            where.append("status = ?")
            args.append(status)
        if name is not None:
            where.append("name = ?")
            args.append(name)
        if cursor is not None:
            where.append("seq < ?")
            args.append(decode_cursor(cursor))
        sql = "SELECT * FROM jobs" + (" WHERE " + " AND ".join(where) if where else "")
        with self._read() as db:
            rows = db.execute(sql + " ORDER BY seq DESC LIMIT ?", (*args, limit + 1)).fetchall()
        jobs = [Job(**dict(r)) for r in rows[:limit]]
        return jobs, (encode_cursor(jobs[-1].seq) if len(rows) > limit else None)

    def counts(self) -> dict[str, int]:
        with self._read() as db:
            rows = db.execute("SELECT status, COUNT(*) AS n FROM jobs GROUP BY status").fetchall()
        return {s: 0 for s in STATUSES} | {r["status"]: r["n"] for r in rows}

    # --- cancelling -------------------------------------------------------------------------

    def cancel(self, job_id: str) -> Job:
        """A queued job is dismissed at once; a running one is asked to stop (its worker polls
        ``cancel_requested`` between chunks of steps). A finished job raises ``JobFinished``."""
        now = time.time()
        with self._write() as db:
            job = self._get(db, job_id)
            if job.status in TERMINAL:
                raise JobFinished(f"run {job_id} is already {job.status}")
            if job.status == "accepted":
                db.execute(
                    "UPDATE jobs SET status = 'dismissed', finished = ?, updated = ?, cancel_requested = 1,"
                    " message = 'cancelled before it started', version = version + 1 WHERE id = ?",
                    (now, now, job_id),
                )
            else:
                db.execute(
                    "UPDATE jobs SET cancel_requested = 1, updated = ?, version = version + 1 WHERE id = ?",
                    (now, job_id),
                )
            return self._get(db, job_id)

    # --- deleting ---------------------------------------------------------------------------

    def delete(self, job_id: str) -> bool:
        """Delete a job. A finished one, or a queued one (which no worker holds), goes at once
        with its idempotency keys: True. A running one is asked to stop and marked to be purged
        once it has (``purge``): False. Raises ``JobNotFound``."""
        with self._write() as db:
            job = self._get(db, job_id)
            if job.status in ("accepted", *TERMINAL):
                db.execute("DELETE FROM idempotency WHERE job_id = ?", (job_id,))
                db.execute("DELETE FROM jobs WHERE id = ?", (job_id,))
                return True
            db.execute("UPDATE jobs SET cancel_requested = 1, purge = 1, updated = ?, version = version + 1"
                       " WHERE id = ?", (time.time(), job_id))
            return False

    def due(self, retention_s: float | None) -> list[str]:
        """The finished jobs to delete: those marked ``purge``, and with ``retention_s`` those
        that finished longer ago than that."""
        where, args = "purge = 1", ()
        if retention_s is not None:
            where, args = "purge = 1 OR finished < ?", (time.time() - retention_s,)
        with self._read() as db:
            return [r["id"] for r in db.execute(
                f"SELECT id FROM jobs WHERE status IN ('successful', 'failed', 'dismissed') AND ({where})", args)]

    def remove(self, job_ids: list[str]) -> None:
        """Delete finished jobs with their idempotency keys, and forget the keys older than
        ``idempotency_ttl_s`` (writes only when there is something to delete)."""
        ttl = self.idempotency_ttl_s
        if not job_ids:
            if ttl is None:
                return
            with self._read() as db:
                if db.execute("SELECT 1 FROM idempotency WHERE created < ? LIMIT 1",
                              (time.time() - ttl,)).fetchone() is None:
                    return
        with self._write() as db:
            for job_id in job_ids:
                db.execute("DELETE FROM idempotency WHERE job_id = ?", (job_id,))
                db.execute("DELETE FROM jobs WHERE id = ? AND status IN ('successful', 'failed', 'dismissed')",
                           (job_id,))
            if ttl is not None:
                db.execute("DELETE FROM idempotency WHERE created < ?", (time.time() - ttl,))

    def durations(self) -> list[tuple[str, float]]:
        """(status, finished - started) of every finished job that started."""
        with self._read() as db:
            rows = db.execute("SELECT status, finished - started AS d FROM jobs WHERE finished IS NOT NULL"
                              " AND started IS NOT NULL").fetchall()
        return [(r["status"], r["d"]) for r in rows]

    def failures(self) -> dict[str, int]:
        """Failed jobs by kind of failure."""
        with self._read() as db:
            rows = db.execute("SELECT failure, COUNT(*) AS n FROM jobs WHERE status = 'failed' GROUP BY failure")
            return {r["failure"] or "unknown": r["n"] for r in rows}
