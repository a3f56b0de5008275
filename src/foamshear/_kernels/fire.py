"""FIRE energy minimisation (Bitzek et al., PRL 97, 170201 (2006)) in a fully periodic box."""

import math

import numpy as np
from numba import njit

from .forces import compute_forces
from .neighbors import build_pairs, max_displacement2


@njit(cache=True)
def fire_minimize(pos, diam, lx, hy, skin, ftol, max_steps, dt0, dt_max):
    """Relax ``pos`` in place to the nearest local minimum of the elastic energy.

    Parameters
    ----------
    pos : ndarray of shape (N, 2)
        Positions [σ], relaxed in place.
    diam : ndarray of shape (N,)
    lx, hy : float
        Box periods in x and y [σ].
    skin : float
        Verlet-list skin [σ].
    ftol : float
        Stop when the largest net force on any bubble is below this [ε/σ].
    max_steps : int
    dt0, dt_max : float
        Initial and largest FIRE time step [τ].

    Returns
    -------
    n_steps : int
    fmax : float
        Largest net force at the end [ε/σ].
    energy : float
        Elastic energy at the end [ε].
    """
    n = pos.shape[0]
    roles = np.ones(n, np.int8)
    empty = np.zeros(0, np.uint32)
    movers = np.arange(n)
    vel = np.zeros((n, 2))
    force = np.zeros((n, 2))
    obs = np.zeros(9)
    f_inc = 1.1
    f_dec = 0.5
    alpha0 = 0.1
    f_alpha = 0.99
    n_min = 5
    alpha = alpha0
    dt = dt0
    since_neg = 0
    pi, pj, off = build_pairs(pos, diam, roles, lx, hy, skin, False)
    ref = pos.copy()
    compute_forces(pos, vel, roles, empty, empty, pi, pj, off, 1.0, 0.0, 0, 0.0, force, obs)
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
            return step, fmax, obs[0]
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
        if max_displacement2(pos, ref, movers) > 0.25 * skin * skin:
            pi, pj, off = build_pairs(pos, diam, roles, lx, hy, skin, False)
            ref[:, :] = pos
        compute_forces(pos, vel, roles, empty, empty, pi, pj, off, 1.0, 0.0, 0, 0.0, force, obs)
    return step + 1, fmax, obs[0]
