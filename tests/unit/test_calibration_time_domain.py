"""The calibration rows at the paper's amplitude: time-domain Δ(ω) and profiles of a packing."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foamshear.linear.response import linear_response
from foamshear.paper.yielding import (
    geometry_row_time_domain,
    geometry_rows_on_disk,
    time_domain_omegas,
    time_domain_path,
    time_domain_plan,
    time_domain_seeds,
)

#: Two frequencies [1/τ] of the N_t = 320 packing (L_y ≈ 24σ) about its ω_d (≈ 0.06): short runs.
OMEGAS = (0.06, 0.1)
#: A small amplitude [σ]: the phase study's linear-regime time-domain runs.
SMALL_A = 0.01
#: |Δ_td − Δ_lr| bound [rad] that the phase study found for its A = 0.01σ runs of 4 measured
#: cycles after 2 from rest, at every ω (docs/study.md): the residual transient, not noise
#: (the cycle-by-cycle spread is ≲ 0.02 rad).
DELTA_TOL = 0.055
#: f(y) = v_x(y)/v_x(L_y) bound: below the smallest τ (0.05) of the ω_d rule, so that the profile
#: rule reads the same crossing in both.
PROFILE_TOL = 0.03


@pytest.fixture
def study_folder(tmp_path, small_packing):
    """A study folder whose paper-geometry packing (seed 1, φ = 0.86) is the small packing."""
    where = tmp_path / "geometry"
    where.mkdir()
    small_packing.save(where / "paper_s1_phi0.86.gsd")
    return tmp_path


def test_the_grid_is_the_phase_studys_scaled_by_the_gap():
    omegas, run, ly, cfg = time_domain_plan()
    assert len(omegas) == 12 and run["cycles"] == 4 and run["transient_cycles"] == 2
    assert run["damping_law"] == "contact" and cfg.td_min_points == 2
    np.testing.assert_allclose(time_domain_omegas(ly), omegas)
    np.testing.assert_allclose(time_domain_omegas(ly / 2), 2 * np.asarray(omegas), rtol=5e-3)


def test_small_amplitude_time_domain_is_the_linear_response_and_reruns_from_cache(
    study_folder, small_packing, monkeypatch
):
    row = geometry_row_time_domain(
        study_folder, "paper", 1, omegas=OMEGAS, amplitude=SMALL_A, log=lambda _: None
    )
    assert row["status"] == "ok" and row["amplitude"] == SMALL_A
    assert row["t1_events"] == [0, 0]  # no plastic event at A = 0.01σ
    lr = linear_response(small_packing, OMEGAS, particles=False)
    np.testing.assert_allclose(row["Delta_lr"], lr.Delta)
    np.testing.assert_allclose(row["Delta"], lr.Delta, atol=DELTA_TOL)
    assert row["max_abs_diff_lr"] <= DELTA_TOL
    # Δ grows with ω (Kelvin–Voigt-like side of ω_p), in both
    assert row["Delta"][1] > row["Delta"][0] > 0
    td_dir = study_folder / "geometry" / "td" / "paper_s1_b2_A0.01"
    for w, f_lr in zip(OMEGAS, lr.profile, strict=True):
        f_td = json.loads((td_dir / f"w{w:.6g}.json").read_text())["profile"]
        np.testing.assert_allclose(f_td, f_lr, atol=PROFILE_TOL)
    assert not list(td_dir.glob("*.npz"))  # checkpoints removed once the JSON is written
    # the profile rule crosses between the two ω in both, at the same place within 5 %
    for key in ("omega_d_005", "omega_d_01"):
        assert OMEGAS[0] < row[key] < OMEGAS[1]
        assert row[key] == pytest.approx(row[f"lr_{key}"], rel=0.05)
    # a rerun reads the cache: no simulation, the same row, also from the per-ω files alone
    import foamshear.engine.simulation as sim

    def refuse(*args, **kwargs):
        raise AssertionError("simulated again")

    monkeypatch.setattr(sim, "simulate_oscillatory", refuse)
    again = geometry_row_time_domain(
        study_folder, "paper", 1, omegas=OMEGAS, amplitude=SMALL_A, log=lambda _: None
    )
    same = ("Delta", "Delta_lr", "omega_d_005", "omega_d_01", "omegas", "G0")
    assert all(again[k] == row[k] for k in same)
    reordered = geometry_row_time_domain(
        study_folder, "paper", 1, omegas=OMEGAS[::-1], amplitude=SMALL_A, log=lambda _: None
    )
    assert all(reordered[k] == row[k] for k in same)
    path = time_domain_path(study_folder, "paper", 1, 2.0, 0.86, SMALL_A)
    assert path.name == "paper_s1_b2_A0.01_td.json"
    path.unlink()
    rebuilt = geometry_row_time_domain(
        study_folder, "paper", 1, omegas=OMEGAS, amplitude=SMALL_A, log=lambda _: None
    )
    assert all(rebuilt[k] == row[k] for k in same)


def test_the_seeds_on_disk_are_those_of_every_row_file(tmp_path):
    """Two processes with different ``--seeds`` write rows side by side; the table takes both."""
    assert time_domain_seeds(tmp_path) == []
    for geometry, seed, b, phi in [("paper", 2, 2.0, 0.86), ("raft", 0, 0.5, 0.87),
                                   ("paper", 11, 1.0, 0.88)]:  # fmt: skip
        path = time_domain_path(tmp_path, geometry, seed, b, phi, 0.8)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"geometry": geometry, "seed": seed}))
    linear = {"geometry": "paper", "seed": 7}  # a linear row, not a time-domain one
    (tmp_path / "geometry" / "paper_s7_b2.json").write_text(json.dumps(linear))
    assert time_domain_seeds(tmp_path) == [0, 2, 11]


def test_the_linear_geometry_rows_are_chosen_by_their_fields(tmp_path):
    """φ and b* read from each row; the time-domain rows beside them are not linear rows."""
    folder = tmp_path / "geometry"
    folder.mkdir()
    rows = {"paper_s0_b2.json": (0.86, 2.0), "raft_s1_b2.json": (0.86, 2.0),
            "paper_s0_phi0.87_b2.json": (0.87, 2.0), "paper_s0_b0.5.json": (0.86, 0.5),
            "paper_s0_b2_td.json": (0.86, 2.0)}  # fmt: skip
    for name, (phi, b) in rows.items():
        (folder / name).write_text(json.dumps({"geometry": name[:5], "phi": phi, "damping": b}))
    got = geometry_rows_on_disk(tmp_path, phi=0.86, damping=2.0)
    assert [r["geometry"] for r in got] == ["paper", "raft_"]
    assert len(geometry_rows_on_disk(tmp_path, phi=0.87, damping=2.0)) == 1
