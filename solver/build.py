"""``build(case)``: assemble a Model with only what the scene needs (docs/method.md §1, §6-8).

* Resolution: ``dx`` or the smallest charge/bubble radius over ``particles_per_radius``;
  h = h_factor dx.
* Materials: water (Mie-Grueneisen with a charge, Tait with bubbles, unless the case says), one
  JWL material for the charges, one polytropic material per bubble (its own p_g0, rho_g0).
* Domain (solver/domain.py): explicit, or ``size = "auto"``, with walls, sponge layers and, where
  the scene is symmetric about the plane through its charge, that plane as a mirror; or a sphere
  around the bubbles with a far-field layer outside its radius, no walls.
* Initial state: square lattice at cell centres (first column at r = dx/2), ring mass
  m = 2 pi rho r dx^2 (docs/method.md §1); water at the hydrostatic pressure (with gravity) or the
  ambient pressure at the charge depth (without), its density from the inverse EOS; TNT products at
  e0 and the density that makes the discrete charge mass exact (instantaneous constant-volume
  detonation, p ~ 8.4 GPa at rho0); gas at (rho_g0, p_g0) in the cells nearest its centre whose
  volume is nearest its sphere's (``GasCells``).
* A symmetry plane halves the simulated scene; totals (mass, energy, bubble volume) are reported
  for the whole scene (``info["symmetry_factor"]`` = 2).
"""

from __future__ import annotations

import math

import numpy as np

from solver import eos, remap, sponge
from solver.domain import extents, lattice, wall_lattice
from solver.eos import charge_radius
from solver.model import Model, Particles
from solver.tiers import ambient_pressure, bubble_names

TAIT_DENSITY_VARIATION = 0.02  # allowed |rho/rho0 - 1| of Tait water in the bubble stage


def spacing(case) -> float:
    """Particle spacing dx of the case (``resolution.dx`` or radius / particles_per_radius)."""
    if case.resolution.dx is not None:
        return case.resolution.dx
    radii = [charge_radius(c.mass) for c in case.charges] + [b.radius for b in case.bubbles]
    return min(radii) / case.resolution.particles_per_radius


def tait_sound_speed(case) -> float:
    """Artificial sound speed of Tait water (docs/method.md §8, P-7), unless the case gives one.

    Rule: the water's density must vary by at most TAIT_DENSITY_VARIATION (2 %) under the largest
    pressure difference of the scene, dp = max(p_g0) - p_inf, i.e. c0^2 >= dp / (0.02 rho0), and
    the flow must stay weakly compressible, c0 >= 10 u_max with the Rayleigh estimate
    u_max = sqrt(2 dp / (3 rho0)); the larger of the two, never above the real sound speed."""
    if case.water.tait_c0 is not None:
        return case.water.tait_c0
    rho0 = case.water.rho0
    p_inf = float(ambient_pressure(case, 0.0))
    dp = max([b.pressure for b in case.bubbles] + [p_inf]) - p_inf
    c = max(math.sqrt(max(dp, 1.0) / (TAIT_DENSITY_VARIATION * rho0)), 10.0 * math.sqrt(2.0 * dp / (3.0 * rho0)))
    return min(c, case.water.c0)


def materials(case, p_ref: float) -> tuple[np.ndarray, np.ndarray, dict]:
    """Material table: row 0 water, then the JWL products (if any charge), then one polytropic
    gas per bubble. Returns (kinds, params, index) with index = {"water", "jwl", "bubbles"}."""
    kinds, pars = [], []

    def add(kind, values):
        par = np.zeros(eos.NPAR)
        par[: len(values)] = values
        kinds.append(kind)
        pars.append(par)
        return len(kinds) - 1

    water_eos = case.water.eos
    if water_eos == "auto":
        water_eos = "mie-gruneisen" if case.charges else "tait"
    if water_eos == "mie-gruneisen":
        par = eos.WATER_MG.copy()
        par[0], par[1] = case.water.rho0, case.water.c0
        index = {"water": add(eos.MIE_GRUNEISEN, par)}
    else:
        index = {"water": add(eos.TAIT, [case.water.rho0, tait_sound_speed(case), eos.TAIT_GAMMA, p_ref])}
    p_cav = case.water.cavitation_pressure
    pars[index["water"]][eos.CAVITATION] = -np.inf if p_cav is None else p_cav
    if case.charges:
        index["jwl"] = add(eos.JWL, eos.TNT_JWL)
    index["bubbles"] = [add(eos.POLYTROPIC, [b.density, b.pressure, b.gamma]) for b in case.bubbles]
    return np.array(kinds, np.int64), np.array(pars), index


