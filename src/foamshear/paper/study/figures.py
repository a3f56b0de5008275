"""Figures of the phase study: signed Δ(ω), the slope map, flow curves, crossovers.

Every ``plot_*`` function draws on given Axes (or a new figure) from `StudyResults` and returns
the Axes; `make_study_figures` writes the PNG files of the study page.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from foamshear.paper.reference import PAPER_CONFIG, SIMULATION
from foamshear.paper.study.finite_size import has_sizes
from foamshear.paper.study.results import StudyResults
from foamshear.plotting.analysis import MARKERS, axes_or_new, figure_style, new_figure

__all__ = [
    "SYMLOG_THRESHOLD",
    "make_study_figures",
    "plot_crossovers",
    "plot_damping_scaling",
    "plot_finite_size",
    "plot_flow_curves",
    "plot_gap_scaling",
    "plot_signed_delta",
    "plot_slope_map",
    "plot_slope_seeds",
    "plot_td_delta",
    "select_curves",
]

#: Linear range of the symlog Δ axis [rad]: |Δ| below it is drawn linearly, so Δ < 0 shows.
SYMLOG_THRESHOLD = 1e-2
_LAWS = ("contact", "contact-normal", "reservoir")
_DEFAULTS = {"aspect": 1.0, "bin_height": 4.0, "size_ratio": 2.0}


def _close(a: Any, b: Any) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return str(a) == str(b)


def _legend(ax: Axes, **kw: Any) -> None:
    """A legend only if some artist carries a label (no empty-legend warning)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def _log_if_positive(ax: Axes, axis: str) -> None:
    """Log scale on ``axis`` ("x" or "y") only if the Axes hold positive data there."""
    lims = ax.dataLim.intervalx if axis == "x" else ax.dataLim.intervaly
    if np.all(np.isfinite(lims)) and lims[1] > 0:
        (ax.set_xscale if axis == "x" else ax.set_yscale)("log")


def reference_config(
    curves: dict[str, dict[str, Any]], reference: dict[str, Any]
) -> dict[str, Any]:
    """``reference`` (and the defaults aspect 1, bin 4σ, r = 2), each key replaced by the most
    frequent value among the curves where no curve has the reference value."""
    ref = {**_DEFAULTS, **reference}
    for k, v in list(ref.items()):
        vals = [c[k] for c in curves.values() if k in c]
        if vals and not any(_close(x, v) for x in vals):
            ref[k] = max(set(vals), key=vals.count)
    return ref


_CONFIG = ("n_total", "phi", "size_ratio", "aspect", "damping", "damping_law", "bin_height")


def select_curves(
    curves: dict[str, dict[str, Any]],
    reference: dict[str, Any],
    vary: str,
    fixed: Sequence[str] = (),
) -> list[tuple[str, dict[str, Any]]]:
    """The curves that agree in every configuration key except ``vary``, sorted by ``vary``.

    Those of `reference_config` if at least two curves do; else the largest family of curves
    that agree among themselves and match ``reference`` in the keys ``fixed``.
    """
    ref = reference_config(curves, reference)
    out = [
        (label, c)
        for label, c in curves.items()
        if all(_close(c.get(k), v) for k, v in ref.items() if k != vary and k in c)
    ]
    if len(out) < 2:
        families: dict[tuple[str, ...], list[tuple[str, dict[str, Any]]]] = {}
        for label, c in curves.items():
            if not all(_close(c.get(k), reference[k]) for k in fixed if k in reference):
                continue
            fam = tuple(repr(c.get(k)) for k in _CONFIG if k != vary)
            families.setdefault(fam, []).append((label, c))
        best = max(families.values(), key=len, default=[])
        if len(best) > len(out):
            out = best

    def key(item: tuple[str, dict[str, Any]]) -> Any:
        v = item[1].get(vary)
        if vary == "damping_law":
            return _LAWS.index(v) if v in _LAWS else 99
        return float(v) if v is not None else math.inf

    return sorted(out, key=key)


