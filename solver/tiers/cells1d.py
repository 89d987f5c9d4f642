"""The cells of the 1-D Lagrangian scheme (solver/tiers/lagrangian1d.py): their geometry, and the
window of active cells.

Geometry: node area A(r) = 1, 2 pi r, 4 pi r^2 and cell volume V(r0, r1) in planar, cylindrical
or spherical symmetry.

Window: only the cells the waves have reached are computed. The window grows by MARGIN cells
(``grow_window``) as soon as one of its last MARGIN cells is disturbed, before any wave can
reach its edge.

Cell merging: water around the expanding products thins as 1/r^2 and would set the time step; a
cell of the outer material whose mass per unit area falls below MERGE times that of a cell of
spacing h at the outer density merges with its outer neighbour (``merge_thin``: mass, momentum
and total energy add up, so conservation holds; the pair's kinetic energy difference becomes
internal energy).
"""

from __future__ import annotations

import math

from numba import njit

PLANAR, CYLINDRICAL, SPHERICAL = 0, 1, 2
MARGIN = 16  # cells of undisturbed water kept ahead of the front; a step reaches 4 cells
MERGE = 0.5  # cell merging threshold (module docstring): merged pairs are about h thick
# A cell is disturbed when |u| exceeds DISTURBED times the outer sound speed (round-off of an
# undisturbed cell is ~1e-16 of it, the weakest wave of interest is ~1e-6).
DISTURBED = 1.0e-10


@njit(cache=True)
def area(geometry, r):
    """Node area A(r): 1, 2 pi r, 4 pi r^2."""
    if geometry == SPHERICAL:
        return 4.0 * math.pi * r * r
    if geometry == CYLINDRICAL:
        return 2.0 * math.pi * r
    return 1.0


@njit(cache=True)
def volume(geometry, r0, r1):
    """Cell volume between r0 < r1, written with the factor r1 - r0 (no cancellation of r^3)."""
    if geometry == SPHERICAL:
        return 4.0 * math.pi / 3.0 * (r1 - r0) * (r1 * r1 + r1 * r0 + r0 * r0)
    if geometry == CYLINDRICAL:
        return math.pi * (r1 - r0) * (r1 + r0)
    return r1 - r0


@njit(cache=True)
def grow_window(n, capacity, mom, m, u_tol):
    """New active cell count: n + MARGIN when a cell of the last MARGIN is disturbed (-1 when that
    needs more than ``capacity`` cells)."""
    for i in range(max(n - MARGIN, 0), n):
        if abs(mom[i]) > u_tol * m[i]:
            return n + MARGIN if n + MARGIN <= capacity else -1
    return n


@njit(cache=True)
def merge_thin(n, n_inner, geometry, rn, m, mom, et, mat, h, outer_mat, outer_rho):
    """Merge every outer-material cell thinner than MERGE (m < MERGE rho_outer h A(midpoint)) with
    its outer neighbour: mass, momentum and total energy add up, the node between them goes. The
    arrays are compacted and refilled at their end with the outer state at rest (spacing h).
    Returns the new active cell count."""
    first = -1
    for i in range(n_inner, n - 1):
        if m[i] < MERGE * outer_rho * h * area(geometry, 0.5 * (rn[i] + rn[i + 1])):
            first = i
            break
    if first < 0:
        return n
    cap = m.size
    w, i = first, first
    while i < cap:
        thin = i < n - 1 and m[i] < MERGE * outer_rho * h * area(geometry, 0.5 * (rn[i] + rn[i + 1]))
        rn[w] = rn[i]
        m[w], mom[w], et[w], mat[w] = m[i], mom[i], et[i], mat[i]
        if thin:
            m[w] += m[i + 1]
            mom[w] += mom[i + 1]
            et[w] += et[i + 1]
            n -= 1
            i += 1
        w += 1
        i += 1
    rn[w] = rn[cap]
    for k in range(w, cap):
        rn[k + 1] = rn[k] + h
        m[k] = outer_rho * volume(geometry, rn[k], rn[k + 1])
        mom[k], et[k], mat[k] = 0.0, 0.0, outer_mat
    return n
