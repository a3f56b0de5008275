"""Storage and loss moduli G'(ω), G''(ω) from the wall stress and the imposed strain.

Over whole periods of the steady cycles the strain γ(t) = x_b(t)/L_y and the stress Σ(t) are
projected on the harmonics of the drive (lock-in; least squares on 1, sin kωt, cos kωt,
k = 1..K, which is the Fourier projection for evenly sampled whole periods):

    f(t) = c + Σ_k Im[W_k e^{ikωt}],      G* = G' + iG'' = W_1[Σ] / W_1[γ],

so that Σ = γ₀(G' sin ωt + G'' cos ωt) for γ = γ₀ sin ωt.  The ratios |W_3|/|W_1| and
|W_5|/|W_1| of the stress say whether the response is linear.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Self

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from foamshear.analysis import _base

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["Moduli"]


def _harmonics(
    t: NDArray[np.float64], f: NDArray[np.float64], omega: float, n: int
) -> NDArray[np.complex128]:
    """Complex amplitudes W_1..W_n of f(t) = c + Σ_k Im[W_k e^{ikωt}] by least squares."""
    cols = [np.ones_like(t)]
    for k in range(1, n + 1):
        cols += [np.sin(k * omega * t), np.cos(k * omega * t)]
    X = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(X, f, rcond=None)
    return coef[1::2] + 1j * coef[2::2]


class Moduli(_base._Compute):
    """G'(ω), G''(ω) and the harmonic content of the stress response.

    Parameters
    ----------
    n_harmonics : int
        Highest harmonic k in the projection (≥ 5, so that the 3rd and 5th are resolved; the
        sampling must resolve it: more than 2k samples per period).
    stress_variable : str
        Stress variable of the Run dataset (default ``shear_stress_wall``).
    linear_threshold : float
        The response counts as linear when both |W_3|/|W_1| and |W_5|/|W_1| are below this.

    Notes
    -----
    Errors are the standard error of the cycle-by-cycle G', G'' (std/√n_cycles).
    """

    def __init__(
        self,
        n_harmonics: int = 5,
        stress_variable: str = "shear_stress_wall",
        linear_threshold: float = 0.05,
    ) -> None:
        if int(n_harmonics) < 5:
            raise ValueError(f"n_harmonics must be >= 5, got {n_harmonics!r}")
        self.n_harmonics = int(n_harmonics)
        self.stress_variable = stress_variable
        self.linear_threshold = _base.positive("linear_threshold", linear_threshold)

    def _one(
        self, t: NDArray[np.float64], strain: NDArray[np.float64], stress: NDArray[np.float64],
        omega: float,
    ) -> dict[str, float]:  # fmt: skip
        """G*, its error and harmonic ratios of one run."""
        period = 2 * math.pi / omega
        dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
        n_periods = math.floor((t[-1] - t[0] + dt) / period + 1e-6)
        if n_periods < 1:
            raise ValueError("Moduli: the series spans less than one whole period")
        keep = t < t[0] + n_periods * period - 0.5 * dt
        t, strain, stress = t[keep], strain[keep], stress[keep]
        if t.size / n_periods <= 2 * self.n_harmonics + 1:
            raise ValueError(
                f"Moduli: {t.size / n_periods:.0f} samples per period cannot resolve "
                f"{self.n_harmonics} harmonics"
            )
        Ws = _harmonics(t, stress, omega, self.n_harmonics)
        Wg = _harmonics(t, strain, omega, 1)[0]
        if abs(Wg) == 0:
            raise ValueError("Moduli: the strain has no component at the drive frequency")
        gstar = Ws[0] / Wg
        # cycle by cycle
        cyc = np.floor((t - t[0]) / period + 1e-9).astype(int)
        per = []
        for c in np.unique(cyc):
            sel = cyc == c
            if np.count_nonzero(sel) > 2 * self.n_harmonics + 1:
                g1 = _harmonics(t[sel], stress[sel], omega, self.n_harmonics)[0]
                per.append(g1 / _harmonics(t[sel], strain[sel], omega, 1)[0])
        per_arr = np.asarray(per)
        if per_arr.size >= 2:
            err_re = float(np.std(per_arr.real, ddof=1) / math.sqrt(per_arr.size))
            err_im = float(np.std(per_arr.imag, ddof=1) / math.sqrt(per_arr.size))
        else:
            err_re = err_im = math.nan
        a1 = abs(Ws[0])
        return {
            "G_storage": float(gstar.real),
            "G_loss": float(gstar.imag),
            "G_storage_err": err_re,
            "G_loss_err": err_im,
            "strain_amplitude": float(abs(Wg)),
            "stress_amplitude": float(a1),
            "ratio3": float(abs(Ws[2]) / a1) if a1 > 0 else math.nan,
            "ratio5": float(abs(Ws[4]) / a1) if a1 > 0 else math.nan,
            "n_periods": n_periods,
        }

    def compute(self, data: xr.Dataset | Sequence[xr.Dataset]) -> Self:
        """From one or several oscillatory Run datasets (one per frequency).

        Uses ``time``, ``wall_x``, the stress variable and the attributes ``omega``, ``Ly``.
        """
        runs = [data] if isinstance(data, xr.Dataset) else list(data)
        if not runs:
            raise ValueError("Moduli needs at least one run")
        rows = []
        for run in runs:
            _base.require_variables(run, ["time", "wall_x", self.stress_variable], "Moduli")
            omega = _base.attribute(run, "omega", "Moduli")
            Ly = _base.attribute(run, "Ly", "Moduli")
            t = _base.finite_1d("time", run["time"].values, min_size=4)
            strain = run["wall_x"].values / Ly
            stress = run[self.stress_variable].values
            rows.append((omega, self._one(t, strain, stress, omega)))
        return self._finish(rows)

    def compute_arrays(
        self, t: ArrayLike, strain: ArrayLike, stress: ArrayLike, omega: float
    ) -> Self:
        """From plain arrays of one run: t (τ), γ(t) (1), Σ(t) (ε/σ²), ω (1/τ)."""
        omega = _base.positive("omega", omega)
        tt = _base.finite_1d("t", t, min_size=4)
        g = _base.finite_1d("strain", strain)
        s = _base.finite_1d("stress", stress)
        if not (g.size == s.size == tt.size):
            raise ValueError("t, strain and stress must have the same length")
        return self._finish([(omega, self._one(tt, g, s, omega))])

    def _finish(self, rows: list[tuple[float, dict[str, float]]]) -> Self:
        rows = sorted(rows, key=lambda r: r[0])
        cols = {k: np.array([r[1][k] for r in rows]) for k in rows[0][1]}
        ratios = np.column_stack([cols["ratio3"], cols["ratio5"]])
        self._store(
            omega=np.array([r[0] for r in rows]),
            G_storage=cols["G_storage"],
            G_loss=cols["G_loss"],
            G_storage_err=cols["G_storage_err"],
            G_loss_err=cols["G_loss_err"],
            strain_amplitude=cols["strain_amplitude"],
            stress_amplitude=cols["stress_amplitude"],
            harmonic_ratio=ratios,
            linear=np.all(ratios < self.linear_threshold, axis=1),
            n_periods=cols["n_periods"].astype(int),
        )
        return self

    @property
    def omega(self) -> NDArray[np.float64]:
        """Drive frequencies, ascending (1/τ)."""
        return self._get("omega")

    @property
    def G_storage(self) -> NDArray[np.float64]:
        """Storage modulus G'(ω) (ε/σ²)."""
        return self._get("G_storage")

    @property
    def G_loss(self) -> NDArray[np.float64]:
        """Loss modulus G''(ω) (ε/σ²)."""
        return self._get("G_loss")

    @property
    def G_storage_err(self) -> NDArray[np.float64]:
        """Standard error of G' from the cycle-by-cycle values (ε/σ²)."""
        return self._get("G_storage_err")

    @property
    def G_loss_err(self) -> NDArray[np.float64]:
        """Standard error of G'' from the cycle-by-cycle values (ε/σ²)."""
        return self._get("G_loss_err")

    @property
    def complex_modulus(self) -> NDArray[np.complex128]:
        """G* = G' + iG'' (ε/σ²)."""
        return self.G_storage + 1j * self.G_loss

    @property
    def tan_delta(self) -> NDArray[np.float64]:
        """Loss tangent G''/G'."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.G_loss / self.G_storage

    @property
    def strain_amplitude(self) -> NDArray[np.float64]:
        """Amplitude γ₀ of the imposed strain at the drive frequency."""
        return self._get("strain_amplitude")

    @property
    def harmonic_ratio(self) -> NDArray[np.float64]:
        """|W_3|/|W_1| and |W_5|/|W_1| of the stress, shape (n_omega, 2)."""
        return self._get("harmonic_ratio")

    @property
    def linear(self) -> NDArray[np.bool_]:
        """Per frequency: both harmonic ratios below `linear_threshold`."""
        return self._get("linear")

    @property
    def n_periods(self) -> NDArray[np.int_]:
        """Whole periods used per frequency."""
        return self._get("n_periods")

    def to_dict(self) -> dict[str, Any]:
        """Results, JSON-ready."""
        keys = ["omega", "G_storage", "G_loss", "G_storage_err", "G_loss_err",
                "strain_amplitude", "harmonic_ratio", "linear", "n_periods"]  # fmt: skip
        return {k: _base.json_value(self._get(k)) for k in keys}

    def plot(self, ax: Axes | None = None) -> Axes:
        """G'(ω) and G''(ω) on log axes."""
        from foamshear.plotting.analysis import plot_moduli

        return plot_moduli(
            self.omega, self.G_storage, self.G_loss, self.G_storage_err, self.G_loss_err, ax=ax
        )
