"""Small-amplitude spherical acoustics in an axisymmetric run (docs/method.md §3, §7).

A Gaussian pressure pulse at rest, p'(R, 0) = A exp(-R^2/sigma^2), centred on the axis, radiates
the linear spherical wave p'(R, t) = [(R - ct) p0(R - ct) + (R + ct) p0(R + ct)] / (2R): its peak
falls exactly as 1/R and passes radius R at t = (R - sigma/sqrt 2)/c. A 2-D planar run without the
hoop terms would decay like 1/sqrt(R) instead, so this test is the check of the axisymmetric
terms (docs/method.md §3).
"""
import numpy as np
import pytest

import solver
from solver import eos

# Resolution: the kernel operators are dispersive, so an under-resolved pulse loses peak amplitude
# on top of the 1/R spreading. Measured (delta = alpha = 0, no shifting): R p'_max between 3 and 6
# sigma fell by 19 % at sigma/dx = 6 and 13 % at 8; between 2 and 4 sigma by 2.8 % at
# sigma/dx = 12 (the numerical loss converges to zero with dx). The test runs at sigma/dx = 12.
DX = 0.005
SIGMA = 12 * DX
EPS = 1.0e-4  # density amplitude: linear acoustics (p' ~ 0.2 MPa)
R1, R2 = 2 * SIGMA, 4 * SIGMA


def pulse_model(water_model, extra=None, t_end=(R2 + 0.5 * SIGMA) / 1480.0, gauges=None, size="auto"):
    """Water model with the Gaussian pulse at the origin; by default the auto domain (mirror plane
    z = 0) with gauges on the equator ('eq') and on the axis ('ax') at R1 and R2."""
    gauges = gauges or [
        {"name": f"{where}{k}", "r": R if where == "eq" else 0.0, "z": 0.0 if where == "eq" else R}
        for k, R in enumerate((R1, R2)) for where in ("eq", "ax")
    ]
    over = {"domain.size": size, "resolution.dx": DX, "time.t_end": t_end, "gauges": gauges,
            "output.gauge_dt": 1.0e-6}
    model = water_model({**over, **(extra or {})})
    P = model.parts
    R = np.hypot(P.r, P.z)
    P.y[4] *= 1.0 + EPS * np.exp(-((R / SIGMA) ** 2))
    P.m[:] = 2.0 * np.pi * P.rho * P.r * model.dx**2
    return model


def peak(t, p):
    """Time and value of the maximum of a sampled signal (parabola through the top 3 samples)."""
    i = int(np.nanargmax(p))
    y0, y1, y2 = p[i - 1], p[i], p[i + 1]
    d = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    return t[i] + d * (t[1] - t[0]), y1 - 0.25 * (y0 - y2) * d


@pytest.fixture(scope="module")
def pulse_run(water_model):
    model = pulse_model(water_model)
    sink = solver.MemorySink()
    solver.run(model, sink)
    t, p = sink.series("gauges", "pressure")
    names = [g["name"] for g in sink.layout["gauges"]]
    return model, t, p - model.p_ref, names


def test_spherical_pulse_decays_as_one_over_r(pulse_run):
    """R p'_max is the same at R1 and R2 within 5 % (issue #2), along the equator and along the
    axis (where the mirrors carry the solution); and it matches the analytic peak
    A sigma e^(-1/2) / (2 sqrt 2 R) within the same 5 %."""
    model, t, p, names = pulse_run
    c = eos.sound_speed(model.mat_kind[0], model.mat_par[0], float(np.median(model.parts.rho)), 0.0)
    amp = float(np.median(model.parts.rho)) * c * c * EPS
    for where in ("eq", "ax"):
        _, p1 = peak(t, p[:, names.index(f"{where}0")])
        _, p2 = peak(t, p[:, names.index(f"{where}1")])
        assert (p2 * R2) / (p1 * R1) == pytest.approx(1.0, abs=0.05), where
        assert p1 == pytest.approx(amp * SIGMA * np.exp(-0.5) / (2 * np.sqrt(2) * R1), rel=0.05), where


def test_spherical_pulse_travels_at_the_sound_speed(pulse_run):
    """The peak takes (R2 - R1)/c from R1 to R2 within 2 %, c the Mie-Grueneisen sound speed of the
    ambient water."""
    model, t, p, names = pulse_run
    c = eos.sound_speed(model.mat_kind[0], model.mat_par[0], float(np.median(model.parts.rho)), 0.0)
    for where in ("eq", "ax"):
        t1, _ = peak(t, p[:, names.index(f"{where}0")])
        t2, _ = peak(t, p[:, names.index(f"{where}1")])
        assert (t2 - t1) == pytest.approx((R2 - R1) / c, rel=0.02), where
