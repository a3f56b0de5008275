"""What a new user met with ``foamshear experiment``: each refusal one line in the user's words
(``error: PARAM: what; allowed: ...``, exit status 2), the input checked before the flags, and
sizes said as the flags name them."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import tifffile

from tests.cli._cli import assert_bad_input, foamshear

#: Words of the libraries under the readers, never shown to the user.
INTERNALS = ("Errno", "backend", "BufferedReader", "iomode", "Traceback", "KeyError")


@pytest.fixture(scope="module")
def raft(tmp_path_factory: pytest.TempPathFactory, packing_160: Path) -> Path:
    """A folder with a run recorded with positions (``rec``: 160 bubbles, 2 cycles), its video
    ``vid.mp4`` (30 frames per period) with the sidecars, and its analysis ``vidan/vid``."""
    root = tmp_path_factory.mktemp("raft")
    run = ["run", "oscillatory", "--packing", packing_160, "--omega", "0.2", "--cycles", "2"]
    res = foamshear(*run, "--transient-cycles", "0", "--record-positions", "-o", "rec", cwd=root)
    assert res.returncode == 0, res
    res = foamshear("experiment", "synth", "rec", "-o", "vid.mp4", "--frames-per-period", "30",
                    "-q", cwd=root)  # fmt: skip
    assert res.returncode == 0, res
    res = foamshear("experiment", "analyze", "vid.mp4", "--from-meta", "-o", "vidan", "-q",
                    cwd=root)  # fmt: skip
    assert res.returncode == 0, res
    assert (root / "vidan" / "vid" / "summary.json").is_file()
    assert not (root / "vidan" / "summary.json").exists()
    return root


# ------------------------------------------------------------------------------------------------
# 1. check: analyze's output folder holds the analysis in OUTPUT/<stem>/
# ------------------------------------------------------------------------------------------------
def test_check_uses_the_one_analysis_in_the_output_folder_and_says_so(raft: Path) -> None:
    res = foamshear("experiment", "check", "vidan", "--truth", "vid.truth.nc", cwd=raft)
    assert res.returncode in (0, 1), res  # agreement is the pipeline's matter, not this test's
    assert "error:" not in res.output, res
    line = (res.stdout if res.returncode == 0 else res.stderr).strip()
    assert re.match(r"^(ok|FAILED): vidan/vid \(the one analysis in vidan\): Δ video = ", line), res
    direct = foamshear("experiment", "check", "vidan/vid", "--truth", "vid.truth.nc", cwd=raft)
    assert direct.returncode == res.returncode, direct
    assert "Δ video" in direct.output and "the one analysis" not in direct.output, direct


def test_check_lists_the_analyses_of_a_folder_holding_several(raft: Path, tmp_path: Path) -> None:
    for name in ("b", "a"):
        shutil.copytree(raft / "vidan" / "vid", tmp_path / "series" / name)
    shutil.copy(raft / "vidan" / "command.json", tmp_path / "series" / "command.json")
    shutil.copy(raft / "vid.truth.nc", tmp_path)
    res = foamshear("experiment", "check", "series", "--truth", "vid.truth.nc", cwd=tmp_path)
    m = assert_bad_input(res, "ANALYSIS")
    assert m["what"] == "'series' holds 2 analyses", res
    assert m["allowed"] == "one of series/a, series/b", res


# ------------------------------------------------------------------------------------------------
# 2. check: a run's folder is not an analysis
# ------------------------------------------------------------------------------------------------
def test_check_names_the_command_that_wrote_a_run_folder(raft: Path, finished_run: Path) -> None:
    cwd = finished_run.parent
    shutil.copy(raft / "vid.truth.nc", cwd)
    res = foamshear("experiment", "check", "run1", "--truth", "vid.truth.nc", cwd=cwd)
    m = assert_bad_input(res, "ANALYSIS")
    assert m["what"] == (
        "'run1' holds the output of 'foamshear run oscillatory', not of "
        "'foamshear experiment analyze'"
    ), res
    assert m["allowed"] == "a folder experiment analyze wrote", res
    assert not any(word in res.output for word in INTERNALS), res
    # without its record, the run's summary.json still tells
    (cwd / "bare").mkdir()
    shutil.copy(finished_run / "summary.json", cwd / "bare")
    res = foamshear("experiment", "check", "bare", "--truth", "vid.truth.nc", cwd=cwd)
    m = assert_bad_input(res, "ANALYSIS")
    assert "is the summary of a 'oscillatory' run, not of an analysis" in m["what"], res


def test_check_names_a_run_given_as_the_truth(raft: Path) -> None:
    res = foamshear("experiment", "check", "vidan/vid", "--truth", "rec/run.nc", cwd=raft)
    m = assert_bad_input(res, "--truth")
    assert m["what"] == "'rec/run.nc' is no ground truth synth wrote (no total_phase)", res
    res = foamshear("experiment", "check", "vidan/vid", "--truth", "vid.meta.json", cwd=raft)
    assert assert_bad_input(res, "--truth")["what"] == "'vid.meta.json' is not a NetCDF file", res


# ------------------------------------------------------------------------------------------------
# 3. analyze, figures: a file that is no video, in the user's words
# ------------------------------------------------------------------------------------------------
def _sources_allowed(allowed: str) -> None:
    assert allowed.startswith("a video file FFmpeg can decode (mp4, m4v, mov, avi, mkv,"), allowed
    assert "a folder of images (png, tif, tiff, jpg, jpeg, bmp), a multi-page TIFF" in allowed


def test_a_file_that_is_no_video_is_said_without_the_readers_words(
    tmp_path: Path, packing_160: Path
) -> None:
    shutil.copy(packing_160, tmp_path / "p160.gsd")
    (tmp_path / "fake.mp4").write_text("a text file renamed\n" * 20)
    (tmp_path / "fake.tif").write_text("a text file renamed\n" * 20)
    cases = {
        "p160.gsd": "it is not a video or image sequence foamshear reads (suffix .gsd)",
        "fake.mp4": "it is not a video file FFmpeg can decode (damaged?)",
        "fake.tif": "it is not a readable TIFF file",
    }
    for name, why in cases.items():
        res = foamshear("experiment", "analyze", name, "-o", "x", cwd=tmp_path)
        m = assert_bad_input(res, "SOURCES")
        assert m["what"] == f"cannot read video {name!r}: {why}", res
        assert not any(word in res.output for word in INTERNALS), res
        _sources_allowed(m["allowed"])
        assert m["allowed"].endswith("a GIF or a tracks table (trackpy CSV/Parquet, TrackMate "
                                     "CSV or XML)"), res  # fmt: skip
    res = foamshear("experiment", "figures", "-o", "f", "--video", "fake.mp4", "--video",
                    "p160.gsd", cwd=tmp_path)  # fmt: skip
    m = assert_bad_input(res, "--video")
    assert "cannot read video 'fake.mp4': it is not a video file FFmpeg" in m["what"], res
    _sources_allowed(m["allowed"])
    assert m["allowed"].endswith("a GIF, with its .meta.json"), res
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(cases), res


# ------------------------------------------------------------------------------------------------
# 4. synth: the run first; width × height as the flags say
# ------------------------------------------------------------------------------------------------
def test_synth_refuses_a_run_without_positions_before_asking_for_a_time_scale(
    finished_run: Path,
) -> None:
    cwd = finished_run.parent
    res = foamshear("experiment", "synth", "run1", "-o", "vid.mp4", cwd=cwd)
    m = assert_bad_input(res, "RUN_DIR")
    assert m["what"] == "'run1' holds a run recorded without positions", res
    assert m["allowed"] == "a run of 'foamshear run oscillatory --record-positions'", res
    assert not (cwd / "vid.mp4").exists(), res


def test_synth_names_the_time_scale_once_the_run_is_good(raft: Path, tmp_path: Path) -> None:
    res = foamshear("experiment", "synth", raft / "rec", "-o", "vid.mp4", cwd=tmp_path)
    assert "0 time scales given" in assert_bad_input(res, "--frames-per-period")["what"], res
    assert list(tmp_path.iterdir()) == [], res


def test_synth_says_width_by_height_as_the_flags_name_them(raft: Path, tmp_path: Path) -> None:
    res = foamshear("experiment", "synth", raft / "rec", "-o", "v.tif", "--frames-per-period",
                    "8", "--width", "240", cwd=tmp_path)  # fmt: skip
    assert res.returncode == 0, res
    frames = tifffile.imread(tmp_path / "v.tif")
    n, height, width = np.shape(frames)
    assert width == 240 and height != width, frames.shape
    assert f"({n} frames, width × height = 240 × {height} px, ω = " in res.stdout, res
