"""Time-domain runs of the engine against the linear response on the same packing.

N_t = 320, φ = 0.86, b* = 2, ω = 0.03 and 0.3 (below and above the packing's crossover), 5
transient + 3 measured cycles.  Two amplitudes:

* A = 10⁻⁴σ, deep in the linear regime (at most one contact flickers): phases agree within
  0.01 rad, Δ within 0.005 rad, profiles within 0.005 and G* within 2 % (what is left is the
  decaying start-up transient of the slowest modes);
* A = 10⁻²σ, the amplitude the issue asks for: a barely jammed packing has pairs within 10⁻⁵σ of
  contact, so a few contacts open and close (measured: ``contacts_lost_max`` > 0) and the
  agreement is looser, stated as |δ_td − δ_lr| < 0.1 rad at every bin, |Δ_td − Δ_lr| < 0.03 rad and
  profiles within 0.06 of each other.

The two other damping laws are checked in the linear regime as well (A = 10⁻⁴σ, ω = 0.05).
"""

from __future__ import annotations

import numpy as np
import pytest

from foamshear.linear import agreement_table, compare_time_domain


@pytest.fixture(scope="module")
def comparison(small_packing):
    return compare_time_domain(
        small_packing, [0.03, 0.3], amplitudes=(1e-4, 1e-2), damping=2.0, cycles=3,
        transient_cycles=5, n_phase=32,
    )  # fmt: skip


def test_linear_regime_agrees_closely(comparison):
    c = comparison.sel(amplitude=1e-4)
    # at most the pair nearest to contact (its gap is ~10⁻⁵σ) flickers
    assert np.all(c["contacts_lost_max"].values <= 1)
    assert np.all(np.abs(c["Delta_diff"].values) < 0.005)
    assert np.all(c["delta_diff_max"].values < 0.01)
    assert np.all(c["profile_diff_max"].values < 0.005)
    assert np.all(c["G_rel_diff"].values < 0.02)
    assert np.all(np.maximum(c["ratio3"], c["ratio5"]).values < 0.01)


def test_local_phases_agree_at_a_hundredth_of_sigma(comparison):
    c = comparison.sel(amplitude=1e-2)
    assert np.all(c["delta_diff_max"].values < 0.1)
    assert np.all(np.abs(c["Delta_diff"].values) < 0.03)
    assert np.all(c["profile_diff_max"].values < 0.06)
    assert np.all(c["t1_events"].values == 0)
    # contacts do open at this amplitude: the looser tolerance is physics, measured here
    assert np.any(c["contacts_lost_max"].values > 0)


def test_agreement_degrades_with_amplitude(comparison):
    table = agreement_table(comparison)
    assert list(table["amplitude"]) == [1e-4, 1e-2]
    assert table["max_abs_delta_diff"].iloc[0] < table["max_abs_delta_diff"].iloc[1]
    per = agreement_table(comparison, per_omega=True)
    assert len(per) == 4 and {"Delta_td", "Delta_lr", "G_rel_diff"} <= set(per.columns)


@pytest.mark.parametrize("law", ["contact-normal", "reservoir"])
def test_other_damping_laws_agree_in_the_linear_regime(small_packing, law):
    """The normal-only pair damping and Durian's reservoir drag, A = 10⁻⁴σ, ω = 0.05."""
    c = compare_time_domain(
        small_packing, [0.05], amplitudes=(1e-4,), damping=2.0, damping_law=law, cycles=3,
        transient_cycles=5, n_phase=32,
    ).sel(amplitude=1e-4)  # fmt: skip
    assert int(c["n_bins_resolved"].values[0]) == c["y"].size
    assert float(c["delta_diff_max"].values[0]) < 0.01
    assert abs(float(c["Delta_diff"].values[0])) < 0.005
    assert float(c["profile_diff_max"].values[0]) < 0.005
    assert float(c["G_rel_diff"].values[0]) < 0.01
