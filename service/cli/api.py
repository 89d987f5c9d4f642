"""Talking to the API: a client (a server at ``--url``, else the app in-process over
``--data``), a request whose refusal is an exit status, and waiting for a run to end."""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import httpx

from service import settings as defaults
from service.cli.errors import RequestFailed
from service.cli.words import status_line


def client(args):
    """An httpx client for ``--url``, or the API in-process over ``--data``, with ``--token``
    (``args.token``: the option, else $AXISPH_TOKEN, as ``service.cli.main`` resolves it)."""
    token = args.token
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
    """The response of one request; a refusal (4xx, 5xx) or no server raises ``RequestFailed``
    with its exit status (2 for what the request got wrong, else 3)."""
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


def wait(http, run_id: str, quiet: bool = False, poll_s: float = 0.5, data: Path | None = None) -> dict:
    """Poll a run until it ends, printing its progress. With ``data`` (the job table is local,
    no server), fail at once when no worker runs that folder's jobs."""
    from service.lifetime import executor_present

    while True:
        job = call(http, "GET", f"/runs/{run_id}").json()
        if not quiet:
            print("\r\x1b[K" + status_line(job), end="", file=sys.stderr, flush=True)
        if job["status"] in ("successful", "failed", "dismissed"):
            if not quiet:
                print(file=sys.stderr)
            return job
        if data is not None and not executor_present(data):
            raise RequestFailed(3, f"no worker runs the jobs of {data} any more (run {run_id} stays queued there); "
                                   f"start `axisph worker --data {data}` or `axisph serve --data {data}`")
        time.sleep(poll_s)
