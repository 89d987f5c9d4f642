"""Empirical fits for TNT in free water: shock wave (Zamyshlyaev-Yakovlev, Cole) and bubble.

Pure numpy formulas, SI units throughout (kg, m, s, Pa). Every fit is quoted in
``docs/references.md`` ("Shock wave (free field, TNT)" and "Bubble (TNT, free field)");
W is the TNT mass, R the stand-off from the charge centre, R0 the charge radius.
"""

from __future__ import annotations

import math

import numpy as np

from solver.eos import charge_radius


# Ranges in R/R0 of the fits (docs/references.md).
ZY_NEAR = (6.0, 12.0)
ZY_FAR = (12.0, 240.0)
COLE_MIN = 10.0

# The Zamyshlyaev-Yakovlev history p = Pm exp(-t/theta) (t <= theta), 0.368 Pm theta / t
# (theta < t <= 5 theta). Integrals of that history, used for its impulse and energy flux:
# int_0^5theta p dt = Pm theta [1 - e^-1 + 0.368 ln 5],
# int_0^5theta p^2 dt = Pm^2 theta [(1 - e^-2)/2 + 0.368^2 (1 - 1/5)].
ZY_TAIL = 0.368
ZY_END = 5.0
_ZY_IMPULSE = 1.0 - np.exp(-1.0) + ZY_TAIL * np.log(ZY_END)
_ZY_ENERGY = 0.5 * (1.0 - np.exp(-2.0)) + ZY_TAIL**2 * (1.0 - 1.0 / ZY_END)


def zy_peak(mass: float, distance):
    """Zamyshlyaev-Yakovlev peak pressure (Pa) at stand-off(s) ``distance`` (docs/references.md):
    44.1 (W^(1/3)/R)^1.5 MPa for R/R0 <= 12, 52.4 (W^(1/3)/R)^1.13 MPa beyond."""
    scaled = np.cbrt(mass) / np.asarray(distance, dtype=float)
    near = np.asarray(distance) / charge_radius(mass) <= ZY_NEAR[1]
    return np.where(near, 44.1e6 * scaled**1.5, 52.4e6 * scaled**1.13)


def zamyshlyaev_yakovlev(mass: float, distance: float, rho_c: float) -> dict:
    """Zamyshlyaev & Yakovlev (1973) shock parameters (docs/references.md): peak Pm (``zy_peak``),
    theta = 0.084 W^(1/3) (W^(1/3)/R)^(-0.23) ms. Impulse and energy flux are the integrals of
    the fit's own history up to 5 theta (``zy_history``): I = int p dt, E = int p^2 dt / (rho c),
    with ``rho_c`` the acoustic impedance of water (kg/m^2/s). Outside 6 <= R/R0 <= 240 the
    nearer range is extrapolated; ``fit_warnings`` says so."""
    w3 = np.cbrt(mass)
    near = distance / charge_radius(mass) <= ZY_NEAR[1]
    peak = float(zy_peak(mass, distance))
    theta = 0.084e-3 * w3 * (w3 / distance) ** -0.23
    return {
        "peak_pressure": peak,
        "decay_time": float(theta),
        "impulse": float(peak * theta * _ZY_IMPULSE),
        "energy_flux": float(peak**2 * theta * _ZY_ENERGY / rho_c),
        "range": "near (6-12 R0)" if near else "far (12-240 R0)",
    }


def rice_walsh_speed(pressure, rho0: float = 1000.0):
    """Shock speed in water for a shock pressure p (Pa): the Rice & Walsh (1957) Hugoniot of
    docs/references.md, U_s = 1483 + 25306 log10(1 + u_p/5190) m/s with p = rho0 U_s u_p, solved for
    u_p by Newton's method: p(u_p) is increasing and convex and the start u_p = p/(rho0 1483) lies
    above the root, so the iterates decrease monotonically to it (30 reach round-off)."""
    p = np.asarray(pressure, dtype=float)
    u = p / (rho0 * 1483.0)
    for _ in range(30):
        f = rho0 * _rice_walsh(u) * u - p
        df = rho0 * (_rice_walsh(u) + u * 25306.0 / (np.log(10.0) * (5190.0 + u)))
        u = u - f / df
    return _rice_walsh(u)


def _rice_walsh(u):
    return 1483.0 + 25306.0 * np.log10(1.0 + u / 5190.0)