def plot_signed_delta(
    curves: Sequence[tuple[str, dict[str, Any]]],
    ax: Axes | None = None,
    legend_key: str | None = None,
    spread: bool = True,
) -> Axes:
    """Ensemble-mean signed Δ(ω) with its seed spread (band), on a symlog Δ axis.

    Parameters
    ----------
    curves : sequence of (label, curve)
        Entries of ``StudyResults.curves["linear"]``.
    legend_key : str, optional
        Configuration key shown in the legend (default: the whole label).
    spread : bool
        Draw mean ± std over seeds as a band.
    """
    ax = axes_or_new(ax, width=3.6)
    for i, (label, c) in enumerate(curves):
        w = np.asarray(c["omega"], float)
        m = np.asarray(c["Delta_mean"], float)
        s = np.asarray(c["Delta_std"], float)
        name = label if legend_key is None else f"{legend_key}={c[legend_key]}"
        name += f" ({len(c['seeds'])})"
        (line,) = ax.plot(w, m, "-", color=f"C{i}", label=name)
        if spread and np.any(np.isfinite(s)):
            ax.fill_between(w, m - s, m + s, color=line.get_color(), alpha=0.18, lw=0)
    _log_if_positive(ax, "x")
    ax.set_yscale("symlog", linthresh=SYMLOG_THRESHOLD, linscale=0.6)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel(r"$\omega$ ($\tau^{-1}$)")
    ax.set_ylabel(r"$\Delta$ (rad, symlog)")
    _legend(ax, fontsize=6.5, loc="upper left")
    return ax


def plot_td_delta(
    results: StudyResults,
    ax: Axes | None = None,
    vary: str = "amplitude",
    title: str | None = None,
) -> Axes:
    """Time-domain Δ(ω) (markers; error bars: the cycle-to-cycle spread) and the linear response
    of the same packing at the same ω (dotted lines).

    ``vary="amplitude"``: the contact-law curves of the reference seed at every amplitude;
    ``vary="law_seed"``: every curve at the largest amplitude (damping laws and seeds).
    """
    ax = axes_or_new(ax, width=3.6)
    td = list(results.curves.get("td", {}).items())
    if vary == "amplitude":
        law = str(PAPER_CONFIG["damping_law"])
        seeds = sorted({c["seed"] for _, c in td if c["damping_law"] == law})
        td = [(k, c) for k, c in td if c["damping_law"] == law and seeds and c["seed"] == seeds[0]]
        td.sort(key=lambda kc: kc[1]["amplitude"])
    else:
        a_max = max((c["amplitude"] for _, c in td), default=0.0)
        td = [(k, c) for k, c in td if _close(c["amplitude"], a_max)]
    for i, (_, c) in enumerate(td):
        w = np.asarray(c["omega"], float)
        if w.size == 0:
            continue
        order = np.argsort(w)
        w = w[order]
        d = np.asarray(c["Delta"], float)[order]
        e = np.asarray(c.get("Delta_cycle_spread", c["Delta_err"]), float)[order]
        lr = np.asarray(c["Delta_lr"], float)[order]
        col = f"C{i % 10}"
        name = (
            f"A={c['amplitude']:g}σ"
            if vary == "amplitude"
            else f"{c['damping_law']} seed {c['seed']}"
        )
        ax.errorbar(
            w,
            d,
            yerr=np.where(np.isfinite(e), e, 0),
            fmt=MARKERS[i % len(MARKERS)] + "-",
            color=col,
            ms=3.5,
            capsize=1.5,
            lw=0.7,
            label=name,
        )
        ax.plot(w, lr, ":", color=col, lw=1.0)
    _log_if_positive(ax, "x")
    ax.set_yscale("symlog", linthresh=SYMLOG_THRESHOLD, linscale=0.6)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel(r"$\omega$ ($\tau^{-1}$)")
    ax.set_ylabel(r"$\Delta$ (rad, symlog)")
    ax.set_title(title or "time domain (markers) vs linear response (dotted)", fontsize=8)
    _legend(ax, fontsize=6, loc="upper left")
    return ax


