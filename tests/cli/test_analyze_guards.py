"""``foamshear analyze`` guards its inputs: it never writes into (or around, or inside) a run
folder it reads, and it refuses a quasistatic run with a message that says so."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.cli._cli import assert_bad_input, foamshear, tree


@pytest.fixture(scope="module")
def quasistatic_run(tmp_path_factory, packing_gsd: Path) -> Path:
    """A finished ``foamshear run quasistatic`` folder: two large strain steps."""
    root = tmp_path_factory.mktemp("quasistatic")
    res = foamshear(
        "run", "quasistatic", "--packing", packing_gsd, "--strain-step", "0.01",
        "--max-strain", "0.02", "-o", "qs1", cwd=root,
    )  # fmt: skip
    assert res.returncode == 0, res
    return root / "qs1"


@pytest.mark.parametrize(
    ("run", "output", "flags", "where"),
    [
        ("run1", "run1", ["--overwrite"], "is the run folder"),
        ("run1", "run1", [], "is the run folder"),
        ("run1/", "./run1/../run1/", ["--overwrite"], "is the run folder"),
        ("run1/run.nc", "ABS", ["--overwrite"], "is the run folder"),
        ("link", "run1", ["--overwrite"], "is the run folder"),
        ("run1", "link/", ["--overwrite"], "is the run folder"),
        ("run1", "run1/analysis", ["--overwrite"], "is inside the run folder"),
        ("run1", ".", ["--overwrite"], "holds the run folder"),
    ],
    ids=[
        "same",
        "same-no-overwrite",
        "dots-slashes",
        "file-absolute",
        "link-in",
        "link-out",
        "inside",
        "holds",
    ],
)
def test_analyze_refuses_an_output_folder_that_is_holds_or_is_inside_a_run_folder(
    tmp_path: Path, finished_run: Path, run: str, output: str, flags: list[str], where: str
) -> None:
    (tmp_path / "link").symlink_to(finished_run, target_is_directory=True)
    output = str(finished_run) if output == "ABS" else output
    before, listing = tree(finished_run), sorted(p.name for p in tmp_path.iterdir())
    res = foamshear("analyze", run, "-o", output, *flags, "--no-figures", cwd=tmp_path)
    m = assert_bad_input(res, "--output")
    assert where in m["what"] and "apart from the run folders" in m["allowed"], res
    assert tree(finished_run) == before  # byte for byte: the run is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == listing  # and nothing was created


def test_analyze_of_a_run_file_writes_beside_its_folder_by_default(
    tmp_path: Path, finished_run: Path
) -> None:
    before = tree(finished_run)
    res = foamshear("analyze", "run1/run.nc", "--no-figures", cwd=tmp_path)
    assert res.returncode == 0, res
    assert (tmp_path / "analysis" / "summary.json").is_file()
    assert tree(finished_run) == before


def test_analyze_refuses_a_quasistatic_run_in_plain_words(
    tmp_path: Path, quasistatic_run: Path
) -> None:
    before = tree(quasistatic_run)
    res = foamshear("analyze", quasistatic_run, "-o", "an_qs", cwd=tmp_path)
    m = assert_bad_input(res, "RUN_DIRS")
    assert m["what"] == f"{str(quasistatic_run)!r} is a quasistatic (AQS) run", res
    assert m["allowed"].startswith("oscillatory or steady runs"), res
    assert "summary.json" in m["allowed"] and "LocalPhase" not in res.output, res
    assert not (tmp_path / "an_qs").exists()
    assert tree(quasistatic_run) == before


def test_analyze_help_says_which_runs_it_takes(tmp_path: Path) -> None:
    res = foamshear("analyze", "--help", cwd=tmp_path)
    assert res.returncode == 0, res
    assert "oscillatory and steady runs" in res.stdout and "Quasistatic" in res.stdout, res
