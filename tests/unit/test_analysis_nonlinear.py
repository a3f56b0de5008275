"""Beyond the linear regime: dissipated energy per cycle, stress drops, harmonics, contacts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foamshear.analysis import Moduli, dissipated_per_cycle, stress_drops
from foamshear.linear.response import contacts
from foamshear.model.observables import contact_pairs
from foamshear.model.packing import INTERIOR

OMEGA = 0.005
N_PHASE = 256


def _signal(cycles: int = 3, gamma0: float = 0.01, g1: float = 0.03, g2: float = 0.05):
    """γ = γ₀ sin ωt and a Kelvin–Voigt-like linear stress Σ = γ₀(G′ sin ωt + G″ cos ωt)."""
    t = np.arange(cycles * N_PHASE) * (2 * math.pi / OMEGA) / N_PHASE
    strain = gamma0 * np.sin(OMEGA * t)
    rate = gamma0 * OMEGA * np.cos(OMEGA * t)
    stress = gamma0 * (g1 * np.sin(OMEGA * t) + g2 * np.cos(OMEGA * t))
    return t, strain, rate, stress


def test_dissipated_energy_of_a_linear_signal_is_pi_gloss_gamma0_squared():
    gamma0, g_storage, g_loss = 0.017, 0.035, 0.06
    t, _, rate, stress = _signal(3, gamma0, g_storage, g_loss)
    w = dissipated_per_cycle(t, stress, rate, OMEGA)
    assert w.shape == (3,)
    np.testing.assert_allclose(w, math.pi * g_loss * gamma0**2, rtol=1e-12)
    # a purely elastic signal dissipates nothing, a purely viscous one π η ω γ₀²
    assert np.all(
        np.abs(dissipated_per_cycle(t, g_storage * gamma0 * np.sin(OMEGA * t), rate, OMEGA)) < 1e-15
    )
    eta = 12.0
    w_visc = dissipated_per_cycle(t, eta * rate, rate, OMEGA)
    np.testing.assert_allclose(w_visc, math.pi * eta * OMEGA * gamma0**2, rtol=1e-12)
    # odd harmonics change the loop's shape, not its area (only the fundamental does work)
    odd = stress + 0.3 * gamma0 * g_loss * np.sin(3 * OMEGA * t + 0.4)
    np.testing.assert_allclose(dissipated_per_cycle(t, odd, rate, OMEGA), w, rtol=1e-10)


def test_dissipated_energy_bad_input():
    t, _, rate, stress = _signal(1)
    with pytest.raises(ValueError, match="omega"):
        dissipated_per_cycle(t, stress, rate, -1.0)
    with pytest.raises(ValueError, match="same length"):
        dissipated_per_cycle(t, stress[:-1], rate, OMEGA)
    with pytest.raises(ValueError, match="whole fraction"):
        dissipated_per_cycle(t * 1.01, stress, rate, OMEGA)


def test_stress_drops_none_in_a_smooth_signal_one_where_imposed():
    gamma0 = 0.01
    t, _, _, stress = _signal(3, gamma0)
    sigma0 = gamma0 * math.hypot(0.03, 0.05)
    # a smooth nonlinear response (3rd and 5th harmonics of 10 % and 5 %) has no drop
    smooth = stress + sigma0 * (0.1 * np.sin(3 * OMEGA * t) + 0.05 * np.cos(5 * OMEGA * t))
    none = stress_drops(t, smooth, OMEGA, sigma0)
    assert none.count == 0
    assert list(none.per_cycle) == [0, 0, 0]
    assert none.largest_interval < 1e-10
    # a drop of 20 % of Σ₀ in the second cycle, relaxed over two sample intervals
    k = N_PHASE + 100
    dropped = smooth.copy()
    dropped[k + 1] -= 0.1 * sigma0
    dropped[k + 2 :] -= 0.2 * sigma0
    d = stress_drops(t, dropped, OMEGA, sigma0)
    assert d.count == 1
    assert list(d.per_cycle) == [0, 1, 0]
    assert d.times[0] == pytest.approx(t[k])
    assert d.sizes[0] == pytest.approx(0.2 * sigma0, rel=0.1)
    assert d.largest_interval > d.threshold
    # a one-sample spike of either sign, undone by the next sample, is not a drop
    spiky = smooth.copy()
    spiky[k + 1] += 0.3 * sigma0
    spiky[2 * N_PHASE + 7] -= 0.3 * sigma0
    assert stress_drops(t, spiky, OMEGA, sigma0).count == 0
    assert stress_drops(t, spiky, OMEGA, sigma0, despike=1).count == 2
    # a drop below the threshold is not counted
    small = smooth.copy()
    small[k + 1 :] -= 0.005 * sigma0
    assert stress_drops(t, small, OMEGA, sigma0).count == 0
    with pytest.raises(ValueError, match="scale"):
        stress_drops(t, stress, OMEGA, 0.0)
    with pytest.raises(ValueError, match="despike"):
        stress_drops(t, stress, OMEGA, sigma0, despike=4)
    with pytest.raises(ValueError, match="n_harmonics"):
        stress_drops(t, stress, OMEGA, sigma0, n_harmonics=200)


def test_harmonics_of_a_pure_sine_vanish_and_of_a_cubic_response_do_not():
    gamma0 = 0.01
    t, strain, _, stress = _signal(3, gamma0)
    m = Moduli().compute_arrays(t, strain, stress, OMEGA)
    assert np.all(m.harmonic_ratio < 1e-12)
    assert m.G_storage[0] == pytest.approx(0.03) and m.G_loss[0] == pytest.approx(0.05)
    # Σ = G(γ − bγ³/γ₀²), sin³ = (3 sin − sin 3·)/4: |W₃|/|W₁| = (b/4)/(1 − 3b/4)
    soft = 0.03 * (strain - 0.3 * strain**3 / gamma0**2)
    ratio = Moduli().compute_arrays(t, strain, soft, OMEGA).harmonic_ratio[0, 0]
    assert ratio == pytest.approx(0.3 / 4 / (1 - 0.3 * 3 / 4), rel=1e-9)


def test_contact_pairs_of_a_packing_are_its_static_contacts(packing_factory):
    p = packing_factory(n_total=160, phi=0.86, seed=1)
    wall = np.asarray(p.roles) != INTERIOR
    codes = contact_pairs(np.asarray(p.positions), np.asarray(p.diameters), p.lx, wall)
    c = contacts(p)
    np.testing.assert_array_equal(codes, np.sort(c.i * p.n_total + c.j))
    # a rigid translation in x (by more than a period) keeps every contact
    moved = np.asarray(p.positions) + np.array([1.7 * p.lx, 0.3])
    np.testing.assert_array_equal(contact_pairs(moved, np.asarray(p.diameters), p.lx, wall), codes)


def test_rattlers_are_the_bubbles_that_carry_no_load(packing_factory):
    from foamshear.model.observables import rattlers
    from foamshear.paper.mechanism import contact_excess

    p = packing_factory(n_total=160, phi=0.86, seed=1)
    interior = np.asarray(p.roles) == INTERIOR
    rat = rattlers(np.asarray(p.positions), np.asarray(p.diameters), p.lx, interior)
    assert not np.any(rat & ~interior)
    assert int(rat.sum()) == contact_excess(p)["n_rattlers"]
    # a bubble moved far from the others has no contact: a rattler
    pos = np.asarray(p.positions).copy()
    k = int(np.flatnonzero(interior & ~rat)[0])
    pos[k, 1] = pos[:, 1].max() + 50.0
    assert rattlers(pos, np.asarray(p.diameters), p.lx, interior)[k]
