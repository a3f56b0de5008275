"""``foamshear sweep run SPEC.toml --store DIR`` and ``foamshear sweep status --store DIR``."""

from __future__ import annotations

import os
import time
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import typer

from foamshear.cli._common import (
    BadInput,
    LogFile,
    Num,
    OneOf,
    Quiet,
    Session,
    command,
    existing_file,
    file_output,
    h,
    new_app,
    session,
)

if TYPE_CHECKING:
    from foamshear.workflow.executor import ExecutorName as Executor
    from foamshear.workflow.store import Store
    from foamshear.workflow.tasks import StatePoint

__all__ = [
    "ExecutorOption",
    "SchedulerOption",
    "WorkersOption",
    "app",
    "check_execution",
    "check_scheduler",
    "interrupted_sweep",
    "store_for_writing",
]

#: Where the runs go: the options of ``sweep run`` and ``reproduce``.
SchedulerOption = Annotated[
    str | None, typer.Option(help=h("address of a running Dask scheduler, tcp://HOST:PORT"))
]
WorkersOption = Annotated[
    int | None,
    typer.Option(help=h("LocalCluster worker processes, >= 1"), show_default="one per core"),
]
ExecutorOption = Annotated[
    str, typer.Option(help=h("dask (a LocalCluster, or --scheduler) or local (this process)"))
]

app = new_app(help="Sweeps of state points into a store of hashed records (locally or on Dask).")

EXECUTORS = OneOf(("dask", "local"))
WORKERS = Num(ge=1, integer=True)


def check_execution(executor: str, workers: int | None, scheduler: str | None = None) -> Executor:
    """``--executor``, ``--workers`` and ``--scheduler``, checked before any work starts."""
    EXECUTORS.check("--executor", executor)
    WORKERS.check("--workers", workers)
    check_scheduler(scheduler)
    return cast("Executor", executor)


#: How long ``--scheduler`` may take to accept a connection [s].
SCHEDULER_TIMEOUT_S = 5.0


def check_scheduler(scheduler: str | None) -> None:
    """``--scheduler``: an address ``tcp://HOST:PORT`` that accepts a connection (tried before
    anything is written; the Dask client connects again when the work starts)."""
    import socket
    from urllib.parse import urlsplit

    if scheduler is None:
        return
    allowed = "the address tcp://HOST:PORT of a running Dask scheduler"
    try:
        parts = urlsplit(scheduler if "://" in scheduler else f"tcp://{scheduler}")
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if parts.scheme not in ("tcp", "tls") or not host or port is None:
        raise BadInput("--scheduler", f"{scheduler!r} is not an address tcp://HOST:PORT", allowed)
    try:
        socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT_S).close()
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise BadInput(
            "--scheduler", f"cannot connect to {scheduler!r} ({reason})", allowed
        ) from None


def store_for_writing(path: Path, parameter: str = "--store") -> Store:
    """The store at ``path``, created if new; a folder of other files is refused."""
    from foamshear.workflow.store import Store, StoreError

    try:
        return Store(path)
    except StoreError as exc:
        raise BadInput(
            parameter, str(exc).split(";")[0], "a new or empty folder, or a foamshear store"
        ) from None


def _complete(store: Store, points: list[StatePoint]) -> int:
    return sum(store.status(p.key) == "complete" for p in points)


def _checkpointed(store: Store, points: list[StatePoint]) -> int:
    """The points with a checkpoint in the store (`Store.checkpoint_path`): started, not
    finished; a run resumes from it."""
    return sum(store.checkpoint_path(p.key).is_file() for p in points)


def interrupted_sweep(s: Session, store_root: Path, points: list[StatePoint]) -> None:
    """Make the interrupt message of a sweep say how many runs are kept, and where."""

    def where() -> str:
        from foamshear.workflow.store import Store

        try:
            st = Store(store_root, create=False)
            k, held = _complete(st, points), _checkpointed(st, points)
        except Exception:
            k = held = 0
        runs = "run" if held == 1 else "runs"
        kept = f", and {held} started {runs} in {'its' if held == 1 else 'their'} checkpoint"
        kept = kept if held else ""
        return (
            f"interrupted at run {k} of {len(points)}; the complete runs are kept in "
            f"{store_root}{kept}; run the same command again to resume"
        )

    s.where = where


