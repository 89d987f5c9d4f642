"""The kernel cache is keyed by the source (solver/kernel_cache.py): a kernel never runs code that
its sources no longer hold."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from solver import kernel_cache

ROOT = Path(__file__).resolve().parents[2]

# motion.refresh_eos inlines eos.pressure; Numba's own check looks only at motion.py's stamp.
PRESSURE_OF_ONE_GAS_PARTICLE = """
import numpy as np
import solver
from solver import eos, motion
par = np.zeros((1, eos.NPAR)); par[0, :3] = (1.0, 1.0e5, 1.4)
p = np.zeros(1)
motion.refresh_eos(np.ones(1), np.zeros(1), np.zeros(1, np.int64), np.array([eos.POLYTROPIC]),
                   par, p, np.zeros(1), np.zeros(1, np.int64), False)
print(solver.kernel_cache.FOLDER, p[0])
"""


def _copy_sources(to: Path) -> Path:
    for package in kernel_cache.SOURCES:
        shutil.copytree(ROOT / package, to / package, ignore=shutil.ignore_patterns("__pycache__"))
    return to


def _run(tree: Path, env: dict) -> tuple[str, float]:
    out = subprocess.run([sys.executable, "-c", PRESSURE_OF_ONE_GAS_PARTICLE], cwd=tree, check=True,
                         capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(tree), **env})
    folder, p = out.stdout.split()
    return folder, float(p)


def test_the_key_follows_every_source_file(tmp_path):
    tree = _copy_sources(tmp_path)
    key = kernel_cache.source_key(tree)
    assert key == kernel_cache.source_key(ROOT)
    schema = tree / "cases" / "schema.py"
    schema.write_text(schema.read_text() + "\n")
    assert kernel_cache.source_key(tree) != key


def test_an_edit_in_a_callee_module_is_compiled_not_loaded_stale(tmp_path):
    """An edited eos.pressure reaches motion.refresh_eos on the next run, although motion.py is
    unchanged and its kernel was cached; the folder sits under NUMBA_CACHE_DIR."""
    tree = _copy_sources(tmp_path / "tree")
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    folder, p = _run(tree, env)
    assert Path(folder).parent == tmp_path / "cache" and any(Path(folder).rglob("*.nbi"))
    assert p == 1.0e5
    eos = tree / "solver" / "eos.py"
    text = eos.read_text()
    law_follows = "        return max(p, par[CAVITATION])\n    return p\n"
    assert text.count(law_follows) == 1
    eos.write_text(text.replace(law_follows, "        return max(p, par[CAVITATION])\n    return 2.0 * p\n"))
    folder_after, p_after = _run(tree, env)
    assert p_after == 2.0e5 and folder_after != folder


def test_without_numba_cache_dir_the_users_cache_folder(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", "import solver; print(solver.kernel_cache.FOLDER)"],
                         check=True, capture_output=True, text=True,
                         env={**env, "XDG_CACHE_HOME": str(tmp_path), "PYTHONPATH": str(ROOT)})
    assert Path(out.stdout.strip()) == tmp_path / "axisph" / f"kernels-{kernel_cache.source_key()}"


def test_keyed_folders_unused_for_a_month_are_pruned_and_nothing_else(tmp_path):
    """Old sources' folders go once unused for PRUNE_DAYS; the current one, recent ones and folders
    that are not keyed kernel folders (a user's NUMBA_CACHE_DIR may hold other things) stay."""
    month = kernel_cache.PRUNE_DAYS * 86400.0
    folders = {name: tmp_path / name for name in ("kernels-" + "a" * 16, "kernels-" + "b" * 16,
                                                  "kernels-" + "c" * 16, "other", "kernels-old")}
    for path in folders.values():
        (path / "x.nbi").parent.mkdir()
        (path / "x.nbi").write_bytes(b"")
        os.utime(path, (0.0, 0.0))  # unused since 1970
    current, recent = folders["kernels-" + "a" * 16], folders["kernels-" + "b" * 16]
    now = time.time()
    os.utime(recent, (now - 0.5 * month, now - 0.5 * month))
    gone = kernel_cache.prune(tmp_path, current)
    assert gone == [folders["kernels-" + "c" * 16]]
    assert all(p.exists() for p in (current, recent, folders["other"], folders["kernels-old"]))
