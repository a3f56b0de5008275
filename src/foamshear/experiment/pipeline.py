"""The raft-video pipeline: frames → bubbles → tracks → binned dataset → local phases.

``analyze_video`` runs every stage on an image sequence; ``analyze_tracks`` starts from a table of
already tracked positions (trackpy's conventions).  Both return a :class:`RaftAnalysis` whose
``dataset`` follows the oscillatory Run schema (in mm and s), so the shared analysis objects apply
to it unchanged; its local phases come from the same fitting code as the simulations' (on ``vx``:
the experiments measure velocities).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from foamshear.experiment._atomic import atomic_outputs
from foamshear.experiment._netcdf import to_netcdf
from foamshear.experiment._phase import local_phase
from foamshear.experiment.io import FrameStack, read_frames, validate_tracks
from foamshear.experiment.profiles import Acquisition, Drive, build_dataset
from foamshear.experiment.segment import Segmentation, locate_frames
from foamshear.experiment.track import link_tracks, track_paddle

__all__ = [
    "RaftAnalysis",
    "acquisition_from_meta",
    "analyze_tracks",
    "analyze_video",
    "default_segmentation",
    "read_meta",
]


@dataclass
class RaftAnalysis:
    """The result of analysing one raft video (or tracks table).

    Attributes
    ----------
    dataset : xarray.Dataset
        The binned kinematics (:func:`~foamshear.experiment.profiles.build_dataset`) plus ``delta``
        (bin) [rad], the local phase behind the paddle fitted to ``vx``, and the attribute
        ``total_phase`` Δ = δ(bottom bin) − δ(top bin).
    tracks : DataFrame
        The linked positions (trackpy's conventions, image px).
    features : DataFrame or None
        The located bubbles before linking (None when the analysis started from a table).
    paddle_x : ndarray or None
        The paddle's tracked displacement in every frame, mm (None when φ_0 was given).
    """

    dataset: xr.Dataset
    tracks: pd.DataFrame
    features: pd.DataFrame | None = None
    paddle_x: NDArray[np.float64] | None = None

    @property
    def delta(self) -> xr.DataArray:
        """Local phase δ(y) behind the paddle, rad."""
        return self.dataset["delta"]

    @property
    def total_phase(self) -> float:
        """Δ = δ(bottom bin) − δ(top bin), rad."""
        return float(self.dataset.attrs["total_phase"])

    @property
    def normalized_profile(self) -> xr.DataArray:
        """v_x(y)/v_x(L_y): the velocity at the peaks of the paddle velocity, averaged over the
        cycles, over that of the top bin."""
        mean = self.dataset["vx_peak"].mean("cycle")
        return mean / mean.isel(bin=-1)

    def summary(self) -> dict[str, Any]:
        """Scalars for a table: ω [s⁻¹], Δ, δ(bottom bin) [rad], bins, tracks."""
        a = self.dataset.attrs
        return {
            "source": a.get("source", ""),
            "omega": float(a["omega"]),
            "total_phase": self.total_phase,
            "delta_bottom": float(self.delta.isel(bin=0)),
            "n_bins": int(a["n_bins"]),
            "n_tracks": int(a["n_tracks"]),
            "phase0": float(a["phase0"]),
        }

    def save(self, directory: str | Path) -> Path:
        """Write ``profile.nc``, ``tracks.csv`` and ``summary.json`` into ``directory``,
        atomically."""
        directory = Path(directory)
        names = ["profile.nc", "tracks.csv", "summary.json"]
        with atomic_outputs([directory / n for n in names]) as (nc, csv, js):
            to_netcdf(self.dataset, nc)
            self.tracks.to_csv(csv, index=False)
            js.write_text(json.dumps(self.summary(), indent=2))
        return directory


def default_segmentation(acquisition: Acquisition) -> Segmentation:
    """Segmentation tuned to the acquisition's two bubble diameters."""
    s = acquisition.mm_per_px
    return Segmentation(
        small_diameter_px=acquisition.small_diameter_mm / s,
        large_diameter_px=acquisition.large_diameter_mm / s,
    )


def analyze_video(
    source: str | Path | NDArray | FrameStack,
    acquisition: Acquisition,
    drive: Drive,
    *,
    n_bins: int = 20,
    segmentation: Segmentation | None = None,
    search_range_px: float | None = None,
    memory: int = 3,
    min_bubbles: int = 20,
) -> RaftAnalysis:
    """Analyse a raft video: locate, link, bin, fit the local phases.

    Parameters
    ----------
    source : path-like, ndarray or FrameStack
        See :func:`~foamshear.experiment.io.read_frames`.
    acquisition : Acquisition
    drive : Drive
    n_bins : int
        Bins across the gap.
    segmentation : Segmentation, optional
        Default: :func:`default_segmentation`.
    search_range_px : float, optional
        Linking radius, px.  Default: twice the paddle's largest displacement per frame, A ω / fps,
        kept between 0.3 and 0.6 small-bubble diameters.
    memory : int
        Frames a bubble may be missed and keep its track.
    min_bubbles : int
        Fewest bubbles a frame must show (median over the frames).

    Returns
    -------
    RaftAnalysis
    """
    frames = source if isinstance(source, FrameStack) else read_frames(source)
    if len(frames) < 3:
        raise ValueError(f"{frames.source}: a video needs at least 3 frames, got {len(frames)}")
    seg = segmentation or default_segmentation(acquisition)
    # the drive reference first: a bad paddle region fails before the costly stages
    phase0, paddle_x = _phase_reference(frames, acquisition, drive)
    features = locate_frames(frames, seg)
    per_frame = np.bincount(features["frame"].to_numpy(), minlength=len(frames))
    if np.median(per_frame) < min_bubbles:
        raise ValueError(
            f"{frames.source}: too few bubbles: {np.median(per_frame):.0f} per frame (median), "
            f"need >= {min_bubbles}; check mm_per_px and the bubble diameters"
        )
    if search_range_px is None:
        step_px = drive.amplitude_mm * drive.omega / acquisition.fps / acquisition.mm_per_px
        d = seg.small_diameter_px
        search_range_px = min(0.6 * d, max(0.3 * d, 2.0 * step_px))
    tracks = link_tracks(features, search_range_px=search_range_px, memory=memory)
    dataset = _dataset_with_phase(
        tracks, acquisition, drive, phase0=phase0, n_bins=n_bins, source=frames.source
    )
    return RaftAnalysis(dataset=dataset, tracks=tracks, features=features, paddle_x=paddle_x)


def analyze_tracks(
    table: pd.DataFrame | str | Path,
    acquisition: Acquisition,
    drive: Drive,
    *,
    n_bins: int = 20,
) -> RaftAnalysis:
    """Analyse a table of tracked positions (CSV/Parquet path or DataFrame, trackpy's conventions).

    The drive must carry its phase reference ``phase0``: a table has no images to track the paddle
    in.
    """
    from foamshear.experiment.io import read_tracks

    if isinstance(table, str | Path):
        source = str(table)
        tracks = read_tracks(table)
    else:
        source = "<table>"
        tracks = validate_tracks(table)
    if drive.phase0 is None:
        raise ValueError(
            "missing drive reference: a tracks table has no images to track the paddle in; "
            "give the paddle's phase0"
        )
    dataset = _dataset_with_phase(
        tracks, acquisition, drive, phase0=drive.phase0, n_bins=n_bins, source=source
    )
    return RaftAnalysis(dataset=dataset, tracks=tracks)


def _dataset_with_phase(
    tracks: pd.DataFrame,
    acquisition: Acquisition,
    drive: Drive,
    *,
    phase0: float,
    n_bins: int,
    source: str,
) -> xr.Dataset:
    ds = build_dataset(
        tracks,
        acquisition,
        omega=drive.omega,
        amplitude_mm=drive.amplitude_mm,
        phase0=phase0,
        n_bins=n_bins,
        source=source,
    )
    phase = local_phase(ds, quantity="vx")
    ds["delta"] = ("bin", phase["delta"].to_numpy(), {"units": "rad", "fit": "vx"})
    ds.attrs["total_phase"] = float(phase["delta"][0] - phase["delta"][-1])
    return ds


def _phase_reference(
    frames: FrameStack, acquisition: Acquisition, drive: Drive
) -> tuple[float, NDArray[np.float64] | None]:
    """φ_0 of the paddle, given or fitted to its tracked displacement, and that displacement
    [mm]."""
    if drive.phase0 is not None:
        return float(drive.phase0), None
    assert drive.paddle_region is not None
    x_mm = track_paddle(frames, drive.paddle_region) * acquisition.mm_per_px
    t = np.arange(len(frames)) / acquisition.fps
    one_bin = xr.Dataset(
        {"ux": (("time", "bin"), x_mm[:, None])},
        coords={"time": t, "bin": [0], "y": ("bin", [acquisition.gap_mm])},
        attrs={"omega": drive.omega},
    )
    fit = local_phase(one_bin, quantity="ux")
    amplitude = float(fit["amplitude"][0])
    if not amplitude >= 0.25 * drive.amplitude_mm:
        raise ValueError(
            f"paddle_region {tuple(drive.paddle_region)}: the region oscillates by "
            f"{amplitude:.3g} mm at omega, less than a quarter of the amplitude "
            f"{drive.amplitude_mm:g} mm; put it on the paddle or give phase0"
        )
    # x_p = a sin(ω t − δ) in frame time: φ_0 = −δ
    return float(-fit["delta"][0]) % (2 * math.pi), x_mm


def read_meta(path: str | Path) -> dict[str, Any]:
    """Read a ``*.meta.json`` file written by the synthetic renderer."""
    path = Path(path)
    try:
        return dict(json.loads(path.read_text()))
    except FileNotFoundError:
        raise ValueError(f"metadata file {str(path)!r} does not exist") from None
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f"cannot read metadata file {str(path)!r}: {err}") from None


def acquisition_from_meta(
    meta: dict[str, Any], *, use_phase0: bool = True
) -> tuple[Acquisition, Drive]:
    """Acquisition and drive from a renderer's metadata (``RenderedVideo.meta``).

    Parameters
    ----------
    meta : dict
    use_phase0 : bool
        Take the paddle's phase from the metadata; if False, track it in ``paddle_region``.
    """
    try:
        acquisition = Acquisition(
            fps=float(meta["fps"]),
            mm_per_px=float(meta["mm_per_px"]),
            wall_rows=(float(meta["wall_rows"][0]), float(meta["wall_rows"][1])),
            small_diameter_mm=float(meta["small_diameter_mm"]),
            large_diameter_mm=float(meta["large_diameter_mm"]),
        )
        region = meta.get("paddle_region")
        drive = Drive(
            omega=float(meta["omega"]),
            amplitude_mm=float(meta["amplitude_mm"]),
            phase0=float(meta["phase0"]) if use_phase0 else None,
            paddle_region=None if (use_phase0 or region is None) else tuple(region),
        )
    except KeyError as err:
        raise ValueError(f"metadata lacks the entry {err.args[0]!r}") from None
    return acquisition, drive
