"""Does the far-field sphere reflect the collapse pulse? (issue 12; solver/farfield.py)

    NUMBA_NUM_THREADS=1 python benchmarks/bubble_reflection.py run [--only sphere-4]
    python benchmarks/bubble_reflection.py report > benchmarks/bubble_reflection.txt

benchmarks/bubble_single.py's ``sphere-4-mg-sw0.005`` scene (the library bubble, Mie-Grueneisen
water at 1480 m/s, dx 1 mm, the switched viscosity, the z = 0 plane a mirror) with the far-field
sphere at 4 R_max and at 8 R_max, the gauge at 2 R_max sampled every microsecond; and at 4 R_max
with shorter fit windows of the boundary's volume derivatives (farfield.BOUNDARY_WINDOW).

Where a pulse of the collapse meets the boundary, a reflection reaches the gauge after the direct
pulse by the extra path over c: 2 (R_d - r_g) / c inbound (40.5 us at 4 R_max), 2 R_d / c once it
has passed through the centre (81 us); at 8 R_max 122 and 162 us, after that window. So
the 8 R_max run is the reference of the 4 R_max ones there: their difference in the window from
the direct peak + 2 (R_d - r_g) / c - 15 us to + 2 R_d / c + 25 us, over the direct pulse's
amplitude (its peak over p_inf), is the reflection. Each run's own cycle (t(R_max), R_max, the
collapse, R_min) against the 8 R_max run shows what the window costs the far field.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import bubble_single
import provenance
from solver import farfield

HERE = Path(__file__).parent
OUT = HERE / "data" / "bubble_reflection"
BASE = "sphere-4-mg-sw0.005"
C = 1480.0  # m/s, the water's sound speed
RUNS = {  # label -> (far-field radius in R_max, boundary window in s)
    "sphere-4": (4, 1.0e-4),
    "sphere-8": (8, 1.0e-4),
    "sphere-4-w40us": (4, 4.0e-5),
    "sphere-4-w20us": (4, 2.0e-5),
}
REFERENCE = "sphere-8"
EXTRA = {"output.gauge_dt": 1.0e-6}
PULSE = (40e-6, 100e-6)  # s before and after the direct peak: the collapse pulse's impulse window


def run(label: str) -> dict:
    distance, window = RUNS[label]
    farfield.BOUNDARY_WINDOW = window  # read at each step by farfield.Boundary
    spec = bubble_single.runs()[BASE] | {"distance": distance}
    res = bubble_single.run(label, spec, EXTRA)
    return res | {"boundary_window": window}


def direct_peak(t: np.ndarray, p: np.ndarray, t_max: float) -> tuple[float, float]:
    """(time, value) of the gauge's largest pressure after t(R_max): the collapse pulse."""
    after = np.flatnonzero(t > t_max)
    k = after[np.nanargmax(p[after])]
    return float(t[k]), float(p[k])


def pulse_impulse(t: np.ndarray, p: np.ndarray, tp: float, p_inf: float) -> float:
    """The collapse pulse's impulse at the gauge, the integral of p - p_inf from 40 us before its
    peak to 100 us after (the 4 R_max reflection inside, the 8 R_max one at 162 us outside), in
    Pa s."""
    inside = (t >= tp - PULSE[0]) & (t <= tp + PULSE[1])
    return float(np.trapezoid(p[inside] - p_inf, t[inside]))


