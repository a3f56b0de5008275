"""Oscillatory planar shear, x_b(t) = A sin(ωt): the driver of `simulate_oscillatory`.

The run is an `Engine` stepped cycle by cycle (``rebuild_every`` = one period, so a checkpoint at
a cycle boundary resumes bit for bit) with these observers, called in this order at a shared step:

1. ``progress(steps_done, steps_total)`` after every sample interval, if given;
2. at the end of every cycle: the blow-up check, the T1 count against the previous cycle's end,
   and the checkpoint;
3. every sample interval of the measured cycles: a `Measurement` with the bins, into `Samples`;
4. every ``trajectory_every`` samples: a GSD frame;
5. every sample interval of the whole run (t = 0 included), with ``log``: a row of the log table
   (`foamshear.engine.logtable`).

The kernel runs one sample interval per call (``chunk`` = steps per sample).
"""

from __future__ import annotations

import hashlib
import os
import time as _time
from pathlib import Path

import numpy as np

from foamshear.engine import checkpoint as _checkpoint
from foamshear.engine.engine import Engine, Periodic
from foamshear.engine.logtable import LogTable
from foamshear.engine.progress import ProgressCallback, as_progress
from foamshear.engine.progress import finish as finish_progress
from foamshear.engine.run import Run
from foamshear.engine.samples import Samples, run_attrs
from foamshear.engine.timestep import check_run_length, choose_dt, whole_steps
from foamshear.engine.trajectory import GSDTrajectory
from foamshear.model.observables import count_t1_events, make_bins
from foamshear.model.packing import INTERIOR, Packing
from foamshear.model.params import OscillatoryParams, ParameterError, default, validate
from foamshear.model.protocols import Oscillatory

__all__ = ["simulate_oscillatory"]

_P = OscillatoryParams


