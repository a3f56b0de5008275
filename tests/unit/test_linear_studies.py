"""Amplitude sweep, summary, plots and the ``foamshear linear`` command (fast, small packings)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from typer.testing import CliRunner

from foamshear.cli import app
from foamshear.linear import (
    NONLINEAR,
    amplitude_sweep,
    compare_time_domain,
    fit_continuum,
    linear_response_summary,
)
from foamshear.linear.figures import (
    make_linear_figures,
    plot_agreement,
    plot_delta_comparison,
    plot_linear_moduli,
    plot_linear_profiles,
    plot_linear_total_phase,
    plot_profile_comparison,
)
from foamshear.linear.response import LinearResponse, linear_response


@pytest.fixture(scope="module")
def packing(packing_factory):
    return packing_factory(n_total=160, phi=0.86, seed=1)


@pytest.fixture(scope="module")
def sweep(packing):
    return amplitude_sweep(
        packing, 0.5, [1e-4, 0.03, 0.3], cycles=2, transient_cycles=2, n_phase=32
    )


def test_amplitude_sweep_table_and_onsets(sweep):
    t = sweep.table
    assert list(t["amplitude"]) == [1e-4, 0.03, 0.3]
    assert {"t1_events", "ratio3", "ratio5", "delta_diff_max", "contacts_lost_max"} <= set(t)
    # the smallest amplitude is linear: tiny harmonics, phases on the linear response
    assert max(t["ratio3"].iloc[0], t["ratio5"].iloc[0]) < 0.01
    assert t["delta_diff_max"].iloc[0] < 0.02
    assert t["t1_events"].iloc[0] == 0
    # deviations grow with amplitude
    assert t["G_rel_diff"].iloc[-1] > t["G_rel_diff"].iloc[0]
    names = {
        "contacts_any",
        "contacts",
        "t1",
        "harmonics",
        "phase",
        "modulus",
        "dissipation",
        "stress_drops",
        "rearranged",
    }
    assert set(sweep.onsets["criterion"]) == names
    for name in names:
        value = sweep.onset(name)
        assert np.isnan(value) or 1e-4 <= value <= 0.3
    with pytest.raises(ValueError, match="criterion"):
        sweep.onset("yield")
    axes = sweep.plot()
    assert axes.shape == (2, 2)
    plt.close("all")


def test_amplitude_sweep_energy_plasticity_columns(sweep):
    """At A = 10⁻⁴σ the run is linear: the energy it dissipates per cycle is π G″_lr γ₀² (the
    engine's accumulator and ∮Σ dγ of the samples alike, to 1 %), nothing rearranges, no stress
    drops; at 0.3σ (γ₀ = 1.8 %) it is not."""
    t = sweep.table
    assert set(NONLINEAR) <= set(t)
    small, large = t.iloc[0], t.iloc[-1]
    assert small["gamma0"] == pytest.approx(1e-4 / sweep.points[0].series.attrs["Ly"])
    assert small["W_ratio"] == pytest.approx(1.0, abs=0.01)
    assert small["D_ratio"] == pytest.approx(1.0, abs=0.01)
    # the engine's energy balance over whole cycles: W_wall = D + ΔE_el + ΔE_kin
    assert small["energy_balance"] < 1e-3 and large["energy_balance"] < 1e-3
    assert small["W_quadrature"] < 1e-3
    assert small["stress_drops"] == 0
    assert small["d2min_max"] < 1e-6
    assert small["rearranged_per_cycle"] == 0
    assert small["contacts_irreversible_fraction"] == 0
    assert abs(large["W_ratio"] - 1.0) > 0.05
    assert large["d2min_max"] > 1e3 * small["d2min_max"]
    assert large["contacts_changed_fraction"] > small["contacts_changed_fraction"]
    # the series of each point: the loop of the measured cycles and the per-cycle energies
    s0 = sweep.points[0].series
    assert s0.sizes["time"] == 2 * 32 and s0.sizes["cycle"] == 2 and s0.sizes["period"] == 2
    assert s0.sizes["log_row"] == (2 + 2) * 32 + 1
    np.testing.assert_allclose(s0["W_cycle"].mean(), small["W_cycle"])


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"omega": -1.0, "amplitudes": [0.1]}, "omega"),
        ({"omega": 0.1, "amplitudes": []}, "amplitudes"),
        ({"omega": 0.1, "amplitudes": [0.1], "phase_tolerance": 0.0}, "phase_tolerance"),
        ({"omega": 0.1, "amplitudes": [0.1], "n_phase": 8}, "n_phase"),
        ({"omega": 0.1, "amplitudes": [0.1], "cycles": 1}, "cycles"),
        ({"omega": 0.1, "amplitudes": [0.1], "drop_threshold": -1.0}, "drop_threshold"),
    ],
)
def test_amplitude_sweep_bad_input(packing, kwargs, name):
    with pytest.raises(ValueError, match=name):
        amplitude_sweep(packing, **kwargs)


def test_plots_of_a_response_and_a_comparison(packing, tmp_path):
    lr = linear_response(packing, np.geomspace(1e-3, 1, 15), particles=False)
    fits = [fit_continuum(lr, "kelvin-voigt")]
    for ax in (plot_linear_total_phase(lr), plot_linear_moduli(lr, fits=fits)):
        assert ax.get_xscale() == "log" and ax.get_yscale() == "symlog"
    ax = plot_linear_profiles(lr, omegas=[0.01, 0.3])
    assert len(ax.get_legend().get_texts()) == 2
    comp = compare_time_domain(
        packing, [0.3, 0.6], amplitudes=[0.01], cycles=1, transient_cycles=1, n_phase=16
    )
    assert plot_delta_comparison(comp, response=lr).get_yscale() == "symlog"
    assert plot_profile_comparison(comp, 0.3).get_title().startswith("ω")
    from foamshear.linear import agreement_table

    assert plot_agreement(agreement_table(comp)).get_xscale() == "log"
    paths = make_linear_figures(lr, tmp_path, fits=fits)
    assert len(paths) == 6 and all(p.is_file() for p in paths)
    plt.close("all")


def test_summary_dataset(packing):
    ds = linear_response_summary(packing, np.geomspace(1e-4, 1, 20), models=("kelvin-voigt",))
    assert list(ds["model"].values) == ["kelvin-voigt"]
    assert ds["G"].values[0] > 0 and "omega_p" in ds.attrs and "omega_d_status" in ds.attrs
    assert "Delta_sign_changes" in ds
    bare = linear_response_summary(packing, np.geomspace(1e-3, 1, 8), models=())
    assert "model" not in bare.dims
    assert isinstance(LinearResponse(ds).Delta, np.ndarray)


def test_cli_writes_netcdf_and_figures(packing, tmp_path):
    gsd = packing.save(tmp_path / "p.gsd")
    out = tmp_path / "out"
    runner = CliRunner()
    res = runner.invoke(
        app,
        ["linear", "--packing", str(gsd), "--omega-min", "1e-3", "--omega-max", "1",
         "--n-omega", "8", "--no-fit", "-o", str(out)],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert (out / "linear_response.nc").is_file()
    assert (out / "linear_Delta.png").is_file() and (out / "linear_moduli.pdf").is_file()
    back = LinearResponse.load(out / "linear_response.nc")
    assert back.omega.size == 8
    plt.close("all")


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--omega-min", "0"], "omega-min"),
        (["--omega-min", "1", "--omega-max", "0.5"], "omega-max"),
        (["--n-omega", "1"], "n-omega"),
        (["--damping-law", "viscous"], "damping-law"),
        (["--damping", "-2"], "damping"),
    ],
)
def test_cli_bad_input_is_one_line(packing, tmp_path, args, text):
    gsd = packing.save(tmp_path / "p.gsd")
    res = CliRunner().invoke(app, ["linear", "--packing", str(gsd), *args, "-o", str(tmp_path)])
    assert res.exit_code == 2
    assert text in res.output
    assert "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1


def test_cli_missing_packing(tmp_path):
    res = CliRunner().invoke(app, ["linear", "--packing", str(tmp_path / "none.gsd")])
    assert res.exit_code == 2 and "does not exist" in res.output
    assert "Traceback" not in res.output
