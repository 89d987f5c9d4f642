"""The axis r = 0 and the symmetry plane z = z_m (docs/method.md §6): which particles get mirror
ghosts and with which signs, the reflection of a particle that an update put across either, and
the hoop rate's limit near the axis (docs/method.md §3). A NaN ``z_m`` means no symmetry plane."""

import numpy as np
from numba import njit, prange

from solver.gradients import FAST


@njit(cache=True)
def mirror_sources(r, z, reach, z_m):
    """Sources and signs (sr on u_r, sz on u_z) of the mirror particles (P-11): a mirror at (-r, z)
    of every particle with r < ``reach``, one at (r, 2 z_m - z) of every particle within ``reach``
    of the plane, and the corner copy (-r, 2 z_m - z) of those near both."""
    n = r.shape[0]
    plane = not np.isnan(z_m)
    per = np.zeros(n + 1, np.int64)
    for i in range(n):
        a = r[i] < reach
        b = plane and (z[i] - z_m) < reach
        per[i + 1] = per[i] + int(a) + int(b) + int(a and b)
    m = per[n]
    src = np.empty(m, np.int64)
    sr = np.empty(m)
    sz = np.empty(m)
    for i in range(n):
        k = per[i]
        a = r[i] < reach
        b = plane and (z[i] - z_m) < reach
        if a:
            src[k], sr[k], sz[k] = i, -1.0, 1.0
            k += 1
        if b:
            src[k], sr[k], sz[k] = i, 1.0, -1.0
            k += 1
        if a and b:
            src[k], sr[k], sz[k] = i, -1.0, -1.0
    return src, sr, sz


@njit(cache=True, inline="always")
def reflect_one(y, i, plane, z_m):
    """Particle i of the state rows y (r, z, u_r, u_z, ...) put at r < 0 goes to -r with u_r -> -u_r,
    one put below the plane to 2 z_m - z with u_z -> -u_z (no particle crosses either); returns the
    number of reflections."""
    hits = 0
    if y[0, i] < 0.0:
        y[0, i] = -y[0, i]
        y[2, i] = -y[2, i]
        hits += 1
    if plane and y[1, i] < z_m:
        y[1, i] = 2.0 * z_m - y[1, i]
        y[3, i] = -y[3, i]
        hits += 1
    return hits


@njit(cache=True)
def reflect(y, z_m):
    """``reflect_one`` on every particle of the state rows y; returns the count."""
    n = y.shape[1]
    hits = np.zeros(n, np.int64)
    plane = not np.isnan(z_m)
    for i in prange(n):
        hits[i] = reflect_one(y, i, plane, z_m)
    return hits.sum()


@njit(cache=True, inline="always", fastmath=FAST)
def hoop(r, u_r, dudr, r_axis):
    """The hoop rate u_r / r; for r < r_axis the blend u_r/r_axis + (1 - r/r_axis) du_r/dr, equal
    to u_r/r to O(r^2) for a smooth field (u_r is odd in r) and bounded as r -> 0 (docs/method.md §3)."""
    if r >= r_axis:
        return u_r / r
    return u_r / r_axis + (1.0 - r / r_axis) * dudr
