"""The node solver of the 1-D Lagrangian scheme (solver/tiers/lagrangian1d.py): (u*, p*) at a node
from the states on its two sides.

The two-shock approximation of Dukowicz (J. Comput. Phys. 61, 1985, 119-137). On each side a
linear shock-velocity law U_s - u = a + s |u* - u| gives the shock impedance
W = rho (a + s |u* - u|) and p* = p_L - W_L (u* - u_L) = p_R + W_R (u* - u_R); rarefactions are
taken as rarefaction shocks with the same W, exact in the acoustic limit W = rho c. The
resulting equation is piecewise quadratic and decreasing in u*; it is solved exactly
(``riemann``). a = c, the local isentropic sound speed (the weak-wave limit); s: for
Mie-Grueneisen water S1 of its parameters (the slope of its U_s-u_p Hugoniot, eos.WATER_MG), for
JWL products and any gas the strong-shock limit of the ideal-gas Hugoniot, (gamma + 1)/2, with
the local gamma = rho c^2 / p (the gas value of Dukowicz 1985). Either slope only sets the
solver's dissipation at a strong jump; the weak-shock slope of a gas would be half that.
"""

from __future__ import annotations

import math

from numba import njit

from solver import eos

GAMMA_MAX = 10.0  # cap of the local gamma = rho c^2 / p of a gas (a JWL state near p = 0)


@njit(cache=True)
def shock_slope(kind, par, rho, c, p):
    """s of the shock-velocity law U_s - u = c + s |du| (module docstring): S1 for
    Mie-Grueneisen, (gamma + 1)/2 with gamma = rho c^2 / p (at most GAMMA_MAX) otherwise."""
    if kind == eos.MIE_GRUNEISEN:
        return par[2]
    gamma = GAMMA_MAX if p <= rho * c * c / GAMMA_MAX else rho * c * c / p
    return 0.5 * (gamma + 1.0)


@njit(cache=True)
def wave_pressure(u, u0, p0, z, q, side):
    """Pressure on one side's wave curve: p0 - side (z + q |u - u0|)(u - u0), side = +1 left,
    -1 right; z = rho a, q = rho s."""
    d = u - u0
    return p0 - side * (z + q * abs(d)) * d


@njit(cache=True)
def riemann(uL, pL, zL, qL, uR, pR, zR, qR):
    """(u*, p*) of the two-shock approximation (module docstring) for left/right velocity u,
    pressure p and impedance coefficients z = rho a, q = rho s.

    f(u) = P_L(u) - P_R(u) is continuous, decreasing and quadratic between the kinks at u_L and
    u_R. The interval that holds its root is found from the signs of f there; on it
    f(u0 + x) = f0 + f1 x + f2 x^2 with f1 = -(zL + zR + 2 qL |u0 - uL| + 2 qR |u0 - uR|) < 0, and
    the root is x = 2 f0 / (-f1 + sqrt(f1^2 - 4 f0 f2)) (the form without cancellation, which
    tends to the acoustic -f0/f1). p* is the mean of the two wave curves there (equal up to
    round-off); identical states give u* = u, p* = p exactly."""
    lo, hi = min(uL, uR), max(uL, uR)
    u0 = lo
    f0 = wave_pressure(lo, uL, pL, zL, qL, 1.0) - wave_pressure(lo, uR, pR, zR, qR, -1.0)
    if f0 <= 0.0:
        sL, sR = -1.0, -1.0  # root below both: u* - u_L < 0, u* - u_R < 0
    else:
        fh = wave_pressure(hi, uL, pL, zL, qL, 1.0) - wave_pressure(hi, uR, pR, zR, qR, -1.0)
        if fh >= 0.0:
            u0, f0 = hi, fh
            sL, sR = 1.0, 1.0
        elif uL <= uR:
            sL, sR = 1.0, -1.0
        else:
            sL, sR = -1.0, 1.0
    f1 = -(zL + zR + 2.0 * qL * abs(u0 - uL) + 2.0 * qR * abs(u0 - uR))
    f2 = -(sL * qL + sR * qR)
    disc = f1 * f1 - 4.0 * f0 * f2
    x = 2.0 * f0 / (-f1 + math.sqrt(max(disc, 0.0)))
    u = u0 + x
    p = 0.5 * (wave_pressure(u, uL, pL, zL, qL, 1.0) + wave_pressure(u, uR, pR, zR, qR, -1.0))
    return u, p
