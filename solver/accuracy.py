"""The expected error of a case's results, from the project's committed measurements.

``band(case)`` says, for the case's model and resolution, the error range of each quantity that
a benchmark measured for that model, where the measurement comes from, the scene it was measured
on, and how this case differs from that scene. Errors are in per cent, signed (result minus
reference over reference). A band is the range over the measured gauges at that resolution:

* the measured ladders of ``solver.ladders`` (SPH shock, 1-D tier, empirical tier, SPH bubble:
  its docstring names each one's benchmark, scene and reference), carried to the case;
* Bubble ODE tier: computed on the case's own scene, not measured (``_ode``): Keller-Miksis
  against Gilmore, the spread of the compressibility model (docs/method.md §14).

By geometric (Hopkinson) similarity the inviscid equations give the same solution at the same
particles per charge radius and scaled distance r/R0, so a shock band carries over to another
charge mass at the measured scaled distances and ambient pressure; elsewhere the band is quoted
with a note. Between measured resolutions each end of a band is interpolated linearly in
log(resolution); beyond the finest it is extrapolated with the order observed between the two
finest levels, e ~ N^-q, where both ends of the band shrink there (said so); below the coarsest
it is "not measured".
"""

from __future__ import annotations

import math

import numpy as np

from solver.ladders import (BUBBLE_NUMERICS, BUBBLE_RATIO, EMPIRICAL, JET_ZETA, LADDERS, REMAP_CELLS, REMAP_RADIUS,
                            SHOCK_DISTANCES, SHOCK_NUMERICS, SHOCK_SCENE, SHOCK_SOURCE, Ladder)


def band(case) -> dict:
    """The expected errors of a validated case (module docstring): ``{"model", "source",
    "scene", "resolution", "unit", "quantities": {name: {"low", "high", "how"}}, "notes"}``;
    ``quantities`` is empty and a note says why where nothing was measured for this model."""
    if case.model == "ode":
        return _ode(case)
    return _sph_bubble(case) if case.bubbles else _shock(case)


def _sph_bubble(case) -> dict:
    """The SPH bubble ladder of the case's water law at its particles per radius, carried to its
    lattice bubble volume, with notes where the case leaves the measured scene."""
    from solver.build import spacing
    from solver.tiers import ambient_pressure

    notes: list[str] = []
    dx = spacing(case)
    n = min(b.radius for b in case.bubbles) / dx
    if case.domain.shape != "sphere" or case.environment.gravity or case.resolution.h_factor != 2.0:
        notes.append("measured in a far-field sphere without gravity at h = 2 dx; this case differs")
    mg = case.water.eos == "mie-gruneisen"
    ladder = LADDERS["sph-bubble-mg" if mg else "sph-bubble"]
    differs = (["water.tait_c0"] if case.water.tait_c0 is not None and not mg else []) + [
        k for k, v in BUBBLE_NUMERICS.items() if _get(case, k) != v]
    if differs:
        notes.append(f"measured in {'Mie-Grueneisen water' if mg else 'Tait water at its artificial sound speed'} "
                     f"with the library's viscosity; this case sets {', '.join(differs)} "
                     "otherwise (benchmarks/bubble_single.txt has viscosity rows)")
    for k, b in enumerate(case.bubbles):
        p_inf = float(ambient_pressure(case, b.z))
        ratio = b.pressure / p_inf if p_inf > 0.0 else math.inf  # a scene at zero ambient pressure
        if abs(ratio / BUBBLE_RATIO - 1.0) > 0.1 or b.gamma != 1.25 or len(case.bubbles) > 1:
            notes.append(f"bubbles.{k}: p_g0/p_inf {ratio:.3g}, gamma {b.gamma:g} (measured on one bubble at "
                         f"{BUBBLE_RATIO:g}, 1.25)")
    return _answer(case, ladder, n, _with_lattice(case, dx, _levels(ladder, n, exact=True), notes), notes)


