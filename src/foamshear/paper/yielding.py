"""The γ̇ → 0 limit of the paper's system: AQS yield stress, jamming point, flow curves that
reach the quasistatic branch, γ̇_c by three definitions, and the near-jamming collapse.

Everything is computed per seed into one folder and is resumable (each piece is skipped when
its file exists)::

    OUT/jamming/n{N}_s{seed}.json          pressure against φ (`foamshear.model.jamming`)
    OUT/store/                             packings and AQS records (workflow store)
    OUT/linear/n{N}_s{seed}_phi{φ}.json    G₀ = G′(ω → 0) of the linear response
    OUT/flow/n{N}_s{seed}/rate{k:02d}/run.nc   the steady runs, walked down in γ̇
    OUT/collapse/n{N}_s{seed}_phi{φ}/rate{k:02d}/run.nc   flow curves at other φ
    OUT/tables/*.json|csv                  the tables of the docs page

Rules, fixed before the runs:

* σ_y: mean wall stress of the AQS run over γ ∈ [0.5, 2] (`QuasistaticCurve`), error from 10
  blocks; the seed spread is the standard deviation over seeds.
* G₀: `linear_response` at ω = 10⁻⁷ (static limit, exact).
* φ_J: `JammingFit` of p(φ) per seed, jammed points with φ ≤ 0.88.
* Flow curve: rates 6 per decade, walked down from the highest; the first run starts from rest
  (strain 1, ≥ 3000 τ), every later one from the end of the one before (strain 0.3, ≥ 1500 τ);
  the stress is the mean wall stress after strain 0.05 and t ≥ 1000 τ of each run (FlowCurve,
  stationarity test on), error from 10 blocks.
* γ̇_c: `YieldCrossover` with the paper's rule on the 4 highest-rate points, Herschel–Bulkley
  with σ_y fixed by AQS over all stationary points, and the rate at Σ = 2σ_y.  Sizes are
  compared on the rate window `COMMON_WINDOW` that every curve has; the run-length
  sensitivity analyses the first half of every run.
* Reaching the branch: the lowest-rate stress within 10 % of σ_y; if not, the rate at which the
  Herschel–Bulkley fit reaches 1.1 σ_y and the core time that walking down to it would take
  (6 rates per decade, each max(0.3/γ̇, 1500 τ), at the τ per second of the lowest-rate run).
* Collapse: flow curves of one seed at `COLLAPSE_PHIS` (3 rates per decade, the same walk
  down) and AQS at each φ (`COLLAPSE_AQS_RUN`), Δφ = φ − φ_J of that seed, the stationary
  points only; `ScalingCollapse` with both exponents free, with a held at σ_y ∝ Δφ^a of the
  AQS runs and at 1, at the published pairs `PUBLISHED_EXPONENTS`, on γ̇ ≤
  `COLLAPSE_LOW_RATES`, and at φ_J ± 0.002.
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CALIBRATION_RATES",
    "CALIBRATION_WINDOW",
    "COLLAPSE_PHIS",
    "COMMON_WINDOW",
    "CROSSOVER_LABELS",
    "FLOW_TRANSIENT_STRAIN",
    "FLOW_TRANSIENT_TIME",
    "GEOMETRIES",
    "MID_STATE_POINT",
    "OWN_CROSSOVERS",
    "PUBLISHED_EXPONENTS",
    "STATE_POINTS",
    "STATE_POINT_AQS_RUN",
    "STATE_POINT_COLUMNS",
    "TD_STUDY",
    "aqs_record",
    "calibration_flow_dir",
    "calibration_flows",
    "calibration_scan",
    "calibration_scan_time_domain",
    "calibration_series",
    "calibration_table",
    "collapse_curves",
    "collapse_table",
    "flow_curve_down",
    "flow_points",
    "geometry_aqs",
    "geometry_row_time_domain",
    "geometry_rows_on_disk",
    "geometry_table",
    "jamming_phis",
    "jamming_scan",
    "merge_seed_rows",
    "must_show_table",
    "own_crossovers",
    "point_crossover",
    "point_key",
    "reach_cost",
    "reference_crossovers",
    "seed_row",
    "series_of",
    "state_point_plan",
    "state_point_seed",
    "state_point_table",
    "state_points",
    "static_modulus",
    "step_bias",
    "store_aqs",
    "summary_table",
    "tables",
    "time_domain_omega",
    "time_domain_omegas",
    "time_domain_path",
    "time_domain_plan",
    "time_domain_seeds",
    "write_calibration",
    "write_calibration_figure",
    "write_calibration_time_domain",
    "write_figures",
    "write_state_point_tables",
    "write_table",
]

#: The analysis window of a restarted steady run: strain since its start and time [τ].
FLOW_TRANSIENT_STRAIN = 0.05
FLOW_TRANSIENT_TIME = 1000.0

Log = Callable[[str], None]


def _plain(x: Any) -> Any:
    """numpy values as JSON data (NaN stays NaN, as Python's json writes it)."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    return float(x)


def _write_json(path: Path, data: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, default=_plain))
    os.replace(tmp, path)


def _aspect_tag(aspect: float) -> str:
    """The part of a cache name that tells a non-square cell (empty for L_x = L_y)."""
    return "" if math.isclose(float(aspect), 1.0) else f"_a{float(aspect):g}"


def jamming_scan(
    out: Path,
    n_total: int,
    seed: int,
    phis: Sequence[float],
    log: Log = print,
    aspect: float = 1.0,
) -> dict[str, Any]:
    """p(φ) of one seed (cached in ``OUT/jamming``) and its `JammingFit`."""
    from foamshear.analysis.jamming import JammingFit
    from foamshear.model.jamming import pressure_scan

    path = Path(out) / "jamming" / f"n{n_total}{_aspect_tag(aspect)}_s{seed}.json"
    if path.is_file():
        data = json.loads(path.read_text())
    else:
        t0 = time.perf_counter()
        rows = pressure_scan(phis, n_total=n_total, seed=seed, aspect=aspect)
        data = {"n_total": n_total, "seed": seed, "rows": rows,
                "wall_s": time.perf_counter() - t0}  # fmt: skip
        _write_json(path, data)
        log(f"jamming scan N_t={n_total} seed {seed}: {data['wall_s']:.0f} s")
    phi = [r["phi"] for r in data["rows"]]
    p = [r["pressure"] for r in data["rows"]]
    fit = JammingFit().compute(phi, p)
    return {"rows": data["rows"], "fit": fit}


def static_modulus(out: Path, packing: Any, log: Log = print) -> dict[str, Any]:
    """G₀ = G′(ω = 10⁻⁷) of the linear response of a packing (cached in ``OUT/linear``)."""
    from foamshear.linear.response import linear_response

    a = packing.attrs
    tag = _aspect_tag(a.get("aspect", 1.0))
    path = Path(out) / "linear" / f"n{a['n_total']}{tag}_s{a['seed']}_phi{a['phi']:g}.json"
    if path.is_file():
        return dict(json.loads(path.read_text()))
    lr = linear_response(packing, [1e-7], particles=False)
    data = {"G0": float(lr.G_storage[0]), "G_loss": float(lr.G_loss[0]),
            "n_detached": int(lr.dataset.attrs["n_detached"]), "omega": 1e-7}  # fmt: skip
    _write_json(path, data)
    log(f"G0 = {data['G0']:.4e} (N_t={a['n_total']}, seed {a['seed']}, phi {a['phi']:g})")
    return data


def aqs_record(
    store_root: Path, packing: dict[str, Any], run: dict[str, Any], log: Log = print
) -> Any:
    """The AQS run of a point from the workflow store (made there if missing)."""
    from foamshear.engine.simulation import Run
    from foamshear.workflow.quasistatic import (
        make_packing_task,
        quasistatic_params,
        run_quasistatic_task,
    )
    from foamshear.workflow.store import Store

    root = str(store_root)
    Store(root)
    made = make_packing_task(root, packing)
    if made["status"] == "failed":
        raise RuntimeError(f"packing {packing}: {made['error']}")
    params = quasistatic_params(packing, run)
    res = run_quasistatic_task(root, params)
    if res["status"] == "failed":
        raise RuntimeError(f"AQS {packing} {run}: {res['error']}")
    if res["status"] == "complete":
        log(f"AQS {packing} {run}: {res['wall_time_s']:.0f} s, sigma_y {res['yield_stress']}")
    return Run.load(Store(root, create=False).record_dir(res["key"]))


def store_aqs(
    store_root: Path,
    packing: dict[str, Any],
    run: dict[str, Any],
    run_missing: bool = True,
    log: Log = print,
) -> tuple[Any, dict[str, Any]] | None:
    """The AQS record of a store packing and the run it is: the study's finer `AQS_RUN` where
    that one is complete, else ``run`` (made by `aqs_record` if missing and ``run_missing``);
    None when it is not there and not to be made."""
    from foamshear.workflow.quasistatic import quasistatic_key
    from foamshear.workflow.store import Store

    if not run_missing and not (Path(store_root) / "store.json").is_file():
        return None
    store = Store(str(store_root))
    if store.status(quasistatic_key({"packing": packing, "run": AQS_RUN})) == "complete":
        run = AQS_RUN  # the study's finer run of this packing, where it exists
    key = quasistatic_key({"packing": packing, "run": run})
    if not run_missing and store.status(key) != "complete":
        return None
    return aqs_record(store_root, packing, run, log=log), run


def flow_curve_down(
    out: Path,
    packing: Any,
    rates: Sequence[float],
    damping: float = 2.0,
    first_strain: float = 1.0,
    first_time: float = 3000.0,
    strain: float = 0.3,
    min_time: float = 1500.0,
    log: Log = print,
    skip_blown_start: bool = False,
) -> list[Path]:
    """Steady runs at ``rates`` (in the order given), each from the end of the one before.

    The first starts from ``packing`` at rest.  Each run is saved as ``OUT/rate{k:02d}/run.nc``
    as soon as it ends; a call with runs already there continues after the last one.  With
    ``skip_blown_start``, a run from rest that blows up (the wall set moving at once drives a
    pair through: `SimulationError`) is recorded as ``OUT/rate{k:02d}/blown_up.txt`` and the
    next rate starts from rest instead; any other blow-up is raised.
    """
    from foamshear.engine.engine import SimulationError
    from foamshear.engine.restart import simulate_steady_from
    from foamshear.engine.simulation import Run, simulate_steady

    out = Path(out)
    paths = []
    previous: Any = None
    for k, g in enumerate(rates):
        where = out / f"rate{k:02d}"
        paths.append(where)
        if (where / "run.nc").is_file():
            previous = Run.load(where)
            if not math.isclose(float(previous.dataset.attrs["shear_rate"]), float(g)):
                raise ValueError(f"{where} holds another rate; use another folder")
            continue
        if previous is None and (where / "blown_up.txt").is_file():
            continue
        t0 = time.perf_counter()
        if previous is None:
            try:
                run = simulate_steady(packing, g, damping=damping, strain=first_strain,
                                      min_time=first_time)  # fmt: skip
            except SimulationError as exc:
                if not skip_blown_start:
                    raise
                where.mkdir(parents=True, exist_ok=True)
                (where / "blown_up.txt").write_text(f"rate {g:.6g}: {exc}\n")
                log(f"  rate {g:.3g} from rest: {exc}; the next rate starts from rest")
                continue
        else:
            run = simulate_steady_from(previous, g, damping=damping, strain=strain,
                                       min_time=min_time)  # fmt: skip
        run.save(where)
        log(f"  rate {g:.3g}: t_end {run.dataset.attrs['t_end']:.0f} tau, "
            f"{time.perf_counter() - t0:.0f} s")  # fmt: skip
        previous = run
    return paths


