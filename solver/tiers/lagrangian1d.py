"""A 1-D Lagrangian, cell-centred Godunov scheme for the compressible Euler equations in planar,
cylindrical or spherical symmetry: the numerics of the ``model = "1d"`` tier
(solver/tiers/spherical.py), for any materials of ``solver.eos``.

Cells i = 0..n-1 lie between nodes r_i < r_{i+1}; each keeps its mass m_i (exact, no mass crosses
a node), its momentum m_i u_i and its total energy m_i E_i, E = e + u^2/2. Node 0 is a reflecting
wall (the centre); node n, the edge of the active window, is a wall at rest too: beyond it the
cells hold the undisturbed outer state at rest, and the window grows (``cells1d.grow_window``)
before any wave can reach it, so the wall and the water beyond agree (u* = 0 either way) while
no energy can leak through the edge. With A(r) = 1, 2 pi r, 4 pi r^2 (planar, cylindrical,
spherical) and (u*_j, p*_j) the solution of the Riemann problem at node j (Godunov's Lagrangian
scheme; Maire et al., SIAM J. Sci. Comput. 29, 2007, in several dimensions):

    dr_j/dt = u*_j,      rho_i = m_i / V(r_i, r_{i+1}),
    d(m u)_i/dt = -[A_{i+1} (p*_{i+1} - p_i) - A_i (p*_i - p_i)],
    d(m E)_i/dt = -[F_{i+1} - F_i],   F_j = A_j p*_j u*_j.

The momentum equation is the cell integral of -dp/dr dV = -d(A p) + p dA with the geometric
source p dA taken at the cell pressure; written as differences p* - p_i, it leaves a uniform
state at rest exactly at rest. The energy equation is in flux form with the same (p*, u*) as the
node motion, so the sum of m E changes only by F_0 and F_n, both zero at the walls: total
energy is conserved to round-off, whatever the momentum source. A material interface is a node
and stays one.

Reconstruction: MUSCL on the primitive u and p (continuous across a contact, so across the
material interface too) with a minmod slope between cell midpoints; the node's left and right
states are the two cells' faces, the ghosts beyond the walls the mirror images (u -> -u). The
impedances (rho c and rho s below) are the cells' own at the start of the step, first order: in
smooth flow the face jumps are O(dx^2) and u*, p* are the weighted means to that order whatever
the impedance; at a captured shock the jump conditions come from the conservative update, not
from the solver. Time: SSP-RK2 (Shu & Osher 1988, Heun form); dt = CFL min(dr_i/c_i).

The pieces: the node solver (the two-shock Riemann approximation of Dukowicz 1985) in
solver/tiers/riemann1d.py; the cells' geometry, the window's growth and the merging of thin
water cells (conserving mass, momentum and total energy) in solver/tiers/cells1d.py; what each
state records (front, inner material, totals, gauges) in solver/tiers/probes1d.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from solver import eos
# Re-exported (noqa): the geometries, the record columns and the node solver, with which callers
# build grids, read a run's rows and test the solver (lg.SPHERICAL, lg.T, lg.riemann, ...).
from solver.tiers.cells1d import (DISTURBED, MARGIN, PLANAR, SPHERICAL, area, grow_window,  # noqa: F401
                                  merge_thin, volume)
from solver.tiers.probes1d import (DT, ENERGY, FRONT_R, INNER_P_MAX, INNER_P_MEAN, INNER_VOLUME,  # noqa: F401
                                   MASS, N_ACTIVE, N_COLUMNS, T, record)
from solver.tiers.riemann1d import riemann, shock_slope, wave_pressure

CFL = 0.5  # SSP-RK2 with a MUSCL-minmod reconstruction is TVD up to 1/2 (Harten's condition)

# Return codes of ``advance``.
DONE, FULL, FRONT, NEED_CELLS, FAILED = 0, 1, 2, 3, 4


@njit(cache=True)
def _minmod(a, b):
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


@njit(cache=True)
def _primitives(n, geometry, rn, m, mom, et, mat, kinds, pars, x, u, p, z, q, impedances):
    """Cell midpoints x, velocity u, pressure p of cells 0..n-1 and, if ``impedances``, z = rho c
    and q = rho s. Returns min(dr/c) (0 without impedances), NaN where a cell is inverted or its
    state is not finite."""
    dtc = math.inf if impedances else 0.0
    for i in range(n):
        dr = rn[i + 1] - rn[i]
        vol = volume(geometry, rn[i], rn[i + 1])
        if not (dr > 0.0 and vol > 0.0):
            return math.nan
        rho = m[i] / vol
        ui = mom[i] / m[i]
        e = et[i] / m[i] - 0.5 * ui * ui
        k = mat[i]
        pi = eos.pressure(kinds[k], pars[k], rho, e)
        if not math.isfinite(pi):
            return math.nan
        x[i] = 0.5 * (rn[i] + rn[i + 1])
        u[i] = ui
        p[i] = pi
        if impedances:
            ci = eos.sound_speed(kinds[k], pars[k], rho, e)
            if not math.isfinite(ci):
                return math.nan
            z[i] = rho * ci
            q[i] = rho * shock_slope(kinds[k], pars[k], rho, ci, pi)
            dtc = min(dtc, dr / ci)
    return dtc


@njit(cache=True)
def _rates(n, geometry, rn, x, u, p, z, q, us, dmom, det):
    """Node velocities us (n + 1) and the cells' momentum and energy rates (module docstring)."""
    uf = np.empty((2, n))  # face values: [0] at the cell's left node, [1] at its right node
    pf = np.empty((2, n))
    for i in range(n):
        if i == 0:  # mirror ghost beyond the centre
            xl, ul, pl = -x[0], -u[0], p[0]
        else:
            xl, ul, pl = x[i - 1], u[i - 1], p[i - 1]
        if i == n - 1:  # mirror ghost beyond the window's edge
            xr, ur, pr = 2.0 * rn[n] - x[i], -u[i], p[i]
        else:
            xr, ur, pr = x[i + 1], u[i + 1], p[i + 1]
        su = _minmod((u[i] - ul) / (x[i] - xl), (ur - u[i]) / (xr - x[i]))
        sp = _minmod((p[i] - pl) / (x[i] - xl), (pr - p[i]) / (xr - x[i]))
        uf[0, i] = u[i] + su * (rn[i] - x[i])
        uf[1, i] = u[i] + su * (rn[i + 1] - x[i])
        pf[0, i] = p[i] + sp * (rn[i] - x[i])
        pf[1, i] = p[i] + sp * (rn[i + 1] - x[i])
    ps = np.empty(n + 1)
    flux = np.empty(n + 1)
    # Nodes 0 and n: walls, u* = 0 and p* on the inner cell's wave curve.
    us[0] = 0.0
    ps[0] = wave_pressure(0.0, uf[0, 0], pf[0, 0], z[0], q[0], -1.0)
    for j in range(1, n):
        us[j], ps[j] = riemann(uf[1, j - 1], pf[1, j - 1], z[j - 1], q[j - 1], uf[0, j], pf[0, j], z[j], q[j])
    us[n] = 0.0
    ps[n] = wave_pressure(0.0, uf[1, n - 1], pf[1, n - 1], z[n - 1], q[n - 1], 1.0)
    for j in range(n + 1):
        flux[j] = area(geometry, rn[j]) * ps[j] * us[j]
    for i in range(n):
        a0, a1 = area(geometry, rn[i]), area(geometry, rn[i + 1])
        dmom[i] = -(a1 * (ps[i + 1] - p[i]) - a0 * (ps[i] - p[i]))
        det[i] = flux[i] - flux[i + 1]


