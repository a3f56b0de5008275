"""Defects a new user met: extreme numbers, refusals after the output existed, messages that
named internals.  Each is one line ``error: <flag>: ...; allowed: ...``, exit status 2, and
nothing written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.cli._cli import assert_bad_input, foamshear

EXTREME = [
    # (command line, the flag named, a word of the allowed range)
    (["pack", "--n-total", "100000000000"], "--n-total", "10000000"),
    (["pack", "--n-total", "40", "--aspect", "1e9"], "--aspect", "100"),
    (["pack", "--n-total", "40", "--aspect", "50"], "--aspect", "large diameters"),
    (["pack", "--n-total", "40", "--size-ratio", "1e9"], "--size-ratio", "10"),
    (["theory", "eval", "--G", "1e300", "--eta", "1e-300", "--omega", "1"], "--G", "1e+12"),
    (["theory", "eval", "--G", "1", "--eta", "1", "--Ly", "1e-300"], "--Ly", "1e-12"),
    (["theory", "eval", "--G", "1", "--eta", "1", "--rho", "1e300"], "--rho", "1e+12"),
    (["theory", "eval", "--G", "1", "--eta", "1e-300"], "--G/--eta/--rho/--Ly", "frequencies"),
]


@pytest.mark.parametrize(("args", "flag", "word"), EXTREME, ids=[c[1] for c in EXTREME])
def test_an_extreme_number_is_one_line(
    tmp_path: Path, args: list[str], flag: str, word: str
) -> None:
    res = foamshear(*args, "-q", cwd=tmp_path)
    m = assert_bad_input(res, flag)
    assert word in m["allowed"], res
    assert list(tmp_path.iterdir()) == [], res


PACKED = [
    (["run", "quasistatic", "--strain-step", "1e-12"], "--strain-step", "1,000,000 steps"),
    (["linear", "--omega-max", "1e300", "--n-omega", "3"], "--omega-max", "1e+06"),
    (["linear", "--n-omega", "100000000"], "--n-omega", "10000"),
    (["linear", "--bin-height", "1e6"], "--bin-height", "<="),
    (["run", "oscillatory", "--omega", "1e300"], "--omega", "<="),
    (["run", "steady", "--min-time", "1e300"], "--min-time", "min time"),
    (["run", "steady", "--dt", "1e-300"], "--dt", "larger dt"),
    (["run", "oscillatory", "--dt", "1e-300"], "--dt", "larger dt"),
    (["run", "oscillatory", "--cycles", "100000000000"], "--cycles", "fewer cycles"),
    (
        ["run", "oscillatory", "--transient-cycles", "99999999999999999999"],
        "--transient-cycles",
        "fewer transient cycles",
    ),
    (["run", "steady", "--strain", "1e9"], "--strain", "a smaller strain"),
    (["run", "steady", "--shear-rate", "1e-15"], "--shear-rate", "a larger shear rate"),
]


@pytest.mark.parametrize(("args", "flag", "word"), PACKED, ids=[c[1] for c in PACKED])
def test_an_extreme_number_on_a_packing_writes_nothing(
    tmp_path: Path, packing_gsd: Path, args: list[str], flag: str, word: str
) -> None:
    res = foamshear(*args, "--packing", packing_gsd, "-o", "out", cwd=tmp_path)
    m = assert_bad_input(res, flag)
    assert word in m["allowed"], res
    assert "cycles" not in m["allowed"] or args[1] != "steady", res
    assert list(tmp_path.iterdir()) == [], res


@pytest.fixture(scope="module")
def raft(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One period (40 frames) of a small synthetic raft (104 × 128 px) at ω = 3π/s."""
    import math

    import numpy as np

    from foamshear.experiment import RenderSettings, kinematic_trajectory
    from foamshear.experiment.synth import render_frames
    from foamshear.experiment.video import VideoWriter

    omega = 2 * math.pi * 1.5
    tau = 2 * math.pi / omega
    traj = kinematic_trajectory(
        omega=omega, time=np.linspace(0.0, tau, 41), Lx=8.0, Ly=6.0, total_phase=0.3, seed=1
    )
    settings = RenderSettings(seconds_per_tau=40 / 60.0 / tau, frame_shape=(104, 128))
    path = tmp_path_factory.mktemp("raft") / "raft.avi"
    with VideoWriter(path, fps=60.0) as writer:
        for frame in render_frames(traj, settings, times_s=np.arange(40) / 60.0):
            writer.write(frame)
    return path


