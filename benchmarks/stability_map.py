"""Stability map of the extremes (issue 13, part 4): small runs over the corners of the case space.

    NUMBA_NUM_THREADS=1 python benchmarks/stability_map.py            # every cell -> stability_map.txt
    NUMBA_NUM_THREADS=1 python benchmarks/stability_map.py --only cfl  # the cells whose name has 'cfl'

Every cell is a case (a library case with overrides: coarse, short) that goes the way a user's
would: validated (``cases.load``), assessed as the service does before queueing
(``service.checks.assess`` and ``refusals`` against the default limits), built and run to t_end in
its own process (so that a crash or a hang is seen as one, with ``TIMEOUT_S``). Its verdict:

* ``ok``: the run ended successful at t_end with every bubble and diagnostics row finite, the
  fluid mass unchanged to 1e-12, and a step count within a factor 3 of ``solver.cost.stepping`` (a
  sane step count); a gauge's NaN rows (no water near it: inside the products or a bubble) are
  noted, as the results' warnings say them;
* ``refused``: a clear error before anything runs, naming the field (and the message);
* ``FAILED``: the run stopped with a solver error (a blow-up the validation should have refused);
* ``WRONG``: it ended successful but a check above fails (the message says which);
* ``CRASH`` / ``HANG``: the process died or did not end within ``TIMEOUT_S``.

Only the first two are acceptable. The charge cells put the gauge at 5 charge radii and end when
the front has passed it (t_end = 6 R0 / c0), so that every charge mass is the same scaled run.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

from solver.eos import charge_radius

HERE = Path(__file__).parent
TIMEOUT_S = 600.0


def shock(mass=8.3, ppr=5, distance=5.0, **overrides) -> tuple[str, dict]:
    """The library charge of ``mass`` kg at ``ppr`` per radius on the auto domain, its gauge at
    ``distance`` charge radii on the equator, to 1.2 x the front's arrival there."""
    r0 = float(charge_radius(mass))
    return "shock-tnt-8.3kg", {"charges.0.mass": mass, "resolution.particles_per_radius": ppr,
                               "domain.size": "auto", "gauges.0.r": distance * r0,
                               "time.t_end": 1.2 * distance * r0 / 1480.0, "output.gauge_dt": 1e-6 * r0 / 0.1064,
                               **overrides}


# the bubbles' default domain: a 6 cm box with a 6 mm far-field sponge
BOX = {"domain.shape": "box", "domain.sponge_velocity": False, "domain.sponge_far_field": True,
       "domain.r_max": 0.03, "domain.z_min": -0.03, "domain.z_max": 0.03, "domain.sponge": 0.006}


def bubble(ratio=44.3, density=10.0, gamma=1.25, dx=1.0e-3, domain=BOX, **overrides) -> tuple[str, dict]:
    """The library bubble (R0 3.06 mm at 1 m depth, p_inf 111 kPa) with p_g0 = ``ratio`` p_inf,
    coarse (dx 1 mm), for 0.1 ms in ``domain`` (default BOX), its gauge at 2 cm."""
    return "bubble-single", {"bubbles.0.pressure": ratio * 111_135.0, "bubbles.0.density": density,
                             "bubbles.0.gamma": gamma, "resolution.dx": dx, "time.t_end": 1.0e-4, **domain,
                             "gauges.0.r": 0.02, "output.gauge_dt": 1e-6, **overrides}


