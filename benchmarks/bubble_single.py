"""bubble-single with the SPH model against Keller-Miksis: two resolutions.

For each run: the equivalent radius R(t) = (3 V / 4 pi)^(1/3) of the bubble volume history (P-12)
against the Keller-Miksis solution of the same initial state (the discrete gas volume of the
built model gives R0; p_g0, gamma, p_inf at the centre, rho0 and the Tait sound speed of the
built water), the relative error of R at common times, R_max and its time where the run gets
there, how far the run got (t reached, or the blow-up message), splits, merges and wall time.

Every run uses the z = 0 plane as a symmetry plane with gravity off (buoyancy moves this 15 mm
bubble ~0.1 mm over the 3 ms cycle), h/dx = 2.0 and VAS on; the walls stand L from the centre
with a pressure-release sponge of 12 mm (0.8 R_max; the library case has L = 0.105 m = 7 R_max).
Runs (dx, L, far field): (1.0 mm, 0.06 m, off), (1.0 mm, 0.06 m, on), (1.0 mm, 0.12 m, on),
(0.8 mm, 0.12 m, on). The domain matters: the inner edge of a plain pressure-release sponge is a
surface held at p_inf, and the incompressible Rayleigh-Plesset equation of a water shell out to
that radius R_d reaches R_max at 1.28 ms for R_d = 50 mm, 1.40 ms for 120 mm and 1.47 ms
unbounded (same R_max): the water inside R_d is the whole inertia. With
``domain.sponge_far_field`` the sponge relaxes towards the monopole far field
p_inf + rho V''(t - r/c) / (4 pi r) instead (solver/step.py, far_field_amplitude), which puts the
missing outer water's inertia back. tests/solver/test_bubble.py's acceptance run is the
(1.0 mm, on) configuration with L = 0.18 m (12 R_max), which is not among these runs.
Usage: .venv/bin/python benchmarks/bubble_single.py [--only 0,2] [--set key.path=value ...]
(--only: a subset of RUNS, by index; --set: extra case overrides for every run, for probes --
with either option the outputs are printed, not written.)
Writes benchmarks/bubble_single.txt (the printed table) and benchmarks/bubble_single.png.
The numbers in the .txt were measured on the project's 2-core machine while other jobs ran, so
wall times are upper bounds; each run gets WALL_BUDGET seconds and is stopped there.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import cases
import solver
from solver.sink import MemorySink
from solver.tiers import scene_of_model
from solver.tiers.bubble_ode import solve

HERE = Path(__file__).parent
T_END = 3.4e-3  # past the Keller-Miksis first collapse (2.86 ms) and into the rebound
WALL_BUDGET = 2400.0  # s of wall time per run; a run still going then is stopped (should_stop)

RUNS = [(1.0e-3, 0.06, False), (1.0e-3, 0.06, True), (1.0e-3, 0.12, True), (0.8e-3, 0.12, True)]


def keller_miksis(model, times):
    """R(t) and extrema of the Keller-Miksis bubble with the built model's discrete initial state
    (call before running it)."""
    scene = scene_of_model(model, "keller-miksis")
    block, extrema = solve(scene, times)
    return block.R[:, 0], extrema, float(scene.radius[0])


def run(dx: float, size: float, far: bool, extra: dict):
    case = cases.load("bubble-single", {
        "resolution.dx": dx, "resolution.h_factor": 2.0, "environment.gravity": False, "time.t_end": T_END,
        "domain.r_max": size, "domain.z_min": 0.0, "domain.z_max": size, "domain.mirror_z": 0.0,
        "domain.walls": ["outer", "top"], "domain.sponge": 0.012, "gauges.0.r": 0.03, "output.gauge_dt": 5.0e-6,
        "domain.sponge_far_field": far,
        "output.snapshot_times": [k * 1.0e-4 for k in range(1, int(T_END / 1.0e-4) + 1)], **extra})
    model = solver.build(case)
    times = np.arange(0.0, T_END + 2.5e-6, 5.0e-6)
    km_all, extrema, r0 = keller_miksis(model, times)
    sink = MemorySink()
    t0 = time.perf_counter()
    status = "successful"
    try:
        out = solver.run(model, sink, should_stop=lambda: time.perf_counter() - t0 > WALL_BUDGET)
        status = out["status"] + (f" ({out['message']}, wall budget {WALL_BUDGET:.0f} s)" if out["message"] else "")
    except solver.SolverError as exc:
        status = f"failed: {exc}"
    wall = time.perf_counter() - t0
    t, vol = sink.series("bubbles", "volume")
    radius = (3.0 * vol[:, -1] / (4.0 * np.pi)) ** (1.0 / 3.0)
    km = np.interp(t, times, km_all)
    areas = np.concatenate([f["area"][f["bubble"] >= 0] for _, f in sink.snapshots] or [np.zeros(0)]) / dx**2
    return {"areas": areas, "band": (case.numerics.vas.alpha_merge, case.numerics.vas.alpha_split),
            "dx": dx, "size": size, "far": far, "tk": times, "km_all": km_all, "t": t, "R": radius, "km": km, "extrema": extrema, "r0": r0, "status": status,
            "wall": wall, "steps": model.step, "n": model.parts.n, "n0": model.info["n_fluid"],
            "split": model.counters["n_split"], "merge": model.counters["n_merge"], "t_reached": model.t}


def report(res) -> list[str]:
    t, R, km = res["t"], res["R"], res["km"]
    km_max = next((e for e in res["extrema"] if e[2] == "max"), None)
    km_min = next((e for e in res["extrema"] if e[2] == "min"), None)
    lines = [f"dx = {res['dx'] * 1e3:.2f} mm (R0 = {res['r0'] / res['dx']:.1f} dx), walls at L = {res['size']:.3f} m: "
             f"far-field sponge {'on' if res['far'] else 'off'}; {res['n0']} particles at start, "
             f"{res['n']} at the end; R0 (discrete) = {res['r0'] * 1e3:.3f} mm"]
    lines.append(f"  reached t = {res['t_reached'] * 1e3:.4f} ms in {res['steps']} steps, wall {res['wall']:.0f} s; "
                 f"splits {res['split']}, merges {res['merge']}")
    lines.append(f"  status: {res['status']}")
    if km_max:
        lines.append(f"  Keller-Miksis: R_max = {km_max[3] * 1e3:.3f} mm at {km_max[0] * 1e3:.3f} ms"
                     + (f", first collapse at {km_min[0] * 1e3:.3f} ms" if km_min else ""))
    if km_max and t.size:
        k = int(np.argmax(R))
        lines.append(f"  SPH: R_max = {R[k] * 1e3:.3f} mm ({100 * (R[k] / km_max[3] - 1):+.1f} %) at "
                     f"{t[k] * 1e3:.3f} ms ({100 * (t[k] / km_max[0] - 1):+.1f} %)")
        after = t > t[k]
        if km_min and after.any() and t[-1] > km_min[0]:
            kc = int(np.argmin(np.where(after, R, np.inf)))
            lines.append(f"  SPH: first collapse R = {R[kc] * 1e3:.3f} mm at {t[kc] * 1e3:.3f} ms "
                         f"({100 * (t[kc] / km_min[0] - 1):+.1f} %; Keller-Miksis R_min {km_min[3] * 1e3:.3f} mm)")
    if t.size:
        err = (R - km) / km
        for tq in (5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 1.4e-3, 2e-3, 2.5e-3, 2.8e-3, 3.2e-3):
            k = int(np.searchsorted(t, tq))
            if k < t.size and abs(t[k] - tq) < 1e-5:
                lines.append(f"    t = {t[k] * 1e3:6.3f} ms: R_SPH = {R[k] * 1e3:7.3f} mm, R_KM = {km[k] * 1e3:7.3f} mm, "
                             f"error {100 * err[k]:+6.1f} %")
        lines.append(f"  max |error of R| over the run {100 * np.max(np.abs(err)):.1f} %")
    a, (lo, hi) = res["areas"], res["band"]
    if a.size:
        edges = np.array([0.0, 0.25, lo, 0.5, 0.75, 1.0, 1.25, 1.5, hi, 2.5, 4.0, np.inf])
        counts, _ = np.histogram(a, edges)
        lines.append(f"  gas particle areas V/dx^2 over {len(a)} particle-snapshots (every 0.1 ms): "
                     f"{100 * np.mean((a >= lo) & (a < hi)):.1f} % inside the VAS band [{lo}, {hi})")
        lines.append("    " + "  ".join(f"[{edges[k]:g},{edges[k + 1]:g}): {counts[k]}" for k in range(len(counts))))
    return lines


def main():
    import argparse

    from service.cli import _overrides

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default=None, help="comma-separated indices into RUNS")
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="case override for every run")
    args = ap.parse_args()
    extra = _overrides(args.set)
    picked = [RUNS[int(k)] for k in args.only.split(",")] if args.only else RUNS
    probe = bool(args.only or extra)
    out = []
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for dx, size, far in picked:
        res = run(dx, size, far, extra)
        out += report(res)
        print("\n".join(report(res)), flush=True)
        line, = ax.plot(res["t"] * 1e3, res["R"] * 1e3,
                        label=f"SPH dx={dx * 1e3:.1f} mm, L={size:.3f} m, far field {'on' if far else 'off'}")
        ax.plot(res["tk"] * 1e3, res["km_all"] * 1e3, "--", color=line.get_color(), lw=0.8)
    if probe:
        return
    ax.plot([], [], "k--", lw=0.8, label="Keller-Miksis, same initial state (dashed)")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("equivalent radius (mm)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "bubble_single.png", dpi=120)
    (HERE / "bubble_single.txt").write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