def _shock(case) -> dict:
    """The shock ladders (empirical, 1-D, SPH with its integrator or remap) at the case's
    resolution, with notes where the case leaves the measured scene."""
    from solver.build import spacing
    from solver.eos import charge_radius

    notes: list[str] = []
    R0 = max(charge_radius(c.mass) for c in case.charges)
    if len(case.charges) > 1:
        notes.append("measured for one charge; this case has several")
    if case.environment.depth > 10.0 or case.environment.gravity:
        notes.append("measured at depth 0 without gravity")
    for g in case.gauges:
        d = min(math.hypot(g.r, g.z - c.z) for c in case.charges) / R0
        if not SHOCK_DISTANCES[0] * 0.9 <= d <= SHOCK_DISTANCES[1] * 1.1:
            notes.append(f"gauge {g.name!r} at {d:.3g} charge radii: measured at {SHOCK_DISTANCES[0]:g}-"
                         f"{SHOCK_DISTANCES[1]:g} only")
    if case.model == "empirical":
        quantities = {"peak_pressure": {"low": min(EMPIRICAL["peak_pressure"]), "high": max(EMPIRICAL["peak_pressure"]),
                                        "how": "measured"}}
        return _answer(case, Ladder(SHOCK_SOURCE, SHOCK_SCENE, "", {}), None, quantities, notes)
    n = R0 / spacing(case)
    if case.model == "1d":
        return _answer(case, LADDERS["1d"], n, _levels(LADDERS["1d"], n), notes)
    remap = case.initial.remap
    differs = [k for k, v in SHOCK_NUMERICS.items() if _get(case, k) != v]
    if remap is not None and (abs(remap.radius / R0 - REMAP_RADIUS) > 0.1 * REMAP_RADIUS or remap.cells_per_radius != REMAP_CELLS):
        differs.append("initial.remap")
    integrator = case.integrator()
    if remap is not None and integrator != "rk4":
        differs.append("time.integrator (the remap is measured with rk4)")
    ladder = LADDERS["sph-shock-remap" if remap is not None else {"rk4": "sph-shock", "pc": "sph-shock-pc"}[integrator]]
    if differs:
        return _answer(case, ladder, n, {}, [f"measured for the library case's numerics only; this case sets "
                                             f"{', '.join(differs)} otherwise"] + notes)
    return _answer(case, ladder, n, _levels(ladder, n), notes)


def _ode(case) -> dict:
    """The ODE tier's band, computed on the case's own scene (module docstring): the spread
    |KM / Gilmore - 1| of each first-cycle quantity, for one bubble. Where gravity makes the
    collapse anisotropic, zeta = rho g R_max / p_inf >= JET_ZETA[0], R_min is left unbanded, and
    above JET_ZETA[1] every quantity."""
    from cases.schema import BUBBLE_TARGETS
    from solver.tiers import ambient_pressure, bubble_ode, ode

    source = "computed on this scene: the tier's Keller-Miksis against Gilmore at the water's c0"
    scene = ("one spherical bubble in free water: the spread of the two compressible equations (the compressibility "
             "model's share of the error; the bubble's departure from a sphere, gas inertia, viscosity and surface "
             "tension are not in it)")
    ladder = Ladder(source, scene, "", {})
    if len(case.bubbles) > 1:
        return _answer(case, ladder, None, {}, ["several bubbles: the coupled ODE of spheres has no band (it holds "
                                                "while they stay spheres, which near each other they do not); the SPH "
                                                "models them"])
    first = {}
    for equation in (ode.DEFAULT_EQUATION, "gilmore"):
        try:
            _, extrema = bubble_ode.solve(ode.scene_of(case, equation), np.array([0.0, case.time.t_end]))
        except bubble_ode.OdeFailure as exc:
            return _answer(case, ladder, None, {}, [f"no band: {exc}"])
        turn = {kind: next((e for e in extrema if e[2] == kind), None) for kind in ("max", "min")}
        first[equation] = {"max_radius_time": turn["max"] and turn["max"][0], "max_radius": turn["max"] and turn["max"][3],
                           "collapse_time": turn["min"] and turn["min"][0], "min_radius": turn["min"] and turn["min"][3]}
    km, gilmore = first[ode.DEFAULT_EQUATION], first["gilmore"]
    notes = ["the ODE tier ignores the domain: free water"]
    unbanded = set()
    if km["max_radius"] and case.environment.gravity:
        b = case.bubbles[0]
        zeta = case.water.rho0 * case.environment.g * km["max_radius"] / float(ambient_pressure(case, b.z))
        unbanded = set(BUBBLE_TARGETS) if zeta >= JET_ZETA[1] else {"min_radius"} if zeta >= JET_ZETA[0] else set()
        notes.append(f"gravity: anisotropy zeta = rho g R_max / p_inf = {zeta:.2g}; the collapse makes a jet within the "
                     f"bubble below {JET_ZETA[0]:g}, one that pierces it near the minimum up to {JET_ZETA[1]:g} and early "
                     "above (Supponen et al., JFM 2016)")
    quantities = {}
    for q in BUBBLE_TARGETS:
        if q in unbanded:
            quantities[q] = {"low": None, "high": None, "how": "not given: the collapse of this scene is not spherical"}
        elif km[q] is None or gilmore[q] is None:
            quantities[q] = {"low": None, "high": None, "how": f"not reached by time.t_end ({case.time.t_end:g} s)"}
        else:
            d = abs(100.0 * (km[q] / gilmore[q] - 1.0))
            quantities[q] = {"low": -d, "high": d, "how": "computed"}
    return _answer(case, ladder, None, quantities, notes)


