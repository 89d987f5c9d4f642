"""The far field of the bubbles' own volume history, and the boundary layer that imposes it.

Each bubble k is a monopole source of volume V_k(t) at its centroid x_k. Outside the bubbles the
water moves as a compact source in linear acoustics makes it, with the incompressible near-field
kinetic term kept (Lamb, Hydrodynamics §§ 280, 292; Keller & Miksis 1980 build their equation on
the same outgoing wave):

    u(x, t) = sum_k [V_k'(tau_k) / (4 pi d_k^2) + V_k''(tau_k) / (4 pi d_k c)] e_k,
    p(x, t) = p_inf(z) + rho0 sum_k V_k''(tau_k) / (4 pi d_k) - rho0 |u_inc|^2 / 2,

d_k = |x - x_k|, e_k = (x - x_k) / d_k, tau_k = t - (d_k - R_k) / c the retarded time (R_k the
equivalent radius (3 V_k / 4 pi)^(1/3)), u_inc the first, incompressible part of u. For one bubble
and c -> infinity, p at r = R_d is the finite-sphere Rayleigh-Plesset boundary pressure
p_d = p_inf + rho [(R^2 R'' + 2 R R'^2) / R_d - R^4 R'^2 / (2 R_d^4)] (V' = 4 pi R^2 R',
V'' = 4 pi (R^2 R'' + 2 R R'^2)): the water inside a sphere whose boundary follows it moves as in
unbounded water, whatever R_d. The term V''/(4 pi d c) of u is the outgoing wave's velocity
(p' = rho0 c u' far from the source): with it the boundary passes the bubble's acoustic pulses out
instead of reflecting them. Several bubbles: the superposition of their monopoles (their dipoles,
from buoyant or Bjerknes translation, fall off as d^-3 and are left out).

V_k' and V_k'' at tau come from the least-squares quadratic through the recorded volumes within
``window``/2 of tau (one-sided where tau is within window/2 of 0 or of the present), and are 0 for
tau <= 0: the bubbles rest before t = 0, so nothing has reached a point before its distance over c.

``Model.far_field`` holds the history (times ``t``, volumes ``v``, one column per bubble), recorded
after every step and checkpointed. Users of it: the spherical domain (``domain.shape = "sphere"``),
whose particles beyond ``radius`` form a layer of 2h + dx whose velocity, density and energy are
set to this field after every step (``impose``; the integrator leaves them alone within the step,
``Boundary.freeze``), with the renormalisation rows of a full lattice (they lack neighbours
outside, ``Boundary.lattice_rows``) and no shifting; and the far-field sponge target of a box
(``domain.sponge_far_field``, solver/sponge.py), which takes the total volume's V'' at the
sponge's inner edge with a long window (SPONGE_WINDOW) so that it relaxes only the slow part.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from solver import bubbles, eos, threads

# Fit window of the spherical boundary's volume derivatives, s: long against the period of the
# volume sum's step-to-step noise (split/merge, particle noise), which a shorter window passes to
# the boundary's V'' and feeds back as a ringing of the whole sphere (docs/method.md §7, §8;
# benchmarks/bubble_reflection.txt: shorter windows do not remove the sphere's reflection of the
# collapse pulse either); short against the cycle (ms).
BOUNDARY_WINDOW = 1.0e-4
# Window of the far-field sponge target, s: longer than the bubble's acoustic pulses (tens of us)
# so that the sponge absorbs them, short against its cycle (ms).
SPONGE_WINDOW = 2.0e-4


@njit(cache=True)
def derivatives(ts, vs, tau, window):
    """(V'(tau), V''(tau)) of the samples (ts increasing, vs) by the least-squares quadratic through
    those within window/2 of tau; (0, 0) for tau <= 0 or with fewer than 3 samples there."""
    if tau <= 0.0:
        return 0.0, 0.0
    half = 0.5 * window
    lo = np.searchsorted(ts, tau - half)
    hi = np.searchsorted(ts, tau + half, side="right")
    if hi - lo < 3:
        return 0.0, 0.0
    # normal equations in s = (t - tau) / half, for conditioning
    s0 = s1 = s2 = s3 = s4 = b0 = b1 = b2 = 0.0
    for q in range(lo, hi):
        s = (ts[q] - tau) / half
        v = vs[q]
        s0 += 1.0
        s1 += s
        s2 += s * s
        s3 += s * s * s
        s4 += s * s * s * s
        b0 += v
        b1 += v * s
        b2 += v * s * s
    # solve [[s0 s1 s2] [s1 s2 s3] [s2 s3 s4]] (a0, a1, a2) = (b0, b1, b2) for a1, a2 (Cramer)
    det = s0 * (s2 * s4 - s3 * s3) - s1 * (s1 * s4 - s3 * s2) + s2 * (s1 * s3 - s2 * s2)
    if det <= 1.0e-12 * s0 * s0 * s0:
        return 0.0, 0.0
    a1 = (s0 * (b1 * s4 - s3 * b2) - b0 * (s1 * s4 - s3 * s2) + s2 * (s1 * b2 - b1 * s2)) / det
    a2 = (s0 * (s2 * b2 - b1 * s3) - s1 * (s1 * b2 - b1 * s2) + b0 * (s1 * s3 - s2 * s2)) / det
    return a1 / half, 2.0 * a2 / (half * half)


@threads.kernel()
def field(r, z, t, ts, vs, zb, rb, window, c, rho0, p_ref, gravity):
    """Pressure and velocity (p, u_r, u_z) of the far field (module docstring) at the points (r, z)
    at time t, from the volume history (ts, vs[:, k]) of the bubbles at (0, zb[k]) with equivalent
    radii rb[k]; p_inf(z) = p_ref - rho0 g z."""
    n = r.shape[0]
    p = np.empty(n)
    ur = np.empty(n)
    uz = np.empty(n)
    four_pi = 4.0 * math.pi
    for i in prange(n):
        pi_ = p_ref - rho0 * gravity * z[i]
        ar = az = 0.0  # u, all of it
        ir = iz = 0.0  # its incompressible part
        for k in range(zb.shape[0]):
            dz = z[i] - zb[k]
            d = math.sqrt(r[i] * r[i] + dz * dz)
            q, qd = derivatives(ts, vs[:, k], t - max(d - rb[k], 0.0) / c, window)
            ui = q / (four_pi * d * d)
            ua = ui + qd / (four_pi * d * c)
            ir += ui * r[i] / d
            iz += ui * dz / d
            ar += ua * r[i] / d
            az += ua * dz / d
            pi_ += rho0 * qd / (four_pi * d)
        p[i] = pi_ - 0.5 * rho0 * (ir * ir + iz * iz)
        ur[i] = ar
        uz[i] = az
    return p, ur, uz


def record(model, t: float) -> dict:
    """Append the bubbles' volumes (bubbles.bodies, whole bodies across a symmetry plane) at
    time t to ``model.far_field`` and drop the samples older than any retarded time still needed
    (the domain's diagonal over c, plus a sponge window). Returns the bubble rows."""
    hist = model.far_field
    rows = bubbles.bodies(model)
    v = rows["volume"][None, :-1]
    hist["t"] = np.append(hist["t"], t)
    hist["v"] = np.concatenate([hist["v"].reshape(-1, v.shape[1]), v])
    r_max, z_min, z_max = model.box
    keep = hist["t"] >= t - (math.hypot(r_max, z_max - z_min) / model.sponge["c"] + SPONGE_WINDOW)
    hist["t"], hist["v"] = hist["t"][keep], hist["v"][keep]
    return rows


def sponge_amplitude(model, t_ret: float) -> float:
    """A = rho0 V''(t_ret) / (4 pi) of the total gas volume, with the sponge's long window: the
    far-field sponge target p_inf(z) + A / |x - x_c| (solver/sponge.py)."""
    hist = model.far_field
    _, vdd = derivatives(hist["t"], np.ascontiguousarray(hist["v"].sum(axis=1)), t_ret, SPONGE_WINDOW)
    return model.case.water.rho0 * vdd / (4.0 * math.pi)


class Boundary:
    """The far-field layer of a spherical domain: the particles at distance >= ``radius`` from
    (0, z_c). ``mask`` is taken at the start of every step (particles are added, removed and
    reordered between steps)."""

    def __init__(self, model):
        sph = model.sphere
        self.model = model
        self.radius, self.z_c = sph["radius"], sph["z_c"]
        self.idx = np.zeros(0, np.int64)

    def update(self) -> None:
        P = self.model.parts
        self.idx = np.flatnonzero(np.hypot(P.r, P.z - self.z_c) >= self.radius)

    def freeze(self, rates: np.ndarray) -> None:
        """No change of velocity, density or energy of the layer within a step (it moves with the
        velocity it was given)."""
        rates[2:, self.idx] = 0.0

    def lattice_rows(self, g: np.ndarray, l_wall: float) -> None:
        """The layer's rows of pass 1 (solver/gradients.py): L of a full lattice, no density or velocity
        gradient (the field varies on the scale of the bubble, not of h); set before the mirrors
        copy them."""
        g[:, self.idx] = 0.0
        g[0, self.idx] = l_wall  # L00
        g[3, self.idx] = l_wall  # L11

    def impose(self, t: float, rows: dict) -> None:
        """Velocity, density (inverse EOS of the far-field pressure, e = 0) and energy of the layer
        at time t, the model's state after the step, whose bubble rows (``record``) are ``rows``."""
        self.update()  # split/merge may have renumbered the particles since the step began
        m = self.model
        P, idx = m.parts, self.idx
        hist = m.far_field
        vol = rows["volume"][:-1]
        zb = np.nan_to_num(rows["centroid_z"][:-1], nan=self.z_c)
        rb = (3.0 * vol / (4.0 * math.pi)) ** (1.0 / 3.0)
        p, ur, uz = field(P.r[idx], P.z[idx], t, hist["t"], np.ascontiguousarray(hist["v"]), zb, rb,
                          BOUNDARY_WINDOW, m.sponge["c"], m.case.water.rho0, m.p_ref, m.gravity)
        P.y[2, idx] = ur
        P.y[3, idx] = uz
        P.y[4, idx] = _densities(m.mat_kind[0], m.mat_par[0], p)  # material 0 is the water (solver/build.py)
        P.y[5, idx] = 0.0


@njit(cache=True)
def _densities(kind, par, p):
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        out[i] = eos.density(kind, par, p[i], 0.0)
    return out
