"""The phase study: what controls the low-frequency phase Δ(ω) and the flow-curve crossover γ̇_c.

A *study* is one TOML file (`load_study`, format in `foamshear.paper.study.spec`; the package's
own is ``phase_study``) whose ``[sweep]`` is a workflow specification (`foamshear.workflow.spec`)
of frequency-domain scans (`foamshear.linear.response`) over damping laws, packings, seeds,
sizes, aspect ratios and bin heights, and of time-domain and steady runs.  `run_study` runs (or
resumes) every task on one executor into a store and writes tables, curves, figures and an HTML
fragment; `study_summary_html` builds that fragment from `StudyResults`.

=======================  ==========================================================================
`load_study`             a study TOML file or packaged name (with a named preset) → `StudySpec`
`run_study`              run or resume a study, analyse it, write tables, figures and HTML
`analyse_study`          analyse what a store already holds (nothing is run)
`StudyResults`           the tables and curves; ``save``/``load`` a directory
`sign_changes`           where a signed Δ(ω) changes sign, and in which direction
`branch_jumps`           where Δ(ω) jumps by > π (phase unwrapping, not a zero)
`local_log_slope`        d ln|Δ|/d ln ω, NaN where a zero of Δ lies in the stencil
`phase_metrics`          the above, ω_p and n by the paper's construction, and variants
`study_summary_html`     self-contained HTML fragment (table + embedded PNG figures)
`finite_size_tables`     ω_p, ω_d, ω₀, n, G₀ against the gap L_y: per size, power laws, settling
=======================  ==========================================================================
"""

from foamshear.paper.study.finite_size import finite_size_tables
from foamshear.paper.study.html import study_summary_html
from foamshear.paper.study.phase import (
    PhaseMetrics,
    branch_jumps,
    local_log_slope,
    phase_metrics,
    sign_changes,
)
from foamshear.paper.study.results import StudyResults
from foamshear.paper.study.run import analyse_study, run_study
from foamshear.paper.study.spec import (
    AnalysisConfig,
    ExecutionConfig,
    StudyError,
    StudySpec,
    expand_linear,
    load_study,
    study_path,
)

__all__ = [
    "AnalysisConfig",
    "ExecutionConfig",
    "PhaseMetrics",
    "StudyError",
    "StudyResults",
    "StudySpec",
    "analyse_study",
    "branch_jumps",
    "expand_linear",
    "finite_size_tables",
    "load_study",
    "local_log_slope",
    "phase_metrics",
    "run_study",
    "sign_changes",
    "study_path",
    "study_summary_html",
]
