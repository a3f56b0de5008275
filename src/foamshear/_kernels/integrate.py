"""Time-stepping loops: Gear 5-value predictor–corrector and velocity Verlet.

Both advance only the interior bubbles; wall bubbles are placed rigidly from the drive at every
step.  Gear works with scaled derivatives r_n = (dtⁿ/n!) dⁿr/dtⁿ (Allen & Tildesley, *Computer
Simulation of Liquids*, §3.2 and appendix E): predictor by the Pascal triangle, one force
evaluation at the predicted positions and velocities, corrector r_n ← r_n^p + c_n Δ with
Δ = (dt²/2) a − r_2^p and, for velocity-dependent forces, (c0..c4) = (19/90, 3/4, 1, 1/2, 1/12).
Velocity Verlet is the scheme of LAMMPS' ``fix nve``: the damping sees the half-step velocity.
"""

import numpy as np
from numba import njit

from ._flags import FASTMATH
from .forces import compute_forces
from .neighbors import build_pairs
from .structs import FIXED, OSCILLATORY, STEADY, Accumulators, Observables

__all__ = [
    "BLOWUP_PAIR_ENERGY",
    "BLOWUP_RATIO",
    "FIXED",
    "LIST_MARGIN",
    "OSCILLATORY",
    "STEADY",
    "advance_gear5",
    "advance_verlet",
    "affine_frame",
    "check_list",
    "drive",
    "list_expired",
    "place_listed_walls",
    "place_wall_range",
    "place_walls",
    "wall_shift",
]

#: A step whose largest pair energy exceeds this (r/σ_ij < 0.1: centres nearly on top of each
#: other, where the contact direction is lost), or is NaN, has blown up.
BLOWUP_RATIO = 0.1
BLOWUP_PAIR_ENERGY = 0.5 * (1.0 - BLOWUP_RATIO) ** 2

# Gear corrector coefficients, 5 values, second-order ODE with velocity-dependent forces.
G5_C0 = 19.0 / 90.0
G5_C1 = 3.0 / 4.0
G5_C3 = 1.0 / 2.0
G5_C4 = 1.0 / 12.0


@njit(cache=True, inline="always")
def drive(params, t):
    """Position [σ] and velocity [σ/τ] of the top wall at time t [τ].

    ``OSCILLATORY``: x_b = p0 sin(p1 t) (p0 = A, p1 = ω); ``STEADY``: x_b = p0 t (p0 = L_y γ̇);
    ``FIXED``: the wall does not move (p0, p1 = ``params.drive_p0``, ``params.drive_p1``).
    """
    kind = params.drive
    p0 = params.drive_p0
    p1 = params.drive_p1
    if kind == OSCILLATORY:
        return p0 * np.sin(p1 * t), p0 * p1 * np.cos(p1 * t)
    if kind == STEADY:
        return p0 * t, p0
    return 0.0, 0.0


@njit(cache=True)
def place_walls(state, xb, vb):
    """Move the top wall rigidly to x0 + x_b [σ], with velocity (v_b, 0) [σ/τ]; the bottom wall
    rests at x0 (x0: ``state.pos0``)."""
    place_wall_range(state, xb, vb, 0, state.top.shape[0] + state.bottom.shape[0], False)


@njit(cache=True, inline="always")
def _place_wall_run(state, walls, listed, m0, m1, xb, vb, clear_force):
    """Wall bubbles to their place: a top-wall bubble at x0 + x_b with velocity (v_b, 0), a
    bottom-wall one at x0 at rest; ``clear_force``: their forces zeroed too.  The bubbles are
    k = m for m in ``m0 .. m1 − 1`` of the count over ``state.top`` then ``state.bottom``, or
    (``listed``) k = ``walls[m]``.  The one rule of every placement; the loop is inside, so that
    the state's arrays are taken once per call (taken per bubble, through a helper inlined in
    the loop, their reference counts dominate the placement: ``benchmarks/README.md``)."""
    pos, vel, force, pos0, top, bottom = (state.pos, state.vel, state.force, state.pos0,
                                          state.top, state.bottom)  # fmt: skip
    ntop = top.shape[0]
    for m in range(m0, m1):
        k = np.int64(walls[m]) if listed else m
        if k < ntop:
            i = top[k]
            pos[i, 0] = pos0[i, 0] + xb
            vel[i, 0] = vb
        else:
            i = bottom[k - ntop]
            pos[i, 0] = pos0[i, 0]
            vel[i, 0] = 0.0
        pos[i, 1] = pos0[i, 1]
        vel[i, 1] = 0.0
        if clear_force:
            force[i, 0] = 0.0
            force[i, 1] = 0.0


