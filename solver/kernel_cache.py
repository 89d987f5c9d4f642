"""Where Numba caches the compiled kernels: a folder keyed by the source of the code they compile.

Numba checks a cached kernel only against its own file's time stamp, so a kernel keeps the code
it inlined from another module (an EOS, a constant from ``cases``) after that module changed;
after an upgrade or an edit, a run could use stale kernels. Keying the folder by a hash of every
``.py`` file under ``solver/`` and ``cases/`` gives changed code a new, empty folder. The base is
``NUMBA_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/axisph`` (``~/.cache/axisph``), which works
for a non-editable install too (docs/design.md, Conventions). Imported first by ``solver``,
before any kernel is decorated: Numba reads ``config.CACHE_DIR`` when a kernel is decorated.
"""

import hashlib
import os
from pathlib import Path

import numba

ROOT = Path(__file__).resolve().parent.parent
SOURCES = ("solver", "cases")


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
    except OSError:
        return None
    numba.config.CACHE_DIR = str(folder)
    return folder


FOLDER = use_keyed_folder()
