"""Particles in water that no wave has reached yet: their rates are zero and pass 2 skips them
(docs/method.md §3, "Quiet particles").

A particle is quiet when it and every particle of its neighbour list (real, mirror and wall) are
at rest and in its own state to within TOL:

    |u_i|, |u_j| <= TOL c_i,   |rho_j - rho_i| <= TOL rho_i,   |p_j - p_i| <= TOL rho_i c_i^2.

A uniform state at rest is a steady solution without gravity, so its rates are zero; pass 2
writes zero for a quiet particle instead of summing ~25 pairs to round-off. Exact equality would
not do: SPH carries every disturbance 2h per right-hand side, at amplitudes that fall
geometrically ahead of the wave but never to exactly zero, so no particle would stay quiet. What
the tolerance drops is a force of at most ~TOL c^2/h per unit mass on a particle until it joins
the wave, i.e. a velocity of TOL c^2 T / h after a time T (1.6e-4 m/s after 1 ms at c = 1480 m/s,
h = 14 mm), far below the solver's discretisation error (tests/solver/test_quiet.py compares
the gauge histories with and without it). Used where a charge's wave runs into still water and
there is no gravity (``Stepper``); in a bubble scene the whole domain moves at once.
"""

import numpy as np
from numba import prange

from solver import threads
from solver.ghosts import C, P, RHO, VX, VZ

TOL = 1.0e-9


@threads.kernel()
def quiet(n, ext, ptr, nbr, tol):
    """Boolean mask of the quiet real particles (module docstring)."""
    vx, vz, d, p, c = ext[VX], ext[VZ], ext[RHO], ext[P], ext[C]
    out = np.zeros(n, np.bool_)
    for i in prange(n):
        du, dd, dp = tol * c[i], tol * d[i], tol * d[i] * c[i] * c[i]
        ok = abs(vx[i]) <= du and abs(vz[i]) <= du
        s = ptr[i]
        while ok and s < ptr[i + 1]:
            j = nbr[s]
            ok = (abs(vx[j]) <= du and abs(vz[j]) <= du and abs(d[j] - d[i]) <= dd and abs(p[j] - p[i]) <= dp)
            s += 1
        out[i] = ok
    return out
