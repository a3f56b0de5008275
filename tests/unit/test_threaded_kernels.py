"""The threaded kernels (`foamshear._kernels.blocked`) against the serial ones.

The rule they follow: every pair of the list is in a block of bubbles whose forces no other
block of its colour writes, and every sum has an order fixed by the blocks, so the results are
the same bit for bit for any thread count and equal the serial kernels' to round-off.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from foamshear._kernels.blocked import (
    build_pairs_blocked,
    compute_forces_blocked,
    fire_minimize_blocked,
    pair_stress_blocked,
)
from foamshear._kernels.fire import fire_minimize
from foamshear._kernels.forces import compute_forces, pair_stress
from foamshear._kernels.neighbors import build_pairs, build_pairs_threaded
from foamshear._kernels.structs import FireParams, Stress
from foamshear.engine import Engine
from foamshear.engine.engine import THREADED_ABOVE, resolve_threads
from foamshear.model import packing as packing_module
from foamshear.model.packing import BOTTOM, INTERIOR, TOP
from foamshear.model.params import ParameterError
from foamshear.model.potentials import DAMPING_LAWS, damping_law_code
from foamshear.model.protocols import Oscillatory, Steady
from tests.helpers import kernel_params, kernel_state

THREADS = int(numba.config.NUMBA_NUM_THREADS)
many_threads = pytest.mark.skipif(THREADS < 2, reason="numba has a single thread here")


def _config(n: int, seed: int, periodic_y: bool):
    """Random dense disks with random velocities, walls unless periodic in y."""
    rng = np.random.default_rng(seed)
    lx, ly = 3.0 * n**0.5, 2.5 * n**0.5
    diam = rng.choice([1.0, 2.0], n)
    pos = np.column_stack([rng.uniform(0, lx, n), rng.uniform(-ly / 8, 9 * ly / 8, n)])
    roles = np.full(n, INTERIOR, np.int8)
    if not periodic_y:
        roles[pos[:, 1] < 0] = BOTTOM
        roles[pos[:, 1] > ly] = TOP
    hy = 1.25 * ly if periodic_y else 0.0
    return pos, rng.normal(size=(n, 2)), diam, roles, lx, ly, hy


CASES = [(n, seed, py) for n in (200, 3000) for seed in (0, 1) for py in (False, True)]


@pytest.mark.parametrize(("n", "seed", "periodic_y"), CASES)
def test_blocks_colour_the_pairs(n, seed, periodic_y):
    """The same pairs as the serial list; each joins its block and the next one only."""
    pos, vel, diam, roles, lx, ly, hy = _config(n, seed, periodic_y)
    state = kernel_state(pos, vel, diam, roles)
    params = kernel_params(lx, ly, hy)
    serial = build_pairs(state, params, not periodic_y)
    blocked = build_pairs_blocked(state, params, not periodic_y)
    assert set(zip(serial.i.tolist(), serial.j.tolist(), strict=True)) == set(
        zip(blocked.i.tolist(), blocked.j.tolist(), strict=True)
    )
    nb = len(blocked.blocks) - 1
    assert nb > 2
    if periodic_y:
        assert nb % 2 == 0
    assert blocked.blocks[0] == 0 and blocked.blocks[-1] == len(blocked.i)
    owner = np.repeat(np.arange(nb), np.diff(blocked.blocks))
    bi = blocked.block_of[blocked.i.astype(np.int64)]
    bj = blocked.block_of[blocked.j.astype(np.int64)]
    for b_pair, b1, b2 in zip(owner, bi, bj, strict=True):
        written = {b1, b2}
        assert written <= {b_pair, (b_pair + 1) % nb}
    # two blocks of one colour never write the same bubble's block
    for colour in (0, 1):
        seen: set[int] = set()
        for b in range(colour, nb, 2):
            touched = set(bi[owner == b]) | set(bj[owner == b])
            assert not (touched & seen)
            seen |= touched


@pytest.mark.parametrize(("n", "seed", "periodic_y"), CASES)
@pytest.mark.parametrize("law", list(DAMPING_LAWS))
def test_forces_and_stress_equal_the_serial_kernels(n, seed, periodic_y, law):
    pos, vel, diam, roles, lx, ly, hy = _config(n, seed, periodic_y)
    params = kernel_params(lx, ly, hy, damping=2.0, law=int(damping_law_code(law)))
    serial_state = kernel_state(pos, vel, diam, roles)
    serial = build_pairs(serial_state, params, not periodic_y)
    want = compute_forces(serial_state, serial, params, 0.3)
    s_want = Stress(*np.zeros((3, 2, 2)))
    pair_stress(serial_state, serial, params, s_want)
    got_forces = []
    for threads in sorted({1, min(2, THREADS)}):
        numba.set_num_threads(threads)
        state = kernel_state(pos, vel, diam, roles)
        pairs = build_pairs_blocked(state, params, not periodic_y)
        got = compute_forces_blocked(state, pairs, params, 0.3)
        s_got = Stress(*np.zeros((3, 2, 2)))
        pair_stress_blocked(state, pairs, params, s_got)
        scale = np.abs(serial_state.force).max()
        np.testing.assert_allclose(state.force, serial_state.force, rtol=0, atol=1e-12 * scale)
        assert got.n_contacts == want.n_contacts
        for name in ("energy", "dissipation_rate", "wall_force_top_x", "wall_force_bottom_x"):
            a, b = getattr(got, name), getattr(want, name)
            assert a == pytest.approx(b, rel=1e-12, abs=1e-12 * scale)
        assert got.max_pair_energy == want.max_pair_energy  # a max is exact
        for t_got, t_want in zip(s_got, s_want, strict=True):
            np.testing.assert_allclose(t_got, t_want, rtol=1e-11, atol=1e-14)
        got_forces.append(state.force.copy())
    numba.set_num_threads(THREADS)
    for f in got_forces[1:]:  # the thread count changes no bit
        np.testing.assert_array_equal(f, got_forces[0])


def _run(packing, protocol, integrator, threads, steps=1500):
    dt = 0.01 if integrator == "gear" else 0.05
    e = Engine(packing, protocol, dt, integrator=integrator, threads=threads, chunk=100)
    e.run(steps)
    return e


@many_threads
@pytest.mark.parametrize("integrator", ["gear", "verlet"])
@pytest.mark.parametrize("seed", [0, 1])
def test_a_threaded_trajectory_equals_the_serial_one(packing_factory, integrator, seed):
    """A short run: the threaded engine's positions, velocities and stress equal the serial
    engine's to round-off, in the packing's order, and its rebuilds are the same."""
    packing = packing_factory(n_total=320, seed=seed)
    protocol = Oscillatory(amplitude=0.8, omega=0.05)
    serial = _run(packing, protocol, integrator, threads=1)
    threaded = _run(packing, protocol, integrator, threads=2)
    assert threaded.threads == 2 and serial.threads == 1
    np.testing.assert_allclose(threaded.positions, serial.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(threaded.velocities, serial.velocities, rtol=0, atol=1e-9)
    assert threaded.n_rebuilds == serial.n_rebuilds
    m_t, m_s = threaded.measure(), serial.measure()
    np.testing.assert_allclose(m_t.stress_elastic, m_s.stress_elastic, rtol=1e-8, atol=1e-12)
    assert m_t.wall_work == pytest.approx(m_s.wall_work, rel=1e-8)
    # the packing's order: the bottom wall where the packing put it, the interior moved a little
    inner = packing.mask(INTERIOR)
    bottom = packing.mask(BOTTOM)
    start = np.asarray(packing.positions)
    np.testing.assert_array_equal(threaded.positions[bottom], start[bottom])
    moved = np.abs(threaded.positions[inner] - start[inner]).max()
    assert 0 < moved < 1.0


@many_threads
@pytest.mark.parametrize("integrator", ["gear", "verlet"])
def test_threaded_runs_are_bit_identical_for_any_thread_count(packing_factory, integrator):
    packing = packing_factory(n_total=320, seed=1)
    protocol = Steady(shear_rate=1e-3, ly=packing.ly)
    first = _run(packing, protocol, integrator, threads=2)
    again = _run(packing, protocol, integrator, threads=2)
    np.testing.assert_array_equal(first.positions, again.positions)
    # the threaded kernels on one thread (the engine chose them at construction; `run` then
    # sets numba's thread count from this private field): the same bits
    one = Engine(packing, protocol, 0.01 if integrator == "gear" else 0.05,
                 integrator=integrator, threads=2, chunk=100)  # fmt: skip
    one._threads = 1
    try:
        one.run(1500)
    finally:
        numba.set_num_threads(THREADS)
    np.testing.assert_array_equal(one.positions, first.positions)
    serial = _run(packing, protocol, integrator, threads=1)
    assert not np.array_equal(serial.positions, first.positions)  # round-off apart
    np.testing.assert_allclose(serial.positions, first.positions, rtol=0, atol=1e-9)


def test_thread_count_is_validated_and_chosen_by_size():
    assert resolve_threads(None, THREADED_ABOVE - 1) == 1
    assert resolve_threads(None, THREADED_ABOVE) == 0  # threaded, numba's thread count
    assert resolve_threads(1, 10) == 1
    for bad in (0, -1, THREADS + 1, 1.5, True):
        with pytest.raises(ParameterError, match="threads"):
            resolve_threads(bad, 10)


@pytest.mark.parametrize("seed", [0, 3])
def test_threaded_fire_reaches_a_minimum_whatever_the_thread_count(seed):
    rng = np.random.default_rng(seed)
    n = 400
    lx = hy = 20.0
    diam = rng.choice([1.0, 2.0], n)
    start = np.ascontiguousarray(np.column_stack([rng.uniform(0, lx, n), rng.uniform(0, hy, n)]))
    fire = FireParams(lx=lx, hy=hy, skin=0.4, ftol=1e-10, max_steps=200_000, dt0=0.02,
                      dt_max=0.5)  # fmt: skip
    results = []
    for threads in sorted({1, min(2, THREADS)}):
        numba.set_num_threads(threads)
        pos = start.copy()
        res = fire_minimize_blocked(pos, diam, fire)
        assert res.fmax < 1e-10 and res.energy > 0
        results.append((pos, res))
    numba.set_num_threads(THREADS)
    for pos, res in results[1:]:
        np.testing.assert_array_equal(pos, results[0][0])
        assert res == results[0][1]
    # a minimum for the serial kernels too: their FIRE stops at once
    pos = results[0][0].copy()
    again = fire_minimize(pos, diam, fire)
    assert again.n_steps == 0 and again.fmax < 1e-10


def test_large_packings_use_the_threaded_fire(monkeypatch):
    """Above LARGE_PACKING: the threaded FIRE, a converged packing, the same for any thread
    count (the threshold lowered so that the test is quick)."""
    monkeypatch.setattr(packing_module, "LARGE_PACKING", 100)
    made = []
    for threads in sorted({1, min(2, THREADS)}):
        numba.set_num_threads(threads)
        made.append(packing_module.make_packing(n_total=320, seed=2))
    numba.set_num_threads(THREADS)
    p = made[0]
    assert p.attrs["residual_force"] < 1e-10 and p.attrs["energy"] > 0
    assert p.n_total == 320 and set(np.unique(p.roles)) == {BOTTOM, INTERIOR, TOP}
    for q in made[1:]:
        np.testing.assert_array_equal(q.positions, p.positions)
    monkeypatch.setattr(packing_module, "LARGE_PACKING", 8192)
    default = packing_module.make_packing(n_total=320, seed=2)
    assert not np.array_equal(default.positions, p.positions)  # the other algorithm


@many_threads
def test_reorder_keeps_the_packing_order_and_restarts_bit_for_bit(packing_factory):
    packing = packing_factory(n_total=320, seed=1)
    protocol = Steady(shear_rate=2e-3, ly=packing.ly)

    def engine():
        return Engine(packing, protocol, 0.01, threads=2, chunk=100, rebuild_every=500)

    plain, sorted_ = engine(), engine()
    plain.run(3000)
    sorted_.run(3000)
    before = sorted_.positions
    order = sorted_.memory_order
    sorted_.reorder()
    assert not np.array_equal(sorted_.memory_order, order)  # bubbles moved: a new order
    np.testing.assert_array_equal(sorted_.positions, before)  # outputs: the packing's order
    np.testing.assert_array_equal(sorted_.velocities, plain.velocities)
    # memory order = interior in 2σ strips by x at the current positions
    inner = sorted_.memory_order[: sorted_.state.n_interior]
    strips = np.floor(before[inner, 1] / 2.0)
    assert np.all(np.diff(strips) >= 0)
    sorted_.run(1000)  # to a rebuild_every step: a snapshot there resumes bit for bit
    plain.run(1000)
    np.testing.assert_allclose(sorted_.positions, plain.positions, rtol=0, atol=1e-9)
    snap = sorted_.snapshot()
    resumed = engine()
    resumed.restore(snap)
    np.testing.assert_array_equal(resumed.memory_order, sorted_.memory_order)
    sorted_.run(2000)
    resumed.run(2000)
    np.testing.assert_array_equal(resumed.positions, sorted_.positions)


@many_threads
def test_a_threaded_engine_sorts_itself_after_many_rebuilds(packing_factory, monkeypatch):
    from foamshear.engine import engine as engine_module

    monkeypatch.setattr(engine_module, "REORDER_REBUILDS", 3)
    packing = packing_factory(n_total=320, seed=0)
    e = Engine(packing, Steady(shear_rate=5e-3, ly=packing.ly), 0.01, threads=2, chunk=100)
    start = e.memory_order
    e.run(4000)
    assert e.n_rebuilds >= 3
    assert e._sorted_at > 0 and not np.array_equal(e.memory_order, start)
    serial = Engine(packing, Steady(shear_rate=5e-3, ly=packing.ly), 0.01, threads=1, chunk=100)
    serial.run(4000)
    np.testing.assert_allclose(e.positions, serial.positions, rtol=0, atol=1e-8)


@pytest.mark.parametrize("n", [3000, 9000])
@pytest.mark.parametrize("periodic_y", [False, True])
def test_the_threaded_list_build_is_the_serial_one(n, periodic_y):
    """The cell scan, the pair table and (above `CONTACTS_FIRST_ABOVE`) the order, each in
    parallel runs: the serial list bit for bit, for any thread count."""
    pos, vel, diam, roles, lx, ly, hy = _config(n, 2, periodic_y)
    state = kernel_state(pos, vel, diam, roles)
    params = kernel_params(lx, ly, hy)
    want = build_pairs(state, params, not periodic_y)
    for threads in sorted({1, min(2, THREADS)}):
        numba.set_num_threads(threads)
        got = build_pairs_threaded(state, params, not periodic_y)
        for name in ("i", "j", "shift", "sigma", "inv_sigma", "ref", "walls"):
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    numba.set_num_threads(THREADS)


@pytest.mark.parametrize(("n", "seed", "periodic_y"), CASES)
def test_the_listed_walls_are_those_in_a_pair(n, seed, periodic_y):
    """``PairList.walls``: every wall bubble of some pair, by its index in the count over the
    top then the bottom wall, ascending, in both builds."""
    pos, vel, diam, roles, lx, ly, hy = _config(n, seed, periodic_y)
    state = kernel_state(pos, vel, diam, roles)
    params = kernel_params(lx, ly, hy)
    walls = np.concatenate([state.top, state.bottom]).astype(np.int64)
    for pairs in (build_pairs(state, params, not periodic_y),
                  build_pairs_blocked(state, params, not periodic_y)):  # fmt: skip
        paired = set(pairs.i.tolist()) | set(pairs.j.tolist())
        want = [k for k, i in enumerate(walls.tolist()) if i in paired]
        assert pairs.walls.tolist() == want
        if n > 1000 and not periodic_y:  # the walls' far rows touch nothing
            assert 0 < len(want) < len(walls) / 2


def _wall_sum(force: np.ndarray, rows: np.ndarray) -> float:
    """Σ force[rows, 0] added one by one, in order (the threaded kernels' order)."""
    total = 0.0
    for f in force[rows, 0].tolist():
        total += f
    return total


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("integrator", ["gear", "verlet"])
def test_a_call_ends_with_every_wall_in_place(packing_factory, integrator, threads):
    """The steps place only the listed walls; the state a call leaves is whole: every top-wall
    bubble at its start moved by the wall's x_b, with the wall's velocity, the bottom at rest
    where it started, no force on a wall bubble outside the list, the full wall-force sums."""
    if threads > THREADS:
        pytest.skip("numba has a single thread here")
    packing = packing_factory(n_total=320, seed=0)
    protocol = Steady(shear_rate=1e-2, ly=packing.ly)
    for steps in (250, 130, 330):  # calls that end between two builds
        e = _run(packing, protocol, integrator, threads, steps=steps)
        assert e.n_rebuilds > 0
        start = np.asarray(packing.positions)
        top, bottom = packing.mask(TOP), packing.mask(BOTTOM)
        shifted = start[top] + [e.wall_position, 0.0]
        np.testing.assert_allclose(e.positions[top], shifted, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(e.positions[bottom], start[bottom])
        vb = protocol.velocity(e.time)
        np.testing.assert_allclose(e.velocities[top], np.tile([vb, 0.0], (top.sum(), 1)),
                                   rtol=1e-14)  # fmt: skip
        np.testing.assert_array_equal(e.velocities[bottom], 0.0)
        st, pairs = e.state, e._pairs
        walls = np.concatenate([st.top, st.bottom]).astype(np.int64)
        unlisted = np.setdiff1d(walls, walls[pairs.walls.astype(np.int64)])
        assert len(unlisted) > 0
        np.testing.assert_array_equal(st.force[unlisted], 0.0)
        want = _wall_sum(st.force, st.top.astype(np.int64))
        if e.threaded:
            assert e._obs.wall_force_top_x == want
        else:
            assert e._obs.wall_force_top_x == pytest.approx(want, rel=1e-12)