def plot_slope_map(
    curves: Sequence[tuple[str, dict[str, Any]]],
    row_key: str,
    ax: Axes | None = None,
    vmin: float = -1.0,
    vmax: float = 6.0,
) -> Axes:
    """Map of the local slope d ln|Δ|/d ln ω of the ensemble-mean Δ: ω across, one row per
    curve (labelled by ``row_key``); Δ < 0 cells are washed out (pale), undefined slopes blank;
    the contours mark slope 1 (white) and 3 (red) and the dots the sign changes."""
    ax = axes_or_new(ax, width=3.6)
    if not curves:
        return ax
    w = np.asarray(curves[0][1]["omega"], float)
    S = np.array([np.asarray(c["slope_mean"], float) for _, c in curves])
    D = np.array([np.asarray(c["Delta_mean"], float) for _, c in curves])
    x_edges = np.exp(
        np.concatenate(
            [
                [1.5 * np.log(w[0]) - 0.5 * np.log(w[1])],
                0.5 * (np.log(w[1:]) + np.log(w[:-1])),
                [1.5 * np.log(w[-1]) - 0.5 * np.log(w[-2])],
            ]
        )
    )
    y_edges = np.arange(len(curves) + 1) - 0.5
    mesh = ax.pcolormesh(
        x_edges,
        y_edges,
        np.ma.masked_invalid(np.clip(S, vmin, vmax)),
        cmap="viridis",
        vmin=vmin,
        vmax=vmax,
        shading="flat",
    )
    neg = np.ma.masked_where(~(D < 0), np.ones_like(D))
    ax.pcolormesh(
        x_edges, y_edges, neg, cmap=ListedColormap(["white"]), alpha=0.55, shading="flat", lw=0
    )
    for r in range(len(curves)):
        d = D[r]
        flips = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)
        for f in flips:
            x0, x1 = np.log(w[f]), np.log(w[f + 1])
            ax.plot(
                np.exp(x0 + d[f] / (d[f] - d[f + 1]) * (x1 - x0)),
                r,
                "o",
                color="w",
                mec="k",
                ms=3.5,
                mew=0.6,
            )
    if len(curves) >= 2:
        ax.contour(
            w,
            np.arange(len(curves)),
            np.ma.masked_invalid(S),
            levels=[1.0, 3.0],
            colors=["w", "r"],
            linewidths=0.8,
        )
    _log_if_positive(ax, "x")
    ax.set_yticks(range(len(curves)))
    ax.set_yticklabels([f"{c[row_key]}" for _, c in curves], fontsize=7)
    ax.set_ylabel(row_key.replace("_", " "))
    ax.set_xlabel(r"$\omega$ ($\tau^{-1}$)")
    cb = plt.colorbar(mesh, ax=ax, pad=0.01)
    cb.set_label(r"$d\ln|\Delta|/d\ln\omega$", fontsize=7)
    return ax


def plot_flow_curves(
    results: StudyResults, law: str, ax: Axes | None = None, forms: Sequence[str] = ("xy", "yx")
) -> Axes:
    """Σ(γ̇) of every flow curve of one damping law: σ_xy filled (the stress the walls feel),
    σ_yx open, the wall stress dashed, × non-stationary, one colour per (φ, N_t); γ̇_c of the
    wall stress by the 10 % rule marked by a vertical tick."""
    ax = axes_or_new(ax, width=3.6)
    flows = [(k, c) for k, c in results.curves.get("flow", {}).items() if c["damping_law"] == law]
    flows.sort(key=lambda kc: (kc[1]["n_total"], kc[1]["phi"]))
    for i, (_, c) in enumerate(flows):
        if "shear_rate" not in c:
            continue
        gd = np.asarray(c["shear_rate"], float)
        col = f"C{i % 10}"
        name = f"φ={c['phi']:g} N={c['n_total']}"
        for j, form in enumerate(forms):
            if form not in c:
                continue
            s = np.asarray(c[form], float)
            st = np.asarray(c[f"{form}_stationary"], bool)
            mk = "o" if c["n_total"] >= 1280 else "s"
            ax.plot(gd, s, "-" if j == 0 else ":", color=col, lw=0.8)
            ax.plot(
                gd[st],
                s[st],
                mk,
                color=col,
                ms=3.5,
                mfc=col if j == 0 else "none",
                label=name if j == 0 else None,
            )
            ax.plot(gd[~st], s[~st], "x", color=col, ms=4)
        if "wall" in c and "wall" not in forms:
            ax.plot(gd, np.asarray(c["wall"], float), "--", color=col, lw=0.6, alpha=0.8)
        g = c.get("wall_gamma_dot_c")
        if g is not None and np.isfinite(g):
            ax.axvline(g, color=col, lw=0.6, ls="--", ymax=0.12)
    _log_if_positive(ax, "x")
    _log_if_positive(ax, "y")
    ax.set_xlabel(r"$\dot\gamma$ ($\tau^{-1}$)")
    ax.set_ylabel(r"$\Sigma$ ($\epsilon/\sigma^2$)")
    ax.set_title(f"{law} law", fontsize=8)
    _legend(ax, fontsize=5.5, loc="upper left")
    return ax


