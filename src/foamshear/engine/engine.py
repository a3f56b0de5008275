"""The engine: the state of one run, its time stepping, and the observers called along it.

An `Engine` holds the bubbles of a `~foamshear.model.packing.Packing` driven by a
`~foamshear.model.protocols.Protocol`, with the kernels' structured arguments
(`foamshear._kernels.structs`) as its state.  `Engine.run` advances it with the compiled
integrator and calls the attached observers between kernel calls, when their trigger says so
(HOOMD-blue's ``Simulation`` with its writers and ``hoomd.trigger.Periodic`` is the model)::

    engine = Engine(packing, Oscillatory(amplitude=0.8, omega=0.1), dt=0.01, chunk=10)
    stress = []
    engine.attach(lambda e: stress.append(e.measure().stress_elastic), Periodic(100))
    engine.run(10_000)

The chunk grid
--------------
The kernel is called for at most ``chunk`` steps at a time, and its calls end at the multiples of
``chunk`` (counted from step 0): those are the chunk boundaries, where observers are called, a
stop request takes effect and the Verlet list may be rebuilt.  Where a call ends matters to the
last bit for the Gear integrator (inside a call its corrector and the next step's predictor share
one pass, which rounds differently from a corrector that ends a call and a predictor that starts
the next), so the grid is a property of the engine, not of the observers: attaching or detaching
an observer never changes the trajectory, and ``run(a)`` followed by ``run(b)`` is bit-identical
to ``run(a + b)`` when ``a`` ends on the grid.  A trigger must fire on the grid only.

Bit-identical restarts
----------------------
`Engine.snapshot` and `Engine.restore` save and set the integration state.  `restore` builds a
fresh Verlet list, whose pair order decides the rounding of the force sums; with
``rebuild_every`` the engine builds one at every multiple of it too, so a run restored from a
snapshot taken at such a step continues bit for bit as the uninterrupted run does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from foamshear._kernels.blocked import (
    advance_gear5_blocked,
    advance_verlet_blocked,
    build_pairs_blocked,
    compute_forces_blocked,
    observe_blocked,
    sample_blocked,
)
from foamshear._kernels.forces import compute_forces, observe
from foamshear._kernels.integrate import (
    BLOWUP_PAIR_ENERGY,
    BLOWUP_RATIO,
    advance_gear5,
    advance_verlet,
    place_walls,
)
from foamshear._kernels.neighbors import build_pairs
from foamshear._kernels.sampling import sample
from foamshear._kernels.structs import (
    Accumulators,
    BinStats,
    Observables,
    PairList,
    Params,
    State,
    Stress,
)
from foamshear.engine.progress import ProgressCallback, as_progress
from foamshear.engine.progress import finish as finish_progress
from foamshear.model.observables import Bins
from foamshear.model.packing import BOTTOM, INTERIOR, TOP, Packing
from foamshear.model.params import EngineParams, ParameterError, default, validate
from foamshear.model.potentials import damping_law_code
from foamshear.model.protocols import Oscillatory, Protocol

__all__ = [
    "REORDER_REBUILDS",
    "SKIN",
    "THREADED_ABOVE",
    "Action",
    "At",
    "Engine",
    "Measurement",
    "Observer",
    "Periodic",
    "ProgressCallback",
    "SimulationError",
    "Trigger",
    "bin_members",
    "kernels_cached",
]

#: Verlet-list skin [σ].
SKIN = 0.4

#: A threaded engine re-sorts its memory order (`Engine.reorder`) at the first chunk boundary
#: after this many Verlet-list rebuilds since the last sort.
REORDER_REBUILDS = 50

#: From this many bubbles on, an engine left to choose (``threads=None``) runs the threaded
#: kernels (`foamshear._kernels.blocked`) on all of numba's threads; below, the serial ones,
#: whose per-step cost is then smaller than the threads' start-up (`benchmarks/scaling.py`).
THREADED_ABOVE = 4096


def resolve_threads(threads: int | None, n_bubbles: int) -> int:
    """Threads an engine runs with: ``threads``, or by `THREADED_ABOVE` when None.

    1 means the serial kernels; more the threaded ones, whose results do not depend on the
    number (`foamshear._kernels.blocked`).  With ``threads=None`` above the threshold the
    threaded kernels run even where numba has a single thread, so that a run's numbers do not
    depend on the machine's core count.  Returns 0 for "threaded, with numba's thread count".
    """
    most = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    if threads is None:
        return 0 if n_bubbles >= THREADED_ABOVE else 1
    if isinstance(threads, bool) or int(threads) != threads or not 1 <= int(threads) <= most:
        raise ParameterError(
            "threads",
            f"{threads!r} is out of range",
            f"an integer from 1 to {most} (numba's thread count, NUMBA_NUM_THREADS)",
        )
    return int(threads)


def _kernels_of(blocked: bool, integrator: str) -> tuple[Any, Any, Any, Any, Any]:
    """The kernels of an engine: integrator, list build, forces, observe and sample, threaded
    (``blocked``, `foamshear._kernels.blocked`) or serial."""
    gear = integrator == "gear"
    if blocked:
        advance = advance_gear5_blocked if gear else advance_verlet_blocked
        return advance, build_pairs_blocked, compute_forces_blocked, observe_blocked, sample_blocked
    return advance_gear5 if gear else advance_verlet, build_pairs, compute_forces, observe, sample


def kernels_cached(threads: int | None, n_bubbles: int, integrator: str) -> bool:
    """Whether numba's cache of this build holds every kernel that a run of an engine of
    ``threads`` (`resolve_threads`) on ``n_bubbles`` calls: its integrator, list build, and
    measuring kernels (with and without profiles).  False: its first steps or measurements
    compile the missing ones (a minute or more), later runs load them."""
    from foamshear._kernels._cache import cache_dir

    advance, build, _, observe_, sample_ = _kernels_of(
        resolve_threads(threads, n_bubbles) != 1, integrator
    )
    for kernel in (advance, build, observe_, sample_):  # compute_forces: compiled with observe
        fn = kernel.py_func  # numba's index file: <module>.<function>-<line>.py3XX.nbi
        name = f"{fn.__module__.rsplit('.', 1)[-1]}.{fn.__name__}"
        if not any(cache_dir().glob(f"*/{name}-*.nbi")):
            return False
    return True


class SimulationError(RuntimeError):
    """A run that blew up (NaN or runaway overlap); the last checkpoint is kept."""


# ------------------------------------------------------------------------------------------------
# Triggers and observers
# ------------------------------------------------------------------------------------------------
class Trigger:
    """When an observer is called: a set of steps.

    A subclass defines `next_step`; ``trigger(step)`` tells whether ``step`` is in the set.
    """

    def next_step(self, step: int) -> int | None:
        """The first step of the set after ``step`` (None: there is none)."""
        raise NotImplementedError

    def on_grid(self, chunk: int) -> bool:
        """Whether every step of the set is a multiple of ``chunk`` (a subclass that cannot tell
        says True; the engine then checks each step as it comes)."""
        return True

    def __call__(self, step: int) -> bool:
        return self.next_step(step - 1) == step


@dataclass(frozen=True)
class Periodic(Trigger):
    """Every ``period`` steps from ``start``: steps start + k·period (k ≥ 0) below ``stop``.

    Parameters
    ----------
    period : int
        Steps between calls, ≥ 1.
    start : int
        First step, ≥ 0.
    stop : int, optional
        No call at this step or after it.
    """

    period: int
    start: int = 0
    stop: int | None = None

    def __post_init__(self) -> None:
        if int(self.period) < 1:
            raise ValueError(f"Periodic: period={self.period} must be >= 1")
        if int(self.start) < 0:
            raise ValueError(f"Periodic: start={self.start} must be >= 0")

    def next_step(self, step: int) -> int | None:
        if step < self.start:
            nxt = self.start
        else:
            nxt = self.start + ((step - self.start) // self.period + 1) * self.period
        return None if self.stop is not None and nxt >= self.stop else nxt

    def on_grid(self, chunk: int) -> bool:
        return self.period % chunk == 0 and self.start % chunk == 0

    def __call__(self, step: int) -> bool:
        return (
            step >= self.start
            and (step - self.start) % self.period == 0
            and (self.stop is None or step < self.stop)
        )


class At(Trigger):
    """At the given steps.

    Parameters
    ----------
    steps : iterable of int
        The steps (≥ 0, any order, repeats ignored).
    """

    def __init__(self, steps: Iterable[int]) -> None:
        self.steps: tuple[int, ...] = tuple(sorted({int(s) for s in steps}))
        if self.steps and self.steps[0] < 0:
            raise ValueError(f"At: steps must be >= 0, got {self.steps[0]}")

    def next_step(self, step: int) -> int | None:
        k = int(np.searchsorted(self.steps, step, side="right"))
        return self.steps[k] if k < len(self.steps) else None

    def on_grid(self, chunk: int) -> bool:
        return all(s % chunk == 0 for s in self.steps)

    def __call__(self, step: int) -> bool:
        k = int(np.searchsorted(self.steps, step))
        return k < len(self.steps) and self.steps[k] == step

    def __repr__(self) -> str:
        return f"At({list(self.steps)})"


#: What an observer does: called with the engine (what it returns is ignored; it ends the run by
#: calling `Engine.stop`).
Action = Callable[["Engine"], Any]


@dataclass(frozen=True, eq=False)
class Observer:
    """An action attached to an engine, and the trigger that says when it is called.

    Attributes
    ----------
    action : callable
        ``action(engine)``; it may call ``engine.stop()`` to end the run at this step.
    trigger : Trigger
        The steps at which it is called.
    """

    action: Action
    trigger: Trigger


# ------------------------------------------------------------------------------------------------
# What one configuration measures
# ------------------------------------------------------------------------------------------------
class Measurement(NamedTuple):
    """The observables of the current configuration (`Engine.measure`).

    Attributes
    ----------
    step : int
        Step of the configuration.
    time : float
        Its time t = step·dt [τ].
    stress_elastic, stress_dissipative, stress_kinetic : ndarray of shape (2, 2)
        The virial stress tensor of the gap in its three parts, element [a, c] = σ_ac [ε/σ²]:
        σ_ac = −(1/A) Σ_pairs w_ij F_ij,a r_ij,c over the spring and the damping forces, and
        −(1/A) Σ_interior m v_a v_c (A = L_x L_y, w_ij the fraction of the bond in the gap).
    energy_elastic : float
        Elastic energy Σ_pairs (1/2)(1 − r_ij/σ_ij)² [ε].
    energy_kinetic : float
        Kinetic energy of the interior bubbles, (1/2) m Σ v² [ε].
    n_contacts : int
        Overlapping pairs with at least one interior bubble.
    dissipation_rate : float
        Dissipated power D ≥ 0 [ε/τ].
    wall_force_top, wall_force_bottom : tuple of float
        (x, y) force on the top and on the bottom wall bubbles [ε/σ].
    wall_work : float
        Work done by the walls since t = 0, ∫ P_w dt (trapezoidal rule over the steps) [ε].
    dissipated : float
        Energy dissipated since t = 0, ∫ D dt [ε].
    ux, ux_rms : ndarray of shape (n_bins,), or None
        With ``bins``: per bin, mean and standard deviation of the x-displacement from t = 0 of
        its interior bubbles [σ] (NaN in an empty bin).
    vx, vx_rms : ndarray of shape (n_bins,), or None
        With ``bins``: the same of the x-velocity [σ/τ].
    """

    step: int
    time: float
    stress_elastic: NDArray[np.float64]
    stress_dissipative: NDArray[np.float64]
    stress_kinetic: NDArray[np.float64]
    energy_elastic: float
    energy_kinetic: float
    n_contacts: int
    dissipation_rate: float
    wall_force_top: tuple[float, float]
    wall_force_bottom: tuple[float, float]
    wall_work: float
    dissipated: float
    ux: NDArray[np.float64] | None = None
    ux_rms: NDArray[np.float64] | None = None
    vx: NDArray[np.float64] | None = None
    vx_rms: NDArray[np.float64] | None = None


def bin_members(packing: Packing, bins: Bins) -> NDArray[np.int32]:
    """Bin of every bubble by its height in the packing (−1 for the walls), packing order.

    Bins are Lagrangian: a bubble stays in the bin of its position at t = 0.
    """
    return bins.assign(np.asarray(packing.positions)[:, 1], packing.mask(INTERIOR))


def memory_order_of(
    positions: NDArray[np.float64], roles: NDArray[np.int8], lx: float
) -> NDArray[np.int64]:
    """Interior bubbles first, sorted in 2σ-high strips by x (wrapped into [0, L_x)), then the
    top and bottom walls; indices into ``positions``."""
    strip = np.floor(positions[:, 1] / 2.0)
    x = positions[:, 0] - lx * np.floor(positions[:, 0] / lx)
    parts = []
    for role in (INTERIOR, TOP, BOTTOM):
        idx = np.flatnonzero(roles == role)
        parts.append(idx[np.lexsort((x[idx], strip[idx]))])
    return np.concatenate(parts).astype(np.int64)


def _count(name: str, value: int, least: int) -> int:
    if isinstance(value, bool) or int(value) != value or int(value) < least:
        raise ParameterError(
            name, f"must be an integer >= {least} (got {value!r})", f"an integer, {least} ≤ {name}"
        )
    return int(value)


# ------------------------------------------------------------------------------------------------
# The engine
# ------------------------------------------------------------------------------------------------
class Engine:
    """One run of the bubble model between rough walls: its state, stepping and observers.

    The parameters, their defaults and ranges are those of `foamshear.model.params.EngineParams`;
    a value out of range raises its one-line `~foamshear.model.params.ParameterError`.

    Parameters
    ----------
    packing : Packing
        The bubbles at t = 0 (at rest; the walls are placed by the drive).
    protocol : Protocol
        The drive of the top wall, x_b(t) (`foamshear.model.protocols`).
    dt : float
        Time step [τ], > 0.  The engine does not check its stability: take it from
        `foamshear.engine.timestep.choose_dt`, which does.
    damping : float
        b* = b σ/√(ε m), ≥ 0 (0: the undamped model).
    damping_law : {"contact", "contact-normal", "reservoir"}
        The viscous law (`foamshear.model.potentials`).
    mass : float
        Bubble mass [m], > 0.
    integrator : {"gear", "verlet"}
        Gear 5-value predictor–corrector or velocity Verlet.
    chunk : int
        Most steps per kernel call; calls end at the multiples of ``chunk`` (the chunk grid of
        the module docstring), ≥ 1.
    rebuild_every : int, optional
        Build a fresh Verlet list at every multiple of this many steps (a multiple of ``chunk``),
        so that snapshots taken there resume bit for bit.
    threads : int, optional
        1: the serial kernels; 2 or more (at most numba's ``NUMBA_NUM_THREADS``): the threaded
        kernels, whose results are the same bit for bit for any thread count and differ from the
        serial ones by round-off.  Default: `resolve_threads` (threaded from `THREADED_ABOVE`
        bubbles).

    Notes
    -----
    The bubbles are kept in a memory order of the engine's own (interior first, in strips), the
    order of `state`; `positions`, `velocities` and everything else public are in the
    packing's order.  The engine starts at step 0, t = 0, with the interior at rest.
    """

    #: ``state`` arrays in a snapshot, besides ``acc`` and ``step``.
    SNAPSHOT_ARRAYS = ("pos", "vel", "force", "r1", "r2", "r3", "r4")

    _pairs: PairList
    _acc: Accumulators
    _obs: Observables

    def __init__(
        self,
        packing: Packing,
        protocol: Protocol,
        dt: float,
        *,
        damping: float = default(EngineParams, "damping"),
        damping_law: str = default(EngineParams, "damping_law"),
        mass: float = default(EngineParams, "mass"),
        integrator: str = default(EngineParams, "integrator"),
        chunk: int = default(EngineParams, "chunk"),
        rebuild_every: int | None = default(EngineParams, "rebuild_every"),
        threads: int | None = default(EngineParams, "threads"),
    ) -> None:
        run = validate(
            EngineParams,
            {
                "dt": dt,
                "damping": damping,
                "damping_law": damping_law,
                "mass": mass,
                "integrator": integrator,
                "chunk": chunk,
                "rebuild_every": rebuild_every,
                "threads": threads,
            },
        )
        self._threads = resolve_threads(run.threads, packing.n_total)
        self._blocked = self._threads != 1
        self._chunk = run.chunk
        if run.rebuild_every is not None and run.rebuild_every % run.chunk:
            raise ParameterError(
                "rebuild_every",
                f"must be a multiple of chunk={run.chunk} (got {run.rebuild_every})",
                "a multiple of chunk, or left out",
            )
        self._rebuild_every = run.rebuild_every
        self._packing = packing
        self._protocol = protocol
        self._dt = float(run.dt)
        self._damping = float(run.damping)
        self._damping_law = run.damping_law
        self._mass = float(run.mass)
        self._integrator = run.integrator
        self._kernel, self._build, self._forces, self._observe, self._sample = _kernels_of(
            self._blocked, run.integrator
        )
        self.step = 0
        self._observers: list[Observer] = []
        self._version = 0  # counts attach and detach calls
        self._stop = False
        self._bins: Bins | None = None
        self._bin_of: NDArray[np.int32] = np.zeros(0, np.int32)

        p = packing
        # memory order: interior first (contiguous), sorted in strips so that neighbours are
        # close in memory; then the top and the bottom wall
        self._order = memory_order_of(np.asarray(p.positions), np.asarray(p.roles), p.lx)
        self._sorted_at = 0  # list rebuilds done at the last sort of the memory order
        self._inverse = np.empty_like(self._order)
        self._inverse[self._order] = np.arange(len(self._order))
        roles = np.ascontiguousarray(np.asarray(p.roles)[self._order])
        self._n_int = int(np.count_nonzero(roles == INTERIOR))
        pos0 = np.ascontiguousarray(np.asarray(p.positions, dtype=np.float64)[self._order])
        lx, ly = p.box
        kind, p0, p1 = protocol.kernel_params()
        self._params = Params(
            dt=self._dt,
            mass=self._mass,
            damping=self._damping,
            law=int(damping_law_code(run.damping_law)),
            lx=float(lx),
            ly=float(ly),
            hy=0.0,
            skin=SKIN,
            drive=int(kind),
            drive_p0=float(p0),
            drive_p1=float(p1),
        )
        zero = np.zeros_like
        self._state = State(
            pos=pos0.copy(),
            vel=zero(pos0),
            force=zero(pos0),
            r1=zero(pos0),
            r2=zero(pos0),
            r3=zero(pos0),
            r4=zero(pos0),
            pos0=pos0,
            diam=np.ascontiguousarray(np.asarray(p.diameters, dtype=np.float64)[self._order]),
            roles=roles,
            n_interior=self._n_int,
            top=np.flatnonzero(roles == TOP).astype(np.uint32),
            bottom=np.flatnonzero(roles == BOTTOM).astype(np.uint32),
        )
        # measure() evaluates into its own force array: the integration is left untouched
        self._scratch = self._state._replace(force=np.zeros_like(pos0))
        self._stress_buf = np.zeros((3, 2, 2))
        self._stress = Stress(*self._stress_buf)
        self._vsq = np.empty((self._n_int, 2))  # interior v², for the kinetic energy
        self._start_state()

    # -- what the engine was made of -----------------------------------------------------------
    @property
    def packing(self) -> Packing:
        """The packing the run started from."""
        return self._packing

    @property
    def protocol(self) -> Protocol:
        """The drive of the top wall."""
        return self._protocol

    @property
    def dt(self) -> float:
        """Time step [τ]."""
        return self._dt

    @property
    def damping(self) -> float:
        """b* = b σ/√(ε m)."""
        return self._damping

    @property
    def damping_law(self) -> str:
        """The viscous law."""
        return self._damping_law

    @property
    def mass(self) -> float:
        """Bubble mass [m]."""
        return self._mass

    @property
    def integrator(self) -> str:
        """``"gear"`` or ``"verlet"``."""
        return self._integrator

    @property
    def chunk(self) -> int:
        """Most steps per kernel call; calls end at its multiples."""
        return self._chunk

    @property
    def threaded(self) -> bool:
        """Whether the threaded kernels run (`foamshear._kernels.blocked`), on any thread count."""
        return self._blocked

    @property
    def threads(self) -> int:
        """Kernel threads: 1 for the serial kernels, else the threaded kernels' thread count."""
        return self._threads or int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]

    @property
    def rebuild_every(self) -> int | None:
        """Steps between the Verlet lists built whatever the displacements (None: never)."""
        return self._rebuild_every

    # -- the state --------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """t = step·dt [τ]."""
        return self.step * self._dt

    @property
    def positions(self) -> NDArray[np.float64]:
        """Positions, shape (N, 2) [σ], packing order, unwrapped in x (a copy)."""
        return self._state.pos[self._inverse]

    @property
    def velocities(self) -> NDArray[np.float64]:
        """Velocities, shape (N, 2) [σ/τ], packing order (the walls carry the drive's; a copy)."""
        return self._state.vel[self._inverse]

    @property
    def wall_position(self) -> float:
        """x_b(t) of the top wall [σ]."""
        return float(self._protocol(self.time))

    @property
    def state(self) -> State:
        """The kernels' `State`, in the engine's memory order (its arrays change as it runs)."""
        return self._state

    @property
    def memory_order(self) -> NDArray[np.int64]:
        """Packing index of each row of `state`, shape (N,)."""
        return self._order.copy()

    @property
    def n_rebuilds(self) -> int:
        """Verlet lists the integrator has built since the start (restore: since the snapshot's)."""
        return int(self._acc.n_rebuilds)

    @property
    def steps_per_cycle(self) -> int | None:
        """Steps per period of an oscillatory drive, when dt divides it; else None."""
        if not isinstance(self._protocol, Oscillatory):
            return None
        ratio = self._protocol.period / self._dt
        n = round(ratio)
        return n if n >= 1 and abs(ratio - n) <= 1e-9 * n else None

    @property
    def cycle(self) -> int:
        """Whole periods done (an oscillatory drive whose period dt divides)."""
        return self.step // self._need_cycles()

    def _need_cycles(self) -> int:
        spc = self.steps_per_cycle
        if spc is None:
            raise ValueError(
                "per-cycle stepping needs an oscillatory drive whose period is a whole number of "
                f"steps (dt={self._dt:.6g})"
            )
        return spc

    # -- observers --------------------------------------------------------------------------------
    @property
    def observers(self) -> tuple[Observer, ...]:
        """The attached observers, in the order they are called at a shared step."""
        return tuple(self._observers)

    def attach(self, action: Action, trigger: Trigger) -> Observer:
        """Call ``action(engine)`` at every step of ``trigger`` this engine reaches.

        Observers are called at chunk boundaries, after the step, in the order they were
        attached; a trigger must fire at multiples of `chunk` only.  Returns the `Observer`, to
        `detach` it.
        """
        first = trigger.next_step(self.step - 1)
        if not trigger.on_grid(self._chunk) or (first is not None and first % self._chunk):
            self._off_grid(trigger)
        obs = Observer(action, trigger)
        self._observers.append(obs)
        self._version += 1
        return obs

    def detach(self, observer: Observer) -> None:
        """Stop calling ``observer``."""
        self._observers.remove(observer)
        self._version += 1

    def stop(self) -> None:
        """End the run at the next chunk boundary (or the next run at its start).

        The boundary's observers are called first; the state is then that of a whole step on the
        chunk grid, which a later `run` continues exactly.  Safe to call from a signal handler.
        """
        self._stop = True

    def _off_grid(self, trigger: Trigger) -> None:
        raise ValueError(
            f"{trigger!r} fires at steps that are not a multiple of chunk={self._chunk} "
            "(observers are called between kernel calls); give the Engine a chunk that "
            "divides the trigger's steps"
        )

    # -- stepping ---------------------------------------------------------------------------------
    def run(
        self,
        steps: int,
        *,
        observe_start: bool = False,
        progress: bool | ProgressCallback | None = None,
    ) -> int:
        """Advance ``steps`` steps, calling the observers at their trigger steps.

        Parameters
        ----------
        steps : int
            Steps to take, ≥ 0.
        observe_start : bool
            Also call, before the first step, the observers whose trigger fires at the current
            step (the state a run starts from: t = 0, or a restored snapshot).
        progress : bool or callable, optional
            True: a text bar on stderr over the steps of this call
            (`foamshear.engine.progress.ProgressBar`); a callable: ``progress(steps_done,
            steps_total)`` at every chunk boundary.  Default: silent.

        Returns
        -------
        int
            Steps taken: ``steps``, or fewer when `stop` (called by an observer, or by a signal
            handler) ended the run at a chunk boundary.

        Raises
        ------
        SimulationError
            When the run blows up; the engine is then at the failing step.
        """
        steps = _count("steps", steps, 0)
        start = self.step
        end = start + steps
        if self._stop:
            self._stop = False
            return 0
        report = as_progress(progress, "steps")
        reporter = None
        if report is not None:
            bar = report
            reporter = self.attach(
                lambda e: bar(e.step - start, steps),
                Periodic(self._chunk, (start // self._chunk + 1) * self._chunk),
            )
        try:
            return self._run(start, end, observe_start)
        finally:
            if reporter is not None:
                self.detach(reporter)
                if report is not None and self.step == end:
                    report(steps, steps)  # the last chunk may end off the grid
                finish_progress(report)

    def _run(self, start: int, end: int, observe_start: bool) -> int:
        if observe_start:
            self._notify(self.step)
        if self._blocked:
            numba.set_num_threads(self.threads)
        chunk, every = self._chunk, self._rebuild_every
        kernel, state, params = self._kernel, self._state, self._params
        attached, due, version = self._schedule(self.step)
        upcoming = min((d for d in due if d is not None), default=None)
        try:
            while not self._stop and self.step < end:
                step = self.step
                n = min(end, (step // chunk + 1) * chunk) - step
                self._pairs, self._acc, self._obs, done = kernel(
                    state, self._pairs, params, self._acc, step, n
                )
                self.step = step = step + done
                if done < n:
                    self._blown_up()
                if self._blocked and self._acc.n_rebuilds - self._sorted_at >= REORDER_REBUILDS:
                    self.reorder()
                if every is not None and step % every == 0:
                    self.rebuild()
                if step == upcoming:
                    for k, o in enumerate(attached):
                        if due[k] == step:
                            o.action(self)
                            due[k] = nxt = o.trigger.next_step(step)
                            if nxt is not None and nxt % chunk:
                                self._off_grid(o.trigger)
                    upcoming = min((d for d in due if d is not None), default=None)
                if self._version != version:  # an action attached or detached an observer
                    attached, due, version = self._schedule(step)
                    upcoming = min((d for d in due if d is not None), default=None)
        finally:
            self._stop = False
        return self.step - start

    def _schedule(self, step: int) -> tuple[list[Observer], list[int | None], int]:
        """The observers, the first step after ``step`` of each, and the attachment version."""
        attached = list(self._observers)
        due = [o.trigger.next_step(step) for o in attached]
        for o, d in zip(attached, due, strict=True):
            if d is not None and d % self._chunk:
                self._off_grid(o.trigger)
        return attached, due, self._version

    def run_cycles(self, cycles: int, *, observe_start: bool = False) -> int:
        """Advance whole periods of the oscillatory drive (`steps_per_cycle` each).

        The engine must be at a cycle boundary, and the period a multiple of `chunk`.  Returns
        the cycles completed (fewer than ``cycles`` when the run was stopped; a stopped run ends
        on the chunk grid, maybe inside a cycle).
        """
        spc = self._need_cycles()
        if spc % self._chunk or self.step % spc:
            raise ValueError(
                f"run_cycles needs the period ({spc} steps) to be a multiple of chunk="
                f"{self._chunk} and the engine at a cycle boundary (step {self.step})"
            )
        start = self.step
        self.run(_count("cycles", cycles, 0) * spc, observe_start=observe_start)
        return (self.step - start) // spc

    def _notify(self, step: int) -> None:
        for o in list(self._observers):
            if o.trigger(step):
                o.action(self)

    def _blown_up(self) -> None:
        worst = self._obs.max_pair_energy
        if not np.isfinite(worst) or not np.all(np.isfinite(self._state.pos)):
            raise SimulationError(
                f"the run blew up at t={self.time:.6g} (non-finite forces or positions); reduce dt"
            )
        ratio = 1.0 - math.sqrt(2.0 * worst)
        raise SimulationError(
            f"the run blew up at t={self.time:.6g}: overlap r/sigma_ij={ratio:.3f} < "
            f"{BLOWUP_RATIO} (runaway, or a drive too fast for soft bubbles); "
            "reduce dt or the drive"
        )

    def rebuild(self) -> None:
        """Build a fresh Verlet list from the current positions."""
        self._pairs = self._build(self._state, self._params, True)

    def reorder(self) -> None:
        """Sort the memory order again by the current positions, and build a fresh list.

        Interior first in 2σ strips by x (the order of a new engine), walls after, so that
        neighbours stay close in memory however far the bubbles have moved.  Every output stays
        in the packing's order.  A threaded engine calls this itself every `REORDER_REBUILDS`
        list rebuilds; it changes the order of the force sums, so the trajectory moves by
        round-off, and `snapshot` keeps the order so that a restored run continues bit for bit.
        """
        current = self.positions  # packing order
        self._set_order(memory_order_of(current, np.asarray(self._packing.roles), self._params.lx))
        self._sorted_at = self._acc.n_rebuilds
        self.rebuild()

    def _set_order(self, order: NDArray[np.int64]) -> None:
        """Permute every per-bubble array from the current memory order to ``order``."""
        if np.array_equal(order, self._order):
            return
        rows = self._inverse[order]  # current rows of the bubbles, in their new order
        st = self._state
        for a in (st.pos, st.vel, st.force, st.r1, st.r2, st.r3, st.r4, st.pos0, st.diam,
                  self._scratch.force):  # fmt: skip
            if a.shape[0] == rows.shape[0]:
                a[...] = a[rows]
        st.roles[...] = st.roles[rows]
        st.top[...] = np.flatnonzero(st.roles == TOP).astype(np.uint32)
        st.bottom[...] = np.flatnonzero(st.roles == BOTTOM).astype(np.uint32)
        if self._bin_of.shape[0] == rows.shape[0]:
            self._bin_of[...] = self._bin_of[rows]
        self._order = np.asarray(order, dtype=np.int64).copy()
        self._inverse[self._order] = np.arange(len(self._order))

    # -- measuring --------------------------------------------------------------------------------
    def measure(self, bins: Bins | None = None) -> Measurement:
        """The observables of the current configuration; the integration is left untouched.

        One kernel call evaluates the forces, the stress and (with ``bins``) the per-bin
        profiles.

        Parameters
        ----------
        bins : Bins, optional
            Also the per-bin ``ux``, ``vx`` statistics of the interior bubbles, each bubble in
            the bin of its height at t = 0 (`bin_members`).

        Raises
        ------
        SimulationError
            When the configuration has blown up (a runaway overlap or a non-finite velocity).
        """
        vb = float(self._protocol.velocity(self.time))
        ux = ux_rms = vx = vx_rms = None
        if bins is None:
            obs = self._observe(self._scratch, self._pairs, self._params, vb, self._stress)
        else:
            if bins is not self._bins:
                members = bin_members(self._packing, bins)
                self._bin_of = np.ascontiguousarray(members[self._order])
                self._bins = bins
            ux, ux_rms, vx, vx_rms = np.empty((4, bins.n_bins))
            obs = self._sample(
                self._scratch, self._pairs, self._params, vb, self._stress, self._bin_of,
                BinStats(ux, ux_rms, vx, vx_rms),
            )  # fmt: skip
        self._obs = obs
        stress = self._stress_buf.copy()
        kinetic = stress[2]
        # a non-finite interior velocity makes the kinetic stress non-finite
        if not (
            obs.max_pair_energy <= BLOWUP_PAIR_ENERGY
            and math.isfinite(kinetic[0, 0] + kinetic[1, 1])
        ):
            self._blown_up()
        vsq = np.square(self._state.vel[: self._n_int], out=self._vsq)
        acc = self._acc
        return Measurement(
            self.step,
            self.time,
            stress[0],
            stress[1],
            kinetic,
            float(obs.energy),
            float(0.5 * self._mass * vsq.sum()),
            int(obs.n_contacts),
            float(obs.dissipation_rate),
            (float(obs.wall_force_top_x), float(obs.wall_force_top_y)),
            (float(obs.wall_force_bottom_x), float(obs.wall_force_bottom_y)),
            float(acc.wall_work),
            float(acc.dissipated),
            ux,
            ux_rms,
            vx,
            vx_rms,
        )

    # -- setting the state, snapshots -------------------------------------------------------------
    def _place_walls(self) -> None:
        xb = float(self._protocol(self.time))
        vb = float(self._protocol.velocity(self.time))
        place_walls(self._state, xb, vb)

    def _start_state(self) -> None:
        """Walls to the drive, a fresh list, forces, accumulators and Gear history from the
        current interior positions and velocities."""
        st = self._state
        inner = st.roles == INTERIOR
        self._place_walls()
        self.rebuild()
        vb = float(self._protocol.velocity(self.time))
        self._obs = self._forces(st, self._pairs, self._params, vb)
        self._acc = Accumulators(0.0, 0.0, self._obs.wall_power, self._obs.dissipation_rate, 0)
        # Gear history: r1 = dt v, r2 = dt²/2 a, higher derivatives zero (walls: unused)
        st.r2[:] = 0.5 * self._dt**2 * st.force / self._mass
        st.r2[~inner] = 0.0
        st.r3[:] = 0.0
        st.r4[:] = 0.0
        st.r1[:] = self._dt * st.vel

    def set_state(
        self, positions: NDArray[np.float64], velocities: NDArray[np.float64] | None = None
    ) -> None:
        """Continue from these interior positions and velocities, at the current step.

        The Verlet list, the forces and the integrator's history are started afresh from them,
        and the energy accumulators from zero.

        Parameters
        ----------
        positions : ndarray of shape (N, 2)
            Positions [σ], packing order; the walls' rows are ignored (they follow the drive).
        velocities : ndarray of shape (N, 2), optional
            Velocities [σ/τ], packing order (walls ignored); default at rest.
        """
        st = self._state
        inner = st.roles == INTERIOR
        pos = np.asarray(positions, dtype=np.float64)[self._order]
        vel = (
            np.zeros_like(pos)
            if velocities is None
            else np.asarray(velocities, dtype=np.float64)[self._order]
        )
        if pos.shape != st.pos.shape or vel.shape != st.pos.shape:
            raise ValueError(f"positions and velocities must have shape {st.pos.shape}")
        st.pos[inner] = pos[inner]
        st.vel[inner] = vel[inner]
        self._start_state()

    def snapshot(self) -> dict[str, NDArray[Any]]:
        """The integration state, as arrays (copies), in the engine's memory order.

        Keys: `SNAPSHOT_ARRAYS` (the `State` arrays of that name), ``acc`` (the fields of
        `Accumulators`, as float64), ``step``, ``order`` (the memory order: packing index of each
        row) and ``sorted_at`` (`reorder`'s counter).
        """
        out: dict[str, NDArray[Any]] = {
            k: getattr(self._state, k).copy() for k in self.SNAPSHOT_ARRAYS
        }
        out["acc"] = np.array(self._acc, dtype=np.float64)
        out["step"] = np.array(self.step)
        out["order"] = self._order.copy()
        out["sorted_at"] = np.array(self._sorted_at)
        return out

    def restore(self, snapshot: dict[str, NDArray[Any]]) -> None:
        """Set the state saved by `snapshot` (of an engine of the same packing and parameters);
        a fresh Verlet list is built."""
        if "order" in snapshot:  # older checkpoints: the order of a new engine
            self._set_order(np.asarray(snapshot["order"], dtype=np.int64))
            self._sorted_at = int(snapshot["sorted_at"])
        for k in self.SNAPSHOT_ARRAYS:
            getattr(self._state, k)[...] = snapshot[k]
        w, d, pw, pd, nreb = (float(x) for x in snapshot["acc"])
        self._acc = Accumulators(w, d, pw, pd, int(nreb))
        self.step = int(snapshot["step"])
        self.rebuild()
