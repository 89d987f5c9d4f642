"""The shock case with and without the volume adaptive scheme in the JWL detonation products.

shock-tnt-8.3kg (8.3 kg TNT, pressure at 1 m, paper §2) at the paper's ten particles per charge
radius, with the auto domain (symmetry plane through the charge, walls just far enough for
t_end = 0.8 ms), run twice: VAS on (the default) and off. Printed: peak pressure and its time at
the 1 m gauge, impulse of the gauge history, the largest difference between the two histories,
the particle count of the products at the start and at the end, splits and merges, wall times.
The Zamyshlyaev-Yakovlev peak for reference (docs/references.md): 127 MPa at 1 m.

Usage: .venv/bin/python benchmarks/bubble_vas_shock.py
Writes benchmarks/bubble_vas_shock.txt and benchmarks/bubble_vas_shock.png. Measured on the
project's 2-core machine while other jobs ran (wall times are upper bounds).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import cases
import solver
from solver.sink import MemorySink

HERE = Path(__file__).parent
OVERRIDES = {"domain.size": "auto", "time.t_end": 8.0e-4, "resolution.particles_per_radius": 10,
             "output.gauge_dt": 1.0e-6}


def run(vas: bool):
    case = cases.load("shock-tnt-8.3kg", {**OVERRIDES, "numerics.vas.enabled": vas})
    model = solver.build(case)
    n0 = int((model.parts.bubble >= 0).sum())
    sink = MemorySink()
    t0 = time.perf_counter()
    try:
        solver.run(model, sink)
        status = "successful"
    except solver.SolverError as exc:
        status = f"failed: {exc}"
    wall = time.perf_counter() - t0
    t, p = sink.series("gauges", "pressure")
    tb, count = sink.series("bubbles", "n_particles")
    return {"vas": vas, "t": t, "p": p[:, 0], "tb": tb, "count": count[:, -1], "n0": n0,
            "n1": int((model.parts.bubble >= 0).sum()), "n_fluid0": model.info["n_fluid"], "n_fluid1": model.parts.n,
            "split": model.counters["n_split"], "merge": model.counters["n_merge"], "wall": wall,
            "steps": model.step, "status": status, "dx": model.dx, "t_end": model.t}


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = [run(True), run(False)]
    lines = []
    for r in res:
        p = np.nan_to_num(r["p"], nan=0.0) - 101_325.0
        k = int(np.argmax(p))
        impulse = float(np.trapezoid(np.clip(p, 0.0, None), r["t"]))
        lines.append(f"VAS {'on ' if r['vas'] else 'off'}: dx = {r['dx'] * 100:.3f} cm, reached t = {r['t_end'] * 1e3:.3f} ms "
                     f"in {r['steps']} steps, wall {r['wall']:.0f} s, status {r['status']}")
        lines.append(f"  1 m gauge: peak {p[k] / 1e6:.1f} MPa (over ambient) at {r['t'][k] * 1e3:.4f} ms, "
                     f"impulse (positive phase up to t_end) {impulse:.0f} Pa s")
        lines.append(f"  products particles: {r['n0']} -> {r['n1']} (splits {r['split']}, merges {r['merge']}); "
                     f"all fluid particles {r['n_fluid0']} -> {r['n_fluid1']}")
    on, off = res
    n = min(on["t"].size, off["t"].size)
    if n:
        d = np.nan_to_num(on["p"][:n] - off["p"][:n])
        peak = max(np.nanmax(off["p"][:n]) - 101_325.0, 1.0)
        k = int(np.argmax(np.abs(d)))
        lines.append(f"largest |p_on - p_off| at 1 m: {abs(d[k]) / 1e6:.2f} MPa at {on['t'][k] * 1e3:.4f} ms "
                     f"({100 * abs(d[k]) / peak:.1f} % of the VAS-off peak)")
    text = "\n".join(lines)
    print(text)
    (HERE / "bubble_vas_shock.txt").write_text(text + "\n")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for r in res:
        lab = f"VAS {'on' if r['vas'] else 'off'}"
        a1.plot(r["t"] * 1e3, r["p"] / 1e6, label=lab)
        a2.plot(r["tb"] * 1e3, r["count"], label=lab)
    a1.set_xlabel("t (ms)")
    a1.set_ylabel("pressure at 1 m (MPa)")
    a2.set_xlabel("t (ms)")
    a2.set_ylabel("detonation-product particles")
    a1.legend()
    a2.legend()
    fig.tight_layout()
    fig.savefig(HERE / "bubble_vas_shock.png", dpi=120)


if __name__ == "__main__":
    main()
