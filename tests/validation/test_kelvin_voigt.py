"""Kelvin–Voigt and complex-modulus solutions against the PDE and the paper's analytic limits."""

from __future__ import annotations

import numpy as np
import pytest

from foamshear.theory import (
    ComplexModulus,
    FractionalKelvinVoigt,
    KelvinVoigt,
    KelvinVoigtModulus,
    Maxwell,
    PowerLaw,
)


@pytest.mark.parametrize(
    ("G", "eta", "omega"),
    [(1.0, 0.3, 2.0), (0.0, 1.0, 7.0), (1.0, 0.0, 1.3), (0.05, 1.0, 40.0)],
)
def test_solution_satisfies_damped_wave_equation(G: float, eta: float, omega: float) -> None:
    """ρ u_tt = G u_yy + η u_yyt by central finite differences in y and t (O(h²) residual)."""
    kv = KelvinVoigt(G=G, eta=eta, rho=1.3, Ly=2.0, A=0.7)
    h = 1e-3 * min(kv.Ly, 1.0 / omega)
    y = np.linspace(0.1, 1.9, 19)[:, None]
    t = np.linspace(0.0, 2 * np.pi / omega, 17)[None, :]

    def u(dy: float, dt: float) -> np.ndarray:
        return kv.displacement(y + dy, t + dt, omega)

    u_tt = (u(0, h) - 2 * u(0, 0) + u(0, -h)) / h**2
    u_yy = (u(h, 0) - 2 * u(0, 0) + u(-h, 0)) / h**2
    u_yyt = ((u(h, h) - 2 * u(0, h) + u(-h, h)) - (u(h, -h) - 2 * u(0, -h) + u(-h, -h))) / (
        2 * h**3
    )
    residual = kv.rho * u_tt - G * u_yy - eta * u_yyt
    scale = np.max(np.abs(kv.rho * u_tt))
    assert np.max(np.abs(residual)) / scale < 1e-4


@pytest.mark.parametrize(
    ("G", "eta", "omega"), [(1.0, 0.3, 2.0), (0.0, 1.0, 7.0), (0.05, 1.0, 40.0)]
)
def test_stress_is_the_constitutive_law_of_the_field(G: float, eta: float, omega: float) -> None:
    """Σ_xy = G ∂u/∂y + η ∂²u/∂y∂t (finite differences), at the wall and inside."""
    kv = KelvinVoigt(G=G, eta=eta, rho=0.8, Ly=1.5, A=0.6)
    h = 1e-4 * min(kv.Ly, 1.0 / omega)
    y = np.array([0.2, 0.7, 1.5 - h])[:, None]
    t = np.linspace(0.0, 2 * np.pi / omega, 9)[None, :]

    def u(dy: float, dt: float) -> np.ndarray:
        return kv.displacement(y + dy, t + dt, omega)

    u_y = (u(h, 0) - u(-h, 0)) / (2 * h)
    u_yt = (u(h, h) - u(-h, h) - u(h, -h) + u(-h, -h)) / (4 * h**2)
    expected = G * u_y + eta * u_yt
    got = kv.stress(y, t, omega)
    np.testing.assert_allclose(got, expected, atol=1e-5 * np.max(np.abs(expected)))


@pytest.mark.parametrize(("G", "eta"), [(1.0, 0.3), (0.0, 1.0), (1.0, 0.0), (1e-3, 1.0)])
@pytest.mark.parametrize("omega", [1e-3, 0.7, 30.0, 1e8])
def test_boundary_conditions_and_no_overflow(G: float, eta: float, omega: float) -> None:
    """u(0, t) = 0 and u(L_y, t) = A sin ωt; finite and bounded even at |kL_y| ≫ 700."""
    kv = KelvinVoigt(G=G, eta=eta, rho=1.0, Ly=1.5, A=0.8)
    t = np.linspace(0, 2 * np.pi / omega, 33)
    np.testing.assert_allclose(kv.displacement(0.0, t, omega), 0.0, atol=1e-15)
    np.testing.assert_allclose(
        kv.displacement(kv.Ly, t, omega), 0.8 * np.sin(omega * t), atol=1e-12
    )
    np.testing.assert_allclose(
        kv.velocity(kv.Ly, t, omega), 0.8 * omega * np.cos(omega * t), rtol=1e-12, atol=1e-12
    )
    y = np.linspace(0, kv.Ly, 201)[:, None]
    field = kv.displacement(y, t[None, :], omega)
    assert np.all(np.isfinite(field))
    if eta > 0 and omega > 100:  # strongly damped: a boundary layer, bounded by the wall motion
        assert np.max(np.abs(field)) <= 0.8 * (1 + 1e-9)
    assert np.isfinite(kv.total_phase(omega))


