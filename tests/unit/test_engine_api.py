"""The public `Engine`: observers at their trigger steps, runs that split exactly, stop requests,
snapshots, and measurements that agree with the kernels' NumPy twins."""

from __future__ import annotations

import numpy as np
import pytest

from foamshear.engine import At, Engine, Measurement, Periodic, SimulationError
from foamshear.engine.engine import bin_members
from foamshear.model import _reference as ref
from foamshear.model.observables import make_bins
from foamshear.model.packing import BOTTOM, INTERIOR, TOP
from foamshear.model.params import ParameterError
from foamshear.model.protocols import Fixed, Oscillatory, Steady

DT = 0.01


@pytest.fixture
def engine_factory(small_packing):
    def make(integrator: str = "gear", chunk: int = 5, **kw) -> Engine:
        protocol = kw.pop("protocol", Oscillatory(amplitude=0.8, omega=0.3))
        return Engine(small_packing, protocol, DT, integrator=integrator, chunk=chunk, **kw)

    return make


def _same_state(a: Engine, b: Engine) -> bool:
    return (
        a.step == b.step
        and np.array_equal(a.positions, b.positions)
        and np.array_equal(a.velocities, b.velocities)
        and all(np.array_equal(x, b.snapshot()[k]) for k, x in a.snapshot().items())
    )


def test_observers_are_called_exactly_at_their_trigger_steps(engine_factory):
    eng = engine_factory(chunk=5)
    calls: dict[str, list[int]] = {"periodic": [], "at": [], "every": []}
    eng.attach(lambda e: calls["periodic"].append(e.step), Periodic(15, start=10, stop=80))
    eng.attach(lambda e: calls["at"].append(e.step), At([95, 5, 20, 20, 500]))
    eng.attach(lambda e: calls["every"].append(e.step), Periodic(5))
    assert eng.run(100) == 100 and eng.step == 100
    assert calls["periodic"] == [10, 25, 40, 55, 70]
    assert calls["at"] == [5, 20, 95]
    assert calls["every"] == list(range(5, 101, 5))  # steps in (start, end]: not step 0
    calls["every"].clear()
    eng.run(10, observe_start=True)  # the start step too
    assert calls["every"] == [100, 105, 110]


def test_observers_are_called_in_attachment_order_at_a_shared_step(engine_factory):
    eng = engine_factory(chunk=10)
    seen: list[tuple[str, int]] = []
    eng.attach(lambda e: seen.append(("a", e.step)), Periodic(20))
    eng.attach(lambda e: seen.append(("b", e.step)), Periodic(10))
    eng.run(40)
    assert seen == [("b", 10), ("a", 20), ("b", 20), ("b", 30), ("a", 40), ("b", 40)]


def test_a_trigger_off_the_chunk_grid_is_refused(engine_factory):
    eng = engine_factory(chunk=10)
    with pytest.raises(ValueError, match="not a multiple of chunk=10"):
        eng.attach(lambda e: None, Periodic(15))
    with pytest.raises(ValueError, match="not a multiple of chunk=10"):
        eng.attach(lambda e: None, At([20, 35]))
        eng.run(40)


@pytest.mark.parametrize("integrator", ["gear", "verlet"])
@pytest.mark.parametrize("protocol", [Oscillatory(amplitude=0.8, omega=0.3), Steady(0.05, 24.0)])
def test_run_a_then_b_is_run_a_plus_b_bit_for_bit(engine_factory, integrator, protocol):
    whole = engine_factory(integrator, chunk=10, protocol=protocol)
    whole.run(300)
    split = engine_factory(integrator, chunk=10, protocol=protocol)
    split.run(70)  # ends on the chunk grid
    split.run(230)
    assert _same_state(whole, split)
    watched = engine_factory(integrator, chunk=10, protocol=protocol)
    watched.attach(lambda e: e.measure(), Periodic(20))  # observers do not move the trajectory
    watched.run(300)
    assert _same_state(whole, watched)