@njit(cache=True, inline="always")
def place_wall_range(state, xb, vb, k0, k1, clear_force):
    """`place_walls` of the wall bubbles ``k0 .. k1 − 1``, counted over ``state.top`` and then
    ``state.bottom``; ``clear_force``: their forces are zeroed too (the threaded twin,
    ``blocked._place_walls``, runs it in parallel runs)."""
    _place_wall_run(state, state.top[:0], False, k0, k1, xb, vb, clear_force)


@njit(cache=True)
def place_listed_walls(state, walls, xb, vb, clear_force):
    """`place_walls` of the wall bubbles ``walls`` only (``PairList.walls``: those that can
    touch anything until the next list build); ``clear_force``: their forces are zeroed too.

    Not inlined, like `place_walls`: compiled without fast-math, so that x0 + x_b is rounded
    as written (inlined into a fast-math integrator it becomes a fused multiply–add with the
    drive's product, one rounding fewer).
    """
    _place_wall_run(state, walls, True, 0, walls.shape[0], xb, vb, clear_force)


@njit(cache=True, inline="always")
def _pascal(x0, x1, x2, x3, x4):
    """Gear predictor: Taylor step of the scaled derivatives (Pascal triangle)."""
    return (
        x0 + x1 + x2 + x3 + x4,
        x1 + 2.0 * x2 + 3.0 * x3 + 4.0 * x4,
        x2 + 3.0 * x3 + 6.0 * x4,
        x3 + 4.0 * x4,
        x4,
    )


@njit(cache=True, inline="always")
def _correct_predict(f0, f1, f2, f3, f4, fv, k, corr, inv_dt):
    """Corrector with Δ = ``corr`` on value k of the flat history arrays, then the predictor of
    the next step; ``corr = 0`` is the predictor alone.  ``fv`` gets the predicted velocity."""
    x0, x1, x2, x3, x4 = _pascal(
        f0[k] + G5_C0 * corr, f1[k] + G5_C1 * corr, f2[k] + corr,
        f3[k] + G5_C3 * corr, f4[k] + G5_C4 * corr,
    )  # fmt: skip
    f0[k] = x0
    f1[k] = x1
    f2[k] = x2
    f3[k] = x3
    f4[k] = x4
    fv[k] = x1 * inv_dt


@njit(cache=True, inline="always")
def _moved2(pos, ref, i):
    """Squared displacement of bubble i since the Verlet list was built."""
    dx = pos[i, 0] - ref[i, 0]
    dy = pos[i, 1] - ref[i, 1]
    return dx * dx + dy * dy


@njit(cache=True)
def affine_frame(state, params):
    """The reference field of the list's rebuild test (`list_expired`).

    Between the walls the field follows the shear: a bubble at height y at the build is
    expected to have moved by Δx_b·c(y) along x, c(y) = clamp((y − y_lo)/(y_hi − y_lo), 0, 1),
    where Δx_b is the top wall's shift since the build, y_hi the lowest top-wall centre and y_lo
    the highest bottom-wall centre; every wall bubble moves exactly with it.  The field is off
    (c = 0) with a periodic y or without both walls.

    Returns
    -------
    y_lo : float
        [σ].
    inv_h : float
        1/(y_hi − y_lo) [1/σ]; 0 where the field is off.
    sigma_max : float
        The largest diameter [σ]: a pair in contact is less than this apart in y.
    """
    diam = state.diam
    sigma_max = 0.0
    for i in range(diam.shape[0]):
        sigma_max = max(sigma_max, diam[i])
    top = state.top
    bottom = state.bottom
    if params.hy > 0.0 or top.shape[0] == 0 or bottom.shape[0] == 0:
        return 0.0, 0.0, sigma_max
    pos0 = state.pos0
    y_hi = pos0[top[0], 1]
    for k in range(top.shape[0]):
        y_hi = min(y_hi, pos0[top[k], 1])
    y_lo = pos0[bottom[0], 1]
    for k in range(bottom.shape[0]):
        y_lo = max(y_lo, pos0[bottom[k], 1])
    if not y_hi > y_lo:
        return 0.0, 0.0, sigma_max
    return y_lo, 1.0 / (y_hi - y_lo), sigma_max


