"""The engine's contract: reproducibility, restarts, samples on the period, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from foamshear.engine import (
    DT_SAFETY,
    Run,
    SimulationError,
    default_dt,
    simulate_oscillatory,
    simulate_steady,
)
from foamshear.model.packing import Packing, make_packing


def test_same_seed_same_packing_and_run():
    a = make_packing(n_total=120, seed=7)
    b = make_packing(n_total=120, seed=7)
    c = make_packing(n_total=120, seed=8)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)
    assert a.attrs["residual_force"] < 1e-10
    ra = simulate_oscillatory(a, omega=0.2, cycles=1, transient_cycles=0, n_phase=8)
    rb = simulate_oscillatory(b, omega=0.2, cycles=1, transient_cycles=0, n_phase=8)
    np.testing.assert_array_equal(ra.final_positions, rb.final_positions)


def test_packing_roles_and_fraction(small_packing):
    p = small_packing
    y = p.positions[:, 1]
    assert np.all(y[p.roles == 0] < 0)
    assert np.all(y[p.roles == 2] > p.ly)
    assert np.all((y[p.roles == 1] >= 0) & (y[p.roles == 1] <= p.ly))
    assert p.phi == pytest.approx(0.86, rel=1e-12)
    assert p.attrs["residual_force"] < 1e-10


def test_packing_gsd_round_trip(tmp_path, small_packing):
    import gsd.hoomd

    path = small_packing.save(tmp_path / "p.gsd")
    back = Packing.load(path)
    np.testing.assert_array_equal(back.positions, small_packing.positions)
    np.testing.assert_array_equal(back.roles, small_packing.roles)
    assert back.box == small_packing.box
    with gsd.hoomd.open(path, "r") as f:  # what OVITO and freud read
        frame = f[0]
        assert frame.configuration.dimensions == 2
        assert list(frame.particles.types) == ["bottom", "interior", "top"]
        half = np.array(frame.configuration.box[:2]) / 2
        assert np.all(np.abs(frame.particles.position[:, :2]) <= half + 1e-3)


def test_samples_fall_on_the_period(small_packing):
    run = simulate_oscillatory(small_packing, omega=0.3, cycles=2, transient_cycles=1, n_phase=16)
    ds = run.dataset
    period = 2 * np.pi / 0.3
    assert ds.attrs["steps_per_period"] % 16 == 0
    assert ds.attrs["dt"] * ds.attrs["steps_per_period"] == pytest.approx(period, rel=1e-14)
    np.testing.assert_allclose(ds.time.values[::16], (1 + np.arange(2)) * period, rtol=1e-12)
    np.testing.assert_allclose(ds.wall_vx.values[::16], 0.8 * 0.3, rtol=1e-9)
    np.testing.assert_array_equal(ds.vx_peak.values, ds.vx.values[::16])


def test_restart_is_bit_identical(tmp_path, small_packing):
    kw = dict(omega=0.3, cycles=3, transient_cycles=1, n_phase=8)
    whole = simulate_oscillatory(small_packing, **kw).dataset
    ckpt = tmp_path / "ckpt.npz"
    calls = {"n": 0}

    def kill_midway(done, total):
        calls["n"] += 1
        if done > 0.6 * total:
            raise KeyboardInterrupt  # stands for a killed process

    with pytest.raises(KeyboardInterrupt):
        simulate_oscillatory(small_packing, checkpoint=ckpt, progress=kill_midway, **kw)
    assert ckpt.is_file()
    resumed = simulate_oscillatory(small_packing, checkpoint=ckpt, **kw).dataset
    for name in ("ux", "vx", "stress_elastic", "final_positions", "final_velocities", "wall_work"):
        np.testing.assert_array_equal(resumed[name].values, whole[name].values)


def test_run_save_load(tmp_path, small_packing):
    run = simulate_oscillatory(small_packing, omega=0.3, cycles=1, transient_cycles=0, n_phase=8)
    run.save(tmp_path / "r")
    back = Run.load(tmp_path / "r")
    xr.testing.assert_identical(back.dataset, run.dataset)
    assert back.parameters["omega"] == 0.3
    assert "foamshear_version" in back.parameters


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"phi": 0.0}, "phi"),
        ({"phi": 1.2}, "phi"),
        ({"phi": 0.5}, "unjammed"),
        ({"n_total": 10}, "n_total"),
    ],
)
def test_bad_packing_parameters(kwargs, match):
    base = {"n_total": 120, "seed": 0}
    with pytest.raises(ValueError, match=match):
        make_packing(**{**base, **kwargs})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"omega": 0.0}, "omega"),
        ({"omega": -1.0}, "omega"),
        ({"amplitude": 0.0}, "amplitude"),
        ({"damping": -2.0}, "damping"),
        ({"dt": 0.5}, "unstable"),
        ({"integrator": "euler"}, "integrator"),
        ({"damping_law": "magic"}, "damping_law"),
        ({"cycles": 0}, "cycles"),
    ],
)
def test_bad_run_parameters(small_packing, kwargs, match):
    base = {"omega": 0.1}
    with pytest.raises(ValueError, match=match) as info:
        simulate_oscillatory(small_packing, **{**base, **kwargs})
    assert "\n" not in str(info.value)


def test_bad_steady_parameters(small_packing):
    with pytest.raises(ValueError, match="shear_rate"):
        simulate_steady(small_packing, shear_rate=0.0)


def test_default_dt_is_the_step_runs_take(small_packing):
    osc = simulate_oscillatory(small_packing, omega=0.4, cycles=1, transient_cycles=0, n_phase=8)
    steady = simulate_steady(small_packing, shear_rate=0.05, strain=0.05, min_time=1.0, n_samples=4)
    dt_osc = default_dt(small_packing, protocol="oscillatory")
    dt_steady = default_dt(small_packing, protocol="steady")
    # a run divides its sample interval into whole steps no longer than the default
    assert dt_osc * (1 - 0.2) < osc.dataset.attrs["dt"] <= dt_osc * (1 + 1e-12)
    assert dt_steady * (1 - 0.2) < steady.dataset.attrs["dt"] <= dt_steady * (1 + 1e-12)
    ratio = DT_SAFETY["steady"] / DT_SAFETY["oscillatory"]
    assert dt_steady / dt_osc == pytest.approx(ratio, rel=1e-12)
    assert default_dt(small_packing, damping=4.0) < dt_osc  # stiffer damping, smaller step
    with pytest.raises(ValueError, match="protocol='creep' is not known; allowed: oscillatory"):
        default_dt(small_packing, protocol="creep")


def test_unreadable_packing_file(tmp_path):
    bad = tmp_path / "bad.gsd"
    bad.write_bytes(b"not a gsd file at all")
    with pytest.raises(ValueError, match="not a readable GSD"):
        Packing.load(bad)
    with pytest.raises(ValueError, match="does not exist"):
        Packing.load(tmp_path / "missing.gsd")


def test_runaway_overlap_stops_with_clear_error():
    pos = np.array([[5.0, 5.0], [5.05, 5.0], [2.0, -3.0], [2.0, 13.0]])
    packing = Packing(pos, np.ones(4), np.array([1, 1, 0, 2], np.int8), (20.0, 10.0))
    with pytest.raises(SimulationError, match="blew up"):
        simulate_oscillatory(packing, omega=0.5, cycles=1, transient_cycles=0, dt=0.01)


def test_blow_up_stops_within_the_failing_step(small_packing, tmp_path):
    """A drive far too fast for soft bubbles: the kernel stops at the step that fails."""
    ckpt = tmp_path / "c.npz"
    with pytest.raises(SimulationError, match="blew up at t=") as info:
        simulate_oscillatory(small_packing, omega=0.5, amplitude=40.0, cycles=1,
                             transient_cycles=0, n_phase=8, checkpoint=ckpt)  # fmt: skip
    t_fail = float(str(info.value).split("t=")[1].split()[0].rstrip(":"))
    assert t_fail < 2 * np.pi / 0.5 / 8  # before the end of the first sample interval
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("integrator", "dt"), [("verlet", 0.05), ("gear", 0.01)])
def test_a_sheared_list_lives_in_the_shear_frame(small_packing, integrator, dt):
    """Steady shear to γ = 0.2: the list is rebuilt on the bubbles' motion relative to the
    shear, not on the wall's: far fewer rebuilds than the wall's travel over half the skin
    (the plain rule's least count)."""
    from foamshear.engine import Engine
    from foamshear.engine.engine import SKIN
    from foamshear.model.protocols import Steady

    p = small_packing
    e = Engine(p, Steady(shear_rate=1e-3, ly=p.ly), dt, integrator=integrator, threads=1)
    e.run(round(0.2 / 1e-3 / dt))
    plain = e.wall_position / (0.5 * SKIN)
    assert plain > 20
    assert 0 < e.n_rebuilds < plain / 3
