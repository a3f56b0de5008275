"""Every state point labelled by p, φ − φ_J, G₀, σ_y; the raft calibration in the A → 0 limit."""

from __future__ import annotations

import math

import pytest

from foamshear.paper.report import _state_points
from foamshear.paper.reproduce import PRESETS
from foamshear.paper.study.spec import load_study
from foamshear.paper.yielding import (
    STATE_POINTS,
    calibration_series,
    calibration_table,
    state_point_plan,
    state_point_table,
)


def _needed() -> dict[tuple[int, float, float], set[int]]:
    need: dict[tuple[int, float, float], set[int]] = {}
    for preset in ("full", "quick"):
        for p in load_study("phase_study", preset=preset).points():
            k = (p.packing.n_total, p.packing.aspect, round(p.packing.phi, 4))
            need.setdefault(k, set()).add(p.packing.seed)
    for pr in PRESETS.values():
        for phi, _ in pr.series():
            need.setdefault((pr.n_total, 1.0, round(phi, 4)), set()).add(pr.seed)
    return need


def test_the_state_points_are_every_packing_of_reproduce_and_the_study():
    have = {(n, a, round(phi, 4)): set(seeds) for n, a, phi, seeds, _ in STATE_POINTS}
    assert have == _needed()
    # the plan measures every seed of every point at least once, AQS never above N_t = 11520,
    # every seed of every square cell's jamming scan
    plan = state_point_plan()
    assert {(n, a, round(phi, 4), s) for n, a, phi, s, _, _ in plan} == {
        (*k, s) for k, seeds in have.items() for s in seeds
    }
    assert not any(aqs for n, _, _, _, _, aqs in plan if n > 11520)
    assert {(n, s) for n, a, _, s, jam, _ in plan if jam and n > 5120} == {
        (n, s) for n in (11520, 20480, 23040) for s in (0, 1, 2)
    }
    assert {(n, s) for n, _, _, s, _, aqs in plan if aqs and n > 1280} == {
        (n, s) for n in (2880, 5120, 11520) for s in (0, 1, 2)
    }
    # the cheap pieces first: every jamming scan above 5120 before the first AQS run there
    first_big_aqs = min(k for k, (n, *_, aqs) in enumerate(plan) if aqs and n > 5120)
    assert max(k for k, (n, *_, jam, _) in enumerate(plan) if jam and n == 11520) < first_big_aqs


def test_the_calibration_series_are_the_full_reproductions():
    series = calibration_series("full")
    assert series == PRESETS["full"].series()
    assert len(series) == len(set(series)) == 11


def _row(n, phi, seed, **kw):
    base = {"n_total": n, "aspect": 1.0, "phi": phi, "seed": seed, "status": "ok"}
    return {**base, **kw}


def test_state_point_table_means_over_the_seeds_of_each_point():
    rows = [
        _row(1280, 0.86, 0, pressure=1e-3, G0=0.02, sigma_y=2e-4, aqs_strain_step=3e-4),
        _row(1280, 0.86, 1, pressure=3e-3, G0=0.04, sigma_y=4e-4, aqs_strain_step=1e-3),
        _row(1280, 0.86, 7, pressure=9.0),  # a seed the point does not use: left out
        _row(1280, 0.86, 1, pressure=3e-3, G0=0.04),  # the same seed again, measured in steps
        _row(1280, 0.84, 0, status="unjammed", pressure=0.0, G0=0.0, sigma_y=0.0),
    ]
    pts = ((1280, 1.0, 0.86, (0, 1), "x"), (1280, 1.0, 0.84, (0,), "y"), (320, 1.0, 0.9, (0,), "z"))
    t = state_point_table(rows, pts)
    assert [r["phi"] for r in t] == [0.86, 0.84, 0.9]
    ref = t[0]
    assert ref["pressure"] == pytest.approx(2e-3)
    assert ref["pressure_std"] == pytest.approx(math.sqrt(2) * 1e-3)
    assert ref["G0_n"] == ref["pressure_n"] == 2 and ref["sigma_y_seeds"] == "0 1"
    assert ref["aqs_strain_step"] == "0.0003 0.001"
    assert math.isnan(ref["phi_J"]) and ref["phi_J_n"] == 0
    assert t[1]["unjammed"] == 1 and t[1]["pressure"] == 0.0
    assert t[2]["pressure_n"] == 0 and math.isnan(t[2]["pressure"])


