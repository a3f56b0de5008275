"""Task kinds and state points: what one record of the store is, and how a worker computes it.

A *state point* (`StatePoint`) is one task: a kind, the `make_packing` parameters and the kind's
run parameters (a validated model).  Its record key is `foamshear.workflow.store.state_key` of
`StatePoint.params`.  A *task kind* (`TaskKind`) says how the run parameters are validated, how
the record is computed and written, what it costs (for scheduling) and which of its numbers
`foamshear.workflow.collect.collect` tabulates.

Every kind is registered in one place, `KINDS`, below.  The built-in kinds:

===================  ================================================  ========================
kind                 computes                                          record files
===================  ================================================  ========================
``packing``          `foamshear.make_packing` (FIRE minimum)           packing.gsd
``oscillatory``      `foamshear.simulate_oscillatory` + `analyse_run`  run.nc, analysis.json
``steady``           `foamshear.simulate_steady` + `analyse_run`       run.nc, analysis.json
``linear_response``  `foamshear.linear.linear_response` at all ω       lr.nc, analysis.json
===================  ================================================  ========================

Every record also holds ``params.json`` and ``provenance.json``.  A new kind (a quasistatic
protocol, say) needs a parameter model, a ``compute(store, point) -> Output`` function and one
`TaskKind` entry in `KINDS`; the specification format, the executor, the store and `collect`
take it from there.

Workers receive only plain data (`run_task`: the store's path and `StatePoint.params`) and
return a small dict; nothing is pickled into the store.
"""

from __future__ import annotations

import copy
import math
import os
import platform
import socket
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import xarray as xr
from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from foamshear._version import __version__
from foamshear.model.params import ConfigError, OscillatoryConfig, PackingConfig, SteadyConfig
from foamshear.workflow.store import Kind, Store, packing_key, state_key, write_json

__all__ = [
    "KINDS",
    "PACKING_KEYS",
    "STOPPING",
    "LinearResponseConfig",
    "Output",
    "SpecError",
    "StatePoint",
    "TaskKind",
    "analyse_run",
    "environment",
    "error_info",
    "estimate_cost",
    "load_packing",
    "now",
    "run_task",
    "validate_model",
]

#: Set by an executor that is shutting down (`foamshear.workflow.executor.Executor.close`, after
#: an interrupt): a task of this process that fails while it is set was broken by the shutdown
#: (its client or its file handles closed under it), so it leaves its point missing, to be run
#: again, and writes no ``error.json``.
STOPPING = threading.Event()

#: Keywords of `foamshear.make_packing` (the packing part of every state point).
PACKING_KEYS: tuple[str, ...] = tuple(PackingConfig.model_fields)


class SpecError(ConfigError):
    """A specification or state point that does not validate; the message is one line."""


# ------------------------------------------------------------------------------------------------
# Parameter model of the frequency-domain scan
# ------------------------------------------------------------------------------------------------
def _same_field(name: str) -> Any:
    """The field ``name`` of `OscillatoryConfig` (default and bounds written once, there)."""
    return copy.deepcopy(OscillatoryConfig.model_fields[name])