@app.command("run")
@command
def run(
    spec: Annotated[Path, typer.Argument(metavar="SPEC", help=h("sweep specification (TOML)"))],
    store: Annotated[
        Path, typer.Option("--store", "-s", help=h("store folder"), file_okay=False)
    ] = Path("store"),
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    executor: ExecutorOption = "dask",
    retry_failed: Annotated[
        bool, typer.Option("--retry-failed/--no-retry-failed", help=h("rerun failed points"))
    ] = True,
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help=h("NetCDF of the gathered results"),
            dir_okay=False,
            show_default="STORE/sweep.nc",
        ),
    ] = None,
    overwrite: Annotated[
        bool,
        typer.Option(
            "--overwrite",
            help=h(
                "replace the gathered table even if it is another sweep's or another "
                "specification's (the store's complete points are kept, not run again)"
            ),
        ),
    ] = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Run every point of SPEC not yet complete in the store; gather the results (NetCDF).

    Resumable: the store keeps every finished point, so the same command again (after Ctrl-C,
    or with more points in SPEC) runs only what is missing.
    """
    from foamshear.workflow.sweep import SweepError, expand, load_spec, run_sweep

    s = session()
    kind = check_execution(executor, workers, scheduler)
    existing_file("SPEC", spec, "a sweep specification (TOML)")
    try:
        sweep = load_spec(spec)
        points = expand(sweep)
    except (SweepError, ValueError) as exc:
        raise BadInput("SPEC", f"{str(spec)!r}: {exc}", "a sweep specification (TOML)") from None
    if output is not None:
        file_output(output, what="a NetCDF file name")
    table = output if output is not None else store / "sweep.nc"
    why = _not_own_table(table, store, sweep.name, spec) if table.exists() else None
    if why and not overwrite:
        raise BadInput(
            "--output",
            f"{str(table)!r} exists and {why}",
            "a new file, this sweep's own table, or --overwrite",
        )
    st = store_for_writing(store)
    s.start()
    interrupted_sweep(s, st.root, points)
    complete = _complete(st, points)
    counts = Counter(p.protocol for p in points)
    kinds = ", ".join(f"{n} {kind}" for kind, n in sorted(counts.items()))
    n_cores = len(os.sched_getaffinity(0))
    where = (
        f"on scheduler {scheduler}"
        if scheduler
        else "in this process"
        if executor == "local"
        else f"on a LocalCluster of {workers or n_cores} workers"
    )
    held = _checkpointed(st, points)
    resumes = f"; {held} of them resume{'s' if held == 1 else ''} from a checkpoint" if held else ""
    again = "resuming " if 0 < complete < len(points) or held else ""
    s.note(
        f"{again}sweep {sweep.name!r} ({spec.name}): {len(points)} point"
        f"{'' if len(points) == 1 else 's'} ({kinds}), {complete} complete in {store}; "
        f"running {len(points) - complete} {where}{resumes}"
    )
    t0 = time.perf_counter()
    with s.point_progress(sweep.name, len(points) - complete) as update:
        result = run_sweep(
            sweep,
            st,
            executor=kind,
            scheduler=scheduler,
            n_workers=workers,
            retry_failed=retry_failed,
            progress=update,
        )
    ds = result.dataset()
    ds.attrs["sweep"] = sweep.name
    ds.attrs["spec"] = str(spec.resolve())
    out = output or st.root / "sweep.nc"
    if why:
        s.note(f"replacing {str(out)!r}, which {why} (--overwrite)")
    tmp = out.with_name(out.name + ".tmp")
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, out)
    done = len(result.completed)
    before = sum(st.status(k) == "complete" for k in result.skipped)
    s.result(
        f"{done} computed, {before} already complete, {len(result.failed)} failed "
        f"in {time.perf_counter() - t0:.1f} s; results in {out}"
    )
    incomplete = [p for p in points if st.status(p.key) != "complete"]
    for p in incomplete:  # failed now, or before and not retried
        err = (st.error(p.key) or {}).get("error", st.status(p.key))
        s.error(f"not complete {p.key} {p.label()}: {err}")
    if incomplete:
        raise typer.Exit(1)


def _not_own_table(path: Path, store: Path, name: str, spec: Path) -> str | None:
    """Why the file at ``path`` is not this sweep's own gathered table (the table of the sweep
    ``name`` of the specification file ``spec``, gathered from ``store``), or None if it is.
    A table written before tables named their specification counts as the sweep's by its
    name."""
    try:
        import xarray as xr

        with xr.open_dataset(path, engine="h5netcdf") as ds:
            attrs = dict(ds.attrs)
            table = any(str(v).endswith("_status") for v in ds.data_vars)
    except Exception:
        return "is not a sweep table"
    if not table:
        return "is not a sweep table"
    if Path(str(attrs.get("store", ""))).resolve() != store.resolve():
        return f"is the table of another store ({attrs.get('store')!r})"
    if str(attrs.get("sweep", name)) != name:
        return f"is the table of another sweep ({attrs.get('sweep')!r})"
    if Path(str(attrs.get("spec", spec))).resolve() != spec.resolve():
        return f"is the table of another specification ({attrs.get('spec')!r})"
    return None


@app.command("status")
@command
def status(
    store: Annotated[
        Path, typer.Option("--store", "-s", help=h("store folder"), file_okay=False)
    ] = Path("store"),
    spec: Annotated[
        Path | None,
        typer.Argument(metavar="[SPEC]", help=h("sweep specification: count its points only")),
    ] = None,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Complete, failed, corrupt (and, with SPEC, missing) records; the errors of failed ones."""
    from foamshear.workflow.store import StoreError
    from foamshear.workflow.sweep import SweepError, load_spec, sweep_status

    s = session()
    try:
        sweep = load_spec(spec) if spec is not None else None
    except (SweepError, ValueError) as exc:
        raise BadInput("SPEC", str(exc), "a sweep specification (TOML)") from None
    try:  # with a SPEC, a store not made yet counts every point missing
        info: dict[str, Any] = sweep_status(store, sweep)
    except StoreError as exc:
        raise BadInput("--store", str(exc), "a foamshear store") from None
    except (SweepError, ValueError) as exc:
        raise BadInput("SPEC", str(exc), "a sweep specification (TOML)") from None
    s.start()
    c = info["counts"]
    line = f"{info['total']} points: {c['complete']} complete, {c['failed']} failed, "
    line += f"{c['corrupt']} corrupt"
    if spec is not None:
        line += f", {c['missing']} missing"
        if not store.exists():
            line += f" (no store {str(store)!r} yet: `sweep run` makes it)"
    p = info["packings"]
    s.result(f"{line}; packings: {p['complete']} complete, {p['failed']} failed")
    for f in info["failed"]:
        s.result(f"failed {f['key']} {f['label']}: {f['error']}")
    if c["failed"] or c["corrupt"]:
        raise typer.Exit(1)
