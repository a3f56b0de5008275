"""Physical units for the bubble-raft side: reduced bubble-model units ↔ SI, and image ↔ raft
frames.

Two conversions live here, each written once and applied only at the edges of the pipeline:

* **Reduced ↔ SI** (through pint).  The bubble model measures energy in ε, length in σ (the
small-bubble
  diameter), mass in m and time in τ = σ/√(ε/m).  A raft fixes σ (2.5 mm in the paper's experiment)
  but not ε or m, so the time unit is fixed the way the paper does it: by matching the crossover
  frequency ω_c = 2π γ̇_c of the steady-shear flow curves,

  .. math:: \\omega_\\mathrm{exp} =
  \\omega_\\mathrm{sim}\\,\\omega_{c,\\mathrm{exp}}/\\omega_{c,\\mathrm{sim}},
            \\qquad \\tau = \\omega_{c,\\mathrm{sim}}/\\omega_{c,\\mathrm{exp}}\\ \\mathrm{s}.

* **Image ↔ raft** (pixels ↔ mm).  Image rows grow downwards; the raft's y grows upwards, from the
  stationary wall towards the paddle.  :class:`PixelFrame` is the only place that flips y.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

import numpy as np
import pint
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PixelFrame",
    "UnitSystem",
    "omega_c_from_shear_rate",
    "omega_exp_from_sim",
    "omega_sim_from_exp",
]

#: Reduced-unit names accepted in unit strings, and their internal pint names (pint already has a
#: ``sigma`` — the Stefan–Boltzmann constant — so the reduced units get names of their own).
_REDUCED_TOKENS = {
    "sigma": "bubble_sigma",
    "tau": "bubble_tau",
    "mass": "bubble_mass",
    "epsilon": "bubble_epsilon",
}
_TOKEN_RE = re.compile(r"\b(" + "|".join(_REDUCED_TOKENS) + r")\b")


@functools.lru_cache(maxsize=16)
def _registry(sigma_mm: float, tau_s: float, mass_kg: float | None) -> pint.UnitRegistry:
    """A pint registry in which the reduced units σ, τ (and m, ε when the mass is known) are
    defined."""
    ureg: pint.UnitRegistry = pint.UnitRegistry()
    ureg.define(f"bubble_sigma = {sigma_mm!r} * millimeter")
    ureg.define(f"bubble_tau = {tau_s!r} * second")
    if mass_kg is not None:
        ureg.define(f"bubble_mass = {mass_kg!r} * kilogram")
        ureg.define("bubble_epsilon = bubble_mass * bubble_sigma ** 2 / bubble_tau ** 2")
    return ureg


def omega_c_from_shear_rate(shear_rate_c: float) -> float:
    """Crossover frequency ω_c = 2π γ̇_c.

    Parameters
    ----------
    shear_rate_c : float
        Crossover shear rate γ̇_c of the flow curve (any rate unit; the result is in the same one).
    """
    if not shear_rate_c > 0:
        raise ValueError(f"shear_rate_c must be > 0, got {shear_rate_c}")
    return 2.0 * math.pi * shear_rate_c


def omega_exp_from_sim(
    omega_sim: ArrayLike, *, omega_c_sim: float, omega_c_exp: float
) -> NDArray[np.float64]:
    """Map simulation frequencies onto experimental ones: ω_exp = ω_sim · ω_c,exp / ω_c,sim.

    Parameters
    ----------
    omega_sim : array_like
        Frequencies in 1/τ.
    omega_c_sim : float
        Crossover frequency of the simulation, 1/τ.
    omega_c_exp : float
        Crossover frequency of the experiment, s⁻¹.

    Returns
    -------
    ndarray
        Frequencies in s⁻¹.
    """
    _check_positive(omega_c_sim=omega_c_sim, omega_c_exp=omega_c_exp)
    return np.asarray(omega_sim, dtype=float) * (omega_c_exp / omega_c_sim)


def omega_sim_from_exp(
    omega_exp: ArrayLike, *, omega_c_sim: float, omega_c_exp: float
) -> NDArray[np.float64]:
    """Inverse of :func:`omega_exp_from_sim`: ω_sim = ω_exp · ω_c,sim / ω_c,exp (1/τ from s⁻¹)."""
    _check_positive(omega_c_sim=omega_c_sim, omega_c_exp=omega_c_exp)
    return np.asarray(omega_exp, dtype=float) * (omega_c_sim / omega_c_exp)


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value}")


@dataclass(frozen=True)
class UnitSystem:
    """Reduced bubble-model units expressed in SI.

    Parameters
    ----------
    sigma_mm : float
        The length unit σ (small-bubble diameter), mm.  The paper's raft: 2.5 mm.
    tau_s : float
        The time unit τ, s.  Use :meth:`from_crossover` to fix it by ω_c as the paper does.
    mass_kg : float or None
        The mass unit m, kg.  Needed only to convert energies and stresses (ε = m σ²/τ²).

    Notes
    -----
    Unit strings mix the reduced names ``sigma``, ``tau``, ``mass`` and ``epsilon`` with pint's
    operators, e.g. ``"sigma/tau"``, ``"1/tau"``, ``"epsilon/sigma**2"``; the SI side is any pint
    unit (``"mm/s"``, ``"1/s"``, ``"N/m"``).

    Examples
    --------
    >>> u = UnitSystem.from_crossover(omega_c_sim=2e-4, omega_c_exp=0.4)
    >>> round(float(u.to_si(0.02, "1/tau", "1/s")), 6)
    40.0
    >>> round(float(u.to_reduced(2.0, "mm", "sigma")), 6)
    0.8
    """

    sigma_mm: float = 2.5
    tau_s: float = 1.0
    mass_kg: float | None = None

    def __post_init__(self) -> None:
        _check_positive(sigma_mm=self.sigma_mm, tau_s=self.tau_s)
        if self.mass_kg is not None:
            _check_positive(mass_kg=self.mass_kg)

    @classmethod
    def from_crossover(
        cls,
        *,
        omega_c_sim: float,
        omega_c_exp: float,
        sigma_mm: float = 2.5,
        mass_kg: float | None = None,
    ) -> UnitSystem:
        """Fix τ by matching crossover frequencies: τ = ω_c,sim / ω_c,exp seconds.

        Parameters
        ----------
        omega_c_sim : float
            ω_c of the simulation, 1/τ.
        omega_c_exp : float
            ω_c of the experiment, s⁻¹.
        sigma_mm, mass_kg : float
            As in the class.
        """
        _check_positive(omega_c_sim=omega_c_sim, omega_c_exp=omega_c_exp)
        return cls(sigma_mm=sigma_mm, tau_s=omega_c_sim / omega_c_exp, mass_kg=mass_kg)

    @property
    def registry(self) -> pint.UnitRegistry:
        """The pint registry with this system's reduced units defined."""
        return _registry(float(self.sigma_mm), float(self.tau_s), self.mass_kg)

    def quantity(self, value: ArrayLike, unit: str) -> pint.Quantity:
        """A pint Quantity of this system's registry (``unit`` may use the reduced names)."""
        try:
            return self.registry.Quantity(np.asarray(value, dtype=float), _translate(unit))
        except (pint.UndefinedUnitError, pint.errors.DefinitionSyntaxError, AttributeError) as err:
            raise ValueError(
                f"unit {unit!r} is not known (reduced units: sigma, tau, and mass/epsilon once "
                f"mass_kg is given): {err}"
            ) from None

    def convert(self, value: ArrayLike, unit: str, target: str) -> NDArray[np.float64]:
        """Convert ``value`` from ``unit`` to ``target``; either may be reduced or SI.

        Raises
        ------
        ValueError
            If a unit is unknown or the two have different dimensions.
        """
        q = self.quantity(value, unit)
        try:
            out = q.to(_translate(target)).magnitude
        except pint.DimensionalityError:
            raise ValueError(
                f"cannot convert {unit!r} to {target!r}: different dimensions"
            ) from None
        except (pint.UndefinedUnitError, AttributeError) as err:
            raise ValueError(f"unit {target!r} is not known: {err}") from None
        return np.asarray(out, dtype=float)

    def to_si(self, value: ArrayLike, unit: str, target: str) -> NDArray[np.float64]:
        """Reduced → SI, e.g. ``to_si(0.02, "1/tau", "1/s")``."""
        return self.convert(value, unit, target)

    def to_reduced(self, value: ArrayLike, unit: str, target: str) -> NDArray[np.float64]:
        """SI → reduced, e.g. ``to_reduced(4.0, "1/s", "1/tau")``."""
        return self.convert(value, unit, target)