class LinearResponseConfig(BaseModel):
    """Run parameters of a ``linear_response`` task: one frequency-domain scan of a packing.

    Attributes
    ----------
    damping : float
        b* (as `OscillatoryConfig`).
    damping_law : {"contact", "contact-normal", "reservoir"}
    bin_height : float
        Target bin height [σ].
    omega : tuple of float
        The frequencies of the scan [1/τ], finite and > 0; stored in ascending order.  In a
        specification this is one value per task (a list or range is the whole scan, not an
        axis).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    damping: float = _same_field("damping")
    damping_law: Literal["contact", "contact-normal", "reservoir"] = _same_field("damping_law")
    bin_height: float = _same_field("bin_height")
    omega: tuple[float, ...]

    @field_validator("omega")
    @classmethod
    def _frequencies(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if not v:
            raise ValueError("give at least one frequency (1/tau)")
        if any(not (math.isfinite(w) and w > 0) for w in v):
            raise ValueError("frequencies must be finite and > 0 (1/tau)")
        return tuple(sorted(v))


# ------------------------------------------------------------------------------------------------
# Task kinds
# ------------------------------------------------------------------------------------------------
@dataclass
class Output:
    """What a kind's ``compute`` hands back: the record's files and numbers.

    Attributes
    ----------
    write : callable
        ``write(directory)`` writes the kind's data files (e.g. ``run.nc``) into the record.
    analysis : dict or None
        Content of ``analysis.json`` (None: no such file).
    provenance : dict
        Kind-specific entries of ``provenance.json`` (``wall_time_s``, ``steps``, ...).
    summary : dict
        Entries added to the task's result (``wall_time_s``, ``steps``, ``cpu_time_s``).
    remove_after : tuple of Path
        Files deleted just before the record is installed (a checkpoint).
    """

    write: Callable[[Path], Any]
    analysis: dict[str, Any] | None
    provenance: dict[str, Any]
    summary: dict[str, Any]
    remove_after: tuple[Path, ...] = ()


#: ``columns(analysis, provenance)`` → {name: a scalar, or (values, dimension)} for collect.
Columns = Callable[[dict[str, Any], dict[str, Any]], dict[str, Any]]


@dataclass(frozen=True)
class TaskKind:
    """One kind of task (see the module docstring; registered in `KINDS`).

    Attributes
    ----------
    name : str
        The kind's name: ``protocol`` in a specification, the name of its table.
    run_model : pydantic model class or None
        Its run parameters (None: the kind has none, as ``packing``).
    compute : callable
        ``compute(store, point) -> Output``; raises on failure (the point is then recorded as
        failed with the error).
    cost : callable
        ``cost(point) -> float``: relative cost, for scheduling the longest first.
    columns : callable
        The record's numbers for `foamshear.workflow.collect.collect`.
    vector_keys : tuple of str
        Run keys whose list (or range) is one value of the task, not an axis of the sweep.
    label_key : str or None
        The run key shown in `StatePoint.label` beside φ and b*.
    default_step : bool
        The key also hashes the engine's default step factor when ``dt`` is left to the engine
        (`foamshear.engine.simulation.DT_SAFETY`), so that a record made with another default
        step is not taken for this one.
    folder : {"records", "packings"}
        The store's folder of its records.
    """

    name: str
    run_model: type[BaseModel] | None
    compute: Callable[[Store, StatePoint], Output]
    cost: Callable[[StatePoint], float]
    columns: Columns
    vector_keys: tuple[str, ...] = ()
    label_key: str | None = None
    default_step: bool = False
    folder: Kind = "records"

    @property
    def run_keys(self) -> tuple[str, ...]:
        """Names of the run parameters (empty for a kind without)."""
        return tuple(self.run_model.model_fields) if self.run_model is not None else ()

    @property
    def needs_packing(self) -> bool:
        """True if the task reads a packing record (made first, shared by its tasks)."""
        return self.run_model is not None


# ------------------------------------------------------------------------------------------------
# State points
# ------------------------------------------------------------------------------------------------
def validate_model(model: type[BaseModel], values: dict[str, Any], table: str) -> Any:
    """Validate with a parameter model; one line naming the key and the offending value."""
    try:
        return model(**values)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(x) for x in err["loc"])
        shown = f" = {err['input']!r}" if "input" in err and loc in values else ""
        raise SpecError(f"{table}.{loc}{shown}: {err['msg']}") from None


def _fmt(v: Any) -> str:
    return f"{v:g}" if isinstance(v, int | float) and not isinstance(v, bool) else str(v)


@dataclass(frozen=True)
class StatePoint:
    """One task: a kind, its packing parameters and its run parameters.

    Attributes
    ----------
    protocol : str
        The kind (a key of `KINDS`): "packing", "oscillatory", "steady", "linear_response".
    packing : PackingConfig
        Keywords of `foamshear.make_packing`.
    run : pydantic model or None
        The kind's run parameters (`OscillatoryConfig`, `SteadyConfig`,
        `LinearResponseConfig`); None for a packing.
    grids : tuple of str
        Names of the specification's grids that contain the point (not part of its identity).
    """

    protocol: str
    packing: PackingConfig
    run: Any = None
    grids: tuple[str, ...] = field(default=(), compare=False)

    @property
    def kind(self) -> TaskKind:
        """The point's `TaskKind`."""
        return KINDS[self.protocol]

    def params(self) -> dict[str, Any]:
        """All parameters as plain JSON data (defaults filled in): what the key hashes.

        A packing: ``{"packing": ...}``; any other kind: ``{"protocol", "packing", "run"}``.
        """
        if self.run is None:
            return {"packing": self.packing.model_dump()}
        return {
            "protocol": self.protocol,
            "packing": self.packing.model_dump(),
            "run": self.run.model_dump(),
        }

    @property
    def key(self) -> str:
        """Record key: `foamshear.workflow.store.state_key` of `params` (see `TaskKind`)."""
        params = self.params()
        if self.kind.default_step and self.run.dt is None:
            from foamshear.engine.simulation import DT_SAFETY

            params["dt_safety"] = DT_SAFETY[self.protocol]
        return state_key(params)

    @property
    def packing_key(self) -> str:
        """Key of the shared packing record (hash of the `make_packing` parameters)."""
        return packing_key(self.packing.model_dump())

    def packing_point(self) -> StatePoint:
        """The ``packing`` task this point reads its packing from."""
        return StatePoint("packing", self.packing)

    def record_params(self) -> dict[str, Any]:
        """Content of the record's ``params.json``."""
        out = {**self.params(), "key": self.key}
        if self.kind.needs_packing:
            out["packing_key"] = self.packing_key
        return out

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> StatePoint:
        """Rebuild (and validate) a point from `params`."""
        try:
            protocol = params.get("protocol", "packing")
            kind = KINDS[protocol]
            packing = validate_model(PackingConfig, params["packing"], "packing")
            if kind.run_model is None:
                return cls(protocol, packing)
            return cls(protocol, packing, validate_model(kind.run_model, params["run"], protocol))
        except (KeyError, TypeError, AttributeError):
            raise SpecError(f"not the parameters of a state point: {params!r}") from None

    def value(self, name: str) -> Any:
        """A parameter by name (packing or run keyword; None if the kind has no such key)."""
        if name in PACKING_KEYS:
            return getattr(self.packing, name)
        return getattr(self.run, name, None)

    def label(self, keys: Sequence[str] = ()) -> str:
        """Short text, e.g. ``oscillatory phi=0.86 damping=2 omega=0.01``."""
        if not keys:
            lk = self.kind.label_key
            keys = (
                ("phi", "seed") if self.run is None else ("phi", "damping", *([lk] if lk else []))
            )
        return self.protocol + " " + " ".join(f"{k}={_fmt(self.value(k))}" for k in keys)


