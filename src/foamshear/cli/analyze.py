"""``foamshear analyze RUN_DIR...``: phase, profiles, crossovers, moduli and flow curve of runs.

Each RUN_DIR holds ``run.nc`` (the Run dataset of ARCHITECTURE.md; a path to the file itself is
accepted too); every option can also come from the ``[analyze]`` table of ``--config FILE``.
Oscillatory runs give, per run, δ(y), Δ, the velocity profile and G', G''; over all oscillatory
runs, ω_nl and ω_d (`ProfileShape`) and ω_p, n (`PhaseCrossover`).  Steady runs
give the flow curve and γ̇_c (`FlowCurve`).  Quasistatic runs are refused (their results are in
their own summary.json), and so is an OUT that is, holds or lies inside a run folder.  Written
to OUT:

* ``summary.json``: every scalar result (and, for analyses that could not run, the reason);
* ``oscillatory.nc``: one row per oscillatory run (ω, Δ, δ(bottom bin), G', G'', ...);
* ``<run>_analysis.nc``: per-bin δ(y) and the normalised profile of each oscillatory run;
* ``flow_curve.nc`` and figures (PDF + PNG) unless ``--no-figures``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, cast

import typer

from foamshear.cli._common import (
    RECORD,
    BadInput,
    Bool,
    LogFile,
    Num,
    OneOf,
    Overwrite,
    Quiet,
    Rule,
    Session,
    claim_folder,
    command,
    config_option,
    file_digest,
    h,
    is_default,
    option_rules,
    read_config,
    session,
    settle,
)

if TYPE_CHECKING:  # imported where used: ``foamshear --help`` loads none of them
    import xarray as xr

    from foamshear.analysis import FlowCurve, PhaseCrossover, ProfileShape

__all__ = ["analyze"]


RULES: dict[str, Rule] = {
    "quantity": OneOf(("ux", "vx")),
    "normalize": OneOf(("drive", "top_bin", "none")),
    "tolerance": Num(gt=0, lt=1),
    "m": Num(),
    "fit_omega_min": Num(gt=0, unit="[1/τ]"),
    "fit_omega_max": Num(gt=0, unit="[1/τ]"),
    "form": OneOf(("smooth", "sharp")),
    "n_high": Num(ge=2, integer=True),
    "transient_strain": Num(ge=0),
    "transient_time": Num(ge=0, unit="[τ]"),
    "figures": Bool(),
}


#: The analysis's summary, written last: an output folder holding it holds a finished analysis.
SUMMARY = "summary.json"

#: The figures `analyze` may write (each as .pdf and .png).
FIGURES = ("velocity_profiles", "local_phase", "total_phase", "profile_shape", "moduli",
           "flow_curve")  # fmt: skip


def _load(path: Path) -> xr.Dataset:
    import xarray as xr

    file = path / "run.nc" if path.is_dir() else path
    if not file.is_file():
        raise BadInput("RUN_DIRS", f"{str(path)!r} has no run.nc", "run folders holding run.nc")
    try:
        with xr.open_dataset(file, engine="h5netcdf") as ds:
            return ds.load()
    except Exception as exc:  # any reader error: one line, no traceback
        raise BadInput(
            "RUN_DIRS",
            f"{str(file)!r} is not a readable run ({type(exc).__name__})",
            "run folders holding run.nc",
        ) from None


def _labels(paths: list[Path]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for p in paths:
        name = (p if p.is_dir() else p.parent).name or "run"
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name}_{seen[name]}")
    return out


def _protocol(ds: xr.Dataset) -> str:
    protocol = str(ds.attrs.get("protocol", ""))
    if protocol in ("oscillatory", "steady"):
        return protocol
    return "steady" if "shear_rate" in ds.attrs else "oscillatory"


def _folder(path: Path) -> Path:
    """The run folder of a RUN_DIRS entry (a folder, or the run file in it), resolved."""
    return (path if path.is_dir() else path.parent).resolve()


def _quasistatic(run_dirs: list[Path], datasets: list[xr.Dataset]) -> None:
    """Refuse a quasistatic run: it has no time series to analyse here."""
    for p, ds in zip(run_dirs, datasets, strict=True):
        if str(ds.attrs.get("protocol", "")) == "quasistatic":
            raise BadInput(
                "RUN_DIRS",
                f"{str(p)!r} is a quasistatic (AQS) run",
                "oscillatory or steady runs (a quasistatic run's yield stress and modulus are "
                "in its own summary.json)",
            )


def _apart(output: Path, run_dirs: list[Path]) -> None:
    """Refuse an output folder that is, holds or is inside a run folder: the analysis's
    summary.json and command.json would replace the run's own."""
    out = output.resolve()
    for p in run_dirs:
        run = _folder(p)
        if not p.exists() or (p.is_dir() and not (run / "run.nc").is_file()):
            continue  # not a run: reported as RUN_DIRS by `_load`
        if out == run:
            where = "is the run folder"
        elif out.is_relative_to(run):
            where = "is inside the run folder"
        elif run.is_relative_to(out):
            where = "holds the run folder"
        else:
            continue
        raise BadInput(
            "--output",
            f"{str(output)!r} {where} {str(p)!r}",
            "a folder apart from the run folders (not one of them, inside one or holding one)",
        )


