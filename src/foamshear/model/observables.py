"""Observables of a configuration: bins, stress, contacts, T1 (neighbour-exchange) events.

T1 events (definition used throughout foamshear)
------------------------------------------------
Two interior bubbles i, j are *neighbours* when r_ij < (1 + ξ_in) σ_ij and *apart* when
r_ij > (1 + ξ_out) σ_ij (defaults ξ_in = 0.2, ξ_out = 0.4: the hysteresis keeps contacts that open
and close elastically from counting; in a T1 quartet the separating pair ends up ≈ √3 σ_ij apart).
Between two configurations a and b (one driving period apart, at the same phase), a T1 event is a
quartet (i, j, k, l) in which i, j are neighbours in a and apart in b, while k, l — common
neighbours of i and j in a — are apart in a and neighbours in b.  Each such exchange is counted
once.  Elastic deformation at small strain never produces one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

__all__ = [
    "Bins",
    "contact_pairs",
    "count_t1_events",
    "make_bins",
    "rattlers",
    "wall_shear_stress",
]


@dataclass(frozen=True)
class Bins:
    """Equal-height slabs between y = 0 and y = L_y.

    Attributes
    ----------
    edges : ndarray of shape (n_bins + 1,)
        Bin edges [σ], from 0 to L_y.
    """

    edges: NDArray[np.float64]

    @property
    def n_bins(self) -> int:
        """Number of bins."""
        return len(self.edges) - 1

    @property
    def centers(self) -> NDArray[np.float64]:
        """Bin centres [σ]."""
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    @property
    def height(self) -> float:
        """Bin height [σ]."""
        return float(self.edges[1] - self.edges[0])

    def assign(self, y: NDArray[np.float64], sampled: NDArray[np.bool_]) -> NDArray[np.int32]:
        """Bin index of each bubble (−1 if not ``sampled``); y outside [0, L_y] is clipped."""
        k = np.searchsorted(self.edges, y, side="right") - 1
        out: NDArray[np.int32] = np.clip(k, 0, self.n_bins - 1).astype(np.int32)
        out[~sampled] = -1
        return out


def make_bins(ly: float, bin_height: float = 4.0) -> Bins:
    """Bins of height ≈ ``bin_height`` (rounded so that they tile 0 ≤ y ≤ L_y exactly).

    Parameters
    ----------
    ly : float
        Gap [σ].
    bin_height : float
        Target height [σ]; the paper uses ≈ 2 large-bubble diameters (4σ).
    """
    if not (bin_height > 0):
        raise ValueError(f"bin_height={bin_height} must be > 0 (sigma)")
    if bin_height > ly:
        raise ValueError(f"bin_height={bin_height} must not exceed the gap L_y={ly:.3g}")
    n = max(1, round(ly / bin_height))
    return Bins(np.linspace(0.0, ly, n + 1))


def _neighbour_sets(
    pos: NDArray[np.float64], diam: NDArray[np.float64], lx: float, factor: float
) -> dict[int, set[int]]:
    wrapped = np.column_stack([pos[:, 0] % lx, pos[:, 1] - pos[:, 1].min()])
    tree = cKDTree(wrapped, boxsize=[lx, 1e9])
    pairs = tree.query_pairs(float(diam.max()) * factor, output_type="ndarray")
    d = wrapped[pairs[:, 0]] - wrapped[pairs[:, 1]]
    d[:, 0] -= lx * np.rint(d[:, 0] / lx)
    r = np.hypot(d[:, 0], d[:, 1])
    sij = 0.5 * (diam[pairs[:, 0]] + diam[pairs[:, 1]])
    near = pairs[r < factor * sij]
    out: dict[int, set[int]] = {}
    for i, j in near:
        out.setdefault(int(i), set()).add(int(j))
        out.setdefault(int(j), set()).add(int(i))
    return out


def contact_pairs(
    positions: NDArray[np.float64],
    diameters: NDArray[np.float64],
    lx: float,
    wall: NDArray[np.bool_],
) -> NDArray[np.int64]:
    """The contacts of a configuration, as sorted integer codes i·N + j (i < j).

    A contact is an overlapping pair, r_ij < σ_ij = (σ_i + σ_j)/2, with at least one interior
    bubble (wall–wall pairs left out), periodic in x with period ``lx``, open in y: the pairs
    the engine counts in ``n_contacts`` and `foamshear.linear.response.contacts` lists for the
    static packing.  Codes of two configurations of the same packing compare with
    `numpy.setdiff1d` and `numpy.intersect1d`.

    Parameters
    ----------
    positions : ndarray of shape (N, 2)
        Positions [σ] (x wrapped or not).
    diameters : ndarray of shape (N,)
        Diameters [σ].
    lx : float
        Period in x [σ].
    wall : ndarray of shape (N,), bool
        The wall bubbles.

    Returns
    -------
    ndarray of int64
        Sorted codes i·N + j of the contacts.
    """
    pos = np.asarray(positions, dtype=float)
    diam = np.asarray(diameters, dtype=float)
    n = pos.shape[0]
    wrapped = np.column_stack([pos[:, 0] % lx, pos[:, 1] - pos[:, 1].min()])
    span = float(wrapped[:, 1].max()) + 2 * float(diam.max()) + 1.0
    tree = cKDTree(wrapped, boxsize=[lx, 4 * span])
    pairs = tree.query_pairs(float(diam.max()), output_type="ndarray").astype(np.int64)
    if pairs.size == 0:
        return np.zeros(0, np.int64)
    pairs.sort(axis=1)
    i, j = pairs[:, 0], pairs[:, 1]
    d = wrapped[i] - wrapped[j]
    d[:, 0] -= lx * np.rint(d[:, 0] / lx)
    r = np.hypot(d[:, 0], d[:, 1])
    keep = (r < 0.5 * (diam[i] + diam[j])) & ~(wall[i] & wall[j])
    return np.sort(i[keep] * n + j[keep])


def rattlers(
    positions: NDArray[np.float64],
    diameters: NDArray[np.float64],
    lx: float,
    interior: NDArray[np.bool_],
    dimension: int = 2,
) -> NDArray[np.bool_]:
    """The rattlers of a configuration: interior bubbles with fewer than d + 1 contacts
    (`contact_pairs`, wall contacts included), removed iteratively (a bubble whose contacts
    are rattlers is one too).

    Parameters
    ----------
    positions : ndarray of shape (N, 2)
        Positions [σ].
    diameters : ndarray of shape (N,)
        Diameters [σ].
    lx : float
        Period in x [σ].
    interior : ndarray of shape (N,), bool
        The interior bubbles (the others are wall bubbles, never rattlers).
    dimension : int
        d (2: a disk needs three contacts to be held).

    Returns
    -------
    ndarray of shape (N,), bool
    """
    inner = np.asarray(interior, dtype=bool)
    n = inner.size
    codes = contact_pairs(positions, diameters, lx, ~inner)
    i, j = codes // n, codes % n
    active = np.ones(n, bool)
    while True:
        keep = active[i] & active[j]
        z = np.bincount(np.concatenate([i[keep], j[keep]]), minlength=n)
        drop = active & inner & (z < dimension + 1)
        if not np.any(drop):
            return np.asarray(inner & ~active)
        active &= ~drop


def _pair_ratio(
    pos: NDArray[np.float64], diam: NDArray[np.float64], lx: float, i: int, j: int
) -> float:
    dx = pos[i, 0] - pos[j, 0]
    dx -= lx * np.rint(dx / lx)
    dy = pos[i, 1] - pos[j, 1]
    return float(np.hypot(dx, dy) / (0.5 * (diam[i] + diam[j])))


def count_t1_events(
    pos_a: NDArray[np.float64],
    pos_b: NDArray[np.float64],
    diameters: NDArray[np.float64],
    sampled: NDArray[np.bool_],
    lx: float,
    xi_in: float = 0.2,
    xi_out: float = 0.4,
) -> int:
    """Number of T1 events between configurations a and b (definition in the module docstring).

    Parameters
    ----------
    pos_a, pos_b : ndarray of shape (N, 2)
        Unwrapped positions [σ] (x is compared by minimum image with period ``lx``).
    diameters : ndarray of shape (N,)
    sampled : ndarray of shape (N,), bool
        Bubbles that may take part (the interior).
    lx : float
    xi_in, xi_out : float
        Neighbour and apart thresholds (0 < ξ_in < ξ_out).
    """
    if not (0 < xi_in < xi_out):
        raise ValueError(f"need 0 < xi_in < xi_out, got xi_in={xi_in}, xi_out={xi_out}")
    near_a = _neighbour_sets(pos_a, diameters, lx, 1 + xi_in)
    count = 0
    for i, nbrs in near_a.items():
        if not sampled[i]:
            continue
        for j in nbrs:
            if j <= i or not sampled[j]:
                continue
            if _pair_ratio(pos_b, diameters, lx, i, j) <= 1 + xi_out:
                continue  # i, j did not separate
            common = sorted(nbrs & near_a.get(j, set()))
            for a_idx, k in enumerate(common):
                for ll in common[a_idx + 1 :]:
                    if (
                        _pair_ratio(pos_a, diameters, lx, k, ll) > 1 + xi_out
                        and _pair_ratio(pos_b, diameters, lx, k, ll) < 1 + xi_in
                    ):
                        count += 1
    return count


def wall_shear_stress(wall_force_top_x: Any, lx: float) -> Any:
    """The shear stress the driven wall feels, Σ = −F_top,x / L_x [ε/σ²].

    Parameters
    ----------
    wall_force_top_x : float or ndarray
        x-component of the force the interior exerts on the top (driven) wall [ε/σ].
    lx : float
        Box width [σ].
    """
    return -wall_force_top_x / lx
