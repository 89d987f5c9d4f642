"""``run(model, sink, progress, should_stop)``: advance a model to t_end in chunks of steps and
stream its results to a sink (solver/sink.py); ``restore`` and ``estimate``.

Sampling: gauges and bubble histories are measured at the start of every step (on the stage the
first right-hand-side evaluation builds anyway) and written at the sample times k * gauge_dt by
linear interpolation between the two steps that bracket them; diagnostics are written at the first
step start at or after each k * diagnostics_dt (a fixed grid, so that round-off in dt does not
accumulate in their times); snapshots at their requested times exactly (the step is
shortened to land on them, and on t_end).

Chunks: steps are taken until about ``CHUNK_SECONDS`` of wall time have passed; then the rows are
handed to the sink, ``progress`` is called, ``should_stop`` is polled and, every
``output.checkpoint_every`` wall seconds, a checkpoint is written. A checkpoint is always taken at
a chunk boundary, after the rows up to it were handed over, so a run resumed from it neither loses
nor repeats a row.
"""

from __future__ import annotations

import math
import time as _time
from typing import Any, Callable

import numpy as np

from solver import bubbles, probes, threads
from solver.build import build
from solver.model import Model, Particles
from solver.sink import BUBBLE_VARIABLES, DIAGNOSTIC_VARIABLES, GAUGE_VARIABLES, TIME_RTOL, jsonable, run_layout
from solver.step import SolverError, Stepper
from solver.tiers.shock_factor import shock_factors

VERSION = "0.1.0"  # the package's version: pyproject.toml reads it from here
CHUNK_SECONDS = 0.5
REORDER_EVERY = 20  # steps between cell sorts of the real particles (memory locality)
BYTES_PER_PARTICLE = 1500  # peak memory per fluid particle, RK4 (benchmarks/throughput.py)


def estimate(case) -> dict[str, int]:
    """Particle count and memory of an SPH run, without building it (service limits)."""
    from solver.build import spacing
    from solver.domain import extents

    dx = spacing(case)
    r_max, z_min, z_max, *_ = extents(case, dx)
    n = int(round(r_max / dx)) * int(round((z_max - z_min) / dx))
    return {"n_particles": n, "memory_bytes": n * BYTES_PER_PARTICLE}


def checkpoint_state(model: Model) -> dict[str, Any]:
    """Full state of a run (for ``sink.checkpoint``): particles, time, step, counters, sampling
    cursor. The solver uses no random numbers."""
    return {
        "t": model.t,
        "step": model.step,
        "counters": dict(model.counters),
        "dt_first": model.info.get("dt_first", math.nan),
        "far_field": {k: np.array(v) for k, v in model.far_field.items()},
        "particles": {k: np.array(v) for k, v in model.parts.arrays().items()},
        "cursor": {k: (np.array(v) if isinstance(v, np.ndarray) else v) for k, v in model.cursor.items()},
        "solver_version": VERSION,
    }


def restore(case, state: dict[str, Any]) -> Model:
    """Rebuild the model of ``case`` and put the checkpointed state back in place."""
    model = build(case)
    model.parts = Particles.from_arrays(state["particles"])
    model.t = float(state["t"])
    model.step = int(state["step"])
    model.counters = {k: int(v) for k, v in state["counters"].items()}
    model.info["dt_first"] = float(state["dt_first"])
    model.far_field = {k: np.asarray(v, float) for k, v in state["far_field"].items()}
    model.cursor = dict(state["cursor"])
    model.resumed = True
    return model


