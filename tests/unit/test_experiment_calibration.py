"""Calibration of (φ, b*) against the raft's ω_d/ω_c and ω_p/ω_c."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from foamshear.experiment.calibration import SWEEP_COLUMNS, ExperimentalRatios, calibrate


def _sweep() -> pd.DataFrame:
    """A 4 × 4 grid whose ratios sit on the experiment only at φ = 0.86 and b* ≥ 2."""
    exp = ExperimentalRatios()
    rd, _ = exp.ratio("d")
    rp, _ = exp.ratio("p")
    rows = []
    for phi in (0.85, 0.86, 0.87, 0.88):
        for b in (0.5, 1.0, 2.0, 3.0):
            off = 0.0 if (phi == 0.86 and b >= 2.0) else 5.0 + 10 * abs(phi - 0.86) * 100
            rows.append(
                {
                    "phi": phi,
                    "damping": b,
                    "omega_d_over_omega_c": rd + off,
                    "omega_d_over_omega_c_err": 0.5,
                    "omega_p_over_omega_c": rp + off / 2,
                    "omega_p_over_omega_c_err": 0.5,
                }
            )
    return pd.DataFrame(rows)


def test_paper_ratios():
    exp = ExperimentalRatios()
    rd, ed = exp.ratio("d")
    assert exp.omega_c == pytest.approx(2 * math.pi * 0.065)
    assert rd == pytest.approx(4.0 / (2 * math.pi * 0.065))
    assert ed / rd == pytest.approx(0.5 / 4.0)
    exp2 = ExperimentalRatios(shear_rate_c_err=0.0065)
    assert exp2.ratio("p")[1] / exp2.ratio("p")[0] == pytest.approx(math.hypot(0.9 / 1.9, 0.1))


def test_region_is_found():
    result = calibrate(_sweep())
    region = result.region
    assert sorted(zip(region["phi"], region["damping"], strict=True)) == [(0.86, 2.0), (0.86, 3.0)]
    assert result.ranges() == {"phi": (0.86, 0.86), "damping": (2.0, 3.0)}
    assert result.best["phi"] == 0.86
    row = result.table.iloc[0]
    rd, ed = result.experiment.ratio("d")
    assert row["z_d"] == pytest.approx((row["omega_d_over_omega_c"] - rd) / math.hypot(0.5, ed))
    assert result.to_dict()["n_agree"] == 2


def test_nan_never_agrees_and_inputs():
    sweep = _sweep()
    sweep.loc[5, "omega_p_over_omega_c"] = np.nan  # (0.86, 1.0)
    sweep.loc[6, "omega_p_over_omega_c"] = np.nan  # (0.86, 2.0): would agree otherwise
    result = calibrate(sweep)
    assert len(result.region) == 1
    renamed = _sweep().rename(columns={"omega_d_over_omega_c": "wd"})
    assert len(calibrate(renamed, rename={"wd": "omega_d_over_omega_c"}).region) == 2
    ds = _sweep().set_index(["phi", "damping"]).to_xarray()
    assert len(calibrate(ds).region) == 2
    assert len(calibrate(_sweep(), n_sigma=1000.0).region) == 16


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: calibrate(_sweep().drop(columns="damping")), "lacks column"),
        (lambda: calibrate(_sweep(), n_sigma=0.0), "n_sigma"),
        (lambda: ExperimentalRatios(omega_d=-1.0), "omega_d"),
        (lambda: calibrate(_sweep().assign(omega_p_over_omega_c_err=-1.0)), "negative"),
        (lambda: calibrate(_sweep().assign(omega_d_over_omega_c=np.nan)), "all NaN"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match) as err:
        call()
    assert "\n" not in str(err.value)


def test_plot():
    import matplotlib.pyplot as plt

    fig = calibrate(_sweep()).plot()
    assert len(fig.axes) >= 3  # the map (with its colour bar) and the two ratio panels
    assert set(SWEEP_COLUMNS) <= set(_sweep().columns)
    plt.close(fig)