def flow_points(
    paths: Sequence[Path],
    fraction: float = 1.0,
    transient_strain: float = FLOW_TRANSIENT_STRAIN,
    transient_time: float = FLOW_TRANSIENT_TIME,
    window: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Mean wall stress of each steady run after the restart transient, with its error and
    stationarity (`FlowCurve` rules with the window `FLOW_TRANSIENT_STRAIN`, `..._TIME`).

    ``fraction`` < 1 keeps only that first part of every run's averaging window (the samples
    after the transient): the flow curve that runs averaged that much shorter would have given
    (the run-length sensitivity of γ̇_c).  ``window`` = (γ̇_lo, γ̇_hi)
    [1/τ] keeps the runs whose rate lies inside it.  ``wall_s`` is each run's engine time [s],
    ``t_run`` its whole length [τ] (``t_end``: the end of the part analysed).
    """
    from foamshear.analysis.flowcurve import FlowCurve
    from foamshear.engine.simulation import Run

    runs = [Run.load(p).dataset for p in paths if (Path(p) / "run.nc").is_file()]
    if window is not None:
        lo, hi = window
        runs = [r for r in runs if lo <= float(r.attrs["shear_rate"]) <= hi]
    full = {float(r.attrs["shear_rate"]): float(r.attrs["t_end"]) for r in runs}
    if fraction < 1.0:
        cut = []
        for r in runs:
            t, strain = r["time"].values, r["strain"].values
            after = np.flatnonzero((strain >= transient_strain) & (t >= transient_time))
            start = int(after[0]) if after.size else 0
            stop = start + max(2, int(fraction * (t.size - start)))
            cut.append(r.isel(time=slice(0, stop)))
        runs = cut
        for r in runs:
            r.attrs["t_end"] = float(r["time"].values[-1])
    # only the per-run means and flags are used here (the fits are `YieldCrossover`'s)
    fc = FlowCurve(n_high=2, transient_strain=transient_strain, transient_time=transient_time,
                   exclude_nonstationary=False)  # fmt: skip
    fc.compute(runs)
    order = np.argsort([-float(r.attrs["shear_rate"]) for r in runs])
    return {
        "shear_rate": np.asarray(fc.shear_rate),
        "stress": np.asarray(fc.stress),
        "stress_err": np.asarray(fc.stress_err),
        "stationary": np.asarray(fc.stationary),
        "t_end": np.array([float(r.attrs["t_end"]) for r in runs])[order],
        "wall_s": np.array([float(r.attrs.get("wall_time_s", math.nan)) for r in runs])[order],
        "t_run": np.array([full[float(r.attrs["shear_rate"])] for r in runs])[order],
    }


# ------------------------------------------------------------------------------------------------
# The tables of the study
# ------------------------------------------------------------------------------------------------
def _mean_std(values: Sequence[float]) -> tuple[float, float, int]:
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else math.nan, int(v.size)


def reach_cost(
    lowest_rate: float,
    yield_stress: float,
    hb_K: float,
    hb_n: float,
    tau_per_s: float,
    reach: float = 0.10,
    per_decade: int = 6,
    strain: float = 0.3,
    min_time: float = 1500.0,
) -> dict[str, float]:
    """The rate at which Σ = (1 + ``reach``) σ_y on the Herschel–Bulkley curve, and the cost of
    walking down to it from ``lowest_rate``.

    Parameters
    ----------
    lowest_rate : float
        The lowest rate run so far [1/τ].
    yield_stress, hb_K, hb_n : float
        σ_y [ε/σ²] and the fit Σ = σ_y + Kγ̇^n.
    tau_per_s : float
        Simulated time per second of core time at low rate [τ/s].
    reach, per_decade, strain, min_time
        The branch criterion, the rate grid, and each run's strain and least time [τ].

    Returns
    -------
    dict
        ``rate`` [1/τ] (NaN without a fit), ``runs`` (rates still to run), ``time_tau`` (their
        simulated time [τ]) and ``core_hours`` (at ``tau_per_s``); zeros when already there.
    """
    nan = {"rate": math.nan, "runs": math.nan, "time_tau": math.nan, "core_hours": math.nan}
    if not (hb_K > 0 and hb_n > 0 and yield_stress > 0):
        return nan
    rate = (reach * yield_stress / hb_K) ** (1.0 / hb_n)
    if rate >= lowest_rate:
        return {"rate": rate, "runs": 0.0, "time_tau": 0.0, "core_hours": 0.0}
    k = math.ceil(per_decade * math.log10(lowest_rate / rate))
    rates = lowest_rate * 10.0 ** (-np.arange(1, k + 1) / per_decade)
    t = float(np.sum(np.maximum(strain / rates, min_time)))
    hours = t / tau_per_s / 3600.0 if tau_per_s > 0 else math.nan
    return {"rate": rate, "runs": float(k), "time_tau": t, "core_hours": hours}


def seed_row(
    out: Path,
    seed: int,
    n_total: int,
    phi: float,
    aqs_run: dict[str, Any],
    phis: Sequence[float],
    log: Log = print,
    fraction: float = 1.0,
    run_missing: bool = True,
    aqs_dir: Path | None = None,
    window: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Every number of one seed: φ_J, p, G₀, σ_y, the flow curve and the three γ̇_c.

    Pieces that are not on disk yet are computed (the AQS run through the store, unless
    ``run_missing`` is False or ``aqs_dir`` names a folder holding its ``run.nc``), except the
    flow curve, which is only read (`flow_curve_down` makes it); ``fraction`` < 1 analyses the
    first part of every steady run only, ``window`` the runs with rates inside it [1/τ].
    """
    from foamshear.analysis.yielding import QuasistaticCurve, YieldCrossover
    from foamshear.engine.simulation import Run
    from foamshear.model.packing import Packing
    from foamshear.workflow.quasistatic import make_packing_task, quasistatic_key
    from foamshear.workflow.store import Store, packing_key

    out = Path(out)
    jam = jamming_scan(out, n_total, seed, phis, log=log)
    fit = jam["fit"]
    pk = {"n_total": n_total, "phi": phi, "size_ratio": 2.0, "aspect": 1.0, "seed": seed}
    root = out / "store"
    Store(str(root))
    make_packing_task(str(root), pk)
    packing = Packing.load(Store(str(root), create=False).packing_dir(packing_key(pk))
                           / "packing.gsd")  # fmt: skip
    g0 = static_modulus(out, packing, log=log)
    row: dict[str, Any] = {
        "seed": seed, "n_total": n_total, "phi": phi, "Ly": packing.ly,
        "phi_J": fit.phi_j, "phi_J_err": fit.phi_j_err, "phi_minus_phi_J": phi - fit.phi_j,
        "pressure": float(packing.attrs["pressure"]), "G0": g0["G0"],
        "fraction": fraction, "window": list(window) if window else None,
    }  # fmt: skip
    if aqs_dir is not None:
        run = Run.load(Path(aqs_dir))
    else:
        key = quasistatic_key({"packing": pk, "run": aqs_run})
        if not run_missing and Store(str(root), create=False).status(key) != "complete":
            return row  # the AQS run is still being made elsewhere
        run = aqs_record(root, pk, aqs_run, log=log)
    qc = QuasistaticCurve().compute(run.dataset)
    row.update(
        sigma_y=qc.yield_stress, sigma_y_err=qc.yield_stress_err, G0_aqs=qc.modulus,
        gamma_y=qc.yield_stress / g0["G0"], events_per_strain=qc.event_rate,
        t1_per_strain=qc.t1_per_strain, dissipation_per_strain=qc.dissipation_per_strain,
        energy_balance=qc.energy_balance, peak_stress=qc.peak_stress,
        aqs_strain_step=qc.to_dict()["strain_step"],
        aqs_wall_s=float(run.dataset.attrs["wall_time_s"]),
        aqs={"strain": qc.strain, "stress": qc.stress},
    )  # fmt: skip
    flow_dir = out / "flow" / f"n{n_total}_s{seed}"
    paths = sorted(flow_dir.glob("rate*/run.nc"))
    if len(paths) >= 5:
        pts = flow_points([p.parent for p in paths], fraction=fraction, window=window)
        yc = YieldCrossover().compute(
            pts["shear_rate"], pts["stress"], qc.yield_stress, pts["stress_err"],
            pts["stationary"],
        )  # fmt: skip
        table = yc.rule_table
        rule = {int(r["n_high"]): r["gamma_dot_c"] for r in table.to_dict(orient="records")}
        low = int(np.argmin(pts["shear_rate"]))
        tau_per_s = float(pts["t_run"][low] / pts["wall_s"][low])
        cost = reach_cost(yc.to_dict()["lowest_rate"], qc.yield_stress, yc.hb_K, yc.hb_n,
                          tau_per_s)  # fmt: skip
        row.update(
            flow_points=len(pts["shear_rate"]), lowest_rate=yc.to_dict()["lowest_rate"],
            lowest_ratio=yc.lowest_ratio, reaches_branch=yc.reaches_branch,
            gamma_dot_rule=yc.gamma_dot_rule, gamma_dot_hb=yc.gamma_dot_hb,
            gamma_dot_hb10=yc.gamma_dot_hb10, gamma_dot_2sy=yc.gamma_dot_2sy,
            gamma_dot_2sy_status=yc.to_dict()["gamma_dot_2sy_status"],
            hb_K=yc.hb_K, hb_n=yc.hb_n, hb_rms_relative=yc.hb_rms_relative,
            alpha=yc.flow_curve.power_law_alpha,
            rule_n_high={k: rule.get(k, math.nan) for k in (2, 3, 4, 5, 6)},
            n_stationary=int(np.count_nonzero(pts["stationary"])),
            flow=pts, flow_time_tau=float(np.sum(pts["t_end"])),
            flow_wall_s=float(np.nansum(pts["wall_s"])), tau_per_s=tau_per_s,
            reach_rate=cost["rate"], reach_runs=cost["runs"], reach_time_tau=cost["time_tau"],
            reach_core_hours=cost["core_hours"],
        )  # fmt: skip
    return row


#: Scalars of `seed_row` in the tables: (key, symbol, unit, how it was obtained).
QUANTITIES: tuple[tuple[str, str, str, str], ...] = (
    ("phi_J", "φ_J", "1", "JammingFit of p(φ), jammed points φ ≤ 0.88"),
    ("phi_minus_phi_J", "φ − φ_J", "1", "φ = 0.86 minus the seed's φ_J"),
    ("pressure", "p", "ε/σ²", "virial pressure of the periodic packing"),
    ("G0", "G₀", "ε/σ²", "G′(ω = 10⁻⁷) of the linear response"),
    ("G0_aqs", "G₀ (AQS slope)", "ε/σ²", "initial slope of the AQS Σ(γ)"),
    ("sigma_y", "σ_y", "ε/σ²", "mean AQS wall stress over γ ∈ [0.5, 2]"),
    ("sigma_y_err", "σ_y block error", "ε/σ²", "10 block means of the steady state"),
    ("gamma_y", "γ_y = σ_y/G₀", "1", "σ_y over the linear-response G₀"),
    ("events_per_strain", "plastic events per strain", "1", "AQS, γ ≥ 0.5"),
    ("gamma_dot_rule", "γ̇_c, 10 % rule (4 points)", "1/τ", "the paper's rule"),
    ("gamma_dot_hb", "γ̇* = (σ_y/K)^(1/n)", "1/τ", "HB fit with σ_y fixed by AQS"),
    ("gamma_dot_hb10", "(10σ_y/K)^(1/n)", "1/τ", "where the 10 % rule fires on the HB fit"),
    ("gamma_dot_2sy", "γ̇ at Σ = 2σ_y", "1/τ", "log-log interpolation, walking down"),
    ("hb_n", "HB exponent n", "1", "HB fit with σ_y fixed"),
    ("hb_K", "HB K", "ε τ^n/σ²", "HB fit with σ_y fixed"),
    ("hb_rms_relative", "HB rms relative residual", "1", "HB fit with σ_y fixed"),
    ("alpha", "high-rate power-law exponent α", "1", "the rule's 4-point power law"),
    ("lowest_rate", "lowest rate", "1/τ", "the last run of the walk down"),
    ("lowest_ratio", "Σ(lowest rate)/σ_y", "1", "reaches the AQS branch if ≤ 1.1"),
    ("reach_rate", "rate of Σ = 1.1σ_y", "1/τ", "HB fit"),
    ("reach_time_tau", "simulated time to get there", "τ", "6 rates/decade, max(0.3/γ̇, 1500 τ)"),
    ("reach_core_hours", "core hours to get there", "h", "that time at the τ/s of the lowest run"),
    ("tau_per_s", "speed of the lowest-rate run", "τ/s", "t_end over its engine time"),
    ("flow_wall_s", "core time of the flow curve", "s", "sum of the runs' engine time"),
    ("aqs_wall_s", "core time of the AQS run", "s", "δγ = 3·10⁻⁴ to γ = 2"),
)


def _mean_std_row(rows: Sequence[dict[str, Any]], key: str) -> tuple[float, float, int]:
    if key.startswith("gamma_dot_rule_n_high_"):
        nh = int(key.rsplit("_", 1)[1])
        return _mean_std([r.get("rule_n_high", {}).get(nh, math.nan) for r in rows])
    return _mean_std([r.get(key, math.nan) for r in rows])


