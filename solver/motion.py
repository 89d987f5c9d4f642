"""Per-particle update kernels: EOS refresh, time step, state updates with axis reflection and
particle shifting (docs/method.md §5, §8, §10; the sponge layers' relaxation is solver/sponge.py).

Only the kernels with real work per particle (EOS, shifting) run in parallel; the memory-bound
one-line loops are serial: each parallel region ends in a barrier, and on a shared 2-core machine a
barrier waits for a preempted thread a whole time slice, which made them cost more than the pair
passes (docs/method.md §10)."""

import math

import numpy as np
from numba import njit, prange

from solver import axis, eos, threads
from solver.ghosts import V, X, Z
from solver.kernel import f, w


@threads.kernel()
def refresh_eos(rho, e, mat, mat_kind, mat_par, p, c, phase, sound):
    """p_i = p(rho_i, e_i) and, when ``sound``, c_i = c(rho_i, e_i) of each particle's material
    (docs/method.md §8), and the phase flag eos.phase_of(kind) of each particle."""
    for i in prange(rho.shape[0]):
        k = mat_kind[mat[i]]
        par = mat_par[mat[i]]
        p[i] = eos.pressure(k, par, rho[i], e[i])
        if sound:
            c[i] = eos.sound_speed(k, par, rho[i], e[i])
        phase[i] = eos.phase_of(k)


@njit(cache=True)
def time_step(c, ur, uz, dur, duz, h, cfl):
    """dt = C_CFL min_i min(h/(c_i + |u_i|), sqrt(h/|a_i|)) (docs/method.md §10)."""
    n = c.shape[0]
    best = np.full(n, np.inf)
    for i in prange(n):
        u = math.sqrt(ur[i] ** 2 + uz[i] ** 2)
        a = math.sqrt(dur[i] ** 2 + duz[i] ** 2)
        v = h / (c[i] + u)
        if a > 0.0:
            v = min(v, math.sqrt(h / a))
        best[i] = v
    return cfl * best.min()


@njit(cache=True)
def advance(out, base, rates, a, z_m):
    """out = base + a * rates for the state rows (r, z, ur, uz, rho, e) of a stage, with the
    axis (and symmetry-plane) reflection of ``axis.reflect_one`` applied to the result."""
    plane = not np.isnan(z_m)
    for i in prange(out.shape[1]):
        for k in range(6):
            out[k, i] = base[k, i] + a * rates[k, i]
        axis.reflect_one(out, i, plane, z_m)


@njit(cache=True)
def max_displacement(y, r0, z0):
    """Largest distance a particle has moved from (r0, z0)."""
    n = y.shape[1]
    best = np.zeros(n)
    for i in prange(n):
        best[i] = (y[0, i] - r0[i]) ** 2 + (y[1, i] - z0[i]) ** 2
    return math.sqrt(best.max()) if n else 0.0


@threads.kernel()
def shift(n, ext, ptr, nbr, h, dx0, coef, cap, z_m):
    """Particle shifting of delta+-SPH (docs/method.md §5):
    dr_i = -C Ma (2h)^2 sum_j [1 + R (W_ij / W(dx))^n] grad_i W_ij V_j, R = 0.2, n = 4,
    over all neighbours, both phases and walls (so particles keep off walls), with ``coef`` =
    C Ma (2h)^2. Each shift is capped at ``cap`` (a fraction of dx0) and never moves a particle
    across the axis or the plane z_m. Returns (dr, dz) for the real particles.

    The sum runs over both phases and walls and the whole shift is kept, where the specification
    sums over same-phase neighbours and removes the normal component at an interface: with the
    same-phase rule a collapsing bubble's water opens radial gaps that the gas fills
    (docs/method.md §5)."""
    x, y, va = ext[X], ext[Z], ext[V]
    wdx = w(dx0, h)
    sr = np.zeros(n)
    sz = np.zeros(n)
    plane = not np.isnan(z_m)
    for i in prange(n):
        ax = az = 0.0
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            dx = x[i] - x[j]
            dz = y[i] - y[j]
            rij = math.sqrt(dx * dx + dz * dz)
            fv = f(rij, h) * va[j]
            q = w(rij, h) / wdx
            fac = 1.0 + 0.2 * q * q * q * q
            ax += fac * fv * dx
            az += fac * fv * dz
        ddx = -coef * ax
        ddz = -coef * az
        mag = math.sqrt(ddx * ddx + ddz * ddz)
        if mag > cap:
            ddx *= cap / mag
            ddz *= cap / mag
        if x[i] + ddx < 0.0:
            ddx = 0.0
        if plane and y[i] + ddz < z_m:
            ddz = 0.0
        sr[i] = ddx
        sz[i] = ddz
    return sr, sz
