"""What is known of a case before it runs: how big it is, what would fail it at once, and what its
results will have to warn about.

``assess(case_json, max_particles)`` runs where the solver may be imported (the API's helper
process, ``service.app.Estimator``): it dry-builds the case (``solver.build``, as a worker
would) and estimates its size. ``refusals(estimate, limits)`` (no solver needed) turns the size
into the reasons a server refuses it. ``model_warnings(model)`` is shared with the run itself,
which writes the same warnings into its results.

The estimate of an SPH case is its built particle count, its time steps and its wall time on
this machine (``solver.cost``: the steps from the time-step rule applied to the scene's fast tier,
the throughput from a timed probe once per process, plus the measured dry build), that of a 1-D
case ``solver.cost.one_d_wall_time``, and for every model the expected error band of its results
(``solver.accuracy``, from the committed benchmarks).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import cases
from cases.schema import VAPOUR_PRESSURE

# Wall seconds per output row of the fast tiers, an upper bound: benchmarks/tiers_table.txt has
# the ODE tier write bubble-single's 4001 rows (benchmarks/tiers_tolerance.txt) in 0.04-0.06 s,
# ~12 us a row; the empirical tier, a closed form, is cheaper (0.003 s for its case).
TIER_ROW_S = 1.0e-4
BYTES_PER_VALUE = 8 * 4  # float64, held about four times over (buffers, blocks, the zarr write)
VARIABLES = {"gauges": 1, "bubbles": 5, "diagnostics": 9}  # solver/sink.py: variables per column


@dataclass(frozen=True)
class Limits:
    """What a server takes (``service.settings.Settings`` holds its own)."""

    max_particles: int
    max_memory_bytes: int
    max_values: int
    max_snapshots: int
    max_wall_s: float


def rows(case) -> dict[str, tuple[float, int]]:
    """(rows, columns) of each result group the run will write, as floats (a case may ask for
    more rows than an integer can be turned into a float for). Every model writes gauge rows at
    ``output.gauge_dt``; all but the empirical fits bubble rows (a charge's products count as a
    bubble), and all but the fits and the bubble ODEs diagnostics at ``output.diagnostics_dt``."""
    from solver.sink import TIME_RTOL  # (only ``assess`` calls this, where the solver is imported)

    out, t_end = {}, case.time.t_end
    samples = _count(t_end / case.output.gauge_dt * (1 + TIME_RTOL))
    bodies = len(case.bubbles) + len(case.charges)
    diagnostics_dt = case.output.diagnostics_dt or 10.0 * case.output.gauge_dt
    out["gauges"] = (samples, len(case.gauges))
    out["bubbles"] = (0.0 if case.model == "empirical" else samples, VARIABLES["bubbles"] * (bodies + 1))
    out["diagnostics"] = (0.0 if case.model in ("empirical", "ode") else _count(t_end / diagnostics_dt),
                          VARIABLES["diagnostics"])
    return out


def _count(intervals: float) -> float:
    """Samples of a series of ``intervals`` intervals, floor + 1, as a float: infinite for an
    interval so short that the quotient overflowed (a 1e-320 s sampling interval)."""
    return math.floor(intervals) + 1.0 if math.isfinite(intervals) else math.inf


def bodies(case) -> list[tuple[str, float, float]]:
    """(field, z, radius) of every charge and bubble of a case."""
    from solver.eos import charge_radius

    return ([(f"charges.{k}", c.z, charge_radius(c.mass)) for k, c in enumerate(case.charges)]
            + [(f"bubbles.{k}", b.z, b.radius) for k, b in enumerate(case.bubbles)])


def body_errors(case) -> list[tuple[str, str]]:
    """Charges and bubbles that overlap (the later one would take the common particles, and the
    earlier one's mass and energy with them), and, in an explicit SPH box, those not inside it:
    a body must fit within r_max and [z_min, z_max], or be centred on the symmetry plane
    ``domain.mirror_z`` (its mirror image is the other half); otherwise part of it is silently
    cut off."""
    errors, found = [], bodies(case)
    for i, (a, za, ra) in enumerate(found):
        for b, zb, rb in found[i + 1:]:
            if abs(za - zb) < ra + rb:
                errors.append((b, f"overlaps {a}: centres {abs(za - zb):.4g} m apart, radii {ra:.4g} and {rb:.4g} m; "
                                  "bodies must not overlap"))
    d = case.domain
    if case.model != "sph" or d.size != "explicit" or d.shape != "box":
        return errors
    for field, z, radius in found:
        if radius > d.r_max:
            errors.append((field, f"radius {radius:.4g} m is larger than domain.r_max = {d.r_max} m: the body must lie "
                                  "inside the domain"))
        on_plane = d.mirror_z is not None and z == d.mirror_z
        if (z - radius < d.z_min and not on_plane) or z + radius > d.z_max:
            errors.append((field, f"spans z = {z - radius:.4g} to {z + radius:.4g} m, not inside the domain's "
                                  f"[{d.z_min}, {d.z_max}] m" + (f" (or centred on the symmetry plane domain.mirror_z "
                                  f"= {d.mirror_z})" if d.mirror_z is not None else "")))
    return errors


def scene_errors(case) -> list[tuple[str, str]]:
    """Mistakes of a validated case that no model can run usefully: a gauge inside a charge
    (only detonation products reach it: no water, a pressure of NaN throughout), a snapshot
    time after ``time.t_end`` (never taken), and charges or bubbles that overlap or leave the
    domain (``body_errors``)."""
    from solver.build import charge_radius

    errors = body_errors(case)
    for i, g in enumerate(case.gauges):
        for k, c in enumerate(case.charges):
            if math.hypot(g.r, g.z - c.z) < charge_radius(c.mass):
                errors.append((f"gauges.{i}", f"({g.r}, {g.z}) lies inside charges.{k} (radius "
                               f"{charge_radius(c.mass):.3g} m): no water reaches it, its pressure would be NaN"))
    for k, t in enumerate(case.output.snapshot_times):
        if t > case.time.t_end:
            errors.append((f"output.snapshot_times.{k}", f"{t} s is after time.t_end ({case.time.t_end} s): never taken"))
    return errors


# |R_eq / R - 1| above which a bubble's lattice volume is worth a warning: R_max scales with the
# initial radius and the period with R_max (Rayleigh), so this is about the error it adds to both.
BUBBLE_RADIUS_WARN = 0.01


def model_warnings(model) -> list[str]:
    """What a built SPH model's results should carry as warnings (none for the fast tiers):
    gauges in a sponge layer, where the waves are damped on purpose and the recorded pressure is
    not the free field's; bubbles whose lattice cells hold a volume whose equivalent radius is
    more than BUBBLE_RADIUS_WARN off the case's (solver.build, info["bubble_volume_ratio"]);
    several bubbles in water with no cavitation cut-off (docs/method.md §8: a pair's rebound tore
    the water and blew up without one); a charge's water that ends at a free surface with no
    cut-off (the surface's tension wave, benchmarks/shock_cavitation.txt), which only a case that
    sets water.cavitation_pressure to null has."""
    ratios = getattr(model, "info", {}).get("bubble_volume_ratio", [])
    off = [(k, v, v ** (1.0 / 3.0) - 1.0) for k, v in enumerate(ratios)]
    off = [(k, v, dr) for k, v, dr in off if abs(dr) > BUBBLE_RADIUS_WARN]
    better = fitting_spacing(model.case, model.dx) if off else None  # one search serves every bubble
    hint = f"; resolution.dx = {better:.4g} m fits every bubble within 1 %" if better else ""
    out = [f"bubbles.{k}: the lattice at dx = {model.dx:.4g} m puts {ratio:.3f} x its volume into its particles "
           f"(equivalent radius {100 * dr:+.1f} %), so the run is of that bubble: R_max and the period move by about "
           f"as much{hint}" for k, ratio, dr in off]
    case = model.case
    if case.model == "sph" and len(case.bubbles) > 1 and case.water.cavitation_pressure is None:
        out.append("water.cavitation_pressure is null: where bubbles merge and rebound the water can stand in "
                   "deep tension and tear, and a library pair blew up so without it; the default is "
                   f"{VAPOUR_PRESSURE:g} Pa, the vapour pressure at 20 C (docs/method.md §8)")
    dom = model.info["domain"] if case.model == "sph" else None
    free = [w for w in ("outer", "bottom", "top")
            if w not in dom["walls"] and not (w == "bottom" and dom["z_mirror"] is not None)] if dom else []
    if case.charges and case.water.cavitation_pressure is None and free:
        out.append(f"domain.walls: the water ends without a wall at the {' and '.join(free)} side, a free surface "
                   "that reflects the shock as a tension wave, and water.cavitation_pressure is null, so the water "
                   "there carries that tension (tens of MPa) where real water cavitates; the default is "
                   f"{VAPOUR_PRESSURE:g} Pa, the vapour pressure at 20 C (docs/method.md §8)")
    return out + _gauge_warnings(model)


def fitting_spacing(case, dx: float) -> float | None:
    """The coarsest spacing from dx down to 0.8 dx (steps of 0.5 %) at which every bubble's lattice
    volume has its equivalent radius within BUBBLE_RADIUS_WARN of the case's; None if none does."""
    from solver.build import bubble_volume_ratios

    for k in range(1, 41):
        trial = dx * (1.0 - 0.005 * k)
        if all(abs(v ** (1.0 / 3.0) - 1.0) <= BUBBLE_RADIUS_WARN for v in bubble_volume_ratios(case, trial)):
            return trial
    return None


def _gauge_warnings(model) -> list[str]:
    info = getattr(model, "info", {}).get("domain")
    if info is None or not info["sponge"]:
        return []
    width, out = info["sponge"], []
    edges = {"outer": lambda r, z: info["r_max"] - r, "bottom": lambda r, z: z - info["z_min"],
             "top": lambda r, z: info["z_max"] - z}
    for name, r, z in zip(model.gauges["name"], model.gauges["r"], model.gauges["z"]):
        near = [w for w in info["walls"] if edges[w](r, z) < width]
        if near:
            out.append(f"gauge {name!r} at ({r:.4g}, {z:.4g}) m lies in the sponge layer of the {' and '.join(near)} "
                       f"wall ({width:.3g} m wide): it records damped waves, not the free field")
    return out


def assess(case_json: dict, max_particles: int) -> dict:
    """The size, cost and expected error of a validated case (its JSON dict), the errors that
    would fail it at once (``(field, message)`` pairs) and the warnings its results will carry.
    A case with an accuracy target is assessed as the case it picks (``service.select``; the
    record is the estimate's ``selection``). An SPH case is dry-built (``solver.build``) unless it has more than ``max_particles``
    particles (it is refused for that alone, and its steps and wall time are then not estimated:
    None)."""
    import solver
    from solver import accuracy, cost
    from solver.build import spacing
    from solver.eos import charge_radius

    from service.runner import build
    from service.select import resolve

    case, selection = resolve(cases.load_dict(case_json))
    groups = rows(case)
    values = float(min(sum(n * columns for n, columns in groups.values() if columns), 10**300))
    estimate = {"n_particles": 0, "memory_bytes": values * BYTES_PER_VALUE, "values": values,
                "snapshots": len(case.output.snapshot_times), "steps": None, "particle_steps_per_s": None,
                "wall_s": groups["gauges"][0] * TIER_ROW_S, "error": accuracy.band(case)}
    if selection is not None:
        estimate["selection"] = selection
    if case.model == "1d":
        mass = case.charges[0].mass
        estimate["wall_s"] = cost.one_d_wall_time(mass, charge_radius(mass) / spacing(case), case.time.t_end,
                                                  case.water.c0)
    errors, warnings = scene_errors(case), []
    if case.model == "sph":
        try:
            sph = solver.estimate(case)
        except ArithmeticError:  # a spacing so small that the particle count is no finite number (or 0)
            sph = {"n_particles": math.inf, "memory_bytes": math.inf}
        estimate["n_particles"] = sph["n_particles"] if sph["n_particles"] < 2**53 else float(min(sph["n_particles"], 10**300))
        estimate["memory_bytes"] += float(min(sph["memory_bytes"], 10**300))
        estimate["wall_s"] = None  # known once built
        if sph["n_particles"] <= max_particles and not errors:
            start = time.perf_counter()
            try:
                model = build(case)
            except cases.CaseError as exc:
                errors += exc.errors
            else:
                build_s = time.perf_counter() - start
                warnings += model_warnings(model)
                steps, particles = cost.stepping(model)
                if math.isfinite(steps):
                    estimate["n_particles"] = model.parts.n
                    estimate["steps"] = round(steps)
                    stepping_s = cost.wall_time(model, steps, particles)  # None before the kernels are compiled here
                    if stepping_s is not None:
                        estimate["particle_steps_per_s"] = particles * steps / stepping_s
                    estimate["wall_s"] = None if stepping_s is None else build_s + stepping_s
    return {"estimate": estimate, "errors": errors, "warnings": warnings}


def refusals(estimate: dict, limits: Limits) -> list[tuple[tuple[str, ...], str]]:
    """Why a case of this ``estimate`` is larger than ``limits`` allow: (fields, message) pairs,
    ``fields`` the case fields that set that size, the likeliest to change first."""
    out = []
    rows = ("output.gauge_dt", "time.t_end", "output.diagnostics_dt")
    size = ("resolution", "domain") if estimate["n_particles"] else rows[:2]

    def over(value, limit, fields, what, unit, remedy):
        if value is not None and value > limit:
            out.append((fields, f"about {_amount(value)} {what}; this server takes at most {_amount(limit)} {unit}"
                                f" ({remedy})"))

    over(estimate["values"], limits.max_values, rows, "values in the result series", "values a run",
         "sample less often, shorten time.t_end or use fewer gauges")
    over(estimate["snapshots"], limits.max_snapshots, ("output.snapshot_times",), "snapshots", "snapshots",
         "ask for fewer")
    over(estimate["n_particles"], limits.max_particles, size, "particles", "particles",
         "coarsen the resolution or shrink the domain")
    over(estimate["memory_bytes"] / 2**30, limits.max_memory_bytes / 2**30, size, "GiB of memory", "GiB",
         "coarsen the resolution, shrink the domain or write fewer rows")
    over(estimate["wall_s"] and estimate["wall_s"] / 3600, limits.max_wall_s / 3600, (*size, "time.t_end"),
         "hours of wall time", "hours a run", "coarsen the resolution or shorten time.t_end")
    return out


def _amount(x: float) -> str:
    return "more than 1e300" if not x < 1e300 else f"{x:.3g}"
