"""The amplitude study's bookkeeping on hand-made rows: linear rules, seed statistics, the docs
table, the report's data (no engine run; the section's HTML: tests/validation/test_report.py)."""

from __future__ import annotations

import json
import math

import pytest

from foamshear.paper.amplitude import (
    LINEAR_RULES,
    linear_verdict,
    markdown_table,
    report_section,
    summary_rows,
)


def _row(seed: int, amplitude: float, **over: float) -> dict:
    row = {
        "phi": 0.86,
        "seed": seed,
        "amplitude": amplitude,
        "gamma0": amplitude / 48.35,
        "gamma_ratio": amplitude / 48.35 / 0.0088,
        "W_ratio": 1.0,
        "D_ratio": 1.0,
        "ratio3": 0.001,
        "ratio5": 0.001,
        "G_rel_diff": 0.01,
        "G_storage_ratio": 0.99,
        "G_loss_ratio": 1.0,
        "Delta_diff": 0.0,
        "contacts_changed_fraction": 0.01,
        "contacts_irreversible_fraction": 0.0,
        "stress_drops": 0,
        "stress_drops_per_cycle": 0.0,
        "d2min_mean": 1e-5,
        "rearranged_per_cycle": 0.0,
        "rearranged_nonrattler_per_cycle": 0.0,
        "t1_events": 0,
        "t1_per_cycle": 0.0,
    }
    row.update(over)
    row.update(linear_verdict(row))
    return row


def test_linear_verdict_names_every_failing_rule():
    ok = _row(0, 0.02)
    assert ok["linear"] and all(ok[k] for k in ("linear_dissipation", "no_t1"))
    bad = _row(0, 0.8, W_ratio=1 - 2 * LINEAR_RULES["dissipation"], G_rel_diff=0.3, t1_events=1)
    assert not bad["linear"]
    assert not bad["linear_dissipation"] and not bad["linear_modulus"] and not bad["no_t1"]
    assert bad["linear_harmonics"] and bad["no_stress_drop"]
    # a rattler's wandering is not a rearrangement; a held bubble's is
    assert _row(0, 0.1, rearranged_per_cycle=2.0)["no_rearrangement"]
    assert not _row(0, 0.1, rearranged_nonrattler_per_cycle=0.3)["no_rearrangement"]


def test_summary_is_the_seed_mean_and_spread_and_the_table_shows_it():
    rows = [_row(s, a, W_ratio=w) for s, w in ((0, 0.9), (1, 1.0), (2, 1.1)) for a in (0.02, 0.8)]
    # W/πG″γ₀² = 0.9 and 1.1 break the 5 % rule: one seed of three is linear
    summary = summary_rows(rows)
    assert [(s["phi"], s["amplitude"]) for s in summary] == [(0.86, 0.02), (0.86, 0.8)]
    top = summary[1]
    assert top["seeds"] == 3 and top["seeds_linear"] == 1
    assert top["W_ratio"] == pytest.approx(1.0)
    assert top["W_ratio_std"] == pytest.approx(0.1)
    md = markdown_table(summary)
    assert md.count("\n") == 3 and "| 0.86 | 0.8 | 3 (1) |" in md
    assert "1 ± 0.1" in md
    assert "|W" not in md  # a pipe in a header would split the markdown column


def test_report_section_points_the_figures_at_the_report_folder(tmp_path):
    study = tmp_path / "amplitude"
    (study / "tables").mkdir(parents=True)
    (study / "figures").mkdir()
    (study / "figures" / "amplitude_lissajous.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert report_section(study, tmp_path) is None
    rows = summary_rows([_row(s, 0.8) for s in range(3)])
    data = {
        "setup": {"omega": 0.005, "n_total": 1280},
        "rules": LINEAR_RULES,
        "rows": rows,
        "yield": [],
        "verdict": [],
        "figures": ["figures/amplitude_lissajous.png", "figures/gone.png"],
    }
    (study / "tables" / "summary.json").write_text(json.dumps(data))
    section = report_section(study, tmp_path)
    assert section is not None
    assert section["figures"] == ["amplitude/figures/amplitude_lissajous.png"]
    assert math.isclose(section["rows"][0]["W_ratio"], 1.0)
