"""Cell list and Verlet (half) pair list with a skin.

Geometry: periodic in x with period ``lx``; in y periodic with period ``hy`` when ``hy > 0``
(packing stage), otherwise open (sheared stage).  Positions may be unwrapped in x (the driven wall
moves without bound under steady shear): every distance uses the minimum image.
"""

import math

import numpy as np
from numba import njit

INTERIOR = 1


@njit(cache=True, inline="always")
def min_image(d, period):
    """Minimum-image component of a separation; ``period <= 0`` means not periodic."""
    if period > 0.0:
        return d - period * np.rint(d / period)
    return d


@njit(cache=True)
def build_pairs(pos, roles, lx, hy, rc, skip_wall_pairs):
    """All pairs (i < j) closer than ``rc``, found through a cell list.

    Parameters
    ----------
    pos : ndarray of shape (N, 2)
        Positions [σ].
    roles : ndarray of shape (N,), int8
        Bubble roles; pairs of two non-interior bubbles are skipped when ``skip_wall_pairs``.
    lx : float
        Period in x [σ].
    hy : float
        Period in y [σ], or 0 for an open y direction.
    rc : float
        List cutoff: largest contact distance plus the skin [σ].
    skip_wall_pairs : bool
        Leave out wall–wall pairs (rigid walls do not need them).

    Returns
    -------
    pi, pj : ndarray of shape (n_pairs,), int32
    """
    n = pos.shape[0]
    wx = np.empty(n)
    wy = np.empty(n)
    for i in range(n):
        wx[i] = pos[i, 0] - lx * math.floor(pos[i, 0] / lx)
    if hy > 0.0:
        for i in range(n):
            wy[i] = pos[i, 1] - hy * math.floor(pos[i, 1] / hy)
        y0 = 0.0
        span = hy
    else:
        y0 = pos[0, 1]
        y1 = pos[0, 1]
        for i in range(n):
            y0 = min(y0, pos[i, 1])
            y1 = max(y1, pos[i, 1])
        for i in range(n):
            wy[i] = pos[i, 1]
        span = y1 - y0 + 1e-9
    ncx = int(lx // rc)
    ncy = int(span // rc)
    if hy <= 0.0:
        ncy = max(ncy, 1)
    cap = 16 * n + 64
    pi = np.empty(cap, np.int32)
    pj = np.empty(cap, np.int32)
    npairs = 0
    rc2 = rc * rc
    if ncx < 3 or (hy > 0.0 and ncy < 3):
        # small cells: brute force over all pairs
        for i in range(n):
            for j in range(i + 1, n):
                if skip_wall_pairs and roles[i] != INTERIOR and roles[j] != INTERIOR:
                    continue
                dx = min_image(wx[i] - wx[j], lx)
                dy = min_image(wy[i] - wy[j], hy)
                if dx * dx + dy * dy < rc2:
                    if npairs == cap:
                        cap *= 2
                        pi = _grow(pi, cap)
                        pj = _grow(pj, cap)
                    pi[npairs] = i
                    pj[npairs] = j
                    npairs += 1
        return pi[:npairs].copy(), pj[:npairs].copy()
    csx = lx / ncx
    csy = span / ncy
    head = -np.ones(ncx * ncy, np.int64)
    nxt = -np.ones(n, np.int64)
    for i in range(n):
        cx = min(int(wx[i] / csx), ncx - 1)
        cy = min(int((wy[i] - y0) / csy), ncy - 1)
        c = cx * ncy + cy
        nxt[i] = head[c]
        head[c] = i
    for cx in range(ncx):
        for cy in range(ncy):
            i = head[cx * ncy + cy]
            while i >= 0:
                for ox in range(-1, 2):
                    nx = (cx + ox) % ncx
                    for oy in range(-1, 2):
                        ny = cy + oy
                        if hy > 0.0:
                            ny = ny % ncy
                        elif ny < 0 or ny >= ncy:
                            continue
                        j = head[nx * ncy + ny]
                        while j >= 0:
                            if j > i and not (
                                skip_wall_pairs and roles[i] != INTERIOR and roles[j] != INTERIOR
                            ):
                                dx = min_image(wx[i] - wx[j], lx)
                                dy = min_image(wy[i] - wy[j], hy)
                                if dx * dx + dy * dy < rc2:
                                    if npairs == cap:
                                        cap *= 2
                                        pi = _grow(pi, cap)
                                        pj = _grow(pj, cap)
                                    pi[npairs] = i
                                    pj[npairs] = j
                                    npairs += 1
                            j = nxt[j]
                i = nxt[i]
    # sort by i (then j) so that the force loop walks memory in order and the list is
    # independent of the cell traversal
    order = np.argsort(pi[:npairs].astype(np.int64) * n + pj[:npairs])
    return pi[:npairs][order].copy(), pj[:npairs][order].copy()


@njit(cache=True)
def _grow(a, cap):
    b = np.empty(cap, a.dtype)
    b[: a.shape[0]] = a
    return b


@njit(cache=True)
def max_displacement2(pos, ref, lx):
    """Largest squared displacement of any bubble since the list was built [σ²]."""
    m = 0.0
    for i in range(pos.shape[0]):
        dx = pos[i, 0] - ref[i, 0]
        dy = pos[i, 1] - ref[i, 1]
        d2 = dx * dx + dy * dy
        if d2 > m:
            m = d2
    return m