@njit(cache=True, inline="always")
def wall_shift(state, pairs, params, t):
    """Δx_b: the top wall's x_b at time t [τ] less its x_b at the build of ``pairs`` [σ]
    (0 without a top wall)."""
    top = state.top
    if top.shape[0] == 0:
        return 0.0
    k = top[0]
    xb, _ = drive(params, t)
    return xb - (pairs.ref[k, 0] - state.pos0[k, 0])


@njit(cache=True, inline="always")
def _moved2_both(pos, ref, i, dxb, y_lo, inv_h):
    """Squared displacement of bubble i since the list was built [σ²], plain and less the
    reference field's (`affine_frame`, with Δx_b = ``dxb`` [σ])."""
    c = min(max((ref[i, 1] - y_lo) * inv_h, 0.0), 1.0)
    dx = pos[i, 0] - ref[i, 0]
    dy = pos[i, 1] - ref[i, 1]
    du = dx - dxb * c
    return dx * dx + dy * dy, du * du + dy * dy


@njit(cache=True, fastmath=FASTMATH)
def _max_moved2(pos, ref, n, field, dxb, y_lo, inv_h):
    """The largest `_moved2_both` of the first n bubbles: (plain, from the field) [σ²]; without
    ``field`` the second is not computed (0)."""
    m = 0.0
    mf = 0.0
    for i in range(n):
        d2, f2 = _moved2_both(pos, ref, i, dxb, y_lo, inv_h)
        m = max(m, d2)
        if field:
            mf = max(mf, f2)
    return m, mf


@njit(cache=True, inline="always")
def check_list(moved2, field, state, pairs, dxb, frame, skin):
    """`list_expired`, with the displacements from the field computed only once the plain bound
    has failed for this list: the update passes leave them out (``field`` False; they are a
    large part of a memory-bound pass) until then, and the first time they are needed this
    computes them.

    Returns whether the list has expired and ``field`` for the next passes (until a rebuild).
    """
    y_lo, inv_h, _ = frame
    m, mf = moved2
    if not field and inv_h > 0.0 and max(m, dxb * dxb) > 0.25 * skin * skin:
        mf = _max_moved2(state.pos, pairs.ref, state.n_interior, True, dxb, y_lo, inv_h)[1]
        field = True
    return list_expired((m, mf), dxb, frame, skin), field


#: Relative margin of `list_expired` on the skin, far above the rounding of Δx_b and c(y).
LIST_MARGIN = 1e-10


@njit(cache=True, inline="always")
def list_expired(moved2, dxb, frame, skin):
    """Whether the Verlet list must be rebuilt before the next force evaluation.

    The list holds every pair closer than σ_ij + skin at the build, and stays valid while no
    pair left out can have closed the skin.  Either of two bounds shows that:

    - plain: every displacement, the rigid top wall's shift included, is below skin/2;
    - in the field of `affine_frame`: relative to the build, a pair's separation changes by the
      field's difference, at most g|Δy_ij| with g = |Δx_b|/(y_hi − y_lo), plus two
      displacements from the field u_i, u_j ≤ u (zero for the wall bubbles).  A pair in contact
      is less than σ_max apart in y, so less than σ_max + 2u at the build; no pair left out
      can reach contact while 2u + g(σ_max + 2u) < skin, that is u < (skin − gσ_max)/(2(1+g)).

    The list expires when neither holds: under affine shear the second lasts until the strain
    since the build nears skin/σ_max, where the flow is far from affine the first still holds.

    Parameters
    ----------
    moved2 : tuple of float
        The interior's largest squared displacements since the build, plain and from the field
        (`_max_moved2`) [σ²].
    dxb : float
        `wall_shift` [σ].
    frame : tuple
        `affine_frame`.
    skin : float
        [σ].
    """
    _, inv_h, sigma_max = frame
    plain, off_field = moved2
    if max(plain, dxb * dxb) <= 0.25 * skin * skin:
        return False
    if inv_h == 0.0:
        return True
    g = abs(dxb) * inv_h
    u = 0.5 * ((1.0 - LIST_MARGIN) * skin - g * sigma_max) / (1.0 + g)
    return u <= 0.0 or off_field > u * u


