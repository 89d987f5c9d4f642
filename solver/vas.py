"""Volume adaptive scheme (docs/method.md §9, P-10): split and merge of gas particles.

Checked for every gas particle (bubble gas and JWL detonation products) at the end of each step,
on the state after shifting and sponge, with V = m / (2 pi r rho) (P-9) and V0 = dx^2:

* **Split** when V_m >= alpha_split V0: four daughters at (r_m +- a_r, z_m +- a_z), a = sqrt(V_m)/4
  (P-10), with ring masses m_d = 2 pi rho_m (V_m/4) r_d = m_m r_d / (4 r_m) (they sum to m_m;
  the outer pair is given m_m/2 minus the inner pair's mass so the sum holds to round-off),
  u_d = u_m, e_d = e_m, same material and bubble,
  p_d = p_m + <grad p>^L_m . (x_d - x_m) with P-10's operator <grad p>^L_m = L_m sum_j (p_j - p_m)
  grad_m W_mj V_j (the difference form of P-3, exact for a linear field), rho_d = EOS^-1(p_d, e_m).
  In a bubble scene the sum runs over the mother's own phase with that phase's L (pass 1,
  solver/gradients.py, in its interface mode, rows PGR, PGZ): the water's pressure next to a bubble is not the gas's
  field, and with it in the sum a split at the interface changed the bubble's volume sum m/rho.
  Two guards, both documented choices of this project:
  - a_r = min(a, r_m/2) (and a_z = min(a, (z_m - z_mirror)/2) next to a symmetry plane): no
    daughter at r <= 0 (docs/method.md §9) or across the plane; the masses still sum to m_m because the
    offsets stay symmetric;
  - |rho_d / rho_m - 1| <= VAS_DAUGHTER_DENSITY_LIMIT (0.2): a limiter on the reconstruction, active
    only where the pressure changes by more than ~25 % over a quarter particle spacing (a shock in
    the gas); it bounds every daughter's area to V_m/4 / 1.2 <= V_d <= 1.2 V_m/4;
  - a mother closer than EDGE_GAP dx (1/4) to the axis or to the symmetry plane waits for the
    flow to carry her off it: her daughters would stand less than dx/4 apart, and pairs that
    close put 1/r^2 (16 x the lattice's) into the delta-term and viscosity of the next step
    (docs/method.md §9).
* **Merge** when V < alpha_merge V0 with the nearest real gas neighbour of the same bubble
  (within the kernel support) that is not splitting and for which the merged area stays below
  alpha_split V0: mass-weighted position, velocity, density and energy, m = m1 + m2, p = EOS(rho, e)
  (P-10). Candidates claim partners in index order, so each particle takes part in at most one
  merge per step; a candidate whose partner was taken waits for the next step.

No cycling (the open point of docs/method.md §9, settled in ``cases.schema.VAS``): daughters are born
with V_d >= alpha_split V0 / 4.8 > alpha_merge V0 and a merged particle with V < alpha_split V0,
so only the flow itself moves a particle from one threshold to the other, and a particle leaves
the band [alpha_merge, alpha_split) V0 only between the end of one step and the next check, or
when no partner qualifies (tests/solver/test_vas.py checks the band at birth and that a second
pass does nothing; tests/solver/test_bubble.py holds the band measurement over a bubble cycle).

Conserved exactly (to round-off): total mass; sum m u (axial momentum, and the radial sum);
sum m e; sum m z. A merge also keeps sum m r; a split moves it to m_m (r_m + a_r^2 / r_m), the
mass centroid that the P-10 masses (m_d proportional to r_d) give the ring cell the mother stood
for. Kinetic energy is kept by a split and reduced by a merge (the relative motion of the pair is
lost, a perfectly inelastic collision). P-10's mass-weighted merge density makes the merged
volume m/rho slightly smaller than m1/rho1 + m2/rho2, by w1 w2 (eps1 - eps2)^2 of it to second
order (w = mass fractions, eps = relative density deviations): 0.25 % for partners 10 % apart.

The kernels are serial: they loop over the particles that cross a threshold in a step, a handful,
where a parallel loop costs more to start than it saves and compiles several times slower
(benchmarks/cold_start.txt).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from cases.schema import VAS_DAUGHTER_DENSITY_LIMIT
from solver import eos, gradients
from solver.ghosts import P, RHO, V, X, Z
from solver.kernel import f
from solver.model import Model, Particles

EDGE_GAP = 0.25  # dx: no split of a mother nearer the axis or the symmetry plane (module docstring)


class Params(NamedTuple):
    """What split and merge read of the scene: the case's thresholds (cases.schema.VAS), the
    lattice, the materials and the symmetry plane, fixed for a run."""

    alpha_split: float
    alpha_merge: float
    dx: float  # V0 = dx^2
    h: float
    z_mirror: float  # nan without a symmetry plane
    gas_mat: np.ndarray  # bool per material: eos.is_gas of its kind
    mat_kind: np.ndarray
    mat_par: np.ndarray
    same_phase: bool  # a bubble scene: the daughters' pressure gradient is the gas's own

    @classmethod
    def of(cls, model: Model, h: float) -> Params | None:
        """The model's parameters; None where the case switches the scheme off."""
        vas = model.case.numerics.vas
        if not vas.enabled:
            return None
        return cls(vas.alpha_split, vas.alpha_merge, model.dx, h, model.z_mirror,
                   np.asarray([eos.is_gas(k) for k in model.mat_kind]), model.mat_kind, model.mat_par,
                   bool(model.case.bubbles))


