"""Right-hand side of the axisymmetric delta+-SPH equations (P-2, P-3; docs/method.md §2-4, where
every departure from the spec has its reason and the test or benchmark that decided it).

Two neighbour passes per evaluation, both gathers over the real particles: pass 1,
``gradients.renormalise``, gives L and the corrected gradients G; pass 2 here,
``rates``:
     <div u>_i  = sum_j (u_j - u_i) . L_i grad_i W_ij V_j
     <grad p>_i = sum_j ((p_i - p_b) L_i + (p_j - p_b) L_j) grad_i W_ij V_j   (water, products)
     <grad p>_i = L_i sum_j (p_j - p_i) grad_i W_ij V_j        (bubble gas, water next to a bubble)
     drho/dt = -rho_i (<div u>_i + u_r,i / r_i) + D_i
     du/dt   = -<grad p>_i / rho_i + g + Pi_i
     de/dt   = -(p_i / rho_i) (<div u>_i + u_r,i / r_i) + H_i
   with p_b the ambient pressure at z = 0 (a constant: the continuous gradient is unchanged, the
   discrete background term that makes the square lattice shear-unstable is gone; docs/method.md §3).

   Dissipation (``Params.scheme``; docs/method.md §4), over same-phase fluid pairs:
   * DELTA: D_i = delta h sum_j cbar_ij psi_ij . grad_i W_ij V_j,
     psi_ij = 2 (rho_j - rho_i)(x_j - x_i)/|x_ij|^2 - (<grad rho>_i + <grad rho>_j);
     Pi_i = sum_j (2 rho_j/(rho_i + rho_j)) alpha h cbar_ij pi_ij grad_i W_ij V_j,
     pi_ij = (u_j - u_i).(x_j - x_i)/|x_ij|^2 (every pair).
     With ``Params.switch`` alpha is the pair's alpha_min + (alpha - alpha_min)(xi_i + xi_j)/2,
     xi the compression switch of ``gradients.compression_switch`` (a wall neighbour takes xi_i).
   * MONAGHAN: the same D; Pi_ij = alpha cbar mu_ij - beta mu_ij^2 for approaching pairs,
     mu_ij = h (u_i - u_j).(x_i - x_j)/(|x_ij|^2 + 0.01 h^2).
   * RIEMANN: the dissipative parts of the pair's linearised Riemann state (Zhang, Hu & Adams,
     JCP 2017), e = (x_j - x_i)/|x_ij|, from states reconstructed to the pair's midpoint with the
     limited slopes of ``limited`` (Green, Vacondio & Peiro, Comput. Fluids 2019):
       jump_rho = (rho_j - rho_i) - (phi(<grad rho>_i.x_ji, drho) + phi(<grad rho>_j.x_ji, drho))/2,
       jump_u   = (u_j - u_i).e   - (phi(e.<grad u>_i.x_ji, du) + phi(e.<grad u>_j.x_ji, du))/2,
       Pi_i = (2/rho_i) sum_j Z_i Z_j/(Z_i + Z_j) jump_u grad_i W_ij V_j,   Z = rho c
              (the Riemann pressure's dissipative part Z_i Z_j/(Z_i + Z_j)(U_L - U_R), U_L - U_R = -jump_u),
       D_i  = 2 rho_i sum_j cbar^2 jump_rho/(Z_i + Z_j) e . grad_i W_ij V_j;
     the shock sensor blends jump_rho to the first-order drho with weight
     w = min(max((u_i - u_j).e, 0)/(shock_mach cbar), 1), so that a shock front is first order in
     the density while smooth waves keep the limited reconstruction.
   Heating (``Params.heating``): H_i = 1/2 sum_j visc_ij (u_j - u_i) . grad_i W_ij V_j with
   visc_ij the pair's coefficient in Pi_i, the work of Pi (energy conserved).

   Pairs of different phases (walls excluded) carry no dissipation term; the neighbour's pressure
   and velocity enter both sums through the interface state of the acoustic Riemann problem
   along e (impedances Z = rho c; the coupling P-2 leaves open, docs/method.md §3):
     p* = (Z_j p_L + Z_i p_R + Z_i Z_j (u_L - u_R)) / (Z_i + Z_j),
     u* = (Z_i u_L + Z_j u_R + p_L - p_R) / (Z_i + Z_j).
   In the shock stage the states are the particles' own and the neighbour is reflected through
   the midpoint state, p_j -> 2 p* - p_i, u_j -> 2 U* - u_i (U* = u* e plus the mean tangential
   velocity). In a bubble scene (``Params.interface``) each side is reconstructed with its
   one-sided gradients to the interface point, |x_ij|/theta from i with theta = 1 + d_j/d_i (d the
   distance to the interface; the ghost-fluid continuation of Fedkiw et al., JCP 1999), and i's
   field is continued through it: p_j -> p_i + theta (p* - p_i), u_j -> u_i + theta (U* - u_i),
   U* = i's reconstructed velocity with its normal part replaced by u* (the phases slip).

   Hoop rate (P-2) near the axis (r_i < r_axis = dx/2): ``axis.hoop``.
"""

