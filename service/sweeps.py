"""Sweeps over HTTP: one case run over the grid of one or more parameter lists, its runs watched
together and their results stacked along a ``run`` dimension (``store.stack``).

``POST /sweeps`` (``{"case": ..., "set": {...}, "vary": {"charges.0.mass": [1, 2], ...}}``)
checks every point of the grid as ``POST /runs`` checks one run, and queues them all or none;
``GET /sweeps/{id}`` aggregates their statuses; ``GET /sweeps/{id}/{group}`` stacks every
variable of a result group over the sweep's successful runs once all have ended, as JSON,
netCDF or a zipped zarr store, with each varied parameter a ``run`` coordinate.
"""


import io
import itertools
import json
import sqlite3
import tempfile
import time
import uuid
import zipfile
from contextlib import closing
from pathlib import Path as FilePath
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path, Query, Request, Response
from pydantic import BaseModel, Field

from service import models, series
from service.core import RunRequest, Service, given_as, request_case
from service.job import STATUSES, TERMINAL, Job, JobNotFound
from service.problems import Problem, problem_responses

MAX_POINTS = 1000
FORMATS = {"json": "application/json", "netcdf": "application/x-netcdf", "zarr": "application/zip"}
SUFFIX = {"json": "json", "netcdf": "nc", "zarr": "zarr.zip"}

_SCHEMA = """
CREATE TABLE IF NOT EXISTS sweeps (
    id TEXT PRIMARY KEY,
    created REAL NOT NULL,
    request TEXT NOT NULL,
    runs TEXT NOT NULL
);
"""


class SweepRequest(RunRequest):
    """A run's request (a library name or an inline case, and overrides common to every run)
    and the lists of values to vary; the sweep runs every combination (their grid)."""

    vary: dict[Annotated[str, Field(max_length=128)], Annotated[list[Any], Field(min_length=1, max_length=MAX_POINTS)]] = \
        Field(min_length=1, max_length=8, description='{"key.path": [v1, v2, ...]}: the grid of every combination')


class SweepRun(BaseModel):
    id: str
    status: Literal[STATUSES] | Literal["deleted"]  # type: ignore[valid-type]
    parameters: dict[str, Any]
    href: str


class Sweep(BaseModel):
    id: str
    created: str
    status: Literal[STATUSES]  # type: ignore[valid-type]
    counts: dict[str, int]
    runs: list[SweepRun]
    links: list[models.Link]


class SweepTable:
    """The sweeps, in the job table's database: each with its request and its runs' ids."""

    def __init__(self, path):
        self.path = path
        with closing(sqlite3.connect(path, timeout=30.0)) as db:
            db.executescript(_SCHEMA)

    def add(self, request: dict, runs: list[dict]) -> str:
        sweep_id = uuid.uuid4().hex
        with closing(sqlite3.connect(self.path, timeout=30.0)) as db, db:
            db.execute("INSERT INTO sweeps (id, created, request, runs) VALUES (?, ?, ?, ?)",
                       (sweep_id, time.time(), json.dumps(request), json.dumps(runs)))
        return sweep_id

    def get(self, sweep_id: str) -> tuple[float, dict, list[dict]] | None:
        with closing(sqlite3.connect(self.path, timeout=30.0)) as db:
            row = db.execute("SELECT created, request, runs FROM sweeps WHERE id = ?", (sweep_id,)).fetchone()
        return None if row is None else (row[0], json.loads(row[1]), json.loads(row[2]))


def aggregate(statuses: list[str]) -> str:
    """A sweep's status: ``accepted`` while all its runs wait, ``running`` while any has not
    ended, then ``successful`` (all were), ``failed`` (one failed or was deleted) or
    ``dismissed``."""
    if all(s == "accepted" for s in statuses):
        return "accepted"
    if any(s not in (*TERMINAL, "deleted") for s in statuses):
        return "running"
    if all(s == "successful" for s in statuses):
        return "successful"
    return "failed" if any(s in ("failed", "deleted") for s in statuses) else "dismissed"


def stacked(svc: Service, runs: list[str], group: str):
    """Every variable of ``group`` over ``runs``, stacked along ``run``."""
    import xarray as xr

    import store

    opened = [store.open_run(svc.settings.run_dir(r)) for r in runs]
    names = list(getattr(opened[0], group).data_vars)
    return xr.Dataset({v: store.stack(opened, group, v) for v in names})


def zipped_zarr(ds) -> bytes:
    """``ds`` as a zarr v3 store in a zip file (``xarray.open_zarr(zarr.storage.ZipStore(path))``):
    written to a folder, then zipped (zarr's ZipStore, written to directly, would hold every
    metadata document that xarray rewrites twice)."""
    with tempfile.TemporaryDirectory() as folder:
        root = FilePath(folder) / "stacked.zarr"
        ds.to_zarr(root, zarr_format=3, consolidated=False)
        out = io.BytesIO()
        with zipfile.ZipFile(out, "w", zipfile.ZIP_STORED) as zipped:
            for path in sorted(root.rglob("*")):
                if path.is_file():
                    zipped.write(path, path.relative_to(root).as_posix())
        return out.getvalue()


