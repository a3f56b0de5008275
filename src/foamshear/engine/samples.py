"""The samples of a run: buffers that an observer fills, assembled into the Run dataset.

`Samples` holds one row per sample of every time-dependent variable of the Run schema that the
engine measures (`foamshear.model.schema`); `Samples.store` writes a `Measurement` into a row,
`Samples.dataset` builds the variables on the ``time`` axis that both the oscillatory and the
steady runs have.  `run_attrs` gives the attributes they share.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from foamshear._version import __version__
from foamshear.engine.engine import SKIN, Engine, Measurement, bin_members
from foamshear.model.observables import Bins, wall_shear_stress
from foamshear.model.packing import Packing

__all__ = ["Samples", "run_attrs"]

_STRESS_ATTRS = {
    "units": "epsilon/sigma^2",
    "convention": "sigma_ab = -(1/A) sum w_ij F_ij,a r_ij,b; xy is what the walls feel",
}


class Samples:
    """Preallocated rows for ``n_samples`` samples of a run.

    Parameters
    ----------
    n_samples : int
    n_bins : int
    n_particles : int, optional
        With it, a ``positions`` buffer of shape (n_samples, n_particles, 2) is kept too.

    Attributes
    ----------
    buffers : dict of str to ndarray
        One array per variable, first axis the sample: ``ux``, ``ux_rms``, ``vx``, ``vx_rms``
        (n_samples, n_bins); ``stress`` (n_samples, 3, 2, 2), elastic, dissipative, kinetic;
        ``wall_force_top``, ``wall_force_bottom`` (n_samples, 2); ``n_contacts``,
        ``energy_elastic``, ``energy_kinetic``, ``wall_work``, ``dissipated`` (n_samples,);
        ``positions`` if asked for.  A driver may add its own (a checkpoint saves them all).
    """

    def __init__(self, n_samples: int, n_bins: int, n_particles: int | None = None) -> None:
        self.buffers: dict[str, NDArray[Any]] = {
            "ux": np.zeros((n_samples, n_bins)),
            "ux_rms": np.zeros((n_samples, n_bins)),
            "vx": np.zeros((n_samples, n_bins)),
            "vx_rms": np.zeros((n_samples, n_bins)),
            "stress": np.zeros((n_samples, 3, 2, 2)),
            "wall_force_top": np.zeros((n_samples, 2)),
            "wall_force_bottom": np.zeros((n_samples, 2)),
            "n_contacts": np.zeros(n_samples, np.int64),
            "energy_elastic": np.zeros(n_samples),
            "energy_kinetic": np.zeros(n_samples),
            "wall_work": np.zeros(n_samples),
            "dissipated": np.zeros(n_samples),
        }
        if n_particles is not None:
            self.buffers["positions"] = np.zeros((n_samples, n_particles, 2))

    def store(self, s: int, m: Measurement, engine: Engine) -> None:
        """Write the measurement ``m`` (taken with bins) of ``engine`` into row ``s``."""
        b = self.buffers
        b["ux"][s] = m.ux
        b["ux_rms"][s] = m.ux_rms
        b["vx"][s] = m.vx
        b["vx_rms"][s] = m.vx_rms
        row = b["stress"][s]
        row[0] = m.stress_elastic
        row[1] = m.stress_dissipative
        row[2] = m.stress_kinetic
        b["wall_force_top"][s] = m.wall_force_top
        b["wall_force_bottom"][s] = m.wall_force_bottom
        b["n_contacts"][s] = m.n_contacts
        b["energy_elastic"][s] = m.energy_elastic
        b["energy_kinetic"][s] = m.energy_kinetic
        b["wall_work"][s] = m.wall_work
        b["dissipated"][s] = m.dissipated
        if "positions" in b:
            b["positions"][s] = engine.positions

    def dataset(
        self, times: NDArray[np.float64], bins: Bins, packing: Packing, engine: Engine
    ) -> xr.Dataset:
        """The variables on ``time`` (one per sample), the bins, the particles' static data
        and the engine's final positions and velocities."""
        buf = self.buffers
        n = len(times)
        comp = ["x", "y"]
        members = bin_members(packing, bins)
        count = np.bincount(members[members >= 0], minlength=bins.n_bins)
        data: dict[str, Any] = {
            "count": ("bin", count),
            "ux": (("time", "bin"), buf["ux"][:n], {"units": "sigma"}),
            "ux_rms": (("time", "bin"), buf["ux_rms"][:n], {"units": "sigma"}),
            "vx": (("time", "bin"), buf["vx"][:n], {"units": "sigma/tau"}),
            "vx_rms": (("time", "bin"), buf["vx_rms"][:n], {"units": "sigma/tau"}),
            "stress_elastic": (("time", "i", "j"), buf["stress"][:n, 0], _STRESS_ATTRS),
            "stress_dissipative": (("time", "i", "j"), buf["stress"][:n, 1], _STRESS_ATTRS),
            "stress_kinetic": (("time", "i", "j"), buf["stress"][:n, 2], _STRESS_ATTRS),
            "wall_force_top": (
                ("time", "i"),
                buf["wall_force_top"][:n],
                {"units": "epsilon/sigma"},
            ),
            "wall_force_bottom": (
                ("time", "i"),
                buf["wall_force_bottom"][:n],
                {"units": "epsilon/sigma"},
            ),
            "shear_stress_wall": (
                "time",
                wall_shear_stress(buf["wall_force_top"][:n, 0], packing.lx),
                {
                    "units": "epsilon/sigma^2",
                    "meaning": "-F_top,x / L_x: stress felt by the driven wall",
                },
            ),
            "n_contacts": ("time", buf["n_contacts"][:n]),
            "energy_elastic": ("time", buf["energy_elastic"][:n], {"units": "epsilon"}),
            "energy_kinetic": ("time", buf["energy_kinetic"][:n], {"units": "epsilon"}),
            "wall_work": (
                "time",
                buf["wall_work"][:n],
                {"units": "epsilon", "meaning": "cumulative"},
            ),
            "dissipated": (
                "time",
                buf["dissipated"][:n],
                {"units": "epsilon", "meaning": "cumulative"},
            ),
            "final_positions": (("particle", "xy"), engine.positions, {"units": "sigma"}),
            "final_velocities": (("particle", "xy"), engine.velocities, {"units": "sigma/tau"}),
            "y_lo": ("bin", bins.edges[:-1], {"units": "sigma"}),
            "y_hi": ("bin", bins.edges[1:], {"units": "sigma"}),
            "diameters": ("particle", np.asarray(packing.diameters), {"units": "sigma"}),
            "roles": (
                "particle",
                np.asarray(packing.roles),
                {"meaning": "0 bottom, 1 interior, 2 top"},
            ),
            "initial_positions": (
                ("particle", "xy"),
                np.asarray(packing.positions),
                {"units": "sigma"},
            ),
        }
        if "positions" in buf:
            data["positions"] = (
                ("time", "particle", "xy"),
                buf["positions"][:n],
                {"units": "sigma"},
            )
        return xr.Dataset(
            data,
            coords={
                "time": ("time", times, {"units": "tau"}),
                "bin": ("bin", np.arange(bins.n_bins)),
                "y": (
                    "bin",
                    bins.centers,
                    {"units": "sigma", "meaning": "bin centre above the bottom wall"},
                ),
                "i": ("i", comp),
                "j": ("j", comp),
                "xy": ("xy", comp),
            },
        )


def run_attrs(packing: Packing, engine: Engine, bins: Bins, limit: float) -> dict[str, Any]:
    """The attributes every engine run has: the model, the packing, the step and the bins."""
    pa = packing.attrs
    return {
        "damping": engine.damping,
        "damping_law": engine.damping_law,
        "mass": engine.mass,
        "phi": float(pa.get("phi", packing.phi)),
        "n_total": packing.n_total,
        "n_interior": packing.n_interior,
        "size_ratio": float(pa.get("size_ratio", float(packing.diameters.max()))),
        "seed": int(pa.get("seed", -1)),
        "Lx": packing.lx,
        "Ly": packing.ly,
        "integrator": engine.integrator,
        "dt": engine.dt,
        "dt_stability_limit": limit,
        "bin_height": bins.height,
        "n_bins": bins.n_bins,
        "skin": SKIN,
        "kernels": "threaded" if engine.threaded else "serial",
        "kernel_threads": engine.threads,  # the threaded kernels' numbers do not depend on it
        "foamshear_version": __version__,
        "packing_energy": float(pa.get("energy", np.nan)),
        "packing_residual_force": float(pa.get("residual_force", np.nan)),
    }
