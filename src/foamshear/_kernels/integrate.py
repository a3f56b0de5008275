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

OSCILLATORY = 0
STEADY = 1
FIXED = 2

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
def drive(kind, p0, p1, t):
    """Position and velocity of the top wall at time t.

    ``OSCILLATORY``: x_b = p0 sin(p1 t) (p0 = A, p1 = ω); ``STEADY``: x_b = p0 t (p0 = L_y γ̇);
    ``FIXED``: the wall does not move.
    """
    if kind == OSCILLATORY:
        return p0 * np.sin(p1 * t), p0 * p1 * np.cos(p1 * t)
    if kind == STEADY:
        return p0 * t, p0
    return 0.0, 0.0


@njit(cache=True)
def place_walls(pos, vel, pos0, top, bottom, xb, vb):
    """Move the top wall rigidly to x0 + x_b, with velocity (v_b, 0); the bottom wall rests."""
    for k in range(top.shape[0]):
        i = top[k]
        pos[i, 0] = pos0[i, 0] + xb
        pos[i, 1] = pos0[i, 1]
        vel[i, 0] = vb
        vel[i, 1] = 0.0
    for k in range(bottom.shape[0]):
        i = bottom[k]
        pos[i, 0] = pos0[i, 0]
        pos[i, 1] = pos0[i, 1]
        vel[i, 0] = 0.0
        vel[i, 1] = 0.0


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


@njit(cache=True, fastmath=FASTMATH)
def _max_moved2(pos, ref, n):
    """Largest squared displacement of the first n bubbles since the Verlet list was built."""
    m = 0.0
    for i in range(n):
        m = max(m, _moved2(pos, ref, i))
    return m


@njit(cache=True, inline="always")
def _forces_at(
    pos, vel, force, pos0, diam, roles, top, bottom, pi, pj, off, ref, lx, hy, ly, skin,
    b, law, kind, p0, p1, t, interior_moved, acc, obs,
):  # fmt: skip
    """Walls to time t, Verlet list rebuilt if needed, forces: the shared middle of a step.

    ``interior_moved``: an interior bubble moved more than half the skin; the rigid top wall is
    checked here.  Returns the (possibly rebuilt) pair list.
    """
    xb, vb = drive(kind, p0, p1, t)
    place_walls(pos, vel, pos0, top, bottom, xb, vb)
    rebuild = interior_moved
    if top.shape[0] > 0 and _moved2(pos, ref, top[0]) > 0.25 * skin * skin:
        rebuild = True
    if rebuild:
        pi, pj, off = build_pairs(pos, diam, roles, lx, hy, skin, True)
        ref[:, :] = pos
        acc[4] += 1.0
    compute_forces(pos, vel, roles, top, bottom, pi, pj, off, ly, b, law, vb, force, obs)
    return pi, pj, off


@njit(cache=True)
def _account(acc, obs, dt):
    """Trapezoidal integration of wall work and dissipation; acc = [W, D, P_w, P_d, nrebuild]."""
    acc[0] += 0.5 * dt * (acc[2] + obs[7])
    acc[1] += 0.5 * dt * (acc[3] + obs[2])
    acc[2] = obs[7]
    acc[3] = obs[2]


@njit(cache=True, fastmath=FASTMATH)
def advance_gear5(
    r0, r1, r2, r3, r4, vel, force, pos0, diam, roles, n_int, top, bottom,
    pi, pj, off, ref, lx, hy, ly, skin, b, law, mass, kind, p0, p1, dt, step0, nsteps, acc, obs,
):  # fmt: skip
    """Advance ``nsteps`` Gear-5 steps from step index ``step0`` (t = step·dt).

    ``r0`` holds positions (all bubbles), ``r1..r4`` the scaled derivatives of the interior,
    ``vel`` the velocities.  The interior bubbles are the first ``n_int`` (contiguous, so that
    the predictor and corrector vectorise).  ``hy > 0`` makes y periodic (no walls), ``hy = 0``
    leaves it open.
    Returns the (possibly rebuilt) pair list, its offsets and the number of steps done: fewer
    than ``nsteps`` when the run blew up (the state is then that of the failed step).
    """
    half_skin2 = 0.25 * skin * skin
    h = 0.5 * dt * dt / mass
    inv_dt = 1.0 / dt
    # predict the first step; afterwards the corrector of step s and the predictor of step s + 1
    # share one pass over the history arrays (half the memory traffic); the last step of the
    # call is only corrected, so the state between calls is always the corrected one
    # flat views (C order: x, y of bubble i at 2i, 2i + 1; the interior is the first 2·n_int
    # values): the predictor and corrector are single loops that vectorise (≈ 7 % per step at
    # N_t = 1280 over the per-bubble, per-axis double loop)
    m = 2 * n_int
    f0 = r0.reshape(-1)
    f1 = r1.reshape(-1)
    f2 = r2.reshape(-1)
    f3 = r3.reshape(-1)
    f4 = r4.reshape(-1)
    fv = vel.reshape(-1)
    ff = force.reshape(-1)
    for k in range(m):
        _correct_predict(f0, f1, f2, f3, f4, fv, k, 0.0, inv_dt)
    moved2 = _max_moved2(r0, ref, n_int)
    for s in range(nsteps):
        t = (step0 + s + 1) * dt
        pi, pj, off = _forces_at(
            r0, vel, force, pos0, diam, roles, top, bottom, pi, pj, off, ref, lx, hy, ly, skin,
            b, law, kind, p0, p1, t, moved2 > half_skin2, acc, obs,
        )  # fmt: skip
        if not obs[8] <= BLOWUP_PAIR_ENERGY:  # also true for NaN
            return pi, pj, off, s
        _account(acc, obs, dt)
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
            moved2 = _max_moved2(r0, ref, n_int)
    return pi, pj, off, nsteps


@njit(cache=True, fastmath=FASTMATH)
def advance_verlet(
    pos, vel, force, pos0, diam, roles, n_int, top, bottom,
    pi, pj, off, ref, lx, hy, ly, skin, b, law, mass, kind, p0, p1, dt, step0, nsteps, acc, obs,
):  # fmt: skip
    """Advance ``nsteps`` velocity-Verlet steps (``force`` holds the last evaluation).

    Returns as :func:`advance_gear5`.
    """
    half_skin2 = 0.25 * skin * skin
    hdt = 0.5 * dt / mass
    for s in range(nsteps):
        t = (step0 + s + 1) * dt
        moved2 = 0.0
        for i in range(n_int):
            for a in range(2):
                vel[i, a] += hdt * force[i, a]
                pos[i, a] += dt * vel[i, a]
            moved2 = max(moved2, _moved2(pos, ref, i))
        pi, pj, off = _forces_at(
            pos, vel, force, pos0, diam, roles, top, bottom, pi, pj, off, ref, lx, hy, ly, skin,
            b, law, kind, p0, p1, t, moved2 > half_skin2, acc, obs,
        )  # fmt: skip
        if not obs[8] <= BLOWUP_PAIR_ENERGY:  # also true for NaN
            return pi, pj, off, s
        for i in range(n_int):
            for a in range(2):
                vel[i, a] += hdt * force[i, a]
        _account(acc, obs, dt)
    return pi, pj, off, nsteps
