"""Equations of state (docs/method.md §8): p(rho, e), its inverse rho(p, e), and the sound speed.

Every material is a row of the model's material table: a kind (one of the constants below) and
a parameter vector ``par`` (float64, length ``NPAR``). The jitted functions dispatch on the kind,
so one kernel serves water, detonation products and bubble gas alike.

Parameter layouts (index: meaning):

* ``MIE_GRUNEISEN`` (P-4, P-5): 0 rho0, 1 C, 2 S1, 3 S2, 4 S3, 5 gamma0, 6 a, 7 p_cav.
  Constants: rho0 = 1000, C = 1480 m/s, S1 = 2.56, S2 = -1.986, S3 = 0.2268, gamma0 = 0.4934,
  a = 0 -- the water set used with LS-DYNA's *EOS_GRUNEISEN (Steinberg's water, sign of S2 as
  LS-DYNA writes it; docs/method.md §8 warns that S2 = +1.986 makes the denominator vanish near
  mu = 0.42). Checked against the Rice & Walsh water Hugoniot in tests/solver/test_eos.py: it is
  stiffer by +2.8 % at 0.1 GPa, +9.8 % at 1.5 GPa (the worst), +4.9 % at 8.3 GPa, inside the
  10-15 % that docs/references.md allows ("Water shock Hugoniot").
* ``JWL`` (P-6): 0 rho0, 1 A, 2 B, 3 R1, 4 R2, 5 omega. TNT: 1630, 371.2e9, 3.231e9, 4.15, 0.95,
  0.30 (docs/method.md §8; Dobratz & Crawford, LLNL Explosives Handbook).
* ``TAIT`` (P-7): 0 rho0, 1 c0 (artificial sound speed), 2 gamma (7.15), 3 p_b (background),
  7 p_cav.
* Water (both laws) cavitates at p_cav (``CAVITATION``, slot 7): ``pressure`` gives max(p_EOS, p_cav),
  the one-fluid cut-off model (docs/method.md §8), on a value that is a mean already (a cell of the
  1-D tier); -inf keeps the law's tension. The SPH takes p_cav out of the slot and cuts its
  particles' noisy pressures by their local mean instead (solver/cavitation.py).
* ``POLYTROPIC`` (P-8): 0 rho_g0, 1 p_g0, 2 gamma (1.25).

The Grueneisen term is written with E = rho0 e (energy per unit reference volume): the paper's
"(gamma0 + a mu) e" with e per unit mass is dimensionally a pressure only that way (docs/method.md §8).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MIE_GRUNEISEN, JWL, TAIT, POLYTROPIC = 0, 1, 2, 3
LIQUID, BUBBLE_GAS, PRODUCTS = 0, 1, 2  # phase flags (solver/rates.py: phases differ in their grad p)
NPAR = 8
CAVITATION = 7  # the slot of p_cav in a water parameter vector

WATER_MG = np.array([1000.0, 1480.0, 2.56, -1.986, 0.2268, 0.4934, 0.0, -np.inf])
TNT_JWL = np.array([1630.0, 371.2e9, 3.231e9, 4.15, 0.95, 0.30, 0.0, 0.0])
TNT_E0 = 4.29e6  # J/kg, detonation energy per unit mass (E0 = 7.0 GJ/m^3 at 1630 kg/m^3)
TAIT_GAMMA = 7.15


def charge_radius(mass, density: float = TNT_JWL[0]):
    """Radius of a spherical charge, R0 = (3 W / (4 pi rho))^(1/3), at the TNT density of the JWL
    set by default (8.3 kg: 0.1064 m)."""
    return (3.0 * np.asarray(mass, dtype=float) / (4.0 * np.pi * density)) ** (1.0 / 3.0)


@njit(cache=True)
def is_gas(kind: int) -> bool:
    """Detonation products and bubble gas are gas (split and merged by VAS), water is not."""
    return kind == JWL or kind == POLYTROPIC


@njit(cache=True)
def phase_of(kind: int) -> int:
    """Phase flag of a material: LIQUID, BUBBLE_GAS (polytropic) or PRODUCTS (JWL)."""
    if kind == POLYTROPIC:
        return BUBBLE_GAS
    return PRODUCTS if kind == JWL else LIQUID


@njit(cache=True)
def pressure(kind, par, rho, e):
    """p(rho, e): the material's law (``law``), water's cut off at p_cav (module docstring)."""
    p = law(kind, par, rho, e)
    if kind == MIE_GRUNEISEN or kind == TAIT:
        return max(p, par[CAVITATION])
    return p


@njit(cache=True)
def law(kind, par, rho, e):
    """p(rho, e) of P-4/P-5 (Mie-Grueneisen), P-6 (JWL), P-7 (Tait), P-8 (polytropic), water with
    its tension: the liquid that the cut-off of ``pressure`` covers, whose sound speed and inverse
    the cavitated water keeps (docs/method.md §8)."""
    if kind == MIE_GRUNEISEN:
        rho0, c, s1, s2, s3, g0, a = par[0], par[1], par[2], par[3], par[4], par[5], par[6]
        mu = rho / rho0 - 1.0
        energy = (g0 + a * mu) * rho0 * e
        if mu > 0.0:
            num = rho0 * c * c * mu * (1.0 + (1.0 - 0.5 * g0) * mu - 0.5 * a * mu * mu)
            den = 1.0 - (s1 - 1.0) * mu - s2 * mu * mu / (mu + 1.0) - s3 * mu**3 / (mu + 1.0) ** 2
            return num / (den * den) + energy
        return rho0 * c * c * mu + energy
    if kind == JWL:
        rho0, a_, b_, r1, r2, w = par[0], par[1], par[2], par[3], par[4], par[5]
        eta = rho / rho0
        return (
            a_ * (1.0 - w * eta / r1) * math.exp(-r1 / eta)
            + b_ * (1.0 - w * eta / r2) * math.exp(-r2 / eta)
            + w * rho * e
        )
    if kind == TAIT:
        rho0, c0, g, pb = par[0], par[1], par[2], par[3]
        return c0 * c0 * rho0 / g * ((rho / rho0) ** g - 1.0) + pb
    # POLYTROPIC
    return par[1] * (rho / par[0]) ** par[2]


@njit(cache=True)
def _dp_de(kind, par, rho):
    """Partial derivative of p with respect to e at fixed rho (zero for barotropic laws)."""
    if kind == MIE_GRUNEISEN:
        return (par[5] + par[6] * (rho / par[0] - 1.0)) * par[0]
    if kind == JWL:
        return par[5] * rho
    return 0.0


@njit(cache=True)
def _dp_drho(kind, par, rho, e):
    """Partial derivative of p with respect to rho at fixed e (analytic for Tait/polytropic,
    a central difference of relative step 1e-6 for Mie-Grueneisen and JWL)."""
    if kind == TAIT:
        return par[1] * par[1] * (rho / par[0]) ** (par[2] - 1.0)
    if kind == POLYTROPIC:
        return par[2] * par[1] / par[0] * (rho / par[0]) ** (par[2] - 1.0)
    d = 1.0e-6 * rho
    return (law(kind, par, rho + d, e) - law(kind, par, rho - d, e)) / (2.0 * d)


@njit(cache=True)
def isentropic_sound_speed(kind, par, rho, e, p):
    """c^2 = (dp/drho)_e + (p/rho^2)(dp/de)_rho with the law's derivatives and ``p`` the pressure
    that does the work on the particle (docs/method.md §8): the law's own, or for cavitated water
    the cut-off's, whose isentrope keeps the liquid's stiffness where the law's tension term
    would make Mie-Grueneisen's c^2 negative.

    Floored at 1 % of the material's reference sound speed scale so that a particle in deep
    tension never gets an imaginary or zero speed (the time step would then ignore it)."""
    c2 = _dp_drho(kind, par, rho, e) + p / (rho * rho) * _dp_de(kind, par, rho)
    floor = 1.0e-4 * _dp_drho(kind, par, par[0], 0.0)
    if c2 < floor:
        c2 = floor
    return math.sqrt(c2)


@njit(cache=True)
def sound_speed(kind, par, rho, e):
    """Isentropic sound speed at the material's pressure ``pressure`` (water's cut off at p_cav
    where its parameters carry one, the 1-D tier's cells)."""
    return isentropic_sound_speed(kind, par, rho, e, pressure(kind, par, rho, e))