@njit(cache=True, inline="always")
def _forces_at(state, pairs, params, t, rebuild):
    """Walls to time t, Verlet list rebuilt if needed, forces: the shared middle of a step.

    ``rebuild``: the list has expired (`list_expired`).  Only the listed walls
    (``pairs.walls``) are placed, all of them before a rebuild; the caller places all at the
    end of its call.  Returns the (possibly rebuilt) pair list, the observables of the
    evaluation, whether the list was rebuilt and the wall's x_b [σ] and v_b [σ/τ].
    """
    xb, vb = drive(params, t)
    place_listed_walls(state, pairs.walls, xb, vb, False)
    if rebuild:
        place_walls(state, xb, vb)
        pairs = build_pairs(state, params, True)
    obs = compute_forces(state, pairs, params, vb)
    return pairs, obs, rebuild, xb, vb


@njit(cache=True)
def _account(acc, obs, dt, rebuilt):
    """Trapezoidal step of the wall work and the dissipated energy; count a list rebuild.

    Compiled without fast-math (so also where it is inlined): the sums are rounded as written.
    """
    return Accumulators(
        acc.wall_work + 0.5 * dt * (acc.wall_power + obs.wall_power),
        acc.dissipated + 0.5 * dt * (acc.dissipation_rate + obs.dissipation_rate),
        obs.wall_power,
        obs.dissipation_rate,
        acc.n_rebuilds + (1 if rebuilt else 0),
    )


@njit(cache=True, inline="always")
def _not_evaluated():
    """Observables of no evaluation (what a call of zero steps returns): NaN."""
    return Observables(np.nan, 0, np.nan, np.nan, np.nan, np.nan, np.nan, np.nan, np.nan)


