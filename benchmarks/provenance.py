"""Where and on what a benchmark ran, for its committed output: the commit (``+dirty`` when the
code folders differ from it), the date, the machine, Numba's thread count and the machine's
1-minute load average (the machine is shared: a load above its cores makes wall times upper
bounds)."""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CODE = ("solver", "store", "service", "cases")


def record() -> dict:
    """{"commit", "date", "machine", "threads", "load"} of this process."""
    import numba

    def git(*args):
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True).stdout.strip()

    dirty = git("status", "--porcelain", "--untracked-files=no", "--", *CODE)
    return {"commit": git("rev-parse", "--short", "HEAD") + ("+dirty" if dirty else ""),
            "date": datetime.date.today().isoformat(), "machine": f"{platform.machine()} {os.cpu_count()} cores",
            "threads": numba.get_num_threads(), "load": round(os.getloadavg()[0], 2)}


def line() -> str:
    """The record as one line of a benchmark's output."""
    r = record()
    return f"commit {r['commit']}, {r['date']}, {r['machine']}, {r['threads']} threads, load {r['load']}"
