"""Pass 1 of the right-hand side (docs/method.md §2): renormalisation and corrected gradients,
the array G that pass 2 (solver/rates.py) reads.

``renormalise``: L_i = [sum_j (x_j - x_i) (x) grad_i W_ij V_j]^-1 (P-3), the identity where
|det| < ``DET_MIN`` (counted); the corrected density gradient
<grad rho>_i = L_i sum_j (rho_j - rho_i) grad_i W_ij V_j over same-phase neighbours, walls
included with their Adami density (so that it agrees with L next to walls); with the Riemann
dissipation or in a bubble scene the corrected velocity gradient
<grad u>_i = L_i sum_j (u_j - u_i) (x) grad_i W_ij V_j; in a bubble scene each particle's
distance to the interface and its same-phase gradients of u and p. ``ghost_copy`` gives each
mirror the reflected L and gradients of its source (L -> S L S, S = diag(s_r, s_z)) and each
wall the L of a full lattice (``kernel.lattice_renormalisation``).
"""

import numpy as np
from numba import njit, prange

from solver import threads
from solver.ghosts import MIRROR, RHO, VX, VZ, WALL, P, V, X, Z
from solver.kernel import f

DET_MIN = 1.0e-2  # |det M| below this (M = I on a full lattice) -> L = I; see module docstring
# Fast-math flags without 'nnan'/'ninf': reassociation lets LLVM vectorise the pair sums, while
# NaN and infinity still propagate to the blow-up check (docs/design.md, "Pitfalls").
FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}

# Rows of the gradient array G of pass 1: the renormalisation matrix L, the corrected density
# gradient, the corrected velocity gradient d u_a / d x_b (only with the Riemann dissipation or
# in a bubble scene), the distance to the interface, the same-phase pressure gradient, and the
# viscosity switch (``compression_switch``).
L00, L01, L10, L11, DRR, DRZ, URR, URZ, UZR, UZZ, DIST, PGR, PGZ, XI = range(14)
NGRAD = 14