import numpy as np
from typing import NamedTuple
from numba import njit, prange

from solver import axis, threads
from solver.eos import BUBBLE_GAS
from solver.ghosts import RHO, VX, VZ, WALL, C, P, V, X, Z
from solver.gradients import DIST, DRR, DRZ, FAST, L00, L01, L10, L11, PGR, PGZ, URR, URZ, UZR, UZZ, XI
from solver.kernel import f

# Interface continuation (bubble scenes): a particle's distance to the interface is floored at
# DIST_FLOOR of its own size sqrt(V) (a particle on the interface would divide by ~0) and at
# DIST_FLOOR_H h: theta (p* - p_i) / |x_ij| is a pressure gradient over the distance d_i, whose
# acoustic time ~ sqrt(d_i |x_ij|) / c must not fall below the step's ~ h / c (docs/method.md §3).
DIST_FLOOR = 0.25
DIST_FLOOR_H = 0.125
# Dissipation schemes (numerics.viscosity) and reconstruction limiters (numerics.limiter).
DELTA, MONAGHAN, RIEMANN = 0, 1, 2
LIM_NONE, LIM_MINMOD, LIM_VAN_ALBADA, LIM_FIRST_ORDER = 0, 1, 2, 3
LIMITERS = {"none": LIM_NONE, "minmod": LIM_MINMOD, "van-albada": LIM_VAN_ALBADA, "first-order": LIM_FIRST_ORDER}


class Params(NamedTuple):
    """Coefficients of the right-hand side (cases.schema.Numerics), as one typed bundle."""

    scheme: int  # DELTA, MONAGHAN or RIEMANN
    limiter: int  # reconstruction of rho and u.e in the Riemann dissipation (LIM_*)
    shock_mach: float  # pair compression, in units of c, above which its density jump is first order
    delta: float  # delta-SPH density diffusion (DELTA, MONAGHAN)
    alpha: float
    switch: bool  # alpha scaled by the compression switch (DELTA, MONAGHAN)
    alpha_min: float  # alpha where the switch is 0
    beta: float  # Monaghan's beta
    heating: bool
    gravity: float
    p_b: float
    r_axis: float
    interface: bool  # a scene with bubbles: the interface continuation of the cross pairs


@njit(cache=True, inline="always")
def limited(a, b, limiter):
    """Limited slope of two estimates a (the particle's gradient along the pair) and b (the pair
    difference) of the same increment: minmod, van Albada ab(a + b)/(a^2 + b^2), a (none) or 0
    (first order); 0 where they disagree in sign (an extremum)."""
    if limiter == LIM_NONE:
        return a
    if limiter == LIM_FIRST_ORDER or a * b <= 0.0:
        return 0.0
    if limiter == LIM_MINMOD:
        return a if abs(a) < abs(b) else b
    return a * b * (a + b) / (a * a + b * b)


