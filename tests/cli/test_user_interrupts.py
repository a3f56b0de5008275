"""Ctrl-C and SIGTERM in the long commands: one line, no traceback, a checkpoint that resumes.

A real signal goes to a running ``foamshear`` process: SIGINT to the whole job (what a terminal
does on Ctrl-C: the Dask workers of ``reproduce`` get it too), SIGTERM to the main process (what
``kill`` and batch systems do).  Then the same command again, which says that it resumes and ends
with the numbers of an uninterrupted run.
"""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from foamshear.engine.logtable import read_log
from foamshear.engine.simulation import simulate_oscillatory
from foamshear.model.packing import Packing
from foamshear.paper.reproduce import PRESETS
from foamshear.workflow.sweep import collect, expand, run_sweep
from tests.cli._cli import foamshear, interrupt, start, wait_for

#: About 1 s of engine time per cycle at N_t = 160: long enough to be interrupted mid-run.
LONG = {"omega": 0.002, "cycles": 4, "transient_cycles": 1}
LONG_ARGS = ["--omega", "0.002", "--cycles", "4", "--transient-cycles", "1"]
N_CYCLES = LONG["cycles"] + LONG["transient_cycles"]

INTERRUPTED = re.compile(
    r"interrupted after (\d+) of (\d+) cycles; checkpoint saved; "
    r"run the same command again to resume"
)


def _cycle(checkpoint: Path) -> int:
    try:
        with np.load(checkpoint) as f:
            return int(f["cycle"])
    except (OSError, KeyError, ValueError):
        return 0


def _assert_clean_end(res, status: int) -> int:
    """Exit ``status``, no traceback, the last line says where it stopped; returns that cycle."""
    assert res.returncode == status, res
    for word in ("Traceback", "SystemError", "KeyboardInterrupt", "Exception"):
        assert word not in res.output, res
    m = INTERRUPTED.fullmatch(res.lines()[-1])
    assert m is not None, res
    assert int(m[2]) == N_CYCLES
    return int(m[1])


def _checkpoint_wall(ckpt: Path) -> float:
    with np.load(ckpt) as f:
        return float(f["wall_time_s"])


def _same_numbers(a: xr.Dataset, b: xr.Dataset) -> None:
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


@pytest.mark.slow
def test_ctrl_c_then_sigterm_then_the_same_command_completes_as_if_uninterrupted(
    tmp_path: Path, packing_160: Path
) -> None:
    args = ("run", "oscillatory", "--packing", packing_160, *LONG_ARGS, "-o", "run1")
    ckpt = tmp_path / "run1" / "checkpoint.npz"

    proc = start(*args, cwd=tmp_path)
    wait_for(lambda: _cycle(ckpt) >= 1, proc, timeout=120)
    first = _assert_clean_end(interrupt(proc, signal.SIGINT), 130)
    assert 1 <= first < N_CYCLES
    assert _cycle(ckpt) == first  # the checkpoint the message names is the one on disk
    wall_first = _checkpoint_wall(ckpt)
    assert wall_first > 0
    assert not (tmp_path / "run1" / "run.nc").exists()
    log = tmp_path / "run1" / "log.tsv"
    assert read_log(log)["step"], "the log table is written as the run goes"

    proc = start(*args, cwd=tmp_path)
    wait_for(lambda: _cycle(ckpt) > first, proc, timeout=120)
    res = interrupt(proc, signal.SIGTERM, group=False)
    second = _assert_clean_end(res, 128 + signal.SIGTERM)
    assert f"resuming from the checkpoint after {first} of {N_CYCLES} cycles" in res.output
    assert second > first
    wall_second = _checkpoint_wall(ckpt)  # the first leg's time, and the second's to cycle `second`
    assert wall_second > wall_first

    res = foamshear(*args, cwd=tmp_path)
    assert res.returncode == 0, res
    assert f"resuming from the checkpoint after {second} of {N_CYCLES} cycles" in res.output
    assert not ckpt.exists()
    with xr.open_dataset(tmp_path / "run1" / "run.nc", engine="h5netcdf") as ds:
        resumed = ds.load()
    # the speed counts the steps run by this call only, not those of the checkpoint
    ran = int(re.search(r"ran ([\d,]+) steps", res.output)[1].replace(",", ""))  # type: ignore[index]
    assert ran == resumed.attrs["steps"] - second * resumed.attrs["steps_per_period"]
    # the run's wall time is that of every leg, not of the last one only
    assert resumed.attrs["wall_time_s"] > wall_second

    whole = simulate_oscillatory(
        Packing.load(packing_160), log=tmp_path / "whole.tsv", **LONG
    ).dataset
    _same_numbers(resumed, whole)

    # the log table of the twice-interrupted run: every sample once, no gap, the same numbers
    table, uninterrupted = read_log(log), read_log(tmp_path / "whole.tsv")
    sps = resumed.attrs["steps_per_sample"]
    assert table["step"] == list(range(0, resumed.attrs["steps"] + 1, sps))
    assert table == uninterrupted


