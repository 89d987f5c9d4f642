"""RK4 against the two-evaluation predictor-corrector (``time.integrator = "pc"``, explicit
midpoint) at the same CFL, on the shock ladder and on the single-bubble cycle (issue 17, part 3).

    python benchmarks/integrator.py shock     # from the runs of shock_convergence.py (riemann, riemann-pc)
    python benchmarks/integrator.py bubble [--dx 0.8e-3]  # the cycle of tests/solver/test_bubble.py with each

Shock: the errors against the 1-D reference of ``benchmarks/shock_convergence.py`` (its report's
definitions; run ``shock_convergence.py run riemann-pc PPR`` first) at each resolution both
configs have, with the right-hand sides per simulated millisecond (4 per RK4 step, 2 per
predictor-corrector step).

Bubble: the cycle of the default test (bubble-single in the far-field sphere of 4 R_max, dx 1 mm
or ``--dx``, ``tests/solver/test_bubble.py::cycle``) with each integrator, its errors against
Keller-Miksis of the same initial state and c (R_max, t(R_max), first collapse, R_min, the gas
pressure peak at the collapse of the largest particle pressure and of the mean), mass drift and
VAS band, and the right-hand-side evaluations counted (``Stepper.evaluate`` calls) per simulated
millisecond. The runs alternate with the integrator
order swapped between repetitions; wall times were taken with other jobs on the machine.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))


def shock() -> None:
    import numpy as np

    import shock_convergence as sc

    ref = sc.finest()
    ladder = sorted(sc.load("oned-*.npz"), key=lambda r: int(r["cells"]))
    peaks = [sc.ref_peak(ladder, k)[0] for k in range(len(sc.GAUGES))]
    runs = {(str(r["config"]), float(r["ppr"])): r for r in sc.load("riemann*.npz")}
    cols = ("peak", "arrival", "theta", "impulse", "l1")
    rhs = {"riemann": 4, "riemann-pc": 2}
    print("Shock ladder (8.3 kg TNT, auto domain, t_end 1.35 ms), errors in % against the 1-D reference "
          "(benchmarks/shock_convergence.py); CFL 0.25 for both")
    print(f"  {'config':11s} {'ppr':>4s} {'steps':>6s} {'RHS/ms':>7s} {'gauge':>5s} " + " ".join(f"{c:>8s}" for c in cols)
          + "  ran at")
    for ppr in sorted({p for c, p in runs if c == "riemann-pc"}):
        for config in rhs:
            r = runs.get((config, ppr))
            if r is None:
                continue
            n_rhs = rhs[config] * int(r["steps"]) / (float(np.max(r["t"])) * 1e3)
            for k, (name, *_) in enumerate(sc.GAUGES):
                e = sc.errors(r, ref, peaks[k], k)
                lead = f"  {config:11s} {ppr:4g} {int(r['steps']):6d} {n_rhs:7.0f}" if k == 0 else " " * 32
                tail = f"  {r['commit']}, {r['date']}, {r['threads']} threads" if k == 0 else ""
                print(f"{lead} {name:>5s} " + " ".join(f"{100 * e[c]:+8.2f}" for c in cols) + tail)


def bubble(reps: int, dx: float) -> None:
    import test_bubble as tb

    import provenance
    from solver import SolverError
    from solver.step import Stepper

    counts = {"evaluate": 0}
    evaluate = Stepper.evaluate

    def counted(self, *a, **kw):
        counts["evaluate"] += 1
        return evaluate(self, *a, **kw)

    Stepper.evaluate = counted
    ms = tb.CYCLE["time.t_end"] * 1e3
    print(f"Single-bubble cycle (tests/solver/test_bubble.py::cycle: bubble-single, sphere 4 R_max, dx {dx * 1e3:g} mm, "
          f"to {ms:g} ms), errors in % against Keller-Miksis; CFL 0.25 for both")
    print(f"{provenance.line()}; wall times with other jobs on the machine")
    print(f"  {'integrator':10s} {'RHS':>6s} {'RHS/ms':>7s} {'wall s':>7s} " + " ".join(
        f"{c:>8s}" for c in ("R_max", "t_max", "t_min", "R_min", "p_gas", "p_mean", "mass", "band")))
    for rep in range(reps):
        for integrator in (("rk4", "pc") if rep % 2 == 0 else ("pc", "rk4")):
            counts["evaluate"] = 0
            t0 = time.perf_counter()
            try:
                m = tb.cycle({"time.integrator": integrator, "time.cfl": 0.25, "resolution.dx": dx})
            except SolverError as exc:
                print(f"  {integrator:10s} {counts['evaluate']:6d} {'':7s} {time.perf_counter() - t0:7.1f}  {exc}", flush=True)
                continue
            wall = time.perf_counter() - t0
            e = m["err"]
            ok = m["status"] == "successful" and m["finite"]
            print(f"  {integrator:10s} {counts['evaluate']:6d} {counts['evaluate'] / ms:7.0f} {wall:7.1f} "
                  + " ".join(f"{100 * e[k]:+8.2f}" for k in ("R_max", "t_max", "t_min", "R_min"))
                  + f" {100 * m['p_gas']:+8.2f} {100 * m['p_gas_mean']:+8.2f} {m['mass']:8.1e} {m['band']:8.3f}"
                  + ("" if ok else f"  {m['status']}"),
                  flush=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("shock", "bubble"))
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--dx", type=float, default=1.0e-3, help="bubble: particle spacing, m")
    args = ap.parse_args(argv)
    if args.what == "shock":
        shock()
    else:
        sys.path.insert(0, str(HERE.parent / "tests" / "solver"))
        bubble(args.reps, args.dx)


if __name__ == "__main__":
    main()