@njit(cache=True, inline="always", fastmath=FAST)
def _cross_state(i, j, ex, ez, rij, zi, zj, du, dw, vx, vy, pe, va, g, h, interface):
    """(p_j, u_j - u_i) of a gas-water pair as i sees them: through the interface state of the
    acoustic Riemann problem along e, continued through the interface point in a bubble scene
    (``interface``) and reflected through the midpoint otherwise (module docstring)."""
    ul = vx[i] * ex + vy[i] * ez
    ur = vx[j] * ex + vy[j] * ez
    if interface:
        theta = 1.0 + g[DIST, j] / max(g[DIST, i], DIST_FLOOR * np.sqrt(va[i]), DIST_FLOOR_H * h)
        a = rij / theta
        b = rij - a
        uix = vx[i] + a * (g[URR, i] * ex + g[URZ, i] * ez)
        uiz = vy[i] + a * (g[UZR, i] * ex + g[UZZ, i] * ez)
        ul = uix * ex + uiz * ez
        ur -= b * (ex * (g[URR, j] * ex + g[URZ, j] * ez) + ez * (g[UZR, j] * ex + g[UZZ, j] * ez))
        pl = pe[i] + a * (g[PGR, i] * ex + g[PGZ, i] * ez)
        pr = pe[j] - b * (g[PGR, j] * ex + g[PGZ, j] * ez)
        pstar = (zj * pl + zi * pr + zi * zj * (ul - ur)) / (zi + zj)
        ustar = (zi * ul + zj * ur + pl - pr) / (zi + zj)
        # U* = i's own velocity there with the normal part u* (the phases slip)
        return (pe[i] + theta * (pstar - pe[i]), theta * (uix + (ustar - ul) * ex - vx[i]),
                theta * (uiz + (ustar - ul) * ez - vy[i]))
    pstar = (zj * pe[i] + zi * pe[j] + zi * zj * (ul - ur)) / (zi + zj)
    ustar = (zi * ul + zj * ur + pe[i] - pe[j]) / (zi + zj)
    # u_j -> 2 U* - u_i, U* = u* e + the mean tangential velocity
    tgx = 0.5 * (du + 2.0 * vx[i]) - 0.5 * (ul + ur) * ex
    tgz = 0.5 * (dw + 2.0 * vy[i]) - 0.5 * (ul + ur) * ez
    return 2.0 * pstar - pe[i], 2.0 * (ustar * ex + tgx) - 2.0 * vx[i], 2.0 * (ustar * ez + tgz) - 2.0 * vy[i]


@njit(cache=True, inline="always", fastmath=FAST)
def _riemann(i, j, dx, dz, rij, ex, ez, vdot, cbar, zi, zj, fv, same, d, g, limiter, shock_mach):
    """(visc, D term) of the Riemann dissipation of a pair: the dissipative pressure
    Z_i Z_j/(Z_i + Z_j)(U_L - U_R) over rho_i, and for a same-phase pair its density term, from the
    limited reconstructions of rho and u.e to the midpoint and the shock sensor (module docstring)."""
    dun = -vdot / rij  # (u_j - u_i).e
    jump_u = dun
    rdiff = 0.0
    if same:
        ai = rij * (ex * (g[URR, i] * ex + g[URZ, i] * ez) + ez * (g[UZR, i] * ex + g[UZZ, i] * ez))
        aj = rij * (ex * (g[URR, j] * ex + g[URZ, j] * ez) + ez * (g[UZR, j] * ex + g[UZZ, j] * ez))
        jump_u = dun - 0.5 * (limited(ai, dun, limiter) + limited(aj, dun, limiter))
        drho = d[j] - d[i]
        ai = -(g[DRR, i] * dx + g[DRZ, i] * dz)
        aj = -(g[DRR, j] * dx + g[DRZ, j] * dz)
        jump_rho = drho - 0.5 * (limited(ai, drho, limiter) + limited(aj, drho, limiter))
        # shock sensor: first order where the pair compresses faster than shock_mach c
        w = min(max(-dun, 0.0) / (shock_mach * cbar), 1.0)
        jump_rho += w * (drho - jump_rho)
        rdiff = 2.0 * d[i] * cbar * cbar * jump_rho / (zi + zj) * fv * rij
    # U_L - U_R = -jump_u; dissipative pressure Z_i Z_j / (Z_i + Z_j) (U_L - U_R)
    return 2.0 * zi * zj / (zi + zj) * jump_u / d[i], rdiff


@njit(cache=True, inline="always", fastmath=FAST)
def _artificial(i, j, dx, dz, r2, wx, wz, vdot, cbar, same, wall, d, g, h, prm):
    """(visc, D term) of the delta-SPH or Monaghan viscosity of a pair, alpha switched by
    ``prm.switch``, and for a same-phase pair the delta+ density diffusion term (module docstring)."""
    diff = 0.0
    if same:
        inv_r2 = 1.0 / r2
        psix = -2.0 * (d[j] - d[i]) * dx * inv_r2 - (g[DRR, i] + g[DRR, j])
        psiz = -2.0 * (d[j] - d[i]) * dz * inv_r2 - (g[DRZ, i] + g[DRZ, j])
        diff = cbar * (psix * wx + psiz * wz)
    alpha = prm.alpha
    if prm.switch:
        xi = 0.5 * (g[XI, i] + (g[XI, i] if wall else g[XI, j]))
        alpha = prm.alpha_min + (prm.alpha - prm.alpha_min) * xi
    if prm.scheme == MONAGHAN:
        mu = -h * vdot / (r2 + 0.01 * h * h)  # h (u_i - u_j).(x_i - x_j)/(r^2 + 0.01 h^2)
        visc = (alpha * cbar * mu - prm.beta * mu * mu) if mu < 0.0 else 0.0
    else:
        visc = -alpha * h * cbar * vdot / r2
    return visc * (2.0 * d[j] / (d[i] + d[j])), diff


