"""Bidisperse disk packings with rough walls.

``make_packing`` places N_t disks (50:50, diameters 1 and ``size_ratio``) at random in the cell
x ∈ [0, L_x), y ∈ [−L_y/8, 9L_y/8) at packing fraction φ (sum of disk areas / cell area), relaxes
them with FIRE to the nearest local energy minimum with periodic boundaries in x and y, and then
splits them into the bottom wall (y < 0), the interior (0 ≤ y ≤ L_y) and the top wall (y > L_y).

Above `LARGE_PACKING` bubbles the same random start is put in a memory order of 2σ strips by x
(so that the pair loop stays in cache), and relaxed by the threaded FIRE
(`foamshear._kernels.blocked`, the same result for any number of threads) with the larger
largest step `LARGE_DT_MAX`, which takes about a third of the steps there.  Packings up to
`LARGE_PACKING` bubbles, all those of the paper and the studies, are made as they always were.

GSD layout (frame 0), readable by OVITO and freud:

* ``configuration.box = [L_x, 1.25 L_y, 0, 0, 0, 0]``, ``configuration.dimensions = 2``;
* ``particles.position`` float32, centred in the box as HOOMD expects, i.e. foamshear's (x, y)
  minus (L_x/2, L_y/2);
* ``particles.types = ['bottom', 'interior', 'top']``, ``particles.typeid`` = role;
* ``particles.diameter``, ``particles.mass``;
* ``log/foamshear/position`` float64 (N, 2): exact foamshear coordinates;
  ``log/foamshear/box`` = [L_x, L_y]; ``log/foamshear/attrs`` a JSON string (φ, seed, size ratio,
  FIRE residual, energy).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from foamshear._kernels.blocked import fire_minimize_blocked
from foamshear._kernels.fire import fire_minimize
from foamshear._kernels.structs import FireParams
from foamshear.model.params import PackingParams, ParameterError, default, validate

__all__ = [
    "BOTTOM",
    "INTERIOR",
    "LARGE_DT_MAX",
    "LARGE_PACKING",
    "ROLE_NAMES",
    "TOP",
    "Packing",
    "cell_size",
    "make_packing",
    "open_gsd_for_writing",
]

BOTTOM = 0
INTERIOR = 1
TOP = 2
ROLE_NAMES = ("bottom", "interior", "top")

#: Skin of the Verlet list used while relaxing [σ].
_FIRE_SKIN = 0.4

#: Packings of more bubbles than this are relaxed by the threaded FIRE (module docstring).
LARGE_PACKING = 8192

#: FIRE's largest step [τ] for those; 0.2 below.
LARGE_DT_MAX = 0.5


def open_gsd_for_writing(path: str | os.PathLike[str]) -> Any:
    """A GSD file (``gsd.hoomd``) opened to be written afresh, with the permissions of any new
    file.

    gsd creates its files with mode 0o660 less the umask (0640 where other files get 0644); a file
    created first in the ordinary way keeps its mode when gsd truncates it.
    """
    import gsd.hoomd

    Path(path).open("wb").close()
    return gsd.hoomd.open(path, "w")


@dataclass(frozen=True)
class Packing:
    """A static configuration of disks between two rough walls.

    Attributes
    ----------
    positions : ndarray of shape (N, 2)
        Centres [σ]; x ∈ [0, L_x), y measured from the bottom wall (y = 0).
    diameters : ndarray of shape (N,)
        Diameters [σ].
    roles : ndarray of shape (N,), int8
        ``BOTTOM`` (0), ``INTERIOR`` (1) or ``TOP`` (2).
    box : tuple of float
        (L_x, L_y) [σ]: period in x and the gap between the walls.
    attrs : dict
        Provenance: φ, seed, size ratio, FIRE residual force and energy, ...
    """

    positions: NDArray[np.float64]
    diameters: NDArray[np.float64]
    roles: NDArray[np.int8]
    box: tuple[float, float]
    attrs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pos = np.ascontiguousarray(self.positions, dtype=np.float64)
        diam = np.ascontiguousarray(self.diameters, dtype=np.float64)
        roles = np.ascontiguousarray(self.roles, dtype=np.int8)
        if pos.ndim != 2 or pos.shape[1] != 2:
            raise ValueError(f"positions must have shape (N, 2), got {pos.shape}")
        n = pos.shape[0]
        if diam.shape != (n,):
            raise ValueError(f"diameters must have shape ({n},), got {diam.shape}")
        if roles.shape != (n,):
            raise ValueError(f"roles must have shape ({n},), got {roles.shape}")
        if not np.all(np.isfinite(pos)):
            raise ValueError("positions must be finite")
        if np.any(diam <= 0) or not np.all(np.isfinite(diam)):
            raise ValueError("diameters must be finite and > 0")
        if not np.all(np.isin(roles, (BOTTOM, INTERIOR, TOP))):
            raise ValueError("roles must be 0 (bottom), 1 (interior) or 2 (top)")
        lx, ly = (float(v) for v in self.box)
        if not (lx > 0 and ly > 0):
            raise ValueError(f"box=(Lx, Ly) must be positive, got {self.box}")
        for role in (BOTTOM, INTERIOR, TOP):
            if not np.any(roles == role):
                raise ValueError(
                    f"the packing has no {ROLE_NAMES[role]} bubbles; n_total is too small for "
                    "two walls and an interior (use n_total >= 40)"
                )
        for name, value in (("positions", pos), ("diameters", diam), ("roles", roles)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "box", (lx, ly))

    # -- derived quantities -------------------------------------------------------------------
    @property
    def n_total(self) -> int:
        """Number of bubbles, walls included."""
        return int(self.positions.shape[0])

    @property
    def n_interior(self) -> int:
        """Number of interior (integrated) bubbles."""
        return int(np.count_nonzero(self.roles == INTERIOR))

    @property
    def lx(self) -> float:
        """Period in x [σ]."""
        return self.box[0]

    @property
    def ly(self) -> float:
        """Gap between the walls [σ]."""
        return self.box[1]

    @property
    def phi(self) -> float:
        """Packing fraction of the whole cell, disk area / (L_x · 1.25 L_y)."""
        return float(np.sum(np.pi * self.diameters**2 / 4) / (self.lx * 1.25 * self.ly))

    @property
    def areal_density(self) -> float:
        """Mass per area of the interior, ρ = N_interior m / (L_x L_y) [m/σ²] (m = 1)."""
        return self.n_interior / (self.lx * self.ly)

    def mask(self, role: int) -> NDArray[np.bool_]:
        """Boolean mask of the bubbles with the given role."""
        return np.asarray(self.roles == role)

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def from_arrays(
        cls,
        positions: NDArray[np.floating[Any]],
        diameters: NDArray[np.floating[Any]],
        box: tuple[float, float],
        roles: NDArray[np.integer[Any]] | None = None,
        attrs: dict[str, Any] | None = None,
    ) -> Packing:
        """A packing from a user's own configuration.

        Parameters
        ----------
        positions : array of shape (N, 2)
            Centres [σ], y measured from the bottom wall.
        diameters : array of shape (N,)
        box : (L_x, L_y)
        roles : array of shape (N,), optional
            If omitted, bubbles with y < 0 are the bottom wall and y > L_y the top wall.
        """
        pos = np.asarray(positions, dtype=np.float64)
        if roles is None:
            ly = float(box[1])
            roles = np.full(pos.shape[0], INTERIOR, np.int8)
            roles[pos[:, 1] < 0] = BOTTOM
            roles[pos[:, 1] > ly] = TOP
        return cls(pos, np.asarray(diameters), np.asarray(roles), box, dict(attrs or {}))

    # -- I/O ------------------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write frame 0 of a GSD file (layout in the module docstring), atomically."""
        import gsd.hoomd

        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        lx, ly = self.box
        frame = gsd.hoomd.Frame()
        frame.configuration.box = [lx, 1.25 * ly, 0.0, 0.0, 0.0, 0.0]
        frame.configuration.dimensions = 2
        frame.particles.N = self.n_total
        centred = np.zeros((self.n_total, 3), np.float32)
        centred[:, 0] = self.positions[:, 0] - lx / 2
        centred[:, 1] = self.positions[:, 1] - ly / 2
        frame.particles.position = centred
        frame.particles.types = list(ROLE_NAMES)
        frame.particles.typeid = self.roles.astype(np.uint32)
        frame.particles.diameter = self.diameters.astype(np.float32)
        frame.particles.mass = np.ones(self.n_total, np.float32)
        frame.log["foamshear/position"] = np.array(self.positions, np.float64)
        frame.log["foamshear/diameter"] = np.array(self.diameters, np.float64)
        frame.log["foamshear/box"] = np.array([lx, ly], np.float64)
        frame.log["foamshear/attrs"] = np.frombuffer(
            json.dumps(self.attrs).encode(), dtype=np.uint8
        ).copy()
        with open_gsd_for_writing(tmp) as f:
            f.append(frame)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Packing:
        """Read a packing written by :meth:`save` (or any 2D GSD frame with typeid roles)."""
        import gsd.hoomd

        path = Path(path)
        if not path.is_file():
            raise ValueError(f"packing file {str(path)!r} does not exist")
        try:
            with gsd.hoomd.open(path, "r") as f:
                if len(f) == 0:
                    raise ValueError(f"packing file {str(path)!r} holds no frame")
                frame = f[0]
                log = dict(frame.log)
        except ValueError:
            raise
        except Exception as exc:  # gsd raises RuntimeError/OSError on corrupt files
            raise ValueError(
                f"packing file {str(path)!r} is not a readable GSD file ({exc})"
            ) from None
        if "foamshear/position" in log:
            pos = np.asarray(log["foamshear/position"], np.float64).reshape(-1, 2)
            diam = np.asarray(log["foamshear/diameter"], np.float64)
            lx, ly = (float(v) for v in log["foamshear/box"])
            attrs = json.loads(bytes(np.asarray(log["foamshear/attrs"], np.uint8)).decode())
        else:
            box = frame.configuration.box
            lx, ly = float(box[0]), float(box[1]) / 1.25
            p = np.asarray(frame.particles.position, np.float64)
            pos = np.column_stack([p[:, 0] + lx / 2, p[:, 1] + ly / 2])
            diam = np.asarray(frame.particles.diameter, np.float64)
            attrs = {}
        roles = np.asarray(frame.particles.typeid, np.int8)
        return cls(pos, diam, roles, (lx, ly), attrs)


