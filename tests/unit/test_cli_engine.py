"""The engine's command line: packs, runs, TOML files, one-line errors without tracebacks."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from foamshear.cli import app
from foamshear.cli._common import LogFile, Quiet, command, new_app
from foamshear.engine.engine import SimulationError
from foamshear.engine.simulation import Run
from foamshear.model.packing import Packing
from foamshear.model.params import ConfigError, load_toml

runner = CliRunner()


def test_pack_and_run_from_flags(tmp_path):
    pk = tmp_path / "p.gsd"
    res = runner.invoke(app, ["pack", "--n-total", "120", "--seed", "3", "-o", str(pk)])
    assert res.exit_code == 0, res.output
    packing = Packing.load(pk)
    assert packing.n_total == 120
    out = tmp_path / "run"
    args = ["run", "oscillatory", "--packing", str(pk), "--omega", "0.3", "--cycles", "1",
            "--transient-cycles", "0", "-o", str(out)]  # fmt: skip
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "total phase shift" in res.output
    run = Run.load(out)
    assert run.parameters["omega"] == 0.3
    summary = json.loads((out / "summary.json").read_text())
    assert np.isfinite(summary["total_phase"])
    assert not (out / "checkpoint.npz").exists()  # removed once run.nc is complete


def test_run_from_toml(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text(
        "[packing]\nn_total = 120\nseed = 4\n\n"
        "[steady]\nshear_rate = 0.01\nstrain = 0.5\nmin_time = 20.0\nn_samples = 10\n"
    )
    out = tmp_path / "flow"
    res = runner.invoke(app, ["run", "steady", "--config", str(cfg), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert Run.load(out).parameters["shear_rate"] == 0.01


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["pack", "--phi", "1.5", "-o", "x.gsd"], "phi"),
        (["pack", "--n-total", "10", "-o", "x.gsd"], "--n-total"),
        (["run", "oscillatory", "--packing", "missing.gsd"], "does not exist"),
        (["run", "oscillatory", "--omega", "-1"], "omega"),
        (["run", "steady", "--shear-rate", "0"], "--shear-rate"),
    ],
)
def test_bad_input_is_one_line_without_traceback(tmp_path, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, args)
    assert res.exit_code == 2
    assert needle in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "x.gsd").exists()


def test_toml_errors_name_the_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[oscillatory]\nomega = 0.1\nbogus = 3\n")
    with pytest.raises(ConfigError, match=r"oscillatory\.bogus"):
        load_toml(bad)
    bad.write_text("[nonsense]\n")
    with pytest.raises(ConfigError, match="unknown table"):
        load_toml(bad)
    bad.write_text("[packing\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_toml(bad)


def test_a_config_key_outside_every_table_is_named_as_such(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "c.toml").write_text("omega = 0.1\n")
    res = runner.invoke(app, ["run", "oscillatory", "--config", "c.toml", "-o", "x"])
    assert res.exit_code == 2
    assert "'c.toml' sets omega outside a table (put it in one, e.g. [oscillatory])" in res.output
    assert not (tmp_path / "x").exists()


def test_trajectory_is_written(tmp_path, small_packing):
    import gsd.hoomd

    from foamshear.engine.simulation import simulate_oscillatory

    path = tmp_path / "traj.gsd"
    simulate_oscillatory(small_packing, omega=0.3, cycles=2, transient_cycles=1, n_phase=8,
                         trajectory=path, trajectory_every=4)  # fmt: skip
    with gsd.hoomd.open(path, "r") as f:
        assert len(f) == 4  # 16 measured samples, every 4th
        assert f[0].particles.N == small_packing.n_total


def test_a_run_that_blows_up_is_one_line_and_status_1() -> None:
    app = new_app(help="test", no_args_is_help=False)

    @app.command()
    @command
    def boom(quiet: Quiet = False, log_file: LogFile = None) -> None:
        raise SimulationError("the run blew up at t=1")

    @app.command()
    @command
    def other(quiet: Quiet = False, log_file: LogFile = None) -> None:
        raise RuntimeError("a bug")

    res = runner.invoke(app, ["boom"])
    assert res.exit_code == 1 and res.output.strip() == "error: run: the run blew up at t=1"
    res = runner.invoke(app, ["other"])  # anything else is not dressed up as a failed run
    assert isinstance(res.exception, RuntimeError) and "error: run" not in res.output


def test_a_phase_whose_error_exceeds_a_quarter_period_is_marked_not_determined() -> None:
    from pathlib import Path

    from foamshear.cli.engine import _oscillatory_line

    row = {"total_phase": 8.34, "delta_bottom": 9.4, "t1_events": 0}
    sharp = _oscillatory_line(Path("r"), {**row, "total_phase_err": 0.02})
    vague = _oscillatory_line(Path("r"), {**row, "total_phase_err": 206.5})
    assert "not determined" not in sharp and "Δ = 8.34000 ± 0.02000 rad" in sharp
    assert "not determined: its error exceeds π/2" in vague and vague.endswith("T1 events 0")
