"""What an SPH run will cost before it runs: its time steps and its wall time on this machine.

Steps. The run's step is the rule of ``solver.motion.time_step``, dt = C_CFL min_i min(h/(c_i +
|u_i|), sqrt(h/|a_i|)) (docs/method.md §10), so its step count is the integral of 1/dt(t) over the run.
The states that set dt(t) are the fastest of the scene, and the fast tier of the same scene has
them: for a charge the 1-D spherical tier (``solver.tiers.spherical``; its cells' c and u: the
detonation products' sound speed at first, later the water behind the front), for bubbles the
Keller-Miksis tier of the built model (``solver.tiers.scene_of_model``; the gas at its polytropic
state and the water at the wall pressure by the model's own EOS, both moving at R', accelerated
at R''). The same ``time_step`` is applied to those states at ``SAMPLES`` times. The fast tier
runs for at most ``TIER_STEPS`` of its own steps (1-D cells at ``CELLS_PER_RADIUS``); beyond
that, dt keeps the mean it had over the second half of the computed window (the front decays, so
this is an upper bound for a charge; a bubble's cycles repeat). A scene with several charges
takes its largest (the longest products phase). Checked against real runs in
tests/solver/test_cost.py and benchmarks/estimate_check.py.

The 1-D tier (``one_d_wall_time``). Its step is dt ~ R0/(N c) and its window the cells the
front has reached, r_f ~ R0 + c0 t, so steps grow as N t/R0 and cells as N (1 + c0 t/R0): the wall
time is W_ref (N/N_ref)^2 g(t/R0)/g(t_ref/R0_ref), g(x) = x (1 + c0 x), scaled from the finest
level of benchmarks/spherical_reference.txt (``ONE_D_REFERENCE``, one thread), which the other
levels from 200 cells up follow within 1.5 x (tests/solver/test_cost.py).

Wall time. Steps times the cost of a step on this machine, a + b N for N fluid particles (the
start's, plus the gas particles VAS adds as the fast tier's gas grows, averaged over the steps),
measured by ``step_cost``: a short timed probe (the median of ``PROBE_STEPS`` steps of a small
library model at two sizes, after one untimed step that loads the compiled kernels), once per process and per
scene kind and integrator, so that the figure is that of the machine and load the run will meet,
not a constant. The fixed part a (launching the parallel kernels, the Python of a step) is what
makes a small model slower per particle, most of all on a loaded machine. Not before the kernels
are compiled on this machine (the first run compiles them): the probe would spend that minute
itself.
"""

from __future__ import annotations

import math
import time

import numpy as np

from solver import eos, motion, threads

SAMPLES = 400  # times at which the fast tier's states are taken
TIER_STEPS = 5000  # most steps of the fast tier (a long run is extrapolated beyond them)
CELLS_PER_RADIUS = 20  # the 1-D tier's resolution for the signal speeds
PROBE_STEPS = 5
# The probes: library cases made small and short, each at two resolutions (the shock about 4 000
# and 15 000 fluid particles, the bubble in its far-field sphere about 1 800 and 6 300), so that
# a step's cost a + b N is measured with its fixed part a.
RHS_PER_STEP = {"rk4": 4, "pc": 2}  # right-hand-side evaluations per step of each integrator (solver/step.py)
PROBES = {
    "shock": ("shock-tnt-8.3kg", {"domain.r_max": 1.0, "domain.z_min": -1.0, "domain.z_max": 1.0, "time.t_end": 1.0e-3},
              "resolution.particles_per_radius", (5, 10)),
    "bubble": ("bubble-single", {"time.t_end": 1.0e-3}, "resolution.dx", (2.4e-3, 1.2e-3)),
}

# benchmarks/spherical_reference.txt: 8.3 kg TNT to 2.1 ms at 1600 cells per charge radius, one thread
ONE_D_REFERENCE = {"mass": 8.3, "t_end": 2.1e-3, "cells_per_radius": 1600.0, "wall_s": 1449.3, "c0": 1480.0}


