"""The fluid domain of an SPH model (docs/method.md §1, §7): its extent and its lattices.

* Extent (``extents``): explicit; or ``size = "auto"`` (``auto_domain``), with walls, sponge
  layers and, where the scene is symmetric about the plane through its charge
  (``mirror_plane``), that plane as a mirror; or a sphere around the bubbles with a far-field
  layer outside its radius (``far_field_layer``, solver/farfield.py), no walls.
* Lattices: the fluid's square lattice at cell centres (first column at r = dx/2, ``lattice``),
  and the fixed wall particles on the same lattice (``wall_lattice``).
"""

from __future__ import annotations

import math

import numpy as np

from solver.eos import charge_radius
from solver.tiers import empirical

# How far a wave travels before t_end (auto domain): at most AUTO_WAVE_SPEED_FACTOR c0 t_end for
# the bubbles' waves, and for a charge at most as far as its shock front, whose distance from the
# centre at t_end is the empirical tier's (solver.tiers.empirical.front_radius: Rice-Walsh speed of
# the Zamyshlyaev-Yakovlev peak) times FRONT_MARGIN, which covers that model's error against the
# 1-D tier (tests/solver/test_auto_domain.py). A reflected wave is slower than the front that made it.
AUTO_WAVE_SPEED_FACTOR = 1.25
FRONT_MARGIN = 1.1
SPONGE_CELLS = 10  # default sponge width in dx (docs/method.md §7, paper ref. [23])


def mirror_plane(case) -> float:
    """z of the symmetry plane used by the auto domain, NaN when the scene is not symmetric:
    a single charge (or bubble) and no gravity make the scene symmetric about z = z_charge."""
    bodies = [c.z for c in case.charges] + [b.z for b in case.bubbles]
    if len(bodies) == 1 and not case.environment.gravity:
        return float(bodies[0])
    return math.nan


def auto_domain(case, dx: float, z_m: float) -> tuple[float, float, float, float]:
    """Smallest domain in which no wave reflected from a boundary reaches a gauge before t_end.

    With c_w = AUTO_WAVE_SPEED_FACTOR c0 the distance a wave runs is D = c_w t_end. A wave from a
    source on the axis reflected by the cylinder r = R reaches a gauge at radius r_g after a path of
    at least 2R - r_g; by a plane z = Z, after the distance from the source's image,
    sqrt(r_g^2 + (2Z - z_s - z_g)^2). The reflecting surface is the inner edge of the sponge
    layer (conservative: the wall itself lies a sponge width further out). Each edge is also kept
    at least a sponge width plus 2h beyond every gauge and body. Returns (r_max, z_min, z_max,
    sponge)."""
    width = case.domain.sponge if case.domain.sponge is not None else SPONGE_CELLS * dx
    reach = max([AUTO_WAVE_SPEED_FACTOR * case.water.c0 * case.time.t_end]
                + [FRONT_MARGIN * empirical.front_radius(c.mass, case.time.t_end, case.water.rho0) for c in case.charges])
    h = case.resolution.h_factor * dx
    sources = [(c.z, charge_radius(c.mass)) for c in case.charges] + [(b.z, b.radius) for b in case.bubbles]
    gauges = [(g.r, g.z if math.isnan(z_m) else z_m + abs(g.z - z_m)) for g in case.gauges] or [(0.0, sources[0][0])]
    margin = width + 2.0 * h
    r_edge = max([(reach + rg) / 2.0 for rg, _ in gauges] + [rg + margin for rg, _ in gauges] + [4 * r for _, r in sources])
    top = max(
        [(zs + zg + math.sqrt(max(reach**2 - rg**2, 0.0))) / 2.0 for zs, _ in sources for rg, zg in gauges]
        + [zg + margin for _, zg in gauges]
        + [zs + 4 * r for zs, r in sources]
    )
    if math.isnan(z_m):
        bottom = min(
            [(zs + zg - math.sqrt(max(reach**2 - rg**2, 0.0))) / 2.0 for zs, _ in sources for rg, zg in gauges]
            + [zg - margin for _, zg in gauges]
            + [zs - 4 * r for zs, r in sources]
        )
        bottom -= width
    else:
        bottom = z_m
    r_max = dx * math.ceil((r_edge + width) / dx)
    z_min = bottom if not math.isnan(z_m) else z_m_round(bottom, dx, sources[0][0], down=True)
    z_max = z_m_round(top + width, dx, sources[0][0] if math.isnan(z_m) else z_m, down=False)
    return r_max, z_min, z_max, width


