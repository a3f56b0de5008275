"""Several raft videos at different ω, and the raft's flow curve: Δ(ω), ω_d, ω_p and γ̇_c.

Everything here goes through the shared analysis objects, in the experiment's units (s⁻¹):
`ProfileShape` (ω_d, ω_nl from the normalised profiles), `PhaseCrossover` (ω_p and the exponents of
Δ(ω)) and `FlowCurve` (γ̇_c by the 10 % rule, from a table of Σ against γ̇).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from foamshear.analysis import FlowCurve, PhaseCrossover, ProfileShape, VelocityProfile
from foamshear.analysis.profiles import Normalize
from foamshear.experiment.pipeline import RaftAnalysis

__all__ = ["RaftSeries", "analyze_series", "flow_curve_from_table", "read_flow_curve"]


@dataclass
class RaftSeries:
    """Analyses of one raft at several drive frequencies.

    Attributes
    ----------
    table : DataFrame
        One row per video, ascending ω: ``omega`` [s⁻¹], ``total_phase``, ``total_phase_fit_err``
        (least-squares error, which weights the fit of Δ(ω)), ``total_phase_err`` (from the
        within-bin rms: dominated by the position noise of single bubbles at low ω, not an error
        of the mean), ``delta_bottom`` [rad], ``n_tracks``, ``source``.
    profiles : list of VelocityProfile
        The normalised profiles, in the order of ``table``.
    shape : ProfileShape
        ω_d and ω_nl [s⁻¹].
    crossover : PhaseCrossover or None
        ω_p [s⁻¹] and the exponents; None when Δ(ω) has too few positive points to fit
        (``crossover_note`` says why).
    """

    analyses: list[RaftAnalysis]
    table: pd.DataFrame
    profiles: list[VelocityProfile]
    shape: ProfileShape
    crossover: PhaseCrossover | None
    crossover_note: str

    def summary(self) -> dict[str, float | str]:
        """ω_d, ω_nl, ω_p (s⁻¹), n and m, with errors and status."""
        out: dict[str, float | str] = {
            "omega_d": self.shape.omega_d,
            "omega_d_status": self.shape.omega_d_status,
            "omega_nl": self.shape.omega_nl,
            "omega_nl_status": self.shape.omega_nl_status,
        }
        if self.crossover is not None:
            c = self.crossover
            out.update(
                omega_p=c.omega_p,
                omega_p_err=c.omega_p_err,
                n=c.n,
                n_err=c.n_err,
                m=c.m,
                m_err=c.m_err,
            )
        else:
            out.update(omega_p=math.nan, omega_p_status=self.crossover_note)
        return out


def analyze_series(
    analyses: Sequence[RaftAnalysis],
    *,
    tau: float = 0.05,
    m: float | None = None,
    normalize: Normalize = "drive",
    min_points: int = 3,
) -> RaftSeries:
    """Δ(ω), ω_d and ω_p of a set of analysed videos of one raft at different ω.

    Parameters
    ----------
    analyses : sequence of RaftAnalysis
        One per video; their ω must be distinct.
    tau : float
        Profile tolerance τ of `ProfileShape`.
    m : float, optional
        Fixed high-frequency exponent of Δ(ω) for `PhaseCrossover` (None: fitted).
    normalize : {"drive", "top_bin"}
        Normalisation of the profiles (`VelocityProfile`).
    min_points : int
        Least points per power-law regime of `PhaseCrossover`.
    """
    if len(analyses) < 2:
        raise ValueError(f"a series needs at least 2 videos, got {len(analyses)}")
    ordered = sorted(analyses, key=lambda a: float(a.dataset.attrs["omega"]))
    rows = [a.summary() for a in ordered]
    table = pd.DataFrame(rows)[
        [
            "omega",
            "total_phase",
            "total_phase_fit_err",
            "total_phase_err",
            "delta_bottom",
            "n_tracks",
            "source",
        ]
    ]
    if table["omega"].duplicated().any():
        raise ValueError("the videos of a series must have distinct omega")
    profiles = [a.velocity_profile(normalize=normalize) for a in ordered]
    shape = ProfileShape(tau=tau).compute(profiles)
    try:
        crossover: PhaseCrossover | None = PhaseCrossover(m=m, min_points=min_points).compute(
            table["omega"].to_numpy(),
            table["total_phase"].to_numpy(),
            table["total_phase_fit_err"].to_numpy(),
        )
        note = "ok"
    except ValueError as err:
        crossover, note = None, str(err)
    return RaftSeries(
        analyses=list(ordered),
        table=table,
        profiles=profiles,
        shape=shape,
        crossover=crossover,
        crossover_note=note,
    )


def flow_curve_from_table(table: pd.DataFrame, *, n_high: int = 4) -> FlowCurve:
    """γ̇_c of a raft from a table of its steady-shear flow curve.

    Parameters
    ----------
    table : DataFrame
        Columns ``shear_rate`` [s⁻¹] and ``stress`` (any unit, e.g. mN/m), optionally
        ``stress_err``.
    n_high : int
        Highest-rate points that define the power law (`FlowCurve`).
    """
    missing = [c for c in ("shear_rate", "stress") if c not in table.columns]
    if missing:
        raise ValueError(f"flow-curve table lacks column(s) {', '.join(missing)}")
    err = table["stress_err"].to_numpy(float) if "stress_err" in table.columns else None
    return FlowCurve(n_high=n_high).compute_arrays(
        table["shear_rate"].to_numpy(float), table["stress"].to_numpy(float), err
    )


def read_flow_curve(path: str | Path) -> pd.DataFrame:
    """Read a flow-curve table (CSV with ``shear_rate``, ``stress`` [, ``stress_err``])."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"flow-curve table {str(path)!r} does not exist")
    try:
        return pd.read_csv(path)
    except Exception as err:
        first = (str(err).strip().splitlines() or [type(err).__name__])[0]
        raise ValueError(f"cannot read flow-curve table {str(path)!r}: {first}") from None
