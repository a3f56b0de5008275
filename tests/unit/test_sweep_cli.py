"""``foamshear sweep run|status``: records, gathered NetCDF, failures reported, one-line errors."""

from __future__ import annotations

import xarray as xr
from typer.testing import CliRunner

from foamshear.cli import app

SPEC = """
name = "tiny"
n_total = 80
[oscillatory]
cycles = 1
transient_cycles = 0
n_phase = 16
[[grid]]
omega = [0.2, 0.4]
[[grid]]
omega = 0.3
dt = 5.0       # far above the stability limit: this point fails
"""

runner = CliRunner()


def test_sweep_run_and_status(tmp_path) -> None:
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    store = tmp_path / "store"
    res = runner.invoke(app, ["sweep", "status", "--store", str(store), str(spec)])
    assert res.exit_code == 0 and "3 points: 0 complete, 0 failed, 0 corrupt, 3 missing" in (
        res.output
    )  # before the first run: nothing done yet, and no store made by asking
    assert not store.exists()
    res = runner.invoke(
        app, ["sweep", "run", str(spec), "--store", str(store), "--executor", "local"]
    )
    assert res.exit_code == 1, res.output  # a failed point makes the command fail ...
    assert "2 computed, 0 already complete, 1 failed" in res.output
    assert "dt=5 is unstable" in res.output  # ... and it is reported with its error
    with xr.open_dataset(store / "sweep.nc", engine="h5netcdf") as ds:
        assert int((ds["oscillatory_status"] == "complete").sum()) == 2
    res = runner.invoke(app, ["sweep", "status", "--store", str(store), str(spec)])
    assert res.exit_code == 1
    assert "3 points: 2 complete, 1 failed, 0 corrupt, 0 missing" in res.output
    res = runner.invoke(
        app,
        [
            "sweep",
            "run",
            str(spec),
            "--store",
            str(store),
            "--executor",
            "local",
            "--no-retry-failed",
        ],
    )
    assert res.exit_code == 1 and "0 computed, 2 already complete, 0 failed" in res.output
    assert "not complete" in res.output and "dt=5 is unstable" in res.output


def test_sweep_cli_errors_are_one_line(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("omega = -1\n[oscillatory]\n")
    res = runner.invoke(app, ["sweep", "run", str(bad), "--store", str(tmp_path / "s")])
    assert res.exit_code == 2 and "oscillatory.omega = -1" in res.output
    res = runner.invoke(app, ["sweep", "run", str(bad), "--workers", "0"])
    assert res.exit_code == 2 and "--workers: 0 is out of range" in res.output
    res = runner.invoke(app, ["sweep", "status", "--store", str(tmp_path / "nope")])
    assert res.exit_code == 2 and "not a foamshear store" in res.output


def test_sweep_run_counts_every_kind_by_its_name(tmp_path) -> None:
    """A sweep of oscillatory runs and linear scans is announced as such, not as "steady"."""
    spec = tmp_path / "mixed.toml"
    spec.write_text(
        'name = "mixed"\nn_total = 80\n[oscillatory]\nomega = 0.4\ncycles = 1\n'
        "transient_cycles = 0\nn_phase = 16\n"
        '[[grid]]\nprotocol = "oscillatory"\n'
        '[[grid]]\nprotocol = "linear_response"\n[grid.linear_response]\nomega = [0.1, 1.0]\n'
    )
    res = runner.invoke(
        app, ["sweep", "run", str(spec), "--store", str(tmp_path / "s"), "--executor", "local"]
    )
    assert res.exit_code == 0, res.output
    assert "2 points (1 linear_response, 1 oscillatory)" in res.output
    assert "steady" not in res.output


def test_sweep_run_keeps_another_sweeps_table(tmp_path) -> None:
    """-o naming the gathered table of another sweep or store is refused unless --overwrite."""
    spec_a, spec_b = tmp_path / "a.toml", tmp_path / "b.toml"
    body = "n_total = 80\n[oscillatory]\nomega = 0.4\ncycles = 1\ntransient_cycles = 0\n"
    spec_a.write_text('name = "a"\n' + body + "n_phase = 16\n")
    spec_b.write_text('name = "b"\n' + body + "n_phase = 32\n")

    def sweep(spec, store, *extra):
        args = ["sweep", "run", str(spec), "--store", str(tmp_path / store), "--executor", "local"]
        return runner.invoke(app, [*args, *extra])

    assert sweep(spec_a, "sa").exit_code == 0
    table = tmp_path / "sa" / "sweep.nc"
    before = table.read_bytes()
    res = sweep(spec_b, "sb", "-o", str(table))  # another store's table
    assert res.exit_code == 2 and "is the table of another store" in res.output
    res = sweep(spec_b, "sa")  # the same store, another sweep, the default table
    assert res.exit_code == 2 and "is the table of another sweep ('a')" in res.output
    assert table.read_bytes() == before
    assert sweep(spec_a, "sa").exit_code == 0  # its own table is rewritten
    res = sweep(spec_b, "sa", "--overwrite")
    assert res.exit_code == 0 and "which is the table of another sweep ('a') (--overwrite)" in (
        res.output
    )
    with xr.open_dataset(table, engine="h5netcdf") as ds:
        assert ds.attrs["sweep"] == "b"
    # two unnamed sweeps (both "sweep") of one store: told apart by their specification files
    spec_c, spec_d = tmp_path / "c.toml", tmp_path / "d.toml"
    spec_c.write_text(body + "n_phase = 16\n")
    spec_d.write_text(body + "n_phase = 32\n")
    assert sweep(spec_c, "sc").exit_code == 0
    own = tmp_path / "sc" / "sweep.nc"
    before = own.read_bytes()
    res = sweep(spec_d, "sc")
    assert res.exit_code == 2 and "is the table of another specification" in res.output
    assert str(spec_c) in res.output and own.read_bytes() == before
    assert sweep(spec_c, "sc").exit_code == 0  # its own table, again


def test_the_interrupt_line_and_the_resume_name_the_started_runs_checkpoints(tmp_path) -> None:
    """A sweep stopped in its first run has nothing complete but a checkpoint: both say so."""
    from foamshear.cli._common import session
    from foamshear.cli.sweep import interrupted_sweep
    from foamshear.workflow.store import Store
    from foamshear.workflow.sweep import expand, load_spec

    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    points = expand(load_spec(spec))
    store = Store(tmp_path / "store")
    (store.root / "checkpoints").mkdir(exist_ok=True)
    (store.root / "checkpoints" / f"{points[0].key}.npz").write_bytes(b"")
    s = session()
    interrupted_sweep(s, store.root, points)
    assert s.where() == (
        f"interrupted at run 0 of {len(points)}; the complete runs are kept in {store.root}, and "
        "1 started run in its checkpoint; run the same command again to resume"
    )
