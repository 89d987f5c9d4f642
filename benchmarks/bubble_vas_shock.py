"""The shock case with and without the volume adaptive scheme in the JWL detonation products.

shock-tnt-8.3kg (8.3 kg TNT, pressure at 1 m, paper §2) at the paper's ten particles per charge
radius, with the auto domain (symmetry plane through the charge, walls just far enough for
t_end = 0.8 ms), run three times: VAS on (the default), off, and off with particle shifting
(which spreads the expanding products' particles). Printed per run: how far it got (a blow-up
is reported as such), peak pressure and its time at the 1 m gauge, impulse of the gauge history,
the particle count of the products at the start and at the end, splits and merges, the fewest
same-phase neighbours (within 2h) of a products particle at the end, wall times; then the
largest difference of each VAS-off history from the VAS-on one over the times both reached.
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
import provenance
import solver
from solver.sink import MemorySink

HERE = Path(__file__).parent
OVERRIDES = {"domain.size": "auto", "time.t_end": 8.0e-4, "resolution.particles_per_radius": 10,
             "output.gauge_dt": 1.0e-6}


VARIANTS = {"VAS on": {}, "VAS off": {"numerics.vas.enabled": False},
            "VAS off, shifting": {"numerics.vas.enabled": False, "numerics.shifting": True}}


def fewest_neighbours(parts, h: float) -> int:
    """The fewest other products particles within 2h of a products particle (a full lattice at
    h = 1.3 dx has ~20): how far the expansion has thinned the products' kernel sums."""
    g = np.flatnonzero(parts.bubble >= 0)
    r, z = parts.r[g], parts.z[g]
    d2 = (r[:, None] - r[None, :]) ** 2 + (z[:, None] - z[None, :]) ** 2
    return int((d2 < 4.0 * h * h).sum(axis=1).min() - 1) if g.size else 0


def run(label: str):
    case = cases.load("shock-tnt-8.3kg", {**OVERRIDES, **VARIANTS[label]})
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
    return {"label": label, "t": t, "p": p[:, 0], "tb": tb, "count": count[:, -1], "n0": n0,
            "n1": int((model.parts.bubble >= 0).sum()), "n_fluid0": model.info["n_fluid"], "n_fluid1": model.parts.n,
            "split": model.counters["n_split"], "merge": model.counters["n_merge"], "wall": wall,
            "steps": model.step, "status": status, "dx": model.dx, "t_end": model.t,
            "fewest": fewest_neighbours(model.parts, model.h)}


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = [run(label) for label in VARIANTS]
    lines = []
    for r in res:
        p = r["p"] - 101_325.0
        k = int(np.nanargmax(p))
        impulse = float(np.trapezoid(np.clip(np.nan_to_num(p), 0.0, None), r["t"]))
        lines.append(f"{r['label']}: dx = {r['dx'] * 100:.3f} cm, reached t = {r['t_end'] * 1e3:.3f} ms "
                     f"in {r['steps']} steps, wall {r['wall']:.0f} s, status {r['status']}")
        if r["status"] != "successful" and p[k] < 1.0e-3 * np.nanmax(res[0]["p"]):
            lines.append("  1 m gauge: the wave had not reached it when the run stopped")
        else:
            lines.append(f"  1 m gauge: peak {p[k] / 1e6:.1f} MPa (over ambient) at {r['t'][k] * 1e3:.4f} ms"
                         + (f", impulse (positive phase up to t_end) {impulse:.0f} Pa s" if r["status"] == "successful"
                            else " (over the rows it wrote)"))
        lines.append(f"  products particles: {r['n0']} -> {r['n1']} (splits {r['split']}, merges {r['merge']}), "
                     f"fewest products neighbours within 2h at the end {r['fewest']}; "
                     f"all fluid particles {r['n_fluid0']} -> {r['n_fluid1']}")
    on = res[0]
    for off in (r for r in res[1:] if r["status"] == "successful"):
        n = min(on["t"].size, off["t"].size)
        d = np.nan_to_num(on["p"][:n] - off["p"][:n])
        k = int(np.argmax(np.abs(d)))
        peak = np.nanmax(on["p"]) - 101_325.0
        lines.append(f"largest |p_on - p| of '{off['label']}' at 1 m up to {on['t'][n - 1] * 1e3:.3f} ms: "
                     f"{abs(d[k]) / 1e6:.2f} MPa at {on['t'][k] * 1e3:.4f} ms ({100 * abs(d[k]) / peak:.1f} % of the VAS-on peak)")
    text = "\n".join([provenance.line()] + lines)
    print(text)
    (HERE / "bubble_vas_shock.txt").write_text(text + "\n")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for r in res:
        lab = r["label"]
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
