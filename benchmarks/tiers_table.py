"""Speed against accuracy: every model tier on the paper's cases, beside each SPH run available.

For each case the quantity users ask for, its value per tier, its difference from the finest
SPH run (smallest dx) and the wall time:

* shock-tnt-8.3kg, gauge R1m (1 m): peak excess pressure max(p - p_amb) and impulse
  int (p - p_amb) dt over the run [0, t_end], both from the written gauge rows;
* bubble cases, the "total" bubble column: maximum volume and its time, collapse time (first
  minimum of the volume after the maximum) and peak gas pressure at collapse (largest
  pressure_max after the maximum), from the written bubble rows.

Every tier row is computed here (the fast tiers run in well under a second). SPH rows come from
finished store run directories (``results.zarr`` inside, root attribute ``model`` = "sph", a
library case run at least to its t_end) found below the folders given on the command line,
default ``benchmarks/results/``; produce one with
e.g. ``axisph run bubble-pair-g3.01 --out benchmarks/results/bubble-pair-g3.01/dx6e-4``. With no
SPH run for a case, the difference column says n/a.
Run: .venv/bin/python benchmarks/tiers_table.py > benchmarks/tiers_table.txt
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import cases
import store
from solver.sink import MemorySink
from solver.tiers import ambient_pressure, bubble_ode, run_tier
from solver.eos import charge_radius

SHOCK_CASES = ["shock-tnt-8.3kg"]
BUBBLE_CASES = ["bubble-single", "bubble-pair-g1.66", "bubble-pair-g3.01"]
DEFAULT_RESULTS = Path(__file__).parent / "results"


def shock_quantities(case, t, p, gauge="R1m"):
    j = [g.name for g in case.gauges].index(gauge)
    excess = p[:, j] - float(ambient_pressure(case, case.gauges[j].z))
    return {"peak MPa": np.nanmax(excess) / 1e6, "impulse kPa s": np.trapezoid(np.nan_to_num(excess), t) / 1e3}


def bubble_quantities(t, volume, pressure_max):
    V, p = volume[:, -1], pressure_max[:, -1]
    i = int(np.argmax(V))
    after = slice(i, None)
    k = i + int(np.argmin(V[after]))
    return {"V_max cm3": V[i] * 1e6, "t_max ms": t[i] * 1e3, "t_collapse ms": t[k] * 1e3,
            "p_collapse MPa": np.max(p[after]) / 1e6}


def sph_runs(roots: list[Path]) -> dict[str, list[tuple[float, dict, float]]]:
    """case name -> [(dx, quantities, wall time)] of the finished SPH runs below ``roots``."""
    found: dict[str, list] = {}
    for root in roots:
        for results in sorted(root.glob("**/results.zarr")):
            run = store.open_run(results.parent)
            attrs = run.attrs
            if attrs.get("model") != "sph" or attrs.get("status") != "successful":
                continue
            case = cases.load_dict(json.loads(attrs["case"]) if isinstance(attrs["case"], str) else attrs["case"])
            if case.name not in cases.library() or case.time.t_end < cases.load(case.name).time.t_end * (1 - 1e-9):
                print(f"skipped {results.parent}: not a library case run to its t_end")
                continue
            dx = case.resolution.dx or min(
                [charge_radius(c.mass) for c in case.charges] + [b.radius for b in case.bubbles]
            ) / case.resolution.particles_per_radius
            if case.charges:
                g = run.gauges
                q = shock_quantities(case, g["time"].values, g["pressure"].values)
            else:
                b = run.bubbles
                q = bubble_quantities(b["time"].values, b["volume"].values, b["pressure_max"].values)
            found.setdefault(case.name, []).append((dx, q, float(attrs["wall_time"])))
    return found


def tier_rows(name: str) -> list[tuple[str, dict, float]]:
    rows = []
    if name in SHOCK_CASES:
        case = cases.load(name, {"model": "empirical"})
        sink = MemorySink()
        summary = run_tier(case, sink)
        t, p = sink.series("gauges", "pressure")
        rows.append(("empirical (ZY history)", shock_quantities(case, t, p), summary["wall_time"]))
        cole = sink.layout["attrs"]["shock"][0]["cole"]
        rows.append(("Cole fit (attrs) [1]", {"peak MPa": cole["peak_pressure"] / 1e6,
                                              "impulse kPa s": cole["impulse"] / 1e3}, summary["wall_time"]))
        return rows
    case = cases.load(name, {"model": "ode"})
    for equation in bubble_ode.EQUATIONS:
        sink = MemorySink()
        summary = run_tier(case, sink, equation=equation)
        t, V = sink.series("bubbles", "volume")
        _, p = sink.series("bubbles", "pressure_max")
        rows.append((f"ode {equation}", bubble_quantities(t, V, p), summary["wall_time"]))
    return rows


def fmt(value, ref):
    diff = "n/a" if ref is None else f"{100 * (value / ref - 1):+.2f}%"
    return f"{value:15.5g} {diff:>8}"


def table(name: str, sph: list) -> None:
    rows = tier_rows(name)
    sph = sorted(sph, key=lambda r: r[0])
    ref = sph[0][1] if sph else None
    rows += [(f"sph dx = {dx:.3g} m", q, wall) for dx, q, wall in sph]
    keys = list(rows[0][1])
    print(f"\n{name}" + ("" if sph else "  (no SPH run found: differences n/a)"))
    print(f"{'tier':<28}" + "".join(f"{k:>15} {'vs SPH':>8}" for k in keys) + f"{'wall s':>9}")
    for label, q, wall in rows:
        print(f"{label:<28}" + "".join(fmt(q[k], ref[k] if ref else None) for k in keys) + f"{wall:9.3f}")


def main(argv: list[str]) -> None:
    import provenance  # benchmarks/ is the script's folder, on the path

    print(provenance.line())
    roots = [Path(a) for a in argv] or [DEFAULT_RESULTS]
    sph = sph_runs([r for r in roots if r.is_dir()])
    print("Speed against accuracy per tier; 'vs SPH' is the difference from the finest SPH run.")
    repo = Path(__file__).resolve().parent.parent
    shown = [r.resolve().relative_to(repo) if r.resolve().is_relative_to(repo) else r for r in roots]
    print(f"SPH runs searched below: {', '.join(str(r) for r in shown)}")
    for name in SHOCK_CASES + BUBBLE_CASES:
        table(name, sph.get(name, []))
    print("\n[1] Cole's own impulse fit (integrated by Cole to about 5 theta), not cut at t_end; the "
          "tier rows integrate the written rows over [0, t_end].")


if __name__ == "__main__":
    main(sys.argv[1:])
