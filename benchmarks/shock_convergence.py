"""Convergence of the SPH shock against the 1-D spherical tier (issue 11, part 3).

    python benchmarks/shock_convergence.py run CONFIG PPR [--t-end T]   # one SPH run -> data/shock_convergence/
    python benchmarks/shock_convergence.py reference                    # the 1-D ladder -> data/shock_convergence/
    python benchmarks/shock_convergence.py report                       # table (stdout) + shock_convergence.png

Scene: the library case shock-tnt-8.3kg (8.3 kg TNT, JWL products from a constant-volume
detonation, Mie-Grueneisen water, no gravity) on the auto domain, with gauges at 1 m on the
equator, 1 m on the axis, 1 m at 45 degrees and 2 m on the equator, to t_end = 1.35 ms (the 1 m
gauges see arrival + 5 theta; the 2 m gauge its peak and theta, its impulse window ends later).
CONFIG names a set of numerics (``CONFIGS``); PPR is particles per charge radius.

Reference: the 1-D tier (solver/tiers/spherical.py) on the same scene. Its peak converges from
below at first order, so the reference peak is the Richardson extrapolation of the 1-D ladder
REFERENCE_CELLS (``reference``); arrival, theta, impulse, the L1 norm and the undershoot are taken
against the 1-D histories at 1600 cells per radius of benchmarks/spherical_reference_histories.npz
(committed by benchmarks/spherical_reference.py; at 1 m and 2 m from the charge, the same history
for every direction), whose scalars change by < 0.3 % between its two finest levels. Per gauge the report gives the errors of peak, arrival (50 %
rise), theta (peak -> peak/e), impulse over 5 theta_ref from the run's own arrival, the L1 norm of p - p_1D over
[t_a - 0.05 ms, t_a + 5 theta] relative to the L1 norm of p_1D there (t_a, theta of the
reference), and the deepest undershoot below the 1-D history after the SPH peak, in % of the
reference peak; wall time and particle count per run; the observed order of each error between
successive resolutions, log2(|e_N| / |e_2N|).

Every run file records the commit, date, machine and thread count it ran with.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

import provenance

HERE = Path(__file__).parent
DATA = HERE / "data" / "shock_convergence"
CASE = "shock-tnt-8.3kg"
T_END = 1.35e-3
GAUGES = [("eq1", 1.0, 0.0), ("ax1", 0.0, 1.0), ("d45", math.sqrt(0.5), math.sqrt(0.5)), ("eq2", 2.0, 0.0)]
REFERENCE_CELLS = (100, 200, 400)
L1_LEAD = 0.05e-3  # the L1 window starts this long before the reference arrival
# every config names all the numerics it depends on, so that it stays itself when the library
# case's defaults change
RIEMANN = {"numerics.viscosity": "riemann", "numerics.limiter": "van-albada", "numerics.shock_mach": 1.0e-3,
           "numerics.viscous_heating": True, "numerics.shifting": False, "time.integrator": "rk4"}
CONFIGS = {
    "riemann": RIEMANN,  # the library case's numerics, with RK4 (its rows ran with it; "auto" now takes pc)
    "riemann-shift": {**RIEMANN, "numerics.shifting": True},
    # the sensor off (a water shock compresses a pair at ~1e-2 c): van Albada on density and velocity
    "riemann-no-sensor": {**RIEMANN, "numerics.shock_mach": 1.0},
    "riemann-first-order": {**RIEMANN, "numerics.limiter": "first-order"},
    "riemann-remap": {**RIEMANN, "initial": {"remap": {"radius": 0.5, "cells_per_radius": 200}}},
    # a sensor threshold 30 x higher: the density jump blends to first order only in the steepest fronts
    "riemann-m03": {**RIEMANN, "numerics.shock_mach": 0.03},
    # the two-evaluation predictor-corrector (explicit midpoint) in place of RK4, same CFL (issue 17)
    "riemann-pc": {**RIEMANN, "time.integrator": "pc", "time.cfl": 0.25},
    "delta": {"numerics.viscosity": "delta", "numerics.delta": 0.1, "numerics.alpha": 0.1,
              "numerics.viscous_heating": False, "numerics.shifting": True, "time.integrator": "rk4"},  # the default before issue 11
}


def _case(overrides: dict, t_end: float):
    import cases

    gauges = "[" + ",".join(f'{{name="{n}",r={r!r},z={z!r}}}' for n, r, z in GAUGES) + "]"
    return cases.load(CASE, {"domain.size": "auto", "time.t_end": t_end, "gauges": gauges, **overrides})


def warm_up(overrides: dict) -> None:
    """Compile every kernel on a tiny run so that wall times measure the solver, not Numba."""
    import solver

    tiny = _case({**{k: v for k, v in overrides.items() if k != "initial"}, "resolution.particles_per_radius": 2}, 2e-5)
    solver.run(solver.build(tiny), solver.MemorySink())


def run(config: str, ppr: float, t_end: float) -> None:
    import solver

    overrides = {**CONFIGS[config], "resolution.particles_per_radius": ppr}
    warm_up(overrides)
    model = solver.build(_case(overrides, t_end))
    sink = solver.MemorySink()
    t0 = time.perf_counter()
    summary = solver.run(model, sink)
    wall = time.perf_counter() - t0
    t, p = sink.series("gauges", "pressure")
    DATA.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        DATA / f"{config}-ppr{ppr:g}.npz", t=t, p=p - model.p_ref, wall=wall, steps=summary["steps"],
        n=model.parts.n, n_start=model.info["n_fluid"], dx=model.dx, config=config, ppr=ppr,
        overrides=repr(overrides), **{k: str(v) for k, v in provenance.record().items()})
    print(f"{config} ppr {ppr:g}: {wall:.1f} s, {summary['steps']} steps, {model.parts.n} particles", flush=True)


def reference() -> None:
    """The 1-D ladder on the scene (REFERENCE_CELLS cells per charge radius)."""
    from solver.tiers import spherical

    DATA.mkdir(parents=True, exist_ok=True)
    for cells in REFERENCE_CELLS:
        case = _case({"model": "1d"}, T_END)
        t0 = time.perf_counter()
        result = spherical.simulate(case, cells_per_radius=cells)
        wall = time.perf_counter() - t0
        excess = result.gauge_excess()
        rows = [scalars(result.t, excess[:, k]) for k in range(len(GAUGES))]
        np.savez_compressed(
            DATA / f"oned-{cells}.npz", wall=wall, cells=cells,
            scalars=np.array([[s[k] for k in ("peak_pressure", "arrival_time", "decay_time", "impulse")] for s in rows]),
            **{k: str(v) for k, v in provenance.record().items()})
        print(f"1-D {cells} cells/R0: {wall:.1f} s", flush=True)


# -- metrics ------------------------------------------------------------------------------------

def scalars(t: np.ndarray, p: np.ndarray) -> dict:
    """Peak, arrival (50 % rise), theta (peak -> peak/e) and impulse over 5 theta from arrival of
    an excess-pressure history (the 1-D tier's definitions, solver.tiers.spherical.shock_scalars)."""
    from solver.tiers.spherical import shock_scalars

    s = shock_scalars(t, p)
    return {k: (math.nan if v is None else float(v)) for k, v in s.items()}


def ref_peak(ladder: list[dict], k: int) -> tuple[float, float]:
    """Richardson extrapolation of the 1-D peaks of gauge k over the three finest rungs
    (successive halvings): (extrapolated peak, observed order)."""
    p1, p2, p3 = (r["scalars"][k, 0] for r in ladder[-3:])
    order = math.log2((p2 - p1) / (p3 - p2))
    return p3 + (p3 - p2) / (2.0**order - 1.0), order


def errors(run: dict, ref: dict, ref_peak: float, k: int) -> dict:
    """Relative errors of run's gauge k against the reference (module docstring)."""
    t, p = run["t"], run["p"][:, k]
    s = scalars(t, p)
    rs = ref["scalars"][k]
    t_a, theta = rs[1], rs[2]
    out = {"peak": s["peak_pressure"] / ref_peak - 1.0, "arrival": s["arrival_time"] / t_a - 1.0,
           "theta": s["decay_time"] / theta - 1.0, "impulse": math.nan}
    a, b = s["arrival_time"], s["arrival_time"] + 5.0 * theta  # the reference's window from the run's arrival
    if b <= t[-1]:
        tt = np.linspace(a, b, 4001)
        out["impulse"] = np.trapezoid(np.interp(tt, t, p), tt) / rs[3] - 1.0
    lo, hi = t_a - L1_LEAD, t_a + 5.0 * theta
    if hi <= t[-1]:
        tt = np.linspace(lo, hi, 4001)
        pr = np.interp(tt, ref["t"], ref["p"][:, k])
        out["l1"] = np.trapezoid(np.abs(np.interp(tt, t, p) - pr), tt) / np.trapezoid(np.abs(pr), tt)
    else:
        out["l1"] = math.nan
    after = (t > s["peak_time"]) & (t <= min(hi, t[-1]))
    out["undershoot"] = float(np.max(np.interp(t[after], ref["t"], ref["p"][:, k]) - p[after])) / ref_peak
    return out


def load(pattern: str) -> list[dict]:
    return [dict(np.load(f, allow_pickle=False)) for f in sorted(DATA.glob(pattern))]


def finest() -> dict:
    """The 1600-cell 1-D histories mapped onto GAUGES by distance, with their scalars."""
    d = np.load(HERE / "spherical_reference_histories.npz")
    cols = [int(np.argmin(np.abs(d["distance"] - math.hypot(r, z)))) for _, r, z in GAUGES]
    p = d["pressure"][:, cols] - float(d["p_ambient"])
    rows = [scalars(d["t"], p[:, k]) for k in range(len(GAUGES))]
    sc = np.array([[s[k] for k in ("peak_pressure", "arrival_time", "decay_time", "impulse")] for s in rows])
    return {"t": d["t"], "p": p, "scalars": sc, "cells": int(d["cells_per_radius"])}


def report() -> None:
    ladder = sorted(load("oned-*.npz"), key=lambda r: int(r["cells"]))
    ref = finest()
    names = [g[0] for g in GAUGES]
    peaks = [ref_peak(ladder, k) for k in range(len(GAUGES))]
    print("SPH shock of 8.3 kg TNT against the 1-D spherical tier (same EOS, same initial state), auto domain, "
          f"t_end = {T_END * 1e3:g} ms")
    print("\n1-D reference ladder (cells per charge radius): raw peak MPa per gauge, wall s")
    for r in ladder:
        print(f"  {int(r['cells']):5d}: " + "  ".join(f"{n} {r['scalars'][k, 0] / 1e6:7.2f}" for k, n in enumerate(names))
              + f"   {float(r['wall']):6.1f} s  ({r['commit']}, {r['date']})")
    print("  Richardson: " + "  ".join(f"{n} {pk / 1e6:7.2f} (order {o:.2f})" for n, (pk, o) in zip(names, peaks)))
    from solver.tiers import empirical

    for k, (n, r, z) in enumerate(GAUGES):
        if n in ("eq1", "eq2"):
            R = math.hypot(r, z)
            zy = empirical.zamyshlyaev_yakovlev(8.3, R, 1000.0 * 1480.0)["peak_pressure"]
            co = empirical.cole(8.3, R)["peak_pressure"]
            print(f"  empirical fits at {R:g} m: Zamyshlyaev-Yakovlev {zy / 1e6:.1f} MPa, Cole {co / 1e6:.1f} MPa "
                  f"(the extrapolated 1-D peak is {peaks[k][0] / zy:.3f} x ZY, {peaks[k][0] / co:.3f} x Cole)")
    print(f"  finest ({int(ref['cells'])}): " + "  ".join(
        f"{n} t_a {ref['scalars'][k, 1] * 1e3:.4f} ms theta {ref['scalars'][k, 2] * 1e3:.4f} ms I "
        f"{ref['scalars'][k, 3]:.0f} Pa s" for k, n in enumerate(names) if np.isfinite(ref['scalars'][k, 2])))
    runs = load("[!o]*.npz")
    by_config: dict[str, list[dict]] = {}
    for r in runs:
        by_config.setdefault(str(r["config"]), []).append(r)
    cols = ("peak", "arrival", "theta", "impulse", "l1", "undershoot")
    print("\nErrors in % (peak against the extrapolated 1-D peak, the rest against the finest 1-D run); "
          "undershoot: deepest dip below the 1-D history after the peak, % of the peak")
    for config, rs in sorted(by_config.items()):
        rs.sort(key=lambda r: float(r["ppr"]))
        print(f"\n{config}: {CONFIGS.get(config, '(config no longer defined)')}")
        head = f"  {'ppr':>4s} {'N':>7s} {'steps':>6s} {'wall s':>7s} {'gauge':>5s} " + " ".join(f"{c:>10s}" for c in cols)
        print(head)
        errs = []
        for r in rs:
            e = [errors(r, ref, peaks[k][0], k) for k in range(len(GAUGES))]
            errs.append(e)
            for k, n in enumerate(names):
                lead = (f"  {float(r['ppr']):4g} {int(r['n']):7d} {int(r['steps']):6d} {float(r['wall']):7.1f}"
                        if k == 0 else " " * 27)
                print(f"{lead} {n:>5s} " + " ".join(f"{100 * e[k][c]:+10.2f}" for c in cols))
            print(f"  {'':27s} ran at {r['commit']}, {r['date']}, {r['machine']}, {r['threads']} threads")
        for a, b, ea, eb in zip(rs, rs[1:], errs, errs[1:]):
            if float(b["ppr"]) != 2 * float(a["ppr"]):
                continue
            for k, n in enumerate(names):
                orders = [math.log2(abs(ea[k][c]) / abs(eb[k][c])) if ea[k][c] and eb[k][c] else math.nan for c in cols]
                print(f"  order {float(a['ppr']):g}->{float(b['ppr']):g} {n:>5s} " + " ".join(f"{o:10.2f}" for o in orders))
    plot(by_config, ref, names)


def plot(by_config: dict, ref: dict, names: list[str]) -> None:
    """One row per config, one column per gauge: the SPH histories at each resolution over the
    finest 1-D history."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    configs = sorted(by_config)
    fig, axes = plt.subplots(len(configs), len(names), figsize=(4.2 * len(names), 3.0 * len(configs)), squeeze=False)
    for row, config in zip(axes, configs):
        for k, (ax, n) in enumerate(zip(row, names)):
            t_a, theta = ref["scalars"][k, 1], ref["scalars"][k, 2]
            for r in sorted(by_config[config], key=lambda r: float(r["ppr"])):
                ax.plot(r["t"] * 1e3, r["p"][:, k] / 1e6, lw=1.0, label=f"SPH {float(r['ppr']):g}/R0")
            ax.plot(ref["t"] * 1e3, ref["p"][:, k] / 1e6, "k", lw=1.4, label=f"1-D {int(ref['cells'])}/R0")
            ax.set_xlim((t_a - 0.05e-3) * 1e3, min(t_a + 3.0 * theta, T_END) * 1e3)
            ax.set_title(f"{config}: {n}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
        row[0].set_ylabel("excess pressure (MPa)", fontsize=8)
        row[0].legend(fontsize=6)
    for ax in axes[-1]:
        ax.set_xlabel("t (ms)", fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "shock_convergence.png", dpi=90)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("config", choices=sorted(CONFIGS))
    r.add_argument("ppr", type=float)
    r.add_argument("--t-end", type=float, default=T_END)
    sub.add_parser("reference")
    sub.add_parser("report")
    args = ap.parse_args(argv)
    if args.cmd == "run":
        run(args.config, args.ppr, args.t_end)
    elif args.cmd == "reference":
        reference()
    else:
        report()


if __name__ == "__main__":
    sys.path.insert(0, str(HERE.parent))
    sys.exit(main())
