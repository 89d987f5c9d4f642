"""What the scene-driven assembly leaves out of each library case, and what that saves per step
(issue 13 part 5, second half; the first half, the auto domain against the paper's, is
benchmarks/paper_domain.txt).

    python benchmarks/assembly_savings.py   # prints the report committed as assembly_savings.txt

For every library case the model is assembled by ``solver.build`` and stepped by
``solver.step.Stepper``, at a reduced resolution: COARSEN x the library spacing (the shock case at
10 / COARSEN particles per charge radius in its auto domain, ``domain.size = "auto"``, as the
validation ladder and throughput.py run it; the paper's domain is the first half's). The report
lists, from the built model and stepper (not from a fixed list), what the code switches by scene
and where, then times each switch that can be forced on without changing what the scene's answer
means: the model as assembled (A) against the same model with the switch forced on (B), both from
the same warmed state (WARM steps as assembled; a forced-on model of its own, the shock case
without its mirror plane, is warmed the same way from t = 0), REPS alternations of A and B (the
order swapped every other one; the machine is shared), each a fresh deep copy of its warmed model
with its own Stepper, one untimed step, then STEPS timed steps. The table gives the median s/step
of each and the median and quartiles of the alternations' B/A ratios. Where forcing a switch on
would change the scene (or the code has no such switch), the report says why instead of timing it.
"""

from __future__ import annotations

import copy
import math
import statistics
import sys
import time
from pathlib import Path

import cases
import solver
from solver import rates
from solver.step import SolverError, Stepper

sys.path.insert(0, str(Path(__file__).parent))
import provenance  # noqa: E402

HERE = Path(__file__).parent
WARM, REPS, STEPS = 2, 21, 8
COARSEN = 1.25
HEADER = ("| case | forced on | switched by | N as assembled | N forced on | as assembled s/step | forced on s/step "
          "| ratio | ratio quartiles |")


def reduced(name: str) -> dict:
    """Overrides that put a library case at this benchmark's resolution (module docstring)."""
    raw = cases.read(name)
    res = raw["resolution"]
    if "dx" in res:
        return {"resolution.dx": COARSEN * res["dx"]}
    return {"resolution.particles_per_radius": res["particles_per_radius"] / COARSEN, "domain.size": "auto"}


def left_out(model, st) -> list[str]:
    """What the code switched by this scene, read off the built model and its stepper."""
    case, dom, prm = model.case, model.info["domain"], st.params
    out = [f"water EOS {model.info['water_eos']} (build.materials: 'auto' is Mie-Grueneisen with a charge, "
           f"Tait without; the case says '{case.water.eos}')",
           "JWL products " + ("in" if case.charges else "left out (no charge; build.materials)")]
    out.append("bubble interface continuation (gradients.renormalise/rates.rates, Params.interface = bool(case.bubbles) "
               "in Stepper.__init__; vas.Params.same_phase): " + ("on" if prm.interface else "left out, and with it pass "
                                                          "1's same-phase L_s, pressure gradients and interface distances"))
    out.append("velocity gradient in pass 1 (gradients.renormalise grad_u or interface): "
               + ("computed" if prm.interface or prm.scheme == rates.RIEMANN else "left out"))
    if not math.isnan(model.z_mirror):
        out.append(f"mirror plane z = {model.z_mirror:g}: the half below it left out (domain.mirror_plane: one body, "
                   "no gravity)")
    else:
        why = (["gravity on"] if case.environment.gravity else []) + (
            [f"{len(case.charges) + len(case.bubbles)} bodies"] if len(case.charges) + len(case.bubbles) > 1 else [])
        if dom["shape"] == "sphere" or dom["size"] != "auto":
            why.append("not an auto box: only domain.mirror_z gives one")
        out.append(f"mirror plane: none ({', '.join(why)}; domain.mirror_plane, and the schema forbids mirror_z "
                   "with gravity)")
    out.append(f"walls {dom['walls']} with their Adami state (ghosts.wall_state in Stepper.stage)" if dom["walls"]
               else "walls and ghosts.wall_state left out (sphere: domain.extents gives no walls)")
    out.append(f"sponge {dom['sponge']:.3g} m (sponge.Layers in Stepper.step)" if dom["sponge"] > 0 and dom["walls"]
               else "sponge left out (sphere)")
    out.append("far-field layer (farfield.Boundary) " + ("in" if model.sphere else "left out (box domain)")
               + "; far-field volume records " + ("in" if st.records else "left out (Stepper.records)"))
    auto = case.time.integrator == "auto"
    out.append(f"integrator {st.integrator} (" + ("time.integrator = 'auto', Case.integrator: the predictor-corrector "
                                                 "for a charge, RK4 for bubbles or a remap)" if auto else "the case's)"))
    out.append(f"gravity {'on' if model.gravity else 'off'} (build: environment.gravity, the case's choice)")
    out.append(f"case file, not the assembly: shifting {'on' if case.numerics.shifting else 'off'}, viscous heating "
               f"{'on' if prm.heating else 'off'}, VAS {'on' if case.numerics.vas.enabled else 'off'} "
               "(vas.adapt: every gas phase, products included, so no scene drops it)")
    return out


