"""Running one case into one run directory: the single path shared by ``axisph run``, the local
workers and the Dask executor.

A run directory that already holds a checkpoint is resumed from it (``solver.restore``; the
writer then keeps the rows up to the checkpoint and drops the ones after it); one without a
checkpoint is started again from scratch, after its old results are removed, so no row is ever
written twice.

Phases. A run polls ``should_stop`` after each chunk of steps, and only then. Before its first
chunk it may be busy for long without polling: building (or restoring) the model, and compiling
the kernels on a machine that has not compiled them yet (up to ~1.5 min on a busy 2-core machine,
benchmarks/cold_start.txt). ``execute`` says so through ``phase(text)``: ``BUILDING`` or
``RESTORING``, ``COMPILING`` while Numba compiles, and ``None`` when it is back in code that
polls. A worker uses it to interrupt those phases at once
on a cancel (``service.worker``), the CLI to say what it is waiting for.

Outcomes. ``execute_job`` tells a user's mistake and the solver's verdict from a machine's
failure: the first two, and a bug, fail the job at once (``Outcome.failure``: "case",
"solver", "internal"); only an ``OSError`` or ``MemoryError`` propagates, for the job to be
retried (service.jobs).
"""

from __future__ import annotations

import logging
import shutil
import threading
import traceback
import uuid
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import cases
import store

Progress = Callable[[float, float, dict], None]
Phase = Callable[[str | None], None]

BUILDING = "building the model"
RESTORING = "restoring the model from its checkpoint"
COMPILING = "compiling kernels (first run only, up to ~1.5 min)"
# What a retry may cure: the machine, not the case.
INFRASTRUCTURE = (OSError, MemoryError)

log = logging.getLogger("axisph.runner")


class CancelRequested(BaseException):
    """Raised in a worker's main thread to stop a job in a phase that does not poll (see the
    module docstring). A BaseException, so that no ``except Exception`` in the code it
    interrupts takes it for an error of its own."""


@contextmanager
def compile_phases(phase: Phase):
    """Report Numba compilations through ``phase``: ``COMPILING`` when each starts (kernels
    compile each other: a worker's cancel raises there, in Python, between two compilations), None
    when the last ends (loading a kernel from the cache is no compilation)."""
    from numba.core import event

    class Listener(event.Listener):
        depth = 0

        def on_start(self, ev):
            self.depth += 1
            phase(COMPILING)

        def on_end(self, ev):
            self.depth -= 1
            if self.depth == 0:
                phase(None)

    with event.install_listener("numba:compile", Listener()):
        yield


def build(case, state: dict | None = None):
    """``solver.build`` (``solver.restore`` from ``state``), with the solver's refusal of a case
    (a ``ValueError`` whose text starts with the field, "resolution: dx = ...") as a
    ``cases.CaseError`` naming that field."""
    import solver

    try:
        return solver.build(case) if state is None else solver.restore(case, state)
    except ValueError as exc:
        field, sep, message = str(exc).partition(": ")
        if not sep or " " in field:
            field, message = "case", str(exc)
        raise cases.CaseError([(field, message)]) from None


class ResultsWriter(store.RunWriter):
    """The run's ``store.RunWriter``, with the warnings that the built model gives about its
    gauges and bubbles (``service.checks.model_warnings``) added to the results' ``warnings`` at start, the
    record of an accuracy target's pick as their ``selection`` (``service.select``), and a run
    stopped by ``CancelRequested`` (which the solver records as failed) recorded as dismissed once
    ``cancelled`` is set.

    ``dismiss()`` ends the results as dismissed from any thread, and every later write is dropped:
    a worker whose main thread the cancel cannot interrupt (inside the compiler's C++ code, where
    no Python signal handler runs) ends the run at once from its lease thread, and the main thread
    writes nothing more when it comes back."""

    def __init__(self, run_dir: Path, warnings: list[str], selection: dict | None = None):
        super().__init__(run_dir)
        self.warnings, self.selection = warnings, selection
        self.cancelled = False
        self._ended = False
        self._guard = threading.RLock()

    def start(self, layout: dict[str, Any]) -> None:
        attrs = layout.get("attrs") or {}
        attrs = attrs | {"warnings": [*attrs.get("warnings", []), *self.warnings]}
        with self._guard:
            if not self._ended:
                super().start(layout | {"attrs": attrs | ({"selection": self.selection} if self.selection else {})})

    def _write(name):  # noqa: N805  (a method factory of this class body)
        def method(self, *args, **kwargs):
            with self._guard:
                if not self._ended:
                    getattr(store.RunWriter, name)(self, *args, **kwargs)
        method.__name__ = name
        return method

    gauges, bubbles, diagnostics = _write("gauges"), _write("bubbles"), _write("diagnostics")
    snapshot, checkpoint, flush = _write("snapshot"), _write("checkpoint"), _write("flush")
    del _write

    def finish(self, status: str, message: str | None = None, wall_time: float = 0.0) -> None:
        with self._guard:
            if self._ended:
                return
            if self.cancelled:
                status, message = "dismissed", "cancelled on request"
            if self._root is not None:  # started
                super().finish(status, message, wall_time)
            self._ended = True

    def dismiss(self) -> None:
        """End the results as dismissed now (see the class docstring)."""
        self.cancelled = True
        self.finish("dismissed")


