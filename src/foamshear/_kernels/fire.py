"""FIRE energy minimisation (Bitzek et al., PRL 97, 170201 (2006)) in a fully periodic box."""

import math

import numpy as np
from numba import njit

from .forces import compute_forces
from .neighbors import build_pairs, max_displacement2
from .structs import FIXED, FireResult, Params, State

#: FIRE's constants (Bitzek et al. 2006): step growth and cut, initial mixing α₀, its decay, and
#: the downhill steps before the step may grow.
F_INC = 1.1
F_DEC = 0.5
ALPHA0 = 0.1
F_ALPHA = 0.99
N_MIN = 5


@njit(cache=True)
def fire_setup(pos, diam, fire):
    """The kernels' arguments of a FIRE minimisation: every bubble interior, no walls, no
    damping (the elastic energy alone), at rest; ``pos`` shared, not copied.

    Returns
    -------
    state : State
    params : Params
    movers : ndarray of int64
        Every bubble (all of them move).
    """
    n = pos.shape[0]
    empty = np.zeros(0, np.uint32)
    no_history = np.zeros((0, 2))
    state = State(
        pos, np.zeros((n, 2)), np.zeros((n, 2)), no_history, no_history, no_history,
        no_history, pos, diam, np.ones(n, np.int8), n, empty, empty,
    )  # fmt: skip
    params = Params(fire.dt0, 1.0, 0.0, 0, fire.lx, 1.0, fire.hy, fire.skin, FIXED, 0.0, 0.0)
    return state, params, np.arange(n)


@njit(cache=True)
def fire_minimize(pos, diam, fire):
    """Relax ``pos`` in place to the nearest local minimum of the elastic energy.

    Parameters
    ----------
    pos : ndarray of shape (N, 2)
        Positions [σ], relaxed in place.
    diam : ndarray of shape (N,)
        Diameters [σ].
    fire : FireParams
        Box periods, Verlet skin, force tolerance, step limit and FIRE time steps.

    Returns
    -------
    FireResult
        Steps taken, largest net force [ε/σ] and elastic energy [ε] at the end.
    """
    n = pos.shape[0]
    state, params, movers = fire_setup(pos, diam, fire)
    vel = state.vel
    force = state.force
    ftol = fire.ftol
    max_steps = fire.max_steps
    dt_max = fire.dt_max
    f_inc = F_INC
    f_dec = F_DEC
    alpha0 = ALPHA0
    f_alpha = F_ALPHA
    n_min = N_MIN
    alpha = alpha0
    dt = fire.dt0
    since_neg = 0
    pairs = build_pairs(state, params, False)
    obs = compute_forces(state, pairs, params, 0.0)
    fmax = 0.0
    step = 0
    for step in range(max_steps):
        fmax = 0.0
        for i in range(n):
            f2 = force[i, 0] ** 2 + force[i, 1] ** 2
            if f2 > fmax:
                fmax = f2
        fmax = math.sqrt(fmax)
        if fmax < ftol:
            return FireResult(step, fmax, obs.energy)
        power = 0.0
        vnorm = 0.0
        fnorm = 0.0
        for i in range(n):
            power += force[i, 0] * vel[i, 0] + force[i, 1] * vel[i, 1]
            vnorm += vel[i, 0] ** 2 + vel[i, 1] ** 2
            fnorm += force[i, 0] ** 2 + force[i, 1] ** 2
        vnorm = math.sqrt(vnorm)
        fnorm = math.sqrt(fnorm)
        if power > 0.0:
            scale = alpha * vnorm / fnorm if fnorm > 0.0 else 0.0
            for i in range(n):
                for a in range(2):
                    vel[i, a] = (1.0 - alpha) * vel[i, a] + scale * force[i, a]
            since_neg += 1
            if since_neg > n_min:
                dt = min(dt * f_inc, dt_max)
                alpha *= f_alpha
        else:
            since_neg = 0
            dt *= f_dec
            alpha = alpha0
            for i in range(n):
                # step back half a step (FIRE 2.0 correction) and stop
                pos[i, 0] -= 0.5 * dt * vel[i, 0]
                pos[i, 1] -= 0.5 * dt * vel[i, 1]
                vel[i, 0] = 0.0
                vel[i, 1] = 0.0
        # semi-implicit Euler (MD step with unit masses)
        for i in range(n):
            for a in range(2):
                vel[i, a] += dt * force[i, a]
                pos[i, a] += dt * vel[i, a]
        if max_displacement2(state, pairs, movers) > 0.25 * fire.skin * fire.skin:
            pairs = build_pairs(state, params, False)
        obs = compute_forces(state, pairs, params, 0.0)
    return FireResult(step + 1, fmax, obs.energy)