def cell_size(n_total: int, phi: float, size_ratio: float, aspect: float) -> tuple[float, float]:
    """The cell of `make_packing`: the disks fill L_x × 1.25 L_y at packing fraction φ.

    Parameters
    ----------
    n_total : int
        Bubbles, ``n_total − n_total // 2`` small (σ = 1) and ``n_total // 2`` large.
    phi : float
        Packing fraction of the cell L_x × 1.25 L_y.
    size_ratio : float
        Diameter of the large bubbles [σ].
    aspect : float
        L_x / L_y.

    Returns
    -------
    tuple of float
        L_x, L_y [σ]; L_y is the gap of the sheared packing.
    """
    n_small = n_total - n_total // 2
    n_large = n_total // 2
    disk_area = np.pi / 4 * (n_small + n_large * size_ratio**2)
    ly = math.sqrt(disk_area / (phi * 1.25 * aspect))
    return aspect * ly, ly


def make_packing(
    n_total: int = default(PackingParams, "n_total"),
    phi: float = default(PackingParams, "phi"),
    size_ratio: float = default(PackingParams, "size_ratio"),
    aspect: float = default(PackingParams, "aspect"),
    seed: int = default(PackingParams, "seed"),
    ftol: float = 1e-10,
    max_steps: int = 2_000_000,
) -> Packing:
    """Random bidisperse packing relaxed to an energy minimum, split into walls and interior.

    Parameters
    ----------
    n_total : int
        Number of disks N_t, walls included (≥ 40).
    phi : float
        Packing fraction of the cell, 0 < φ < 1; it must lie above jamming so that the relaxed
        packing carries a force network (≈ 0.84 for ``size_ratio = 2``).
    size_ratio : float
        Diameter of the large disks; the small ones have diameter 1 (σ).
    aspect : float
        L_x / L_y.
    seed : int
        Seed of the random initial positions (numpy ``default_rng``).
    ftol : float
        Largest net force allowed at the minimum [ε/σ].
    max_steps : int
        FIRE step budget.

    Returns
    -------
    Packing
        With ``attrs``: ``phi``, ``seed``, ``size_ratio``, ``aspect``, ``n_total``,
        ``residual_force``, ``energy``, ``pressure``, ``fire_steps``, ``n_rattlers``.
    """
    p = validate(
        PackingParams,
        dict(n_total=n_total, phi=phi, size_ratio=size_ratio, aspect=aspect, seed=seed),
    )
    n_total, phi, size_ratio, aspect, seed = p.n_total, p.phi, p.size_ratio, p.aspect, p.seed
    if not (math.isfinite(ftol) and ftol > 0.0):
        raise ParameterError("ftol", f"must be > 0 (got {ftol!r})", "a finite number, 0 < ftol")
    lx, ly = cell_size(int(n_total), phi, size_ratio, aspect)
    hy = 1.25 * ly
    if min(lx, hy) < 3 * size_ratio:
        raise ParameterError(
            "aspect",
            f"{aspect:g} with n_total={n_total} and size_ratio={size_ratio:g} gives a cell of "
            f"{lx:.3g} x {hy:.3g} σ, too small for the large bubbles",
            f"both sides at least 3 large diameters ({3 * size_ratio:g} σ): an aspect nearer 1, "
            "or a larger n_total",
        )
    rng = np.random.default_rng(seed)
    n_small = n_total - n_total // 2
    diam = np.ones(n_total)
    diam[n_small:] = size_ratio
    rng.shuffle(diam)
    pos = np.column_stack([rng.uniform(0, lx, n_total), rng.uniform(-ly / 8, 9 * ly / 8, n_total)])
    large = n_total > LARGE_PACKING
    if large:  # memory order: 2σ strips by x
        order = np.lexsort((pos[:, 0], np.floor(pos[:, 1] / 2.0)))
        pos, diam = pos[order], diam[order]
    pos = np.ascontiguousarray(pos)
    fire = FireParams(
        lx=float(lx),
        hy=float(hy),
        skin=_FIRE_SKIN,
        ftol=float(ftol),
        max_steps=int(max_steps),
        dt0=0.02,
        dt_max=LARGE_DT_MAX if large else 0.2,
    )
    relaxed = (fire_minimize_blocked if large else fire_minimize)(pos, diam, fire)
    if relaxed.fmax >= ftol:
        raise RuntimeError(
            f"FIRE did not converge in {relaxed.n_steps} steps (largest force "
            f"{relaxed.fmax:.2e} >= ftol={ftol:.0e}); raise max_steps"
        )
    energy = relaxed.energy
    if energy / n_total < 1e-16:
        raise ValueError(
            f"phi={phi} gives an unjammed packing (energy {energy:.1e}: no force network); "
            f"choose phi above jamming (about 0.84 for size_ratio={size_ratio})"
        )
    # wrap into the cell
    pos[:, 0] -= lx * np.floor(pos[:, 0] / lx)
    pos[:, 1] = (pos[:, 1] + ly / 8) - hy * np.floor((pos[:, 1] + ly / 8) / hy) - ly / 8
    roles = np.full(n_total, INTERIOR, np.int8)
    roles[pos[:, 1] < 0] = BOTTOM
    roles[pos[:, 1] > ly] = TOP
    pressure, rattlers = _pressure_and_rattlers(pos, diam, lx, hy)
    attrs = {
        "phi": float(phi),
        "seed": int(seed),
        "size_ratio": float(size_ratio),
        "aspect": float(aspect),
        "n_total": int(n_total),
        "residual_force": float(relaxed.fmax),
        "energy": float(energy),
        "energy_per_bubble": float(energy / n_total),
        "pressure": float(pressure),
        "n_rattlers": int(rattlers),
        "fire_steps": int(relaxed.n_steps),
    }
    return Packing(pos, diam, roles, (lx, ly), attrs)


