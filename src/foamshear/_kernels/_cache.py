"""Numba's on-disk cache, in a directory named by the kernels' sources.

Numba decides that a cached function is stale from the time stamp of *its own* source file
only.  A kernel compiles the functions it calls into itself, so after an edit of
``potentials.pair_spring`` the cached ``_kernels.integrate.advance_gear5`` still runs the old
pair law, silently, until ``integrate.py`` itself changes.

So the cache lives in a subdirectory ``foamshear-<digest>`` of the usual place, the digest being
a SHA-256 of every package file that holds numba code (`NUMBA_SOURCES`; a test checks the list
is complete).  Any change to a kernel source gives a fresh, self-consistent cache; an unchanged
tree reuses its cache.  The usual place (`cache_base`) is ``$NUMBA_CACHE_DIR`` when set (the
sweep's workers), else ``.numba_cache`` of the source checkout the package runs from (the folder
of ``pyproject.toml``, which the Makefile and the tests also name, so a command started directly
finds what ``make`` compiled), else the package's ``_kernels/__pycache__`` when writable, else
``$XDG_CACHE_HOME/foamshear`` (``~/.cache/foamshear``).

`configure` runs when this module is imported, which ``foamshear._kernels`` does before any
kernel is decorated: numba picks a function's cache directory when the function is decorated.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ["NUMBA_SOURCES", "cache_base", "cache_dir", "configure", "sources_digest"]

_ROOT = Path(__file__).resolve().parents[1]

#: Package files (relative to the package) that define or configure numba functions.
NUMBA_SOURCES: tuple[str, ...] = (
    "_kernels/__init__.py",
    "_kernels/_cache.py",
    "_kernels/_flags.py",
    "_kernels/blocked.py",
    "_kernels/fire.py",
    "_kernels/forces.py",
    "_kernels/integrate.py",
    "_kernels/neighbors.py",
    "_kernels/potentials.py",
    "_kernels/quasistatic.py",
    "_kernels/sampling.py",
    "_kernels/structs.py",
)


def sources_digest() -> str:
    """First 16 hex digits of the SHA-256 of `NUMBA_SOURCES` (names and contents)."""
    h = hashlib.sha256()
    for name in NUMBA_SOURCES:
        h.update(name.encode())
        h.update((_ROOT / name).read_bytes())
    return h.hexdigest()[:16]


def _writable(path: Path) -> bool:
    return os.access(path if path.exists() else path.parent, os.W_OK)


def cache_base() -> Path:
    """The folder that holds the cache directories (the order is in the module docstring)."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return Path(env)
    checkout = _ROOT.parent.parent
    if _ROOT.parent.name == "src" and (checkout / "pyproject.toml").is_file():
        if _writable(checkout / ".numba_cache"):
            return checkout / ".numba_cache"
    in_tree = _ROOT / "_kernels" / "__pycache__"
    if _writable(in_tree):
        return in_tree
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(xdg) / "foamshear"


def cache_dir(base: str | os.PathLike[str] | None = None) -> Path:
    """Cache directory of this source tree under ``base`` (default: `cache_base`)."""
    return Path(base if base is not None else cache_base()) / f"foamshear-{sources_digest()}"


def configure() -> Path:
    """Point numba's cache at `cache_dir` (for functions decorated from now on)."""
    path = cache_dir()
    numba.config.CACHE_DIR = str(path)  # type: ignore[attr-defined]  # set by numba at run time
    return path


configure()
