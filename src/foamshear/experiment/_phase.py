"""Local phases of a binned dataset, through the shared analysis code when it is available.

TEMPORARY: until ``foamshear.analysis.LocalPhase`` exists, a least-squares fit of
q(t) = p sin ωt + r cos ωt + c per bin stands in for it (u_x = a sin(ωt − δ) ⇒ δ = atan2(−r, p);
v_x = aω cos(ωt − δ) ⇒ δ = atan2(p, r)).  Remove it once the analysis package lands.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

__all__ = ["local_phase"]


def local_phase(dataset: xr.Dataset, quantity: str = "vx") -> xr.Dataset:
    """δ(y) and the amplitude of ``quantity`` in every bin.

    Returns
    -------
    xarray.Dataset
        ``delta`` (bin) [rad], δ > 0 where the bin lags the paddle, and ``amplitude`` (bin) in the
        units of ``quantity``.
    """
    omega = float(dataset.attrs["omega"])
    t = np.asarray(dataset["time"].to_numpy(), dtype=float)
    q = np.asarray(dataset[quantity].transpose("time", "bin").to_numpy(), dtype=float)
    n_bins = q.shape[1]
    delta = np.full(n_bins, np.nan)
    amp = np.full(n_bins, np.nan)
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    for b in range(n_bins):
        ok = np.isfinite(q[:, b])
        if ok.sum() < 4:
            continue
        (p, r, _), *_ = np.linalg.lstsq(basis[ok], q[ok, b], rcond=None)
        delta[b] = math.atan2(-r, p) if quantity == "ux" else math.atan2(p, r)
        amp[b] = math.hypot(p, r)
    return xr.Dataset(
        {"delta": ("bin", delta, {"units": "rad"}), "amplitude": ("bin", amp)},
        coords={"bin": dataset["bin"], "y": dataset["y"]},
    )