def cavitation_of(kinds: np.ndarray, pars: np.ndarray) -> np.ndarray:
    """Each material's p_cav for the SPH (solver/cavitation.py: by the water's local mean), taken
    out of its EOS parameters, whose per-value cut-off (eos.pressure) the 1-D tier's cells keep."""
    water = (kinds == eos.TAIT) | (kinds == eos.MIE_GRUNEISEN)
    out = np.where(water, pars[:, eos.CAVITATION], -np.inf)
    pars[water, eos.CAVITATION] = -np.inf
    return out


def build(case) -> Model:
    """Assemble the model of a validated case (see the module docstring)."""
    dx = spacing(case)
    h = case.resolution.h_factor * dx
    gravity = case.environment.g if case.environment.gravity else 0.0
    p_ref = float(ambient_pressure(case, 0.0))
    r_max, z_min, z_max, width, z_m, walls = extents(case, dx)
    kinds, pars, index = materials(case, p_ref)
    cavitation = cavitation_of(kinds, pars)
    r, z, sphere = _fluid_lattice(case, dx, r_max, z_min, z_max)
    gas = [GasCells(case, b, dx) for b in case.bubbles]
    mat, bubble = _bodies(case, r, z, index, dx, gas)
    rho, e = _initial_state(case, r, z, mat, bubble, dx, z_m, kinds, pars, index, p_ref, gravity)
    n = r.shape[0]
    m = 2.0 * np.pi * rho * r * dx * dx
    y = np.ascontiguousarray(np.stack([r, z, np.zeros(n), np.zeros(n), rho, e]))
    parts = Particles(y=y, m=m, p=np.zeros(n), c=np.zeros(n), mat=mat, bubble=bubble)

    wr, wz = wall_lattice(dx, h, r_max, z_min, z_max, walls)
    pad = 2.0 * h + 4 * dx
    info = {
        "dx": dx,
        "h": h,
        "domain": {"r_max": r_max, "z_min": z_min, "z_max": z_max, "sponge": width, "walls": walls,
                   "z_mirror": None if math.isnan(z_m) else z_m, "size": case.domain.size,
                   "shape": case.domain.shape, **({"sphere": sphere} if sphere else {})},
        "n_fluid": int(n),
        "n_wall": int(wr.shape[0]),
        "charge_density": [float(rho[bubble == k][0]) for k in range(len(case.charges))],
        "bubble_volume_ratio": [g.ratio for g in gas],
        "symmetry_factor": 1.0 if math.isnan(z_m) else 2.0,
        "water_eos": "tait" if kinds[index["water"]] == eos.TAIT else "mie-gruneisen",
        "integrator": case.integrator(),
    }
    c_water = case.water.c0
    if kinds[index["water"]] == eos.TAIT:
        c_water = info["tait_c0"] = float(pars[index["water"]][1])
    model = Model(
        case=case,
        parts=parts,
        dx=dx,
        h=h,
        mat_kind=kinds,
        mat_par=pars,
        cavitation=cavitation,
        wall_r=wr,
        wall_z=wz,
        wall_mat=np.full(wr.shape[0], index["water"], np.int64),
        grid_box=(-pad, z_min - pad, r_max + pad, z_max + pad),
        z_mirror=z_m,
        box=(r_max, z_min, z_max),
        sponge={"width": width, "walls": walls, "velocity": case.domain.sponge_velocity,
                "far_field": case.domain.sponge_far_field, "c": c_water,
                "sigma_max": sponge.strength(c_water, width)},
        gravity=gravity,
        p_ref=p_ref,
        gauges=_gauges(case, z_m, sphere, r_max, z_min, z_max),
        bubble_names=bubble_names(case) + [f"charge{k}" for k in range(len(case.charges))],
        info=info,
        sphere=sphere,
    )
    if case.initial.remap is not None:
        remap.apply(model)
    return model


