"""The SPH shock against the 1-D spherical tier on a small scene (issue 11): the peak converges
with resolution, and gauges at one distance in different directions agree.

Scene: a 1 kg TNT charge (R0 = 52.8 mm) of the library case's numerics, gauges at 4 R0 on the
equator, on the axis and at 45 degrees, run until the shock has passed them. Hopkinson scaling
makes it the library case's near field at a fraction of the cost. Reference: the 1-D tier's peak
at that distance, Richardson-extrapolated over its own ladder (it converges at first order from
below, benchmarks/spherical_reference.txt).
"""

import math

import numpy as np
import pytest

import cases
import solver
from solver.eos import charge_radius
from solver.tiers import spherical

MASS = 1.0
R0 = float(charge_radius(MASS))
DISTANCE = 4.0 * R0
T_END = 9.0e-5  # the 1-D arrival at 4 R0 is 0.0655 ms, the peak 0.066 ms, theta 0.039 ms
D45 = DISTANCE / math.sqrt(2.0)
GAUGES = (f'[{{name="eq",r={DISTANCE!r},z=0.0}},{{name="axis",r=0.0,z={DISTANCE!r}}},'
          f'{{name="d45",r={D45!r},z={D45!r}}}]')
SCENE = {"charges.0.mass": MASS, "domain.size": "auto", "time.t_end": T_END, "gauges": GAUGES}


@pytest.fixture(scope="module")
def reference_peak():
    """Richardson extrapolation of the 1-D peak over 50/100/200 cells per radius, with its
    observed order."""
    peaks = []
    for cells in (50, 100, 200):
        case = cases.load("shock-tnt-8.3kg", {**SCENE, "model": "1d", "resolution.particles_per_radius": 100})
        result = spherical.simulate(case, cells_per_radius=cells)
        peaks.append(spherical.shock_scalars(result.t, result.gauge_excess()[:, 0])["peak_pressure"])
    p1, p2, p3 = peaks
    order = math.log2((p2 - p1) / (p3 - p2))
    assert 0.5 < order < 1.5  # first order, as in the committed reference ladder
    return p3 + (p3 - p2) / (2.0**order - 1.0)


def sph_peaks(ppr: float) -> np.ndarray:
    """Peak excess pressure at the three gauges of the SPH at ``ppr`` particles per radius."""
    case = cases.load("shock-tnt-8.3kg", {**SCENE, "resolution.particles_per_radius": ppr})
    model = solver.build(case)
    sink = solver.MemorySink()
    assert solver.run(model, sink)["status"] == "successful"
    _, p = sink.series("gauges", "pressure")
    return np.nanmax(p, axis=0) - model.p_ref


def test_peak_error_falls_with_resolution(reference_peak):
    """4, 8, 16 particles per radius: the error of the peak against the converged 1-D peak falls
    at an observed order >= 0.5 at each doubling (issue 11), and it converges from below (no
    overshoot of the front: the raw maximum of a captured shock is never above the converged
    peak)."""
    errors = [sph_peaks(ppr)[0] / reference_peak - 1.0 for ppr in (4, 8, 16)]
    assert all(e < 0.0 for e in errors), errors
    orders = [math.log2(abs(a) / abs(b)) for a, b in zip(errors, errors[1:])]
    assert min(orders) >= 0.5, (errors, orders)


def test_gauges_at_one_distance_agree_in_every_direction():
    """At 10 particles per radius the peaks on the equator, on the axis and at 45 degrees agree
    within 3 % (issue 11): the axis mirrors and the square lattice give no preferred direction."""
    peaks = sph_peaks(10)
    assert (peaks.max() - peaks.min()) / peaks.mean() < 0.03, peaks
