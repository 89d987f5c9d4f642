"""bubble-single with the SPH model against Keller-Miksis: domain ladder x far-field options x water.

Every run is the library bubble (R0 3.06 mm, p_g0 4.92 MPa, gas 10 kg/m^3, gamma 1.25, 1 m deep)
with the z = 0 plane as a symmetry plane and gravity off (buoyancy moves this bubble ~0.1 mm over
the 3 ms cycle), h/dx = 2.0, VAS on, to 3.4 ms, in one of three far-field treatments at a distance
D = 4, 8 or 12 R_max (R_max = 15 mm) from the centre:

* ``sphere``: domain.shape = "sphere", radius D: the water beyond it is the far field of the
  bubble's own volume history (solver/farfield.py);
* ``sponge-far``: the box r, z <= D with walls and a 12 mm pressure-release sponge that relaxes
  towards p_inf + rho V''(t - r/c)/(4 pi r) (domain.sponge_far_field);
* ``sponge``: the same box, the sponge relaxing towards p_inf.

and one of two waters: ``tait`` (the artificial sound speed of solver.build's rule, 566 m/s here)
or ``mg`` (Mie-Grueneisen, c = 1480 m/s, the physical water).

For each run: R(t) = (3 V / 4 pi)^(1/3) of the volume history (P-12); R_max and its time, the first
collapse (the minimum of R after R_max) and its time, R_min, the collapse pressure peak in the gas
(the largest pressure_max after R_max, one particle's, and the largest pressure_mean, the gas's
mean, which is what the uniform gas of Keller-Miksis stands for) and at the gauge 30 mm = 2 R_max
off the centre on the plane (its largest value, and the largest of its MEAN_WIDTH running mean, which a noisy record
needs); against two Keller-Miksis solutions of the same discrete initial state (the built model's
gas volume, p_g0, gamma, p_inf, rho0): at c = 1480 m/s (the physical reference: the error a user
gets) and at the run's own water sound speed (the model-consistent reference: what the SPH can be
asked to reproduce). Keller-Miksis's gas pressure peak is p_g0 (R0 / R_min)^(3 gamma); its gauge
pressure is the far field of its own volume history at the gauge (farfield.field: the
incompressible near field plus the outgoing wave at the retarded time), the formula the
spherical boundary imposes. Rows labelled -aX run with numerics.alpha = X (ALPHAS: the viscosity
ladder), the others with the library case's alpha; rows labelled -swN with numerics.alpha_switch
(the compression switch, docs/method.md §4) and numerics.alpha_min = N, the others without it (a
constant alpha); rows labelled -cav with water.cavitation_pressure = 2339 Pa (the one-fluid cut-off
at the vapour pressure by the water's local mean, docs/method.md §8), rows labelled -cav-particle
with the per-particle form it replaced (runs saved by the code before it; this script no longer
makes them), the others with the law's tension. Rows saved before the mean
gas pressure was recorded show nan in its column.

Usage: .venv/bin/python benchmarks/bubble_single.py [run] [--only LABEL,...] [--set key.path=value ...]
and .venv/bin/python benchmarks/bubble_single.py report. ``run`` runs the labels of ``runs()``
(all, or those of --only) and keeps each in benchmarks/data/bubble_single/LABEL.{npz,json}
(series, measures); with --set (extra case overrides for every run, for probes)
the blocks are printed only, unless --out names a folder to keep them in. ``report`` writes benchmarks/bubble_single.txt (the table over the
saved runs, then their blocks) and bubble_single.png (R(t) by far-field treatment, by water and by
resolution, and the gauge pressure) from what is saved, so runs can be made as separate processes.
The wall times were measured on the project's 2-core machine with other jobs running (one thread
per run, two runs at a time): they are upper bounds. Each run gets WALL_BUDGET seconds and is
stopped there.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

import cases
from cases.schema import VAPOUR_PRESSURE
import provenance
import solver
from solver import farfield, probes
from solver.sink import MemorySink
from solver.tiers import ode, scene_of_model
from solver.tiers.bubble_ode import solve

HERE = Path(__file__).parent
OUT = HERE / "data" / "bubble_single"  # committed: docs/validation.md is made from it
T_END = 3.4e-3  # past the Keller-Miksis first collapse (3.03-3.08 ms) and into the rebound
WALL_BUDGET = 3600.0
R_MAX = 0.015  # m, the bubble's maximum radius (Keller-Miksis 14.99 mm), unit of the distances
GAUGE_R = 2.0 * R_MAX
C_PHYSICAL = 1480.0
DX = 1.0e-3
# numerics.alpha ladder per water (the delta-SPH viscosity Pi, nu ~ alpha h c / 8: the physical
# c = 1480 m/s makes the water 2.6 x as viscous as the artificial 566 m/s at the same alpha)
ALPHAS = {"tait": (0.0077, 0.004), "mg": (0.005,)}
# (water, dx, numerics.alpha_min, sphere radius in R_max) of the runs with the compression switch
# (numerics.alpha_switch)
SWITCHED = (("tait", DX, 0.0, 4), ("tait", 0.8e-3, 0.0, 4), ("mg", DX, 0.0, 4), ("tait", DX, 0.005, 4),
            ("tait", 0.8e-3, 0.005, 4), ("mg", DX, 0.005, 4), ("mg", 0.8e-3, 0.005, 4), ("mg", DX, 0.005, 8),
            ("mg", 0.6e-3, 0.005, 4),
            # the spacing that holds the library bubble's volume (0.756 mm: 1.018 x, service.checks.fitting_spacing)
            ("tait", 0.756e-3, 0.005, 4), ("mg", 0.756e-3, 0.005, 4))
# s: short against the collapse pulse at the gauge (~100-200 us), long against a step (~1 us)
MEAN_WIDTH = 2.0e-5
KM_WINDOW = 5.0e-6  # s, the fit window of the Keller-Miksis gauge's V'' (1 us samples)


def runs() -> dict[str, dict]:
    """label -> (dx, treatment, distance in R_max, water)."""
    out = {}
    for water in ("tait", "mg"):
        for treat in ("sphere", "sponge-far", "sponge"):
            for dist in (4, 8, 12):
                out[f"{treat}-{dist}-{water}"] = {"dx": DX, "treatment": treat, "distance": dist, "water": water}
    for dx in (0.8e-3, 0.6e-3):  # the resolution ladder of the sphere at 4 R_max
        out[f"sphere-4-tait-{dx * 1e3:.1f}mm"] = {"dx": dx, "treatment": "sphere", "distance": 4, "water": "tait"}
    for water, alphas in ALPHAS.items():  # the viscosity ladder, alpha c the kinematic scale of Pi
        for alpha in alphas:
            out[f"sphere-4-{water}-a{alpha:g}"] = {"dx": DX, "treatment": "sphere", "distance": 4, "water": water,
                                                   "alpha": alpha}
    # the resolution ladder of the row nearest to physical water
    out["sphere-4-mg-a0.005-0.8mm"] = {"dx": 0.8e-3, "treatment": "sphere", "distance": 4, "water": "mg", "alpha": 0.005}
    for water, dx, alpha_min, dist in SWITCHED:  # the compression switch at the library alpha
        label = f"sphere-{dist}-{water}-sw{alpha_min:g}" + ("" if dx == DX else f"-{dx * 1e3:g}mm")
        out[label] = {"dx": dx, "treatment": "sphere", "distance": dist, "water": water, "alpha_min": alpha_min}
        if alpha_min and dist == 4 and dx != 0.6e-3:  # the same with the water cut off at its vapour pressure
            out[f"{label}-cav"] = out[label] | {"cavitation": VAPOUR_PRESSURE}
    return out


def overrides(spec: dict) -> dict:
    d = spec["distance"] * R_MAX
    over = {"resolution.dx": spec["dx"], "resolution.h_factor": 2.0, "environment.gravity": False, "time.t_end": T_END,
            "domain.mirror_z": 0.0, "gauges": [{"name": "2Rmax", "r": GAUGE_R, "z": 0.0}], "output.gauge_dt": 5.0e-6,
            "water.eos": "tait" if spec["water"] == "tait" else "mie-gruneisen"}
    if spec.get("alpha") is not None:
        over["numerics.alpha"] = spec["alpha"]
    over["water.cavitation_pressure"] = spec.get("cavitation")  # null (the law's tension) unless -cav
    over["numerics.alpha_switch"] = spec.get("alpha_min") is not None  # constant alpha unless -swN
    if spec.get("alpha_min") is not None:
        over["numerics.alpha_min"] = spec["alpha_min"]
    if spec["treatment"] == "sphere":
        return over | {"domain.shape": "sphere", "domain.radius": d}
    return over | {"domain.shape": "box", "domain.r_max": d, "domain.z_min": 0.0, "domain.z_max": d, "domain.walls": ["outer", "top"],
                   "domain.sponge": 0.012, "domain.sponge_velocity": False,
                   "domain.sponge_far_field": spec["treatment"] == "sponge-far"}


def km_gauge(t: np.ndarray, R: np.ndarray, c: float, rho: float, p_inf: float) -> np.ndarray:
    """The pressure at the gauge of the Keller-Miksis bubble R(t) (sampled at t): farfield.field of
    its volume history, with V'' fitted over KM_WINDOW (the reference is smooth: no noise to
    filter)."""
    vol = (4.0 / 3.0 * np.pi * R**3)[:, None]
    return np.array([farfield.field(np.array([GAUGE_R]), np.array([0.0]), tk, t, vol, np.array([0.0]), np.array([Rk]),
                                    KM_WINDOW, c, rho, p_inf, 0.0)[0][0] for tk, Rk in zip(t, R)])


def keller_miksis(scene, c: float, times: np.ndarray) -> dict:
    """Keller-Miksis of an ODE scene (the built model's initial state, scene_of_model, or the
    case's bubble as given, scene_of) at sound speed c: R(t), the first cycle (probes.first_cycle,
    as for the SPH), the gas pressure at the minimum and the gauge pressure history (module
    docstring)."""
    scene = dataclasses.replace(scene, c=c)
    block, _ = solve(scene, times)
    R = block.R[:, 0]
    p_inf = float(scene.p_inf[0])
    gauge = km_gauge(times, R, c, scene.rho, p_inf)
    cyc = probes.first_cycle(times, R)
    p_gas = float(scene.gas_pressure(cyc["R_min"])[0])  # the uniform gas: its peak is its mean's
    return {"c": c, "rho": scene.rho, "p_inf": p_inf, "t": times, "R": R, **cyc, "p_gas": p_gas, "p_gas_mean": p_gas,
            **gauge_peaks(times, gauge, cyc["t_max"]), "gauge": gauge}


def running_mean(t: np.ndarray, p: np.ndarray, width: float = MEAN_WIDTH) -> np.ndarray:
    """p averaged over the samples within width/2 of each time (t evenly sampled)."""
    n = max(1, int(round(width / (t[1] - t[0]))))
    return np.convolve(np.nan_to_num(p), np.ones(n) / n, mode="same")


def gauge_peaks(t, p, t_max) -> dict:
    """The collapse peaks of a gauge history: the largest pressure after t_max and the largest of
    its MEAN_WIDTH running mean."""
    after = t > t_max
    if not after.any():
        return {"p_gauge": np.nan, "p_gauge_mean": np.nan}
    return {"p_gauge": float(np.nanmax(p[after])), "p_gauge_mean": float(np.max(running_mean(t, p)[after]))}


def measure(t, R, pmax, pmean, tg, pg) -> dict:
    """The SPH's first cycle (probes.first_cycle) and its collapse pressure peaks after t(R_max):
    the largest pressure_max and pressure_mean of the gas (pmean None: not recorded) and the
    gauge's (gauge_peaks)."""
    out = probes.first_cycle(t, R)
    done = np.isfinite(out["t_min"])
    after = t > out["t_max"]
    gas = {"p_gas": float(np.max(pmax[after])) if done else np.nan,
           "p_gas_mean": float(np.max(pmean[after])) if done and pmean is not None else np.nan}
    return out | gas | gauge_peaks(tg, pg, out["t_max"] if done else np.inf)