def test_local_phase_matches_the_field() -> None:
    """u_x(y, t) = a(y) sin(ωt - δ(y)): the field at ωt = δ + π/2 is its maximum over t."""
    kv = KelvinVoigt(G=0.3, eta=0.5)
    omega = 6.0
    y = np.linspace(0.05, 1.0, 20)
    delta = kv.local_phase(y, omega)
    t_peak = (delta + np.pi / 2) / omega
    t = np.linspace(0, 2 * np.pi / omega, 4001)[:, None]
    amp = np.max(kv.displacement(y[None, :], t, omega), axis=0)
    np.testing.assert_allclose(kv.displacement(y, t_peak, omega), amp, rtol=1e-6)
    assert delta[-1] == pytest.approx(0.0, abs=1e-15)


def test_local_phase_is_continuous_in_y_at_high_frequency() -> None:
    """Unwrapped along y: δ grows smoothly from 0 at the wall, no 2π jumps, many radians deep."""
    kv = KelvinVoigt(G=0.0, eta=1.0)
    omega = 2e4  # L_y/D = 100: δ(0) ≈ 100 - π/4
    y = np.linspace(0, 1, 20001)
    delta = kv.local_phase(y, omega)
    assert np.max(np.abs(np.diff(delta))) < 0.02
    assert delta[-1] == 0.0
    assert kv.total_phase(omega) == pytest.approx(np.sqrt(omega / 2) - np.pi / 4, rel=1e-9)


