"""Fast model tiers beside the SPH solver: ``model = "empirical"`` (shock fits),
``model = "ode"`` (spherical-bubble equations) and ``model = "1d"`` (one charge in free water by
a 1-D spherical Lagrangian Godunov scheme, solver/tiers/spherical.py, which documents its own
groups and attributes). ``solver.run`` calls ``run_tier`` for them.

Both write the same result groups as an SPH run (``gauges``: absolute pressure at each gauge,
``bubbles``: volume, gas pressure, centroid per bubble and in total) at ``output.gauge_dt`` from 0
to ``time.t_end``, and put their derived scalars into the root attributes (``layout["attrs"]``):

* ``empirical`` (cases with charges): per (gauge, charge) the Zamyshlyaev-Yakovlev and Cole
  peak, decay time, impulse and energy flux, the arrival time and the fit-range warnings; per
  charge the Cole/Willis bubble period and maximum radius. The gauge history is the
  Zamyshlyaev-Yakovlev one (the fit the paper compares with) on top of the ambient pressure.
* ``ode`` (cases with bubbles): per bubble the first maximum radius and its time, the first
  collapse (minimum radius) time and the gas pressure there, by the Keller-Miksis equation
  (``equation`` picks another); the gauges get the liquid pressure of the bubbles' flow.
* every tier, where the case has charges and gauges: ``shock_factors``.

Arrival model of the empirical shock (``empirical.arrival_time``): the front leaves the charge
surface at t = 0 and runs at the Rice-Walsh shock speed of the local Zamyshlyaev-Yakovlev peak
(references.md), t_a = int_R0^R dr / U_s(Pm(r)). The front is supersonic near the charge
(U_s = 1.65 km/s at the 127 MPa of the 8.3 kg case's 1 m gauge, 3.5 km/s at the charge surface
with the fit extrapolated below 6 R0), so for that gauge t_a = 0.462 ms where the acoustic
estimate (R - R0)/c0 gives 0.604 ms; both are in the attributes (``arrival_time``,
``arrival_time_acoustic``) as the bracket of this model's uncertainty.

The ODE tier integrates first (reporting progress and honouring ``should_stop`` between steps)
and then writes: its derived scalars must go into ``layout["attrs"]`` at ``sink.start``. A run
that fails or is stopped writes every row it computed before finishing "failed" / "dismissed".
"""

from __future__ import annotations

import dataclasses
import time as clock

import numpy as np

from cases import CaseError, case_hash
from solver.eos import charge_radius
from solver.sink import BUBBLE_VARIABLES, TIME_RTOL
from solver.tiers import bubble_ode, empirical
from solver.tiers.shock_factor import charge_distances, shock_factors

__all__ = ["DEFAULT_EQUATION", "ambient_pressure", "bubble_names", "charge_distances", "run_tier",
           "sample_times", "scene_of", "scene_of_model", "shock_factors"]

# Keller-Miksis by default: it has the compressible liquid's radiation loss that Rayleigh-Plesset
# lacks (on bubble-single RP rebounds to R0 with a collapse pressure of p_g0 = 4.92 MPa, KM gives
# 3.42 MPa), and Gilmore differs from it by 0.1 % in V_max and collapse pressure at the same cost
# (benchmarks/tiers_table.txt).
DEFAULT_EQUATION = "keller-miksis"
ROWS_PER_BLOCK = 1000  # rows per sink call; the store buffers them into its own chunks


def ambient_pressure(case, z):
    """Ambient absolute pressure at height z (method.md section 7, hydrostatics): with gravity
    p_inf(z) = p_atm + rho0 g (H - z); without gravity the whole scene is at the pressure of its
    origin, p_atm + rho0 g H (as the SPH solver's ``Model.p_ref``)."""
    env = case.environment
    p_ref = env.p_atm + case.water.rho0 * env.g * env.depth
    if not env.gravity:
        return np.full_like(np.asarray(z, dtype=float), p_ref)
    return p_ref - case.water.rho0 * env.g * np.asarray(z, dtype=float)


def sample_times(case) -> np.ndarray:
    """Row times 0, gauge_dt, 2 gauge_dt, ... up to t_end (inclusive within round-off)."""
    dt = case.output.gauge_dt
    return dt * np.arange(int(np.floor(case.time.t_end / dt * (1.0 + TIME_RTOL))) + 1)