@njit(cache=True, fastmath=FASTMATH)
def advance_gear5(state, pairs, params, acc, step0, nsteps):
    """Advance ``nsteps`` Gear-5 steps from step index ``step0`` (t = step·dt).

    Parameters
    ----------
    state : State
        ``pos`` (all bubbles), ``r1 .. r4`` (scaled derivatives of the interior), ``vel`` and
        ``force``, advanced in place; the state between calls is always the corrected one.  The
        interior bubbles are the first ``n_interior`` (contiguous, so that the predictor and
        corrector vectorise); the walls follow the drive.
    pairs : PairList
        The current Verlet list.
    params : Params
        ``hy > 0`` makes y periodic (no walls), ``hy = 0`` leaves it open.
    acc : Accumulators
        The running integrals at step ``step0``.
    step0, nsteps : int

    Returns
    -------
    pairs : PairList
        The (possibly rebuilt) Verlet list.
    acc : Accumulators
        The running integrals at the last step done.
    obs : Observables
        Of the last force evaluation.
    steps_done : int
        ``nsteps``, or fewer when the run blew up (``obs.max_pair_energy`` above
        ``BLOWUP_PAIR_ENERGY`` or NaN; the state is then that of the failed step).
    """
    n_int = state.n_interior
    dt = params.dt
    skin = params.skin
    h = 0.5 * dt * dt / params.mass
    inv_dt = 1.0 / dt
    # predict the first step; afterwards the corrector of step s and the predictor of step s + 1
    # share one pass over the history arrays (half the memory traffic); the last step of the
    # call is only corrected, so the state between calls is always the corrected one
    # flat views (C order: x, y of bubble i at 2i, 2i + 1; the interior is the first 2·n_int
    # values): the predictor and corrector are single loops that vectorise (≈ 7 % per step at
    # N_t = 1280 over the per-bubble, per-axis double loop)
    r0 = state.pos
    m = 2 * n_int
    f0 = r0.reshape(-1)
    f1 = state.r1.reshape(-1)
    f2 = state.r2.reshape(-1)
    f3 = state.r3.reshape(-1)
    f4 = state.r4.reshape(-1)
    fv = state.vel.reshape(-1)
    ff = state.force.reshape(-1)
    obs = _not_evaluated()
    xb = vb = 0.0
    frame = affine_frame(state, params)
    y_lo, inv_h, _ = frame
    for k in range(m):
        _correct_predict(f0, f1, f2, f3, f4, fv, k, 0.0, inv_dt)
    field = False
    dxb = wall_shift(state, pairs, params, (step0 + 1) * dt)
    moved2 = _max_moved2(r0, pairs.ref, n_int, field, dxb, y_lo, inv_h)
    for s in range(nsteps):
        t = (step0 + s + 1) * dt
        expired, field = check_list(moved2, field, state, pairs, dxb, frame, skin)
        pairs, obs, rebuilt, xb, vb = _forces_at(state, pairs, params, t, expired)
        field = field and not rebuilt
        if not obs.max_pair_energy <= BLOWUP_PAIR_ENERGY:  # also true for NaN
            place_walls(state, xb, vb)
            return pairs, acc, obs, s
        acc = _account(acc, obs, dt, rebuilt)
        if s == nsteps - 1:
            for k in range(m):
                corr = h * ff[k] - f2[k]
                f0[k] += G5_C0 * corr
                f1[k] += G5_C1 * corr
                f2[k] += corr
                f3[k] += G5_C3 * corr
                f4[k] += G5_C4 * corr
                fv[k] = f1[k] * inv_dt
        else:
            for k in range(m):
                _correct_predict(f0, f1, f2, f3, f4, fv, k, h * ff[k] - f2[k], inv_dt)
            dxb = wall_shift(state, pairs, params, (step0 + s + 2) * dt)
            moved2 = _max_moved2(r0, pairs.ref, n_int, field, dxb, y_lo, inv_h)
    if nsteps > 0:  # the steps placed only the listed walls
        place_walls(state, xb, vb)
    return pairs, acc, obs, nsteps


@njit(cache=True, fastmath=FASTMATH)
def advance_verlet(state, pairs, params, acc, step0, nsteps):
    """Advance ``nsteps`` velocity-Verlet steps (``state.force`` holds the last evaluation).

    Takes and returns as :func:`advance_gear5` (``state.r1 .. r4`` are not used).
    """
    pos = state.pos
    vel = state.vel
    force = state.force
    n_int = state.n_interior
    dt = params.dt
    skin = params.skin
    hdt = 0.5 * dt / params.mass
    obs = _not_evaluated()
    xb = vb = 0.0
    frame = affine_frame(state, params)
    y_lo, inv_h, _ = frame
    field = False
    for s in range(nsteps):
        t = (step0 + s + 1) * dt
        ref = pairs.ref
        dxb = wall_shift(state, pairs, params, t)
        m = 0.0
        mf = 0.0
        for i in range(n_int):
            for a in range(2):
                vel[i, a] += hdt * force[i, a]
                pos[i, a] += dt * vel[i, a]
            d2, f2 = _moved2_both(pos, ref, i, dxb, y_lo, inv_h)
            m = max(m, d2)
            if field:
                mf = max(mf, f2)
        expired, field = check_list((m, mf), field, state, pairs, dxb, frame, skin)
        pairs, obs, rebuilt, xb, vb = _forces_at(state, pairs, params, t, expired)
        field = field and not rebuilt
        if not obs.max_pair_energy <= BLOWUP_PAIR_ENERGY:  # also true for NaN
            place_walls(state, xb, vb)
            return pairs, acc, obs, s
        for i in range(n_int):
            for a in range(2):
                vel[i, a] += hdt * force[i, a]
        acc = _account(acc, obs, dt, rebuilt)
    if nsteps > 0:  # the steps placed only the listed walls
        place_walls(state, xb, vb)
    return pairs, acc, obs, nsteps
