"""A change that must not alter the physics, checked against its base commit side by side:
the right-hand side bit for bit, and its wall time, alternating between the two trees in one run.

    .venv/bin/python benchmarks/compare_commits.py BASE [--reps 5] > benchmarks/compare_commits.txt

BASE is checked out once into a git worktree under the temporary directory; the working tree is
the other side. Each repetition runs one fresh process per tree (1 thread), in alternating order:
it builds each scene of SCENES, takes WARM steps, then times ``Stepper.evaluate`` (both passes of
one right-hand side) TIMED times at the state reached, and saves that right-hand side. The report
gives, per scene, the median and the fastest over repetitions of each process's median
evaluation time, and whether the two trees' right-hand sides are equal to the last bit. Wall times are only comparable
within one run (the machine is shared); the provenance line says its load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# (library case, overrides): the two stages at their library numerics, and the other dissipation forms
SCENES = {
    "shock 10/radius, riemann": ("shock-tnt-8.3kg", {"resolution.particles_per_radius": 10, "domain.size": "auto"}),
    "shock 4/radius, delta": ("shock-tnt-8.3kg", {"resolution.particles_per_radius": 4, "domain.size": "auto",
                                                  "numerics.viscosity": "delta", "numerics.shifting": True}),
    "bubble 0.8 mm, switched delta": ("bubble-single", {"resolution.dx": 8e-4}),
    "bubble 1.5 mm, monaghan": ("bubble-single", {"resolution.dx": 1.5e-3, "numerics.viscosity": "monaghan",
                                                  "numerics.beta": 1.0}),
}
WARM, TIMED = 15, 15


def child(out: Path) -> None:
    """In one tree: time and save the right-hand side of every scene."""
    import cases
    import solver
    from solver.step import Stepper

    times, arrays = {}, {}
    for label, (name, over) in SCENES.items():
        model = solver.build(cases.load(name, over))
        stepper = Stepper(model)
        for _ in range(WARM):
            stepper.step(1.0)
        y = model.parts.y.copy()
        arrays[label] = stepper.evaluate(y)
        ts = []
        for _ in range(TIMED):
            t0 = time.perf_counter()
            stepper.evaluate(y)
            ts.append(time.perf_counter() - t0)
        times[label] = [float(np.median(ts)), int(y.shape[1])]
    np.savez(out.with_suffix(".npz"), **{str(k): v for k, v in enumerate(arrays.values())})
    out.write_text(json.dumps(times))


def base_tree(rev: str) -> tuple[str, Path]:
    """(short sha of rev, a git worktree of it under the temporary directory, added once)."""
    sha = subprocess.run(["git", "rev-parse", "--short", rev], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.strip()
    base = Path(tempfile.gettempdir()) / f"axisph-base-{sha}"
    if not base.exists():
        subprocess.run(["git", "worktree", "add", "--detach", str(base), sha], cwd=ROOT, check=True,
                       capture_output=True)
    return sha, base


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("base", nargs="?")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--child", type=Path)
    a = ap.parse_args()
    if a.child:
        return child(a.child)
    sha, base = base_tree(a.base)
    sys.path.insert(0, str(HERE))
    from provenance import line

    print(line() + " (the parent; each measured process runs 1 thread)")
    print(f"base {sha} (worktree {base}) against the working tree; {a.reps} alternating repetitions, "
          f"{WARM} warm steps, median of {TIMED} evaluations per process")
    trees = {"base": base, "this": ROOT}
    runs = {k: [] for k in trees}
    work = Path(tempfile.mkdtemp())
    for rep in range(a.reps):
        for k in (("base", "this") if rep % 2 == 0 else ("this", "base")):
            out = work / f"{k}-{rep}.json"
            env = os.environ | {"PYTHONPATH": str(trees[k]), "NUMBA_NUM_THREADS": "1"}
            subprocess.run([sys.executable, str(HERE / "compare_commits.py"), "--child", str(out)], cwd=trees[k],
                           env=env, check=True)
            runs[k].append(json.loads(out.read_text()))
    first = {k: np.load(work / f"{k}-0.npz") for k in trees}
    print("ms per evaluation: the median and the fastest over the processes (the fastest is the least "
          "disturbed by other jobs)")
    print(f"{'scene':<32} {'particles':>9} {'base med':>8} {'this med':>8} {'ratio':>6} {'base min':>8} "
          f"{'this min':>8} {'ratio':>6}  right-hand side")
    for n, label in enumerate(SCENES):
        ms = {k: [1e3 * r[label][0] for r in runs[k]] for k in trees}
        med = {k: float(np.median(v)) for k, v in ms.items()}
        low = {k: min(v) for k, v in ms.items()}
        a_, b_ = first["base"][str(n)], first["this"][str(n)]
        same = "bit for bit" if np.array_equal(a_, b_) else f"differs, max |d| {np.nanmax(np.abs(a_ - b_)):.3e}"
        print(f"{label:<32} {runs['this'][0][label][1]:>9} {med['base']:>8.2f} {med['this']:>8.2f} "
              f"{med['this'] / med['base']:>6.3f} {low['base']:>8.2f} {low['this']:>8.2f} "
              f"{low['this'] / low['base']:>6.3f}  {same}")


if __name__ == "__main__":
    main()