def bubble_names(case) -> list[str]:
    """Names of the case's bubbles: the given name, else ``bubble<k>``."""
    return [b.name or f"bubble{k}" for k, b in enumerate(case.bubbles)]


def scene_of(case, equation: str = DEFAULT_EQUATION) -> bubble_ode.Scene:
    """The bubbles of a case as an ODE scene: real water (rho0, c0), hydrostatic far field at
    each centre."""
    z = np.array([b.z for b in case.bubbles])
    return bubble_ode.Scene(
        radius=[b.radius for b in case.bubbles],
        pressure=[b.pressure for b in case.bubbles],
        gamma=[b.gamma for b in case.bubbles],
        z=z,
        p_inf=ambient_pressure(case, z),
        rho=case.water.rho0,
        c=case.water.c0,
        equation=equation,
    )


def scene_of_model(model, equation: str = DEFAULT_EQUATION) -> bubble_ode.Scene:
    """The ODE scene of a built SPH model's initial state, its reference solution: ``scene_of``
    with each bubble's radius from the discrete gas volume sum m/rho (the whole body across a
    symmetry plane) and the model's water sound speed (the artificial Tait c0 where it has one)."""
    case, parts = model.case, model.parts
    sym = model.info["symmetry_factor"]
    volume = np.array([sym * np.sum(parts.m[parts.bubble == k] / parts.rho[parts.bubble == k])
                       for k in range(len(case.bubbles))])
    return dataclasses.replace(scene_of(case, equation), radius=(3.0 * volume / (4.0 * np.pi)) ** (1.0 / 3.0),
                               c=model.info.get("tait_c0", case.water.c0))


def _layout(case, attrs: dict, gauge_note: str, bubbles: list[str]) -> dict:
    import solver

    return {
        "case": case.model_dump(mode="json"),
        "case_hash": case_hash(case),
        "solver_version": solver.__version__,
        "model": case.model,
        "gauges": [{"name": g.name, "r": g.r, "z": g.z} for g in case.gauges],
        "bubbles": bubbles,
        "variables": {
            "gauges": {"pressure": ("Pa", f"absolute pressure, {gauge_note}")},
            "bubbles": BUBBLE_VARIABLES,
        },
        "attrs": attrs,
        "resume": False,
    }


def _shock_attrs(case) -> dict:
    """Empirical shock results per (gauge, charge) and bubble fits per charge."""
    rho_c = case.water.rho0 * case.water.c0
    shock, warnings = [], []
    for pair in charge_distances(case):
        charge = case.charges[pair["charge"]]
        R, R0 = pair["distance"], charge_radius(charge.mass)
        entry = {**pair, "charge_radius": R0, "R_over_R0": R / R0}
        if R <= R0:
            entry["warnings"] = [f"gauge {pair['gauge']} lies inside charge {pair['charge']}: no water, pressure NaN"]
        else:
            entry.update(
                arrival_time=empirical.arrival_time(charge.mass, R, case.water.rho0),
                arrival_time_acoustic=(R - R0) / case.water.c0,
                zamyshlyaev_yakovlev=empirical.zamyshlyaev_yakovlev(charge.mass, R, rho_c),
                cole=empirical.cole(charge.mass, R),
                warnings=[f"gauge {pair['gauge']}: {w}" for w in empirical.fit_warnings(charge.mass, R)],
            )
        shock.append(entry)
        warnings += entry["warnings"]
    if len(case.charges) > 1:
        warnings.append("several charges: the gauge histories are the sum of each charge's fit (acoustic superposition)")
    depth = [case.environment.depth - c.z for c in case.charges]
    bubble = [
        {"charge": k, "depth": H, "period": empirical.bubble_period(c.mass, H), "max_radius": empirical.bubble_max_radius(c.mass, H)}
        for k, (c, H) in enumerate(zip(case.charges, depth))
    ]
    return {"shock": shock, "bubble_fits": bubble, "warnings": warnings}


def _empirical_pressure(case, shock: list[dict], times: np.ndarray) -> np.ndarray:
    """Gauge rows (n_t, n_gauges): ambient plus the sum of each charge's ZY history."""
    names = [g.name for g in case.gauges]
    z = np.array([g.z for g in case.gauges])
    p = np.repeat(ambient_pressure(case, z)[None, :], times.size, axis=0)
    for entry in shock:
        j = names.index(entry["gauge"])
        if "zamyshlyaev_yakovlev" not in entry:
            p[:, j] = np.nan
            continue
        fit = entry["zamyshlyaev_yakovlev"]
        p[:, j] += empirical.zy_history(times - entry["arrival_time"], fit["peak_pressure"], fit["decay_time"])
    return p


