"""The estimate before a run against the run (issue 13, part 2): steps and wall time.

    python benchmarks/estimate_check.py        # every run -> estimate_check.txt

Each run goes in its own process, as a user's ``axisph run`` would: ``service.checks.assess``
(the dry build, ``solver.cost.stepping`` and the throughput probe of this process), then the build
and the run to t_end, timed; the estimate's wall time (build + particle-steps / throughput) against
the measured build + run, and its steps against the steps taken. The machine is shared, so the
load during the probe and during the run is recorded beside each row (os.getloadavg).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).parent
RUNS = {
    "shock 5/R0, auto, 1.35 ms": ("shock-tnt-8.3kg", {"resolution.particles_per_radius": 5, "domain.size": "auto",
                                                      "time.t_end": 1.35e-3}),
    "shock 10/R0, auto, 0.4 ms": ("shock-tnt-8.3kg", {"resolution.particles_per_radius": 10, "domain.size": "auto",
                                                      "time.t_end": 4.0e-4, "gauges.0.r": 0.5}),
    "shock 5/R0, remap 0.5 m, 1.35 ms": ("shock-tnt-8.3kg", {"resolution.particles_per_radius": 5,
                                                             "domain.size": "auto", "time.t_end": 1.35e-3,
                                                             "initial.remap": {"radius": 0.5}}),
    "shock 5/R0, pc, 1 m tank, 1 ms": ("shock-tnt-8.3kg", {"resolution.particles_per_radius": 5, "domain.r_max": 1.0,
                                                           "domain.z_min": -1.0, "domain.z_max": 1.0,
                                                           "time.integrator": "pc", "gauges.0.r": 0.5}),
    "bubble dx 1.5 mm, sphere, 1 ms": ("bubble-single", {"resolution.dx": 1.5e-3, "environment.gravity": False,
                                                         "domain.shape": "sphere", "domain.radius": 0.06,
                                                         "domain.mirror_z": 0.0, "time.t_end": 1.0e-3,
                                                         "gauges.0.r": 0.03}),
}


def one(name: str, overrides: dict) -> dict:
    import cases
    import solver
    from service.checks import assess

    case = cases.load(name, overrides)
    load_probe = os.getloadavg()[0]
    e = assess(case.model_dump(mode="json"), 10**8)["estimate"]
    load_run = os.getloadavg()[0]
    start = time.perf_counter()
    summary = solver.run(solver.build(case), solver.MemorySink())
    wall = time.perf_counter() - start
    return {"particles": e["n_particles"], "steps_est": e["steps"], "steps": summary["steps"],
            "rate": e["particle_steps_per_s"], "wall_est": e["wall_s"], "wall": wall,
            "load": (load_probe, load_run, os.getloadavg()[0])}


def main() -> None:
    if len(sys.argv) > 1:
        name, overrides = json.loads(sys.argv[1])
        print(json.dumps(one(name, overrides)))
        return
    import provenance  # (benchmarks/ is on the path when this runs as a script)

    lines = [f"# benchmarks/estimate_check.py at {provenance.line()}",
             "# each run in its own process: the estimate (with this process's throughput probe), then the run",
             f"{'run':<34} {'particles':>9} {'steps est':>9} {'steps':>6} {'ratio':>6} {'rate Mps/s':>11} "
             f"{'wall est s':>10} {'wall s':>7} {'ratio':>6}  load (probe, run start, end)"]
    for label, spec in RUNS.items():
        out = subprocess.run([sys.executable, __file__, json.dumps(spec)], capture_output=True, text=True,
                             cwd=HERE.parent)
        if out.returncode:
            lines.append(f"{label:<34} failed: {out.stderr.strip().splitlines()[-1:]}")
            print(lines[-1], flush=True)
            continue
        r = json.loads(out.stdout.strip().splitlines()[-1])
        lines.append(f"{label:<34} {r['particles']:>9} {r['steps_est']:>9} {r['steps']:>6} "
                     f"{r['steps_est'] / r['steps']:>6.2f} {r['rate'] / 1e6:>11.3f} {r['wall_est']:>10.1f} "
                     f"{r['wall']:>7.1f} {r['wall_est'] / r['wall']:>6.2f}  "
                     + ", ".join(f"{x:.1f}" for x in r["load"]))
        print(lines[-1], flush=True)
    (HERE / "estimate_check.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
