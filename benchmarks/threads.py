"""What the parallel kernels cost to compile and what they save per step, against their serial
twins (solver/threads.py): the measurements behind ``threads.PAYBACK_S`` and ``SERIAL_STEP_S``.

    python benchmarks/threads.py            # prints the table committed as threads.txt

Compile: in a child process with an empty Numba cache, one untimed step of the smallest model
below compiles every kernel; then each Twin's source is compiled again, uncached, for the
signature it was called with, parallel and serial alternating (REPS times each): the seconds of
Numba's pipeline for that kernel alone (the functions it calls are compiled already).

Steps: the shock case (8.3 kg TNT in the 2 m tank of the service tests, RK4, every particle
computed) at 5, 10 and 20 particles per charge radius; after two warm-up steps, each repetition
times STEPS steps with the serial twins, the parallel ones on 1 thread and on 2 threads, the
order rotated every repetition so that all three see the same load on a shared machine; medians.
"""

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
ROOT = HERE.parent
STEPS = 3
REPS = 3
LEVELS = (5, 10, 20)
TANK = {"domain.r_max": 1.0, "domain.z_min": -1.0, "domain.z_max": 1.0, "time.t_end": 1.0e-3}


def model(ppr: float):
    import cases
    from solver.build import build

    return build(cases.load("shock-tnt-8.3kg", TANK | {"resolution.particles_per_radius": ppr}))


def compile_times() -> None:
    """The child process of the compile part (module docstring); NUMBA_CACHE_DIR is set empty."""
    from numba import njit

    from solver import threads
    from solver.step import Stepper

    stepper = Stepper(model(LEVELS[0]))
    with threads.use(False):
        stepper.step(math.inf)
    print(f"  {'kernel':32s} {'parallel s':>10s} {'serial s':>9s} {'ratio':>6s}")
    total = {True: 0.0, False: 0.0}
    for twin in threads.TWINS:
        if not twin.serial.signatures:
            continue  # not on the shock's path (the far-field sphere)
        sig = twin.serial.signatures[0]
        options = {True: twin.parallel.targetoptions, False: twin.serial.targetoptions}
        seconds = {True: [], False: []}
        for rep in range(REPS):
            for parallel in ((True, False) if rep % 2 == 0 else (False, True)):
                flags = {k: v for k, v in options[parallel].items() if k in ("fastmath", "error_model", "parallel")}
                start = time.perf_counter()
                njit(sig, **flags)(twin.serial.py_func)
                seconds[parallel].append(time.perf_counter() - start)
        par, ser = statistics.median(seconds[True]), statistics.median(seconds[False])
        total[True] += par
        total[False] += ser
        print(f"  {twin.__module__ + '.' + twin.__name__:32s} {par:10.2f} {ser:9.2f} {par / ser:6.2f}")
    print(f"  {'all':32s} {total[True]:10.2f} {total[False]:9.2f} {total[True] / total[False]:6.2f}"
          f"   (parallel - serial: {total[True] - total[False]:.1f} s)")


def step_times() -> None:
    import numba

    from solver import threads
    from solver.step import Stepper

    configs = [("serial", False, 1), ("parallel, 1 thread", True, 1), ("parallel, 2 threads", True, 2)]
    print(f"  {'N':>7s} {'ppr':>4s} {'kernels':20s} {'s/step':>8s} {'us/particle-step':>17s} {'vs serial':>9s}")
    for ppr in LEVELS:
        m = model(ppr)
        stepper = Stepper(m)
        stepper.quiet = False
        for parallel, threads_ in ((True, 2), (False, 1)):  # load both twins, settle the first steps
            numba.set_num_threads(threads_)
            with threads.use(parallel):
                stepper.step(math.inf)
        seconds = {c[0]: [] for c in configs}
        for rep in range(REPS):
            for label, parallel, threads_ in configs[rep % 3:] + configs[:rep % 3]:
                numba.set_num_threads(threads_)
                with threads.use(parallel):
                    start = time.perf_counter()
                    for _ in range(STEPS):
                        stepper.step(math.inf)
                    seconds[label].append((time.perf_counter() - start) / STEPS)
        serial = statistics.median(seconds["serial"])
        for label, _, _ in configs:
            s = statistics.median(seconds[label])
            print(f"  {m.parts.n:7d} {ppr:4d} {label:20s} {s:8.4f} {1e6 * s / m.parts.n:17.2f} {serial / s:9.2f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--compile-child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.compile_child:
        return compile_times()
    import provenance

    print(f"Parallel kernels against their serial twins; {provenance.line()}")
    print(f"compile, median of {REPS} (an empty cache, the kernels of one shock step):", flush=True)
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_CACHE_DIR": cache}
        subprocess.run([sys.executable, __file__, "--compile-child"], env=env, cwd=ROOT, check=True)
    print(f"steps, median of {REPS} repetitions of {STEPS} steps (RK4, every particle computed):", flush=True)
    step_times()


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    sys.path.insert(0, str(ROOT))
    main()
