"""Per-particle update kernels: EOS refresh, time step, state updates with axis reflection,
particle shifting and sponge-layer relaxation (method.md §3-6, §9).

Only the kernels with real work per particle (EOS, shifting) run in parallel; the memory-bound
one-line loops are serial: each parallel region ends in a barrier, and on a shared 2-core machine a
barrier waits for a preempted thread a whole time slice (measured: 7-14 ms per call for 19k
particles under a load of 1.5, against ~0.05 ms serial), which made them cost more than the pair
passes."""

import math

import numpy as np
from numba import njit, prange

from solver import eos
from solver.ghosts import V, WALL, X, Z
from solver.kernel import f, w


@njit(cache=True, parallel=True)
def refresh_eos(rho, e, mat, mat_kind, mat_par, p, c, phase, sound):
    """p_i = p(rho_i, e_i) and, when ``sound``, c_i = c(rho_i, e_i) of each particle's material
    (method.md §7), and the phase flag eos.phase_of(kind) of each particle."""
    for i in prange(rho.shape[0]):
        k = mat_kind[mat[i]]
        par = mat_par[mat[i]]
        p[i] = eos.pressure(k, par, rho[i], e[i])
        if sound:
            c[i] = eos.sound_speed(k, par, rho[i], e[i])
        phase[i] = eos.phase_of(k)


@njit(cache=True)
def time_step(c, ur, uz, dur, duz, h, cfl):
    """dt = C_CFL min_i min(h/(c_i + |u_i|), sqrt(h/|a_i|)) (method.md §9)."""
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
    axis (and symmetry-plane) reflection of ``reflect`` applied to the result."""
    plane = not np.isnan(z_m)
    for i in prange(out.shape[1]):
        for k in range(6):
            out[k, i] = base[k, i] + a * rates[k, i]
        if out[0, i] < 0.0:
            out[0, i] = -out[0, i]
            out[2, i] = -out[2, i]
        if plane and out[1, i] < z_m:
            out[1, i] = 2.0 * z_m - out[1, i]
            out[3, i] = -out[3, i]


@njit(cache=True)
def reflect(y, z_m):
    """No particle crosses the axis (method.md §5) or the symmetry plane z = z_m: a particle the
    update put at r < 0 is reflected, r -> -r, u_r -> -u_r (likewise in z). Returns the count."""
    n = y.shape[1]
    hits = np.zeros(n, np.int64)
    plane = not np.isnan(z_m)
    for i in prange(n):
        if y[0, i] < 0.0:
            y[0, i] = -y[0, i]
            y[2, i] = -y[2, i]
            hits[i] += 1
        if plane and y[1, i] < z_m:
            y[1, i] = 2.0 * z_m - y[1, i]
            y[3, i] = -y[3, i]
            hits[i] += 1
    return hits.sum()


@njit(cache=True)
def max_displacement(y, r0, z0):
    """Largest distance a particle has moved from (r0, z0)."""
    n = y.shape[1]
    best = np.zeros(n)
    for i in prange(n):
        best[i] = (y[0, i] - r0[i]) ** 2 + (y[1, i] - z0[i]) ** 2
    return math.sqrt(best.max()) if n else 0.0


@njit(cache=True, parallel=True)
def shift(n, ext, ph, kind, ptr, nbr, h, dx0, coef, cap, z_m):
    """Particle shifting of delta+-SPH (method.md §4):
    dr_i = -C Ma (2h)^2 sum_j [1 + R (W_ij / W(dx))^n] grad_i W_ij V_j, R = 0.2, n = 4,
    over same-phase neighbours (walls included, so particles keep off them). ``coef`` = C Ma (2h)^2.
    For a particle with other-phase neighbours the component along the interface normal
    (the gradient of the other phase's colour function) is removed. Each shift is capped at
    ``cap`` (a fraction of dx0) and never moves a particle across the axis or the plane z_m.
    Returns (dr, dz) for the real particles."""
    x, y, va = ext[X], ext[Z], ext[V]
    wdx = w(dx0, h)
    sr = np.zeros(n)
    sz = np.zeros(n)
    plane = not np.isnan(z_m)
    for i in prange(n):
        ax = az = 0.0
        nx = nz = 0.0
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            dx = x[i] - x[j]
            dz = y[i] - y[j]
            rij = math.sqrt(dx * dx + dz * dz)
            fv = f(rij, h) * va[j]
            if kind[j] == WALL or ph[j] == ph[i]:
                q = w(rij, h) / wdx
                fac = 1.0 + 0.2 * q * q * q * q
                ax += fac * fv * dx
                az += fac * fv * dz
            else:
                nx += fv * dx
                nz += fv * dz
        ddx = -coef * ax
        ddz = -coef * az
        nn = math.sqrt(nx * nx + nz * nz)
        if nn > 0.0:
            nx /= nn
            nz /= nn
            dot = ddx * nx + ddz * nz
            ddx -= dot * nx
            ddz -= dot * nz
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


@njit(cache=True)
def sponge(y, mat, mat_kind, mat_par, dt, r_max, z_min, z_max, width, walls, sigma_max, p_ref, rho_ref, gravity,
           velocity):
    """Sponge layers next to the walls (method.md §6): inside a layer of width L_s, relax
    u -> 0 and (rho, e) -> the ambient state with rate sigma = sigma_max s^2, s in [0, 1] the
    depth into the layer (0 at its inner edge, 1 at the wall), applied as the exact exponential
    factor exp(-sigma dt) so it is unconditionally stable. ``walls`` flags (outer, bottom, top).
    The ambient state is the hydrostatic pressure p_ref - rho_ref g z with e = 0. ``velocity``
    False leaves u alone (the pressure-release layer of ``cases.schema.Domain.sponge_velocity``)."""
    for i in prange(y.shape[1]):
        k = mat_kind[mat[i]]
        if eos.is_gas(k):
            continue
        s = 0.0
        if walls[0]:
            s = max(s, (y[0, i] - (r_max - width)) / width)
        if walls[1]:
            s = max(s, ((z_min + width) - y[1, i]) / width)
        if walls[2]:
            s = max(s, (y[1, i] - (z_max - width)) / width)
        if s <= 0.0:
            continue
        s = min(s, 1.0)
        fac = math.exp(-sigma_max * s * s * dt)
        p_amb = p_ref - rho_ref * gravity * y[1, i]
        rho_amb = eos.density(k, mat_par[mat[i]], p_amb, 0.0)
        if velocity:
            y[2, i] *= fac
            y[3, i] *= fac
        y[4, i] = rho_amb + (y[4, i] - rho_amb) * fac
        y[5, i] *= fac
