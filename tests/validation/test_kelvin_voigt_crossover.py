"""PhaseCrossover on Δ(ω) of the exact Kelvin–Voigt solution: ω_p = βω^l_nl and n = 3."""

from __future__ import annotations

import numpy as np
import pytest

from foamshear.analysis import PhaseCrossover
from foamshear.theory import KelvinVoigt


def _kv_delta(beta: float, n: int = 25) -> tuple[KelvinVoigt, np.ndarray, np.ndarray]:
    """Δ(ω) over ω_p/100 … 100 ω_p, capped at 0.3 ω^l_nl (beyond, Δ turns to the √ω regime)."""
    kv = KelvinVoigt(G=beta, eta=1.0, rho=1.0, Ly=1.0)
    wl = kv.omega_nl_liquid
    omega = np.geomspace(kv.omega_p / 100, min(100 * kv.omega_p, 0.3 * wl), n)
    return kv, omega, kv.total_phase(omega)


@pytest.mark.parametrize("beta", [5e-4, 5e-3, 5e-2])
@pytest.mark.parametrize("m", [None, 1.0])
def test_phase_crossover_recovers_omega_p_and_n_from_kelvin_voigt(
    beta: float, m: float | None
) -> None:
    kv, omega, delta = _kv_delta(beta)
    pc = PhaseCrossover(m=m).compute(omega, delta)
    assert pc.omega_p == pytest.approx(kv.omega_p, rel=0.05)
    assert pc.n == pytest.approx(3.0, abs=0.1)
    assert pc.m == pytest.approx(1.0, abs=0.1)
    assert pc.bracketed and pc.n_dropped == 0
    assert pc.omega_sign_changes.size == 0
    assert pc.method == "smooth broken power law"


@pytest.mark.parametrize("beta", [5e-4, 5e-3])
def test_two_range_override_on_the_asymptotic_regimes(beta: float) -> None:
    """The paper's method: lines through ω ≤ ω_p/10 and 10 ω_p ≤ ω ≤ 0.1 ω^l_nl meet at ω_p."""
    kv = KelvinVoigt(G=beta, eta=1.0)
    omega = np.geomspace(kv.omega_p / 100, 0.1 * kv.omega_nl_liquid, 30)
    delta = kv.total_phase(omega)
    pc = PhaseCrossover(
        m=1.0, low_range=(omega[0], kv.omega_p / 10), high_range=(10 * kv.omega_p, omega[-1])
    ).compute(omega, delta)
    assert pc.method == "two ranges"
    assert pc.omega_p == pytest.approx(kv.omega_p, rel=0.05)
    assert pc.n == pytest.approx(3.0, abs=0.05)


def test_sharp_broken_power_law_is_biased_by_the_smooth_crossover() -> None:
    """The literal sharp fit puts secants through a smooth crossover: ω_p off by 5–30 %."""
    kv, omega, delta = _kv_delta(5e-3)
    sharp = PhaseCrossover(form="sharp").compute(omega, delta)
    sharp_m1 = PhaseCrossover(form="sharp", m=1.0).compute(omega, delta)
    assert sharp.method == "broken power law" and sharp.kappa == 0.0
    for pc in (sharp, sharp_m1):
        assert 0.7 < pc.omega_p / kv.omega_p < 1.35
        assert 2.6 < pc.n < 3.05
    assert abs(sharp_m1.omega_p / kv.omega_p - 1) > 0.05  # the bias is real, and reported


def test_noisy_kelvin_voigt_phase_with_errors_and_bootstrap() -> None:
    kv, omega, delta = _kv_delta(5e-3, n=20)
    rng = np.random.default_rng(11)
    err = 0.05 * delta
    noisy = delta + err * rng.standard_normal(delta.size)
    cov = PhaseCrossover(m=1.0).compute(omega, noisy, err)
    assert abs(cov.omega_p - kv.omega_p) < 3 * cov.omega_p_err + 0.05 * kv.omega_p
    assert cov.n == pytest.approx(3.0, abs=3 * cov.n_err + 0.1)
    assert 0 < cov.omega_p_err < 0.3 * cov.omega_p
    boot = PhaseCrossover(m=1.0, uncertainty="bootstrap", n_bootstrap=40, seed=3).compute(
        omega, noisy, err
    )
    assert boot.omega_p == pytest.approx(cov.omega_p)
    assert 0.2 < boot.omega_p_err / cov.omega_p_err < 5


def test_negative_delta_is_kept_counted_and_not_fitted() -> None:
    """Noise turns the tiny low-ω Δ negative: those points are dropped from the log fit and the
    sign changes are reported; the fit still finds ω_p."""
    kv, omega, delta = _kv_delta(5e-3, n=30)
    signed = delta.copy()
    signed[:3] = -np.abs(delta[:3])  # negative at the three lowest frequencies
    signed[5] = -delta[5]
    pc = PhaseCrossover(m=1.0).compute(omega, signed)
    assert pc.n_dropped == 4 and pc.n_used == 26
    assert pc.omega_sign_changes.size == 3  # - → +, + → -, - → +
    assert omega[2] < pc.omega_sign_changes[0] < omega[3]
    assert pc.omega_p == pytest.approx(kv.omega_p, rel=0.05)
    d = pc.to_dict()
    assert d["n_dropped"] == 4 and len(d["omega_sign_changes"]) == 3
