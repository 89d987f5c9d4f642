"""Throughput of the full SPH step against a bare one-pass kernel, at 1 and 2 threads; the 1 -> 2
thread speed-up of every kernel of the step; memory per particle.

    python benchmarks/throughput.py            # prints the table committed as throughput.txt

The shock case (8.3 kg TNT, auto domain, RK4) at resolutions that give about 20k, 70k and 270k
particles. After two warm-up steps (they compile the kernels and settle the first violent steps)
each repetition times, at 1 thread and then at 2 (``numba.set_num_threads``, the order swapped
every repetition, so that both see the same load on a shared machine):

* ``bare``: BARE_PASSES calls of ``bare_pass``, a minimal one-pass continuity + momentum kernel
  written here (drho_i = -rho_i sum_j (u_j - u_i).grad W_ij V_j, du_i = -sum_j (p_i + p_j) / rho_i
  grad W_ij V_j) over the step's own neighbour lists and extended arrays: the yardstick of what
  one right-hand side of the simplest SPH costs on this machine;
* ``full``: STEPS calls of ``Stepper.step`` (EOS, mirrors, walls, neighbour-list rebuilds, two
  physics passes per right-hand side, RK4's four, shifting, sponge, VAS), with every particle
  computed (no quiet particles skipped: the cost per particle of water the wave has reached).

``ratio`` = (right-hand sides per second of the full step) / (bare passes per second): 1 means a
full right-hand side with all its physics costs what the bare pass does. Per kernel (timers of
benchmarks/run_profile.py around every Python-level call of the solver's kernels during the
``full`` steps): its seconds per step at 1 and 2 threads and the speed-up. Memory: the peak
resident set after each size; the slope between sizes is the memory per particle (the first
size's value also holds the interpreter and the compiled code).
"""

import os
import resource
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit, prange

import cases
import solver
from solver import ghosts
from solver.kernel import f
from solver.step import Stepper

sys.path.insert(0, str(Path(__file__).parent))
import provenance  # noqa: E402
from run_profile import CATEGORIES, Timers  # noqa: E402

STEPS = 3
BARE_PASSES = 8
REPS = 3
TARGETS = (20_000, 70_000, 270_000)
PPR_FOR_23K = 12.9  # the auto domain at 12.9 particles per charge radius holds ~23k particles
THREADS = (1, 2)


