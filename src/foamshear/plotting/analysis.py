"""Plots of the analysis results (local phase, profiles, Δ(ω), flow curve, moduli).

Every function takes arrays and an optional ``ax`` and returns the Axes.  `new_figure` and
`save_figure` make and write publication-sized figures (PDF and PNG).
"""

from __future__ import annotations

import math
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import matplotlib.ticker as mticker
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

__all__ = [
    "BEYOND_AXIS",
    "MARKERS",
    "axes_or_new",
    "errorbar_within",
    "figure_style",
    "new_figure",
    "plot_flow_curve",
    "plot_local_phase",
    "plot_moduli",
    "plot_phase_crossover",
    "plot_profile_shape",
    "plot_total_phase",
    "plot_velocity_profile",
    "save_figure",
    "short_log_labels",
]

#: Marker sequence of the paper's figures: squares, circles, up/down triangles, diamonds, ...
MARKERS = ("s", "o", "^", "v", "D", "<", ">", "p", "h", "*")

_STYLE: Any = {
    "font.size": 9,
    "axes.labelsize": 10,
    "axes.titlesize": 10,
    "legend.fontsize": 8,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "lines.linewidth": 1.2,
    "lines.markersize": 4.5,
    "axes.linewidth": 0.8,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "legend.frameon": False,
    "savefig.dpi": 200,
    "font.family": "serif",
    "font.serif": ["DejaVu Serif"],
    "mathtext.fontset": "dejavuserif",
}


#: The legend label of the arrows that mark an error bar running beyond the axis.
BEYOND_AXIS = "error bar beyond the axis"


def errorbar_within(
    ax: Axes,
    x: ArrayLike,
    y: ArrayLike,
    yerr: ArrayLike | None,
    *,
    log: bool | None = None,
    include: ArrayLike = (),
    **kwargs: Any,
) -> tuple[float, float]:
    """Error bars on an axis clipped to the data: a bar that runs beyond it ends at the axis
    edge with an arrow head (labelled `BEYOND_AXIS` in the legend), instead of widening it.

    The range is that of the finite ``y`` and of ``include`` (values that must show, a band's
    edges), padded (a factor 2.5 on a log axis, 15 % of the span on a linear one), not that of
    the error bars.  Points with a non-finite ``y`` are not drawn.

    Parameters
    ----------
    ax : Axes
    x, y : array_like
        The points.
    yerr : array_like, optional
        Symmetric errors (non-finite: none).
    log : bool, optional
        A log y axis; default: when every value is > 0.
    include : array_like
        More values the range must hold.
    kwargs : dict
        Passed to ``ax.errorbar`` (``color``, ``fmt``, ``label``, ...).

    Returns
    -------
    (float, float)
        The y limits set.
    """
    xs, ys = np.asarray(x, float), np.asarray(y, float)
    err = np.zeros_like(ys) if yerr is None else np.asarray(yerr, float)
    err = np.where(np.isfinite(err), np.abs(err), 0.0)
    ok = np.isfinite(ys)
    values = np.concatenate([ys[ok], np.asarray(include, float).ravel()])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return ax.get_ylim()
    if log is None:
        log = bool(np.all(values > 0))
    if log:
        ax.set_yscale("log")
        lo, hi = float(values.min()) / 2.5, float(values.max()) * 2.5
    else:
        vmin, vmax = float(values.min()), float(values.max())
        span = vmax - vmin or abs(vmax) or 1.0
        lo, hi = vmin - 0.15 * span, vmax + 0.15 * span
    top, bottom = ys + err, ys - err
    over, under = ok & (top > hi), ok & (bottom < lo)
    down = np.where(under, ys - lo, err)
    up = np.where(over, hi - ys, err)
    ax.errorbar(xs[ok], ys[ok], yerr=np.vstack([down[ok], up[ok]]), **kwargs)
    color = kwargs.get("color", kwargs.get("c", "k"))
    label = BEYOND_AXIS
    for mask, edge, head in ((over, hi, "^"), (under, lo, "v")):
        if np.any(mask):
            ax.plot(xs[mask], np.full(int(mask.sum()), edge), head, color=color, ms=5,
                    clip_on=False, label=label)  # fmt: skip
            label = "_" + BEYOND_AXIS  # once in the legend
    ax.set_ylim(lo, hi)
    return lo, hi


