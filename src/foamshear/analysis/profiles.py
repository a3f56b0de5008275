"""Velocity profiles at maximal wall velocity and their shape: ω_nl and ω_d.

v_x(y) ≡ ⟨v_x(y, 2πp/ω)⟩_p, the bin-mean x-velocity at the times the wall velocity Aω cos ωt is
maximal, averaged over the measured cycles p, shown normalised as f(y) = v_x(y)/v_x(L_y).
With the linear profile y/L_y, over a set of drive frequencies:

    ω_nl = lowest ω at which max_y |f(y) - y/L_y| > τ,
    ω_d  = lowest ω at which max_y (y/L_y - f(y)) > τ   (f falls *below* the linear profile),

interpolated between the sampled frequencies (linear in log ω of the maximal deviation).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Literal, Self

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from foamshear.analysis import _base

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["ProfileShape", "VelocityProfile"]

Normalize = Literal["drive", "top_bin", "none"]


def _at_rest(t: NDArray[np.float64], vx: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which rows of ``vx`` (time or cycle, bin) at the instants ``t`` [τ] are the start from
    rest: t = 0 and every v_x exactly 0 (a run's first sample, by construction)."""
    return (t == 0.0) & np.all(vx == 0.0, axis=1)


class VelocityProfile(_base._Compute):
    """Cycle-averaged v_x(y) at t = 2πp/ω, normalised by the moving wall.

    Parameters
    ----------
    normalize : {"drive", "top_bin", "none"}
        What v_x(L_y) is: "drive" (default) the wall velocity Aω at t = 2πp/ω, known exactly
        from the drive, so the top bin (centre below L_y) sits near y_top/L_y for a linear
        profile; "top_bin" the measured top-bin velocity (the experiments' choice when the
        paddle velocity is not recorded); "none" leaves v_x in σ/τ.

    Notes
    -----
    Error bars `vx_err` are the within-bin rms (the paper's choice), ⟨vx_peak_rms²⟩_p^{1/2}; where
    no rms is given they fall back to the spread over cycles.  `vx_sem` is the standard error
    of the cycle mean.
    """

    def __init__(self, normalize: Normalize = "drive") -> None:
        if normalize not in ("drive", "top_bin", "none"):
            raise ValueError(f"normalize must be 'drive', 'top_bin' or 'none', got {normalize!r}")
        self.normalize: Normalize = normalize

    def compute(self, data: xr.Dataset) -> Self:
        """From an oscillatory Run dataset.

        Uses ``vx_peak`` (cycle, bin) and ``vx_peak_rms`` if present, else the samples of ``vx``
        (and ``vx_rms``) at ωt ≡ 0 (mod 2π); ``y``; attributes ``omega``, ``Ly`` and, for
        ``normalize="drive"``, ``amplitude``.  A cycle whose peak instant is the start from rest
        (``t_cycle`` = 0 and every ``vx_peak`` exactly 0: a run without a transient cycle) is
        left out; a ValueError if no other is measured.
        """
        what = "VelocityProfile"
        _base.require_variables(data, ["y"], what)
        omega = _base.attribute(data, "omega", what)
        Ly = _base.attribute(data, "Ly", what)
        if "vx_peak" in data:
            dims = ("cycle", ...) if "cycle" in data["vx_peak"].dims else (...,)
            vx = data["vx_peak"].transpose(*dims).values
            rms = data["vx_peak_rms"].transpose(*dims).values if "vx_peak_rms" in data else None
            if "cycle" in data["vx_peak"].dims and "t_cycle" in data.coords:
                # a run with no transient cycle: its first peak instant is t = 0, the packing at
                # rest (every v_x exactly 0 by construction), which measures nothing
                rest = _at_rest(data["t_cycle"].values, vx)
                if np.all(rest):
                    raise ValueError(
                        f"{what}: the only peak instant measured is t = 0, the packing at rest "
                        "(v_x = 0); run a transient cycle or more cycles"
                    )
                vx = vx[~rest]
                rms = None if rms is None else rms[~rest]
        else:
            _base.require_variables(data, ["vx", "time"], what)
            phase = np.mod(omega * data["time"].values / (2 * math.pi) + 0.5, 1.0) - 0.5
            all_vx = data["vx"].transpose("time", ...).values
            sel = (np.abs(phase) < 1e-6) & ~_at_rest(data["time"].values, all_vx)
            if not np.any(sel):
                raise ValueError(f"{what}: no vx_peak and no vx sample at t = 2πp/ω > 0")
            vx = all_vx[sel]
            rms = data["vx_rms"].transpose("time", ...).values[sel] if "vx_rms" in data else None
        A = _base.attribute(data, "amplitude", what) if self.normalize == "drive" else math.nan
        return self.compute_arrays(
            data["y"].values, vx, Ly=Ly, wall_velocity=A * omega, vx_peak_rms=rms, omega=omega
        )

    def compute_arrays(
        self,
        y: ArrayLike,
        vx_peak: ArrayLike,
        Ly: float,
        wall_velocity: float = math.nan,
        vx_peak_rms: ArrayLike | None = None,
        omega: float = math.nan,
    ) -> Self:
        """From plain arrays.

        Parameters
        ----------
        y : array_like, shape (n_bin,)
            Bin centres (σ) from the bottom wall.
        vx_peak : array_like, shape (n_cycle, n_bin) or (n_bin,)
            Bin-mean v_x (σ/τ) at t = 2πp/ω.
        Ly : float
            Gap (σ).
        wall_velocity : float
            The wall velocity Aω at those times (σ/τ); needed with ``normalize="drive"``.
        vx_peak_rms : array_like, optional
            Within-bin rms of v_x, same shape as ``vx_peak``.
        omega : float
            Drive frequency (1/τ), kept as metadata.
        """
        yy = _base.finite_1d("y", y, min_size=2)
        Ly = _base.positive("Ly", Ly)
        v = np.asarray(vx_peak, dtype=float)
        if v.ndim == 1:
            v = v[None, :]
        if v.ndim != 2 or v.shape[1] != yy.size:
            raise ValueError(f"vx_peak must have shape (n_cycle, {yy.size}), got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("vx_peak must be finite (drop empty bins first)")
        mean = v.mean(axis=0)
        n = v.shape[0]
        spread = v.std(axis=0, ddof=1) if n >= 2 else np.full(yy.size, np.nan)
        if vx_peak_rms is not None:
            r = np.asarray(vx_peak_rms, dtype=float).reshape(v.shape)
            err = np.sqrt(np.mean(r**2, axis=0))
        else:
            err = spread
        if self.normalize == "drive":
            v_ref = _base.positive("wall_velocity", wall_velocity)
        elif self.normalize == "top_bin":
            v_ref = float(mean[int(np.argmax(yy))])
            if v_ref == 0:
                raise ValueError("normalize='top_bin': the top-bin velocity is zero")
        else:
            v_ref = 1.0
        self._store(
            omega=float(omega),
            y=yy,
            Ly=Ly,
            vx=mean,
            vx_err=err,
            vx_sem=spread / math.sqrt(n) if n >= 2 else spread,
            v_ref=v_ref,
            profile=mean / v_ref,
            profile_err=err / abs(v_ref),
            y_over_Ly=yy / Ly,
            n_cycles=n,
        )
        return self

    @property
    def omega(self) -> float:
        """Drive frequency ω (1/τ), nan if not given."""
        return float(self._get("omega"))

    @property
    def y(self) -> NDArray[np.float64]:
        """Bin centres (σ)."""
        return self._get("y")

    @property
    def Ly(self) -> float:
        """Gap L_y (σ)."""
        return float(self._get("Ly"))

    @property
    def y_over_Ly(self) -> NDArray[np.float64]:
        """y/L_y (dimensionless)."""
        return self._get("y_over_Ly")

    @property
    def vx(self) -> NDArray[np.float64]:
        """Cycle-averaged v_x(y) at maximal wall velocity (σ/τ)."""
        return self._get("vx")

    @property
    def vx_err(self) -> NDArray[np.float64]:
        """Within-bin rms of v_x (σ/τ): the error bars."""
        return self._get("vx_err")

    @property
    def vx_sem(self) -> NDArray[np.float64]:
        """Standard error of the cycle average (σ/τ)."""
        return self._get("vx_sem")

    @property
    def v_ref(self) -> float:
        """The v_x(L_y) used for normalising (σ/τ; 1 for ``normalize="none"``)."""
        return float(self._get("v_ref"))

    @property
    def profile(self) -> NDArray[np.float64]:
        """f(y) = v_x(y)/v_x(L_y) (dimensionless)."""
        return self._get("profile")

    @property
    def profile_err(self) -> NDArray[np.float64]:
        """Error bars of f (dimensionless)."""
        return self._get("profile_err")

    @property
    def n_cycles(self) -> int:
        """Number of cycles averaged."""
        return int(self._get("n_cycles"))

    def to_dataset(self) -> xr.Dataset:
        """Results as an xarray Dataset on dim ``bin``."""
        return xr.Dataset(
            {
                "vx": ("bin", self.vx, {"units": "sigma/tau"}),
                "vx_err": ("bin", self.vx_err, {"units": "sigma/tau"}),
                "vx_sem": ("bin", self.vx_sem, {"units": "sigma/tau"}),
                "profile": ("bin", self.profile),
                "profile_err": ("bin", self.profile_err),
            },
            coords={"y": ("bin", self.y)},
            attrs={
                "omega": self.omega,
                "Ly": self.Ly,
                "v_ref": self.v_ref,
                "normalize": self.normalize,
                "n_cycles": self.n_cycles,
            },
        )

    def plot(self, ax: Axes | None = None) -> Axes:
        """f(y) against y/L_y with the linear profile."""
        from foamshear.plotting.analysis import plot_velocity_profile

        label = f"ω = {self.omega:.3g}" if math.isfinite(self.omega) else None
        return plot_velocity_profile(
            self.y_over_Ly, self.profile, self.profile_err, ax=ax, label=label
        )


def _rows(values: Sequence[ArrayLike] | ArrayLike, n: int, name: str) -> list[NDArray[np.float64]]:
    """One 1-D array per frequency from a shared 1-D array, a 2-D array or a ragged sequence."""
    try:
        arr = np.asarray(values, dtype=float)
    except ValueError:  # ragged: one array of its own length per frequency
        return [np.asarray(v, dtype=float) for v in values]  # type: ignore[union-attr]
    if arr.ndim == 1:
        return [arr] * n
    if arr.ndim == 2:
        return list(arr)
    raise ValueError(f"{name} must be 1-D, 2-D (n_omega, n_y) or a sequence of 1-D arrays")


def _first_crossing(
    omega: NDArray[np.float64], dev: NDArray[np.float64], tau: float
) -> tuple[float, str]:
    """Lowest ω with dev > τ, interpolated linearly in log ω; (nan, reason) if not bracketed."""
    above = np.flatnonzero(dev > tau)
    if above.size == 0:
        return math.nan, "not reached"
    i = int(above[0])
    if i == 0:
        return math.nan, "exceeded at the lowest omega"
    x0, x1 = math.log(omega[i - 1]), math.log(omega[i])
    d0, d1 = float(dev[i - 1]), float(dev[i])
    return math.exp(x0 + (tau - d0) / (d1 - d0) * (x1 - x0)), "ok"


class ProfileShape(_base._Compute):
    """ω_nl and ω_d from normalised profiles at several drive frequencies.

    Parameters
    ----------
    tau : float
        Tolerance on f(y) - y/L_y (a number, not the time unit), 0 < tau < 1; default 0.05,
        the paper's.
    taus : sequence of float
        Tolerances for `tau_table`, showing how ω_nl and ω_d move with τ.
    """

    def __init__(self, tau: float = 0.05, taus: Sequence[float] = (0.02, 0.05, 0.1)) -> None:
        self.tau = self._check_tau(tau)
        self.taus = tuple(self._check_tau(t) for t in taus)

    @staticmethod
    def _check_tau(tau: float) -> float:
        v = float(tau)
        if not 0 < v < 1:
            raise ValueError(f"tau must lie in (0, 1), got {tau!r}")
        return v

    def compute(self, profiles: Sequence[VelocityProfile]) -> Self:
        """From computed `VelocityProfile` objects, one per frequency (each with its ω)."""
        if len(profiles) < 1:
            raise ValueError("ProfileShape needs at least one VelocityProfile")
        omega = [p.omega for p in profiles]
        return self.compute_arrays(
            omega, [p.y_over_Ly for p in profiles], [p.profile for p in profiles]
        )

    def compute_arrays(
        self,
        omega: ArrayLike,
        y_over_Ly: Sequence[ArrayLike] | ArrayLike,
        profiles: Sequence[ArrayLike] | ArrayLike,
    ) -> Self:
        """From plain arrays.

        Parameters
        ----------
        omega : array_like, shape (n_omega,)
            Drive frequencies (1/τ), distinct and > 0 (any order).
        y_over_Ly : sequence of arrays, or one array shared by all frequencies
            Heights y/L_y of each profile.
        profiles : sequence of arrays, or array (n_omega, n_y)
            Normalised profiles f(y) = v_x(y)/v_x(L_y).
        """
        w = _base.finite_1d("omega", omega)
        if np.any(w <= 0) or np.unique(w).size != w.size:
            raise ValueError("omega must be distinct and > 0")
        prof = _rows(profiles, w.size, "profiles")
        ys_list = _rows(y_over_Ly, w.size, "y_over_Ly")
        if len(prof) != w.size or len(ys_list) != w.size:
            raise ValueError("need one profile and one y/Ly array per omega")
        abs_dev = np.empty(w.size)
        below = np.empty(w.size)
        for i, (s, f) in enumerate(zip(ys_list, prof, strict=True)):
            if s.shape != f.shape or s.ndim != 1:
                raise ValueError(f"profile {i}: y/Ly and f must be 1-D arrays of the same length")
            d = f - s
            abs_dev[i] = np.max(np.abs(d))
            below[i] = np.max(-d)
        order = np.argsort(w)
        w, abs_dev, below = w[order], abs_dev[order], below[order]
        rows = []
        for t in sorted(set(self.taus) | {self.tau}):
            wnl, snl = _first_crossing(w, abs_dev, t)
            wd, sd = _first_crossing(w, below, t)
            rows.append(
                {
                    "tau": t,
                    "omega_nl": wnl,
                    "omega_nl_status": snl,
                    "omega_d": wd,
                    "omega_d_status": sd,
                }
            )
        table = pd.DataFrame(rows)
        main = table[table["tau"] == self.tau].iloc[0]
        self._store(
            omega=w,
            max_abs_deviation=abs_dev,
            max_below=below,
            omega_nl=float(main["omega_nl"]),
            omega_nl_status=str(main["omega_nl_status"]),
            omega_d=float(main["omega_d"]),
            omega_d_status=str(main["omega_d_status"]),
            tau_table=table,
        )
        return self

    @property
    def omega(self) -> NDArray[np.float64]:
        """Sampled frequencies, ascending (1/τ)."""
        return self._get("omega")

    @property
    def max_abs_deviation(self) -> NDArray[np.float64]:
        """max_y |f - y/L_y| at each frequency."""
        return self._get("max_abs_deviation")

    @property
    def max_below(self) -> NDArray[np.float64]:
        """max_y (y/L_y - f) at each frequency (> 0 where f dips below the linear profile)."""
        return self._get("max_below")

    @property
    def omega_nl(self) -> float:
        """ω_nl at the tolerance `tau` (1/τ); nan if not bracketed (see `omega_nl_status`)."""
        return float(self._get("omega_nl"))

    @property
    def omega_nl_status(self) -> str:
        """ "ok", "not reached" or "exceeded at the lowest omega"."""
        return str(self._get("omega_nl_status"))

    @property
    def omega_d(self) -> float:
        """ω_d at the tolerance `tau` (1/τ); nan if not bracketed (see `omega_d_status`)."""
        return float(self._get("omega_d"))

    @property
    def omega_d_status(self) -> str:
        """ "ok", "not reached" or "exceeded at the lowest omega"."""
        return str(self._get("omega_d_status"))

    @property
    def tau_table(self) -> pd.DataFrame:
        """ω_nl and ω_d for each tolerance in `taus` (and `tau`), with their status."""
        table: pd.DataFrame = self._get("tau_table").copy()
        return table

    def to_dict(self) -> dict[str, Any]:
        """Scalar results and the τ table, JSON-ready."""
        return {
            "tau": self.tau,
            "omega_nl": _base.json_value(self.omega_nl),
            "omega_nl_status": self.omega_nl_status,
            "omega_d": _base.json_value(self.omega_d),
            "omega_d_status": self.omega_d_status,
            "omega": _base.json_value(self.omega),
            "max_abs_deviation": _base.json_value(self.max_abs_deviation),
            "max_below": _base.json_value(self.max_below),
            "tau_table": [
                {k: _base.json_value(v) for k, v in row.items()}
                for row in self.tau_table.to_dict(orient="records")
            ],
        }

    def plot(self, ax: Axes | None = None) -> Axes:
        """Maximal deviations against ω with τ, ω_nl and ω_d marked."""
        from foamshear.plotting.analysis import plot_profile_shape

        return plot_profile_shape(
            self.omega,
            self.max_abs_deviation,
            self.max_below,
            tau=self.tau,
            omega_nl=self.omega_nl,
            omega_d=self.omega_d,
            ax=ax,
        )
