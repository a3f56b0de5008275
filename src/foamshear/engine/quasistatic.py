"""Athermal quasistatic shear (AQS) of a packing between its rough walls: the γ̇ → 0 limit.

Protocol (Maloney & Lemaître, Phys. Rev. E 74, 016118 (2006); Heussinger & Barrat, Phys. Rev.
Lett. 102, 218303 (2009), for soft disks): step k → k + 1

1. the interior bubbles move by the affine field x_i += δγ y_i and the top wall rigidly to
   x = x_0 + γ_{k+1} L_y (γ_k = k δγ; the bottom wall rests);
2. FIRE relaxes the interior to the nearest minimum of the elastic energy with the walls held,
   until the largest net force on an interior bubble is below ``ftol``
   (`foamshear._kernels.quasistatic.fire_walls_held`).

No damping enters a minimum: the result is independent of b* and of the damping law.  At each
minimum the run records

* the wall stress Σ_k = −F_top,x/L_x (force of the interior on the top wall per length: the
  stress the driven wall feels, as ``shear_stress_wall`` of a time-domain run) and the elastic
  virial tensor σ_ab = −(1/A) Σ w_ij F_ij,a r_ij,b of the gap (`_kernels.forces.pair_stress`, the
  engine's convention; at a minimum σ_xy = Σ to the force tolerance);
* the elastic energy E_k, the energy after the affine move E_aff,k (E_aff,k − E_k is the
  non-affine relaxation of the step), contacts, FIRE steps and the residual force;
* plastic events: steps whose wall stress drops by more than ``drop_tolerance``, or whose
  energy falls below the continuous branch by more than ``release_tolerance`` · A, with their
  stress drop, released energy, largest non-affine displacement, largest D²_min
  (`foamshear.model.nonaffine.d2min`), the number of bubbles with D²_min > 0.1σ² and the T1
  events between the two minima (`foamshear.model.observables.count_t1_events`);
* the wall's work W: W_k − W_{k−1} = A δγ (Σ_{k−1} + Σ_k)/2 (trapezoid, A = L_x L_y) on a
  continuous branch, A δγ Σ_{k−1} (the force before the event) over a step that holds one.  On
  a continuous branch dE/dγ = A Σ (the interior sits at a minimum, so only the explicit
  dependence on the wall's position counts), so the released energy of a step,
  R_k = (W_k − W_{k−1}) − (E_k − E_{k−1}), vanishes there to O(δγ³) and the force tolerance;
  at a plastic event it is the energy dissipated, to O(G δγ²) for a modulus G.

Energy balance over the run: W_n = E_n − E_0 + Σ_events R_k + Σ_other R_k.  The last sum
(``attrs["energy_balance_residual"]``) is the trapezoid and tolerance error plus the events too
small to show as a drop (a drop smaller than the elastic rise G δγ of its own step); it vanishes
as δγ → 0.

Reproducibility: the pair list is rebuilt from the positions at every step and FIRE starts from
rest, so a step depends on the positions alone; a run resumed from its checkpoint (positions
and the records so far, ``.npz``) is bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import hashlib
import math
import os
import time as _time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from foamshear._kernels.forces import pair_stress
from foamshear._kernels.neighbors import build_pairs
from foamshear._kernels.quasistatic import affine_step, elastic_forces, fire_walls_held
from foamshear._kernels.structs import FIXED, Params, State, Stress
from foamshear._version import __version__
from foamshear.engine.checkpoint import params_hash, read_arrays, write_arrays
from foamshear.engine.engine import memory_order_of
from foamshear.engine.logtable import LogTable
from foamshear.engine.simulation import Run, SimulationError
from foamshear.model.nonaffine import d2min
from foamshear.model.observables import count_t1_events
from foamshear.model.packing import BOTTOM, INTERIOR, TOP, Packing
from foamshear.model.params import ParameterError, QuasistaticParams, default, validate

__all__ = [
    "D2MIN_REARRANGED",
    "FIRE_DT",
    "FIRE_DT_MAX",
    "LOG_COLUMNS",
    "MAX_QUASISTATIC_STEPS",
    "SKIN",
    "quasistatic_steps",
    "simulate_quasistatic",
]

#: Most strain steps of one run: each is an energy minimum, and a row of every stored series.
MAX_QUASISTATIC_STEPS = 1_000_000


def quasistatic_steps(strain_step: float, max_strain: float) -> int:
    """The number of strain steps n = ceil(γ_max/δγ − 10⁻⁹) of a run (at least 1).

    Raises
    ------
    ParameterError
        Naming ``strain_step`` if n exceeds `MAX_QUASISTATIC_STEPS`.
    """
    n_steps = max(1, math.ceil(max_strain / strain_step - 1e-9))
    if n_steps > MAX_QUASISTATIC_STEPS:
        raise ParameterError(
            "strain_step",
            f"{strain_step:g} up to a strain of {max_strain:g} needs {float(n_steps):.2e} steps",
            f"at most {MAX_QUASISTATIC_STEPS:,} steps: a strain step >= "
            f"{max_strain / MAX_QUASISTATIC_STEPS:.3g}, or a smaller max strain",
        )
    return n_steps


#: Verlet-list skin of the minimiser [σ].
SKIN = 0.4
#: Initial and largest FIRE step [τ with unit masses].  The stiffest mode of these packings has
#: λ_max(K) = 4.1–5.0 ε/σ² (N_t = 320 and 1280, φ = 0.86 and 0.92), whose semi-implicit Euler
#: limit is 2/√λ_max = 0.89–0.99; 0.5 needs 2.1× fewer FIRE steps per minimum than 0.2
#: (N_t = 320, δγ = 10⁻⁴: 708 against 1457).
FIRE_DT = 0.05
FIRE_DT_MAX = 0.5

#: D²_min [σ²] above which a bubble counts as rearranged in a plastic event.
D2MIN_REARRANGED = 0.1

ProgressCallback = Callable[[int, int], None]

#: The columns of the quasistatic log table (name, unit): one row per minimum.
LOG_COLUMNS: tuple[tuple[str, str], ...] = (
    ("step", "1"),
    ("strain", "1"),
    ("energy_elastic", "epsilon"),
    ("stress_xy", "epsilon/sigma^2"),
    ("shear_stress_wall", "epsilon/sigma^2"),
    ("contacts", "1"),
    ("wall_work", "epsilon"),
    ("released", "epsilon"),
    ("fire_steps", "1"),
)

_PER_STEP = (
    "stress_wall", "energy", "energy_affine", "work", "release", "released", "contacts",
    "fire_steps", "residual_force", "nonaffine_max", "nonaffine_rms", "plastic", "t1",
    "d2min_max", "n_rearranged",
)  # fmt: skip
_INTEGER = ("contacts", "fire_steps", "plastic", "t1", "n_rearranged")


class _State:
    """Positions in memory order and the kernels' work arrays."""

    def __init__(self, packing: Packing) -> None:
        self.order = memory_order_of(
            np.asarray(packing.positions), np.asarray(packing.roles), packing.lx
        )
        self.inverse = np.empty_like(self.order)
        self.inverse[self.order] = np.arange(self.order.size)
        self.pos0 = np.ascontiguousarray(np.asarray(packing.positions, np.float64)[self.order])
        self.pos = self.pos0.copy()
        self.diam = np.ascontiguousarray(np.asarray(packing.diameters, np.float64)[self.order])
        self.roles = np.ascontiguousarray(np.asarray(packing.roles, np.int8)[self.order])
        self.n_int = int(np.count_nonzero(self.roles == INTERIOR))
        self.top = np.flatnonzero(self.roles == TOP).astype(np.uint32)
        self.bottom = np.flatnonzero(self.roles == BOTTOM).astype(np.uint32)
        self.lx, self.ly = packing.box
        self.force = np.zeros_like(self.pos)
        self.out = np.zeros(7)
        self.zero_vel = np.zeros_like(self.pos)
        self.stress = np.zeros((3, 2, 2))
        empty = np.zeros((0, 2))
        # the kernels' structs share these arrays: what the kernels change, the state sees
        self.kstate = State(
            pos=self.pos, vel=self.zero_vel, force=self.force, r1=empty, r2=empty, r3=empty,
            r4=empty, pos0=self.pos0, diam=self.diam, roles=self.roles, n_interior=self.n_int,
            top=self.top, bottom=self.bottom,
        )  # fmt: skip
        self.kparams = Params(
            dt=0.0, mass=1.0, damping=0.0, law=0, lx=float(self.lx), ly=float(self.ly), hy=0.0,
            skin=SKIN, drive=FIXED, drive_p0=0.0, drive_p1=0.0,
        )  # fmt: skip
        self.kstress = Stress(self.stress[0], self.stress[1], self.stress[2])

    def positions(self, pos: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Positions in the packing's order, shape (N, 2) [σ]."""
        return (self.pos if pos is None else pos)[self.inverse]

    def relax(self, ftol: float, max_steps: int) -> tuple[int, Any]:
        steps, pairs = fire_walls_held(
            self.kstate, self.kparams, ftol, max_steps, FIRE_DT, FIRE_DT_MAX, self.out
        )
        return int(steps), pairs

    def energy_now(self) -> float:
        """Elastic energy of the current positions (a fresh pair list)."""
        pairs = build_pairs(self.kstate, self.kparams, True)
        elastic_forces(self.pos, pairs, self.n_int, self.top, self.bottom, self.force, self.out)
        return float(self.out[0])

    def virial(self, pairs: Any) -> NDArray[np.float64]:
        """Elastic virial tensor of the gap at the current positions [ε/σ²]."""
        pair_stress(self.kstate, pairs, self.kparams, self.kstress)
        return np.asarray(self.stress[0]).copy()


def simulate_quasistatic(
    packing: Packing,
    strain_step: float = default(QuasistaticParams, "strain_step"),
    max_strain: float = default(QuasistaticParams, "max_strain"),
    ftol: float = default(QuasistaticParams, "ftol"),
    max_fire_steps: int = default(QuasistaticParams, "max_fire_steps"),
    drop_tolerance: float = default(QuasistaticParams, "drop_tolerance"),
    release_tolerance: float = default(QuasistaticParams, "release_tolerance"),
    count_t1: bool = default(QuasistaticParams, "count_t1"),
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 500,
    progress: ProgressCallback | None = None,
    log: str | os.PathLike[str] | None = None,
) -> Run:
    """Athermal quasistatic shear of a packing between its rough walls (module docstring).

    Parameters
    ----------
    packing : Packing
    strain_step : float
        δγ, the strain of one step (0 < δγ ≤ 0.1).
    max_strain : float
        γ_max; the run takes n = ceil(γ_max/δγ − 10⁻⁹) steps.
    ftol : float
        Force tolerance of every minimum [ε/σ] (default: the one `make_packing` relaxes to).
    max_fire_steps : int
        FIRE budget of one minimum; a minimum that is not reached stops the run with
        `SimulationError` (the last checkpoint is kept).
    drop_tolerance : float
        A step whose wall stress falls by more than this is a plastic event [ε/σ²] (≫ the
        stress error of the tolerance, ≈ N ftol/L_x).
    release_tolerance : float
        So is a step whose energy falls below the elastic branch, R_k (trapezoid) >
        ``release_tolerance`` · A [ε/σ²]: an event can release energy while the shear stress
        rises (it relaxes the normal stresses), and at finite δγ a drop hides inside the
        step's elastic rise.
    count_t1 : bool
        Count the T1 events of each plastic event (between the minima before and after it).
    checkpoint : path, optional
        ``.npz`` file written atomically every ``checkpoint_every`` steps and when the run is
        interrupted (Ctrl-C); if it exists when the run starts, the run resumes from it
        (bit-identical to an uninterrupted run).
    checkpoint_every : int
        Steps between checkpoints (≥ 1).
    progress : callable, optional
        ``progress(steps_done, steps_total)``, after every step.
    log : path, optional
        A tab-separated log table (`foamshear.engine.logtable`, columns `LOG_COLUMNS`): one
        row per minimum, step 0 included, flushed row by row.  A run resumed from
        ``checkpoint`` keeps the rows before the step it resumes from and drops the later ones.

    Returns
    -------
    Run
        A dataset of the ``"quasistatic"`` kind of `foamshear.model.schema`: per step (``step``,
        coordinate ``gamma``) the wall stress, virial tensor, energies, work, released energy,
        contacts, FIRE steps, residual force, non-affine displacement, plastic flag and T1
        events; per plastic event (``event``) its step, strain, stress drop, released energy,
        T1 events and largest non-affine displacement; the configuration before and after.

    Examples
    --------
    >>> from foamshear.model.packing import make_packing
    >>> run = simulate_quasistatic(make_packing(n_total=80, seed=2), 1e-3, max_strain=0.01)
    >>> run.dataset.sizes["step"], bool(run.dataset.residual_force.max() < 1e-10)
    (11, True)
    """
    if not isinstance(packing, Packing):
        raise ValueError(f"packing must be a foamshear Packing, got {type(packing).__name__}")
    p = validate(
        QuasistaticParams,
        dict(strain_step=strain_step, max_strain=max_strain, ftol=ftol,
             max_fire_steps=max_fire_steps, drop_tolerance=drop_tolerance,
             release_tolerance=release_tolerance, count_t1=count_t1),
    )  # fmt: skip
    if int(checkpoint_every) < 1:
        raise ValueError(f"checkpoint_every={checkpoint_every} must be >= 1 (steps)")
    dgamma = p.strain_step
    n_steps = quasistatic_steps(dgamma, p.max_strain)
    st = _State(packing)
    area = st.lx * st.ly
    sampled = packing.mask(INTERIOR)
    diameters = np.asarray(packing.diameters)

    buf: dict[str, NDArray[Any]] = {
        name: np.zeros(n_steps + 1, np.int64 if name in _INTEGER else np.float64)
        for name in _PER_STEP
    }
    buf["stress_virial"] = np.zeros((n_steps + 1, 2, 2))
    buf["force_top"] = np.zeros((n_steps + 1, 2))
    buf["force_bottom"] = np.zeros((n_steps + 1, 2))

    params = {
        "protocol": "quasistatic",
        **p.model_dump(),
        "skin": SKIN,
        "fire_dt": FIRE_DT,
        "fire_dt_max": FIRE_DT_MAX,
        "positions": hashlib.sha256(np.asarray(packing.positions).tobytes()).hexdigest(),
    }
    key = params_hash(params)
    ckpt = Path(checkpoint) if checkpoint is not None else None

    def record(k: int, pairs: Any, fire_steps: int, e_aff: float) -> None:
        out = st.out
        buf["stress_wall"][k] = -out[3] / st.lx
        buf["energy"][k] = out[0]
        buf["energy_affine"][k] = e_aff
        buf["contacts"][k] = int(out[1])
        buf["fire_steps"][k] = fire_steps
        buf["residual_force"][k] = out[2]
        buf["force_top"][k] = out[3], out[4]
        buf["force_bottom"][k] = out[5], out[6]
        buf["stress_virial"][k] = st.virial(pairs)

    def relax(k: int) -> tuple[int, Any]:
        steps, pairs = st.relax(p.ftol, p.max_fire_steps)
        if steps > p.max_fire_steps or not np.all(np.isfinite(st.pos)):
            raise SimulationError(
                f"the minimum at step {k} (strain {k * dgamma:.6g}) was not reached in "
                f"{p.max_fire_steps} FIRE steps (largest force {st.out[2]:.2e} > ftol="
                f"{p.ftol:.0e}); raise max_fire_steps or ftol"
            )
        return steps, pairs

    start = 1
    wall_start = _time.perf_counter()
    wall_before = 0.0  # wall time of the legs before a resumed checkpoint [s]
    saved = read_arrays(ckpt, key) if ckpt is not None else None
    if saved is not None:
        st.pos[...] = saved["pos"]
        start = int(saved["step"]) + 1
        wall_before = float(saved.get("wall_time_s", 0.0))
        for name in buf:
            buf[name][...] = saved["buf_" + name]
    else:
        steps0, pairs = relax(0)
        record(0, pairs, steps0, float(st.out[0]))
    done_pos = st.pos.copy()
    done = start - 1
    kept = start if saved is not None else 0  # a fresh run rewrites the table
    table = LogTable(log, LOG_COLUMNS, keep_before=kept) if log is not None else None

    def log_row(k: int) -> None:
        if table is not None:
            table.write(
                k, k * dgamma, float(buf["energy"][k]), float(buf["stress_virial"][k, 0, 1]),
                float(buf["stress_wall"][k]), int(buf["contacts"][k]), float(buf["work"][k]),
                float(buf["released"][k]), int(buf["fire_steps"][k]),
            )  # fmt: skip

    if saved is None:
        log_row(0)

    def write_checkpoint() -> None:
        if ckpt is None:
            return
        payload: dict[str, NDArray[Any]] = {}
        for name, v in buf.items():
            kept = np.zeros_like(v)
            kept[: done + 1] = v[: done + 1]
            payload["buf_" + name] = kept
        payload["pos"] = done_pos
        payload["step"] = np.array(done)
        payload["wall_time_s"] = np.array(wall_before + _time.perf_counter() - wall_start)
        write_arrays(ckpt, key, payload)

    try:
        for k in range(start, n_steps + 1):
            before = st.positions()
            affine_step(st.pos, st.pos0, st.n_int, st.top, dgamma, k * dgamma * st.ly)
            pos_aff = st.pos[: st.n_int].copy()
            e_aff = st.energy_now()
            steps, pairs = relax(k)
            record(k, pairs, steps, e_aff)
            na = np.hypot(*(st.pos[: st.n_int] - pos_aff).T)
            buf["nonaffine_max"][k] = float(na.max()) if na.size else 0.0
            buf["nonaffine_rms"][k] = float(np.sqrt(np.mean(na**2))) if na.size else 0.0
            s0, s1 = buf["stress_wall"][k - 1], buf["stress_wall"][k]
            de = buf["energy"][k] - buf["energy"][k - 1]
            trapezoid = area * dgamma * 0.5 * (s0 + s1)
            plastic = bool(
                s0 - s1 > p.drop_tolerance or trapezoid - de > p.release_tolerance * area
            )
            # the wall's work: trapezoid on a continuous branch, the force before the event
            # (left rule) over a step that holds one
            dw = area * dgamma * s0 if plastic else trapezoid
            buf["work"][k] = buf["work"][k - 1] + dw
            release = dw - de
            buf["plastic"][k] = int(plastic)
            buf["release"][k] = release
            buf["released"][k] = buf["released"][k - 1] + (release if plastic else 0.0)
            if plastic:
                after = st.positions()
                d2 = d2min(before, after, diameters, st.lx, sampled)
                buf["d2min_max"][k] = float(np.nanmax(d2))
                buf["n_rearranged"][k] = int(np.count_nonzero(d2 > D2MIN_REARRANGED))
                if p.count_t1:
                    buf["t1"][k] = count_t1_events(before, after, diameters, sampled, st.lx)
            done_pos[...] = st.pos
            done = k
            log_row(k)
            if ckpt is not None and (k % int(checkpoint_every) == 0):
                write_checkpoint()
            if progress is not None:
                progress(k, n_steps)
    except BaseException as exc:
        if not isinstance(exc, Exception):  # Ctrl-C, or a command's interrupt: keep the work
            write_checkpoint()
        raise
    finally:
        if table is not None:
            table.close()
    wall_time = wall_before + _time.perf_counter() - wall_start  # every leg
    ds = _dataset(buf, packing, st, dgamma, n_steps)
    w, e, r = buf["work"], buf["energy"], buf["released"]
    ds.attrs.update(
        {
            "protocol": "quasistatic",
            **{k: (int(v) if isinstance(v, bool) else v) for k, v in p.model_dump().items()},
            "n_steps": n_steps,
            "skin": SKIN,
            "fire_dt": FIRE_DT,
            "fire_dt_max": FIRE_DT_MAX,
            "phi": float(packing.attrs.get("phi", packing.phi)),
            "n_total": packing.n_total,
            "n_interior": packing.n_interior,
            "size_ratio": float(packing.attrs.get("size_ratio", float(diameters.max()))),
            "seed": int(packing.attrs.get("seed", -1)),
            "Lx": st.lx,
            "Ly": st.ly,
            "packing_energy": float(packing.attrs.get("energy", np.nan)),
            "packing_residual_force": float(packing.attrs.get("residual_force", np.nan)),
            "work_total": float(w[-1]),
            "energy_change": float(e[-1] - e[0]),
            "released_total": float(r[-1]),
            "energy_balance_residual": float(w[-1] - (e[-1] - e[0]) - r[-1]),
            "wall_time_s": wall_time,
            "fire_steps_total": int(buf["fire_steps"].sum()),
            "foamshear_version": __version__,
            "created": _time.strftime("%Y-%m-%dT%H:%M:%S"),
        }
    )
    return Run(ds)


def _dataset(
    buf: dict[str, NDArray[Any]], packing: Packing, st: _State, dgamma: float, n_steps: int
) -> xr.Dataset:
    comp = ["x", "y"]
    steps = np.arange(n_steps + 1)
    plastic = np.flatnonzero(buf["plastic"])
    s = buf["stress_wall"]
    drop = s[plastic - 1] - s[plastic]
    release = buf["release"][plastic]
    per_step: dict[str, tuple[str, str]] = {
        "stress_wall": ("epsilon/sigma^2", "-F_top,x / L_x at the minimum"),
        "energy": ("epsilon", "elastic energy at the minimum"),
        "energy_affine": ("epsilon", "elastic energy after the affine move, before relaxing"),
        "work": ("epsilon", "work of the driven wall since step 0 (trapezoidal rule)"),
        "release": ("epsilon", "work minus energy change of the step, R_k"),
        "released": ("epsilon", "energy released by the plastic events since step 0"),
        "contacts": ("1", "overlapping pairs with an interior bubble"),
        "fire_steps": ("1", "FIRE steps of the minimisation"),
        "residual_force": ("epsilon/sigma", "largest net force on an interior bubble"),
        "nonaffine_max": ("sigma", "largest non-affine displacement of the relaxation"),
        "nonaffine_rms": ("sigma", "rms non-affine displacement of the relaxation"),
        "plastic": ("1", "1 if the step is a plastic event (stress drop)"),
        "t1": ("1", "T1 events of the step (counted at plastic events)"),
        "d2min_max": ("sigma^2", "largest D2_min of the step (at plastic events)"),
        "n_rearranged": ("1", "bubbles with D2_min > 0.1 sigma^2 (at plastic events)"),
    }
    data: dict[str, Any] = {
        name: ("step", buf[name], {"units": u, "meaning": m}) for name, (u, m) in per_step.items()
    }
    data["stress_virial"] = (
        ("step", "i", "j"),
        buf["stress_virial"],
        {"units": "epsilon/sigma^2", "meaning": "elastic virial -(1/A) sum w F_a r_b"},
    )
    data["force_top"] = (("step", "i"), buf["force_top"], {"units": "epsilon/sigma"})
    data["force_bottom"] = (("step", "i"), buf["force_bottom"], {"units": "epsilon/sigma"})
    data["event_step"] = ("event", plastic.astype(np.int64))
    data["event_gamma"] = ("event", plastic * dgamma)
    data["event_stress_drop"] = ("event", drop, {"units": "epsilon/sigma^2"})
    data["event_energy"] = ("event", release, {"units": "epsilon"})
    data["event_t1"] = ("event", buf["t1"][plastic])
    data["event_nonaffine_max"] = ("event", buf["nonaffine_max"][plastic], {"units": "sigma"})
    data["event_d2min_max"] = ("event", buf["d2min_max"][plastic], {"units": "sigma^2"})
    data["event_n_rearranged"] = ("event", buf["n_rearranged"][plastic])
    data["diameters"] = ("particle", np.asarray(packing.diameters), {"units": "sigma"})
    data["roles"] = ("particle", np.asarray(packing.roles), {"meaning": "0 bottom, 1 interior"})
    data["initial_positions"] = (
        ("particle", "xy"), np.asarray(packing.positions), {"units": "sigma"}
    )  # fmt: skip
    data["final_positions"] = (("particle", "xy"), st.positions(), {"units": "sigma"})
    return xr.Dataset(
        data,
        coords={
            "step": ("step", steps),
            "gamma": ("step", steps * dgamma, {"units": "1", "meaning": "imposed strain"}),
            "i": ("i", comp),
            "j": ("j", comp),
            "xy": ("xy", comp),
        },
    )
