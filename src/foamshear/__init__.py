"""foamshear: rheology of 2D model foams under oscillatory planar shear.

The Durian bubble model between rough walls (``make_packing``, ``simulate_oscillatory``,
``simulate_steady``), its exact small-amplitude limit (``linear_response``), the Kelvin–Voigt
continuum theory (``foamshear.theory``), the analysis of runs and bubble-raft videos
(``foamshear.analysis``, ``foamshear.experiment``) and the reproduction of Lundberg et al.
(``foamshear reproduce``).
"""

__version__ = "0.1.0"

# first: sets numba's cache directory, which must happen before any kernel is decorated
from foamshear import _numba_cache  # noqa: F401
from foamshear.linear_response import LinearResponse, linear_response
from foamshear.packing import Packing, make_packing
from foamshear.simulation import Run, SimulationError, simulate_oscillatory, simulate_steady

__all__ = [
    "LinearResponse",
    "Packing",
    "Run",
    "SimulationError",
    "__version__",
    "linear_response",
    "make_packing",
    "simulate_oscillatory",
    "simulate_steady",
]