def adapt(parts: Particles, stage, params: Params) -> tuple[Particles, tuple[int, int]]:
    """Split and merge the gas particles ``parts`` (see the module docstring); returns the new
    particles and (splits, merges). ``stage(y)`` gives the extended arrays and neighbour lists of
    the state rows ``y`` (step.Stage, its EOS refresh included); it is called only where some
    particle crosses a threshold, and then the particles returned are new arrays (the caller's
    lists are stale), else ``parts`` itself is returned."""
    v0 = params.dx * params.dx
    gas = params.gas_mat[parts.mat]
    area = parts.area
    edge = np.minimum(parts.r, np.inf if np.isnan(params.z_mirror) else parts.z - params.z_mirror)
    split = gas & (area >= params.alpha_split * v0) & (edge >= EDGE_GAP * params.dx)
    small = gas & (area < params.alpha_merge * v0)
    if not (split.any() or small.any()):
        return parts, (0, 0)
    st = stage(parts.y)
    s_idx = np.flatnonzero(split)
    m_idx = np.flatnonzero(small & ~split)
    pairs = np.empty((0, 2), np.int64)
    if m_idx.size:
        partner = merge_partners(m_idx, parts.n, st.ext, st.ptr, st.nbr, parts.bubble, split,
                                 parts.m, parts.y, params.h, params.alpha_split * v0)
        pairs = claim_pairs(m_idx, partner, parts.n)
    out = apply(parts, s_idx, pairs, st, params.h, params.mat_kind, params.mat_par, params.z_mirror,
                params.same_phase)
    return out, (int(s_idx.size), int(pairs.shape[0]))


def apply(parts: Particles, s_idx: np.ndarray, pairs: np.ndarray, stage, h: float, mat_kind, mat_par,
          z_mirror: float, same_phase: bool) -> Particles:
    """New particle arrays: the mothers ``s_idx`` replaced by their daughters, each pair (i, j) of
    ``pairs`` merged into i's slot and j removed. Mothers and merge pairs must be disjoint.
    ``same_phase`` (bubble scenes): the daughters' pressure gradient is the gas's own (module
    docstring)."""
    y, m, p, c = parts.y.copy(), parts.m.copy(), parts.p.copy(), parts.c.copy()
    if pairs.shape[0]:
        merge(pairs, y, m, p, c, parts.mat, mat_kind, mat_par)
    keep = np.ones(parts.n, np.bool_)
    keep[s_idx] = False
    keep[pairs[:, 1]] = False
    out = Particles(y=y[:, keep], m=m[keep], p=p[keep], c=c[keep], mat=parts.mat[keep], bubble=parts.bubble[keep])
    if s_idx.size == 0:
        return out
    g, _ = gradients.renormalise(stage.n, stage.ext, stage.ph, stage.kind, stage.ptr, stage.nbr, h, False, same_phase)
    if same_phase:
        gpr, gpz = g[gradients.PGR, s_idx], g[gradients.PGZ, s_idx]
    else:
        gpr, gpz = pressure_gradient(s_idx, stage.ext, stage.ptr, stage.nbr, g[gradients.L00], g[gradients.L01],
                                     g[gradients.L10], g[gradients.L11], h)
    yd, md, pd, cd = daughters(s_idx, parts.y, parts.m, parts.mat, gpr, gpz, mat_kind, mat_par, z_mirror,
                               VAS_DAUGHTER_DENSITY_LIMIT)
    four = np.repeat(s_idx, 4)
    return Particles(
        y=np.ascontiguousarray(np.concatenate([out.y, yd], axis=1)),
        m=np.concatenate([out.m, md]),
        p=np.concatenate([out.p, pd]),
        c=np.concatenate([out.c, cd]),
        mat=np.concatenate([out.mat, parts.mat[four]]),
        bubble=np.concatenate([out.bubble, parts.bubble[four]]),
    )


