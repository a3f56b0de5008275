"""Careless flags on every command: one line ``error: <parameter>: <what>; allowed: <range>``,
exit status 2, no traceback, and nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.cli._cli import ROOT, assert_bad_input, foamshear

STUDY = ROOT / "studies" / "phase_study_quick.toml"

CASES = [
    # (command line, the parameter named, a word the message must contain)
    (["pack", "--phi", "nan"], "--phi", "nan"),
    (["pack", "--phi", "1.5"], "--phi", "1.5"),
    (["pack", "--n-total", "10"], "--n-total", "10"),
    (["pack", "--aspect", "inf"], "--aspect", "inf"),
    (["pack", "--seed", "-1"], "--seed", "-1"),
    (["pack", "-q", "--phi", "0.3", "--n-total", "160"], "--phi", "unjammed"),
    (["analyze"], "RUN_DIRS", "missing"),
    (["sweep", "run"], "SPEC", "missing"),
    (["run", "oscillatory", "--omega", "nan"], "--omega", "nan"),
    (["run", "oscillatory", "--omega", "-1"], "--omega", "-1"),
    (["run", "oscillatory", "--amplitude", "inf"], "--amplitude", "inf"),
    (["run", "oscillatory", "--cycles", "0"], "--cycles", "0"),
    (["run", "oscillatory", "--damping-law", "sticky"], "--damping-law", "sticky"),
    (["run", "steady", "--shear-rate", "0"], "--shear-rate", "0"),
    (["run", "steady", "--min-time", "-1"], "--min-time", "-1"),
    (["run", "oscillatory", "--threads", "0"], "--threads", "0"),
    (["run", "oscillatory", "-q", "--omega", "1e-12"], "--omega", "1e-12"),  # packing made first
    (["run", "steady", "-q", "--shear-rate", "1e-30"], "--shear-rate", "1e-30"),
    (["run", "steady", "--threads", "999"], "--threads", "999"),
    (["demo", "--omega", "nan"], "--omega", "nan"),
    (["analyze", "run1", "--tolerance", "0"], "--tolerance", "0"),
    (["analyze", "run1", "--transient-time", "nan"], "--transient-time", "nan"),
    (["linear", "--packing", "p.gsd", "--n-omega", "1"], "--n-omega", "1"),
    (["linear", "--packing", "p.gsd", "--damping", "inf"], "--damping", "inf"),
    (["theory", "eval", "--G", "nan", "--eta", "1"], "--G", "nan"),
    (["theory", "eval", "--G", "1", "--eta", "1", "--omega", "inf"], "--omega", "inf"),
    (["reproduce", "--preset", "huge"], "--preset", "huge"),
    (["reproduce", "--workers", "0"], "--workers", "0"),
    (["sweep", "run", "spec.toml", "--workers", "0"], "--workers", "0"),
    (["experiment", "synth", "run1", "-o", "v.tif", "--fps", "nan"], "--fps", "nan"),
    (["experiment", "calibrate", "s.csv", "-o", "cal", "--n-sigma", "nan"], "--n-sigma", "nan"),
    (["study", "run", str(STUDY), "-o", "st", "--preset", "huge"], "--preset", "huge"),
]


@pytest.mark.parametrize(
    ("args", "parameter", "word"), CASES, ids=[" ".join(c[0][:3]) + " " + c[1] for c in CASES]
)
def test_bad_flag_is_one_line_and_writes_nothing(
    tmp_path: Path, args: list[str], parameter: str, word: str
) -> None:
    res = foamshear(*args, cwd=tmp_path)
    m = assert_bad_input(res, parameter)
    assert word in m["what"], res
    assert "Input should be" not in res.output  # pydantic's words, not the user's
    assert list(tmp_path.iterdir()) == [], res


def test_a_missing_argument_says_what_it_is(tmp_path: Path) -> None:
    m = assert_bad_input(foamshear("sweep", "run", cwd=tmp_path), "SPEC")
    assert m["what"] == "missing" and m["allowed"] == "sweep specification (TOML)"


def test_an_unknown_option_is_one_line_too(tmp_path: Path) -> None:
    res = foamshear("pack", "--phii", "0.8", cwd=tmp_path)
    m = assert_bad_input(res, "--phii")
    assert "--phi" in m["allowed"]


def test_a_value_from_the_config_file_is_checked_like_a_flag(tmp_path: Path) -> None:
    (tmp_path / "run.toml").write_text("[oscillatory]\nomega = inf\n")
    res = foamshear("run", "oscillatory", "--config", "run.toml", "-o", "out", cwd=tmp_path)
    m = assert_bad_input(res, "omega in run.toml [oscillatory]")
    assert "inf" in m["what"]
    assert not (tmp_path / "out").exists()