def cells() -> dict[str, tuple[str, dict]]:
    out = {}
    for m in (0.01, 0.1, 1.0, 10.0, 100.0, 1000.0):
        out[f"mass {m:g} kg"] = shock(mass=m)
    for depth in (0.0, 10.0, 100.0, 1000.0, 12000.0):
        out[f"depth {depth:g} m"] = shock(**{"environment.depth": depth})
    out["depth 1000 m, gravity, explicit box"] = shock(**{"environment.depth": 1000.0, "environment.gravity": True,
                                                          "domain.size": "explicit", "domain.r_max": 0.8,
                                                          "domain.z_min": -0.8, "domain.z_max": 0.8})
    for ppr in (1, 2, 4, 10, 20, 40):  # the finest levels with their gauge nearer (a short run)
        out[f"ppr {ppr}"] = shock(ppr=ppr, distance=5.0 if ppr <= 10 else 2.0)
    for integrator in ("rk4", "pc"):
        for cfl in (0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 5.0, 10.0):
            out[f"cfl {cfl:g} {integrator}"] = shock(**{"time.cfl": cfl, "time.integrator": integrator})
    for cfl in (0.5, 1.0):
        out[f"cfl {cfl:g} bubble"] = bubble(**{"time.cfl": cfl})
    for hf in (1.0, 1.2, 1.3, 2.0, 2.5):
        out[f"h/dx {hf:g} shock"] = shock(**{"resolution.h_factor": hf})
        out[f"h/dx {hf:g} bubble"] = bubble(**{"resolution.h_factor": hf})
    for ratio in (0.5, 10.0, 100.0, 1000.0, 1.0e4):
        out[f"bubble p_g0/p_inf {ratio:g}"] = bubble(ratio=ratio)
    for density in (0.1, 1.0, 10.0, 100.0):
        out[f"bubble gas {density:g} kg/m3"] = bubble(density=density)
    for gamma in (1.1, 1.25, 1.4, 1.67):
        out[f"bubble gamma {gamma:g}"] = bubble(gamma=gamma)
    out["bubble in the far-field sphere"] = bubble(domain={"domain.shape": "sphere", "domain.radius": 0.03},
                                                   **{"environment.gravity": False, "domain.mirror_z": 0.0})
    out["bubble cut by the mirror plane"] = bubble(**{"domain.mirror_z": 0.001, "domain.z_min": 0.001,
                                                      "domain.walls": ["outer", "top"], "gauges.0.z": 0.01})
    out["bubble below the mirror plane"] = bubble(**{"domain.mirror_z": 0.01, "domain.z_min": 0.01,
                                                     "domain.walls": ["outer", "top"], "gauges.0.z": 0.02})
    out["bubble smaller than dx"] = bubble(**{"bubbles.0.radius": 4.0e-4})
    out["bubble cut by the outer wall"] = bubble(**{"domain.r_max": 0.002, "gauges.0.r": 0.001})
    out["bubble cut by the top wall"] = bubble(**{"bubbles.0.z": 0.029})
    out["bubbles overlapping"] = ("bubble-pair-g1.66", {"bubbles.1.z": "{z0}", "resolution.dx": 1.0e-3,
                                                        "time.t_end": 1.0e-4})
    r0 = float(charge_radius(8.3))
    out["charge cut by the top wall"] = shock(**{"domain.size": "explicit", "domain.r_max": 1.0, "domain.z_min": -1.0,
                                                 "domain.z_max": 0.05})
    surface = {"domain.size": "explicit", "domain.r_max": 10 * r0, "domain.z_min": -10 * r0, "domain.z_max": 2 * r0,
               "domain.walls": ["outer", "bottom"], "environment.depth": 2 * r0, "time.t_end": 12 * r0 / 1480.0}
    out["charge 2 radii below a free surface"] = shock(**surface)  # the surface's tension wave, cut at p_cav
    out["the same, water without cut-off"] = shock(**surface, **{"water.cavitation_pressure": None})
    out["charge 1.5 radii below a free surface"] = shock(**surface | {"domain.z_max": 1.5 * r0,
                                                                     "environment.depth": 1.5 * r0})
    out["charge outside the domain"] = shock(**{"domain.size": "explicit", "domain.r_max": 1.0, "domain.z_min": 0.3,
                                                "domain.z_max": 1.0, "gauges.0.z": 0.5})
    out["charges overlapping"] = shock(**{"charges": [{"mass": 8.3, "z": 0.0}, {"mass": 8.3, "z": 0.1}]})
    out["wall nearer than the gauge"] = shock(**{"domain.size": "explicit", "domain.r_max": 2 * r0,
                                                 "domain.z_min": -6 * r0, "domain.z_max": 6 * r0,
                                                 "gauges.0.r": 0.0, "gauges.0.z": 4 * r0})
    out["gauge inside the charge"] = shock(**{"gauges.0.r": 0.5 * r0})
    out["gauge outside the domain"] = shock(**{"domain.size": "explicit", "domain.r_max": 0.4, "domain.z_min": -0.4,
                                               "domain.z_max": 0.4})
    out["gauge far away, auto domain"] = shock(**{"gauges.0.r": 900.0})
    out["gauge on the axis in the products"] = shock(**{"gauges.0.r": 0.0, "gauges.0.z": 0.0})
    # the fast tiers at the corners
    out["empirical 0.01 kg"] = shock(mass=0.01, model="empirical")
    out["empirical 1000 kg at 1000 m"] = shock(mass=1000.0, model="empirical", **{"environment.depth": 1000.0})
    out["1d 1000 kg at 1000 m"] = shock(mass=1000.0, model="1d", ppr=20, **{"environment.depth": 1000.0})
    out["ode p_g0/p_inf 1e4, gamma 1.1"] = bubble(ratio=1.0e4, gamma=1.1, model="ode", **{"time.t_end": 4e-3})
    out["ode p_g0/p_inf 0.5"] = bubble(ratio=0.5, model="ode", **{"time.t_end": 4e-3})
    return out


