"""``/metrics`` for Prometheus: the HTTP requests of this process
(``prometheus-fastapi-instrumentator``: counts, sizes and latencies by route and status class)
and the queue as the job table has it at each scrape, so that the numbers are the truth also
across restarts and with several API processes: runs by status (``axisph_runs``), failed runs
by kind of failure (``axisph_failed_runs``), and the wall time from start to end of the
finished ones (``axisph_run_duration_seconds``, a histogram by final status)."""

from __future__ import annotations

from fastapi.responses import PlainTextResponse
from prometheus_client import CollectorRegistry
from prometheus_client.core import GaugeMetricFamily, HistogramMetricFamily
from prometheus_fastapi_instrumentator import Instrumentator

from service.job import TERMINAL

# Run durations, s: a fast tier's milliseconds to an SPH run's day.
BUCKETS = (0.1, 0.5, 1.0, 5.0, 15.0, 60.0, 300.0, 1800.0, 3600.0, 6 * 3600.0, 24 * 3600.0)


class QueueCollector:
    def __init__(self, table):
        self.table = table

    def collect(self):
        runs = GaugeMetricFamily("axisph_runs", "runs in the job table by status", labels=["status"])
        for status, n in self.table.counts().items():
            runs.add_metric([status], n)
        yield runs
        failed = GaugeMetricFamily("axisph_failed_runs", "failed runs by kind of failure", labels=["failure"])
        for failure, n in self.table.failures().items():
            failed.add_metric([failure], n)
        yield failed
        durations = HistogramMetricFamily("axisph_run_duration", "wall time of finished runs, start to end",
                                          labels=["status"], unit="seconds")
        by_status = {s: [] for s in TERMINAL}
        for status, seconds in self.table.durations():
            by_status[status].append(seconds)
        for status, values in by_status.items():
            buckets = [(str(b), sum(v <= b for v in values)) for b in BUCKETS] + [("+Inf", len(values))]
            durations.add_metric([status], buckets, sum_value=sum(values))
        yield durations


def install(app, svc) -> None:
    """``/metrics``, with a registry of this app's own (several apps may live in one process)."""
    registry = CollectorRegistry()
    registry.register(QueueCollector(svc.table))
    Instrumentator(registry=registry, excluded_handlers=["/metrics"]).instrument(app).expose(
        app, tags=["service"], operation_id="metrics", summary="Prometheus metrics", response_class=PlainTextResponse,
        responses={200: {"description": "metrics in the Prometheus text format", "content": {"text/plain": {}}}})

