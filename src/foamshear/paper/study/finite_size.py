"""The finite-size part of the phase study: ω_p, ω_d, ω₀, n and G₀ against the gap L_y.

The scans of the reference configuration (the paper's law, φ and b*, aspect ratio 1, bins of 4σ)
that differ only in N_t and the seed, and the time-domain curves of the same family, are reduced
to one row per size (`finite_size_table`); each quantity is fitted by a power law of L_y
(`power_law_fit`), and the size from which it no longer moves is found by a rule fixed before
the runs (`settled_size`).  `finite_size_tables` does both for a study's tables.

The rule of `settled_size`: with the seed mean q_j and standard deviation s_j at the sizes
L_1 < … < L_K (sizes where q is determined for fewer than two seeds are left out), q no longer
moves from L_k on if every size L_j ≥ L_k has |q_j − q_K| ≤ √(s_j² + s_K²), the spread of the
difference of one seed at each size; L_k is the smallest such size below L_K.  Where only L_K
itself qualifies, q is still moving at the largest gap.  The frequencies enter the rule as the
products ω L_y, the quantities that a 1/L_y law keeps constant.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from foamshear.paper.reference import PAPER_CONFIG

__all__ = [
    "FINITE_SIZE_QUANTITIES",
    "LARGE_GAP",
    "PowerLawFit",
    "Quantity",
    "SettledSize",
    "finite_size_fits",
    "finite_size_table",
    "finite_size_tables",
    "has_sizes",
    "power_law_fit",
    "settled_size",
]

_NAN = math.nan


@dataclass(frozen=True)
class Quantity:
    """One quantity of the finite-size table.

    Attributes
    ----------
    name : str
        Its name in the tables (``<name>_mean``, ``<name>_std``, ``<name>_count``).
    column : str
        Its column in the study's per-scan or per-curve tables.
    label : str
        Text for tables and figure axes.
    unit : str
        Its unit.
    expected : float
        The exponent of L_y that the quantity is compared with (−1 for a frequency of the gap).
    scaled : bool
        A frequency: the table also holds ω L_y [σ/τ] (``<name>_Ly_*``), the quantity the
        settling rule is applied to.
    """

    name: str
    column: str
    label: str
    unit: str
    expected: float
    scaled: bool


#: The quantities against L_y; ω_d is the study's largest profile tolerance (set by the caller).
FINITE_SIZE_QUANTITIES = (
    Quantity("omega_p", "omega_p", "ω_p", "1/τ", -1.0, True),
    Quantity("omega_d", "omega_d_tau0.1", "ω_d (τ = 0.1)", "1/τ", -1.0, True),
    Quantity("omega_0", "omega_0", "ω₀ (Δ: − → +)", "1/τ", -1.0, True),
    Quantity("n", "n", "n", "1", 0.0, False),
    Quantity("G0", "G0", "G₀ = G′(ω_min)", "ε/σ²", 0.0, False),
)
#: Gap [σ] from which the second power-law fit starts (the larger half of the sizes).
LARGE_GAP = 70.0
#: A measured exponent is consistent with the expected one if within this many standard errors.
_N_ERR = 2.0
#: Reference configuration of the family apart from the paper's law, φ and b*.
_FAMILY = {"aspect": 1.0, "bin_height": 4.0, "size_ratio": 2.0}


@dataclass(frozen=True)
class PowerLawFit:
    """q = C L_y^p by least squares of ln q on ln L_y over every seed value.

    Attributes
    ----------
    exponent, exponent_err : float
        p and its standard error (NaN with fewer than three points or two sizes).
    prefactor : float
        C [unit of q · σ^−p].
    n_points, n_sizes : int
        Seed values and distinct sizes used (finite, positive).
    ly_min, ly_max : float
        Range of L_y [σ] used.
    """

    exponent: float
    exponent_err: float
    prefactor: float
    n_points: int
    n_sizes: int
    ly_min: float
    ly_max: float

    def consistent_with(self, expected: float) -> str:
        """ "yes" if |p − expected| ≤ 2 standard errors, "no" if not, "undetermined" if the
        exponent or its error is not finite."""
        if not (math.isfinite(self.exponent) and math.isfinite(self.exponent_err)):
            return "undetermined"
        return "yes" if abs(self.exponent - expected) <= _N_ERR * self.exponent_err else "no"


def power_law_fit(ly: Sequence[float] | np.ndarray, q: Sequence[float] | np.ndarray) -> PowerLawFit:
    """Fit q = C L_y^p to the points (L_y [σ], q) with q finite and positive.

    Parameters
    ----------
    ly : array_like
        Gap of each point [σ] (one point per seed and size).
    q : array_like
        The quantity at each point (NaN: not determined, left out).

    Returns
    -------
    PowerLawFit
    """
    x = np.asarray(ly, dtype=float)
    y = np.asarray(q, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    x, y = np.log(x[ok]), np.log(y[ok])
    n_sizes = int(np.unique(np.round(x, 9)).size)
    lo = float(np.exp(x.min())) if x.size else _NAN
    hi = float(np.exp(x.max())) if x.size else _NAN
    if x.size < 3 or n_sizes < 2:
        return PowerLawFit(_NAN, _NAN, _NAN, int(x.size), n_sizes, lo, hi)
    A = np.column_stack([x, np.ones_like(x)])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ coef
    dof = x.size - 2
    s2 = float(resid @ resid) / dof if dof > 0 else _NAN
    cov = s2 * np.linalg.inv(A.T @ A)
    return PowerLawFit(
        exponent=float(coef[0]),
        exponent_err=float(math.sqrt(cov[0, 0])) if math.isfinite(cov[0, 0]) else _NAN,
        prefactor=float(math.exp(coef[1])),
        n_points=int(x.size),
        n_sizes=n_sizes,
        ly_min=lo,
        ly_max=hi,
    )


@dataclass(frozen=True)
class SettledSize:
    """The result of the settling rule (module docstring).

    Attributes
    ----------
    ly : float
        The smallest gap [σ] from which the quantity no longer moves (NaN if none).
    n_total : float
        N_t of that size (NaN if none).
    value, spread : float
        Mean and standard deviation of the seed values at the sizes from ``ly`` on.
    status : str
        "settled", "still moving at the largest gap", or why the rule could not be applied.
    """

    ly: float
    n_total: float
    value: float
    spread: float
    status: str


def settled_size(
    ly: Sequence[float] | np.ndarray,
    mean: Sequence[float] | np.ndarray,
    std: Sequence[float] | np.ndarray,
    count: Sequence[float] | np.ndarray,
    n_total: Sequence[float] | np.ndarray | None = None,
    seed_values: Sequence[Sequence[float]] | None = None,
) -> SettledSize:
    """The size from which a quantity no longer moves within its seed spread.

    Parameters
    ----------
    ly, mean, std, count : array_like
        Per size: the gap [σ], the seed mean and standard deviation of the quantity and the
        number of seeds where it is determined.
    n_total : array_like, optional
        N_t of each size (reported).
    seed_values : sequence of sequences, optional
        The seed values at each size, for the pooled ``value`` and ``spread`` (else the mean
        and standard deviation of the size means).

    Returns
    -------
    SettledSize
    """
    L = np.asarray(ly, dtype=float)
    m = np.asarray(mean, dtype=float)
    s = np.asarray(std, dtype=float)
    c = np.asarray(count, dtype=float)
    nt = np.full(L.shape, _NAN) if n_total is None else np.asarray(n_total, dtype=float)
    use = np.isfinite(L) & np.isfinite(m) & np.isfinite(s) & (c >= 2)
    idx = np.flatnonzero(use)
    idx = idx[np.argsort(L[idx])]
    if idx.size < 2:
        return SettledSize(_NAN, _NAN, _NAN, _NAN, "fewer than two sizes with two seeds")
    K = idx[-1]
    within = np.abs(m[idx] - m[K]) <= np.sqrt(s[idx] ** 2 + s[K] ** 2)
    first = idx.size - 1
    while first > 0 and within[first - 1]:
        first -= 1
    if first == idx.size - 1:
        return SettledSize(_NAN, _NAN, _NAN, _NAN, "still moving at the largest gap")
    chosen = idx[first:]
    if seed_values is not None:
        pooled = np.concatenate([np.asarray(seed_values[i], dtype=float) for i in chosen])
        pooled = pooled[np.isfinite(pooled)]
    else:
        pooled = m[chosen]
    k = idx[first]
    return SettledSize(
        ly=float(L[k]),
        n_total=float(nt[k]),
        value=float(pooled.mean()),
        spread=float(pooled.std(ddof=1)) if pooled.size >= 2 else _NAN,
        status="settled",
    )


def _family(table: pd.DataFrame, config: Mapping[str, Any]) -> pd.DataFrame:
    """Rows of ``table`` in the reference configuration (any N_t and seed)."""
    if table.empty:
        return table
    sel = np.ones(len(table), dtype=bool)
    for k, v in config.items():
        if k not in table:
            continue
        col = table[k]
        if isinstance(v, str):
            sel &= np.asarray(col.astype(str) == v)
        else:
            sel &= np.isclose(pd.to_numeric(col, errors="coerce").to_numpy(float), float(v))
    return table[sel]


def _status(values: np.ndarray, reasons: Sequence[Any], what: str) -> str:
    """ "" when every seed has a value; else "k/N: <commonest reason>"."""
    missing = [str(r) for v, r in zip(values, reasons, strict=True) if not math.isfinite(v)]
    if not missing:
        return ""
    words = [r for r in missing if r and r != "nan"] or [what]
    common = max(set(words), key=words.count)
    return f"{len(values) - len(missing)}/{len(values)}: {common}"


def _reasons(rows: pd.DataFrame, q: Quantity) -> list[Any]:
    if q.name in ("omega_p", "n") and "fit_status" in rows:
        return rows["fit_status"].tolist()
    if q.name == "omega_0":
        return ["no − → + sign change"] * len(rows)
    if q.name == "omega_d":
        # the static (lowest-ω) profile already below y/L_y by more than τ: ProfileShape's
        # "exceeded at the lowest omega"; else the profile never departs by τ in the sampled ω
        tau = float(q.column.removeprefix("omega_d_tau")) if "_tau" in q.column else _NAN
        below = (
            pd.to_numeric(rows["static_below"], errors="coerce").to_numpy(float)
            if "static_below" in rows
            else np.full(len(rows), _NAN)
        )
        return [
            "exceeded at the lowest ω" if b > tau else "not reached in the sampled ω" for b in below
        ]
    return ["undetermined"] * len(rows)


def finite_size_table(
    scans: pd.DataFrame,
    td_curves: pd.DataFrame | None = None,
    quantities: Sequence[Quantity] = FINITE_SIZE_QUANTITIES,
    config: Mapping[str, Any] | None = None,
    amplitude: float = 0.8,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One row per source and size of the finite-size family, and the per-seed values.

    Parameters
    ----------
    scans : DataFrame
        The study's ``linear_scans`` table (``n_total``, ``seed``, ``Ly``, ``status`` and the
        quantities' columns).
    td_curves : DataFrame, optional
        The study's ``td_curves`` table; the curves at ``amplitude`` [σ] enter as the source
        "time domain A=<amplitude>" (L_y from the linear scan of the same packing).
    quantities : sequence of Quantity
    config : mapping, optional
        The reference configuration (default: the paper's law, φ and b*, aspect 1, bins of 4σ,
        size ratio 2).
    amplitude : float
        Drive amplitude of the time-domain curves taken [σ].

    Returns
    -------
    table : DataFrame
        Per (``source``, ``n_total``): ``Ly`` [σ] (mean over seeds), ``n_seeds``, ``seeds`` and
        per quantity ``<q>_mean``, ``<q>_std``, ``<q>_count`` (seeds where determined),
        ``<q>_status`` ("" or "k/N: reason"), and for frequencies ``<q>_Ly_mean``, ``<q>_Ly_std``
        [σ/τ].
    seeds : DataFrame
        Per (``source``, ``n_total``, ``seed``): ``Ly`` and every quantity (and ``<q>_Ly``).
    """
    conf = {
        **_FAMILY,
        **{k: PAPER_CONFIG[k] for k in ("phi", "damping", "damping_law")},
        **(config or {}),
    }
    conf.pop("n_total", None)
    lin = _family(scans, conf)
    if not lin.empty:
        lin = lin[lin["status"] == "complete"]
    parts = [("linear response", lin)]
    if td_curves is not None and not td_curves.empty and "amplitude" in td_curves:
        td = _family(td_curves, conf)
        td = td[np.isclose(td["amplitude"].astype(float), amplitude)].copy()
        has_ly = not lin.empty and "Ly" in lin
        ly_of = (
            {(int(r["n_total"]), int(r["seed"])): float(r["Ly"]) for _, r in lin.iterrows()}
            if has_ly
            else {}
        )
        by_n = lin.groupby("n_total")["Ly"].mean().to_dict() if has_ly else {}
        td["Ly"] = [
            ly_of.get((int(n), int(s)), by_n.get(int(n), _NAN))
            for n, s in zip(td["n_total"], td["seed"], strict=True)
        ]
        parts.append((f"time domain A={amplitude:g}", td))
    rows, seed_rows = [], []
    for source, part in parts:
        if part.empty:
            continue
        for n_total, grp in part.groupby("n_total", sort=True):
            grp = grp.sort_values("seed")
            ly = pd.to_numeric(grp.get("Ly"), errors="coerce").to_numpy(float)
            row: dict[str, Any] = {
                "source": source,
                "n_total": int(n_total),
                "Ly": float(np.nanmean(ly)) if np.any(np.isfinite(ly)) else _NAN,
                "n_seeds": len(grp),
                "seeds": ",".join(str(int(s)) for s in grp["seed"]),
            }
            per_seed = [
                {"source": source, "n_total": int(n_total), "seed": int(s), "Ly": float(v)}
                for s, v in zip(grp["seed"], ly, strict=True)
            ]
            for q in quantities:
                v = (
                    pd.to_numeric(grp[q.column], errors="coerce").to_numpy(float)
                    if q.column in grp
                    else np.full(len(grp), _NAN)
                )
                fin = v[np.isfinite(v)]
                row[f"{q.name}_mean"] = float(fin.mean()) if fin.size else _NAN
                row[f"{q.name}_std"] = float(fin.std(ddof=1)) if fin.size >= 2 else _NAN
                row[f"{q.name}_count"] = int(fin.size)
                row[f"{q.name}_status"] = _status(v, _reasons(grp, q), "undetermined")
                for d, x in zip(per_seed, v, strict=True):
                    d[q.name] = float(x)
                if q.scaled:
                    p = v * ly
                    pf = p[np.isfinite(p)]
                    row[f"{q.name}_Ly_mean"] = float(pf.mean()) if pf.size else _NAN
                    row[f"{q.name}_Ly_std"] = float(pf.std(ddof=1)) if pf.size >= 2 else _NAN
                    for d, x in zip(per_seed, p, strict=True):
                        d[f"{q.name}_Ly"] = float(x)
            rows.append(row)
            seed_rows.extend(per_seed)
    return pd.DataFrame(rows), pd.DataFrame(seed_rows)


