"""``foamshear experiment``: synthetic raft videos from runs, analysis of raft videos, figures.

Every command follows the conventions of `foamshear.cli._common`: every parameter and input file
is checked before anything is written (bad input: one line on stderr,
``error: <parameter>: <what is wrong>; allowed: <range>``, exit status 2), an output that is not
the command's own record is refused unless ``--overwrite``, ``--quiet`` and ``--log-file`` work
as everywhere, and Ctrl-C ends with one line and exit status 130 (``analyze`` keeps the frames
located so far: the same command, run again, resumes).  The options of ``synth``, ``analyze`` and
``calibrate`` can also come from the ``[experiment.synth]``, ``[experiment.analyze]`` and
``[experiment.calibrate]`` tables of ``--config FILE``.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from foamshear.cli._common import (
    BadInput,
    Bool,
    LogFile,
    Num,
    Overwrite,
    Quiet,
    Rule,
    Session,
    Text,
    claim_folder,
    command,
    config_option,
    existing_file,
    file_digest,
    file_output,
    h,
    new_app,
    option_rules,
    read_config,
    session,
    settle,
)

if TYPE_CHECKING:
    from foamshear.experiment.foreign import ForeignTracks
    from foamshear.experiment.video import FrameSelection

__all__ = ["app"]

app = new_app(
    help="Bubble-raft videos: render synthetic rafts from runs, analyse videos, draw figures.",
)

SYNTH_RULES: dict[str, Rule] = {
    "frames_per_period": Num(gt=0),
    "seconds_per_tau": Num(gt=0, unit="[s/τ]"),
    "omega_c_sim": Num(gt=0, unit="[1/τ]"),
    "omega_c_exp": Num(gt=0, unit="[1/s]"),
    "fps": Num(gt=0, unit="[1/s]"),
    "mm_per_px": Num(gt=0, unit="[mm]"),
    "sigma_mm": Num(gt=0, unit="[mm]"),
    "width": Num(ge=1, integer=True, unit="[px]"),  # and >= MIN_FRAME_PX, checked in `synth`
    "height": Num(ge=1, integer=True, unit="[px]"),
    "noise": Num(ge=0, le=1),
    "blur": Num(ge=0, unit="[px]"),
    "max_frames": Num(ge=1, integer=True),
    "seed": Num(ge=0, integer=True),
}
ANALYZE_RULES: dict[str, Rule] = {
    "from_meta": Bool(),
    "fps": Num(gt=0, unit="[1/s]"),
    "mm_per_px": Num(gt=0, unit="[mm]"),
    "amplitude": Num(gt=0, unit="[mm]"),
    "wall_bottom": Num(unit="[px]"),
    "wall_top": Num(unit="[px]"),
    "phase0": Num(unit="[rad]"),
    "paddle_region": Text(),
    "small_mm": Num(gt=0, unit="[mm]"),
    "large_mm": Num(gt=0, unit="[mm]"),
    "bins": Num(ge=2, integer=True),
    # the frame range is checked by FrameSelection, which knows what a frame index is
    "start": Num(integer=True),
    "stop": Num(integer=True),
    "step": Num(integer=True),
    "crop": Text(),
    "tracks_unit": Text(),
    "chunk_frames": Num(ge=1, integer=True),
    "track_paddle": Bool(),
}
CALIBRATE_RULES: dict[str, Rule] = {
    "omega_d": Num(gt=0, unit="[1/s]"),
    "omega_d_err": Num(ge=0, unit="[1/s]"),
    "omega_p": Num(gt=0, unit="[1/s]"),
    "omega_p_err": Num(ge=0, unit="[1/s]"),
    "shear_rate_c": Num(gt=0, unit="[1/s]"),
    "shear_rate_c_err": Num(ge=0, unit="[1/s]"),
    "n_sigma": Num(gt=0),
}
#: What ``analyze`` reads.
_TRACKS = "tracks table (trackpy CSV/Parquet, TrackMate CSV or XML)"
_ALLOWED_SOURCES = (
    "a video file (MP4, AVI, MOV, MKV, …), a folder of images, a multi-page TIFF, a GIF, or a "
    + _TRACKS
)
_TABLE_SUFFIXES = (".csv", ".parquet", ".pq", ".xml")
#: Parameter names of the library's `InputError` as the user writes them.
_FLAGS = {"frame_shape": "--height", "SOURCE": "SOURCES"}


def _bad(err: Exception, parameter: str = "input", allowed: str = "see --help") -> BadInput:
    """The `BadInput` of a library error: an `InputError` keeps its parameter and allowed range
    (named as the user writes it), any other `ValueError` is said under ``parameter``."""
    from foamshear.experiment._errors import InputError, first_line

    if isinstance(err, InputError):
        name = _FLAGS.get(err.parameter, err.parameter)
        if not name.startswith("-") and not name.isupper():
            name = "--" + name.replace("_", "-")
        return BadInput(name, " ".join(err.problem.split()), " ".join(err.allowed.split()))
    return BadInput(parameter, first_line(err), allowed)


def _readable_sources(tables: bool = True) -> str:
    """What the readers of `foamshear.experiment.io` and `~foamshear.experiment.video` open (and
    ``analyze``'s track tables)."""
    from foamshear.experiment.io import IMAGE_SUFFIXES
    from foamshear.experiment.video import VIDEO_SUFFIXES

    videos = ", ".join(s.lstrip(".") for s in VIDEO_SUFFIXES)
    text = (
        f"a video file FFmpeg can decode ({videos}), a folder of images "
        f"({', '.join(s.lstrip('.') for s in IMAGE_SUFFIXES)}), a multi-page TIFF or a GIF"
    )
    return text.replace(" or a GIF", ", a GIF or a " + _TRACKS) if tables else text


def _unreadable(err: Exception, source: Path, parameter: str, fallback: str) -> BadInput:
    """The `BadInput` of a source the readers refused: a file none of them can open is said in
    the user's words (not the decoder's), anything else as the library says it (``fallback``:
    the allowed range of an error that names none)."""
    from foamshear.experiment.video import is_video_path

    problem = getattr(err, "problem", str(err))
    name = repr(str(source))
    suffix = source.suffix.lower()
    if problem.startswith(f"cannot decode {name}"):  # the container opens, its frames do not
        what = f"cannot decode {name}: FFmpeg opens it but cannot decode its first frame (damaged?)"
    elif not any(problem.startswith(f"cannot read {k} {name}") for k in ("video", "TIFF")):
        return _bad(err, parameter, fallback)
    elif is_video_path(source):
        what = f"cannot read video {name}: it is not a video file FFmpeg can decode (damaged?)"
    elif suffix in (".tif", ".tiff", ".gif"):
        kind = "GIF" if suffix == ".gif" else "TIFF"
        what = f"cannot read video {name}: it is not a readable {kind} file"
    else:
        what = (
            f"cannot read video {name}: it is not a video or image sequence foamshear reads "
            f"({f'suffix {suffix}' if suffix else 'no suffix'})"
        )
    if parameter == "SOURCES":
        return BadInput(parameter, what, _readable_sources())
    return BadInput(parameter, what, _readable_sources(tables=False) + ", with its .meta.json")


def _sidecars(output: Path) -> list[Path]:
    """The video ``synth`` writes and the files beside it."""
    stem = output.with_suffix("") if output.suffix else output
    return [
        output,
        *(stem.with_name(stem.name + s) for s in (".meta.json", ".truth.csv", ".truth.nc")),
    ]


def _identity(path: Path) -> str:
    """A file's or folder's identity in a command's record (cheap for a long video: its size and
    the digest of its first MiB)."""
    if path.is_dir():
        names = sorted(p.name for p in path.iterdir())
        return f"{path.resolve()} (folder of {len(names)})"
    size = path.stat().st_size
    if size <= 64 << 20:
        return file_digest(path)
    with path.open("rb") as fh:
        head = hashlib.sha256(fh.read(1 << 20)).hexdigest()[:16]
    return f"{size} bytes, {head}"


@app.command()
@command
@option_rules(SYNTH_RULES)
def synth(
    ctx: typer.Context,
    run_dir: Annotated[
        Path, typer.Argument(metavar="RUN_DIR", help=h("a run folder holding run.nc (or the file)"))
    ],
    output: Annotated[
        Path,
        typer.Option(
            "-o",
            "--output",
            help=h(
                "video: .mp4/.m4v/.mov/.mkv (H.264), .avi (MJPEG), .tif/.tiff, .gif, or a folder "
                "of PNGs (no suffix)"
            ),
        ),
    ],
    frames_per_period: Annotated[
        float | None, typer.Option(help=h("time scale: this many frames per drive period"))
    ] = None,
    seconds_per_tau: Annotated[
        float | None, typer.Option(help=h("time scale: seconds per τ [s/τ]"))
    ] = None,
    omega_c_sim: Annotated[
        float | None, typer.Option(help=h("time scale by ω_c: the run's ω_c [1/τ]"))
    ] = None,
    omega_c_exp: Annotated[
        float, typer.Option(help=h("the raft's ω_c [1/s], with --omega-c-sim"))
    ] = 2 * math.pi * 0.065,
    fps: Annotated[float, typer.Option(help=h("frames per second [1/s]"))] = 60.0,
    mm_per_px: Annotated[float, typer.Option(help=h("scale [mm] per pixel"))] = 0.25,
    sigma_mm: Annotated[float, typer.Option(help=h("σ, the small-bubble diameter [mm]"))] = 2.5,
    width: Annotated[int, typer.Option(help=h("frame width [px], >= 16"))] = 210,
    height: Annotated[
        int | None,
        typer.Option(
            help=h(
                "frame height [px], >= 16; a smaller one than the whole cell must hold the gap "
                "with a row of wall bubbles on each side"
            ),
            show_default="the whole cell, the gap and both walls",
        ),
    ] = None,
    noise: Annotated[float, typer.Option(help=h("noise, in grey levels 0-1"))] = 0.04,
    blur: Annotated[float, typer.Option(help=h("Gaussian blur [px]"))] = 0.8,
    max_frames: Annotated[
        int | None, typer.Option(help=h("at most this many frames"), show_default="all")
    ] = None,
    seed: Annotated[int, typer.Option(help=h("seed of the noise"))] = 0,
    config: Annotated[Path | None, config_option("[experiment.synth]")] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Render a run recorded with positions as a raft video, with its ground truth beside it."""
    from dataclasses import replace

    from foamshear.experiment._netcdf import open_netcdf
    from foamshear.experiment.synth import (
        MIN_FRAME_PX,
        RenderSettings,
        Trajectory,
        frame_rows_needed,
        write_synthetic_video,
    )
    from foamshear.experiment.units import UnitSystem
    from foamshear.experiment.video import WRITE_SUFFIXES

    s = session()
    v = settle(ctx, SYNTH_RULES, read_config(config), "experiment.synth", config)
    for name in ("width", "height"):
        if v[name] is not None and v[name] < MIN_FRAME_PX:
            raise BadInput(
                f"--{name}",
                f"{v[name]} px is too small a frame",
                f"an integer >= {MIN_FRAME_PX} [px]",
            )
    path = run_dir / "run.nc" if run_dir.is_dir() else run_dir
    existing_file("RUN_DIR", path, "a run folder holding run.nc, recorded with positions")
    for p in _sidecars(output):
        if p.exists() and not overwrite and (p.is_file() or any(p.iterdir())):
            raise BadInput("--output", f"{str(p)!r} exists", "a new video name, or --overwrite")
    if output.suffix:  # a video file; a folder of PNGs is created with its parents
        written = (*WRITE_SUFFIXES, ".tif", ".tiff", ".gif")
        if output.suffix.lower() not in written:
            raise BadInput(
                "--output",
                f"{str(output)!r}: no video of suffix {output.suffix!r} is written",
                f"a name ending in {', '.join(written)}, or without suffix (a folder of PNGs)",
            )
        file_output(output, what="a video name")
    # the run, before any missing flag is asked for: a run without positions cannot be rendered
    recorded = "a run of 'foamshear run oscillatory --record-positions'"
    try:
        dataset = open_netcdf(path)
    except (ValueError, OSError) as err:
        raise _bad(err, "RUN_DIR", recorded) from None
    if "positions" not in dataset:
        what = f"{str(run_dir)!r} holds a run recorded without positions"
        raise BadInput("RUN_DIR", what, recorded)
    try:
        trajectory = Trajectory.from_run(dataset)
    except (ValueError, OSError) as err:
        raise _bad(err, "RUN_DIR", recorded) from None
    given = [v[k] is not None for k in ("frames_per_period", "seconds_per_tau", "omega_c_sim")]
    if sum(given) != 1:
        raise BadInput(
            "--frames-per-period",
            f"{sum(given)} time scales given",
            "exactly one of --frames-per-period, --seconds-per-tau, --omega-c-sim",
        )
    if v["frames_per_period"] is not None:
        spt = v["frames_per_period"] / v["fps"] / (2 * math.pi / trajectory.omega)
    elif v["seconds_per_tau"] is not None:
        spt = v["seconds_per_tau"]
    else:
        spt = UnitSystem.from_crossover(
            omega_c_sim=v["omega_c_sim"], omega_c_exp=v["omega_c_exp"], sigma_mm=v["sigma_mm"]
        ).tau_s
    try:
        settings = RenderSettings(
            frame_shape=None if v["height"] is None else (v["height"], v["width"]),
            fps=v["fps"],
            sigma_mm=v["sigma_mm"],
            mm_per_px=v["mm_per_px"],
            seconds_per_tau=spt,
            noise=v["noise"],
            blur_px=v["blur"],
            max_frames=v["max_frames"],
            seed=v["seed"],
        )
        if v["height"] is None and v["width"] != 210:
            rows = frame_rows_needed(trajectory, settings)[1]
            settings = replace(settings, frame_shape=(rows, v["width"]))
    except ValueError as err:
        raise _bad(err) from None
    s.start()
    try:
        with s.status(f"rendering {run_dir} -> {output}"):
            video = write_synthetic_video(trajectory, output, settings)
    except ValueError as err:  # a frame that cannot hold the cell, a codec this FFmpeg lacks
        raise _bad(err) from None
    rows, cols = video.frames.shape[1:]
    s.result(
        f"wrote {output} ({video.frames.shape[0]} frames, width × height = {cols} × {rows} px, "
        f"ω = {video.meta['omega']:.4g} s⁻¹) and its .meta.json, .truth.csv, .truth.nc"
    )


def _region(text: str | None, flag: str) -> tuple[int, int, int, int] | None:
    if text is None:
        return None
    parts = text.split(",")
    allowed = "ROW0,ROW1,COL0,COL1: four integers, half-open image rows and columns, px"
    if len(parts) != 4:
        raise BadInput(flag, f"{text!r} is not four numbers", allowed)
    try:
        r0, r1, c0, c1 = (int(p) for p in parts)
    except ValueError:
        raise BadInput(flag, f"{text!r} is not four integers", allowed) from None
    return r0, r1, c0, c1


def _frames_flags(start: int, stop: int | None, step: int, crop: str | None) -> FrameSelection:
    from foamshear.experiment.video import FrameSelection

    region = _region(crop, "--crop")
    try:
        return FrameSelection(start=start, stop=stop, step=step, crop=region)
    except ValueError as err:
        raise _bad(err, "--crop") from None


@contextmanager
def _progress_bar(label: str, enabled: bool) -> Iterator[Callable[[int, int | None], None] | None]:
    """A progress bar over located frames (frames/s), on stderr; None when disabled."""
    if not enabled:
        yield None
        return
    from rich.markup import escape
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    start = time.perf_counter()
    columns = (
        TextColumn(f"[bold]{escape(label)}"),
        BarColumn(),
        TextColumn("{task.fields[count]}"),
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=session().console, transient=False) as bar:
        task = bar.add_task(label, total=None, count="", rate="")
        first: list[int] = []

        def update(done: int, total: int | None) -> None:
            if not first:
                first.append(done)  # frames loaded from a checkpoint count no time
            elapsed = max(time.perf_counter() - start, 1e-9)
            count = f"{done:,}/{total:,} frames" if total else f"{done:,} frames"
            rate = f"{(done - first[0]) / elapsed:,.1f} frames/s"
            bar.update(task, completed=done, total=total, count=count, rate=rate)

        yield update


def _describe(source: Path, result: Any, n_frames: int | None) -> list[str]:
    """Lines that say which references the analysis used, so the user can check them."""
    from foamshear.analysis import wrap_phase

    a = result.dataset.attrs
    lines: list[str] = []
    if n_frames is not None:
        times = {"container": "times from the video file", "fps": "times from --fps"}
        rate = a["fps"]
        resumed = int(a.get("n_frames_resumed", 0))
        again = f"; {resumed} located before, loaded from the checkpoint" if resumed else ""
        lines.append(
            f"{source}: {n_frames} frames ({times.get(a.get('frame_times'), 'times')}, "
            f"{rate:.4g} frames/s{again})"
        )
    bottom, top = a["wall_rows"]
    if a.get("wall_rows_source") == "tracks" and result.walls is not None:
        held = result.walls.n_held
        lines.append(
            f"  wall rows (estimated from the tracks): y = 0 at row {bottom:.1f} px, "
            f"y = L_y at row {top:.1f} px ({held[0]} bubbles held by the stationary wall, "
            f"{held[1]} by the paddle); check them, or give --wall-bottom/--wall-top"
        )
    else:
        lines.append(f"  wall rows (given): y = 0 at row {bottom:.1f} px, y = L_y at {top:.1f} px")
    how = {
        "given": "given",
        "paddle_region": "tracked in --paddle-region",
        "tracks": "fitted to the bubbles moving with the paddle",
    }[a.get("phase0_source", "given")]
    phase0 = float(wrap_phase(a["phase0"]))  # shown in (−π, π], stored as found
    lines.append(f"  paddle phase φ0 = {phase0:.4f} ± {a.get('phase0_err', 0.0):.4f} rad ({how})")
    return lines


def _check_bubble_sizes(acq: Any, segmentation: Callable[[Any], Any]) -> None:
    """The bubbles' diameters in pixels (``--small-mm``, ``--large-mm`` over ``--mm-per-px``)
    checked before anything is written: the segmentation needs a small bubble of at least
    `MIN_SMALL_PX` pixels, no larger than a large one."""
    from foamshear.experiment.segment import MIN_SMALL_PX

    try:
        segmentation(acq)
    except ValueError:
        small, large, scale = acq.small_diameter_mm, acq.large_diameter_mm, acq.mm_per_px
        if small > large:
            raise BadInput(
                "--small-mm", f"{small:g} is above --large-mm {large:g}", f"<= {large:g} [mm]"
            ) from None
        raise BadInput(
            "--mm-per-px",
            f"{scale:g} makes a small bubble ({small:g} mm) {small / scale:.3g} px across",
            f"a number > 0 and <= {small / MIN_SMALL_PX:.4g} [mm] (a small bubble at least "
            f"{MIN_SMALL_PX:g} px across)",
        ) from None


def _analyses(
    s: Session,
    plans: list[Any],
    tables: dict[int, Any],
    selection: Any,
    ckpt: Path,
    v: dict[str, Any],
    show: bool,
) -> list[tuple[Path, Any, int | None]]:
    """The analysis of each source of ``plans``: (source, result, frames analysed or None)."""
    from foamshear.experiment.pipeline import analyze_tracks, analyze_video

    s.start()
    s.where = lambda: (
        f"interrupted: the frames located so far are kept in {ckpt}; run the same command "
        "again to resume"
    )
    results = []
    for k, (source, acq, drive) in enumerate(plans):
        try:
            if k in tables:
                foreign = tables[k]
                times = None if acq.fps is not None else foreign.frame_times
                with s.status(f"analysing {source} ({k + 1} of {len(plans)})"):
                    result = analyze_tracks(
                        foreign.table, acq, drive, n_bins=v["bins"], frame_times=times
                    )
                result.dataset.attrs["source"] = str(source)
                n_frames = None
            else:
                with _progress_bar(source.name, show) as update:
                    result = analyze_video(
                        source,
                        acq,
                        drive,
                        n_bins=v["bins"],
                        frames=selection,
                        checkpoint=ckpt,
                        chunk_frames=v["chunk_frames"],
                        progress=update,
                    )
                n_frames = int(result.dataset.attrs["n_frames"])
        except ValueError as err:  # what only the whole video shows (no track, no wall)
            raise _bad(err, "SOURCES", _ALLOWED_SOURCES) from None
        results.append((source, result, n_frames))
    return results


@app.command()
@command
@option_rules(ANALYZE_RULES)
def analyze(
    ctx: typer.Context,
    sources: Annotated[
        list[Path],
        typer.Argument(
            metavar="SOURCES",
            help=h(
                "videos (MP4, AVI, MOV, MKV, …; image folder, TIFF, GIF) or track tables "
                "(trackpy CSV/Parquet, TrackMate CSV or XML)"
            ),
        ),
    ],
    output: Annotated[
        Path, typer.Option("-o", "--output", help=h("output folder"), file_okay=False)
    ],
    from_meta: Annotated[
        bool, typer.Option(help=h("take acquisition and drive from each <stem>.meta.json"))
    ] = False,
    fps: Annotated[
        float | None,
        typer.Option(
            help=h(
                "frame rate [1/s]: frame k at k/fps, overriding a video's own frame times "
                "(a table without times needs it)"
            ),
            show_default="the container's times",
        ),
    ] = None,
    mm_per_px: Annotated[float | None, typer.Option(help=h("scale [mm] per pixel"))] = None,
    omega: Annotated[
        list[float] | None, typer.Option(help=h("drive ω [1/s]: once, or once per source"))
    ] = None,
    amplitude: Annotated[float | None, typer.Option(help=h("drive amplitude A [mm]"))] = None,
    wall_bottom: Annotated[
        float | None,
        typer.Option(
            help=h("image row of y = 0, the stationary wall side [px]"),
            show_default="estimated from the tracks, printed",
        ),
    ] = None,
    wall_top: Annotated[
        float | None,
        typer.Option(
            help=h("image row of y = L_y, the paddle side [px]"),
            show_default="estimated from the tracks, printed",
        ),
    ] = None,
    phase0: Annotated[
        float | None,
        typer.Option(
            help=h(
                "paddle phase [rad]: x_b = A sin(ω t_k + phase0), t_k from the first analysed frame"
            ),
            show_default="tracked in --paddle-region, else fitted to the paddle's bubbles; printed",
        ),
    ] = None,
    paddle_region: Annotated[
        str | None,
        typer.Option(help=h("ROW0,ROW1,COL0,COL1 of a region moving with the paddle [px]")),
    ] = None,
    small_mm: Annotated[float, typer.Option(help=h("small-bubble diameter [mm]"))] = 2.5,
    large_mm: Annotated[float, typer.Option(help=h("large-bubble diameter [mm]"))] = 5.3,
    bins: Annotated[int, typer.Option(help=h("bins across the gap, >= 2"))] = 20,
    start: Annotated[int, typer.Option(help=h("first frame analysed (index in the file)"))] = 0,
    stop: Annotated[
        int | None,
        typer.Option(help=h("frame index after the last analysed"), show_default="the end"),
    ] = None,
    step: Annotated[int, typer.Option(help=h("analyse every step-th frame from --start"))] = 1,
    crop: Annotated[
        str | None,
        typer.Option(
            help=h(
                "ROW0,ROW1,COL0,COL1: look for bubbles only there (positions, wall rows and "
                "--paddle-region stay in whole-frame px)"
            )
        ),
    ] = None,
    tracks_unit: Annotated[
        str | None,
        typer.Option(help=h("unit of x, y in a trackpy table or a TrackMate CSV without units")),
    ] = None,
    checkpoint: Annotated[
        Path | None,
        typer.Option(
            help=h(
                "folder of the located features, kept chunk by chunk so that an interrupted "
                "analysis resumes"
            ),
            show_default="OUTPUT/.checkpoints",
            file_okay=False,
        ),
    ] = None,
    chunk_frames: Annotated[int, typer.Option(help=h("frames per checkpoint chunk"))] = 500,
    progress: Annotated[
        bool | None,
        typer.Option(
            "--progress/--no-progress",
            help=h("progress bar with frames/s on stderr"),
            show_default="when stderr is a terminal, not with --quiet",
        ),
    ] = None,
    track_paddle: Annotated[
        bool, typer.Option(help=h("with --from-meta: track the paddle instead of its phase0"))
    ] = False,
    config: Annotated[Path | None, config_option("[experiment.analyze]")] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Analyse raft videos or track tables: profiles, phases, Δ; with several ω also ω_d, ω_p.

    The sources are checked first (they exist, can be read and decoded, show bubbles); the wall
    rows and the paddle's phase are found in the video when not given, and printed.
    """
    from foamshear.experiment._atomic import staged_directory
    from foamshear.experiment.foreign import read_any_tracks
    from foamshear.experiment.pipeline import (
        acquisition_from_meta,
        default_segmentation,
        read_meta,
    )
    from foamshear.experiment.profiles import Acquisition, Drive
    from foamshear.experiment.series import analyze_series
    from foamshear.experiment.stream import check_bubbles, check_source
    from foamshear.experiment.video import is_video_path

    s = session()
    v = settle(ctx, ANALYZE_RULES, read_config(config), "experiment.analyze", config)
    omega_rule = Num(gt=0, unit="[1/s]")
    for w in omega or []:
        omega_rule.check("--omega", w)
    show = (sys.stderr.isatty() if progress is None else progress) and not quiet
    ckpt = checkpoint if checkpoint is not None else output / ".checkpoints"
    # 1. the sources themselves, before any missing flag is asked for
    stems = [source.stem for source in sources]
    for stem in stems:
        if stems.count(stem) > 1:
            raise BadInput(
                "SOURCES",
                f"two sources are named {stem!r} (their results would share "
                f"{str(output / stem)!r})",
                "sources with distinct names",
            )
    tables: dict[int, ForeignTracks] = {}
    for k, source in enumerate(sources):
        if not source.exists():
            raise BadInput("SOURCES", f"{str(source)!r} does not exist", _ALLOWED_SOURCES)
        try:
            if source.suffix.lower() in _TABLE_SUFFIXES and not is_video_path(source):
                tables[k] = read_any_tracks(
                    source, mm_per_px=v["mm_per_px"], length_unit=v["tracks_unit"]
                )
            else:
                try:
                    check_source(source)
                except (ValueError, OSError) as err:
                    raise _unreadable(err, source, "SOURCES", _ALLOWED_SOURCES) from None
        except (ValueError, OSError) as err:
            raise _bad(err, "SOURCES", _ALLOWED_SOURCES) from None
    # 2. the flags
    selection = _frames_flags(v["start"], v["stop"], v["step"], v["crop"])
    if (v["wall_bottom"] is None) != (v["wall_top"] is None):
        given, other = ("--wall-bottom", "--wall-top")[:: 1 if v["wall_top"] is None else -1]
        raise BadInput(
            other, f"missing while {given} is given", "both wall rows, or neither (estimated)"
        )
    region = _region(v["paddle_region"], "--paddle-region")
    plans = []
    for k, source in enumerate(sources):
        try:
            if v["from_meta"]:
                bare = source.with_suffix("") if source.suffix else source
                meta = read_meta(bare.with_name(bare.name + ".meta.json"))
                acq, drive = acquisition_from_meta(meta, use_phase0=not v["track_paddle"])
            else:
                scale = v["mm_per_px"]
                table = tables.get(k)
                if scale is None and table is not None:
                    scale = table.mm_per_px
                for name, value, allowed in (
                    ("--mm-per-px", scale, "the scale in mm per pixel"),
                    ("--omega", omega, "the drive's angular frequency, s⁻¹"),
                    ("--amplitude", v["amplitude"], "the drive's amplitude, mm"),
                ):
                    if value is None:
                        raise BadInput(name, "missing", f"{allowed}, or --from-meta")
                assert omega is not None and scale is not None
                if len(omega) not in (1, len(sources)):
                    raise BadInput(
                        "--omega",
                        f"given {len(omega)} times for {len(sources)} sources",
                        "once, or once per source",
                    )
                walls = (
                    None
                    if v["wall_bottom"] is None
                    else (float(v["wall_bottom"]), float(v["wall_top"]))
                )
                acq = Acquisition(
                    fps=v["fps"],
                    mm_per_px=float(scale),
                    wall_rows=walls,
                    small_diameter_mm=v["small_mm"],
                    large_diameter_mm=v["large_mm"],
                )
                drive = Drive(
                    omega=omega[k if len(omega) > 1 else 0],
                    amplitude_mm=v["amplitude"],
                    phase0=v["phase0"],
                    paddle_region=region,
                )
        except (ValueError, OSError) as err:
            raise _bad(err, "--from-meta" if v["from_meta"] else "SOURCES", "see --help") from None
        if k not in tables:
            _check_bubble_sizes(acq, default_segmentation)
        plans.append((source, acq, drive))
    omegas = [drive.omega for _, _, drive in plans]
    if len(plans) >= 2 and len(set(omegas)) < len(omegas):
        raise BadInput(
            "--omega",
            "the sources of a series share a frequency "
            f"({', '.join(f'{w:g}' for w in omegas)} s⁻¹)",
            "one distinct ω per source, or analyse them one at a time",
        )
    # 3. the output: new, empty, or this command's own record of the same parameters
    identity = {
        **{k: x for k, x in v.items() if k != "chunk_frames"},
        "omega": omega,
        "sources": [_identity(p) for p in sources],
    }
    claim = claim_folder(output, "experiment analyze", identity, overwrite)
    # 4. bubbles in the first analysed frame of every video
    for k, (source, acq, _) in enumerate(plans):
        if k not in tables:
            try:
                check_bubbles(source, default_segmentation(acq), selection=selection)
            except ValueError as err:
                raise _bad(err, "SOURCES", _ALLOWED_SOURCES) from None
    # 5. the analyses; nothing but the record and the checkpoints is written until all succeed;
    # an input refused on what only the whole video shows leaves a new folder as it was
    claim.write_record()
    with claim.withdrawn_if_refused(*([ckpt] if checkpoint is None else [])):
        results = _analyses(s, plans, tables, selection, ckpt, v, show)
    for source, result, n_frames in results:
        result.save(output / source.stem)
        if not quiet:  # the references the analysis used, for the user to check
            for line in _describe(source, result, n_frames):
                s.result(line)
        r = result.summary()
        s.result(
            f"{source}: ω = {r['omega']:.4g} s⁻¹, Δ = {r['total_phase']:.3f} ± "
            f"{r['total_phase_fit_err']:.3f} rad (fit error), {r['n_tracks']} tracks → "
            f"{output / source.stem}"
        )
    if len(results) >= 2:
        try:
            series = analyze_series([r for _, r, _ in results])
        except ValueError as err:
            raise _bad(err, "SOURCES", "videos at different ω") from None
        summary = {
            k: (x if isinstance(x, str) or math.isfinite(x) else None)
            for k, x in series.summary().items()
        }
        with staged_directory(output) as stage:
            series.table.to_csv(stage / "delta_omega.csv", index=False)
            (stage / "series.json").write_text(json.dumps(summary, indent=2))
        s.result(f"ω_d = {summary['omega_d']}, ω_p = {summary['omega_p']} (s⁻¹)")


#: What `check` reads of an analysis' summary.json and of a .truth.nc.
_DELTA_KEYS = ("total_phase", "total_phase_fit_err")
_ANALYSIS_ALLOWED = "a folder experiment analyze wrote"


def _recorded_command(folder: Path) -> str | None:
    """The command whose record (``command.json``) ``folder`` holds; None without a readable one."""
    from foamshear.cli._common import RECORD

    try:
        name = json.loads((folder / RECORD).read_text())["command"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return name if isinstance(name, str) else None


def _read_summary(path: Path) -> dict[str, Any] | None:
    """The JSON object in ``path``; None if it is not readable as one."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _is_analysis(summary: dict[str, Any] | None) -> bool:
    """Whether a summary.json is one `experiment analyze` wrote (Δ and its fit error)."""
    if summary is None:
        return False
    try:
        return all(isinstance(float(summary[k]), float) for k in _DELTA_KEYS)
    except (KeyError, TypeError, ValueError):
        return False


def _not_an_analysis(folder: Path, summary: dict[str, Any] | None) -> BadInput:
    """The refusal of a folder holding output other than `experiment analyze`'s: the command that
    wrote it where its record (or its parent's) says, else what is wrong with its summary.json."""
    for where in (folder, folder.parent):
        other = _recorded_command(where)
        if other is not None and other != "experiment analyze":
            return BadInput(
                "ANALYSIS",
                f"{str(folder)!r} holds the output of 'foamshear {other}', not of "
                "'foamshear experiment analyze'",
                _ANALYSIS_ALLOWED,
            )
    path = str(folder / "summary.json")
    if summary is None:
        return BadInput("ANALYSIS", f"{path!r} is not a JSON object", _ANALYSIS_ALLOWED)
    if "protocol" in summary:  # a run's summary, its folder's record gone
        what = f"{path!r} is the summary of a '{summary['protocol']}' run, not of an analysis"
        return BadInput("ANALYSIS", what, _ANALYSIS_ALLOWED)
    missing = [k for k in _DELTA_KEYS if k not in summary]
    why = f"no {', '.join(missing)}" if missing else "Δ is not a number"
    what = f"{path!r} is not the summary of 'foamshear experiment analyze' ({why})"
    return BadInput("ANALYSIS", what, _ANALYSIS_ALLOWED)


def _analysis_summary(analysis: Path) -> tuple[Path, dict[str, Any], Path | None]:
    """The analysis folder ``ANALYSIS`` names, its summary and, when the analysis is the one
    subfolder of ``analysis`` (``experiment analyze`` writes ``OUTPUT/<stem>/``), ``analysis``."""
    if not analysis.exists():
        raise BadInput("ANALYSIS", f"{str(analysis)!r} does not exist", _ANALYSIS_ALLOWED)
    if analysis.is_file() and analysis.name == "summary.json":
        analysis = analysis.parent
    elif not analysis.is_dir():
        raise BadInput("ANALYSIS", f"{str(analysis)!r} is a file", _ANALYSIS_ALLOWED)
    if (analysis / "summary.json").is_file():
        summary = _read_summary(analysis / "summary.json")
        if _recorded_command(analysis) not in (None, "experiment analyze") or not _is_analysis(
            summary
        ):
            raise _not_an_analysis(analysis, summary)
        assert summary is not None
        return analysis, summary, None
    found = {}
    for sub in sorted(p for p in analysis.iterdir() if p.is_dir() and not p.name.startswith(".")):
        summary = _read_summary(sub / "summary.json")
        if _recorded_command(sub) is None and _is_analysis(summary):
            assert summary is not None
            found[sub] = summary
    if len(found) == 1:
        ((sub, summary),) = found.items()
        return sub, summary, analysis
    if found:
        raise BadInput(
            "ANALYSIS",
            f"{str(analysis)!r} holds {len(found)} analyses",
            "one of " + ", ".join(str(p) for p in found),
        )
    other = _recorded_command(analysis)
    if other is not None and other != "experiment analyze":
        raise _not_an_analysis(analysis, None)
    raise BadInput("ANALYSIS", f"{str(analysis)!r} holds no summary.json", _ANALYSIS_ALLOWED)


@app.command()
@command
def check(
    analysis: Annotated[
        Path,
        typer.Argument(
            metavar="ANALYSIS",
            help=h(
                "an analysis folder (summary.json) as analyze writes it, or analyze's output "
                "folder when it holds one analysis"
            ),
        ),
    ],
    truth: Annotated[
        Path,
        typer.Option(
            help=h(
                "the video's ground truth, <stem>.truth.nc as synth writes it: the run's "
                "kinematics binned as the analysis bins the video"
            ),
            dir_okay=False,
        ),
    ],
    n_sigma: Annotated[
        float, typer.Option(help=h("fail when |Δ_video − Δ_run| exceeds this many errors, > 0"))
    ] = 2.0,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Compare the Δ measured on a synthetic video with the run's own Δ; exit 1 if they differ.

    The error of each Δ is its fit error (``total_phase_fit_err``); they are combined in
    quadrature.
    """
    from foamshear.experiment._netcdf import open_netcdf

    s = session()
    n_sigma = Num(gt=0).check("--n-sigma", n_sigma)
    folder, summary, found_in = _analysis_summary(analysis)
    d_video, e_video = float(summary["total_phase"]), float(summary["total_phase_fit_err"])
    allowed = "the <stem>.truth.nc synth wrote"
    existing_file("--truth", truth, allowed)
    try:
        attrs = open_netcdf(truth).attrs
    except (ValueError, OSError):
        raise BadInput("--truth", f"{str(truth)!r} is not a NetCDF file", allowed) from None
    try:
        d_run, e_run = float(attrs["total_phase"]), float(attrs["total_phase_fit_err"])
    except (KeyError, TypeError, ValueError):
        missing = next((k for k in _DELTA_KEYS if k not in attrs), "a number")
        raise BadInput(
            "--truth", f"{str(truth)!r} is no ground truth synth wrote (no {missing})", allowed
        ) from None
    s.start()
    sigma = math.hypot(e_video, e_run)
    diff = d_video - d_run
    used = "" if found_in is None else f"{folder} (the one analysis in {found_in}): "
    line = (
        f"{used}Δ video = {d_video:.4f} ± {e_video:.4f} rad, "
        f"Δ run = {d_run:.4f} ± {e_run:.4f} rad: "
        f"they differ by {diff:+.4f} rad = {abs(diff) / sigma if sigma > 0 else math.inf:.1f} "
        f"combined errors"
    )
    if abs(diff) > n_sigma * sigma:
        s.error(f"FAILED: {line} (more than {n_sigma:g})")
        raise typer.Exit(code=1)
    s.result(f"ok: {line} (within {n_sigma:g})")


@app.command()
@command
def figures(
    output_arg: Annotated[
        Path | None,
        typer.Argument(
            metavar="[OUTPUT]", help=h("output folder (or give -o)"), show_default=False
        ),
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", help=h("output folder"), file_okay=False),
    ] = None,
    video: Annotated[
        list[Path] | None,
        typer.Option(help=h("a video with its .meta.json (repeat)"), show_default="synthetic"),
    ] = None,
    flow_curve: Annotated[
        Path | None,
        typer.Option(
            help=h("CSV of shear_rate [1/s], stress [, stress_err]"),
            show_default="synthetic",
            dir_okay=False,
        ),
    ] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """Figures 8, 9 and 10 of the paper from analysed raft videos."""
    import pandas as pd

    from foamshear.experiment.stream import check_source
    from foamshear.paper.raft_figures import make_experiment_figures

    s = session()
    folder = output if output is not None else output_arg
    if folder is None:
        raise BadInput("--output", "missing", "an output folder")
    if output is not None and output_arg is not None and output != output_arg:
        raise BadInput(
            "--output", f"two output folders ({output_arg}, {output})", "one output folder"
        )
    if video is not None and len(video) == 1:
        raise BadInput(
            "--video",
            f"one video given ({str(video[0])!r}); a series needs at least 2",
            "--video at least twice, at distinct ω, or none (synthetic videos)",
        )
    for p in video or []:
        if not p.exists():
            raise BadInput("--video", f"{str(p)!r} does not exist", "a video with its .meta.json")
        try:
            check_source(p, parameter="--video")
        except ValueError as err:
            raise _unreadable(err, p, "--video", "a video with its .meta.json") from None
        bare = p.with_suffix("") if p.suffix else p
        meta = bare.with_name(bare.name + ".meta.json")
        if not meta.is_file():
            raise BadInput(
                "--video", f"{str(p)!r} has no {meta.name} beside it", "a video with its .meta.json"
            )
    if flow_curve is not None:
        allowed = "a CSV of shear_rate, stress [, stress_err]"
        existing_file("--flow-curve", flow_curve, allowed)
        try:
            columns = set(pd.read_csv(flow_curve, nrows=1).columns)
        except Exception as err:
            raise BadInput(
                "--flow-curve",
                f"cannot read {str(flow_curve)!r} ({type(err).__name__})",
                allowed,
            ) from None
        if not {"shear_rate", "stress"} <= columns:
            raise BadInput(
                "--flow-curve", f"{str(flow_curve)!r} has no shear_rate and stress columns", allowed
            )
    identity = {
        "videos": [_identity(p) for p in video or []],
        "flow_curve": file_digest(flow_curve) if flow_curve is not None else None,
    }
    claim = claim_folder(folder, "experiment figures", identity, overwrite)
    claim.write_record()
    s.start()
    s.note(
        "drawing figures 8-10"
        + ("" if video else " (rendering and analysing synthetic raft videos first: minutes)")
    )
    try:
        with s.status("drawing figures 8-10"):
            result = make_experiment_figures(folder, videos=video, flow_curve=flow_curve)
    except ValueError as err:
        raise _bad(err, "--video", "videos with their .meta.json at distinct ω") from None
    for name in sorted(result.paths):
        s.result(f"wrote {result.paths[name]}")


@app.command()
@command
@option_rules(CALIBRATE_RULES)
def calibrate(
    ctx: typer.Context,
    sweep: Annotated[
        Path,
        typer.Argument(
            metavar="SWEEP", help=h("CSV of the sweep (phi, damping = b*, ratios, errors)")
        ),
    ],
    output: Annotated[
        Path, typer.Option("-o", "--output", help=h("output folder"), file_okay=False)
    ],
    omega_d: Annotated[float, typer.Option(help=h("raft ω_d [1/s]"))] = 4.0,
    omega_d_err: Annotated[float, typer.Option(help=h("its error [1/s]"))] = 0.5,
    omega_p: Annotated[float, typer.Option(help=h("raft ω_p [1/s]"))] = 1.9,
    omega_p_err: Annotated[float, typer.Option(help=h("its error [1/s]"))] = 0.9,
    shear_rate_c: Annotated[float, typer.Option(help=h("raft γ̇_c [1/s]"))] = 0.065,
    shear_rate_c_err: Annotated[float, typer.Option(help=h("its error [1/s]"))] = 0.0,
    n_sigma: Annotated[float, typer.Option(help=h("agreement bound on |z|, > 0"))] = 1.0,
    config: Annotated[Path | None, config_option("[experiment.calibrate]")] = None,
    overwrite: Overwrite = False,
    quiet: Quiet = False,
    log_file: LogFile = None,
) -> None:
    """The (φ, b*) region of a simulation sweep that agrees with the raft's ω_d/ω_c, ω_p/ω_c."""
    import pandas as pd

    from foamshear.experiment._atomic import staged_directory
    from foamshear.experiment.calibration import ExperimentalRatios
    from foamshear.experiment.calibration import calibrate as run_calibration
    from foamshear.plotting.analysis import save_figure

    s = session()
    v = settle(ctx, CALIBRATE_RULES, read_config(config), "experiment.calibrate", config)
    existing_file("SWEEP", sweep, "a CSV table of the sweep")
    try:
        table = pd.read_csv(sweep)
    except Exception as err:
        raise BadInput(
            "SWEEP",
            f"cannot read {str(sweep)!r} ({type(err).__name__})",
            "a CSV table of the sweep",
        ) from None
    try:
        experiment = ExperimentalRatios(**{k: x for k, x in v.items() if k != "n_sigma"})
        result = run_calibration(table, experiment, n_sigma=v["n_sigma"])
    except ValueError as err:
        raise _bad(err, "SWEEP", "a sweep table with phi, damping, the ratios and errors") from None
    claim = claim_folder(
        output, "experiment calibrate", {**v, "sweep": file_digest(sweep)}, overwrite
    )
    claim.write_record()
    s.start()
    with s.status(f"writing {output}"), staged_directory(output) as stage:
        result.table.to_csv(stage / "calibration.csv", index=False)
        (stage / "calibration.json").write_text(json.dumps(result.to_dict(), indent=2))
        save_figure(result.plot(), stage / "calibration")
    s.result(
        f"{int(result.table['agree'].sum())} of {len(result.table)} state points agree; "
        f"{_calibrated_region(result)} → {output}"
    )


def _calibrated_region(result: Any) -> str:
    """The agreeing ranges of φ and b*, or why they are not determined."""
    ranges = result.ranges()
    if ranges["phi"] is not None:
        (p0, p1), (b0, b1) = ranges["phi"], ranges["damping"]
        return f"φ in [{p0:g}, {p1:g}], b* in [{b0:g}, {b1:g}]"
    why = f"no state point within {result.n_sigma:g} σ of the raft's ω_d/ω_c and ω_p/ω_c"
    if result.table["chi2"].notna().any():
        best = result.best
        why += f"; the closest is φ = {best['phi']:g}, b* = {best['damping']:g}"
    return f"φ and b* not determined ({why})"
