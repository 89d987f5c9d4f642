"""Where the wall time of a whole run goes, and whole runs of this tree against a baseline commit.

    python benchmarks/run_profile.py profile CASE [--set key.path=value ...]
    python benchmarks/run_profile.py compare REV CASE [--reps N] [--set ...]

``profile`` runs the case as ``axisph run`` does (``service.runner.execute`` into a run folder,
zarr store, progress callback) after a warm-up that compiles the kernels, with a timer around
every Python-level call of the solver's kernels and of the run loop's outputs; each call's time
is its own, less that of the timed calls inside it. The categories: physics passes (pass 1 and
pass 2), EOS, mirrors and walls, neighbour-list rebuilds (and the skin check), the integrator's
own arithmetic, shifting, sponge, VAS, far field, the cell sort, gauges, bubble rows,
diagnostics, the recorder's interpolation, snapshots, store (rows handed to the zarr writer and
its flushes), checkpoints, progress; "rest" is the run's wall time less all of them.

``compare`` times whole runs of the case (the same ``execute`` path, warm kernels) in this tree
and in a checkout of REV (``git worktree`` under /tmp), alternating the two, one subprocess
each, so that both see the same load on a shared machine; it prints every repetition and the
medians.

Every output names the commit, date, machine and thread count.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import provenance

HERE = Path(__file__).parent
ROOT = HERE.parent

CATEGORIES = {
    "physics passes": ["solver.rates:rates", "solver.gradients:renormalise", "solver.gradients:ghost_copy"],
    "EOS": ["solver.motion:refresh_eos"],
    "mirrors, walls": ["solver.axis:mirror_sources", "solver.ghosts:layout", "solver.ghosts:fill",
                       "solver.ghosts:wall_state"],
    "neighbour rebuilds": ["solver.neighbours:neighbour_lists", "solver.motion:max_displacement"],
    "integrator": ["solver.step:Stepper._rk4", "solver.motion:advance", "solver.motion:time_step",
                   "solver.axis:reflect", "solver.step:_first_bad"],
    "shifting": ["solver.motion:shift"],
    "sponge": ["solver.sponge:relax", "solver.sponge:Layers.target"],
    "VAS": ["solver.vas:adapt"],
    "far field": ["solver.farfield:record", "solver.farfield:Boundary.update", "solver.farfield:Boundary.impose",
                  "solver.farfield:Boundary.lattice_rows", "solver.farfield:Boundary.freeze"],
    "cell sort": ["solver.run:_reorder"],
    "gauges": ["solver.probes:gauge_pressure"],
    "bubble rows": ["solver.bubbles:bodies"],
    "diagnostics": ["solver.probes:diagnostics_row"],
    "recorder": ["solver.run:_Recorder.measure", "solver.run:_Recorder._emit"],
    "snapshots": ["store.writer:RunWriter.snapshot"],
    "store": ["solver.run:_Recorder.flush", "store.writer:RunWriter.start", "store.writer:RunWriter.finish"],
    "checkpoints": ["solver.run:checkpoint_state", "store.writer:RunWriter.checkpoint"],
    "progress": ["progress"],
}


class Timers:
    """Exclusive wall time per timed name: a call's time less that of the timed calls inside it."""

    def __init__(self):
        self.own: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self.stack: list[float] = []

    def wrap(self, name: str, fn):
        def timed(*args, **kw):
            self.stack.append(0.0)
            t0 = time.perf_counter()
            try:
                return fn(*args, **kw)
            finally:
                elapsed = time.perf_counter() - t0
                inner = self.stack.pop()
                self.own[name] = self.own.get(name, 0.0) + elapsed - inner
                self.calls[name] = self.calls.get(name, 0) + 1
                if self.stack:
                    self.stack[-1] += elapsed
        return timed

    def install(self) -> None:
        import importlib

        for names in CATEGORIES.values():
            for name in names:
                if ":" not in name:
                    continue
                mod, attr = name.split(":")
                owner = importlib.import_module(mod)
                *path, last = attr.split(".")
                for p in path:
                    owner = getattr(owner, p)
                setattr(owner, last, self.wrap(name, getattr(owner, last)))


def load_case(name: str, sets: list[str]):
    import cases

    return cases.load(name, dict(s.split("=", 1) for s in sets))


