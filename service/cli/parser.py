"""The options of every command (argparse): the command line's one table, in the order ``--help``
lists them: the commands of this process, the service's, the job commands."""

from __future__ import annotations

import argparse

from service import settings as defaults
from service.cli import local, runs, serve
from service.cli.environment import Environment
from service.cli.options import positive
from service.job import STATUSES

GROUPS = ["gauges", "bubbles", "diagnostics"]


def parser(env: Environment) -> argparse.ArgumentParser:
    """The ``axisph`` parser; ``env`` gives the defaults of --data and (named in the help) --token."""
    import service.cli

    p = argparse.ArgumentParser(prog="axisph", description=service.cli.__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    _local_commands(sub)
    _service_commands(sub, env)
    _job_commands(sub, env)
    _fetch_plot_sweep(sub, env)
    return p


def accuracy_option(q) -> None:
    q.add_argument("--accuracy", action="append", metavar="QUANTITY=TARGET",
                   help="the error the case needs, e.g. peak=5%% or collapse_time=0.02 (repeat, or comma-separated): "
                        "the cheapest model and resolution that meet it are picked (README, 'Accuracy targets')")


def job_options(q, env: Environment, data: bool = True) -> None:
    q.add_argument("--url", help="server URL (default: the API in-process over --data)")
    q.add_argument("--token", help="API token (default: $AXISPH_TOKEN)")
    if data:
        q.add_argument("--data", default=env.data, help=f"data folder of the local job table (default {env.data})")


def _local_commands(sub) -> None:
    q = sub.add_parser("run", help="run a case here, with a progress bar")
    q.add_argument("case", help="library case name or TOML file")
    q.add_argument("--out", help="run folder (required unless --dry-run)")
    q.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a case field")
    q.add_argument("--plot", action="store_true", help="write OUT/gauges.png")
    q.add_argument("--resume", action="store_true", help="continue OUT from its checkpoint")
    q.add_argument("--overwrite", action="store_true", help="replace what OUT holds")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.add_argument("--dry-run", action="store_true", help="print the estimate (size, steps, wall time, error band) "
                                                          "and stop")
    accuracy_option(q)
    q.set_defaults(func=local.cmd_run)

    q = sub.add_parser("estimate", help="size, steps, wall time and expected error of a case, before running it")
    q.add_argument("case", help="library case name or TOML file")
    q.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a case field")
    accuracy_option(q)
    q.set_defaults(func=local.cmd_estimate)

    q = sub.add_parser("cases", help="list the case library, or show one case")
    q.add_argument("name", nargs="?")
    q.set_defaults(func=local.cmd_cases)


def _service_commands(sub, env: Environment) -> None:
    q = sub.add_parser("serve", help="start the API and its workers")
    q.add_argument("--host", default="127.0.0.1")
    q.add_argument("--port", type=int, default=8000, help="0: a free port (the URL printed says which)")
    q.add_argument("--data", default=env.data)
    q.add_argument("--workers", type=int, default=1, help="worker processes (threads x processes <= cores)")
    q.add_argument("--dask", metavar="ADDRESS", help="run jobs on this Dask scheduler instead of local workers")
    q.add_argument("--token", help="require this bearer token on every route but /health (default $AXISPH_TOKEN)")
    q.add_argument("--max-particles", type=int, default=defaults.MAX_PARTICLES)
    q.add_argument("--max-memory-gib", type=float, default=defaults.MAX_MEMORY_BYTES / 2**30)
    q.add_argument("--max-values", type=int, default=defaults.MAX_VALUES, help="values in a run's result series")
    q.add_argument("--max-snapshots", type=int, default=defaults.MAX_SNAPSHOTS)
    q.add_argument("--max-wall-hours", type=float, default=defaults.MAX_WALL_S / 3600,
                   help="estimated wall time of one run")
    q.add_argument("--lease", type=float, default=defaults.LEASE_S, help="job lease, s")
    q.add_argument("--retention-days", type=positive,
                   help="delete finished runs (job record and folder) this long after they finished (default: keep)")
    q.add_argument("--idempotency-ttl-hours", type=positive, default=defaults.IDEMPOTENCY_TTL_S / 3600,
                   help="how long an Idempotency-Key answers the same run again")
    q.set_defaults(func=serve.cmd_serve)

    q = sub.add_parser("worker", help="run queued jobs of a data folder")
    q.add_argument("--data", default=env.data)
    q.add_argument("--lease", type=float, default=defaults.LEASE_S)
    q.add_argument("--threads", type=int, help="Numba threads (default: all cores)")
    q.set_defaults(func=serve.cmd_worker)


def _job_commands(sub, env: Environment) -> None:
    q = sub.add_parser("submit", help="queue a run")
    q.add_argument("case")
    q.add_argument("--set", action="append", metavar="KEY.PATH=VALUE")
    q.add_argument("--wait", action="store_true", help="wait for the run to end")
    accuracy_option(q)
    q.add_argument("--idempotency-key")
    q.add_argument("--quiet", action="store_true")
    job_options(q, env)
    q.set_defaults(func=runs.cmd_submit)

    q = sub.add_parser("status", help="one run, or the latest runs")
    q.add_argument("id", nargs="?")
    q.add_argument("--status", choices=STATUSES)
    q.add_argument("--limit", type=int, default=20)
    q.add_argument("--json", action="store_true")
    job_options(q, env)
    q.set_defaults(func=runs.cmd_status)

    q = sub.add_parser("cancel", help="stop a run, keeping what it wrote")
    q.add_argument("id")
    job_options(q, env)
    q.set_defaults(func=runs.cmd_cancel)

def _fetch_plot_sweep(sub, env: Environment) -> None:
    q = sub.add_parser("fetch", help="a run's time series")
    q.add_argument("id")
    q.add_argument("group", choices=GROUPS)
    q.add_argument("--format", choices=["json", "csv", "netcdf"], default="json")
    q.add_argument("--name", action="append", help="gauge or bubble name (repeat)")
    q.add_argument("--t0", type=float)
    q.add_argument("--t1", type=float)
    q.add_argument("--every", type=int, default=1)
    q.add_argument("-o", "--output", help="file (default stdout)")
    job_options(q, env)
    q.set_defaults(func=runs.cmd_fetch)

    q = sub.add_parser("plot", help="a PNG plot of a run's series")
    q.add_argument("id")
    q.add_argument("--group", choices=GROUPS, default="gauges")
    q.add_argument("-o", "--output")
    job_options(q, env)
    q.set_defaults(func=runs.cmd_plot)

    q = sub.add_parser("sweep", help="one run per value of a case field")
    q.add_argument("case")
    q.add_argument("--vary", required=True, metavar="KEY.PATH=V1,V2,...")
    q.add_argument("--set", action="append", metavar="KEY.PATH=VALUE")
    q.add_argument("--dask", metavar="ADDRESS", help="Dask scheduler (default: local worker processes)")
    q.add_argument("--workers", type=int, default=1)
    q.add_argument("--lease", type=float, default=defaults.LEASE_S)
    job_options(q, env)
    q.set_defaults(func=runs.cmd_sweep)