def test_pure_solid_standing_wave() -> None:
    """η = 0: k = ω/v_s real, u = A sin ωt sin(ωy/v_s)/sin(ωL_y/v_s), Δ ≡ 0 below the node."""
    kv = KelvinVoigt(G=2.0, eta=0.0, rho=0.5, Ly=1.2, A=0.8)
    vs = np.sqrt(kv.G / kv.rho)
    omega = np.linspace(0.05, 0.99, 25) * np.pi * kv.omega_nl_solid  # below the first node
    y = np.linspace(0, kv.Ly, 13)[:, None, None]
    t = np.linspace(0, 3, 7)[None, :, None]
    expected = 0.8 * np.sin(omega * t) * np.sin(omega * y / vs) / np.sin(omega * kv.Ly / vs)
    np.testing.assert_allclose(kv.displacement(y, t, omega), expected, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(kv.total_phase(omega), 0.0, atol=1e-14)
    np.testing.assert_allclose(kv.local_phase(y[:, :, 0], omega), 0.0, atol=1e-14)
    # beyond the first node of sin(ky) the bottom is in antiphase: Δ = π (0 modulo π)
    assert kv.total_phase(1.5 * np.pi * kv.omega_nl_solid) == pytest.approx(np.pi)
    assert np.isnan(kv.omega_p) and kv.beta == np.inf


def test_pure_liquid_low_frequency_phase() -> None:
    """G = 0: Δ → ω/(6ω^l_nl) at low ω (relative correction O((ω/ω^l_nl)²))."""
    kv = KelvinVoigt(G=0.0, eta=2.0, rho=0.7, Ly=3.0)
    wl = kv.omega_nl_liquid
    omega = np.array([1e-4, 1e-3, 1e-2]) * wl
    ratio = kv.total_phase(omega) / (omega / (6 * wl))
    np.testing.assert_allclose(ratio, 1.0, rtol=3e-5)
    assert kv.omega_p == 0.0


@pytest.mark.parametrize("beta", [5e-4, 5e-3, 5e-2, 0.5])
def test_viscoelastic_low_frequency_phase_and_omega_p(beta: float) -> None:
    """Δ → ω³ω^l_nl/(6(ω^s_nl)⁴) for ω ≪ ω_p; Δ → ω/(6ω^l_nl) for ω_p ≪ ω ≪ ω^l_nl."""
    rho, Ly, eta = 1.4, 2.5, 0.9
    G = beta * eta**2 / (rho * Ly**2)
    kv = KelvinVoigt(G=G, eta=eta, rho=rho, Ly=Ly)
    ws, wl = kv.omega_nl_solid, kv.omega_nl_liquid
    assert kv.beta == pytest.approx(beta, rel=1e-12)
    assert kv.omega_p == pytest.approx(beta * wl, rel=1e-12)
    assert kv.omega_p == pytest.approx(ws**2 / wl, rel=1e-12)
    omega = np.array([1e-4, 1e-3]) * kv.omega_p
    low = omega**3 * wl / (6 * ws**4)
    np.testing.assert_allclose(kv.total_phase(omega) / low, 1.0, rtol=1e-5)
    # across the crossover, for ω ≪ ω^l_nl: Δ ≈ ρL²ηω³/(6(G² + η²ω²)), whose asymptotes are the
    # two power laws above and meet at ω_p
    omega = np.geomspace(0.1, 10, 9) * kv.omega_p
    omega = omega[omega < 0.05 * wl]
    if omega.size:
        closed = rho * Ly**2 * eta * omega**3 / (6 * (G**2 + eta**2 * omega**2))
        np.testing.assert_allclose(kv.total_phase(omega) / closed, 1.0, rtol=1e-2)
    if beta <= 5e-3:  # a clear high-frequency linear regime ω_p ≪ ω ≪ ω^l_nl exists
        omega_hi = np.sqrt(kv.omega_p * wl)
        high = omega_hi / (6 * wl)
        assert kv.total_phase(omega_hi) / high == pytest.approx(1.0, rel=0.02)


def test_omega_d_nearly_independent_of_beta_below_one() -> None:
    """For β < 1, ω_d/ω^l_nl moves by < 25 % over β ∈ [0, 0.5] (and < 3 % over [0, 0.05])
    while ω_p/ω^l_nl = β changes by orders of magnitude; ω_p < ω_d throughout."""
    betas = np.array([0.0, 1e-4, 1e-3, 1e-2, 5e-2, 0.1, 0.2, 0.5])
    wd = []
    for beta in betas:
        kv = KelvinVoigt(G=beta, eta=1.0)
        wd.append(kv.omega_d() / kv.omega_nl_liquid)
        assert kv.omega_p < kv.omega_d()
    wd_arr = np.array(wd)
    assert np.all(np.diff(wd_arr) >= 0)
    assert wd_arr.max() / wd_arr.min() < 1.25
    assert wd_arr[betas <= 0.05].max() / wd_arr[betas <= 0.05].min() < 1.03
    assert 2.0 < wd_arr[0] < 4.0  # the pure liquid: L_y/D = √(ω/2ω^l_nl) of order 1


def test_omega_d_is_where_the_profile_falls_below_by_tau() -> None:
    kv = KelvinVoigt(G=0.1, eta=1.0)
    for tau in (0.02, 0.05, 0.1):
        wd = kv.omega_d(tau=tau)
        below = kv.profile_deviation(np.array([wd * (1 - 1e-6), wd * (1 + 1e-6)]))[1]
        assert below[0] <= tau <= below[1]
    assert kv.omega_d(0.02) < kv.omega_d(0.05) < kv.omega_d(0.1)


def test_solid_like_profiles_bend_above_first() -> None:
    """β > 1: the first deviation beyond τ is above the linear profile, so ω_nl < ω_d."""
    kv = KelvinVoigt(G=10.0, eta=1.0)
    assert kv.omega_nl() < kv.omega_d()
    f = kv.velocity_profile(np.linspace(0, 1, 101), kv.omega_nl() * 1.01)
    assert np.max(f - np.linspace(0, 1, 101)) > 0.05


def test_complex_modulus_with_kelvin_voigt_form_reproduces_kelvin_voigt() -> None:
    kv = KelvinVoigt(G=0.02, eta=0.7, rho=1.1, Ly=1.7, A=0.8)
    forms = [
        ComplexModulus(modulus=KelvinVoigtModulus(0.02, 0.7), rho=1.1, Ly=1.7, A=0.8),
        ComplexModulus(modulus=lambda w: 0.02 + 0.7j * w, rho=1.1, Ly=1.7, A=0.8),
        ComplexModulus(modulus=FractionalKelvinVoigt(0.02, 0.7, 1.0), rho=1.1, Ly=1.7, A=0.8),
    ]
    y = np.linspace(0, 1.7, 9)[:, None]
    t = np.array([0.0, 0.3, 1.1])[:, None, None]
    omega = np.geomspace(1e-4, 1e3, 15)
    for cm in forms:
        np.testing.assert_allclose(cm.displacement(y, t, omega), kv.displacement(y, t, omega))
        np.testing.assert_allclose(cm.velocity(y, t, omega), kv.velocity(y, t, omega))
        np.testing.assert_allclose(cm.local_phase(y, omega), kv.local_phase(y, omega))
        np.testing.assert_allclose(cm.total_phase(omega), kv.total_phase(omega))
        np.testing.assert_allclose(cm.velocity_profile(y, omega), kv.velocity_profile(y, omega))
    assert forms[0].omega_d() == pytest.approx(kv.omega_d(), rel=1e-12)


def test_maxwell_at_low_frequency_is_a_liquid_of_viscosity_g_tau() -> None:
    G, tau = 500.0, 0.002  # η = Gτ = 1
    mx = ComplexModulus(modulus=Maxwell(G=G, tau=tau))
    liquid = KelvinVoigt(G=0.0, eta=G * tau)
    omega = np.array([1e-3, 1e-2, 0.1, 1.0])  # ωτ ≤ 0.002
    np.testing.assert_allclose(mx.total_phase(omega), liquid.total_phase(omega), rtol=2e-3)
    y = np.linspace(0, 1, 11)
    # ω = 5 ω^l_nl (strongly bent profile) still has ωτ = 0.01
    np.testing.assert_allclose(
        mx.velocity_profile(y, 5.0), liquid.velocity_profile(y, 5.0), atol=3e-3
    )
    # far above 1/τ a Maxwell material is an elastic solid of modulus G
    slow = ComplexModulus(modulus=Maxwell(G=1.0, tau=1e4))
    solid = KelvinVoigt(G=1.0, eta=0.0)
    for w in (0.5, 2.0, 2.8):  # ωτ ≥ 5000, up to near the first resonance
        np.testing.assert_allclose(
            slow.velocity_profile(y, w), solid.velocity_profile(y, w), rtol=1e-3, atol=1e-3
        )


def test_power_law_limits() -> None:
    """Springpot: α = 1 is a liquid (η = c), α = 0 a solid (G = c); Δ ∝ ω^{2-α} at low ω."""
    y = np.linspace(0, 1, 7)
    omega = np.geomspace(1e-3, 10, 9)
    liq = ComplexModulus(modulus=PowerLaw(c=0.4, alpha=1.0))
    np.testing.assert_allclose(
        liq.local_phase(y[:, None], omega), KelvinVoigt(0, 0.4).local_phase(y[:, None], omega)
    )
    sol = ComplexModulus(modulus=PowerLaw(c=0.4, alpha=0.0))
    np.testing.assert_allclose(
        sol.velocity_profile(y[:, None], omega),
        KelvinVoigt(0.4, 0).velocity_profile(y[:, None], omega),
    )
    # low ω: Δ ≈ Im[(kL)²]·(-1/6) with (kL)² = ρω²L²/G*  ⇒  Δ ∝ ω^{2-α}
    pl = ComplexModulus(modulus=PowerLaw(c=1.0, alpha=0.5))
    w = np.array([1e-4, 1e-3])
    slope = np.diff(np.log(pl.total_phase(w))) / np.diff(np.log(w))
    assert slope[0] == pytest.approx(1.5, abs=1e-3)