def _fluid_lattice(case, dx, r_max, z_min, z_max):
    """(r, z, sphere) of the fluid particles: the lattice of the box, or of the far-field sphere
    (its particles within the layer's outer radius r_max, ``extents``) with its radius and centre."""
    r, z = lattice(dx, r_max, z_min, z_max)
    if case.domain.shape != "sphere":
        return r, z, None
    sphere = {"radius": case.domain.radius, "z_c": case.sphere_centre()}
    inside = np.hypot(r, z - sphere["z_c"]) < r_max
    return r[inside], z[inside], sphere


def _bodies(case, r, z, index, dx, gas):
    """(material, body) of each particle: the charges' products where their spheres hold the
    particle's centre, the bubbles' gas in their cells ``gas`` (``GasCells``),
    water elsewhere (body -1)."""
    mat = np.full(r.shape[0], index["water"], np.int64)
    bubble = np.full(r.shape[0], -1, np.int64)
    for k, c in enumerate(case.charges):
        inside = r**2 + (z - c.z) ** 2 < charge_radius(c.mass) ** 2
        mat[inside] = index["jwl"]
        bubble[inside] = k
    for k, cells in enumerate(gas):
        inside = cells.holds(r, z)
        mat[inside] = index["bubbles"][k]
        bubble[inside] = k
    if not np.any(bubble >= 0):
        raise ValueError(
            f"resolution: dx = {dx:.4g} m puts no particle inside any charge or bubble; use a smaller dx"
        )
    return mat, bubble


def bubble_volume_ratios(case, dx: float) -> list[float]:
    """V_d / (4/3 pi R^3) per bubble: the volume of the lattice cells that hold its gas
    (``GasCells``; both halves with a symmetry plane) over its sphere's."""
    return [GasCells(case, b, dx).ratio for b in case.bubbles]


