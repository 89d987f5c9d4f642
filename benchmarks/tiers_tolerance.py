"""Choice of the ODE tier's integrator and tolerance (solver/tiers/bubble_ode.py, METHOD, RTOL).

Library case bubble-single, Keller-Miksis (the tier's default equation) and Gilmore, each stiff
capable scipy integrator at rtol 1e-5 ... 1e-11: maximum radius, its time, first collapse time,
gas pressure at collapse, steps and wall time (best of 3). The reference is Radau at rtol 1e-11;
"err" is the largest relative difference of the four quantities from it.
Run: .venv/bin/python benchmarks/tiers_tolerance.py > benchmarks/tiers_tolerance.txt
"""

import time

import numpy as np

import cases
from solver.tiers import bubble_ode, sample_times, scene_of

RTOLS = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11]


def measure(scene, times, rtol, method):
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        block, extrema = bubble_ode.solve(scene, times, rtol, method)
        walls.append(time.perf_counter() - t0)
    first_max = next(e for e in extrema if e[2] == "max")
    first_min = next(e for e in extrema if e[2] == "min")
    p_collapse = float(scene.gas_pressure(np.array([first_min[3]]))[0])
    return np.array([first_max[3], first_max[0], first_min[0], p_collapse]), block.steps, min(walls)


def main():
    import provenance  # benchmarks/ is the script's folder, on the path

    print(provenance.line())
    case = cases.load("bubble-single")
    times = sample_times(case)
    print(f"bubble-single, {times.size} samples to t_end = {case.time.t_end} s")
    for equation in ("keller-miksis", "gilmore"):
        scene = scene_of(case, equation)
        ref, _, _ = measure(scene, times, RTOLS[-1], "Radau")
        print(f"\n{equation}: reference (Radau, rtol 1e-11) R_max {ref[0]:.8e} m, t_max {ref[1]:.8e} s, "
              f"t_collapse {ref[2]:.8e} s, p_collapse {ref[3]:.8e} Pa")
        print(f"{'method':>6} {'rtol':>6} {'err':>9} {'steps':>6} {'wall s':>7}")
        for method in bubble_ode.METHODS:
            for rtol in RTOLS:
                values, steps, wall = measure(scene, times, rtol, method)
                err = np.max(np.abs(values / ref - 1.0))
                print(f"{method:>6} {rtol:6.0e} {err:9.2e} {steps:6d} {wall:7.3f}")


if __name__ == "__main__":
    main()
