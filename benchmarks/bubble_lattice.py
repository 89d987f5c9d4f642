"""The bubble the lattice holds (docs/method.md §1): per spacing, the volume of the lattice cells
inside the library bubbles (solver.build.bubble_volume_ratios) and the spacing that fits
(service.checks.fitting_spacing); then, for bubble-single, Keller-Miksis at c = 1480 m/s (no
gravity) started three ways from the lattice's volume, against the bubble as the case gives it:
as built (the case's pressure in the lattice's volume), on the case's adiabat with its gas mass
(p_g0 (V / V_d)^gamma), and at the pressure that gives the case's R_max.

    .venv/bin/python benchmarks/bubble_lattice.py > benchmarks/bubble_lattice.txt
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import brentq

import cases
import provenance
from service.checks import BUBBLE_RADIUS_WARN, fitting_spacing
from solver import probes
from solver.build import bubble_volume_ratios
from solver.tiers import scene_of
from solver.tiers.bubble_ode import solve

SPACINGS = (1.0e-3, 0.98e-3, 0.8e-3, 0.756e-3, 0.6e-3, 0.5e-3)
QUANTITIES = ("t_max", "R_max", "t_min", "R_min", "p_gas")


def cycle(scene, times):
    block, _ = solve(scene, times)
    out = probes.first_cycle(times, block.R[:, 0])
    return out | {"p_gas": float(scene.gas_pressure(out["R_min"])[0])}


def main() -> None:
    print(provenance.line())
    print("lattice volume / sphere volume per bubble (equivalent radius offset), and the spacing that fits")
    for name in ("bubble-single", "bubble-pair-g1.66", "bubble-pair-g3.01"):
        case = cases.load(name)
        cells = "  ".join(f"{dx * 1e3:g} mm {bubble_volume_ratios(case, dx)[0]:.3f} "
                          f"({100 * (bubble_volume_ratios(case, dx)[0] ** (1 / 3) - 1):+.1f} %)" for dx in SPACINGS)
        dx = case.resolution.dx
        own = [v ** (1 / 3) - 1 for v in bubble_volume_ratios(case, dx)]
        fit = fitting_spacing(case, dx)  # (the coarsest below dx)
        print(f"  {name:<18} {cells}; library dx {dx * 1e3:g} mm ("
              + ", ".join(f"{100 * d:+.1f} %" for d in own) + ")"
              + ("" if max(map(abs, own)) <= BUBBLE_RADIUS_WARN else f", fitting {fit and fit * 1e3:.4g} mm"))
    case = cases.load("bubble-single", {"environment.gravity": False, "model": "ode"})
    base = dataclasses.replace(scene_of(case), c=1480.0)
    times = np.arange(0.0, 4.0e-3, 1.0e-6)
    given = cycle(base, times)
    r0, p0, gamma = base.radius[0], base.pressure[0], base.gamma[0]
    print("\nbubble-single, Keller-Miksis at 1480 m/s from the lattice's volume, % against the bubble as given "
          f"({', '.join(QUANTITIES)})")
    for dx in (1.0e-3, 0.8e-3, 0.756e-3, 0.6e-3):
        ratio = bubble_volume_ratios(cases.load("bubble-single"), dx)[0]
        start = dataclasses.replace(base, radius=np.array([r0 * ratio ** (1 / 3)]))

        def at(p):
            return dataclasses.replace(start, pressure=np.array([p]))

        p_rmax = brentq(lambda p: cycle(at(p), times)["R_max"] - given["R_max"], 0.3 * p0, 2.0 * p0, xtol=1e-4 * p0)
        for label, scene in (("as built", start), ("on the adiabat", at(p0 * ratio ** -gamma)),
                             (f"p for R_max ({p_rmax / p0:.3f} p_g0)", at(p_rmax))):
            got = cycle(scene, times)
            print(f"  {dx * 1e3:g} mm ({ratio:.3f} x) {label:<26} "
                  + " ".join(f"{100 * (got[q] / given[q] - 1):+6.2f}" for q in QUANTITIES))


if __name__ == "__main__":
    main()
