"""The 1-D spherical tier, ``model = "1d"``: one TNT charge in free water by the Lagrangian
Godunov scheme of ``solver.tiers.lagrangian1d``, with the SPH's materials (``solver.build.materials``:
Mie-Grueneisen water of the case's rho0 and c0, JWL TNT products).

Scene (cases/free_field.py refuses the others): the charge, radius R0 = (3 W / (4 pi 1630))^(1/3),
in N cells (N = resolution.particles_per_radius rounded, or round(R0 / resolution.dx); spacing
h = R0/N), water cells of the same spacing beyond it; only the window that the shock has reached
(plus lagrangian1d.MARGIN cells) is computed, the water beyond it is undisturbed.

Initial state: an instantaneous constant-volume detonation, products at rest at the TNT density
1630 kg/m^3 with e = eos.TNT_E0 (p = 8.38 GPa by the JWL), water at rest at the ambient pressure
of the charge's depth (``ambient_pressure``, the SPH's p_ref), its density by the inverse EOS and
e = 0. The total energy is then the charge's detonation energy W e0.

Results (the groups of every tier, ``run``): a gauge at (r, z) reads the pressure at the fixed
distance sqrt(r^2 + (z - z_charge)^2) (``lagrangian1d``: linear between cell midpoints, NaN inside
the products); the products are one bubble (volume, max and mass-weighted mean pressure, centroid
at the charge, n_particles = N); diagnostics as the SPH's. The derived scalars per gauge
(solver/tiers/shock_scalars.py, root attribute ``shock``) come from the pressure of every step,
not from the ``output.gauge_dt`` samples (1 us sampling would clip a 0.13 ms decay's peak by
0.75 %); the run keeps one record row a step (9 + n_gauges floats) until it writes.
"""

from __future__ import annotations

import math
import time as clock
from dataclasses import dataclass

import numpy as np

from cases import CaseError
from solver import eos
from solver.build import materials
from solver.sink import DIAGNOSTIC_VARIABLES, TIME_RTOL
from solver.tiers import lagrangian1d as lg
from solver.tiers.run import Peaks, ambient_pressure, sample_times, tier_layout, tier_summary
from solver.tiers.shock_scalars import gauge_scalars, shock_scalars  # noqa: F401  (shock_scalars re-exported)

CELL_STEPS_PER_CALL = 4.0e6  # cell updates per kernel call (about a second): progress, should_stop


@dataclass(frozen=True)
class Scene:
    """A case's charge as the 1-D model sees it: radius R0, N cells across it of spacing h, z of
    the charge, ambient pressure and density of the water, gauge distances from the charge."""

    radius: float
    cells: int
    spacing: float
    z: float
    p_ambient: float
    rho_ambient: float
    distances: np.ndarray


def scene_of(case, cells_per_radius: int | None = None) -> Scene:
    """The 1-D scene of a case with one charge and no bubbles (CaseError otherwise; the schema
    refuses the rest of what ``model = "1d"`` cannot stand for, cases/free_field.py), with the
    case's resolution unless ``cells_per_radius`` is given."""
    if len(case.charges) != 1 or case.bubbles:
        raise CaseError([("charges", "the 1-D tier needs exactly one charge and no bubbles")])
    charge = case.charges[0]
    R0 = eos.charge_radius(charge.mass)
    res = case.resolution
    if cells_per_radius is None:
        cells_per_radius = res.particles_per_radius if res.particles_per_radius is not None else R0 / res.dx
    cells = max(1, round(cells_per_radius))
    p_a = float(ambient_pressure(case, charge.z))
    kinds, pars, index = materials(case, p_a)
    rho_a = eos.density(kinds[index["water"]], pars[index["water"]], p_a, 0.0)
    distances = np.array([math.hypot(g.r, g.z - charge.z) for g in case.gauges])
    return Scene(R0, cells, R0 / cells, charge.z, p_a, rho_a, distances)


def initial_grid(case, scene: Scene) -> lg.Grid:
    """The detonated charge and 2 MARGIN water cells (module docstring), nodes at k h."""
    kinds, pars, index = materials(case, scene.p_ambient)
    water, products = index["water"], index["jwl"]
    n = scene.cells + 2 * lg.MARGIN
    inner = np.arange(n) < scene.cells
    return lg.Grid.from_cells(
        lg.SPHERICAL, kinds, pars, scene.spacing * np.arange(n + 1),
        rho=np.where(inner, eos.TNT_JWL[0], scene.rho_ambient), u=np.zeros(n), e=np.where(inner, eos.TNT_E0, 0.0),
        mat=np.where(inner, products, water), n_inner=scene.cells, h=scene.spacing,
        outer=(water, scene.rho_ambient, scene.p_ambient))


def _front_floor(grid: lg.Grid) -> float:
    """Excess pressure below which there is no front yet (far below any wave, above round-off)."""
    return lg.DISTURBED * grid.outer[1] * grid.outer_c**2