@threads.kernel(fastmath=FAST)
def renormalise(n, ext, ph, kind, ptr, nbr, h, grad_u, interface):
    """Pass 1: G (NGRAD rows for all extended entries): L (P-3), the corrected density gradient
    <grad rho>_i = L_i sum_j (rho_j - rho_i) grad_i W_ij V_j and, when ``grad_u``, the corrected
    velocity gradient <grad u>_i = L_i sum_j (u_j - u_i) (x) grad_i W_ij V_j, both over same-phase
    neighbours. With ``interface`` (a scene with bubbles) both gradients are always computed and
    renormalised with L_s, the inverse moment matrix of the same-phase neighbours alone (the L of
    a full lattice away from the interface, first-order consistent on its one-sided stencil next
    to it), and DIST is each particle's distance to the interface, min over its other-phase
    neighbours of |x_ij| - sqrt(V_j)/2 (to the near face of that neighbour's cell; 2h without
    one); module docstring, "Interface continuation". Returns (G, number of L fallbacks)."""
    ne = ext.shape[1]
    x, y, d, va, vx, vy, pe = ext[X], ext[Z], ext[RHO], ext[V], ext[VX], ext[VZ], ext[P]
    g = np.zeros((NGRAD, ne))
    g[L00, :] = 1.0
    g[L11, :] = 1.0
    fallback = np.zeros(n, np.int64)
    r2max = 4.0 * h * h
    want_u = grad_u or interface
    for i in prange(n):
        m00 = m01 = m10 = m11 = 0.0
        s00 = s01 = s10 = s11 = 0.0  # the same-phase part of the moment matrix
        dist = 2.0 * h
        ax = az = 0.0
        bx = bz = 0.0  # same-phase pressure differences (interface)
        u00 = u01 = u10 = u11 = 0.0
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            dx = x[i] - x[j]
            dz = y[i] - y[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            fv = f(np.sqrt(r2), h) * va[j]
            wx, wz = fv * dx, fv * dz
            m00 -= dx * wx
            m01 -= dx * wz
            m10 -= dz * wx
            m11 -= dz * wz
            if interface and ph[j] != ph[i] and kind[j] != WALL:
                dist = min(dist, np.sqrt(r2) - 0.5 * np.sqrt(va[j]))
            if ph[j] == ph[i]:
                s00 -= dx * wx
                s01 -= dx * wz
                s10 -= dz * wx
                s11 -= dz * wz
                ax += (d[j] - d[i]) * wx
                az += (d[j] - d[i]) * wz
                if interface:
                    bx += (pe[j] - pe[i]) * wx
                    bz += (pe[j] - pe[i]) * wz
                if want_u:
                    u00 += (vx[j] - vx[i]) * wx
                    u01 += (vx[j] - vx[i]) * wz
                    u10 += (vy[j] - vy[i]) * wx
                    u11 += (vy[j] - vy[i]) * wz
        det = m00 * m11 - m01 * m10
        if abs(det) > DET_MIN:
            g[L00, i], g[L01, i], g[L10, i], g[L11, i] = m11 / det, -m01 / det, -m10 / det, m00 / det
        else:
            fallback[i] = 1
        a00, a01, a10, a11 = g[L00, i], g[L01, i], g[L10, i], g[L11, i]
        g[DIST, i] = dist
        det_s = s00 * s11 - s01 * s10
        if interface and abs(det_s) > DET_MIN:
            a00, a01, a10, a11 = s11 / det_s, -s01 / det_s, -s10 / det_s, s00 / det_s
        g[DRR, i] = a00 * ax + a01 * az
        g[DRZ, i] = a10 * ax + a11 * az
        g[PGR, i] = a00 * bx + a01 * bz
        g[PGZ, i] = a10 * bx + a11 * bz
        if want_u:  # (sum du (x) gradW) L^T: row a of the tensor is L applied to its sum vector
            g[URR, i] = a00 * u00 + a01 * u01
            g[URZ, i] = a10 * u00 + a11 * u01
            g[UZR, i] = a00 * u10 + a01 * u11
            g[UZZ, i] = a10 * u10 + a11 * u11
    return g, fallback.sum()


@njit(cache=True, fastmath=FAST)
def compression_switch(n, ext, g, r_axis):
    """The viscosity switch XI of the real particles (docs/method.md §4) from the corrected
    velocity gradient: xi = D^2 / (D^2 + |S|^2), D = du_r/dr + du_z/dz + u_r/r the divergence
    and S the traceless strain rate (S_rr, S_zz, S_tt = the diagonal minus D/3, S_rz the
    symmetric shear), after the shock limiter of Cullen & Dehnen (MNRAS 2010). It is 1 in pure
    compression (a shock, the gas of a collapsing bubble), about 0.6 in a plane acoustic wave,
    and 0 in a flow without compression such as the water around a pulsating bubble, where a
    constant alpha acts as a viscosity of order alpha h c / 8 on the radial strain and damps the
    collapse. Near the axis (r < r_axis) u_r/r is taken as its limit du_r/dr. Serial: a few
    operations per particle, against the pair sums of the passes."""
    x, vx = ext[X], ext[VX]
    for i in range(n):
        hoop = vx[i] / x[i] if x[i] >= r_axis else g[URR, i]
        div = g[URR, i] + g[UZZ, i] + hoop
        third = div / 3.0
        shear = 0.5 * (g[URZ, i] + g[UZR, i])
        strain = (g[URR, i] - third) ** 2 + (g[UZZ, i] - third) ** 2 + (hoop - third) ** 2 + 2.0 * shear * shear
        total = div * div + strain
        g[XI, i] = div * div / total if total > 0.0 else 0.0


@njit(cache=True)
def ghost_copy(n, kind, src, sr, sz, g, l_wall):
    """Mirrors take the reflected rows of G of their source (L -> S L S, grad rho -> S grad rho,
    grad u -> S grad u S with S = diag(s_r, s_z)); walls L = l_wall I and XI = 0 (module docstring)."""
    for i in range(n, kind.shape[0]):
        if kind[i] == WALL:
            g[L00, i] = l_wall
            g[L11, i] = l_wall
        elif kind[i] == MIRROR:
            k = src[i]
            s = sr[i] * sz[i]
            for row, sign in ((L00, 1.0), (L01, s), (L10, s), (L11, 1.0), (DRR, sr[i]), (DRZ, sz[i]),
                              (URR, 1.0), (URZ, s), (UZR, s), (UZZ, 1.0), (DIST, 1.0),
                              (PGR, sr[i]), (PGZ, sz[i]), (XI, 1.0)):
                g[row, i] = sign * g[row, k]