def router(svc: Service) -> APIRouter:
    api = APIRouter(tags=["sweeps"])
    sweeps = SweepTable(svc.settings.db)
    SweepId = Annotated[str, Path(pattern=r"^[0-9a-f]{32}$", description="sweep id")]

    def existing(sweep_id: str) -> tuple[float, dict, list[dict], list[Job | None]]:
        found = sweeps.get(sweep_id)
        if found is None:
            raise Problem(404, "unknown-sweep", f"no sweep with id {sweep_id}")
        created, request, runs = found
        jobs = []
        for run in runs:
            try:
                jobs.append(svc.table.get(run["id"]))
            except JobNotFound:
                jobs.append(None)  # deleted since
        return created, request, runs, jobs

    def shown(sweep_id: str, base: str) -> dict:
        created, _, runs, jobs = existing(sweep_id)
        statuses = [j.status if j else "deleted" for j in jobs]
        return {
            "id": sweep_id,
            "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(created)),
            "status": aggregate(statuses),
            "counts": {s: statuses.count(s) for s in (*STATUSES, "deleted") if s in statuses},
            "runs": [{"id": r["id"], "status": s, "parameters": r["parameters"], "href": f"{base}runs/{r['id']}"}
                     for r, s in zip(runs, statuses)],
            "links": [{"href": f"{base}sweeps/{sweep_id}", "rel": "self"}]
                     + [{"href": f"{base}sweeps/{sweep_id}/{g}?format={f}", "rel": "results", "title": g,
                         "type": FORMATS[f]} for g in series.GROUPS for f in FORMATS],
        }

    @api.post("/sweeps", status_code=201, operation_id="submitSweep", response_model=Sweep,
              responses={201: {"description": "the sweep, its runs queued", "links": {"GetSweep": {
                  "operationId": "getSweep", "parameters": {"sweep_id": "$response.body#/id"}}}},
                  **problem_responses(413, 415, 503)})
    def submit(body: SweepRequest, request: Request, response: Response) -> dict:
        """Queue one run per point of the grid of ``vary`` (at most 1000), each checked and
        sized as a ``POST /runs`` is; one refused point refuses the sweep (nothing queued), its
        errors named ``vary.<key>`` or ``set.<key>``, the message saying at which point."""
        keys = list(body.vary)
        points = list(itertools.product(*body.vary.values()))
        if len(points) > MAX_POINTS:
            raise Problem(422, "too-large", f"{len(points)} points; a sweep has at most {MAX_POINTS}",
                          [("vary", f"at most {MAX_POINTS} combinations")])
        data = request_case(body)
        prepared = []
        for point in points:
            values = dict(zip(keys, point))

            def term(field: str, values=values) -> str | None:
                return given_as(field, values, "vary") or given_as(field, body.overrides, "set")

            try:
                prepared.append((values, svc.prepare(data, body.overrides | values, term)))
            except Problem as exc:
                if exc.errors:  # which point of the grid
                    exc.errors = [(f, f"at {json.dumps(values)}: {m}") for f, m in exc.errors]
                    exc.detail = "; ".join(f"{f}: {m}" for f, m in exc.errors)
                raise
        runs = [{"id": svc.enqueue(p)[0].id, "parameters": values} for values, p in prepared]
        sweep_id = sweeps.add(body.model_dump(by_alias=True), runs)
        response.headers["Location"] = f"/sweeps/{sweep_id}"
        return shown(sweep_id, str(request.base_url))

    @api.get("/sweeps/{sweep_id}", operation_id="getSweep", response_model=Sweep, responses=problem_responses(404))
    def get_sweep(sweep_id: SweepId, request: Request) -> dict:
        """The sweep: its status (aggregated over its runs), counts and runs."""
        return shown(sweep_id, str(request.base_url))

    @api.get("/sweeps/{sweep_id}/{group}", operation_id="getSweepResults", response_class=Response,
             responses={200: {"model": models.Series, "content": {m: {} for m in FORMATS.values() if m != "application/json"},
                              "description": "every variable of the group, stacked along 'run'"},
                        **problem_responses(404, 409)})
    def get_results(
        sweep_id: SweepId,
        group: Literal["gauges", "bubbles", "diagnostics"],
        format: Annotated[Literal["json", "netcdf", "zarr"], Query()] = "json",
    ) -> Response:
        """The group of every successful run of the sweep stacked along ``run`` (the run ids,
        and each varied parameter as a ``run`` coordinate); 409 until every run has ended."""
        _, request, runs, jobs = existing(sweep_id)
        if any(j is not None and j.status not in TERMINAL for j in jobs):
            raise Problem(409, "no-results-yet", f"sweep {sweep_id} has runs still queued or running")
        done = [j for j in jobs if j is not None and j.status == "successful"]
        if not done:
            raise Problem(404, "no-results", f"sweep {sweep_id} has no successful run")
        for job in done:
            svc.results(job, group)  # 404 for a group the runs did not write
        ds = stacked(svc, [j.id for j in done], group)
        metadata = {"sweep_id": sweep_id, "group": group, "case_name": done[0].name, "model": done[0].model,
                    "runs": [j.id for j in done], "left_out": [r["id"] for r, j in zip(runs, jobs) if j not in done],
                    "varied": list(request["vary"]), "service_version": svc.version,
                    "solver_version": svc.provenance(done[0], group)["solver_version"], "request": request}
        headers = {"Content-Disposition": f'inline; filename="sweep-{sweep_id}-{group}.{SUFFIX[format]}"'}
        data = zipped_zarr(ds.assign_attrs(series.flat(metadata))) if format == "zarr" \
            else series.encode(ds, format, metadata)
        return Response(data, media_type=FORMATS[format], headers=headers)

    return api
