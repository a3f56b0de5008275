"""Amplitude sweep at fixed ω: where T1 events begin and the response leaves the linear regime.

For each amplitude A the engine runs an oscillatory shear (`amplitude_point`) and the run is
measured against the linear response (same analysis objects, `foamshear.linear._timedomain`),
with the observables of plasticity beside them (`NONLINEAR`):

* the strain amplitude γ₀ = A/L_y and the linear response's stress amplitude Σ₀ = γ₀|G*_lr|;
* the energy dissipated per cycle per unit area, W = ∮Σ dγ from the wall stress and the imposed
  strain rate (`foamshear.analysis.nonlinear.dissipated_per_cycle`), against the linear
  response's π G″_lr γ₀², and the engine's own accumulators over the same whole cycles: the
  wall's work, the dissipated energy D and the change of the elastic and kinetic energy, whose
  balance W_wall = D + ΔE_el + ΔE_kin holds to the trapezoid error of the accumulators;
* the contacts that change: static contacts (`foamshear.model.observables.contact_pairs` of the
  packing) that are open in at least one sample of the measured cycles, pairs not in contact in
  the packing that touch in at least one, and the contacts that differ between configurations
  one period apart (the irreversible part);
* stress drops (`foamshear.analysis.nonlinear.stress_drops`: steps of the wall stress beyond
  its smooth periodic part, one-sample spikes removed, θ = 0.01 of Σ₀);
* D²_min (`foamshear.model.nonaffine.d2min`, Falk & Langer 1998) of the interior bubbles between
  configurations exactly one period apart (the stroboscopic configurations at phase 0: the
  first sample of each measured cycle and the run's end), and the bubbles above
  `foamshear.engine.quasistatic.D2MIN_REARRANGED` = 0.1σ², the threshold of the AQS events: a
  reversible (linear) response returns every bubble to its place after a period, so any
  D²_min is the residue of the start-up transient (∝ A²) or a rearrangement; counted also
  without the rattlers (`foamshear.model.observables.rattlers`), whose wandering carries no
  force;
* the T1 events between the same configurations (`foamshear.model.observables.count_t1_events`).

Onsets, each the lowest sampled amplitude at which its criterion holds (the deviations
interpolated linearly in log A between the bracketing amplitudes, as
`foamshear.analysis.ProfileShape` does in log ω):

* ``contacts_any``: a contact of the static packing opens, or a new one forms, during the
  measured cycles (no interpolation; a barely jammed packing has pairs within 10⁻⁵σ of contact,
  so this happens at tiny A);
* ``contacts``: more than ``contact_fraction`` of the static contacts open or form
  (interpolated);
* ``t1``: at least one T1 event in the measured cycles (``t1_events``; no interpolation);
* ``harmonics``: max(|W₃|, |W₅|)/|W₁| of the wall stress exceeds ``harmonic_threshold``;
* ``phase``: the phases drift from the linear response, max_y |δ_td − δ_lr| > ``phase_tolerance``
  (rad, over the bins the time domain resolves);
* ``modulus``: |G*_td − G*_lr|/|G*_lr| > ``modulus_tolerance``;
* ``dissipation``: |W/(π G″_lr γ₀²) − 1| > ``dissipation_tolerance``;
* ``stress_drops``: at least one stress drop in the measured cycles (no interpolation);
* ``rearranged``: at least one bubble with D²_min > 0.1σ² over a period (no interpolation).

NaN with status "not reached" when no sampled amplitude meets a criterion, or "at the lowest
amplitude" when the first one already does.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import ArrayLike, NDArray

import foamshear.linear._timedomain as _timedomain
from foamshear.analysis.nonlinear import (
    STRESS_DROP_THRESHOLD,
    dissipated_per_cycle,
    stress_drops,
)
from foamshear.engine.logtable import read_log
from foamshear.engine.quasistatic import D2MIN_REARRANGED
from foamshear.engine.simulation import simulate_oscillatory
from foamshear.linear.response import LinearResponse, linear_response
from foamshear.model.nonaffine import d2min
from foamshear.model.observables import contact_pairs, rattlers
from foamshear.model.packing import INTERIOR, Packing

__all__ = [
    "NONLINEAR",
    "AmplitudePoint",
    "AmplitudeSweep",
    "amplitude_onsets",
    "amplitude_point",
    "amplitude_sweep",
    "plasticity",
]

#: The columns `amplitude_point` adds to the `foamshear.linear._timedomain.SCALARS` (energies per
#: unit area of the gap [ε/σ²], per cycle means over the measured cycles):
#: ``gamma0`` = A/L_y; ``stress_amplitude_lr`` = γ₀|G*_lr|; ``W_cycle`` (mean) and
#: ``W_cycle_spread`` (sample std over the cycles) of ∮Σ dγ; ``W_linear`` = π G″_lr γ₀²;
#: ``W_ratio`` = W_cycle/W_linear; ``W_wall_engine``, ``D_engine``, ``dE_engine`` (elastic +
#: kinetic) per cycle from the engine's accumulators, ``D_ratio`` = D_engine/W_linear,
#: ``energy_balance`` = max over cycles |W_wall − D − ΔE|/W_wall and ``W_quadrature`` =
#: max over cycles |W − W_wall|/W_wall; ``contacts_opened``, ``contacts_formed``,
#: ``contacts_changed_fraction`` = (opened + formed)/static, ``contacts_irreversible_fraction``
#: (mean over periods of the symmetric difference of the contact sets one period apart, over
#: static); ``stress_drops`` (total), ``stress_drops_per_cycle``, ``stress_drop_largest``
#: (largest interval drop over Σ₀); ``d2min_mean``, ``d2min_median``, ``d2min_max`` [σ²]
#: over the interior bubbles and the periods, ``rearranged_per_cycle`` (bubbles with
#: D²_min > `D2MIN_REARRANGED` per period), the same over the non-rattlers
#: (``d2min_max_nonrattler``, ``rearranged_nonrattler_per_cycle``), ``n_rattlers``,
#: ``G_storage_drift`` (`plasticity`), ``t1_per_cycle``.
NONLINEAR = (
    "gamma0",
    "stress_amplitude_lr",
    "W_cycle",
    "W_cycle_spread",
    "W_linear",
    "W_ratio",
    "W_wall_engine",
    "D_engine",
    "dE_engine",
    "D_ratio",
    "energy_balance",
    "W_quadrature",
    "contacts_opened",
    "contacts_formed",
    "contacts_changed_fraction",
    "contacts_irreversible_fraction",
    "stress_drops",
    "stress_drops_per_cycle",
    "stress_drop_largest",
    "d2min_mean",
    "d2min_median",
    "d2min_max",
    "rearranged_per_cycle",
    "d2min_max_nonrattler",
    "rearranged_nonrattler_per_cycle",
    "n_rattlers",
    "G_storage_drift",
    "t1_per_cycle",
)

ProgressCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class AmplitudeSweep:
    """Result of `amplitude_sweep`.

    Attributes
    ----------
    omega : float
        Drive frequency [1/τ].
    table : pandas.DataFrame
        One row per amplitude: ``amplitude`` and the measured scalars of
        `foamshear.linear._timedomain.SCALARS` (Δ, δ drift, profile deviation, G* of both, harmonic
        ratios, T1 events, contact counts, wall time) and the `NONLINEAR` columns.
    onsets : pandas.DataFrame
        One row per criterion (module docstring): ``criterion``, ``threshold``, ``amplitude``
        [σ], ``status``, ``bracket_low``, ``bracket_high`` (the sampled amplitudes around it).
    points : tuple of AmplitudePoint
        The runs, in the order of ``table`` (their series: Lissajous loops, D²_min, energies).
    """

    omega: float
    table: pd.DataFrame
    onsets: pd.DataFrame
    points: tuple[AmplitudePoint, ...] = ()

    def onset(self, criterion: str) -> float:
        """Onset amplitude [σ] of one criterion: "contacts_any", "contacts", "t1", "harmonics",
        "phase", "modulus", "dissipation", "stress_drops" or "rearranged" (module
        docstring)."""
        rows = self.onsets[self.onsets["criterion"] == criterion]
        if rows.empty:
            allowed = ", ".join(self.onsets["criterion"])
            raise ValueError(f"criterion={criterion!r} is not known; allowed: {allowed}")
        return float(rows["amplitude"].iloc[0])

    def plot(self, axes: Any = None) -> Any:
        """Four panels against A (see `foamshear.linear.figures.plot_amplitude_sweep`)."""
        from foamshear.linear.figures import plot_amplitude_sweep

        return plot_amplitude_sweep(self, axes=axes)


@dataclass(frozen=True)
class AmplitudePoint:
    """Result of `amplitude_point`: one run at one amplitude.

    Attributes
    ----------
    row : dict
        ``amplitude`` [σ], the `foamshear.linear._timedomain.SCALARS` and the `NONLINEAR`
        columns.
    series : xarray.Dataset
        What the figures and a re-analysis need: on ``time`` (the measured samples) ``strain``
        γ = x_wall/L_y, ``strain_rate`` [1/τ], ``stress`` Σ = −F_top,x/L_x [ε/σ²] and
        ``n_contacts``; on ``log_row`` (every sample of the whole run, t = 0 and the end
        included) ``log_time`` [τ], ``log_strain``, ``log_stress``, ``log_wall_work``,
        ``log_dissipated``, ``log_energy_elastic``, ``log_energy_kinetic`` [ε]; on ``cycle``
        (measured) ``W_cycle``, ``W_wall_engine``, ``D_engine``, ``dE_engine`` [ε/σ²],
        ``stress_drops`` and ``t1_events``; on ``period`` (consecutive stroboscopic
        configurations) ``d2min`` (period, particle) [σ²], NaN outside the interior, and
        ``contacts_irreversible``; ``strobe_positions`` (strobe, particle, xy) [σ]; ``drop_time``
        [τ] and ``drop_size`` [ε/σ²] of every stress drop.  Attributes: the row, ``omega``,
        ``Lx``, ``Ly``, ``n_phase``, ``cycles``, ``transient_cycles``, ``phi``, ``seed``.
    """

    row: dict[str, Any]
    series: xr.Dataset


def _energy_per_cycle(
    log: dict[str, list[float]], start: int, n_phase: int, cycles: int, area: float
) -> dict[str, NDArray[np.float64]]:
    """Per measured cycle, the accumulators' increments per unit area [ε/σ²]."""
    rows = start + n_phase * np.arange(cycles + 1)

    def inc(name: str) -> NDArray[np.float64]:
        v = np.asarray(log[name], dtype=float)[rows]
        return np.diff(v) / area

    de = inc("energy_elastic") + inc("energy_kinetic")
    return {"W_wall_engine": inc("wall_work"), "D_engine": inc("dissipated"), "dE_engine": de}