@njit(cache=True, parallel=True, fastmath=True)
def bare_pass(n, ext, ptr, nbr, h):
    """The yardstick (module docstring): one pass, continuity and momentum, no correction."""
    x, z, ur, uz, rho, p, vol = ext[ghosts.X], ext[ghosts.Z], ext[ghosts.VX], ext[ghosts.VZ], ext[ghosts.RHO], \
        ext[ghosts.P], ext[ghosts.V]
    out = np.empty((3, n))
    r2max = 4.0 * h * h
    for i in prange(n):
        div = ar = az = 0.0
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            dx = x[i] - x[j]
            dz = z[i] - z[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            fv = f(np.sqrt(r2), h) * vol[j]
            div += ((ur[j] - ur[i]) * dx + (uz[j] - uz[i]) * dz) * fv
            pp = (p[i] + p[j]) * fv
            ar -= pp * dx
            az -= pp * dz
        out[0, i] = -rho[i] * div
        out[1, i] = ar / rho[i]
        out[2, i] = az / rho[i]
    return out


def timed(fn, calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls


def kernels_of(timers: Timers) -> dict[str, float]:
    return {name: timers.own.get(name, 0.0) for names in CATEGORIES.values() for name in names}


def one_size(target: int, timers: Timers) -> dict:
    ppr = PPR_FOR_23K * (target / 23_000) ** 0.5
    case = cases.load("shock-tnt-8.3kg", {"resolution.particles_per_radius": ppr, "domain.size": "auto",
                                          "time.integrator": "rk4"})
    st = Stepper(solver.build(case))
    st.quiet = False  # every particle's cost: these first steps are mostly still water (solver/quiet.py)
    for threads in THREADS:
        numba.set_num_threads(threads)
        st.step(1.0)
        bare_pass(st.last_stage.n, st.last_stage.ext, st.last_stage.ptr, st.last_stage.nbr, st.h)
    full = {t: [] for t in THREADS}
    bare = {t: [] for t in THREADS}
    per_kernel = {t: {} for t in THREADS}
    for rep in range(REPS):
        for threads in (THREADS if rep % 2 == 0 else THREADS[::-1]):
            numba.set_num_threads(threads)
            s = st.last_stage
            bare[threads].append(timed(lambda: bare_pass(s.n, s.ext, s.ptr, s.nbr, st.h), BARE_PASSES))
            before = kernels_of(timers)
            full[threads].append(timed(lambda: st.step(1.0), STEPS))
            after = kernels_of(timers)
            for k in after:
                per_kernel[threads].setdefault(k, []).append((after[k] - before[k]) / STEPS)
    n = st.model.parts.n
    return {"n": n, "walls": st.model.wall_r.size, "ppr": ppr,
            "full": {t: statistics.median(v) for t, v in full.items()},
            "bare": {t: statistics.median(v) for t, v in bare.items()},
            "kernels": {t: {k: statistics.median(v) for k, v in d.items()} for t, d in per_kernel.items()},
            "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}


def main():
    timers = Timers()
    timers.install()
    print(provenance.line())
    print(f"cores: {os.cpu_count()}; RK4 (4 right-hand sides per step); per size and repetition {STEPS} full steps "
          f"and {BARE_PASSES} bare passes at each thread count, {REPS} repetitions alternating, medians")
    rows = [one_size(target, timers) for target in TARGETS]
    print(f"{'N':>7s} {'walls':>6s} {'ppr':>5s} {'thr':>3s} {'s/step':>7s} {'Mpart-steps/s':>13s} "
          f"{'Mpart-RHS/s':>11s} {'bare Mpart/s':>12s} {'ratio':>6s} {'step 1->2':>9s}")
    for r in rows:
        for t in THREADS:
            full, bare = r["full"][t], r["bare"][t]
            speed = r["full"][THREADS[0]] / full
            print(f"{r['n']:7d} {r['walls']:6d} {r['ppr']:5.1f} {t:3d} {full:7.3f} {r['n'] / full / 1e6:13.3f} "
                  f"{4 * r['n'] / full / 1e6:11.3f} {r['n'] / bare / 1e6:12.3f} {4 * bare / full:6.2f} "
                  f"{speed:9.2f}")
    big = rows[-1]
    one, two = big["kernels"][THREADS[0]], big["kernels"][THREADS[1]]
    step1 = big["full"][THREADS[0]]
    print(f"\nper kernel at N = {big['n']}: seconds per step, share of the 1-thread step, 1 -> 2 thread speed-up")
    print(f"  {'kernel':36s} {'1 thr s':>8s} {'2 thr s':>8s} {'share':>6s} {'speed-up':>8s}")
    for k in sorted(one, key=lambda k: -one[k]):
        if one[k] < 1e-4 * step1:
            continue
        print(f"  {k:36s} {one[k]:8.4f} {two[k]:8.4f} {100 * one[k] / step1:5.1f}% {one[k] / max(two[k], 1e-12):8.2f}")
    rest1 = step1 - sum(one.values())
    rest2 = big["full"][THREADS[1]] - sum(two.values())
    print(f"  {'rest of the step (Python)':36s} {rest1:8.4f} {rest2:8.4f} {100 * rest1 / step1:5.1f}%")
    print("\npeak resident memory after each size")
    for a, b in zip(rows, rows[1:]):
        print(f"  {a['n']:7d} -> {b['n']:7d} particles: {a['rss'] / 2**20:7.0f} -> {b['rss'] / 2**20:7.0f} MiB, "
              f"{(b['rss'] - a['rss']) / (b['n'] - a['n']) / 1024:6.2f} KiB per particle")


if __name__ == "__main__":
    main()
