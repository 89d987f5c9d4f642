"""The SQLite database of the job table: its schema, connections and transactions.

WAL mode, so the HTTP process and any number of worker processes read and write it at once.
Every write is one ``BEGIN IMMEDIATE`` transaction (``_write``).
"""

from __future__ import annotations

import sqlite3
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from service.job import Job, JobNotFound

_SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    id TEXT UNIQUE NOT NULL,
    status TEXT NOT NULL,
    name TEXT NOT NULL,
    model TEXT NOT NULL,
    case_json TEXT NOT NULL,
    case_hash TEXT NOT NULL,
    created REAL NOT NULL,
    updated REAL NOT NULL,
    started REAL,
    finished REAL,
    lease_owner TEXT,
    lease_expires REAL,
    attempts INTEGER NOT NULL DEFAULT 0,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    fraction REAL NOT NULL DEFAULT 0,
    sim_time REAL NOT NULL DEFAULT 0,
    wall_time REAL NOT NULL DEFAULT 0,
    info TEXT NOT NULL DEFAULT '{}',
    message TEXT,
    summary TEXT,
    version INTEGER NOT NULL DEFAULT 1,
    failure TEXT,
    warnings TEXT NOT NULL DEFAULT '[]',
    eta REAL,
    purge INTEGER NOT NULL DEFAULT 0,
    estimate TEXT NOT NULL DEFAULT '{}'
);
CREATE INDEX IF NOT EXISTS jobs_status ON jobs (status, seq);
CREATE TABLE IF NOT EXISTS idempotency (
    key TEXT PRIMARY KEY,
    request_hash TEXT NOT NULL,
    job_id TEXT NOT NULL,
    created REAL NOT NULL
);
"""


class JobDatabase:
    """The connections to the job table. Cheap to create; each call opens its own connection, so
    one object serves many threads, and every process opens its own."""

    def __init__(self, path: str | Path, idempotency_ttl_s: float | None = None):
        self.path = Path(path)
        self.idempotency_ttl_s = idempotency_ttl_s
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)
            have = {row["name"] for row in db.execute("PRAGMA table_info(jobs)")}
            for column, kind in (("failure", "TEXT"), ("warnings", "TEXT NOT NULL DEFAULT '[]'"), ("eta", "REAL"),
                                 ("purge", "INTEGER NOT NULL DEFAULT 0"), ("estimate", "TEXT NOT NULL DEFAULT '{}'")):
                if column not in have:  # a table made by an earlier version
                    db.execute(f"ALTER TABLE jobs ADD COLUMN {column} {kind}")

    def _connect(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        db.row_factory = sqlite3.Row
        db.execute("PRAGMA synchronous=NORMAL")
        db.execute("PRAGMA busy_timeout=30000")
        return db

    @contextmanager
    def _read(self) -> Iterator[sqlite3.Connection]:
        db = self._connect()
        try:
            yield db
        finally:
            db.close()

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        db = self._connect()
        try:
            db.execute("BEGIN IMMEDIATE")
            try:
                yield db
            except BaseException:
                db.execute("ROLLBACK")
                raise
            db.execute("COMMIT")
        finally:
            db.close()

    @staticmethod
    def _get(db: sqlite3.Connection, job_id: str) -> Job:
        row = db.execute("SELECT * FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise JobNotFound(job_id)
        return Job(**dict(row))
