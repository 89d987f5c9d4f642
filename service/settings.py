"""Where a service keeps its state, and the limits it enforces."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from service.checks import Limits

# Refuse (422, before queuing) cases whose estimated size (service.checks.assess) exceeds these.
# The paper's shock case at its own resolution (10 particles per charge radius) has
# 529 000 particles (benchmarks/paper_domain.txt); the default allows ten times that. 16 GiB of
# estimated memory leaves room for two such runs on a 32 GiB machine.
MAX_PARTICLES = 5_000_000
MAX_MEMORY_BYTES = 16 * 2**30
# Values in a run's result series (rows x columns of every group): 8 MB of float64, about 25 MB
# as JSON. The library shock case writes 12 000; a fast tier at 1 us for 1 s, 10**6 a gauge.
MAX_VALUES = 1_000_000
MAX_SNAPSHOTS = 1000
# Estimated wall time of one run: a day (the library shock case at its own resolution is
# estimated at half an hour on two cores).
MAX_WALL_S = 24 * 3600.0
# Largest request body: a case is a few kilobytes of JSON.
MAX_BODY_BYTES = 2**20

# An Idempotency-Key answers the same run again for a day (a client retrying a lost answer does
# so within minutes), then it is forgotten and may be used afresh.
IDEMPOTENCY_TTL_S = 24 * 3600.0

# A worker renews its lease every LEASE_S / 3 s; a job whose worker stayed silent for LEASE_S is
# taken up by another. 30 s tolerates a worker blocked in a first Numba compilation.
LEASE_S = 30.0


@dataclass(frozen=True)
class Settings:
    data: Path
    token: str | None = None
    max_particles: int = MAX_PARTICLES
    max_memory_bytes: int = MAX_MEMORY_BYTES
    max_values: int = MAX_VALUES
    max_snapshots: int = MAX_SNAPSHOTS
    max_wall_s: float = MAX_WALL_S
    max_body_bytes: int = MAX_BODY_BYTES
    lease_s: float = LEASE_S
    # Finished runs older than this (s since they finished) are deleted with their folders; None
    # keeps them.
    retention_s: float | None = None
    idempotency_ttl_s: float = IDEMPOTENCY_TTL_S

    @property
    def db(self) -> Path:
        return self.data / "jobs.sqlite"

    @property
    def limits(self) -> Limits:
        return Limits(self.max_particles, self.max_memory_bytes, self.max_values, self.max_snapshots, self.max_wall_s)

    def run_dir(self, job_id: str) -> Path:
        return self.data / "runs" / job_id
