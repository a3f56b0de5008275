"""Cell list and Verlet (half) pair list with a skin.

Geometry: periodic in x with period ``lx``; in y periodic with period ``hy`` when ``hy > 0``
(packing stage), otherwise open (sheared stage).  Positions may be unwrapped in x (the driven wall
moves without bound under steady shear): every distance uses the minimum image.
"""

import math

import numpy as np
from numba import njit, prange

from ._flags import CALLS_PARALLEL, FASTMATH
from .structs import PairList

INTERIOR = 1

#: Pair lists of more bubbles than this are stored overlapping pairs first (`_contacts_first`).
CONTACTS_FIRST_ABOVE = 8192

#: Pairs per segment of that order [pairs].
CONTACTS_FIRST_SEGMENT = 1024

#: Bubbles per run of the threaded cell scan (`build_pairs_threaded`).
SCAN_CHUNK = 1024


@njit(cache=True, inline="always")
def min_image(d, period):
    """Minimum image of a separation of two *wrapped* coordinates (|d| < period).

    ``period <= 0`` means not periodic.
    """
    if period > 0.0:
        half = 0.5 * period
        if d > half:
            return d - period
        if d < -half:
            return d + period
    return d


@njit(cache=True)
def build_pairs(state, params, skip_wall_pairs):
    """All pairs (i < j) closer than σ_ij + ``params.skin``, found through a cell list.

    Parameters
    ----------
    state : State
        ``pos`` [σ] (unwrapped in x is fine), ``diam`` [σ] and ``roles``; pairs of two
        non-interior bubbles are skipped when ``skip_wall_pairs``.
    params : Params
        ``lx`` (period in x [σ]), ``hy`` (period in y [σ], or 0 for an open y direction) and
        ``skin`` (Verlet skin [σ]; the cells are max(σ_ij) + skin wide).
    skip_wall_pairs : bool
        Leave out wall–wall pairs (rigid walls do not need them).

    Returns
    -------
    PairList
        Sorted by i (the list does not depend on the traversal of the cells), with the image
        offsets, σ_ij and 1/σ_ij of each pair and ``ref`` a copy of ``pos``; for more than
        `CONTACTS_FIRST_ABOVE` bubbles each run of `CONTACTS_FIRST_SEGMENT` pairs is then
        reordered, the overlapping pairs first (`_contacts_first`).
    """
    pos = state.pos
    diam = state.diam
    n = pos.shape[0]
    wx, wy, small, ncx, ncy, head, nxt, cell_x, cell_y = _cell_list(state, params)
    # one pass into generous buffers (dense 2D packings list ≈ 2–3 pairs per bubble); a
    # second, exactly sized pass only if they overflow
    cap = 8 * n + 64
    pi = np.empty(cap, np.uint32)
    pj = np.empty(cap, np.uint32)
    count = _scan(wx, wy, diam, state.roles, params.lx, params.hy, params.skin, skip_wall_pairs,
                  small, ncx, ncy, head, nxt, cell_x, cell_y, pi, pj, 0, n)  # fmt: skip
    if count > cap:
        pi = np.empty(count, np.uint32)
        pj = np.empty(count, np.uint32)
        _scan(wx, wy, diam, state.roles, params.lx, params.hy, params.skin, skip_wall_pairs,
              small, ncx, ncy, head, nxt, cell_x, cell_y, pi, pj, 0, n)  # fmt: skip
    pi = pi[:count].copy()
    pj = pj[:count].copy()
    shift, sigma, inv_sigma = _pair_table(pos, diam, pi, pj, params.lx, params.hy)
    if n > CONTACTS_FIRST_ABOVE:
        _contacts_first(pos, pi, pj, shift, sigma, inv_sigma, CONTACTS_FIRST_SEGMENT)
    return _pair_list(state, pi, pj, shift, sigma, inv_sigma)


