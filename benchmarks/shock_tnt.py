"""The paper's shock case, 8.3 kg TNT, pressure at 1 m, against Zamyshlyaev-Yakovlev and Cole.

    python benchmarks/shock_tnt.py run LABEL [--set key=value ...]   # one run -> results/shock/LABEL.json
    python benchmarks/shock_tnt.py report                            # table + PNG from all runs

Each run goes to t_end = 1 ms and stores the 1 m gauge history, wall time (compilation excluded:
kernels are compiled by a warm-up run first), particle count, steps and particle-steps per second.
The report prints, per run: peak excess pressure, its arrival, decay time theta (peak -> peak/e),
impulse over the window [t_a, min(t_a + 5 theta, t_end)] with the Zamyshlyaev-Yakovlev history
integrated over the same window, and the fits' values (references.md). The committed output is
``shock_tnt.txt`` and ``shock_tnt.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
RESULTS = HERE / "results" / "shock"
CASE = "shock-tnt-8.3kg"
MASS, R = 8.3, 1.0


def warm_up():
    """Compile every kernel on a tiny run so that wall times measure the solver, not Numba."""
    import cases
    import solver

    tiny = cases.load(CASE, {"resolution.particles_per_radius": 2, "domain.size": "auto", "time.t_end": 2e-5})
    solver.run(solver.build(tiny), solver.MemorySink())
    tiny = cases.load(CASE, {"resolution.particles_per_radius": 2, "domain.size": "auto", "time.t_end": 2e-5,
                             "time.integrator": "pc", "numerics.viscosity": "monaghan"})
    solver.run(solver.build(tiny), solver.MemorySink())


def run(label: str, sets: list[str]) -> None:
    import cases
    import solver

    overrides = dict(s.split("=", 1) for s in sets)
    case = cases.load(CASE, overrides)
    warm_up()
    model = solver.build(case)
    sink = solver.MemorySink()
    t0 = time.perf_counter()
    last = [t0]

    def progress(frac, t, info):
        if time.perf_counter() - last[0] > 30:
            last[0] = time.perf_counter()
            print(f"  {label}: {frac:5.1%} t = {t:.3e} s, step {info['step']}, wall {info['wall_time']:.0f} s", flush=True)

    summary = solver.run(model, sink, progress=progress)
    wall = time.perf_counter() - t0
    t, p = sink.series("gauges", "pressure")
    _, n = sink.series("diagnostics", "n_particles")
    _, energy = sink.series("diagnostics", "energy")
    out = {
        "label": label, "overrides": overrides, "wall_time": wall, "steps": summary["steps"],
        "n_particles": int(model.parts.n), "n_wall": int(model.wall_r.size),
        "particle_steps_per_s": float(np.sum(n) and model.parts.n * summary["steps"] / wall),
        "p_ambient": model.p_ref, "dx": model.dx, "domain": model.info["domain"],
        "energy_drift": float(energy[-1] / energy[0] - 1.0),
        "time": t.tolist(), "pressure": p[:, 0].tolist(),
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{label}.json").write_text(json.dumps(out))
    print(f"{label}: {wall:.1f} s, {summary['steps']} steps, {model.parts.n} particles")


NOTES = """
-riemann: measured 2026-12-13 after the gas-water pairs were coupled through the acoustic Riemann
  state (solver/rates.py, which also applies to the JWL products against water), with the
  difference form of grad p in the products; every other row was run before that change. At 5
  particles per radius it moved the 1 m peak by -1 % and the window impulse by +2 %. On 2026-12-15
  the products went back to the symmetric form (the difference form blew up a 1 m x 2 m tank at
  0.83 ms) and the hoop rate was bounded next to the axis; this table was not rerun since (its
  per-run results are not kept in the repository); benchmarks/bubble_vas_shock.txt has the
  current numerics at 10 per radius: 1 m peak 154.2 MPa (VAS off), 151.1 MPa (VAS on).
N: fluid particles at the end (the volume adaptive scheme splits and merges the products).
wall s, Mp-st/s: these runs were made one thread each (NUMBA_NUM_THREADS=1) on the shared 2-core
  machine at a load of 2-9, so they rank the runs only; benchmarks/throughput.txt has the 2-core
  figures of the same physics on an idle machine (0.35-0.37 M particle-steps/s, linear in N).
theta: time from the peak to peak/e; the SPH fronts undershoot after the peak (ringing), so theta
  is short of the fits' 0.145-0.160 ms while the impulse over the window is 0.91-0.93 of ZY's.
I/ZY(win): impulse over [t_a, min(t_a + 5 theta, t_end)] against the ZY history over a window of
  the same length.
dE/E: total energy change over 1 ms; it includes what the sponge absorbs of the outgoing shock and
  the viscous losses of the paper's energy equation (no viscous heating), so it is no
  conservation check.
