"""A library case run end to end by two trees at once: is a change in a run's wall time the code's
or the machine's?

    .venv/bin/python benchmarks/compare_whole_run.py BASE [--case bubble-single] > benchmarks/compare_whole_run.txt

BASE is checked out into a git worktree under the temporary directory; the working tree is the
other side. Both run ``axisph run CASE`` at the same time, each in its own process on one thread
with an empty kernel cache of its own (so each wall time includes the first run's compilation, as
a user's first run does), on a machine of at least two cores: whatever else loads the machine loads
both alike. The report gives each side's steps, the run's own wall time (the CLI's), the process's
elapsed and CPU time, and its gauge peaks.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import provenance
from compare_commits import base_tree

ROOT = Path(__file__).resolve().parent.parent
CLI = "import sys; from service.cli import main; sys.argv = ['axisph', 'run', sys.argv[1], '--out', sys.argv[2]]; main()"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("base")
    ap.add_argument("--case", default="bubble-single")
    a = ap.parse_args()
    sha, base = base_tree(a.base)
    print(provenance.line() + " (the parent; each run is one process on 1 thread, both at once)")
    print(f"axisph run {a.case}: base {sha} (worktree {base}) against the working tree, each with an empty kernel cache")
    work = Path(tempfile.mkdtemp())
    procs, t0 = {}, time.perf_counter()
    for k, tree in (("base", base), ("this", ROOT)):
        env = os.environ | {"PYTHONPATH": str(tree), "NUMBA_NUM_THREADS": "1", "NUMBA_CACHE_DIR": str(work / f"cache-{k}")}
        log = open(work / f"{k}.log", "w")
        procs[k] = (subprocess.Popen([sys.executable, "-c", CLI, a.case, str(work / f"out-{k}")], cwd=tree, env=env,
                                     stdout=log, stderr=subprocess.STDOUT), log)
    ended = {}
    while len(ended) < len(procs):  # the elapsed time of each at its own end
        pid, status, usage = os.wait4(-1, 0)
        k = next(k for k, (proc, _) in procs.items() if proc.pid == pid)
        ended[k] = (status, usage, time.perf_counter() - t0)
        procs[k][1].close()
    print(f"{'tree':<5} {'status':<11} {'steps':>6} {'run wall s':>10} {'elapsed s':>9} {'cpu s':>7}  gauge peaks (MPa at ms)")
    for k in procs:
        status, usage, elapsed = ended[k]
        text = (work / f"{k}.log").read_text().replace("\r", "\n")
        done = re.search(r": (\w+) at t = \S+ s, (\d+) steps, ([\d.]+) s wall", text)
        peaks = re.findall(r"^\s+(\S+)\s+\S+\s+\S+\s+([\d.]+)\s+([\d.]+)\s*$", text, re.M)
        if done is None:
            print(f"{k:<5} exit {os.waitstatus_to_exitcode(status)}; log {work / f'{k}.log'}")
            continue
        print(f"{k:<5} {done[1]:<11} {done[2]:>6} {float(done[3]):>10.1f} {elapsed:>9.1f} "
              f"{usage.ru_utime + usage.ru_stime:>7.1f}  " + ", ".join(f"{g} {p} at {t}" for g, p, t in peaks))


if __name__ == "__main__":
    main()
