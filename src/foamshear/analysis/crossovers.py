"""ω_p: the crossover in the scaling of the total phase shift Δ(ω).

Δ(ω) is fitted, in log–log, by a low-frequency power law Δ ∝ ω^n and a high-frequency one
Δ ∝ ω^m (m free, or fixed, e.g. m = 1 for Kelvin–Voigt); ω_p is where the two meet.  By default
the two regimes are found automatically: the best *continuous broken power law*

    ln Δ = ln Δ_p + n ln(ω/ω_p)   (ω < ω_p),      ln Δ = ln Δ_p + m ln(ω/ω_p)   (ω ≥ ω_p),

is found by scanning the break ω_p over the sampled range, and then refined by nonlinear least
squares, either as is ("sharp") or with a crossover of finite width ("smooth", the default, see
`broken_power_law`); alternatively the user names the ω ranges of the two regimes and each is
fitted by its own power law (the paper's "intersection of two lines").  Only Δ > 0 points enter
the log fit; the points dropped are counted, and sign changes of Δ(ω) are reported.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Literal, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import curve_fit

from foamshear.analysis import _base

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["PhaseCrossover", "broken_power_law", "undetermined"]

Uncertainty = Literal["covariance", "bootstrap"]
Form = Literal["smooth", "sharp"]


def undetermined(value: float, err: float, bracketed: bool = True) -> str:
    """Why a fitted value is not determined, or "" if it is: "not bracketed" (fewer than two
    fitted points on a side of ω_p, `PhaseCrossover.bracketed`), else "undetermined" where its
    error is as large as the value or not finite."""
    if not bracketed:
        return "not bracketed"
    return "" if err < abs(value) else "undetermined"


def broken_power_law(
    omega: ArrayLike, omega_p: float, Delta_p: float, n: float, m: float, kappa: float = 0.0
) -> NDArray[np.float64]:
    """Broken power law with asymptotes Δ_p (ω/ω_p)^n (low ω) and Δ_p (ω/ω_p)^m (high ω) (rad).

        Δ(ω) = Δ_p x^n [1 + x^{(n-m)/κ}]^{-κ},   x = ω/ω_p,

    whose two asymptotes meet at ω = ω_p for every κ; κ > 0 is the width of the crossover in
    ln ω (κ = 1, n = 3, m = 1 is the low-frequency Kelvin–Voigt form x³/(1 + x²)), and κ = 0 the
    sharp, continuous broken power law Δ_p x^n (x < 1), Δ_p x^m (x ≥ 1).
    """
    return np.exp(
        _log_model(
            np.log(np.asarray(omega, dtype=float)),
            math.log(omega_p),
            math.log(Delta_p),
            n,
            m,
            kappa,
        )
    )


def _log_model(
    x: NDArray[np.float64], b: float, c: float, n: float, m: float, kappa: float
) -> NDArray[np.float64]:
    """ln Δ of `broken_power_law` at x = ln ω, with b = ln ω_p and c = ln Δ_p."""
    s = x - b
    if kappa <= 0:
        return c + np.where(s < 0, n * s, m * s)
    return c + n * s - kappa * np.logaddexp(0.0, (n - m) * s / kappa)


def _scan(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    w: NDArray[np.float64],
    m_fixed: float | None,
    min_points: int,
    n_grid: int = 400,
) -> tuple[float, float, float, float, float]:
    """Best break b (= ln ω_p) of a continuous broken line in (x, y), weights w.

    Returns (b, c, n, m, chi2) with c the value at the break.  Each regime keeps at least
    ``min_points`` points (at least one above the break when m is fixed).
    """
    xs = np.sort(x)
    lo = xs[min_points - 1]
    hi = xs[-min_points] if m_fixed is None else xs[-1]
    if not lo < hi:
        raise ValueError("too few distinct frequencies for a broken power law")
    candidates = np.unique(
        np.concatenate([np.linspace(lo, hi, n_grid), xs[(xs >= lo) & (xs <= hi)]])
    )
    sw = np.sqrt(w)
    best = (math.nan, math.nan, math.nan, math.nan, math.inf)
    for b in candidates:
        low = np.minimum(x - b, 0.0)
        high = np.maximum(x - b, 0.0)
        if m_fixed is None:
            X = np.column_stack([np.ones_like(x), low, high])
            target = y
        else:
            X = np.column_stack([np.ones_like(x), low])
            target = y - m_fixed * high
        coef, *_ = np.linalg.lstsq(X * sw[:, None], target * sw, rcond=None)
        chi2 = float(np.sum(w * (target - X @ coef) ** 2))
        if chi2 < best[4]:
            m = float(coef[2]) if m_fixed is None else m_fixed
            best = (float(b), float(coef[0]), float(coef[1]), m, chi2)
    return best


def _line(
    x: NDArray[np.float64], y: NDArray[np.float64], w: NDArray[np.float64], slope: float | None
) -> tuple[NDArray[Any], NDArray[Any], int]:
    """Weighted line y = a + s x; returns ([a, s], unscaled covariance, dof); ``slope`` fixes s."""
    if slope is None:
        X = np.column_stack([np.ones_like(x), x])
        target = y
    else:
        X = np.ones((x.size, 1))
        target = y - slope * x
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(X * sw[:, None], target * sw, rcond=None)
    dof = x.size - X.shape[1]
    cov = np.linalg.inv((X * w[:, None]).T @ X)
    if slope is None:
        return coef, cov, dof
    return np.array([coef[0], slope]), np.array([[cov[0, 0], 0.0], [0.0, 0.0]]), dof


def _cov_scale(chi2_red: float, weighted: bool) -> float:
    """Covariance scale: χ²_red without errors, max(1, χ²_red) with errors of Δ."""
    if not math.isfinite(chi2_red):
        return math.nan
    return max(1.0, chi2_red) if weighted else chi2_red


def _fit_broken(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    w: NDArray[np.float64],
    m_fixed: float | None,
    min_points: int,
    form: Form,
    weighted: bool,
) -> dict[str, Any]:
    """Automatic fit: scan the break of the sharp law, then refine (sharp or smooth) by curve_fit.

    Parameter vector p = (b, c, n[, m][, ln κ]) with b = ln ω_p, c = ln Δ_p.
    """
    b0, c0, n0, m0, _ = _scan(x, y, w, m_fixed, min_points)
    free_m = m_fixed is None
    smooth = form == "smooth"

    def unpack(p: NDArray[np.float64]) -> tuple[float, float, float, float, float]:
        m = float(p[3]) if free_m else float(m_fixed)  # type: ignore[arg-type]
        kappa = float(np.exp(p[-1])) if smooth else 0.0
        return float(p[0]), float(p[1]), float(p[2]), m, kappa

    def model(xx: NDArray[np.float64], *p: float) -> NDArray[np.float64]:
        return _log_model(xx, *unpack(np.asarray(p)))

    sigma = 1.0 / np.sqrt(w)
    base = [b0, c0, n0] + ([m0] if free_m else [])
    starts = [[*base, math.log(k)] for k in (0.1, 0.5, 1.0, 2.0)] if smooth else [base]
    lower = (
        [x.min(), -np.inf, -np.inf]
        + ([-np.inf] if free_m else [])
        + ([math.log(1e-3)] if smooth else [])
    )
    upper = (
        [x.max(), np.inf, np.inf]
        + ([np.inf] if free_m else [])
        + ([math.log(10.0)] if smooth else [])
    )
    best: tuple[float, NDArray[np.float64], NDArray[np.float64]] | None = None
    for p0 in starts:
        p0 = list(np.clip(p0, np.array(lower) + 1e-9, np.array(upper) - 1e-9))
        try:
            popt, pcov = curve_fit(
                model, x, y, p0=p0, sigma=sigma, absolute_sigma=True, bounds=(lower, upper)
            )
        except (RuntimeError, ValueError):
            continue
        chi2 = float(np.sum(w * (y - model(x, *popt)) ** 2))
        if np.all(np.isfinite(popt)) and (best is None or chi2 < best[0]):
            best = (chi2, popt, pcov)
    if best is None:  # keep the scan's answer, without a covariance
        p = np.array(starts[0])
        best = (float(np.sum(w * (y - model(x, *p)) ** 2)), p, np.full((p.size, p.size), np.nan))
    chi2, popt, pcov = best
    dof = max(x.size - popt.size, 1)
    err = np.sqrt(np.abs(np.diag(pcov)) * _cov_scale(chi2 / dof, weighted))
    b, c, n, m, kappa = unpack(popt)
    return {
        "b": b, "c": c, "n": n, "m": m, "kappa": kappa, "chi2": chi2, "dof": dof,
        "b_err": float(err[0]), "n_err": float(err[2]),
        "m_err": float(err[3]) if free_m else 0.0,
        "low": x < b, "high": x >= b,
        "method": "smooth broken power law" if smooth else "broken power law",
    }  # fmt: skip


class PhaseCrossover(_base._Compute):
    """Crossover frequency ω_p and low-frequency exponent n of Δ(ω).

    Parameters
    ----------
    m : float, optional
        Fix the high-frequency exponent (m = 1 for Kelvin–Voigt); None (default) fits it.
    low_range, high_range : (float, float), optional
        Override of the automatic split: the ω ranges (1/τ, inclusive) of the low- and
        high-frequency regimes, each then fitted by its own power law.  Give both or neither.
    fit_range : (float, float), optional
        Only points with ω in this range (1/τ, inclusive) enter the automatic fit, e.g. to keep
        out a third regime (for Kelvin–Voigt, Δ ∝ √ω above ω^l_nl).  Points outside it still
        count for `omega_sign_changes` and are reported in `n_outside`.
    form : {"smooth", "sharp"}
        Automatic fit: "sharp" is the continuous broken power law whose break is scanned over
        the sampled range; "smooth" (default) starts from that scan and lets the crossover have a
        width κ (`broken_power_law`).  Both define ω_p as the intersection of the two fitted power
        laws.  A sharp fit to a smooth crossover places its lines as secants rather than
        asymptotes and biases ω_p: on Kelvin–Voigt Δ(ω) sampled over ω_p/100–100 ω_p it is off by
        up to ≈ 20 % (m free) or 30 % (m = 1), against < 1 % for the smooth form.
    min_points : int
        Least number of points per regime in the automatic break scan (≥ 2).
    uncertainty : {"covariance", "bootstrap"}
        Errors of ω_p, n, m from the covariance of the final least-squares fit (scaled by the
        reduced χ², or by max(1, χ²_red) when errors of Δ are given), or from a case bootstrap
        that repeats the whole fit, break scan included.
    n_bootstrap : int
        Bootstrap resamples.
    seed : int
        Seed of the bootstrap's random generator.

    Notes
    -----
    Δ values ≤ 0 (or non-finite) are excluded from the log fit; `n_dropped` counts them and
    `omega_sign_changes` lists where Δ(ω) changes sign (interpolated linearly in log ω).  The
    fit is weighted by (Δ/Δ_err)² (the inverse variance of ln Δ) when ``Delta_err`` is given.
    """

    def __init__(
        self,
        m: float | None = None,
        low_range: tuple[float, float] | None = None,
        high_range: tuple[float, float] | None = None,
        fit_range: tuple[float, float] | None = None,
        form: Form = "smooth",
        min_points: int = 3,
        uncertainty: Uncertainty = "covariance",
        n_bootstrap: int = 200,
        seed: int = 0,
    ) -> None:
        if form not in ("smooth", "sharp"):
            raise ValueError(f"form must be 'smooth' or 'sharp', got {form!r}")
        if m is not None and not math.isfinite(float(m)):
            raise ValueError(f"m must be a finite exponent or None, got {m!r}")
        if (low_range is None) != (high_range is None):
            raise ValueError("low_range and high_range must be given together (or neither)")
        for name, r in (("low_range", low_range), ("high_range", high_range),
                        ("fit_range", fit_range)):  # fmt: skip
            if r is not None and not (len(r) == 2 and 0 < float(r[0]) < float(r[1])):
                raise ValueError(f"{name} must be (low, high) with 0 < low < high")
        if int(min_points) < 2:
            raise ValueError(f"min_points must be >= 2, got {min_points!r}")
        if uncertainty not in ("covariance", "bootstrap"):
            raise ValueError(
                f"uncertainty must be 'covariance' or 'bootstrap', got {uncertainty!r}"
            )
        if int(n_bootstrap) < 10:
            raise ValueError(f"n_bootstrap must be >= 10, got {n_bootstrap!r}")
        self.m_fixed = None if m is None else float(m)
        self.form: Form = form
        self.fit_range = fit_range
        self.low_range = low_range
        self.high_range = high_range
        self.min_points = int(min_points)
        self.uncertainty: Uncertainty = uncertainty
        self.n_bootstrap = int(n_bootstrap)
        self.seed = int(seed)

    # ----------------------------------------------------------------- fitting
    def _fit(
        self, x: NDArray[np.float64], y: NDArray[np.float64], w: NDArray[np.float64], weighted: bool
    ) -> dict[str, Any]:
        """Fit ln Δ = y against ln ω = x; returns parameters and their covariance-based errors."""
        if self.low_range is not None and self.high_range is not None:
            in_low = (x >= math.log(self.low_range[0])) & (x <= math.log(self.low_range[1]))
            in_high = (x >= math.log(self.high_range[0])) & (x <= math.log(self.high_range[1]))
            if np.count_nonzero(in_low) < 2 or np.count_nonzero(in_high) < (
                1 if self.m_fixed is not None else 2
            ):
                raise ValueError("low_range/high_range contain too few Δ > 0 points to fit")
            (a1, n), cov1, dof1 = _line(x[in_low], y[in_low], w[in_low], None)
            (a2, m), cov2, dof2 = _line(x[in_high], y[in_high], w[in_high], self.m_fixed)
            if n == m:
                raise ValueError("the two power laws are parallel: no crossover")
            b = (a2 - a1) / (n - m)
            chi2 = float(np.sum(w[in_low] * (y[in_low] - a1 - n * x[in_low]) ** 2)) + float(
                np.sum(w[in_high] * (y[in_high] - a2 - m * x[in_high]) ** 2)
            )
            dof = max(dof1 + dof2, 1)
            scale = _cov_scale(chi2 / dof, weighted)
            # b = (a2 - a1)/(n - m): gradient with respect to (a1, n) and (a2, m)
            g1 = np.array([-1.0, -b]) / (n - m)
            g2 = np.array([1.0, b]) / (n - m)
            var_b = scale * (g1 @ cov1 @ g1 + g2 @ cov2 @ g2)
            return {
                "b": b, "c": a1 + n * b, "n": n, "m": m, "chi2": chi2, "dof": dof,
                "b_err": math.sqrt(var_b), "n_err": math.sqrt(scale * cov1[1, 1]),
                "m_err": math.sqrt(scale * cov2[1, 1]), "low": in_low, "high": in_high,
                "kappa": 0.0, "method": "two ranges",
            }  # fmt: skip
        return _fit_broken(x, y, w, self.m_fixed, self.min_points, self.form, weighted)

    # ----------------------------------------------------------------- compute
    def compute(
        self, omega: ArrayLike, Delta: ArrayLike, Delta_err: ArrayLike | None = None
    ) -> Self:
        """Fit Δ(ω).

        Parameters
        ----------
        omega : array_like, shape (n,)
            Drive frequencies (1/τ), > 0.
        Delta : array_like, shape (n,)
            Total phase shifts Δ (rad), signed.
        Delta_err : array_like, shape (n,), optional
            Errors of Δ (rad), > 0; weight the log fit.
        """
        w_all = _base.finite_1d("omega", omega, min_size=2)
        if np.any(w_all <= 0):
            raise ValueError("omega must be > 0")
        d_all = np.asarray(Delta, dtype=float)
        if d_all.shape != w_all.shape:
            raise ValueError("Delta must have the shape of omega")
        order = np.argsort(w_all)
        w_all, d_all = w_all[order], d_all[order]
        weighted = Delta_err is not None
        if Delta_err is not None:
            e_all = np.asarray(Delta_err, dtype=float)
            if e_all.shape != order.shape:
                raise ValueError("Delta_err must have the shape of omega")
            e_all = e_all[order]
        else:
            e_all = np.full(w_all.shape, math.nan)
        # sign changes of Δ(ω), on the finite nonzero points
        ok = np.isfinite(d_all) & (d_all != 0)
        ws, ds = w_all[ok], d_all[ok]
        flips = np.flatnonzero(np.sign(ds[:-1]) != np.sign(ds[1:]))
        sign_changes = np.array(
            [
                math.exp(
                    math.log(ws[i])
                    + ds[i] / (ds[i] - ds[i + 1]) * (math.log(ws[i + 1]) - math.log(ws[i]))
                )
                for i in flips
            ]
        )
        use = np.isfinite(d_all) & (d_all > 0)
        inside = np.ones(w_all.shape, bool)
        if self.fit_range is not None:
            inside = (w_all >= self.fit_range[0]) & (w_all <= self.fit_range[1])
        n_dropped = int(np.count_nonzero(inside & ~use))
        use &= inside
        if weighted:
            if np.any(~(e_all[use] > 0)):
                raise ValueError("Delta_err must be > 0 where Delta > 0")
        n_used = int(np.count_nonzero(use))
        need = 2 * self.min_points if self.low_range is None else 3
        if n_used < need:
            raise ValueError(
                f"PhaseCrossover needs at least {need} points with Delta > 0, got {n_used}"
            )
        x, y = np.log(w_all[use]), np.log(d_all[use])
        wts = (d_all[use] / e_all[use]) ** 2 if weighted else np.ones(n_used)
        fit = self._fit(x, y, wts, weighted)
        b_err, n_err, m_err = fit["b_err"], fit["n_err"], fit["m_err"]
        if self.uncertainty == "bootstrap":
            rng = np.random.default_rng(self.seed)
            samples = []
            for _ in range(self.n_bootstrap):
                idx = np.sort(rng.integers(0, n_used, n_used))
                if np.unique(x[idx]).size < need:
                    continue
                try:
                    f = self._fit(x[idx], y[idx], wts[idx], weighted)
                except ValueError:
                    continue
                samples.append((f["b"], f["n"], f["m"]))
            if len(samples) < 10:
                raise ValueError("bootstrap: too few resamples could be fitted")
            arr = np.asarray(samples)
            b_err, n_err, m_err = (float(v) for v in np.std(arr, axis=0, ddof=1))
        omega_p = math.exp(fit["b"])
        self._store(
            omega=w_all,
            Delta=d_all,
            Delta_err=e_all,
            used=use,
            low=np.isin(w_all, w_all[use][fit["low"]]) & use,
            high=np.isin(w_all, w_all[use][fit["high"]]) & use,
            omega_p=omega_p,
            omega_p_err=omega_p * b_err,
            Delta_p=math.exp(fit["c"]),
            n=fit["n"],
            n_err=n_err,
            m=fit["m"],
            m_err=m_err,
            kappa=fit["kappa"],
            chi2=fit["chi2"],
            dof=fit["dof"],
            n_used=n_used,
            n_dropped=n_dropped,
            n_outside=int(np.count_nonzero(~inside)),
            bracketed=bool(
                np.count_nonzero(fit["low"]) >= 2 and np.count_nonzero(fit["high"]) >= 2
            ),
            omega_sign_changes=sign_changes,
            method=fit["method"],
        )
        return self

    # ----------------------------------------------------------------- results
    @property
    def omega_p(self) -> float:
        """Crossover frequency ω_p (1/τ): the intersection of the two power laws."""
        return float(self._get("omega_p"))

    @property
    def omega_p_err(self) -> float:
        """Uncertainty of ω_p (1/τ), by `uncertainty`."""
        return float(self._get("omega_p_err"))

    @property
    def Delta_p(self) -> float:
        """Δ at the intersection (rad)."""
        return float(self._get("Delta_p"))

    @property
    def n(self) -> float:
        """Low-frequency exponent n of Δ ∝ ω^n."""
        return float(self._get("n"))

    @property
    def n_err(self) -> float:
        """Uncertainty of n."""
        return float(self._get("n_err"))

    @property
    def m(self) -> float:
        """High-frequency exponent m (fixed or fitted)."""
        return float(self._get("m"))

    @property
    def m_err(self) -> float:
        """Uncertainty of m (0 when fixed)."""
        return float(self._get("m_err"))

    @property
    def kappa(self) -> float:
        """Width κ of the crossover in ln ω (0 for the sharp form and for the two-range fit)."""
        return float(self._get("kappa"))

    @property
    def bracketed(self) -> bool:
        """True if at least two fitted points lie on each side of ω_p (else ω_p is extrapolated
        or pinned to the edge of the sampled range)."""
        return bool(self._get("bracketed"))

    @property
    def n_used(self) -> int:
        """Points with Δ > 0 in the fit."""
        return int(self._get("n_used"))

    @property
    def n_dropped(self) -> int:
        """Points (inside `fit_range`) left out of the log fit because Δ ≤ 0 or not finite."""
        return int(self._get("n_dropped"))

    @property
    def n_outside(self) -> int:
        """Points outside `fit_range` (not fitted, whatever their sign)."""
        return int(self._get("n_outside"))

    @property
    def omega_sign_changes(self) -> NDArray[np.float64]:
        """Frequencies (1/τ) at which Δ(ω) changes sign (empty if never)."""
        return self._get("omega_sign_changes")

    @property
    def low_mask(self) -> NDArray[np.bool_]:
        """Which input points (sorted by ω) belong to the low-frequency regime."""
        return self._get("low")

    @property
    def high_mask(self) -> NDArray[np.bool_]:
        """Which input points (sorted by ω) belong to the high-frequency regime."""
        return self._get("high")

    @property
    def chi2_reduced(self) -> float:
        """χ²/dof of the log fit (weighted when errors were given)."""
        return float(self._get("chi2")) / int(self._get("dof"))

    @property
    def method(self) -> str:
        """ "broken power law" (automatic split) or "two ranges" (user override)."""
        return str(self._get("method"))

    def to_dict(self) -> dict[str, Any]:
        """Scalar results, JSON-ready (ω sorted ascending)."""
        keys = ["omega_p", "omega_p_err", "Delta_p", "n", "n_err", "m", "m_err", "kappa",
                "n_used", "n_dropped", "n_outside", "bracketed", "omega_sign_changes", "method",
                "omega", "Delta", "Delta_err"]  # fmt: skip
        out = {k: _base.json_value(self._get(k)) for k in keys}
        out["chi2_reduced"] = _base.json_value(self.chi2_reduced)
        out["m_fixed"] = self.m_fixed is not None
        return out

    def plot(self, ax: Axes | None = None) -> Axes:
        """Δ(ω) (negative values shown on a symlog axis) with the two power laws and ω_p (its
        legend says "not bracketed" or "undetermined" where the fit is one of those)."""
        from foamshear.plotting.analysis import plot_phase_crossover

        used = self._get("used")
        curve = None
        if self.kappa > 0:
            w = np.asarray(self._get("omega"), float)
            if used is not None and np.any(used):
                w = w[np.asarray(used, bool)]
            grid = np.geomspace(w.min(), w.max(), 200)
            curve = (grid, broken_power_law(grid, self.omega_p, self.Delta_p, self.n, self.m,
                                            self.kappa))  # fmt: skip
        return plot_phase_crossover(
            self._get("omega"),
            self._get("Delta"),
            self._get("Delta_err"),
            omega_p=self.omega_p,
            Delta_p=self.Delta_p,
            n=self.n,
            m=self.m,
            curve=curve,
            fitted=used,
            ax=ax,
            omega_p_note=undetermined(self.omega_p, self.omega_p_err, self.bracketed),
        )
