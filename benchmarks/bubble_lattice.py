"""The bubble the lattice holds (docs/method.md §1): per spacing, the volume of the cells that
start the library bubbles' gas (solver.build.GasCells, the cells nearest the centre whose volume
is nearest the sphere's, ties split by rule) against the rule before it (the cells whose centres
lie inside R: GasCells.ball at (R/dx)^2), and the spacing that fits
(service.checks.fitting_spacing); the worst equivalent-radius offset of either rule per band of
R/dx over random spacings; and Keller-Miksis at c = 1480 m/s
(no gravity) started from either rule's volume at the case's pressure, against the bubble as
the case gives it.

    .venv/bin/python benchmarks/bubble_lattice.py > benchmarks/bubble_lattice.txt
"""

from __future__ import annotations

import dataclasses

import numpy as np

import cases
import provenance
from service.checks import BUBBLE_RADIUS_WARN, fitting_spacing
from solver import probes
from solver.build import GasCells, spacing
from solver.tiers import scene_of
from solver.tiers.bubble_ode import solve

SPACINGS = (1.0e-3, 0.98e-3, 0.8e-3, 0.756e-3, 0.6e-3, 0.5e-3)
QUANTITIES = ("t_max", "R_max", "t_min", "R_min", "p_gas")
BANDS = (2, 3, 4, 5, 6, 8, 10, 15, 20)  # R/dx band edges
SAMPLES = 600


def ratios(case) -> tuple[list[float], list[float]]:
    """(GasCells' volume, the centres-inside-R volume) over the sphere's, per bubble, at the case's spacing."""
    cells = [GasCells(case, b, spacing(case)) for b in case.bubbles]
    return ([c.ratio for c in cells], [c.ball((b.radius / c.dx) ** 2)[1] / c.sphere for c, b in zip(cells, case.bubbles)])


def offset(ratio: float) -> float:
    return 100.0 * (ratio ** (1.0 / 3.0) - 1.0)


def cycle(scene, times):
    block, _ = solve(scene, times)
    out = probes.first_cycle(times, block.R[:, 0])
    return out | {"p_gas": float(scene.gas_pressure(out["R_min"])[0])}


def main() -> None:
    print(provenance.line())
    print("volume of the gas's cells / sphere volume per bubble (equivalent radius offset); "
          "in brackets the cells whose centres lie inside R (the rule before)")
    for name in ("bubble-single", "bubble-pair-g1.66", "bubble-pair-g3.01"):
        case = cases.load(name)
        cells = "  ".join(f"{dx * 1e3:g} mm {new[0]:.3f} ({old[0]:.3f})"
                          for dx in SPACINGS for new, old in [ratios(cases.load(name, {"resolution.dx": dx}))])
        dx = case.resolution.dx
        own = [offset(v) for v in ratios(case)[0]]
        fit = fitting_spacing(case, dx)  # (the coarsest below dx)
        print(f"  {name:<18} {cells}; library dx {dx * 1e3:g} mm ("
              + ", ".join(f"{d:+.2f} %" for d in own) + ")"
              + ("" if max(map(abs, own)) <= 100 * BUBBLE_RADIUS_WARN else f", fitting {fit and fit * 1e3:.4g} mm"))

    case = cases.load("bubble-single")
    r0 = case.bubbles[0].radius
    n = np.random.default_rng(3).uniform(BANDS[0], BANDS[-1], SAMPLES)
    worst = {}
    for k in n:
        new, old = ratios(cases.load("bubble-single", {"resolution.dx": r0 / k}))
        band = max(e for e in BANDS if e <= k)
        w = worst.setdefault(band, [0.0, 0.0, 0])
        w[0], w[1], w[2] = max(w[0], abs(offset(new[0]))), max(w[1], abs(offset(old[0]))), w[2] + 1
    print(f"\nbubble-single (R0 = {r0 * 1e3:g} mm), {SAMPLES} random spacings: worst |R_eq / R0 - 1| % per band of R0/dx")
    print("  R0/dx      n  nearest cells   centres inside R")
    for a, b in zip(BANDS, BANDS[1:]):
        w = worst[a]
        print(f"  {a:>2}-{b:<4} {w[2]:>5}   {w[0]:12.2f}   {w[1]:16.2f}")

    base = dataclasses.replace(scene_of(cases.load("bubble-single", {"environment.gravity": False, "model": "ode"})), c=1480.0)
    times = np.arange(0.0, 4.0e-3, 1.0e-6)
    given = cycle(base, times)
    print("\nbubble-single, Keller-Miksis at 1480 m/s from the lattice's volume at the case's pressure, % against the "
          f"bubble as given ({', '.join(QUANTITIES)})")
    for dx in (1.0e-3, 0.8e-3, 0.756e-3, 0.6e-3):
        for label, ratio in zip(("nearest cells", "centres inside R"), ratios(cases.load("bubble-single", {"resolution.dx": dx}))):
            got = cycle(dataclasses.replace(base, radius=np.array([r0 * ratio[0] ** (1 / 3)])), times)
            print(f"  {dx * 1e3:g} mm {label:<17} ({ratio[0]:.3f} x) "
                  + " ".join(f"{100 * (got[q] / given[q] - 1):+6.2f}" for q in QUANTITIES))


if __name__ == "__main__":
    main()