def run(label: str, spec: dict, extra: dict) -> dict:
    case = cases.load("bubble-single", overrides(spec) | extra)
    model = solver.build(case)
    times = np.arange(0.0, T_END + 0.5e-6, 1.0e-6)
    c_model = model.sponge["c"]
    gas_z = model.parts.z[model.parts.bubble == 0]
    gas_rows = [int(n) for n in np.unique(np.round(gas_z / model.dx, 6), return_counts=True)[1]]  # from the lowest row up
    refs = {"physical": keller_miksis(scene_of_model(model), C_PHYSICAL, times),
            "model": keller_miksis(scene_of_model(model), c_model, times)}
    sink = MemorySink()
    t0 = time.perf_counter()
    status = "successful"
    try:
        out = solver.run(model, sink, should_stop=lambda: time.perf_counter() - t0 > WALL_BUDGET)
        status = out["status"] + (f" ({out['message']}, wall budget {WALL_BUDGET:.0f} s)" if out["message"] else "")
    except solver.SolverError as exc:
        status = f"failed: {exc}"
    wall = time.perf_counter() - t0
    t, vol = sink.series("bubbles", "volume")
    _, pmax = sink.series("bubbles", "pressure_max")
    _, pmean = sink.series("bubbles", "pressure_mean")
    tg, pg = sink.series("gauges", "pressure")
    R = (3.0 * vol[:, -1] / (4.0 * np.pi)) ** (1.0 / 3.0)
    return {"label": label, **spec, "alpha": case.numerics.alpha, "ran": provenance.record(), "c": c_model, "n0": model.info["n_fluid"], "gas_rows": gas_rows,
            "volume_ratio": model.info["bubble_volume_ratio"][0], "n": model.parts.n, "steps": model.step,
            "t_reached": model.t, "wall": wall, "status": status, "split": model.counters["n_split"],
            "merge": model.counters["n_merge"], "sph": measure(t, R, pmax[:, -1], pmean[:, -1], tg, pg[:, 0]),
            "refs": refs, "series": {"t": t, "R": R, "pmax": pmax[:, -1], "pmean": pmean[:, -1], "tg": tg, "pg": pg[:, 0]}}


