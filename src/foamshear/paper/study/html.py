"""`study_summary_html`: a self-contained HTML fragment of a study (table + embedded figures)."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any

import pandas as pd

from foamshear.paper.study.finite_size import FINITE_SIZE_QUANTITIES, LARGE_GAP, has_sizes
from foamshear.paper.study.results import StudyResults

__all__ = [
    "SUMMARY_COLUMNS",
    "format_finite_size",
    "format_finite_size_fits",
    "format_summary",
    "study_summary_html",
    "summary_markdown",
]

#: Columns of the summary table shown in the fragment and in docs/study.md: (column, heading).
SUMMARY_COLUMNS = (
    ("source", "source"),
    ("label", "configuration"),
    ("n_seeds", "seeds"),
    ("pressure", "p (ε/σ²)"),
    ("n_rattlers", "rattlers"),
    ("omega_0", "ω₀ (Δ: − → +)"),
    ("Delta_min", "Δ_min (rad)"),
    ("n", "n"),
    ("n_seeds_in_range", "n in paper's range"),
    ("omega_p", "ω_p"),
    ("omega_d", "ω_d"),
    ("omega_d_tau0.1", "ω_d (τ=0.1)"),
    ("omega_d_qs", "ω_d (vs f₀)"),
    ("gamma_dot_c", "γ̇_c"),
    ("omega_p_over_omega_c", "ω_p/ω_c"),
    ("omega_d_over_omega_c", "ω_d/ω_c"),
    ("n_agrees", "n ≈ paper"),
    ("omega_p_agrees", "ω_p ≈ paper"),
)


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v == int(v) and abs(v) < 1e4 and abs(v) >= 1:
            return str(int(v))
        return f"{v:.{digits}g}"
    return str(v)


def _pm(v: Any, s: Any) -> str:
    a = _fmt(v)
    if a == "–":
        return a
    b = _fmt(s, 2)
    return a if b == "–" else f"{a} ± {b}"


def format_summary(summary: pd.DataFrame) -> pd.DataFrame:
    """The summary table as text cells (mean ± spread, "–" where not defined), `SUMMARY_COLUMNS`."""
    rows = []
    for _, r in summary.iterrows():
        get = r.get
        cells = {
            "source": _fmt(get("source")),
            "configuration": _fmt(get("label")),
            "seeds": _fmt(get("n_seeds")),
            "p (ε/σ²)": _fmt(get("pressure")),
            "rattlers": _fmt(get("n_rattlers")),
            "ω₀ (Δ: − → +)": _pm(get("omega_0"), get("omega_0_std")),
            "Δ_min (rad)": _fmt(get("Delta_min")),
            "n": _pm(get("n"), get("n_spread")) + _of(get("n_count"), get("n_seeds")),
            "n in paper's range": _of(get("n_seeds_in_range"), get("n_seeds"), always=True),
            "ω_p": _pm(get("omega_p"), get("omega_p_std")) + _of(get("n_count"), get("n_seeds")),
            "ω_d": _pm(get("omega_d"), get("omega_d_std"))
            + _of(get("omega_d_count"), get("n_seeds")),
            "ω_d (τ=0.1)": _pm(get("omega_d_tau0.1"), get("omega_d_tau0.1_std")),
            "ω_d (vs f₀)": _pm(get("omega_d_qs"), get("omega_d_qs_std")),
            "γ̇_c": _fmt(get("gamma_dot_c")),
            "ω_p/ω_c": _fmt(get("omega_p_over_omega_c")),
            "ω_d/ω_c": _fmt(get("omega_d_over_omega_c")),
            "n ≈ paper": _fmt(_verdict(get("n_agrees"))),
            "ω_p ≈ paper": _fmt(_verdict(get("omega_p_agrees"))),
        }
        rows.append(cells)
    return pd.DataFrame(rows, columns=[h for _, h in SUMMARY_COLUMNS])


def _of(count: Any, total: Any, always: bool = False) -> str:
    """ " [k/N]" when a mean over seeds uses k < N of them (or ``always``); "" otherwise."""
    try:
        k, n = int(count), int(total)
    except (TypeError, ValueError):
        return ""
    if n <= 1 or (k >= n and not always):
        return "" if not always else ("–" if n <= 1 else f"{k}/{n}")
    return f"{k}/{n}" if always else f" [{k}/{n}]"


def _verdict(v: Any) -> str | None:
    """The agreement verdict of a summary cell ("agrees", "disagrees", "undetermined"), None
    where nothing is compared (the paper's own row)."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return None
    return str(v)


def _fs_cell(r: pd.Series, col: str, name: str) -> str:
    """Mean ± std over seeds with " [k/N]" where some seeds are undetermined, or the reason
    ("0/3: not bracketed ...") where none is determined."""
    n = r.get("n_seeds")
    k = r.get(f"{name}_count")
    if k is not None and not pd.isna(k) and int(k) == 0:
        why = str(r.get(f"{name}_status", "") or "undetermined")
        return why if why != "nan" else "undetermined"
    return _pm(r.get(f"{col}_mean"), r.get(f"{col}_std")) + _of(k, n)


def format_finite_size(table: pd.DataFrame) -> pd.DataFrame:
    """The finite-size table (`foamshear.paper.study.finite_size.finite_size_table`) as text
    cells: per source and size, each quantity (and ω L_y for a frequency) as mean ± std."""
    rows = []
    for _, r in table.sort_values(["source", "Ly"]).iterrows():
        cells = {
            "source": _fmt(r.get("source")),
            "N_t": _fmt(r.get("n_total")),
            "L_y (σ)": _fmt(r.get("Ly")),
            "seeds": _fmt(r.get("n_seeds")),
        }
        for q in FINITE_SIZE_QUANTITIES:
            cells[q.label.split(" (")[0].split(" =")[0]] = _fs_cell(r, q.name, q.name)
            if q.scaled:
                head = q.label.split(" (")[0] + " L_y"
                cells[head] = _fs_cell(r, f"{q.name}_Ly", q.name)
        rows.append(cells)
    return pd.DataFrame(rows)


def format_finite_size_fits(fits: pd.DataFrame) -> pd.DataFrame:
    """The finite-size fits as text cells: the exponent of L_y over every size and over the
    large gaps, whether it is the expected one, and the gap from which the quantity settles."""
    rows = []
    for _, r in fits.iterrows():
        on = "ω L_y" if str(r.get("settled_on", "")).endswith("_Ly") else "itself"
        settled = (
            f"{_fmt(r.get('settled_ly'))}σ (N_t {_fmt(r.get('settled_n_total'))})"
            if str(r.get("settled_status")) == "settled"
            else str(r.get("settled_status"))
        )
        rows.append(
            {
                "source": _fmt(r.get("source")),
                "quantity": _fmt(r.get("label")),
                "exponent of L_y (all sizes)": _pm(r.get("exponent"), r.get("exponent_err"))
                + f" ({_fmt(r.get('n_sizes'))} sizes)",
                "law tested": "1/L_y" if float(r.get("expected", 0.0)) == -1.0 else "constant",
                "holds (2 s.e.)": _fmt(r.get("consistent")),
                f"exponent (L_y ≥ {LARGE_GAP:g}σ)": _pm(
                    r.get("large_exponent"), r.get("large_exponent_err")
                )
                + f" ({_fmt(r.get('large_n_sizes'))} sizes)",
                "holds there": _fmt(r.get("large_consistent")),
                "settled on": on,
                "no longer moves from": settled,
                "value from there": _pm(r.get("settled_value"), r.get("settled_spread")),
            }
        )
    return pd.DataFrame(rows)


def _table_html(df: pd.DataFrame) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in row) + "</tr>"
        for row in df.itertuples(index=False)
    )
    return f'<table class="study-table"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def study_summary_html(results: StudyResults) -> str:
    """A self-contained HTML fragment: the study's summary table, its flow-curve table and its
    PNG figures embedded as base64 data URIs (no external files, no scripts).

    Parameters
    ----------
    results : StudyResults
        From `foamshear.paper.study.run_study` or `StudyResults.load`.

    Returns
    -------
    str
        One ``<section class="foamshear-study">`` element.
    """
    spec = results.spec
    parts = [
        '<section class="foamshear-study">',
        "<style>.study-table{border-collapse:collapse;font-size:12px}"
        ".study-table td,.study-table th{border:1px solid #bbb;padding:2px 5px}"
        ".foamshear-study figure{margin:8px 0}</style>",
        f"<h2>{html.escape(spec.name)} (preset {html.escape(spec.preset)})</h2>",
    ]
    if spec.description:
        parts.append(f"<p>{html.escape(spec.description)}</p>")
    a = spec.analysis
    parts.append(
        "<p>ω_p and n: sharp broken power law with the high-frequency slope fixed to "
        f"m = {a.m:g}, fitted to the Δ &gt; 0 points with {a.fit_range[0]:g} ≤ ω ≤ "
        f"{a.fit_range[1]:g} (1/τ); ω₀: highest frequency where Δ goes from negative to positive; "
        f"ω_d: profile below y/L_y by more than τ = {a.tau:g} (and 0.1), or below the lowest-ω "
        f"profile f₀ by τ; γ̇_c: the 10 % rule on the {a.flow_n_high} "
        "highest-rate points of the wall-stress flow curve.  Mean ± standard deviation over seeds."
        "</p>"
    )
    summary = results.table("summary")
    if not summary.empty:
        parts.append(_table_html(format_summary(summary)))
    fs = results.table("finite_size")
    if has_sizes(fs):
        parts.append("<h3>Finite size: against the gap L_y</h3>")
        parts.append(
            "<p>Contact law at the reference packing, aspect ratio 1; mean ± standard deviation "
            "over seeds ([k/N]: determined for k of N seeds); ω L_y in σ/τ.  A quantity no "
            "longer moves from the smallest gap L_k such that every larger gap's mean lies "
            "within √(s_j² + s_K²) of the largest gap's (s: seed standard deviations).</p>"
        )
        parts.append(_table_html(format_finite_size(fs)))
        fits = results.table("finite_size_fits")
        if not fits.empty:
            parts.append(_table_html(format_finite_size_fits(fits)))
    flow = results.table("flow_curves")
    if not flow.empty:
        cols = [
            c
            for c in (
                "label",
                "form",
                "gamma_dot_c",
                "status",
                "alpha",
                "lowest_rate",
                "low_slope",
                "plateau",
                "hb_yield",
                "n_usable",
            )
            if c in flow
        ]
        f = flow[cols].copy()
        for c in cols:
            f[c] = [_fmt(v) for v in f[c]]
        parts.append("<h3>Flow curves</h3>")
        parts.append(_table_html(f))
    for png in results.figures:
        p = Path(png)
        if p.suffix.lower() != ".png" or not p.is_file():
            continue
        data = base64.b64encode(p.read_bytes()).decode("ascii")
        parts.append(
            f'<figure><img alt="{html.escape(p.stem)}" src="data:image/png;base64,{data}" '
            f'style="max-width:100%"><figcaption>{html.escape(p.stem)}</figcaption></figure>'
        )
    parts.append("</section>")
    return "\n".join(parts)