class _Recorder:
    """Turns per-step measurements into rows at the sample times, buffered until a chunk ends."""

    def __init__(self, model: Model, grid: tuple):
        self.model = model
        self.grid = grid  # the stepper's cell grid (gauges search it)
        out = model.case.output
        self.gauge_dt = out.gauge_dt
        self.diag_dt = out.diagnostics_dt or 10.0 * out.gauge_dt
        self.n_bub = len(model.bubble_names)
        self.n_gauge = len(model.gauges["name"])
        self.snap_times = sorted(out.snapshot_times)
        self.rows: dict[str, list] = {"gauges": [], "bubbles": [], "diagnostics": []}
        cur = model.cursor
        cur.setdefault("next_sample", 0)
        cur.setdefault("next_diag", 0.0)
        cur.setdefault("next_snap", 0)
        cur.setdefault("peak_p", np.full(self.n_gauge, -np.inf))
        cur.setdefault("peak_t", np.full(self.n_gauge, np.nan))
        self.cur = cur
        if model.prelude is not None and not model.resumed:
            self._emit_prelude(model.prelude)

    def _emit_prelude(self, pre: dict) -> None:
        """Rows before the model's start time (``Model.prelude``, the remap's 1-D rows)."""
        times = pre["t"]
        if times.size == 0:
            return
        block = np.concatenate([pre["gauges"]] + [pre["bubbles"][k] for k in BUBBLE_VARIABLES], axis=1)
        self._emit(times, block)
        self.cur["next_sample"] = times.size

    def measure(self, stage, dt: float) -> None:
        """Record the state at the model's current time (start of a step, or the end)."""
        m, cur = self.model, self.cur
        t = m.t
        vec = probes.gauge_pressure(m.gauges["r"], m.gauges["z"], stage.ext, stage.ph, stage.kind, m.h, stage.start,
                                    stage.order, *self.grid) if self.n_gauge else np.empty(0)
        if self.n_bub:  # (no bubble rows in a scene without bubbles: no need to sum its gas)
            b = bubbles.bodies(m)
            vec = np.concatenate([vec] + [b[k] for k in BUBBLE_VARIABLES])
        k = int(cur["next_sample"])
        tk = k * self.gauge_dt
        if tk <= t * (1 + TIME_RTOL) and tk <= m.case.time.t_end * (1 + TIME_RTOL):
            t_prev = cur.get("prev_t", t)
            v_prev = cur.get("prev_v", vec)
            times = []
            while tk <= t * (1 + TIME_RTOL) and tk <= m.case.time.t_end * (1 + TIME_RTOL):
                times.append(tk)
                k += 1
                tk = k * self.gauge_dt
            times = np.array(times)
            a = np.clip((times - t_prev) / (t - t_prev), 0.0, 1.0) if t > t_prev else np.ones_like(times)
            block = v_prev[None, :] + a[:, None] * (vec - v_prev)[None, :]
            self._emit(times, block)
            cur["next_sample"] = k
        cur["prev_t"], cur["prev_v"] = t, vec
        if t >= cur["next_diag"] * (1 - TIME_RTOL):
            row = probes.diagnostics_row(m, dt)
            self.rows["diagnostics"].append((t, row))
            cur["next_diag"] = (math.floor(t / self.diag_dt * (1 + TIME_RTOL)) + 1) * self.diag_dt  # on the k diagnostics_dt grid

    def _emit(self, times, block):
        ng = self.n_gauge
        if ng:
            self.rows["gauges"].append((times, block[:, :ng]))
            p = block[:, :ng]
            with np.errstate(invalid="ignore"):
                for j in range(ng):
                    col = p[:, j]
                    if np.any(np.isfinite(col)):
                        i = int(np.nanargmax(col))
                        if col[i] > self.cur["peak_p"][j]:
                            self.cur["peak_p"][j], self.cur["peak_t"][j] = col[i], times[i]
        nb = self.n_bub + 1
        if self.n_bub:
            parts = {name: block[:, ng + q * nb: ng + (q + 1) * nb] for q, name in enumerate(BUBBLE_VARIABLES)}
            self.rows["bubbles"].append((times, parts))

    def next_event(self) -> float:
        """Earliest time the step must land on: the next snapshot time or t_end."""
        k = int(self.cur["next_snap"])
        t_end = self.model.case.time.t_end
        return min(self.snap_times[k], t_end) if k < len(self.snap_times) else t_end

    def snapshot_due(self) -> bool:
        k = int(self.cur["next_snap"])
        return k < len(self.snap_times) and self.model.t >= self.snap_times[k] * (1 - TIME_RTOL)

    def flush(self, sink) -> None:
        """Hand the buffered rows to the sink, one block per group."""
        if self.rows["gauges"]:
            sink.gauges(np.concatenate([r[0] for r in self.rows["gauges"]]),
                        np.concatenate([r[1] for r in self.rows["gauges"]]))
        if self.rows["bubbles"]:
            t = np.concatenate([r[0] for r in self.rows["bubbles"]])
            sink.bubbles(t, **{k: np.concatenate([r[1][k] for r in self.rows["bubbles"]]) for k in BUBBLE_VARIABLES})
        if self.rows["diagnostics"]:
            t = np.array([r[0] for r in self.rows["diagnostics"]])
            sink.diagnostics(t, **{k: np.array([r[1][k] for r in self.rows["diagnostics"]]) for k in DIAGNOSTIC_VARIABLES})
        self.rows = {"gauges": [], "bubbles": [], "diagnostics": []}


