"""Throughput of the full SPH physics (RK4, renormalisation, delta-term, viscosity, shifting,
walls, mirrors, sponge) against particle count: particle-steps per second.

    python benchmarks/throughput.py            # prints the table committed as throughput.txt

The shock case (8.3 kg TNT, auto domain) at resolutions that give about 20k, 80k and 320k fluid
particles; after a warm-up that compiles the kernels and settles the first violent steps, STEPS
steps are timed. The cost per step should grow like N (the neighbour search is a cell list).
Threads: what Numba uses (NUMBA_NUM_THREADS, default all cores). The output names the commit,
date, machine and thread count.
"""

import os
import sys
import time
from pathlib import Path

import numba

import cases
import solver
from solver.step import Stepper

sys.path.insert(0, str(Path(__file__).parent))
import provenance  # noqa: E402

STEPS = 8
TARGETS = (20_000, 80_000, 320_000)
PPR_FOR_12K = 10.0  # the auto domain at 10 particles per charge radius holds ~12k particles


def main():
    print(provenance.line())
    print(f"threads: {numba.get_num_threads()} (cores: {os.cpu_count()}); {STEPS} timed RK4 steps after 2 warm-up steps")
    print(f"{'N fluid':>8s} {'walls':>6s} {'ppr':>5s} {'s/step':>8s} {'us/particle-step':>17s} {'Mparticle-steps/s':>18s}")
    for target in TARGETS:
        ppr = PPR_FOR_12K * (target / 11_952) ** 0.5
        case = cases.load("shock-tnt-8.3kg", {"resolution.particles_per_radius": ppr, "domain.size": "auto",
                                              "time.integrator": "rk4"})
        model = solver.build(case)
        st = Stepper(model)
        for _ in range(2):
            st.step(1.0)
        t0 = time.perf_counter()
        for _ in range(STEPS):
            st.step(1.0)
        dt = (time.perf_counter() - t0) / STEPS
        n = model.parts.n
        print(f"{n:8d} {model.wall_r.size:6d} {ppr:5.1f} {dt:8.3f} {dt / n * 1e6:17.2f} {n / dt / 1e6:18.3f}", flush=True)


if __name__ == "__main__":
    main()