@njit(cache=True, parallel=CALLS_PARALLEL)
def build_pairs_threaded(state, params, skip_wall_pairs, contacts_first=True):
    """`build_pairs` with the cell scan, the pair table and the order in parallel (numba's
    threads): the same list, bit for bit.

    ``contacts_first=False`` leaves the list sorted by i, for a caller that regroups the pairs
    and orders its own runs (``blocked.build_pairs_blocked``, with `contacts_first_in`).
    """
    pos = state.pos
    diam = state.diam
    n = pos.shape[0]
    wx, wy, small, ncx, ncy, head, nxt, cell_x, cell_y = _cell_list(state, params)
    pi, pj = _scan_chunks(wx, wy, diam, state.roles, params.lx, params.hy, params.skin,
                          skip_wall_pairs, small, ncx, ncy, head, nxt, cell_x, cell_y)  # fmt: skip
    shift, sigma, inv_sigma = _pair_table_threaded(pos, diam, pi, pj, params.lx, params.hy)
    if contacts_first and n > CONTACTS_FIRST_ABOVE:
        _contacts_first_threaded(pos, pi, pj, shift, sigma, inv_sigma, CONTACTS_FIRST_SEGMENT)
    return _pair_list(state, pi, pj, shift, sigma, inv_sigma)