def _complete_records(store: Path) -> int:
    records = store / "records"
    return (
        sum((d / "MANIFEST.json").is_file() for d in records.iterdir()) if records.is_dir() else 0
    )


def _group_gone(pgid: int, timeout: float = 20) -> bool:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.2)
    return False


@pytest.mark.slow
def test_ctrl_c_in_reproduce_stops_the_workers_and_the_same_command_resumes(
    tmp_path: Path,
) -> None:
    args = ("reproduce", "--preset", "test", "-o", "rep", "--workers", "2", "--no-linear")
    n_points = len(expand(PRESETS["test"].sweep_spec()))
    store = tmp_path / "rep" / "store"

    proc = start(*args, cwd=tmp_path)
    wait_for(lambda: _complete_records(store) >= 2, proc, timeout=300)
    res = interrupt(proc, signal.SIGINT)
    assert res.returncode == 130, res
    for word in ("Traceback", "RuntimeError", "IOLoop", "KeyboardInterrupt", "distributed."):
        assert word not in res.output, res
    last = res.lines()[-1]
    m = re.fullmatch(
        r"interrupted at run (\d+) of (\d+); the complete runs are kept in (.+); "
        r"run the same command again to resume",
        last,
    )
    assert m is not None, res
    assert int(m[2]) == n_points and 2 <= int(m[1]) < n_points
    assert _group_gone(proc.pid), "worker processes outlived the command"
    # the time estimate of a short job is words, not "0.0 min"
    assert "under a minute" in res.output and "0.0 min" not in res.output, res
    done_before = _complete_records(store)

    res = foamshear(*args, cwd=tmp_path)
    assert res.returncode == 0, res
    assert f"resuming: {done_before} of {n_points} runs are complete" in res.output, res
    assert _complete_records(store) == n_points
    report = (tmp_path / "rep" / "report.html").read_text()
    assert not re.search(r"SPEC|§|\bissue \d", report)  # no internal words for the reader

    points = expand(PRESETS["test"].sweep_spec())
    base = run_sweep(points, tmp_path / "uninterrupted", executor="local")
    with xr.open_dataset(tmp_path / "rep" / "sweep.nc", engine="h5netcdf") as ds:
        resumed = ds.load()
    reference = collect(points, base.store)
    for name in reference.data_vars:
        if "wall_time" in name:  # how long it took is the only thing allowed to differ
            continue
        np.testing.assert_array_equal(resumed[name].values, reference[name].values, err_msg=name)


_SLOW_TEARDOWN = """
import atexit, time, typer
from foamshear.cli._common import command, main, session

app = typer.Typer()

@app.command()
@command
def work(quiet: bool = False) -> None:
    atexit.register(time.sleep, 3.0)  # a slow shutdown, as a Dask cluster's can be
    session().result("done")

main(app, ["--quiet"])
"""


def test_a_ctrl_c_after_the_command_finished_keeps_its_exit_status(tmp_path: Path) -> None:
    """The result is written: a Ctrl-C during the interpreter's shutdown changes nothing."""
    import subprocess
    import sys

    from tests.cli._cli import env

    proc = subprocess.Popen([sys.executable, "-c", _SLOW_TEARDOWN], cwd=tmp_path, env=env(),
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    assert proc.stdout is not None and proc.stdout.readline() == "done\n"
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0 and err == "", (proc.returncode, err)