def _md(df: pd.DataFrame) -> str:
    head = "| " + " | ".join(str(c) for c in df.columns) + " |"
    rule = "|" + "|".join(" --- " for _ in df.columns) + "|"
    body = [
        "| " + " | ".join(str(v).replace("|", "/") for v in row) + " |"
        for row in df.itertuples(index=False)
    ]
    return "\n".join([head, rule, *body])


def _cells(df: pd.DataFrame, cols: list[tuple[str, str]]) -> pd.DataFrame:
    out = pd.DataFrame({h: [_fmt(v) for v in df[c]] for c, h in cols if c in df})
    return out


def summary_markdown(results: StudyResults) -> str:
    """The study's tables as Markdown (for docs/study.md): the summary, the sensitivity of n and
    ω_p to the fit (per configuration, means over seeds), the time domain against the linear
    response, the flow curves, and the packings (pressure, rattlers, unjammed ones)."""
    parts = []
    summary = results.table("summary")
    if not summary.empty:
        parts += ["### Summary", "", _md(format_summary(summary)), ""]
    ens = results.table("linear_ensemble")
    if not ens.empty:
        names = ["m_free", "smooth"] + [
            f"range_{r[0]:g}_{r[1]:g}" for r in results.spec.analysis.fit_ranges
        ]
        cols = [("label", "configuration"), ("n_mean", "n"), ("omega_p_mean", "ω_p")]
        for nm in names:
            cols += [(f"{nm}_n_mean", f"n [{nm}]"), (f"{nm}_omega_p_mean", f"ω_p [{nm}]")]
        done = ens[ens["n_seeds"] > 0]
        parts += [
            "### Sensitivity of n and ω_p to the construction (means over seeds)",
            "",
            _md(_cells(done, cols)),
            "",
        ]
    fs = results.table("finite_size")
    if has_sizes(fs):
        parts += ["### Finite size (gap L_y)", "", _md(format_finite_size(fs)), ""]
        fits = results.table("finite_size_fits")
        if not fits.empty:
            parts += [
                "### Finite size: power laws in L_y and the gap from which each number settles",
                "",
                _md(format_finite_size_fits(fits)),
                "",
            ]
    td = results.table("td_curves")
    if not td.empty:
        cols = [
            ("label", "time-domain curve"),
            ("n_omega", "ω points"),
            ("omega_0", "ω₀"),
            ("n", "n"),
            ("omega_p", "ω_p"),
            ("lr_omega_0", "ω₀ (linear)"),
            ("lr_n", "n (linear)"),
            ("lr_omega_p", "ω_p (linear)"),
            ("omega_d_tau0.1", "ω_d (τ=0.1)"),
            ("max_abs_diff_lr", "max|Δ−Δ_lin|"),
            ("t1_events", "T1"),
            ("wall_time_s", "wall (s)"),
        ]
        parts += ["### Time domain against the linear response", "", _md(_cells(td, cols)), ""]
    runs = results.table("td_runs")
    if not runs.empty:
        cols = [
            ("damping_law", "law"),
            ("seed", "seed"),
            ("amplitude", "A"),
            ("omega", "ω"),
            ("Delta", "Δ"),
            ("Delta_cycle_spread", "cycle spread"),
            ("Delta_lr", "Δ (linear)"),
            ("t1_events", "T1"),
            ("wall_time_s", "wall (s)"),
        ]
        parts += [
            "### Time-domain runs",
            "",
            _md(_cells(runs.sort_values(["damping_law", "seed", "amplitude", "omega"]), cols)),
            "",
        ]
    flow = results.table("flow_curves")
    if not flow.empty:
        cols = [
            ("label", "flow curve"),
            ("form", "stress"),
            ("gamma_dot_c", "γ̇_c"),
            ("status", "status"),
            ("bracket_low", "bracket low"),
            ("bracket_high", "bracket high"),
            ("alpha", "α"),
            ("lowest_rate", "lowest γ̇"),
            ("stress_at_lowest", "Σ there"),
            ("low_slope", "low-rate slope"),
            ("plateau", "plateau"),
            ("hb_yield", "HB Σ_y"),
            ("hb_n", "HB n"),
            ("n_usable", "points"),
            ("n_nonstationary", "non-stat."),
        ]
        parts += ["### Flow curves", "", _md(_cells(flow, cols)), ""]
    sens = results.table("flow_sensitivity")
    if not sens.empty:
        w = sens[sens["form"] == "wall"].pivot_table(
            index="label", columns="n_high", values="gamma_dot_c", aggfunc="first"
        )
        w.columns = [f"n_high={c}" for c in w.columns]
        w = w.reset_index()
        parts += [
            "### γ̇_c (wall stress) against the number of power-law points",
            "",
            _md(_cells(w, [(c, c) for c in w.columns])),
            "",
        ]
    pk = results.table("packings")
    if not pk.empty:
        pk = pk.copy()
        pk["unjammed"] = (
            pk.get("error", pd.Series([""] * len(pk)))
            .fillna("")
            .astype(str)
            .str.contains("unjammed")
        )
        g = pk.groupby(["n_total", "phi", "aspect"], as_index=False).agg(
            seeds=("seed", "count"),
            made=("status", lambda s: int((s == "complete").sum())),
            unjammed=("unjammed", "sum"),
            pressure=("pressure", "mean"),
            pressure_min=("pressure", "min"),
            pressure_max=("pressure", "max"),
            rattlers=("n_rattlers", "mean"),
        )
        parts += [
            "### Packings (distance to jamming)",
            "",
            _md(_cells(g, [(c, c) for c in g.columns])),
            "",
        ]
    return "\n".join(parts)
