"""Each run's ``results.zarr`` served read-only as a zarr v3 store over HTTP, key by key, so
that a remote client opens it with plain xarray (fsspec's HTTP file system), lazily::

    xarray.open_zarr("http://host:8000/runs/<id>/zarr", group="gauges")

also while the run is writing: the ``zarr.json`` documents are those of
``store.committed_metadata`` (the arrays cut to the committed rows, each group's document with
its members' metadata consolidated, so one request opens a group), and a chunk is served only
where it holds committed rows. A reader that opened a group sees the rows committed then;
opening it again sees the rows added since.
"""


import json
from typing import Annotated

from fastapi import APIRouter, Depends, Path, Request, Response

import store
from service import models, series
from service.core import RunId, Service
from service.job import Job
from service.problems import Problem, problem_responses

KEY = r"^[A-Za-z0-9_.\-]+(/[A-Za-z0-9_.\-]+)*$"
NO_STORE = {"Cache-Control": "no-store"}


def router(svc: Service) -> APIRouter:
    api = APIRouter(tags=["results"])

    def existing(run_id: RunId) -> Job:
        return svc.existing(run_id)

    Existing = Annotated[Job, Depends(existing)]

    def committed(job: Job) -> dict[str, dict]:
        try:
            return store.committed_metadata(svc.settings.run_dir(job.id) / store.RESULTS)
        except store.NoResults:
            raise svc.no_results(job, "results") from None

    @api.get("/runs/{run_id}/zarr", operation_id="getZarr", response_model=list[models.Link],
             responses=problem_responses(404, 409))
    def zarr_store(job: Existing, request: Request) -> list[dict]:
        """The run's results as a zarr v3 store: its groups, each openable with
        ``xarray.open_zarr(<this URL>, group=...)`` (the keys are below this path)."""
        committed(job)
        base = str(request.url).rstrip("/")
        return [{"rel": "item", "title": g, "href": f"{base}/{g}/zarr.json", "type": "application/json"}
                for g in series.GROUPS]

    @api.get("/runs/{run_id}/zarr/{key:path}", operation_id="getZarrKey", response_class=Response,
             responses={200: {"content": {"application/json": {"schema": {
                                 "type": "object", "description": "a zarr v3 node's metadata (zarr.json)"}},
                                 "application/octet-stream": {}},
                              "description": "a metadata document (zarr.json) or a chunk"},
                        **problem_responses(404, 409)})
    def zarr_key(job: Existing, key: Annotated[str, Path(pattern=KEY, max_length=512)]) -> Response:
        """One key of the run's zarr store: a node's ``zarr.json`` (the committed rows only), or
        a chunk (404 for a chunk past them, which zarr reads as empty)."""
        node, _, name = key.rpartition("/")
        if name == "zarr.json":
            nodes = committed(job)
            if node not in nodes:
                raise Problem(404, "no-such-key", f"run {job.id}'s store has no node {node!r}")
            return Response(json.dumps(nodes[node]), media_type="application/json", headers=NO_STORE)
        root = svc.settings.run_dir(job.id) / store.RESULTS
        if not _committed_chunk(root, key):
            raise Problem(404, "no-such-key", f"run {job.id}'s store has no committed chunk {key!r}")
        try:
            data = (root / key).read_bytes()
        except OSError:  # removed since: a resumed run cuts its arrays back
            raise Problem(404, "no-such-key", f"run {job.id}'s store has no committed chunk {key!r}") from None
        return Response(data, media_type="application/octet-stream", headers=NO_STORE)

    return api


def _committed_chunk(root, key: str) -> bool:
    """Whether ``key`` names a chunk file of an array (``<group>/<array>/c/<i>/...``) that lies
    (for an array along time) below its group's committed rows."""
    parts = key.split("/")
    if len(parts) < 4 or parts[2] != "c" or not all(p.isdigit() for p in parts[3:]) or ".." in parts[:2]:
        return False
    try:
        group = json.loads((root / parts[0] / "zarr.json").read_text())
        array = json.loads((root / parts[0] / parts[1] / "zarr.json").read_text())
    except (OSError, ValueError):
        return False
    if array.get("node_type") != "array" or not (root / key).is_file():
        return False
    if array["dimension_names"][0] != "time":
        return True
    chunk = array["chunk_grid"]["configuration"]["chunk_shape"][0]
    return int(parts[3]) * chunk < group["attributes"]["rows"]