@dataclass
class Result:
    """A finished (or stopped) 1-D run: the record rows of every state (lagrangian1d columns), the
    final grid, status ("successful", "dismissed", "failed") and message."""

    scene: Scene
    grid: lg.Grid
    records: np.ndarray
    status: str
    message: str | None

    @property
    def t(self) -> np.ndarray:
        return self.records[:, lg.T]

    def gauge_excess(self) -> np.ndarray:
        """Excess pressure p - p_ambient of every state at each gauge, (n_states, n_gauges)."""
        return self.records[:, lg.N_COLUMNS:] - self.scene.p_ambient


def simulate(case, t_end=None, radius=math.inf, progress=None, should_stop=None, cells_per_radius=None) -> Result:
    """Run the 1-D model of ``case`` (``scene_of``) to ``t_end`` (default time.t_end) or until its
    shock front passes ``radius``; ``progress(fraction, t, info)`` after each kernel call,
    ``should_stop()`` polled there. Steps are bounded by time.max_steps (then "failed")."""
    scene = scene_of(case, cells_per_radius)
    grid = initial_grid(case, scene)
    t_end = case.time.t_end if t_end is None else t_end
    blocks, status, message = [], "successful", None
    wall0 = clock.perf_counter()
    while True:
        rows = max(16, int(CELL_STEPS_PER_CALL / grid.n))
        code, block = grid.advance(t_end, scene.distances, max_rows=rows, r_stop=radius,
                                   max_steps=case.time.max_steps - grid.steps, p_min=_front_floor(grid))
        blocks.append(block)
        where = f"t = {grid.t:.6e} s, step {grid.steps}"
        if progress:
            frac = grid.t / t_end if math.isfinite(t_end) else 0.0
            progress(frac, grid.t, {"step": grid.steps, "dt": float(block[-1, lg.DT]) if len(block) else 0.0,
                                    "n_particles": grid.n, "wall_time": clock.perf_counter() - wall0})
        if code == lg.FAILED:
            status, message = "failed", f"1-D tier: a cell inverted or went non-finite at {where}"
            break
        if code == lg.FRONT or (code == lg.DONE and grid.t >= t_end):
            break
        if code == lg.DONE:
            status = "failed"
            message = f"time.max_steps = {case.time.max_steps} reached at {where} before t_end = {t_end} s"
            break
        if should_stop and should_stop():
            status, message = "dismissed", f"stopped on request at {where}"
            break
    return Result(scene, grid, np.concatenate(blocks), status, message)


@dataclass
class Histories:
    """Gauge pressure (absolute, Pa) at the case's sample times, (n_t, n_gauges), with the derived
    scalars per gauge and the whole run."""

    t: np.ndarray
    pressure: np.ndarray
    scalars: list[dict]
    result: Result


def gauge_histories(case) -> Histories:
    """Run the 1-D model of ``case`` (any model field; one charge, no bubbles) to time.t_end and
    return its gauge histories at output.gauge_dt, without a sink."""
    result = simulate(case)
    times = sample_times(case)
    times = times[times <= result.t[-1]]
    pressure = _sampled(times, result.t, result.records[:, lg.N_COLUMNS:])
    return Histories(times, pressure, gauge_scalars(case, result), result)


@dataclass
class Profile:
    """The 1-D solution at time ``t`` when its shock front stands at ``front`` (m from the charge
    centre): per cell the midpoint radius ``r``, the ``nodes`` (n + 1), density, velocity,
    specific internal energy, pressure (all SI) and ``products`` (True for detonation products,
    False for water). Beyond nodes[-1] the water is undisturbed at ``p_ambient``, ``rho_ambient``.
    ``result``: the run that led there (its record rows hold the gauge and products histories)."""

    t: float
    front: float
    r: np.ndarray
    nodes: np.ndarray
    rho: np.ndarray
    u: np.ndarray
    e: np.ndarray
    p: np.ndarray
    products: np.ndarray
    p_ambient: float
    rho_ambient: float
    result: Result


def state_at_shock_radius(case, radius: float, cells_per_radius: int | None = None) -> Profile:
    """Run the 1-D model of ``case`` (one charge, no bubbles, whatever ``case.model``; gravity is
    not modelled; the case's resolution unless ``cells_per_radius`` is given) until its shock
    front (the outermost half-peak point of the water's excess pressure) first stands at or
    beyond ``radius`` m from the charge centre, and return the cell profiles there (the end of
    that step: the front is at most one step's travel past ``radius``). Raises ValueError for a
    radius inside the charge, ``solver.SolverError`` if the run fails."""
    scene = scene_of(case, cells_per_radius)
    if not radius > scene.radius:
        raise ValueError(f"radius: {radius} m lies inside the charge (R0 = {scene.radius:.6g} m)")
    result = simulate(case, t_end=math.inf, radius=radius, cells_per_radius=cells_per_radius)
    if result.status != "successful":
        from solver import SolverError

        raise SolverError(result.message)
    s = result.grid.state()
    return Profile(result.grid.t, float(result.records[-1, lg.FRONT_R]), s["r"], s["nodes"], s["rho"], s["u"],
                   s["e"], s["p"], np.arange(result.grid.n) < result.grid.n_inner, scene.p_ambient, scene.rho_ambient,
                   result)


