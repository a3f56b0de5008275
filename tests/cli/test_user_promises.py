"""What a new user met reading only the README, the docs and ``--help``: each promise of the
command line kept (one line for bad input, outputs that behave like any file, retries allowed,
finished work neither lost nor redone)."""

from __future__ import annotations

import json
import math
import os
import re
import stat
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.cli._cli import TINY_RUN, assert_bad_input, foamshear, tree

# ------------------------------------------------------------------------------------------------
# A word where a number goes: the same one line as from a config file
# ------------------------------------------------------------------------------------------------
WORDS = [
    # (command line, the parameter, what the line says, the range it gives)
    (["run", "oscillatory", "--omega", "abc"], "--omega", "'abc' is not a number", "> 0 [1/τ]"),
    (["run", "oscillatory", "--cycles", "1.5"], "--cycles", "not an integer", ">= 1"),
    (["run", "steady", "--shear-rate=abc"], "--shear-rate", "not a number", "> 0 [1/τ]"),
    (["run", "quasistatic", "--max-strain", "x"], "--max-strain", "not a number", "<= 100"),
    (["pack", "--n-total", "many"], "--n-total", "'many' is not an integer", ">= 40"),
    (["analyze", "run1", "--tolerance", "x"], "--tolerance", "not a number", "< 1"),
    (["experiment", "synth", "r", "-o", "v.tif", "--fps", "x"], "--fps", "not a number", "[1/s]"),
    (["run", "oscillatory", "--threads", "x"], "--threads", "not an integer", "an integer"),
]


@pytest.mark.parametrize(("args", "parameter", "what", "allowed"), WORDS, ids=[w[1] for w in WORDS])
def test_a_word_for_a_number_is_one_line_with_the_range(
    tmp_path: Path, args: list[str], parameter: str, what: str, allowed: str
) -> None:
    res = foamshear(*args, cwd=tmp_path)
    m = assert_bad_input(res, parameter)
    assert what in m["what"], res
    assert allowed in m["allowed"], res
    assert "Input should be" not in res.output, res  # pydantic's words, not the user's
    assert list(tmp_path.iterdir()) == [], res


def test_the_flag_and_the_config_file_say_it_alike(tmp_path: Path) -> None:
    (tmp_path / "run.toml").write_text('[oscillatory]\nomega = "abc"\n')
    from_file = foamshear("run", "oscillatory", "-c", "run.toml", cwd=tmp_path)
    from_flag = foamshear("run", "oscillatory", "--omega", "abc", cwd=tmp_path)
    a = assert_bad_input(from_file, "omega in run.toml [oscillatory]")
    b = assert_bad_input(from_flag, "--omega")
    assert (a["what"], a["allowed"]) == (b["what"], b["allowed"])


# ------------------------------------------------------------------------------------------------
# Output paths: a folder output is created with its parents, a file goes into an existing folder
# ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory: pytest.TempPathFactory, packing_gsd: Path) -> Path:
    """A tiny run with the positions recorded (what ``experiment synth`` renders)."""
    root = tmp_path_factory.mktemp("recorded")
    res = foamshear(
        "run", "oscillatory", "--packing", packing_gsd, *TINY_RUN, "--cycles", "2",
        "--record-positions", "-o", "run1", "-q", cwd=root,
    )  # fmt: skip
    assert res.returncode == 0, res
    return root / "run1"


def test_synth_into_a_missing_folder_is_refused_like_pack(
    tmp_path: Path, recorded_run: Path
) -> None:
    synth = foamshear(
        "experiment", "synth", recorded_run, "-o", "newdir/x.tif", "--frames-per-period", "4",
        cwd=tmp_path,
    )  # fmt: skip
    pack = foamshear("pack", "-o", "newdir/p.gsd", cwd=tmp_path)
    for res in (synth, pack):
        m = assert_bad_input(res, "--output")
        assert "'newdir' does not exist" in m["what"], res
        assert "in an existing folder" in m["allowed"], res
    assert list(tmp_path.iterdir()) == []