def test_the_report_renders_the_state_point_table():
    rows = [
        {"phi": 0.86, "n_total": 1280, "seed": 0, "status": "ok", "pressure": 1.6e-3,
         "phi_minus_phi_J": 0.0114, "G0": 0.0211, "sigma_y": 1.77e-4, "sigma_y_err": 6e-6,
         "aqs_strain_step": 3e-4, "gamma_y": 0.0084, "gamma0_over_gamma_y": 1.97},
        {"phi": 0.9, "n_total": 1280, "seed": 0, "status": "not determined: no minimum",
         "pressure": 8e-3},
    ]  # fmt: skip
    html = _state_points(rows)
    assert html.count("<tr>") == 3  # header + two rows
    for text in ("0.0114", "0.0211", "0.000177 ± 6e-06", "0.0003", "1.97", "no minimum"):
        assert text in html
    second = html.split("<tr>")[-1]
    assert second.count(">—<") == 6  # φ − φ_J, G₀, σ_y, δγ, γ_y, γ₀/γ_y not computed
    assert _state_points([]) == "<p>No state point.</p>"


def _geo(geometry, phi, b, seed, wd, wp):
    return {"geometry": geometry, "phi": phi, "damping": b, "seed": seed, "status": "ok",
            "omega_d_01": wd, "omega_p": wp, "G0": 0.02, "n": 3.0}  # fmt: skip


def test_calibration_finds_the_point_whose_ratios_are_the_rafts():
    from foamshear.paper.reference import experimental_ratios

    exp = experimental_ratios()
    (rd, _), (rp, _) = exp.ratio("d"), exp.ratio("p")
    gc = 1e-4
    oc = 2 * math.pi * gc
    rows = []
    for seed, eps in enumerate((0.98, 1.0, 1.02)):
        rows.append(_geo("raft", 0.86, 2.0, seed, eps * rd * oc, eps * rp * oc))  # the raft's
        rows.append(_geo("raft", 0.88, 2.0, seed, 3 * rd * oc, 3 * rp * oc))
        rows.append(_geo("paper", 0.86, 2.0, seed, 5 * rd * oc, 5 * rp * oc))
    t = calibration_table(rows, {"c": (gc, 0.1 * gc)})
    pts = {(p["geometry"], p["phi"]): p for p in t["points"]}
    assert [p["geometry"] for p in t["points"]] == ["paper", "raft", "raft"]
    ref = pts[("raft", 0.86)]
    assert ref["omega_d_over_omega_c[c]"] == pytest.approx(rd)
    # the standard error of the seed mean (sd 2 %, 3 seeds) and ω_c's 10 %, in quadrature
    assert ref["omega_p_over_omega_c_err[c]"] == pytest.approx(rp * math.hypot(0.02 / 3**0.5, 0.1))
    assert ref["omega_p_over_omega_d"] == pytest.approx(rp / rd)  # ω_c cancels
    wp_wd, wp_wd_err = t["experiment"]["omega_p_over_omega_d"]
    assert wp_wd == pytest.approx(exp.omega_p / exp.omega_d) and 0 < wp_wd_err < wp_wd
    raft = t["calibration"]["raft[c]"]
    assert raft["best"]["phi"] == 0.86 and raft["n_agree"] == 1
    assert raft["ranges"]["phi"] == (0.86, 0.86)
    paper = t["calibration"]["paper[c]"]
    assert paper["n_agree"] == 0 and paper["best"]["chi2"] > 4


def test_calibration_with_each_points_own_crossover():
    # the same ω_d, ω_p everywhere: only the points' own γ̇_c tell them apart
    from foamshear.paper.reference import experimental_ratios

    exp = experimental_ratios()
    (rd, _), (rp, _) = exp.ratio("d"), exp.ratio("p")
    gc = 1e-4
    oc = 2 * math.pi * gc
    rows = [_geo("paper", phi, 2.0, seed, rd * oc, rp * oc)
            for seed in range(3) for phi in (0.86, 0.88, 0.90)]  # fmt: skip
    own = {("paper", 0.86, 2.0): (3 * gc, 0.3 * gc), ("paper", 0.88, 2.0): (gc, 0.1 * gc)}
    t = calibration_table(rows, {"own": own, "one": (gc, 0.1 * gc)})
    pts = {p["phi"]: p for p in t["points"]}
    assert pts[0.88]["omega_d_over_omega_c[own]"] == pytest.approx(rd)
    assert pts[0.86]["omega_d_over_omega_c[own]"] == pytest.approx(rd / 3)
    assert pts[0.86]["omega_p_over_omega_c_err[own]"] == pytest.approx(rp / 3 * 0.1)
    assert math.isnan(pts[0.90]["omega_d_over_omega_c[own]"])  # no γ̇_c of its own
    assert pts[0.90]["omega_d_over_omega_c[one]"] == pytest.approx(rd)
    cal = t["calibration"]["paper[own]"]
    assert cal["gamma_dot_c"] == "own" and cal["n_agree"] == 1
    assert cal["best"]["phi"] == 0.88
    assert t["calibration"]["paper[one]"]["n_agree"] == 3
