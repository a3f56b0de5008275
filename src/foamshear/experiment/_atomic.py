"""Write outputs under temporary names and rename them into place only when all of them are
ready."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

__all__ = ["atomic_outputs", "staged_directory"]


@contextlib.contextmanager
def atomic_outputs(finals: Sequence[Path | str]) -> Iterator[list[Path]]:
    """Yield temporary paths beside ``finals``; on success rename each onto its final name.

    The temporaries live in the final files' directories (so that :func:`os.replace` is atomic) and
    carry a leading dot and end in ``.part`` plus the final suffix (writers that
    pick a format by the suffix still see it).  If the block raises, every temporary is removed and
    no final path is touched.

    Parameters
    ----------
    finals : sequence of path-like
        The output paths (files or directories) the block writes.
    """
    paths = [Path(p) for p in finals]
    temps: list[Path] = []
    try:
        for final in paths:
            final.parent.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(
                prefix=f".{final.name}.", suffix=f".part{final.suffix}", dir=final.parent
            )
            os.close(fd)
            os.unlink(name)
            temps.append(Path(name))
        yield temps
        for tmp, final in zip(temps, paths, strict=True):
            if final.is_dir() and not final.is_symlink():
                shutil.rmtree(final)
            os.replace(tmp, final)
    finally:
        for tmp in temps:
            if tmp.is_dir():
                shutil.rmtree(tmp, ignore_errors=True)
            elif tmp.exists():
                tmp.unlink()


@contextlib.contextmanager
def staged_directory(directory: Path | str) -> Iterator[Path]:
    """Yield an empty hidden folder inside ``directory``; on success move every file written into it
    up into ``directory`` (each by an atomic rename), on failure delete it with its contents.

    Use it for a set of outputs whose writers choose their own file names (figures as PDF + PNG).
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".staged.", dir=out) as name:
        stage = Path(name)
        yield stage
        for f in sorted(stage.iterdir()):
            if (out / f.name).is_dir():
                shutil.rmtree(out / f.name)
            os.replace(f, out / f.name)