"""


def metrics(t: np.ndarray, p: np.ndarray, t_end: float) -> dict:
    """Peak, arrival (first 10 %-of-peak crossing), theta (peak to peak/e) and impulse of an
    excess-pressure history."""
    i = int(np.nanargmax(p))
    peak = float(p[i])
    a = int(np.argmax(p >= 0.1 * peak))
    below = np.flatnonzero(p[i:] <= peak / math.e)
    if below.size:
        k = i + below[0]
        theta = float(t[k - 1] + (t[k] - t[k - 1]) * (p[k - 1] - peak / math.e) / (p[k - 1] - p[k]) - t[i])
    else:
        theta = math.nan
    t_a = float(t[a])
    t_hi = min(t_a + 5 * theta, t_end) if math.isfinite(theta) else t_end
    sel = (t >= t_a) & (t <= t_hi)
    impulse = float(np.trapezoid(p[sel], t[sel]))
    return {"peak": peak, "t_peak": float(t[i]), "t_arrival": t_a, "theta": theta, "impulse": impulse,
            "window": t_hi - t_a}


def report() -> None:
    from solver.tiers import empirical

    runs = [json.loads(f.read_text()) for f in sorted(RESULTS.glob("*.json"))]
    zy = empirical.zamyshlyaev_yakovlev(MASS, R, 1000.0 * 1480.0)
    co = empirical.cole(MASS, R)
    t_zy = empirical.arrival_time(MASS, R)
    print(f"8.3 kg TNT at R = 1 m (R/R0 = {R / empirical.charge_radius(MASS):.2f}); t_end = 1 ms")
    print(f"Zamyshlyaev-Yakovlev: Pm = {zy['peak_pressure'] / 1e6:.1f} MPa, theta = {zy['decay_time'] * 1e3:.3f} ms, "
          f"I(5 theta) = {zy['impulse']:.0f} Pa s; arrival (Rice-Walsh) {t_zy * 1e3:.3f} ms")
    print(f"Cole:                 Pm = {co['peak_pressure'] / 1e6:.1f} MPa, theta = {co['decay_time'] * 1e3:.3f} ms, "
          f"I = {co['impulse']:.0f} Pa s")
    print("The two fits differ by 10 % in Pm: that spread bounds how tightly a peak can be judged.\n")
    head = (f"{'run':28s} {'dx mm':>6s} {'N':>7s} {'steps':>5s} {'wall s':>7s} {'Mp-st/s':>7s} {'Pm MPa':>7s} "
            f"{'Pm/ZY':>6s} {'Pm/Cole':>7s} {'t_a ms':>6s} {'theta ms':>8s} {'I Pa s':>7s} {'I/ZY(win)':>9s} {'dE/E':>7s}")
    print(head)
    print("-" * len(head))
    for r in runs:
        t = np.array(r["time"])
        p = np.array(r["pressure"]) - r["p_ambient"]
        m = metrics(t, p, t[-1])
        tt = np.linspace(0.0, m["window"], 2001)
        i_zy = float(np.trapezoid(empirical.zy_history(tt, zy["peak_pressure"], zy["decay_time"]), tt))
        print(f"{r['label']:28s} {r['dx'] * 1e3:6.2f} {r['n_particles']:7d} {r['steps']:5d} {r['wall_time']:7.1f} "
              f"{r['particle_steps_per_s'] / 1e6:7.3f} {m['peak'] / 1e6:7.1f} {m['peak'] / zy['peak_pressure']:6.2f} "
              f"{m['peak'] / co['peak_pressure']:7.2f} {m['t_arrival'] * 1e3:6.3f} {m['theta'] * 1e3:8.3f} "
              f"{m['impulse']:7.0f} {m['impulse'] / i_zy:9.2f} {r['energy_drift']:+7.3f}")
    print(NOTES)
    plot(runs, zy, co, t_zy)


def plot(runs, zy, co, t_zy) -> None:
    """Left: the default numerics at each resolution and domain; right: the numerics variants
    (viscosity form and strength, integrator) at 5 particles per radius."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from solver.tiers import empirical

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    tt = np.linspace(0, 1e-3, 2001)
    for ax, title, pick in (
        (axes[0], "default numerics (delta-SPH, alpha = 0.1, RK4)", lambda r: r["label"].endswith("rk4-delta-a0.1")),
        (axes[1], "numerics at 5 particles per radius, auto domain", lambda r: r["label"].startswith("ppr5-auto")),
    ):
        for r in filter(pick, runs):
            t = np.array(r["time"])
            ax.plot(t * 1e3, (np.array(r["pressure"]) - r["p_ambient"]) / 1e6, lw=1.2, label=r["label"])
        ax.plot(tt * 1e3, empirical.zy_history(tt - t_zy, zy["peak_pressure"], zy["decay_time"]) / 1e6, "k--",
                label="Zamyshlyaev-Yakovlev (arrival: Rice-Walsh)")
        ax.plot(tt * 1e3, np.where(tt >= t_zy, co["peak_pressure"] * np.exp(-(tt - t_zy) / co["decay_time"]), 0) / 1e6,
                "k:", label="Cole (exponential)")
        ax.set_xlabel("t (ms)")
        ax.set_title(title, fontsize=10)
        ax.set_xlim(0.3, 1.0)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("excess pressure at 1 m (MPa)")
    fig.suptitle("8.3 kg TNT, R = 1 m")
    fig.tight_layout()
    fig.savefig(HERE / "shock_tnt.png", dpi=110)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("label")
    r.add_argument("--set", action="append", default=[])
    sub.add_parser("report")
    args = ap.parse_args(argv)
    if args.cmd == "run":
        run(args.label, args.set)
    else:
        report()


if __name__ == "__main__":
    sys.exit(main())
