"""``foamshear pack``, ``foamshear run oscillatory|steady`` and ``foamshear demo``.

A run folder holds ``command.json`` (the command and its validated parameters), ``run.nc``,
``summary.json``, ``log.tsv`` (time, energies, stresses, contacts and the walls' work, a row per
sample, written as the run goes) and, while an oscillatory run is under way, ``checkpoint.npz``:
the same command again resumes from the checkpoint, or reports a finished run and skips it.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer

from foamshear.cli._common import (
    RECORD,
    BadInput,
    Claim,
    LogFile,
    Overwrite,
    Quiet,
    Session,
    claim_folder,
    command,
    config_option,
    deferred,
    file_digest,
    file_output,
    h,
    new_app,
    option_rules,
    read_config,
    read_packing,
    rules_from_model,
    session,
    settle,
)
from foamshear.model.params import OscillatoryConfig, PackingConfig, SteadyConfig

__all__ = ["demo", "pack", "run_app", "run_oscillatory", "run_steady"]

run_app = new_app(help="Shear a packing: oscillatory, steady or quasistatic (AQS).")

UNITS = {
    "omega": "[1/τ]",
    "amplitude": "[σ]",
    "dt": "[τ]",
    "bin_height": "[σ]",
    "mass": "[m]",
    "shear_rate": "[1/τ]",
    "min_time": "[τ]",
}
PACKING_RULES = rules_from_model(PackingConfig)
OSCILLATORY_RULES = rules_from_model(OscillatoryConfig, UNITS)
STEADY_RULES = rules_from_model(SteadyConfig, UNITS)
#: Files a run writes into its folder (replaced by --overwrite: `_claim_run`, `_previous_kept`).
RUN_FILES = (
    "run.nc",
    "summary.json",
    "log.tsv",
    "log.tsv.tmp",
    "checkpoint.npz",
    "checkpoint.npz.tmp.npz",
    "trajectory.gsd",
    "run.nc.tmp",
    "summary.json.tmp",
)


def _opt(model: Any, name: str, text: str, *flags: str) -> Any:
    """The option of field ``name`` of a parameter model (its default, shown in the help, is
    the model's: ``_PACK``, ``_OSC``, ``_STEADY`` hold them)."""
    return typer.Option(*flags, help=h(text))


#: The parameter models' defaults, the flags' defaults (every default is written once, there).
#: The drive itself (ω, γ̇) has no default in the Python API; the command line offers one, the
#: middle of the paper's ranges, so that a first ``foamshear run oscillatory`` just runs.
_PACK = PackingConfig.model_validate({})
_OSC = OscillatoryConfig.model_validate({"omega": 0.01})
_STEADY = SteadyConfig.model_validate({"shear_rate": 1e-3})


# the option vocabulary of these commands
OutputRun = Annotated[
    Path, typer.Option("--output", "-o", help=h("output folder"), file_okay=False)
]
PackingFile = Annotated[
    Path | None,
    typer.Option(
        help=h(
            "packing GSD file: from 'foamshear pack', or another tool's with positions, "
            "diameters, box and wall roles; default: make one from [packing] of --config"
        ),
        show_default=False,
        dir_okay=False,
    ),
]
Damping = Annotated[float | None, _opt(OscillatoryConfig, "damping", "damping b* = bσ/√(εm), > 0")]
DampingLaw = Annotated[
    str | None,
    _opt(OscillatoryConfig, "damping_law", "damping law: contact, contact-normal or reservoir"),
]
Integrator = Annotated[str | None, _opt(OscillatoryConfig, "integrator", "gear or verlet")]
Dt = Annotated[
    float | None,
    typer.Option(
        help=h(
            "largest time step [τ], > 0 and at most the stability limit of the packing; "
            "default: 0.9 (oscillatory) or 0.75 (steady) × that limit"
        ),
        show_default=False,
    ),
]

Threads = Annotated[
    int | None,
    typer.Option(
        help=h(
            "kernel threads: 1 the serial kernels, 2 or more the threaded ones (at most "
            "NUMBA_NUM_THREADS; the same numbers for any count); default: threaded from 4096 "
            "bubbles, serial below"
        ),
        show_default=False,
    ),
]


def _threads(threads: int | None) -> int | None:
    """``--threads`` checked before anything is written (`foamshear.engine.resolve_threads`)."""
    from foamshear.engine.engine import resolve_threads
    from foamshear.model.params import ParameterError

    if threads is None:
        return None
    try:
        resolve_threads(threads, 0)
    except ParameterError as exc:
        raise BadInput("--threads", exc.problem, exc.allowed) from None
    return threads


def _settle_model(
    model: Any,
    rules: dict[str, Any],
    ctx: typer.Context,
    tables: dict[str, Any],
    table: str,
    config: Path | None,
    fixed: dict[str, Any] | None = None,
) -> Any:
    """The parameter model of ``table``: flags over the config file over the defaults."""
    from pydantic import ValidationError

    values = settle(ctx, rules, tables, table, config)
    values.update(fixed or {})
    try:
        return model(**{k: v for k, v in values.items() if v is not None})
    except ValidationError as exc:  # what the rules do not cover: one line all the same
        err = exc.errors()[0]
        name = str(err["loc"][0]) if err["loc"] else table
        raise BadInput("--" + name.replace("_", "-"), err["msg"], "see --help") from None


def _packing(
    s: Session,
    ctx: typer.Context,
    packing: Path | None,
    tables: dict[str, Any],
    config: Path | None,
    fixed: dict[str, Any] | None = None,
) -> tuple[Any, dict[str, Any], PackingConfig | None]:
    """The packing file read (or the parameters of the one to make) and its identity."""
    if packing is not None:
        pk = read_packing(packing)
        for key, value in tables.get("packing", {}).items():
            if key in pk.attrs and value != pk.attrs[key]:
                raise BadInput(
                    "--config",
                    f"[packing] of {str(config)!r} has {key} = {value!r}, the packing "
                    f"{str(packing)!r} {key} = {pk.attrs[key]!r}",
                    "a [packing] table that agrees with --packing, or none",
                )
        return pk, {"packing_sha256": file_digest(packing)}, None
    cfg = _settle_model(PackingConfig, PACKING_RULES, ctx, tables, "packing", config, fixed)
    return None, {"packing": cfg.model_dump()}, cfg


def _compile_note(s: Session, pk: Any, integrator: str, threads: int | None) -> bool:
    """Say so when the run's first step will compile the kernels (a cold numba cache); True
    then."""
    from foamshear.engine.engine import kernels_cached

    if kernels_cached(threads, pk.n_total, integrator):
        return False
    s.note("compiling the kernels on first use of this build (1–3 min; later runs load them)")
    return True


def _rate(steps: int, wall: float, compiled: bool) -> str:
    """``"N steps in T s (R steps/s)"`` of a run's result line, saying when T holds a compile."""
    note = ", the compile included" if compiled else ""
    return f"{steps:,} steps in {wall:.1f} s ({steps / max(wall, 1e-9):,.0f} steps/s{note})"


def _nothing_to_do(s: Session, output: Path, result: str) -> None:
    """Say that ``output`` already holds this run, finished, and print its result line."""
    s.start()
    s.note(f"{output} already holds this run, finished; nothing to do (--overwrite runs it again)")
    s.result(result)


def _unjammed_is_bad_input(make: Any, cfg: PackingConfig) -> Any:
    """``make(**cfg)``: a packing below jamming reported as bad input of ``--phi``, a cell too
    small for its bubbles as bad input of the flag named, one FIRE cannot relax as bad input
    of the packing's parameters.

    The minimisation is one call into compiled code, so a signal is only recorded while it runs
    and ends the command when it returns (`deferred`): raised while the compiled call boxes its
    arguments or results, it crashed the interpreter.
    """
    from foamshear.model.params import ParameterError

    try:
        with deferred():
            return make(**cfg.model_dump())
    except ParameterError as exc:
        flag = "--" + exc.parameter.replace("_", "-")
        raise BadInput(flag, exc.problem, exc.allowed) from None
    except RuntimeError as exc:
        if "FIRE did not converge" not in str(exc):
            raise
        values = ", ".join(f"{k}={v:g}" for k, v in cfg.model_dump().items() if k != "seed")
        raise BadInput(
            "--n-total/--phi/--size-ratio/--aspect",
            f"{values} give a packing FIRE cannot relax ({str(exc).split(';')[0]})",
            "a size ratio nearer 1, a phi nearer 0.86, an aspect nearer 1",
        ) from None
    except ValueError as exc:
        if "unjammed" not in str(exc):
            raise
        raise BadInput(
            "--phi", f"{cfg.phi:g} gives an unjammed packing (no force network)",
            f"φ above jamming, about 0.84 for size ratio {cfg.size_ratio:g}",
        ) from None  # fmt: skip


def _make(s: Session, cfg: PackingConfig) -> Any:
    from foamshear.model.packing import make_packing

    values = ", ".join(f"{k}={v}" for k, v in cfg.model_dump().items())
    s.note(f"making a packing: {values}")
    t0 = time.perf_counter()
    pk = _unjammed_is_bad_input(make_packing, cfg)
    s.note(
        f"packing: N_t={pk.n_total} (interior {pk.n_interior}), L_y={pk.ly:.2f} [σ], residual "
        f"force {pk.attrs['residual_force']:.1e} ({time.perf_counter() - t0:.1f} s)"
    )
    return pk


def _check_length(pk: Any, cfg: Any, protocol: str) -> None:
    """Reject a run longer than `foamshear.engine.timestep.MAX_RUN_STEPS` before anything is
    written (the rule the run itself applies).

    The error names the first of the run's length parameters (``dt``, then the cycles or the
    strain and least time) whose default would make the run short enough, else the drive
    (``omega``, ``shear_rate``).
    """
    from foamshear.engine.steady import STEADY_SHORTER
    from foamshear.engine.timestep import (
        MAX_RUN_STEPS,
        OSCILLATORY_SHORTER,
        check_run_length,
        choose_dt,
        whole_steps,
    )
    from foamshear.model.params import ParameterError

    def steps_of(c: Any) -> tuple[int, float]:
        dt_max, _ = choose_dt(pk, protocol, c.integrator, c.damping, c.mass, c.dt)
        if protocol == "oscillatory":
            sps, dt = whole_steps(2 * math.pi / c.omega, c.n_phase, dt_max)
            return sps * c.n_phase * (c.cycles + c.transient_cycles), dt
        return math.ceil(max(c.strain / c.shear_rate, c.min_time) / dt_max), dt_max

    try:
        if protocol == "oscillatory":
            _, limit = choose_dt(pk, protocol, cfg.integrator, cfg.damping, cfg.mass, cfg.dt)
            omega_max = 2 * math.pi / limit  # a period of at least one stable step
            if cfg.omega > omega_max:
                raise ParameterError(
                    "omega",
                    f"{cfg.omega:g} has a period shorter than the stable step {limit:.3g} τ of "
                    "this packing",
                    f"a number > 0 and <= {omega_max:.4g} [1/τ]",
                )
            drive, lengths, shorter = "omega", ("cycles", "transient_cycles"), OSCILLATORY_SHORTER
        else:
            drive, lengths, shorter = "shear_rate", ("strain", "min_time"), STEADY_SHORTER
        steps, dt = steps_of(cfg)
        if steps <= MAX_RUN_STEPS:
            return
        name = drive
        for p in ("dt", *lengths):
            default = type(cfg).model_fields[p].default
            if getattr(cfg, p) != default:
                if steps_of(cfg.model_copy(update={p: default}))[0] <= MAX_RUN_STEPS:
                    name = p
                    break
        advice = {"dt": DT_SHORTER, "cycles": "fewer cycles",
                  "transient_cycles": "fewer transient cycles", "strain": "a smaller strain",
                  "min_time": "a shorter min time"}.get(name, shorter)  # fmt: skip
        check_run_length(steps, name, getattr(cfg, name), dt, advice)
    except ParameterError as exc:
        flag = "--" + exc.parameter.replace("_", "-")
        raise BadInput(flag, exc.problem, exc.allowed) from None


def _check_run(pk: Any, cfg: Any, protocol: str) -> None:
    """The step and the length of a run of ``cfg`` on ``pk``, checked before anything is
    written (`_check_dt`, `_check_length`)."""
    _check_dt(pk, cfg.dt, cfg.integrator, cfg.damping, cfg.mass, protocol)
    _check_length(pk, cfg, protocol)


def _check_dt(
    pk: Any,
    dt: float | None,
    integrator: str,
    damping: float,
    mass: float,
    protocol: str,
    label: str = "--dt",
) -> None:
    """Reject a step above the packing's stability limit before anything is written."""
    if dt is None:
        return
    from foamshear.engine.simulation import DT_SAFETY, default_dt

    limit = default_dt(pk, integrator, damping, mass, protocol) / DT_SAFETY[protocol]
    if dt > limit:
        raise BadInput(
            label,
            f"{dt:g} is unstable on this packing (integrator {integrator}, b* = {damping:g})",
            f"a number > 0 and <= {limit:.4g} [τ]",
        )


def _claim_run(output: Path, params: dict[str, Any], overwrite: bool) -> Claim:
    """The output folder of a run.  With ``--overwrite`` the files of a finished run there stay
    (`_previous_kept` replaces them once the new run is done); those of a failed run go."""
    claim = claim_folder(output, "run " + params["protocol"], params, overwrite)
    broken = _unreadable_run(output) if claim.state == "same" else None
    if broken is not None:
        session().note(f"{output / 'run.nc'} is unreadable ({broken}); running it again")
    replaced = claim.state == "overwrite" and claim.failed is not None
    if replaced or broken is not None:
        for name in RUN_FILES:
            (output / name).unlink(missing_ok=True)
    return claim


#: How to shorten a run that the step asked (``--dt``) made too long (`_check_length`).
DT_SHORTER = "a larger dt"

#: Where ``--overwrite`` keeps the run it replaces until the new one is done.
PREVIOUS = ".previous"


@contextmanager
def _previous_kept(s: Session, output: Path, claim: Claim) -> Iterator[None]:
    """Inside: the new run of ``--overwrite``; the previous run's files (and record) wait in
    ``OUT/.previous``, removed once the new run is done, put back if it does not finish
    (interrupted, refused or failed)."""
    if claim.state != "overwrite" or claim.failed is not None:
        yield
        return
    backup = output / PREVIOUS
    backup.mkdir(exist_ok=True)
    for name in (*RUN_FILES, RECORD):
        if (output / name).exists():
            os.replace(output / name, backup / name)
    try:
        yield
    except BaseException:
        for name in (*RUN_FILES, RECORD):
            (output / name).unlink(missing_ok=True)
        for f in backup.iterdir():
            os.replace(f, output / f.name)
        backup.rmdir()
        s.claim = None  # the previous run is back, with its own record
        s.where = lambda: (
            f"interrupted; the previous run in {output} is kept; run the same command again to "
            "replace it"
        )
        raise
    shutil.rmtree(backup, ignore_errors=True)


def _unreadable_run(output: Path) -> str | None:
    """Why the ``run.nc`` of a finished run in ``output`` cannot be read (None if it can, or if
    the run is not finished)."""
    if (output / "checkpoint.npz").exists() or not (output / "run.nc").is_file():
        return None
    import xarray as xr

    try:
        with xr.open_dataset(output / "run.nc", engine="h5netcdf"):
            return None
    except Exception as exc:  # h5py and xarray raise OSError, ValueError, ... on a corrupt file
        return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


def _finished(output: Path) -> dict[str, Any] | None:
    """The summary of a finished run in ``output`` (None while it is not finished)."""
    if (output / "checkpoint.npz").exists() or not (output / "run.nc").is_file():
        return None
    try:
        summary: dict[str, Any] = json.loads((output / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return summary


# ------------------------------------------------------------------------------------------------
# pack
# ------------------------------------------------------------------------------------------------
def _same_packing(path: Path, cfg: PackingConfig) -> str | None:
    """None if ``path`` is a foamshear packing of ``cfg``; else what differs."""
    from foamshear.model.packing import Packing

    try:
        attrs = Packing.load(path).attrs
    except Exception:
        return "it is not a foamshear packing"
    diff = [
        f"{k} {attrs.get(k)} there, {v} asked"
        for k, v in cfg.model_dump().items()
        if attrs.get(k) != v
    ]
    return "; ".join(diff) or None


@command
@option_rules(PACKING_RULES)
def pack(
    ctx: typer.Context,
    output: Annotated[
        Path, typer.Option("--output", "-o", help=h("GSD file to write"), dir_okay=False)
    ] = Path("packing.gsd"),
    n_total: Annotated[
        int, _opt(PackingConfig, "n_total", "bubbles, walls included, 40 to 10,000,000")
    ] = _PACK.n_total,
    phi: Annotated[float, _opt(PackingConfig, "phi", "packing fraction φ, 0 < φ < 1")] = _PACK.phi,
    size_ratio: Annotated[
        float, _opt(PackingConfig, "size_ratio", "large/small diameter, 1 to 10")
    ] = _PACK.size_ratio,
    aspect: Annotated[
        float, _opt(PackingConfig, "aspect", "L_x / L_y, 0.01 to 100")
    ] = _PACK.aspect,
    seed: Annotated[int, _opt(PackingConfig, "seed", "random seed, >= 0")] = _PACK.seed,
    config: Annotated[Path | None, config_option("[packing]")] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Make a random bidisperse packing at an energy minimum, with rough walls (GSD)."""
    from foamshear.model.packing import make_packing

    s = session()
    tables = read_config(config)
    cfg = _settle_model(PackingConfig, PACKING_RULES, ctx, tables, "packing", config)
    file_output(output)
    if output.exists() and not overwrite:
        differs = _same_packing(output, cfg)
        if differs is not None:
            raise BadInput(
                "--output",
                f"{str(output)!r} exists ({differs})",
                "a new file, the same parameters, or --overwrite",
            )
        s.start()
        s.note(f"{output} already holds this packing; nothing to do (--overwrite makes it again)")
        s.result(
            f"{output}: a packing of " + ", ".join(f"{k}={v}" for k, v in cfg.model_dump().items())
        )
        return
    s.start()
    t0 = time.perf_counter()
    p = _unjammed_is_bad_input(make_packing, cfg)
    p.save(output)
    a = p.attrs
    s.result(
        f"wrote {output}: N_t={p.n_total} (interior {p.n_interior}), L_x={p.lx:.3f}, "
        f"L_y={p.ly:.3f} [σ], φ={p.phi:.4f}, energy={a['energy']:.4e}, "
        f"residual force={a['residual_force']:.1e}, pressure={a['pressure']:.3e}, "
        f"rattlers={a['n_rattlers']} ({time.perf_counter() - t0:.1f} s)"
    )


# ------------------------------------------------------------------------------------------------
# run oscillatory / demo
# ------------------------------------------------------------------------------------------------
def _write_summary(out: Path, run: Any) -> dict[str, Any]:
    from foamshear.analysis import TotalPhase

    ds = run.dataset
    summary: dict[str, Any] = {
        k: v for k, v in ds.attrs.items() if isinstance(v, int | float | str)
    }
    if ds.attrs.get("protocol") == "oscillatory":
        tp = TotalPhase().compute(ds)
        summary.update(
            total_phase=tp.Delta,
            total_phase_err=tp.Delta_err,
            delta_bottom=tp.delta_bottom,
            t1_events=int(ds.t1_events.sum()),
        )
    elif ds.attrs.get("protocol") == "steady":
        summary["shear_stress_wall_second_half"] = _second_half_stress(ds)
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, default=float))
    os.replace(tmp, out / "summary.json")
    return summary


def _checkpoint_count(path: Path, name: str) -> int:
    """Entry ``name`` of a run's checkpoint (``cycle``: oscillatory, ``step``: quasistatic),
    0 when there is none or it is unreadable (the run then says why)."""
    import numpy as np

    try:
        with np.load(path, allow_pickle=False) as f:
            return int(f[name])
    except Exception:
        return 0


def _oscillatory_line(output: Path, s: dict[str, Any]) -> str:
    err = s["total_phase_err"]
    # an error beyond a quarter period: the cycles do not agree on the bottom's phase
    vague = err is not None and err > math.pi / 2
    return (
        f"{output / 'run.nc'}: total phase shift Δ = {s['total_phase']:.5f} ± "
        f"{err:.5f} rad (δ(bottom) = {s['delta_bottom']:.5f})"
        + (" — not determined: its error exceeds π/2" if vague else "")
        + f", T1 events {s['t1_events']}"
    )


def _oscillatory(
    s: Session,
    output: Path,
    pk: Any,
    pcfg: PackingConfig | None,
    cfg: OscillatoryConfig,
    identity: dict[str, Any],
    trajectory: bool,
    overwrite: bool,
    threads: int | None = None,
) -> None:
    """Validate, claim the folder, then run (or resume, or skip) an oscillatory run."""
    from foamshear.engine.simulation import simulate_oscillatory

    if pk is not None:
        _check_run(pk, cfg, "oscillatory")
    params = {"protocol": "oscillatory", **cfg.model_dump(), "trajectory": trajectory, **identity}
    claim = _claim_run(output, params, overwrite)
    n_cycles = cfg.cycles + cfg.transient_cycles
    ckpt = output / "checkpoint.npz"
    if claim.state == "same" and (summary := _finished(output)) is not None:
        _nothing_to_do(s, output, _oscillatory_line(output, summary))
        return
    with _previous_kept(s, output, claim):
        if pk is None:
            assert pcfg is not None
            pk = _make(s, pcfg)
            _check_run(pk, cfg, "oscillatory")
        claim.write_record()
        s.start()
        compiled = _compile_note(s, pk, cfg.integrator, threads)
        start = _checkpoint_count(ckpt, "cycle")

        def where() -> str:
            k = _checkpoint_count(ckpt, "cycle")
            if k == 0:
                return (
                    f"interrupted in the first of {n_cycles} cycles, before the first "
                    "checkpoint; run the same command again to start"
                )
            return (
                f"interrupted after {k} of {n_cycles} cycles; checkpoint saved; "
                "run the same command again to resume"
            )

        s.where = where
        s.note(
            f"oscillatory shear of {pk.n_total} bubbles: omega={cfg.omega:g} [1/τ], "
            f"A={cfg.amplitude:g} [σ] (strain amplitude A/L_y={cfg.amplitude / pk.ly:.3g}), "
            f"b*={cfg.damping:g} ({cfg.damping_law}), "
            f"{cfg.transient_cycles} + {cfg.cycles} cycles -> {output}"
        )
        if start:
            s.note(f"resuming from the checkpoint after {start} of {n_cycles} cycles")
        traj = output / "trajectory.gsd" if trajectory else None
        leg_start = time.perf_counter()  # this command's leg (the run's wall time has every leg)
        try:
            with s.step_progress(f"omega={cfg.omega:g}") as update, deferred():
                run = simulate_oscillatory(
                    pk,
                    checkpoint=ckpt,
                    trajectory=traj,
                    progress=update,
                    log=output / "log.tsv",
                    threads=threads,
                    **cfg.model_dump(),
                )
        except ValueError as exc:
            raise BadInput("--output", str(exc), "a run folder of these parameters") from None
        run.save(output)
        summary = _write_summary(output, run)
        ckpt.unlink(missing_ok=True)
        a = run.dataset.attrs
        ran = int(a["steps"]) - start * int(a["steps_per_period"])
        s.result(
            f"wrote {_oscillatory_line(output, summary)}; ran "
            f"{_rate(ran, time.perf_counter() - leg_start, compiled)}"
            + (f"; trajectory {traj}" if traj is not None else "")
        )


OSC_HELP = "TOML file of parameters (tables [packing], [oscillatory]); flags override it"


@run_app.command("oscillatory")
@command
@option_rules(OSCILLATORY_RULES)
def run_oscillatory(
    ctx: typer.Context,
    output: OutputRun = Path("run"),
    packing: PackingFile = None,
    omega: Annotated[
        float, _opt(OscillatoryConfig, "omega", "angular frequency ω [1/τ], > 0")
    ] = _OSC.omega,
    amplitude: Annotated[
        float, _opt(OscillatoryConfig, "amplitude", "wall amplitude A [σ], > 0")
    ] = _OSC.amplitude,
    damping: Damping = _OSC.damping,
    damping_law: DampingLaw = _OSC.damping_law,
    cycles: Annotated[
        int, _opt(OscillatoryConfig, "cycles", "measured cycles, >= 1")
    ] = _OSC.cycles,
    transient_cycles: Annotated[
        int, _opt(OscillatoryConfig, "transient_cycles", "cycles run before measuring, >= 0")
    ] = _OSC.transient_cycles,
    integrator: Integrator = _OSC.integrator,
    dt: Dt = None,
    record_positions: Annotated[
        bool,
        typer.Option(
            "--record-positions/--no-record-positions",
            help=h("also store every bubble's position at every sample in run.nc"),
        ),
    ] = _OSC.record_positions,
    trajectory: Annotated[
        bool,
        typer.Option(help=h("also write OUT/trajectory.gsd (OVITO, freud): a frame per sample")),
    ] = False,
    config: Annotated[Path | None, typer.Option("--config", "-c", help=h(OSC_HELP))] = None,
    threads: Threads = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Oscillatory shear x_b = A sin(ωt): writes OUT/run.nc, OUT/summary.json, OUT/log.tsv.

    Resumable: interrupted (Ctrl-C), the same command again continues from the last cycle's
    checkpoint; a finished run is reported and skipped.
    """
    s = session()
    threads = _threads(threads)
    tables = read_config(config)
    cfg = _settle_model(OscillatoryConfig, OSCILLATORY_RULES, ctx, tables, "oscillatory", config)
    pk, identity, pcfg = _packing(s, ctx, packing, tables, config)
    _oscillatory(s, output, pk, pcfg, cfg, identity, trajectory, overwrite, threads)


@command
@option_rules(OSCILLATORY_RULES)
def demo(
    ctx: typer.Context,
    n_total: Annotated[
        int, _opt(PackingConfig, "n_total", "bubbles, walls included, 40 to 10,000,000")
    ] = _PACK.n_total,
    omega: Annotated[float, typer.Option(help=h("angular frequency ω [1/τ], > 0"))] = 0.02,
    damping: Damping = _OSC.damping,
    cycles: Annotated[
        int, _opt(OscillatoryConfig, "cycles", "measured cycles, >= 1")
    ] = _OSC.cycles,
    transient_cycles: Annotated[
        int, _opt(OscillatoryConfig, "transient_cycles", "cycles run before measuring, >= 0")
    ] = _OSC.transient_cycles,
    output: OutputRun = Path("results/demo"),
    config: Annotated[Path | None, typer.Option("--config", "-c", help=h(OSC_HELP))] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Pack the paper's system (φ = 0.86, seed 0), shear it at one frequency, print Δ."""
    s = session()
    tables = read_config(config)
    cfg = _settle_model(OscillatoryConfig, OSCILLATORY_RULES, ctx, tables, "oscillatory", config)
    _, identity, pcfg = _packing(s, ctx, None, tables, config)
    _oscillatory(s, output, None, pcfg, cfg, identity, False, overwrite)


# ------------------------------------------------------------------------------------------------
# run steady
# ------------------------------------------------------------------------------------------------
STEADY_HELP = "TOML file of parameters (tables [packing], [steady]); flags override it"


@run_app.command("steady")
@command
@option_rules(STEADY_RULES)
def run_steady(
    ctx: typer.Context,
    output: OutputRun = Path("run"),
    packing: PackingFile = None,
    shear_rate: Annotated[
        float, _opt(SteadyConfig, "shear_rate", "shear rate γ̇ [1/τ], > 0")
    ] = _STEADY.shear_rate,
    damping: Damping = _OSC.damping,
    damping_law: DampingLaw = _OSC.damping_law,
    strain: Annotated[
        float, _opt(SteadyConfig, "strain", "total strain γ̇ t at least, > 0")
    ] = _STEADY.strain,
    min_time: Annotated[
        float, _opt(SteadyConfig, "min_time", "least duration [τ], >= 0")
    ] = _STEADY.min_time,
    integrator: Integrator = _OSC.integrator,
    dt: Dt = None,
    config: Annotated[Path | None, typer.Option("--config", "-c", help=h(STEADY_HELP))] = None,
    threads: Threads = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Steady shear x_b = L_y γ̇ t: writes OUT/run.nc, OUT/summary.json, OUT/log.tsv.

    A finished run of the same parameters is reported and skipped; steady runs keep no
    checkpoint (interrupted, the same command starts again).
    """
    from foamshear.engine.simulation import simulate_steady

    s = session()
    threads = _threads(threads)
    tables = read_config(config)
    cfg = _settle_model(SteadyConfig, STEADY_RULES, ctx, tables, "steady", config)
    pk, identity, pcfg = _packing(s, ctx, packing, tables, config)
    if pk is not None:
        _check_run(pk, cfg, "steady")
    params = {"protocol": "steady", **cfg.model_dump(), **identity}
    claim = _claim_run(output, params, overwrite)
    if claim.state == "same" and _finished(output) is not None:
        _nothing_to_do(s, output, _steady_line(output, _load_run(output)))
        return
    with _previous_kept(s, output, claim):
        if pk is None:
            assert pcfg is not None
            pk = _make(s, pcfg)
            _check_run(pk, cfg, "steady")
        claim.write_record()
        s.start()
        compiled = _compile_note(s, pk, cfg.integrator, threads)
        done = [0, 0]

        def where() -> str:
            return (
                f"interrupted at step {done[0]:,} of {done[1]:,}; steady runs keep no checkpoint; "
                "run the same command again to start over"
            )

        s.where = where
        s.note(
            f"steady shear of {pk.n_total} bubbles: shear rate {cfg.shear_rate:g} [1/τ], "
            f"b*={cfg.damping:g} ({cfg.damping_law}) -> {output}"
        )
        with s.step_progress(f"rate={cfg.shear_rate:g}") as update, deferred():

            def progress(k: int, n: int) -> None:
                done[:] = [k, n]
                update(k, n)

            run = simulate_steady(
                pk, progress=progress, log=output / "log.tsv", threads=threads, **cfg.model_dump()
            )
        run.save(output)
        _write_summary(output, run)
    a = run.dataset.attrs
    s.result(
        f"wrote {_steady_line(output, run)}; ran "
        f"{_rate(int(a['steps']), float(a['wall_time_s']), compiled)}"
    )


def _load_run(output: Path) -> Any:
    from foamshear.engine.simulation import Run

    return Run.load(output)


def _second_half_stress(ds: Any) -> float:
    """The mean wall shear stress of a steady run over its second half in time [ε/σ²] (the
    quick look of the command line; `foamshear.analysis.FlowCurve` has the full rules)."""
    half = ds.time > ds.time[-1] / 2
    return float(ds.shear_stress_wall[half].mean())


def _steady_line(output: Path, run: Any) -> str:
    sigma = _second_half_stress(run.dataset)
    return f"{output / 'run.nc'}: wall shear stress (second half) = {sigma:.4e}"
