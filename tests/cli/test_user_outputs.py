"""Existing outputs: the user's own files are never overwritten without ``--overwrite``, a run
with other parameters is refused, a finished run is reported and skipped, and rejected input
creates nothing."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numba
import numpy as np
import pytest
import xarray as xr

from tests.cli._cli import TINY_RUN, assert_bad_input, foamshear, tree


def _users_folder(path: Path) -> dict[str, bytes]:
    path.mkdir()
    (path / "run.nc").write_bytes(b"my own results, not foamshear's")
    (path / "notes.txt").write_text("what I did on Tuesday\n")
    return tree(path)


def test_a_folder_with_the_users_own_files_is_refused(tmp_path: Path, packing_gsd: Path) -> None:
    before = _users_folder(tmp_path / "mine")
    res = foamshear(
        "run", "oscillatory", "--packing", packing_gsd, *TINY_RUN, "-o", "mine", cwd=tmp_path
    )
    m = assert_bad_input(res, "--output")
    assert "--overwrite" in m["allowed"]
    assert tree(tmp_path / "mine") == before


def test_overwrite_replaces_the_run_and_keeps_the_users_other_files(
    tmp_path: Path, packing_gsd: Path
) -> None:
    _users_folder(tmp_path / "mine")
    res = foamshear(
        "run",
        "oscillatory",
        "--packing",
        packing_gsd,
        *TINY_RUN,
        "-o",
        "mine",
        "--overwrite",
        cwd=tmp_path,
    )
    assert res.returncode == 0, res
    assert (tmp_path / "mine" / "notes.txt").read_text() == "what I did on Tuesday\n"
    assert (tmp_path / "mine" / "run.nc").read_bytes()[:4] == b"\x89HDF"


def test_a_run_with_other_parameters_in_the_same_folder_is_refused(
    finished_run: Path, packing_gsd: Path
) -> None:
    before = tree(finished_run)
    args = ["--omega", "0.1", "--cycles", "1", "--transient-cycles", "0"]
    res = foamshear(
        "run", "oscillatory", "--packing", packing_gsd, *args, "-o", "run1", cwd=finished_run.parent
    )
    m = assert_bad_input(res, "--output")
    assert "omega" in m["what"] and "0.2" in m["what"] and "0.1" in m["what"]
    assert tree(finished_run) == before


def test_a_finished_run_with_the_same_parameters_is_reported_and_skipped(
    finished_run: Path, packing_gsd: Path
) -> None:
    before = {p.name: p.stat().st_mtime_ns for p in finished_run.iterdir()}
    res = foamshear(
        "run",
        "oscillatory",
        "--packing",
        packing_gsd,
        *TINY_RUN,
        "-o",
        "run1",
        cwd=finished_run.parent,
    )
    assert res.returncode == 0, res
    assert "already holds this run" in res.output and "nothing to do" in res.output
    assert "total phase shift" in res.output  # its result is reported again
    assert {p.name: p.stat().st_mtime_ns for p in finished_run.iterdir()} == before


def test_pack_onto_an_existing_file_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "packing.gsd"
    target.write_text("somebody else's file")
    args = ["pack", "--n-total", "60", "--seed", "1", "-o", "packing.gsd"]
    assert_bad_input(foamshear(*args, cwd=tmp_path), "--output")
    assert target.read_text() == "somebody else's file"
    res = foamshear(*args, "--overwrite", cwd=tmp_path)
    assert res.returncode == 0, res
    again = foamshear(*args, cwd=tmp_path)  # the same packing: reported, not made again
    assert again.returncode == 0 and "already holds this packing" in again.output, again
    other = foamshear("pack", "--n-total", "60", "--seed", "2", "-o", "packing.gsd", cwd=tmp_path)
    m = assert_bad_input(other, "--output")
    assert "seed" in m["what"]


@pytest.mark.parametrize(
    ("args", "parameter"),
    [
        (["run", "oscillatory", "--omega", "inf", "-o", "out"], "--omega"),
        (["run", "oscillatory", "--dt", "1.0", "-o", "out"], "--dt"),
        (["run", "steady", "--shear-rate", "nan", "-o", "out"], "--shear-rate"),
        (["analyze", "nothing-here", "-o", "out"], "RUN_DIRS"),
        (["linear", "--omega-min", "nan", "-o", "out"], "--omega-min"),
        (["experiment", "analyze", "missing.avi", "-o", "out"], "SOURCES"),
        (
            ["theory", "figures", "-o", "out", "--quiet", "--log-file", "out/log.txt", "--bogus"],
            "--bogus",
        ),
    ],
)
def test_rejected_input_creates_no_folder(
    tmp_path: Path, packing_gsd: Path, args: list[str], parameter: str
) -> None:
    if args[0] in ("run", "linear"):
        args = [*args, "--packing", str(packing_gsd)]
    res = foamshear(*args, cwd=tmp_path)
    assert_bad_input(res, parameter)
    assert sorted(p.name for p in tmp_path.iterdir()) == [], res


def test_analyze_refuses_a_folder_of_other_files_and_reports_its_own(
    tmp_path: Path, finished_run: Path
) -> None:
    before = _users_folder(tmp_path / "mine")
    res = foamshear("analyze", finished_run, "-o", "mine", "--no-figures", cwd=tmp_path)
    assert_bad_input(res, "--output")
    assert tree(tmp_path / "mine") == before
    first = foamshear("analyze", finished_run, "-o", "ana", "--no-figures", cwd=tmp_path)
    assert first.returncode == 0, first
    again = foamshear("analyze", finished_run, "-o", "ana", "--no-figures", cwd=tmp_path)
    assert again.returncode == 0, again
    summary = json.loads((tmp_path / "ana" / "summary.json").read_text())
    assert summary["runs"][0]["protocol"] == "oscillatory"


@pytest.mark.parametrize(
    ("protocol", "args", "first"),
    [
        ("oscillatory", TINY_RUN, "time [tau]"),
        ("steady", ["--shear-rate", "0.05", "--strain", "0.05", "--min-time", "0"], "time [tau]"),
        ("quasistatic", ["--strain-step", "0.002", "--max-strain", "0.01"], "strain [1]"),
    ],
)
def test_every_run_writes_a_log_table_beside_run_nc(
    tmp_path: Path, packing_gsd: Path, protocol: str, args: list[str], first: str
) -> None:
    res = foamshear("run", protocol, "--packing", packing_gsd, *args, "-o", "out", cwd=tmp_path)
    assert res.returncode == 0, res
    lines = (tmp_path / "out" / "log.tsv").read_text().splitlines()
    header = lines[0].split("\t")
    assert header[:2] == ["step [1]", first]
    assert all(re.fullmatch(r"\w+ \[[^\]]+\]", h) for h in header)  # every column has its unit
    steps = [int(line.split("\t")[0]) for line in lines[1:]]
    assert steps[0] == 0 and steps == sorted(set(steps)) and len(steps) >= 5
    assert {"energy_elastic [epsilon]", "contacts [1]", "wall_work [epsilon]"} <= set(header)
    if protocol == "steady":  # the headline number is kept in the run's summary too
        summary = json.loads((tmp_path / "out" / "summary.json").read_text())
        printed = re.search(r"wall shear stress \(second half\) = ([-+.e0-9]+)", res.output)
        assert printed is not None, res
        assert summary["shear_stress_wall_second_half"] == pytest.approx(
            float(printed[1]), rel=1e-4
        )


@pytest.mark.skipif(int(numba.config.NUMBA_NUM_THREADS) < 2, reason="one numba thread here")
def test_threads_flag_runs_the_threaded_kernels_and_says_so(tmp_path: Path, packing_gsd: Path):
    """``--threads 2`` on a small packing: the run records the threaded kernels, and its
    positions equal a serial run's to round-off."""
    runs = {}
    for threads in ("1", "2"):
        res = foamshear(
            "run", "oscillatory", "--packing", packing_gsd, *TINY_RUN, "--threads", threads,
            "-o", f"t{threads}", cwd=tmp_path,
        )  # fmt: skip
        assert res.returncode == 0, res
        with xr.open_dataset(tmp_path / f"t{threads}" / "run.nc", engine="h5netcdf") as ds:
            runs[threads] = ds.load()
    assert runs["1"].attrs["kernels"] == "serial" and runs["2"].attrs["kernels"] == "threaded"
    assert runs["1"].attrs["kernel_threads"] == 1 and runs["2"].attrs["kernel_threads"] == 2
    np.testing.assert_allclose(runs["2"].ux.values, runs["1"].ux.values, rtol=0, atol=1e-10)


def test_a_log_to_a_pipe_has_no_blank_lines(tmp_path: Path, packing_gsd: Path) -> None:
    """Standard error not a terminal: no progress bar, and no empty line where it would be
    (rich's display wrote one as it closed)."""
    run = foamshear(
        "run", "oscillatory", "--packing", packing_gsd, *TINY_RUN, "-o", "r", cwd=tmp_path
    )
    spec = tmp_path / "tiny.toml"
    spec.write_text("n_total = 80\n[oscillatory]\nomega = 0.4\ncycles = 1\ntransient_cycles = 0\n")
    sweep = foamshear("sweep", "run", spec, "--store", "st", "--executor", "local", cwd=tmp_path)
    for res in (run, sweep):
        assert res.returncode == 0, res
        lines = (res.stderr + res.stdout).splitlines()
        assert lines and all(line.strip() for line in lines), res