def variants(name: str, over: dict, model, integrator: str) -> tuple[list, list[str]]:
    """([(label, switched by, forced-on model, stepper hook)], [not measured: reason])."""
    case = model.case
    params = lambda **kw: lambda st: setattr(st, "params", st.params._replace(**kw))  # noqa: E731
    timed, skipped = [], []
    if case.charges:
        timed.append(("interface continuation", "assembly (no bubbles)", model, bubble_scene))
        r_max, z_min, z_max = model.box
        zm = model.z_mirror
        full = cases.load(name, {**over, "domain.size": "explicit", "domain.r_max": r_max, "domain.z_min": 2 * zm - z_max,
                                 "domain.z_max": z_max, "domain.walls": ["outer", "bottom", "top"],
                                 "domain.sponge": model.info["domain"]["sponge"]})
        timed.append(("both halves (no mirror plane)", "assembly (auto domain)", solver.build(full), None))
        if integrator != "rk4":
            by = "assembly (Case.integrator)" if case.time.integrator == "auto" else "case file"
            timed.append(("RK4", by, model, lambda st: setattr(st, "integrator", "rk4")))
        if not case.numerics.shifting:  # ``model`` is warmed by now: the copy starts from A's state
            shifted = copy.deepcopy(model)
            shifted.case = cases.load(name, {**over, "numerics.shifting": True})
            timed.append(("shifting", "case file", shifted, None))
        skipped += ["far-field sponge target: needs a pressure-release sponge and a gas volume history meant for "
                    "bubbles; it would change the shock scene's boundary, not add to it",
                    "gravity: a physics change (hydrostatic water, no mirror plane), the case's choice"]
    else:
        timed.append(("viscous heating", "case file", model, params(heating=True)))
        skipped += ["walls / sponge: a sphere domain has none; its far-field layer is the boundary (a sponged box "
                    "is another scene: there t(R_max) came 18.4 % early against 5.0 % in the sphere, "
                    "benchmarks/bubble_single.txt)",
                    "mirror plane: the case has gravity on" + (" and two bubbles" if len(case.bubbles) > 1 else "")
                    + "; forcing it on would drop buoyancy (a different scene)",
                    "Mie-Grueneisen water: the physical c, a ~2.6 x smaller step and another answer "
                    "(docs/method.md §8), a modelling choice, not a switch"]
    return timed, skipped


def bubble_scene(st) -> None:
    """The Stepper's switches of a bubble scene (Params.interface, vas.Params.same_phase) forced on."""
    st.params = st.params._replace(interface=True)
    st.vas = st.vas._replace(same_phase=True)


def per_step(model, hook) -> float:
    """s/step of STEPS steps on a fresh copy of ``model`` after one untimed step."""
    m = copy.deepcopy(model)
    st = Stepper(m)
    if hook:
        hook(st)
    st.step(1.0)
    t0 = time.perf_counter()
    for _ in range(STEPS):
        st.step(1.0)
    return (time.perf_counter() - t0) / STEPS


