"""The drivers of the quasistatic study: flow curves walked down in γ̇, tables, the collapse."""

from __future__ import annotations

import numpy as np
import pytest

from foamshear.engine.simulation import Run
from foamshear.model.packing import make_packing
from foamshear.paper.yielding import flow_curve_down, flow_points


def test_flow_curve_walks_down_from_the_previous_end_and_resumes(tmp_path):
    packing = make_packing(n_total=80, seed=6)
    rates = [0.05, 0.03, 0.02]
    kw = dict(first_strain=0.2, first_time=5.0, strain=0.1, min_time=2.0)
    paths = flow_curve_down(tmp_path, packing, rates, **kw)
    runs = [Run.load(p).dataset for p in paths]
    assert [r.attrs["shear_rate"] for r in runs] == rates
    assert "restart_from" not in runs[0].attrs
    assert all("steady, shear_rate=" in r.attrs["restart_from"] for r in runs[1:])
    # each run starts from where the one before ended
    end = runs[0]["final_positions"].values.copy()
    end[:, 0] %= packing.lx
    np.testing.assert_allclose(runs[1]["initial_positions"].values, end, atol=1e-12)
    stamp = [p.joinpath("run.nc").stat().st_mtime_ns for p in paths]
    again = flow_curve_down(tmp_path, packing, rates, **kw)
    assert [p.joinpath("run.nc").stat().st_mtime_ns for p in again] == stamp  # nothing re-run
    with pytest.raises(ValueError, match="another rate"):
        flow_curve_down(tmp_path, packing, [0.05, 0.04], **kw)
    pts = flow_points(paths, transient_strain=0.0, transient_time=0.0)
    np.testing.assert_array_equal(pts["shear_rate"], sorted(rates, reverse=True))
    assert np.all(pts["stress"] > 0)
    short = flow_points(paths, fraction=0.5, transient_strain=0.0, transient_time=0.0)
    assert np.all(short["t_end"] < pts["t_end"])


def test_a_first_rate_that_blows_up_from_rest_is_recorded_and_skipped(tmp_path):
    from foamshear.engine.engine import SimulationError

    packing = make_packing(n_total=80, seed=6)
    rates = [1.0, 0.05, 0.03]  # 1/τ: the wall set moving at 1 σ/τ per σ drives a pair through
    kw = dict(first_strain=0.2, first_time=5.0, strain=0.1, min_time=2.0)
    with pytest.raises(SimulationError, match="blew up"):
        flow_curve_down(tmp_path / "raise", packing, rates, **kw)
    assert not (tmp_path / "raise" / "rate00").exists()
    paths = flow_curve_down(tmp_path / "skip", packing, rates, skip_blown_start=True, **kw)
    assert "rate 1:" in paths[0].joinpath("blown_up.txt").read_text()
    assert not paths[0].joinpath("run.nc").exists()
    runs = [Run.load(p).dataset for p in paths[1:]]
    assert "restart_from" not in runs[0].attrs  # the next rate starts from rest
    assert "steady, shear_rate=" in runs[1].attrs["restart_from"]
    stamp = [p.joinpath("run.nc").stat().st_mtime_ns for p in paths[1:]]
    again = flow_curve_down(tmp_path / "skip", packing, rates, skip_blown_start=True, **kw)
    assert [p.joinpath("run.nc").stat().st_mtime_ns for p in again[1:]] == stamp
    pts = flow_points(paths, transient_strain=0.0, transient_time=0.0)
    np.testing.assert_array_equal(pts["shear_rate"], [0.05, 0.03])


def test_reach_cost_walks_down_to_the_herschel_bulkley_rate():
    from foamshear.paper.yielding import reach_cost

    # Σ = σ_y + Kγ̇^n reaches 1.1σ_y at (0.1σ_y/K)^(1/n) = 1e-6 for σ_y = 1, K = 100, n = 0.5
    got = reach_cost(1e-4, 1.0, 100.0, 0.5, tau_per_s=100.0)
    assert got["rate"] == pytest.approx(1e-6)
    assert got["runs"] == 12  # two decades at 6 per decade
    rates = 1e-4 * 10.0 ** (-np.arange(1, 13) / 6)
    assert got["time_tau"] == pytest.approx(np.sum(np.maximum(0.3 / rates, 1500.0)))
    assert got["core_hours"] == pytest.approx(got["time_tau"] / 100.0 / 3600.0)
    assert reach_cost(1e-7, 1.0, 100.0, 0.5, 100.0)["runs"] == 0
    assert np.isnan(reach_cost(1e-4, 1.0, float("nan"), 0.5, 100.0)["rate"])


def test_tables_of_seed_rows(tmp_path):
    import json

    from foamshear.paper.yielding import geometry_table, must_show_table, write_table

    rows = [{"seed": s, "sigma_y": 1e-4 * (1 + s), "rule_n_high": {2: 1e-3, 3: 2e-3}}
            for s in range(3)]  # fmt: skip
    must = must_show_table({"n1280": rows, "n320": rows[:1]})
    sy = next(r for r in must if r["quantity"] == "sigma_y")
    assert sy["seed1"] == pytest.approx(2e-4)
    assert sy["n1280_mean"] == pytest.approx(2e-4) and sy["n1280_std"] == pytest.approx(1e-4)
    assert sy["n320_n"] == 1 and np.isnan(sy["n320_std"])
    write_table(tmp_path / "must", must)
    assert json.loads((tmp_path / "must.json").read_text())[0]["quantity"] == "phi_J"
    assert "n1280_mean" in (tmp_path / "must.csv").read_text().splitlines()[0]
    geo = [{"geometry": g, "seed": s, "omega_p": w, "omega_d_01": 2 * w}
           for g, w in (("paper", 0.02), ("raft", 0.03)) for s in range(2)]  # fmt: skip
    table = geometry_table(geo, {"hb": 1e-4})
    paper, raft = table[0], table[1]
    assert paper["source"].endswith("paper geometry") and raft["source"].endswith("raft geometry")
    assert raft["omega_p/omega_c[hb]"] == pytest.approx(0.03 / (2 * np.pi * 1e-4))
    assert table[-1]["omega_d_01/omega_c[paper]"] == pytest.approx(4.0 / (2 * np.pi * 0.065))


def test_collapse_table_on_a_synthetic_family():
    from foamshear.paper.yielding import PUBLISHED_EXPONENTS, collapse_table

    rates = np.geomspace(1e-6, 3e-2, 12)
    curves = [{"phi": 0.85 + d, "delta_phi": d, "phi_J": 0.85, "shear_rate": rates,
               "stress": d * (1 + np.sqrt(rates / d**2)), "stationary": np.ones(12, bool)}
              for d in (0.005, 0.01, 0.02, 0.05)]  # fmt: skip
    for c in curves:
        c["sigma_y"] = c["delta_phi"]  # σ_y ∝ Δφ
    t = collapse_table(curves, phi_j_shift=0.001, grid=21)
    assert t["free"]["stress_exponent"] == pytest.approx(1.0, abs=0.03)
    assert t["free"]["rate_exponent"] == pytest.approx(2.0, abs=0.06)
    tighe = t["published"][next(iter(PUBLISHED_EXPONENTS))]
    assert tighe["scatter"] < 0.01
    assert set(t["phi_J_shifted"]) == {"-0.001", "+0.001"}
    assert t["yield_exponent"]["a"] == pytest.approx(1.0)
    assert t["stress_fixed_aqs"]["rate_exponent"] == pytest.approx(2.0, abs=0.06)
    assert t["free_low_rates"]["stress_exponent"] == pytest.approx(1.0, abs=0.05)
