"""Cost of writing results: does RunWriter add less than 2 % to the solver's wall time?

A 10-gauge SPH run of the library shock case (coarse, so that a step is cheap and the writer's
share is at its largest; gauges every gauge_dt = 1 us, diagnostics every 10 us, no snapshots,
no checkpoints) is run alternately into a sink that discards everything and into a RunWriter
(default flush_rows and flush_seconds, a fresh run directory each time). Two measures:

* A/B: median solver wall time with the writer against without it (the machine may be shared,
  so the spread is printed too);
* A/B on process CPU time (all threads of the process; less sensitive to other processes);
* direct: the wall time spent inside the writer's methods during the RunWriter runs, over the
  run's wall time (insensitive to the noise of other processes between runs), split into the
  rows (what grows with the run: gauges at gauge_dt, bubbles, diagnostics, flushes) and the
  fixed cost of ``start`` (creating the store) and ``finish``, with the run length above which
  that fixed cost is under 2 %.

Compilation is kept out: one warm-up run first. Usage: ``python benchmarks/store_write_cost.py
[repeats]``; the committed output is ``benchmarks/store_write_cost.txt``.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import cases
import solver
import store

GAUGES = [{"name": f"R{10 * k}cm", "r": 0.1 * k, "z": 0.0} for k in range(1, 11)]
OVERRIDES = {
    "resolution.particles_per_radius": 4, "domain.size": "auto", "time.t_end": 5e-4,
    "output.gauge_dt": 1e-6, "output.checkpoint_every": 86_400.0,
}


def bench_case():
    data = cases.load("shock-tnt-8.3kg").model_dump(mode="json")
    data["gauges"] = GAUGES
    return cases.load_dict(data, OVERRIDES)


class Discard:
    """A sink that keeps nothing: the solver's cost alone."""

    def __getattr__(self, name):
        return lambda *args, **kwargs: None


class Timed:
    """Wraps a sink and adds up the wall time spent in its methods."""

    def __init__(self, sink):
        self.sink, self.seconds, self.rows = sink, 0.0, 0
        self.by_method: dict[str, float] = {}

    def __getattr__(self, name):
        method = getattr(self.sink, name)

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                spent = time.perf_counter() - t0
                self.seconds += spent
                self.by_method[name] = self.by_method.get(name, 0.0) + spent
                if name == "gauges":
                    self.rows += len(args[0])

        return timed


def one_run(case, sink) -> tuple[float, float]:
    """Wall and process CPU seconds of ``solver.run`` (the build is not counted)."""
    model = solver.build(case)
    wall, cpu = time.perf_counter(), time.process_time()
    solver.run(model, sink)
    return time.perf_counter() - wall, time.process_time() - cpu


def ab(label: str, without: list[float], with_writer: list[float]) -> None:
    a, b = statistics.median(without), statistics.median(with_writer)
    print(f"A/B {label}: median without {a:.3f} s (range {min(without):.3f}-{max(without):.3f}), "
          f"with {b:.3f} s (range {min(with_writer):.3f}-{max(with_writer):.3f}): {100 * (b - a) / a:+.2f} %")


def main(repeats: int = 3) -> None:
    case = bench_case()
    import provenance  # (benchmarks/ is on the path when this runs as a script)

    print(f"# {Path(__file__).name} at {provenance.line()}")
    print(f"case: shock-tnt-8.3kg, {len(case.gauges)} gauges, {OVERRIDES}")
    print(f"particles: {solver.build(case).parts.n}")
    one_run(case, Discard())  # warm-up: compilation and caches
    runs: dict[str, list] = {"without": [], "with": [], "share": [], "rows": [], "fixed": []}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            runs["without"].append(one_run(case, Discard()))
            timed = Timed(store.RunWriter(Path(tmp) / f"run{k}"))
            runs["with"].append(one_run(case, timed))
            wall = runs["with"][-1][0]
            fixed = timed.by_method["start"] + timed.by_method["finish"]
            runs["share"].append(timed.seconds / wall)
            runs["rows"].append((timed.seconds - fixed) / wall)
            runs["fixed"].append(fixed)
            print(f"repeat {k}: without {runs['without'][-1][0]:.3f} s wall, with writer {wall:.3f} s "
                  f"(of which in the writer {timed.seconds * 1e3:.1f} ms, {timed.rows} gauge rows; ms by method: "
                  + ", ".join(f"{m} {1e3 * v:.1f}" for m, v in timed.by_method.items()) + ")")
        result = store.open_run(Path(tmp) / "run0")
        print(f"store: {dict(result.gauges.sizes)} gauge rows x gauges, {result.diagnostics.sizes['time']} "
              f"diagnostic rows, status {result.attrs['status']}")
    ab("wall", [w for w, _ in runs["without"]], [w for w, _ in runs["with"]])
    ab("process CPU", [c for _, c in runs["without"]], [c for _, c in runs["with"]])
    share, rows, fixed = (statistics.median(runs[k]) for k in ("share", "rows", "fixed"))
    print(f"direct: time inside the writer, median {100 * share:.3f} % of the run's wall time "
          f"(max {100 * max(runs['share']):.3f} %)")
    print(f"  rows (gauges at gauge_dt, bubbles, diagnostics; flushes included): median {100 * rows:.3f} % "
          f"(max {100 * max(runs['rows']):.3f} %)")
    print(f"  start + finish, a fixed cost per run: median {1e3 * fixed:.0f} ms (max {1e3 * max(runs['fixed']):.0f} ms), "
          f"under 2 % of any run longer than {max(runs['fixed']) / 0.02:.1f} s")
    print(f"verdict: rows {100 * rows:.3f} % {'<' if rows < 0.02 else '>='} 2 % -> {'PASS' if rows < 0.02 else 'FAIL'}; "
          f"whole writer {100 * share:.2f} % of these {statistics.median(w for w, _ in runs['with']):.1f} s runs")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
