"""The derived scalars of a shock's excess-pressure history (issue 11's definitions): peak,
arrival, decay time and impulse, per gauge of a 1-D run (the root attribute ``shock`` of the
``model = "1d"`` tier, solver/tiers/spherical.py) or of any history (the benchmarks apply them to
the SPH's gauges).
"""

from __future__ import annotations

import math

import numpy as np

IMPULSE_WINDOW = 5.0  # impulse from arrival over this many decay times (issue 11's reference)


def shock_scalars(t: np.ndarray, excess: np.ndarray) -> dict:
    """Peak, arrival, decay time and impulse of one gauge's excess-pressure history (issue 11's
    definitions): peak = max, arrival = first time the pressure reaches half the peak, theta = time
    from the peak until it first falls to peak/e, impulse = int p dt from arrival over 5 theta
    (trapezoids, ends interpolated linearly). None where the history does not get there."""
    out = {"peak_pressure": None, "peak_time": None, "arrival_time": None, "decay_time": None, "impulse": None}
    ok = np.isfinite(excess)
    if not ok.any() or np.max(excess[ok]) <= 0.0:
        return out
    t, p = t[ok], excess[ok]
    k = int(np.argmax(p))
    peak = p[k]
    out.update(peak_pressure=float(peak), peak_time=float(t[k]))
    out["arrival_time"] = t_a = _crossing(t, p, 0, 0.5 * peak, rising=True)
    t_e = _crossing(t, p, k, peak / math.e, rising=False)
    if t_e is None:
        return out
    out["decay_time"] = theta = t_e - t[k]
    t_b = t_a + IMPULSE_WINDOW * theta
    if t_b <= t[-1]:
        inside = (t > t_a) & (t < t_b)
        tt = np.concatenate([[t_a], t[inside], [t_b]])
        pp = np.interp(tt, t, p)
        out["impulse"] = float(np.sum(0.5 * (pp[1:] + pp[:-1]) * np.diff(tt)))
    return out


def _crossing(t, p, start, level, rising):
    """First time at or after index ``start`` where p reaches ``level`` (from below if rising, from
    above otherwise), linear between samples; None if it never does."""
    hit = np.nonzero(p[start:] >= level if rising else p[start:] <= level)[0]
    if hit.size == 0:
        return None
    i = start + int(hit[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - p[i - 1]) / (p[i] - p[i - 1]) * (t[i] - t[i - 1]))


def gauge_scalars(case, result) -> list[dict]:
    """The root attribute ``shock``: per gauge its distance, R/R0 and ``shock_scalars`` of a 1-D
    run's ``spherical.Result``."""
    out, excess = [], result.gauge_excess()
    for j, g in enumerate(case.gauges):
        R = float(result.scene.distances[j])
        entry = {"gauge": g.name, "charge": 0, "distance": R, "charge_radius": result.scene.radius,
                 "R_over_R0": R / result.scene.radius, **shock_scalars(result.t, excess[:, j]), "warnings": []}
        if R < result.scene.radius:
            entry["warnings"].append(f"gauge {g.name} lies inside the charge: no water, pressure NaN")
        elif entry["decay_time"] is None:
            entry["warnings"].append(f"gauge {g.name}: the run ends before the pressure falls from its peak to peak/e")
        elif entry["impulse"] is None:
            entry["warnings"].append(f"gauge {g.name}: the run ends before arrival + {IMPULSE_WINDOW:g} theta: no impulse")
        out.append(entry)
    return out