def evaluate(name: str, overrides: dict) -> dict:
    """One cell, in this process (the module docstring's checks)."""
    import numpy as np

    import cases
    import solver
    from service import checks, settings
    from service.runner import build
    from solver import cost

    if overrides.get("bubbles.1.z") == "{z0}":  # the pair's second bubble at the first one's centre + R0/2
        base = cases.load(name)
        overrides = {**overrides, "bubbles.1.z": base.bubbles[0].z + 0.5 * base.bubbles[0].radius}
    try:
        case = cases.load(name, overrides)
        assessed = checks.assess(case.model_dump(mode="json"), settings.MAX_PARTICLES)
        errors = assessed["errors"] or checks.refusals(assessed["estimate"], settings.Settings(data=Path(".")).limits)
        if errors:
            raise cases.CaseError([(f if isinstance(f, str) else f[0], m) for f, m in errors])
        model = build(case)
    except cases.CaseError as exc:
        return {"verdict": "refused", "message": str(exc)}
    estimated = cost.stepping(model)[0] if case.model == "sph" else math.nan
    sink = solver.MemorySink()
    start = time.perf_counter()
    try:
        summary = solver.run(model, sink)
    except solver.SolverError as exc:
        return {"verdict": "FAILED", "message": str(exc)}
    wall = time.perf_counter() - start
    problems = []
    if summary["status"] != "successful":
        problems.append(f"status {summary['status']}: {summary.get('message')}")
    notes = []
    for group, blocks in sink.rows.items():
        for var in blocks[0][1] if blocks else ():
            v = sink.series(group, var)[1]
            bad = int(np.sum(~np.isfinite(v)))
            if group == "gauges" and bad:  # no water near the gauge then: the results warn of it (store.writer)
                notes.append(f"gauge NaN in {bad} of {v.size} values (warned)")
            elif bad:
                problems.append(f"{group}.{var} has {bad} non-finite values")
    t, _ = sink.series("gauges", "pressure")
    if not t.size or t[-1] < case.time.t_end - case.output.gauge_dt * (1 + 1e-9):
        problems.append(f"rows end at {t[-1]:.4g} s before t_end")
    if case.model == "sph":
        _, mass = sink.series("diagnostics", "mass")
        drift = abs(mass[-1] / mass[0] - 1.0)
        if drift > 1e-12:
            problems.append(f"mass changed by {drift:.2e}")
        if not (estimated / 3 <= summary["steps"] <= 3 * estimated):
            problems.append(f"{summary['steps']} steps against {estimated:.0f} estimated")
    return {"verdict": "WRONG" if problems else "ok", "message": "; ".join(problems + notes),
            "steps": summary.get("steps"), "estimated_steps": None if math.isnan(estimated) else round(estimated),
            "particles": int(model.parts.n) if case.model == "sph" else 0, "wall_s": round(wall, 2)}


def run_cell(name: str, spec: tuple[str, dict]) -> dict:
    """``evaluate`` in a child process, with ``TIMEOUT_S``."""
    try:
        done = subprocess.run([sys.executable, __file__, "--cell", json.dumps(spec)], capture_output=True, text=True,
                              timeout=TIMEOUT_S, cwd=HERE.parent)
    except subprocess.TimeoutExpired:
        return {"verdict": "HANG", "message": f"no end within {TIMEOUT_S:g} s"}
    if done.returncode != 0 or not done.stdout.strip():
        return {"verdict": "CRASH", "message": f"exit {done.returncode}: {done.stderr.strip().splitlines()[-1:]}"}
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", help="run the cells whose name contains this")
    ap.add_argument("--cell", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.cell:
        name, overrides = json.loads(args.cell)
        print(json.dumps(evaluate(name, overrides)))
        return
    import provenance  # (benchmarks/ is on the path when this runs as a script)

    lines = [f"# benchmarks/stability_map.py at {provenance.line()}",
             f"{'cell':<38} {'verdict':<8} {'particles':>9} {'steps':>6} {'est.':>6} {'wall s':>7}  message"]
    print(lines[0], flush=True)
    for name, spec in cells().items():
        if args.only and args.only not in name:
            continue
        r = run_cell(name, spec)
        line = (f"{name:<38} {r['verdict']:<8} {r.get('particles') or '':>9} {r.get('steps') or '':>6} "
                f"{r.get('estimated_steps') or '':>6} {r.get('wall_s') or '':>7}  {r.get('message', '')}")
        print(line, flush=True)
        lines.append(line)
    if not args.only:
        (HERE / "stability_map.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