@threads.kernel(fastmath=FAST)
def rates(n, ext, ph, kind, ptr, nbr, g, h, prm, skip):
    """Pass 2: time derivatives of the state rows (r, z, u_r, u_z, rho, e) of the real
    particles (P-2), as one (6, n) array; G from pass 1, ``prm`` a Params bundle (module
    docstring for every term); zero where ``skip`` (the quiet particles, solver/quiet.py)."""
    x, y, vx, vy, d, pe, ce, va = ext[X], ext[Z], ext[VX], ext[VZ], ext[RHO], ext[P], ext[C], ext[V]
    l00, l01, l10, l11 = g[L00], g[L01], g[L10], g[L11]
    p_b = prm.p_b
    out = np.empty((6, n))
    r2max = 4.0 * h * h
    for i in prange(n):
        if skip[i]:
            out[:, i] = 0.0
            continue
        g00 = g01 = g10 = g11 = 0.0  # sum (u_j - u_i)_a (grad W)_b V_j
        sx = sz = 0.0  # sum grad W V_j
        px = pz = 0.0  # sum (p_j - p_b) L_j grad W V_j
        tx = tz = 0.0  # sum (p_j - p_i) grad W V_j (the difference form, gas particles)
        zi = d[i] * ce[i]
        diff = 0.0  # delta-SPH density diffusion sum
        rdiff = 0.0  # Riemann density diffusion
        ax = az = 0.0
        heat = 0.0
        band = False  # a liquid particle with other-phase neighbours in a bubble scene
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            dx = x[i] - x[j]
            dz = y[i] - y[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            rij = np.sqrt(r2)
            fv = f(rij, h) * va[j]
            wx, wz = fv * dx, fv * dz
            pj = pe[j]
            du = vx[j] - vx[i]
            dw = vy[j] - vy[i]
            wall = kind[j] == WALL
            cross = ph[j] != ph[i] and not wall
            zj = d[j] * ce[j]
            ex, ez = -dx / rij, -dz / rij  # e = (x_j - x_i) / |x_ij|
            if cross:
                band = band or prm.interface
                pj, du, dw = _cross_state(i, j, ex, ez, rij, zi, zj, du, dw, vx, vy, pe, va, g, h, prm.interface)
            g00 += du * wx
            g01 += du * wz
            g10 += dw * wx
            g11 += dw * wz
            sx += wx
            sz += wz
            px += (pj - p_b) * (l00[j] * wx + l01[j] * wz)
            pz += (pj - p_b) * (l10[j] * wx + l11[j] * wz)
            tx += (pj - pe[i]) * wx
            tz += (pj - pe[i]) * wz
            cbar = 0.5 * (ce[i] + ce[j])
            same = not wall and ph[j] == ph[i]
            vdot = du * dx + dw * dz  # (u_j - u_i).(x_i - x_j) = -(u_j - u_i).(x_j - x_i)
            if cross:
                visc = 0.0  # the Riemann state carries the interface dissipation
            elif prm.scheme == RIEMANN:
                visc, dr = _riemann(i, j, dx, dz, rij, ex, ez, vdot, cbar, zi, zj, fv, same, d, g, prm.limiter,
                                    prm.shock_mach)
                rdiff -= dr
            else:
                visc, dd = _artificial(i, j, dx, dz, r2, wx, wz, vdot, cbar, same, wall, d, g, h, prm)
                diff += dd
            ax += visc * wx
            az += visc * wz
            heat += 0.5 * visc * (du * wx + dw * wz)
        div = l00[i] * g00 + l01[i] * g01 + l10[i] * g10 + l11[i] * g11
        if ph[i] == BUBBLE_GAS or band:
            gpx = l00[i] * tx + l01[i] * tz
            gpz = l10[i] * tx + l11[i] * tz
        else:
            gpx = (pe[i] - p_b) * (l00[i] * sx + l01[i] * sz) + px
            gpz = (pe[i] - p_b) * (l10[i] * sx + l11[i] * sz) + pz
        hoop = axis.hoop(x[i], vx[i], l00[i] * g00 + l01[i] * g01, prm.r_axis)
        out[0, i] = vx[i]
        out[1, i] = vy[i]
        out[2, i] = -gpx / d[i] + ax
        out[3, i] = -gpz / d[i] - prm.gravity + az
        out[4, i] = -d[i] * (div + hoop) + prm.delta * h * diff + rdiff
        out[5, i] = -pe[i] / d[i] * (div + hoop) + (heat if prm.heating else 0.0)
    return out