def figure_style() -> AbstractContextManager[None]:
    """Context manager with the publication style (fonts, ticks, legends) of foamshear figures."""
    return plt.rc_context(_STYLE)


def new_figure(
    nrows: int = 1, ncols: int = 1, width: float = 3.4, height: float | None = None
) -> tuple[Figure, np.ndarray]:
    """A figure (width in inches, single-column default) and its array of Axes."""
    with plt.rc_context(_STYLE):
        h = height if height is not None else 2.7 * nrows
        fig, axes = plt.subplots(
            nrows, ncols, figsize=(width, h), squeeze=False, layout="constrained"
        )
    for ax in axes.flat:
        _style(ax)
    return fig, axes


class _ShortLogFormatter(mticker.LogFormatterSciNotation):
    """Matplotlib's log-axis labels, with the ticks between decades as plain numbers (0.03, not
    3×10⁻²): on an axis of less than a decade the long labels run into each other."""

    def _non_decade_format(self, sign_string: str, base: str, fx: float, usetex: bool) -> str:
        return rf"$\mathdefault{{{sign_string}{float(base) ** fx:.3g}}}$"


def short_log_labels(ax: Axes) -> None:
    """Give the log axes of ``ax`` that still have matplotlib's default minor labels the plain
    ones of `_ShortLogFormatter` (`save_figure` does it for every axes)."""
    for axis in (ax.xaxis, ax.yaxis):
        if type(axis.get_minor_formatter()) is mticker.LogFormatterSciNotation:
            axis.set_minor_formatter(_ShortLogFormatter(labelOnlyBase=False))


def save_figure(fig: Figure, stem: Path | str) -> list[Path]:
    """Write ``stem``.pdf and ``stem``.png; close the figure; return the two paths.

    A stem may contain dots (``profiles_0.03``); a trailing ``.pdf`` or ``.png`` is dropped.
    The ticks between decades of a log axis are labelled as plain numbers (`short_log_labels`).
    """
    for ax in fig.axes:
        short_log_labels(ax)
    stem = Path(stem)
    if stem.suffix in (".pdf", ".png"):
        stem = stem.with_suffix("")
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_name(stem.name + ".pdf"), stem.with_name(stem.name + ".png")]
    with plt.rc_context(_STYLE):
        for p in paths:
            fig.savefig(p)
    plt.close(fig)
    return paths


def _style(ax: Axes) -> None:
    ax.tick_params(direction="in", top=True, right=True, which="both")


def axes_or_new(ax: Axes | None, width: float = 3.4) -> Axes:
    """``ax`` itself, or the Axes of a new single-panel figure ``width`` inches wide."""
    if ax is not None:
        return ax
    _, axes = new_figure(width=width)
    a: Axes = axes[0, 0]
    return a


def plot_local_phase(
    y: ArrayLike,
    delta: ArrayLike,
    delta_err: ArrayLike | None = None,
    ax: Axes | None = None,
    mark: tuple[float, float] | None = None,
    Delta: float | None = None,
    label: str | None = None,
) -> Axes:
    """Local phase δ (rad) against height y (σ); ``mark`` = (y_bottom, y_top) bins of Δ."""
    ax = axes_or_new(ax)
    yy, d = np.asarray(y, float), np.asarray(delta, float)
    err = None if delta_err is None else np.asarray(delta_err, float)
    ax.errorbar(d, yy, xerr=err, fmt="o-", ms=3.5, capsize=1.5, label=label)
    ax.axvline(0.0, color="0.6", lw=0.6, ls=":")
    if mark is not None:
        for yb in mark:
            i = int(np.argmin(np.abs(yy - yb)))
            ax.plot(d[i], yy[i], "s", mfc="none", mec="C3", ms=8)
    if Delta is not None:
        ax.set_title(f"Δ = {Delta:.3g} rad")
    ax.set_xlabel(r"local phase $\delta$ (rad)")
    ax.set_ylabel(r"$y$ ($\sigma$)")
    if label:
        ax.legend()
    return ax


