"""Cavitation of the SPH water by its local mean (docs/method.md §8): the pressure that the
cut-off adds to a water particle is max(0, p_cav - <p>_i), with <p>_i the Shepard mean of the
law's pressure over the water within 2h, the same lift for the particle's mirrors.

Per particle, p = max(p_law, p_cav) clips the SPH noise below p_cav as well as the tension of
the flow, and the mean of a clipped noise is a spurious pressure: with Tait water at an artificial
c the density noise alone spans more than the ambient pressure. Lifting by the local mean caps
the tension that the water as a continuum carries and leaves the noise about its mean.
"""

import math

import numpy as np
from numba import prange

from solver import threads
from solver.eos import LIQUID
from solver.ghosts import MIRROR, P, V, WALL, X, Z
from solver.kernel import w


@threads.kernel()
def lift(n, ext, ph, kind, ptr, nbr, h, mat, p_cav):
    """max(0, p_cav - <p>_i) of each real water particle of a cavitating material (module
    docstring), 0 for the others."""
    x, z, pe, va = ext[X], ext[Z], ext[P], ext[V]
    out = np.zeros(n)
    r2max = 4.0 * h * h
    w0 = w(0.0, h)
    for i in prange(n):
        pc = p_cav[mat[i]]
        if ph[i] != LIQUID or pc == -math.inf:
            continue
        sw = w0 * va[i]
        sp = pe[i] * sw
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            if kind[j] == WALL or ph[j] != LIQUID:
                continue
            dx = x[i] - x[j]
            dz = z[i] - z[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            wv = w(math.sqrt(r2), h) * va[j]
            sw += wv
            sp += pe[j] * wv
        out[i] = max(0.0, pc - sp / sw)
    return out


def apply(stage, p, mat, p_cav, h) -> None:
    """Add the lift to the real particles' pressure ``p`` and to the extended arrays, real and
    mirror entries alike. Where no particle's pressure lies below its p_cav no mean does, and the
    lift is zero everywhere: it is skipped (a wave in still water stays above p_cav)."""
    if not (p < p_cav[mat]).any():
        return
    up = lift(stage.n, stage.ext, stage.ph, stage.kind, stage.ptr, stage.nbr, h, mat, p_cav)
    p += up
    mirror = stage.kind == MIRROR
    stage.ext[P, : stage.n] += up
    stage.ext[P, mirror] += up[stage.src[mirror]]
