"""Where the linear response ends: dissipated energy per cycle and stress drops of a run.

For an imposed strain γ(t) = γ₀ sin ωt and the wall stress Σ(t), sampled evenly over whole
periods (n samples per period, Δt = T/n):

* **Dissipated energy per cycle** (per unit area of the gap, [ε/σ²])

      W = ∮ Σ dγ = ∫_cycle Σ(t) γ̇(t) dt ≈ Δt Σ_k Σ_k γ̇_k,

  the work the driven wall does on the gap over one period divided by L_x L_y.  The rule (the
  rectangle rule over a whole period) is exact for trigonometric polynomials of degree < n, so
  for a linear response Σ = γ₀(G′ sin ωt + G″ cos ωt) it gives W = π G″ γ₀² to rounding.  Only
  the out-of-phase part of the fundamental does work against a sinusoidal strain, so
  W/(π G″_lr γ₀²) = G″₁/G″_lr, with G″₁ the loss modulus of the first harmonic
  (`foamshear.analysis.Moduli`); the odd harmonics show in the loop's shape, not its area.
* **Stress drops**: with Σ̂ the run's own smooth periodic part (a constant and harmonics
  1 … ``n_harmonics`` of ω fitted by least squares over the whole series, as `Moduli` does), the
  residual r = Σ − Σ̂ is median-filtered over ``despike`` samples (r̃; default 5), and the drop
  over the sample interval k → k + 1 is d_k = r̃_k − r̃_{k+1}.  A stress drop is a run of
  consecutive intervals with d_k > θ Σ₀, Σ₀ a reference stress amplitude (the linear
  response's γ₀|G*_lr|): one event however many intervals it spans, its size the sum of its
  d_k.  Subtracting Σ̂ removes the drive's own decrease of the stress between samples (up to
  Σ₀ ω Δt = 2π Σ₀/n, 2.5 % of Σ₀ at n = 256 samples per period) and any smooth nonlinearity up
  to the ``n_harmonics``-th harmonic; higher smooth harmonics k of amplitude a_k move r by at
  most 2π k a_k/n per interval (0.9 % of Σ₀ for a 5 % seventh harmonic at n = 256).  The median
  filter removes spikes of up to (``despike`` − 1)/2 samples that the next samples undo — the
  wall stress of the bubble model has such one-sample spikes of either sign at every amplitude
  (a contact at the wall closing and opening again), a few 10⁻⁶ ε/σ² in size — and keeps a step
  (a drop that lasts), which is what a plastic event leaves in r.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import median_filter

__all__ = ["STRESS_DROP_THRESHOLD", "StressDrops", "dissipated_per_cycle", "stress_drops"]

#: θ of `stress_drops`: a drop counts when the residual falls by more than θ Σ₀ between
#: consecutive samples.
STRESS_DROP_THRESHOLD = 0.01


def _whole_cycles(t: NDArray[np.float64], omega: float) -> tuple[int, int, float]:
    """(samples per period n, whole periods, Δt) of an evenly sampled series."""
    if t.size < 2:
        raise ValueError("the series needs at least two samples")
    dt = float(np.median(np.diff(t)))
    if not (dt > 0 and np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-9 * dt)):
        raise ValueError("the series must be sampled evenly in time")
    period = 2 * math.pi / omega
    per = period / dt
    n = round(per)
    if n < 4 or abs(per - n) > 1e-6 * per:
        raise ValueError(
            f"the sample interval {dt:.6g} tau is not a whole fraction (>= 1/4) of the period "
            f"{period:.6g} tau"
        )
    return n, t.size // n, dt


def dissipated_per_cycle(
    t: ArrayLike, stress: ArrayLike, strain_rate: ArrayLike, omega: float
) -> NDArray[np.float64]:
    """∮ Σ dγ of every whole cycle of an evenly sampled series [ε/σ²] (module docstring).

    Parameters
    ----------
    t : array_like
        Sample times [τ], evenly spaced, a whole number of samples per period (≥ 4).
    stress : array_like
        Wall stress Σ(t) [ε/σ²].
    strain_rate : array_like
        Imposed strain rate γ̇(t) = v_wall(t)/L_y [1/τ] at the same times.
    omega : float
        ω [1/τ] > 0.

    Returns
    -------
    ndarray of shape (n_cycles,)
        Energy dissipated per unit area of the gap in each whole cycle (samples n·c … n·c + n − 1
        for cycle c, starting at the first sample) [ε/σ²]; a series shorter than a period gives
        an empty array.
    """
    w = float(omega)
    if not (math.isfinite(w) and w > 0):
        raise ValueError(f"omega={omega!r} must be a finite number > 0 (1/tau)")
    tt = np.asarray(t, dtype=float)
    s = np.asarray(stress, dtype=float)
    g = np.asarray(strain_rate, dtype=float)
    if not (tt.shape == s.shape == g.shape and tt.ndim == 1):
        raise ValueError("t, stress and strain_rate must be 1-D arrays of the same length")
    n, cycles, dt = _whole_cycles(tt, w)
    prod = (s * g)[: cycles * n].reshape(cycles, n)
    return np.asarray(dt * prod.sum(axis=1))


@dataclass(frozen=True)
class StressDrops:
    """Result of `stress_drops`.

    Attributes
    ----------
    times : ndarray
        Time of each drop: its first interval's start [τ].
    sizes : ndarray
        Size of each drop, Σ_k d_k over its intervals [ε/σ²].
    per_cycle : ndarray of shape (n_cycles,)
        Drops that start in each whole cycle.
    largest_interval : float
        max_k d_k / Σ₀ over the series (≥ θ where a drop was counted).
    threshold : float
        θ.
    scale : float
        Σ₀ [ε/σ²].
    """

    times: NDArray[np.float64]
    sizes: NDArray[np.float64]
    per_cycle: NDArray[np.int64]
    largest_interval: float
    threshold: float
    scale: float

    @property
    def count(self) -> int:
        """Number of drops."""
        return int(self.times.size)


def stress_drops(
    t: ArrayLike,
    stress: ArrayLike,
    omega: float,
    scale: float,
    threshold: float = STRESS_DROP_THRESHOLD,
    n_harmonics: int = 5,
    despike: int = 5,
) -> StressDrops:
    """Abrupt drops of the wall stress beyond its smooth periodic part (module docstring).

    Parameters
    ----------
    t : array_like
        Sample times [τ], evenly spaced, a whole number of samples per period, at least one
        whole period.
    stress : array_like
        Wall stress Σ(t) [ε/σ²].
    omega : float
        ω [1/τ] > 0.
    scale : float
        Σ₀ [ε/σ²] > 0, the reference stress amplitude (the linear response's γ₀|G*_lr|).
    threshold : float
        θ > 0: an interval counts when the residual falls by more than θ Σ₀.
    n_harmonics : int
        Harmonics of the smooth part Σ̂ (≥ 1; fewer than n/2 for n samples per period).
    despike : int
        Width of the median filter of the residual in samples (odd, ≥ 1; 1: no filter).

    Returns
    -------
    StressDrops
    """
    w = float(omega)
    if not (math.isfinite(w) and w > 0):
        raise ValueError(f"omega={omega!r} must be a finite number > 0 (1/tau)")
    for name, value in (("scale", scale), ("threshold", threshold)):
        if not (math.isfinite(float(value)) and float(value) > 0):
            raise ValueError(f"{name}={value!r} must be a finite number > 0")
    tt = np.asarray(t, dtype=float)
    s = np.asarray(stress, dtype=float)
    if not (tt.shape == s.shape and tt.ndim == 1):
        raise ValueError("t and stress must be 1-D arrays of the same length")
    n, cycles, _ = _whole_cycles(tt, w)
    k_max = int(n_harmonics)
    if cycles < 1:
        raise ValueError("the series spans less than one whole period")
    if not (1 <= k_max < n / 2):
        raise ValueError(f"n_harmonics={n_harmonics} must be >= 1 and < {n / 2:g}")
    width = int(despike)
    if width < 1 or width % 2 == 0:
        raise ValueError(f"despike={despike!r} must be an odd number >= 1 (samples)")
    cols = [np.ones_like(tt)]
    for k in range(1, k_max + 1):
        cols += [np.sin(k * w * tt), np.cos(k * w * tt)]
    X = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(X, s, rcond=None)
    r = s - X @ coef
    if width > 1:
        r = median_filter(r, size=width, mode="nearest")
    d = r[:-1] - r[1:]
    above = d > float(threshold) * float(scale)
    starts = np.flatnonzero(above & ~np.concatenate([[False], above[:-1]]))
    ends = np.flatnonzero(above & ~np.concatenate([above[1:], [False]]))
    sizes = np.array([d[a : b + 1].sum() for a, b in zip(starts, ends, strict=True)])
    per_cycle = np.bincount(starts // n, minlength=cycles)[:cycles]
    return StressDrops(
        times=tt[starts],
        sizes=sizes.astype(float),
        per_cycle=per_cycle.astype(np.int64),
        largest_interval=float(d.max() / float(scale)) if d.size else math.nan,
        threshold=float(threshold),
        scale=float(scale),
    )