def test_a_video_refused_after_the_analysis_leaves_no_folder(tmp_path: Path, raft: Path) -> None:
    flags = ["--mm-per-px", "0.25", "--amplitude", "2", "--bins", "4", "-q"]
    res = foamshear("experiment", "analyze", raft, "--omega", "3", *flags, "-o", "ea", cwd=tmp_path)
    assert_bad_input(res, "--paddle")
    assert list(tmp_path.iterdir()) == [], res


def test_a_scale_too_coarse_for_the_bubbles_names_mm_per_px(tmp_path: Path, raft: Path) -> None:
    flags = ["--omega", "3", "--amplitude", "2", "-o", "ea"]
    res = foamshear("experiment", "analyze", raft, "--mm-per-px", "25", *flags, cwd=tmp_path)
    m = assert_bad_input(res, "--mm-per-px")
    assert "<= 0.8333 [mm]" in m["allowed"], res
    assert list(tmp_path.iterdir()) == [], res


def test_one_video_for_the_figures_is_refused_first(tmp_path: Path, raft: Path) -> None:
    res = foamshear("experiment", "figures", "-o", "efig", "--video", raft, cwd=tmp_path)
    m = assert_bad_input(res, "--video")
    assert "at least twice" in m["allowed"], res
    assert list(tmp_path.iterdir()) == [], res


def test_a_finished_run_with_a_corrupt_file_is_run_again(
    finished_run: Path, packing_gsd: Path
) -> None:
    from tests.cli._cli import TINY_RUN

    (finished_run / "run.nc").write_text("garbage\n")
    args = ["run", "oscillatory", "--packing", packing_gsd, *TINY_RUN, "-o", finished_run.name]
    res = foamshear(*args, cwd=finished_run.parent)
    assert res.returncode == 0, res
    assert "run.nc is unreadable" in res.stderr, res
    assert "nothing to do" not in res.output, res
    again = foamshear(*args, cwd=finished_run.parent)
    assert again.returncode == 0 and "nothing to do" in again.stderr, again


def test_messages_name_the_flags_the_user_gave(finished_run: Path) -> None:
    cwd = finished_run.parent
    res = foamshear("analyze", "run1", "--fit-omega-min", "1", "--fit-omega-max", "0.1", cwd=cwd)
    assert "--fit-omega-min" in assert_bad_input(res, "--fit-omega-max")["what"], res
    res = foamshear("reproduce", "--preset", "test", "--study", "nonexist", cwd=cwd)
    assert "does not exist" in assert_bad_input(res, "--study")["what"], res


def test_messages_name_what_an_output_must_be(finished_run: Path) -> None:
    cwd = finished_run.parent
    (cwd / "afile").write_text("")
    res = foamshear("run", "oscillatory", "-o", "afile", cwd=cwd)
    assert assert_bad_input(res, "--output")["allowed"] == "a folder", res
    res = foamshear("pack", "-o", "run1", cwd=cwd)
    assert assert_bad_input(res, "--output")["allowed"] == "a file", res
    (cwd / "broken").mkdir()
    (cwd / "broken" / "command.json").write_text("{")
    res = foamshear("run", "oscillatory", "-o", "broken", cwd=cwd)
    assert "unreadable record" in assert_bad_input(res, "--output")["what"], res
    assert sorted(p.name for p in cwd.iterdir()) == ["afile", "broken", "run1"], res


