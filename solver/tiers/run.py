"""The fast tiers' runner: ``build`` gives a fast-tier case a ``TierModel``, ``solver.run`` hands
it to ``run_tier``, which runs ``model = "empirical"`` here, ``"ode"`` in solver/tiers/ode.py and
``"1d"`` in solver/tiers/spherical.py, and the result writing that all three share.

Every tier writes the same result groups as an SPH run (``gauges``: absolute pressure at each
gauge, ``bubbles``: volume, gas pressure, centroid per bubble and in total) at
``output.gauge_dt`` from 0 to ``time.t_end`` (``sample_times``), and puts its derived scalars into
the root attributes (``layout["attrs"]``); where the case has charges and gauges, every tier adds
``shock_factors``. A run that fails or is stopped writes every row it computed before finishing
"failed" / "dismissed".

``empirical`` (cases with charges): per (gauge, charge) the Zamyshlyaev-Yakovlev and Cole peak,
decay time, impulse and energy flux, the arrival time and the fit-range warnings; per charge the
Cole/Willis bubble period and maximum radius. The gauge history is the Zamyshlyaev-Yakovlev one
(the fit the paper compares with) on top of the ambient pressure.

Arrival model of the empirical shock (``empirical.arrival_time``): the front leaves the charge
surface at t = 0 and runs at the Rice-Walsh shock speed of the local Zamyshlyaev-Yakovlev peak
(docs/references.md), t_a = int_R0^R dr / U_s(Pm(r)). The front is supersonic near the charge
(U_s = 1.65 km/s at the 127 MPa of the 8.3 kg case's 1 m gauge, 3.5 km/s at the charge surface
with the fit extrapolated below 6 R0), so for that gauge t_a = 0.462 ms where the acoustic
estimate (R - R0)/c0 gives 0.604 ms; both are in the attributes (``arrival_time``,
``arrival_time_acoustic``) as the bracket of this model's uncertainty.
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass
from typing import Any

import numpy as np

from cases import CaseError
from solver.eos import charge_radius
from solver.sink import BUBBLE_VARIABLES, TIME_RTOL, run_layout
from solver.tiers import empirical
from solver.tiers.shock_factor import charge_distances, shock_factors

TIERS = ("empirical", "ode", "1d")  # the ``model`` values that run here
ROWS_PER_BLOCK = 1000  # rows per sink call; the store buffers them into its own chunks


@dataclass(frozen=True)
class TierModel:
    """The model of a fast-tier case (``case.model`` in ``TIERS``): the validated case itself,
    since each tier builds its scene when it runs, in milliseconds."""

    case: Any


def ambient_pressure(case, z):
    """Ambient absolute pressure at height z (hydrostatics, docs/method.md §8): with gravity
    p_inf(z) = p_atm + rho0 g (H - z); without gravity the whole scene is at the pressure of its
    origin, p_atm + rho0 g H (as the SPH solver's ``Model.p_ref``)."""
    env = case.environment
    p_ref = env.p_atm + case.water.rho0 * env.g * env.depth
    if not env.gravity:
        return np.full_like(np.asarray(z, dtype=float), p_ref)
    return p_ref - case.water.rho0 * env.g * np.asarray(z, dtype=float)


def sample_times(case) -> np.ndarray:
    """Row times 0, gauge_dt, 2 gauge_dt, ... up to t_end (inclusive within round-off)."""
    dt = case.output.gauge_dt
    return dt * np.arange(int(np.floor(case.time.t_end / dt * (1.0 + TIME_RTOL))) + 1)


def bubble_names(case) -> list[str]:
    """Names of the case's bubbles: the given name, else ``bubble<k>``."""
    return [b.name or f"bubble{k}" for k, b in enumerate(case.bubbles)]


def tier_layout(case, attrs: dict, gauge_note: str, bubbles: list[str]) -> dict:
    """``sink.start``'s layout of a tier's results (solver/sink.py); ``gauge_note`` says what the
    gauge pressure is, ``bubbles`` names the bubble columns."""
    import solver

    variables = {"gauges": {"pressure": ("Pa", f"absolute pressure, {gauge_note}")}, "bubbles": BUBBLE_VARIABLES}
    return run_layout(case, solver.__version__, bubbles, variables, attrs)


class Peaks:
    """Running maximum of each gauge's pressure over the rows written, and its time."""

    def __init__(self, case):
        self.names = [g.name for g in case.gauges]
        self.peak = np.full(len(self.names), -np.inf)
        self.time = np.full(len(self.names), np.nan)

    def add(self, t: np.ndarray, p: np.ndarray) -> None:
        if t.size == 0 or not self.names:
            return
        q = np.where(np.isnan(p), -np.inf, p)
        i = np.argmax(q, axis=0)
        best = q[i, np.arange(q.shape[1])]
        better = best > self.peak
        self.peak[better], self.time[better] = best[better], t[i[better]]

    def summary(self) -> dict:
        """{gauge: {peak, time}}; None for a gauge that only ever recorded NaN."""
        return {
            name: {"peak": float(p), "time": float(t)} if np.isfinite(p) else {"peak": None, "time": None}
            for name, p, t in zip(self.names, self.peak, self.time)
        }


def tier_summary(status, t, steps, start, peaks, message=None) -> dict:
    """A tier's run summary, the keys of ``solver.run``'s (``start``: its perf_counter start)."""
    return {"status": status, "message": message, "t": float(t), "steps": int(steps),
            "wall_time": clock.perf_counter() - start, "n_particles": 0, "gauges": peaks}


def run_tier(case, sink, progress=None, should_stop=None, equation: str | None = None) -> dict:
    """Run a fast tier (``case.model`` "empirical", "ode" or "1d") into ``sink``; return the summary
    ``{status, message, t, steps, wall_time, n_particles (0), gauges: {name: {peak, time}}}``
    like ``solver.run``. ``equation`` ("rayleigh-plesset", "keller-miksis", "gilmore"; default
    ``ode.DEFAULT_EQUATION``) picks the bubble equation of the ODE tier. Raises
    ``solver.SolverError`` when the ODE integration fails (after ``sink.finish("failed", ...)``)."""
    # (imported here: spherical imports solver.build, which imports this package)
    from solver.tiers import ode, spherical

    start = clock.perf_counter()
    times = sample_times(case)
    attrs = {"shock_factors": shock_factors(case)} if case.charges and case.gauges else {}
    if case.model == "empirical":  # the schema has checked that the scene fits the model
        return _run_empirical(case, sink, times, attrs, start, progress, should_stop)
    if case.model == "ode":
        return ode.run(case, sink, times, attrs, start, progress, should_stop, equation or ode.DEFAULT_EQUATION)
    if case.model == "1d":
        return spherical.run(case, sink, times, attrs, start, progress, should_stop)
    raise CaseError([("model", f"run_tier runs 'empirical', 'ode' or '1d', not {case.model!r}")])


def _shock_attrs(case) -> dict:
    """Empirical shock results per (gauge, charge) and bubble fits per charge."""
    rho_c = case.water.rho0 * case.water.c0
    shock, warnings = [], []
    for pair in charge_distances(case):
        charge = case.charges[pair["charge"]]
        R, R0 = pair["distance"], charge_radius(charge.mass)
        entry = {**pair, "charge_radius": R0, "R_over_R0": R / R0}
        if R <= R0:
            entry["warnings"] = [f"gauge {pair['gauge']} lies inside charge {pair['charge']}: no water, pressure NaN"]
        else:
            entry.update(
                arrival_time=empirical.arrival_time(charge.mass, R, case.water.rho0),
                arrival_time_acoustic=(R - R0) / case.water.c0,
                zamyshlyaev_yakovlev=empirical.zamyshlyaev_yakovlev(charge.mass, R, rho_c),
                cole=empirical.cole(charge.mass, R),
                warnings=[f"gauge {pair['gauge']}: {w}" for w in empirical.fit_warnings(charge.mass, R)],
            )
        shock.append(entry)
        warnings += entry["warnings"]
    if len(case.charges) > 1:
        warnings.append("several charges: the gauge histories are the sum of each charge's fit (acoustic superposition)")
    depth = [case.environment.depth - c.z for c in case.charges]
    bubble = [
        {"charge": k, "depth": H, "period": empirical.bubble_period(c.mass, H), "max_radius": empirical.bubble_max_radius(c.mass, H)}
        for k, (c, H) in enumerate(zip(case.charges, depth))
    ]
    return {"shock": shock, "bubble_fits": bubble, "warnings": warnings}


def _empirical_pressure(case, shock: list[dict], times: np.ndarray) -> np.ndarray:
    """Gauge rows (n_t, n_gauges): ambient plus the sum of each charge's ZY history."""
    names = [g.name for g in case.gauges]
    z = np.array([g.z for g in case.gauges])
    p = np.repeat(ambient_pressure(case, z)[None, :], times.size, axis=0)
    for entry in shock:
        j = names.index(entry["gauge"])
        if "zamyshlyaev_yakovlev" not in entry:
            p[:, j] = np.nan
            continue
        fit = entry["zamyshlyaev_yakovlev"]
        p[:, j] += empirical.zy_history(times - entry["arrival_time"], fit["peak_pressure"], fit["decay_time"])
    return p


def _run_empirical(case, sink, times, attrs, start, progress, should_stop) -> dict:
    attrs |= _shock_attrs(case)
    attrs["tier"] = {"model": "empirical", "gauge_history": "zamyshlyaev-yakovlev", "arrival": "Rice-Walsh speed of the ZY peak from the charge surface"}
    sink.start(tier_layout(case, attrs, "ambient + Zamyshlyaev-Yakovlev fit", []))
    peaks, status, hi = Peaks(case), "successful", 0
    for lo in range(0, times.size, ROWS_PER_BLOCK):
        hi = min(lo + ROWS_PER_BLOCK, times.size)
        pressure = _empirical_pressure(case, attrs["shock"], times[lo:hi])
        sink.gauges(times[lo:hi], pressure)
        peaks.add(times[lo:hi], pressure)
        if progress:
            progress(hi / times.size, float(times[hi - 1]),
                     {"step": hi, "dt": case.output.gauge_dt, "n_particles": 0, "wall_time": clock.perf_counter() - start})
        if should_stop and should_stop() and hi < times.size:
            status = "dismissed"
            break
    message = f"stopped on request at t = {times[hi - 1]:.6e} s" if status == "dismissed" else None
    result = tier_summary(status, times[hi - 1], hi, start, peaks.summary(), message)
    sink.finish(status, message, result["wall_time"])
    return result
