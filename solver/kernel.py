"""Wendland C2 kernel in 2-D (docs/method.md §2): support 2h,

    W(q) = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1),   q = |x_ij|/h in [0, 2],

and its gradient grad_i W_ij = F(|x_ij|) (x_i - x_j) with
F = 7/(4 pi h^2) * (-5/h^2) (1 - q/2)^3 (from dW/dq = -5 q (1 - q/2)^3 times the prefactor).
"""

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def w(r, h):
    """Kernel value W(|x_ij|) (docs/method.md §2)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return 7.0 / (4.0 * math.pi * h * h) * t * t * t * t * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def f(r, h):
    """Gradient factor F with grad_i W_ij = F (x_i - x_j); F <= 0 (docs/method.md §2)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return -35.0 / (4.0 * math.pi * h * h * h * h) * t * t * t


def lattice_renormalisation(h_over_dx: float) -> float:
    """Diagonal of L on a full square lattice: 1 / (-sum_j x_j dW_ij/dx_j V_j), the inverse of the
    lattice first moment (1.027 at h/dx = 1.3: the kernel's quadrature error, docs/method.md §2). Wall
    particles take this L, the value of the fluid particles they stand in for."""
    k = np.arange(-4, 5) * 1.0
    x, z = (a.ravel() for a in np.meshgrid(k, k))
    moment = sum(-xi * xi * f(math.hypot(xi, zi), h_over_dx) for xi, zi in zip(x, z))
    return 1.0 / moment