def plot_crossovers(results: StudyResults, x: str, quantity: str, ax: Axes | None = None) -> Axes:
    """Ensemble mean ± std over seeds of ``quantity`` ("n", "omega_p", "omega_0", "omega_d")
    against the configuration key ``x``, one series per damping law (reference values of the
    other keys), with the paper's value as a band."""
    ax = axes_or_new(ax, width=3.6)
    ens = results.table("linear_ensemble")
    if ens.empty:
        return ax
    ref = reference_config(results.curves.get("linear", {}), PAPER_CONFIG)
    for i, law in enumerate(_LAWS):
        sel = ens[ens["damping_law"] == law]
        for k, v in ref.items():
            if k not in (x, "damping_law") and k in sel:
                sel = sel[[_close(a, v) for a in sel[k]]]
        if sel.empty:
            continue
        sel = sel.sort_values(x)
        xs = sel[x].to_numpy(float)
        ys = sel[f"{quantity}_mean"].to_numpy(float)
        es = sel[f"{quantity}_std"].to_numpy(float)
        ax.errorbar(
            xs + 0.002 * i * (xs.max() - xs.min() or 1),
            ys,
            yerr=np.where(np.isfinite(es), es, 0),
            fmt=MARKERS[i] + "-",
            color=f"C{i}",
            capsize=2,
            label=law,
            ms=3.5,
        )
    paper = {k: (SIMULATION[k].low, SIMULATION[k].high) for k in ("n", "omega_p", "omega_d")}
    key = "omega_d" if quantity.startswith("omega_d") else quantity
    if key in paper:
        lo, hi = paper[key]
        if hi > lo:
            ax.axhspan(lo, hi, color="0.8", alpha=0.6, lw=0, label="paper")
        else:
            ax.axhline(lo, color="0.5", ls="--", lw=0.8, label="paper")
    if quantity != "n":
        _log_if_positive(ax, "y")
    if x == "n_total":
        _log_if_positive(ax, "x")
        vals = sorted(set(ens[x].astype(int)))
        ax.set_xticks(vals, [str(v) for v in vals], minor=False)
        ax.set_xticks([], minor=True)
    names = {
        "n": "n (paper's construction)",
        "omega_p": r"$\omega_p$",
        "omega_0": r"$\omega_0$ ($\Delta$: $-\to+$)",
        "omega_d": r"$\omega_d$",
    }
    label = names.get(key, quantity)
    if quantity.startswith("omega_d_tau"):
        label += f" (τ = {quantity.removeprefix('omega_d_tau')})"
    ax.set_ylabel(label)
    ax.set_xlabel({"phi": r"$\phi$", "n_total": r"$N_t$"}.get(x, x.replace("_", " ")))
    return ax


def plot_slope_seeds(
    results: StudyResults, law: str, ax: Axes | None = None, vmax: float = 8.0
) -> Axes:
    """Local slope d ln|Δ|/d ln ω of every seed (thin lines) and of the ensemble mean (thick)
    at the reference packing for one damping law, with the paper's n ± error as a band; the
    time-domain Δ(ω) of the same law (all amplitudes, markers) for comparison."""
    from foamshear.paper.study.phase import local_log_slope

    ax = axes_or_new(ax, width=3.6)
    lin = results.curves.get("linear", {})
    ref = {**PAPER_CONFIG, "damping_law": law}
    sel = [c for _, c in select_curves(lin, ref, "damping_law", fixed=("damping_law",))]
    sel = [c for c in sel if c["damping_law"] == law][:1]
    n_ref = SIMULATION["n"]
    ax.axhspan(n_ref.low, n_ref.high, color="0.85", lw=0, label="paper n")
    ax.axhline(1.0, color="0.6", lw=0.6, ls=":")
    for c in sel:
        w = np.asarray(c["omega"], float)
        for k, sl in enumerate(c["slope_seeds"]):
            d = np.asarray(c["Delta_seeds"][k], float)
            y = np.asarray(sl, float)
            ax.plot(
                w,
                np.where(d > 0, y, np.nan),
                "-",
                color="C0",
                lw=0.6,
                alpha=0.6,
                label="seeds, Δ > 0" if k == 0 else None,
            )
            ax.plot(
                w,
                np.where(d < 0, y, np.nan),
                "-",
                color="C3",
                lw=0.6,
                alpha=0.6,
                label="seeds, Δ < 0" if k == 0 else None,
            )
        ax.plot(w, c["slope_mean"], "-", color="k", lw=1.3, label="ensemble mean")
        ax.set_title(
            f"{law}, φ={c['phi']:g}, N={c['n_total']} ({len(c['seeds'])} seeds)", fontsize=8
        )
    same = [(k, sel[0][k]) for k in ("n_total", "phi", "damping") if sel and k in sel[0]]
    tds = [
        v
        for v in results.curves.get("td", {}).values()
        if v["damping_law"] == law and all(_close(v.get(k), x) for k, x in same)
    ]
    if not sel and not tds:
        ax.text(0.5, 0.5, f"{law}: no data", transform=ax.transAxes, ha="center")
    for i, c in enumerate(tds):
        w = np.asarray(c["omega"], float)
        if w.size >= 2:
            ax.plot(
                w,
                local_log_slope(w, np.asarray(c["Delta"], float)),
                MARKERS[i % 9],
                color=f"C{(i + 2) % 10}",
                ms=3.5,
                mfc="none",
                label=f"time domain A={c['amplitude']:g} seed={c['seed']}",
            )
    ax.set_xscale("log")
    ax.set_ylim(-1.5, vmax)
    ax.set_xlabel(r"$\omega$ ($\tau^{-1}$)")
    ax.set_ylabel(r"$d\ln|\Delta|/d\ln\omega$")
    _legend(ax, fontsize=5.5, loc="upper right")
    return ax