def _translate(unit: str) -> str:
    """Replace the reduced-unit names by their internal pint names."""
    return _TOKEN_RE.sub(lambda m: _REDUCED_TOKENS[m.group(1)], unit)


@dataclass(frozen=True)
class PixelFrame:
    """The camera's pixel grid in the raft's frame: the one place where image y is flipped.

    Image coordinates follow scikit-image and trackpy: ``col`` (trackpy's x) grows to the right and
    ``row`` (trackpy's y) grows *downwards*, with pixel centres at integers.  Raft coordinates are
    in mm: x to the right, y *upwards*, from the origin (``origin_col``, ``origin_row``),

    .. math:: x = s\\,(\\mathrm{col} - c_0), \\qquad y = s\\,(r_0 - \\mathrm{row}),

    with s the scale in mm per pixel.  The analysis puts the origin row on y = 0, the boundary
    between the first and second rows of bubbles at the stationary wall.

    Parameters
    ----------
    mm_per_px : float
        Scale s, mm per pixel.
    origin_row : float
        Image row r_0 of y = 0, px.
    origin_col : float
        Image column c_0 of x = 0, px.

    Examples
    --------
    >>> f = PixelFrame(mm_per_px=0.25, origin_row=200.0)
    >>> [float(v) for v in f.to_raft(10.0, 160.0)]
    [2.5, 10.0]
    """

    mm_per_px: float
    origin_row: float
    origin_col: float = 0.0

    def __post_init__(self) -> None:
        _check_positive(mm_per_px=self.mm_per_px)
        if not (math.isfinite(self.origin_row) and math.isfinite(self.origin_col)):
            raise ValueError("origin_row and origin_col must be finite")

    def to_raft(
        self, col: ArrayLike, row: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Image (col, row) [px] → raft (x, y) [mm], y up."""
        s = self.mm_per_px
        x = s * (np.asarray(col, dtype=float) - self.origin_col)
        y = s * (self.origin_row - np.asarray(row, dtype=float))
        return x, y

    def to_image(
        self, x_mm: ArrayLike, y_mm: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Raft (x, y) [mm] → image (col, row) [px]; the inverse of :meth:`to_raft`."""
        s = self.mm_per_px
        col = np.asarray(x_mm, dtype=float) / s + self.origin_col
        row = self.origin_row - np.asarray(y_mm, dtype=float) / s
        return col, row
