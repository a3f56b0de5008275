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

from foamshear.analysis import LocalPhase, TotalPhase, VelocityProfile
from foamshear.analysis.profiles import Normalize
from foamshear.experiment._atomic import atomic_outputs
from foamshear.experiment._netcdf import to_netcdf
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
        (bin) and ``delta_err`` [rad], the local phase behind the paddle fitted to ``vx`` by
        `foamshear.analysis.LocalPhase` (NaN in bins that miss a velocity in some frame pair), and
        the attributes ``total_phase`` (Δ = δ(bottom bin) − δ(top bin), `TotalPhase`), its errors
        ``total_phase_err`` (from the within-bin rms, the paper's error bar) and
        ``total_phase_fit_err`` (the least-squares error of the fit), and ``delta_bottom``.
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
        """Local phase δ(y) behind the paddle, rad (NaN in bins without a velocity at all times)."""
        return self.dataset["delta"]

    @property
    def total_phase(self) -> float:
        """Δ = δ(bottom bin) − δ(top bin), rad (`TotalPhase` on the fitted bins)."""
        return float(self.dataset.attrs["total_phase"])

    def local_phase(self) -> LocalPhase:
        """`LocalPhase` (quantity "vx") of the bins that have a velocity in every frame pair."""
        return LocalPhase(quantity="vx").compute(_complete_bins(self.dataset, "vx"))

    def velocity_profile(self, normalize: Normalize = "drive") -> VelocityProfile:
        """`VelocityProfile` of the bins with a velocity at every peak time.

        ``normalize="drive"`` divides by the paddle velocity Aω, as for the simulations (y = L_y is
        the boundary between the paddle's first row of bubbles, which moves with it, and the
        second); ``"top_bin"`` by the top bin's velocity.
        """
        return VelocityProfile(normalize=normalize).compute(_complete_bins(self.dataset, "vx_peak"))

    @property
    def normalized_profile(self) -> xr.DataArray:
        """f(y) = v_x(y)/(Aω) on every bin (NaN where a bin lacks a velocity at a peak time)."""
        vp = self.velocity_profile()
        out = xr.full_like(self.dataset["y"], np.nan, dtype=float)
        keep = _complete_mask(self.dataset, "vx_peak")
        out[np.flatnonzero(keep)] = vp.profile
        return out.rename("profile")

    def summary(self) -> dict[str, Any]:
        """Scalars for a table: ω [s⁻¹], Δ, δ(bottom bin) [rad], bins, tracks."""
        a = self.dataset.attrs
        return {
            "source": a.get("source", ""),
            "omega": float(a["omega"]),
            "total_phase": self.total_phase,
            "total_phase_err": float(a["total_phase_err"]),
            "total_phase_fit_err": float(a["total_phase_fit_err"]),
            "delta_bottom": float(a["delta_bottom"]),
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
    frame_step: int = 1,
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
    frame_step : int
        Velocities from frames k and k + frame_step (1: consecutive frames; see
        :func:`~foamshear.experiment.profiles.build_dataset`).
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
        tracks,
        acquisition,
        drive,
        phase0=phase0,
        n_bins=n_bins,
        frame_step=frame_step,
        source=frames.source,
    )
    return RaftAnalysis(dataset=dataset, tracks=tracks, features=features, paddle_x=paddle_x)


def analyze_tracks(
    table: pd.DataFrame | str | Path,
    acquisition: Acquisition,
    drive: Drive,
    *,
    n_bins: int = 20,
    frame_step: int = 1,
) -> RaftAnalysis:
    """Analyse a table of tracked positions (CSV/Parquet path or DataFrame, trackpy's conventions).

    The drive must carry its phase reference ``phase0``: a table has no images to track the paddle
    in.  ``n_bins`` and ``frame_step`` as in :func:`analyze_video`.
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
        tracks,
        acquisition,
        drive,
        phase0=drive.phase0,
        n_bins=n_bins,
        frame_step=frame_step,
        source=source,
    )
    return RaftAnalysis(dataset=dataset, tracks=tracks)


def _dataset_with_phase(
    tracks: pd.DataFrame,
    acquisition: Acquisition,
    drive: Drive,
    *,
    phase0: float,
    n_bins: int,
    frame_step: int,
    source: str,
) -> xr.Dataset:
    """The binned dataset plus δ(y) (``delta``, ``delta_err``) and Δ (``total_phase``)."""
    ds = build_dataset(
        tracks,
        acquisition,
        omega=drive.omega,
        amplitude_mm=drive.amplitude_mm,
        phase0=phase0,
        n_bins=n_bins,
        frame_step=frame_step,
        source=source,
    )
    keep = _complete_mask(ds, "vx")
    if keep.sum() < 2:
        raise ValueError(
            f"{source}: fewer than two bins have a tracked velocity in every frame pair; "
            "check wall_rows, the diameters and the search range"
        )
    local = LocalPhase(quantity="vx").compute(ds.isel(bin=np.flatnonzero(keep)))
    total = TotalPhase(quantity="vx").compute(local)
    for name, values in (("delta", local.delta), ("delta_err", local.delta_err)):
        full = np.full(ds.sizes["bin"], np.nan)
        full[keep] = values
        ds[name] = ("bin", full, {"units": "rad", "fit": "LocalPhase(quantity='vx')"})
    ds.attrs["total_phase"] = total.Delta
    ds.attrs["total_phase_err"] = total.Delta_err
    ds.attrs["total_phase_fit_err"] = total.Delta_fit_err
    ds.attrs["delta_bottom"] = total.delta_bottom
    return ds


def _complete_mask(ds: xr.Dataset, name: str) -> NDArray[np.bool_]:
    """Bins in which ``name`` is finite at every time (or cycle)."""
    values = ds[name].transpose(..., "bin").to_numpy()
    return np.all(np.isfinite(values), axis=0)


def _complete_bins(ds: xr.Dataset, name: str) -> xr.Dataset:
    return ds.isel(bin=np.flatnonzero(_complete_mask(ds, name)))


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
    fit = LocalPhase(quantity="ux").compute_arrays(
        t, x_mm[:, None], drive.omega, y=[acquisition.gap_mm]
    )
    amplitude = float(fit.amplitude[0])
    if not amplitude >= 0.25 * drive.amplitude_mm:
        raise ValueError(
            f"paddle_region {tuple(drive.paddle_region)}: the region oscillates by "
            f"{amplitude:.3g} mm at omega, less than a quarter of the amplitude "
            f"{drive.amplitude_mm:g} mm; put it on the paddle or give phase0"
        )
    # x_p = a sin(ω t − δ) in frame time: φ_0 = −δ
    return float(-fit.delta[0]) % (2 * math.pi), x_mm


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
