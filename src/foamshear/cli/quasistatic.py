"""``foamshear run quasistatic``: athermal quasistatic shear of a packing (resumable)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Annotated, Any

import typer

from foamshear.cli._common import (
    BadInput,
    LogFile,
    Overwrite,
    Quiet,
    command,
    deferred,
    h,
    option_rules,
    read_config,
    rules_from_model,
    session,
)
from foamshear.cli.engine import (
    OutputRun,
    PackingFile,
    _checkpoint_count,
    _claim_run,
    _finished,
    _make,
    _nothing_to_do,
    _packing,
    _previous_kept,
    _settle_model,
)
from foamshear.model.params import QuasistaticParams

__all__ = ["run_quasistatic"]

QUASISTATIC_RULES = rules_from_model(QuasistaticParams, {"ftol": "[ε/σ]"})
_QS = QuasistaticParams.model_validate({})


def _summary(out: Path, ds: Any) -> dict[str, Any]:
    from foamshear.analysis.yielding import QuasistaticCurve

    summary: dict[str, Any] = {
        k: v for k, v in ds.attrs.items() if isinstance(v, int | float | str)
    }
    summary["plastic_events"] = int(ds.sizes["event"])
    try:
        summary.update(QuasistaticCurve().compute(ds).to_dict())
    except ValueError as exc:  # a run too short for a steady state
        summary["yield_stress"] = None
        summary["analysis_error"] = str(exc)
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, default=float))
    os.replace(tmp, out / "summary.json")
    return summary


@command
@option_rules(QUASISTATIC_RULES)
def run_quasistatic(
    ctx: typer.Context,
    output: OutputRun = Path("run"),
    packing: PackingFile = None,
    strain_step: Annotated[
        float, typer.Option(help=h("strain step δγ, 0 < δγ ≤ 0.1"))
    ] = _QS.strain_step,
    max_strain: Annotated[
        float, typer.Option(help=h("total strain γ_max, --strain-step ≤ γ_max ≤ 100"))
    ] = _QS.max_strain,
    ftol: Annotated[
        float, typer.Option(help=h("force tolerance of each minimum [ε/σ], 0 < ftol ≤ 1e-3"))
    ] = _QS.ftol,
    max_fire_steps: Annotated[
        int, typer.Option(help=h("FIRE step budget of one minimum, >= 1"))
    ] = _QS.max_fire_steps,
    count_t1: Annotated[
        bool, typer.Option("--count-t1/--no-count-t1", help=h("count T1 events at plastic events"))
    ] = _QS.count_t1,
    config: Annotated[
        Path | None,
        typer.Option("--config", "-c", help=h("TOML file with tables [packing] and [quasistatic]")),
    ] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Quasistatic shear: affine step, FIRE with the walls held; writes OUT/run.nc,
    OUT/summary.json (yield stress, the modulus of the initial slope, plastic events) and
    OUT/log.tsv (a row per minimum).

    Resumable: interrupted (Ctrl-C), the same command continues from OUT/checkpoint.npz.
    """
    from foamshear.engine.quasistatic import quasistatic_steps, simulate_quasistatic
    from foamshear.model.params import ParameterError

    s = session()
    tables = read_config(config)
    cfg = _settle_model(QuasistaticParams, QUASISTATIC_RULES, ctx, tables, "quasistatic", config)
    if cfg.max_strain < cfg.strain_step:  # not one whole step: nothing to measure
        raise BadInput(
            "--max-strain",
            f"{cfg.max_strain:g} is less than one strain step (--strain-step {cfg.strain_step:g})",
            f"--max-strain >= --strain-step ({cfg.strain_step:g})",
        )
    try:
        quasistatic_steps(cfg.strain_step, cfg.max_strain)
    except ParameterError as exc:
        raise BadInput("--strain-step", exc.problem, exc.allowed) from None
    pk, identity, pcfg = _packing(s, ctx, packing, tables, config)
    params = {"protocol": "quasistatic", **cfg.model_dump(), **identity}
    claim = _claim_run(output, params, overwrite)
    if claim.state == "same" and (summary := _finished(output)) is not None:
        _nothing_to_do(s, output, _quasistatic_line(output, summary))
        return
    with _previous_kept(s, output, claim):
        if pk is None:
            assert pcfg is not None
            pk = _make(s, pcfg)
        claim.write_record()
        s.start()
        ckpt = output / "checkpoint.npz"
        done = [0, 0]
        if step := _checkpoint_count(ckpt, "step"):
            n = quasistatic_steps(cfg.strain_step, cfg.max_strain)
            s.note(f"resuming from the checkpoint at step {step:,} of {n:,}")

        def where() -> str:
            return (
                f"interrupted at step {done[0]:,} of {done[1]:,}; checkpoint saved; "
                "run the same command again to resume"
            )

        s.where = where
        with s.step_progress(f"strain step={cfg.strain_step:g}") as update, deferred():

            def progress(k: int, n: int) -> None:
                done[:] = [k, n]
                update(k, n)

            run = simulate_quasistatic(
                pk, checkpoint=ckpt, progress=progress, log=output / "log.tsv", **cfg.model_dump()
            )
        run.save(output)
        summary = _summary(output, run.dataset)
        ckpt.unlink(missing_ok=True)
    s.result(_quasistatic_line(output, summary))


def _quasistatic_line(output: Path, summary: dict[str, Any]) -> str:
    """The result line of a quasistatic run from its ``summary.json``."""
    sy = summary.get("yield_stress")
    text = (
        f"yield stress = {sy:.4e} +- {summary['yield_stress_err']:.1e} ε/σ²"
        if isinstance(sy, float) and math.isfinite(sy)
        else "no steady state (run to a strain >= 0.5 for the yield stress)"
    )
    return (
        f"wrote {output / 'run.nc'}: {text}, {summary['plastic_events']} plastic events, "
        f"energy balance residual {summary['energy_balance_residual']:.1e} ε"
    )
