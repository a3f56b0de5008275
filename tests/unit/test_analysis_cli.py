"""``foamshear analyze RUN_DIR...`` on theory-made oscillatory runs and synthetic steady runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from foamshear.analysis import herschel_bulkley
from foamshear.theory import KelvinVoigt

runner = CliRunner()
KV = KelvinVoigt(G=0.005 * 4 / 1600, eta=2.0, rho=1.0, Ly=40.0, A=0.8)  # β = 0.005


def _write_runs(root: Path, n_osc: int, n_steady: int) -> list[Path]:
    dirs = []
    omegas = np.geomspace(KV.omega_p / 30, 0.3 * KV.omega_nl_liquid, n_osc)
    for i, w in enumerate(omegas):
        d = root / f"osc_{i:02d}"
        d.mkdir(parents=True)
        KV.as_run(w, n_bins=10, cycles=3, n_phase=32).to_netcdf(d / "run.nc", engine="h5netcdf")
        dirs.append(d)
    rng = np.random.default_rng(0)
    for i, g in enumerate(10.0 ** ((np.arange(-24, 8, 2)[:n_steady] + 0.5) / 4)):
        t = np.linspace(0, max(300.0, 1 / g), 400)
        s = herschel_bulkley(g, 1e-3, 0.1, 0.5) * (1 + 0.002 * rng.standard_normal(t.size))
        ds = xr.Dataset(
            {"strain": ("time", g * t), "shear_stress_wall": ("time", s)},
            coords={"time": t},
            attrs={"shear_rate": g, "protocol": "steady"},
        )
        d = root / f"steady_{i:02d}"
        d.mkdir(parents=True)
        ds.to_netcdf(d / "run.nc", engine="h5netcdf")
        dirs.append(d)
    return dirs


def test_analyze_writes_summary_tables_and_finds_omega_p(tmp_path: Path) -> None:
    from foamshear.cli import app

    dirs = _write_runs(tmp_path / "runs", n_osc=10, n_steady=16)
    out = tmp_path / "out"
    result = runner.invoke(app, ["analyze", *map(str, dirs), "--out", str(out), "--no-figures"])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["runs"]) == 26
    pc = summary["phase_crossover"]
    # Δ here is between the bin centres nearest the walls, so it is not exactly KV's δ(0)
    assert pc["omega_p"] == pytest.approx(KV.omega_p, rel=0.05)
    assert pc["n"] == pytest.approx(3.0, abs=0.15)
    assert "omega_d" in summary["profile_shape"]
    fc = summary["flow_curve"]
    assert fc["gamma_dot_c_status"] == "ok"
    assert (out / "oscillatory.nc").exists() and (out / "flow_curve.nc").exists()
    with xr.open_dataset(out / "osc_03_analysis.nc", engine="h5netcdf") as per_run:
        assert {"delta", "delta_err", "profile", "profile_err"} <= set(per_run.data_vars)
    assert f"phase_crossover: omega_p = {pc['omega_p']:.4g} ± {pc['omega_p_err']:.4g}" in (
        result.output
    )


def test_the_result_line_says_which_fits_are_not_determined() -> None:
    """An error as large as the value, or too few points on a side of ω_p: no number alone."""
    from foamshear.cli.analyze import _summary_items

    wild = {"omega_p": 0.028022336892, "omega_p_err": 22804607.9, "n": 1.0011847898,
            "n_err": 677368.35, "n_dropped": 0, "bracketed": True}  # fmt: skip
    assert _summary_items("phase_crossover", wild) == [
        "omega_p not determined (0.02802 ± 2.28e+07)", "n not determined (1.001 ± 6.774e+05)",
        "n_dropped = 0",
    ]  # fmt: skip
    edge = {**wild, "omega_p_err": 0.001, "n_err": 0.1, "bracketed": False}
    assert _summary_items("phase_crossover", edge)[0] == (
        "omega_p not determined (fewer than two points on a side of it)"
    )
    good = {**edge, "bracketed": True}
    assert _summary_items("phase_crossover", good)[:2] == ["omega_p = 0.02802 ± 0.001",
                                                           "n = 1.001 ± 0.1"]  # fmt: skip
    shape = {"omega_nl": 0.05, "omega_nl_status": "ok", "omega_d": None,
             "omega_d_status": "not reached"}  # fmt: skip
    assert _summary_items("profile_shape", shape) == ["omega_nl = 0.05", "omega_d not reached"]


def test_analyze_with_figures_and_too_few_points(tmp_path: Path) -> None:
    from foamshear.cli import app

    dirs = _write_runs(tmp_path / "runs", n_osc=3, n_steady=0)
    result = runner.invoke(app, ["analyze", *map(str, dirs)])
    assert result.exit_code == 0, result.output
    out = tmp_path / "runs" / "analysis"  # default: next to the runs
    summary = json.loads((out / "summary.json").read_text())
    assert "error" in summary["phase_crossover"]  # 3 frequencies cannot define ω_p: said so
    for name in ("velocity_profiles", "local_phase", "total_phase", "profile_shape", "moduli"):
        assert (out / f"{name}.png").exists() and (out / f"{name}.pdf").exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--quantity", "uy"], "--quantity: 'uy' is not known"),
        (["--tau", "0"], "--tolerance: 0 is out of range"),
        (["--form", "curvy"], "--form: 'curvy' is not known"),
    ],
)
def test_analyze_bad_options_and_missing_runs(
    tmp_path: Path, extra: list[str], message: str
) -> None:
    from foamshear.cli import app

    dirs = _write_runs(tmp_path / "runs", n_osc=1, n_steady=0)
    result = runner.invoke(app, ["analyze", str(dirs[0]), *extra])
    assert result.exit_code == 2 and message in result.output
    assert "Traceback" not in result.output
    missing = runner.invoke(app, ["analyze", str(tmp_path / "nothing")])
    assert missing.exit_code == 2 and "has no run.nc" in missing.output
    assert len(missing.output.strip().splitlines()) == 1
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "run.nc").write_text("not netcdf")
    bad = runner.invoke(app, ["analyze", str(tmp_path / "bad")])
    assert bad.exit_code == 2 and "not a readable run" in bad.output


def test_overwrite_leaves_no_file_of_the_earlier_analysis(tmp_path: Path) -> None:
    """Three runs analysed, then two with --overwrite: only the second analysis's files stay
    (and a file of the user's)."""
    from foamshear.cli import app

    dirs = _write_runs(tmp_path / "runs", n_osc=3, n_steady=0)
    out = tmp_path / "out"
    assert runner.invoke(app, ["analyze", *map(str, dirs), "--out", str(out)]).exit_code == 0
    first = {p.name for p in out.iterdir()}
    assert {"osc_02_analysis.nc", "total_phase.png", "profile_shape.png"} <= first
    (out / "notes.txt").write_text("mine")
    res = runner.invoke(app, ["analyze", *map(str, dirs[:2]), "--out", str(out), "--overwrite"])
    assert res.exit_code == 0, res.output
    written = {Path(line.split("wrote ", 1)[1]).name for line in res.output.splitlines()
               if line.startswith("wrote ")}  # fmt: skip
    assert {p.name for p in out.iterdir()} == written | {"command.json", "summary.json",
                                                         "notes.txt"}  # fmt: skip
    assert "osc_02_analysis.nc" not in written


def test_the_scans_across_omega_say_why_they_cannot_be_made() -> None:
    from foamshear.cli.analyze import _across_frequencies, _without_profile

    assert _across_frequencies([0.03]) == "they need oscillatory runs at two frequencies or more"
    assert _across_frequencies([0.03, 0.1, 0.03]) == (
        "two runs at omega = 0.03: give each frequency once"
    )
    assert _across_frequencies([0.03, 0.1]) is None
    assert _without_profile(1, 3) == "1 of 3 runs has no velocity profile"
    assert _without_profile(2, 3) == "2 of 3 runs have no velocity profile"
