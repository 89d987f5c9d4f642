"""The water's cavitation cut-off (solver/cavitation.py, docs/method.md §8) on the shock stage,
and what it costs a step.

    NUMBA_NUM_THREADS=1 python benchmarks/shock_cavitation.py         # prints shock_cavitation.txt
    NUMBA_NUM_THREADS=1 python benchmarks/shock_cavitation.py cost    # one part: surface, box, cost

* ``surface``: a 0.5 kg TNT charge 0.3 m below a free surface (the top of the domain has no wall;
  SPH water ends there), 5 particles per charge radius, gauges 0.15 and 0.05 m below the surface
  above the charge and one off the axis. The surface reflects the shock as a tension wave. Runs
  without a cut-off (``water.cavitation_pressure = null``) and with the vapour pressure. Reference:
  the image-charge superposition of the converged free field, p = p_amb + dp(d, t) - dp(d', t),
  d and d' the gauge's distances to the charge and to its mirror image above the surface, dp the
  1-D tier's overpressure (same charge, same ambient pressure, 200 cells per radius). It is
  linear (the reflection of a finite-amplitude wave is not), so it is a guide to the size and
  timing of the tension the water would carry without cavitating, not a converged answer; with a
  cut-off the water should instead hold near p_cav where that tension would be.
* ``box``: the README demo (the library shock case at 5 per radius on its auto domain, closed by
  walls, no tension reaches the water) and the library case on the 1-D tier: with and without the
  cut-off, the largest difference of any gauge row (0 if the cut-off never acts).
* ``cost``: seconds per step with the lift and without it, on one Stepper, the two alternating
  (so both see the same state and load; the fastest repetition of each, the least disturbed by a
  shared machine), on the demo scene and on the library bubble at 1 mm, with the share of the
  stages on which some water lay below p_cav (the others skip the lift); and the lift's kernel
  timed alone on the bubble's stage near its maximum, where it acts.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import cases
import solver
from cases.schema import VAPOUR_PRESSURE
from solver import cavitation
from solver.step import Stepper

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import provenance  # noqa: E402

DEPTH = 0.3  # m, charge below the surface
GAUGES = (("above-0.15", 0.0, 0.15), ("above-0.25", 0.0, 0.25), ("side", 0.3, 0.1))  # (name, r, z) from the charge
SURFACE = {"charges.0.mass": 0.5, "resolution.particles_per_radius": 5, "domain.r_max": 0.6, "domain.z_min": -0.6,
           "domain.z_max": DEPTH, "domain.walls": ["outer", "bottom"], "environment.depth": DEPTH,
           "time.t_end": 6.0e-4, "output.gauge_dt": 2.0e-6,
           "gauges": [{"name": n, "r": r, "z": z} for n, r, z in GAUGES]}
DEMO = {"resolution.particles_per_radius": 5, "domain.size": "auto"}
COST_STEPS, COST_REPS, WARM = 5, 9, 30


def run(name: str, over: dict):
    case = cases.load(name, over)
    model = solver.build(case)
    sink = solver.MemorySink()
    start = time.perf_counter()
    summary = solver.run(model, sink)
    t, p = sink.series("gauges", "pressure")
    return summary, time.perf_counter() - start, t, p, model


def image_reference(t: np.ndarray) -> np.ndarray:
    """p_amb + dp(d) - dp(d') of every gauge (module docstring), from one 1-D tier run whose
    gauges sit at the direct and the image distances on the equator."""
    dists = [(math.hypot(r, z), math.hypot(r, 2.0 * DEPTH - z)) for _, r, z in GAUGES]
    flat = [d for pair in dists for d in pair]
    over = {"model": "1d", "charges.0.mass": 0.5, "resolution.particles_per_radius": 200, "domain.size": "auto",
            "environment.depth": DEPTH, "time.t_end": float(t[-1]), "output.gauge_dt": float(t[1] - t[0]),
            "gauges": [{"name": f"d{k}", "r": d, "z": 0.0} for k, d in enumerate(flat)]}
    _, _, t1, p1, _ = run("shock-tnt-8.3kg", over)
    p_amb = p1[0, 0]
    dp = np.stack([np.interp(t, t1, p1[:, k]) - p_amb for k in range(p1.shape[1])], axis=1)
    return p_amb + dp[:, 0::2] - dp[:, 1::2]


def surface() -> None:
    res = {}
    for label, p_cav in (("none", None), ("cut-off", VAPOUR_PRESSURE)):
        summary, wall, t, p, model = run("shock-tnt-8.3kg", SURFACE | {"water.cavitation_pressure": p_cav})
        res[label] = (t, p)
        print(f"  {label:8s} {model.parts.n} particles, {summary['steps']} steps, {summary['status']}, {wall:.1f} s")
    t = res["none"][0]
    ref = image_reference(t)
    first = np.argmax(np.any(res["none"][1] != res["cut-off"][1], axis=1))
    print(f"  the two runs agree bit for bit up to t = {t[first] * 1e3:.3f} ms (the first row where the cut-off acted)")
    print(f"  {'gauge':>11s} {'image min':>10s} {'at ms':>6s} {'none min':>9s} {'at ms':>6s} {'cut min':>9s} "
          f"{'at ms':>6s} {'none peak':>9s} {'cut peak':>9s}   MPa")
    for k, (name, _, _) in enumerate(GAUGES):
        pn, pc = res["none"][1][:, k], res["cut-off"][1][:, k]
        im, inn, ic = np.nanargmin(ref[:, k]), np.nanargmin(pn), np.nanargmin(pc)
        bad = [int(np.sum(~np.isfinite(v))) for v in (ref[:, k], pn, pc)]
        print(f"  {name:>11s} {ref[im, k] / 1e6:10.2f} {t[im] * 1e3:6.3f} {pn[inn] / 1e6:9.2f} {t[inn] * 1e3:6.3f} "
              f"{pc[ic] / 1e6:9.2f} {t[ic] * 1e3:6.3f} {np.nanmax(pn) / 1e6:9.2f} {np.nanmax(pc) / 1e6:9.2f}"
              + (f"   NaN rows (the gauge in the products): image {bad[0]}, none {bad[1]}, cut-off {bad[2]}"
                 if any(bad) else ""))
    np.savez_compressed(HERE / "data" / "shock_cavitation.npz", t=t, none=res["none"][1], cut=res["cut-off"][1],
                        image=ref)
    figure(HERE / "data" / "shock_cavitation.npz")


def figure(npz: Path) -> None:
    """shock_cavitation.png: each gauge's history without and with the cut-off and the image
    reference, the pressure axis clipped to show the tension."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = np.load(npz)
    fig, axes = plt.subplots(len(GAUGES), 1, figsize=(7.5, 2.6 * len(GAUGES)), sharex=True)
    for k, (name, r, z) in enumerate(GAUGES):
        ax = axes[k]
        for key, label, style in (("image", "image-charge reference (linear)", ":"), ("none", "SPH, no cut-off", "-"),
                                  ("cut", f"SPH, cut-off at {VAPOUR_PRESSURE:g} Pa", "-")):
            ax.plot(d["t"] * 1e3, d[key][:, k] / 1e6, style, label=label)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylim(-100.0, 120.0)
        ax.set_ylabel("p (MPa)")
        ax.set_title(f"{name}: r = {r} m, {DEPTH - z:.2f} m below the surface", fontsize=9)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t (ms)")
    fig.suptitle(f"0.5 kg TNT {DEPTH} m below a free surface, 5 particles per radius", fontsize=10)
    fig.tight_layout()
    fig.savefig(HERE / "shock_cavitation.png", dpi=110)


def box() -> None:
    for tier, over in (("SPH", DEMO), ("1-D tier", {"model": "1d"})):
        out = {}
        for label, p_cav in (("none", None), ("cut-off", VAPOUR_PRESSURE)):
            summary, wall, t, p, _ = run("shock-tnt-8.3kg", over | {"water.cavitation_pressure": p_cav})
            out[label] = p
            print(f"  {tier} {label:8s} {summary['steps']} steps, {summary['status']}, {wall:.1f} s")
        d = np.nanmax(np.abs(out["none"] - out["cut-off"]))
        print(f"  {tier}: largest difference of a gauge row {d:g} Pa (peak {np.nanmax(out['none']) / 1e6:.2f} MPa)")


def counting(fn, counts: dict, key: str):
    def wrapped(*args):
        counts[key] += 1
        return fn(*args)
    return wrapped


def cost(name: str, over: dict) -> None:
    st = Stepper(solver.build(cases.load(name, over | {"water.cavitation_pressure": VAPOUR_PRESSURE})))
    for _ in range(WARM):
        st.step(1.0)
    counts = {"stages": 0, "lifts": 0}
    apply, lift = cavitation.apply, cavitation.lift
    cavitation.apply, cavitation.lift = counting(apply, counts, "stages"), counting(lift, counts, "lifts")
    times = {True: [], False: []}
    for rep in range(COST_REPS):
        for on in ((True, False) if rep % 2 == 0 else (False, True)):
            st.cavitates = on
            t0 = time.perf_counter()
            for _ in range(COST_STEPS):
                st.step(1.0)
            times[on].append((time.perf_counter() - t0) / COST_STEPS)
    cavitation.apply, cavitation.lift = apply, lift
    on, off = min(times[True]), min(times[False])
    print(f"  {name} {over}: {st.model.parts.n} particles, at t = {st.model.t * 1e3:.3f} ms: "
          f"{on * 1e3:.2f} ms per step with the lift, {off * 1e3:.2f} without ({on / off:.3f} x); the lift acted on "
          f"{counts['lifts']} of {counts['stages']} stages")


def acting(name: str, over: dict, t_warm: float) -> None:
    """The lift's kernel timed alone on the stage at t_warm (the bubble near its maximum, its water
    at its lowest pressure), with the model's p_cav and with a p_cav above every particle's
    pressure (every water particle's mean computed: the kernel's worst case), against the whole
    step, alternating."""
    st = Stepper(solver.build(cases.load(name, over)))
    m = st.model
    while m.t < t_warm:
        st.step(1.0)
    real, worst, step = [], [], []
    acted = 0
    for _ in range(COST_REPS):
        s = st.stage(m.parts.y)  # the stage of the present state (a split or merge forgets the last)
        above = np.where(np.isfinite(m.cavitation), m.parts.p.max() + 1.0, -np.inf)
        acted += int((cavitation.lift(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, st.h, m.parts.mat, m.cavitation) > 0).sum())
        for p_cav, times in ((m.cavitation, real), (above, worst)):
            t0 = time.perf_counter()
            for _ in range(COST_STEPS):
                cavitation.lift(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, st.h, m.parts.mat, p_cav)
            times.append((time.perf_counter() - t0) / COST_STEPS)
        t0 = time.perf_counter()
        for _ in range(COST_STEPS):
            st.step(1.0)
        step.append((time.perf_counter() - t0) / COST_STEPS)
    k = 4 if st.integrator == "rk4" else 2
    print(f"  {name} {over} at t = {t_warm * 1e3:g} ms: {m.parts.n} particles, {acted / COST_REPS:.0f} lifted a stage; "
          f"the lift's kernel {min(real) * 1e3:.2f} ms a call ({100 * k * min(real) / min(step):.1f} % of a "
          f"{min(step) * 1e3:.1f} ms {st.integrator} step, {k} calls), with every mean computed {min(worst) * 1e3:.2f} ms "
          f"({100 * k * min(worst) / min(step):.1f} %)")


def main() -> None:
    parts = sys.argv[1:] or ["surface", "box", "cost"]
    print(provenance.line())
    print(__doc__.split("\n\n", 2)[2].rstrip())
    if "surface" in parts:
        print("\nsurface:")
        surface()
    if "box" in parts:
        print("\nbox:")
        box()
    if "cost" in parts:
        print(f"\ncost (the fastest of {COST_REPS} x {COST_STEPS} steps each, after {WARM} steps):")
        cost("shock-tnt-8.3kg", DEMO)
        cost("bubble-single", {"resolution.dx": 1.0e-3})
        acting("bubble-single", {"resolution.dx": 1.0e-3}, 1.3e-3)


if __name__ == "__main__":
    main()
