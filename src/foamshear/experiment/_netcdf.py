"""NetCDF I/O for the experiment side: h5netcdf (NetCDF4) when h5py is installed, else NetCDF3."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import xarray as xr

__all__ = ["netcdf_engine", "open_netcdf", "to_netcdf"]


def netcdf_engine() -> str:
    """``"h5netcdf"`` if its h5py backend is importable, else ``"scipy"`` (NetCDF3)."""
    return "h5netcdf" if importlib.util.find_spec("h5py") is not None else "scipy"


def to_netcdf(dataset: xr.Dataset, path: str | Path) -> None:
    """Write ``dataset`` to ``path`` (callers give a temporary path and rename it)."""
    if netcdf_engine() == "h5netcdf":
        dataset.to_netcdf(Path(path), engine="h5netcdf")
    else:
        dataset.to_netcdf(Path(path), engine="scipy")


def open_netcdf(path: str | Path) -> xr.Dataset:
    """Read a NetCDF file fully into memory; a one-line ValueError if it cannot be read."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"NetCDF file {str(path)!r} does not exist")
    try:
        with xr.open_dataset(path) as ds:
            return ds.load()
    except Exception as err:
        first = (str(err).strip().splitlines() or [type(err).__name__])[0]
        raise ValueError(f"cannot read NetCDF file {str(path)!r}: {first}") from None