def warmed(model, hook=None):
    st = Stepper(model)
    if hook:
        hook(st)
    for _ in range(WARM):
        st.step(1.0)
    return model


def compare(a, b, hook) -> tuple[float, float, list[float]]:
    """Median s/step of a (as assembled) and b (forced on); the quartiles of the B/A ratios."""
    ta, tb = [], []
    for k in range(REPS):
        if k % 2:
            tb.append(per_step(b, hook))
            ta.append(per_step(a, None))
        else:
            ta.append(per_step(a, None))
            tb.append(per_step(b, hook))
    return statistics.median(ta), statistics.median(tb), statistics.quantiles([y / x for x, y in zip(ta, tb)], n=4)


def main() -> None:
    import numba

    print(provenance.line())
    print(f"threads {numba.get_num_threads()}; {WARM} warm steps as assembled, then {REPS} alternations of "
          f"{STEPS} timed steps (after one untimed) per variant; every case at {COARSEN:g} x its library spacing, "
          "the shock case in its auto domain")
    rows = []
    for name in cases.library():
        over = reduced(name)
        model = solver.build(cases.load(name, over))
        st = Stepper(model)
        print(f"\n{name} ({', '.join(f'{k} = {v}' for k, v in over.items())}): {model.parts.n} fluid, "
              f"{model.wall_r.size} wall particles")
        for line in left_out(model, st):
            print(f"  * {line}")
        base = warmed(model)
        timed, skipped = variants(name, over, base, st.integrator)
        for label, by, forced, hook in timed:
            b = forced if forced.step else warmed(forced, hook)  # a model of its own starts from t = 0
            try:
                ta, tb, (q1, ratio, q3) = compare(base, b, hook)
            except SolverError as exc:
                print(f"  measured: {label} forced on: not measured, the forced run blew up ({exc})")
                continue
            rows.append(f"| {name} | {label} | {by} | {base.parts.n} | {b.parts.n} | {ta:.4f} | {tb:.4f} | {ratio:.2f} "
                        f"| {q1:.2f}–{q3:.2f} |")
            print(f"  measured: {label} forced on: {ta:.4f} -> {tb:.4f} s/step, ratio {ratio:.2f} "
                  f"(quartiles {q1:.2f}-{q3:.2f})", flush=True)
        for s in skipped:
            print(f"  not measured: {s}")
    print("\nper-step cost as assembled against the switch forced on (medians; ratio: median of the alternations' "
          "B/A, with its quartiles)\n")
    print(HEADER)
    print("|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


def markdown() -> list[str]:
    """docs/validation.md's section from the committed reports (benchmarks/validate.py): the auto
    domain's lines of paper_domain.txt, then this report's provenance and table."""
    paper = (HERE / "paper_domain.txt").read_text().splitlines()
    own = (HERE / "assembly_savings.txt").read_text().splitlines()
    keep = ("paper domain against auto domain", "the auto domain's cost")
    return ["## What the scene-driven assembly saves", "",
            "The auto domain against the paper's 10 m × 6 m domain, the library shock case at 10 per radius "
            "(`benchmarks/paper_domain.txt`):", "", *[f"* {ln}" for ln in paper if ln.startswith(keep)], "",
            "### Physics each library case leaves out", "",
            "`benchmarks/assembly_savings.txt` lists, per library case, what the code switches by scene (the "
            "bubble interface continuation only with bubbles, the mirror plane of the auto domain, walls, wall "
            "states and sponge only in a box, the far-field layer only in a sphere, the predictor–corrector for a "
            "charge and RK4 for bubbles) and times each switch that "
            "can be forced on without changing the scene: s/step of the model as assembled and with the switch "
            f"forced on, medians of alternating timings on the shared machine, at {COARSEN:g} × the library spacing "
            f"({own[0]}). Shifting and viscous heating are the case files' choices, not the assembly's; the "
            "report says why walls, sponge, a mirror plane and Mie–Grüneisen water are not forced on in the "
            "bubble cases.", "", *[ln for ln in own if ln.startswith("|")], ""]


if __name__ == "__main__":
    sys.path.insert(0, str(HERE.parent))
    main()
