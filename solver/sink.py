"""The contract between a model run and whatever keeps its results.

``solver.run`` (and the fast model tiers) report only through an object with these methods;
``store.RunWriter`` is the real one, ``MemorySink`` keeps everything in memory for tests and for
in-process use. The solver never imports ``store`` or ``service``.

Call order: ``start`` once, then any number of ``gauges`` / ``bubbles`` / ``diagnostics`` /
``snapshot`` / ``checkpoint`` calls, then ``finish`` once (also after an error or a stop).

Arrays are float64. Each ``gauges``/``bubbles``/``diagnostics`` call carries a block of rows with
strictly increasing times, later than every earlier row of the same group.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from cases import case_hash

# Relative round-off allowed when a run's time is compared with a point of its output grid
# (k gauge_dt, k diagnostics_dt, a snapshot time, t_end): a sum of steps misses one by a few ulps.
TIME_RTOL = 1e-12

# Variables of each result group: name -> (units, long_name). The solver and the fast tiers
# write exactly these; the store copies the attributes onto the variables.
GAUGE_VARIABLES = {"pressure": ("Pa", "gauge pressure (Shepard-interpolated from water particles)")}
BUBBLE_VARIABLES = {
    "volume": ("m3", "bubble volume, sum of 2 pi r V over gas particles (P-12)"),
    "pressure_max": ("Pa", "maximum gas pressure"),
    "pressure_mean": ("Pa", "mass-weighted mean gas pressure"),
    "centroid_z": ("m", "volume-weighted centroid of the bubble on the axis"),
    "n_particles": ("1", "number of gas particles"),
}
DIAGNOSTIC_VARIABLES = {
    "mass": ("kg", "total mass of all fluid particles"),
    "energy": ("J", "total energy (kinetic + internal) of all fluid particles"),
    "n_particles": ("1", "number of fluid particles"),
    "dt": ("s", "time step"),
    "n_split": ("1", "cumulative particle splits (VAS)"),
    "n_merge": ("1", "cumulative particle merges (VAS)"),
    "n_axis_reflections": ("1", "cumulative reflections of particles at the axis"),
    "n_l_fallback": ("1", "particles whose renormalisation matrix fell back to identity, this step"),
    "step": ("1", "step number"),
}


def run_layout(case, solver_version: str, bubbles: list[str], variables: dict, attrs: dict,
               resume: bool = False) -> dict:
    """The layout that ``Sink.start`` takes (below) for a run of ``case``, by the SPH model or a
    fast tier: the case and its hash, the versions and gauges, the ``bubbles`` columns, the
    ``variables`` of each group written, the extra root ``attrs``."""
    return {
        "case": case.model_dump(mode="json"),
        "case_hash": case_hash(case),
        "solver_version": solver_version,
        "model": case.model,
        "gauges": [{"name": g.name, "r": g.r, "z": g.z} for g in case.gauges],
        "bubbles": bubbles,
        "variables": variables,
        "attrs": attrs,
        "resume": resume,
    }


def jsonable(value):
    """``value`` in plain JSON values, as the sink's ``attrs`` and a run's summary must be: numpy
    scalars and arrays as Python numbers and lists, tuples as lists, keys as strings, NaN and
    infinities as None (JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (np.ndarray, np.generic)):
        return jsonable(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class Sink(Protocol):
    def start(self, layout: dict[str, Any]) -> None:
        """``layout`` keys: ``case`` (JSON-able dict), ``case_hash``, ``solver_version``,
        ``model`` ("sph" | "ode" | "empirical"), ``gauges`` (list of {name, r, z}),
        ``bubbles`` (list of names, the store adds "total" last), ``variables`` ({group: {name:
        (units, long_name)}}), ``attrs`` (extra root attributes, JSON-able), and ``resume``
        (True when continuing from a checkpoint: keep what is there, append after it)."""

    def gauges(self, time: np.ndarray, pressure: np.ndarray) -> None:
        """``time`` (n,), ``pressure`` (n, n_gauges); NaN where a gauge has no water neighbours."""

    def bubbles(self, time: np.ndarray, **variables: np.ndarray) -> None:
        """Each variable (n, n_bubbles + 1); the last column is the total over all bubbles."""

    def diagnostics(self, time: np.ndarray, **variables: np.ndarray) -> None:
        """Each variable (n,)."""

    def snapshot(self, time: float, fields: dict[str, np.ndarray]) -> None:
        """All particle fields (each (N,)) at one instant."""

    def checkpoint(self, state: dict[str, Any]) -> None:
        """Full solver state: numpy arrays and JSON-able scalars; ``solver.restore`` reads it back."""

    def finish(self, status: str, message: str | None = None, wall_time: float = 0.0) -> None:
        """``status``: "successful", "failed" or "dismissed"; ``message`` says where and why."""


class MemorySink:
    """A sink that keeps every row in memory (tests, in-process runs)."""

    def __init__(self) -> None:
        self.layout: dict[str, Any] = {}
        self.rows: dict[str, list[tuple[np.ndarray, dict[str, np.ndarray]]]] = {
            "gauges": [], "bubbles": [], "diagnostics": []
        }
        self.snapshots: list[tuple[float, dict[str, np.ndarray]]] = []
        self.last_checkpoint: dict[str, Any] | None = None
        self.status: str | None = None
        self.message: str | None = None

    def start(self, layout):
        self.layout = layout

    def gauges(self, time, pressure):
        self.rows["gauges"].append((np.array(time), {"pressure": np.array(pressure)}))

    def bubbles(self, time, **variables):
        self.rows["bubbles"].append((np.array(time), {k: np.array(v) for k, v in variables.items()}))

    def diagnostics(self, time, **variables):
        self.rows["diagnostics"].append((np.array(time), {k: np.array(v) for k, v in variables.items()}))

    def snapshot(self, time, fields):
        self.snapshots.append((time, {k: np.array(v) for k, v in fields.items()}))

    def checkpoint(self, state):
        self.last_checkpoint = state

    def finish(self, status, message=None, wall_time=0.0):
        self.status, self.message = status, message

    def series(self, group: str, name: str) -> tuple[np.ndarray, np.ndarray]:
        """All rows of one variable, concatenated along time."""
        blocks = self.rows[group]
        if not blocks:
            return np.empty(0), np.empty(0)
        return np.concatenate([b[0] for b in blocks]), np.concatenate([b[1][name] for b in blocks])
