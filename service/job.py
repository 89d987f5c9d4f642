"""A job as the table stores it and the API shows it (docs/design.md, "The service").

Statuses are those of OGC API - Processes: ``accepted`` (queued), ``running``, ``successful``,
``failed``, ``dismissed`` (cancelled). ``version`` grows with every visible change of a job, and
is the id of its Server-Sent Events.

A failed job says why in ``failure`` (``FAILURES``): the case (refused when it was built), the
solver (its verdict: a blow-up, ``time.max_steps``), an internal error (a bug: the worker's log
has the traceback under the error id of the message), or the infrastructure (a lost worker, a
crash of the machine's resources) after ``MAX_ATTEMPTS`` starts. Only the last is retried: the
others would fail the same way again. ``message`` is replaced at every change of status, and
``progress`` never goes back: a resumed run reports nothing new until it passes what its lost
attempt had reached.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Any

STATUSES = ("accepted", "running", "successful", "failed", "dismissed")
TERMINAL = ("successful", "failed", "dismissed")

FAILURES = ("case", "solver", "internal", "infrastructure")

# How many times a job is started before infrastructure failures (a lost worker, a crash that
# is not the solver's verdict) fail it for good.
MAX_ATTEMPTS = 3


class JobNotFound(LookupError):
    """No job with this id."""


@dataclass(frozen=True)
class Job:
    seq: int
    id: str
    status: str
    name: str
    model: str
    case_json: str
    case_hash: str
    created: float
    updated: float
    started: float | None
    finished: float | None
    lease_owner: str | None
    lease_expires: float | None
    attempts: int
    cancel_requested: int
    fraction: float
    sim_time: float
    wall_time: float
    info: str
    message: str | None
    summary: str | None
    version: int
    failure: str | None
    warnings: str
    eta: float | None
    purge: int
    estimate: str

    @property
    def case(self) -> dict:
        return json.loads(self.case_json)

    @property
    def lease_expired(self) -> bool:
        """Running on a worker that stopped renewing its lease (killed, or its machine gone):
        the next free worker takes it up."""
        return self.status == "running" and self.lease_expires is not None and self.lease_expires < time.time()

    @property
    def state(self) -> str:
        """The status in words: ``running (lease expired, will be resumed)`` for a lost worker's
        job, ``failed (case)`` with the kind of failure."""
        if self.lease_expired:
            return f"running (lease expired, will be {'resumed' if self.attempts < MAX_ATTEMPTS else 'failed'})"
        if self.status == "failed" and self.failure:
            return f"failed ({self.failure})"
        return self.status

    def to_json(self) -> dict[str, Any]:
        """The job as the API shows it (an OGC ``statusInfo`` with progress details)."""
        return {
            "id": self.id,
            "status": self.status,
            "state": self.state,
            "name": self.name,
            "model": self.model,
            "case_hash": self.case_hash,
            "created": _iso(self.created),
            "updated": _iso(self.updated),
            "started": _iso(self.started),
            "finished": _iso(self.finished),
            "attempts": self.attempts,
            "worker": None if self.lease_expired else self.lease_owner,
            "cancel_requested": bool(self.cancel_requested),
            "progress": {
                "fraction": self.fraction,
                "percent": int(100 * self.fraction),  # never 100 before the end
                "t": self.sim_time,
                "wall_time": self.wall_time,
                "eta": self.eta if self.status == "running" and not self.lease_expired else None,
                "info": json.loads(self.info),
            },
            "message": self.message,
            "failure": self.failure,
            "warnings": json.loads(self.warnings),
            "summary": json.loads(self.summary) if self.summary else None,
            "estimate": json.loads(self.estimate),
        }


def _iso(t: float | None) -> str | None:
    if t is None:
        return None
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int(t % 1 * 1000):03d}Z"