QUANTITIES = (("R_max", "R_max", 1e3, "mm"), ("t_max", "t(R_max)", 1e3, "ms"), ("t_min", "t_collapse", 1e3, "ms"),
              ("R_min", "R_min", 1e3, "mm"), ("p_gas", "p_gas peak", 1e-6, "MPa"),
              ("p_gas_mean", "mean p_gas peak", 1e-6, "MPa"), ("p_gauge", "p(2 R_max) peak", 1e-6, "MPa"),
              ("p_gauge_mean", "p(2R) 20us peak", 1e-6, "MPa"))


def block(res: dict) -> list[str]:
    s = res["sph"]
    L = [f"[{res['label']}] dx = {res['dx'] * 1e3:.2f} mm, {res['treatment']} at {res['distance']} R_max, water "
         f"{res['water']} (c = {res['c']:.0f} m/s), alpha {res['alpha']:g}: {res['n0']} particles at start, {res['n']} at the end, "
         f"{res['steps']} steps to {res['t_reached'] * 1e3:.3f} ms, wall {res['wall']:.0f} s; splits {res['split']}, "
         f"merges {res['merge']}; {res['status']}"]
    for key, name, scale, unit in QUANTITIES:
        row = f"  {name:>16}: SPH {s[key] * scale:8.3f} {unit}"
        for ref in ("physical", "model"):
            r = res["refs"][ref]
            row += f" | KM c={r['c']:.0f}: {r[key] * scale:8.3f} ({100 * (s[key] / r[key] - 1):+6.1f} %)"
        L.append(row)
    return L


