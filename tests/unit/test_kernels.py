"""The numba kernels agree with their NumPy twins over several N and seeds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from foamshear._kernels.forces import compute_forces, observe, pair_stress
from foamshear._kernels.neighbors import (
    CONTACTS_FIRST_ABOVE,
    CONTACTS_FIRST_SEGMENT,
    build_pairs,
)
from foamshear._kernels.sampling import bin_stats
from foamshear._kernels.structs import BinStats, Stress
from foamshear.model import _reference as ref
from foamshear.model.packing import BOTTOM, INTERIOR, TOP
from foamshear.model.potentials import DAMPING_LAWS
from tests.helpers import kernel_params, kernel_state


def _random_config(n: int, seed: int, periodic_y: bool, box: tuple[float, float] | None = None):
    """Random dense disks (many overlaps; ``box`` (L_x, L_y) [σ], by default dense), in a memory
    order of 2σ strips, with walls unless periodic in y."""
    rng = np.random.default_rng(seed)
    lx, ly = box or (12.0 + 0.1 * n**0.5, 10.0 + 0.1 * n**0.5)
    diam = rng.choice([1.0, 2.0], n)
    pos = np.column_stack([rng.uniform(-3, lx + 3, n), rng.uniform(-ly / 8, 9 * ly / 8, n)])
    order = np.lexsort((pos[:, 0], np.floor(pos[:, 1] / 2.0)))
    pos, diam = pos[order], diam[order]
    vel = rng.normal(size=(n, 2))
    roles = np.full(n, INTERIOR, np.int8)
    if not periodic_y:
        roles[pos[:, 1] < 0] = BOTTOM
        roles[pos[:, 1] > ly] = TOP
    hy = 1.25 * ly if periodic_y else 0.0
    return pos, vel, diam, roles, lx, ly, hy


CASES = [(n, seed, py) for n in (30, 200, 700) for seed in (0, 1) for py in (False, True)]


@pytest.mark.parametrize(("n", "seed", "periodic_y"), CASES)
def test_pair_list_equals_brute_force(n, seed, periodic_y):
    pos, vel, diam, roles, lx, ly, hy = _random_config(n, seed, periodic_y)
    state = kernel_state(pos, vel, diam, roles)
    pairs = build_pairs(state, kernel_params(lx, ly, hy), not periodic_y)
    got = set(zip(pairs.i.tolist(), pairs.j.tolist(), strict=True))
    assert len(got) == len(pairs.i)  # no duplicates
    # unsigned indices: the force loop's indexing carries no negative-index wraparound test
    assert pairs.i.dtype == pairs.j.dtype == np.uint32
    assert got == ref.pairs_within(pos, diam, roles, lx, hy, 0.4, not periodic_y)
    # the pair table: σ_ij, 1/σ_ij, image offsets that give the minimum-image separation
    i, j = pairs.i.astype(np.int64), pairs.j.astype(np.int64)
    np.testing.assert_array_equal(pairs.sigma, 0.5 * (diam[i] + diam[j]))
    np.testing.assert_array_equal(pairs.inv_sigma, 1.0 / pairs.sigma)
    d = pos[i] - pos[j] - pairs.shift
    assert np.all(np.abs(d[:, 0]) <= 0.5 * lx + 1e-12)
    if periodic_y:
        assert np.all(np.abs(d[:, 1]) <= 0.5 * hy + 1e-12)
    else:
        assert not np.any(pairs.shift[:, 1])
    np.testing.assert_array_equal(pairs.ref, pos)


@pytest.mark.parametrize(("n", "seed", "periodic_y"), CASES)
@pytest.mark.parametrize("law", list(DAMPING_LAWS))
def test_forces_equal_numpy_twin(n, seed, periodic_y, law):
    pos, vel, diam, roles, lx, ly, hy = _random_config(n, seed, periodic_y)
    b, v_wall = 1.7, 0.3
    state = kernel_state(pos, vel, diam, roles)
    params = kernel_params(lx, ly, hy, damping=b, law=DAMPING_LAWS[law])
    obs = compute_forces(state, build_pairs(state, params, True), params, v_wall)
    twin = ref.forces(pos, vel, diam, roles, lx, hy, ly, b, law, v_wall)
    np.testing.assert_allclose(state.force, twin["force"], rtol=1e-12, atol=1e-12)
    assert obs.energy == pytest.approx(twin["energy"], rel=1e-12, abs=1e-14)
    assert obs.n_contacts == twin["n_contacts"]
    assert obs.dissipation_rate == pytest.approx(twin["dissipation_rate"], rel=1e-11, abs=1e-12)
    top, bottom = twin["wall_force_top"], twin["wall_force_bottom"]
    np.testing.assert_allclose(
        [obs.wall_force_top_x, obs.wall_force_top_y], top, rtol=1e-11, atol=1e-12
    )
    np.testing.assert_allclose(
        [obs.wall_force_bottom_x, obs.wall_force_bottom_y], bottom, rtol=1e-11, atol=1e-12
    )
    assert obs.wall_power == -v_wall * obs.wall_force_top_x
    assert 0.0 <= obs.max_pair_energy <= obs.energy


@pytest.mark.parametrize(("n", "seed"), [(30, 0), (200, 1), (700, 2)])
@pytest.mark.parametrize("law", ["contact", "contact-normal"])
def test_stress_equals_numpy_twin(n, seed, law):
    pos, vel, diam, roles, lx, ly, _hy = _random_config(n, seed, False)
    state = kernel_state(pos, vel, diam, roles)
    params = kernel_params(lx, ly, 0.0, damping=1.3, law=DAMPING_LAWS[law])
    out = np.full((3, 2, 2), np.nan)
    pair_stress(state, build_pairs(state, params, True), params, Stress(*out))
    twin = ref.pair_stress(pos, vel, diam, roles, lx, ly, 1.3, law)
    np.testing.assert_allclose(out, twin, rtol=1e-11, atol=1e-13)


def test_observe_is_forces_and_stress():
    pos, vel, diam, roles, lx, ly, _hy = _random_config(200, 4, False)
    params = kernel_params(lx, ly, 0.0, damping=1.1)
    a, b = kernel_state(pos, vel, diam, roles), kernel_state(pos, vel, diam, roles)
    pairs = build_pairs(a, params, True)
    sa, sb = np.zeros((3, 2, 2)), np.zeros((3, 2, 2))
    obs_a = compute_forces(a, pairs, params, 0.2)
    pair_stress(a, pairs, params, Stress(*sa))
    obs_b = observe(b, pairs, params, 0.2, Stress(*sb))
    # The same sums; under the kernels' ``reassoc`` flag the compiler may order a reduction
    # differently once compute_forces is inlined into observe (seen on another CPU: the last
    # two digits of a wall force), so floats agree to round-off, integers exactly.
    assert obs_a.n_contacts == obs_b.n_contacts
    np.testing.assert_allclose(np.array(obs_a, float), np.array(obs_b, float), rtol=1e-12)
    scale = np.abs(a.force).max()
    np.testing.assert_allclose(a.force, b.force, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(sa, sb, rtol=0, atol=1e-12 * np.abs(sa).max())


@pytest.mark.parametrize(("n", "seed"), [(50, 0), (500, 3)])
def test_bin_stats_equal_numpy_twin(n, seed):
    rng = np.random.default_rng(seed)
    pos0 = rng.uniform(0, 20, (n, 2))
    pos = pos0 + rng.normal(scale=0.3, size=(n, 2))
    vel = rng.normal(size=(n, 2))
    bins = rng.integers(-1, 5, n).astype(np.int32)
    out = np.zeros((4, 5))
    roles = np.full(n, INTERIOR, np.int8)
    bin_stats(kernel_state(pos, vel, np.ones(n), roles, pos0), bins, BinStats(*out))
    np.testing.assert_allclose(out, ref.bin_stats(pos, pos0, vel, bins, 5), rtol=1e-10, atol=1e-12)


def test_sum_of_pair_forces_vanishes_in_periodic_box():
    pos, vel, diam, roles, lx, ly, hy = _random_config(400, 5, True)
    state = kernel_state(pos, vel, diam, roles)
    params = kernel_params(lx, ly, hy, damping=2.0)
    compute_forces(state, build_pairs(state, params, False), params, 0.0)
    force = state.force
    assert np.abs(force.sum(axis=0)).max() < 1e-12 * np.abs(force).sum()


@pytest.mark.parametrize("periodic_y", [False, True])
def test_a_long_list_holds_its_pairs_overlapping_first(periodic_y):
    """Above `CONTACTS_FIRST_ABOVE` bubbles: the same pairs, each segment overlapping first and
    otherwise in order, and the forces of that order equal a NumPy sum over the same pairs."""
    n = CONTACTS_FIRST_ABOVE + 808
    box = (1.6 * n**0.5, 1.2 * n**0.5)
    pos, vel, diam, roles, lx, ly, hy = _random_config(n, 5, periodic_y, box)
    b = 1.7
    state = kernel_state(pos, vel, diam, roles)
    params = kernel_params(lx, ly, hy, damping=b)
    pairs = build_pairs(state, params, not periodic_y)
    # the pairs: those of a k-d tree
    box_y = hy if periodic_y else 4 * ly
    tree = cKDTree(np.column_stack([pos[:, 0] % lx, pos[:, 1] % box_y]), boxsize=[lx, box_y])
    cand = tree.query_pairs(2.0 + 0.4, output_type="ndarray")
    ci, cj = cand.min(axis=1), cand.max(axis=1)
    d = pos[ci] - pos[cj]
    d[:, 0] -= lx * np.rint(d[:, 0] / lx)
    if periodic_y:
        d[:, 1] -= hy * np.rint(d[:, 1] / hy)
    keep = np.hypot(d[:, 0], d[:, 1]) < 0.5 * (diam[ci] + diam[cj]) + 0.4
    if not periodic_y:
        keep &= (roles[ci] == INTERIOR) | (roles[cj] == INTERIOR)
    want = set(zip(ci[keep].tolist(), cj[keep].tolist(), strict=True))
    assert set(zip(pairs.i.tolist(), pairs.j.tolist(), strict=True)) == want
    assert len(pairs.i) == len(want) > 2 * CONTACTS_FIRST_SEGMENT
    # the order: each segment overlapping first, each part sorted by i
    i, j = pairs.i.astype(np.int64), pairs.j.astype(np.int64)
    sep = pos[i] - pos[j] - pairs.shift
    r = np.hypot(sep[:, 0], sep[:, 1])
    touch = r < pairs.sigma
    assert 0.1 < touch.mean() < 0.9
    for lo in range(0, len(i), CONTACTS_FIRST_SEGMENT):
        t, ii = touch[lo : lo + CONTACTS_FIRST_SEGMENT], i[lo : lo + CONTACTS_FIRST_SEGMENT]
        assert not np.any(np.diff(t.astype(int)) > 0)  # no overlapping pair after a free one
        assert np.all(np.diff(ii[t]) >= 0) and np.all(np.diff(ii[~t]) >= 0)
    # the forces: the spring and the contact damping of the overlapping pairs, summed by NumPy
    obs = compute_forces(state, pairs, params, 0.0)
    f = ((1.0 - r / pairs.sigma) / (pairs.sigma * r))[:, None] * sep - b * (vel[i] - vel[j])
    f[~touch] = 0.0
    total = np.zeros((n, 2))
    np.add.at(total, i, f)
    np.add.at(total, j, -f)
    np.testing.assert_allclose(state.force, total, rtol=0, atol=1e-12 * np.abs(total).max())
    assert obs.n_contacts == touch.sum()
    assert obs.energy == pytest.approx(0.5 * np.sum((1 - r[touch] / pairs.sigma[touch]) ** 2))


def _contacts(pos: np.ndarray, diam: np.ndarray, lx: float, walls: np.ndarray) -> set:
    """Brute force (NumPy): every pair i < j closer than σ_ij (x periodic with ``lx``), pairs
    of two wall bubbles left out."""
    d = pos[:, None, :] - pos[None, :, :]
    d[..., 0] -= lx * np.round(d[..., 0] / lx)
    r2 = (d**2).sum(-1)
    sig = 0.5 * (diam[:, None] + diam[None, :])
    i, j = np.nonzero(np.triu(r2 < sig**2, 1))
    keep = ~(walls[i] & walls[j])
    return set(zip(i[keep].tolist(), j[keep].tolist(), strict=True))


@pytest.mark.parametrize(("profile", "seed"), [("affine", 0), ("affine", 1), ("plug", 0)])
def test_the_list_expires_before_a_pair_left_out_touches(profile, seed):
    """The rebuild rule (`list_expired`) with the top wall moving by x_b and the interior by
    x_b·c(y) (``affine``, c of `affine_frame`, with a random walk on top) or by x_b (``plug``:
    a slip at the bottom wall); until the rule says the list has expired, every pair in contact
    is in it (brute force).  Under affine shear the list lives until the shear's own term,
    g·σ_max, has used most of the skin, far beyond the plain rule's skin/2 of the wall's
    travel; in plug flow, as long as the plain rule allows (the field's bound alone would end
    it sooner)."""
    from foamshear._kernels.integrate import (
        STEADY,
        _max_moved2,
        affine_frame,
        list_expired,
        wall_shift,
    )

    rng = np.random.default_rng(seed)
    n = 600
    lx, ly = 3.0 * n**0.5, 2.5 * n**0.5
    diam = rng.choice([1.0, 2.0], n)
    pos0 = np.column_stack([rng.uniform(0, lx, n), rng.uniform(-ly / 8, 9 * ly / 8, n)])
    roles = np.full(n, INTERIOR, np.int8)
    roles[pos0[:, 1] < 0] = BOTTOM
    roles[pos0[:, 1] > ly] = TOP
    order = np.argsort(roles != INTERIOR, kind="stable")  # the interior first, as the engine
    pos0, diam, roles = pos0[order], diam[order], roles[order]
    state = kernel_state(pos0, np.zeros_like(pos0), diam, roles)
    params = kernel_params(lx, ly, 0.0)._replace(drive=STEADY, drive_p0=1.0)  # x_b = t
    skin = params.skin
    pairs = build_pairs(state, params, True)
    listed = set(zip(pairs.i.tolist(), pairs.j.tolist(), strict=True))
    y_lo, inv_h, sigma_max = affine_frame(state, params)
    top, bottom, inner = roles == TOP, roles == BOTTOM, roles == INTERIOR
    assert y_lo == pos0[bottom, 1].max() and sigma_max == diam.max()
    assert inv_h == pytest.approx(1.0 / (pos0[top, 1].min() - y_lo), rel=1e-15)
    c = np.clip((pos0[:, 1] - y_lo) * inv_h, 0.0, 1.0)  # the field
    move = c if profile == "affine" else np.where(bottom, 0.0, 1.0)
    step, walk_step = (0.05, 5e-4) if profile == "affine" else (0.001, 0.0)
    walk = np.zeros_like(pos0)
    lived = 0.0
    for xb in np.arange(step, 40.0, step):
        walk[inner] += rng.normal(scale=walk_step, size=(inner.sum(), 2))
        pos = pos0 + walk
        pos[:, 0] += xb * move
        state.pos[:] = pos
        dxb = wall_shift(state, pairs, params, xb)
        assert dxb == pytest.approx(xb, abs=1e-12)
        moved2 = _max_moved2(state.pos, pairs.ref, state.n_interior, True, dxb, y_lo, inv_h)
        plain = ((pos[inner] - pos0[inner]) ** 2).sum(1).max()
        off_field = ((pos[inner] - pos0[inner] - np.outer(dxb * c[inner], [1, 0])) ** 2).sum(1)
        assert moved2[0] == pytest.approx(plain, rel=1e-12)
        assert moved2[1] == pytest.approx(off_field.max(), rel=1e-9, abs=1e-18)
        if list_expired(moved2, dxb, (y_lo, inv_h, sigma_max), skin):
            break
        assert _contacts(pos, diam, lx, ~inner) <= listed, f"x_b = {xb:.3f}"
        lived = xb
    else:
        pytest.fail("the list never expired")
    if profile == "affine":
        g_max = skin / sigma_max * (pos0[top, 1].min() - y_lo)  # Δx_b at which g·σ_max = skin
        assert 0.5 * g_max < lived < g_max
        assert lived > 10 * skin
    else:
        assert 0.5 * skin - 1.5 * step < lived <= 0.5 * skin