def _pressure_and_rattlers(
    pos: NDArray[np.float64], diam: NDArray[np.float64], lx: float, hy: float
) -> tuple[float, int]:
    """Virial pressure p = (1/2A) Σ r_ij·F_ij of the periodic packing and its rattler count.

    A rattler is a bubble with fewer than 3 contacts (it carries no load in 2D), found by
    iteratively removing such bubbles.
    """
    from scipy.spatial import cKDTree

    wrapped = np.column_stack([pos[:, 0] % lx, pos[:, 1] % hy])
    tree = cKDTree(wrapped, boxsize=[lx, hy])
    pairs = tree.query_pairs(float(diam.max()), output_type="ndarray")
    d = wrapped[pairs[:, 0]] - wrapped[pairs[:, 1]]
    d[:, 0] -= lx * np.rint(d[:, 0] / lx)
    d[:, 1] -= hy * np.rint(d[:, 1] / hy)
    r = np.hypot(d[:, 0], d[:, 1])
    sij = 0.5 * (diam[pairs[:, 0]] + diam[pairs[:, 1]])
    touching = r < sij
    pairs, r, sij = pairs[touching], r[touching], sij[touching]
    pressure = float(np.sum(r * (1 - r / sij) / sij) / (2 * lx * hy))
    active = np.ones(len(pos), bool)
    while True:
        keep = active[pairs[:, 0]] & active[pairs[:, 1]]
        z = np.bincount(pairs[keep].ravel(), minlength=len(pos))
        drop = active & (z < 3)
        if not drop.any():
            break
        active &= ~drop
    return pressure, int(np.count_nonzero(~active))
