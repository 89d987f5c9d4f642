"""What the scene-driven domain saves (issue 13 part 5): the paper's full 10 m x 6 m shock case
against the auto-sized domain, at 10 particles per charge radius.

    python benchmarks/paper_domain.py run      # the library shock-tnt-8.3kg as shipped (to its 1 ms)
    python benchmarks/paper_domain.py report   # benchmarks/paper_domain.txt

``run`` runs ``shock-tnt-8.3kg`` as the library ships it (the paper's domain: r <= 6 m,
-5 <= z <= 5 m, walls, 10 per radius, its integrator, to 1 ms) and keeps its 1 m gauge history
(its overpressure, as shock_convergence keeps it), particles, steps, integrator, wall time and
the part of it spent in ``Stepper.step`` in benchmarks/data/paper_domain.npz. ``report`` sets it
beside the committed auto-domain run of the same numerics, integrator and resolution
(benchmarks/data/shock_convergence/riemann[-pc]-ppr10.npz: the smallest domain no reflection
reaches the gauges from before t_end, with the z = 0 mirror plane) and the converged 1-D solution
(shock_convergence.finest): particles, steps, particle-steps, wall time, and at 1 m on the
equator the peak, arrival, decay time and the impulse over [arrival, 1 ms] (the paper case ends
at 1 ms, before the 5 theta window of shock_convergence closes); and the whole run's throughput
against that of its steps alone (what the run loop's outputs cost beside the physics). No reflection reaches the 1 m gauge of either domain before 1 ms, so
any difference between them is the lattice's (the auto domain's mirror plane and extent), not
the physics.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import cases
import provenance
from run_profile import Timers
import shock_convergence as sc
import solver
from solver.sink import MemorySink
from solver.step import Stepper

HERE = Path(__file__).parent
DATA = HERE / "data" / "paper_domain.npz"
AUTO = {"rk4": HERE / "data" / "shock_convergence" / "riemann-ppr10.npz",
        "pc": HERE / "data" / "shock_convergence" / "riemann-pc-ppr10.npz"}
T_IMPULSE = 1.0e-3  # s, the end of the common impulse window


def run() -> None:
    case = cases.load("shock-tnt-8.3kg")
    model = solver.build(case)
    n_start = model.parts.n
    sink = MemorySink()
    timers = Timers()
    step = Stepper.step
    Stepper.step = timers.wrap("step", step)
    t0 = time.perf_counter()
    solver.run(model, sink)
    wall = time.perf_counter() - t0
    Stepper.step = step
    t, p = sink.series("gauges", "pressure")
    np.savez_compressed(DATA, t=t, p=p[:, 0] - model.p_ref, wall=wall, stepping=timers.own["step"], steps=model.step,
                        n=model.parts.n, n_start=n_start, integrator=model.info["integrator"],
                        **{k: str(v) for k, v in provenance.record().items()})


def measures(t: np.ndarray, p: np.ndarray) -> dict:
    """Peak, arrival, theta (shock_convergence.scalars) and the impulse over [arrival, T_IMPULSE]."""
    s = sc.scalars(t, p)
    tt = np.linspace(s["arrival_time"], T_IMPULSE, 2001)
    return {"peak": s["peak_pressure"], "arrival": s["arrival_time"], "theta": s["decay_time"],
            "impulse": float(np.trapezoid(np.interp(tt, t, p), tt))}


def report() -> None:
    fine = sc.finest()
    ref = measures(fine["t"], fine["p"][:, 0])
    rows = []
    integrator = str(np.load(DATA)["integrator"])
    for name, path in (("paper domain 10 m x 6 m", DATA), ("auto domain", AUTO[integrator])):
        d = np.load(path)
        p = d["p"] if d["p"].ndim == 1 else d["p"][:, 0]
        rows.append((name, d, measures(d["t"], p)))
    L = [__doc__.split("\n\n")[0].replace("\n", " ") + f" Integrator: {integrator}.", "",
         f"{'domain':>24} {'particles':>10} {'steps':>6} {'M p-steps':>10} {'wall s':>8} {'threads':>7} | "
         f"{'peak MPa':>9} {'arrival ms':>10} {'theta ms':>9} {'impulse Pa s':>12} | ran at"]
    for name, d, m in rows:
        L.append(f"{name:>24} {int(d['n']):>10} {int(d['steps']):>6} {float(d['n']) * int(d['steps']) / 1e6:>10.1f} "
                 f"{float(d['wall']):>8.0f} {str(d['threads']):>7} | {m['peak'] / 1e6:>9.2f} {m['arrival'] * 1e3:>10.4f} "
                 f"{m['theta'] * 1e3:>9.4f} {m['impulse']:>12.1f} | {d['commit']}, {d['date']}")
    L.append(f"{'converged 1-D':>24} {'':>10} {'':>6} {'':>10} {'':>8} {'':>7} | {ref['peak'] / 1e6:>9.2f} "
             f"{ref['arrival'] * 1e3:>10.4f} {ref['theta'] * 1e3:>9.4f} {ref['impulse']:>12.1f} |")
    (paper, dp, mp), (_, da, ma) = rows
    L += ["", "paper domain against auto domain: " + ", ".join(
        f"{q} {100 * (mp[q] / ma[q] - 1):+.2f} %" for q in ("peak", "arrival", "theta", "impulse")),
          f"the auto domain's cost: {float(da['n']) / float(dp['n']):.3f} x the particles, "
          f"{float(da['n']) * int(da['steps']) / (float(dp['n']) * int(dp['steps'])):.3f} x the particle-steps, "
          f"{float(da['wall']) / float(dp['wall']):.3f} x the wall time (the auto run went to 1.35 ms, the paper "
          "case to 1 ms; wall times on the shared 2-core machine)",
          "against the converged 1-D solution: " + "; ".join(
              f"{name}: " + ", ".join(f"{q} {100 * (m[q] / ref[q] - 1):+.1f} %" for q in ("peak", "impulse"))
              for name, _, m in rows),
          f"the paper case's whole run {float(dp['n']) * int(dp['steps']) / float(dp['wall']) / 1e6:.3f} M particle-steps/s "
          f"against {float(dp['n']) * int(dp['steps']) / float(dp['stepping']) / 1e6:.3f} in its steps alone "
          f"({float(dp['stepping']):.0f} of its {float(dp['wall']):.0f} s; particles at the end)", ""]
    L.append(__doc__)
    (HERE / "paper_domain.txt").write_text("\n".join(L))
    print("\n".join(L[:10]))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("run", "report"))
    run() if ap.parse_args().what == "run" else report()
