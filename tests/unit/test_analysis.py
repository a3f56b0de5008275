"""Unit tests of foamshear.analysis: the contract, phase fits, profiles and profile shape."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from foamshear.analysis import (
    FlowCurve,
    LocalPhase,
    Moduli,
    NotComputedError,
    PhaseCrossover,
    ProfileShape,
    TotalPhase,
    VelocityProfile,
)
from foamshear.theory import KelvinVoigt


def _wrap(x: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - np.asarray(x), 2 * np.pi)


# --------------------------------------------------------------------------- the contract
@pytest.mark.parametrize(
    ("obj", "name"),
    [
        (LocalPhase(), "delta"),
        (TotalPhase(), "Delta"),
        (VelocityProfile(), "profile"),
        (ProfileShape(), "omega_d"),
        (PhaseCrossover(), "omega_p"),
        (FlowCurve(), "gamma_dot_c"),
        (Moduli(), "G_storage"),
    ],
)
def test_results_before_compute_raise(obj, name: str) -> None:
    assert not obj.computed
    with pytest.raises(NotComputedError, match=f"{type(obj).__name__}.{name} .*compute"):
        getattr(obj, name)


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: LocalPhase(quantity="uy"), "quantity must be"),
        (lambda: LocalPhase(reference="paddle"), "reference must be"),
        (lambda: VelocityProfile(normalize="max"), "normalize must be"),
        (lambda: ProfileShape(tau=0.0), "tau must lie"),
        (lambda: ProfileShape(taus=(0.05, 1.5)), "tau must lie"),
        (lambda: PhaseCrossover(m=float("nan")), "m must be"),
        (lambda: PhaseCrossover(low_range=(1.0, 2.0)), "given together"),
        (lambda: PhaseCrossover(low_range=(2.0, 1.0), high_range=(3.0, 4.0)), "low_range must"),
        (lambda: PhaseCrossover(form="curved"), "form must be"),
        (lambda: PhaseCrossover(min_points=1), "min_points must"),
        (lambda: FlowCurve(n_high=1), "n_high must"),
        (lambda: FlowCurve(deviation=1.5), "deviation must"),
        (lambda: FlowCurve(n_blocks=5), "n_blocks must"),
        (lambda: FlowCurve(transient_time=-1.0), "transient_time must"),
        (lambda: Moduli(n_harmonics=3), "n_harmonics must"),
    ],
)
def test_bad_parameters_raise_one_line_value_errors(factory, match: str) -> None:
    with pytest.raises(ValueError, match=match) as info:
        factory()
    assert "\n" not in str(info.value)


def test_bad_inputs_raise_one_line_value_errors() -> None:
    t = np.linspace(0, 10, 50)
    cases = [
        (lambda: LocalPhase().compute_arrays(t, np.zeros((49, 2)), 1.0, [1.0, 2.0]), "shape"),
        (lambda: LocalPhase().compute_arrays(t, np.zeros(50), -1.0, [1.0]), "omega must be"),
        (lambda: LocalPhase().compute(xr.Dataset()), "lacks time, y, ux"),
        (
            lambda: LocalPhase().compute(
                xr.Dataset({"time": t, "y": [1.0], "ux": (("time", "bin"), np.zeros((50, 1)))})
            ),
            "attribute 'omega'",
        ),
        (
            lambda: LocalPhase(reference="wall").compute_arrays(t, np.zeros(50), 1.0, [1.0]),
            "wall signal",
        ),
        (lambda: PhaseCrossover().compute([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]), "at least 6 points"),
        (lambda: PhaseCrossover().compute([1.0, -2.0], [1.0, 2.0]), "omega must be > 0"),
        (lambda: ProfileShape().compute_arrays([1.0, 1.0], [0, 1], [[0, 1], [0, 1]]), "distinct"),
        (lambda: FlowCurve().compute_arrays([1.0, 2.0], [1.0, 2.0]), "usable points"),
        (lambda: Moduli().compute_arrays(t, np.sin(t), np.sin(t), omega=0.01), "whole period"),
        (
            lambda: VelocityProfile().compute_arrays([0.5, 1.5], [[1.0, 2.0]], Ly=2.0),
            "wall_velocity",
        ),
    ]
    for fn, match in cases:
        with pytest.raises(ValueError, match=match) as info:
            fn()
        assert "\n" not in str(info.value)


# --------------------------------------------------------------------------- LocalPhase
@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    delta=st.lists(st.floats(-3.1, 3.1), min_size=1, max_size=6),
    amp=st.floats(0.1, 3.0),
    offset=st.floats(-2.0, 2.0),
    log_omega=st.floats(-3.0, 1.0),
    noise=st.floats(0.0, 0.2),
    quantity=st.sampled_from(["ux", "vx"]),
    seed=st.integers(0, 2**16),
)
def test_local_phase_recovers_known_phases_from_noisy_sinusoids(
    delta: list[float], amp: float, offset: float, log_omega: float, noise: float, quantity: str,
    seed: int,
) -> None:  # fmt: skip
    omega = 10.0**log_omega
    period = 2 * np.pi / omega
    t = (5 + np.arange(10 * 32) / 32) * period  # 10 cycles of 32 samples after 5 transient ones
    d = np.asarray(delta)
    wave = np.sin if quantity == "ux" else np.cos
    rng = np.random.default_rng(seed)
    values = amp * wave(omega * t[:, None] - d[None, :]) + offset
    values = values + noise * amp * rng.standard_normal(values.shape)
    lp = LocalPhase(quantity=quantity).compute_arrays(t, values, omega, y=np.arange(d.size) + 1.0)  # type: ignore[arg-type]
    err = _wrap(lp.delta - d)
    expected_se = noise * np.sqrt(2 / t.size)  # σ_δ = σ_noise/a · √(2/N)
    assert np.all(np.abs(err) <= 5 * expected_se + 1e-9)
    np.testing.assert_allclose(
        lp.amplitude, amp, rtol=0.1, atol=5 * noise * amp / np.sqrt(t.size) + 1e-9
    )
    if noise > 0.02:
        np.testing.assert_allclose(lp.delta_fit_err, expected_se, rtol=0.3)
        assert np.all(lp.delta_cycle_spread > 0)
    assert lp.delta_cycle.shape == (10, d.size)
    assert lp.error_source == "fit residual rms"
    # the top bin stays in (-π, π]; the others are unwrapped from it
    top = int(np.argmax(lp.y))
    assert -np.pi < lp.delta[top] <= np.pi
    assert np.all(np.abs(np.diff(lp.delta[::-1])) <= np.pi + 1e-12)


def test_local_phase_unwraps_from_the_top_bin() -> None:
    omega = 1.0
    t = np.linspace(0, 20 * np.pi, 640, endpoint=False)
    y = np.linspace(1, 39, 20)
    true = 3 * np.pi * (1 - y / 40)  # δ grows to ≈ 3π at the bottom: needs unwrapping
    lp = LocalPhase().compute_arrays(t, np.sin(omega * t[:, None] - true[None, :]), omega, y)
    np.testing.assert_allclose(lp.delta, true, atol=1e-10)
    # bins given in any order
    perm = np.random.default_rng(1).permutation(y.size)
    lp2 = LocalPhase().compute_arrays(t, np.sin(omega * t[:, None] - true[perm]), omega, y[perm])
    np.testing.assert_allclose(lp2.delta, true[perm], atol=1e-10)


def test_local_phase_of_the_wall_itself_is_zero_and_wall_reference_works() -> None:
    omega = 0.3
    t = (2 + np.arange(15 * 64) / 64) * 2 * np.pi / omega
    wall = 0.8 * np.sin(omega * t)
    lp = LocalPhase().compute_arrays(t, wall, omega, y=[10.0])
    assert lp.delta[0] == pytest.approx(0.0, abs=1e-12)
    # time origin unknown: shift the clock; the wall reference removes the shift
    shift = 1.234
    bins = 0.5 * np.sin(omega * t[:, None] - np.array([0.2, 0.7])) + 0.1
    lp_wall = LocalPhase(reference="wall").compute_arrays(
        t + shift, bins, omega, [5.0, 1.0], wall=wall
    )
    np.testing.assert_allclose(lp_wall.delta, [0.2, 0.7], atol=1e-12)
    lp_drive = LocalPhase().compute_arrays(t + shift, bins, omega, [5.0, 1.0])
    assert not np.allclose(lp_drive.delta, [0.2, 0.7])


def test_local_phase_error_from_within_bin_rms() -> None:
    omega = 1.0
    t = np.linspace(0, 10 * np.pi, 320, endpoint=False)
    ux = 2.0 * np.sin(t - 0.4)[:, None]
    rms = np.full_like(ux, 0.2)
    lp = LocalPhase().compute_arrays(t, ux, omega, [3.0], rms=rms)
    assert lp.error_source == "within-bin rms"
    assert lp.delta_err[0] == pytest.approx(0.1)  # rms/a
    ds = lp.to_dataset()
    assert float(ds["delta"][0]) == pytest.approx(0.4)


def _theory_run(
    beta: float = 0.05, omega_over_wl: float = 2.0, n_bins: int = 16
) -> tuple[KelvinVoigt, xr.Dataset]:
    Ly = 40.0
    eta = 2.0
    rho = 1.0
    G = beta * eta**2 / (rho * Ly**2)
    kv = KelvinVoigt(G=G, eta=eta, rho=rho, Ly=Ly, A=0.8)
    return kv, kv.as_run(omega_over_wl * kv.omega_nl_liquid, n_bins=n_bins, cycles=6, n_phase=64)


@pytest.mark.parametrize("quantity", ["ux", "vx"])
def test_local_and_total_phase_of_a_theory_run_match_the_theory(quantity: str) -> None:
    kv, ds = _theory_run(omega_over_wl=100.0)
    lp = LocalPhase(quantity=quantity).compute(ds)  # type: ignore[arg-type]
    expected = kv.local_phase(ds["y"].values, ds.attrs["omega"])
    np.testing.assert_allclose(lp.delta, expected, atol=1e-9)
    assert np.max(lp.delta) > np.pi  # deep enough to need the unwrapping
    np.testing.assert_allclose(lp.delta_cycle_spread, 0.0, atol=1e-9)
    tp = TotalPhase(quantity=quantity).compute(ds)  # type: ignore[arg-type]
    assert tp.Delta == pytest.approx(expected[0] - expected[-1], abs=1e-9)
    assert tp.delta_bottom == pytest.approx(expected[0], abs=1e-9)
    assert tp.y_bottom < tp.y_top
    assert TotalPhase().compute(lp).Delta == pytest.approx(tp.Delta, abs=1e-9)
    assert set(tp.to_dict()) >= {"Delta", "Delta_err", "delta_bottom"}


def test_total_phase_keeps_its_sign() -> None:
    t = np.linspace(0, 20 * np.pi, 640, endpoint=False)
    ux = np.sin(t[:, None] - np.array([-0.05, 0.0])[None, :])  # bottom *leads* the top
    tp = TotalPhase().compute(LocalPhase().compute_arrays(t, ux, 1.0, [1.0, 9.0]))
    assert tp.Delta == pytest.approx(-0.05, abs=1e-12)


# --------------------------------------------------------------------------- profiles
def test_velocity_profile_of_a_theory_run() -> None:
    kv, ds = _theory_run(beta=1.0, omega_over_wl=4.0)
    y = ds["y"].values
    vp = VelocityProfile().compute(ds)
    np.testing.assert_allclose(vp.profile, kv.velocity_profile(y, ds.attrs["omega"]), atol=1e-12)
    np.testing.assert_allclose(vp.y_over_Ly, y / kv.Ly)
    assert vp.v_ref == pytest.approx(kv.A * ds.attrs["omega"])
    top = VelocityProfile(normalize="top_bin").compute(ds)
    assert top.profile[-1] == pytest.approx(1.0)
    # without vx_peak the samples of vx at ωt ≡ 0 are used
    alt = VelocityProfile().compute(ds.drop_vars("vx_peak"))
    np.testing.assert_allclose(alt.profile, vp.profile, atol=1e-12)
    assert VelocityProfile(normalize="none").compute(ds).v_ref == 1.0
    assert vp.to_dataset()["profile"].shape == (16,)


def test_a_run_without_transient_leaves_out_its_start_from_rest(packing_factory) -> None:
    """With no transient cycle the first peak instant is t = 0, the packing at rest (v_x = 0
    by construction): the profile is that of the later cycles, and none without them."""
    from foamshear import simulate_oscillatory

    kw = dict(omega=0.4, amplitude=0.8, transient_cycles=0, n_phase=8)
    packing = packing_factory(n_total=80, seed=2)
    run = simulate_oscillatory(packing, cycles=3, **kw).dataset
    assert np.all(run["vx_peak"].values[0] == 0.0) and np.any(run["vx_peak"].values[1] != 0.0)
    vp = VelocityProfile().compute(run)
    later = VelocityProfile().compute(run.isel(cycle=slice(1, None)))
    np.testing.assert_array_equal(vp.profile, later.profile)
    alt = VelocityProfile().compute(run.drop_vars(["vx_peak", "vx_peak_rms"]))
    np.testing.assert_allclose(alt.profile, vp.profile, atol=1e-12)  # the vx samples: the same
    one = simulate_oscillatory(packing, cycles=1, **kw).dataset
    with pytest.raises(ValueError, match="only peak instant measured is t = 0"):
        VelocityProfile().compute(one)


def test_velocity_profile_error_bars_are_the_within_bin_rms() -> None:
    rng = np.random.default_rng(3)
    y = np.array([1.0, 3.0])
    vx = np.array([0.25, 0.75]) + 0.01 * rng.standard_normal((15, 2))
    rms = np.full((15, 2), 0.05)
    vp = VelocityProfile().compute_arrays(y, vx, Ly=4.0, wall_velocity=1.0, vx_peak_rms=rms)
    np.testing.assert_allclose(vp.vx_err, 0.05)
    np.testing.assert_allclose(vp.profile, [0.25, 0.75], atol=0.01)
    assert np.all(vp.vx_sem < 0.01)


def test_profile_shape_on_kelvin_voigt_profiles_matches_the_theory() -> None:
    """Profiles sampled at 16 bin centres and 40 frequencies: ω_d and ω_nl within 2 %."""
    for beta in (0.05, 5.0):
        kv, _ = _theory_run(beta=beta)
        wl = kv.omega_nl_liquid
        omega = np.geomspace(0.3, 30, 40) * wl
        y = (np.arange(16) + 0.5) / 16 * kv.Ly
        prof = kv.velocity_profile(y[None, :], omega[:, None])
        ps = ProfileShape().compute_arrays(omega, y / kv.Ly, prof)
        assert ps.omega_d_status == "ok"
        assert ps.omega_d == pytest.approx(kv.omega_d(), rel=0.02)
        assert ps.omega_nl == pytest.approx(kv.omega_nl(), rel=0.02)
        table = ps.tau_table
        assert list(table["tau"]) == [0.02, 0.05, 0.1]
        assert np.all(np.diff(table["omega_d"]) > 0)
        if beta > 1:
            assert ps.omega_nl < ps.omega_d  # solid-like: bends above the line first


def test_profile_shape_from_velocity_profiles_and_edge_cases() -> None:
    profiles = []
    for w_over in (0.5, 1.0, 2.0, 4.0, 8.0):
        _, ds = _theory_run(beta=0.01, omega_over_wl=w_over)
        profiles.append(VelocityProfile().compute(ds))
    ps = ProfileShape().compute(profiles)
    assert ps.omega.size == 5 and math.isfinite(ps.omega_d)
    assert set(ps.to_dict()) >= {"omega_d", "omega_nl", "tau_table"}
    s = np.linspace(0, 1, 11)
    flat = ProfileShape().compute_arrays([1.0, 2.0], s, [s, s])
    assert math.isnan(flat.omega_d) and flat.omega_d_status == "not reached"
    bent = ProfileShape().compute_arrays([1.0, 2.0], s, [s**3, s**4])
    assert math.isnan(bent.omega_d) and bent.omega_d_status == "exceeded at the lowest omega"
    # interpolation linear in log ω between the bracketing frequencies
    mid = ProfileShape(tau=0.05).compute_arrays([1.0, 4.0], s, [s, s - 0.1 * s * (1 - s) * 4])
    assert mid.omega_d == pytest.approx(2.0, rel=1e-12)
