"""``foamshear theory``: the Kelvin–Voigt figures and characteristic frequencies."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from foamshear.cli._common import (
    BadInput,
    Bool,
    LogFile,
    Num,
    Overwrite,
    Quiet,
    Rule,
    claim_folder,
    command,
    config_option,
    h,
    is_default,
    new_app,
    option_rules,
    read_config,
    session,
    settle,
)

__all__ = ["app"]

app = new_app(help="Kelvin–Voigt continuum theory: the paper's figures 2–5 and ω_p, ω_d, ω_nl, Δ.")

#: Generous bounds of the material: twelve decades either side of the simulation's units (or of
#: SI units), beyond which the characteristic frequencies leave the range the solver searches.
_LARGE = 1e12
RULES: dict[str, Rule] = {
    "G": Num(ge=0, le=_LARGE, unit="[ε/σ²]"),
    "eta": Num(ge=0, le=_LARGE, unit="[ετ/σ²]"),
    "rho": Num(ge=1 / _LARGE, le=_LARGE, unit="[m/σ²]"),
    "Ly": Num(ge=1 / _LARGE, le=_LARGE, unit="[σ]"),
    "tolerance": Num(gt=0, lt=1),
    "as_json": Bool(),
}


def _parse_omegas(values: list[str]) -> list[float]:
    out: list[float] = []
    rule = Num(gt=0, unit="[1/τ]")
    for v in values:
        for part in str(v).split(","):
            part = part.strip()
            if not part:
                raise BadInput("--omega", f"{str(v)!r} holds an empty value", rule.allowed())
            try:
                number = float(part)
            except ValueError:
                raise BadInput("--omega", f"{part!r} is not a number", rule.allowed()) from None
            out.append(rule.check("--omega", number))
    return out


def _evaluate(kv: Any, tau: float, omegas: list[float]) -> dict[str, Any]:
    """What ``theory eval`` prints of the material ``kv``: its frequencies, and Δ and the
    profile's deviation from the affine one at each of ``omegas``."""
    result: dict[str, Any] = {
        "G": kv.G,
        "eta": kv.eta,
        "rho": kv.rho,
        "Ly": kv.Ly,
        "beta": kv.beta,
        "omega_nl_solid": kv.omega_nl_solid,
        "omega_nl_liquid": kv.omega_nl_liquid,
        "omega_p": kv.omega_p,
        "tolerance": tau,
        "omega_nl": kv.omega_nl(tau=tau),
        "omega_d": kv.omega_d(tau=tau),
    }
    if omegas:
        import numpy as np

        w = np.asarray(omegas)
        delta = kv.total_phase(w)
        abs_dev, below = kv.profile_deviation(w)
        result["omega"] = [float(x) for x in w]
        result["Delta"] = [float(x) for x in delta]
        result["profile_max_abs_deviation"] = [float(x) for x in abs_dev]
        result["profile_max_below"] = [float(x) for x in below]
    return result


