"""The ODE tier, ``model = "ode"`` (cases with bubbles): each bubble a sphere by the equations of
``solver.tiers.bubble_ode``, written by ``run`` (``run_tier`` calls it).

Attributes: per bubble the first maximum radius and its time, the first collapse (minimum radius)
time and the gas pressure there, by the Keller-Miksis equation (``equation`` picks another); the
gauges get the liquid pressure of the bubbles' flow. The tier integrates first (reporting progress
and honouring ``should_stop`` between steps) and then writes: its derived scalars must go into
``layout["attrs"]`` at ``sink.start``.
"""

from __future__ import annotations

import dataclasses
import time as clock

import numpy as np

from solver.tiers import bubble_ode
from solver.tiers.run import ROWS_PER_BLOCK, Peaks, ambient_pressure, bubble_names, tier_layout, tier_summary

# Keller-Miksis by default: it has the compressible liquid's radiation loss that Rayleigh-Plesset
# lacks (on bubble-single RP rebounds to R0 with a collapse pressure of p_g0 = 4.92 MPa, KM gives
# 3.42 MPa), and Gilmore differs from it by 0.1 % in V_max and collapse pressure at the same cost
# (benchmarks/tiers_table.txt).
DEFAULT_EQUATION = "keller-miksis"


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


def run(case, sink, times, attrs, start, progress, should_stop, equation) -> dict:
    """``run_tier`` for ``model = "ode"``: integrate (progress, should_stop), then write every
    group into ``sink``; SolverError after ``sink.finish("failed", ...)`` when the integration
    fails."""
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
    sink.start(tier_layout(case, attrs, f"ambient + flow of the bubbles ({equation})", bubble_names(case)))
    peaks, t_done, steps = Peaks(case), 0.0, 0
    for block in blocks:
        p = _gauge_pressure(case, scene, block.R, block.U, block.A)
        sink.gauges(block.t, p)
        sink.bubbles(block.t, **_bubble_rows(case, scene, block.R))
        peaks.add(block.t, p)
        t_done, steps = block.t[-1], block.steps
    result = tier_summary(status, t_done, steps, start, peaks.summary(), message)
    sink.finish(status, message, result["wall_time"])
    if status == "failed":
        from solver import SolverError

        raise SolverError(message)
    return result