def test_a_stop_request_ends_the_run_at_a_chunk_boundary(engine_factory):
    whole = engine_factory(chunk=10)
    whole.run(200)

    eng = engine_factory(chunk=10)
    stopper = eng.attach(lambda e: e.step == 60 and e.stop(), Periodic(10))
    seen: list[int] = []
    eng.attach(lambda e: seen.append(e.step), Periodic(10))
    assert eng.run(200) == 60 and eng.step == 60
    assert seen[-1] == 60  # the boundary's later observers were called before the run ended
    eng.detach(stopper)
    eng.stop()  # a request between runs ends the next one at its start
    assert eng.run(140) == 0
    assert eng.run(140) == 140
    assert _same_state(whole, eng)  # and the stopped run continues exactly

    other = engine_factory(chunk=10)
    other.attach(lambda e: e.stop(), At([30]))
    assert other.run(100) == 30


def test_per_cycle_stepping_and_snapshot_restore_are_exact(small_packing):
    protocol = Oscillatory(amplitude=0.8, omega=1.0)
    spc, sps = 640, 40
    dt = protocol.period / spc

    def make() -> Engine:
        return Engine(small_packing, protocol, dt, chunk=sps, rebuild_every=spc)

    whole = make()
    assert whole.steps_per_cycle == spc
    assert whole.run_cycles(3) == 3 and whole.cycle == 3 and whole.step == 3 * spc
    first = make()
    first.run_cycles(1)
    saved = first.snapshot()
    resumed = make()
    resumed.restore(saved)
    assert resumed.run_cycles(2) == 2
    assert _same_state(whole, resumed)
    inside = make()
    inside.run(sps)
    with pytest.raises(ValueError, match="cycle boundary"):
        inside.run_cycles(1)
    odd = Engine(small_packing, protocol, 0.0123, chunk=1)
    assert odd.steps_per_cycle is None
    with pytest.raises(ValueError, match="whole number of steps"):
        odd.run_cycles(1)


def test_measure_agrees_with_the_numpy_twins(small_packing, engine_factory):
    for law in ("contact", "contact-normal", "reservoir"):
        eng = engine_factory(chunk=25, damping=1.5, damping_law=law)
        eng.run(50)
        bins = make_bins(small_packing.ly, 4.0)
        m = eng.measure(bins)
        assert isinstance(m, Measurement) and m.step == 50 and m.time == pytest.approx(50 * DT)
        pos, vel = eng.positions, eng.velocities
        p = small_packing
        vb = float(eng.protocol.velocity(eng.time))
        args = (pos, vel, np.asarray(p.diameters), np.asarray(p.roles), p.lx, 0.0, p.ly, 1.5, law)
        twin = ref.forces(*args, v_wall=vb)
        assert m.energy_elastic == pytest.approx(twin["energy"], rel=1e-10)
        assert m.n_contacts == twin["n_contacts"]
        assert m.dissipation_rate == pytest.approx(twin["dissipation_rate"], rel=1e-10)
        np.testing.assert_allclose(m.wall_force_top, twin["wall_force_top"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(m.wall_force_bottom, twin["wall_force_bottom"], atol=1e-12)
        stress = ref.pair_stress(
            pos, vel, np.asarray(p.diameters), np.asarray(p.roles), p.lx, p.ly, 1.5, law
        )
        if law == "reservoir":  # the drag is a body force: no pair damping stress
            stress[1] = 0.0
        for k, got in enumerate((m.stress_elastic, m.stress_dissipative, m.stress_kinetic)):
            np.testing.assert_allclose(got, stress[k], rtol=1e-9, atol=1e-14)
        inner = np.asarray(p.roles) == INTERIOR
        assert m.energy_kinetic == pytest.approx(0.5 * np.sum(vel[inner] ** 2), rel=1e-12)
        rows = ref.bin_stats(pos, np.asarray(p.positions), vel, bin_members(p, bins), bins.n_bins)
        for k, got in enumerate((m.ux, m.ux_rms, m.vx, m.vx_rms)):
            np.testing.assert_allclose(got, rows[k], rtol=1e-9, atol=1e-12)
        assert eng.measure().ux is None  # no bins, no profiles
        assert m.wall_work == eng.measure().wall_work  # measuring does not integrate


def test_state_properties_are_in_the_packing_order(small_packing, engine_factory):
    eng = engine_factory()
    p = small_packing
    inner = np.asarray(p.roles) == INTERIOR
    np.testing.assert_array_equal(eng.positions[inner], np.asarray(p.positions)[inner])
    eng.run(100)
    assert eng.time == pytest.approx(100 * DT)
    top = np.asarray(p.roles) == TOP
    x_b = eng.wall_position
    np.testing.assert_allclose(eng.positions[top, 0], np.asarray(p.positions)[top, 0] + x_b)
    np.testing.assert_allclose(eng.velocities[top, 0], float(eng.protocol.velocity(eng.time)))
    bottom = np.asarray(p.roles) == BOTTOM
    np.testing.assert_array_equal(eng.velocities[bottom], 0.0)
    np.testing.assert_array_equal(eng.state.pos[np.argsort(eng.memory_order)], eng.positions)


def test_set_state_starts_from_the_given_velocities(small_packing):
    eng = Engine(small_packing, Fixed(), DT, damping=0.0, chunk=10)
    vel = np.zeros((small_packing.n_total, 2))
    vel[np.asarray(small_packing.roles) == INTERIOR, 0] = 0.01
    eng.set_state(small_packing.positions, vel)
    m = eng.measure()
    n_int = small_packing.n_interior
    assert m.energy_kinetic == pytest.approx(0.5 * n_int * 0.01**2, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"damping": -1.0}, "^damping: "),
        ({"damping_law": "magic"}, "^damping_law: "),
        ({"integrator": "euler"}, "^integrator: "),
        ({"chunk": 0}, "^chunk: "),
        ({"chunk": 10, "rebuild_every": 15}, "^rebuild_every: must be a multiple of chunk=10"),
    ],
)
def test_bad_engine_parameters_are_one_line(small_packing, kwargs, match):
    with pytest.raises(ParameterError, match=match) as info:
        Engine(small_packing, Fixed(), DT, **kwargs)
    assert "\n" not in str(info.value)
    with pytest.raises(ParameterError, match=r"^dt: "):
        Engine(small_packing, Fixed(), 0.0)