def summary_table(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Mean, standard deviation and count over seeds of every scalar of `seed_row`."""
    keys = [q[0] for q in QUANTITIES] + [f"gamma_dot_rule_n_high_{k}" for k in (2, 3, 4, 5, 6)]
    out = []
    for k in keys:
        m, sd, n = _mean_std_row(rows, k)
        out.append({"quantity": k, "mean": m, "std": sd, "n_seeds": n})
    return out


def must_show_table(
    groups: Mapping[str, Sequence[dict[str, Any]]], main: str = "n1280"
) -> list[dict[str, Any]]:
    """One row per quantity: the value of every seed of ``groups[main]``, then mean ± std of
    every group (sizes, windows, run lengths), with its symbol, unit and how it was obtained."""
    rows = []
    quantities = list(QUANTITIES) + [
        (f"gamma_dot_rule_n_high_{k}", f"γ̇_c, 10 % rule, {k} points", "1/τ", "the paper's rule")
        for k in (2, 3, 5, 6)
    ]
    for key, symbol, unit, how in quantities:
        row: dict[str, Any] = {"quantity": key, "symbol": symbol, "unit": unit, "how": how}
        for r in groups.get(main, []):
            v = _mean_std_row([r], key)[0]
            row[f"seed{r['seed']}"] = v
        for name, rs in groups.items():
            m, sd, n = _mean_std_row(rs, key)
            row[f"{name}_mean"], row[f"{name}_std"], row[f"{name}_n"] = m, sd, n
        rows.append(row)
    return rows


def write_table(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """``rows`` as ``path``.json and ``path``.csv (scalar columns only in the CSV)."""
    import pandas as pd

    path = Path(path)
    plain = [{k: v for k, v in r.items() if k not in ("flow", "aqs")} for r in rows]
    _write_json(path.with_suffix(".json"), plain)
    flat = [{k: v for k, v in r.items() if not isinstance(v, dict | list | np.ndarray)}
            for r in plain]  # fmt: skip
    pd.DataFrame(flat).to_csv(path.with_suffix(".csv"), index=False, float_format="%.6g")


# ------------------------------------------------------------------------------------------------
# The raft's geometry beside the paper's (linear response: ω_p, ω_d, ω_s)
# ------------------------------------------------------------------------------------------------
#: Frequencies of the linear-response scans (15 per decade, as the phase study).
OMEGAS = tuple(float(w) for w in np.geomspace(1e-4, 1.0, 61))


def geometry_packing(out: Path, geometry: str, seed: int, phi: float = 0.86) -> Any:
    """The packing of ``geometry`` ("paper": N_t = 1280, 50 : 50, ratio 2, L_x = L_y; "raft":
    `make_packing_geometry` defaults, gap = width = 36σ) for a seed, cached as GSD."""
    from foamshear.model.geometry import make_packing_geometry
    from foamshear.model.packing import Packing, make_packing

    path = Path(out) / "geometry" / f"{geometry}_s{seed}_phi{phi:g}.gsd"
    if path.is_file():
        return Packing.load(path)
    if geometry == "paper":
        p = make_packing(n_total=1280, phi=phi, seed=seed)
    elif geometry == "raft":
        p = make_packing_geometry(phi=phi, seed=seed)
    else:
        raise ValueError(f"geometry={geometry!r}; allowed: paper, raft")
    path.parent.mkdir(parents=True, exist_ok=True)
    p.save(path)
    return p


def _geometry_path(out: Path, geometry: str, seed: int, damping: float, phi: float) -> Path:
    """The JSON file of one `geometry_row` (φ named unless it is 0.86)."""
    at = "" if math.isclose(phi, 0.86) else f"_phi{phi:g}"
    return Path(out) / "geometry" / f"{geometry}_s{seed}{at}_b{damping:g}.json"


def _packing_numbers(p: Any, damping: float) -> dict[str, Any]:
    """N_t, L_x, L_y [σ], φ, p [ε/σ²], G₀ = G′(ω = 10⁻⁷) [ε/σ²] of the linear response, ρ
    [m/σ²] and ω_s = √(G₀/ρ)/L_y [1/τ] of a packing: the packing's columns of a geometry row."""
    from foamshear.linear.response import linear_response

    static = linear_response(p, [1e-7], damping=damping, particles=False)
    g0, rho = float(static.G_storage[0]), float(static.dataset.attrs["rho"])
    return {"n_total": p.n_total, "Lx": p.lx, "Ly": p.ly, "phi": float(p.attrs["phi"]),
            "pressure": p.attrs["pressure"], "G0": g0, "rho": rho,
            "omega_s": math.sqrt(g0 / rho) / p.ly}  # fmt: skip


def geometry_row(
    out: Path,
    geometry: str,
    seed: int,
    damping: float = 2.0,
    log: Log = print,
    phi: float = 0.86,
) -> dict[str, Any]:
    """ω_p, n (the paper's construction), ω_d (τ = 0.05, 0.1), G₀, ω_s = √(G₀/ρ)/L_y of the
    linear response of one packing (cached as JSON).

    A packing that is unjammed at ``phi`` (no force network, no static modulus) gives a row with
    ``status`` = "unjammed" and NaN frequencies.
    """
    from foamshear.linear.response import linear_response
    from foamshear.paper.study.phase import phase_metrics

    path = _geometry_path(out, geometry, seed, damping, phi)
    if path.is_file():
        return dict(json.loads(path.read_text()))
    try:
        p = geometry_packing(out, geometry, seed, phi)
    except ValueError as exc:
        if "unjammed" not in str(exc):
            raise
        nan = math.nan
        row = {"geometry": geometry, "seed": seed, "damping": damping, "phi": phi,
               "status": "unjammed", "pressure": 0.0, "G0": 0.0, "omega_s": 0.0,
               "omega_p": nan, "n": nan, "n_err": nan, "omega_d_005": nan,
               "omega_d_01": nan, "omega_d_lowest": nan}  # fmt: skip
        _write_json(path, row)
        log(f"{geometry} seed {seed} phi {phi:g}: unjammed")
        return row
    t0 = time.perf_counter()
    lr = linear_response(p, OMEGAS, damping=damping, particles=False)
    pm = phase_metrics(lr.omega, lr.Delta)
    row = {
        "geometry": geometry, "seed": seed, "damping": damping, **_packing_numbers(p, damping),
        "omega_p": pm.omega_p, "n": pm.n, "n_err": pm.n_err,
        "omega_d_005": lr.profile_shape(0.05).omega_d, "omega_d_01": lr.profile_shape(0.1).omega_d,
        "omega_d_lowest": lr.profile_shape(0.05, reference="lowest").omega_d,
        "wall_s": time.perf_counter() - t0, "status": "ok",
    }  # fmt: skip
    _write_json(path, row)
    log(f"{geometry} seed {seed} phi {phi:g} b* {damping:g}: omega_p {row['omega_p']:.3g}, "
        f"omega_d {row['omega_d_01']:.3g}")  # fmt: skip
    return row


def geometry_table(
    rows: Sequence[dict[str, Any]], crossovers: dict[str, float]
) -> list[dict[str, Any]]:
    """Mean ± std over seeds of each geometry's linear-response numbers and of ω_p/ω_c and
    ω_d/ω_c, ω_c = 2πγ̇_c for every γ̇_c of ``crossovers`` (name: γ̇_c [1/τ]), beside the
    paper's simulation and the raft (`foamshear.paper.reference`).

    The flow curves (γ̇_c) are those of the paper's geometry: the raft geometry has none, so its
    ratios move with ω_p and ω_d alone.
    """
    from foamshear.paper.reference import EXPERIMENT, SIMULATION

    out: list[dict[str, Any]] = []
    keys = ["n_total", "Lx", "Ly", "phi", "pressure", "G0", "omega_s", "omega_p", "n",
            "omega_d_01", "omega_d_005", "omega_d_lowest"]  # fmt: skip
    for geometry in sorted({r["geometry"] for r in rows}, key=lambda g: g != "paper"):
        rs = [r for r in rows if r["geometry"] == geometry]
        entry: dict[str, Any] = {"source": f"foamshear, {geometry} geometry", "seeds": len(rs)}
        for k in keys:
            m, sd, n = _mean_std([r.get(k, math.nan) for r in rs])
            entry[k], entry[f"{k}_std"], entry[f"{k}_n"] = m, sd, n
        for name, gc in crossovers.items():
            oc = 2 * math.pi * gc
            for w in ("omega_p", "omega_d_01"):
                m, sd, n = _mean_std([r.get(w, math.nan) / oc for r in rs])
                entry[f"{w}/omega_c[{name}]"], entry[f"{w}/omega_c[{name}]_std"] = m, sd
        out.append(entry)
    sim_c = (SIMULATION["gamma_dot_c"].low, SIMULATION["gamma_dot_c"].high)
    sim = {"source": "paper, simulation (N_t = 1280, 48σ gap)", "omega_p": 0.015,
           "omega_d_01": 0.02, "n": 2.8, "n_std": 0.3,
           "omega_p/omega_c[paper]": f"{0.015 / (2 * math.pi * sim_c[1]):.3g}–"
                                     f"{0.015 / (2 * math.pi * sim_c[0]):.3g}",
           "omega_d_01/omega_c[paper]": f"{0.02 / (2 * math.pi * sim_c[1]):.3g}–"
                                        f"{0.02 / (2 * math.pi * sim_c[0]):.3g}"}  # fmt: skip
    oc_exp = 2 * math.pi * float(EXPERIMENT["gamma_dot_c"].value or math.nan)
    wp, wpe = EXPERIMENT["omega_p"].value, EXPERIMENT["omega_p"].err
    wd, wde = EXPERIMENT["omega_d"].value, EXPERIMENT["omega_d"].err
    raft = {"source": "paper, bubble raft (9 cm gap ≈ 36 small diameters)", "omega_p": wp,
            "omega_p_std": wpe, "omega_d_01": wd, "omega_d_01_std": wde,
            "omega_p/omega_c[paper]": float(wp or math.nan) / oc_exp,
            "omega_p/omega_c[paper]_std": float(wpe or math.nan) / oc_exp,
            "omega_d_01/omega_c[paper]": float(wd or math.nan) / oc_exp,
            "omega_d_01/omega_c[paper]_std": float(wde or math.nan) / oc_exp}  # fmt: skip
    return [*out, sim, raft]


# ------------------------------------------------------------------------------------------------
# The calibration of φ and b* at both geometries (linear response, A → 0)
# ------------------------------------------------------------------------------------------------
#: The two geometries of `geometry_packing`.
GEOMETRIES = ("paper", "raft")


def series_of(
    phi_ref: float, damping_ref: float, dampings: Sequence[float], phis: Sequence[float]
) -> list[tuple[float, float]]:
    """The (φ, b*) series of a reproduction: b* at ``phi_ref``, then φ at ``damping_ref`` (the
    reference once); `foamshear.paper.reproduce.Preset.series` is this rule."""
    out = [(float(phi_ref), float(b)) for b in dampings]
    out += [(float(p), float(damping_ref)) for p in phis if (p, damping_ref) not in out]
    return out


def calibration_series(preset: str = "full") -> list[tuple[float, float]]:
    """`series_of` the ``[series]`` table of a package preset (``paper/presets/<name>.toml``),
    read as data: this module sits below `foamshear.paper.reproduce`, which imports it."""
    import tomllib
    from importlib.resources import files

    text = files("foamshear.paper").joinpath("presets", f"{preset}.toml").read_text("utf-8")
    t = tomllib.loads(text)["series"]
    return series_of(t["phi_ref"], t["damping_ref"], t["dampings"], t["phis"])


def calibration_scan(
    out: Path,
    seeds: Sequence[int] = (0, 1, 2),
    preset: str = "full",
    geometries: Sequence[str] = GEOMETRIES,
    log: Log = print,
) -> list[dict[str, Any]]:
    """`geometry_row` of every (φ, b*) of ``preset``'s series, geometry and seed (resumable:
    each row is its own JSON file; all of one seed before the next)."""
    rows = []
    for seed in seeds:
        for geometry in geometries:
            for phi, b in calibration_series(preset):
                rows.append(geometry_row(out, geometry, seed, damping=b, log=log, phi=phi))
    return rows


def point_key(row: Mapping[str, Any]) -> tuple[str, float, float]:
    """(geometry, φ, b*) of a calibration row, φ and b* rounded to 4 digits: the key that
    `calibration_table` groups by and `own_crossovers` gives its γ̇_c under."""
    return (str(row["geometry"]), round(float(row["phi"]), 4), round(float(row["damping"]), 4))


def calibration_flow_dir(out: Path, geometry: str, seed: int, phi: float, damping: float) -> Path:
    """The flow curve of one calibration point (the study's own at the reference point, paper
    geometry, φ = 0.86, b* = 2)."""
    if geometry == "paper" and math.isclose(phi, 0.86) and math.isclose(damping, 2.0):
        return Path(out) / "flow" / f"n1280_s{seed}"
    return Path(out) / "flow" / "calibration" / f"{geometry}_s{seed}_phi{phi:g}_b{damping:g}"


def calibration_flows(
    out: Path, seed: int = 0, preset: str = "full", geometry: str = "paper", log: Log = print
) -> None:
    """The flow curve (`flow_curve_down` at `CALIBRATION_RATES`, a first rate that blows up from
    rest skipped) of every (φ, b*) of ``preset``'s series for one geometry and seed, and the AQS
    run of each φ (`geometry_aqs`); curves on disk are continued, not rerun."""
    for phi, b in calibration_series(preset):
        where = calibration_flow_dir(out, geometry, seed, phi, b)
        if len(list(where.glob("rate*/run.nc"))) >= len(CALIBRATION_RATES):
            continue
        try:
            packing = geometry_packing(out, geometry, seed, phi)
        except ValueError as exc:
            if "unjammed" not in str(exc):
                raise
            log(f"{geometry} seed {seed} phi {phi:g}: unjammed, no flow curve")
            continue
        t0 = time.perf_counter()
        log(f"flow curve {geometry} seed {seed} phi {phi:g} b* {b:g}")
        flow_curve_down(where, packing, CALIBRATION_RATES, damping=b, log=log,
                        skip_blown_start=True)  # fmt: skip
        log(f"  done in {time.perf_counter() - t0:.0f} s")
        geometry_aqs(out, geometry, seed, phi, run_missing=True, log=log)


def geometry_aqs(
    out: Path, geometry: str, seed: int, phi: float, run_missing: bool = False, log: Log = print
) -> tuple[Any, dict[str, Any]] | None:
    """The AQS run of a `geometry_packing` and its (``strain_step``, ``max_strain``), or None.

    The paper geometry's packings are the store's (`make_packing`, the same positions): its
    record (`store_aqs` of `STATE_POINT_AQS_RUN`).  Other geometries keep theirs in
    ``OUT/geometry/aqs/{geometry}_s{seed}_phi{φ}``, a `STATE_POINT_AQS_RUN` made there if
    missing and ``run_missing`` (resumable from its checkpoint); an unjammed packing has none.
    """
    from foamshear.engine.quasistatic import simulate_quasistatic
    from foamshear.engine.simulation import Run

    if geometry == "paper":
        pk = {"n_total": 1280, "phi": phi, "size_ratio": 2.0, "aspect": 1.0, "seed": seed}
        return store_aqs(Path(out) / "store", pk, STATE_POINT_AQS_RUN, run_missing, log=log)
    where = Path(out) / "geometry" / "aqs" / f"{geometry}_s{seed}_phi{phi:g}"
    if (where / "run.nc").is_file():
        return Run.load(where), STATE_POINT_AQS_RUN
    if not run_missing:
        return None
    try:
        packing = geometry_packing(out, geometry, seed, phi)
    except ValueError as exc:
        if "unjammed" not in str(exc):
            raise
        return None
    where.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    step = STATE_POINT_AQS_RUN
    run = simulate_quasistatic(packing, strain_step=step["strain_step"],
                               max_strain=step["max_strain"],
                               checkpoint=where / "checkpoint.npz")  # fmt: skip
    run.save(where)
    log(f"AQS {geometry} seed {seed} phi {phi:g}: {time.perf_counter() - t0:.0f} s")
    return run, STATE_POINT_AQS_RUN


def point_crossover(
    out: Path, geometry: str, seed: int, phi: float, damping: float
) -> dict[str, Any]:
    """γ̇_c of one calibration point by the three definitions of `seed_row`.

    The flow curve (`calibration_flow_dir`) is read on `CALIBRATION_WINDOW`, at every point the
    same; σ_y is that of the point's packing (`geometry_aqs`): it does not depend on b*, AQS
    has no dynamics.  ``status`` is "ok", "no flow curve" or "no AQS run".
    ``hb10_extrapolated`` is True where (10σ_y/K)^(1/n) lies below the lowest rate run.
    """
    from foamshear.analysis.yielding import QuasistaticCurve, YieldCrossover

    row: dict[str, Any] = {"geometry": geometry, "seed": seed, "phi": phi, "damping": damping}
    paths = sorted(calibration_flow_dir(out, geometry, seed, phi, damping).glob("rate*/run.nc"))
    if len(paths) < 5:
        return {**row, "status": "no flow curve"}
    found = geometry_aqs(out, geometry, seed, phi, run_missing=False)
    if found is None:
        return {**row, "status": "no AQS run"}
    run, aqs = found
    qc = QuasistaticCurve().compute(run.dataset)
    pts = flow_points([p.parent for p in paths], window=CALIBRATION_WINDOW)
    yc = YieldCrossover().compute(pts["shear_rate"], pts["stress"], qc.yield_stress,
                                  pts["stress_err"], pts["stationary"])  # fmt: skip
    row.update(
        status="ok", sigma_y=qc.yield_stress, sigma_y_err=qc.yield_stress_err,
        aqs_strain_step=float(aqs["strain_step"]), hb_K=yc.hb_K, hb_n=yc.hb_n,
        hb_rms_relative=yc.hb_rms_relative, gamma_dot_rule=yc.gamma_dot_rule,
        gamma_dot_hb10=yc.gamma_dot_hb10, gamma_dot_2sy=yc.gamma_dot_2sy,
        hb10_extrapolated=bool(yc.gamma_dot_hb10 < float(np.min(pts["shear_rate"]))),
        lowest_rate=float(np.min(pts["shear_rate"])), lowest_ratio=yc.lowest_ratio,
        flow_points=len(pts["shear_rate"]), flow_wall_s=float(np.nansum(pts["wall_s"])),
    )  # fmt: skip
    return row


#: The crossovers that `own_crossovers` gives each point: name → `point_crossover` key.
OWN_CROSSOVERS = {"hb10_own": "gamma_dot_hb10", "rule_own": "gamma_dot_rule"}


def own_crossovers(
    out: Path,
    seeds: Sequence[int] = (0, 1, 2),
    preset: str = "full",
    rows: Sequence[dict[str, Any]] | None = None,
) -> tuple[list[dict[str, Any]], dict[str, dict[tuple[str, float, float], tuple[float, float]]]]:
    """Every point's own γ̇_c (`point_crossover` of each seed), for `calibration_table`.

    ``rows``: `point_crossover` rows already made (e.g. the ``own_crossovers`` that
    `write_calibration` saved), taken instead of reading the flow curves again.

    Returns
    -------
    rows : list of dict
        `point_crossover` of every seed and (geometry, φ, b*) of ``preset``'s series.
    crossovers : dict
        `OWN_CROSSOVERS` name → {(geometry, φ, b*): (γ̇_c, error)} [1/τ]: the mean and standard
        deviation over the seeds with status "ok"; a point with one such seed has the relative
        standard deviation of the reference point (paper geometry, φ = 0.86, b* = 2) as its
        error.
    """
    if rows is None:
        rows = [point_crossover(out, g, seed, phi, b) for seed in seeds
                for g in GEOMETRIES for phi, b in calibration_series(preset)]  # fmt: skip
    rows = [r for r in rows if r["seed"] in seeds]
    crossovers: dict[str, dict[tuple[str, float, float], tuple[float, float]]] = {}
    for name, key in OWN_CROSSOVERS.items():
        per: dict[tuple[str, float, float], list[float]] = {}
        for r in rows:
            if r["status"] == "ok":
                per.setdefault(point_key(r), []).append(r[key])
        m_ref, sd_ref, _ = _mean_std(per.get(("paper", 0.86, 2.0), []))
        crossovers[name] = {}
        for at, values in per.items():
            m, sd, n = _mean_std(values)
            crossovers[name][at] = (m, sd if n > 1 else m * sd_ref / m_ref)
    return rows, crossovers


def calibration_table(
    rows: Sequence[dict[str, Any]],
    crossovers: Mapping[
        str, tuple[float, float] | Mapping[tuple[str, float, float], tuple[float, float]]
    ],
    omega_d_key: str = "omega_d_01",
) -> dict[str, Any]:
    """ω_d/ω_c and ω_p/ω_c of every (geometry, φ, b*) and the raft calibration of each geometry.

    Parameters
    ----------
    rows : sequence of dict
        `geometry_row` results (several seeds per point).
    crossovers : mapping
        name → (γ̇_c, its error) [1/τ], ω_c = 2πγ̇_c the same for every (φ, b*); or name →
        {(geometry, φ, b*): (γ̇_c, error)}, each point's own (`own_crossovers`; a point not in
        it has NaN ratios).
    omega_d_key : str
        The ω_d of the rows (``"omega_d_01"``: τ = 0.1, the geometry table's).

    Returns
    -------
    dict
        ``points``: one row per (geometry, φ, b*) with the seed mean, standard deviation and
        count of ω_p, ω_d, n, G₀ and, per crossover, the ratios with the standard error of the
        seed mean combined with the relative error of ω_c, and ω_p/ω_d (no ω_c: the raft's is
        ``experiment["omega_p_over_omega_d"]``); ``calibration``: per geometry and
        crossover, `foamshear.experiment.calibration.calibrate` of those ratios against the
        raft's (`foamshear.paper.reference.experimental_ratios`) — best point, χ², the points
        within 1σ of both, and every point's z.
    """
    import pandas as pd

    from foamshear.experiment.calibration import calibrate
    from foamshear.paper.reference import experimental_ratios

    groups: dict[tuple[str, float, float], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(point_key(r), []).append(r)
    points = []
    nan = math.nan
    for (geometry, phi, b), rs in sorted(groups.items(), key=lambda kv: (kv[0][0] != "paper",
                                                                          kv[0])):  # fmt: skip
        unjammed = sum(r.get("status") == "unjammed" for r in rs)
        entry: dict[str, Any] = {"geometry": geometry, "phi": phi, "damping": b,
                                 "seeds": len(rs), "unjammed": unjammed}  # fmt: skip
        for k in ("G0", "pressure", "omega_p", "n", "omega_d_01", "omega_d_005", "omega_s"):
            m, sd, n = _mean_std([r.get(k, math.nan) for r in rs])
            entry[k], entry[f"{k}_std"], entry[f"{k}_n"] = m, sd, n
        # ω_p/ω_d needs no ω_c: standard errors of the two seed means in quadrature
        rel = [entry[f"{w}_std"] / math.sqrt(entry[f"{w}_n"]) / entry[w]
               if entry[f"{w}_n"] > 1 else math.nan for w in ("omega_p", omega_d_key)]  # fmt: skip
        entry["omega_p_over_omega_d"] = entry["omega_p"] / entry[omega_d_key]
        entry["omega_p_over_omega_d_err"] = abs(entry["omega_p_over_omega_d"]) * math.hypot(*rel)
        for name, of in crossovers.items():
            gc, gc_err = of if isinstance(of, tuple) else of.get((geometry, phi, b), (nan, nan))
            oc, rel_c = 2 * math.pi * gc, gc_err / gc
            for which, w in (("d", omega_d_key), ("p", "omega_p")):
                m, sd, n = entry[w], entry[f"{w}_std"], entry[f"{w}_n"]
                se = sd / math.sqrt(n) if n > 1 else math.nan
                r = m / oc
                entry[f"omega_{which}_over_omega_c[{name}]"] = r
                entry[f"omega_{which}_over_omega_c_err[{name}]"] = abs(r) * math.hypot(
                    se / m if n > 1 else math.nan, rel_c
                )
        points.append(entry)
    calibration: dict[str, Any] = {}
    exp = experimental_ratios()
    for geometry in sorted({p["geometry"] for p in points}, key=lambda g: g != "paper"):
        for name in crossovers:
            table = pd.DataFrame([
                {"phi": p["phi"], "damping": p["damping"],
                 **{f"omega_{w}_over_omega_c{e}": p[f"omega_{w}_over_omega_c{e}[{name}]"]
                    for w in ("d", "p") for e in ("", "_err")}}
                for p in points if p["geometry"] == geometry
            ])  # fmt: skip
            where = f"{geometry}[{name}]"
            try:
                cal = calibrate(table, exp)
            except ValueError as exc:
                calibration[where] = {"status": f"not determined: {exc}"}
                continue
            t = cal.table
            calibration[where] = {
                "status": "ok", "geometry": geometry, "crossover": name,
                **({"gamma_dot_c": of[0], "gamma_dot_c_err": of[1]}
                   if isinstance(of := crossovers[name], tuple) else {"gamma_dot_c": "own"}),
                **cal.to_dict(),
                "z": [{"phi": float(a), "damping": float(b), "z_d": float(zd), "z_p": float(zp),
                       "chi2": float(c)}
                      for a, b, zd, zp, c in zip(t["phi"], t["damping"], t["z_d"], t["z_p"],
                                                 t["chi2"], strict=True)],
            }  # fmt: skip
    wp_wd = exp.omega_p / exp.omega_d
    wp_wd_err = wp_wd * math.hypot(exp.omega_p_err / exp.omega_p, exp.omega_d_err / exp.omega_d)
    return {"points": points, "calibration": calibration, "omega_d": omega_d_key,
            "experiment": {"omega_d_over_omega_c": list(exp.ratio("d")),
                           "omega_p_over_omega_c": list(exp.ratio("p")),
                           "omega_p_over_omega_d": [wp_wd, wp_wd_err]}}  # fmt: skip


#: What the names of `reference_crossovers` stand for (figure titles).
CROSSOVER_LABELS = {
    "hb10": "(10σ_y/K)^(1/n)",
    "rule": "the 10 % rule",
    "hb10_own": "(10σ_y/K)^(1/n)",
    "rule_own": "the 10 % rule",
}


def write_calibration_figure(path: Path, table: dict[str, Any], crossover: str) -> Path:
    """ω_d/ω_c and ω_p/ω_c against b* (φ = 0.86) and φ (b* = 2) for both geometries, with the
    raft's band (the paper's figure 13 in the A → 0 limit), as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = table["points"]
    exp = table["experiment"]
    extrapolated = set()
    if crossover == "hb10_own":  # points whose own γ̇₁₀ lies below their lowest rate
        below = [r for r in table.get("own_crossovers", []) if r.get("hb10_extrapolated")]
        extrapolated = {point_key(r) for r in below}
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.6), sharey="row")
    style = {"paper": ("o-", "tab:blue", "paper geometry (N_t = 1280, 48σ)"),
             "raft": ("s--", "tab:orange", "raft geometry (4 : 1, 36σ)")}  # fmt: skip
    for row, which in enumerate(("d", "p")):
        r_exp, e_exp = exp[f"omega_{which}_over_omega_c"]
        for col, (var, fixed, fval) in enumerate((("damping", "phi", 0.86),
                                                  ("phi", "damping", 2.0))):  # fmt: skip
            ax = axes[row, col]
            ax.axhspan(r_exp - e_exp, r_exp + e_exp, color="0.8", label="raft (± error)")
            for geometry, (fmt, color, label) in style.items():
                sel = sorted((p for p in pts if p["geometry"] == geometry
                              and math.isclose(p[fixed], fval)), key=lambda p: p[var])  # fmt: skip
                if not sel:
                    continue
                x = [p[var] for p in sel]
                y = [p[f"omega_{which}_over_omega_c[{crossover}]"] for p in sel]
                e = [p[f"omega_{which}_over_omega_c_err[{crossover}]"] for p in sel]
                ax.errorbar(x, y, yerr=e, fmt=fmt, color=color, ms=4, capsize=2, label=label)
                out = [(p[var], yy) for p, yy in zip(sel, y, strict=True)
                       if (geometry, p["phi"], p["damping"]) in extrapolated]  # fmt: skip
                if out:
                    ax.plot(*zip(*out, strict=True), fmt[0], ms=9, mfc="none", color="k",
                            label="γ̇₁₀ below the rates run")  # fmt: skip
            ax.set_xlabel("b*" if var == "damping" else "φ")
            ax.set_title(f"{'φ = 0.86' if var == 'damping' else 'b* = 2'}", fontsize=9)
            if col == 0:
                ax.set_ylabel(f"ω_{which}/ω_c")
            ax.set_yscale("log")
    axes[0, 0].legend(fontsize=7)
    name = CROSSOVER_LABELS.get(crossover, crossover)
    whose = ("each point's own flow curves (γ̇ ≥ 9·10⁻⁵)" if crossover.endswith("_own")
             else "the paper geometry's flow curves (φ = 0.86, b* = 2), the same for every "
                  "point")  # fmt: skip
    title = f"linear response (A → 0); ω_c = 2πγ̇_c, γ̇_c: {name} of {whose}"
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# ------------------------------------------------------------------------------------------------
# Every state point of `reproduce` and of the phase study: p, φ − φ_J, G₀, σ_y
# ------------------------------------------------------------------------------------------------
#: The packings of `reproduce`'s presets (``test``, ``quick``, ``full``) and of the phase study
#: (``phase_study.toml`` and its quick preset), one entry per (N_t, L_x/L_y, φ) with the seeds
#: they use and where.  p, φ_J, G₀ and σ_y depend on the packing alone, not on b* or the damping
#: law.
STATE_POINTS: tuple[tuple[int, float, float, tuple[int, ...], str], ...] = (
    (160, 1.0, 0.86, (0,), "test"),
    (160, 1.0, 0.90, (0,), "test"),
    (320, 1.0, 0.84, (0,), "study flow curves"),
    (320, 1.0, 0.86, (0, 1, 2, 3, 4), "quick; study size, flow curves; quick study"),
    (320, 1.0, 0.88, (0,), "quick; study flow curves"),
    (320, 1.0, 0.90, (0, 1, 2), "quick; study flow curves; quick study"),
    (320, 1.0, 0.92, (0,), "study flow curves"),
    (1280, 1.0, 0.84, (0, 1, 2, 3, 4), "study packings"),
    (1280, 1.0, 0.85, (0,), "full"),
    (1280, 1.0, 0.86, (0, 1, 2, 3, 4), "full (reference); study"),
    (1280, 1.0, 0.87, (0,), "full"),
    (1280, 1.0, 0.88, (0, 1, 2, 3, 4), "full; study packings"),
    (1280, 1.0, 0.89, (0,), "full"),
    (1280, 1.0, 0.90, (0, 1, 2, 3, 4), "full; study packings"),
    (1280, 1.0, 0.92, (0, 1, 2, 3, 4), "study packings"),
    (1280, 0.5, 0.86, (0, 1, 2), "study aspect"),
    (1280, 2.0, 0.86, (0, 1, 2), "study aspect"),
    (5120, 1.0, 0.86, (0, 1, 2), "study size"),
    (720, 1.0, 0.86, (0, 1, 2), "study finite size"),
    (2880, 1.0, 0.86, (0, 1, 2), "study finite size"),
    (11520, 1.0, 0.86, (0, 1, 2), "study finite size"),
    (20480, 1.0, 0.86, (0, 1, 2), "study finite size"),
    (23040, 1.0, 0.86, (0, 1, 2), "study finite size"),
)
#: The largest N_t whose state points get an AQS run (`state_point_plan`).
MID_STATE_POINT = 11520

#: The AQS run of a state point: a coarser step than `AQS_RUN` (its bias: docs/quasistatic.md).
STATE_POINT_AQS_RUN = {"strain_step": 1e-3, "max_strain": 1.5}


def jamming_phis(n_total: int) -> tuple[float, ...]:
    """The φ of the jamming scan of a size: `JAMMING_PHIS`, below N_t = 1280 `JAMMING_PHIS_320`."""
    return JAMMING_PHIS if n_total >= 1280 else JAMMING_PHIS_320


def state_point_seed(
    out: Path,
    n_total: int,
    phi: float,
    seed: int,
    aspect: float = 1.0,
    aqs_run: dict[str, Any] | None = None,
    jamming: bool = True,
    run_missing: bool = True,
    log: Log = print,
) -> dict[str, Any]:
    """p, φ_J, φ − φ_J, G₀ and (with ``aqs_run``) σ_y, γ_y and γ₀/γ_y of one packing.

    Parameters
    ----------
    out : Path
        The study folder (packings and AQS records in its store, caches as `seed_row`'s).
    n_total, phi, seed, aspect
        The packing (`make_packing`, size ratio 2).
    aqs_run : dict, optional
        The AQS run (``strain_step``, ``max_strain``); None: no σ_y.  Where the store holds a
        complete `AQS_RUN` of the packing (the study's finer step), that one is used instead.
    jamming : bool
        Run the seed's jamming scan (`jamming_phis`) if it is not on disk; else φ_J only from
        a scan that is.
    run_missing : bool
        False: only read what is on disk (a packing, scan or AQS record not there is left out;
        G₀ of a packing there is computed).

    Returns
    -------
    dict
        ``status`` ("ok" or "unjammed": p = G₀ = σ_y = 0), the packing, ``pressure`` [ε/σ²],
        ``phi_J``, ``phi_J_err``, ``phi_minus_phi_J``, ``G0`` [ε/σ²], ``Ly`` [σ] and, where
        measured, ``sigma_y``, ``sigma_y_err`` [ε/σ²], ``gamma_y`` = σ_y/G₀, ``gamma0_over_gamma_y``
        (γ₀ = A/L_y at the default amplitude A), ``events_per_strain``, ``aqs_strain_step``,
        ``aqs_max_strain``, ``aqs_wall_s`` [s].
    """
    from foamshear.analysis.yielding import QuasistaticCurve
    from foamshear.model.packing import Packing
    from foamshear.model.params import OscillatoryParams, default
    from foamshear.workflow.quasistatic import make_packing_task
    from foamshear.workflow.store import Store, packing_key

    out = Path(out)
    row: dict[str, Any] = {"n_total": n_total, "aspect": aspect, "phi": phi, "seed": seed}
    scan = out / "jamming" / f"n{n_total}{_aspect_tag(aspect)}_s{seed}.json"
    if (jamming and run_missing) or scan.is_file():
        try:
            fit = jamming_scan(out, n_total, seed, jamming_phis(n_total), log=log, aspect=aspect)
            row.update(phi_J=fit["fit"].phi_j, phi_J_err=fit["fit"].phi_j_err,
                       phi_minus_phi_J=phi - fit["fit"].phi_j)  # fmt: skip
        except ValueError as exc:
            row["phi_J_status"] = f"not determined: {exc}"
    pk = {"n_total": n_total, "phi": phi, "size_ratio": 2.0, "aspect": aspect, "seed": seed}
    root = out / "store"
    Store(str(root))
    there = Store(str(root), create=False).status(packing_key(pk), "packings")
    if not run_missing and there == "missing":
        return {**row, "status": "not run"}
    made = make_packing_task(str(root), pk)
    if made["status"] == "failed":
        if "unjammed" not in str(made.get("error")):
            raise RuntimeError(f"packing {pk}: {made['error']}")
        row.update(status="unjammed", pressure=0.0, G0=0.0)
        if aqs_run is not None:
            row.update(sigma_y=0.0, sigma_y_err=0.0)
        return row
    packing = Packing.load(Store(str(root), create=False).packing_dir(packing_key(pk))
                           / "packing.gsd")  # fmt: skip
    g0 = static_modulus(out, packing, log=log)["G0"]
    row.update(status="ok", pressure=float(packing.attrs["pressure"]), G0=g0, Ly=packing.ly)
    if aqs_run is None:
        return row
    found = store_aqs(root, pk, aqs_run, run_missing, log=log)
    if found is None:
        return row
    run, aqs_run = found
    qc = QuasistaticCurve().compute(run.dataset)
    gamma0 = default(OscillatoryParams, "amplitude") / packing.ly
    row.update(
        sigma_y=qc.yield_stress, sigma_y_err=qc.yield_stress_err,
        gamma_y=qc.yield_stress / g0 if g0 > 0 else math.nan,
        gamma0_over_gamma_y=gamma0 * g0 / qc.yield_stress if qc.yield_stress > 0 else math.nan,
        events_per_strain=qc.event_rate, aqs_strain_step=float(aqs_run["strain_step"]),
        aqs_max_strain=float(aqs_run["max_strain"]),
        aqs_wall_s=float(run.dataset.attrs["wall_time_s"]),
    )  # fmt: skip
    return row


#: Columns of the state-point table: (key of `state_point_seed`, symbol, unit).
STATE_POINT_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("pressure", "p", "ε/σ²"),
    ("phi_J", "φ_J", "1"),
    ("phi_minus_phi_J", "φ − φ_J", "1"),
    ("G0", "G₀", "ε/σ²"),
    ("sigma_y", "σ_y", "ε/σ²"),
    ("gamma_y", "γ_y = σ_y/G₀", "1"),
    ("gamma0_over_gamma_y", "γ₀/γ_y", "1"),
)


def merge_seed_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (N_t, aspect, φ, seed): the rows of one seed merged in order, a later row's
    entries winning."""
    merged: dict[tuple[int, float, float, int], dict[str, Any]] = {}
    for r in rows:
        k = (int(r["n_total"]), round(float(r.get("aspect", 1.0)), 6), round(float(r["phi"]), 6),
             int(r["seed"]))  # fmt: skip
        merged[k] = {**merged.get(k, {}), **r}
    return list(merged.values())


def state_point_table(
    seed_rows: Sequence[dict[str, Any]],
    points: Sequence[tuple[int, float, float, tuple[int, ...], str]] = STATE_POINTS,
) -> list[dict[str, Any]]:
    """One row per state point of ``points``: mean, standard deviation over seeds and count of
    every `STATE_POINT_COLUMNS` quantity of ``seed_rows``, with the seeds measured for each and
    the δγ of its σ_y.  Several rows of one seed (a plan measures a seed in steps) are merged
    (`merge_seed_rows`)."""
    seed_rows = merge_seed_rows(seed_rows)
    out = []
    for n_total, aspect, phi, seeds, used in points:
        rs = [r for r in seed_rows if r["n_total"] == n_total and math.isclose(r["phi"], phi)
              and math.isclose(r.get("aspect", 1.0), aspect) and r["seed"] in seeds]  # fmt: skip
        unjammed = sum(r.get("status") == "unjammed" for r in rs)
        row: dict[str, Any] = {"n_total": n_total, "aspect": aspect, "phi": phi,
                               "seeds_used": " ".join(map(str, seeds)), "used_by": used,
                               "unjammed": unjammed}  # fmt: skip
        for q, _, _ in STATE_POINT_COLUMNS:
            have = [r for r in rs if math.isfinite(r.get(q, math.nan))]
            m, sd, n = _mean_std([r[q] for r in have])
            row[q], row[f"{q}_std"], row[f"{q}_n"] = m, sd, n
            row[f"{q}_seeds"] = " ".join(str(r["seed"]) for r in have)
        steps = sorted({r["aqs_strain_step"] for r in rs if "aqs_strain_step" in r})
        row["aqs_strain_step"] = " ".join(f"{s:g}" for s in steps)
        out.append(row)
    return out


def state_point_plan() -> list[tuple[int, float, float, int, bool, bool]]:
    """The order in which `state_points` measures the seeds of `STATE_POINTS`: (N_t, aspect,
    φ, seed, jamming scan?, AQS?), cheapest and most used first.

    1. p, φ_J and G₀ of every seed whose jamming scan is cheap (N_t ≤ 1280, square cell, seeds
       0–2), and of seeds 0–2 at N_t = 320;
    2. σ_y (AQS) of seed 0 at every φ of N_t = 1280 and of every seed at N_t ≤ 320;
    3. the two aspect ratios (seed 0: scan and AQS; seeds 1, 2: p and G₀);
    4. seeds 3, 4 at N_t = 1280 (their scans), σ_y of seeds 1, 2 at N_t = 1280;
    5. σ_y of seeds 3, 4 of the paper's system (N_t = 1280, φ = 0.86);
    6. N_t > 1280 (2880 … 23040, three seeds each): p, G₀ and φ_J (a scan of eight packings,
       4–15 min on one core at N_t ≥ 11520);
    7. σ_y of those up to `MID_STATE_POINT` (2880, 5120, 11520), smallest first; none above
       (an AQS run of 1500 minimisations of 20,480 bubbles is some 3–4 core-hours).
    """
    plan: list[tuple[int, float, float, int, bool, bool]] = []
    pts = STATE_POINTS
    square = [(n, a, phi, seeds) for n, a, phi, seeds, _ in pts if a == 1.0 and n <= 1280]
    plan += [(n, 1.0, phi, s, True, False) for n, _, phi, seeds in square for s in seeds
             if s <= 2]  # fmt: skip
    plan += [(n, 1.0, phi, 0, True, True) for n, _, phi, _ in square if n == 1280]
    plan += [(n, 1.0, phi, s, True, True) for n, _, phi, seeds in square for s in seeds
             if n < 1280]  # fmt: skip
    plan += [(n, a, phi, s, s == 0, s == 0) for n, a, phi, seeds, _ in pts if a != 1.0
             for s in seeds]  # fmt: skip
    plan += [(n, 1.0, phi, s, True, False) for n, _, phi, seeds in square for s in seeds
             if s > 2]  # fmt: skip
    plan += [(n, 1.0, phi, s, True, True) for n, _, phi, seeds in square for s in seeds
             if n == 1280 and s in (1, 2)]  # fmt: skip
    plan += [(1280, 1.0, 0.86, s, False, True) for s in (3, 4)]
    mid = [(n, a, phi, seeds) for n, a, phi, seeds, _ in pts if 1280 < n <= MID_STATE_POINT]
    plan += [(n, a, phi, s, True, False) for n, a, phi, seeds in mid for s in seeds]
    plan += [(n, a, phi, s, True, False) for n, a, phi, seeds, _ in pts
             if n > MID_STATE_POINT for s in seeds]  # fmt: skip
    plan += [(n, a, phi, s, False, True) for n, a, phi, seeds in mid for s in seeds]
    return plan


def state_points(
    out: Path,
    plan: Sequence[tuple[int, float, float, int, bool, bool]],
    log: Log = print,
    run_missing: bool = True,
) -> list[dict[str, Any]]:
    """`state_point_seed` of every (N_t, aspect, φ, seed, jamming scan?, AQS?) of ``plan``, in
    that order (resumable), with `STATE_POINT_AQS_RUN`."""
    rows = []
    for n_total, aspect, phi, seed, jam, aqs in plan:
        t0 = time.perf_counter()
        rows.append(state_point_seed(out, n_total, phi, seed, aspect,
                                     STATE_POINT_AQS_RUN if aqs else None, jamming=jam,
                                     run_missing=run_missing, log=log))  # fmt: skip
        log(f"state point N_t={n_total} a={aspect:g} phi={phi:g} seed {seed}: "
            f"{time.perf_counter() - t0:.0f} s")  # fmt: skip
    return rows


# ------------------------------------------------------------------------------------------------
# The near-jamming collapse (flow curves of one seed at several φ)
# ------------------------------------------------------------------------------------------------
#: Packing fractions of the collapse (N_t = 320); φ = 0.86 is the seed's flow curve of the study.
COLLAPSE_PHIS = (0.855, 0.86, 0.87, 0.88, 0.90, 0.92)
#: Its rates: 3 per decade from 3·10⁻² to 3·10⁻⁶ (every other rate of `FLOW_RATES`, then on).
COLLAPSE_RATES = tuple(3e-2 * 10 ** (-k / 3) for k in range(13))
#: Published exponents (a, b) of Σ = |Δφ|^a F(γ̇/|Δφ|^b) for linear-spring soft disks: the
#: scaling of Tighe et al. (2010) for contact damping (σ_y ∝ Δφ, γ̇* ∝ Δφ², Σ ∝ γ̇^(1/2) at
#: φ_J) and that of Olsson & Teitel (2007) for reservoir damping (Δ = 1.2, β = 1.65: a = Δ,
#: b = Δ + β).
PUBLISHED_EXPONENTS: dict[str, tuple[float, float]] = {
    "Tighe et al. 2010 (contact damping)": (1.0, 2.0),
    "Olsson & Teitel 2007 (reservoir damping)": (1.2, 2.85),
}


def collapse_dir(out: Path, n_total: int, seed: int, phi: float) -> Path:
    """The folder of one flow curve of the collapse (the study's own at φ = 0.86)."""
    if math.isclose(phi, 0.86):
        return Path(out) / "flow" / f"n{n_total}_s{seed}"
    return Path(out) / "collapse" / f"n{n_total}_s{seed}_phi{phi:g}"


#: The AQS run of every φ of the collapse (σ_y(Δφ): the stress exponent on its own): the
#: study's own, δγ = 3·10⁻⁴ to γ = 2.
COLLAPSE_AQS_RUN = {"strain_step": 3e-4, "max_strain": 2.0}


def collapse_curves(
    out: Path,
    n_total: int = 320,
    seed: int = 1,
    phis: Sequence[float] = COLLAPSE_PHIS,
    rates: Sequence[float] = COLLAPSE_RATES,
    run_missing: bool = True,
    aqs: bool = True,
    log: Log = print,
) -> list[dict[str, Any]]:
    """The flow curve at every φ of one seed (walked down, made if missing and
    ``run_missing``) with φ_J, Δφ and p of that seed, and (``aqs``) the σ_y of a
    `COLLAPSE_AQS_RUN` at that φ; curves not on disk are left out (σ_y: NaN)."""
    from foamshear.analysis.yielding import QuasistaticCurve
    from foamshear.engine.simulation import Run
    from foamshear.model.packing import Packing
    from foamshear.workflow.quasistatic import make_packing_task, quasistatic_key
    from foamshear.workflow.store import Store, packing_key

    out = Path(out)
    fit = jamming_scan(out, n_total, seed, JAMMING_PHIS_320, log=log)["fit"]
    curves = []
    for phi in phis:
        where = collapse_dir(out, n_total, seed, phi)
        if run_missing and not math.isclose(phi, 0.86):
            pk = {"n_total": n_total, "phi": phi, "size_ratio": 2.0, "aspect": 1.0,
                  "seed": seed}  # fmt: skip
            root = out / "store"
            Store(str(root))
            made = make_packing_task(str(root), pk)
            if made["status"] == "failed":
                log(f"phi {phi:g}: no packing ({made['error']})")
                continue
            packing = Packing.load(
                Store(str(root), create=False).packing_dir(packing_key(pk)) / "packing.gsd"
            )
            t0 = time.perf_counter()
            log(f"collapse N_t={n_total} seed {seed} phi {phi:g}")
            flow_curve_down(where, packing, rates, log=log)
            log(f"  done in {time.perf_counter() - t0:.0f} s")
        paths = sorted(where.glob("rate*/run.nc"))
        if len(paths) < 3:
            continue
        pts = flow_points([p.parent for p in paths])
        sy = sy_err = math.nan
        if aqs:
            pk = {"n_total": n_total, "phi": phi, "size_ratio": 2.0, "aspect": 1.0, "seed": seed}
            root = out / "store"
            key = quasistatic_key({"packing": pk, "run": COLLAPSE_AQS_RUN})
            done = (root / "records" / key / "run.nc").is_file()
            if done or run_missing:
                run = (Run.load(root / "records" / key) if done else
                       aqs_record(root, pk, COLLAPSE_AQS_RUN, log=log))  # fmt: skip
                qc = QuasistaticCurve().compute(run.dataset)
                sy, sy_err = qc.yield_stress, qc.yield_stress_err
        curves.append({"phi": phi, "phi_J": fit.phi_j, "delta_phi": phi - fit.phi_j,
                       "phi_J_err": fit.phi_j_err, "sigma_y": sy, "sigma_y_err": sy_err,
                       **pts})  # fmt: skip
    return curves


#: The low-rate window of the collapse's sensitivity check [1/τ]: γ̇ ≤ this.
COLLAPSE_LOW_RATES = 1e-3


def collapse_table(
    curves: Sequence[dict[str, Any]],
    phi_j_shift: float = 0.002,
    low_rates: float = COLLAPSE_LOW_RATES,
    grid: int = 57,
) -> dict[str, Any]:
    """`ScalingCollapse` of the stationary points of ``curves`` (``grid``: its search grid).

    Both exponents free; a = 1 held (the linear-spring yield stress); a held at the σ_y ∝ Δφ^a
    of the AQS runs (when every curve has σ_y); each published pair (its cost beside the fit's);
    the free fit on γ̇ ≤ ``low_rates`` only; and the free fit at φ_J ± ``phi_j_shift``.
    """
    from foamshear.analysis.jamming import ScalingCollapse

    def collapse(**kw: Any) -> ScalingCollapse:
        return ScalingCollapse(grid=grid, **kw)

    def data(shift: float = 0.0, top: float = math.inf) -> list[tuple[Any, Any, float]]:
        out = []
        for c in curves:
            keep = np.asarray(c["stationary"], bool) & (np.asarray(c["shear_rate"]) <= top)
            out.append((np.asarray(c["shear_rate"])[keep], np.asarray(c["stress"])[keep],
                        c["delta_phi"] - shift))  # fmt: skip
        return out

    free = collapse().compute(data())
    out: dict[str, Any] = {
        "phis": [c["phi"] for c in curves], "delta_phi": [c["delta_phi"] for c in curves],
        "phi_J": curves[0]["phi_J"] if curves else math.nan,
        "free": free.to_dict(), "published": {},
        "stress_fixed_1": collapse(stress_exponent=1.0).compute(data()).to_dict(),
        "low_rates": low_rates,
        "free_low_rates": collapse().compute(data(top=low_rates)).to_dict(),
    }  # fmt: skip
    for name, (a, b) in PUBLISHED_EXPONENTS.items():
        low = collapse(stress_exponent=a, rate_exponent=b).compute(data(top=low_rates))
        out["published"][name] = {"a": a, "b": b, "cost": free.cost_at(a, b),
                                  "scatter": math.sqrt(free.cost_at(a, b)),
                                  "scatter_low_rates": low.scatter}  # fmt: skip
    out["phi_J_shifted"] = {}
    for sign in (-1, 1):
        shift = sign * phi_j_shift
        if all(c["delta_phi"] - shift > 0 for c in curves):
            out["phi_J_shifted"][f"{shift:+g}"] = collapse().compute(data(shift)).to_dict()
    # σ_y ∝ Δφ^a from the AQS runs alone (least squares in log–log)
    ok = [c for c in curves if math.isfinite(c.get("sigma_y", math.nan)) and c["sigma_y"] > 0]
    if len(ok) >= 4:  # the covariance needs more points than the line's order + 2
        x = np.log([c["delta_phi"] for c in ok])
        y = np.log([c["sigma_y"] for c in ok])
        (a, ln_c), cov = np.polyfit(x, y, 1, cov=True)
        out["yield_exponent"] = {
            "a": float(a), "a_err": float(math.sqrt(cov[0, 0])),
            "prefactor": float(math.exp(ln_c)), "n_points": len(ok),
        }  # fmt: skip
        if len(ok) == len(curves):
            out["stress_fixed_aqs"] = collapse(stress_exponent=float(a)).compute(data()).to_dict()
    return out


# ------------------------------------------------------------------------------------------------
# The whole study, as it was run for docs/quasistatic.md
# ------------------------------------------------------------------------------------------------
#: Packing fractions of the jamming scans (N_t = 1280).
JAMMING_PHIS = (0.842, 0.845, 0.848, 0.851, 0.854, 0.857, 0.86, 0.865, 0.87, 0.88, 0.90, 0.92)
#: Packing fractions of the jamming scans (N_t = 320).
JAMMING_PHIS_320 = (0.835, 0.84, 0.843, 0.846, 0.849, 0.852, 0.855, 0.86, 0.87, 0.88, 0.90, 0.92)
#: The AQS run of each seed.
AQS_RUN = {"strain_step": 3e-4, "max_strain": 2.0}
#: The rate window every flow curve of both sizes has [1/τ] (the size comparison).
COMMON_WINDOW = (2.0e-5, 3.1e-2)
#: Flow-curve rates, 6 per decade from 3·10⁻² down to 9.5·10⁻⁶, walked down.
FLOW_RATES = tuple(3e-2 * 10 ** (-k / 6) for k in range(22))
#: The flow curve of a calibration point: `FLOW_RATES` down to 9.5·10⁻⁵ 1/τ (16 runs).
CALIBRATION_RATES = FLOW_RATES[:16]
#: The rate window [1/τ] on which `point_crossover` reads every calibration point's γ̇_c, the
#: reference point's longer flow curve included.
CALIBRATION_WINDOW = (9.0e-5, 3.1e-2)


def run_study(
    out: Path,
    seeds: Sequence[int] = (0, 1, 2),
    n_total: int = 1280,
    phi: float = 0.86,
    log: Log = print,
) -> list[dict[str, Any]]:
    """Every piece of the study for each seed (resumable), then the rows of `seed_row`."""
    from foamshear.model.packing import Packing
    from foamshear.workflow.quasistatic import make_packing_task
    from foamshear.workflow.store import Store, packing_key

    out = Path(out)
    rows = []
    for seed in seeds:
        pk = {"n_total": n_total, "phi": phi, "size_ratio": 2.0, "aspect": 1.0, "seed": seed}
        root = out / "store"
        Store(str(root))
        make_packing_task(str(root), pk)
        packing = Packing.load(
            Store(str(root), create=False).packing_dir(packing_key(pk)) / "packing.gsd"
        )
        aqs_record(root, pk, AQS_RUN, log=log)
        flow_curve_down(out / "flow" / f"n{n_total}_s{seed}", packing, FLOW_RATES, log=log)
        rows.append(seed_row(out, seed, n_total, phi, AQS_RUN, JAMMING_PHIS, log=log))
    return rows


def write_figures(
    folder: Path,
    groups: Mapping[str, Sequence[dict[str, Any]]],
    collapse: Sequence[dict[str, Any]] = (),
    collapse_fit: dict[str, Any] | None = None,
) -> list[Path]:
    """The flow curves beside the AQS σ_y band (one panel per size), and the collapse (raw
    curves, the free fit and the published exponents) as PNG files in ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from foamshear.plotting.yielding import plot_collapse, plot_flow_vs_yield

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    sizes = [(k, [r for r in rs if "flow" in r]) for k, rs in groups.items()]
    sizes = [(k, rs) for k, rs in sizes if rs]
    if sizes:
        fig, axes = plt.subplots(1, len(sizes), figsize=(5.2 * len(sizes), 4.2), squeeze=False)
        for ax, (name, rs) in zip(axes[0], sizes, strict=True):
            sy = [r["sigma_y"] for r in rs]
            curves = [(r["flow"]["shear_rate"], r["flow"]["stress"], r["flow"]["stress_err"],
                       f"seed {r['seed']}") for r in rs]  # fmt: skip
            m = float(np.mean(sy))
            spread = float(np.std(sy, ddof=1)) if len(sy) > 1 else float(rs[0]["sigma_y_err"])

            def med(key: str, rows: Sequence[dict[str, Any]] = rs) -> float:
                v = [r[key] for r in rows if math.isfinite(r.get(key, math.nan))]
                return float(np.median(v)) if v else math.nan

            rates = [
                (med("gamma_dot_hb"), "HB γ̇*"),
                (med("gamma_dot_hb10"), "(10σ_y/K)^(1/n)"),
                (med("gamma_dot_2sy"), "Σ = 2σ_y"),
                (med("gamma_dot_rule"), "10 % rule"),
            ]
            plot_flow_vs_yield(curves, m, spread, rates=rates, ax=ax)
            g = np.geomspace(
                min(float(np.min(r["flow"]["shear_rate"])) for r in rs) / 10,
                max(float(np.max(r["flow"]["shear_rate"])) for r in rs),
                100,
            )
            ax.plot(
                g,
                m + med("hb_K") * g ** med("hb_n"),
                "k-",
                lw=0.7,
                label=f"σ_y + Kγ̇^n, n = {med('hb_n'):.2f}",
            )
            ax.axvspan(1e-4, 2e-4, color="tab:red", alpha=0.12, label="paper's γ̇_c")
            ax.legend(fontsize=7)
            ax.set_title(f"N_t = {rs[0]['n_total']}, φ = {rs[0]['phi']:g}, b* = 2 ({name})",
                         fontsize=9)  # fmt: skip
        fig.tight_layout()
        path = folder / "flow_vs_aqs.png"
        fig.savefig(path, dpi=130)
        plt.close(fig)
        written.append(path)
    aqs = [r for r in groups.get("n1280", []) if "aqs" in r]
    if aqs:
        fig, axes = plt.subplots(1, 2, figsize=(10.4, 4.0))
        for r in aqs:
            g, sig = r["aqs"]["strain"], r["aqs"]["stress"]
            for ax in axes:
                ax.plot(g, sig, lw=0.5, label=f"seed {r['seed']}: σ_y = {r['sigma_y']:.3g}")
        for ax, top in zip(axes, (2.0, 0.05), strict=True):
            ax.set_xlim(0, top)
            ax.set_xlabel("strain γ")
            ax.set_ylabel("wall stress Σ [ε/σ²]")
        g0 = float(np.mean([r["G0"] for r in aqs]))
        x = np.array([0.0, 0.012])
        axes[1].plot(x, g0 * x, "k--", lw=0.8, label="G₀γ (linear response)")
        axes[0].axvline(0.5, color="0.5", lw=0.6, ls=":")
        axes[0].set_title("AQS, N_t = 1280, φ = 0.86, δγ = 3·10⁻⁴ (σ_y: mean over γ ≥ 0.5)",
                          fontsize=8)  # fmt: skip
        axes[1].set_title("the elastic start", fontsize=8)
        for ax in axes:
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = folder / "aqs_stress_strain.png"
        fig.savefig(path, dpi=130)
        plt.close(fig)
        written.append(path)
    if collapse and collapse_fit:
        cs = [(c["shear_rate"][c["stationary"]], c["stress"][c["stationary"]], c["delta_phi"],
               f"φ = {c['phi']:g}") for c in collapse]  # fmt: skip
        free = collapse_fit["free"]
        panels = [("raw", 0.0, 0.0),
                  (f"free fit: a = {free['stress_exponent']:.2f}, b = "
                   f"{free['rate_exponent']:.2f}", free["stress_exponent"],
                   free["rate_exponent"])]  # fmt: skip
        held = collapse_fit.get("stress_fixed_aqs")
        if held:
            panels.append((f"a = {held['stress_exponent']:.2f} from AQS σ_y(Δφ), b = "
                           f"{held['rate_exponent']:.2f}", held["stress_exponent"],
                           held["rate_exponent"]))  # fmt: skip
        panels += [(name, a, b) for name, (a, b) in PUBLISHED_EXPONENTS.items()]
        fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.9))
        for ax, (title, a, b) in zip(axes, panels, strict=True):
            plot_collapse(cs, a, b, ax=ax)
            if a == 0 and b == 0:
                ax.set_xlabel("shear rate $\\dot\\gamma$ [$1/\\tau$]")
                ax.set_ylabel("wall stress $\\Sigma$ [$\\epsilon/\\sigma^2$]")
            ax.set_title(title, fontsize=8)
        fig.tight_layout()
        path = folder / "collapse.png"
        fig.savefig(path, dpi=130)
        plt.close(fig)
        written.append(path)
    return written


def tables(
    out: Path, seeds: Sequence[int] = (0, 1, 2), collapse_seed: int = 1, log: Log = print
) -> dict[str, Any]:
    """Every table of the docs page from what is on disk in ``out``, written to ``OUT/tables``;
    returns them.  No shear run is made (seeds without their AQS record are left out); a
    missing packing or G₀ is computed."""
    out = Path(out)
    t = out / "tables"
    groups: dict[str, list[dict[str, Any]]] = {}

    def rows(n: int, **kw: Any) -> list[dict[str, Any]]:
        got = []
        for seed in seeds:
            aqs = out / "convergence" / f"n{n}_s{seed}_dg0.0003"
            if n != 1280 and not (aqs / "run.nc").is_file():
                continue
            r = seed_row(out, seed, n, 0.86, AQS_RUN, JAMMING_PHIS if n == 1280 else
                         JAMMING_PHIS_320, log=log, run_missing=False,
                         aqs_dir=None if n == 1280 else aqs, **kw)  # fmt: skip
            if "sigma_y" in r:
                got.append(r)
            else:
                log(f"N_t={n} seed {seed}: no AQS record yet, left out")
        return got

    groups["n1280"] = rows(1280)
    groups["n320"] = rows(320)
    groups["n1280_window"] = rows(1280, window=COMMON_WINDOW)
    groups["n320_window"] = rows(320, window=COMMON_WINDOW)
    groups["n1280_half"] = rows(1280, fraction=0.5)
    for name, rs in groups.items():
        write_table(t / f"seeds_{name}", rs)
        write_table(t / f"summary_{name}", summary_table(rs))
    must = must_show_table(groups)
    write_table(t / "must_show", must)
    crossover = {k: _mean_std([r.get(f"gamma_dot_{k}", math.nan) for r in groups["n1280"]])[0]
                 for k in ("rule", "hb", "2sy")}  # fmt: skip
    geo_rows = geometry_rows_on_disk(out, phi=0.86, damping=2.0)
    geo = geometry_table(geo_rows, crossover) if geo_rows else []
    write_table(t / "geometry", geo)
    result: dict[str, Any] = {"groups": groups, "must_show": must, "geometry": geo}
    curves = collapse_curves(out, seed=collapse_seed, run_missing=False, log=log)
    if len(curves) >= 2:
        fit = collapse_table(curves)
        _write_json(t / "collapse.json", fit)
        write_table(t / "collapse_curves", [{k: v for k, v in c.items()} for c in curves])
        result.update(collapse=curves, collapse_fit=fit)
    return result


def reference_crossovers(out: Path) -> dict[str, tuple[float, float]]:
    """γ̇_c of the paper geometry's flow curves (``OUT/tables/seeds_n1280.json`` of `tables`):
    ``"hb10"`` = (10σ_y/K)^(1/n) and ``"rule"`` = the paper's 10 % rule, each (mean, standard
    deviation over the seeds) [1/τ]."""
    rows = json.loads((Path(out) / "tables" / "seeds_n1280.json").read_text())
    out_: dict[str, tuple[float, float]] = {}
    for name, key in (("hb10", "gamma_dot_hb10"), ("rule", "gamma_dot_rule")):
        m, sd, _ = _mean_std([r.get(key, math.nan) for r in rows])
        out_[name] = (m, sd)
    return out_


def step_bias(out: Path) -> list[dict[str, Any]]:
    """σ_y of `STATE_POINT_AQS_RUN` against `AQS_RUN` for every packing of the store that has
    both: ``ratio`` = coarse/fine, with both block errors."""
    from foamshear.analysis.yielding import QuasistaticCurve
    from foamshear.engine.simulation import Run

    runs: dict[str, dict[str, Any]] = {}
    for f in sorted((Path(out) / "store" / "records").glob("*/params.json")):
        d = json.loads(f.read_text())
        if d.get("protocol") != "quasistatic" or not (f.parent / "run.nc").is_file():
            continue
        step = (d["run"]["strain_step"], d["run"]["max_strain"])
        for name, want in (("coarse", STATE_POINT_AQS_RUN), ("fine", AQS_RUN)):
            if step == (want["strain_step"], want["max_strain"]):
                runs.setdefault(d["packing_key"], {"packing": d["packing"]})[name] = f.parent
    rows = []
    for r in runs.values():
        if "coarse" not in r or "fine" not in r:
            continue
        c, f_ = (QuasistaticCurve().compute(Run.load(r[k]).dataset) for k in ("coarse", "fine"))
        rows.append({**{k: r["packing"][k] for k in ("n_total", "aspect", "phi", "seed")},
                     "sigma_y_coarse": c.yield_stress, "sigma_y_coarse_err": c.yield_stress_err,
                     "sigma_y_fine": f_.yield_stress, "sigma_y_fine_err": f_.yield_stress_err,
                     "ratio": c.yield_stress / f_.yield_stress})  # fmt: skip
    return sorted(rows, key=lambda r: (r["n_total"], r["phi"], r["seed"]))


def write_state_point_tables(out: Path, rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """`state_point_table` of ``rows`` as ``OUT/tables/state_points``.csv|json, the rows per
    seed as ``state_point_seeds`` and `step_bias` as ``state_point_step_bias``; returns the
    table."""
    t = Path(out) / "tables"
    write_table(t / "state_point_seeds", merge_seed_rows(rows))
    table = state_point_table(rows)
    write_table(t / "state_points", table)
    write_table(t / "state_point_step_bias", step_bias(out))
    return table


def _rows_on_disk(paths: Sequence[Path]) -> list[dict[str, Any]]:
    """The JSON rows of those ``paths`` that exist, in order."""
    return [json.loads(p.read_text()) for p in paths if p.is_file()]


def _write_calibration_tables(
    out: Path,
    rows: Sequence[dict[str, Any]],
    own: Mapping[str, Any],
    stem: str,
    **extra: Any,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """`calibration_table` of ``rows`` with `reference_crossovers` and every point's own
    crossovers ``own`` (`own_crossovers`), ``extra`` added, written as ``OUT/tables/<stem>.json``
    and ``<stem>_points.csv``; returns the table and the crossovers it used."""
    crossovers: dict[str, Any] = {**reference_crossovers(out), **own}
    table = {**calibration_table(rows, crossovers), **extra}
    t = Path(out) / "tables"
    _write_json(t / f"{stem}.json", table)
    write_table(t / f"{stem}_points", table["points"])
    return table, crossovers


def write_calibration(
    out: Path, figures: Path | None = None, seeds: Sequence[int] = (0, 1, 2)
) -> dict[str, Any]:
    """`calibration_table` of the rows on disk (``OUT/geometry``, no new run) with
    `reference_crossovers` and `own_crossovers`, as ``OUT/tables/calibration.json``,
    ``calibration_points.csv`` and ``calibration_crossovers.csv`` (every point's own γ̇_c);
    with ``figures``, `write_calibration_figure` for each crossover."""
    rows = _rows_on_disk([_geometry_path(out, g, s, b, phi) for s in seeds for g in GEOMETRIES
                          for phi, b in calibration_series()])  # fmt: skip
    own_rows, own = own_crossovers(out, seeds)
    table, crossovers = _write_calibration_tables(out, rows, own, "calibration",
                                                  own_crossovers=own_rows)  # fmt: skip
    write_table(Path(out) / "tables" / "calibration_crossovers", own_rows)
    if figures is not None:
        for name in crossovers:
            write_calibration_figure(Path(figures) / f"calibration_{name}.png", table, name)
    return table


# ------------------------------------------------------------------------------------------------
# The calibration at the paper's amplitude: the phase study's time-domain runs at both geometries
# ------------------------------------------------------------------------------------------------
#: The study whose time-domain runs at the paper's amplitude `geometry_row_time_domain` repeats:
#: its run lengths, ω grid and analysis rules are read from it, not written here.
TD_STUDY = "phase_study"


@functools.lru_cache(maxsize=1)
def time_domain_plan() -> tuple[tuple[float, ...], dict[str, Any], float, Any]:
    """The phase study's time-domain runs at the paper's amplitude (contact law, its N_t = 1280
    packing at φ = 0.86, b* = 2).

    Returns
    -------
    omegas : tuple of float
        Every ω [1/τ] the study ran at the default amplitude
        (``default(OscillatoryParams, "amplitude")``) with the contact law, any seed (the union of
        its grids), ascending.
    run : dict
        Their run keywords of `simulate_oscillatory` but ω, A and b* (cycles, transient cycles,
        samples per period, bin height, damping law, step): one set, the study's (shared by
        every call: do not change it).
    ly : float
        L_y [σ] of the study's packing: the gap its ω grid was chosen for.
    analysis : AnalysisConfig
        The study's fixed rules (fit range, m, ``td_min_points``, τ and the τ's).
    """
    from foamshear.model.packing import cell_size
    from foamshear.model.params import OscillatoryParams, default
    from foamshear.paper.study.spec import load_study

    spec = load_study(TD_STUDY)
    amp = default(OscillatoryParams, "amplitude")
    pts = [p for p in spec.sweep_points()
           if p.protocol == "oscillatory" and math.isclose(p.value("amplitude"), amp)
           and p.value("damping_law") == "contact" and p.value("n_total") == 1280]  # fmt: skip
    runs = [{k: v for k, v in p.run.model_dump().items()
             if k not in ("omega", "amplitude", "damping")} for p in pts]  # fmt: skip
    if not runs or any(r != runs[0] for r in runs):
        raise ValueError(f"{TD_STUDY}: no single set of time-domain runs at A = {amp:g}")
    pk = pts[0].packing
    ly = cell_size(pk.n_total, pk.phi, pk.size_ratio, pk.aspect)[1]
    omegas = tuple(sorted({float(p.value("omega")) for p in pts}))
    return omegas, runs[0], ly, spec.analysis


def time_domain_omegas(ly: float) -> tuple[float, ...]:
    """The time-domain ω grid [1/τ] for a gap ``ly`` [σ]: the phase study's (`time_domain_plan`)
    times L_y(study)/L_y, to 3 significant digits — ω_p, ω_d and ω_s scale as 1/L_y
    (docs/study.md, finite size), so the grid keeps its place about them."""
    omegas, _, ly_study, _ = time_domain_plan()
    return tuple(float(f"{w * ly_study / ly:.3g}") for w in omegas)


def _td_stem(geometry: str, seed: int, damping: float, phi: float, amplitude: float) -> str:
    from foamshear.model.params import OscillatoryParams, default

    at = "" if math.isclose(amplitude, default(OscillatoryParams, "amplitude")) else (
        f"_A{amplitude:g}")  # fmt: skip
    return _geometry_path(Path("."), geometry, seed, damping, phi).stem + at


def time_domain_path(
    out: Path, geometry: str, seed: int, damping: float, phi: float, amplitude: float
) -> Path:
    """The JSON file of one `geometry_row_time_domain` (``OUT/geometry/<row>_td.json``; its ω
    in ``OUT/geometry/td/<row>/w<ω>.json``; A named unless it is the default)."""
    return Path(out) / "geometry" / f"{_td_stem(geometry, seed, damping, phi, amplitude)}_td.json"


def time_domain_omega(
    where: Path, packing: Any, omega: float, amplitude: float, damping: float, log: Log = print
) -> dict[str, Any]:
    """One oscillatory run of the phase study's (`time_domain_plan`) at ω [1/τ], analysed as the
    study's records (`foamshear.workflow.tasks.analyse_run`: Δ, δ(bottom), the normalised
    profile f(y) = v_x(y)/v_x(L_y), T1 events), cached as ``where/w<ω>.json``.

    The run keeps a checkpoint beside it (``w<ω>.npz``) until its JSON is written: a killed
    run resumes from its last cycle, bit for bit.
    """
    from foamshear.engine.simulation import simulate_oscillatory
    from foamshear.workflow.tasks import analyse_run

    path = Path(where) / f"w{omega:.6g}.json"
    if path.is_file():
        return dict(json.loads(path.read_text()))
    _, run_kw, _, _ = time_domain_plan()
    path.parent.mkdir(parents=True, exist_ok=True)
    checkpoint = path.with_suffix(".npz")
    t0 = time.perf_counter()
    run = simulate_oscillatory(packing, omega=omega, amplitude=amplitude, damping=damping,
                               checkpoint=checkpoint, **run_kw)  # fmt: skip
    a = analyse_run(run.dataset)
    if "error" in a:
        raise ValueError(f"omega {omega:g}: {a['error']}")
    attrs = run.dataset.attrs
    res = {"omega": omega, "amplitude": amplitude, "damping": damping, **run_kw,
           **{k: a["total_phase"][k] for k in ("Delta", "Delta_err", "Delta_cycle_spread",
                                               "delta_bottom")},
           "y_over_Ly": a["profile"]["y_over_Ly"], "profile": a["profile"]["profile"],
           "profile_err": a["profile"]["profile_err"], "t1_events": a["t1_events"],
           "steps": int(attrs["steps"]), "dt": float(attrs["dt"]),
           "wall_s": time.perf_counter() - t0}  # fmt: skip
    _write_json(path, res)
    checkpoint.unlink(missing_ok=True)
    log(f"  omega {omega:.4g}: Delta {res['Delta']:.4g} rad, {res['t1_events']} T1, "
        f"{res['steps']} steps in {res['wall_s']:.0f} s")  # fmt: skip
    return res


def geometry_row_time_domain(
    out: Path,
    geometry: str,
    seed: int,
    damping: float = 2.0,
    phi: float = 0.86,
    omegas: Sequence[float] | None = None,
    amplitude: float | None = None,
    log: Log = print,
) -> dict[str, Any]:
    """`geometry_row`'s ω_p, n, ω_d of a packing, measured in the time domain at amplitude A.

    Every ω is an oscillatory run of the phase study's time-domain rows (`time_domain_plan`:
    its cycles, transient cycles, samples per period, bins) analysed as its records
    (`time_domain_omega`, cached per ω); Δ(ω) and the profiles are analysed with the study's
    rules, as its time-domain curves (`foamshear.paper.study.analysis.timedomain_tables`):
    ω_p, n by the paper's construction on the Δ > 0 points of the fit range (`phase_metrics`
    with ``td_min_points``), ω_d at τ = 0.05 and 0.1 from f(y) = v_x(y)/v_x(L_y) (lowest ω at
    which f falls below y/L_y by more than τ, interpolated; SPEC's definitions of ω_p, ω_d).
    The same packing's linear response at the same ω and with the same rules gives the
    ``lr_*`` columns (the A → 0 limit on this grid) and ``Delta_lr``.

    Parameters
    ----------
    out : Path
        The study folder: the packing is `geometry_packing`'s, the row is cached as
        `time_domain_path` (a row on disk for the same ω and A is returned as it is).
    geometry : {"paper", "raft"}
    seed : int
    damping : float
        b*.
    phi : float
        φ of the packing.
    omegas : sequence of float, optional
        Frequencies [1/τ]; default `time_domain_omegas` of the packing's gap.
    amplitude : float, optional
        Wall amplitude A [σ]; default the paper's, ``default(OscillatoryParams, "amplitude")``.
    log : callable

    Returns
    -------
    dict
        The keys of `geometry_row` (``omega_p``, ``n``, ``n_err``, ``omega_d_005``,
        ``omega_d_01``, ``omega_d_lowest``, the packing's N_t, L_x, L_y, φ, p, G₀, ρ, ω_s), and
        ``amplitude``, ``omegas``, ``Delta`` [rad] with ``Delta_err`` and
        ``Delta_cycle_spread``, ``t1_events``, ``Delta_lr``, ``max_abs_diff_lr`` [rad],
        ``lr_omega_p``, ``lr_n``, ``lr_n_err``, ``lr_omega_d_005``, ``lr_omega_d_01``, the fit's
        and the profile rule's ``fit_status`` and ``omega_d_status``, ``wall_s`` (the runs'
        sum [s]) and ``steps``.  An unjammed packing gives ``status`` = "unjammed" and NaN.
    """
    from foamshear.linear.response import linear_response
    from foamshear.model.params import OscillatoryParams, default
    from foamshear.paper.study.analysis import profile_shape
    from foamshear.paper.study.phase import phase_metrics

    amp = float(default(OscillatoryParams, "amplitude") if amplitude is None else amplitude)
    path = time_domain_path(out, geometry, seed, damping, phi, amp)
    cached = dict(json.loads(path.read_text())) if path.is_file() else {}
    if cached.get("status") == "unjammed":
        return cached
    nan = math.nan
    head = {"geometry": geometry, "seed": seed, "damping": damping, "amplitude": amp}
    try:
        p = geometry_packing(out, geometry, seed, phi)
    except ValueError as exc:
        if "unjammed" not in str(exc):
            raise
        row = {**head, "phi": phi, "status": "unjammed", "pressure": 0.0, "G0": 0.0,
               "omega_s": 0.0, "omega_p": nan, "n": nan, "n_err": nan, "omega_d_005": nan,
               "omega_d_01": nan, "omega_d_lowest": nan}  # fmt: skip
        _write_json(path, row)
        log(f"{geometry} seed {seed} phi {phi:g}: unjammed")
        return row
    w = np.asarray(sorted(time_domain_omegas(p.ly) if omegas is None else omegas), dtype=float)
    if cached.get("omegas") == w.tolist():
        return cached
    _, run_kw, _, cfg = time_domain_plan()
    where = Path(out) / "geometry" / "td" / path.stem.removesuffix("_td")
    log(f"{geometry} seed {seed} phi {phi:g} b* {damping:g} A {amp:g}: {w.size} omega "
        f"{w.min():.3g}…{w.max():.3g}")  # fmt: skip
    res = [time_domain_omega(where, p, float(x), amp, damping, log) for x in w]
    delta = np.array([r["Delta"] for r in res], dtype=float)
    pm = phase_metrics(w, delta, cfg.fit_range, cfg.m, cfg.td_min_points)
    shape = profile_shape(w, res[0]["y_over_Ly"], [r["profile"] for r in res], cfg.tau,
                           cfg.taus)  # fmt: skip
    lr = linear_response(p, w, damping=damping, damping_law=run_kw["damping_law"],
                         bin_height=run_kw["bin_height"], particles=False)  # fmt: skip
    lr_pm = phase_metrics(w, lr.Delta, cfg.fit_range, cfg.m, cfg.td_min_points)
    lr_shape = profile_shape(w, (lr.y / lr.Ly).tolist(), list(lr.profile), cfg.tau, cfg.taus)
    tau_d = {"005": "omega_d_tau0.05", "01": "omega_d_tau0.1"}
    row = {
        **head, **_packing_numbers(p, damping),
        "omega_p": pm.omega_p, "omega_p_err": pm.omega_p_err, "n": pm.n, "n_err": pm.n_err,
        "n_points_low": pm.n_points_low, "fit_status": pm.fit_status, "omega_0": pm.omega_0,
        **{f"omega_d_{k}": shape[v] for k, v in tau_d.items()},
        "omega_d_lowest": shape["omega_d_qs"], "omega_d_status": shape["omega_d_status"],
        "static_below": shape["static_below"],
        "omegas": w.tolist(), "Delta": delta.tolist(),
        "Delta_err": [r["Delta_err"] for r in res],
        "Delta_cycle_spread": [r["Delta_cycle_spread"] for r in res],
        "t1_events": [r["t1_events"] for r in res],
        "Delta_lr": lr.Delta.tolist(),
        "max_abs_diff_lr": float(np.nanmax(np.abs(delta - lr.Delta))),
        "lr_omega_p": lr_pm.omega_p, "lr_n": lr_pm.n, "lr_n_err": lr_pm.n_err,
        "lr_fit_status": lr_pm.fit_status,
        **{f"lr_omega_d_{k}": lr_shape[v] for k, v in tau_d.items()},
        "run": dict(run_kw), "steps": int(sum(r["steps"] for r in res)),
        "wall_s": float(sum(r["wall_s"] for r in res)), "status": "ok",
    }  # fmt: skip
    _write_json(path, row)
    log(f"{geometry} seed {seed} phi {phi:g} b* {damping:g} A {amp:g}: omega_p "
        f"{row['omega_p']:.3g}, n {row['n']:.3g}, omega_d {row['omega_d_01']:.3g} "
        f"(A -> 0 on this grid: {row['lr_omega_p']:.3g}, {row['lr_omega_d_01']:.3g}); "
        f"{row['wall_s']:.0f} s")  # fmt: skip
    return row


def calibration_scan_time_domain(
    out: Path,
    seeds: Sequence[int] = (0, 1, 2),
    points: Sequence[tuple[float, float]] | None = None,
    geometries: Sequence[str] = GEOMETRIES,
    log: Log = print,
) -> list[dict[str, Any]]:
    """`geometry_row_time_domain` of every (φ, b*) of ``points`` (default
    `calibration_series` ``("full")``), geometry and seed, at the paper's amplitude (resumable:
    each ω is its own JSON file; all of one seed before the next)."""
    rows = []
    for seed in seeds:
        for geometry in geometries:
            for phi, b in calibration_series() if points is None else points:
                rows.append(geometry_row_time_domain(out, geometry, seed, damping=b, phi=phi,
                                                     log=log))  # fmt: skip
    return rows


def geometry_rows_on_disk(out: Path, phi: float, damping: float) -> list[dict[str, Any]]:
    """The linear-response rows of `geometry_row` on disk (`_geometry_path`; not the
    time-domain ones, `time_domain_path`) at φ = ``phi`` and b* = ``damping``, by their own
    fields, in file-name order."""
    folder = Path(out) / "geometry"
    linear = sorted(set(folder.glob("*.json")) - set(folder.glob("*_td.json")))
    return [r for r in _rows_on_disk(linear)
            if math.isclose(r["phi"], phi) and math.isclose(r["damping"], damping)]  # fmt: skip


def time_domain_seeds(out: Path) -> list[int]:
    """The seeds that have a time-domain row on disk (`time_domain_path`), ascending: each row's
    own ``seed``."""
    rows = _rows_on_disk(sorted((Path(out) / "geometry").glob("*_td.json")))
    return sorted({int(row["seed"]) for row in rows})


def write_calibration_time_domain(
    out: Path, seeds: Sequence[int] | None = None, amplitude: float | None = None
) -> dict[str, Any]:
    """`calibration_table` of the time-domain rows on disk (`time_domain_path`, no new run) with
    the crossovers of `write_calibration` (`reference_crossovers` and every point's own,
    `own_crossovers` of the `point_crossover` rows it saved in ``OUT/tables/calibration.json``;
    read from the flow curves where that file is missing), as ``OUT/tables/calibration_td.json``
    and ``calibration_td_points.csv``.  A point's ratios use the seeds it has rows for;
    ``seeds=None``: every seed on disk (`time_domain_seeds`), so that runs of different seeds,
    made by several processes, end in one table."""
    from foamshear.model.params import OscillatoryParams, default

    amp = float(default(OscillatoryParams, "amplitude") if amplitude is None else amplitude)
    seeds = time_domain_seeds(out) if seeds is None else seeds
    rows = _rows_on_disk([time_domain_path(out, g, s, b, phi, amp) for s in seeds
                          for g in GEOMETRIES for phi, b in calibration_series()])  # fmt: skip
    saved = Path(out) / "tables" / "calibration.json"
    made = json.loads(saved.read_text()).get("own_crossovers") if saved.is_file() else None
    _, own = own_crossovers(out, seeds, rows=made)
    return _write_calibration_tables(out, rows, own, "calibration_td", amplitude=amp)[0]


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m foamshear.paper.yielding {study,collapse,tables,state-points,calibration}
    --out DIR``.

    ``study`` runs every piece of the paper's system (resumable), ``collapse`` the flow curves
    of the near-jamming collapse, ``tables`` writes the tables (and ``--figures DIR``, the
    figures) from what is on disk; ``state-points`` measures p, φ − φ_J, G₀ and σ_y of every
    `STATE_POINTS` seed in the order of `state_point_plan`, ``calibration`` the linear response
    of every (φ, b*) of the full reproduction at both geometries and the raft calibration (after
    ``tables``: it takes γ̇_c from them), ``calibration-flows`` the flow curve of every (φ, b*)
    of ``--geometries`` for ``--seeds`` (each point's own γ̇_c in ``calibration``),
    ``calibration-td`` the time domain at the paper's amplitude (`geometry_row_time_domain`) of
    ``--points`` (default: every (φ, b*) of the full reproduction) at ``--geometries`` for
    ``--seeds`` and its calibration with the same crossovers (after ``calibration-flows``).
    """
    import argparse

    ap = argparse.ArgumentParser(description="AQS yield stress, phi_J, gamma_dot_c, collapse")
    ap.add_argument("what", choices=["study", "collapse", "tables", "state-points",
                                     "calibration", "calibration-flows",
                                     "calibration-td"])  # fmt: skip
    ap.add_argument("--out", type=Path, default=Path("results/aqs"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--n-total", type=int, default=1280)
    ap.add_argument("--phis", type=float, nargs="+", default=list(COLLAPSE_PHIS))
    ap.add_argument("--collapse-seed", type=int, default=1)
    ap.add_argument("--figures", type=Path, default=None)
    ap.add_argument("--geometries", nargs="+", choices=GEOMETRIES, default=["paper"])
    ap.add_argument("--read-only", action="store_true",
                    help="state-points: tabulate what is on disk, start no run")  # fmt: skip
    ap.add_argument("--points", nargs="+", default=None, metavar="PHI,B",
                    help="calibration-td: the (phi, b*) to run, in this order")  # fmt: skip
    args = ap.parse_args(argv)
    if args.what == "state-points":
        rows = state_points(args.out, state_point_plan(), run_missing=not args.read_only)
        table = write_state_point_tables(args.out, rows)
        for r in table:
            print(f"N_t={r['n_total']:5d} a={r['aspect']:g} phi={r['phi']:.2f}  "
                  f"p={r['pressure']:.3g}  dphi={r['phi_minus_phi_J']:.3g}  G0={r['G0']:.3g}  "
                  f"sy={r['sigma_y']:.3g}")  # fmt: skip
        return
    if args.what == "calibration-flows":
        for seed in args.seeds:
            for geometry in args.geometries:
                calibration_flows(args.out, seed, geometry=geometry)
        return
    if args.what == "calibration":
        calibration_scan(args.out, args.seeds)
        cal = write_calibration(args.out, args.figures, args.seeds)
        for where, c in cal["calibration"].items():
            print(where, c.get("best"), c.get("n_agree"))
        return
    if args.what == "calibration-td":
        points = None if args.points is None else [
            (float(a), float(b)) for a, b in (p.split(",") for p in args.points)]  # fmt: skip
        calibration_scan_time_domain(args.out, args.seeds, points, args.geometries)
        cal = write_calibration_time_domain(args.out)  # every seed on disk
        for where, c in cal["calibration"].items():
            print(where, c.get("best"), c.get("n_agree"))
        return
    if args.what == "study":
        run_study(args.out, args.seeds, args.n_total)
    elif args.what == "collapse":  # every flow curve first, then the AQS runs
        collapse_curves(args.out, seed=args.collapse_seed, phis=args.phis, aqs=False)
        collapse_curves(args.out, seed=args.collapse_seed, phis=args.phis)
    res = tables(args.out, args.seeds, args.collapse_seed)
    for row in res["must_show"]:
        cells = [f"{row.get(f'{g}_mean', math.nan):.4g} ± {row.get(f'{g}_std', math.nan):.2g}"
                 for g in ("n1280", "n320")]  # fmt: skip
        print(f"{row['quantity']:>28s}  " + "   ".join(cells))
    if args.figures:
        write_figures(args.figures, {k: res["groups"][k] for k in ("n1280", "n320")},
                      res.get("collapse", ()), res.get("collapse_fit"))  # fmt: skip


if __name__ == "__main__":
    main()