class GasCells:
    """The lattice cells that start a bubble's gas: the cells nearest its centre whose volume sum
    2 pi r dx^2 is nearest the sphere's 4/3 pi R^3, the gas taking the case's density and pressure
    in them (docs/method.md §1). Every cell strictly nearer the centre than the farthest gas cell
    is gas; of the cells tied at that distance, those farthest from the axis join first (the
    lower row first where two rows tie), so that gas grows on the equator before the poles (gas
    cells on the axis at the pole made rebounds blow up, docs/method.md §1). The ball of the
    centres inside R is one of the candidates, so the start is never further from the case's
    volume than that rule. The whole balls either side of the sphere's volume are found by
    bisection on d^2, counted row by row (the first n cells of a row, r_i = (i + 1/2) dx, hold
    pi n^2 dx^3), so a volume costs one operation per row (solver.accuracy and service.checks ask
    it of candidate spacings down to a micrometre). Distances are in cells, with the centre's
    offset from the rows snapped to 1/SNAP of a cell: every d^2 is an exact binary fraction, so
    ties are exact and the cells do not depend on the last bits of dx."""

    SNAP = 1024  # the centre's position in cells is a multiple of 1/SNAP (exact squares below 2^53)

    def __init__(self, case, b, dx: float):
        _, z_min, z_max, _, z_m, _ = extents(case, dx)
        reach = 2.0 * b.radius / dx + 3.0  # in cells
        nz = int(round((z_max - z_min) / dx))
        centre = round((b.z - z_min) / dx * self.SNAP) / self.SNAP  # in cells from z_min
        self.rows = np.arange(max(math.floor(centre - reach), 0), min(math.ceil(centre + reach) + 1, nz))
        self.z_min, self.dx = z_min, dx
        self.dz2 = (self.rows + 0.5 - centre) ** 2  # in cells^2, exact
        self.sym = 1.0 if math.isnan(z_m) else 2.0
        v0 = 4.0 / 3.0 * np.pi * b.radius**3
        below, above = _turn(lambda s: self.ball(s)[1] > v0, 0.0, (2.0 * b.radius / dx + 2.0) ** 2)
        (n_lo, v_lo), (n_hi, _) = self.ball(below), self.ball(above)
        # the cells at the one distance between the balls (a row's next cell, n_lo), farthest column first, then row
        tied = np.flatnonzero(n_hi > n_lo)
        tied = tied[np.lexsort((tied, -n_lo[tied]))]
        grown = np.cumsum(np.pi * (2.0 * n_lo[tied] + 1.0)) * dx**3 * self.sym
        volumes = v_lo + np.concatenate(([0.0], grown))  # with the first 0, 1, ... of them
        k = min(int(np.searchsorted(volumes, v0)), volumes.size - 1)  # all of them: a body cut by the domain
        if k > 0 and volumes[k - 1] > 0.0 and v0 - volumes[k - 1] <= volumes[k] - v0:
            k -= 1
        self.n = n_lo.copy()
        self.n[tied[:k]] += 1
        self.volume = float(volumes[k])
        self.sphere = v0
        self.ratio = self.volume / v0  # the start's volume over the sphere's

    def ball(self, s: float) -> tuple[np.ndarray, float]:
        """(cells per row with (i + 1/2)^2 + dz^2 < s, s and dz in cells; their volume)."""
        dz2 = self.dz2

        def inside(i):
            return (i + 0.5) ** 2 + dz2 < s

        n = np.maximum(np.ceil(np.sqrt(np.maximum(s - dz2, 0.0)) - 0.5), 0.0)
        n = (n + inside(n) - ((n > 0) & ~inside(n - 1))).astype(np.int64)
        return n, float(np.sum(np.pi * n.astype(float) ** 2)) * self.dx**3 * self.sym

    def holds(self, r: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Whether each lattice particle at (r, z) is one of the gas cells, by its lattice indices."""
        i = np.rint(r / self.dx - 0.5).astype(np.int64)
        j = np.rint((z - self.z_min) / self.dx - 0.5).astype(np.int64)
        row = j - self.rows[0]
        near = (row >= 0) & (row < self.rows.shape[0])
        out = np.zeros(r.shape[0], bool)
        out[near] = i[near] < self.n[row[near]]
        return out


def _turn(pred, lo: float, hi: float) -> tuple[float, float]:
    """(lo, hi) a float apart around where a monotone ``pred`` turns true (false at lo, true at
    hi), by bisection."""
    while True:
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            return lo, hi
        lo, hi = (lo, mid) if pred(mid) else (mid, hi)


def _initial_state(case, r, z, mat, bubble, dx, z_m, kinds, pars, index, p_ref, gravity):
    """(rho, e) at rest: water at its hydrostatic pressure by the inverse EOS, the products at the
    charge mass over the volume their particles cover, the gas at the bubbles' densities."""
    water = mat == index["water"]
    rho = np.empty(r.shape[0])
    e = np.zeros(r.shape[0])
    p_water = p_ref - case.water.rho0 * gravity * z
    rho[water] = _inverse(kinds[index["water"]], pars[index["water"]], p_water[water])
    for k, c in enumerate(case.charges):
        # The lattice cells whose centres lie inside the sphere cover a volume V_d that differs from
        # the sphere's by a few per cent at ten particles per radius (by tens of per cent at three).
        # The products get the density W / V_d so that the charge mass, and with e0 its energy,
        # are exact; their pressure then differs from 8.4 GPa by the same few per cent.
        body = bubble == k
        v_d = float(np.sum(2.0 * np.pi * r[body] * dx * dx)) * (2.0 if not math.isnan(z_m) else 1.0)
        rho[body] = c.mass / v_d
        e[body] = eos.TNT_E0
    for k, b in enumerate(case.bubbles):
        rho[mat == index["bubbles"][k]] = b.density
    return rho, e


def _gauges(case, z_m, sphere, r_max, z_min, z_max) -> dict:
    """The gauges as the probes read them: names and positions, folded across the mirror plane."""
    gz = np.array([g.z if math.isnan(z_m) else z_m + abs(g.z - z_m) for g in case.gauges])
    for g, zg in zip(case.gauges, gz):
        if sphere is None and not (0.0 <= g.r <= r_max and z_min <= zg <= z_max):
            raise ValueError(f"gauges: gauge '{g.name}' at ({g.r}, {g.z}) lies outside the domain")
    return {"name": [g.name for g in case.gauges], "r": np.array([g.r for g in case.gauges], float),
            "z": gz.astype(float)}


def _inverse(kind: int, par: np.ndarray, p: np.ndarray) -> np.ndarray:
    """rho(p, e = 0) for an array of initial pressures, solved once per distinct value (a
    hydrostatic lattice has one pressure per row)."""
    uniq, inv = np.unique(p, return_inverse=True)
    return np.array([eos.density(kind, par, float(q), 0.0) for q in uniq])[inv]
