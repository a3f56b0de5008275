"""The structured arguments of the kernels: NamedTuples of arrays and scalars, named fields.

Inside compiled code a NamedTuple is a struct of its fields (an array field is its data pointer,
shape and strides, never a copy of the data), so a kernel that takes a few of these runs as fast
as one that takes their fields one by one.  Arrays in a struct are shared with the caller: a
kernel writes positions, velocities and forces in place through ``State``.  The scalar structs
(``Observables``, ``Accumulators``) are immutable values; a kernel returns new ones.

A call from Python costs more per struct than per plain argument: numba's dispatcher types each
NamedTuple argument from its class and field names at every call, and boxes each returned one
through its Python class.  So the structs are few and each is passed whole, and Python calls a
kernel per sample, not per step.

Every field keeps one type for all callers, so that each kernel compiles once: float64 arrays
C-contiguous, bubble indices ``uint32``, roles ``int8``, counts and codes Python ``int``, the
rest Python ``float``.  Units: ε = σ = m = 1, τ = σ√(m/ε).
"""

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "FIXED",
    "OSCILLATORY",
    "STEADY",
    "Accumulators",
    "BinStats",
    "FireParams",
    "FireResult",
    "Observables",
    "PairList",
    "Params",
    "State",
    "Stress",
]

# Drive codes (``Params.drive``): position and velocity of the top wall in ``integrate.drive``.
OSCILLATORY = 0
STEADY = 1
FIXED = 2


class State(NamedTuple):
    """The bubbles: what the integrator changes, and what it reads about each bubble.

    Per-bubble arrays have one row per bubble in the engine's memory order (interior first, see
    ``n_interior``).  ``pos``, ``vel``, ``force`` and ``r1 .. r4`` are written in place by the
    kernels; the rest does not change during a run.

    Attributes
    ----------
    pos : ndarray of shape (N, 2)
        Positions [σ], unwrapped in x (every distance uses the minimum image).
    vel : ndarray of shape (N, 2)
        Velocities [σ/τ]; the wall bubbles carry their wall's velocity.
    force : ndarray of shape (N, 2)
        Total force on each bubble from the last evaluation [ε/σ].
    r1, r2, r3, r4 : ndarray of shape (N, 2)
        Gear scaled derivatives r_n = (dtⁿ/n!) dⁿr/dtⁿ [σ] of the interior rows (the wall rows
        are unused).  Velocity Verlet, FIRE, forces and sampling do not read them: shape (0, 2)
        will do there.
    pos0 : ndarray of shape (N, 2)
        Positions at t = 0 [σ]: the walls are placed rigidly relative to them, displacements are
        measured from them.
    diam : ndarray of shape (N,)
        Diameters σ_i [σ].
    roles : ndarray of shape (N,), int8
        0 bottom wall, 1 interior, 2 top wall.
    n_interior : int
        Number of interior bubbles; the integrators move rows ``0 .. n_interior − 1`` only, so the
        interior must come first.
    top, bottom : ndarray of shape (n_top,), (n_bottom,), uint32
        Indices of the top (driven) and bottom (resting) wall bubbles.
    """

    pos: NDArray[np.float64]
    vel: NDArray[np.float64]
    force: NDArray[np.float64]
    r1: NDArray[np.float64]
    r2: NDArray[np.float64]
    r3: NDArray[np.float64]
    r4: NDArray[np.float64]
    pos0: NDArray[np.float64]
    diam: NDArray[np.float64]
    roles: NDArray[np.int8]
    n_interior: int
    top: NDArray[np.uint32]
    bottom: NDArray[np.uint32]


class PairList(NamedTuple):
    """Verlet (half) list: every pair i < j closer than σ_ij + skin, sorted by i.

    Valid while no pair left out can have closed the skin since ``ref``: in a sheared run
    while the bubbles' displacements from the shear's reference field stay below the bound of
    ``integrate.list_expired`` (half the skin without a field); ``neighbors.build_pairs`` builds
    it, the integrators rebuild it.

    Attributes
    ----------
    i, j : ndarray of shape (n_pairs,), uint32
        The two bubbles of each pair (unsigned: no wraparound test on the indices).
    shift : ndarray of shape (n_pairs, 2)
        Image offsets [σ], multiples of the periods: the minimum-image separation is
        r_i − r_j − shift.
    sigma : ndarray of shape (n_pairs,)
        Contact distance σ_ij = (σ_i + σ_j)/2 [σ].
    inv_sigma : ndarray of shape (n_pairs,)
        1/σ_ij [1/σ], so that the force loop needs one division per contact, not two.
    ref : ndarray of shape (N, 2)
        Positions at which the list was built [σ].
    blocks : ndarray of shape (n_blocks + 1,), int64
        Empty for the serial kernels' list.  For the threaded kernels (``blocked``) the pairs
        are grouped by block, those of block b being ``blocks[b] .. blocks[b + 1] − 1``, and
        ``block_of`` holds each bubble's block.
    block_of : ndarray of shape (N,) or (0,), int64
        Block of each bubble at the build (threaded kernels only).
    walls : ndarray of shape (n_listed,), uint32
        The wall bubbles that are in a pair of the list, by their index k in the count over
        ``State.top`` then ``State.bottom``, ascending.  No other wall bubble can touch anything
        before the next build, so the integrators place and clear only these at every step (all
        walls at each build and at the end of a call), and the threaded kernels sum the wall
        forces over these, in the order of the full sums: the same numbers, bit for bit (the
        others add exact zeros).
    """

    i: NDArray[np.uint32]
    j: NDArray[np.uint32]
    shift: NDArray[np.float64]
    sigma: NDArray[np.float64]
    inv_sigma: NDArray[np.float64]
    ref: NDArray[np.float64]
    blocks: NDArray[np.int64]
    block_of: NDArray[np.int64]
    walls: NDArray[np.uint32]