def simulate_oscillatory(
    packing: Packing,
    omega: float,
    amplitude: float = default(_P, "amplitude"),
    damping: float = default(_P, "damping"),
    cycles: int = default(_P, "cycles"),
    transient_cycles: int = default(_P, "transient_cycles"),
    integrator: str = default(_P, "integrator"),
    dt: float | None = default(_P, "dt"),
    n_phase: int = default(_P, "n_phase"),
    bin_height: float = default(_P, "bin_height"),
    damping_law: str = default(_P, "damping_law"),
    mass: float = default(_P, "mass"),
    record_positions: bool = default(_P, "record_positions"),
    count_t1: bool = default(_P, "count_t1"),
    checkpoint: str | os.PathLike[str] | None = None,
    trajectory: str | os.PathLike[str] | None = None,
    trajectory_every: int = 1,
    progress: bool | ProgressCallback | None = None,
    log: str | os.PathLike[str] | None = None,
    threads: int | None = None,
) -> Run:
    """Oscillatory planar shear, x_b(t) = A sin(ωt), of a packing between rough walls.

    The parameters, their defaults and ranges are those of
    `foamshear.model.params.OscillatoryParams`; a value out of range raises its one-line
    `~foamshear.model.params.ParameterError`.

    Parameters
    ----------
    packing : Packing
    omega : float
        Angular frequency ω [1/τ], > 0.
    amplitude : float
        A [σ], > 0.
    damping : float
        b* = bσ/√(εm), > 0.
    cycles, transient_cycles : int
        Measured cycles (≥ 1) after the transient ones (≥ 0).
    integrator : {"gear", "verlet"}
    dt : float, optional
        Largest step [τ]; the step used is T / steps_per_period with an integer number of steps
        per period, a multiple of ``n_phase``.  Default: ``DT_SAFETY["oscillatory"]`` × the
        stability limit (`foamshear.engine.timestep`).  A step above the limit is rejected.
    n_phase : int
        Samples per period (≥ 4).
    bin_height : float
        Target bin height [σ].
    damping_law : {"contact", "contact-normal", "reservoir"}
    mass : float
        Bubble mass m.
    record_positions : bool
        Also store all positions at every sample (``positions`` (time, particle, xy)).
    count_t1 : bool
        Count T1 events between consecutive cycles (``observables.count_t1_events``).
    checkpoint : path, optional
        A checkpoint file (`foamshear.engine.checkpoint`), rewritten atomically at the end of
        every cycle; if it exists when the run starts, the run resumes from it (bit-identical to
        an uninterrupted run).  It stays after the run, at the last cycle: the same call again
        returns the same result without a step; delete it to run again.
    trajectory : path, optional
        GSD trajectory (`foamshear.engine.trajectory`), one frame every ``trajectory_every``
        samples (≥ 1) of the measured cycles.
    progress : bool or callable, optional
        True: a text progress bar on stderr (`foamshear.engine.progress.ProgressBar`); a
        callable: ``progress(steps_done, steps_total)``, called after every sample interval.
        Default: silent.
    log : path, optional
        A tab-separated log table (`foamshear.engine.logtable`): time, energies, stresses,
        contacts and the walls' work at every sample interval of the whole run, t = 0 included,
        flushed row by row.  A run resumed from ``checkpoint`` keeps the rows before the
        checkpoint's step and drops the later ones, so its table has every row once.

    threads : int, optional
        Kernel threads (`foamshear.engine.Engine`): 1 the serial kernels, ≥ 2 the threaded ones;
        default: threaded from `foamshear.engine.THREADED_ABOVE` bubbles.  The results do not
        depend on the number of threads of the threaded kernels.

    Returns
    -------
    Run
        The oscillatory dataset of the Run schema (`foamshear.model.schema`).
    """
    p = validate(
        OscillatoryParams,
        {
            "omega": omega,
            "amplitude": amplitude,
            "damping": damping,
            "cycles": cycles,
            "transient_cycles": transient_cycles,
            "integrator": integrator,
            "dt": dt,
            "n_phase": n_phase,
            "bin_height": bin_height,
            "damping_law": damping_law,
            "mass": mass,
            "record_positions": record_positions,
            "count_t1": count_t1,
        },
    )
    if isinstance(trajectory_every, bool) or int(trajectory_every) < 1:
        raise ParameterError(
            "trajectory_every",
            f"must be >= 1 (got {trajectory_every!r})",
            "an integer, 1 ≤ trajectory_every",
        )
    trajectory_every = int(trajectory_every)
    protocol = Oscillatory(amplitude=p.amplitude, omega=p.omega)
    dt_max, limit = choose_dt(packing, "oscillatory", p.integrator, p.damping, p.mass, p.dt)
    period = protocol.period
    sps, dt_used = whole_steps(period, p.n_phase, dt_max)  # steps per sample
    spp = sps * p.n_phase  # steps per period
    check_run_length(spp * (p.transient_cycles + p.cycles), "omega", p.omega, dt_used)
    bins = make_bins(packing.ly, p.bin_height)
    engine = Engine(
        packing, protocol, dt_used, damping=p.damping, damping_law=p.damping_law, mass=p.mass,
        integrator=p.integrator, chunk=sps, rebuild_every=spp, threads=threads,
    )  # fmt: skip

    n_samples = p.cycles * p.n_phase
    n_cycles_total = p.transient_cycles + p.cycles
    samples = Samples(n_samples, bins.n_bins, packing.n_total if p.record_positions else None)
    buf = samples.buffers
    # T1 events per cycle, and the positions at the last cycle's end (row 0 of (2, N, 2))
    buf["t1"] = np.zeros(n_cycles_total, np.int64)
    buf["cycle_pos"] = np.zeros((2, packing.n_total, 2))
    buf["cycle_pos"][0] = engine.positions

    params = {
        "protocol": "oscillatory",
        "omega": p.omega,
        "amplitude": p.amplitude,
        "cycles": p.cycles,
        "transient_cycles": p.transient_cycles,
        "n_phase": p.n_phase,
        "record_positions": int(p.record_positions),
        "count_t1": int(p.count_t1),
        "trajectory_every": trajectory_every,
        **run_attrs(packing, engine, bins, limit),
    }
    key = _checkpoint.params_hash(
        {**params, "positions": hashlib.sha256(packing.positions.tobytes()).hexdigest()}
    )
    ckpt = Path(checkpoint) if checkpoint is not None else None
    start_cycle = 0
    wall_start = _time.perf_counter()
    wall_before = 0.0  # wall time of the legs before a resumed checkpoint [s]
    if ckpt is not None:
        saved = _checkpoint.read(ckpt, key)
        if saved is not None:
            engine.restore(saved.state)
            for k in buf:
                buf[k][...] = saved.arrays["buf_" + k]
            start_cycle = int(saved.arrays["cycle"])
            wall_before = float(saved.arrays.get("wall_time_s", 0.0))

    start = start_cycle * spp
    first = p.transient_cycles * spp  # step of the first sample
    end = n_cycles_total * spp
    total_steps = end
    sampled = packing.mask(INTERIOR)
    diameters = np.asarray(packing.diameters)

    def end_of_cycle(e: Engine) -> None:
        c = e.step // spp - 1
        e.measure()  # the blow-up check
        pos = e.positions
        if p.count_t1:
            buf["t1"][c] = count_t1_events(buf["cycle_pos"][0], pos, diameters, sampled, packing.lx)
        buf["cycle_pos"][0] = pos
        if ckpt is not None:
            arrays = {"buf_" + k: v for k, v in buf.items()}
            arrays["cycle"] = np.array(c + 1)
            arrays["wall_time_s"] = np.array(wall_before + _time.perf_counter() - wall_start)
            _checkpoint.write(ckpt, e, key, arrays)

    def sample(e: Engine) -> None:
        samples.store((e.step - first) // sps, e.measure(bins), e)

    report = as_progress(progress, f"oscillatory omega={p.omega:g}")
    if report is not None:
        bar = report
        engine.attach(lambda e: bar(e.step, total_steps), Periodic(sps, start + sps))
    engine.attach(end_of_cycle, Periodic(spp, start + spp))
    engine.attach(sample, Periodic(sps, first, end))
    traj = None
    if trajectory is not None:
        every = sps * trajectory_every
        written = max(0, -(-(start - first) // every))  # frames before the start step
        traj = GSDTrajectory(trajectory, packing, keep=written)
        engine.attach(traj, Periodic(every, first, end))
    table = None
    if log is not None:
        table = LogTable(log, keep_before=start)
        engine.attach(table, Periodic(sps))
    try:
        engine.run_cycles(n_cycles_total - start_cycle, observe_start=True)
    finally:
        if traj is not None:
            traj.close()
        if table is not None:
            table.close()
        finish_progress(report)
    wall_time = wall_before + _time.perf_counter() - wall_start  # every leg

    n_before = p.transient_cycles * p.n_phase  # samples before the first one taken
    times = np.asarray((n_before + np.arange(n_samples)) * sps * dt_used, np.float64)
    cyc = np.arange(p.transient_cycles, n_cycles_total)
    peak = np.arange(0, n_samples, p.n_phase)
    ds = samples.dataset(times, bins, packing, engine)
    ds = ds.assign_coords(cycle=("cycle", cyc), t_cycle=("cycle", cyc * period))
    ds["wall_x"] = ("time", protocol(times), {"units": "sigma"})
    ds["wall_vx"] = ("time", protocol.velocity(times), {"units": "sigma/tau"})
    ds["vx_peak"] = (("cycle", "bin"), buf["vx"][peak], {"units": "sigma/tau"})
    ds["vx_peak_rms"] = (("cycle", "bin"), buf["vx_rms"][peak], {"units": "sigma/tau"})
    ds["t1_events"] = (
        "cycle",
        buf["t1"][p.transient_cycles :],
        {"definition": "quartet neighbour exchanges vs. the previous cycle, same phase "
         "(foamshear.model.observables)"},
    )  # fmt: skip
    ds["t1_events_transient"] = ("transient_cycle", buf["t1"][: p.transient_cycles])
    ds.attrs.update(params)
    ds.attrs.update(
        {
            "steps_per_period": spp,
            "steps_per_sample": sps,
            "wall_time_s": wall_time,
            "steps": int(engine.step),
            "created": _time.strftime("%Y-%m-%dT%H:%M:%S"),
        }
    )
    return Run(ds)
