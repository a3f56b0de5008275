"""Run a whole study: every task on one executor, then the analysis, tables and figures.

Every result is a record of one `foamshear.workflow.store.Store` (``OUT/store``): packings,
frequency-domain scans, time-domain and steady runs, all state points of the study's one
specification, run by one `foamshear.workflow.executor.Executor` exactly as ``foamshear sweep``
runs a sweep.  Records already complete are skipped, so rerunning the same TOML file resumes (or
merely re-analyses) the study.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

import foamshear.paper.study.analysis as analysis
from foamshear.paper.study.finite_size import finite_size_tables
from foamshear.paper.study.results import StudyResults
from foamshear.paper.study.spec import StudySpec, expand_linear, load_study
from foamshear.workflow.store import Store, packing_key
from foamshear.workflow.tasks import StatePoint

__all__ = ["analyse_study", "packing_table", "run_study"]

#: ``log(message)`` receives one line per stage and per finished task.
LogCallback = Callable[[str], None]


def _short(r: dict[str, Any]) -> str:
    s = f"{r['status']}"
    if r.get("wall_time_s") is not None:
        s += f" in {r['wall_time_s']:.1f} s"
    if r.get("error"):
        s += f" ({r['error']})"
    return s


def packing_table(store: Store, packing_params: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """One row per packing: its parameters, record status, pressure, rattlers, energy, FIRE
    residual and steps, L_y; ``error`` (e.g. an unjammed packing) where it could not be made."""
    rows = []
    for params in packing_params:
        key = packing_key(params)
        status = store.status(key, "packings")
        row: dict[str, Any] = {**params, "key": key, "status": status}
        if status == "complete":
            prov = store.read_json(key, "provenance.json", "packings")
            attrs = prov.get("attrs", {})
            row.update(
                {
                    k: attrs.get(k)
                    for k in (
                        "pressure",
                        "n_rattlers",
                        "energy_per_bubble",
                        "residual_force",
                        "fire_steps",
                    )
                }
            )
            row["wall_time_s"] = prov.get("wall_time_s")
        else:
            row["error"] = (store.error(key, "packings") or {}).get("error", status)
        rows.append(row)
    return pd.DataFrame(rows)


def _packing_params(spec: StudySpec) -> list[dict[str, Any]]:
    seen: dict[str, dict[str, Any]] = {}
    for p in spec.points():
        seen.setdefault(p.packing_key, p.packing.model_dump())
    return list(seen.values())


def _stage(
    points: Sequence[StatePoint], results: dict[str, dict[str, Any]], skipped: set[str]
) -> dict[str, Any]:
    """Counts and summed task times [s] of one kind of task in a run."""
    mine = [results[p.key] for p in points if p.key in results]
    return {
        "n": len(points),
        "task_s": sum(float(r.get("wall_time_s") or 0.0) for r in mine),
        "run_now": len(mine),
        "skipped": sum(p.key in skipped for p in points),
        "failed": sum(r["status"] == "failed" for r in mine),
    }


def analyse_study(spec: StudySpec, store: Store, with_linear: bool = True) -> StudyResults:
    """The analysis of every record of a study that is in the store (nothing is run)."""
    cfg = spec.analysis
    scans = expand_linear(spec)
    points = spec.sweep_points()
    lin, ens, lin_curves = analysis.linear_tables(store, scans, cfg)
    td_runs, td_curves, td_data = analysis.timedomain_tables(store, points, cfg, with_linear)
    fl_points, fl_curves, fl_sens, fl_data = analysis.flow_tables(store, points, cfg)
    summary = analysis.summary_table(ens, td_curves, fl_curves, lin)
    return StudyResults(
        spec=spec,
        tables={
            "packings": packing_table(store, _packing_params(spec)),
            "linear_scans": lin,
            "linear_ensemble": ens,
            "td_runs": td_runs,
            "td_curves": td_curves,
            "flow_points": fl_points,
            "flow_curves": fl_curves,
            "flow_sensitivity": fl_sens,
            "summary": summary,
            **finite_size_tables(lin, td_curves, cfg.taus),
        },
        curves={"linear": lin_curves, "td": td_data, "flow": fl_data},
    )


def run_study(
    study: StudySpec | str | os.PathLike[str],
    out: str | os.PathLike[str],
    preset: str = "full",
    figures: bool = True,
    log: LogCallback | None = None,
) -> StudyResults:
    """Run (or resume) a study and write its results under ``out``.

    Parameters
    ----------
    study : StudySpec or path of a study TOML file
    out : path
        Output directory: the store ``out/store``, tables, curves, timings, figures and
        ``study.html`` (`foamshear.paper.study.study_summary_html`).
    preset : str
        Preset applied when ``study`` is a path ("full": none).
    figures : bool
        Draw the figures (`foamshear.paper.study.figures.make_study_figures`).
    log : callable, optional
        ``log(line)`` for progress and timings.

    Returns
    -------
    StudyResults
        With ``timings``: ``tasks`` (every task on the one executor: ``wall_s`` [s], ``n``,
        ``executor``, ``n_workers``); per kind (``packings``, ``linear``, ``sweep``) the counts
        ``n``, ``run_now``, ``skipped``, ``failed`` and the summed task times ``task_s`` [s];
        ``analysis`` and ``figures`` with their ``wall_s``.
    """
    spec = study if isinstance(study, StudySpec) else load_study(study, preset=preset)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store = Store(out / "store")
    ex = spec.execution
    timings: dict[str, Any] = {"executor": ex.executor, "n_workers": ex.n_workers}
    t_start = time.perf_counter()

    # 1. every task (packings first, then the scans and runs, longest first) on one executor
    points = spec.points()
    scans = expand_linear(spec)
    runs = spec.sweep_points()
    by_kind = {p.key: p.protocol for p in points}

    def progress(done: int, total: int, r: dict[str, Any]) -> None:
        if log is not None:
            log(f"{by_kind.get(r['key'], 'task')} {done}/{total}: {_short(r)}")

    with ex.make() as executor:
        res = executor.run(points, store, progress=progress)
    done = {r["key"]: r for r in res.results}
    skipped = set(res.skipped)
    pparams = _packing_params(spec)
    timings["tasks"] = {
        "n": len(points),
        "wall_s": res.wall_time_s,
        "executor": res.executor,
        "n_workers": res.n_workers,
    }
    timings["packings"] = {
        "n": len(pparams),
        "task_s": sum(float(r.get("wall_time_s") or 0.0) for r in res.packing_results),
        "failed": sum(r["status"] == "failed" for r in res.packing_results),
    }
    timings["linear"] = _stage(scans, done, skipped)
    sweep = _stage(runs, done, skipped)
    for proto in ("oscillatory", "steady"):
        sweep[f"task_s_{proto}"] = _stage([p for p in runs if p.protocol == proto], done, skipped)[
            "task_s"
        ]
    timings["sweep"] = sweep

    # 2. analysis
    t0 = time.perf_counter()
    results = analyse_study(spec, store)
    timings["analysis"] = {"wall_s": time.perf_counter() - t0}
    # core-seconds of the physics in the store, whether computed now or in an earlier run
    recorded = {
        "linear_task_s": float(
            pd.to_numeric(
                results.table("linear_scans").get("wall_time_s", pd.Series(dtype=float)),
                errors="coerce",
            ).sum()
        ),
        "td_task_s": float(
            pd.to_numeric(
                results.table("td_runs").get("wall_time_s", pd.Series(dtype=float)), errors="coerce"
            ).sum()
        ),
        "steady_task_s": float(
            pd.to_numeric(
                results.table("flow_points").get("wall_time_s", pd.Series(dtype=float)),
                errors="coerce",
            ).sum()
        ),
        "packing_task_s": float(
            pd.to_numeric(
                results.table("packings").get("wall_time_s", pd.Series(dtype=float)),
                errors="coerce",
            ).sum()
        ),
    }
    recorded["total_task_s"] = sum(recorded.values())
    timings["recorded"] = recorded
    results.timings = timings
    results.save(out)

    # 3. figures and the HTML fragment
    if figures:
        from foamshear.paper.study.figures import make_study_figures
        from foamshear.paper.study.html import study_summary_html

        t0 = time.perf_counter()
        results.figures = make_study_figures(results, out / "figures")
        timings["figures"] = {"wall_s": time.perf_counter() - t0}
        (out / "study.html").write_text(study_summary_html(results))
    from foamshear.paper.study.html import summary_markdown

    (out / "summary.md").write_text(summary_markdown(results))
    timings["total_wall_s"] = time.perf_counter() - t_start
    results.timings = timings
    results.save(out)
    if log is not None:
        log(
            "timings: "
            + ", ".join(
                f"{k} {v['wall_s']:.1f} s"
                for k, v in timings.items()
                if isinstance(v, dict) and "wall_s" in v
            )
            + f"; total {timings['total_wall_s']:.1f} s"
        )
    return results
