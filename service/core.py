"""What every part of the API shares: the request to run a case, and ``Service``, the one
implementation beneath the routes (the service's own ``/runs``, OGC API - Processes, sweeps, the
dashboard): submitting a case, finding a run, reading its results, deleting it.

A submission is resolved (validated, overrides applied), assessed in the estimator helper
(dry-built, sized, checked), held against the server's limits and queued; its errors name each
field in the terms of the request that gave it (``set.<key>``, ``case.<field>``, or an OGC
execute request's ``inputs.<field>``).
"""

from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import dataclass
from importlib.metadata import version
from typing import Annotated, Any, Callable, Literal

from fastapi import Path
from pydantic import BaseModel, ConfigDict, Field, WithJsonSchema, field_validator

import cases
from service import checks, series
from service.estimator import EstimatorUnavailable
from service.job import TERMINAL, Job, JobNotFound
from service.jobs import IdempotencyConflict, JobTable
from service.problems import Problem, quoted
from service.settings import Settings

LibraryCase = Literal[tuple(cases.library())]  # type: ignore[valid-type]
RunId = Annotated[str, Path(pattern=r"^[0-9a-f]{32}$", description="run id")]
# An inline case: checked by ``cases.load_dict`` after the overrides (which name their own fields),
# described in the OpenAPI document by the case format's schema (``service.docs``).
InlineCase = Annotated[dict[str, Any], WithJsonSchema({"$ref": "#/components/schemas/Case"})]


