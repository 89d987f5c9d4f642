"""The bubble part of docs/validation.md: the single bubble's first cycle by every model, against
Keller-Miksis of the bubble as the case gives it at the physical c = 1480 m/s (and, beside it,
of each SPH run's own initial state, which the lattice sets).

Rows: the SPH runs saved by ``bubble_single.py run`` (benchmarks/data/bubble_single/*.json: far-field
treatment, distance, water, resolution, viscosity; errors against Keller-Miksis at 1480 m/s and at
the run's own c, the model-consistent comparison), and the ODE tier's other equations
(Rayleigh-Plesset, Gilmore) and Keller-Miksis at the SPH's artificial c = 566 m/s, on the library
bubble's initial state, timed here. Quantities: t(R_max), R_max, the first collapse time and R_min
(probes.first_cycle), the gas pressure peak of the collapse (of the largest particle pressure and
of the mean gas pressure, nan for runs saved before it was recorded) and the peak 2 R_max from
the centre (bubble_single.measure). The Pareto fronts are over wall time and |error| against
physical water.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

import cases
import pareto
from bubble_single import C_PHYSICAL, T_END, keller_miksis
from pareto import pct
from solver import probes
from solver.tiers import scene_of
from solver.tiers.bubble_ode import solve

HERE = Path(__file__).parent
DATA = HERE / "data" / "bubble_single"
QUANTITIES = {"t_max": "t(R_max)", "R_max": "R_max", "t_min": "collapse time", "R_min": "R_min",
              "p_gas": "gas peak", "p_gas_mean": "mean gas peak", "p_gauge_mean": "peak at 2 R_max"}


def _errors(got: dict, ref: dict) -> dict:
    return {q: got[q] / ref[q] - 1.0 if np.isfinite(got.get(q, np.nan)) and ref.get(q) else np.nan
            for q in QUANTITIES}


def sph_rows() -> list[dict]:
    """One row per saved SPH run, errors against Keller-Miksis of the bubble as the case gives it
    at 1480 m/s (``given``, what a user gets: the lattice's initial volume is in it), of the run's
    own initial state at 1480 m/s (``phys``) and at the run's own c (``model``)."""
    given = keller_miksis(dataclasses.replace(_scene(), equation="keller-miksis"), C_PHYSICAL,
                          np.arange(0.0, T_END + 0.5e-6, 1.0e-6))  # with its gauge history, as bubble_single's
    out = []
    for path in sorted(DATA.glob("*.json")):
        m = json.loads(path.read_text())
        ran = m.get("ran", {})
        out.append({"model": f"SPH {m['label']}", "config": f"SPH {m['treatment']} {m['water']}", "n": m["n0"],
                    "steps": m["steps"], "wall": m["wall"], "status": m["status"],
                    "err": {"given": _errors(m["sph"], given), "phys": _errors(m["sph"], m["refs"]["physical"]),
                            "model": _errors(m["sph"], m["refs"]["model"])},
                    "ran": f"{ran.get('commit', '?')}, {ran.get('date', '?')}, {ran.get('threads', '?')} thr"})
    return out


def _scene():
    """The library bubble as the case gives it (no gravity), in physical water."""
    return dataclasses.replace(scene_of(cases.load("bubble-single", {"model": "ode", "environment.gravity": False})),
                               c=C_PHYSICAL)


def _cycle(s):
    """The first cycle of ODE scene s (probes.first_cycle) and the gas pressure at its minimum, timed."""
    times = np.arange(0.0, T_END + 0.5e-6, 1.0e-6)
    t0 = time.perf_counter()
    block, _ = solve(s, times)
    wall = time.perf_counter() - t0
    out = probes.first_cycle(times, block.R[:, 0])
    p_gas = float(s.gas_pressure(out["R_min"])[0])  # a uniform gas: its largest pressure is its mean
    return out | {"p_gas": p_gas, "p_gas_mean": p_gas, "p_gauge_mean": np.nan}, wall


def ode_rows() -> list[dict]:
    """Rayleigh-Plesset and Gilmore at 1480 m/s and Keller-Miksis at 566 m/s, on the library
    bubble as given, against Keller-Miksis at 1480 m/s (each timed here)."""
    scene = _scene()
    ref, _ = _cycle(dataclasses.replace(scene, equation="keller-miksis"))
    rows = []
    for label, s in (("ODE Rayleigh-Plesset", dataclasses.replace(scene, equation="rayleigh-plesset")),
                     ("ODE Gilmore", dataclasses.replace(scene, equation="gilmore")),
                     ("ODE Keller-Miksis, c 566 m/s", dataclasses.replace(scene, equation="keller-miksis", c=566.0))):
        got, wall = _cycle(s)
        err = _errors(got, ref)
        rows.append({"model": label, "config": label, "n": None, "steps": None, "wall": wall, "status": "successful",
                     "err": {"given": err, "phys": err, "model": {q: np.nan for q in QUANTITIES}}, "ran": "here"})
    return rows


def markdown(rows: list[dict]) -> list[str]:
    """The section's lines: the table (physical, and in brackets model-consistent), the fronts."""
    L = ["## Bubbles", "",
         "The library bubble (R0 3.06 mm, p_g0 4.92 MPa, gas 10 kg/m³, γ 1.25, 1 m deep; no gravity, the z = 0 "
         "plane a mirror) through its first cycle. Each cell: the error against Keller–Miksis of the bubble as the "
         "case gives it at the physical c = 1480 m/s (what a user gets), then in square brackets against "
         "Keller–Miksis of the run's own initial state at 1480 m/s (the gas starts in the cells nearest the centre "
         "whose volume is nearest the sphere's, `solver.build.GasCells`; the rows record the cells they started in: "
         "the cells inside R0 before commit 0fe62da, the nearest lattice ball with ties split by rounding before 981b477; "
         "0.94–1.21 × the sphere's at these spacings: each row's R(0) in benchmarks/bubble_single.txt), and in round brackets at the run's own sound speed (the model-consistent "
         "comparison; Tait water runs at the artificial 566 m/s). SPH rows from `benchmarks/bubble_single.py` (labels: far-field "
         "treatment, distance in R_max, water, dx when not 1 mm, `-aX` the viscosity α, `-swN` the compression "
         "switch with α_min = N, the library bubbles' viscosity); the pairs are in "
         "`benchmarks/bubble_pair.txt`.", "",
         "| model | particles | steps | wall s | " + " | ".join(QUANTITIES.values()) + " | status | ran at |",
         "|---|---|---|---|" + "---|" * len(QUANTITIES) + "---|---|"]
    for r in rows:
        cells = [pct(r["err"]["given"][q])
                 + (f" [{pct(r['err']['phys'][q])}]" if r["err"]["phys"] is not r["err"]["given"] else "")
                 + (f" ({pct(r['err']['model'][q])})" if np.isfinite(r["err"]["model"][q]) else "") for q in QUANTITIES]
        status = "ok" if r["status"].startswith("successful") else r["status"].split(":")[0]
        L.append(f"| {r['model']} | {r['n'] or ''} | {r['steps'] or ''} | {r['wall']:.3g} | " + " | ".join(cells)
                 + f" | {status} | {r['ran']} |")
    L += ["", "Pareto fronts (wall time against |error| against the bubble as given in physical water):", ""]
    for q in ("t_min", "R_min", "p_gas"):
        L.append(f"* {QUANTITIES[q]}: " + " → ".join(
            f"{r['model']} ({r['wall']:.3g} s, {pct(r['err']['given'][q])} %)" for r in pareto.front(rows, "given", q)))
    L += ["", "For one free spherical bubble the ODE tiers are the answer in milliseconds (Keller–Miksis is the "
          "reference itself); the SPH earns its cost where the bubble does not stay spherical or alone: pairs, "
          "walls, jets (`benchmarks/bubble_pair.txt`)."]
    return L + [""]


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    for ax, q in zip(axes, ("t_min", "R_min", "p_gas")):
        for r in (r for r in rows if np.isfinite(r["err"]["given"][q])):
            ax.loglog(*pareto.point(r, "given", q), "o" if r["model"].startswith("SPH") else "s", label=r["model"])
        pareto.draw_front(ax, rows, "given", q, f"|{QUANTITIES[q]} error|")
    pareto.save(fig, axes, "% against Keller-Miksis of the bubble as given, c = 1480 m/s", path, 0.8)
