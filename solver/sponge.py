"""Sponge layers next to the walls (docs/method.md §7): their strength, where a point lies in
them, the relaxation kernel, and the far-field target they relax the water to.

A layer of width L_s along each sponged wall (outer, bottom, top) relaxes the water towards an
ambient state with rate sigma = sigma_max s^2, s in [0, 1] the depth into the layer (0 at its
inner edge, 1 at the wall), sigma_max = SPONGE_STRENGTH c / L_s. The ambient state is the
hydrostatic pressure, plus with ``cases.schema.Domain.sponge_far_field`` the monopole far field
A / |x - x_c| of the bubbles' total volume history (solver/farfield.py)."""

import math

import numpy as np
from numba import njit, prange

from solver import bubbles, eos, farfield

# sigma_max = SPONGE_STRENGTH c / L_s: chosen by tests/solver/test_sponge.py, which measures the
# reflected/incident amplitude for a plane pulse (see its docstring).
SPONGE_STRENGTH = 6.0
WALLS = ("outer", "bottom", "top")


def strength(c: float, width: float) -> float:
    """sigma_max = SPONGE_STRENGTH c / L_s, in 1/s (0 without a layer)."""
    return SPONGE_STRENGTH * c / width if width > 0 else 0.0


@njit(cache=True)
def depth(r, z, r_max, z_min, z_max, width, walls):
    """Signed distance past the sponge's inner edge, in metres (largest over the sponged walls;
    negative inside the interior). ``walls`` flags (outer, bottom, top)."""
    d = -np.inf
    if walls[0]:
        d = max(d, r - (r_max - width))
    if walls[1]:
        d = max(d, (z_min + width) - z)
    if walls[2]:
        d = max(d, z - (z_max - width))
    return d


@njit(cache=True)
def relax(y, mat, mat_kind, mat_par, dt, r_max, z_min, z_max, width, walls, sigma_max, p_ref, rho_ref, gravity,
          velocity, amp, z_c):
    """Relax u -> 0 and (rho, e) -> the ambient state inside the layers with the exact factor
    exp(-sigma dt), unconditionally stable (docs/method.md §7). The ambient state is the
    hydrostatic pressure p_ref - rho_ref g z plus amp / |x - x_c| (x_c = (0, z_c)), with e = 0.
    ``velocity`` False leaves u alone (the pressure-release layer of
    ``cases.schema.Domain.sponge_velocity``)."""
    for i in prange(y.shape[1]):
        k = mat_kind[mat[i]]
        if eos.is_gas(k):
            continue
        s = depth(y[0, i], y[1, i], r_max, z_min, z_max, width, walls) / width
        if s <= 0.0:
            continue
        s = min(s, 1.0)
        fac = math.exp(-sigma_max * s * s * dt)
        p_amb = p_ref - rho_ref * gravity * y[1, i]
        if amp != 0.0:
            p_amb += amp / math.sqrt(y[0, i] ** 2 + (y[1, i] - z_c) ** 2)
        rho_amb = eos.density(k, mat_par[mat[i]], p_amb, 0.0)
        if velocity:
            y[2, i] *= fac
            y[3, i] *= fac
        y[4, i] = rho_amb + (y[4, i] - rho_amb) * fac
        y[5, i] *= fac


class Layers:
    """The sponge layers of a model (``Model.sponge``), applied after each full step."""

    def __init__(self, model):
        self.model = model
        sp = model.sponge
        self.walls = np.array([w in sp["walls"] for w in WALLS])
        self.active = sp["width"] > 0.0 and bool(sp["walls"])

    def apply(self, y: np.ndarray, t: float, dt: float) -> None:
        """Relax the state rows ``y`` (of the model's particles, at time ``t``) over ``dt``."""
        m, sp = self.model, self.model.sponge
        amp, z_c = self.target(t)
        relax(y, m.parts.mat, m.mat_kind, m.mat_par, dt, m.box[0], m.box[1], m.box[2], sp["width"], self.walls,
              sp["sigma_max"], m.p_ref, m.case.water.rho0, m.gravity, sp["velocity"], amp, z_c)

    def target(self, t: float) -> tuple[float, float]:
        """(A, z_c) of the far-field target p_inf(z) + A / |x - x_c|: farfield.sponge_amplitude of
        the total gas volume history (all bubbles, both halves with a mirror plane), at the
        retarded time t - r_e / c with r_e the distance from x_c = (0, z_c) to the nearest point
        of the layers' inner edges and z_c the gas's centroid (bubbles.bodies: the symmetry
        plane where there is one). (0, 0) without ``sponge_far_field``. ``t``: the time of the
        model's particle state."""
        m = self.model
        if not m.sponge["far_field"]:
            return 0.0, 0.0
        rows = bubbles.bodies(m)
        z_c = float(np.nan_to_num(rows["centroid_z"][-1]))
        return farfield.sponge_amplitude(m, t - self.edge_distance(z_c) / m.sponge["c"]), z_c

    def edge_distance(self, z_c: float) -> float:
        """Distance from (0, z_c) to the nearest point of the layers' inner edges."""
        m = self.model
        w = m.sponge["width"]
        r_max, z_min, z_max = m.box
        d = []
        if self.walls[0]:
            d.append(r_max - w)
        if self.walls[1]:
            d.append(z_c - (z_min + w))
        if self.walls[2]:
            d.append(z_max - w - z_c)
        return max(min(d), 0.0)
