"""The service's own routes: the case library, runs (submit, list, watch, cancel, delete) and their
results (series, plots). Every route is a thin layer over ``service.core.Service``."""


import asyncio
from typing import Annotated, Literal

from fastapi import APIRouter, Depends, Header, Path, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.sse import EventSourceResponse, ServerSentEvent
from pydantic import Field

import cases
from service import models, series
from service.core import RunId, RunRequest, Service, job_json, request_case, run_terms
from service.cursors import BadCursor
from service.job import STATUSES, TERMINAL, Job
from service.jobs import JobFinished
from service.problems import Problem, problem_responses, quoted

Group = Literal["gauges", "bubbles", "diagnostics"]
Names = Annotated[
    list[Annotated[str, Field(max_length=64)]] | None,
    Query(max_length=256, description="gauge or bubble names (repeat)"),
]
Time = Annotated[float | None, Query(allow_inf_nan=False, description="s")]
PNG = {200: {"content": {"image/png": {}}, "description": "a PNG plot"}}
SERIES_MEDIA = {200: {"model": models.Series, "content": {m: {} for m in series.FORMATS.values() if m != "application/json"},
                      "description": "the rows, with the run's provenance (JSON metadata, CSV comment lines, "
                                     "netCDF CF-1.11 attributes)"}}


def run_links(pointer: str) -> dict:
    """OpenAPI links from a response holding a run id at ``pointer`` to the run's operations
    (clients and the stateful fuzz test follow them)."""
    ops = ("getRun", "runEvents", "cancelRun", "getSeries", "getPlot", "getSnapshotPlot", "getZarrKey")
    return {op[0].upper() + op[1:]: {"operationId": op, "parameters": {"run_id": f"$response.body#{pointer}"}}
            for op in ops}


def negotiate(accept: str) -> str:
    for fmt, media in series.FORMATS.items():
        if media in accept:
            return fmt
    return "json"


def select(ds, names, t0, t1, every):
    """``store.select`` with its refusals as 422 problems naming the query parameter."""
    import store

    if t0 is not None and t1 is not None and t1 < t0:
        raise Problem(422, "invalid-request", f"t1 ({t1}) is before t0 ({t0})", [("t1", "must be >= t0")])
    try:
        return store.select(ds, names, t0, t1, every)
    except ValueError as exc:
        raise Problem(422, "invalid-request", str(exc), [("name", str(exc))]) from None


