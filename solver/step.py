"""One time step: right-hand-side evaluations and the two integrators (docs/method.md §10).

``Stepper.evaluate(y)`` runs one evaluation of the right-hand side on the state rows ``y``:
EOS refresh, mirrors, extended arrays, neighbour lists, wall states, pass 1 (renormalisation) and
pass 2 (rates). ``Stepper.step()`` advances the model by one step with ``Case.integrator()``:

* ``rk4``: the classical four-stage Runge-Kutta (the delta+-SPH reference scheme), for gas
  bubbles and a remap;
* ``pc``: a two-stage predictor-corrector (explicit midpoint), half the right-hand sides, for a
  charge, whose shock errors it gives as RK4 does (benchmarks/integrator.txt).

After the full step: axis reflections (counted), particle shifting (docs/method.md §5), sponge
relaxation (solver/sponge.py, docs/method.md §7), and the blow-up check.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from solver import axis, cavitation, farfield, ghosts, gradients, kernel, motion, neighbours, quiet, rates, sponge, vas
from solver.model import Model

SHIFT_CAP = 0.1  # largest shift per step, in dx (keeps shifting a small correction, docs/method.md §5)
DT_COLLAPSE = 1.0e-4  # a step below this fraction of the first step counts as a blow-up
# the likely cause of a gas particle's blow-up without VAS (benchmarks/bubble_vas_shock.txt): it
# expanded without splitting until its kernel sum held a few neighbours
STARVED = ("; numerics.vas.enabled is false, and gas particles that expand without splitting lose their "
           "neighbours (enable it, or set numerics.shifting = true)")
# Neighbour lists and mirror sets are built once per step with radius 2h + SKIN h and reused by
# every stage while no particle has moved more than SKIN h / 2 since (checked, else rebuilt).
SKIN = 0.25


class SolverError(RuntimeError):
    """A numerical blow-up; the message says where (particle, position) and when (t, step)."""


class Stage:
    """Extended arrays [real | mirrors | walls] with their cells and neighbour lists (``ghosts``
    module). The cells (``start, order``) hold the particles where they were when the lists were
    built; the gauges search them too (probes.gauge_pressure)."""

    __slots__ = ("ext", "ph", "kind", "src", "sr", "sz", "start", "order", "ptr", "nbr", "n", "r0", "z0")

    def __init__(self, model: Model, y: np.ndarray, phase: np.ndarray, h: float, grid):
        P = model.parts
        self.n = P.n
        reach = (2.0 + SKIN) * h
        msrc, msr, msz = axis.mirror_sources(y[0], y[1], reach, model.z_mirror)
        self.ext, self.kind, self.src, self.sr, self.sz = ghosts.layout(P.n, msrc, msr, msz, model.wall_r, model.wall_z)
        self.ph = np.zeros(self.kind.shape[0], np.int64)
        ghosts.fill(self.ext, self.ph, self.kind, self.src, self.sr, self.sz, y, P.p, P.c, P.m, phase, model.z_mirror)
        self.start, self.order = neighbours.build_cells(self.ext[0], self.ext[1], *grid)
        self.ptr, self.nbr = neighbours.neighbour_lists(self.ext[0], self.ext[1], self.kind != ghosts.MIRROR, reach,
                                                        self.start, self.order, *grid)
        self.r0, self.z0 = y[0].copy(), y[1].copy()

    def valid_for(self, y: np.ndarray, h: float) -> bool:
        """True while no particle has moved more than SKIN h / 2 since the lists were built."""
        return y.shape[1] == self.n and motion.max_displacement(y, self.r0, self.z0) < 0.5 * SKIN * h


class Stepper:
    def __init__(self, model: Model):
        self.model = model
        case = model.case
        num = case.numerics
        self.h = model.h
        self.l_wall = kernel.lattice_renormalisation(model.h / model.dx)
        self.grid = neighbours.Grid(*model.grid_box, 2.0 * model.h).args()
        self.p_b = model.p_ref if num.background_pressure is None else num.background_pressure
        self.params = rates.Params(
            scheme={"delta": rates.DELTA, "monaghan": rates.MONAGHAN, "riemann": rates.RIEMANN}[num.viscosity],
            limiter=rates.LIMITERS[num.limiter], shock_mach=num.shock_mach,
            delta=num.delta, alpha=num.alpha, switch=num.alpha_switch, alpha_min=num.alpha_min, beta=num.beta,
            heating=num.viscous_heating,
            gravity=model.gravity, p_b=self.p_b, r_axis=0.5 * model.dx, interface=bool(case.bubbles))
        self.cfl = case.time.cfl
        self.integrator = case.integrator()
        self.phase = np.zeros(model.parts.n, np.int64)
        self.sponge = sponge.Layers(model)
        self.dt_first = model.info.get("dt_first", math.nan)
        self.last_stage: Stage | None = None
        self.n_l_fallback = 0
        # a charge's wave running into still water (solver/quiet.py); not with gravity, whose
        # uniform state is no steady one, nor with bubbles, where all the water moves at once
        self.quiet = bool(case.charges) and model.gravity == 0.0
        self.n_rebuilds = 0
        self.vas = vas.Params.of(model, self.h)
        self.boundary = farfield.Boundary(model) if model.sphere else None
        self.cavitates = bool(np.isfinite(model.cavitation).any())
        self.records = self.boundary is not None or (model.sponge["far_field"] and model.sponge["walls"])
        if self.records and model.far_field["t"].size == 0:
            farfield.record(model, model.t)

    # -- one evaluation -------------------------------------------------------------------------
    def stage(self, y: np.ndarray, sound: bool = True) -> Stage:
        """EOS refresh of the real particles, then the extended arrays for the state ``y``
        (reusing the current neighbour lists while they are valid), the cavitation lift of the
        water (solver/cavitation.py) and the wall states.
        ``sound = False`` keeps the sound speeds of the step's first stage: the later RK stages use
        them in the delta-term and viscosity coefficients (c changes by far less than the CFL margin
        within a step), which saves a third of the EOS cost (measured 0.4 of 2.3 us per particle
        and stage with Mie-Grueneisen water)."""
        m = self.model
        P = m.parts
        if self.phase.shape[0] != P.n:
            self.phase = np.zeros(P.n, np.int64)
        motion.refresh_eos(y[4], y[5], P.mat, m.mat_kind, m.mat_par, P.p, P.c, self.phase, sound)
        s = self.last_stage
        if s is None or not s.valid_for(y, self.h):
            s = Stage(m, y, self.phase, self.h, self.grid)
            self.n_rebuilds += 1
        else:
            ghosts.fill(s.ext, s.ph, s.kind, s.src, s.sr, s.sz, y, P.p, P.c, P.m, self.phase, m.z_mirror)
        if self.cavitates:
            cavitation.apply(s, P.p, P.c, y, P.mat, m.mat_kind, m.mat_par, m.cavitation, self.h, sound)
        if m.wall_r.shape[0]:
            ghosts.wall_state(s.ext, s.kind, s.ptr, s.nbr, self.h, m.gravity, m.wall_mat, m.mat_kind,
                              m.mat_par, m.p_ref, m.case.water.rho0, m.dx)
        self.last_stage = s
        return s

    def invalidate(self) -> None:
        """Forget the neighbour lists (after particles were added, removed or reordered)."""
        self.last_stage = None

    def adapt(self) -> tuple[int, int]:
        """Split and merge of the model's gas particles (vas.adapt): replaces ``model.parts`` and
        forgets the neighbour lists when anything was checked on a stage, counts n_split / n_merge,
        returns (splits, merges) of this call."""
        m = self.model
        if self.vas is None:
            return 0, 0
        parts, (n_split, n_merge) = vas.adapt(m.parts, self.stage, self.vas)
        if parts is not m.parts:
            m.parts = parts
            self.invalidate()
            m.counters["n_split"] += n_split
            m.counters["n_merge"] += n_merge
        return n_split, n_merge

    def evaluate(self, y: np.ndarray, sound: bool = True) -> np.ndarray:
        """Time derivatives of the state rows (r, z, ur, uz, rho, e) (P-2, P-3)."""
        s = self.stage(y, sound)
        prm = self.params
        g, nfb = gradients.renormalise(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, self.h,
                                       prm.scheme == rates.RIEMANN or prm.switch, prm.interface)
        self.n_l_fallback = int(nfb)
        if prm.switch:
            gradients.compression_switch(s.n, s.ext, g, prm.r_axis)
        if self.boundary is not None:
            self.boundary.lattice_rows(g, self.l_wall)
        gradients.ghost_copy(s.n, s.kind, s.src, s.sr, s.sz, g, self.l_wall)
        skip = quiet.quiet(s.n, s.ext, s.ptr, s.nbr, quiet.TOL) if self.quiet else np.zeros(s.n, np.bool_)
        out = rates.rates(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, g, self.h, prm, skip)
        if self.boundary is not None:
            self.boundary.freeze(out)
        return out

    # -- one step -------------------------------------------------------------------------------
    def step(self, dt_max: float, observe=None) -> float:
        """Advance the model by one step of at most ``dt_max``; returns the step taken.
        ``observe(stage, dt)`` is called with the first evaluation's stage (the state at the
        start of the step), which is where gauges and histories are measured."""
        m = self.model
        P = m.parts
        y0 = P.y
        if self.boundary is not None:
            self.boundary.update()
        k1 = self.evaluate(y0)
        dt_cfl = motion.time_step(P.c, y0[2], y0[3], k1[2], k1[3], self.h, self.cfl)
        if math.isnan(self.dt_first):
            self.dt_first = m.info["dt_first"] = dt_cfl
        self._check(dt_cfl)
        dt = min(dt_cfl, dt_max)
        m.counters["n_l_fallback"] = self.n_l_fallback
        if observe is not None:
            observe(self.last_stage, dt)
        if self.integrator == "rk4":
            y = self._rk4(y0, k1, dt)
        else:
            y = np.empty_like(y0)
            motion.advance(y, y0, k1, 0.5 * dt, m.z_mirror)
            k2 = self.evaluate(y, sound=False)
            motion.advance(y, y0, k2, dt, m.z_mirror)
        m.counters["n_axis_reflections"] += int(axis.reflect(y, m.z_mirror))
        P.y = y
        self._shift(y)
        if self.sponge.active:
            self.sponge.apply(y, m.t + dt, dt)
        self.adapt()  # split/merge of gas particles after the full step (docs/method.md §9)
        if self.records:  # the volumes as the bubble histories see them (after split/merge)
            rows = farfield.record(m, m.t + dt)
            if self.boundary is not None:
                self.boundary.impose(m.t + dt, rows)
        m.t += dt
        m.step += 1
        self._check_state()
        return dt

    def _rk4(self, y0, k1, dt):
        """Classical RK4: y1 = y0 + dt/6 (k1 + 2 k2 + 2 k3 + k4)."""
        y = np.empty_like(y0)
        out = y0 + (dt / 6.0) * k1
        k = k1
        for a, wgt in ((0.5, 2.0), (0.5, 2.0), (1.0, 1.0)):
            motion.advance(y, y0, k, a * dt, self.model.z_mirror)
            k = self.evaluate(y, sound=False)
            out += (wgt * dt / 6.0) * k
        return out

    def _shift(self, y):
        """Particle shifting after the full step (docs/method.md §5)."""
        if not self.model.case.numerics.shifting:
            return
        P = self.model.parts
        umax = math.sqrt(float(np.max(y[2] ** 2 + y[3] ** 2)))
        cmax = float(np.max(P.c))
        coef = self.cfl * (umax / cmax) * (2.0 * self.h) ** 2
        if coef == 0.0:
            return
        s = self.stage(y, sound=False)
        dr, dz = motion.shift(s.n, s.ext, s.ptr, s.nbr, self.h, self.model.dx, coef,
                              SHIFT_CAP * self.model.dx, self.model.z_mirror)
        if self.boundary is not None:  # the far-field layer moves with its imposed velocity only
            dr[self.boundary.idx] = 0.0
            dz[self.boundary.idx] = 0.0
        y[0] += dr
        y[1] += dz

    # -- blow-up detection (compiled without fastmath, so NaN checks hold) -----------------------
    def _check(self, dt):
        m = self.model
        if not math.isfinite(dt) or dt <= 0.0 or dt < DT_COLLAPSE * self.dt_first:
            P = m.parts
            i = int(np.argmax(P.c + np.hypot(P.ur, P.uz)))
            raise SolverError(
                f"blow-up at t = {m.t:.6e} s, step {m.step}: time step collapsed to {dt:.3e} s "
                f"(first step {self.dt_first:.3e} s); fastest particle {i} at (r, z) = "
                f"({P.r[i]:.4g}, {P.z[i]:.4g}) m with c = {P.c[i]:.4g} m/s, |u| = {np.hypot(P.ur[i], P.uz[i]):.4g} m/s"
            )

    def _check_state(self):
        m = self.model
        P = m.parts
        bad = _first_bad(P.y)
        if bad >= 0:
            raise SolverError(
                f"blow-up at t = {m.t:.6e} s, step {m.step}: particle {bad} (material {P.mat[bad]}, "
                f"bubble {P.bubble[bad]}) at (r, z) = ({P.r[bad]:.4g}, {P.z[bad]:.4g}) m has "
                f"rho = {P.rho[bad]:.4g} kg/m^3, e = {P.e[bad]:.4g} J/kg, u = ({P.ur[bad]:.4g}, {P.uz[bad]:.4g}) m/s"
                + (STARVED if self.vas is None and P.bubble[bad] >= 0 else "")
            )


@njit(cache=True)
def _first_bad(y):
    """Index of the first particle with a non-finite velocity, density or energy, or rho <= 0;
    failing that, of the first with a non-finite position; -1 if none. Velocity and density go
    first because a bad particle spreads NaN into its neighbours' positions within the same step
    (through their shifts), and a report of such a neighbour does not say where it began."""
    for i in range(y.shape[1]):
        for k in range(2, 6):
            if not np.isfinite(y[k, i]):
                return i
        if y[4, i] <= 0.0:
            return i
    for i in range(y.shape[1]):
        if not (np.isfinite(y[0, i]) and np.isfinite(y[1, i])):
            return i
    return -1