def layout(model: Model) -> dict[str, Any]:
    """What the sink needs to lay out the run's results (solver/sink.py)."""
    case = model.case
    variables = {"gauges": GAUGE_VARIABLES, "bubbles": BUBBLE_VARIABLES, "diagnostics": DIAGNOSTIC_VARIABLES}
    attrs = {"build": jsonable(model.info), "shock_factors": jsonable(shock_factors(case))}
    return run_layout(case, VERSION, list(model.bubble_names), variables, attrs, model.resumed) | {
        "resume_time": model.t if model.resumed else None}


def run_sph(model: Model, sink, progress: Callable | None = None, should_stop: Callable | None = None) -> dict:
    """Advance ``model`` to t_end (see the module docstring) with the parallel or the serial
    kernels, whichever ``threads.choose`` picks for its length (recorded in the build
    attributes as ``parallel``). Raises SolverError on blow-up, after ``sink.finish("failed",
    message)``."""
    parallel = model.info["parallel"] = threads.choose(model)
    with threads.use(parallel):
        return _advance(model, sink, progress, should_stop)


def _advance(model: Model, sink, progress: Callable | None, should_stop: Callable | None) -> dict:
    case = model.case
    t_end = case.time.t_end
    stepper = Stepper(model)
    rec = _Recorder(model, stepper.grid)
    wall0 = _time.perf_counter()
    last_ckpt = wall0
    sink.start(layout(model))
    status, message = "successful", None
    dt = 0.0
    try:
        while model.t < t_end * (1 - TIME_RTOL):
            if model.step >= case.time.max_steps:
                raise SolverError(f"time.max_steps = {case.time.max_steps} reached at t = {model.t:.6e} s before t_end = {t_end} s")
            chunk0 = _time.perf_counter()
            while model.t < t_end * (1 - TIME_RTOL) and _time.perf_counter() - chunk0 < CHUNK_SECONDS:
                if model.step % REORDER_EVERY == 0:
                    _reorder(model, stepper)
                target = rec.next_event()
                dt = stepper.step(target - model.t, observe=lambda stage, dt_: _observe(rec, sink, stage, dt_))
                if abs(model.t - target) < TIME_RTOL * max(t_end, 1e-30):
                    model.t = target
            rec.flush(sink)
            wall = _time.perf_counter() - wall0
            if progress is not None:
                frac = min(model.t / t_end, 1.0)
                progress(frac, model.t, {"step": model.step, "dt": dt, "n_particles": model.parts.n,
                                         "wall_time": wall, "eta": wall * (1 - frac) / max(frac, 1e-12)})
            if should_stop is not None and model.t < t_end * (1 - TIME_RTOL) and should_stop():
                status, message = "dismissed", f"stopped on request at t = {model.t:.6e} s, step {model.step}"
                break
            if _time.perf_counter() - last_ckpt >= case.output.checkpoint_every:
                sink.checkpoint(checkpoint_state(model))
                last_ckpt = _time.perf_counter()
        if status == "successful":
            stage = stepper.stage(model.parts.y)
            _observe(rec, sink, stage, dt)
            rec.flush(sink)
    except SolverError as exc:
        rec.flush(sink)
        sink.finish("failed", str(exc), _time.perf_counter() - wall0)
        raise
    except BaseException as exc:
        rec.flush(sink)
        sink.finish("failed", f"{type(exc).__name__}: {exc} (at t = {model.t:.6e} s, step {model.step})",
                    _time.perf_counter() - wall0)
        raise
    wall = _time.perf_counter() - wall0
    sink.finish(status, message, wall)
    peaks = {name: {"peak": float(rec.cur["peak_p"][j]), "time": float(rec.cur["peak_t"][j])}
             for j, name in enumerate(model.gauges["name"])}
    return {"status": status, "message": message, "t": model.t, "steps": model.step, "wall_time": wall,
            "n_particles": model.parts.n, "gauges": peaks}


def _observe(rec: _Recorder, sink, stage, dt) -> None:
    rec.measure(stage, dt)
    if rec.snapshot_due():
        P = rec.model.parts
        fields = {k: np.array(v) for k, v in P.arrays().items()}
        fields["area"] = P.area
        sink.snapshot(rec.model.t, fields)
        rec.cur["next_snap"] = int(rec.cur["next_snap"]) + 1


def _reorder(model: Model, stepper: Stepper) -> None:
    """Sort the real particles by cell so that neighbours sit close in memory."""
    from solver.neighbours import cell_sort_permutation

    P = model.parts
    perm = cell_sort_permutation(P.r, P.z, *stepper.grid)
    model.parts = P.take(perm)
    stepper.invalidate()