def test_synth_names_the_suffixes_and_the_least_frame(finished_run: Path) -> None:
    cwd = finished_run.parent
    synth = ["experiment", "synth", "run1", "--frames-per-period", "40"]
    res = foamshear(*synth, "--output", "x.xyz", cwd=cwd)
    assert ".mp4, .m4v, .mov, .mkv, .avi, .tif" in assert_bad_input(res, "--output")["allowed"]
    res = foamshear(*synth, "--output", "x.avi", "--height", "10", cwd=cwd)
    assert assert_bad_input(res, "--height")["allowed"] == "an integer >= 16 [px]", res
    assert [p.name for p in cwd.iterdir()] == ["run1"], res


@pytest.mark.parametrize("command", [["sweep", "run", "spec.toml", "-s", "st"], ["reproduce"]])
def test_an_unreachable_scheduler_is_named_before_the_store(
    tmp_path: Path, command: list[str]
) -> None:
    res = foamshear(*command, "--scheduler", "tcp://127.0.0.1:1", "-o", "out", cwd=tmp_path)
    assert "cannot connect" in assert_bad_input(res, "--scheduler")["what"], res
    assert list(tmp_path.iterdir()) == [], res


def test_the_same_run_twice_is_refused(finished_run: Path) -> None:
    res = foamshear("analyze", "run1", "./run1/", "-o", "an", cwd=finished_run.parent)
    assert "twice" in assert_bad_input(res, "RUN_DIRS")["what"], res
    assert not (finished_run.parent / "an").exists(), res


def test_an_interrupted_overwrite_keeps_the_finished_run(
    finished_run: Path, packing_gsd: Path
) -> None:
    from tests.cli._cli import interrupt, start, tree, wait_for

    before = tree(finished_run)
    args = ["run", "oscillatory", "--packing", packing_gsd, "--omega", "0.01", "--cycles", "3"]
    proc = start(*args, "-o", finished_run.name, "--overwrite", cwd=finished_run.parent)
    log = finished_run / "log.tsv"
    wait_for(lambda: log.is_file() and log.read_bytes() != before["log.tsv"], proc, timeout=60)
    res = interrupt(proc)
    assert res.returncode == 130, res
    assert "previous run" in res.stderr and "Traceback" not in res.output, res
    assert tree(finished_run) == before, res


OVERWRITES = [
    (["run", "steady", "--shear-rate", "0.05", "--strain", "0.1"], ["--strain", "50"]),
    (["run", "quasistatic", "--strain-step", "0.01", "--max-strain", "0.05"],
     ["--max-strain", "40"]),
]  # fmt: skip


@pytest.mark.parametrize(("first", "longer"), OVERWRITES, ids=["steady", "quasistatic"])
def test_an_interrupted_overwrite_keeps_the_finished_steady_or_quasistatic_run(
    tmp_path: Path, packing_gsd: Path, first: list[str], longer: list[str]
) -> None:
    from tests.cli._cli import interrupt, start, tree, wait_for

    args = [*first, "--packing", packing_gsd, "-o", "run"]
    assert foamshear(*args, "-q", cwd=tmp_path).returncode == 0
    before = tree(tmp_path / "run")
    assert "run.nc" in before and "summary.json" in before
    proc = start(*args, *longer, "--overwrite", cwd=tmp_path)
    log = tmp_path / "run" / "log.tsv"
    wait_for(lambda: log.is_file() and log.read_bytes() != before["log.tsv"], proc, timeout=60)
    res = interrupt(proc)
    assert res.returncode == 130, res
    assert "previous run" in res.stderr and "Traceback" not in res.output, res
    assert tree(tmp_path / "run") == before, res


def test_a_packing_fire_cannot_relax_is_one_line() -> None:
    from foamshear.cli._common import BadInput
    from foamshear.cli.engine import _unjammed_is_bad_input
    from foamshear.model.params import PackingParams

    def make(**params: object) -> None:
        raise RuntimeError(
            "FIRE did not converge in 9 steps (largest force 1e-03); raise max_steps"
        )

    with pytest.raises(BadInput) as err:
        _unjammed_is_bad_input(make, PackingParams(size_ratio=9.0))
    assert err.value.parameter == "--n-total/--phi/--size-ratio/--aspect"
    assert "size_ratio=9" in err.value.what and "max_steps" not in err.value.what