def whole_run(case, timers: Timers | None = None) -> dict:
    """One run of ``case`` through service.runner.execute into a temporary folder; ``compile``:
    the seconds Numba spent compiling within it (0 when the warm-up compiled everything)."""
    from numba.core import event

    from service.runner import execute

    progress = (lambda *a: None) if timers is None else timers.wrap("progress", lambda *a: None)
    compiling = []

    class Listener(event.Listener):
        def on_start(self, ev):
            compiling.append(-time.perf_counter())

        def on_end(self, ev):
            compiling.append(time.perf_counter())

    with tempfile.TemporaryDirectory() as tmp, event.install_listener("numba:compile", Listener()):
        t0 = time.perf_counter()
        summary = execute(case, Path(tmp) / "run", progress=progress)
        wall = time.perf_counter() - t0
    return {"wall": wall, "steps": summary["steps"], "n": summary["n_particles"], "compile": sum(compiling)}


def warm_up(case) -> None:
    """Compile (or load) every kernel the case uses: the case to a quarter of its t_end (the
    detonation products split and merge from the first steps)."""
    import solver

    solver.run(solver.build(case.model_copy(update={"time": case.time.model_copy(
        update={"t_end": 0.25 * case.time.t_end})})), solver.MemorySink())


def profile(args) -> None:
    case = load_case(args.case, args.set)
    warm_up(case)
    timers = Timers()
    timers.install()
    from solver import step

    rebuilds = []
    init = step.Stepper.__init__

    def keep(self, *a, **kw):
        init(self, *a, **kw)
        rebuilds.append(self)

    step.Stepper.__init__ = keep
    res = whole_run(case, timers)
    wall = res["wall"]
    print(f"{args.case} {' '.join(args.set)}")
    print(provenance.line())
    print(f"{res['n']} particles at the end, {res['steps']} steps, run wall {wall:.2f} s (compiling {res['compile']:.2f} s) "
          f"({res['n'] * res['steps'] / wall / 1e6:.3f} M particle-steps/s over the whole run), "
          f"neighbour lists built {rebuilds[0].n_rebuilds} times "
          f"({timers.calls.get('solver.neighbours:neighbour_lists', 0)} calls)")
    print(f"  {'category':20s} {'s':>8s} {'%':>6s}  calls")
    total = 0.0
    for cat, names in CATEGORIES.items():
        s = sum(timers.own.get(n, 0.0) for n in names)
        calls = "  ".join(f"{n.split(':')[-1]} {timers.calls[n]}" for n in names if n in timers.calls)
        total += s
        print(f"  {cat:20s} {s:8.3f} {100 * s / wall:6.1f}  {calls}")
    print(f"  {'rest':20s} {wall - total:8.3f} {100 * (wall - total) / wall:6.1f}")


def compare(args) -> None:
    """Alternate whole runs of this tree and of a worktree at REV (module docstring)."""
    base = Path(tempfile.gettempdir()) / f"axisph-baseline-{args.rev}"
    if not base.exists():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base), args.rev], check=True,
                       capture_output=True)
    trees = {"baseline": base, "this": ROOT}
    # the tree's own packages from the working directory and PYTHONPATH; only this module from here
    code = f"import sys; sys.path.insert(1, {str(HERE)!r}); import run_profile; run_profile.one({args.case!r}, {args.set!r})"
    cmd = [sys.executable, "-c", code]
    times: dict[str, list[float]] = {k: [] for k in trees}
    print(f"{args.case} {' '.join(args.set)}; baseline {args.rev} against {provenance.line()}")
    for rep in range(args.reps):
        for label in (("baseline", "this") if rep % 2 == 0 else ("this", "baseline")):
            env = {**os.environ, "PYTHONPATH": str(trees[label])}
            out = subprocess.run(cmd, env=env, cwd=trees[label], capture_output=True, text=True, check=True)
            res = json.loads(out.stdout.strip().splitlines()[-1])
            times[label].append(res["wall"])
            print(f"  rep {rep} {label:8s} {res['wall']:7.2f} s  {res['steps']} steps, {res['n']} particles, "
                  f"compiling within it {res['compile']:.2f} s", flush=True)
    b, t = statistics.median(times["baseline"]), statistics.median(times["this"])
    print(f"  median baseline {b:.2f} s, this {t:.2f} s: this / baseline = {t / b:.3f}")


def one(name: str, sets: list[str]) -> None:
    """One warm whole run in this process, its summary as JSON on the last line (``compare``)."""
    case = load_case(name, sets)
    warm_up(case)
    print(json.dumps(whole_run(case)))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("profile")
    p.add_argument("case")
    p.add_argument("--set", action="append", default=[])
    c = sub.add_parser("compare")
    c.add_argument("rev")
    c.add_argument("case")
    c.add_argument("--reps", type=int, default=4)
    c.add_argument("--set", action="append", default=[])
    args = ap.parse_args(argv)
    if args.cmd == "profile":
        profile(args)
    else:
        compare(args)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