def router(svc: Service) -> APIRouter:
    api = APIRouter()

    def existing(run_id: RunId) -> Job:
        return svc.existing(run_id)

    Existing = Annotated[Job, Depends(existing)]

    @api.get("/cases", tags=["cases"], operation_id="listCases", response_model=models.CaseList,
             responses={200: {"description": "the case library", "links": {"GetCase": {
                 "operationId": "getCase", "parameters": {"name": "$response.body#/cases/0/name"}}}}})
    def list_cases() -> dict:
        """The case library."""
        out = []
        for name in cases.library():
            case = cases.load(name)
            out.append({"name": name, "description": case.description, "model": case.model,
                        "href": f"/cases/{name}"})
        return {"cases": out}

    @api.get("/cases/{name}", tags=["cases"], operation_id="getCase", response_model=cases.Case,
             responses=problem_responses(404))
    def get_case(name: Annotated[str, Path(max_length=128)]) -> dict:
        """One library case, validated, with every default filled in (its schema is the case
        format: ``Case``)."""
        if name not in cases.library():
            raise Problem(404, "unknown-case", f"no library case {quoted(name)} ({', '.join(cases.library())})")
        return cases.load(name).model_dump(mode="json")

    @api.post("/estimate", tags=["runs"], operation_id="estimateRun", response_model=models.Estimate,
              responses=problem_responses(413, 415, 503))
    def estimate(body: RunRequest) -> dict:
        """What a run of this body (the same as ``POST /runs``) would be, without queueing it:
        particles, memory, steps and expected wall time on this server, the expected error band
        of its results and where it was measured, its warnings, and the reasons ``POST /runs``
        would refuse it as too large. A case that would fail at once is a 422, as for a run."""
        return svc.estimate(request_case(body), body.overrides, run_terms(body))

    @api.post("/runs", status_code=201, tags=["runs"], operation_id="submitRun", response_model=models.Run,
              responses={201: {"description": "the run, queued", "links": run_links("/id")},
                         **problem_responses(413, 415, 503)})
    def submit(
        body: RunRequest,
        response: Response,
        idempotency_key: Annotated[str | None, Header(max_length=255)] = None,
    ) -> dict:
        """Queue a run. Answers 201 with ``Location``; a repeated ``Idempotency-Key`` with the
        same body answers the same run again (``Idempotent-Replayed: true``; a key is kept for
        the server's ``--idempotency-ttl-hours``), with another body 422. Before it queues,
        the case is dry-built and sized: one that would fail at once, or whose size
        (particles, memory, result values, snapshots, estimated wall time) exceeds the
        server's limits, is refused (422, naming the fields)."""
        job, created = svc.submit_run(body, idempotency_key)
        response.headers["Location"] = f"/runs/{job.id}"
        if not created:
            response.headers["Idempotent-Replayed"] = "true"
        return job_json(job)

    @api.get("/runs", tags=["runs"], operation_id="listRuns", response_model=models.RunList,
             responses={200: {"description": "a page of runs", "links": run_links("/runs/0/id")},
                        **problem_responses(400)})
    def list_runs(
        request: Request,
        response: Response,
        status: Annotated[Literal[STATUSES] | None, Query()] = None,  # type: ignore[valid-type]
        name: Annotated[str | None, Query(max_length=128)] = None,
        limit: Annotated[int, Query(ge=1, le=500)] = 50,
        cursor: Annotated[str | None, Query(max_length=64)] = None,
    ) -> dict:
        """Runs, newest first, a page at a time; ``next`` (and the ``Link`` header) is the
        cursor of the following page."""
        try:
            jobs, nxt = svc.table.list(status=status, name=name, limit=limit, cursor=cursor)
        except BadCursor as exc:
            raise Problem(400, "bad-cursor", str(exc), [("cursor", str(exc))]) from None
        out = {"runs": [job_json(j) for j in jobs], "next": None}
        if nxt is not None:
            url = str(request.url.include_query_params(cursor=nxt))
            out["next"] = nxt
            response.headers["Link"] = f'<{url}>; rel="next"'
        return out

    @api.get("/runs/{run_id}", tags=["runs"], operation_id="getRun", response_model=models.Run,
             responses={200: {"description": "the run", "links": run_links("/id")}, **problem_responses(404)})
    def get_run(job: Existing) -> dict:
        """Status, progress (fraction, simulated time, wall time, ETA), message and summary."""
        return job_json(job)

    @api.delete("/runs/{run_id}", tags=["runs"], operation_id="deleteRun", status_code=204,
                responses={202: {"description": "a running run: cancelled, and deleted once it has stopped",
                                 "model": models.Run}, 204: {"description": "deleted"}, **problem_responses(404)})
    def delete_run(job: Existing) -> Response:
        """Delete a run with its results: a queued or finished one at once (204), a running one
        is cancelled and deleted as soon as it has stopped, within a second or two (202). Its
        idempotency keys go with it."""
        if svc.delete(job):
            return Response(status_code=204)
        return Response(series.json_bytes(job_json(svc.existing(job.id))), status_code=202,
                        media_type="application/json")

    @api.get("/events", response_class=EventSourceResponse, tags=["runs"], operation_id="queueEvents")
    async def queue_events(
        limit: Annotated[int, Query(ge=1, le=200, description="how many of the latest runs")] = 50,
    ):
        """The latest runs as Server-Sent Events (the dashboard's live view): a ``run`` event for
        each when the stream opens and at every change of one. The stream ends when none of
        them is queued or running; it asks the client to reconnect two seconds later (``retry``),
        and then starts again with every run."""
        seen: dict[str, int] = {}
        while True:
            jobs, _ = await run_in_threadpool(svc.table.list, None, None, limit)
            for job in reversed(jobs):
                if seen.get(job.id) != job.version:
                    seen[job.id] = job.version
                    yield ServerSentEvent(data=job_json(job), event="run", id=f"{job.id}:{job.version}", retry=2000)
            if all(job.status in TERMINAL for job in jobs):
                return
            await asyncio.sleep(0.25)

    @api.get("/runs/{run_id}/events", response_class=EventSourceResponse, tags=["runs"], operation_id="runEvents",
             responses=problem_responses(404))
    async def events(job: Existing, last_event_id: Annotated[str | None, Header(max_length=32)] = None):
        """Progress as Server-Sent Events: a ``progress`` event at each change of the run, a
        last ``status`` event when it ends. Event ids are the run's version; a reconnecting
        client's ``Last-Event-ID`` skips what it saw."""
        seen = int(last_event_id) if last_event_id and last_event_id.isdigit() else 0
        while True:
            if job.version != seen:
                seen = job.version
                kind = "status" if job.status in TERMINAL else "progress"
                yield ServerSentEvent(data=job_json(job), event=kind, id=str(job.version))
            if job.status in TERMINAL:
                return
            await asyncio.sleep(0.2)
            job = await run_in_threadpool(svc.existing, job.id)

    @api.post("/runs/{run_id}/cancel", status_code=202, tags=["runs"], operation_id="cancelRun",
              response_model=models.Run, responses=problem_responses(404, 409))
    def cancel(job: Existing) -> dict:
        """Dismiss a queued run at once, or stop a running one: within a second while its model is
        built or its kernels compile, at the end of its current chunk of steps (half a second, or
        one step if a step takes longer) while it steps; what it wrote stays readable. A finished
        run answers 409."""
        try:
            return job_json(svc.table.cancel(job.id))
        except JobFinished as exc:
            raise Problem(409, "run-finished", str(exc)) from None

    @api.get("/runs/{run_id}/{group}", tags=["results"], operation_id="getSeries", response_class=Response,
             responses={**SERIES_MEDIA, **problem_responses(404, 409)})
    def get_series(
        job: Existing,
        group: Group,
        request: Request,
        name: Names = None,
        t0: Time = None,
        t1: Time = None,
        every: Annotated[int, Query(ge=1, le=10**9, description="keep every n-th row")] = 1,
        format: Annotated[Literal["json", "csv", "netcdf"] | None, Query()] = None,
    ) -> Response:
        """A result group's time series, the rows committed so far (409 before the first, 404
        for a finished run without any), selected by name and time window and decimated; JSON,
        CSV (RFC 4180) or netCDF (``format`` or ``Accept``), each with the run's provenance
        (``metadata``; CSV comment lines; CF-1.11 attributes, gauges as timeSeries stations)."""
        fmt = format or negotiate(request.headers.get("accept", ""))
        ds = select(svc.results(job, group), name, t0, t1, every)
        media = series.FORMATS[fmt]
        headers = {"Content-Disposition": f'inline; filename="{job.id}-{group}.{series.SUFFIX[fmt]}"'}
        return Response(series.encode(ds, fmt, svc.provenance(job, group)), media_type=media, headers=headers)

    @api.get("/runs/{run_id}/plots/{group}.png", operation_id="getPlot", tags=["results"], response_class=Response,
             responses={**PNG, **problem_responses(404, 409)})
    def get_plot(job: Existing, group: Group, name: Names = None, t0: Time = None, t1: Time = None) -> Response:
        """A PNG plot of a result group (the same selection and answers as the series)."""
        from service import plots

        ds = select(svc.results(job, group), name, t0, t1, 1)
        return Response(plots.png(plots.figure(group, ds, f"{job.name} (run {job.id[:8]})")), media_type="image/png")

    @api.get("/runs/{run_id}/plots/snapshots/{index}.png", operation_id="getSnapshotPlot", tags=["results"],
             response_class=Response, responses={**PNG, **problem_responses(404, 409)})
    def get_snapshot_plot(
        job: Existing,
        index: Annotated[int, Path(ge=0, le=10**6, description="snapshot number, in time order")],
        field: Annotated[str, Query(max_length=16, description="particle field to colour by")] = "p",
    ) -> Response:
        """A PNG of one particle snapshot (``output.snapshot_times``) in the r-z plane."""
        import store

        from service import plots

        try:
            snaps = store.snapshot_files(svc.settings.run_dir(job.id) / store.SNAPSHOTS)
            if index >= len(snaps):
                raise Problem(404, "unknown-snapshot", f"run {job.id} has {len(snaps)} snapshots; no snapshot {index}")
            time, fields = store.read_snapshot(snaps[index][1])
        except OSError:  # removed while read: a resumed run drops the snapshots after its checkpoint
            raise Problem(409, "no-results-yet", f"run {job.id} is rewriting its snapshots; try again") from None
        if field not in fields:
            raise Problem(422, "invalid-request", f"no field {quoted(field)} (fields: {', '.join(sorted(fields))})",
                          [("field", f"one of {', '.join(sorted(fields))}")])
        return Response(plots.png(plots.snapshot_figure(time, fields, field)), media_type="image/png")

    return api