CONFIGS = [
    (["run", "steady"], "[oscillatory]\nomgea = 0.1\n", "unknown key 'omgea'"),
    (["theory", "eval"], "[oscillatory]\nomgea = 0.1\n", "unknown key 'omgea'"),
    (["run", "oscillatory"], "[packing]\nn_totl = 160\n", "unknown key 'n_totl'"),
    (["run", "oscillatory"], "[packing]\nphi = 0.9\n", "phi = 0.9"),
    (["run", "steady"], "[packing]\nn_total = 320\n", "n_total = 320"),
]


@pytest.mark.parametrize(("args", "text", "problem"), CONFIGS, ids=[c[2] for c in CONFIGS])
def test_every_table_of_a_config_file_is_checked(
    tmp_path: Path, packing_gsd: Path, args: list[str], text: str, problem: str
) -> None:
    # a typo in a table the command does not read, or a [packing] that is not the --packing
    (tmp_path / "c.toml").write_text(text)
    extra = [] if args[0] == "theory" else ["--packing", str(packing_gsd), "-o", "out"]
    res = foamshear(*args, "-c", "c.toml", *extra, cwd=tmp_path)
    m = assert_bad_input(res, "--config")
    assert problem in m["what"], res
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml"], res


def test_a_packing_table_that_agrees_with_the_packing_file_is_taken(
    tmp_path: Path, packing_gsd: Path
) -> None:
    from foamshear.model.packing import Packing

    attrs = Packing.load(packing_gsd).attrs
    (tmp_path / "c.toml").write_text(f"[packing]\nphi = {attrs['phi']!r}\nseed = {attrs['seed']}\n")
    res = foamshear("run", "oscillatory", "-c", "c.toml", "--packing", packing_gsd, "--omega",
                    "1e300", "-o", "out", cwd=tmp_path)  # fmt: skip
    assert_bad_input(res, "--omega")  # past the config file, refused for its own reason


def test_version_and_a_misspelt_option(tmp_path: Path) -> None:
    from foamshear._version import __version__

    res = foamshear("--version", cwd=tmp_path)
    assert res.returncode == 0 and res.stdout.strip() == f"foamshear {__version__}", res
    res = foamshear("run", "oscillatory", "--omeg", "1", cwd=tmp_path)
    m = assert_bad_input(res, "--omeg")
    assert "did you mean --omega?" in m["what"], res
    assert "--packing" in m["allowed"] and "--cycles" in m["allowed"], res  # every option
    assert list(tmp_path.iterdir()) == [], res


def test_an_interrupted_quasistatic_run_says_where_it_resumes(
    tmp_path: Path, packing_gsd: Path
) -> None:
    from tests.cli._cli import interrupt, start, wait_for

    args = ["run", "quasistatic", "--packing", packing_gsd, "--strain-step", "0.001",
            "--max-strain", "0.7", "-o", "qs"]  # fmt: skip
    proc = start(*args, cwd=tmp_path)
    ckpt = tmp_path / "qs" / "checkpoint.npz"
    wait_for(ckpt.is_file, proc, timeout=120)  # written every 500 steps
    res = interrupt(proc)
    assert res.returncode == 130 and "Traceback" not in res.output, res
    res = foamshear(*args, cwd=tmp_path)
    assert res.returncode == 0, res
    at = re.search(r"resuming from the checkpoint at step ([\d,]+) of 700", res.stderr)
    assert at is not None and 500 <= int(at[1].replace(",", "")) < 700, res
    assert not ckpt.exists()


def test_a_misspelt_command_is_one_line_with_the_commands(tmp_path: Path) -> None:
    res = foamshear("run", "oscilatory", cwd=tmp_path)
    m = assert_bad_input(res, "foamshear run")
    assert m["what"] == "no such command 'oscilatory' (did you mean 'oscillatory'?)", res
    assert m["allowed"] == "oscillatory, quasistatic, steady", res
    res = foamshear("zzz", cwd=tmp_path)
    assert "no such command 'zzz'" == assert_bad_input(res, "foamshear")["what"], res