class Params(NamedTuple):
    """The fixed parameters of a run: step, model, box, list skin and drive.

    Attributes
    ----------
    dt : float
        Time step [τ].
    mass : float
        Bubble mass [m].
    damping : float
        Damping coefficient b [√(εm)/σ].
    law : int
        Damping law code (``CONTACT``, ``CONTACT_NORMAL``, ``RESERVOIR`` of the pair laws).
    lx : float
        Period in x [σ].
    ly : float
        Gap L_y between the walls [σ] (stress area, reservoir law's affine flow).
    hy : float
        Period in y [σ], or 0 for an open y direction (sheared stage).
    skin : float
        Verlet-list skin [σ].
    drive : int
        Drive of the top wall: ``OSCILLATORY`` (x_b = p0 sin(p1 t): p0 = A [σ], p1 = ω [1/τ]),
        ``STEADY`` (x_b = p0 t: p0 = L_y γ̇ [σ/τ]) or ``FIXED`` (at rest).
    drive_p0, drive_p1 : float
        Parameters of the drive, as above (unused ones 0).
    """

    dt: float
    mass: float
    damping: float
    law: int
    lx: float
    ly: float
    hy: float
    skin: float
    drive: int
    drive_p0: float
    drive_p1: float


class Observables(NamedTuple):
    """Scalar results of one force evaluation (``forces.compute_forces``).

    Attributes
    ----------
    energy : float
        Elastic energy [ε].
    n_contacts : int
        Overlapping pairs (those with at least one interior bubble).
    dissipation_rate : float
        Dissipated power D ≥ 0 [ε/τ].
    wall_force_top_x, wall_force_top_y : float
        Total force on the top wall bubbles [ε/σ].
    wall_force_bottom_x, wall_force_bottom_y : float
        Total force on the bottom wall bubbles [ε/σ].
    wall_power : float
        Power delivered by the walls, −v_wall F_top,x [ε/τ].
    max_pair_energy : float
        Largest pair energy (1/2)(1 − r/σ_ij)² [ε], NaN if anything went non-finite: the blow-up
        test.
    """

    energy: float
    n_contacts: int
    dissipation_rate: float
    wall_force_top_x: float
    wall_force_top_y: float
    wall_force_bottom_x: float
    wall_force_bottom_y: float
    wall_power: float
    max_pair_energy: float


class Accumulators(NamedTuple):
    """Running integrals of a run, carried from one kernel call to the next.

    W and D are integrated by the trapezoidal rule over the steps, so the powers of the last step
    are kept as the left end of the next interval.

    Attributes
    ----------
    wall_work : float
        Work done by the walls since t = 0, W = ∫ P_w dt [ε].
    dissipated : float
        Energy dissipated since t = 0, ∫ D dt [ε].
    wall_power : float
        P_w at the last step [ε/τ].
    dissipation_rate : float
        D at the last step [ε/τ].
    n_rebuilds : int
        Verlet-list rebuilds done inside the integrators.
    """

    wall_work: float
    dissipated: float
    wall_power: float
    dissipation_rate: float
    n_rebuilds: int


class Stress(NamedTuple):
    """The virial stress tensor of the gap in its three parts (``forces.pair_stress``).

    Element [a, c] of each is σ_ac [ε/σ²] (a, c = x, y); the tensors may be views of one
    (3, 2, 2) array.

    Attributes
    ----------
    elastic : ndarray of shape (2, 2)
        From the spring forces of the pairs.
    dissipative : ndarray of shape (2, 2)
        From the pair damping forces.
    kinetic : ndarray of shape (2, 2)
        −(1/A) Σ_interior m v_a v_c.
    """

    elastic: NDArray[np.float64]
    dissipative: NDArray[np.float64]
    kinetic: NDArray[np.float64]


class BinStats(NamedTuple):
    """Per-bin statistics of one sample (``sampling.bin_stats``), each of shape (n_bins,).

    Attributes
    ----------
    ux, ux_rms : ndarray of shape (n_bins,)
        Mean and within-bin standard deviation of the x-displacement since t = 0 [σ].
    vx, vx_rms : ndarray of shape (n_bins,)
        Mean and within-bin standard deviation of the x-velocity [σ/τ].
    """

    ux: NDArray[np.float64]
    ux_rms: NDArray[np.float64]
    vx: NDArray[np.float64]
    vx_rms: NDArray[np.float64]


class FireParams(NamedTuple):
    """Parameters of a FIRE minimisation in a fully periodic box (``fire.fire_minimize``).

    Attributes
    ----------
    lx, hy : float
        Box periods in x and y [σ].
    skin : float
        Verlet-list skin [σ].
    ftol : float
        Stop when the largest net force on any bubble is below this [ε/σ].
    max_steps : int
        Most FIRE steps.
    dt0, dt_max : float
        Initial and largest FIRE time step [τ].
    """

    lx: float
    hy: float
    skin: float
    ftol: float
    max_steps: int
    dt0: float
    dt_max: float


class FireResult(NamedTuple):
    """Outcome of a FIRE minimisation.

    Attributes
    ----------
    n_steps : int
        Steps taken.
    fmax : float
        Largest net force at the end [ε/σ].
    energy : float
        Elastic energy at the end [ε].
    """

    n_steps: int
    fmax: float
    energy: float
