"""Raft video and track-table I/O: formats, and one-line errors on bad input."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pandas as pd
import pytest
import tifffile

from foamshear.experiment import read_frames, read_tracks, write_frames, write_tracks
from foamshear.experiment._atomic import atomic_outputs


@pytest.fixture
def frames():
    rng = np.random.default_rng(0)
    return rng.integers(0, 256, size=(5, 24, 32), dtype=np.uint8)


def _one_line(err: pytest.ExceptionInfo) -> str:
    text = str(err.value)
    assert "\n" not in text
    return text


@pytest.mark.parametrize("name", ["video.tif", "video.gif", "video_png"])
def test_write_read_round_trip(tmp_path, frames, name):
    path = write_frames(frames, tmp_path / name)
    stack = read_frames(path)
    assert len(stack) == 5
    assert stack.shape == (24, 32)
    np.testing.assert_allclose(
        stack[3], frames[3] / 255.0, atol=1e-12 if "gif" not in name else 0.02
    )
    assert all(f.dtype == np.float64 for f in stack[1:3])


def test_array_and_rgb_sources(frames):
    rgb = np.repeat(frames[..., None], 3, axis=-1)
    np.testing.assert_allclose(read_frames(rgb)[2], frames[2] / 255.0, atol=1e-9)
    assert len(read_frames(frames.astype(float) / 255.0)) == 5


def test_uint16_tiff_is_scaled(tmp_path):
    data = np.full((3, 10, 12), 65535, dtype=np.uint16)
    tifffile.imwrite(tmp_path / "a.tif", data, photometric="minisblack")
    assert read_frames(tmp_path / "a.tif")[0].max() == pytest.approx(1.0)


def test_missing_and_empty_sources(tmp_path):
    with pytest.raises(ValueError, match="does not exist") as err:
        read_frames(tmp_path / "nothing.tif")
    _one_line(err)
    with pytest.raises(ValueError, match="holds no image") as err:
        read_frames(tmp_path)
    _one_line(err)


def test_corrupt_image_in_folder(tmp_path, frames):
    folder = write_frames(frames, tmp_path / "seq")
    (folder / "frame_00002.png").write_bytes(b"not a png at all")
    with pytest.raises(ValueError, match=r"frame_00002\.png") as err:
        read_frames(folder)
    _one_line(err)


@pytest.mark.parametrize("suffix", [".tif", ".gif", ".mp4"])
def test_corrupt_video_file(tmp_path, suffix):
    path = tmp_path / f"broken{suffix}"
    path.write_bytes(b"\x00garbage" * 10)
    with pytest.raises(ValueError, match="cannot read") as err:
        read_frames(path)
    _one_line(err)


def test_frames_of_different_size_in_folder(tmp_path, frames):
    folder = write_frames(frames, tmp_path / "seq")
    iio.imwrite(folder / "frame_00004.png", np.zeros((20, 32), np.uint8))
    with pytest.raises(ValueError, match="differ in size") as err:
        read_frames(folder)
    _one_line(err)


def test_frames_of_different_size_in_tiff(tmp_path, frames):
    path = tmp_path / "mixed.tif"
    with tifffile.TiffWriter(path) as tif:
        tif.write(frames[0])
        tif.write(np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="differ in size") as err:
        read_frames(path)
    _one_line(err)


def test_write_frames_is_atomic(tmp_path, frames):
    with pytest.raises(ValueError, match="uint8"):
        write_frames(frames.astype(float), tmp_path / "v.tif")
    with pytest.raises(RuntimeError), atomic_outputs([tmp_path / "a.csv", tmp_path / "b"]) as tmps:
        tmps[0].write_text("half")
        tmps[1].mkdir()
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def table():
    rng = np.random.default_rng(1)
    return pd.DataFrame(
        {
            "frame": np.repeat(np.arange(4), 3),
            "x": rng.random(12) * 100,
            "y": rng.random(12) * 100,
            "particle": np.tile([7, 3, 5], 4),
            "mass": rng.random(12),
        }
    )


@pytest.mark.parametrize("name", ["t.csv", "t.parquet"])
def test_tracks_round_trip(tmp_path, table, name):
    back = read_tracks(write_tracks(table, tmp_path / name))
    assert list(back["particle"].unique()) == [3, 5, 7]  # sorted by particle, frame
    assert back["frame"].dtype == np.int64
    assert "mass" in back.columns
    merged = back.merge(table, on=["particle", "frame"], suffixes=("", "_0"))
    np.testing.assert_allclose(merged["x"], merged["x_0"])


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda t: t.drop(columns="particle"), "missing column"),
        (lambda t: t.assign(x=np.where(t.index == 2, np.nan, t.x)), "'x'"),
        (lambda t: t.assign(frame=t.frame + 0.5), "integers"),
        (lambda t: pd.concat([t, t.iloc[:1]]), "twice"),
    ],
)
def test_bad_tracks(tmp_path, table, edit, match):
    path = tmp_path / "bad.csv"
    edit(table).to_csv(path, index=False)
    with pytest.raises(ValueError, match=match) as err:
        read_tracks(path)
    _one_line(err)


def test_unreadable_tracks(tmp_path):
    (tmp_path / "t.parquet").write_bytes(b"nope")
    with pytest.raises(ValueError, match="cannot read") as err:
        read_tracks(tmp_path / "t.parquet")
    _one_line(err)
    (tmp_path / "t.json").write_text("{}")
    with pytest.raises(ValueError, match=r"\.csv or \.parquet"):
        read_tracks(tmp_path / "t.json")