def plasticity(
    series: xr.Dataset,
    packing: Packing,
    drop_threshold: float = STRESS_DROP_THRESHOLD,
    d2min_threshold: float = D2MIN_REARRANGED,
) -> dict[str, float]:
    """The stress-drop, D²_min and drift columns of a point from its series (module
    docstring), so that a stored `AmplitudePoint.series` can be measured again.

    Parameters
    ----------
    series : xarray.Dataset
        `AmplitudePoint.series` (``time``, ``stress``, ``strain``, ``d2min`` and the
        attributes ``omega``, ``n_phase``, ``stress_amplitude_lr``, ``G_storage_lr``).
    packing : Packing
        The run's packing (its rattlers: `foamshear.model.observables.rattlers`).
    drop_threshold : float
        θ of `foamshear.analysis.nonlinear.stress_drops`.
    d2min_threshold : float
        D²_min [σ²] of a rearranged bubble.

    Returns
    -------
    dict
        ``stress_drops``, ``stress_drops_per_cycle``, ``stress_drop_largest`` (largest
        interval drop over Σ₀); ``d2min_mean``, ``d2min_median``, ``d2min_max`` [σ²] over the
        interior bubbles and the periods, ``rearranged_per_cycle``; the same over the
        non-rattlers, ``d2min_max_nonrattler`` and ``rearranged_nonrattler_per_cycle``
        (a rattler carries no force: its wandering is not a rearrangement of the network);
        ``n_rattlers``; ``G_storage_drift`` = (G′ of the last measured cycle − G′ of the
        first)/G′_lr, the transient left in the measured cycles.
    """
    from foamshear.analysis.moduli import Moduli

    a = series.attrs
    w = float(a["omega"])
    n = int(a["n_phase"])
    t = series["time"].values
    stress = series["stress"].values
    drops = stress_drops(t, stress, w, float(a["stress_amplitude_lr"]), threshold=drop_threshold)
    roles = np.asarray(packing.roles)
    interior = roles == INTERIOR
    rat = rattlers(
        np.asarray(packing.positions), np.asarray(packing.diameters), packing.lx, interior
    )
    d2 = series["d2min"].values
    inner = d2[:, interior]
    held = d2[:, interior & ~rat]
    strain = series["strain"].values
    g = [
        Moduli()
        .compute_arrays(
            t[k * n : (k + 1) * n], strain[k * n : (k + 1) * n], stress[k * n : (k + 1) * n], w
        )
        .G_storage[0]
        for k in (0, t.size // n - 1)
    ]
    return {
        "stress_drops": drops.count,
        "stress_drops_per_cycle": float(drops.per_cycle.mean()),
        "stress_drop_largest": drops.largest_interval,
        "d2min_mean": float(np.nanmean(inner)),
        "d2min_median": float(np.nanmedian(inner)),
        "d2min_max": float(np.nanmax(inner)),
        "rearranged_per_cycle": float(np.mean(np.sum(inner > d2min_threshold, axis=1))),
        "d2min_max_nonrattler": float(np.nanmax(held)),
        "rearranged_nonrattler_per_cycle": float(np.mean(np.sum(held > d2min_threshold, axis=1))),
        "n_rattlers": int(np.count_nonzero(rat)),
        "G_storage_drift": float((g[1] - g[0]) / float(a["G_storage_lr"])),
    }


def amplitude_point(
    packing: Packing,
    omega: float,
    amplitude: float,
    lr: LinearResponse | None = None,
    damping: float = 2.0,
    damping_law: str = "contact",
    cycles: int = 3,
    transient_cycles: int = 2,
    n_phase: int = 256,
    bin_height: float = 4.0,
    integrator: str = "gear",
    drop_threshold: float = STRESS_DROP_THRESHOLD,
    d2min_threshold: float = D2MIN_REARRANGED,
) -> AmplitudePoint:
    """One oscillatory run at amplitude A, measured against the linear response (module
    docstring).

    Parameters
    ----------
    packing : Packing
    omega : float
        ω [1/τ] > 0.
    amplitude : float
        A [σ] > 0.
    lr : LinearResponse, optional
        `linear_response` of the packing at ``[omega]`` with the same damping and bins (made
        if not given; `amplitude_sweep` passes one for all amplitudes).
    damping : float
        b*.
    damping_law : {"contact", "contact-normal", "reservoir"}
    cycles : int
        Measured cycles (≥ 2: D²_min and the irreversible contacts need two configurations one
        period apart; the run's end is the last one).
    transient_cycles : int
        Cycles before the measured ones (≥ 0).
    n_phase : int
        Samples per period (≥ 12); stress drops are resolved on T/n_phase.
    bin_height : float
        [σ].
    integrator : {"gear", "verlet"}
    drop_threshold : float
        θ of `foamshear.analysis.nonlinear.stress_drops` (relative to Σ₀ = γ₀|G*_lr|).
    d2min_threshold : float
        D²_min [σ²] above which a bubble counts as rearranged over a period.

    Returns
    -------
    AmplitudePoint
    """
    w = float(omega)
    A = float(amplitude)
    if not (math.isfinite(w) and w > 0):
        raise ValueError(f"omega={omega!r} must be a finite number > 0 (1/tau)")
    if not (math.isfinite(A) and A > 0):
        raise ValueError(f"amplitude={amplitude!r} must be a finite number > 0 (sigma)")
    if int(cycles) < 2:
        raise ValueError(f"cycles={cycles!r} must be >= 2 (D2_min compares periods)")
    if int(n_phase) < 12:
        raise ValueError(f"n_phase={n_phase} must be >= 12 (Moduli resolves 5 harmonics)")
    cycles, n_phase = int(cycles), int(n_phase)
    if lr is None:
        lr = linear_response(
            packing,
            [w],
            damping=damping,
            damping_law=damping_law,
            bin_height=bin_height,
            particles=False,
        )
    with tempfile.TemporaryDirectory() as tmp:
        log_path = Path(tmp) / "log.tsv"
        run = simulate_oscillatory(
            packing,
            w,
            amplitude=A,
            damping=damping,
            cycles=cycles,
            transient_cycles=transient_cycles,
            integrator=integrator,
            n_phase=n_phase,
            bin_height=bin_height,
            damping_law=damping_law,
            record_positions=True,
            log=log_path,
        )
        log = read_log(log_path)
    ds = run.dataset
    ds.attrs["wall_time_total_s"] = float(ds.attrs["wall_time_s"])
    res = _timedomain.measure_run(ds.drop_vars("positions"), lr, 0)
    row: dict[str, Any] = {"amplitude": A, **{n: res[n] for n in _timedomain.SCALARS}}

    lx, ly = packing.lx, packing.ly
    area = lx * ly
    gamma0 = A / ly
    g_lr = complex(lr.G_star[0])
    sigma0 = gamma0 * abs(g_lr)
    w_linear = math.pi * g_lr.imag * gamma0**2
    t = ds["time"].values
    stress = ds["shear_stress_wall"].values
    rate = ds["wall_vx"].values / ly
    W = dissipated_per_cycle(t, stress, rate, w)
    eng = _energy_per_cycle(log, int(transient_cycles) * n_phase, n_phase, cycles, area)

    # contacts: static set, and every measured sample's
    diam = np.asarray(packing.diameters, dtype=float)
    wall = np.asarray(packing.roles) != INTERIOR
    static = contact_pairs(np.asarray(packing.positions), diam, lx, wall)
    positions = ds["positions"].values
    kept = static.copy()  # static contacts closed in every sample
    touched = static.copy()  # pairs in contact in some sample
    for pos in positions:
        c = contact_pairs(pos, diam, lx, wall)
        kept = np.intersect1d(kept, c, assume_unique=True)
        touched = np.union1d(touched, c)
    opened = int(static.size - kept.size)
    formed = int(np.setdiff1d(touched, static, assume_unique=True).size)
    # stroboscopic configurations: phase 0 of each measured cycle, and the end
    strobe = np.concatenate(
        [positions[::n_phase][:cycles], ds["final_positions"].values[None]], axis=0
    )
    sampled = np.asarray(packing.roles) == INTERIOR
    d2 = np.stack([d2min(strobe[k], strobe[k + 1], diam, lx, sampled) for k in range(cycles)])
    strobe_contacts = [contact_pairs(p, diam, lx, wall) for p in strobe]
    irrev = np.array(
        [np.setxor1d(strobe_contacts[k], strobe_contacts[k + 1]).size for k in range(cycles)],
        dtype=float,
    ) / max(static.size, 1)
    t1 = ds["t1_events"].values
    row.update(
        {
            "gamma0": gamma0,
            "stress_amplitude_lr": sigma0,
            "W_cycle": float(W.mean()),
            "W_cycle_spread": float(W.std(ddof=1)) if W.size > 1 else math.nan,
            "W_linear": w_linear,
            "W_ratio": float(W.mean() / w_linear),
            "W_wall_engine": float(eng["W_wall_engine"].mean()),
            "D_engine": float(eng["D_engine"].mean()),
            "dE_engine": float(eng["dE_engine"].mean()),
            "D_ratio": float(eng["D_engine"].mean() / w_linear),
            "energy_balance": float(
                np.max(
                    np.abs(eng["W_wall_engine"] - eng["D_engine"] - eng["dE_engine"])
                    / np.abs(eng["W_wall_engine"])
                )
            ),
            "W_quadrature": float(
                np.max(np.abs(W - eng["W_wall_engine"]) / np.abs(eng["W_wall_engine"]))
            ),
            "contacts_opened": opened,
            "contacts_formed": formed,
            "contacts_changed_fraction": (opened + formed) / max(static.size, 1),
            "contacts_irreversible_fraction": float(irrev.mean()),
            "t1_per_cycle": float(np.mean(t1)),
        }
    )
    n_p = packing.n_total
    series = xr.Dataset(
        {
            "strain": ("time", ds["wall_x"].values / ly),
            "strain_rate": ("time", rate, {"units": "1/tau"}),
            "stress": ("time", stress, {"units": "epsilon/sigma^2"}),
            "n_contacts": ("time", ds["n_contacts"].values),
            "log_time": ("log_row", np.asarray(log["time"]), {"units": "tau"}),
            "log_strain": ("log_row", np.asarray(log["wall_x"]) / ly),
            "log_stress": (
                "log_row",
                np.asarray(log["shear_stress_wall"]),
                {"units": "epsilon/sigma^2"},
            ),
            "log_wall_work": ("log_row", np.asarray(log["wall_work"]), {"units": "epsilon"}),
            "log_dissipated": ("log_row", np.asarray(log["dissipated"]), {"units": "epsilon"}),
            "log_energy_elastic": (
                "log_row",
                np.asarray(log["energy_elastic"]),
                {"units": "epsilon"},
            ),
            "log_energy_kinetic": (
                "log_row",
                np.asarray(log["energy_kinetic"]),
                {"units": "epsilon"},
            ),
            "W_cycle": ("cycle", W, {"units": "epsilon/sigma^2"}),
            **{k: ("cycle", v, {"units": "epsilon/sigma^2"}) for k, v in eng.items()},
            "t1_events": ("cycle", t1),
            "d2min": (("period", "particle"), d2, {"units": "sigma^2"}),
            "contacts_irreversible": ("period", irrev),
            "strobe_positions": (("strobe", "particle", "xy"), strobe, {"units": "sigma"}),
        },
        coords={"time": ("time", t, {"units": "tau"}), "particle": np.arange(n_p)},
        attrs={
            **{k: v for k, v in row.items() if isinstance(v, (int, float, str))},
            "omega": w,
            "Lx": lx,
            "Ly": ly,
            "n_phase": n_phase,
            "cycles": cycles,
            "transient_cycles": int(transient_cycles),
            "damping": float(damping),
            "damping_law": damping_law,
            "phi": float(packing.attrs.get("phi", packing.phi)),
            "seed": int(packing.attrs.get("seed", -1)),
            "n_total": n_p,
            "drop_threshold": float(drop_threshold),
            "d2min_threshold": float(d2min_threshold),
        },
    )
    series.attrs.update(
        stress_amplitude_lr=sigma0, G_storage_lr=g_lr.real, G_loss_lr=g_lr.imag, gamma0=gamma0
    )
    row.update(plasticity(series, packing, drop_threshold, d2min_threshold))
    drops = stress_drops(t, stress, w, sigma0, threshold=drop_threshold)
    series["stress_drops"] = ("cycle", drops.per_cycle)
    series["drop_time"] = ("drop", drops.times, {"units": "tau"})
    series["drop_size"] = ("drop", drops.sizes, {"units": "epsilon/sigma^2"})
    series.attrs.update({k: v for k, v in row.items() if isinstance(v, (int, float, str))})
    return AmplitudePoint(row=row, series=series)


def _crossing(amps: np.ndarray, metric: np.ndarray, threshold: float) -> tuple[float, str, int]:
    """Lowest A with metric > threshold, linear in log A; (value, status, index of first above)."""
    above = np.flatnonzero(metric > threshold)
    if above.size == 0:
        return math.nan, "not reached", -1
    i = int(above[0])
    if i == 0:
        return math.nan, "at the lowest amplitude", 0
    x0, x1 = math.log(amps[i - 1]), math.log(amps[i])
    m0, m1 = float(metric[i - 1]), float(metric[i])
    return math.exp(x0 + (threshold - m0) / (m1 - m0) * (x1 - x0)), "ok", i


def amplitude_onsets(
    table: pd.DataFrame,
    static_contacts: int,
    cycles: int,
    harmonic_threshold: float = 0.05,
    phase_tolerance: float = 0.05,
    modulus_tolerance: float = 0.05,
    contact_fraction: float = 0.01,
    dissipation_tolerance: float = 0.05,
) -> pd.DataFrame:
    """The onset amplitudes of the module docstring from a table of `amplitude_point` rows.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per amplitude (``amplitude`` [σ] and the columns of `AmplitudePoint.row`).
    static_contacts : int
        Contacts of the static packing.
    cycles : int
        Measured cycles of the runs.
    harmonic_threshold : float
        Bound on max(|W₃|, |W₅|)/|W₁|.
    phase_tolerance : float
        Bound on max_y |δ_td − δ_lr| [rad].
    modulus_tolerance : float
        Bound on |G*_td − G*_lr|/|G*_lr|.
    contact_fraction : float
        Fraction of the static contacts that must open or form.
    dissipation_tolerance : float
        Bound on |W/(π G″_lr γ₀²) − 1|.

    Returns
    -------
    pandas.DataFrame
        ``criterion``, ``threshold``, ``amplitude`` [σ], ``status``, ``bracket_low``,
        ``bracket_high``.
    """
    table = table.sort_values("amplitude").reset_index(drop=True)
    amps = table["amplitude"].to_numpy(dtype=float)
    harm = np.maximum(table["ratio3"].to_numpy(), table["ratio5"].to_numpy())
    changed = (table["contacts_lost_max"] + table["contacts_gained_max"]).to_numpy(dtype=float)
    static = float(max(int(static_contacts), 1))
    criteria = [
        ("contacts_any", 0.5, changed, False),
        ("contacts", float(contact_fraction), changed / static, True),
        ("t1", 0.5, table["t1_events"].to_numpy(dtype=float), False),
        ("harmonics", float(harmonic_threshold), harm, True),
        ("phase", float(phase_tolerance), table["delta_diff_max"].to_numpy(), True),
        ("modulus", float(modulus_tolerance), table["G_rel_diff"].to_numpy(), True),
        (
            "dissipation",
            float(dissipation_tolerance),
            np.abs(table["W_ratio"].to_numpy() - 1.0),
            True,
        ),
        ("stress_drops", 0.5, table["stress_drops"].to_numpy(dtype=float), False),
        ("rearranged", 0.5 / int(cycles), table["rearranged_per_cycle"].to_numpy(), False),
    ]
    rows = []
    for name, thr, metric, interpolate in criteria:
        value, status, i = _crossing(amps, metric, thr)
        if status == "ok" and not interpolate:
            value = float(amps[i])
        rows.append(
            {
                "criterion": name,
                "threshold": thr,
                "amplitude": value,
                "status": status,
                "bracket_low": float(amps[i - 1]) if i > 0 else math.nan,
                "bracket_high": float(amps[i]) if i >= 0 else math.nan,
            }
        )
    return pd.DataFrame(rows)


def amplitude_sweep(
    packing: Packing,
    omega: float,
    amplitudes: ArrayLike,
    damping: float = 2.0,
    damping_law: str = "contact",
    cycles: int = 4,
    transient_cycles: int = 5,
    n_phase: int = 64,
    bin_height: float = 4.0,
    integrator: str = "gear",
    harmonic_threshold: float = 0.05,
    phase_tolerance: float = 0.05,
    modulus_tolerance: float = 0.05,
    contact_fraction: float = 0.01,
    dissipation_tolerance: float = 0.05,
    drop_threshold: float = STRESS_DROP_THRESHOLD,
    d2min_threshold: float = D2MIN_REARRANGED,
    progress: ProgressCallback | None = None,
) -> AmplitudeSweep:
    """Time-domain runs at one ω over a range of amplitudes, against the linear response.

    Parameters
    ----------
    packing : Packing
    omega : float
        ω [1/τ] > 0.
    amplitudes : array_like
        A [σ] > 0 (sorted internally).
    damping : float
        b*.
    damping_law : {"contact", "contact-normal", "reservoir"}
    cycles, transient_cycles : int
        Measured (≥ 2) and transient cycles per run (T1 events and D²_min are measured between
        consecutive cycles).
    n_phase : int
        Samples per period (≥ 12).
    bin_height : float
        [σ].
    integrator : {"gear", "verlet"}
    harmonic_threshold : float
        Linear-regime bound on max(|W₃|, |W₅|)/|W₁| (default 0.05, as `Moduli`).
    phase_tolerance : float
        Bound on max_y |δ_td − δ_lr| [rad].
    modulus_tolerance : float
        Bound on |G*_td − G*_lr|/|G*_lr|.
    contact_fraction : float
        Fraction of the static contacts that must open or form for the ``contacts`` onset.
    dissipation_tolerance : float
        Bound on |W/(π G″_lr γ₀²) − 1|.
    drop_threshold : float
        θ of the stress drops (relative to the linear stress amplitude γ₀|G*_lr|).
    d2min_threshold : float
        D²_min [σ²] of a rearranged bubble.
    progress : callable, optional
        ``progress(done, total)`` after each run.

    Returns
    -------
    AmplitudeSweep
    """
    w = float(omega)
    if not (math.isfinite(w) and w > 0):
        raise ValueError(f"omega={omega!r} must be a finite number > 0 (1/tau)")
    amps = np.sort(np.atleast_1d(np.asarray(amplitudes, dtype=float)))
    if amps.ndim != 1 or amps.size == 0 or not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise ValueError("amplitudes must be a non-empty 1-D list of numbers > 0 (sigma)")
    for name, value in (
        ("harmonic_threshold", harmonic_threshold),
        ("phase_tolerance", phase_tolerance),
        ("modulus_tolerance", modulus_tolerance),
        ("contact_fraction", contact_fraction),
        ("dissipation_tolerance", dissipation_tolerance),
        ("drop_threshold", drop_threshold),
        ("d2min_threshold", d2min_threshold),
    ):
        if not (math.isfinite(float(value)) and float(value) > 0):
            raise ValueError(f"{name}={value!r} must be a finite number > 0")
    if int(n_phase) < 12:
        raise ValueError(f"n_phase={n_phase} must be >= 12 (Moduli resolves 5 harmonics)")
    if int(cycles) < 2:
        raise ValueError(f"cycles={cycles!r} must be >= 2 (D2_min compares periods)")
    lr = linear_response(
        packing,
        [w],
        damping=damping,
        damping_law=damping_law,
        bin_height=bin_height,
        particles=False,
    )
    points = []
    for k, A in enumerate(amps):
        points.append(
            amplitude_point(
                packing,
                w,
                float(A),
                lr,
                damping,
                damping_law,
                cycles,
                transient_cycles,
                n_phase,
                bin_height,
                integrator,
                drop_threshold,
                d2min_threshold,
            )
        )
        if progress is not None:
            progress(k + 1, amps.size)
    table = pd.DataFrame([p.row for p in points])
    onsets = amplitude_onsets(
        table,
        int(lr.dataset.attrs["n_contacts"]),
        int(cycles),
        harmonic_threshold,
        phase_tolerance,
        modulus_tolerance,
        contact_fraction,
        dissipation_tolerance,
    )
    return AmplitudeSweep(omega=w, table=table, onsets=onsets, points=tuple(points))
