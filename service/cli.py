"""The ``axisph`` command line.

``axisph run`` runs a case in this process (progress bar, summary, ``--plot``). The job
commands (``submit``, ``status``, ``cancel``, ``fetch``, ``plot``, ``sweep``) talk to a server
with ``--url``; without it they talk to the same API in-process, over the job table and runs in
``--data`` (a worker or server on that folder executes the queued jobs; ``sweep`` starts its own
executor). ``serve`` and ``worker`` start the service.

Exit status: 0 done, 1 the run failed (solver blow-up, failed job), 2 bad input (case errors
name the field), 3 the server refused or could not be reached. Every error is one line on
stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
import warnings
from pathlib import Path

import httpx

import cases
from service import settings as defaults

DATA = os.environ.get("AXISPH_DATA", "axisph-data")


def _overrides(pairs: list[str]) -> dict[str, str]:
    out = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise cases.CaseError([("--set", f"'{pair}' is not key.path=value")])
        out[key.strip()] = value.strip()
    return out


def _targets(specs: list[str] | None) -> dict[str, float]:
    """``--accuracy peak=5%,arrival_time=0.01`` as overrides ``{"accuracy.peak_pressure": 0.05,
    ...}``: each quantity by its name in ``cases.schema.Accuracy`` (the error model's) or a start
    of it that names one alone, each target a fraction or a per cent."""
    from cases.schema import Accuracy

    names, out = list(Accuracy.model_fields), {}
    for item in (part.strip() for spec in specs or [] for part in spec.split(",")):
        key, sep, value = (x.strip() for x in item.partition("="))
        found = [n for n in names if n == key] or [n for n in names if key and n.startswith(key)]
        if not sep or len(found) != 1:
            raise cases.CaseError([("--accuracy", f"'{item}' is not quantity=fraction (or per cent, 5%) with one "
                                                  f"quantity of {', '.join(names)}")])
        try:
            out[f"accuracy.{found[0]}"] = float(value.removesuffix("%")) / (100.0 if value.endswith("%") else 1.0)
        except ValueError:
            raise cases.CaseError([("--accuracy", f"'{value}' is no fraction (0.05) or per cent (5%)")]) from None
    return out


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text} is not a positive number")
    return value


def _fail(code: int, message: str) -> int:
    print(f"axisph: {message}", file=sys.stderr)
    return code


# --- axisph run -------------------------------------------------------------------------------


def cmd_run(args) -> int:
    from tqdm import tqdm

    import solver
    import store
    from service.checks import scene_errors
    from service.runner import Eta, execute
    from service.select import resolve, text

    case = cases.load(args.case, _overrides(args.set) | _targets(args.accuracy))
    if args.dry_run:
        return _print_estimate(case)
    if not args.out:
        return _fail(2, "--out is required (the run folder)")
    case, selection = resolve(case)
    if selection is not None:
        print("\n".join(text(selection)))
    if errors := scene_errors(case):
        raise cases.CaseError(errors)
    out = Path(args.out)
    if out.exists() and any(out.iterdir()) and not (args.resume or args.overwrite):
        return _fail(2, f"--out {out} is not empty; pass --resume to continue it or --overwrite to replace it")
    if args.resume and (out / store.RESULTS).is_dir():
        stored = store.open_run(out).attrs.get("case_hash")
        if stored != cases.case_hash(case):
            return _fail(2, f"--resume: {out} holds a run of another case (hash {stored}); give its own case and --set values")
    if args.overwrite and not args.resume and out.exists():
        import shutil

        shutil.rmtree(out)
    bar = tqdm(total=1000, bar_format="{percentage:3.0f}%|{bar}| {elapsed} elapsed{postfix}", mininterval=0.5,
               disable=args.quiet)

    eta = Eta()

    def progress(fraction, t, info):
        bar.n = int(1000 * fraction)
        bar.set_postfix_str(progress_words(t, info, eta(fraction, float(info.get("wall_time", 0.0)))), refresh=True)

    def phase(text):
        if text is not None:
            bar.set_postfix_str(text, refresh=True)

    # A first Ctrl-C stops the run cleanly at its next chunk of steps; a second one interrupts.
    stop = []

    def interrupt(signum, frame):
        signal.signal(signal.SIGINT, signal.default_int_handler)
        stop.append(signum)

    previous = signal.signal(signal.SIGINT, interrupt)
    try:
        summary = execute(case, out, progress=progress, should_stop=lambda: bool(stop), phase=phase,
                          selection=selection)
    except solver.SolverError as exc:
        return _fail(1, f"the run failed: {exc} (results up to the failure are in {out})")
    finally:
        signal.signal(signal.SIGINT, previous)
        bar.close()
    if summary["status"] == "dismissed":
        return _fail(1, f"stopped at t = {summary['t']:.6g} s; results so far are in {out}; "
                        "--resume continues from its last checkpoint")
    run = store.open_run(out)
    print(f"{case.name}: {summary.get('status')} at t = {summary.get('t', float('nan')):.6g} s, "
          f"{summary.get('steps', '?')} steps, {summary.get('wall_time', 0.0):.1f} s wall; results in {out}")
    print(peaks_table(run.gauges))
    if args.plot:
        from service import plots

        (out / "gauges.png").write_bytes(plots.png(plots.figure("gauges", run.gauges, case.name, case)))
        print(f"plot: {out / 'gauges.png'}")
    return 0


def cmd_estimate(args) -> int:
    return _print_estimate(cases.load(args.case, _overrides(args.set) | _targets(args.accuracy)))


def _print_estimate(case) -> int:
    """What ``service.checks.assess`` knows of a case before it runs, in words (or its errors,
    exit 2)."""
    from service.checks import assess

    assessed = assess(case.model_dump(mode="json"), defaults.MAX_PARTICLES)
    if assessed["errors"]:
        raise cases.CaseError(assessed["errors"])
    print("\n".join(estimate_lines(case.name, case.model, assessed["estimate"]) + assessed["warnings"]))
    return 0


def estimate_lines(name: str, model: str, e: dict) -> list[str]:
    """An estimate (``service.checks.assess``) in words: the pick of an accuracy target, size,
    steps, wall time, error band."""
    from solver import accuracy

    from service.select import text

    picked = text(e["selection"], notes=False) if e.get("selection") else []  # the band's own lines have them
    model = e["selection"]["model"] if picked else model
    size = f"{e['n_particles']:,} particles, " if e["n_particles"] else ""
    line = f"{name} ({model}): {size}{e['memory_bytes'] / 2**30:.3g} GiB, {e['values']:,.0f} result values"
    if e["steps"] is not None:
        line += f", {e['steps']:,} steps"
    if e["wall_s"] is None:
        line += ", wall time not estimated" + (" (the kernels are not compiled on this machine yet; the first run "
                                               "compiles them, about a minute)" if e["steps"] is not None else "")
    else:
        line += f", expected wall time {_duration(e['wall_s'])}"
        if e["particle_steps_per_s"]:
            line += f" (at {e['particle_steps_per_s']:,.0f} particle-steps/s, measured on this machine now)"
    return picked + [line] + accuracy.text(e["error"])


def progress_words(t: float, info: dict, eta: float | None) -> str:
    """``ETA 0:40, t = 0.00021 s, step 120, 4400 particles`` (no particles for a fast tier; the
    phase instead while there is no progress yet)."""
    if info.get("phase"):
        return str(info["phase"])
    words = [f"ETA {_duration(eta)}"] if eta is not None else []
    words += [f"t = {t:.4g} s", f"step {info.get('step', '?')}"]
    if info.get("n_particles"):
        words.append(f"{info['n_particles']} particles")
    return ", ".join(words)


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}" if seconds >= 3600 else f"{seconds // 60}:{seconds % 60:02d}"


def peaks_table(gauges) -> str:
    """Per gauge: peak pressure and its time."""
    import numpy as np

    lines = [f"{'gauge':>12} {'r (m)':>8} {'z (m)':>8} {'peak (MPa)':>11} {'at t (ms)':>10}"]
    p = gauges["pressure"]
    for g in gauges["gauge"].values:
        col = p.sel(gauge=g).values
        if col.size == 0 or np.all(np.isnan(col)):
            peak, when = float("nan"), float("nan")
        else:
            i = int(np.nanargmax(col))
            peak, when = col[i], float(gauges["time"].values[i])
        lines.append(f"{g!s:>12} {float(gauges['r'].sel(gauge=g)):>8.3g} {float(gauges['z'].sel(gauge=g)):>8.3g} "
                     f"{peak * 1e-6:>11.4g} {when * 1e3:>10.4g}")
    return "\n".join(lines)


# --- talking to the API -------------------------------------------------------------------------


class RequestFailed(Exception):
    def __init__(self, code: int, message: str):
        self.code = code
        super().__init__(message)


def client(args):
    """An httpx client for ``--url``, or the API in-process over ``--data``."""
    token = getattr(args, "token", None) or os.environ.get("AXISPH_TOKEN")
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    if args.url:
        return httpx.Client(base_url=args.url.rstrip("/"), headers=headers, timeout=60.0)
    with warnings.catch_warnings():  # starlette prefers httpx2 for its test client; httpx serves
        warnings.filterwarnings("ignore", message="Using `httpx` with `starlette.testclient`")
        from fastapi.testclient import TestClient

    from service.app import create_app
    from service.checks import assess

    settings = defaults.Settings(data=Path(args.data), token=token)
    return TestClient(create_app(settings, estimator=assess), headers=headers, raise_server_exceptions=False)


def call(http, method: str, path: str, **kw):
    try:
        response = http.request(method, path, **kw)
    except httpx.TransportError as exc:
        raise RequestFailed(3, f"no server answers at {http.base_url} ({type(exc).__name__}: {exc}); "
                               "start one with `axisph serve`, or leave out --url to use the local --data folder") from None
    if response.status_code >= 400:
        try:
            problem = response.json()
            message = problem.get("detail", response.text)
        except ValueError:
            message = response.text
        code = 2 if response.status_code in (400, 404, 409, 413, 415, 422) else 3
        raise RequestFailed(code, f"{response.status_code}: {message}")
    return response


def _status_line(job: dict) -> str:
    p = job["progress"]
    line = f"{job['id']}  {job['name']:<24} {job['state']:<10} {p['percent']:>3d}%"
    if job["status"] == "running":
        line += f"  {_duration(p['wall_time'])} elapsed, " + progress_words(p["t"], p["info"], p["eta"])
    return line + (f"  {job['message']}" if job.get("message") else "")


def wait(http, run_id: str, quiet: bool = False, poll_s: float = 0.5, data: Path | None = None) -> dict:
    """Poll a run until it ends, printing its progress. With ``data`` (the job table is local,
    no server), fail at once when no worker runs that folder's jobs."""
    from service.lifetime import executor_present

    while True:
        job = call(http, "GET", f"/runs/{run_id}").json()
        if not quiet:
            print("\r\x1b[K" + _status_line(job), end="", file=sys.stderr, flush=True)
        if job["status"] in ("successful", "failed", "dismissed"):
            if not quiet:
                print(file=sys.stderr)
            return job
        if data is not None and not executor_present(data):
            raise RequestFailed(3, f"no worker runs the jobs of {data} any more (run {run_id} stays queued there); "
                                   f"start `axisph worker --data {data}` or `axisph serve --data {data}`")
        time.sleep(poll_s)


def cmd_submit(args) -> int:
    body = {"case": _case_body(args.case), "set": _overrides(args.set) | _targets(args.accuracy)}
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
            print(_status_line(job))
            return 0 if job["status"] == "successful" else 1
    return 0


def _case_body(case: str):
    """A library name is sent as is; a TOML file is sent inline."""
    return case if case in cases.library() else cases.read(case)


def cmd_status(args) -> int:
    with client(args) as http:
        if args.id:
            job = call(http, "GET", f"/runs/{args.id}").json()
            print(json.dumps(job, indent=2) if args.json else _status_line(job))
            return 0
        params = {"limit": args.limit} | ({"status": args.status} if args.status else {})
        page = call(http, "GET", "/runs", params=params).json()
        for job in page["runs"]:
            print(_status_line(job))
    return 0


def cmd_cancel(args) -> int:
    with client(args) as http:
        print(_status_line(call(http, "POST", f"/runs/{args.id}/cancel").json()))
    return 0


def cmd_fetch(args) -> int:
    params = {"format": args.format, "every": args.every}
    params |= {k: v for k, v in (("t0", args.t0), ("t1", args.t1), ("name", args.name)) if v is not None}
    with client(args) as http:
        data = call(http, "GET", f"/runs/{args.id}/{args.group}", params=params).content
    return _write(data, args.output)


def cmd_plot(args) -> int:
    with client(args) as http:
        data = call(http, "GET", f"/runs/{args.id}/plots/{args.group}.png").content
    return _write(data, args.output or f"{args.id}-{args.group}.png")


def _write(data: bytes, output: str | None) -> int:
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
    body = {"case": _case_body(args.case), "set": _overrides(args.set), "vary": {key: points}}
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


# --- the service ------------------------------------------------------------------------------


def _settings(args) -> defaults.Settings:
    return defaults.Settings(
        data=Path(args.data),
        token=args.token or os.environ.get("AXISPH_TOKEN") or None,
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

    serve(_settings(args), args.host, args.port, args.workers, args.dask)
    return 0


def cmd_worker(args) -> int:
    from service import worker

    worker.main(args.data, args.lease, args.threads)
    return 0


def cmd_cases(args) -> int:
    if args.name:
        print(json.dumps(cases.load(args.name).model_dump(mode="json"), indent=2))
        return 0
    for name in cases.library():
        case = cases.load(name)
        print(f"{name:<28} {case.model:<10} {case.description}")
    return 0


def accuracy_option(q) -> None:
    q.add_argument("--accuracy", action="append", metavar="QUANTITY=TARGET",
                   help="the error the case needs, e.g. peak=5%% or collapse_time=0.02 (repeat, or comma-separated): "
                        "the cheapest model and resolution that meet it are picked (README, 'Accuracy targets')")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="axisph", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def job_options(q, data=True):
        q.add_argument("--url", help="server URL (default: the API in-process over --data)")
        q.add_argument("--token", help="API token (default: $AXISPH_TOKEN)")
        if data:
            q.add_argument("--data", default=DATA, help=f"data folder of the local job table (default {DATA})")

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
    q.set_defaults(func=cmd_run)

    q = sub.add_parser("estimate", help="size, steps, wall time and expected error of a case, before running it")
    q.add_argument("case", help="library case name or TOML file")
    q.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a case field")
    accuracy_option(q)
    q.set_defaults(func=cmd_estimate)

    q = sub.add_parser("cases", help="list the case library, or show one case")
    q.add_argument("name", nargs="?")
    q.set_defaults(func=cmd_cases)

    q = sub.add_parser("serve", help="start the API and its workers")
    q.add_argument("--host", default="127.0.0.1")
    q.add_argument("--port", type=int, default=8000, help="0: a free port (the URL printed says which)")
    q.add_argument("--data", default=DATA)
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
    q.add_argument("--retention-days", type=_positive,
                   help="delete finished runs (job record and folder) this long after they finished (default: keep)")
    q.add_argument("--idempotency-ttl-hours", type=_positive, default=defaults.IDEMPOTENCY_TTL_S / 3600,
                   help="how long an Idempotency-Key answers the same run again")
    q.set_defaults(func=cmd_serve)

    q = sub.add_parser("worker", help="run queued jobs of a data folder")
    q.add_argument("--data", default=DATA)
    q.add_argument("--lease", type=float, default=defaults.LEASE_S)
    q.add_argument("--threads", type=int, help="Numba threads (default: all cores)")
    q.set_defaults(func=cmd_worker)

    q = sub.add_parser("submit", help="queue a run")
    q.add_argument("case")
    q.add_argument("--set", action="append", metavar="KEY.PATH=VALUE")
    q.add_argument("--wait", action="store_true", help="wait for the run to end")
    accuracy_option(q)
    q.add_argument("--idempotency-key")
    q.add_argument("--quiet", action="store_true")
    job_options(q)
    q.set_defaults(func=cmd_submit)

    q = sub.add_parser("status", help="one run, or the latest runs")
    q.add_argument("id", nargs="?")
    q.add_argument("--status", choices=["accepted", "running", "successful", "failed", "dismissed"])
    q.add_argument("--limit", type=int, default=20)
    q.add_argument("--json", action="store_true")
    job_options(q)
    q.set_defaults(func=cmd_status)

    q = sub.add_parser("cancel", help="stop a run, keeping what it wrote")
    q.add_argument("id")
    job_options(q)
    q.set_defaults(func=cmd_cancel)

    q = sub.add_parser("fetch", help="a run's time series")
    q.add_argument("id")
    q.add_argument("group", choices=["gauges", "bubbles", "diagnostics"])
    q.add_argument("--format", choices=["json", "csv", "netcdf"], default="json")
    q.add_argument("--name", action="append", help="gauge or bubble name (repeat)")
    q.add_argument("--t0", type=float)
    q.add_argument("--t1", type=float)
    q.add_argument("--every", type=int, default=1)
    q.add_argument("-o", "--output", help="file (default stdout)")
    job_options(q)
    q.set_defaults(func=cmd_fetch)

    q = sub.add_parser("plot", help="a PNG plot of a run's series")
    q.add_argument("id")
    q.add_argument("--group", choices=["gauges", "bubbles", "diagnostics"], default="gauges")
    q.add_argument("-o", "--output")
    job_options(q)
    q.set_defaults(func=cmd_plot)

    q = sub.add_parser("sweep", help="one run per value of a case field")
    q.add_argument("case")
    q.add_argument("--vary", required=True, metavar="KEY.PATH=V1,V2,...")
    q.add_argument("--set", action="append", metavar="KEY.PATH=VALUE")
    q.add_argument("--dask", metavar="ADDRESS", help="Dask scheduler (default: local worker processes)")
    q.add_argument("--workers", type=int, default=1)
    q.add_argument("--lease", type=float, default=defaults.LEASE_S)
    job_options(q)
    q.set_defaults(func=cmd_sweep)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except cases.CaseError as exc:
        return _fail(2, f"bad case: {exc}")
    except RequestFailed as exc:
        return _fail(exc.code, str(exc))
    except (OSError, httpx.TransportError) as exc:
        return _fail(3, f"{type(exc).__name__}: {exc}")
    except KeyboardInterrupt:
        return _fail(130, "interrupted")


if __name__ == "__main__":
    sys.exit(main())
