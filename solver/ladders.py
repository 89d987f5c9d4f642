"""The committed measurements that ``solver.accuracy`` turns into a case's expected errors:
per model, the error band (low, high) in per cent of each quantity at each measured resolution,
with its source, the scene it was measured on and what the resolution counts. Errors are signed
(result minus reference over reference); a band is the range over the measured gauges.

* SPH shock (``LADDERS``): benchmarks/shock_convergence.txt, 8.3 kg TNT on the auto domain, at
  1 m on the equator, the axis and 45 degrees and at 2 m on the equator (9.4 and 18.7 charge
  radii), against the converged 1-D solution of the same equations; for the library's numerics
  alone (RK4 and the predictor-corrector), and with its remap (1-D up to 0.5 m = 4.7 R0, RK4).
  Peak, arrival, decay time theta, impulse over 5 theta.
* 1-D tier: its own peak at 9.4 and 18.7 R0 against the Richardson value of its ladder
  (benchmarks/spherical_reference.txt and shock_convergence.txt's extrapolated peaks).
* Empirical tier: the Zamyshlyaev-Yakovlev peak against the same converged 1-D peak at those
  distances (shock_convergence.txt).
* SPH bubble: benchmarks/bubble_single.txt's sphere-4-tait-sw0.005 rows (bubble-single at dx 1,
  0.8 and 0.756 mm = R0/3.06, R0/3.83 and R0/4.05; at the first two the range over spacings
  within 5 %, whose lattice cells differ: benchmarks/bubble_start_shape.txt; h = 2 dx, far-field
  sphere of 4 R_max, no gravity, Tait water at its artificial sound speed, the library's
  compression-switched viscosity) against
  Keller-Miksis of the same initial state in physical water (c = 1480 m/s; issue 12: the reported
  error is against physical water, which the artificial c costs most of): t(R_max), R_max, the
  first collapse time, R_min; carried to the bubble as the case gives it with the case's own
  lattice volume of the bubble (``solver.accuracy``); the same rows in Mie-Grueneisen water
  (sphere-4-mg-sw0.005, at dx 1, 0.8, 0.756 and 0.6 mm = R0/5.1; at the first two the range
  over three and two lattice starts, bubble_start_shape.txt; one start each at the others).
"""

from __future__ import annotations

from dataclasses import dataclass

SHOCK_SOURCE = "benchmarks/shock_convergence.txt"
SHOCK_SCENE = ("8.3 kg TNT at depth 0 on the auto domain, gauges at 9.4 and 18.7 charge radii, against the "
               "converged 1-D solution of the same equations")
SHOCK_DISTANCES = (9.37, 18.74)  # r/R0 of the measured gauges (1 m, 2 m of 8.3 kg)
# The library case's shock numerics (cases/library/shock-tnt-8.3kg.toml), every one the ladder
# depends on.
SHOCK_NUMERICS = {"numerics.viscosity": "riemann", "numerics.limiter": "van-albada", "numerics.shock_mach": 1.0e-3,
                  "numerics.viscous_heating": True, "numerics.shifting": False, "resolution.h_factor": 1.3,
                  "time.cfl": 0.25}
REMAP_RADIUS = 4.70  # the measured remap radius, 0.5 m of 8.3 kg in charge radii
REMAP_CELLS = 200.0
BUBBLE_RATIO = 44.3  # p_g0/p_inf of bubble-single (4.92 MPa at 1 m depth)
# The library bubble cases' viscosity (cases/library/bubble-single.toml), which the ladder ran with.
BUBBLE_NUMERICS = {"numerics.viscosity": "delta", "numerics.alpha": 0.02, "numerics.alpha_switch": True,
                   "numerics.alpha_min": 0.005}


def _bubble_scene(water: str) -> str:
    """The scene of the SPH bubble ladders, in ``water``."""
    return ("bubble-single (p_g0/p_inf 44, gamma 1.25, gas 10 kg/m^3) without gravity in a far-field sphere of "
            f"4 R_max, h = 2 dx, {water}, the library's viscosity, against Keller-Miksis of the same initial state at "
            "c = 1480 m/s (carried to the case's bubble as given with its own lattice volume: notes)")


@dataclass(frozen=True)
class Ladder:
    """Measured error bands (low, high) in % per quantity at each resolution of one model."""

    source: str
    scene: str
    unit: str  # what the resolution counts
    levels: dict[float, dict[str, tuple[float, float]]]


