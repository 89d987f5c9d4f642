"""The job commands: ``submit``, ``status``, ``cancel``, ``fetch``, ``plot`` and ``sweep``, over the
API (``service.cli.api``: a server at ``--url``, else in-process over ``--data``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cases
from service import settings as defaults
from service.cli.api import call, client, wait
from service.cli.errors import RequestFailed
from service.cli.options import case_body, overrides, targets
from service.cli.words import status_line


def cmd_submit(args) -> int:
    body = {"case": case_body(args.case), "set": overrides(args.set) | targets(args.accuracy)}
    headers = {"Idempotency-Key": args.idempotency_key} if args.idempotency_key else {}
    local = None if args.url else Path(args.data)
    if args.wait and local is not None:
        from service.lifetime import executor_present

        if not executor_present(local):
            raise RequestFailed(3, f"--wait: no server (--url) and no worker on {local}, so nothing would run the "
                                   f"job; start `axisph serve --data {local}` or `axisph worker --data {local}` first")
    with client(args) as http:
        job = call(http, "POST", "/runs", json=body, headers=headers).json()
        print(job["id"])
        if args.wait:
            job = wait(http, job["id"], args.quiet, data=local)
            print(status_line(job))
            return 0 if job["status"] == "successful" else 1
    return 0


def cmd_status(args) -> int:
    with client(args) as http:
        if args.id:
            job = call(http, "GET", f"/runs/{args.id}").json()
            print(json.dumps(job, indent=2) if args.json else status_line(job))
            return 0
        params = {"limit": args.limit} | ({"status": args.status} if args.status else {})
        page = call(http, "GET", "/runs", params=params).json()
        for job in page["runs"]:
            print(status_line(job))
    return 0


def cmd_cancel(args) -> int:
    with client(args) as http:
        print(status_line(call(http, "POST", f"/runs/{args.id}/cancel").json()))
    return 0


def cmd_fetch(args) -> int:
    params = {"format": args.format, "every": args.every}
    params |= {k: v for k, v in (("t0", args.t0), ("t1", args.t1), ("name", args.name)) if v is not None}
    with client(args) as http:
        data = call(http, "GET", f"/runs/{args.id}/{args.group}", params=params).content
    return write(data, args.output)


def cmd_plot(args) -> int:
    with client(args) as http:
        data = call(http, "GET", f"/runs/{args.id}/plots/{args.group}.png").content
    return write(data, args.output or f"{args.id}-{args.group}.png")


def write(data: bytes, output: str | None) -> int:
    """``data`` to the file ``output``, or to stdout (none, or ``-``)."""
    if output is None or output == "-":
        sys.stdout.buffer.write(data)
        sys.stdout.flush()
    else:
        Path(output).write_bytes(data)
        print(output, file=sys.stderr)
    return 0


def cmd_sweep(args) -> int:
    """Queue a sweep (``POST /sweeps``): one run per value of ``--vary key=v1,v2,...``, and wait
    for all of them; without ``--url`` they run on an executor started here (Dask with
    ``--dask``, else local workers)."""
    key, sep, values = args.vary.partition("=")
    if not sep or not values:
        raise cases.CaseError([("--vary", f"'{args.vary}' is not key.path=v1,v2,...")])
    points = [v.strip() for v in values.split(",") if v.strip()]
    executor = None
    if not args.url:
        from service.executors import DaskExecutor, LocalExecutor

        settings = defaults.Settings(data=Path(args.data), lease_s=args.lease)
        executor = DaskExecutor(settings, address=args.dask) if args.dask else LocalExecutor(settings, args.workers)
    body = {"case": case_body(args.case), "set": overrides(args.set), "vary": {key: points}}
    with client(args) as http:
        sweep = call(http, "POST", "/sweeps", json=body).json()
        print(f"sweep {sweep['id']}", file=sys.stderr)
        if executor is not None:
            executor.start()
        try:
            jobs = [wait(http, run["id"], quiet=True) for run in sweep["runs"]]
        finally:
            if executor is not None:
                executor.stop()
    print(f"{key:>24}  {'run':<32}  status      peaks")
    for value, job in zip(points, jobs):
        peaks = (job.get("summary") or {}).get("gauges") or {}
        print(f"{value:>24}  {job['id']}  {job['status']:<10}  {json.dumps(peaks)}")
    return 0 if all(j["status"] == "successful" for j in jobs) else 1
