"""First-run time of the README demo with an empty Numba cache, and where the compilation goes.

    python benchmarks/cold_start.py [--baseline REV] [--reps N] [--opt 3,2,1,0]

With ``--opt 3,2,1,0`` the same cold/warm pairs at each of Numba's LLVM optimisation levels
(NUMBA_OPT), alternating, to see how much of the compilation is LLVM's.

The demo is ``axisph run shock-tnt-8.3kg --set resolution.particles_per_radius=5 --set
domain.size=auto`` (README "Two commands"). Each repetition runs it twice in fresh processes
with ``NUMBA_CACHE_DIR`` set to a new empty folder: cold (every kernel compiled and written to
the cache), then warm (every kernel loaded from it); compilation ~ cold - warm. With
``--baseline REV`` the same pair also runs in a ``git worktree`` of REV, the two trees
alternating (their order swapped every repetition), so that both see the same load on a shared
machine.

Then, in this process, the demo once more with an empty cache and a listener on Numba's compile
events: per compiled function the compile time (its own, less that of the functions it compiles
inside) and its signatures; the functions loaded from the cache take no compile event.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
ROOT = HERE.parent
DEMO = ["run", "shock-tnt-8.3kg", "--quiet", "--overwrite", "--set", "resolution.particles_per_radius=5",
        "--set", "domain.size=auto"]


def demo(tree: Path, cache: Path, extra: dict) -> float:
    """Wall time of one demo run in a fresh process of ``tree`` with ``cache`` as Numba's cache and
    the ``extra`` environment."""
    with tempfile.TemporaryDirectory() as out:
        env = {**os.environ, "PYTHONPATH": str(tree), "NUMBA_CACHE_DIR": str(cache), **extra}
        cmd = [sys.executable, "-c", "import sys; from service.cli import main; sys.exit(main(sys.argv[1:]))",
               *DEMO, "--out", out]
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, cwd=tree, check=True, capture_output=True)
        return time.perf_counter() - t0


def compare(trees: dict[str, tuple[Path, dict]], reps: int) -> None:
    rows: dict[str, list[tuple[float, float]]] = {k: [] for k in trees}
    labels = list(trees)
    for rep in range(reps):
        for label in (labels if rep % 2 == 0 else labels[::-1]):
            with tempfile.TemporaryDirectory() as cache:
                cold = demo(trees[label][0], Path(cache), trees[label][1])
                warm = demo(trees[label][0], Path(cache), trees[label][1])
            rows[label].append((cold, warm))
            print(f"  rep {rep} {label:8s} cold {cold:6.1f} s  warm {warm:6.1f} s  compile ~ {cold - warm:6.1f} s",
                  flush=True)
    for label, r in rows.items():
        cold, warm = statistics.median(c for c, _ in r), statistics.median(w for _, w in r)
        print(f"  median {label:8s} cold {cold:6.1f} s  warm {warm:6.1f} s  compile ~ {cold - warm:6.1f} s")


def per_function() -> None:
    """The demo in this process with an empty cache, timing every compile event (module docstring).
    NUMBA_CACHE_DIR must be set before Numba is imported: this runs in a child process."""
    from numba.core import event

    own: dict[str, float] = {}
    stack: list[list] = []

    class Listener(event.Listener):
        def on_start(self, ev):
            stack.append([time.perf_counter(), 0.0])

        def on_end(self, ev):
            t0, inner = stack.pop()
            elapsed = time.perf_counter() - t0
            d = ev.data["dispatcher"]
            name = f"{d.py_func.__module__}.{d.py_func.__qualname__}"
            own[name] = own.get(name, 0.0) + elapsed - inner
            if stack:
                stack[-1][1] += elapsed

    from service.cli import main

    with tempfile.TemporaryDirectory() as out, event.install_listener("numba:compile", Listener()):
        t0 = time.perf_counter()
        main([*DEMO, "--out", out])
        wall = time.perf_counter() - t0
    from numba.core.registry import CPUDispatcher
    import gc

    sigs = {f"{o.py_func.__module__}.{o.py_func.__qualname__}": (len(o.signatures), o.targetoptions.get("parallel", False))
            for o in gc.get_objects() if isinstance(o, CPUDispatcher)}
    total = sum(own.values())
    print(f"  in-process demo {wall:.1f} s, of which compiling {total:.1f} s ({len(own)} functions compiled)")
    print(f"  {'function':45s} {'compile s':>9s} {'signatures':>10s} parallel")
    for name, s in sorted(own.items(), key=lambda kv: -kv[1]):
        n, par = sigs.get(name, (0, False))
        print(f"  {name:45s} {s:9.2f} {n:10d} {'yes' if par else ''}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", help="a commit to compare with, run side by side")
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--opt", help="comma-separated NUMBA_OPT levels to compare (this tree only), e.g. 3,2,1,0")
    ap.add_argument("--per-function", action="store_true", help=argparse.SUPPRESS)  # the child of the last part
    args = ap.parse_args(argv)
    if args.per_function:
        return per_function()
    import provenance

    print(f"README demo with an empty Numba cache; {provenance.line()}")
    trees = {"this": (ROOT, {})}
    if args.opt:
        trees = {f"opt {k}": (ROOT, {"NUMBA_OPT": k}) for k in args.opt.split(",")}
        return compare(trees, args.reps)
    if args.baseline:
        base = Path(tempfile.gettempdir()) / f"axisph-baseline-{args.baseline}"
        if not base.exists():
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base), args.baseline],
                           check=True, capture_output=True)
        trees = {"baseline": (base, {}), **trees}
    compare(trees, args.reps)
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_CACHE_DIR": cache}
        subprocess.run([sys.executable, __file__, "--per-function"], env=env, cwd=ROOT, check=True)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    sys.path.insert(0, str(ROOT))
    main()
