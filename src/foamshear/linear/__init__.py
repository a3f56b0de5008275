"""Studies built on the linear response (`foamshear.linear.response`).

===========================  ===================================================================
`compare_time_domain`        engine runs at several A and ω against the linear response
`agreement_table`            the comparison condensed per amplitude (A = 0.01, 0.1, 0.8 σ, ...)
`amplitude_sweep`            fixed ω: onset of contact changes, T1 events, harmonics, phase drift,
                             dissipation, stress drops, D²_min rearrangements
`amplitude_point`            one run of the sweep, with its Lissajous loop and energies
`fit_continuum`              a G*(ω) continuum (KV, Maxwell, fractional KV, power law) fitted to
                             the packing's apparent modulus, with its ω_p and ω_d
`measured_crossovers`        ω_p, n, ω_d, ω_nl of the bubble model's own linear response
`theory_comparison`          measured ω_p, ω_d against the fitted continua, per (φ, b*)
`linear_response_summary`    one call for the report: response, crossovers and fits in a Dataset
===========================  ===================================================================
"""

from foamshear.linear.amplitude import (
    NONLINEAR,
    AmplitudePoint,
    AmplitudeSweep,
    amplitude_onsets,
    amplitude_point,
    amplitude_sweep,
    plasticity,
)
from foamshear.linear.comparison import agreement_table, compare_time_domain
from foamshear.linear.continuum import (
    MODELS,
    ContinuumFit,
    fit_continuum,
    measured_crossovers,
    theory_comparison,
    wall_modulus,
)
from foamshear.linear.local import LocalModulus, local_modulus
from foamshear.linear.modes import RelaxationModes, relaxation_modes
from foamshear.linear.summary import linear_response_summary

__all__ = [
    "MODELS",
    "NONLINEAR",
    "AmplitudePoint",
    "AmplitudeSweep",
    "ContinuumFit",
    "LocalModulus",
    "RelaxationModes",
    "agreement_table",
    "amplitude_onsets",
    "amplitude_point",
    "amplitude_sweep",
    "compare_time_domain",
    "fit_continuum",
    "linear_response_summary",
    "local_modulus",
    "measured_crossovers",
    "plasticity",
    "relaxation_modes",
    "theory_comparison",
    "wall_modulus",
]
