"""Ghost particles: axis (and symmetry-plane) mirrors and fixed wall particles.

The particles a stage sums over are laid out as one "extended" structure of arrays:
``[real particles | mirrors | walls]``, with ``kind`` = REAL, MIRROR or WALL, ``src`` the real
particle a mirror copies (-1 for walls) and ``sr``, ``sz`` the signs a mirror applies to radial
and axial vector components.

* Axis mirrors (P-11, docs/method.md §6; their sources and signs from ``axis.mirror_sources``):
  every real particle with r < 2h gets a mirror at (-r, z) with the same m, h, rho, p, e, phase
  and V, u_z kept and u_r -> -u_r.
* Symmetry plane z = z_m (``domain.size = "auto"`` for a scene symmetric about its charge):
  the same construction across the plane, (r, 2 z_m - z) with u_z -> -u_z, and the corner copy
  (-r, 2 z_m - z) for particles near both.
* Walls (Adami, Hu & Adams 2012; docs/method.md §7): fixed particles at least 2h thick whose pressure
  is the Shepard average of the fluid around them plus the hydrostatic correction,
  p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f (x_w - x_f) W_wf] / sum_f W_wf with a_w = 0,
  their density from the inverse EOS of the wall material (the water), zero velocity; a wall
  particle without fluid neighbours keeps the ambient state.
"""

import numpy as np
from numba import njit, prange

from solver import eos, threads
from solver.kernel import w

REAL, MIRROR, WALL = 0, 1, 2


# Rows of the extended float array E (one contiguous row per field).
X, Z, VX, VZ, RHO, P, C, E, V = range(9)
NROWS = 9


@njit(cache=True)
def layout(n, msrc, msr, msz, wr, wz):
    """Fixed part of the extended arrays [real | mirrors | walls]: kind, source and mirror signs;
    the wall rows of E get their (fixed) positions."""
    nm, nw = msrc.shape[0], wr.shape[0]
    ne = n + nm + nw
    kind = np.empty(ne, np.int64)
    src = np.full(ne, -1, np.int64)
    sr = np.ones(ne)
    sz = np.ones(ne)
    ext = np.zeros((NROWS, ne))
    for i in range(ne):
        if i < n:
            kind[i], src[i] = REAL, i
        elif i < n + nm:
            q = i - n
            kind[i], src[i], sr[i], sz[i] = MIRROR, msrc[q], msr[q], msz[q]
        else:
            q = i - n - nm
            kind[i] = WALL
            ext[X, i], ext[Z, i] = wr[q], wz[q]
    return ext, kind, src, sr, sz


@njit(cache=True)
def fill(ext, ph, kind, src, sr, sz, y, p, c, m, phase, z_m):
    """Copy the current state of the real particles (and, reflected, their mirrors) into the
    extended arrays; V = m / (2 pi r rho) (P-9). Walls are filled by ``wall_state``."""
    for i in prange(ext.shape[1]):
        if kind[i] == WALL:
            continue
        k = src[i]
        ext[X, i] = sr[i] * y[0, k]
        ext[Z, i] = y[1, k] if sz[i] > 0.0 else 2.0 * z_m - y[1, k]
        ext[VX, i] = sr[i] * y[2, k]
        ext[VZ, i] = sz[i] * y[3, k]
        ext[RHO, i] = y[4, k]
        ext[E, i] = y[5, k]
        ext[P, i] = p[k]
        ext[C, i] = c[k]
        ext[V, i] = m[k] / (2.0 * np.pi * y[0, k] * y[4, k])
        ph[i] = phase[k]


@threads.kernel()
def wall_state(ext, kind, ptr, nbr, h, gravity, wall_mat, mat_kind, mat_par, p_ref, rho_ref, dx):
    """Adami wall pressure, density and sound speed for every WALL entry (docs/method.md §7); the
    ambient state p_ref - rho_ref g z for a wall particle without fluid neighbours."""
    ne = ext.shape[1]
    first = ne - wall_mat.shape[0]
    r2max = 4.0 * h * h
    for i in prange(first, ne):
        sw = 0.0
        sp = 0.0
        sh = 0.0
        se = 0.0
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            if kind[j] == WALL:
                continue
            dz = ext[Z, i] - ext[Z, j]
            r2 = (ext[X, i] - ext[X, j]) ** 2 + dz * dz
            if r2 >= r2max:
                continue
            wij = w(np.sqrt(r2), h)
            sw += wij
            sp += ext[P, j] * wij
            sh += ext[RHO, j] * dz * wij
            se += ext[E, j] * wij
        mk = mat_kind[wall_mat[i - first]]
        par = mat_par[wall_mat[i - first]]
        if sw > 0.0:
            p = (sp - gravity * sh) / sw
            e = se / sw
        else:
            p = p_ref - rho_ref * gravity * ext[Z, i]
            e = 0.0
        ext[P, i] = p
        ext[E, i] = e
        ext[RHO, i] = eos.density(mk, par, p, e)
        ext[C, i] = eos.sound_speed(mk, par, ext[RHO, i], e)
        ext[V, i] = dx * dx