@njit(cache=True)
def advance(geometry, kinds, pars, rn, m, mom, et, mat, n, n_inner, grow, h, outer_mat, outer_rho, outer_p,
            outer_c, p_min, cfl, t, dt, t_stop, r_stop, max_steps, gauges, rec, record_first):
    """Step from t towards t_stop (the last step lands on it), writing one record row (columns
    above) per state into ``rec``: the start state if ``record_first``, then every step's end.
    Stops at t_stop (DONE), when ``rec`` is full (FULL), when the front passes r_stop (FRONT),
    after max_steps steps (DONE, t < t_stop), when the window must grow past the arrays
    (NEED_CELLS) or at an inverted or non-finite cell (FAILED). ``grow``: whether the window may
    grow (MARGIN cells at a time, up to the arrays' size); ``dt``: the last step's (recorded with
    a pending state). Returns (code, t, dt, n, rows written, steps taken, whether the current
    state still lacks its record row)."""
    cap = m.size
    x, u, p, z, q = np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap)
    us, us1 = np.empty(cap + 1), np.empty(cap + 1)
    dmom, det, dmom1, det1 = np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap)
    rn0, mom0, et0 = np.empty(cap + 1), np.empty(cap), np.empty(cap)
    u_tol = DISTURBED * outer_c
    rows, steps, pending = 0, 0, record_first
    while True:
        if grow:
            n_new = grow_window(n, cap, mom, m, u_tol)
            if n_new < 0:
                return NEED_CELLS, t, dt, n, rows, steps, pending
            n = n_new
        dtc = _primitives(n, geometry, rn, m, mom, et, mat, kinds, pars, x, u, p, z, q, True)
        if not math.isfinite(dtc):
            return FAILED, t, dt, n, rows, steps, pending
        if pending:
            record(rec[rows], t, dt, n, n_inner, geometry, rn, m, et, x, p, outer_p, p_min, gauges)
            rows += 1
            pending = False
        if t >= t_stop or steps >= max_steps:
            return DONE, t, dt, n, rows, steps, pending
        if rows >= rec.shape[0]:
            return FULL, t, dt, n, rows, steps, pending
        if rows > 0 and rec[rows - 1, FRONT_R] >= r_stop:
            return FRONT, t, dt, n, rows, steps, pending
        dt = cfl * dtc
        last = t + 1.01 * dt >= t_stop  # land on t_stop, without a sliver of a step after
        if last:
            dt = t_stop - t
        rn0[: n + 1] = rn[: n + 1]
        mom0[:n] = mom[:n]
        et0[:n] = et[:n]
        _rates(n, geometry, rn, x, u, p, z, q, us1, dmom1, det1)
        for j in range(n + 1):
            rn[j] = rn0[j] + dt * us1[j]
        for i in range(n):
            mom[i] = mom0[i] + dt * dmom1[i]
            et[i] = et0[i] + dt * det1[i]
        # the second stage keeps the step's impedances (they set only the dissipation)
        if not math.isfinite(_primitives(n, geometry, rn, m, mom, et, mat, kinds, pars, x, u, p, z, q, False)):
            return FAILED, t, dt, n, rows, steps, pending
        _rates(n, geometry, rn, x, u, p, z, q, us, dmom, det)
        # SSP-RK2, u^{n+1} = (u^n + u^(1) + dt L(u^(1)))/2, as one increment of u^n (one rounding).
        for j in range(n + 1):
            rn[j] = rn0[j] + 0.5 * dt * (us1[j] + us[j])
        for i in range(n):
            mom[i] = mom0[i] + 0.5 * dt * (dmom1[i] + dmom[i])
            et[i] = et0[i] + 0.5 * dt * (det1[i] + det[i])
        t = t_stop if last else t + dt
        steps += 1
        pending = True
        n = merge_thin(n, n_inner, geometry, rn, m, mom, et, mat, h, outer_mat, outer_rho)


