"""Initial state of the library's spark-like bubbles (bubble-single, bubble-pair-g1.66,
bubble-pair-g3.01), chosen with the energy balance of docs/references.md and checked with the
Keller-Miksis solver of the ODE tier.

Target (paper section 3, Li et al. 2019): R_max about 15 mm reached near 1.4 ms at about
atmospheric pressure. Steps: x = R0/R_max = 0.2 (R0 = 5 dx at the SPH spacing dx = R_max/25);
the energy balance gives p_g0/p_inf; Keller-Miksis (which radiates energy and so stops short of
the energy-balance R_max) then fixes R0 so that its R_max is 15 mm; the case files round
R0 and p_g0; the pairs' centre distances are d = gamma R_max with that single-bubble R_max.
Run: .venv/bin/python benchmarks/tiers_bubble_design.py > benchmarks/tiers_bubble_design.txt
"""

import numpy as np

import cases
from solver.tiers import ambient_pressure, bubble_ode, scene_of

X, GAMMA, R_MAX = 0.2, 1.25, 0.015
TIMES = np.linspace(0.0, 3.5e-3, 351)


def first(extrema, kind):
    return next(e for e in extrema if e[2] == kind)


def main():
    import provenance  # benchmarks/ is the script's folder, on the path

    print(provenance.line())
    case = cases.load("bubble-single")
    p_inf = float(ambient_pressure(case, 0.0))
    ratio = bubble_ode.energy_balance_pressure(X, GAMMA)
    print(f"depth {case.environment.depth} m, gravity {case.environment.gravity}: p_inf at the centre = {p_inf:.1f} Pa")
    print(f"energy balance, x = {X}, gamma = {GAMMA}: p_g0/p_inf = {ratio:.4f}, p_g0 = {ratio * p_inf:.4e} Pa")
    trial = bubble_ode.Scene(
        radius=[X * R_MAX], pressure=[ratio * p_inf], gamma=[GAMMA], z=[0.0], p_inf=[p_inf],
        rho=case.water.rho0, c=case.water.c0,
    )
    _, extrema = bubble_ode.solve(trial, TIMES)
    r_max = first(extrema, "max")[3]
    print(f"Keller-Miksis from R0 = {X * R_MAX * 1e3:.3f} mm: R_max = {r_max * 1e3:.4f} mm "
          f"(radiation loses {100 * (1 - (r_max / R_MAX) ** 3):.1f} % of the volume)")
    print(f"R0 for a Keller-Miksis R_max of {R_MAX * 1e3:g} mm: {X * R_MAX * R_MAX / r_max * 1e3:.4f} mm")
    b = case.bubbles[0]
    print(f"\ncase file: R0 = {b.radius * 1e3:g} mm, p_g0 = {b.pressure:.4e} Pa, rho_g0 = {b.density} kg/m^3")
    print(f"{'equation':>17} {'R_max mm':>9} {'t_max ms':>9} {'t_collapse ms':>14} {'R_min mm':>9} {'p_collapse MPa':>15}")
    for equation in bubble_ode.EQUATIONS:
        _, extrema = bubble_ode.solve(scene_of(case, equation), TIMES)
        mx, mn = first(extrema, "max"), first(extrema, "min")
        p_c = b.pressure * (b.radius / mn[3]) ** (3 * b.gamma)
        print(f"{equation:>17} {mx[3] * 1e3:9.4f} {mx[0] * 1e3:9.4f} {mn[0] * 1e3:14.4f} {mn[3] * 1e3:9.4f} {p_c / 1e6:15.4f}")
    _, extrema = bubble_ode.solve(scene_of(case), TIMES)
    r_km = first(extrema, "max")[3]
    for gamma in (1.66, 3.01):
        print(f"pair gamma = {gamma}: d = gamma R_max(KM) = {gamma * r_km * 1e3:.3f} mm")
    print(f"Rayleigh collapse time of an empty bubble of R_max {r_km * 1e3:.3f} mm: "
          f"{bubble_ode.rayleigh_collapse_time(r_km, case.water.rho0, p_inf) * 1e3:.4f} ms")


if __name__ == "__main__":
    main()