def _with_lattice(case, dx: float, quantities: dict, notes: list) -> dict:
    """The measured bands (against Keller-Miksis of the run's own initial state) carried to the
    bubble as the case gives it: the lattice's gas volume makes the run's bubble one of
    equivalent radius (1 + d) R (solver.build.bubble_volume_ratios), and R_max, R_min and the
    cycle's times scale with R (Rayleigh: t ~ R_max sqrt(rho / dp)), so each end e becomes
    (1 + e)(1 + d) - 1, over the case's bubbles' d."""
    from solver.build import bubble_volume_ratios

    if all(b["low"] is None for b in quantities.values()):
        return quantities  # not measured at this resolution: nothing to carry
    offsets = [v ** (1.0 / 3.0) - 1.0 for v in bubble_volume_ratios(case, dx)]
    notes.append("includes the lattice's initial bubble volume: equivalent radius "
                 + ", ".join(f"{100 * d:+.1f} %" for d in offsets) + " against the case's (solver.build)")
    out = {}
    for q, b in quantities.items():
        if b["low"] is None:
            out[q] = b
            continue
        ends = [100.0 * ((1.0 + e / 100.0) * (1.0 + d) - 1.0) for e in (b["low"], b["high"]) for d in offsets]
        out[q] = {"low": min(ends), "high": max(ends), "how": b["how"] + ", with this case's lattice bubble volume"}
    return out


def _get(case, dotted: str):
    value = case
    for part in dotted.split("."):
        value = getattr(value, part)
    return value


def _answer(case, ladder, n, quantities, notes) -> dict:
    return {"model": case.model, "source": ladder.source if ladder else None, "scene": ladder.scene if ladder else None,
            "resolution": n, "unit": ladder.unit if ladder else None, "quantities": quantities, "notes": notes}


def _levels(ladder: Ladder, n: float, exact: bool = False) -> dict:
    """Each quantity's band at resolution ``n``: measured, interpolated or extrapolated (module
    docstring), or "not measured" (also off the measured levels where ``exact``, within 5 %)."""
    levels = sorted(ladder.levels)
    out = {}
    for q in ladder.levels[levels[0]]:
        near = [m for m in levels if abs(n / m - 1.0) <= (0.05 if exact else 1e-9)]
        if near:
            lo, hi = ladder.levels[near[0]][q]
            out[q] = {"low": lo, "high": hi, "how": "measured"}
        elif exact or n < levels[0]:
            out[q] = {"low": None, "high": None, "how": f"not measured (measured at {_list(levels)} {ladder.unit})"}
        elif n < levels[-1]:
            a, b = max(m for m in levels if m < n), min(m for m in levels if m > n)
            w = math.log(n / a) / math.log(b / a)
            ends = [(1 - w) * x + w * y for x, y in zip(ladder.levels[a][q], ladder.levels[b][q])]
            out[q] = {"low": ends[0], "high": ends[1], "how": f"interpolated between {a:g} and {b:g}"}
        else:
            out[q] = _extrapolated(ladder, levels, q, n)
    return out


def _extrapolated(ladder: Ladder, levels: list, q: str, n: float) -> dict:
    if len(levels) < 2:
        return {"low": None, "high": None, "how": f"not measured beyond {levels[-1]:g} {ladder.unit}"}
    a, b = levels[-2], levels[-1]
    ea, eb = ladder.levels[a][q], ladder.levels[b][q]
    if not all(abs(y) < abs(x) and x * y > 0 for x, y in zip(ea, eb)):
        return {"low": None, "high": None, "how": f"not measured beyond {b:g} {ladder.unit} (no convergence order "
                                                   f"observed between {a:g} and {b:g})"}
    order = min(math.log(x / y) / math.log(b / a) for x, y in zip(ea, eb))
    ends = sorted(y * (b / n) ** order for y in eb)
    return {"low": ends[0], "high": ends[1],
            "how": f"extrapolated from {b:g} {ladder.unit} with the order {order:.2f} observed from {a:g} to {b:g}"}


def _list(levels) -> str:
    return ", ".join(f"{m:g}" for m in levels)


def text(b: dict) -> list[str]:
    """A band in words, one line per quantity and note (the CLI prints these)."""
    lines = [f"expected error ({b['source']}; measured on {b['scene']}):" if b["source"] else "expected error:"]
    for name, q in b["quantities"].items():
        if q["low"] is None:
            lines.append(f"  {name:<16} {q['how']}")
            continue
        value = f"{q['low']:+.1f} %" if q["low"] == q["high"] else f"{q['low']:+.1f} % to {q['high']:+.1f} %"
        lines.append(f"  {name:<16} {value}  ({q['how']})")
    lines += [f"  note: {note}" for note in b["notes"]]
    return lines
