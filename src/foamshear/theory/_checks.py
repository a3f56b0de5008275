"""Parameter checks shared by the theory classes (private).  Each raises a one-line ValueError."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__: list[str] = []


def positive(name: str, value: float) -> float:
    """Return ``value`` as float if finite and > 0, else raise."""
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def nonnegative(name: str, value: float) -> float:
    """Return ``value`` as float if finite and ≥ 0, else raise."""
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def omega_array(omega: ArrayLike) -> NDArray[np.float64]:
    """Angular frequencies as a float array, all finite and > 0."""
    w = np.asarray(omega, dtype=float)
    if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError("omega must be finite and > 0 (angular frequency, 1/τ)")
    return w


def y_array(y: ArrayLike, Ly: float) -> NDArray[np.float64]:
    """Heights as a float array inside the gap 0 ≤ y ≤ L_y."""
    yy = np.asarray(y, dtype=float)
    tol = 1e-12 * Ly
    if not np.all(np.isfinite(yy)) or np.any(yy < -tol) or np.any(yy > Ly + tol):
        raise ValueError(f"y must lie in the gap 0 <= y <= Ly = {Ly:g}")
    return np.clip(yy, 0.0, Ly)


def time_array(t: ArrayLike) -> NDArray[np.float64]:
    """Times as a finite float array."""
    tt = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(tt)):
        raise ValueError("t must be finite (time, τ)")
    return tt


def tolerance(tau: float) -> float:
    """Profile tolerance τ in (0, 1)."""
    v = float(tau)
    if not (0 < v < 1):
        raise ValueError(f"tau must lie in (0, 1), got {tau!r}")
    return v