@dataclass
class Grid:
    """The state of a 1-D run: node radii ``rn`` (capacity + 1), cell mass, momentum, total energy
    and material index (capacity); cells 0..n-1 are active, cells n_inner.. are the outer
    material. Cells beyond the window hold the outer state at rest on nodes of spacing ``h``.
    ``kinds``/``pars``: the material table (solver.eos); ``outer``: material index, density and
    pressure of the outer state."""

    geometry: int
    kinds: np.ndarray
    pars: np.ndarray
    rn: np.ndarray
    m: np.ndarray
    mom: np.ndarray
    et: np.ndarray
    mat: np.ndarray
    n: int
    n_inner: int
    h: float
    outer: tuple[int, float, float]
    grow: bool = True
    t: float = 0.0
    dt: float = 0.0  # the last step's
    steps: int = 0
    pending: bool = True  # the current state has no record row yet
    outer_c: float = field(init=False)  # sound speed of the outer state

    def __post_init__(self):
        k, rho, _ = self.outer
        self.outer_c = eos.sound_speed(int(self.kinds[k]), self.pars[k], rho, 0.0)

    @classmethod
    def from_cells(cls, geometry, kinds, pars, nodes, rho, u, e, mat, n_inner, h, outer, n_active=None, grow=True):
        """A grid from node radii and cell density, velocity, specific internal energy and
        material; ``n_active`` (default all cells) of them start active."""
        nodes = np.asarray(nodes, float)
        m = np.asarray(rho, float) * volume(geometry, nodes[:-1], nodes[1:])
        u = np.asarray(u, float)
        return cls(geometry, np.asarray(kinds, np.int64), np.asarray(pars, float), nodes.copy(), m, m * u,
                   m * (np.asarray(e, float) + 0.5 * u * u), np.asarray(mat, np.int64),
                   m.size if n_active is None else n_active, n_inner, h, outer, grow)

    @property
    def capacity(self) -> int:
        return self.m.size

    def extend(self, extra: int) -> None:
        """Append ``extra`` cells of the outer state at rest, spacing h, beyond the arrays."""
        k, rho, _ = self.outer
        nodes = self.rn[-1] + self.h * np.arange(1, extra + 1)
        vol = volume(self.geometry, np.concatenate([[self.rn[-1]], nodes[:-1]]), nodes)
        self.rn = np.concatenate([self.rn, nodes])
        self.m = np.concatenate([self.m, rho * vol])
        self.mom = np.concatenate([self.mom, np.zeros(extra)])
        self.et = np.concatenate([self.et, np.zeros(extra)])
        self.mat = np.concatenate([self.mat, np.full(extra, k, np.int64)])

    def state(self) -> dict[str, np.ndarray]:
        """Profiles of the active cells: midpoint ``r``, ``nodes`` (n + 1), ``rho``, ``u``, ``e``,
        ``p``, ``c``, ``material``."""
        n = self.n
        x, u, p, z, q = (np.empty(n) for _ in range(5))
        _primitives(n, self.geometry, self.rn, self.m, self.mom, self.et, self.mat, self.kinds, self.pars,
                    x, u, p, z, q, True)
        rn = self.rn[: n + 1].copy()
        rho = self.m[:n] / volume(self.geometry, rn[:-1], rn[1:])
        e = self.et[:n] / self.m[:n] - 0.5 * u * u
        return {"r": x, "nodes": rn, "rho": rho, "u": u, "e": e, "p": p, "c": z / rho, "material": self.mat[:n].copy()}

    def advance(self, t_stop, gauges=(), max_rows=4096, r_stop=math.inf, max_steps=2**62, p_min=0.0):
        """Step towards t_stop (growing the arrays as the window needs) until t_stop, ``max_rows``
        record rows, the front past r_stop or ``max_steps`` steps. Returns (code, rows): code
        DONE, FULL, FRONT or FAILED; rows (k, N_COLUMNS + len(gauges)), the column constants above.
        ``p_min``: the excess pressure below which no front is reported."""
        gauges = np.asarray(gauges, float)
        out = [np.empty((0, N_COLUMNS + gauges.size))]
        taken = 0
        while True:
            room = max_rows - sum(len(r) for r in out)
            if room == 0:
                return FULL, np.concatenate(out)
            rec = np.empty((room, N_COLUMNS + gauges.size))
            code, self.t, self.dt, self.n, k, s, self.pending = advance(
                self.geometry, self.kinds, self.pars, self.rn, self.m, self.mom, self.et, self.mat, self.n,
                self.n_inner, self.grow, self.h, *self.outer, self.outer_c, p_min, CFL, self.t, self.dt, t_stop, r_stop,
                max_steps - taken, gauges, rec, self.pending)
            out.append(rec[:k])
            self.steps += s
            taken += s
            if code != NEED_CELLS:
                return code, np.concatenate(out)
            self.extend(max(self.capacity, 4 * MARGIN))