class RunRequest(BaseModel):
    """Body of ``POST /runs``: a library case name or an inline case, and overrides given as
    dotted paths (the same as the CLI's ``--set``)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    case: LibraryCase | InlineCase = Field(description="library case name, or a whole case (the TOML structure as JSON)")
    overrides: dict[str, Any] = Field(
        default_factory=dict, alias="set", description='{"key.path": value}, e.g. {"charges.0.mass": 1.0}'
    )

    @field_validator("case", mode="before")
    @classmethod
    def _name_or_case(cls, value):
        if isinstance(value, str) and value not in cases.library():
            raise ValueError(f"{quoted(value)} is not a library case (one of {', '.join(cases.library())})")
        if not isinstance(value, (str, dict)):
            raise ValueError("give a library case name (a string) or a whole case (an object)")
        return value


def request_case(body: RunRequest) -> dict:
    """The case a ``RunRequest`` names (a library case read) or gives."""
    return cases.read(body.case) if isinstance(body.case, str) else body.case


def request_hash(body: RunRequest) -> str:
    text = json.dumps(body.model_dump(by_alias=True), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


Terms = Callable[[str], str | None]


def given_as(field: str, keys, prefix: str) -> str | None:
    """``<prefix>.<field>`` when one of the dotted ``keys`` a request gave set ``field`` or a
    part of it (``set.gauges.0.r`` for a key ``gauges.0.r`` or ``gauges``), else None."""
    for key in keys:
        if field == key or field.startswith(key + "."):
            return f"{prefix}.{field}"
        if key.startswith(field + "."):
            return f"{prefix}.{key}"
    return None


def run_terms(body: RunRequest) -> Terms:
    """How ``POST /runs`` names a case field: ``set.<field>`` for what an override set, else
    None (``case.<field>``)."""
    return lambda field: given_as(field, body.overrides, "set")


def request_terms(errors: list[tuple[str | tuple[str, ...], str]], term: Terms) -> list[tuple[str, str]]:
    """Case errors with their fields named as the request gave them (``term``, else
    ``case.<field>``). A tuple of fields (``checks.refusals``) is named by the first one the
    request set."""

    def name(fields) -> str:
        fields = (fields,) if isinstance(fields, str) else fields
        named = next((t for t in map(term, fields) if t), None)
        return named or (f"case.{fields[0]}" if fields[0] and fields[0] != "case" else "case")

    return [(name(fields), message) for fields, message in errors]


def invalid_case(errors: list, term: Terms) -> Problem:
    named = request_terms(errors, term)
    return Problem(422, "invalid-case", "; ".join(f"{f}: {m}" for f, m in named), named)


def job_json(job: Job) -> dict:
    out = job.to_json()
    base = f"/runs/{job.id}"
    out["links"] = [
        {"rel": "self", "href": base},
        {"rel": "events", "href": f"{base}/events", "type": "text/event-stream"},
        {"rel": "cancel", "href": f"{base}/cancel"},
        {"rel": "zarr", "href": f"{base}/zarr", "title": "the results as a zarr store"},
    ] + [{"rel": "results", "title": g, "href": f"{base}/{g}"} for g in series.GROUPS]
    return out


@dataclass(frozen=True)
class Prepared:
    """A case checked and sized, ready to queue."""

    case_json: dict
    case_hash: str
    estimate: dict
    warnings: list[str]


class Service:
    """The state beneath the routes: the settings, the job table and the estimator
    (``estimator(case_json, max_particles)``: ``service.checks.assess``'s answer)."""

    def __init__(self, settings: Settings, estimator, executor=None):
        self.settings, self.estimator, self.executor = settings, estimator, executor
        self.table = JobTable(settings.db, idempotency_ttl_s=settings.idempotency_ttl_s)
        self.version = version("axisph")

    # --- submitting ---------------------------------------------------------------------------

    def assess(self, data: dict, overrides: dict, term: Terms) -> tuple[cases.Case, dict, dict]:
        """Validate ``data`` with ``overrides`` and assess it (dry build, size, cost, error band,
        checks): ``(case, case_json, assessment)``; problems name the fields by ``term``."""
        try:
            case = cases.load_dict(data, overrides)
            case_json = case.model_dump(mode="json")
            assessed = self.estimator(case_json, self.settings.max_particles)
        except cases.CaseError as exc:
            raise invalid_case(exc.errors, term) from None
        except EstimatorUnavailable as exc:
            raise Problem(503, "estimator-unavailable", f"{exc}; try again", headers={"Retry-After": "5"}) from None
        if assessed["errors"]:
            raise invalid_case(assessed["errors"], term)
        return case, case_json, assessed

    def estimate(self, data: dict, overrides: dict, term: Terms) -> dict:
        """``assess`` as ``POST /estimate`` answers it: the estimate, the warnings, and the
        refusals a submission would meet (named by ``term``)."""
        _, _, assessed = self.assess(data, overrides, term)
        refused = request_terms(checks.refusals(assessed["estimate"], self.settings.limits), term)
        return {"estimate": assessed["estimate"], "warnings": assessed["warnings"],
                "refusals": [{"field": f, "message": m} for f, m in refused]}

    def prepare(self, data: dict, overrides: dict, term: Terms) -> Prepared:
        """``assess``, then hold the case against the server's limits."""
        case, case_json, assessed = self.assess(data, overrides, term)
        refused = checks.refusals(assessed["estimate"], self.settings.limits)
        if refused:
            named = request_terms(refused, term)
            raise Problem(422, "too-large", "the run is larger than this server accepts: "
                          + "; ".join(f"{f}: {m}" for f, m in named), named)
        return Prepared(case_json, cases.case_hash(case), assessed["estimate"], assessed["warnings"])

    def enqueue(self, prepared: Prepared, idempotency_key: str | None = None,
                request: str | None = None) -> tuple[Job, bool]:
        """Queue a prepared case; ``created`` False for a replayed ``Idempotency-Key`` of the
        same ``request`` hash."""
        try:
            return self.table.submit(prepared.case_json, prepared.case_hash, idempotency_key, request,
                                     prepared.warnings, prepared.estimate)
        except IdempotencyConflict as exc:
            raise Problem(422, "idempotency-key-reused", str(exc), [("Idempotency-Key", str(exc))]) from None

    def submit(self, data: dict, overrides: dict, term: Terms, idempotency_key: str | None = None,
               request: str | None = None) -> tuple[Job, bool]:
        """``prepare`` and ``enqueue``: ``(job, created)``."""
        return self.enqueue(self.prepare(data, overrides, term), idempotency_key, request)

    def submit_run(self, body: RunRequest, idempotency_key: str | None = None) -> tuple[Job, bool]:
        """``submit`` for a ``POST /runs`` body."""
        return self.submit(request_case(body), body.overrides, run_terms(body), idempotency_key, request_hash(body))

    # --- runs ---------------------------------------------------------------------------------

    def existing(self, run_id: str) -> Job:
        try:
            return self.table.get(run_id)
        except JobNotFound:
            raise Problem(404, "unknown-run", f"no run with id {run_id}") from None

    @staticmethod
    def no_results(job: Job, what: str) -> Problem:
        """409 while a run may still write ``what``, 404 once it has ended without."""
        if job.status in TERMINAL:
            return Problem(404, "no-results", f"run {job.id} ended {job.status} and wrote no {what}")
        return Problem(409, "no-results-yet", f"run {job.id} is {job.status} and has written no {what} yet")

    def results(self, job: Job, group: str):
        """The committed rows of one group of a run; 409 while there are none yet, 404 when a
        finished run has none (a fast tier has no diagnostics, a shock case's fits no bubbles)."""
        import store

        try:
            ds = store.open_group(self.settings.run_dir(job.id) / store.RESULTS, group)
        except store.NoResults:
            raise self.no_results(job, group) from None
        if not ds.data_vars or not ds.sizes["time"]:
            if job.status in TERMINAL:
                raise Problem(404, "empty-group", f"run {job.id} ({job.model}) wrote no {group}")
            raise Problem(409, "no-results-yet", f"run {job.id} is {job.status} and has written no {group} yet")
        return ds

    def groups_with_rows(self, job: Job) -> list[str]:
        """The result groups of a run that hold committed rows and variables."""
        import store

        try:
            nodes = store.committed_metadata(self.settings.run_dir(job.id) / store.RESULTS)
        except store.NoResults:
            return []
        return [g for g in series.GROUPS if nodes[g]["attributes"]["rows"]
                and any(k.startswith(g + "/") and k != f"{g}/time" and nodes[k]["dimension_names"][0] == "time"
                        for k in nodes)]

    def provenance(self, job: Job, group: str) -> dict[str, Any]:
        """Where a download comes from: the run, its case (and the model and resolution its
        accuracy target picked) and the code that ran it (``series.encode`` puts it in every
        format)."""
        import store

        attrs = store.open_run(self.settings.run_dir(job.id)).attrs
        return {
            "run_id": job.id, "case_name": job.name, "case_hash": job.case_hash, "model": job.model,
            "group": group, "status": job.status, "solver_version": attrs.get("solver_version"),
            "service_version": self.version, "created": attrs.get("created"), "finished": attrs.get("finished"),
            "resumes": attrs.get("resumes"), "warnings": list(attrs.get("warnings") or []), "case": job.case,
            "selection": attrs.get("selection"),  # what an accuracy target picked (service.select)
        }

    def delete(self, job: Job) -> bool:
        """Delete a run: a finished or queued one at once (its row, its idempotency keys and its
        folder; True), a running one once its cancel has stopped it (False: the housekeeper
        removes it then)."""
        if self.table.delete(job.id):
            self.remove_files(job.id)
            return True
        return False

    def remove_files(self, job_id: str) -> None:
        shutil.rmtree(self.settings.run_dir(job_id), ignore_errors=True)