def estimate_cost(point: StatePoint) -> float:
    """Relative cost of a point (`TaskKind.cost`), for scheduling the longest first."""
    return point.kind.cost(point)


# ------------------------------------------------------------------------------------------------
# Running one task (on a worker)
# ------------------------------------------------------------------------------------------------
def now() -> str:
    """Local time, ISO 8601 with microseconds."""
    t = time.time()
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t)) + f".{int(t % 1 * 1e6):06d}"


def environment() -> dict[str, Any]:
    """Versions, host, process and numba cache directory: the provenance of a record."""
    import numba

    return {
        "foamshear_version": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "xarray": xr.__version__,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "numba_cache_dir": str(getattr(numba.config, "CACHE_DIR", "")),
    }


def error_info(exc: BaseException, started: str) -> dict[str, Any]:
    """Content of ``error.json``: the error in one line, its traceback and the environment."""
    message = str(exc).splitlines()[0] if str(exc) else ""
    return {
        "error": f"{type(exc).__name__}: {message}",
        "type": type(exc).__name__,
        "message": str(exc),
        "traceback": traceback.format_exc(),
        "started": started,
        **environment(),
    }


def run_task(
    store_root: str, params: dict[str, Any], after: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Compute one task of any kind and write its record atomically; skipped if complete.

    Parameters
    ----------
    store_root : str
        The store (a file system the workers share).
    params : dict
        `StatePoint.params` of the point.
    after : dict, optional
        The result of the packing task (only orders the tasks).

    Returns
    -------
    dict
        ``key``, ``status`` ("complete", "skipped", "failed", or "interrupted" when the task
        failed while `STOPPING` was set), ``error`` (one line) for a failure; ``task_time_s``,
        ``cpu_time_s`` and the kind's summary (``wall_time_s``, ``steps``) for a completed task.
    """
    point = StatePoint.from_params(params)
    kind = point.kind
    key = point.key
    store = Store(store_root, create=False)
    if store.status(key, kind.folder) == "complete":
        return {"key": key, "status": "skipped"}
    record = point.record_params()
    started = now()
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        out = kind.compute(store, point)
        with store.transaction(kind.folder, key) as tmp:
            out.write(tmp)
            write_json(tmp / "params.json", record)
            if out.analysis is not None:
                write_json(tmp / "analysis.json", out.analysis)
            write_json(
                tmp / "provenance.json",
                {
                    "started": started,
                    "finished": now(),
                    "task_time_s": time.perf_counter() - t0,
                    "seed": point.packing.seed,
                    **out.provenance,
                    **environment(),
                },
            )
            for path in out.remove_after:  # before the rename: a complete record leaves none
                path.unlink(missing_ok=True)
    except Exception as exc:
        if STOPPING.is_set():  # broken by the shutdown: the point stays missing
            return {"key": key, "status": "interrupted"}
        info = error_info(exc, started)
        store.write_error(key, record, info, kind=kind.folder)
        return {"key": key, "status": "failed", "error": info["error"]}
    return {
        "key": key,
        "status": "complete",
        "task_time_s": time.perf_counter() - t0,
        "cpu_time_s": time.process_time() - c0,
        **out.summary,
    }


def load_packing(store: Store, point: StatePoint) -> Any:
    """The point's packing (`foamshear.Packing`), read from its record in the store; a
    RuntimeError naming why if the record is not complete (an unjammed packing, say)."""
    from foamshear.model.packing import Packing

    pkey = point.packing_key
    status = store.status(pkey, "packings")
    if status != "complete":
        perr = store.error(pkey, "packings") or {}
        why = perr.get("error", f"its record is {status}")
        raise RuntimeError(f"the packing (record {pkey}) could not be made: {why}")
    return Packing.load(store.packing_dir(pkey) / "packing.gsd")


# -- packing -------------------------------------------------------------------------------------
def _compute_packing(store: Store, point: StatePoint) -> Output:
    from foamshear.model.packing import make_packing

    t0 = time.perf_counter()
    packing = make_packing(**point.packing.model_dump())
    wall = time.perf_counter() - t0
    return Output(
        write=lambda d: packing.save(d / "packing.gsd"),
        analysis=None,
        provenance={"wall_time_s": wall, "attrs": packing.attrs},
        summary={"wall_time_s": wall},
    )


def _packing_cost(point: StatePoint) -> float:
    return float(point.packing.n_total) ** 1.5


def _packing_columns(analysis: dict[str, Any], provenance: dict[str, Any]) -> dict[str, Any]:
    attrs = provenance.get("attrs", {})
    return {k: attrs.get(k) for k in ("pressure", "n_rattlers", "energy_per_bubble", "Ly")}


# -- oscillatory and steady runs -----------------------------------------------------------------
def _profile_record(ds: xr.Dataset) -> dict[str, Any]:
    """The normalised `~foamshear.analysis.VelocityProfile` of an oscillatory run, JSON-ready;
    where the run measures none (one cycle from rest) the same keys, NaN, and its ``error``."""
    from foamshear.analysis import VelocityProfile

    try:
        vp = VelocityProfile().compute(ds)
    except ValueError as exc:
        y = np.asarray(ds["y"].values, float)
        nan = [math.nan] * y.size
        return {"y": y.tolist(), "y_over_Ly": (y / float(ds.attrs["Ly"])).tolist(),
                "profile": nan, "profile_err": nan, "vx": nan, "vx_err": nan,
                "error": str(exc)}  # fmt: skip
    return {
        "y": vp.y.tolist(),
        "y_over_Ly": vp.y_over_Ly.tolist(),
        "profile": vp.profile.tolist(),
        "profile_err": vp.profile_err.tolist(),
        "vx": vp.vx.tolist(),
        "vx_err": vp.vx_err.tolist(),
    }


def analyse_run(ds: xr.Dataset) -> dict[str, Any]:
    """The per-record analysis (JSON-ready) of an oscillatory or steady run dataset.

    Oscillatory: `~foamshear.analysis.TotalPhase` (Δ, δ(bottom bin), errors in rad),
    `LocalPhase` δ(y) and the normalised `VelocityProfile` (NaN, with its ``error``, for a run
    that measures none), T1 events.  Steady: the mean wall
    shear stress [ε/σ²] after the transient of `~foamshear.analysis.FlowCurve`'s rule and its
    block-average error.  An analysis that fails is recorded as ``{"error": ...}`` (the run
    itself stays valid).
    """
    from foamshear.analysis import FlowCurve, TotalPhase, block_average

    out: dict[str, Any] = {"protocol": ds.attrs.get("protocol")}
    try:
        if ds.attrs.get("protocol") == "oscillatory":
            tp = TotalPhase().compute(ds)
            lp = tp.local_phase
            out["total_phase"] = tp.to_dict()
            out["local_phase"] = {
                "y": lp.y.tolist(),
                "delta": lp.delta.tolist(),
                "delta_err": lp.delta_err.tolist(),
                "delta_cycle_spread": lp.delta_cycle_spread.tolist(),
            }
            out["profile"] = _profile_record(ds)
            out["t1_events"] = int(ds["t1_events"].sum())
        else:
            fc = FlowCurve()
            t, strain = ds["time"].values, ds["strain"].values
            keep = (strain >= fc.transient_strain) & (t >= fc.transient_time)
            series = ds[fc.stress_variable].values[keep]
            mean, err = math.nan, math.nan
            if series.size >= fc.n_blocks:
                mean, err = block_average(series, fc.n_blocks)
            out["stress"] = {
                "variable": fc.stress_variable,
                "mean": mean,
                "err": err,
                "n_samples": int(series.size),
                "transient_strain": fc.transient_strain,
                "transient_time": fc.transient_time,
            }
        out["n_contacts_mean"] = float(ds["n_contacts"].mean())
    except (ValueError, KeyError) as exc:
        out["error"] = f"{type(exc).__name__}: {exc}"
    return out


def _run_output(run: Any, remove_after: tuple[Path, ...] = ()) -> Output:
    attrs = run.dataset.attrs
    wall, steps = float(attrs["wall_time_s"]), int(attrs["steps"])
    return Output(
        write=run.save,
        analysis=analyse_run(run.dataset),
        provenance={
            "wall_time_s": wall,
            "steps": steps,
            "steps_per_s": steps / wall if wall > 0 else None,
            "dt": float(attrs["dt"]),
            "n_interior": int(attrs["n_interior"]),
        },
        summary={"wall_time_s": wall, "steps": steps},
        remove_after=remove_after,
    )


def _compute_oscillatory(store: Store, point: StatePoint) -> Output:
    from foamshear.engine.simulation import simulate_oscillatory

    packing = load_packing(store, point)
    checkpoint = store.checkpoint_path(point.key)
    checkpoint.parent.mkdir(exist_ok=True)
    kwargs = point.run.model_dump()
    try:  # resumes from the checkpoint a killed attempt left (bit-identical)
        run = simulate_oscillatory(packing, checkpoint=checkpoint, **kwargs)
    except ValueError as exc:
        if not (checkpoint.is_file() and "checkpoint" in str(exc)):
            raise
        checkpoint.unlink()  # unreadable: start again from the packing
        run = simulate_oscillatory(packing, checkpoint=checkpoint, **kwargs)
    return _run_output(run, (checkpoint,))


def _compute_steady(store: Store, point: StatePoint) -> Output:
    from foamshear.engine.simulation import simulate_steady

    return _run_output(simulate_steady(load_packing(store, point), **point.run.model_dump()))


def _run_cost(point: StatePoint) -> float:
    """Simulated time (oscillatory: (cycles + transient_cycles)·2π/ω; steady: max(strain/γ̇,
    min_time)) times N_t times max(b*, 0.2), since the default step shrinks as 1/b* at large
    damping, over the protocol's step margin ``DT_SAFETY[protocol]`` (steps ∝ 1/step)."""
    from foamshear.engine.simulation import DT_SAFETY

    run = point.run
    if isinstance(run, OscillatoryConfig):
        t = (run.cycles + run.transient_cycles) * 2 * math.pi / run.omega
    else:
        t = max(run.strain / run.shear_rate, run.min_time)
    return t * point.packing.n_total * max(run.damping, 0.2) / DT_SAFETY[point.protocol]


#: Scalars of an oscillatory record's ``total_phase`` tabulated by collect (rad).
OSCILLATORY_SCALARS = (
    "Delta",
    "Delta_err",
    "Delta_fit_err",
    "Delta_cycle_spread",
    "delta_bottom",
    "delta_bottom_err",
)


def _oscillatory_columns(analysis: dict[str, Any], provenance: dict[str, Any]) -> dict[str, Any]:
    tp = analysis.get("total_phase", {})
    prof = analysis.get("profile", {})
    out: dict[str, Any] = {name: tp.get(name) for name in OSCILLATORY_SCALARS}
    out["t1_events"] = analysis.get("t1_events")
    for name in ("profile", "profile_err", "y_over_Ly"):
        out[name] = (prof.get(name), "bin")
    return out


def _steady_columns(analysis: dict[str, Any], provenance: dict[str, Any]) -> dict[str, Any]:
    stress = analysis.get("stress", {})
    return {"stress_wall": stress.get("mean"), "stress_wall_err": stress.get("err")}


# -- linear response -----------------------------------------------------------------------------
def _floats(values: Any) -> list[float | None]:
    """Floats as a JSON list, NaN as None."""
    return [float(v) if np.isfinite(v) else None for v in np.asarray(values, dtype=float)]


def _compute_linear(store: Store, point: StatePoint) -> Output:
    """Δ(ω), δ(bottom bin), the normalised profiles and G*(ω) of one frequency-domain scan."""
    from foamshear.linear.response import linear_response

    packing = load_packing(store, point)
    run = point.run
    t0, c0 = time.perf_counter(), time.process_time()
    lr = linear_response(
        packing,
        np.asarray(run.omega, float),
        damping=run.damping,
        damping_law=run.damping_law,
        bin_height=run.bin_height,
        particles=False,
    )
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    ds = lr.dataset
    analysis = {
        "omega": lr.omega.tolist(),
        "Delta": _floats(lr.Delta),
        "delta_bottom": _floats(ds["delta_bottom"].values),
        "profile": [_floats(row) for row in lr.profile],
        "y_over_Ly": (lr.y / lr.Ly).tolist(),
        "G_storage": _floats(lr.G_storage),
        "G_loss": _floats(lr.G_loss),
        "residual_max": float(np.nanmax(ds["residual"].values)),
        "n_bins": int(ds.attrs["n_bins"]),
        "bin_height": float(ds.attrs["bin_height"]),
        "Ly": lr.Ly,
        "Lx": float(ds.attrs["Lx"]),
        "n_interior": int(ds.attrs["n_interior"]),
        "n_contacts": int(ds.attrs["n_contacts"]),
        "n_no_contact": int(ds.attrs["n_no_contact"]),
        "n_detached": int(ds.attrs["n_detached"]),
        "packing_attrs": dict(packing.attrs),
        "wall_time_s": wall,
        "cpu_time_s": cpu,
    }
    return Output(
        write=lambda d: lr.save(d / "lr.nc"),
        analysis=analysis,
        provenance={"wall_time_s": wall, "cpu_time_s": cpu},
        summary={"wall_time_s": wall, "cpu_time_s": cpu},
    )


def _linear_cost(point: StatePoint) -> float:
    """N_t^1.5 per frequency (a sparse solve per ω), on the scale of `_run_cost`."""
    return float(point.packing.n_total) ** 1.5 * len(point.run.omega)


def _linear_columns(analysis: dict[str, Any], provenance: dict[str, Any]) -> dict[str, Any]:
    return {
        "linear_response_Delta": (analysis.get("Delta"), "frequency"),
        "linear_response_omega": (analysis.get("omega"), "frequency"),
        "linear_response_residual_max": analysis.get("residual_max"),
    }


# ------------------------------------------------------------------------------------------------
# The registry: one entry per kind
# ------------------------------------------------------------------------------------------------
#: Every task kind, by name.  A new kind is one entry here.
KINDS: dict[str, TaskKind] = {
    k.name: k
    for k in (
        TaskKind(
            "packing",
            None,
            _compute_packing,
            _packing_cost,
            _packing_columns,
            folder="packings",
        ),
        TaskKind(
            "oscillatory",
            OscillatoryConfig,
            _compute_oscillatory,
            _run_cost,
            _oscillatory_columns,
            label_key="omega",
            default_step=True,
        ),
        TaskKind(
            "steady",
            SteadyConfig,
            _compute_steady,
            _run_cost,
            _steady_columns,
            label_key="shear_rate",
            default_step=True,
        ),
        TaskKind(
            "linear_response",
            LinearResponseConfig,
            _compute_linear,
            _linear_cost,
            _linear_columns,
            vector_keys=("omega",),
            label_key="damping_law",
        ),
    )
}
