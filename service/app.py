"""The HTTP API (docs/design.md, "The service"): queue runs, watch them, fetch their results.

``create_app(settings)`` builds the FastAPI app over a job table and a data folder; it runs no
job itself (``service.server`` starts the executor beside it). The app never imports the
solver, nor Numba (docs/design.md, "Pitfalls"): a submitted case is assessed (dry-built, sized, checked)
in a helper process (``service.estimator``), and results are read through ``store``'s one
reader, ``store.open_group``, which gives the rows committed so far also of a run being written.
Every error is a problem document (``service.problems``).

Routers, one per resource, all over one ``service.core.Service``: the service's own runs and
cases (``service.runs``), OGC API - Processes (``service.ogc``), the results as zarr stores
(``service.remote``), sweeps (``service.sweeps``), the dashboard (``service.dashboard``), and
``/health``, ``/metrics`` (``service.metrics``) and the docs (``service.docs``). A housekeeper
thread deletes what the retention setting and DELETE leave to it (``service.housekeeping``).
"""

from contextlib import asynccontextmanager

from fastapi import FastAPI

from service import dashboard, docs, metrics, models, ogc, problems, remote, runs, sweeps
from service.core import Service
from service.estimator import Estimator
from service.housekeeping import Housekeeper
from service.settings import Settings


def create_app(settings: Settings, estimator=None, executor=None) -> FastAPI:
    """The app over ``settings.data``. ``estimator(case_json, max_particles)`` gives
    ``service.checks.assess``'s answer; by default an ``Estimator`` helper process (the CLI,
    which may import the solver, passes ``checks.assess``). ``executor``, when given, reports
    its workers in ``/health``."""
    helper = estimator is None
    svc = Service(settings, Estimator() if helper else estimator, executor)
    housekeeper = Housekeeper(svc)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        if helper:
            svc.estimator.start()
        housekeeper.start()
        yield
        housekeeper.stop()
        if helper:
            svc.estimator.close()

    app = FastAPI(
        title="axisph",
        version=svc.version,
        description="Axisymmetric SPH simulations of underwater explosions, as jobs; also an OGC API - Processes "
                    "service (landing page `/`), and a dashboard at `/ui`.",
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
    )
    problems.install(app, settings.max_body_bytes)
    docs.install(app, settings.token)

    @app.get("/health", tags=["service"], operation_id="health", response_model=models.Health)
    def health() -> dict:
        """Liveness of each part (``degraded`` while one is down: the estimator helper being
        restarted, a worker being replaced) and queue counts; open without a token."""
        parts = {"database": "ok"}
        if helper:
            parts["estimator"] = {"status": "ok" if svc.estimator.alive() else "down", "pid": svc.estimator.pid}
        if executor is not None:
            parts["executor"] = executor.health()
        down = [k for k, v in parts.items() if (v if isinstance(v, str) else v["status"]) != "ok"]
        return {"status": "degraded" if down else "ok", "down": down, "version": app.version, "parts": parts,
                "jobs": svc.table.counts()}

    for module in (remote, runs, ogc, sweeps, dashboard):  # (remote first: its /runs/{id}/zarr before /runs/{id}/{group})
        app.include_router(module.router(svc))
    metrics.install(app, svc)
    return app
