"""The model and resolution that an accuracy target picks (``Case.accuracy``).

``resolve(case)`` returns the case to run and a record of the choice: for a case with a target,
the cheapest candidate whose whole error band meets it, with the model, resolution, band, cost,
why, and every other candidate with the reason it lost; for a case without one, the case itself
and None. It raises ``cases.CaseError`` naming each quantity that no candidate meets, with its
target and the best band there is.

Candidates (what the project has, issue 13: "model only what a scene requires"):

* the empirical fits and the 1-D tier for a charge, only where the scene is a free field
  (``cases.free_field``: one charge in free, weightless water, every boundary beyond the gauges;
  the fits are of that field too);
* the bubble ODE tier for bubbles;
* the SPH with the case's integrator, and for a charge the SPH started from the 1-D tier
  (``initial.remap`` at the measured 4.7 R0 and 200 cells, where the domain allows it).

Each model is tried at the resolutions of its ladder (``solver.ladders.LADDERS``): the measured
levels and steps of 2^(1/4) from the coarsest of them up to the model's finest (SPH
``SPH_MAX_PER_RADIUS``, 1-D 5000 cells per radius), so a pick costs at most about 1.4 x the exact
spacing's SPH run; the SPH bubble at its measured levels only (its band exists nowhere else).

Rule. A candidate meets the target when for every requested quantity its band
(``solver.accuracy.band``: measured, interpolated or extrapolated) has both ends within +- the
target; an unmeasured band does not meet it. Within one model the coarsest meeting resolution is
the cheapest; among the models the lowest estimated cost wins.

Cost, in seconds on one thread at the committed throughputs (not this machine's probe), so that the
same case picks the same model at submission and again in the worker: SPH, particles
(``solver.estimate``) x steps (``solver.cost.stepping`` of the model built at a resolution of at most
``BUILD_PARTICLES`` particles, scaled as 1/h to the candidate's) x ``SPH_PARTICLE_STEP_S`` (RK4) x the
candidate integrator's right-hand sides per step over RK4's, plus
the 1-D stage of a remap; 1-D, ``solver.cost.one_d_wall_time``; fits and ODEs, rows x
``service.checks.TIER_ROW_S``.

The pick is then held against the server's limits like any case (``service.checks.refusals`` on
its estimate); a costlier candidate is not tried instead, so that the worker, which knows no
limits, picks the same one.
"""

from __future__ import annotations

import math

import cases
from cases.free_field import free_field_errors
from cases.schema import DEFAULT_PARTICLES_PER_RADIUS, SPH_MAX_PER_RADIUS

# benchmarks/throughput.txt: 3.3-4.2 us an RK4 particle-step on one thread (0.24-0.30 M particle-steps/s)
SPH_PARTICLE_STEP_S = 4.0e-6
ONE_D_MAX_PER_RADIUS = 5000.0  # the schema's resolution.particles_per_radius maximum
STEP = 2.0 ** 0.25  # the ladder's ratio between tried resolutions
BUILD_PARTICLES = 50_000  # the largest model built to estimate an SPH candidate's steps


def ladder(levels, finest: float) -> list[float]:
    """The resolutions tried for a model: its measured ``levels`` and steps of ``STEP`` from the
    coarsest of them (three significant digits) up to ``finest``, which is tried too."""
    coarsest, out = min(levels), set(levels) | {finest}
    k = 0
    while coarsest * STEP**k < finest:
        out.add(float(f"{coarsest * STEP**k:.3g}"))
        k += 1
    return sorted(n for n in out if n <= finest)


def _families(case) -> list[tuple[str, str, list[float | None]]]:
    """(model, variant, resolutions) of every candidate model of the case's stage."""
    from solver.ladders import LADDERS

    if case.bubbles:
        return [("ode", "", [None]), ("sph", "", sorted(LADDERS["sph-bubble"].levels))]
    sph = ladder(LADDERS["sph-shock"].levels, SPH_MAX_PER_RADIUS)
    return [("empirical", "", [None]), ("1d", "", ladder(LADDERS["1d"].levels, ONE_D_MAX_PER_RADIUS)),
            ("sph", "", sph), ("sph", "remap", ladder(LADDERS["sph-shock-remap"].levels, SPH_MAX_PER_RADIUS))]


def _label(model: str, variant: str, n: float | None, unit: str | None) -> str:
    name = model + (" with the 1-D remap" if variant else "")
    return name if n is None else f"{name} at {n:g} {unit}"