def test_a_blow_up_stops_the_run_with_the_failing_step(small_packing):
    eng = Engine(small_packing, Oscillatory(amplitude=40.0, omega=0.5), DT, chunk=50)
    seen: list[int] = []
    eng.attach(lambda e: seen.append(e.step), Periodic(50))
    with pytest.raises(SimulationError, match="blew up at t="):
        eng.run(10_000)
    assert 0 < eng.step < 10_000 and (not seen or seen[-1] < eng.step)


def test_a_stop_from_a_signal_handler_ends_on_the_grid(engine_factory):
    """What the command line's Ctrl-C handler does: ``engine.stop()`` from a signal handler."""
    import signal

    eng = engine_factory(chunk=10)
    old = signal.signal(signal.SIGALRM, lambda signum, frame: eng.stop())
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.3)
        done = eng.run(10_000_000)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert 0 < done < 10_000_000 and done % 10 == 0 and eng.step == done
    eng.measure()  # a consistent state: it measures and runs on
    assert eng.run(10) == 10


def test_a_run_too_long_to_answer_a_signal_is_refused(small_packing):
    """Signals are handled between kernel calls: a run of more than MAX_RUN_STEPS steps is
    refused with its length, before anything is written (the length scales as 1/ω and 1/γ̇)."""
    from foamshear import simulate_oscillatory, simulate_steady
    from foamshear.engine.timestep import MAX_RUN_STEPS
    from foamshear.model.params import ParameterError

    with pytest.raises(ParameterError, match=r"omega: 1e-12 .* needs [0-9.]+e\+1[5-7] steps"):
        simulate_oscillatory(small_packing, omega=1e-12)
    with pytest.raises(ParameterError, match="shear_rate: 1e-30"):
        simulate_steady(small_packing, shear_rate=1e-30)
    assert MAX_RUN_STEPS >= 10**10  # the paper's longest runs are ~10⁸ steps
