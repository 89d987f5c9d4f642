"""Cavitation of the SPH water by its local mean (docs/method.md §8): the pressure that the
cut-off adds to a water particle is max(0, p_cav - <p>_i), with <p>_i the Shepard mean of the
law's pressure over the water within 2h, the same lift for the particle's mirrors.

Per particle, p = max(p_law, p_cav) clips the SPH noise below p_cav as well as the tension of
the flow, and the mean of a clipped noise is a spurious pressure: with Tait water at an artificial
c the density noise alone spans more than the ambient pressure. Lifting by the local mean caps
the tension that the water as a continuum carries and leaves the noise about its mean. A lifted
particle's sound speed is that of its lifted pressure (``stiffen``).
"""

import math

import numpy as np
from numba import njit, prange

from solver import threads
from solver.eos import LIQUID, isentropic_sound_speed
from solver.ghosts import C, MIRROR, P, V, WALL, X, Z
from solver.kernel import w


@threads.kernel()
def lift(n, ext, ph, kind, ptr, nbr, h, mat, p_cav):
    """max(0, p_cav - <p>_i) of each real water particle of a cavitating material (module
    docstring), 0 for the others. A mean lies below p_cav only if some water particle in its
    support does: a particle with none below the largest p_cav in its neighbour list is 0 without
    the kernel sums."""
    x, z, pe, va = ext[X], ext[Z], ext[P], ext[V]
    out = np.zeros(n)
    r2max = 4.0 * h * h
    w0 = w(0.0, h)
    pc_hi = -math.inf
    for k in range(p_cav.shape[0]):
        pc_hi = max(pc_hi, p_cav[k])
    for i in prange(n):
        pc = p_cav[mat[i]]
        if ph[i] != LIQUID or pc == -math.inf:
            continue
        tense = pe[i] < pc_hi
        for s in range(ptr[i], ptr[i + 1]):
            if tense:
                break
            j = nbr[s]
            tense = pe[j] < pc_hi and kind[j] != WALL and ph[j] == LIQUID
        if not tense:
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


@njit(cache=True)
def stiffen(up, p, rho, e, mat, kinds, pars, c):
    """c_i of each lifted water particle on the isentrope of its lifted pressure,
    eos.isentropic_sound_speed(rho_i, e_i, p_i) (docs/method.md §8): its liquid's stiffness, not
    the law's at its tension. Serial: an O(n) pass beside the lift's neighbour sums."""
    for i in range(up.shape[0]):
        if up[i] > 0.0:
            c[i] = isentropic_sound_speed(kinds[mat[i]], pars[mat[i]], rho[i], e[i], p[i])


def apply(stage, p, c, y, mat, kinds, pars, p_cav, h, sound) -> None:
    """Add the lift to the real particles' pressure ``p`` and to the extended arrays, real and
    mirror entries alike, and, when ``sound`` (the stage that computes the sound speeds), give
    the lifted particles the sound speed of their lifted pressure (``stiffen``). Where no
    particle's pressure lies below its p_cav no mean does, and the lift is zero everywhere: it is
    skipped (a wave in still water stays above p_cav)."""
    if not (p < p_cav[mat]).any():
        return
    up = lift(stage.n, stage.ext, stage.ph, stage.kind, stage.ptr, stage.nbr, h, mat, p_cav)
    p += up
    mirror = stage.kind == MIRROR
    stage.ext[P, : stage.n] += up
    stage.ext[P, mirror] += up[stage.src[mirror]]
    if sound:
        stiffen(up, p, y[4], y[5], mat, kinds, pars, c)
        stage.ext[C, : stage.n] = c
        stage.ext[C, mirror] = c[stage.src[mirror]]