def one_d_wall_time(mass: float, cells_per_radius: float, t: float, c0: float = 1480.0) -> float:
    """Seconds of the 1-D tier for a charge of ``mass`` kg run to ``t`` at ``cells_per_radius``
    in water of sound speed ``c0`` (module docstring)."""
    ref = ONE_D_REFERENCE

    def g(time, radius, c):
        return time / radius * (1.0 + c * time / radius)

    scale = g(t, eos.charge_radius(mass), c0) / g(ref["t_end"], eos.charge_radius(ref["mass"]), ref["c0"])
    return ref["wall_s"] * (cells_per_radius / ref["cells_per_radius"]) ** 2 * scale


def kind(case) -> str:
    """The probe that stands for a case: "shock" with a charge, else "bubble"."""
    return "shock" if case.charges else "bubble"


def stepping(model) -> tuple[float, float]:
    """(steps, particles) of a built SPH model from its start time to time.t_end (module
    docstring): the estimated steps, and the fluid particles of a mean step, each step weighted
    alike (the gas's particles multiply as VAS splits it, ``_gas_growth``); NaN steps where the
    fast tier fails at its first step."""
    case = model.case
    t0, t_end = model.t, case.time.t_end
    n = float(model.parts.n)
    if t_end <= t0:
        return 0.0, n
    times = np.linspace(t0, t_end, SAMPLES + 1)
    c, u, a, area = (_charge_states if case.charges else _bubble_states)(model, times)
    done = c.shape[0]
    if done == 0:  # the fast tier failed at once
        return math.nan, n
    dt = np.array([motion.time_step(c[k], u[k], np.zeros_like(u[k]), a[k], np.zeros_like(a[k]), model.h,
                                    case.time.cfl) for k in range(done)])
    rate = 1.0 / dt
    added = _gas_growth(model, area)
    if done < times.size:  # the fast tier stopped early: the rest at the mean of its second half
        rate = np.concatenate([rate, np.full(times.size - done, np.mean(rate[done // 2:]))])
        added = np.concatenate([added, np.full(times.size - done, added[-1])])
    steps_ = float(np.trapezoid(rate, times))
    return steps_, n + float(np.trapezoid(rate * added, times)) / steps_


def _gas_growth(model, area: np.ndarray) -> np.ndarray:
    """The gas particles added by VAS when the gas's area in the r-z plane is ``area`` times its
    area at the start (its particles' areas dx^2 then): a particle splits into four when its area
    reaches alpha_split dx^2 (docs/method.md §9), and a gas that expands evenly splits all at once,
    so its n0 particles have become n0 4^k once the area has passed alpha_split 4^(k - 1). The
    merges of a collapse are not counted (never fewer than at the start)."""
    vas = model.case.numerics.vas
    n0 = float(np.count_nonzero(model.parts.bubble >= 0))
    if not vas.enabled:
        return np.zeros(area.shape)
    splits = np.floor(np.log(np.maximum(area / vas.alpha_split, 0.25)) / math.log(4.0)) + 1.0  # 0 below alpha_split
    return n0 * (4.0**splits - 1.0)


def _charge_states(model, times):
    """c, u (and zero accelerations) of the 1-D tier's cells at ``times``, one row per time
    reached, for the case's largest charge, and the products' area in the r-z plane against the
    start's, (R_p(t) / R_p(0))^2 of their outer radius."""
    from solver.tiers import lagrangian1d as lg
    from solver.tiers import spherical

    case = model.case
    largest = max(case.charges, key=lambda ch: ch.mass)
    one = case.model_copy(update={"charges": [largest]})
    grid = spherical.initial_grid(one, spherical.scene_of(one, CELLS_PER_RADIUS))
    c, u, radius = [], [], []
    for t in times:
        code = lg.FULL
        while grid.t < t and code != lg.FAILED and grid.steps < TIER_STEPS:
            code, _ = grid.advance(t, max_steps=TIER_STEPS - grid.steps)
        if grid.t < t:  # out of steps (or failed): the rest is extrapolated by ``stepping``
            break
        state = grid.state()
        c.append(state["c"])
        u.append(state["u"])
        radius.append(state["nodes"][np.argmin(state["material"] == state["material"][0])])
    c, u = _padded(c), _padded(u)
    return c, u, np.zeros_like(u), (np.array(radius) / radius[0]) ** 2 if radius else np.zeros(0)


def _padded(rows: list) -> np.ndarray:
    """Ragged rows (the 1-D window grows) as one array, each padded with its last cell (the
    undisturbed water beyond the window)."""
    out = np.empty((len(rows), max((len(r) for r in rows), default=0)))
    for k, r in enumerate(rows):
        out[k, : len(r)] = r
        out[k, len(r):] = r[-1]
    return out


def _bubble_states(model, times):
    """c, u, a of each bubble's gas and of the water at its wall (Keller-Miksis of the built
    model), two entries per bubble, one row per time reached, and the bubbles' area in the r-z
    plane against the start's, sum R^2 / sum R0^2."""
    from solver.tiers import bubble_ode, scene_of_model

    parts = model.parts
    scene = scene_of_model(model)
    water = int(parts.mat[parts.bubble < 0][0])
    gases = [int(parts.mat[parts.bubble == k][0]) for k in range(scene.n)]
    kinds, pars = model.mat_kind, model.mat_par
    c, u, a, area = [], [], [], []
    try:
        for block, _ in bubble_ode.march(scene, times):  # (a bubble scene starts at t = 0)
            for R, U, A in zip(block.R, block.U, block.A):
                area.append(np.sum(R**2) / np.sum(scene.radius**2))
                p = scene.gas_pressure(R)
                row = []
                for k in range(scene.n):
                    rho_g = eos.density(kinds[gases[k]], pars[gases[k]], p[k], 0.0)
                    rho_w = eos.density(kinds[water], pars[water], p[k], 0.0)
                    row += [eos.sound_speed(kinds[gases[k]], pars[gases[k]], rho_g, 0.0),
                            eos.sound_speed(kinds[water], pars[water], rho_w, 0.0)]
                c.append(row)
                u.append(np.repeat(np.abs(U), 2))
                a.append(np.repeat(np.abs(A), 2))
            if block.steps >= TIER_STEPS:
                break
    except bubble_ode.OdeFailure:
        pass  # the rows so far; the rest is extrapolated by ``stepping``
    return np.array(c), np.array(u), np.array(a), np.array(area)


_MEASURED: dict[tuple[str, str, bool], tuple[float, float]] = {}


def kernels_cached(parallel: bool) -> bool:
    """Whether Numba's cache holds the step's largest kernels (the two passes) as the parallel
    (True) or the serial twins (solver/threads.py), so that a probe loads them in seconds; on a
    machine that has not compiled them the probe would take the minute of compiling that the
    first run spends anyway."""
    from solver import gradients, rates

    return all(f.cached(parallel) for f in (rates.rates, gradients.renormalise))


def step_cost(scene: str, integrator: str, parallel: bool) -> tuple[float, float] | None:
    """(a, b): the seconds of one step of N fluid particles are a + b N on this machine, for a
    scene kind ("shock", "bubble"), an integrator and the parallel or serial kernels
    (solver/threads.py), measured once per process on the two probes of ``PROBES`` (module
    docstring); None while those kernels are not compiled on this machine (``kernels_cached``)."""
    import cases
    from solver.build import build
    from solver.step import Stepper

    key = (scene, integrator, parallel)
    if key not in _MEASURED:
        if not kernels_cached(parallel):
            return None
        name, overrides, field, levels = PROBES[scene]
        points = []
        for level in levels:
            model = build(cases.load(name, {**overrides, field: level, "time.integrator": integrator}))
            stepper = Stepper(model)
            # every particle's full cost: the probe's first steps would skip the still water
            # (solver/quiet.py) that the wave fills in most runs by t_end
            stepper.quiet = False
            with threads.use(parallel):
                stepper.step(math.inf)
                times = []
                for _ in range(PROBE_STEPS):
                    start = time.perf_counter()
                    stepper.step(math.inf)
                    times.append(time.perf_counter() - start)
            points.append((model.parts.n, float(np.median(times))))  # a step slowed by another job is no step's cost
        (n1, t1), (n2, t2) = points
        b = max((t2 - t1) / (n2 - n1), 0.0)
        _MEASURED[key] = (max(t1 - b * n1, 0.0), b)
    return _MEASURED[key]


def wall_time(model, steps_: float, particles: float) -> float | None:
    """Seconds the stepping of a built model will take: steps x (a + b N) for N fluid particles
    of a mean step (``stepping``), ``step_cost`` of the kernels its run will use
    (``threads.choose``; None where that is not measured yet)."""
    cost = step_cost(kind(model.case), model.case.integrator(), threads.choose(model))
    return None if cost is None else steps_ * (cost[0] + cost[1] * particles)