def z_m_round(z: float, dx: float, origin: float, down: bool) -> float:
    """Round z outward to a whole number of dx from ``origin`` (lattice aligned with the body)."""
    k = (z - origin) / dx
    return origin + dx * (math.floor(k) if down else math.ceil(k))


def lattice(dx: float, r_max: float, z_min: float, z_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centre lattice of the fluid box (docs/method.md §1)."""
    nr = int(round(r_max / dx))
    nz = int(round((z_max - z_min) / dx))
    r = (np.arange(nr) + 0.5) * dx
    z = z_min + (np.arange(nz) + 0.5) * dx
    rr, zz = np.meshgrid(r, z)
    return rr.ravel(), zz.ravel()


def wall_lattice(dx, h, r_max, z_min, z_max, walls) -> tuple[np.ndarray, np.ndarray]:
    """Fixed wall particles (docs/method.md §7), ceil(2h/dx) layers thick, on the lattice of the fluid;
    the bottom and top walls reach across the axis (r < 0) so that axis mirrors see them too."""
    layers = int(math.ceil(2.0 * h / dx))
    lo, hi = -layers * dx, r_max + (layers * dx if "outer" in walls else 0.0)
    rs = np.arange(lo + 0.5 * dx, hi, dx)
    nz = int(round((z_max - z_min) / dx))
    zs = z_min + (np.arange(nz) + 0.5) * dx
    out_r, out_z = [], []
    if "outer" in walls:
        rr, zz = np.meshgrid(r_max + (np.arange(layers) + 0.5) * dx, zs)
        out_r.append(rr.ravel())
        out_z.append(zz.ravel())
    for name, zrow in (("bottom", z_min - (np.arange(layers) + 0.5) * dx), ("top", z_max + (np.arange(layers) + 0.5) * dx)):
        if name in walls:
            rr, zz = np.meshgrid(rs, zrow)
            out_r.append(rr.ravel())
            out_z.append(zz.ravel())
    if not out_r:
        return np.empty(0), np.empty(0)
    return np.concatenate(out_r), np.concatenate(out_z)


def far_field_layer(case, dx: float) -> float:
    """Thickness of the far-field layer of a spherical domain (solver/farfield.py): the kernel
    support 2h, so that every particle inside the radius has all its neighbours, plus dx for the
    layer's own motion (it moves out with the bubble's growth and back)."""
    return 2.0 * case.resolution.h_factor * dx + dx


def extents(case, dx: float) -> tuple[float, float, float, float, float, list[str]]:
    """(r_max, z_min, z_max, sponge width, z_mirror, walls) of the fluid domain; for a spherical
    one its bounding box (``lattice`` keeps the points within the sphere), no walls, no sponge."""
    if case.domain.shape == "sphere":
        z_c = case.sphere_centre()
        reach = dx * math.ceil((case.domain.radius + far_field_layer(case, dx)) / dx)
        z_m = math.nan if case.domain.mirror_z is None else case.domain.mirror_z
        return reach, z_c - reach if math.isnan(z_m) else z_m, z_c + reach, 0.0, z_m, []
    if case.domain.size == "auto":
        z_m = mirror_plane(case)
        r_max, z_min, z_max, width = auto_domain(case, dx, z_m)
        walls = ["outer", "top"] + ([] if not math.isnan(z_m) else ["bottom"])
        return r_max, z_min, z_max, width, z_m, walls
    d = case.domain
    width = d.sponge if d.sponge is not None else SPONGE_CELLS * dx
    return d.r_max, d.z_min, d.z_max, width, math.nan if d.mirror_z is None else d.mirror_z, list(d.walls)
