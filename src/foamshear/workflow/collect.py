"""Gather a store's records into one xarray Dataset, and count them by status."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import xarray as xr

from foamshear._version import __version__
from foamshear.workflow.spec import SweepSpec, expand
from foamshear.workflow.store import Store
from foamshear.workflow.tasks import KINDS, PACKING_KEYS, StatePoint

__all__ = ["collect", "sweep_status"]


def _filled(shape: tuple[int, ...], values: list[tuple[tuple[int, ...], Any]], dtype: Any) -> Any:
    """An array of ``shape`` with ``values`` at their indices, NaN (or "") elsewhere."""
    fill: Any = "" if dtype is object else np.nan
    arr = np.full(shape, fill, dtype=dtype)
    for idx, v in values:
        arr[idx] = fill if v is None else v
    return arr


def _none_first(v: Any) -> tuple[bool, Any]:
    """Sort key that puts None (a default, e.g. ``dt``) before the values."""
    return (v is not None, v)


def _swept(points: Iterable[StatePoint], names: Iterable[str]) -> list[str]:
    pts = list(points)
    return [n for n in names if len({repr(p.value(n)) for p in pts}) > 1]


def collect(points: Sequence[StatePoint], store: Store | str | os.PathLike[str]) -> xr.Dataset:
    """Gather the records of ``points`` into one Dataset indexed by the swept parameters.

    Dimensions are the parameters that take more than one value (packing keys over all points,
    run keys within each kind, e.g. ``phi``, ``damping``, ``omega``, ``shear_rate``; vector keys
    such as the frequencies of a linear scan are not dimensions), plus ``bin`` for profiles and
    ``frequency`` for linear scans.  Every kind gives ``<kind>_status`` ("complete", "failed",
    "corrupt", "missing"), ``<kind>_key``, ``<kind>_wall_time_s`` (s) and ``<kind>_steps``, and
    the numbers of its `TaskKind.columns`: oscillatory ``Delta``, ``Delta_err``,
    ``Delta_fit_err``, ``Delta_cycle_spread``, ``delta_bottom``, ``delta_bottom_err`` (rad),
    ``t1_events``, ``profile``, ``profile_err``, ``y_over_Ly`` (…, bin); steady ``stress_wall``,
    ``stress_wall_err`` (ε/σ²); linear_response ``linear_response_Delta`` (rad),
    ``linear_response_omega`` (1/τ) (…, frequency).  Missing combinations and failed points are
    NaN.
    """
    if not isinstance(store, Store):
        store = Store(store, create=False)
    points = list(points)
    pack_dims = _swept(points, PACKING_KEYS)
    parts = []
    for name, kind in KINDS.items():
        pts = [p for p in points if p.protocol == name]
        if not pts:
            continue
        run_keys = [k for k in kind.run_keys if k not in kind.vector_keys]
        dims = pack_dims + _swept(pts, run_keys)
        coords = {d: sorted({p.value(d) for p in pts}, key=_none_first) for d in dims}
        shape = tuple(len(coords[d]) for d in dims)
        records = []
        for p in pts:
            idx = tuple(coords[d].index(p.value(d)) for d in dims)
            status = store.status(p.key, kind.folder)
            complete = status == "complete"
            analysis = (
                store.read_json(p.key, "analysis.json") if complete and p.run is not None else {}
            )
            prov = store.read_json(p.key, "provenance.json", kind.folder) if complete else {}
            records.append((idx, p, status, kind.columns(analysis, prov), prov))
        data: dict[str, Any] = {}

        def scalar(var: str, values: list[tuple[tuple[int, ...], Any]], dtype: Any) -> None:
            data[var] = (dims, _filled(shape, values, dtype))  # noqa: B023 (used at once)

        scalar(f"{name}_status", [(r[0], r[2]) for r in records], object)
        scalar(f"{name}_key", [(r[0], r[1].key) for r in records], object)
        scalar(f"{name}_wall_time_s", [(r[0], r[4].get("wall_time_s")) for r in records], float)
        scalar(f"{name}_steps", [(r[0], r[4].get("steps")) for r in records], float)
        names = list(dict.fromkeys(c for r in records for c in r[3]))
        for var in names:
            cells = [(r[0], r[3].get(var)) for r in records]
            arrays = [(i, v) for i, v in cells if isinstance(v, tuple)]
            if not arrays:
                scalar(var, cells, float)
                continue
            dim = arrays[0][1][1]
            n = max([len(v[0] or []) for _, v in arrays] + [0])
            arr = np.full((*shape, n), np.nan)
            for i, (vals, _) in arrays:
                if vals is not None:
                    arr[i][: len(vals)] = np.asarray(vals, dtype=float)
            data[var] = ((*dims, dim), arr)
        parts.append(xr.Dataset(data, coords=coords))
    ds = xr.merge(parts, compat="no_conflicts", join="outer") if parts else xr.Dataset()
    ds.attrs.update(
        {"store": str(store.root), "n_points": len(points), "foamshear_version": __version__}
    )
    return ds


def sweep_status(
    store: Store | str | os.PathLike[str], sweep: SweepSpec | Sequence[StatePoint] | None = None
) -> dict[str, Any]:
    """Counts of records by status, and the failed ones with their errors.

    With a ``sweep``, only its points are counted (and those not yet run are ``missing``, all
    of them where the store is not made yet); without, every record in the store.
    """
    made: Store | None
    if isinstance(store, Store):
        made = store
    elif sweep is None or os.path.exists(store):
        made = Store(store, create=False)
    else:  # not made yet: every point of the sweep is missing
        made = None
    if sweep is None:
        assert made is not None
        keys = made.keys()
        labels = {k: k for k in keys}
    else:
        pts = expand(sweep) if isinstance(sweep, SweepSpec) else list(sweep)
        pts = [p for p in pts if p.kind.folder == "records"]
        keys = [p.key for p in pts]
        labels = {p.key: p.label() for p in pts}
    counts = {"complete": 0, "failed": 0, "corrupt": 0, "missing": 0}
    failed = []
    for k in keys:
        st = made.status(k) if made is not None else "missing"
        counts[st] += 1
        if st == "failed":
            assert made is not None
            err = made.error(k) or {}
            failed.append({"key": k, "label": labels[k], "error": err.get("error", "?")})
    none = {"complete": 0, "failed": 0, "corrupt": 0}
    return {
        "counts": counts,
        "total": len(keys),
        "failed": failed,
        "packings": made.summary("packings") if made is not None else none,
    }