def finite_size_fits(
    table: pd.DataFrame,
    seeds: pd.DataFrame,
    quantities: Sequence[Quantity] = FINITE_SIZE_QUANTITIES,
    large_gap: float = LARGE_GAP,
) -> pd.DataFrame:
    """Power-law fits against L_y and the settling rule, per source and quantity.

    Returns
    -------
    DataFrame
        Per (``source``, ``quantity``): ``label``, ``unit``, ``expected`` exponent, the fit over
        every size (``exponent``, ``exponent_err``, ``prefactor``, ``n_points``, ``n_sizes``,
        ``ly_min``, ``ly_max``, ``consistent``: "yes"/"no"/"undetermined" at 2 standard errors)
        and over L_y ≥ ``large_gap`` (``large_*``), and the settling rule on the quantity (on
        ω L_y for a frequency): ``settled_ly``, ``settled_n_total``, ``settled_value``,
        ``settled_spread``, ``settled_status``, ``settled_on`` (the settled column).
    """
    rows = []
    if table.empty:
        return pd.DataFrame()
    for source, tab in table.groupby("source", sort=False):
        sd = seeds[seeds["source"] == source]
        tab = tab.sort_values("Ly")
        for q in quantities:
            if q.name not in sd:
                continue
            ly, v = sd["Ly"].to_numpy(float), sd[q.name].to_numpy(float)
            fit = power_law_fit(ly, v)
            big = ly >= large_gap
            large = power_law_fit(ly[big], v[big])
            on = f"{q.name}_Ly" if q.scaled else q.name
            vals = [
                sd.loc[sd["n_total"] == n, on].to_numpy(float) for n in tab["n_total"].to_numpy()
            ]
            st = settled_size(
                tab["Ly"].to_numpy(float),
                tab[f"{on}_mean"].to_numpy(float),
                tab[f"{on}_std"].to_numpy(float),
                [np.isfinite(x).sum() for x in vals],
                tab["n_total"].to_numpy(float),
                vals,
            )
            rows.append(
                {
                    "source": source,
                    "quantity": q.name,
                    "label": q.label,
                    "unit": q.unit,
                    "expected": q.expected,
                    "exponent": fit.exponent,
                    "exponent_err": fit.exponent_err,
                    "prefactor": fit.prefactor,
                    "n_points": fit.n_points,
                    "n_sizes": fit.n_sizes,
                    "ly_min": fit.ly_min,
                    "ly_max": fit.ly_max,
                    "consistent": fit.consistent_with(q.expected),
                    "large_exponent": large.exponent,
                    "large_exponent_err": large.exponent_err,
                    "large_n_sizes": large.n_sizes,
                    "large_consistent": large.consistent_with(q.expected),
                    "settled_on": on,
                    "settled_ly": st.ly,
                    "settled_n_total": st.n_total,
                    "settled_value": st.value,
                    "settled_spread": st.spread,
                    "settled_status": st.status,
                }
            )
    return pd.DataFrame(rows)


