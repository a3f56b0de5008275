"""Checkpoint files: the engine's state and a driver's buffers, so a killed run resumes.

A checkpoint is one ``.npz`` file (NumPy's zip of arrays) with

* ``state_<name>``: the engine's `~foamshear.engine.engine.Engine.snapshot` (``state_pos``,
  ``state_vel``, ``state_force``, ``state_r1`` .. ``state_r4``, ``state_acc``, ``state_step``,
  ``state_order``, ``state_sorted_at``);
* the driver's arrays under names of its own (the oscillatory driver: ``buf_<name>`` for its
  sample buffers and ``cycle``, the cycles done);
* ``params_hash``: the `params_hash` of the run's parameters and packing, so that a file is only
  resumed by the run that wrote it.

It is written under ``<name>.partial`` and then renamed over the old one, so a file of the
checkpoint's name is always complete; a ``.partial`` file left by a killed writer is removed when
the checkpoint is read.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from foamshear.engine.engine import Engine

__all__ = [
    "Checkpoint",
    "params_hash",
    "partial_path",
    "read",
    "read_arrays",
    "write",
    "write_arrays",
]

_STATE = "state_"


class Checkpoint(NamedTuple):
    """What `read` found.

    Attributes
    ----------
    state : dict of str to ndarray
        The engine's snapshot, for `Engine.restore`.
    arrays : dict of str to ndarray
        The driver's arrays.
    """

    state: dict[str, NDArray[Any]]
    arrays: dict[str, NDArray[Any]]


def params_hash(params: dict[str, Any]) -> str:
    """16 hex digits of the SHA-256 of ``params`` as sorted JSON (other values as ``str``)."""
    return hashlib.sha256(json.dumps(params, sort_keys=True, default=str).encode()).hexdigest()[:16]


def partial_path(path: str | os.PathLike[str]) -> Path:
    """Where a checkpoint is written before it replaces ``path`` (never a ``*.npz`` name)."""
    path = Path(path)
    return path.with_name(path.name + ".partial")


def write(
    path: str | os.PathLike[str], engine: Engine, key: str, arrays: dict[str, NDArray[Any]]
) -> None:
    """Save the engine's state and ``arrays`` under ``path``, atomically.

    Parameters
    ----------
    path : path
        The checkpoint file.
    engine : Engine
    key : str
        The run's `params_hash`.
    arrays : dict of str to ndarray
        The driver's arrays; names must not start with ``state_`` or be ``params_hash``.
    """
    payload = {_STATE + k: v for k, v in engine.snapshot().items()}
    payload.update(arrays)
    write_arrays(path, key, payload)


def write_arrays(path: str | os.PathLike[str], key: str, arrays: dict[str, NDArray[Any]]) -> None:
    """Save ``arrays`` and ``params_hash = key`` under ``path``, atomically (a driver without
    an `Engine`, such as the quasistatic one, keeps its whole state this way)."""
    payload = dict(arrays)
    payload["params_hash"] = np.array(key)
    path = Path(path)
    tmp = partial_path(path)
    with open(tmp, "wb") as f:  # a file object: np.savez appends no ".npz"
        np.savez(f, **payload)  # type: ignore[arg-type]
    os.replace(tmp, path)


def read(path: str | os.PathLike[str], key: str) -> Checkpoint | None:
    """The checkpoint at ``path``, or None when there is none.

    Raises
    ------
    ValueError
        When the file is unreadable or belongs to a run with another `params_hash`.
    """
    path = Path(path)
    partial_path(path).unlink(missing_ok=True)  # a writer killed mid-write leaves this behind
    data = read_arrays(path, key)
    if data is None:
        return None
    state = {k[len(_STATE) :]: v for k, v in data.items() if k.startswith(_STATE)}
    arrays = {k: v for k, v in data.items() if not k.startswith(_STATE)}
    return Checkpoint(state, arrays)


def read_arrays(path: str | os.PathLike[str], key: str) -> dict[str, NDArray[Any]] | None:
    """The arrays `write_arrays` saved at ``path`` (``params_hash`` removed), or None.

    Raises
    ------
    ValueError
        When the file is unreadable or belongs to a run with another `params_hash`.
    """
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except Exception as exc:
        raise ValueError(f"checkpoint {str(path)!r} is unreadable ({exc}); delete it") from None
    if str(data.pop("params_hash", "")) != key:
        raise ValueError(
            f"checkpoint {str(path)!r} belongs to a run with other parameters; delete it or "
            "choose another checkpoint path"
        )
    return data
