"""The study's analysis: from the store's records to tables (pandas) and curves (plain arrays).

Three families of records, each analysed by fixed rules
(`foamshear.paper.study.spec.AnalysisConfig`):

* **linear scans** (`linear_tables`): per scan the signed Δ(ω), its sign changes, local slope and
  the paper's construction of ω_p and n (`foamshear.paper.study.phase.phase_metrics`), ω_d from the
  normalised profiles (`foamshear.analysis.ProfileShape`); per configuration (all parameters but
  the seed) the ensemble mean and spread over seeds, and the same metrics of the mean Δ(ω);
* **time-domain runs** (`timedomain_tables`): Δ of each run
  (`foamshear.workflow.tasks.analyse_run`), the linear response of the same packing at the same
  ω beside it, and per curve (all parameters but ω) the metrics of the time-domain Δ(ω) and its
  ω_d;
* **steady runs** (`flow_tables`): flow curves Σ(γ̇) for three stress forms — the wall stress
  (``wall``: −F_top,x/L_x), the total virial σ_xy (``xy``: flux of x-momentum across horizontal
  planes, the one the walls feel) and σ_yx (``yx``) — γ̇_c by the 10 % rule
  (`foamshear.analysis.FlowCurve`), its dependence on the number of power-law points, a
  Herschel–Bulkley fit and the low-rate plateau test.

`summary_table` joins them into one row per configuration beside the paper's values.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from foamshear.analysis import FlowCurve, ProfileShape, block_average
from foamshear.paper.reference import PAPER_CONFIG, SIMULATION
from foamshear.paper.study.phase import local_log_slope, phase_metrics
from foamshear.paper.study.spec import AnalysisConfig
from foamshear.workflow.store import Store
from foamshear.workflow.tasks import StatePoint

__all__ = [
    "CONFIG_KEYS",
    "STRESS_FORMS",
    "config_label",
    "flow_tables",
    "gap_scales",
    "linear_tables",
    "profile_shape",
    "summary_table",
    "timedomain_tables",
]

#: Parameters that define a configuration of a linear scan (the seed is the ensemble axis).
CONFIG_KEYS = ("n_total", "phi", "size_ratio", "aspect", "damping", "damping_law", "bin_height")
#: Stress forms of the flow curves: name → meaning.
STRESS_FORMS = {
    "wall": "-F_top,x/L_x, the stress the driven wall feels",
    "xy": "total virial sigma_xy (elastic + dissipative + kinetic), flux of x-momentum",
    "yx": "total virial sigma_yx",
}
_NAN = math.nan


def config_label(row: dict[str, Any] | pd.Series) -> str:
    """Short text of a configuration, e.g. ``contact φ=0.86 N=1280 b*=2``; non-default
    aspect ratio, bin height and size ratio are added."""
    parts = [
        str(row["damping_law"]),
        f"φ={float(row['phi']):g}",
        f"N={int(row['n_total'])}",
        f"b*={float(row['damping']):g}",
    ]
    if float(row.get("aspect", 1.0)) != 1.0:
        parts.append(f"Lx/Ly={float(row['aspect']):g}")
    if float(row.get("bin_height", 4.0)) != 4.0:
        parts.append(f"bin={float(row['bin_height']):g}σ")
    if float(row.get("size_ratio", 2.0)) != 2.0:
        parts.append(f"r={float(row['size_ratio']):g}")
    if "amplitude" in row and row["amplitude"] is not None and not pd.isna(row["amplitude"]):
        parts.append(f"A={float(row['amplitude']):g}")
    return " ".join(parts)


def _floats(values: Sequence[Any]) -> np.ndarray:
    return np.array([_NAN if v is None else float(v) for v in values], dtype=float)


def gap_scales(
    omega: np.ndarray,
    G_storage: np.ndarray,
    G_loss: np.ndarray,
    n_interior: int,
    Lx: float,
    Ly: float,
) -> dict[str, float]:
    """Kelvin–Voigt scales of a packing from its apparent modulus at the lowest frequency.

    With G₀ = G′(ω_min), η₀ = G″(ω_min)/ω_min (the gap's quasi-static modulus and viscosity,
    `foamshear.linear.response`), ρ = N_interior m/(L_x L_y):

        ω_s = √(G₀/ρ)/L_y,   ω_l = η₀/(ρ L_y²),   ω_p^KV = G₀/η₀   (the Kelvin–Voigt
    scales of the gap).

    Returns ``G0`` [ε/σ²], ``eta0`` [ετ/σ²], ``rho`` [m/σ²], ``omega_s``, ``omega_l``,
    ``omega_p_kv`` [1/τ] (NaN where G₀ or η₀ is not positive).
    """
    i = int(np.argmin(omega))
    G0, eta0 = float(G_storage[i]), float(G_loss[i]) / float(omega[i])
    rho = float(n_interior) / (float(Lx) * float(Ly))
    ok = G0 > 0 and eta0 > 0
    return {
        "G0": G0,
        "eta0": eta0,
        "rho": rho,
        "omega_s": math.sqrt(G0 / rho) / Ly if G0 > 0 else _NAN,
        "omega_l": eta0 / (rho * Ly**2) if eta0 > 0 else _NAN,
        "omega_p_kv": G0 / eta0 if ok else _NAN,
    }


def _tau_name(t: float) -> str:
    return f"omega_d_tau{t:g}"


def profile_shape(
    omega: np.ndarray,
    y_over: Sequence[Any],
    profiles: Sequence[Any],
    tau: float,
    taus: Sequence[float],
) -> dict[str, Any]:
    """ω_d at ``tau`` (and status), ω_d at each of ``taus`` (``omega_d_tau<t>``), the
    deviations of the lowest-ω profile from the linear one (``static_below`` = max(y/L_y − f),
    ``static_abs`` = max|f − y/L_y|: a quasi-static profile already below the line by more than
    τ makes ω_d "exceeded at the lowest omega"), and ``omega_d_qs``: the lowest ω at which f
    falls below the lowest-ω profile f₀ (not y/L_y) by more than τ.  NaN profiles are left out.

    Parameters
    ----------
    omega : ndarray
        The frequencies of the profiles [1/τ].
    y_over : sequence of float
        Bin heights y/L_y.
    profiles : sequence of sequence of float
        The amplitude profile f(y/L_y) of the interior at each ω (1 at the moving wall).
    tau : float
        The tolerance of ω_d.
    taus : sequence of float
        Further tolerances, each reported as ``omega_d_tau<t>``.

    Returns
    -------
    dict
        The entries above; ω in [1/τ].
    """
    out: dict[str, Any] = {
        "omega_d": _NAN,
        "omega_d_status": "too few profiles",
        "static_below": _NAN,
        "static_abs": _NAN,
        "omega_d_qs": _NAN,
        "omega_d_qs_status": "too few profiles",
        **{_tau_name(t): _NAN for t in taus},
    }
    rows = [(w, _floats(p)) for w, p in zip(omega, profiles, strict=True)]
    keep = [(w, p) for w, p in rows if p.size and np.all(np.isfinite(p))]
    if len(keep) < 2:
        return out
    ys = _floats(y_over)
    try:
        ps = ProfileShape(tau=tau, taus=tuple(taus)).compute_arrays(
            [w for w, _ in keep], ys, np.array([p for _, p in keep])
        )
    except ValueError as exc:
        out["omega_d_status"] = str(exc).splitlines()[0]
        return out
    out.update(
        omega_d=ps.omega_d,
        omega_d_status=ps.omega_d_status,
        static_below=float(ps.max_below[0]),
        static_abs=float(ps.max_abs_deviation[0]),
    )
    table = ps.tau_table
    for t in taus:
        out[_tau_name(t)] = float(table.loc[np.isclose(table["tau"], t), "omega_d"].iloc[0])
    # the same rule with the lowest-ω (quasi-static) profile f₀ in place of y/L_y: ω_d of the
    # departure from the packing's own static response (ProfileShape compares f with the
    # "reference heights" it is given)
    order = np.argsort([w for w, _ in keep])
    f0 = keep[int(order[0])][1]
    qs = ProfileShape(tau=tau, taus=(tau,)).compute_arrays(
        [w for w, _ in keep], f0, np.array([p for _, p in keep])
    )
    out.update(omega_d_qs=qs.omega_d, omega_d_qs_status=qs.omega_d_status)
    return out


def _variant_names(cfg: AnalysisConfig) -> list[str]:
    """Names of the sensitivity fits of `phase_metrics` for this analysis configuration."""
    return ["m_free", "smooth", *[f"range_{r[0]:g}_{r[1]:g}" for r in cfg.fit_ranges]]


# ------------------------------------------------------------------------------------------------
# Linear scans
# ------------------------------------------------------------------------------------------------
def linear_tables(
    store: Store, scans: Sequence[StatePoint], cfg: AnalysisConfig
) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, dict[str, Any]]]:
    """Per-scan and per-configuration tables, and the ensemble curves.

    Returns
    -------
    scans_table : DataFrame
        One row per scan: `CONFIG_KEYS`, ``seed``, ``groups``, ``status`` (of its record),
        ``error``, the packing's ``pressure``, ``n_rattlers``, ``energy_per_bubble``, and
        ``n_detached``, ``n_interior``, ``Ly``, ``wall_time_s``, the `PhaseMetrics` scalars
        (``omega_0``, ``Delta_min``, ``n``, ``omega_p``, ...), ``omega_d``, ``omega_d_status``.
    ensemble_table : DataFrame
        One row per configuration: ``label``, `CONFIG_KEYS`, ``groups``, ``n_seeds`` (complete
        scans), ``n_failed``, mean and std over seeds of ``pressure``, ``n_rattlers``, ``omega_0``,
        ``Delta_min``, ``n``, ``omega_p``, ``omega_d`` (and its variants) and of the sensitivity
        fits ``<variant>_n``, ``<variant>_omega_p`` (``*_mean``, ``*_std``) with the count of
        seeds where each is defined (``*_count``), the fraction of seeds with a sign change, and
        the metrics of the ensemble-mean Δ(ω) (``ens_*``).
    curves : dict
        Label → {``omega``, ``Delta_mean``, ``Delta_std``, ``Delta_seeds`` (list per seed),
        ``seeds``, ``slope_mean`` (local slope of the mean), ``slope_seeds``, config keys}.
    """
    rows = []
    arrays: dict[str, Any] = {}
    for scan in scans:
        base = {
            **{
                k: getattr(scan.packing, k, None)
                for k in ("n_total", "phi", "size_ratio", "aspect", "seed")
            },
            "damping": scan.run.damping,
            "damping_law": scan.run.damping_law,
            "bin_height": scan.run.bin_height,
            "groups": ",".join(scan.grids),
            "key": scan.key,
        }
        status = store.status(scan.key)
        row: dict[str, Any] = {**base, "status": status, "error": ""}
        if status != "complete":
            err = store.error(scan.key) or {}
            row["error"] = err.get("error", status)
            perr = store.error(scan.packing_key, "packings")
            if perr:
                row["error"] = perr.get("error", row["error"])
            rows.append(row)
            continue
        a = store.read_json(scan.key, "analysis.json")
        pa = a.get("packing_attrs", {})
        omega = _floats(a["omega"])
        Delta = _floats(a["Delta"])
        pm = phase_metrics(omega, Delta, cfg.fit_range, cfg.m, cfg.min_points, cfg.fit_ranges)
        shape = profile_shape(omega, a["y_over_Ly"], a["profile"], cfg.tau, cfg.taus)
        scales = gap_scales(
            omega, _floats(a["G_storage"]), _floats(a["G_loss"]), a["n_interior"], a["Lx"], a["Ly"]
        )
        sc = pm.scalars()
        for k in ("omega_0", "omega_p"):
            scales[f"{k}_over_omega_s"] = sc[k] / scales["omega_s"] if sc[k] is not None else _NAN
        tau_d = _tau_name(max(cfg.taus)) if cfg.taus else "omega_d"
        scales["omega_d_over_omega_s"] = shape.get(tau_d, _NAN) / scales["omega_s"]
        row.update(**scales)
        row.update(
            pressure=pa.get("pressure", _NAN),
            n_rattlers=pa.get("n_rattlers", _NAN),
            energy_per_bubble=pa.get("energy_per_bubble", _NAN),
            n_detached=a.get("n_detached"),
            n_interior=a.get("n_interior"),
            Ly=a.get("Ly"),
            wall_time_s=a.get("wall_time_s"),
            cpu_time_s=a.get("cpu_time_s"),
            **shape,
            **{
                k: v
                for k, v in sc.items()
                if k
                not in ("variants", "sign_changes", "sign_directions", "branch_jumps", "fit_range")
            },
            sign_changes=";".join(f"{v:.4g}" for v in sc["sign_changes"]),
            n_sign_changes=len(sc["sign_changes"]),
            branch_jumps=";".join(f"{v:.4g}" for v in sc["branch_jumps"]),
            **{f"{name}_{k}": v[k] for name, v in sc["variants"].items() for k in ("n", "omega_p")},
        )
        rows.append(row)
        arrays[scan.key] = (omega, Delta)
    table = pd.DataFrame(rows)
    stats = (
        "pressure",
        "n_rattlers",
        "omega_0",
        "Delta_min",
        "n",
        "omega_p",
        "omega_d",
        *[_tau_name(t) for t in cfg.taus],
        "static_below",
        "omega_d_qs",
        "Ly",
        "G0",
        "eta0",
        "omega_s",
        "omega_l",
        "omega_p_kv",
        "omega_0_over_omega_s",
        "omega_p_over_omega_s",
        "omega_d_over_omega_s",
        *[f"{name}_{k}" for name in _variant_names(cfg) for k in ("n", "omega_p")],
    )
    for col in stats:
        if col not in table:
            table[col] = _NAN
    table = table.astype({c: float for c in stats})
    ens_rows: list[dict[str, Any]] = []
    curves: dict[str, dict[str, Any]] = {}
    if table.empty:
        return table, pd.DataFrame(), curves
    for cfg_values, grp in table.groupby(list(CONFIG_KEYS), sort=True, dropna=False):
        conf = dict(zip(CONFIG_KEYS, cfg_values, strict=True))
        label = config_label(conf)
        done = grp[grp["status"] == "complete"]
        ens: dict[str, Any] = {
            "label": label,
            **conf,
            "groups": ",".join(sorted({g for s in grp["groups"] for g in s.split(",")})),
            "n_seeds": len(done),
            "n_failed": len(grp) - len(done),
            "failed_seeds": ",".join(str(s) for s in grp.loc[grp["status"] != "complete", "seed"]),
            "errors": "; ".join(sorted(set(grp.loc[grp["status"] != "complete", "error"]))),
        }
        for col in stats:
            v = done[col].to_numpy(dtype=float) if len(done) else np.array([])
            v = v[np.isfinite(v)]
            ens[f"{col}_mean"] = float(v.mean()) if v.size else _NAN
            ens[f"{col}_std"] = float(v.std(ddof=1)) if v.size >= 2 else _NAN
            ens[f"{col}_count"] = int(v.size)
        ens["fraction_with_sign_change"] = (
            float(np.mean(done["n_sign_changes"].to_numpy() > 0)) if len(done) else _NAN
        )
        if len(done):
            seeds = done["seed"].to_list()
            ws = [arrays[k][0] for k in done["key"]]
            same = all(w.shape == ws[0].shape and np.allclose(w, ws[0]) for w in ws)
            if same:
                omega = ws[0]
                D = np.array([arrays[k][1] for k in done["key"]])
                mean = np.nanmean(D, axis=0)
                std = (
                    np.nanstd(D, axis=0, ddof=1) if D.shape[0] >= 2 else np.full(omega.shape, _NAN)
                )
                pm = phase_metrics(omega, mean, cfg.fit_range, cfg.m, cfg.min_points)
                ens.update(
                    {
                        f"ens_{k}": v
                        for k, v in pm.scalars().items()
                        if k
                        in (
                            "omega_0",
                            "Delta_min",
                            "n",
                            "n_err",
                            "omega_p",
                            "omega_p_err",
                            "n_points_low",
                            "slope_low_min",
                            "slope_low_max",
                            "fit_status",
                        )
                    }
                )
                ens["ens_sign_changes"] = ";".join(f"{v:.4g}" for v in pm.sign_changes)
                curves[label] = {
                    **conf,
                    "omega": omega.tolist(),
                    "Delta_mean": mean.tolist(),
                    "Delta_std": std.tolist(),
                    "Delta_seeds": D.tolist(),
                    "seeds": seeds,
                    "slope_mean": local_log_slope(omega, mean).tolist(),
                    "slope_seeds": [local_log_slope(omega, d).tolist() for d in D],
                }
        ens_rows.append(ens)
    return table, pd.DataFrame(ens_rows), curves


# ------------------------------------------------------------------------------------------------
# Time-domain runs
# ------------------------------------------------------------------------------------------------
_TD_CURVE_KEYS = (
    "n_total",
    "phi",
    "size_ratio",
    "aspect",
    "seed",
    "damping",
    "damping_law",
    "amplitude",
    "bin_height",
    "cycles",
    "transient_cycles",
)


def timedomain_tables(
    store: Store, points: Sequence[StatePoint], cfg: AnalysisConfig, with_linear: bool = True
) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, dict[str, Any]]]:
    """Per-run and per-curve tables of the oscillatory points, and their curves.

    Parameters
    ----------
    store : Store
    points : sequence of StatePoint
        The sweep's points (steady ones are ignored).
    cfg : AnalysisConfig
    with_linear : bool
        Compute the linear response of each curve's packing at its ω (``Delta_lr``).

    Returns
    -------
    runs : DataFrame
        Per run: curve keys, ``omega``, ``status``, ``Delta``, ``Delta_err``,
        ``Delta_cycle_spread``, ``delta_bottom``, ``Delta_lr``, ``t1_events``, ``wall_time_s``,
        ``steps``.
    curves_table : DataFrame
        Per curve (all but ω): ``label``, the keys, ``n_omega``, the `PhaseMetrics` scalars of the
        time-domain Δ(ω) (with ``td_min_points``), ``omega_d``, and ``max_abs_diff_lr``
        (max |Δ_td − Δ_lr| over its ω), ``t1_events`` (sum), ``wall_time_s`` (sum).
    curves : dict
        Label → {``omega``, ``Delta``, ``Delta_err`` (within-bin rms, the paper's error bar),
        ``Delta_cycle_spread`` (std of Δ fitted cycle by cycle), ``Delta_lr``, keys}.
    """
    from foamshear.linear.response import linear_response
    from foamshear.model.packing import Packing

    rows = []
    for p in points:
        if p.protocol != "oscillatory":
            continue
        keys = {k: p.value(k) for k in _TD_CURVE_KEYS}
        row: dict[str, Any] = {
            **keys,
            "omega": p.value("omega"),
            "key": p.key,
            "packing_key": p.packing_key,
            "status": store.status(p.key),
        }
        if row["status"] == "complete":
            a = store.read_json(p.key, "analysis.json")
            prov = store.read_json(p.key, "provenance.json")
            tp = a.get("total_phase", {})
            row.update(
                Delta=tp.get("Delta"),
                Delta_err=tp.get("Delta_err"),
                Delta_cycle_spread=tp.get("Delta_cycle_spread"),
                delta_bottom=tp.get("delta_bottom"),
                t1_events=a.get("t1_events"),
                wall_time_s=prov.get("wall_time_s"),
                steps=prov.get("steps"),
                profile=a.get("profile", {}).get("profile"),
                y_over_Ly=a.get("profile", {}).get("y_over_Ly"),
                analysis_error=a.get("error", ""),
            )
        else:
            err = store.error(p.key) or {}
            row["error"] = err.get("error", row["status"])
        rows.append(row)
    runs = pd.DataFrame(rows)
    if runs.empty:
        return runs, pd.DataFrame(), {}
    for col in ("Delta", "Delta_err", "Delta_cycle_spread", "t1_events", "wall_time_s"):
        if col not in runs:
            runs[col] = _NAN
    runs["Delta_lr"] = _NAN
    curve_rows, curves = [], {}
    for values, grp in runs.groupby(list(_TD_CURVE_KEYS), sort=True, dropna=False):
        keys = dict(zip(_TD_CURVE_KEYS, values, strict=True))
        label = config_label(keys) + f" seed={int(keys['seed'])}"
        done = grp[grp["status"] == "complete"].sort_values("omega")
        w = done["omega"].to_numpy(float)
        D = done["Delta"].to_numpy(float)
        lr_vals = np.full(w.shape, _NAN)
        if (
            with_linear
            and w.size
            and store.status(done["packing_key"].iloc[0], "packings") == "complete"
        ):
            pk = Packing.load(store.packing_dir(done["packing_key"].iloc[0]) / "packing.gsd")
            lr = linear_response(
                pk,
                w,
                damping=float(keys["damping"]),
                damping_law=str(keys["damping_law"]),
                bin_height=float(keys["bin_height"]),
                particles=False,
            )
            lr_vals = lr.Delta
            runs.loc[done.index, "Delta_lr"] = lr_vals
        crow: dict[str, Any] = {
            "label": label,
            **keys,
            "n_omega": int(w.size),
            "n_failed": int(len(grp) - len(done)),
        }
        if w.size >= 2:
            pm = phase_metrics(w, D, cfg.fit_range, cfg.m, cfg.td_min_points)
            sc = pm.scalars()
            crow.update(
                {
                    k: v
                    for k, v in sc.items()
                    if k
                    not in (
                        "variants",
                        "sign_changes",
                        "sign_directions",
                        "branch_jumps",
                        "fit_range",
                    )
                }
            )
            crow["sign_changes"] = ";".join(f"{v:.4g}" for v in sc["sign_changes"])
            crow.update(
                profile_shape(
                    w, done["y_over_Ly"].iloc[0], done["profile"].to_list(), cfg.tau, cfg.taus
                )
            )
            if w.size >= 2 and np.any(np.isfinite(lr_vals)):
                pml = phase_metrics(w, lr_vals, cfg.fit_range, cfg.m, cfg.td_min_points)
                crow.update(lr_n=pml.n, lr_omega_p=pml.omega_p, lr_omega_0=pml.omega_0)
        diff = np.abs(D - lr_vals)
        crow["max_abs_diff_lr"] = float(np.nanmax(diff)) if np.any(np.isfinite(diff)) else _NAN
        crow["t1_events"] = float(np.nansum(done["t1_events"].to_numpy(float)))
        crow["wall_time_s"] = float(np.nansum(done["wall_time_s"].to_numpy(float)))
        curve_rows.append(crow)
        curves[label] = {
            **{k: (v.item() if hasattr(v, "item") else v) for k, v in keys.items()},
            "omega": w.tolist(),
            "Delta": D.tolist(),
            "Delta_err": done["Delta_err"].to_numpy(float).tolist(),
            "Delta_cycle_spread": done["Delta_cycle_spread"].to_numpy(float).tolist(),
            "Delta_lr": np.asarray(lr_vals).tolist(),
        }
    runs = runs.drop(columns=[c for c in ("profile", "y_over_Ly") if c in runs])
    return runs, pd.DataFrame(curve_rows), curves


# ------------------------------------------------------------------------------------------------
# Steady runs: flow curves
# ------------------------------------------------------------------------------------------------
_FLOW_CURVE_KEYS = (
    "n_total",
    "phi",
    "size_ratio",
    "aspect",
    "seed",
    "damping",
    "damping_law",
)


def stress_series(run: xr.Dataset) -> xr.Dataset:
    """The three stress forms (`STRESS_FORMS`) of a steady run on its ``time`` axis [ε/σ²].

    Returns a dataset with ``time``, ``strain`` and the variables ``wall``, ``xy``, ``yx`` (and
    ``xy_elastic``), attribute ``shear_rate``: what `foamshear.analysis.FlowCurve` reads.
    """
    total = run["stress_elastic"] + run["stress_dissipative"] + run["stress_kinetic"]
    return xr.Dataset(
        {
            "strain": ("time", run["strain"].values),
            "wall": ("time", run["shear_stress_wall"].values),
            "xy": ("time", total.sel(i="x", j="y").values),
            "yx": ("time", total.sel(i="y", j="x").values),
            "xy_elastic": ("time", run["stress_elastic"].sel(i="x", j="y").values),
        },
        coords={"time": run["time"].values},
        attrs={"shear_rate": float(run.attrs["shear_rate"])},
    )


def flow_tables(
    store: Store, points: Sequence[StatePoint], cfg: AnalysisConfig
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, dict[str, dict[str, Any]]]:
    """Flow-curve points, per-curve results, the γ̇_c sensitivity table and the curves.

    Returns
    -------
    points_table : DataFrame
        Per steady run: curve keys, ``shear_rate``, ``strain``, ``min_time``, ``t_end`` (its
        duration [τ]), ``status``, ``wall_time_s``, ``steps``, ``n_samples`` (after the
        transient), per stress form the mean after the transient (``<form>``), its block-average
        error (``<form>_err``, 10 blocks) and, where the form's flow curve could be analysed,
        its stationarity (``<form>_stationary``); ``wall_over_xy`` (1 in a steady state of a
        momentum-conserving law), and ``used``: a curve takes, at each shear rate, the longest
        run (several run lengths may be given for the same rate).
    curves_table : DataFrame
        Per (curve, stress form): ``label``, keys, ``form``, ``gamma_dot_c``, ``status``,
        ``bracket_low``/``high``, ``alpha`` (high-rate exponent), Herschel–Bulkley ``hb_yield``,
        ``hb_yield_err``, ``hb_n``, ``hb_r2_log``, ``lowest_rate``, ``low_slope`` (d ln Σ/d ln γ̇
        between the two lowest-rate usable points), ``plateau`` (low_slope < plateau_slope),
        ``n_usable``, ``n_nonstationary``, ``wall_time_s``.
    sensitivity : DataFrame
        Per (curve, form, n_high): ``alpha``, ``gamma_dot_c``, ``status``
        (`FlowCurve.n_high_table`).
    curves : dict
        Label → {keys, ``shear_rate``, per form ``<form>``, ``<form>_err``, ``<form>_stationary``,
        ``<form>_gamma_dot_c``}.
    """
    from foamshear.engine.simulation import Run

    by_curve: dict[tuple[Any, ...], list[tuple[StatePoint, xr.Dataset | None, dict[str, Any]]]]
    by_curve = defaultdict(list)
    prow = []
    for p in points:
        if p.protocol != "steady":
            continue
        keys = tuple(p.value(k) for k in _FLOW_CURVE_KEYS)
        status = store.status(p.key)
        info: dict[str, Any] = {
            **dict(zip(_FLOW_CURVE_KEYS, keys, strict=True)),
            "shear_rate": p.value("shear_rate"),
            "strain": p.value("strain"),
            "min_time": p.value("min_time"),
            "t_end": max(p.value("strain") / p.value("shear_rate"), p.value("min_time")),
            "status": status,
            "key": p.key,
        }
        series = None
        if status == "complete":
            prov = store.read_json(p.key, "provenance.json")
            info.update(wall_time_s=prov.get("wall_time_s"), steps=prov.get("steps"))
            series = stress_series(Run.load(store.record_dir(p.key)).dataset)
            keep = (series["strain"].values >= cfg.flow_transient_strain) & (
                series["time"].values >= cfg.flow_transient_time
            )
            info["n_samples"] = int(keep.sum())
            for form in STRESS_FORMS:
                vals = series[form].values[keep]
                mean, err = block_average(vals, 10) if vals.size >= 10 else (_NAN, _NAN)
                info[form], info[f"{form}_err"] = mean, err
            info["wall_over_xy"] = info["wall"] / info["xy"] if info["xy"] else _NAN
        else:
            info["error"] = (store.error(p.key) or {}).get("error", status)
        by_curve[keys].append((p, series, info))
        prow.append(info)
    crow, srow, curves = [], [], {}
    for keys, members in sorted(by_curve.items(), key=lambda kv: repr(kv[0])):
        kd = dict(zip(_FLOW_CURVE_KEYS, keys, strict=True))
        label = config_label(kd) + f" seed={int(kd['seed'])}"
        # one run per shear rate: the longest (a steady state needs time as well as strain)
        best: dict[float, tuple[float, xr.Dataset, dict[str, Any]]] = {}
        for _, series_, info_ in members:
            info_["used"] = False
            if series_ is None:
                continue
            rate = float(info_["shear_rate"])
            if rate not in best or info_["t_end"] > best[rate][0]:
                best[rate] = (float(info_["t_end"]), series_, info_)
        for _, _, info_ in best.values():
            info_["used"] = True
        runs = [v[1] for v in best.values()]
        wall = float(
            np.nansum(
                [_NAN if i.get("wall_time_s") is None else i["wall_time_s"] for _, _, i in members]
            )
        )
        curve: dict[str, Any] = {**kd}
        for form in STRESS_FORMS:
            fc = FlowCurve(
                n_high=cfg.flow_n_high,
                deviation=cfg.flow_deviation,
                transient_strain=cfg.flow_transient_strain,
                transient_time=cfg.flow_transient_time,
                stress_variable=form,
            )
            row: dict[str, Any] = {
                "label": label,
                **kd,
                "form": form,
                "n_runs": len(runs),
                "wall_time_s": wall,
            }
            try:
                fc.compute(runs)
            except ValueError as exc:
                row.update(gamma_dot_c=_NAN, status=str(exc).splitlines()[0])
                crow.append(row)
                continue
            gd, sig, sig_err, st, use = (
                fc.shear_rate,
                fc.stress,
                fc.stress_err,
                fc.stationary,
                fc.usable,
            )
            for info in (i for _, _, i in members if i.get("used")):
                j = np.flatnonzero(np.isclose(gd, info["shear_rate"]))
                if j.size:
                    info[f"{form}_stationary"] = bool(st[j[0]])
            gu, su = gd[use], sig[use]
            low_slope = (
                float(np.log(su[-1] / su[-2]) / np.log(gu[-1] / gu[-2]))
                if gu.size >= 2 and su[-1] > 0 and su[-2] > 0
                else _NAN
            )
            lo, hi = fc.gamma_dot_c_bracket
            row.update(
                gamma_dot_c=fc.gamma_dot_c,
                status=fc.gamma_dot_c_status,
                bracket_low=lo,
                bracket_high=hi,
                alpha=fc.power_law_alpha,
                alpha_err=fc.power_law_alpha_err,
                hb_yield=fc.hb_yield_stress,
                hb_yield_err=fc.hb_errors[0],
                hb_n=fc.hb_n,
                hb_r2_log=fc.hb_r2_log,
                lowest_rate=float(gu.min()) if gu.size else _NAN,
                stress_at_lowest=float(su[-1]) if su.size else _NAN,
                low_slope=low_slope,
                plateau=bool(np.isfinite(low_slope) and low_slope < cfg.plateau_slope),
                n_usable=int(use.sum()),
                n_nonstationary=int((~st).sum()),
            )
            crow.append(row)
            for r in fc.n_high_table.to_dict(orient="records"):
                srow.append({"label": label, "form": form, **r})
            curve.update(
                {
                    "shear_rate": gd.tolist(),
                    form: sig.tolist(),
                    f"{form}_err": sig_err.tolist(),
                    f"{form}_stationary": st.tolist(),
                    f"{form}_gamma_dot_c": fc.gamma_dot_c,
                }
            )
        curves[label] = curve
    return pd.DataFrame(prow), pd.DataFrame(crow), pd.DataFrame(srow), curves


# ------------------------------------------------------------------------------------------------
# Summary
# ------------------------------------------------------------------------------------------------
def _match_flow(flow: pd.DataFrame, row: pd.Series, form: str = "wall") -> tuple[float, float, str]:
    """γ̇_c of the flow curve with the same law, φ, b*, aspect and size ratio (same N_t
    preferred, else the largest), its uncertainty (half its bracket between two sampled rates)
    and its label; the bin height does not enter a flow curve."""
    if flow.empty or "gamma_dot_c" not in flow:
        return _NAN, _NAN, ""
    f = flow[
        (flow["form"] == form)
        & (flow["damping_law"] == row["damping_law"])
        & np.isclose(flow["phi"], row["phi"])
        & np.isclose(flow["damping"], row["damping"])
        & np.isclose(flow["aspect"], row["aspect"])
        & np.isclose(flow["size_ratio"], row["size_ratio"])
    ]
    if f.empty:
        return _NAN, _NAN, ""
    same = f[f["n_total"] == row["n_total"]]
    pick = (same if not same.empty else f).sort_values("n_total", ascending=False)
    ok = pick[np.isfinite(pick["gamma_dot_c"].astype(float))]
    chosen = ok.iloc[0] if not ok.empty else pick.iloc[0]
    lo, hi = float(chosen.get("bracket_low", _NAN)), float(chosen.get("bracket_high", _NAN))
    err = 0.5 * (hi - lo) if math.isfinite(lo) and math.isfinite(hi) else _NAN
    return float(chosen["gamma_dot_c"]), err, str(chosen["label"])


def _same(column: pd.Series, value: Any) -> np.ndarray:
    """Elementwise equality of a configuration column with a value (floats by isclose)."""
    if isinstance(value, str):
        return np.asarray(column == value)
    return np.isclose(column.astype(float), float(value))


def _sem(spread: Any, count: Any) -> float:
    """The standard error of a mean over ``count`` seeds from their standard deviation."""
    sd, k = float(spread), float(count) if count is not None else _NAN
    return sd / math.sqrt(k) if math.isfinite(k) and k > 1 else sd


def summary_table(
    ensemble: pd.DataFrame,
    td_curves: pd.DataFrame,
    flow_curves: pd.DataFrame,
    scans: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """One row per configuration (linear-response ensembles, time-domain curves), with γ̇_c
    matched from the flow curves, ω_p/ω_c and ω_d/ω_c (ω_c = 2πγ̇_c), beside the paper's row
    (`foamshear.paper.reference.SIMULATION`).

    Agreement columns ``n_agrees``, ``omega_p_agrees``, ``omega_d_agrees``,
    ``gamma_dot_c_agrees``: the verdict of `foamshear.paper.reference.agreement` ("agrees",
    "disagrees", "undetermined") of the measured value ± its error — for an ensemble the
    standard error of the mean over the seeds where it is defined (``n_err``, ``omega_p_err``,
    ``omega_d_err``), for a single curve its fit error, for γ̇_c half its bracket
    (``gamma_dot_c_err``).  With the per-scan table ``scans``, ``n_seeds_in_range`` counts the
    seeds whose own n ± error agrees by the same rule.
    """
    ref_n, ref_wp, ref_wd, ref_g = (
        SIMULATION[k] for k in ("n", "omega_p", "omega_d", "gamma_dot_c")
    )
    rows: list[dict[str, Any]] = [
        {
            "source": "paper",
            "label": "paper (N={}, φ={}, b*={:g}, {})".format(
                *(PAPER_CONFIG[k] for k in ("n_total", "phi", "damping", "damping_law"))
            ),
            "n": ref_n.value,
            "n_spread": ref_n.err,
            "omega_p": ref_wp.low,
            "omega_d": ref_wd.low,
            "gamma_dot_c": math.sqrt(ref_g.low * ref_g.high),
        }
    ]
    for _, e in ensemble.iterrows() if not ensemble.empty else []:
        gdc, gdc_err, gsrc = _match_flow(flow_curves, e)
        n = e.get("n_mean", _NAN)
        spread = e.get("n_std", _NAN)
        if not math.isfinite(spread) if isinstance(spread, float) else True:
            spread = e.get("ens_n_err", _NAN)
        in_range = _NAN
        if scans is not None and not scans.empty:
            match = np.logical_and.reduce([_same(scans[k], e[k]) for k in CONFIG_KEYS])
            mine = scans[(scans["status"] == "complete") & match]
            in_range = sum(
                ref_n.agreement(v, s) == "agrees"
                for v, s in zip(mine["n"].astype(float), mine["n_err"].astype(float), strict=True)
            )
        rows.append(
            {
                "source": "linear response",
                "label": e["label"],
                "n_seeds_in_range": in_range,
                **{k: e[k] for k in CONFIG_KEYS},
                "n_seeds": e["n_seeds"],
                "n_failed": e["n_failed"],
                "pressure": e["pressure_mean"],
                "n_rattlers": e["n_rattlers_mean"],
                "omega_0": e["omega_0_mean"],
                "omega_0_std": e["omega_0_std"],
                "fraction_with_sign_change": e["fraction_with_sign_change"],
                "Delta_min": e["Delta_min_mean"],
                "n": n,
                "n_spread": spread,
                "n_count": e["n_count"],
                "n_err": _sem(spread, e["n_count"]),
                "omega_p": e["omega_p_mean"],
                "omega_p_std": e["omega_p_std"],
                "omega_p_err": _sem(e["omega_p_std"], e["n_count"]),
                "ens_n": e.get("ens_n", _NAN),
                "ens_omega_p": e.get("ens_omega_p", _NAN),
                "ens_omega_0": e.get("ens_omega_0", _NAN),
                "omega_d": e["omega_d_mean"],
                "omega_d_std": e["omega_d_std"],
                "omega_d_count": e["omega_d_count"],
                "omega_d_err": _sem(e["omega_d_std"], e["omega_d_count"]),
                "omega_d_tau0.1": e.get("omega_d_tau0.1_mean", _NAN),
                "omega_d_tau0.1_std": e.get("omega_d_tau0.1_std", _NAN),
                "static_below": e.get("static_below_mean", _NAN),
                "Ly": e.get("Ly_mean", _NAN),
                "omega_s": e.get("omega_s_mean", _NAN),
                "omega_p_kv": e.get("omega_p_kv_mean", _NAN),
                "omega_p_over_omega_s": e.get("omega_p_over_omega_s_mean", _NAN),
                "omega_0_over_omega_s": e.get("omega_0_over_omega_s_mean", _NAN),
                "omega_d_over_omega_s": e.get("omega_d_over_omega_s_mean", _NAN),
                "omega_d_qs": e.get("omega_d_qs_mean", _NAN),
                "omega_d_qs_std": e.get("omega_d_qs_std", _NAN),
                "gamma_dot_c": gdc,
                "gamma_dot_c_err": gdc_err,
                "gamma_dot_c_from": gsrc,
            }
        )
    for _, c in td_curves.iterrows() if not td_curves.empty else []:
        gdc, gdc_err, gsrc = _match_flow(flow_curves, c)
        rows.append(
            {
                "source": f"time domain A={float(c['amplitude']):g}",
                "label": c["label"],
                **{k: c[k] for k in CONFIG_KEYS},
                "amplitude": c["amplitude"],
                "n_seeds": 1,
                "omega_0": c.get("omega_0", _NAN),
                "Delta_min": c.get("Delta_min", _NAN),
                "n": c.get("n", _NAN),
                "n_spread": c.get("n_err", _NAN),
                "n_err": c.get("n_err", _NAN),
                "omega_p": c.get("omega_p", _NAN),
                "omega_p_err": c.get("omega_p_err", _NAN),
                "omega_d": c.get("omega_d", _NAN),
                "omega_d_tau0.1": c.get("omega_d_tau0.1", _NAN),
                "static_below": c.get("static_below", _NAN),
                "omega_d_qs": c.get("omega_d_qs", _NAN),
                "lr_n": c.get("lr_n", _NAN),
                "lr_omega_p": c.get("lr_omega_p", _NAN),
                "max_abs_diff_lr": c.get("max_abs_diff_lr", _NAN),
                "t1_events": c.get("t1_events"),
                "gamma_dot_c": gdc,
                "gamma_dot_c_err": gdc_err,
                "gamma_dot_c_from": gsrc,
            }
        )
    table = pd.DataFrame(rows)
    for col in (
        "n",
        "n_spread",
        "n_err",
        "omega_p",
        "omega_p_err",
        "omega_d",
        "omega_d_err",
        "gamma_dot_c",
        "gamma_dot_c_err",
    ):
        if col not in table:
            table[col] = _NAN
        table[col] = table[col].astype(float)
    wc = 2 * math.pi * table["gamma_dot_c"]
    table["omega_p_over_omega_c"] = table["omega_p"] / wc
    table["omega_d_over_omega_c"] = table["omega_d"] / wc
    for name, ref in (
        ("n", ref_n),
        ("omega_p", ref_wp),
        ("omega_d", ref_wd),
        ("gamma_dot_c", ref_g),
    ):
        table[f"{name}_agrees"] = [
            None if s == "paper" else ref.agreement(v, e)
            for s, v, e in zip(table["source"], table[name], table[f"{name}_err"], strict=True)
        ]
    return table
