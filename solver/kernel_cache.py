"""Where Numba caches the compiled kernels: a folder keyed by the source of the code they compile.

Numba checks a cached kernel only against its own file's time stamp, so a kernel keeps the code
it inlined from another module (an EOS, a constant from ``cases``) after that module changed;
after an upgrade or an edit, a run could use stale kernels. Keying the folder by a hash of every
``.py`` file under ``solver/`` and ``cases/`` gives changed code a new, empty folder. The base is
``NUMBA_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/axisph`` (``~/.cache/axisph``), which works
for a non-editable install too (docs/design.md, Conventions); keyed folders unused for PRUNE_DAYS
are removed. Imported first by ``solver``, before any kernel is decorated: Numba reads
``config.CACHE_DIR`` when a kernel is decorated.
"""

import hashlib
import os
import re
import shutil
import time
from pathlib import Path

import numba

ROOT = Path(__file__).resolve().parent.parent
SOURCES = ("solver", "cases")
PRUNE_DAYS = 30  # a keyed folder no process has used for this long is removed (a few MiB each)
KEYED = re.compile(r"kernels-[0-9a-f]{16}")


def source_key(root: Path = ROOT) -> str:
    """A 16-hex-digit hash of the relative path and text of every ``.py`` file under the sources."""
    digest = hashlib.sha256()
    for package in SOURCES:
        for path in sorted((root / package).rglob("*.py")):
            digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def base_folder() -> Path:
    """``NUMBA_CACHE_DIR`` if the user set it, else the user's cache folder."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "axisph"


def use_keyed_folder() -> Path | None:
    """Point Numba's cache at ``base_folder()/kernels-<source_key()>``; None (Numba's own choice
    left) when that folder cannot be made, e.g. a read-only home."""
    folder = base_folder() / f"kernels-{source_key()}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        os.utime(folder)  # used now: its time stamp is what prune() reads
    except OSError:
        return None
    numba.config.CACHE_DIR = str(folder)
    prune(folder.parent, folder)
    return folder


def prune(base: Path, current: Path, days: float = PRUNE_DAYS) -> list[Path]:
    """Remove the keyed folders under ``base`` other than ``current`` that no process has used
    for ``days`` (their time stamp, set at each use): the sources they were compiled from are
    gone or idle, and each holds a few MiB. Returns what it removed; what it cannot remove stays."""
    cutoff = time.time() - days * 86400.0
    gone = []
    for path in base.iterdir():
        try:
            if path != current and KEYED.fullmatch(path.name) and path.is_dir() and path.stat().st_mtime < cutoff:
                shutil.rmtree(path)
                gone.append(path)
        except OSError:
            continue
    return gone


FOLDER = use_keyed_folder()
