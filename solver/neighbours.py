"""Cell-list neighbour search (docs/method.md §2): square cells of side 2h (the kernel support), a
counting sort of particle indices by cell, and the 3x3 block of cells around a point. The block
misses pairs between 2h and the list radius 2.25h, which can come within 2h before the lists are
rebuilt (an open question, docs/method.md §2).

The grid is fixed per model (the domain's bounding box with its ghost layers); a particle
outside it is clamped into the border cell, which keeps the search correct (only slower) for a
particle that strays beyond the box.
"""

import numpy as np
from numba import njit, prange

from solver import threads


class Grid:
    """Cell grid: origin (x0, z0), cell side ``size`` and counts (nx, nz)."""

    def __init__(self, x0: float, z0: float, x1: float, z1: float, size: float):
        self.x0, self.z0, self.size = float(x0), float(z0), float(size)
        self.nx = max(1, int(np.ceil((x1 - x0) / size)))
        self.nz = max(1, int(np.ceil((z1 - z0) / size)))

    def args(self):
        return self.x0, self.z0, self.size, self.nx, self.nz


@njit(cache=True, inline="always")
def cell_of(x, z, x0, z0, size, nx, nz):
    """(ix, iz) of a point, clamped into the grid."""
    ix = int((x - x0) / size)
    iz = int((z - z0) / size)
    ix = min(max(ix, 0), nx - 1)
    iz = min(max(iz, 0), nz - 1)
    return ix, iz


@njit(cache=True)
def build_cells(x, z, x0, z0, size, nx, nz):
    """Counting sort of particles by cell. Returns (start, order): the particles of cell c are
    ``order[start[c]:start[c+1]]``, cells numbered c = iz*nx + ix. Serial: the sort is, and the
    cell indices cost a few ns per particle (a parallel loop would only compile longer)."""
    n = x.shape[0]
    cell = np.empty(n, np.int64)
    for i in range(n):
        ix, iz = cell_of(x[i], z[i], x0, z0, size, nx, nz)
        cell[i] = iz * nx + ix
    start = np.zeros(nx * nz + 1, np.int64)
    for i in range(n):
        start[cell[i] + 1] += 1
    for c in range(nx * nz):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    return start, order


@threads.kernel()
def neighbour_lists(x, z, want, radius, start, order, x0, z0, size, nx, nz):
    """Compressed neighbour lists: for every particle i with ``want[i]``, the indices j != i with
    |x_i - x_j| < radius are ``nbr[ptr[i]:ptr[i+1]]`` (two passes over the 3x3 cell block of the
    cells ``start, order`` of ``build_cells``: count, then fill). Particles
    without ``want`` get an empty list. Each list is sorted by j, so the
    pair sums run in an order that does not depend on when the lists were built: a run resumed
    from a checkpoint (lists rebuilt there) then repeats the uninterrupted run bit for bit, where
    before it drifted by round-off that the volume adaptive scheme's thresholds amplified
    (10 % of the 1 m pressure by 1 ms, tests/service/test_server_sph.py)."""
    n = x.shape[0]
    r2max = radius * radius
    count = np.zeros(n + 1, np.int64)
    for sweep in range(2):
        if sweep == 1:
            for i in range(n):
                count[i + 1] += count[i]
            nbr = np.empty(count[n], np.int32)
        else:
            nbr = np.empty(0, np.int32)
        for i in prange(n):
            if not want[i]:
                continue
            ix, iz = cell_of(x[i], z[i], x0, z0, size, nx, nz)
            k = count[i] if sweep == 1 else 0
            for cz in range(max(iz - 1, 0), min(iz + 2, nz)):
                for cx in range(max(ix - 1, 0), min(ix + 2, nx)):
                    c = cz * nx + cx
                    for s in range(start[c], start[c + 1]):
                        j = order[s]
                        dx = x[i] - x[j]
                        dz = z[i] - z[j]
                        if j != i and dx * dx + dz * dz < r2max:
                            if sweep == 1:
                                nbr[k] = j
                            k += 1
            if sweep == 0:
                count[i + 1] = k
            else:
                _sort(nbr, count[i], k)
    return count, nbr


@njit(cache=True, inline="always")
def _sort(a, lo, hi):
    """Insertion sort of a[lo:hi] (a neighbour list of ~20-30 entries)."""
    for u in range(lo + 1, hi):
        v = a[u]
        w = u - 1
        while w >= lo and a[w] > v:
            a[w + 1] = a[w]
            w -= 1
        a[w + 1] = v


@njit(cache=True)
def cell_sort_permutation(x, z, x0, z0, size, nx, nz):
    """Permutation that sorts particles by cell (for memory locality of the real particles)."""
    start, order = build_cells(x, z, x0, z0, size, nx, nz)
    return order
