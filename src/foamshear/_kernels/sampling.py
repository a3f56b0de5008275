"""Per-bin statistics at sample times."""

import math

import numpy as np
from numba import njit


@njit(cache=True)
def bin_stats(pos, pos0, vel, bins, nbins, out):
    """Mean and within-bin rms of the x-displacement and x-velocity per bin.

    Parameters
    ----------
    pos, pos0, vel : ndarray of shape (N, 2)
        Current and initial (t = 0) positions [σ], velocities [σ/τ].
    bins : ndarray of shape (N,), int32
        Bin of each bubble, −1 for bubbles that are not sampled (walls).
    out : ndarray of shape (4, nbins)
        Overwritten with mean u_x, rms u_x [σ], mean v_x, rms v_x [σ/τ]; rms is the standard
        deviation within the bin.
    """
    s = np.zeros((5, nbins))
    for i in range(pos.shape[0]):
        k = bins[i]
        if k < 0:
            continue
        u = pos[i, 0] - pos0[i, 0]
        v = vel[i, 0]
        s[0, k] += 1.0
        s[1, k] += u
        s[2, k] += u * u
        s[3, k] += v
        s[4, k] += v * v
    for k in range(nbins):
        c = s[0, k]
        if c > 0:
            mu = s[1, k] / c
            mv = s[3, k] / c
            out[0, k] = mu
            out[1, k] = math.sqrt(max(s[2, k] / c - mu * mu, 0.0))
            out[2, k] = mv
            out[3, k] = math.sqrt(max(s[4, k] / c - mv * mv, 0.0))
        else:
            for q in range(4):
                out[q, k] = np.nan