def _identity(run_dirs: list[Path]) -> list[str]:
    """What the analysis is of: each input's run file, by content."""
    return [file_digest(p / "run.nc" if p.is_dir() else p) for p in run_dirs]


@command
@option_rules(RULES)
def analyze(
    ctx: typer.Context,
    run_dirs: Annotated[
        list[Path],
        typer.Argument(
            metavar="RUN_DIRS",
            help=h("oscillatory or steady run folders, each with run.nc"),
            show_default=False,
        ),
    ],
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help=h("output folder"),
            file_okay=False,
            show_default="<first run's parent>/analysis",
        ),
    ] = None,
    out: Annotated[Path | None, typer.Option("--out", hidden=True, file_okay=False)] = None,
    quantity: Annotated[
        str, typer.Option(help=h("fit the phase on 'ux' (displacement) or 'vx' (velocity)"))
    ] = "ux",
    normalize: Annotated[
        str, typer.Option(help=h("v_x(L_y) is 'drive' (Aω), 'top_bin' or 'none'"))
    ] = "drive",
    tolerance: Annotated[
        float,
        typer.Option(help=h("profile tolerance of ω_nl and ω_d, 0 < tolerance < 1")),
    ] = 0.05,
    tau: Annotated[float | None, typer.Option("--tau", hidden=True)] = None,
    m: Annotated[
        float | None,
        typer.Option(help=h("fix the high-frequency exponent of Δ(ω)"), show_default="fitted"),
    ] = None,
    fit_omega_min: Annotated[
        float | None,
        typer.Option(help=h("lowest ω in the Δ(ω) fit [1/τ]"), show_default="all"),
    ] = None,
    fit_omega_max: Annotated[
        float | None,
        typer.Option(help=h("highest ω in the Δ(ω) fit [1/τ]"), show_default="all"),
    ] = None,
    form: Annotated[
        str, typer.Option(help=h("broken power law of Δ(ω): 'smooth' or 'sharp'"))
    ] = "smooth",
    n_high: Annotated[
        int, typer.Option(help=h("high-rate points in the flow-curve power law, >= 2"))
    ] = 4,
    transient_strain: Annotated[
        float, typer.Option(help=h("steady runs: strain discarded, >= 0"))
    ] = 0.5,
    transient_time: Annotated[
        float, typer.Option(help=h("steady runs: time discarded [τ], >= 0"))
    ] = 150.0,
    figures: Annotated[
        bool, typer.Option("--figures/--no-figures", help=h("write the figures"))
    ] = True,
    config: Annotated[Path | None, config_option("[analyze]")] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Analyse oscillatory and steady runs: δ(y), Δ, profiles, ω_nl, ω_d, ω_p, n, G', G'', flow.

    Quasistatic runs are refused: their yield stress and modulus are in their own summary.json.
    The output folder lies apart from the run folders.
    """
    s = session()
    if tau is not None and is_default(ctx, "tolerance"):
        ctx.params["tolerance"] = tau
    v = settle(ctx, RULES, read_config(config), "analyze", config)
    seen: dict[Path, Path] = {}
    for p in run_dirs:
        key = (p / "run.nc" if p.is_dir() else p).resolve()
        if key in seen:
            raise BadInput(
                "RUN_DIRS",
                f"{str(p)!r} is given twice (as {str(seen[key])!r} too)",
                "distinct run folders, each once",
            )
        seen[key] = p
    if (output := out if out is not None else output) is None:
        output = _folder(run_dirs[0]).parent / "analysis"
    _apart(output, run_dirs)
    import numpy as np
    import xarray as xr

    from foamshear.analysis import (
        FlowCurve,
        LocalPhase,
        Moduli,
        PhaseCrossover,
        ProfileShape,
        TotalPhase,
        VelocityProfile,
    )
    from foamshear.analysis._base import json_value

    try:
        local = LocalPhase(quantity=cast(Literal["ux", "vx"], v["quantity"]))
        profile_cfg = VelocityProfile(
            normalize=cast(Literal["drive", "top_bin", "none"], v["normalize"])
        )
        shape = ProfileShape(tau=v["tolerance"])
        fit_range = None
        low, high = v["fit_omega_min"], v["fit_omega_max"]
        if low is not None and high is not None and not low < high:
            raise BadInput(
                "--fit-omega-max",
                f"{high:g} is not above --fit-omega-min {low:g}",
                "a number > --fit-omega-min [1/τ]",
            )
        if v["fit_omega_min"] is not None or v["fit_omega_max"] is not None:
            low = v["fit_omega_min"] if v["fit_omega_min"] is not None else 1e-300
            high = v["fit_omega_max"] if v["fit_omega_max"] is not None else math.inf
            fit_range = (low, high)
        crossover = PhaseCrossover(
            m=v["m"], form=cast(Literal["smooth", "sharp"], v["form"]), fit_range=fit_range
        )
        flow = FlowCurve(
            n_high=v["n_high"],
            transient_strain=v["transient_strain"],
            transient_time=v["transient_time"],
        )
    except ValueError as exc:
        raise BadInput("analyze", str(exc), "see --help") from None
    datasets = [_load(p) for p in run_dirs]
    _quasistatic(run_dirs, datasets)
    params = {"runs": _identity(run_dirs), **v}
    claim = claim_folder(output, "analyze", params, overwrite)
    if claim.state == "same" and (done := _finished(output)) is not None:
        s.start()
        s.note(
            f"{output} already holds this analysis of the same runs; nothing to do "
            "(--overwrite analyses them again)"
        )
        _report(s, done, [])
        return
    out_dir = output
    labels = _labels(run_dirs)
    summary: dict[str, Any] = {"runs": [], "inputs": [str(p) for p in run_dirs]}
    osc: list[dict[str, Any]] = []
    steady: list[xr.Dataset] = []
    for label, ds in zip(labels, datasets, strict=True):
        if _protocol(ds) == "steady":
            steady.append(ds)
            rate = json_value(ds.attrs.get("shear_rate"))
            summary["runs"].append({"run": label, "protocol": "steady", "shear_rate": rate})
            continue
        try:
            lp = LocalPhase(quantity=local.quantity).compute(ds)
            tp = TotalPhase().compute(lp)
        except ValueError as exc:
            raise BadInput(
                "RUN_DIRS", f"run {label}: {exc}", "oscillatory or steady runs"
            ) from None
        row: dict[str, Any] = {"run": label, "protocol": "oscillatory", **tp.to_dict()}
        vp: VelocityProfile | None = None
        try:  # a run may have no peak instant to measure (one cycle from rest)
            vp = VelocityProfile(normalize=profile_cfg.normalize).compute(ds)
        except ValueError as exc:
            row["profile_error"] = str(exc)
        spread = np.asarray(lp.delta_cycle_spread, dtype=float)
        # one measured cycle has no spread between cycles: null, not numpy's all-NaN warning
        finite = spread[np.isfinite(spread)]
        row["max_delta_cycle_spread"] = json_value(float(finite.max()) if finite.size else None)
        mo: Moduli | None = None
        try:
            mo = Moduli().compute(ds)
            row.update(
                G_storage=json_value(mo.G_storage[0]),
                G_loss=json_value(mo.G_loss[0]),
                harmonic_ratio_3=json_value(mo.harmonic_ratio[0, 0]),
                harmonic_ratio_5=json_value(mo.harmonic_ratio[0, 1]),
            )
        except ValueError as exc:
            row["moduli_error"] = str(exc)
        summary["runs"].append(row)
        osc.append({"label": label, "lp": lp, "tp": tp, "vp": vp, "mo": mo, "row": row})
    stale = _previous_analysis(out_dir) if claim.state == "overwrite" else []
    try:
        claim.write_record()
    except OSError as exc:
        raise BadInput(
            "--output",
            f"cannot create {str(out_dir)!r}: {exc.strerror or exc}",
            "a folder that can be written",
        ) from None
    s.start()
    for path in stale:  # --overwrite: the earlier analysis's files, none left beside the new
        path.unlink(missing_ok=True)
    s.note(f"analysing {len(osc)} oscillatory and {len(steady)} steady runs -> {out_dir}")
    for r in osc:
        if r["vp"] is None:
            s.note(f"{r['label']}: no velocity profile ({r['row']['profile_error']})")
        parts = [r["lp"].to_dataset()]
        if r["vp"] is not None:
            parts.append(r["vp"].to_dataset().drop_vars("y"))
        per_run = xr.merge(parts, compat="override")
        per_run.attrs = {
            "run": r["label"],
            "omega": r["lp"].omega,
            "Delta": r["tp"].Delta,
            "Delta_err": r["tp"].Delta_err,
        }
        per_run.to_netcdf(out_dir / f"{r['label']}_analysis.nc", engine="h5netcdf")
    written: list[Path] = [out_dir / f"{r['label']}_analysis.nc" for r in osc]
    if osc:
        osc.sort(key=lambda r: r["tp"].omega)
        omega = np.array([r["tp"].omega for r in osc])
        table = xr.Dataset(
            {
                "Delta": ("run", [r["tp"].Delta for r in osc], {"units": "rad"}),
                "Delta_err": ("run", [r["tp"].Delta_err for r in osc], {"units": "rad"}),
                "delta_bottom": ("run", [r["tp"].delta_bottom for r in osc], {"units": "rad"}),
                "G_storage": ("run", [r["mo"].G_storage[0] if r["mo"] else math.nan for r in osc]),
                "G_loss": ("run", [r["mo"].G_loss[0] if r["mo"] else math.nan for r in osc]),
            },
            coords={"omega": ("run", omega), "label": ("run", [r["label"] for r in osc])},
        )
        table.to_netcdf(out_dir / "oscillatory.nc", engine="h5netcdf")
        written.append(out_dir / "oscillatory.nc")
        profiles = [r["vp"] for r in osc if r["vp"] is not None]
        across = _across_frequencies(omega)  # why the ω scans cannot be made, if they cannot
        if across:
            summary["profile_shape"] = {"error": across}
            summary["phase_crossover"] = {"error": across}
        else:
            summary["profile_shape"] = (
                _attempt(lambda: shape.compute(profiles).to_dict())
                if len(profiles) == len(osc)
                else {"error": _without_profile(len(osc) - len(profiles), len(osc))}
            )
            summary["phase_crossover"] = _attempt(
                lambda: crossover.compute(
                    omega, table["Delta"].values, table["Delta_err"].values
                ).to_dict()
            )
    if steady:
        summary["flow_curve"] = _attempt(lambda: flow.compute(steady).to_dict())
        if flow.computed:
            fc_ds = xr.Dataset(
                {
                    "stress": ("run", flow.stress),
                    "stress_err": ("run", flow.stress_err),
                    "stationary": ("run", flow.stationary),
                    "usable": ("run", flow.usable),
                },
                coords={"shear_rate": ("run", flow.shear_rate)},
                attrs={
                    "gamma_dot_c": flow.gamma_dot_c,
                    "omega_c": flow.omega_c,
                    "power_law_alpha": flow.power_law_alpha,
                    "n_high": flow.n_high,
                },
            )
            fc_ds.to_netcdf(out_dir / "flow_curve.nc", engine="h5netcdf")
            written.append(out_dir / "flow_curve.nc")

    if v["figures"]:
        written += _figures(out_dir, osc, shape, crossover, flow)
    summary_path = out_dir / SUMMARY  # last: it marks the analysis finished
    tmp = summary_path.with_name(SUMMARY + ".tmp")
    tmp.write_text(json.dumps(summary, indent=2, default=json_value) + "\n")
    os.replace(tmp, summary_path)
    written.append(summary_path)
    _report(s, summary, written)


def _previous_analysis(output: Path) -> list[Path]:
    """The files of an earlier `analyze` in ``output`` (its record says so): the summary, the
    tables, the figures, and the per-run tables of the runs its summary lists."""
    try:
        record = json.loads((output / RECORD).read_text())
    except (OSError, ValueError):
        return []
    if not isinstance(record, dict) or record.get("command") != "analyze":
        return []
    runs = (_finished(output) or {}).get("runs", [])
    names = [f"{r['run']}_analysis.nc" for r in runs if isinstance(r, dict) and "run" in r]
    names += [SUMMARY, "oscillatory.nc", "flow_curve.nc"]
    names += [f"{stem}{ext}" for stem in FIGURES for ext in (".pdf", ".png")]
    return [output / n for n in names if (output / n).is_file()]


def _finished(output: Path) -> dict[str, Any] | None:
    """The summary of a finished analysis in ``output`` (None while it is not finished)."""
    try:
        summary: dict[str, Any] = json.loads((output / SUMMARY).read_text())
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary.get("runs"), list) else None


def _attempt(fn: Any) -> dict[str, Any]:
    """Run an analysis; on a ValueError return its reason instead of failing the whole command."""
    try:
        result: dict[str, Any] = fn()
        return result
    except ValueError as exc:
        return {"error": str(exc)}


def _figures(
    out_dir: Path,
    osc: list[dict[str, Any]],
    shape: ProfileShape,
    crossover: PhaseCrossover,
    flow: FlowCurve,
) -> list[Path]:
    from foamshear.plotting.analysis import (
        MARKERS,
        figure_style,
        new_figure,
        plot_local_phase,
        plot_moduli,
        plot_total_phase,
        plot_velocity_profile,
        save_figure,
    )

    paths: list[Path] = []
    many = len(osc) > 6
    width = 4.8 if many else 3.6

    def outside_legend(ax: Any) -> None:
        if many:
            ax.legend(
                loc="upper left",
                bbox_to_anchor=(1.02, 1.0),
                borderaxespad=0.0,
                fontsize=6,
                ncols=1 if len(osc) <= 16 else 2,
            )

    with figure_style():
        if osc:
            with_profile = [r for r in osc if r["vp"] is not None]
            if with_profile:
                fig, axes = new_figure(1, 1, width=width, height=3.4)
                for i, r in enumerate(with_profile):
                    vp = r["vp"]
                    plot_velocity_profile(
                        vp.y_over_Ly,
                        vp.profile,
                        vp.profile_err,
                        ax=axes[0, 0],
                        label=f"ω = {vp.omega:.3g}",
                        marker=MARKERS[i % len(MARKERS)],
                        line=True,
                    )
                outside_legend(axes[0, 0])
                paths += save_figure(fig, out_dir / "velocity_profiles")
            fig, axes = new_figure(1, 1, width=width, height=3.4)
            for r in osc:
                lp = r["lp"]
                plot_local_phase(
                    lp.y, lp.delta, lp.delta_err, ax=axes[0, 0], label=f"ω = {lp.omega:.3g}"
                )
            outside_legend(axes[0, 0])
            paths += save_figure(fig, out_dir / "local_phase")
            fig, axes = new_figure(1, 1, width=3.8, height=3.0)
            if crossover.computed:
                crossover.plot(ax=axes[0, 0])
            else:
                plot_total_phase(
                    [r["tp"].omega for r in osc],
                    [r["tp"].Delta for r in osc],
                    [r["tp"].Delta_err for r in osc],
                    ax=axes[0, 0],
                )
            paths += save_figure(fig, out_dir / "total_phase")
            if shape.computed:
                fig, axes = new_figure(1, 1, width=3.6, height=3.0)
                shape.plot(ax=axes[0, 0])
                paths += save_figure(fig, out_dir / "profile_shape")
            mos = [r["mo"] for r in osc if r["mo"] is not None]
            if mos:
                fig, axes = new_figure(1, 1, width=3.6, height=3.0)
                plot_moduli(
                    [mo.omega[0] for mo in mos],
                    [mo.G_storage[0] for mo in mos],
                    [mo.G_loss[0] for mo in mos],
                    [mo.G_storage_err[0] for mo in mos],
                    [mo.G_loss_err[0] for mo in mos],
                    ax=axes[0, 0],
                )
                paths += save_figure(fig, out_dir / "moduli")
        if flow.computed:
            fig, axes = new_figure(1, 1, width=3.8, height=3.0)
            flow.plot(ax=axes[0, 0])
            paths += save_figure(fig, out_dir / "flow_curve")
    return paths


def _across_frequencies(omega: Any) -> str | None:
    """Why the analyses across ω (the profile shape, the phase crossover) cannot be made from
    runs at the frequencies ``omega`` (array_like) [1/τ], or None."""
    if len(omega) < 2:
        return "they need oscillatory runs at two frequencies or more"
    seen: set[float] = set()
    for w in map(float, omega):
        if w in seen:
            return f"two runs at omega = {w:g}: give each frequency once"
        seen.add(w)
    return None


def _without_profile(k: int, n: int) -> str:
    if n == 1:
        return "the run has no velocity profile"
    return f"{k} of {n} runs {'has' if k == 1 else 'have'} no velocity profile"


def _number(x: Any) -> str:
    return f"{x:.4g}" if isinstance(x, float) else str(x)


def _estimate(part: dict[str, Any], name: str) -> str:
    """``name = value ± error`` of a phase-crossover result, or why it is not determined (the
    figure's rule, `~foamshear.analysis.crossovers.undetermined`)."""
    from foamshear.analysis.crossovers import undetermined

    value, err = part.get(name), part.get(f"{name}_err")
    if value is None:
        return f"{name} not determined (no value)"
    if not part.get("bracketed", True):
        return f"{name} not determined (fewer than two points on a side of it)"
    if err is None:
        return f"{name} = {_number(value)}"
    if undetermined(value, abs(err)):
        return f"{name} not determined ({_number(value)} ± {_number(err)})"
    return f"{name} = {_number(value)} ± {_number(err)}"


def _summary_items(key: str, part: dict[str, Any]) -> list[str]:
    """The result line's items of one analysis of the summary."""
    if key == "profile_shape":
        return [f"{n} = {_number(part[n])}" if part.get(f"{n}_status") == "ok"
                else f"{n} {part.get(f'{n}_status', 'not determined')}"
                for n in ("omega_nl", "omega_d")]  # fmt: skip
    if key == "phase_crossover":
        return [_estimate(part, "omega_p"), _estimate(part, "n"),
                f"n_dropped = {part.get('n_dropped')}"]  # fmt: skip
    return [f"{n} = {_number(part.get(n))}" for n in ("gamma_dot_c", "omega_c", "power_law_alpha")]


def _report(s: Session, summary: dict[str, Any], written: list[Path]) -> None:
    for row in summary["runs"]:
        if row["protocol"] == "oscillatory":
            s.result(
                f"{row['run']}: omega = {row['omega']:.4g}  Delta = {row['Delta']:.4g} "
                f"± {row['Delta_err']:.2g} rad  delta_bottom = {row['delta_bottom']:.4g}"
            )
    for key in ("profile_shape", "phase_crossover", "flow_curve"):
        if key in summary:
            part = summary[key]
            if "error" in part:
                s.result(f"{key}: not computed ({part['error']})")
            else:
                s.result(f"{key}: " + "  ".join(_summary_items(key, part)))
    for p in written:
        s.result(f"wrote {p}")
