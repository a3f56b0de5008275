"""Raft-side units: reduced ↔ SI through pint, the ω_c frequency map, the one image-y flip."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foamshear.experiment import Acquisition, PixelFrame, UnitSystem, build_dataset
from foamshear.experiment.units import (
    omega_c_from_shear_rate,
    omega_exp_from_sim,
    omega_sim_from_exp,
)

PAIRS = [
    ("sigma", "mm"),
    ("tau", "s"),
    ("1/tau", "1/s"),
    ("sigma/tau", "mm/s"),
    ("sigma**2", "mm**2"),
    ("epsilon", "J"),
    ("epsilon/sigma**2", "N/m"),
    ("mass", "kg"),
]


@settings(max_examples=10, deadline=None)
@given(
    value=st.floats(1e-6, 1e6),
    sigma_mm=st.floats(0.1, 10.0),
    tau_s=st.floats(1e-5, 10.0),
    pair=st.sampled_from(PAIRS),
)
def test_reduced_si_round_trip(value, sigma_mm, tau_s, pair):
    u = UnitSystem(sigma_mm=sigma_mm, tau_s=tau_s, mass_kg=1e-6)
    reduced, si = pair
    back = u.to_reduced(u.to_si(value, reduced, si), si, reduced)
    assert float(back) == pytest.approx(value, rel=1e-12)


def test_known_conversions():
    u = UnitSystem(sigma_mm=2.5, tau_s=0.01, mass_kg=2e-6)
    assert float(u.to_si(1.0, "sigma/tau", "mm/s")) == pytest.approx(250.0)
    assert float(u.to_si(0.8, "sigma", "mm")) == pytest.approx(2.0)
    # ε = m σ² / τ² = 2e-6 kg · (2.5e-3 m)² / (0.01 s)²
    assert float(u.to_si(1.0, "epsilon", "J")) == pytest.approx(2e-6 * 2.5e-3**2 / 1e-4)
    np.testing.assert_allclose(u.to_si([1.0, 2.0], "1/tau", "1/s"), [100.0, 200.0])


def test_crossover_map_matches_unit_system():
    omega_c_sim = omega_c_from_shear_rate(2e-4)
    omega_c_exp = omega_c_from_shear_rate(0.065)
    u = UnitSystem.from_crossover(omega_c_sim=omega_c_sim, omega_c_exp=omega_c_exp)
    w_sim = np.array([0.005, 0.02, 0.1])
    w_exp = omega_exp_from_sim(w_sim, omega_c_sim=omega_c_sim, omega_c_exp=omega_c_exp)
    np.testing.assert_allclose(w_exp, w_sim * 0.065 / 2e-4)
    np.testing.assert_allclose(u.to_si(w_sim, "1/tau", "1/s"), w_exp)
    np.testing.assert_allclose(
        omega_sim_from_exp(w_exp, omega_c_sim=omega_c_sim, omega_c_exp=omega_c_exp), w_sim
    )
    # the crossover itself maps onto the crossover
    assert float(u.to_si(omega_c_sim, "1/tau", "1/s")) == pytest.approx(omega_c_exp)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: UnitSystem(tau_s=-1.0), "tau_s"),
        (lambda: UnitSystem().to_si(1.0, "epsilon", "J"), "mass_kg"),
        (lambda: UnitSystem().to_si(1.0, "sigma", "s"), "different dimensions"),
        (lambda: UnitSystem().to_si(1.0, "sigma", "furlongs_per_fortnight"), "not known"),
        (lambda: omega_c_from_shear_rate(0.0), "shear_rate_c"),
        (lambda: omega_exp_from_sim(1.0, omega_c_sim=0.0, omega_c_exp=1.0), "omega_c_sim"),
    ],
)
def test_bad_units_one_line_errors(call, match):
    with pytest.raises(ValueError, match=match) as err:
        call()
    assert "\n" not in str(err.value)


@settings(max_examples=25, deadline=None)
@given(
    col=st.floats(-500, 500),
    row=st.floats(-500, 500),
    s=st.floats(0.01, 2.0),
    r0=st.floats(-100, 400),
    c0=st.floats(-100, 100),
)
def test_pixel_frame_round_trip(col, row, s, r0, c0):
    f = PixelFrame(mm_per_px=s, origin_row=r0, origin_col=c0)
    x, y = f.to_raft(col, row)
    c2, r2 = f.to_image(x, y)
    assert float(c2) == pytest.approx(col, abs=1e-9)
    assert float(r2) == pytest.approx(row, abs=1e-9)


def test_pixel_frame_flips_y():
    f = PixelFrame(mm_per_px=0.5, origin_row=100.0)
    _, y_low = f.to_raft(0.0, 90.0)
    _, y_high = f.to_raft(0.0, 10.0)  # nearer the top of the image
    assert float(y_low) == pytest.approx(5.0)
    assert float(y_high) == pytest.approx(45.0)


def test_image_y_flipped_once_in_the_pipeline():
    """Bubbles drawn near the paddle's row (top of the image) land in the top bins, moving with the
    paddle; bubbles near the stationary wall's row (bottom of the image) stay still."""
    fps, omega, amp_px = 60.0, 2 * math.pi * 60 / 64, 8.0
    frames = np.arange(129)
    rows = []
    for p, row0 in enumerate([195.0, 190.0, 45.0, 50.0]):  # walls at rows 200 (y = 0) and 40
        moving = row0 < 100
        x = 50.0 + 20 * p + (amp_px * np.sin(omega * frames / fps) if moving else 0.0)
        rows.append(pd.DataFrame({"frame": frames, "x": x, "y": row0, "particle": p}))
    table = pd.concat(rows, ignore_index=True)
    acq = Acquisition(fps=fps, mm_per_px=0.25, wall_rows=(200.0, 40.0))
    ds = build_dataset(table, acq, omega=omega, amplitude_mm=2.0, phase0=0.0, n_bins=4)
    amp = np.abs(ds["vx"]).max("time").to_numpy()
    assert ds.attrs["Ly"] == pytest.approx(40.0)
    assert amp[-1] > 0.5 * amp_px * 0.25 * omega  # top bin moves with the paddle
    assert amp[0] == pytest.approx(0.0, abs=1e-12)  # bottom bin is still
    assert np.all(np.isnan(amp[1:-1]))  # nothing in between