def _gauge_pressure(case, scene, R, U, A) -> np.ndarray:
    """Gauge rows of the ODE tier (n_t, n_gauges); see ``bubble_ode.liquid_pressure``."""
    r = np.array([g.r for g in case.gauges])
    z = np.array([g.z for g in case.gauges])
    return bubble_ode.liquid_pressure(scene, R, U, A, r, z, ambient_pressure(case, z))


def _bubble_rows(case, scene, R) -> dict:
    """Bubble rows: volume, gas pressure (max = mean for a uniform spherical bubble), centre,
    n_particles = 0; the last column is the total (volume sum, max pressure, gas-mass-weighted
    mean pressure, volume-weighted centroid)."""
    V = 4.0 / 3.0 * np.pi * R**3
    p = scene.gas_pressure(R)
    mass = np.array([b.density for b in case.bubbles]) * 4.0 / 3.0 * np.pi * scene.radius**3
    z = np.broadcast_to(scene.z, R.shape)
    return {
        "volume": np.column_stack([V, V.sum(axis=1)]),
        "pressure_max": np.column_stack([p, p.max(axis=1)]),
        "pressure_mean": np.column_stack([p, p @ mass / mass.sum()]),
        "centroid_z": np.column_stack([z, (V * z).sum(axis=1) / V.sum(axis=1)]),
        "n_particles": np.zeros((R.shape[0], scene.n + 1)),
    }


def _extrema_attrs(case, scene, extrema) -> list[dict]:
    out = []
    for k, name in enumerate(bubble_names(case)):
        mine = [e for e in extrema if e[1] == k]
        first_max = next((e for e in mine if e[2] == "max"), None)
        first_min = next((e for e in mine if e[2] == "min"), None)
        entry = {"bubble": name, "p_inf": float(scene.p_inf[k])}
        if first_max:
            entry.update(max_radius=first_max[3], max_time=first_max[0])
        if first_min:
            p = scene.pressure[k] * (scene.radius[k] / first_min[3]) ** (3.0 * scene.gamma[k])
            entry.update(min_radius=first_min[3], collapse_time=first_min[0], collapse_pressure=float(p))
        out.append(entry)
    return out


def _overlap_warnings(case, scene, blocks) -> list[str]:
    """The coupled model treats each bubble as a sphere; say from when two of them would overlap
    (R_i + R_j >= d_ij), after which its results are no longer a model of the pair."""
    out = []
    names = bubble_names(case)
    for i in range(scene.n):
        for j in range(i + 1, scene.n):
            d = abs(scene.z[i] - scene.z[j])
            for b in blocks:
                hit = np.nonzero(b.R[:, i] + b.R[:, j] >= d)[0]
                if hit.size:
                    out.append(f"bubbles {names[i]} and {names[j]} overlap as spheres from t = {b.t[hit[0]]:.4g} s "
                               f"(R_i + R_j >= d = {d:.4g} m): the spherical pair model does not hold after that")
                    break
    return out


class _Peaks:
    """Running maximum of each gauge's pressure over the rows written, and its time."""

    def __init__(self, case):
        self.names = [g.name for g in case.gauges]
        self.peak = np.full(len(self.names), -np.inf)
        self.time = np.full(len(self.names), np.nan)

    def add(self, t: np.ndarray, p: np.ndarray) -> None:
        if t.size == 0 or not self.names:
            return
        q = np.where(np.isnan(p), -np.inf, p)
        i = np.argmax(q, axis=0)
        best = q[i, np.arange(q.shape[1])]
        better = best > self.peak
        self.peak[better], self.time[better] = best[better], t[i[better]]

    def summary(self) -> dict:
        """{gauge: {peak, time}}; None for a gauge that only ever recorded NaN."""
        return {
            name: {"peak": float(p), "time": float(t)} if np.isfinite(p) else {"peak": None, "time": None}
            for name, p, t in zip(self.names, self.peak, self.time)
        }


