"""How much the lattice ball the gas starts in moves the single-bubble cycle (docs/method.md §1).

    NUMBA_NUM_THREADS=1 python benchmarks/bubble_start_shape.py run [--only 0.00103,0.00105]
    python benchmarks/bubble_start_shape.py report > benchmarks/bubble_start_shape.txt

The scene of benchmarks/bubble_single.py's ``sphere-4-tait-sw0.005`` row (the library bubble in a
far-field sphere of 4 R_max, Tait water, the library's viscosity, the z = 0 plane a mirror) at
spacings within 5 % of its two coarsest rungs, R0/3.06 and R0/3.83: so close that the resolution
barely changes, while the lattice ball nearest the bubble's volume (solver.build.GasCells) does.
Errors against Keller-Miksis of each run's own initial state in physical water, and in brackets
at the run's own sound speed. The range over a group is the start-shape uncertainty that the SPH
bubble bands of solver/ladders.py carry. The 1 mm and 0.8 mm members are bubble_single.txt's own
rows (its data); the others are kept in benchmarks/data/bubble_start_shape/.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import bubble_single
import cases
from solver.build import GasCells

HERE = Path(__file__).parent
OUT = HERE / "data" / "bubble_start_shape"
LABEL = "sphere-4-tait-sw0.005"
GROUPS = {3.06: (0.95e-3, 0.97e-3, 1.0e-3, 1.03e-3, 1.05e-3), 3.83: (0.78e-3, 0.8e-3, 0.82e-3)}
OWN_ROWS = {1.0e-3: LABEL, 0.8e-3: LABEL + "-0.8mm"}  # bubble_single.py's rows at these spacings
QUANTITIES = (("t_max", "t(R_max)"), ("R_max", "R_max"), ("t_min", "collapse"), ("R_min", "R_min"),
              ("p_gas_mean", "mean gas peak"), ("p_gauge_mean", "gauge 20 us peak"))


def name(dx: float) -> str:
    return f"{dx * 1e3:g}mm"


def meta(dx: float) -> dict:
    path = (bubble_single.OUT / f"{OWN_ROWS[dx]}.json") if dx in OWN_ROWS else OUT / f"{name(dx)}.json"
    return json.loads(path.read_text())


def ball(dx: float) -> tuple[list[int], float]:
    """The gas's cells per lattice row (from the centre's row outwards) and their volume over the sphere's."""
    case = cases.load("bubble-single", bubble_single.overrides(bubble_single.runs()[LABEL]) | {"resolution.dx": dx})
    b = case.bubbles[0]
    cells = GasCells(case, b, dx)
    return [int(n) for n in cells.n if n > 0], cells.ratio


def report() -> None:
    r0 = cases.load("bubble-single").bubbles[0].radius
    print("Errors in % against Keller-Miksis of each run's own initial state at c = 1480 m/s (at the run's own "
          "c = 566 m/s in brackets); rows: cells of the gas per lattice row from the mirror plane up, its volume "
          "over the sphere's")
    print(f"{'dx':>8} {'R0/dx':>6} {'rows':>14} {'V/V0':>6} " + " ".join(f"{q:>17}" for _, q in QUANTITIES)
          + "  wall s  status")
    for level, spacings in GROUPS.items():
        errors = {q: [] for q, _ in QUANTITIES}
        for dx in spacings:
            m, (rows, ratio) = meta(dx), ball(dx)
            cells = []
            for q, _ in QUANTITIES:
                phys = 100.0 * (m["sph"][q] / m["refs"]["physical"][q] - 1.0)
                own = 100.0 * (m["sph"][q] / m["refs"]["model"][q] - 1.0)
                errors[q].append(phys)
                cells.append(f"{phys:+7.1f} ({own:+6.1f})")
            print(f"{dx * 1e3:6.3g}mm {r0 / dx:6.2f} {str(rows):>14} {ratio:6.3f} " + " ".join(cells)
                  + f"  {m['wall']:6.0f}  {m['status'][:40]}")
        print(f"  R0/dx ~ {level}: range " + ", ".join(f"{q} {min(v):+.1f} .. {max(v):+.1f}" for q, v in errors.items()))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("run", "report"))
    ap.add_argument("--only", default=None, help="comma-separated spacings in m")
    args = ap.parse_args()
    if args.what == "report":
        report()
        return
    every = [dx for group in GROUPS.values() for dx in group if dx not in OWN_ROWS]
    for dx in ([float(x) for x in args.only.split(",")] if args.only else every):
        res = bubble_single.run(name(dx), bubble_single.runs()[LABEL] | {"dx": dx}, {})
        print("\n".join(bubble_single.block(res)), flush=True)
        bubble_single.save(res, OUT)


if __name__ == "__main__":
    main()