def candidate(case, model: str, variant: str = "", n: float | None = None):
    """``case`` as it runs as one candidate: the model, ``n`` particles (cells) per radius (the
    schema's default where the model has no resolution: the fits and the ODEs do not use it) and
    the measured remap for the variant "remap"; its target dropped. Raises ``cases.CaseError``
    where the schema refuses that model for the scene."""
    from solver.ladders import REMAP_CELLS, REMAP_RADIUS
    from solver.eos import charge_radius

    data = case.model_dump(mode="json", exclude={"accuracy"})
    data["model"] = model
    data["resolution"] = {"h_factor": case.resolution.h_factor,
                          "particles_per_radius": DEFAULT_PARTICLES_PER_RADIUS if n is None else n}
    remap = None
    if variant == "remap":
        remap = {"radius": REMAP_RADIUS * max(charge_radius(c.mass) for c in case.charges), "cells_per_radius": REMAP_CELLS}
    data["initial"] = {"remap": remap}
    return cases.load_dict(data)


def _misses(band: dict, targets: dict[str, float]) -> dict[str, str]:
    """Per requested quantity that the band does not meet, why; empty when it meets them all."""
    out = {}
    for q, target in targets.items():
        e = band["quantities"].get(q)
        if e is None:
            out[q] = "not measured for this model" + (f" ({band['notes'][0]})" if band["notes"] else "")
        elif e["low"] is None:
            out[q] = e["how"]
        elif _worst(e) > 100.0 * target:
            out[q] = f"{_range(e)}, beyond +-{100.0 * target:g} %"
    return out


def _worst(e: dict) -> float:
    return max(abs(e["low"]), abs(e["high"]))


def _range(e: dict) -> str:
    return f"{e['low']:+.3g} %" if e["low"] == e["high"] else f"{e['low']:+.3g} % to {e['high']:+.3g} %"


def cost_s(case) -> float:
    """Estimated seconds of one candidate (module docstring); NaN where its steps cannot be
    estimated (``steps_per_h``)."""
    from solver import cost, estimate
    from solver.build import spacing

    from service.checks import TIER_ROW_S, rows

    if case.model in ("empirical", "ode"):
        return rows(case)["gauges"][0] * TIER_ROW_S
    mass = max((c.mass for c in case.charges), default=0.0)
    if case.model == "1d":
        return cost.one_d_wall_time(mass, case.resolution.particles_per_radius, case.time.t_end, case.water.c0)
    steps_h, t0 = steps_per_h(case)
    seconds = (estimate(case)["n_particles"] * steps_h / (case.resolution.h_factor * spacing(case)) * SPH_PARTICLE_STEP_S
               * cost.RHS_PER_STEP[case.integrator()] / cost.RHS_PER_STEP["rk4"])
    if case.initial.remap is not None:  # its 1-D stage, up to the time the SPH starts
        seconds += cost.one_d_wall_time(mass, case.initial.remap.cells_per_radius, t0, case.water.c0)
    return seconds


def steps_per_h(case) -> tuple[float, float]:
    """(steps x h, start time) of an SPH candidate: ``solver.cost.stepping`` of its model built at
    a resolution of at most ``BUILD_PARTICLES`` particles (the steps scale as 1/h: the states
    that set dt are the fast tier's, not the lattice's); NaN where it cannot be built so."""
    from solver import cost, estimate

    from service.runner import build

    def at(n):
        return case.model_copy(update={"resolution": case.resolution.model_copy(update={"particles_per_radius": n})})

    n = case.resolution.particles_per_radius
    while estimate(small := at(n))["n_particles"] > BUILD_PARTICLES:
        if n == 1.0:
            return math.nan, math.nan
        n = max(1.0, n * min(0.9, math.sqrt(BUILD_PARTICLES / estimate(small)["n_particles"])))
    try:
        model = build(small)
    except cases.CaseError:
        return math.nan, math.nan
    return cost.stepping(model)[0] * model.h, model.t


