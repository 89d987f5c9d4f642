"""The paper's two-bubble cases (section 3, Figs. 7-10) with the SPH model: shapes, histories and
the five findings, checked one by one.

Usage:
    .venv/bin/python benchmarks/bubble_pair.py [run|report] [--dx DX] [--t-end 4.0e-3]
        [--wall-budget 7200] [--snap-dt 1.0e-5] [--sphere 4] [--case g1.66 --case g3.01]
        [--set key.path=value ...] [--out benchmarks]

Runs ``bubble-pair-g1.66`` and ``bubble-pair-g3.01`` (t_end of the case unless ``--t-end``; each run
is stopped through ``should_stop`` after ``--wall-budget`` wall seconds; a run that ends in
``solver.SolverError`` keeps what it recorded and the report says where it stopped), by default in
the far-field sphere (domain.shape = "sphere", solver/farfield.py: the superposed monopoles of both
bubbles' volume histories) of radius d/2 + 4 R_max around the pair's centroid, d the centres'
distance (``--sphere 0``: the case's own domain, which is the same sphere). Each run is kept in
benchmarks/results/bubble_pair/KEY.pkl, so that the two cases can run as two processes; then (and
with ``report``) the report over the saved runs is written to ``--out``: bubble_pair_shapes.png
(gas particles mirrored to -r, coloured by gas pressure, one row a case: early expansion, the
paper's 1.44 ms, maximum volume, the paper's 2.56 ms, collapse, minimum volume, last recorded
instant), bubble_pair_histories.png (total volume, maximum gas pressure and gap, like Fig. 10) and
bubble_pair.txt (what is printed). The ODE tier's coupled Keller-Miksis pair of the same initial
state is run for reference at the run's sound speed and at c = 1480 m/s (dashed and dotted in the
histories, its t_Vmax, collapse peak and gauge peak printed with (d), (e)).

Measurements. Every ``--snap-dt`` the run takes a snapshot (output.snapshot_times); the sink
measures it at once and keeps only the gas particles (for the pictures):
* gap: the smallest edge-to-edge distance between a gas particle of the lower bubble and one of
  the upper, |x_i - x_j| - (sqrt(V_i) + sqrt(V_j)) / 2 in the (r, z) plane (V the particle area).
  The two gas sets are "in contact" when the gap is below CONTACT_GAP dx: no water particle fits
  between them any more (one water layer gives a gap of about 1 dx, none about 0).
* per bubble, on the axis column r < dx: the far-side point (the gas extreme farthest from the
  mid-plane) and the near-side point; the equator point (the gas particle of largest r). Wall
  velocities: the mean velocity of all fluid particles within h of each point (the axial one
  signed towards the mid-plane at the far side, away from it at the near side; the radial one
  signed inwards at the equator).
* ring: the first instant of the late collapse (from V = Vmax/2 on the way down) at which the
  bubble still has gas but none in the axis column r < dx, with its equatorial radius >= 2 dx
  (the axis points have collapsed while the equator has not), and still coherent: at least
  COHERENT of its gas particles touch another of its gas particles (edge gap < CONTACT_GAP dx;
  a gas set that has broken up into particles scattered in the water is not a ring).
From the bubble histories (solver/probes.py): t_Vmax = time of the largest total volume (reached
when the volume has fallen by VMAX_DROP after it); t_Vmin = time of the smallest total volume
after t_Vmax (reached when the volume has risen by VMIN_RISE after it, i.e. a rebound was
recorded); the collapse pressure peak = max of the total pressure_max after t_Vmax. Of a run that
blew up, the last FAIL_TRIM seconds before the blow-up are plotted but not judged.

Findings (REPRODUCED / NOT REPRODUCED / NOT REACHED when the run ended before the answer was in):
(a) g1.66, no merging during expansion: min gap over [0, t_Vmax] >= CONTACT_GAP dx.
(b) g1.66, contact during collapse: min gap over (t_Vmax, end] < CONTACT_GAP dx.
(c) g3.01, no contact (min gap over the run to t_Vmin >= CONTACT_GAP dx) and, for both bubbles,
    a ring collapse with a jet towards the other bubble: a ring forms before t_Vmin, and over the
    late collapse (from V = Vmax/2 to the ring, or to t_Vmin) the far-side wall moves
    towards the mid-plane (mean speed > 0) faster than the near-side wall moves away from it.
(d) t_Vmax(g3.01) < t_Vmax(g1.66).
(e) collapse pressure peak (g3.01) > that of g1.66: of the largest gas particle pressure (the paper's
    Fig. 10), beside it that of the mean gas pressure and the mid-plane gauge's.
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

import cases
import solver
from service.cli import _overrides
from solver.sink import MemorySink
from solver.tiers import scene_of_model

HERE = Path(__file__).parent
CASES = {"g1.66": "bubble-pair-g1.66", "g3.01": "bubble-pair-g3.01"}
OUT = HERE / "results" / "bubble_pair"
C_PHYSICAL = 1480.0  # m/s, the physical water of the second ODE reference
R_MAX = 0.015  # m, each bubble's maximum radius (the single bubble's Keller-Miksis R_max), unit of --sphere
CONTACT_GAP = 0.5  # in dx: edge-to-edge gap below which the two gas sets touch
VMAX_DROP = 0.05  # the volume maximum counts as reached once V fell 5 % below it
VMIN_RISE = 0.2  # the first collapse counts as reached once V rose 20 % above its minimum
COHERENT = 0.8  # a bubble is one gas body when this fraction of its particles touch another of it
FAIL_TRIM = 2.0e-5  # s: of a run that blew up, the last FAIL_TRIM before the blow-up is not judged
GAS_FIELDS = ("r", "z", "ur", "uz", "p", "area", "bubble")
PAPER = "paper (gamma 1.66): V_max at 1.44 ms, collapsing at 2.56 ms"


# --- measurements on one snapshot -------------------------------------------------------------

def edge_gaps(f, a, b) -> np.ndarray:
    """For each particle of ``a`` (index array into the snapshot fields ``f``) the smallest
    edge-to-edge distance to another particle of ``b``; inf where there is none."""
    if a.size == 0 or b.size == 0:
        return np.full(a.size, np.inf)
    k = min(9, b.size)
    d, j = cKDTree(np.c_[f["r"][b], f["z"][b]]).query(np.c_[f["r"][a], f["z"][a]], k=k)
    d, j = d.reshape(a.size, k), b[j.reshape(a.size, k)]
    s = np.sqrt(f["area"])
    return np.min(np.where(j == a[:, None], np.inf, d - 0.5 * (s[a][:, None] + s[j])), axis=1)


def mean_near(f, r0, z0, h, comp) -> float:
    """Mean of the field ``comp`` over all fluid particles within h of (r0, z0)."""
    if not np.isfinite(z0):
        return np.nan
    near = (f["r"] - r0) ** 2 + (f["z"] - z0) ** 2 < h * h
    return float(np.mean(f[comp][near])) if near.any() else np.nan


def bubble_shape(f, gas, side, dx, h) -> dict:
    """Axis and equator points of one bubble (``gas``: its particle indices; ``side`` = +1 for
    the bubble above the mid-plane, -1 below) and the wall velocities there (module docstring)."""
    out = {"n": gas.size, "coherent": float(np.mean(edge_gaps(f, gas, gas) < CONTACT_GAP * dx)) if gas.size else np.nan}
    axis = gas[f["r"][gas] < dx]
    zf = z_near = np.nan
    if axis.size:
        za = f["z"][axis]
        zf, z_near = (za.max(), za.min()) if side > 0 else (za.min(), za.max())
    out.update(z_far=zf, z_near=z_near, H=abs(zf - z_near) + dx if axis.size else 0.0)
    out["u_far"] = -side * mean_near(f, 0.0, zf, h, "uz")
    out["u_near"] = side * mean_near(f, 0.0, z_near, h, "uz")
    if gas.size:
        e = gas[np.argmax(f["r"][gas])]
        out.update(R_eq=float(f["r"][e] + 0.5 * np.sqrt(f["area"][e])),
                   u_eq=-mean_near(f, f["r"][e], f["z"][e], h, "ur"))
    else:
        out.update(R_eq=0.0, u_eq=np.nan)
    return out


class PairSink(MemorySink):
    """MemorySink that measures each snapshot (gap, bubble shapes) and keeps only its gas."""

    def __init__(self, dx, h, sides):
        super().__init__()
        self.dx, self.h, self.sides = dx, h, sides
        self.shapes: list[tuple[float, float, list[dict]]] = []  # (t, gap, per-bubble shape)

    def snapshot(self, time, fields):
        ids = [np.flatnonzero(fields["bubble"] == b) for b in range(len(self.sides))]
        gap = float(np.min(edge_gaps(fields, ids[0], ids[1]), initial=np.inf))
        self.shapes.append((time, gap, [bubble_shape(fields, g, s, self.dx, self.h) for g, s in zip(ids, self.sides)]))
        gas = fields["bubble"] >= 0
        super().snapshot(time, {k: fields[k][gas] for k in GAS_FIELDS})


# --- one run ----------------------------------------------------------------------------------

def run(key: str, dx: float, t_end: float | None, wall_budget: float, snap_dt: float, sphere: float, sets: dict) -> dict:
    over = ({} if dx is None else {"resolution.dx": dx}) | sets
    if t_end is not None:
        over["time.t_end"] = t_end
    case = cases.load(CASES[key], over)
    if sphere > 0.0:  # the far-field sphere around the pair's centroid, sphere R_max beyond each centre
        half = 0.5 * abs(case.bubbles[1].z - case.bubbles[0].z)
        over |= {"domain.shape": "sphere", "domain.radius": half + sphere * R_MAX}
        case = cases.load(CASES[key], over)
    t_end = case.time.t_end
    case = cases.load(CASES[key], over | {"output.snapshot_times": list(np.arange(1, int(t_end / snap_dt) + 1) * snap_dt)})
    model = solver.build(case)
    R0 = scene_of_model(model).radius
    z_b = [b.z for b in case.bubbles]
    z_mid = 0.5 * (z_b[0] + z_b[1])
    sink = PairSink(model.dx, model.h, [np.sign(z - z_mid) for z in z_b])
    sink.snapshot(0.0, dict(model.parts.arrays(), area=model.parts.area))
    n0, gas0 = model.parts.n, int(np.sum(model.parts.bubble >= 0))
    t0 = time.perf_counter()
    last = [t0]

    def progress(frac, t, info):
        if time.perf_counter() - last[0] > 60.0:
            last[0] = time.perf_counter()
            print(f"  [{key}] t = {t * 1e3:.4f} ms, step {info['step']}, N = {info['n_particles']}, "
                  f"wall {info['wall_time']:.0f} s", flush=True)

    try:
        out = solver.run(model, sink, progress=progress, should_stop=lambda: time.perf_counter() - t0 > wall_budget)
        status = out["status"] + (f" ({out['message']}; wall budget {wall_budget:.0f} s)" if out["message"] else "")
    except solver.SolverError as exc:
        status = f"failed: {exc}"
    t, vol = sink.series("bubbles", "volume")
    t_valid = model.t - FAIL_TRIM if status.startswith("failed") else model.t
    return {"key": key, "case": case, "sink": sink, "z_mid": z_mid, "status": status, "wall": time.perf_counter() - t0,
            "t_reached": model.t, "t_valid": t_valid, "t_end": t_end, "steps": model.step, "n0": n0, "n": model.parts.n,
            "gas0": gas0,
            "split": model.counters["n_split"], "merge": model.counters["n_merge"], "dx": model.dx,
            "t": t, "V": vol[:, -1] if vol.size else vol,
            "pmax": sink.series("bubbles", "pressure_max")[1][:, -1] if t.size else t,
            "pmean": sink.series("bubbles", "pressure_mean")[1][:, -1] if t.size else t,
            "gauge": sink.series("gauges", "pressure")[1][:, 0] if t.size else t, "c": model.sponge["c"], "R0": R0,
            "cz": sink.series("bubbles", "centroid_z")[1] if t.size else t,
            "ngas": sink.series("bubbles", "n_particles")[1][:, -1] if t.size else t}


def ode_reference(r: dict, c: float) -> dict:
    """The pair of the run ``r`` in the ODE tier (spherical Keller-Miksis bubbles coupled through
    their radiated pressure; solver/tiers/bubble_ode.py) with the liquid's sound speed c and the
    built model's discrete initial radii (solver.tiers.scene_of_model), for reference, to the
    run's t_end or the case's own if that is later; its gauge row is the liquid pressure of the
    bubbles' flow at the case's gauge."""
    sink = MemorySink()
    key = r["key"]
    t_end = max(r["t_end"], cases.load(CASES[key]).time.t_end)
    over = {"model": "ode", "time.t_end": t_end, "water.c0": c} | {f"bubbles.{k}.radius": float(R) for k, R in enumerate(r["R0"])}
    solver.run(solver.build(cases.load(CASES[key], over)), sink)
    t, vol = sink.series("bubbles", "volume")
    pmax = sink.series("bubbles", "pressure_max")[1][:, -1]
    return {"t": t, "V": vol[:, -1], "pmax": pmax, "pmean": pmax, "t_valid": t_end,
            "c": c, "gauge": sink.series("gauges", "pressure")[1][:, 0]}


# --- events and findings ----------------------------------------------------------------------

def events(res) -> dict:
    """t_Vmax, t_Vhalf (first V <= Vmax/2 after it), t_Vmin and whether each was reached."""
    keep = res["t"] <= res["t_valid"]
    t, V, pmax = res["t"][keep], res["V"][keep], res["pmax"][keep]
    ev = {"vmax_reached": False, "vmin_reached": False, "t_Vmax": np.nan, "t_Vhalf": np.nan, "t_Vmin": np.nan}
    if t.size < 2:
        return ev
    i = int(np.argmax(V))
    ev.update(t_Vmax=t[i], Vmax=V[i], vmax_reached=bool(V[i:].min() < (1 - VMAX_DROP) * V[i]))
    if not ev["vmax_reached"]:
        return ev
    half = np.flatnonzero(V[i:] <= 0.5 * V[i])
    ev["t_Vhalf"] = t[i + half[0]] if half.size else np.nan
    j = i + int(np.argmin(V[i:]))
    ev.update(t_Vmin=t[j], Vmin=V[j], vmin_reached=bool(V[j:].max() > (1 + VMIN_RISE) * V[j]))
    after = t > t[i]
    for name, series in (("p", pmax), ("m", res["pmean"][keep]), ("g", res["gauge"][keep])):
        ev[f"{name}_peak"] = float(np.nanmax(series[after])) if after.any() else np.nan
        ev[f"t_{name}_peak"] = float(t[after][np.nanargmax(series[after])]) if after.any() else np.nan
    return ev


def gap_series(res):
    s = res["sink"].shapes
    return np.array([x[0] for x in s]), np.array([x[1] for x in s]) / res["dx"]


def min_gap(res, t0, t1) -> tuple[float, float]:
    """Smallest gap (in dx) on the snapshots in [t0, t1] (up to t_valid), and its time."""
    ts, g = gap_series(res)
    sel = (ts >= t0) & (ts <= min(t1, res["t_valid"])) & np.isfinite(g)
    if not sel.any():
        return np.nan, np.nan
    k = int(np.argmin(np.where(sel, g, np.inf)))
    return float(g[k]), float(ts[k])


def ring_jet(res, ev, b) -> dict:
    """Ring and jet criterion of bubble ``b`` over the collapse (module docstring)."""
    shapes = [(t, s[b]) for t, _, s in res["sink"].shapes if t > ev["t_Vmax"]]
    dx = res["dx"]
    t_stop = ev["t_Vmin"] if ev["vmin_reached"] else res["t_valid"]
    t_late0 = ev["t_Vhalf"] if np.isfinite(ev["t_Vhalf"]) else ev["t_Vmax"]
    t_ring = next((t for t, s in shapes if t_late0 <= t <= t_stop and s["n"] > 0 and s["H"] == 0.0
                   and s["R_eq"] >= 2 * dx and s["coherent"] >= COHERENT), np.nan)
    t_late1 = t_ring if np.isfinite(t_ring) else t_stop
    late = [s for t, s in shapes if t_late0 <= t <= t_late1]
    mean = lambda k: float(np.nanmean([s[k] for s in late])) if late and np.isfinite([s[k] for s in late]).any() else np.nan
    out = {"t_ring": t_ring, "u_far": mean("u_far"), "u_near": mean("u_near"), "u_eq": mean("u_eq"),
           "window": (t_late0, t_late1), "n_late": len(late)}
    out["jet"] = bool(out["u_far"] > 0 and out["u_far"] > out["u_near"])
    out["ring"] = bool(np.isfinite(t_ring))
    return out


def verdict(ok, reached) -> str:
    return "REPRODUCED" if ok else ("NOT REPRODUCED" if reached else "NOT REACHED")


def ms(x) -> str:
    return f"{x * 1e3:.3f} ms" if np.isfinite(x) else "n/a"


def findings(res: dict) -> list[str]:
    """The five findings (module docstring) from the runs in ``res`` (keyed g1.66, g3.01)."""
    ev = {k: events(r) for k, r in res.items()}
    L = []
    c = CONTACT_GAP
    if "g1.66" in res:
        r, e = res["g1.66"], ev["g1.66"]
        t_exp = e["t_Vmax"] if e["vmax_reached"] else r["t_valid"]
        g, tg = min_gap(r, 0.0, t_exp)
        bad = np.isfinite(g) and g < c
        L.append(f"(a) gamma 1.66, no merging during expansion: min gap {g:.2f} dx at {ms(tg)} over [0, {ms(t_exp)}]"
                 f"{'' if e['vmax_reached'] else ' (max volume not reached)'}, contact below {c} dx: "
                 + ("NOT REPRODUCED" if bad else verdict(True, True) if e["vmax_reached"] else "NOT REACHED"))
        g2, tg2 = min_gap(r, e["t_Vmax"], np.inf) if e["vmax_reached"] else (np.nan, np.nan)
        hit = np.isfinite(g2) and g2 < c
        L.append(f"(b) gamma 1.66, contact during collapse: min gap after t_Vmax {g2:.2f} dx at {ms(tg2)}"
                 f" (run to {ms(r['t_reached'])}, t_Vmin {ms(e['t_Vmin']) if e['vmin_reached'] else 'not reached'}): "
                 + verdict(hit, e["vmin_reached"]))
    if "g3.01" in res:
        r, e = res["g3.01"], ev["g3.01"]
        t_stop = e["t_Vmin"] if e["vmin_reached"] else r["t_valid"]
        g, tg = min_gap(r, 0.0, t_stop)
        contact = np.isfinite(g) and g < c
        rj = [ring_jet(r, e, b) for b in range(2)] if e["vmax_reached"] else []
        L.append(f"(c) gamma 3.01, no contact: min gap {g:.2f} dx at {ms(tg)} over [0, {ms(t_stop)}]"
                 f"{'' if e['vmin_reached'] else ' (first collapse not reached)'}")
        for b, x in enumerate(rj):
            L.append(f"    bubble {r['case'].bubbles[b].name}: ring at {ms(x['t_ring'])}; late collapse "
                     f"[{ms(x['window'][0])}, {ms(x['window'][1])}] ({x['n_late']} snapshots): far-side wall "
                     f"{x['u_far']:+.2f} m/s towards the mid-plane, near-side wall {x['u_near']:+.2f} m/s away from it, "
                     f"equator {x['u_eq']:+.2f} m/s inwards -> ring {'yes' if x['ring'] else 'no'}, "
                     f"jet towards the other {'yes' if x['jet'] else 'no'}")
        ok = (not contact) and len(rj) == 2 and all(x["ring"] and x["jet"] for x in rj)
        L.append("    (c): " + ("NOT REPRODUCED" if contact else verdict(ok, e["vmin_reached"])))
    if len(res) == 2:
        a, b = ev["g1.66"], ev["g3.01"]
        L.append(f"(d) t_Vmax: gamma 3.01 {ms(b['t_Vmax'])} (V {b.get('Vmax', np.nan) * 1e6:.3f} cm^3), gamma 1.66 "
                 f"{ms(a['t_Vmax'])} (V {a.get('Vmax', np.nan) * 1e6:.3f} cm^3); larger gamma earlier: "
                 + verdict(b["t_Vmax"] < a["t_Vmax"], True) if a["vmax_reached"] and b["vmax_reached"] else
                 "(d) larger gamma reaches max volume earlier: NOT REACHED (a volume maximum was not recorded)")
        if a["vmin_reached"] and b["vmin_reached"]:
            L.append(f"(e) collapse pressure peak in the gas (max pressure_max after t_Vmax, the paper's Fig. 10): gamma "
                     f"3.01 {b['p_peak'] / 1e6:.3f} MPa at {ms(b['t_p_peak'])}, gamma 1.66 {a['p_peak'] / 1e6:.3f} MPa at "
                     f"{ms(a['t_p_peak'])}: " + verdict(b["p_peak"] > a["p_peak"], True))
            L.append(f"    of the mean gas pressure (what the coupled ODE's uniform gas stands for): gamma 3.01 "
                     f"{b['m_peak'] / 1e6:.3f} MPa at {ms(b['t_m_peak'])}, gamma 1.66 {a['m_peak'] / 1e6:.3f} MPa at "
                     f"{ms(a['t_m_peak'])}: larger at the larger gamma {'yes' if b['m_peak'] > a['m_peak'] else 'no'}")
            L.append(f"    at the mid-plane gauge (2 R_max off the axis): gamma 3.01 {b['g_peak'] / 1e6:.3f} MPa at "
                     f"{ms(b['t_g_peak'])}, gamma 1.66 {a['g_peak'] / 1e6:.3f} MPa at {ms(a['t_g_peak'])}: larger at "
                     f"the larger gamma {'yes' if b['g_peak'] > a['g_peak'] else 'no'}")
        else:
            L.append("(e) larger gamma has the larger collapse pressure peak: NOT REACHED (first collapse not recorded in "
                     + ", ".join(k for k in ev if not ev[k]["vmin_reached"]) + ")")
    for k, r in res.items():
        for ref in r["ode"]:
            e = events(ref)
            L.append(f"    ODE tier at c = {ref['c']:.0f} m/s, {CASES[k]}: t_Vmax {ms(e['t_Vmax'])} (V {e['Vmax'] * 1e6:.3f} "
                     f"cm^3), t_Vmin {ms(e['t_Vmin'])}, collapse pressure peak {e.get('p_peak', np.nan) / 1e6:.3f} MPa "
                     f"at {ms(e.get('t_p_peak', np.nan))}, gauge peak {e.get('g_peak', np.nan) / 1e6:.3f} MPa")
    return L


def run_lines(r) -> list[str]:
    e = events(r)
    d, num = r["case"].domain, r["case"].numerics
    where = f"far-field sphere of radius {d.radius * 1e3:.1f} mm" if d.shape == "sphere" else "the case's box"
    L = [f"{CASES[r['key']]}: dx = {r['dx'] * 1e3:.2f} mm, {where}, water c = {r['c']:.0f} m/s, {r['n0']} fluid "
         f"particles at start ({r['gas0']} gas), {r['n']} at the end ({int(r['ngas'][-1]) if r['ngas'].size else 0} gas)",
         f"  reached t = {r['t_reached'] * 1e3:.4f} of {r['t_end'] * 1e3:.3f} ms in {r['steps']} steps, wall {r['wall']:.0f} s; "
         f"splits {r['split']}, merges {r['merge']}",
         f"  viscosity {num.viscosity}, alpha {num.alpha:g}" + (f", compression switch with alpha_min {num.alpha_min:g}"
                                                                 if num.alpha_switch else ", constant"),
         f"  status: {r['status']}" + (f" (judged up to {ms(r['t_valid'])})" if r["t_valid"] < r["t_reached"] else ""),
         f"  t_Vmax {ms(e['t_Vmax'])}{'' if e['vmax_reached'] else ' (not yet a maximum)'}"
         f", V = Vmax/2 on the way down {ms(e['t_Vhalf'])}, t_Vmin {ms(e['t_Vmin']) if e['vmin_reached'] else 'not reached'}"]
    if r["cz"].size:
        d = r["cz"][:, 1] - r["cz"][:, 0]
        L.append(f"  centroid distance {d[0] * 1e3:.2f} mm at start, {d[-1] * 1e3:.2f} mm at the end")
    for label, tq in (("t_Vmax", e["t_Vmax"]), ("the end", r["t_reached"])):
        if np.isfinite(tq) and r["sink"].shapes:
            t, _, sh = min(r["sink"].shapes, key=lambda x: abs(x[0] - tq))
            L.append(f"  coherent gas (fraction of gas particles touching another of their bubble) at {label} "
                     f"({ms(t)}): " + ", ".join(f"{b.name} {x['coherent']:.2f}" for b, x in zip(r["case"].bubbles, sh)))
    return L


# --- figures ----------------------------------------------------------------------------------

PAPER_TIMES = (1.44e-3, 2.56e-3)  # s: the instants of the paper's Figs. 8 and 9 that its text names
PANELS = ("early expansion", "paper's 1.44 ms", "max volume", "paper's 2.56 ms", "collapse (V = Vmax/2)",
          "min volume", "last recorded")


def instants(r) -> list[float]:
    e = events(r)
    snaps = [s[0] for s in r["sink"].snapshots]
    t_last = snaps[-1] if snaps else np.nan
    early = 0.25 * e["t_Vmax"] if e["vmax_reached"] else 0.3e-3
    want = [early, PAPER_TIMES[0], e["t_Vmax"] if e["vmax_reached"] else np.nan, PAPER_TIMES[1], e["t_Vhalf"],
            e["t_Vmin"] if e["vmin_reached"] else np.nan, t_last]
    return [w if np.isfinite(w) and w <= t_last * (1 + 1e-9) else np.nan for w in want]


def plot_shapes(res, path):
    import matplotlib.pyplot as plt
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LogNorm

    rows = list(res.values())
    fig, axes = plt.subplots(len(rows), len(PANELS), figsize=(2.6 * len(PANELS) + 1.0, 4.2 * len(rows)), squeeze=False)
    fig.subplots_adjust(left=0.07, right=0.9, bottom=0.07, top=0.93, wspace=0.35, hspace=0.3)
    norm = LogNorm(1e3, 1e7)
    fig.colorbar(ScalarMappable(norm, "viridis"), cax=fig.add_axes([0.92, 0.25, 0.015, 0.5]), label="gas pressure (Pa)")
    for row, r in zip(axes, rows):
        snaps = r["sink"].snapshots
        ts = np.array([s[0] for s in snaps])
        chosen = [snaps[int(np.argmin(abs(ts - w)))] if np.isfinite(w) else None for w in instants(r)]
        gas = [c[1] for c in chosen if c and c[1]["r"].size]
        ext = 1.15 * max((np.max(f["r"]) for f in gas), default=0.02)
        zs = np.concatenate([f["z"] for f in gas] or [np.zeros(1)])
        z0, z1 = zs.min() - 0.15 * ext, zs.max() + 0.15 * ext
        for ax, label, c in zip(row, PANELS, chosen):
            ax.set_xlim(-ext * 1e3, ext * 1e3)
            ax.set_ylim(z0 * 1e3, z1 * 1e3)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
            ax.axhline(r["z_mid"] * 1e3, color="0.8", lw=0.5)
            if c is None:
                ax.text(0.5, 0.5, f"not reached\n(run ended at\n{r['t_reached'] * 1e3:.3f} ms)", ha="center",
                        va="center", transform=ax.transAxes, fontsize=7)
                ax.set_title(label, fontsize=8)
                continue
            t, f = c
            ax.apply_aspect()
            pts_per_m = ax.get_position().width * fig.get_figwidth() * 72 / (2 * ext)
            size = (pts_per_m * np.sqrt(f["area"])) ** 2
            for sgn in (1, -1):
                ax.scatter(sgn * f["r"] * 1e3, f["z"] * 1e3, c=np.clip(f["p"], 1e3, 1e7), s=size, norm=norm,
                           cmap="viridis", marker="s", linewidths=0)
            ax.set_title(f"{label}\nt = {t * 1e3:.3f} ms", fontsize=8)
        row[0].set_ylabel(f"{CASES[r['key']]}\nz (mm)", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("r (mm), mirrored", fontsize=8)
    fig.savefig(path, dpi=110)


def plot_histories(res, path):
    import matplotlib.pyplot as plt

    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(7, 8.5), sharex=True)
    for r in res.values():
        line, = a1.plot(r["t"] * 1e3, r["V"] * 1e6, label=f"{CASES[r['key']]} (to {r['t_reached'] * 1e3:.3f} ms)")
        a2.semilogy(r["t"] * 1e3, r["pmax"], color=line.get_color())
        for ref, ls in zip(r["ode"], ("--", ":")):
            a1.plot(ref["t"] * 1e3, ref["V"] * 1e6, ls, lw=0.8, color=line.get_color())
            a2.semilogy(ref["t"] * 1e3, ref["pmax"], ls, lw=0.8, color=line.get_color())
        ts, g = gap_series(r)
        a3.plot(ts * 1e3, np.where(np.isfinite(g), g, np.nan), color=line.get_color())
    a1.plot([], [], "k--", lw=0.8, label="ODE tier, coupled Keller-Miksis at the run's c (dashed)")
    a1.plot([], [], "k:", lw=0.8, label="the same at c = 1480 m/s (dotted)")
    a1.set_ylabel("total bubble volume (cm$^3$)")
    a1.legend(fontsize=8)
    a2.set_ylabel("max gas pressure (Pa)")
    a3.axhline(CONTACT_GAP, color="k", lw=0.6, ls="--")
    a3.set_ylabel("gap between the gas sets (dx)")
    a3.set_xlabel("t (ms)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def report(res: dict, out: Path) -> None:
    """bubble_pair.txt and the two figures in ``out`` from the runs in ``res`` (keyed g1.66, g3.01)."""
    lines = [x for r in res.values() for x in run_lines(r)]
    found = ["", "Findings (contact: edge-to-edge gap below %.1f dx; %s)" % (CONTACT_GAP, PAPER)] + findings(res)
    print("\n".join(lines + found))
    lines += found + ["", "How it is measured (benchmarks/bubble_pair.py):", __doc__[__doc__.index("Measurements."):].rstrip()]
    out.mkdir(parents=True, exist_ok=True)
    (out / "bubble_pair.txt").write_text("\n".join(lines) + "\n")
    plot_shapes(res, out / "bubble_pair_shapes.png")
    plot_histories(res, out / "bubble_pair_histories.png")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", nargs="?", default="run", choices=("run", "report"))
    ap.add_argument("--dx", type=float, default=None, help="particle spacing, m (default: the case's)")
    ap.add_argument("--t-end", type=float, default=None, help="end time, s (default: the case's)")
    ap.add_argument("--wall-budget", type=float, default=7200.0, help="wall seconds per run")
    ap.add_argument("--snap-dt", type=float, default=1.0e-5, help="interval of the measured snapshots, s")
    ap.add_argument("--sphere", type=float, default=4.0,
                    help="far-field sphere this many R_max beyond each bubble centre; 0: the case's own domain")
    ap.add_argument("--case", action="append", choices=list(CASES), help="run only these (default both)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a case field")
    ap.add_argument("--out", type=Path, default=HERE, help="folder of the outputs")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    OUT.mkdir(parents=True, exist_ok=True)
    for key in (args.case or list(CASES)) if args.what == "run" else ():
        r = run(key, args.dx, args.t_end, args.wall_budget, args.snap_dt, args.sphere, _overrides(args.set))
        r["ode"] = [ode_reference(r, c) for c in (r["c"], C_PHYSICAL)]
        print("\n".join(run_lines(r)), flush=True)
        (OUT / f"{key}.pkl").write_bytes(pickle.dumps(r))
    res = {k: pickle.loads((OUT / f"{k}.pkl").read_bytes()) for k in CASES if (OUT / f"{k}.pkl").exists()}
    report(res, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