def plot_velocity_profile(
    y_over_Ly: ArrayLike,
    profile: ArrayLike,
    profile_err: ArrayLike | None = None,
    ax: Axes | None = None,
    label: str | None = None,
    marker: str = "o",
    linear: bool = True,
    line: bool = False,
) -> Axes:
    """Normalised profile v_x(y)/v_x(L_y) (horizontal) against y/L_y (vertical)."""
    ax = axes_or_new(ax)
    s, f = np.asarray(y_over_Ly, float), np.asarray(profile, float)
    err = None if profile_err is None else np.asarray(profile_err, float)
    if linear and not any(ln.get_gid() == "linear-profile" for ln in ax.lines):
        ax.plot([0, 1], [0, 1], color="0.5", lw=0.8, ls="--", zorder=0, gid="linear-profile")
    fmt = marker + ("-" if line else "")
    ax.errorbar(f, s, xerr=err, fmt=fmt, capsize=1.5, mfc="none", label=label)
    ax.set_xlabel(r"$v_x(y)/v_x(L_y)$")
    ax.set_ylabel(r"$y/L_y$")
    ax.set_ylim(0, 1.02)
    if label:
        ax.legend(loc="upper left")
    return ax


def plot_profile_shape(
    omega: ArrayLike,
    max_abs_deviation: ArrayLike,
    max_below: ArrayLike,
    tau: float,
    omega_nl: float,
    omega_d: float,
    ax: Axes | None = None,
) -> Axes:
    """max|f - y/L_y| and max(y/L_y - f) against ω with τ, ω_nl and ω_d."""
    ax = axes_or_new(ax)
    w = np.asarray(omega, float)
    ax.plot(w, max_abs_deviation, "o-", label=r"$\max_y |f - y/L_y|$")
    below = np.asarray(max_below, float)
    ax.plot(w, np.where(below > 0, below, np.nan), "s-", mfc="none",
            label=r"$\max_y (y/L_y - f)$ (where > 0)")  # fmt: skip
    ax.axhline(tau, color="0.4", lw=0.8, ls="--", label=rf"$\tau = {tau:g}$")
    for value, name, color in ((omega_nl, r"\omega_{nl}", "C2"), (omega_d, r"\omega_d", "C3")):
        if math.isfinite(value):
            ax.axvline(value, color=color, lw=0.8, ls=":", label=rf"${name} = {value:.3g}$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\omega$ ($\tau^{-1}$)")
    ax.set_ylabel("profile deviation")
    ax.legend()
    return ax


def _symlog_threshold(values: np.ndarray) -> float:
    nz = np.abs(values[np.isfinite(values) & (values != 0)])
    if nz.size == 0:
        return 1e-3
    return float(10.0 ** math.floor(math.log10(nz.min())))