@njit(cache=True)
def pressure_gradient(idx, ext, ptr, nbr, l00, l01, l10, l11, h):
    """<grad p>^L_i = L_i sum_j (p_j - p_i) grad_i W_ij V_j for the particles ``idx`` (P-10 with
    the renormalised operator of P-3), over all neighbours within 2h (real, mirror, wall)."""
    k = idx.shape[0]
    gr = np.empty(k)
    gz = np.empty(k)
    r2max = 4.0 * h * h
    for q in range(k):
        i = idx[q]
        ax = 0.0
        az = 0.0
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            dx = ext[X, i] - ext[X, j]
            dz = ext[Z, i] - ext[Z, j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            fv = f(math.sqrt(r2), h) * ext[V, j] * (ext[P, j] - ext[P, i])
            ax += fv * dx
            az += fv * dz
        gr[q] = l00[i] * ax + l01[i] * az
        gz[q] = l10[i] * ax + l11[i] * az
    return gr, gz


@njit(cache=True)
def daughters(idx, y, m, mat, gpr, gpz, mat_kind, mat_par, z_mirror, limit):
    """The four daughters of each mother ``idx[q]`` (P-10, module docstring): state rows (6, 4k),
    masses, pressures and sound speeds, daughters of mother q at columns 4q .. 4q + 3."""
    k = idx.shape[0]
    yd = np.empty((6, 4 * k))
    md = np.empty(4 * k)
    pd = np.empty(4 * k)
    cd = np.empty(4 * k)
    plane = not np.isnan(z_mirror)
    for q in range(k):
        i = idx[q]
        kind = mat_kind[mat[i]]
        par = mat_par[mat[i]]
        r, z, rho, e = y[0, i], y[1, i], y[4, i], y[5, i]
        a = math.sqrt(m[i] / (2.0 * np.pi * r * rho)) / 4.0
        ar = min(a, 0.5 * r)
        az = min(a, 0.5 * (z - z_mirror)) if plane else a
        p_m = eos.pressure(kind, par, rho, e)
        m_in = 0.25 * m[i] * (r - ar) / r
        m_out = 0.5 * m[i] - m_in
        for s in range(4):
            col = 4 * q + s
            sr = -1.0 if s < 2 else 1.0
            sz = -1.0 if s % 2 == 0 else 1.0
            rho_d = eos.density(kind, par, p_m + gpr[q] * sr * ar + gpz[q] * sz * az, e)
            rho_d = min(max(rho_d, rho / (1.0 + limit)), rho * (1.0 + limit))
            yd[0, col] = r + sr * ar
            yd[1, col] = z + sz * az
            yd[2, col] = y[2, i]
            yd[3, col] = y[3, i]
            yd[4, col] = rho_d
            yd[5, col] = e
            md[col] = m_in if s < 2 else m_out
            pd[col] = eos.pressure(kind, par, rho_d, e)
            cd[col] = eos.sound_speed(kind, par, rho_d, e)
    return yd, md, pd, cd


@njit(cache=True)
def merge_partners(cand, n, ext, ptr, nbr, bubble, busy, m, y, h, v_max):
    """For each merge candidate, the nearest real particle of the same bubble within 2h that is
    not ``busy`` (splitting) and whose merge with the candidate gives an area below ``v_max``;
    -1 where there is none."""
    out = np.full(cand.shape[0], -1, np.int64)
    r2max = 4.0 * h * h
    for q in range(cand.shape[0]):
        i = cand[q]
        best = r2max
        for s in range(ptr[i], ptr[i + 1]):
            j = nbr[s]
            if j >= n or bubble[j] != bubble[i] or busy[j]:
                continue
            r2 = (ext[X, i] - ext[X, j]) ** 2 + (ext[Z, i] - ext[Z, j]) ** 2
            if r2 >= best:
                continue
            mm = m[i] + m[j]
            rr = (m[i] * y[0, i] + m[j] * y[0, j]) / mm
            rho = (m[i] * y[4, i] + m[j] * y[4, j]) / mm
            if mm / (2.0 * np.pi * rr * rho) >= v_max:
                continue
            best = r2
            out[q] = j
    return out


@njit(cache=True)
def claim_pairs(cand, partner, n):
    """Pairs (i, j) in candidate order, each particle in at most one pair (a serial pass over the
    few candidates of a step)."""
    used = np.zeros(n, np.bool_)
    pairs = np.empty((cand.shape[0], 2), np.int64)
    k = 0
    for q in range(cand.shape[0]):
        i, j = cand[q], partner[q]
        if j < 0 or used[i] or used[j]:
            continue
        used[i] = True
        used[j] = True
        pairs[k, 0] = i
        pairs[k, 1] = j
        k += 1
    return pairs[:k]


@njit(cache=True)
def merge(pairs, y, m, p, c, mat, mat_kind, mat_par):
    """Merge each pair (i, j) into slot i (P-10): mass-weighted r, z, u, rho, e; m = m_i + m_j;
    p = EOS(rho, e). Slot j is left for the caller to drop."""
    for q in range(pairs.shape[0]):
        i, j = pairs[q, 0], pairs[q, 1]
        mm = m[i] + m[j]
        wi = m[i] / mm
        wj = m[j] / mm
        for row in range(6):
            y[row, i] = wi * y[row, i] + wj * y[row, j]
        m[i] = mm
        kind = mat_kind[mat[i]]
        par = mat_par[mat[i]]
        p[i] = eos.pressure(kind, par, y[4, i], y[5, i])
        c[i] = eos.sound_speed(kind, par, y[4, i], y[5, i])