@app.command("figures")
@command
def figures(
    output: Annotated[
        Path,
        typer.Option("--output", "-o", help=h("folder of the PDF and PNG files"), file_okay=False),
    ] = Path("results/theory"),
    out: Annotated[Path | None, typer.Option("--out", hidden=True, file_okay=False)] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Regenerate figures 2–5 (KV profiles, Δ(ω), ω_p and ω_d against β) from computed data."""
    from foamshear.paper.theory_figures import make_theory_figures

    s = session()
    output = out if out is not None else output
    claim = claim_folder(output, "theory figures", {}, overwrite)
    try:
        claim.write_record()
    except OSError as exc:
        raise BadInput(
            "--output",
            f"cannot write to {str(output)!r}: {exc.strerror or exc}",
            "a folder that can be written",
        ) from None
    s.start()
    s.note(f"drawing figures 2-5 into {output}")
    for p in make_theory_figures(output):
        s.result(str(p))


@app.command("eval")
@command
@option_rules(RULES)
def evaluate(
    ctx: typer.Context,
    G: Annotated[
        float | None, typer.Option("--G", help=h("shear modulus G [ε/σ²], 0 to 1e12"))
    ] = None,
    eta: Annotated[
        float | None, typer.Option("--eta", help=h("viscosity η [ετ/σ²], 0 to 1e12"))
    ] = None,
    rho: Annotated[
        float, typer.Option("--rho", help=h("areal mass density ρ [m/σ²], 1e-12 to 1e12"))
    ] = 1.0,
    Ly: Annotated[float, typer.Option("--Ly", help=h("gap L_y [σ], 1e-12 to 1e12"))] = 1.0,
    omega: Annotated[
        list[str] | None,
        typer.Option("--omega", help=h("drive frequencies for Δ [1/τ]; repeat or comma-separate")),
    ] = None,
    tolerance: Annotated[
        float, typer.Option(help=h("profile tolerance of ω_nl and ω_d, 0 < tolerance < 1"))
    ] = 0.05,
    tau: Annotated[float | None, typer.Option("--tau", hidden=True)] = None,
    as_json: Annotated[bool, typer.Option("--json", help=h("print JSON instead of text"))] = False,
    config: Annotated[Path | None, config_option("[theory]")] = None,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Print β, ω^s_nl, ω^l_nl, ω_p (analytic), ω_nl, ω_d (numerical) and Δ(ω) of a KV material."""
    from foamshear.theory import KelvinVoigt

    s = session()
    if tau is not None and is_default(ctx, "tolerance"):
        ctx.params["tolerance"] = tau
    tables = read_config(config)
    theory_table = dict(tables.get("theory", {}))
    from_config = theory_table.pop("omega", [])  # the frequencies: a list, not a flag's value
    from_config = from_config if isinstance(from_config, list) else [from_config]
    v = settle(ctx, RULES, {**tables, "theory": theory_table}, "theory", config)
    for name in ("G", "eta"):
        if v[name] is None:
            raise BadInput(f"--{name}", "missing", RULES[name].allowed())
    omegas = _parse_omegas(omega or [str(w) for w in from_config])
    tau = v["tolerance"]
    try:
        kv = KelvinVoigt(G=v["G"], eta=v["eta"], rho=v["rho"], Ly=v["Ly"])
    except ValueError as exc:
        raise BadInput("--G, --eta", str(exc), "G >= 0 and eta >= 0, not both zero") from None
    try:
        result = _evaluate(kv, tau, omegas)
    except (ArithmeticError, ValueError) as exc:
        values = f"G={kv.G:g}, eta={kv.eta:g}, rho={kv.rho:g}, Ly={kv.Ly:g}"
        raise BadInput(
            "--G/--eta/--rho/--Ly",
            f"{values} give no finite result ({str(exc) or type(exc).__name__})",
            "a material whose frequencies ω_p, ω_nl and ω_d lie between 1e-12 and 1e12 [1/τ]",
        ) from None
    s.start()
    if v["as_json"]:
        clean = {
            k: (None if isinstance(x, float) and not math.isfinite(x) else x)
            for k, x in result.items()
        }
        s.result(json.dumps(clean, indent=2))
        return
    s.result(f"Kelvin–Voigt  G = {kv.G:g}  eta = {kv.eta:g}  rho = {kv.rho:g}  Ly = {kv.Ly:g}")
    s.result(f"  beta            = {kv.beta:.6g}")
    s.result(f"  omega_nl^s      = {kv.omega_nl_solid:.6g}   (sqrt(G/rho)/Ly)")
    s.result(f"  omega_nl^l      = {kv.omega_nl_liquid:.6g}   (eta/(rho Ly^2))")
    if math.isnan(kv.omega_p):  # eta = 0: a pure solid, Delta = 0 at every frequency
        s.result("  omega_p         = none   (a pure solid, eta = 0: Delta = 0, no crossover)")
    else:
        s.result(f"  omega_p         = {kv.omega_p:.6g}   (analytic, (omega_nl^s)^2/omega_nl^l)")
    s.result(f"  omega_nl(tolerance={tau:g}) = {result['omega_nl']:.6g}   (numerical)")
    s.result(f"  omega_d(tolerance={tau:g}) = {result['omega_d']:.6g}   (numerical)")
    if omegas:
        s.result("  omega            Delta (rad)      max|f - y/Ly|    max(y/Ly - f)")
        for w, d, a, b in zip(
            result["omega"],
            result["Delta"],
            result["profile_max_abs_deviation"],
            result["profile_max_below"],
            strict=True,
        ):
            s.result(f"  {w:<15.6g}  {d + 0.0:<15.6g}  {a:<15.6g}  {b:<15.6g}")  # no "-0"
