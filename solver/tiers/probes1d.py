"""What a 1-D run records of each state (solver/tiers/lagrangian1d.py): one row of the columns
below, then one column per gauge.

The front is the outermost radius where the outer material's excess pressure rises through half
its maximum; a gauge reads the pressure at a fixed radius, linear between cell midpoints; the
energy is summed with compensation, so that the check of conservation adds no error of its own.
"""

from __future__ import annotations

import math

from numba import njit

from solver.tiers.cells1d import volume

# Columns of a record row (then one per gauge).
T, DT, FRONT_R, INNER_VOLUME, INNER_P_MAX, INNER_P_MEAN, ENERGY, MASS, N_ACTIVE = range(9)
N_COLUMNS = 9


@njit(cache=True)
def front(n, n_inner, x, p, p_outer, p_min):
    """Outermost radius where the excess pressure p - p_outer rises through half its maximum over
    the outer material (linear between midpoints); NaN while that maximum is below p_min."""
    top = -math.inf
    for i in range(n_inner, n):
        top = max(top, p[i] - p_outer)
    if not top > p_min:
        return math.nan
    half = 0.5 * top
    for i in range(n - 1, n_inner - 1, -1):
        if p[i] - p_outer >= half:
            if i == n - 1:
                return x[i]
            a = (p[i] - p_outer - half) / (p[i] - p[i + 1])
            return x[i] + a * (x[i + 1] - x[i])
    return math.nan


@njit(cache=True)
def gauge(radius, n, n_inner, rn, x, p, p_outer):
    """Pressure at a fixed radius: NaN inside the inner material, linear between the midpoints of
    the outer material's cells (the nearest cell's value next to the interface and the window's
    edge), the outer pressure beyond the window."""
    if radius < rn[n_inner]:
        return math.nan
    if radius >= rn[n]:
        return p_outer
    lo, hi = n_inner, n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if rn[mid] <= radius:
            lo = mid
        else:
            hi = mid
    k = lo if radius >= x[lo] else lo - 1
    if k < n_inner:
        return p[n_inner]
    if k >= n - 1:
        return p[n - 1]
    a = (radius - x[k]) / (x[k + 1] - x[k])
    return p[k] + a * (p[k + 1] - p[k])


@njit(cache=True)
def record(row, t, dt, n, n_inner, geometry, rn, m, et, x, p, p_outer, p_min, gauges):
    """One record row (the columns above) of the state: the volume inside node n_inner, the inner
    material's pressure maximum and mass-weighted mean, the totals of energy and mass, then the
    pressure at each gauge radius."""
    row[T], row[DT] = t, dt
    row[FRONT_R] = front(n, n_inner, x, p, p_outer, p_min)
    row[INNER_VOLUME] = volume(geometry, 0.0, rn[n_inner]) if n_inner > 0 else 0.0
    p_max, pm, mass_in = -math.inf, 0.0, 0.0
    for i in range(n_inner):
        p_max = max(p_max, p[i])
        pm += m[i] * p[i]
        mass_in += m[i]
    row[INNER_P_MAX] = p_max if n_inner > 0 else math.nan
    row[INNER_P_MEAN] = pm / mass_in if n_inner > 0 else math.nan
    energy, lost, mass = 0.0, 0.0, 0.0
    for i in range(n):  # compensated (Kahan) sum: the check of conservation must not add its own error
        y = et[i] - lost
        s = energy + y
        lost = (s - energy) - y
        energy = s
        mass += m[i]
    row[ENERGY], row[MASS], row[N_ACTIVE] = energy, mass, n
    for g in range(gauges.size):
        row[N_COLUMNS + g] = gauge(gauges[g], n, n_inner, rn, x, p, p_outer)