def plot_total_phase(
    omega: ArrayLike,
    Delta: ArrayLike,
    Delta_err: ArrayLike | None = None,
    ax: Axes | None = None,
    label: str | None = None,
    marker: str = "o",
    fitted: ArrayLike | None = None,
) -> Axes:
    """Δ(ω) on log axes; if any Δ ≤ 0, a symlog Δ axis so that the negative values stay visible.

    ``fitted`` (bool per point) marks the points used in a fit; the others are drawn open/grey.
    On a log Δ axis an error bar that reaches zero is drawn upwards only (and counted in the
    legend), as in `plot_moduli`.
    """
    ax = axes_or_new(ax)
    w, d = np.asarray(omega, float), np.asarray(Delta, float)
    err = None if Delta_err is None else np.asarray(Delta_err, float)
    if err is not None and not np.any(np.isfinite(err)):
        err = None
    use = np.ones(w.shape, bool) if fitted is None else np.asarray(fitted, bool)
    pos = d > 0
    bars: np.ndarray | None = None if err is None else np.vstack([err, err])
    n_zero = 0
    if err is not None and np.all(pos):  # a log Δ axis: no bar below zero
        bars, n_zero = _upward_where_nonpositive(d, err)

    def draw(sel: np.ndarray, **style: object) -> None:
        if np.any(sel):
            ax.errorbar(w[sel], d[sel], yerr=None if bars is None else bars[:, sel], fmt=marker,
                        capsize=1.5, **style)  # type: ignore[arg-type]  # fmt: skip

    draw(pos & use, label=label)
    draw(pos & ~use, mfc="none", color="0.55", label="not fitted")
    draw(~pos, mfc="none", color="C3", label=r"$\Delta \leq 0$")
    ax.set_xscale("log")
    if np.any(~pos):
        ax.set_yscale("symlog", linthresh=_symlog_threshold(d))
        ax.axhline(0.0, color="0.6", lw=0.6)
    else:
        ax.set_yscale("log")
    ax.set_xlabel(r"$\omega$ ($\tau^{-1}$)")
    ax.set_ylabel(r"$\Delta$ (rad)")
    if label or np.any(~pos) or np.any(~use) or n_zero:
        title = f"error ≥ Δ at {n_zero} ω (lower bar not drawn)" if n_zero else None
        handles, labels = ax.get_legend_handles_labels()
        ax.legend(handles, labels, title=title, title_fontsize=7)
    return ax


def plot_phase_crossover(
    omega: ArrayLike,
    Delta: ArrayLike,
    Delta_err: ArrayLike | None,
    omega_p: float,
    Delta_p: float,
    n: float,
    m: float,
    curve: tuple[ArrayLike, ArrayLike] | None = None,
    fitted: ArrayLike | None = None,
    ax: Axes | None = None,
    omega_p_note: str = "",
) -> Axes:
    """Δ(ω) with the two fitted power laws (asymptotes), ω_p and the fitted curve.

    ``curve`` = (ω, Δ_fit), the fitted model on a grid (`foamshear.analysis.broken_power_law`
    for a crossover of finite width), is drawn as given.  ``omega_p_note`` ("not bracketed",
    "undetermined") is added to ω_p's legend entry.
    """
    ax = plot_total_phase(omega, Delta, Delta_err, ax=ax, label="data", fitted=fitted)
    w = np.asarray(omega, float)
    if fitted is not None and np.any(fitted):
        w = w[np.asarray(fitted, bool)]
    grid = np.geomspace(w.min(), w.max(), 200)
    lo, hi = grid[grid <= omega_p * 3], grid[grid >= omega_p / 3]
    ax.plot(lo, Delta_p * (lo / omega_p) ** n, "--", color="C0", lw=1,
            label=rf"$\propto\omega^{{{n:.2f}}}$")  # fmt: skip
    ax.plot(hi, Delta_p * (hi / omega_p) ** m, "-", color="C1", lw=1,
            label=rf"$\propto\omega^{{{m:.2f}}}$")  # fmt: skip
    if curve is not None:
        ax.plot(curve[0], curve[1], color="0.3", lw=0.8, alpha=0.7, label="fit")
    label = rf"$\omega_p = {omega_p:.3g}$" + (f" ({omega_p_note})" if omega_p_note else "")
    ax.axvline(omega_p, color="C2", lw=0.8, ls=":", label=label)
    ax.legend()
    return ax


