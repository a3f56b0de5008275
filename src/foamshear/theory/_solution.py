"""Numerically stable evaluation of the planar oscillatory-shear solution (private).

The continuum solution between a fixed wall at y = 0 and a wall driven as x_b = A sin(ωt) at
y = L_y is

    u_x(y, t) = Im[A e^{iωt} F(y)],   F(y) = sin(ky) / sin(kL_y),   k² = ρω² / G*(ω).

F is even in k, so the branch of the square root does not matter for F; it is chosen here with
Im k ≤ 0 (and Re k ≥ 0 for a passive material, G'' ≥ 0).  With that branch

    F(y) = e^{ik(y - L_y)} g(y) / g(L_y),   g(y) = 1 - e^{-2iky},

in which every exponential has modulus ≤ 1 for 0 ≤ y ≤ L_y, so nothing overflows at large
|k L_y| (high ω), and g is evaluated with ``expm1`` so nothing cancels at small |k L_y| (low ω).

Since |e^{-2iky}| ≤ 1, Re g ≥ 0 and the principal argument of g is continuous in y; hence the
local phase

    δ(y) = -arg F(y) = -[Re(k)(y - L_y) + Arg g(y) - Arg g(L_y)]

is the continuous branch with δ(L_y) = 0 (the phase "unwrapped along y from the driven wall"),
with the limit Arg g(y → 0) = Arg(ik).  For |k L_y| ≤ 1 the phase is small and is evaluated
instead as -Arg[sinc(ky) / sinc(kL_y)] (sinc z = sin z / z, with sinc - 1 summed term by term),
which keeps full relative precision for the tiny low-frequency phases (Δ ∝ ω³).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__: list[str] = []

_SMALL_KL = 1.0


def wavenumber(
    omega: NDArray[np.float64], gstar: NDArray[np.complex128], rho: float
) -> NDArray[np.complex128]:
    """Complex wavenumber k (1/σ) of k² = ρω²/G*, on the branch Im k ≤ 0."""
    k: NDArray[np.complex128] = np.sqrt(rho * omega**2 / gstar)
    return np.where(k.imag > 0, -k, k)


def _one_minus_exp(z: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """1 - e^z without cancellation at small |z| (Re z ≤ 0 here)."""
    return -np.expm1(z)


def shape_function(
    y: NDArray[np.float64], k: NDArray[np.complex128], Ly: float
) -> NDArray[np.complex128]:
    """F(y) = sin(ky)/sin(kL_y) in the overflow-free form e^{ik(y-L)} g(y)/g(L) (dimensionless).

    At an undamped resonance (k real, k L_y = nπ) F is infinite; the division is done without
    floating-point warnings and returns inf/nan there.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        gy = _one_minus_exp(-2j * k * y)
        gL = _one_minus_exp(-2j * k * Ly)
        return np.exp(1j * k * (y - Ly)) * gy / gL


def strain_function(
    y: NDArray[np.float64], k: NDArray[np.complex128], Ly: float
) -> NDArray[np.complex128]:
    """dF/dy = k cos(ky)/sin(kL_y) = ik e^{ik(y-L)} (1 + e^{-2iky})/g(L_y) (1/σ), overflow-free."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        gL = _one_minus_exp(-2j * k * Ly)
        return 1j * k * np.exp(1j * k * (y - Ly)) * (1.0 + np.exp(-2j * k * y)) / gL


def _sinc_minus_one(z: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """sin(z)/z - 1 for |z| ≤ 1, summed term by term to machine precision.

    Σ_{n≥1} (-z²)ⁿ/(2n+1)!; the terms are computed directly, so the tiny imaginary part
    (∝ ω³ for the low-frequency phase) keeps its relative precision, which sin(z)/z - 1
    computed from sin would lose.  Truncated at n = 10 (1/21! < 2e-20).
    """
    z2 = -(z * z)
    term = np.ones_like(z)
    total = np.zeros_like(z)
    for n in range(1, 11):
        term = term * z2 / ((2 * n) * (2 * n + 1))
        total = total + term
    return total


def local_phase(y: NDArray[np.float64], k: NDArray[np.complex128], Ly: float) -> NDArray:
    """Continuous local phase δ(y) = -arg F(y) with δ(L_y) = 0 (rad, positive = lag)."""
    kL = k * Ly
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # large |kL|: overflow-free exponential form, continuous principal arguments
        gy = _one_minus_exp(-2j * k * y)
        gL = _one_minus_exp(-2j * k * Ly)
        arg_gy = np.where(y == 0, np.angle(1j * k), np.angle(gy))
        big = -(k.real * (y - Ly) + arg_gy - np.angle(gL))
        # small |kL|: the phase is small; the direct ratio keeps relative precision
        s_y = _sinc_minus_one(np.where(np.abs(kL) <= _SMALL_KL, k * y, 0))
        s_L = _sinc_minus_one(np.where(np.abs(kL) <= _SMALL_KL, kL, 0))
        small = -np.angle(1.0 + (s_y - s_L) / (1.0 + s_L))
    return np.where(np.abs(kL) <= _SMALL_KL, small, big)