def arrival_time(mass: float, distance: float, rho0: float = 1000.0) -> float:
    """Arrival time of the shock front at ``distance``: it leaves the charge surface at t = 0 and
    runs at the Rice-Walsh shock speed of the local Zamyshlyaev-Yakovlev peak,
    t_a = int_R0^R dr / U_s(Pm(r)) (Gauss-Legendre, 48 nodes in ln r). Below 6 R0 the fit is
    extrapolated (that stretch is uncertain); in the far field U_s tends to 1483 m/s. For 8.3 kg
    at 1 m: 0.462 ms, against 0.604 ms for the acoustic (R - R0)/1480."""
    R0 = charge_radius(mass)
    x, w = np.polynomial.legendre.leggauss(48)
    a, b = np.log(R0), np.log(distance)
    r = np.exp(0.5 * (b - a) * x + 0.5 * (b + a))
    return float(0.5 * (b - a) * np.sum(w * r / rice_walsh_speed(zy_peak(mass, r), rho0)))


def front_radius(mass: float, t: float, rho0: float = 1000.0) -> float:
    """Distance from the charge centre that the shock front of ``arrival_time`` reaches at time t
    (its inverse, by bisection in ln R; the charge radius at t <= 0)."""
    lo = charge_radius(mass)
    if t <= 0.0:
        return lo
    hi = 2.0 * lo
    while arrival_time(mass, hi, rho0) < t:
        hi *= 2.0
    for _ in range(50):
        mid = math.sqrt(lo * hi)
        if arrival_time(mass, mid, rho0) < t:
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi)


def cole(mass: float, distance: float) -> dict:
    """Cole (1948), SI form (docs/references.md): Pm = 52.16 (W^(1/3)/R)^1.13 MPa,
    theta = 0.0925 W^(1/3) (W^(1/3)/R)^(-0.22) ms, I = 5760 W^(1/3) (W^(1/3)/R)^0.89 Pa s,
    E = 84.4 W^(1/3) (W^(1/3)/R)^2.05 kJ/m^2; valid beyond about 10 R0."""
    w3 = np.cbrt(mass)
    scaled = w3 / distance
    return {
        "peak_pressure": float(52.16e6 * scaled**1.13),
        "decay_time": float(0.0925e-3 * w3 * scaled**-0.22),
        "impulse": float(5760.0 * w3 * scaled**0.89),
        "energy_flux": float(84.4e3 * w3 * scaled**2.05),
    }


def zy_history(t: np.ndarray, peak: float, theta: float) -> np.ndarray:
    """Excess pressure of the Zamyshlyaev-Yakovlev history at times ``t`` after the shock's
    arrival (docs/references.md): Pm exp(-t/theta) for 0 <= t <= theta, 0.368 Pm theta/t for
    theta < t <= 5 theta. The fit says nothing before arrival or after 5 theta; both are 0 here
    (the pressure is back to ambient), a jump of 0.368/5 = 7 % of Pm at 5 theta."""
    t = np.asarray(t, dtype=float)
    out = np.zeros_like(t)
    head = (t >= 0.0) & (t <= theta)
    tail = (t > theta) & (t <= ZY_END * theta)
    out[head] = peak * np.exp(-t[head] / theta)
    out[tail] = ZY_TAIL * peak * theta / t[tail]
    return out


def fit_warnings(mass: float, distance: float) -> list[str]:
    """Where a stand-off lies outside a shock fit's range (docs/references.md): Zamyshlyaev-Yakovlev
    6 <= R/R0 <= 240, Cole R/R0 >= 10."""
    ratio = distance / charge_radius(mass)
    out = []
    if ratio < ZY_NEAR[0] or ratio > ZY_FAR[1]:
        out.append(
            f"R/R0 = {ratio:.3g} lies outside the Zamyshlyaev-Yakovlev range "
            f"{ZY_NEAR[0]:g} <= R/R0 <= {ZY_FAR[1]:g}; the fit is extrapolated"
        )
    if ratio < COLE_MIN:
        out.append(f"R/R0 = {ratio:.3g} lies below the Cole fit's range R/R0 >= {COLE_MIN:g}")
    return out


def bubble_period(mass: float, depth: float) -> float:
    """First bubble period of a TNT charge at depth H (Cole/Willis, docs/references.md):
    T = 2.11 W^(1/3) / (H + 10.1)^(5/6) s."""
    return 2.11 * np.cbrt(mass) / (depth + 10.1) ** (5.0 / 6.0)


def bubble_max_radius(mass: float, depth: float) -> float:
    """Maximum bubble radius of a TNT charge at depth H (Cole/Willis, docs/references.md):
    R_max = 3.38 W^(1/3) / (H + 10.1)^(1/3) m."""
    return 3.38 * np.cbrt(mass) / (depth + 10.1) ** (1.0 / 3.0)
