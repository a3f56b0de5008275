"""Compiler flags shared by the kernels.

Fast-math without ``nnan``/``ninf``: reassociation, contraction into FMAs and reciprocals are
allowed (≈ 20 % faster force loop), NaN and infinity keep their meaning so that a blown-up run is
still detected.  Results are deterministic for a given build.

`CALLS_PARALLEL`: numba's parallel pipeline with every transformation off, for a cached kernel
that calls a ``parallel=True`` one.  Numba (0.68) writes a broken cache entry for a plain
``@njit(cache=True)`` caller compiled in a process that took its parallel callee from the cache:
the next process that loads the caller crashes (a segmentation fault; numba issue #8578).  A
caller compiled by the parallel pipeline loads without fault (the reproducer is a test,
``tests/unit/test_numba_cache.py``).  With every option off the pipeline
makes no parallel loop of its own (no array expression, reduction or ``prange`` is rewritten),
so the caller's code and results are those of a plain ``@njit``.  Every kernel that calls a
parallel one, directly or through others, carries it (a test checks the call graph); the serial
kernels call none.  Numba's warning that such a kernel has no parallel loop is silenced (only
for these: the warning quotes the decorator's line).
"""

import warnings

from numba.core.cpu_options import ParallelOptions
from numba.core.errors import NumbaPerformanceWarning

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

CALLS_PARALLEL = ParallelOptions(
    {
        "comprehension": False,
        "reduction": False,
        "inplace_binop": False,
        "setitem": False,
        "numpy": False,
        "stencil": False,
        "fusion": False,
        "prange": False,
    }
)

warnings.filterwarnings(
    "ignore", message=r"(?s).*parallel=CALLS_PARALLEL", category=NumbaPerformanceWarning
)