@njit(cache=True)
def density(kind, par, p, e):
    """Inverse of the law, rho(p, e) (needed by walls, split daughters and the initial state).

    Closed form for Tait and polytropic; for Mie-Grueneisen and JWL a Newton iteration on rho,
    safeguarded by bisection inside a bracket where p is monotonic, to a relative tolerance of
    1e-14 (round trip p(rho(p)) to 1e-10, tests/solver/test_eos.py)."""
    if kind == TAIT:
        rho0, c0, g, pb = par[0], par[1], par[2], par[3]
        x = (p - pb) * g / (c0 * c0 * rho0) + 1.0
        if x <= 0.0:
            x = 1.0e-12
        return rho0 * x ** (1.0 / g)
    if kind == POLYTROPIC:
        return par[0] * (max(p, 0.0) / par[1]) ** (1.0 / par[2])
    rho0 = par[0]
    if kind == MIE_GRUNEISEN:
        lo, hi = 0.5 * rho0, 2.2 * rho0
    else:
        lo, hi = 1.0e-6 * rho0, 3.0 * rho0
    f_lo = law(kind, par, lo, e) - p
    f_hi = law(kind, par, hi, e) - p
    if f_lo > 0.0:
        return lo
    if f_hi < 0.0:
        return hi
    x = rho0 if lo < rho0 < hi else 0.5 * (lo + hi)
    for _ in range(200):
        f = law(kind, par, x, e) - p
        if f > 0.0:
            hi = x
        else:
            lo = x
        d = _dp_drho(kind, par, x, e)
        xn = x - f / d if d > 0.0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 1.0e-14 * x:
            return xn
        x = xn
    return x