def finite_size_tables(
    scans: pd.DataFrame,
    td_curves: pd.DataFrame | None = None,
    taus: Sequence[float] = (),
) -> dict[str, pd.DataFrame]:
    """The finite-size tables of a study: ``finite_size`` (per source and size),
    ``finite_size_seeds`` (per seed) and ``finite_size_fits`` (per quantity).

    ``taus``: the study's profile tolerances; ω_d is taken at the largest (as the study's
    scaling figure), or the default of `FINITE_SIZE_QUANTITIES` if empty.
    """
    qs = list(FINITE_SIZE_QUANTITIES)
    if taus:
        col = f"omega_d_tau{max(taus):g}"
        qs = [
            Quantity(q.name, col, f"ω_d (τ = {max(taus):g})", q.unit, q.expected, q.scaled)
            if q.name == "omega_d"
            else q
            for q in qs
        ]
    table, seeds = finite_size_table(scans, td_curves, qs)
    return {
        "finite_size": table,
        "finite_size_seeds": seeds,
        "finite_size_fits": finite_size_fits(table, seeds, qs),
    }


def has_sizes(table: pd.DataFrame, source: str = "linear response") -> bool:
    """Whether a finite-size table holds at least two sizes of ``source`` (what a figure or a
    fit against L_y needs)."""
    if table.empty or "source" not in table:
        return False
    return int(table.loc[table["source"] == source, "n_total"].nunique()) >= 2
