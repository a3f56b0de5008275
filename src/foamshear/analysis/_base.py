"""The contract every analysis object follows (private base class and helpers).

Configure in ``__init__``; ``compute(...)`` returns ``self``; results are read-only properties that
raise `NotComputedError` before the first ``compute``; ``plot(ax=None)`` returns the Axes (the
drawing itself lives in `foamshear.plotting.analysis`); ``to_dict()`` gives the scalar results
as JSON-ready Python values.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

__all__ = ["NotComputedError"]


class NotComputedError(RuntimeError):
    """A result of an analysis object was read before ``compute`` was called."""


class _Compute:
    """Base of the analysis objects: stores results and refuses to return them before compute."""

    _results: dict[str, Any]

    def _store(self, **results: Any) -> None:
        self._results = dict(results)

    def _get(self, name: str) -> Any:
        results = getattr(self, "_results", None)
        if results is None:
            raise NotComputedError(
                f"{type(self).__name__}.{name} is not available: call compute(...) first"
            )
        return results[name]

    @property
    def computed(self) -> bool:
        """True once ``compute`` has run."""
        return getattr(self, "_results", None) is not None


# --------------------------------------------------------------------------- input checks
def require_variables(data: xr.Dataset, names: list[str], what: str) -> None:
    """One-line ValueError if ``data`` lacks any of ``names``."""
    if not isinstance(data, xr.Dataset):
        raise ValueError(f"{what}: data must be an xarray.Dataset of the Run schema")
    missing = [n for n in names if n not in data.variables]
    if missing:
        raise ValueError(f"{what}: the dataset lacks {', '.join(missing)}")


def attribute(data: xr.Dataset, name: str, what: str) -> float:
    """A positive finite float attribute of ``data`` (one-line ValueError otherwise)."""
    if name not in data.attrs:
        raise ValueError(f"{what}: the dataset lacks the attribute {name!r}")
    return positive(name, data.attrs[name])


def positive(name: str, value: Any) -> float:
    """``value`` as float if finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def finite_1d(name: str, values: ArrayLike, min_size: int = 1) -> NDArray[np.float64]:
    """A finite 1-D float array of at least ``min_size`` entries."""
    a = np.asarray(values, dtype=float)
    if a.ndim != 1 or a.size < min_size:
        raise ValueError(f"{name} must be a 1-D array with at least {min_size} entries")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must contain only finite values")
    return a


def wrap_angle(x: ArrayLike) -> NDArray[np.float64]:
    """Angle wrapped to (-π, π]."""
    a = np.asarray(x, dtype=float)
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def json_value(x: Any) -> Any:
    """A JSON-ready version of numbers and arrays (nan/inf become None)."""
    if isinstance(x, np.ndarray):
        return [json_value(v) for v in x.tolist()]
    if isinstance(x, list | tuple):
        return [json_value(v) for v in x]
    if isinstance(x, np.bool_ | bool):
        return bool(x)
    if isinstance(x, np.integer | int):
        return int(x)
    if isinstance(x, np.floating | float):
        v = float(x)
        return v if math.isfinite(v) else None
    return x