def test_synth_creates_a_folder_of_pngs_with_its_parents(
    tmp_path: Path, recorded_run: Path
) -> None:
    res = foamshear(
        "experiment", "synth", recorded_run, "-o", "a/b/frames", "--frames-per-period", "4",
        "-q", cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res
    meta = json.loads((tmp_path / "a/b/frames.meta.json").read_text())
    assert len(list((tmp_path / "a/b/frames").glob("*.png"))) >= 4, meta


def test_sweep_table_into_a_missing_folder_is_refused_before_the_sweep(tmp_path: Path) -> None:
    spec = 'name = "t"\nn_total = 60\n[oscillatory]\ncycles = 1\n[[grid]]\nomega = [0.2]\n'
    (tmp_path / "spec.toml").write_text(spec)
    res = foamshear("sweep", "run", "spec.toml", "-o", "nd/t.nc", "--store", "st", cwd=tmp_path)
    m = assert_bad_input(res, "--output")
    assert "'nd' does not exist" in m["what"], res
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


# ------------------------------------------------------------------------------------------------
# calibrate: a region that is not there is said in words
# ------------------------------------------------------------------------------------------------
def _sweep_csv(path: Path, ratio_d: float) -> Path:
    rows = ["phi,damping,omega_d_over_omega_c,omega_d_over_omega_c_err,"
            "omega_p_over_omega_c,omega_p_over_omega_c_err"]  # fmt: skip
    for phi in (0.85, 0.86):
        for b in (1.0, 2.0):
            d = ratio_d if (phi, b) == (0.86, 2.0) else 50.0
            rows.append(f"{phi},{b},{d},0.5,4.65,0.5")
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("agrees", [True, False])
def test_calibrate_says_what_it_found_without_none(tmp_path: Path, agrees: bool) -> None:
    # the raft's default ratios: ω_d/ω_c = 9.79 ± 1.22, ω_p/ω_c = 4.65 ± 2.20
    _sweep_csv(tmp_path / "s.csv", 9.8 if agrees else 50.0)
    res = foamshear("experiment", "calibrate", "s.csv", "-o", "cal", "-q", cwd=tmp_path)
    assert res.returncode == 0, res
    assert "None" not in res.output, res
    if agrees:
        assert "1 of 4 state points agree; φ in [0.86, 0.86], b* in [2, 2]" in res.stdout, res
    else:
        assert "φ and b* not determined (no state point within 1 σ" in res.stdout, res
        assert "; the closest is φ = " in res.stdout, res
    assert (tmp_path / "cal" / "calibration.json").is_file()


# ------------------------------------------------------------------------------------------------
# Phases as the user reads them: in (−π, π]
# ------------------------------------------------------------------------------------------------
def test_the_paddle_phase_is_shown_wrapped_and_stored_as_given(
    tmp_path: Path, recorded_run: Path
) -> None:
    res = foamshear(
        "experiment", "synth", recorded_run, "-o", "raft.tif", "--frames-per-period", "8",
        "-q", cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res
    meta_path = tmp_path / "raft.meta.json"
    meta = json.loads(meta_path.read_text())
    meta["phase0"] = meta["phase0"] + 2 * math.pi - 0.4  # a reference in [0, 2π), past π
    meta_path.write_text(json.dumps(meta))
    res = foamshear("experiment", "analyze", "raft.tif", "--from-meta", "-o", "an", cwd=tmp_path)
    assert res.returncode == 0, res
    m = re.search(r"paddle phase φ0 = (\S+) ± \S+ rad \(given\)", res.output)
    assert m is not None, res
    shown = float(m[1])
    assert -math.pi < shown <= math.pi, res
    assert math.isclose(shown, math.remainder(meta["phase0"], 2 * math.pi), abs_tol=1e-4), res
    stored = json.loads((tmp_path / "an" / "raft" / "summary.json").read_text())["phase0"]
    assert stored == meta["phase0"]  # the record keeps the number as given


# ------------------------------------------------------------------------------------------------
# run quasistatic: at least one strain step
# ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("from_config", [False, True])
def test_a_max_strain_below_one_step_is_refused(
    tmp_path: Path, packing_gsd: Path, from_config: bool
) -> None:
    (tmp_path / "q.toml").write_text("[quasistatic]\nmax_strain = 0.001\n")
    strain = ["-c", "q.toml"] if from_config else ["--max-strain", "0.001"]
    res = foamshear(
        "run", "quasistatic", "--packing", packing_gsd, *strain, "--strain-step", "0.01",
        "-o", "qs", cwd=tmp_path,
    )  # fmt: skip
    m = assert_bad_input(res, "--max-strain")
    assert "0.001" in m["what"] and "--strain-step 0.01" in m["what"], res
    assert "--max-strain >= --strain-step" in m["allowed"], res
    assert sorted(p.name for p in tmp_path.iterdir()) == ["q.toml"]


# ------------------------------------------------------------------------------------------------
# Written files honour the umask, GSD files included
# ------------------------------------------------------------------------------------------------
@pytest.fixture
def umask_022() -> Iterator[int]:
    """The commonest umask, for the command started by the test (and restored after)."""
    old = os.umask(0o022)
    try:
        yield 0o022
    finally:
        os.umask(old)


def test_packings_and_trajectories_get_the_mode_of_any_new_file(
    tmp_path: Path, umask_022: int
) -> None:
    res = foamshear("pack", "--n-total", "60", "-o", "p.gsd", "-q", cwd=tmp_path)
    assert res.returncode == 0, res
    res = foamshear(
        "run", "oscillatory", "--packing", "p.gsd", *TINY_RUN, "--trajectory", "-o", "run1", "-q",
        cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res
    expected = 0o666 & ~umask_022
    modes = {
        str(p.relative_to(tmp_path)): stat.S_IMODE(p.stat().st_mode)
        for p in tmp_path.rglob("*")
        if p.is_file()
    }
    assert {"p.gsd", "run1/trajectory.gsd", "run1/run.nc", "run1/command.json"} <= set(modes)
    assert modes == dict.fromkeys(modes, expected), {k: oct(m) for k, m in modes.items()}


# ------------------------------------------------------------------------------------------------
# A run that blew up may be retried in its folder; a finished one is never replaced
# ------------------------------------------------------------------------------------------------
BLOWS_UP = ["--shear-rate", "5"]  # far too fast for soft bubbles: overlaps run away
STEADY_OK = ["--shear-rate", "0.05", "--strain", "0.5", "--min-time", "10"]


def test_a_failed_run_is_marked_and_the_same_command_replaces_it(
    tmp_path: Path, packing_gsd: Path
) -> None:
    steady = ["run", "steady", "--packing", packing_gsd, "-o", "run1"]
    res = foamshear(*steady, *BLOWS_UP, "-q", cwd=tmp_path)
    assert res.returncode == 1, res
    assert len(res.lines()) == 1 and res.lines()[0].startswith("error: run: the run blew up"), res
    record = json.loads((tmp_path / "run1" / "command.json").read_text())
    assert "blew up" in record["failed"]
    other = foamshear("run", "oscillatory", "--packing", packing_gsd, "-o", "run1", cwd=tmp_path)
    assert_bad_input(other, "--output")  # another command's output, failed or not, is kept
    res = foamshear(*steady, *STEADY_OK, cwd=tmp_path)  # the retry, with a gentler drive
    assert res.returncode == 0, res
    assert "replacing the failed 'run steady' in run1" in res.stderr, res
    record = json.loads((tmp_path / "run1" / "command.json").read_text())
    assert "failed" not in record and record["parameters"]["shear_rate"] == 0.05
    finished = tree(tmp_path / "run1")
    res = foamshear(*steady, *BLOWS_UP, "-q", cwd=tmp_path)  # finished: refused, untouched
    m = assert_bad_input(res, "--output")
    assert "other parameters" in m["what"], res
    assert tree(tmp_path / "run1") == finished


# ------------------------------------------------------------------------------------------------
# analyze: a finished analysis of the same runs is reported, not redone (unless --overwrite)
# ------------------------------------------------------------------------------------------------
def _mtimes(path: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in sorted(path.iterdir())}


def test_analyze_again_reports_and_skips_and_overwrite_redoes(
    tmp_path: Path, finished_run: Path
) -> None:
    args = ["analyze", finished_run, "-o", "ana", "--no-figures"]
    first = foamshear(*args, cwd=tmp_path)
    assert first.returncode == 0, first
    # one cycle from rest: its only peak instant is t = 0, so no profile, and it says so
    assert "run1: no velocity profile (" in first.stderr, first
    across = "profile_shape: not computed (they need oscillatory runs at two frequencies or more)"
    assert across in first.stdout, first
    before = _mtimes(tmp_path / "ana")
    assert "summary.json" in before and "run1_analysis.nc" in before
    again = foamshear(*args, cwd=tmp_path)
    assert again.returncode == 0, again
    notes = [line for line in again.lines() if "already holds this analysis" in line]
    assert len(notes) == 1 and "nothing to do" in notes[0], again
    assert "run1: omega = " in again.stdout, again  # its result, reported again
    assert "wrote" not in again.stdout, again
    assert _mtimes(tmp_path / "ana") == before  # nothing recomputed, nothing rewritten
    redo = foamshear(*args, "--overwrite", cwd=tmp_path)
    assert redo.returncode == 0 and "already holds" not in redo.output, redo
    after = _mtimes(tmp_path / "ana")
    assert all(after[name] > before[name] for name in ("summary.json", "run1_analysis.nc"))
    other = foamshear(
        "analyze", finished_run, "-o", "ana", "--no-figures", "--m", "1", cwd=tmp_path
    )
    m = assert_bad_input(other, "--output")  # other parameters: refused, as before
    assert "other parameters" in m["what"], other


def test_overwrite_runs_a_finished_run_again(finished_run: Path, packing_gsd: Path) -> None:
    before = _mtimes(finished_run)
    res = foamshear(
        "run", "oscillatory", "--packing", packing_gsd, *TINY_RUN, "-o", "run1", "--overwrite",
        "-q", cwd=finished_run.parent,
    )  # fmt: skip
    assert res.returncode == 0 and "already holds" not in res.output, res
    assert res.stdout.startswith("wrote "), res
    assert _mtimes(finished_run)["run.nc"] > before["run.nc"]


def test_a_log_file_in_a_missing_folder_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    res = foamshear("pack", "--n-total", "60", "-o", "p.gsd", "--log-file", "nodir/x.log",
                    cwd=tmp_path)  # fmt: skip
    m = assert_bad_input(res, "--log-file")
    assert "does not exist" in m["what"], res
    assert list(tmp_path.iterdir()) == [], res
