"""`StudyResults`: the tables and curves of a study, written to and read back from a directory.

Layout of ``OUT/`` (besides the store ``OUT/store/``)::

    tables/packings.csv        one row per packing: φ, seed, pressure, rattlers, status (unjammed?)
    tables/linear_scans.csv    one row per linear scan (seed), its Δ(ω) metrics and ω_d
    tables/linear_ensemble.csv one row per configuration: mean and spread over seeds
    tables/td_runs.csv         one row per time-domain run (Δ, Δ of the linear response, T1)
    tables/td_curves.csv       one row per time-domain Δ(ω) curve
    tables/flow_points.csv     one row per steady run: the three stress forms
    tables/flow_curves.csv     one row per (flow curve, stress form): γ̇_c, plateau, HB
    tables/flow_sensitivity.csv  γ̇_c against the number of power-law points
    tables/summary.csv         n, ω_p, ω_0, ω_d, γ̇_c per configuration beside the paper
    tables/finite_size.csv     ω_p, ω_d, ω_0, n, G₀ (and ω L_y) per gap L_y: mean, std, count
    tables/finite_size_seeds.csv  the same per seed
    tables/finite_size_fits.csv   their power laws in L_y and the gap from which each settles
    curves.json                the arrays behind the figures
    timings.json               wall and task times of every stage
    spec.json                  the validated study (preset applied)
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from foamshear.paper.study.spec import StudySpec
from foamshear.workflow.store import write_json

__all__ = ["StudyResults"]

_TABLES = (
    "packings",
    "linear_scans",
    "linear_ensemble",
    "td_runs",
    "td_curves",
    "flow_points",
    "flow_curves",
    "flow_sensitivity",
    "summary",
    "finite_size",
    "finite_size_seeds",
    "finite_size_fits",
)


@dataclass
class StudyResults:
    """Everything a study measured (see the module docstring for the files).

    Attributes
    ----------
    spec : StudySpec
    tables : dict of str → pandas.DataFrame
        ``packings``, ``linear_scans``, ``linear_ensemble``, ``td_runs``, ``td_curves``,
        ``flow_points``, ``flow_curves``, ``flow_sensitivity``, ``summary``, ``finite_size``,
        ``finite_size_seeds``, ``finite_size_fits`` (possibly empty).
    curves : dict
        ``linear`` (label → ensemble Δ(ω) arrays), ``td`` (label → time-domain Δ(ω) and the
        linear response at the same ω), ``flow`` (label → Σ(γ̇) per stress form).
    timings : dict
        Per stage: ``wall_s`` and ``task_s`` (sum of the tasks' own times, i.e. core-seconds).
    figures : list of Path
        PNG files written by `foamshear.paper.study.figures.make_study_figures`.
    out : Path or None
        The directory the results were saved to.
    """

    spec: StudySpec
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    curves: dict[str, dict[str, Any]] = field(default_factory=dict)
    timings: dict[str, Any] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    out: Path | None = None

    def table(self, name: str) -> pd.DataFrame:
        """One table by name (an empty DataFrame if the study had no such part)."""
        if name not in _TABLES:
            raise ValueError(f"table {name!r} is not known; allowed: {', '.join(_TABLES)}")
        return self.tables.get(name, pd.DataFrame())

    def save(self, out: str | os.PathLike[str]) -> Path:
        """Write the tables (CSV), curves, timings and spec (JSON) under ``out``."""
        out = Path(out)
        (out / "tables").mkdir(parents=True, exist_ok=True)
        for name in _TABLES:
            df = self.table(name)
            tmp = out / "tables" / f"{name}.csv.tmp"
            df.to_csv(tmp, index=False)
            os.replace(tmp, out / "tables" / f"{name}.csv")
        write_json(out / "curves.json", self.curves)
        write_json(out / "timings.json", self.timings)
        write_json(out / "spec.json", self.spec.model_dump(mode="json"))
        self.out = out
        return out

    @classmethod
    def load(cls, out: str | os.PathLike[str]) -> StudyResults:
        """Read results written by `save` (figures: the PNG files under ``out/figures``)."""
        out = Path(out)
        if not (out / "spec.json").is_file():
            raise ValueError(f"{str(out)!r} holds no study results (no spec.json)")
        raw = json.loads((out / "spec.json").read_text())
        spec = StudySpec.model_validate(raw)
        tables = {}
        for name in _TABLES:
            p = out / "tables" / f"{name}.csv"
            try:
                tables[name] = pd.read_csv(p) if p.is_file() else pd.DataFrame()
            except pd.errors.EmptyDataError:
                tables[name] = pd.DataFrame()
        curves = json.loads((out / "curves.json").read_text())
        timings = json.loads((out / "timings.json").read_text())
        figures = sorted((out / "figures").glob("*.png")) if (out / "figures").is_dir() else []
        return cls(
            spec=spec, tables=tables, curves=curves, timings=timings, figures=figures, out=out
        )