@njit(cache=True)
def _cell_list(state, params):
    """The cells of `build_pairs`: wrapped coordinates ``wx``, ``wy``; ``small`` (too few cells
    for a 3 × 3 stencil: one cell, all pairs); the grid ``ncx`` × ``ncy`` of cells at least
    max(σ_i) + skin wide; the linked lists ``head``, ``nxt`` and every bubble's cell."""
    pos = state.pos
    diam = state.diam
    lx = params.lx
    hy = params.hy
    skin = params.skin
    n = pos.shape[0]
    rc = skin
    for i in range(n):
        rc = max(rc, diam[i] + skin)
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
            wy[i] = pos[i, 1]
        span = y1 - y0 + 1e-9
    ncx = int(lx // rc)
    ncy = max(int(span // rc), 1)
    small = ncx < 3 or (hy > 0.0 and ncy < 3)
    if small:  # too few cells for a 3 × 3 stencil: one cell, all pairs
        ncx = 1
        ncy = 1
    csx = lx / ncx
    csy = span / ncy
    head = -np.ones(ncx * ncy, np.int64)
    nxt = -np.ones(n, np.int64)
    cell_x = np.empty(n, np.int64)
    cell_y = np.empty(n, np.int64)
    for i in range(n - 1, -1, -1):
        cell_x[i] = min(int(wx[i] / csx), ncx - 1)
        cell_y[i] = min(int((wy[i] - y0) / csy), ncy - 1)
        c = cell_x[i] * ncy + cell_y[i]
        nxt[i] = head[c]
        head[c] = i
    return wx, wy, small, ncx, ncy, head, nxt, cell_x, cell_y


@njit(cache=True)
def _pair_list(state, pi, pj, shift, sigma, inv_sigma):
    """The `PairList` of the pairs, ``ref`` a copy of the positions, no blocks."""
    none = np.zeros(0, np.int64)
    walls = listed_walls(state, pi, pj)
    return PairList(pi, pj, shift, sigma, inv_sigma, state.pos.copy(), none, none, walls)


@njit(cache=True)
def listed_walls(state, pi, pj):
    """``PairList.walls`` of the pairs ``pi``, ``pj``: the wall bubbles in a pair, by their
    index in the count over ``state.top`` then ``state.bottom``, ascending."""
    top = state.top
    bottom = state.bottom
    ntop = top.shape[0]
    nwall = ntop + bottom.shape[0]
    paired = np.zeros(state.pos.shape[0], np.bool_)
    for k in range(pi.shape[0]):
        paired[pi[k]] = True
        paired[pj[k]] = True
    out = np.empty(nwall, np.uint32)
    m = 0
    for k in range(nwall):
        i = top[k] if k < ntop else bottom[k - ntop]
        if paired[i]:
            out[m] = k
            m += 1
    return out[:m].copy()


@njit(cache=True, parallel=True)
def _scan_chunks(wx, wy, diam, roles, lx, hy, skin, skip_wall_pairs, small, ncx, ncy, head, nxt,
                 cell_x, cell_y):  # fmt: skip
    """`_scan` of every run of `SCAN_CHUNK` bubbles in parallel, each into its own buffer, then
    the runs joined in order: the pairs of the serial scan in the same order."""
    n = wx.shape[0]
    nch = (n + SCAN_CHUNK - 1) // SCAN_CHUNK
    cap = 8 * SCAN_CHUNK + 64
    bi = np.empty((nch, cap), np.uint32)
    bj = np.empty((nch, cap), np.uint32)
    counts = np.zeros(nch, np.int64)
    for c in prange(nch):
        counts[c] = _scan(wx, wy, diam, roles, lx, hy, skin, skip_wall_pairs, small, ncx, ncy,
                          head, nxt, cell_x, cell_y, bi[c], bj[c], c * SCAN_CHUNK,
                          min(n, (c + 1) * SCAN_CHUNK))  # fmt: skip
    start = np.zeros(nch + 1, np.int64)
    for c in range(nch):
        start[c + 1] = start[c] + counts[c]
    pi = np.empty(start[nch], np.uint32)
    pj = np.empty(start[nch], np.uint32)
    for c in prange(nch):
        k0 = start[c]
        if counts[c] <= cap:
            for q in range(counts[c]):
                pi[k0 + q] = bi[c, q]
                pj[k0 + q] = bj[c, q]
        else:  # the buffer overflowed: the run again, straight into its place
            _scan(wx, wy, diam, roles, lx, hy, skin, skip_wall_pairs, small, ncx, ncy, head, nxt,
                  cell_x, cell_y, pi[k0 : start[c + 1]], pj[k0 : start[c + 1]], c * SCAN_CHUNK,
                  min(n, (c + 1) * SCAN_CHUNK))  # fmt: skip
    return pi, pj


@njit(cache=True, fastmath=FASTMATH)
def _scan(wx, wy, diam, roles, lx, hy, skin, skip_wall_pairs, small, ncx, ncy, head, nxt, cell_x,
          cell_y, pi, pj, i0, i1):  # fmt: skip
    """Walk the bubbles ``i0 .. i1 − 1`` in order over their 3 × 3 cell stencil; store the
    pairs that fit in ``pi``, ``pj`` and return how many there are."""
    cap = pi.shape[0]
    npairs = 0
    reach = 0 if small else 1
    for i in range(i0, i1):
        cx = cell_x[i]
        cy = cell_y[i]
        wall_i = skip_wall_pairs and roles[i] != INTERIOR
        for ox in range(-reach, reach + 1):
            nx = (cx + ox) % ncx
            for oy in range(-reach, reach + 1):
                ny = cy + oy
                if hy > 0.0:
                    ny = ny % ncy
                elif ny < 0 or ny >= ncy:
                    continue
                j = head[nx * ncy + ny]
                while j >= 0:
                    if j > i and not (wall_i and roles[j] != INTERIOR):
                        dx = min_image(wx[i] - wx[j], lx)
                        dy = min_image(wy[i] - wy[j], hy)
                        cut = 0.5 * (diam[i] + diam[j]) + skin
                        if dx * dx + dy * dy < cut * cut:
                            if npairs < cap:
                                pi[npairs] = i
                                pj[npairs] = j
                            npairs += 1
                    j = nxt[j]
    return npairs


@njit(cache=True)
def _contacts_first(pos, pi, pj, shift, sigma, inv_sigma, segment):
    """Reorder each run of ``segment`` pairs of the list in place: the pairs that overlap now
    first, then the others, each in list order.

    The force loop skips a pair that does not overlap with a jump.  Which pairs overlap changes
    little from step to step; for a short list the branch predictor learns the pattern, for a
    long one it cannot, and one listed pair in four mispredicts.  Sorted this way the jump is
    taken in runs, and the loop costs per pair what it costs for a short list (benchmarks/
    README.md, "The pair loop at scale").  Only the order of the sums changes (round-off).
    """
    npairs = pi.shape[0]
    for lo in range(0, npairs, segment):
        _contacts_first_run(pos, pi, pj, shift, sigma, inv_sigma, lo, min(npairs, lo + segment))


@njit(cache=True, parallel=True)
def _contacts_first_threaded(pos, pi, pj, shift, sigma, inv_sigma, segment):
    """`_contacts_first` with the runs in parallel."""
    nseg = (pi.shape[0] + segment - 1) // segment
    for q in prange(nseg):
        lo = q * segment
        hi = min(pi.shape[0], lo + segment)
        _contacts_first_run(pos, pi, pj, shift, sigma, inv_sigma, lo, hi)


@njit(cache=True, parallel=True)
def contacts_first_in(pos, pairs, segment):
    """`_contacts_first` within each group ``pairs.blocks[b] .. pairs.blocks[b + 1] − 1`` of a
    grouped list, in runs of ``segment`` pairs from the start of each group, the groups in
    parallel; ``pairs`` is reordered in place."""
    blocks = pairs.blocks
    for b in prange(blocks.shape[0] - 1):
        for lo in range(blocks[b], blocks[b + 1], segment):
            hi = min(blocks[b + 1], lo + segment)
            _contacts_first_run(pos, pairs.i, pairs.j, pairs.shift, pairs.sigma,
                                pairs.inv_sigma, lo, hi)  # fmt: skip


@njit(cache=True, inline="always")
def _contacts_first_run(pos, pi, pj, shift, sigma, inv_sigma, lo, hi):
    """`_contacts_first` of the pairs ``lo .. hi − 1``."""
    size = hi - lo
    touch = np.empty(size, np.bool_)
    for k in range(lo, hi):
        dx = pos[pi[k], 0] - pos[pj[k], 0] - shift[k, 0]
        dy = pos[pi[k], 1] - pos[pj[k], 1] - shift[k, 1]
        touch[k - lo] = dx * dx + dy * dy < sigma[k] * sigma[k]
    order = np.empty(size, np.int64)
    m = 0
    for touching in (True, False):
        for q in range(size):
            if touch[q] == touching:
                order[m] = lo + q
                m += 1
    ti = pi[order]
    tj = pj[order]
    ts = shift[order]
    tsig = sigma[order]
    tinv = inv_sigma[order]
    for q in range(size):
        pi[lo + q] = ti[q]
        pj[lo + q] = tj[q]
        shift[lo + q, 0] = ts[q, 0]
        shift[lo + q, 1] = ts[q, 1]
        sigma[lo + q] = tsig[q]
        inv_sigma[lo + q] = tinv[q]


@njit(cache=True)
def _pair_table(pos, diam, pi, pj, lx, hy):
    """Image offsets (multiples of the periods), σ_ij and 1/σ_ij of each pair."""
    shift, sigma, inv_sigma = _empty_table(pi.shape[0])
    _pair_rows(pos, diam, pi, pj, lx, hy, shift, sigma, inv_sigma, 0, pi.shape[0])
    return shift, sigma, inv_sigma


@njit(cache=True, parallel=True)
def _pair_table_threaded(pos, diam, pi, pj, lx, hy):
    """`_pair_table` in parallel, in runs of `SCAN_CHUNK` pairs."""
    shift, sigma, inv_sigma = _empty_table(pi.shape[0])
    npairs = pi.shape[0]
    for c in prange((npairs + SCAN_CHUNK - 1) // SCAN_CHUNK):
        k0 = c * SCAN_CHUNK
        _pair_rows(pos, diam, pi, pj, lx, hy, shift, sigma, inv_sigma, k0,
                   min(npairs, k0 + SCAN_CHUNK))  # fmt: skip
    return shift, sigma, inv_sigma


@njit(cache=True, inline="always")
def _empty_table(n):
    """The pair table's arrays for n pairs: image offsets (zero), σ_ij, 1/σ_ij."""
    return np.zeros((n, 2)), np.empty(n), np.empty(n)


@njit(cache=True, inline="always")
def _pair_rows(pos, diam, pi, pj, lx, hy, shift, sigma, inv_sigma, k0, k1):
    """Rows ``k0 .. k1 − 1`` of the pair table.

    One call per run of rows, not per row: inlined once per row, this function cost ≈ 60 ns a
    row, ten times the row's own work (the reference counts of its array arguments, which are
    not pruned across its branch; `benchmarks/README.md`).
    """
    for k in range(np.uint64(k0), np.uint64(k1)):
        i = pi[k]
        j = pj[k]
        shift[k, 0] = lx * math.floor((pos[i, 0] - pos[j, 0]) / lx + 0.5)
        if hy > 0.0:
            shift[k, 1] = hy * math.floor((pos[i, 1] - pos[j, 1]) / hy + 0.5)
        sigma[k] = 0.5 * (diam[i] + diam[j])
        inv_sigma[k] = 1.0 / sigma[k]


@njit(cache=True, fastmath=FASTMATH)
def max_displacement2(state, pairs, movers):
    """Largest squared displacement since ``pairs`` was built, over ``movers`` [σ²].

    ``movers`` lists the bubbles that can move (in a sheared run: the interior bubbles and one
    bubble of the rigid top wall, the others move with it; the bottom wall rests).
    """
    pos = state.pos
    ref = pairs.ref
    m = 0.0
    for k in range(movers.shape[0]):
        i = movers[k]
        dx = pos[i, 0] - ref[i, 0]
        dy = pos[i, 1] - ref[i, 1]
        d2 = dx * dx + dy * dy
        if d2 > m:
            m = d2
    return m
