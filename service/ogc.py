"""OGC API - Processes - Part 1: Core (OGC 18-062r2), beside the service's own routes and over
the same implementation (``service.core.Service``: the same checks, queue and results).

* Processes: every library case (its inputs default to the case's values) and every model
  tier, ``sph``, ``empirical``, ``ode``, ``1d`` (a case from scratch, the model fixed). The
  inputs are the sections of the case format (``time``, ``charges``, ``gauges``, ...), each
  described by its JSON Schema; given inputs are merged into the process's case (an object
  key by key, a list or value replaced).
* Execution (``POST /processes/{id}/execution``, ``{"inputs": {...}}``): asynchronous with
  ``Prefer: respond-async``, for the processes of the SPH model (``jobControlOptions``
  ``async-execute`` only) and for inputs that choose it (201, ``Location: /jobs/{id}``, a status
  document); otherwise synchronous (200, the results document, once the run has ended, the
  server waiting up to ``SYNC_WAIT_S`` before it answers asynchronously after all). Responses
  are ``document`` (links to each output), the only mode offered.
* Jobs: ``/jobs`` (newest first, ``limit``, ``status``, paged by ``next`` links),
  ``/jobs/{id}`` (a status document), ``DELETE /jobs/{id}`` (dismiss: the run is cancelled
  and deleted, as ``DELETE /runs/{id}``), ``/jobs/{id}/results`` (a link per result group
  with rows; 404 ``result-not-ready`` before the end).
* ``/`` is the landing page, ``/conformance`` lists the classes implemented.
Errors are problem documents with the standard's exception types where it names one.
"""


import asyncio
import copy
import hashlib
import json
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Header, Path, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from pydantic import BaseModel, ConfigDict, Field

import cases
from service import models, series
from service.core import Service
from service.cursors import BadCursor
from service.job import STATUSES, TERMINAL, Job, JobNotFound
from service.problems import Problem, problem_responses

SPEC = "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/"
CONFORMANCE = [SPEC + c for c in ("core", "json", "job-list", "dismiss")]
EXCEPTION = "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/"
REL = "http://www.opengis.net/def/rel/ogc/1.0/"
TIERS = ("empirical", "ode", "1d")
MODELS = ("sph", *TIERS)
SYNC_WAIT_S = 60.0
CASE_SCHEMA = cases.Case.model_json_schema()
OUTPUTS = {
    "gauges": "pressure histories at the gauges",
    "bubbles": "volume, centroid and pressures of each bubble and of all together",
    "diagnostics": "mass, energy, time step and particle counts of the run",
}


