"""Threaded kernels: the pair loop over blocks of bubbles that no two threads share.

The colouring
-------------
At every list build the bubbles are sorted into horizontal bands, the *blocks*, of height
h ≥ r_c = max σ_i + skin by their height at the build (`build_pairs_blocked`).  A pair of the
list is closer than r_c, so it joins bubbles of one block or of two adjacent ones; it belongs to
the lower block b (in a periodic y, a pair across the seam belongs to the last block) and its
force is written to bubbles of blocks b and b + 1 only.  So all even blocks can run at once,
then all odd ones: no two threads ever write the same bubble, without locks or per-thread force
copies.  With a periodic y the number of blocks is even, so that the last block (odd) and block
0 (even) are never written by the same colour.

Every sum has a fixed order, set by the blocks and the list order, never by the threads: the
pair forces of a bubble are added block by block, the energies, the stress and the FIRE norms
are per-block or per-chunk partial sums added in index order.  The results are therefore the
same bit for bit for any number of threads (one included), and differ from the serial kernels
(`forces`, `integrate`, `fire`: pairs in list order) by round-off only.

Each kernel here is the threaded twin of a serial one, with the same arguments and results:
`compute_forces_blocked` of ``forces.compute_forces``, `pair_stress_blocked` of
``forces.pair_stress``, `advance_gear5_blocked` and `advance_verlet_blocked` of the integrators,
`fire_minimize_blocked` of ``fire.fire_minimize``.  The number of threads is numba's
(``numba.set_num_threads``), set by the caller.
"""

import math

import numpy as np
from numba import njit, prange

from ._flags import CALLS_PARALLEL, FASTMATH
from .fire import ALPHA0, F_ALPHA, F_DEC, F_INC, N_MIN, fire_setup
from .forces import INTERIOR, pair_forces, pair_stress_sums
from .integrate import (
    BLOWUP_PAIR_ENERGY,
    G5_C0,
    G5_C1,
    G5_C3,
    G5_C4,
    _account,
    _correct_predict,
    _moved2,
    _moved2_both,
    _not_evaluated,
    affine_frame,
    check_list,
    drive,
    place_listed_walls,
    place_wall_range,
    wall_shift,
)
from .neighbors import (
    CONTACTS_FIRST_ABOVE,
    CONTACTS_FIRST_SEGMENT,
    build_pairs_threaded,
    contacts_first_in,
)
from .potentials import RESERVOIR
from .sampling import bin_stats
from .structs import FireResult, Observables, PairList

__all__ = [
    "CHUNK",
    "advance_gear5_blocked",
    "advance_verlet_blocked",
    "build_pairs_blocked",
    "compute_forces_blocked",
    "fire_minimize_blocked",
    "observe_blocked",
    "pair_stress_blocked",
    "sample_blocked",
]

#: Bubbles per chunk of the per-bubble loops (their partial sums are added in chunk order).
CHUNK = 512


