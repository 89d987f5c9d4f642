"""The speed-accuracy trade in one place: docs/validation.md and its figure, from the committed runs.

    python benchmarks/validate.py   # rewrite docs/validation.md, validation_shock.png, validation_bubble.png

Shock (8.3 kg TNT, auto domain, gauges at 1 m and 2 m on the equator): every model that answers
the scene, each against the converged 1-D solution of the same equations (the reference of
benchmarks/shock_convergence.py: the Richardson-extrapolated 1-D peak, the 1-D run at 1600 cells
per radius for arrival, theta and impulse):

* the empirical tier (Zamyshlyaev-Yakovlev and Cole fits; a physical reference of its own, so its
  error here is the fit's distance from this model's water and explosive, not a numerical error);
* the 1-D tier at each rung of its ladder (benchmarks/data/shock_convergence/oned-*.npz);
* the SPH for every configuration and resolution in benchmarks/data/shock_convergence/.

Each row gives the errors, the particle count, the time steps and the wall time with the commit,
date, machine and threads it ran with (wall times of runs made while other jobs shared the machine
are upper bounds; particle-steps are the machine-independent cost). The figure plots |error|
against wall time per configuration with the Pareto front (the rows no other row beats in both)
marked; the report lists that front. Runs are added with ``shock_convergence.py run``; this script
never runs the SPH itself. Bubbles: benchmarks/validate_bubble.py (the runs of ``bubble_single.py run``).
What the scene-driven assembly saves: benchmarks/assembly_savings.py (its committed .txt and paper_domain.txt).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

import assembly_savings
import pareto
import shock_convergence as sc
import validate_bubble as vb
from pareto import pct
from solver.tiers import empirical

HERE = Path(__file__).parent
DOCS = HERE.parent / "docs"
MASS = 8.3
GAUGES = {"eq1": 1.0, "eq2": 2.0}  # the equator gauges of shock_convergence.GAUGES
QUANTITIES = ("peak", "arrival", "theta", "impulse")



def empirical_rows(ref: dict, peaks: dict) -> list[dict]:
    """The two fits at each gauge, timed (a call is the tier's whole cost)."""
    rows = []
    for name, fit in (("Zamyshlyaev–Yakovlev", lambda R: empirical.zamyshlyaev_yakovlev(MASS, R, 1000.0 * 1480.0)),
                      ("Cole", lambda R: empirical.cole(MASS, R))):
        err, t0 = {}, time.perf_counter()
        for g, R in GAUGES.items():
            k = _column(g)
            f = fit(R)
            rs = ref["scalars"][k]
            err[g] = {"undershoot": math.nan, "peak": f["peak_pressure"] / peaks[g] - 1.0,
                      "arrival": empirical.arrival_time(MASS, R) / rs[1] - 1.0,
                      "theta": f["decay_time"] / rs[2] - 1.0,
                      "impulse": f["impulse"] / rs[3] - 1.0 if np.isfinite(rs[3]) else math.nan}
        rows.append({"model": f"empirical, {name}", "config": "empirical", "n": 0, "steps": 0,
                     "wall": time.perf_counter() - t0, "err": err, "ran": "this report's run"})
    return rows


def _column(gauge: str) -> int:
    return [g[0] for g in sc.GAUGES].index(gauge)


def oned_rows(ladder: list[dict], ref: dict, peaks: dict) -> list[dict]:
    """The 1-D tier's ladder: errors of its scalars (its histories are not stored)."""
    rows = []
    for r in ladder:
        err = {}
        for g in GAUGES:
            k = _column(g)
            s, rs = r["scalars"][k], ref["scalars"][k]
            err[g] = {"undershoot": math.nan, "peak": s[0] / peaks[g] - 1.0, "arrival": s[1] / rs[1] - 1.0, "theta": s[2] / rs[2] - 1.0,
                      "impulse": s[3] / rs[3] - 1.0 if np.isfinite(rs[3]) else math.nan}
        rows.append({"model": f"1-D tier, {int(r['cells'])} cells/R0", "config": "1-D", "n": int(r["cells"]), "steps": 0,
                     "wall": float(r["wall"]), "err": err, "ran": f"{r['commit']}, {r['date']}, {r['threads']} thread(s)"})
    return rows


def sph_rows(ref: dict, peaks: dict) -> list[dict]:
    """Every SPH run that reached shock_convergence.T_END (a shorter one is a probe)."""
    rows = []
    for r in sc.load("[!o]*.npz"):
        if r["t"][-1] < sc.T_END * (1.0 - 1e-9):
            continue
        err = {g: sc.errors(r, ref, peaks[g], _column(g)) for g in GAUGES}
        rows.append({"model": f"SPH {r['config']}, {float(r['ppr']):g}/R0", "config": f"SPH {r['config']}",
                     "ppr": float(r["ppr"]), "n": int(r["n"]), "steps": int(r["steps"]), "wall": float(r["wall"]),
                     "err": err, "ran": f"{r['commit'] or 'a copy of main'}, {r['date']}, {r['threads']} thread(s)"})
    return sorted(rows, key=lambda r: (r["config"], r["ppr"]))


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    panels = (("eq1", "peak"), ("eq1", "impulse"), ("eq2", "peak"))
    configs = sorted({r["config"] for r in rows})
    markers = dict(zip(configs, "os^vD<>ph*XP"))
    for ax, (g, q) in zip(axes, panels):
        for c in configs:
            pts = [r for r in rows if r["config"] == c and np.isfinite(r["err"][g][q])]
            xy = [pareto.point(r, g, q) for r in pts]
            ax.loglog([x for x, _ in xy], [y for _, y in xy], markers[c], ls="-" if c.startswith("SPH") else "none",
                      lw=0.6, label=c)
        pareto.draw_front(ax, rows, g, q, f"|{q} error| at {GAUGES[g]:g} m")
    pareto.save(fig, axes, "% against the converged 1-D solution", path, 0.85)


def markdown(rows: list[dict], ladder: list[dict], peaks: dict, bubbles: list[dict]) -> str:
    L = ["# Validation: what each model costs and how far it is from the converged answer", "",
         "Generated by `python benchmarks/validate.py` from the committed runs (module docstring there); "
         "do not edit by hand.", "",
         "## Shock: 8.3 kg TNT, gauges at 1 m and 2 m", "",
         f"Reference: the converged 1-D solution of the same equations (JWL products, Mie–Grüneisen water): "
         f"peak {peaks['eq1'] / 1e6:.1f} MPa at 1 m and {peaks['eq2'] / 1e6:.1f} MPa at 2 m (Richardson over "
         f"{', '.join(str(int(r['cells'])) for r in ladder)} cells per radius), arrival, θ and impulse of the run at "
         "1600 cells per radius. Errors in %; impulse over 5 θ of the reference from the model's own arrival "
         "(not available at 2 m within the SPH runs' t_end); undershoot: the deepest dip below the 1-D history after "
         "the peak, in % of the peak (ringing). The empirical fits are physical references of "
         "their own: their row is the fit's distance from this model, not a numerical error.", "",
         "![error against wall time](validation_shock.png)", "",
         "| model | particles | steps | wall s | peak 1 m | arrival 1 m | θ 1 m | impulse 1 m | undershoot 1 m | peak 2 m "
         "| arrival 2 m | undershoot 2 m | ran at |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        e1, e2 = r["err"]["eq1"], r["err"]["eq2"]
        L.append(f"| {r['model']} | {r['n'] if r['config'].startswith('SPH') else ''} | {r['steps'] or ''} | "
                 f"{r['wall']:.3g} | {pct(e1['peak'])} | {pct(e1['arrival'])} | {pct(e1['theta'])} | "
                 f"{pct(e1['impulse'])} | {pct(e1['undershoot'])} | {pct(e2['peak'])} | {pct(e2['arrival'])} | "
                 f"{pct(e2['undershoot'])} | {r['ran']} |")
    L += ["", "Pareto fronts (wall time against |error|; a model off the front is beaten by one on it in both):", ""]
    for g, q in (("eq1", "peak"), ("eq1", "impulse"), ("eq1", "arrival"), ("eq2", "peak")):
        L.append(f"* {q} at {GAUGES[g]:g} m: " + " → ".join(
            f"{r['model']} ({r['wall']:.3g} s, {pct(r['err'][g][q])} %)" for r in pareto.front(rows, g, q)))
    L += ["", "Observed order of the SPH errors at 1 m between successive doublings (log2 of the error ratio):", ""]
    for c in sorted({r["config"] for r in rows if r["config"].startswith("SPH")}):
        rs = [r for r in rows if r["config"] == c]
        for a, b in zip(rs, rs[1:]):
            if b["ppr"] == 2.0 * a["ppr"]:
                orders = ", ".join(f"{q} {math.log2(abs(a['err']['eq1'][q]) / abs(b['err']['eq1'][q])):.2f}"
                                   for q in QUANTITIES if a["err"]["eq1"][q] and b["err"]["eq1"][q])
                L.append(f"* {c} {a['ppr']:g} → {b['ppr']:g}: {orders}")
    L += ["", *vb.markdown(bubbles), *assembly_savings.markdown()]
    return "\n".join(L)


def main() -> None:
    ladder = sorted(sc.load("oned-*.npz"), key=lambda r: int(r["cells"]))
    ref = sc.finest()
    peaks = {g: sc.ref_peak(ladder, _column(g))[0] for g in GAUGES}
    rows = empirical_rows(ref, peaks) + oned_rows(ladder, ref, peaks) + sph_rows(ref, peaks)
    figure(rows, DOCS / "validation_shock.png")
    bubbles = vb.ode_rows() + vb.sph_rows()
    vb.figure(bubbles, DOCS / "validation_bubble.png")
    (DOCS / "validation.md").write_text(markdown(rows, ladder, peaks, bubbles))


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(HERE.parent))
    main()