def report() -> None:
    metas = {k: json.loads((OUT / f"{k}.json").read_text()) for k in RUNS if (OUT / f"{k}.json").exists()}
    series = {k: np.load(OUT / f"{k}.npz") for k in metas}
    print(provenance.line())
    ref = metas[REFERENCE]
    p_inf = ref["refs"]["physical"]["p_inf"]
    t_ref, p_ref = series[REFERENCE]["tg"], series[REFERENCE]["pg"]
    tp_ref, peak_ref = direct_peak(t_ref, p_ref, ref["sph"]["t_max"])
    impulse_ref = pulse_impulse(t_ref, p_ref, tp_ref, p_inf)
    print(f"gauge at {bubble_single.GAUGE_R * 1e3:.0f} mm; p_inf {p_inf / 1e6:.4f} MPa; the reference {REFERENCE}: "
          f"direct peak {peak_ref / 1e6:.3f} MPa at {tp_ref * 1e3:.4f} ms (amplitude {(peak_ref - p_inf) / 1e6:.3f} MPa)")
    print(f"{'run':>16} {'commit':>12} {'R_d mm':>6} {'window':>7} {'steps':>6} {'wall s':>6} | cycle against {REFERENCE} (%): "
          f"{'t(R_max)':>8} {'R_max':>6} {'collapse':>8} {'R_min':>6} | direct peak {'MPa':>6} {'at ms':>7} | "
          f"reflection window (ms)   max |p - p_ref| MPa, over amplitude, at ms | pulse impulse")
    for k, m in metas.items():
        distance, window = RUNS[k]
        r_d = distance * bubble_single.R_MAX
        t, p = series[k]["tg"], series[k]["pg"]
        tp, peak = direct_peak(t, p, m["sph"]["t_max"])
        cyc = " ".join(f"{100 * (m['sph'][q] / ref['sph'][q] - 1):+{w}.2f}"
                       for q, w in (("t_max", 8), ("R_max", 6), ("t_min", 8), ("R_min", 6)))
        line = (f"{k:>16} {m['ran']['commit']:>12} {r_d * 1e3:6.0f} {window * 1e6:5.0f}us {m['steps']:6d} {m['wall']:6.0f} | "
                f"{'':>31}{cyc} | {'':>11}{peak / 1e6:6.3f} {tp * 1e3:7.4f} | ")
        impulse = pulse_impulse(t, p, tp, p_inf)
        if k == REFERENCE:
            print(line + f"(the reference){'':>58} | {impulse:.2f} Pa s")
            continue
        lo, hi = tp + 2.0 * (r_d - bubble_single.GAUGE_R) / C - 15e-6, tp + 2.0 * r_d / C + 25e-6
        # the reference aligned on its own direct peak, so that the cycle's shift is not counted
        shifted = np.interp(t - tp + tp_ref, t_ref, p_ref)
        inside = (t >= lo) & (t <= hi)
        diff = p[inside] - shifted[inside]
        j = int(np.argmax(np.abs(diff)))
        print(line + f"{lo * 1e3:.4f} .. {hi * 1e3:.4f}   {diff[j] / 1e6:+.3f} MPa, {diff[j] / (peak_ref - p_inf):+6.1%}, "
              f"at {t[inside][j] * 1e3:.4f} | {100 * (impulse / impulse_ref - 1):+.1f} %")
    for k, m in metas.items():
        print("\n".join(bubble_single.block(m)))
    figure(metas, series)


def figure(metas: dict, series: dict) -> None:
    """benchmarks/bubble_reflection.png: the gauge records around the collapse pulse, with the
    arrival times of a reflection from the 4 R_max sphere after that run's direct peak."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tp, _ = direct_peak(series["sphere-4"]["tg"], series["sphere-4"]["pg"], metas["sphere-4"]["sph"]["t_max"])
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k in metas:
        ax.plot(series[k]["tg"] * 1e3, series[k]["pg"] / 1e6, label=f"{k} (R_d {RUNS[k][0]} R_max, window "
                f"{RUNS[k][1] * 1e6:.0f} us)")
    r_d = RUNS["sphere-4"][0] * bubble_single.R_MAX
    for path in (2.0 * (r_d - bubble_single.GAUGE_R), 2.0 * r_d):
        ax.axvline((tp + path / C) * 1e3, color="k", ls=":", lw=0.8)
    ax.set_xlim((tp - 2e-4) * 1e3, (tp + 2.5e-4) * 1e3)
    ax.set_xlabel("t (ms)")
    ax.set_ylabel(f"p at r = {bubble_single.GAUGE_R * 1e3:.0f} mm (MPa)")
    ax.set_title("collapse pulse at 2 R_max; dotted: a reflection from the 4 R_max sphere, inbound and through the centre")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(HERE / "bubble_reflection.png", dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("run", "report"))
    ap.add_argument("--only", default=None, help="comma-separated labels of RUNS")
    args = ap.parse_args()
    if args.what == "report":
        report()
        return
    for label in args.only.split(",") if args.only else RUNS:
        res = run(label)
        print("\n".join(bubble_single.block(res)), flush=True)
        bubble_single.save(res, OUT)


if __name__ == "__main__":
    main()