def save(res: dict, out: Path = OUT) -> None:
    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / f"{res['label']}.npz", **res["series"],
             **{f"km_{k}_{q}": res["refs"][k][q] for k in res["refs"] for q in ("t", "R", "gauge")})
    meta = {k: v for k, v in res.items() if k not in ("series", "refs")}
    meta["refs"] = {k: {q: v for q, v in r.items() if q not in ("t", "R", "gauge")} for k, r in res["refs"].items()}
    (out / f"{res['label']}.json").write_text(json.dumps(meta, indent=1, default=float))


def as_given(metas: dict, order: list) -> list[str]:
    """The table against Keller-Miksis of the case's bubble as given (R0, p_g0 and the gas
    density of the case, not the lattice's initial volume) in physical water: the error a user
    who asked for that bubble gets, with the lattice's initial volume in it (its equivalent
    radius offset, from each run's own reference R(0))."""
    times = np.arange(0.0, T_END + 0.5e-6, 1.0e-6)
    case = cases.load("bubble-single", overrides(runs()["sphere-4-tait"]))
    given = keller_miksis(ode.scene_of(case, "keller-miksis"), C_PHYSICAL, times)
    r0 = case.bubbles[0].radius
    keys = [q for q in QUANTITIES if q[0] != "p_gas"]
    L = [f"Errors against Keller-Miksis of the bubble as the case gives it (R0 = {r0 * 1e3:.2f} mm: R_max "
         f"{given['R_max'] * 1e3:.2f} mm, t(R_max) {given['t_max'] * 1e3:.3f} ms, collapse {given['t_min'] * 1e3:.3f} ms, "
         f"R_min {given['R_min'] * 1e3:.2f} mm) at c = 1480 m/s; 'R(0)': the equivalent radius of the lattice cells the "
         "gas starts in, against R0 (solver.build's bubble_volume_ratio; rows run before commit 0fe62da started in the cells "
         "inside R0, later ones in the lattice ball nearest its volume with ties split by rounding (before 981b477), docs/method.md §1): it is in every error of this table",
         f"{'run':>27} {'R(0)':>6} | " + " | ".join(f"{name:>15}" for _, name, _, _ in keys)]
    for k in order:
        m, d = metas[k], np.load(OUT / f"{k}.npz")
        cells = [f"{100 * (m['sph'][key] / given[key] - 1):+15.1f}" for key, *_ in keys]
        L.append(f"{k:>27} {100 * (d['km_physical_R'][0] / r0 - 1):+6.1f} | " + " | ".join(cells))
    return L