def bubble_rows(scene: Scene, times: np.ndarray, t: np.ndarray, records: np.ndarray) -> dict[str, np.ndarray]:
    """The products as the one bubble of the ``bubbles`` group (and its total column), from the
    record rows at times t, sampled at ``times``."""
    rows = {name: _sampled(times, t, records[:, [col, col]]) for name, col in
            (("volume", lg.INNER_VOLUME), ("pressure_max", lg.INNER_P_MAX), ("pressure_mean", lg.INNER_P_MEAN))}
    return rows | {"centroid_z": np.full((times.size, 2), scene.z),
                   "n_particles": np.full((times.size, 2), float(scene.cells))}


def rows_before(case, result: Result, t_stop: float) -> dict:
    """The gauge and bubble rows of a 1-D run at the case's sample times before ``t_stop``:
    {"t", "gauges" (absolute pressure, n_t x n_gauges), "bubbles" (``bubble_rows``)}."""
    times = sample_times(case)
    times = times[times < t_stop]
    t = result.t
    return {"t": times, "gauges": _sampled(times, t, result.records[:, lg.N_COLUMNS:]),
            "bubbles": bubble_rows(result.scene, times, t, result.records)}


def _sampled(times, t, values):
    """Columns of ``values`` (rows at times t) linearly interpolated at ``times``."""
    return np.column_stack([np.interp(times, t, v) for v in values.T]) if values.shape[1] else np.empty((times.size, 0))


def run(case, sink, times, attrs, start, progress=None, should_stop=None) -> dict:
    """``run_tier`` for ``model = "1d"``: integrate (progress, should_stop), then write every
    group into ``sink`` with the derived scalars in the root attributes; SolverError after
    ``sink.finish("failed", ...)`` when the run fails."""
    result = simulate(case, progress=progress, should_stop=should_stop)
    rec, scene, grid = result.records, result.scene, result.grid
    charge_energy = case.charges[0].mass * eos.TNT_E0
    attrs["shock"] = gauge_scalars(case, result)
    attrs["warnings"] = [w for entry in attrs["shock"] for w in entry["warnings"]]
    attrs["tier"] = {
        "model": "1d", "geometry": "spherical", "scheme": "Lagrangian Godunov, two-shock Riemann solver "
        "(Dukowicz 1985), MUSCL-minmod on u and p, SSP-RK2", "cfl": lg.CFL, "cells_per_radius": scene.cells,
        "spacing": scene.spacing, "charge_radius": scene.radius, "p_ambient": scene.p_ambient,
        "charge_energy": charge_energy,
        "energy_error": float(np.max(np.abs(rec[:, lg.ENERGY] - rec[0, lg.ENERGY])) / rec[0, lg.ENERGY]),
        "cells_max": int(rec[:, lg.N_ACTIVE].max()),
    }
    layout = tier_layout(case, attrs, "1-D spherical Lagrangian Godunov, linear between cell midpoints", ["products"])
    layout["variables"]["diagnostics"] = DIAGNOSTIC_VARIABLES
    sink.start(layout)
    t = rec[:, lg.T]
    times = times[times <= t[-1]]
    peaks = Peaks(case)
    if case.gauges:
        p = _sampled(times, t, rec[:, lg.N_COLUMNS:])
        sink.gauges(times, p)
        peaks.add(times, p)
    sink.bubbles(times, **bubble_rows(scene, times, t, rec))
    diag_dt = case.output.diagnostics_dt or 10.0 * case.output.gauge_dt
    rows = np.unique(np.searchsorted(t, diag_dt * np.arange(int(t[-1] / diag_dt * (1 + TIME_RTOL)) + 1)))
    rows = rows[rows < t.size]
    zeros = np.zeros(rows.size)
    sink.diagnostics(t[rows], mass=rec[rows, lg.MASS], energy=rec[rows, lg.ENERGY], n_particles=rec[rows, lg.N_ACTIVE],
                     dt=rec[rows, lg.DT], n_split=zeros, n_merge=zeros, n_axis_reflections=zeros, n_l_fallback=zeros,
                     step=rows.astype(float))
    summary = tier_summary(result.status, grid.t, grid.steps, start, peaks.summary(), result.message)
    summary["n_particles"] = grid.n
    sink.finish(result.status, result.message, summary["wall_time"])
    if result.status == "failed":
        from solver import SolverError

        raise SolverError(result.message)
    return summary
