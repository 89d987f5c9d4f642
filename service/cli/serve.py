"""The commands that start the service: ``serve`` (the API and its workers) and ``worker``."""

from __future__ import annotations

from pathlib import Path

from service import settings as defaults


def settings(args) -> defaults.Settings:
    """The service's settings from ``serve``'s options (``args.token``: --token, else
    $AXISPH_TOKEN, as ``service.cli.main`` resolves it)."""
    return defaults.Settings(
        data=Path(args.data),
        token=args.token,
        max_particles=args.max_particles,
        max_memory_bytes=int(args.max_memory_gib * 2**30),
        max_values=args.max_values,
        max_snapshots=args.max_snapshots,
        max_wall_s=args.max_wall_hours * 3600.0,
        lease_s=args.lease,
        retention_s=args.retention_days * 86400.0 if args.retention_days is not None else None,
        idempotency_ttl_s=args.idempotency_ttl_hours * 3600.0,
    )


def cmd_serve(args) -> int:
    from service.server import serve

    serve(settings(args), args.host, args.port, args.workers, args.dask)
    return 0


def cmd_worker(args) -> int:
    from service import worker

    worker.main(args.data, args.lease, args.threads)
    return 0
