"""numba's ``njit`` for mi20's compiled modules, with one cache folder named after a digest of
all their sources: numba checks a cached function against its own file only
(``docs/notes/simulation.md``, "The compiled kernels' cache")."""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import numba

#: The subpackages whose modules may hold compiled functions (each imports ``njit`` from here).
COMPILED_IN = ("collision", "estimator")


def compiled_sources(here: Path) -> list[Path]:
    """Every module under ``here`` (the ``mi20`` package's folder) that compiles with
    ``njit``, in a fixed order: the sources the cache's digest follows."""
    return [path for folder in COMPILED_IN for path in sorted((here / folder).glob("*.py"))
            if "from mi20.jit import njit" in path.read_text(encoding="utf-8")]


def _cache_dir() -> Path | None:
    """The cache folder for these sources, beside the package if it can be written, else in
    the user's cache; None if neither can."""
    here = Path(__file__).parent
    digest = hashlib.sha256()
    for path in compiled_sources(here):
        digest.update(path.relative_to(here).as_posix().encode())
        digest.update(path.read_bytes())
    tag = f"numba-{digest.hexdigest()[:16]}"
    home = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    for base in (here / "__pycache__", home / "mi20"):
        folder = base / tag
        try:
            folder.mkdir(parents=True, exist_ok=True)
            probe = folder / f".probe-{os.getpid()}"
            probe.write_bytes(b"")
            probe.unlink()
        except OSError:
            continue
        return folder
    return None


CACHE_DIR = _cache_dir()
if CACHE_DIR is not None:
    numba.config.CACHE_DIR = str(CACHE_DIR)

#: ``numba.njit``, cached when a cache folder could be had.
njit = functools.partial(numba.njit, cache=CACHE_DIR is not None)
