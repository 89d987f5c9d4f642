"""The shapes of the API's answers, for the OpenAPI document (the routes build plain dicts of
these shapes; FastAPI checks them against these models on the way out)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from service.job import FAILURES, STATUSES

Status = Literal[STATUSES]  # type: ignore[valid-type]


class FieldError(BaseModel):
    field: str = Field(description="the field, in the request's own terms (set.charges.0.mass, inputs.time)")
    message: str


class ProblemDetails(BaseModel):
    """An RFC 9457 problem document (``application/problem+json``): every error of the API."""

    type: str
    title: str
    status: int
    detail: str
    instance: str
    errors: list[FieldError] | None = None
    error_id: str | None = Field(None, description="of an internal error: the server's log has it with the traceback")


class Link(BaseModel):
    href: str
    rel: str | None = None
    type: str | None = None
    title: str | None = None


class Health(BaseModel):
    status: Literal["ok", "degraded"]
    down: list[str]
    version: str
    parts: dict[str, Any]
    jobs: dict[str, int]


class CaseSummary(BaseModel):
    name: str
    description: str
    model: str
    href: str


class CaseList(BaseModel):
    cases: list[CaseSummary]


class Progress(BaseModel):
    fraction: float
    percent: int
    t: float = Field(description="simulated time reached, s")
    wall_time: float = Field(description="wall time of the current attempt, s")
    eta: float | None = Field(description="estimated seconds left")
    info: dict[str, Any]


class Run(BaseModel):
    """A run: the job record and its links."""

    id: str
    status: Status
    state: str = Field(description="the status in words: 'running (lease expired, will be resumed)', 'failed (case)'")
    name: str
    model: str
    case_hash: str
    created: str | None
    updated: str | None
    started: str | None
    finished: str | None
    attempts: int
    worker: str | None
    cancel_requested: bool
    progress: Progress
    message: str | None
    failure: Literal[FAILURES] | None  # type: ignore[valid-type]
    warnings: list[str]
    summary: dict[str, Any] | None
    estimate: dict[str, Any] = Field(description="what the server estimated before queueing it (Estimate.estimate)")
    links: list[Link]


class Estimate(BaseModel):
    """What is known of a run before it runs (``POST /estimate``)."""

    estimate: dict[str, Any] = Field(
        description="n_particles, memory_bytes, values, snapshots, steps (SPH), particle_steps_per_s (this "
                    "machine's throughput, measured by a timed probe; None, and wall_s with it, before the kernels are compiled on "
                    "this machine), wall_s, error: the expected error band "
                    "of each measured quantity, % (low, high, how), with its source, scene and notes, and for a case "
                    "with an accuracy target selection: the model and resolution it picked, their band and cost, and "
                    "why each other candidate lost (service/select.py)")
    warnings: list[str]
    refusals: list[FieldError] = Field(description="why POST /runs would refuse it as too large (none: it would queue)")


class RunList(BaseModel):
    runs: list[Run]
    next: str | None = Field(description="cursor of the next page (also in the Link header)")


class Series(BaseModel):
    """A result group's rows: xarray's dictionary form (``xarray.Dataset.from_dict`` reads it
    back) and the run's provenance."""

    metadata: dict[str, Any] = Field(description="run id, case and its hash, model, versions, status, warnings")
    attrs: dict[str, Any]
    dims: dict[str, int]
    coords: dict[str, Any]
    data_vars: dict[str, Any]


class LandingPage(BaseModel):
    title: str
    description: str
    links: list[Link]


class Conformance(BaseModel):
    conformsTo: list[str]
