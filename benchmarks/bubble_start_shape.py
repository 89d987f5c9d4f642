"""How much the lattice cells the gas starts in move the single-bubble cycle (docs/method.md §1).

    NUMBA_NUM_THREADS=1 python benchmarks/bubble_start_shape.py run [--only tait:0.00103,mg:0.0008]
    python benchmarks/bubble_start_shape.py report > benchmarks/bubble_start_shape.txt

The scenes of benchmarks/bubble_single.py's ``sphere-4-tait-sw0.005`` and ``sphere-4-mg-sw0.005``
rows (the library bubble in a far-field sphere of 4 R_max, the library's viscosity, the z = 0
plane a mirror; Tait or Mie-Grueneisen water) at spacings within 5 % of their two coarsest rungs,
R0/3.06 and R0/3.83: so close that the resolution barely changes, while the cells the gas starts
in (solver.build.GasCells) do. Errors against Keller-Miksis of each run's own initial state in
physical water, and in brackets at the run's own sound speed. The range over a group is the
start-shape uncertainty that the SPH bubble bands of solver/ladders.py carry. A spacing may hold
several runs, one per rule the gas's cells followed when it ran (each run records its cells):
bubble_single.txt's own rows at 1 mm and 0.8 mm, and those kept in
benchmarks/data/bubble_start_shape/. ``run`` runs the members whose cells under the current rule
no run of theirs started in.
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
LABELS = {"tait": "sphere-4-tait-sw0.005", "mg": "sphere-4-mg-sw0.005"}
GROUPS = {"tait": {3.06: (0.95e-3, 0.97e-3, 1.0e-3, 1.03e-3, 1.05e-3), 3.83: (0.78e-3, 0.79e-3, 0.8e-3, 0.82e-3)},
          "mg": {3.06: (1.0e-3,), 3.83: (0.8e-3,)}}
OWN_ROWS = {1.0e-3: "", 0.8e-3: "-0.8mm"}  # bubble_single.py's rows at these spacings: its label + this
QUANTITIES = (("t_max", "t(R_max)"), ("R_max", "R_max"), ("t_min", "collapse"), ("R_min", "R_min"),
              ("p_gas_mean", "mean gas peak"), ("p_gauge_mean", "gauge 20 us peak"))


def name(dx: float) -> str:
    return f"{dx * 1e3:g}mm"


def runs_at(water: str, dx: float) -> list[dict]:
    """Every saved run of the scene at dx (their metadata, with the gas's cells they started in)."""
    own = [bubble_single.OUT / f"{LABELS[water]}{OWN_ROWS[dx]}.json"] if dx in OWN_ROWS else []
    kept = sorted(OUT.glob(f"{water}-{name(dx)}-*.json"))
    return [json.loads(p.read_text()) for p in own + kept]


def cells_now(water: str, dx: float) -> list[int]:
    """The gas's cells per lattice row (from the mirror plane up) under the current rule."""
    case = cases.load("bubble-single", bubble_single.overrides(bubble_single.runs()[LABELS[water]] | {"dx": dx}))
    return [int(n) for n in GasCells(case, case.bubbles[0], dx).n if n > 0]


def report() -> None:
    r0 = cases.load("bubble-single").bubbles[0].radius
    print("Errors in % against Keller-Miksis of each run's own initial state at c = 1480 m/s (at the run's own "
          "c in brackets); rows: cells of the gas per lattice row from the mirror plane up (as the run started), "
          "its volume over the sphere's; '*': the cells the current rule starts at that spacing")
    for water, groups in GROUPS.items():
        print(f"\n{LABELS[water]}")
        print(f"{'dx':>8} {'R0/dx':>6} {'rows':>15} {'V/V0':>6} " + " ".join(f"{q:>17}" for _, q in QUANTITIES)
              + "  wall s  status")
        for level, spacings in groups.items():
            errors = {q: [] for q, _ in QUANTITIES}
            for dx in spacings:
                now = cells_now(water, dx)
                for m in runs_at(water, dx):
                    cells = []
                    for q, _ in QUANTITIES:
                        phys = 100.0 * (m["sph"][q] / m["refs"]["physical"][q] - 1.0)
                        own = 100.0 * (m["sph"][q] / m["refs"]["model"][q] - 1.0)
                        errors[q].append(phys)
                        cells.append(f"{phys:+7.1f} ({own:+6.1f})")
                    mark = "*" if m["gas_rows"] == now else " "
                    print(f"{dx * 1e3:6.3g}mm {r0 / dx:6.2f} {str(m['gas_rows']):>14}{mark} {m['volume_ratio']:6.3f} "
                          + " ".join(cells) + f"  {m['wall']:6.0f}  {m['status'][:40]}")
            print(f"  R0/dx ~ {level}: range " + ", ".join(f"{q} {min(v):+.1f} .. {max(v):+.1f}" for q, v in errors.items()))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("run", "report"))
    ap.add_argument("--only", default=None, help="comma-separated WATER:SPACING (m), e.g. tait:0.001")
    args = ap.parse_args()
    if args.what == "report":
        report()
        return
    every = [(w, dx) for w, groups in GROUPS.items() for group in groups.values() for dx in group
             if cells_now(w, dx) not in [m["gas_rows"] for m in runs_at(w, dx)]]
    todo = [(w, float(dx)) for w, dx in (x.split(":") for x in args.only.split(","))] if args.only else every
    for water, dx in todo:
        label = f"{water}-{name(dx)}-{'.'.join(map(str, cells_now(water, dx)))}"
        res = bubble_single.run(label, bubble_single.runs()[LABELS[water]] | {"dx": dx}, {})
        print("\n".join(bubble_single.block(res)), flush=True)
        bubble_single.save(res, OUT)


if __name__ == "__main__":
    main()
