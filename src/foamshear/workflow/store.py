"""A store of sweep records: one directory per state point, named by a hash of its parameters.

Layout (signac's workspace is the model)::

    STORE/
      store.json                    format marker
      packings/<packing key>/       packing.gsd, params.json, MANIFEST.json
      records/<state key>/          run.nc, analysis.json, params.json, provenance.json,
                                    MANIFEST.json
      records/<state key>/          error.json, params.json            (a failed point)
      tmp/                          records being written (same file system, for the rename)

Guarantees

* **Atomic records.**  A record is written into a fresh directory under ``tmp/``; every file is
  fsynced, ``MANIFEST.json`` (the SHA-256 and size of every file) is written *last*, the
  directory is fsynced and renamed into place.  A record is therefore complete or absent, also
  when the process is killed mid-write (what is left in ``tmp/`` is cleared by `Store.clean_tmp`).
* **Verified records.**  A record is *complete* only if its manifest reads and every file in it
  has its recorded checksum; anything else is *corrupt* and is recomputed by a sweep.
* **Failed points** hold ``error.json`` (and ``params.json``) but no manifest: they are reported,
  never mistaken for results, and recomputed on the next run.
* **Plain formats only**: NetCDF, GSD and JSON.  Nothing is pickled.

The key of a record is :func:`state_key` of its validated parameters: SHA-256 of their canonical
JSON (sorted keys, no whitespace), first 32 hex digits.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shutil
import socket
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Literal

__all__ = [
    "MANIFEST",
    "Status",
    "Store",
    "StoreError",
    "canonical_json",
    "packing_key",
    "state_key",
    "write_json",
]

#: Name of the manifest, written last into every complete record.
MANIFEST = "MANIFEST.json"
#: Name of the error file of a failed point.
ERROR = "error.json"
#: Format marker of a store.
_FORMAT = {"format": "foamshear-store", "version": 1}
#: Hex digits of a record key.
_KEY_LENGTH = 32
#: Record kinds (sub-directories).
Kind = Literal["records", "packings"]
_KINDS = ("records", "packings")

Status = Literal["complete", "failed", "corrupt", "missing"]


class StoreError(ValueError):
    """A store or record that cannot be used as asked; the message is one line."""


# ------------------------------------------------------------------------------------------------
# Keys
# ------------------------------------------------------------------------------------------------
def canonical_json(params: Any) -> str:
    """Canonical JSON of plain parameters: sorted keys, no whitespace, no NaN/inf.

    Floats are written by ``repr`` (shortest round-trip form), so equal values give equal text.
    """
    return json.dumps(params, sort_keys=True, separators=(",", ":"), allow_nan=False)


def state_key(params: Any) -> str:
    """Record key: the first 32 hex digits of SHA-256 of `canonical_json` of ``params``."""
    return hashlib.sha256(canonical_json(params).encode()).hexdigest()[:_KEY_LENGTH]


def packing_key(packing_params: dict[str, Any]) -> str:
    """Key of a shared packing record, from the `make_packing` keywords (sweeps and studies)."""
    return state_key({"packing": packing_params})


# ------------------------------------------------------------------------------------------------
# File-system helpers
# ------------------------------------------------------------------------------------------------
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on directories
        pass
    finally:
        os.close(fd)


def _json_default(x: Any) -> Any:
    """JSON for numpy scalars and arrays (no pickling, ever)."""
    if hasattr(x, "tolist"):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")


def _clean_floats(x: Any) -> Any:
    """NaN and inf become None (strict JSON)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _clean_floats(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean_floats(v) for v in x]
    return x


def write_json(path: Path, data: Any) -> Path:
    """Write strict JSON (NaN → null) to ``path`` and fsync it."""
    plain = json.loads(json.dumps(data, default=_json_default))
    text = json.dumps(_clean_floats(plain), indent=2, sort_keys=True, allow_nan=False)
    with path.open("w") as f:
        f.write(text + "\n")
        f.flush()
        os.fsync(f.fileno())
    return path


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