def plot_flow_curve(
    shear_rate: ArrayLike,
    stress: ArrayLike,
    stress_err: ArrayLike | None = None,
    usable: ArrayLike | None = None,
    power_law: tuple[float, float] | None = None,
    n_high: int | None = None,
    deviation: float = 0.1,
    gamma_dot_c: float = math.nan,
    herschel_bulkley: tuple[float, float, float] | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Σ(γ̇) log–log with the high-rate power law (±deviation band), γ̇_c and a HB fit."""
    ax = axes_or_new(ax)
    g, s = np.asarray(shear_rate, float), np.asarray(stress, float)
    err = None if stress_err is None else np.asarray(stress_err, float)
    if err is not None and not np.any(np.isfinite(err)):
        err = None
    ok = np.ones(g.shape, bool) if usable is None else np.asarray(usable, bool)
    ax.errorbar(g[ok], s[ok], yerr=None if err is None else err[ok], fmt="o", capsize=1.5,
                label=r"$\Sigma_{xy}$ (wall)")  # fmt: skip
    if np.any(~ok):
        ax.plot(g[~ok], np.abs(s[~ok]), "x", color="C3", label="excluded")
    grid = np.geomspace(g.min(), g.max(), 200)
    if power_law is not None and all(math.isfinite(v) for v in power_law):
        K, a = power_law
        pl = K * grid**a
        lab = rf"$\propto \dot\gamma^{{{a:.2f}}}$" + (f" (top {n_high})" if n_high else "")
        ax.plot(grid, pl, "-", color="C1", lw=1, label=lab)
        ax.fill_between(grid, pl * (1 - deviation), pl * (1 + deviation), color="C1", alpha=0.15,
                        lw=0)  # fmt: skip
    if herschel_bulkley is not None and all(math.isfinite(v) for v in herschel_bulkley):
        sy, K, n = herschel_bulkley
        ax.plot(grid, sy + K * grid**n, ":", color="0.3", lw=1, label="Herschel–Bulkley")
    if math.isfinite(gamma_dot_c):
        ax.axvline(gamma_dot_c, color="C2", lw=0.8, ls="--",
                   label=rf"$\dot\gamma_c = {gamma_dot_c:.2g}$")  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\dot\gamma$ ($\tau^{-1}$)")
    ax.set_ylabel(r"$\Sigma_{xy}$ ($\epsilon/\sigma^2$)")
    ax.legend()
    return ax


def _upward_where_nonpositive(v: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, int]:
    """Error bars ``e`` of positive values ``v`` for a log axis: (2, N) lower and upper bars,
    the lower one left out where it would reach zero or below (a log axis runs it to the
    bottom of the plot); and how many were left out."""
    reaches_zero = e >= v
    return np.vstack([np.where(reaches_zero, 0.0, e), e]), int(np.count_nonzero(reaches_zero))


def plot_moduli(
    omega: ArrayLike,
    G_storage: ArrayLike,
    G_loss: ArrayLike,
    G_storage_err: ArrayLike | None = None,
    G_loss_err: ArrayLike | None = None,
    ax: Axes | None = None,
) -> Axes:
    """G'(ω) and G''(ω) on log–log axes (non-positive values left out, and said so).

    An error bar reaching zero or below is drawn upwards only: on a log axis its lower end would
    run to the bottom of the plot.  The legend counts such bars.
    """
    ax = axes_or_new(ax)
    w = np.asarray(omega, float)
    hidden = []
    for vals, errs, name, mk in (
        (G_storage, G_storage_err, "G'", "o"),
        (G_loss, G_loss_err, "G''", "s"),
    ):
        v = np.asarray(vals, float)
        pos = v > 0
        yerr = None
        if errs is not None:
            yerr, n_zero = _upward_where_nonpositive(v[pos], np.asarray(errs, float)[pos])
            if n_zero:
                hidden.append(f"{name}: error ≥ value at {n_zero} ω (lower bar not drawn)")
        ax.errorbar(w[pos], v[pos], yerr=yerr, fmt=mk + "-", capsize=1.5,
                    mfc="none" if mk == "s" else None, label=f"${name}$")  # fmt: skip
        if np.any(~pos):
            hidden.append(f"{name} ≤ 0 at {np.count_nonzero(~pos)} ω (not shown)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\omega$ ($\tau^{-1}$)")
    ax.set_ylabel(r"modulus ($\epsilon/\sigma^2$)")
    ax.legend(title="\n".join(hidden) or None, title_fontsize=7)
    return ax