def report() -> None:
    """The summary table (errors against Keller-Miksis at c = 1480 m/s and, in brackets, at the
    run's own c) over every saved run, then each run's block; and the figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metas = {p.stem: json.loads(p.read_text()) for p in sorted(OUT.glob("*.json"))}
    for k, m in metas.items():  # the measures again from the saved series, as this version takes them
        d = np.load(OUT / f"{k}.npz")
        m["sph"] = measure(d["t"], d["R"], d["pmax"], d["pmean"] if "pmean" in d else None, d["tg"], d["pg"])
        for ref, r in m["refs"].items():
            r["p_gas_mean"] = r["p_gas"]  # (as keller_miksis sets it; the refs of older runs lack it)
            r["gauge"] = km_gauge(d[f"km_{ref}_t"], d[f"km_{ref}_R"], r["c"], r["rho"], r["p_inf"])
            r.update(gauge_peaks(d[f"km_{ref}_t"], r["gauge"], r["t_max"]))
    order = [k for k in runs() if k in metas] + sorted(k for k in metas if k not in runs())
    head = (f"{'run':>27} {'N':>6} {'wall s':>7} | " + " | ".join(f"{name:>16}" for _, name, _, _ in QUANTITIES))
    L = ["Errors against Keller-Miksis of the same initial state at c = 1480 m/s (physical water), and in brackets at "
         "the run's own c (model-consistent); dx = 1 mm unless the label says; -aX: numerics.alpha = X, else the "
         "library case's; -swN: the compression switch with numerics.alpha_min = N; -cav: "
         "water.cavitation_pressure = 2339 Pa (the cut-off at the vapour pressure, by the water's local mean); "
         "-cav-particle: the same by each particle's own pressure, the form before solver/cavitation.py (saved runs "
         "of that code); nan: not recorded by that run",
         head]
    for k in order:
        m = metas[k]
        cells = []
        for key, *_ in QUANTITIES:
            s = m["sph"][key]
            cells.append(f"{100 * (s / m['refs']['physical'][key] - 1):+6.1f} ({100 * (s / m['refs']['model'][key] - 1):+6.1f})")
        L.append(f"{k:>27} {m['n0']:>6} {m['wall']:>7.0f} | " + " | ".join(f"{c:>16}" for c in cells))
    L += [""] + as_given(metas, order) + [""]
    for k in order:
        L += block(metas[k])
    (HERE / "bubble_single.txt").write_text("\n".join(L) + "\n" + "\n" + __doc__)
    fig, axes = plt.subplots(2, 2, figsize=(13, 9))
    panels = {"far-field treatment (dx 1 mm, Tait water)": [k for k in order if k.endswith("-tait")],
              "water and viscosity (sphere 4 R_max, dx 1 mm)": [
                  k for k in order if k.startswith(("sphere-4-mg", "sphere-4-tait-a", "sphere-4-tait-sw"))
                  and not k.endswith("mm")],
              "resolution (sphere 4 R_max; the dotted line is the last row's physical reference)": [
                  "sphere-4-tait"] + [k for k in order if k.endswith("mm")]}
    for ax, (title, labels) in zip(axes.flat, panels.items()):
        for k in (k for k in labels if k in metas):
            d = np.load(OUT / f"{k}.npz")
            line, = ax.plot(d["t"] * 1e3, d["R"] * 1e3, lw=1.0, label=k)
            ax.plot(d["km_model_t"] * 1e3, d["km_model_R"] * 1e3, "--", lw=0.7, color=line.get_color())
        ax.plot(d["km_physical_t"] * 1e3, d["km_physical_R"] * 1e3, "k:", lw=0.8, label="Keller-Miksis, c = 1480 m/s")
        ax.plot([], [], "k--", lw=0.7, label="Keller-Miksis at the run's c (its colour)")
        ax.set(title=title, xlabel="t (ms)", ylabel="equivalent radius (mm)")
        ax.legend(fontsize=7)
    ax = axes[1, 1]
    for k in (k for k in ("sphere-4-tait-sw0.005-0.8mm", "sphere-4-mg-sw0.005", "sphere-8-mg-sw0.005",
                          "sphere-4-mg-sw0.005-0.8mm", "sphere-4-mg-sw0.005-0.6mm") if k in metas):
        d = np.load(OUT / f"{k}.npz")
        line, = ax.plot(d["tg"] * 1e3, d["pg"] / 1e6, lw=1.0, label=k)
        ax.plot(d["km_model_t"] * 1e3, metas[k]["refs"]["model"]["gauge"] / 1e6, "--", lw=0.7, color=line.get_color())
    ax.plot([], [], "k--", lw=0.7, label="Keller-Miksis far field at the run's c")
    ax.set(title="collapse pulse 2 R_max from the centre, on the plane", xlabel="t (ms)", ylabel="p (MPa)",
           xlim=(2.7, 3.4))
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "bubble_single.png", dpi=110)


def main():
    from service.cli import _overrides

    ap = argparse.ArgumentParser()
    ap.add_argument("what", nargs="?", default="run", choices=("run", "report"))
    ap.add_argument("--only", default=None, help="comma-separated labels of RUNS")
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="case override for every run")
    ap.add_argument("--out", type=Path, default=None, help="keep the runs here instead (with or without --set)")
    args = ap.parse_args()
    if args.what == "report":
        report()
        return
    extra = _overrides(args.set)
    table = runs()
    for label in (args.only.split(",") if args.only else table):
        res = run(label, table[label], extra)
        print("\n".join(block(res)), flush=True)
        if args.out or not extra:
            save(res, args.out or OUT)


if __name__ == "__main__":
    main()