# ------------------------------------------------------------------------------------------------
# The store
# ------------------------------------------------------------------------------------------------
class Store:
    """A directory of hashed, checksummed records (see the module docstring).

    Parameters
    ----------
    root : path
        The store's directory; created (with ``store.json``) if it does not exist.
    create : bool
        If False, a missing store is an error.

    Examples
    --------
    >>> import tempfile
    >>> store = Store(tempfile.mkdtemp())
    >>> key = state_key({"omega": 0.01})
    >>> with store.transaction("records", key) as tmp:
    ...     _ = (tmp / "analysis.json").write_text("{}")
    >>> store.status(key)
    'complete'
    """

    def __init__(self, root: str | os.PathLike[str], create: bool = True) -> None:
        self.root = Path(root)
        marker = self.root / "store.json"
        if not marker.is_file():
            if not create:
                raise StoreError(f"{str(self.root)!r} is not a foamshear store (no store.json)")
            if self.root.exists() and not self.root.is_dir():
                raise StoreError(f"store path {str(self.root)!r} exists and is not a directory")
            if self.root.is_dir() and any(
                p.name not in (*_KINDS, "tmp", "store.json") for p in self.root.iterdir()
            ):
                raise StoreError(
                    f"{str(self.root)!r} is a non-empty directory that is not a foamshear store; "
                    "choose an empty or new directory"
                )
            for sub in (*_KINDS, "tmp"):
                (self.root / sub).mkdir(parents=True, exist_ok=True)
            tmp = self.root / f"store.json.{uuid.uuid4().hex}.tmp"
            write_json(tmp, _FORMAT)
            os.replace(tmp, marker)
            _fsync_dir(self.root)
        else:
            try:
                info = json.loads(marker.read_text())
            except (OSError, ValueError):
                raise StoreError(f"{str(marker)!r} is not readable JSON") from None
            if info.get("format") != _FORMAT["format"]:
                raise StoreError(f"{str(self.root)!r} is not a foamshear store")
            for sub in (*_KINDS, "tmp"):
                (self.root / sub).mkdir(parents=True, exist_ok=True)

    def __repr__(self) -> str:
        return f"Store({str(self.root)!r})"

    # -- paths -----------------------------------------------------------------------------------
    def path(self, kind: Kind, key: str) -> Path:
        """Directory of record ``key`` of ``kind`` ("records" or "packings")."""
        if kind not in _KINDS:
            raise StoreError(f"kind={kind!r} is not known; allowed: {', '.join(_KINDS)}")
        if not key or any(c not in "0123456789abcdef" for c in key):
            raise StoreError(f"record key {key!r} is not a hex digest")
        return self.root / kind / key

    def record_dir(self, key: str) -> Path:
        """Directory of the state-point record ``key``."""
        return self.path("records", key)

    def packing_dir(self, key: str) -> Path:
        """Directory of the packing record ``key``."""
        return self.path("packings", key)

    def checkpoint_path(self, key: str) -> Path:
        """Checkpoint file of the state point ``key`` while it runs (``checkpoints/<key>.npz``;
        a killed run resumes from it, a finished one removes it)."""
        return self.root / "checkpoints" / f"{key}.npz"

    def keys(self, kind: Kind = "records") -> list[str]:
        """Keys of all directories of ``kind`` (complete or not), sorted."""
        base = self.root / kind
        return sorted(p.name for p in base.iterdir() if p.is_dir()) if base.is_dir() else []

    # -- status ----------------------------------------------------------------------------------
    def verify(self, directory: Path) -> bool:
        """True if ``directory`` holds a readable manifest and every file matches its checksum."""
        manifest = directory / MANIFEST
        try:
            info = json.loads(manifest.read_text())
            files = info["files"]
        except (OSError, ValueError, KeyError, TypeError):
            return False
        if not isinstance(files, dict) or not files:
            return False
        for name, entry in files.items():
            p = directory / name
            try:
                if p.stat().st_size != int(entry["size"]) or _sha256(p) != entry["sha256"]:
                    return False
            except (OSError, KeyError, TypeError, ValueError):
                return False
        return True

    def status(self, key: str, kind: Kind = "records") -> Status:
        """ "complete", "failed" (``error.json``, no manifest), "corrupt" or "missing"."""
        d = self.path(kind, key)
        if not d.is_dir():
            return "missing"
        if (d / MANIFEST).is_file():
            return "complete" if self.verify(d) else "corrupt"
        if (d / ERROR).is_file():
            return "failed"
        return "corrupt"

    def summary(self, kind: Kind = "records") -> dict[str, int]:
        """Count of the records of ``kind`` by status (``missing`` is always 0 here)."""
        counts = {"complete": 0, "failed": 0, "corrupt": 0}
        for key in self.keys(kind):
            counts[self.status(key, kind)] += 1
        return counts

    # -- reading ---------------------------------------------------------------------------------
    def read_json(self, key: str, name: str, kind: Kind = "records") -> Any:
        """A JSON file of a record."""
        p = self.path(kind, key) / name
        try:
            return json.loads(p.read_text())
        except FileNotFoundError:
            raise StoreError(f"record {kind}/{key} has no {name}") from None
        except ValueError:
            raise StoreError(f"{str(p)!r} is not readable JSON") from None

    def error(self, key: str, kind: Kind = "records") -> dict[str, Any] | None:
        """The content of ``error.json`` of a failed point, else None."""
        p = self.path(kind, key) / ERROR
        if not p.is_file():
            return None
        try:
            data: dict[str, Any] = json.loads(p.read_text())
        except ValueError:
            return {"error": "error.json is not readable"}
        return data

    # -- writing ---------------------------------------------------------------------------------
    def _tmp_dir(self, kind: str, key: str) -> Path:
        name = f"{kind}-{key}-{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        d = self.root / "tmp" / name
        d.mkdir(parents=True)
        return d

    def _install(self, tmp: Path, final: Path) -> Path:
        """Rename ``tmp`` to ``final``; a previous failed or corrupt directory is moved away first.

        If ``final`` is already a complete record (another process finished the same point), it
        is kept and ``tmp`` is discarded: both hold the result of the same parameters.
        """
        _fsync_dir(tmp)
        for _ in range(3):
            if final.is_dir():
                if (final / MANIFEST).is_file() and self.verify(final):
                    shutil.rmtree(tmp, ignore_errors=True)
                    return final
                trash = self.root / "tmp" / f"trash-{final.name}-{uuid.uuid4().hex[:8]}"
                with contextlib.suppress(FileNotFoundError):
                    os.rename(final, trash)
                    shutil.rmtree(trash, ignore_errors=True)
            try:
                os.rename(tmp, final)
            except OSError:  # appeared meanwhile (another process): look again
                continue
            _fsync_dir(final.parent)
            return final
        raise StoreError(f"could not install record {str(final)!r} (concurrent writers?)")

    @contextlib.contextmanager
    def transaction(self, kind: Kind, key: str) -> Iterator[Path]:
        """Write a complete record atomically.

        Yields a fresh temporary directory; the caller writes the record's files into it.  On a
        normal exit every file is fsynced, the manifest (SHA-256 and size of each file) is
        written last, and the directory is renamed to ``STORE/<kind>/<key>`` (replacing a failed
        or corrupt record).  On an exception the temporary directory is removed and nothing is
        installed.
        """
        final = self.path(kind, key)
        tmp = self._tmp_dir(kind, key)
        try:
            yield tmp
            files: dict[str, dict[str, Any]] = {}
            for p in sorted(tmp.rglob("*")):
                if p.is_file():
                    _fsync_file(p)
                    rel = p.relative_to(tmp).as_posix()
                    if rel == MANIFEST or rel == ERROR:
                        raise StoreError(f"a record may not contain {rel} (reserved name)")
                    files[rel] = {"sha256": _sha256(p), "size": p.stat().st_size}
            if not files:
                raise StoreError(f"record {kind}/{key} would be empty")
            write_json(
                tmp / MANIFEST,
                {"key": key, "kind": kind, "files": files, "written": _now()},
            )
            self._install(tmp, final)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)

    def write_error(
        self, key: str, params: dict[str, Any], error: dict[str, Any], kind: Kind = "records"
    ) -> Path:
        """Record a failed point: ``error.json`` and ``params.json``, no manifest (atomic)."""
        final = self.path(kind, key)
        tmp = self._tmp_dir(kind, key)
        try:
            write_json(tmp / "params.json", params)
            write_json(tmp / ERROR, {**error, "written": _now()})
            return self._install(tmp, final)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)

    def remove(self, key: str, kind: Kind = "records") -> None:
        """Delete a record (moved into ``tmp/`` first, so that it vanishes at once)."""
        final = self.path(kind, key)
        if not final.exists():
            return
        trash = self.root / "tmp" / f"trash-{key}-{uuid.uuid4().hex[:8]}"
        os.rename(final, trash)
        shutil.rmtree(trash, ignore_errors=True)

    def clean_tmp(self) -> int:
        """Remove what killed writers left in ``tmp/`` (on this host, dead process ids only).

        Returns the number of entries removed.  Entries of live processes and of other hosts are
        kept (a sweep may be running there on a shared file system).
        """
        host = socket.gethostname()
        removed = 0
        base = self.root / "tmp"
        for entry in base.iterdir() if base.is_dir() else []:
            name = entry.name
            stale = name.startswith("trash-")
            if not stale:
                parts = name.split("-")
                # <kind>-<key>-<host>-<pid>-<uuid>; the host may itself contain dashes
                try:
                    pid = int(parts[-2])
                    entry_host = "-".join(parts[2:-2])
                except (IndexError, ValueError):
                    continue
                stale = entry_host == host and not _pid_alive(pid)
            if stale:
                if entry.is_dir():
                    shutil.rmtree(entry, ignore_errors=True)
                else:
                    entry.unlink(missing_ok=True)
                removed += 1
        return removed


def _now() -> str:
    """Local time, ISO 8601 with microseconds."""
    t = time.time()
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t)) + f".{int(t % 1 * 1e6):06d}"
