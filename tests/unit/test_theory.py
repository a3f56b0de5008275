"""Unit tests of foamshear.theory: parameter checks, broadcasting, interface."""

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
    ("kwargs", "match"),
    [
        ({"G": -1.0, "eta": 1.0}, "G must be"),
        ({"G": 1.0, "eta": -0.1}, "eta must be"),
        ({"G": 0.0, "eta": 0.0}, "not both be zero"),
        ({"G": 1.0, "eta": 1.0, "rho": 0.0}, "rho must be"),
        ({"G": 1.0, "eta": 1.0, "Ly": -2.0}, "Ly must be"),
        ({"G": 1.0, "eta": 1.0, "A": float("nan")}, "A must be"),
        ({"G": float("inf"), "eta": 1.0}, "G must be"),
    ],
)
def test_kelvin_voigt_rejects_bad_parameters(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match) as info:
        KelvinVoigt(**kwargs)
    assert "\n" not in str(info.value)


def test_bad_frequencies_and_heights_raise_one_line_errors() -> None:
    kv = KelvinVoigt(G=1.0, eta=1.0, Ly=2.0)
    for bad in (0.0, -1.0, [1.0, np.nan], []):
        with pytest.raises(ValueError, match="omega must be") as info:
            kv.total_phase(bad)
        assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="y must lie in the gap"):
        kv.local_phase(2.5, 1.0)
    with pytest.raises(ValueError, match="y must lie in the gap"):
        kv.velocity_profile(-0.1, 1.0)
    with pytest.raises(ValueError, match="tau must lie"):
        kv.omega_d(tau=0.0)
    with pytest.raises(ValueError, match="omega_range"):
        kv.omega_d(omega_range=(2.0, 1.0))


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: Maxwell(G=0.0, tau=1.0), "G must be"),
        (lambda: Maxwell(G=1.0, tau=-1.0), "tau must be"),
        (lambda: PowerLaw(c=1.0, alpha=1.5), "alpha must lie"),
        (lambda: PowerLaw(c=0.0, alpha=0.5), "c must be"),
        (lambda: FractionalKelvinVoigt(G=1.0, c=1.0, alpha=0.0), "alpha must lie"),
        (lambda: KelvinVoigtModulus(G=0.0, eta=0.0), "not both be zero"),
        (lambda: ComplexModulus(modulus=3.0), "modulus must be a callable"),  # type: ignore[arg-type]
    ],
)
def test_modulus_forms_reject_bad_parameters(factory, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        factory()


def test_active_or_singular_user_modulus_is_rejected() -> None:
    with pytest.raises(ValueError, match="G'' = Im G\\* >= 0"):
        ComplexModulus(modulus=lambda w: 1.0 - 0.5j * w).total_phase(1.0)
    with pytest.raises(ValueError, match="finite and nonzero"):
        ComplexModulus(modulus=lambda w: 0.0 * w).total_phase(1.0)


def test_broadcasting_over_y_t_and_omega() -> None:
    kv = KelvinVoigt(G=0.5, eta=0.2)
    y = np.linspace(0, 1, 5)
    t = np.linspace(0, 1, 3)
    omega = np.array([0.1, 1.0, 10.0, 100.0])
    u = kv.displacement(y[:, None, None], t[None, :, None], omega[None, None, :])
    assert u.shape == (5, 3, 4)
    for i, w in enumerate(omega):
        np.testing.assert_allclose(u[:, :, i], kv.displacement(y[:, None], t[None, :], w))
    assert kv.local_phase(y[:, None], omega).shape == (5, 4)
    assert kv.velocity_profile(y, 2.0).shape == (5,)
    assert kv.total_phase(omega).shape == (4,)
    assert np.ndim(kv.total_phase(3.0)) == 0


def test_characteristic_frequencies() -> None:
    kv = KelvinVoigt(G=4.0, eta=2.0, rho=1.0, Ly=2.0)
    assert kv.omega_nl_solid == pytest.approx(1.0)  # √(4/1)/2
    assert kv.omega_nl_liquid == pytest.approx(0.5)  # 2/(1·4)
    assert kv.beta == pytest.approx(4.0)
    assert kv.omega_p == pytest.approx(2.0)
    assert KelvinVoigt(G=0.0, eta=1.0).beta == 0.0
    assert "KelvinVoigt(G=4.0" in repr(kv)


def test_velocity_profile_at_low_frequency_is_linear() -> None:
    kv = KelvinVoigt(G=1.0, eta=1.0)
    y = np.linspace(0, 1, 11)
    np.testing.assert_allclose(kv.velocity_profile(y, 1e-4), y, atol=1e-8)
    assert kv.velocity_profile(1.0, 7.0) == pytest.approx(1.0)