def _family(case, model: str, variant: str, levels: list, targets: dict, best: dict):
    """One model's verdict: ``(seconds, label, case, band)`` at its coarsest resolution that
    meets the targets, or the reason it meets none (a str). ``best`` collects the narrowest
    band of each quantity seen."""
    from solver.accuracy import band

    try:
        first = candidate(case, model, variant, levels[0])
        refused = free_field_errors(first) if model == "empirical" else []
    except cases.CaseError as exc:
        refused = [f"{f}: {m}" for f, m in exc.errors]
    if refused and model in ("empirical", "1d"):
        return "; ".join(["not a free field of one charge, which the fits and the 1-D tier stand for", *refused])
    if refused:
        return "; ".join(refused)
    for n in levels:
        c = first if n == levels[0] else candidate(case, model, variant, n)
        b = band(c)
        label = _label(model, variant, n, b["unit"])
        for q in targets:
            e = b["quantities"].get(q)
            if e is not None and e["low"] is not None and _worst(e) < best.get(q, (math.inf,))[0]:
                best[q] = (_worst(e), f"{_range(e)} ({label})")
        misses = _misses(b, targets)
        if not misses:
            try:
                seconds = cost_s(c)
            except ArithmeticError:  # a scene so large that its particle count is no finite number
                seconds = math.nan
            if math.isnan(seconds):
                return (f"meets the target at {n:g} {b['unit']}, but its steps are not estimated: no model of this "
                        f"scene of at most {BUILD_PARTICLES:,} particles could be built")
            return seconds, label, c, b
    where = f"no resolution up to {label} meets the target" if len(levels) > 1 else "does not meet the target"
    return f"{where}: " + "; ".join(f"{q} {why}" for q, why in misses.items())


def resolve(case):
    """``(case to run, record)`` for a case (module docstring); ``(case, None)`` without a
    target. Raises ``cases.CaseError`` when no candidate meets the target."""
    if case.accuracy is None:
        return case, None
    targets = case.accuracy.targets()
    meeting, rejected = [], []
    best: dict[str, tuple[float, str]] = {}  # per quantity: the narrowest band seen, and where
    for model, variant, levels in _families(case):
        verdict = _family(case, model, variant, levels, targets, best)
        if isinstance(verdict, str):
            rejected.append({"candidate": _label(model, variant, None, None), "reason": verdict})
        else:
            meeting.append(verdict)
    if not meeting:
        raise cases.CaseError(_refusal(targets, best, rejected))
    meeting.sort(key=lambda m: m[0])
    seconds, label, chosen, b = meeting[0]
    rejected += [{"candidate": other, "reason": f"meets the target but costs about {s:.3g} s against {seconds:.3g} s"}
                 for s, other, _, _ in meeting[1:]]
    record = {
        "target": targets, "model": chosen.model, "resolution": b["resolution"], "unit": b["unit"],
        "remap": chosen.initial.remap is not None, "candidate": label,
        "band": {q: b["quantities"][q] for q in targets}, "band_source": b["source"], "notes": b["notes"],
        "cost_s": seconds,
        "reason": ("the only candidate" if len(meeting) == 1 else f"the cheapest of the {len(meeting)} candidates")
                  + f" whose error band meets every target (estimated {seconds:.3g} s on one thread)"
                  + ("; its band was measured on another scene (notes)" if b["notes"] else ""),
        "rejected": rejected,
    }
    return chosen, record


def _refusal(targets: dict[str, float], best: dict[str, tuple[float, str]], rejected: list[dict]) -> list:
    """The errors of a target that no candidate meets: each quantity that none meets, with the
    narrowest band there is; where each is met by some candidate, why none of them serves."""
    errors = [(f"accuracy.{q}", f"no model here meets +-{100.0 * t:g} %: the narrowest band is "
               + (best[q][1] if q in best else "none (no model has a measured band of it for this scene)"))
              for q, t in targets.items() if q not in best or best[q][0] > 100.0 * t]
    return errors or [("accuracy", "no model here meets every target: "
                       + "; ".join(f"{r['candidate']}: {r['reason']}" for r in rejected))]


def text(record: dict, notes: bool = True) -> list[str]:
    """A record in words, one line for the pick, one per rejected candidate and (``notes``) one
    per way the scene differs from the one its band was measured on (the CLI prints these)."""
    wanted = ", ".join(f"{q} +-{100.0 * t:g} %" for q, t in record["target"].items())
    band = ", ".join(f"{q} {_range(e)}" for q, e in record["band"].items())
    lines = [f"accuracy target {wanted}: picked {record['candidate']} ({band}; {record['band_source']}), "
             f"{record['reason']}"]
    lines += [f"  not {r['candidate']}: {r['reason']}" for r in record["rejected"]]
    return lines + ([f"  band note: {n}" for n in record["notes"]] if notes else [])