def _inline(node, defs=CASE_SCHEMA.get("$defs", {})):
    """A JSON Schema with its ``$ref``s to the case format's definitions written out."""
    if isinstance(node, dict):
        if "$ref" in node:
            return _inline(defs[node["$ref"].rsplit("/", 1)[1]])
        return {k: _inline(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_inline(v) for v in node]
    return node


def processes() -> dict[str, tuple[dict | None, str | None]]:
    """Process id -> (the library case's raw data or None, the fixed model or None)."""
    return {**{name: (cases.read(name), None) for name in cases.library()}, **{m: (None, m) for m in MODELS}}


def merged(base: dict, given: dict) -> dict:
    """``given`` merged into ``base``: objects key by key, anything else replaced."""
    out = copy.deepcopy(base)
    for key, value in given.items():
        out[key] = merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


class ProcessSummary(BaseModel):
    id: str
    title: str
    description: str
    version: str
    jobControlOptions: list[Literal["sync-execute", "async-execute"]]
    outputTransmission: list[Literal["reference"]]
    links: list[models.Link]


class Process(ProcessSummary):
    inputs: dict[str, dict[str, Any]]
    outputs: dict[str, dict[str, Any]]


class ProcessList(BaseModel):
    processes: list[ProcessSummary]
    links: list[models.Link]


class StatusInfo(BaseModel):
    processID: str
    type: Literal["process"]
    jobID: str
    status: Literal[STATUSES]  # type: ignore[valid-type]
    message: str | None
    created: str | None
    started: str | None
    finished: str | None
    updated: str | None
    progress: int = Field(ge=0, le=100)
    links: list[models.Link]


class JobList(BaseModel):
    jobs: list[StatusInfo]
    links: list[models.Link]


class Execute(BaseModel):
    """An execute request: ``inputs`` (case sections), optional ``outputs`` (ignored: every
    output is given) and ``response`` (``document``, the one mode)."""

    model_config = ConfigDict(extra="forbid")
    inputs: dict[str, Any] = Field(default_factory=dict, description="sections of the case format")
    outputs: dict[str, Any] | None = None
    response: Literal["document"] = "document"


def router(svc: Service) -> APIRouter:
    api = APIRouter(tags=["OGC API - Processes"])
    table = svc.table
    known = processes()

    def process_of(job: Job) -> str:
        return job.name if job.name in cases.library() else job.model

    def synchronous(pid: str) -> bool:
        """Whether a process may run synchronously: the tiers and the library cases of a tier."""
        data, model = known[pid]
        return (model or data.get("model", "sph")) in TIERS

    def describe(pid: str, base_url: str, full: bool) -> dict:
        data, _ = known[pid]
        out = {
            "id": pid,
            "title": pid if data is None else data.get("name", pid),
            "description": (data or {}).get("description") or f"a case from scratch, run by the {pid!r} model; "
                           + ("synchronous or asynchronous" if pid in TIERS else "asynchronous"),
            "version": svc.version,
            "jobControlOptions": ["sync-execute", "async-execute"] if synchronous(pid) else ["async-execute"],
            "outputTransmission": ["reference"],
            "links": [{"href": f"{base_url}processes/{pid}", "rel": "self", "type": "application/json"},
                      {"href": f"{base_url}processes/{pid}/execution", "rel": REL + "execute",
                       "title": "execute endpoint"}],
        }
        if full:
            defaults = cases.load_dict(data).model_dump(mode="json") if data is not None else {}
            inputs = {}
            for name, schema in CASE_SCHEMA["properties"].items():
                if name == "model" and data is None:
                    continue
                schema = _inline(schema) | ({"default": defaults[name]} if name in defaults else {})
                required = data is None and name in CASE_SCHEMA["required"] and name != "name"
                inputs[name] = {"title": schema.get("title", name), "description": schema.get("description", ""),
                                "schema": schema, "minOccurs": int(required), "maxOccurs": 1}
            out["inputs"] = inputs
            out["outputs"] = {g: {"title": g, "description": d, "schema": {
                "type": "object", "contentMediaType": "application/json"}} for g, d in OUTPUTS.items()}
        return out

    def status_info(job: Job, base_url: str) -> dict:
        shown = job.to_json()
        links = [{"href": f"{base_url}jobs/{job.id}", "rel": "self", "type": "application/json"},
                 {"href": f"{base_url}runs/{job.id}", "rel": "alternate", "title": "the run, in this service's terms"},
                 {"href": f"{base_url}runs/{job.id}/zarr", "rel": "alternate", "title": "the results as a zarr store"}]
        if job.status == "successful":
            links.append({"href": f"{base_url}jobs/{job.id}/results", "rel": REL + "results", "type": "application/json"})
        return {"processID": process_of(job), "type": "process", "jobID": job.id, "status": job.status,
                "message": job.message or shown["state"], "created": shown["created"], "started": shown["started"],
                "finished": shown["finished"], "updated": shown["updated"],
                "progress": min(100, max(0, shown["progress"]["percent"])), "links": links}

    def job_or_404(job_id: str) -> Job:
        try:
            return table.get(job_id)
        except JobNotFound:
            raise Problem(404, EXCEPTION + "no-such-job", f"no job with id {job_id}") from None

    def results_document(job: Job, base_url: str) -> dict:
        return {g: {"href": f"{base_url}runs/{job.id}/{g}", "type": "application/json", "title": OUTPUTS[g]}
                for g in svc.groups_with_rows(job)}

    JobId = Annotated[str, Path(max_length=64, description="job id (the run id)")]

    @api.get("/", operation_id="landingPage", response_model=models.LandingPage)
    def landing(request: Request) -> dict:
        """The landing page: links to the API's description, its conformance, processes and
        jobs, and the dashboard."""
        base = str(request.base_url)
        return {"title": "axisph", "description": "underwater explosions simulated as OGC API - Processes jobs",
                "links": [
                    {"href": base, "rel": "self", "type": "application/json", "title": "this document"},
                    {"href": f"{base}openapi.json", "rel": "service-desc",
                     "type": "application/vnd.oai.openapi+json;version=3.1", "title": "the API definition"},
                    {"href": f"{base}docs", "rel": "service-doc", "type": "text/html", "title": "the API documentation"},
                    {"href": f"{base}conformance", "rel": REL + "conformance", "type": "application/json"},
                    {"href": f"{base}processes", "rel": REL + "processes", "type": "application/json"},
                    {"href": f"{base}jobs", "rel": REL + "job-list", "type": "application/json"},
                    {"href": f"{base}ui", "rel": "alternate", "type": "text/html", "title": "the dashboard"}]}

    @api.get("/conformance", operation_id="getConformance", response_model=models.Conformance)
    def conformance() -> dict:
        """The conformance classes this server implements."""
        return {"conformsTo": CONFORMANCE}

    @api.get("/processes", operation_id="getProcesses", response_model=ProcessList)
    def list_processes(request: Request) -> dict:
        """Every library case and every model tier, as a process."""
        base = str(request.base_url)
        return {"processes": [describe(pid, base, False) for pid in known],
                "links": [{"href": f"{base}processes", "rel": "self", "type": "application/json"}]}

    Pid = Annotated[str, Path(max_length=128, description="process id: a library case or a model tier")]

    def process_or_404(pid: str) -> str:
        if pid not in known:
            raise Problem(404, EXCEPTION + "no-such-process", f"no process {pid!r} (processes: {', '.join(known)})")
        return pid

    @api.get("/processes/{processID}", operation_id="getProcessDescription", response_model=Process,
             responses=problem_responses(404))
    def get_process(processID: Pid, request: Request) -> dict:
        """A process with its inputs (the case format's sections and their JSON Schemas) and
        outputs (the result groups)."""
        return describe(process_or_404(processID), str(request.base_url), True)

    @api.post("/processes/{processID}/execution", operation_id="execute", status_code=200,
              response_model=dict[str, models.Link],
              responses={201: {"description": "queued (asynchronous): a status document", "model": StatusInfo},
                         200: {"description": "done (synchronous): the results document"},
                         **problem_responses(404, 413, 415, 503)})
    async def execute(
        processID: Pid,
        body: Execute,
        request: Request,
        prefer: Annotated[str | None, Header(max_length=256)] = None,
        idempotency_key: Annotated[str | None, Header(max_length=255)] = None,
    ):
        """Run a process (see the module docstring for sync and async). Inputs are checked,
        sized and refused as ``POST /runs`` does, naming them ``inputs.<field>``."""
        data, model = known[process_or_404(processID)]
        fixed = {"model": model} if model else {}
        if model and "model" in body.inputs:
            raise Problem(422, "invalid-request", f"the process {processID!r} fixes the model",
                          [("inputs.model", f"fixed by the process: {model!r}")])
        case = merged(data or {"name": processID}, body.inputs | fixed)

        def term(field: str) -> str | None:  # a field of the process's own case: case.<field>
            return f"inputs.{field}" if data is None or field.split(".")[0] in body.inputs else None

        request_hash = hashlib.sha256(json.dumps([processID, body.inputs], sort_keys=True).encode()).hexdigest()
        job, created = await run_in_threadpool(svc.submit, case, {}, term, idempotency_key, request_hash)
        base = str(request.base_url)
        asynchronous = "respond-async" in (prefer or "") or not synchronous(processID) or job.model == "sph"
        if not asynchronous:
            deadline = asyncio.get_running_loop().time() + SYNC_WAIT_S
            while job.status not in TERMINAL and asyncio.get_running_loop().time() < deadline:
                await asyncio.sleep(0.05)
                job = await run_in_threadpool(table.get, job.id)
        headers = {"Location": f"{base}jobs/{job.id}"}
        if job.status not in TERMINAL:  # asked for, an SPH run, or a synchronous one that took too long
            if "respond-async" in (prefer or ""):
                headers["Preference-Applied"] = "respond-async"
            return Response(series.json_bytes(status_info(job, base)), 201, headers, "application/json")
        if job.status != "successful":
            raise failed(job)
        return Response(series.json_bytes(results_document(job, base)), 200, headers, "application/json")

    def failed(job: Job) -> Problem:
        status = {"case": 422, "solver": 422, "internal": 500, "infrastructure": 503}.get(job.failure, 409)
        return Problem(status, "run-failed" if job.status == "failed" else "run-dismissed",
                       f"job {job.id} {job.to_json()['state']}: {job.message}")

    @api.get("/jobs", operation_id="getJobs", response_model=JobList, responses=problem_responses(400))
    def list_jobs(
        request: Request,
        limit: Annotated[int, Query(ge=1, le=1000)] = 10,
        status: Annotated[Literal[STATUSES] | None, Query()] = None,  # type: ignore[valid-type]
        cursor: Annotated[str | None, Query(max_length=64, description="from a 'next' link")] = None,
    ) -> dict:
        """Jobs, newest first."""
        base = str(request.base_url)
        try:
            jobs, nxt = table.list(status=status, limit=limit, cursor=cursor)
        except BadCursor as exc:
            raise Problem(400, "bad-cursor", str(exc), [("cursor", str(exc))]) from None
        links = [{"href": str(request.url), "rel": "self", "type": "application/json"}]
        if nxt is not None:
            links.append({"href": str(request.url.include_query_params(cursor=nxt)), "rel": "next",
                          "type": "application/json"})
        return {"jobs": [status_info(j, base) for j in jobs], "links": links}

    @api.get("/jobs/{jobId}", operation_id="getStatus", response_model=StatusInfo, responses=problem_responses(404))
    def get_status(jobId: JobId, request: Request) -> dict:
        """A job's status document."""
        return status_info(job_or_404(jobId), str(request.base_url))

    @api.delete("/jobs/{jobId}", operation_id="dismiss", response_model=StatusInfo, responses=problem_responses(404))
    def dismiss(jobId: JobId, request: Request) -> dict:
        """Dismiss a job: cancelled if it runs, and deleted with its results (at once, or as
        soon as its run has stopped); the status document says ``dismissed``."""
        job = job_or_404(jobId)
        gone = svc.delete(job)
        out = status_info(job, str(request.base_url)) | {"status": "dismissed"}
        out["message"] = "deleted" if gone else "cancelled; deleted once its run has stopped"
        out["links"] = out["links"][:1]
        return out

    @api.get("/jobs/{jobId}/results", operation_id="getResult", response_model=dict[str, models.Link],
             responses=problem_responses(404, 409))
    def get_results(jobId: JobId, request: Request) -> dict:
        """The results document of a successful job: a link to each result group with rows
        (JSON; ``?format=csv`` or ``netcdf`` there for the others)."""
        job = job_or_404(jobId)
        if job.status not in TERMINAL:
            raise Problem(404, EXCEPTION + "result-not-ready", f"job {job.id} is {job.status}; its results are not ready")
        if job.status != "successful":
            problem = failed(job)
            raise Problem(409, problem.kind, problem.detail)
        return results_document(job, str(request.base_url))

    return api