@njit(cache=True, parallel=CALLS_PARALLEL)
def build_pairs_blocked(state, params, skip_wall_pairs):
    """The pair list of ``neighbors.build_pairs``, grouped by block (module docstring).

    Returns
    -------
    PairList
        The pairs of block b at ``blocks[b] .. blocks[b + 1] − 1``, in list order within a block
        (above ``CONTACTS_FIRST_ABOVE`` bubbles each block's runs overlapping pairs first,
        ``neighbors.contacts_first_in``); ``block_of`` the block of every bubble.
    """
    serial = build_pairs_threaded(state, params, skip_wall_pairs, False)
    pos = state.pos
    diam = state.diam
    n = pos.shape[0]
    rc = params.skin
    for i in range(n):
        rc = max(rc, diam[i] + params.skin)
    hy = params.hy
    y = np.empty(n)
    if hy > 0.0:
        for i in range(n):
            y[i] = pos[i, 1] - hy * math.floor(pos[i, 1] / hy)
        y0 = 0.0
        span = hy
        nb = int(span // rc)
        if nb % 2 == 1:
            nb -= 1
        if nb < 2:
            nb = 1
    else:
        y0 = pos[0, 1]
        y1 = pos[0, 1]
        for i in range(n):
            y[i] = pos[i, 1]
            y0 = min(y0, y[i])
            y1 = max(y1, y[i])
        span = y1 - y0 + 1e-9
        nb = max(int(span // rc), 1)
    h = span / nb
    block_of = np.empty(n, np.int64)
    for i in range(n):
        block_of[i] = min(int((y[i] - y0) / h), nb - 1)
    owner = _owners(serial.i, serial.j, block_of, nb)
    count = np.zeros(nb + 1, np.int64)
    for k in range(owner.shape[0]):
        count[owner[k] + 1] += 1
    blocks = np.zeros(nb + 1, np.int64)
    for b in range(nb):
        blocks[b + 1] = blocks[b] + count[b + 1]
    fill = blocks[:nb].copy()
    order = np.empty(owner.shape[0], np.int64)
    for k in range(owner.shape[0]):  # stable counting sort by block
        b = owner[k]
        order[fill[b]] = k
        fill[b] += 1
    pi, pj, shift, sigma, inv_sigma = _gather_pairs(serial.i, serial.j, serial.shift, serial.sigma,
                                                    serial.inv_sigma, order)  # fmt: skip
    grouped = PairList(pi, pj, shift, sigma, inv_sigma, serial.ref, blocks, block_of, serial.walls)
    if n > CONTACTS_FIRST_ABOVE:
        contacts_first_in(pos, grouped, CONTACTS_FIRST_SEGMENT)
    return grouped


@njit(cache=True, parallel=True)
def _owners(pi, pj, block_of, nb):
    """The block of every pair: the lower of its bubbles' blocks, or across the periodic seam
    (blocks 0 and nb − 1) the last."""
    owner = np.empty(pi.shape[0], np.int64)
    for k in prange(pi.shape[0]):
        bi = block_of[pi[k]]
        bj = block_of[pj[k]]
        b = min(bi, bj)
        owner[k] = nb - 1 if max(bi, bj) - b > 1 else b
    return owner


@njit(cache=True, parallel=True)
def _gather_pairs(i0, j0, shift0, sigma0, inv_sigma0, order):
    """The rows ``order`` of the pair arrays i, j, shift, σ_ij and 1/σ_ij (the arrays, not the
    `PairList`: a struct's array taken inside the parallel loop counts a reference each time)."""
    m = order.shape[0]
    pi = np.empty(m, np.uint32)
    pj = np.empty(m, np.uint32)
    shift = np.empty((m, 2))
    sigma = np.empty(m)
    inv_sigma = np.empty(m)
    for q in prange(m):
        k = order[q]
        pi[q] = i0[k]
        pj[q] = j0[k]
        shift[q, 0] = shift0[k, 0]
        shift[q, 1] = shift0[k, 1]
        sigma[q] = sigma0[k]
        inv_sigma[q] = inv_sigma0[k]
    return pi, pj, shift, sigma, inv_sigma


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def _zero(a):
    """a[:] = 0 for an (N, 2) array, in parallel."""
    for i in prange(a.shape[0]):
        a[i, 0] = 0.0
        a[i, 1] = 0.0


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def _pair_phases(state, pairs, params):
    """Add the pair forces to ``state.force`` (zeroed by the caller): even blocks, then odd.

    Returns the energy [ε], contacts, dissipation rate [ε/τ] and largest pair energy [ε].
    """
    pos, vel, force = state.pos, state.vel, state.force
    pi, pj, shift, sigma, inv_sigma = pairs.i, pairs.j, pairs.shift, pairs.sigma, pairs.inv_sigma
    damping, law = params.damping, params.law
    blocks = pairs.blocks
    nb = blocks.shape[0] - 1
    part = np.zeros((nb, 4))
    for colour in range(2):
        for q in prange((nb - colour + 1) // 2):
            b = 2 * q + colour
            e, c, d, u = pair_forces(pos, vel, force, pi, pj, shift, sigma, inv_sigma, damping,
                                     law, blocks[b], blocks[b + 1])  # fmt: skip
            part[b, 0] = e
            part[b, 1] = c
            part[b, 2] = d
            part[b, 3] = u
    energy = 0.0
    ncont = 0.0
    diss = 0.0
    umax = 0.0
    for b in range(nb):
        energy += part[b, 0]
        ncont += part[b, 1]
        diss += part[b, 2]
        umax = max(umax, part[b, 3])
    return energy, int(ncont), diss, umax


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def _reservoir(state, params, v_wall):
    """The reservoir law's drag on the interior, added to ``state.force``; its dissipation."""
    pos = state.pos
    vel = state.vel
    force = state.force
    roles = state.roles
    n = pos.shape[0]
    b = params.damping
    ly = params.ly
    nch = (n + CHUNK - 1) // CHUNK
    part = np.zeros(nch)
    for c in prange(nch):
        d = 0.0
        for i in range(np.uint64(c * CHUNK), np.uint64(min(n, (c + 1) * CHUNK))):
            if roles[i] == INTERIOR:
                vaff = v_wall * pos[i, 1] / ly
                gx = -b * (vel[i, 0] - vaff)
                gy = -b * vel[i, 1]
                force[i, 0] += gx
                force[i, 1] += gy
                d -= gx * vel[i, 0] + gy * vel[i, 1]
        part[c] = d
    diss = 0.0
    for c in range(nch):
        diss += part[c]
    return diss


@njit(cache=True, inline="always")
def _wall_force_sums(state, walls):
    """Total force on the top and on the bottom wall bubbles [ε/σ]: (top x, top y, bottom x,
    bottom y), summed over the listed walls ``walls`` (``PairList.walls``) in the order of
    ``state.top`` and ``state.bottom``: the full sums, since the others carry no force.  (The
    serial ``forces.compute_forces`` sums over all, as fast-math lets LLVM vectorise it.)"""
    force = state.force
    top = state.top
    bottom = state.bottom
    ntop = top.shape[0]
    ftx = 0.0
    fty = 0.0
    fbx = 0.0
    fby = 0.0
    for m in range(walls.shape[0]):
        k = walls[m]
        if k < ntop:
            ftx += force[top[k], 0]
            fty += force[top[k], 1]
        else:
            fbx += force[bottom[k - ntop], 0]
            fby += force[bottom[k - ntop], 1]
    return ftx, fty, fbx, fby


@njit(cache=True, parallel=CALLS_PARALLEL)
def _observables(state, pairs, params, v_wall, energy, ncont, diss, umax):
    """Wall forces and power of the evaluation just made: its `Observables`."""
    if params.law == RESERVOIR:
        diss += _reservoir(state, params, v_wall)
    ftx, fty, fbx, fby = _wall_force_sums(state, pairs.walls)
    return Observables(
        energy, ncont, diss, ftx, fty, fbx, fby, -v_wall * ftx,
        umax if energy == energy else np.nan,
    )  # fmt: skip


@njit(cache=True, parallel=CALLS_PARALLEL)
def compute_forces_blocked(state, pairs, params, v_wall):
    """``forces.compute_forces`` with the threaded pair loop (``pairs`` from
    `build_pairs_blocked`)."""
    _zero(state.force)
    energy, ncont, diss, umax = _pair_phases(state, pairs, params)
    return _observables(state, pairs, params, v_wall, energy, ncont, diss, umax)


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def pair_stress_blocked(state, pairs, params, out):
    """``forces.pair_stress`` over the blocks in parallel (``pairs`` from
    `build_pairs_blocked`); ``out`` is overwritten [ε/σ²]."""
    pos = state.pos
    vel = state.vel
    roles = state.roles
    blocks = pairs.blocks
    mass = params.mass
    ly = params.ly
    area = params.lx * ly
    nb = blocks.shape[0] - 1
    part = np.zeros((nb, 8))
    for b in prange(nb):
        sums = pair_stress_sums(state, pairs, params, blocks[b], blocks[b + 1])
        for c in range(8):
            part[b, c] = sums[c]
    n = pos.shape[0]
    nch = (n + CHUNK - 1) // CHUNK
    kpart = np.zeros((nch, 4))
    for c in prange(nch):
        k00 = 0.0
        k01 = 0.0
        k11 = 0.0
        for i in range(np.uint64(c * CHUNK), np.uint64(min(n, (c + 1) * CHUNK))):
            if roles[i] == INTERIOR:
                k00 -= mass * vel[i, 0] * vel[i, 0] / area
                k01 -= mass * vel[i, 0] * vel[i, 1] / area
                k11 -= mass * vel[i, 1] * vel[i, 1] / area
        kpart[c, 0] = k00
        kpart[c, 1] = k01
        kpart[c, 3] = k11
    el = out.elastic
    dis = out.dissipative
    kin = out.kinetic
    for a in range(2):
        for c in range(2):
            el[a, c] = 0.0
            dis[a, c] = 0.0
            kin[a, c] = 0.0
    for b in range(nb):
        el[0, 0] += part[b, 0]
        el[0, 1] += part[b, 1]
        el[1, 0] += part[b, 2]
        el[1, 1] += part[b, 3]
        dis[0, 0] += part[b, 4]
        dis[0, 1] += part[b, 5]
        dis[1, 0] += part[b, 6]
        dis[1, 1] += part[b, 7]
    for c in range(nch):
        kin[0, 0] += kpart[c, 0]
        kin[0, 1] += kpart[c, 1]
        kin[1, 1] += kpart[c, 3]
    kin[1, 0] = kin[0, 1]


@njit(cache=True, parallel=CALLS_PARALLEL)
def observe_blocked(state, pairs, params, v_wall, stress):
    """``forces.observe`` with the threaded kernels."""
    obs = compute_forces_blocked(state, pairs, params, v_wall)
    pair_stress_blocked(state, pairs, params, stress)
    return obs


@njit(cache=True, parallel=CALLS_PARALLEL)
def sample_blocked(state, pairs, params, v_wall, stress, bins, out):
    """``sampling.sample`` with the threaded kernels (the per-bin statistics stay serial)."""
    obs = compute_forces_blocked(state, pairs, params, v_wall)
    pair_stress_blocked(state, pairs, params, stress)
    bin_stats(state, bins, out)
    return obs


@njit(cache=True, inline="always")
def _forces_at(state, pairs, params, t, rebuild):
    """``integrate._forces_at`` with the threaded kernels.  The interior forces are zero already
    (the integrator's update pass did it); the listed walls' (``pairs.walls``) are cleared
    here, with their placement, and all walls' before a rebuild (the others carry no force)."""
    xb, vb = drive(params, t)
    place_listed_walls(state, pairs.walls, xb, vb, True)
    if rebuild:
        _place_walls(state, xb, vb, True)
        pairs = build_pairs_blocked(state, params, True)
    energy, ncont, diss, umax = _pair_phases(state, pairs, params)
    obs = _observables(state, pairs, params, vb, energy, ncont, diss, umax)
    return pairs, obs, rebuild, xb, vb


@njit(cache=True, parallel=True)
def _place_walls(state, xb, vb, clear_force):
    """``integrate.place_walls`` (``clear_force``: and the walls' forces zeroed) in parallel
    runs of `CHUNK` wall bubbles (a fifth of the bubbles of a wide gap's packing)."""
    nwall = state.top.shape[0] + state.bottom.shape[0]
    for c in prange((nwall + CHUNK - 1) // CHUNK):
        place_wall_range(state, xb, vb, c * CHUNK, min(nwall, (c + 1) * CHUNK), clear_force)


@njit(cache=True, inline="always")
def _max_parts(part):
    """The column maxima of the chunks' (plain, from the field) displacements [σ²]."""
    m = 0.0
    mf = 0.0
    for c in range(part.shape[0]):
        m = max(m, part[c, 0])
        mf = max(mf, part[c, 1])
    return m, mf


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _gear_range(state, ref, h, inv_dt, first, last, c, field, dxb, y_lo, inv_h):
    """Chunk c of the interior: corrector (unless ``first``), predictor (unless ``last``), the
    forces zeroed for the next evaluation (unless ``last``); returns the largest squared
    displacements of its bubbles since the list was built, plain and from the shear's field
    (``integrate._moved2_both``) [σ²]."""
    f0 = state.pos.reshape(-1)
    f1 = state.r1.reshape(-1)
    f2 = state.r2.reshape(-1)
    f3 = state.r3.reshape(-1)
    f4 = state.r4.reshape(-1)
    fv = state.vel.reshape(-1)
    ff = state.force.reshape(-1)
    i0 = c * CHUNK
    i1 = min(state.n_interior, (c + 1) * CHUNK)
    if last:
        for k in range(np.uint64(2 * i0), np.uint64(2 * i1)):
            corr = h * ff[k] - f2[k]
            f0[k] += G5_C0 * corr
            f1[k] += G5_C1 * corr
            f2[k] += corr
            f3[k] += G5_C3 * corr
            f4[k] += G5_C4 * corr
            fv[k] = f1[k] * inv_dt
    elif first:
        for k in range(np.uint64(2 * i0), np.uint64(2 * i1)):
            _correct_predict(f0, f1, f2, f3, f4, fv, k, 0.0, inv_dt)
            ff[k] = 0.0
    else:
        for k in range(np.uint64(2 * i0), np.uint64(2 * i1)):
            _correct_predict(f0, f1, f2, f3, f4, fv, k, h * ff[k] - f2[k], inv_dt)
            ff[k] = 0.0
    m = 0.0
    mf = 0.0
    for i in range(np.uint64(i0), np.uint64(i1)):
        d2, f2 = _moved2_both(state.pos, ref, i, dxb, y_lo, inv_h)
        m = max(m, d2)
        if field:
            mf = max(mf, f2)
    return m, mf


@njit(cache=True, parallel=True)
def _gear_pass(state, pairs, h, inv_dt, first, last, field, dxb, y_lo, inv_h):
    """`_gear_range` over every chunk of the interior in parallel; the largest squared
    displacements since the list was built, plain and from the shear's field [σ²]."""
    nch = (state.n_interior + CHUNK - 1) // CHUNK
    part = np.zeros((nch, 2))
    ref = pairs.ref
    for c in prange(nch):
        part[c, 0], part[c, 1] = _gear_range(state, ref, h, inv_dt, first, last, c, field, dxb,
                                             y_lo, inv_h)  # fmt: skip
    return _max_parts(part)


@njit(cache=True, parallel=CALLS_PARALLEL)
def advance_gear5_blocked(state, pairs, params, acc, step0, nsteps):
    """``integrate.advance_gear5`` with the threaded kernels; the same arguments and results."""
    return _advance_blocked(state, pairs, params, acc, step0, nsteps, True)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _verlet_range(state, ref, hdt, dt, kick_end, kick_start, c, field, dxb, y_lo, inv_h):
    """Chunk c of the interior: the closing half kick of a step (``kick_end``), then the
    opening half kick and drift of the next with the forces zeroed (``kick_start``); returns the
    largest squared displacements of its bubbles since the list was built, plain and from the
    shear's field (``integrate._moved2_both``) [σ²]."""
    pos = state.pos
    vel = state.vel
    force = state.force
    i0 = c * CHUNK
    i1 = min(state.n_interior, (c + 1) * CHUNK)
    m = 0.0
    mf = 0.0
    for i in range(np.uint64(i0), np.uint64(i1)):
        for a in range(2):
            if kick_end:
                vel[i, a] += hdt * force[i, a]
            if kick_start:
                vel[i, a] += hdt * force[i, a]
                pos[i, a] += dt * vel[i, a]
                force[i, a] = 0.0
        d2, f2 = _moved2_both(pos, ref, i, dxb, y_lo, inv_h)
        m = max(m, d2)
        if field:
            mf = max(mf, f2)
    return m, mf


@njit(cache=True, parallel=True)
def _verlet_pass(state, pairs, hdt, dt, kick_end, kick_start, field, dxb, y_lo, inv_h):
    """`_verlet_range` over every chunk of the interior in parallel; the largest squared
    displacements since the list was built, plain and from the shear's field [σ²]."""
    nch = (state.n_interior + CHUNK - 1) // CHUNK
    part = np.zeros((nch, 2))
    ref = pairs.ref
    for c in prange(nch):
        part[c, 0], part[c, 1] = _verlet_range(state, ref, hdt, dt, kick_end, kick_start, c,
                                               field, dxb, y_lo, inv_h)  # fmt: skip
    return _max_parts(part)


@njit(cache=True, parallel=CALLS_PARALLEL)
def advance_verlet_blocked(state, pairs, params, acc, step0, nsteps):
    """``integrate.advance_verlet`` with the threaded kernels; the same arguments and results."""
    return _advance_blocked(state, pairs, params, acc, step0, nsteps, False)


@njit(cache=True, inline="always")
def _update_pass(state, pairs, params, gear, first, last, field, dxb, y_lo, inv_h):
    """The integrator's pass over the interior: `_gear_pass` (``gear``) or `_verlet_pass`; the
    ``first`` pass of a call only opens a step, the ``last`` only closes one."""
    dt = params.dt
    if gear:
        return _gear_pass(state, pairs, 0.5 * dt * dt / params.mass, 1.0 / dt, first, last,
                          field, dxb, y_lo, inv_h)  # fmt: skip
    return _verlet_pass(state, pairs, 0.5 * dt / params.mass, dt, not first, not last, field,
                        dxb, y_lo, inv_h)  # fmt: skip


@njit(cache=True, parallel=CALLS_PARALLEL)
def _advance_blocked(state, pairs, params, acc, step0, nsteps, gear):
    """The step loop of `advance_gear5_blocked` (``gear``) and `advance_verlet_blocked`: the
    update pass, the list test, the forces at the walls' new place, the accounting."""
    dt = params.dt
    skin = params.skin
    obs = _not_evaluated()
    if nsteps == 0:
        return pairs, acc, obs, 0
    xb = vb = 0.0
    frame = affine_frame(state, params)
    y_lo, inv_h, _ = frame
    field = False
    dxb = wall_shift(state, pairs, params, (step0 + 1) * dt)
    moved2 = _update_pass(state, pairs, params, gear, True, False, field, dxb, y_lo, inv_h)
    for s in range(nsteps):
        t = (step0 + s + 1) * dt
        expired, field = check_list(moved2, field, state, pairs, dxb, frame, skin)
        pairs, obs, rebuilt, xb, vb = _forces_at(state, pairs, params, t, expired)
        field = field and not rebuilt
        if not obs.max_pair_energy <= BLOWUP_PAIR_ENERGY:  # also true for NaN
            _place_walls(state, xb, vb, False)
            return pairs, acc, obs, s
        acc = _account(acc, obs, dt, rebuilt)
        dxb = wall_shift(state, pairs, params, (step0 + s + 2) * dt)
        moved2 = _update_pass(state, pairs, params, gear, False, s == nsteps - 1, field, dxb,
                              y_lo, inv_h)  # fmt: skip
    _place_walls(state, xb, vb, False)  # the steps placed only the listed walls
    return pairs, acc, obs, nsteps


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def _fire_norms(force, vel):
    """max |F_i|², F·v, |v|², |F|² over all bubbles (chunk partial sums in chunk order)."""
    n = force.shape[0]
    nch = (n + CHUNK - 1) // CHUNK
    part = np.zeros((nch, 4))
    for c in prange(nch):
        fm = 0.0
        pw = 0.0
        vv = 0.0
        ffs = 0.0
        for i in range(np.uint64(c * CHUNK), np.uint64(min(n, (c + 1) * CHUNK))):
            f2 = force[i, 0] ** 2 + force[i, 1] ** 2
            fm = max(fm, f2)
            pw += force[i, 0] * vel[i, 0] + force[i, 1] * vel[i, 1]
            vv += vel[i, 0] ** 2 + vel[i, 1] ** 2
            ffs += f2
        part[c, 0] = fm
        part[c, 1] = pw
        part[c, 2] = vv
        part[c, 3] = ffs
    fm = 0.0
    pw = 0.0
    vv = 0.0
    ffs = 0.0
    for c in range(nch):
        fm = max(fm, part[c, 0])
        pw += part[c, 1]
        vv += part[c, 2]
        ffs += part[c, 3]
    return fm, pw, vv, ffs


@njit(cache=True, parallel=CALLS_PARALLEL)
def fire_minimize_blocked(pos, diam, fire):
    """``fire.fire_minimize`` with the threaded kernels; the same arguments and result."""
    state, params, _ = fire_setup(pos, diam, fire)
    vel = state.vel
    force = state.force
    ftol = fire.ftol
    dt_max = fire.dt_max
    alpha0 = ALPHA0
    alpha = alpha0
    dt = fire.dt0
    since_neg = 0
    pairs = build_pairs_blocked(state, params, False)
    obs = compute_forces_blocked(state, pairs, params, 0.0)
    fmax = 0.0
    step = 0
    for step in range(fire.max_steps):
        fm2, power, vv, ffs = _fire_norms(force, vel)
        fmax = math.sqrt(fm2)
        if fmax < ftol:
            return FireResult(step, fmax, obs.energy)
        if power > 0.0:
            fnorm = math.sqrt(ffs)
            scale = alpha * math.sqrt(vv) / fnorm if fnorm > 0.0 else 0.0
            moved2 = _fire_update(pos, vel, force, pairs.ref, alpha, scale, False, dt, dt)
            since_neg += 1
            if since_neg > N_MIN:
                dt = min(dt * F_INC, dt_max)
                alpha *= F_ALPHA
        else:
            since_neg = 0
            dt *= F_DEC
            alpha = alpha0
            moved2 = _fire_update(pos, vel, force, pairs.ref, 0.0, 0.0, True, dt, dt)
        if moved2 > 0.25 * fire.skin * fire.skin:
            pairs = build_pairs_blocked(state, params, False)
        energy, ncont, diss, umax = _pair_phases(state, pairs, params)  # forces zeroed above
        obs = _observables(state, pairs, params, 0.0, energy, ncont, diss, umax)
    return FireResult(step + 1, fmax, obs.energy)


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def _fire_update(pos, vel, force, ref, alpha, scale, stop, dt_back, dt):
    """One FIRE update of every bubble: the velocity mixing v ← (1 − α)v + scale F (or, at a
    stop, half a step back with ``dt_back`` and v ← 0), then the semi-implicit Euler step, and
    the force zeroed for the next evaluation, in one pass; returns the largest squared
    displacement since the list was built at ``ref`` [σ²]."""
    n = pos.shape[0]
    nch = (n + CHUNK - 1) // CHUNK
    part = np.zeros(nch)
    for c in prange(nch):
        m = 0.0
        for i in range(np.uint64(c * CHUNK), np.uint64(min(n, (c + 1) * CHUNK))):
            for a in range(2):
                if stop:
                    pos[i, a] -= 0.5 * dt_back * vel[i, a]
                    vel[i, a] = 0.0
                else:
                    vel[i, a] = (1.0 - alpha) * vel[i, a] + scale * force[i, a]
            for a in range(2):
                vel[i, a] += dt * force[i, a]
                pos[i, a] += dt * vel[i, a]
                force[i, a] = 0.0
            m = max(m, _moved2(pos, ref, i))
        part[c] = m
    m = 0.0
    for c in range(nch):
        m = max(m, part[c])
    return m