def _family(results: StudyResults, law: str, free: Sequence[str]) -> Any:
    """Ensemble rows of one law matching the reference configuration except the keys ``free``."""
    ens = results.table("linear_ensemble")
    if ens.empty:
        return ens
    ref = reference_config(results.curves.get("linear", {}), PAPER_CONFIG)
    sel = ens[(ens["damping_law"] == law) & (ens["n_seeds"] > 0)]
    for k, v in ref.items():
        if k not in free and k != "damping_law" and k in sel:
            sel = sel[[_close(a, v) for a in sel[k]]]
    return sel


def plot_gap_scaling(results: StudyResults, law: str = "contact", ax: Axes | None = None) -> Axes:
    """ω₀, ω_p and ω_d (largest τ) against the gap L_y (sizes and aspect ratios of one law at the
    reference φ and b*), mean ± std over seeds, with a 1/L_y guide and ω_s = √(G₀/ρ)/L_y."""
    ax = axes_or_new(ax, width=3.6)
    sel = _family(results, law, ("n_total", "aspect"))
    if sel.empty:
        return ax
    sel = sel.sort_values("Ly_mean")
    taus = results.spec.analysis.taus
    wd = f"omega_d_tau{max(taus):g}" if taus else "omega_d"
    ly = sel["Ly_mean"].to_numpy(float)
    for i, (q, name) in enumerate(
        (
            ("omega_0", r"$\omega_0$"),
            ("omega_p", r"$\omega_p$"),
            (wd, r"$\omega_d$"),
            ("omega_s", r"$\omega_s$"),
        )
    ):
        y = sel[f"{q}_mean"].to_numpy(float)
        e = sel[f"{q}_std"].to_numpy(float)
        ax.errorbar(
            ly,
            y,
            yerr=np.where(np.isfinite(e), e, 0),
            fmt=MARKERS[i] + "-",
            color=f"C{i}",
            capsize=2,
            ms=3.5,
            label=name,
        )
    if ly.size:
        x = np.array([ly.min() * 0.9, ly.max() * 1.1])
        y0 = float(np.nanmean(sel["omega_p_mean"].to_numpy(float) * ly))
        ax.plot(x, y0 / x, "k:", lw=0.8, label=r"$\propto 1/L_y$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"gap $L_y$ ($\sigma$)")
    ax.set_ylabel(r"frequency ($\tau^{-1}$)")
    ax.set_title(f"{law}: sizes and aspect ratios", fontsize=8)
    _legend(ax, fontsize=6)
    return ax


def plot_damping_scaling(
    results: StudyResults, law: str = "contact", ax: Axes | None = None
) -> Axes:
    """ω₀ and ω_p against b* (one law at the reference packing), with the Kelvin–Voigt
    prediction ω_p^KV = G₀/η₀ of the same packings."""
    ax = axes_or_new(ax, width=3.6)
    sel = _family(results, law, ("damping",)).sort_values("damping")
    if sel.empty:
        return ax
    b = sel["damping"].to_numpy(float)
    for i, (q, name) in enumerate(
        (
            ("omega_0", r"$\omega_0$"),
            ("omega_p", r"$\omega_p$"),
            ("omega_p_kv", r"$G_0/\eta_0$ (KV $\omega_p$)"),
        )
    ):
        y = sel[f"{q}_mean"].to_numpy(float)
        e = sel[f"{q}_std"].to_numpy(float)
        ax.errorbar(
            b,
            y,
            yerr=np.where(np.isfinite(e), e, 0),
            fmt=MARKERS[i] + "-",
            color=f"C{i}",
            capsize=2,
            ms=3.5,
            label=name,
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$b^*$")
    ax.set_ylabel(r"frequency ($\tau^{-1}$)")
    ax.set_title(f"{law}: damping", fontsize=8)
    _legend(ax, fontsize=6)
    return ax


_FS_PANELS = (
    ("omega_p", True, r"$\omega_p L_y$ ($\sigma/\tau$)"),
    ("omega_d", True, r"$\omega_d L_y$ ($\sigma/\tau$, $\tau_d$ = {tau})"),
    ("omega_0", True, r"$\omega_0 L_y$ ($\sigma/\tau$, $\Delta$: $-\to+$)"),
    ("n", False, r"$n$"),
    ("G0", False, r"$G_0 = G'(\omega_{{min}})$ ($\epsilon/\sigma^2$)"),
)


def plot_finite_size(results: StudyResults, axes: Sequence[Axes] | None = None) -> list[Axes]:
    """The finite-size panels: ω₀, ω_p, ω_d against L_y, then ω_p L_y, ω_d L_y, ω₀ L_y, n and
    G₀ against L_y (log axes).

    Per panel: the seeds of the linear response (small grey points), their mean ± std (black),
    the time-domain curves at the largest amplitude (red open diamonds, one per seed), the
    1/L_y law at the value the quantity settles to (`foamshear.paper.study.finite_size`:
    horizontal line, band ± its seed spread, from the settled gap on), the power-law fit over
    every size (dashed) and the paper's value at the paper's gap (grey star).  Six Axes are
    used (new ones if ``axes`` is None).
    """
    if axes is None:
        _, arr = new_figure(2, 3, width=9.6, height=5.6)
        axes = list(arr.flat)
    axes = list(axes)
    tab = results.table("finite_size")
    seeds = results.table("finite_size_seeds")
    fits = results.table("finite_size_fits")
    if tab.empty:
        for a in axes:
            a.set_axis_off()
        return axes
    taus = results.spec.analysis.taus
    tau = f"{max(taus):g}" if taus else "0.1"
    lin = tab[tab["source"] == "linear response"].sort_values("Ly")
    td = tab[tab["source"] != "linear response"].sort_values("Ly")
    lin_s = seeds[seeds["source"] == "linear response"]
    td_s = seeds[seeds["source"] != "linear response"]
    paper_ly = lin.loc[lin["n_total"] == PAPER_CONFIG["n_total"], "Ly"]
    ax0 = axes[0]
    for i, (q, name) in enumerate(
        (("omega_0", r"$\omega_0$"), ("omega_p", r"$\omega_p$"), ("omega_d", r"$\omega_d$"))
    ):
        x = lin["Ly"].to_numpy(float)
        y, e = lin[f"{q}_mean"].to_numpy(float), lin[f"{q}_std"].to_numpy(float)
        ax0.errorbar(
            x, y, yerr=np.where(np.isfinite(e), e, 0), fmt=MARKERS[i] + "-", color=f"C{i}",
            capsize=2, ms=3.5, lw=0.9, label=name,
        )  # fmt: skip
        if not td.empty:
            ax0.plot(td_s["Ly"], td_s[q], MARKERS[i], mfc="none", color=f"C{i}", ms=5, mew=0.8)
        f = fits[(fits["source"] == "linear response") & (fits["quantity"] == q)]
        if not f.empty and np.isfinite(float(f["settled_value"].iloc[0])) and x.size:
            xx = np.array([x.min() * 0.9, x.max() * 1.1])
            ax0.plot(xx, float(f["settled_value"].iloc[0]) / xx, ":", color=f"C{i}", lw=0.8)
    ax0.plot([], [], "k:", lw=0.8, label=r"$\propto 1/L_y$")
    if not td.empty:
        ax0.plot([], [], "D", mfc="none", color="0.3", label=_td_label(td))
    ax0.set_xscale("log")
    _log_if_positive(ax0, "y")
    ax0.set_xlabel(r"gap $L_y$ ($\sigma$)")
    ax0.set_ylabel(r"frequency ($\tau^{-1}$)")
    _legend(ax0, fontsize=6)
    for ax, (q, scaled, ylabel) in zip(axes[1:], _FS_PANELS, strict=False):
        col = f"{q}_Ly" if scaled else q
        if col in lin_s:
            ax.plot(lin_s["Ly"], lin_s[col], ".", color="0.55", ms=3.5, label="seeds (linear)")
        if f"{col}_mean" in lin:
            y, e = lin[f"{col}_mean"].to_numpy(float), lin[f"{col}_std"].to_numpy(float)
            ax.errorbar(
                lin["Ly"], y, yerr=np.where(np.isfinite(e), e, 0), fmt="s", color="k", ms=3.5,
                capsize=2, lw=0.9, label="mean ± std",
            )  # fmt: skip
        if not td_s.empty and col in td_s:
            ax.plot(
                td_s["Ly"], td_s[col], "D", mfc="none", color="C3", ms=5, mew=0.9,
                label=_td_label(td),
            )  # fmt: skip
        f = fits[(fits["source"] == "linear response") & (fits["quantity"] == q)]
        x = lin["Ly"].to_numpy(float)
        if not f.empty and x.size:
            r = f.iloc[0]
            xx = np.geomspace(x.min() * 0.9, x.max() * 1.1, 50)
            p, c = float(r["exponent"]), float(r["prefactor"])
            if np.isfinite(p) and np.isfinite(c):
                yy = c * xx ** (p + 1.0) if scaled else c * xx**p
                pe = float(r["exponent_err"])
                label = rf"fit $\propto L_y^{{{p:.2f} \pm {pe:.2f}}}$"
                ax.plot(xx, yy, "--", color="C0", lw=0.9, label=label)
            v, sp, l0 = (float(r[k]) for k in ("settled_value", "settled_spread", "settled_ly"))
            if np.isfinite(v):
                law = r"$1/L_y$" if scaled else "constant"
                ax.axhline(v, color="C2", lw=0.9, label=f"{law} from $L_y$ = {l0:.0f}σ")
                if np.isfinite(sp):
                    ax.fill_between([l0, x.max() * 1.1], v - sp, v + sp, color="C2", alpha=0.15)
        ref = SIMULATION.get(q)
        if ref is not None and not paper_ly.empty:
            ly0 = float(paper_ly.iloc[0])
            val = ref.value if ref.value is not None else ref.low
            ax.plot(ly0, val * (ly0 if scaled else 1.0), "*", color="0.4", ms=8,
                    label="paper", zorder=5)  # fmt: skip
        ax.set_xscale("log")
        _log_if_positive(ax, "y")
        ax.set_xlabel(r"gap $L_y$ ($\sigma$)")
        ax.set_ylabel(ylabel.format(tau=tau))
        _legend(ax, fontsize=5.5)
    for ax in axes[: 1 + len(_FS_PANELS)]:
        ax.set_xticks([25, 50, 100, 200])
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    return axes


def _td_label(td: Any) -> str:
    src = str(td["source"].iloc[0]).replace("time domain ", "")
    return f"time domain, {src}σ"


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with figure_style():
        fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def make_study_figures(results: StudyResults, out: str | Path) -> list[Path]:
    """Write the study's PNG figures under ``out``; return their paths.

    ``delta_signed.png`` (signed Δ: damping laws, φ, N_t, time domain), ``slope_map.png``
    (local slope per law against φ, and against N_t), ``slope_seeds.png`` (local slope of each
    seed and of the time-domain runs, per law), ``flow_curves.png`` (one panel per law),
    ``scaling.png`` (ω₀, ω_p, ω_d against the gap L_y and against b*, contact law),
    ``crossovers.png`` (n, ω_p, ω₀, ω_d against φ and against N_t, per law),
    ``finite_size.png`` (`plot_finite_size`, where the study has the finite-size family).
    """
    out = Path(out)
    lin = results.curves.get("linear", {})
    ref = reference_config(lin, PAPER_CONFIG)
    paths = []
    fig, axes = new_figure(2, 3, width=10.0, height=5.8)
    ax = axes.flat
    plot_signed_delta(select_curves(lin, ref, "damping_law"), ax[0], legend_key="damping_law")
    ax[0].set_title("damping laws (reference packing)", fontsize=8)
    plot_signed_delta(
        select_curves(lin, ref, "phi", fixed=("damping_law",)), ax[1], legend_key="phi"
    )
    ax[1].set_title(f"{ref.get('damping_law')} law: packing fraction", fontsize=8)
    plot_signed_delta(
        select_curves(lin, ref, "n_total", fixed=("damping_law",)), ax[2], legend_key="n_total"
    )
    ax[2].set_title(f"{ref.get('damping_law')} law: system size", fontsize=8)
    plot_signed_delta(
        select_curves(lin, ref, "bin_height", fixed=("damping_law",)),
        ax[3],
        legend_key="bin_height",
    )
    ax[3].set_title(f"{ref.get('damping_law')} law: bin height (σ)", fontsize=8)
    plot_td_delta(
        results,
        ax[4],
        "amplitude",
        f"{ref.get('damping_law')}: time domain (markers), linear (dotted)",
    )
    plot_td_delta(results, ax[5], "law_seed", "largest A: laws and seeds")
    fails = results.table("linear_ensemble")
    if not fails.empty and "n_seeds" in fails:
        gone = fails[(fails["n_seeds"] == 0) & (fails["n_failed"] > 0)]
        if not gone.empty:
            phis = ", ".join(sorted({f"{v:g}" for v in gone["phi"]}))
            ax[1].text(
                0.98,
                0.03,
                f"φ = {phis}: no jammed packing",
                transform=ax[1].transAxes,
                ha="right",
                fontsize=6.5,
                color="C3",
            )
    paths.append(_save(fig, out / "delta_signed.png"))

    by_law = {
        law: select_curves(lin, {**ref, "damping_law": law}, "phi", fixed=("damping_law",))
        for law in _LAWS
    }
    laws = [law for law in _LAWS if by_law[law]]
    n_rows = len(laws) + 1
    fig, axes = new_figure(n_rows, 1, width=6.0, height=1.45 * n_rows + 0.6)
    for a, law in zip(axes.flat, laws, strict=False):
        sel = by_law[law]
        plot_slope_map(sel, "phi", a)
        c0 = sel[0][1]
        a.set_title(f"{law} law, N = {c0['n_total']} (pale: Δ < 0; dots: sign changes)", fontsize=8)
    plot_slope_map(
        select_curves(lin, ref, "n_total", fixed=("damping_law",)), "n_total", axes.flat[len(laws)]
    )
    axes.flat[len(laws)].set_title(
        f"{ref.get('damping_law')} law, φ = {ref.get('phi')}: size", fontsize=8
    )
    paths.append(_save(fig, out / "slope_map.png"))

    fig, axes = new_figure(1, 3, width=8.4, height=3.0)
    for a, law in zip(axes.flat, _LAWS, strict=True):
        plot_slope_seeds(results, law, a)
    paths.append(_save(fig, out / "slope_seeds.png"))

    fig, axes = new_figure(1, 3, width=7.6, height=2.8)
    for a, law in zip(axes.flat, _LAWS, strict=True):
        plot_flow_curves(results, law, a)
    paths.append(_save(fig, out / "flow_curves.png"))

    fig, axes = new_figure(1, 2, width=7.0, height=2.8)
    plot_gap_scaling(results, "contact", axes[0, 0])
    plot_damping_scaling(results, "contact", axes[0, 1])
    paths.append(_save(fig, out / "scaling.png"))

    fig, axes = new_figure(2, 4, width=8.4, height=4.6)
    taus = results.spec.analysis.taus
    wd = f"omega_d_tau{max(taus):g}" if taus else "omega_d"
    for j, q in enumerate(("n", "omega_p", "omega_0", wd)):
        plot_crossovers(results, "phi", q, axes[0, j])
        plot_crossovers(results, "n_total", q, axes[1, j])
    _legend(axes[0, 0], fontsize=6)
    paths.append(_save(fig, out / "crossovers.png"))

    if has_sizes(results.table("finite_size")):
        fig, axes = new_figure(2, 3, width=9.6, height=5.6)
        plot_finite_size(results, list(axes.flat))
        paths.append(_save(fig, out / "finite_size.png"))
    return paths