LADDERS = {
    # shock_convergence.txt, config "riemann": min and max over the gauges eq1, ax1, d45, eq2
    "sph-shock": Ladder(SHOCK_SOURCE + ", config riemann", SHOCK_SCENE, "particles per charge radius", {
        5: {"peak_pressure": (-45.19, -43.87), "arrival_time": (-0.29, 1.04), "decay_time": (44.29, 45.01),
            "impulse": (-11.48, -11.42)},
        10: {"peak_pressure": (-32.05, -30.06), "arrival_time": (0.28, 1.25), "decay_time": (18.47, 19.36),
             "impulse": (-7.42, -7.39)},
        20: {"peak_pressure": (-21.03, -18.89), "arrival_time": (0.47, 1.23), "decay_time": (5.58, 6.48),
             "impulse": (-4.62, -4.61)},
    }),
    # config "riemann-pc" (the predictor-corrector in place of RK4)
    "sph-shock-pc": Ladder(SHOCK_SOURCE + ", config riemann-pc", SHOCK_SCENE, "particles per charge radius", {
        5: {"peak_pressure": (-45.27, -43.98), "arrival_time": (-0.34, 0.94), "decay_time": (44.09, 44.84),
            "impulse": (-11.36, -11.31)},
        10: {"peak_pressure": (-32.11, -30.18), "arrival_time": (0.25, 1.20), "decay_time": (17.86, 18.73),
             "impulse": (-7.36, -7.33)},
        20: {"peak_pressure": (-21.11, -19.00), "arrival_time": (0.46, 1.20), "decay_time": (6.17, 6.99),
             "impulse": (-4.59, -4.58)},
    }),
    # config "riemann-remap" (1-D at 200 cells per radius up to 0.5 m, RK4)
    "sph-shock-remap": Ladder(SHOCK_SOURCE + ", config riemann-remap", SHOCK_SCENE + "; remapped from 1-D at 4.7 R0",
                              "particles per charge radius", {
        5: {"peak_pressure": (-41.19, -36.91), "arrival_time": (-1.49, -0.92), "decay_time": (9.05, 27.18),
            "impulse": (-7.47, -7.43)},
        10: {"peak_pressure": (-28.79, -24.71), "arrival_time": (-0.58, -0.18), "decay_time": (-2.18, 3.33),
             "impulse": (-4.68, -4.65)},
    }),
    # spherical_reference.txt raw peaks at R1m and R2m against the Richardson peaks 132.13 and
    # 50.84 MPa of shock_convergence.txt
    "1d": Ladder("benchmarks/spherical_reference.txt", SHOCK_SCENE.replace("the same equations", "its own ladder"),
                 "cells per charge radius", {
        n: {"peak_pressure": tuple(sorted((100.0 * (a / 132.13 - 1.0), 100.0 * (b / 50.84 - 1.0))))}
        for n, a, b in ((25, 116.761, 44.401), (50, 123.291, 47.040), (100, 127.103, 48.640), (200, 129.328, 49.577),
                        (400, 130.567, 50.114), (800, 131.288, 50.412), (1600, 131.668, 50.580))}),
    # benchmarks/bubble_start_shape.txt's ranges at R0/dx ~ 3.06 and ~ 3.83 (over the lattice cells of
    # spacings within 5 %: bubble_single.txt's sphere-4-tait-sw0.005 and -0.8mm rows among them) and
    # bubble_single.txt's -0.756mm row, the KM c=1480 columns
    "sph-bubble": Ladder("benchmarks/bubble_start_shape.txt (ranges over the start's lattice cells), "
                         "benchmarks/bubble_single.txt (sphere-4-tait-sw0.005-0.756mm)",
                         _bubble_scene("Tait water at its artificial c"),
                         "particles per bubble radius", {
        3.06: {"max_radius_time": (-3.5, -3.1), "max_radius": (-4.2, -4.0), "collapse_time": (-7.1, -1.9),
               "min_radius": (-24.0, 20.1)},
        3.83: {"max_radius_time": (-3.1, -2.8), "max_radius": (-3.5, -3.3), "collapse_time": (-2.3, -1.6),
               "min_radius": (12.3, 16.3)},
        4.05: {"max_radius_time": (-3.0, -3.0), "max_radius": (-3.3, -3.3), "collapse_time": (-1.3, -1.3),
               "min_radius": (11.7, 11.7)},
    }),
    # the same in Mie-Grueneisen water (c = 1480 m/s): bubble_start_shape.txt's ranges at R0/dx 3.06
    # and 3.83 (three and two lattice starts: bubble_single.txt's sphere-4-mg-sw0.005 and -0.8mm rows
    # among them), bubble_single.txt's -0.756mm and -0.6mm rows; at 3.06 R_min down to the
    # sphere-4-mg-sw0.005-cav row (the default cut-off, docs/method.md §8: that collapse scatters)
    "sph-bubble-mg": Ladder("benchmarks/bubble_start_shape.txt (ranges over the start's lattice cells), "
                            "benchmarks/bubble_single.txt (sphere-4-mg-sw0.005-0.756mm, sphere-4-mg-sw0.005-0.6mm, "
                            "sphere-4-mg-sw0.005-cav)",
                            _bubble_scene("Mie-Grueneisen water (c = 1480 m/s)"),
                            "particles per bubble radius", {
        3.06: {"max_radius_time": (-3.0, -2.6), "max_radius": (-3.6, -3.3), "collapse_time": (-13.0, -2.2),
               "min_radius": (-19.4, 13.0)},
        3.83: {"max_radius_time": (-2.2, -2.0), "max_radius": (-2.5, -2.2), "collapse_time": (-1.2, -1.2),
               "min_radius": (5.7, 6.7)},
        4.05: {"max_radius_time": (-2.1, -2.1), "max_radius": (-2.2, -2.2), "collapse_time": (-1.3, -1.3),
               "min_radius": (9.1, 9.1)},
        5.1: {"max_radius_time": (-1.7, -1.7), "max_radius": (-1.5, -1.5), "collapse_time": (-1.0, -1.0),
               "min_radius": (2.4, 2.4)},
    }),
}
# Supponen et al. (J. Fluid Mech. 2016; docs/references.md): a collapse of anisotropy zeta = |grad p| R_max / dp below 1e-3
# keeps its jet inside the bubble; up to 0.1 the jet pierces it near the minimum, above it early.
JET_ZETA = (1.0e-3, 0.1)
# Zamyshlyaev-Yakovlev 127.1 and 53.1 MPa against 132.13 and 50.84 (shock_convergence.txt)
EMPIRICAL = {"peak_pressure": (100.0 * (127.1 / 132.13 - 1.0), 100.0 * (53.1 / 50.84 - 1.0))}