def execute(
    case,
    run_dir: str | Path,
    progress: Progress | None = None,
    should_stop: Callable[[], bool] | None = None,
    phase: Phase | None = None,
    attach: Callable[[ResultsWriter], None] | None = None,
    selection: dict | None = None,
) -> dict[str, Any]:
    """Run ``case`` (a validated ``cases.Case``) into ``run_dir``; returns ``solver.run``'s
    summary. A numerical blow-up raises ``solver.SolverError`` after the writer recorded it; a
    case the solver refuses, ``cases.CaseError``. ``phase``: see the module docstring;
    ``attach(writer)`` is handed the ``ResultsWriter`` before it starts (a worker's lease marks it
    cancelled, or dismisses it). A case with an
    accuracy target runs as the case it picks (``service.select.resolve``); the record of the
    pick, or ``selection`` for a case already picked so, goes into the results' attributes."""
    import solver

    from service.checks import model_warnings
    from service.select import resolve

    phase = phase or (lambda text: None)
    run_dir = Path(run_dir)
    state = store.latest_checkpoint(run_dir) if run_dir.exists() else None
    if state is None and run_dir.exists():
        shutil.rmtree(run_dir)
    phase(BUILDING if state is None else RESTORING)
    if case.accuracy is not None:
        case, selection = resolve(case)
    model = build(case, state)
    phase(None)
    writer = ResultsWriter(run_dir, model_warnings(model), selection)
    if attach is not None:
        attach(writer)
    with compile_phases(phase):
        return solver.run(model, writer, progress=progress, should_stop=should_stop)


class Eta:
    """Seconds left, from the rate of this attempt alone: a resumed run starts from its
    checkpoint's fraction, and a first run's first chunk includes compiling its kernels."""

    def __init__(self) -> None:
        self._first: tuple[float, float] | None = None

    def __call__(self, fraction: float, wall: float) -> float | None:
        if self._first is None:
            self._first = (fraction, wall)
            return None
        f0, w0 = self._first
        if fraction <= f0 or wall <= w0:
            return None
        return (wall - w0) * (1.0 - fraction) / (fraction - f0)


@dataclass
class Outcome:
    """How a job ended: ``status`` (a terminal status), ``message``, ``summary`` (the run's),
    ``failure`` (service.job.FAILURES; None unless failed) and the ``warnings`` of its results
    (None when it wrote none)."""

    status: str
    message: str | None = None
    summary: dict | None = None
    failure: str | None = None
    warnings: list[str] | None = None


def execute_job(
    case_json: dict,
    run_dir: str | Path,
    progress: Progress | None = None,
    should_stop: Callable[[], bool] | None = None,
    phase: Phase | None = None,
    attach: Callable[[ResultsWriter], None] | None = None,
) -> Outcome:
    """``execute`` for a queued job (see the module docstring). ``CancelRequested`` and the
    infrastructure errors propagate."""
    import solver
    from solver.sink import jsonable

    try:
        case = cases.load_dict(case_json)
        summary = execute(case, run_dir, progress, should_stop, phase, attach)
        outcome = Outcome(summary["status"], summary.get("message"), jsonable(summary))
    except cases.CaseError as exc:
        outcome = Outcome("failed", f"the case cannot run: {exc}", failure="case")
    except solver.SolverError as exc:
        outcome = Outcome("failed", str(exc), failure="solver")
    except INFRASTRUCTURE:
        raise
    except Exception:
        error_id = uuid.uuid4().hex[:16]
        log.error("internal error %s in run %s:\n%s", error_id, Path(run_dir).name, traceback.format_exc())
        outcome = Outcome("failed", f"internal error {error_id}; the worker's log has its details", failure="internal")
    outcome.warnings = results_warnings(run_dir)
    return outcome


def results_warnings(run_dir: str | Path) -> list[str] | None:
    """The ``warnings`` of a run's results, None when it wrote none."""
    try:
        return list(store.open_run(run_dir).attrs.get("warnings") or [])
    except FileNotFoundError:
        return None