def run_tier(case, sink, progress=None, should_stop=None, equation: str = DEFAULT_EQUATION) -> dict:
    """Run a fast tier (``case.model`` "empirical", "ode" or "1d") into ``sink``; return the summary
    ``{status, message, t, steps, wall_time, n_particles (0), gauges: {name: {peak, time}}}``
    like ``solver.run``. ``equation`` ("rayleigh-plesset", "keller-miksis", "gilmore") picks the
    bubble equation of the ODE tier. Raises ``solver.SolverError`` when the ODE integration
    fails (after ``sink.finish("failed", ...)``)."""
    start = clock.perf_counter()
    times = sample_times(case)
    attrs = {"shock_factors": shock_factors(case)} if case.charges and case.gauges else {}
    if case.model == "empirical":  # the schema has checked that the scene fits the model
        return _run_empirical(case, sink, times, attrs, start, progress, should_stop)
    if case.model == "ode":
        return _run_ode(case, sink, times, attrs, start, progress, should_stop, equation)
    if case.model == "1d":
        from solver.tiers import spherical

        return spherical.run(case, sink, times, attrs, start, progress, should_stop)
    raise CaseError([("model", f"run_tier runs 'empirical', 'ode' or '1d', not {case.model!r}")])


def _summary(status, t, steps, start, peaks, message=None) -> dict:
    return {"status": status, "message": message, "t": float(t), "steps": int(steps),
            "wall_time": clock.perf_counter() - start, "n_particles": 0, "gauges": peaks}


def _run_empirical(case, sink, times, attrs, start, progress, should_stop) -> dict:
    attrs |= _shock_attrs(case)
    attrs["tier"] = {"model": "empirical", "gauge_history": "zamyshlyaev-yakovlev", "arrival": "Rice-Walsh speed of the ZY peak from the charge surface"}
    sink.start(_layout(case, attrs, "ambient + Zamyshlyaev-Yakovlev fit", []))
    peaks, status, hi = _Peaks(case), "successful", 0
    for lo in range(0, times.size, ROWS_PER_BLOCK):
        hi = min(lo + ROWS_PER_BLOCK, times.size)
        pressure = _empirical_pressure(case, attrs["shock"], times[lo:hi])
        sink.gauges(times[lo:hi], pressure)
        peaks.add(times[lo:hi], pressure)
        if progress:
            progress(hi / times.size, float(times[hi - 1]),
                     {"step": hi, "dt": case.output.gauge_dt, "n_particles": 0, "wall_time": clock.perf_counter() - start})
        if should_stop and should_stop() and hi < times.size:
            status = "dismissed"
            break
    message = f"stopped on request at t = {times[hi - 1]:.6e} s" if status == "dismissed" else None
    summary = _summary(status, times[hi - 1], hi, start, peaks.summary(), message)
    sink.finish(status, message, summary["wall_time"])
    return summary


def _run_ode(case, sink, times, attrs, start, progress, should_stop, equation) -> dict:
    scene = scene_of(case, equation)
    blocks, extrema, status, message = [], [], "successful", None
    try:
        for block, extrema in bubble_ode.march(scene, times, rows_per_block=ROWS_PER_BLOCK):
            blocks.append(block)
            if progress:
                progress(block.t[-1] / times[-1], float(block.t[-1]),
                         {"step": block.steps, "dt": block.dt, "n_particles": 0, "wall_time": clock.perf_counter() - start})
            if should_stop and should_stop() and block.t[-1] < times[-1]:
                status = "dismissed"
                break
    except (bubble_ode.OdeFailure, np.linalg.LinAlgError) as exc:
        status, message = "failed", str(exc)
    if status == "dismissed":
        message = f"stopped on request at t = {blocks[-1].t[-1]:.6e} s, step {blocks[-1].steps}"
    attrs["bubble_ode"] = _extrema_attrs(case, scene, extrema)
    attrs["warnings"] = _overlap_warnings(case, scene, blocks)
    attrs["tier"] = {"model": "ode", "equation": equation, "rtol": bubble_ode.RTOL, "integrator": f"scipy {bubble_ode.METHOD}"}
    sink.start(_layout(case, attrs, f"ambient + flow of the bubbles ({equation})", bubble_names(case)))
    peaks, t_done, steps = _Peaks(case), 0.0, 0
    for block in blocks:
        p = _gauge_pressure(case, scene, block.R, block.U, block.A)
        sink.gauges(block.t, p)
        sink.bubbles(block.t, **_bubble_rows(case, scene, block.R))
        peaks.add(block.t, p)
        t_done, steps = block.t[-1], block.steps
    summary = _summary(status, t_done, steps, start, peaks.summary(), message)
    sink.finish(status, message, summary["wall_time"])
    if status == "failed":
        from solver import SolverError

        raise SolverError(message)
    return summary
