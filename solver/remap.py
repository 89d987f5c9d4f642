"""1-D -> 2-D remap (``initial.remap``): the SPH run starts from the 1-D spherical tier's solution
at the moment its shock front reaches ``initial.remap.radius`` from the charge centre.

The near-charge stage -- GPa pressures, a shock a few cells thick, the products' first
expansion -- is the part of the run that needs the finest spacing and the shortest steps; in a
free field it is spherically symmetric, so the 1-D tier computes it at a resolution the particles
could not afford (``initial.remap.cells_per_radius``), the way UNDEX codes start a 2-D or 3-D run
from a 1-D one. For every particle of the built lattice at distance R = |x - x_c| from the charge
centre x_c = (0, z_c):

* material: detonation products (the charge's JWL, bubble 0) where R lies inside the 1-D
  products' outer node, water outside;
* rho, e and the radial velocity u: linear interpolation between the 1-D cell midpoints of the
  particle's own material (constant beyond the last midpoint of that material: beyond the 1-D
  window the water is undisturbed); u along (x - x_c)/R, so u_r = u r/R, u_z = u (z - z_c)/R;
* mass m = 2 pi rho r dx^2 (docs/method.md §1), the products' density scaled by one factor so that
  their mass is the charge's, as ``solver.build`` does for the detonated charge.

The model's clock starts at the 1-D time of that state; the gauge and bubble rows before it are
the 1-D tier's (``model.prelude``, written by solver.run before the SPH's own rows), so every
history starts at t = 0; their n_particles column counts the 1-D products cells.
"""

from __future__ import annotations

import numpy as np

from solver import eos


def _field(R: np.ndarray, products: np.ndarray, prof, values: np.ndarray) -> np.ndarray:
    """A 1-D cell field at the distances R: linear between the midpoints of the cells of each
    particle's own material (products or water), constant beyond that material's last midpoint."""
    inner = prof.products
    return np.where(products, np.interp(R, prof.r[inner], values[inner]), np.interp(R, prof.r[~inner], values[~inner]))


def _interior(model, z_c: float) -> float:
    """Distance from the charge centre (0, z_c) to the nearest sponge edge or wall of the model."""
    r_max, z_min, z_max = model.box
    w = model.sponge["width"] if model.sponge["walls"] else 0.0
    d = [r_max - w, z_max - w - z_c]
    if model.info["symmetry_factor"] == 1.0:
        d.append(z_c - z_min - w)
    return min(d)


def apply(model) -> None:
    """Put the 1-D state at the remap radius into ``model`` (module docstring): particle state,
    materials, masses, time; ``model.prelude`` the 1-D rows before it; ``model.info["remap"]``."""
    from solver.tiers import spherical

    case = model.case
    remap = case.initial.remap
    charge = case.charges[0]
    r0 = spherical.scene_of(case).radius
    if remap.radius <= r0:
        raise ValueError(f"initial.remap.radius: {remap.radius} m lies inside the charge (radius {r0:.4g} m)")
    reach = _interior(model, charge.z)
    if remap.radius >= reach:
        raise ValueError(f"initial.remap.radius: {remap.radius} m reaches the domain's boundary layers "
                         f"({reach:.4g} m from the charge to the nearest sponge or wall)")
    prof = spherical.state_at_shock_radius(case, remap.radius, cells_per_radius=round(remap.cells_per_radius))
    if prof.t >= case.time.t_end:
        raise ValueError(f"initial.remap.radius: the shock reaches {remap.radius} m at t = {prof.t:.4g} s, not before "
                         f"time.t_end = {case.time.t_end} s")
    P = model.parts
    R = np.hypot(P.r, P.z - charge.z)
    r_products = float(prof.nodes[int(np.count_nonzero(prof.products))])
    products = R < r_products
    rho, e, u = (_field(R, products, prof, v) for v in (prof.rho, prof.e, prof.u))
    dx = model.dx
    if not products.any():
        raise ValueError(f"initial.remap: no particle lies inside the products (radius {r_products:.4g} m) "
                         f"at dx = {dx:.4g} m; use a smaller dx or a larger remap radius")
    jwl = int(np.flatnonzero(model.mat_kind == eos.JWL)[0])
    mass = 2.0 * np.pi * rho * P.r * dx * dx
    scale = charge.mass / (model.info["symmetry_factor"] * float(mass[products].sum()))
    rho[products] *= scale
    mass[products] *= scale
    with np.errstate(invalid="ignore", divide="ignore"):
        direction_r = np.where(R > 0.0, P.r / R, 0.0)
        direction_z = np.where(R > 0.0, (P.z - charge.z) / R, 0.0)
    P.y[2], P.y[3], P.y[4], P.y[5] = u * direction_r, u * direction_z, rho, e
    P.m[:] = mass
    P.mat[:] = np.where(products, jwl, 0)  # row 0 of the material table is the water (solver.build)
    P.bubble[:] = np.where(products, 0, -1)
    model.t = float(prof.t)
    model.prelude = spherical.rows_before(case, prof.result, model.t)
    model.info["remap"] = {"radius": remap.radius, "time": float(prof.t), "front": float(prof.front),
                           "products_radius": r_products, "cells_per_radius": remap.cells_per_radius,
                           "products_density_scale": scale, "n_products": int(products.sum())}
