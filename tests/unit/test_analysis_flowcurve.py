"""FlowCurve (γ̇_c by the 10 % rule, stationarity, Herschel–Bulkley) and Moduli (G', G'')."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from foamshear.analysis import FlowCurve, Moduli, block_average, herschel_bulkley
from foamshear.theory import KelvinVoigt

# Herschel–Bulkley curve Σ = Σ_y + K γ̇^n.  Against its high-rate asymptote K γ̇^n the relative
# deviation is Σ_y/(K γ̇^n), which exceeds 10 % below γ̇_10 = (10 Σ_y/K)^{1/n} = 1e-2.  The rates
# are 10^{(k + 1/2)/4}, so γ̇_10 sits at the geometric middle of two sampled rates: walking down,
# the first point beyond 10 % is 10^{-2.125} and the one before 10^{-1.875}; their geometric mean,
# the known answer, is γ̇_10 = 1e-2.
SY, K, N = 1e-3, 0.1, 0.5
RATES = 10.0 ** ((np.arange(-24, 8) + 0.5) / 4)
GAMMA_DOT_10 = (10 * SY / K) ** (1 / N)


def test_flow_curve_recovers_the_known_crossover_of_a_herschel_bulkley_curve() -> None:
    assert GAMMA_DOT_10 == pytest.approx(1e-2)
    fc = FlowCurve(n_high=4).compute_arrays(RATES, herschel_bulkley(RATES, SY, K, N))
    assert fc.gamma_dot_c_status == "ok"
    assert fc.gamma_dot_c == pytest.approx(GAMMA_DOT_10, rel=1e-9)
    lo, hi = fc.gamma_dot_c_bracket
    assert lo == pytest.approx(10**-2.125) and hi == pytest.approx(10**-1.875)
    assert fc.omega_c == pytest.approx(2 * math.pi * GAMMA_DOT_10)
    assert fc.power_law_alpha == pytest.approx(N, abs=0.01)
    # the Herschel–Bulkley fit gets the parameters back, with a near-perfect goodness of fit
    assert fc.hb_yield_stress == pytest.approx(SY, rel=1e-4)
    assert fc.hb_K == pytest.approx(K, rel=1e-4)
    assert fc.hb_n == pytest.approx(N, rel=1e-4)
    assert fc.hb_rms_relative < 1e-6 and fc.hb_r2_log > 0.999999
    # the table shows how γ̇_c moves with the number of points in the power-law fit
    table = fc.n_high_table
    assert list(table["n_high"]) == list(range(2, RATES.size))
    row = table[table["n_high"] == 4].iloc[0]
    assert row["gamma_dot_c"] == pytest.approx(fc.gamma_dot_c)
    assert table["gamma_dot_c"].iloc[-1] != pytest.approx(fc.gamma_dot_c)  # it does move
    assert "n_high_table" in fc.to_dict()


def test_flow_curve_with_noise_and_errors() -> None:
    rng = np.random.default_rng(7)
    # the rule extrapolates the power law of the top 4 points over ~4 decades: even 0.2 % noise
    # moves the answer by about one sampled rate
    sig = herschel_bulkley(RATES, SY, K, N) * (1 + 0.002 * rng.standard_normal(RATES.size))
    fc = FlowCurve().compute_arrays(RATES, sig, 0.002 * sig)
    lo, hi = fc.gamma_dot_c_bracket
    assert lo <= GAMMA_DOT_10 * 10**0.25 and hi >= GAMMA_DOT_10 / 10**0.25  # within one point
    assert fc.hb_chi2_reduced == pytest.approx(1.0, abs=0.6)
    assert fc.hb_n == pytest.approx(N, abs=3 * fc.hb_errors[2] + 1e-3)


def test_no_crossover_and_top_point_deviation_are_reported() -> None:
    g = np.geomspace(1e-3, 1, 10)
    pure = FlowCurve().compute_arrays(g, 2.0 * g**0.7)
    assert math.isnan(pure.gamma_dot_c) and pure.gamma_dot_c_status == "no point deviates"
    s = 2.0 * g**0.7
    s[-1] *= 1.5
    bad = FlowCurve().compute_arrays(g, s)
    assert bad.gamma_dot_c_status == "the highest-rate point deviates"


def _steady_run(rate: float, stress: float, drift: float = 0.0, seed: int = 0) -> xr.Dataset:
    rng = np.random.default_rng(seed)
    t = np.linspace(0, max(3000.0, 5.0 / rate), 4000)
    transient = np.exp(-t / 50.0) * stress * 3
    series = stress + transient + 0.02 * stress * rng.standard_normal(t.size)
    series = series + drift * stress * (t / t[-1])
    return xr.Dataset(
        {"strain": ("time", rate * t), "shear_stress_wall": ("time", series)},
        coords={"time": t},
        attrs={"shear_rate": rate, "protocol": "steady"},
    )


def test_flow_curve_from_steady_runs_checks_stationarity() -> None:
    runs = [
        _steady_run(g, float(herschel_bulkley(g, SY, K, N)), seed=i)
        for i, g in enumerate(RATES[-12:])
    ]
    runs[3] = _steady_run(
        RATES[-12 + 3], float(herschel_bulkley(RATES[-9], SY, K, N)), drift=0.3, seed=99
    )
    fc = FlowCurve(transient_strain=1.0, transient_time=500.0).compute(runs)
    order = np.argsort(-RATES[-12:])
    expected = herschel_bulkley(RATES[-12:], SY, K, N)[order]
    flagged = ~fc.stationary
    assert np.count_nonzero(flagged) == 1
    assert fc.shear_rate[flagged][0] == pytest.approx(RATES[-9])
    assert fc.trend_t[flagged][0] > 10  # the drift is caught by the trend of the block means
    assert not fc.usable[flagged][0]
    ok = fc.stationary
    # means within 4 block errors of the true stress; block errors of the right size
    assert np.all(np.abs(fc.stress[ok] - expected[ok]) < 4 * fc.stress_err[ok])
    assert np.all(fc.stress_err[ok] < 0.01 * expected[ok])
    assert np.all(fc.n_samples > 0)
    with pytest.raises(ValueError, match="after the transient"):
        FlowCurve(transient_time=1e9).compute(runs[:1])


def test_block_average() -> None:
    rng = np.random.default_rng(0)
    x = 5.0 + rng.standard_normal(100_000)
    mean, err = block_average(x, 20)
    assert mean == pytest.approx(5.0, abs=4 * err)
    assert err == pytest.approx(1 / math.sqrt(100_000), rel=0.4)


# --------------------------------------------------------------------------- Moduli
def _kv_signal(G: float, eta: float, omega: float, gamma0: float, noise: float, seed: int,
               third: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    period = 2 * np.pi / omega
    t = (5 + np.arange(15 * 64) / 64) * period
    gamma = gamma0 * np.sin(omega * t)
    rate = gamma0 * omega * np.cos(omega * t)
    stress = G * gamma + eta * rate + 0.3  # plus a constant offset
    stress = stress + third * np.abs(G * gamma0 + 1j * eta * omega * gamma0) * np.sin(3 * omega * t)
    rng = np.random.default_rng(seed)
    return t, gamma, stress + noise * rng.standard_normal(t.size)


@pytest.mark.parametrize(
    ("G", "eta", "omega"), [(1.0, 0.5, 0.1), (0.02, 3.0, 0.01), (2.0, 0.0, 1.0)]
)
def test_moduli_recover_kelvin_voigt_storage_and_loss(G: float, eta: float, omega: float) -> None:
    gamma0 = 0.02
    scale = gamma0 * math.hypot(G, eta * omega)
    t, gamma, stress = _kv_signal(G, eta, omega, gamma0, noise=0.05 * scale, seed=1)
    mo = Moduli().compute_arrays(t, gamma, stress, omega)
    assert mo.G_storage[0] == pytest.approx(G, abs=4 * mo.G_storage_err[0] + 1e-12)
    assert mo.G_loss[0] == pytest.approx(eta * omega, abs=4 * mo.G_loss_err[0] + 1e-12)
    assert mo.G_storage_err[0] < 0.01 * math.hypot(G, eta * omega)
    assert mo.strain_amplitude[0] == pytest.approx(gamma0)
    assert mo.linear[0]
    assert np.all(mo.harmonic_ratio < 0.02)


def test_moduli_harmonic_content_detects_nonlinearity() -> None:
    t, gamma, stress = _kv_signal(1.0, 0.5, 0.2, 0.02, noise=0.0, seed=0, third=0.1)
    mo = Moduli().compute_arrays(t, gamma, stress, 0.2)
    assert mo.harmonic_ratio[0, 0] == pytest.approx(0.1, rel=1e-9)
    assert mo.harmonic_ratio[0, 1] == pytest.approx(0.0, abs=1e-12)
    assert not mo.linear[0]
    assert mo.G_storage[0] == pytest.approx(1.0, rel=1e-9)


def test_moduli_of_theory_runs_at_low_frequency() -> None:
    """Wall stress of the exact KV solution: G' → G and G'' → ηω when inertia is negligible."""
    kv = KelvinVoigt(G=1e-3, eta=0.5, rho=1.0, Ly=10.0, A=0.8)
    omegas = np.array([1e-4, 3e-4, 1e-3])  # ≪ ω^s_nl = 3.2e-3, ω^l_nl = 5e-3
    runs = [kv.as_run(w, n_bins=4, cycles=4, n_phase=32) for w in omegas[::-1]]
    mo = Moduli().compute(runs)
    np.testing.assert_allclose(mo.omega, omegas)
    np.testing.assert_allclose(mo.G_storage, 1e-3, rtol=0.05)
    np.testing.assert_allclose(mo.G_loss, 0.5 * omegas, rtol=0.05)
    np.testing.assert_allclose(mo.tan_delta, 0.5 * omegas / 1e-3, rtol=0.1)
    assert np.all(mo.n_periods == 4)
    assert set(mo.to_dict()) >= {"G_storage", "G_loss", "harmonic_ratio"}
