"""The finite-size part of the phase study: the power law in L_y, the settling rule, the table
built from per-scan rows, and the grids of the study file."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from foamshear.paper.study import expand_linear, load_study
from foamshear.paper.study.finite_size import (
    finite_size_fits,
    finite_size_table,
    finite_size_tables,
    has_sizes,
    power_law_fit,
    settled_size,
)
from foamshear.paper.study.html import format_finite_size, format_finite_size_fits

SIZES = {320: 24.2, 720: 36.3, 1280: 48.4, 2880: 72.6, 5120: 96.8, 11520: 145.2, 20480: 193.6}
#: Relative seed offsets: standard deviation 0.05 exactly.
OFFSETS = np.array([-0.05, 0.0, 0.05])


def _scans(product: dict[int, float], n_missing: int = 0) -> pd.DataFrame:
    """Per-scan rows of the reference family with ω_p L_y = product[N] (1 ± 5 % over seeds),
    ω_d = 1.3/L_y, ω₀ = 0.5/L_y, n = 4 and G₀ = 0.02 (± 5 %); the first ``n_missing`` seeds of
    N_t = 320 have no ω_p (not bracketed)."""
    rows = []
    for n_total, ly in SIZES.items():
        for seed, off in enumerate(OFFSETS):
            wp = product[n_total] * (1 + off) / ly
            bad = n_total == 320 and seed < n_missing
            rows.append(
                {
                    "n_total": n_total, "phi": 0.86, "size_ratio": 2.0, "aspect": 1.0,
                    "damping": 2.0, "damping_law": "contact", "bin_height": 4.0, "seed": seed,
                    "status": "complete", "Ly": ly * (1 + 0.001 * seed),
                    "omega_p": math.nan if bad else wp,
                    "fit_status": "not bracketed" if bad else "ok",
                    "omega_d_tau0.1": 1.3 * (1 + off) / ly, "omega_0": 0.5 * (1 + off) / ly,
                    "n": 4.0 * (1 + off), "G0": 0.02 * (1 + off), "static_below": 0.05,
                }
            )  # fmt: skip
    other = dict(rows[0], damping_law="reservoir", omega_p=1.0)  # not of the family
    return pd.DataFrame([*rows, other])


def test_power_law_fit_recovers_the_exponent_of_a_one_over_ly_law():
    rng = np.random.default_rng(3)
    ly = np.repeat(list(SIZES.values()), 3)
    q = 0.9 / ly * (1 + 0.05 * rng.standard_normal(ly.size))
    fit = power_law_fit(ly, q)
    assert abs(fit.exponent + 1) < 0.05 and 0 < fit.exponent_err < 0.05
    assert fit.consistent_with(-1.0) == "yes" and fit.consistent_with(0.0) == "no"
    assert fit.prefactor == pytest.approx(0.9, rel=0.15)
    assert fit.n_points == ly.size and fit.n_sizes == len(SIZES)
    # exact data: exponent exact, zero error; NaN, zero and negative values are left out
    exact = power_law_fit([10.0, 20.0, 40.0, 80.0, 80.0], [0.1, 0.05, math.nan, -1.0, 0.0125])
    assert exact.exponent == pytest.approx(-1.0) and exact.n_points == 3
    assert power_law_fit([10.0, 10.0, 10.0], [1.0, 2.0, 3.0]).consistent_with(-1) == "undetermined"


def test_settling_rule_picks_the_first_size_of_the_plateau():
    ly = np.array(list(SIZES.values()))
    # the product moves by 0.5, 0.3, 0.2, 0.1 above its plateau at the four smallest gaps, and
    # not at all from L_y = 97σ on; the seed spread 0.03 is below each of those steps / √2
    moves = np.array([0.5, 0.3, 0.2, 0.1, 0.0, 0.0, 0.0])
    seeds = [1.0 + m + 0.03 * np.array([-1.0, 0.0, 1.0]) for m in moves]
    mean = np.array([s.mean() for s in seeds])
    std = np.array([s.std(ddof=1) for s in seeds])
    st = settled_size(ly, mean, std, [3] * 7, list(SIZES), seeds)
    assert st.status == "settled" and st.ly == pytest.approx(96.8) and st.n_total == 5120
    assert st.value == pytest.approx(1.0) and st.spread == pytest.approx(0.03, rel=0.2)
    # a larger seed spread hides the last step: settled one size earlier
    st2 = settled_size(ly, mean, np.full(7, 0.08), [3] * 7)
    assert st2.ly == pytest.approx(72.6)
    # a product that keeps growing never settles
    grow = settled_size(ly, np.log(ly), np.full(7, 0.01), [3] * 7)
    assert grow.status == "still moving at the largest gap" and math.isnan(grow.ly)
    # sizes with fewer than two seeds are left out of the rule
    few = settled_size(ly[:2], mean[:2], std[:2], [1, 1])
    assert few.status.startswith("fewer than two sizes")


def test_table_and_fits_from_per_scan_rows():
    product = {n: 0.9 for n in SIZES}
    product[320], product[720] = 1.5, 1.2  # ω_p L_y settles from N_t = 1280
    scans = _scans(product, n_missing=3)
    td = pd.DataFrame(
        [
            {"n_total": n, "seed": 0, "phi": 0.86, "size_ratio": 2.0, "aspect": 1.0,
             "damping": 2.0, "damping_law": "contact", "bin_height": 4.0, "amplitude": a,
             "omega_p": 0.8 / SIZES[n], "omega_0": 0.3 / SIZES[n], "n": 2.8,
             "fit_status": "ok"}
            for n in (320, 1280, 5120) for a in (0.8, 0.01)
        ]
    )  # fmt: skip
    tables = finite_size_tables(scans, td, taus=(0.05, 0.1))
    tab, fits = tables["finite_size"], tables["finite_size_fits"]
    lin = tab[tab["source"] == "linear response"].set_index("n_total")
    assert list(lin.index) == sorted(SIZES) and set(lin["n_seeds"]) == {3}
    assert lin.loc[1280, "omega_p_Ly_mean"] == pytest.approx(0.9 * (1 + 0.001), rel=1e-3)
    assert lin.loc[1280, "omega_p_Ly_std"] == pytest.approx(0.045, rel=0.03)
    assert lin.loc[320, "omega_p_count"] == 0 and "not bracketed" in lin.loc[320, "omega_p_status"]
    assert lin.loc[1280, "G0_mean"] == pytest.approx(0.02)
    # ω_d of a packing whose static profile is already τ below y/L_y: named, not averaged
    scans2 = scans.copy()
    first = scans2.index[:1]
    scans2.loc[first, "omega_d_tau0.1"] = math.nan
    scans2.loc[first, "static_below"] = 0.15
    t2 = finite_size_tables(scans2, None, taus=(0.05, 0.1))["finite_size"].iloc[0]
    assert t2["omega_d_count"] == 2 and t2["omega_d_status"] == "2/3: exceeded at the lowest ω"
    td_rows = tab[tab["source"] == "time domain A=0.8"]
    assert sorted(td_rows["n_total"]) == [320, 1280, 5120]  # A = 0.01 left out
    assert td_rows["Ly"].to_numpy() == pytest.approx([24.2, 48.4, 96.8])
    f = fits.set_index(["source", "quantity"])
    wp = f.loc[("linear response", "omega_p")]
    assert wp["settled_status"] == "settled" and wp["settled_n_total"] == 1280
    assert wp["settled_value"] == pytest.approx(0.9, rel=0.01)
    wd = f.loc[("linear response", "omega_d")]
    assert wd["exponent"] == pytest.approx(-1.0, abs=0.01) and wd["consistent"] == "yes"
    assert wd["settled_n_total"] == 320  # ω_d L_y never moves
    G0 = f.loc[("linear response", "G0")]
    assert G0["exponent"] == pytest.approx(0.0, abs=0.01) and G0["consistent"] == "yes"
    tdwp = f.loc[("time domain A=0.8", "omega_p")]
    assert tdwp["exponent"] == pytest.approx(-1.0, abs=0.01) and tdwp["n_sizes"] == 3
    assert f.loc[("time domain A=0.8", "n"), "settled_status"].startswith("fewer than two")
    # text cells: undetermined seeds named, the rule's result written out
    cells = format_finite_size(tab)
    row320 = cells[(cells["source"] == "linear response") & (cells["N_t"] == "320")].iloc[0]
    assert row320["ω_p"].startswith("0/3: not bracketed") and "±" in row320["ω_d L_y"]
    fc = format_finite_size_fits(fits)
    assert "48.4σ (N_t 1280)" in set(fc["no longer moves from"])
    assert has_sizes(tab) and not has_sizes(tab[tab["n_total"] == 320])
    # time-domain curves without any linear scan: rows without L_y, no error
    alone = finite_size_table(pd.DataFrame(), td)[0]
    assert len(alone) == 3 and alone["Ly"].isna().all()


def test_table_of_an_empty_study_is_empty():
    table, seeds = finite_size_table(pd.DataFrame(), None)
    assert table.empty and seeds.empty and finite_size_fits(table, seeds).empty


def test_the_finite_size_grids_of_the_phase_study():
    spec = load_study("phase_study")
    scans = [s for s in expand_linear(spec) if "finite_size" in s.grids]
    sizes = [320, 720, 1280, 2880, 5120, 11520, 20480, 23040]
    assert sorted({s.packing.n_total for s in scans}) == sizes and len(scans) == 3 * len(sizes)
    for s in scans:
        assert s.packing.seed in (0, 1, 2) and s.packing.aspect == 1.0
        assert s.packing.phi == 0.86 and s.run.damping_law == "contact" and s.run.damping == 2.0
    # the sizes the study had already are the same records (state points merged)
    shared = {s.packing.n_total: s.grids for s in scans if len(s.grids) > 1}
    assert "size_small" in shared[320] and "packings" in shared[1280]
    assert "size_large" in shared[5120] and set(shared) == {320, 1280, 5120}
    td = [p for p in spec.sweep_points() if any(g.startswith("finite_size_td") for g in p.grids)]
    by_n = {n: [p for p in td if p.packing.n_total == n] for n in (320, 5120)}
    assert len(by_n[320]) == 27 and len(by_n[5120]) == 27 and len(td) == 54
    assert {p.packing.seed for p in by_n[5120]} == {0, 1, 2}
    assert {p.value("amplitude") for p in td} == {0.8}
    # N_t = 1280 at A = 0.8σ is the study's own time-domain grids: three seeds
    td1280 = [
        p
        for p in spec.sweep_points()
        if p.protocol == "oscillatory"
        and p.packing.n_total == 1280
        and p.value("amplitude") == 0.8
        and p.run.damping_law == "contact"
    ]
    assert {p.packing.seed for p in td1280} == {0, 1, 2}
    quick = load_study("phase_study", preset="quick")
    q = [s for s in expand_linear(quick) if "finite_size" in s.grids]
    assert sorted({s.packing.n_total for s in q}) == [320, 720, 1280]


def test_html_fragment_and_markdown_have_the_finite_size_section():
    from foamshear.paper.study import StudyResults, StudySpec
    from foamshear.paper.study.html import study_summary_html, summary_markdown

    tables = finite_size_tables(_scans({n: 0.9 for n in SIZES}), None, taus=(0.1,))
    res = StudyResults(spec=StudySpec(name="fs"), tables=tables)
    html = study_summary_html(res)
    assert "Finite size: against the gap L_y" in html and html.count("<table") == 2
    md = summary_markdown(res)
    assert "### Finite size (gap L_y)" in md and "| linear response | 20480 |" in md
    # one size only: no section (nothing to say about L_y)
    one = {k: v[v["n_total"] == 320] for k, v in tables.items() if "n_total" in v}
    assert "Finite size" not in study_summary_html(StudyResults(spec=res.spec, tables=one))
